//! Composition in parts on several threads (`Stage::compose_split`, forced to split at
//! small child counts) gives the stage the serial walk gives, on every corpus layer, the
//! conformance layers, and scenes made to tell a wrong splice apart: errors met in
//! several parts, layer stacks met in a different order in each part, instances sharing
//! prototypes across parts, and a work budget that runs out anywhere in the walk.
//! The fuzz scenes are checked the same way in `compose_fuzz.rs`.

#[path = "support/nested_instances.rs"]
mod nested_instances;
#[path = "support/stage_parts.rs"]
mod stage_parts;

use std::path::{Path, PathBuf};

use luxlint::compose::{Indexer, LayerSet, Stage};
use nested_instances::{nested_instances, prim_count};
use stage_parts::split_differences;

fn differences_of(file: &Path, budget: Option<u64>) -> Vec<String> {
    let mut layers = LayerSet::default();
    let Ok(root) = layers.load_closure(file) else {
        return Vec::new();
    };
    split_differences(&layers, root, budget)
        .into_iter()
        .map(|d| format!("{}: {d}", file.display()))
        .collect()
}

fn assert_same_in_parts(files: &[PathBuf]) {
    let differences: Vec<String> = files.iter().flat_map(|f| differences_of(f, None)).collect();
    assert!(differences.is_empty(), "{}", differences.join("\n"));
}

#[test]
fn corpus_layers_compose_the_same_in_parts() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    let files = luxlint::check::discover(&[corpus]);
    assert!(files.len() >= 8, "the corpus has {} layers", files.len());
    assert_same_in_parts(&files);
}

#[test]
fn conformance_layers_compose_the_same_in_parts() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/conformance/layers");
    if !dir.is_dir() {
        eprintln!("SKIPPED: ../shared/conformance is absent");
        return;
    }
    assert_same_in_parts(&luxlint::check::discover(&[dir]));
}

/// A scratch directory of layer files, removed when dropped.
struct Scene(PathBuf);

