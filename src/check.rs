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
    Category, Config, Context, Diagnostic, FindingPrim, FindingProperty, Fix, FixAvailability,
    Needs, Rule, RuleMeta, Severity,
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

/// A located finding's labels: none (most findings) takes no allocation, and the field is
/// one word, for a located finding to fit where its finding was (see [`Located::fix`]).
/// Read as a slice.
#[derive(Clone, Default)]
pub struct LocatedLabels(Option<Box<Box<[LocatedLabel]>>>);

impl std::ops::Deref for LocatedLabels {
    type Target = [LocatedLabel];

    fn deref(&self) -> &[LocatedLabel] {
        self.0.as_deref().map_or(&[], |labels| labels)
    }
}

impl FromIterator<LocatedLabel> for LocatedLabels {
    fn from_iter<I: IntoIterator<Item = LocatedLabel>>(labels: I) -> Self {
        let labels: Box<[LocatedLabel]> = labels.into_iter().collect();
        LocatedLabels((!labels.is_empty()).then(|| Box::new(labels)))
    }
}

impl<'l> IntoIterator for &'l LocatedLabels {
    type Item = &'l LocatedLabel;
    type IntoIter = std::slice::Iter<'l, LocatedLabel>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl std::fmt::Debug for LocatedLabels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        (**self).fmt(f)
    }
}

impl Serialize for LocatedLabels {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        (**self).serialize(serializer)
    }
}

/// One replacement of a fix, at a file position.
#[derive(Clone, Debug, Serialize)]
pub struct LocatedEdit {
    #[serde(flatten)]
    pub position: Position,
    pub replacement: String,
    /// The text the span held when it was checked: a fix is refused if the file changed.
    /// None in a report only shown (see [`check_jobs_to_report`]), where no fix is planned.
    #[serde(skip)]
    pub original: Option<Box<str>>,
}

/// A fix with every edit at a file position.
#[derive(Clone, Debug, Serialize)]
pub struct LocatedFix {
    pub applicability: FixAvailability,
    /// A box and a boxed slice rather than a String and a Vec: a located fix is then 40
    /// bytes, not 56 (a 48-byte block where there was a 64-byte one, for 10^5 fixes).
    pub message: Box<str>,
    pub edits: Box<[LocatedEdit]>,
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
    pub prim: Option<FindingPrim>,
    pub property: Option<FindingProperty>,
    pub labels: LocatedLabels,
    pub help: Option<Cow<'static, str>>,
    /// Boxed, so a located finding is no larger than the finding it is made from: the
    /// findings vector is then turned into the located one in place (10^5 findings:
    /// the two at once were the peak of a check).
    pub fix: Option<Box<LocatedFix>>,
    pub data: Option<crate::lint::Data>,
}

// The in-place conversion in `locate_all` needs this (and equal alignment).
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
    pub diagnostics: Findings,
    /// Canonical paths of every layer the stage opened (the root first), so a fix to one
    /// of them re-checks exactly the roots that use it.
    pub layers: Vec<PathBuf>,
}

/// A report's findings in the order reports show them: by file (its path's text), line,
/// column and rule, ties in the order found, a finding repeated at one place shown once.
/// They stay in the vectors the rules found them in, turned into their located form
/// where they are; only their order is sorted. Moving 10^5 findings (200 bytes each)
/// into one vector, or into sorted order, took fresh memory or a cache miss per finding
/// on one thread while the other waited.
#[derive(Clone, Default)]
pub struct Findings {
    pieces: Vec<Vec<Located>>,
    /// Each shown finding's piece and its index there, in order.
    order: Vec<(u32, u32)>,
    /// How many shown findings have each severity (by `Severity as usize`): the summary
    /// and the exit status need only these, not a read of every finding.
    severities: [usize; 3],
}

impl Findings {
    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    pub fn iter(&self) -> FindingsIter<'_> {
        FindingsIter {
            pieces: &self.pieces,
            order: self.order.iter(),
        }
    }

    /// How many findings have `severity`.
    pub fn count(&self, severity: Severity) -> usize {
        self.severities[severity as usize]
    }

    /// Keeps the findings `keep` accepts, in order. Those it drops are no longer shown;
    /// their memory is freed with the rest.
    pub fn retain(&mut self, mut keep: impl FnMut(&Located) -> bool) {
        let (pieces, severities) = (&self.pieces, &mut self.severities);
        self.order.retain(|&(piece, index)| {
            let d = &pieces[piece as usize][index as usize];
            let kept = keep(d);
            severities[d.severity as usize] -= usize::from(!kept);
            kept
        });
    }
}

