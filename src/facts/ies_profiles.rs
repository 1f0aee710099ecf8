//! The IES profile a light names: resolved from the layer that authors
//! `inputs:shaping:ies:file`, read once per run however many lights share it, and only
//! for lights with ShapingAPI applied (no ShapingAPI: no IES parsing).

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use crate::compose::{LayerId, Stage};
use crate::ies::{IesCache, IesError, IesProfile};
use crate::source::Span;
use crate::value::Value;

pub const IES_FILE: &str = "inputs:shaping:ies:file";

/// Where a light's IES file comes from.
#[derive(Clone, Debug)]
pub struct IesFile {
    pub asset_path: String,
    pub resolved: Option<PathBuf>,
    /// The opinion that authors the asset path.
    pub layer: LayerId,
    pub span: Span,
}

/// The process-wide cache: IES files do not change during one run.
fn cache() -> &'static IesCache {
    static CACHE: OnceLock<IesCache> = OnceLock::new();
    CACHE.get_or_init(IesCache::new)
}

/// The IES file a prim authors (the strongest default of `inputs:shaping:ies:file`).
pub fn ies_file(stage: &Stage, prim: usize) -> Option<IesFile> {
    let p = &stage.prims[prim];
    let property = stage.property(p, IES_FILE)?;
    let resolved = stage.default_value(p, &property)?;
    let Some(Value::Asset(asset_path)) = resolved.value else {
        return None;
    };
    if asset_path.is_empty() {
        return None;
    }
    let layer = p.opinions[resolved.opinion].layer;
    Some(IesFile {
        resolved: stage.layers.resolve(&asset_path, Some(layer)),
        asset_path: asset_path.into(),
        layer,
        span: resolved.slot.span,
    })
}

/// The parsed profile of a resolved IES file.
pub fn profile(file: &IesFile) -> Option<Arc<Result<IesProfile, IesError>>> {
    let path = file.resolved.as_ref()?;
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.clone());
    Some(cache().get_or_load(&canonical, |p| std::fs::read(p)))
}
