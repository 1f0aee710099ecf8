//! The `luxlint` command line. Exit codes: 0 nothing at or above the failure level,
//! 1 findings, 2 usage, configuration or I/O error. Results go to stdout, logs to stderr.

#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use luxlint::check::{self, Job, Options};
use luxlint::fix::{self, FixMode};
use luxlint::lint::{Config, Severity};
use luxlint::report::{self, Format};

/// mimalloc, as ruff and oxc use: the model is millions of small allocations freed
/// together, which glibc's allocator served at a sixth of all CPU (see docs/benchmarks.md).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

const USAGE: &str = "\
usage:
  luxlint check [PATH ...] [--format full|concise|json|github|sarif] [--config FILE]
                [--asset-path DIR]... [--select IDS] [--ignore IDS] [--fail-on LEVEL]
                [--strict] [--exit-zero] [--fix] [--unsafe-fixes] [--diff]
  luxlint rules [--format json]
  luxlint explain RULE-ID
  luxlint dump [--format json] FILE...
";

fn usage_error(message: &str) -> ExitCode {
    eprintln!("luxlint: {message}\n{USAGE}");
    ExitCode::from(2)
}

/// Why stdout took no more output.
#[derive(PartialEq)]
enum StdoutClosed {
    /// The reader closed the pipe (`| head`): its choice, not an error.
    ByReader,
    /// A write error, already reported on stderr: an I/O error (exit 2).
    Failed,
}

/// Writes `text` to stdout.
fn write_stdout(text: &str) -> Result<(), StdoutClosed> {
    let mut stdout = std::io::stdout().lock();
    stdout_closed(
        stdout
            .write_all(text.as_bytes())
            .and_then(|()| stdout.flush()),
    )
}

/// What a failed write to stdout means.
fn stdout_closed(written: std::io::Result<()>) -> Result<(), StdoutClosed> {
    written.map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            StdoutClosed::ByReader
        } else {
            eprintln!("luxlint: cannot write to stdout: {e}");
            StdoutClosed::Failed
        }
    })
}

/// The exit code of a command whose whole output is `text`.
fn print_all(text: &str) -> ExitCode {
    match write_stdout(text) {
        Err(StdoutClosed::Failed) => ExitCode::from(2),
        _ => ExitCode::SUCCESS,
    }
}

fn main() -> ExitCode {
    // A layer may nest as deep as usd-core reads (5.8 * 10^4 prims): composing, judging,
    // writing and dropping it recurse that deep, past the main thread's 8 MiB.
    let command = std::thread::Builder::new()
        .stack_size(luxlint::lint::WORKER_STACK_BYTES)
        .spawn(run);
    match command {
        Ok(thread) => thread
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
        // Without a thread for it (out of memory), on this one.
        Err(_) => run(),
    }
}

fn run() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("check") => check_command(&args[1..]),
        Some("rules") => rules_command(&args[1..]),
        Some("explain") => explain_command(&args[1..]),
        Some("dump") => dump_command(&args[1..]),
        Some("--help" | "-h" | "help") => print_all(USAGE),
        Some("--version" | "-V") => print_all(&format!("luxlint {}\n", env!("CARGO_PKG_VERSION"))),
        Some(other) => usage_error(&format!("unknown command `{other}`")),
        None => usage_error("a command is required"),
    }
}

struct CheckArgs {
    paths: Vec<PathBuf>,
    format: Format,
    config: Option<PathBuf>,
    asset_paths: Vec<PathBuf>,
    select: Vec<String>,
    ignore: Vec<String>,
    fail_on: Option<Severity>,
    exit_zero: bool,
    fix: bool,
    unsafe_fixes: bool,
    diff: bool,
}

fn parse_check_args(args: &[String]) -> Result<CheckArgs, String> {
    let mut parsed = CheckArgs {
        paths: Vec::new(),
        format: Format::Full,
        config: None,
        asset_paths: Vec::new(),
        select: Vec::new(),
        ignore: Vec::new(),
        fail_on: None,
        exit_zero: false,
        fix: false,
        unsafe_fixes: false,
        diff: false,
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v.to_string())),
            _ => (arg.as_str(), None),
        };
        let mut value = |name: &str| -> Result<String, String> {
            inline
                .clone()
                .or_else(|| it.next().cloned())
                .ok_or_else(|| format!("`{name}` needs a value"))
        };
        match flag {
            "--format" => {
                let v = value("--format")?;
                parsed.format = Format::parse(&v).ok_or_else(|| format!("unknown format `{v}`"))?;
            }
            "--config" => parsed.config = Some(PathBuf::from(value("--config")?)),
            "--asset-path" => parsed
                .asset_paths
                .push(PathBuf::from(value("--asset-path")?)),
            "--select" => parsed
                .select
                .extend(value("--select")?.split(',').map(str::to_string)),
            "--ignore" => parsed
                .ignore
                .extend(value("--ignore")?.split(',').map(str::to_string)),
            "--fail-on" => {
                let v = value("--fail-on")?;
                parsed.fail_on =
                    Some(Severity::parse(&v).ok_or_else(|| format!("unknown level `{v}`"))?);
            }
            "--strict" => parsed.fail_on = Some(Severity::Warning),
            "--exit-zero" => parsed.exit_zero = true,
            "--fix" => parsed.fix = true,
            "--unsafe-fixes" => parsed.unsafe_fixes = true,
            "--diff" => parsed.diff = true,
            f if f.starts_with('-') => return Err(format!("unknown option `{f}`")),
            path => parsed.paths.push(PathBuf::from(path)),
        }
    }
    if parsed.paths.is_empty() {
        parsed.paths.push(PathBuf::from("."));
    }
    Ok(parsed)
}

