//! legacy-input-name's fix through the real fix path (`fix::plan` + `fix::apply` on temp
//! copies): the resulting files are compared byte for byte.

use std::path::{Path, PathBuf};

use luxlint::check::{Job, Options, check_files};
use luxlint::fix::{FixMode, apply, plan};

const RULE: &str = "legacy-input-name";

/// Writes `files` into a fresh temp folder; returns it and the first file's path.
fn write(name: &str, files: &[(&str, &str)]) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("luxlint-legacy-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (file, text) in files {
        std::fs::write(dir.join(file), text).expect("write layer");
    }
    let root = dir.join(files[0].0);
    (dir, root)
}

/// Runs `check --fix` (with or without unsafe fixes) on `root`; returns how many
/// legacy-input-name diagnostics offered a fix of each kind before fixing.
fn fix(root: &Path, unsafe_fixes: bool) -> (usize, usize) {
    fix_all(&[root.to_path_buf()], unsafe_fixes)
}

/// `check --fix` on several root layers at once.
fn fix_all(roots: &[std::path::PathBuf], unsafe_fixes: bool) -> (usize, usize) {
    let options = Options::default();
    let roots = roots.to_vec();
    let reports = check_files(&roots, &options);
    let legacy: Vec<_> = reports
        .iter()
        .flat_map(|r| &r.diagnostics)
        .filter(|d| d.rule == RULE)
        .collect();
    let with = |kind: luxlint::lint::FixAvailability| {
        legacy
            .iter()
            .filter(|d| d.fix.as_ref().is_some_and(|f| f.applicability == kind))
            .count()
    };
    let counts = (
        with(luxlint::lint::FixAvailability::Safe),
        with(luxlint::lint::FixAvailability::Unsafe),
    );
    let mode = FixMode { unsafe_fixes };
    let mut plans = plan(&reports, mode);
    let jobs: Vec<Job> = roots
        .iter()
        .map(|path| Job {
            path,
            options: &options,
        })
        .collect();
    apply(&mut plans, &reports, &jobs);
    for p in &plans {
        assert!(p.refused.is_none(), "{}: {:?}", p.path.display(), p.refused);
    }
    counts
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).expect("read back")
}

#[test]
fn safe_renames_change_only_the_names() {
    let layer = "#usda 1.0\n\
def SphereLight \"Bulb\"\n\
{\n\
    float intensity = 40\n\
    color3f color = (1, 0.8, 0.6) (\n\
        doc = \"warm\"\n\
    )\n\
    custom float   radius=0.2\n\
    float glow = 1\n\
}\n";
    let (dir, root) = write("safe", &[("root.usda", layer)]);
    assert_eq!(fix(&root, false), (3, 0));
    let expected = "#usda 1.0\n\
def SphereLight \"Bulb\"\n\
{\n\
    float inputs:intensity = 40\n\
    color3f inputs:color = (1, 0.8, 0.6) (\n\
        doc = \"warm\"\n\
    )\n\
    custom float   inputs:radius=0.2\n\
    float glow = 1\n\
}\n";
    assert_eq!(read(&root), expected);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_spec_authoring_both_names_or_several_statements_gets_no_fix() {
    let layer = "#usda 1.0\n\
def DiskLight \"Spot\"\n\
{\n\
    float intensity = 6\n\
    float inputs:intensity = 8\n\
    float exposure = 1\n\
    float exposure.timeSamples = {\n\
        0: 1,\n\
    }\n\
}\n";
    let (dir, root) = write("none", &[("root.usda", layer)]);
    assert_eq!(fix(&root, true), (0, 0));
    assert_eq!(read(&root), layer);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn another_layer_authoring_the_new_name_makes_the_fix_unsafe() {
    let root_layer = "#usda 1.0\n\
(\n\
    subLayers = [@./base.usda@]\n\
)\n\
over \"Key\"\n\
{\n\
    float inputs:intensity = 8\n\
}\n";
    let base = "#usda 1.0\n\
def RectLight \"Key\"\n\
{\n\
    float intensity = 6\n\
}\n";
    let (dir, root) = write("unsafe", &[("root.usda", root_layer), ("base.usda", base)]);
    assert_eq!(fix(&root, false), (0, 1));
    assert_eq!(read(&dir.join("base.usda")), base, "safe mode leaves it");
    // luxlint only edits layers it was asked to check: base.usda must be named too.
    fix(&root, true);
    assert_eq!(
        read(&dir.join("base.usda")),
        base,
        "an unchecked layer is left alone"
    );
    fix_all(&[root.clone(), dir.join("base.usda")], true);
    assert_eq!(
        read(&dir.join("base.usda")),
        base.replace("float intensity", "float inputs:intensity")
    );
    assert_eq!(read(&root), root_layer);
    let _ = std::fs::remove_dir_all(dir);
}
