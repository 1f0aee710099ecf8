//! Prim indexes: for each composed prim, the graph of sites (layer stack + path) whose
//! opinions it composes, built the way Pcp builds it (`Usd` mode, culling on).
//!
//! A prim's index starts as a copy of its parent's, every site extended by the child name
//! (ancestral arcs). A queue of tasks then evaluates the arcs authored at each site, in
//! Pcp's priority order: references, payloads, inherits, implied classes, specializes,
//! implied specializes, variant sets and selections. An arc to a non-root prim indexes
//! its target recursively first (to pick up the target's ancestral opinions) and splices
//! that subgraph in; the recursion keeps a chain of frames so that cycle checks,
//! duplicate checks and variant selections see the whole index under construction.
//! Class arcs authored across a reference are implied back into the referencing layer
//! stacks, and specializes subtrees are copied under the root so they sort weakest.
//! Children of a node stay sorted by sibling strength (arc type, namespace depth, origin,
//! authored order) as they are inserted.

use std::cell::{OnceCell, RefCell};
use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap, HashSet};
use std::hash::BuildHasherDefault;

use super::layers::{LayerId, LayerSet, LayerStack, StackLayer, compose_offsets};
use super::map::PathMap;
use super::path::{self, PrimPath};
use crate::source::Span;
use crate::usda::model::{
    FieldValue, Layer, LayerOffset, ListOp, ListOpKind, PrimSpec, Reference, Spanned,
};
use crate::usda::names::NameHasher;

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

impl ArcKind {
    fn is_class_based(self) -> bool {
        matches!(self, ArcKind::Inherit | ArcKind::Specialize)
    }
}

/// Where an arc (or a variant selection) was authored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArcOrigin {
    pub layer: LayerId,
    pub span: Span,
}

pub type StackId = usize;
pub type NodeId = usize;

/// A layer stack and a path in it.
type Site = (StackId, PrimPath);

/// One site contributing opinions to a prim.
#[derive(Clone, Debug)]
pub struct Node {
    pub stack: StackId,
    /// The prim's path in the stack's namespace (may hold variant selections): a chain,
    /// so that a child's index extends it by a name whatever its depth.
    pub path: PrimPath,
    pub arc: ArcKind,
    pub parent: Option<NodeId>,
    /// The node that caused this one (its parent, or where an implied arc came from).
    pub origin: Option<NodeId>,
    /// Strongest first.
    pub children: Vec<NodeId>,
    /// Authored order among the origin's arcs of this kind.
    pub sibling_num: u32,
    /// Namespace depth of the prim that introduced the arc (variant selections
    /// excluded).
    pub namespace_depth: u32,
    /// This node's namespace (and times) -> its parent's.
    pub map_to_parent: PathMap,
    /// This node's namespace (and times) -> the prim index root's.
    pub map_to_root: PathMap,
    pub has_specs: bool,
    /// A placeholder that never contributes opinions.
    pub inert: bool,
    /// No opinions in this subtree; removed when the index is finalized.
    pub culled: bool,
    /// Carried down from the parent prim's index rather than introduced here.
    pub due_to_ancestor: bool,
    /// Path elements (variant selections counted) of the site where this node stopped
    /// contributing, 0 while it contributes: opinions authored above that depth (an
    /// ancestral variant selection) still count (Pcp's spec contribution restricted
    /// depth). 1 means nothing of this node counts.
    pub restricted_depth: usize,
    pub source: Option<ArcOrigin>,
    /// Where this node is (or will be) among its parent's children: strength comparisons
    /// ask where two nodes come in a walk of the index, and a search of the sibling
    /// lists on the way to the root made each question cost as much as the index's size.
    position: usize,
    /// The end of this node's origin chain (followed until an origin is the parent) and
    /// the chain's length, and whether the origin has this node's site: sibling
    /// comparisons of specializes ask for these in their inner loop, and walking long
    /// chains of implied copies there was a fifth of composing a runaway asset. Kept by
    /// [`PrimIndex::cache_origin_facts`] wherever origins are set.
    origin_root: u32,
    origin_chain: u32,
    shares_origin_site: bool,
    /// Steps from this node to the root through [`PrimIndex::parent_through_placeholder`],
    /// so a nesting question walks only the difference in depths.
    nesting_depth: u32,
}

/// A composition problem found while indexing, reported once per authored location.
#[derive(Clone, Debug, PartialEq)]
pub struct CompositionError {
    pub kind: CompositionErrorKind,
    pub origin: ArcOrigin,
    /// Where usd-core files it: the stage prim whose index met it, except that a missing
    /// asset or target prim met in a nested index (built for an arc target's ancestral
    /// opinions) is filed at that index's root prim, a path of the target's layer stack.
    pub prim: String,
    /// The stage prim whose index met it.
    pub indexed_prim: String,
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
    /// An index grew past [`MAX_NODES`] nodes, an arc reached a site more than
    /// [`MAX_SITE_DEPTH_GROWTH`] levels below its prim, namespace grew
    /// [`MAX_NAMESPACE_DEPTH`] levels past the deepest authored prim, or the stage's
    /// indexes took more than [`STAGE_WORK_BUDGET`] (runaway arcs); the rest was left out.
    CapacityExceeded,
}

/// The composed sites of one prim; node 0 is the root.
#[derive(Clone, Debug, Default)]
pub struct PrimIndex {
    pub nodes: Vec<Node>,
    /// The prim is an instance (`instanceable` and it has instanceable arcs).
    pub instanceable: bool,
    /// A payload is authored at a node's own site in this prim's build, nested builds
    /// included (Pcp's `HasPayloads`, which an ancestor's payloads do not set).
    has_payloads: bool,
}

/// The index of a prim that is its root node alone, not an instance (no arc reaches
/// it), with its site's specs: a child's specs are their children, found without a
/// walk of the path from every layer's root.
#[derive(Clone, Debug)]
pub struct PlainIndex<'a> {
    node: Node,
    /// The site's specs, strongest first (none when the node has none): a child's specs
    /// are their children.
    specs: Vec<(StackLayer, &'a PrimSpec)>,
    /// The pseudo-root: its children's specs are the layers' root prims.
    pseudo_root: bool,
}

impl<'a> PlainIndex<'a> {
    pub fn node(&self) -> &Node {
        &self.node
    }

    /// Whether the node has specs and contributes them (the prim has opinions).
    pub fn contributes(&self) -> bool {
        self.node.has_specs && !self.node.inert && !self.node.culled
    }

    /// The specs that contribute opinions, strongest first.
    pub fn contributing_specs(&self) -> &[(StackLayer, &'a PrimSpec)] {
        if self.contributes() { &self.specs } else { &[] }
    }

    /// The full index.
    pub fn index(&self) -> PrimIndex {
        PrimIndex {
            nodes: vec![self.node.clone()],
            instanceable: false,
            has_payloads: false,
        }
    }
}

/// What decides whether two instances share a prototype (`PcpInstanceKey`): the arcs
/// of their instanceable nodes and their composed variant selections. Instances with
/// equal keys compose their children the same, so usd-core composes them once.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct InstanceKey {
    arcs: Vec<InstanceArc>,
    /// Set name -> selection, sorted by set name.
    selections: Vec<(String, String)>,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct InstanceArc {
    arc: ArcKind,
    /// The layer stack by its root layer, and whether it is the stage's own (an arc to
    /// the root layer's file opens another): stack ids are numbered in the order indexes
    /// meet them, which differs between threads composing parts of one stage.
    stack: (LayerId, bool),
    path: String,
    /// The map to the root's time offset and scale, as bits (compared exactly).
    offset: (u64, u64),
}

/// More nodes than this in one index means runaway arcs: stop adding. Pcp's own limit
/// (usd-core 26.11 composes an index of 2^16 - 1 nodes and reports
/// `PcpErrorType_IndexCapacityExceeded` past it).
pub const MAX_NODES: usize = 65_535;
/// Namespace this much deeper than the deepest prim any loaded layer authors means runaway
/// arcs (a class reaching its own ancestor). Counted from the authored depth, so a deep
/// layer composes whole (up to [`MAX_STAGE_WORK_BUDGET`]), while arcs
/// that keep re-entering themselves stop as soon in a shallow scene as before.
pub const MAX_NAMESPACE_DEPTH: usize = 256;
/// Indexing work one stage may take: the sum, over every index built (nested builds
/// included), of the nodes its arcs added times its prim's namespace depth, as adding a
/// node costs in proportion to its path, plus a unit per node carried down from the
/// parent's index (its path extended by a name, its specs its parent site's children)
/// when the index is small enough for the site cache and its depth otherwise, plus one
/// unit per sibling each new node is placed among (placing it compares it with them), a
/// quarter unit per node a variant selection search visits (`SEARCH_VISITS_PER_UNIT`),
/// and, per prim copied from a prototype to another instance, two units for each path
/// element, opinion and map it holds (see `Copier`). A prim that no arc reaches is no
/// build and costs nothing, and one below an arc costs its nodes: plain namespace,
/// however deep, is what the layers author, never runaway. Past the budget no arc is added and no further prim is composed. The 100 MB
/// benchmark layer of 110,598 lights takes under 570,000; arcs that
/// keep re-entering themselves a level deeper (namespace hundreds of levels deep, each
/// index a thousand nodes) reach it in about a second, where usd-core never finishes.
pub const STAGE_WORK_BUDGET: u64 = 50_000_000;
/// The budget is at least this many times the authored prims' depths summed: an arc
/// authored deep in namespace costs its depth, and a layer may author one at every level
/// of a deep chain.
const AUTHORED_WORK_FACTOR: u64 = 4;
/// Nodes a variant selection search visits for a unit of work: a visit takes about a
/// quarter of the instructions of a unit elsewhere (callgrind, each stage cut at the
/// default budget: seed 647, all searches, 77 instructions a unit at a unit a visit;
/// seed 147, arcs and copies, 267).
const SEARCH_VISITS_PER_UNIT: u64 = 4;
/// The most work a stage may take whatever its layers author.
const MAX_STAGE_WORK_BUDGET: u64 = 200_000_000;
/// A site more levels than this below the prim it serves means runaway arcs. Each
/// level of growth needs one more hop through an arc authored above a deeper target;
/// real asset chains stay within a few levels of the prim they compose.
pub const MAX_SITE_DEPTH_GROWTH: usize = 32;

impl PrimIndex {
    fn single(stack: StackId, path: &PrimPath, has_specs: bool) -> PrimIndex {
        PrimIndex {
            nodes: vec![Node {
                stack,
                path: path.clone(),
                arc: ArcKind::Root,
                parent: None,
                origin: None,
                children: Vec::new(),
                sibling_num: 0,
                namespace_depth: 0,
                map_to_parent: PathMap::identity(),
                map_to_root: PathMap::identity(),
                has_specs,
                inert: false,
                culled: false,
                due_to_ancestor: false,
                restricted_depth: 0,
                source: None,
                position: 0,
                origin_root: 0,
                origin_chain: 0,
                shares_origin_site: false,
                nesting_depth: 0,
            }],
            instanceable: false,
            has_payloads: false,
        }
    }

    /// Node indices, strongest first (pre-order, children in strength order).
    pub fn strength_order(&self) -> Vec<NodeId> {
        let mut out = Vec::with_capacity(self.nodes.len());
        let mut stack = vec![0];
        while let Some(n) = stack.pop() {
            if n >= self.nodes.len() {
                continue;
            }
            out.push(n);
            stack.extend(self.nodes[n].children.iter().rev());
        }
        out
    }

    pub fn can_contribute(&self, n: NodeId) -> bool {
        !self.nodes[n].inert && !self.nodes[n].culled
    }

    fn is_inert(&self, n: NodeId) -> bool {
        self.nodes[n].inert || self.nodes[n].culled
    }

    /// Marks a node inert (or not), recording where it stopped contributing.
    fn set_inert(&mut self, n: NodeId, inert: bool) {
        if self.nodes[n].inert != inert {
            self.nodes[n].inert = inert;
            self.record_restriction(n);
        }
    }

    /// Marks a node culled (or not), recording where it stopped contributing.
    fn set_culled(&mut self, n: NodeId, culled: bool) {
        if self.nodes[n].culled != culled {
            self.nodes[n].culled = culled;
            self.record_restriction(n);
        }
    }

    /// The first restriction counts: a node that stopped contributing at a shallower
    /// site keeps that depth when it is also culled later (as usd-core 26.11 reports).
    fn record_restriction(&mut self, n: NodeId) {
        let node = &mut self.nodes[n];
        if !(node.inert || node.culled) {
            node.restricted_depth = 0;
        } else if node.restricted_depth == 0 {
            node.restricted_depth = node.path.element_count();
        }
    }

    /// Whether node `n` may contribute opinions authored at an ancestral path of
    /// `elements` elements, one of its site's namespace ancestors (or the site itself).
    fn contributes_at(&self, n: NodeId, elements: usize) -> bool {
        let depth = self.nodes[n].restricted_depth;
        depth == 0 || depth > elements
    }

    fn site(&self, n: NodeId) -> Site {
        (self.nodes[n].stack, self.nodes[n].path.clone())
    }

    fn same_site(&self, n: NodeId, site: &Site) -> bool {
        self.nodes[n].stack == site.0 && self.nodes[n].path == site.1
    }

    /// Whether two nodes have one site, compared in place: strength comparisons ask this
    /// in their inner loops, and copying a site's path for it was a fifth of the time of
    /// composing the random scenes with the largest indexes.
    fn same_site_as(&self, a: NodeId, b: NodeId) -> bool {
        self.nodes[a].stack == self.nodes[b].stack && self.nodes[a].path == self.nodes[b].path
    }

    /// Sets the cached origin facts and nesting depths of the nodes from `from` on;
    /// those before it must already be set. A chain may run through later nodes (an
    /// index in strength order).
    fn cache_origin_facts(&mut self, from: NodeId) {
        const UNSET: u32 = u32::MAX;
        for node in &mut self.nodes[from..] {
            node.origin_chain = UNSET;
        }
        let mut chain = Vec::new();
        for n in from..self.nodes.len() {
            let mut at = n;
            let (root, mut count) = loop {
                let node = &self.nodes[at];
                if node.origin_chain != UNSET {
                    break (node.origin_root, node.origin_chain);
                }
                match node.origin {
                    Some(o) if Some(o) != node.parent => {
                        chain.push(at);
                        at = o;
                    }
                    _ => {
                        self.nodes[at].origin_root = at as u32;
                        self.nodes[at].origin_chain = 0;
                        break (at as u32, 0);
                    }
                }
            };
            while let Some(x) = chain.pop() {
                count += 1;
                self.nodes[x].origin_root = root;
                self.nodes[x].origin_chain = count;
            }
            self.nodes[n].shares_origin_site = self.nodes[n]
                .origin
                .is_some_and(|o| self.same_site_as(o, n));
        }
        // Nesting depths, once every node's placeholder parent is known.
        for node in &mut self.nodes[from..] {
            node.nesting_depth = UNSET;
        }
        for n in from..self.nodes.len() {
            let mut at = n;
            let mut depth = loop {
                if self.nodes[at].nesting_depth != UNSET {
                    break self.nodes[at].nesting_depth;
                }
                match self.parent_through_placeholder(at) {
                    Some(p) => {
                        chain.push(at);
                        at = p;
                    }
                    None => {
                        self.nodes[at].nesting_depth = 0;
                        break 0;
                    }
                }
            };
            while let Some(x) = chain.pop() {
                depth += 1;
                self.nodes[x].nesting_depth = depth;
            }
        }
    }

    /// Levels of namespace this node's site is below where its arc was introduced.
    pub fn depth_below_introduction(&self, n: NodeId) -> usize {
        match self.nodes[n].parent {
            None => 0,
            Some(p) => {
                (self.nodes[p].path.depth()).saturating_sub(self.nodes[n].namespace_depth as usize)
            }
        }
    }

    /// The node's path with the names it is below its introduction dropped (and the
    /// selections after each dropped name); empty when it has fewer names than that.
    pub fn path_at_introduction(&self, n: NodeId) -> String {
        let levels = self.depth_below_introduction(n);
        let node_path = self.nodes[n].path.text();
        if levels == 0 {
            return node_path;
        }
        let elements = path::elements(&node_path);
        let mut end = elements.len();
        for _ in 0..levels {
            while end > 0 && elements[end - 1].starts_with('{') {
                end -= 1;
            }
            if end == 0 {
                return String::new();
            }
            end -= 1;
        }
        path::join(&elements[..end])
    }

    /// Whether [`Self::path_at_introduction`] is a root prim's path, answered from depths
    /// alone when the path holds no variant selection: culling asks this of every
    /// inherit node of every prim below an inherit, however deep.
    fn introduced_at_root_prim(&self, n: NodeId) -> bool {
        let path = &self.nodes[n].path;
        if path.element_count() == path.depth() {
            return path.depth() == self.depth_below_introduction(n) + 1;
        }
        path::is_root_prim_path(&self.path_at_introduction(n))
    }

