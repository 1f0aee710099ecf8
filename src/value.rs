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

/// A value as Sdf holds it, in 16 bytes: a million property records each hold one. Every
/// payload is at most one thin pointer (a vector's and a matrix's size is in its variant,
/// a string is a [`Name`], a list a [`Shared`] slice) or fits in place.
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
    /// vectors, colors, points, normals, texcoords; quaternions as (real, i, j, k). Built by
    /// [`Value::vector`], read by [`Value::vector_components`].
    Vector2(Box<[f64; 2]>, Precision),
    Vector3(Box<[f64; 3]>, Precision),
    Vector4(Box<[f64; 4]>, Precision),
    /// A half or float 2- or 3-vector (colors, rotations, scales), held in place: its
    /// components are f32 values, so nothing is allocated for it.
    Vector2f([f32; 2], Precision),
    Vector3f([f32; 3], Precision),
    /// matrix2d / 3d / 4d, row-major. Built by [`Value::matrix`], read by
    /// [`Value::matrix_entries`].
    Matrix2(Box<[f64; 4]>),
    Matrix3(Box<[f64; 9]>),
    Matrix4(Box<[f64; 16]>),
    TimeCode(f64),
    String(Name),
    /// Interned: equal tokens read from one layer share one allocation.
    Token(Name),
    /// Interned like tokens: a layer names the same few textures again and again.
    Asset(Name),
    /// A path value (relationship target, `</A/B>` in metadata).
    Path(Name),
    /// The text of a `pathExpression` value.
    PathExpression(Name),
    /// Equal small token arrays read from one layer (`xformOpOrder` on every xformable
    /// prim) are one allocation, and a copy of a value is a count.
    Array(Shared<Value>),
    Dictionary(Shared<(String, Value)>),
    /// An opaque value has no literal form; only `None` can be authored.
    Opaque,
}

/// An immutable list behind one thin, shared pointer (a boxed slice in an `Arc`): a fat
/// pointer would make [`Value`] 24 bytes.
pub struct Shared<T>(Arc<Box<[T]>>);

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(Arc::clone(&self.0))
    }
}

impl<T> std::ops::Deref for Shared<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.0
    }
}

impl<T> From<Vec<T>> for Shared<T> {
    /// Exact: growth by doubling would leave part of the list unused.
    fn from(items: Vec<T>) -> Self {
        Shared(Arc::new(exact(items).into_boxed_slice()))
    }
}

/// `items` in an allocation of their exact size. Not `shrink_to_fit`: that is a `realloc`,
/// which mimalloc answers in place while at most half the block would be unused, so a list
/// grown by doubling kept up to half its block for the layer's life.
pub(crate) fn exact<T>(mut items: Vec<T>) -> Vec<T> {
    if items.capacity() == items.len() {
        return items;
    }
    let mut exact = Vec::with_capacity(items.len());
    exact.append(&mut items);
    exact
}

impl<T: PartialEq> PartialEq for Shared<T> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0 == other.0
    }
}

/// Printed as the list it holds.
impl<T: std::fmt::Debug> std::fmt::Debug for Shared<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// A vector's components or a matrix's entries, as f64 (widened when held as f32).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Components {
    entries: [f64; 16],
    len: usize,
}

impl Components {
    fn of(entries: &[f64]) -> Self {
        Components::widened(entries.iter().copied())
    }

    fn widened(entries: impl Iterator<Item = f64>) -> Self {
        let mut components = Components {
            entries: [0.0; 16],
            len: 0,
        };
        for (slot, entry) in components.entries.iter_mut().zip(entries) {
            *slot = entry;
            components.len += 1;
        }
        components
    }
}

impl std::ops::Deref for Components {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.entries[..self.len]
    }
}

/// Whether every component survives a round trip through f32 (a NaN stays a NaN).
fn fits_f32(components: &[f64]) -> bool {
    components
        .iter()
        .all(|&c| c.is_nan() || f64::from(c as f32) == c)
}

impl Value {
    /// A vector (or quaternion) of 2, 3 or 4 components; None for another size. A half or
    /// float 2- or 3-vector of f32 values is held in place.
    pub fn vector(components: impl AsRef<[f64]>, precision: Precision) -> Option<Value> {
        let components = components.as_ref();
        let narrow = precision != Precision::Double && fits_f32(components);
        let f32s = |i: usize| components[i] as f32;
        Some(match components.len() {
            2 if narrow => Value::Vector2f([f32s(0), f32s(1)], precision),
            3 if narrow => Value::Vector3f([f32s(0), f32s(1), f32s(2)], precision),
            2 => Value::Vector2(Box::new(components.try_into().ok()?), precision),
            3 => Value::Vector3(Box::new(components.try_into().ok()?), precision),
            4 => Value::Vector4(Box::new(components.try_into().ok()?), precision),
            _ => return None,
        })
    }

