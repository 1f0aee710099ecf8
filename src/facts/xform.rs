//! World transforms from xformOps (glam, f64).
//!
//! The result matches usd-core's `UsdGeomXformable::ComputeLocalToWorldTransform`
//! (checked against usd-core 26.11 by `tests/xform.rs`), including its handling of
//! broken stacks: usd-core never fails, it substitutes identity for an op it cannot
//! use and sometimes posts a coding error. We do the same and list each such op in
//! [`LocalTransform::problems`], so rules can report what usd-core does silently.
//!
//! # Conventions
//!
//! USD uses row vectors: a point transforms as `p' = p * M`, the translation sits
//! in row 3 (`M[3][0..3]`), and `A * B` applies `A` first. An `xformOpOrder` of
//! `[op0, op1, op2]` gives the local matrix `op2 * op1 * op0` (the last op applies
//! first, so `[translate, rotateXYZ, scale]` scales, then rotates, then translates).
//!
//! Our [`DMat4`] stores Gf's 16 numbers in the same memory order: glam column `j`
//! is Gf row `j`, so `m.col(j)[i] == gf[j][i]`, [`gf_rows`] gives `m[row][col]`
//! exactly like Gf and [`from_gf_rows`] goes back. As a linear map, this glam
//! matrix is the transpose of Gf's, which makes glam's column-vector calls right
//! as they are: `m.transform_point3(p)` is USD's `p * M`. Products swap sides: Gf's
//! `A * B` is glam's `b * a`.
//!
//! # Precision
//!
//! Everything is f64, as in usd-core: half and float op values arrive already
//! rounded to their width (see [`crate::value::Precision`]) and are widened exactly,
//! and Gf computes every op matrix and product in double. Angles follow Gf's exact
//! steps (degrees to half-angle radians, sine and cosine, a normalized quaternion),
//! so huge angles reduce the same way and agree to the last bits.
//!
//! # Non-finite values
//!
//! No check rejects inf or nan: they flow through IEEE arithmetic as in usd-core.
//! Both multiply in every op matrix that is not exactly identity, and the world
//! transform always multiplies by the parent (identity at the root), so a single
//! infinite translation turns most of the matrix into nan (`0 * inf`), which is
//! what usd-core returns too. Callers that need finite matrices test
//! [`DMat4::is_finite`].

use glam::{DMat3, DMat4, DVec3};
use std::borrow::Borrow;
use std::fmt;

use crate::value::Value;

/// The `xformOpOrder` entry that makes a prim ignore its parent's transform.
pub const RESET_XFORM_STACK: &str = "!resetXformStack!";

/// The namespace of xformOp attributes, with its separator.
const XFORM_OP_NAMESPACE: &str = "xformOp:";

/// The prefix of an `xformOpOrder` entry that applies an op's inverse.
pub const INVERT_PREFIX: &str = "!invert!";

/// At or below this `|det|`, usd-core reports inverting a matrix op as a coding error.
const SINGULAR_DETERMINANT: f64 = 1e-9;

/// Below this length of a quaternion's imaginary part, Gf treats it as no rotation.
const MIN_VECTOR_LENGTH: f64 = 1e-10;

/// The kind of an xformOp: the second component of its attribute name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum XformOpKind {
    Translate,
    TranslateX,
    TranslateY,
    TranslateZ,
    Scale,
    ScaleX,
    ScaleY,
    ScaleZ,
    RotateX,
    RotateY,
    RotateZ,
    RotateXYZ,
    RotateXZY,
    RotateYXZ,
    RotateYZX,
    RotateZXY,
    RotateZYX,
    Orient,
    Transform,
}

impl XformOpKind {
    /// The kind named by an op type token such as `rotateXYZ`. A match, not a search of
    /// every kind: every op of every prim is parsed, and comparing with each token in
    /// turn was most of it.
    pub fn from_token(token: &str) -> Option<Self> {
        Some(match token {
            "translate" => XformOpKind::Translate,
            "translateX" => XformOpKind::TranslateX,
            "translateY" => XformOpKind::TranslateY,
            "translateZ" => XformOpKind::TranslateZ,
            "scale" => XformOpKind::Scale,
            "scaleX" => XformOpKind::ScaleX,
            "scaleY" => XformOpKind::ScaleY,
            "scaleZ" => XformOpKind::ScaleZ,
            "rotateX" => XformOpKind::RotateX,
            "rotateY" => XformOpKind::RotateY,
            "rotateZ" => XformOpKind::RotateZ,
            "rotateXYZ" => XformOpKind::RotateXYZ,
            "rotateXZY" => XformOpKind::RotateXZY,
            "rotateYXZ" => XformOpKind::RotateYXZ,
            "rotateYZX" => XformOpKind::RotateYZX,
            "rotateZXY" => XformOpKind::RotateZXY,
            "rotateZYX" => XformOpKind::RotateZYX,
            "orient" => XformOpKind::Orient,
            "transform" => XformOpKind::Transform,
            _ => return None,
        })
    }

    /// The op type token, as it appears in attribute names.
    pub fn token(self) -> &'static str {
        match self {
            XformOpKind::Translate => "translate",
            XformOpKind::TranslateX => "translateX",
            XformOpKind::TranslateY => "translateY",
            XformOpKind::TranslateZ => "translateZ",
            XformOpKind::Scale => "scale",
            XformOpKind::ScaleX => "scaleX",
            XformOpKind::ScaleY => "scaleY",
            XformOpKind::ScaleZ => "scaleZ",
            XformOpKind::RotateX => "rotateX",
            XformOpKind::RotateY => "rotateY",
            XformOpKind::RotateZ => "rotateZ",
            XformOpKind::RotateXYZ => "rotateXYZ",
            XformOpKind::RotateXZY => "rotateXZY",
            XformOpKind::RotateYXZ => "rotateYXZ",
            XformOpKind::RotateYZX => "rotateYZX",
            XformOpKind::RotateZXY => "rotateZXY",
            XformOpKind::RotateZYX => "rotateZYX",
            XformOpKind::Orient => "orient",
            XformOpKind::Transform => "transform",
        }
    }

    /// Whether the op takes one number (an angle, an offset or a factor).
    pub fn is_scalar(self) -> bool {
        matches!(
            self,
            XformOpKind::TranslateX
                | XformOpKind::TranslateY
                | XformOpKind::TranslateZ
                | XformOpKind::ScaleX
                | XformOpKind::ScaleY
                | XformOpKind::ScaleZ
                | XformOpKind::RotateX
                | XformOpKind::RotateY
                | XformOpKind::RotateZ
        )
    }

    /// The value shape the op needs, for messages.
    fn expected_value(self) -> &'static str {
        match self {
            kind if kind.is_scalar() => "a half, float or double scalar",
            XformOpKind::Orient => "a quath, quatf or quatd",
            XformOpKind::Transform => "a matrix4d",
            _ => "a half3, float3 or double3 vector",
        }
    }
}

