//! Typed attribute and metadata values, with the precision usd-core stores them at.

pub use crate::usda::names::Name;
use std::sync::Arc;

/// The floating-point width a value was authored at. Reading rounds to it, as
/// usd-core does: a `float` literal `3.5e38` is stored as f32 infinity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    Half,
    Float,
    Double,
}

impl Precision {
    /// Rounds an f64 to this precision (the result is exactly representable in it).
    pub fn round(self, value: f64) -> f64 {
        match self {
            Precision::Half => round_to_half(value),
            Precision::Float => value as f32 as f64,
            Precision::Double => value,
        }
    }
}

/// Rounds to the nearest IEEE binary16 value (ties to even), as GfHalf does,
/// returning it widened to f64. Overflow gives infinity.
pub fn round_to_half(value: f64) -> f64 {
    if !value.is_finite() || value == 0.0 {
        return value;
    }
    // Round through f32 first, as GfHalf's conversion from float does.
    let x = value as f32 as f64;
    let magnitude = x.abs();
    const MAX_HALF: f64 = 65504.0;
    // Values at or above the midpoint between MAX_HALF and 2^16 round to inf.
    if magnitude >= 65520.0 {
        return f64::INFINITY.copysign(x);
    }
    // Quantum: 2^(e-10) for normals (e >= -14), 2^-24 for subnormals.
    let exponent = magnitude.log2().floor().max(-14.0);
    let quantum = (exponent - 10.0).exp2();
    let scaled = magnitude / quantum;
    let rounded = scaled.round_ties_even();
    (rounded * quantum).min(MAX_HALF).copysign(x)
}

/// A value as Sdf holds it. Boxed slices and strings (no spare capacity) keep it at 24
/// bytes: a million property records each hold one.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `None`: a value block.
    Blocked,
    Bool(bool),
    /// int, int64, uchar (signed range kept in i64).
    Int(i64),
    /// uint, uint64.
    UInt(u64),
    /// half, float, double, already rounded to their precision.
    Real(f64, Precision),
    /// vectors, colors, points, normals, texcoords; quaternions as (real, i, j, k).
    Vector(Box<[f64]>, Precision),
    /// matrix2d / 3d / 4d, row-major.
    Matrix(Box<[f64]>),
    TimeCode(f64),
    String(Box<str>),
    /// Interned: equal tokens read from one layer share one allocation.
    Token(Name),
    Asset(Box<str>),
    /// A path value (relationship target, `</A/B>` in metadata).
    Path(Box<str>),
    /// The text of a `pathExpression` value.
    PathExpression(Box<str>),
    /// Shared: equal small token arrays read from one layer (`xformOpOrder` on every
    /// xformable prim) are one allocation, and a copy of a value is a count.
    Array(Arc<[Value]>),
    Dictionary(Box<[(String, Value)]>),
    /// An opaque value has no literal form; only `None` can be authored.
    Opaque,
}

impl Value {
    /// The value as f64 if it is a scalar number.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Real(v, _) | Value::TimeCode(v) => Some(v),
            Value::Int(v) => Some(v as f64),
            Value::UInt(v) => Some(v as f64),
            _ => None,
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match *self {
            Value::Bool(b) => Some(b),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) | Value::Asset(s) | Value::Path(s) => Some(s),
            Value::Token(s) => Some(s),
            Value::PathExpression(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_vector(&self) -> Option<&[f64]> {
        match self {
            Value::Vector(v, _) | Value::Matrix(v) => Some(v),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_literal_past_f32_max_becomes_infinite() {
        assert_eq!(Precision::Float.round(3.5e38), f64::INFINITY);
        assert_eq!(Precision::Float.round(0.1), 0.10000000149011612);
    }

    #[test]
    fn half_rounding_matches_binary16() {
        assert_eq!(round_to_half(1.0), 1.0);
        assert_eq!(round_to_half(0.1), 0.0999755859375);
        assert_eq!(round_to_half(65504.0), 65504.0);
        assert_eq!(round_to_half(65519.0), 65504.0);
        assert_eq!(round_to_half(65520.0), f64::INFINITY);
        assert_eq!(round_to_half(-1e-8), -0.0);
        assert_eq!(round_to_half(6e-8), 5.960464477539063e-8);
    }
}
