//! Composition: the scene renderers see, as usd-core composes it (`Usd.Stage.Open` with
//! every payload loaded). Rules judge this composed stage, never a single layer.
//!
//! Opening is two-phase: [`LayerSet::load_closure`] reads every layer the root can reach,
//! then [`Stage::compose`] borrows that set and builds prim indexes top-down. Each
//! composed prim keeps its opinions (the prim specs, strongest first, with the layer and
//! time offset each came from), so a diagnostic can point at the exact authored line.
//! Only prim structure is composed eagerly; attribute values are resolved when asked for.

pub mod index;
pub mod layers;
pub mod map;
pub mod path;

use std::borrow::Cow;
use std::collections::hash_map::Entry;
use std::collections::{HashMap, HashSet};
use std::hash::BuildHasherDefault;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError, RwLock};

pub use index::{
    ArcKind, ArcOrigin, CompositionError, CompositionErrorKind, Indexer, InstanceKey, PlainIndex,
    PrimIndex,
};
pub use layers::{LayerId, LayerSet, LoadError, LoadedLayer, StackLayer};
use map::{NodeMap, PathMap};
use path::PrimPath;

use crate::facts::xform::OpStack;
use crate::usda::model::{
    AuthoredValue, FieldValue, LayerOffset, ListEdit, ListOp, ListOpKind, PrimSpec, PropertyKind,
    PropertySpec, SlotRef, Spanned, Specifier, dedup,
};
use crate::usda::names::NameHasher;
use crate::value::{Shared, Value};

/// One prim spec that contributes to a composed prim.
#[derive(Clone, Copy, Debug)]
pub struct Opinion<'a> {
    pub layer: LayerId,
    pub spec: &'a PrimSpec,
    /// Spec time -> stage time.
    pub offset: LayerOffset,
    /// Index into the prim's `maps` (the namespace mapping of the spec's node).
    pub map: u16,
    /// The arc that brought the spec's node in.
    pub arc: ArcKind,
    /// The node is, or is below, an inherit introduced at this prim (not carried down
    /// from an ancestor): a `class` it holds is weaker than a `def`. Specializes are
    /// not: their classes count in plain strength order.
    pub under_class: bool,
}

#[derive(Clone, Debug)]
pub struct Prim<'a> {
    /// Reads as the path's text (`&prim.path` is a `&str`), made when first read.
    pub path: PrimPath,
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    /// Borrowed from the strongest spec that names a type (a layer holds the text).
    pub type_name: &'a str,
    /// The type the prim's definition comes from: `type_name`, or, when that names no
    /// schema, the first known type the root layer's `fallbackPrimTypes` maps it to.
    pub schema_type: &'a str,
    pub specifier: Specifier,
    pub active: bool,
    pub defined: bool,
    pub is_abstract: bool,
    pub instance: bool,
    pub instance_proxy: bool,
    /// Borrowed from the strongest spec that authors one.
    pub kind: Option<&'a str>,
    /// The composed `apiSchemas` list op, as authored (no built-ins), borrowed from the
    /// layers.
    pub api_schemas: Box<[&'a str]>,
    /// Strongest first.
    pub opinions: OneOrMany<Opinion<'a>>,
    /// Per contributing node: its namespace -> the stage namespace.
    pub maps: OneOrMany<NodeMap>,
}

/// A list that holds a lone item in place: most prims have one opinion from one node,
/// and a heap block for each of the two lists cost a stage of 10^5 prims 2 * 10^5 blocks
/// and pages of them. Reads (and prints) as a slice.
#[derive(Clone)]
pub enum OneOrMany<T> {
    One(T),
    /// None, or more than one.
    Many(Box<[T]>),
}

impl<T> OneOrMany<T> {
    pub fn as_slice(&self) -> &[T] {
        self
    }
}

impl<T: std::fmt::Debug> std::fmt::Debug for OneOrMany<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.as_slice().fmt(f)
    }
}

impl<T> From<Vec<T>> for OneOrMany<T> {
    fn from(mut items: Vec<T>) -> Self {
        match items.pop() {
            Some(only) if items.is_empty() => OneOrMany::One(only),
            Some(last) => {
                items.push(last);
                OneOrMany::Many(items.into_boxed_slice())
            }
            None => OneOrMany::Many(Box::default()),
        }
    }
}

impl<T> FromIterator<T> for OneOrMany<T> {
    fn from_iter<I: IntoIterator<Item = T>>(items: I) -> Self {
        items.into_iter().collect::<Vec<T>>().into()
    }
}

impl<T> std::ops::Deref for OneOrMany<T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        match self {
            OneOrMany::One(only) => std::slice::from_ref(only),
            OneOrMany::Many(items) => items,
        }
    }
}

impl<'s, T> IntoIterator for &'s OneOrMany<T> {
    type Item = &'s T;
    type IntoIter = std::slice::Iter<'s, T>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T> std::ops::DerefMut for OneOrMany<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        match self {
            OneOrMany::One(only) => std::slice::from_mut(only),
            OneOrMany::Many(items) => items,
        }
    }
}

impl Prim<'_> {
    pub fn name(&self) -> &str {
        self.path.name()
    }
}

/// A composed stage over a loaded layer set.
pub struct Stage<'a> {
    pub layers: &'a LayerSet,
    pub root_layer: LayerId,
    /// In `Usd.PrimRange` pre-order, instance proxies included.
    pub prims: Vec<Prim<'a>>,
    pub errors: Vec<CompositionError>,
    by_path: PathIndex,
    /// The threads a pass over the stage may use (1 for a small stage).
    threads: usize,
    /// The local-to-world transform at the default time of each prim whose descendants
    /// asked for theirs, computed on first use: siblings share their ancestors' work. A
    /// world asked through [`Self::world_transform_if`] (a light's, which its facts keep)
    /// is not kept here. Boxed: most prims are no one's ancestor, and a matrix is 128
    /// bytes.
    worlds: Vec<OnceLock<Box<glam::DMat4>>>,
    /// Each prim's transform sample times with its ancestors', computed on first use
    /// (None: no samples); a prim with none of its own shares its parent's.
    transform_times: Vec<OnceLock<Option<Arc<[f64]>>>>,
    /// The parsed stack of each `xformOpOrder` array read from a layer, by the array's
    /// address (the array is kept, so no other takes its address): a layer read keeps
    /// equal token arrays once, so prims that author the same order parse it once.
    op_stacks: RwLock<OpStacks>,
}

/// By address alone: live arrays have distinct addresses, except the empty ones, which
/// parse alike.
type OpStacks = HashMap<usize, (Shared<Value>, OpStack), BuildHasherDefault<NameHasher>>;

/// Prim ids by path, keyed by a 64-bit hash of the path rather than a copy of it (a
/// stage of 10^5 prims held every path twice), the hash each path keeps. The paths are
/// kept in [`PATH_SHARDS`] tables by their hash's top bits, so that threads fill them
/// apart: one table of 10^5 paths filled on one thread held the other core waiting
/// before the rules.
struct PathIndex {
    shards: [PathTable; PATH_SHARDS],
}

/// Tables of a [`PathIndex`]: a path's hash picks one.
const PATH_SHARDS: usize = 16;
// `path_shard` takes the hash's top bits.
const _: () = assert!(PATH_SHARDS.is_power_of_two() && PATH_SHARDS > 1);

/// The table of `hash` in a [`PathIndex`]: its top bits (those of a product, the hash's
/// best mixed).
fn path_shard(hash: u64) -> usize {
    (hash >> (u64::BITS - PATH_SHARDS.trailing_zeros())) as usize
}

/// Part of a [`PathIndex`]. Each hit is checked against the prim's path, and a path whose
/// hash an earlier, different path has is kept whole in `collided`, so crafted collisions
/// cost speed, never a wrong answer.
#[derive(Default)]
struct PathTable {
    by_hash: HashMap<u64, usize, BuildHasherDefault<NameHasher>>,
    collided: HashMap<String, usize>,
}

impl PathTable {
    fn with_capacity(paths: usize) -> PathTable {
        PathTable {
            by_hash: HashMap::with_capacity_and_hasher(paths, BuildHasherDefault::default()),
            collided: HashMap::new(),
        }
    }

    /// Indexes `prims[id]`, whose path hashes to `hash`; a later prim with the same path
    /// replaces it.
    fn insert(&mut self, prims: &[Prim<'_>], hash: u64, id: usize) {
        match self.by_hash.entry(hash) {
            Entry::Vacant(slot) => {
                slot.insert(id);
            }
            Entry::Occupied(mut slot) if prims[*slot.get()].path == prims[id].path => {
                slot.insert(id);
            }
            Entry::Occupied(_) => {
                self.collided.insert(prims[id].path.text(), id);
            }
        }
    }

    fn get(&self, prims: &[Prim<'_>], path: &str, hash: u64) -> Option<usize> {
        if !self.collided.is_empty()
            && let Some(&id) = self.collided.get(path)
        {
            return Some(id);
        }
        let id = *self.by_hash.get(&hash)?;
        (prims[id].path == path).then_some(id)
    }
}

impl PathIndex {
    fn empty() -> PathIndex {
        PathIndex {
            shards: std::array::from_fn(|_| PathTable::default()),
        }
    }

    /// Indexes every prim by its path, in order (a later prim with the same path wins), on
    /// up to `threads` threads: each sorts a range of the prims by table, then each fills
    /// whole tables, from every range in order.
    fn of(prims: &[Prim<'_>], threads: usize) -> PathIndex {
        if threads <= 1 {
            // Sized for an even spread (the hashes are uniform), so no table regrows.
            let share = prims.len() / PATH_SHARDS;
            let mut index = PathIndex {
                shards: std::array::from_fn(|_| PathTable::with_capacity(share + share / 8)),
            };
            for (id, prim) in prims.iter().enumerate() {
                let hash = prim.path.hash();
                index.shards[path_shard(hash)].insert(prims, hash, id);
            }
            return index;
        }
        let ranges = even_ranges(prims.len(), threads);
        let sorted = crate::lint::map_in_parallel(&ranges, threads, |range| {
            let mut by_shard: [Vec<(u64, usize)>; PATH_SHARDS] = Default::default();
            for (id, prim) in prims[range.clone()].iter().enumerate() {
                let hash = prim.path.hash();
                by_shard[path_shard(hash)].push((hash, range.start + id));
            }
            by_shard
        });
        let shards: Vec<usize> = (0..PATH_SHARDS).collect();
        let tables = crate::lint::map_in_parallel(&shards, threads, |&shard| {
            let paths = sorted.iter().map(|range| range[shard].len()).sum();
            let mut table = PathTable::with_capacity(paths);
            for &(hash, id) in sorted.iter().flat_map(|range| &range[shard]) {
                table.insert(prims, hash, id);
            }
            table
        });
        let mut tables = tables.into_iter();
        PathIndex {
            shards: std::array::from_fn(|_| tables.next().unwrap_or_default()),
        }
    }

    fn get(&self, prims: &[Prim<'_>], path: &str) -> Option<usize> {
        let hash = path::text_hash(path);
        self.shards[path_shard(hash)].get(prims, path, hash)
    }
}

/// `0..len` cut into `count` consecutive ranges (fewer when `len` is smaller; one empty
/// range for 0), as even as the count allows.
pub(crate) fn even_ranges(len: usize, count: usize) -> Vec<std::ops::Range<usize>> {
    let count = count.clamp(1, len.max(1));
    (0..count)
        .map(|k| k * len / count..(k + 1) * len / count)
        .collect()
}

/// An attribute or relationship resolved across a prim's opinions.
#[derive(Clone, Debug)]
pub struct ResolvedProperty<'a> {
    /// (opinion index, property spec), strongest first.
    pub specs: OpinionSpecs<'a>,
}

/// A property's (opinion index, spec) pairs, strongest first. Most properties have one
/// opinion, and rules resolve properties by the million: that case needs no allocation.
#[derive(Clone, Debug)]
pub enum OpinionSpecs<'a> {
    One([(usize, &'a PropertySpec); 1]),
    Many(Vec<(usize, &'a PropertySpec)>),
}

impl<'a> OpinionSpecs<'a> {
    fn push(&mut self, item: (usize, &'a PropertySpec)) {
        match self {
            OpinionSpecs::One([first]) => *self = OpinionSpecs::Many(vec![*first, item]),
            OpinionSpecs::Many(items) => items.push(item),
        }
    }
}

impl<'a> From<&[(usize, &'a PropertySpec)]> for OpinionSpecs<'a> {
    fn from(items: &[(usize, &'a PropertySpec)]) -> Self {
        match items {
            [only] => OpinionSpecs::One([*only]),
            _ => OpinionSpecs::Many(items.to_vec()),
        }
    }
}

impl<'a> std::ops::Deref for OpinionSpecs<'a> {
    type Target = [(usize, &'a PropertySpec)];

    fn deref(&self) -> &Self::Target {
        match self {
            OpinionSpecs::One(only) => only,
            OpinionSpecs::Many(items) => items,
        }
    }
}

impl<'s, 'a> IntoIterator for &'s OpinionSpecs<'a> {
    type Item = &'s (usize, &'a PropertySpec);
    type IntoIter = std::slice::Iter<'s, (usize, &'a PropertySpec)>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a> ResolvedProperty<'a> {
    pub fn strongest(&self) -> &'a PropertySpec {
        self.specs[0].1
    }

    /// The authored type name of the strongest attribute spec.
    pub fn type_name(&self) -> Option<&'a str> {
        self.specs.iter().find_map(|(_, p)| p.type_name())
    }
}

/// A prim's authored property names ([`Stage::property_names`]).
#[derive(Clone)]
pub enum PropertyNames<'a> {
    /// The names of the prim's only spec, read in place.
    OneSpec(std::slice::Iter<'a, PropertySpec>),
    Merged(std::vec::IntoIter<&'a str>),
}

impl<'a> Iterator for PropertyNames<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        match self {
            PropertyNames::OneSpec(specs) => specs.next().map(PropertySpec::name),
            PropertyNames::Merged(names) => names.next(),
        }
    }
}

/// The strongest opinion of a default value.
#[derive(Clone, Debug)]
pub struct ResolvedValue<'a> {
    /// None when the strongest opinion is a value block.
    pub value: Option<Value>,
    pub opinion: usize,
    pub slot: SlotRef<'a>,
}

/// True when some node contributes a spec (the prim exists on the stage).
fn has_opinions(index: &PrimIndex) -> bool {
    (0..index.nodes.len()).any(|n| index.nodes[n].has_specs && index.can_contribute(n))
}

/// Usd's specifier: the strongest `def`, or `class` not reached through a direct
/// inherit; failing those, a `class` from such a class; else `over`. A class
/// reached only through ancestral inherits counts in plain strength order (usd-core
/// 26.11: `/P/Ch` is abstract when `/P` inherits a class holding `class "Ch"`, even
/// with a weaker `def` referenced into `/P/Ch`).
fn resolve_specifier(opinions: &[Opinion<'_>]) -> Specifier {
    let mut inherited_class = false;
    for o in opinions {
        match o.spec.specifier {
            Specifier::Def => return Specifier::Def,
            Specifier::Class if !o.under_class => {
                return Specifier::Class;
            }
            Specifier::Class => inherited_class = true,
            Specifier::Over => {}
        }
    }
    if inherited_class {
        Specifier::Class
    } else {
        Specifier::Over
    }
}

/// Puts a stage's prims back in walk order, each instance that is a copy with its
/// source's children (see [`Self::copy_subtree`]). Copied prims are charged to the
/// indexer's work budget: copies nest (a source's subtree holds instances copied from
/// others), so their number can grow exponentially with namespace depth.
struct Copier<'s, 'i, 'a> {
    old: &'s [Prim<'a>],
    source_of: &'s HashMap<usize, usize>,
    indexer: &'i mut Indexer<'a>,
    out: Vec<Prim<'a>>,
}

impl<'a> Copier<'_, '_, 'a> {
    /// Appends `old[id]` as `path` (below `parent`) and its subtree, in pre-order; the
    /// children of an instance in `source_of` are its source's, moved to its path.
    /// `moved` is the map of a copied subtree's old paths to its new: its prims'
    /// namespace maps follow it. Once the budget is used up no prim is copied (the
    /// walk's own prims, paid for already, all stay).
    fn copy_subtree(
        &mut self,
        id: usize,
        path: PrimPath,
        parent: Option<usize>,
        moved: Option<&Arc<PathMap>>,
    ) {
        let old = self.old;
        if moved.is_some() {
            // A copy holds its path (its text is its depth long once read), its opinions
            // and its maps, each moved by sharing the source's: two units each, as a copy
            // takes about twice the instructions a unit of indexing does (callgrind, cut
            // at the default budget at one unit each: 483 instructions a unit in 40 levels
            // of nested prototypes, 267 in seed 147's arcs).
            let held = path.depth() + old[id].opinions.len() + old[id].maps.len();
            if !self.indexer.charge(2 * held as u64) {
                let at = parent.map_or(&path, |p| &self.out[p].path);
                self.indexer.report_budget_after_walk(at);
                return;
            }
        }
        let mut prim = old[id].clone();
        if let Some(prefix_map) = moved {
            prim.maps = prim
                .maps
                .iter()
                .map(|m| m.followed_by(prefix_map))
                .collect();
        }
        prim.parent = parent;
        prim.children = Vec::new();
        let new_id = self.out.len();
        if let Some(p) = parent {
            self.out[p].children.push(new_id);
        }
        let own_move;
        let (children_of, moved) = match self.source_of.get(&id) {
            Some(&source) => {
                let from = &old[source].path;
                own_move = Arc::new(
                    PathMap::arc(from, &path, LayerOffset::default()).with_root_identity(),
                );
                (source, Some(&own_move))
            }
            None => (id, moved),
        };
        // A moved child's path is its old one with the moved prefix replaced: the new
        // parent's path and its own name.
        let copied = moved.is_some();
        prim.path = path.clone();
        self.out.push(prim);
        for &child in &old[children_of].children {
            let child_path = if copied {
                path.child(old[child].path.name())
            } else {
                old[child].path.clone()
            };
            self.copy_subtree(child, child_path, Some(new_id), moved);
        }
    }
}

/// The type name Sdf writes for "any type": a prim of this type is untyped on the stage.
const ANY_TYPE: &str = "__AnyType__";

/// The flags a prim's children compose theirs from.
struct Flags {
    defined: bool,
    is_abstract: bool,
    /// Inside an instance: the prims are instance proxies.
    in_instance: bool,
    /// The children's namespace depth.
    depth: usize,
}

/// An instance met on the walk, its children not yet composed: usd-core composes them
/// only if no instance it registered before has the same key (see
/// [`Stage::compose_instances`]).
struct Instance {
    id: usize,
    key: InstanceKey,
    index: PrimIndex,
    /// The instance's own namespace depth.
    depth: usize,
}

/// A prim whose children are being composed, as they see it.
#[derive(Clone, Copy)]
struct Parent<'p, 'a> {
    /// None at the pseudo-root, and for a part composed apart from the stage.
    id: Option<usize>,
    /// `/` at the pseudo-root.
    path: &'p PrimPath,
    index: &'p Composed<'a>,
    flags: &'p Flags,
}

/// How composition may spread over threads: the children of a prim with many are
/// composed in parts, each on a worker, by the walk's first thread only (a worker's part
/// is not split again).
#[derive(Clone, Copy, Debug)]
pub struct Split {
    /// Threads the parts of one prim's children run on; 1 keeps the walk serial.
    pub threads: usize,
    /// A prim with fewer children than this composes them on the walk's thread.
    pub min_children: usize,
}

/// Layers with less text than this compose serially: a thread costs more than it saves.
const SPLIT_MIN_TEXT: usize = 1 << 20;
/// Children a prim needs before they are composed in parts (a composed prim of a large
/// layer takes a few microseconds; a worker about 50 to start).
const SPLIT_MIN_CHILDREN: usize = 32;
/// Parts per thread: workers take them in turn, so uneven parts even out.
const PARTS_PER_THREAD: usize = 4;

impl Split {
    /// One thread: no part, no worker.
    pub const SERIAL: Split = Split {
        threads: 1,
        min_children: usize::MAX,
    };

