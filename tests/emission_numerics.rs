//! Emission numerics against independent references: usd-core for the
//! blackbody curve, mpmath (tools/emission_reference.py) for everything else.
//! Each test skips with a printed reason when its oracle is missing.

#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/reference.rs"]
mod reference;

use std::io::Write;
use std::process::{Command, Stdio};

use glam::{DMat3, DMat4, DQuat, DVec3, EulerRot};
use luxlint::facts::emission::area::{ellipse_perimeter, ellipsoid_area};
use luxlint::facts::emission::blackbody::{blackbody_rgb, planck_rgb_unclamped, usd_core_spline};
use luxlint::facts::emission::{
    BlackbodyMethod, EllipsoidAreaMethod, EmissionInputs, Factor, LightShape, MeshGeometry,
    PerimeterMethod, Range, compute_emission,
};
use serde_json::{Value, json};

fn skip_without_mpmath(test: &str) -> bool {
    if let Some(reason) = reference::unavailable() {
        cross_check::skip(test, &reason);
        return true;
    }
    false
}

fn relative_error(actual: f64, expected: f64) -> f64 {
    if actual == expected {
        return 0.0;
    }
    ((actual - expected) / expected).abs()
}

/// Temperatures across the valid range plus clamped ones (never NaN: usd-core
/// indexes its table with it, which is undefined behaviour).
fn temperatures() -> Vec<f32> {
    let mut kelvins: Vec<f32> = (0..=1300).map(|i| 1000.0 + i as f32 * 6.93).collect();
    kelvins.extend([
        f32::NEG_INFINITY,
        -1e30,
        -1.0,
        0.0,
        500.0,
        999.99,
        1000.0,
        1300.0,
        6500.0,
        10000.0,
        10000.01,
        12000.0,
        1e30,
        f32::MAX,
        f32::INFINITY,
    ]);
    kelvins
}

#[test]
fn blackbody_spline_matches_usd_core_everywhere_including_clamping() {
    const PROGRAM: &str = "import json, sys\n\
        from pxr import UsdLux\n\
        kelvins = [float(k) for k in json.load(sys.stdin)]\n\
        print(json.dumps([[repr(c) for c in UsdLux.BlackbodyTemperatureAsRgb(k)] for k in kelvins]))";
    let kelvins = temperatures();
    let child = Command::new("python3")
        .args(["-c", PROGRAM])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(mut child) = child else {
        cross_check::skip("blackbody vs usd-core", "python3 cannot be started");
        return;
    };
    let request: Vec<String> = kelvins.iter().map(|k| format!("{k:?}")).collect();
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(json!(request).to_string().as_bytes())
        .expect("written");
    let output = child.wait_with_output().expect("python3 finishes");
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let why = stderr
            .lines()
            .last()
            .unwrap_or("usd-core (pxr) is not usable");
        cross_check::skip("blackbody vs usd-core", why);
        return;
    }
    let expected: Vec<Vec<String>> = serde_json::from_slice(&output.stdout).expect("JSON");
    let mut worst = 0.0f64;
    let mut bit_exact = 0;
    for (kelvin, usd) in kelvins.iter().zip(&expected) {
        let ours = usd_core_spline(*kelvin);
        let theirs: Vec<f32> = usd
            .iter()
            .map(|c| c.parse::<f64>().unwrap_or(f64::NAN) as f32)
            .collect();
        for channel in 0..3 {
            let difference = (f64::from(ours[channel]) - f64::from(theirs[channel])).abs();
            assert!(
                difference <= 1e-6,
                "{kelvin} K channel {channel}: ours {} usd-core {}",
                ours[channel],
                theirs[channel]
            );
            worst = worst.max(difference);
        }
        bit_exact += usize::from(
            ours.iter()
                .zip(&theirs)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
        );
    }
    eprintln!(
        "blackbody vs usd-core: {} temperatures, worst |difference| {worst:e}, {bit_exact} bit-exact",
        kelvins.len()
    );
    // 6500 K is not white in usd-core: it is normalised to unit luminance.
    let d65 = usd_core_spline(6500.0);
    assert!(
        (d65[0] - 1.043).abs() < 1e-3
            && (d65[1] - 0.984).abs() < 1e-3
            && (d65[2] - 1.035).abs() < 1e-3
    );
}

