//! The composer against usd-core on random multi-layer scenes nobody has seen:
//! `tools/compose_fuzz.py` writes seeded scenes (sublayers, references, payloads, classes,
//! variants, instancing, list ops, broken arcs) and usd-core's stage record for each;
//! `dump::stage_record` must agree on every field, world transforms to 1e-9 relative.
//! It also checks where composition errors are reported: every prim luxlint reports a
//! cycle, an unresolved target prim or an unresolved asset at must be one usd-core
//! reports that error at (a floor of its own).
//!
//! Two campaigns run: scenes without specializes arcs, and the full generator. The full
//! generator's campaign also opens every other layer of each scene (sublayers, assets) as
//! a stage's root, against usd-core's record of it (`--every-layer`), with a floor of its
//! own. Each must reach its agreement floor; `COMPOSE_FUZZ_STRICT=1` requires every scene
//! to agree. Every layer must also compose in parts on several threads as it composes
//! serially (`support/stage_parts.rs`), with no floor.
//! The floors stand for known gaps (listed in docs/benchmarks.md, "Composition, eighth
//! session": instance proxies whose indexes differ in implied specializes, a reference
//! site reached twice); raise them as fixes land.
//!
//! Environment knobs for campaigns (defaults keep CI under a minute):
//! `COMPOSE_FUZZ_FIRST` (first seed, 0), `COMPOSE_FUZZ_COUNT` (scenes per campaign,
//! 120), `COMPOSE_FUZZ_RECORDS` (check a saved generator output instead of running it;
//! its scene directories must still exist), `COMPOSE_FUZZ_ALL_FAILURES=1` (list every
//! disagreeing scene, not only the first 20).

#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/env_number.rs"]
mod env_number;
use env_number::env_number;
#[path = "support/stage_parts.rs"]
mod stage_parts;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use luxlint::compose::{CompositionErrorKind, LayerSet, Stage};
use serde_json::Value;

const DEFAULT_COUNT: u64 = 120;
/// Share of scenes without specializes that must agree (measured: 120/120 on the default
/// seeds, 999/999 on seeds 0..999 and 1000/1000 on 1000..1999).
const FLOOR_WITHOUT_SPECIALIZES: f64 = 0.99;
/// Share of all scenes that must agree (measured: 118/118 on the default seeds,
/// 1482/1482 on seeds 0..1499 and 1487/1488 on 1500..2999).
const FLOOR_ALL_ARCS: f64 = 0.99;
/// Share of the scenes' other layers (sublayers, assets), each opened as a stage's root
/// layer, that must agree (measured: 442/442 on the default seeds, 5624/5625 on seeds
/// 0..1499 and 5544/5544 on 1500..2999; error prims 5624/5625 and 5544/5544).
const FLOOR_LAYERS: f64 = 0.99;
/// Share of scenes (either campaign) in which every prim luxlint reports a composition
/// cycle, an unresolved target prim or an unresolved asset at is one usd-core reports
/// `ArcCycle`, `UnresolvedPrimPath` or `InvalidAssetPath` at (measured: 120/120 without
/// specializes and 118/118 with on the default seeds; 999/999 and 1482/1482 on seeds 0..999
/// / 0..1499, 1000/1000 and 1487/1488 on 1000..1999 / 1500..2999).
/// luxlint reports an error once per authored arc and usd-core once per prim index that
/// meets it, so luxlint's prims are a subset of usd-core's, not equal to them.
const FLOOR_ERROR_PRIMS: f64 = 0.99;
/// World transforms agree when every entry is within this much of usd-core's, relative
/// to the matrix's largest entry (an f64 computation either way).
const TRANSFORM_TOLERANCE: f64 = 1e-9;