    /// `a` and `b` (at tree depths `depth_a`, `depth_b`), the deeper one replaced by its
    /// ancestor at the other's depth.
    fn to_common_depth(
        &self,
        (a, depth_a): (NodeId, usize),
        (b, depth_b): (NodeId, usize),
    ) -> (NodeId, NodeId) {
        let parent = |n: NodeId| self.nodes[n].parent.unwrap_or(n);
        let (mut x, mut y) = (a, b);
        for _ in depth_b..depth_a {
            x = parent(x);
        }
        for _ in depth_a..depth_b {
            y = parent(y);
        }
        (x, y)
    }

    fn origin_root_with_count(&self, n: NodeId) -> (NodeId, usize) {
        (
            self.nodes[n].origin_root as NodeId,
            self.nodes[n].origin_chain as usize,
        )
    }

    /// Which of `a` and `b` a strength-order walk from the root reaches first (a node
    /// before its subtree, children in order). Found from the two nodes' chains up to
    /// their lowest common ancestor, not by walking the index: sorting the nodes of a
    /// large index walked it once per comparison, and a random scene of 6 KB took
    /// minutes. A node not linked into the tree (one being placed) is never reached.
    fn origin_is_stronger(&self, a: NodeId, b: NodeId) -> Ordering {
        // The walk reaches only nodes linked into the tree (not one being placed).
        let (depth_a, depth_b) = match (self.linked_depth(a), self.linked_depth(b)) {
            (Some(x), Some(y)) => (x, y),
            (Some(_), None) => return Ordering::Less,
            (None, Some(_)) => return Ordering::Greater,
            (None, None) => return Ordering::Equal,
        };
        let (mut x, mut y) = self.to_common_depth((a, depth_a), (b, depth_b));
        let parent = |n: NodeId| self.nodes[n].parent.unwrap_or(n);
        if x == y {
            // One is the other's ancestor (or they are one node): the walk meets the
            // ancestor first.
            return if depth_a <= depth_b {
                Ordering::Less
            } else {
                Ordering::Greater
            };
        }
        while parent(x) != parent(y) {
            x = parent(x);
            y = parent(y);
        }
        self.nodes[x].position.cmp(&self.nodes[y].position)
    }

    /// The number of arcs from the root down to `n`, if every node on the way is among
    /// its parent's children.
    fn linked_depth(&self, mut n: NodeId) -> Option<usize> {
        let mut depth = 0;
        while let Some(parent) = self.nodes[n].parent {
            if self.nodes[parent].children.get(self.nodes[n].position) != Some(&n) {
                return None;
            }
            depth += 1;
            n = parent;
        }
        (n == 0).then_some(depth)
    }

    /// Records each child's place in `parent`'s list from `from` on.
    fn renumber_children(&mut self, parent: NodeId, from: usize) {
        for at in from..self.nodes[parent].children.len() {
            let child = self.nodes[parent].children[at];
            self.nodes[child].position = at;
        }
    }

    /// The instance node inheriting the class hierarchy `n` belongs to, and the first
    /// class of that hierarchy. A specializes node's root copy stands for its
    /// placeholder, whose parent is the hierarchy's real instance (usd-core 26.11's
    /// `Pcp_FindStartingNodeOfClassHierarchy`).
    fn class_hierarchy_start(&self, n: NodeId) -> (NodeId, NodeId) {
        let placeholder_of = |x: NodeId| match self.nodes[x].origin {
            Some(origin) if is_propagated_specializes(self, x) => origin,
            _ => x,
        };
        let mut instance = placeholder_of(n);
        let depth = self.depth_below_introduction(instance);
        let mut class = instance;
        while self.nodes[instance].arc.is_class_based()
            && self.depth_below_introduction(instance) == depth
        {
            let Some(parent) = self.nodes[instance].parent else {
                break;
            };
            class = instance;
            instance = placeholder_of(parent);
        }
        (instance, class)
    }

    /// Whether `n` lies below `ancestor` (or is it), a specializes node's root copy
    /// counting as below its placeholder's parent: two specializes reached through
    /// one another then keep the specialized-is-weaker order whatever their depths.
    fn is_nested_under(&self, n: NodeId, ancestor: NodeId) -> bool {
        let (depth, target) = (
            self.nodes[n].nesting_depth,
            self.nodes[ancestor].nesting_depth,
        );
        // The walk up meets one node per level: only the one at the ancestor's depth
        // can be it (none when the ancestor is deeper).
        let mut at = n;
        for _ in target..depth {
            match self.parent_through_placeholder(at) {
                Some(p) => at = p,
                None => return false,
            }
        }
        at == ancestor
    }

    /// The node `n` hangs below: its parent, or for a specializes node's root copy its
    /// placeholder, which the copy stands for (usd-core 26.11 copies the placeholder's
    /// dependency flags and nesting to it).
    fn parent_through_placeholder(&self, n: NodeId) -> Option<NodeId> {
        if is_propagated_specializes(self, n) {
            self.nodes[n].origin
        } else {
            self.nodes[n].parent
        }
    }

    /// Sibling strength (`Less` = `a` is stronger).
    fn compare_siblings(&self, a: NodeId, b: NodeId) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        let (na, nb) = (&self.nodes[a], &self.nodes[b]);
        match na.arc.cmp(&nb.arc) {
            Ordering::Equal => {}
            other => return other,
        }
        let deeper_first = nb.namespace_depth.cmp(&na.namespace_depth);
        let (Some(a_origin), Some(b_origin)) = (na.origin, nb.origin) else {
            return na.sibling_num.cmp(&nb.sibling_num);
        };
        if na.arc == ArcKind::Specialize {
            let (a_root, a_chain) = self.origin_root_with_count(a);
            let (b_root, b_chain) = self.origin_root_with_count(b);
            let nested =
                self.is_nested_under(a_root, b_root) || self.is_nested_under(b_root, a_root);
            if !nested && deeper_first != Ordering::Equal {
                return deeper_first;
            }
            let a_authored = Some(a_origin) == na.parent;
            let b_authored = Some(b_origin) == nb.parent;
            if a_origin == b_origin {
                if !a_authored && !b_authored {
                    // One implied across an arc to the root, one propagated: the
                    // implied (more local) one is stronger.
                    let a_implied = !na.shares_origin_site;
                    let b_implied = !nb.shares_origin_site;
                    return b_implied.cmp(&a_implied);
                }
            } else if a_root != b_root {
                return self.origin_is_stronger(a_root, b_root);
            } else {
                let depth_of = |origin: NodeId, authored: bool| {
                    if authored || !self.nodes[origin].arc.is_class_based() {
                        return 0;
                    }
                    let (instance, _) = self.class_hierarchy_start(origin);
                    self.nodes[instance].namespace_depth
                };
                let (a_depth, b_depth) = (
                    depth_of(a_origin, a_authored),
                    depth_of(b_origin, b_authored),
                );
                if a_depth != b_depth {
                    return a_depth.cmp(&b_depth);
                }
                if a_chain != b_chain {
                    return b_chain.cmp(&a_chain);
                }
                let root_stack = self.nodes[0].stack;
                if na.stack == root_stack && nb.stack == root_stack && !a_authored && !b_authored {
                    let a_implied = !na.shares_origin_site;
                    let b_implied = !nb.shares_origin_site;
                    if a_implied != b_implied {
                        return b_implied.cmp(&a_implied);
                    }
                }
                return self.origin_is_stronger(a_origin, b_origin);
            }
        } else {
            if deeper_first != Ordering::Equal {
                return deeper_first;
            }
            if a_origin != b_origin {
                let r = self.origin_is_stronger(a_origin, b_origin);
                if r != Ordering::Equal {
                    return r;
                }
            }
        }
        na.sibling_num.cmp(&nb.sibling_num)
    }

    /// Strength of any two nodes of this index (`Less` = `a` is stronger).
    fn compare_nodes(&self, a: NodeId, b: NodeId) -> Ordering {
        self.compare_in_strength_walk(a, b, true)
    }

    /// Where two nodes come in a strength-order walk that visits a node's subtree
    /// before the node (`Less` = `a` comes first): the order usd-core 26.11 evaluates
    /// implied classes in (seen in its indexing trace: a class found deeper is
    /// propagated before its ancestors', sibling subtrees in strength order).
    fn compare_nodes_post_order(&self, a: NodeId, b: NodeId) -> Ordering {
        self.compare_in_strength_walk(a, b, false)
    }

    fn compare_in_strength_walk(&self, a: NodeId, b: NodeId, ancestors_first: bool) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        // Task queues compare deep nodes often: walk up without collecting the chains.
        let depth = |mut n: NodeId| {
            let mut d = 0;
            while let Some(p) = self.nodes[n].parent {
                d += 1;
                n = p;
            }
            d
        };
        let (depth_a, depth_b) = (depth(a), depth(b));
        let (mut x, mut y) = self.to_common_depth((a, depth_a), (b, depth_b));
        let parent = |n: NodeId| self.nodes[n].parent.unwrap_or(n);
        if x == y {
            // One is the other's ancestor.
            let ancestor_first = depth_a.cmp(&depth_b);
            return if ancestors_first {
                ancestor_first
            } else {
                ancestor_first.reverse()
            };
        }
        while parent(x) != parent(y) {
            x = parent(x);
            y = parent(y);
        }
        self.compare_siblings(x, y)
    }

    /// Inserts a child among its siblings the way Pcp does: before the first one, after
    /// the last one, or before the first sibling it is stronger than.
    fn insert_in_strength_order(&mut self, parent: NodeId, child: NodeId) {
        let siblings = self.nodes[parent].children.clone();
        let stronger = |s: NodeId| self.compare_siblings(child, s) == Ordering::Less;
        let at = match (siblings.first(), siblings.last()) {
            (Some(&first), Some(&last)) => {
                if stronger(first) {
                    0
                } else if !stronger(last) {
                    siblings.len()
                } else {
                    siblings
                        .iter()
                        .position(|&s| stronger(s))
                        .unwrap_or(siblings.len())
                }
            }
            _ => 0,
        };
        self.nodes[parent].children.insert(at, child);
        self.renumber_children(parent, at);
    }

    fn push_child(&mut self, parent: NodeId, node: Node) -> NodeId {
        let id = self.nodes.len();
        self.nodes.push(node);
        self.cache_origin_facts(id);
        self.insert_in_strength_order(parent, id);
        id
    }

    /// Splices `sub` in below `parent`, its root becoming the arc's node.
    fn insert_subgraph(&mut self, parent: NodeId, sub: PrimIndex, arc: &ArcFields) -> NodeId {
        let base = self.nodes.len();
        self.has_payloads |= sub.has_payloads;
        let root_map = self.nodes[parent].map_to_root.compose(&arc.map);
        for (i, mut node) in sub.nodes.into_iter().enumerate() {
            node.children = node.children.iter().map(|c| c + base).collect();
            if i == 0 {
                node.arc = arc.kind;
                node.parent = Some(parent);
                node.origin = Some(arc.origin);
                node.sibling_num = arc.sibling;
                node.namespace_depth = arc.namespace_depth;
                node.map_to_parent = arc.map.clone();
                node.map_to_root = root_map.clone();
                node.source = arc.source;
            } else {
                node.parent = node.parent.map(|p| p + base);
                node.origin = node.origin.map(|o| o + base);
                node.map_to_root = root_map.compose(&node.map_to_root);
            }
            self.nodes.push(node);
        }
        self.cache_origin_facts(base);
        self.insert_in_strength_order(parent, base);
        base
    }

    fn has_child_of_kind(&self, n: NodeId, pred: fn(ArcKind) -> bool) -> bool {
        self.nodes[n]
            .children
            .iter()
            .any(|&c| pred(self.nodes[c].arc))
    }

    /// `Pcp_ChildNodeIsInstanceable`: a node of a direct arc (or below one) with specs.
    fn node_is_instanceable(&self, n: NodeId) -> bool {
        self.node_is_instanceable_in(n, false)
    }

    /// [`Self::node_is_instanceable`] in a graph that is a nested build's when `nested`.
    /// Pcp hands an arc's direct dependency down to the nodes of the ancestral subgraph it
    /// splices in only at the top level (`_AddArc` without a previous stack frame): in a
    /// nested build a node is direct only when one of the build's arcs added it.
    fn node_is_instanceable_in(&self, n: NodeId, nested: bool) -> bool {
        let mut direct = false;
        let mut at = Some(n);
        while let Some(i) = at {
            if self.nodes[i].parent.is_none() {
                break;
            }
            if !self.nodes[i].due_to_ancestor {
                direct = true;
                break;
            }
            if nested {
                break;
            }
            at = self.parent_through_placeholder(i);
        }
        direct && self.can_contribute(n) && self.nodes[n].has_specs
    }

    fn inert_subtree(&mut self, n: NodeId) {
        self.set_inert(n, true);
        for c in self.nodes[n].children.clone() {
            self.inert_subtree(c);
        }
    }

    fn set_culled_if_possible(&mut self, n: NodeId, root_stack: StackId) {
        if self.can_be_culled(n, root_stack) {
            self.set_culled(n, true);
        }
    }

    fn can_be_culled(&self, n: NodeId, root_stack: StackId) -> bool {
        let node = &self.nodes[n];
        if node.culled {
            return true;
        }
        if node.parent.is_none() || self.depth_below_introduction(n) == 0 {
            return false;
        }
        if node.arc == ArcKind::Inherit && node.stack == root_stack {
            let origin_node = if node.origin == node.parent {
                n
            } else {
                self.origin_root_with_count(n).0
            };
            if !self.introduced_at_root_prim(origin_node) {
                return false;
            }
        }
        if node.children.iter().any(|&c| !self.nodes[c].culled) {
            return false;
        }
        !(node.has_specs && self.can_contribute(n))
    }

    fn cull_subtrees(&mut self, n: NodeId, root_stack: StackId) {
        for c in self.nodes[n].children.clone() {
            self.cull_subtrees(c, root_stack);
        }
        self.set_culled_if_possible(n, root_stack);
    }

    /// Lays the nodes out in strength order and drops culled nodes no surviving node
    /// needs as an origin.
    fn finalize(&mut self) {
        let count = self.nodes.len();
        let mut erasable: Vec<bool> = self.nodes.iter().map(|n| n.culled).collect();
        for i in 0..count {
            if self.nodes[i].origin.is_some() {
                self.keep_origin_chain(i, &mut erasable);
            }
        }
        erasable[0] = false;
        // A node culled in an ancestor's index stays culled though an arc added below it
        // later contributes (an implied class under an ancestral inherit); Pcp erases
        // no parent of a node it keeps, so that node keeps its culled parents.
        for i in 0..count {
            if !erasable[i] {
                let mut p = self.nodes[i].parent;
                while let Some(pi) = p {
                    if !erasable[pi] {
                        break;
                    }
                    erasable[pi] = false;
                    p = self.nodes[pi].parent;
                }
            }
        }
        let order: Vec<NodeId> = self
            .strength_order()
            .into_iter()
            .filter(|&n| !erasable[n])
            .collect();
        let mut new_index = vec![usize::MAX; count];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let remap =
            |i: Option<NodeId>| i.and_then(|i| (new_index[i] != usize::MAX).then(|| new_index[i]));
        let mut nodes = Vec::with_capacity(order.len());
        for &old in &order {
            let mut node = self.nodes[old].clone();
            node.parent = remap(node.parent);
            node.origin = remap(node.origin);
            node.children = node
                .children
                .iter()
                .filter_map(|&c| remap(Some(c)))
                .collect();
            nodes.push(node);
        }
        self.nodes = nodes;
        self.cache_origin_facts(0);
        for n in 0..self.nodes.len() {
            self.renumber_children(n, 0);
        }
    }

    /// Pcp's `processOriginChain`: past the first node of `start`'s origin chain that
    /// stays, every culled origin stays too, with its culled ancestors, and each ancestor
    /// kept that way keeps its own origin chain (a culled root copy that stays keeps its
    /// placeholder, whichever node came first).
    fn keep_origin_chain(&self, start: NodeId, erasable: &mut [bool]) {
        let mut keep_rest = false;
        let mut at = start;
        loop {
            if !erasable[at] {
                keep_rest = true;
            } else if keep_rest {
                let mut p = Some(at);
                while let Some(pi) = p {
                    if !erasable[pi] {
                        break;
                    }
                    erasable[pi] = false;
                    if pi != at {
                        self.keep_origin_chain(pi, erasable);
                    }
                    p = self.nodes[pi].parent;
                }
            }
            let node = &self.nodes[at];
            match node.origin {
                Some(o) if Some(o) != node.parent => at = o,
                _ => break,
            }
        }
    }

    fn append_child_name(&mut self, child_path: &PrimPath) {
        let Some(parent) = child_path.parent() else {
            return;
        };
        let name = child_path.name();
        for node in &mut self.nodes {
            node.path = if node.path == *parent {
                child_path.clone()
            } else {
                node.path.child(name)
            };
        }
    }
}

/// Pcp's options for adding an arc.
#[derive(Clone, Copy, Debug)]
struct ArcOptions {
    direct_contributes: bool,
    include_ancestral: bool,
    skip_duplicate_nodes: bool,
    /// Queue no tasks for the new node (a specializes placeholder).
    no_tasks: bool,
    skip_tasks_for_expressed_arcs: bool,
}

