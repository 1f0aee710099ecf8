//! Cost of loading the embedded schema registry and of composing prim
//! definitions, the two things the composer does per layer set and per prim.
//!
//! Run with `cargo bench --bench schema_registry`.

use luxlint::schema::SchemaRegistry;
use std::hint::black_box;
use std::time::{Duration, Instant};

const REGISTRY_JSON: &str = include_str!("../rules/schema/registry.json");

/// Runs `work` repeatedly for about `budget` and prints the mean time per call.
fn measure(label: &str, budget: Duration, mut work: impl FnMut()) {
    work(); // warm up
    let start = Instant::now();
    let mut calls = 0u64;
    while start.elapsed() < budget {
        work();
        calls += 1;
    }
    let per_call = start.elapsed().as_secs_f64() / calls as f64;
    println!(
        "{label:<64} {:>10.2} us/call ({calls} calls)",
        per_call * 1e6
    );
}

fn main() {
    let budget = Duration::from_millis(500);
    measure(
        "from_json (parse + index the embedded registry)",
        budget,
        || {
            black_box(SchemaRegistry::from_json(black_box(REGISTRY_JSON)).is_ok());
        },
    );
    let registry = SchemaRegistry::get();
    let no_apis: [&str; 0] = [];
    measure("prim_definition(RectLight, [])", budget, || {
        black_box(
            registry
                .prim_definition(black_box("RectLight"), &no_apis)
                .len(),
        );
    });
    let authored = ["ShadowAPI", "ShapingAPI", "CollectionAPI:foo"];
    measure(
        "prim_definition(RectLight, [Shadow, Shaping, Collection:foo])",
        budget,
        || {
            black_box(
                registry
                    .prim_definition(black_box("RectLight"), &authored)
                    .len(),
            );
        },
    );
    measure("prim_definition(Mesh, [MeshLightAPI])", budget, || {
        black_box(
            registry
                .prim_definition(black_box("Mesh"), &["MeshLightAPI"])
                .len(),
        );
    });
    measure(
        "applied_schemas(RectLight, [Shadow, Shaping, Collection:foo])",
        budget,
        || {
            black_box(
                registry
                    .applied_schemas(black_box("RectLight"), &authored)
                    .len(),
            );
        },
    );
    measure("is_a(SphereLight, Xformable)", budget, || {
        black_box(registry.is_a(black_box("SphereLight"), black_box("Xformable")));
    });
    let definition = registry.prim_definition(black_box("RectLight"), &authored);
    measure(
        "PrimDefinition::property(inputs:shaping:cone:angle)",
        budget,
        || {
            black_box(
                definition
                    .property(black_box("inputs:shaping:cone:angle"))
                    .is_some(),
            );
        },
    );
}
