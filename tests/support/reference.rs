//! Runs `tools/emission_reference.py` (python3 + mpmath) and parses its answers.
//! Shared by tests/emission_numerics.rs and benches/emission_methods.rs, which
//! each use only part of it.
#![allow(dead_code)]

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::{Value, json};

/// The script, relative to the crate root.
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/emission_reference.py");

/// A number as the script reads it (Rust's `{:?}` round-trips and prints
/// `inf`, `-inf` and `NaN`, which Python's `float()` accepts).
pub fn number(value: f64) -> Value {
    Value::String(format!("{value:?}"))
}

/// A glam matrix as the script reads it: 16 numbers, column-major.
pub fn matrix(world: glam::DMat4) -> Value {
    Value::Array(world.to_cols_array().iter().map(|v| number(*v)).collect())
}

/// An answer's decimal string as the nearest f64 (±inf beyond f64's range).
pub fn parse(value: &Value) -> f64 {
    value
        .as_str()
        .and_then(|text| text.parse::<f64>().ok())
        .unwrap_or(f64::NAN)
}

/// Why the reference cannot run here, or `None` when python3 with mpmath is present.
pub fn unavailable() -> Option<String> {
    match Command::new("python3")
        .args(["-c", "import mpmath"])
        .output()
    {
        Err(error) => Some(format!("python3 cannot be started: {error}")),
        Ok(output) if !output.status.success() => Some(format!(
            "python3 has no mpmath: {}",
            String::from_utf8_lossy(&output.stderr)
                .lines()
                .last()
                .unwrap_or("import failed")
        )),
        Ok(_) => None,
    }
}

/// Sends `requests` to the script and returns one answer per request.
/// Panics when the script fails: by then python3 and mpmath are known to exist.
pub fn answers(requests: Vec<Value>) -> Vec<Value> {
    let count = requests.len();
    let mut child = Command::new("python3")
        .arg(SCRIPT)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 starts");
    let body = json!({ "requests": requests }).to_string();
    child
        .stdin
        .take()
        .expect("stdin is piped")
        .write_all(body.as_bytes())
        .expect("request written");
    let output = child.wait_with_output().expect("reference finishes");
    assert!(
        output.status.success(),
        "emission_reference.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let parsed: Value = serde_json::from_slice(&output.stdout).expect("reference prints JSON");
    let answers = parsed["answers"].as_array().cloned().unwrap_or_default();
    assert_eq!(answers.len(), count, "one answer per request");
    answers
}