#[test]
fn physical_blackbody_matches_mpmath_planck_integral() {
    if skip_without_mpmath("physical blackbody") {
        return;
    }
    let kelvins: Vec<f32> = (0..=36)
        .map(|i| 1000.0 + 250.0 * i as f32)
        .chain([1234.5, 6504.0, 500.0, 20000.0])
        .collect();
    let requests = kelvins
        .iter()
        .map(|k| json!({"op": "planck", "kelvin": reference::number(f64::from(*k))}))
        .collect();
    let answers = reference::answers(requests);
    let mut worst_usd = 0.0f64;
    for (kelvin, answer) in kelvins.iter().zip(&answers) {
        let expected: Vec<f64> = answer
            .as_array()
            .expect("rgb")
            .iter()
            .map(reference::parse)
            .collect();
        let ours = planck_rgb_unclamped(*kelvin, 1);
        let scale = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for channel in 0..3 {
            let error = (ours[channel] - expected[channel]).abs() / scale;
            assert!(
                error < 1e-13,
                "{kelvin} K channel {channel}: {} vs {}",
                ours[channel],
                expected[channel]
            );
        }
        // The approximations stay close to the physics too, within their known accuracy.
        let clamped: Vec<f64> = expected.iter().map(|v| v.max(0.0)).collect();
        for (method, bound) in [
            (BlackbodyMethod::PlanckCie1931 { step_nm: 5 }, 1e-3),
            (BlackbodyMethod::PlanckWyman { step_nm: 1 }, 0.1),
        ] {
            let approximate = blackbody_rgb(*kelvin, method);
            for channel in 0..3 {
                let error = (approximate[channel] - clamped[channel]).abs() / scale;
                assert!(
                    error < bound,
                    "{method:?} at {kelvin} K: {approximate:?} vs {clamped:?}"
                );
            }
        }
        let usd = usd_core_spline(*kelvin);
        for channel in 0..3 {
            worst_usd = worst_usd.max((f64::from(usd[channel]) - clamped[channel]).abs() / scale);
        }
    }
    eprintln!(
        "usd-core spline vs Planck x CIE 1931: worst max-norm relative distance {worst_usd:.3e}"
    );
    assert!(
        worst_usd < 0.2,
        "usd-core's curve is a blackbody curve, not something else"
    );
}

#[test]
fn ellipse_perimeters_match_mpmath() {
    if skip_without_mpmath("ellipse perimeters") {
        return;
    }
    let ratios = [
        1.0, 0.999_999, 0.99, 0.9, 0.5, 0.1, 1e-2, 1e-4, 1e-8, 1e-12, 1e-200, 0.0,
    ];
    let scales = [1.0, 3.7e-20, 6.1e25];
    let cases: Vec<(f64, f64)> = scales
        .iter()
        .flat_map(|s| ratios.iter().map(move |r| (*s, s * r)))
        .collect();
    let requests = cases
        .iter()
        .map(|(a, b)| json!({"op": "perimeter", "a": reference::number(*a), "b": reference::number(*b)}))
        .collect();
    let answers = reference::answers(requests);
    for (method, bound) in [
        (PerimeterMethod::Agm, 1e-13),
        (PerimeterMethod::Carlson, 1e-14),
        (PerimeterMethod::RamanujanII, 4.1e-4),
        (PerimeterMethod::RamanujanI, 5e-3),
        (PerimeterMethod::GaussKummer { terms: 16 }, 5e-3),
    ] {
        for ((a, b), answer) in cases.iter().zip(&answers) {
            let expected = reference::parse(&answer[0]);
            let error = relative_error(ellipse_perimeter(*a, *b, method), expected);
            assert!(error <= bound, "{method:?} a={a:e} b={b:e}: rel {error:e}");
            // Swapped axes are the same ellipse.
            assert_eq!(
                ellipse_perimeter(*a, *b, method),
                ellipse_perimeter(*b, *a, method)
            );
        }
    }
}

