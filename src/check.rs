//! `luxlint check`: find the layers, compose each one's stage, run the rules, apply
//! suppressions, and turn spans into file / line / column. Files run in parallel; the
//! output order is deterministic (by path, then position). A file that cannot be read,
//! is binary, or trips a bug in a rule gets a report of its own; it never takes other
//! files' results down with it.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Serialize, Serializer};

use crate::compose::{LayerId, LayerSet, LoadError, Stage};
use crate::lint::config::rule_meta;
use crate::lint::suppress;
use crate::lint::{
    Category, Config, Context, Diagnostic, Fix, FixAvailability, Needs, Rule, RuleMeta, Severity,
};
use crate::source::{LineIndex, Span};

/// How a file fared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FileStatus {
    Ok,
    SyntaxError,
    Unreadable,
    NotText,
    /// A rule panicked on this file (a luxlint bug); the other files are unaffected.
    InternalError,
}

impl FileStatus {
    /// Could luxlint not do its job on this file (exit status 2)?
    pub fn is_failure(self) -> bool {
        matches!(self, FileStatus::Unreadable | FileStatus::InternalError)
    }
}

/// Paths go into reports as text even when they are not UTF-8 (lossily, never an error).
fn lossy_path<P: AsRef<Path>, S: Serializer>(path: &P, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(&path.as_ref().to_string_lossy())
}

/// A position in a file, 1-based; columns count Unicode scalar values, and the end is
/// the position just after the last character.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Position {
    /// Shared by every position in the file: a report can hold 10^5 of them.
    #[serde(serialize_with = "lossy_path")]
    pub file: Arc<Path>,
    pub line: u32,
    pub column: u32,
    pub end_line: u32,
    pub end_column: u32,
    #[serde(skip)]
    pub span: Span,
}

/// A secondary location of a diagnostic.
#[derive(Clone, Debug, Serialize)]
pub struct LocatedLabel {
    #[serde(flatten)]
    pub position: Position,
    pub message: String,
}

/// One replacement of a fix, at a file position.
#[derive(Clone, Debug, Serialize)]
pub struct LocatedEdit {
    #[serde(flatten)]
    pub position: Position,
    pub replacement: String,
    /// The text the span held when it was checked: a fix is refused if the file changed.
    #[serde(skip)]
    pub original: String,
}

/// A fix with every edit at a file position.
#[derive(Clone, Debug, Serialize)]
pub struct LocatedFix {
    pub applicability: FixAvailability,
    pub message: String,
    pub edits: Vec<LocatedEdit>,
}

/// A diagnostic with every span turned into a file position.
#[derive(Clone, Debug, Serialize)]
pub struct Located {
    pub rule: &'static str,
    pub severity: Severity,
    /// Texts as boxes, not Strings: with them a located finding fits in the size of the
    /// finding it is made from (see `fix`).
    pub message: Box<str>,
    #[serde(flatten)]
    pub position: Position,
    pub prim: Option<Box<str>>,
    pub property: Option<Box<str>>,
    pub labels: Vec<LocatedLabel>,
    pub help: Option<Cow<'static, str>>,
    /// Boxed, so a located finding is no larger than the finding it is made from: the
    /// findings vector is then turned into the located one in place (10^5 findings:
    /// the two at once were the peak of a check).
    pub fix: Option<Box<LocatedFix>>,
    pub data: Option<crate::lint::Data>,
}

// The in-place conversion in `check_file_on` needs this (and equal alignment).
const _: () = assert!(
    std::mem::size_of::<Located>() <= std::mem::size_of::<Diagnostic>()
        && std::mem::align_of::<Located>() == std::mem::align_of::<Diagnostic>()
);

/// Everything found for one root layer.
#[derive(Clone, Debug)]
pub struct FileReport {
    /// The path as it was given or discovered.
    pub path: PathBuf,
    pub status: FileStatus,
    pub diagnostics: Vec<Located>,
    /// Canonical paths of every layer the stage opened (the root first), so a fix to one
    /// of them re-checks exactly the roots that use it.
    pub layers: Vec<PathBuf>,
}

/// What to check with.
#[derive(Clone, Default)]
pub struct Options {
    pub config: Config,
    /// Asset search paths from the command line (before the config's).
    pub asset_paths: Vec<PathBuf>,
    /// Rules supplied by the embedding program, run after the registry's.
    pub extra_rules: Vec<&'static dyn Rule>,
}

impl std::fmt::Debug for Options {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Options")
            .field("config", &self.config)
            .field("asset_paths", &self.asset_paths)
            .field(
                "extra_rules",
                &self
                    .extra_rules
                    .iter()
                    .map(|r| r.meta().id)
                    .collect::<Vec<_>>(),
            )
            .finish()
    }
}

const NOT_TEXT_DOC: &str = "\
# not-text-layer

