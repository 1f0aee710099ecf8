//! Suppressions: `# luxlint: ignore[rule]` comments on or above a line or prim,
//! `# luxlint: ignore-file[rule]`, and, because USD tools drop comments when they re-save a
//! layer, `customData = { dictionary luxlint = { string[] ignore = [...] } }` on a prim.
//!
//! Comments are found by a scanner that knows USDA's strings (including triple-quoted
//! ones that span lines) and asset paths, so a `#` inside either is never a comment.

use crate::compose::{LayerId, LoadedLayer, Stage};
use crate::source::Span;
use crate::value::Value;

/// One suppression and which of its rules silenced something.
#[derive(Clone, Debug)]
pub struct Suppression {
    pub layer: LayerId,
    pub span: Span,
    /// Empty: every rule.
    pub rules: Vec<String>,
    pub scope: Scope,
    /// Per entry of `rules` (one entry when `rules` is empty): did it silence anything?
    pub used: Vec<bool>,
    /// A `# luxlint:` comment that is not a well-formed suppression: what is wrong.
    pub malformed: Option<String>,
}

/// What a suppression covers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Scope {
    /// Lines (1-based, inclusive) of one layer; for a comment above a prim, the prim's lines.
    Lines(u32, u32),
    File,
    /// A composed prim and its descendants (from customData).
    Prim(String),
}

impl Suppression {
    fn new(layer: LayerId, span: Span, rules: Vec<String>, scope: Scope) -> Self {
        let used = vec![false; rules.len().max(1)];
        Suppression {
            layer,
            span,
            rules,
            scope,
            used,
            malformed: None,
        }
    }

    /// Does it name `rule` (or every rule)?
    pub fn covers(&self, rule: &str) -> bool {
        self.malformed.is_none() && (self.rules.is_empty() || self.rules.iter().any(|r| r == rule))
    }

    /// Does it cover a diagnostic of `rule` at this place? Marks the rule used if so.
    pub fn silences(
        &mut self,
        rule: &str,
        layer: Option<LayerId>,
        line: Option<u32>,
        prim: Option<&str>,
    ) -> bool {
        if !self.covers(rule) {
            return false;
        }
        let hit = match &self.scope {
            Scope::File => layer == Some(self.layer),
            Scope::Lines(from, to) => {
                layer == Some(self.layer) && line.is_some_and(|l| (*from..=*to).contains(&l))
            }
            Scope::Prim(p) => prim.is_some_and(|d| {
                d == p
                    || d.strip_prefix(p.as_str())
                        .is_some_and(|r| r.starts_with('/'))
            }),
        };
        if hit {
            let slot = self.rules.iter().position(|r| r == rule).unwrap_or(0);
            self.used[slot] = true;
        }
        hit
    }

    /// The rule ids that silenced nothing (empty string: the all-rules form).
    pub fn unused(&self) -> Vec<&str> {
        if self.rules.is_empty() {
            return if self.used[0] { vec![] } else { vec![""] };
        }
        self.rules
            .iter()
            .zip(&self.used)
            .filter(|(_, used)| !**used)
            .map(|(r, _)| r.as_str())
            .collect()
    }
}

/// A parsed `luxlint:` comment.
#[derive(Debug, PartialEq, Eq)]
enum Directive {
    Ignore { file_wide: bool, rules: Vec<String> },
    Malformed(String),
}

/// What a suppression comment starts with, after `#` or `//`.
const DIRECTIVE_MARKER: &str = "luxlint:";

/// Parses the text after a comment marker; None when it is not a `luxlint:` comment.
fn parse_comment(comment: &str) -> Option<Directive> {
    let rest = comment.trim_start().strip_prefix(DIRECTIVE_MARKER)?.trim();
    let malformed = || {
        Directive::Malformed(format!(
            "`luxlint: {rest}` is not a suppression: write `ignore[rule-id, ...]` or `ignore-file[rule-id, ...]`"
        ))
    };
    let (file_wide, after) = if let Some(r) = rest.strip_prefix("ignore-file") {
        (true, r)
    } else if let Some(r) = rest.strip_prefix("ignore") {
        (false, r)
    } else {
        return Some(malformed());
    };
    let after = after.trim_start();
    // Anything after the closing bracket is free text (another comment, a reason).
    if after.is_empty() || after.starts_with('#') {
        return Some(Directive::Ignore {
            file_wide,
            rules: Vec::new(),
        });
    }
    let Some(inner) = after.strip_prefix('[').and_then(|a| a.split_once(']')) else {
        return Some(malformed());
    };
    let rules: Vec<String> = inner
        .0
        .split(',')
        .map(|r| r.trim().to_string())
        .filter(|r| !r.is_empty())
        .collect();
    if rules.is_empty() {
        return Some(malformed());
    }
    Some(Directive::Ignore { file_wide, rules })
}