impl Default for ArcOptions {
    fn default() -> Self {
        ArcOptions {
            direct_contributes: true,
            include_ancestral: false,
            skip_duplicate_nodes: false,
            no_tasks: false,
            skip_tasks_for_expressed_arcs: false,
        }
    }
}

/// The arc that connects a new node (or subgraph) to its parent.
struct ArcFields {
    kind: ArcKind,
    origin: NodeId,
    sibling: u32,
    namespace_depth: u32,
    map: PathMap,
    source: Option<ArcOrigin>,
}

struct NewArc {
    kind: ArcKind,
    parent: NodeId,
    origin: NodeId,
    site: Site,
    map: PathMap,
    sibling: u32,
    namespace_depth: Option<u32>,
    opts: ArcOptions,
    source: Option<ArcOrigin>,
}

/// Tasks in evaluation priority order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum TaskKind {
    References,
    Payload,
    Inherits,
    Specializes,
    // usd-core 26.11 copies specializes to the root before implying classes, so a
    // copy's origin is the placeholder where the arc was authored.
    ImpliedSpecializes,
    ImpliedClasses,
    /// Variant sets authored above a node's site (`/A` for a node at `/A/B`), whose
    /// selections nested index builds leave to the top-level one: only it sees every
    /// stronger opinion.
    AncestralVariantSets,
    AncestralVariantAuthored,
    AncestralVariantNoneFound,
    VariantSets,
    VariantAuthored,
    VariantNoneFound,
    UnresolvedPrimPathError,
}

#[derive(Clone, Debug)]
struct Task {
    kind: TaskKind,
    node: NodeId,
    /// Where the variant set is authored: the node's site path, or one of its
    /// namespace ancestors for an ancestral variant set.
    vset_path: String,
    vset: String,
    vset_num: u32,
}

/// The tasks [`Indexer::runs_before`] orders by node strength or variant set fields: a
/// binary heap under that order. A variant arc retries every variant set that found no
/// selection, so an index of 10^4 nodes pops 10^5 tasks from 10^3 queued ones, and a scan
/// per pop (each comparison a strength order of two nodes) took a random scene of 6 KB
/// half a minute. The heap stays valid as the index grows: nodes are only inserted, and
/// inserting one never changes how two others compare.
#[derive(Default)]
struct TaskHeap(Vec<Task>);

impl TaskHeap {
    fn peek(&self) -> Option<&Task> {
        self.0.first()
    }

    fn push(&mut self, g: &PrimIndex, task: Task) {
        self.0.push(task);
        let mut at = self.0.len() - 1;
        while at > 0 {
            let parent = (at - 1) / 2;
            if !Indexer::runs_before(g, &self.0[at], &self.0[parent]) {
                break;
            }
            self.0.swap(at, parent);
            at = parent;
        }
    }

    fn pop(&mut self, g: &PrimIndex) -> Option<Task> {
        if self.0.is_empty() {
            return None;
        }
        let task = self.0.swap_remove(0);
        self.sift_down(g, 0);
        Some(task)
    }

    fn sift_down(&mut self, g: &PrimIndex, mut at: usize) {
        loop {
            let mut first = at;
            for child in [2 * at + 1, 2 * at + 2] {
                if child < self.0.len() && Indexer::runs_before(g, &self.0[child], &self.0[first]) {
                    first = child;
                }
            }
            if first == at {
                return;
            }
            self.0.swap(at, first);
            at = first;
        }
    }

    /// Variant sets that found no selection look again (a new variant arc may author
    /// one); their kind changes, so the heap is rebuilt.
    fn retry_variants(&mut self, g: &PrimIndex) {
        let mut changed = false;
        for t in &mut self.0 {
            let retried = match t.kind {
                TaskKind::VariantNoneFound => TaskKind::VariantAuthored,
                TaskKind::AncestralVariantNoneFound => TaskKind::AncestralVariantAuthored,
                _ => continue,
            };
            t.kind = retried;
            changed = true;
        }
        if changed {
            for at in (0..self.0.len() / 2).rev() {
                self.sift_down(g, at);
            }
        }
    }
}

/// An enclosing (recursive) index build: the graph the subgraph will join.
struct Frame<'f> {
    requested: Site,
    parent_graph: &'f PrimIndex,
    parent_sites: &'f SiteIndex,
    parent_node: NodeId,
    previous: Option<&'f Frame<'f>>,
    skip_duplicate_nodes: bool,
}

/// The nodes of a graph by site, for the duplicate-site check every class arc makes
/// (Pcp scans the nodes; an index of 2^15 nodes made that quadratic). Nodes are only
/// appended and their sites never change once a build starts, so it catches up with
/// the nodes added since it was last used.
#[derive(Default)]
struct SiteIndex {
    indexed: usize,
    by_site: HashMap<u64, Vec<NodeId>, BuildHasherDefault<NameHasher>>,
}

impl SiteIndex {
    fn key(stack: StackId, p: &str) -> u64 {
        NameHasher::hash_of(p) ^ (stack as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }

    fn catch_up(&mut self, g: &PrimIndex) {
        for n in self.indexed..g.nodes.len() {
            let key = Self::key(g.nodes[n].stack, &g.nodes[n].path.text());
            self.by_site.entry(key).or_default().push(n);
        }
        self.indexed = g.nodes.len();
    }

    /// Whether a node of `g` (caught up with) that is neither inert nor culled uses the site.
    fn has_active_node(&self, g: &PrimIndex, stack: StackId, p: &str) -> bool {
        self.by_site.get(&Self::key(stack, p)).is_some_and(|nodes| {
            nodes.iter().any(|&i| {
                let n = &g.nodes[i];
                !n.inert && !n.culled && n.stack == stack && n.path == p
            })
        })
    }
}

/// The state of one (possibly recursive) index build.
struct Build<'f> {
    graph: PrimIndex,
    sites: SiteIndex,
    /// One capacity error per index, at the first arc refused, as Pcp reports one.
    capacity_reported: bool,
    /// Tasks whose order is their kind, then their node id (a fixed key): a heap, as an
    /// index of 10^4 nodes queues 10^4 of them and a scan per pop was quadratic.
    keyed_tasks: BinaryHeap<Reverse<(TaskKind, usize)>>,
    /// Payload, implied class and variant tasks, ordered by strength order or variant
    /// set fields.
    tasks: TaskHeap,
    implied_queued: HashSet<(TaskKind, NodeId)>,
    /// Per (node, prim path in it) a variant selection search starts from: that prim's
    /// path in the namespace of each node of the start's subtree, by node id. Variant
    /// tasks are retried after every variant arc, and each retry walks the same
    /// subtree: nodes are only ever appended, with ids above their parents', so each
    /// retry maps only the nodes added since. Each path has its element count, which
    /// each visit of a restricted node asks.
    selection_paths: HashMap<(NodeId, String), SearchPaths>,
    /// By node id, what selection searches ask of each variant node (None for other
    /// arcs), made when a search first meets the node rather than on each of the 10^6
    /// visits an index's retried searches can pay it.
    variant_intros: Vec<Option<VariantIntro>>,
    root_site: Site,
    eval_implied_specializes: bool,
    eval_variants: bool,
    frame: Option<&'f Frame<'f>>,
}

/// A list-op item with the layer (and span) that authored it.
#[derive(Clone, Debug)]
pub struct Sourced<T> {
    pub value: T,
    pub layer: StackLayer,
    pub span: Span,
}

/// Applies one SdfListOp over a weaker list: delete, add, prepend, append, then reorder,
/// with `key` deciding which items are the same (references compare anchored paths).
pub fn apply_list_op<T: Clone + PartialEq, K: PartialEq>(
    op: &ListOp<T>,
    weaker: Vec<Sourced<T>>,
    layer: StackLayer,
    key: &dyn Fn(&T) -> K,
) -> Vec<Sourced<T>> {
    let wrap = |items: &[Spanned<T>]| -> Vec<Sourced<T>> {
        items
            .iter()
            .map(|i| Sourced {
                value: i.value.clone(),
                layer,
                span: i.span,
            })
            .collect()
    };
    let same = |a: &Sourced<T>, b: &Sourced<T>| key(&a.value) == key(&b.value);
    if op.is_explicit() {
        let mut out: Vec<Sourced<T>> = Vec::new();
        for item in op
            .items(ListOpKind::Explicit)
            .map_or_else(Vec::new, |e| wrap(&e.items))
        {
            if !out.iter().any(|o| same(o, &item)) {
                out.push(item);
            }
        }
        return out;
    }
    let mut result = weaker;
    if let Some(deleted) = op.items(ListOpKind::Delete) {
        let deleted = wrap(&deleted.items);
        result.retain(|r| !deleted.iter().any(|d| same(d, r)));
    }
    if let Some(added) = op.items(ListOpKind::Add) {
        for item in wrap(&added.items) {
            if !result.iter().any(|r| same(r, &item)) {
                result.push(item);
            }
        }
    }
    if let Some(prepended) = op.items(ListOpKind::Prepend) {
        let mut items: Vec<Sourced<T>> = Vec::new();
        for item in wrap(&prepended.items) {
            if !items.iter().any(|i| same(i, &item)) {
                items.push(item);
            }
        }
        result.retain(|r| !items.iter().any(|i| same(i, r)));
        result.splice(0..0, items);
    }
    if let Some(appended) = op.items(ListOpKind::Append) {
        // Of repeated items the last one counts.
        let mut items: Vec<Sourced<T>> = Vec::new();
        for item in wrap(&appended.items).into_iter().rev() {
            if !items.iter().any(|i| same(i, &item)) {
                items.insert(0, item);
            }
        }
        result.retain(|r| !items.iter().any(|i| same(i, r)));
        result.extend(items);
    }
    if let Some(order) = op.items(ListOpKind::Reorder) {
        let order: Vec<K> = order.items.iter().map(|i| key(&i.value)).collect();
        result = reorder(result, &order, &|s: &Sourced<T>| key(&s.value));
    }
    result
}

/// SdfListOp's reorder: each ordered item moves with the unordered items that follow it,
/// in the order given; unordered items before the first ordered one stay in front.
pub fn reorder<T, K: PartialEq>(items: Vec<T>, order: &[K], key: &dyn Fn(&T) -> K) -> Vec<T> {
    let mut unique: Vec<&K> = Vec::new();
    for k in order {
        if !unique.contains(&k) {
            unique.push(k);
        }
    }
    let position = |item: &T| unique.iter().position(|k| **k == key(item));
    let mut leading: Vec<T> = Vec::new();
    let mut runs: Vec<(usize, Vec<T>)> = Vec::new();
    for item in items {
        match position(&item) {
            Some(p) => runs.push((p, vec![item])),
            None => match runs.last_mut() {
                Some((_, run)) => run.push(item),
                None => leading.push(item),
            },
        }
    }
    runs.sort_by_key(|(p, _)| *p);
    leading.extend(runs.into_iter().flat_map(|(_, run)| run));
    leading
}

fn references_of(v: &FieldValue) -> Option<&ListOp<Reference>> {
    match v {
        FieldValue::References(op) => Some(op),
        _ => None,
    }
}

fn strings_of(v: &FieldValue) -> Option<&ListOp<String>> {
    match v {
        FieldValue::Paths(op) | FieldValue::Tokens(op) => Some(op),
        _ => None,
    }
}

/// A report from the generic stack-frame walk: which graph and node, and the path of
/// the site being checked translated into that graph's namespace.
fn frame_translate(requested: &str, current_root: &str, p: &str) -> String {
    if current_root == p {
        requested.to_string()
    } else {
        path::replace_prefix(requested, current_root, p).unwrap_or_else(|| requested.to_string())
    }
}

/// Builds prim indexes over a fully loaded layer set.
pub struct Indexer<'a> {
    pub layers: &'a LayerSet,
    /// Namespace deeper than this is runaway arcs: [`MAX_NAMESPACE_DEPTH`] below the
    /// deepest prim the layers author.
    pub namespace_limit: usize,
    pub stacks: Vec<LayerStack>,
    stack_of: HashMap<LayerId, StackId>,
    pub errors: Vec<CompositionError>,
    reported: HashSet<(LayerId, Span, String, String)>,
    pub root_stack: StackId,
    /// Indexing work so far, in [`STAGE_WORK_BUDGET`]'s units.
    work: u64,
    /// [`STAGE_WORK_BUDGET`] unless a test asks for less.
    work_budget: u64,
    /// The stage's one report of an exhausted work budget is made.
    budget_reported: bool,
    /// The authored arc added last: where the budget ran out when no arc is refused.
    last_arc: Option<ArcOrigin>,
    /// Stage prims (of the root layer stack) whose index is instanceable: nested builds
    /// of ancestors of the prim being indexed ask the stage, as Pcp asks its cache.
    instanceable_prims: HashSet<String>,
    /// The stage prim whose index is being computed (Pcp's root site); None before the
    /// first.
    indexing: Option<PrimPath>,
    /// The paths of the prim and variant specs that author a variant selection, in any
    /// loaded layer, each with the (layer, set) of its selections: variant selection
    /// searches ask of every node of an index, for every variant set, again on each
    /// retry, and one lookup rules most sites out (a key built and hashed per site made
    /// them half the time of composing a large index; sites whose selections are in
    /// other sets or other stacks' layers, looked up for their specs, a fifth of seed
    /// 647's largest index).
    selection_paths: OnceCell<SelectionPaths>,
    /// The sites [`Self::specs_at`] looked up lately, with their specs: composing a prim
    /// asks for each node's site's specs several times (its index, its opinions, its
    /// children), and a child's specs are its parent site's specs' children.
    sites: RefCell<SiteCache<'a>>,
}

/// Sites kept by [`SiteCache`]: enough for the nodes of an index and of its parent's, so
/// that each level of a deep chain below arcs finds its parent sites (a walk of the path
/// from every layer's root costs its depth, and a chain that walk's square).
const CACHED_SITES: usize = 8;

#[derive(Default)]
struct SiteCache<'a> {
    sites: Vec<CachedSite<'a>>,
    /// Lookups so far: the least recently used site is replaced.
    clock: u64,
}

struct CachedSite<'a> {
    stack: StackId,
    path: PrimPath,
    specs: Vec<(StackLayer, &'a PrimSpec)>,
    /// Per spec, the position after its child looked up last.
    next_child: Vec<usize>,
    used: u64,
}

impl<'a> Indexer<'a> {
    pub fn new(layers: &'a LayerSet, root: LayerId) -> Self {
        let (mut deepest, mut authored_work) = (0, 0);
        for layer in &layers.layers {
            let (depth, work) = authored_namespace(&layer.layer.root_prims);
            deepest = deepest.max(depth);
            authored_work += work;
        }
        let mut indexer = Indexer {
            namespace_limit: MAX_NAMESPACE_DEPTH + deepest,
            layers,
            stacks: Vec::new(),
            stack_of: HashMap::new(),
            errors: Vec::new(),
            reported: Default::default(),
            root_stack: 0,
            work: 0,
            // Composing what the layers author (a chain of 10^4 nested prims: 5 * 10^7
            // units) is no runaway, up to what this composer affords.
            work_budget: (AUTHORED_WORK_FACTOR.saturating_mul(authored_work))
                .clamp(STAGE_WORK_BUDGET, MAX_STAGE_WORK_BUDGET),
            budget_reported: false,
            last_arc: None,
            instanceable_prims: HashSet::new(),
            indexing: None,
            selection_paths: OnceCell::new(),
            sites: RefCell::default(),
        };
        indexer.root_stack = indexer.new_stack(root, "/");
        // The stage's layer stack is the root layer's plus a session layer, so an asset
        // arc to the root layer's own file opens another layer stack (the file alone):
        // its sites are not the stage's, and arcs between the two are no cycle.
        indexer.stack_of.remove(&root);
        indexer
    }

    fn stack(&mut self, root: LayerId, prim: &str) -> StackId {
        match self.stack_of.get(&root) {
            Some(&id) => id,
            None => self.new_stack(root, prim),
        }
    }