A `.usd` file that is a binary crate (usdc) layer, or bytes that are not UTF-8 text.
luxlint reads USDA text only, so nothing in the file was checked. Convert it with
`usdcat --usdFormat usda in.usd -o out.usda` to lint it, or list it in `per-file-ignores`.
";

const UNREADABLE_DOC: &str = "\
# unreadable-file

The file could not be read (it does not exist, or permissions or the disk refused). The
other files are still checked; luxlint exits with status 2.
";

const INTERNAL_DOC: &str = "\
# internal-error

A rule failed on this file: a bug in luxlint. The other files are still checked; luxlint
exits with status 2. Please report it with the file.
";

/// A binary or non-UTF-8 layer: luxlint cannot check it (warning: it is valid USD).
pub const NOT_TEXT_LAYER: &RuleMeta = &RuleMeta {
    id: "not-text-layer",
    category: Category::Composition,
    severity: Severity::Warning,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a binary (usdc) or non-UTF-8 layer luxlint cannot read",
    needs: Needs::File,
    options: &[],
    doc: NOT_TEXT_DOC,
};

/// A file that could not be read at all.
pub const UNREADABLE_FILE: &RuleMeta = &RuleMeta {
    id: "unreadable-file",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "a file that cannot be read",
    needs: Needs::File,
    options: &[],
    doc: UNREADABLE_DOC,
};

/// A rule panicked on the file.
pub const INTERNAL_ERROR: &RuleMeta = &RuleMeta {
    id: "internal-error",
    category: Category::Composition,
    severity: Severity::Error,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "luxlint failed on this file (a bug)",
    needs: Needs::File,
    options: &[],
    doc: INTERNAL_DOC,
};

/// Diagnostics the engine reports about files it could not check. They are not in the
/// rule registry (there is no layer to show an example in), but configs and `explain`
/// know them by id.
pub const ENGINE_RULES: &[&RuleMeta] = &[NOT_TEXT_LAYER, UNREADABLE_FILE, INTERNAL_ERROR];

/// Extensions of files that are layers (a `.usdc` named explicitly is reported not-text).
const LAYER_EXTENSIONS: [&str; 3] = ["usda", "usd", "usdc"];

/// What walking the given paths found.
#[derive(Debug, Default)]
pub struct Discovery {
    /// Layer files, sorted and deduplicated. Missing paths named explicitly are kept, so
    /// they are reported as unreadable.
    pub files: Vec<PathBuf>,
    /// Explicit paths skipped because they are not layers.
    pub skipped: Vec<PathBuf>,
    /// Folders or entries that could not be walked, with the reason.
    pub errors: Vec<String>,
}

/// Finds the layers under the given paths: a file named explicitly is checked (if it is a
/// layer: `.usda`, `.usd` or `.usdc`); folders are walked for `.usda` and `.usd` files,
/// respecting .gitignore (and .ignore) files, and never descending into `.git`.
pub fn walk(paths: &[PathBuf]) -> Discovery {
    let mut found = Discovery::default();
    let is_layer = |p: &Path, allowed: &[&str]| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| allowed.contains(&e))
    };
    for path in paths {
        if !path.is_dir() {
            if !path.exists() || is_layer(path, &LAYER_EXTENSIONS) {
                found.files.push(path.clone());
            } else {
                found.skipped.push(path.clone());
            }
            continue;
        }
        let walker = ignore::WalkBuilder::new(path)
            .hidden(false)
            .require_git(false)
            .filter_entry(|e| e.file_name() != ".git")
            .build();
        for entry in walker {
            match entry {
                Ok(entry) => {
                    let p = entry.path();
                    if is_layer(p, &LAYER_EXTENSIONS[..2])
                        && entry.file_type().is_some_and(|t| t.is_file())
                    {
                        found.files.push(p.to_path_buf());
                    }
                }
                Err(e) => found.errors.push(e.to_string()),
            }
        }
    }
    found.files.sort();
    found.files.dedup();
    found
}

/// The layer files under the given paths (see [`walk`]).
pub fn discover(paths: &[PathBuf]) -> Vec<PathBuf> {
    walk(paths).files
}

/// One root layer to check and the options to check it with.
#[derive(Clone, Copy, Debug)]
pub struct Job<'a> {
    pub path: &'a Path,
    pub options: &'a Options,
}

/// Checks every file with the same options, in parallel on the available cores.
pub fn check_files(files: &[PathBuf], options: &Options) -> Vec<FileReport> {
    let jobs: Vec<Job> = files.iter().map(|path| Job { path, options }).collect();
    check_jobs(&jobs)
}

/// Checks every job, in parallel on the available cores; reports come back in job order.
pub fn check_jobs(jobs: &[Job]) -> Vec<FileReport> {
    check_jobs_releasing(jobs, Release::Free)
}

