//! attribute-type-mismatch and light-encapsulation against usd-core on random scenes that
//! nobody wrote by hand: `tools/compose_fuzz.py` writes seeded multi-layer scenes (classes,
//! variants, instances under `over` ancestors, references, broken arcs), and every layer of
//! each (root, sublayers, assets) is checked as a root layer of its own. usd-core runs its
//! `usdValidation:AttributeTypeMismatch` and `usdLuxValidators:EncapsulationRulesValidator`
//! on the same stages (`tools/validate_usdcore.py`, a CPU-time limit per stage: some random
//! scenes take usd-core minutes); the (rule, prim, property) triples must be equal.
//!
//! The corpus and conformance layers are cross-checked by `usd_core_type_mismatch.rs` and
//! `usd_core_encapsulation.rs`; random scenes found what those did not (instance proxies
//! under an undefined instance, which usd-core's walk never visits).
//!
//! Knobs: `RULE_FUZZ_FIRST` (first seed, 0) and `RULE_FUZZ_COUNT` (seeds, 30).

#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/env_number.rs"]
mod env_number;
#[path = "support/finding_prims.rs"]
mod finding_prims;
#[path = "support/json_oracle.rs"]
mod json_oracle;

use env_number::env_number;

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use luxlint::check::{FileStatus, Options, check_file, discover};
use luxlint::lint::Config;
use serde_json::Value;

const GENERATOR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/compose_fuzz.py");
const TYPE_MISMATCH: &str = "attribute-type-mismatch";
const ENCAPSULATION: &str = "light-encapsulation";
/// CPU seconds usd-core gets per stage.
const USD_CORE_SECONDS: &str = "20";

type Triples = BTreeSet<(&'static str, String, String)>;

/// usd-core's triples for one validator record; None when it did not open the stage.
fn usd_core_triples(record: &Value) -> Option<Triples> {
    if record["opens"] != Value::Bool(true) {
        return None;
    }
    let mut triples = Triples::new();
    for error in record["errors"].as_array().into_iter().flatten() {
        let path = error["path"].as_str().unwrap_or_default();
        match error["validator"].as_str() {
            Some("usdValidation:AttributeTypeMismatch") => {
                let (prim, property) = path.rsplit_once('.').unwrap_or((path, ""));
                triples.insert((TYPE_MISMATCH, prim.to_string(), property.to_string()));
            }
            Some("usdLuxValidators:EncapsulationRulesValidator") => {
                triples.insert((ENCAPSULATION, path.to_string(), String::new()));
            }
            other => panic!("unexpected validator {other:?}"),
        }
    }
    Some(triples)
}

/// Our triples: a type mismatch lists every prim its shared spec affects in `data.prims`.
fn luxlint_triples(file: &Path) -> Result<Triples, String> {
    let options = Options {
        config: Config {
            select: vec![TYPE_MISMATCH.to_string(), ENCAPSULATION.to_string()],
            ..Config::default()
        },
        ..Options::default()
    };
    let report = check_file(file, &options);
    if report.status != FileStatus::Ok {
        return Err(format!(
            "usd-core opens it, luxlint reads {:?}",
            report.status
        ));
    }
    let mut triples = Triples::new();
    for d in &report.diagnostics {
        let prim = d.prim.as_deref().unwrap_or_default().to_string();
        if d.rule == ENCAPSULATION {
            triples.insert((ENCAPSULATION, prim, String::new()));
        } else if d.rule == TYPE_MISMATCH {
            let property = d.property.as_deref().unwrap_or_default().to_string();
            for prim in finding_prims::prims_of(d) {
                triples.insert((TYPE_MISMATCH, prim, property.clone()));
            }
        }
    }
    Ok(triples)
}

#[test]
fn rules_agree_with_usd_core_validators_on_random_scenes() {
    let first = env_number("RULE_FUZZ_FIRST", 0);
    let count = env_number("RULE_FUZZ_COUNT", 30);
    let oracle = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/conformance/oracle.py");
    if !oracle.is_file() {
        eprintln!(
            "SKIPPED: {} is absent; the scene generator needs it",
            oracle.display()
        );
        return;
    }
    let out = std::env::temp_dir().join(format!("luxlint-rule-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let generated = Command::new("python3")
        .arg(GENERATOR)
        .arg("--out")
        .arg(&out)
        .args(["--first", &first.to_string(), "--count", &count.to_string()])
        .output()
        .expect("python3 runs");
    if generated.status.code() == Some(3) {
        let why = String::from_utf8_lossy(&generated.stderr);
        cross_check::skip("the rules on random scenes", why.trim());
        return;
    }
    assert!(generated.status.success(), "compose_fuzz.py failed");
    let files = discover(std::slice::from_ref(&out));
    let mut args: Vec<std::ffi::OsString> = ["--timeout", USD_CORE_SECONDS, "--validators"]
        .iter()
        .map(Into::into)
        .collect();
    args.push(
        "usdValidation:AttributeTypeMismatch,usdLuxValidators:EncapsulationRulesValidator".into(),
    );
    args.extend(files.iter().map(Into::into));
    let records = match json_oracle::run("validate_usdcore.py", &args) {
        Ok(records) => records,
        Err(why) => {
            cross_check::skip("the rules against usd-core on random scenes", &why);
            return;
        }
    };
    assert_eq!(records.len(), files.len(), "one record per layer");

    let (mut compared, mut timed_out) = (0, 0);
    let mut agreed = [0usize; 2];
    let mut differences = Vec::new();
    for (file, record) in files.iter().zip(&records) {
        if record["error"] == "timeout" {
            timed_out += 1;
            continue;
        }
        let Some(theirs) = usd_core_triples(record) else {
            continue;
        };
        compared += 1;
        let shown = file
            .strip_prefix(&out)
            .unwrap_or(file)
            .display()
            .to_string();
        let ours = match luxlint_triples(file) {
            Ok(ours) => ours,
            Err(why) => {
                differences.push(format!("{shown}: {why}"));
                continue;
            }
        };
        for (rule, _, _) in theirs.intersection(&ours) {
            agreed[usize::from(*rule == ENCAPSULATION)] += 1;
        }
        for (rule, prim, property) in theirs.difference(&ours) {
            differences.push(format!(
                "{shown}: usd-core only: {rule} <{prim}> {property}"
            ));
        }
        for (rule, prim, property) in ours.difference(&theirs) {
            differences.push(format!("{shown}: luxlint only: {rule} <{prim}> {property}"));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    eprintln!(
        "seeds {first}..{}: {compared} stages compared ({timed_out} beyond usd-core's time \
         limit), {} type mismatches and {} encapsulation errors both report, {} differences",
        first + count,
        agreed[0],
        agreed[1],
        differences.len()
    );
    assert!(compared > 0, "usd-core opened none of the generated stages");
    assert!(
        agreed.iter().all(|&n| n > 0),
        "one rule met no finding on these seeds: the cross-check checks nothing for it \
         (type mismatches, encapsulation errors): {agreed:?}"
    );
    assert!(
        differences.is_empty(),
        "the rules differ from usd-core's validators:\n  {}",
        differences.join("\n  ")
    );
}
