//! Shared by the `reader` and `check` benchmarks: where the benchmark layers live,
//! child processes measured with `wait4`, the cached usd-core baseline, and tables.
//!
//! Times are `f64` seconds: the clock resolution (ns) and the spans measured (ms to
//! minutes) are far inside its 53-bit mantissa.

use std::collections::HashMap;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use serde_json::Value as Json;

/// The layers `tools/gen_bench_layers.py` writes, in table order.
pub const LAYERS: [&str; 3] = ["light-heavy.usda", "geometry-heavy.usda", "light-1mb.usda"];

/// Bytes in a MB as the tables use it (decimal, like the generator's `--mb`).
pub const MB: f64 = 1e6;

/// Bytes in a MiB: RSS is reported by the kernel in KiB.
pub const MIB: f64 = 1024.0 * 1024.0;

/// The repository root (where `tools/` is).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `bench-data/` in the repository, or `$LUXLINT_BENCH_DATA`.
pub fn data_dir() -> PathBuf {
    std::env::var_os("LUXLINT_BENCH_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join("bench-data"))
}

/// A positive integer from the environment, or `default`.
pub fn env_count(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|text| text.parse().ok())
        .filter(|&count| count > 0)
        .unwrap_or(default)
}

/// The three benchmark layers, generated first if any is missing. The size of the two
/// large ones is `$LUXLINT_BENCH_MB` (default 100), passed to the generator.
pub fn ensure_layers(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let paths: Vec<PathBuf> = LAYERS.iter().map(|name| dir.join(name)).collect();
    if paths.iter().all(|path| path.is_file()) {
        return Ok(paths);
    }
    let megabytes = std::env::var("LUXLINT_BENCH_MB").unwrap_or_else(|_| "100".into());
    eprintln!(
        "generating the benchmark layers ({megabytes} MB) into {}",
        dir.display()
    );
    let status = Command::new("python3")
        .arg(repo_root().join("tools/gen_bench_layers.py"))
        .arg(dir)
        .args(["--mb", &megabytes])
        .status()
        .map_err(|error| format!("cannot run python3 for the layer generator: {error}"))?;
    if !status.success() {
        return Err(format!("tools/gen_bench_layers.py failed: {status}"));
    }
    Ok(paths)
}

/// What one child process cost, from its own `wait4` rusage.
pub struct Measured {
    /// Spawn to reaped.
    pub wall: f64,
    /// User plus system CPU time.
    pub cpu: f64,
    pub peak_rss_mib: f64,
    /// The exit code; `None` when a signal ended it.
    pub exit_code: Option<i32>,
    /// The file holding the child's stdout. Read big outputs streaming: this process's
    /// peak RSS carries over into the peak `wait4` reports for children spawned after.
    pub stdout: PathBuf,
    pub stderr: String,
}

fn seconds(time: libc::timeval) -> f64 {
    time.tv_sec as f64 + time.tv_usec as f64 * 1e-6
}

/// Runs `command` to completion with stdout and stderr in files (a chatty child cannot
/// block on a full pipe), and reads its CPU time and peak RSS with `wait4`, which
/// reports that one child alone.
pub fn run_measured(command: &mut Command, scratch: &Path) -> Result<Measured, String> {
    fs::create_dir_all(scratch).map_err(|error| format!("{}: {error}", scratch.display()))?;
    let out_path = scratch.join("child.stdout");
    let err_path = scratch.join("child.stderr");
    let open = |path: &Path| File::create(path).map_err(|e| format!("{}: {e}", path.display()));
    command
        .stdin(Stdio::null())
        .stdout(open(&out_path)?)
        .stderr(open(&err_path)?);
    let start = Instant::now();
    let child = command
        .spawn()
        .map_err(|error| format!("cannot start {command:?}: {error}"))?;
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain old data, and all zeros is a valid value of it.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our unreaped child; both out-pointers are valid for the call.
    let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    let wall = start.elapsed().as_secs_f64();
    if reaped != pid {
        return Err(format!("wait4 failed: {}", std::io::Error::last_os_error()));
    }
    let exit_code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    let read = |path: &Path| fs::read_to_string(path).unwrap_or_default();
    Ok(Measured {
        wall,
        cpu: seconds(usage.ru_utime) + seconds(usage.ru_stime),
        // Linux reports ru_maxrss in KiB.
        peak_rss_mib: usage.ru_maxrss as f64 * 1024.0 / MIB,
        exit_code,
        stdout: out_path,
        stderr: read(&err_path),
    })
}

/// CPU time this process has used so far, all threads (`CLOCK_PROCESS_CPUTIME_ID`).
/// On a busy machine wall time measures the other processes too; CPU time does not.
pub fn process_cpu_seconds() -> f64 {
    cpu_clock_seconds(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time of the calling thread alone.
pub fn thread_cpu_seconds() -> f64 {
    cpu_clock_seconds(libc::CLOCK_THREAD_CPUTIME_ID)
}

fn cpu_clock_seconds(clock: libc::clockid_t) -> f64 {
    let mut now = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `now` is a valid out-pointer for the call.
    let failed = unsafe { libc::clock_gettime(clock, &mut now) } != 0;
    if failed {
        return f64::NAN;
    }
    now.tv_sec as f64 + now.tv_nsec as f64 * 1e-9
}

/// A warning when more processes want the CPU than there are cores: wall times are
/// then inflated by waiting, and CPU times are the comparable numbers.
pub fn busy_machine_warning() -> Option<String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let load: f64 = fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    (load > cores).then(|| {
        format!(
            "the machine is busy (load {load:.1} on {cores} cores): wall times include waiting \
             for the CPU; compare the CPU-time columns"
        )
    })
}

/// The smallest value (`NaN` for none).
pub fn best(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NAN, f64::min)
}

