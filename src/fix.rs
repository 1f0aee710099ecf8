//! Applying fixes: only the spans a fix names change, every other byte stays; files are
//! written atomically (temp file + rename) and re-checked, and a file whose re-check shows
//! anything but the fixed diagnostics gone is restored. Nothing is ever lost.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::check::{FileReport, Located, Options, check_file};
use crate::lint::FixAvailability;

/// Which fixes to apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixMode {
    pub unsafe_fixes: bool,
}

/// The outcome for one edited file.
#[derive(Debug)]
pub struct FileFix {
    pub path: PathBuf,
    pub original: String,
    pub fixed: String,
    pub applied: usize,
    /// Why the file was left untouched, if it was.
    pub refused: Option<String>,
}

fn applicable(d: &Located, mode: FixMode) -> bool {
    d.fix.as_ref().is_some_and(|f| match f.applicability {
        FixAvailability::Safe => true,
        FixAvailability::Unsafe => mode.unsafe_fixes,
        FixAvailability::None => false,
    })
}

/// The fixed text of every file some applicable fix edits (nothing is written).
pub fn plan(reports: &[FileReport], mode: FixMode) -> Vec<FileFix> {
    let mut by_file: BTreeMap<PathBuf, Vec<(usize, usize, String)>> = BTreeMap::new();
    let mut counts: BTreeMap<PathBuf, usize> = BTreeMap::new();
    for d in reports
        .iter()
        .flat_map(|r| &r.diagnostics)
        .filter(|d| applicable(d, mode))
    {
        let Some(fix) = &d.fix else { continue };
        let edits: Vec<_> = fix
            .edits
            .iter()
            .map(|e| {
                (
                    e.position.file.clone(),
                    e.position.span.start as usize,
                    e.position.span.end as usize,
                    e.replacement.clone(),
                )
            })
            .collect();
        // A fix is all-or-nothing: skip it if any of its edits overlaps an accepted one.
        let overlaps = edits.iter().any(|(file, start, end, _)| {
            by_file.get(file).is_some_and(|accepted| {
                accepted
                    .iter()
                    .any(|(s, e, _)| start < e && s < end || (start == s && end == e))
            })
        });
        if overlaps {
            continue;
        }
        for (file, start, end, replacement) in edits {
            *counts.entry(file.clone()).or_default() += 1;
            by_file
                .entry(file)
                .or_default()
                .push((start, end, replacement));
        }
    }
    by_file
        .into_iter()
        .map(|(path, mut edits)| {
            let original = std::fs::read_to_string(&path).unwrap_or_default();
            edits.sort_by_key(|(s, _, _)| std::cmp::Reverse(*s));
            let mut fixed = original.clone();
            let mut refused = None;
            for (start, end, replacement) in &edits {
                if *end > fixed.len()
                    || !fixed.is_char_boundary(*start)
                    || !fixed.is_char_boundary(*end)
                {
                    refused = Some("an edit does not fall on the file's text".to_string());
                    break;
                }
                fixed.replace_range(*start..*end, replacement);
            }
            let applied = counts.get(&path).copied().unwrap_or(0);
            FileFix {
                path,
                original,
                fixed,
                applied,
                refused,
            }
        })
        .collect()
}

fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.luxlint-tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// Key of a diagnostic that survives edits elsewhere in the file.
fn key(d: &Located) -> (String, Option<String>, Option<String>, String) {
    (
        d.rule.to_string(),
        d.prim.clone(),
        d.property.clone(),
        d.position.file.display().to_string(),
    )
}

/// Writes the planned fixes, re-checks each root, and restores any file whose re-check
/// does not show exactly the fixed diagnostics gone.
pub fn apply(
    plans: &mut [FileFix],
    reports: &[FileReport],
    roots: &[PathBuf],
    options: &Options,
    mode: FixMode,
) {
    let before: Vec<_> = reports.iter().flat_map(|r| &r.diagnostics).collect();
    for plan in plans.iter_mut().filter(|p| p.refused.is_none()) {
        if let Err(e) = write_atomically(&plan.path, &plan.fixed) {
            plan.refused = Some(format!("cannot write: {e}"));
            continue;
        }
        let file = crate::lint::display_path(&plan.path);
        let fixed_here: Vec<_> = before
            .iter()
            .filter(|d| applicable(d, mode) && d.position.file == file)
            .map(|d| key(d))
            .collect();
        let mut after = Vec::new();
        let mut unreadable = false;
        for root in roots {
            let report = check_file(root, options);
            unreadable |= report.path == plan.path && report.status != crate::check::FileStatus::Ok;
            after.extend(report.diagnostics);
        }
        let still_there = after.iter().any(|d| fixed_here.contains(&key(d)));
        let new_ones = after
            .iter()
            .filter(|d| d.position.file == file)
            .any(|d| !before.iter().any(|b| key(b) == key(d)));
        if unreadable || still_there || new_ones {
            let _ = write_atomically(&plan.path, &plan.original);
            plan.refused = Some(if unreadable {
                "the fixed file would not read back".to_string()
            } else if still_there {
                "the diagnostic is still there after the fix".to_string()
            } else {
                "the fix would cause new diagnostics".to_string()
            });
        }
    }
}

/// A unified diff of one file's change.
pub fn unified_diff(path: &Path, before: &str, after: &str) -> String {
    let a: Vec<&str> = before.lines().collect();
    let b: Vec<&str> = after.lines().collect();
    // Longest common subsequence table (files are small; fixes touch few lines).
    let (n, m) = (a.len(), b.len());
    let mut lcs = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let mut ops = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < n || j < m {
        if i < n && j < m && a[i] == b[j] {
            ops.push((' ', a[i]));
            i += 1;
            j += 1;
        } else if i < n && (j == m || lcs[i + 1][j] >= lcs[i][j + 1]) {
            ops.push(('-', a[i]));
            i += 1;
        } else {
            ops.push(('+', b[j]));
            j += 1;
        }
    }
    let mut out = format!("--- {0}\n+++ {0}\n", path.display());
    let changed: Vec<usize> = ops
        .iter()
        .enumerate()
        .filter(|(_, (k, _))| *k != ' ')
        .map(|(i, _)| i)
        .collect();
    let mut k = 0;
    while k < changed.len() {
        let start = changed[k].saturating_sub(3);
        let mut end = (changed[k] + 4).min(ops.len());
        while k + 1 < changed.len() && changed[k + 1] < end + 3 {
            k += 1;
            end = (changed[k] + 4).min(ops.len());
        }
        let old_start = ops[..start].iter().filter(|(k, _)| *k != '+').count() + 1;
        let new_start = ops[..start].iter().filter(|(k, _)| *k != '-').count() + 1;
        let old_len = ops[start..end].iter().filter(|(k, _)| *k != '+').count();
        let new_len = ops[start..end].iter().filter(|(k, _)| *k != '-').count();
        out.push_str(&format!(
            "@@ -{old_start},{old_len} +{new_start},{new_len} @@\n"
        ));
        for (kind, line) in &ops[start..end] {
            out.push(*kind);
            out.push_str(line);
            out.push('\n');
        }
        k += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diff_shows_the_changed_line_with_context() {
        let diff = unified_diff(Path::new("a.usda"), "a\nb\nc\n", "a\nB\nc\n");
        assert!(diff.contains("@@ -1,3 +1,3 @@"), "{diff}");
        assert!(diff.contains("-b\n+B\n"), "{diff}");
    }
}
