//! Output formats: full (miette, for people), concise (one line each), json (the stable
//! contract for dashboards), github (workflow annotations) and sarif (2.1.0).

use std::fmt::Write as _;

use serde_json::{Value as Json, json};

use crate::check::{FileReport, Located};
use crate::lint::Severity;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Full,
    Concise,
    Json,
    Github,
    Sarif,
}

impl Format {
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

pub struct Summary {
    pub files: usize,
    pub errors: usize,
    pub warnings: usize,
    pub infos: usize,
}

pub fn summary(reports: &[FileReport]) -> Summary {
    let count = |s| {
        reports
            .iter()
            .flat_map(|r| &r.diagnostics)
            .filter(|d| d.severity == s)
            .count()
    };
    Summary {
        files: reports.len(),
        errors: count(Severity::Error),
        warnings: count(Severity::Warning),
        infos: count(Severity::Info),
    }
}

pub fn render(format: Format, reports: &[FileReport]) -> String {
    match format {
        Format::Concise => concise(reports),
        Format::Json => {
            serde_json::to_string_pretty(&json_report(reports)).unwrap_or_default() + "\n"
        }
        Format::Github => github(reports),
        Format::Sarif => serde_json::to_string_pretty(&sarif(reports)).unwrap_or_default() + "\n",
        Format::Full => full(reports),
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

fn concise(reports: &[FileReport]) -> String {
    let mut out = String::new();
    for d in diagnostics(reports) {
        out.push_str(&concise_line(d));
        out.push('\n');
    }
    out.push_str(&summary_line(&summary(reports)));
    out
}

fn summary_line(s: &Summary) -> String {
    format!(
        "{} files checked: {} errors, {} warnings, {} infos\n",
        s.files, s.errors, s.warnings, s.infos
    )
}

pub fn json_report(reports: &[FileReport]) -> Json {
    let s = summary(reports);
    json!({
        "version": 1,
        "tool": {"name": "luxlint", "version": env!("CARGO_PKG_VERSION")},
        "files": reports.iter().map(|r| json!({
            "path": crate::lint::display_path(&r.path),
            "status": r.status,
        })).collect::<Vec<_>>(),
        "diagnostics": diagnostics(reports).collect::<Vec<_>>(),
        "summary": {"files": s.files, "errors": s.errors, "warnings": s.warnings, "infos": s.infos},
    })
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

fn github(reports: &[FileReport]) -> String {
    let mut out = String::new();
    for d in diagnostics(reports) {
        let level = match d.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "notice",
        };
        let _ = writeln!(
            out,
            "::{level} file={},line={},col={},endLine={},endColumn={},title={}::{}",
            escape_property(&d.position.file.display().to_string()),
            d.position.line,
            d.position.column,
            d.position.end_line,
            d.position.end_column,
            escape_property(&format!("luxlint {}", d.rule)),
            escape_data(&d.message)
        );
    }
    out
}

fn sarif(reports: &[FileReport]) -> Json {
    let rules: Vec<Json> = crate::rules::all()
        .iter()
        .map(|r| {
            let m = r.meta();
            json!({
                "id": m.id,
                "shortDescription": {"text": m.summary},
                "defaultConfiguration": {"level": sarif_level(m.severity)},
                "properties": {"category": m.category.as_str()},
            })
        })
        .collect();
    let results: Vec<Json> = diagnostics(reports)
        .map(|d| {
            let mut result = json!({
                "ruleId": d.rule,
                "level": sarif_level(d.severity),
                "message": {"text": d.message},
                "locations": [{
                    "physicalLocation": {
                        "artifactLocation": {"uri": uri(&d.position.file)},
                        "region": {
                            "startLine": d.position.line,
                            "startColumn": d.position.column,
                            "endLine": d.position.end_line,
                            "endColumn": d.position.end_column,
                        }
                    },
                    "logicalLocations": d.prim.iter().map(|p| json!({
                        "fullyQualifiedName": match &d.property { Some(prop) => format!("{p}.{prop}"), None => p.clone() },
                        "kind": "member",
                    })).collect::<Vec<_>>(),
                }],
            });
            if let Some(i) = crate::rules::all().iter().position(|r| r.meta().id == d.rule) {
                result["ruleIndex"] = json!(i);
            }
            result
        })
        .collect();
    json!({
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{
            "tool": {"driver": {
                "name": "luxlint",
                "version": env!("CARGO_PKG_VERSION"),
                "informationUri": "https://openusd.org/release/api/usd_lux_page_front.html",
                "rules": rules,
            }},
            "results": results,
        }],
    })
}

fn sarif_level(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Info => "note",
    }
}

fn uri(path: &std::path::Path) -> String {
    path.to_string_lossy()
        .replace('\\', "/")
        .replace(' ', "%20")
}

/// A diagnostic as miette renders it: source snippet, labels and help.
#[derive(Debug)]
struct Rendered {
    message: String,
    code: String,
    severity: miette::Severity,
    help: Option<String>,
    source: miette::NamedSource<String>,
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
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().cloned()))
    }
}

fn full(reports: &[FileReport]) -> String {
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
    let mut sources: std::collections::HashMap<std::path::PathBuf, String> = Default::default();
    let mut out = String::new();
    for d in diagnostics(reports) {
        let text = sources
            .entry(d.position.file.clone())
            .or_insert_with(|| std::fs::read_to_string(&d.position.file).unwrap_or_default())
            .clone();
        let mut labels = vec![miette::LabeledSpan::new_primary_with_span(
            Some(match (&d.prim, &d.property) {
                (Some(p), Some(prop)) => format!("{p}.{prop}"),
                (Some(p), None) => p.clone(),
                _ => "here".to_string(),
            }),
            d.position.span.range(),
        )];
        for l in d
            .labels
            .iter()
            .filter(|l| l.position.file == d.position.file)
        {
            labels.push(miette::LabeledSpan::new_with_span(
                Some(l.message.clone()),
                l.position.span.range(),
            ));
        }
        let mut help = d.help.clone();
        for l in d
            .labels
            .iter()
            .filter(|l| l.position.file != d.position.file)
        {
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
        let rendered = Rendered {
            message: d.message.clone(),
            code: d.rule.to_string(),
            severity: match d.severity {
                Severity::Error => miette::Severity::Error,
                Severity::Warning => miette::Severity::Warning,
                Severity::Info => miette::Severity::Advice,
            },
            help,
            source: miette::NamedSource::new(d.position.file.display().to_string(), text),
            labels,
        };
        let _ = handler.render_report(&mut out, &rendered);
        out.push('\n');
    }
    out.push_str(&summary_line(&summary(reports)));
    out
}