    /// Up to `threads` for layers large enough to repay them.
    pub fn for_layers(layers: &LayerSet, threads: usize) -> Split {
        let text: usize = layers.layers.iter().map(|l| l.text.len()).sum();
        if text < SPLIT_MIN_TEXT {
            return Split::SERIAL;
        }
        Split {
            threads,
            min_children: SPLIT_MIN_CHILDREN,
        }
    }

    fn divides(&self, children: usize) -> bool {
        self.threads > 1 && children >= self.min_children.max(2)
    }

    /// Consecutive ranges of `children` names, as even as their count allows.
    fn parts(&self, children: usize) -> Vec<std::ops::Range<usize>> {
        even_ranges(children, self.threads * PARTS_PER_THREAD)
    }
}

/// The prim stack: the specs of every contributing node, strongest first.
fn strength_ordered_opinions<'a>(
    indexer: &Indexer<'a>,
    index: &PrimIndex,
) -> (Vec<Opinion<'a>>, Vec<NodeMap>) {
    let mut opinions = Vec::new();
    let mut maps = Vec::new();
    for n in index.strength_order() {
        let node = &index.nodes[n];
        if !node.has_specs || !index.can_contribute(n) {
            continue;
        }
        let specs = indexer.specs_at(node.stack, &node.path);
        let mut under_class = false;
        let mut at = Some(n);
        while let Some(i) = at {
            let node = &index.nodes[i];
            under_class |= node.arc == ArcKind::Inherit && !node.due_to_ancestor;
            at = node.parent;
        }
        push_opinions(node, &specs, under_class, &mut opinions, &mut maps);
    }
    (opinions, maps)
}

