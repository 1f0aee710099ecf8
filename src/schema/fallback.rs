//! Decodes a schema fallback from its JSON form into a [`Value`], guided by
//! the attribute's Sdf type name.
//!
//! `tools/extract_schema.py` writes reals as strings holding the shortest
//! decimal that round-trips the f64 usd-core returns (a `float` fallback is
//! the f32 value widened to f64, so it is exact). `str::parse::<f64>` is
//! correctly rounded, so decoding is lossless; the result is then rounded to
//! the type's precision, which changes nothing for data usd-core produced and
//! keeps hand-edited data honest. Integers are JSON integers (exact in i64 /
//! u64); `inf`, `-inf` and `nan` are the strings Rust and Python both spell.

use crate::value::{Precision, Value};
use serde_json::Value as Json;

/// How values of one Sdf scalar type (the part before `[]`) are represented.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
    Bool,
    Int,
    UInt,
    Real(Precision),
    TimeCode,
    String,
    Token,
    Asset,
    PathExpression,
    /// `opaque` and `group`: no literal form, so no fallback.
    Opaque,
    /// A fixed-size real tuple: vectors and their roles (color, point, normal,
    /// vector, texCoord) and quaternions as (real, i, j, k).
    Vector(usize, Precision),
    /// `int2`..`int4`: i32 components, exact in f64. They become
    /// a vector of `Precision::Double`; the type name tells them apart.
    IntVector(usize),
    /// matrix2d / 3d / 4d and frame4d, row-major, always double.
    Matrix(usize),
}

fn precision_suffix(letter: char) -> Option<Precision> {
    match letter {
        'd' => Some(Precision::Double),
        'f' => Some(Precision::Float),
        'h' => Some(Precision::Half),
        _ => None,
    }
}

fn precision_prefix(name: &str) -> Option<Precision> {
    match name {
        "double" => Some(Precision::Double),
        "float" => Some(Precision::Float),
        "half" => Some(Precision::Half),
        _ => None,
    }
}

fn digit_at_end(name: &str) -> Option<(&str, usize)> {
    let last = name.chars().last()?;
    let size = last.to_digit(10)? as usize;
    Some((&name[..name.len() - 1], size))
}

fn shape_of(base_type: &str) -> Option<Shape> {
    let shape = match base_type {
        "bool" => Shape::Bool,
        "uchar" | "int" | "int64" => Shape::Int,
        "uint" | "uint64" => Shape::UInt,
        "half" => Shape::Real(Precision::Half),
        "float" => Shape::Real(Precision::Float),
        "double" => Shape::Real(Precision::Double),
        "timecode" => Shape::TimeCode,
        "string" => Shape::String,
        "token" => Shape::Token,
        "asset" => Shape::Asset,
        "pathExpression" => Shape::PathExpression,
        "opaque" | "group" => Shape::Opaque,
        "matrix2d" => Shape::Matrix(2),
        "matrix3d" => Shape::Matrix(3),
        "matrix4d" | "frame4d" => Shape::Matrix(4),
        "quatd" => Shape::Vector(4, Precision::Double),
        "quatf" => Shape::Vector(4, Precision::Float),
        "quath" => Shape::Vector(4, Precision::Half),
        _ => return tuple_shape(base_type),
    };
    Some(shape)
}

/// `double3`, `int2` (plain tuples) or `color3f`, `texCoord2h` (role tuples).
fn tuple_shape(base_type: &str) -> Option<Shape> {
    if let Some((prefix, size)) = digit_at_end(base_type) {
        if !(2..=4).contains(&size) {
            return None;
        }
        if prefix == "int" {
            return Some(Shape::IntVector(size));
        }
        return precision_prefix(prefix).map(|precision| Shape::Vector(size, precision));
    }
    let letter = base_type.chars().last()?;
    let precision = precision_suffix(letter)?;
    let (role, size) = digit_at_end(&base_type[..base_type.len() - 1])?;
    let size_fits = match role {
        "color" => size == 3 || size == 4,
        "point" | "normal" | "vector" => size == 3,
        "texCoord" => size == 2 || size == 3,
        _ => false,
    };
    size_fits.then_some(Shape::Vector(size, precision))
}

