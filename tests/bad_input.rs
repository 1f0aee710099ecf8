//! The reader on bad input: it must never panic, overflow the stack or hang, and every
//! rejection is an error with an offset inside the text. Where a case says what usd-core
//! does, that was checked with usd-core 26.11 (`Sdf.Layer.ImportFromString` /
//! `FindOrOpen`); `tests/reader_fuzz.rs` checks such verdicts at scale.

#[path = "support/cross_check.rs"]
mod cross_check;
use std::path::{Path, PathBuf};

use luxlint::usda::model::{AuthoredValue, FieldValue, Layer};
use luxlint::usda::{HeaderMode, ParseError, STACK_SAFE_DEPTH, parse_layer, read_layer_bytes};
use luxlint::value::Value;

/// Cargo's test threads have 2 MiB stacks; deep-nesting cases run on a thread of exactly
/// that size so a release or debug build overflowing it would fail here, not by luck.
const TEST_STACK: usize = 2 << 20;

fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(TEST_STACK)
        .spawn(f)
        .expect("spawn a reader thread")
        .join()
        .expect("the reader thread must not panic or overflow")
}

fn read(text: &str) -> Result<Layer, ParseError> {
    parse_layer(text, HeaderMode::Usda)
}

fn error_of(text: &str) -> ParseError {
    match read(text) {
        Ok(_) => panic!("expected an error for {:?}", &text[..text.len().min(80)]),
        Err(e) => {
            assert!(e.offset <= text.len(), "error offset past the end: {e:?}");
            assert!(!e.message.is_empty());
            e
        }
    }
}

fn prim_body(body: &str) -> String {
    format!("#usda 1.0\ndef \"A\"\n{{\n{body}\n}}\n")
}

fn default_of(layer: &Layer, name: &str) -> AuthoredValue {
    let property = layer.root_prims[0].property(name).expect("the property");
    match property.default() {
        Some(slot) => slot.value.clone(),
        None => panic!("no default on {name}: {property:?}"),
    }
}

fn default_value(layer: &Layer, name: &str) -> Value {
    match default_of(layer, name) {
        AuthoredValue::Value(v) => v,
        AuthoredValue::Deferred => panic!("{name} was deferred"),
    }
}

fn conformance_layer(rel: &str) -> Option<PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/conformance/layers")
        .join(rel);
    path.is_file().then_some(path)
}

#[test]
fn every_prefix_of_real_layers_is_read_without_panicking() {
    let files = [
        "pxr/usd/usdLux/testenv/testUsdLuxLinkingAPI/meshWithFaceSet.usda",
        "pxr/usd/usd/testenv/testUsdVariants/MilkCartonA.usda",
        "pxr/usd/usdLux/testenv/testUsdLuxLightListAPI/root.usda",
    ];
    let mut checked = 0;
    for rel in files {
        let Some(path) = conformance_layer(rel) else {
            eprintln!("SKIPPED {rel}: ../shared/conformance is absent");
            continue;
        };
        let text = std::fs::read_to_string(&path).expect("a UTF-8 corpus layer");
        let full = read(&text).expect("the whole layer parses");
        let last = full.root_prims.last().expect("a root prim");
        let (prim_start, prim_end) = (last.span.start as usize, last.span.end as usize);
        let mut rejected = 0;
        for end in (0..=text.len()).filter(|&i| text.is_char_boundary(i)) {
            let prefix = &text[..end];
            match read(prefix) {
                Ok(_) => assert!(
                    end <= prim_start || end >= prim_end,
                    "{rel}: a prefix ending inside the unclosed prim '{}' parsed (length {end})",
                    last.name
                ),
                Err(e) => {
                    assert!(e.offset <= end, "{rel}: offset {} past {end}", e.offset);
                    rejected += 1;
                }
            }
        }
        // Everything from `def` to just before the closing brace must have been rejected.
        assert!(
            rejected >= prim_end - prim_start - 1,
            "{rel}: {rejected} rejected"
        );
        checked += 1;
    }
    eprintln!("checked every prefix of {checked} layers");
}

