//! Collection membership against usd-core: for every light and light filter of every
//! layer in `corpus/` and `../shared/conformance/layers`, and of a seeded stress set of
//! random stages, `luxlint dump`'s `collections` must equal what
//! `Usd.CollectionAPI.ComputeIncludedPaths` returns (`tools/collections_oracle.py`).
//! Skips, saying why, when python3 with pxr or the shared folder is absent.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// Runs the oracle, or explains why it cannot.
fn oracle(args: &[String]) -> Result<Vec<Value>, String> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/collections_oracle.py");
    let output = Command::new("python3")
        .arg(script)
        .args(args)
        .output()
        .map_err(|error| format!("python3 is not runnable: {error}"))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        if stderr.contains("No module named 'pxr'") {
            return Err("usd-core (pxr) is not installed".to_owned());
        }
        panic!("oracle failed: {stderr}");
    }
    Ok(String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(|line| serde_json::from_str(line).expect("oracle prints JSON lines"))
        .collect())
}

/// path -> collection name -> included paths, for one list of a stage record.
type Members = BTreeMap<String, Value>;

fn members(list: &Value) -> Members {
    list.as_array()
        .into_iter()
        .flatten()
        .map(|entry| {
            (
                entry["path"].as_str().unwrap_or_default().to_owned(),
                entry["collections"].clone(),
            )
        })
        .collect()
}

/// Compares luxlint's dump of `file` with the oracle's record; returns differences.
fn compare(file: &Path, expected: &Value) -> Vec<String> {
    let actual = luxlint::dump::stage_record(file);
    let mut out = Vec::new();
    for list in ["lights", "lightFilters"] {
        let (want, got) = (members(&expected[list]), members(&actual[list]));
        if want.keys().ne(got.keys()) {
            out.push(format!(
                "{}: {list} are {:?}, usd-core has {:?}",
                file.display(),
                got.keys().collect::<Vec<_>>(),
                want.keys().collect::<Vec<_>>()
            ));
            continue;
        }
        for (path, collections) in &want {
            let ours = &got[path];
            let names = collections.as_object().into_iter().flatten();
            for (name, paths) in names {
                if &ours[name] != paths {
                    out.push(format!(
                        "{}: {path}.collection:{name} is {}, usd-core has {paths}",
                        file.display(),
                        ours[name]
                    ));
                }
            }
            let count = |v: &Value| v.as_object().map_or(0, |m| m.len());
            if count(ours) != count(collections) {
                out.push(format!(
                    "{}: {path} has collections {ours}, usd-core has {collections}",
                    file.display()
                ));
            }
        }
    }
    out
}

fn layer_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            layer_files(&path, out);
        } else if path
            .extension()
            .is_some_and(|ext| ext == "usda" || ext == "usd")
        {
            out.push(path);
        }
    }
}

fn check_records(records: &[Value]) -> (usize, usize, Vec<String>) {
    let (mut stages, mut collections) = (0, 0);
    let mut failures = Vec::new();
    for record in records {
        if record["opens"] != Value::Bool(true) {
            continue;
        }
        stages += 1;
        for list in ["lights", "lightFilters"] {
            for entry in record[list].as_array().into_iter().flatten() {
                collections += entry["collections"].as_object().map_or(0, |m| m.len());
            }
        }
        let file = PathBuf::from(record["file"].as_str().unwrap_or_default());
        failures.extend(compare(&file, record));
    }
    (stages, collections, failures)
}

fn report(what: &str, stages: usize, collections: usize, failures: &[String]) {
    eprintln!("{what}: {collections} collections on {stages} stages compared");
    for failure in failures.iter().take(30) {
        eprintln!("  {failure}");
    }
}

#[test]
fn membership_agrees_with_usd_core_on_corpus_and_conformance_layers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    layer_files(&root.join("corpus"), &mut files);
    let shared = root.join("../shared/conformance/layers");
    if shared.is_dir() {
        layer_files(&shared, &mut files);
    } else {
        eprintln!("skipping ../shared/conformance/layers: the folder is absent");
    }
    files.sort();
    let mut args = vec!["files".to_owned()];
    args.extend(files.iter().map(|f| f.display().to_string()));
    let records = match oracle(&args) {
        Ok(records) => records,
        Err(reason) => {
            eprintln!("skipping collection agreement: {reason}");
            return;
        }
    };
    assert_eq!(records.len(), files.len(), "one oracle record per file");
    let (stages, collections, failures) = check_records(&records);
    report("layers", stages, collections, &failures);
    assert!(collections > 50, "only {collections} collections compared");
    assert!(failures.is_empty(), "{} disagreements", failures.len());
}

#[test]
fn membership_agrees_with_usd_core_on_random_stages() {
    let dir = std::env::temp_dir().join(format!("luxlint-collections-{}", std::process::id()));
    let args: Vec<String> = [
        "stress",
        "--seed",
        "7",
        "--count",
        "400",
        "--dir",
        &dir.display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let records = oracle(&args);
    let outcome = records.map(|records| check_records(&records));
    let _ = std::fs::remove_dir_all(&dir);
    let (stages, collections, failures) = match outcome {
        Ok(outcome) => outcome,
        Err(reason) => {
            eprintln!("skipping collection stress agreement: {reason}");
            return;
        }
    };
    report("stress", stages, collections, &failures);
    assert!(
        collections > 2000,
        "only {collections} collections compared"
    );
    assert!(failures.is_empty(), "{} disagreements", failures.len());
}
