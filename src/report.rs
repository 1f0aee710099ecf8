//! Output formats: full (miette, for people), concise (one line each), json (the stable
//! contract for dashboards), github (workflow annotations) and sarif (2.1.0).

use std::fmt::Write as _;
use std::io::Write as _;

use serde::Serialize;
use serde_json::{Value as Json, json};

use crate::check::{FileReport, Located};
use crate::lint::{RuleMeta, Severity};
use crate::source::Span;

mod finding_json;

/// An output format of `luxlint check`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Full,
    Concise,
    Json,
    Github,
    Sarif,
}

impl Format {
    /// The format named on the command line.
    pub fn parse(s: &str) -> Option<Format> {
        Some(match s {
            "full" => Format::Full,
            "concise" => Format::Concise,
            "json" => Format::Json,
            "github" => Format::Github,
            "sarif" => Format::Sarif,
            _ => return None,
        })
    }
}

/// Counts for the summary line and the JSON `summary`.
#[derive(Serialize)]
pub struct Summary {
    pub files: usize,
    pub errors: usize,
    pub warnings: usize,
    pub infos: usize,
}

/// Counts the files and the diagnostics at each severity.
pub fn summary(reports: &[FileReport]) -> Summary {
    let count = |s| reports.iter().map(|r| r.diagnostics.count(s)).sum();
    Summary {
        files: reports.len(),
        errors: count(Severity::Error),
        warnings: count(Severity::Warning),
        infos: count(Severity::Info),
    }
}

/// Writes the reports to `out`; `color` only affects the full format. Every format is
/// streamed, its findings rendered on all cores a few tasks ahead of the writer: 10^5 findings are
/// 150 MB of JSON text, or 140 MB of snippets, which is never held in memory whole.
pub fn write(
    format: Format,
    reports: &[FileReport],
    color: bool,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let findings: Vec<&Located> = diagnostics(reports).collect();
    match format {
        Format::Concise => {
            write_rendered(out, &findings, |_, d, text| {
                writeln!(text, "{}", concise_line(d))
            })?;
            out.write_all(summary_line(&summary(reports)).as_bytes())
        }
        // One finding a line, compact: a line to grep or count, and a report of 10^5
        // findings a quarter smaller than pretty text (145 MB were 39 MB of indentation).
        Format::Json => write_spliced(
            out,
            &json_report(reports),
            "diagnostics",
            &findings,
            |d, text| {
                finding_json::FindingWriter::new(text.out).finding(d);
                Ok(())
            },
        ),
        Format::Github => write_rendered(out, &findings, |_, d, text| {
            text.write_all(github_line(d).as_bytes())
        }),
        Format::Sarif => {
            let metas = rule_metas();
            write_spliced(
                out,
                &sarif(reports, &metas),
                "results",
                &findings,
                |d, text| serde_json::to_writer_pretty(text, &sarif_result(d, &metas)),
            )
        }
        Format::Full => {
            let theme = if color {
                miette::GraphicalTheme::unicode()
            } else {
                miette::GraphicalTheme::unicode_nocolor()
            };
            full(out, &findings, theme)?;
            out.write_all(summary_line(&summary(reports)).as_bytes())
        }
    }
}

/// Findings one task renders when a report is rendered on several threads. Each
/// circulating buffer holds one task's text: at 1,024 findings the four buffers two
/// threads circulate were 4 MB of pages (a tenth of a 10 MB check's heap); a task of 256
/// still writes about 200 KB at a time. A report of more than one task (257 findings and
/// up) is rendered on threads.
const RENDERED_TOGETHER: usize = 256;

/// The text reserved per item of a rendering task.
const BYTES_PER_ITEM: usize = 1024;

/// Tasks per rendering thread whose text may be rendered and waiting to be written:
/// enough that the threads go on rendering while the writer writes, few enough that the
/// text never piles up in memory.
const RENDERED_AHEAD_PER_THREAD: usize = 2;

/// Writes the rendering of every item, in item order. `render` is given the item's index
/// and appends its text; the items are rendered on every core.
fn write_rendered<T: Sync>(
    out: &mut impl std::io::Write,
    items: &[T],
    render: impl Fn(usize, &T, &mut Vec<u8>) -> std::io::Result<()> + Sync,
) -> std::io::Result<()> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    write_rendered_on(out, items, threads, render)
}

/// What a rendering thread hands the writer: a task's text, the error that stopped it,
/// or the panic of `render`.
type TaskText = std::thread::Result<std::io::Result<Vec<u8>>>;