fn real(json: &Json, precision: Precision) -> Result<f64, String> {
    let text = json
        .as_str()
        .ok_or_else(|| format!("expected a real as a string, found {json}"))?;
    let parsed: f64 = text
        .parse()
        .map_err(|_| format!("'{text}' is not a real number"))?;
    Ok(precision.round(parsed))
}

fn reals(json: &Json, len: usize, precision: Precision) -> Result<Vec<f64>, String> {
    let items = json
        .as_array()
        .ok_or_else(|| format!("expected {len} components, found {json}"))?;
    if items.len() != len {
        return Err(format!("expected {len} components, found {}", items.len()));
    }
    items.iter().map(|item| real(item, precision)).collect()
}

fn vector(components: Vec<f64>, precision: Precision) -> Result<Value, String> {
    let len = components.len();
    Value::vector(components, precision).ok_or_else(|| format!("no vector type of {len}"))
}

fn text(json: &Json) -> Result<String, String> {
    json.as_str()
        .map(str::to_owned)
        .ok_or_else(|| format!("expected a string, found {json}"))
}

fn decode_scalar(shape: Shape, json: &Json) -> Result<Value, String> {
    match shape {
        Shape::Bool => json
            .as_bool()
            .map(Value::Bool)
            .ok_or_else(|| format!("expected a bool, found {json}")),
        Shape::Int => json
            .as_i64()
            .map(Value::Int)
            .ok_or_else(|| format!("expected an integer, found {json}")),
        Shape::UInt => json
            .as_u64()
            .map(Value::UInt)
            .ok_or_else(|| format!("expected an unsigned integer, found {json}")),
        Shape::Real(precision) => real(json, precision).map(|v| Value::Real(v, precision)),
        Shape::TimeCode => real(json, Precision::Double).map(Value::TimeCode),
        Shape::String => text(json).map(|v| Value::String(v.into())),
        Shape::Token => text(json).map(|token| Value::Token(token.into())),
        Shape::Asset => text(json).map(|v| Value::Asset(v.into())),
        Shape::PathExpression => text(json).map(|v| Value::PathExpression(v.into())),
        Shape::Opaque => Err("opaque values have no fallback".to_owned()),
        Shape::Vector(len, precision) => {
            reals(json, len, precision).and_then(|v| vector(v, precision))
        }
        Shape::IntVector(len) => {
            let items = json
                .as_array()
                .filter(|items| items.len() == len)
                .ok_or_else(|| format!("expected {len} integers, found {json}"))?;
            let components = items
                .iter()
                .map(|item| {
                    item.as_i64()
                        .map(|v| v as f64)
                        .ok_or_else(|| format!("expected an integer, found {item}"))
                })
                .collect::<Result<Vec<_>, _>>()?;
            vector(components, Precision::Double)
        }
        Shape::Matrix(size) => reals(json, size * size, Precision::Double)
            .and_then(|v| Value::matrix(v).ok_or_else(|| format!("no {size}x{size} matrix type"))),
    }
}

