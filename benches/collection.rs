//! Collection membership of an expression on a 100,000-prim stage: the hierarchy
//! `tools/collections_oracle.py bench` times usd-core on (/World/G{g}/S{s}/L{l}, leaves
//! cycling SphereLight, Mesh, Xform; groups of kind=group), written as a layer, composed,
//! then `CollectionFacts::included_paths` for `/C.collection:x` from a fresh
//! `CollectionFacts` each run (so the query, the traversal and the search are all timed,
//! as `ComputeMembershipQuery` + `ComputeIncludedPaths` are in usd-core). When python3
//! with pxr is present, usd-core is timed too and the ratio printed.

use std::fmt::Write as _;
use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use luxlint::compose::{LayerSet, Stage};
use luxlint::facts::collection::CollectionFacts;

const EXPRESSION: &str = "/World//{isa:SphereLight} - /World/G3//";
const PRIMS: usize = 100_000;
const RUNS: usize = 5;

fn layer_text() -> String {
    let leaves = (PRIMS - 111) / 100;
    let mut text = String::from("#usda 1.0\ndef \"World\"\n{\n");
    for g in 0..10 {
        let _ = writeln!(text, "def \"G{g}\" (\n kind = \"group\"\n)\n{{");
        for s in 0..10 {
            let _ = writeln!(text, "def \"S{s}\"\n{{");
            for leaf in 0..leaves {
                let type_name = ["SphereLight", "Mesh", "Xform"][leaf % 3];
                let _ = writeln!(text, "def {type_name} \"L{leaf}\"\n{{\n}}");
            }
            text.push_str("}\n");
        }
        text.push_str("}\n");
    }
    let _ = writeln!(
        text,
        "}}\ndef \"C\" (\n apiSchemas = [\"CollectionAPI:x\"]\n)\n{{\n uniform pathExpression collection:x:membershipExpression = \"{EXPRESSION}\"\n}}"
    );
    text
}

fn usd_core_seconds() -> Result<f64, String> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/collections_oracle.py");
    let output = Command::new("python3")
        .args([
            script,
            "bench",
            "--prims",
            &PRIMS.to_string(),
            "--expr",
            EXPRESSION,
        ])
        .output()
        .map_err(|error| format!("python3 is not runnable: {error}"))?;
    if !output.status.success() {
        return Err(String::from_utf8_lossy(&output.stderr).trim().to_owned());
    }
    let record: serde_json::Value = serde_json::from_slice(&output.stdout)
        .map_err(|error| format!("unreadable oracle output: {error}"))?;
    record["best_seconds"]
        .as_f64()
        .ok_or_else(|| "no best_seconds in the oracle output".to_owned())
}

fn main() {
    let dir = std::env::temp_dir().join(format!("luxlint-bench-collection-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("stage.usda");
    std::fs::write(&path, layer_text()).expect("write the layer");
    let start = Instant::now();
    let mut layers = LayerSet::default();
    let root = layers.load_closure(&path).expect("the layer loads");
    let stage = Stage::compose(&layers, root);
    let compose = start.elapsed();
    let _ = std::fs::remove_dir_all(&dir);
    let holder = stage.prim_id("/C").expect("/C exists");
    let mut best = f64::INFINITY;
    let mut included = 0;
    for _ in 0..RUNS {
        let start = Instant::now();
        let facts = CollectionFacts::for_stage(&stage);
        let paths = facts.included_paths(holder, "x");
        best = best.min(start.elapsed().as_secs_f64());
        included = black_box(paths).len();
    }
    println!(
        "luxlint: {} prims (read + composed in {:.0} ms), {included} included, best {:.1} ms",
        stage.prims.len(),
        compose.as_secs_f64() * 1e3,
        best * 1e3
    );
    match usd_core_seconds() {
        Ok(seconds) => println!(
            "usd-core ComputeMembershipQuery + ComputeIncludedPaths: best {:.1} ms; luxlint is {:.1}x faster",
            seconds * 1e3,
            seconds / best
        ),
        Err(reason) => println!("usd-core not timed: {reason}"),
    }
}
