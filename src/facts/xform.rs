//! World transforms from xformOps (glam, f64).