/// Applies the command line's selection and failure level over a config file's.
fn with_overrides(mut config: Config, args: &CheckArgs) -> Config {
    // Like ruff: the command line's --select is the last word on which rules run, so it
    // replaces the file's select and ignore; --ignore adds to whatever is in force.
    if !args.select.is_empty() {
        config.select = args.select.clone();
        config.ignore.clear();
    }
    config.ignore.extend(args.ignore.iter().cloned());
    if args.fail_on.is_some() {
        config.fail_on = args.fail_on;
    }
    config
}

/// The options for every file: `--config` for all, or each file's nearest luxlint.toml
/// (each distinct one loaded once). Index `i` of the second vector is file `i`'s options.
fn options_per_file(
    args: &CheckArgs,
    files: &[PathBuf],
) -> Result<(Vec<Options>, Vec<usize>), String> {
    if let Some(bad) = args
        .select
        .iter()
        .chain(&args.ignore)
        .find(|id| !luxlint::lint::config::known_selector(id))
    {
        return Err(format!("`{bad}` is neither a rule nor a category"));
    }
    let make = |config: Config| Options {
        config: with_overrides(config, args),
        asset_paths: args.asset_paths.clone(),
        extra_rules: Vec::new(),
    };
    if let Some(path) = &args.config {
        let config = Config::load(path).map_err(|e| e.to_string())?;
        return Ok((vec![make(config)], vec![0; files.len()]));
    }
    let mut by_dir: HashMap<PathBuf, Option<PathBuf>> = HashMap::new();
    let mut by_config: HashMap<Option<PathBuf>, usize> = HashMap::new();
    let mut options = Vec::new();
    let mut index = Vec::with_capacity(files.len());
    for file in files {
        let dir = file
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf();
        let found = by_dir
            .entry(dir.clone())
            .or_insert_with(|| Config::discover(&dir))
            .clone();
        let i = match by_config.get(&found) {
            Some(&i) => i,
            None => {
                let config = match &found {
                    Some(path) => Config::load(path).map_err(|e| e.to_string())?,
                    None => Config::default(),
                };
                options.push(make(config));
                by_config.insert(found, options.len() - 1);
                options.len() - 1
            }
        };
        index.push(i);
    }
    Ok((options, index))
}

/// How many rounds `--fix` runs: fixes that overlap one applied in a round wait for the
/// next; a fix that keeps re-appearing must not loop forever.
const MAX_FIX_ROUNDS: usize = 10;

