//! Loading layers once each, resolving asset paths the way Ar's default resolver does,
//! and building layer stacks (a layer and its sublayers, strongest first).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::source::{LineIndex, Span};
use crate::usda::model::{Layer, LayerOffset};
use crate::usda::{HeaderMode, parse_layer};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LayerId(pub u32);

/// A layer read from disk: its text stays loaded so spans can be shown and deferred values
/// parsed on demand.
#[derive(Debug)]
pub struct LoadedLayer {
    pub path: PathBuf,
    pub text: String,
    pub layer: Layer,
    line_index: OnceLock<LineIndex>,
}

impl LoadedLayer {
    pub fn new(path: PathBuf, text: String, layer: Layer) -> Self {
        LoadedLayer {
            path,
            text,
            layer,
            line_index: OnceLock::new(),
        }
    }

    pub fn line_index(&self) -> &LineIndex {
        self.line_index.get_or_init(|| LineIndex::new(&self.text))
    }

    /// The directory relative asset paths in this layer are anchored at.
    pub fn anchor_dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

/// Why a layer could not be loaded.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadError {
    NotFound,
    Io(String),
    NotText,
    Syntax { offset: usize, message: String },
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::NotFound => write!(f, "the file does not exist"),
            LoadError::Io(e) => write!(f, "cannot read the file: {e}"),
            LoadError::NotText => write!(f, "not a text (usda) layer"),
            LoadError::Syntax { message, .. } => write!(f, "syntax error: {message}"),
        }
    }
}

/// Every layer a stage has opened, by canonical path.
#[derive(Debug, Default)]
pub struct LayerSet {
    pub layers: Vec<LoadedLayer>,
    by_path: HashMap<PathBuf, Result<LayerId, LoadError>>,
    pub search_paths: Vec<PathBuf>,
}

/// One layer of a layer stack with its time offset to the stack's root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StackLayer {
    pub layer: LayerId,
    pub offset: LayerOffset,
}

/// A layer and its sublayers (recursively), strongest first.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerStack {
    pub root: LayerId,
    pub layers: Vec<StackLayer>,
}

/// A sublayer that could not be added to a stack.
#[derive(Clone, Debug, PartialEq)]
pub struct SublayerError {
    pub layer: LayerId,
    pub span: Span,
    pub asset_path: String,
    pub problem: SublayerProblem,
}

#[derive(Clone, Debug, PartialEq)]
pub enum SublayerProblem {
    Unresolved,
    Unreadable(LoadError),
    Cycle,
}

/// Composes two layer offsets: `outer(inner(t))`.
pub fn compose_offsets(outer: LayerOffset, inner: LayerOffset) -> LayerOffset {
    LayerOffset {
        offset: outer.offset + outer.scale * inner.offset,
        scale: outer.scale * inner.scale,
    }
}

impl LayerSet {
    pub fn get(&self, id: LayerId) -> &LoadedLayer {
        &self.layers[id.0 as usize]
    }

    /// Resolves an asset path authored in `anchor` to an existing file: absolute as is;
    /// `./` and `../` relative to the anchor only; other relative paths against the anchor,
    /// then each search path.
    pub fn resolve(&self, asset_path: &str, anchor: Option<LayerId>) -> Option<PathBuf> {
        if asset_path.is_empty() {
            return None;
        }
        let path = Path::new(asset_path);
        if path.is_absolute() {
            return path.is_file().then(|| path.to_path_buf());
        }
        let anchor_dir = anchor.map(|a| self.get(a).anchor_dir().to_path_buf());
        let explicitly_relative = asset_path.starts_with("./") || asset_path.starts_with("../");
        let mut candidates: Vec<PathBuf> = anchor_dir.iter().map(|d| d.join(path)).collect();
        if !explicitly_relative {
            candidates.extend(self.search_paths.iter().map(|d| d.join(path)));
        }
        candidates.into_iter().find(|c| c.is_file())
    }

    /// Loads (once) the layer at a resolved path.
    pub fn load(&mut self, path: &Path) -> Result<LayerId, LoadError> {
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some(known) = self.by_path.get(&canonical) {
            return known.clone();
        }
        let result = read_layer_file(&canonical).map(|(text, layer)| {
            let id = LayerId(self.layers.len() as u32);
            self.layers.push(LoadedLayer::new(canonical.clone(), text, layer));
            id
        });
        self.by_path.insert(canonical, result.clone());
        result
    }

    /// Builds the layer stack rooted at `root`; sublayers that fail are reported and left out.
    pub fn layer_stack(&mut self, root: LayerId, errors: &mut Vec<SublayerError>) -> LayerStack {
        let mut layers = Vec::new();
        let mut chain = vec![root];
        self.add_to_stack(root, LayerOffset::default(), &mut chain, &mut layers, errors);
        LayerStack { root, layers }
    }

    fn add_to_stack(
        &mut self,
        id: LayerId,
        offset: LayerOffset,
        chain: &mut Vec<LayerId>,
        out: &mut Vec<StackLayer>,
        errors: &mut Vec<SublayerError>,
    ) {
        out.push(StackLayer { layer: id, offset });
        let sublayers = self.get(id).layer.sublayers.clone();
        for sub in sublayers {
            let asset = &sub.asset_path.value;
            let error = |problem| SublayerError {
                layer: id,
                span: sub.asset_path.span,
                asset_path: asset.clone(),
                problem,
            };
            let Some(resolved) = self.resolve(asset, Some(id)) else {
                errors.push(error(SublayerProblem::Unresolved));
                continue;
            };
            match self.load(&resolved) {
                Ok(sub_id) if chain.contains(&sub_id) => errors.push(error(SublayerProblem::Cycle)),
                Ok(sub_id) => {
                    chain.push(sub_id);
                    let sub_offset = compose_offsets(offset, sub.offset);
                    self.add_to_stack(sub_id, sub_offset, chain, out, errors);
                    chain.pop();
                }
                Err(e) => errors.push(error(SublayerProblem::Unreadable(e))),
            }
        }
    }
}

/// Reads a layer file: a usdc (crate) file is not text; other bytes must be UTF-8 usda.
pub fn read_layer_file(path: &Path) -> Result<(String, Layer), LoadError> {
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => LoadError::NotFound,
        _ => LoadError::Io(e.to_string()),
    })?;
    if bytes.starts_with(b"PXR-USDC") {
        return Err(LoadError::NotText);
    }
    let text = String::from_utf8(bytes).map_err(|_| LoadError::NotText)?;
    let mode = match path.extension().and_then(|e| e.to_str()) {
        Some("sdf") => HeaderMode::Import,
        _ => HeaderMode::Usda,
    };
    let layer = parse_layer(&text, mode).map_err(|e| LoadError::Syntax {
        offset: e.offset,
        message: e.message,
    })?;
    Ok((text, layer))
}