#[test]
fn empty_and_header_only_files() {
    assert_eq!(error_of("").offset, 0);
    // usd-core: "#usda 1.0" alone (with or without a line end) is an empty layer.
    for text in [
        "#usda 1.0",
        "#usda 1.0\n",
        "#usda 1.0\r\n",
        "#usda 1.0 # trailing words\n",
    ] {
        let layer = read(text).expect("a header-only layer");
        assert!(layer.root_prims.is_empty() && layer.fields.entries.is_empty());
    }
    // usd-core 26.11's version rules (SdfFileVersion, usda 1.0 to 1.4).
    for ok in [
        "#usda 1.4",
        "#usda 1.3.9",
        "#usda 01.00",
        "#usda  1.0",
        "#usda 1.0\t1",
    ] {
        assert!(read(ok).is_ok(), "{ok:?} should be accepted");
    }
    for bad in [
        "#usda 1",
        "#usda 1.5",
        "#usda 1.4.1",
        "#usda 0.9",
        "#usda 1.0.",
        "#usda 1.0x",
        "#usda 1.0.256",
        "#usda \t1.0",
        "#usda",
        "#usda ",
        "#usdaa 1.0",
        "#sdf 1.4.32",
        "#usda 1.0\rdef \"A\" {\n}\n",
    ] {
        error_of(bad);
    }
}

#[test]
fn import_mode_reads_the_sdf_cookie_as_usda_1_0() {
    let import = |text: &str| parse_layer(text, HeaderMode::Import);
    assert!(import("#sdf 1.4.32\ndef \"A\"\n{\n}\n").is_ok());
    assert!(import("\n  #sdf 1.4.32 words\n").is_ok());
    // The cookie is textually replaced: "#sdf 1.4.32x" is version "1.0x".
    assert!(import("#sdf 1.4.32x\n").is_err());
    assert!(import("#sdf 1.4.31\n").is_err());
    assert!(import("\x0c#usda 1.0\n").is_err());
}

#[test]
fn binary_crate_files_are_not_text_layers() {
    let mut bytes = b"PXR-USDC".to_vec();
    bytes.extend_from_slice(&[0, 0, 0, 0, 0xff, 0xfe, 0x80]);
    let error = read_layer_bytes(&bytes, HeaderMode::Usda).expect_err("a crate file");
    assert_eq!(error.offset, 0);
    assert!(
        error.message.contains("not a text layer"),
        "{}",
        error.message
    );
}

#[test]
fn invalid_utf8_is_an_error_at_the_bad_byte() {
    // usd-core rejects invalid UTF-8 in comments, strings and names alike.
    for (bytes, at) in [
        (&b"#usda 1.0\n# \xff comment\n"[..], 12),
        (
            b"#usda 1.0\ndef \"A\"\n{\n    string s = \"a\xc3\"\n}\n",
            37,
        ),
        (b"#usda 1.0\ndef \"A\xed\xa0\x80\"\n{\n}\n", 16),
        (b"#usda 1.0\n# \xc0\x80\n", 12),
    ] {
        let error = read_layer_bytes(bytes, HeaderMode::Usda).expect_err("invalid UTF-8");
        assert_eq!(error.offset, at, "{error:?}");
        assert!(error.message.contains("UTF-8"));
    }
    // ...but not after the version on the header line, which it never decodes.
    let layer = read_layer_bytes(b"#usda 1.0 \xff\xfe\ndef \"A\"\n{\n}\n", HeaderMode::Usda)
        .expect("junk after the version is ignored");
    assert_eq!(layer.root_prims[0].name, "A");
    assert!(read_layer_bytes(b"#usda 1.0\xff\n", HeaderMode::Usda).is_err());
    let bom = read_layer_bytes(b"\xef\xbb\xbf#usda 1.0\n", HeaderMode::Usda);
    assert!(bom.expect_err("a BOM").message.contains("byte order mark"));
}

#[test]
fn crlf_files_read_like_lf_files() {
    let lf = "#usda 1.0\n(\n    defaultPrim = \"A\"\n)\n\ndef Xform \"A\" (\n    kind = \"component\"\n)\n{\n    float x = 1 # c\n    rel r = </A>\n    def \"B\"\n    {\n    }\n}\n";
    let crlf = lf.replace('\n', "\r\n");
    let (a, b) = (read(lf).expect("LF"), read(&crlf).expect("CRLF"));
    assert_eq!(b.default_prim(), Some("A"));
    let names = |l: &Layer| -> Vec<String> {
        let p = &l.root_prims[0];
        let mut out: Vec<String> = p.properties.iter().map(|p| p.name().to_string()).collect();
        out.extend(p.children.iter().map(|c| c.name.clone()));
        out.extend(p.fields.entries.iter().map(|f| f.name.to_string()));
        out
    };
    assert_eq!(names(&a), names(&b));
    assert_eq!(names(&b), ["x", "r", "B", "kind"]);
    // A lone CR ends a statement but not a `#` comment (usd-core's comments end at eolf).
    let cr_in_comment = "#usda 1.0\ndef \"A\"\n{\n    # note\rfloat x = 1\n}\n";
    assert!(
        read(cr_in_comment).expect("parses").root_prims[0]
            .properties
            .is_empty()
    );
    let cr_statements = "#usda 1.0\ndef \"A\"\n{\rfloat x = 1\rfloat y = 2\r}\n";
    assert_eq!(
        read(cr_statements).expect("parses").root_prims[0]
            .properties
            .len(),
        2
    );
}