#[test]
fn ellipsoid_areas_match_mpmath() {
    if skip_without_mpmath("ellipsoid areas") {
        return;
    }
    let ratios = [1.0, 0.9, 0.5, 1e-2, 1e-6, 1e-12, 1e-200, 0.0];
    let mut cases = Vec::new();
    for (i, b) in ratios.iter().enumerate() {
        for c in &ratios[i..] {
            cases.push([1.0, *b, *c]);
            cases.push([2.5e-30 * c, 2.5e-30, 2.5e-30 * b]);
        }
    }
    let requests = cases
        .iter()
        .map(|axes| json!({"op": "ellipsoid", "axes": axes.map(reference::number)}))
        .collect();
    let answers = reference::answers(requests);
    for (method, bound) in [
        (EllipsoidAreaMethod::Carlson, 1e-14),
        (EllipsoidAreaMethod::LegendreQuadrature, 1e-9),
        (EllipsoidAreaMethod::Thomsen, 1.1e-2),
    ] {
        for (axes, answer) in cases.iter().zip(&answers) {
            let expected = reference::parse(&answer[0]);
            let actual = ellipsoid_area(axes[0], axes[1], axes[2], method);
            let error = relative_error(actual, expected);
            assert!(
                error <= bound,
                "{method:?} {axes:?}: {actual:e} vs {expected:e}, rel {error:e}"
            );
        }
    }
}

/// A general matrix: translate · rotate · shear · non-uniform scale.
fn sheared(scale: DVec3) -> DMat4 {
    let shear = DMat3::from_cols(
        DVec3::new(1.0, 0.3, -0.2),
        DVec3::new(0.0, 1.0, 0.7),
        DVec3::new(0.0, 0.0, 1.0),
    );
    let rotation = DMat3::from_quat(DQuat::from_euler(EulerRot::XYZ, 0.4, -1.2, 2.9));
    DMat4::from_translation(DVec3::new(1e6, -3.0, 2.0))
        * DMat4::from_mat3(rotation * shear * DMat3::from_diagonal(scale))
}

fn rotated(scale: DVec3) -> DMat4 {
    DMat4::from_scale_rotation_translation(
        scale,
        DQuat::from_euler(EulerRot::ZYX, 0.7, 0.2, -1.9),
        DVec3::new(5.0, 0.0, -7.0),
    )
}

/// A size-factor case: what luxlint gets, and what the reference gets.
struct SizeCase {
    label: &'static str,
    shape: LightShape<'static>,
    world: DMat4,
    request: Value,
}

const MESH_POINTS: [[f64; 3]; 9] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [1.0, 1.0, 0.0],
    [2.0, 0.0, 0.5],
    [2.0, 1.0, -0.5],
    [0.5, 2.0, 0.0],
    [-1.0, 1.5, 0.0],
    [-0.5, 0.5, 0.0],
];
// A triangle, a planar quad, a twisted (non-planar) quad and a pentagon.
const MESH_COUNTS: [i64; 4] = [3, 4, 4, 5];
const MESH_INDICES: [i64; 16] = [0, 1, 2, 0, 1, 3, 2, 1, 4, 5, 3, 2, 3, 6, 7, 8];

