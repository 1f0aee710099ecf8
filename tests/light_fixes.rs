//! The safe fixes of api-not-applied and redundant-fallback, through the real fix path
//! (`check_file`, `fix::plan`, `fix::apply` with its re-check) on temp copies: the
//! resulting files must be exactly the hand-written expected text, byte for byte.

use std::path::{Path, PathBuf};

use luxlint::check::{Job, Options, check_files};
use luxlint::fix::{FixMode, apply, plan};

/// Writes `files` (name, text) into a fresh temp folder, checks and fixes every
/// layer, and returns the folder.
fn fix(case: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("luxlint-light-fixes-{}-{case}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().expect("a parent")).expect("temp dir");
        std::fs::write(&path, text).expect("written");
    }
    // As `luxlint check DIR --fix` does: every layer is checked (luxlint edits only
    // layers it was asked to check).
    let roots: Vec<PathBuf> = files.iter().map(|(name, _)| dir.join(name)).collect();
    let options = Options::default();
    let reports = check_files(&roots, &options);
    let mode = FixMode {
        unsafe_fixes: false,
    };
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
        assert!(p.refused.is_none(), "{case}: fix refused: {:?}", p.refused);
    }
    dir
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).expect("readable")
}

#[test]
fn shaping_input_gets_a_new_metadata_block() {
    let dir = fix(
        "new-block",
        &[(
            "root.usda",
            "#usda 1.0\ndef Xform \"Set\"\n{\n    def SphereLight \"Spot\"\n    {\n        float inputs:shaping:cone:angle = 30\n    }\n}\n",
        )],
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\ndef Xform \"Set\"\n{\n    def SphereLight \"Spot\" (\n        prepend apiSchemas = [\"ShapingAPI\"]\n    )\n    {\n        float inputs:shaping:cone:angle = 30\n    }\n}\n"
    );
}

#[test]
fn shadow_input_joins_an_existing_metadata_block() {
    let dir = fix(
        "existing-block",
        &[(
            "root.usda",
            "#usda 1.0\ndef SphereLight \"Key\" (\n    kind = \"component\"\n)\n{\n    color3f inputs:shadow:color = (0.1, 0.1, 0.2)\n}\n",
        )],
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\ndef SphereLight \"Key\" (\n    kind = \"component\"\n    prepend apiSchemas = [\"ShadowAPI\"]\n)\n{\n    color3f inputs:shadow:color = (0.1, 0.1, 0.2)\n}\n"
    );
}

#[test]
fn missing_api_joins_an_existing_prepend_list_once_for_two_inputs() {
    let dir = fix(
        "existing-list",
        &[(
            "root.usda",
            "#usda 1.0\ndef DiskLight \"Key\" (\n    prepend apiSchemas = [\"ShadowAPI\"]\n)\n{\n    float inputs:shaping:cone:angle = 40\n    float inputs:shaping:cone:softness = 0.2\n}\n",
        )],
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\ndef DiskLight \"Key\" (\n    prepend apiSchemas = [\"ShadowAPI\", \"ShapingAPI\"]\n)\n{\n    float inputs:shaping:cone:angle = 40\n    float inputs:shaping:cone:softness = 0.2\n}\n"
    );
}

#[test]
fn the_layer_that_authors_the_input_is_edited() {
    let dir = fix(
        "sublayer",
        &[
            (
                "root.usda",
                "#usda 1.0\n(\n    subLayers = [\n        @./light.usda@\n    ]\n)\nover \"Spot\"\n{\n    float inputs:intensity = 3\n}\n",
            ),
            (
                "light.usda",
                "#usda 1.0\ndef SphereLight \"Spot\" {\n    float inputs:shaping:focus = 2\n}\n",
            ),
        ],
    );
    assert_eq!(
        read(&dir, "light.usda"),
        "#usda 1.0\ndef SphereLight \"Spot\" (\n    prepend apiSchemas = [\"ShapingAPI\"]\n) {\n    float inputs:shaping:focus = 2\n}\n"
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\n(\n    subLayers = [\n        @./light.usda@\n    ]\n)\nover \"Spot\"\n{\n    float inputs:intensity = 3\n}\n"
    );
}

#[test]
fn redundant_fallbacks_lose_their_whole_line_unless_they_carry_more() {
    let dir = fix(
        "redundant",
        &[(
            "root.usda",
            "#usda 1.0\ndef DistantLight \"Sun\"\n{\n    float inputs:angle = 1\n    float inputs:intensity = 50000\n    uniform bool collection:lightLink:includeRoot = 1\n    float inputs:exposure = 0 (\n        doc = \"metadata keeps it\"\n    )\n}\n",
        )],
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\ndef DistantLight \"Sun\"\n{\n    float inputs:angle = 1\n    float inputs:exposure = 0 (\n        doc = \"metadata keeps it\"\n    )\n}\n"
    );
}

#[test]
fn a_fallback_that_overrides_a_weaker_value_is_kept() {
    let root = "#usda 1.0\n(\n    subLayers = [\n        @./base.usda@\n    ]\n)\nover \"Sun\"\n{\n    float inputs:intensity = 50000\n}\n";
    let dir = fix(
        "override",
        &[
            ("root.usda", root),
            (
                "base.usda",
                "#usda 1.0\ndef DistantLight \"Sun\"\n{\n    float inputs:intensity = 2000\n}\n",
            ),
        ],
    );
    assert_eq!(read(&dir, "root.usda"), root);
}

#[test]
fn shaping_and_shadow_inputs_share_one_new_block() {
    let dir = fix(
        "two-apis",
        &[(
            "root.usda",
            "#usda 1.0\ndef SphereLight \"Spot\"\n{\n    float inputs:shaping:cone:angle = 30\n    bool inputs:shadow:enable = 0\n}\n",
        )],
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\ndef SphereLight \"Spot\" (\n    prepend apiSchemas = [\"ShapingAPI\", \"ShadowAPI\"]\n)\n{\n    float inputs:shaping:cone:angle = 30\n    bool inputs:shadow:enable = 0\n}\n"
    );
}

#[test]
fn an_empty_explicit_list_gets_the_entry() {
    let dir = fix(
        "empty-list",
        &[(
            "root.usda",
            "#usda 1.0\ndef SphereLight \"Spot\" (\n    apiSchemas = []\n)\n{\n    float inputs:shaping:focus = 1\n}\n",
        )],
    );
    assert_eq!(
        read(&dir, "root.usda"),
        "#usda 1.0\ndef SphereLight \"Spot\" (\n    apiSchemas = [\"ShapingAPI\"]\n)\n{\n    float inputs:shaping:focus = 1\n}\n"
    );
}
