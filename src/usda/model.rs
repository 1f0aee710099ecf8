//! The layer model the reader produces: specs as Sdf holds them, each with the byte span
//! it was read from, so a diagnostic or a fix can point at (or rewrite) exactly that text.

use super::names::{Layout, PropertyKey, same_short_text};
pub use super::names::{Name, TypeName};
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::OnceLock;

use super::types::ValueType;
use crate::source::Span;
use crate::value::Value;

/// A value with the span of the text it was read from.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned<T> {
    pub value: T,
    pub span: Span,
}

impl<T> Spanned<T> {
    pub fn new(value: T, span: Span) -> Self {
        Spanned { value, span }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Specifier {
    Def,
    Over,
    Class,
}

impl Specifier {
    pub fn as_str(self) -> &'static str {
        match self {
            Specifier::Def => "def",
            Specifier::Over => "over",
            Specifier::Class => "class",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Varying,
    Uniform,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Varying => "varying",
            Variability::Uniform => "uniform",
        }
    }
}

/// Which part of an SdfListOp a statement authors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListOpKind {
    Explicit,
    Add,
    Prepend,
    Append,
    Delete,
    Reorder,
}

/// One list-editing statement (`prepend references = [...]`), as authored.
#[derive(Clone, Debug, PartialEq)]
pub struct ListEdit<T> {
    pub kind: ListOpKind,
    pub items: Vec<Spanned<T>>,
    /// The whole statement.
    pub span: Span,
}

/// An SdfListOp: the list-editing statements authored for one field, in authored order.
#[derive(Clone, Debug, PartialEq)]
pub struct ListOp<T> {
    pub edits: Vec<ListEdit<T>>,
}

impl<T> Default for ListOp<T> {
    fn default() -> Self {
        ListOp { edits: Vec::new() }
    }
}

impl<T: Clone + PartialEq> ListOp<T> {
    /// The statements still in force: setting an explicit list discards the list-editing
    /// ones before it, and a list-editing statement discards an explicit list, as Sdf does.
    fn in_force(&self) -> &[ListEdit<T>] {
        let explicit = |e: &ListEdit<T>| e.kind == ListOpKind::Explicit;
        let Some(last) = self.edits.last() else {
            return &self.edits;
        };
        let start = self
            .edits
            .iter()
            .rposition(|e| explicit(e) != explicit(last))
            .map_or(0, |i| i + 1);
        &self.edits[start..]
    }

    pub fn is_explicit(&self) -> bool {
        self.edits
            .last()
            .is_some_and(|e| e.kind == ListOpKind::Explicit)
    }

    /// The statement in force for `kind` (re-authoring a kind replaces its items).
    pub fn items(&self, kind: ListOpKind) -> Option<&ListEdit<T>> {
        self.in_force().iter().rev().find(|e| e.kind == kind)
    }

    /// The items of the statement in force for `kind`, moved out of it: applying a list
    /// op reads each kind once, and its items need not be copied.
    fn take_values(&mut self, kind: ListOpKind) -> Option<Vec<T>> {
        let start = self.edits.len() - self.in_force().len();
        let edit = self.edits[start..]
            .iter_mut()
            .rev()
            .find(|e| e.kind == kind)?;
        Some(
            std::mem::take(&mut edit.items)
                .into_iter()
                .map(|i| i.value)
                .collect(),
        )
    }
}

impl<T: ListItem> ListOp<T> {
    /// Applies this list op over a weaker list, as SdfListOp::ApplyOperations does; the
    /// op is used up (its items become the result's, not copies).
    pub fn apply(mut self, weaker: Vec<T>) -> Vec<T> {
        if self.is_explicit() {
            return dedup(
                self.take_values(ListOpKind::Explicit)
                    .unwrap_or_default()
                    .into_iter(),
            );
        }
        let mut result = weaker;
        if let Some(deleted) = self.take_values(ListOpKind::Delete) {
            let deleted = Members::of(&deleted);
            result.retain(|v| !deleted.contains(v));
        }
        if let Some(added) = self.take_values(ListOpKind::Add) {
            let present = Members::of(&result);
            let new = dedup(added.into_iter().filter(|v| !present.contains(v)));
            result.extend(new);
        }
        if let Some(prepended) = self.take_values(ListOpKind::Prepend) {
            let prepended = dedup(prepended.into_iter());
            let moved = Members::of(&prepended);
            result.retain(|v| !moved.contains(v));
            result.splice(0..0, prepended);
        }
        if let Some(appended) = self.take_values(ListOpKind::Append) {
            let appended = dedup(appended.into_iter());
            let moved = Members::of(&appended);
            result.retain(|v| !moved.contains(v));
            result.extend(appended);
        }
        if let Some(order) = self.take_values(ListOpKind::Reorder) {
            result = reorder(result, &order);
        }
        result
    }
}

/// A list-op item: compared with `==`, and hashed consistently with it, so that editing a
/// long list (10^5 relationship targets) uses sets instead of a scan per item.
pub trait ListItem: Clone + PartialEq {
    fn hash_item(&self, state: &mut std::hash::DefaultHasher);
}

impl ListItem for String {
    fn hash_item(&self, state: &mut std::hash::DefaultHasher) {
        self.hash(state);
    }
}

impl ListItem for Reference {
    /// Equal references have equal paths; the offset and customData only refine `==`.
    fn hash_item(&self, state: &mut std::hash::DefaultHasher) {
        self.asset_path.hash(state);
        self.prim_path.hash(state);
    }
}

fn item_hash<T: ListItem>(item: &T) -> u64 {
    let mut state = std::hash::DefaultHasher::new();
    item.hash_item(&mut state);
    state.finish()
}

