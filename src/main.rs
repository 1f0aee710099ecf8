//! The `luxlint` command line. Exit codes: 0 nothing at or above the failure level,
//! 1 findings, 2 usage, configuration or I/O error. Results go to stdout, logs to stderr.

use std::path::PathBuf;
use std::process::ExitCode;

use luxlint::check::{self, Options};
use luxlint::fix::{self, FixMode};
use luxlint::lint::{Config, Severity};
use luxlint::report::{self, Format};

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

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("check") => check_command(&args[1..]),
        Some("rules") => rules_command(&args[1..]),
        Some("explain") => explain_command(&args[1..]),
        Some("dump") => dump_command(&args[1..]),
        Some("--help" | "-h" | "help") => {
            print!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some("--version" | "-V") => {
            println!("luxlint {}", env!("CARGO_PKG_VERSION"));
            ExitCode::SUCCESS
        }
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

fn load_config(args: &CheckArgs) -> Result<Config, String> {
    let path = match &args.config {
        Some(p) => Some(p.clone()),
        None => Config::discover(&args.paths[0]),
    };
    let mut config = match path {
        Some(p) => Config::load(&p).map_err(|e| e.to_string())?,
        None => Config::default(),
    };
    let known = |id: &String| {
        luxlint::rules::by_id(id).is_some()
            || luxlint::lint::Category::ALL
                .iter()
                .any(|c| c.as_str() == id)
    };
    if let Some(bad) = args.select.iter().chain(&args.ignore).find(|id| !known(id)) {
        return Err(format!("`{bad}` is neither a rule nor a category"));
    }
    if !args.select.is_empty() {
        config.select = args.select.clone();
    }
    config.ignore.extend(args.ignore.iter().cloned());
    if args.fail_on.is_some() {
        config.fail_on = args.fail_on;
    }
    Ok(config)
}

fn check_command(args: &[String]) -> ExitCode {
    let args = match parse_check_args(args) {
        Ok(a) => a,
        Err(e) => return usage_error(&e),
    };
    if let Some(missing) = args.paths.iter().find(|p| !p.exists()) {
        eprintln!("luxlint: {}: no such file or directory", missing.display());
        return ExitCode::from(2);
    }
    let config = match load_config(&args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("luxlint: configuration error: {e}");
            return ExitCode::from(2);
        }
    };
    let fail_on = config.fail_on.unwrap_or(Severity::Error);
    let options = Options {
        config,
        asset_paths: args.asset_paths.clone(),
    };
    let files = check::discover(&args.paths);
    let mut reports = check::check_files(&files, &options);
    let mode = FixMode {
        unsafe_fixes: args.unsafe_fixes,
    };
    if args.fix || args.diff {
        let mut plans = fix::plan(&reports, mode);
        if args.diff {
            for p in plans.iter().filter(|p| p.refused.is_none()) {
                print!("{}", fix::unified_diff(&p.path, &p.original, &p.fixed));
            }
            return ExitCode::SUCCESS;
        }
        fix::apply(&mut plans, &reports, &files, &options, mode);
        for p in &plans {
            match &p.refused {
                Some(why) => eprintln!("luxlint: left {} untouched: {why}", p.path.display()),
                None => eprintln!(
                    "luxlint: fixed {} issue(s) in {}",
                    p.applied,
                    p.path.display()
                ),
            }
        }
        reports = check::check_files(&files, &options);
    }
    print!("{}", report::render(args.format, &reports));
    let failing = reports
        .iter()
        .flat_map(|r| &r.diagnostics)
        .any(|d| d.severity >= fail_on);
    let io_error = reports
        .iter()
        .any(|r| r.status == check::FileStatus::Unreadable);
    if io_error {
        return ExitCode::from(2);
    }
    if failing && !args.exit_zero {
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
    if json {
        let rules: Vec<_> = luxlint::rules::all()
            .iter()
            .map(|r| {
                let m = r.meta();
                serde_json::json!({
                    "id": m.id, "category": m.category.as_str(), "severity": m.severity.as_str(),
                    "fix": m.fix.as_str(), "usd_core": m.usd_core, "summary": m.summary,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&rules).unwrap_or_default()
        );
    } else {
        for r in luxlint::rules::all() {
            let m = r.meta();
            println!(
                "{:<34} {:<13} {:<8} {:<6} {}",
                m.id,
                m.category.as_str(),
                m.severity.as_str(),
                m.fix.as_str(),
                m.summary
            );
        }
    }
    ExitCode::SUCCESS
}

fn explain_command(args: &[String]) -> ExitCode {
    let Some(id) = args.first() else {
        return usage_error("`explain` needs a rule id");
    };
    match luxlint::rules::doc(id) {
        Some(doc) => {
            print!("{doc}");
            ExitCode::SUCCESS
        }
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
        println!("{}", luxlint::dump::layer_record(&file));
    }
    status
}