    fn new_stack(&mut self, root: LayerId, prim: &str) -> StackId {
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

    /// The stage prim whose index is being computed: where cycles (Pcp files them at the
    /// outermost root), sublayer problems and luxlint's own limits are reported.
    fn reported_prim(&self) -> String {
        self.indexing
            .as_ref()
            .map_or_else(String::new, PrimPath::text)
    }

    /// Where a problem met in `st` is reported: the root site of the graph being built
    /// (Pcp's `rootSite`), which is the stage prim, or in a nested index (an arc target's
    /// ancestral opinions, in this layer stack or another) that index's root prim.
    fn error_prim(st: &Build) -> String {
        st.graph.nodes[0].path.to_string()
    }

    /// Once per authored location and stage prim: the stage keeps the first of them
    /// that usd-core meets too (it indexes no prim below an instance whose prototype
    /// another instance gives).
    fn report(&mut self, kind: CompositionErrorKind, origin: ArcOrigin, prim: &str) {
        self.file(CompositionError {
            kind,
            origin,
            prim: prim.to_string(),
            indexed_prim: self.reported_prim(),
        });
    }

    /// Keeps an error unless one of its kind was reported at its origin for the same
    /// stage prim already.
    fn file(&mut self, error: CompositionError) {
        let key = (
            error.origin.layer,
            error.origin.span,
            format!("{:?}", error.kind),
            error.indexed_prim.clone(),
        );
        if self.reported.insert(key) {
            self.errors.push(error);
        }
    }

    /// An indexer for composing part of the walk below `at` on another thread, as this
    /// one would compose it now. It shares the layer stacks met so far and the work done,
    /// so its budget checks see no more work than this one would. Its own are the errors
    /// it meets (which [`Self::join`] files in the walk's order), the arc it adds last
    /// (none yet) and its caches. Of the instanceable stage prims it knows those above
    /// `at`: a nested build asks only about ancestors of the prim being indexed.
    pub fn fork(&self, at: &str) -> Indexer<'a> {
        let mut instanceable_prims = HashSet::new();
        let mut ancestor = at.to_string();
        while !ancestor.is_empty() {
            if self.instanceable_prims.contains(&ancestor) {
                instanceable_prims.insert(ancestor.clone());
            }
            ancestor = path::parent(&ancestor);
        }
        Indexer {
            layers: self.layers,
            namespace_limit: self.namespace_limit,
            stacks: self.stacks.clone(),
            stack_of: self.stack_of.clone(),
            errors: Vec::new(),
            reported: HashSet::new(),
            root_stack: self.root_stack,
            work: self.work,
            work_budget: self.work_budget,
            budget_reported: self.budget_reported,
            last_arc: None,
            instanceable_prims,
            indexing: self.indexing.clone(),
            selection_paths: self.selection_paths.clone(),
            sites: RefCell::default(),
        }
    }

    /// Takes in a fork made when this indexer had done `forked_at` work, which composed
    /// the part of the walk that comes next, if the budget covers its work: then every
    /// budget check in the part saw what it would have seen here, and this indexer goes
    /// on as if it had composed the part itself. Otherwise (false) nothing is taken.
    pub fn join(&mut self, fork: Indexer<'a>, forked_at: u64) -> bool {
        let done = fork.work - forked_at;
        if !self.budget_covers(done) {
            return false;
        }
        self.work += done;
        if fork.last_arc.is_some() {
            self.last_arc = fork.last_arc;
        }
        for error in fork.errors {
            self.file(error);
        }
        true
    }

    /// The layer stacks this indexer numbered, by root layer (the stage's own as `None`),
    /// for [`Self::adopt`]: a fork numbers the stacks it opens in the order it meets them.
    pub fn stack_roots(&self) -> Vec<Option<LayerId>> {
        let stage = |id: StackId| (id != self.root_stack).then_some(self.stacks[id].root);
        (0..self.stacks.len()).map(stage).collect()
    }

    /// Takes in the index of the instance `prim` made by a fork whose
    /// [`Self::stack_roots`] are `roots`, so that this indexer can compose below it: its
    /// nodes get this indexer's stack ids (opening the stacks it has not met at `prim`),
    /// and the prim counts as instanceable to the nested builds below it.
    pub fn adopt(&mut self, roots: &[Option<LayerId>], index: &mut PrimIndex, prim: &str) {
        self.instanceable_prims.insert(prim.to_string());
        for node in &mut index.nodes {
            node.stack = match roots[node.stack] {
                None => self.root_stack,
                Some(root) => self.stack(root, prim),
            };
        }
    }

    /// Adds `work` done outside index builds (copying an instance's prototype); whether
    /// the budget still covers all the work.
    pub fn charge(&mut self, work: u64) -> bool {
        self.work = self.work.saturating_add(work);
        !self.budget_exhausted()
    }

    /// [`Self::report_budget`] for work done after the walk (see [`Self::charge`]),
    /// below stage prim `prim`: filed as met indexing it, not whichever prim the walk
    /// indexed last (that depends on how the walk was split).
    pub fn report_budget_after_walk(&mut self, prim: &PrimPath) {
        self.resume_at(prim);
        self.report_budget(None, &prim.text());
    }

    /// Composition after the walk (an instance's children) goes on below stage prim
    /// `prim`: what it meets is filed as met indexing that prim, as the walk files it
    /// right after indexing a prim, not at whichever prim the walk indexed last (that
    /// depends on how the walk was split).
    pub fn resume_at(&mut self, prim: &PrimPath) {
        self.indexing = Some(prim.clone());
    }

    /// Whether `more` work on top of this indexer's leaves the budget unexhausted.
    pub fn budget_covers(&self, more: u64) -> bool {
        self.work.saturating_add(more) <= self.work_budget
    }

    /// Records that namespace grew past [`Indexer::namespace_limit`] below `prim`.
    pub fn report_capacity(&mut self, origin: ArcOrigin, prim: &str) {
        self.report(CompositionErrorKind::CapacityExceeded, origin, prim);
    }

    /// Another work budget than [`STAGE_WORK_BUDGET`], for tests that must exhaust it.
    pub fn with_work_budget(mut self, budget: u64) -> Self {
        self.work_budget = budget;
        self
    }

    /// Indexing work so far.
    pub fn work(&self) -> u64 {
        self.work
    }

    /// The stage's work budget, for tests of its size.
    #[cfg(test)]
    pub fn work_budget(&self) -> u64 {
        self.work_budget
    }

    /// Whether the stage has used up its work budget: no arc is added any more, and
    /// the stage composes no further prims.
    pub fn budget_exhausted(&self) -> bool {
        self.work > self.work_budget
    }

    /// Reports an exhausted budget once per stage, at the first arc it stops (or, when
    /// the budget ran out with no arc left to add, at the last arc added, or at the prim).
    pub fn report_budget(&mut self, refused: Option<ArcOrigin>, prim: &str) {
        // Without arcs (a plain hierarchy too deep to afford), at the prim's own spec.
        let origin = refused.or(self.last_arc).or_else(|| {
            let specs = self.specs_at_text(self.root_stack, prim);
            let (layer, spec) = specs.first()?;
            Some(ArcOrigin {
                layer: layer.layer,
                span: spec.span,
            })
        });
        if let Some(origin) = origin.filter(|_| !self.budget_reported) {
            self.budget_reported = true;
            self.report(CompositionErrorKind::CapacityExceeded, origin, prim);
        }
    }