/// Membership in a list: a scan while it is short (nearly always), positions by hash
/// once it is long.
enum Members<'a, T> {
    Scan(&'a [T]),
    Hashed(&'a [T], HashMap<u64, Vec<usize>>),
}

impl<'a, T: ListItem> Members<'a, T> {
    const SCANNED: usize = 16;

    fn of(items: &'a [T]) -> Self {
        if items.len() <= Self::SCANNED {
            return Members::Scan(items);
        }
        let mut positions: HashMap<u64, Vec<usize>> = HashMap::with_capacity(items.len());
        for (at, item) in items.iter().enumerate() {
            positions.entry(item_hash(item)).or_default().push(at);
        }
        Members::Hashed(items, positions)
    }

    fn contains(&self, item: &T) -> bool {
        match self {
            Members::Scan(items) => items.contains(item),
            Members::Hashed(items, positions) => positions
                .get(&item_hash(item))
                .is_some_and(|at| at.iter().any(|&i| items[i] == *item)),
        }
    }
}

/// `items` without repeats, first occurrences kept in order: what one edit other than a
/// delete or reorder makes of nothing.
pub(crate) fn dedup<T: ListItem>(items: impl Iterator<Item = T>) -> Vec<T> {
    let items: Vec<T> = items.collect();
    if items.len() <= Members::<T>::SCANNED {
        let mut out: Vec<T> = Vec::with_capacity(items.len());
        for item in items {
            if !out.contains(&item) {
                out.push(item);
            }
        }
        return out;
    }
    let mut seen: HashMap<u64, Vec<usize>> = HashMap::with_capacity(items.len());
    let mut out: Vec<T> = Vec::with_capacity(items.len());
    for item in items {
        let slot = seen.entry(item_hash(&item)).or_default();
        if !slot.iter().any(|&i| out[i] == item) {
            slot.push(out.len());
            out.push(item);
        }
    }
    out
}

/// SdfListOp's reorder: items named in `order` move into that order, at the position of
/// the first of them; the others keep their relative order.
fn reorder<T: ListItem>(items: Vec<T>, order: &[T]) -> Vec<T> {
    let present = Members::of(&items);
    let order = dedup(order.iter().filter(|o| present.contains(o)).cloned());
    if order.is_empty() {
        return items;
    }
    let ordered = Members::of(&order);
    let mut out = Vec::with_capacity(items.len());
    let mut placed = false;
    for item in &items {
        if ordered.contains(item) {
            if !placed {
                out.extend(order.iter().cloned());
                placed = true;
            }
        } else {
            out.push(item.clone());
        }
    }
    out
}

/// A relationship target as the layer holds it: nearly every target is kept as written,
/// so it holds nothing and its path is the text inside its item's span (`<path>`); one
/// usd-core rewrites (a relative path anchored to its prim) holds the rewritten path. One
/// pointer: a `String` and its block cost 72 bytes of each of 10^5 targets.
#[derive(Clone, Debug, PartialEq)]
pub struct Target(Option<Name>);

impl Target {
    /// A target whose path is the text its item's span holds.
    pub(crate) const AS_WRITTEN: Target = Target(None);

    pub(crate) fn rewritten(path: String) -> Self {
        Target(Some(path.into()))
    }
}

impl Spanned<Target> {
    /// The target path; `text` is the text of the layer it was read from.
    pub fn path<'s>(&'s self, text: &'s str) -> &'s str {
        match &self.value.0 {
            Some(rewritten) => rewritten,
            None => &text[self.span.start as usize + 1..self.span.end as usize - 1],
        }
    }
}

impl ListEdit<Target> {
    /// The edit with its paths as strings, as the fields other than targets hold them
    /// (inherits, connections); `text` is the layer's.
    pub(crate) fn into_paths(self, text: &str) -> ListEdit<String> {
        ListEdit {
            kind: self.kind,
            items: self
                .items
                .iter()
                .map(|item| Spanned::new(item.path(text).to_string(), item.span))
                .collect(),
            span: self.span,
        }
    }
}

/// A layer offset (`offset = 10; scale = 2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerOffset {
    pub offset: f64,
    pub scale: f64,
}

impl Default for LayerOffset {
    fn default() -> Self {
        LayerOffset {
            offset: 0.0,
            scale: 1.0,
        }
    }
}

/// A reference or payload list item.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Empty for an internal reference.
    pub asset_path: String,
    /// Empty when the item names no prim (the target layer's defaultPrim is used).
    pub prim_path: String,
    pub offset: LayerOffset,
    pub custom_data: Vec<(String, Value)>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SubLayer {
    pub asset_path: Spanned<String>,
    pub offset: LayerOffset,
}

/// A metadata field's value.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldValue {
    Value(Value),
    Tokens(ListOp<String>),
    Paths(ListOp<String>),
    References(ListOp<Reference>),
    Int64s(ListOp<i64>),
    /// variantSelection, relocates, prefix/suffix substitutions: an ordered string map.
    Map(Vec<(String, String)>),
}

/// One metadata field of a spec, under the field name Sdf uses (`inheritPaths`, not `inherits`).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Interned: a layer repeats a few field names (`apiSchemas`) on many specs.
    pub name: Name,
    pub value: FieldValue,
    /// The statement(s) that authored it (the first and last joined).
    pub span: Span,
    /// False for fields usd-core's schema does not register for this spec type: read and
    /// kept, but `ListInfoKeys` does not list them.
    pub registered: bool,
}

/// The metadata of one spec, in authored order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fields {
    pub entries: FieldList,
}

/// A list that costs one pointer while it is empty, as it is on nearly every spec (a `Vec`
/// took 24 bytes, and a boxed slice 16, of each of a million property records): a spec's
/// fields, a prim's variant sets. It holds a few items at most, so each one is added by an
/// exact reallocation, and one item (most lights' only field is `apiSchemas`) is held in
/// the box itself: one block, not a vector's header and its items.
#[derive(Clone)]
pub struct ThinList<T>(Option<Box<ThinItems<T>>>);

#[derive(Clone)]
enum ThinItems<T> {
    One(T),
    Many(Vec<T>),
}

/// The metadata fields of one spec.
pub type FieldList = ThinList<Field>;

impl<T> ThinList<T> {
    pub(crate) fn push(&mut self, item: T) {
        let Some(items) = &mut self.0 else {
            self.0 = Some(Box::new(ThinItems::One(item)));
            return;
        };
        let many = match std::mem::replace(&mut **items, ThinItems::Many(Vec::new())) {
            ThinItems::One(first) => vec![first, item],
            ThinItems::Many(mut list) => {
                list.reserve_exact(1);
                list.push(item);
                list
            }
        };
        **items = ThinItems::Many(many);
    }

    pub(crate) fn retain(&mut self, mut keep: impl FnMut(&T) -> bool) {
        let emptied = match self.0.as_deref_mut() {
            None => false,
            Some(ThinItems::One(item)) => !keep(item),
            Some(ThinItems::Many(list)) => {
                list.retain(keep);
                false
            }
        };
        if emptied {
            self.0 = None;
        }
    }
}