/// The opinions of one node's `specs`, and its map when it has any.
fn push_opinions<'a>(
    node: &index::Node,
    specs: &[(StackLayer, &'a PrimSpec)],
    under_class: bool,
    opinions: &mut Vec<Opinion<'a>>,
    maps: &mut Vec<NodeMap>,
) {
    if specs.is_empty() {
        return;
    }
    let map = maps.len() as u16;
    maps.push(NodeMap::Own(node.map_to_root.clone()));
    for &(stack_layer, spec) in specs {
        opinions.push(Opinion {
            layer: stack_layer.layer,
            spec,
            offset: layers::compose_offsets(node.map_to_root.offset, stack_layer.offset),
            map,
            arc: node.arc,
            under_class,
        });
    }
}

/// A prim's index as composing it and its children needs it. One lives on the stack per
/// level of the walk (an instance's is kept until its children are composed): boxing
/// the larger variant would cost an allocation per prim.
#[allow(clippy::large_enum_variant)]
enum Composed<'a> {
    /// Its root node alone, held without its path (the full index is made only for a
    /// child that has arcs).
    Plain(PlainIndex<'a>, OnceLock<PrimIndex>),
    Full(PrimIndex),
}

impl<'a> Composed<'a> {
    /// `index`, held plain when it can be.
    fn of(indexer: &Indexer<'a>, index: PrimIndex) -> Composed<'a> {
        match indexer.plain(&index) {
            Some(plain) => Composed::Plain(plain, OnceLock::new()),
            None => Composed::Full(index),
        }
    }

    fn opinions(&self, indexer: &Indexer<'a>) -> (Vec<Opinion<'a>>, Vec<NodeMap>) {
        match self {
            Composed::Plain(plain, _) => {
                // The root node: no inherit above it.
                let specs = plain.contributing_specs();
                // Sized once: grown from empty, these were half of a plain prim's opinions.
                let mut opinions = Vec::with_capacity(specs.len());
                let mut maps = Vec::with_capacity(1);
                push_opinions(plain.node(), specs, false, &mut opinions, &mut maps);
                (opinions, maps)
            }
            Composed::Full(index) => strength_ordered_opinions(indexer, index),
        }
    }

    fn instanceable(&self) -> bool {
        matches!(self, Composed::Full(index) if index.instanceable)
    }

    fn child_names(&self, indexer: &Indexer<'a>) -> Vec<String> {
        match self {
            Composed::Plain(plain, _) => indexer.plain_child_names(plain),
            Composed::Full(index) => indexer.child_names(index),
        }
    }

    /// Where an arc of the index was authored, if any.
    fn any_source(&self) -> Option<ArcOrigin> {
        match self {
            Composed::Plain(plain, _) => plain.node().source,
            Composed::Full(index) => index.nodes.iter().find_map(|n| n.source),
        }
    }

    /// The index of the child `path` of the prim this is the index of.
    /// The index of the child `path`, the `at`th of this prim's child names.
    fn child(&self, indexer: &mut Indexer<'a>, path: &PrimPath, at: usize) -> Self {
        match self {
            Composed::Plain(plain, full) => match indexer.plain_child(plain, path, at) {
                Some(child) => Composed::Plain(child, OnceLock::new()),
                None => {
                    let full = full.get_or_init(|| plain.index());
                    let index = indexer.compute_index_at(path, full);
                    Composed::of(indexer, index)
                }
            },
            Composed::Full(index) => {
                let index = indexer.compute_index_at(path, index);
                Composed::of(indexer, index)
            }
        }
    }

    /// Whether the prim has any opinion: without one it is no prim of the stage.
    fn has_opinions(&self) -> bool {
        match self {
            Composed::Plain(plain, _) => plain.contributes(),
            Composed::Full(index) => has_opinions(index),
        }
    }
}

/// Composes a list-op field over opinions, weakest first, as SdfListOp does: the items
/// borrowed from the specs.
pub fn compose_list_op<'a, T: PartialEq>(
    opinions: &[Opinion<'a>],
    field: &str,
    get: fn(&FieldValue) -> Option<&ListOp<T>>,
) -> Vec<&'a T> {
    let mut ops = (opinions.iter().rev())
        .filter_map(|o| Some((o, get(&o.spec.fields.get(field)?.value)?)))
        .peekable();
    let mut result: Vec<index::Sourced<&'a T>> = Vec::new();
    while let Some((opinion, op)) = ops.next() {
        if result.is_empty()
            && ops.peek().is_none()
            && let Some(items) = over_nothing(op)
        {
            return items;
        }
        let layer = StackLayer {
            layer: opinion.layer,
            offset: opinion.offset,
        };
        result = index::apply_list_op(
            &mapped_list_op(op, |item| Some(&item.value)),
            result,
            layer,
            &|v: &&T| *v,
        );
    }
    result.into_iter().map(|s| s.value).collect()
}

/// What a list op of one edit of distinct items makes of an empty list: its items, or
/// none for a delete or a reorder. Most prims that author a list op author one such, over
/// nothing weaker, and [`index::apply_list_op`]'s bookkeeping of sources is not needed.
fn over_nothing<T: PartialEq>(op: &ListOp<T>) -> Option<Vec<&T>> {
    let [edit] = op.edits.as_slice() else {
        return None;
    };
    if matches!(edit.kind, ListOpKind::Delete | ListOpKind::Reorder) {
        return Some(Vec::new());
    }
    let items = &edit.items;
    let distinct = (items.iter().enumerate())
        .all(|(i, item)| items[..i].iter().all(|before| before.value != item.value));
    distinct.then(|| items.iter().map(|item| &item.value).collect())
}

/// `op` with each item mapped by `map` (to a borrow of it, or to another path); an item
/// that maps to nothing is dropped.
fn mapped_list_op<'s, T, U>(
    op: &'s ListOp<T>,
    map: impl Fn(&'s Spanned<T>) -> Option<U>,
) -> ListOp<U> {
    ListOp {
        edits: op
            .edits
            .iter()
            .map(|edit| ListEdit {
                kind: edit.kind,
                span: edit.span,
                items: (edit.items.iter())
                    .filter_map(|item| Some(Spanned::new(map(item)?, item.span)))
                    .collect(),
            })
            .collect(),
    }
}

fn tokens(v: &FieldValue) -> Option<&ListOp<String>> {
    match v {
        FieldValue::Tokens(op) => Some(op),
        _ => None,
    }
}

impl<'a> Stage<'a> {
    /// Composes the stage whose root layer is `root` (already loaded in `layers`).
    pub fn compose(layers: &'a LayerSet, root: LayerId) -> Stage<'a> {
        Self::compose_with(Indexer::new(layers, root))
    }

    /// [`Self::compose`] on up to `threads` threads, when the layers are large enough to
    /// repay them.
    pub fn compose_on(layers: &'a LayerSet, root: LayerId, threads: usize) -> Stage<'a> {
        Self::compose_split(
            Indexer::new(layers, root),
            Split::for_layers(layers, threads),
        )
    }

    /// Composes with an indexer set up by the caller (a test's smaller work budget).
    pub fn compose_with(indexer: Indexer<'a>) -> Stage<'a> {
        Self::compose_split(indexer, Split::SERIAL)
    }

    /// Composes with an indexer set up by the caller, splitting the walk as `split` says.
    /// The stage is the same whatever the split: its prims in the same order, the same
    /// errors in the same order.
    pub fn compose_split(mut indexer: Indexer<'a>, split: Split) -> Stage<'a> {
        let layers = indexer.layers;
        let root = indexer.stacks[indexer.root_stack].root;
        let mut stage = Stage::empty(layers, root);
        let pseudo_root = Composed::of(&indexer, indexer.pseudo_root_index());
        let root_path = PrimPath::root();
        let mut instances = Vec::new();
        let root_flags = Flags {
            defined: true,
            is_abstract: false,
            in_instance: false,
            depth: 1,
        };
        let names = pseudo_root.child_names(&indexer);
        let parent = Parent {
            id: None,
            path: &root_path,
            index: &pseudo_root,
            flags: &root_flags,
        };
        stage.visit_children(&mut indexer, &parent, &names, 0, &mut instances, &split);
        stage.compose_instances(&mut indexer, instances, &split);
        stage.errors = std::mem::take(&mut indexer.errors);
        stage.keep_first_errors();
        stage.by_path = PathIndex::of(&stage.prims, split.threads);
        stage.threads = split.threads;
        stage.worlds = (0..stage.prims.len()).map(|_| OnceLock::new()).collect();
        stage.transform_times = (0..stage.prims.len()).map(|_| OnceLock::new()).collect();
        stage
    }

    /// A stage of no prims over `layers`, or a part of one being composed.
    fn empty(layers: &'a LayerSet, root_layer: LayerId) -> Stage<'a> {
        Stage {
            layers,
            root_layer,
            prims: Vec::new(),
            errors: Vec::new(),
            by_path: PathIndex::empty(),
            threads: 1,
            worlds: Vec::new(),
            transform_times: Vec::new(),
            op_stacks: RwLock::default(),
        }
    }

    fn visit(
        &mut self,
        indexer: &mut Indexer<'a>,
        parent: &Parent<'_, 'a>,
        index: Composed<'a>,
        path: PrimPath,
        instances: &mut Vec<Instance>,
        split: &Split,
    ) {
        let parent_flags = parent.flags;
        let (opinions, maps) = index.opinions(indexer);
        let first = |name: &str| -> Option<&'a Value> {
            opinions.iter().find_map(|o| o.spec.fields.value(name))
        };
        let specifier = resolve_specifier(&opinions);
        let type_name = opinions
            .iter()
            .map(|o| o.spec.type_name.value.as_str())
            .find(|t| !t.is_empty())
            .filter(|t| *t != ANY_TYPE)
            .unwrap_or("");
        let schema_type = self.schema_type(type_name);
        let active = first("active").and_then(|v| v.as_bool()).unwrap_or(true);
        let kind = first("kind").and_then(Value::as_str);
        let api_schemas = (compose_list_op(&opinions, "apiSchemas", tokens).into_iter())
            .map(String::as_str)
            .collect();
        let instance = active && index.instanceable();
        let defined = parent_flags.defined && specifier != Specifier::Over;
        let is_abstract = parent_flags.is_abstract || specifier == Specifier::Class;
        let id = self.prims.len();
        self.prims.push(Prim {
            path,
            parent: parent.id,
            children: Vec::new(),
            type_name,
            schema_type,
            specifier,
            active,
            defined,
            is_abstract,
            instance,
            instance_proxy: parent_flags.in_instance,
            kind,
            api_schemas,
            opinions: opinions.into(),
            maps: maps.into(),
        });
        if let Some(p) = parent.id {
            self.prims[p].children.push(id);
        }
        if !active {
            return;
        }
        let index = match (instance, index) {
            // Its children wait for usd-core's registration order (compose_instances).
            (true, Composed::Full(index)) => {
                instances.push(Instance {
                    id,
                    key: indexer.instance_key(&index),
                    index,
                    depth: parent_flags.depth,
                });
                return;
            }
            (_, index) => index,
        };
        let flags = Flags {
            defined,
            is_abstract,
            in_instance: parent_flags.in_instance,
            depth: parent_flags.depth + 1,
        };
        self.visit_below(indexer, id, &index, flags, instances, split);
    }

    /// Composes the children of prim `id`, whose index is `index`, with `flags`.
    fn visit_below(
        &mut self,
        indexer: &mut Indexer<'a>,
        id: usize,
        index: &Composed<'a>,
        flags: Flags,
        instances: &mut Vec<Instance>,
        split: &Split,
    ) {
        let names = index.child_names(indexer);
        if names.is_empty() {
            return;
        }
        let path = self.prims[id].path.clone();
        if flags.depth > indexer.namespace_limit {
            if let Some(origin) = index.any_source() {
                indexer.report_capacity(origin, &path.text());
            }
            return;
        }
        let children_parent = Parent {
            id: Some(id),
            path: &path,
            index,
            flags: &flags,
        };
        self.visit_children(indexer, &children_parent, &names, 0, instances, split);
    }

    /// Composes the children `names` of `parent` and their subtrees, in order, on the
    /// split's threads when there are enough of them. `names` start at place `first` of
    /// the parent's child names.
    fn visit_children(
        &mut self,
        indexer: &mut Indexer<'a>,
        parent: &Parent<'_, 'a>,
        names: &[String],
        first: usize,
        instances: &mut Vec<Instance>,
        split: &Split,
    ) {
        if split.divides(names.len()) {
            self.visit_children_in_parts(indexer, parent, names, instances, split);
            return;
        }
        for (at, name) in (first..).zip(names) {
            if indexer.budget_exhausted() {
                // Below the pseudo-root the budget is reported at the parent.
                let at = if parent.path.is_root() {
                    ["/", name.as_str()].concat()
                } else {
                    parent.path.text()
                };
                indexer.report_budget(None, &at);
                return;
            }
            let child_path = parent.path.child(name);
            let child = parent.index.child(indexer, &child_path, at);
            if child.has_opinions() {
                self.visit(indexer, parent, child, child_path, instances, split);
            }
        }
    }

    /// [`Self::visit_children`] in consecutive parts of `names`, each composed on a worker
    /// with its own fork of the indexer into a stage of its own, then spliced in order.
    /// A part is spliced only if the budget covers the work of the parts before it and
    /// its own, so that it is the part the serial walk composes; from the first part it
    /// does not cover, the walk goes on here, serially, as it would have gone.
    fn visit_children_in_parts(
        &mut self,
        indexer: &mut Indexer<'a>,
        parent: &Parent<'_, 'a>,
        names: &[String],
        instances: &mut Vec<Instance>,
        split: &Split,
    ) {
        let parts = split.parts(names.len());
        let forked_at = indexer.work();
        // Indexers are not shared between threads (their caches are not): one fork per
        // part, each taken by the worker that composes the part.
        let forks: Vec<Mutex<Option<Indexer<'a>>>> = parts
            .iter()
            .map(|_| Mutex::new(Some(indexer.fork(parent.path))))
            .collect();
        // The work of the parts done so far: parts are taken in order, so it is never more
        // than the parts before the next one did, and once the budget cannot cover it,
        // no later part can be spliced.
        let spent = AtomicU64::new(0);
        let (layers, root_layer) = (self.layers, self.root_layer);
        let part_parent = Parent {
            id: None,
            ..*parent
        };
        let compose_part = |&k: &usize| {
            let mut fork = forks[k].lock().ok()?.take()?;
            if !fork.budget_covers(spent.load(Ordering::Relaxed)) {
                return None;
            }
            let mut part = Stage::empty(layers, root_layer);
            let mut part_instances = Vec::new();
            let range = parts[k].clone();
            part.visit_children(
                &mut fork,
                &part_parent,
                &names[range.clone()],
                range.start,
                &mut part_instances,
                &Split::SERIAL,
            );
            spent.fetch_add(fork.work() - forked_at, Ordering::Relaxed);
            Some((part.prims, part_instances, fork))
        };
        let order: Vec<usize> = (0..parts.len()).collect();
        let done = crate::lint::map_in_parallel(&order, split.threads, compose_part);
        // Room for every part at once: grown by doubling, the stage's prims were held
        // twice over while the parts were still held too.
        self.prims
            .reserve(done.iter().flatten().map(|(prims, ..)| prims.len()).sum());
        for (range, part) in parts.iter().zip(done) {
            let joined = part.and_then(|(prims, mut part_instances, fork)| {
                // The instances' children are composed later, by this indexer.
                let roots = fork.stack_roots();
                if !indexer.join(fork, forked_at) {
                    return None;
                }
                for instance in &mut part_instances {
                    let at = prims[instance.id].path.text();
                    indexer.adopt(&roots, &mut instance.index, &at);
                }
                Some((prims, part_instances))
            });
            let Some((prims, part_instances)) = joined else {
                let rest = &names[range.start..];
                let first = range.start;
                self.visit_children(indexer, parent, rest, first, instances, &Split::SERIAL);
                return;
            };
            self.splice(parent.id, prims, part_instances, instances);
        }
    }

    /// Appends a part's prims, whose ids count from 0 and whose top prims have no parent,
    /// as children of `parent`.
    fn splice(
        &mut self,
        parent: Option<usize>,
        prims: Vec<Prim<'a>>,
        part_instances: Vec<Instance>,
        instances: &mut Vec<Instance>,
    ) {
        let base = self.prims.len();
        instances.extend(part_instances.into_iter().map(|instance| Instance {
            id: base + instance.id,
            ..instance
        }));
        for (id, mut prim) in prims.into_iter().enumerate() {
            for child in &mut prim.children {
                *child += base;
            }
            prim.parent = match prim.parent {
                Some(p) => Some(base + p),
                None => {
                    if let Some(p) = parent {
                        self.prims[p].children.push(base + id);
                    }
                    parent
                }
            };
            self.prims.push(prim);
        }
    }

    /// Composes the children of the instances met on the walk as usd-core does
    /// (`Usd_InstanceCache`): each key's prototype from the instance registered first,
    /// and no instance's children but a source's. usd-core registers instances while it
    /// indexes the stage, and on one thread it takes a prim's children last first, depth
    /// first, a prim before its children, never below an instance whose prototype already
    /// has a source. Every other instance with the key gets the source's children (where
    /// keys match but subtrees would differ, a class override under one of them, usd-core's
    /// proxies all show the source's); its own are never composed, so what they would meet
    /// (errors, runaway arcs that use up the budget) is not met.
    fn compose_instances(
        &mut self,
        indexer: &mut Indexer<'a>,
        instances: Vec<Instance>,
        split: &Split,
    ) {
        if instances.is_empty() {
            return;
        }
        let walked = self.prims.len();
        let mut waiting: HashMap<usize, Instance> =
            instances.into_iter().map(|i| (i.id, i)).collect();
        let mut source_of_key: HashMap<InstanceKey, usize> = HashMap::new();
        // Instance -> the instance its prototype is composed from, when not itself.
        let mut source_of: HashMap<usize, usize> = HashMap::new();
        // Popped last first: the last root prim, then a prim's last child first.
        let mut pending: Vec<usize> = self.root_prims().collect();
        while let Some(id) = pending.pop() {
            if let Some(instance) = waiting.remove(&id) {
                match source_of_key.entry(instance.key) {
                    Entry::Vacant(slot) => {
                        slot.insert(id);
                    }
                    Entry::Occupied(slot) => {
                        let source = *slot.get();
                        // A source above its own instance would copy itself forever.
                        if !self.prims[id].path.has_prefix(&self.prims[source].path) {
                            source_of.insert(id, source);
                            continue;
                        }
                    }
                }
                // An instance's children are its prototype's: their flags start over as
                // below a root prim.
                let flags = Flags {
                    defined: true,
                    is_abstract: false,
                    in_instance: true,
                    depth: instance.depth + 1,
                };
                let mut nested = Vec::new();
                let index = Composed::Full(instance.index);
                indexer.resume_at(&self.prims[id].path);
                self.visit_below(indexer, id, &index, flags, &mut nested, split);
                waiting.extend(nested.into_iter().map(|i| (i.id, i)));
            }
            pending.extend(self.prims[id].children.iter());
        }
        // Children composed here were appended after the walk: put every prim back in
        // walk order, copies with their sources' children.
        if source_of.is_empty() && self.prims.len() == walked {
            return;
        }
        let mut old = std::mem::take(&mut self.prims);
        for map in old.iter_mut().flat_map(|p| p.maps.iter_mut()) {
            map.share();
        }
        let mut copier = Copier {
            old: &old,
            source_of: &source_of,
            indexer,
            out: Vec::with_capacity(old.len()),
        };
        for id in (0..old.len()).filter(|&i| old[i].parent.is_none()) {
            copier.copy_subtree(id, old[id].path.clone(), None, None);
        }
        self.prims = copier.out;
    }

    /// Each problem once per authored location, at the first prim that met it.
    fn keep_first_errors(&mut self) {
        let mut seen = HashSet::new();
        self.errors
            .retain(|e| seen.insert((e.origin.layer, e.origin.span, format!("{:?}", e.kind))));
    }

    fn root_prims(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.prims.len()).filter(|&i| self.prims[i].parent.is_none())
    }

    /// The threads the stage was composed on: a pass over every prim may take as many
    /// (one for a stage too small to repay a thread).
    pub fn threads(&self) -> usize {
        self.threads
    }

    pub fn prim(&self, path: &str) -> Option<&Prim<'a>> {
        self.by_path.get(&self.prims, path).map(|i| &self.prims[i])
    }

    pub fn prim_id(&self, path: &str) -> Option<usize> {
        self.by_path.get(&self.prims, path)
    }

    /// The property `name` across the prim's opinions.
    pub fn property(&self, prim: &Prim<'a>, name: &str) -> Option<ResolvedProperty<'a>> {
        let mut found = prim
            .opinions
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.spec.property(name).map(|p| (i, p)));
        let mut specs = OpinionSpecs::One([found.next()?]);
        for item in found {
            specs.push(item);
        }
        Some(ResolvedProperty { specs })
    }

    /// Every authored property name of a prim, in first-seen (strongest) order.
    pub fn property_names(&self, prim: &Prim<'a>) -> PropertyNames<'a> {
        // A spec holds each name once: a single-opinion prim needs no merging, and most
        // prims have one opinion (rules ask for the names of every prim, many times).
        if let [only] = prim.opinions.as_slice() {
            return PropertyNames::OneSpec(only.spec.properties.iter());
        }
        let mut names: Vec<&'a str> = Vec::new();
        // A set once names are many: a scan per name is quadratic on a prim with
        // thousands of properties over several opinions.
        let mut seen: std::collections::HashSet<&'a str> = std::collections::HashSet::new();
        for opinion in &prim.opinions {
            for p in &opinion.spec.properties {
                let name = p.name();
                let new = if names.len() < 32 {
                    !names.contains(&name)
                } else {
                    if seen.is_empty() {
                        seen.extend(names.iter().copied());
                    }
                    seen.insert(name)
                };
                if new {
                    names.push(name);
                }
            }
        }
        PropertyNames::Merged(names.into_iter())
    }

    /// The strongest authored default of an attribute (`Get(Default)` before fallbacks).
    #[inline]
    pub fn default_value(
        &self,
        prim: &Prim<'a>,
        property: &ResolvedProperty<'a>,
    ) -> Option<ResolvedValue<'a>> {
        let (opinion, _, slot, type_name) = default_opinion(&property.specs)?;
        let value = self
            .unblocked_slot_value(prim.opinions[opinion].layer, slot, type_name)
            .map(Cow::into_owned);
        Some(ResolvedValue {
            value,
            opinion,
            slot,
        })
    }

    /// A value slot's value, parsing a deferred array from its layer's text.
    pub fn slot_value(&self, layer: LayerId, slot: SlotRef, type_name: &str) -> Option<Value> {
        self.borrowed_slot_value(layer, slot, type_name)
            .map(Cow::into_owned)
    }

    /// A slot's value as a resolved default: None where it is blocked or does not read.
    fn unblocked_slot_value<'v>(
        &self,
        layer: LayerId,
        slot: SlotRef<'v>,
        type_name: &str,
    ) -> Option<Cow<'v, Value>> {
        self.borrowed_slot_value(layer, slot, type_name)
            .filter(|value| !matches!(**value, Value::Blocked))
    }

    /// [`Self::slot_value`] borrowed from the slot when it holds its value.
    pub fn borrowed_slot_value<'v>(
        &self,
        layer: LayerId,
        slot: SlotRef<'v>,
        type_name: &str,
    ) -> Option<Cow<'v, Value>> {
        match slot.value {
            AuthoredValue::Value(v) => Some(Cow::Borrowed(v)),
            AuthoredValue::Deferred => {
                let text = &self.layers.get(layer).text;
                crate::usda::parser::parse_deferred(text.get(slot.span.range())?, type_name)
                    .ok()
                    .map(Cow::Owned)
            }
        }
    }

    /// Relationship targets (or attribute connections) composed over opinions and mapped
    /// into the stage namespace.
    pub fn targets(&self, prim: &Prim<'a>, property: &ResolvedProperty<'a>) -> Vec<String> {
        if let Some(targets) = self.targets_of_one_statement(prim, property) {
            return targets;
        }
        let mut result: Vec<String> = Vec::new();
        for &(opinion, spec) in property.specs.iter().rev() {
            let site = &prim.opinions[opinion];
            let map = &prim.maps[site.map as usize];
            let mapped = match &spec.kind {
                PropertyKind::Relationship { targets } => targets.as_deref().map(|op| {
                    let text = &self.layers.get(site.layer).text;
                    mapped_list_op(op, |item| map.map(item.path(text)))
                }),
                PropertyKind::Attribute { .. } => spec
                    .connections()
                    .map(|op| mapped_list_op(op, |item| map.map(&item.value))),
            };
            if let Some(mapped) = mapped {
                result = mapped.apply(std::mem::take(&mut result));
            }
        }
        result
    }

    /// [`Self::targets`] of a relationship one opinion authors with one statement other
    /// than a delete or reorder (nearly every collection's `includes` and `excludes`):
    /// over nothing weaker, the list op's own [`dedup`] of its mapped targets, without a
    /// mapped list op built to apply. None for any other case.
    fn targets_of_one_statement(
        &self,
        prim: &Prim<'a>,
        property: &ResolvedProperty<'a>,
    ) -> Option<Vec<String>> {
        let [(opinion, spec)] = *property.specs else {
            return None;
        };
        let PropertyKind::Relationship { targets: Some(op) } = &spec.kind else {
            return None;
        };
        let [edit] = op.edits.as_slice() else {
            return None;
        };
        if matches!(edit.kind, ListOpKind::Delete | ListOpKind::Reorder) {
            return None;
        }
        let site = &prim.opinions[opinion];
        let map = &prim.maps[site.map as usize];
        let text = &self.layers.get(site.layer).text;
        Some(dedup(
            (edit.items.iter()).filter_map(|item| map.map(item.path(text))),
        ))
    }
}

