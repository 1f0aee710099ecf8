//! Namespace mapping across composition arcs, with the semantics of a `PcpMapFunction`:
//! source-prefix -> target-prefix pairs, an optional root identity (`/ -> /`), blocks
//! (a source that must not map), and a time offset. A path maps through the pair with the
//! longest matching source, and only if the result maps back the same way (the mapping
//! must stay one-to-one).
//!
//! Time offsets are f64 like `SdfLayerOffset`.

use std::fmt;
use std::sync::{Arc, OnceLock};

use super::path;
use crate::usda::model::LayerOffset;

/// Maps paths (and times) of a node's namespace to another namespace.
#[derive(Clone, Debug, PartialEq)]
pub struct PathMap {
    /// (source, target); a None target blocks the source. Sorted by source element
    /// count, then source text, with no redundant pairs and no `/ -> /` pair.
    pairs: Vec<(String, Option<String>)>,
    root_identity: bool,
    /// Source time -> target time.
    pub offset: LayerOffset,
}

impl Default for PathMap {
    fn default() -> Self {
        PathMap::identity()
    }
}

fn order_key(pair: &(String, Option<String>)) -> (usize, String, String) {
    (
        path::element_count(&pair.0),
        pair.0.clone(),
        pair.1.clone().unwrap_or_default(),
    )
}

fn offset_is_identity(o: &LayerOffset) -> bool {
    o.offset == 0.0 && o.scale == 1.0
}

fn invert_offset(o: &LayerOffset) -> LayerOffset {
    // A zero scale has no inverse; Sdf reports such offsets as invalid and uses identity.
    if o.scale == 0.0 || !o.scale.is_finite() || !o.offset.is_finite() {
        return LayerOffset::default();
    }
    LayerOffset {
        offset: -o.offset / o.scale,
        scale: 1.0 / o.scale,
    }
}

impl PathMap {
    pub fn identity() -> Self {
        PathMap {
            pairs: Vec::new(),
            root_identity: true,
            offset: LayerOffset::default(),
        }
    }

    /// `source -> target` alone (an external reference's mapping).
    pub fn arc(source: &str, target: &str, offset: LayerOffset) -> Self {
        Self::from_pairs(vec![(source.to_string(), Some(target.to_string()))], offset)
    }

    fn from_pairs(mut pairs: Vec<(String, Option<String>)>, offset: LayerOffset) -> Self {
        pairs.sort_by_key(order_key);
        pairs.dedup_by(|a, b| a.0 == b.0);
        let (pairs, root_identity) = canonicalize(pairs);
        PathMap {
            pairs,
            root_identity,
            offset,
        }
    }

    pub fn has_root_identity(&self) -> bool {
        self.root_identity
    }

    pub fn with_root_identity(mut self) -> Self {
        self.root_identity = true;
        self
    }

    /// Only the root identity (`/ -> /`), whatever the time offset: a map that moves
    /// no path.
    pub fn maps_only_root(&self) -> bool {
        self.pairs.is_empty() && self.root_identity
    }

    /// No pairs, the root identity and no time offset.
    pub fn is_identity(&self) -> bool {
        self.pairs.is_empty() && self.root_identity && offset_is_identity(&self.offset)
    }

    /// Source namespace -> target namespace; None outside the domain.
    pub fn map(&self, p: &str) -> Option<String> {
        map_path(&self.pairs, self.root_identity, p, false)
    }

    /// Target namespace -> source namespace.
    pub fn map_inverse(&self, p: &str) -> Option<String> {
        map_path(&self.pairs, self.root_identity, p, true)
    }

    /// `self ∘ inner`: first `inner`, then this map.
    pub fn compose(&self, inner: &PathMap) -> PathMap {
        if self.is_identity() {
            return inner.clone();
        }
        if inner.is_identity() {
            return self.clone();
        }
        let mut scratch: Vec<(String, Option<String>)> = Vec::new();
        if self.root_identity && inner.root_identity {
            scratch.push(("/".into(), Some("/".into())));
        }
        for (source, target) in &inner.pairs {
            let mapped = target.as_deref().and_then(|t| self.map(t));
            scratch.push((source.clone(), mapped));
        }
        let from_inner = scratch.len();
        for (source, target) in &self.pairs {
            let Some(inner_source) = inner.map_inverse(source) else {
                continue;
            };
            if scratch[..from_inner]
                .iter()
                .any(|(s, _)| *s == inner_source)
            {
                continue;
            }
            scratch.push((inner_source, target.clone()));
        }
        scratch.sort_by_key(order_key);
        let (pairs, root_identity) = canonicalize(scratch);
        PathMap {
            pairs,
            root_identity,
            offset: super::layers::compose_offsets(self.offset, inner.offset),
        }
    }

