//! Emission rules beyond their doc examples: options, the numbers diagnostics carry,
//! which opinion and which time sample they judge through composition, and extremes.
//! Expected numbers are worked out here from the inputs (f32 rounding included), not
//! taken from luxlint's output.

use std::path::{Path, PathBuf};

use luxlint::check::{Located, Options, check_file};
use luxlint::lint::Config;

/// Writes the files into a fresh temp folder and checks the first one.
fn check(name: &str, files: &[(&str, &str)], config: &str) -> Vec<Located> {
    let dir = std::env::temp_dir().join(format!("luxlint-emission-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (file, text) in files {
        let path = dir.join(file);
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("temp folder");
        std::fs::write(&path, text).expect("write layer");
    }
    let config = Config::parse(config, &dir).expect("valid config");
    let options = Options {
        config,
        ..Options::default()
    };
    let report = check_file(&dir.join(files[0].0), &options);
    let _ = std::fs::remove_dir_all(&dir);
    report.diagnostics.iter().cloned().collect()
}

fn of<'a>(diagnostics: &'a [Located], rule: &str) -> Vec<&'a Located> {
    diagnostics.iter().filter(|d| d.rule == rule).collect()
}

fn number(value: &serde_json::Value) -> f64 {
    match value {
        serde_json::Value::String(s) => s.parse().unwrap_or(f64::NAN),
        other => other.as_f64().unwrap_or(f64::NAN),
    }
}

const PLAIN: &str = "#usda 1.0
def SphereLight \"Bulb\"
{
    float inputs:intensity = 60
    float inputs:exposure = 3
}
";

#[test]
fn plausible_range_options_move_the_bounds() {
    // 60 · 2^3 = 480 nits: inside the default range, above a max-nits of 100.
    assert!(
        of(
            &check("default-range", &[("root.usda", PLAIN)], ""),
            "emission-out-of-range"
        )
        .is_empty()
    );
    let config = "[rules.emission-out-of-range]\nmax-nits = 100\n";
    let found = check("max-nits", &[("root.usda", PLAIN)], config);
    let found = of(&found, "emission-out-of-range");
    assert_eq!(found.len(), 1, "{found:?}");
    let data = found[0].data.as_ref().expect("numbers").value();
    assert_eq!(number(&data["luminance"]), 480.0);
    assert_eq!(number(&data["maxNits"]), 100.0);
    assert_eq!(data["factor"], "inputs:intensity");
    assert_eq!(found[0].position.line, 4, "points at the intensity");
    // An integer min-nits works as well as a float one.
    let config = "[rules.emission-out-of-range]\nmin-nits = 1000\n";
    let found = check("min-nits", &[("root.usda", PLAIN)], config);
    assert_eq!(of(&found, "emission-out-of-range").len(), 1);
}

#[test]
fn overflow_data_carries_the_log2_product() {
    let layer = "#usda 1.0
def SphereLight \"Sun\"
{
    float inputs:intensity = 1e30
    float inputs:exposure = 200
}
";
    let found = check("overflow", &[("root.usda", layer)], "");
    let found = of(&found, "non-finite-emission");
    assert_eq!(found.len(), 1, "{found:?}");
    let data = found[0].data.as_ref().expect("numbers").value();
    // The f32 nearest 1e30, times 2^200: finite in f64, infinite in f32.
    let expected = f64::from(1e30f32).log2() + 200.0;
    for channel in 0..3 {
        assert!((number(&data["log2"][channel]) - expected).abs() < 1e-12);
        assert_eq!(
            number(&data["rgb"][channel]),
            f64::from(1e30f32) * 2f64.powi(200)
        );
    }
    assert_eq!(data["factor"], "inputs:exposure");
}

#[test]
fn stronger_default_hides_weaker_samples_and_offsets_map_sample_times() {
    let root = "#usda 1.0
(
    subLayers = [
        @./anim.usda@ (offset = 100; scale = 2)
    ]
)
over \"Lamp\"
{
    float inputs:intensity = 5
}
";
    let anim = "#usda 1.0
def SphereLight \"Lamp\"
{
    float inputs:intensity.timeSamples = {
        0: -1,
    }
    color3f inputs:color.timeSamples = {
        0: (1, 1, 1),
        3: (1, -2, 1),
    }
}
";
    let found = check(
        "composition",
        &[("root.usda", root), ("anim.usda", anim)],
        "",
    );
    let negative = of(&found, "negative-emission");
    // The root's default intensity wins at every time: the weaker -1 sample is never
    // used. The colour sample at layer time 3 is stage time 3 * 2 + 100.
    assert_eq!(negative.len(), 1, "{negative:?}");
    assert!(
        negative[0].message.contains("at time 106"),
        "{}",
        negative[0].message
    );
    assert!(negative[0].position.file.ends_with("anim.usda"));
    assert_eq!(negative[0].position.line, 9);
}