fn check_command(args: &[String]) -> ExitCode {
    let args = match parse_check_args(args) {
        Ok(a) => a,
        Err(e) => return usage_error(&e),
    };
    let found = check::walk(&args.paths);
    let mut io_error = !found.errors.is_empty();
    for error in &found.errors {
        eprintln!("luxlint: {error}");
    }
    for skipped in &found.skipped {
        eprintln!(
            "luxlint: skipping {}: not a layer (.usda, .usd or .usdc)",
            skipped.display()
        );
    }
    if found.files.is_empty() {
        eprintln!("luxlint: no layers (.usda, .usd) found");
    }
    let files = found.files;
    let (options, option_of) = match options_per_file(&args, &files) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("luxlint: configuration error: {e}");
            return ExitCode::from(2);
        }
    };
    let jobs: Vec<Job> = files
        .iter()
        .zip(&option_of)
        .map(|(path, &i)| Job {
            path,
            options: &options[i],
        })
        .collect();
    // With --fix the files are checked again after each round of fixes.
    let mut reports = if args.fix {
        check::check_jobs(&jobs)
    } else if args.diff {
        check::check_jobs_before_exit(&jobs)
    } else {
        check::check_jobs_to_report(&jobs)
    };
    let mode = FixMode {
        unsafe_fixes: args.unsafe_fixes,
    };
    if args.diff {
        let plans = fix::plan(&reports, mode);
        let mut changes = 0;
        for p in &plans {
            match &p.refused {
                Some(why) => eprintln!(
                    "luxlint: would leave {} untouched: {why}",
                    p.display_path().display()
                ),
                None => {
                    changes += p.applied;
                    let diff = fix::unified_diff(&p.display_path(), &p.original, &p.fixed);
                    if let Err(closed) = write_stdout(&diff) {
                        io_error |= closed == StdoutClosed::Failed;
                        break;
                    }
                }
            }
        }
        eprintln!("luxlint: {changes} fix(es) would be applied");
        return if io_error || reports.iter().any(|r| r.status.is_failure()) {
            ExitCode::from(2)
        } else if changes > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        };
    }
    if args.fix {
        let mut total = 0;
        for _ in 0..MAX_FIX_ROUNDS {
            let mut plans = fix::plan(&reports, mode);
            fix::apply(&mut plans, &reports, &jobs);
            let mut applied = 0;
            for p in &plans {
                match &p.refused {
                    Some(why) => {
                        eprintln!(
                            "luxlint: left {} untouched: {why}",
                            p.display_path().display()
                        )
                    }
                    None => applied += p.applied,
                }
            }
            if applied == 0 {
                break;
            }
            total += applied;
            reports = check::check_jobs(&jobs);
        }
        eprintln!("luxlint: applied {total} fix(es)");
    }
    let color = args.format == Format::Full
        && std::io::stdout().is_terminal()
        && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    let written = {
        let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
        report::write(args.format, &reports, color, &mut stdout).and_then(|()| stdout.flush())
    };
    if stdout_closed(written) == Err(StdoutClosed::Failed) {
        return ExitCode::from(2);
    }
    io_error |= reports.iter().any(|r| r.status.is_failure());
    let failing = reports.iter().zip(&option_of).any(|(r, &i)| {
        let fail_on = options[i].config.fail_on.unwrap_or(Severity::Error);
        [Severity::Info, Severity::Warning, Severity::Error]
            .into_iter()
            .any(|s| s >= fail_on && r.diagnostics.count(s) > 0)
    });
    // The process ends next: freeing 10^5 findings one by one kept a large check's
    // answer waiting a quarter of a second, and the system takes the memory back at once.
    std::mem::forget(reports);
    if io_error {
        ExitCode::from(2)
    } else if failing && !args.exit_zero {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

fn rules_command(args: &[String]) -> ExitCode {
    let json = args
        .windows(2)
        .any(|w| w[0] == "--format" && w[1] == "json")
        || args.iter().any(|a| a == "--format=json");
    let metas = luxlint::rules::all()
        .iter()
        .map(|r| r.meta())
        .chain(check::ENGINE_RULES.iter().copied());
    if json {
        let rules: Vec<_> = metas
            .map(|m| {
                serde_json::json!({
                    "id": m.id, "category": m.category.as_str(), "severity": m.severity.as_str(),
                    "fix": m.fix.as_str(), "usd_core": m.usd_core, "summary": m.summary,
                })
            })
            .collect();
        print_all(&(serde_json::to_string_pretty(&rules).unwrap_or_default() + "\n"))
    } else {
        let table: String = metas
            .map(|m| {
                format!(
                    "{:<34} {:<13} {:<8} {:<6} {}\n",
                    m.id,
                    m.category.as_str(),
                    m.severity.as_str(),
                    m.fix.as_str(),
                    m.summary
                )
            })
            .collect();
        print_all(&table)
    }
}

fn explain_command(args: &[String]) -> ExitCode {
    let Some(id) = args.first() else {
        return usage_error("`explain` needs a rule id");
    };
    match luxlint::lint::config::rule_meta(id) {
        Some(meta) => print_all(meta.doc),
        None => usage_error(&format!("there is no rule `{id}` (see `luxlint rules`)")),
    }
}

fn dump_command(args: &[String]) -> ExitCode {
    let mut files = Vec::new();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--format" => {
                if it.next().map(String::as_str) != Some("json") {
                    return usage_error("`dump` only has --format json");
                }
            }
            "--format=json" => {}
            a if a.starts_with('-') => return usage_error(&format!("unknown option `{a}`")),
            path => files.push(PathBuf::from(path)),
        }
    }
    if files.is_empty() {
        return usage_error("`dump` needs a file");
    }
    let mut status = ExitCode::SUCCESS;
    for file in files {
        if !file.is_file() {
            eprintln!("luxlint: {}: no such file", file.display());
            status = ExitCode::from(2);
            continue;
        }
        if let Err(closed) = write_stdout(&format!("{}\n", luxlint::dump::layer_record(&file))) {
            if closed == StdoutClosed::Failed {
                status = ExitCode::from(2);
            }
            break;
        }
    }
    status
}
