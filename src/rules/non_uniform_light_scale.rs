//! non-uniform-light-scale: the world transform of a boundable light (RectLight,
//! DiskLight, SphereLight, CylinderLight and types derived from them) turns its shape
//! into one the schema cannot describe: a sphere into an ellipsoid, a disk into an
//! ellipse, a cylinder's cross-section into an ellipse, a rect into a parallelogram
//! (only shear matters there: a rect scaled per axis is still a rect). Some renderers
//! keep one scale for such lights, so they light and normalize differently.
//!
//! Reports the world area under the full transform (what `inputs:normalize` divides
//! by, per the schema) and the area with a uniform scale equal to the largest axis
//! scale (the light's bounds), points at the first op, from the light up through its
//! ancestors, that is not a similarity, and is judged at the default time and every
//! sample time.

use crate::facts::emission::Methods;
use crate::facts::emission::area::{
    cylinder_lateral_area, disk_area, rect_area, singular_values, sphere_area,
};
use crate::facts::light_emission::{
    Family, Input, ShapeInputs, Source, Time, format_number, found_at, xform_op_order,
};
use crate::facts::xform::{XformOpKind, XformOpName};
use crate::lint::{
    Category, Context, DataWriter, Diagnostic, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};
use crate::source::Span;
use crate::value::Value;
use glam::{DMat3, DVec3};

pub const META: &RuleMeta = &RuleMeta {
    id: "non-uniform-light-scale",
    category: Category::Emission,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a non-uniform world scale distorts a boundable light's shape",
    needs: Needs::EachLight,
    options: &[],
    doc: include_str!("../../rules/non-uniform-light-scale.md"),
};

pub struct NonUniformLightScale;

/// Relative tolerance for equal lengths and right angles (f64 transforms of f32 ops).
const TOLERANCE: f64 = 1e-6;

fn orthogonal(a: DVec3, b: DVec3) -> bool {
    a.dot(b).abs() <= TOLERANCE * a.length() * b.length()
}

/// Same length and at right angles: the pair spans a scaled square.
fn similar(a: DVec3, b: DVec3) -> bool {
    let (la, lb) = (a.length(), b.length());
    (la - lb).abs() <= TOLERANCE * la.max(lb) && orthogonal(a, b)
}

fn is_similarity(m: DMat3) -> bool {
    similar(m.x_axis, m.y_axis) && similar(m.y_axis, m.z_axis) && orthogonal(m.x_axis, m.z_axis)
}

/// The larger singular value of the 3x2 matrix [a b].
fn largest_scale(a: DVec3, b: DVec3) -> f64 {
    let (aa, bb, ab) = (a.length_squared(), b.length_squared(), a.dot(b));
    let half_trace = (aa + bb) / 2.0;
    (half_trace + (((aa - bb) / 2.0).powi(2) + ab * ab).sqrt()).sqrt()
}

/// What a transform does to a light's shape, and the two areas a finding reports.
struct Distortion {
    what: &'static str,
    /// The world area under the full transform.
    full: f64,
    /// The area a renderer keeping one scale gets.
    uniform: f64,
    /// How `uniform` is formed: the uniform scale, or None for a rect's same sides.
    uniform_scale: Option<f64>,
    /// The transform's singular values when finding the distortion needed them.
    scales: Option<[f64; 3]>,
}

/// What the transform does to the shape, if it distorts it; `area` is the world area
/// when it is known already.
fn distortion(shape: &ShapeInputs, m: DMat3, area: Option<f64>) -> Option<Distortion> {
    let (x, y, z) = (m.x_axis, m.y_axis, m.z_axis);
    let methods = Methods::default();
    let value = |input: &Input<f64>| input.value;
    let pi = std::f64::consts::PI;
    match shape {
        ShapeInputs::Rect { width, height } if !orthogonal(x, y) => Some(Distortion {
            what: "a sheared world transform makes the rect a parallelogram",
            full: area.unwrap_or_else(|| rect_area(value(width), value(height), m).to_f64()),
            uniform: (value(width) * x.length() * value(height) * y.length()).abs(),
            uniform_scale: None,
            scales: None,
        }),
        ShapeInputs::Disk { radius } if !similar(x, y) => Some(Distortion {
            what: "a non-uniform world scale makes the disk an ellipse",
            full: area.unwrap_or_else(|| disk_area(value(radius), m).to_f64()),
            uniform: pi * (value(radius) * largest_scale(x, y)).powi(2),
            uniform_scale: Some(largest_scale(x, y)),
            scales: None,
        }),
        ShapeInputs::Sphere { radius } if !is_similarity(m) => {
            let scales = singular_values(m);
            Some(Distortion {
                what: "a non-uniform world scale makes the sphere an ellipsoid",
                full: area
                    .unwrap_or_else(|| sphere_area(value(radius), m, methods.ellipsoid).to_f64()),
                uniform: 4.0 * pi * (value(radius) * scales[0]).powi(2),
                uniform_scale: Some(scales[0]),
                scales: Some(scales),
            })
        }
        ShapeInputs::Cylinder { length, radius }
            if !(similar(y, z) && orthogonal(x, y) && orthogonal(x, z)) =>
        {
            Some(Distortion {
                what: "a non-uniform world scale distorts the cylinder's cross-section",
                full: area.unwrap_or_else(|| {
                    cylinder_lateral_area(value(length), value(radius), m, methods.perimeter)
                        .to_f64()
                }),
                uniform: (value(length)
                    * x.length()
                    * 2.0
                    * pi
                    * value(radius)
                    * largest_scale(y, z))
                .abs(),
                uniform_scale: Some(largest_scale(y, z)),
                scales: None,
            })
        }
        _ => None,
    }
}

