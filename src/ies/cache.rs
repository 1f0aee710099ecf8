//! A per-run cache of parsed IES files, shared by every light that names the same file.

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use super::{IesError, IesProfile, parse_with_loader};

type Entry = Arc<OnceLock<Arc<Result<IesProfile, IesError>>>>;

/// Parsed profiles keyed by resolved path. Thread-safe: concurrent requests for one path
/// wait for a single load; different paths load in parallel.
#[derive(Debug, Default)]
pub struct IesCache {
    entries: Mutex<HashMap<PathBuf, Entry>>,
}

impl IesCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// The profile at `path` (already resolved by the caller), reading it with `loader` the
    /// first time only. `loader` also reads a `TILT=<file>` next to it.
    pub fn get_or_load<F>(&self, path: &Path, loader: F) -> Arc<Result<IesProfile, IesError>>
    where
        F: Fn(&Path) -> io::Result<Vec<u8>>,
    {
        let entry = {
            // A panic elsewhere while holding the lock leaves the map itself intact.
            let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
            Arc::clone(entries.entry(path.to_path_buf()).or_default())
        };
        Arc::clone(entry.get_or_init(|| Arc::new(load_profile(path, &loader))))
    }

    /// How many distinct paths have been requested.
    pub fn len(&self) -> usize {
        self.entries.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Reads and parses the IES file at `path` with `loader`, loading its external tilt file
/// too. A read failure is an [`IesError`] with line 0.
pub fn load_profile<F>(path: &Path, loader: F) -> Result<IesProfile, IesError>
where
    F: Fn(&Path) -> io::Result<Vec<u8>>,
{
    let bytes = loader(path).map_err(|error| IesError {
        line: 0,
        column: 0,
        message: format!("cannot read IES file `{}`: {error}", path.display()),
    })?;
    parse_with_loader(&bytes, path, loader)
}
