//! Interned names for the property records: a layer with a million properties has a few
//! dozen distinct property names and type names, so each record holds a shared handle
//! instead of its own heap string.

use std::borrow::Borrow;
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::Deref;
use std::sync::Arc;

use super::lex::is_attribute_head_text;
use super::types::{ValueType, value_type};
use crate::value::{Shared, Value};

/// A property name. Equal names read from one layer share one allocation; names compare,
/// hash and print as their text. One pointer (to the shared text's box), not the two of
/// an `Arc<str>`: a million property records each hold one.
#[derive(Clone, PartialOrd, Ord)]
pub struct Name(Arc<Box<str>>);

impl Name {
    pub fn new(text: &str) -> Self {
        Name(Arc::new(text.into()))
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Where the text is allocated: the same for names of one [`NameTable`] exactly when
    /// they are equal.
    pub(crate) fn address(&self) -> usize {
        Arc::as_ptr(&self.0) as usize
    }

    /// Whether both are the same interned allocation. For names from one [`NameTable`]
    /// that is equality, without comparing bytes.
    pub(crate) fn is_same(&self, other: &Name) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Deref for Name {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl Borrow<str> for Name {
    fn borrow(&self) -> &str {
        &self.0
    }
}

impl AsRef<str> for Name {
    fn as_ref(&self) -> &str {
        &self.0
    }
}

impl PartialEq for Name {
    fn eq(&self, other: &Name) -> bool {
        // Interned names are usually the same allocation: skip the byte compare then.
        Arc::ptr_eq(&self.0, &other.0) || self.as_str() == other.as_str()
    }
}

impl Eq for Name {}

/// Hashes as the text, as `Borrow<str>` requires.
impl std::hash::Hash for Name {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.as_str().hash(state);
    }
}

impl PartialEq<str> for Name {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for Name {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<String> for Name {
    fn eq(&self, other: &String) -> bool {
        self.as_str() == other.as_str()
    }
}

impl PartialEq<Name> for str {
    fn eq(&self, other: &Name) -> bool {
        self == other.as_str()
    }
}

impl PartialEq<Name> for &str {
    fn eq(&self, other: &Name) -> bool {
        *self == other.as_str()
    }
}

impl PartialEq<Name> for String {
    fn eq(&self, other: &Name) -> bool {
        self.as_str() == other.as_str()
    }
}

impl From<&str> for Name {
    fn from(text: &str) -> Self {
        Name::new(text)
    }
}

impl From<String> for Name {
    fn from(text: String) -> Self {
        Name(Arc::new(text.into_boxed_str()))
    }
}

impl From<Name> for String {
    fn from(name: Name) -> Self {
        name.as_str().to_string()
    }
}

impl serde::Serialize for Name {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self.as_str(), f)
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

/// An attribute's type name as authored (`color3f`, `float[]`, `Point[]`), with the value
/// type it names in the type table (None for a name usd-core does not know). One pointer:
/// the text and the looked-up type are shared by every attribute of that type name.
#[derive(Clone)]
pub struct TypeName(Arc<TypeNameEntry>);

struct TypeNameEntry {
    text: Box<str>,
    value_type: Option<ValueType>,
}

impl TypeName {
    pub fn new(text: &str) -> Self {
        TypeName(Arc::new(TypeNameEntry {
            text: text.into(),
            value_type: value_type(text),
        }))
    }

    pub fn as_str(&self) -> &str {
        &self.0.text
    }

    /// The value type from the type table, looked up once when the name was first read.
    pub fn value_type(&self) -> Option<ValueType> {
        self.0.value_type
    }
}

impl Deref for TypeName {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0.text
    }
}

impl Borrow<str> for TypeName {
    fn borrow(&self) -> &str {
        &self.0.text
    }
}

impl AsRef<str> for TypeName {
    fn as_ref(&self) -> &str {
        &self.0.text
    }
}

impl PartialEq for TypeName {
    fn eq(&self, other: &TypeName) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.text == other.0.text
    }
}

impl Eq for TypeName {}

/// Hashes as the text, as `Borrow<str>` requires.
impl std::hash::Hash for TypeName {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.text.hash(state);
    }
}

impl PartialEq<str> for TypeName {
    fn eq(&self, other: &str) -> bool {
        &*self.0.text == other
    }
}

impl PartialEq<&str> for TypeName {
    fn eq(&self, other: &&str) -> bool {
        &*self.0.text == *other
    }
}

impl From<&str> for TypeName {
    fn from(text: &str) -> Self {
        TypeName::new(text)
    }
}

impl serde::Serialize for TypeName {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.0.text)
    }
}

