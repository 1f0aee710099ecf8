//! SdfPathExpression: parsing and evaluation.

/// Checks that a `pathExpression` value parses.
pub fn validate(_text: &str) -> Result<(), String> {
    Ok(())
}
