//! Light emission on the composed stage against usd-core and mpmath: for every light
//! of the conformance layers, the corpus and `tests/data/light_emission/`,
//! `tools/light_emission_oracle.py` reads the inputs with usd-core (`Get` at the
//! default time and at every time sample, fallbacks, world transforms, blackbody)
//! and forms the product in mpmath. Ours: the `luxlint dump` record at the default
//! time and [`evaluations`] at every time. Skips with a reason without usd-core or
//! mpmath, and skips the conformance part without `../shared`.

#[path = "support/beyond_usd_core.rs"]
mod beyond_usd_core;
#[path = "support/cross_check.rs"]
mod cross_check;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use luxlint::compose::{LayerSet, Stage};
use luxlint::facts::light_emission::{Family, Time, evaluations};
use luxlint::schema::SchemaRegistry;
use serde_json::{Value, json};

const ORACLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tools/light_emission_oracle.py"
);

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A number from either side: JSON numbers, or strings holding decimals, inf, nan.
fn number(value: &Value) -> f64 {
    match value {
        Value::Number(n) => n.as_f64().unwrap_or(f64::NAN),
        Value::String(s) => s.parse().unwrap_or(f64::NAN),
        _ => f64::NAN,
    }
}

/// Relative agreement to 1e-12 (the f32 inputs are exact, so only the last few bits
/// of f64 arithmetic may differ), with inf and nan matching themselves.
fn agree(ours: f64, theirs: f64) -> bool {
    if ours.is_nan() || theirs.is_nan() {
        return ours.is_nan() && theirs.is_nan();
    }
    if ours.is_infinite() || theirs.is_infinite() {
        return ours == theirs;
    }
    (ours - theirs).abs() <= 1e-12 * theirs.abs().max(f64::MIN_POSITIVE)
}

fn agree_log2(ours: f64, theirs: f64) -> bool {
    if ours.is_nan() || theirs.is_nan() || ours.is_infinite() || theirs.is_infinite() {
        return agree(ours, theirs);
    }
    (ours - theirs).abs() <= 1e-12 * theirs.abs().max(1.0)
}

/// Compares one evaluation; `ours` has the dump's field names.
fn compare(ours: &Value, theirs: &Value, at: &str, failures: &mut Vec<String>) {
    if theirs.get("skip").is_some() {
        if ours.get("error").is_none() {
            failures.push(format!(
                "{at}: usd-core side skipped ({}) but we computed {ours}",
                theirs["skip"]
            ));
        }
        return;
    }
    for (field, log2) in [("rgb", false), ("log2", true)] {
        for channel in 0..3 {
            let (a, b) = (
                number(&ours[field][channel]),
                number(&theirs[field][channel]),
            );
            let ok = if log2 { agree_log2(a, b) } else { agree(a, b) };
            if !ok {
                failures.push(format!(
                    "{at}: {field}[{channel}] ours {a:e}, reference {b:e}"
                ));
            }
        }
    }
    let (a, b) = (number(&ours["sizeFactor"]), number(&theirs["sizeFactor"]));
    if !agree(a, b) {
        failures.push(format!("{at}: sizeFactor ours {a:e}, reference {b:e}"));
    }
}