/// [`check_jobs`] for a run that ends when the reports are written: a single file's
/// layers and stage are left to the exit (see [`Release::AtExit`]).
pub fn check_jobs_before_exit(jobs: &[Job]) -> Vec<FileReport> {
    let release = if jobs.len() == 1 {
        Release::AtExit
    } else {
        // Files in parallel: a finished file's memory is what the next ones reuse.
        Release::Free
    };
    check_jobs_releasing(jobs, release)
}

/// What becomes of a checked file's layers and composed stage.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Release {
    /// Freed (a large set on a thread of its own).
    Free,
    /// Left to the process's exit, which follows the check: the system takes the memory
    /// back at once, where freeing the model allocation by allocation costs 1.5% of the
    /// instructions of a 10 MB light-heavy check and 3.5% of a 20 MB one (clang's
    /// `-disable-free` does the same).
    AtExit,
}

fn check_jobs_releasing(jobs: &[Job], release: Release) -> Vec<FileReport> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = cores.min(jobs.len().max(1));
    // Fewer files than cores: the spare cores run rules within a file.
    let rule_threads = (cores / workers).max(1);
    // Each file is guarded on its own, so a worker itself never panics.
    let mut reports = crate::lint::map_in_parallel(jobs, workers, |job| {
        check_guarded(job.path, job.options, rule_threads, release)
    });
    dedup_shared(&mut reports);
    reports
}

/// Sorts findings by file, line, column and rule, ties in the order found. A stable
/// sort of the findings themselves takes scratch space for half of them (18 MB for
/// 10^5); sorting small keys and then moving each finding once takes two keys each.
fn sort_located(located: &mut [Located]) {
    // Files and rules are ranked once, and a finding's key read from it once, not at
    // every comparison (each a cache miss in 10^5 findings). Paths compare as bytes,
    // which is cheaper than Path's component-wise order.
    let mut files = RunRanks::new(located.iter().map(|d| d.position.file.as_os_str()));
    let mut rules = RunRanks::new(located.iter().map(|d| d.rule));
    // The index fits: 2^32 findings would take hundreds of gigabytes.
    let mut keys: Vec<([u32; 4], u32)> = located
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let file = files.rank(d.position.file.as_os_str());
            let p = &d.position;
            ([file, p.line, p.column, rules.rank(d.rule)], i as u32)
        })
        .collect();
    // The findings come rule by rule, each rule's in stage order: a merge of those runs
    // (the standard stable sort) is cheaper than a sort blind to them. The index last keeps
    // ties in the order found.
    keys.sort();
    let mut order: Vec<u32> = keys.into_iter().map(|(_, i)| i).collect();
    // Position i takes the finding at order[i]: follow each cycle of the permutation,
    // marking positions done by pointing them at themselves.
    for start in 0..order.len() {
        let mut current = start;
        while order[current] as usize != start {
            let next = order[current] as usize;
            located.swap(current, next);
            order[current] = current as u32;
            current = next;
        }
        order[current] = current as u32;
    }
}

/// Ranks values in their sorted order, each run of one value (the same reference) looked
/// up once: a report's findings share one path per file and one id per rule, in long runs.
struct RunRanks<'v, T: ?Sized> {
    sorted: Vec<&'v T>,
    last: Option<(&'v T, u32)>,
}

impl<'v, T: Ord + ?Sized> RunRanks<'v, T> {
    fn new(values: impl Iterator<Item = &'v T>) -> Self {
        let mut sorted: Vec<&T> = Vec::new();
        for value in values {
            if !sorted.last().is_some_and(|&last| std::ptr::eq(last, value)) {
                sorted.push(value);
            }
        }
        sorted.sort_unstable();
        sorted.dedup();
        RunRanks { sorted, last: None }
    }

    fn rank(&mut self, value: &'v T) -> u32 {
        match self.last {
            Some((known, rank)) if std::ptr::eq(known, value) => rank,
            _ => {
                let rank = self.sorted.partition_point(|&v| v < value) as u32;
                self.last = Some((value, rank));
                rank
            }
        }
    }
}

/// A spec that several prims share (instances, a class, an asset referenced twice) can
/// give each of them the same finding: it shows once. `located` is sorted, so equal
/// findings are neighbours, among those at one position for one rule.
fn drop_repeated(located: &mut Vec<Located>) {
    let mut keep = vec![true; located.len()];
    let mut run_start = 0;
    for i in 1..located.len() {
        let (first, this) = (&located[run_start], &located[i]);
        let same_place = first.rule == this.rule
            && first.position.line == this.position.line
            && first.position.column == this.position.column
            && first.position.file == this.position.file;
        if !same_place {
            run_start = i;
            continue;
        }
        keep[i] = !(run_start..i).any(|j| {
            keep[j]
                && located[j].position.span == this.position.span
                && located[j].message == this.message
        });
    }
    let mut keep = keep.into_iter();
    located.retain(|_| keep.next().unwrap_or(true));
}