impl From<Vec<Located>> for Findings {
    /// Findings shown in the order given.
    fn from(located: Vec<Located>) -> Findings {
        let mut severities = [0; 3];
        for d in &located {
            severities[d.severity as usize] += 1;
        }
        Findings {
            order: (0..located.len() as u32).map(|index| (0, index)).collect(),
            pieces: vec![located],
            severities,
        }
    }
}

impl std::ops::Index<usize> for Findings {
    type Output = Located;

    fn index(&self, at: usize) -> &Located {
        let (piece, index) = self.order[at];
        &self.pieces[piece as usize][index as usize]
    }
}

impl std::fmt::Debug for Findings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Serialize for Findings {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.iter())
    }
}

impl<'f> IntoIterator for &'f Findings {
    type Item = &'f Located;
    type IntoIter = FindingsIter<'f>;

    fn into_iter(self) -> FindingsIter<'f> {
        self.iter()
    }
}

/// The findings of a [`Findings`], in order.
#[derive(Clone)]
pub struct FindingsIter<'f> {
    pieces: &'f [Vec<Located>],
    order: std::slice::Iter<'f, (u32, u32)>,
}

impl<'f> FindingsIter<'f> {
    fn at(&self, (piece, index): (u32, u32)) -> &'f Located {
        &self.pieces[piece as usize][index as usize]
    }
}

impl<'f> Iterator for FindingsIter<'f> {
    type Item = &'f Located;

    fn next(&mut self) -> Option<&'f Located> {
        let &at = self.order.next()?;
        Some(self.at(at))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.order.size_hint()
    }
}

impl ExactSizeIterator for FindingsIter<'_> {}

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
    check_jobs_releasing(jobs, Release::Free, ReplacedText::Kept)
}

/// [`check_jobs`] for a run that ends when the reports are written: a single file's
/// layers and stage are left to the exit (see [`Release::AtExit`]).
pub fn check_jobs_before_exit(jobs: &[Job]) -> Vec<FileReport> {
    check_jobs_releasing(jobs, release_before_exit(jobs), ReplacedText::Kept)
}

/// A single file's memory is left to the exit; files in parallel free theirs, which is
/// what the next ones reuse.
fn release_before_exit(jobs: &[Job]) -> Release {
    if jobs.len() == 1 {
        Release::AtExit
    } else {
        Release::Free
    }
}

/// [`check_jobs_before_exit`] for a run that only shows its reports: no fix is planned
/// from them, so a fix's edits keep no copy of the text they replace (a copy of the line
/// each deleted, 83k of them on the 100 MB light-heavy layer, was 4 MB).
pub fn check_jobs_to_report(jobs: &[Job]) -> Vec<FileReport> {
    check_jobs_releasing(jobs, release_before_exit(jobs), ReplacedText::Dropped)
}

/// Whether a report's located edits keep the text they replace.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum ReplacedText {
    /// Kept, for a fix planned from the report to be refused if its file changed.
    Kept,
    /// Not kept: no fix is planned from the report.
    Dropped,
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

fn check_jobs_releasing(jobs: &[Job], release: Release, replaced: ReplacedText) -> Vec<FileReport> {
    // The schema registry (its embedded JSON parsed, 2 ms) is made while the first files
    // are read, where a core waits; once per process. Not joined: a run that never needs
    // it (a syntax error) does not wait for it, and one that does waits in `get` as before.
    static REGISTRY_STARTED: std::sync::Once = std::sync::Once::new();
    REGISTRY_STARTED.call_once(|| {
        let _ = std::thread::Builder::new().spawn(crate::schema::SchemaRegistry::get);
    });
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = cores.min(jobs.len().max(1));
    // Fewer files than cores: the spare cores run rules within a file.
    let rule_threads = (cores / workers).max(1);
    // Each file is guarded on its own, so a worker itself never panics.
    let mut reports = crate::lint::map_in_parallel(jobs, workers, |job| {
        check_guarded(job.path, job.options, rule_threads, release, replaced)
    });
    dedup_shared(&mut reports);
    reports
}

