//! Loading layers once each, resolving asset paths the way Ar's default resolver does,
//! and building layer stacks (a layer and its sublayers, strongest first).

use std::collections::HashMap;
use std::hash::BuildHasherDefault;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use crate::source::{LineIndex, Span};
use crate::usda::model::{FieldValue, Layer, LayerOffset, PrimSpec};
use crate::usda::names::NameHasher;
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
    /// [`LayerSet::resolve`]'s answers, by anchor and asset path: many prims name one
    /// file (an IES profile, a texture), and the file system is asked about it once.
    /// Hashed with the reader's fast hash, as the reader's own tables of the layers' names
    /// are: every light's asset inputs ask here, and SipHash was most of an ask.
    resolved: Mutex<HashMap<Option<LayerId>, ResolvedAssets, NameHashing>>,
}

/// Asset paths authored in one layer and the files they resolve to.
type ResolvedAssets = HashMap<Box<str>, Option<PathBuf>, NameHashing>;

type NameHashing = BuildHasherDefault<NameHasher>;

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
        // A poisoned lock only means another thread panicked: the answers are still true.
        let answers = || self.resolved.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(answer) = answers()
            .get(&anchor)
            .and_then(|known| known.get(asset_path))
        {
            return answer.clone();
        }
        // Asked without the lock: other threads' lookups do not wait for the file system.
        let answer = self.resolve_uncached(asset_path, anchor);
        answers()
            .entry(anchor)
            .or_default()
            .insert(asset_path.into(), answer.clone());
        answer
    }

    /// [`LayerSet::resolve`], asking the file system.
    fn resolve_uncached(&self, asset_path: &str, anchor: Option<LayerId>) -> Option<PathBuf> {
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

    /// The identity of an asset path authored in `anchor`, as list-op composition compares
    /// it (`SdfComputeAssetPathRelativeToLayer`): the resolved file when there is one, else
    /// the path anchored at the layer (`./`, `../`) or as authored (a search path).
    pub fn anchored_identifier(&self, asset_path: &str, anchor: Option<LayerId>) -> String {
        if let Some(resolved) = self.resolve(asset_path, anchor) {
            return canonical(&resolved).display().to_string();
        }
        let explicitly_relative = asset_path.starts_with("./") || asset_path.starts_with("../");
        match anchor {
            Some(a) if explicitly_relative => self
                .get(a)
                .anchor_dir()
                .join(asset_path)
                .display()
                .to_string(),
            _ => asset_path.to_string(),
        }
    }

    /// Loads (once) the layer at a resolved path.
    pub fn load(&mut self, path: &Path) -> Result<LayerId, LoadError> {
        let canonical = canonical(path);
        if let Some(known) = self.by_path.get(&canonical) {
            return known.clone();
        }
        let result = read_layer_file(&canonical).map(|(text, layer)| {
            let id = LayerId(self.layers.len() as u32);
            self.layers
                .push(LoadedLayer::new(canonical.clone(), text, layer));
            id
        });
        self.by_path.insert(canonical, result.clone());
        result
    }

    /// The layer already loaded from a resolved path.
    pub fn loaded(&self, path: &Path) -> Result<LayerId, LoadError> {
        self.by_path
            .get(&canonical(path))
            .cloned()
            .unwrap_or(Err(LoadError::NotFound))
    }

    /// Loads a layer and everything it can reach through sublayers, references and
    /// payloads (in any variant), so composition can then borrow the set immutably.
    pub fn load_closure(&mut self, root: &Path) -> Result<LayerId, LoadError> {
        let root_id = self.load(root)?;
        let mut next = self.layers.len() - 1;
        while next < self.layers.len() {
            let id = LayerId(next as u32);
            let mut assets = Vec::new();
            let layer = &self.get(id).layer;
            assets.extend(layer.sublayers.iter().map(|s| s.asset_path.value.clone()));
            for prim in &layer.root_prims {
                collect_arc_assets(prim, &mut assets);
            }
            for asset in assets {
                if let Some(path) = self.resolve(&asset, Some(id)) {
                    let _ = self.load(&path);
                }
            }
            next += 1;
        }
        Ok(root_id)
    }

    /// The layer stack rooted at `root`, over loaded layers; sublayers that fail are
    /// reported and left out.
    pub fn layer_stack(&self, root: LayerId) -> (LayerStack, Vec<SublayerError>) {
        let mut layers = Vec::new();
        let mut errors = Vec::new();
        let mut chain = vec![root];
        self.add_to_stack(
            root,
            LayerOffset::default(),
            &mut chain,
            &mut layers,
            &mut errors,
        );
        (LayerStack { root, layers }, errors)
    }

    fn add_to_stack(
        &self,
        id: LayerId,
        offset: LayerOffset,
        chain: &mut Vec<LayerId>,
        out: &mut Vec<StackLayer>,
        errors: &mut Vec<SublayerError>,
    ) {
        out.push(StackLayer { layer: id, offset });
        for sub in &self.get(id).layer.sublayers {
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
            match self.loaded(&resolved) {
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

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

fn collect_arc_assets(prim: &PrimSpec, out: &mut Vec<String>) {
    for name in ["references", "payload"] {
        if let Some(FieldValue::References(op)) = prim.fields.get(name).map(|f| &f.value) {
            for edit in &op.edits {
                out.extend(
                    edit.items
                        .iter()
                        .map(|i| i.value.asset_path.clone())
                        .filter(|a| !a.is_empty()),
                );
            }
        }
    }
    for child in &prim.children {
        collect_arc_assets(child, out);
    }
    for set in &prim.variant_sets {
        for variant in &set.variants {
            collect_arc_assets(&variant.prim, out);
        }
    }
}

/// Reads a layer file: a usdc (crate) file is not text; other bytes must be UTF-8 usda.
pub fn read_layer_file(path: &Path) -> Result<(String, Layer), LoadError> {
    let bytes = crate::source::read_file(path).map_err(|e| match e.kind() {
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