/// A finding in a shared asset shows once (in the first report that has it), not once
/// per root whose stage uses the asset.
pub fn dedup_shared(reports: &mut [FileReport]) {
    // Within one report repeats are gone already (`drop_repeated`).
    if reports.len() < 2 {
        return;
    }
    // Only a file that findings of two reports point into can repeat a finding: the
    // others' findings are not hashed (a directory of independent layers has none).
    let mut reports_of_file: HashMap<&Path, (usize, bool)> = HashMap::new();
    for (index, report) in reports.iter().enumerate() {
        let mut last: Option<&Path> = None;
        for d in &report.diagnostics {
            let file = &*d.position.file;
            if last == Some(file) {
                continue;
            }
            last = Some(file);
            let (first, shared) = reports_of_file.entry(file).or_insert((index, false));
            *shared |= *first != index;
        }
    }
    let mut seen = HashSet::new();
    let first_seen: Vec<Vec<bool>> = reports
        .iter()
        .map(|report| {
            report
                .diagnostics
                .iter()
                .map(|d| {
                    let file = &*d.position.file;
                    !reports_of_file[file].1
                        || seen.insert((d.rule, file, d.position.span, &*d.message))
                })
                .collect()
        })
        .collect();
    for (report, first_seen) in reports.iter_mut().zip(first_seen) {
        let mut first_seen = first_seen.into_iter();
        report
            .diagnostics
            .retain(|_| first_seen.next().unwrap_or(true));
    }
}

/// [`check_file`], turning a panic into an `internal-error` report for that file alone.
fn check_guarded(
    path: &Path,
    options: &Options,
    rule_threads: usize,
    release: Release,
) -> FileReport {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        check_file_releasing(path, options, rule_threads, release)
    }))
    .unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        let mut d = file_level(
            INTERNAL_ERROR,
            format!("luxlint failed on this file: {why}"),
            path,
        );
        d.help = Some("this is a luxlint bug; please report it with the file".into());
        FileReport {
            path: path.to_path_buf(),
            status: FileStatus::InternalError,
            diagnostics: vec![d],
            layers: vec![canonical(path)],
        }
    })
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// How a file is named in reports: relative to the working directory when it is below it.
pub fn report_path(path: &Path) -> PathBuf {
    crate::lint::display_path(&canonical(path))
}

fn position(file: &Arc<Path>, text: &str, index: &LineIndex, span: Span) -> Position {
    let start = index.line_col(text, span.start);
    let end = index.line_col(text, span.end.max(span.start));
    Position {
        file: Arc::clone(file),
        line: start.line,
        column: start.column,
        end_line: end.line,
        end_column: end.column,
        span,
    }
}

/// A diagnostic about a whole file, at line 1, column 1.
fn file_level(meta: &RuleMeta, message: String, file: &Path) -> Located {
    Located {
        rule: meta.id,
        severity: meta.severity,
        message: message.into(),
        position: Position {
            file: report_path(file).into(),
            line: 1,
            column: 1,
            end_line: 1,
            end_column: 1,
            span: Span::default(),
        },
        prim: None,
        property: None,
        labels: Vec::new(),
        help: None,
        fix: None,
        data: None,
    }
}

/// Checks one root layer, its rules on one thread.
pub fn check_file(path: &Path, options: &Options) -> FileReport {
    check_file_on(path, options, 1)
}

/// Checks one root layer with its rules spread over `rule_threads` threads.
pub fn check_file_on(path: &Path, options: &Options, rule_threads: usize) -> FileReport {
    check_file_releasing(path, options, rule_threads, Release::Free)
}