/// A finding in a shared asset shows once (in the first report that has it), not once
/// per root whose stage uses the asset.
pub fn dedup_shared(reports: &mut [FileReport]) {
    // Within one report repeats are gone already (`shown_once`).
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
    replaced: ReplacedText,
) -> FileReport {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        check_file_releasing(path, options, rule_threads, release, replaced)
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
            diagnostics: vec![d].into(),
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
    let (start, end) = index.span_line_cols(text, span);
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
        labels: LocatedLabels::default(),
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
    check_file_releasing(
        path,
        options,
        rule_threads,
        Release::Free,
        ReplacedText::Kept,
    )
}

fn check_file_releasing(
    path: &Path,
    options: &Options,
    rule_threads: usize,
    release: Release,
    replaced: ReplacedText,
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
    let stage = if rule_threads > 1 && text_size(&layers) >= LINES_BESIDE_COMPOSING {
        compose_beside_line_indexes(&layers, root, rule_threads)
    } else {
        Stage::compose_on(&layers, root, rule_threads)
    };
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
    let (mut found, suppressions) = if rule_threads > 1 && text_size(&layers) >= BESIDE_THE_RULES {
        rules_beside_suppressions(&ctx, &rules, rule_threads)
    } else {
        let found = crate::lint::run_rules(&ctx, &rules, rule_threads);
        (found, suppress::collect(&stage))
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
        for d in found.iter_mut().flatten() {
            if let Some(&(_, severity)) = configured.iter().find(|(id, _)| *id == d.rule) {
                d.severity = severity;
            }
        }
    }
    // The rules' shared facts (emissions, collections) are done with: free them before
    // the findings are located, which is when memory peaks.
    drop(ctx);
    // Most configs ignore nothing per file: then no finding is looked at.
    if !config.per_file_ignores.is_empty() {
        for piece in &mut found {
            piece.retain(|d| !ignored_in_its_file(&stage, config, d));
        }
    }
    let found = apply_suppressions(&stage, options, suppressions, found);
    let shown_paths = shown_paths(&layers);
    let located = std::thread::scope(|scope| {
        // Locating needs the layers' text only: a large stage's prims are freed beside it
        // (a thread per small file would cost more than it saves).
        if release == Release::AtExit {
            std::mem::forget(stage);
        } else if text_size(&layers) < RELEASED_IN_BACKGROUND {
            drop(stage);
        } else {
            scope.spawn(move || drop(stage));
        }
        locate_all(&layers, root, &shown_paths, found, rule_threads, replaced)
    });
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

/// Each layer's path as reports show it, by layer id.
fn shown_paths(layers: &LayerSet) -> Vec<Arc<Path>> {
    layers
        .layers
        .iter()
        .map(|l| crate::lint::display_path(&l.path).into())
        .collect()
}

/// A stage of this much text has its layers' line indexes built beside its composition.
/// They were built when the first finding was located, after the rules, on a path where
/// cores waited (0.02 s of a 100 MB layer); composing has serial stretches a thread
/// beside fills. Every layer's index is built, found in or not: 1.7 instructions a byte
/// against the read's 20.
const LINES_BESIDE_COMPOSING: usize = 8 << 20;

/// [`Stage::compose_on`], with every layer's line index built on a thread beside it (a
/// large layer's index on threads of its own, as [`LineIndex::new`] does anywhere).
fn compose_beside_line_indexes(layers: &LayerSet, root: LayerId, threads: usize) -> Stage<'_> {
    std::thread::scope(|scope| {
        // No thread to be had: each index is built when it is first asked for, as usual.
        let _ = std::thread::Builder::new().spawn_scoped(scope, || {
            for layer in &layers.layers {
                layer.line_index();
            }
        });
        Stage::compose_on(layers, root, threads)
    })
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
) -> (Vec<Vec<Diagnostic>>, Vec<suppress::Suppression>) {
    std::thread::scope(|scope| {
        let search =
            std::thread::Builder::new().spawn_scoped(scope, || suppress::collect(ctx.stage));
        let found = crate::lint::run_rules(ctx, rules, rule_threads);
        let suppressions = match search {
            Ok(search) => search
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            // No thread to be had: the search runs here, after the rules.
            Err(_) => suppress::collect(ctx.stage),
        };
        (found, suppressions)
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
        diagnostics: if reported { vec![diagnostic] } else { vec![] }.into(),
        layers: vec![canonical_path],
    }
}

fn apply_suppressions(
    stage: &Stage,
    options: &Options,
    mut suppressions: Vec<suppress::Suppression>,
    mut kept: Vec<Vec<Diagnostic>>,
) -> Vec<Vec<Diagnostic>> {
    let config = &options.config;
    if suppressions.is_empty() {
        return kept;
    }
    let silenced = |d: &Diagnostic, suppressions: &mut [suppress::Suppression]| {
        let line = d.layer.map(|l| {
            let loaded = stage.layers.get(l);
            loaded
                .line_index()
                .line_col(&loaded.text, d.span.start)
                .line
        });
        // Every suppression that covers the diagnostic counts as used, not just the first.
        let mut silenced = false;
        for s in suppressions.iter_mut() {
            silenced |= s.silences(d.rule, d.layer, line, d.prim.as_deref());
        }
        silenced
    };
    for piece in &mut kept {
        piece.retain(|d| !silenced(d, &mut suppressions));
    }
    let meta = crate::rules::unused_suppression::META;
    if !config.selected(meta.id, meta.category) {
        return kept;
    }
    let mut unused_suppressions = Vec::new();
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
        d.prim = prim.map(FindingPrim::from);
        unused_suppressions.push(d);
    }
    kept.push(unused_suppressions);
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

/// Findings one locating task takes at least (whole pieces of them) when a large report
/// is located on several threads.
const LOCATED_TOGETHER: usize = 4096;

/// Every finding with its file positions, in the order reports show them. The pieces the
/// rules found them in are taken by tasks of about [`LOCATED_TOGETHER`] findings on
/// `threads` threads; each task turns its findings into their located form in place
/// (the line lookups of 10^5 findings in a large layer are a cache miss each) and makes
/// and sorts their keys. The tasks' sorted keys are then merged into the shown order on
/// two threads, each merging every task's keys on its side of one place: no key is moved
/// into one vector (fresh pages on one thread while the other waited), and the findings
/// themselves are never moved.
fn locate_all(
    layers: &LayerSet,
    root: LayerId,
    shown_paths: &[Arc<Path>],
    pieces: Vec<Vec<Diagnostic>>,
    threads: usize,
    replaced: ReplacedText,
) -> Findings {
    let total: usize = pieces.iter().map(Vec::len).sum();
    let threads = if total <= LOCATED_TOGETHER {
        1
    } else {
        threads
    };
    let files = FileRanks::new(layers, root, shown_paths);
    // Consecutive pieces, with the number of the first, each group a task's.
    let mut tasks: Vec<(u32, std::sync::Mutex<Vec<Vec<Diagnostic>>>)> = Vec::new();
    let (mut group, mut first, mut size) = (Vec::new(), 0, 0);
    for (number, piece) in pieces.into_iter().enumerate() {
        size += piece.len();
        group.push(piece);
        if size >= LOCATED_TOGETHER {
            tasks.push((first, std::mem::take(&mut group).into()));
            (first, size) = (number as u32 + 1, 0);
        }
    }
    if !group.is_empty() {
        tasks.push((first, group.into()));
    }
    let done = crate::lint::map_in_parallel(&tasks, threads, |(first, group)| {
        let group = group
            .lock()
            .map_or_else(|_| Vec::new(), |mut g| std::mem::take(&mut *g));
        let mut keys = Vec::with_capacity(group.iter().map(Vec::len).sum());
        let located: Vec<Vec<Located>> = (*first..)
            .zip(group)
            .map(|(piece, found)| {
                let mut index = 0;
                // Into the piece's own memory: `Located` fits where a `Diagnostic` was.
                found
                    .into_iter()
                    .map(|d| {
                        let file = files.rank(d.layer);
                        let located = locate(layers, root, shown_paths, d, replaced);
                        let p = &located.position;
                        keys.push(SortKey {
                            file,
                            line_column: u64::from(p.line) << 32 | u64::from(p.column),
                            rule: located.rule,
                            found: (piece, index),
                            severity: located.severity,
                        });
                        index += 1;
                        located
                    })
                    .collect()
            })
            .collect();
        // The pieces' findings come in runs of stage order, which the stable sort merges
        // (an unstable one took twice the instructions).
        keys.sort();
        (located, keys)
    });
    let mut runs = Vec::with_capacity(done.len());
    let mut located = Vec::with_capacity(done.iter().map(|(l, _)| l.len()).sum());
    for (pieces, task_keys) in done {
        located.extend(pieces);
        runs.push(task_keys);
    }
    let (order, severities) = merged_shown_once(&located, &runs, threads);
    Findings {
        pieces: located,
        order,
        severities,
    }
}

/// Where a finding sorts: its file's rank, line and column, its rule, and where it was
/// found (its piece and its index there), which keeps ties in the order found.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct SortKey {
    file: u32,
    /// The line in the high half, the column in the low: one compare for both.
    line_column: u64,
    rule: &'static str,
    found: (u32, u32),
    /// Never compared (`found` differs between any two keys): the finding's severity,
    /// kept in the key's padding so the shown findings are counted without a read of each.
    severity: Severity,
}

