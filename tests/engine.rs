//! The check / fix machinery through the real pipeline, with test-only rules supplied as
//! `Options::extra_rules` (main has no fixable rule yet; fixable rules from other branches
//! go through exactly this path).

#[path = "support/corpus_layers.rs"]
mod corpus_layers;

use std::path::{Path, PathBuf};

use luxlint::check::{FileStatus, Job, Options, check_file_on, check_files};
use luxlint::compose::LayerId;
use luxlint::fix::{self, FixMode};
use luxlint::lint::{
    Category, Context, Diagnostic, Edit, Fix, FixAvailability, Light, Needs, Rule, RuleMeta,
    Severity,
};
use luxlint::source::Span;

/// Finds the misspelled type `SphereLigth` in the root layer and offers to correct it.
struct TypoRule(&'static RuleMeta, FixAvailability);

static SAFE_META: RuleMeta = RuleMeta {
    id: "test-typo",
    category: Category::Schema,
    severity: Severity::Error,
    fix: FixAvailability::Safe,
    usd_core: None,
    summary: "test-only: a misspelled SphereLight",
    needs: Needs::File,
    options: &[],
    doc: "",
};

static UNSAFE_META: RuleMeta = RuleMeta {
    id: "test-typo-unsafe",
    fix: FixAvailability::Unsafe,
    ..SAFE_META
};

const TYPO: &str = "SphereLigth";

impl Rule for TypoRule {
    fn meta(&self) -> &'static RuleMeta {
        self.0
    }

    /// Looks in every layer of the stage, as a real rule reports where the opinion is.
    fn check(&self, ctx: &Context, out: &mut Vec<Diagnostic>) {
        for (i, loaded) in ctx.stage.layers.layers.iter().enumerate() {
            let layer = LayerId(i as u32);
            for (start, _) in loaded.text.match_indices(TYPO) {
                let span = Span::new(start, start + TYPO.len());
                out.push(
                    Diagnostic::new(self.0, "`SphereLigth` is not a type", layer, span).fix(Fix {
                        applicability: self.1,
                        message: "write SphereLight".to_string(),
                        edits: vec![Edit {
                            layer,
                            span,
                            replacement: "SphereLight".to_string(),
                        }],
                    }),
                );
            }
        }
    }
}

static SAFE: TypoRule = TypoRule(&SAFE_META, FixAvailability::Safe);
static UNSAFE: TypoRule = TypoRule(&UNSAFE_META, FixAvailability::Unsafe);

/// Panics on any layer whose text says so.
struct PanickyRule;

static PANICKY_META: RuleMeta = RuleMeta {
    id: "test-panicky",
    ..SAFE_META
};

impl Rule for PanickyRule {
    fn meta(&self) -> &'static RuleMeta {
        &PANICKY_META
    }

    fn check(&self, ctx: &Context, _out: &mut Vec<Diagnostic>) {
        let text = &ctx.stage.layers.get(ctx.stage.root_layer).text;
        assert!(!text.contains("PANIC"), "test rule met PANIC");
    }
}

static PANICKY: PanickyRule = PanickyRule;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luxlint-engine-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::canonicalize(dir).unwrap()
}

const LAYER: &str = "#usda 1.0\r\n(\n    doc = \"keep  these   bytes\"\n)\n\n\
def SphereLigth \"Key\"   # trailing comment\n{\n\tfloat inputs:intensity = 5\n}\n\
def SphereLigth \"Fill\" {\n}\n";

fn options(rule: &'static dyn Rule) -> Options {
    Options {
        extra_rules: vec![rule],
        ..Options::default()
    }
}

fn run_fix(files: &[PathBuf], options: &Options, mode: FixMode) -> Vec<fix::FileFix> {
    let reports = check_files(files, options);
    let jobs: Vec<Job> = files.iter().map(|path| Job { path, options }).collect();
    let mut plans = fix::plan(&reports, mode);
    fix::apply(&mut plans, &reports, &jobs);
    plans
}