    /// Class arc `class_arc` carried across `transfer` (the arc from the class's parent
    /// to the destination), as usd-core 26.11's `PcpMapFunction::ImpliedClass` builds it:
    /// each of the class arc's pairs with both sides carried across the transfer (a side
    /// the transfer cannot carry blocks the pair), then each of the transfer's pairs
    /// whose target the class arc and the transfer bring back to another path; with the
    /// root identity and the class arc's time offset. Composing the three maps gives
    /// other pairs: a composed map can block or move paths that usd-core maps one by one.
    pub fn implied_class(transfer: &PathMap, class_arc: &PathMap) -> PathMap {
        if transfer.is_identity() {
            return class_arc.clone();
        }
        // The root identity takes part in the redundancy checks.
        let mut scratch = vec![("/".to_string(), Some("/".to_string()))];
        for (source, target) in &class_arc.pairs {
            let Some(source) = transfer.map(source) else {
                continue;
            };
            let target = target.as_deref().and_then(|t| transfer.map(t));
            scratch.push((source, target));
        }
        let from_class = scratch.len();
        for (source, target) in &transfer.pairs {
            let Some(source) = class_arc.map_inverse(source).and_then(|p| transfer.map(&p)) else {
                continue;
            };
            if target.as_ref() == Some(&source)
                || scratch[..from_class].iter().any(|(s, _)| *s == source)
            {
                continue;
            }
            scratch.push((source, target.clone()));
        }
        Self::from_pairs(scratch, class_arc.offset)
    }

    /// Target -> source (blocks have no inverse and are dropped).
    pub fn inverse(&self) -> PathMap {
        let mut pairs: Vec<(String, Option<String>)> = self
            .pairs
            .iter()
            .filter_map(|(s, t)| t.as_ref().map(|t| (t.clone(), Some(s.clone()))))
            .collect();
        pairs.sort_by_key(order_key);
        PathMap {
            pairs,
            root_identity: self.root_identity,
            offset: invert_offset(&self.offset),
        }
    }
}

/// A composed prim's map for one contributing node: the node's namespace -> the stage's.
/// A copy of a prototype's prim (an instance proxy) has its source prim's map moved to
/// the copy's path. The move is kept beside the shared map and composed with it the first
/// time a path is mapped, so a copy no rule maps through costs no map work and no map of
/// its own, and one that rules map through composes it once.
#[derive(Clone)]
pub enum NodeMap {
    Own(PathMap),
    Shared {
        map: Arc<PathMap>,
        /// Composed after `map`: a move of the stage namespace to a copy's path.
        moved: Option<Arc<PathMap>>,
        /// `map` followed by `moved`, once a path has been mapped (boxed: a copy holds
        /// one pointer until then, not a map's room).
        composed: OnceLock<Box<PathMap>>,
    },
}

impl NodeMap {
    /// Node namespace -> stage namespace; None outside the domain.
    pub fn map(&self, p: &str) -> Option<String> {
        self.resolved().map(p)
    }

    /// The map with its move composed in.
    pub fn resolved(&self) -> &PathMap {
        match self {
            NodeMap::Own(map) => map,
            NodeMap::Shared {
                map, moved: None, ..
            } => map,
            NodeMap::Shared {
                map,
                moved: Some(moved),
                composed,
            } => composed.get_or_init(|| Box::new(moved.compose(map))),
        }
    }

    /// The same map, shareable by copies without copying its pairs.
    pub fn share(&mut self) {
        if let NodeMap::Own(map) = self {
            *self = NodeMap::Shared {
                map: Arc::new(std::mem::take(map)),
                moved: None,
                composed: OnceLock::new(),
            };
        }
    }

    /// This map followed by `moved`. A map moved before is composed now: copies are
    /// made of the walk's prims, whose maps have no move.
    pub fn followed_by(&self, moved: &Arc<PathMap>) -> NodeMap {
        match self {
            NodeMap::Shared {
                map, moved: None, ..
            } => NodeMap::Shared {
                map: Arc::clone(map),
                moved: Some(Arc::clone(moved)),
                composed: OnceLock::new(),
            },
            _ => NodeMap::Own(moved.compose(self.resolved())),
        }
    }
}

impl fmt::Debug for NodeMap {
    /// As the map it resolves to: a moved map reads as the composed one.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.resolved().fmt(f)
    }
}

/// The pair whose source is the longest prefix of `p`, with at least `min` elements.
fn best_source_match(pairs: &[(String, Option<String>)], p: &str, min: usize) -> Option<usize> {
    let count = path::element_count(p);
    let mut best: Option<usize> = None;
    for (i, (source, _)) in pairs.iter().enumerate() {
        let n = path::element_count(source);
        if n > count || n < min {
            continue;
        }
        if path::has_prefix(p, source) && best.is_none_or(|b| path::element_count(&pairs[b].0) <= n)
        {
            best = Some(i);
        }
    }
    best
}

