//! Every rule's doc (`rules/<id>.md`) is executable: each example section's layers are
//! written to a temp folder, checked with all rules, and the diagnostics must be exactly
//! the ones the doc lists. A rule without a doc, or a doc without a rule, fails.

use std::path::{Path, PathBuf};

use luxlint::check::{Options, check_file};

/// One `## Example` / `## Use instead` section: its files and expected concise lines.
struct Section {
    title: String,
    files: Vec<(String, String)>,
    expected: Vec<String>,
}

fn front_matter(doc: &str) -> Vec<(String, String)> {
    let body = doc
        .strip_prefix("---\n")
        .and_then(|d| d.split_once("\n---\n"))
        .map(|(f, _)| f);
    body.unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

fn sections(doc: &str) -> Vec<Section> {
    let mut out: Vec<Section> = Vec::new();
    let mut lines = doc.lines();
    let mut current: Option<Section> = None;
    while let Some(line) = lines.next() {
        if let Some(title) = line.strip_prefix("## ") {
            if let Some(s) = current.take() {
                out.push(s);
            }
            if title == "Example" || title == "Use instead" || title.starts_with("Example:") {
                current = Some(Section {
                    title: title.to_string(),
                    files: Vec::new(),
                    expected: Vec::new(),
                });
            }
            continue;
        }
        let Some(section) = current.as_mut() else {
            continue;
        };
        if let Some(info) = line.strip_prefix("```") {
            let block: Vec<&str> = lines
                .by_ref()
                .take_while(|l| !l.starts_with("```"))
                .collect();
            // Any block with `file=NAME` is a file of the example (usda layers, IES profiles).
            if let Some(name) = info
                .split_whitespace()
                .find_map(|w| w.strip_prefix("file="))
            {
                section
                    .files
                    .push((name.trim().to_string(), block.join("\n") + "\n"));
            } else if info == "diagnostics" {
                section.expected = block.iter().map(|l| l.to_string()).collect();
            }
        }
    }
    out.extend(current);
    out
}

fn run(section: &Section, dir: &Path) -> Vec<String> {
    for (name, text) in &section.files {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
    }
    let root = dir.join(&section.files[0].0);
    let report = check_file(&root, &Options::default());
    let dir = std::fs::canonicalize(dir).unwrap();
    report
        .diagnostics
        .iter()
        .map(|d| {
            let line = luxlint::report::concise_line(d);
            let abs = std::fs::canonicalize(&d.position.file)
                .unwrap_or_else(|_| d.position.file.to_path_buf());
            let rel = abs.strip_prefix(&dir).map(Path::to_path_buf).unwrap_or(abs);
            line.replacen(
                &d.position.file.display().to_string(),
                &rel.display().to_string(),
                1,
            )
        })
        .collect()
}

fn docs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("rules")
}

#[test]
fn every_rule_has_a_doc_and_every_doc_a_rule() {
    let mut doc_ids: Vec<String> = std::fs::read_dir(docs_dir())
        .unwrap()
        .flatten()
        .filter_map(|e| {
            e.file_name()
                .to_str()?
                .strip_suffix(".md")
                .map(str::to_string)
        })
        .collect();
    doc_ids.sort();
    let mut rule_ids: Vec<String> = luxlint::rules::all()
        .iter()
        .map(|r| r.meta().id.to_string())
        .collect();
    rule_ids.sort();
    assert_eq!(
        doc_ids, rule_ids,
        "rules/*.md and the registry must list the same rules"
    );
}

#[test]
fn docs_front_matter_matches_the_rules() {
    for rule in luxlint::rules::all() {
        let m = rule.meta();
        let fm = front_matter(m.doc);
        let get = |k: &str| fm.iter().find(|(key, _)| key == k).map(|(_, v)| v.as_str());
        assert_eq!(get("id"), Some(m.id), "{}: front matter id", m.id);
        assert_eq!(
            get("category"),
            Some(m.category.as_str()),
            "{}: category",
            m.id
        );
        assert_eq!(
            get("severity"),
            Some(m.severity.as_str()),
            "{}: severity",
            m.id
        );
        assert_eq!(get("fix"), Some(m.fix.as_str()), "{}: fix", m.id);
        assert_eq!(
            get("usd-core"),
            Some(m.usd_core.unwrap_or("none")),
            "{}: usd-core",
            m.id
        );
        for heading in [
            "## What it does",
            "## Why it matters",
            "## Example",
            "## Use instead",
            "## Fix",
        ] {
            assert!(m.doc.contains(heading), "{}: doc lacks `{heading}`", m.id);
        }
    }
}

#[test]
fn every_doc_example_produces_exactly_its_diagnostics() {
    let mut failures = Vec::new();
    let mut examples = 0;
    for rule in luxlint::rules::all() {
        let m = rule.meta();
        let all = sections(m.doc);
        assert!(
            all.iter()
                .any(|s| s.title.starts_with("Example") && !s.expected.is_empty()),
            "{}: needs an example with diagnostics",
            m.id
        );
        for (i, section) in all.iter().enumerate() {
            assert!(
                !section.files.is_empty(),
                "{}: section `{}` has no usda block",
                m.id,
                section.title
            );
            let dir = std::env::temp_dir().join(format!(
                "luxlint-doc-{}-{}-{i}",
                std::process::id(),
                m.id
            ));
            let _ = std::fs::remove_dir_all(&dir);
            let actual = run(section, &dir);
            let _ = std::fs::remove_dir_all(&dir);
            examples += 1;
            if actual != section.expected {
                failures.push(format!(
                    "{} / {}:\n  expected:\n    {}\n  actual:\n    {}",
                    m.id,
                    section.title,
                    section.expected.join("\n    "),
                    actual.join("\n    ")
                ));
            }
        }
    }
    eprintln!("rule docs: {examples} examples run");
    assert!(
        failures.is_empty(),
        "doc examples disagree:\n{}",
        failures.join("\n")
    );
}
