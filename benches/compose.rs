//! Composition alone: `Stage::compose` of layers already read, CPU time of the calling
//! thread (composition is single-threaded), best of `$LUXLINT_BENCH_RUNS` (default 5).
//!
//! Cases: `bench-data/light-heavy.usda` (110,598 lights, one layer: the compose phase
//! of `luxlint check` on it), a layer of 14 levels of class pairs that each reference
//! both classes of the next level (`/Key`'s index holds 2^15 - 1 nodes: the task queue
//! of one large index), and 13 such levels whose classes also inherit `/Base` (an
//! inherit arc per node, each checking its site against the index's nodes).
//!
//! `cargo bench --bench compose`. light-heavy.usda is generated first when missing.

// Each bench uses only part of the shared helpers.
#[allow(dead_code)]
mod common;

use std::hint::black_box;
use std::path::Path;

use luxlint::compose::{LayerSet, Stage};

fn doubling_layer(levels: usize, inherit_base: bool) -> String {
    let mut text = String::from("#usda 1.0\n");
    for level in 0..levels {
        for r in ["a", "b"] {
            let mut arcs = Vec::new();
            if level + 1 < levels {
                arcs.push(format!("references = [</L{n}a>, </L{n}b>]", n = level + 1));
            }
            if inherit_base {
                arcs.push("inherits = </Base>".to_string());
            }
            let metadata = if arcs.is_empty() {
                String::new()
            } else {
                format!(" (\n    {}\n)", arcs.join("\n    "))
            };
            text.push_str(&format!("class \"L{level}{r}\"{metadata}\n{{\n}}\n"));
        }
    }
    text.push_str("class \"Base\"\n{\n}\n");
    text.push_str("def \"Key\" (\n    references = [</L0a>, </L0b>]\n)\n{\n}\n");
    text
}

/// Best CPU seconds of composing `path`'s layer closure, and the prim count.
fn time_compose(path: &Path, runs: usize) -> (f64, usize) {
    let mut layers = LayerSet::default();
    let root = layers.load_closure(path).expect("the layer loads");
    let mut times = Vec::new();
    let mut prims = 0;
    for _ in 0..runs {
        let start = common::thread_cpu_seconds();
        let stage = black_box(Stage::compose(&layers, root));
        times.push(common::thread_cpu_seconds() - start);
        prims = stage.prims.len();
    }
    (common::best(&times), prims)
}

fn main() {
    let runs = common::env_count("LUXLINT_BENCH_RUNS", 5);
    if let Some(warning) = common::busy_machine_warning() {
        eprintln!("warning: {warning}");
    }
    let data = common::data_dir();
    let layers = common::ensure_layers(&data).expect("the benchmark layers");
    let scratch =
        std::env::temp_dir().join(format!("luxlint-bench-compose-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch dir");
    let doubling = scratch.join("doubling.usda");
    std::fs::write(&doubling, doubling_layer(14, false)).expect("write the layer");
    let inheriting = scratch.join("doubling-inherits.usda");
    std::fs::write(&inheriting, doubling_layer(13, true)).expect("write the layer");
    let mut rows = Vec::new();
    for (name, path) in [
        ("light-heavy.usda", layers[0].clone()),
        ("doubling classes (2^15 - 1 nodes)", doubling),
        ("doubling classes inheriting /Base", inheriting),
    ] {
        let (seconds, prims) = time_compose(&path, runs);
        rows.push(vec![
            name.to_string(),
            prims.to_string(),
            format!("{:.3}", seconds),
        ]);
    }
    let _ = std::fs::remove_dir_all(&scratch);
    println!("compose, best CPU seconds of {runs} runs");
    common::print_table(&["layer", "prims", "CPU s"], &rows);
}