/// The pair whose target is the longest prefix of `p` (the last one among equals).
fn best_target_match(pairs: &[(String, Option<String>)], p: &str, min: usize) -> Option<usize> {
    let mut best = None;
    let mut best_count = min;
    for (i, (_, target)) in pairs.iter().enumerate() {
        let Some(target) = target else { continue };
        let n = path::element_count(target);
        if n >= best_count && path::has_prefix(p, target) {
            best_count = n;
            best = Some(i);
        }
    }
    best
}

fn has_better_target_match(
    pairs: &[(String, Option<String>)],
    target_path: &str,
    best: Option<usize>,
    invert: bool,
) -> bool {
    let min = best.map_or(0, |b| {
        if invert {
            path::element_count(&pairs[b].0)
        } else {
            pairs[b].1.as_deref().map_or(0, path::element_count)
        }
    });
    let better = if invert {
        best_source_match(pairs, target_path, min)
    } else {
        best_target_match(pairs, target_path, min)
    };
    better.is_some() && better != best
}

fn map_path(
    pairs: &[(String, Option<String>)],
    root_identity: bool,
    p: &str,
    invert: bool,
) -> Option<String> {
    if p.is_empty() {
        return None;
    }
    // Most arcs inside a layer stack map by the root identity alone.
    if pairs.is_empty() {
        return root_identity.then(|| p.to_string());
    }
    let best = if invert {
        best_target_match(pairs, p, 0)
    } else {
        best_source_match(pairs, p, 0)
    };
    let result = match best {
        None => root_identity.then(|| p.to_string()),
        Some(i) => {
            let (source, target) = &pairs[i];
            let target = target.as_deref()?;
            if invert {
                path::replace_prefix(p, target, source)
            } else {
                path::replace_prefix(p, source, target)
            }
        }
    }?;
    // The result must map back to `p` through the same pair (one-to-one).
    (!has_better_target_match(pairs, &result, best, invert)).then_some(result)
}

/// Removes pairs that do not change the mapping; returns whether `/ -> /` was present.
fn canonicalize(mut pairs: Vec<(String, Option<String>)>) -> (Vec<(String, Option<String>)>, bool) {
    let mut i = 0;
    while i < pairs.len() {
        if is_redundant(&pairs, i) {
            pairs.remove(i);
        } else {
            i += 1;
        }
    }
    let root = pairs
        .first()
        .is_some_and(|(s, t)| s == "/" && t.as_deref() == Some("/"));
    if root {
        pairs.remove(0);
    }
    (pairs, root)
}

