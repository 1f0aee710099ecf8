//! Edge values for the light rules that the corpus cannot hold without tripping other
//! rules (non-finite values): what redundant-fallback and the material-sync rules do with
//! nan, inf, huge and tiny numbers, signed zero, float rounding and time samples.

use luxlint::check::{Options, check_file};

/// The (line, rule, message) of every diagnostic of `rules` for a one-file layer.
fn diagnostics(case: &str, text: &str, rules: &[&str]) -> Vec<(u32, String, String)> {
    let dir = std::env::temp_dir().join(format!(
        "luxlint-light-extremes-{}-{case}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let root = dir.join("root.usda");
    std::fs::write(&root, text).expect("written");
    let report = check_file(&root, &Options::default());
    let _ = std::fs::remove_dir_all(&dir);
    report
        .diagnostics
        .iter()
        .filter(|d| rules.contains(&d.rule))
        .map(|d| (d.position.line, d.rule.to_string(), d.message.to_string()))
        .collect()
}

#[test]
fn redundant_fallback_compares_values_at_the_attributes_precision() {
    let text = "#usda 1.0
def DistantLight \"A\"
{
    float inputs:intensity = 50000.001
}
def DistantLight \"B\"
{
    float inputs:intensity = nan
}
def DistantLight \"C\"
{
    float inputs:intensity = inf
}
def DistantLight \"D\"
{
    float inputs:intensity = 3.5e38
}
def SphereLight \"E\"
{
    float inputs:exposure = -0
}
def SphereLight \"F\"
{
    float inputs:exposure = 1e-46
}
def SphereLight \"G\"
{
    float inputs:exposure = 1e-30
}
def SphereLight \"H\"
{
    double inputs:exposure = 0
}
";
    let found = diagnostics("precision", text, &["redundant-fallback"]);
    let lines: Vec<u32> = found.iter().map(|(line, _, _)| *line).collect();
    // 50000.001 is 50000 as a float; -0 equals 0; 1e-46 underflows to 0 in a float.
    // nan equals nothing, inf and 3.5e38 (inf as a float) are not 50000, 1e-30 is not
    // 0, and a double opinion is another rule's business.
    assert_eq!(lines, vec![4, 20, 24], "{found:?}");
    assert!(
        found[0]
            .2
            .contains("authored as 50000.001, the DistantLight fallback")
    );
}

#[test]
fn material_sync_judges_every_time_sample() {
    let text = "#usda 1.0
def RectLight \"Softbox\"
{
    uniform token light:materialSyncMode.timeSamples = {
        0: \"noMaterialResponse\",
        24: \"independent\",
    }
}
def Mesh \"Sign\" (
    prepend apiSchemas = [\"MeshLightAPI\"]
)
{
    uniform token light:materialSyncMode = \"noMaterialResponse\"
    uniform token light:materialSyncMode.timeSamples = {
        0: \"noMaterialResponse\",
        24: \"materialGlowTintsLight\",
    }
}
";
    let found = diagnostics(
        "samples",
        text,
        &["material-sync-ignored", "material-sync-without-material"],
    );
    let summary: Vec<(u32, &str)> = found.iter().map(|(l, r, _)| (*l, r.as_str())).collect();
    assert_eq!(
        summary,
        vec![
            (5, "material-sync-ignored"),
            (6, "material-sync-ignored"),
            (16, "material-sync-without-material"),
        ],
        "{found:?}"
    );
}

#[test]
fn a_nearer_broken_binding_hides_an_ancestors_material() {
    let text = "#usda 1.0
def Material \"Glow\"
{
}
def Xform \"Group\"
{
    rel material:binding = </Glow>
    def Mesh \"Lit\" (
        prepend apiSchemas = [\"MeshLightAPI\"]
    )
    {
    }
    def Mesh \"Broken\" (
        prepend apiSchemas = [\"MeshLightAPI\"]
    )
    {
        rel material:binding = </Nowhere>
    }
    def Mesh \"TwoTargets\" (
        prepend apiSchemas = [\"MeshLightAPI\"]
    )
    {
        rel material:binding = [</Nowhere>, </Glow>]
    }
}
def Xform \"Strong\"
{
    rel material:binding = </Nowhere> (
        bindMaterialAs = \"strongerThanDescendants\"
    )
    def Mesh \"Overruled\" (
        prepend apiSchemas = [\"MeshLightAPI\"]
    )
    {
        rel material:binding = </Glow>
    }
}
def Mesh \"ByCollection\" (
    prepend apiSchemas = [\"MeshLightAPI\"]
)
{
    rel material:binding:collection:set = [</ByCollection.collection:set>, </Glow>]
}
";
    let found = diagnostics("bindings", text, &["material-sync-without-material"]);
    let lines: Vec<u32> = found.iter().map(|(line, _, _)| *line).collect();
    // Broken (line 14) and Overruled (line 32) resolve to no Material, as usd-core's
    // ComputeBoundMaterial does; TwoTargets is not a direct binding and inherits /Glow;
    // a collection binding is not resolved, so ByCollection is left alone.
    assert_eq!(lines, vec![14, 32], "{found:?}");
}
