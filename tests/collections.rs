//! Collection membership against usd-core: for every light and light filter of every
//! layer in `corpus/` and `../shared/conformance/layers`, and of a seeded stress set of
//! random stages, `luxlint dump`'s `collections` must equal what
//! `Usd.CollectionAPI.ComputeIncludedPaths` returns (`tools/collections_oracle.py`).
//! Skips, saying why, when python3 with pxr or the shared folder is absent.

#[path = "support/beyond_usd_core.rs"]
mod beyond_usd_core;
#[path = "support/cross_check.rs"]
mod cross_check;
#[path = "support/json_oracle.rs"]
mod json_oracle;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

/// Runs the oracle, or explains why it cannot.
fn oracle(args: &[String]) -> Result<Vec<Value>, String> {
    json_oracle::run("collections_oracle.py", args)
}

/// path -> collection name -> included paths, for one list of a stage record.
type Members = BTreeMap<String, Value>;

fn members(list: &Value) -> Members {
    list.as_array()
        .into_iter()
        .flatten()
        .map(|entry| {
            (
                entry["path"].as_str().unwrap_or_default().to_owned(),
                entry["collections"].clone(),
            )
        })
        .collect()
}

/// Compares luxlint's dump of `file` with the oracle's record; returns differences.
fn compare(file: &Path, expected: &Value) -> Vec<String> {
    let actual = luxlint::dump::stage_record(file);
    let mut out = Vec::new();
    for list in ["lights", "lightFilters"] {
        let (want, got) = (members(&expected[list]), members(&actual[list]));
        if want.keys().ne(got.keys()) {
            out.push(format!(
                "{}: {list} are {:?}, usd-core has {:?}",
                file.display(),
                got.keys().collect::<Vec<_>>(),
                want.keys().collect::<Vec<_>>()
            ));
            continue;
        }
        for (path, collections) in &want {
            let ours = &got[path];
            let names = collections.as_object().into_iter().flatten();
            for (name, paths) in names {
                if &ours[name] != paths {
                    out.push(format!(
                        "{}: {path}.collection:{name} is {}, usd-core has {paths}",
                        file.display(),
                        ours[name]
                    ));
                }
            }
            let count = |v: &Value| v.as_object().map_or(0, |m| m.len());
            if count(ours) != count(collections) {
                out.push(format!(
                    "{}: {path} has collections {ours}, usd-core has {collections}",
                    file.display()
                ));
            }
        }
    }
    out
}

fn layer_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            layer_files(&path, out);
        } else if path
            .extension()
            .is_some_and(|ext| ext == "usda" || ext == "usd")
        {
            out.push(path);
        }
    }
}

fn check_records(records: &[Value]) -> (usize, usize, Vec<String>) {
    let (mut stages, mut collections) = (0, 0);
    let mut failures = Vec::new();
    for record in records {
        if record["opens"] != Value::Bool(true) {
            continue;
        }
        stages += 1;
        for list in ["lights", "lightFilters"] {
            for entry in record[list].as_array().into_iter().flatten() {
                collections += entry["collections"].as_object().map_or(0, |m| m.len());
            }
        }
        let file = PathBuf::from(record["file"].as_str().unwrap_or_default());
        failures.extend(compare(&file, record));
    }
    (stages, collections, failures)
}

fn report(what: &str, stages: usize, collections: usize, failures: &[String]) {
    eprintln!("{what}: {collections} collections on {stages} stages compared");
    for failure in failures.iter().take(30) {
        eprintln!("  {failure}");
    }
}

#[test]
fn membership_agrees_with_usd_core_on_corpus_and_conformance_layers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    layer_files(&root.join("corpus"), &mut files);
    let shared = root.join("../shared/conformance/layers");
    if shared.is_dir() {
        layer_files(&shared, &mut files);
    } else {
        eprintln!("skipping ../shared/conformance/layers: the folder is absent");
    }
    files.sort();
    let files = beyond_usd_core::composable_by_usd_core(files);
    let mut args = vec!["files".to_owned()];
    args.extend(files.iter().map(|f| f.display().to_string()));
    let records = match oracle(&args) {
        Ok(records) => records,
        Err(reason) => {
            cross_check::skip("collection agreement", &reason);
            return;
        }
    };
    assert_eq!(records.len(), files.len(), "one oracle record per file");
    let (stages, collections, failures) = check_records(&records);
    report("layers", stages, collections, &failures);
    assert!(collections > 50, "only {collections} collections compared");
    assert!(failures.is_empty(), "{} disagreements", failures.len());
}