fn check_file_releasing(
    path: &Path,
    options: &Options,
    rule_threads: usize,
    release: Release,
) -> FileReport {
    let config = &options.config;
    let mut layers = LayerSet::default();
    layers.search_paths = options
        .asset_paths
        .iter()
        .chain(&config.asset_paths)
        .cloned()
        .collect();
    let root = match layers.load_closure(path) {
        Ok(root) => root,
        Err(error) => return unloadable_report(path, error, config),
    };
    // The spare cores that run rules within a file compose its stage too.
    let stage = Stage::compose_on(&layers, root, rule_threads);
    let ctx = Context::new(&stage, config);
    let rules: Vec<&dyn Rule> = crate::rules::all()
        .iter()
        .chain(&options.extra_rules)
        .copied()
        .filter(|rule| {
            let meta = rule.meta();
            config.selected(meta.id, meta.category)
                && !(matches!(meta.needs, Needs::Lights | Needs::EachLight)
                    && ctx.lights.is_empty())
        })
        .collect();
    let (mut diagnostics, suppressions) =
        if rule_threads > 1 && text_size(&layers) >= BESIDE_THE_RULES {
            rules_beside_suppressions(&ctx, &rules, rule_threads)
        } else {
            let diagnostics = crate::lint::run_rules(&ctx, &rules, rule_threads);
            (diagnostics, suppress::collect(&stage))
        };
    // A rule may lower its own severity for a finding; the config's word is final.
    let configured: Vec<(&str, Severity)> = rules
        .iter()
        .map(|rule| rule.meta())
        .filter(|meta| {
            config
                .rules
                .get(meta.id)
                .is_some_and(|r| r.severity.is_some())
        })
        .map(|meta| (meta.id, config.severity(meta.id, meta.severity)))
        .collect();
    if !configured.is_empty() {
        for d in &mut diagnostics {
            if let Some(&(_, severity)) = configured.iter().find(|(id, _)| *id == d.rule) {
                d.severity = severity;
            }
        }
    }
    // The rules' shared facts (emissions, collections) are done with: free them before
    // the findings are located, which is when memory peaks.
    drop(ctx);
    diagnostics.retain(|d| !ignored_in_its_file(&stage, config, d));
    let diagnostics = apply_suppressions(&stage, options, suppressions, diagnostics);
    let shown_paths: Vec<Arc<Path>> = layers
        .layers
        .iter()
        .map(|l| crate::lint::display_path(&l.path).into())
        .collect();
    let mut located: Vec<Located> = std::thread::scope(|scope| {
        // Locating needs the layers' text only: a large stage's prims are freed beside it
        // (a thread per small file would cost more than it saves).
        if release == Release::AtExit {
            std::mem::forget(stage);
        } else if text_size(&layers) < RELEASED_IN_BACKGROUND {
            drop(stage);
        } else {
            scope.spawn(move || drop(stage));
        }
        locate_all(&layers, root, &shown_paths, diagnostics, rule_threads)
    });
    sort_located(&mut located);
    drop_repeated(&mut located);
    let root_path = layers.get(root).path.clone();
    let mut layer_paths = vec![root_path.clone()];
    layer_paths.extend(
        layers
            .layers
            .iter()
            .map(|l| l.path.clone())
            .filter(|p| *p != root_path),
    );
    match release {
        Release::Free => free(layers),
        Release::AtExit => std::mem::forget(layers),
    }
    FileReport {
        path: path.to_path_buf(),
        status: FileStatus::Ok,
        diagnostics: located,
        layers: layer_paths,
    }
}

/// A stage of this much text has its suppressions found on a thread of their own, beside
/// the rules: the search of every prim's opinions would otherwise run after them, on one
/// core while the others wait (5.5 M instructions of the 10 MB light-heavy layer). A small
/// stage's search costs less than starting the thread.
const BESIDE_THE_RULES: usize = 8 << 20;

/// [`crate::lint::run_rules`], and [`suppress::collect`] on a thread beside them.
fn rules_beside_suppressions(
    ctx: &Context,
    rules: &[&dyn Rule],
    rule_threads: usize,
) -> (Vec<Diagnostic>, Vec<suppress::Suppression>) {
    std::thread::scope(|scope| {
        let search =
            std::thread::Builder::new().spawn_scoped(scope, || suppress::collect(ctx.stage));
        let diagnostics = crate::lint::run_rules(ctx, rules, rule_threads);
        let suppressions = match search {
            Ok(search) => search
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            // No thread to be had: the search runs here, after the rules.
            Err(_) => suppress::collect(ctx.stage),
        };
        (diagnostics, suppressions)
    })
}

/// Layer sets with more text than this, and their composed stages, are freed on a thread
/// of their own.
const RELEASED_IN_BACKGROUND: usize = 16 << 20;

/// Frees a layer set. Freeing the model of a 100 MB layer takes about half a second, which
/// the report need not wait for, so a large one is freed beside the rest of the run (a
/// process that exits first just drops it with everything else).
fn free(layers: LayerSet) {
    if text_size(&layers) < RELEASED_IN_BACKGROUND {
        return;
    }
    // If no thread can be started, the set is freed here as usual.
    let _ = std::thread::Builder::new()
        .name("luxlint-release".into())
        .spawn(move || drop(layers));
}

fn text_size(layers: &LayerSet) -> usize {
    layers.layers.iter().map(|l| l.text.len()).sum()
}

/// Is the diagnostic's rule off, by `per-file-ignores`, in the layer it points at?
fn ignored_in_its_file(stage: &Stage, config: &Config, d: &Diagnostic) -> bool {
    let Some(layer) = d.layer else {
        return false;
    };
    // Most configs ignore nothing per file: then no rule's category is looked up (a
    // search of the registry per finding).
    if config.per_file_ignores.is_empty() {
        return false;
    }
    let category = rule_meta(d.rule).map_or(Category::Composition, |m| m.category);
    config.ignored_in(d.rule, category, &stage.layers.get(layer).path)
}