fn size_cases() -> Vec<SizeCase> {
    let mut cases = Vec::new();
    let mut push = |label, shape: LightShape<'static>, world: DMat4, fields: Value| {
        let mut request = json!({"op": "size_factor", "matrix": reference::matrix(world)});
        if let (Some(target), Some(source)) = (request.as_object_mut(), fields.as_object()) {
            target.extend(source.clone());
        }
        cases.push(SizeCase {
            label,
            shape,
            world,
            request,
        });
    };
    let n = reference::number;
    for (label, world) in [
        ("identity", DMat4::IDENTITY),
        ("sheared", sheared(DVec3::new(2.0, 0.5, 3.0))),
        ("rotated non-uniform", rotated(DVec3::new(1.0, 4.0, 0.25))),
        (
            "axis ratio 1e12 (needle)",
            rotated(DVec3::new(1e12, 1.0, 1.0)),
        ),
        (
            "axis ratio 1e12 (pancake)",
            rotated(DVec3::new(1.0, 1.0, 1e-12)),
        ),
        ("scale 0 on X", rotated(DVec3::new(0.0, 2.0, 3.0))),
        ("scale 0 on Z", rotated(DVec3::new(2.0, 3.0, 0.0))),
        (
            "det 1e-300 uniform",
            DMat4::from_scale(DVec3::splat(1e-100)),
        ),
        ("det 1e-300 one axis", sheared(DVec3::new(1.0, 1.0, 1e-300))),
        ("scale 1e300", rotated(DVec3::splat(1e300))),
    ] {
        push(
            label,
            LightShape::Rect {
                width: 2.0,
                height: 3.0,
            },
            world,
            json!({"shape": "rect", "width": n(2.0), "height": n(3.0)}),
        );
        push(
            label,
            LightShape::Disk { radius: 0.5 },
            world,
            json!({"shape": "disk", "radius": n(0.5)}),
        );
        push(
            label,
            LightShape::Sphere { radius: 0.5 },
            world,
            json!({"shape": "sphere", "radius": n(0.5)}),
        );
        push(
            label,
            LightShape::Cylinder {
                length: 2.0,
                radius: 0.25,
            },
            world,
            json!({"shape": "cylinder", "length": n(2.0), "radius": n(0.25)}),
        );
        push(
            label,
            LightShape::Mesh(MeshGeometry {
                points: &MESH_POINTS,
                face_vertex_counts: &MESH_COUNTS,
                face_vertex_indices: &MESH_INDICES,
            }),
            world,
            json!({"shape": "mesh", "points": MESH_POINTS.map(|p| p.map(n)), "counts": MESH_COUNTS,
                "indices": MESH_INDICES}),
        );
    }
    for radius in [1e-30f32, 1e30] {
        let radius = f64::from(radius);
        for (label, world) in [
            ("radius extreme", DMat4::IDENTITY),
            ("radius extreme, scale 1e300", rotated(DVec3::splat(1e300))),
        ] {
            push(
                label,
                LightShape::Sphere { radius },
                world,
                json!({"shape": "sphere", "radius": n(radius)}),
            );
            push(
                label,
                LightShape::Disk { radius },
                world,
                json!({"shape": "disk", "radius": n(radius)}),
            );
            push(
                label,
                LightShape::Cylinder {
                    length: radius,
                    radius,
                },
                world,
                json!({"shape": "cylinder", "length": n(radius), "radius": n(radius)}),
            );
        }
    }
    for angle in [
        0.53f32, 1e-20, 1e-45, 90.0, 180.0, 270.0, 359.99, 400.0, -1.0, 0.0,
    ] {
        let angle = f64::from(angle);
        push(
            "distant",
            LightShape::Distant {
                angle_degrees: angle,
            },
            DMat4::IDENTITY,
            json!({"shape": "distant", "angle": n(angle)}),
        );
    }
    cases
}