impl Scene {
    fn new(name: &str, files: &[(&str, String)]) -> Scene {
        let dir = std::env::temp_dir().join(format!("luxlint-parts-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("mkdir");
        for (rel, text) in files {
            std::fs::write(dir.join(rel), text).expect("write a layer");
        }
        Scene(dir)
    }

    fn root(&self) -> PathBuf {
        self.0.join("root.usda")
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `/World`'s children take turns: an instance of `a.usda`'s `/A`; an instance of
/// `b.usda`'s `/A` (whose sublayer is missing and which references a missing asset); a
/// reference to `/Shared` (whose missing asset the walk met before `/World`); two prims
/// without arcs (a budget running out there is reported at the last arc added, which may
/// be two parts before, not `/Pre`'s). Each part meets the two asset stacks in its own
/// order and reports the errors again; the serial walk reports each once, where it met
/// it first, and its instances share one prototype per asset, not one for both.
fn turns_scene(children: usize) -> Scene {
    let mut root = String::from(
        "#usda 1.0\ndef \"Base\"\n{\n}\ndef \"Pre\" (\n    references = </Base>\n)\n{\n}\ndef \"Shared\" (\n    references = @missing.usda@\n)\n{\n}\ndef \"World\"\n{\n",
    );
    for i in 0..children {
        let metadata = match i % 5 {
            0 => "instanceable = true\n        references = @a.usda@",
            1 => "instanceable = true\n        references = @b.usda@",
            2 => "references = </Shared>",
            _ => "kind = \"group\"",
        };
        root.push_str(&format!(
            "    def \"C{i}\" (\n        {metadata}\n    )\n    {{\n        over \"X\"\n        {{\n            custom int n = {i}\n        }}\n    }}\n"
        ));
    }
    root.push_str("}\n");
    let a = "#usda 1.0\n(\n    defaultPrim = \"A\"\n)\ndef Xform \"A\"\n{\n    def \"X\"\n    {\n    }\n    def SphereLight \"L\"\n    {\n    }\n}\n";
    let b = "#usda 1.0\n(\n    defaultPrim = \"A\"\n    subLayers = [@nosub.usda@]\n)\ndef Scope \"A\" (\n    references = @missing-b.usda@\n)\n{\n    def \"X\"\n    {\n    }\n}\n";
    Scene::new(
        &format!("turns-{children}"),
        &[
            ("root.usda", root),
            ("a.usda", a.to_string()),
            ("b.usda", b.to_string()),
        ],
    )
}

#[test]
fn errors_stacks_and_instances_met_in_several_parts_compose_as_in_one() {
    for children in [2, 3, 7, 24] {
        let scene = turns_scene(children);
        let differences = differences_of(&scene.root(), None);
        assert!(differences.is_empty(), "{}", differences.join("\n"));
    }
    // The scene is what it claims: errors met again in later prims, reported once.
    let scene = turns_scene(24);
    let mut layers = LayerSet::default();
    let root = layers.load_closure(&scene.root()).expect("the root loads");
    let stage = Stage::compose(&layers, root);
    assert_eq!(stage.errors.len(), 3, "{:?}", stage.errors);
    assert_eq!(stage.prims.iter().filter(|p| p.instance).count(), 10);
}

/// The scene's prim count composed whole, and the prim counts of the stages each of
/// `budgets` (rising) cuts short, up to the first that composes it whole; every one of
/// them composed in parts as serially.
fn cuts_by_budget(
    scene: &Scene,
    budgets: impl Iterator<Item = u64>,
) -> (usize, std::collections::BTreeSet<usize>) {
    let mut layers = LayerSet::default();
    let root = layers.load_closure(&scene.root()).expect("the root loads");
    let whole = Stage::compose(&layers, root).prims.len();
    let mut cuts = std::collections::BTreeSet::new();
    for budget in budgets {
        let differences = split_differences(&layers, root, Some(budget));
        assert!(differences.is_empty(), "{}", differences.join("\n"));
        let indexer = Indexer::new(&layers, root).with_work_budget(budget);
        let prims = Stage::compose_with(indexer).prims.len();
        if prims == whole {
            break;
        }
        cuts.insert(prims);
    }
    (whole, cuts)
}

/// A budget that runs out before, inside or after any part: the stage is cut where the
/// serial walk cuts it, with its one capacity error at the same arc or prim. Every budget
/// from none to the first that composes the whole stage.
#[test]
fn a_budget_running_out_anywhere_cuts_the_stage_where_the_serial_walk_does() {
    let scene = turns_scene(12);
    let (whole, cuts) = cuts_by_budget(&scene, 0..10_000);
    // Cut after many prims, not only at a few. (Instances' children are composed after
    // the rest of the walk, so a cut in the walk leaves all of them out at once.)
    assert!(cuts.len() > whole / 3, "{cuts:?} of {whole}");
}

/// Prototypes copied to their other instances are charged to the budget after the walk:
/// the copies are cut where the serial walk's are. Most prims of seven levels of nested
/// prototypes are copies.
#[test]
fn copies_of_nested_prototypes_are_cut_where_the_serial_walk_cuts_them() {
    let scene = Scene::new("nested-copies", &[("root.usda", nested_instances(7))]);
    let (whole, cuts) = cuts_by_budget(&scene, (0..100_000).step_by(250));
    assert_eq!(whole, prim_count(7), "the whole stage is composed at last");
    assert!(cuts.len() > 10, "{cuts:?} of {whole}");
}

/// `/Inst` is an instance of `/Proto`, whose children reference `/Inst/D`: the nested
/// index of `/Inst/D` built for each of them is below an instance, whose local opinions
/// (`Z`) it leaves out. A part of `/Inst`'s children must know `/Inst` is an instance.
#[test]
fn a_part_below_an_instance_knows_the_instance() {
    let mut root = String::from("#usda 1.0\ndef \"Proto\"\n{\n");
    for i in 0..6 {
        root.push_str(&format!(
            "    def \"C{i}\" (\n        references = </Inst/D>\n    )\n    {{\n    }}\n"
        ));
    }
    root.push_str("    def \"D\"\n    {\n        def \"Y\"\n        {\n        }\n    }\n}\n");
    root.push_str("def \"Inst\" (\n    instanceable = true\n    references = </Proto>\n)\n{\n    over \"D\"\n    {\n        def \"Z\"\n        {\n        }\n    }\n}\n");
    let scene = Scene::new("below-instance", &[("root.usda", root)]);
    let differences = differences_of(&scene.root(), None);
    assert!(differences.is_empty(), "{}", differences.join("\n"));
}

/// Seed 4071 of the all-arcs campaign (`tools/compose_fuzz.py --every-layer`, kept in
/// tests/data): its instances' prototypes grow namespace past the limit, which the walk
/// meets only when it composes the instances' children, after the walk. The capacity error
/// is filed at the instance, as the walk files what it meets below a prim it just indexed,
/// not at whichever prim the walk indexed last (which depends on how the walk was split).
#[test]
fn errors_below_instances_are_filed_at_the_instance_however_the_walk_is_split() {
    let root =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/compose_parts/seed4071/root.usda");
    let differences = differences_of(&root, None);
    assert!(differences.is_empty(), "{}", differences.join("\n"));
}