fn unloadable_report(path: &Path, error: LoadError, config: &Config) -> FileReport {
    let canonical_path = canonical(path);
    let (status, meta, message, span) = match &error {
        LoadError::Syntax { offset, message } => (
            FileStatus::SyntaxError,
            crate::rules::syntax_error::META,
            message.clone(),
            Some(*offset),
        ),
        LoadError::NotText => (
            FileStatus::NotText,
            NOT_TEXT_LAYER,
            "not a text layer (binary usdc, or not UTF-8): nothing in it was checked".to_string(),
            None,
        ),
        LoadError::NotFound => (
            FileStatus::Unreadable,
            UNREADABLE_FILE,
            "cannot read the file: it does not exist".to_string(),
            None,
        ),
        LoadError::Io(e) => (
            FileStatus::Unreadable,
            UNREADABLE_FILE,
            format!("cannot read the file: {e}"),
            None,
        ),
    };
    let mut diagnostic = file_level(meta, message, path);
    diagnostic.severity = config.severity(meta.id, meta.severity);
    match (&error, span) {
        (LoadError::Syntax { .. }, Some(offset)) => {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            let offset = offset.min(text.len());
            let end = (offset + 1..=text.len())
                .find(|&e| text.is_char_boundary(e))
                .unwrap_or(offset);
            diagnostic.position = position(
                &crate::lint::display_path(&canonical_path).into(),
                &text,
                &LineIndex::new(&text),
                Span::new(offset, end),
            );
        }
        (LoadError::NotText, _) => {
            diagnostic.help =
                Some("to check it, convert it: usdcat --usdFormat usda in.usd -o out.usda".into());
        }
        _ => {}
    }
    // An unreadable file is always reported: it was not checked, and the exit status says so.
    let reported = status == FileStatus::Unreadable
        || (config.selected(meta.id, meta.category)
            && !config.ignored_in(meta.id, meta.category, &canonical_path));
    FileReport {
        path: path.to_path_buf(),
        status,
        diagnostics: if reported { vec![diagnostic] } else { vec![] },
        layers: vec![canonical_path],
    }
}

fn apply_suppressions(
    stage: &Stage,
    options: &Options,
    mut suppressions: Vec<suppress::Suppression>,
    mut kept: Vec<Diagnostic>,
) -> Vec<Diagnostic> {
    let config = &options.config;
    if suppressions.is_empty() {
        return kept;
    }
    kept.retain(|d| {
        let line = d.layer.map(|l| {
            let loaded = stage.layers.get(l);
            loaded
                .line_index()
                .line_col(&loaded.text, d.span.start)
                .line
        });
        // Every suppression that covers the diagnostic counts as used, not just the first.
        let mut silenced = false;
        for s in &mut suppressions {
            silenced |= s.silences(d.rule, d.layer, line, d.prim.as_deref());
        }
        !silenced
    });
    let meta = crate::rules::unused_suppression::META;
    if !config.selected(meta.id, meta.category) {
        return kept;
    }
    let known =
        |id: &str| rule_meta(id).is_some() || options.extra_rules.iter().any(|r| r.meta().id == id);
    for s in &suppressions {
        let file = &stage.layers.get(s.layer).path;
        if config.ignored_in(meta.id, meta.category, file) {
            continue;
        }
        let prim = match &s.scope {
            suppress::Scope::Prim(p) => Some(p.clone()),
            _ => None,
        };
        let (message, help) = if let Some(why) = &s.malformed {
            (
                "malformed suppression silences nothing".to_string(),
                why.clone(),
            )
        } else {
            // A rule that is off for this file cannot fire, so its suppression is not stale.
            let unused: Vec<&str> = s
                .unused()
                .into_iter()
                .filter(|id| {
                    id.is_empty()
                        || rule_meta(id).is_none_or(|m| {
                            config.selected(m.id, m.category)
                                && !config.ignored_in(m.id, m.category, file)
                        })
                })
                .collect();
            if unused.is_empty() {
                continue;
            }
            let what = if unused == [""] {
                "all rules".to_string()
            } else {
                unused.join(", ")
            };
            let unknown: Vec<&str> = unused
                .iter()
                .copied()
                .filter(|id| !id.is_empty() && !known(id))
                .collect();
            let help = match unknown.as_slice() {
                [] => "remove it: the problem it covered is gone".to_string(),
                ids => format!(
                    "{} not a rule id{}",
                    ids.iter()
                        .map(|i| format!("`{i}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                        + if ids.len() == 1 { " is" } else { " are" },
                    closest_rule(ids[0])
                        .map(|r| format!(": did you mean `{r}`?"))
                        .unwrap_or_default()
                ),
            };
            (format!("suppression of {what} silences nothing"), help)
        };
        let mut d = Diagnostic::new(meta, message, s.layer, s.span).help(help);
        d.severity = config.severity(meta.id, meta.severity);
        d.prim = prim;
        kept.push(d);
    }
    kept
}

/// The known rule id nearest to a misspelled one (edit distance at most 3).
fn closest_rule(id: &str) -> Option<&'static str> {
    fn distance(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut diagonal = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let above = row[j + 1];
                row[j + 1] = (above + 1)
                    .min(row[j] + 1)
                    .min(diagonal + usize::from(ca != *cb));
                diagonal = above;
            }
        }
        row[b.len()]
    }
    crate::rules::all()
        .iter()
        .map(|r| r.meta().id)
        .chain(ENGINE_RULES.iter().map(|m| m.id))
        .map(|known| (distance(id, known), known))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, known)| known)
}