#[test]
fn membership_agrees_with_usd_core_on_random_stages() {
    let dir = std::env::temp_dir().join(format!("luxlint-collections-{}", std::process::id()));
    let args: Vec<String> = [
        "stress",
        "--seed",
        "7",
        "--count",
        "400",
        "--dir",
        &dir.display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let records = oracle(&args);
    let outcome = records.map(|records| check_records(&records));
    let _ = std::fs::remove_dir_all(&dir);
    let (stages, collections, failures) = match outcome {
        Ok(outcome) => outcome,
        Err(reason) => {
            cross_check::skip("collection stress agreement", &reason);
            return;
        }
    };
    report("stress", stages, collections, &failures);
    assert!(
        collections > 2000,
        "only {collections} collections compared"
    );
    assert!(failures.is_empty(), "{} disagreements", failures.len());
}

/// Included paths of `/C.collection:x` (or the named collection) for a layer text.
fn included(text: &str, prim: &str, name: &str) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!(
        "luxlint-collections-known-{}-{:x}",
        std::process::id(),
        text.len() * 31 + name.len()
    ));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("root.usda");
    std::fs::write(&path, text).expect("write the layer");
    let mut layers = luxlint::compose::LayerSet::default();
    let root = layers.load_closure(&path).expect("the layer loads");
    let stage = luxlint::compose::Stage::compose(&layers, root);
    let facts = luxlint::facts::collection::CollectionFacts::for_stage(&stage);
    let id = stage.prim_id(prim).expect("the collection's prim exists");
    let paths = facts.included_paths(id, name);
    assert_eq!(
        facts.includes_anything(id, name),
        !paths.is_empty(),
        "includes_anything disagrees with included_paths for {prim}.collection:{name}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    paths
}