#[test]
fn size_factors_match_mpmath_under_full_transforms() {
    if skip_without_mpmath("size factors") {
        return;
    }
    let cases = size_cases();
    let answers = reference::answers(cases.iter().map(|c| c.request.clone()).collect());
    for (case, answer) in cases.iter().zip(&answers) {
        let mut inputs = EmissionInputs::new(case.shape);
        inputs.normalize = true;
        inputs.world = case.world;
        let emission = compute_emission(&inputs).expect("valid mesh");
        let expected = reference::parse(&answer["log2"]);
        let actual = emission.factors.size_factor;
        let shape = &case.request["shape"];
        if expected.is_infinite() || actual.is_infinite() {
            assert_eq!(actual, expected, "{} {shape}", case.label);
            continue;
        }
        let tolerance = 1e-12 * expected.abs().max(1.0);
        assert!(
            (actual - expected).abs() <= tolerance,
            "{} {shape}: log2 size {actual} vs {expected}",
            case.label
        );
    }
    eprintln!("{} size factors agree with mpmath", cases.len());
}

#[test]
fn cylinder_reduction_agrees_with_surface_integral() {
    if skip_without_mpmath("cylinder surface integral") {
        return;
    }
    // The reference integrates |∂r/∂x × ∂r/∂θ| directly for this sheared cylinder.
    let world = sheared(DVec3::new(1.5, 0.4, 2.0));
    let request = json!({"op": "size_factor", "shape": "cylinder", "length": "1.0", "radius": "0.5",
        "matrix": reference::matrix(world), "cross_check": true});
    let answer = &reference::answers(vec![request])[0];
    let mut inputs = EmissionInputs::new(LightShape::Cylinder {
        length: 1.0,
        radius: 0.5,
    });
    inputs.normalize = true;
    inputs.world = world;
    let ours = compute_emission(&inputs)
        .expect("no mesh")
        .factors
        .size_factor;
    let integral = reference::parse(&answer["quadrature_log2"]);
    assert!((ours - integral).abs() < 1e-13, "{ours} vs {integral}");
}

/// An extreme-input case for the full product.
struct ExtremeCase {
    label: &'static str,
    inputs: EmissionInputs<'static>,
    request: Value,
}

