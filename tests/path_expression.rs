//! Agreement with usd-core on path expression parsing and matching. The
//! expected answers come from `tools/path_expression_oracle.py`, which asks
//! usd-core; the tests skip, saying why, when python3 with pxr is absent.

#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/json_oracle.rs"]
mod json_oracle;

use std::collections::HashMap;

use luxlint::facts::path_expression::{self, ObjectFacts, PathExpression, SearchObject, Specifier};
use serde_json::Value;

/// Runs the oracle, or explains why it cannot.
fn oracle(args: &[&str]) -> Result<Vec<Value>, String> {
    json_oracle::run("path_expression_oracle.py", args)
}

fn text_field<'a>(value: &'a Value, key: &str) -> &'a str {
    value[key].as_str().unwrap_or_default()
}

#[test]
fn parse_and_canonical_text_agree_with_usd_core() {
    let rows = match oracle(&["parse", "--seed", "11", "--count", "4000"]) {
        Ok(rows) => rows,
        Err(reason) => {
            cross_check::skip("path expression parse agreement", &reason);
            return;
        }
    };
    let mut failures = Vec::new();
    let (mut parsed, mut rejected) = (0, 0);
    for row in &rows {
        let text = text_field(row, "text");
        let ours = path_expression::parse(text);
        match (row["ok"].as_bool().unwrap_or(false), &ours) {
            (true, Ok(expression)) => {
                parsed += 1;
                let canonical = text_field(row, "canonical");
                if expression.to_string() != canonical {
                    failures.push(format!(
                        "{text:?}: canonical {:?}, usd-core {canonical:?}",
                        expression.to_string()
                    ));
                }
            }
            (false, Err(error)) => {
                rejected += 1;
                let column = row["column"].as_u64().unwrap_or(0) as usize;
                let message = text_field(row, "message");
                if error.column != column || (!message.is_empty() && error.message != message) {
                    failures.push(format!(
                        "{text:?}: error at {} {:?}, usd-core at {column} {message:?}",
                        error.column, error.message
                    ));
                }
                if error.message.is_empty() {
                    failures.push(format!("{text:?}: error without a message"));
                }
            }
            (true, Err(error)) => failures.push(format!(
                "{text:?}: rejected ({error}) but usd-core parses it"
            )),
            (false, Ok(expression)) => failures.push(format!(
                "{text:?}: parsed as {expression} but usd-core rejects it"
            )),
        }
    }
    for failure in failures.iter().take(40) {
        eprintln!("{failure}");
    }
    assert!(
        parsed > 1000 && rejected > 1000,
        "too few cases: {parsed} parsed, {rejected} rejected"
    );
    assert!(
        failures.is_empty(),
        "{} of {} disagree",
        failures.len(),
        rows.len()
    );
}

/// Facts recorded from usd-core for one stage.
struct StageFacts {
    prims: HashMap<String, Value>,
}

impl StageFacts {
    fn prim(&self, path: &str) -> &Value {
        static NULL: Value = Value::Null;
        self.prims.get(path).unwrap_or(&NULL)
    }

    fn flag(&self, path: &str, key: &str) -> bool {
        self.prim(path)[key].as_bool().unwrap_or(false)
    }

    fn listed(&self, path: &str, key: &str, entry: &str) -> bool {
        self.prim(path)[key]
            .as_array()
            .is_some_and(|list| list.iter().any(|item| item.as_str() == Some(entry)))
    }
}

impl ObjectFacts for StageFacts {
    fn is_abstract(&self, prim: &str) -> bool {
        self.flag(prim, "abstract")
    }
    fn is_defined(&self, prim: &str) -> bool {
        self.flag(prim, "defined")
    }
    fn is_model(&self, prim: &str) -> bool {
        self.flag(prim, "model")
    }
    fn is_group(&self, prim: &str) -> bool {
        self.flag(prim, "group")
    }
    fn kind(&self, prim: &str) -> Option<String> {
        self.prim(prim)["kind"].as_str().map(str::to_owned)
    }
    fn specifier(&self, prim: &str) -> Specifier {
        match self.prim(prim)["specifier"].as_str() {
            Some("over") => Specifier::Over,
            Some("class") => Specifier::Class,
            _ => Specifier::Def,
        }
    }
    fn type_is_a(&self, prim: &str, type_name: &str, strict: bool) -> bool {
        let entry = if strict {
            format!("{type_name}!")
        } else {
            type_name.to_owned()
        };
        self.listed(prim, "isa", &entry)
    }
    fn has_api(&self, prim: &str, api: &str, instance: Option<&str>) -> bool {
        let entry = match instance {
            Some(instance) => format!("{api}:{instance}"),
            None => api.to_owned(),
        };
        self.listed(prim, "apis", &entry)
    }
    fn variant_selection(&self, prim: &str, set: &str) -> Option<String> {
        self.prim(prim)["variants"][set].as_str().map(str::to_owned)
    }
}

/// The collection's expression as `UsdCollectionAPI` completes it: made
/// absolute at its prim `/C`, with `%:other` resolved to the sibling
/// collection and any other reference matching nothing.
fn complete(text: &str, other: &PathExpression) -> Option<PathExpression> {
    let expression = path_expression::parse(text).ok()?.make_absolute("/C");
    Some(expression.resolve_references(None, &mut |path, name| {
        (name == "other" && (path.is_empty() || path == "/C")).then(|| other.clone())
    }))
}

