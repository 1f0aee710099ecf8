//! Differential fuzzing against usd-core: `tools/fuzz_reader.py` writes seeded mutations of
//! the conformance layers and of generated layers, with usd-core's verdict on each; the
//! reader must agree on whether every case parses, and on the layer facts (the fields of
//! `shared/conformance/README.md`) of the ones that do.
//!
//! `FUZZ_CASES` (default 3000) and `FUZZ_SEED` (default 1) choose the cases; a long
//! campaign is `FUZZ_CASES=100000 FUZZ_SEED=7 cargo test --test reader_fuzz`.
//! `FUZZ_KEEP=1` keeps the case directory. Needs python3 with usd-core (`pxr`) and
//! `../shared/conformance/oracle.py`; skips with a printed reason otherwise.

#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/env_number.rs"]
mod env_number;
use env_number::env_number;

use std::path::{Path, PathBuf};
use std::process::Command;

use luxlint::dump::LAYER_FIELDS;
use serde_json::Value;

/// The first difference in each layer field, described.
fn differences(expected: &Value, actual: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for &field in LAYER_FIELDS {
        let (e, a) = (&expected[field], &actual[field]);
        if e == a {
            continue;
        }
        match (e, a) {
            (Value::Array(es), Value::Array(as_)) => {
                match es.iter().zip(as_).position(|(x, y)| x != y) {
                    Some(i) => {
                        out.push(format!("{field}[{i}]: usd-core {} ours {}", es[i], as_[i]))
                    }
                    None => out.push(format!(
                        "{field}: usd-core {} items, ours {}",
                        es.len(),
                        as_.len()
                    )),
                }
            }
            _ => out.push(format!("{field}: usd-core {e} ours {a}")),
        }
    }
    out
}

#[test]
fn reader_agrees_with_usd_core_on_mutated_layers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let oracle = root.join("../shared/conformance/oracle.py");
    if !oracle.is_file() {
        eprintln!(
            "SKIPPED: {} is absent; the reader is not fuzzed",
            oracle.display()
        );
        return;
    }
    if let Some(reason) = cross_check::python_cannot("import pxr.Sdf") {
        cross_check::skip("the reader fuzzed against usd-core", &reason);
        return;
    }
    let (count, seed) = (env_number("FUZZ_CASES", 3000), env_number("FUZZ_SEED", 1));
    let out: PathBuf =
        std::env::temp_dir().join(format!("luxlint-fuzz-{seed}-{}", std::process::id()));
    let status = Command::new("python3")
        .arg(root.join("tools/fuzz_reader.py"))
        .args(["--seed", &seed.to_string(), "--count", &count.to_string()])
        .arg("--out")
        .arg(&out)
        .arg("--oracle")
        .arg(&oracle)
        .status()
        .expect("run tools/fuzz_reader.py");
    assert!(status.success(), "tools/fuzz_reader.py failed: {status}");

    let verdicts = std::fs::read_to_string(out.join("verdicts.jsonl")).expect("verdicts.jsonl");
    let (mut cases, mut parsed, mut no_verdict) = (0, 0, Vec::new());
    let mut disagreements = Vec::new();
    for line in verdicts.lines() {
        let verdict: Value = serde_json::from_str(line).expect("a JSON verdict");
        let file = verdict["file"].as_str().expect("file").to_string();
        if let Some(failure) = verdict["oracle"].as_str() {
            no_verdict.push(format!("{file} (usd-core {failure})"));
            continue;
        }
        cases += 1;
        let ours = luxlint::dump::layer_record(&out.join("cases").join(&file));
        if verdict["parses"] == Value::Bool(true) {
            parsed += 1;
        }
        let diffs = differences(&verdict, &ours);
        if !diffs.is_empty() {
            disagreements.push(format!(
                "{file} [{} {}]: {}\n    usd-core: {}\n    ours: {}",
                verdict["base"],
                verdict["mutations"],
                diffs.join("; "),
                verdict["error"],
                ours["error"]
            ));
        }
    }
    eprintln!(
        "reader fuzz (seed {seed}): {cases} cases, {parsed} parse in usd-core, {} disagree; \
         {} without a usd-core verdict",
        disagreements.len(),
        no_verdict.len()
    );
    for d in disagreements.iter().take(40) {
        eprintln!("  {d}");
    }
    for n in &no_verdict {
        eprintln!("  no verdict: {n}");
    }
    assert_eq!(
        cases + no_verdict.len(),
        count as usize,
        "a verdict per case"
    );
    let keep = std::env::var_os("FUZZ_KEEP").is_some() || !disagreements.is_empty();
    if keep {
        eprintln!("cases kept in {}", out.display());
    } else {
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        disagreements.is_empty(),
        "{} of {cases} cases disagree with usd-core",
        disagreements.len()
    );
}
