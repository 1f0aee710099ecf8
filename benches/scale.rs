//! `luxlint check` on layers that are large in one dimension at a time (50,000 siblings,
//! 50,000 properties, 30,000 targets, a 1,000-layer reference chain, ...), against
//! usd-core opening and validating the same layer: a linear search per item turns such a
//! shape quadratic, and shows up here as a ratio far below the others.
//!
//! `cargo bench --bench scale`. The layers are written by `tools/gen_scale_layers.py` into
//! `bench-data/scale/` on the first run. luxlint is timed from spawn to exit in the json
//! format (best of `$LUXLINT_BENCH_RUNS`, default 3) and once in the full format (which
//! renders a snippet per finding); usd-core's `validate_lux` whole process (python3,
//! `import pxr`, Stage open, usdLuxValidators and AttributeTypeMismatch) by
//! `tools/bench_usdcore.py`, cached in `bench-data/usdcore-scale-baseline.jsonl`.

// Each bench uses only part of the shared helpers.
#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use serde_json::Value as Json;

const LUXLINT: &str = env!("CARGO_BIN_EXE_luxlint");

/// One generated shape.
struct Shape {
    name: String,
    path: PathBuf,
    what: String,
}

fn generate(dir: &Path) -> Result<Vec<Shape>, String> {
    let output = Command::new("python3")
        .arg(common::repo_root().join("tools/gen_scale_layers.py"))
        .arg(dir)
        .output()
        .map_err(|error| format!("cannot run python3 for the layer generator: {error}"))?;
    if !output.status.success() {
        return Err(format!(
            "tools/gen_scale_layers.py failed: {}",
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(|line| {
            let json: Json = serde_json::from_str(line).map_err(|e| format!("{line}: {e}"))?;
            let field = |key: &str| json[key].as_str().unwrap_or_default().to_owned();
            Ok(Shape {
                name: field("name"),
                path: PathBuf::from(field("path")),
                what: field("what"),
            })
        })
        .collect()
}

/// The best (by wall) of `runs` runs of `luxlint check PATH --format FORMAT`.
fn measure(
    path: &Path,
    format: &str,
    runs: usize,
    scratch: &Path,
) -> Result<common::Measured, String> {
    let mut best: Option<common::Measured> = None;
    for _ in 0..runs {
        let mut command = Command::new(LUXLINT);
        command.arg("check").arg(path).args(["--format", format]);
        let measured = common::run_measured(&mut command, scratch)?;
        if !matches!(measured.exit_code, Some(0 | 1)) {
            return Err(format!(
                "luxlint check {} --format {format} exited with {:?}: {}",
                path.display(),
                measured.exit_code,
                measured.stderr.lines().next().unwrap_or("")
            ));
        }
        if best.as_ref().is_none_or(|b| measured.wall < b.wall) {
            best = Some(measured);
        }
    }
    best.ok_or_else(|| "no runs".to_owned())
}

fn bench() -> Result<(), String> {
    let runs = common::env_count("LUXLINT_BENCH_RUNS", 3);
    let data = common::data_dir();
    let scratch = data.join("tmp");
    let shapes = generate(&data.join("scale"))?;
    let usdcore = match common::usdcore_missing() {
        Some(reason) => {
            eprintln!("usd-core columns skipped: {reason}");
            None
        }
        None => {
            let files: Vec<PathBuf> = shapes.iter().map(|s| s.path.clone()).collect();
            let cache = data.join("usdcore-scale-baseline.jsonl");
            Some(common::usdcore_baseline(
                &files,
                &["validate_lux"],
                1,
                &cache,
            )?)
        }
    };
    println!("machine: {}", common::machine_summary());
    if let Some(warning) = common::busy_machine_warning() {
        println!("warning: {warning}");
    }
    let mut rows = Vec::new();
    for shape in &shapes {
        let json = measure(&shape.path, "json", runs, &scratch)?;
        let full = measure(&shape.path, "full", 1, &scratch)?;
        let file = shape
            .path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let usd = usdcore
            .as_ref()
            .and_then(|lines| lines.get(&(file, "validate_lux".to_owned())));
        let usd_number = |key: &str| usd.and_then(|line| line.get(key)?.as_f64());
        let cell = |value: Option<f64>, digits: usize| {
            value.map_or("-".to_owned(), |v| format!("{v:.digits$}"))
        };
        rows.push(vec![
            shape.name.clone(),
            shape.what.clone(),
            format!("{:.3}", json.wall),
            format!("{:.3}", json.cpu),
            format!("{:.0}", json.peak_rss_mib),
            format!("{:.3}", full.wall),
            cell(usd_number("wall_seconds"), 3),
            cell(usd_number("peak_rss_mb"), 0),
            cell(usd_number("wall_seconds").map(|u| u / json.wall), 1) + "x",
        ]);
    }
    common::print_table(
        &[
            "shape",
            "what",
            "luxlint s",
            "CPU s",
            "peak MiB",
            "full format s",
            "usd-core s",
            "peak MiB",
            "ratio (wall)",
        ],
        &rows,
    );
    Ok(())
}

fn main() -> ExitCode {
    match bench() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("scale bench: {error}");
            ExitCode::FAILURE
        }
    }
}
