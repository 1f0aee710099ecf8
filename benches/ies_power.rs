//! Relative error and time per evaluation of each IES power method.
//!
//!     cargo bench --bench ies_power              # print the table
//!     cargo bench --bench ies_power -- --write-docs   # also replace it in docs/ies.md
//!
//! Errors are against two references: the integral of the profile's bilinear interpolant
//! by mpmath (`tools/ies_power_reference.py`, what the methods approximate), and the
//! closed-form power of the intensity the profile was sampled from (what a perfect file
//! would give). Times are the fastest of several batches (the machine is shared).

#[path = "../tests/support/ies_reference.rs"]
mod ies_reference;

use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use luxlint::ies::{IesProfile, PowerMethod, parse};

const BEGIN: &str = "<!-- ies_power:begin -->";
const END: &str = "<!-- ies_power:end -->";

struct Case {
    name: String,
    profile: IesProfile,
    /// The power of the closed-form intensity the file samples.
    analytic: f64,
}

fn corpus(name: &str, analytic: f64) -> Result<Case, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus/ies")
        .join(name);
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let profile = parse(&bytes).map_err(|e| format!("{name}: {e}"))?;
    Ok(Case {
        name: name.to_owned(),
        profile,
        analytic,
    })
}

/// A type C cos^4 downlight modulated by (1 + cos(H) / 2) over 0..360: power 400 pi
/// (the modulation integrates to zero), on a grid of the given steps.
fn synthetic(vertical_step: f64, horizontal_step: f64) -> Result<Case, String> {
    let steps = |range: f64, step: f64| (range / step).round() as usize;
    let vertical: Vec<f64> = (0..=steps(90.0, vertical_step))
        .map(|i| i as f64 * vertical_step)
        .collect();
    let horizontal: Vec<f64> = (0..=steps(360.0, horizontal_step))
        .map(|i| i as f64 * horizontal_step)
        .collect();
    let join = |values: &mut dyn Iterator<Item = f64>| {
        values
            .map(|v| format!("{v:.6}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut text = format!(
        "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 {} {} 1 2 0 0 0\n1 1 0\n{}\n{}\n",
        vertical.len(),
        horizontal.len(),
        join(&mut vertical.iter().copied()),
        join(&mut horizontal.iter().copied())
    );
    for h in &horizontal {
        let modulation = 1.0 + 0.5 * h.to_radians().cos();
        let column = vertical
            .iter()
            .map(|v| 1000.0 * modulation * v.to_radians().cos().max(0.0).powi(4));
        text.push_str(&join(&mut column.into_iter()));
        text.push('\n');
    }
    let profile = parse(text.as_bytes()).map_err(|e| format!("synthetic: {e}"))?;
    Ok(Case {
        name: format!("cos^4 (1 + cos H / 2), {vertical_step} x {horizontal_step} deg"),
        profile,
        analytic: 400.0 * PI,
    })
}

/// Nanoseconds per call: the fastest of 7 batches of at least 20 ms each.
fn nanoseconds_per_call(mut call: impl FnMut()) -> f64 {
    let mut iterations = 1u32;
    loop {
        let start = Instant::now();
        for _ in 0..iterations {
            call();
        }
        if start.elapsed() >= Duration::from_millis(20) || iterations >= 1 << 24 {
            break;
        }
        iterations *= 2;
    }
    (0..7)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..iterations {
                call();
            }
            start.elapsed().as_nanos() as f64 / f64::from(iterations)
        })
        .fold(f64::INFINITY, f64::min)
}

fn relative(value: f64, reference: f64) -> f64 {
    ((value - reference) / reference).abs()
}

fn run() -> Result<String, String> {
    let cases = [
        corpus("downlight.ies", 2.0 * PI * 1000.0 / 5.0)?,
        corpus("uplight.ies", 2.0 * PI * 800.0 / 3.0)?,
        corpus("sideways.ies", 2.0 * PI * 1000.0 * 32.0 / 35.0)?,
        corpus("asymmetric.ies", 600.0 * PI)?,
        corpus("type_b_flood.ies", 2.0 * PI * 1000.0 / 3.0)?,
        synthetic(5.0, 22.5)?,
        synthetic(0.5, 2.5)?,
    ];
    let profiles: Vec<&IesProfile> = cases.iter().map(|c| &c.profile).collect();
    let references = ies_reference::mpmath_powers(&profiles)?;

    let mut table = String::from(
        "| profile | grid (V x H) | method | ns / evaluation | error vs interpolant (mpmath) | error vs analytic |\n\
         |---|---|---|---:|---:|---:|\n",
    );
    for (case, reference) in cases.iter().zip(references) {
        let grid = format!(
            "{} x {}",
            case.profile.vertical_angles().len(),
            case.profile.horizontal_angles().len()
        );
        for method in PowerMethod::ALL {
            let value = case.profile.power(method);
            let nanoseconds = nanoseconds_per_call(|| {
                black_box(black_box(&case.profile).power(black_box(method)));
            });
            table.push_str(&format!(
                "| {} | {grid} | {} | {nanoseconds:.0} | {:.1e} | {:.1e} |\n",
                case.name,
                method.name(),
                relative(value, reference),
                relative(value, case.analytic),
            ));
        }
    }
    Ok(table)
}

fn write_docs(table: &str) -> Result<(), String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/ies.md");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (Some(begin), Some(end)) = (text.find(BEGIN), text.find(END)) else {
        return Err(format!(
            "{} lacks the {BEGIN} / {END} markers",
            path.display()
        ));
    };
    let updated = format!("{}{BEGIN}\n{table}{}", &text[..begin], &text[end..]);
    std::fs::write(&path, updated).map_err(|e| format!("{}: {e}", path.display()))
}

fn main() {
    let write = std::env::args().any(|a| a == "--write-docs");
    let result = run().and_then(|table| {
        print!("{table}");
        if write { write_docs(&table) } else { Ok(()) }
    });
    if let Err(reason) = result {
        eprintln!("ies_power: {reason}");
        std::process::exit(1);
    }
}
