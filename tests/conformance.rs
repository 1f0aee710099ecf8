//! The reader against usd-core: every layer of `../shared/conformance/layers` must give
//! the answers usd-core 26.11 recorded in `expected.jsonl` (see that folder's README).

use std::path::{Path, PathBuf};

use luxlint::dump::LAYER_FIELDS;
use serde_json::Value;

fn conformance_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/conformance");
    dir.join("expected.jsonl").is_file().then_some(dir)
}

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

/// Rewrites absolute resolved asset paths as paths under `layers/`, as the records hold them.
fn relativize_assets(value: &mut Value, root: &Path) {
    match value {
        Value::Object(map) => {
            if let (Some(_), Some(Value::String(resolved))) =
                (map.get("assetPath"), map.get("resolved"))
            {
                let root = std::fs::canonicalize(root).unwrap_or(root.to_path_buf());
                let rel = Path::new(resolved)
                    .strip_prefix(&root)
                    .map(|p| p.to_string_lossy().replace('\\', "/"))
                    .unwrap_or_else(|_| "<outside layers dir>".to_string());
                map.insert("resolved".into(), Value::String(rel));
            }
            for v in map.values_mut() {
                relativize_assets(v, root);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|v| relativize_assets(v, root)),
        _ => {}
    }
}

/// Compares two world transforms to 1e-9 relative (to the matrix's largest entry).
fn transforms_agree(expected: &Value, actual: &Value) -> bool {
    match (expected.as_array(), actual.as_array()) {
        (Some(e), Some(a)) if e.len() == a.len() => {
            let scale = e
                .iter()
                .filter_map(Value::as_f64)
                .fold(1.0f64, |m, v| m.max(v.abs()));
            e.iter()
                .zip(a)
                .all(|(x, y)| match (x.as_f64(), y.as_f64()) {
                    (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * scale,
                    _ => x == y,
                })
        }
        _ => expected == actual,
    }
}

fn stage_differences(expected: &Value, actual: &Value) -> Vec<String> {
    let mut out = differences(expected, actual, &["opens", "prims"]);
    let (e, a) = (&expected["lights"], &actual["lights"]);
    let (Some(e), Some(a)) = (e.as_array(), a.as_array()) else {
        if e != a {
            out.push(format!("lights: expected {e} got {a}"));
        }
        return out;
    };
    if e.len() != a.len() {
        out.push(format!("lights: expected {} got {}", e.len(), a.len()));
        return out;
    }
    for (el, al) in e.iter().zip(a) {
        let fields = differences(el, al, &["path", "typeName", "attributes"]);
        out.extend(
            fields
                .into_iter()
                .map(|d| format!("light {}: {d}", el["path"])),
        );
        if !transforms_agree(&el["worldTransform"], &al["worldTransform"]) {
            out.push(format!(
                "light {}: worldTransform expected {} got {}",
                el["path"], el["worldTransform"], al["worldTransform"]
            ));
        }
    }
    out
}

#[test]
fn composer_agrees_with_usd_core_on_every_conformance_stage() {
    let Some(dir) = conformance_dir() else {
        eprintln!("SKIPPED: ../shared/conformance is absent; the composer is not cross-checked");
        return;
    };
    let layers = dir.join("layers");
    let expected = std::fs::read_to_string(dir.join("expected.jsonl")).expect("expected.jsonl");
    let (mut stages, mut agree) = (0, 0);
    let mut failures = Vec::new();
    for line in expected.lines() {
        let record: Value = serde_json::from_str(line).expect("a JSON line");
        if record["stage"].is_null() {
            continue;
        }
        let file = record["file"].as_str().expect("file");
        stages += 1;
        let mut actual = luxlint::dump::stage_record(&layers.join(file));
        relativize_assets(&mut actual, &layers);
        let diffs = stage_differences(&record["stage"], &actual);
        if diffs.is_empty() {
            agree += 1;
        } else {
            failures.push(format!("{file}: {}", diffs.join("; ")));
        }
    }
    eprintln!("conformance: {agree}/{stages} composed stages agree with usd-core");
    for f in &failures {
        eprintln!("  {f}");
    }
    assert!(
        failures.is_empty(),
        "{} stages disagree with usd-core",
        failures.len()
    );
}
