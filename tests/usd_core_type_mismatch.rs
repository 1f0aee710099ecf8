//! attribute-type-mismatch against usd-core: on every layer of `corpus/` and of
//! `../shared/conformance/layers`, the (prim path, attribute name) pairs usd-core's
//! `usdValidation:AttributeTypeMismatch` reports (run by `tools/validate_usdcore.py`) must be
//! exactly the ones our diagnostics name (each diagnostic lists every prim its spec affects
//! in `data.prims`: instance proxies and inheriting prims share one spec).

#[path = "support/beyond_usd_core.rs"]
mod beyond_usd_core;
#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/finding_prims.rs"]
mod finding_prims;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use luxlint::check::{Options, check_file, discover};
use luxlint::lint::Config;
use serde_json::Value;

const RULE: &str = "attribute-type-mismatch";
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/validate_usdcore.py");

type Pairs = BTreeSet<(String, String)>;

/// The layer files under `dir`: what `luxlint check` finds, plus `.sdf` text layers.
fn layers(dir: &Path) -> Vec<PathBuf> {
    let mut files = discover(&[dir.to_path_buf()]);
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        for entry in std::fs::read_dir(&folder).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "sdf") {
                files.push(path);
            }
        }
    }
    files.sort();
    beyond_usd_core::composable_by_usd_core(files)
}

/// Splits `/Prim.attr` (or `/A/B{v=x}C.ns:attr`) into prim path and property name.
fn split_property_path(path: &str) -> Option<(String, String)> {
    let dot = path.rfind('.').filter(|&i| !path[i..].contains('/'))?;
    Some((path[..dot].to_string(), path[dot + 1..].to_string()))
}

/// usd-core's answers, one record per file, in `files` order.
fn usd_core_reports(files: &[PathBuf]) -> Vec<Value> {
    let output = Command::new("python3")
        .arg(SCRIPT)
        .args(files)
        .output()
        .expect("python3 runs");
    assert!(
        output.status.success(),
        "{SCRIPT} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let records: Vec<Value> = String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(|line| serde_json::from_str(line).expect("a JSON line"))
        .collect();
    assert_eq!(records.len(), files.len(), "one record per file");
    records
}

fn usd_core_pairs(record: &Value) -> Pairs {
    record["errors"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|error| split_property_path(error["path"].as_str()?))
        .collect()
}

fn our_pairs(file: &Path) -> Pairs {
    let options = Options {
        config: Config {
            select: vec![RULE.to_string()],
            ..Config::default()
        },
        ..Options::default()
    };
    let report = check_file(file, &options);
    let mut pairs = Pairs::new();
    for d in report.diagnostics.iter().filter(|d| d.rule == RULE) {
        let property = d.property.as_deref().unwrap_or_default();
        for prim in finding_prims::prims_of(d) {
            pairs.insert((prim, property.to_string()));
        }
    }
    pairs
}

/// Compares every file of `dir`; returns (files compared, pairs both report, differences).
fn compare(dir: &Path) -> (usize, usize, Vec<String>) {
    let files = layers(dir);
    let records = usd_core_reports(&files);
    let (mut compared, mut agreed, mut differences) = (0, 0, Vec::new());
    for (file, record) in files.iter().zip(&records) {
        if record["opens"] != Value::Bool(true) {
            continue;
        }
        compared += 1;
        let theirs = usd_core_pairs(record);
        let ours = our_pairs(file);
        agreed += theirs.intersection(&ours).count();
        let shown = file.strip_prefix(dir).unwrap_or(file).display().to_string();
        for (prim, property) in theirs.difference(&ours) {
            differences.push(format!("{shown}: usd-core only: <{prim}.{property}>"));
        }
        for (prim, property) in ours.difference(&theirs) {
            differences.push(format!("{shown}: luxlint only: <{prim}.{property}>"));
        }
    }
    (compared, agreed, differences)
}

#[test]
fn attribute_type_mismatch_agrees_with_usd_core() {
    if let Some(reason) = cross_check::python_cannot("from pxr import Usd, UsdValidation") {
        cross_check::skip("attribute-type-mismatch against usd-core", &reason);
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut dirs = vec![root.join("corpus")];
    let conformance = root.join("../shared/conformance/layers");
    if conformance.is_dir() {
        dirs.push(conformance);
    } else {
        eprintln!(
            "SKIPPED (part): {} is absent; only corpus/ is cross-checked",
            conformance.display()
        );
    }
    let mut all_differences = Vec::new();
    for dir in &dirs {
        let (compared, agreed, differences) = compare(dir);
        eprintln!(
            "{}: {compared} stages, {agreed} mismatched attributes both report, {} differences",
            dir.display(),
            differences.len()
        );
        assert!(
            compared > 0,
            "no stage of {} opened in usd-core",
            dir.display()
        );
        assert!(
            agreed > 0,
            "usd-core reports no mismatch in {}: the cross-check checks nothing",
            dir.display()
        );
        all_differences.extend(differences);
    }
    assert!(
        all_differences.is_empty(),
        "attribute-type-mismatch differs from usd-core:\n  {}",
        all_differences.join("\n  ")
    );
}

#[test]
fn property_paths_split_at_the_last_dot_outside_prim_names() {
    assert_eq!(
        split_property_path("/A/B.inputs:intensity"),
        Some(("/A/B".to_string(), "inputs:intensity".to_string()))
    );
    assert_eq!(
        split_property_path("/A{v=x}B.x"),
        Some(("/A{v=x}B".to_string(), "x".to_string()))
    );
    assert_eq!(split_property_path("/A/B"), None);
}