    fn layer(&self, id: LayerId) -> &'a Layer {
        &self.layers.get(id).layer
    }

    fn has_prim_spec(&self, stack: StackId, p: &PrimPath) -> bool {
        p.is_root() || !self.specs_at(stack, p).is_empty()
    }

    /// The prim specs of a site, strongest layer first (none at `/`).
    pub fn specs_at(&self, stack: StackId, p: &PrimPath) -> Vec<(StackLayer, &'a PrimSpec)> {
        let mut cache = self.sites.borrow_mut();
        cache.clock += 1;
        let clock = cache.clock;
        let cached = |site: &CachedSite, path: &PrimPath| site.stack == stack && site.path == *path;
        if let Some(site) = cache.sites.iter_mut().find(|site| cached(site, p)) {
            site.used = clock;
            return site.specs.clone();
        }
        let Some(parent) = p.parent() else {
            return Vec::new();
        };
        let name = p.name();
        let specs: Vec<_> = match cache.sites.iter_mut().find(|site| cached(site, parent)) {
            Some(site) if !name.starts_with('{') => {
                site.used = clock;
                // Children are mostly asked for in authored order: each spec's next child
                // is tried before its name index (a layer's child names are unique).
                site.next_child.resize(site.specs.len(), 0);
                let specs = site.specs.iter().zip(&mut site.next_child);
                let children = specs.filter_map(|((sl, spec), next)| {
                    let at = match spec.children.get(*next) {
                        Some(child) if child.name == name => *next,
                        _ => spec.child_position(name)?,
                    };
                    *next = at + 1;
                    Some((*sl, &spec.children[at]))
                });
                children.collect()
            }
            Some(site) => {
                site.used = clock;
                let (set, selection) = variant_element(name);
                let variants = site.specs.iter().filter_map(|&(sl, spec)| {
                    spec.variant(set, selection).map(|variant| (sl, variant))
                });
                variants.collect()
            }
            None => {
                let text = p.text();
                let layers = self.layers;
                self.stacks[stack]
                    .layers
                    .iter()
                    .filter_map(|sl| layers.get(sl.layer).layer.prim_at(&text).map(|s| (*sl, s)))
                    .collect()
            }
        };
        let site = CachedSite {
            stack,
            path: p.clone(),
            specs: specs.clone(),
            next_child: Vec::new(),
            used: clock,
        };
        if cache.sites.len() < CACHED_SITES {
            cache.sites.push(site);
        } else if let Some(oldest) = cache.sites.iter_mut().min_by_key(|site| site.used) {
            *oldest = site;
        }
        specs
    }

    /// [`Self::specs_at`] of a path's text.
    fn specs_at_text(&self, stack: StackId, p: &str) -> Vec<(StackLayer, &'a PrimSpec)> {
        self.specs_at(stack, &PrimPath::from_text(p))
    }

    /// A list-op field composed over a site's layers, weakest first. Items are the same
    /// when their keys are, and a key is computed in the layer that authored the item
    /// (references compare asset paths anchored there).
    fn compose_site_list<T: Clone + PartialEq, K: Clone + PartialEq>(
        &self,
        stack: StackId,
        p: &PrimPath,
        field: &str,
        get: fn(&FieldValue) -> Option<&ListOp<T>>,
        key: &dyn Fn(&T, StackLayer) -> K,
    ) -> Vec<Sourced<T>> {
        let mut result: Vec<Sourced<(K, T)>> = Vec::new();
        for (layer, spec) in self.specs_at(stack, p).into_iter().rev() {
            let Some(op) = spec.fields.get(field).and_then(|f| get(&f.value)) else {
                continue;
            };
            let keyed = ListOp {
                edits: op
                    .edits
                    .iter()
                    .map(|e| crate::usda::model::ListEdit {
                        kind: e.kind,
                        span: e.span,
                        items: e
                            .items
                            .iter()
                            .map(|i| Spanned::new((key(&i.value, layer), i.value.clone()), i.span))
                            .collect(),
                    })
                    .collect(),
            };
            result = apply_list_op(&keyed, result, layer, &|v: &(K, T)| v.0.clone());
        }
        result
            .into_iter()
            .map(|s| Sourced {
                value: s.value.1,
                layer: s.layer,
                span: s.span,
            })
            .collect()
    }

    fn scan_arcs(&self, stack: StackId, p: &PrimPath) -> u8 {
        arcs_of(&self.specs_at(stack, p))
    }

    /// The index of the pseudo-root, whose children are the root prims.
    pub fn pseudo_root_index(&self) -> PrimIndex {
        PrimIndex::single(self.root_stack, &PrimPath::root(), true)
    }

    /// The finalized index of a prim of the root layer stack, from its parent's.
    pub fn compute_prim_index(&mut self, prim_path: &str, parent: &PrimIndex) -> PrimIndex {
        let prim_path = PrimPath::from_text(prim_path);
        self.indexing = Some(prim_path.clone());
        self.build_prim_index(&prim_path, parent)
    }

    /// [`Self::compute_prim_index`] of a stage prim by its path.
    pub fn compute_index_at(&mut self, prim_path: &PrimPath, parent: &PrimIndex) -> PrimIndex {
        self.indexing = Some(prim_path.clone());
        self.build_prim_index(prim_path, parent)
    }

    /// [`Self::compute_prim_index`] at a path's text.
    fn build_prim_index(&mut self, prim_path: &PrimPath, parent: &PrimIndex) -> PrimIndex {
        let site: Site = (self.root_stack, prim_path.clone());
        let flags = BuildFlags {
            eval_implied_specializes: true,
            eval_variants: true,
            root_contributes: true,
        };
        let mut index = self.build(&site, &site, flags, None, Some(parent));
        // Culling waits for the whole index: a node without opinions so far may still
        // gain contributing children, and culling restricts ancestral contributions.
        index.cull_subtrees(0, self.root_stack);
        index.instanceable = self.is_instanceable(&index, false);
        if index.instanceable {
            self.instanceable_prims.insert(prim_path.to_string());
        }
        index.finalize();
        index
    }

    /// The index `index` as a [`PlainIndex`], when it is its root node alone and no
    /// instance.
    pub fn plain(&self, index: &PrimIndex) -> Option<PlainIndex<'a>> {
        let [node] = index.nodes.as_slice() else {
            return None;
        };
        if index.instanceable {
            return None;
        }
        let pseudo_root = node.path.is_root();
        let specs = if node.has_specs && !pseudo_root {
            self.specs_at(node.stack, &node.path)
        } else {
            Vec::new()
        };
        Some(PlainIndex {
            node: node.clone(),
            specs,
            pseudo_root,
        })
    }

    /// The index of the child `path` of a prim whose index is `parent`, when its own specs
    /// author no arc: its root node alone too. [`Self::build`] reaches the same graph
    /// through a task queue that stays empty (no arc, no ancestral arc, no variant set to
    /// evaluate), at several times the cost; most prims of a large layer are such.
    /// `at` is the child's place among its parent's child names: where a spec of one
    /// layer, in authored order, has it, so that is looked at before the spec's name index.
    pub fn plain_child(
        &mut self,
        parent: &PlainIndex<'a>,
        path: &PrimPath,
        at: usize,
    ) -> Option<PlainIndex<'a>> {
        let name = path.name();
        let specs: Vec<(StackLayer, &'a PrimSpec)> = if parent.pseudo_root {
            self.specs_at(parent.node.stack, path)
        } else {
            let children = parent.specs.iter().filter_map(|&(layer, spec)| {
                let at = match spec.children.get(at) {
                    Some(child) if child.name == name => at,
                    _ => spec.child_position(name)?,
                };
                Some((layer, &spec.children[at]))
            });
            children.collect()
        };
        let has_specs = !specs.is_empty();
        let contributes = !parent.node.inert && !parent.node.culled;
        if has_specs && contributes && arcs_of(&specs) != 0 {
            return None;
        }
        self.indexing = Some(path.clone());
        Some(PlainIndex {
            node: Node {
                path: path.clone(),
                has_specs,
                ..parent.node.clone()
            },
            specs,
            pseudo_root: false,
        })
    }

    fn build<'f>(
        &mut self,
        site: &Site,
        root_site: &Site,
        flags: BuildFlags,
        frame: Option<&'f Frame<'f>>,
        cached_parent: Option<&PrimIndex>,
    ) -> PrimIndex {
        if site.1.is_root() {
            return PrimIndex::single(site.0, &site.1, true);
        }
        let graph = if site.1.is_variant_selection() {
            let mut g = PrimIndex::single(site.0, &site.1, self.has_prim_spec(site.0, &site.1));
            g.set_inert(0, !flags.root_contributes);
            g
        } else {
            self.initial_index_from_ancestor(site, flags, frame, cached_parent)
        };
        let carried = graph.nodes.len();
        let mut st = Build {
            graph,
            sites: SiteIndex::default(),
            capacity_reported: false,
            keyed_tasks: BinaryHeap::new(),
            tasks: TaskHeap::default(),
            implied_queued: HashSet::new(),
            selection_paths: HashMap::new(),
            variant_intros: Vec::new(),
            root_site: root_site.clone(),
            eval_implied_specializes: flags.eval_implied_specializes,
            eval_variants: flags.eval_variants,
            frame,
        };
        self.add_tasks_recursively(&mut st, 0, false, false, false);
        while let Some(task) = self.pop_task(&mut st) {
            if self.budget_exhausted() {
                // No arc can be added any more: the rest of the queue is only cost.
                self.report_budget(None, &self.reported_prim());
                break;
            }
            match task.kind {
                TaskKind::References => {
                    self.eval_references(&mut st, task.node, ArcKind::Reference)
                }
                TaskKind::Payload => self.eval_references(&mut st, task.node, ArcKind::Payload),
                TaskKind::Inherits => self.eval_class_arcs(&mut st, task.node, ArcKind::Inherit),
                TaskKind::Specializes => {
                    self.eval_class_arcs(&mut st, task.node, ArcKind::Specialize)
                }
                TaskKind::ImpliedClasses => self.eval_implied_classes(&mut st, task.node),
                TaskKind::ImpliedSpecializes => self.eval_implied_specializes(&mut st, task.node),
                TaskKind::AncestralVariantSets => {
                    self.eval_ancestral_variant_sets(&mut st, task.node)
                }
                TaskKind::VariantSets => self.eval_variant_sets(&mut st, task.node),
                TaskKind::AncestralVariantAuthored | TaskKind::VariantAuthored => {
                    self.eval_authored_variant(&mut st, &task)
                }
                TaskKind::AncestralVariantNoneFound | TaskKind::VariantNoneFound => {}
                TaskKind::UnresolvedPrimPathError => self.eval_unresolved_prim_path(&st, task.node),
            }
        }
        let depth = site.1.depth() as u64;
        let added = (st.graph.nodes.len() - carried) as u64;
        // A carried node finds its specs among its parent site's while the site cache
        // holds the parent index's sites beside this one's; past that each may be a walk
        // from every layer's root. Counted from the index, not the cache: the stage's
        // work is the same however the walk is split.
        let carried = carried as u64;
        let carried_work = if carried <= CACHED_SITES as u64 / 2 {
            carried
        } else {
            carried.saturating_mul(depth)
        };
        let work = added.saturating_mul(depth).saturating_add(carried_work);
        self.work = self.work.saturating_add(work);
        st.graph
    }

    fn initial_index_from_ancestor<'f>(
        &mut self,
        site: &Site,
        flags: BuildFlags,
        frame: Option<&'f Frame<'f>>,
        cached_parent: Option<&PrimIndex>,
    ) -> PrimIndex {
        let cached = cached_parent.filter(|_| {
            frame.is_none() && flags.eval_implied_specializes && site.0 == self.root_stack
        });
        let (mut graph, ancestor_instanceable) = match cached {
            Some(parent) => (parent.clone(), parent.instanceable),
            None => {
                let parent_path = site.1.parent().cloned().unwrap_or_else(PrimPath::root);
                let parent_site: Site = (site.0, parent_path);
                // A nested build leaves its ancestors' variants to the top-level
                // build too (ancestral variant tasks).
                let parent_flags = BuildFlags {
                    eval_implied_specializes: flags.eval_implied_specializes,
                    eval_variants: flags.eval_variants,
                    root_contributes: true,
                };
                let g = self.build(&parent_site, &parent_site, parent_flags, frame, None);
                // An ancestor of the prim being indexed is an instance (or not) as the
                // stage composed it, whatever this partial rebuild holds: a duplicate
                // site check may have left out the arcs that make it one.
                let stage_ancestor = parent_site.0 == self.root_stack
                    && self
                        .indexing
                        .as_ref()
                        .is_some_and(|p| p.has_prefix(&parent_site.1));
                let instanceable = if stage_ancestor {
                    self.instanceable_prims.contains(&parent_site.1.to_string())
                } else {
                    self.is_instanceable(&g, frame.is_some())
                };
                (g, instanceable)
            }
        };
        if ancestor_instanceable {
            disable_non_instanceable(&mut graph, 0, true, frame.is_some());
        }
        graph.append_child_name(&site.1);
        graph.instanceable = false;
        graph.has_payloads = false;
        for n in 0..graph.nodes.len() {
            if graph.nodes[n].has_specs {
                let has = self.has_prim_spec(graph.nodes[n].stack, &graph.nodes[n].path);
                graph.nodes[n].has_specs = has;
            }
            if n != 0 {
                graph.nodes[n].due_to_ancestor = true;
            }
        }
        if !flags.root_contributes {
            graph.set_inert(0, true);
        }
        graph
    }

    // ------------------------------------------------------------------ tasks --

    fn add_task(&self, st: &mut Build, kind: TaskKind, node: NodeId) {
        let implied = matches!(
            kind,
            TaskKind::ImpliedClasses | TaskKind::ImpliedSpecializes
        );
        if implied && !st.implied_queued.insert((kind, node)) {
            return;
        }
        if let Some(key) = Self::fixed_key(kind, node) {
            st.keyed_tasks.push(Reverse((kind, key)));
            return;
        }
        let task = Task {
            kind,
            node,
            vset_path: String::new(),
            vset: String::new(),
            vset_num: 0,
        };
        st.tasks.push(&st.graph, task);
    }

    /// The heap key of a task whose order among its kind is fixed by its node id:
    /// descendant nodes (added later) first for implied classes, the first added first
    /// otherwise. None for the kinds [`Self::runs_before`] orders by strength or by
    /// variant set.
    fn fixed_key(kind: TaskKind, node: NodeId) -> Option<usize> {
        match kind {
            TaskKind::Payload
            | TaskKind::ImpliedClasses
            | TaskKind::AncestralVariantAuthored
            | TaskKind::VariantAuthored
            | TaskKind::AncestralVariantNoneFound
            | TaskKind::VariantNoneFound => None,
            _ => Some(node),
        }
    }

    /// True when task `a` runs before task `b`.
    fn runs_before(g: &PrimIndex, a: &Task, b: &Task) -> bool {
        if a.kind != b.kind {
            return a.kind < b.kind;
        }
        match a.kind {
            TaskKind::Payload => g.compare_nodes(a.node, b.node) == Ordering::Less,
            TaskKind::ImpliedClasses => {
                g.compare_nodes_post_order(a.node, b.node) == Ordering::Less
            }
            TaskKind::AncestralVariantAuthored | TaskKind::VariantAuthored => {
                if a.node != b.node {
                    g.compare_nodes(a.node, b.node) == Ordering::Less
                } else {
                    // Sets authored higher in namespace first, then in authored order.
                    let depth = |t: &Task| path::element_count(&t.vset_path);
                    (depth(a), a.vset_num) < (depth(b), b.vset_num)
                }
            }
            TaskKind::AncestralVariantNoneFound | TaskKind::VariantNoneFound => {
                (a.node, &a.vset_path, a.vset_num) < (b.node, &b.vset_path, b.vset_num)
            }
            _ => a.node < b.node,
        }
    }

    fn pop_task(&self, st: &mut Build) -> Option<Task> {
        // The two queues hold different kinds, and kinds run in their order.
        let keyed_first = match (st.keyed_tasks.peek(), st.tasks.peek()) {
            (Some(Reverse((kind, _))), Some(b)) => *kind < b.kind,
            (Some(_), None) => true,
            (None, _) => false,
        };
        let task = if keyed_first {
            let Reverse((kind, node)) = st.keyed_tasks.pop()?;
            Task {
                kind,
                node,
                vset_path: String::new(),
                vset: String::new(),
                vset_num: 0,
            }
        } else {
            st.tasks.pop(&st.graph)?
        };
        if matches!(
            task.kind,
            TaskKind::ImpliedClasses | TaskKind::ImpliedSpecializes
        ) {
            st.implied_queued.remove(&(task.kind, task.node));
        }
        Some(task)
    }

    fn retry_variant_tasks(st: &mut Build) {
        st.tasks.retry_variants(&st.graph);
    }

    fn add_tasks_recursively(
        &self,
        st: &mut Build,
        n: NodeId,
        skip_expressed: bool,
        eval_unresolved: bool,
        ancestral_variants: bool,
    ) {
        for c in st.graph.nodes[n].children.clone() {
            self.add_tasks_recursively(st, c, skip_expressed, eval_unresolved, ancestral_variants);
        }
        let node = &st.graph.nodes[n];
        let contributes = node.has_specs && st.graph.can_contribute(n);
        let mask = if contributes {
            self.scan_arcs(node.stack, &node.path)
        } else {
            0
        };
        if eval_unresolved && matches!(node.arc, ArcKind::Reference | ArcKind::Payload) {
            self.add_task(st, TaskKind::UnresolvedPrimPathError, n);
        }
        if st.eval_variants && mask & 2 != 0 {
            self.add_task(st, TaskKind::VariantSets, n);
        }
        if st.eval_variants && ancestral_variants && self.has_ancestral_variant_sets(&st.graph, n) {
            self.add_task(st, TaskKind::AncestralVariantSets, n);
        }
        if skip_expressed {
            return;
        }
        for (bit, kind) in [
            (16, TaskKind::Specializes),
            (1, TaskKind::Inherits),
            (8, TaskKind::Payload),
            (4, TaskKind::References),
        ] {
            if mask & bit != 0 {
                self.add_task(st, kind, n);
            }
        }
    }

    /// Queues the tasks for a node just added (and its subtree): implied classes, and
    /// for a grafted subgraph (`ancestral`) implied specializes and ancestral variants.
    fn add_tasks_for_node(&self, st: &mut Build, n: NodeId, skip_expressed: bool, ancestral: bool) {
        let g = &st.graph;
        if g.nodes[n].arc.is_class_based() {
            // A specializes node's root copy implies classes from where its
            // placeholder sits (the class hierarchy's start looks through it).
            let base = starting_node_for_implied_classes(g, n);
            self.add_task(st, TaskKind::ImpliedClasses, base);
        } else if has_class_based_child(g, n) {
            self.add_task(st, TaskKind::ImpliedClasses, n);
        }
        if st.eval_implied_specializes && ancestral && subtree_has_specializes(&st.graph, n) {
            self.add_task(st, TaskKind::ImpliedSpecializes, n);
        }
        let eval_unresolved = st.frame.is_none();
        self.add_tasks_recursively(st, n, skip_expressed, eval_unresolved, ancestral);
    }

    /// Whether variant sets are authored above node `n`'s site, at depths where the
    /// node may still contribute (a cheap scan before queueing ancestral variant tasks).
    fn has_ancestral_variant_sets(&self, g: &PrimIndex, n: NodeId) -> bool {
        let node = &g.nodes[n];
        let mut p = node.path.parent();
        while let Some(at) = p.filter(|at| !at.is_root()) {
            if g.contributes_at(n, at.element_count())
                && self
                    .specs_at(node.stack, at)
                    .iter()
                    .any(|(_, spec)| spec.fields.get("variantSetNames").is_some())
            {
                return true;
            }
            p = at.parent();
        }
        false
    }

    // ------------------------------------------------------------------- arcs --

    fn check_for_cycle(st: &Build, parent: NodeId, kind: ArcKind, site: &Site) -> bool {
        if kind == ArcKind::Variant {
            return false;
        }
        let mut child_path = site.1.to_string();
        let mut graph: &PrimIndex = &st.graph;
        let mut node = parent;
        let mut frame = st.frame;
        loop {
            let mut at = Some(node);
            while let Some(i) = at {
                let n = &graph.nodes[i];
                if n.stack == site.0
                    && (path::has_prefix(&n.path, &child_path)
                        || path::has_prefix(&child_path, &n.path))
                {
                    return true;
                }
                at = n.parent;
            }
            let Some(f) = frame else { return false };
            child_path = frame_translate(&f.requested.1, &graph.nodes[0].path, &child_path);
            graph = f.parent_graph;
            node = f.parent_node;
            frame = f.previous;
        }
    }

    /// True when `site` is more than [`MAX_SITE_DEPTH_GROWTH`] levels deeper than the
    /// prim being indexed. Pcp's cycle test only compares whole path prefixes, so a
    /// class chain that re-enters its own classes one child name lower each round
    /// (`/C/X` -> `/D/X` -> `/C/_c/X` -> `/D/_c/X` -> `/C/_c/_c/X` ...) passes it
    /// forever once a trailing name `X` separates the paths; usd-core loops on such
    /// an index too. This cuts the chain off.
    fn site_runs_away(st: &Build, site: &Site) -> bool {
        site.1.depth() > st.root_site.1.depth() + MAX_SITE_DEPTH_GROWTH
    }

    fn duplicate_exists(st: &mut Build, site: &Site) -> bool {
        st.sites.catch_up(&st.graph);
        let mut p = site.1.to_string();
        let mut graph: &PrimIndex = &st.graph;
        let mut sites = &st.sites;
        let mut frame = st.frame;
        loop {
            if sites.has_active_node(graph, site.0, &p) {
                return true;
            }
            let Some(f) = frame else { return false };
            p = frame_translate(&f.requested.1, &graph.nodes[0].path, &p);
            graph = f.parent_graph;
            sites = f.parent_sites;
            frame = f.previous;
        }
    }

    fn add_arc(&mut self, st: &mut Build, arc: NewArc) -> Option<NodeId> {
        let NewArc {
            kind,
            parent,
            origin,
            site,
            map,
            sibling,
            namespace_depth,
            mut opts,
            source,
        } = arc;
        if Self::check_for_cycle(st, parent, kind, &site) {
            if let Some(source) = source {
                self.report(
                    CompositionErrorKind::Cycle {
                        target: site.1.to_string(),
                        arc: kind,
                    },
                    source,
                    &self.reported_prim(),
                );
            }
            return None;
        }
        if self.budget_exhausted() {
            self.report_budget(source, &self.reported_prim());
            return None;
        }
        if st.graph.nodes.len() >= MAX_NODES || Self::site_runs_away(st, &site) {
            if let Some(source) = source
                && !std::mem::replace(&mut st.capacity_reported, true)
            {
                self.report(
                    CompositionErrorKind::CapacityExceeded,
                    source,
                    &self.reported_prim(),
                );
            }
            return None;
        }
        if let Some(f) = st.frame {
            opts.skip_duplicate_nodes |= f.skip_duplicate_nodes;
        }
        if opts.skip_duplicate_nodes && Self::duplicate_exists(st, &site) {
            return None;
        }
        let namespace_depth =
            namespace_depth.unwrap_or_else(|| st.graph.nodes[parent].path.depth() as u32);
        let fields = ArcFields {
            kind,
            origin,
            sibling,
            namespace_depth,
            map,
            source,
        };
        // Placing the node compares it with its siblings, now: arcs that keep adding
        // siblings to one node inside one build must meet the budget before it ends.
        let siblings = st.graph.nodes[parent].children.len() as u64;
        self.work = self.work.saturating_add(siblings);
        let new = if !opts.include_ancestral {
            let has_specs = self.has_prim_spec(site.0, &site.1);
            let map_to_root = st.graph.nodes[parent].map_to_root.compose(&fields.map);
            let node = Node {
                stack: site.0,
                path: site.1.clone(),
                arc: kind,
                parent: Some(parent),
                origin: Some(origin),
                children: Vec::new(),
                sibling_num: sibling,
                namespace_depth,
                map_to_parent: fields.map.clone(),
                map_to_root,
                has_specs,
                inert: !opts.direct_contributes,
                culled: false,
                due_to_ancestor: false,
                // A site that may not contribute directly contributes nothing.
                restricted_depth: usize::from(!opts.direct_contributes),
                source,
                position: 0,
                // Set by push_child.
                origin_root: 0,
                origin_chain: 0,
                shares_origin_site: false,
                nesting_depth: 0,
            };
            st.graph.push_child(parent, node)
        } else {
            let sub = {
                st.sites.catch_up(&st.graph);
                let frame = Frame {
                    requested: site.clone(),
                    parent_graph: &st.graph,
                    parent_sites: &st.sites,
                    parent_node: parent,
                    previous: st.frame,
                    skip_duplicate_nodes: opts.skip_duplicate_nodes,
                };
                let flags = BuildFlags {
                    eval_implied_specializes: false,
                    eval_variants: false,
                    root_contributes: opts.direct_contributes,
                };
                let root_site = st.root_site.clone();
                self.build(&site, &root_site, flags, Some(&frame), None)
            };
            st.graph.insert_subgraph(parent, sub, &fields)
        };
        if !opts.no_tasks {
            opts.skip_tasks_for_expressed_arcs |= opts.include_ancestral;
            self.add_tasks_for_node(
                st,
                new,
                opts.skip_tasks_for_expressed_arcs,
                opts.include_ancestral,
            );
        }
        if st.graph.nodes[new].path.is_root() {
            st.graph.inert_subtree(new);
        }
        if source.is_some() {
            self.last_arc = source;
        }
        Some(new)
    }

    fn eval_references(&mut self, st: &mut Build, n: NodeId, kind: ArcKind) {
        if !st.graph.can_contribute(n) {
            return;
        }
        let (stack, node_path) = st.graph.site(n);
        let field = if kind == ArcKind::Payload {
            "payload"
        } else {
            "references"
        };
        let layers = self.layers;
        let items = self.compose_site_list(stack, &node_path, field, references_of, &|r, sl| {
            let anchored = if r.asset_path.is_empty() {
                String::new()
            } else {
                layers.anchored_identifier(&r.asset_path, Some(sl.layer))
            };
            (
                anchored,
                r.prim_path.clone(),
                r.offset.offset.to_bits(),
                r.offset.scale.to_bits(),
            )
        });
        if kind == ArcKind::Payload && !items.is_empty() {
            st.graph.has_payloads = true;
        }
        for (arc_num, item) in items.into_iter().enumerate() {
            let origin = ArcOrigin {
                layer: item.layer.layer,
                span: item.span,
            };
            let reference = &item.value;
            let prim_path = &reference.prim_path;
            if !prim_path.is_empty()
                && (!prim_path.starts_with('/')
                    || path::contains_variant(prim_path)
                    || prim_path.contains('.'))
            {
                self.report(
                    CompositionErrorKind::UnresolvedPrim {
                        target: prim_path.clone(),
                        arc: kind,
                        asset_path: reference.asset_path.clone(),
                    },
                    origin,
                    &Self::error_prim(st),
                );
                continue;
            }
            let layer_offset = compose_offsets(item.layer.offset, reference.offset);
            let target_stack = if reference.asset_path.is_empty() {
                stack
            } else {
                let Some(resolved) = self
                    .layers
                    .resolve(&reference.asset_path, Some(item.layer.layer))
                else {
                    self.report(
                        CompositionErrorKind::UnresolvedAsset {
                            asset_path: reference.asset_path.clone(),
                            arc: kind,
                        },
                        origin,
                        &Self::error_prim(st),
                    );
                    continue;
                };
                match self.layers.loaded(&resolved) {
                    Ok(id) => self.stack(id, &self.reported_prim()),
                    Err(e) => {
                        self.report(
                            CompositionErrorKind::UnreadableAsset {
                                asset_path: reference.asset_path.clone(),
                                reason: e.to_string(),
                            },
                            origin,
                            &Self::error_prim(st),
                        );
                        continue;
                    }
                }
            };
            let mut direct = true;
            let target = if prim_path.is_empty() {
                let root_layer = self.layer(self.stacks[target_stack].root);
                match root_layer.default_prim().filter(|p| is_identifier(p)) {
                    Some(p) => format!("/{p}"),
                    None => {
                        self.report(
                            CompositionErrorKind::NoDefaultPrim {
                                asset_path: reference.asset_path.clone(),
                            },
                            origin,
                            &Self::error_prim(st),
                        );
                        direct = false;
                        "/".to_string()
                    }
                }
            } else {
                prim_path.clone()
            };
            let mut map = PathMap::arc(&target, &path::strip_variants(&node_path), layer_offset);
            if reference.asset_path.is_empty() {
                map = map.with_root_identity();
            }
            let opts = ArcOptions {
                direct_contributes: direct,
                include_ancestral: !path::is_root_prim_path(&target),
                ..Default::default()
            };
            self.add_arc(
                st,
                NewArc {
                    kind,
                    parent: n,
                    origin: n,
                    site: (target_stack, PrimPath::from_text(&target)),
                    map,
                    sibling: arc_num as u32,
                    namespace_depth: None,
                    opts,
                    source: Some(origin),
                },
            );
        }
    }

    fn eval_class_arcs(&mut self, st: &mut Build, n: NodeId, kind: ArcKind) {
        if !st.graph.can_contribute(n) {
            return;
        }
        let (stack, node_path) = st.graph.site(n);
        let field = if kind == ArcKind::Inherit {
            "inheritPaths"
        } else {
            "specializes"
        };
        let items = self.compose_site_list(stack, &node_path, field, strings_of, &|p, _| p.clone());
        for (arc_num, item) in items.into_iter().enumerate() {
            let origin = ArcOrigin {
                layer: item.layer.layer,
                span: item.span,
            };
            let target = &item.value;
            if !target.starts_with('/')
                || target == "/"
                || path::contains_variant(target)
                || target.contains('.')
            {
                continue;
            }
            let map = PathMap::arc(
                target,
                &path::strip_variants(&node_path),
                LayerOffset::default(),
            )
            .with_root_identity();
            let inherit_path = target.clone();
            self.add_class_based_arc(
                st,
                kind,
                n,
                n,
                map,
                inherit_path,
                arc_num as u32,
                None,
                Some(origin),
            );
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn add_class_based_arc(
        &mut self,
        st: &mut Build,
        kind: ArcKind,
        parent: NodeId,
        origin: NodeId,
        map: PathMap,
        inherit_path: String,
        sibling: u32,
        ignore_if_same_as: Option<Site>,
        source: Option<ArcOrigin>,
    ) -> Option<NodeId> {
        let site: Site = (
            st.graph.nodes[parent].stack,
            PrimPath::from_text(&inherit_path),
        );
        if let Some(existing) = st.graph.nodes[parent]
            .children
            .iter()
            .copied()
            .find(|&c| st.graph.same_site(c, &site))
        {
            // Of two specializes implied to the root, the one with the stronger origin
            // stays (the other stops counting).
            let implied_to_root = kind == ArcKind::Specialize && parent == 0 && parent != origin;
            let stronger = st.graph.nodes[existing]
                .origin
                .is_some_and(|o| st.graph.compare_nodes(origin, o) == Ordering::Less);
            if !(implied_to_root && stronger) {
                return Some(existing);
            }
            st.graph.inert_subtree(existing);
        }
        let direct = st.graph.nodes[parent].path != inherit_path
            && ignore_if_same_as.as_ref() != Some(&site);
        let include_ancestral = direct && !path::is_root_prim_path(&inherit_path);
        if kind == ArcKind::Specialize && (parent != 0 || st.frame.is_some()) {
            // usd-core 26.11 leaves an inert placeholder where a specializes arc is
            // authored (or implied) and composes the class from a copy under the root,
            // where specializes sort weakest: at once in a top-level build, once the
            // subgraph joins one otherwise (the implied specializes task). Only root
            // copies have children.
            let placeholder = self.add_arc(
                st,
                NewArc {
                    kind,
                    parent,
                    origin,
                    site,
                    map,
                    sibling,
                    namespace_depth: None,
                    opts: ArcOptions {
                        direct_contributes: false,
                        no_tasks: true,
                        ..Default::default()
                    },
                    source,
                },
            )?;
            if st.frame.is_some() {
                return Some(placeholder);
            }
            let copy = self.propagate_to_root(st, placeholder);
            if let Some(copy) = copy
                && st.graph.nodes[copy].origin != Some(placeholder)
            {
                // An existing copy: the placeholder's class hierarchy still needs
                // implying.
                let base = starting_node_for_implied_classes(&st.graph, placeholder);
                self.add_task(st, TaskKind::ImpliedClasses, base);
            }
            return copy;
        }
        let opts = ArcOptions {
            direct_contributes: direct,
            skip_duplicate_nodes: direct,
            include_ancestral,
            ..Default::default()
        };
        self.add_arc(
            st,
            NewArc {
                kind,
                parent,
                origin,
                site,
                map,
                sibling,
                namespace_depth: None,
                opts,
                source,
            },
        )
    }

    fn eval_implied_classes(&mut self, st: &mut Build, n: NodeId) {
        let Some(parent) = st.graph.nodes[n].parent else {
            return;
        };
        if is_propagated_specializes(&st.graph, n) || !has_class_based_child(&st.graph, n) {
            return;
        }
        let transfer = st.graph.nodes[n].map_to_parent.clone().with_root_identity();
        self.eval_implied_class_tree(st, parent, n, &transfer, true);
    }

    fn eval_implied_class_tree(
        &mut self,
        st: &mut Build,
        dest: NodeId,
        src: NodeId,
        transfer: &PathMap,
        src_is_start: bool,
    ) {
        let owner = root_copy(&st.graph, src).unwrap_or(src);
        // Finding root copies and existing implied arcs scans the root's and the
        // destination's children: a unit per child.
        let scanned = st.graph.nodes[0].children.len() + st.graph.nodes[dest].children.len();
        self.work = self.work.saturating_add(scanned as u64);
        for src_child in st.graph.nodes[owner].children.clone() {
            let g = &st.graph;
            if !g.nodes[src_child].arc.is_class_based() {
                continue;
            }
            if src_is_start
                && g.nodes[src].arc.is_class_based()
                && g.depth_below_introduction(src) == g.depth_below_introduction(src_child)
            {
                continue;
            }
            let dest_class = PathMap::implied_class(transfer, &g.nodes[src_child].map_to_parent);
            if dest_class.maps_only_root() {
                // The class lies outside the transfer's domain (a local class of an
                // asset not under the referenced prim): usd-core 26.11 finds "no
                // appropriate site" for it, where mapping back across `/ -> /` would
                // give the destination's own site (a cycle).
                continue;
            }
            let mut dest_child = g.nodes[dest].children.iter().copied().find(|&c| {
                g.nodes[c].origin == Some(src_child)
                    && g.nodes[c].map_to_parent == dest_class
                    && !is_propagated_specializes(g, c)
            });
            if dest_child.is_none()
                && let Some(inherit_path) =
                    implied_inherit_path(&g.nodes[dest].path, &g.nodes[src_child].path, transfer)
            {
                let (kind, sibling, source) = (
                    g.nodes[src_child].arc,
                    g.nodes[src_child].sibling_num,
                    g.nodes[src_child].source,
                );
                let ignore = g.site(src_child);
                dest_child = self.add_class_based_arc(
                    st,
                    kind,
                    dest,
                    src_child,
                    dest_class.clone(),
                    inherit_path,
                    sibling,
                    Some(ignore),
                    source,
                );
            }
            if let Some(dc) = dest_child
                && has_class_based_child(&st.graph, src_child)
            {
                // Children go to a specializes node's root copy.
                let dc = root_copy(&st.graph, dc).unwrap_or(dc);
                // The nested classes go across the same transfer (usd-core 26.11's
                // trace prints the arc's map at every level of the hierarchy).
                self.eval_implied_class_tree(st, dc, src_child, transfer, false);
            }
        }
    }

    /// Copies the specializes nodes of a grafted subtree to the root.
    fn eval_implied_specializes(&mut self, st: &mut Build, n: NodeId) {
        if st.graph.nodes[n].parent.is_none() {
            return;
        }
        self.find_specializes_to_propagate_to_root(st, n);
    }

    fn find_specializes_to_propagate_to_root(&mut self, st: &mut Build, n: NodeId) {
        if st.graph.nodes[n].arc == ArcKind::Specialize {
            self.propagate_to_root(st, n);
        }
        for child in st.graph.nodes[n].children.clone() {
            self.find_specializes_to_propagate_to_root(st, child);
        }
    }

    /// The root's copy of specializes node `src` (made unless there is one): it
    /// composes the class, with its ancestral opinions, where specializes sort weakest.
    fn propagate_to_root(&mut self, st: &mut Build, src: NodeId) -> Option<NodeId> {
        let site = st.graph.site(src);
        if let Some(existing) = st.graph.nodes[0]
            .children
            .iter()
            .copied()
            .find(|&c| st.graph.same_site(c, &site))
        {
            return Some(existing);
        }
        let node = &st.graph.nodes[src];
        let include_ancestral = !path::is_root_prim_path(&site.1);
        let arc = NewArc {
            kind: node.arc,
            parent: 0,
            origin: src,
            site,
            map: node.map_to_root.clone(),
            sibling: node.sibling_num,
            // Introduced by this prim, whatever depth the placeholder has.
            namespace_depth: None,
            opts: ArcOptions {
                skip_duplicate_nodes: true,
                include_ancestral,
                ..Default::default()
            },
            source: node.source,
        };
        let copy = self.add_arc(st, arc)?;
        st.graph.nodes[copy].due_to_ancestor = st.graph.nodes[src].due_to_ancestor;
        Some(copy)
    }

    // --------------------------------------------------------------- variants --

    fn eval_variant_sets(&mut self, st: &mut Build, n: NodeId) {
        if !st.graph.can_contribute(n) {
            return;
        }
        let site_path = st.graph.nodes[n].path.clone();
        self.queue_variant_sets_at(st, n, &site_path, TaskKind::VariantAuthored);
    }

    /// Queues the variant sets authored above node `n`'s site, up to the nearest
    /// enclosing variant selection (the sets above that one chose it already).
    fn eval_ancestral_variant_sets(&mut self, st: &mut Build, n: NodeId) {
        let mut p = st.graph.nodes[n].path.parent().cloned();
        while let Some(at) = p.filter(|at| !at.is_root()) {
            if st.graph.contributes_at(n, at.element_count()) {
                self.queue_variant_sets_at(st, n, &at, TaskKind::AncestralVariantAuthored);
                if at.is_variant_selection() {
                    break;
                }
            }
            p = at.parent().cloned();
        }
    }

    fn queue_variant_sets_at(
        &self,
        st: &mut Build,
        n: NodeId,
        site_path: &PrimPath,
        kind: TaskKind,
    ) {
        let stack = st.graph.nodes[n].stack;
        let names =
            self.compose_site_list(stack, site_path, "variantSetNames", strings_of, &|s, _| {
                s.clone()
            });
        for (i, name) in names.into_iter().enumerate() {
            let task = Task {
                kind,
                node: n,
                vset_path: site_path.to_string(),
                vset: name.value,
                vset_num: i as u32,
            };
            st.tasks.push(&st.graph, task);
        }
    }

    /// Picks a selection for a variant set authored at the node's site (or, for an
    /// ancestral task, above it) and adds the variant's node.
    fn eval_authored_variant(&mut self, st: &mut Build, task: &Task) {
        let n = task.node;
        if !st
            .graph
            .contributes_at(n, path::element_count(&task.vset_path))
        {
            return;
        }
        // The selection search walks the index. Every variant arc retries each set
        // without a selection, so an index can search itself 10^5 times.
        let visits = st.graph.nodes.len() as u64;
        self.work = (self.work).saturating_add(visits.div_ceil(SEARCH_VISITS_PER_UNIT));
        let ancestral = task.kind == TaskKind::AncestralVariantAuthored;
        let prim_path = path::strip_variants(&task.vset_path);
        let selection = self.compose_variant_selection(st, n, &prim_path, &task.vset);
        let Some((selection, authored_at)) = selection.filter(|(s, _)| !s.is_empty()) else {
            let kind = if ancestral {
                TaskKind::AncestralVariantNoneFound
            } else {
                TaskKind::VariantNoneFound
            };
            let retry = Task {
                kind,
                ..task.clone()
            };
            st.tasks.push(&st.graph, retry);
            return;
        };
        let stack = st.graph.nodes[n].stack;
        let selection_path = path::append_variant(&task.vset_path, &task.vset, &selection);
        let defined = self
            .specs_at_text(stack, &task.vset_path)
            .iter()
            .any(|(_, spec)| spec.variant_sets.iter().any(|s| s.name == task.vset));
        if defined
            && !self.has_prim_spec(stack, &PrimPath::from_text(&selection_path))
            && let Some(origin) = authored_at
        {
            self.report(
                CompositionErrorKind::InvalidVariantSelection {
                    set: task.vset.clone(),
                    selection: selection.clone(),
                },
                origin,
                &Self::error_prim(st),
            );
        }
        let (site_path, namespace_depth, opts) = if ancestral {
            // The variant's branch at this node's depth, with the opinions the variant
            // holds for the node's namespace ancestors.
            let Some(site_path) =
                path::replace_prefix(&st.graph.nodes[n].path, &task.vset_path, &selection_path)
            else {
                return;
            };
            let opts = ArcOptions {
                include_ancestral: true,
                skip_duplicate_nodes: below_class_arc_introduced_here(&st.graph, n),
                ..Default::default()
            };
            let depth = path::non_variant_count(&task.vset_path) as u32;
            (site_path, Some(depth), opts)
        } else {
            (selection_path, None, ArcOptions::default())
        };
        let added = self.add_arc(
            st,
            NewArc {
                kind: ArcKind::Variant,
                parent: n,
                origin: n,
                site: (stack, PrimPath::from_text(&site_path)),
                map: PathMap::identity(),
                sibling: task.vset_num,
                namespace_depth,
                opts,
                source: authored_at,
            },
        );
        if added.is_some() {
            Self::retry_variant_tasks(st);
        }
    }

    /// The selection for `vset` on the prim at `path_in_node` (a namespace path of node
    /// `n`): the one a variant node of the index already made, else the strongest
    /// authored one, searching from the node nearest the root that the path maps to.
    /// Variants are only chosen by top-level builds, so the index is all there is.
    fn compose_variant_selection(
        &self,
        st: &mut Build,
        n: NodeId,
        path_in_node: &str,
        vset: &str,
    ) -> Option<(String, Option<ArcOrigin>)> {
        for i in st.variant_intros.len()..st.graph.nodes.len() {
            let intro =
                (st.graph.nodes[i].arc == ArcKind::Variant).then(|| VariantIntro::of(&st.graph, i));
            st.variant_intros.push(intro);
        }
        let g = &st.graph;
        let key = translate_toward_root(g, n, path_in_node);
        let paths = st.selection_paths.entry(key.clone()).or_default();
        for i in paths.len()..g.nodes.len() {
            let mapped = if i == key.0 {
                Some(key.1.clone())
            } else {
                match g.nodes[i].parent {
                    Some(p) if p < i => paths[p].as_ref().and_then(|(parent_path, _)| {
                        g.nodes[i].map_to_parent.map_inverse(parent_path)
                    }),
                    _ => None,
                }
            };
            paths.push(mapped.map(|p| {
                let elements = path::element_count(&p);
                (p, elements)
            }));
        }
        let search = SelectionSearch {
            g,
            paths: &st.selection_paths[&key],
            intros: &st.variant_intros,
            vset,
        };
        if let Some(found) = search.prior_variant_selection(key.0) {
            return Some((found, None));
        }
        self.authored_selection_below(&search, key.0)
    }

    /// The strongest authored selection for `vset` in the subtree of `n`, with where it
    /// was authored; a node restricted at or above the prim's depth is skipped (its
    /// subtree is not). `paths` holds the prim's path in each node's namespace.
    fn authored_selection_below(
        &self,
        search: &SelectionSearch,
        n: NodeId,
    ) -> Option<(String, Option<ArcOrigin>)> {
        let g = search.g;
        let (path_in_node, elements) = search.paths[n].as_ref()?;
        let path_in_node = path_in_node.as_str();
        let node = &g.nodes[n];
        // A node without specs at its own site has none to look at there.
        let specless = !node.has_specs && node.path == path_in_node;
        if !specless && g.contributes_at(n, *elements) {
            // A variant node's opinions live under its selection.
            let variant_site;
            let site_path = match &search.intros[n] {
                Some(intro) => {
                    variant_site = path::replace_prefix(path_in_node, &intro.stripped, &intro.path);
                    variant_site.as_deref().unwrap_or(path_in_node)
                }
                None => path_in_node,
            };
            if let Some(found) = self.authored_selection_at(node.stack, site_path, search.vset) {
                return Some(found);
            }
        }
        node.children
            .iter()
            .find_map(|&c| self.authored_selection_below(search, c))
    }

    /// Whether a spec at `site_path` authors a selection for `vset` in a layer of
    /// `stack` (true for a path not spelled as composed paths are, `/A{v=x}B`).
    fn may_author_selection(&self, stack: StackId, site_path: &str, vset: &str) -> bool {
        if site_path.contains("}/") {
            return true;
        }
        let paths = self.selection_paths.get_or_init(|| {
            let mut paths = SelectionPaths::default();
            let layers = (self.layers.layers.iter())
                .zip(0..)
                .map(|(l, id)| (LayerId(id), l));
            let mut open: Vec<(String, LayerId, &'a PrimSpec)> = layers
                .flat_map(|(id, layer)| layer.layer.root_prims.iter().map(move |p| (id, p)))
                .map(|(id, prim)| (path::append_child("/", &prim.name), id, prim))
                .collect();
            while let Some((at, layer, prim)) = open.pop() {
                for set in &prim.variant_sets {
                    for variant in &set.variants {
                        open.push((
                            path::append_variant(&at, &set.name, &variant.name),
                            layer,
                            &variant.prim,
                        ));
                    }
                }
                open.extend(
                    (prim.children.iter())
                        .map(|child| (path::append_child(&at, &child.name), layer, child)),
                );
                // Only a map of selections selects (see `authored_selection_at`).
                if let Some(FieldValue::Map(selections)) =
                    prim.fields.get("variantSelection").map(|f| &f.value)
                {
                    let sets = paths.entry(at).or_default();
                    sets.extend(selections.iter().map(|(set, _)| (layer, set.clone())));
                }
            }
            paths
        });
        let Some(selections) = paths.get(site_path) else {
            return false;
        };
        let in_stack =
            |layer: LayerId| self.stacks[stack].layers.iter().any(|sl| sl.layer == layer);
        (selections.iter()).any(|(layer, set)| set == vset && in_stack(*layer))
    }

    /// The strongest selection for `vset` the specs of a site author.
    fn authored_selection_at(
        &self,
        stack: StackId,
        site_path: &str,
        vset: &str,
    ) -> Option<(String, Option<ArcOrigin>)> {
        if !self.may_author_selection(stack, site_path, vset) {
            return None;
        }
        let specs = self.specs_at_text(stack, site_path);
        specs.iter().find_map(|(sl, spec)| {
            let field = spec.fields.get("variantSelection")?;
            let FieldValue::Map(selections) = &field.value else {
                return None;
            };
            let (_, selection) = selections.iter().find(|(s, _)| s == vset)?;
            let origin = ArcOrigin {
                layer: sl.layer,
                span: field.span,
            };
            Some((selection.clone(), Some(origin)))
        })
    }

    fn eval_unresolved_prim_path(&mut self, st: &Build, n: NodeId) {
        let g = &st.graph;
        let at_intro = g.depth_below_introduction(n) == 0;
        let mut stack = vec![n];
        let mut found = false;
        while let Some(i) = stack.pop() {
            let has = if at_intro {
                g.nodes[i].has_specs
            } else {
                let at_intro = PrimPath::from_text(&g.path_at_introduction(i));
                self.has_prim_spec(g.nodes[i].stack, &at_intro)
            };
            if has {
                found = true;
                break;
            }
            stack.extend(g.nodes[i].children.iter().copied());
        }
        if found {
            return;
        }
        let Some(source) = g.nodes[n].source else {
            return;
        };
        let root_layer = self.stacks[g.nodes[n].stack].root;
        let asset_path = self.layers.get(root_layer).path.display().to_string();
        self.report(
            CompositionErrorKind::UnresolvedPrim {
                target: g.path_at_introduction(n),
                arc: g.nodes[n].arc,
                asset_path,
            },
            source,
            &Self::error_prim(st),
        );
    }

    // ----------------------------------------------------- instancing, names --

    /// `Pcp_PrimIndexIsInstanceable`: instanceable nodes exist and the composed
    /// `instanceable` metadata is true.
    fn is_instanceable(&self, g: &PrimIndex, nested: bool) -> bool {
        fn any_instanceable(g: &PrimIndex, n: NodeId, nested: bool) -> bool {
            if g.nodes[n].culled {
                return false;
            }
            g.node_is_instanceable_in(n, nested)
                || g.nodes[n]
                    .children
                    .iter()
                    .any(|&c| any_instanceable(g, c, nested))
        }
        if !g.nodes[0]
            .children
            .iter()
            .any(|&c| any_instanceable(g, c, nested))
        {
            return false;
        }
        for n in g.strength_order() {
            if !g.can_contribute(n) {
                continue;
            }
            for (_, spec) in self.specs_at(g.nodes[n].stack, &g.nodes[n].path) {
                if let Some(v) = spec.fields.value("instanceable") {
                    return v.as_bool().unwrap_or(false);
                }
            }
        }
        false
    }

    /// The instance key of an instanceable index: its instanceable nodes in strength
    /// order, each one's subtree left out (all of them when the prim's build met a
    /// payload, whose inclusion could differ), and the variant selections its contributing nodes
    /// author, strongest first.
    pub fn instance_key(&self, g: &PrimIndex) -> InstanceKey {
        fn collect(
            ix: &Indexer,
            g: &PrimIndex,
            n: NodeId,
            every: bool,
            out: &mut Vec<InstanceArc>,
        ) {
            let node = &g.nodes[n];
            if node.culled {
                return;
            }
            if g.node_is_instanceable(n) {
                out.push(InstanceArc {
                    arc: node.arc,
                    stack: (ix.stacks[node.stack].root, node.stack == ix.root_stack),
                    path: node.path.to_string(),
                    offset: (
                        node.map_to_root.offset.offset.to_bits(),
                        node.map_to_root.offset.scale.to_bits(),
                    ),
                });
                if !every {
                    return;
                }
            }
            for &c in &node.children {
                collect(ix, g, c, every, out);
            }
        }
        let mut arcs = Vec::new();
        for &c in &g.nodes[0].children {
            collect(self, g, c, g.has_payloads, &mut arcs);
        }
        let mut selections: Vec<(String, String)> = Vec::new();
        for n in g.strength_order() {
            if !g.can_contribute(n) {
                continue;
            }
            for (_, spec) in self.specs_at(g.nodes[n].stack, &g.nodes[n].path) {
                let Some(FieldValue::Map(authored)) =
                    spec.fields.get("variantSelection").map(|f| &f.value)
                else {
                    continue;
                };
                for (set, selection) in authored {
                    if !selections.iter().any(|(s, _)| s == set) {
                        selections.push((set.clone(), selection.clone()));
                    }
                }
            }
        }
        selections.sort();
        InstanceKey { arcs, selections }
    }

    /// The composed child names of a prim (`PcpPrimIndex::ComputePrimChildNames`).
    pub fn child_names(&self, g: &PrimIndex) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        let mut seen: HashSet<String> = HashSet::new();
        if g.instanceable {
            for &c in g.nodes[0].children.iter().rev() {
                self.child_names_below(
                    g,
                    c,
                    &mut names,
                    &mut seen,
                    PrimIndex::node_is_instanceable,
                );
            }
        } else {
            self.child_names_below(g, 0, &mut names, &mut seen, PrimIndex::can_contribute);
        }
        names
    }

    /// Child names of the sites below `n` (weakest first) that `contributes` admits.
    fn child_names_below(
        &self,
        g: &PrimIndex,
        n: NodeId,
        names: &mut Vec<String>,
        seen: &mut HashSet<String>,
        contributes: fn(&PrimIndex, NodeId) -> bool,
    ) {
        if g.nodes[n].culled {
            return;
        }
        for &c in g.nodes[n].children.iter().rev() {
            self.child_names_below(g, c, names, seen, contributes);
        }
        if contributes(g, n) {
            self.site_child_names(g.nodes[n].stack, &g.nodes[n].path, names, seen);
        }
    }

    /// [`Self::child_names`] of a plain index.
    pub fn plain_child_names(&self, plain: &PlainIndex<'a>) -> Vec<String> {
        let mut names = Vec::new();
        let mut seen = HashSet::new();
        if plain.node.inert || plain.node.culled {
            return names;
        }
        if plain.pseudo_root {
            self.site_child_names(plain.node.stack, &plain.node.path, &mut names, &mut seen);
        } else if let [(_, spec)] = plain.specs[..] {
            // One spec names each child once (the reader rejects a duplicate prim): no
            // set is needed to keep the names unique.
            names = spec.children.iter().map(|c| c.name.clone()).collect();
            if let Some(order) = spec.name_children_order() {
                names = reorder(names, order, &|s: &String| s.clone());
            }
        } else {
            let sites = plain.specs.iter().rev();
            let sites = sites.map(|(_, spec)| (&spec.children[..], spec.name_children_order()));
            collect_child_names(sites, &mut names, &mut seen);
        }
        names
    }

    fn site_child_names(
        &self,
        stack: StackId,
        p: &PrimPath,
        names: &mut Vec<String>,
        seen: &mut HashSet<String>,
    ) {
        if p.is_root() {
            let sites = self.stacks[stack].layers.iter().rev().map(|sl| {
                let layer = self.layer(sl.layer);
                (&layer.root_prims[..], layer.root_prim_order.as_deref())
            });
            collect_child_names(sites, names, seen);
        } else {
            let specs = self.specs_at(stack, p);
            let sites = specs.iter().rev();
            let sites = sites.map(|(_, spec)| (&spec.children[..], spec.name_children_order()));
            collect_child_names(sites, names, seen);
        }
    }
}

/// Child names of sites' specs, weakest first, each site's order applied after its names.
fn collect_child_names<'s>(
    sites: impl Iterator<Item = (&'s [PrimSpec], Option<&'s [String]>)>,
    names: &mut Vec<String>,
    seen: &mut HashSet<String>,
) {
    for (children, order) in sites {
        for child in children {
            if seen.insert(child.name.clone()) {
                names.push(child.name.clone());
            }
        }
        if let Some(order) = order {
            let reordered = reorder(std::mem::take(names), order, &|s: &String| s.clone());
            *names = reordered;
        }
    }
}