#[test]
fn nul_bytes() {
    // usd-core 26.11: accepted inside strings and comments, an error anywhere else.
    let layer = read(&prim_body("string s = \"a\0b\"")).expect("NUL in a string");
    assert_eq!(default_value(&layer, "s"), Value::String("a\0b".into()));
    assert!(read(&prim_body("# a\0b")).is_ok());
    assert_eq!(error_of("#usda 1.0\n\0\n").offset, 10);
    error_of(&prim_body("float \0x = 1"));
}

#[test]
fn backslash_before_a_line_end_does_not_continue_a_string() {
    error_of(&prim_body("string s = \"a\\\nb\""));
    let layer = read(&prim_body("string s = \"\"\"a\\\nb\"\"\"")).expect("triple-quoted");
    assert_eq!(default_value(&layer, "s"), Value::String("a\nb".into()));
}

#[test]
fn huge_and_tiny_numbers() {
    use luxlint::value::Precision::{Double, Float, Half};
    let long_digits = "9".repeat(100_000);
    let cases: Vec<(String, Option<Value>)> = vec![
        (
            "double x = 1e999".into(),
            Some(Value::Real(f64::INFINITY, Double)),
        ),
        (
            "double x = -1e999".into(),
            Some(Value::Real(f64::NEG_INFINITY, Double)),
        ),
        ("double x = 1e-400".into(), Some(Value::Real(0.0, Double))),
        (
            "double x = 4.9e-324".into(),
            Some(Value::Real(4.9e-324, Double)),
        ),
        (
            "float x = 1e39".into(),
            Some(Value::Real(f64::INFINITY, Float)),
        ),
        ("float x = 1e-46".into(), Some(Value::Real(0.0, Float))),
        (
            "half x = 1e10".into(),
            Some(Value::Real(f64::INFINITY, Half)),
        ),
        (
            format!("double x = {long_digits}"),
            Some(Value::Real(f64::INFINITY, Double)),
        ),
        (
            "int64 x = 9223372036854775807".into(),
            Some(Value::Int(i64::MAX)),
        ),
        (
            "int64 x = -9223372036854775808".into(),
            Some(Value::Int(i64::MIN)),
        ),
        (
            "uint64 x = 18446744073709551615".into(),
            Some(Value::UInt(u64::MAX)),
        ),
        ("int x = 2.5".into(), Some(Value::Int(2))),
        // Reals convert when min - 1 < v < max + 1 in f64 (usd-core's range check).
        (
            "int x = -2147483648.9".into(),
            Some(Value::Int(-2147483648)),
        ),
        ("uchar x = 255.9".into(), Some(Value::Int(255))),
        ("uint x = -0.5".into(), Some(Value::UInt(0))),
        (
            "int64 x = 9.2e18".into(),
            Some(Value::Int(9_200_000_000_000_000_000)),
        ),
        ("int64 x = -9223372036854775808.0".into(), None),
        ("uint64 x = 1.8446744073709552e19".into(), None),
        ("int x = 2147483648.0".into(), None),
        ("uchar x = 255".into(), Some(Value::Int(255))),
        (
            "timecode x = 1e400".into(),
            Some(Value::TimeCode(f64::INFINITY)),
        ),
        ("int64 x = -9223372036854775809".into(), None),
        ("uint64 x = 18446744073709551616".into(), None),
        ("int x = 99999999999999999999999".into(), None),
        (format!("int64 x = {long_digits}"), None),
        ("int x = 1e10".into(), None),
        ("int x = nan".into(), None),
        ("uchar x = -1".into(), None),
    ];
    for (body, expected) in cases {
        let text = prim_body(&body);
        match expected {
            Some(want) => {
                let layer = read(&text).unwrap_or_else(|e| panic!("{body:.40}: {e:?}"));
                assert_eq!(default_value(&layer, "x"), want, "{body:.40}");
            }
            None => {
                error_of(&text);
            }
        }
    }
    let layer = read(&prim_body(
        "double x.timeSamples = {\n 1e400: 1,\n -1e400: 2,\n}",
    ))
    .expect("infinite sample times");
    let prim = &layer.root_prims[0];
    let Some(samples) = prim.property("x").and_then(|p| p.time_samples()) else {
        panic!("time samples");
    };
    let times: Vec<f64> = samples.value.iter().map(|s| s.time).collect();
    assert_eq!(times, [f64::NEG_INFINITY, f64::INFINITY]);
}