/// Findings whose positions one task finds when a large report is located on several
/// threads.
const LOCATED_TOGETHER: usize = 4096;

/// Every diagnostic with its file positions, in order. The line lookups of 10^5 findings
/// in a large layer (each a cache miss in a big line index: 0.2 s on one thread for a
/// 100 MB layer), its labels' and its fix's too, run on `threads` threads; the findings
/// are then turned into their located form in place, on this thread, so no second vector
/// of them is ever held.
fn locate_all(
    layers: &LayerSet,
    root: LayerId,
    shown_paths: &[Arc<Path>],
    diagnostics: Vec<Diagnostic>,
    threads: usize,
) -> Vec<Located> {
    if threads == 1 || diagnostics.len() <= LOCATED_TOGETHER {
        return diagnostics
            .into_iter()
            .map(|d| locate(layers, root, shown_paths, d, None))
            .collect();
    }
    let tasks: Vec<&[Diagnostic]> = diagnostics.chunks(LOCATED_TOGETHER).collect();
    let found = crate::lint::map_in_parallel(&tasks, threads, |task| {
        task.iter()
            .map(|d| Found::of(layers, root, shown_paths, d))
            .collect::<Vec<_>>()
    });
    let mut found = found.into_iter().flatten();
    diagnostics
        .into_iter()
        .map(|d| locate(layers, root, shown_paths, d, found.next()))
        .collect()
}

/// What locating a diagnostic looks up in its layers: its position, its labels', and its
/// fix's edits' with the text each replaces. Found on the locating threads, it leaves
/// only moves for the thread that turns the findings into their located form (the
/// edits of 10^4 redundant-fallback fixes were most of that thread's work). Slices, not
/// vectors: 10^5 of these are held at once.
struct Found {
    position: Position,
    labels: Box<[Position]>,
    edits: Box<[(Position, String)]>,
}

impl Found {
    fn of(layers: &LayerSet, root: LayerId, shown_paths: &[Arc<Path>], d: &Diagnostic) -> Found {
        Found {
            position: main_position(layers, root, shown_paths, d),
            labels: d
                .labels
                .iter()
                .map(|l| place(layers, shown_paths, l.layer, l.span))
                .collect(),
            edits: d
                .fix
                .iter()
                .flat_map(|f| &f.edits)
                .map(|e| edit_place(layers, shown_paths, e.layer, e.span))
                .collect(),
        }
    }
}

/// Where the diagnostic points: its span's place, or the root file for a file-level one.
fn main_position(
    layers: &LayerSet,
    root: LayerId,
    shown_paths: &[Arc<Path>],
    d: &Diagnostic,
) -> Position {
    match d.layer {
        Some(layer) => place(layers, shown_paths, layer, d.span),
        None => {
            let root = &layers.get(root).path;
            file_level(UNREADABLE_FILE, String::new(), root).position
        }
    }
}

/// The position of `span` in `layer`, with the layer's path as reports show it.
fn place(layers: &LayerSet, shown_paths: &[Arc<Path>], layer: LayerId, span: Span) -> Position {
    let loaded = layers.get(layer);
    position(
        &shown_paths[layer.0 as usize],
        &loaded.text,
        loaded.line_index(),
        span,
    )
}

/// An edit's [`place`] and the text it replaces.
fn edit_place(
    layers: &LayerSet,
    shown_paths: &[Arc<Path>],
    layer: LayerId,
    span: Span,
) -> (Position, String) {
    let text = &layers.get(layer).text;
    let original = text.get(span.range()).unwrap_or_default().to_string();
    (place(layers, shown_paths, layer, span), original)
}

