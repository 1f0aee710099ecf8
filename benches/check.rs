//! Whole-process `luxlint check` against usd-core's validators, on the three benchmark
//! layers and on a directory of many small layers.
//!
//! `cargo bench --bench check` builds the release `luxlint` binary (Cargo builds it for
//! benches) and times `luxlint check PATH --format json` from spawn to exit, with its CPU
//! time and peak RSS from `wait4`; CPU / wall above 1 shows both cores at work. usd-core
//! is timed the same way (a fresh python3 that imports pxr, opens the stage and runs
//! the validators): `validate_lux` (usdLuxValidators:* and AttributeTypeMismatch) and
//! `validate_all` (every registered validator), per layer by `tools/bench_usdcore.py`,
//! for the directory in one process by `tools/bench_usdcore_dir.py`. usd-core's numbers
//! are cached in `bench-data/` (delete the `usdcore-*.jsonl` files to re-measure).
//!
//! When the binary has no `check` subcommand yet, the luxlint columns are skipped with
//! a message and only usd-core is measured. `$LUXLINT_BENCH_RUNS` sets luxlint's runs
//! per case (default 3, best wall reported), `$LUXLINT_BENCH_USD_RUNS` usd-core's
//! (default 1: the light-heavy validation alone takes over 20 s), `$LUXLINT_BENCH_PAUSE`
//! the seconds (fractions allowed) idle before each case's first luxlint run, reported
//! apart from the best of the runs that follow it back to back (default 5; 0 skips the
//! pause and that run). That run is what a hook or CI job sees: on this VM a run's first
//! pages after a pause cost more.
//! `$LUXLINT_BENCH_SMALL_FILES` the directory's size (default 5000).
//!
//! `$LUXLINT_BENCH_ROUNDS=N` (default 0) adds N rounds in turns per layer, after the
//! tables: one uncached usd-core `validate_lux` run, the pause, one luxlint run, two more
//! back to back; reported by medians. On a shared VM either tool's speed moves by half
//! within minutes, and the tables above measure them minutes apart: the rounds compare
//! them in the same minutes.

// Each bench uses only part of the shared helpers.
#[allow(dead_code)]
mod common;

use std::collections::HashMap;
use std::fs::{self, File};
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Duration;

use common::{MB, MIB, Measured};
use serde::Deserialize;
use serde::de::IgnoredAny;
use serde_json::{Value as Json, json};

const LUXLINT: &str = env!("CARGO_BIN_EXE_luxlint");

/// usd-core's validation modes, in table order.
const USD_MODES: [&str; 2] = ["validate_lux", "validate_all"];

/// One measured run's summary (the best of several, by wall time).
struct Run {
    wall: f64,
    cpu: f64,
    peak_mib: f64,
}

impl Run {
    fn from_measured(measured: &Measured) -> Run {
        Run {
            wall: measured.wall,
            cpu: measured.cpu,
            peak_mib: measured.peak_rss_mib,
        }
    }

    fn from_json(line: &Json) -> Option<Run> {
        Some(Run {
            wall: line.get("wall_seconds")?.as_f64()?,
            cpu: line.get("cpu_seconds")?.as_f64()?,
            peak_mib: line.get("peak_rss_mb")?.as_f64()?,
        })
    }
}

/// A file or the small-layer directory, with its size.
struct Case {
    label: String,
    path: PathBuf,
    bytes: u64,
    files: usize,
}