/// The median (the mean of the middle two for an even count; `NaN` for none).
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => sorted[n / 2],
        n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
    }
}

/// Why usd-core cannot be used here, or `None` when `python3 -c "import pxr"` works.
pub fn usdcore_missing() -> Option<String> {
    match Command::new("python3").args(["-c", "import pxr"]).output() {
        Ok(output) if output.status.success() => None,
        Ok(output) => Some(format!(
            "python3 cannot import pxr (usd-core): {}",
            String::from_utf8_lossy(&output.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )),
        Err(error) => Some(format!("python3 is not runnable: {error}")),
    }
}

/// The cache key of one usd-core measurement: file name, its size, mode. `None` also
/// for lines from before `step_cpu_seconds` was recorded, so those are re-measured.
fn cache_key(line: &Json) -> Option<(String, u64, String)> {
    line.get("step_cpu_seconds")?.as_f64()?;
    let file = Path::new(line.get("file")?.as_str()?).file_name()?;
    Some((
        file.to_string_lossy().into_owned(),
        line.get("bytes")?.as_u64()?,
        line.get("mode")?.as_str()?.to_owned(),
    ))
}

/// usd-core's numbers for `files` in each of `modes`, keyed by (file name, mode): the
/// JSON lines of `tools/bench_usdcore.py`. Lines are cached in `cache` by file name,
/// size and mode, so only measurements not made before are run (with `--repeat`).
pub fn usdcore_baseline(
    files: &[PathBuf],
    modes: &[&str],
    repeat: usize,
    cache: &Path,
) -> Result<HashMap<(String, String), Json>, String> {
    let mut known: HashMap<(String, u64, String), Json> = HashMap::new();
    if let Ok(text) = fs::read_to_string(cache) {
        for line in text.lines() {
            let Ok(json) = serde_json::from_str::<Json>(line) else {
                continue;
            };
            if json.get("error").is_none()
                && let Some(key) = cache_key(&json)
            {
                known.insert(key, json);
            }
        }
    }
    let key_of = |path: &Path, mode: &str| -> Result<(String, u64, String), String> {
        let bytes = fs::metadata(path)
            .map_err(|error| format!("{}: {error}", path.display()))?
            .len();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        Ok((name.into_owned(), bytes, mode.to_owned()))
    };
    let mut results = HashMap::new();
    for mode in modes {
        let mut missing = Vec::new();
        for path in files {
            if !known.contains_key(&key_of(path, mode)?) {
                missing.push(path.clone());
            }
        }
        if !missing.is_empty() {
            if let Some(reason) = usdcore_missing() {
                return Err(reason);
            }
            eprintln!(
                "measuring usd-core {mode} on {} file(s), {repeat} run(s) each (cached in {})",
                missing.len(),
                cache.display()
            );
            let output = Command::new("python3")
                .arg(repo_root().join("tools/bench_usdcore.py"))
                .args(["--modes", mode, "--repeat", &repeat.to_string()])
                .args(&missing)
                .stderr(Stdio::inherit())
                .output()
                .map_err(|error| format!("cannot run tools/bench_usdcore.py: {error}"))?;
            if !output.status.success() {
                return Err(format!("tools/bench_usdcore.py failed: {}", output.status));
            }
            let mut appended = fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(cache)
                .map_err(|error| format!("{}: {error}", cache.display()))?;
            for line in String::from_utf8_lossy(&output.stdout).lines() {
                let json: Json = serde_json::from_str(line)
                    .map_err(|error| format!("bench_usdcore.py printed {line:?}: {error}"))?;
                if let Some(error) = json.get("error") {
                    eprintln!("usd-core {mode} failed on {}: {error}", json["file"]);
                    continue;
                }
                writeln!(appended, "{line}")
                    .map_err(|error| format!("{}: {error}", cache.display()))?;
                if let Some(key) = cache_key(&json) {
                    known.insert(key, json);
                }
            }
        }
        for path in files {
            let key = key_of(path, mode)?;
            if let Some(json) = known.get(&key) {
                results.insert((key.0, key.2), json.clone());
            }
        }
    }
    Ok(results)
}

/// One line about the machine: cores, CPU model, load average (the numbers are only
/// comparable on an idle machine).
pub fn machine_summary() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let cpuinfo = fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpuinfo
        .lines()
        .find_map(|line| line.strip_prefix("model name"))
        .and_then(|rest| rest.split_once(':'))
        .map_or("unknown CPU", |(_, name)| name.trim());
    let load = fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split_whitespace().take(3).collect();
    format!("{cores} cores, {model}, load average {}", load.join(" "))
}

/// Prints a Markdown table with aligned columns.
pub fn print_table(header: &[&str], rows: &[Vec<String>]) {
    let mut widths: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for row in rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.len());
        }
    }
    let line = |cells: Vec<&str>| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(cell, width)| format!("{cell:<width$}"))
            .collect();
        println!("| {} |", padded.join(" | "));
    };
    line(header.to_vec());
    println!(
        "|{}|",
        widths
            .iter()
            .map(|width| "-".repeat(width + 2))
            .collect::<Vec<_>>()
            .join("|")
    );
    for row in rows {
        line(row.iter().map(String::as_str).collect());
    }
}