/// [`write_rendered`] on up to `threads` threads. Tasks of [`RENDERED_TOGETHER`] items
/// are rendered on the threads while this one writes the finished ones in order: writing
/// a 145 MB report to a pipe no longer holds the renderers up, nor waiting for the slower
/// of a window's tasks. A fixed set of buffers circulates between them, so at most that
/// many tasks are ahead of the writer and their memory is reused, not faulted in anew.
fn write_rendered_on<T: Sync>(
    out: &mut impl std::io::Write,
    items: &[T],
    threads: usize,
    render: impl Fn(usize, &T, &mut Vec<u8>) -> std::io::Result<()> + Sync,
) -> std::io::Result<()> {
    let tasks: Vec<&[T]> = items.chunks(RENDERED_TOGETHER).collect();
    let render_task = |t: usize, text: &mut Vec<u8>| {
        text.clear();
        // Room for a typical finding (700-800 bytes as JSON or in full) up front: a
        // task's text grown by doubling was copied a dozen times.
        text.reserve(tasks[t].len() * BYTES_PER_ITEM);
        for (i, item) in tasks[t].iter().enumerate() {
            render(t * RENDERED_TOGETHER + i, item, text)?;
        }
        Ok::<_, std::io::Error>(())
    };
    let write_serially = |out: &mut dyn std::io::Write| {
        let mut text = Vec::new();
        for t in 0..tasks.len() {
            render_task(t, &mut text)?;
            out.write_all(&text)?;
        }
        Ok(())
    };
    let threads = threads.clamp(1, tasks.len().max(1));
    if threads == 1 {
        return write_serially(out);
    }
    let (free, free_buffers) = std::sync::mpsc::channel::<Vec<u8>>();
    for _ in 0..threads * RENDERED_AHEAD_PER_THREAD {
        // The receiver is alive: the send cannot fail.
        let _ = free.send(Vec::new());
    }
    let free_buffers = std::sync::Mutex::new(free_buffers);
    let (finished, rendered) = std::sync::mpsc::channel::<(usize, TaskText)>();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut panicked = None;
    let written = std::thread::scope(|scope| {
        let (free_buffers, next, render_task, task_count) =
            (&free_buffers, &next, &render_task, tasks.len());
        let work = |finished: std::sync::mpsc::Sender<(usize, TaskText)>| {
            move || {
                loop {
                    // A buffer is a turn: none is free while the writer is that far behind.
                    let buffer = free_buffers.lock().ok().and_then(|b| b.recv().ok());
                    let Some(mut text) = buffer else { break };
                    let t = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if t >= task_count {
                        break;
                    }
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        render_task(t, &mut text)
                    }));
                    if finished
                        .send((t, result.map(|r| r.map(|()| text))))
                        .is_err()
                    {
                        break;
                    }
                }
            }
        };
        let workers: Vec<_> = (0..threads)
            .filter_map(|_| {
                std::thread::Builder::new()
                    .stack_size(crate::lint::WORKER_STACK_BYTES)
                    .spawn_scoped(scope, work(finished.clone()))
                    .ok()
            })
            .collect();
        drop(finished);
        if workers.is_empty() {
            return write_serially(out);
        }
        // Each task's text or error is taken in task order, as on one thread.
        let mut waiting: Vec<Option<std::io::Result<Vec<u8>>>> =
            std::iter::repeat_with(|| None).take(tasks.len()).collect();
        let mut outcome = Ok(());
        let mut t = 0;
        while t < tasks.len() {
            let Some(text) = waiting[t].take() else {
                match rendered.recv() {
                    Ok((done, Ok(text))) => waiting[done] = Some(text),
                    Ok((_, Err(panic))) => {
                        panicked = Some(panic);
                        break;
                    }
                    Err(_) => {
                        outcome = Err(std::io::Error::other("the rendering threads stopped"));
                        break;
                    }
                }
                continue;
            };
            match text.and_then(|text| out.write_all(&text).map(|()| text)) {
                Ok(text) => {
                    t += 1;
                    // This thread holds the only sender and the receiver outlives it.
                    let _ = free.send(text);
                }
                Err(error) => {
                    outcome = Err(error);
                    break;
                }
            }
        }
        // The threads waiting for a buffer stop, and those rendering stop after the task.
        drop(free);
        drop(rendered);
        outcome
    });
    if let Some(panic) = panicked {
        std::panic::resume_unwind(panic);
    }
    written
}

/// Writes `document` as serde_json's pretty text with `items` as the elements of its
/// array field `field`, which `document` holds empty, each as `element` writes it from the
/// start of its own line, rendered in parallel. An element written as pretty text (every
/// line indented) gives the same text serde_json writes for a document holding them.
fn write_spliced<T: Sync>(
    out: &mut impl std::io::Write,
    document: &impl Serialize,
    field: &str,
    items: &[T],
    element: impl Fn(&T, &mut Indented<'_>) -> serde_json::Result<()> + Sync,
) -> std::io::Result<()> {
    let skeleton = serde_json::to_string_pretty(document)?;
    // Strings are escaped, so a raw newline and indentation before the key can only be the
    // formatter's: this is the field itself.
    let key = format!("\"{field}\": []");
    let at = skeleton
        .match_indices(&key)
        .map(|(at, _)| at)
        .find(|&at| skeleton[..at].trim_end_matches(' ').ends_with('\n'))
        .ok_or_else(|| std::io::Error::other(format!("no empty `{field}` in the report")))?;
    let outer = &skeleton[skeleton[..at].rfind('\n').map_or(0, |n| n + 1)..at];
    let indent = format!("{outer}  ");
    let open = at + key.len() - 1;
    out.write_all(&skeleton.as_bytes()[..open])?;
    if !items.is_empty() {
        write_rendered(out, items, |i, item, text| {
            text.extend_from_slice(if i == 0 { b"\n" } else { b",\n" });
            text.extend_from_slice(indent.as_bytes());
            let mut indented = Indented {
                out: text,
                indent: indent.as_bytes(),
            };
            Ok(element(item, &mut indented)?)
        })?;
        write!(out, "\n{outer}")?;
    }
    out.write_all(&skeleton.as_bytes()[open..])?;
    out.write_all(b"\n")
}

/// serde_json's pretty text, every line after the first indented by `indent`. The
/// pretty formatter ends each of its writes of formatting with the line break, and
/// strings escape theirs, so a write that ends a line is the formatter's.
struct Indented<'w> {
    out: &'w mut Vec<u8>,
    indent: &'w [u8],
}