/// Byte ranges of the line comments (`#` or `//`, to the end of the line) in USDA text,
/// skipping strings, triple-quoted strings, asset paths and `/* */` comments.
fn line_comments(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let line_end = |from: usize| {
        bytes[from..]
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .map_or(bytes.len(), |n| from + n)
    };
    let find = |from: usize, needle: &[u8]| {
        bytes[from..]
            .windows(needle.len())
            .position(|w| w == needle)
            .map_or(bytes.len(), |n| from + n + needle.len())
    };
    while i < bytes.len() {
        match bytes[i] {
            b'#' => {
                let end = line_end(i);
                out.push((i, end));
                i = end;
            }
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                let end = line_end(i);
                out.push((i, end));
                i = end;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => i = find(i + 2, b"*/"),
            b'@' if bytes[i..].starts_with(b"@@@") => i = find(i + 3, b"@@@"),
            b'@' => i = find(i + 1, b"@"),
            q @ (b'"' | b'\'') if bytes[i..].starts_with(&[q, q, q]) => i = find(i + 3, &[q, q, q]),
            q @ (b'"' | b'\'') => {
                let mut j = i + 1;
                while j < bytes.len() && bytes[j] != q && bytes[j] != b'\n' {
                    j += if bytes[j] == b'\\' { 2 } else { 1 };
                }
                i = j + 1;
            }
            _ => i += 1,
        }
    }
    out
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
        collect_comments(layer, stage.layers.get(layer), &mut out);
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
            let span = opinion
                .spec
                .fields
                .get("customData")
                .map_or(opinion.spec.name_span, |f| f.span);
            let scope = Scope::Prim(prim.path.to_string());
            let rules = match luxlint.iter().find(|(k, _)| k == "ignore") {
                Some((_, Value::Array(ignore))) => ignore
                    .iter()
                    .map(|v| v.as_str().map(str::to_string))
                    .collect::<Option<Vec<String>>>()
                    .filter(|r| !r.is_empty()),
                _ => None,
            };
            let mut suppression = Suppression::new(
                opinion.layer,
                span,
                rules.clone().unwrap_or_default(),
                scope,
            );
            if rules.is_none() {
                suppression.malformed = Some(
                    "customData `luxlint` must hold `string[] ignore = [\"rule-id\", ...]`"
                        .to_string(),
                );
            }
            out.push(suppression);
        }
    }
    out
}

fn collect_comments(layer: LayerId, loaded: &LoadedLayer, out: &mut Vec<Suppression>) {
    let text = &loaded.text;
    // Every directive contains the marker; a substring search is many times faster than
    // the context-aware comment scan, which most layers (and all big ones) never need.
    // memchr's search is vectorised: `str::contains` was 3% of a geometry-heavy check.
    if memchr::memmem::find(text.as_bytes(), DIRECTIVE_MARKER.as_bytes()).is_none() {
        return;
    }
    for (start, end) in line_comments(text) {
        let body = &text[start..end];
        let body = body
            .strip_prefix('#')
            .or_else(|| body.strip_prefix("//"))
            .unwrap_or(body);
        let Some(directive) = parse_comment(body) else {
            continue;
        };
        let line = loaded.line_index().line_col(text, start as u32).line;
        let line_start = text[..start].rfind('\n').map_or(0, |n| n + 1);
        let alone = text[line_start..start].trim().is_empty();
        let span = Span::new(start, start + text[start..end].trim_end().len());
        match directive {
            Directive::Malformed(why) => {
                let mut s = Suppression::new(layer, span, Vec::new(), Scope::Lines(line, line));
                s.malformed = Some(why);
                out.push(s);
            }
            Directive::Ignore { file_wide, rules } => {
                let scope = if file_wide {
                    Scope::File
                } else if alone {
                    Scope::Lines(line + 1, statement_end(loaded, line + 1))
                } else {
                    Scope::Lines(line, line)
                };
                out.push(Suppression::new(layer, span, rules, scope));
            }
        }
    }
}

/// A comment alone above a prim covers the whole prim; above anything else, one line.
fn statement_end(loaded: &LoadedLayer, line: u32) -> u32 {
    fn find(
        prims: &[crate::usda::model::PrimSpec],
        loaded: &LoadedLayer,
        line: u32,
    ) -> Option<u32> {
        let line_of = |offset| loaded.line_index().line_col(&loaded.text, offset).line;
        for prim in prims {
            let (start, end) = (line_of(prim.span.start), line_of(prim.span.end));
            if start == line {
                return Some(end);
            }
            if start < line && line <= end {
                return find(&prim.children, loaded, line);
            }
        }
        None
    }
    find(&loaded.layer.root_prims, loaded, line).unwrap_or(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ignore(file_wide: bool, rules: &[&str]) -> Option<Directive> {
        Some(Directive::Ignore {
            file_wide,
            rules: rules.iter().map(|r| r.to_string()).collect(),
        })
    }

    #[test]
    fn parses_the_comment_forms() {
        assert_eq!(
            parse_comment(" luxlint: ignore[a, b]"),
            ignore(false, &["a", "b"])
        );
        assert_eq!(
            parse_comment(" luxlint: ignore-file[a]"),
            ignore(true, &["a"])
        );
        assert_eq!(parse_comment(" luxlint: ignore"), ignore(false, &[]));
        assert_eq!(
            parse_comment(" luxlint: ignore[a]  # expect: x"),
            ignore(false, &["a"])
        );
        assert_eq!(parse_comment(" a comment about luxlint: ignore[a]"), None);
        for bad in [
            " luxlint: ignored[a]",
            " luxlint: ignore[a",
            " luxlint: ignore[]",
            " luxlint: skip",
        ] {
            assert!(
                matches!(parse_comment(bad), Some(Directive::Malformed(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn hashes_in_strings_and_asset_paths_are_not_comments() {
        let text = "#usda 1.0\n(\n doc = \"\"\"a\n# luxlint: ignore[x]\n\"\"\"\n)\n\
                    def \"A\" (references = @./a#b.usda@) { string s = \"#no\" } # yes\n// also\n";
        let comments: Vec<&str> = line_comments(text)
            .iter()
            .map(|&(s, e)| &text[s..e])
            .collect();
        assert_eq!(comments, ["#usda 1.0", "# yes", "// also"]);
    }

    #[test]
    fn unterminated_constructs_do_not_panic() {
        for text in [
            "\"abc", "'''abc", "@abc", "@@@abc", "/* abc", "\"a\\", "#", "//",
        ] {
            let _ = line_comments(text);
        }
    }
}