impl<T> Default for ThinList<T> {
    fn default() -> Self {
        ThinList(None)
    }
}

impl<T> From<Vec<T>> for ThinList<T> {
    fn from(items: Vec<T>) -> Self {
        let items = match <[T; 1]>::try_from(items) {
            Ok([item]) => ThinItems::One(item),
            Err(items) if items.is_empty() => return ThinList(None),
            Err(items) => ThinItems::Many(items),
        };
        ThinList(Some(Box::new(items)))
    }
}

impl<T> std::ops::Deref for ThinList<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        match self.0.as_deref() {
            None => &[],
            Some(ThinItems::One(item)) => std::slice::from_ref(item),
            Some(ThinItems::Many(list)) => list,
        }
    }
}

impl<T> std::ops::DerefMut for ThinList<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        match self.0.as_deref_mut() {
            None => &mut [],
            Some(ThinItems::One(item)) => std::slice::from_mut(item),
            Some(ThinItems::Many(list)) => list,
        }
    }
}

impl<T> IntoIterator for ThinList<T> {
    type Item = T;
    type IntoIter = std::vec::IntoIter<T>;
    fn into_iter(self) -> Self::IntoIter {
        let list = match self.0.map(|items| *items) {
            None => Vec::new(),
            Some(ThinItems::One(item)) => vec![item],
            Some(ThinItems::Many(list)) => list,
        };
        list.into_iter()
    }
}

impl<'a, T> IntoIterator for &'a ThinList<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: PartialEq> PartialEq for ThinList<T> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

/// Printed as the list it holds.
impl<T: std::fmt::Debug> std::fmt::Debug for ThinList<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Fields {
    pub fn get(&self, name: &str) -> Option<&Field> {
        self.entries.iter().find(|f| f.name == name)
    }

    pub fn value(&self, name: &str) -> Option<&Value> {
        match &self.get(name)?.value {
            FieldValue::Value(v) => Some(v),
            _ => None,
        }
    }

    pub(crate) fn get_mut(&mut self, name: &str) -> Option<&mut Field> {
        self.entries.iter_mut().find(|f| f.name == name)
    }

    /// Sets a field, replacing an earlier opinion for it in the same spec.
    pub(crate) fn set(&mut self, field: Field) {
        match self.get_mut(&field.name) {
            Some(existing) => {
                existing.span = existing.span.join(field.span);
                existing.value = field.value;
                existing.registered = field.registered;
            }
            None => self.entries.push(field),
        }
    }
}

/// An attribute's authored value: parsed, or (for large numeric arrays) left as text to
/// be parsed only when a caller asks for it.
#[derive(Clone, Debug, PartialEq)]
pub enum AuthoredValue {
    Value(Value),
    /// A large array literal, checked against the grammar and its type but not yet
    /// converted: `Layer::value_of` parses the slot's span on demand.
    Deferred,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ValueSlot {
    pub value: AuthoredValue,
    pub span: Span,
}

impl ValueSlot {
    pub fn slot(&self) -> SlotRef<'_> {
        SlotRef {
            value: &self.value,
            span: self.span,
        }
    }
}

/// An authored value and where it was written, borrowed: a time sample's [`ValueSlot`], or
/// an attribute's default, whose span the record derives (see [`PropertySpec::default`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotRef<'a> {
    pub value: &'a AuthoredValue,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TimeSample {
    pub time: f64,
    pub value: ValueSlot,
}

/// The rarely authored parts of a property, in one box behind one pointer: nearly every
/// property has none of them, and each would cost every record a pointer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropertyExtras {
    pub fields: Fields,
    /// An attribute's; sorted by time, a re-authored time replaces the earlier sample.
    pub time_samples: Option<Spanned<Vec<TimeSample>>>,
    /// An attribute's.
    pub connections: Option<ListOp<String>>,
    /// An attribute's type name span when the record cannot derive it (see
    /// [`PropertySpec::type_span`]): written padded (`float [ ]`) or past 16 KiB into the
    /// statement.
    pub type_span: Option<Span>,
    /// The name's start when it is past 64 KiB into the statement.
    pub name_start: Option<u32>,
    /// The default value's span when the record cannot derive it from the statement's:
    /// authored by a later statement, or past 64 KiB into or before the end of it.
    pub default_span: Option<Span>,
}

impl PropertyExtras {
    /// The box of what a statement authored, or None when there is nothing to hold.
    /// The test is inline (nearly every statement has nothing): its parts are moved into a
    /// call only to be boxed.
    #[inline(always)]
    pub(crate) fn boxed(
        fields: Fields,
        time_samples: Option<Spanned<Vec<TimeSample>>>,
        connections: Option<ListOp<String>>,
    ) -> Option<Box<Self>> {
        let nothing = fields.entries.is_empty() && time_samples.is_none() && connections.is_none();
        (!nothing).then(|| Self::new_boxed(fields, time_samples, connections))
    }

    #[inline(never)]
    fn new_boxed(
        fields: Fields,
        time_samples: Option<Spanned<Vec<TimeSample>>>,
        connections: Option<ListOp<String>>,
    ) -> Box<Self> {
        Box::new(PropertyExtras {
            fields,
            time_samples,
            connections,
            ..PropertyExtras::default()
        })
    }
}

/// What a property spec holds. An attribute's type name is [`PropertySpec::attribute_type`].
#[derive(Clone, Debug, PartialEq)]
pub enum PropertyKind {
    Attribute {
        /// Where it was written is [`PropertySpec::default`]'s span: a million records
        /// do not each hold one.
        default: Option<AuthoredValue>,
    },
    Relationship {
        /// Boxed: the attribute's value is what the record has room for.
        targets: Option<Box<ListOp<Target>>>,
    },
}

/// The metadata of a property that authors none.
static NO_FIELDS: Fields = Fields {
    entries: ThinList(None),
};

/// What every property statement has, as the reader finds it, before [`PropertySpec`]
/// packs it.
pub(crate) struct PropertyHead {
    /// The name, the type name for an attribute, the flags and the layout expected.
    pub key: PropertyKey,
    pub name_start: usize,
    /// The whole statement.
    pub span: Span,
}