impl SortKey {
    /// Where the finding is shown and by which rule: findings repeat only at one place.
    fn place(&self) -> (u32, u64, &'static str) {
        (self.file, self.line_column, self.rule)
    }
}

/// The shown order of the findings whose keys are `runs` (each run sorted), and how many
/// of each severity are shown; on two threads when `threads` allows. The keys are split
/// at one place (file, line, column and rule: every key there goes to the later side, so
/// a repeat is always met beside its first), and each side's part of every run is merged
/// on a thread of its own. Keys are distinct, so the order is the same on any number of
/// threads.
fn merged_shown_once(
    located: &[Vec<Located>],
    runs: &[Vec<SortKey>],
    threads: usize,
) -> (Vec<(u32, u32)>, [usize; 3]) {
    let total = runs.iter().map(Vec::len).sum();
    let mut order = Vec::with_capacity(total);
    let Some(split) = (threads > 1).then(|| split_place(runs)).flatten() else {
        let severities = merge_shown_once(located, runs.iter().map(|r| &r[..]), &mut order);
        return (order, severities);
    };
    let cuts: Vec<usize> = runs
        .iter()
        .map(|run| run.partition_point(|key| key.place() < split))
        .collect();
    let later_total = runs.iter().zip(&cuts).map(|(run, &cut)| run.len() - cut);
    let later_order = Vec::with_capacity(later_total.sum());
    let sides = [
        std::sync::Mutex::new((
            runs.iter().zip(&cuts).map(|(r, &c)| &r[..c]).collect(),
            order,
        )),
        std::sync::Mutex::new((
            runs.iter()
                .zip(&cuts)
                .map(|(r, &c)| &r[c..])
                .collect::<Vec<_>>(),
            later_order,
        )),
    ];
    let mut merged = crate::lint::map_in_parallel(&sides, 2, |side| {
        let mut side = side
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let (parts, order) = &mut *side;
        let severities = merge_shown_once(located, parts.iter().copied(), order);
        (std::mem::take(order), severities)
    });
    let (later, later_severities) = merged.pop().unwrap_or_default();
    let (mut order, mut severities) = merged.pop().unwrap_or_default();
    order.extend(later);
    for (count, later) in severities.iter_mut().zip(later_severities) {
        *count += later;
    }
    (order, severities)
}

