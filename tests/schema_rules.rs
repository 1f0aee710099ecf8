//! The schema rules' suggestions, options and edge cases, beyond what the corpus lines
//! announce: each case is a layer written to a temp folder and checked with every rule.

use std::path::PathBuf;

use luxlint::check::{Located, Options, check_file};
use luxlint::lint::{Config, RuleSettings};

/// Checks `text` as a root layer; returns the diagnostics of `rule`.
fn check_with(name: &str, text: &str, rule: &str, options: &Options) -> Vec<Located> {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("luxlint-schema-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let root = dir.join("root.usda");
    std::fs::write(&root, text).expect("write layer");
    let report = check_file(&root, options);
    let _ = std::fs::remove_dir_all(&dir);
    report
        .diagnostics
        .iter()
        .filter(|d| d.rule == rule)
        .cloned()
        .collect()
}

fn check(name: &str, text: &str, rule: &str) -> Vec<Located> {
    check_with(name, text, rule, &Options::default())
}

fn helps(diagnostics: &[Located]) -> Vec<String> {
    diagnostics
        .iter()
        .map(|d| d.help.as_deref().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn unknown_light_types_name_the_type_to_use() {
    let layer = "#usda 1.0\n\
def Rectlight \"A\"\n{\n}\n\
def SpotLight \"B\"\n{\n}\n\
def UsdLuxDiskLight \"C\"\n{\n}\n\
def RéctLight \"D\"\n{\n}\n\
def directionallight \"E\"\n{\n}\n";
    let found = check("types", layer, "unknown-light-type");
    let helps = helps(&found);
    assert_eq!(found.len(), 5, "{helps:?}");
    assert!(
        helps[0].starts_with("did you mean `RectLight`?"),
        "{}",
        helps[0]
    );
    assert!(
        helps[1].starts_with("use `SphereLight` with ShapingAPI"),
        "{}",
        helps[1]
    );
    assert!(
        helps[2].starts_with("did you mean `DiskLight`?"),
        "{}",
        helps[2]
    );
    assert!(
        helps[3].starts_with("did you mean `RectLight`?"),
        "{}",
        helps[3]
    );
    assert!(
        helps[4].starts_with("did you mean `DistantLight`?"),
        "{}",
        helps[4]
    );
}

#[test]
fn far_types_and_huge_names_are_left_alone() {
    let huge = "L".repeat(100_000);
    let layer = format!(
        "#usda 1.0\ndef {huge} \"A\"\n{{\n}}\ndef PxrDomeLight \"B\"\n{{\n}}\ndef Mesh \"C\"\n{{\n}}\nover Rectlight \"D\"\n{{\n}}\n"
    );
    assert!(check("far", &layer, "unknown-light-type").is_empty());
}

#[test]
fn token_arrays_check_every_element_and_allow_the_empty_token_when_listed() {
    let layer = "#usda 1.0\n\
def RenderSettings \"Settings\"\n{\n\
    uniform token[] materialBindingPurposes = [\"full\", \"\", \"previw\"]\n}\n\
def DomeLight \"Sky\"\n{\n\
    token inputs:texture:format = \"\"\n}\n";
    let found = check("arrays", layer, "invalid-token");
    let messages: Vec<&str> = found.iter().map(|d| &*d.message).collect();
    assert_eq!(
        messages,
        [
            "`previw` is not an allowed token of `materialBindingPurposes`",
            "`` is not an allowed token of `inputs:texture:format`",
        ]
    );
    assert!(helps(&found)[0].starts_with("did you mean `preview`?"));
}

#[test]
fn shadowed_tokens_are_not_reported() {
    // A stronger default hides weaker time samples at every time; a stronger time sample
    // hides a weaker default at numeric times but not the default itself.
    let root = "#usda 1.0\n\
(\n    subLayers = [@./base.usda@]\n)\n\
over \"Sky\"\n{\n    token inputs:texture:format = \"latlong\"\n}\n\
over \"Studio\"\n{\n    token inputs:texture:format.timeSamples = {\n        0: \"angular\",\n    }\n}\n";
    let base = "#usda 1.0\n\
def DomeLight \"Sky\"\n{\n    token inputs:texture:format.timeSamples = {\n        0: \"bogus\",\n    }\n}\n\
def DomeLight \"Studio\"\n{\n    token inputs:texture:format = \"bogus2\"\n}\n";
    let dir = std::env::temp_dir().join(format!("luxlint-schema-{}-shadow", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("root.usda"), root).expect("write root");
    std::fs::write(dir.join("base.usda"), base).expect("write base");
    let report = check_file(&dir.join("root.usda"), &Options::default());
    let _ = std::fs::remove_dir_all(&dir);
    let messages: Vec<&str> = report
        .diagnostics
        .iter()
        .filter(|d| d.rule == "invalid-token")
        .map(|d| &*d.message)
        .collect();
    assert_eq!(
        messages,
        ["`bogus2` is not an allowed token of `inputs:texture:format`"]
    );
}

#[test]
fn unknown_inputs_suggest_the_nearest_defined_one() {
    let layer = "#usda 1.0\n\
def RectLight \"Key\"\n{\n\
    float inputs:intensty = 25\n\
    float inputs:shaping:cone:angel = 30\n\
    float inputs:studio:flicker = 1\n}\n";
    let found = check("inputs", layer, "unknown-light-input");
    assert_eq!(
        helps(&found),
        [
            "did you mean `inputs:intensity`?",
            "did you mean `inputs:shaping:cone:angle`?",
            "no renderer reads it; put renderer-specific inputs in the renderer's namespace (`inputs:ri:studio:flicker`)",
        ]
    );
    let mut config = Config::default();
    let mut settings = RuleSettings::default();
    settings.options.insert(
        "namespaces".to_string(),
        toml::Value::Array(vec![toml::Value::String("studio".to_string())]),
    );
    config
        .rules
        .insert("unknown-light-input".to_string(), settings);
    let options = Options {
        config,
        ..Options::default()
    };
    let found = check_with("inputs-option", layer, "unknown-light-input", &options);
    assert_eq!(found.len(), 2, "the studio namespace is configured");
}

#[test]
fn type_mismatches_list_every_prim_a_shared_spec_affects() {
    let layer = "#usda 1.0\n\
class \"Proto\"\n{\n    def SphereLight \"Bulb\"\n    {\n        double inputs:radius = 0.1\n    }\n}\n\
def Xform \"A\" (\n    instanceable = true\n    inherits = </Proto>\n)\n{\n}\n\
def Xform \"B\" (\n    inherits = </Proto>\n)\n{\n}\n";
    let found = check("shared", layer, "attribute-type-mismatch");
    assert_eq!(found.len(), 1);
    let prims = &found[0].data.as_ref().expect("data").value()["prims"];
    assert_eq!(prims, &serde_json::json!(["/A/Bulb", "/B/Bulb"]));
}

#[test]
fn instance_proxies_the_validators_walk_never_reaches_are_not_judged() {
    // usd-core: `/World/Hidden/Old` is an instance proxy with IsDefined() true (from its
    // prototype), but `/World` is an `over`, so `Usd.PrimRange` with the default predicate
    // stops there; it visits only `/Shown` and `/Shown/Old`.
    let scene = r#"#usda 1.0
class Scope "HiddenProto"
{
    def GeometryLight "Old"
    {
    }
}

class Scope "ShownProto"
{
    def GeometryLight "Old"
    {
    }
}

over "World"
{
    def Xform "Hidden" (
        instanceable = true
        references = </HiddenProto>
    )
    {
    }
}

def Xform "Shown" (
    instanceable = true
    references = </ShownProto>
)
{
}
"#;
    let found = check("unreached-proxy", scene, "deprecated-schema");
    let lines: Vec<u32> = found.iter().map(|d| d.position.line).collect();
    assert_eq!(
        lines,
        [11],
        "only the proxy under the defined `/Shown`: {found:?}"
    );
}