/// The layer of one deep-nesting case, `n` levels deep.
fn nested(kind: &str, n: usize) -> String {
    let wrap = |open: &str, inner: &str, close: &str| {
        format!("{}{inner}{}", open.repeat(n), close.repeat(n))
    };
    let body = match kind {
        "dictionary" => format!(
            "def \"A\" (\n customData = {}\n)\n{{\n}}\n",
            wrap("{ dictionary d = ", "{}", " }")
        ),
        "list" => prim_body(&format!("int[] x = {}", wrap("[", "1", "]"))),
        "tuple" => prim_body(&format!("double3 x = {}", wrap("(", "1", ")"))),
        "untyped list" => format!(
            "def \"A\" (\n unknown = {}\n)\n{{\n}}\n",
            wrap("[", "1", "]")
        ),
        "untyped tuple" => format!(
            "def \"A\" (\n unknown = {}\n)\n{{\n}}\n",
            wrap("(", "1", ")")
        ),
        "prim" => wrap("def \"P\"\n{\n", "", "}\n"),
        // A variant set in each variant, under one prim.
        "variant" => prim_body(&wrap("variantSet \"v\" = {\n\"a\" {\n", "", "}\n}\n")),
        // A prim with a variant set in each variant.
        "variant prim" => wrap(
            "def \"P\"\n{\nvariantSet \"v\" = {\n\"a\" {\n",
            "",
            "}\n}\n}\n",
        ),
        // Target paths in a path value, and in a relationship's target (a relational
        // attribute: usd-core rejects target paths as relationship targets).
        "target" => prim_body(&format!("string s = <{}>", wrap("/A.r[", "/B", "]"))),
        "relationship target" => prim_body(&format!("rel r = <{}.y>", wrap("/A.r[", "/B", "]"))),
        _ => unreachable!("no such case"),
    };
    let body = body
        .strip_prefix("#usda 1.0\n")
        .unwrap_or(&body)
        .to_string();
    format!("#usda 1.0\n{body}")
}

/// usd-core 26.11 reading each kind alone on its 8 MiB stack (`Sdf.Layer.FindOrOpen` in
/// a subprocess, bisected): the deepest layer it read, and the first depth that killed it
/// with a stack overflow (SIGSEGV). A "variant prim" level is a prim and a variant.
const USD_CORE_DEPTHS: [(&str, usize, usize); 9] = [
    ("prim", 58_000, 58_250),
    ("variant", 26_125, 26_250),
    ("variant prim", 18_000, 18_062),
    ("dictionary", 34_875, 35_000),
    ("list", 174_000, 174_500),
    ("untyped list", 174_000, 174_500),
    ("untyped tuple", 104_500, 105_000),
    ("target", 32_696, 32_697),
    ("relationship target", 32_703, 32_704),
];

#[test]
fn nesting_far_past_what_usd_core_reads_is_an_error_not_a_crash() {
    let kinds = USD_CORE_DEPTHS.iter().map(|&(kind, ..)| kind);
    for kind in kinds.chain(["tuple"]) {
        let text = nested(kind, 1_000_000);
        let result = on_small_stack(move || read(&text).map(|_| ()));
        let error = result.expect_err(kind);
        assert!(
            error.message.contains("nesting") || error.message.contains("path"),
            "{kind}: {}",
            error.message
        );
    }
}

#[test]
fn nesting_as_deep_as_usd_core_reads_is_read() {
    // Past STACK_SAFE_DEPTH the read is done again on a deep stack of its own; the limit
    // is where usd-core's stack would overflow, each kind of level costing what it costs
    // usd-core.
    for (kind, deepest, fatal) in USD_CORE_DEPTHS {
        for depth in [STACK_SAFE_DEPTH + 1, deepest] {
            let text = nested(kind, depth);
            let result = on_small_stack(move || read(&text).map(|_| ()));
            assert!(result.is_ok(), "{kind} at depth {depth}: {result:?}");
        }
        // Within 1% past the depth that killed usd-core, an error at the level too deep.
        let text = nested(kind, fatal + fatal / 100);
        let length = text.len();
        let error =
            on_small_stack(move || read(&text).map(|_| ()).expect_err("past usd-core's stack"));
        assert!(
            error.message.contains("past what usd-core can read"),
            "{kind}: {}",
            error.message
        );
        assert!(error.offset < length, "{kind}: {error:?}");
    }
}

