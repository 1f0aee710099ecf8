//! Read throughput and peak memory of luxlint's USDA reader against usd-core's Sdf reader.
//!
//! `cargo bench --bench reader` generates the benchmark layers into `bench-data/` when
//! absent (`tools/gen_bench_layers.py`), then for each layer:
//!
//! - luxlint: `fs::read_to_string` + `usda::parse_layer`, each run in a fresh child
//!   process (this binary re-invoked with `--measure parse FILE`), which reports its own
//!   time and peak RSS (`VmHWM`), so runs share no allocator state or memory high-water;
//! - scan: the same read plus a byte scan (newline count), the floor any reader pays;
//! - a fourth layer, `flat-25k.usda` (25,000 lights directly under one prim, written
//!   here), shows how the reader scales with the children of one prim;
//! - usd-core: `Sdf.Layer.FindOrOpen` timed by `tools/bench_usdcore.py`, cached in
//!   `bench-data/usdcore-baseline.jsonl` (delete it to re-measure).
//!
//! It prints Markdown tables: best and median wall time, best CPU time, MB/s and the
//! usd-core ratio (by wall and by CPU time: on a busy machine only CPU time compares),
//! the CPU path (a layer of 4 MB or more is read on all cores: the longer thread's CPU
//! time, which is the wall time on idle cores) with its ratio, and peak memory against
//! the file size. `$LUXLINT_BENCH_RUNS` sets the runs per layer
//! (default 5), `$LUXLINT_BENCH_USD_RUNS` usd-core's (default 3).

// Each bench uses only part of the shared helpers.
#[allow(dead_code)]
mod common;

use std::fs;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use common::{MB, MIB, best, median};
use luxlint::usda::model::{Layer, PrimSpec};
use luxlint::usda::{HeaderMode, parse_layer};
use serde_json::{Value as Json, json};

/// The allocator the `luxlint` binary uses, so the reader is measured as the tool runs it
/// (reading a large layer into fresh memory costs very differently with huge pages).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// What the reader built, counted so the work cannot be optimized away and so memory
/// can be put per prim.
#[derive(Default)]
struct Counts {
    prims: u64,
    properties: u64,
}

fn count_prim(prim: &PrimSpec, counts: &mut Counts) {
    counts.prims += 1;
    counts.properties += prim.properties.len() as u64;
    for child in &prim.children {
        count_prim(child, counts);
    }
    for set in &prim.variant_sets {
        for variant in &set.variants {
            count_prim(&variant.prim, counts);
        }
    }
}

fn count_layer(layer: &Layer) -> Counts {
    let mut counts = Counts::default();
    for prim in &layer.root_prims {
        count_prim(prim, &mut counts);
    }
    counts
}

