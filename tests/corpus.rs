//! The bundled corpus: every layer under `corpus/` is checked as a root layer (as
//! `luxlint check corpus` does), and the diagnostics must be exactly the ones its lines
//! announce with `# expect: rule-id[, rule-id]` comments. Every rule needs a corpus case.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use luxlint::check::{Options, check_files, discover};

type Expectations = BTreeMap<(PathBuf, u32), Vec<String>>;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus")
}

fn expectations(files: &[PathBuf]) -> Expectations {
    let mut out = Expectations::new();
    for file in files {
        let text = std::fs::read_to_string(file).unwrap_or_default();
        for (i, line) in text.lines().enumerate() {
            if let Some((_, rules)) = line.split_once("# expect:") {
                let ids = rules
                    .split(',')
                    .map(|r| r.trim().to_string())
                    .filter(|r| !r.is_empty());
                out.entry((canonical(file), i as u32 + 1))
                    .or_default()
                    .extend(ids);
            }
        }
    }
    for ids in out.values_mut() {
        ids.sort();
    }
    out
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

#[test]
fn corpus_diagnostics_are_exactly_the_announced_ones() {
    let files = discover(&[corpus()]);
    assert!(files.len() >= 8, "the corpus has {} layers", files.len());
    let expected = expectations(&files);
    let reports = check_files(&files, &Options::default());
    let mut actual = Expectations::new();
    for d in reports.iter().flat_map(|r| &r.diagnostics) {
        actual
            .entry((canonical(&d.position.file), d.position.line))
            .or_default()
            .push(d.rule.to_string());
    }
    for ids in actual.values_mut() {
        ids.sort();
    }
    let show = |m: &Expectations| {
        m.iter()
            .map(|((f, l), ids)| {
                format!(
                    "  {}:{l}: {}",
                    f.strip_prefix(canonical(&corpus())).unwrap_or(f).display(),
                    ids.join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let missing: Expectations = expected
        .iter()
        .filter(|(k, v)| actual.get(*k) != Some(v))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let extra: Expectations = actual
        .iter()
        .filter(|(k, v)| expected.get(*k) != Some(v))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "corpus expectations differ.\nexpected but not produced (or produced differently):\n{}\nproduced but not expected:\n{}",
        show(&missing),
        show(&extra)
    );
}

#[test]
fn every_rule_has_a_corpus_case() {
    let files = discover(&[corpus()]);
    let expected = expectations(&files);
    let announced: Vec<&String> = expected.values().flatten().collect();
    let missing: Vec<&str> = luxlint::rules::all()
        .iter()
        .map(|r| r.meta().id)
        .filter(|id| !announced.iter().any(|a| a == id))
        .collect();
    assert!(
        missing.is_empty(),
        "rules without a corpus case: {missing:?}"
    );
}
