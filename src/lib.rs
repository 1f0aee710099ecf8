//! luxlint: a conformance validator and linter for OpenUSD lighting (UsdLux) layers.
//!
//! The core is a pipeline that rules only read from:
//! reader (`usda`) -> layer graph -> composed stage (`compose`) -> facts
//! (schema registry, world transforms, collection membership, emission).

#![forbid(unsafe_code)]

pub mod check;
pub mod compose;
pub mod dump;
pub mod facts;
pub mod fix;
pub mod ies;
pub mod lint;
pub mod report;
pub mod rules;
pub mod schema;
#[cfg(test)]
mod seeded;
pub mod source;
#[cfg(test)]
mod test_scene;
pub mod usda;
pub mod value;