/// Runs the generator into `out`, or says why it cannot run.
fn generate(out: &Path, first: u64, count: u64, extra: &[&str]) -> Result<String, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/compose_fuzz.py");
    let output = Command::new("python3")
        .arg(&script)
        .arg("--out")
        .arg(out)
        .args(["--first", &first.to_string(), "--count", &count.to_string()])
        .args(extra)
        .output()
        .map_err(|error| format!("python3 cannot run: {error}"))?;
    if output.status.code() == Some(3) {
        return Err(String::from_utf8_lossy(&output.stderr).trim().to_owned());
    }
    assert!(
        output.status.success(),
        "compose_fuzz.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
            .lines()
            .filter(|l| l.starts_with("seed") || l.starts_with("Traceback"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    String::from_utf8(output.stdout).map_err(|error| format!("bad generator output: {error}"))
}

/// Rewrites absolute resolved asset paths as paths relative to the scene directory, as
/// the oracle writes them.
fn relativize_assets(value: &mut Value, root: &Path) {
    match value {
        Value::Object(map) => {
            if let (Some(_), Some(Value::String(resolved))) =
                (map.get("assetPath"), map.get("resolved"))
            {
                let rel = Path::new(resolved)
                    .strip_prefix(root)
                    .map(|p| p.to_string_lossy().replace('\\', "/"))
                    .unwrap_or_else(|_| "<outside layers dir>".to_string());
                map.insert("resolved".into(), Value::String(rel));
            }
            for v in map.values_mut() {
                relativize_assets(v, root);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|v| relativize_assets(v, root)),
        _ => {}
    }
}

fn transforms_agree(expected: &Value, actual: &Value) -> bool {
    match (expected.as_array(), actual.as_array()) {
        (Some(e), Some(a)) if e.len() == a.len() => {
            let scale = e
                .iter()
                .filter_map(Value::as_f64)
                .fold(1.0f64, |m, v| m.max(v.abs()));
            e.iter()
                .zip(a)
                .all(|(x, y)| match (x.as_f64(), y.as_f64()) {
                    (Some(x), Some(y)) => (x - y).abs() <= TRANSFORM_TOLERANCE * scale,
                    _ => x == y,
                })
        }
        _ => expected == actual,
    }
}

/// The first prim whose record differs, or a count mismatch.
fn prim_differences(expected: &Value, actual: &Value) -> Option<String> {
    let (Some(e), Some(a)) = (expected.as_array(), actual.as_array()) else {
        return (expected != actual).then(|| format!("prims: expected {expected} got {actual}"));
    };
    if let Some(i) = e.iter().zip(a).position(|(x, y)| x != y) {
        return Some(format!("prims[{i}]: expected {} got {}", e[i], a[i]));
    }
    (e.len() != a.len()).then(|| {
        let extra = if e.len() > a.len() {
            format!("missing {}", e[a.len()]["path"])
        } else {
            format!("extra {}", a[e.len()]["path"])
        };
        format!("prims: expected {} got {} ({extra})", e.len(), a.len())
    })
}

fn stage_differences(expected: &Value, actual: &Value) -> Vec<String> {
    let mut out = Vec::new();
    if expected["opens"] != actual["opens"] {
        out.push(format!(
            "opens: expected {} got {}",
            expected["opens"], actual["opens"]
        ));
    }
    out.extend(prim_differences(&expected["prims"], &actual["prims"]));
    let (e, a) = (&expected["lights"], &actual["lights"]);
    let (Some(e), Some(a)) = (e.as_array(), a.as_array()) else {
        if e != a {
            out.push(format!("lights: expected {e} got {a}"));
        }
        return out;
    };
    if e.len() != a.len() {
        out.push(format!("lights: expected {} got {}", e.len(), a.len()));
        return out;
    }
    for (el, al) in e.iter().zip(a) {
        for field in ["path", "typeName", "attributes"] {
            if el[field] != al[field] {
                out.push(format!(
                    "light {}: {field} expected {} got {}",
                    el["path"], el[field], al[field]
                ));
            }
        }
        if !transforms_agree(&el["worldTransform"], &al["worldTransform"]) {
            out.push(format!(
                "light {}: worldTransform expected {} got {}",
                el["path"], el["worldTransform"], al["worldTransform"]
            ));
        }
    }
    out
}

struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Agreement over one set of generator records.
#[derive(Default)]
struct Tally {
    scenes: usize,
    agree: usize,
    /// Scenes whose composition-error prims are all usd-core's.
    error_prims_agree: usize,
    unanswered: usize,
    failures: Vec<String>,
    /// Layers composed in parts and serially.
    split: usize,
    /// Where a layer composed in parts differs from its serial stage.
    split_failures: Vec<String>,
}

/// Agreement over the scenes' roots and over their other layers, each opened as a root.
struct Tallies {
    roots: Tally,
    layers: Tally,
}

fn check_records(records: &str) -> Tallies {
    let mut tallies = Tallies {
        roots: Tally::default(),
        layers: Tally::default(),
    };
    for line in records.lines() {
        let record: Value = serde_json::from_str(line).expect("a JSON line");
        let root = PathBuf::from(record["root"].as_str().expect("root"));
        let scene_dir = root
            .parent()
            .and_then(|d| std::fs::canonicalize(d).ok())
            .expect("the scene directory exists");
        check_layer(&mut tallies.roots, &record, &scene_dir);
        for layer in record["layers"].as_array().into_iter().flatten() {
            check_layer(&mut tallies.layers, layer, &scene_dir);
        }
    }
    tallies
}

/// Compares one layer opened as a stage's root with usd-core's record of it.
fn check_layer(tally: &mut Tally, record: &Value, scene_dir: &Path) {
    let layer = PathBuf::from(record["root"].as_str().expect("root"));
    let mut layers = LayerSet::default();
    if let Ok(root) = layers.load_closure(&layer) {
        tally.split += 1;
        let differences = stage_parts::split_differences(&layers, root, None);
        if !differences.is_empty() {
            let differences = differences.join("\n  ");
            tally
                .split_failures
                .push(format!("{}: {differences}", layer.display()));
        }
    }
    if record["stage"].is_null() {
        // usd-core ran out of time or memory on this layer: nothing to compare.
        tally.unanswered += 1;
        return;
    }
    tally.scenes += 1;
    let mut actual = luxlint::dump::stage_record(&layer);
    relativize_assets(&mut actual, scene_dir);
    let label = match layer.strip_prefix(scene_dir) {
        Ok(rel) if rel != Path::new("root.usda") => format!(" {}", rel.display()),
        _ => String::new(),
    };
    // usd-core's errors as "ErrorType_<kind> <prim>".
    let theirs: BTreeSet<&str> = record["compositionErrors"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|e| e.as_str()?.strip_prefix("ErrorType_"))
        .collect();
    let spurious: Vec<String> = error_prims(&layer)
        .into_iter()
        .filter(|error| !theirs.contains(error.as_str()))
        .collect();
    if spurious.is_empty() {
        tally.error_prims_agree += 1;
    } else {
        tally.failures.push(format!(
            "seed {}{label}: {spurious:?}, where usd-core reports no such error",
            record["seed"]
        ));
    }
    let diffs = stage_differences(&record["stage"], &actual);
    if diffs.is_empty() {
        tally.agree += 1;
    } else {
        let broken = if record["broken"] == Value::Bool(true) {
            " (broken)"
        } else {
            ""
        };
        tally.failures.push(format!(
            "seed {}{label}{broken}: {}",
            record["seed"],
            diffs.join("; ")
        ));
    }
}

/// The cycles, unresolved target prims and unresolved assets luxlint reports, as
/// "<usd-core's error type> <stage prim>".
fn error_prims(root: &Path) -> BTreeSet<String> {
    let mut layers = LayerSet::default();
    let Ok(root) = layers.load_closure(root) else {
        return BTreeSet::new();
    };
    Stage::compose(&layers, root)
        .errors
        .iter()
        .filter_map(|e| {
            let kind = match e.kind {
                CompositionErrorKind::Cycle { .. } => "ArcCycle",
                CompositionErrorKind::UnresolvedPrim { .. } => "UnresolvedPrimPath",
                CompositionErrorKind::UnresolvedAsset { .. } => "InvalidAssetPath",
                _ => return None,
            };
            Some(format!("{kind} {}", e.prim))
        })
        .collect()
}

/// Generates (or reads) one campaign and checks it; None when it cannot run.
fn campaign(label: &str, extra: &[&str]) -> Option<Tallies> {
    let first = env_number("COMPOSE_FUZZ_FIRST", 0);
    let count = env_number("COMPOSE_FUZZ_COUNT", DEFAULT_COUNT);
    if let Ok(file) = std::env::var("COMPOSE_FUZZ_RECORDS") {
        let records = std::fs::read_to_string(&file).expect("COMPOSE_FUZZ_RECORDS is readable");
        return Some(check_records(&records));
    }
    let oracle = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/conformance/oracle.py");
    if !oracle.is_file() {
        eprintln!(
            "SKIPPED: {} is absent; random scenes are not cross-checked",
            oracle.display()
        );
        return None;
    }
    let dir = std::env::temp_dir().join(format!(
        "luxlint-compose-fuzz-{label}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let _scratch = TempDir(dir.clone());
    match generate(&dir, first, count, extra) {
        Ok(records) => Some(check_records(&records)),
        Err(reason) => {
            cross_check::skip("random scenes against usd-core", &reason);
            None
        }
    }
}

fn report(label: &str, tally: &Tally, floor: f64) {
    eprintln!(
        "compose fuzz ({label}): {}/{} random scenes agree with usd-core \
         ({} more had no usd-core answer in its time and memory limits); in {}/{} every \
         composition error is at a prim where usd-core reports it",
        tally.agree, tally.scenes, tally.unanswered, tally.error_prims_agree, tally.scenes
    );
    let shown = if std::env::var("COMPOSE_FUZZ_ALL_FAILURES").is_ok_and(|v| v == "1") {
        tally.failures.len()
    } else {
        20
    };
    for f in tally.failures.iter().take(shown) {
        eprintln!("  {f}");
    }
    if tally.failures.len() > shown {
        eprintln!("  ... and {} more", tally.failures.len() - shown);
    }
    eprintln!(
        "compose fuzz ({label}): {}/{} layers compose in parts as serially",
        tally.split - tally.split_failures.len(),
        tally.split
    );
    assert!(
        tally.split_failures.is_empty(),
        "composed in parts, {} layers ({label}) differ from their serial stage:\n{}",
        tally.split_failures.len(),
        tally.split_failures.join("\n")
    );
    let strict = std::env::var("COMPOSE_FUZZ_STRICT").is_ok_and(|v| v == "1");
    if strict {
        assert!(
            tally.failures.is_empty(),
            "{} random scenes ({label}) disagree with usd-core",
            tally.failures.len()
        );
    }
    let error_share = tally.error_prims_agree as f64 / tally.scenes.max(1) as f64;
    assert!(
        error_share >= FLOOR_ERROR_PRIMS,
        "only in {}/{} random scenes ({label}) is every composition error at a prim where \
         usd-core reports it; the floor is {FLOOR_ERROR_PRIMS}",
        tally.error_prims_agree,
        tally.scenes
    );
    let share = tally.agree as f64 / tally.scenes.max(1) as f64;
    assert!(
        share >= floor,
        "only {}/{} random scenes ({label}) agree with usd-core; the floor is {floor}",
        tally.agree,
        tally.scenes
    );
}

#[test]
fn composer_agrees_with_usd_core_on_random_scenes_without_specializes() {
    if let Some(tallies) = campaign("plain", &["--no-specializes"]) {
        report(
            "without specializes",
            &tallies.roots,
            FLOOR_WITHOUT_SPECIALIZES,
        );
    }
}

#[test]
fn composer_agrees_with_usd_core_on_random_scenes() {
    // Only this campaign opens every layer as a root too: its scenes hold every arc the
    // other's do, and the layers double the generator's time.
    if let Some(tallies) = campaign("all", &["--every-layer"]) {
        report("all arcs", &tallies.roots, FLOOR_ALL_ARCS);
        // Saved records made without `--every-layer` hold no other layers.
        if tallies.layers.scenes + tallies.layers.unanswered > 0 {
            report(
                "all arcs, other layers as roots",
                &tallies.layers,
                FLOOR_LAYERS,
            );
        }
    }
}