impl<'a> Stage<'a> {
    /// The resolved default value of a prim's attribute (None if absent or blocked),
    /// borrowed from its layer unless it is a deferred array: transforms read every op's
    /// value, and a copy allocated for each double vector and matrix.
    pub fn attribute_default(&self, prim: &Prim<'a>, name: &str) -> Option<Cow<'a, Value>> {
        // The first opinion whose spec has a default wins, as in `default_value`: the
        // weaker opinions' specs need not be gathered.
        let (layer, spec, slot) = prim.opinions.iter().find_map(|opinion| {
            let spec = opinion.spec.property(name)?;
            Some((opinion.layer, spec, spec.default()?))
        })?;
        self.unblocked_slot_value(layer, slot, spec.type_name()?)
    }

    /// `UsdGeomXformable::ComputeLocalToWorldTransform` at the default time; None for a
    /// prim that is not Xformable. Computed on demand: only prims a rule asks about pay.
    pub fn world_transform(&self, prim: usize) -> Option<glam::DMat4> {
        let registry = crate::schema::SchemaRegistry::get();
        let xformable = registry.prim_is_a(self.prims[prim].schema_type, "Xformable");
        self.world_transform_if(prim, xformable)
    }

    /// [`Self::world_transform`] of a prim whose caller knows whether it is Xformable
    /// (a light's prim definition tells): its type is not looked up again. Computed from
    /// its parent's cached world and not kept here: a light is seldom an ancestor, and a
    /// heap block per light held its matrix until the stage went.
    pub fn world_transform_if(&self, prim: usize, xformable: bool) -> Option<glam::DMat4> {
        xformable.then(|| self.compute_local_to_world(prim, true))
    }

    /// The stage times of every sample that moves the prim: those of the `xformOpOrder`
    /// and transform ops of the prim and each ancestor, finite, sorted, without
    /// duplicates. Lights under one group share the group's work.
    pub fn transform_sample_times(&self, prim: usize) -> &[f64] {
        self.shared_transform_times(prim).map_or(&[], |times| times)
    }

    fn shared_transform_times(&self, prim: usize) -> Option<&Arc<[f64]>> {
        let cell = self.transform_times.get(prim)?;
        cell.get_or_init(|| {
            let registry = crate::schema::SchemaRegistry::get();
            let p = &self.prims[prim];
            let own = crate::facts::light_emission::own_transform_sample_times(self, registry, p);
            let inherited = p
                .parent
                .and_then(|parent| self.shared_transform_times(parent));
            match (own.is_empty(), inherited.cloned()) {
                (true, inherited) => inherited,
                (false, None) => Some(own.into()),
                (false, Some(inherited)) => {
                    let mut times = own;
                    times.extend_from_slice(&inherited);
                    times.sort_by(f64::total_cmp);
                    times.dedup();
                    Some(times.into())
                }
            }
        })
        .as_ref()
    }

    /// The world transform at the default time of any prim (one that is not Xformable
    /// passes its parent's on), computed once per prim.
    pub fn local_to_world(&self, prim: usize) -> glam::DMat4 {
        self.cached_local_to_world(prim, || {
            let registry = crate::schema::SchemaRegistry::get();
            registry.prim_is_a(self.prims[prim].schema_type, "Xformable")
        })
    }

    /// [`Self::local_to_world`]; `xformable` says whether the prim is Xformable, asked
    /// only when the transform is not cached yet.
    fn cached_local_to_world(&self, prim: usize, xformable: impl FnOnce() -> bool) -> glam::DMat4 {
        match self.worlds.get(prim) {
            Some(cell) => {
                **cell.get_or_init(|| Box::new(self.compute_local_to_world(prim, xformable())))
            }
            None => self.compute_local_to_world(prim, xformable()),
        }
    }

    fn compute_local_to_world(&self, prim: usize, xformable: bool) -> glam::DMat4 {
        use crate::facts::xform::{LocalTransform, world_transform};
        let p = &self.prims[prim];
        let parent_world = p
            .parent
            .map_or(glam::DMat4::IDENTITY, |parent| self.local_to_world(parent));
        if !xformable {
            return world_transform(&LocalTransform::IDENTITY, parent_world);
        }
        let local = match XformProperties::of(p) {
            Some(found) => {
                let order = found
                    .order
                    .and_then(|spec| self.spec_default(found.layer, spec));
                self.local_transform(order.as_ref(), |name| {
                    self.spec_default(found.layer, found.op(name)?)
                })
            }
            None => {
                let order = self.attribute_default(p, "xformOpOrder");
                self.local_transform(order.as_ref(), |name| self.attribute_default(p, name))
            }
        };
        world_transform(&local, parent_world)
    }

    /// The unblocked default of `spec`, an attribute spec of layer `layer`.
    fn spec_default(&self, layer: LayerId, spec: &'a PropertySpec) -> Option<Cow<'a, Value>> {
        self.unblocked_slot_value(layer, spec.default()?, spec.type_name()?)
    }

    /// [`crate::facts::xform::local_transform`] of the resolved `xformOpOrder` value
    /// `order` (None: unauthored). An order borrowed from its layer is parsed once for
    /// every prim that shares it.
    pub fn local_transform<V: std::borrow::Borrow<Value>>(
        &self,
        order: Option<&Cow<'a, Value>>,
        value_of: impl Fn(&str) -> Option<V>,
    ) -> crate::facts::xform::LocalTransform {
        let entries = match order {
            Some(Cow::Borrowed(Value::Array(entries))) => {
                return self.with_op_stack(entries, |stack| stack.evaluate(value_of));
            }
            // Parsed from text for this read: no address to share.
            Some(Cow::Owned(Value::Array(entries))) => &entries[..],
            _ => &[],
        };
        OpStack::parse(entries.iter().filter_map(Value::as_str)).evaluate(value_of)
    }

    /// `use_stack` of the parsed `xformOpOrder` array `entries`, parsed on first use.
    fn with_op_stack<R>(
        &self,
        entries: &Shared<Value>,
        use_stack: impl FnOnce(&OpStack) -> R,
    ) -> R {
        let key = entries.as_ptr() as usize;
        let stacks = self
            .op_stacks
            .read()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some((_, stack)) = stacks.get(&key) {
            return use_stack(stack);
        }
        drop(stacks);
        let stack = OpStack::parse(entries.iter().filter_map(Value::as_str));
        let result = use_stack(&stack);
        let mut stacks = self
            .op_stacks
            .write()
            .unwrap_or_else(PoisonError::into_inner);
        stacks.entry(key).or_insert((entries.clone(), stack));
        result
    }
}

/// The `xformOpOrder` and `xformOp:` attribute specs of a prim with one opinion, found in
/// one pass over its properties: looked up one by one, the order and each op scanned the
/// prim's properties again (every light's world transform reads them).
struct XformProperties<'a> {
    layer: LayerId,
    spec: &'a PrimSpec,
    order: Option<&'a PropertySpec>,
    ops: [Option<&'a PropertySpec>; XformProperties::MOST_OPS],
}

impl<'a> XformProperties<'a> {
    /// The op properties kept; a prim with more looks each name up.
    const MOST_OPS: usize = 8;
    /// Past this many properties `PrimSpec::property` finds a name by hash, not by a scan.
    const SCANNED: usize = 16;

    /// None for a prim of several opinions, of many properties or of many op properties:
    /// those look each name up.
    fn of(prim: &Prim<'a>) -> Option<Self> {
        let [only] = prim.opinions.as_slice() else {
            return None;
        };
        let properties = &only.spec.properties;
        if properties.len() > Self::SCANNED {
            return None;
        }
        let mut found = XformProperties {
            layer: only.layer,
            spec: only.spec,
            order: None,
            ops: [None; Self::MOST_OPS],
        };
        let mut ops = 0;
        for property in properties {
            match property.name().strip_prefix("xformOp") {
                Some("Order") => found.order = Some(property),
                Some(rest) if rest.starts_with(':') => {
                    *found.ops.get_mut(ops)? = Some(property);
                    ops += 1;
                }
                _ => {}
            }
        }
        Some(found)
    }

    /// The spec of the op attribute `name` (one outside the `xformOp:` namespace is looked
    /// up: the pass kept only those inside).
    fn op(&self, name: &str) -> Option<&'a PropertySpec> {
        if !name.starts_with("xformOp:") {
            return self.spec.property(name);
        }
        self.ops
            .iter()
            .map_while(|op| *op)
            .find(|op| op.name() == name)
    }
}

impl<'a> Stage<'a> {
    /// `fallbackPrimTypes` (root layer metadata): what a prim of a type this build does not
    /// know is defined as, as `UsdStage` does.
    fn schema_type(&self, type_name: &'a str) -> &'a str {
        let registry = crate::schema::SchemaRegistry::get();
        if type_name.is_empty() || registry.schema(type_name).is_some() {
            return type_name;
        }
        let fallbacks = self
            .layers
            .get(self.root_layer)
            .layer
            .fields
            .value("fallbackPrimTypes");
        if let Some(Value::Dictionary(entries)) = fallbacks
            && let Some((_, Value::Array(types))) = entries.iter().find(|(k, _)| k == type_name)
            && let Some(known) = types
                .iter()
                .filter_map(Value::as_str)
                .find(|t| registry.schema(t).is_some())
        {
            return known;
        }
        type_name
    }
}

/// The opinion `Get(Default)` reads among `specs` (strongest first): the strongest spec with
/// a default, with that default's slot and the spec's type; None when that spec is untyped
/// (no weaker spec is tried, unlike the collection facts' `strongest_default`). The stage's
/// default values and the rules that read defaults where they lie all take it.
#[inline]
pub fn default_opinion<'a>(
    specs: &[(usize, &'a PropertySpec)],
) -> Option<(usize, &'a PropertySpec, SlotRef<'a>, &'a str)> {
    let (opinion, spec, slot) = specs
        .iter()
        .find_map(|&(opinion, spec)| Some((opinion, spec, spec.default()?)))?;
    Some((opinion, spec, slot, spec.type_name()?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::Span;
    use crate::test_scene::Scene;

    fn bare_prim(path: &str) -> Prim<'static> {
        Prim {
            path: PrimPath::from_text(path),
            parent: None,
            children: Vec::new(),
            type_name: "",
            schema_type: "",
            specifier: Specifier::Def,
            active: true,
            defined: true,
            is_abstract: false,
            instance: false,
            instance_proxy: false,
            kind: None,
            api_schemas: Box::default(),
            opinions: Vec::new().into(),
            maps: Vec::new().into(),
        }
    }

    /// A lone edit over nothing weaker gives what the full list-op arithmetic gives, for
    /// every kind of edit, with repeated items (left to the full arithmetic) or without.
    #[test]
    fn a_lone_list_edit_composes_as_the_full_arithmetic_does() {
        let kinds = [
            ListOpKind::Explicit,
            ListOpKind::Add,
            ListOpKind::Prepend,
            ListOpKind::Append,
            ListOpKind::Delete,
            ListOpKind::Reorder,
        ];
        let lists: [&[&str]; 4] = [&[], &["A"], &["A", "B", "C"], &["A", "B", "A"]];
        let layer = StackLayer {
            layer: LayerId(0),
            offset: LayerOffset::default(),
        };
        let mut shortened = 0;
        for kind in kinds {
            for list in lists {
                let items = list
                    .iter()
                    .map(|i| Spanned::new(i.to_string(), Span::default()));
                let edit = ListEdit {
                    kind,
                    items: items.collect(),
                    span: Span::default(),
                };
                let op = ListOp { edits: vec![edit] };
                let full = index::apply_list_op(&op, Vec::new(), layer, &|v: &String| v.clone());
                let full: Vec<&String> = full.iter().map(|s| &s.value).collect();
                if let Some(lone) = over_nothing(&op) {
                    assert_eq!(lone, full, "{kind:?} {list:?}");
                    shortened += 1;
                }
            }
        }
        // Every kind over every list of distinct items, and a delete or reorder over any.
        assert_eq!(shortened, 4 * 3 + 2 * 4);
    }

    /// A path whose hash an earlier path holds is still found, and so is the earlier one;
    /// a path that only shares a hash is not mistaken for the prim holding it.
    #[test]
    fn path_index_survives_hash_collisions() {
        let prims: Vec<Prim> = ["/A", "/B", "/C"].into_iter().map(bare_prim).collect();
        let mut index = PathIndex::empty();
        let insert = |index: &mut PathIndex, id: usize| {
            let hash = prims[id].path.hash();
            index.shards[path_shard(hash)].insert(&prims, hash, id);
        };
        insert(&mut index, 0);
        // `/B` and `/Unseen` collide with `/A`, as a crafted layer could make them.
        for path in ["/B", "/Unseen"] {
            let hash = path::text_hash(path);
            index.shards[path_shard(hash)].by_hash.insert(hash, 0);
        }
        insert(&mut index, 1);
        insert(&mut index, 2);
        assert_eq!(index.get(&prims, "/A"), Some(0));
        assert_eq!(index.get(&prims, "/B"), Some(1));
        assert_eq!(index.get(&prims, "/C"), Some(2));
        assert_eq!(index.get(&prims, "/Unseen"), None);
        assert_eq!(index.get(&prims, "/D"), None);
        let collided: usize = index.shards.iter().map(|t| t.collided.len()).sum();
        assert_eq!(collided, 1);
    }

    /// Built on threads, the index finds what the one-thread build finds, and a path two
    /// prims have (the budget can cut a stage mid-copy) finds the later one, wherever
    /// the ranges and tables part them.
    #[test]
    fn path_index_built_on_threads_is_the_one_thread_index() {
        let mut paths: Vec<String> = (0..300).map(|k| format!("/P{k}")).collect();
        paths.push("/P7".to_string());
        paths.push("/P250".to_string());
        let prims: Vec<Prim> = paths.iter().map(|p| bare_prim(p)).collect();
        let serial = PathIndex::of(&prims, 1);
        for threads in [2, 3, 7] {
            let threaded = PathIndex::of(&prims, threads);
            for path in paths.iter().map(String::as_str).chain(["/P300", "/"]) {
                assert_eq!(
                    threaded.get(&prims, path),
                    serial.get(&prims, path),
                    "{path}"
                );
            }
        }
        assert_eq!(serial.get(&prims, "/P7"), Some(300));
        assert_eq!(serial.get(&prims, "/P250"), Some(301));
        assert_eq!(serial.get(&prims, "/P8"), Some(8));
    }

    /// The prims the stage's cycle errors are filed at.
    fn cycle_prims<'s>(stage: &'s Stage) -> Vec<&'s str> {
        stage
            .errors
            .iter()
            .filter(|e| matches!(e.kind, CompositionErrorKind::Cycle { .. }))
            .map(|e| e.prim.as_str())
            .collect()
    }

    /// The stage prims the scene's composition errors are filed at, in report order.
    fn error_prims(scene: &Scene) -> Vec<String> {
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        stage.errors.iter().map(|e| e.prim.clone()).collect()
    }

    /// Composes `root.usda` of a scene; returns the errors with the text each span covers.
    fn errors(scene: &Scene) -> Vec<(CompositionErrorKind, String, String)> {
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        stage
            .errors
            .iter()
            .map(|e| {
                let layer = layers.get(e.origin.layer);
                let text = layer
                    .text
                    .get(e.origin.span.range())
                    .unwrap_or("")
                    .to_string();
                let file = layer
                    .path
                    .file_name()
                    .map(|f| f.to_string_lossy().to_string())
                    .unwrap_or_default();
                (e.kind.clone(), file, text)
            })
            .collect()
    }

    /// A cycle inside a referenced asset, met while building the ancestral index of the
    /// reference's target (`/Asset` in a0.usda, the parent of `/Asset/X`), belongs to the
    /// stage prim being composed: usd-core 26.11 reports this scene's only error as
    /// `Pcp.ErrorType_ArcCycle` at `/Set` (`Usd.Stage.Open(...).GetCompositionErrors()`,
    /// `rootSite.path`), not at the asset's own `/Asset`, which is no prim of this stage.
    #[test]
    fn cycle_in_a_target_ancestor_belongs_to_the_composed_prim() {
        let scene = Scene::new(
            "cycle-in-target-ancestor",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"Set\" (\n    references = @./a0.usda@</Asset/X>\n)\n{\n}\n",
                ),
                (
                    "a0.usda",
                    "#usda 1.0\ndef \"Asset\" (\n    references = </Rig>\n)\n{\n    def \"X\" {}\n}\ndef \"Rig\" (\n    references = </Asset>\n)\n{\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let cycles = cycle_prims(&stage);
        assert_eq!(cycles, ["/Set"]);
    }

    /// Child order as usd-core 26.11 traverses this scene: a prim of one spec takes its
    /// `reorder nameChildren` (the names it leaves out keep their place after the name
    /// they follow), a prim of two specs the weaker one's names first, then the stronger
    /// one's, then its order.
    #[test]
    fn children_follow_name_children_orders() {
        let scene = Scene::new(
            "name-children-order",
            &[
                (
                    "root.usda",
                    "#usda 1.0\n(\n    subLayers = [@./weak.usda@]\n)\n\
                     def \"P\"\n{\n    reorder nameChildren = [\"B\", \"C\"]\n\
                     def \"C\" {}\n    def \"A\" {}\n    def \"B\" {}\n}\n\
                     over \"Q\"\n{\n    reorder nameChildren = [\"Z\", \"X\"]\n    def \"X\" {}\n}\n",
                ),
                (
                    "weak.usda",
                    "#usda 1.0\ndef \"Q\"\n{\n    def \"Y\" {}\n    def \"Z\" {}\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let paths: Vec<String> = stage.prims.iter().map(|p| p.path.text()).collect();
        assert_eq!(
            paths,
            ["/Q", "/Q/Y", "/Q/Z", "/Q/X", "/P", "/P/B", "/P/C", "/P/A"]
        );
    }

    #[test]
    fn unresolved_asset_is_reported_once_at_the_reference() {
        let scene = Scene::new(
            "missing-asset",
            &[(
                "root.usda",
                "#usda 1.0\ndef \"A\" (\n    references = @missing.usda@\n)\n{\n    def \"B\" {}\n    def \"C\" {}\n}\n",
            )],
        );
        let errors = errors(&scene);
        assert_eq!(errors.len(), 1, "{errors:?}");
        let (kind, file, text) = &errors[0];
        assert!(matches!(
            kind,
            CompositionErrorKind::UnresolvedAsset { asset_path, arc: ArcKind::Reference }
                if asset_path == "missing.usda"
        ));
        assert_eq!(file, "root.usda");
        assert!(text.contains("@missing.usda@"), "span covers {text:?}");
    }

    /// Issue 3 (seed 51's `a1.usda` opened as the root, and 15 more assets of broken
    /// scenes): an asset that references its own file. The stage's layer stack is the
    /// root layer plus a session layer, so `@./root.usda@</Asset>` opens another layer
    /// stack (the file alone): `/Asset/B` gets the reference's `Xform` and its child `B`,
    /// and only there, where the other stack's `/Asset/B` references its own ancestor, is
    /// there a cycle. usd-core 26.11: `/Asset/B` is an `Xform`, `/Asset/B/B` has no type,
    /// one `ArcCycle` at `/Asset/B/B`.
    #[test]
    fn a_reference_to_the_root_layers_own_file_is_another_layer_stack() {
        let scene = Scene::new(
            "root-file-reference",
            &[(
                "root.usda",
                "#usda 1.0\ndef Xform \"Asset\"\n{\n    def \"B\" (\n        references = @./root.usda@</Asset>\n    )\n    {\n    }\n}\n",
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let types: Vec<(&str, &str)> = ["/Asset/B", "/Asset/B/B"]
            .iter()
            .map(|p| (*p, stage.prim(p).map_or("missing", |p| p.type_name)))
            .collect();
        assert_eq!(types, [("/Asset/B", "Xform"), ("/Asset/B/B", "")]);
        let cycles = cycle_prims(&stage);
        assert_eq!(cycles, ["/Asset/B/B"]);
    }

    /// `/Ghost/M` references `a1.usda`'s `/_acls`, which inherits `/_cls`: the implied inherit
    /// of `a0.usda`'s `/_cls` has no specs and is culled, kept while `root.usda`'s implied
    /// `/_cls` (with specs) has it as origin. Under `L/_lcls` the a1 class inherits `/_cls2`,
    /// implied below that culled node as `a0.usda`'s `/_cls2`, whose `L` is a CylinderLight.
    /// usd-core 26.11 keeps the culled node for its contributing child at
    /// `/Ghost/M/L/_lcls/L` (a CylinderLight), where no origin needs it any more.
    #[test]
    fn a_culled_ancestral_inherit_stays_for_its_contributing_child() {
        let scene = Scene::new(
            "culled-parent-kept",
            &[
                (
                    "root.usda",
                    "#usda 1.0\n\ndef \"Ghost\" (\n    prepend references = @./a0.usda@</Asset>\n)\n{\n}\n\nover \"_cls\"\n{\n    over \"L\"\n    {\n    }\n}\n",
                ),
                (
                    "a0.usda",
                    "#usda 1.0\n\ndef \"Asset\"\n{\n    def \"M\" (\n        prepend references = @./a1.usda@</_acls>\n    )\n    {\n    }\n}\n\nclass \"_cls2\"\n{\n    def CylinderLight \"L\"\n    {\n    }\n}\n",
                ),
                (
                    "a1.usda",
                    "#usda 1.0\n\nclass \"_cls\"\n{\n    def \"L\"\n    {\n        def \"_lcls\" (\n            prepend inherits = </_cls2>\n        )\n        {\n            def \"L\"\n            {\n            }\n        }\n    }\n}\n\ndef \"_acls\" (\n    prepend inherits = </_cls>\n)\n{\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let light = stage.prim("/Ghost/M/L/_lcls/L").map(|p| p.type_name);
        assert_eq!(light, Some("CylinderLight"));
    }

    /// usd-core 26.11 files an unresolved asset at the root of the graph being built: in the
    /// nested index of a reference's target (built for its ancestral opinions) that is the
    /// target prim. A cycle is filed at the outermost root, the stage prim.
    #[test]
    fn an_asset_missing_in_a_nested_index_is_reported_at_its_root() {
        let scene = Scene::new(
            "nested-index-errors",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"Set\" (\n    references = @a0.usda@</Asset/X>\n)\n{\n}\n",
                ),
                (
                    "a0.usda",
                    "#usda 1.0\ndef \"Asset\"\n{\n    def \"X\" (\n        references = [@missing.usda@, </Nope>, </Asset>]\n    )\n    {\n    }\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let mut prims: Vec<(&str, &str)> = stage
            .errors
            .iter()
            .map(|e| {
                let kind = match e.kind {
                    CompositionErrorKind::UnresolvedAsset { .. } => "asset",
                    CompositionErrorKind::UnresolvedPrim { .. } => "prim",
                    CompositionErrorKind::Cycle { .. } => "cycle",
                    _ => "other",
                };
                (kind, e.prim.as_str())
            })
            .collect();
        prims.sort();
        assert_eq!(
            prims,
            [("asset", "/Asset/X"), ("cycle", "/Set"), ("prim", "/Set")]
        );
    }

    /// `/A` and `/B` are instances of one prototype; usd-core 26.11 (one thread, root
    /// prims last first) composes it from `/B`, so the missing asset below it is filed
    /// at `/B/C` only, although `/A/C` comes first in the stage.
    #[test]
    fn a_problem_below_an_instance_is_reported_at_the_prototype_source() {
        let instance = "(\n    instanceable = true\n    references = @a.usda@</Asset>\n)\n{\n}\n";
        let root_text = format!("#usda 1.0\ndef \"A\" {instance}def \"B\" {instance}");
        let scene = Scene::new(
            "error-below-instance",
            &[
                ("root.usda", root_text.as_str()),
                (
                    "a.usda",
                    "#usda 1.0\ndef \"Asset\"\n{\n    def \"C\" (\n        references = @missing.usda@\n    )\n    {\n    }\n}\n",
                ),
            ],
        );
        let prims = error_prims(&scene);
        assert_eq!(prims, ["/B/C"]);
    }

    /// `/A/I` and `/B` both reference `/Rig`, and `/A/I` also has `/A`'s payload as an
    /// ancestral node. Pcp's `HasPayloads` counts only payloads authored at a node's own
    /// site while indexing the prim, so both instance keys hold `/Rig` alone (not its
    /// subtree's `/Base` too) and usd-core 26.11 gives them one prototype, composed from
    /// `/B`: the missing asset below it is filed at `/B/C`.
    #[test]
    fn an_ancestral_payload_leaves_an_instance_key_to_its_top_arcs() {
        let instance = "(\n    instanceable = true\n    references = @a.usda@</Rig>\n)\n{\n}\n";
        let root_text = format!(
            "#usda 1.0\ndef \"A\" (\n    payload = @a.usda@</Asset>\n)\n{{\n    def \"I\" {instance}}}\n\
             def \"B\" {instance}"
        );
        let scene = Scene::new(
            "ancestral-payload-key",
            &[
                ("root.usda", root_text.as_str()),
                (
                    "a.usda",
                    "#usda 1.0\ndef \"Asset\"\n{\n    def \"I\"\n    {\n    }\n}\n\
                     def \"Rig\" (\n    references = </Base>\n)\n{\n    def \"C\" (\n        references = @missing.usda@\n    )\n    {\n    }\n}\n\
                     def \"Base\"\n{\n}\n",
                ),
            ],
        );
        let prims = error_prims(&scene);
        assert_eq!(prims, ["/B/C"]);
    }

    /// `/A/I` (below `/A`'s payload of `a.usda`'s `/Asset`) and `/B` are instances
    /// whose one instanceable arc is the reference to `/Rig`, mapped to each instance
    /// through different arcs outside it. `PcpInstanceKey` compares an arc's type, site
    /// and time offset only, so usd-core 26.11 gives them one prototype, composed from
    /// `/B`: the missing asset below it is filed at `/B/C`.
    #[test]
    fn instance_keys_compare_arcs_not_their_maps() {
        let scene = Scene::new(
            "instance-key-maps",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"A\" (\n    payload = @a.usda@</Asset>\n)\n{\n}\n\
                     def \"B\" (\n    instanceable = true\n    references = @a.usda@</Rig>\n)\n{\n}\n",
                ),
                (
                    "a.usda",
                    "#usda 1.0\ndef \"Asset\"\n{\n    def \"I\" (\n        instanceable = true\n        references = </Rig>\n    )\n    {\n    }\n}\n\
                     def \"Rig\" (\n    references = </Base>\n)\n{\n    def \"C\" (\n        references = @missing.usda@\n    )\n    {\n    }\n}\n\
                     def \"Base\"\n{\n}\n",
                ),
            ],
        );
        let prims = error_prims(&scene);
        assert_eq!(prims, ["/B/C"]);
    }

    #[test]
    fn missing_target_prim_and_default_prim() {
        let scene = Scene::new(
            "missing-prim",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"A\" (\n    references = [@a.usda@</Nope>, @b.usda@]\n)\n{\n}\n",
                ),
                ("a.usda", "#usda 1.0\ndef \"Asset\" {}\n"),
                ("b.usda", "#usda 1.0\ndef \"Asset\" {}\n"),
            ],
        );
        let errors = errors(&scene);
        assert_eq!(errors.len(), 2, "{errors:?}");
        assert!(errors.iter().any(|(kind, _, text)| matches!(
            kind,
            CompositionErrorKind::UnresolvedPrim { target, .. } if target == "/Nope"
        ) && text.contains("</Nope>")));
        assert!(errors.iter().any(|(kind, _, text)| matches!(
            kind,
            CompositionErrorKind::NoDefaultPrim { asset_path } if asset_path == "b.usda"
        ) && text.contains("@b.usda@")));
    }

    /// usd-core 26.11 reports the reference cycle as "@root.usda@,@...session.usda@</A>
    /// references @a.usda@</X> which references @root.usda@</A> which CANNOT reference
    /// @a.usda@</X>": `@root.usda@` opens the root file's own layer stack (the stage's
    /// has the session layer too), so the arc that closes the cycle is `root.usda`'s
    /// reference as met the second time, not `a.usda`'s.
    #[test]
    fn reference_and_inherit_cycles() {
        let scene = Scene::new(
            "cycles",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"A\" (\n    references = @a.usda@</X>\n)\n{\n}\n\
                     def \"B\" (\n    inherits = </C>\n)\n{\n}\n\
                     class \"C\" (\n    inherits = </B>\n)\n{\n}\n",
                ),
                (
                    "a.usda",
                    "#usda 1.0\ndef \"X\" (\n    references = @root.usda@</A>\n)\n{\n}\n",
                ),
            ],
        );
        let errors = errors(&scene);
        let cycles: Vec<_> = errors
            .iter()
            .filter(|(kind, _, _)| matches!(kind, CompositionErrorKind::Cycle { .. }))
            .collect();
        assert!(
            cycles
                .iter()
                .any(|(_, file, text)| file == "root.usda" && text.contains("@a.usda@</X>")),
            "{errors:?}"
        );
        assert!(
            cycles.iter().any(|(kind, _, _)| matches!(
                kind,
                CompositionErrorKind::Cycle {
                    arc: ArcKind::Inherit,
                    ..
                }
            )),
            "{errors:?}"
        );
        // Each authored location is reported once, however many prims reach it.
        let mut seen = std::collections::HashSet::new();
        assert!(errors.iter().all(|e| seen.insert(format!("{e:?}"))));
    }

    #[test]
    fn invalid_variant_selection_names_the_selection() {
        let scene = Scene::new(
            "variant",
            &[(
                "root.usda",
                "#usda 1.0\ndef \"A\" (\n    variants = {\n        string shade = \"purple\"\n    }\n    prepend variantSets = \"shade\"\n)\n{\n    variantSet \"shade\" = {\n        \"red\" {\n        }\n    }\n    def \"B\" {}\n}\n",
            )],
        );
        let errors = errors(&scene);
        assert_eq!(errors.len(), 1, "{errors:?}");
        let (kind, _, text) = &errors[0];
        assert!(matches!(
            kind,
            CompositionErrorKind::InvalidVariantSelection { set, selection }
                if set == "shade" && selection == "purple"
        ));
        assert!(text.contains("purple"), "span covers {text:?}");
    }

    #[test]
    fn sublayer_problems_point_at_the_sublayer_path() {
        let scene = Scene::new(
            "sublayers",
            &[
                (
                    "root.usda",
                    "#usda 1.0\n(\n    subLayers = [@gone.usda@, @sub.usda@]\n)\ndef \"A\" {}\n",
                ),
                (
                    "sub.usda",
                    "#usda 1.0\n(\n    subLayers = [@root.usda@]\n)\n",
                ),
            ],
        );
        let errors = errors(&scene);
        assert_eq!(errors.len(), 2, "{errors:?}");
        assert!(errors.iter().any(|(kind, file, text)| matches!(
            kind,
            CompositionErrorKind::Sublayer {
                problem: layers::SublayerProblem::Unresolved,
                ..
            }
        ) && file == "root.usda"
            && text.contains("gone.usda")));
        assert!(errors.iter().any(|(kind, file, text)| matches!(
            kind,
            CompositionErrorKind::Sublayer {
                problem: layers::SublayerProblem::Cycle,
                ..
            }
        ) && file == "sub.usda"
            && text.contains("root.usda")));
    }

    #[test]
    fn runaway_namespace_stops_with_one_capacity_error() {
        // /A/B references /A: a cycle Pcp reports; composition must still end.
        let scene = Scene::new(
            "runaway",
            &[(
                "root.usda",
                "#usda 1.0\ndef \"A\"\n{\n    def \"B\" (\n        references = </A>\n    )\n    {\n    }\n}\n",
            )],
        );
        let errors = errors(&scene);
        assert!(
            errors
                .iter()
                .all(|(kind, _, _)| matches!(kind, CompositionErrorKind::Cycle { .. })),
            "{errors:?}"
        );
        assert_eq!(errors.len(), 1, "{errors:?}");
    }

    /// A scene whose indexing work multiplies: each root prim references a chain of
    /// layers in which every prim references two prims of the next layer, so each index
    /// holds 2^(LEVELS+1) - 1 nodes. No index is near [`index::MAX_NODES`] and there is
    /// no cycle; only the stage-wide budget can stop it.
    fn doubling_scene(roots: usize) -> Scene {
        let mut root = String::from("#usda 1.0\n");
        for i in 0..roots {
            root.push_str(&format!(
                "def \"P{i}\" (\n    references = @./l0.usda@</R0>\n)\n{{\n}}\n"
            ));
        }
        doubling_with_root(&format!("doubling-{roots}"), root)
    }

    /// A scene of `root` and the layers `l0.usda`..`l7.usda`, in which each level's two
    /// prims reference both prims of the next level: an index that references `l0.usda`'s
    /// `/R0` holds 511 nodes.
    fn doubling_with_root(name: &str, root: String) -> Scene {
        const LEVELS: usize = 8;
        let mut files = vec![("root.usda".to_string(), root)];
        for level in 0..LEVELS {
            let mut text = String::from("#usda 1.0\n");
            for r in 0..2 {
                let next = level + 1;
                if next == LEVELS {
                    text.push_str(&format!("def \"R{r}\"\n{{\n}}\n"));
                } else {
                    text.push_str(&format!(
                        "def \"R{r}\" (\n    references = [@./l{next}.usda@</R0>, @./l{next}.usda@</R1>]\n)\n{{\n}}\n"
                    ));
                }
            }
            files.push((format!("l{level}.usda"), text));
        }
        let borrowed: Vec<(&str, &str)> = files
            .iter()
            .map(|(name, text)| (name.as_str(), text.as_str()))
            .collect();
        Scene::new(name, &borrowed)
    }

    /// One layer in which each of `levels` pairs of classes references both classes of
    /// the next pair, and `/Key` references the first pair: `/Key`'s index holds
    /// 2^(levels+1) - 1 nodes.
    fn doubling_layer(levels: usize) -> Scene {
        let mut text = String::from("#usda 1.0\n");
        for level in 0..levels {
            for r in ["a", "b"] {
                let refs = if level + 1 == levels {
                    String::new()
                } else {
                    format!(
                        " (\n    references = [</L{n}a>, </L{n}b>]\n)",
                        n = level + 1
                    )
                };
                text.push_str(&format!("class \"L{level}{r}\"{refs}\n{{\n}}\n"));
            }
        }
        text.push_str("def \"Key\" (\n    references = [</L0a>, </L0b>]\n)\n{\n}\n");
        Scene::new(&format!("doubling-layer-{levels}"), &[("root.usda", &text)])
    }

    /// usd-core 26.11 composes an index of 2^16 - 1 nodes and reports one
    /// `PcpErrorType_IndexCapacityExceeded` for a prim whose index would be larger
    /// (checked with `pxr` on these layers): so does luxlint, once per index.
    #[test]
    fn index_capacity_is_usd_cores() {
        assert!(errors(&doubling_layer(15)).is_empty());
        let errors = errors(&doubling_layer(16));
        assert_eq!(errors.len(), 1, "{errors:?}");
        let (kind, file, text) = &errors[0];
        assert_eq!(*kind, CompositionErrorKind::CapacityExceeded);
        assert_eq!(file, "root.usda");
        assert!(text.starts_with("</L"), "the span is a reference: {text:?}");
    }

    /// A plain hierarchy takes no budget: none at all composes it whole. One whose indexes
    /// are built (each level authors a variant set) but add no arc costs a unit a level,
    /// and is cut when the budget runs out, with an error at a prim (no arc to blame), not
    /// silently; and a layer's
    /// authored prims raise the budget to compose them: a chain of 5,000 (12.5 * 10^6
    /// units of depth) gets four times that.
    #[test]
    fn deep_plain_hierarchies_get_the_budget_they_author() {
        // Composition recurses per level: on the stack the CLI gives its workers, as a
        // debug build's frames overflow a test thread's 2 MiB at 300 levels.
        std::thread::Builder::new()
            .stack_size(crate::lint::WORKER_STACK_BYTES)
            .spawn(deep_plain_hierarchies_on_a_worker_stack)
            .expect("a thread")
            .join()
            .expect("no panic");
    }

    fn deep_plain_hierarchies_on_a_worker_stack() {
        let levels = |depth: usize, level: &str| {
            let mut text = String::from("#usda 1.0\n");
            text.push_str(&level.repeat(depth));
            text.push_str(&"}\n".repeat(depth));
            text
        };
        let chain = |depth: usize| levels(depth, "def \"P\"\n{\n");
        let scene = Scene::new("deep-plain-free", &[("root.usda", &chain(300))]);
        let (layers, root) = scene.load();
        let stage = Stage::compose_with(Indexer::new(&layers, root).with_work_budget(0));
        assert_eq!(stage.prims.len(), 300);
        assert!(stage.errors.is_empty(), "{:?}", stage.errors);
        let built = levels(300, "def \"P\" (\n    prepend variantSets = \"v\"\n)\n{\n");
        let scene = Scene::new("deep-plain-cut", &[("root.usda", &built)]);
        let (layers, root) = scene.load();
        let stage = Stage::compose_with(Indexer::new(&layers, root).with_work_budget(100));
        assert!(stage.prims.len() < 300, "cut: {}", stage.prims.len());
        let [error] = stage.errors.as_slice() else {
            panic!("one error: {:?}", stage.errors);
        };
        assert_eq!(error.kind, CompositionErrorKind::CapacityExceeded);
        let text = &layers.get(error.origin.layer).text[error.origin.span.range()];
        assert!(text.starts_with("def \"P\""), "at a prim: {text:?}");
        let scene = Scene::new("deep-plain-budget", &[("root.usda", &chain(5_000))]);
        let (layers, root) = scene.load();
        let indexer = Indexer::new(&layers, root);
        assert_eq!(indexer.work_budget(), 4 * 5_000 * 5_001 / 2);
        let scene = Scene::new("shallow-budget", &[("root.usda", &chain(10))]);
        let (layers, root) = scene.load();
        let indexer = Indexer::new(&layers, root);
        assert_eq!(indexer.work_budget(), index::STAGE_WORK_BUDGET);
    }

    #[test]
    fn stage_work_budget_stops_composition_with_one_capacity_error() {
        const ROOTS: usize = 200;
        let scene = doubling_scene(ROOTS);
        let (layers, root) = scene.load();
        let full = Stage::compose(&layers, root);
        assert!(full.errors.is_empty(), "{:?}", full.errors);
        assert_eq!(
            full.prims.len(),
            ROOTS,
            "the default budget composes every prim"
        );

        // Each index here takes 511 node units (depth 1): about 20 prims fit.
        let budget = 10_000;
        let stage = Stage::compose_with(Indexer::new(&layers, root).with_work_budget(budget));
        let composed = stage.prims.len();
        assert!(
            (1..ROOTS / 2).contains(&composed),
            "the budget stops composition early: {composed} prims"
        );
        assert!(
            stage.prim("/P0").is_some(),
            "prims before the budget ran out stay"
        );
        assert!(stage.prim(&format!("/P{}", ROOTS - 1)).is_none());
        let [error] = stage.errors.as_slice() else {
            panic!("one error: {:?}", stage.errors);
        };
        assert_eq!(error.kind, CompositionErrorKind::CapacityExceeded);
        let layer = layers.get(error.origin.layer);
        let text = &layer.text[error.origin.span.range()];
        assert!(text.contains(".usda@</R"), "the span is an arc's: {text:?}");
    }

    /// Issue 3: the budget counts work inside the build it is spent in. Placing each new
    /// node compares it with its siblings, so one index of `k` arcs on one prim costs
    /// k^2/2 before its build ends (random scenes added 10^4 siblings to one node for
    /// minutes, the budget counting them only when the build was done). Measured in
    /// nodes, not time: under a budget of 5,000 the prim's 300 references stop near 100.
    #[test]
    fn sibling_placement_counts_toward_the_budget_inside_one_build() {
        const ARCS: usize = 300;
        let targets: Vec<String> = (0..ARCS).map(|i| format!("</R{i}>")).collect();
        let mut root = format!(
            "#usda 1.0\ndef \"P\" (\n    references = [{}]\n)\n{{\n}}\n",
            targets.join(", ")
        );
        for i in 0..ARCS {
            root.push_str(&format!("def \"R{i}\"\n{{\n}}\n"));
        }
        let scene = Scene::new("sibling-placement-budget", &[("root.usda", &root)]);
        let (layers, root) = scene.load();
        let index_of_p = |budget: u64| {
            let mut indexer = Indexer::new(&layers, root).with_work_budget(budget);
            let pseudo_root = indexer.pseudo_root_index();
            let index = indexer.compute_prim_index("/P", &pseudo_root);
            (index.nodes.len(), indexer.errors)
        };
        let (nodes, errors) = index_of_p(index::STAGE_WORK_BUDGET);
        assert_eq!(nodes, ARCS + 1, "the default budget takes every reference");
        assert!(errors.is_empty(), "{errors:?}");
        let (nodes, errors) = index_of_p(5_000);
        assert!(
            (50..150).contains(&nodes),
            "the budget stops the build near 100 references: {nodes} nodes"
        );
        let [error] = errors.as_slice() else {
            panic!("one error: {errors:?}");
        };
        assert_eq!(error.kind, CompositionErrorKind::CapacityExceeded);
    }

    /// Issue 3: every variant arc retries each variant set that found no selection, and
    /// each retry searches the whole index for one, so the searches count toward the
    /// budget: 100 sets without a selection retried after each of 30 selected variants
    /// search an index of up to 31 nodes 3,000 times. Under a budget of 10,000 (the
    /// nodes and their placing take about 500) the build stops before every variant.
    #[test]
    fn variant_selection_searches_count_toward_the_budget() {
        const UNSELECTED: usize = 100;
        const SELECTED: usize = 30;
        let names: Vec<String> = (0..UNSELECTED + SELECTED)
            .map(|i| format!("\"v{i}\""))
            .collect();
        let selections: Vec<String> = (UNSELECTED..UNSELECTED + SELECTED)
            .map(|i| format!("string v{i} = \"x\""))
            .collect();
        let sets: Vec<String> = (0..UNSELECTED + SELECTED)
            .map(|i| {
                format!("    variantSet \"v{i}\" = {{\n        \"x\" {{\n        }}\n    }}\n")
            })
            .collect();
        let root = format!(
            "#usda 1.0\ndef \"P\" (\n    variantSets = [{}]\n    variants = {{\n{}\n}}\n)\n{{\n{}}}\n",
            names.join(", "),
            selections.join("\n"),
            sets.concat()
        );
        let scene = Scene::new("variant-search-budget", &[("root.usda", &root)]);
        let (layers, root) = scene.load();
        let index_of_p = |budget: u64| {
            let mut indexer = Indexer::new(&layers, root).with_work_budget(budget);
            let pseudo_root = indexer.pseudo_root_index();
            let index = indexer.compute_prim_index("/P", &pseudo_root);
            (index.nodes.len(), indexer.work(), indexer.errors)
        };
        let (nodes, _, errors) = index_of_p(index::STAGE_WORK_BUDGET);
        assert_eq!(
            nodes,
            SELECTED + 1,
            "the default budget takes every variant"
        );
        assert!(errors.is_empty(), "{errors:?}");
        let (nodes, work, errors) = index_of_p(10_000);
        assert!(
            nodes < SELECTED,
            "the budget stops the build before every variant: {nodes} nodes"
        );
        // Once it is out the build stops: the retries left would search on.
        assert!(work < 10_100, "work stops at the budget: {work}");
        let [error] = errors.as_slice() else {
            panic!("one error: {errors:?}");
        };
        assert_eq!(error.kind, CompositionErrorKind::CapacityExceeded);
    }

    /// Issue 3, minimized from seed 756 of `tools/compose_fuzz.py` (usd-core 26.11 does
    /// not finish composing it in 30 s): the variant's specializes arc is implied to the
    /// root again and again, each time one more node among the root's children. Every
    /// node costs its placing and the implied class walk's scans of the root's children,
    /// so the build stops at the budget (the default one in well under a second) with one
    /// runaway error at an arc; measured in nodes, not time.
    #[test]
    fn implied_specializes_that_keep_adding_root_nodes_stop_at_the_budget() {
        let scene = Scene::new(
            "implied-specializes-runaway",
            &[(
                "root.usda",
                r#"#usda 1.0
class "_cls" (
    inherits = </_cls2>
)
{
}

class "_acls" (
    references = </_cls>
    variantSets = ["shade"]
    variants = {
        string shade = "blue"
    }
)
{
    variantSet "shade" = {
        "blue" (
            specializes = </_cls2>
        )
        {
        }
    }
}
"#,
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let [error] = stage.errors.as_slice() else {
            panic!("one error: {:?}", stage.errors);
        };
        assert_eq!(error.kind, CompositionErrorKind::CapacityExceeded);
        assert_eq!(error.prim, "/_acls");
        let text = &layers.get(error.origin.layer).text[error.origin.span.range()];
        assert!(
            text.starts_with("</_cls2>"),
            "the span is an arc's: {text:?}"
        );

        let mut indexer = Indexer::new(&layers, root).with_work_budget(200_000);
        let pseudo_root = indexer.pseudo_root_index();
        let index = indexer.compute_prim_index("/_acls", &pseudo_root);
        let nodes = index.nodes.len();

        assert!(
            (250..500).contains(&nodes),
            "placing and scans stop the build near 370 nodes: {nodes}"
        );
    }

    /// Issue 3, minimized from seed 682 of `tools/compose_fuzz.py` (also 421, 783, 789,
    /// 927 and nine all-arcs seeds): `/Set` is an instance of `a0.usda`'s `/Rig`, whose
    /// `/Rig/B/L` inherits `/Rig/_lcls`. The inherit is implied back to the root layer
    /// stack as `/Set/_lcls`, and its ancestral rebuild of `/Set` skips the reference
    /// (the site is already in the index), so that rebuild alone does not look like an
    /// instance; Pcp asks the stage, and `/Set` is one, so the implied class stays inert
    /// under the instance. Expected types are usd-core 26.11's `UsdPrim.GetTypeName()`:
    /// `/Set/B/L` has none (the root layer's `over Scope "_lcls"` does not reach an
    /// instance proxy), `/Plain/B/L`, the same without `instanceable`, is a `Scope`.
    #[test]
    fn implied_class_below_an_instance_stays_inert() {
        let scene = Scene::new(
            "implied-class-under-instance",
            &[
                (
                    "root.usda",
                    r#"#usda 1.0
def "Set" (
    instanceable = true
    references = @./a0.usda@</Rig>
)
{
    over Scope "_lcls"
    {
    }
}
def "Plain" (
    references = @./a0.usda@</Rig>
)
{
    over Scope "_lcls"
    {
    }
}
"#,
                ),
                (
                    "a0.usda",
                    r#"#usda 1.0
def "Rig"
{
    def "B"
    {
        def "L" (
            inherits = </Rig/_lcls>
        )
        {
        }
    }
    class "_lcls"
    {
    }
}
"#,
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let type_of = |path: &str| {
            stage
                .prim(path)
                .unwrap_or_else(|| panic!("usd-core has {path}"))
                .type_name
        };
        assert!(stage.prim("/Set/B/L").is_some_and(|p| p.instance_proxy));
        assert_eq!(type_of("/Set/B/L"), "");
        assert_eq!(type_of("/Plain/B/L"), "Scope");
    }

    /// Issue 3 (16 all-arcs seeds, e.g. 594: `/World/M` specializes the class
    /// `/Set/_lcls`, and its ancestral specialize holds `def "M"`): a `class` reached
    /// through a direct inherit yields to a weaker `def`, one reached through a
    /// specialize does not (specializes compose in plain strength order). Expected
    /// specifiers are usd-core 26.11's `UsdPrim.GetSpecifier()` on this layer.
    #[test]
    fn class_under_a_specialize_does_not_yield_to_def() {
        let scene = Scene::new(
            "specifier-specializes",
            &[(
                "root.usda",
                r#"#usda 1.0
def "D" {}
class "C" {}
class "CRefD" ( references = </D> ) {}
class "CInhD" ( inherits = </D> ) {}
over "SpecCThenD" ( specializes = [</C>, </D>] ) {}
over "SpecDThenC" ( specializes = [</D>, </C>] ) {}
over "SpecCRefD" ( specializes = </CRefD> ) {}
over "SpecCInhD" ( specializes = </CInhD> ) {}
over "InhCRefD" ( inherits = </CRefD> ) {}
over "InhCSpecD" (
    inherits = </C>
    specializes = </D>
) {}
over "InhCThenD" ( inherits = [</C>, </D>] ) {}
over "RefCThenD" ( references = [</C>, </D>] ) {}
"#,
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let specifier = |path: &str| stage.prim(path).expect("composed").specifier;
        for (path, expected) in [
            ("/SpecCThenD", Specifier::Class),
            ("/SpecDThenC", Specifier::Def),
            ("/SpecCRefD", Specifier::Class),
            ("/SpecCInhD", Specifier::Class),
            ("/InhCRefD", Specifier::Def),
            ("/InhCSpecD", Specifier::Def),
            ("/InhCThenD", Specifier::Def),
            ("/RefCThenD", Specifier::Class),
        ] {
            assert_eq!(specifier(path), expected, "{path}");
        }
    }

    /// Issue 3 (seeds 171, 843, 919, 1439): instances with equal instance keys share
    /// one prototype, composed from the instance usd-core registers first, and their
    /// proxies all show it. `/Set_1/G` and `/Set_2/G` both reference `asset.usda`'s
    /// `/Asset` (equal keys), but only `set_2.usda` overrides the asset's local class
    /// `_lcls` that `Prop` inherits. usd-core 26.11 (`Usd.Stage.Open`, one thread as
    /// `PXR_WORK_THREAD_LIMIT=1` and in 3 of 3 runs on two) composes the prototype from
    /// the instance under the last root prim (`UsdPrim._GetSourcePrimIndex()`), not the
    /// first by path: with `Set_2` last both `Prop`s have `ShadowAPI`, with `Set_1` last
    /// neither does.
    #[test]
    fn instances_with_equal_keys_show_one_source() {
        let set = |override_class: &str| {
            format!(
                r#"#usda 1.0
def Xform "Set"
{{
    def Xform "G" (
        instanceable = true
        references = @asset.usda@</Asset>
    )
    {{
{override_class}    }}
}}
"#
            )
        };
        let set_1 = set("");
        let set_2 = set(
            "        over \"_lcls\" (\n            prepend apiSchemas = [\"ShadowAPI\"]\n        )\n        {\n        }\n",
        );
        let asset = r#"#usda 1.0
def Xform "Asset"
{
    def Xform "Prop" (
        inherits = </Asset/_lcls>
    )
    {
    }

    class "_lcls"
    {
    }
}
"#;
        for (last, expected) in [("Set_2", vec!["ShadowAPI"]), ("Set_1", vec![])] {
            let first = if last == "Set_2" { "Set_1" } else { "Set_2" };
            let root = format!(
                "#usda 1.0\ndef Xform \"{first}\" (\n    references = @{}.usda@</Set>\n)\n{{\n}}\n\n\
                 def Xform \"{last}\" (\n    references = @{}.usda@</Set>\n)\n{{\n}}\n",
                first.to_lowercase(),
                last.to_lowercase()
            );
            let scene = Scene::new(
                &format!("shared-prototype-{last}"),
                &[
                    ("root.usda", root.as_str()),
                    ("set_1.usda", set_1.as_str()),
                    ("set_2.usda", set_2.as_str()),
                    ("asset.usda", asset),
                ],
            );
            let (layers, root) = scene.load();
            let stage = Stage::compose(&layers, root);
            for set in ["/Set_1", "/Set_2"] {
                let path = format!("{set}/G/Prop");
                let prim = stage
                    .prim(&path)
                    .unwrap_or_else(|| panic!("usd-core has {path}"));
                assert!(prim.instance_proxy, "{path}");
                assert_eq!(*prim.api_schemas, expected, "{path} with {last} last");
                assert_eq!(
                    prim.parent.map(|p| stage.prims[p].path.as_str()),
                    Some(&*format!("{set}/G"))
                );
            }
        }
    }

    /// A copy of a prototype's prim shares its source's maps, moved to the copy's path
    /// only when a target is mapped: `/A` and `/B` share `/Proto`'s prototype (composed
    /// from `/B`, the last), and each `Light`'s filter is its own instance's `F`, as
    /// usd-core's instance proxies show it.
    #[test]
    fn a_copied_prims_targets_map_to_the_copys_path() {
        let root = "#usda 1.0\ndef \"Proto\"\n{\n    def \"Light\"\n    {\n        rel light:filters = </Proto/F>\n    }\n    def \"F\"\n    {\n    }\n}\n\
                    def \"A\" (\n    instanceable = true\n    references = </Proto>\n)\n{\n}\n\
                    def \"B\" (\n    instanceable = true\n    references = </Proto>\n)\n{\n}\n";
        let scene = Scene::new("copied-targets", &[("root.usda", root)]);
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        for instance in ["/A", "/B"] {
            let light = stage.prim(&format!("{instance}/Light")).expect("a proxy");
            let filters = stage.property(light, "light:filters").expect("the rel");
            assert_eq!(stage.targets(light, &filters), [format!("{instance}/F")]);
        }
    }

    /// Issue 3 (seed 3591's `assets/a0.usda`, where the subtree of such an instance ran
    /// away and used up the budget): usd-core composes no child of an instance whose
    /// prototype another instance gives. `/A/G` and `/Z/G` reference one asset (equal
    /// keys), and `a.usda` overrides the asset's class `_lcls` that `Child` inherits with
    /// fifty children of 511-node indexes. usd-core 26.11 composes the prototype from
    /// `/Z/G` (under the last root prim), so its stage is the eight prims below, with no
    /// `P` child; with `/A` last, `Child` has the fifty on both. A budget that would not
    /// cover them composes the stage whole.
    #[test]
    fn an_instance_whose_prototype_is_another_s_composes_no_children() {
        let mut a = String::from(
            "#usda 1.0\ndef \"Set\"\n{\n    def \"G\" (\n        instanceable = true\n        \
             references = @asset.usda@</Asset>\n    )\n    {\n        over \"_lcls\"\n        {\n",
        );
        for i in 0..50 {
            a.push_str(&format!(
                "            def \"P{i}\" (\n                references = @./l0.usda@</R0>\n            )\n            {{\n            }}\n"
            ));
        }
        a.push_str("        }\n    }\n}\n");
        let root = "#usda 1.0\ndef \"A\" (\n    references = @a.usda@</Set>\n)\n{\n}\n\n\
                    def \"Z\" (\n    references = @z.usda@</Set>\n)\n{\n}\n";
        let scene = doubling_with_root("copy-instance-children", root.to_string());
        for (name, text) in [
            ("a.usda", a.as_str()),
            (
                "z.usda",
                "#usda 1.0\ndef \"Set\"\n{\n    def \"G\" (\n        instanceable = true\n        \
                 references = @asset.usda@</Asset>\n    )\n    {\n    }\n}\n",
            ),
            (
                "asset.usda",
                "#usda 1.0\ndef \"Asset\"\n{\n    def \"Child\" (\n        inherits = </Asset/_lcls>\n    )\n    \
                 {\n    }\n\n    class \"_lcls\"\n    {\n    }\n}\n",
            ),
        ] {
            std::fs::write(scene.0.join(name), text).expect("write a layer");
        }
        let (layers, root) = scene.load();
        // The fifty indexes below `/A/G/Child` would take about 26,000 units.
        let stage = Stage::compose_with(Indexer::new(&layers, root).with_work_budget(10_000));
        let paths: Vec<&str> = stage.prims.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "/A",
                "/A/G",
                "/A/G/Child",
                "/A/G/_lcls",
                "/Z",
                "/Z/G",
                "/Z/G/Child",
                "/Z/G/_lcls"
            ]
        );
        assert!(stage.errors.is_empty(), "{:?}", stage.errors);
    }

    /// Issue 3, minimized from seed 501 of `tools/compose_fuzz.py --no-specializes`: an
    /// inherit authored inside a variant (`/Set{shade=red}L` inherits `/Set/_lcls`)
    /// targets the variant-free class `/Set/_lcls`, so the class implied back to `/Set/L`
    /// is that same site and stays an inert placeholder (in seed 501 its subtree picked
    /// a wrong `lod` selection under the instance `/Set`). An implied class still keeps
    /// the variant: `/Lib/L`'s inherit, reached through `/World{shade=green}`'s reference,
    /// lands on `/World{shade=green}_lcls`. The expected graphs are usd-core 26.11's
    /// (`tools/prim_index_dump.py` on this scene, the same line format), the types its
    /// `UsdPrim.GetTypeName()`.
    #[test]
    fn inherit_authored_in_a_variant_targets_the_variant_free_class() {
        let scene = Scene::new(
            "inherit-in-variant",
            &[(
                "root.usda",
                r#"#usda 1.0
def "Set" (
    variants = {
        string shade = "red"
    }
    prepend variantSets = "shade"
)
{
    class Scope "_lcls"
    {
    }
    variantSet "shade" = {
        "red" {
            def "L" (
                inherits = </Set/_lcls>
            )
            {
            }
        }
    }
}
def "World" (
    variants = {
        string shade = "green"
    }
    prepend variantSets = "shade"
)
{
    variantSet "shade" = {
        "green" (
            references = </Lib>
        )
        {
            class Cube "_lcls"
            {
            }
        }
    }
}
def "Lib"
{
    def "L" (
        inherits = </Lib/_lcls>
    )
    {
    }
    class "_lcls"
    {
    }
}
"#,
            )],
        );
        let root = scene.0.join("root.usda");
        let graphs = crate::dump::prim_index_graphs(&root, &["/Set/L".into(), "/World/L".into()])
            .expect("the scene composes");
        let expected = "\
# /Set/L
root root.usda /Set/L ns=0 sib=0 r=0
  inherit root.usda /Set/_lcls ns=2 sib=0 r=1 inert specs
  variant root.usda /Set{shade=red}L ns=1 sib=0 r=0 ancestor specs
    inherit root.usda /Set/_lcls ns=2 sib=0 r=0 specs
# /World/L
root root.usda /World/L ns=0 sib=0 r=0
  inherit root.usda /World/_lcls ns=2 sib=0 r=0
  variant root.usda /World{shade=green}L ns=1 sib=0 r=0 ancestor
    inherit root.usda /World{shade=green}_lcls ns=2 sib=0 r=0 specs
    reference root.usda /Lib/L ns=1 sib=0 r=0 ancestor specs
      inherit root.usda /Lib/_lcls ns=2 sib=0 r=0 specs
";
        assert_eq!(graphs, expected);
        let mut layers = LayerSet::default();
        let root = layers.load_closure(&root).expect("the root layer loads");
        let stage = Stage::compose(&layers, root);
        let type_of = |path: &str| stage.prim(path).map(|p| p.type_name);
        assert_eq!(type_of("/Set/L"), Some("Scope"));
        assert_eq!(type_of("/World/L"), Some("Cube"));
    }

    /// Issue 3, minimized from seed 1451 of `tools/compose_fuzz.py`: `/Class` inherits
    /// `/Base`, `/Base` inherits `/Rig/_lcls`, `/Rig` references `/Asset` in `a1.usda`,
    /// and `/Asset` specializes `/Class` again, so `/Class/L` reaches
    /// `/Class/_lcls/L`, `/Class/_lcls/_lcls/L`, ... Pcp's prefix cycle test never fires
    /// because the trailing `L` keeps the paths apart; usd-core 26.11 loops on `/Class/L`
    /// and `/World` (opening the stage masked to either never returns). Masked to `/Rig`
    /// and `/Base` it answers with the prims asserted below. Composition must end with
    /// one capacity error at an arc that re-enters the chain.
    #[test]
    fn class_chain_reentering_below_itself_stops_with_a_capacity_error() {
        let scene = Scene::new(
            "reentering-classes",
            &[
                (
                    "root.usda",
                    r#"#usda 1.0
def "World" (
    references = @a1.usda@</Entry>
)
{
}
def "Rig" (
    references = @a1.usda@
)
{
}
class "Base" (
    inherits = </Rig/_lcls>
)
{
}
class "Class" (
    inherits = </Base>
)
{
    over "L"
    {
    }
}
"#,
                ),
                (
                    "a1.usda",
                    r#"#usda 1.0
(
    defaultPrim = "Asset"
)
def "Asset" (
    specializes = </Class>
)
{
    class "_lcls"
    {
        over "L" (
            specializes = </Class>
        )
        {
        }
    }
}
def "Entry"
{
    def "B" (
        specializes = </Class>
    )
    {
    }
}
"#,
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        for path in [
            "/Rig",
            "/Rig/L",
            "/Rig/_lcls",
            "/Rig/_lcls/L",
            "/Rig/_lcls/L/L",
            "/Base",
            "/Base/L",
            "/Base/L/L",
        ] {
            assert!(stage.prim(path).is_some(), "usd-core has {path}");
        }
        // Authored specs put these on the stage whatever the runaway chain holds.
        for path in ["/World/B/L", "/Class/L"] {
            assert!(stage.prim(path).is_some(), "{path} is authored");
        }
        let capacity: Vec<_> = errors(&scene)
            .into_iter()
            .filter(|(kind, _, _)| *kind == CompositionErrorKind::CapacityExceeded)
            .collect();
        // Which arc of the loop reaches the depth limit first depends on the order the
        // chain is explored in (usd-core has no answer): either re-entry point.
        assert_eq!(capacity.len(), 1, "{capacity:?}");
        let (_, file, text) = &capacity[0];
        assert!(
            (file == "root.usda" && text == "</Rig/_lcls>")
                || (file == "a1.usda" && text == "</Class>"),
            "{capacity:?}"
        );
    }

    /// Composes `root.usda` of a scene; returns each prim's path with its abstract flag.
    fn abstract_flags(scene: &Scene) -> Vec<(String, bool)> {
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        stage
            .prims
            .iter()
            .map(|p| (p.path.to_string(), p.is_abstract))
            .collect()
    }

    /// A `class` spec counts in plain strength order unless a direct inherit or any
    /// specialize brought it in. Expected flags are usd-core 26.11's `UsdPrim.IsAbstract()`
    /// on this scene: `/Direct` (class `/C` through a direct inherit, weaker def `/D`) is
    /// not abstract; `/P/Ch` (class through `/P`'s ancestral inherit) and `/U/Ch` (class
    /// through an ancestral inherit and a reference below it) are; `/S/Ch` (class through
    /// an ancestral specialize) is not.
    #[test]
    fn class_specifier_through_ancestral_inherit_is_not_weakened() {
        let scene = Scene::new(
            "ancestral-class",
            &[(
                "root.usda",
                r#"#usda 1.0
over "Direct" (
    inherits = </I>
    references = </D>
)
{
}
class "C" {}
def "D" {}
over "I" (
    references = </C>
)
{
}
def "P" (
    inherits = </PC>
)
{
    over "Ch" (
        references = </D>
    )
    {
    }
}
class "PC"
{
    class "Ch" {}
}
def "S" (
    specializes = </PC>
)
{
    over "Ch" (
        references = </D>
    )
    {
    }
}
def "U" (
    inherits = </UC>
)
{
    over "Ch" (
        references = </D>
    )
    {
    }
}
over "UC" (
    references = </PC>
)
{
}
"#,
            )],
        );
        let flags = abstract_flags(&scene);
        let flag = |path: &str| {
            flags
                .iter()
                .find(|(p, _)| p == path)
                .map(|(_, a)| *a)
                .unwrap_or_else(|| panic!("{path} is on the stage: {flags:?}"))
        };
        assert!(!flag("/Direct"));
        assert!(flag("/P/Ch"));
        assert!(flag("/U/Ch"));
        assert!(!flag("/S/Ch"));
        assert!(flag("/PC/Ch"));
    }

    /// The prim types of a scene's composed stage, by path.
    fn type_names(scene: &Scene) -> Vec<(String, String)> {
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        stage
            .prims
            .iter()
            .map(|p| (p.path.to_string(), p.type_name.to_owned()))
            .collect()
    }

    /// A subroot reference composes its target's ancestors without their variants
    /// (usd-core 26.11 chooses those later, in the referencing prim's own index). Here
    /// `/World` is an instance only until its variant `on` (selected at `/World`) says
    /// `instanceable = false`, so inside `/Ghost`'s reference to `/World/A` the variant-
    /// less `/World` is an instance and `/World/A`'s own spec may not contribute: only
    /// the instanceable `/Lib/A` does. usd-core 26.11 types `/Ghost` `Scope` (from
    /// `/Lib/A`), `/World/A` `Xform`; its prim index of `/Ghost` holds the reference
    /// node inert with restricted depth 1.
    #[test]
    fn ancestors_of_a_subroot_reference_target_compose_without_their_variants() {
        let scene = Scene::new(
            "ancestral-variants",
            &[(
                "root.usda",
                r#"#usda 1.0
def "World" (
    prepend references = </Lib>
    variants = {
        string shade = "on"
    }
    prepend variantSets = "shade"
)
{
    def Xform "A"
    {
    }
    variantSet "shade" = {
        "on" (
            instanceable = false
        ) {
        }
    }
}
def "Lib" (
    instanceable = true
)
{
    def Scope "A"
    {
    }
}
over "Ghost" (
    prepend references = </World/A>
)
{
}
"#,
            )],
        );
        let types = type_names(&scene);
        let type_of = |path: &str| {
            types
                .iter()
                .find(|(p, _)| p == path)
                .map(|(_, t)| t.as_str())
                .unwrap_or_else(|| panic!("{path} is on the stage: {types:?}"))
        };
        assert_eq!(type_of("/World/A"), "Xform");
        assert_eq!(type_of("/Ghost"), "Scope");

        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let pseudo_root = indexer.pseudo_root_index();
        let ghost = indexer.compute_prim_index("/Ghost", &pseudo_root);
        let reference = ghost
            .nodes
            .iter()
            .find(|n| n.arc == ArcKind::Reference && n.path == "/World/A")
            .expect("a reference node for /World/A");
        assert!(reference.inert);
        assert_eq!(reference.restricted_depth, 1);
    }

    /// A specializes arc leaves an inert placeholder where it is authored; the class
    /// composes from one copy under the root, made from the first placeholder reached
    /// (implied specializes run before implied classes). `/Shot` references
    /// `/Thing/Child`, whose ancestral variant `lod=lo` references `/Base` and
    /// specializes `/Look`, and `/Base` specializes `/Look` too. usd-core 26.11's prim
    /// index of `/Shot` (`tools/prim_index_dump.py`): one root copy of `/Look/Child`,
    /// namespace depth 1, due to an ancestor, contributing; three inert placeholders of
    /// restricted depth 1 (under `/Base/Child`, under the variant, and the one implied
    /// across the reference); the culled `/Base/Child` kept as the copy's origin's
    /// parent; the root copy last in strength order.
    #[test]
    fn specializes_compose_from_one_root_copy_of_the_first_placeholder() {
        let scene = Scene::new(
            "specializes-placement",
            &[(
                "root.usda",
                r#"#usda 1.0
def "Thing" (
    variants = {
        string lod = "lo"
    }
    prepend variantSets = "lod"
)
{
    def "Child"
    {
    }
    variantSet "lod" = {
        "lo" (
            references = </Base>
            specializes = </Look>
        ) {
        }
    }
}
class "Base" (
    specializes = </Look>
)
{
}
class "Look"
{
    def "Child"
    {
    }
}
def "Shot" (
    references = </Thing/Child>
)
{
}
"#,
            )],
        );
        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let pseudo_root = indexer.pseudo_root_index();
        let shot = indexer.compute_prim_index("/Shot", &pseudo_root);
        let specializes: Vec<_> = shot
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.arc == ArcKind::Specialize)
            .collect();
        assert!(specializes.iter().all(|(_, n)| n.path == "/Look/Child"));
        let copies: Vec<_> = specializes
            .iter()
            .filter(|(_, n)| n.parent == Some(0))
            .collect();
        assert_eq!(copies.len(), 1, "{specializes:?}");
        let (copy_id, copy) = copies[0];
        assert!(!copy.inert && !copy.culled && copy.due_to_ancestor);
        assert_eq!(copy.namespace_depth, 1);
        assert_eq!(shot.strength_order().last(), Some(copy_id));
        let placeholders: Vec<_> = specializes
            .iter()
            .filter(|(_, n)| n.parent != Some(0))
            .collect();
        assert_eq!(placeholders.len(), 3, "{specializes:?}");
        assert!(
            placeholders
                .iter()
                .all(|(_, n)| n.inert && n.restricted_depth == 1 && n.children.is_empty())
        );
        assert!(
            shot.nodes
                .iter()
                .any(|n| n.arc == ArcKind::Reference && n.path == "/Base/Child" && n.culled)
        );
    }

    /// Issue 3 (seeds 684, 832): two root copies of specializes, one reached through
    /// the other, keep the specialized-is-weaker order whatever their namespace
    /// depths. `/World/L` inherits `/_acls/L` ancestrally, which specializes `/_cls/L`
    /// ancestrally, which specializes `/_cls2` (authored one level deeper). The copy of
    /// `/_cls2` sits below `/_cls/L`'s copy by way of its placeholder, so usd-core
    /// 26.11 orders `/_cls/L` first (its `Pcp` prim index of `/World/L`: inherit
    /// `/_acls/L`, specialize `/_cls/L` ns 1, specialize `/_cls2` ns 2) and the prim is
    /// a `Sphere` (`UsdPrim.GetTypeName()`), not `/_cls2`'s `Cube`.
    #[test]
    fn a_specialize_reached_through_another_stays_weaker_at_any_depth() {
        let scene = Scene::new(
            "specializes-nested-copies",
            &[(
                "root.usda",
                r#"#usda 1.0
def "World" (
    inherits = </_acls>
)
{
    def "L"
    {
    }
}
class "_acls" (
    specializes = </_cls>
)
{
}
class "_cls"
{
    def Sphere "L" (
        specializes = </_cls2>
    )
    {
    }
}
class Cube "_cls2"
{
}
"#,
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        assert_eq!(
            stage.prim("/World/L").expect("composed").type_name,
            "Sphere"
        );
    }

    /// Issue 3 (seeds 163, 389, 409): an implied class's site is the source class's
    /// path carried across the transfer function. `/_cls` references `a.usda`'s
    /// `/Asset`, which inherits the asset's `/_cls`; carried across `/Asset -> /_cls`
    /// that path would land on the referenced prim's own image, so there is no site
    /// for it in the root layer stack. usd-core 26.11 composes `/_cls` from the
    /// reference and the asset's class alone (prim index: reference `/Asset`, under it
    /// inherit `/_cls`; no errors) and types it `Sphere`; mapping `/_cls` back through
    /// the implied class instead found the root layer's unrelated `/Asset` (a `Cube`).
    #[test]
    fn an_implied_class_the_transfer_cannot_carry_has_no_site() {
        let scene = Scene::new(
            "implied-class-site",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"_cls\" (\n    references = @./a.usda@</Asset>\n)\n{\n}\ndef Cube \"Asset\"\n{\n}\n",
                ),
                (
                    "a.usda",
                    "#usda 1.0\ndef \"Asset\" (\n    inherits = </_cls>\n)\n{\n}\nclass Sphere \"_cls\"\n{\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        assert!(stage.errors.is_empty(), "{:?}", stage.errors);
        assert_eq!(stage.prim("/_cls").expect("composed").type_name, "Sphere");
    }

    /// Issue 3 (seeds 34, 130, 243, 290, 392, ...): a class hierarchy climbing out of a
    /// specializes node's root copy continues from the copy's placeholder, so classes
    /// found below the copy are implied where the placeholder sits. `/Ghost/L`'s
    /// variant inherits `/World/_lcls`, whose ancestral specialize `/_acls/_lcls`
    /// specializes `/_cls` inside the variant `shade=red`. usd-core 26.11's prim index
    /// of `/Ghost/L` (`tools/prim_index_dump.py`) implies `/_cls` below the root-level
    /// (inert) inherit `/World/_lcls`, under its placeholder `/_acls/_lcls`, as well as
    /// under the copy: stopping at the copy, it never reached the placeholder.
    #[test]
    fn classes_below_a_specializes_copy_are_implied_at_its_placeholder() {
        let scene = Scene::new(
            "implied-below-specializes-copy",
            &[(
                "root.usda",
                r#"#usda 1.0
def Xform "World" (
    variants = {
        string shade = "red"
    }
    specializes = [</_cls2>, </_acls>]
)
{
}
class Xform "_acls" (
    prepend variantSets = "shade"
)
{
    variantSet "shade" = {
        "red" {
            class Xform "_lcls" (
                specializes = </_cls>
            )
            {
            }
        }
    }
}
def "Ghost"
{
    def DiskLight "L" (
        variants = {
            string lod = "hi"
        }
        prepend variantSets = "lod"
    )
    {
        variantSet "lod" = {
            "hi" (
                inherits = [</World/_lcls>, </_cls2>]
            ) {
            }
        }
    }
}
"#,
            )],
        );
        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let pseudo_root = indexer.pseudo_root_index();
        let ghost = indexer.compute_prim_index("/Ghost", &pseudo_root);
        let light = indexer.compute_prim_index("/Ghost/L", &ghost);
        let child = |n: usize, arc: ArcKind, path: &str| {
            light.nodes[n]
                .children
                .iter()
                .copied()
                .find(|&c| light.nodes[c].arc == arc && light.nodes[c].path == path)
        };
        let inherit = child(0, ArcKind::Inherit, "/World/_lcls").expect("the implied inherit");
        let placeholder =
            child(inherit, ArcKind::Specialize, "/_acls/_lcls").expect("its ancestral specialize");
        let implied = child(placeholder, ArcKind::Specialize, "/_cls")
            .expect("/_cls implied at the placeholder");
        assert!(light.nodes[implied].inert);
    }

    /// Issue 3 (15 all-arcs seeds, e.g. 24, 214, 1037): a specializes node's root copy
    /// is an instanceable arc when its placeholder sits below a direct arc. `/World/M`
    /// references `a.usda`'s `/Asset/A`, and `instanceable = true` reaches it only
    /// through `/Asset`'s inherit chain ending in a specialize of `/_cls2`, so the
    /// copy of `/_cls2/A` is due to an ancestor while its placeholder hangs below the
    /// reference. usd-core 26.11 makes `/World/M` an instance (`UsdPrim.IsInstance()`)
    /// and `/World/M/B` an instance proxy.
    #[test]
    fn a_specializes_copy_below_a_direct_arc_is_instanceable() {
        let scene = Scene::new(
            "instanceable-through-specialize",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"World\"\n{\n    def Mesh \"M\" (\n        references = @./a.usda@</Asset/A>\n    )\n    {\n    }\n}\n",
                ),
                (
                    "a.usda",
                    r#"#usda 1.0
def "Asset" (
    inherits = </_acls>
)
{
}
class "_acls" (
    inherits = </_cls>
)
{
}
class "_cls" (
    specializes = </_cls2>
)
{
}
class "_cls2"
{
    def "A" (
        instanceable = true
    )
    {
        def Xform "B"
        {
        }
    }
}
"#,
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        assert!(stage.prim("/World/M").expect("composed").instance);
        assert!(stage.prim("/World/M/B").expect("composed").instance_proxy);
    }

    /// `/Ghost` inherits `/Set/_lcls`, so `/Set`'s index is built nested, and `/Set` is an
    /// instance (`a1.usda`'s `/Asset` is instanceable). Its reference to `/Asset/A`
    /// splices in `/Asset/A`'s ancestral inherit `/_cls2/A`, which in a nested build stays
    /// due to an ancestor rather than direct, so below the instance it is disabled:
    /// usd-core 26.11 gives `/Ghost` no type and no `inputs:intensity` from
    /// `/_cls2/A/_lcls`.
    #[test]
    fn a_nested_builds_ancestral_subgraph_is_not_direct_below_an_instance() {
        let scene = Scene::new(
            "nested-instance-direct",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"Set\" (\n    references = [@a1.usda@</Asset>, @a1.usda@</Asset/A>]\n)\n{\n}\n\
                     def \"Ghost\" (\n    inherits = </Set/_lcls>\n)\n{\n}\n",
                ),
                (
                    "a1.usda",
                    "#usda 1.0\ndef \"Asset\" (\n    inherits = </_cls2>\n    instanceable = true\n)\n{\n}\n\
                     class \"_cls2\"\n{\n    def \"A\"\n    {\n        def SphereLight \"_lcls\"\n        {\n            float inputs:intensity = 5\n        }\n    }\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let ghost = stage.prim("/Ghost").expect("composed");
        assert_eq!(ghost.type_name, "");
        assert!(stage.property(ghost, "inputs:intensity").is_none());
    }

    /// `/World/L`'s root copy of the specialize `/Rig/_lcls` stands for the placeholder
    /// below `/World`'s second reference (`/Asset/L{lod=lo}`). In `/World/L/A` both are
    /// culled, but the copy stays as the parent of a culled origin that a surviving node
    /// (the copy of `/_cls2/_lcls/A`) needs, and usd-core 26.11 then keeps the copy's own
    /// origin chain too: the reference `/Asset/L/A` stays, with its variant and its
    /// placeholder below it.
    #[test]
    fn a_culled_node_kept_for_an_origin_keeps_its_own_origins() {
        let scene = Scene::new(
            "culled-origin-chain",
            &[
                (
                    "root.usda",
                    "#usda 1.0\nover \"World\" (\n    prepend references = [@a1.usda@</_acls>, @a1.usda@]\n)\n{\n}\n",
                ),
                (
                    "a1.usda",
                    r#"#usda 1.0
(
    defaultPrim = "Asset"
)
def "Asset"
{
    over "L" (
        variants = {
            string lod = "lo"
        }
        prepend variantSets = "lod"
    )
    {
        variantSet "lod" = {
            "lo" (
                prepend specializes = </Rig/_lcls>
            )
            {
            }
        }
    }
}
def "Rig" (
    inherits = </_cls>
)
{
}
class "_cls" (
    specializes = </_cls2>
)
{
}
class "_cls2"
{
    class "_lcls"
    {
        def "A"
        {
        }
    }
}
"#,
                ),
            ],
        );
        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let mut index = indexer.pseudo_root_index();
        for prim in ["/World", "/World/L", "/World/L/A"] {
            index = indexer.compute_prim_index(prim, &index);
        }
        assert_eq!(
            root_arcs(&index),
            [
                (ArcKind::Reference, "/Asset/L/A".to_string(), 1),
                (ArcKind::Specialize, "/Rig/_lcls/A".to_string(), 1),
                (ArcKind::Specialize, "/_cls2/_lcls/A".to_string(), 0),
            ]
        );
    }

    /// The arcs of a prim index's root node, as (arc, site path, child count).
    fn root_arcs(index: &PrimIndex) -> Vec<(ArcKind, String, usize)> {
        index.nodes[0]
            .children
            .iter()
            .map(|&c| {
                let n = &index.nodes[c];
                (n.arc, n.path.to_string(), n.children.len())
            })
            .collect()
    }

    /// Implied classes are propagated in a strength-order walk, stronger sibling
    /// subtrees first: `/Asset`'s `/_cls2` reaches `/Set` before `/Rig`'s `/_cls`, so
    /// when the implied `/_cls` inherits `/_cls2`, that site is already in the index
    /// and `/_cls` gets no child. usd-core 26.11's index of `/Set`
    /// (`tools/prim_index_dump.py`; its `TF_DEBUG=PCP_PRIM_INDEX` trace evaluates
    /// implied classes at `/Asset` before `/Rig`): `/_cls2`, then a childless `/_cls`,
    /// then the two references. Evaluating `/Rig` first gave `/_cls` a `/_cls2` child.
    #[test]
    fn implied_classes_propagate_stronger_subtrees_first() {
        let scene = Scene::new(
            "implied-class-order",
            &[
                (
                    "root.usda",
                    r#"#usda 1.0
def "Set" (
    references = [@assets/a.usda@</Asset>, @assets/a.usda@</Rig>]
)
{
}
class "_cls" (
    inherits = </_cls2>
)
{
}
class "_cls2"
{
}
"#,
                ),
                (
                    "assets/a.usda",
                    r#"#usda 1.0
def "Asset" (
    inherits = </_cls2>
)
{
}
def "Rig" (
    inherits = </_cls>
)
{
}
"#,
                ),
            ],
        );
        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let pseudo_root = indexer.pseudo_root_index();
        let set = indexer.compute_prim_index("/Set", &pseudo_root);
        assert_eq!(
            root_arcs(&set),
            [
                (ArcKind::Inherit, "/_cls2".to_string(), 0),
                (ArcKind::Inherit, "/_cls".to_string(), 0),
                (ArcKind::Reference, "/Asset".to_string(), 1),
                (ArcKind::Reference, "/Rig".to_string(), 1),
            ]
        );
    }

    /// Every class arc skips a site the index (or an enclosing build's) already has:
    /// in four levels of class pairs that each reference both classes of the next and
    /// inherit `/Base`, only the first `/Base` inherit is added, plus its implied copy
    /// under `/Key`, inert (restricted at depth 1). usd-core 26.11's index of `/Key`
    /// (`tools/prim_index_dump.py`): 33 nodes, those two `/Base` nodes among them.
    #[test]
    fn class_arcs_skip_sites_already_in_the_index() {
        let mut text = String::from("#usda 1.0\n");
        for level in 0..4 {
            for r in ["a", "b"] {
                let refs = if level < 3 {
                    format!("references = [</L{n}a>, </L{n}b>]\n    ", n = level + 1)
                } else {
                    String::new()
                };
                text.push_str(&format!(
                    "class \"L{level}{r}\" (\n    {refs}inherits = </Base>\n)\n{{\n}}\n"
                ));
            }
        }
        text.push_str(
            "class \"Base\"\n{\n}\ndef \"Key\" (\n    references = [</L0a>, </L0b>]\n)\n{\n}\n",
        );
        let scene = Scene::new("duplicate-sites", &[("root.usda", &text)]);
        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let pseudo_root = indexer.pseudo_root_index();
        let key = indexer.compute_prim_index("/Key", &pseudo_root);
        assert_eq!(key.nodes.len(), 33);
        let base: Vec<_> = key.nodes.iter().filter(|n| n.path == "/Base").collect();
        assert_eq!(base.len(), 2, "{base:?}");
        let implied = base
            .iter()
            .find(|n| n.parent == Some(0))
            .expect("a copy under /Key");
        assert!(implied.inert && implied.restricted_depth == 1);
        assert!(base.iter().any(|n| n.parent != Some(0) && !n.inert));
    }

    /// An implied class hierarchy is propagated with one transfer function, the arc's
    /// into the referencing prim: `/Rig -> /Asset` hides a.usda's `/Asset/_lcls` (the
    /// third class of `/Rig`'s chain) from `/Asset`, so no implied inherit of it is
    /// tried. usd-core 26.11 (`TF_DEBUG=PCP_PRIM_INDEX`: "No appropriate site for
    /// inheriting opinions"; `tools/prim_index_dump.py`): `/Asset` gets the implied
    /// `/_acls` and `/_cls` only. A transfer recomputed per level (the identity here)
    /// tried `/Asset/_lcls` under `/Asset` and reported it as a cycle. Below the implied
    /// `/_cls` the implied class of `/Asset/_lcls` maps only `/ -> /` (the class is
    /// outside `/Rig`): usd-core finds "no appropriate site" there, and reports no
    /// error on this scene; mapping back across `/ -> /` gave `/_cls` itself, a cycle.
    #[test]
    fn implied_class_hierarchy_keeps_the_arcs_transfer_function() {
        let scene = Scene::new(
            "implied-class-transfer",
            &[
                (
                    "root.usda",
                    "#usda 1.0\ndef \"Asset\" (\n    references = @a.usda@</Rig>\n)\n{\n}\n",
                ),
                (
                    "a.usda",
                    r#"#usda 1.0
def "Rig" (
    inherits = </_acls>
)
{
}
class "_acls" (
    inherits = </_cls>
)
{
}
class "_cls" (
    inherits = </Asset/_lcls>
)
{
}
def "Asset"
{
    class "_lcls"
    {
    }
}
"#,
                ),
            ],
        );
        assert_eq!(errors(&scene), []);
        let (layers, root) = scene.load();
        let mut indexer = Indexer::new(&layers, root);
        let pseudo_root = indexer.pseudo_root_index();
        let asset = indexer.compute_prim_index("/Asset", &pseudo_root);
        assert_eq!(
            root_arcs(&asset),
            [
                (ArcKind::Inherit, "/_acls".to_string(), 1),
                (ArcKind::Reference, "/Rig".to_string(), 1),
            ]
        );
        let implied_acls = asset.nodes[0].children[0];
        let implied_cls = asset.nodes[implied_acls].children[0];
        assert_eq!(asset.nodes[implied_cls].path, "/_cls");
        assert!(asset.nodes[implied_cls].children.is_empty());
    }

    /// Prims whose `xformOpOrder` is one array of the layer share its parsed stack, and
    /// each still reads its own op values; an order that differs gets its own stack.
    #[test]
    fn equal_op_orders_share_a_stack_and_read_their_own_values() {
        let scene = Scene::new(
            "shared-op-orders",
            &[(
                "root.usda",
                r#"#usda 1.0
def Xform "A"
{
    double3 xformOp:translate = (1, 2, 3)
    float3 xformOp:scale = (2, 2, 2)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Xform "B"
{
    double3 xformOp:translate = (4, 5, 6)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Xform "C"
{
    double3 xformOp:translate = (1, 2, 3)
    float3 xformOp:scale = (2, 2, 2)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:scale"]
}
"#,
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let world = |path: &str| {
            let world = stage.world_transform(stage.prim_id(path).unwrap()).unwrap();
            (world.x_axis.x, world.w_axis.truncate().to_array())
        };
        assert_eq!(world("/A"), (1.0, [1.0, 2.0, 3.0]));
        assert_eq!(world("/B"), (1.0, [4.0, 5.0, 6.0]));
        assert_eq!(world("/C"), (2.0, [1.0, 2.0, 3.0]));
        assert_eq!(stage.op_stacks.read().unwrap().len(), 2);
    }

    /// The op values found in one pass over a prim's properties are those looked up name
    /// by name: an op outside the `xformOp:` namespace, more op properties than the pass
    /// keeps, more properties than it scans, a spec without a default, a block, a
    /// relationship of an op's name and a prim of two opinions.
    #[test]
    fn op_values_found_in_one_pass_are_those_looked_up() {
        let many_ops: String = (1..=9)
            .map(|i| format!("    double3 xformOp:translate:t{i} = ({i}, 0, 0)\n"))
            .collect();
        let many_ops_order: Vec<String> = (1..=9)
            .map(|i| format!("\"xformOp:translate:t{i}\""))
            .collect();
        let many_properties: String = (1..=17)
            .map(|i| format!("    double p{i} = {i}\n"))
            .collect();
        let root = format!(
            r#"#usda 1.0
(
    subLayers = [@weak.usda@]
)
def Xform "Outside"
{{
    double3 foo:translate = (7, 8, 9)
    uniform token[] xformOpOrder = ["foo:translate"]
}}
def Xform "ManyOps"
{{
{many_ops}    uniform token[] xformOpOrder = [{}]
}}
def Xform "ManyProperties"
{{
{many_properties}    double3 xformOp:translate = (1, 2, 3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}}
def Xform "Odd"
{{
    double3 xformOp:translate
    float3 xformOp:scale = None
    rel xformOp:rotateX
    double3 xformOp:translate:t = (4, 5, 6)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:scale", "xformOp:rotateX", "xformOp:translate:t"]
}}
over "TwoOpinions"
{{
    double3 xformOp:translate = (1, 1, 1)
}}
"#,
            many_ops_order.join(", ")
        );
        let weak = r#"#usda 1.0
def Xform "TwoOpinions"
{
    double3 xformOp:translate = (2, 2, 2)
    float3 xformOp:scale = (3, 3, 3)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:scale"]
}
"#;
        let scene = Scene::new(
            "one-pass-op-values",
            &[("root.usda", root.as_str()), ("weak.usda", weak)],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let translation = |path: &str| {
            let id = stage.prim_id(path).unwrap();
            let world = stage.world_transform(id).unwrap();
            let prim = &stage.prims[id];
            let order = stage.attribute_default(prim, "xformOpOrder");
            let looked_up =
                stage.local_transform(order.as_ref(), |name| stage.attribute_default(prim, name));
            let expected = crate::facts::xform::world_transform(&looked_up, glam::DMat4::IDENTITY);
            assert_eq!(world, expected, "{path}");
            (world.x_axis.x, world.w_axis.truncate().to_array())
        };
        assert_eq!(translation("/Outside"), (1.0, [7.0, 8.0, 9.0]));
        assert_eq!(translation("/ManyOps"), (1.0, [45.0, 0.0, 0.0]));
        assert_eq!(translation("/ManyProperties"), (1.0, [1.0, 2.0, 3.0]));
        assert_eq!(translation("/Odd"), (1.0, [4.0, 5.0, 6.0]));
        assert_eq!(translation("/TwoOpinions"), (3.0, [1.0, 1.0, 1.0]));
    }
}