impl fmt::Display for TypeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&*self.0.text, f)
    }
}

impl fmt::Debug for TypeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&*self.0.text, f)
    }
}

/// Where a property's parts start in its first statement, in bytes past the statement's
/// start, and its two flags. Statements written alike (`float inputs:intensity = 1`) have
/// one layout, so a property's key holds it instead of each of a million records; a part
/// written where its key does not say (or out of a `u16`'s reach) is kept whole in the
/// record's extras box.
///
/// One word, compared at once when a key is looked up: the name's start in bits 0-15, the
/// value's in 16-31, the type name's in 32-45, the flags in 46 and 47.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Layout(u64);

impl Layout {
    const VALUE: u32 = 16;
    const TYPE: u32 = 32;
    const CUSTOM: u64 = 1 << 46;
    const UNIFORM: u64 = 1 << 47;
    const TYPE_LIMIT: usize = 1 << 14;

    /// A part's start if it is in reach, else 0.
    #[inline(always)]
    fn reach(start: usize, limit: usize) -> u64 {
        if start < limit { start as u64 } else { 0 }
    }

    /// Parts starting `name`, `type_start` and `value` bytes into the statement. One out
    /// of reach is held as 0: the record then finds its own position differs and keeps it.
    #[inline(always)]
    pub(crate) fn new(
        name: usize,
        type_start: usize,
        value: usize,
        custom: bool,
        uniform: bool,
    ) -> Self {
        Layout(
            Self::reach(name, 1 << 16)
                | Self::reach(value, 1 << 16) << Self::VALUE
                | Self::reach(type_start, Self::TYPE_LIMIT) << Self::TYPE,
        )
        .with_flags(custom, uniform)
    }

    #[inline(always)]
    pub(crate) fn name(self) -> usize {
        (self.0 & 0xffff) as usize
    }

    #[inline(always)]
    pub(crate) fn value(self) -> usize {
        (self.0 >> Self::VALUE & 0xffff) as usize
    }

    #[inline(always)]
    pub(crate) fn type_start(self) -> usize {
        (self.0 >> Self::TYPE) as usize & (Self::TYPE_LIMIT - 1)
    }

    pub(crate) fn custom(self) -> bool {
        self.0 & Self::CUSTOM != 0
    }

    pub(crate) fn uniform(self) -> bool {
        self.0 & Self::UNIFORM != 0
    }

    #[inline(always)]
    pub(crate) fn with_flags(self, custom: bool, uniform: bool) -> Self {
        let custom = if custom { Self::CUSTOM } else { 0 };
        let uniform = if uniform { Self::UNIFORM } else { 0 };
        Layout(self.0 & !(Self::CUSTOM | Self::UNIFORM) | custom | uniform)
    }

    pub(crate) fn with_value(self, value: usize) -> Self {
        let cleared = self.0 & !(0xffff << Self::VALUE);
        Layout(cleared | Self::reach(value, 1 << 16) << Self::VALUE)
    }

    fn same_flags(self, other: Layout) -> bool {
        (self.0 ^ other.0) & (Self::CUSTOM | Self::UNIFORM) == 0
    }
}