#[test]
fn a_safe_fix_changes_only_its_spans_and_the_diagnostic_is_gone() {
    let dir = temp("safe");
    let file = dir.join("lights.usda");
    std::fs::write(&file, LAYER).unwrap();
    let options = options(&SAFE);
    // The registry's rules see the typo too (unknown-light-type): count the test rule's.
    let ours = |reports: &[luxlint::check::FileReport]| {
        reports[0]
            .diagnostics
            .iter()
            .filter(|d| d.rule == SAFE_META.id)
            .count()
    };
    let before = check_files(std::slice::from_ref(&file), &options);
    assert_eq!(ours(&before), 2);
    let plans = run_fix(
        std::slice::from_ref(&file),
        &options,
        FixMode {
            unsafe_fixes: false,
        },
    );
    assert_eq!(plans.len(), 1);
    assert_eq!(plans[0].refused, None);
    assert_eq!(plans[0].applied, 2);
    let after = std::fs::read_to_string(&file).unwrap();
    assert_eq!(
        after,
        LAYER.replace(TYPO, "SphereLight"),
        "every other byte is kept"
    );
    let recheck = check_files(std::slice::from_ref(&file), &options);
    assert_eq!(ours(&recheck), 0);
}

#[test]
fn unsafe_fixes_wait_for_the_flag() {
    let dir = temp("unsafe");
    let file = dir.join("lights.usda");
    std::fs::write(&file, LAYER).unwrap();
    let options = options(&UNSAFE);
    let plans = run_fix(
        std::slice::from_ref(&file),
        &options,
        FixMode {
            unsafe_fixes: false,
        },
    );
    assert!(plans.is_empty());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), LAYER);
    let plans = run_fix(
        std::slice::from_ref(&file),
        &options,
        FixMode { unsafe_fixes: true },
    );
    assert_eq!(plans[0].refused, None);
    assert!(!std::fs::read_to_string(&file).unwrap().contains(TYPO));
}