#[test]
fn interpolated_inputs_are_judged_at_the_union_of_sample_times() {
    // Intensity falls linearly from 1 to 0 over [0, 10]; exposure is sampled at 10
    // only. At time 10 the intensity sample is 0: zero emission, reported there.
    let layer = "#usda 1.0
def SphereLight \"Fade\"
{
    float inputs:intensity.timeSamples = {
        0: 1,
        10: 0,
    }
    float inputs:exposure.timeSamples = {
        5: -160,
    }
}
";
    let found = check("union", &[("root.usda", layer)], "");
    let zero = of(&found, "zero-emission");
    // Before its only sample the exposure holds -160: at time 0, 2^-160 underflows,
    // blamed on the exposure sample (line 9; time 5 points there too and is not
    // repeated). At 10 the intensity sample (line 6) is 0.
    let lines: Vec<u32> = zero.iter().map(|d| d.position.line).collect();
    assert_eq!(lines, [6, 9], "{zero:?}");
    assert!(
        zero[0].message.ends_with("is 0 at time 10"),
        "{}",
        zero[0].message
    );
    assert!(zero[1].message.contains("2^-160"), "{}", zero[1].message);
    assert!(
        zero[1].message.ends_with("at time 0"),
        "{}",
        zero[1].message
    );

    // Between the samples the intensity interpolates: 0.5 at time 5, so 2^-161.
    let dir = std::env::temp_dir().join(format!("luxlint-emission-lerp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp folder");
    let path = dir.join("root.usda");
    std::fs::write(&path, layer).expect("write layer");
    let mut layers = luxlint::compose::LayerSet::default();
    let root = layers.load_closure(&path).expect("loads");
    let stage = luxlint::compose::Stage::compose(&layers, root);
    let registry = luxlint::schema::SchemaRegistry::get();
    let prim = &stage.prims[0];
    let definition = registry.definition(prim.schema_type, &prim.api_schemas);
    let family = luxlint::facts::light_emission::Family::of(&definition);
    let all = luxlint::facts::light_emission::evaluations(&stage, registry, 0, &definition, family);
    let _ = std::fs::remove_dir_all(&dir);
    let times: Vec<Option<f64>> = all.iter().map(|e| e.inputs.time.stage_time()).collect();
    assert_eq!(times, [None, Some(0.0), Some(5.0), Some(10.0)]);
    let at_five = &all[2];
    assert_eq!(at_five.inputs.intensity.value, 0.5);
    assert!(
        at_five
            .inputs
            .intensity
            .source
            .is_some_and(|s| s.interpolated)
    );
    let emission = at_five.emission.as_ref().expect("no mesh");
    assert_eq!(emission.log2, [-161.0; 3]);
    // The default time reads no samples: the fallbacks give 1 nit.
    assert_eq!(all[0].emission.as_ref().expect("no mesh").rgb, [1.0; 3]);
}

#[test]
fn half_and_double_literals_overflow_at_their_own_width() {
    // usd-core rounds a half at 65520 to inf; a double holds 1e300.
    let layer = "#usda 1.0
def SphereLight \"Bulb\"
{
    half inputs:intensity = 65520
    double inputs:exposure = 1e300
}
";
    let found = check("widths", &[("root.usda", layer)], "");
    let values = of(&found, "non-finite-value");
    assert_eq!(values.len(), 1, "{values:?}");
    assert!(
        values[0].message.contains("overflows half"),
        "{}",
        values[0].message
    );
}

#[test]
fn a_non_finite_sample_behind_a_finite_default_is_found() {
    // The default is finite; one sample is inf and one vector sample overflows float.
    let layer = "#usda 1.0
def SphereLight \"Bulb\"
{
    float inputs:intensity = 10
    float inputs:intensity.timeSamples = {
        1: 10,
        2: inf,
    }
    color3f inputs:color.timeSamples = {
        1: (1, 3.5e38, 1),
    }
}
";
    let found = check("samples", &[("root.usda", layer)], "");
    let values = of(&found, "non-finite-value");
    let messages: Vec<&str> = values.iter().map(|d| &*d.message).collect();
    assert_eq!(values.len(), 2, "{messages:?}");
    assert!(messages[0].ends_with("at time 2"), "{messages:?}");
    assert!(messages[1].contains("overflows float"), "{messages:?}");
}

#[test]
fn dump_writes_non_finite_emission_as_strings() {
    let dir = std::env::temp_dir().join(format!("luxlint-emission-dump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp folder");
    let path: PathBuf = dir.join("root.usda");
    let layer = "#usda 1.0
def SphereLight \"Hot\"
{
    float inputs:intensity = inf
}
def RectLight \"Void\"
{
    bool inputs:normalize = true
    float inputs:intensity = 0
    float inputs:width = 0
}
";
    std::fs::write(&path, layer).expect("write layer");
    let record = luxlint::dump::stage_record(Path::new(&path));
    let _ = std::fs::remove_dir_all(&dir);
    let lights = record["lights"].as_array().expect("lights");
    assert_eq!(lights[0]["emission"]["rgb"][0], "inf");
    assert_eq!(lights[0]["emission"]["sizeFactor"], 1.0);
    // 0 / 0 under normalize: nan, with a size factor of exactly 0.
    assert_eq!(lights[1]["emission"]["rgb"][0], "nan");
    assert_eq!(lights[1]["emission"]["sizeFactor"], 0.0);
    assert_eq!(lights[1]["emission"]["log2"][0], "nan");
}
