//! `luxlint check`: find the layers, compose each one's stage, run the rules, apply
//! suppressions, and turn spans into file / line / column. Files run in parallel; the
//! output order is deterministic (by path, then position).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::compose::{LayerSet, LoadError, Stage};
use crate::lint::suppress::{self, Scope};
use crate::lint::{Config, Context, Diagnostic, Fix, Needs, Severity};
use crate::source::{LineIndex, Span};

/// How a file fared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FileStatus {
    Ok,
    SyntaxError,
    Unreadable,
    NotText,
}

/// A position in a file, 1-based.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Position {
    pub file: PathBuf,
    pub line: u32,
    pub column: u32,
    pub end_line: u32,
    pub end_column: u32,
    #[serde(skip)]
    pub span: Span,
}

#[derive(Clone, Debug, Serialize)]
pub struct LocatedLabel {
    #[serde(flatten)]
    pub position: Position,
    pub message: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct LocatedEdit {
    #[serde(flatten)]
    pub position: Position,
    pub replacement: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct LocatedFix {
    pub applicability: crate::lint::FixAvailability,
    pub message: String,
    pub edits: Vec<LocatedEdit>,
}

/// A diagnostic with every span turned into a file position.
#[derive(Clone, Debug, Serialize)]
pub struct Located {
    pub rule: &'static str,
    pub severity: Severity,
    pub message: String,
    #[serde(flatten)]
    pub position: Position,
    pub prim: Option<String>,
    pub property: Option<String>,
    pub labels: Vec<LocatedLabel>,
    pub help: Option<String>,
    pub fix: Option<LocatedFix>,
    pub data: Option<serde_json::Value>,
}

#[derive(Clone, Debug)]
pub struct FileReport {
    pub path: PathBuf,
    pub status: FileStatus,
    pub diagnostics: Vec<Located>,
}

/// What to check with.
#[derive(Clone, Debug, Default)]
pub struct Options {
    pub config: Config,
    /// Asset search paths from the command line (before the config's).
    pub asset_paths: Vec<PathBuf>,
}

/// Layer files under the given paths: `.usda` and `.usd` (text or not: a binary one is
/// reported), walking directories with .gitignore respected. Sorted, deduplicated.
pub fn discover(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for path in paths {
        if path.is_file() {
            files.push(path.clone());
            continue;
        }
        let walker = ignore::WalkBuilder::new(path)
            .hidden(false)
            .require_git(false)
            .build();
        for entry in walker.flatten() {
            let p = entry.path();
            let is_layer = matches!(p.extension().and_then(|e| e.to_str()), Some("usda" | "usd"));
            if is_layer && entry.file_type().is_some_and(|t| t.is_file()) {
                files.push(p.to_path_buf());
            }
        }
    }
    files.sort();
    files.dedup();
    files
}

/// Checks every file, in parallel on the available cores.
pub fn check_files(files: &[PathBuf], options: &Options) -> Vec<FileReport> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(files.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut reports: Vec<(usize, FileReport)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(file) = files.get(i) else {
                            break;
                        };
                        done.push((i, check_file(file, options)));
                    }
                    done
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    reports.sort_by_key(|(i, _)| *i);
    let mut seen = HashSet::new();
    reports
        .into_iter()
        .map(|(_, mut report)| {
            // A finding in a shared asset shows once, not once per stage that uses it.
            report.diagnostics.retain(|d| {
                seen.insert((
                    d.rule,
                    d.position.file.clone(),
                    d.position.span,
                    d.message.clone(),
                ))
            });
            report
        })
        .collect()
}

fn position(file: &Path, text: &str, index: &LineIndex, span: Span) -> Position {
    let start = index.line_col(text, span.start);
    let end = index.line_col(text, span.end.max(span.start));
    Position {
        file: crate::lint::display_path(file),
        line: start.line,
        column: start.column,
        end_line: end.line,
        end_column: end.column,
        span,
    }
}

fn file_level(
    rule: &'static str,
    severity: Severity,
    message: String,
    file: &Path,
    position: Option<Position>,
) -> Located {
    Located {
        rule,
        severity,
        message,
        position: position.unwrap_or(Position {
            file: crate::lint::display_path(file),
            line: 1,
            column: 1,
            end_line: 1,
            end_column: 1,
            span: Span::default(),
        }),
        prim: None,
        property: None,
        labels: Vec::new(),
        help: None,
        fix: None,
        data: None,
    }
}

/// Checks one root layer.
pub fn check_file(path: &Path, options: &Options) -> FileReport {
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
        Err(error) => return unreadable_report(path, error, config),
    };
    let stage = Stage::compose(&layers, root);
    let ctx = Context::new(&stage, config);
    let mut diagnostics = Vec::new();
    for rule in crate::rules::all() {
        let meta = rule.meta();
        if !config.enabled(meta.id, meta.category, path) {
            continue;
        }
        if meta.needs == Needs::Lights && ctx.lights.is_empty() {
            continue;
        }
        let start = diagnostics.len();
        rule.check(&ctx, &mut diagnostics);
        // A configured severity replaces the rule's own (some rules report some findings
        // below their default, e.g. an unresolved texture is only a warning).
        if let Some(severity) = config.rules.get(meta.id).and_then(|r| r.severity) {
            for d in &mut diagnostics[start..] {
                d.severity = severity;
            }
        }
    }
    let diagnostics = apply_suppressions(&stage, config, path, diagnostics);
    let mut located: Vec<Located> = diagnostics.into_iter().map(|d| locate(&stage, d)).collect();
    located.sort_by(|a, b| {
        (&a.position.file, a.position.line, a.position.column, a.rule).cmp(&(
            &b.position.file,
            b.position.line,
            b.position.column,
            b.rule,
        ))
    });
    FileReport {
        path: path.to_path_buf(),
        status: FileStatus::Ok,
        diagnostics: located,
    }
}