impl std::io::Write for Indented<'_> {
    #[inline]
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.write_all(buf)?;
        Ok(buf.len())
    }

    // serde_json writes a few bytes at a time: inlined, each is a copy.
    #[inline]
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.out.extend_from_slice(buf);
        if buf.last() == Some(&b'\n') {
            self.out.extend_from_slice(self.indent);
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn diagnostics(reports: &[FileReport]) -> impl Iterator<Item = &Located> {
    reports.iter().flat_map(|r| &r.diagnostics)
}

/// `file:line:col: severity[rule] message`
pub fn concise_line(d: &Located) -> String {
    format!(
        "{}:{}:{}: {}[{}] {}",
        d.position.file.display(),
        d.position.line,
        d.position.column,
        d.severity.as_str(),
        d.rule,
        d.message
    )
}

fn summary_line(s: &Summary) -> String {
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    format!(
        "{} checked: {}, {}, {}\n",
        count(s.files, "file"),
        count(s.errors, "error"),
        count(s.warnings, "warning"),
        count(s.infos, "info")
    )
}

/// The JSON report (a stable contract: fields are added, never renamed), written
/// straight to text: a report of 10^5 findings never exists as a `serde_json::Value` tree.
#[derive(Serialize)]
struct JsonReport {
    version: u32,
    tool: JsonTool,
    files: Vec<JsonFile>,
    /// Empty: the findings are spliced in as they are rendered.
    diagnostics: [Json; 0],
    summary: Summary,
}

#[derive(Serialize)]
struct JsonTool {
    name: &'static str,
    version: &'static str,
}

#[derive(Serialize)]
struct JsonFile {
    path: String,
    status: crate::check::FileStatus,
}

fn json_report(reports: &[FileReport]) -> JsonReport {
    JsonReport {
        version: 1,
        tool: JsonTool {
            name: "luxlint",
            version: env!("CARGO_PKG_VERSION"),
        },
        files: reports
            .iter()
            .map(|r| JsonFile {
                path: crate::check::report_path(&r.path)
                    .to_string_lossy()
                    .into_owned(),
                status: r.status,
            })
            .collect(),
        diagnostics: [],
        summary: summary(reports),
    }
}

/// GitHub's workflow command escaping for messages and properties.
fn escape_data(s: &str) -> String {
    s.replace('%', "%25")
        .replace('\r', "%0D")
        .replace('\n', "%0A")
}

fn escape_property(s: &str) -> String {
    escape_data(s).replace(':', "%3A").replace(',', "%2C")
}

/// One workflow annotation line.
fn github_line(d: &Located) -> String {
    let level = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Info => "notice",
    };
    format!(
        "::{level} file={},line={},col={},endLine={},endColumn={},title={}::{}\n",
        escape_property(&d.position.file.display().to_string()),
        d.position.line,
        d.position.column,
        d.position.end_line,
        d.position.end_column,
        escape_property(&format!("luxlint {}", d.rule)),
        escape_data(&d.message)
    )
}

/// Every rule, registry order first, then the engine's: SARIF's `ruleIndex` points here.
fn rule_metas() -> Vec<&'static RuleMeta> {
    crate::rules::all()
        .iter()
        .map(|r| r.meta())
        .chain(crate::check::ENGINE_RULES.iter().copied())
        .collect()
}

/// A SARIF log. Field order is the sorted order `json!` gave, so the output is unchanged.
#[derive(Serialize)]
struct SarifLog {
    #[serde(rename = "$schema")]
    schema: &'static str,
    runs: [SarifRun; 1],
    version: &'static str,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct SarifRun {
    column_kind: &'static str,
    invocations: Json,
    original_uri_base_ids: Json,
    /// Empty: the results are spliced in as they are rendered.
    results: [Json; 0],
    tool: Json,
}

fn sarif_result(d: &Located, metas: &[&RuleMeta]) -> Json {
    let mut result = json!({
        "ruleId": d.rule,
        "level": sarif_level(d.severity),
        "message": {"text": d.message},
        "locations": [{
            "physicalLocation": {
                "artifactLocation": artifact_location(&d.position.file),
                "region": region(&d.position),
            },
            "logicalLocations": d.prim.iter().map(|p| json!({
                "fullyQualifiedName": match &d.property { Some(prop) => format!("{p}.{prop}"), None => p.to_string() },
                "kind": if d.property.is_some() { "member" } else { "object" },
            })).collect::<Vec<_>>(),
        }],
        "relatedLocations": d.labels.iter().enumerate().map(|(i, l)| json!({
            "id": i,
            "message": {"text": l.message},
            "physicalLocation": {
                "artifactLocation": artifact_location(&l.position.file),
                "region": region(&l.position),
            },
        })).collect::<Vec<_>>(),
    });
    if let Some(i) = metas.iter().position(|m| m.id == d.rule) {
        result["ruleIndex"] = json!(i);
    }
    if let Some(fix) = &d.fix {
        result["fixes"] = json!([sarif_fix(fix)]);
    }
    result
}