/// The arc fields a site's specs author, as a mask (1 inherits, 2 variant sets,
/// 4 references, 8 payload, 16 specializes).
fn arcs_of(specs: &[(StackLayer, &PrimSpec)]) -> u8 {
    let mut mask = 0;
    for (_, spec) in specs {
        for (bit, field) in [
            (1, "inheritPaths"),
            (2, "variantSetNames"),
            (4, "references"),
            (8, "payload"),
            (16, "specializes"),
        ] {
            if spec.fields.get(field).is_some() {
                mask |= bit;
            }
        }
    }
    mask
}

/// Flags of one `build` call.
#[derive(Clone, Copy, Debug)]
struct BuildFlags {
    eval_implied_specializes: bool,
    eval_variants: bool,
    root_contributes: bool,
}

/// The set and selection of a `{set=sel}` path element.
fn variant_element(element: &str) -> (&str, &str) {
    let inner = element.trim_start_matches('{').trim_end_matches('}');
    inner.split_once('=').unwrap_or((inner, ""))
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c == '_' || unicode_ident::is_xid_start(c))
        && chars.all(|c| c == '_' || unicode_ident::is_xid_continue(c))
}

fn is_propagated_specializes(g: &PrimIndex, n: NodeId) -> bool {
    let node = &g.nodes[n];
    node.arc == ArcKind::Specialize && node.parent == Some(0) && node.shares_origin_site
}

