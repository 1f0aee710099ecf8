//! Error against run time for every emission quantity without a closed form.
//!
//! For each method: the worst relative error against mpmath
//! (tools/emission_reference.py) over a sample set, and the mean time per
//! evaluation. Prints the markdown table published in docs/emission.md:
//!
//!     cargo bench --bench emission_methods

#[path = "../tests/support/reference.rs"]
mod reference;

use std::hint::black_box;
use std::time::{Duration, Instant};

use glam::{DMat4, DQuat, DVec3, EulerRot};
use luxlint::facts::emission::area::{ellipse_perimeter, ellipsoid_area};
use luxlint::facts::emission::blackbody::blackbody_rgb;
use luxlint::facts::emission::{
    BlackbodyMethod, EllipsoidAreaMethod, EmissionInputs, LightShape, PerimeterMethod,
    compute_emission,
};
use serde_json::json;

/// Each timing trial runs `evaluate` over all samples until this long has passed.
const TRIAL: Duration = Duration::from_millis(50);
/// Trials per method; the fastest is reported, since the machine is shared and
/// interference only ever adds time.
const TRIALS: usize = 7;

fn nanoseconds_per_eval(samples: usize, mut evaluate: impl FnMut()) -> f64 {
    (0..TRIALS)
        .map(|_| {
            let start = Instant::now();
            let mut rounds = 0u32;
            while start.elapsed() < TRIAL {
                evaluate();
                rounds += 1;
            }
            start.elapsed().as_nanos() as f64 / (f64::from(rounds) * samples as f64)
        })
        .fold(f64::INFINITY, f64::min)
}

fn relative_error(actual: f64, expected: f64) -> f64 {
    if actual == expected {
        0.0
    } else {
        ((actual - expected) / expected).abs()
    }
}

/// b/a from 1 down to 1e-12 (log-spaced), just under 1, and 0.
fn ratios() -> Vec<f64> {
    let mut ratios: Vec<f64> = (0..=120)
        .map(|k| 10f64.powf(-f64::from(k) / 10.0))
        .collect();
    ratios.extend((1..=12).map(|k| 1.0 - 10f64.powi(-k)));
    ratios.push(0.0);
    ratios
}

struct Row {
    quantity: &'static str,
    method: &'static str,
    worst: Option<f64>,
    nanoseconds: f64,
    note: String,
}