#[test]
fn membership_agrees_with_usd_core_collections() {
    let stages = match oracle(&["match", "--seed", "5", "--stages", "70", "--exprs", "50"]) {
        Ok(stages) => stages,
        Err(reason) => {
            cross_check::skip("path expression match agreement", &reason);
            return;
        }
    };
    let mut failures = Vec::new();
    let mut search_failures = Vec::new();
    let mut compared = 0;
    for stage in &stages {
        let prims = stage["prims"].as_array().cloned().unwrap_or_default();
        let mut facts = StageFacts {
            prims: prims
                .iter()
                .map(|prim| (text_field(prim, "path").to_owned(), prim.clone()))
                .collect(),
        };
        facts
            .prims
            .insert("/".to_owned(), stage["pseudo_root"].clone());
        let properties: HashMap<&str, Vec<String>> = prims
            .iter()
            .map(|prim| {
                let names = prim["properties"]
                    .as_array()
                    .map(|list| {
                        list.iter()
                            .filter_map(|n| n.as_str().map(str::to_owned))
                            .collect()
                    })
                    .unwrap_or_default();
                (text_field(prim, "path"), names)
            })
            .collect();
        let all_order: Vec<&str> = prims.iter().map(|prim| text_field(prim, "path")).collect();
        let default_order: Vec<&str> = stage["default_traversal"]
            .as_array()
            .map(|list| list.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        let other = path_expression::parse(text_field(stage, "other"))
            .unwrap_or_default()
            .make_absolute("/C");
        for case in stage["cases"].as_array().into_iter().flatten() {
            if case["eval_error"].as_bool().unwrap_or(false) {
                continue;
            }
            let text = text_field(case, "expr");
            let Some(expression) = complete(text, &other) else {
                failures.push(format!("{text:?}: does not parse"));
                continue;
            };
            compared += 1;
            let matcher = match (
                expression.link(&facts),
                case["link_error"].as_bool().unwrap_or(false),
            ) {
                (Ok(matcher), false) => matcher,
                (Err(_), true) => continue,
                (Ok(_), true) => {
                    failures.push(format!("{text:?}: links, but usd-core fails to bind it"));
                    continue;
                }
                (Err(error), false) => {
                    failures.push(format!(
                        "{text:?}: link error {error}, usd-core evaluates it"
                    ));
                    continue;
                }
            };
            let order = if case["all_prims"].as_bool().unwrap_or(false) {
                &all_order
            } else {
                &default_order
            };
            let objects: Vec<SearchObject<'_>> = order
                .iter()
                .map(|path| SearchObject {
                    path,
                    property_names: properties.get(path).map(Vec::as_slice).unwrap_or_default(),
                })
                .collect();
            let with_properties = text_field(case, "rule") == "expandPrimsAndProperties";
            let mut ours = matcher.search(&objects, with_properties, &facts);
            ours.sort();
            let expected: Vec<String> = case["included"]
                .as_array()
                .map(|list| {
                    list.iter()
                        .filter_map(|p| p.as_str().map(str::to_owned))
                        .collect()
                })
                .unwrap_or_default();
            if ours != expected {
                let missing: Vec<_> = expected
                    .iter()
                    .filter(|p| !ours.contains(p))
                    .take(4)
                    .collect();
                let extra: Vec<_> = ours
                    .iter()
                    .filter(|p| !expected.contains(p))
                    .take(4)
                    .collect();
                search_failures.push(format!(
                    "{text:?} ({}, all prims {}): missing {missing:?}, extra {extra:?}",
                    text_field(case, "rule"),
                    case["all_prims"]
                ));
            }
            let direct: Vec<&str> = case["direct"]
                .as_array()
                .map(|list| list.iter().filter_map(Value::as_str).collect())
                .unwrap_or_default();
            let mut wrong_direct = Vec::new();
            for prim in &prims {
                let path = text_field(prim, "path");
                let mut samples = vec![path.to_owned()];
                if let Some(names) = properties.get(path) {
                    samples.extend(names.iter().take(3).map(|name| format!("{path}.{name}")));
                }
                for sample in samples {
                    let expected = direct.contains(&sample.as_str());
                    if matcher.matches(&sample, &facts) != expected {
                        wrong_direct.push(format!("{sample} is {expected}"));
                    }
                }
            }
            if !wrong_direct.is_empty() {
                failures.push(format!(
                    "{text:?}: IsPathIncluded differs for {} paths: {:?}",
                    wrong_direct.len(),
                    &wrong_direct[..wrong_direct.len().min(3)]
                ));
            }
        }
    }
    for failure in failures.iter().chain(&search_failures).take(40) {
        eprintln!("{failure}");
    }
    assert!(compared > 2000, "only {compared} cases compared");
    assert!(
        failures.is_empty(),
        "{} disagreements over {compared} cases",
        failures.len()
    );
    assert!(
        search_failures.is_empty(),
        "ComputeIncludedPaths differs in {} of {compared} cases",
        search_failures.len()
    );
}