/// Whether `layout` places a default value written at `value` in `statement`: from its
/// value start to the statement's end.
#[inline(always)]
fn places_value(layout: Layout, statement: Span, value: Span) -> bool {
    value.end == statement.end
        && value.start >= statement.start
        && (value.start - statement.start) as usize == layout.value()
}

/// A property spec. Where its parts were written is its key's [`Layout`] (shared by the
/// statements written alike) unless the extras box holds the part's own position.
#[derive(Clone)]
pub struct PropertySpec {
    /// The name, an attribute's type name and the flags, read through [`Self::name`],
    /// [`Self::attribute_type`], [`Self::custom`] and [`Self::variability`].
    pub(crate) key: PropertyKey,
    /// The first declaration's statement.
    pub span: Span,
    pub kind: PropertyKind,
    /// Metadata, time samples and connections (read through [`Self::fields`],
    /// [`Self::time_samples`], [`Self::connections`]), and the positions the key's layout
    /// does not give; None when there is none of them.
    pub extras: Option<Box<PropertyExtras>>,
}

impl PropertySpec {
    /// An attribute read from one statement: its type name was written at `type_span`,
    /// its default (if any) in the same statement. Inlined into the reader: once per
    /// attribute, the call cost more than the packing (callgrind).
    #[inline(always)]
    pub(crate) fn attribute(
        head: PropertyHead,
        type_span: Span,
        default: Option<ValueSlot>,
        mut extras: Option<Box<PropertyExtras>>,
    ) -> Self {
        let layout = head.key.layout();
        Self::place_name(&head, &mut extras);
        let type_len = head.key.type_name().map_or(0, |t| t.len());
        if type_span.start as usize - head.span.start as usize != layout.type_start()
            || type_span.len() != type_len
        {
            extras.get_or_insert_default().type_span = Some(type_span);
        }
        let default = match default {
            Some(ValueSlot { value, span }) => {
                if !places_value(layout, head.span, span) {
                    extras.get_or_insert_default().default_span = Some(span);
                }
                Some(value)
            }
            None => None,
        };
        PropertySpec {
            key: head.key,
            span: head.span,
            kind: PropertyKind::Attribute { default },
            extras,
        }
    }

    /// The name's start into `extras` when the key's layout does not give it.
    #[inline(always)]
    fn place_name(head: &PropertyHead, extras: &mut Option<Box<PropertyExtras>>) {
        if head.name_start - head.span.start as usize != head.key.layout().name() {
            extras.get_or_insert_default().name_start = Some(head.name_start as u32);
        }
    }

    /// A relationship read from one statement.
    #[inline]
    pub(crate) fn relationship(
        head: PropertyHead,
        targets: Option<ListOp<Target>>,
        mut extras: Option<Box<PropertyExtras>>,
    ) -> Self {
        Self::place_name(&head, &mut extras);
        PropertySpec {
            key: head.key,
            span: head.span,
            kind: PropertyKind::Relationship {
                targets: targets.map(Box::new),
            },
            extras,
        }
    }

    fn extras_mut(&mut self) -> &mut PropertyExtras {
        self.extras.get_or_insert_default()
    }

    /// Replaces the default with one a later statement wrote at `span`.
    pub(crate) fn set_default(&mut self, value: AuthoredValue, span: Span) {
        let PropertyKind::Attribute { default, .. } = &mut self.kind else {
            return;
        };
        *default = Some(value);
        if places_value(self.key.layout(), self.span, span) {
            if let Some(extras) = &mut self.extras {
                extras.default_span = None;
            }
        } else {
            self.extras_mut().default_span = Some(span);
        }
    }

    pub fn is_attribute(&self) -> bool {
        matches!(self.kind, PropertyKind::Attribute { .. })
    }

    #[inline]
    pub fn name(&self) -> &str {
        self.key.text()
    }

    /// The name as the layer interned it (cloning it is a count).
    #[inline]
    pub fn interned_name(&self) -> &Name {
        self.key.name()
    }

    pub fn custom(&self) -> bool {
        self.key.layout().custom()
    }

    pub(crate) fn set_custom(&mut self, custom: bool) {
        self.set_flags(custom, self.variability());
    }

    pub fn variability(&self) -> Variability {
        if self.key.layout().uniform() {
            Variability::Uniform
        } else {
            Variability::Varying
        }
    }

    pub(crate) fn set_variability(&mut self, variability: Variability) {
        self.set_flags(self.custom(), variability);
    }

    /// A later statement changing a flag gives the record a key of its own.
    fn set_flags(&mut self, custom: bool, variability: Variability) {
        let layout = self.key.layout();
        let changed = layout.with_flags(custom, variability == Variability::Uniform);
        if changed != layout {
            self.key = self.key.with_layout(changed);
        }
    }

    /// Where the name starts.
    pub fn name_start(&self) -> usize {
        match self.extras.as_ref().and_then(|extras| extras.name_start) {
            Some(start) => start as usize,
            None => self.span.start as usize + self.key.layout().name(),
        }
    }

    /// The name as authored: a property name is read as it is written, unquoted.
    pub fn name_span(&self) -> Span {
        let start = self.name_start();
        Span::new(start, start + self.name().len())
    }

    pub fn type_name(&self) -> Option<&str> {
        self.attribute_type().map(TypeName::as_str)
    }

    /// An attribute's type name as authored, e.g. `color3f`, `float[]`, or an old alias
    /// such as `Point[]`, with its value type from the type table; None for a relationship.
    /// The key's: a spec keeps the kind it was first read with, and only an attribute's
    /// key has a type name.
    #[inline]
    pub fn attribute_type(&self) -> Option<&TypeName> {
        self.key.type_name()
    }

    /// An attribute's type name as written (`float[]`, or `float [ ]` padded); None for a
    /// relationship.
    pub fn type_span(&self) -> Option<Span> {
        let type_name = self.attribute_type()?;
        if let Some(written) = self.extras.as_ref().and_then(|extras| extras.type_span) {
            return Some(written);
        }
        let start = self.span.start as usize + self.key.layout().type_start();
        Some(Span::new(start, start + type_name.len()))
    }