fn sarif(reports: &[FileReport], metas: &[&RuleMeta]) -> SarifLog {
    let rules: Vec<Json> = metas
        .iter()
        .map(|m| {
            json!({
                "id": m.id,
                "shortDescription": {"text": m.summary},
                "defaultConfiguration": {"level": sarif_level(m.severity)},
                "properties": {"category": m.category.as_str(), "fix": m.fix.as_str()},
            })
        })
        .collect();
    let failed: Vec<Json> = reports
        .iter()
        .filter(|r| r.status.is_failure())
        .map(|r| {
            json!({
                "level": "error",
                "message": {"text": format!("{} was not checked ({})", crate::check::report_path(&r.path).to_string_lossy(), status_name(r.status))},
            })
        })
        .collect();
    let base = std::env::current_dir()
        .map(|d| file_uri(&d) + "/")
        .unwrap_or_else(|_| "file:///".to_string());
    SarifLog {
        schema: "https://json.schemastore.org/sarif-2.1.0.json",
        runs: [SarifRun {
            column_kind: "unicodeCodePoints",
            invocations: json!([{
                "executionSuccessful": failed.is_empty(),
                "toolExecutionNotifications": failed,
            }]),
            original_uri_base_ids: json!({"SRCROOT": {"uri": base}}),
            results: [],
            tool: json!({"driver": {
                "name": "luxlint",
                "version": env!("CARGO_PKG_VERSION"),
                "informationUri": "https://openusd.org/release/api/usd_lux_page_front.html",
                "rules": rules,
            }}),
        }],
        version: "2.1.0",
    }
}

fn status_name(status: crate::check::FileStatus) -> String {
    serde_json::to_value(status)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn region(p: &crate::check::Position) -> Json {
    json!({
        "startLine": p.line,
        "startColumn": p.column,
        "endLine": p.end_line,
        "endColumn": p.end_column,
    })
}

fn sarif_fix(fix: &crate::check::LocatedFix) -> Json {
    let mut by_file: Vec<(&std::path::Path, Vec<Json>)> = Vec::new();
    for e in &fix.edits {
        let replacement = json!({
            "deletedRegion": region(&e.position),
            "insertedContent": {"text": e.replacement},
        });
        match by_file.iter_mut().find(|(f, _)| *f == &*e.position.file) {
            Some((_, list)) => list.push(replacement),
            None => by_file.push((&e.position.file, vec![replacement])),
        }
    }
    json!({
        "description": {"text": fix.message},
        "artifactChanges": by_file.into_iter().map(|(file, replacements)| json!({
            "artifactLocation": artifact_location(file),
            "replacements": replacements,
        })).collect::<Vec<_>>(),
    })
}

fn sarif_level(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Info => "note",
    }
}

/// Percent-encodes a path for a URI, keeping `/` and RFC 3986's unreserved characters.
fn encode_path(path: &std::path::Path) -> String {
    #[cfg(unix)]
    let bytes = std::os::unix::ffi::OsStrExt::as_bytes(path.as_os_str()).to_vec();
    #[cfg(not(unix))]
    let bytes = path.to_string_lossy().into_owned().into_bytes();
    let mut out = String::new();
    for b in bytes {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                out.push(b as char)
            }
            _ => {
                let _ = write!(out, "%{b:02X}");
            }
        }
    }
    out
}

fn file_uri(absolute: &std::path::Path) -> String {
    format!("file://{}", encode_path(absolute))
}

/// Relative paths are relative to the working directory, named `SRCROOT` in the run;
/// code scanning services map that to the repository root.
fn artifact_location(path: &std::path::Path) -> Json {
    if path.is_absolute() {
        json!({"uri": file_uri(path)})
    } else {
        json!({"uri": encode_path(path), "uriBaseId": "SRCROOT"})
    }
}

/// A diagnostic as miette renders it: source snippet, labels and help.
#[derive(Debug)]
struct Rendered {
    message: String,
    code: String,
    severity: miette::Severity,
    help: Option<String>,
    source: Option<Snippet>,
    labels: Vec<miette::LabeledSpan>,
}

impl std::fmt::Display for Rendered {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Rendered {}

impl miette::Diagnostic for Rendered {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new(&self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(self.severity)
    }

    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().cloned()))
    }
}

/// Lines of context miette shows around a label (its default, set explicitly because
/// [`Snippet`] must hold exactly those lines).
const CONTEXT_LINES: usize = 1;

/// A snippet larger than this (a very long line, or a span over many lines) is cut to
/// [`CUT_MARGIN`] bytes around the start of its main span.
const MAX_SNIPPET: usize = 4096;
const CUT_MARGIN: usize = 240;

/// The part of a layer miette renders for one diagnostic: the lines around its main span,
/// with their real line numbers and columns. Giving miette the whole file made it count
/// lines from the top of the file for every diagnostic (3 s for the 1,200 findings of a
/// 1 MB layer, quadratic in the file), and a label on a very long line overflowed its
/// formatting widths (a panic).
#[derive(Debug)]
struct Snippet {
    name: String,
    text: String,
    /// Byte offset of `text` in the file.
    start: usize,
    /// Line and column (0-based, in chars) of `text`'s first byte in the file.
    line: usize,
    column: usize,
}