/// A property's name and, for an attribute, its type name, its flags and where its
/// parts were written, behind one pointer: a layer has a few hundred distinct keys among a
/// million property records, so each record holds one shared handle.
#[derive(Clone)]
pub(crate) struct PropertyKey(Arc<KeyEntry>);

struct KeyEntry {
    /// The name's text again, in the entry: comparing a record's name is then one hop
    /// from the record, as it was when the record held the name.
    text: Box<str>,
    name: Name,
    type_name: Option<TypeName>,
    layout: Layout,
}

impl PropertyKey {
    #[inline]
    pub(crate) fn text(&self) -> &str {
        &self.0.text
    }

    #[inline]
    pub(crate) fn name(&self) -> &Name {
        &self.0.name
    }

    #[inline]
    pub(crate) fn type_name(&self) -> Option<&TypeName> {
        self.0.type_name.as_ref()
    }

    #[inline]
    pub(crate) fn layout(&self) -> Layout {
        self.0.layout
    }

    /// The same name and type with another layout, not interned: for a flag a later
    /// statement changes, which is rare.
    pub(crate) fn with_layout(&self, layout: Layout) -> PropertyKey {
        PropertyKey(Arc::new(KeyEntry {
            text: self.0.text.clone(),
            name: self.0.name.clone(),
            type_name: self.0.type_name.clone(),
            layout,
        }))
    }

    /// Whether its type name is written `type_name` (None: a relationship).
    fn has_type(&self, type_name: Option<&str>) -> bool {
        match (self.0.type_name.as_deref(), type_name) {
            (Some(own), Some(written)) => same_short_text(own.as_bytes(), written.as_bytes()),
            (own, written) => own.is_none() && written.is_none(),
        }
    }
}

/// `a == b`, for texts as short as type and property names (`float`,
/// `inputs:shaping:cone:angle`), by two loads of fixed size that may overlap instead of
/// a `memcmp` call, which costs more than the compare of a few bytes. The last bytes
/// first: names of one namespace share their first.
#[inline(always)]
pub(crate) fn same_short_text(a: &[u8], b: &[u8]) -> bool {
    let n = a.len();
    if n != b.len() {
        return false;
    }
    if (4..=8).contains(&n) {
        return a.last_chunk::<4>() == b.last_chunk::<4>()
            && a.first_chunk::<4>() == b.first_chunk::<4>();
    }
    if (8..=16).contains(&n) {
        return a.last_chunk::<8>() == b.last_chunk::<8>()
            && a.first_chunk::<8>() == b.first_chunk::<8>();
    }
    if (16..=32).contains(&n) {
        return a.last_chunk::<16>() == b.last_chunk::<16>()
            && a.first_chunk::<16>() == b.first_chunk::<16>();
    }
    a == b
}

/// A multiply-rotate hash over eight bytes at a time (the FxHash scheme): names are short
/// and come from the layer being read, so hash flooding is not a concern here, and
/// SipHash would cost more than the allocation interning saves.
#[derive(Default)]
pub(crate) struct NameHasher(u64);

impl NameHasher {
    const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(Self::SEED);
    }

    /// The hash of one name's bytes, for tables that hash a name themselves.
    pub(crate) fn hash_of(name: &str) -> u64 {
        let mut hasher = NameHasher::default();
        hasher.write(name.as_bytes());
        hasher.finish()
    }
}

