//! Applying fixes. Only the spans a fix names change and every other byte stays; a fix
//! only edits layers that were checked (named or found under a checked folder); files are
//! written atomically (temp file in the same folder, then rename, keeping permissions);
//! the written file is read back and every root that uses it re-checked, and a file whose
//! re-check shows anything but the fixed diagnostics gone is restored byte for byte.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::check::{FileReport, Job, Located, check_file};
use crate::lint::FixAvailability;

/// Which fixes to apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixMode {
    pub unsafe_fixes: bool,
}

/// Identifies a diagnostic across edits elsewhere in its file (spans move, these do not).
type Key = (&'static str, Option<Box<str>>, Option<Box<str>>, PathBuf);

/// The planned (and, after [`apply`], the actual) change to one layer.
#[derive(Debug)]
pub struct FileFix {
    /// Canonical path of the layer.
    pub path: PathBuf,
    pub original: String,
    pub fixed: String,
    /// How many fixes the change holds.
    pub applied: usize,
    /// The diagnostics it fixes.
    fixed_keys: Vec<Key>,
    /// Why the file was left untouched, if it was.
    pub refused: Option<String>,
}

impl FileFix {
    /// The path as reports show it.
    pub fn display_path(&self) -> PathBuf {
        crate::check::report_path(&self.path)
    }
}

fn applicable(d: &Located, mode: FixMode) -> bool {
    d.fix.as_ref().is_some_and(|f| match f.applicability {
        FixAvailability::Safe => true,
        FixAvailability::Unsafe => mode.unsafe_fixes,
        FixAvailability::None => false,
    })
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

fn key(d: &Located) -> Key {
    (
        d.rule,
        d.prim.as_deref().map(Box::from),
        d.property.as_deref().map(Box::from),
        canonical(&d.position.file),
    )
}

/// One accepted edit: byte range, replacement, and the text the range must still hold
/// (None when the report kept no such text: then the file is left untouched).
struct PlannedEdit {
    start: usize,
    end: usize,
    replacement: String,
    expected: Option<Box<str>>,
}

/// The fixed text of every checked layer that some applicable fix edits; nothing is
/// written. A fix is all or nothing: it is skipped when one of its edits overlaps an edit
/// already accepted, or edits a layer that was not checked (a shared asset outside the
/// given paths). Skipped fixes stay reported; a later round can take them.
pub fn plan(reports: &[FileReport], mode: FixMode) -> Vec<FileFix> {
    let checked: HashSet<PathBuf> = reports.iter().map(|r| canonical(&r.path)).collect();
    let mut by_file: BTreeMap<PathBuf, (Vec<PlannedEdit>, Vec<Key>)> = BTreeMap::new();
    for d in reports
        .iter()
        .flat_map(|r| &r.diagnostics)
        .filter(|d| applicable(d, mode))
    {
        let Some(fix) = &d.fix else { continue };
        let edits: Vec<(PathBuf, PlannedEdit)> = fix
            .edits
            .iter()
            .map(|e| {
                (
                    canonical(&e.position.file),
                    PlannedEdit {
                        start: e.position.span.start as usize,
                        end: e.position.span.end as usize,
                        replacement: e.replacement.clone(),
                        expected: e.original.clone(),
                    },
                )
            })
            .collect();
        let outside = edits.iter().any(|(file, _)| !checked.contains(file));
        let overlaps = edits.iter().any(|(file, edit)| {
            by_file.get(file).is_some_and(|(accepted, _)| {
                accepted.iter().any(|a| {
                    edit.start < a.end && a.start < edit.end
                        || (edit.start == a.start && edit.end == a.end)
                })
            })
        });
        if edits.is_empty() || outside || overlaps {
            continue;
        }
        let mut files_touched = Vec::new();
        for (file, edit) in edits {
            files_touched.push(file.clone());
            by_file.entry(file).or_default().0.push(edit);
        }
        files_touched.sort();
        files_touched.dedup();
        for file in files_touched {
            by_file.entry(file).or_default().1.push(key(d));
        }
    }
    by_file
        .into_iter()
        .map(|(path, (mut edits, fixed_keys))| {
            let mut refused = None;
            let original = match std::fs::read_to_string(&path) {
                Ok(text) => text,
                Err(e) => {
                    refused = Some(format!("cannot read it: {e}"));
                    String::new()
                }
            };
            // Apply from the end so earlier offsets stay valid.
            edits.sort_by_key(|e| std::cmp::Reverse((e.start, e.end)));
            let mut fixed = original.clone();
            for edit in &edits {
                if refused.is_some() {
                    break;
                }
                let Some(expected) = edit.expected.as_deref() else {
                    refused = Some("its check kept no text to compare the fixes with".to_string());
                    break;
                };
                if fixed.get(edit.start..edit.end) != Some(expected) {
                    refused = Some("it changed since it was checked".to_string());
                    break;
                }
                fixed.replace_range(edit.start..edit.end, &edit.replacement);
            }
            if refused.is_some() {
                fixed = original.clone();
            }
            FileFix {
                path,
                original,
                fixed,
                applied: fixed_keys.len(),
                fixed_keys,
                refused,
            }
        })
        .collect()
}

/// Writes `text` to a temp file beside `path` (same permissions), flushes it to disk, and
/// renames it over `path`, so a reader sees the old file or the new one, never a mix.
pub fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.luxlint-{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(text.as_bytes())?;
        file.sync_all()?;
        if let Ok(meta) = std::fs::metadata(path) {
            std::fs::set_permissions(&tmp, meta.permissions())?;
        }
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn counts<'a>(diagnostics: impl Iterator<Item = &'a Located>, file: &Path) -> HashMap<Key, usize> {
    let mut out = HashMap::new();
    for d in diagnostics {
        let k = key(d);
        if k.3 == file {
            *out.entry(k).or_default() += 1;
        }
    }
    out
}

/// Why a re-check after writing a fix does not confirm it, if it does not.
fn verify(plan: &FileFix, before: &HashMap<Key, usize>, after: &[FileReport]) -> Option<String> {
    if after
        .iter()
        .any(|r| r.status != crate::check::FileStatus::Ok)
    {
        return Some("the fixed layer would not read back".to_string());
    }
    let after_counts = counts(after.iter().flat_map(|r| &r.diagnostics), &plan.path);
    let mut expected = before.clone();
    for k in &plan.fixed_keys {
        if let Some(n) = expected.get_mut(k) {
            *n = n.saturating_sub(1);
        }
    }
    for (k, n) in &after_counts {
        let allowed = expected.get(k).copied().unwrap_or(0);
        if *n > allowed {
            return Some(if plan.fixed_keys.contains(k) {
                format!("the `{}` diagnostic is still there after the fix", k.0)
            } else {
                format!("the fix would cause a new `{}` diagnostic", k.0)
            });
        }
    }
    None
}

/// Writes the planned fixes, re-checks the roots that use each fixed layer, and restores
/// any layer whose re-check does not show exactly the fixed diagnostics gone. `jobs` are
/// the checks `reports` came from, in the same order.
pub fn apply(plans: &mut [FileFix], reports: &[FileReport], jobs: &[Job]) {
    for plan in plans.iter_mut().filter(|p| p.refused.is_none()) {
        let mode = match plan.path.extension().and_then(|e| e.to_str()) {
            Some("sdf") => crate::usda::HeaderMode::Import,
            _ => crate::usda::HeaderMode::Usda,
        };
        if let Err(e) = crate::usda::parse_layer(&plan.fixed, mode) {
            plan.refused = Some(format!("the fix would not parse: {}", e.message));
            continue;
        }
        if let Err(e) = write_atomically(&plan.path, &plan.fixed) {
            plan.refused = Some(format!("cannot write it: {e}"));
            continue;
        }
        let written = std::fs::read_to_string(&plan.path).ok();
        let refusal = if written.as_deref() != Some(plan.fixed.as_str()) {
            Some("it did not read back as written".to_string())
        } else {
            let users: Vec<usize> = reports
                .iter()
                .enumerate()
                .filter(|(_, r)| r.layers.contains(&plan.path))
                .map(|(i, _)| i)
                .collect();
            let before = counts(
                users.iter().flat_map(|&i| &reports[i].diagnostics),
                &plan.path,
            );
            let mut after: Vec<FileReport> = users
                .iter()
                .filter_map(|&i| jobs.get(i))
                .map(|job| check_file(job.path, job.options))
                .collect();
            // `reports` were deduplicated across roots; count the re-check the same way.
            crate::check::dedup_shared(&mut after);
            verify(plan, &before, &after)
        };
        if let Some(why) = refusal {
            plan.refused = Some(match write_atomically(&plan.path, &plan.original) {
                Ok(()) => why,
                Err(e) => format!("{why}; RESTORING THE ORIGINAL FAILED: {e}"),
            });
        }
    }
}

/// A unified diff of one file's change (three lines of context).
pub fn unified_diff(path: &Path, before: &str, after: &str) -> String {
    let a: Vec<&str> = before.split_inclusive('\n').collect();
    let b: Vec<&str> = after.split_inclusive('\n').collect();
    // Only the lines between the common prefix and suffix can differ.
    let prefix = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let suffix = a[prefix..]
        .iter()
        .rev()
        .zip(b[prefix..].iter().rev())
        .take_while(|(x, y)| x == y)
        .count();
    let mut ops: Vec<(char, &str)> = a[..prefix].iter().map(|l| (' ', *l)).collect();
    diff_lines(
        &a[prefix..a.len() - suffix],
        &b[prefix..b.len() - suffix],
        &mut ops,
    );
    ops.extend(a[a.len() - suffix..].iter().map(|l| (' ', *l)));
    // Lines of the old and new file before each op, for the hunk headers.
    let mut old_before = Vec::with_capacity(ops.len() + 1);
    let mut new_before = Vec::with_capacity(ops.len() + 1);
    let (mut old, mut new) = (0, 0);
    for (kind, _) in &ops {
        old_before.push(old);
        new_before.push(new);
        old += usize::from(*kind != '+');
        new += usize::from(*kind != '-');
    }
    old_before.push(old);
    new_before.push(new);
    let shown = path.display();
    let mut out = format!("--- {shown}\n+++ {shown}\n");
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
        let old_len = old_before[end] - old_before[start];
        let new_len = new_before[end] - new_before[start];
        // An empty range names the line before it (`-0,0` for an empty file), as diff(1).
        let old_start = old_before[start] + usize::from(old_len > 0);
        let new_start = new_before[start] + usize::from(new_len > 0);
        out.push_str(&format!(
            "@@ -{old_start},{old_len} +{new_start},{new_len} @@\n"
        ));
        for (kind, line) in &ops[start..end] {
            out.push(*kind);
            out.push_str(line);
            if !line.ends_with('\n') {
                out.push_str("\n\\ No newline at end of file\n");
            }
        }
        k += 1;
    }
    out
}

/// Appends the diff of lines `a` -> `b` to `ops`. Lines that occur once in each, in the
/// same order (patience diff's anchors), split the work into small gaps, each diffed
/// with a longest-common-subsequence table; a table over the whole window was quadratic
/// in memory (24 GB for 20,000 fixes spread over an 80,000-line layer).
fn diff_lines<'a>(a: &[&'a str], b: &[&'a str], ops: &mut Vec<(char, &'a str)>) {
    let mut occurrences: HashMap<&str, (u32, u32, usize, usize)> = HashMap::new();
    for (i, line) in a.iter().enumerate() {
        let entry = occurrences.entry(line).or_default();
        entry.0 += 1;
        entry.2 = i;
    }
    for (j, line) in b.iter().enumerate() {
        let entry = occurrences.entry(line).or_default();
        entry.1 += 1;
        entry.3 = j;
    }
    let mut unique: Vec<(usize, usize)> = occurrences
        .into_values()
        .filter(|&(in_a, in_b, _, _)| in_a == 1 && in_b == 1)
        .map(|(_, _, i, j)| (i, j))
        .collect();
    unique.sort_unstable();
    let (mut from_a, mut from_b) = (0, 0);
    for (i, j) in increasing_run(&unique)
        .into_iter()
        .chain([(a.len(), b.len())])
    {
        gap_diff(&a[from_a..i], &b[from_b..j], ops);
        if i < a.len() {
            ops.push((' ', a[i]));
        }
        (from_a, from_b) = (i + 1, j + 1);
    }
}