fn is_redundant(pairs: &[(String, Option<String>)], i: usize) -> bool {
    let (source, target) = &pairs[i];
    let source_parent = path::parent(source);
    let best = if source_parent.is_empty() {
        None
    } else {
        best_source_match(pairs, &source_parent, 0)
    };
    let Some(target) = target else {
        // A block is redundant when the source would not map without it anyway.
        let Some(b) = best else { return true };
        let Some(best_target) = pairs[b].1.as_deref() else {
            return true;
        };
        let Some(unblocked) = path::replace_prefix(source, &pairs[b].0, best_target) else {
            return true;
        };
        return has_better_target_match(pairs, &unblocked, Some(b), false);
    };
    if path::name(source) != path::name(target) {
        return false;
    }
    let Some(b) = best else { return false };
    let (best_source, best_target) = &pairs[b];
    let Some(best_target) = best_target else {
        return false;
    };
    if best_source == "/" && best_target == "/" && source == target {
        return true;
    }
    let source_depth = path::element_count(source) as i64 - path::element_count(best_source) as i64;
    let target_depth = path::element_count(target) as i64 - path::element_count(best_target) as i64;
    if source_depth != target_depth {
        return false;
    }
    let mut s = path::parent(source);
    let mut t = path::parent(target);
    while s != *best_source {
        if s.is_empty() || t.is_empty() || path::name(&s) != path::name(&t) {
            return false;
        }
        s = path::parent(&s);
        t = path::parent(&t);
    }
    if *best_target != t {
        return false;
    }
    !has_better_target_match(pairs, &path::parent(target), Some(b), false)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_offset() -> LayerOffset {
        LayerOffset::default()
    }

    /// (source, target) pairs of a test map.
    type Pairs<'p> = &'p [(&'p str, &'p str)];

    /// A map with the root identity and these pairs (an empty target is a block).
    fn rooted(pairs: &[(&str, &str)], offset: LayerOffset) -> PathMap {
        let root = ("/".to_string(), Some("/".to_string()));
        let pairs = pairs
            .iter()
            .map(|(s, t)| (s.to_string(), Some(t.to_string()).filter(|t| !t.is_empty())))
            .chain([root])
            .collect();
        PathMap::from_pairs(pairs, offset)
    }

    /// usd-core 26.11's `Pcp.MapFunction.ImpliedClass(transfer, classArc)` for each
    /// (transfer, class arc): none of them is `transfer ∘ classArc ∘ transfer⁻¹`, which
    /// blocks `/_cls/_lcls` in the first, keeps `/_cls -> /World/M` in the second, and
    /// so on.
    #[test]
    fn implied_classes_are_usd_cores() {
        let cases: [(Pairs, Pairs, Pairs); 5] = [
            (
                &[("/Set/L", "/_cls/_lcls")],
                &[("/_cls", "/Set")],
                &[("/_cls", "/Set"), ("/_cls/L", "/_cls/_lcls")],
            ),
            (
                &[("/_cls", "/World/M")],
                &[("/_cls", "/Set"), ("/_cls/L", "/_cls/_lcls")],
                &[("/World/M", "/Set"), ("/World/M/L", "/World/M/_lcls")],
            ),
            (&[("/B/C", "/C")], &[("/B/C", "/C")], &[("/C", "")]),
            (
                &[("/B/C", "/C/C/A"), ("/A/B/C", "/C/B")],
                &[("/C/C", "/C")],
                &[("/C/C", "/C")],
            ),
            (
                &[("/B/B", "")],
                &[("/C/B", "/B")],
                &[("/C/B", "/B"), ("/C/B/B", "")],
            ),
        ];
        for (transfer, class_arc, expected) in cases {
            let transfer = rooted(transfer, no_offset());
            let class_arc = rooted(class_arc, no_offset());
            assert_eq!(
                PathMap::implied_class(&transfer, &class_arc),
                rooted(expected, no_offset()),
                "{transfer:?} {class_arc:?}"
            );
        }
        // The class arc's time offset, whatever the transfer's.
        let offset = |offset, scale| LayerOffset { offset, scale };
        let transfer = rooted(&[("/A", "/B")], offset(2.0, 3.0));
        let class_arc = rooted(&[("/C", "/A/X")], offset(5.0, 0.5));
        assert_eq!(
            PathMap::implied_class(&transfer, &class_arc),
            rooted(&[("/C", "/B/X")], offset(5.0, 0.5))
        );
    }

    #[test]
    fn external_reference_maps_only_its_source() {
        let map = PathMap::arc("/Asset", "/World/Ref", no_offset());
        assert_eq!(map.map("/Asset/Geom").as_deref(), Some("/World/Ref/Geom"));
        assert_eq!(map.map("/_class"), None);
        assert_eq!(
            map.map_inverse("/World/Ref/Geom").as_deref(),
            Some("/Asset/Geom")
        );
    }

    #[test]
    fn class_arc_keeps_global_paths_but_not_the_instance() {
        let map = PathMap::arc("/_cls", "/Model", no_offset()).with_root_identity();
        assert_eq!(map.map("/_cls/A").as_deref(), Some("/Model/A"));
        assert_eq!(map.map("/Other").as_deref(), Some("/Other"));
        // /Model is the image of /_cls; mapping it through the identity is not 1:1.
        assert_eq!(map.map("/Model"), None);
    }

    #[test]
    fn implied_class_across_a_reference() {
        // Transfer: the reference /Asset -> /World/X plus the root identity.
        let transfer = PathMap::arc("/Asset", "/World/X", no_offset()).with_root_identity();
        let class = PathMap::arc("/_cls", "/Asset", no_offset()).with_root_identity();
        let implied = PathMap::implied_class(&transfer, &class);
        assert_eq!(implied.map_inverse("/World/X").as_deref(), Some("/_cls"));
        // A local class under the asset maps to the referencing prim's namespace.
        let local = PathMap::arc("/Asset/_lcls", "/Asset/A", no_offset()).with_root_identity();
        let implied = PathMap::implied_class(&transfer, &local);
        assert_eq!(
            implied.map_inverse("/World/X/A").as_deref(),
            Some("/World/X/_lcls")
        );
    }

    #[test]
    fn composition_and_offsets() {
        let inner = PathMap::arc(
            "/Class",
            "/Asset",
            LayerOffset {
                offset: 10.0,
                scale: 2.0,
            },
        );
        let outer = PathMap::arc("/Asset", "/World/Ref", no_offset());
        let both = outer.compose(&inner);
        assert_eq!(
            both.map("/Class/Child").as_deref(),
            Some("/World/Ref/Child")
        );
        assert_eq!(both.offset.offset, 10.0);
        let back = both.inverse();
        assert_eq!(back.offset.offset, -5.0);
        assert_eq!(back.offset.scale, 0.5);
        assert!(PathMap::identity().compose(&outer) == outer);
        let zero = invert_offset(&LayerOffset {
            offset: 1.0,
            scale: 0.0,
        });
        assert_eq!(zero, LayerOffset::default());
    }
}