/// One `xformOpOrder` entry, split into its parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct XformOpName<'a> {
    /// The attribute holding the op's value (the entry without `!invert!`).
    pub attribute: &'a str,
    /// The op kind, `None` if the type token is unknown.
    pub kind: Option<XformOpKind>,
    /// Whether the entry applies the inverse (`!invert!` prefix).
    pub inverse: bool,
    /// Whether the attribute is in the `xformOp:` namespace.
    pub in_xform_op_namespace: bool,
}

impl<'a> XformOpName<'a> {
    /// Splits an entry. Like usd-core when it computes transforms, the kind is read
    /// from the second name component whatever the first one is, so
    /// `foo:translate` still translates (usd-core's own validity check requires
    /// `xformOp:`; [`XformErrorKind::OutsideXformOpNamespace`] reports it).
    pub fn parse(entry: &'a str) -> Self {
        let (attribute, inverse) = match entry.strip_prefix(INVERT_PREFIX) {
            Some(rest) => (rest, true),
            None => (entry, false),
        };
        // The second `:`-separated component, found byte by byte: names are short, and a
        // `split` starts a memchr search per component (every op of every prim is parsed).
        // In the namespace, as nearly every op is, the first component's end is known.
        let in_xform_op_namespace = attribute.starts_with(XFORM_OP_NAMESPACE);
        let after_first = if in_xform_op_namespace {
            Some(&attribute[XFORM_OP_NAMESPACE.len()..])
        } else {
            (attribute.bytes().position(|b| b == b':')).map(|colon| &attribute[colon + 1..])
        };
        let second = after_first.map(|rest| {
            rest.split_at(rest.bytes().position(|b| b == b':').unwrap_or(rest.len()))
                .0
        });
        let kind = second.and_then(XformOpKind::from_token);
        XformOpName {
            attribute,
            kind,
            inverse,
            in_xform_op_namespace,
        }
    }
}

/// Why an `xformOpOrder` entry did not contribute what its author likely meant.
#[derive(Clone, Debug, PartialEq)]
pub enum XformErrorKind {
    /// `!resetXformStack!` after the first entry: the entries before it are ignored.
    ResetNotFirst,
    /// The attribute is not in the `xformOp:` namespace; it is still applied.
    OutsideXformOpNamespace,
    /// The op type token is not one usd-core knows; the op is identity.
    UnknownOpType,
    /// No attribute, or no value at the time asked; the op is identity.
    NoValue,
    /// The value has the wrong type for the op; the op is identity.
    WrongValueType {
        /// What the op needs.
        expected: &'static str,
        /// What the value is.
        found: &'static str,
    },
    /// `!invert!` of a singular op (a zero scale component, or a matrix with
    /// `|det| <= 1e-9` or a nan determinant). The op keeps usd-core's result:
    /// infinite scale for a zero component, the true inverse for a nearly singular
    /// matrix, and a diagonal of `f32::MAX` (Gf's fallback) for an exactly singular
    /// or nan matrix.
    SingularInverse,
    /// `!invert!` of a scaleX/Y/Z op: usd-core 26.11 negates the factor instead of
    /// taking its reciprocal, and so do we, so the result is not an inverse.
    SingleAxisScaleInverseNegates,
}

/// One problem in an xform stack, at `op_order[index]`.
#[derive(Clone, Debug, PartialEq)]
pub struct XformError {
    /// The position of the entry in `xformOpOrder`.
    pub index: usize,
    /// The entry itself.
    pub op: String,
    pub kind: XformErrorKind,
    /// Whether usd-core posts a coding error here (Python raises
    /// `Tf.ErrorException`) rather than proceeding silently.
    pub usd_core_error: bool,
}

impl fmt::Display for XformError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let op = &self.op;
        match &self.kind {
            XformErrorKind::ResetNotFirst => write!(
                f,
                "`{RESET_XFORM_STACK}` is entry {} of xformOpOrder, so the ops before it are ignored",
                self.index
            ),
            XformErrorKind::OutsideXformOpNamespace => {
                write!(f, "xform op `{op}` is not in the `xformOp:` namespace")
            }
            XformErrorKind::UnknownOpType => {
                write!(
                    f,
                    "xform op `{op}` has an unknown op type, so it is ignored"
                )
            }
            XformErrorKind::NoValue => {
                write!(f, "xform op `{op}` has no value, so it is ignored")
            }
            XformErrorKind::WrongValueType { expected, found } => write!(
                f,
                "xform op `{op}` needs {expected} but holds {found}, so it is ignored"
            ),
            XformErrorKind::SingularInverse => {
                write!(f, "xform op `{op}` inverts a singular transform")
            }
            XformErrorKind::SingleAxisScaleInverseNegates => write!(
                f,
                "xform op `{op}` is inverted by negating the scale factor, not by its reciprocal"
            ),
        }
    }
}

impl std::error::Error for XformError {}

/// One prim's local transform and how it joins its parent's.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalTransform {
    /// The local-to-parent matrix, in the layout described in the module docs.
    pub matrix: DMat4,
    /// Whether the prim ignores its parent's transform (`!resetXformStack!`).
    pub resets_xform_stack: bool,
    /// Ops usd-core would ignore, complain about or apply oddly, by index.
    pub problems: Vec<XformError>,
}