impl Snippet {
    /// The snippet around `span` of `file_text`, which starts at 1-based `line`, `column`.
    fn around(name: String, file_text: &str, span: Span, line: u32, column: u32) -> Snippet {
        let line_start = |at: usize| file_text[..at].rfind('\n').map_or(0, |n| n + 1);
        let line_end = |at: usize| {
            file_text[at..]
                .find('\n')
                .map_or(file_text.len(), |n| at + n)
        };
        let mut start = line_start(span.start as usize);
        let mut first_line = (line as usize).saturating_sub(1);
        for _ in 0..CONTEXT_LINES {
            if start == 0 {
                break;
            }
            start = line_start(start - 1);
            first_line = first_line.saturating_sub(1);
        }
        let mut end = line_end(span.end as usize);
        for _ in 0..CONTEXT_LINES {
            if end < file_text.len() {
                end = line_end(end + 1);
            }
        }
        // Not the `\r` of a `\r\n`: a lone `\r` at the end makes miette number the
        // snippet's last line one too low.
        if end > span.end as usize && file_text.as_bytes()[end - 1] == b'\r' {
            end -= 1;
        }
        let mut first_column = 0;
        if end - start > MAX_SNIPPET {
            // Cut within the main span's first line, so the window's line is that line.
            let from = file_text
                .floor_char_boundary((span.start as usize).saturating_sub(CUT_MARGIN))
                .max(line_start(span.start as usize));
            let to = file_text.ceil_char_boundary((span.start as usize + CUT_MARGIN).min(end));
            first_line = (line as usize).saturating_sub(1);
            first_column = (column as usize)
                .saturating_sub(1)
                .saturating_sub(file_text[from..span.start as usize].chars().count());
            (start, end) = (from, to.max(span.start as usize));
        }
        Snippet {
            name,
            text: file_text[start..end].to_string(),
            start,
            line: first_line,
            column: first_column,
        }
    }

    /// `span` (file offsets) cut to the snippet, if it overlaps it at its start.
    fn clip(&self, span: Span) -> Option<std::ops::Range<usize>> {
        let end = self.start + self.text.len();
        let range = span.range();
        (range.start >= self.start && range.start <= end).then(|| range.start..range.end.min(end))
    }
}

impl miette::SourceCode for Snippet {
    fn read_span<'a>(
        &'a self,
        span: &miette::SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let local = span
            .offset()
            .checked_sub(self.start)
            .ok_or(miette::MietteError::OutOfBounds)?;
        let inner = self.text.as_str().read_span(
            &miette::SourceSpan::new(local.into(), span.len()),
            context_lines_before,
            context_lines_after,
        )?;
        let column = inner.column() + if inner.line() == 0 { self.column } else { 0 };
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            miette::SourceSpan::new(
                (inner.span().offset() + self.start).into(),
                inner.span().len(),
            ),
            inner.line() + self.line,
            column,
            inner.line_count(),
        )))
    }
}

/// The columns the full format fills.
const FULL_WIDTH: usize = 100;

/// The columns of a line of a finding's message and of its help that miette's wrapping
/// leaves after their indentation, in its width less two: `  × ` (its severity icon, one
/// char, counted as two columns to be safe) and `  help: `.
const MESSAGE_ROOM: usize = FULL_WIDTH - 2 - 5;
const HELP_ROOM: usize = FULL_WIDTH - 2 - 8;

/// Does miette show `text` the same not wrapped as wrapped to `room` columns? Wrapping
/// (textwrap's first fit) keeps a line that fits whole, less its trailing spaces, and
/// indents a blank line in full; not wrapped, each line is kept as it is, a blank one with
/// its indentation trimmed. A line of printable ASCII is as many columns as bytes.
fn fits_unwrapped(text: &str, room: usize) -> bool {
    text.split('\n').all(|line| {
        !line.is_empty()
            && line.len() <= room
            && !line.ends_with(' ')
            && line.bytes().all(|b| (b' '..=b'~').contains(&b))
    })
}

/// The full format's renderer, wrapping text as miette does.
fn full_handler(theme: miette::GraphicalTheme) -> miette::GraphicalReportHandler {
    miette::GraphicalReportHandler::new_themed(theme)
        .with_width(FULL_WIDTH)
        .with_context_lines(CONTEXT_LINES)
}

/// Help texts that are kept with their footers (miette's rendering of the help) at most:
/// beyond them, a help is rendered with its finding.
const FOOTERS_KEPT: usize = 256;

/// Footers rendered once per help text. miette renders the help last, from nothing but
/// its text, so a finding's rendering is its rendering without the help, then the footer.
#[derive(Default)]
struct Footers(std::sync::Mutex<std::collections::HashMap<String, std::sync::Arc<str>>>);

impl Footers {
    /// The footer of `help` as `handler` renders it, or `None` once [`FOOTERS_KEPT`]
    /// other texts are kept.
    fn of(
        &self,
        handler: &miette::GraphicalReportHandler,
        help: &str,
    ) -> Result<Option<std::sync::Arc<str>>, std::fmt::Error> {
        let mut kept = self
            .0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(footer) = kept.get(help) {
            return Ok(Some(std::sync::Arc::clone(footer)));
        }
        if kept.len() >= FOOTERS_KEPT {
            return Ok(None);
        }
        let render = |help: Option<&str>| {
            let probe = Rendered {
                message: String::new(),
                code: String::new(),
                severity: miette::Severity::Advice,
                help: help.map(str::to_owned),
                source: None,
                labels: Vec::new(),
            };
            let mut shown = String::new();
            handler.render_report(&mut shown, &probe).map(|()| shown)
        };
        let (with, without) = (render(Some(help))?, render(None)?);
        let footer: std::sync::Arc<str> =
            with.strip_prefix(&without).ok_or(std::fmt::Error)?.into();
        kept.insert(help.to_owned(), std::sync::Arc::clone(&footer));
        Ok(Some(footer))
    }
}