    /// An attribute's default value and where it was written, if authored.
    #[inline]
    pub fn default(&self) -> Option<SlotRef<'_>> {
        let PropertyKind::Attribute {
            default: Some(value),
            ..
        } = &self.kind
        else {
            return None;
        };
        let span = match self.extras.as_ref().and_then(|extras| extras.default_span) {
            Some(written) => written,
            None => Span::new(
                self.span.start as usize + self.key.layout().value(),
                self.span.end as usize,
            ),
        };
        Some(SlotRef { value, span })
    }

    /// Whether an attribute authors a default (cheaper than asking for it).
    pub fn has_default(&self) -> bool {
        matches!(
            self.kind,
            PropertyKind::Attribute {
                default: Some(_),
                ..
            }
        )
    }

    /// A relationship's targets, if authored.
    pub fn targets(&self) -> Option<&ListOp<Target>> {
        match &self.kind {
            PropertyKind::Relationship { targets } => targets.as_deref(),
            PropertyKind::Attribute { .. } => None,
        }
    }

    /// The property's metadata.
    pub fn fields(&self) -> &Fields {
        self.extras
            .as_ref()
            .map_or(&NO_FIELDS, |extras| &extras.fields)
    }

    /// An attribute's time samples, if authored.
    pub fn time_samples(&self) -> Option<&Spanned<Vec<TimeSample>>> {
        self.extras.as_ref()?.time_samples.as_ref()
    }

    /// Whether this spec authors at least one time sample (an empty `timeSamples` is none).
    pub fn has_time_samples(&self) -> bool {
        self.time_samples()
            .is_some_and(|samples| !samples.value.is_empty())
    }

    /// An attribute's connections, if authored.
    pub fn connections(&self) -> Option<&ListOp<String>> {
        self.extras.as_ref()?.connections.as_ref()
    }

    /// A relationship's target paths or an attribute's connection paths, each with where
    /// it was written, in authored order; `text` is the layer's.
    pub fn target_paths<'s>(&'s self, text: &'s str) -> impl Iterator<Item = (&'s str, Span)> {
        let targets = self.targets().into_iter().flat_map(|op| &op.edits);
        let connections = self.connections().into_iter().flat_map(|op| &op.edits);
        (targets.flat_map(|edit| &edit.items))
            .map(move |item| (item.path(text), item.span))
            .chain(
                connections
                    .flat_map(|edit| &edit.items)
                    .map(|item| (item.value.as_str(), item.span)),
            )
    }

    /// The attribute's value type; None for a relationship or a type name usd-core does
    /// not know.
    pub fn value_type(&self) -> Option<ValueType> {
        self.attribute_type()?.value_type()
    }
}

/// Printed as the fields it holds, the name and type name among them.
impl std::fmt::Debug for PropertySpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PropertySpec")
            .field("name", self.interned_name())
            .field("type_name", &self.attribute_type())
            .field("span", &self.span)
            .field("kind", &self.kind)
            .field("custom", &self.custom())
            .field("variability", &self.variability())
            .field("name_span", &self.name_span())
            .field("type_span", &self.type_span())
            .field("default", &self.default())
            .field("fields", self.fields())
            .field("time_samples", &self.time_samples())
            .field("connections", &self.connections())
            .finish()
    }
}

/// Equal as what they hold and where it was written: the same spec may be packed with
/// another key's layout and its own positions in the box (a name written in many layouts).
impl PartialEq for PropertySpec {
    fn eq(&self, other: &Self) -> bool {
        self.interned_name() == other.interned_name()
            && self.is_attribute() == other.is_attribute()
            && self.attribute_type() == other.attribute_type()
            && self.span == other.span
            && self.custom() == other.custom()
            && self.variability() == other.variability()
            && self.name_start() == other.name_start()
            && self.type_span() == other.type_span()
            && self.default() == other.default()
            && self.targets() == other.targets()
            && self.fields() == other.fields()
            && self.time_samples() == other.time_samples()
            && self.connections() == other.connections()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct VariantSpec {
    pub name: String,
    pub span: Span,
    /// The variant's prim spec (`/P{set=name}`): its metadata, properties and children.
    pub prim: PrimSpec,
}

#[derive(Clone, Debug, PartialEq)]
pub struct VariantSetSpec {
    pub name: String,
    pub span: Span,
    pub variants: Vec<VariantSpec>,
}

/// A lookup by name over a list that can be long (50,000 sibling prims, or properties on
/// one prim): a linear scan made composing such a list quadratic. Built on the first lookup
/// of a long list, shared by threads. It is a cache of the list it indexes, so equality,
/// cloning and Debug ignore it, and a list whose length changed since is scanned instead.
#[derive(Default)]
pub struct NameIndex(OnceLock<Box<SortedOrder>>);

/// The positions of a list's items in name order. Boxed once more in [`NameIndex`] so the
/// index is one pointer and the lock until it is built: every prim holds two.
struct SortedOrder(Box<[u32]>);

impl NameIndex {
    /// Lists up to this long are scanned: faster than the index, and nearly all are
    /// (a prim's properties scan further, [`PrimSpec::SCANNED_PROPERTIES`]).
    const SCANNED: usize = 16;

    /// The first item of `items` named `name`.
    pub fn find<'a, T>(
        &self,
        items: &'a [T],
        name_of: impl Fn(&T) -> &str,
        name: &str,
    ) -> Option<&'a T> {
        Some(&items[self.position(items, name_of, name)?])
    }

    /// The position in `items` of the first item named `name`.
    pub fn position<T>(
        &self,
        items: &[T],
        name_of: impl Fn(&T) -> &str,
        name: &str,
    ) -> Option<usize> {
        if items.len() <= Self::SCANNED || items.len() > u32::MAX as usize {
            return items.iter().position(|i| name_of(i) == name);
        }
        let SortedOrder(order) = &**self.0.get_or_init(|| {
            let mut order: Vec<u32> = (0..items.len() as u32).collect();
            // Stable: among equal names the first authored stays first.
            order.sort_by(|&a, &b| name_of(&items[a as usize]).cmp(name_of(&items[b as usize])));
            Box::new(SortedOrder(order.into()))
        });
        if order.len() != items.len() {
            return items.iter().position(|i| name_of(i) == name);
        }
        let at = order.partition_point(|&i| name_of(&items[i as usize]) < name);
        let found = *order.get(at)? as usize;
        (name_of(&items[found]) == name).then_some(found)
    }
}