/// The root's copy of specializes placeholder `n`, which holds its children.
fn root_copy(g: &PrimIndex, n: NodeId) -> Option<NodeId> {
    if g.nodes[n].arc != ArcKind::Specialize {
        return None;
    }
    g.nodes[0]
        .children
        .iter()
        .rev()
        .copied()
        .take_while(|&c| g.nodes[c].arc == ArcKind::Specialize)
        .find(|&c| g.nodes[c].origin == Some(n) && is_propagated_specializes(g, c))
}

/// Whether `n` (or its root copy, for a specializes placeholder) has class arcs below.
fn has_class_based_child(g: &PrimIndex, n: NodeId) -> bool {
    g.has_child_of_kind(root_copy(g, n).unwrap_or(n), ArcKind::is_class_based)
}

fn subtree_has_specializes(g: &PrimIndex, n: NodeId) -> bool {
    g.nodes[n].arc == ArcKind::Specialize
        || g.nodes[n]
            .children
            .iter()
            .any(|&c| subtree_has_specializes(g, c))
}

/// Where implied class processing must start for class node `n`, so that a whole class
/// hierarchy (including ancestral ones) propagates as a unit.
fn starting_node_for_implied_classes(g: &PrimIndex, n: NodeId) -> NodeId {
    let mut start = n;
    while g.nodes[start].arc.is_class_based() {
        let (instance, class) = g.class_hierarchy_start(start);
        if instance == start {
            break;
        }
        start = instance;
        if g.nodes[instance].arc.is_class_based() {
            let ancestral = g.path_at_introduction(instance);
            if path::has_prefix(&g.nodes[class].path, &ancestral) {
                break;
            }
        }
    }
    start
}

/// The site an implied class takes: the source class's path carried across the
/// transfer function, inside the destination's variant selection when it has one
/// (usd-core 26.11's `_DetermineInheritPath`). A class the transfer cannot carry (its
/// image would collide with a mapped path) has no site there.
fn implied_inherit_path(dest_path: &str, class_path: &str, transfer: &PathMap) -> Option<String> {
    let mapped = transfer.map(&path::strip_variants(class_path))?;
    if !path::contains_variant(dest_path) {
        return Some(mapped);
    }
    let mut variant_path = dest_path.to_string();
    while !variant_path.is_empty() && !path::is_variant_selection_path(&variant_path) {
        variant_path = path::parent(&variant_path);
    }
    Some(
        path::replace_prefix(&mapped, &path::strip_variants(&variant_path), &variant_path)
            .unwrap_or(mapped),
    )
}

/// The node nearest the root that `path_in_node` (a path of node `n`) maps to, and the
/// path there (`Pcp_TranslatePathFromNodeToRootOrClosestNode`).
fn translate_toward_root(g: &PrimIndex, n: NodeId, path_in_node: &str) -> (NodeId, String) {
    if n == 0 {
        return (0, path_in_node.to_string());
    }
    if let Some(p) = g.nodes[n].map_to_root.map(path_in_node) {
        return (0, p);
    }
    let (mut at, mut p) = (n, path_in_node.to_string());
    while let Some(parent) = g.nodes[at].parent {
        let Some(mapped) = g.nodes[at].map_to_parent.map(&p) else {
            break;
        };
        (at, p) = (parent, mapped);
    }
    (at, p)
}

/// A prim's path in the namespace of each node (by node id) a selection search visits,
/// with its element count; None where it does not map.
type SearchPaths = Vec<Option<(String, usize)>>;

/// [`Indexer::selection_paths`]: per path, the (layer, set) of each selection authored.
type SelectionPaths = HashMap<String, Vec<(LayerId, String)>, BuildHasherDefault<NameHasher>>;

/// What a selection search asks of a variant node: its path at its introduction
/// (`/A{v=x}`), that path without selections, and the selection it made, for which prim.
struct VariantIntro {
    path: String,
    stripped: String,
    /// (set, selection, the prim's path), when the path ends in a selection.
    selection: Option<(String, String, String)>,
}

impl VariantIntro {
    fn of(g: &PrimIndex, n: NodeId) -> VariantIntro {
        let path = g.path_at_introduction(n);
        let selection = path::variant_selection(&path).map(|(set, selection)| {
            (
                set.to_string(),
                selection.to_string(),
                path::prim_path(&path),
            )
        });
        VariantIntro {
            stripped: path::strip_variants(&path),
            selection,
            path,
        }
    }
}

/// One variant selection search: for `vset`, on the prim whose path in each node's
/// namespace `paths` holds.
struct SelectionSearch<'s> {
    g: &'s PrimIndex,
    /// [`Build::selection_paths`].
    paths: &'s SearchPaths,
    /// [`Build::variant_intros`].
    intros: &'s [Option<VariantIntro>],
    vset: &'s str,
}

impl SelectionSearch<'_> {
    /// A selection already made by a variant node in the subtree of `n` (strength
    /// order).
    fn prior_variant_selection(&self, n: NodeId) -> Option<String> {
        let (path_in_node, _) = self.paths[n].as_ref()?;
        if let Some(VariantIntro {
            selection: Some((set, selection, prim)),
            ..
        }) = &self.intros[n]
            && set == self.vset
            && prim == path_in_node
        {
            return Some(selection.clone());
        }
        self.g.nodes[n]
            .children
            .iter()
            .find_map(|&c| self.prior_variant_selection(c))
    }
}

/// Whether `n` or a node above it is a contributing class arc introduced at its own
/// depth: variant arcs added there skip duplicate sites, as that class arc did.
fn below_class_arc_introduced_here(g: &PrimIndex, n: NodeId) -> bool {
    let mut at = n;
    while let Some(parent) = g.nodes[at].parent {
        if g.nodes[at].arc.is_class_based()
            && g.depth_below_introduction(at) == 0
            && !g.is_inert(at)
        {
            return true;
        }
        at = parent;
    }
    false
}