/// The ops whose values can scale: only these are read.
fn may_scale(kind: XformOpKind) -> bool {
    matches!(
        kind,
        XformOpKind::Scale
            | XformOpKind::ScaleX
            | XformOpKind::ScaleY
            | XformOpKind::ScaleZ
            | XformOpKind::Transform
    )
}

/// Whether one op's value scales unevenly (None: not a scaling op, or no value).
fn op_is_uneven(kind: XformOpKind, value: &Value) -> Option<bool> {
    let close = |a: f64, b: f64| (a.abs() - b.abs()).abs() <= TOLERANCE * a.abs().max(b.abs());
    match kind {
        XformOpKind::Scale => match *value.as_vector()? {
            [a, b, c] => Some(!(close(a, b) && close(b, c))),
            _ => None,
        },
        XformOpKind::ScaleX | XformOpKind::ScaleY | XformOpKind::ScaleZ => {
            Some(!close(value.as_f64()?, 1.0))
        }
        XformOpKind::Transform => match value.as_vector()? {
            rows if rows.len() == 16 => {
                let row = |i: usize| DVec3::new(rows[4 * i], rows[4 * i + 1], rows[4 * i + 2]);
                Some(!is_similarity(DMat3::from_cols(row(0), row(1), row(2))))
            }
            _ => None,
        },
        _ => None,
    }
}

/// The first uneven op from the light up through its ancestors.
fn uneven_op(ctx: &Context, id: usize, time: Time) -> Option<(Source, String)> {
    let mut current = Some(id);
    while let Some(prim_id) = current {
        let prim = ctx.prim(prim_id);
        if ctx.is_a(prim_id, "Xformable") {
            for entry in xform_op_order(ctx.stage, prim).entries() {
                let name = XformOpName::parse(entry);
                let Some(kind) = name.kind.filter(|&kind| may_scale(kind)) else {
                    continue;
                };
                let Some(found) = found_at(ctx.stage, prim, name.attribute, time) else {
                    continue;
                };
                if op_is_uneven(kind, &found.value) == Some(true) {
                    return Some((found.source, name.attribute.to_string()));
                }
            }
        }
        current = prim.parent;
    }
    None
}

impl Rule for NonUniformLightScale {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        let id = light.id;
        if !matches!(
            light.family(),
            Family::Rect | Family::Disk | Family::Sphere | Family::Cylinder
        ) {
            return;
        }
        let prim = ctx.prim(id);
        let mut reported: Vec<Span> = Vec::new();
        for evaluation in light.emissions() {
            let inputs = &evaluation.inputs;
            let time = inputs.time;
            if !inputs.world.is_finite() {
                continue;
            }
            let linear = DMat3::from_mat4(inputs.world);
            // A normalized light's size factor is this area, by the same function of the
            // same inputs and transform (`LightInputs::emission_inputs` takes the default
            // methods, as `distortion` does): it is not computed again.
            let area = (evaluation.emission.as_ref().ok())
                .filter(|_| inputs.normalize.value)
                .map(|emission| emission.size_factor);
            let Some(distortion) = distortion(&inputs.shape, linear, area) else {
                continue;
            };
            let (full, uniform) = (distortion.full, distortion.uniform);
            // A normalized shape collapsed to nothing is normalize-degenerate-size's.
            if full == 0.0 && inputs.normalize.value {
                continue;
            }
            let op = uneven_op(ctx, id, time);
            // An interpolated op is reported at the samples around it instead.
            if op.as_ref().is_some_and(|(source, _)| source.interpolated) {
                continue;
            }
            let Some((layer, span)) = op
                .as_ref()
                .map(|(s, _)| (s.layer, s.span))
                .or_else(|| ctx.prim_site(id))
            else {
                continue;
            };
            if reported.contains(&span) {
                continue;
            }
            reported.push(span);
            // The sphere's were needed to find the distortion.
            let scales = distortion.scales.unwrap_or_else(|| singular_values(linear));
            // Concatenated in one piece, not formatted: this rule reports thousands of
            // lights on a large layer.
            let scale = distortion.uniform_scale.map(format_number);
            let how = match &scale {
                Some(scale) => ["at a uniform scale of ", scale],
                None => ["as a rectangle with the same sides", ""],
            };
            let message = [
                distortion.what,
                ": world area ",
                &format_number(full),
                ", or ",
                &format_number(uniform),
                " ",
                how[0],
                how[1],
                &time.describe(),
            ]
            .concat();
            let mut data = DataWriter::default();
            data.value("op", &op.as_ref().map(|(_, name)| name))
                .numbers("singularValues", &scales)
                .value("time", &time.stage_time())
                .number("uniformScaleArea", uniform)
                .number("worldArea", full);
            let mut d = Diagnostic::new(
                META,
                message,
                layer,
                span,
            )
            .prim(&prim.path)
            .help("scale the light through its size inputs (radius, width, height, length) and keep its transform a rotation with a uniform scale")
            .written_data(data);
            if let Some((_, name)) = &op {
                d = d.property(name);
            }
            out.push(d);
        }
    }
}