impl LocalTransform {
    /// The transform of a prim without xformOps, or of one that is not Xformable
    /// (a Scope, a typeless prim: usd-core ignores their xformOps).
    pub const IDENTITY: LocalTransform = LocalTransform {
        matrix: DMat4::IDENTITY,
        resets_xform_stack: false,
        problems: Vec::new(),
    };
}

/// Computes one prim's local transform as usd-core does.
///
/// `op_order` is the resolved `xformOpOrder` (empty if unauthored). `value_of`
/// returns an attribute's resolved value at the time of interest, `None` if the
/// attribute is absent or has no value then. Orient values are taken as
/// quaternions `(real, i, j, k)` whenever they hold four components: callers must
/// not pass a `double4`-typed orient attribute, which usd-core treats as identity.
///
/// Never fails: like usd-core, an unusable op counts as identity and is listed in
/// [`LocalTransform::problems`]. Only the entries after the last
/// `!resetXformStack!` apply; an op directly next to its own `!invert!` twin
/// cancels with it unevaluated (walking from the end); an op matrix that is
/// exactly identity is not multiplied in.
pub fn local_transform<S: AsRef<str>, V: Borrow<Value>>(
    op_order: &[S],
    value_of: impl Fn(&str) -> Option<V>,
) -> LocalTransform {
    OpStack::parse(op_order.iter().map(AsRef::as_ref)).evaluate(value_of)
}

/// An `xformOpOrder` read as far as its names tell: the ops to evaluate and the problems
/// of the names themselves. It needs no value and borrows nothing, so prims that share
/// one `xformOpOrder` (a layer read keeps equal token arrays once) can share one stack.
#[derive(Clone, Debug, PartialEq)]
pub struct OpStack {
    /// The ops to multiply in, in Gf's order (the last entry first), without the
    /// entries a reset discards, the pairs that cancel and the unknown op types.
    steps: Vec<OpStep>,
    resets_xform_stack: bool,
    /// The names' own problems, by index.
    problems: Vec<XformError>,
}

/// One op an [`OpStack`] evaluates.
#[derive(Clone, Debug, PartialEq)]
struct OpStep {
    /// The position of the entry in `xformOpOrder`.
    index: usize,
    /// The entry itself, for problems.
    entry: Box<str>,
    kind: XformOpKind,
    /// Whether the entry applies the inverse: its attribute follows `!invert!`.
    inverse: bool,
}

impl OpStep {
    /// The attribute holding the op's value.
    fn attribute(&self) -> &str {
        let prefix = if self.inverse { INVERT_PREFIX.len() } else { 0 };
        &self.entry[prefix..]
    }
}

impl OpStack {
    /// Reads the `xformOpOrder` entries `op_order`, as [`local_transform`] does.
    pub fn parse<'n>(op_order: impl IntoIterator<Item = &'n str>) -> Self {
        let mut problems = Vec::new();
        let mut resets_xform_stack = false;
        let mut first_applied = 0;
        let op_order = op_order.into_iter();
        let mut names = Vec::with_capacity(op_order.size_hint().0);
        for (index, entry) in op_order.enumerate() {
            let name = XformOpName::parse(entry);
            names.push((entry, name));
            if entry == RESET_XFORM_STACK {
                resets_xform_stack = true;
                first_applied = index + 1;
                if index > 0 {
                    let kind = XformErrorKind::ResetNotFirst;
                    problems.push(problem(index, entry, kind, false));
                }
            } else if name.kind.is_none() {
                // usd-core checks every entry's name, even those a reset later discards.
                problems.push(problem(index, entry, XformErrorKind::UnknownOpType, true));
            } else if !name.in_xform_op_namespace {
                let kind = XformErrorKind::OutsideXformOpNamespace;
                problems.push(problem(index, entry, kind, false));
            }
        }
        let applied = &names[first_applied..];

        // Gf's `xform *= op` walks from the last op.
        let mut steps = Vec::with_capacity(applied.len());
        let mut position = applied.len();
        while position > 0 {
            let (entry, name) = applied[position - 1];
            if position >= 2 && cancels(&applied[position - 2].1, &name) {
                position -= 2;
                continue;
            }
            position -= 1;
            if let Some(kind) = name.kind {
                steps.push(OpStep {
                    index: first_applied + position,
                    entry: entry.into(),
                    kind,
                    inverse: name.inverse,
                });
            }
        }
        OpStack {
            steps,
            resets_xform_stack,
            problems,
        }
    }

    /// The local transform with the values `value_of` gives (see [`local_transform`]).
    pub fn evaluate<V: Borrow<Value>>(
        &self,
        value_of: impl Fn(&str) -> Option<V>,
    ) -> LocalTransform {
        // Most stacks' names have no problems: an empty vector needs no clone call.
        let mut problems = if self.problems.is_empty() {
            Vec::new()
        } else {
            self.problems.clone()
        };
        // Gf's `xform *= op`, walking from the last op, is glam's `xform = op * xform`.
        let mut matrix = DMat4::IDENTITY;
        // Each op's matrix is written here in place: returned, the 128 bytes were moved
        // through a `Result` for every op of every prim.
        let mut op = DMat4::IDENTITY;
        for step in &self.steps {
            let OpStep {
                index,
                ref entry,
                kind,
                inverse,
            } = *step;
            let Some(value) = value_of(step.attribute()) else {
                problems.push(problem(index, entry, XformErrorKind::NoValue, false));
                continue;
            };
            let value = value.borrow();
            match op_matrix(kind, value, inverse, &mut op) {
                Ok(inversion) => {
                    let single_axis_scale = matches!(
                        kind,
                        XformOpKind::ScaleX | XformOpKind::ScaleY | XformOpKind::ScaleZ
                    );
                    if inverse && single_axis_scale {
                        let kind = XformErrorKind::SingleAxisScaleInverseNegates;
                        problems.push(problem(index, entry, kind, false));
                    }
                    if inversion.singular {
                        let kind = XformErrorKind::SingularInverse;
                        problems.push(problem(index, entry, kind, inversion.usd_core_error));
                    }
                    if op != DMat4::IDENTITY {
                        matrix = op * matrix;
                    }
                }
                Err(OpValueError::Blocked) => {}
                Err(OpValueError::WrongType { usd_core_error }) => {
                    let kind = XformErrorKind::WrongValueType {
                        expected: kind.expected_value(),
                        found: value_kind(value),
                    };
                    problems.push(problem(index, entry, kind, usd_core_error));
                }
            }
        }
        problems.sort_by_key(|problem| problem.index);
        LocalTransform {
            matrix,
            resets_xform_stack: self.resets_xform_stack,
            problems,
        }
    }
}

