//! Prim indexes: for each composed prim, the tree of sites (layer stack + path) whose
//! opinions it composes, in LIVRPS strength order, as Pcp builds it.
//!
//! A child's index starts as its parent's, with every node's path extended by the child
//! name (ancestral arcs); then each node's direct arcs are expanded: inherits, variants,
//! references, payloads and specializes. Class arcs (inherits, specializes) authored
//! across a reference are also implied in the referencing layer stacks, and specializes
//! sit below every other arc, globally.

use std::collections::HashMap;

use super::layers::{LayerId, LayerSet, LayerStack, StackLayer, compose_offsets};
use super::map::PathMap;
use crate::source::Span;
use crate::usda::model::{
    FieldValue, LayerOffset, ListOp, ListOpKind, PrimSpec, Reference, Spanned,
};

/// The kinds of arcs, in strength order among siblings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ArcKind {
    Root,
    Inherit,
    Variant,
    Reference,
    Payload,
    Specialize,
}

/// Where an arc was authored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArcOrigin {
    pub layer: LayerId,
    pub span: Span,
}

pub type StackId = usize;

/// One site contributing opinions to a prim.
#[derive(Clone, Debug)]
pub struct Node<'a> {
    pub stack: StackId,
    /// The prim's path in the stack's namespace (may hold variant selections).
    pub path: String,
    pub arc: ArcKind,
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    /// Authored order among siblings of the same arc kind.
    pub order: u32,
    /// This node's namespace -> its parent's namespace.
    pub arc_map: PathMap,
    /// This node's namespace -> the stage's namespace.
    pub to_root: PathMap,
    /// Node time -> stage time.
    pub offset: LayerOffset,
    pub origin: Option<ArcOrigin>,
    /// The prim specs at `path`, strongest layer first, with each layer's offset.
    pub specs: Vec<(StackLayer, &'a PrimSpec)>,
}

/// A composition problem found while indexing, reported once per arc.
#[derive(Clone, Debug, PartialEq)]
pub struct CompositionError {
    pub kind: CompositionErrorKind,
    pub origin: ArcOrigin,
    /// The composed prim where it was found.
    pub prim: String,
}

#[derive(Clone, Debug, PartialEq)]
pub enum CompositionErrorKind {
    UnresolvedAsset {
        asset_path: String,
        arc: ArcKind,
    },
    UnreadableAsset {
        asset_path: String,
        reason: String,
    },
    UnresolvedPrim {
        target: String,
        arc: ArcKind,
        asset_path: String,
    },
    NoDefaultPrim {
        asset_path: String,
    },
    Cycle {
        target: String,
        arc: ArcKind,
    },
    InvalidVariantSelection {
        set: String,
        selection: String,
    },
    Sublayer {
        asset_path: String,
        problem: super::layers::SublayerProblem,
    },
}

/// The composed sites of one prim.
#[derive(Clone, Debug, Default)]
pub struct PrimIndex<'a> {
    pub nodes: Vec<Node<'a>>,
}

/// Nodes more than this make an index suspicious (exponential arcs); stop adding.
const MAX_NODES: usize = 4096;

impl<'a> PrimIndex<'a> {
    /// Node indices, strongest first: pre-order, children by (arc kind, authored order).
    pub fn strength_order(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.nodes.len());
        if !self.nodes.is_empty() {
            self.visit(0, &mut out);
        }
        out
    }

    fn visit(&self, n: usize, out: &mut Vec<usize>) {
        out.push(n);
        let mut children = self.nodes[n].children.clone();
        children.sort_by_key(|&c| (self.nodes[c].arc, self.nodes[c].order));
        for c in children {
            self.visit(c, out);
        }
    }

    /// True when any node has a spec (the prim exists in some layer).
    pub fn has_specs(&self) -> bool {
        self.nodes.iter().any(|n| !n.specs.is_empty())
    }

    /// True when the prim has direct arcs or arcs of its own (for instancing).
    pub fn has_composition_arcs(&self) -> bool {
        self.nodes.len() > 1
    }
}

/// Builds prim indexes over a fully loaded layer set.
pub struct Indexer<'a> {
    pub layers: &'a LayerSet,
    pub stacks: Vec<LayerStack>,
    stack_of: HashMap<LayerId, StackId>,
    pub errors: Vec<CompositionError>,
    reported: std::collections::HashSet<(LayerId, Span, String)>,
}

