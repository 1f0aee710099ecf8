//! The reader against usd-core: every layer of `../shared/conformance/layers` must give
//! the answers usd-core 26.11 recorded in `expected.jsonl` (see that folder's README).

use std::path::{Path, PathBuf};

use serde_json::Value;

fn conformance_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/conformance");
    dir.join("expected.jsonl").is_file().then_some(dir)
}

const LAYER_FIELDS: &[&str] = &[
    "parses",
    "layerMetadata",
    "defaultPrim",
    "subLayers",
    "rootPrimNames",
    "prims",
    "properties",
];

/// Compares two records field by field; returns a description of each difference.
fn differences(expected: &Value, actual: &Value, fields: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for &field in fields {
        let (e, a) = (&expected[field], &actual[field]);
        if e == a {
            continue;
        }
        match (e, a) {
            (Value::Array(es), Value::Array(as_)) => {
                let first = es.iter().zip(as_.iter()).position(|(x, y)| x != y);
                match first {
                    Some(i) => out.push(format!("{field}[{i}]: expected {} got {}", es[i], as_[i])),
                    None => out.push(format!(
                        "{field}: expected {} items, got {}",
                        es.len(),
                        as_.len()
                    )),
                }
            }
            _ => out.push(format!("{field}: expected {e} got {a}")),
        }
    }
    out
}

#[test]
fn reader_agrees_with_usd_core_on_every_conformance_layer() {
    let Some(dir) = conformance_dir() else {
        eprintln!("SKIPPED: ../shared/conformance is absent; the reader is not cross-checked");
        return;
    };
    let expected = std::fs::read_to_string(dir.join("expected.jsonl")).expect("expected.jsonl");
    let (mut files, mut parse_agree, mut readable, mut full_agree) = (0, 0, 0, 0);
    let mut failures = Vec::new();
    for line in expected.lines() {
        let record: Value = serde_json::from_str(line).expect("a JSON line");
        let file = record["file"].as_str().expect("file").to_string();
        let actual = luxlint::dump::layer_record(&dir.join("layers").join(&file));
        files += 1;
        if record["parses"] == actual["parses"] {
            parse_agree += 1;
        }
        if record["parses"] == Value::Bool(true) {
            readable += 1;
        }
        let diffs = differences(&record, &actual, LAYER_FIELDS);
        if diffs.is_empty() {
            if record["parses"] == Value::Bool(true) {
                full_agree += 1;
            }
        } else {
            let why = if record["parses"] == Value::Bool(false) {
                format!(" (usd-core: {})", record["error"])
            } else {
                format!(" (ours: {})", actual["error"])
            };
            failures.push(format!("{file}: {}{why}", diffs.join("; ")));
        }
    }
    eprintln!(
        "conformance: parses agrees on {parse_agree}/{files} files; \
         {full_agree}/{readable} readable files agree on every layer field"
    );
    for f in &failures {
        eprintln!("  {f}");
    }
    assert!(
        failures.is_empty(),
        "{} files disagree with usd-core",
        failures.len()
    );
}