/// Lights that author nothing for a collection share one query (their schemas'
/// fallbacks); one that authors a setting must not get the shared answer, whichever
/// is asked first.
#[test]
fn unauthored_and_authored_collections_are_kept_apart() {
    let text = "#usda 1.0\ndef \"W\" {\n def RectLight \"Plain\" {\n }\n def RectLight \"Off\" {\n  uniform bool collection:lightLink:includeRoot = 0\n }\n def RectLight \"Plain2\" {\n }\n}\n";
    let dir =
        std::env::temp_dir().join(format!("luxlint-collections-shared-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("root.usda");
    std::fs::write(&path, text).expect("write the layer");
    let mut layers = luxlint::compose::LayerSet::default();
    let root = layers.load_closure(&path).expect("the layer loads");
    let stage = luxlint::compose::Stage::compose(&layers, root);
    // includeRoot's fallback is 1 for lightLink: the whole stage, the light included
    // (usd-core 26.11 ComputeIncludedPaths gives exactly these).
    let everything = ["/W", "/W/Off", "/W/Plain", "/W/Plain2"];
    // The second order also forgets the caches after each light: answers come back the same.
    for (round, order) in [
        ["/W/Plain", "/W/Off", "/W/Plain2"],
        ["/W/Off", "/W/Plain2", "/W/Plain"],
    ]
    .into_iter()
    .enumerate()
    {
        let facts = luxlint::facts::collection::CollectionFacts::for_stage(&stage);
        for light in order {
            if round == 1 {
                facts.forget_cached();
            }
            let id = stage.prim_id(light).expect("the light exists");
            let paths = facts.included_paths(id, "lightLink");
            if light == "/W/Off" {
                assert!(paths.is_empty(), "{light}: {paths:?}");
                assert!(!facts.includes_anything(id, "lightLink"));
            } else {
                assert_eq!(paths, everything, "{light}");
                assert!(facts.includes_anything(id, "lightLink"));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Answers usd-core 26.11 gave for these layers (recorded from `ComputeIncludedPaths`
/// sessions), so membership stays checked where python3 with pxr is absent.
#[test]
fn membership_matches_recorded_usd_core_answers() {
    let base = |body: &str| {
        format!(
            "#usda 1.0\ndef \"W\" {{\n def \"A\" {{\n  float size\n }}\n def \"B\" {{\n  def \"D\" {{\n  }}\n }}\n}}\n\
             def \"C\" (apiSchemas = [\"CollectionAPI:x\", \"CollectionAPI:y\"]) {{\n{body}\n}}\n"
        )
    };
    let expr = "uniform pathExpression collection:x:membershipExpression = \"/W/A\"";
    let cases: &[(String, &[&str])] = &[
        (base(""), &[]),
        (base(expr), &["/W/A"]),
        (
            base(&format!("{expr}\nrel collection:x:includes = </W/B>")),
            &["/W/B", "/W/B/D"],
        ),
        // A missing target still puts the collection in relationship mode.
        (
            base(&format!("{expr}\nrel collection:x:includes = </Nope>")),
            &[],
        ),
        (
            base(&format!("{expr}\nrel collection:x:includes = None")),
            &["/W/A"],
        ),
        // Excludes alone include nothing: no implicit root in usd-core 26.11.
        (base("rel collection:x:excludes = </W/B>"), &[]),
        (
            base(&format!(
                "{expr}\nuniform bool collection:x:includeRoot = 1"
            )),
            &["/C", "/W", "/W/A", "/W/B", "/W/B/D"],
        ),
        (
            base(&format!(
                "{expr}\nuniform token collection:x:mode = \"relationship\""
            )),
            &[],
        ),
        (
            base(&format!(
                "{expr}\nrel collection:x:includes = </W/B>\nuniform token collection:x:mode = \"expression\""
            )),
            &["/W/A"],
        ),
        // explicitOnly with an expression still evaluates it (unlike the schema doc says).
        (
            base(&format!(
                "{expr}\nuniform token collection:x:expansionRule = \"explicitOnly\""
            )),
            &["/W/A"],
        ),
        (
            base(
                "rel collection:x:includes = </W/B>\nuniform token collection:x:expansionRule = \"bogus\"",
            ),
            &[],
        ),
        (
            base(
                "rel collection:x:includes = </W>\nuniform token collection:x:expansionRule = \"expandPrimsAndProperties\"",
            ),
            &["/W", "/W/A", "/W/A.size", "/W/B", "/W/B/D"],
        ),
        (
            base(
                "rel collection:x:includes = [</C.collection:y>]\nrel collection:x:excludes = </W/B/D>\nrel collection:y:includes = </W>",
            ),
            &["/W", "/W/A", "/W/B"],
        ),
        // An included expression-mode collection brings no rules.
        (
            base(
                "rel collection:x:includes = </C.collection:y>\nuniform pathExpression collection:y:membershipExpression = \"/W/A\"",
            ),
            &[],
        ),
        (
            base(
                "uniform pathExpression collection:x:membershipExpression = \"%:y /W/B\"\nuniform pathExpression collection:y:membershipExpression = \"/W/A\"",
            ),
            &["/W/A", "/W/B"],
        ),
        (
            base(
                "uniform pathExpression collection:x:membershipExpression = \"%:y /W/A\"\nuniform pathExpression collection:y:membershipExpression = \"%:x /W/B\"",
            ),
            &["/W/A", "/W/B"],
        ),
        (
            base("uniform pathExpression collection:x:membershipExpression = \"../W/A\""),
            &["/W/A"],
        ),
        (
            base("uniform string collection:x:membershipExpression = \"/W/A\""),
            &[],
        ),
    ];
    for (text, expected) in cases {
        assert_eq!(included(text, "/C", "x"), *expected, "for\n{text}");
    }
    let light = "#usda 1.0\ndef \"W\" {\n def \"A\" {\n }\n def \"B\" {\n }\n}\n\
                 def SphereLight \"L\" {\n uniform pathExpression collection:lightLink:membershipExpression = \"/W/A\"\n\
                 rel collection:shadowLink:excludes = </W/B>\n uniform bool collection:shadowLink:includeRoot = None\n}\n";
    // includeRoot falls back to true for lightLink, so its expression is ignored; a
    // blocked includeRoot is false (the fallback does not come back).
    assert_eq!(
        included(light, "/L", "lightLink"),
        ["/L", "/W", "/W/A", "/W/B"]
    );
    assert_eq!(included(light, "/L", "shadowLink"), Vec::<String>::new());
}