/// The local-to-world matrix of a prim, given its parent's (identity for a root
/// prim). Gf's `local * parent`, which is glam's `parent * local`; usd-core
/// multiplies even by an identity parent, and so do we (it matters only for inf).
pub fn world_transform(local: &LocalTransform, parent_world: DMat4) -> DMat4 {
    if local.resets_xform_stack {
        local.matrix
    } else {
        parent_world * local.matrix
    }
}

/// The matrix as Gf prints it: `rows[row][col]`, translation in `rows[3]`.
pub fn gf_rows(matrix: &DMat4) -> [[f64; 4]; 4] {
    matrix.to_cols_array_2d()
}

/// The matrix whose Gf form (`rows[row][col]`) is `rows`.
pub fn from_gf_rows(rows: &[[f64; 4]; 4]) -> DMat4 {
    DMat4::from_cols_array_2d(rows)
}

fn problem(index: usize, op: &str, kind: XformErrorKind, usd_core_error: bool) -> XformError {
    XformError {
        index,
        op: op.to_owned(),
        kind,
        usd_core_error,
    }
}

/// Whether two neighbouring entries are one op and its `!invert!` twin.
fn cancels(a: &XformOpName, b: &XformOpName) -> bool {
    a.attribute == b.attribute && a.inverse != b.inverse
}

/// Whether an op inverted something singular.
#[derive(Default)]
struct Inversion {
    singular: bool,
    usd_core_error: bool,
}

enum OpValueError {
    /// A value block: no value, silently identity.
    Blocked,
    /// A value the op cannot use: identity, with a coding error or not.
    WrongType { usd_core_error: bool },
}

/// The matrix of one op with this value, as Gf builds it (layout: module docs), written
/// to `matrix` (left as it was on an error).
fn op_matrix(
    kind: XformOpKind,
    value: &Value,
    inverse: bool,
    matrix: &mut DMat4,
) -> Result<Inversion, OpValueError> {
    if matches!(value, Value::Blocked) {
        return Err(OpValueError::Blocked);
    }
    let wrong_type = OpValueError::WrongType {
        usd_core_error: true,
    };
    match kind {
        XformOpKind::Transform => {
            let Some(entries) = value.matrix_entries() else {
                return Err(wrong_type);
            };
            let Ok(rows) = <[f64; 16]>::try_from(entries) else {
                return Err(wrong_type);
            };
            // Row-major Gf entries are glam's column-major storage as they are.
            *matrix = DMat4::from_cols_array(&rows);
            if inverse {
                Ok(invert_matrix(matrix))
            } else {
                Ok(Inversion::default())
            }
        }
        kind if kind.is_scalar() => {
            let Value::Real(number, _) = *value else {
                return Err(wrong_type);
            };
            // usd-core negates every inverted scalar op, single-axis scales included.
            let number = if inverse { -number } else { number };
            *matrix = scalar_op(kind, number);
            Ok(Inversion::default())
        }
        XformOpKind::Orient => {
            let quaternion = match value {
                Value::Vector4(v, _) => **v,
                Value::Vector3(..) | Value::Vector3f(..) => return Err(wrong_type),
                Value::Real(..) => return Err(wrong_type),
                // Anything else becomes Gf's zero quaternion, no rotation, silently.
                _ => {
                    return Err(OpValueError::WrongType {
                        usd_core_error: false,
                    });
                }
            };
            *matrix = DMat4::from_mat3(orient(quaternion, inverse));
            Ok(Inversion::default())
        }
        _ => {
            let Some((components, _)) = value.vector_components() else {
                return Err(wrong_type);
            };
            let [x, y, z] = *components else {
                return Err(wrong_type);
            };
            Ok(vector_op(kind, DVec3::new(x, y, z), inverse, matrix))
        }
    }
}

/// The single-axis ops, with the number already negated for `!invert!`.
fn scalar_op(kind: XformOpKind, number: f64) -> DMat4 {
    match kind {
        XformOpKind::TranslateX => DMat4::from_translation(DVec3::new(number, 0.0, 0.0)),
        XformOpKind::TranslateY => DMat4::from_translation(DVec3::new(0.0, number, 0.0)),
        XformOpKind::TranslateZ => DMat4::from_translation(DVec3::new(0.0, 0.0, number)),
        XformOpKind::ScaleX => DMat4::from_scale(DVec3::new(number, 1.0, 1.0)),
        XformOpKind::ScaleY => DMat4::from_scale(DVec3::new(1.0, number, 1.0)),
        XformOpKind::ScaleZ => DMat4::from_scale(DVec3::new(1.0, 1.0, number)),
        XformOpKind::RotateX => DMat4::from_mat3(axis_rotation(DVec3::X, number)),
        XformOpKind::RotateY => DMat4::from_mat3(axis_rotation(DVec3::Y, number)),
        _ => DMat4::from_mat3(axis_rotation(DVec3::Z, number)),
    }
}

/// Translate, scale and the three-axis rotations.
fn vector_op(kind: XformOpKind, v: DVec3, inverse: bool, matrix: &mut DMat4) -> Inversion {
    match kind {
        XformOpKind::Translate => {
            let t = if inverse { -v } else { v };
            *matrix = DMat4::from_translation(t);
            Inversion::default()
        }
        XformOpKind::Scale => {
            if !inverse {
                *matrix = DMat4::from_scale(v);
                return Inversion::default();
            }
            // 1/0 is inf, as in Gf; usd-core says nothing about it.
            *matrix = DMat4::from_scale(v.recip());
            Inversion {
                singular: v.x == 0.0 || v.y == 0.0 || v.z == 0.0,
                usd_core_error: false,
            }
        }
        _ => {
            let v = if inverse { -v } else { v };
            *matrix = DMat4::from_mat3(three_axis_rotation(kind, inverse, v));
            Inversion::default()
        }
    }
}

