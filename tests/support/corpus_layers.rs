//! Every `.usda` layer under `corpus/`, sorted.

use std::path::{Path, PathBuf};

pub fn corpus_layers() -> Vec<PathBuf> {
    let mut layers = Vec::new();
    let mut pending = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus")];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).expect("corpus is readable") {
            let path = entry.expect("corpus entry").path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "usda") {
                layers.push(path);
            }
        }
    }
    layers.sort();
    layers
}
