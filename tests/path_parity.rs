//! `<path>` parity with usd-core: each path form the reader read differently from usd-core
//! 26.11 in some position (found by `tools/path_parity.py`), with usd-core's answer written
//! out, and the probe itself run against usd-core where it is installed.

#[path = "support/cross_check.rs"]
mod cross_check;
use std::path::{Path, PathBuf};
use std::process::Command;

use luxlint::usda::{HeaderMode, parse_layer};
use serde_json::Value as Json;

/// The probe's layer: the statement sits in `/A/C` (its body, its metadata or the layer's
/// metadata), so relative paths climb at most two levels.
fn layer(statement: &str) -> String {
    let (layer_meta, prim_meta, body) = match statement.strip_prefix("layer: ") {
        Some(meta) => (meta, "", ""),
        None => match statement.strip_prefix("prim: ") {
            Some(meta) => ("", meta, ""),
            None => ("", "", statement),
        },
    };
    format!(
        "#usda 1.0\n(\n{layer_meta}\n)\n\ndef \"A\"\n{{\n    def \"C\" (\n{prim_meta}\n    )\n    \
         {{\n{body}\n    }}\n}}\n\ndef \"B\"\n{{\n}}\n"
    )
}

fn nested(depth: usize) -> String {
    format!("{}/E{}", "/B.r[".repeat(depth), "]".repeat(depth))
}

/// usd-core 26.11's verdict (`Sdf.Layer.FindOrOpen`) on each statement; every one of them
/// but the controls was read the other way before.
const PARSES: &[(&str, bool)] = &[
    // A relationship target is a prim, property or mapper path: not a target, a mapper
    // argument or an expression, in any list op.
    ("rel r = </B.r[/D]>", false),
    ("rel r = [</D>, </B.r[D]>]", false),
    ("prepend rel r = </B.r[/D].y[/E]>", false),
    ("delete rel r = </D.y.mapper[/E].a>", false),
    ("add rel r = </D.y.expression>", false),
    ("reorder rel r = </B.r[/D].y.expression>", false),
    ("rel r = </D.y.mapper[/E]>", true),
    ("rel r = </B.r[/D].y>", true),
    // A connection is a prim or property path: not a mapper either.
    ("float x.connect = </B.r[/D]>", false),
    ("float x.connect = </D.y.mapper[/E]>", false),
    ("prepend float x.connect = </D.y.mapper[/E].a>", false),
    ("delete float x.connect = <.y.mapper[/E]>", false),
    ("reorder float x.connect = [</D.y.expression>]", false),
    ("float x.connect = </B.r[/D].y>", true),
    // A bracketed path's variant selections and root are its own.
    ("rel r = </B.r[/D{v=a}E].y>", true),
    ("float x.connect = [</D.y>, </B.r[/D{v=a}E].y>]", true),
    ("rel r = </B.r[/].y>", true),
    ("float x.connect = </B.r[/].y>", true),
    // A target anchored above the root fails the layer where usd-core anchors it: in any
    // connection, in a relative relationship target.
    ("float x.connect = </B.r[../..].y>", false),
    ("rel r = <../.r[../../..].y>", false),
    ("rel r = </B.r[../../D].y>", true),
    // A '.' must start a property name: a lone one is no path.
    ("rel r.default = <.>", false),
    ("string s = <.>", false),
    ("string s = </B.r[.].y>", false),
    ("token t.timeSamples = { 1: <.> }", false),
    (
        "float x = 1 (\n    customData = { string a = <.> }\n)",
        false,
    ),
    ("layer: relocates = { <.>: </A/Z> }", false),
    ("layer: relocates = { </A/C>: <.> }", false),
    ("prim: unknownField = <.>", false),
];

