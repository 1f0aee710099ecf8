//! What the emission rules cost on a whole file, and where the time goes.
//!
//! `cargo bench --bench light_emission` writes three generated layers to a temp
//! folder and prints milliseconds per `check` (fastest of 5) with every rule, with
//! only the emission rules, and with every rule but those; then microseconds per
//! light for `evaluations` (default time and each sample time). The layers:
//!
//! - `no-lights`: 20 000 Xform prims, no light: the engine skips the emission rules;
//! - `rig`: 2 000 normalized SphereLights under a non-uniformly scaled parent, each
//!   with 24 intensity samples (so 25 evaluations per light);
//! - `mesh`: one normalized mesh light with 200 000 triangles, and the same mesh with
//!   normalize off (its arrays are then never parsed).
//!
//! The README's "Emission" section holds the last measured table.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use luxlint::check::{Options, check_file};
use luxlint::compose::{LayerSet, Stage};
use luxlint::facts::light_emission::{Family, evaluations};
use luxlint::lint::Config;
use luxlint::schema::SchemaRegistry;

fn fastest(mut run: impl FnMut()) -> Duration {
    (0..5)
        .map(|_| {
            let start = Instant::now();
            run();
            start.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn no_lights() -> String {
    let mut text = String::from("#usda 1.0\ndef Xform \"World\"\n{\n");
    for i in 0..20_000 {
        let _ = writeln!(
            text,
            "    def Xform \"P{i}\"\n    {{\n        double3 xformOp:translate = ({i}, 0, 0)\n        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }}"
        );
    }
    text.push_str("}\n");
    text
}

fn rig() -> String {
    let mut text = String::from(
        "#usda 1.0\ndef Xform \"Rig\"\n{\n    double3 xformOp:scale = (1, 2, 0.5)\n    uniform token[] xformOpOrder = [\"xformOp:scale\"]\n",
    );
    for i in 0..2_000 {
        let _ = write!(
            text,
            "    def SphereLight \"L{i}\"\n    {{\n        bool inputs:normalize = true\n        float inputs:radius = 0.{}\n        float inputs:intensity.timeSamples = {{\n",
            i % 9 + 1
        );
        for frame in 0..24 {
            let _ = writeln!(text, "            {frame}: {},", 10 + (i + frame) % 50);
        }
        text.push_str("        }\n    }\n");
    }
    text.push_str("}\n");
    text
}

fn mesh() -> String {
    let side = 317; // 316^2 quads, two triangles each: ~200 000 faces
    let mut points = String::new();
    for y in 0..side {
        for x in 0..side {
            let _ = write!(points, "({x}, {y}, {}), ", (x * y) % 7);
        }
    }
    let mut indices = String::new();
    let mut counts = String::new();
    for y in 0..side - 1 {
        for x in 0..side - 1 {
            let a = y * side + x;
            let _ = write!(
                indices,
                "{a}, {}, {}, {a}, {}, {}, ",
                a + 1,
                a + side + 1,
                a + side + 1,
                a + side
            );
            counts.push_str("3, 3, ");
        }
    }
    let light = |name: &str, normalize: &str| {
        format!(
            "def Mesh \"{name}\" (\n    prepend apiSchemas = [\"MeshLightAPI\"]\n)\n{{\n    uniform token light:materialSyncMode = \"noMaterialResponse\"\n{normalize}    int[] faceVertexCounts = [{counts}]\n    int[] faceVertexIndices = [{indices}]\n    point3f[] points = [{points}]\n}}\n"
        )
    };
    format!(
        "#usda 1.0\n{}{}",
        light("Normalized", "    bool inputs:normalize = true\n"),
        light("Plain", "")
    )
}

fn options(select: &[&str], ignore: &[&str]) -> Options {
    Options {
        config: Config {
            select: select.iter().map(|s| s.to_string()).collect(),
            ignore: ignore.iter().map(|s| s.to_string()).collect(),
            ..Config::default()
        },
        ..Options::default()
    }
}

fn per_light(path: &Path) -> (usize, usize, Duration) {
    let mut layers = LayerSet::default();
    let Ok(root) = layers.load_closure(path) else {
        return (0, 0, Duration::ZERO);
    };
    let stage = Stage::compose(&layers, root);
    let registry = SchemaRegistry::get();
    let lights: Vec<usize> = (0..stage.prims.len())
        .filter(|&id| {
            let prim = &stage.prims[id];
            registry
                .applied_schemas(prim.type_name, &prim.api_schemas)
                .iter()
                .any(|s| s == "LightAPI")
        })
        .collect();
    let mut count = 0;
    let time = fastest(|| {
        count = 0;
        for &id in &lights {
            let prim = &stage.prims[id];
            let definition = registry.definition(prim.schema_type, &prim.api_schemas);
            let family = Family::of(&definition);
            count += black_box(evaluations(&stage, registry, id, &definition, family)).len();
        }
    });
    (lights.len(), count, time)
}

fn main() {
    let dir = std::env::temp_dir().join(format!("luxlint-bench-emission-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp folder");
    println!(
        "| layer | all rules (ms) | emission rules only (ms) | all but emission (ms) | lights | evaluations | us per evaluation |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, text) in [("no-lights", no_lights()), ("rig", rig()), ("mesh", mesh())] {
        let path = dir.join(format!("{name}.usda"));
        std::fs::write(&path, text).expect("write layer");
        let ms = |options: Options| {
            fastest(|| {
                black_box(check_file(&path, &options));
            })
            .as_secs_f64()
                * 1e3
        };
        let all = ms(options(&[], &[]));
        let only = ms(options(&["emission"], &[]));
        let without = ms(options(&[], &["emission"]));
        let (lights, count, time) = per_light(&path);
        let per = if count == 0 {
            0.0
        } else {
            time.as_secs_f64() * 1e6 / count as f64
        };
        println!(
            "| {name} | {all:.1} | {only:.1} | {without:.1} | {lights} | {count} | {per:.2} |"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