fn unreadable_report(path: &Path, error: LoadError, config: &Config) -> FileReport {
    let (status, located) = match error {
        LoadError::Syntax { offset, message } => {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            let index = LineIndex::new(&text);
            let end = (offset + 1).min(text.len()).max(offset);
            let pos = position(path, &text, &index, Span::new(offset, end));
            let rule = crate::rules::syntax_error::META;
            let diagnostic = file_level(
                rule.id,
                config.severity(rule.id, rule.severity),
                message,
                path,
                Some(pos),
            );
            (FileStatus::SyntaxError, Some(diagnostic))
        }
        LoadError::NotText => (FileStatus::NotText, None),
        LoadError::NotFound | LoadError::Io(_) => (FileStatus::Unreadable, None),
    };
    let syntax_enabled = config.enabled(
        crate::rules::syntax_error::META.id,
        crate::rules::syntax_error::META.category,
        path,
    );
    FileReport {
        path: path.to_path_buf(),
        status,
        diagnostics: located.into_iter().filter(|_| syntax_enabled).collect(),
    }
}

fn apply_suppressions(
    stage: &Stage,
    config: &Config,
    path: &Path,
    diagnostics: Vec<Diagnostic>,
) -> Vec<Diagnostic> {
    let mut suppressions = suppress::collect(stage);
    let mut kept = Vec::new();
    for d in diagnostics {
        let line = d.layer.map(|l| {
            let loaded = stage.layers.get(l);
            loaded
                .line_index()
                .line_col(&loaded.text, d.span.start)
                .line
        });
        let hit = suppressions.iter_mut().find(|s| {
            s.covers(d.rule)
                && match &s.scope {
                    Scope::File => Some(s.layer) == d.layer,
                    Scope::Lines(from, to) => {
                        Some(s.layer) == d.layer && line.is_some_and(|l| (*from..=*to).contains(&l))
                    }
                    Scope::Prim(p) => d.prim.as_deref() == Some(p),
                }
        });
        match hit {
            Some(s) => s.used = true,
            None => kept.push(d),
        }
    }
    let meta = crate::rules::unused_suppression::META;
    if config.enabled(meta.id, meta.category, path) {
        for s in suppressions.iter().filter(|s| !s.used) {
            let what = if s.rules.is_empty() {
                "all rules".to_string()
            } else {
                s.rules.join(", ")
            };
            kept.push(
                Diagnostic::new(
                    meta,
                    format!("suppression of {what} silences nothing"),
                    s.layer,
                    s.span,
                )
                .help("remove it, or fix the rule id")
                .prim_opt(match &s.scope {
                    Scope::Prim(p) => Some(p.as_str()),
                    _ => None,
                }),
            );
        }
    }
    kept
}

impl Diagnostic {
    fn prim_opt(mut self, prim: Option<&str>) -> Self {
        self.prim = prim.map(str::to_string);
        self
    }
}

fn locate(stage: &Stage, d: Diagnostic) -> Located {
    let place = |layer, span| {
        let loaded = stage.layers.get(layer);
        position(&loaded.path, &loaded.text, loaded.line_index(), span)
    };
    let position = match d.layer {
        Some(layer) => place(layer, d.span),
        None => {
            file_level(
                d.rule,
                d.severity,
                String::new(),
                &stage.layers.get(stage.root_layer).path,
                None,
            )
            .position
        }
    };
    let fix = d.fix.map(|f: Fix| LocatedFix {
        applicability: f.applicability,
        message: f.message,
        edits: f
            .edits
            .into_iter()
            .map(|e| LocatedEdit {
                position: place(e.layer, e.span),
                replacement: e.replacement,
            })
            .collect(),
    });
    Located {
        rule: d.rule,
        severity: d.severity,
        message: d.message,
        position,
        prim: d.prim,
        property: d.property,
        labels: d
            .labels
            .into_iter()
            .map(|l| LocatedLabel {
                position: place(l.layer, l.span),
                message: l.message,
            })
            .collect(),
        help: d.help,
        fix,
        data: d.data,
    }
}