fn extreme_cases() -> Vec<ExtremeCase> {
    let n = reference::number;
    let f32_of = |value: f64| f64::from(value as f32);
    let mut cases = Vec::new();
    let mut push = |label,
                    intensity: f64,
                    exposure: f64,
                    color: [f64; 3],
                    size: Option<(LightShape<'static>, DMat4, Value)>| {
        let (intensity, exposure, color) = (f32_of(intensity), f32_of(exposure), color.map(f32_of));
        let mut inputs = EmissionInputs::new(LightShape::Unsized);
        inputs.intensity = intensity;
        inputs.exposure = exposure;
        inputs.color = color;
        let mut request = json!({"op": "emission", "intensity": n(intensity), "exposure": n(exposure),
            "color": color.map(n)});
        if let Some((shape, world, mut fields)) = size {
            inputs.shape = shape;
            inputs.world = world;
            inputs.normalize = true;
            fields["op"] = json!("size_factor");
            fields["matrix"] = reference::matrix(world);
            request["size"] = fields;
        }
        cases.push(ExtremeCase {
            label,
            inputs,
            request,
        });
    };
    let one = [1.0; 3];
    let sphere = |radius: f64, world: DMat4| {
        let radius = f32_of(radius);
        Some((
            LightShape::Sphere { radius },
            world,
            json!({"shape": "sphere", "radius": n(radius)}),
        ))
    };
    let distant = |angle: f64| {
        let angle = f32_of(angle);
        Some((
            LightShape::Distant {
                angle_degrees: angle,
            },
            DMat4::IDENTITY,
            json!({"shape": "distant", "angle": n(angle)}),
        ))
    };
    let rect = |world: DMat4| {
        Some((
            LightShape::Rect {
                width: 1.0,
                height: 1.0,
            },
            world,
            json!({"shape": "rect", "width": "1.0", "height": "1.0"}),
        ))
    };
    push("plain", 3.0, 1.5, [0.2, 0.5, 1.0], None);
    push("intensity inf", f64::INFINITY, 0.0, one, None);
    push("intensity nan", f64::NAN, 0.0, one, None);
    push("exposure nan", 1.0, f64::NAN, one, None);
    push("color nan in green", 1.0, 0.0, [1.0, f64::NAN, 1.0], None);
    push("exposure +1000", 1.0, 1000.0, one, None);
    push("exposure -1000", 1.0, -1000.0, one, None);
    push("exposure +1000 past f64", 1e30, 1000.0, one, None);
    push(
        "exposure inf times zero intensity",
        0.0,
        f64::INFINITY,
        one,
        None,
    );
    push("exposure -inf", 1.0, f64::NEG_INFINITY, one, None);
    push("intensity 1e-42 (denormal)", 1e-42, 0.0, one, None);
    push(
        "intensity 1e-42 lifted by exposure",
        1e-42,
        100.0,
        one,
        None,
    );
    push(
        "intensity f32 max, exposure 1",
        f64::from(f32::MAX),
        1.0,
        one,
        None,
    );
    push(
        "intensity just under f32 overflow",
        f64::from(f32::MAX),
        0.0,
        one,
        None,
    );
    push("negative intensity", -5.0, 0.0, [1.0, -2.0, 0.0], None);
    push(
        "radius 1e-30",
        1.0,
        0.0,
        one,
        sphere(1e-30, DMat4::IDENTITY),
    );
    push("radius 1e30", 1.0, 0.0, one, sphere(1e30, DMat4::IDENTITY));
    push(
        "radius 1e30 scale 1e300",
        1.0,
        0.0,
        one,
        sphere(1e30, rotated(DVec3::splat(1e300))),
    );
    push(
        "sphere det 1e-300",
        1.0,
        0.0,
        one,
        sphere(0.5, DMat4::from_scale(DVec3::splat(1e-100))),
    );
    push(
        "sphere axis ratio 1e12",
        1.0,
        0.0,
        one,
        sphere(0.5, rotated(DVec3::new(1e12, 1.0, 1.0))),
    );
    push(
        "rect scale 0",
        1.0,
        0.0,
        one,
        rect(rotated(DVec3::new(1.0, 0.0, 1.0))),
    );
    push(
        "rect scale 0, intensity 0",
        0.0,
        0.0,
        one,
        rect(rotated(DVec3::new(1.0, 0.0, 1.0))),
    );
    push("distant angle 1e-20", 1.0, 0.0, one, distant(1e-20));
    push(
        "distant angle 1e-20 with exposure -40",
        1.0,
        -40.0,
        one,
        distant(1e-20),
    );
    push("distant angle 359.99", 1.0, 0.0, one, distant(359.99));
    push("distant angle inf", 1.0, 0.0, one, distant(f64::INFINITY));
    cases
}

fn range_name(range: Range) -> (&'static str, String) {
    let factor = |factor: Factor| match factor {
        Factor::Intensity => "intensity",
        Factor::Exposure => "exposure",
        Factor::Color => "color",
        Factor::ColorTemperature => "color_temperature",
        Factor::SizeFactor => "size_factor",
    };
    match range {
        Range::Normal => ("normal", String::new()),
        Range::Overflow { factor: f } => ("overflow", factor(f).into()),
        Range::Denormal { factor: f } => ("denormal", factor(f).into()),
        Range::Underflow { factor: f } => ("underflow", factor(f).into()),
        Range::Zero { factor: f } => ("zero", factor(f).into()),
        Range::Nan { factor: f } => ("nan", factor(f).into()),
        Range::Indeterminate {
            infinite,
            vanishing,
        } => (
            "indeterminate",
            format!("{}/{}", factor(infinite), factor(vanishing)),
        ),
    }
}