    /// A 2x2, 3x3 or 4x4 matrix from its row-major entries; None for another size.
    pub fn matrix(entries: impl AsRef<[f64]>) -> Option<Value> {
        let entries = entries.as_ref();
        Some(match entries.len() {
            4 => Value::Matrix2(Box::new(entries.try_into().ok()?)),
            9 => Value::Matrix3(Box::new(entries.try_into().ok()?)),
            16 => Value::Matrix4(Box::new(entries.try_into().ok()?)),
            _ => return None,
        })
    }

    /// A vector's (or quaternion's) components and precision.
    pub fn vector_components(&self) -> Option<(Components, Precision)> {
        let widened = |v: &[f32]| Components::widened(v.iter().map(|&c| f64::from(c)));
        match self {
            Value::Vector2(v, p) => Some((Components::of(&v[..]), *p)),
            Value::Vector3(v, p) => Some((Components::of(&v[..]), *p)),
            Value::Vector4(v, p) => Some((Components::of(&v[..]), *p)),
            Value::Vector2f(v, p) => Some((widened(v), *p)),
            Value::Vector3f(v, p) => Some((widened(v), *p)),
            _ => None,
        }
    }

    /// A matrix's entries, row-major.
    pub fn matrix_entries(&self) -> Option<&[f64]> {
        match self {
            Value::Matrix2(m) => Some(&m[..]),
            Value::Matrix3(m) => Some(&m[..]),
            Value::Matrix4(m) => Some(&m[..]),
            _ => None,
        }
    }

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

    /// A vector's components or a matrix's entries.
    pub fn as_vector(&self) -> Option<Components> {
        self.vector_components()
            .map(|(v, _)| v)
            .or_else(|| self.matrix_entries().map(Components::of))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A million property records each hold a value.
    #[test]
    fn values_stay_small() {
        assert_eq!(std::mem::size_of::<Value>(), 16);
    }

    /// Each size has its variant, and a size no type has is no value.
    #[test]
    fn vectors_and_matrices_keep_their_size() {
        for n in [2, 3, 4] {
            let components: Vec<f64> = (0..n).map(|i| f64::from(i) + 0.1).collect();
            for precision in [Precision::Half, Precision::Float, Precision::Double] {
                let value = Value::vector(&components, precision).unwrap();
                let (read, read_precision) = value.vector_components().unwrap();
                assert_eq!((&*read, read_precision), (&components[..], precision));
                assert_eq!(&*value.as_vector().unwrap(), &components[..]);
                assert_eq!(value.matrix_entries(), None);
            }
        }
        for n in [2, 3, 4] {
            let entries: Vec<f64> = (0..n * n).map(f64::from).collect();
            let value = Value::matrix(&entries).unwrap();
            assert_eq!(value.matrix_entries(), Some(&entries[..]));
            assert_eq!(&*value.as_vector().unwrap(), &entries[..]);
            assert_eq!(value.vector_components(), None);
        }
        assert_eq!(Value::vector(vec![1.0; 5], Precision::Double), None);
        assert_eq!(Value::vector(vec![1.0], Precision::Double), None);
        assert_eq!(Value::matrix(vec![1.0; 8]), None);
    }

    /// A half or float 2- or 3-vector of f32 values is held in place, exactly (NaN and
    /// -0 included); a double one, a 4-vector or one that f32 would round is boxed.
    #[test]
    fn narrow_vectors_are_held_in_place_without_loss() {
        let f32_values = [0.1f32 as f64, -0.0, f64::INFINITY, 3.0e38f32 as f64];
        for precision in [Precision::Half, Precision::Float] {
            let value = Value::vector(&f32_values[..3], precision).unwrap();
            assert!(matches!(value, Value::Vector3f(_, p) if p == precision));
            let (read, _) = value.vector_components().unwrap();
            assert_eq!(read[0], f32_values[0]);
            assert!(read[1] == 0.0 && read[1].is_sign_negative());
            assert_eq!(read[2], f64::INFINITY);
            let value = Value::vector([f64::NAN, 2.0], precision).unwrap();
            assert!(matches!(value, Value::Vector2f(..)));
            assert!(value.vector_components().unwrap().0[0].is_nan());
            assert!(matches!(
                Value::vector(f32_values, precision),
                Some(Value::Vector4(..))
            ));
            let rounded_by_f32 = Value::vector([0.1, 1.0, 2.0], precision).unwrap();
            assert!(matches!(rounded_by_f32, Value::Vector3(..)));
            assert_eq!(rounded_by_f32.vector_components().unwrap().0[0], 0.1);
        }
        assert!(matches!(
            Value::vector(&f32_values[..3], Precision::Double),
            Some(Value::Vector3(..))
        ));
    }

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
