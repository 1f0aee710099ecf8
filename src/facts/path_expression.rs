//! SdfPathExpression: parsing and evaluation.