/// A prim's name indexes of its children and of its properties, allocated together on the
/// first lookup of a list too long to scan: one pointer and its lock on every prim, not two.
/// A cache, like [`NameIndex`].
#[derive(Default)]
pub struct PrimIndexes(OnceLock<Box<PrimIndexPair>>);

#[derive(Default)]
pub struct PrimIndexPair {
    children: NameIndex,
    properties: NameIndex,
}

impl PrimIndexes {
    /// The indexes for a list of `len` items; None when it is short enough to scan
    /// ([`NameIndex::SCANNED`]; a caller may scan longer lists before asking).
    fn of(&self, len: usize) -> Option<&PrimIndexPair> {
        (len > NameIndex::SCANNED).then(|| &**self.0.get_or_init(Box::default))
    }
}

/// A cache of the data beside it: clones start empty, every two compare equal, and Debug
/// shows only the type, so the records that hold one clone, compare and print as their data.
macro_rules! cache_of_its_record {
    ($($cache:ident),*) => {$(
        impl Clone for $cache {
            fn clone(&self) -> Self {
                $cache::default()
            }
        }

        impl PartialEq for $cache {
            fn eq(&self, _: &Self) -> bool {
                true
            }
        }

        impl std::fmt::Debug for $cache {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(stringify!($cache))
            }
        }
    )*};
}

cache_of_its_record!(NameIndex, PrimIndexes);

#[derive(Clone, Debug, PartialEq)]
pub struct PrimSpec {
    pub specifier: Specifier,
    /// Empty when untyped. Interned: a layer has a few dozen prim types.
    pub type_name: Spanned<Name>,
    pub name: String,
    pub name_span: Span,
    /// From the specifier keyword to the closing brace.
    pub span: Span,
    pub fields: Fields,
    /// A boxed slice: read once, and 8 bytes less than a vector on every prim.
    pub properties: Box<[PropertySpec]>,
    pub children: Vec<PrimSpec>,
    pub variant_sets: ThinList<VariantSetSpec>,
    /// Read through [`Self::name_children_order`] and [`Self::property_order`].
    pub orders: Option<Box<PrimOrders>>,
    pub indexes: PrimIndexes,
}

/// Drops the prims below with a loop, not a recursion: a layer may nest prims far deeper
/// (5.8 * 10^4 levels, as deep as usd-core reads) than a thread's stack could recurse.
/// The lists are taken whole, never copied: one may hold 10^5 prims.
impl Drop for PrimSpec {
    fn drop(&mut self) {
        let mut lists = Vec::new();
        self.take_nested(&mut lists);
        while let Some(list) = lists.last_mut() {
            match list.pop() {
                // Dropped at the end of the turn, with nothing nested left in it.
                Some(mut prim) => prim.take_nested(&mut lists),
                None => drop(lists.pop()),
            }
        }
    }
}

impl PrimSpec {
    /// Moves the list of child prims, and the variants' prims, onto `lists`.
    fn take_nested(&mut self, lists: &mut Vec<Vec<PrimSpec>>) {
        if !self.children.is_empty() {
            lists.push(std::mem::take(&mut self.children));
        }
        for set in self.variant_sets.iter_mut() {
            lists.push(set.variants.drain(..).map(|variant| variant.prim).collect());
        }
    }
}

/// A prim's `reorder nameChildren` and `reorder properties` lists: rarely authored, so one
/// pointer on every prim holds both.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrimOrders {
    pub name_children: Option<Box<[String]>>,
    pub properties: Option<Box<[String]>>,
}

impl PrimSpec {
    /// An empty spec whose header (`def Type "name"`) starts at `start`.
    pub fn new(
        specifier: Specifier,
        type_name: Spanned<Name>,
        name: String,
        name_span: Span,
        start: usize,
    ) -> Self {
        PrimSpec {
            specifier,
            type_name,
            name,
            name_span,
            span: Span::new(start, start),
            fields: Fields::default(),
            properties: Box::default(),
            children: Vec::new(),
            variant_sets: ThinList::default(),
            orders: None,
            indexes: PrimIndexes::default(),
        }
    }

    pub fn name_children_order(&self) -> Option<&[String]> {
        self.orders.as_ref()?.name_children.as_deref()
    }

    pub fn property_order(&self) -> Option<&[String]> {
        self.orders.as_ref()?.properties.as_deref()
    }

    /// Properties up to this many are scanned: a name is told apart by its length and
    /// two loads (no `memcmp` call), cheaper than the index's search and its sort.
    const SCANNED_PROPERTIES: usize = 32;

    pub fn property(&self, name: &str) -> Option<&PropertySpec> {
        let properties = &self.properties;
        let indexes = (properties.len() > Self::SCANNED_PROPERTIES)
            .then(|| self.indexes.of(properties.len()))
            .flatten();
        match indexes {
            Some(indexes) => indexes
                .properties
                .find(properties, PropertySpec::name, name),
            None => {
                (properties.iter()).find(|p| same_short_text(p.name().as_bytes(), name.as_bytes()))
            }
        }
    }

    pub fn child(&self, name: &str) -> Option<&PrimSpec> {
        Some(&self.children[self.child_position(name)?])
    }

    /// The position of the child named `name` among [`Self::children`].
    pub fn child_position(&self, name: &str) -> Option<usize> {
        match self.indexes.of(self.children.len()) {
            Some(indexes) => indexes.children.position(&self.children, |c| &c.name, name),
            None => self.children.iter().position(|c| c.name == name),
        }
    }
}

/// One layer as read from text.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layer {
    pub fields: Fields,
    pub sublayers: Vec<SubLayer>,
    pub root_prims: Vec<PrimSpec>,
    pub root_prim_order: Option<Vec<String>>,
    pub root_index: NameIndex,
    /// Nested past what any caller's stack takes ([`super::STACK_SAFE_DEPTH`]): read, and
    /// dropped, on a thread with a deep stack.
    pub nested_deep: bool,
}

/// Values nest as deep as usd-core reads (10^5 lists) and drop recursively: a layer read
/// on the deep stack is dropped on one too, whatever thread lets it go.
impl Drop for Layer {
    fn drop(&mut self) {
        if !self.nested_deep {
            return;
        }
        let contents = (
            std::mem::take(&mut self.fields),
            std::mem::take(&mut self.root_prims),
        );
        let dropper = std::thread::Builder::new()
            .stack_size(super::lex::DEEP_READ_STACK_BYTES)
            .spawn(move || drop(contents));
        // Without a thread for it (out of memory), here.
        if let Ok(dropper) = dropper {
            let _ = dropper.join();
        }
    }
}

