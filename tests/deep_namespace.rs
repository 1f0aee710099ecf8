//! Deep namespace composes as usd-core composes it: the same prims (their count and the
//! last one `Usd.PrimRange` walks), for chains of nested prims as deep as usd-core reads
//! them plainly, and below a reference, an inherit, a variant, a reference to another
//! file and a payload. Each answer is usd-core's on the same layer (`python3` with `pxr`;
//! skipped with a reason without).

#[path = "support/cross_check.rs"]
mod cross_check;
use std::path::{Path, PathBuf};
use std::process::Command;

use luxlint::compose::{LayerSet, Stage};

/// Levels of a plain chain: past the 2 * 10^4 at which luxlint once cut the stage as
/// runaway composition, where usd-core composes every prim.
const PLAIN_LEVELS: usize = 30_000;
/// Levels below an arc: every prim there is indexed with the arc's node. Past the
/// 1.4 * 10^4 at which luxlint once cut the stage as runaway composition (the node's path
/// a string, each level cost its depth), where usd-core composes every prim.
const ARC_LEVELS: usize = 16_000;

/// `levels` nested prims `P0/P1/...` around `inner`.
fn chain(levels: usize, inner: &str) -> String {
    let mut text = String::new();
    for i in 0..levels {
        text.push_str(&format!("def Xform \"P{i}\" {{\n"));
    }
    text.push_str(inner);
    text.push_str(&"}\n".repeat(levels));
    text
}

/// The scenes: a name, the layer's text and the text of `lib.usda` beside it, if any.
fn scenes() -> Vec<(&'static str, String, Option<String>)> {
    let light = "def SphereLight \"L\"\n{\nfloat inputs:intensity = 2\n}\n";
    // The light at the bottom has an arc of its own: its index is built below a plain
    // chain, and it gains the referenced child.
    let referencing = "def SphereLight \"L\" (\n    references = </Lib/Light>\n)\n{\n}\n";
    let lib = "def \"Lib\"\n{\ndef SphereLight \"Light\"\n{\ndef \"Filter\"\n{\n}\n}\n}\n";
    let chain_file = format!(
        "#usda 1.0\ndef \"Chain\"\n{{\n{}}}\n",
        chain(ARC_LEVELS, light)
    );
    let across_file = |arc: &str| {
        format!("#usda 1.0\ndef \"Root\" (\n    {arc} = @./lib.usda@</Chain>\n)\n{{\n}}\n")
    };
    let scenes = vec![
        (
            "plain",
            format!("#usda 1.0\n{}", chain(PLAIN_LEVELS, light)),
        ),
        (
            "plain-then-arc",
            format!("#usda 1.0\n{lib}{}", chain(PLAIN_LEVELS, referencing)),
        ),
        (
            "reference",
            format!(
                "#usda 1.0\ndef \"Chain\"\n{{\n{}}}\ndef \"Root\" (\n    references = </Chain>\n)\n{{\n}}\n",
                chain(ARC_LEVELS, light)
            ),
        ),
        (
            "inherit",
            format!(
                "#usda 1.0\nclass \"_cls\"\n{{\n{}}}\ndef \"Root\" (\n    inherits = </_cls>\n)\n{{\n}}\n",
                chain(ARC_LEVELS, light)
            ),
        ),
        (
            "variant",
            format!(
                "#usda 1.0\ndef \"Root\" (\n    variants = {{\n        string v = \"a\"\n    }}\n    prepend variantSets = \"v\"\n)\n{{\n    variantSet \"v\" = {{\n        \"a\" {{\n{}        }}\n    }}\n}}\n",
                chain(ARC_LEVELS, light)
            ),
        ),
    ];
    let mut scenes: Vec<_> = scenes.into_iter().map(|(n, t)| (n, t, None)).collect();
    scenes.push((
        "external",
        across_file("references"),
        Some(chain_file.clone()),
    ));
    scenes.push(("payload", across_file("payload"), Some(chain_file)));
    scenes
}

/// usd-core's prim count and last prim path (`Usd.PrimRange.AllPrims`, the pseudo-root
/// left out) for each file, or None without `pxr`.
fn usd_core_answers(files: &[PathBuf]) -> Option<Vec<(usize, String)>> {
    let script = "import sys\nfrom pxr import Usd\nfor f in sys.argv[1:]:\n    s = Usd.Stage.Open(f)\n    prims = list(Usd.PrimRange.AllPrims(s.GetPseudoRoot()))[1:]\n    print(len(prims), prims[-1].GetPath())\n";
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(files)
        .output()
        .ok()?;
    if !out.status.success() {
        let error = String::from_utf8_lossy(&out.stderr);
        assert!(error.contains("pxr"), "usd-core failed: {error}");
        return None;
    }
    let answers = String::from_utf8(out.stdout).expect("UTF-8");
    let answers = answers.lines().map(|line| {
        let (count, last) = line.split_once(' ').expect("a count and a path");
        (count.parse().expect("a count"), last.to_string())
    });
    Some(answers.collect())
}

fn luxlint_answer(file: &Path) -> (usize, String, usize) {
    let mut layers = LayerSet::default();
    let root = layers.load_closure(file).expect("the layer loads");
    let stage = Stage::compose(&layers, root);
    let last = stage
        .prims
        .last()
        .map_or(String::new(), |p| p.path.to_string());
    (stage.prims.len(), last, stage.errors.len())
}

#[test]
fn deep_namespace_composes_as_usd_core_composes_it() {
    let dir = std::env::temp_dir().join(format!("luxlint-deep-ns-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let mut files = Vec::new();
    for (name, text, lib) in scenes() {
        let scene = dir.join(name);
        std::fs::create_dir_all(&scene).expect("a scene directory");
        let file = scene.join("root.usda");
        std::fs::write(&file, text).expect("write a layer");
        if let Some(lib) = lib {
            std::fs::write(scene.join("lib.usda"), lib).expect("write a layer");
        }
        files.push(file);
    }
    let Some(answers) = usd_core_answers(&files) else {
        let _ = std::fs::remove_dir_all(&dir);
        cross_check::skip(
            "deep namespace against usd-core",
            "python3 cannot import pxr",
        );
        return;
    };
    // Composition recurses per level: on the stack the CLI gives its workers.
    let ours = std::thread::Builder::new()
        .stack_size(luxlint::lint::WORKER_STACK_BYTES)
        .spawn(move || files.iter().map(|f| luxlint_answer(f)).collect::<Vec<_>>())
        .expect("a thread")
        .join()
        .expect("no panic or overflow");
    let _ = std::fs::remove_dir_all(&dir);
    for (((name, _, _), theirs), (count, last, errors)) in scenes().iter().zip(answers).zip(ours) {
        assert_eq!(errors, 0, "{name}: no composition error");
        assert_eq!(count, theirs.0, "{name}: prims");
        assert_eq!(last, theirs.1, "{name}: the last prim");
    }
}