impl Hasher for NameHasher {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for chunk in &mut chunks {
            let mut word = [0u8; 8];
            word.copy_from_slice(chunk);
            self.add(u64::from_le_bytes(word));
        }
        let rest = chunks.remainder();
        let word = tail_word(bytes, rest.len());
        // The length tells `a` from `a\0`.
        self.add(word ^ ((rest.len() as u64) << 59));
    }

    fn write_u8(&mut self, byte: u8) {
        self.add(u64::from(byte));
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// The last `n` (< 8) bytes of `bytes` as a little-endian word, from loads of fixed
/// size that may overlap (a copy of a variable length would be a memcpy call, a byte
/// loop a dozen instructions a byte).
#[inline(always)]
fn tail_word(bytes: &[u8], n: usize) -> u64 {
    if n == 0 {
        return 0;
    }
    if let Some(at) = bytes.len().checked_sub(8) {
        let word = u64::from_le_bytes(bytes[at..].try_into().unwrap_or_default());
        return word >> (8 * (8 - n));
    }
    // Shorter than a word: the tail is all of it.
    let tail = &bytes[bytes.len() - n..];
    if n < 4 {
        let byte = |at: usize| u64::from(tail[at]) << (8 * at);
        return byte(0) | byte(n / 2) | byte(n - 1);
    }
    let u32_at = |at: usize| {
        let four = &tail[at..at + 4];
        u64::from(u32::from_le_bytes(four.try_into().unwrap_or_default()))
    };
    u32_at(0) | (u32_at(n - 4) << (8 * (n - 4)))
}

/// A hash of a statement head's text from three words of it (the first, the middle
/// and the last eight bytes) and its length: all of a text up to 24 bytes, and for a
/// longer one (`uniform token[] xformOpOrder`) enough to tell a layer's few hundred
/// heads apart, for about a third of [`NameHasher`]'s cost over the whole text. Texts
/// that share these words still differ by the table's compare of the texts.
#[derive(Default)]
pub(crate) struct HeadTextHasher(u64);

impl Hasher for HeadTextHasher {
    fn write(&mut self, bytes: &[u8]) {
        let n = bytes.len();
        let mut hasher = NameHasher(n as u64);
        if n < 8 {
            hasher.add(tail_word(bytes, n));
        } else {
            let word =
                |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap_or_default());
            hasher.add(word(0));
            hasher.add(word(n / 2 - 4));
            hasher.add(word(n - 8));
        }
        self.0 = hasher.0;
    }

    /// The end mark a `str` adds after its bytes: the length is in the hash already.
    fn write_u8(&mut self, _: u8) {}

    fn finish(&self) -> u64 {
        self.0
    }
}

pub(crate) type NameSet<T> = HashSet<T, BuildHasherDefault<NameHasher>>;

/// The keys of one property name: the first read in place (nearly always the only one).
struct KeysOfName {
    first: PropertyKey,
    more: Vec<PropertyKey>,
}

/// The names of one read: each distinct text is allocated once.
pub(crate) struct NameTable {
    names: NameSet<Name>,
    type_names: NameSet<TypeName>,
    /// Property keys by name, one for each type name the name is read with (nearly
    /// always one): found by the name's text alone, as interning the name was.
    keys: HashMap<Name, KeysOfName, BuildHasherDefault<NameHasher>>,
    /// Short token arrays, by the hash of their texts: a layer repeats a few of them on
    /// every prim (`xformOpOrder`), a hundred thousand times in a large one.
    token_arrays: HashMap<u64, Vec<Shared<Value>>, BuildHasherDefault<NameHasher>>,
    /// The same arrays by the text they were read from (`["xformOp:translate"]`): a text
    /// read before is the same array again, without reading its strings.
    token_array_texts: HashMap<Box<str>, Shared<Value>, BuildHasherDefault<NameHasher>>,
    /// Attribute statement heads read before, by their text (`uniform token[]
    /// xformOpOrder`): the same text reads to the same key again. The position in
    /// `kept_heads`.
    attribute_heads: HashMap<Box<str>, u32, BuildHasherDefault<HeadTextHasher>>,
    kept_heads: Vec<KeptHead>,
    /// The kept head of the last statement found or kept (`NO_HEAD`: none yet).
    last_head: u32,
}

/// A kept attribute head, its text, and the kept heads that followed it last: prims
/// alike repeat their statements in the same order (`xformOp:translate`, then
/// `xformOp:rotateXYZ`), so the statement after this one is tried as one of these first,
/// by its text's bytes, before its text is cut and looked up.
struct KeptHead {
    text: Box<str>,
    head: AttributeHead,
    /// The latest first; `NO_HEAD` where there is none.
    next: [u32; 2],
}

