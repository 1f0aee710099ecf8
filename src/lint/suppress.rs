//! Suppressions: `# luxlint: ignore[rule]` comments on or above a line or prim,
//! `# luxlint: ignore-file[rule]`, and, because USD tools drop comments when they re-save a
//! layer, `customData = { dictionary luxlint = { string[] ignore = [...] } }` on a prim.

use crate::compose::{LayerId, Stage};
use crate::source::Span;
use crate::value::Value;

/// One suppression and whether it silenced anything.
#[derive(Clone, Debug)]
pub struct Suppression {
    pub layer: LayerId,
    pub span: Span,
    /// Empty: every rule.
    pub rules: Vec<String>,
    pub scope: Scope,
    pub used: bool,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Scope {
    /// Lines (1-based, inclusive) of one layer; for a comment above a prim, the prim's lines.
    Lines(u32, u32),
    File,
    /// A composed prim (from customData).
    Prim(String),
}

impl Suppression {
    pub fn covers(&self, rule: &str) -> bool {
        self.rules.is_empty() || self.rules.iter().any(|r| r == rule)
    }
}

/// Parses `luxlint: ignore[a, b]` / `ignore-file[...]` after a `#`.
fn parse_comment(comment: &str) -> Option<(bool, Vec<String>)> {
    let rest = comment.trim_start().strip_prefix("luxlint:")?.trim_start();
    let (file_wide, rest) = match rest.strip_prefix("ignore-file") {
        Some(r) => (true, r),
        None => (false, rest.strip_prefix("ignore")?),
    };
    let rest = rest.trim_start();
    if rest.is_empty() {
        return Some((file_wide, Vec::new()));
    }
    let inner = rest.strip_prefix('[')?.split(']').next()?;
    let rules = inner
        .split(',')
        .map(|r| r.trim().to_string())
        .filter(|r| !r.is_empty())
        .collect();
    Some((file_wide, rules))
}

/// The byte offset of a `#` that starts a comment on this line (not inside a string).
fn comment_start(line: &str) -> Option<usize> {
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) => {
                if escaped {
                    escaped = false;
                } else if c == '\\' {
                    escaped = true;
                } else if c == q {
                    quote = None;
                }
            }
            None => match c {
                '"' | '\'' => quote = Some(c),
                '#' => return Some(i),
                _ => {}
            },
        }
    }
    None
}

/// Finds every suppression in the layers a stage uses.
pub fn collect(stage: &Stage) -> Vec<Suppression> {
    let mut out = Vec::new();
    let mut layers: Vec<LayerId> = stage
        .prims
        .iter()
        .flat_map(|p| p.opinions.iter().map(|o| o.layer))
        .collect();
    layers.push(stage.root_layer);
    layers.sort();
    layers.dedup();
    for layer in layers {
        let loaded = stage.layers.get(layer);
        let mut offset = 0usize;
        for (number, line) in loaded.text.split_inclusive('\n').enumerate() {
            let line_no = number as u32 + 1;
            if number > 0
                && let Some(hash) = comment_start(line)
                && let Some((file_wide, rules)) = parse_comment(&line[hash + 1..])
            {
                let alone = line[..hash].trim().is_empty();
                let scope = if file_wide {
                    Scope::File
                } else if alone {
                    Scope::Lines(
                        line_no + 1,
                        statement_end(&loaded.layer, loaded, line_no + 1),
                    )
                } else {
                    Scope::Lines(line_no, line_no)
                };
                out.push(Suppression {
                    layer,
                    span: Span::new(offset + hash, offset + line.trim_end().len()),
                    rules,
                    scope,
                    used: false,
                });
            }
            offset += line.len();
        }
    }
    for prim in &stage.prims {
        for opinion in &prim.opinions {
            let Some(Value::Dictionary(data)) = opinion.spec.fields.value("customData") else {
                continue;
            };
            let Some((_, Value::Dictionary(luxlint))) = data.iter().find(|(k, _)| k == "luxlint")
            else {
                continue;
            };
            let Some((_, Value::Array(ignore))) = luxlint.iter().find(|(k, _)| k == "ignore")
            else {
                continue;
            };
            let span = opinion
                .spec
                .fields
                .get("customData")
                .map_or(opinion.spec.name_span, |f| f.span);
            out.push(Suppression {
                layer: opinion.layer,
                span,
                rules: ignore
                    .iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect(),
                scope: Scope::Prim(prim.path.clone()),
                used: false,
            });
        }
    }
    out
}

/// A comment alone above a prim covers the whole prim; above anything else, one line.
fn statement_end(
    layer: &crate::usda::model::Layer,
    loaded: &crate::compose::LoadedLayer,
    line: u32,
) -> u32 {
    fn find(
        prims: &[crate::usda::model::PrimSpec],
        loaded: &crate::compose::LoadedLayer,
        line: u32,
    ) -> Option<u32> {
        for prim in prims {
            let start = loaded
                .line_index()
                .line_col(&loaded.text, prim.span.start)
                .line;
            let end = loaded
                .line_index()
                .line_col(&loaded.text, prim.span.end)
                .line;
            if start == line {
                return Some(end);
            }
            if start < line && line <= end {
                return find(&prim.children, loaded, line);
            }
        }
        None
    }
    find(&layer.root_prims, loaded, line).unwrap_or(line)
}