/// Where [`merged_shown_once`] splits the keys: the middle of the runs' middle keys
/// (runs are tasks of about equal size, so about half the keys are before it). None when
/// there are too few keys to be worth a thread.
fn split_place(runs: &[Vec<SortKey>]) -> Option<(u32, u64, &'static str)> {
    if runs.len() < 2 || runs.iter().map(Vec::len).sum::<usize>() <= LOCATED_TOGETHER {
        return None;
    }
    let mut middles: Vec<&SortKey> = runs
        .iter()
        .filter_map(|run| run.get(run.len() / 2))
        .collect();
    let half = middles.len() / 2;
    let (_, &mut middle, _) = middles.select_nth_unstable(half);
    Some(middle.place())
}

/// Appends to `order` the places of the findings whose sorted key runs are `runs`, merged
/// into one sorted order, each finding at one place with one rule shown once: a spec that
/// several prims share (instances, a class, an asset referenced twice) can give each of
/// them the same finding. Equal findings have neighbouring keys, so only those are read.
/// Returns how many of each severity it appended.
fn merge_shown_once<'k>(
    located: &[Vec<Located>],
    runs: impl Iterator<Item = &'k [SortKey]>,
    order: &mut Vec<(u32, u32)>,
) -> [usize; 3] {
    /// A run's next key, first out of the heap when least.
    struct Head<'k>(&'k SortKey, std::slice::Iter<'k, SortKey>);
    impl PartialEq for Head<'_> {
        fn eq(&self, other: &Self) -> bool {
            self.0 == other.0
        }
    }
    impl Eq for Head<'_> {}
    impl PartialOrd for Head<'_> {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Head<'_> {
        fn cmp(&self, other: &Self) -> std::cmp::Ordering {
            other.0.cmp(self.0)
        }
    }
    let at = |(piece, index): (u32, u32)| &located[piece as usize][index as usize];
    let mut heads: std::collections::BinaryHeap<Head<'k>> = runs
        .filter_map(|run| {
            let mut rest = run.iter();
            Some(Head(rest.next()?, rest))
        })
        .collect();
    let mut severities = [0; 3];
    // The last key's place and rule, and where the run of keys there starts in `order`.
    let mut last: Option<&SortKey> = None;
    let mut run_start = order.len();
    while let Some(mut head) = heads.peek_mut() {
        let key = head.0;
        match head.1.next() {
            Some(next) => head.0 = next,
            None => drop(std::collections::binary_heap::PeekMut::pop(head)),
        }
        let same_place = last.is_some_and(|last| last.place() == key.place());
        last = Some(key);
        if !same_place {
            run_start = order.len();
        } else {
            let this = at(key.found);
            let repeated = order[run_start..].iter().any(|&shown| {
                let shown = at(shown);
                shown.position.span == this.position.span && shown.message == this.message
            });
            if repeated {
                continue;
            }
        }
        order.push(key.found);
        severities[key.severity as usize] += 1;
    }
    severities
}