/// Under an instance, only nodes that can carry shared (instanceable) opinions stay.
fn disable_non_instanceable(g: &mut PrimIndex, n: NodeId, is_root: bool, nested: bool) {
    if !is_root {
        if g.nodes[n].culled {
            return;
        }
        if g.node_is_instanceable_in(n, nested) {
            return;
        }
    }
    g.set_inert(n, true);
    for c in g.nodes[n].children.clone() {
        disable_non_instanceable(g, c, false, nested);
    }
}

/// The namespace depth of the deepest prim among `prims` and their descendants, variants'
/// prims included (`/A{v=x}B` is `/A/B`), and the sum of every such prim's depth: the
/// work of indexing each prim once, in [`STAGE_WORK_BUDGET`]'s units. A loop, not a
/// recursion: layers nest deeper than a thread's stack could recurse.
fn authored_namespace(prims: &[crate::usda::model::PrimSpec]) -> (usize, u64) {
    let (mut deepest, mut work) = (0, 0u64);
    let mut open: Vec<(&[crate::usda::model::PrimSpec], usize)> = vec![(prims, 1)];
    while let Some((prims, depth)) = open.pop() {
        for prim in prims {
            deepest = deepest.max(depth);
            work = work.saturating_add(depth as u64);
            open.push((&prim.children, depth + 1));
            let variants = prim.variant_sets.iter().flat_map(|set| &set.variants);
            open.extend(variants.map(|variant| (&variant.prim.children[..], depth + 1)));
        }
    }
    (deepest, work)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An empty directory of its own for a test's layers.
    fn fresh_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("luxlint-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("mkdir");
        dir
    }

    /// The sites ruled out before a selection search looks at their specs are those no
    /// spec authoring a selection for the set has: prims, variant specs, prims inside
    /// variants and nested variants, in any layer of the set.
    #[test]
    fn selection_searches_rule_out_only_sites_without_selections() {
        let dir = fresh_dir("selections");
        let selection = "(\n    variants = {\n        string v = \"x\"\n    }\n)";
        let root = format!(
            "#usda 1.0\n(\n    subLayers = [@sub.usda@]\n)\ndef \"Q\" (references = @asset.usda@</R>)\n{{\n}}\ndef \"A\" {selection}\n{{\n    \
             def \"B\" {{}}\n    variantSet \"v\" = {{\n        \"x\" {selection} {{\n            \
             def \"C\" {selection} {{}}\n            def \"D\" {{}}\n        }}\n    }}\n}}\n"
        );
        let sub = format!(
            "#usda 1.0\nover \"E\" (\n    variantSets = \"v\"\n)\n{{\n    variantSet \"v\" = {{\n        \
             \"x\" (\n            variantSets = \"w\"\n        )\n        {{\n            \
             variantSet \"w\" = {{\n                \"y\" {selection} {{}}\n            }}\n        }}\n    }}\n}}\n"
        );
        std::fs::write(dir.join("root.usda"), root).expect("write");
        std::fs::write(dir.join("sub.usda"), sub).expect("write");
        // A referenced layer is in another stack: its selections are not the root stack's.
        let asset = format!("#usda 1.0\ndef \"R\" {selection}\n{{\n}}\n");
        std::fs::write(dir.join("asset.usda"), asset).expect("write");
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&dir.join("root.usda")).expect("loads");
        let indexer = Indexer::new(&layers, root);
        let root_stack = indexer.root_stack;
        for authored in ["/A", "/A{v=x}", "/A{v=x}C", "/E{v=x}{w=y}"] {
            assert!(
                indexer.may_author_selection(root_stack, authored, "v"),
                "{authored}"
            );
            assert!(
                !indexer.may_author_selection(root_stack, authored, "w"),
                "{authored}"
            );
        }
        assert!(indexer.may_author_selection(root_stack, "/A{v=x}/C", "v"));
        for plain in [
            "/A/B", "/A{v=x}D", "/B", "/E", "/E{v=x}", "/A/C", "/A{v=y}", "/R",
        ] {
            assert!(
                !indexer.may_author_selection(root_stack, plain, "v"),
                "{plain}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Specs found from the cached parent site are the specs a fresh walk from every
    /// layer's root finds, in any order of asking: children, grandchildren, siblings after
    /// a deeper subtree, variant sites, missing names and sites of one layer only.
    #[test]
    fn cached_sites_give_the_specs_a_fresh_lookup_gives() {
        let dir = fresh_dir("sites");
        let root = "#usda 1.0\n(\n    subLayers = [@sub.usda@]\n)\ndef \"A\" (\n    variantSets = \"v\"\n)\n{\n    def \"B\"\n    {\n        def \"D\" {}\n    }\n    def \"C\" {}\n    variantSet \"v\" = {\n        \"x\" {\n            def \"B\" {}\n        }\n    }\n}\n";
        let sub = "#usda 1.0\nover \"A\"\n{\n    over \"C\" {}\n    over \"E\"\n    {\n        def \"F\" {}\n    }\n}\n";
        std::fs::write(dir.join("root.usda"), root).expect("write");
        std::fs::write(dir.join("sub.usda"), sub).expect("write");
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&dir.join("root.usda")).expect("loads");
        let indexer = Indexer::new(&layers, root);
        let stack = indexer.root_stack;
        let shape = |specs: Vec<(StackLayer, &PrimSpec)>| -> Vec<(StackLayer, String, usize)> {
            specs
                .into_iter()
                .map(|(layer, spec)| (layer, spec.name.clone(), spec.span.start as usize))
                .collect()
        };
        let asked = [
            "/A",
            "/A/B",
            "/A/B/D",
            "/A/C",
            "/A/E",
            "/A/E/F",
            "/A/G",
            "/A/B",
            "/A{v=x}",
            "/A{v=x}B",
            "/A{v=x}/B",
            "/A/E/F/H",
            "/A/C",
            "/Z",
            "/Z/B",
            "/A/B/D",
        ];
        for (at, path) in asked.iter().enumerate() {
            let fresh = Indexer::new(&layers, root);
            assert_eq!(
                shape(indexer.specs_at_text(stack, path)),
                shape(fresh.specs_at_text(stack, path)),
                "{path}, asked after {:?}",
                &asked[..at]
            );
        }
        // The sequence reaches sites in both layers and in one.
        assert_eq!(indexer.specs_at_text(stack, "/A/C").len(), 2);
        assert_eq!(indexer.specs_at_text(stack, "/A/E/F").len(), 1);
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    /// `/World/M` references `a1.usda`'s `/_acls`, which specializes `/_cls`, and so does
    /// its `L` (a RectLight): `/World/M` and `/World/M/L` specialize the root layer's
    /// `/_cls`, whose class `_lcls` references `/Set/L`, which inherits `/_cls/L`. That
    /// inherit is implied up to `/World/M/_lcls` as `/World/M/L` and on to
    /// `/World/M/_lcls/_lcls` as `/World/M/_lcls/L`, carrying `L`'s specializes of
    /// `/_cls/L` along. usd-core 26.11 builds each implied class's map with
    /// `PcpMapFunction::ImpliedClass`, so the class stays `/_cls/L`; the composed map
    /// (`/_cls -> /World/M` kept) made it `/World/M/L`, a RectLight, a cycle and a chain
    /// of ever deeper `_lcls` prims.
    #[test]
    fn implied_class_maps_are_built_as_usd_core_builds_them() {
        let dir = fresh_dir("implied");
        let root = "#usda 1.0\ndef \"World\"\n{\n    def \"M\" (\n        references = @./a1.usda@</_acls>\n    )\n    {\n    }\n}\n\ndef \"Set\" (\n    inherits = </_cls>\n)\n{\n}\n\nclass \"_cls\"\n{\n    class \"_lcls\" (\n        references = </Set/L>\n    )\n    {\n    }\n}\n";
        let a1 = "#usda 1.0\nclass \"_acls\" (\n    specializes = </_cls>\n)\n{\n    def RectLight \"L\" (\n        specializes = </_cls>\n    )\n    {\n    }\n}\n";
        std::fs::write(dir.join("root.usda"), root).expect("write");
        std::fs::write(dir.join("a1.usda"), a1).expect("write");
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&dir.join("root.usda")).expect("loads");
        let stage = crate::compose::Stage::compose(&layers, root);
        let prims: Vec<String> = stage
            .prims
            .iter()
            .map(|p| format!("{} {}", p.path, p.type_name))
            .collect();
        assert_eq!(
            prims,
            [
                "/World ",
                "/World/M ",
                "/World/M/_lcls RectLight",
                "/World/M/_lcls/_lcls ",
                "/World/M/L RectLight",
                "/World/M/L/_lcls ",
                "/Set ",
                "/Set/_lcls ",
                "/_cls ",
                "/_cls/_lcls ",
            ]
        );
        let cycles = stage
            .errors
            .iter()
            .filter(|e| matches!(e.kind, CompositionErrorKind::Cycle { .. }))
            .count();
        assert_eq!(cycles, 0);
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    /// `/X/I` and `/Y/I` are instances of one prototype; usd-core 26.11 composes it from
    /// `/Y/I` (root prims last first) and never indexes `/X/I/B`, whose payload to `/X`
    /// is a cycle only there (its own ancestor). usd-core reports cycles at `/Proto/B/I`
    /// and `/Y/I/B/I` only; the cycle met at `/X/I/B` was filed at `/Y/I/B`.
    #[test]
    fn a_cycle_only_a_copied_instance_meets_is_not_reported() {
        let dir = fresh_dir("copied");
        let instance = "    def \"I\" (\n        instanceable = true\n        references = </Proto>\n    )\n    {\n    }\n";
        let root = format!(
            "#usda 1.0\ndef \"Proto\"\n{{\n    def \"B\" (\n        payload = </X>\n    )\n    {{\n    }}\n}}\n\ndef \"X\"\n{{\n{instance}}}\n\ndef \"Y\"\n{{\n{instance}}}\n"
        );
        std::fs::write(dir.join("root.usda"), root).expect("write");
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&dir.join("root.usda")).expect("loads");
        let stage = crate::compose::Stage::compose(&layers, root);
        let cycles: Vec<&str> = stage
            .errors
            .iter()
            .filter(|e| matches!(e.kind, CompositionErrorKind::Cycle { .. }))
            .map(|e| e.prim.as_str())
            .collect();
        assert_eq!(cycles, ["/Proto/B/I"]);
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    /// The shortcut for prims without arcs gives the index the full build gives, and
    /// declines every prim where an arc could add a node: an arc authored in a weaker
    /// layer, on the prim itself, or on an ancestor (a reference, an inherit, a variant).
    #[test]
    fn prims_without_arcs_index_as_the_full_build_does() {
        let dir = fresh_dir("index");
        let files = [
            (
                "root.usda",
                r#"#usda 1.0
(
    subLayers = [@sub.usda@]
)
def Xform "World"
{
    def "Plain"
    {
        def "Leaf"
        {
        }
        def "Quiet"
        {
        }
    }
    def "Ref" (
        references = @asset.usda@</Asset>
    )
    {
        def "Own"
        {
        }
    }
    def "Inh" (
        inherits = </_cls>
    )
    {
        def "Kid"
        {
        }
    }
    def "Var" (
        variants = {
            string v = "a"
        }
        prepend variantSets = "v"
    )
    {
        variantSet "v" = {
            "a" {
                def "FromVariant"
                {
                }
            }
        }
    }
}
class "_cls"
{
    def "Kid"
    {
    }
}
"#,
            ),
            (
                "sub.usda",
                r#"#usda 1.0
over "World"
{
    over "Plain"
    {
        over "Leaf" (
            references = @asset.usda@</Asset>
        )
        {
        }
        def "OnlyHere"
        {
        }
    }
}
"#,
            ),
            (
                "asset.usda",
                r#"#usda 1.0
def "Asset"
{
    def "Child"
    {
    }
}
"#,
            ),
        ];
        for (name, text) in files {
            std::fs::write(dir.join(name), text).expect("write a layer");
        }
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&dir.join("root.usda")).expect("loads");
        let mut indexer = Indexer::new(&layers, root);
        let mut taken = Vec::new();
        let mut declined = Vec::new();
        let mut pending = vec![(PrimPath::root(), indexer.pseudo_root_index())];
        while let Some((path, index)) = pending.pop() {
            let plain = indexer.plain(&index);
            for (at, name) in indexer.child_names(&index).iter().enumerate() {
                let child = path.child(name);
                let text = child.text();
                let full = indexer.build_prim_index(&child, &index);
                match plain
                    .as_ref()
                    .and_then(|p| indexer.plain_child(p, &child, at))
                {
                    Some(short) => {
                        let short_index = short.index();
                        assert_eq!(format!("{short_index:?}"), format!("{full:?}"), "{text}");
                        let names = indexer.plain_child_names(&short);
                        assert_eq!(names, indexer.child_names(&full), "{text}");
                        taken.push(text);
                    }
                    None => declined.push(text),
                }
                pending.push((child, full));
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
        taken.sort();
        declined.sort();
        assert_eq!(
            taken,
            [
                "/World",
                "/World/Plain",
                "/World/Plain/OnlyHere",
                "/World/Plain/Quiet",
                "/_cls",
                "/_cls/Kid",
            ]
        );
        assert_eq!(
            declined,
            [
                "/World/Inh",
                "/World/Inh/Kid",
                "/World/Plain/Leaf",
                "/World/Plain/Leaf/Child",
                "/World/Ref",
                "/World/Ref/Child",
                "/World/Ref/Own",
                "/World/Var",
                "/World/Var/FromVariant",
            ]
        );
    }

    /// Which of `a` and `b` a strength-order walk from `from` reaches first.
    fn walk_reaches_first(g: &PrimIndex, from: NodeId, a: NodeId, b: NodeId) -> Ordering {
        if from == a {
            return Ordering::Less;
        }
        if from == b {
            return Ordering::Greater;
        }
        for &c in &g.nodes[from].children {
            let r = walk_reaches_first(g, c, a, b);
            if r != Ordering::Equal {
                return r;
            }
        }
        Ordering::Equal
    }

    /// The strength order found from the nodes' chains to their common ancestor is the
    /// order of the walk from the root, for every pair of nodes of every prim index of
    /// the corpus (classes, specializes, references, variants, instances).
    /// Calls `visit` with every prim index of every corpus layer (its file and prim path),
    /// each built in full from its parent's.
    fn for_each_corpus_index(mut visit: impl FnMut(&std::path::Path, &str, &PrimIndex)) {
        let corpus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
        for file in &crate::check::discover(&[corpus]) {
            let mut layers = LayerSet::default();
            let Ok(root) = layers.load_closure(file) else {
                continue;
            };
            let mut indexer = Indexer::new(&layers, root);
            let mut pending = vec![("/".to_string(), indexer.pseudo_root_index())];
            while let Some((path, index)) = pending.pop() {
                for name in indexer.child_names(&index) {
                    let child = path::append_child(&path, &name);
                    let full = indexer.build_prim_index(&PrimPath::from_text(&child), &index);
                    visit(file, &child, &full);
                    pending.push((child, full));
                }
            }
        }
    }

    #[test]
    fn chains_order_nodes_as_the_walk_from_the_root_does() {
        let mut pairs = 0;
        for_each_corpus_index(|file, child, full| {
            let count = full.nodes.len();
            for a in 0..count {
                for b in 0..count {
                    let walk = walk_reaches_first(full, 0, a, b);
                    assert_eq!(
                        full.origin_is_stronger(a, b),
                        walk,
                        "{} {child}: nodes {a}, {b}",
                        file.display()
                    );
                    pairs += usize::from(a != b);
                }
            }
        });
        assert!(pairs > 1000, "only {pairs} node pairs compared");
    }

    /// Every node's cached origin chain (end, length, shared site) and nesting depth is
    /// what walking its origins and placeholder parents gives, and the nesting question
    /// answers as the walk to the root does, for every prim index of the corpus.
    #[test]
    fn cached_origin_facts_are_the_walks() {
        let (mut chains, mut copies) = (0, 0);
        for_each_corpus_index(|file, child, g| {
            let placeholder_parents = |n: NodeId| {
                std::iter::successors(Some(n), |&x| g.parent_through_placeholder(x))
                    .collect::<Vec<_>>()
            };
            for n in 0..g.nodes.len() {
                let (mut end, mut count) = (n, 0);
                while let Some(o) = g.nodes[end].origin {
                    if Some(o) == g.nodes[end].parent {
                        break;
                    }
                    (end, count) = (o, count + 1);
                }
                let shares = g.nodes[n].origin.is_some_and(|o| g.same_site_as(o, n));
                let at = format!("{} {child}: node {n}", file.display());
                assert_eq!(g.origin_root_with_count(n), (end, count), "{at}");
                assert_eq!(g.nodes[n].shares_origin_site, shares, "{at}");
                let up = placeholder_parents(n);
                assert_eq!(g.nodes[n].nesting_depth as usize + 1, up.len(), "{at}");
                for m in 0..g.nodes.len() {
                    assert_eq!(g.is_nested_under(n, m), up.contains(&m), "{at}, {m}");
                }
                chains += usize::from(count > 0);
                copies += usize::from(is_propagated_specializes(g, n));
            }
        });
        assert!(
            chains > 100 && copies > 10,
            "{chains} chains, {copies} root copies"
        );
    }
}