#[test]
fn diff_shows_the_fix_without_writing() {
    let dir = temp("diff");
    let file = dir.join("lights.usda");
    std::fs::write(&file, LAYER).unwrap();
    let options = options(&SAFE);
    let reports = check_files(std::slice::from_ref(&file), &options);
    let plans = fix::plan(
        &reports,
        FixMode {
            unsafe_fixes: false,
        },
    );
    let diff = fix::unified_diff(
        Path::new("lights.usda"),
        &plans[0].original,
        &plans[0].fixed,
    );
    assert!(diff.contains("-def SphereLigth \"Key\"   # trailing comment\n+def SphereLight \"Key\"   # trailing comment\n"), "{diff}");
    assert!(diff.contains("+def SphereLight \"Fill\" {\n"), "{diff}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), LAYER);
}

#[test]
fn a_fix_in_a_layer_with_other_findings_keeps_them() {
    let dir = temp("others");
    let file = dir.join("lights.usda");
    let text =
        format!("{LAYER}def Xform \"Set\" (\n    references = @./missing.usda@\n)\n{{\n}}\n");
    std::fs::write(&file, &text).unwrap();
    let options = options(&SAFE);
    let plans = run_fix(
        std::slice::from_ref(&file),
        &options,
        FixMode {
            unsafe_fixes: false,
        },
    );
    assert_eq!(
        plans[0].refused, None,
        "an unrelated finding that stays is no reason to refuse"
    );
    let recheck = check_files(std::slice::from_ref(&file), &options);
    let rules: Vec<&str> = recheck[0].diagnostics.iter().map(|d| d.rule).collect();
    assert_eq!(rules, ["unresolved-asset"]);
}

#[test]
fn a_fix_to_a_shared_asset_is_verified_against_every_root_that_uses_it() {
    let dir = temp("shared");
    let asset = dir.join("asset.usda");
    // The asset keeps an unrelated finding that every root's stage reports again.
    std::fs::write(
        &asset,
        "#usda 1.0\n(\n    defaultPrim = \"Key\"\n)\ndef SphereLigth \"Key\" (\n    references = @./gone.usda@\n)\n{\n}\n",
    )
    .unwrap();
    let roots: Vec<PathBuf> = ["a.usda", "b.usda"]
        .iter()
        .map(|name| {
            let root = dir.join(name);
            std::fs::write(
                &root,
                "#usda 1.0\ndef Xform \"Shot\" (\n    references = @./asset.usda@\n)\n{\n}\n",
            )
            .unwrap();
            root
        })
        .collect();
    let mut files = roots.clone();
    files.push(asset.clone());
    files.sort();
    let options = options(&SAFE);
    let plans = run_fix(
        &files,
        &options,
        FixMode {
            unsafe_fixes: false,
        },
    );
    assert_eq!(plans.len(), 1);
    assert_eq!(plans[0].refused, None);
    assert!(!std::fs::read_to_string(&asset).unwrap().contains(TYPO));
    // Without an edit to the asset being checked, the asset is left alone.
    std::fs::write(&asset, "#usda 1.0\ndef SphereLigth \"Key\"\n{\n}\n").unwrap();
    let plans = run_fix(
        &roots,
        &options,
        FixMode {
            unsafe_fixes: false,
        },
    );
    assert!(plans.is_empty());
    assert!(std::fs::read_to_string(&asset).unwrap().contains(TYPO));
}

#[test]
fn a_panicking_rule_takes_down_only_its_file() {
    let dir = temp("panic");
    let files: Vec<PathBuf> = ["a.usda", "b.usda", "c.usda"]
        .iter()
        .map(|name| dir.join(name))
        .collect();
    std::fs::write(
        &files[0],
        "#usda 1.0\ndef Xform \"A\" (\n    references = @./gone.usda@\n)\n{\n}\n",
    )
    .unwrap();
    std::fs::write(&files[1], "#usda 1.0\n(\n    doc = \"PANIC\"\n)\n").unwrap();
    std::fs::write(
        &files[2],
        "#usda 1.0\ndef Xform \"C\" (\n    references = @./gone.usda@\n)\n{\n}\n",
    )
    .unwrap();
    let reports = check_files(&files, &options(&PANICKY));
    let statuses: Vec<FileStatus> = reports.iter().map(|r| r.status).collect();
    assert_eq!(
        statuses,
        [FileStatus::Ok, FileStatus::InternalError, FileStatus::Ok]
    );
    assert_eq!(reports[0].diagnostics[0].rule, "unresolved-asset");
    assert_eq!(reports[2].diagnostics[0].rule, "unresolved-asset");
    let internal = &reports[1].diagnostics[0];
    assert_eq!(internal.rule, "internal-error");
    assert!(
        internal.message.contains("test rule met PANIC"),
        "{}",
        internal.message
    );
}

/// A run's last check leaves a single file's memory to the exit, and one that only shows
/// its reports keeps no text its fixes replace: each report is the one the freeing check
/// gives, for every corpus layer, and only the shown one's edits lack that text.
#[test]
fn a_check_before_exit_reports_what_a_freeing_check_reports() {
    let layers = corpus_layers::corpus_layers();
    let options = Options::default();
    let (mut with_findings, mut edits) = (0, 0);
    for layer in &layers {
        let job = [Job {
            path: layer,
            options: &options,
        }];
        let freed = luxlint::check::check_jobs(&job);
        let kept = luxlint::check::check_jobs_before_exit(&job);
        let shown = luxlint::check::check_jobs_to_report(&job);
        let json = |reports: &[luxlint::check::FileReport]| {
            serde_json::to_string(&reports[0].diagnostics).expect("diagnostics serialize")
        };
        assert_eq!(json(&freed), json(&kept), "{}", layer.display());
        assert_eq!(json(&freed), json(&shown), "{}", layer.display());
        let originals = |reports: &[luxlint::check::FileReport]| -> Vec<Option<Box<str>>> {
            let fixes = reports[0].diagnostics.iter().flat_map(|d| &d.fix);
            fixes
                .flat_map(|f| &f.edits)
                .map(|e| e.original.clone())
                .collect()
        };
        assert!(originals(&kept).iter().all(Option::is_some));
        assert!(originals(&shown).iter().all(Option::is_none));
        edits += originals(&freed).len();
        with_findings += usize::from(!kept[0].diagnostics.is_empty());
    }
    assert!(edits > 0, "some corpus layer has a fix");
    assert!(
        with_findings > 20,
        "the comparison covers layers with findings"
    );
}

/// Rules spread over several threads give exactly the report one thread gives, for
/// every corpus layer (findings, order, severities, fixes).
#[test]
fn rules_on_several_threads_report_what_one_thread_reports() {
    let layers = corpus_layers::corpus_layers();
    assert!(layers.len() > 20, "the corpus has layers");
    let options = Options::default();
    let mut with_findings = 0;
    for layer in &layers {
        let one = luxlint::check::check_file_on(layer, &options, 1);
        let many = luxlint::check::check_file_on(layer, &options, 3);
        let json = |report: &luxlint::check::FileReport| {
            serde_json::to_string(&report.diagnostics).expect("diagnostics serialize")
        };
        assert_eq!(json(&one), json(&many), "{}", layer.display());
        with_findings += usize::from(!one.diagnostics.is_empty());
    }
    assert!(
        with_findings > 20,
        "the comparison covers layers with findings"
    );
}

/// A report too large for one locating task (thousands of findings, with fixes) is
/// located on several threads: every finding, at the positions one thread gives.
#[test]
fn many_findings_are_located_on_several_threads_as_on_one() {
    let dir = std::env::temp_dir().join(format!("luxlint-engine-locate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lights: String = (0..9_000)
        .map(|i| {
            format!(
                "    def DistantLight \"L{i}\"\n    {{\n        float inputs:intensity = 50000\n    }}\n"
            )
        })
        .collect();
    let layer = dir.join("lights.usda");
    std::fs::write(
        &layer,
        format!("#usda 1.0\n\ndef Xform \"World\"\n{{\n{lights}}}\n"),
    )
    .unwrap();
    let options = Options::default();
    let one = check_file_on(&layer, &options, 1);
    let many = check_file_on(&layer, &options, 3);
    let json = |report: &luxlint::check::FileReport| {
        serde_json::to_string(&report.diagnostics).expect("diagnostics serialize")
    };
    let redundant = one
        .diagnostics
        .iter()
        .filter(|d| d.rule == "redundant-fallback")
        .count();
    assert_eq!(redundant, 9_000, "one finding per light");
    // Each light's finding is on its own line, in order.
    let lines: Vec<u32> = one
        .diagnostics
        .iter()
        .filter(|d| d.rule == "redundant-fallback")
        .map(|d| d.position.line)
        .collect();
    assert!(
        lines.windows(2).all(|w| w[1] == w[0] + 4),
        "{:?}",
        &lines[..4]
    );
    assert_eq!(json(&one), json(&many));
    // The text each fix replaces, which the JSON leaves out, is found on every thread too.
    let originals = |report: &luxlint::check::FileReport| -> Vec<String> {
        report
            .diagnostics
            .iter()
            .flat_map(|d| d.fix.iter().flat_map(|f| &f.edits))
            .map(|e| e.original.as_deref().unwrap_or("(not kept)").to_string())
            .collect()
    };
    assert!(
        originals(&one)
            .iter()
            .all(|o| o.trim() == "float inputs:intensity = 50000"),
        "{:?}",
        &originals(&one)[..1]
    );
    assert_eq!(originals(&one), originals(&many));
    std::fs::remove_dir_all(&dir).ok();
}

/// A layer large enough that its suppressions are found beside the rules, on a thread of
/// their own: they silence what they cover, and a stale one is reported, as on one thread.
#[test]
fn a_large_layers_suppressions_found_beside_the_rules_still_apply() {
    let dir = std::env::temp_dir().join(format!("luxlint-engine-beside-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 9 MB of comment lines make the layer large without many prims.
    let padding = format!("# {}\n", "x".repeat(98)).repeat(90_000);
    let layer = dir.join("large.usda");
    std::fs::write(
        &layer,
        format!(
            "#usda 1.0\n{padding}\ndef Xform \"World\"\n{{\n\
             \x20   def DistantLight \"Quiet\"\n    {{\n\
             \x20       float inputs:intensity = 50000  # luxlint: ignore[redundant-fallback]\n    }}\n\
             \x20   def DistantLight \"Loud\"\n    {{\n\
             \x20       float inputs:intensity = 50000\n    }}\n\
             \x20   def Xform \"Stale\"  # luxlint: ignore[redundant-fallback]\n    {{\n    }}\n}}\n"
        ),
    )
    .unwrap();
    assert!(std::fs::metadata(&layer).unwrap().len() > 8 << 20);
    let options = Options::default();
    let one = check_file_on(&layer, &options, 1);
    let many = check_file_on(&layer, &options, 3);
    let found = |report: &luxlint::check::FileReport| -> Vec<(String, Option<String>)> {
        report
            .diagnostics
            .iter()
            .filter(|d| d.rule == "redundant-fallback" || d.rule == "unused-suppression")
            .map(|d| (d.rule.to_string(), d.prim.as_deref().map(str::to_string)))
            .collect()
    };
    let expected = [
        ("redundant-fallback", Some("/World/Loud")),
        ("unused-suppression", None),
    ]
    .map(|(rule, prim)| (rule.to_string(), prim.map(str::to_string)));
    assert_eq!(found(&many), expected);
    assert_eq!(found(&one), expected);
    std::fs::remove_dir_all(&dir).ok();
}

/// `Stage::property_names` merges the opinions of a prim with many properties (past the
/// scanned prefix, where a set takes over) in first-seen, strongest-first order, each once.
#[test]
fn property_names_merge_many_properties_over_opinions() {
    let dir = std::env::temp_dir().join(format!("luxlint-engine-names-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let weak: String = (0..100).map(|i| format!("    float w{i} = 1\n")).collect();
    let strong: String = (0..100)
        .rev()
        .step_by(3)
        .map(|i| format!("    float w{i} = 2\n    float s{i} = 2\n"))
        .collect();
    std::fs::write(
        dir.join("weak.usda"),
        format!("#usda 1.0\ndef Xform \"P\"\n{{\n{weak}}}\n"),
    )
    .unwrap();
    let root = dir.join("root.usda");
    std::fs::write(
        &root,
        format!("#usda 1.0\n(\n    subLayers = [@./weak.usda@]\n)\nover \"P\"\n{{\n{strong}}}\n"),
    )
    .unwrap();
    let mut layers = luxlint::compose::LayerSet::default();
    let root = layers.load_closure(&root).expect("the layers load");
    let stage = luxlint::compose::Stage::compose(&layers, root);
    let prim = stage.prim("/P").expect("/P");
    let names: Vec<&str> = stage.property_names(prim).collect();
    let mut expected: Vec<String> = (0..100)
        .rev()
        .step_by(3)
        .flat_map(|i| [format!("w{i}"), format!("s{i}")])
        .collect();
    let weaker_only: Vec<String> = (0..100)
        .map(|i| format!("w{i}"))
        .filter(|n| !expected.contains(n))
        .collect();
    expected.extend(weaker_only);
    assert_eq!(names, expected);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Reports every light it is shown, with the number of its emission evaluations, and
/// counts how often it is called (equal findings would be merged in the report).
struct EachLightRule;

static EACH_LIGHT_CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

static EACH_LIGHT_META: RuleMeta = RuleMeta {
    id: "test-each-light",
    category: Category::Emission,
    severity: Severity::Info,
    fix: FixAvailability::None,
    usd_core: None,
    summary: "test-only: one finding per light",
    needs: Needs::EachLight,
    options: &[],
    doc: "",
};

impl Rule for EachLightRule {
    fn meta(&self) -> &'static RuleMeta {
        &EACH_LIGHT_META
    }

    fn check_light(&self, ctx: &Context, light: &Light, out: &mut Vec<Diagnostic>) {
        EACH_LIGHT_CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let (layer, span) = ctx.prim_site(light.id).expect("a light has a site");
        let evaluations = light.emissions().len();
        out.push(
            Diagnostic::new(&EACH_LIGHT_META, format!("{evaluations}"), layer, span)
                .prim(&ctx.prim(light.id).path),
        );
    }
}

static EACH_LIGHT: EachLightRule = EachLightRule;

#[test]
fn per_light_rules_see_every_light_once_in_stage_order_on_any_thread_count() {
    let dir = temp("each-light");
    // More lights than one chunk of the engine's walk, some animated, among other prims.
    let mut text = String::from("#usda 1.0\ndef Xform \"Set\"\n{\n");
    for i in 0..700 {
        if i % 3 == 0 {
            text.push_str(&format!("    def Xform \"Prop{i}\"\n    {{\n    }}\n"));
        }
        let samples = if i % 5 == 0 {
            "\n        float inputs:intensity.timeSamples = { 1: 2, 5: 3 }"
        } else {
            ""
        };
        text.push_str(&format!(
            "    def SphereLight \"L{i}\"\n    {{{samples}\n    }}\n"
        ));
    }
    text.push_str("}\n");
    let root = dir.join("lights.usda");
    std::fs::write(&root, text).unwrap();
    let options = options(&EACH_LIGHT);
    let seen = |threads: usize| -> Vec<(String, String)> {
        EACH_LIGHT_CALLS.store(0, std::sync::atomic::Ordering::Relaxed);
        let report = check_file_on(&root, &options, threads);
        assert_eq!(
            EACH_LIGHT_CALLS.load(std::sync::atomic::Ordering::Relaxed),
            700
        );
        report
            .diagnostics
            .iter()
            .filter(|d| d.rule == "test-each-light")
            .map(|d| {
                (
                    d.prim.as_deref().unwrap_or("").to_string(),
                    d.message.to_string(),
                )
            })
            .collect()
    };
    let one = seen(1);
    let expected: Vec<(String, String)> = (0..700)
        .map(|i| {
            let evaluations = if i % 5 == 0 { "3" } else { "1" };
            (format!("/Set/L{i}"), evaluations.to_string())
        })
        .collect();
    assert_eq!(one, expected);
    assert_eq!(seen(2), one);
    assert_eq!(seen(3), one);

    // No lights: the rule does not run at all.
    let empty = dir.join("empty.usda");
    std::fs::write(&empty, "#usda 1.0\ndef Xform \"Set\"\n{\n}\n").unwrap();
    assert!(check_file_on(&empty, &options, 2).diagnostics.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
