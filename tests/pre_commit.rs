//! The real `pre-commit` (the pip package) runs this checkout's `.pre-commit-hooks.yaml`
//! from a temp git repository with a good and a bad layer: the hook must pass on the good
//! one and fail on the bad one. Skips, saying why, without pre-commit, git or cargo.
//!
//! pre-commit builds the hook with `cargo install` (release). CARGO_TARGET_DIR points
//! into this checkout's target/ so later runs only rebuild luxlint itself, and
//! PRE_COMMIT_HOME too, so an unchanged commit is not built twice.

#[path = "support/cross_check.rs"]
mod cross_check;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(cmd: &str, args: &[&str], cwd: &Path) -> Option<Output> {
    Command::new(cmd)
        .args(args)
        .current_dir(cwd)
        .env("GIT_AUTHOR_NAME", "luxlint test")
        .env("GIT_AUTHOR_EMAIL", "test@example.invalid")
        .env("GIT_COMMITTER_NAME", "luxlint test")
        .env("GIT_COMMITTER_EMAIL", "test@example.invalid")
        .output()
        .ok()
}

fn ok(cmd: &str, args: &[&str], cwd: &Path) -> String {
    let out = run(cmd, args, cwd).unwrap_or_else(|| panic!("{cmd} runs"));
    assert!(
        out.status.success(),
        "{cmd} {args:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

fn available(cmd: &str) -> bool {
    run(cmd, &["--version"], Path::new(".")).is_some_and(|o| o.status.success())
}

fn temp(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("luxlint-pre-commit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository and commit pre-commit should take the hook from: this checkout at HEAD
/// when it is clean, else a one-commit snapshot of its working tree (pre-commit only
/// clones commits, and the test must test the code as it is).
fn hook_source(checkout: &Path) -> (PathBuf, String) {
    let dirty = ok("git", &["status", "--porcelain"], checkout);
    if dirty.is_empty() {
        return (
            checkout.to_path_buf(),
            ok("git", &["rev-parse", "HEAD"], checkout),
        );
    }
    eprintln!("the checkout has uncommitted changes: the hook comes from a snapshot of them");
    let snapshot = temp("snapshot");
    let files = ok(
        "git",
        &[
            "ls-files",
            "--cached",
            "--others",
            "--exclude-standard",
            "-z",
        ],
        checkout,
    );
    for rel in files.split('\0').filter(|f| !f.is_empty()) {
        let from = checkout.join(rel);
        if !from.is_file() {
            continue; // deleted in the working tree
        }
        let to = snapshot.join(rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(&from, &to).unwrap();
    }
    ok("git", &["init", "-q"], &snapshot);
    ok("git", &["add", "-A"], &snapshot);
    ok("git", &["commit", "-q", "-m", "snapshot"], &snapshot);
    let rev = ok("git", &["rev-parse", "HEAD"], &snapshot);
    (snapshot, rev)
}

#[test]
fn pre_commit_fails_on_the_bad_layer_and_passes_on_the_good_one() {
    for tool in ["pre-commit", "git", "cargo"] {
        if !available(tool) {
            let why = format!("`{tool}` is not available (pip install pre-commit; .ci/run does)");
            cross_check::skip("the pre-commit hook", &why);
            return;
        }
    }
    let checkout = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (repo, rev) = hook_source(checkout);
    let project = temp("project");
    ok("git", &["init", "-q"], &project);
    std::fs::write(
        project.join(".pre-commit-config.yaml"),
        format!(
            "repos:\n  - repo: {}\n    rev: {rev}\n    hooks:\n      - id: luxlint\n        args: [--format, concise]\n",
            repo.display()
        ),
    )
    .unwrap();
    std::fs::write(
        project.join("good.usda"),
        "#usda 1.0\ndef SphereLight \"Key\"\n{\n    float inputs:intensity = 5\n}\n",
    )
    .unwrap();
    std::fs::write(
        project.join("bad.usda"),
        "#usda 1.0\ndef SphereLight \"Key\" {\n    float inputs:intensity = 5 }\n",
    )
    .unwrap();
    std::fs::write(
        project.join("notes.txt"),
        "not a layer: the hook must not see it\n",
    )
    .unwrap();
    ok("git", &["add", "-A"], &project);
    let target = checkout.join("target");
    let pre_commit = |files: &[&str]| {
        let mut args = vec!["run", "luxlint", "--color", "never", "--files"];
        args.extend_from_slice(files);
        Command::new("pre-commit")
            .args(&args)
            .current_dir(&project)
            .env("PRE_COMMIT_HOME", target.join("pre-commit-home"))
            .env("CARGO_TARGET_DIR", target.join("pre-commit-build"))
            .output()
            .expect("pre-commit runs")
    };
    let good = pre_commit(&["good.usda", "notes.txt"]);
    let good_out =
        String::from_utf8_lossy(&good.stdout).into_owned() + &String::from_utf8_lossy(&good.stderr);
    assert!(
        good.status.success(),
        "the good layer must pass:\n{good_out}"
    );
    assert!(good_out.contains("Passed"), "{good_out}");
    let bad = pre_commit(&["good.usda", "bad.usda"]);
    let bad_out =
        String::from_utf8_lossy(&bad.stdout).into_owned() + &String::from_utf8_lossy(&bad.stderr);
    assert_eq!(
        bad.status.code(),
        Some(1),
        "the bad layer must fail:\n{bad_out}"
    );
    assert!(
        bad_out.contains("bad.usda:3:5: error[syntax-error]"),
        "the hook shows luxlint's finding:\n{bad_out}"
    );
    let _ = std::fs::remove_dir_all(&project);
    if repo != checkout {
        let _ = std::fs::remove_dir_all(&repo);
    }
}