/// Writes each finding as miette renders it, with a snippet of the layer it points at.
fn full(
    out: &mut impl std::io::Write,
    findings: &[&Located],
    theme: miette::GraphicalTheme,
) -> std::io::Result<()> {
    let wrapping = full_handler(theme);
    // Wrapping looks up every char's Unicode line-break class: it was a third of a full
    // report's instructions, though most findings' text needs no wrapping.
    let unwrapped = wrapping.clone().with_wrap_lines(false);
    let footers = Footers::default();
    // Each layer is read once, before the findings are rendered on several threads.
    let mut sources: std::collections::HashMap<&std::path::Path, Option<String>> =
        Default::default();
    for d in findings {
        sources
            .entry(&d.position.file)
            .or_insert_with(|| std::fs::read_to_string(&d.position.file).ok());
    }
    write_rendered(out, findings, |_, d, out| {
        // A span is shown only if it still fits the file (it may be binary, unreadable,
        // or have changed since the check).
        let fits = |text: Option<&String>, span: crate::source::Span| {
            text.is_some_and(|t| t.get(span.range()).is_some())
        };
        // The engine's file-level diagnostics (binary, unreadable) have nothing to show.
        let engine = crate::check::ENGINE_RULES.iter().any(|m| m.id == d.rule);
        let text = sources[&*d.position.file]
            .as_ref()
            .filter(|t| !engine && t.get(d.position.span.range()).is_some());
        let snippet = text.as_ref().map(|t| {
            let p = &d.position;
            Snippet::around(p.file.display().to_string(), t, p.span, p.line, p.column)
        });
        let mut labels = Vec::new();
        let mut help: Option<String> = d.help.as_deref().map(str::to_owned);
        let mut message = d.message.to_string();
        if let Some(snippet) = &snippet {
            let name = match (&d.prim, &d.property) {
                (Some(p), Some(prop)) => Some(format!("{p}.{prop}")),
                (Some(p), None) => Some(p.to_string()),
                _ => None,
            };
            let main = snippet.clip(d.position.span).unwrap_or_default();
            labels.push(miette::LabeledSpan::new_primary_with_span(name, main));
        } else {
            message = format!("{}: {message}", d.position.file.display());
        }
        for l in &d.labels {
            let shown = snippet
                .as_ref()
                .filter(|_| l.position.file == d.position.file && fits(text, l.position.span))
                .and_then(|s| s.clip(l.position.span));
            if let Some(range) = shown {
                labels.push(miette::LabeledSpan::new_with_span(
                    Some(l.message.clone()),
                    range,
                ));
            } else {
                // Labels in other layers become notes with their position.
                let note = format!(
                    "{} ({}:{}:{})",
                    l.message,
                    l.position.file.display(),
                    l.position.line,
                    l.position.column
                );
                help = Some(match help {
                    Some(h) => format!("{h}\n{note}"),
                    None => note,
                });
            }
        }
        // A help that must be wrapped is rendered apart, as its footer: a few texts are
        // the help of most findings.
        let footer = match &help {
            Some(h) if !fits_unwrapped(h, HELP_ROOM) => {
                footers.of(&wrapping, h).map_err(std::io::Error::other)?
            }
            _ => None,
        };
        if footer.is_some() {
            help = None;
        }
        let rendered = Rendered {
            message,
            code: d.rule.to_string(),
            severity: match d.severity {
                Severity::Error => miette::Severity::Error,
                Severity::Warning => miette::Severity::Warning,
                Severity::Info => miette::Severity::Advice,
            },
            help,
            source: snippet,
            labels,
        };
        let fits = fits_unwrapped(&rendered.message, MESSAGE_ROOM)
            && (rendered.help.as_deref()).is_none_or(|help| fits_unwrapped(help, HELP_ROOM));
        let handler = if fits { &unwrapped } else { &wrapping };
        let mut shown = String::new();
        handler
            .render_report(&mut shown, &rendered)
            .map_err(std::io::Error::other)?;
        if let Some(footer) = footer {
            shown.push_str(&footer);
        }
        shown.push('\n');
        out.write_all(shown.as_bytes())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Document<'a> {
        before: &'a str,
        nested: Nested<'a>,
        after: [u32; 2],
    }

    #[derive(Serialize)]
    struct Nested<'a> {
        items: &'a [Json],
        count: usize,
    }

    /// Elements with escapes, nesting and empty containers, over several windows.
    fn items(n: usize) -> Vec<Json> {
        (0..n)
            .map(|i| {
                json!({
                    "text": format!("line {i}\n\"quoted\" \u{e9}: []"),
                    "empty": {}, "none": [], "deep": {"list": [i, {"x": [1.5, null]}]},
                })
            })
            .collect()
    }

    fn spliced(items: &[Json]) -> String {
        let document = Document {
            before: "\"items\": []",
            nested: Nested {
                items: &[],
                count: items.len(),
            },
            after: [1, 2],
        };
        let mut out = Vec::new();
        write_spliced(&mut out, &document, "items", items, |item, text| {
            serde_json::to_writer_pretty(text, item)
        })
        .unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn spliced_elements_are_the_text_serde_json_writes_for_the_whole_document() {
        let window = RENDERED_TOGETHER * 2 * 2;
        for n in [0, 1, 2, RENDERED_TOGETHER + 1, window * 2 + 3] {
            let items = items(n);
            let whole = Document {
                before: "\"items\": []",
                nested: Nested {
                    items: &items,
                    count: n,
                },
                after: [1, 2],
            };
            let expected = serde_json::to_string_pretty(&whole).unwrap() + "\n";
            assert_eq!(spliced(&items), expected, "{n} items");
        }
    }

    /// Findings with every optional part present and absent, labels and edits zero to
    /// two, and texts needing every kind of escape.
    fn findings() -> Vec<Located> {
        use crate::check::{LocatedEdit, LocatedFix, LocatedLabel, Position};
        use crate::lint::FixAvailability;
        let texts = [
            "plain",
            "",
            "quote \" backslash \\ slash / tab \t cr \r nl \n",
            "bell \u{7} bs \u{8} ff \u{c} us \u{1f} del \u{7f} nul \u{0}",
            "unicode \u{e9} \u{1F4A1} `inputs:intensity`",
            "brackets {[\"a\": 1, \\\"]} in text",
        ];
        // Positions of one file share its name, as a report's do; others interleave.
        let shared: std::sync::Arc<std::path::Path> = std::path::Path::new("one.usda").into();
        let position = |i: usize| Position {
            file: match i % 3 {
                0 => shared.clone(),
                _ => std::path::Path::new(&format!("dir {i}/\u{e9}\"x.usda")).into(),
            },
            line: i as u32 * 1_000_003 + 1,
            column: 1 + i as u32,
            end_line: u32::MAX - i as u32,
            end_column: 10,
            span: Span::new(0, 0),
        };
        (0..40)
            .map(|i| {
                let text = |k: usize| texts[(i + k) % texts.len()].to_string();
                let labels = (0..i % 3)
                    .map(|k| LocatedLabel {
                        position: position(i + k),
                        message: text(k + 1),
                    })
                    .collect();
                let fix = (i % 4 != 0).then(|| {
                    Box::new(LocatedFix {
                        applicability: [FixAvailability::Safe, FixAvailability::Unsafe][i % 2],
                        message: text(2).into(),
                        edits: (0..i % 3)
                            .map(|k| LocatedEdit {
                                position: position(k),
                                replacement: text(k + 3),
                                original: None,
                            })
                            .collect(),
                    })
                });
                let data = (i % 5 == 1).then(|| {
                    crate::lint::Data::new(&json!({
                        "time": 1.5e-300, "rgb": [0.1, f64::MAX, 3.0],
                        "nested": {"empty": [], "none": {}, "text": text(0), text(5): text(4)},
                        "deep": [[[[[[[[[[{"a": [1, {}], "b": null}]]]]]]]]]],
                    }))
                });
                Located {
                    rule: ["redundant-fallback", "unresolved-asset"][i % 2],
                    severity: [Severity::Info, Severity::Warning, Severity::Error][i % 3],
                    message: text(0).into(),
                    position: position(i),
                    prim: (i % 3 != 1).then(|| text(1).into()),
                    property: (i % 2 == 0).then(|| text(4).into()),
                    labels,
                    help: (i % 3 != 2).then(|| text(3).into()),
                    fix,
                    data,
                }
            })
            .collect()
    }

    /// Whatever text `fits_unwrapped` lets through renders the same without wrapping, in
    /// both themes and at every severity: lines up to the room and just past it, with
    /// trailing, leading and only spaces, blank lines, a final line break, non-ASCII and
    /// control chars, lines blank but for a tab or a no-break space, and words that wrap
    /// at hyphens and slashes.
    #[test]
    fn text_that_fits_renders_the_same_unwrapped() {
        let long = "see /World/Lights/key-light-01 and its inputs:intensity ".repeat(3);
        let texts = [
            "a short message".to_string(),
            "x".repeat(MESSAGE_ROOM),
            "x".repeat(HELP_ROOM),
            format!("{} y", "x".repeat(MESSAGE_ROOM - 2)),
            "w ".repeat(MESSAGE_ROOM / 2 + 1).trim_end().to_string(),
            "w-".repeat(HELP_ROOM / 2 + 1),
            long.trim_end().to_string(),
            long.clone(),
            "trailing space ".to_string(),
            "  leading spaces".to_string(),
            "   ".to_string(),
            "two\nlines".to_string(),
            "blank\n\nline".to_string(),
            "final break\n".to_string(),
            String::new(),
            "tab\there".to_string(),
            // Blank to Rust's `trim`, which the unwrapped text's indentation follows.
            "\t".to_string(),
            "\u{a0}".to_string(),
            "café × ⚠ 漢字".to_string(),
        ];
        let render = |handler: &miette::GraphicalReportHandler, rendered: &Rendered| {
            let mut shown = String::new();
            handler.render_report(&mut shown, rendered).unwrap();
            shown
        };
        let mut compared = 0;
        for theme in [
            miette::GraphicalTheme::unicode(),
            miette::GraphicalTheme::unicode_nocolor(),
        ] {
            let wrapping = full_handler(theme);
            let unwrapped = wrapping.clone().with_wrap_lines(false);
            for severity in [
                miette::Severity::Error,
                miette::Severity::Warning,
                miette::Severity::Advice,
            ] {
                for message in &texts {
                    for help in std::iter::once(None).chain(texts.iter().map(Some)) {
                        if !(fits_unwrapped(message, MESSAGE_ROOM)
                            && help.is_none_or(|h| fits_unwrapped(h, HELP_ROOM)))
                        {
                            continue;
                        }
                        let rendered = Rendered {
                            message: message.clone(),
                            code: "some-rule".to_string(),
                            severity,
                            help: help.cloned(),
                            source: None,
                            labels: Vec::new(),
                        };
                        assert_eq!(
                            render(&unwrapped, &rendered),
                            render(&wrapping, &rendered),
                            "message {message:?}, help {help:?}"
                        );
                        compared += 1;
                    }
                }
            }
        }
        // Eight messages fit (short, leading spaces, the full room, two lines, ...) and
        // five helps (none among them), in two themes at three severities.
        assert_eq!(compared, 2 * 3 * 8 * 5);
    }

    /// A finding rendered without its help, then the help's kept footer, is the finding
    /// rendered with it, in both themes, for helps of one and several lines that wrap;
    /// past the texts kept, the footer is left to the finding.
    #[test]
    fn a_finding_and_its_footer_are_the_finding_with_its_help() {
        let helps = [
            "set `inputs:intensity` to a positive value; a negative one is clamped ".repeat(3),
            format!(
                "{}\nthe light (/World/Lights/key-light.usda:12:7)",
                "word ".repeat(30)
            ),
            "short".to_string(),
        ];
        for theme in [
            miette::GraphicalTheme::unicode(),
            miette::GraphicalTheme::unicode_nocolor(),
        ] {
            let handler = full_handler(theme);
            let footers = Footers::default();
            for help in &helps {
                for severity in [miette::Severity::Error, miette::Severity::Advice] {
                    let finding = |help: Option<&String>| Rendered {
                        message: "the light's intensity is negative".to_string(),
                        code: "negative-emission".to_string(),
                        severity,
                        help: help.cloned(),
                        source: None,
                        labels: Vec::new(),
                    };
                    let (mut split, mut whole) = (String::new(), String::new());
                    handler.render_report(&mut split, &finding(None)).unwrap();
                    split.push_str(&footers.of(&handler, help).unwrap().unwrap());
                    handler
                        .render_report(&mut whole, &finding(Some(help)))
                        .unwrap();
                    assert_eq!(split, whole);
                }
            }
        }
        let footers = Footers::default();
        let handler = full_handler(miette::GraphicalTheme::unicode_nocolor());
        for i in 0..FOOTERS_KEPT {
            assert!(
                footers
                    .of(&handler, &format!("help {i}"))
                    .unwrap()
                    .is_some()
            );
        }
        assert!(footers.of(&handler, "help 0").unwrap().is_some());
        assert!(footers.of(&handler, "one more").unwrap().is_none());
    }

    #[test]
    fn findings_are_written_as_serde_json_writes_them() {
        for finding in findings() {
            let expected = serde_json::to_string(&finding).unwrap();
            let mut written = Vec::new();
            finding_json::FindingWriter::new(&mut written).finding(&finding);
            assert_eq!(String::from_utf8(written).unwrap(), expected);
        }
    }

    #[test]
    fn rendered_items_keep_their_order_and_indices() {
        // More tasks than buffers in flight, the last one short, on every thread count.
        let items: Vec<usize> = (0..RENDERED_TOGETHER * 9 + 5).collect();
        let expected: String = items.iter().map(|i| format!("{i} {i}\n")).collect();
        for threads in 1..=3 {
            let mut out = Vec::new();
            write_rendered_on(&mut out, &items, threads, |i, item, text| {
                // Later tasks finish first at times: the writer must wait for each in turn.
                if i % RENDERED_TOGETHER == 0 && (i / RENDERED_TOGETHER).is_multiple_of(3) {
                    std::thread::sleep(std::time::Duration::from_millis(5));
                }
                writeln!(text, "{i} {item}")
            })
            .unwrap();
            assert_eq!(
                String::from_utf8(out).unwrap(),
                expected,
                "{threads} threads"
            );
        }
    }

    /// Takes `room` bytes, then refuses everything.
    struct Full {
        written: Vec<u8>,
        room: usize,
    }

    impl std::io::Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.written.len() + buf.len() > self.room {
                return Err(std::io::Error::other("full"));
            }
            self.written.extend_from_slice(buf);
            Ok(buf.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn rendering_stops_at_the_first_error_of_the_writer_or_of_a_task() {
        let items: Vec<usize> = (0..RENDERED_TOGETHER * 6).collect();
        let line = |i: usize, text: &mut Vec<u8>| writeln!(text, "{i:08}");
        for threads in 1..=3 {
            // Room for two tasks' text: the third is refused, and nothing after it is tried.
            let mut out = Full {
                written: Vec::new(),
                room: 2 * RENDERED_TOGETHER * 9 + 1,
            };
            let error = write_rendered_on(&mut out, &items, threads, |i, _, text| line(i, text));
            assert_eq!(error.unwrap_err().to_string(), "full");
            assert_eq!(
                out.written.len(),
                2 * RENDERED_TOGETHER * 9,
                "{threads} threads"
            );
            // A task that fails: the text before it is written, its own and later are not.
            let mut out = Vec::new();
            let error = write_rendered_on(&mut out, &items, threads, |i, _, text| {
                if i == 3 * RENDERED_TOGETHER + 7 {
                    return Err(std::io::Error::other("render"));
                }
                line(i, text)
            });
            assert_eq!(error.unwrap_err().to_string(), "render");
            assert_eq!(out.len(), 3 * RENDERED_TOGETHER * 9, "{threads} threads");
        }
    }

    #[test]
    fn a_panic_while_rendering_is_raised_again() {
        let items: Vec<usize> = (0..RENDERED_TOGETHER * 4).collect();
        for threads in 1..=3 {
            let panic = std::panic::catch_unwind(|| {
                write_rendered_on(&mut Vec::new(), &items, threads, |i, _, text| {
                    assert!(i != 2 * RENDERED_TOGETHER + 1, "renderer bug");
                    writeln!(text, "{i}")
                })
            })
            .unwrap_err();
            let message = panic.downcast_ref::<&str>().copied();
            assert_eq!(message, Some("renderer bug"), "{threads} threads");
        }
    }
}