/// The layer fields of deep layers (read on the deep stack) are usd-core's: the same
/// prims, properties and metadata, not merely a successful read; and so is the stage
/// composed from them.
#[test]
fn deep_layers_agree_with_usd_core() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let oracle = root.join("../shared/conformance/oracle.py");
    if !oracle.is_file() {
        eprintln!("SKIPPED: {} is absent", oracle.display());
        return;
    }
    let dir = std::env::temp_dir().join(format!("luxlint-deep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    // Past the 1,000 levels an earlier reader stopped at, within usd-core's reach. Prim
    // paths make a record the square of the depth (prims: 33 MB), so those stay shallower.
    let depths = [
        ("prim", 4_000),
        ("variant", 1_500),
        ("variant prim", 1_500),
        ("dictionary", 30_000),
        ("list", 150_000),
        ("untyped list", 150_000),
        ("untyped tuple", 100_000),
    ];
    for (kind, depth) in depths {
        let name = format!("{}.usda", kind.replace(' ', "-"));
        std::fs::write(dir.join(name), nested(kind, depth)).expect("write a deep layer");
    }
    let out = std::process::Command::new("python3")
        .arg(&oracle)
        .arg(&dir)
        .output()
        .expect("run the conformance oracle");
    if !out.status.success() {
        let error = String::from_utf8_lossy(&out.stderr);
        assert!(error.contains("pxr"), "the oracle failed: {error}");
        cross_check::skip("deep layers against usd-core", "python3 cannot import pxr");
        return;
    }
    let records = String::from_utf8(out.stdout).expect("UTF-8 records");
    // Writing and composing records recurse as deep as the layer: a stack the CLI's size.
    let compared = std::thread::Builder::new()
        .stack_size(luxlint::lint::WORKER_STACK_BYTES)
        .spawn(move || compare_deep_records(&dir, &records))
        .expect("a thread")
        .join()
        .expect("no panic or overflow");
    assert_eq!(compared, depths.len(), "a record per layer");
}

/// Compares each of the oracle's `records` with luxlint's record of the same file of
/// `dir`, and removes `dir`; returns how many it compared.
fn compare_deep_records(dir: &Path, records: &str) -> usize {
    let mut compared = 0;
    for line in records.lines() {
        let theirs: serde_json::Value = serde_json::from_str(line).expect("a JSON record");
        let file = theirs["file"].as_str().expect("file");
        let ours = luxlint::dump::layer_record(&dir.join(file));
        for &field in luxlint::dump::LAYER_FIELDS {
            assert_eq!(ours[field], theirs[field], "{file}: {field}");
        }
        assert_eq!(theirs["parses"], true, "{file}: usd-core reads it");
        // Composed as deep as it is authored: every prim, as `Usd.Stage.Open` walks them.
        let stage = luxlint::dump::stage_record(&dir.join(file));
        for field in ["opens", "prims"] {
            assert_eq!(
                stage[field], theirs["stage"][field],
                "{file}: stage {field}"
            );
        }
        compared += 1;
    }
    let _ = std::fs::remove_dir_all(dir);
    compared
}

#[test]
fn a_million_element_array_is_deferred_and_checked() {
    let items = vec!["1.5"; 1_000_000].join(", ");
    let layer = read(&prim_body(&format!("float[] x = [{items}]"))).expect("a big array");
    assert_eq!(default_of(&layer, "x"), AuthoredValue::Deferred);
    let vectors = vec!["(1, 2, 3e2)"; 1_000_000].join(",");
    let layer = read(&prim_body(&format!("point3f[] p = [{vectors}]"))).expect("points");
    assert_eq!(default_of(&layer, "p"), AuthoredValue::Deferred);
    // Deferring does not skip the checks: a bad last element still fails the layer.
    let items = vec!["1.5"; 100_000].join(", ");
    error_of(&prim_body(&format!("float[] x = [{items}, \"oops\"]")));
    let vectors = vec!["(1, 2, 3e2)"; 100_000].join(",");
    error_of(&prim_body(&format!("point3f[] p = [{vectors}, (1, 2)]")));
}

/// Rules found by differential fuzzing (`tests/reader_fuzz.rs`); each verdict is usd-core
/// 26.11's on the same text.
#[test]
fn usd_core_quirks_found_by_fuzzing() {
    let accepted = [
        // A path is a value of any type; usd-core stores it as a path.
        prim_body("float4 size = </Light>"),
        prim_body("string s = </A>\n    int[] a.timeSamples = { 1: </A>, 2: </B> }"),
        "#usda 1.0\ndef \"A\" (\n    customData = { string s = </A> }\n    active = </A>\n)\n{\n}\n".into(),
        // `opaque[]` / `group[]` are unknown type names, read untyped.
        prim_body("group[] r = (100, -3.5e-2)"),
        // One time sample of an unknown type, or any number of None / path samples.
        prim_body("foo x.timeSamples = { 1: 1, 2: None, 3: </A> }"),
        // Re-declaring a property: attribute then relationship keeps the attribute.
        prim_body("float t = 1\n    rel t = </A>"),
        // Variant set names follow the variant-name rules, not the identifier rules.
        prim_body("variantSet \"1\" = {\n    \".a\" {\n    }\n}"),
        // A prim name is read as a C string: "x\0" is the prim "x".
        "#usda 1.0\ndef \"x\\0y\"\n{\n}\n".into(),
        "#usda 1.0\n(\n    framesPerSecond = inf\n    timeCodesPerSecond = 0\n)\n".into(),
        prim_body("float f (\n        prepend framesPerSecond = [\"c\"]\n    )"),
        prim_body("int[] x = [ /* empty */ ]"),
        prim_body("opaque o = </A>"),
        // Any field but a list op takes a dictionary; an array field takes a list op.
        "#usda 1.0\ndef \"A\" (\n    active = { int a = 1 }\n)\n{\n}\n".into(),
        prim_body("token t (\n        prepend allowedTokens = [\"a\"]\n    )"),
        // References differing only in their offset are distinct items.
        "#usda 1.0\ndef \"A\" (\n    references = [@a@ (offset = 1), @a@ (offset = 2)]\n)\n{\n}\n".into(),
        // An asset path is a C string: nothing after a NUL is checked.
        prim_body("asset a = \"x\\0\\ty\""),
    ];
    for text in &accepted {
        if let Err(e) = read(text) {
            panic!("usd-core accepts {text:?}, ours: {e:?}");
        }
    }
    let rejected = [
        prim_body("foo x.timeSamples = { 1: 1, 2: 2 }"),
        prim_body("rel t = </A>\n    float t = 1"),
        prim_body("int[] x = [\n]"),
        prim_body("int[] x = [[1], []]"),
        "#usda 1.0\ndef \"A\" (\n    unknown = ( )\n)\n{\n}\n".into(),
        "#usda 1.0\ndef \"A\" (\n    prepend variantSets = \"v}\"\n)\n{\n}\n".into(),
        "#usda 1.0\n(\n    framesPerSecond = 0\n)\n".into(),
        "#usda 1.0\n(\n    framesPerSecond = None\n)\n".into(),
        "#usda 1.0\ndef \"A\"\n{\n    variantSet \"v\" = {\n        \"a\\0b\" {\n        }\n    }\n}\n".into(),
        // Reference and payload prim paths are never anchored: they must be absolute.
        "#usda 1.0\ndef \"A\" (\n    references = <B>\n)\n{\n}\n".into(),
        "#usda 1.0\ndef \"A\" (\n    payload = @a@<B>\n)\n{\n}\n".into(),
        // Duplicates within one statement, after anchoring; `..` of a root prim is `/`.
        "#usda 1.0\ndef \"A\" (\n    inherits = [</B>, <../B>]\n)\n{\n}\n".into(),
        "#usda 1.0\ndef \"A\" (\n    references = [</B>, </B>]\n)\n{\n}\n".into(),
        prim_body("rel r = <..>"),
        "#usda 1.0\ndef \"A\" (\n    prepend active = [1]\n)\n{\n}\n".into(),
        // Control characters (C0, DEL, C1) and escaped non-UTF-8 bytes in asset paths.
        prim_body("asset a = @x\ty@"),
        prim_body("asset a = \"x\\ny\""),
        prim_body("asset a = \"\\xa0\""),
        prim_body("asset a = @x\u{85}y@"),
        "#usda 1.0\n(\n    subLayers = [@a\u{7f}.usda@]\n)\n".into(),
    ];
    for text in &rejected {
        error_of(text);
    }
    // framesPerSecond / timeCodesPerSecond off the layer fail a verification that fails
    // ImportFromString (the .sdf reads) but not FindOrOpen.
    for hint in ["framesPerSecond = 24", "prepend timeCodesPerSecond = [1]"] {
        let text = format!("#usda 1.0\ndef \"A\" (\n    {hint}\n)\n{{\n}}\n");
        assert!(read(&text).is_ok(), "{hint}");
        assert!(parse_layer(&text, HeaderMode::Import).is_err(), "{hint}");
    }
    // A root prim must end at "\n", "\r\n" or the end of the text; "}\r\r\n" does not.
    error_of("#usda 1.0\ndef \"A\"\n{\n}\r\r\ndef \"B\"\n{\n}\n");
    assert!(read("#usda 1.0\ndef \"A\"\n{\n    def \"C\"\n    {\n    }\r}\n").is_ok());
    // A list-op statement with repeated items is dropped without an error.
    let layer = read("#usda 1.0\ndef \"A\" (\n    inactiveIds = [1, 1.]\n    prepend apiSchemas = [\"b\"]\n    apiSchemas = [\"a\", \"a\"]\n)\n{\n}\n")
        .expect("list ops");
    let fields = &layer.root_prims[0].fields;
    assert!(fields.get("inactiveIds").is_none());
    let Some(FieldValue::Tokens(api)) = fields.get("apiSchemas").map(|f| &f.value) else {
        panic!("apiSchemas");
    };
    assert_eq!(
        api.clone().apply(Vec::new()),
        ["b"],
        "the explicit list with a repeat was dropped"
    );
    // A "" variant unmakes its variant set: the prim has no variant sets left.
    let layer = read(&prim_body(
        "variantSet \"v\" = {\n        \"a\" {\n        }\n        \"\" {\n        }\n    }",
    ))
    .expect("an empty variant name");
    assert!(layer.root_prims[0].variant_sets.is_empty());
    error_of(&prim_body("double d (displayUnit = percent)"));
    // Only the rows of a matrix are counted; a number among them shifts the values.
    let layer = read(&prim_body("matrix2d m = (7, (2, 3), (4, 5))")).expect("a loose number");
    assert_eq!(
        default_value(&layer, "m"),
        Value::matrix(vec![7.0, 2.0, 3.0, 4.0]).unwrap()
    );
    error_of(&prim_body("matrix2d m = ((1, 2), 3, 4)"));
    error_of(&prim_body("matrix2d m = (1, 2, 3, 4)"));
    // usd-core's value reader breaks after valueless time samples of an unknown type: the
    // next registered list-op field fails, unless some value was read in between.
    let broken = "#usda 1.0\ndef \"A\"\n{\n    foo x.timeSamples = {\n        1: None\n    }\n}\ndef \"B\" (\n    prepend apiSchemas = [\"a\"]\n)\n{\n}\n";
    error_of(broken);
    assert!(read(&broken.replace("    }\n}\ndef", "    }\n    int y = 1\n}\ndef")).is_ok());
    assert!(read(&broken.replace("    }\n}\ndef", "    }\n    int[] y = []\n}\ndef")).is_ok());
    let repaired = broken.replace(
        "    prepend",
        "    customData = { string p = </A> }\n    prepend",
    );
    assert!(read(&repaired).is_ok());
    // ...and it reads the next value without its type: a tuple for a float passes once.
    let untyped_next = "#usda 1.0\ndef \"A\"\n{\n    foo x.timeSamples = {\n    }\n    float y.timeSamples = { 1: (1, 2, 3) }\n}\n";
    assert!(read(untyped_next).is_ok());
    error_of(&untyped_next.replace("(1, 2, 3) }", "(1, 2, 3), 2: (1, 2) }"));
    // Relocates: prim paths without variant selections, not the root; a target may be empty.
    let relocates = |map: &str| read(&format!("#usda 1.0\n(\n    relocates = {{ {map} }}\n)\n"));
    assert!(relocates("<C>: <D>, </A>: <>, <..>: </B>").is_ok());
    for bad in [
        "</A>: </B.x>",
        "</A.x>: </B>",
        "</>: </B>",
        "</A{v=a}>: </B>",
        "<>: </B>",
        "<C>: <.D>",
    ] {
        assert!(relocates(bad).is_err(), "{bad}");
    }
    // Shaped (nested) array values: every list at a depth has the first one's length, and
    // all numbers sit at the same depth.
    assert!(read(&prim_body("int[] x = [[1, 2, 3],[5, 6, 7]]")).is_ok());
    assert!(read(&prim_body("int[] x = [[[1, 2]], [[3, 4]]]")).is_ok());
    for ragged in [
        "[[1], [[2]]]",
        "[[[1]], [2]]",
        "[[1, 2, 3], [4, 5]]",
        "[[1, 2], 3]",
    ] {
        error_of(&prim_body(&format!("int[] x = {ragged}")));
    }
    // `..` of a root prim then a property is a property of the absolute root.
    assert!(read(&prim_body("rel r = [</A>, <../.B>]")).is_ok());
    error_of(&prim_body("rel r = <../../B>"));
    // A token is a C string: a NUL ends it (visible in defaultPrim).
    let layer = read("#usda 1.0\n(\n    defaultPrim = \"Fo\\0obar\"\n)\n").expect("defaultPrim");
    assert_eq!(layer.default_prim(), Some("Fo"));
    // `key = None` fails for a field registered for the spec, list ops aside.
    let prim_meta = |meta: &str| read(&format!("#usda 1.0\ndef \"A\" (\n    {meta}\n)\n{{\n}}\n"));
    assert!(prim_meta("hidden = None").is_err());
    assert!(prim_meta("apiSchemas = None").is_ok());
    assert!(prim_meta("unknownField = None").is_ok());
    assert!(read(&prim_body("rel r (\n        active = None\n    )")).is_ok());
    // Each explicit or add variantSets statement replaces the list of variant sets; a
    // variantSet statement for a set dropped that way stays unlisted.
    let sets = |meta: &str, body: &str| -> Vec<String> {
        let text = format!("#usda 1.0\ndef \"A\" (\n    {meta}\n)\n{{\n{body}\n}}\n");
        let layer = read(&text).expect("variant sets");
        layer.root_prims[0]
            .variant_sets
            .iter()
            .map(|s| s.name.clone())
            .collect()
    };
    assert_eq!(
        sets("variantSets = [\"a\"]\n    add variantSets = [\"b\"]", ""),
        ["b"]
    );
    assert_eq!(
        sets(
            "variantSets = [\"a\", \"b\"]\n    prepend variantSets = [\"c\"]",
            ""
        ),
        ["a", "b"]
    );
    let late = "    variantSet \"a\" = {\n        \"x\" {\n        }\n    }";
    assert_eq!(
        sets(
            "variantSets = [\"a\", \"b\"]\n    variantSets = [\"b\"]",
            late
        ),
        ["b"]
    );
    assert_eq!(sets("variantSets = [\"b\"]", late), ["b", "a"]);
    // Repeating a variant in one statement lists it twice, both with the last contents.
    let layer = read(&prim_body("variantSet \"v\" = {\n        \"b\" {\n            float x = 1\n        }\n        \"b\" {\n            float y = 2\n        }\n    }"))
        .expect("a repeated variant");
    let variants = &layer.root_prims[0].variant_sets[0].variants;
    assert_eq!(variants.len(), 2);
    assert!(
        variants
            .iter()
            .all(|v| v.prim.properties.len() == 1 && v.prim.property("y").is_some())
    );
    let layer = read(&prim_body("custom rel r\n    varying rel r\n    rel r")).expect("rels");
    let r = &layer.root_prims[0].properties[0];
    assert!(r.custom(), "custom is never cleared by a re-declaration");
    assert_eq!(
        r.variability().as_str(),
        "uniform",
        "the last relationship statement wins"
    );
    // Time samples land in a map compared with `<` only: a NaN time overwrites the first
    // sample, or, read first, swallows all later ones.
    for (samples, times) in [
        ("1: 10, 2: 20, 1: 30", vec![1.0, 2.0]),
        ("0: 100, nan: 101", vec![0.0]),
        ("nan: 0, 0.1: 1, -1: 1", vec![f64::NAN]),
        ("-0: 1, 0: 2", vec![-0.0]),
    ] {
        let text = prim_body(&format!("double d.timeSamples = {{ {samples} }}"));
        let layer = read(&text).expect("time samples");
        let Some(read_samples) = layer.root_prims[0]
            .property("d")
            .and_then(|p| p.time_samples())
        else {
            panic!("time samples");
        };
        let got: Vec<f64> = read_samples.value.iter().map(|s| s.time).collect();
        assert_eq!(got.len(), times.len(), "{samples}");
        for (g, t) in got.iter().zip(&times) {
            assert!(g.total_cmp(t).is_eq(), "{samples}: {got:?}");
        }
    }
    let layer = read("#usda 1.0\ndef \"x\\0y\"\n{\n}\n").expect("NUL in a prim name");
    assert_eq!(layer.root_prims[0].name, "x");
}