impl Layer {
    /// The `defaultPrim` token, if one is authored (a path value is not a prim name).
    pub fn default_prim(&self) -> Option<&str> {
        match self.fields.value("defaultPrim") {
            Some(Value::Token(name)) => Some(name),
            Some(Value::String(name)) => Some(name),
            _ => None,
        }
    }

    pub fn root_prim(&self, name: &str) -> Option<&PrimSpec> {
        self.root_index.find(&self.root_prims, |p| &p.name, name)
    }
}

/// One element of a prim path: a child name or a variant selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathElement<'a> {
    Child(&'a str),
    Variant(&'a str, &'a str),
}

/// Splits an absolute prim path (`/A/B{v=x}C`) into its elements; None if malformed.
pub fn prim_path_elements(path: &str) -> Option<Vec<PathElement<'_>>> {
    PrimPathElements::new(path)?.collect()
}

/// The elements of an absolute prim path, one at a time: a lookup walks the namespace as it
/// reads the path, without a vector of elements (compose looks a site up for every prim). A
/// malformed element is yielded as `None` and ends the walk.
struct PrimPathElements<'a> {
    rest: &'a str,
}

impl<'a> PrimPathElements<'a> {
    fn new(path: &'a str) -> Option<Self> {
        Some(PrimPathElements {
            rest: path.strip_prefix('/')?,
        })
    }

    fn element(&mut self) -> Option<PathElement<'a>> {
        if let Some(r) = self.rest.strip_prefix('{') {
            let close = r.find('}')?;
            let (set, selection) = r[..close].split_once('=')?;
            self.rest = &r[close + 1..];
            return Some(PathElement::Variant(set.trim(), selection.trim()));
        }
        let rest = self.rest.strip_prefix('/').unwrap_or(self.rest);
        let end = rest.find(['/', '{']).unwrap_or(rest.len());
        if end == 0 {
            return None;
        }
        self.rest = &rest[end..];
        Some(PathElement::Child(&rest[..end]))
    }
}

impl<'a> Iterator for PrimPathElements<'a> {
    type Item = Option<PathElement<'a>>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let element = self.element();
        if element.is_none() {
            self.rest = "";
        }
        Some(element)
    }
}

impl PrimSpec {
    pub fn variant(&self, set: &str, name: &str) -> Option<&PrimSpec> {
        self.variant_sets
            .iter()
            .find(|s| s.name == set)?
            .variants
            .iter()
            .find(|v| v.name == name)
            .map(|v| &v.prim)
    }
}

