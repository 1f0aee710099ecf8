//! Layers usd-core cannot compose (its `Stage.Open` does not return on them), marked by
//! a line `# beyond usd-core: <why>`. The usd-core cross-checks leave them out and say so.

use std::path::PathBuf;

const MARKER: &str = "# beyond usd-core:";

/// `files` without the marked layers; prints each one left out, with its reason.
pub fn composable_by_usd_core(files: Vec<PathBuf>) -> Vec<PathBuf> {
    files
        .into_iter()
        .filter(|file| {
            let text = std::fs::read_to_string(file).unwrap_or_default();
            match text.lines().find_map(|l| l.trim().strip_prefix(MARKER)) {
                Some(why) => {
                    eprintln!("SKIP {}: {}", file.display(), why.trim());
                    false
                }
                None => true,
            }
        })
        .collect()
}