/// No kept head.
const NO_HEAD: u32 = u32::MAX;

impl Default for NameTable {
    fn default() -> Self {
        NameTable {
            names: NameSet::default(),
            type_names: NameSet::default(),
            keys: HashMap::default(),
            token_arrays: HashMap::default(),
            token_array_texts: HashMap::default(),
            attribute_heads: HashMap::default(),
            kept_heads: Vec::new(),
            last_head: NO_HEAD,
        }
    }
}

/// What an attribute statement's head (`custom`? `uniform`? Type Name) reads to: the
/// property's key, the layout it was looked up with (the key's own may differ), and
/// where the type name and the name are, in bytes past the statement's start.
#[derive(Clone)]
pub(crate) struct AttributeHead {
    pub(crate) key: PropertyKey,
    pub(crate) layout: Layout,
    pub(crate) type_start: u32,
    pub(crate) type_end: u32,
    pub(crate) name_start: u32,
}

impl NameTable {
    /// Token arrays up to this long are shared; longer ones rarely repeat.
    const SHARED_TOKENS: usize = 16;

    /// The longest text of a token array kept by its text, in bytes.
    const KEPT_ARRAY_TEXT: usize = 512;

    /// Keys of one name with their own layout, past the first.
    const LAYOUTS_PER_NAME: usize = 16;

    /// Attribute heads kept by their text, at most: a layer repeats a few hundred; one
    /// of unique names would only fill the table.
    const KEPT_HEADS: usize = 4096;

    pub(crate) fn name(&mut self, text: &str) -> Name {
        if let Some(name) = self.names.get(text) {
            return name.clone();
        }
        let name = Name::new(text);
        self.names.insert(name.clone());
        name
    }

    pub(crate) fn type_name(&mut self, text: &str) -> TypeName {
        if let Some(type_name) = self.type_names.get(text) {
            return type_name.clone();
        }
        let type_name = TypeName::new(text);
        self.type_names.insert(type_name.clone());
        type_name
    }

    /// The key of a property named `name`, of the type written `type_name` (None for a
    /// relationship), written with `layout`, which this table interned. One lookup when
    /// the key is known (nearly always): the type name is interned only on a miss, and
    /// the name only on a miss of every key of it.
    pub(crate) fn property_key(
        &mut self,
        name: &str,
        type_name: Option<&str>,
        layout: Layout,
    ) -> PropertyKey {
        let fits = |key: &PropertyKey| key.has_type(type_name) && key.0.layout == layout;
        if let Some(keys) = self.keys.get(name) {
            if fits(&keys.first) {
                return keys.first.clone();
            }
            if let Some(key) = keys.more.iter().find(|key| fits(key)) {
                return key.clone();
            }
        }
        let type_name = type_name.map(|text| self.type_name(text));
        let new_key = |name: &Name| {
            PropertyKey(Arc::new(KeyEntry {
                text: name.as_str().into(),
                name: name.clone(),
                type_name: type_name.clone(),
                layout,
            }))
        };
        if let Some(keys) = self.keys.get_mut(name) {
            // A name written in many layouts takes a key of its type and flags: the
            // records keep their own positions then, and the list stays short to scan.
            let type_text = type_name.as_deref();
            if keys.more.len() >= Self::LAYOUTS_PER_NAME
                && let Some(key) = std::iter::once(&keys.first)
                    .chain(&keys.more)
                    .find(|key| key.has_type(type_text) && key.0.layout.same_flags(layout))
            {
                return key.clone();
            }
            let key = new_key(keys.first.name());
            keys.more.push(key.clone());
            return key;
        }
        let name = self.name(name);
        let first = new_key(&name);
        let key = first.clone();
        let more = Vec::new();
        self.keys.insert(name, KeysOfName { first, more });
        key
    }