/// Decodes the JSON fallback of an attribute of Sdf type `type_name`
/// (`float`, `color3f`, `token[]`, ...). Errors name what did not fit.
pub(crate) fn decode(type_name: &str, json: &Json) -> Result<Value, String> {
    let (base_type, is_array) = match type_name.strip_suffix("[]") {
        Some(base_type) => (base_type, true),
        None => (type_name, false),
    };
    let shape = shape_of(base_type).ok_or_else(|| format!("unknown Sdf type '{type_name}'"))?;
    if !is_array {
        return decode_scalar(shape, json);
    }
    let items = json
        .as_array()
        .ok_or_else(|| format!("expected an array for '{type_name}', found {json}"))?;
    items
        .iter()
        .map(|item| decode_scalar(shape, item))
        .collect::<Result<Vec<_>, _>>()
        .map(|v| Value::Array(v.into()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn reals_keep_their_precision_and_round_trip() {
        assert_eq!(
            decode("float", &json!("0.10000000149011612")),
            Ok(Value::Real(0.1f32 as f64, Precision::Float))
        );
        assert_eq!(
            decode("double", &json!("0.1")),
            Ok(Value::Real(0.1, Precision::Double))
        );
        assert_eq!(
            decode("half", &json!("0.0999755859375")),
            Ok(Value::Real(0.0999755859375, Precision::Half))
        );
    }

    #[test]
    fn extremes_decode_exactly() {
        let cases = [
            ("inf", f64::INFINITY),
            ("-inf", f64::NEG_INFINITY),
            ("-0.0", -0.0),
            ("5e-324", 5e-324),
            ("1.7976931348623157e+308", f64::MAX),
        ];
        for (text, expected) in cases {
            let Ok(Value::Real(v, Precision::Double)) = decode("double", &json!(text)) else {
                panic!("{text} did not decode as a double");
            };
            assert_eq!(v.to_bits(), expected.to_bits(), "{text}");
        }
        let Ok(Value::Real(nan, _)) = decode("float", &json!("nan")) else {
            panic!("nan did not decode");
        };
        assert!(nan.is_nan());
        // A double too large for f32 becomes f32 infinity, as usd-core stores it.
        assert_eq!(
            decode("float", &json!("1e39")),
            Ok(Value::Real(f64::INFINITY, Precision::Float))
        );
        assert_eq!(decode("int64", &json!(i64::MIN)), Ok(Value::Int(i64::MIN)));
        assert_eq!(
            decode("uint64", &json!(u64::MAX)),
            Ok(Value::UInt(u64::MAX))
        );
    }

    #[test]
    fn tuples_matrices_and_arrays_take_their_shape_from_the_type() {
        assert_eq!(
            decode("color3f", &json!(["1.0", "0.5", "0.25"])),
            Ok(Value::vector(vec![1.0, 0.5, 0.25], Precision::Float).unwrap())
        );
        assert_eq!(
            decode("quath", &json!(["1.0", "0.0", "0.0", "0.0"])),
            Ok(Value::vector(vec![1.0, 0.0, 0.0, 0.0], Precision::Half).unwrap())
        );
        assert_eq!(
            decode("int2", &json!([2048, 1080])),
            Ok(Value::vector(vec![2048.0, 1080.0], Precision::Double).unwrap())
        );
        let identity: Vec<&str> = (0..9)
            .map(|i| if i % 4 == 0 { "1.0" } else { "0.0" })
            .collect();
        assert_eq!(
            decode("matrix3d", &json!(identity)),
            Ok(Value::matrix(vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]).unwrap())
        );
        assert_eq!(
            decode("token[]", &json!(["default", "render"])),
            Ok(Value::Array(
                vec![
                    Value::Token("default".into()),
                    Value::Token("render".into())
                ]
                .into()
            ))
        );
        assert_eq!(
            decode("float3[]", &json!([])),
            Ok(Value::Array(vec![].into()))
        );
        assert_eq!(
            decode("asset", &json!("")),
            Ok(Value::Asset(String::new().into()))
        );
    }

    #[test]
    fn mismatched_data_is_an_error_not_a_panic() {
        assert!(decode("color3f", &json!(["1.0", "1.0"])).is_err());
        assert!(decode("float", &json!(1.0)).is_err());
        assert!(decode("float", &json!("one")).is_err());
        assert!(decode("int", &json!("3")).is_err());
        assert!(decode("uint", &json!(-1)).is_err());
        assert!(decode("opaque", &json!(null)).is_err());
        assert!(decode("color5f", &json!([])).is_err());
        assert!(decode("point2f", &json!(["0", "0"])).is_err());
        assert!(decode("double9", &json!([])).is_err());
        assert!(decode("nonsense", &json!(0)).is_err());
        assert!(decode("", &json!(0)).is_err());
        assert!(decode("[]", &json!([])).is_err());
    }
}
