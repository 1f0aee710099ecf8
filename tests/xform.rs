//! World transforms against usd-core: `tools/xform_oracle.py` builds seeded random
//! xform stacks in an in-memory usd-core stage and prints usd-core's local and world
//! matrices; we recompute them from the same op lists and values.
//!
//! Agreement: every entry that usd-core returns as inf or nan must be the same
//! non-finite value here, and over the finite entries the Frobenius norm of the
//! difference must be at most 1e-9 times the Frobenius norm of usd-core's matrix
//! (a norm-wise relative error, so a tiny entry next to a large translation is
//! judged on the matrix's scale, which is what a transform's accuracy means).

use std::path::Path;
use std::process::Command;

use glam::DMat4;
use luxlint::facts::xform::{
    LocalTransform, from_gf_rows, gf_rows, local_transform, world_transform,
};
use luxlint::value::{Precision, Value};
use serde_json::Value as Json;

const TOLERANCE: f64 = 1e-9;

/// Runs the oracle, or says why it cannot run.
fn oracle(seed: u64, count: usize) -> Result<Json, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/xform_oracle.py");
    let output = Command::new("python3")
        .arg(&script)
        .args(["--seed", &seed.to_string(), "--count", &count.to_string()])
        .output()
        .map_err(|error| format!("python3 cannot run: {error}"))?;
    if output.status.code() == Some(3) {
        return Err(String::from_utf8_lossy(&output.stderr).trim().to_owned());
    }
    assert!(
        output.status.success(),
        "xform_oracle.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).map_err(|error| format!("bad oracle output: {error}"))
}

fn number(json: &Json) -> f64 {
    let text = json.as_str().expect("floats are strings");
    text.parse().unwrap_or_else(|_| panic!("bad float {text}"))
}

fn precision(json: &Json) -> Precision {
    match json["precision"].as_str() {
        Some("half") => Precision::Half,
        Some("float") => Precision::Float,
        _ => Precision::Double,
    }
}

/// The oracle's encoding of a value, as the reader would hand it to us.
fn value(json: &Json) -> Value {
    let numbers = || {
        json["value"]
            .as_array()
            .expect("array")
            .iter()
            .map(number)
            .collect::<Vec<f64>>()
    };
    match json["type"].as_str().expect("type") {
        "blocked" => Value::Blocked,
        "real" => Value::Real(number(&json["value"]), precision(json)),
        "vector" => Value::vector(numbers(), precision(json)).expect("a vector size"),
        "matrix" => Value::matrix(numbers()).expect("a matrix size"),
        "int" => Value::Int(json["value"].as_i64().expect("int")),
        "bool" => Value::Bool(json["value"].as_bool().expect("bool")),
        "string" => Value::String(json["value"].as_str().expect("string").into()),
        "token" => Value::Token(json["value"].as_str().expect("token").into()),
        other => panic!("unknown value type {other}"),
    }
}

fn matrix(json: &Json) -> DMat4 {
    let entries: Vec<f64> = json
        .as_array()
        .expect("matrix")
        .iter()
        .map(number)
        .collect();
    let mut rows = [[0.0; 4]; 4];
    for (index, entry) in entries.iter().enumerate() {
        rows[index / 4][index % 4] = *entry;
    }
    from_gf_rows(&rows)
}

/// The norm-wise relative error described in the file docs, or why the non-finite
/// entries differ.
fn relative_error(ours: &DMat4, theirs: &DMat4) -> Result<f64, String> {
    let (ours, theirs) = (gf_rows(ours), gf_rows(theirs));
    let mut difference = 0.0;
    let mut norm = 0.0;
    for row in 0..4 {
        for col in 0..4 {
            let (a, b) = (ours[row][col], theirs[row][col]);
            if !b.is_finite() || !a.is_finite() {
                let same = (a.is_nan() && b.is_nan()) || a == b;
                if !same {
                    return Err(format!("[{row}][{col}]: ours {a}, usd-core {b}"));
                }
                continue;
            }
            difference += (a - b) * (a - b);
            norm += b * b;
        }
    }
    if norm == 0.0 {
        return Ok(difference.sqrt());
    }
    Ok((difference / norm).sqrt())
}

#[test]
fn random_stacks_match_usd_core() {
    // LUXLINT_XFORM_SEED / LUXLINT_XFORM_COUNT run other or larger samples.
    let setting = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|text| text.parse().ok())
            .unwrap_or(default)
    };
    let seed = setting("LUXLINT_XFORM_SEED", 20261);
    let count = setting("LUXLINT_XFORM_COUNT", 3000) as usize;
    let data = match oracle(seed, count) {
        Ok(data) => data,
        Err(reason) => {
            eprintln!("skipping random_stacks_match_usd_core: {reason}");
            return;
        }
    };
    let prims = data["prims"].as_array().expect("prims");
    assert!(
        prims.len() > count,
        "the oracle made only {} prims",
        prims.len()
    );

    let mut worlds: Vec<DMat4> = Vec::with_capacity(prims.len());
    let mut worst = 0.0f64;
    let mut raised = 0;
    let mut failures = Vec::new();
    for prim in prims {
        let path = prim["path"].as_str().expect("path");
        let op_order: Vec<String> = prim["op_order"]
            .as_array()
            .expect("op_order")
            .iter()
            .map(|entry| entry.as_str().expect("entry").to_owned())
            .collect();
        let values = &prim["values"];
        let value_of = |name: &str| values.get(name).map(value);
        let local = if prim["xformable"].as_bool() == Some(true) {
            local_transform(&op_order, value_of)
        } else {
            LocalTransform::IDENTITY
        };
        let parent_world = match prim["parent"].as_u64() {
            Some(parent) => worlds[parent as usize],
            None => DMat4::IDENTITY,
        };
        let world = world_transform(&local, parent_world);
        worlds.push(world);

        let usd_core_error = prim["usd_core_error"].as_str();
        raised += usize::from(usd_core_error.is_some());
        let we_expect_error = local.problems.iter().any(|problem| problem.usd_core_error);
        if we_expect_error != usd_core_error.is_some() {
            failures.push(format!(
                "{path} {op_order:?}: usd-core error {usd_core_error:?}, our problems {:?}",
                local.problems
            ));
        }
        if local.resets_xform_stack != prim["resets"].as_bool().expect("resets") {
            failures.push(format!("{path} {op_order:?}: resetXformStack differs"));
        }
        for (what, ours, theirs) in [
            ("local", local.matrix, matrix(&prim["local"])),
            ("world", world, matrix(&prim["world"])),
        ] {
            match relative_error(&ours, &theirs) {
                Ok(error) if error <= TOLERANCE => worst = worst.max(error),
                Ok(error) => failures.push(format!(
                    "{path} {op_order:?} {what}: relative error {error:e}\n ours {:?}\n usd-core {:?}",
                    gf_rows(&ours),
                    gf_rows(&theirs)
                )),
                Err(difference) => failures.push(format!(
                    "{path} {op_order:?} {what}: {difference}\n ours {:?}\n usd-core {:?}",
                    gf_rows(&ours),
                    gf_rows(&theirs)
                )),
            }
        }
    }
    assert!(raised > 100, "only {raised} stacks made usd-core raise");
    eprintln!(
        "{} prims ({raised} rejected by usd-core): worst relative error {worst:e}",
        prims.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {} prims disagree with usd-core:\n{}",
        failures.len(),
        prims.len(),
        failures[..failures.len().min(20)].join("\n")
    );
}