/// The matrix of the three-axis rotation op `kind` of angles `v` (negated for
/// `!invert!`). Turning about one axis or none, it is that axis's rotation, to the bit:
/// a coordinate-axis rotation of a finite angle is finite and has no -0 entry (each
/// entry is 1 - 2(u² + v²), or 2(p ± q) where a product of two zeros or of a zero and the
/// turning component is +0), so multiplying it by the others' identity adds only ±0s to
/// its entries and gives them back. A three-axis op most often turns about one axis.
fn three_axis_rotation(kind: XformOpKind, inverse: bool, v: DVec3) -> DMat3 {
    let turning = v.to_array().map(|degrees| degrees != 0.0);
    if v.is_finite() && turning.iter().filter(|&&turns| turns).count() <= 1 {
        return match turning {
            [true, ..] => axis_rotation(DVec3::X, v.x),
            [_, true, _] => axis_rotation(DVec3::Y, v.y),
            _ => axis_rotation(DVec3::Z, v.z),
        };
    }
    product_of_axis_rotations(kind, inverse, v)
}

/// [`three_axis_rotation`] as Gf forms it: the three axes' rotations multiplied.
fn product_of_axis_rotations(kind: XformOpKind, inverse: bool, v: DVec3) -> DMat3 {
    let x = axis_rotation(DVec3::X, v.x);
    let y = axis_rotation(DVec3::Y, v.y);
    let z = axis_rotation(DVec3::Z, v.z);
    // The name lists the axes in the order they apply to a point; the
    // inverse applies them in reverse. Gf groups the product as (A*B)*C.
    let (first, second, third) = match (kind, inverse) {
        (XformOpKind::RotateXYZ, false) | (XformOpKind::RotateZYX, true) => (x, y, z),
        (XformOpKind::RotateXZY, false) | (XformOpKind::RotateYZX, true) => (x, z, y),
        (XformOpKind::RotateYXZ, false) | (XformOpKind::RotateZXY, true) => (y, x, z),
        (XformOpKind::RotateYZX, false) | (XformOpKind::RotateXZY, true) => (y, z, x),
        (XformOpKind::RotateZXY, false) | (XformOpKind::RotateYXZ, true) => (z, x, y),
        _ => (z, y, x),
    };
    then(then(first, second), third)
}

/// Row-vector composition: apply `first`, then `second` (Gf's `first * second`).
fn then(first: DMat3, second: DMat3) -> DMat3 {
    second * first
}

/// `!invert!` of the matrix op `matrix`, in place, with Gf's fallback for singular
/// matrices.
fn invert_matrix(matrix: &mut DMat4) -> Inversion {
    let determinant = matrix.determinant();
    // `!(x > 0)` also catches nan, which Gf's `|det| > 0` test rejects too.
    *matrix = if determinant.abs() > 0.0 {
        matrix.inverse()
    } else {
        DMat4::from_scale(DVec3::splat(f64::from(f32::MAX)))
    };
    let usd_core_error = determinant.abs() <= SINGULAR_DETERMINANT;
    Inversion {
        singular: usd_core_error || determinant.is_nan(),
        usd_core_error,
    }
}

/// [`axis_angle`] about a coordinate axis (`DVec3::X`, `Y` or `Z`). No turn is exactly
/// the identity there (sin 0 = 0 and cos 0 = 1 make every entry +0 or 1), so the sine
/// and cosine are not computed: a three-axis rotation most often turns about one axis.
fn axis_rotation(axis: DVec3, degrees: f64) -> DMat3 {
    if degrees == 0.0 {
        return DMat3::IDENTITY;
    }
    axis_angle(axis, degrees)
}

/// A rotation by `degrees` about a unit `axis`, built the way Gf builds it: half
/// the angle in radians, a quaternion, normalized, then the rotation matrix.
fn axis_angle(axis: DVec3, degrees: f64) -> DMat3 {
    let half_radians = degrees * (std::f64::consts::PI / 180.0) / 2.0;
    let (sin, cos) = half_radians.sin_cos();
    let imaginary = axis * sin;
    let length = (cos * cos + imaginary.dot(imaginary)).sqrt();
    quaternion_rotation(cos / length, imaginary / length)
}

/// The orient op. Gf does not normalize the quaternion: it reads the real part as
/// the cosine of the half angle (clamped to [-1, 1]) and the imaginary part's
/// direction as the axis, so `(0.5, 0.5, 0, 0)` turns 120 degrees, not 90.
fn orient([real, i, j, k]: [f64; 4], inverse: bool) -> DMat3 {
    let imaginary = DVec3::new(i, j, k);
    let length = imaginary.length();
    // A nan length also means no rotation, as in Gf.
    if length.is_nan() || length <= MIN_VECTOR_LENGTH {
        return DMat3::IDENTITY;
    }
    let degrees = 2.0 * (real.clamp(-1.0, 1.0).acos() * (180.0 / std::f64::consts::PI));
    let degrees = if inverse { -degrees } else { degrees };
    axis_angle(imaginary / length, degrees)
}

/// The rotation of the unit quaternion `r + imaginary`, as a glam matrix whose
/// columns are the rows of the textbook row-vector form.
fn quaternion_rotation(r: f64, imaginary: DVec3) -> DMat3 {
    let DVec3 { x, y, z } = imaginary;
    let rows = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + z * r),
            2.0 * (z * x - y * r),
        ],
        [
            2.0 * (x * y - z * r),
            1.0 - 2.0 * (z * z + x * x),
            2.0 * (y * z + x * r),
        ],
        [
            2.0 * (z * x + y * r),
            2.0 * (y * z - x * r),
            1.0 - 2.0 * (y * y + x * x),
        ],
    ];
    DMat3::from_cols_array_2d(&rows)
}