/// The diagnostic with file positions; `shown_paths` holds each layer's path as reports
/// show it, by layer id, and `found` what [`Found::of`] gives when that is known already.
fn locate(
    layers: &LayerSet,
    root: LayerId,
    shown_paths: &[Arc<Path>],
    d: Diagnostic,
    found: Option<Found>,
) -> Located {
    let found = found.unwrap_or_else(|| Found {
        position: main_position(layers, root, shown_paths, &d),
        labels: Box::default(),
        edits: Box::default(),
    });
    // Whatever was not found yet (all of it, on one thread) is looked up here.
    let (mut labels, mut edits) = (
        found.labels.into_vec().into_iter(),
        found.edits.into_vec().into_iter(),
    );
    let fix = d
        .fix
        .map(|f: Box<Fix>| LocatedFix {
            applicability: f.applicability,
            message: f.message,
            edits: f
                .edits
                .into_iter()
                .map(|e| {
                    let (position, original) = edits
                        .next()
                        .unwrap_or_else(|| edit_place(layers, shown_paths, e.layer, e.span));
                    LocatedEdit {
                        position,
                        original,
                        replacement: e.replacement,
                    }
                })
                .collect(),
        })
        .map(Box::new);
    Located {
        rule: d.rule,
        severity: d.severity,
        message: d.message.into(),
        position: found.position,
        prim: d.prim.map(String::into_boxed_str),
        property: d.property.map(String::into_boxed_str),
        labels: d
            .labels
            .into_iter()
            .map(|l| LocatedLabel {
                position: labels
                    .next()
                    .unwrap_or_else(|| place(layers, shown_paths, l.layer, l.span)),
                message: l.message,
            })
            .collect(),
        help: d.help,
        fix,
        data: d.data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misspelled_rule_ids_get_a_suggestion() {
        assert_eq!(closest_rule("unresolved-assets"), Some("unresolved-asset"));
        assert_eq!(closest_rule("syntax-eror"), Some("syntax-error"));
        assert_eq!(closest_rule("completely-different"), None);
    }

    #[test]
    fn findings_sort_by_file_and_position_keeping_ties_in_found_order() {
        let meta = crate::rules::syntax_error::META;
        let shared: Arc<Path> = Path::new("b.usda").into();
        let at = |file: &Arc<Path>, line: u32, tag: usize| {
            let mut d = file_level(meta, format!("{tag}"), Path::new("x"));
            d.position.file = file.clone();
            d.position.line = line;
            d
        };
        let other: Arc<Path> = Path::new("a.usda").into();
        // Every permutation shape: fixed points, a 2-cycle, a long cycle, ties.
        let lines = [3, 1, 3, 2, 1, 5, 3, 4, 1, 2];
        let mut located: Vec<Located> = lines
            .iter()
            .enumerate()
            .map(|(tag, &line)| at(if tag == 7 { &other } else { &shared }, line, tag))
            .collect();
        let places = |located: &[Located]| -> Vec<(String, u32, String)> {
            located
                .iter()
                .map(|d| {
                    let file = d.position.file.display().to_string();
                    (file, d.position.line, d.message.to_string())
                })
                .collect()
        };
        let mut expected = places(&located);
        expected.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
        sort_located(&mut located);
        assert_eq!(places(&located), expected);
    }

    #[test]
    fn findings_at_one_place_sort_by_rule_and_files_by_their_path_text() {
        let meta = crate::rules::syntax_error::META;
        // Two `Arc`s of one path are one file; the files are found in reverse order.
        let file = |name: &str| -> Arc<Path> { Path::new(name).into() };
        let (x1, x2, y, z) = (
            file("x.usda"),
            file("x.usda"),
            file("y.usda"),
            file("z.usda"),
        );
        let found = [
            (&x1, 2, "b-rule"),
            (&z, 1, "a-rule"),
            (&y, 1, "a-rule"),
            (&x2, 2, "a-rule"),
            (&x1, 1, "c-rule"),
        ];
        let mut located: Vec<Located> = found
            .iter()
            .map(|&(file, line, rule)| {
                let mut d = file_level(meta, String::new(), Path::new("x"));
                d.position.file = file.clone();
                d.position.line = line;
                d.rule = rule;
                d
            })
            .collect();
        sort_located(&mut located);
        let order: Vec<(String, u32, &str)> = located
            .iter()
            .map(|d| {
                (
                    d.position.file.display().to_string(),
                    d.position.line,
                    d.rule,
                )
            })
            .collect();
        let expected = [
            ("x.usda", 1, "c-rule"),
            ("x.usda", 2, "a-rule"),
            ("x.usda", 2, "b-rule"),
            ("y.usda", 1, "a-rule"),
            ("z.usda", 1, "a-rule"),
        ];
        assert_eq!(order, expected.map(|(f, l, r)| (f.to_string(), l, r)));
        // Many files, found in descending order.
        let names = ["z", "y", "x", "w", "v", "u"];
        let mut located: Vec<Located> = names
            .iter()
            .map(|name| {
                let mut d = file_level(meta, String::new(), Path::new("x"));
                d.position.file = file(name);
                d
            })
            .collect();
        sort_located(&mut located);
        let files: Vec<String> = located
            .iter()
            .map(|d| d.position.file.display().to_string())
            .collect();
        assert_eq!(files, ["u", "v", "w", "x", "y", "z"]);
    }
}
