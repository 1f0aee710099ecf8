//! The benchmark layer generator writes layers usd-core accepts: a small run of
//! `tools/gen_bench_layers.py --check` must open every layer with usd-core and find
//! every light it wrote, and the same seed must give the same bytes.

use std::path::{Path, PathBuf};
use std::process::Command;

/// usd-core's availability, or why it is missing.
fn usd_core() -> Result<(), String> {
    let probe = Command::new("python3")
        .args(["-c", "import pxr"])
        .output()
        .map_err(|error| format!("python3 cannot run: {error}"))?;
    if probe.status.success() {
        Ok(())
    } else {
        Err("usd-core (python3 -c 'import pxr') is not installed".to_owned())
    }
}

fn generate(outdir: &Path, check: bool) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/gen_bench_layers.py");
    let mut command = Command::new("python3");
    command.arg(&script).arg(outdir).args(["--mb", "0.5"]);
    if check {
        command.arg("--check");
    }
    let output = command.output().expect("python3 runs");
    assert!(
        output.status.success(),
        "gen_bench_layers.py failed:\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luxlint-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn generated_layers_open_in_usd_core_and_are_deterministic() {
    if let Err(reason) = usd_core() {
        eprintln!("skipping generated_layers_open_in_usd_core_and_are_deterministic: {reason}");
        return;
    }
    let (first, second) = (scratch("bench-a"), scratch("bench-b"));
    let report = generate(&first, true);
    for name in ["light-heavy.usda", "geometry-heavy.usda", "light-1mb.usda"] {
        assert!(
            report.contains(&format!("{name}: ok")),
            "{name} not checked:\n{report}"
        );
    }
    generate(&second, false);
    for name in ["light-heavy.usda", "geometry-heavy.usda", "light-1mb.usda"] {
        let a = std::fs::read(first.join(name)).expect("first run wrote it");
        let b = std::fs::read(second.join(name)).expect("second run wrote it");
        assert!(a == b, "{name} differs between two runs with the same seed");
    }
    let _ = std::fs::remove_dir_all(&first);
    let _ = std::fs::remove_dir_all(&second);
}