/// A list-op item with the layer that authored it.
struct Sourced<T> {
    value: T,
    layer: StackLayer,
    span: Span,
}

fn child_path(path: &str, name: &str) -> String {
    if path.ends_with('}') {
        format!("{path}{name}")
    } else {
        format!("{path}/{name}")
    }
}

/// Composes one list-op field over a node's specs: weakest layer first, each stronger
/// layer's statements applied on top (SdfListOp composition within a layer stack).
fn compose_list<'s, T: Clone + PartialEq + 's>(
    specs: &[(StackLayer, &'s PrimSpec)],
    field: &str,
    get: fn(&'s FieldValue) -> Option<&'s ListOp<T>>,
) -> Vec<Sourced<T>> {
    let mut result: Vec<Sourced<T>> = Vec::new();
    for (layer, spec) in specs.iter().rev() {
        let Some(op) = spec.fields.get(field).and_then(|f| get(&f.value)) else {
            continue;
        };
        result = apply_sourced(op, result, *layer);
    }
    result
}

fn apply_sourced<T: Clone + PartialEq>(
    op: &ListOp<T>,
    weaker: Vec<Sourced<T>>,
    layer: StackLayer,
) -> Vec<Sourced<T>> {
    let wrap = |items: &[Spanned<T>]| -> Vec<Sourced<T>> {
        let mut out: Vec<Sourced<T>> = Vec::new();
        for i in items {
            if !out.iter().any(|o| o.value == i.value) {
                out.push(Sourced {
                    value: i.value.clone(),
                    layer,
                    span: i.span,
                });
            }
        }
        out
    };
    if op.is_explicit() {
        return op
            .items(ListOpKind::Explicit)
            .map_or_else(Vec::new, |e| wrap(&e.items));
    }
    let mut result = weaker;
    if let Some(deleted) = op.items(ListOpKind::Delete) {
        result.retain(|r| !deleted.items.iter().any(|d| d.value == r.value));
    }
    if let Some(added) = op.items(ListOpKind::Add) {
        for item in wrap(&added.items) {
            if !result.iter().any(|r| r.value == item.value) {
                result.push(item);
            }
        }
    }
    if let Some(prepended) = op.items(ListOpKind::Prepend) {
        let items = wrap(&prepended.items);
        result.retain(|r| !items.iter().any(|i| i.value == r.value));
        result.splice(0..0, items);
    }
    if let Some(appended) = op.items(ListOpKind::Append) {
        let items = wrap(&appended.items);
        result.retain(|r| !items.iter().any(|i| i.value == r.value));
        result.extend(items);
    }
    if let Some(order) = op.items(ListOpKind::Reorder) {
        let names: Vec<&T> = order.items.iter().map(|i| &i.value).collect();
        let (mut ordered, rest): (Vec<_>, Vec<_>) =
            result.into_iter().partition(|r| names.contains(&&r.value));
        ordered.sort_by_key(|r| names.iter().position(|n| **n == r.value));
        result = ordered;
        result.extend(rest);
    }
    result
}

fn references_of(v: &FieldValue) -> Option<&ListOp<Reference>> {
    match v {
        FieldValue::References(op) => Some(op),
        _ => None,
    }
}

fn paths_of(v: &FieldValue) -> Option<&ListOp<String>> {
    match v {
        FieldValue::Paths(op) | FieldValue::Tokens(op) => Some(op),
        _ => None,
    }
}

impl<'a> Indexer<'a> {
    pub fn new(layers: &'a LayerSet, root: LayerId) -> (Self, StackId) {
        let mut indexer = Indexer {
            layers,
            stacks: Vec::new(),
            stack_of: HashMap::new(),
            errors: Vec::new(),
            reported: Default::default(),
        };
        let root_stack = indexer.stack(root, "/");
        (indexer, root_stack)
    }

    fn stack(&mut self, root: LayerId, prim: &str) -> StackId {
        if let Some(&id) = self.stack_of.get(&root) {
            return id;
        }
        let (stack, errors) = self.layers.layer_stack(root);
        for e in errors {
            self.report(
                CompositionErrorKind::Sublayer {
                    asset_path: e.asset_path,
                    problem: e.problem,
                },
                ArcOrigin {
                    layer: e.layer,
                    span: e.span,
                },
                prim,
            );
        }
        let id = self.stacks.len();
        self.stacks.push(stack);
        self.stack_of.insert(root, id);
        id
    }

    fn report(&mut self, kind: CompositionErrorKind, origin: ArcOrigin, prim: &str) {
        let key = (origin.layer, origin.span, format!("{kind:?}"));
        if self.reported.insert(key) {
            self.errors.push(CompositionError {
                kind,
                origin,
                prim: prim.to_string(),
            });
        }
    }

    /// The specs of a site, strongest layer first.
    pub fn specs_at(&self, stack: StackId, path: &str) -> Vec<(StackLayer, &'a PrimSpec)> {
        let layers = self.layers;
        self.stacks[stack]
            .layers
            .iter()
            .filter_map(|sl| layers.get(sl.layer).layer.prim_at(path).map(|p| (*sl, p)))
            .collect()
    }

    /// The index of a root prim.
    pub fn root_index(&mut self, root_stack: StackId, name: &str) -> PrimIndex<'a> {
        let path = format!("/{name}");
        let specs = self.specs_at(root_stack, &path);
        let mut index = PrimIndex {
            nodes: vec![Node {
                stack: root_stack,
                path: path.clone(),
                arc: ArcKind::Root,
                parent: None,
                children: Vec::new(),
                order: 0,
                arc_map: PathMap::identity(),
                to_root: PathMap::identity(),
                offset: LayerOffset::default(),
                origin: None,
                specs,
            }],
        };
        self.expand_all(&mut index, &path);
        index
    }

    /// The index of a child prim, from its parent's index. `child_specs` gives, per parent
    /// node, the child's specs (the caller looks them up once per parent).
    pub fn child_index(
        &mut self,
        parent: &PrimIndex<'a>,
        name: &str,
        child_specs: Vec<Vec<(StackLayer, &'a PrimSpec)>>,
        prim_path: &str,
    ) -> PrimIndex<'a> {
        let mut index = PrimIndex {
            nodes: parent
                .nodes
                .iter()
                .zip(child_specs)
                .map(|(n, specs)| Node {
                    path: child_path(&n.path, name),
                    specs,
                    ..n.clone()
                })
                .collect(),
        };
        self.expand_all(&mut index, prim_path);
        index
    }

    /// Expands the direct arcs of every node present, strongest first, then variants.
    fn expand_all(&mut self, index: &mut PrimIndex<'a>, prim_path: &str) {
        let mut variant_tasks = Vec::new();
        for n in index.strength_order() {
            self.expand(index, n, prim_path, &mut variant_tasks);
        }
        // Variant selections may be authored anywhere in the index, so they are chosen
        // once the other arcs are in; a variant may add arcs and variant sets of its own.
        while !variant_tasks.is_empty() {
            let tasks = std::mem::take(&mut variant_tasks);
            for (node, set, origin) in tasks {
                self.add_variant(index, node, &set, origin, prim_path, &mut variant_tasks);
            }
        }
    }

    fn expand(
        &mut self,
        index: &mut PrimIndex<'a>,
        n: usize,
        prim_path: &str,
        variant_tasks: &mut Vec<(usize, String, ArcOrigin)>,
    ) {
        if index.nodes.len() > MAX_NODES || index.nodes[n].specs.is_empty() {
            return;
        }
        let specs = index.nodes[n].specs.clone();
        let stack = index.nodes[n].stack;
        for (order, inherit) in compose_list(&specs, "inheritPaths", paths_of)
            .into_iter()
            .enumerate()
        {
            let origin = ArcOrigin {
                layer: inherit.layer.layer,
                span: inherit.span,
            };
            self.add_class_arc(
                index,
                n,
                stack,
                &inherit.value,
                ArcKind::Inherit,
                order as u32,
                origin,
                prim_path,
                variant_tasks,
            );
        }
        for set in compose_list(&specs, "variantSetNames", paths_of) {
            let origin = ArcOrigin {
                layer: set.layer.layer,
                span: set.span,
            };
            variant_tasks.push((n, set.value, origin));
        }
        for (arc, field) in [
            (ArcKind::Reference, "references"),
            (ArcKind::Payload, "payload"),
        ] {
            for (order, item) in compose_list(&specs, field, references_of)
                .into_iter()
                .enumerate()
            {
                self.add_reference(index, n, arc, item, order as u32, prim_path, variant_tasks);
            }
        }
        for (order, specialize) in compose_list(&specs, "specializes", paths_of)
            .into_iter()
            .enumerate()
        {
            let origin = ArcOrigin {
                layer: specialize.layer.layer,
                span: specialize.span,
            };
            self.add_class_arc(
                index,
                n,
                stack,
                &specialize.value,
                ArcKind::Specialize,
                order as u32,
                origin,
                prim_path,
                variant_tasks,
            );
        }
    }

    /// True when adding `(stack, path)` below `parent` would revisit a site of its chain.
    fn is_cycle(index: &PrimIndex, parent: usize, stack: StackId, path: &str) -> bool {
        let mut at = Some(parent);
        while let Some(i) = at {
            let node = &index.nodes[i];
            if node.stack == stack
                && (node.path == path || super::map::has_prefix(&node.path, path))
            {
                return true;
            }
            at = node.parent;
        }
        false
    }

    fn push_node(&mut self, index: &mut PrimIndex<'a>, parent: usize, node: Node<'a>) -> usize {
        let id = index.nodes.len();
        index.nodes.push(node);
        index.nodes[parent].children.push(id);
        id
    }

    #[allow(clippy::too_many_arguments)]
    fn add_class_arc(
        &mut self,
        index: &mut PrimIndex<'a>,
        n: usize,
        stack: StackId,
        target: &str,
        arc: ArcKind,
        order: u32,
        origin: ArcOrigin,
        prim_path: &str,
        variant_tasks: &mut Vec<(usize, String, ArcOrigin)>,
    ) {
        if Self::is_cycle(index, n, stack, target) {
            self.report(
                CompositionErrorKind::Cycle {
                    target: target.to_string(),
                    arc,
                },
                origin,
                prim_path,
            );
            return;
        }
        let node_path = index.nodes[n].path.clone();
        let arc_map = PathMap::arc(target, &node_path);
        let to_root = arc_map.then(&index.nodes[n].to_root);
        // Specializes sit below all other arcs: their node hangs off the root.
        let parent = if arc == ArcKind::Specialize { 0 } else { n };
        let node = Node {
            stack,
            path: target.to_string(),
            arc,
            parent: Some(parent),
            children: Vec::new(),
            order: order + if parent == n { 0 } else { 1000 },
            arc_map: if parent == n {
                arc_map
            } else {
                to_root.clone()
            },
            to_root,
            offset: index.nodes[n].offset,
            origin: Some(origin),
            specs: self.specs_at(stack, target),
        };
        if index
            .nodes
            .iter()
            .any(|x| x.stack == stack && x.path == target)
        {
            return;
        }
        let id = self.push_node(index, parent, node);
        self.expand(index, id, prim_path, variant_tasks);
        self.imply_class_arc(
            index,
            n,
            target,
            arc,
            order,
            origin,
            prim_path,
            variant_tasks,
        );
    }

    /// A class arc authored across a reference also applies in the referencing layer
    /// stack (Pcp's implied inherits), up to the root.
    #[allow(clippy::too_many_arguments)]
    fn imply_class_arc(
        &mut self,
        index: &mut PrimIndex<'a>,
        n: usize,
        target: &str,
        arc: ArcKind,
        order: u32,
        origin: ArcOrigin,
        prim_path: &str,
        variant_tasks: &mut Vec<(usize, String, ArcOrigin)>,
    ) {
        let Some(parent) = index.nodes[n].parent else {
            return;
        };
        let Some(mapped) = index.nodes[n].arc_map.map(target) else {
            return;
        };
        let parent_stack = index.nodes[parent].stack;
        if index
            .nodes
            .iter()
            .any(|x| x.stack == parent_stack && x.path == mapped)
        {
            return;
        }
        self.add_class_arc(
            index,
            parent,
            parent_stack,
            &mapped,
            arc,
            order,
            origin,
            prim_path,
            variant_tasks,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn add_reference(
        &mut self,
        index: &mut PrimIndex<'a>,
        n: usize,
        arc: ArcKind,
        item: Sourced<Reference>,
        order: u32,
        prim_path: &str,
        variant_tasks: &mut Vec<(usize, String, ArcOrigin)>,
    ) {
        let origin = ArcOrigin {
            layer: item.layer.layer,
            span: item.span,
        };
        let reference = &item.value;
        let stack = if reference.asset_path.is_empty() {
            index.nodes[n].stack
        } else {
            let Some(resolved) = self
                .layers
                .resolve(&reference.asset_path, Some(item.layer.layer))
            else {
                self.report(
                    CompositionErrorKind::UnresolvedAsset {
                        asset_path: reference.asset_path.clone(),
                        arc,
                    },
                    origin,
                    prim_path,
                );
                return;
            };
            match self.layers.loaded(&resolved) {
                Ok(id) => self.stack(id, prim_path),
                Err(e) => {
                    self.report(
                        CompositionErrorKind::UnreadableAsset {
                            asset_path: reference.asset_path.clone(),
                            reason: e.to_string(),
                        },
                        origin,
                        prim_path,
                    );
                    return;
                }
            }
        };
        let target = if reference.prim_path.is_empty() {
            let root_layer = self.layers.get(self.stacks[stack].root);
            match root_layer.layer.default_prim().filter(|p| !p.is_empty()) {
                Some(p) if p.starts_with('/') => p.to_string(),
                Some(p) => format!("/{p}"),
                None => {
                    self.report(
                        CompositionErrorKind::NoDefaultPrim {
                            asset_path: reference.asset_path.clone(),
                        },
                        origin,
                        prim_path,
                    );
                    return;
                }
            }
        } else {
            reference.prim_path.clone()
        };
        let specs = self.specs_at(stack, &target);
        if specs.is_empty() {
            self.report(
                CompositionErrorKind::UnresolvedPrim {
                    target: target.clone(),
                    arc,
                    asset_path: reference.asset_path.clone(),
                },
                origin,
                prim_path,
            );
            return;
        }
        if Self::is_cycle(index, n, stack, &target) {
            self.report(
                CompositionErrorKind::Cycle { target, arc },
                origin,
                prim_path,
            );
            return;
        }
        let node_path = index.nodes[n].path.clone();
        let arc_map = PathMap::arc(&target, &node_path);
        let to_root = arc_map.then(&index.nodes[n].to_root);
        let layer_offset = compose_offsets(item.layer.offset, reference.offset);
        let node = Node {
            stack,
            path: target,
            arc,
            parent: Some(n),
            children: Vec::new(),
            order,
            arc_map,
            to_root,
            offset: compose_offsets(index.nodes[n].offset, layer_offset),
            origin: Some(origin),
            specs,
        };
        let id = self.push_node(index, n, node);
        self.expand(index, id, prim_path, variant_tasks);
    }

    /// The strongest variant selection for `set` anywhere in the index.
    fn selection(index: &PrimIndex, set: &str) -> Option<String> {
        for n in index.strength_order() {
            for (_, spec) in &index.nodes[n].specs {
                if let Some(FieldValue::Map(selections)) =
                    spec.fields.get("variantSelection").map(|f| &f.value)
                    && let Some((_, selection)) = selections.iter().find(|(s, _)| s == set)
                {
                    return Some(selection.clone());
                }
            }
        }
        None
    }

    fn add_variant(
        &mut self,
        index: &mut PrimIndex<'a>,
        n: usize,
        set: &str,
        origin: ArcOrigin,
        prim_path: &str,
        variant_tasks: &mut Vec<(usize, String, ArcOrigin)>,
    ) {
        let Some(selection) = Self::selection(index, set).filter(|s| !s.is_empty()) else {
            return;
        };
        let path = format!("{}{{{set}={selection}}}", index.nodes[n].path);
        if index
            .nodes
            .iter()
            .any(|x| x.stack == index.nodes[n].stack && x.path == path)
        {
            return;
        }
        let stack = index.nodes[n].stack;
        let specs = self.specs_at(stack, &path);
        let defined = index.nodes[n]
            .specs
            .iter()
            .any(|(_, spec)| spec.variant_sets.iter().any(|s| s.name == set));
        if specs.is_empty() && defined && !selection.starts_with('`') {
            self.report(
                CompositionErrorKind::InvalidVariantSelection {
                    set: set.to_string(),
                    selection: selection.clone(),
                },
                origin,
                prim_path,
            );
        }
        let order = index.nodes[n]
            .children
            .iter()
            .filter(|&&c| index.nodes[c].arc == ArcKind::Variant)
            .count() as u32;
        let arc_map = PathMap::arc(&path, &index.nodes[n].path);
        let to_root = arc_map.then(&index.nodes[n].to_root);
        let node = Node {
            stack,
            path,
            arc: ArcKind::Variant,
            parent: Some(n),
            children: Vec::new(),
            order,
            arc_map,
            to_root,
            offset: index.nodes[n].offset,
            origin: Some(origin),
            specs,
        };
        let id = self.push_node(index, n, node);
        self.expand(index, id, prim_path, variant_tasks);
    }
}