    /// The attribute head read before from exactly `text`, if it was kept.
    #[inline]
    pub(crate) fn attribute_head_read_from(&mut self, text: &str) -> Option<&AttributeHead> {
        let &at = self.attribute_heads.get(text)?;
        self.follow_head(at);
        Some(&self.kept_heads[at as usize].head)
    }

    /// The kept head of the statement at `start` of `bytes` when it is one of those that
    /// followed the last head found or kept, and the end of its text: the head
    /// [`Self::attribute_head_read_from`] gives for the text `attribute_head_end` cuts
    /// there, found without cutting it or hashing it.
    #[inline]
    pub(crate) fn attribute_head_after_last(
        &mut self,
        bytes: &[u8],
        start: usize,
    ) -> Option<(&AttributeHead, usize)> {
        let last = self.kept_heads.get(self.last_head as usize)?;
        let next = last.next;
        let found = next.into_iter().find(|&at| {
            (self.kept_heads.get(at as usize))
                .is_some_and(|kept| is_attribute_head_text(bytes, start, kept.text.as_bytes()))
        })?;
        self.follow_head(found);
        let kept = &self.kept_heads[found as usize];
        Some((&kept.head, start + kept.text.len()))
    }

    /// Notes that the kept head `at` came after the last one, and is the last one now.
    #[inline]
    fn follow_head(&mut self, at: u32) {
        if let Some(last) = self.kept_heads.get_mut(self.last_head as usize)
            && last.next[0] != at
        {
            last.next = [at, last.next[0]];
        }
        self.last_head = at;
    }

    /// Keeps `head`, read from `text`, for the next statement that starts with the same
    /// text, while the table has room.
    pub(crate) fn keep_attribute_head(&mut self, text: &str, head: &AttributeHead) {
        if self.kept_heads.len() < Self::KEPT_HEADS {
            let at = self.kept_heads.len() as u32;
            self.attribute_heads.insert(text.into(), at);
            self.kept_heads.push(KeptHead {
                text: text.into(),
                head: head.clone(),
                next: [NO_HEAD; 2],
            });
            self.follow_head(at);
        }
    }

    /// The token array read before from exactly `text`, if it was kept.
    pub(crate) fn token_array_read_from(&self, text: &str) -> Option<Shared<Value>> {
        self.token_array_texts.get(text).cloned()
    }

    /// Keeps `array`, read from `text`, for the next time the same text is read; only
    /// arrays short enough to be shared, from text short enough to hold.
    pub(crate) fn keep_token_array_text(&mut self, text: &str, array: &Shared<Value>) {
        if array.len() <= Self::SHARED_TOKENS && text.len() <= Self::KEPT_ARRAY_TEXT {
            self.token_array_texts.insert(text.into(), array.clone());
        }
    }