#[test]
fn paths_read_as_usd_core_reads_them() {
    for &(statement, parses) in PARSES {
        let result = parse_layer(&layer(statement), HeaderMode::Usda);
        assert_eq!(result.is_ok(), parses, "{statement}: {result:?}");
    }
    // Past the 128 brackets the reader used to stop at.
    for statement in [
        format!("string s = <{}>", nested(129)),
        format!("rel r = <{}.y>", nested(129)),
        format!("float x.connect = <{}.y>", nested(1_000)),
    ] {
        let result = parse_layer(&layer(&statement), HeaderMode::Usda);
        assert!(result.is_ok(), "{}: {result:?}", &statement[..20]);
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luxlint-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// The one property's `connections` or `targets` as `dump --format json` writes them.
fn stored_paths(file: &Path, field: &str) -> Json {
    let record = luxlint::dump::layer_record(file);
    let properties = record["properties"].as_array().expect("the layer reads");
    let property = properties
        .iter()
        .find(|p| p["path"].as_str().is_some_and(|p| p.starts_with("/A/C.")))
        .expect("the property");
    property[field]["explicit"].clone()
}

#[test]
fn targets_are_anchored_as_usd_core_anchors_them() {
    // usd-core 26.11's connectionPaths / targetPaths of each (the oracle's records).
    let cases = [
        (
            "float x.connect = </B.r[D].y>",
            "connections",
            "/B.r[/B/D].y",
        ),
        (
            "float x.connect = </B.r[../D].y>",
            "connections",
            "/B.r[/D].y",
        ),
        ("float x.connect = </B.r[..].y>", "connections", "/B.r[/].y"),
        (
            "float x.connect = </B.r[.y].z>",
            "connections",
            "/B.r[/B.y].z",
        ),
        (
            "float x.connect = </B.r[D.r[E]].y>",
            "connections",
            "/B.r[/B/D.r[/B/D/E]].y",
        ),
        (
            "float x.connect = </B.r[/X.r[E]].y>",
            "connections",
            "/B.r[/X.r[/X/E]].y",
        ),
        (
            "float x.connect = <.r[D].y>",
            "connections",
            "/A/C.r[/A/C/D].y",
        ),
        ("rel r = <X.r[D].y>", "targets", "/A/C/X.r[/A/C/X/D].y"),
        (
            "rel r = <X.x.mapper[D.y]>",
            "targets",
            "/A/C/X.x.mapper[/A/C/X/D.y]",
        ),
        // An absolute relationship target is kept as written.
        ("rel r = </B.r[D].y>", "targets", "/B.r[D].y"),
    ];
    let dir = scratch("anchored-targets");
    for (i, (statement, field, stored)) in cases.into_iter().enumerate() {
        let file = dir.join(format!("{i}.usda"));
        std::fs::write(&file, layer(statement)).expect("write the layer");
        assert_eq!(
            stored_paths(&file, field),
            serde_json::json!([stored]),
            "{statement}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `tools/path_parity.py` over every position and path form: usd-core and luxlint agree on
/// every case (3,940 at the twelfth session), on `parses` and on the layer facts.
#[test]
fn path_parity_probe_agrees_with_usd_core() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let oracle = root.join("../shared/conformance/oracle.py");
    if !oracle.is_file() {
        eprintln!("SKIPPED: {} is absent", oracle.display());
        return;
    }
    if let Some(reason) = cross_check::usd_core_missing() {
        cross_check::skip("the path parity probe", &reason);
        return;
    }
    let out = scratch("path-parity");
    let probe = Command::new("python3")
        .arg(root.join("tools/path_parity.py"))
        .args(["--luxlint", env!("CARGO_BIN_EXE_luxlint")])
        .arg("--out")
        .arg(&out)
        .arg("--oracle")
        .arg(&oracle)
        .output()
        .expect("python3 runs");
    let report = String::from_utf8_lossy(&probe.stderr);
    assert!(
        probe.status.success(),
        "the probe found disagreements:\n{report}"
    );
    assert!(report.contains(" 0 disagree"), "{report}");
    eprintln!("{}", report.trim());
    let _ = std::fs::remove_dir_all(&out);
}