/// The rank of each layer's path as reports show it, among them all and the root's
/// report path (which file-level findings show): findings sort by their path's text.
struct FileRanks {
    layers: Vec<u32>,
    root_file: u32,
}

impl FileRanks {
    fn new(layers: &LayerSet, root: LayerId, shown_paths: &[Arc<Path>]) -> FileRanks {
        let root_file = report_path(&layers.get(root).path);
        let mut sorted: Vec<&std::ffi::OsStr> = shown_paths
            .iter()
            .map(|p| p.as_os_str())
            .chain([root_file.as_os_str()])
            .collect();
        sorted.sort_unstable();
        sorted.dedup();
        let rank = |path: &std::ffi::OsStr| sorted.partition_point(|&p| p < path) as u32;
        FileRanks {
            layers: shown_paths.iter().map(|p| rank(p.as_os_str())).collect(),
            root_file: rank(root_file.as_os_str()),
        }
    }

    fn rank(&self, layer: Option<LayerId>) -> u32 {
        layer.map_or(self.root_file, |layer| self.layers[layer.0 as usize])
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

/// The diagnostic with file positions; `shown_paths` holds each layer's path as reports
/// show it, by layer id.
fn locate(
    layers: &LayerSet,
    root: LayerId,
    shown_paths: &[Arc<Path>],
    d: Diagnostic,
    replaced: ReplacedText,
) -> Located {
    let position = main_position(layers, root, shown_paths, &d);
    let fix = d
        .fix
        .map(|f: Box<Fix>| LocatedFix {
            applicability: f.applicability,
            message: f.message.into(),
            edits: f
                .edits
                .into_iter()
                .map(|e| LocatedEdit {
                    position: place(layers, shown_paths, e.layer, e.span),
                    original: (replaced == ReplacedText::Kept).then(|| {
                        let text = &layers.get(e.layer).text;
                        text.get(e.span.range()).unwrap_or_default().into()
                    }),
                    replacement: e.replacement,
                })
                .collect(),
        })
        .map(Box::new);
    Located {
        rule: d.rule,
        severity: d.severity,
        message: d.message.into(),
        position,
        prim: d.prim,
        property: d.property,
        labels: d
            .labels
            .into_iter()
            .map(|l| LocatedLabel {
                position: place(layers, shown_paths, l.layer, l.span),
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

    /// One finding repeated in every task's pieces, so the two threads' merges split at
    /// its place: it is shown once, on any number of threads.
    #[test]
    fn a_finding_repeated_across_the_merge_s_split_is_shown_once() {
        let scene = crate::test_scene::Scene::new(
            "repeated-across-tasks",
            &[("root.usda", "#usda 1.0\ndef Xform \"A\"\n{\n}\n")],
        );
        let (layers, root) = scene.load();
        let shown_paths = shown_paths(&layers);
        let meta = crate::rules::syntax_error::META;
        let finding = Diagnostic::new(meta, "the same", root, Span::new(10, 14));
        let pieces = vec![vec![finding; LOCATED_TOGETHER]; 3];
        for threads in [1, 2, 3] {
            let found = locate_all(
                &layers,
                root,
                &shown_paths,
                pieces.clone(),
                threads,
                ReplacedText::Kept,
            );
            assert_eq!(found.len(), 1, "{threads} threads");
            assert_eq!(found.count(Severity::Error), 1);
        }
    }

    /// Findings in many pieces (empty ones too, from rules out of sorted order, with ties
    /// at one place, repeats, labels, fixes and findings about the whole root file), in
    /// two layers of multi-byte text, come out of `locate_all` on 1, 2 and 3 threads as
    /// each one located alone, then stably sorted by file text, line, column and rule,
    /// every repeat of a finding after its first dropped.
    #[test]
    fn findings_located_in_pieces_are_sorted_and_shown_once() {
        let line = |n: usize| format!("# line {n} \u{e9}t\u{e9} {}\n", "x".repeat(n % 7));
        let text = |lines: usize| (0..lines).map(line).collect::<String>();
        let root_text = format!("#usda 1.0\n(\n    subLayers = [@a.usda@]\n)\n{}", text(900));
        let scene = crate::test_scene::Scene::new(
            "located-pieces",
            &[("root.usda", &root_text), ("a.usda", &text(700))],
        );
        let (layers, root) = scene.load();
        let shown_paths = shown_paths(&layers);
        let rules = ["b-rule", "a-rule", "c-rule"];
        let mut state = 7u32;
        let mut next = |below: usize| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as usize % below
        };
        let mut pieces: Vec<Vec<Diagnostic>> = vec![Vec::new()];
        for n in 0..3 * LOCATED_TOGETHER + 100 {
            if next(50) == 0 {
                pieces.push(Vec::new());
            }
            let layer = LayerId(next(layers.layers.len()) as u32);
            let len = layers.get(layer).text.len();
            let start = next(len / 64) * 64;
            let span = Span::new(start, (start + next(90)).min(len));
            // Every tenth finding repeats the last one's message (and often its place).
            let message = format!("finding {}", n - usize::from(n % 10 == 9));
            let last_span = pieces.last().and_then(|p| p.last()).map(|d| d.span);
            let piece = pieces.last_mut().unwrap();
            piece.push(Diagnostic {
                rule: rules[(n / 1000) % rules.len()],
                severity: [Severity::Warning, Severity::Error][n % 2],
                message,
                layer: (n % 997 != 0).then_some(layer),
                span: match last_span {
                    Some(last) if n % 10 == 9 && n % 20 != 19 => last,
                    _ => span,
                },
                prim: (n % 3 == 0).then(|| format!("/P{n}").into()),
                property: None,
                labels: (0..n % 3)
                    .map(|k| crate::lint::Label {
                        layer,
                        span: Span::new(k * 10, k * 10 + 4),
                        message: format!("label {k}"),
                    })
                    .collect(),
                help: None,
                fix: (n % 5 == 0).then(|| {
                    Box::new(Fix {
                        applicability: FixAvailability::Safe,
                        message: "fix".into(),
                        edits: vec![crate::lint::Edit {
                            layer,
                            span,
                            replacement: String::new(),
                        }],
                    })
                }),
                data: None,
            });
        }
        pieces.push(Vec::new());
        let mut expected: Vec<Located> = pieces
            .iter()
            .flatten()
            .map(|d| locate(&layers, root, &shown_paths, d.clone(), ReplacedText::Kept))
            .collect();
        expected.sort_by(|a, b| {
            let at = |d: &Located| {
                let p = &d.position;
                (p.file.as_os_str().to_owned(), p.line, p.column, d.rule)
            };
            at(a).cmp(&at(b))
        });
        let mut seen = HashSet::new();
        expected.retain(|d| {
            let p = &d.position;
            seen.insert((
                p.file.clone(),
                p.line,
                p.column,
                d.rule,
                p.span,
                d.message.clone(),
            ))
        });
        assert!(
            expected.len() < 3 * LOCATED_TOGETHER + 50,
            "repeats are dropped"
        );
        let expected = format!("{expected:#?}");
        for threads in [1, 2, 3] {
            let found = locate_all(
                &layers,
                root,
                &shown_paths,
                pieces.clone(),
                threads,
                ReplacedText::Kept,
            );
            assert!(format!("{found:#?}") == expected, "{threads} threads");
            let errors = found.iter().filter(|d| d.severity == Severity::Error);
            assert_eq!(found.count(Severity::Error), errors.count());
        }
    }
}