/// The small-layer directory, generated when its manifest (the generator's summary
/// line, written last) is missing.
fn ensure_small_layers(count: usize) -> Result<(PathBuf, Json), String> {
    let dir = common::data_dir().join(format!("small-layers-{count}"));
    let manifest = dir.join("manifest.json");
    if let Ok(text) = fs::read_to_string(&manifest)
        && let Ok(json) = serde_json::from_str(&text)
    {
        return Ok((dir, json));
    }
    eprintln!("generating {count} small layers into {}", dir.display());
    let output = Command::new("python3")
        .arg(common::repo_root().join("tools/gen_small_layers.py"))
        .arg(&dir)
        .args(["--count", &count.to_string()])
        .output()
        .map_err(|error| format!("cannot run tools/gen_small_layers.py: {error}"))?;
    if !output.status.success() {
        return Err(format!(
            "tools/gen_small_layers.py failed: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let summary = String::from_utf8_lossy(&output.stdout);
    let json: Json = serde_json::from_str(summary.trim())
        .map_err(|error| format!("gen_small_layers.py printed {summary:?}: {error}"))?;
    fs::write(&manifest, summary.as_bytes())
        .map_err(|error| format!("{}: {error}", manifest.display()))?;
    Ok((dir, json))
}

fn luxlint_check(path: &Path) -> Command {
    let mut command = Command::new(LUXLINT);
    command.arg("check").arg(path).args(["--format", "json"]);
    command
}

/// `None` when `luxlint check` runs (exit 0: clean, 1: findings) and prints JSON on a
/// small layer, else why not.
fn check_unavailable(probe: &Path, scratch: &Path) -> Option<String> {
    let measured = match common::run_measured(&mut luxlint_check(probe), scratch) {
        Ok(measured) => measured,
        Err(error) => return Some(error),
    };
    let prints_json = findings(&measured.stdout).is_some();
    if matches!(measured.exit_code, Some(0 | 1)) && prints_json {
        return None;
    }
    let said = measured
        .stderr
        .lines()
        .next()
        .unwrap_or("")
        .trim()
        .to_owned();
    Some(format!(
        "`{LUXLINT} check {} --format json` exited with {:?} and printed no JSON ({said})",
        probe.display(),
        measured.exit_code
    ))
}

/// What `luxlint check --format json` reports: the diagnostics are only counted.
#[derive(Deserialize)]
struct Report {
    diagnostics: Vec<IgnoredAny>,
    summary: Summary,
}

#[derive(Deserialize)]
struct Summary {
    files: u64,
}

/// Reads a report streaming from the child's stdout file (a big report read whole
/// would raise this process's RSS, and with it the peaks of later children).
fn findings(stdout: &Path) -> Option<Report> {
    let file = File::open(stdout).ok()?;
    serde_json::from_reader(BufReader::new(file)).ok()
}

/// A case's whole-process `luxlint check` runs.
struct LuxlintRuns {
    /// The best of the runs made back to back.
    best: Run,
    /// One run after the machine idled for the pause: what a pre-commit hook or a CI job
    /// sees. On a VM that hands freed memory back to its host, the pages a run touches
    /// first after a pause cost more than those a run just before freed.
    paused: Option<Run>,
    /// The findings of the last run.
    found: Option<Report>,
}

/// One run after `pause` (none when it is zero), then the best of `runs` back to back
/// (the first of them right after the paused one).
fn measure_luxlint(
    case: &Case,
    runs: usize,
    pause: Duration,
    scratch: &Path,
) -> Result<LuxlintRuns, String> {
    let run_once = || {
        let measured = common::run_measured(&mut luxlint_check(&case.path), scratch)?;
        if !matches!(measured.exit_code, Some(0 | 1)) {
            return Err(format!(
                "luxlint check {} exited with {:?}: {}",
                case.path.display(),
                measured.exit_code,
                measured.stderr.lines().next().unwrap_or("")
            ));
        }
        Ok((Run::from_measured(&measured), findings(&measured.stdout)))
    };
    let paused = if pause.is_zero() {
        None
    } else {
        std::thread::sleep(pause);
        Some(run_once()?.0)
    };
    let mut best: Option<Run> = None;
    let mut found = None;
    for _ in 0..runs {
        let (run, report) = run_once()?;
        found = report;
        if best.as_ref().is_none_or(|b| run.wall < b.wall) {
            best = Some(run);
        }
    }
    let best = best.ok_or_else(|| "no runs".to_owned())?;
    Ok(LuxlintRuns {
        best,
        paused,
        found,
    })
}

/// usd-core over the whole directory, one process per mode, cached by directory name,
/// file count and bytes.
fn usdcore_directory(
    case: &Case,
    runs: usize,
    scratch: &Path,
) -> Result<HashMap<String, Json>, String> {
    let cache = common::data_dir().join("usdcore-dir-baseline.jsonl");
    let key = |mode: &str| json!([case.label, case.files, case.bytes, mode]);
    let mut known: HashMap<String, Json> = HashMap::new();
    if let Ok(text) = fs::read_to_string(&cache) {
        for line in text.lines() {
            // Lines from before step_cpu_seconds was recorded are re-measured.
            if let Ok(json) = serde_json::from_str::<Json>(line)
                && json.get("step_cpu_seconds").is_some()
            {
                known.insert(json["key"].to_string(), json);
            }
        }
    }
    let mut results = HashMap::new();
    for mode in USD_MODES {
        let key = key(mode).to_string();
        if !known.contains_key(&key) {
            if let Some(reason) = common::usdcore_missing() {
                return Err(reason);
            }
            eprintln!(
                "measuring usd-core {mode} on {} ({runs} run(s))",
                case.label
            );
            let mut best: Option<Json> = None;
            let mut walls = Vec::new();
            for _ in 0..runs {
                let measured = common::run_measured(
                    Command::new("python3")
                        .arg(common::repo_root().join("tools/bench_usdcore_dir.py"))
                        .arg(&case.path)
                        .args(["--mode", mode]),
                    scratch,
                )?;
                if measured.exit_code != Some(0) {
                    return Err(format!(
                        "bench_usdcore_dir.py {mode} failed: {}",
                        measured.stderr.lines().last().unwrap_or("")
                    ));
                }
                let printed = fs::read_to_string(&measured.stdout).unwrap_or_default();
                let mut line: Json = serde_json::from_str(printed.trim()).map_err(|error| {
                    format!("bench_usdcore_dir.py printed {printed:?}: {error}")
                })?;
                line["key"] = serde_json::from_str(&key).unwrap_or(Json::Null);
                line["wall_seconds"] = json!(measured.wall);
                line["cpu_seconds"] = json!(measured.cpu);
                line["peak_rss_mb"] = json!(measured.peak_rss_mib);
                walls.push(measured.wall);
                let faster =
                    |b: &Json| measured.wall < b["wall_seconds"].as_f64().unwrap_or(f64::INFINITY);
                if best.as_ref().is_none_or(faster) {
                    best = Some(line);
                }
            }
            if let Some(mut line) = best {
                line["runs"] = json!(walls);
                let mut text = fs::read_to_string(&cache).unwrap_or_default();
                text.push_str(&format!("{line}\n"));
                fs::write(&cache, text).map_err(|error| format!("{}: {error}", cache.display()))?;
                known.insert(key.clone(), line);
            }
        }
        if let Some(line) = known.get(&key) {
            results.insert(mode.to_owned(), line.clone());
        }
    }
    Ok(results)
}

fn cell(run: Option<&Run>, show: impl Fn(&Run) -> String) -> String {
    run.map_or("n/a".to_owned(), show)
}

fn wall_cell(run: Option<&Run>) -> String {
    cell(run, |run| format!("{:.2}", run.wall))
}

fn cpu_cell(run: Option<&Run>) -> String {
    cell(run, |run| format!("{:.2}", run.cpu))
}

fn parallelism_cell(run: Option<&Run>) -> String {
    cell(run, |run| format!("{:.2}", run.cpu / run.wall))
}

fn peak_cell(run: Option<&Run>) -> String {
    cell(run, |run| format!("{:.0}", run.peak_mib * MIB / MB))
}

/// How many times faster luxlint is, by `measure` (wall or CPU seconds).
fn ratio_cell(luxlint: Option<&Run>, usdcore: Option<&Run>, measure: fn(&Run) -> f64) -> String {
    match (luxlint, usdcore) {
        (Some(luxlint), Some(usdcore)) => format!("{:.1}x", measure(usdcore) / measure(luxlint)),
        _ => "n/a".to_owned(),
    }
}

fn bench() -> Result<(), String> {
    let runs = common::env_count("LUXLINT_BENCH_RUNS", 3);
    let usd_runs = common::env_count("LUXLINT_BENCH_USD_RUNS", 1);
    let small_count = common::env_count("LUXLINT_BENCH_SMALL_FILES", 5000);
    let pause = match std::env::var("LUXLINT_BENCH_PAUSE") {
        Err(_) => Duration::from_secs(5),
        Ok(text) => text
            .parse()
            .ok()
            .and_then(|seconds| Duration::try_from_secs_f64(seconds).ok())
            .ok_or_else(|| format!("LUXLINT_BENCH_PAUSE={text:?} is not a number of seconds"))?,
    };
    let data = common::data_dir();
    let scratch = data.join("tmp");
    let layers = common::ensure_layers(&data)?;
    let (small_dir, manifest) = ensure_small_layers(small_count)?;

    let mut cases = Vec::new();
    for path in &layers {
        let bytes = fs::metadata(path)
            .map_err(|error| format!("{}: {error}", path.display()))?
            .len();
        let label = path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        cases.push(Case {
            label,
            path: path.clone(),
            bytes,
            files: 1,
        });
    }
    let small_label = format!("{small_count} small layers");
    cases.push(Case {
        label: small_label.clone(),
        path: small_dir.clone(),
        bytes: manifest["bytes"].as_u64().unwrap_or(0),
        files: small_count,
    });
    // `luxlint check DIR` walks with .gitignore respected, and bench-data/ is ignored:
    // say how many of the layers it would actually see.
    let discovered = luxlint::check::discover(std::slice::from_ref(&small_dir)).len();
    if discovered != small_count {
        eprintln!(
            "warning: luxlint's file discovery finds {discovered} of the {small_count} layers under {}",
            small_dir.display()
        );
    }

    let probe = layers
        .iter()
        .find(|path| path.ends_with("light-1mb.usda"))
        .ok_or("light-1mb.usda is missing")?;
    let unavailable = check_unavailable(probe, &scratch);
    if let Some(reason) = &unavailable {
        eprintln!("luxlint check skipped (only usd-core is measured): {reason}");
    }

    let cache = data.join("usdcore-baseline.jsonl");
    let per_file = common::usdcore_baseline(&layers, &USD_MODES, usd_runs, &cache)
        .map_err(|reason| format!("usd-core baseline unavailable: {reason}"))?;
    let directory = usdcore_directory(&cases[cases.len() - 1], usd_runs, &scratch)
        .map_err(|reason| format!("usd-core directory baseline unavailable: {reason}"))?;

    println!("machine: {}", common::machine_summary());
    if let Some(warning) = common::busy_machine_warning() {
        println!("warning: {warning}");
    }
    let paused = if pause.is_zero() {
        String::new()
    } else {
        format!(
            ", and one run before them after {:.1} s idle (`after pause`, as a hook or CI \
             job runs)",
            pause.as_secs_f64()
        )
    };
    // usd-core's numbers may come from the cache, measured with another run count.
    let usd_measured = per_file
        .values()
        .chain(directory.values())
        .filter_map(|line| Some(line.get("runs")?.as_array()?.len()))
        .max()
        .unwrap_or(usd_runs);
    println!(
        "luxlint: best wall of {runs} whole-process runs back to back{paused}; usd-core: best \
         of {usd_measured}; CPU/wall > 1 means more than one core was busy\n"
    );
    let mut time_rows = Vec::new();
    let mut ratio_rows = Vec::new();
    for case in &cases {
        let luxlint = match unavailable {
            None => Some(measure_luxlint(case, runs, pause, &scratch)?),
            Some(_) => None,
        };
        let luxlint_run = luxlint.as_ref().map(|runs| &runs.best);
        let paused_run = luxlint.as_ref().and_then(|runs| runs.paused.as_ref());
        let found = luxlint.as_ref().and_then(|runs| runs.found.as_ref());
        let usd_line = |mode: &str| {
            if case.files == 1 {
                per_file.get(&(case.label.clone(), mode.to_owned()))
            } else {
                directory.get(mode)
            }
        };
        let lux = usd_line("validate_lux").and_then(Run::from_json);
        let all = usd_line("validate_all").and_then(Run::from_json);
        let errors = |mode: &str| {
            usd_line(mode)
                .and_then(|line| line["errors"].as_u64())
                .map_or("n/a".to_owned(), |count| count.to_string())
        };
        let (lux, all) = (lux.as_ref(), all.as_ref());
        time_rows.push(vec![
            case.label.clone(),
            format!("{:.1}", case.bytes as f64 / MB),
            wall_cell(luxlint_run),
            cpu_cell(luxlint_run),
            parallelism_cell(luxlint_run),
            wall_cell(paused_run),
            wall_cell(lux),
            cpu_cell(lux),
            parallelism_cell(lux),
            wall_cell(all),
            cpu_cell(all),
        ]);
        ratio_rows.push(vec![
            case.label.clone(),
            ratio_cell(luxlint_run, lux, |run| run.wall),
            ratio_cell(luxlint_run, lux, |run| run.cpu),
            ratio_cell(paused_run, lux, |run| run.wall),
            ratio_cell(luxlint_run, all, |run| run.wall),
            ratio_cell(luxlint_run, all, |run| run.cpu),
            peak_cell(luxlint_run),
            peak_cell(lux),
            peak_cell(all),
            found.map_or("n/a".to_owned(), |found| {
                found.diagnostics.len().to_string()
            }),
            found.map_or("n/a".to_owned(), |found| {
                format!("{} of {}", found.summary.files, case.files)
            }),
            errors("validate_lux"),
            errors("validate_all"),
        ]);
    }
    common::print_table(
        &[
            "case",
            "MB",
            "luxlint wall s",
            "CPU s",
            "CPU/wall",
            "after pause wall s",
            "usd-core lux wall s",
            "CPU s",
            "CPU/wall",
            "usd-core all wall s",
            "CPU s",
        ],
        &time_rows,
    );
    println!();
    common::print_table(
        &[
            "case",
            "vs lux (wall)",
            "vs lux (CPU)",
            "vs lux (after pause)",
            "vs all (wall)",
            "vs all (CPU)",
            "luxlint peak MB",
            "usd-core lux peak MB",
            "all peak MB",
            "luxlint findings",
            "files checked",
            "lux errors",
            "all errors",
        ],
        &ratio_rows,
    );
    if unavailable.is_some() {
        println!("\nluxlint columns are n/a: the binary has no working `check` subcommand yet");
        return Ok(());
    }
    let rounds = common::env_count("LUXLINT_BENCH_ROUNDS", 0);
    if rounds > 0 {
        let files: Vec<&Case> = cases.iter().filter(|case| case.files == 1).collect();
        rounds_in_turns(&files, rounds, pause, &scratch)?;
    }
    Ok(())
}

/// One uncached usd-core `validate_lux` run of `path`: its whole-process wall seconds.
fn usdcore_once(path: &Path) -> Result<f64, String> {
    let output = Command::new("python3")
        .arg(common::repo_root().join("tools/bench_usdcore.py"))
        .args(["--modes", "validate_lux", "--repeat", "1"])
        .arg(path)
        .output()
        .map_err(|error| format!("cannot run tools/bench_usdcore.py: {error}"))?;
    let text = String::from_utf8_lossy(&output.stdout);
    text.lines()
        .find_map(|line| serde_json::from_str::<Json>(line).ok()?["wall_seconds"].as_f64())
        .ok_or_else(|| {
            format!(
                "tools/bench_usdcore.py printed no wall time for {}",
                path.display()
            )
        })
}

/// `rounds` rounds per case of usd-core once, the pause, and three luxlint runs (the first
/// after the pause), printed as ranges and medians with the ratio of the medians.
fn rounds_in_turns(
    cases: &[&Case],
    rounds: usize,
    pause: Duration,
    scratch: &Path,
) -> Result<(), String> {
    let range = |values: &[f64]| {
        format!(
            "{:.2}-{:.2}",
            common::best(values),
            values.iter().copied().fold(f64::NAN, f64::max)
        )
    };
    let mut rows = Vec::new();
    for case in cases {
        let (mut usd, mut luxlint, mut paused) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..rounds {
            usd.push(usdcore_once(&case.path)?);
            std::thread::sleep(pause);
            for run in 0..3 {
                let measured = common::run_measured(&mut luxlint_check(&case.path), scratch)?;
                if !matches!(measured.exit_code, Some(0 | 1)) {
                    return Err(format!(
                        "luxlint check {} exited with {:?}",
                        case.path.display(),
                        measured.exit_code
                    ));
                }
                luxlint.push(measured.wall);
                if run == 0 {
                    paused.push(measured.wall);
                }
            }
        }
        let (usd_median, luxlint_median) = (common::median(&usd), common::median(&luxlint));
        let paused_median = common::median(&paused);
        rows.push(vec![
            case.label.clone(),
            rounds.to_string(),
            range(&usd),
            format!("{usd_median:.2}"),
            range(&luxlint),
            format!("{luxlint_median:.2}"),
            format!("{paused_median:.2}"),
            format!("{:.1}x", usd_median / luxlint_median),
            format!("{:.1}x", usd_median / paused_median),
        ]);
    }
    println!(
        "\nrounds in turns: usd-core validate_lux once (uncached), {:.1} s idle, luxlint three \
         times (the first after the pause); wall seconds\n",
        pause.as_secs_f64()
    );
    common::print_table(
        &[
            "case",
            "rounds",
            "usd-core",
            "median",
            "luxlint",
            "median",
            "after pause (median)",
            "ratio of medians",
            "after pause",
        ],
        &rows,
    );
    Ok(())
}

fn main() -> ExitCode {
    match bench() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("check bench: {error}");
            ExitCode::FAILURE
        }
    }
}