fn oracle(files: &[PathBuf]) -> Result<Value, String> {
    let child = Command::new("python3")
        .arg(ORACLE)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = child.map_err(|e| format!("python3 cannot be started: {e}"))?;
    let request = json!({"files": files});
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(request.to_string().as_bytes())
        .expect("write the request");
    let output = child.wait_with_output().expect("oracle output");
    assert!(
        output.status.success(),
        "the oracle failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let answer: Value = serde_json::from_slice(&output.stdout).expect("oracle JSON");
    match answer.get("skip") {
        Some(reason) => Err(reason.to_string()),
        None => Ok(answer),
    }
}

fn layers_under(dir: &Path) -> Vec<PathBuf> {
    luxlint::check::discover(&[dir.to_path_buf()])
}

/// The conformance layers whose stage has lights, according to usd-core's records.
fn conformance_light_layers() -> Option<Vec<PathBuf>> {
    let dir = crate_dir().join("../shared/conformance");
    let expected = std::fs::read_to_string(dir.join("expected.jsonl")).ok()?;
    let mut files = Vec::new();
    for line in expected.lines() {
        let record: Value = serde_json::from_str(line).ok()?;
        let has_lights = record["stage"]["lights"]
            .as_array()
            .is_some_and(|l| !l.is_empty());
        if has_lights && let Some(file) = record["file"].as_str() {
            files.push(dir.join("layers").join(file));
        }
    }
    Some(files)
}

/// One light's evaluations: (stage time, None for the default; dump-style record).
type LightRecords = (String, Vec<(Option<f64>, Value)>);

/// Our evaluations of every light of one file, keyed like the oracle's records.
fn ours(path: &Path) -> Vec<LightRecords> {
    let mut layers = LayerSet::default();
    let Ok(root) = layers.load_closure(path) else {
        return Vec::new();
    };
    let stage = Stage::compose(&layers, root);
    let registry = SchemaRegistry::get();
    let dump = luxlint::dump::stage_record(path);
    let mut out = Vec::new();
    let mut dumped = dump["lights"].as_array().into_iter().flatten();
    for (id, prim) in stage.prims.iter().enumerate() {
        let applied = registry.applied_schemas(prim.schema_type, &prim.api_schemas);
        if !applied.iter().any(|s| s == "LightAPI") {
            continue;
        }
        let mut records = Vec::new();
        let definition = registry.definition(prim.schema_type, &prim.api_schemas);
        for evaluation in evaluations(&stage, registry, id, &definition, Family::of(&definition)) {
            let record = match (&evaluation.emission, evaluation.inputs.time) {
                // The default time is read from the dump, which is what it publishes.
                (_, Time::Default) => dumped.next().map_or(Value::Null, |l| l["emission"].clone()),
                (Ok(e), Time::At(_)) => json!({
                    "rgb": e.rgb.map(luxlint::dump::number),
                    "log2": e.log2.map(luxlint::dump::number),
                    "sizeFactor": luxlint::dump::number(e.size_factor),
                }),
                (Err(error), Time::At(_)) => json!({"error": error.to_string()}),
            };
            records.push((evaluation.inputs.time.stage_time(), record));
        }
        out.push((prim.path.to_string(), records));
    }
    out
}

#[test]
fn emission_agrees_with_usd_core_inputs_and_mpmath_products() {
    let mut files = layers_under(&crate_dir().join("tests/data/light_emission"));
    files.extend(beyond_usd_core::composable_by_usd_core(layers_under(
        &crate_dir().join("corpus"),
    )));
    match conformance_light_layers() {
        Some(conformance) => files.extend(conformance),
        None => {
            eprintln!("SKIP (part): ../shared/conformance is absent; only local layers are checked")
        }
    }
    let answer = match oracle(&files) {
        Ok(answer) => answer,
        Err(reason) => {
            cross_check::skip("emission vs usd-core", &reason);
            return;
        }
    };
    let mut failures = Vec::new();
    let (mut lights, mut evaluated) = (0, 0);
    for (file, record) in files.iter().zip(answer["files"].as_array().expect("files")) {
        let ours = ours(file);
        let theirs = record["lights"].as_array().cloned().unwrap_or_default();
        let name = file.display();
        if ours.len() != theirs.len() {
            failures.push(format!(
                "{name}: {} lights, usd-core {}",
                ours.len(),
                theirs.len()
            ));
            continue;
        }
        for ((path, evaluations), light) in ours.iter().zip(&theirs) {
            lights += 1;
            if light["path"] != path.as_str() {
                failures.push(format!("{name}: light {path}, usd-core {}", light["path"]));
                continue;
            }
            let reference = light["evaluations"].as_array().cloned().unwrap_or_default();
            let our_times: Vec<Option<f64>> = evaluations.iter().map(|(t, _)| *t).collect();
            let their_times: Vec<Option<f64>> = reference
                .iter()
                .map(|e| e["time"].as_str().map(|t| number(&json!(t))))
                .collect();
            if our_times != their_times {
                failures.push(format!(
                    "{name} {path}: times {our_times:?}, usd-core {their_times:?}"
                ));
                continue;
            }
            for ((time, ours), theirs) in evaluations.iter().zip(&reference) {
                evaluated += 1;
                let at = format!("{name} {path} at {time:?}");
                compare(ours, theirs, &at, &mut failures);
            }
        }
    }
    eprintln!(
        "light emission: {lights} lights, {evaluated} evaluations compared with usd-core + mpmath"
    );
    assert!(lights >= 20, "only {lights} lights were compared");
    assert!(
        failures.is_empty(),
        "{} differences:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
