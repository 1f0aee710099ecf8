//! Test scenes: layer files in a scratch directory of their own, removed when dropped.

use std::path::PathBuf;

use crate::compose::{LayerId, LayerSet};

/// A scratch directory of layer files, removed when dropped.
pub(crate) struct Scene(pub PathBuf);

impl Scene {
    /// Writes `files` (paths relative to the scene, and their text) into a fresh directory,
    /// one per call: tests that share a name run in parallel, and one's drop removed the
    /// directory another was reading.
    pub fn new(name: &str, files: &[(&str, &str)]) -> Scene {
        static SCENES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let serial = SCENES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "luxlint-scene-{name}-{}-{serial}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        for (rel, text) in files {
            let path = dir.join(rel);
            std::fs::create_dir_all(path.parent().expect("a parent")).expect("mkdir");
            std::fs::write(&path, text).expect("write a layer");
        }
        Scene(dir)
    }

    /// The scene's layer set, loaded from its `root.usda`, and the root layer's id.
    pub fn load(&self) -> (LayerSet, LayerId) {
        let mut layers = LayerSet::default();
        let root = layers
            .load_closure(&self.0.join("root.usda"))
            .expect("the root layer loads");
        (layers, root)
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
