//! Facts computed from the composed stage, which rules read.

pub mod collection;
pub mod emission;
pub mod ies_profiles;
pub mod light_emission;
pub mod path_expression;
pub mod xform;