    /// An array value: one allocation shared by the equal short token arrays of this read.
    pub(crate) fn array(&mut self, items: Vec<Value>) -> Shared<Value> {
        if items.len() > Self::SHARED_TOKENS {
            return items.into();
        }
        let mut hasher = NameHasher::default();
        for item in &items {
            let Value::Token(token) = item else {
                return items.into();
            };
            hasher.write(token.as_bytes());
            hasher.write_u8(0xff);
        }
        let same = self.token_arrays.entry(hasher.finish()).or_default();
        if let Some(shared) = same.iter().find(|shared| ***shared == *items) {
            return shared.clone();
        }
        let shared: Shared<Value> = items.into();
        same.push(shared.clone());
        shared
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::usda::types::Scalar;

    /// The compare by overlapping loads is `==` on texts of every length up to past its
    /// widest load, equal or differing in any one byte or in length.
    #[test]
    fn short_texts_compare_as_equal_texts_do() {
        for n in 0..40 {
            let text: Vec<u8> = (0..n).map(|i| b'a' + i as u8).collect();
            assert!(same_short_text(&text, &text.clone()), "{n}");
            for at in 0..n {
                let mut other = text.clone();
                other[at] = b'_';
                assert!(!same_short_text(&text, &other), "{n} at {at}");
            }
            let shorter = &text[..n.saturating_sub(1)];
            assert!(n == 0 || !same_short_text(&text, shorter) && !same_short_text(shorter, &text));
        }
    }

    #[test]
    fn equal_texts_share_one_allocation() {
        let mut table = NameTable::default();
        let first = table.name("inputs:intensity");
        let second = table.name("inputs:intensity");
        assert!(Arc::ptr_eq(&first.0, &second.0));
        assert_ne!(table.name("inputs:exposure"), first);
        // Names from different tables still compare by text.
        assert_eq!(Name::new("inputs:intensity"), first);
        assert_eq!(first, "inputs:intensity");
        assert_eq!(
            format!("{first} {first:?}"),
            "inputs:intensity \"inputs:intensity\""
        );
    }

    /// A (name, type name, layout) is one key per table; the same name with another type,
    /// as a relationship, or written otherwise, is another key of the same interned name.
    #[test]
    fn property_keys_are_shared_per_name_type_and_layout() {
        let mut table = NameTable::default();
        let layout = Layout::new(6, 0, 25, false, false);
        let float = Some("float");
        let first = table.property_key("inputs:intensity", float, layout);
        let again = table.property_key("inputs:intensity", float, layout);
        assert!(Arc::ptr_eq(&first.0, &again.0));
        let double = table.type_name("double");
        let other_type = table.property_key("inputs:intensity", Some("double"), layout);
        let relationship = table.property_key("inputs:intensity", None, layout);
        let custom = table.property_key("inputs:intensity", float, layout.with_flags(true, false));
        let spaced = table.property_key("inputs:intensity", float, layout.with_value(26));
        for other in [&other_type, &relationship, &custom, &spaced] {
            assert!(!Arc::ptr_eq(&first.0, &other.0));
            assert!(first.name().is_same(other.name()));
            assert_eq!(other.text(), "inputs:intensity");
        }
        assert_eq!(other_type.type_name(), Some(&double));
        assert_eq!(relationship.type_name(), None);
        assert!(custom.layout().custom() && !custom.layout().uniform());
        assert_eq!(spaced.layout().value(), 26);
        assert!(!Arc::ptr_eq(
            &first.0,
            &table.property_key("inputs:exposure", float, layout).0
        ));
    }

    /// A name written in more layouts than the table keeps apart shares a key of its type
    /// and flags: the keys of one name stay few (a scan per statement), the flags exact.
    #[test]
    fn a_name_in_many_layouts_has_few_keys() {
        let mut table = NameTable::default();
        let mut keys: Vec<PropertyKey> = Vec::new();
        for value in 0..200 {
            for custom in [false, true] {
                let layout = Layout::new(6, 0, 8 + value, custom, false);
                let key = table.property_key("a", Some("float"), layout);
                assert_eq!(key.layout().custom(), custom);
                if !keys.iter().any(|k| Arc::ptr_eq(&k.0, &key.0)) {
                    keys.push(key);
                }
            }
        }
        assert_eq!(keys.len(), 1 + NameTable::LAYOUTS_PER_NAME);
    }

    /// Parts out of a layout's reach are held as 0, and the flags do not touch the type
    /// name's start.
    #[test]
    fn layouts_hold_what_they_reach() {
        let layout = Layout::new(70_000, Layout::TYPE_LIMIT, 65_535, true, true);
        assert_eq!(
            (layout.name(), layout.type_start(), layout.value()),
            (0, 0, 65_535)
        );
        let layout = Layout::new(9, Layout::TYPE_LIMIT - 1, 70_000, true, true);
        assert_eq!(
            (layout.name(), layout.type_start(), layout.value()),
            (9, Layout::TYPE_LIMIT - 1, 0)
        );
        assert!(layout.custom() && layout.uniform());
        let plain = layout.with_flags(false, false);
        assert!(!plain.custom() && !plain.uniform());
        assert_eq!(plain.type_start(), Layout::TYPE_LIMIT - 1);
    }

    #[test]
    fn type_names_carry_their_value_type() {
        let mut table = NameTable::default();
        let points = table.type_name("Point[]");
        assert_eq!(points, "Point[]");
        let ty = points.value_type().expect("an alias usd-core reads");
        assert!(ty.is_array);
        assert!(matches!(ty.scalar, Scalar::Vector(_, 3)));
        assert!(Arc::ptr_eq(&points.0, &table.type_name("Point[]").0));
        assert_eq!(table.type_name("notAType").value_type(), None);
        assert_eq!(table.type_name("").value_type(), None);
    }

    /// Equal short token arrays are one allocation; arrays that differ (in order, in a
    /// token, in length, or holding other values) are not merged, and a long one is its own.
    #[test]
    fn equal_short_token_arrays_share_one_allocation() {
        let mut table = NameTable::default();
        let mut array = |texts: &[&str]| {
            let items = texts.iter().map(|t| Value::Token(table.name(t))).collect();
            table.array(items)
        };
        let first = array(&["xformOp:translate", "xformOp:scale"]);
        let same = |a: &Shared<Value>, b: &Shared<Value>| std::ptr::eq(a.as_ptr(), b.as_ptr());
        assert!(same(
            &first,
            &array(&["xformOp:translate", "xformOp:scale"])
        ));
        for other in [
            &["xformOp:scale", "xformOp:translate"][..],
            &["xformOp:translate"],
            &["xformOp:translate", "xformOp:scale", "xformOp:scale"],
        ] {
            let other = array(other);
            assert!(!same(&first, &other));
            assert_ne!(*first, *other);
        }
        assert!(same(&array(&[]), &array(&[])));
        let long: Vec<String> = (0..=NameTable::SHARED_TOKENS)
            .map(|i| format!("t{i}"))
            .collect();
        let long: Vec<&str> = long.iter().map(String::as_str).collect();
        assert!(!same(&array(&long), &array(&long)));
        let strings = || vec![Value::String("a".into())];
        assert!(!same(&table.array(strings()), &table.array(strings())));
    }

    /// The layer's `xformOpOrder` values are one allocation across prims.
    #[test]
    fn a_layer_shares_its_repeated_token_arrays() {
        let text = "#usda 1.0\ndef \"A\" {\n    uniform token[] xformOpOrder = [\"xformOp:translate\"]\n}\ndef \"B\" {\n    uniform token[] xformOpOrder = [\"xformOp:translate\"]\n}\n";
        let layer = crate::usda::parse_layer(text, crate::usda::HeaderMode::Usda).expect("layer");
        let order = |prim: &str| {
            let spec = &layer.root_prim(prim).unwrap().properties[0];
            match spec.default().map(|slot| slot.value) {
                Some(super::super::model::AuthoredValue::Value(Value::Array(items))) => {
                    items.clone()
                }
                other => panic!("{other:?}"),
            }
        };
        assert!(std::ptr::eq(order("A").as_ptr(), order("B").as_ptr()));
    }

    /// The tail of a name is read by loads that may overlap: the word is the one its
    /// bytes make one by one, for every length and tail length.
    #[test]
    fn tail_words_are_the_bytes_in_order() {
        let text: Vec<u8> = (1..=40).collect();
        for len in 0..text.len() {
            let bytes = &text[..len];
            let n = len % 8;
            let by_bytes = bytes[len - n..]
                .iter()
                .rev()
                .fold(0u64, |word, &byte| (word << 8) | u64::from(byte));
            assert_eq!(tail_word(bytes, n), by_bytes, "{len}");
        }
    }

    #[test]
    fn the_hasher_tells_names_apart() {
        let hash = NameHasher::hash_of;
        assert_ne!(hash("ab"), hash("ba"));
        assert_ne!(hash(""), hash("\0"));
        assert_eq!(hash("inputs:color"), hash("inputs:color"));
    }
}
