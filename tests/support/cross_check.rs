//! A cross-check whose Python tools (usd-core, mpmath, jsonschema, pre-commit) cannot run
//! here is skipped with its reason printed, except under `.ci/run`: that script installs
//! the tools and sets `LUXLINT_REQUIRE_CROSS_CHECKS`, and there a skip fails the test, so
//! a broken install cannot turn CI green with the cross-checks unrun. A missing
//! `../shared` is not a tool: the tests that need it skip everywhere.
#![allow(dead_code)]

use std::process::Command;

const REQUIRED: &str = "LUXLINT_REQUIRE_CROSS_CHECKS";

/// Skips `what` for `why` (printed as `SKIPPED`); fails where cross-checks are required.
pub fn skip(what: &str, why: &str) {
    assert!(
        std::env::var_os(REQUIRED).is_none(),
        "{what} cannot run ({why}), and {REQUIRED} requires it to"
    );
    eprintln!("SKIPPED {what}: {why}");
}

/// Why `python3 -c program` fails (python3 missing, or an import in it failing), or None.
pub fn python_cannot(program: &str) -> Option<String> {
    match Command::new("python3").args(["-c", program]).output() {
        Err(error) => Some(format!("python3 cannot be started: {error}")),
        Ok(out) if !out.status.success() => Some(format!(
            "python3 cannot run `{}`: {}",
            program.lines().next().unwrap_or_default(),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("it failed")
        )),
        Ok(_) => None,
    }
}

/// Why usd-core cannot be imported, or None.
pub fn usd_core_missing() -> Option<String> {
    python_cannot("import pxr.Usd")
}