/// This process's peak resident set in bytes, from `/proc/self/status`.
fn peak_rss_bytes() -> Option<u64> {
    let status = fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// One measurement in this (child) process: wall and CPU time of read + parse (or
/// read + scan), then the peak RSS.
fn measure(mode: &str, path: &Path) -> Result<Json, String> {
    let failed = |error: std::io::Error| format!("{}: {error}", path.display());
    let start = Instant::now();
    let start_cpu = common::process_cpu_seconds();
    let start_thread_cpu = common::thread_cpu_seconds();
    let elapsed = || {
        (
            start.elapsed().as_secs_f64(),
            common::process_cpu_seconds() - start_cpu,
        )
    };
    let mut read_cpu_seconds = f64::NAN;
    let (counts, (seconds, cpu_seconds)) = match mode {
        "parse" => {
            let text = fs::read_to_string(path).map_err(failed)?;
            read_cpu_seconds = common::process_cpu_seconds() - start_cpu;
            let layer = parse_layer(&text, HeaderMode::Usda).map_err(|error| {
                format!("parse error at byte {}: {}", error.offset, error.message)
            })?;
            let times = elapsed();
            // Counting walks the model after the clock stops; the layer stays alive
            // until the peak is read.
            (count_layer(black_box(&layer)), times)
        }
        "scan" => {
            let bytes = fs::read(path).map_err(failed)?;
            let lines = black_box(&bytes).iter().filter(|&&b| b == b'\n').count();
            let times = elapsed();
            black_box(lines);
            (Counts::default(), times)
        }
        _ => return Err(format!("unknown mode {mode:?} (parse, scan)")),
    };
    let thread_cpu_seconds = common::thread_cpu_seconds() - start_thread_cpu;
    Ok(json!({
        "seconds": seconds,
        "cpu_seconds": cpu_seconds,
        "read_cpu_seconds": read_cpu_seconds,
        "thread_cpu_seconds": thread_cpu_seconds,
        "peak_rss_bytes": peak_rss_bytes(),
        "prims": counts.prims,
        "properties": counts.properties,
    }))
}

/// The runs of one mode on one layer.
#[derive(Default)]
struct Runs {
    seconds: Vec<f64>,
    cpu_seconds: Vec<f64>,
    /// The CPU time of the longest thread's path through the read: what the run takes on
    /// idle cores, whatever the load (see `cpu_path`).
    path_seconds: Vec<f64>,
    peak_rss_bytes: f64,
    prims: u64,
    properties: u64,
}

fn run_children(mode: &str, path: &Path, runs: usize) -> Result<Runs, String> {
    let exe = std::env::current_exe().map_err(|error| format!("current_exe: {error}"))?;
    let scratch = common::data_dir().join("tmp");
    let mut result = Runs::default();
    for _ in 0..runs {
        let measured = common::run_measured(
            Command::new(&exe).arg("--measure").arg(mode).arg(path),
            &scratch,
        )?;
        if measured.exit_code != Some(0) {
            return Err(format!(
                "{mode} {}: child failed ({:?}): {}",
                path.display(),
                measured.exit_code,
                measured.stderr.trim()
            ));
        }
        let printed = fs::read_to_string(&measured.stdout).unwrap_or_default();
        let report: Json = serde_json::from_str(printed.trim())
            .map_err(|error| format!("child printed {printed:?}: {error}"))?;
        let number = |key: &str| report[key].as_f64().unwrap_or(f64::NAN);
        result.seconds.push(number("seconds"));
        result.cpu_seconds.push(number("cpu_seconds"));
        result.path_seconds.push(cpu_path(
            number("cpu_seconds"),
            number("thread_cpu_seconds"),
            number("read_cpu_seconds"),
        ));
        // VmHWM when the child could read it, else its wait4 peak.
        let peak = report["peak_rss_bytes"]
            .as_f64()
            .unwrap_or(measured.peak_rss_mib * MIB);
        result.peak_rss_bytes = result.peak_rss_bytes.max(peak);
        result.prims = report["prims"].as_u64().unwrap_or(0);
        result.properties = report["properties"].as_u64().unwrap_or(0);
    }
    Ok(result)
}

/// The CPU time on the longer of the two paths a parallel read takes: the calling thread
/// (reading the file, then its share of the text), or the file read followed by the workers'
/// share (they start once the text is read). On idle cores that is the wall time; on a
/// busy machine the wall time also counts waiting for a core, which this leaves out.
fn cpu_path(cpu: f64, thread_cpu: f64, read_cpu: f64) -> f64 {
    let workers = (cpu - thread_cpu).max(0.0);
    thread_cpu.max(read_cpu + workers)
}

/// Lights in the flat layer: enough that per-child work which grows with the sibling
/// count dominates, small enough for a quick run.
const FLAT_LIGHTS: usize = 25_000;

/// `flat-25k.usda`: one Xform with `FLAT_LIGHTS` SphereLight children, written if absent.
fn ensure_flat_layer(dir: &Path) -> Result<PathBuf, String> {
    let path = dir.join("flat-25k.usda");
    if path.is_file() {
        return Ok(path);
    }
    let mut text = String::from("#usda 1.0\n\ndef Xform \"World\"\n{\n");
    for index in 0..FLAT_LIGHTS {
        text.push_str(&format!(
            "    def SphereLight \"Light_{index:06}\"\n    {{\n        float inputs:intensity = 5\n    }}\n"
        ));
    }
    text.push_str("}\n");
    fs::write(&path, text).map_err(|error| format!("{}: {error}", path.display()))?;
    Ok(path)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned()
}

/// The read-throughput target the task sets per layer, as a multiple of usd-core.
fn target_ratio(name: &str) -> Option<f64> {
    match name {
        "geometry-heavy.usda" => Some(10.0),
        "light-heavy.usda" => Some(5.0),
        _ => None,
    }
}

fn bench(layers: &[PathBuf]) -> Result<(), String> {
    let runs = common::env_count("LUXLINT_BENCH_RUNS", 5);
    let usd_runs = common::env_count("LUXLINT_BENCH_USD_RUNS", 3);
    let cache = common::data_dir().join("usdcore-baseline.jsonl");
    let usdcore = match common::usdcore_baseline(layers, &["sdf_read"], usd_runs, &cache) {
        Ok(results) => results,
        Err(reason) => {
            eprintln!("usd-core baseline skipped: {reason}");
            Default::default()
        }
    };
    println!("machine: {}", common::machine_summary());
    if let Some(warning) = common::busy_machine_warning() {
        println!("warning: {warning}");
    }
    println!(
        "luxlint: {runs} runs per layer, each in a fresh process; usd-core: best of {usd_runs}; \
         MB/s and ratios from the best CPU times\n"
    );

    let mut speed_rows = Vec::new();
    let mut memory_rows = Vec::new();
    let mut verdicts = Vec::new();
    for path in layers {
        let name = file_name(path);
        let bytes = fs::metadata(path)
            .map_err(|error| format!("{}: {error}", path.display()))?
            .len() as f64;
        let parse = run_children("parse", path, runs)?;
        let scan = run_children("scan", path, runs)?;
        let mb = bytes / MB;
        let lux_cpu = best(&parse.cpu_seconds);
        let usd = usdcore.get(&(name.clone(), "sdf_read".to_owned()));
        let usd_wall = usd.and_then(|line| line["seconds"].as_f64());
        let usd_cpu = usd.and_then(|line| line["step_cpu_seconds"].as_f64());
        let wall_ratio = usd_wall.map(|seconds| seconds / best(&parse.seconds));
        let cpu_ratio = usd_cpu.map(|seconds| seconds / lux_cpu);
        let lux_path = best(&parse.path_seconds);
        let path_ratio = usd_cpu.map(|seconds| seconds / lux_path);
        let cell = |value: Option<f64>, digits: usize| {
            value.map_or("n/a".to_owned(), |v| format!("{v:.digits$}"))
        };
        let times = |value: Option<f64>| value.map_or("n/a".to_owned(), |v| format!("{v:.1}x"));
        speed_rows.push(vec![
            name.clone(),
            format!("{mb:.1}"),
            format!("{:.3}", best(&parse.seconds)),
            format!("{:.3}", median(&parse.seconds)),
            format!("{lux_cpu:.3}"),
            cell(usd_wall, 3),
            cell(usd_cpu, 3),
            format!("{:.0}", mb / lux_cpu),
            cell(usd_cpu.map(|seconds| mb / seconds), 1),
            times(wall_ratio),
            times(cpu_ratio),
            format!("{lux_path:.3}"),
            times(path_ratio),
            format!("{:.0}", mb / best(&scan.cpu_seconds)),
        ]);
        // The model is what parsing adds over holding the text: the scan child holds
        // the same bytes (as a Vec) in an otherwise identical process.
        let model = (parse.peak_rss_bytes - scan.peak_rss_bytes).max(0.0);
        let usd_rss = usd.and_then(|line| line["peak_rss_mb"].as_f64());
        memory_rows.push(vec![
            name.clone(),
            format!("{mb:.1}"),
            format!("{:.1}", parse.peak_rss_bytes / MB),
            format!("{:.2}", parse.peak_rss_bytes / bytes),
            format!("{:.1}", scan.peak_rss_bytes / MB),
            format!("{:.1}", model / MB),
            parse.prims.to_string(),
            parse.properties.to_string(),
            format!("{:.0}", model / parse.prims.max(1) as f64),
            format!("{:.0}", model / parse.properties.max(1) as f64),
            // bench_usdcore.py reports ru_maxrss in MiB.
            cell(usd_rss.map(|mib| mib * MIB / MB), 1),
        ]);
        if let (Some(target), Some(ratio), Some(on_cores)) =
            (target_ratio(&name), cpu_ratio, path_ratio)
        {
            let verdict = |ratio: f64| if ratio >= target { "met" } else { "MISSED" };
            verdicts.push(format!(
                "{name}: {ratio:.1}x usd-core's Sdf read throughput by CPU time, \
                 {on_cores:.1}x by the CPU path on idle cores (target >= {target}x): {}, {}",
                verdict(ratio),
                verdict(on_cores)
            ));
        }
    }
    common::print_table(
        &[
            "file",
            "MB",
            "luxlint best s",
            "median s",
            "CPU s",
            "usd-core s",
            "CPU s",
            "luxlint MB/s",
            "usd-core MB/s",
            "ratio (wall)",
            "ratio (CPU)",
            "CPU path s",
            "ratio (path)",
            "scan MB/s",
        ],
        &speed_rows,
    );
    println!();
    common::print_table(
        &[
            "file",
            "MB",
            "luxlint peak MB",
            "peak / file",
            "scan peak MB",
            "model MB",
            "prims",
            "properties",
            "model B/prim",
            "B/property",
            "usd-core peak MB",
        ],
        &memory_rows,
    );
    println!();
    for verdict in verdicts {
        println!("{verdict}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(at) = args.iter().position(|arg| arg == "--measure") {
        let (Some(mode), Some(path)) = (args.get(at + 1), args.get(at + 2)) else {
            eprintln!("usage: reader --measure (parse|scan) FILE");
            return ExitCode::from(2);
        };
        return match measure(mode, Path::new(path)) {
            Ok(report) => {
                println!("{report}");
                ExitCode::SUCCESS
            }
            Err(error) => {
                eprintln!("{error}");
                ExitCode::FAILURE
            }
        };
    }
    let dir = common::data_dir();
    let result = common::ensure_layers(&dir).and_then(|mut layers| {
        layers.push(ensure_flat_layer(&dir)?);
        bench(&layers)
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("reader bench: {error}");
            ExitCode::FAILURE
        }
    }
}
