//! The Sdf value type names the text format accepts, with the old aliases usd-core still
//! reads (`Point`, `Vec3f`, `Matrix4d`, ...).

use crate::value::Precision;

/// How one number inside a value is converted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Number {
    Bool,
    UChar,
    Int,
    UInt,
    Int64,
    UInt64,
    Real(Precision),
    TimeCode,
}

/// The shape and element type of a scalar (non-array) value type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    Number(Number),
    String,
    Token,
    Asset,
    PathExpression,
    /// Opaque and group: no value may be authored.
    Opaque,
    /// A vector (vecN, colors, points, normals, texcoords) of `len` numbers.
    Vector(Number, usize),
    /// A quaternion: real part first, then the imaginary vector.
    Quat(Precision),
    /// A square matrix of doubles, given as a tuple of row tuples.
    Matrix(usize),
}

impl Scalar {
    /// Tuple dimensions as Sdf counts them: [] for scalars, [n] for vectors, [n, n] for matrices.
    pub fn dimensions(self) -> &'static [usize] {
        match self {
            Scalar::Vector(_, 2) => &[2],
            Scalar::Vector(_, 3) => &[3],
            Scalar::Vector(_, _) | Scalar::Quat(_) => &[4],
            Scalar::Matrix(2) => &[2, 2],
            Scalar::Matrix(3) => &[3, 3],
            Scalar::Matrix(_) => &[4, 4],
            _ => &[],
        }
    }

    pub fn is_numeric(self) -> bool {
        matches!(
            self,
            Scalar::Number(_) | Scalar::Vector(..) | Scalar::Quat(_) | Scalar::Matrix(_)
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ValueType {
    pub scalar: Scalar,
    pub is_array: bool,
}

/// Looks up an authored type name (`float3`, `color3f[]`, `Point`).
pub fn value_type(name: &str) -> Option<ValueType> {
    let (base, is_array) = match name.strip_suffix("[]") {
        Some(base) => (base.trim_end(), true),
        None => (name, false),
    };
    match scalar_type(base)? {
        // Opaque values have no array type: `opaque[]` is an unknown type name.
        Scalar::Opaque if is_array => None,
        scalar => Some(ValueType { scalar, is_array }),
    }
}

fn scalar_type(name: &str) -> Option<Scalar> {
    use Number::*;
    use Precision::{Double as D, Float as F, Half as H};
    let real = |p| Number::Real(p);
    Some(match name {
        "bool" => Scalar::Number(Bool),
        "uchar" => Scalar::Number(UChar),
        "int" | "PointIndex" | "EdgeIndex" | "FaceIndex" => Scalar::Number(Int),
        "uint" => Scalar::Number(UInt),
        "int64" => Scalar::Number(Int64),
        "uint64" => Scalar::Number(UInt64),
        "half" => Scalar::Number(real(H)),
        "float" => Scalar::Number(real(F)),
        "double" => Scalar::Number(real(D)),
        "timecode" => Scalar::Number(TimeCode),
        "string" => Scalar::String,
        "token" | "Schema" => Scalar::Token,
        "asset" => Scalar::Asset,
        "opaque" | "group" => Scalar::Opaque,
        "pathExpression" => Scalar::PathExpression,
        "int2" | "Vec2i" => Scalar::Vector(Int, 2),
        "int3" | "Vec3i" => Scalar::Vector(Int, 3),
        "int4" | "Vec4i" => Scalar::Vector(Int, 4),
        "half2" | "texCoord2h" | "Vec2h" => Scalar::Vector(real(H), 2),
        "float2" | "texCoord2f" | "Vec2f" => Scalar::Vector(real(F), 2),
        "double2" | "texCoord2d" | "Vec2d" => Scalar::Vector(real(D), 2),
        "half3" | "point3h" | "vector3h" | "normal3h" | "color3h" | "texCoord3h" | "Vec3h" => {
            Scalar::Vector(real(H), 3)
        }
        "float3" | "point3f" | "vector3f" | "normal3f" | "color3f" | "texCoord3f" | "Vec3f"
        | "PointFloat" | "NormalFloat" | "VectorFloat" | "ColorFloat" => Scalar::Vector(real(F), 3),
        "double3" | "point3d" | "vector3d" | "normal3d" | "color3d" | "texCoord3d" | "Vec3d"
        | "Point" | "Normal" | "Vector" | "Color" => Scalar::Vector(real(D), 3),
        "half4" | "color4h" | "Vec4h" => Scalar::Vector(real(H), 4),
        "float4" | "color4f" | "Vec4f" => Scalar::Vector(real(F), 4),
        "double4" | "color4d" | "Vec4d" => Scalar::Vector(real(D), 4),
        "quath" | "Quath" => Scalar::Quat(H),
        "quatf" | "Quatf" => Scalar::Quat(F),
        "quatd" | "Quatd" => Scalar::Quat(D),
        "matrix2d" | "Matrix2d" => Scalar::Matrix(2),
        "matrix3d" | "Matrix3d" => Scalar::Matrix(3),
        "matrix4d" | "Matrix4d" | "frame4d" | "Frame" | "Transform" => Scalar::Matrix(4),
        _ => return None,
    })
}

/// The type of a metadata field usd-core registers, and the spec types it is valid on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldType {
    Value(ValueType),
    Dictionary,
    TokenListOp,
    StringListOp,
    Int64ListOp,
    Permission,
}

/// Spec types a field can be registered for (bit flags).
pub mod spec {
    pub const LAYER: u8 = 1;
    pub const PRIM: u8 = 2;
    pub const ATTRIBUTE: u8 = 4;
    pub const RELATIONSHIP: u8 = 8;
    pub const VARIANT: u8 = 16;
}

/// Plain metadata fields usd-core's schema registers (the ones with dedicated grammar,
/// such as references or kind, are handled by the reader itself). Facts read off usd-core
/// 26.11 (`SdfSpec.GetMetaDataInfoKeys` and fallbacks).
pub fn field(name: &str) -> Option<(FieldType, u8)> {
    use spec::*;
    let t = |s| {
        FieldType::Value(ValueType {
            scalar: s,
            is_array: false,
        })
    };
    let arr = |s| {
        FieldType::Value(ValueType {
            scalar: s,
            is_array: true,
        })
    };
    let (string, token) = (t(Scalar::String), t(Scalar::Token));
    let boolean = t(Scalar::Number(Number::Bool));
    let int = t(Scalar::Number(Number::Int));
    let double = t(Scalar::Number(Number::Real(Precision::Double)));
    let dict = FieldType::Dictionary;
    let prim = PRIM | VARIANT;
    let props = ATTRIBUTE | RELATIONSHIP;
    let all_specs = PRIM | VARIANT | ATTRIBUTE | RELATIONSHIP;
    Some(match name {
        "active" | "instanceable" => (boolean, prim),
        "hidden" => (boolean, all_specs),
        "allowedTokens" => (arr(Scalar::Token), ATTRIBUTE),
        "apiSchemas" => (FieldType::TokenListOp, prim),
        "clipSets" => (FieldType::StringListOp, prim),
        "inactiveIds" => (FieldType::Int64ListOp, prim),
        "arraySizeConstraint" => (int, ATTRIBUTE),
        "elementSize" | "unauthoredValuesIndex" => (int, ATTRIBUTE),
        "assetInfo" | "customData" | "symmetryArguments" | "uiHints" => (dict, all_specs),
        "clips" | "prefixSubstitutions" | "suffixSubstitutions" => (dict, prim),
        "sdrMetadata" => (dict, prim | ATTRIBUTE),
        "limits" => (dict, ATTRIBUTE),
        "customLayerData" | "expressionVariables" | "fallbackPrimTypes" => (dict, LAYER),
        "bindMaterialAs" | "outputName" => (token, RELATIONSHIP),
        "noLoadHint" => (boolean, RELATIONSHIP),
        "colorConfiguration" => (t(Scalar::Asset), LAYER),
        "colorManagementSystem" | "defaultPrim" | "upAxis" => (token, LAYER),
        "owner" | "renderSettingsPrimPath" | "sessionOwner" => (string, LAYER),
        "colorSpace" | "connectability" | "constraintTargetIdentifier" | "interpolation" => {
            (token, ATTRIBUTE)
        }
        "displayGroup" => (string, props),
        "renderType" => (token, props),
        "displayGroupOrder" => (arr(Scalar::String), prim),
        "displayName" | "prefix" | "suffix" | "symmetricPeer" => (string, all_specs),
        "documentation" => (string, all_specs | LAYER),
        "comment" => (string, all_specs | LAYER),
        "endFrame" | "endTimeCode" | "framesPerSecond" | "kilogramsPerUnit" | "metersPerUnit"
        | "startFrame" | "startTimeCode" | "timeCodesPerSecond" => (double, LAYER),
        "framePrecision" => (int, LAYER),
        "hasOwnedSubLayers" => (boolean, LAYER),
        "payloadAssetDependencies" => (arr(Scalar::Asset), prim),
        "weight" => (double, ATTRIBUTE),
        "kind" | "typeName" => (token, prim),
        "permission" => (FieldType::Permission, all_specs),
        "symmetryFunction" => (token, all_specs),
        "displayUnit" => (token, ATTRIBUTE),
        _ => return None,
    })
}
