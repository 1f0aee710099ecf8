//! Stages usd-core composes whole compose whole under the default work budget, and what
//! runs away is still cut. usd-core composes each prototype once; luxlint copies a
//! prototype's prims to its other instances, each copy sharing the source's namespace
//! maps (moved to the copy's path only when a target is mapped), and charges the copies.

#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/nested_instances.rs"]
mod nested_instances;

use std::path::{Path, PathBuf};
use std::process::Command;

use luxlint::compose::{CompositionErrorKind, Indexer, LayerId, LayerSet, Stage};
use nested_instances::{nested_instances, prim_count};

/// A scene directory holding `root.usda`, removed when dropped.
struct Scene(PathBuf);

impl Scene {
    fn new(name: &str, text: &str) -> Scene {
        let dir =
            std::env::temp_dir().join(format!("luxlint-nested-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        std::fs::write(dir.join("root.usda"), text).expect("write a layer");
        Scene(dir)
    }

    fn root(&self) -> PathBuf {
        self.0.join("root.usda")
    }

    fn load(&self) -> (LayerSet, LayerId) {
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&self.root()).expect("the layer loads");
        (layers, root)
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// usd-core's prim count (`Usd.PrimRange` over all prims, instance proxies included), or
/// why it cannot run.
fn usd_core_prim_count(root: &Path) -> Result<usize, String> {
    if let Some(why) = cross_check::usd_core_missing() {
        return Err(why);
    }
    let script = "import sys\nfrom pxr import Usd\ns = Usd.Stage.Open(sys.argv[1])\nprint(sum(1 for _ in Usd.PrimRange.Stage(s, Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate))))\n";
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(root)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("a count"))
}

/// Issue 3: 16 levels are 589,803 prims, all but 53 of them instance proxies; usd-core 26.11
/// composes them whole (4.9 s of CPU, 100 MB). Copying each prim's maps by composing them with the
/// move to the copy's path cost the square of their pairs, so the work budget cut the
/// stage at 130,411 prims. A copy now shares its source's maps.
#[test]
fn sixteen_levels_of_nested_prototypes_compose_whole() {
    const LEVELS: usize = 16;
    let scene = Scene::new("sixteen", &nested_instances(LEVELS));
    let (layers, root) = scene.load();
    let stage = Stage::compose(&layers, root);
    assert!(stage.errors.is_empty(), "{:?}", stage.errors);
    assert_eq!(stage.prims.len(), prim_count(LEVELS));
    let deepest = format!("/Top{}/Leaf", "/B".repeat(LEVELS));
    assert_eq!(
        stage.prims.last().map(|p| p.path.to_string()),
        Some(deepest)
    );
    match usd_core_prim_count(&scene.root()) {
        Ok(count) => assert_eq!(count, prim_count(LEVELS), "usd-core's count"),
        Err(why) => cross_check::skip("nested prototypes against usd-core", &why),
    }
}

/// Issue 3: seed 647 of the all-arcs campaign (`tools/compose_fuzz.py`, kept in
/// tests/data) searches one index of 1,677 nodes for variant selections about 40,000
/// times. Charged a unit per node visited, the stage needed 1.1-1.2 * 10^8 units and was
/// cut at 55 of usd-core 26.11's 115 prims; a visit now costs a quarter of a unit, as
/// its instructions do, and the stage takes 3-4 * 10^7.
#[test]
fn seed_647_composes_whole_under_the_default_budget() {
    let root =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/work_budget/seed647/root.usda");
    let mut layers = LayerSet::default();
    let root_layer = layers.load_closure(&root).expect("the layer loads");
    let stage = Stage::compose(&layers, root_layer);
    let capacity =
        (stage.errors.iter()).filter(|e| e.kind == CompositionErrorKind::CapacityExceeded);
    assert_eq!(capacity.count(), 0, "{:?}", stage.errors);
    assert_eq!(stage.prims.len(), 115);
    match usd_core_prim_count(&root) {
        Ok(count) => assert_eq!(count, 115, "usd-core's count"),
        Err(why) => cross_check::skip("seed 647 against usd-core", &why),
    }
}

/// Issue 3 (seed 147 of the all-arcs campaign, which ran past 4 GB once instances'
/// children were composed only for prototypes' sources): the copies of a prototype to its
/// other instances cost work too, and nested prototypes make their number grow
/// exponentially. 12 levels are 36,847 prims from 12 prototypes, each composed once, from
/// `/Top/B`, `/Top/B/B`, ...; every other prim is a copy. Under a budget that covers the
/// prototypes but not the copies, the copying stops with one capacity error, the walk's
/// own prims all kept.
#[test]
fn copies_of_prototypes_count_toward_the_work_budget() {
    let scene = Scene::new("copies", &nested_instances(12));
    let (layers, root) = scene.load();
    let whole = Stage::compose(&layers, root);
    assert_eq!(whole.prims.len(), prim_count(12));
    assert!(whole.errors.is_empty(), "{:?}", whole.errors);
    let stage = Stage::compose_with(Indexer::new(&layers, root).with_work_budget(20_000));
    assert!(stage.prims.len() < 5_000, "{} prims", stage.prims.len());
    let [error] = stage.errors.as_slice() else {
        panic!("one error: {:?}", stage.errors)
    };
    assert_eq!(error.kind, CompositionErrorKind::CapacityExceeded);
    let last_source = format!("/Top{}/Leaf", "/B".repeat(12));
    assert!(
        stage.prim(&last_source).is_some(),
        "{last_source} is composed"
    );
}
