//! Runs a `tools/` oracle script that prints one JSON value per line.

use std::ffi::OsStr;
use std::process::Command;

use serde_json::Value;

/// The lines `tools/<script>` prints for `args`, or why it cannot run (python3 or
/// usd-core missing). Any other failure of the script fails the test.
pub fn run(script: &str, args: &[impl AsRef<OsStr>]) -> Result<Vec<Value>, String> {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tools")
        .join(script);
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