fn check_channel(
    label: &str,
    channel: usize,
    emission: &luxlint::facts::emission::Emission,
    expected: &Value,
) {
    let (range, factor) = range_name(emission.channels[channel].range);
    assert_eq!(
        (range, factor.as_str()),
        (
            expected["range"].as_str().unwrap_or(""),
            expected["factor"].as_str().unwrap_or("")
        ),
        "{label} channel {channel}: classification"
    );
    let log2 = reference::parse(&expected["log2"]);
    let ours = emission.log2[channel];
    if log2.is_finite() {
        assert!(
            (ours - log2).abs() <= 1e-12 * log2.abs().max(1.0),
            "{label} channel {channel}: log2 {ours} vs {log2}"
        );
        let sign = expected["sign"].as_i64().unwrap_or(0) as f64;
        let value = emission.rgb[channel];
        assert_eq!(
            value.signum(),
            sign,
            "{label} channel {channel}: sign of {value}"
        );
        // rgb is the f64 rounding of the same value: inf only past f64's range.
        assert_eq!(
            value.is_infinite(),
            log2 >= 1024.0,
            "{label} channel {channel}: {value} vs 2^{log2}"
        );
    } else {
        assert!(
            ours.is_nan() && log2.is_nan() || ours == log2,
            "{label} channel {channel}: log2 {ours} vs {log2}"
        );
    }
}

#[test]
fn extreme_inputs_classify_like_mpmath() {
    if skip_without_mpmath("extreme inputs") {
        return;
    }
    let cases = extreme_cases();
    let answers = reference::answers(cases.iter().map(|c| c.request.clone()).collect());
    for (case, answer) in cases.iter().zip(&answers) {
        let emission = compute_emission(&case.inputs).expect("no mesh");
        for channel in 0..3 {
            check_channel(case.label, channel, &emission, &answer[channel]);
            let negative = emission.channels[channel].negative;
            assert_eq!(
                negative.contains(Factor::Intensity),
                case.inputs.intensity < 0.0,
                "{}",
                case.label
            );
            assert_eq!(
                negative.contains(Factor::Color),
                case.inputs.color[channel] < 0.0,
                "{}",
                case.label
            );
        }
    }
    eprintln!("{} extreme cases classified like mpmath", cases.len());
}

#[test]
fn color_temperature_zero_channel_matches_usd_core() {
    if skip_without_mpmath("color temperature in the product") {
        return;
    }
    let mut inputs = EmissionInputs::new(LightShape::Unsized);
    inputs.enable_color_temperature = true;
    for kelvin in [1000.0f32, 1900.0, 6500.0, 9999.0] {
        inputs.color_temperature = f64::from(kelvin);
        let request = json!({"op": "emission", "intensity": "1.0", "exposure": "0.0",
            "color": ["1.0", "1.0", "1.0"], "kelvin": reference::number(f64::from(kelvin))});
        let answer = &reference::answers(vec![request])[0];
        if let Some(reason) = answer.get("skip") {
            cross_check::skip("color temperature in the product", &reason.to_string());
            return;
        }
        let emission = compute_emission(&inputs).expect("no mesh");
        for channel in 0..3 {
            check_channel("color temperature", channel, &emission, &answer[channel]);
        }
    }
}

#[test]
fn nan_color_temperature_is_reported_not_indexed() {
    // usd-core's behaviour is undefined here, so the spec is ours: NaN, blamed on the temperature.
    let mut inputs = EmissionInputs::new(LightShape::Unsized);
    inputs.enable_color_temperature = true;
    inputs.color_temperature = f64::NAN;
    let emission = compute_emission(&inputs).expect("no mesh");
    for channel in emission.channels {
        assert_eq!(
            channel.range,
            Range::Nan {
                factor: Factor::ColorTemperature
            }
        );
    }
    inputs.enable_color_temperature = false;
    assert_eq!(compute_emission(&inputs).expect("no mesh").rgb, [1.0; 3]);
}