/// A short name of a value's type, for messages.
fn value_kind(value: &Value) -> &'static str {
    match value {
        Value::Blocked => "a value block",
        Value::Bool(_) => "a bool",
        Value::Int(_) | Value::UInt(_) => "an integer",
        Value::Real(..) => "a scalar",
        Value::Vector3(..) | Value::Vector3f(..) => "a 3-vector",
        Value::Vector4(..) => "a 4-vector",
        Value::Vector2(..) | Value::Vector2f(..) => "a vector",
        Value::Matrix4(_) => "a matrix4d",
        Value::Matrix2(_) | Value::Matrix3(_) => "a smaller matrix",
        Value::TimeCode(_) => "a timecode",
        Value::String(_) => "a string",
        Value::Token(_) => "a token",
        Value::Asset(_) => "an asset path",
        Value::Path(_) => "a path",
        Value::PathExpression(_) => "a path expression",
        Value::Array(_) => "an array",
        Value::Dictionary(_) => "a dictionary",
        Value::Opaque => "an opaque value",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Precision;
    use glam::DVec4;

    fn order(entries: &[&str]) -> Vec<String> {
        entries.iter().map(|entry| entry.to_string()).collect()
    }

    fn vector(components: &[f64]) -> Value {
        Value::vector(components, Precision::Double).unwrap()
    }

    fn real(number: f64) -> Value {
        Value::Real(number, Precision::Double)
    }

    /// The local transform of a stack whose attributes are `values`.
    fn local(entries: &[&str], values: &[(&str, Value)]) -> LocalTransform {
        let lookup = |name: &str| {
            values
                .iter()
                .find(|(attribute, _)| *attribute == name)
                .map(|(_, value)| value.clone())
        };
        local_transform(&order(entries), lookup)
    }

    fn assert_close(actual: DVec3, expected: DVec3) {
        assert!(
            (actual - expected).length() <= 1e-12 * expected.length().max(1.0),
            "{actual} != {expected}"
        );
    }

    fn kinds(transform: &LocalTransform) -> Vec<&XformErrorKind> {
        transform
            .problems
            .iter()
            .map(|problem| &problem.kind)
            .collect()
    }

    /// Every kind usd-core 26.11 knows (the single-axis translates and scales are
    /// recent additions): each token names its kind, and nothing else names one.
    #[test]
    fn op_type_tokens_name_their_kinds() {
        const ALL: [XformOpKind; 19] = [
            XformOpKind::Translate,
            XformOpKind::TranslateX,
            XformOpKind::TranslateY,
            XformOpKind::TranslateZ,
            XformOpKind::Scale,
            XformOpKind::ScaleX,
            XformOpKind::ScaleY,
            XformOpKind::ScaleZ,
            XformOpKind::RotateX,
            XformOpKind::RotateY,
            XformOpKind::RotateZ,
            XformOpKind::RotateXYZ,
            XformOpKind::RotateXZY,
            XformOpKind::RotateYXZ,
            XformOpKind::RotateYZX,
            XformOpKind::RotateZXY,
            XformOpKind::RotateZYX,
            XformOpKind::Orient,
            XformOpKind::Transform,
        ];
        for kind in ALL {
            assert_eq!(
                XformOpKind::from_token(kind.token()),
                Some(kind),
                "{kind:?}"
            );
        }
        for other in [
            "",
            "Translate",
            "translat",
            "rotateXY",
            "rotateXYZW",
            "scalex",
            "matrix",
        ] {
            assert_eq!(XformOpKind::from_token(other), None, "{other}");
        }
    }

    #[test]
    fn ops_apply_from_last_to_first_to_row_vectors() {
        let transform = local(
            &["xformOp:translate", "xformOp:rotateZ", "xformOp:scale"],
            &[
                ("xformOp:translate", vector(&[1.0, 2.0, 3.0])),
                ("xformOp:rotateZ", real(90.0)),
                ("xformOp:scale", vector(&[2.0, 2.0, 2.0])),
            ],
        );
        // (1,0,0) scaled to (2,0,0), turned to (0,2,0), moved to (1,4,3).
        let point = transform.matrix.transform_point3(DVec3::X);
        assert_close(point, DVec3::new(1.0, 4.0, 3.0));
        // Gf layout: translation in row 3.
        assert_eq!(gf_rows(&transform.matrix)[3], [1.0, 2.0, 3.0, 1.0]);
        assert!(transform.problems.is_empty());
    }

    #[test]
    fn three_axis_rotations_apply_in_name_order() {
        let angles = vector(&[90.0, 0.0, 90.0]);
        let turn = |kind: &str| {
            let name = format!("xformOp:{kind}");
            local(&[&name], &[(&name, angles.clone())])
                .matrix
                .transform_vector3(DVec3::Y)
        };
        // X first: +Y goes to +Z, which Z leaves alone.
        assert_close(turn("rotateXYZ"), DVec3::Z);
        // Z first: +Y goes to -X, which X leaves alone.
        assert_close(turn("rotateZYX"), -DVec3::X);
    }

    #[test]
    fn inverted_ops_undo_their_op() {
        let values = [
            ("xformOp:rotateYZX:r", vector(&[10.0, -20.0, 30.0])),
            ("xformOp:translate:p", vector(&[4.0, 5.0, 6.0])),
            ("xformOp:scale", vector(&[2.0, 4.0, 8.0])),
            ("xformOp:orient", vector(&[0.6, 0.0, 0.8, 0.0])),
            (
                "xformOp:transform",
                Value::matrix(vec![
                    2.0, 0.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.3, 0.0, 3.0, 0.0, 1.0, 2.0, 3.0, 1.0,
                ])
                .unwrap(),
            ),
        ];
        for (name, _) in &values {
            let inverse = format!("!invert!{name}");
            // Not neighbours, so they do not cancel unevaluated.
            let transform = local(&[name, "xformOp:translate:gap", &inverse], &values);
            let point = transform
                .matrix
                .transform_point3(DVec3::new(1.0, -2.0, 0.5));
            assert_close(point, DVec3::new(1.0, -2.0, 0.5));
        }
    }

    #[test]
    fn neighbouring_inverse_pairs_cancel_even_when_singular() {
        let values = [("xformOp:scale", vector(&[0.0, 1.0, 1.0]))];
        let transform = local(&["xformOp:scale", "!invert!xformOp:scale"], &values);
        assert_eq!(transform.matrix, DMat4::IDENTITY);
        assert!(transform.problems.is_empty());
        // Walking from the end, the last two cancel and the first one applies.
        let triple = ["xformOp:scale", "!invert!xformOp:scale", "xformOp:scale"];
        let transform = local(&triple, &values);
        assert_eq!(
            transform.matrix,
            DMat4::from_scale(DVec3::new(0.0, 1.0, 1.0))
        );
    }

    #[test]
    fn zero_scale_is_singular_but_finite_and_its_inverse_is_not() {
        let values = [("xformOp:scale", vector(&[0.0, 1.0, 1.0]))];
        let transform = local(&["xformOp:scale"], &values);
        assert!(transform.matrix.is_finite());
        assert_eq!(transform.matrix.determinant(), 0.0);

        let transform = local(&["!invert!xformOp:scale"], &values);
        let rows = gf_rows(&transform.matrix);
        assert_eq!(rows[0][0], f64::INFINITY);
        // 0 * inf in the product with the identity start matrix gives nan below it.
        assert!(rows[1][0].is_nan() && rows[2][0].is_nan() && rows[3][0].is_nan());
        assert_eq!(rows[1][1], 1.0);
        assert_eq!(kinds(&transform), [&XformErrorKind::SingularInverse]);
        assert!(!transform.problems[0].usd_core_error);
    }

    #[test]
    fn singular_matrix_inverse_uses_gf_fallback() {
        let zero = Value::matrix(vec![0.0; 16]).unwrap();
        let transform = local(
            &["!invert!xformOp:transform"],
            &[("xformOp:transform", zero)],
        );
        let max = f64::from(f32::MAX);
        assert_eq!(
            transform.matrix,
            DMat4::from_diagonal(DVec4::new(max, max, max, 1.0))
        );
        assert_eq!(kinds(&transform), [&XformErrorKind::SingularInverse]);
        assert!(transform.problems[0].usd_core_error);

        let nan = Value::matrix(vec![f64::NAN; 16]).unwrap();
        let transform = local(
            &["!invert!xformOp:transform"],
            &[("xformOp:transform", nan)],
        );
        assert_eq!(
            transform.matrix,
            DMat4::from_diagonal(DVec4::new(max, max, max, 1.0))
        );
        // usd-core's closeness test is false for nan, so it posts no error.
        assert!(!transform.problems[0].usd_core_error);
    }

    #[test]
    fn a_million_degrees_is_two_hundred_and_eighty() {
        // 1e6 = 2777 * 360 + 280.
        let big = local(&["xformOp:rotateX"], &[("xformOp:rotateX", real(1e6))]);
        let small = local(&["xformOp:rotateX"], &[("xformOp:rotateX", real(280.0))]);
        let difference = (big.matrix - small.matrix).abs().to_cols_array();
        assert!(difference.iter().all(|d| *d < 1e-11), "{difference:?}");
    }

    /// The rotation about a coordinate axis is Gf's to the bit, its shortcut for no turn
    /// included, and the shortcut takes no angle that turns.
    #[test]
    fn axis_rotations_are_the_quaternions_to_the_bit() {
        let angles = [0.0, -0.0, 1e-10, -1e-10, 1e-300, 90.0, -180.0, 1e6];
        let bits = |m: DMat3| m.to_cols_array().map(f64::to_bits);
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            for degrees in angles.into_iter().chain([f64::INFINITY, f64::NAN]) {
                let rotation = axis_rotation(axis, degrees);
                assert_eq!(bits(rotation), bits(axis_angle(axis, degrees)), "{degrees}");
            }
            assert_ne!(axis_rotation(axis, 1e-10), DMat3::IDENTITY);
        }
    }

    /// A three-axis op is the product Gf forms to the bit, for every kind, inverted or
    /// not, turning about one, two or three axes, at angles from subnormal to huge.
    #[test]
    fn three_axis_rotations_are_gfs_product_to_the_bit() {
        let kinds = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
            .map(|axes| XformOpKind::from_token(&format!("rotate{axes}")).unwrap());
        let angles = [
            5e-324, -5e-324, 1e-300, 1e-10, -1e-10, 0.5, 45.5, 90.0, -180.0, 1e6, -1e15, 1e300,
        ];
        let bits = |m: DMat3| m.to_cols_array().map(f64::to_bits);
        for kind in kinds {
            for inverse in [false, true] {
                // Every set of turning axes: the shortcut must take one alone.
                for turning in 1..8 {
                    for (degrees, other) in angles.iter().flat_map(|&d| [(d, 0.0), (d, -0.0)]) {
                        let v = DVec3::from_array(std::array::from_fn(|axis| {
                            if turning & (1 << axis) != 0 {
                                degrees
                            } else {
                                other
                            }
                        }));
                        let product = product_of_axis_rotations(kind, inverse, v);
                        assert_eq!(
                            bits(three_axis_rotation(kind, inverse, v)),
                            bits(product),
                            "{kind:?} {inverse} {v}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn huge_and_tiny_angles_stay_rotations() {
        for angle in [1e300, f64::MAX, -1e15, 1e-300, 5e-324, -0.0] {
            let transform = local(&["xformOp:rotateY"], &[("xformOp:rotateY", real(angle))]);
            let m = transform.matrix;
            assert!(m.is_finite(), "{angle}");
            assert!((m.determinant() - 1.0).abs() < 1e-12, "{angle}");
            let rows = gf_rows(&m);
            let row = DVec3::new(rows[0][0], rows[0][1], rows[0][2]);
            assert!((row.length() - 1.0).abs() < 1e-12, "{angle}");
        }
        let tiny = local(&["xformOp:rotateX"], &[("xformOp:rotateX", real(1e-300))]);
        // sin(x) == x for tiny x: the entry is exactly the angle in radians.
        assert_eq!(
            gf_rows(&tiny.matrix)[1][2],
            1e-300 * (std::f64::consts::PI / 180.0)
        );
    }

    #[test]
    fn non_finite_values_propagate() {
        let inf = local(
            &["xformOp:translate"],
            &[("xformOp:translate", vector(&[f64::INFINITY, 0.0, 0.0]))],
        );
        let world = world_transform(&inf, DMat4::IDENTITY);
        // usd-core 26.11 returns inf at [3][0] and nan everywhere else.
        let rows = gf_rows(&world);
        assert_eq!(rows[3][0], f64::INFINITY);
        let nan_count = rows.iter().flatten().filter(|x| x.is_nan()).count();
        assert_eq!(nan_count, 15);

        let nan_angle = local(&["xformOp:rotateZ"], &[("xformOp:rotateZ", real(f64::NAN))]);
        assert!(
            nan_angle.matrix.to_cols_array()[..3]
                .iter()
                .all(|x| x.is_nan())
        );
        assert!(nan_angle.problems.is_empty());
    }

    #[test]
    fn orient_reads_the_real_part_as_a_cosine() {
        // (0.5, 0.5, 0, 0) is not unit: Gf turns acos(0.5) * 2 = 120 degrees about X.
        let transform = local(
            &["xformOp:orient"],
            &[("xformOp:orient", vector(&[0.5, 0.5, 0.0, 0.0]))],
        );
        let turned = transform.matrix.transform_vector3(DVec3::Y);
        let radians = 120f64.to_radians();
        assert_close(turned, DVec3::new(0.0, radians.cos(), radians.sin()));
        // A zero or nan imaginary part is no rotation.
        for quaternion in [[0.0, 0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0, 0.0]] {
            let transform = local(
                &["xformOp:orient"],
                &[("xformOp:orient", vector(&quaternion))],
            );
            assert_eq!(transform.matrix, DMat4::IDENTITY);
        }
    }

    #[test]
    fn reset_xform_stack_drops_earlier_ops_and_the_parent() {
        let values = [
            ("xformOp:translate", vector(&[1.0, 2.0, 3.0])),
            ("xformOp:scale", vector(&[2.0, 3.0, 4.0])),
        ];
        let transform = local(
            &["xformOp:translate", RESET_XFORM_STACK, "xformOp:scale"],
            &values,
        );
        assert!(transform.resets_xform_stack);
        assert_eq!(
            transform.matrix,
            DMat4::from_scale(DVec3::new(2.0, 3.0, 4.0))
        );
        assert_eq!(kinds(&transform), [&XformErrorKind::ResetNotFirst]);
        assert_eq!(transform.problems[0].index, 1);
        let parent = DMat4::from_translation(DVec3::splat(100.0));
        assert_eq!(world_transform(&transform, parent), transform.matrix);

        let child = local(&["xformOp:translate"], &values);
        let world = world_transform(&child, parent);
        assert_eq!(
            world.transform_point3(DVec3::ZERO),
            DVec3::new(101.0, 102.0, 103.0)
        );
    }

    #[test]
    fn missing_values_and_blocks_are_identity() {
        let transform = local(
            &["xformOp:translate", "xformOp:scale"],
            &[("xformOp:scale", Value::Blocked)],
        );
        assert_eq!(transform.matrix, DMat4::IDENTITY);
        assert_eq!(kinds(&transform), [&XformErrorKind::NoValue]);
        assert!(!transform.problems[0].usd_core_error);
    }

    #[test]
    fn wrong_value_types_are_identity() {
        let cases = [
            ("xformOp:translate", real(2.0), true),
            ("xformOp:rotateX", vector(&[1.0, 2.0, 3.0]), true),
            ("xformOp:rotateX", Value::Int(30), true),
            (
                "xformOp:transform",
                Value::matrix(vec![1.0; 9]).unwrap(),
                true,
            ),
            ("xformOp:scale", Value::Token("big".into()), true),
            ("xformOp:translate", vector(&[1.0, 0.0, 0.0, 0.0]), true),
            ("xformOp:orient", vector(&[1.0, 2.0, 3.0]), true),
            ("xformOp:orient", real(0.5), true),
            ("xformOp:orient", Value::String("q".into()), false),
        ];
        for (name, value, usd_core_error) in cases {
            let transform = local(&[name], &[(name, value.clone())]);
            assert_eq!(transform.matrix, DMat4::IDENTITY, "{name} = {value:?}");
            assert!(
                matches!(
                    kinds(&transform)[..],
                    [XformErrorKind::WrongValueType { .. }]
                ),
                "{name} = {value:?}"
            );
            assert_eq!(transform.problems[0].usd_core_error, usd_core_error);
        }
    }

    #[test]
    fn op_names_are_read_like_usd_core() {
        let value = vector(&[1.0, 2.0, 3.0]);
        for (name, kind) in [
            ("xformOp:foo", XformErrorKind::UnknownOpType),
            ("plain", XformErrorKind::UnknownOpType),
            ("xformOp:translatex", XformErrorKind::UnknownOpType),
        ] {
            let transform = local(&[name], &[(name, value.clone())]);
            assert_eq!(transform.matrix, DMat4::IDENTITY);
            assert_eq!(kinds(&transform), [&kind]);
            assert!(transform.problems[0].usd_core_error);
        }
        // Outside the namespace the kind still comes from the second component.
        let transform = local(&["foo:translate"], &[("foo:translate", value)]);
        assert_eq!(gf_rows(&transform.matrix)[3], [1.0, 2.0, 3.0, 1.0]);
        assert_eq!(
            kinds(&transform),
            [&XformErrorKind::OutsideXformOpNamespace]
        );

        let name = XformOpName::parse("!invert!xformOp:rotateZYX:a:b");
        assert_eq!(name.attribute, "xformOp:rotateZYX:a:b");
        assert_eq!(name.kind, Some(XformOpKind::RotateZYX));
        assert!(name.inverse);
    }

    #[test]
    fn inverted_single_axis_scale_negates_like_usd_core() {
        // usd-core 26.11 returns a factor of -3 here, not 1/3.
        let values = [("xformOp:scaleX", real(3.0))];
        let transform = local(&["!invert!xformOp:scaleX"], &values);
        assert_eq!(
            transform.matrix,
            DMat4::from_scale(DVec3::new(-3.0, 1.0, 1.0))
        );
        assert_eq!(
            kinds(&transform),
            [&XformErrorKind::SingleAxisScaleInverseNegates]
        );
    }

    #[test]
    fn problems_read_as_sentences() {
        let transform = local(&["xformOp:translate"], &[]);
        assert_eq!(
            transform.problems[0].to_string(),
            "xform op `xformOp:translate` has no value, so it is ignored"
        );
    }
}
