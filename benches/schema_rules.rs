//! What the schema rules cost on large layers, and attribute-type-mismatch against
//! usd-core's `usdValidation:AttributeTypeMismatch` on the same files.
//!
//! `cargo bench --bench schema_rules` writes the benchmark layers with
//! `tools/gen_bench_layers.py` (size from `LUXLINT_BENCH_MB`, default 10) into
//! `target/bench-schema-rules/`, then, per layer, times reading and composing the stage
//! with the lint context (the per-prim applied schemas every rule run shares), and each
//! schema rule on that composed stage (alone, on one thread). Each figure is the best of
//! `LUXLINT_BENCH_REPEAT` runs (default 5): the machine is shared, and the minimum is the
//! least disturbed. usd-core's times come from `tools/validate_usdcore.py --time` (open,
//! then validate, in one process); they are skipped with a printed reason without
//! python3/pxr.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use luxlint::compose::{LayerSet, Stage};
use luxlint::lint::{Config, Context};
use luxlint::rules::by_id;

const RULES: &[&str] = &[
    "unknown-light-type",
    "unknown-api-schema",
    "attribute-type-mismatch",
    "variability-mismatch",
    "invalid-token",
    "unknown-light-input",
    "legacy-input-name",
];

fn env_number(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The benchmark layers, written once per size.
fn layers(mb: f64) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join(format!("target/bench-schema-rules/{mb}mb"));
    let names = ["light-heavy.usda", "geometry-heavy.usda"];
    if !names.iter().all(|n| dir.join(n).is_file()) {
        let status = Command::new("python3")
            .arg(root.join("tools/gen_bench_layers.py"))
            .arg(&dir)
            .args(["--mb", &mb.to_string()])
            .status()
            .expect("python3 runs tools/gen_bench_layers.py");
        assert!(status.success(), "gen_bench_layers.py failed");
    }
    names.iter().map(|n| dir.join(n)).collect()
}

/// The best of `repeat` runs of `run`, in seconds, and its last result.
fn best_of<T>(repeat: usize, mut run: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..repeat {
        let start = Instant::now();
        let result = run();
        best = best.min(start.elapsed().as_secs_f64());
        last = Some(result);
    }
    (best, last.expect("at least one run"))
}

/// usd-core's (open, validate) seconds and error count, or why they are missing.
fn usd_core(file: &Path) -> Result<(f64, f64, usize), String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/validate_usdcore.py");
    let output = Command::new("python3")
        .arg(script)
        .arg("--time")
        .arg(file)
        .output()
        .map_err(|e| format!("python3 cannot run: {e}"))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(stderr.lines().last().unwrap_or("failed").to_string());
    }
    let record: serde_json::Value =
        serde_json::from_slice(&output.stdout).map_err(|e| format!("unreadable answer: {e}"))?;
    let seconds = |key: &str| record[key].as_f64().unwrap_or(f64::NAN);
    let errors = record["errors"].as_array().map_or(0, Vec::len);
    Ok((seconds("open_seconds"), seconds("validate_seconds"), errors))
}

fn main() {
    let mb = env_number("LUXLINT_BENCH_MB", 10.0);
    let repeat = env_number("LUXLINT_BENCH_REPEAT", 5.0).max(1.0) as usize;
    for file in layers(mb) {
        let bytes = std::fs::metadata(&file).map_or(0, |m| m.len());
        println!(
            "\n{} ({:.1} MB), best of {repeat}",
            file.display(),
            bytes as f64 / 1e6
        );
        let config = Config::default();
        let (compose_seconds, ()) = best_of(repeat, || {
            let mut layers = LayerSet::default();
            let Ok(root) = layers.load_closure(&file) else {
                panic!("{} does not read", file.display());
            };
            let stage = Stage::compose(&layers, root);
            black_box(Context::new(&stage, &config).lights.len());
        });
        println!(
            "  {:<26} {:>9.1} ms",
            "read+compose+context",
            compose_seconds * 1e3
        );
        let mut layers = LayerSet::default();
        let Ok(root) = layers.load_closure(&file) else {
            panic!("{} does not read", file.display());
        };
        let stage = Stage::compose(&layers, root);
        let ctx = Context::new(&stage, &config);
        println!(
            "  ({} prims, {} lights)",
            stage.prims.len(),
            ctx.lights.len()
        );
        let mut total = 0.0;
        for id in RULES {
            let Some(rule) = by_id(id) else {
                panic!("no rule {id}");
            };
            let (seconds, found) = best_of(repeat, || {
                luxlint::lint::run_rules(&ctx, &[rule], 1)
                    .iter()
                    .map(Vec::len)
                    .sum::<usize>()
            });
            total += seconds;
            println!(
                "  {id:<26} {:>9.1} ms  ({found} diagnostics)",
                seconds * 1e3
            );
        }
        println!("  {:<26} {:>9.1} ms", "seven rules", total * 1e3);
        match usd_core(&file) {
            Ok((open, validate, errors)) => println!(
                "  usd-core: Stage.Open {:.1} ms, AttributeTypeMismatch {:.1} ms ({errors} error sites)",
                open * 1e3,
                validate * 1e3
            ),
            Err(reason) => println!("  usd-core SKIPPED: {reason}"),
        }
    }
}