/// The longest subsequence of `pairs` (sorted by their first element) whose second
/// elements increase: patience sorting, O(n log n).
fn increasing_run(pairs: &[(usize, usize)]) -> Vec<(usize, usize)> {
    // tops[k]: index in `pairs` of the smallest tail of an increasing run of length k + 1.
    let mut tops: Vec<usize> = Vec::new();
    let mut previous: Vec<Option<usize>> = vec![None; pairs.len()];
    for (index, &(_, j)) in pairs.iter().enumerate() {
        let pile = tops.partition_point(|&t| pairs[t].1 < j);
        previous[index] = pile.checked_sub(1).map(|p| tops[p]);
        if pile == tops.len() {
            tops.push(index);
        } else {
            tops[pile] = index;
        }
    }
    let mut run = Vec::with_capacity(tops.len());
    let mut at = tops.last().copied();
    while let Some(index) = at {
        run.push(pairs[index]);
        at = previous[index];
    }
    run.reverse();
    run
}

/// Table cells above which a gap is shown as all removed, then all added: still a
/// correct diff, just not the shortest, and memory stays bounded.
const MAX_DIFF_CELLS: usize = 1 << 22;

/// The diff of a gap between anchors, by a longest-common-subsequence table.
fn gap_diff<'a>(a: &[&'a str], b: &[&'a str], ops: &mut Vec<(char, &'a str)>) {
    let (n, m) = (a.len(), b.len());
    if (n + 1).saturating_mul(m + 1) > MAX_DIFF_CELLS {
        ops.extend(a.iter().map(|l| ('-', *l)));
        ops.extend(b.iter().map(|l| ('+', *l)));
        return;
    }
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
    let (mut i, mut j) = (0, 0);
    while i < n || j < m {
        if i < n && j < m && a[i] == b[j] {
            ops.push((' ', a[i]));
            i += 1;
            j += 1;
        } else if i < n && (j == m || lcs[i + 1][j] >= lcs[i][j + 1]) {
            // Removals before additions, as diff(1) shows them.
            ops.push(('-', a[i]));
            i += 1;
        } else {
            ops.push(('+', b[j]));
            j += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::{FileStatus, LocatedEdit, LocatedFix, Position};
    use crate::lint::Severity;
    use crate::source::Span;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("luxlint-fix-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A diagnostic on `file` whose fix replaces each `(needle, replacement)` occurrence.
    fn fixable(file: &Path, text: &str, edits: &[(&str, &str)], how: FixAvailability) -> Located {
        let edits = edits
            .iter()
            .map(|(needle, replacement)| {
                let start = text.find(needle).unwrap();
                let span = Span::new(start, start + needle.len());
                LocatedEdit {
                    position: Position {
                        file: file.into(),
                        line: 1,
                        column: 1,
                        end_line: 1,
                        end_column: 1,
                        span,
                    },
                    replacement: replacement.to_string(),
                    original: Some((*needle).into()),
                }
            })
            .collect::<Vec<_>>();
        Located {
            rule: "test-rule",
            severity: Severity::Warning,
            message: "m".into(),
            position: edits[0].position.clone(),
            prim: Some(format!("/{}", edits[0].original.as_deref().unwrap_or_default()).into()),
            property: None,
            labels: Default::default(),
            help: None,
            fix: Some(Box::new(LocatedFix {
                applicability: how,
                message: "f".into(),
                edits: edits.into(),
            })),
            data: None,
        }
    }

    /// Plans and applies the safe fix of `d`, the one finding of `file`.
    fn apply_safe(file: &Path, d: Located) -> Vec<FileFix> {
        let options = crate::check::Options::default();
        let reports = [report(file, vec![d])];
        let mut plans = plan(
            &reports,
            FixMode {
                unsafe_fixes: false,
            },
        );
        let jobs = [Job {
            path: file,
            options: &options,
        }];
        apply(&mut plans, &reports, &jobs);
        plans
    }

    fn report(file: &Path, diagnostics: Vec<Located>) -> FileReport {
        FileReport {
            path: file.to_path_buf(),
            status: FileStatus::Ok,
            diagnostics: diagnostics.into(),
            layers: vec![canonical(file)],
        }
    }

    #[test]
    fn only_the_edited_spans_change() {
        let dir = temp_dir("spans");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\r\ndef \"Alpha\" {}\t\n\ndef \"Béta\" {}  \n";
        std::fs::write(&file, text).unwrap();
        let d = fixable(
            &file,
            text,
            &[("Alpha", "A"), ("Béta", "Beta_long")],
            FixAvailability::Safe,
        );
        let plans = plan(
            &[report(&file, vec![d])],
            FixMode {
                unsafe_fixes: false,
            },
        );
        assert_eq!(plans.len(), 1);
        assert_eq!(plans[0].refused, None);
        assert_eq!(
            plans[0].fixed,
            "#usda 1.0\r\ndef \"A\" {}\t\n\ndef \"Beta_long\" {}  \n"
        );
        assert_eq!(plans[0].original, text);
    }

    #[test]
    fn unsafe_fixes_need_the_flag_and_overlaps_are_skipped() {
        let dir = temp_dir("modes");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&file, text).unwrap();
        let risky = fixable(&file, text, &[("Alpha", "B")], FixAvailability::Unsafe);
        let reports = [report(&file, vec![risky.clone()])];
        assert!(
            plan(
                &reports,
                FixMode {
                    unsafe_fixes: false
                }
            )
            .is_empty()
        );
        assert_eq!(plan(&reports, FixMode { unsafe_fixes: true }).len(), 1);
        let first = fixable(&file, text, &[("Alpha", "B")], FixAvailability::Safe);
        let second = fixable(&file, text, &[("lph", "X")], FixAvailability::Safe);
        let plans = plan(
            &[report(&file, vec![first, second])],
            FixMode {
                unsafe_fixes: false,
            },
        );
        assert_eq!(plans[0].applied, 1);
        assert_eq!(plans[0].fixed, "#usda 1.0\ndef \"B\" {}\n");
    }

    #[test]
    fn a_file_changed_since_the_check_is_refused() {
        let dir = temp_dir("changed");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&file, text).unwrap();
        let d = fixable(&file, text, &[("Alpha", "B")], FixAvailability::Safe);
        std::fs::write(&file, "#usda 1.0\ndef \"Gamma\" {}\n").unwrap();
        let plans = plan(
            &[report(&file, vec![d])],
            FixMode {
                unsafe_fixes: false,
            },
        );
        assert!(plans[0].refused.as_deref().unwrap().contains("changed"));
        assert_eq!(plans[0].fixed, plans[0].original);
    }

    /// A report made only to be shown keeps no text its fixes replace: a plan from it
    /// leaves the file as it is.
    #[test]
    fn a_fix_without_the_text_it_replaces_is_refused() {
        let dir = temp_dir("not-kept");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&file, text).unwrap();
        let mut d = fixable(&file, text, &[("Alpha", "B")], FixAvailability::Safe);
        if let Some(fix) = &mut d.fix {
            fix.edits[0].original = None;
        }
        let plans = plan(
            &[report(&file, vec![d])],
            FixMode {
                unsafe_fixes: false,
            },
        );
        assert!(
            plans[0]
                .refused
                .as_deref()
                .unwrap()
                .contains("kept no text")
        );
        assert_eq!(plans[0].fixed, text);
    }

    #[test]
    fn edits_to_layers_that_were_not_checked_are_skipped() {
        let dir = temp_dir("outside");
        let (root, asset) = (dir.join("root.usda"), dir.join("asset.usda"));
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&root, text).unwrap();
        std::fs::write(&asset, text).unwrap();
        let d = fixable(&asset, text, &[("Alpha", "B")], FixAvailability::Safe);
        assert!(
            plan(
                &[report(&root, vec![d])],
                FixMode {
                    unsafe_fixes: false
                }
            )
            .is_empty()
        );
    }

    #[test]
    fn a_fix_that_breaks_the_layer_is_never_written() {
        let dir = temp_dir("breaks");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&file, text).unwrap();
        let d = fixable(&file, text, &[("{}", "{")], FixAvailability::Safe);
        let plans = apply_safe(&file, d);
        assert!(
            plans[0]
                .refused
                .as_deref()
                .unwrap()
                .contains("would not parse")
        );
        assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    }

    #[test]
    fn a_fix_that_causes_a_new_diagnostic_is_rolled_back() {
        let dir = temp_dir("new");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&file, text).unwrap();
        // Replacing the prim with one that references a missing asset: unresolved-asset.
        let d = fixable(
            &file,
            text,
            &[("\"Alpha\"", "\"Alpha\" (references = @./gone.usda@)")],
            FixAvailability::Safe,
        );
        let plans = apply_safe(&file, d);
        let why = plans[0].refused.as_deref().unwrap();
        assert!(why.contains("new `unresolved-asset`"), "{why}");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    }

    #[test]
    fn a_clean_fix_is_written_atomically_keeping_permissions() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = temp_dir("clean");
        let file = dir.join("a.usda");
        let text = "#usda 1.0\ndef \"Alpha\" {}\n";
        std::fs::write(&file, text).unwrap();
        std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o640)).unwrap();
        let d = fixable(&file, text, &[("Alpha", "Beta")], FixAvailability::Safe);
        let plans = apply_safe(&file, d);
        assert_eq!(plans[0].refused, None);
        assert_eq!(
            std::fs::read_to_string(&file).unwrap(),
            "#usda 1.0\ndef \"Beta\" {}\n"
        );
        let mode = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains("luxlint-"))
            .collect();
        assert!(leftovers.is_empty(), "temp files left: {leftovers:?}");
    }

    #[test]
    fn diff_shows_the_changed_line_with_context() {
        let diff = unified_diff(Path::new("a.usda"), "a\nb\nc\n", "a\nB\nc\n");
        assert!(diff.contains("@@ -1,3 +1,3 @@"), "{diff}");
        assert!(diff.contains("-b\n+B\n"), "{diff}");
        let far = "x\n".repeat(20);
        let diff = unified_diff(
            Path::new("a.usda"),
            &format!("{far}old\n{far}"),
            &format!("{far}new\n{far}"),
        );
        assert!(diff.contains("@@ -18,7 +18,7 @@"), "{diff}");
        let diff = unified_diff(Path::new("a.usda"), "a\nb", "a\nc");
        assert!(
            diff.contains("-b\n\\ No newline at end of file\n+c\n"),
            "{diff}"
        );
    }

    /// Applies a unified diff to `before`, checking every context and removed line: the
    /// test's independent reading of what `unified_diff` claims.
    fn patch(before: &str, diff: &str) -> String {
        let old: Vec<&str> = before.split_inclusive('\n').collect();
        let mut out = String::new();
        let mut next_old = 0;
        let mut lines = diff.lines().skip(2).peekable();
        while let Some(header) = lines.next() {
            let numbers = header.strip_prefix("@@ -").expect("a hunk header");
            let start: usize = numbers.split(',').next().unwrap().parse().unwrap();
            // An empty old range starts after line `start`, not at it.
            let start = if numbers.split(',').nth(1).unwrap().starts_with("0 ") {
                start
            } else {
                start - 1
            };
            out.extend(old[next_old..start].iter().copied());
            next_old = start;
            while let Some(line) = lines.next_if(|l| !l.starts_with("@@")) {
                let text = &line[1..];
                let no_newline = lines.next_if(|l| l.starts_with('\\')).is_some();
                let full = if no_newline {
                    text.to_string()
                } else {
                    format!("{text}\n")
                };
                match &line[..1] {
                    " " | "-" => {
                        assert_eq!(old[next_old], full, "context or removal at {next_old}");
                        next_old += 1;
                        if line.starts_with(' ') {
                            out.push_str(&full);
                        }
                    }
                    "+" => out.push_str(&full),
                    other => panic!("unexpected diff line kind {other:?}"),
                }
            }
        }
        out.extend(old[next_old..].iter().copied());
        out
    }

    /// Random edits of random line lists (repeated lines, unique lines, insertions,
    /// removals, changes, at the ends too): the diff always turns `before` into `after`.
    #[test]
    fn diffs_of_random_edits_patch_back() {
        let mut seeded = crate::seeded::Seeded::new(0x2545_f491_4f6c_dd1d);
        let mut next = |bound: usize| seeded.below(bound);
        for round in 0..400 {
            let count = next(60);
            let mut before: Vec<String> = (0..count)
                .map(|i| match next(3) {
                    0 => "}\n".to_string(),
                    1 => format!("unique {i}\n"),
                    _ => format!("common {}\n", next(4)),
                })
                .collect();
            let mut after = before.clone();
            for _ in 0..next(8) {
                let at = next(after.len() + 1);
                match next(3) {
                    0 => after.insert(at, format!("new {}\n", next(5))),
                    1 if at < after.len() => {
                        after.remove(at);
                    }
                    _ if at < after.len() => after[at] = format!("changed {}\n", next(5)),
                    _ => {}
                }
            }
            if round % 5 == 0 {
                before.push("last".to_string());
            }
            let (before, after) = (before.concat(), after.concat());
            let diff = unified_diff(Path::new("a.usda"), &before, &after);
            assert_eq!(patch(&before, &diff), after, "round {round}:\n{diff}");
        }
    }

    /// Many fixes spread over a large layer: the diff stays small and correct (a table
    /// over the whole changed window needed 24 GB here).
    #[test]
    fn spread_out_changes_in_a_large_file_diff_in_bounded_memory() {
        let before: String = (0..20_000)
            .map(|i| format!("def SphereLight \"L{i}\"\n{{\n    float intensity = 5\n}}\n"))
            .collect();
        let after = before.replace("float intensity", "float inputs:intensity");
        let diff = unified_diff(Path::new("a.usda"), &before, &after);
        assert_eq!(patch(&before, &diff), after);
        assert_eq!(diff.matches("\n-    float intensity = 5").count(), 20_000);
    }
}
