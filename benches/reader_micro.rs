//! Reader throughput: `cargo bench --bench reader_micro`. Prints wall-clock times for the big
//! deferred arrays (which are checked, not converted) and for the conformance corpus.

use std::path::Path;
use std::time::{Duration, Instant};

use luxlint::usda::{HeaderMode, parse_layer, read_layer_bytes};

/// Best of `runs` wall-clock timings of `f`.
fn best_of(runs: usize, mut f: impl FnMut()) -> Duration {
    (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn report(name: &str, bytes: usize, time: Duration) {
    let mib_per_s = bytes as f64 / (1 << 20) as f64 / time.as_secs_f64();
    println!(
        "{name:<40} {:>9.2} ms {mib_per_s:>8.1} MiB/s",
        time.as_secs_f64() * 1e3
    );
}

fn layer_with(body: &str) -> String {
    format!("#usda 1.0\ndef \"A\"\n{{\n    {body}\n}}\n")
}

fn main() {
    let floats = layer_with(&format!(
        "float[] x = [{}]",
        vec!["1.5"; 1_000_000].join(", ")
    ));
    let points = layer_with(&format!(
        "point3f[] p = [{}]",
        vec!["(1.25, -2, 3e2)"; 1_000_000].join(", ")
    ));
    for (name, text) in [
        ("10^6 floats (deferred)", &floats),
        ("10^6 point3f (deferred)", &points),
    ] {
        let time = best_of(5, || {
            parse_layer(text, HeaderMode::Usda).expect("the array layer parses");
        });
        report(name, text.len(), time);
    }

    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/conformance/layers");
    let mut files = Vec::new();
    let mut pending = vec![corpus];
    while let Some(dir) = pending.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for path in entries.flatten().map(|e| e.path()) {
            if path.is_dir() {
                pending.push(path);
            } else if let Some(ext @ ("usda" | "usd" | "sdf")) =
                path.extension().and_then(|e| e.to_str())
            {
                let mode = if ext == "sdf" {
                    HeaderMode::Import
                } else {
                    HeaderMode::Usda
                };
                if let Ok(bytes) = std::fs::read(&path) {
                    files.push((bytes, mode));
                }
            }
        }
    }
    if files.is_empty() {
        println!("conformance corpus absent: skipped");
        return;
    }
    let total: usize = files.iter().map(|(b, _)| b.len()).sum();
    let time = best_of(5, || {
        for (bytes, mode) in &files {
            let _ = read_layer_bytes(bytes, *mode);
        }
    });
    report(
        &format!("conformance corpus ({} files)", files.len()),
        total,
        time,
    );
}