fn main() {
    let missing = reference::unavailable();
    if let Some(reason) = &missing {
        eprintln!("errors not measured: {reason}");
    }
    let mut rows = Vec::new();

    // Ellipse perimeter, unit major axis.
    let ratios = ratios();
    let perimeter_refs: Option<Vec<f64>> = missing.is_none().then(|| {
        let requests = ratios
            .iter()
            .map(|b| json!({"op": "perimeter", "a": "1.0", "b": reference::number(*b)}))
            .collect();
        reference::answers(requests)
            .iter()
            .map(|a| reference::parse(&a[0]))
            .collect()
    });
    for method in [
        PerimeterMethod::Agm,
        PerimeterMethod::Carlson,
        PerimeterMethod::RamanujanI,
        PerimeterMethod::RamanujanII,
        PerimeterMethod::GaussKummer { terms: 4 },
        PerimeterMethod::GaussKummer { terms: 16 },
    ] {
        let values: Vec<f64> = ratios
            .iter()
            .map(|b| ellipse_perimeter(1.0, *b, method))
            .collect();
        let worst = perimeter_refs.as_ref().map(|refs| {
            values
                .iter()
                .zip(refs)
                .map(|(v, r)| relative_error(*v, *r))
                .fold(0.0, f64::max)
        });
        let nanoseconds = nanoseconds_per_eval(ratios.len(), || {
            for b in &ratios {
                black_box(ellipse_perimeter(1.0, black_box(*b), method));
            }
        });
        rows.push(Row {
            quantity: "ellipse perimeter",
            method: method.name(),
            worst,
            nanoseconds,
            note: format!("{} ratios b/a in [0, 1]", ratios.len()),
        });
    }

    // Ellipsoid area, unit major axis, 1 >= b >= c.
    let grid: Vec<f64> = (0..=24)
        .map(|k| 10f64.powf(-f64::from(k) / 2.0))
        .chain([0.0])
        .collect();
    let axes: Vec<[f64; 3]> = grid
        .iter()
        .enumerate()
        .flat_map(|(i, b)| grid[i..].iter().map(move |c| [1.0, *b, *c]))
        .collect();
    let ellipsoid_refs: Option<Vec<f64>> = missing.is_none().then(|| {
        let requests = axes
            .iter()
            .map(|a| json!({"op": "ellipsoid", "axes": a.map(reference::number)}))
            .collect();
        reference::answers(requests)
            .iter()
            .map(|a| reference::parse(&a[0]))
            .collect()
    });
    for method in [
        EllipsoidAreaMethod::Carlson,
        EllipsoidAreaMethod::LegendreQuadrature,
        EllipsoidAreaMethod::Thomsen,
    ] {
        let values: Vec<f64> = axes
            .iter()
            .map(|[a, b, c]| ellipsoid_area(*a, *b, *c, method))
            .collect();
        let worst = ellipsoid_refs.as_ref().map(|refs| {
            values
                .iter()
                .zip(refs)
                .map(|(v, r)| relative_error(*v, *r))
                .fold(0.0, f64::max)
        });
        let nanoseconds = nanoseconds_per_eval(axes.len(), || {
            for [a, b, c] in &axes {
                black_box(ellipsoid_area(*a, black_box(*b), *c, method));
            }
        });
        rows.push(Row {
            quantity: "ellipsoid area",
            method: method.name(),
            worst,
            nanoseconds,
            note: format!("{} axis triples, ratios down to 1e-12 and 0", axes.len()),
        });
    }

    // Blackbody colour against Planck x CIE 1931 (1 nm), max-norm relative.
    let kelvins: Vec<f32> = (0..=360).map(|i| 1000.0 + 25.0 * i as f32).collect();
    let planck_refs: Option<Vec<[f64; 3]>> = missing.is_none().then(|| {
        let requests = kelvins
            .iter()
            .map(|k| json!({"op": "planck", "kelvin": reference::number(f64::from(*k))}))
            .collect();
        reference::answers(requests)
            .iter()
            .map(|a| [0, 1, 2].map(|c| reference::parse(&a[c]).max(0.0)))
            .collect()
    });
    for method in [
        BlackbodyMethod::UsdCoreSpline,
        BlackbodyMethod::PlanckCie1931 { step_nm: 1 },
        BlackbodyMethod::PlanckCie1931 { step_nm: 5 },
        BlackbodyMethod::PlanckWyman { step_nm: 1 },
        BlackbodyMethod::PlanckWyman { step_nm: 5 },
    ] {
        let values: Vec<[f64; 3]> = kelvins.iter().map(|k| blackbody_rgb(*k, method)).collect();
        let worst = planck_refs.as_ref().map(|refs| {
            values
                .iter()
                .zip(refs)
                .map(|(v, r)| {
                    let scale = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    (0..3)
                        .map(|c| (v[c] - r[c]).abs() / scale)
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max)
        });
        let nanoseconds = nanoseconds_per_eval(kelvins.len(), || {
            for k in &kelvins {
                black_box(blackbody_rgb(black_box(*k), method));
            }
        });
        let note = if method == BlackbodyMethod::UsdCoreSpline {
            "distance of usd-core's curve from physics; bit-exact vs usd-core".to_string()
        } else {
            format!("{} temperatures 1000..10000 K, max-norm", kelvins.len())
        };
        rows.push(Row {
            quantity: "blackbody RGB",
            method: method.name(),
            worst,
            nanoseconds,
            note,
        });
    }

    // End to end: a normalized, sheared sphere light with colour temperature.
    let mut inputs = EmissionInputs::new(LightShape::Sphere { radius: 0.5 });
    inputs.normalize = true;
    inputs.enable_color_temperature = true;
    inputs.color_temperature = 3200.0;
    inputs.world = DMat4::from_scale_rotation_translation(
        DVec3::new(3.0, 0.5, 1.0),
        DQuat::from_euler(EulerRot::XYZ, 0.3, 0.2, 0.1),
        DVec3::ZERO,
    );
    let nanoseconds = nanoseconds_per_eval(1, || {
        black_box(compute_emission(black_box(&inputs)).ok());
    });
    rows.push(Row {
        quantity: "compute_emission",
        method: "defaults, SphereLight",
        worst: None,
        nanoseconds,
        note: "normalize + colorTemperature on, rotated non-uniform scale".into(),
    });

    println!("| quantity | method | worst rel. error | ns/eval | sample |");
    println!("|---|---|---|---|---|");
    for row in rows {
        let worst = row.worst.map_or("n/a".to_string(), |w| format!("{w:.2e}"));
        println!(
            "| {} | {} | {} | {:.0} | {} |",
            row.quantity, row.method, worst, row.nanoseconds, row.note
        );
    }
}