impl Layer {
    /// The prim spec at an absolute path, through variants (`/A{v=x}B`).
    pub fn prim_at(&self, path: &str) -> Option<&PrimSpec> {
        let mut elements = PrimPathElements::new(path)?;
        let PathElement::Child(first) = elements.next()?? else {
            return None;
        };
        let mut prim = self.root_prim(first)?;
        for element in elements {
            prim = match element? {
                PathElement::Child(name) => prim.child(name)?,
                PathElement::Variant(set, name) => prim.variant(set, name)?,
            };
        }
        Some(prim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index answers as the linear scan does, on short and long lists, for present,
    /// missing and repeated names, and falls back to scanning when the list has grown.
    #[test]
    fn name_index_finds_what_a_scan_finds() {
        for count in [3, NameIndex::SCANNED + 1, 500] {
            let mut names: Vec<String> = (0..count).rev().map(|i| format!("n{i}")).collect();
            names.push("n1".to_string());
            let index = NameIndex::default();
            for probe in ["n0", "n1", "n2", "missing", "", "n1x"] {
                let scanned = names.iter().position(|n| n == probe);
                let found = index
                    .find(&names, |n| n, probe)
                    .map(|n| n as *const String as usize);
                let expected = scanned.map(|i| &names[i] as *const String as usize);
                assert_eq!(found, expected, "{count} names, {probe:?}");
            }
            names.push("late".to_string());
            assert!(index.find(&names, |n| n, "late").is_some(), "{count}");
        }
    }

    /// A prim with as many children as properties, both past the scanned length: each
    /// lookup uses its own list's index, and a short list is scanned without building one.
    #[test]
    fn prim_lookups_index_children_and_properties_apart() {
        let count = NameIndex::SCANNED.max(PrimSpec::SCANNED_PROPERTIES) + 4;
        let mut text = String::from("#usda 1.0\ndef \"P\" {\n");
        // Authored in opposite orders, so the two lists sort differently.
        for i in 0..count {
            let child = count - 1 - i;
            text.push_str(&format!(
                "    float p{i} = {i}\n    def \"c{child}\" {{}}\n"
            ));
        }
        text.push_str("}\ndef \"Short\" {\n    float p0 = 0\n    def \"c0\" {}\n}\n");
        let layer = crate::usda::parse_layer(&text, crate::usda::HeaderMode::Usda).expect("layer");
        let prim = layer.root_prim("P").unwrap();
        for i in 0..count {
            assert_eq!(prim.child(&format!("c{i}")).unwrap().name, format!("c{i}"));
            assert_eq!(
                prim.property(&format!("p{i}")).unwrap().name(),
                format!("p{i}")
            );
        }
        assert!(prim.child("p1").is_none() && prim.property("c1").is_none());
        assert!(prim.indexes.0.get().is_some());
        let short = layer.root_prim("Short").unwrap();
        assert!(short.child("c0").is_some() && short.property("p0").is_some());
        assert!(short.child("c1").is_none() && short.property("p1").is_none());
        assert!(short.indexes.0.get().is_none());
    }

    /// A layer holds a record per prim and per property (a million of them in a 100 MB
    /// layer): a field added to either must be paid for knowingly.
    #[test]
    fn spec_records_stay_small() {
        use std::mem::size_of;
        assert_eq!(size_of::<NameIndex>(), 16);
        assert_eq!(size_of::<PrimIndexes>(), 16);
        assert!(size_of::<PrimSpec>() <= 144, "{}", size_of::<PrimSpec>());
        assert!(size_of::<Field>() <= 56, "{}", size_of::<Field>());
        assert!(
            size_of::<PropertySpec>() <= 40,
            "{}",
            size_of::<PropertySpec>()
        );
        assert!(size_of::<ValueSlot>() <= 24, "{}", size_of::<ValueSlot>());
    }

    #[test]
    fn path_elements() {
        assert_eq!(
            prim_path_elements("/A/B{v=x}C").unwrap(),
            vec![
                PathElement::Child("A"),
                PathElement::Child("B"),
                PathElement::Variant("v", "x"),
                PathElement::Child("C")
            ]
        );
        assert!(prim_path_elements("A").is_none());
        assert!(prim_path_elements("/A//B").is_none());
        assert!(prim_path_elements("/A{v}B").is_none());
        assert_eq!(prim_path_elements("/"), Some(Vec::new()));
    }

    /// A lookup walks the path as it reads it: found through variants, and not found for a
    /// missing prim or a malformed path, even one whose good start names a prim.
    #[test]
    fn prim_at_walks_children_and_variants() {
        let text = "#usda 1.0\ndef \"A\" (\n    variantSets = \"v\"\n)\n{\n    variantSet \"v\" = {\n        \"x\" {\n            def \"C\" {}\n        }\n    }\n    def \"B\" {}\n}\n";
        let layer = crate::usda::parse_layer(text, crate::usda::HeaderMode::Usda).expect("layer");
        assert_eq!(layer.prim_at("/A/B").map(|p| p.name.as_str()), Some("B"));
        assert_eq!(
            layer.prim_at("/A{v=x}C").map(|p| p.name.as_str()),
            Some("C")
        );
        for missing in ["/", "/A/D", "/A{v=y}C", "/A/B/", "/A//B", "/A{v}C", "A"] {
            assert!(layer.prim_at(missing).is_none(), "{missing}");
        }
    }

    fn op(edits: &[(ListOpKind, &[&str])]) -> ListOp<String> {
        ListOp {
            edits: edits
                .iter()
                .map(|(kind, items)| ListEdit {
                    kind: *kind,
                    items: items
                        .iter()
                        .map(|s| Spanned::new(s.to_string(), Span::default()))
                        .collect(),
                    span: Span::default(),
                })
                .collect(),
        }
    }

    /// SdfListOp's rules applied the plain way, a scan per item: what the hashed
    /// application of long lists must reproduce.
    fn apply_by_scanning(op: &ListOp<String>, weaker: &[String]) -> Vec<String> {
        let values = |kind| {
            op.items(kind)
                .map(|e| e.items.iter().map(|i| i.value.clone()).collect::<Vec<_>>())
        };
        let unique = |items: Vec<String>| {
            let mut out: Vec<String> = Vec::new();
            for item in items {
                if !out.contains(&item) {
                    out.push(item);
                }
            }
            out
        };
        if op.is_explicit() {
            return unique(values(ListOpKind::Explicit).unwrap_or_default());
        }
        let mut result = weaker.to_vec();
        if let Some(deleted) = values(ListOpKind::Delete) {
            result.retain(|v| !deleted.contains(v));
        }
        for v in values(ListOpKind::Add).unwrap_or_default() {
            if !result.contains(&v) {
                result.push(v);
            }
        }
        if let Some(prepended) = values(ListOpKind::Prepend) {
            let prepended = unique(prepended);
            result.retain(|v| !prepended.contains(v));
            result.splice(0..0, prepended);
        }
        if let Some(appended) = values(ListOpKind::Append) {
            let appended = unique(appended);
            result.retain(|v| !appended.contains(v));
            result.extend(appended);
        }
        if let Some(order) = values(ListOpKind::Reorder) {
            let order = unique(order.into_iter().filter(|o| result.contains(o)).collect());
            if !order.is_empty() {
                let mut out = Vec::new();
                let mut placed = false;
                for item in &result {
                    if order.contains(item) {
                        if !placed {
                            out.extend(order.iter().cloned());
                            placed = true;
                        }
                    } else {
                        out.push(item.clone());
                    }
                }
                result = out;
            }
        }
        result
    }

    /// Random list ops over random weaker lists, short and long (past the scanned size,
    /// with repeats): the hashed application gives what scanning gives.
    #[test]
    fn long_list_ops_apply_as_short_ones_do() {
        let mut seeded = crate::seeded::Seeded::new(0x853c_49e6_748f_ea9b);
        let mut next = |bound: usize| seeded.below(bound);
        let kinds = [
            ListOpKind::Explicit,
            ListOpKind::Delete,
            ListOpKind::Add,
            ListOpKind::Prepend,
            ListOpKind::Append,
            ListOpKind::Reorder,
        ];
        for round in 0..600 {
            let pool = 5 + next(80);
            let item = |n: &mut dyn FnMut(usize) -> usize| format!("i{}", n(pool));
            let weaker: Vec<String> = (0..next(70)).map(|_| item(&mut next)).collect();
            let edits: Vec<ListEdit<String>> = (0..1 + next(4))
                .map(|_| ListEdit {
                    kind: kinds[next(kinds.len())],
                    items: (0..next(60))
                        .map(|_| Spanned::new(item(&mut next), Span::default()))
                        .collect(),
                    span: Span::default(),
                })
                .collect();
            let op = ListOp { edits };
            assert_eq!(
                op.clone().apply(weaker.clone()),
                apply_by_scanning(&op, &weaker),
                "round {round}"
            );
        }
    }

    #[test]
    fn list_op_application() {
        let weaker = vec!["a".to_string(), "b".to_string(), "c".to_string()];
        let edits = op(&[
            (ListOpKind::Delete, &["b"]),
            (ListOpKind::Prepend, &["c", "x"]),
            (ListOpKind::Append, &["a"]),
        ]);
        assert_eq!(edits.apply(weaker.clone()), vec!["c", "x", "a"]);
        let explicit = op(&[
            (ListOpKind::Prepend, &["z"]),
            (ListOpKind::Explicit, &["q", "q"]),
        ]);
        assert_eq!(explicit.apply(weaker.clone()), vec!["q"]);
        let reorder = op(&[(ListOpKind::Reorder, &["c", "a"])]);
        assert_eq!(reorder.apply(weaker), vec!["c", "a", "b"]);
    }
}
