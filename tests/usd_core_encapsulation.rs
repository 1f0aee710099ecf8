//! light-encapsulation against usd-core: for every layer of `corpus/`,
//! `tests/encapsulation/` (edge cases of UsdShade connectability),
//! `../shared/conformance/layers` and the 1 MB benchmark layers `tools/gen_bench_layers.py`
//! writes (lights under shaders among thousands of others), the prims usd-core 26.11's
//! `usdLuxValidators:EncapsulationRulesValidator` reports (via
//! `tools/lux_encapsulation_oracle.py`) must be exactly the prims luxlint's
//! light-encapsulation diagnostics name.

#[path = "support/beyond_usd_core.rs"]
mod beyond_usd_core;
#[path = "support/cross_check.rs"]
mod cross_check;

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use luxlint::check::{FileStatus, Options, check_file, discover};

const ORACLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tools/lux_encapsulation_oracle.py"
);

/// usd-core's reported prims per file; files it cannot open are left out.
fn oracle(files: &[PathBuf]) -> BTreeMap<PathBuf, BTreeSet<String>> {
    let mut child = Command::new("python3")
        .arg(ORACLE)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("python3 starts");
    let input: String = files.iter().map(|f| format!("{}\n", f.display())).collect();
    child
        .stdin
        .take()
        .expect("stdin is piped")
        .write_all(input.as_bytes())
        .expect("paths written");
    let output = child.wait_with_output().expect("oracle finishes");
    assert!(output.status.success(), "the oracle failed");
    let mut answers = BTreeMap::new();
    for line in String::from_utf8_lossy(&output.stdout).lines() {
        let record: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
        let Some(prims) = record["prims"].as_array() else {
            continue;
        };
        let file = PathBuf::from(record["file"].as_str().expect("file"));
        let prims = prims
            .iter()
            .filter_map(|p| p.as_str().map(str::to_string))
            .collect();
        answers.insert(file, prims);
    }
    answers
}

#[test]
fn light_encapsulation_reports_the_prims_usd_core_reports() {
    let probe = "from pxr import UsdValidation\n\
                 names = [m.name for m in UsdValidation.ValidationRegistry().GetAllValidatorMetadata()]\n\
                 assert 'usdLuxValidators:EncapsulationRulesValidator' in names, 'validator missing'";
    if let Some(reason) = cross_check::python_cannot(probe) {
        cross_check::skip("light-encapsulation against usd-core", &reason);
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut dirs = vec![root.join("corpus"), root.join("tests/encapsulation")];
    let conformance = root.join("../shared/conformance/layers");
    if conformance.is_dir() {
        dirs.push(conformance);
    } else {
        eprintln!("SKIPPED part: ../shared/conformance/layers is absent; only corpus/ is checked");
    }
    let generated = std::env::temp_dir().join(format!(
        "luxlint-encapsulation-bench-{}",
        std::process::id()
    ));
    let generator = root.join("tools/gen_bench_layers.py");
    let status = Command::new("python3")
        .arg(&generator)
        .arg(&generated)
        .args(["--mb", "1"])
        .stdout(Stdio::null())
        .status();
    match status {
        Ok(s) if s.success() => dirs.push(generated.clone()),
        other => eprintln!("SKIPPED part: gen_bench_layers.py did not run ({other:?})"),
    }
    let files = beyond_usd_core::composable_by_usd_core(discover(&dirs));
    let expected = oracle(&files);
    assert!(
        expected.len() >= 10,
        "usd-core answered for only {} files",
        expected.len()
    );
    let mut differences = Vec::new();
    let mut reported = 0;
    for (file, usd_core) in &expected {
        let report = check_file(file, &Options::default());
        if report.status != FileStatus::Ok {
            differences.push(format!(
                "{}: usd-core opens it, luxlint reads it as {:?}",
                file.display(),
                report.status
            ));
            continue;
        }
        let ours: BTreeSet<String> = report
            .diagnostics
            .iter()
            .filter(|d| d.rule == "light-encapsulation")
            .filter_map(|d| d.prim.as_deref().map(str::to_string))
            .collect();
        reported += usd_core.len();
        for prim in usd_core.difference(&ours) {
            differences.push(format!(
                "{}: usd-core reports {prim}, luxlint does not",
                file.display()
            ));
        }
        for prim in ours.difference(usd_core) {
            differences.push(format!(
                "{}: luxlint reports {prim}, usd-core does not",
                file.display()
            ));
        }
    }
    eprintln!(
        "{} files compared, {reported} prims reported by usd-core",
        expected.len()
    );
    let _ = std::fs::remove_dir_all(&generated);
    for difference in &differences {
        eprintln!("{difference}");
    }
    assert!(differences.is_empty(), "{} differences", differences.len());
    assert!(reported > 0, "the comparison exercised no violation");
}
