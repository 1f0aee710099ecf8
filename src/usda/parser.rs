//! The statement grammar of USDA: layer header and metadata, prims, properties, variant
//! sets, list ops. Soft failures backtrack (return `Ok(None)`/`Ok(false)`); the places
//! where usd-core's grammar commits (`must`) return errors, so the reader accepts and
//! rejects the same files usd-core does.

use std::borrow::Cow;
use std::cmp::Ordering;
use std::collections::{HashMap, HashSet, VecDeque};
use std::hash::BuildHasherDefault;

use super::lex::{
    Cursor, DEEP_READ_STACK_BYTES, Nesting, PResult, STACK_SAFE_DEPTH, attribute_head_end,
};
use super::model::*;
use super::names::{AttributeHead, Layout, Name, NameHasher, NameTable, TypeName};
use super::path::{
    identifier_len, make_absolute_with_targets, parse_path, strip_variant_selections,
};
use super::spec_path::SpecPath;
use super::split::{self, Cancel, Chunk, ChunkParse, PARALLEL_BYTES};
use super::types::{FieldType, Scalar, ValueType, field, spec, value_type};
use super::values::parse_value_text;
use crate::source::Span;
use crate::value::Value;

/// Which header a layer may start with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeaderMode {
    /// `Sdf.Layer.FindOrOpen` on a `.usda` / `.usd` file: `#usda <version>`.
    Usda,
    /// `ImportFromString` (how usd-core reads `.sdf` text): also `#sdf 1.4.32`.
    Import,
}

/// The cookie of the `.sdf` text files usd-core imports as usda 1.0.
const SDF_COOKIE: &str = "#sdf 1.4.32";

/// `major.minor[.patch]`, each part decimal digits that fit a byte (SdfFileVersion).
fn parse_layer_version(text: &str) -> Option<(u8, u8, u8)> {
    let parts: Vec<&str> = text.split('.').collect();
    if !(2..=3).contains(&parts.len()) {
        return None;
    }
    let mut numbers = [0u8; 3];
    for (slot, part) in numbers.iter_mut().zip(&parts) {
        if part.is_empty() || !part.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        // Leading zeros are fine ("01.00"); the value must fit a byte.
        let digits = part.trim_start_matches('0');
        *slot = if digits.is_empty() {
            0
        } else {
            digits.parse().ok()?
        };
    }
    Some((numbers[0], numbers[1], numbers[2]))
}

/// What kind of spec a metadata block belongs to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum SpecKind {
    Layer,
    Prim,
    Variant,
    Attribute,
    Relationship,
}

impl SpecKind {
    fn flag(self) -> u8 {
        match self {
            SpecKind::Layer => spec::LAYER,
            SpecKind::Prim => spec::PRIM,
            SpecKind::Variant => spec::VARIANT,
            SpecKind::Attribute => spec::ATTRIBUTE,
            SpecKind::Relationship => spec::RELATIONSHIP,
        }
    }
}

/// The reader: the cursor, with the statement grammar on top.
struct Reader<'a> {
    c: Cursor<'a>,
    /// The properties of the prims being read, innermost prim last: a prim's list is
    /// moved out in one exactly sized allocation when it ends, instead of growing by
    /// doubling (copying 100-byte records) and being shrunk again.
    properties: Vec<PropertySpec>,
    /// The cuts whose prims workers are reading, in text order ([`split`]).
    chunks: VecDeque<Chunk>,
    /// The first of `chunks`' starts (`usize::MAX` when none): one compare per item.
    next_chunk: usize,
    /// How many workers' prims were used (the tests check that splitting happens).
    chunks_used: usize,
}

impl<'a> std::ops::Deref for Reader<'a> {
    type Target = Cursor<'a>;
    fn deref(&self) -> &Cursor<'a> {
        &self.c
    }
}

impl<'a> std::ops::DerefMut for Reader<'a> {
    fn deref_mut(&mut self) -> &mut Cursor<'a> {
        &mut self.c
    }
}

/// Reads one layer. The first error stops the read, as in usd-core. A layer of at least
/// [`PARALLEL_BYTES`] is read on all cores, with the same result.
pub fn parse_layer(text: &str, mode: HeaderMode) -> PResult<Layer> {
    let threads = if text.len() < PARALLEL_BYTES {
        1
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    };
    parse_layer_in_chunks(text, mode, threads)
}

/// [`parse_layer`] with the text cut into up to `chunks` parts read on as many threads,
/// whatever its size (1: the sequential read). Every count gives the same layer and the
/// same first error; the tests compare them.
pub fn parse_layer_in_chunks(text: &str, mode: HeaderMode, chunks: usize) -> PResult<Layer> {
    read_in_chunks(text, mode, chunks).0
}

/// [`parse_layer_in_chunks`], and how many of the workers' reads were used. A layer
/// nested past [`STACK_SAFE_DEPTH`] is read again, whole, on a thread with a stack for
/// as deep as usd-core reads.
pub(super) fn read_in_chunks(
    text: &str,
    mode: HeaderMode,
    chunks: usize,
) -> (PResult<Layer>, usize) {
    let (read, used, deeper) = read_to_depth(text, mode, chunks, STACK_SAFE_DEPTH);
    if !deeper {
        return (read, used);
    }
    let deep = std::thread::scope(|scope| {
        std::thread::Builder::new()
            .stack_size(DEEP_READ_STACK_BYTES)
            .spawn_scoped(scope, || {
                // Levels are limited by what usd-core's stack holds alone.
                let read = read_to_depth(text, mode, 1, usize::MAX).0;
                read.map(|mut layer| {
                    layer.nested_deep = true;
                    layer
                })
            })
            .ok()?
            .join()
            .ok()
    });
    // Without a thread for it (out of memory), the shallow read's error stands.
    (deep.unwrap_or(read), 0)
}

/// The read with nesting up to `depth_limit`, how many workers' reads were used, and
/// whether it stopped at the limit.
fn read_to_depth(
    text: &str,
    mode: HeaderMode,
    chunks: usize,
    depth_limit: usize,
) -> (PResult<Layer>, usize, bool) {
    let mut r = Reader::new(text, mode == HeaderMode::Import);
    r.c.depth_limit = depth_limit;
    let mut layer = match r.layer_head(mode) {
        Ok(layer) => layer,
        Err(error) => return (Err(error), 0, r.c.depth_limit_hit),
    };
    let cuts = if chunks > 1 {
        split::cuts(text, r.pos, chunks)
    } else {
        Vec::new()
    };
    if cuts.is_empty() {
        let read = r.root_items(&mut layer).map(|()| layer);
        return (read, 0, r.c.depth_limit_hit);
    }
    let hints = r.c.layer_hints_checked;
    let cancel = Cancel::new();
    std::thread::scope(|scope| {
        for (k, &start) in cuts.iter().enumerate() {
            let stop = cuts.get(k + 1).copied().unwrap_or(usize::MAX);
            let (sender, result) = std::sync::mpsc::channel();
            let cancel = &cancel;
            let spawned = std::thread::Builder::new().spawn_scoped(scope, move || {
                // The calling thread may have finished without this chunk.
                let _ = sender.send(read_chunk(text, hints, start, stop, cancel));
            });
            // Without a thread (the system is out of them) that part is read in turn.
            if spawned.is_ok() {
                r.chunks.push_back(Chunk { start, result });
            }
        }
        r.next_chunk = r.chunks.front().map_or(usize::MAX, |c| c.start);
        let read = r.root_items(&mut layer);
        cancel.set();
        (read.map(|()| layer), r.chunks_used, r.c.depth_limit_hit)
    })
}

/// A worker's read: the sibling prims from `start`, up to the first item boundary at or
/// past `stop` (the next cut).
fn read_chunk(
    text: &str,
    hints: bool,
    start: usize,
    stop: usize,
    cancel: &Cancel,
) -> Option<ChunkParse> {
    let (parent, depth) = split::enclosing_prim(text, start)?;
    let mut r = Reader::new(text, hints);
    r.c.pos = start;
    r.c.depth = depth;
    let (prims, resume, pending) = if depth == 0 {
        r.root_prims_until(stop, cancel)
    } else {
        r.child_prims_until(&parent, stop, cancel)
    };
    Some(ChunkParse {
        parent,
        prims,
        resume,
        pending,
    })
}

impl<'a> Reader<'a> {
    fn new(text: &'a str, layer_hints_checked: bool) -> Self {
        let mut c = Cursor::new(text);
        c.layer_hints_checked = layer_hints_checked;
        Reader {
            c,
            properties: Vec::new(),
            chunks: VecDeque::new(),
            next_chunk: usize::MAX,
            chunks_used: 0,
        }
    }
}

fn span(start: usize, end: usize) -> Span {
    Span::new(start, end)
}

fn listop_kind(word: &str) -> Option<ListOpKind> {
    Some(match word {
        "add" => ListOpKind::Add,
        "delete" => ListOpKind::Delete,
        "append" => ListOpKind::Append,
        "prepend" => ListOpKind::Prepend,
        "reorder" => ListOpKind::Reorder,
        _ => return None,
    })
}

/// Orders time samples as usd-core's `std::map<double, _>` does, inserting in authored
/// order: a time equal to one already there overwrites that sample's value. With `<` as
/// the only comparison (f64, like the map), a NaN time is "equal" to the first sample and
/// overwrites it; a NaN read first swallows every later sample.
fn sample_map(mut samples: Vec<TimeSample>) -> Vec<TimeSample> {
    if !samples.iter().any(|s| s.time.is_nan()) {
        // The same result in O(n log n): a stable sort keeps authored order among equal
        // times (-0 equals 0); the first key stays, the last value wins.
        samples.sort_by(|a, b| {
            a.time
                .partial_cmp(&b.time)
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let mut map: Vec<TimeSample> = Vec::with_capacity(samples.len());
        for sample in samples {
            match map.last_mut() {
                Some(last) if last.time == sample.time => last.value = sample.value,
                _ => map.push(sample),
            }
        }
        return map;
    }
    let mut map: Vec<TimeSample> = Vec::with_capacity(samples.len());
    for sample in samples {
        let at = map.partition_point(|s| s.time < sample.time);
        match map.get_mut(at) {
            // "Not less than", which a NaN on either side is.
            Some(existing) if sample.time.partial_cmp(&existing.time) != Some(Ordering::Less) => {
                existing.value = sample.value
            }
            _ => map.insert(at, sample),
        }
    }
    map
}

/// A relocates source (or target: which may also be empty, to delete) is a prim path
/// without variant selections, and not the absolute root; relative paths are allowed.
fn is_relocates_path(path: &str, is_target: bool) -> bool {
    if path.is_empty() {
        return is_target;
    }
    parse_path(path).is_some_and(|shape| shape.is_prim() && !shape.prim_variant_selection)
}

/// Whether usd-core's schema registers `name` for this kind of spec (only registered
/// fields are listed as metadata).
fn is_registered_field(name: &str, kind: SpecKind) -> bool {
    match name {
        "comment" | "documentation" | "references" | "payload" | "inheritPaths" | "specializes"
        | "variantSelection" | "variantSetNames" | "layerRelocates" | "subLayers"
        | "subLayerOffsets" | "primOrder" | "propertyOrder" => true,
        _ => field(name).is_some_and(|(_, specs)| specs & kind.flag() != 0),
    }
}

/// `{set=name}` variant names: an optional leading '.', then identifier characters, '|', '-'.
fn is_valid_variant_name(name: &str) -> bool {
    let body = name.strip_prefix('.').unwrap_or(name);
    body.chars()
        .all(|c| unicode_ident::is_xid_continue(c) || c == '|' || c == '-')
}

/// The variantSets statements that make variant set specs: the explicit and `add` ones.
fn variant_set_declarations(prim: &PrimSpec) -> impl Iterator<Item = &ListEdit<String>> {
    let op = match prim.fields.get("variantSetNames").map(|f| &f.value) {
        Some(FieldValue::Tokens(op)) => Some(op),
        _ => None,
    };
    op.into_iter()
        .flat_map(|op| op.edits.iter())
        .filter(|e| matches!(e.kind, ListOpKind::Explicit | ListOpKind::Add))
}

/// Each explicit or `add` variantSets statement makes (empty) specs for its names and
/// *replaces* the prim's list of variant sets with them, so the last one's names are the
/// sets listed, in its order, before the variantSet statements add theirs (usd-core).
fn declare_variant_sets(prim: &mut PrimSpec) {
    let Some(last) = variant_set_declarations(prim).last() else {
        return;
    };
    let mut sets: Vec<VariantSetSpec> = Vec::new();
    for name in last.items.iter().map(|i| &i.value) {
        if !sets.iter().any(|s| &s.name == name) {
            sets.push(VariantSetSpec {
                name: name.clone(),
                span: prim.span,
                variants: Vec::new(),
            });
        }
    }
    prim.variant_sets = sets.into();
}

/// A variantSet statement for a set an earlier declaration made but a later one left out
/// of the list: usd-core finds the spec and does not list the set again.
fn is_unlisted_declared_set(prim: &PrimSpec, name: &str) -> bool {
    !prim.variant_sets.iter().any(|s| s.name == name)
        && variant_set_declarations(prim).any(|e| e.items.iter().any(|i| i.value == name))
}

fn order_value(names: &[String]) -> FieldValue {
    FieldValue::Value(Value::Array(
        names
            .iter()
            .map(|n| Value::Token(n.as_str().into()))
            .collect::<Vec<_>>()
            .into(),
    ))
}

/// A variant selection may also be a variable expression: "`...`".
fn is_valid_variant_selection(name: &str) -> bool {
    (name.len() >= 2 && name.starts_with('`') && name.ends_with('`')) || is_valid_variant_name(name)
}

fn is_identifier(name: &str) -> bool {
    !name.is_empty() && identifier_len(name) == name.len()
}

impl<'a> Reader<'a> {
    fn cur(&mut self) -> &mut Cursor<'a> {
        &mut self.c
    }

    /// The layer header line, checked as usd-core 26.11 checks it: the line (up to `\n` or
    /// `\r\n`) without trailing blanks must start with `#usda `, and the first word after
    /// that (words end at a space or tab) must be a version `major.minor[.patch]` from 1.0
    /// to 1.4. `ImportFromString` also skips leading blank lines and reads a leading
    /// `#sdf 1.4.32` as `#usda 1.0`.
    fn header(&mut self, mode: HeaderMode) -> PResult<()> {
        let mut rename_sdf_cookie = false;
        match mode {
            HeaderMode::Import => {
                let blanks = self.rest().len()
                    - self
                        .rest()
                        .trim_start_matches([' ', '\t', '\r', '\n'])
                        .len();
                self.c.pos += blanks;
                rename_sdf_cookie = self.at(SDF_COOKIE);
            }
            HeaderMode::Usda if !self.at("#usda") => {
                return self.error(0, "not a usda layer: the text does not start with '#usda'");
            }
            HeaderMode::Usda => {}
        }
        let start = self.pos;
        let line_end = super::lex::line_len(self.rest());
        let line = &self.rest()[..line_end];
        if !line.starts_with('#') {
            return self.expected("the layer header '#usda 1.0'");
        }
        let cookie = line.trim_end_matches([' ', '\t', '\r', '\n']);
        let after_cookie = match cookie.strip_prefix(SDF_COOKIE) {
            Some(rest) if rename_sdf_cookie => format!("1.0{rest}"),
            _ => match cookie.strip_prefix("#usda ") {
                Some(rest) => rest.to_string(),
                None => {
                    return self.error(
                        start,
                        format!("invalid layer header '{cookie}': it does not start with '#usda '"),
                    );
                }
            },
        };
        let word = after_cookie.trim_start_matches(' ');
        let word = &word[..word.find([' ', '\t']).unwrap_or(word.len())];
        // The version is read as a C string: a NUL ends it.
        let version = &word[..word.find('\0').unwrap_or(word.len())];
        let Some((major, minor, patch)) = parse_layer_version(version) else {
            return self.error(
                start,
                format!("unable to parse the layer version from '{word}'"),
            );
        };
        let supported = major == 1 && (minor < 4 || (minor == 4 && patch == 0));
        if !supported {
            return self.error(
                start,
                format!("layer version '{version}' is not supported (1.0 to 1.4 are)"),
            );
        }
        self.c.pos += line_end;
        Ok(())
    }

    /// The header and the layer's metadata.
    fn layer_head(&mut self, mode: HeaderMode) -> PResult<Layer> {
        self.header(mode)?;
        let mut layer = Layer::default();
        self.multiline_pad()?;
        if self.at("(") {
            self.metadata_block(
                SpecKind::Layer,
                &mut layer.fields,
                Some(&mut layer.sublayers),
                &SpecPath::Text("/"),
            )?;
            self.multiline_pad()?;
        }
        Ok(layer)
    }

    /// The root prims and `reorder rootPrims` statements, to the end of the text.
    fn root_items(&mut self, layer: &mut Layer) -> PResult<()> {
        let mut root_names = HashSet::new();
        loop {
            if self.at_end() {
                break;
            }
            if self.pos >= self.next_chunk
                && let Some(chunk) = self.chunk_here("")
            {
                for prim in chunk.prims {
                    self.add_root_prim(layer, &mut root_names, prim)?;
                }
                self.c.pos = chunk.resume;
                self.c.untyped_samples_pending = chunk.pending;
                continue;
            }
            let save = self.pos;
            if let Some(order) = self.reorder_statement("rootPrims")? {
                self.singleline_pad()?;
                if self.statement_separator() || self.at_end() {
                    self.set_field(
                        &mut layer.fields,
                        "primOrder",
                        order_value(&order),
                        save,
                        SpecKind::Layer,
                    );
                    layer.root_prim_order = Some(order);
                    continue;
                }
                self.c.pos = save;
            }
            if let Some(prim) = self.root_prim()? {
                self.add_root_prim(layer, &mut root_names, prim)?;
                continue;
            }
            self.c.pos = save;
            let before = self.pos;
            self.multiline_pad()?;
            if self.pos == before {
                break;
            }
        }
        if !self.at_end() {
            return self
                .expected("a prim (def, over or class) on its own line, or the end of the file");
        }
        Ok(())
    }

    /// A root prim statement with its line end; None (the position left to the caller to
    /// restore) if there is none here.
    fn root_prim(&mut self) -> PResult<Option<PrimSpec>> {
        let Some(prim) = self.prim_spec(&SpecPath::Text(""))? else {
            return Ok(None);
        };
        self.singleline_pad()?;
        // A root prim ends at `\n`, `\r\n` or the end (eolf): a lone `\r` is not enough.
        let ended = self.eat("\n") || self.eat("\r\n") || self.at_end();
        Ok(ended.then_some(prim))
    }

    fn add_root_prim(
        &self,
        layer: &mut Layer,
        root_names: &mut HashSet<String>,
        prim: PrimSpec,
    ) -> PResult<()> {
        if !root_names.insert(prim.name.clone()) {
            return self.error(
                prim.name_span.start as usize,
                format!("duplicate prim '{}'", prim.name),
            );
        }
        layer.root_prims.push(prim);
        Ok(())
    }

    /// The worker's result for a cut at the current position, if it read the items of
    /// `parent` from the state this reader is in; drops the cuts already passed.
    fn chunk_here(&mut self, parent: &str) -> Option<ChunkParse> {
        while self.chunks.front().is_some_and(|c| c.start < self.pos) {
            self.chunks.pop_front();
        }
        let chunk = match self.chunks.front() {
            Some(chunk) if chunk.start == self.pos => self.chunks.pop_front(),
            _ => None,
        };
        self.next_chunk = self.chunks.front().map_or(usize::MAX, |c| c.start);
        let parse = chunk?.result.recv().ok()??;
        // The same parent path (never through a variant) is the same depth too.
        let same_state = parse.parent == parent && !self.untyped_samples_pending;
        self.chunks_used += usize::from(same_state);
        same_state.then_some(parse)
    }

    /// A worker's read at the root: the root prims from here, stopping at the first other
    /// item (or error) and at the first item boundary at or past `stop`. Returns them, the
    /// boundary after the last, and the pending flag there.
    fn root_prims_until(&mut self, stop: usize, cancel: &Cancel) -> (Vec<PrimSpec>, usize, bool) {
        let mut prims = Vec::new();
        while !self.at_end() && self.pos < stop && !cancel.is_set() {
            // A failed attempt can leave the flag changed: the boundary keeps its own.
            let (save, pending) = (self.pos, self.untyped_samples_pending);
            if self.at_keyword("reorder") {
                break;
            }
            let advanced = match self.root_prim() {
                Ok(Some(prim)) => {
                    prims.push(prim);
                    true
                }
                // As `root_items` goes on (keeping the flag).
                Ok(None) => {
                    self.c.pos = save;
                    self.multiline_pad().is_ok() && self.pos > save
                }
                Err(_) => false,
            };
            if !advanced {
                self.c.pos = save;
                self.c.untyped_samples_pending = pending;
                break;
            }
        }
        (prims, self.pos, self.untyped_samples_pending)
    }

    /// A worker's read among the items of the prim at `path`: the child prims from here,
    /// stopping at the first other item (or error) and at the first item at or past `stop`.
    /// Returns them, the position right after the last, and the pending flag there.
    fn child_prims_until(
        &mut self,
        path: &str,
        stop: usize,
        cancel: &Cancel,
    ) -> (Vec<PrimSpec>, usize, bool) {
        let empty = Spanned::new(self.c.names.name(""), Span::default());
        let mut shell = PrimSpec::new(Specifier::Over, empty, String::new(), Span::default(), 0);
        let mut seen = SeenNames {
            children: ListIndex::default(),
            properties: HashMap::new(),
            property_names: NameBits::default(),
        };
        let (mut resume, mut pending) = (self.pos, self.untyped_samples_pending);
        while self.pos < stop && !cancel.is_set() {
            let children = shell.children.len();
            match self.prim_item(&mut shell, &SpecPath::Text(path), 0, &mut seen) {
                Ok(true) if shell.children.len() > children => {}
                _ => break,
            }
            (resume, pending) = (self.pos, self.untyped_samples_pending);
            if self.multiline_pad().is_err() {
                break;
            }
        }
        (std::mem::take(&mut shell.children), resume, pending)
    }

    /// `reorder <word> = NameList`, soft until the name list.
    fn reorder_statement(&mut self, word: &str) -> PResult<Option<Vec<String>>> {
        // Tried before every prim item: one byte tells nearly all of them apart.
        if self.peek() != Some(b'r') {
            return Ok(None);
        }
        let save = self.pos;
        if self.keyword("reorder")
            && self.token_sep()?
            && self.keyword(word)
            && self.assignment()?
        {
            return Ok(Some(
                self.name_list()?.into_iter().map(|s| s.value).collect(),
            ));
        }
        self.c.pos = save;
        Ok(None)
    }

    /// NameList = String | '[' String (',' String)* ','? ']'.
    fn name_list(&mut self) -> PResult<Vec<Spanned<String>>> {
        let start = self.pos;
        if let Some(s) = self.string()? {
            return Ok(vec![Spanned::new(s, span(start, self.pos))]);
        }
        if !self.eat("[") {
            return self.expected("a string or a list of strings");
        }
        let mut names = Vec::new();
        let count = self.cur().list_of("]", "string", |c| {
            let at = c.pos;
            match c.string()? {
                Some(s) => {
                    names.push(Spanned::new(s, span(at, c.pos)));
                    Ok(true)
                }
                None => Ok(false),
            }
        })?;
        if count == 0 {
            return self.error(start, "expected a string in the list");
        }
        Ok(names)
    }

    /// The names of a `variantSets` statement: each must be a valid variant identifier.
    /// Names are read as C strings (a NUL ends one) and may not repeat in one statement.
    fn variant_set_names(&mut self) -> PResult<Vec<Spanned<String>>> {
        let mut names = self.name_list()?;
        for name in &mut names {
            if let Some(nul) = name.value.find('\0') {
                name.value.truncate(nul);
            }
        }
        for (i, name) in names.iter().enumerate() {
            let at = name.span.start as usize;
            if !is_valid_variant_name(&name.value) {
                return self.error(
                    at,
                    format!("\"{}\" is not a valid variant set name", name.value),
                );
            }
            if names[..i].iter().any(|n| n.value == name.value) {
                return self.error(at, format!("duplicate variant set name \"{}\"", name.value));
            }
        }
        Ok(names)
    }

    /// PrimSpec; `parent` is the parent's path ("" for root prims).
    fn prim_spec(&mut self, parent: &SpecPath) -> PResult<Option<PrimSpec>> {
        let start = self.pos;
        let specifier = if self.keyword("def") {
            Specifier::Def
        } else if self.keyword("over") {
            Specifier::Over
        } else if self.keyword("class") {
            Specifier::Class
        } else {
            return Ok(None);
        };
        if !self.token_sep()? {
            self.c.pos = start;
            return Ok(None);
        }
        let type_start = self.pos;
        let mut type_name = Spanned::new(self.c.names.name(""), span(type_start, type_start));
        if let Some(t) = self.prim_type_name()? {
            if self.token_sep()? {
                type_name = t;
            } else {
                self.c.pos = type_start;
            }
        }
        let name_start = self.pos;
        let Some(name) = self.string()? else {
            self.c.pos = start;
            return Ok(None);
        };
        let name_span = span(name_start, self.pos);
        // usd-core makes the prim name from the string as a C string: a NUL ends it.
        let name = match name.split_once('\0') {
            Some((before, _)) => before.to_string(),
            None => name,
        };
        if !is_identifier(&name) {
            return self.error(name_start, format!("'{name}' is not a valid prim name"));
        }
        // The prim gets its name once its contents are read: until then the path borrows it.
        let mut prim = PrimSpec::new(specifier, type_name, String::new(), name_span, start);
        let path = SpecPath::Prim(parent, &name);
        self.multiline_pad()?;
        if self.at("(") {
            self.metadata_block(SpecKind::Prim, &mut prim.fields, None, &path)?;
            self.multiline_pad()?;
        }
        if !self.eat("{") {
            self.c.pos = start;
            return Ok(None);
        }
        declare_variant_sets(&mut prim);
        self.enter(Nesting::Prim)?;
        self.prim_contents(&mut prim, &path)?;
        // Growth by doubling leaves up to half of the list unused, for the layer's life.
        prim.children = crate::value::exact(std::mem::take(&mut prim.children));
        self.leave(Nesting::Prim);
        if !self.eat("}") {
            return self.expected("'}'");
        }
        prim.name = name;
        prim.span = span(start, self.pos);
        Ok(Some(prim))
    }

    /// PrimTypeName = Identifier ('.' Identifier)*, with inline padding around the dots.
    fn prim_type_name(&mut self) -> PResult<Option<Spanned<Name>>> {
        let start = self.pos;
        if self.identifier().is_none() {
            return Ok(None);
        }
        loop {
            let save = self.pos;
            self.inline_pad()?;
            if self.eat(".") {
                self.inline_pad()?;
                if self.identifier().is_some() {
                    continue;
                }
            }
            self.c.pos = save;
            break;
        }
        let written = &self.c.src[start..self.pos];
        let name = if written.contains(char::is_whitespace) {
            let text: String = written.chars().filter(|c| !c.is_whitespace()).collect();
            self.c.names.name(&text)
        } else {
            self.c.names.name(written)
        };
        Ok(Some(Spanned::new(name, span(start, self.pos))))
    }

    /// PrimContents: items, each ended by a statement separator (properties, orders) or
    /// a line end (prims, variant sets).
    fn prim_contents(&mut self, prim: &mut PrimSpec, path: &SpecPath) -> PResult<()> {
        let first_property = self.properties.len();
        let read = self.prim_items(prim, path, first_property);
        // Exactly: `extend` alone would round a short list up to four records.
        let mut properties = std::mem::take(&mut prim.properties).into_vec();
        properties.reserve_exact(self.properties.len() - first_property);
        properties.extend(self.properties.drain(first_property..));
        prim.properties = properties.into_boxed_slice();
        read
    }

    /// The items of [`Self::prim_contents`]; the prim's properties are collected in
    /// `self.properties[first_property..]`.
    fn prim_items(
        &mut self,
        prim: &mut PrimSpec,
        path: &SpecPath,
        first_property: usize,
    ) -> PResult<()> {
        self.multiline_pad()?;
        let mut seen = SeenNames {
            children: ListIndex::default(),
            properties: HashMap::new(),
            property_names: NameBits::default(),
        };
        loop {
            if self.pos >= self.next_chunk
                && let Some(chunk) = self.chunk_here(&path.text())
            {
                for child in chunk.prims {
                    if seen
                        .children
                        .position(&prim.children, |c| &c.name, &child.name)
                        .is_some()
                    {
                        return self.error(
                            child.name_span.start as usize,
                            format!("duplicate prim '{}'", child.name),
                        );
                    }
                    prim.children.push(child);
                }
                self.c.pos = chunk.resume;
                self.c.untyped_samples_pending = chunk.pending;
                self.multiline_pad()?;
                continue;
            }
            let save = self.pos;
            if !self.prim_item(prim, path, first_property, &mut seen)? {
                self.c.pos = save;
                return Ok(());
            }
            self.multiline_pad()?;
        }
    }

    fn prim_item(
        &mut self,
        prim: &mut PrimSpec,
        path: &SpecPath,
        first_property: usize,
        seen: &mut SeenNames,
    ) -> PResult<bool> {
        let save = self.pos;
        // Only a reorder statement starts with `r` here: one test, not a call per word.
        let words = if self.peek() == Some(b'r') {
            &["nameChildren", "properties"][..]
        } else {
            &[]
        };
        for &word in words {
            if let Some(order) = self.reorder_statement(word)? {
                self.singleline_pad()?;
                if !self.statement_separator() {
                    return Ok(false);
                }
                let name = if word == "nameChildren" {
                    "primOrder"
                } else {
                    "propertyOrder"
                };
                self.set_field(
                    &mut prim.fields,
                    name,
                    order_value(&order),
                    save,
                    SpecKind::Prim,
                );
                let orders = prim.orders.get_or_insert_default();
                if word == "nameChildren" {
                    orders.name_children = Some(order.into());
                } else {
                    orders.properties = Some(order.into());
                }
                return Ok(true);
            }
        }
        // The prim's closing brace and a child prim start no property, nor anything else
        // but a prim: not every statement tried on them.
        if self.peek() == Some(b'}') {
            return Ok(false);
        }
        let child_prim =
            self.at_keyword("def") || self.at_keyword("over") || self.at_keyword("class");
        if !child_prim && self.property_spec(path)? {
            self.singleline_pad()?;
            if !self.statement_separator() {
                // Not a whole statement: the prim's items end before it.
                self.properties.pop();
                return Ok(false);
            }
            add_property(&self.c, &mut self.properties, first_property, seen, path)?;
            return Ok(true);
        }
        self.c.pos = save;
        if let Some(child) = self.prim_spec(path)? {
            self.singleline_pad()?;
            if !self.eol() {
                return Ok(false);
            }
            if seen
                .children
                .position(&prim.children, |c| &c.name, &child.name)
                .is_some()
            {
                return self.error(
                    child.name_span.start as usize,
                    format!("duplicate prim '{}'", child.name),
                );
            }
            prim.children.push(child);
            return Ok(true);
        }
        self.c.pos = save;
        if let Some(set) = self.variant_set(path)? {
            self.singleline_pad()?;
            if !self.eol() {
                return Ok(false);
            }
            if set.variants.iter().any(|v| v.name.is_empty()) {
                // usd-core creates the "" variant at the variant set's own path, which
                // unmakes the set: none of its variants is part of the prim afterwards.
                prim.variant_sets.retain(|s| s.name != set.name);
                return Ok(true);
            }
            if is_unlisted_declared_set(prim, &set.name) {
                return Ok(true);
            }
            match prim.variant_sets.iter_mut().find(|s| s.name == set.name) {
                // Across statements a variant is listed once; the later one replaces it.
                Some(existing) => {
                    for variant in set.variants {
                        match existing
                            .variants
                            .iter_mut()
                            .find(|v| v.name == variant.name)
                        {
                            Some(earlier) => earlier.prim = variant.prim,
                            None => existing.variants.push(variant),
                        }
                    }
                }
                None => prim.variant_sets.push(set),
            }
            return Ok(true);
        }
        Ok(false)
    }

    /// PropertySpec = AttributeSpec | RelationshipSpec | list-op connect / targets.
    /// The spec read is pushed onto `self.properties` (true): one move of the record
    /// from the statement reader, not one through each caller's result.
    fn property_spec(&mut self, prim_path: &SpecPath) -> PResult<bool> {
        let save = self.pos;
        // `rel` is a keyword, so no attribute's type: no attribute head to look for.
        if !self.at_keyword("rel")
            && let Some(p) = self.attribute_spec(prim_path, None)?
        {
            self.properties.push(p);
            return Ok(true);
        }
        self.c.pos = save;
        if let Some(p) = self.relationship_spec(prim_path, None)? {
            self.properties.push(p);
            return Ok(true);
        }
        self.c.pos = save;
        let Some(word) = self.base_identifier() else {
            return Ok(false);
        };
        let Some(kind) = listop_kind(word) else {
            self.c.pos = save;
            return Ok(false);
        };
        if !self.token_sep()? {
            self.c.pos = save;
            return Ok(false);
        }
        let after = self.pos;
        if self.relationship_type()?.is_some() {
            self.c.pos = after;
            return match self.relationship_spec(prim_path, Some((kind, save)))? {
                Some(p) => {
                    self.properties.push(p);
                    Ok(true)
                }
                None => self.expected("a relationship name"),
            };
        }
        match self.attribute_spec(prim_path, Some((kind, save)))? {
            Some(p) => {
                self.properties.push(p);
                Ok(true)
            }
            None => self.expected("an attribute declaration and '.connect'"),
        }
    }

    /// `custom`? (`config` | `uniform`)? Type ('[' ']')? Name ...
    fn attribute_spec(
        &mut self,
        prim_path: &SpecPath,
        list_edit: Option<(ListOpKind, usize)>,
    ) -> PResult<Option<PropertySpec>> {
        let start = list_edit.map_or(self.pos, |(_, s)| s);
        let head = match list_edit {
            None => self.attribute_head_at_start()?,
            Some(_) => self.attribute_head(start)?,
        };
        let Some(head) = head else {
            return Ok(None);
        };
        let layout = head.layout;
        let mut key = head.key;
        let type_span = span(
            start + head.type_start as usize,
            start + head.type_end as usize,
        );
        let name_start = start + head.name_start as usize;
        let src = self.c.src;
        let name = key.name();
        // usd-core keeps attributes of unknown types, with their values read untyped.
        let ty = key.type_name().and_then(TypeName::value_type);
        let mut default = None;
        // Boxed only when the statement authors a part of it (nearly none does): no
        // parts to drop otherwise.
        let mut extras: Option<Box<PropertyExtras>> = None;
        let dot_save = self.pos;
        // ` = ` (nearly every statement) is no `.timeSamples` or `.connect`: no padding loop.
        let bytes = src.as_bytes();
        if bytes.get(self.pos..self.pos + 3) != Some(b" = ") {
            self.inline_pad()?;
        }
        if self.eat(".") {
            self.inline_pad()?;
            if self.keyword("timeSamples") {
                if list_edit.is_some() {
                    return self.expected("'connect'");
                }
                self.must_assign()?;
                let samples = self.time_samples(ty)?;
                extras.get_or_insert_default().time_samples = Some(samples);
            } else if self.keyword("connect") {
                self.must_assign()?;
                let kind = list_edit.map_or(ListOpKind::Explicit, |(k, _)| k);
                let connections = self.connect_value(kind, prim_path, start)?;
                extras.get_or_insert_default().connections = Some(connections);
            } else if self.at_keyword("spline") {
                return self.error(
                    self.pos,
                    "attribute splines are not supported by this reader",
                );
            } else {
                return self.expected("'timeSamples' or 'connect'");
            }
        } else {
            if list_edit.is_some() {
                return self.expected("'.connect'");
            }
            self.c.pos = dot_save;
            if self.assignment()? {
                default = Some(self.attribute_default(ty)?);
            }
            let meta_save = self.pos;
            // Nearly every statement ends here: no padding loop before its line end.
            if !matches!(self.peek(), Some(b'\n' | b'\r')) {
                self.inline_pad()?;
                if self.at("(") {
                    let property_path = SpecPath::Property(prim_path, name);
                    let mut fields = Fields::default();
                    self.metadata_block(SpecKind::Attribute, &mut fields, None, &property_path)?;
                    if !fields.entries.is_empty() {
                        extras.get_or_insert_default().fields = fields;
                    }
                    self.inline_pad()?;
                } else {
                    self.c.pos = meta_save;
                }
            }
        }
        let statement = span(start, self.pos);
        // A default written otherwise (`float a=1`) finds the key of its own layout.
        if let Some(slot) = &default
            && slot.span.end == statement.end
            && (slot.span.start - start as u32) as usize != layout.value()
        {
            let written = layout.with_value(slot.span.start as usize - start);
            let type_name = key.type_name().map(TypeName::as_str);
            key = self.c.names.property_key(key.text(), type_name, written);
        }
        let head = PropertyHead {
            key,
            name_start,
            span: statement,
        };
        Ok(Some(PropertySpec::attribute(
            head, type_span, default, extras,
        )))
    }

    /// [`Self::attribute_head`] of a statement starting here, found by its text when a
    /// statement read before started with the same text (a layer repeats a few hundred
    /// heads over all its prims).
    fn attribute_head_at_start(&mut self) -> PResult<Option<AttributeHead>> {
        let start = self.pos;
        let src = self.c.src;
        if let Some((head, end)) = self
            .c
            .names
            .attribute_head_after_last(src.as_bytes(), start)
        {
            let head = head.clone();
            self.c.pos = end;
            return Ok(Some(head));
        }
        let Some(end) = attribute_head_end(src.as_bytes(), start) else {
            return self.attribute_head(start);
        };
        let text = &src[start..end];
        if let Some(head) = self.c.names.attribute_head_read_from(text) {
            let head = head.clone();
            self.c.pos = end;
            return Ok(Some(head));
        }
        let head = self.attribute_head(start)?;
        // Only a head that is all of the text is that text's head.
        if let Some(head) = &head
            && self.pos == end
        {
            self.c.names.keep_attribute_head(text, head);
        }
        Ok(head)
    }

    /// `custom`? (`config` | `uniform`)? Type ('[' ']')? Name, in a statement from
    /// `start`: the property's key and where its parts are.
    fn attribute_head(&mut self, start: usize) -> PResult<Option<AttributeHead>> {
        let save = self.pos;
        let mut custom = false;
        if self.keyword("custom") {
            if self.token_sep()? {
                custom = true;
            } else {
                self.c.pos = save;
            }
        }
        let mut variability = Variability::Varying;
        let var_save = self.pos;
        if self.keyword("uniform") || self.keyword("config") {
            if self.token_sep()? {
                variability = Variability::Uniform;
            } else {
                self.c.pos = var_save;
            }
        }
        let type_start = self.pos;
        if self.identifier().is_none() {
            return Ok(None);
        }
        let base_end = self.pos;
        // Nearly always one space and the name: no `[]` and no padding loop to try.
        if !self.at_lone_space() {
            self.inline_pad()?;
        }
        let src = self.c.src;
        let type_name = if self.eat("[") {
            self.inline_pad()?;
            if !self.eat("]") {
                return self.expected("']'");
            }
            // Usually written `T[]`; padding inside (`T [ ]`) is not part of the name.
            match &src[type_start..self.pos] {
                text if text.len() == base_end - type_start + 2 => Cow::Borrowed(text),
                _ => Cow::Owned(format!("{}[]", &src[type_start..base_end])),
            }
        } else {
            self.c.pos = base_end;
            Cow::Borrowed(&src[type_start..base_end])
        };
        let type_end = self.pos;
        let Some((name_start, name)) = self.property_name()? else {
            return Ok(None);
        };
        // Laid out as written so far, the default (if any) after ` = `.
        let layout = Layout::new(
            name_start - start,
            type_start - start,
            name_start - start + name.len() + " = ".len(),
            custom,
            variability == Variability::Uniform,
        );
        let key = self.c.names.property_key(name, Some(&type_name), layout);
        let offset = |at: usize| (at - start) as u32;
        Ok(Some(AttributeHead {
            key,
            layout,
            type_start: offset(type_start),
            type_end: offset(type_end),
            name_start: offset(name_start),
        }))
    }

    /// A property's name after its type (the separator, then the name) and where it
    /// starts; None when either is missing (not a property statement).
    fn property_name(&mut self) -> PResult<Option<(usize, &'a str)>> {
        if !self.token_sep()? {
            return Ok(None);
        }
        let name_start = self.pos;
        Ok(self.namespaced_name().map(|name| (name_start, name)))
    }

    /// `= None` (a value block), `= AnimationBlock`, or a typed value.
    fn attribute_default(&mut self, ty: Option<ValueType>) -> PResult<ValueSlot> {
        let start = self.pos;
        // Nearly every default is a number or a real tuple: read by its type's parser.
        if let Some(ty) = ty
            && let Some(value) = self.c.common_default(ty)
        {
            return Ok(ValueSlot {
                value: AuthoredValue::Value(value?),
                span: span(start, self.pos),
            });
        }
        if self.keyword("None") || self.keyword("AnimationBlock") {
            return Ok(ValueSlot {
                value: AuthoredValue::Value(Value::Blocked),
                span: span(start, self.pos),
            });
        }
        self.value_slot(ty)
    }

    #[inline]
    fn value_slot(&mut self, ty: Option<ValueType>) -> PResult<ValueSlot> {
        let start = self.pos;
        let value = self.cur().attribute_value(ty)?;
        // Only these can hold one: no call for every number.
        if let AuthoredValue::Value(v @ (Value::PathExpression(_) | Value::Array(_))) = &value {
            self.check_path_expressions(v, start)?;
        }
        Ok(ValueSlot {
            value,
            span: span(start, self.pos),
        })
    }

    /// An ill-formed pathExpression value makes the whole layer fail, as in usd-core.
    fn check_path_expressions(&self, value: &Value, at: usize) -> PResult<()> {
        match value {
            Value::PathExpression(text) => match crate::facts::path_expression::validate(text) {
                Ok(()) => Ok(()),
                Err(message) => self.error(at, format!("invalid path expression: {message}")),
            },
            // Only these items can hold one: no call for every token of an array.
            Value::Array(items) => items
                .iter()
                .filter(|v| matches!(v, Value::PathExpression(_) | Value::Array(_)))
                .try_for_each(|v| self.check_path_expressions(v, at)),
            _ => Ok(()),
        }
    }

    /// `{ time: value, ... }`.
    fn time_samples(&mut self, ty: Option<ValueType>) -> PResult<Spanned<Vec<TimeSample>>> {
        let start = self.pos;
        if !self.eat("{") {
            return self.expected("'{'");
        }
        let mut samples = Vec::new();
        self.sample_list(ty, &mut samples)?;
        Ok(Spanned::new(sample_map(samples), span(start, self.pos)))
    }

    fn sample_list(&mut self, ty: Option<ValueType>, items: &mut Vec<TimeSample>) -> PResult<()> {
        let mut parsed = Vec::new();
        // usd-core reads one sample of an unknown type, but fails on the second that
        // holds a value (`None` and paths aside): "Unrecognized type name".
        let mut untyped_values = 0;
        self.cur().list_of("}", "time sample", |c| {
            let Some(time) = number_at(c) else {
                return Ok(false);
            };
            c.inline_pad()?;
            if !c.eat(":") {
                return c.expected("':' after the sample time");
            }
            c.inline_pad()?;
            let value_start = c.pos;
            let value = if c.keyword("None") {
                AuthoredValue::Value(Value::Blocked)
            } else {
                c.attribute_value(ty)?
            };
            if ty.is_none()
                && !matches!(value, AuthoredValue::Value(Value::Path(_) | Value::Blocked))
            {
                untyped_values += 1;
                if untyped_values > 1 {
                    return c.error(
                        value_start,
                        "a second time sample of an unknown value type (usd-core rejects it)",
                    );
                }
            }
            parsed.push(TimeSample {
                time,
                value: ValueSlot {
                    value,
                    span: span(value_start, c.pos),
                },
            });
            Ok(true)
        })?;
        // usd-core rejects the layer for an ill-formed sampled pathExpression too.
        for sample in &parsed {
            if let AuthoredValue::Value(value) = &sample.value.value {
                self.check_path_expressions(value, sample.value.span.range().start)?;
            }
        }
        items.extend(parsed);
        if ty.is_none() && untyped_values == 0 {
            self.c.untyped_samples_pending = true;
        }
        Ok(())
    }

    /// ConnectValue = None | PathRef | '[' PathRef, ... ']'.
    fn connect_value(
        &mut self,
        kind: ListOpKind,
        prim_path: &SpecPath,
        start: usize,
    ) -> PResult<ListOp<String>> {
        let items = self.path_list_value()?;
        let edit = self.path_edit(kind, items, prim_path, start, PathUse::Connection)?;
        Ok(ListOp {
            edits: vec![edit.into_paths(self.c.src)],
        })
    }

    /// None | PathRef | '[' PathRef (',' PathRef)* ']' — None gives Option::None.
    fn path_list_value(&mut self) -> PResult<Option<Vec<WrittenPath>>> {
        if self.keyword("None") {
            return Ok(None);
        }
        let at = self.pos;
        if self.at("<") {
            let (_, plain) = self.cur().path_ref_text()?;
            return Ok(Some(vec![WrittenPath {
                span: span(at, self.pos),
                plain,
            }]));
        }
        if !self.eat("[") {
            return self.expected("None, a path or a list of paths");
        }
        let mut items = Vec::new();
        self.cur().list_of("]", "path", |c| {
            if !c.at("<") {
                return Ok(false);
            }
            let at = c.pos;
            let (_, plain) = c.path_ref_text()?;
            items.push(WrittenPath {
                span: span(at, c.pos),
                plain,
            });
            Ok(true)
        })?;
        Ok(Some(items))
    }

    /// Validates and anchors the paths of one connection / target / inherits statement.
    fn path_edit(
        &mut self,
        kind: ListOpKind,
        items: Option<Vec<WrittenPath>>,
        prim_path: &SpecPath,
        start: usize,
        usage: PathUse,
    ) -> PResult<ListEdit<Target>> {
        let statement = span(start, self.pos);
        let items = match items {
            None | Some(_)
                if kind != ListOpKind::Explicit && items.as_ref().is_none_or(|i| i.is_empty()) =>
            {
                return self.error(
                    start,
                    format!(
                        "setting {} to None (or an empty list) is only allowed for explicit lists, not for list editing",
                        usage.noun()
                    ),
                );
            }
            None => Vec::new(),
            Some(items) => items,
        };
        // Written out once per statement, and only for a relative path.
        let mut anchor = None;
        let mut out: Vec<Spanned<Target>> = Vec::with_capacity(items.len());
        let mut seen = ListIndex::default();
        let text = self.c.src;
        for WrittenPath { span: item, plain } in items {
            let at = item.start as usize;
            let written = &text[at + 1..item.end as usize - 1];
            // A plain absolute prim path is valid for every use but a connection (which
            // usd-core rewrites whatever the path) and is its own absolute form.
            let target = if usage != PathUse::Connection && plain {
                Spanned::new(Target::AS_WRITTEN, item)
            } else {
                let absolute = self.anchored_path(written, at, usage, prim_path, &mut anchor)?;
                if absolute == written {
                    Spanned::new(Target::AS_WRITTEN, item)
                } else {
                    Spanned::new(Target::rewritten(absolute), item)
                }
            };
            let absolute = target.path(text);
            if seen.position(&out, |p| p.path(text), absolute).is_some() {
                return self.error(
                    at,
                    format!("duplicate items in the {}: '{absolute}'", usage.noun()),
                );
            }
            out.push(target);
        }
        Ok(ListEdit {
            kind,
            items: out,
            span: statement,
        })
    }

    /// One path of [`Self::path_edit`] checked for its use and anchored; `anchor` is the
    /// statement's, written out on the first relative path.
    fn anchored_path(
        &self,
        path: &str,
        at: usize,
        usage: PathUse,
        prim_path: &SpecPath,
        anchor: &mut Option<String>,
    ) -> PResult<String> {
        let Some(shape) = parse_path(path) else {
            return self.error(at, format!("'{path}' is not a valid path"));
        };
        if shape.prim_variant_selection {
            return self.error(
                at,
                format!("{} cannot contain variant selections", usage.noun()),
            );
        }
        // The kinds SdfSchema's IsValidInheritPath (and IsValidSpecializesPath),
        // IsValidAttributeConnectionPath and IsValidRelationshipTargetPath allow.
        let error = match usage {
            PathUse::Inherit | PathUse::Specialize if !shape.is_prim() => {
                Some(format!("{} must be prim paths", usage.noun()))
            }
            PathUse::Connection if !(shape.is_prim() || shape.is_property()) => {
                Some(format!("'{path}' is not a valid prim or property path"))
            }
            PathUse::Target if !(shape.is_prim() || shape.is_property() || shape.is_mapper()) => {
                Some(format!(
                    "'{path}' is not a valid prim, property or mapper path"
                ))
            }
            _ => None,
        };
        if let Some(message) = error {
            return self.error(at, message);
        }
        // usd-core anchors a connection's targets whatever the path, and the other
        // paths (their targets too) only when they are relative.
        let anchored = if !path.starts_with('/') {
            let anchor = anchor.get_or_insert_with(|| strip_variant_selections(&prim_path.text()));
            make_absolute_with_targets(path, anchor)
        } else if usage == PathUse::Connection {
            make_absolute_with_targets(path, "")
        } else {
            Some(path.to_string())
        };
        let Some(absolute) = anchored else {
            return self.error(at, format!("'{path}' cannot be made absolute"));
        };
        if absolute == "/" {
            return self.error(
                at,
                format!(
                    "'{path}' is the absolute root, not a valid {}",
                    usage.noun()
                ),
            );
        }
        Ok(absolute)
    }

    /// rel | varying rel | custom rel | custom varying rel: (custom, variability).
    fn relationship_type(&mut self) -> PResult<Option<(bool, Variability)>> {
        let save = self.pos;
        let custom = if self.keyword("custom") {
            if !self.token_sep()? {
                self.c.pos = save;
                return Ok(None);
            }
            true
        } else {
            false
        };
        let after_custom = self.pos;
        if self.keyword("rel") {
            return Ok(Some((custom, Variability::Uniform)));
        }
        if self.keyword("varying") && self.token_sep()? && self.keyword("rel") {
            return Ok(Some((custom, Variability::Varying)));
        }
        self.c.pos = if custom { after_custom } else { save };
        self.c.pos = save;
        Ok(None)
    }

    fn relationship_spec(
        &mut self,
        prim_path: &SpecPath,
        list_edit: Option<(ListOpKind, usize)>,
    ) -> PResult<Option<PropertySpec>> {
        let start = list_edit.map_or(self.pos, |(_, s)| s);
        let Some((custom, variability)) = self.relationship_type()? else {
            return Ok(None);
        };
        let Some((name_start, name)) = self.property_name()? else {
            return Ok(None);
        };
        let layout = Layout::new(
            name_start - start,
            0,
            0,
            custom,
            variability == Variability::Uniform,
        );
        let key = self.c.names.property_key(name, None, layout);
        let name = key.name();
        let mut targets = None;
        let mut fields = Fields::default();
        let save = self.pos;
        self.inline_pad()?;
        if list_edit.is_none() && self.eat(".") {
            self.inline_pad()?;
            if !self.keyword("default") {
                return self.expected("'default'");
            }
            self.must_assign()?;
            self.cur().path_ref()?;
        } else {
            self.c.pos = save;
            let kind = list_edit.map_or(ListOpKind::Explicit, |(k, _)| k);
            let bracket_save = self.pos;
            self.inline_pad()?;
            if list_edit.is_none() && self.eat("[") {
                self.inline_pad()?;
                self.cur().path_ref()?;
                self.inline_pad()?;
                if !self.eat("]") {
                    return self.expected("']'");
                }
            } else {
                self.c.pos = bracket_save;
                if self.assignment()? {
                    let items = self.path_list_value()?;
                    let edit = self.path_edit(kind, items, prim_path, start, PathUse::Target)?;
                    targets = Some(ListOp { edits: vec![edit] });
                }
                if list_edit.is_none() {
                    let meta_save = self.pos;
                    self.inline_pad()?;
                    if self.at("(") {
                        let property_path = SpecPath::Property(prim_path, name);
                        self.metadata_block(
                            SpecKind::Relationship,
                            &mut fields,
                            None,
                            &property_path,
                        )?;
                    } else {
                        self.c.pos = meta_save;
                    }
                }
            }
        }
        let head = PropertyHead {
            key,
            name_start,
            span: span(start, self.pos),
        };
        let extras = PropertyExtras::boxed(fields, None, None);
        Ok(Some(PropertySpec::relationship(head, targets, extras)))
    }

    /// variantSet "name" = { "variant" (metadata)? { contents } ... }
    fn variant_set(&mut self, prim_path: &SpecPath) -> PResult<Option<VariantSetSpec>> {
        let start = self.pos;
        if !(self.keyword("variantSet") && self.token_sep()?) {
            self.c.pos = start;
            return Ok(None);
        }
        let name_at = self.pos;
        let Some(name) = self.string()? else {
            self.c.pos = start;
            return Ok(None);
        };
        let eq_save = self.pos;
        self.inline_pad()?;
        if !self.eat("=") {
            self.c.pos = eq_save;
            self.c.pos = start;
            return Ok(None);
        }
        self.multiline_pad()?;
        if !is_valid_variant_name(&name) {
            return self.error(name_at, format!("'{name}' is not a valid variant set name"));
        }
        if !self.eat("{") {
            return self.expected("'{'");
        }
        let mut set = VariantSetSpec {
            name,
            span: span(start, start),
            variants: Vec::new(),
        };
        loop {
            self.multiline_pad()?;
            let at = self.pos;
            let Some(variant_name) = self.string()? else {
                break;
            };
            if !is_valid_variant_name(&variant_name) {
                return self.error(
                    at,
                    format!("\"{variant_name}\" is not a valid variant name"),
                );
            }
            let variant_path = SpecPath::Variant(prim_path, &set.name, &variant_name);
            // A variant's prim spec is an `over` named after the variant, as Sdf records it.
            let mut prim = PrimSpec::new(
                Specifier::Over,
                Spanned::new(self.c.names.name(""), span(at, at)),
                variant_name.clone(),
                span(at, self.pos),
                at,
            );
            self.multiline_pad()?;
            if self.at("(") {
                self.metadata_block(SpecKind::Variant, &mut prim.fields, None, &variant_path)?;
                self.multiline_pad()?;
            }
            if !self.eat("{") {
                return self.expected("'{'");
            }
            declare_variant_sets(&mut prim);
            self.enter(Nesting::Variant)?;
            self.prim_contents(&mut prim, &variant_path)?;
            self.leave(Nesting::Variant);
            if !self.eat("}") {
                return self.expected("'}'");
            }
            prim.span = span(at, self.pos);
            // A variant repeated in one statement is listed again by usd-core, and every
            // listing shows the last one's contents; the earlier ones' child prims remain
            // (a child of the same name is a duplicate prim).
            if let Some(earlier) = set.variants.iter().find(|v| v.name == variant_name)
                && let Some(child) = prim
                    .children
                    .iter()
                    .find(|c| earlier.prim.child(&c.name).is_some())
            {
                return self.error(
                    child.name_span.start as usize,
                    format!("duplicate prim '{}'", child.name),
                );
            }
            for earlier in set.variants.iter_mut().filter(|v| v.name == variant_name) {
                earlier.prim = prim.clone();
            }
            set.variants.push(VariantSpec {
                name: variant_name,
                span: span(at, self.pos),
                prim,
            });
        }
        if !self.eat("}") {
            return self.expected("'}'");
        }
        set.span = span(start, self.pos);
        Ok(Some(set))
    }

    /// `( item ; item \n item )` for a layer, prim, variant or property.
    fn metadata_block(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        mut sublayers: Option<&mut Vec<SubLayer>>,
        path: &SpecPath,
    ) -> PResult<()> {
        self.c.pos += 1; // '('
        self.multiline_pad()?;
        let mut first = true;
        loop {
            let save = self.pos;
            if !first {
                self.singleline_pad()?;
                if !self.statement_separator() {
                    self.c.pos = save;
                    break;
                }
                self.multiline_pad()?;
            }
            let item_start = self.pos;
            if !self.metadata_item(kind, fields, sublayers.as_deref_mut(), path)? {
                self.c.pos = if first { item_start } else { save };
                if !first {
                    // list_tail: a trailing separator is consumed.
                    self.singleline_pad()?;
                    self.statement_separator();
                }
                break;
            }
            first = false;
        }
        self.multiline_pad()?;
        if !self.eat(")") {
            return self.expected("')'");
        }
        Ok(())
    }

    fn set_field(
        &mut self,
        fields: &mut Fields,
        name: &str,
        value: FieldValue,
        start: usize,
        kind: SpecKind,
    ) {
        fields.set(Field {
            name: self.c.names.name(name),
            value,
            span: span(start, self.pos),
            registered: is_registered_field(name, kind),
        });
    }

    /// Adds one list-op statement to a list-op field.
    /// A list-op statement of `op` from `start` to the cursor.
    fn edit_to_here<T>(&self, op: ListOpKind, items: Vec<Spanned<T>>, start: usize) -> ListEdit<T> {
        ListEdit {
            kind: op,
            items,
            span: span(start, self.pos),
        }
    }

    fn set_listop_field<T: Clone + PartialEq>(
        &mut self,
        fields: &mut Fields,
        name: &str,
        edit: ListEdit<T>,
        (wrap, unwrap): ListOpAccess<T>,
        start: usize,
        kind: SpecKind,
    ) {
        // usd-core drops a list-op statement whose items repeat, without an error (the
        // path, reference and variant-set statements check for that themselves and fail).
        let items = &edit.items;
        if items
            .iter()
            .enumerate()
            .any(|(i, item)| items[..i].iter().any(|earlier| earlier.value == item.value))
        {
            return;
        }
        if let Some(existing) = fields.get_mut(name)
            && let Some(op) = unwrap(&mut existing.value)
        {
            op.edits.push(edit);
            existing.span = existing.span.join(span(start, self.pos));
            return;
        }
        self.set_field(
            fields,
            name,
            wrap(ListOp { edits: vec![edit] }),
            start,
            kind,
        );
    }

    fn metadata_item(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        sublayers: Option<&mut Vec<SubLayer>>,
        path: &SpecPath,
    ) -> PResult<bool> {
        let start = self.pos;
        // A bare string: the spec's comment.
        if let Some(s) = self.string()? {
            self.set_field(
                fields,
                "comment",
                FieldValue::Value(Value::String(s.into())),
                start,
                kind,
            );
            return Ok(true);
        }
        let is_prim = matches!(kind, SpecKind::Prim | SpecKind::Variant);
        let is_property = matches!(kind, SpecKind::Attribute | SpecKind::Relationship);
        // key = value, with the keys the grammar allows for this spec.
        let key_save = self.pos;
        let key = if self.keyword("customData") {
            (kind != SpecKind::Layer).then_some("customData")
        } else if self.keyword("symmetryArguments") {
            (kind != SpecKind::Layer).then_some("symmetryArguments")
        } else {
            self.identifier()
        };
        if let Some(key) = key
            && self.assignment()?
        {
            self.keyed_metadata(kind, fields, key, start)?;
            return Ok(true);
        }
        self.c.pos = key_save;
        if self.keyword("doc") {
            if self.assignment()? {
                let Some(s) = self.string()? else {
                    return self.expected("a string");
                };
                self.set_field(
                    fields,
                    "documentation",
                    FieldValue::Value(Value::String(s.into())),
                    start,
                    kind,
                );
                return Ok(true);
            }
            self.c.pos = key_save;
        }
        if kind == SpecKind::Layer && self.keyword("subLayers") {
            if !self.assignment()? || !self.at("[") {
                self.c.pos = key_save;
                return Ok(false);
            }
            let list = self.sublayer_list()?;
            // usd-core ignores an empty list: it neither sets nor clears the sublayers.
            if list.is_empty() {
                return Ok(true);
            }
            self.set_field(
                fields,
                "subLayers",
                FieldValue::Value(Value::Blocked),
                start,
                kind,
            );
            self.set_field(
                fields,
                "subLayerOffsets",
                FieldValue::Value(Value::Blocked),
                start,
                kind,
            );
            if let Some(sublayers) = sublayers {
                *sublayers = list;
            }
            return Ok(true);
        }
        if self.at_keyword("relocates") {
            if kind != SpecKind::Layer {
                return Ok(false);
            }
            self.keyword("relocates");
            self.must_assign()?;
            let map = self.relocates_map()?;
            self.set_field(fields, "layerRelocates", FieldValue::Map(map), start, kind);
            return Ok(true);
        }
        if is_property && self.keyword("displayUnit") {
            self.must_assign()?;
            let at = self.pos;
            let Some(unit) = self.identifier() else {
                return self.expected("a display unit");
            };
            if !is_display_unit(unit) {
                return self.error(at, format!("'{unit}' is not a valid display unit"));
            }
            let unit = unit.to_string();
            self.set_field(
                fields,
                "displayUnit",
                FieldValue::Value(Value::Token(unit.into())),
                start,
                kind,
            );
            return Ok(true);
        }
        if kind != SpecKind::Layer && self.keyword("permission") {
            self.must_assign()?;
            let at = self.pos;
            match self.identifier() {
                Some(p @ ("public" | "private")) => {
                    let p = p.to_string();
                    self.set_field(
                        fields,
                        "permission",
                        FieldValue::Value(Value::Token(p.into())),
                        start,
                        kind,
                    );
                    return Ok(true);
                }
                Some(other) => {
                    return self.error(at, format!("'{other}' is not a valid permission constant"));
                }
                None => return self.expected("public or private"),
            }
        }
        if kind != SpecKind::Layer && self.keyword("symmetryFunction") {
            if !self.assignment()? {
                self.c.pos = key_save;
                return Ok(false);
            }
            let f = self.identifier().unwrap_or("").to_string();
            self.set_field(
                fields,
                "symmetryFunction",
                FieldValue::Value(Value::Token(f.into())),
                start,
                kind,
            );
            return Ok(true);
        }
        if is_prim && let Some(done) = self.prim_metadata_item(kind, fields, path, start)? {
            return Ok(done);
        }
        // List-op forms: `prepend key = [...]`.
        self.c.pos = key_save;
        let Some(word) = self.base_identifier() else {
            return Ok(false);
        };
        let Some(op) = listop_kind(word) else {
            self.c.pos = key_save;
            return Ok(false);
        };
        if !self.token_sep()? {
            if is_prim {
                return self.expected("a field name after the list operation");
            }
            self.c.pos = key_save;
            return Ok(false);
        }
        if is_prim {
            return self
                .prim_listop(kind, fields, op, path, start)
                .map(|()| true);
        }
        let Some(key) = self.identifier() else {
            self.c.pos = key_save;
            return Ok(false);
        };
        if !self.assignment()? {
            self.c.pos = key_save;
            return Ok(false);
        }
        self.generic_listop(kind, fields, key, op, start)?;
        Ok(true)
    }

    fn check_untyped_samples_pending(&self, start: usize) -> PResult<()> {
        if self.untyped_samples_pending {
            return self.error(
                start,
                "a list-op field right after valueless time samples of an unknown type \
                 (usd-core fails here: \"Failed verification\")",
            );
        }
        Ok(())
    }

    /// usd-core reads `framesPerSecond` and `timeCodesPerSecond` as layer hints: on any other
    /// spec, in any form, they fail its verification "path == SdfPath::AbsoluteRootPath()",
    /// which fails an `ImportFromString` (and is only logged by `FindOrOpen`).
    fn check_layer_only_key(&self, key: &str, kind: SpecKind, start: usize) -> PResult<()> {
        if self.layer_hints_checked
            && kind != SpecKind::Layer
            && matches!(key, "framesPerSecond" | "timeCodesPerSecond")
        {
            return self.error(
                start,
                format!("'{key}' is only allowed in the layer's metadata"),
            );
        }
        Ok(())
    }

    /// `key = None | dictionary | value` for a plain (registered or unknown) field.
    fn keyed_metadata(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        key: &str,
        start: usize,
    ) -> PResult<()> {
        self.check_layer_only_key(key, kind, start)?;
        let registered = field(key).filter(|(_, specs)| specs & kind.flag() != 0);
        if self.keyword("None") {
            // None is no value of a registered field, list ops aside (usd-core: "invalid
            // value for field"); an unknown field keeps it.
            if let Some((field_type, _)) = registered
                && !matches!(
                    field_type,
                    FieldType::TokenListOp | FieldType::StringListOp | FieldType::Int64ListOp
                )
            {
                return self.error(start, format!("invalid value for field \"{key}\": None"));
            }
            self.set_field(fields, key, FieldValue::Value(Value::Blocked), start, kind);
            return Ok(());
        }
        if self.at("{") {
            if key == "framesPerSecond" {
                return self.error(
                    start,
                    "invalid value for field \"framesPerSecond\": a dictionary",
                );
            }
            // usd-core stores a dictionary in any field but a list-op one.
            if let Some((
                FieldType::TokenListOp | FieldType::StringListOp | FieldType::Int64ListOp,
                _,
            )) = registered
            {
                return self.error(self.pos, format!("'{key}' does not take a dictionary"));
            }
            let d = self.dictionary()?;
            self.set_field(fields, key, FieldValue::Value(d), start, kind);
            return Ok(());
        }
        let value = match registered {
            Some((FieldType::Value(ty), _)) => {
                let value_start = self.pos;
                let value = self.typed_value_built(ty)?;
                // The one value check usd-core's schema applies while reading text.
                if key == "framesPerSecond" && !value.as_f64().is_some_and(|v| v > 0.0) {
                    return self.error(
                        value_start,
                        "invalid value for field \"framesPerSecond\": it must be greater than 0",
                    );
                }
                value
            }
            Some((FieldType::TokenListOp | FieldType::StringListOp, _)) => {
                self.check_untyped_samples_pending(start)?;
                let is_token = matches!(registered, Some((FieldType::TokenListOp, _)));
                let items = self.string_items()?;
                let edit = ListEdit {
                    kind: ListOpKind::Explicit,
                    items,
                    span: span(start, self.pos),
                };
                let _ = is_token;
                self.set_listop_field(
                    fields,
                    key,
                    edit,
                    (FieldValue::Tokens, tokens_mut),
                    start,
                    kind,
                );
                return Ok(());
            }
            Some((FieldType::Int64ListOp, _)) => {
                self.check_untyped_samples_pending(start)?;
                let items = self.int_items()?;
                let edit = ListEdit {
                    kind: ListOpKind::Explicit,
                    items,
                    span: span(start, self.pos),
                };
                self.set_listop_field(
                    fields,
                    key,
                    edit,
                    (FieldValue::Int64s, ints_mut),
                    start,
                    kind,
                );
                return Ok(());
            }
            // A path is a value of every field type to the grammar, and usd-core keeps it.
            Some((FieldType::Dictionary, _)) if self.at("<") => {
                Value::Path(self.cur().path_ref()?.into())
            }
            Some((FieldType::Dictionary, _)) => return self.expected("a dictionary"),
            Some((FieldType::Permission, _)) => return self.expected("a permission"),
            None => match self.cur().untyped_value()? {
                Some(v) => v,
                None => return self.expected("a value"),
            },
        };
        self.set_field(fields, key, FieldValue::Value(value), start, kind);
        Ok(())
    }

    fn typed_value_built(&mut self, ty: ValueType) -> PResult<Value> {
        match self.cur().typed_value(ty, true)? {
            Some(v) => Ok(v),
            None => self.expected("a value"),
        }
    }

    /// `[ "a", "b" ]` (or `[]`) of strings, for token / string list ops.
    fn string_items(&mut self) -> PResult<Vec<Spanned<String>>> {
        let start = self.pos;
        // The common shape, read once with the items' spans.
        if let Some(items) = self
            .cur()
            .quoted_list(|_, text, at| Some(Spanned::new(text.into_owned(), at)))
        {
            // Growth by doubling leaves up to half of the list unused, for the layer's life.
            return Ok(crate::value::exact(items));
        }
        let ty = ValueType {
            scalar: Scalar::String,
            is_array: true,
        };
        let Value::Array(items) = self.typed_value_built(ty)? else {
            return self.error(start, "expected a list of strings");
        };
        let end = self.pos;
        let strings: Vec<String> = items
            .iter()
            .filter_map(|v| match v {
                Value::String(s) => Some(s.to_string()),
                _ => None,
            })
            .collect();
        // The list is valid: walk it again only to learn where each item is, so a
        // diagnostic can point at one `apiSchemas` entry. Any surprise keeps the list's start.
        let spans = self.string_item_spans(start, strings.len());
        self.c.pos = end;
        Ok(strings
            .into_iter()
            .enumerate()
            .map(|(i, s)| {
                let at = spans
                    .as_ref()
                    .and_then(|spans| spans.get(i).copied())
                    .unwrap_or(span(start, start));
                Spanned::new(s, at)
            })
            .collect())
    }

    /// The spans of the `count` strings of the already-validated list at `start`.
    fn string_item_spans(&mut self, start: usize, count: usize) -> Option<Vec<Span>> {
        self.c.pos = start;
        if !self.eat("[") {
            return None;
        }
        let mut spans = Vec::with_capacity(count);
        self.cur()
            .list_of("]", "string", |c| {
                let at = c.pos;
                Ok(match c.string()? {
                    Some(_) => {
                        spans.push(span(at, c.pos));
                        true
                    }
                    None => false,
                })
            })
            .ok()?;
        (spans.len() == count).then_some(spans)
    }

    fn int_items(&mut self) -> PResult<Vec<Spanned<i64>>> {
        let start = self.pos;
        let ty = ValueType {
            scalar: Scalar::Number(super::types::Number::Int64),
            is_array: true,
        };
        let Value::Array(items) = self.typed_value_built(ty)? else {
            return self.error(start, "expected a list of integers");
        };
        Ok(items
            .iter()
            .filter_map(|v| match *v {
                Value::Int(i) => Some(Spanned::new(i, span(start, start))),
                _ => None,
            })
            .collect())
    }

    /// `op key = None | [...]` on a layer or property (GeneralListOpMetadata).
    fn generic_listop(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        key: &str,
        op: ListOpKind,
        start: usize,
    ) -> PResult<()> {
        self.check_layer_only_key(key, kind, start)?;
        if self.keyword("None") {
            self.set_field(fields, key, FieldValue::Value(Value::Blocked), start, kind);
            return Ok(());
        }
        if !self.at("[") {
            return self.expected("None or a list");
        }
        self.nonempty_list_check()?;
        match field(key).filter(|(_, specs)| specs & kind.flag() != 0) {
            Some((FieldType::TokenListOp | FieldType::StringListOp, _)) => {
                self.check_untyped_samples_pending(start)?;
                let items = self.string_items()?;
                let edit = self.edit_to_here(op, items, start);
                self.set_listop_field(
                    fields,
                    key,
                    edit,
                    (FieldValue::Tokens, tokens_mut),
                    start,
                    kind,
                );
            }
            Some((FieldType::Int64ListOp, _)) => {
                self.check_untyped_samples_pending(start)?;
                let items = self.int_items()?;
                let edit = self.edit_to_here(op, items, start);
                self.set_listop_field(
                    fields,
                    key,
                    edit,
                    (FieldValue::Int64s, ints_mut),
                    start,
                    kind,
                );
            }
            registered => self.listop_of_plain_field(kind, fields, key, registered, start)?,
        }
        Ok(())
    }

    /// `op key = [...]` for a field that is not a list op: an unknown field keeps the list
    /// untyped; a registered one reads it as a value of its type, which must be an array
    /// type ("type name missing [] for a shaped value" otherwise, as in usd-core).
    fn listop_of_plain_field(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        key: &str,
        registered: Option<(FieldType, u8)>,
        start: usize,
    ) -> PResult<()> {
        let value = match registered {
            None => self.cur().untyped_value()?.unwrap_or(Value::Blocked),
            Some((FieldType::Value(ty), _)) if ty.is_array => self.typed_value_built(ty)?,
            Some(_) => {
                return self.error(
                    self.pos,
                    format!(
                        "'{key}' is not an array field: type name missing [] for a shaped value"
                    ),
                );
            }
        };
        self.set_field(fields, key, FieldValue::Value(value), start, kind);
        Ok(())
    }

    /// TypedListValue needs at least one item: `[]` is an error in list-op statements.
    fn nonempty_list_check(&mut self) -> PResult<()> {
        let save = self.pos;
        self.c.pos += 1;
        self.inline_pad()?;
        self.multiline_pad()?;
        let empty = self.at("]");
        self.c.pos = save;
        if empty {
            return self.error(save, "expected at least one item in the list");
        }
        Ok(())
    }

    /// The prim-only metadata with their own grammar. None: not one of them.
    fn prim_metadata_item(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        path: &SpecPath,
        start: usize,
    ) -> PResult<Option<bool>> {
        if self.keyword("kind") {
            self.must_assign()?;
            let Some(k) = self.string()? else {
                return self.expected("a string");
            };
            self.set_field(
                fields,
                "kind",
                FieldValue::Value(Value::Token(k.into())),
                start,
                kind,
            );
            return Ok(Some(true));
        }
        for (word, field_name, is_payload) in [
            ("references", "references", false),
            ("payload", "payload", true),
        ] {
            if self.keyword(word) {
                self.must_assign()?;
                let edit = self.reference_list(ListOpKind::Explicit, is_payload, start)?;
                self.set_listop_field(
                    fields,
                    field_name,
                    edit,
                    (FieldValue::References, refs_mut),
                    start,
                    kind,
                );
                return Ok(Some(true));
            }
        }
        if self.keyword("variants") {
            self.must_assign()?;
            let map = self.variant_selections()?;
            self.set_field(
                fields,
                "variantSelection",
                FieldValue::Map(map),
                start,
                kind,
            );
            return Ok(Some(true));
        }
        if self.keyword("variantSets") {
            self.must_assign()?;
            let names = self.variant_set_names()?;
            let edit = ListEdit {
                kind: ListOpKind::Explicit,
                items: names,
                span: span(start, self.pos),
            };
            self.set_listop_field(
                fields,
                "variantSetNames",
                edit,
                (FieldValue::Tokens, tokens_mut),
                start,
                kind,
            );
            return Ok(Some(true));
        }
        for (word, field_name, usage) in [
            ("inherits", "inheritPaths", PathUse::Inherit),
            ("specializes", "specializes", PathUse::Specialize),
        ] {
            if self.keyword(word) {
                self.must_assign()?;
                let items = self.path_list_value()?;
                let edit = self
                    .path_edit(ListOpKind::Explicit, items, path, start, usage)?
                    .into_paths(self.c.src);
                self.set_listop_field(
                    fields,
                    field_name,
                    edit,
                    (FieldValue::Paths, paths_mut),
                    start,
                    kind,
                );
                return Ok(Some(true));
            }
        }
        for word in ["prefixSubstitutions", "suffixSubstitutions"] {
            if self.keyword(word) {
                self.must_assign()?;
                let map = self.string_dictionary()?;
                self.set_field(fields, word, FieldValue::Map(map), start, kind);
                return Ok(Some(true));
            }
        }
        Ok(None)
    }

    /// `op references|payload|inherits|specializes|variantSets|key = ...` on a prim.
    fn prim_listop(
        &mut self,
        kind: SpecKind,
        fields: &mut Fields,
        op: ListOpKind,
        path: &SpecPath,
        start: usize,
    ) -> PResult<()> {
        for (word, field_name, is_payload) in [
            ("references", "references", false),
            ("payload", "payload", true),
        ] {
            if self.keyword(word) {
                self.must_assign()?;
                let edit = self.reference_list(op, is_payload, start)?;
                self.set_listop_field(
                    fields,
                    field_name,
                    edit,
                    (FieldValue::References, refs_mut),
                    start,
                    kind,
                );
                return Ok(());
            }
        }
        for (word, field_name, usage) in [
            ("inherits", "inheritPaths", PathUse::Inherit),
            ("specializes", "specializes", PathUse::Specialize),
        ] {
            if self.keyword(word) {
                self.must_assign()?;
                let items = self.path_list_value()?;
                let edit = self
                    .path_edit(op, items, path, start, usage)?
                    .into_paths(self.c.src);
                self.set_listop_field(
                    fields,
                    field_name,
                    edit,
                    (FieldValue::Paths, paths_mut),
                    start,
                    kind,
                );
                return Ok(());
            }
        }
        if self.keyword("variantSets") {
            self.must_assign()?;
            let names = self.variant_set_names()?;
            let edit = ListEdit {
                kind: op,
                items: names,
                span: span(start, self.pos),
            };
            self.set_listop_field(
                fields,
                "variantSetNames",
                edit,
                (FieldValue::Tokens, tokens_mut),
                start,
                kind,
            );
            return Ok(());
        }
        let Some(key) = self.identifier() else {
            return self.expected("a field name");
        };
        self.must_assign()?;
        // The rest is the list-op grammar every spec shares.
        self.generic_listop(kind, fields, key, op, start)
    }

    /// ReferenceList / PayloadList = None | item | '[' item, ... ']'.
    fn reference_list(
        &mut self,
        op: ListOpKind,
        is_payload: bool,
        start: usize,
    ) -> PResult<ListEdit<Reference>> {
        let noun = if is_payload { "payloads" } else { "references" };
        let mut items = Vec::new();
        if self.keyword("None") {
            if op != ListOpKind::Explicit {
                return self.error(start, format!("setting {noun} to None (or an empty list) is only allowed for explicit lists"));
            }
        } else if self.at("[") {
            self.c.pos += 1;
            let mut parsed = Vec::new();
            {
                let this = &mut *self;
                let mut result: PResult<()> = Ok(());
                let c = &mut this.c;
                let r = c.list_of("]", "reference", |c| {
                    let at = c.pos;
                    match reference_item(c, is_payload)? {
                        Some(item) => {
                            parsed.push((item, span(at, c.pos)));
                            Ok(true)
                        }
                        None => Ok(false),
                    }
                });
                if let Err(e) = r {
                    result = Err(e);
                }
                result?;
            }
            if parsed.is_empty() && op != ListOpKind::Explicit {
                return self.error(start, format!("setting {noun} to None (or an empty list) is only allowed for explicit lists"));
            }
            items = parsed;
        } else {
            let at = self.pos;
            match reference_item(&mut self.c, is_payload)? {
                Some(item) => items.push((item, span(at, self.pos))),
                None => return self.expected("None, a reference or a list of references"),
            }
        }
        let kind_word = if is_payload { "Payload" } else { "Reference" };
        let mut out: Vec<Spanned<Reference>> = Vec::with_capacity(items.len());
        for (item, item_span) in items {
            let at = item_span.start as usize;
            if !item.prim_path.is_empty() {
                let Some(shape) = parse_path(&item.prim_path) else {
                    return self
                        .error(at, format!("'{}' is not a valid prim path", item.prim_path));
                };
                if shape.prim_variant_selection {
                    return self.error(
                        at,
                        format!("{noun} paths cannot contain variant selections"),
                    );
                }
                if !shape.is_prim() {
                    return self
                        .error(at, format!("'{}' is not a valid prim path", item.prim_path));
                }
                // usd-core anchors nothing here: internal or external, the path is absolute.
                if !shape.absolute {
                    return self.error(
                        at,
                        format!(
                            "{kind_word} prim path <{}> must be either empty or an absolute prim path",
                            item.prim_path
                        ),
                    );
                }
            }
            if out.iter().any(|o| o.value == item) {
                return self.error(at, format!("duplicate items in the {noun} list"));
            }
            out.push(Spanned::new(item, item_span));
        }
        Ok(ListEdit {
            kind: op,
            items: out,
            span: span(start, self.pos),
        })
    }

    /// `variants = { string set = "selection" ... }`.
    fn variant_selections(&mut self) -> PResult<Vec<(String, String)>> {
        let Value::Dictionary(entries) = self.dictionary()? else {
            return self.expected("a dictionary of variant selections");
        };
        let mut out = Vec::new();
        for (set, value) in entries.iter() {
            let Value::String(selection) = value else {
                return self.error(
                    self.pos,
                    format!("variant selection for '{set}' must be a string"),
                );
            };
            if !is_valid_variant_selection(selection) {
                return self.error(
                    self.pos,
                    format!("\"{selection}\" is not a valid variant name"),
                );
            }
            out.push((set.clone(), selection.to_string()));
        }
        Ok(out)
    }

    /// `{ <a> : <b>, ... }`.
    fn relocates_map(&mut self) -> PResult<Vec<(String, String)>> {
        if !self.eat("{") {
            return self.expected("'{'");
        }
        let mut out = Vec::new();
        self.cur().list_of("}", "relocation", |c| {
            if !c.at("<") {
                return Ok(false);
            }
            let from_at = c.pos;
            let from = c.path_ref()?;
            if !is_relocates_path(&from, false) {
                return c.error(
                    from_at,
                    format!("'{from}' is not a valid relocates source path"),
                );
            }
            c.inline_pad()?;
            if !c.eat(":") {
                return c.expected("':'");
            }
            c.inline_pad()?;
            let to_at = c.pos;
            let to = c.path_ref()?;
            if !is_relocates_path(&to, true) {
                return c.error(
                    to_at,
                    format!("'{to}' is not a valid relocates target path"),
                );
            }
            out.push((from, to));
            Ok(true)
        })?;
        Ok(out)
    }

    /// `{ "a" : "b", ... }`.
    fn string_dictionary(&mut self) -> PResult<Vec<(String, String)>> {
        if !self.eat("{") {
            return self.expected("'{'");
        }
        let mut out = Vec::new();
        self.cur().list_of("}", "substitution", |c| {
            let Some(from) = c.string()? else {
                return Ok(false);
            };
            c.inline_pad()?;
            if !c.eat(":") {
                return c.expected("':'");
            }
            c.inline_pad()?;
            let Some(to) = c.string()? else {
                return c.expected("a string");
            };
            out.push((from, to));
            Ok(true)
        })?;
        Ok(out)
    }

    /// `subLayers = [ @a@ (offset = 1; scale = 2), ... ]`.
    fn sublayer_list(&mut self) -> PResult<Vec<SubLayer>> {
        self.c.pos += 1;
        let mut out = Vec::new();
        self.cur().list_of("]", "sublayer", |c| {
            let at = c.pos;
            let Some(asset) = c.asset_ref()? else {
                return Ok(false);
            };
            let asset_span = span(at, c.pos);
            let save = c.pos;
            c.inline_pad()?;
            let mut offset = LayerOffset::default();
            if c.at("(") {
                c.pos += 1;
                layer_offset_params(c, &mut offset, None)?;
                if !c.eat(")") {
                    return c.expected("')'");
                }
            } else {
                c.pos = save;
            }
            out.push(SubLayer {
                asset_path: Spanned::new(asset, asset_span),
                offset,
            });
            Ok(true)
        })?;
        Ok(out)
    }

    /// DictionaryValue: `{ type key = value ; dictionary key = {...} }`.
    fn dictionary(&mut self) -> PResult<Value> {
        self.enter(Nesting::Dictionary)?;
        let start = self.pos;
        if !self.eat("{") {
            return self.expected("'{'");
        }
        self.multiline_pad()?;
        let mut entries: Vec<(String, Value)> = Vec::new();
        let mut keys = ListIndex::default();
        let mut first = true;
        loop {
            let save = self.pos;
            if !first {
                self.singleline_pad()?;
                if !self.statement_separator() {
                    self.c.pos = save;
                    break;
                }
                self.multiline_pad()?;
            }
            match self.dictionary_item()? {
                Some((key, value)) => {
                    match keys.position(&entries, |(k, _)| k, &key) {
                        Some(at) => entries[at].1 = value,
                        None => entries.push((key, value)),
                    }
                    first = false;
                }
                None => {
                    if first {
                        self.c.pos = save;
                    }
                    break;
                }
            }
        }
        self.multiline_pad()?;
        if !self.eat("}") {
            return self.error(self.pos.max(start), "expected '}' closing the dictionary");
        }
        self.leave(Nesting::Dictionary);
        // A dictionary value (even one of paths only) repairs usd-core's value reader.
        self.c.untyped_samples_pending = false;
        Ok(Value::Dictionary(entries.into()))
    }

    fn dictionary_key(&mut self) -> PResult<Option<String>> {
        if let Some(s) = self.string()? {
            return Ok(Some(s));
        }
        Ok(self.base_identifier().map(str::to_string))
    }

    fn dictionary_item(&mut self) -> PResult<Option<(String, Value)>> {
        let start = self.pos;
        if self.keyword("dictionary") {
            if !self.token_sep()? {
                return self.expected("a space after 'dictionary'");
            }
            let Some(key) = self.dictionary_key()? else {
                return self.expected("a dictionary key");
            };
            self.must_assign()?;
            let value = self.dictionary()?;
            return Ok(Some((key, value)));
        }
        let Some(type_name) = self.identifier() else {
            self.c.pos = start;
            return Ok(None);
        };
        let mut type_text = type_name.to_string();
        let save = self.pos;
        self.inline_pad()?;
        if self.eat("[") {
            self.inline_pad()?;
            if !self.eat("]") {
                return self.expected("']'");
            }
            type_text.push_str("[]");
        } else {
            self.c.pos = save;
        }
        if !self.token_sep()? {
            self.c.pos = start;
            return Ok(None);
        }
        let Some(key) = self.dictionary_key()? else {
            self.c.pos = start;
            return Ok(None);
        };
        if !self.assignment()? {
            self.c.pos = start;
            return Ok(None);
        }
        let Some(ty) = value_type(&type_text) else {
            return self.error(start, format!("unrecognized type name '{type_text}'"));
        };
        let value = self.typed_value_built(ty)?;
        Ok(Some((key, value)))
    }
}

/// What a list of paths is used for, for validation and messages.
#[derive(Clone, Copy, PartialEq, Eq)]
enum PathUse {
    Connection,
    Target,
    Inherit,
    Specialize,
}

impl PathUse {
    fn noun(self) -> &'static str {
        match self {
            PathUse::Connection => "connection paths",
            PathUse::Target => "relationship targets",
            PathUse::Inherit => "inherit paths",
            PathUse::Specialize => "specializes paths",
        }
    }
}

/// How to build and reach one kind of list-op field value.
type ListOpAccess<T> = (
    fn(ListOp<T>) -> FieldValue,
    fn(&mut FieldValue) -> Option<&mut ListOp<T>>,
);

fn tokens_mut(v: &mut FieldValue) -> Option<&mut ListOp<String>> {
    match v {
        FieldValue::Tokens(op) => Some(op),
        _ => None,
    }
}

fn paths_mut(v: &mut FieldValue) -> Option<&mut ListOp<String>> {
    match v {
        FieldValue::Paths(op) => Some(op),
        _ => None,
    }
}

fn refs_mut(v: &mut FieldValue) -> Option<&mut ListOp<Reference>> {
    match v {
        FieldValue::References(op) => Some(op),
        _ => None,
    }
}

fn ints_mut(v: &mut FieldValue) -> Option<&mut ListOp<i64>> {
    match v {
        FieldValue::Int64s(op) => Some(op),
        _ => None,
    }
}

fn number_at(c: &mut Cursor) -> Option<f64> {
    match super::lex::scan_number(c.rest()) {
        super::lex::NumberScan::Ok(text) => {
            c.pos += text.len();
            Some(match super::lex::number_value(text) {
                super::lex::NumberLiteral::Unsigned(v) => v as f64,
                super::lex::NumberLiteral::Signed(v) => v as f64,
                super::lex::NumberLiteral::Real(v) => v,
            })
        }
        _ => None,
    }
}

/// `offset = n; scale = n` (and, for references, `customData = {...}`) inside parens.
fn layer_offset_params(
    c: &mut Cursor,
    offset: &mut LayerOffset,
    mut custom_data: Option<&mut Vec<(String, Value)>>,
) -> PResult<()> {
    c.multiline_pad()?;
    let mut first = true;
    loop {
        let save = c.pos;
        if !first {
            c.singleline_pad()?;
            if !c.statement_separator() {
                c.pos = save;
                break;
            }
            c.multiline_pad()?;
        }
        let item = c.pos;
        let matched = if c.keyword("offset") && c.assignment()? {
            offset.offset = number_or_error(c)?;
            true
        } else if reset_and_match(c, item, "scale") && c.assignment()? {
            offset.scale = number_or_error(c)?;
            true
        } else if custom_data.is_some() && reset_and_match(c, item, "customData") {
            if !c.assignment()? {
                return c.expected("'='");
            }
            let mut reader = Reader {
                c: Cursor {
                    src: c.src,
                    pos: c.pos,
                    depth: c.depth,
                    depth_limit: c.depth_limit,
                    depth_limit_hit: false,
                    usd_core_stack: c.usd_core_stack,
                    untyped_samples_pending: c.untyped_samples_pending,
                    layer_hints_checked: c.layer_hints_checked,
                    names: NameTable::default(),
                },
                properties: Vec::new(),
                chunks: VecDeque::new(),
                next_chunk: usize::MAX,
                chunks_used: 0,
            };
            let dictionary = reader.dictionary();
            c.depth_limit_hit |= reader.c.depth_limit_hit;
            if let (Value::Dictionary(d), Some(data)) = (dictionary?, custom_data.as_deref_mut()) {
                *data = d.to_vec();
            }
            c.pos = reader.c.pos;
            c.untyped_samples_pending = reader.c.untyped_samples_pending;
            true
        } else {
            c.pos = item;
            false
        };
        if !matched {
            if !first {
                c.pos = save;
                c.singleline_pad()?;
                c.statement_separator();
            }
            break;
        }
        first = false;
    }
    c.multiline_pad()?;
    Ok(())
}

fn reset_and_match(c: &mut Cursor, at: usize, word: &str) -> bool {
    c.pos = at;
    c.keyword(word)
}

fn number_or_error(c: &mut Cursor) -> PResult<f64> {
    match number_at(c) {
        Some(v) => Ok(v),
        None => c.expected("a number"),
    }
}

/// ReferenceListItem / PayloadListItem: `</path>` or `@asset@</path>?`, then `( params )`.
fn reference_item(c: &mut Cursor, is_payload: bool) -> PResult<Option<Reference>> {
    let start = c.pos;
    let mut reference = Reference {
        asset_path: String::new(),
        prim_path: String::new(),
        offset: LayerOffset::default(),
        custom_data: Vec::new(),
    };
    if c.at("<") {
        reference.prim_path = c.path_ref()?;
    } else if let Some(asset) = c.asset_ref()? {
        if asset.is_empty() {
            return c.error(start, "reference / payload asset path must not be empty");
        }
        reference.asset_path = asset;
        c.inline_pad()?;
        if c.at("<") {
            reference.prim_path = c.path_ref()?;
        }
    } else {
        return Ok(None);
    }
    let save = c.pos;
    c.inline_pad()?;
    if c.eat("(") {
        let params_start = c.pos;
        let custom = if is_payload {
            None
        } else {
            Some(&mut reference.custom_data)
        };
        layer_offset_params(c, &mut reference.offset, custom)?;
        if !c.eat(")") {
            // The parameter block is optional: backtrack to before it.
            let _ = params_start;
            c.pos = save;
        }
    } else {
        c.pos = save;
    }
    Ok(Some(reference))
}

/// Display unit names usd-core accepts (length and angle units; the dimensionless ones are
/// spelled `%` and `default`, which are not identifiers to the grammar).
fn is_display_unit(unit: &str) -> bool {
    matches!(
        unit,
        "mm" | "cm" | "dm" | "m" | "km" | "in" | "ft" | "yd" | "mi" | "deg" | "rad"
    )
}

impl Cursor<'_> {
    /// An attribute value of a known type (large numeric arrays deferred), or, for a type
    /// usd-core does not know, an untyped value.
    #[inline]
    fn attribute_value(&mut self, ty: Option<ValueType>) -> PResult<AuthoredValue> {
        let Some(ty) = ty else {
            return match self.untyped_value()? {
                Some(v) => Ok(AuthoredValue::Value(v)),
                None => self.expected("a value"),
            };
        };
        // A path is a value of every type, opaque included (usd-core stores it).
        if ty.scalar == Scalar::Opaque && !self.at("<") {
            return self.error(
                self.pos,
                "found an authored opinion for an opaque attribute",
            );
        }
        Ok(match self.typed_value(ty, false)? {
            Some(v) => AuthoredValue::Value(v),
            None => AuthoredValue::Deferred,
        })
    }
}

/// Parses the text of a deferred value slot.
pub fn parse_deferred(text: &str, type_name: &str) -> PResult<Value> {
    match value_type(type_name) {
        Some(ty) => parse_value_text(text, ty),
        None => Err(super::lex::ParseError {
            offset: 0,
            message: format!("unrecognized value type name '{type_name}'"),
        }),
    }
}

/// Merges a property statement into the prim as usd-core does: the first statement
/// decides whether the spec is an attribute or a relationship, later ones set `custom`
/// (never clear it), and
/// - an attribute statement must keep the spec's type (if it has one) and variability;
/// - a relationship statement overwrites the variability, with no check.
///
/// Values a statement authors on a spec of the other kind are stored by usd-core but
/// are not part of that spec's facts, so they are dropped here.
///
/// The prim's properties so far are `properties[first..]`, the last of them the new
/// statement's (read in place): it stays there unless it repeats an earlier one.
fn add_property(
    c: &Cursor,
    properties: &mut Vec<PropertySpec>,
    first: usize,
    seen: &mut SeenNames,
    path: &SpecPath,
) -> PResult<()> {
    let Some((new, earlier)) = properties.split_last() else {
        return Ok(());
    };
    let own = &earlier[first..];
    let slots = &mut seen.properties;
    let repeated = if !seen.property_names.insert_may_repeat(new.interned_name()) {
        None
    } else if own.len() < SeenNames::SCANNED_PROPERTIES {
        // Names of one read are interned: the same text is the same allocation.
        own.iter()
            .position(|p| p.interned_name().is_same(new.interned_name()))
            .map(|i| first + i)
    } else {
        if slots.is_empty() {
            slots.extend(
                own.iter()
                    .enumerate()
                    .map(|(i, p)| (p.interned_name().clone(), first + i)),
            );
        }
        slots.get(new.interned_name()).copied()
    };
    let Some(repeated) = repeated else {
        if !slots.is_empty() {
            slots.insert(new.interned_name().clone(), earlier.len());
        }
        return Ok(());
    };
    let Some(new) = properties.pop() else {
        return Ok(());
    };
    let existing = &mut properties[repeated];
    let at = new.name_start();
    existing.set_custom(existing.custom() || new.custom());
    let existing_kind = if existing.is_attribute() {
        SpecKind::Attribute
    } else {
        SpecKind::Relationship
    };
    let both_attributes = existing.is_attribute() && new.is_attribute();
    let variability_conflict = |name: &str, old: Variability, new: Variability| {
        format!(
            "attribute '{name}' already has variability '{}', cannot change to '{}'",
            old.as_str(),
            new.as_str()
        )
    };
    let (old_variability, new_variability) = (existing.variability(), new.variability());
    let new_default_span = new.default().map(|slot| slot.span);
    if let (Some(old_type), Some(new_type)) = (existing.attribute_type(), new.attribute_type())
        && old_type != new_type
    {
        return c.error(
            at,
            format!(
                "attribute '{}' already has type '{old_type}', cannot change to '{new_type}'",
                new.name()
            ),
        );
    }
    match (&mut existing.kind, new.kind) {
        (
            PropertyKind::Attribute { .. },
            PropertyKind::Attribute {
                default: new_default,
            },
        ) => {
            if old_variability != new_variability {
                let message =
                    variability_conflict(new.key.name(), old_variability, new_variability);
                return c.error(at, message);
            }
            if let (Some(value), Some(span)) = (new_default, new_default_span) {
                existing.set_default(value, span);
            }
        }
        (
            PropertyKind::Relationship { targets },
            PropertyKind::Relationship {
                targets: new_targets,
            },
        ) => {
            if let Some(new_targets) = new_targets {
                targets
                    .get_or_insert_default()
                    .edits
                    .extend(new_targets.edits);
            }
            existing.set_variability(new_variability);
        }
        (PropertyKind::Attribute { .. }, PropertyKind::Relationship { .. }) => {
            existing.set_variability(new_variability);
        }
        (PropertyKind::Relationship { .. }, PropertyKind::Attribute { .. }) => {
            if old_variability != new_variability {
                let message =
                    variability_conflict(new.key.name(), old_variability, new_variability);
                return c.error(at, format!("{message} (at {path})"));
            }
        }
    }
    let Some(new_extras) = new.extras else {
        return Ok(());
    };
    // The first declaration's spans stay: the new one's are not kept.
    let PropertyExtras {
        fields,
        time_samples,
        connections,
        ..
    } = *new_extras;
    // An attribute statement's samples and connections land only on an attribute.
    let (time_samples, connections) = if both_attributes {
        (time_samples, connections)
    } else {
        (None, None)
    };
    let Some(new_extras) = PropertyExtras::boxed(fields, time_samples, connections) else {
        return Ok(());
    };
    let extras = existing.extras.get_or_insert_default();
    if new_extras.time_samples.is_some() {
        extras.time_samples = new_extras.time_samples;
    }
    if let Some(new_connections) = new_extras.connections {
        extras
            .connections
            .get_or_insert_default()
            .edits
            .extend(new_connections.edits);
    }
    for mut f in new_extras.fields.entries {
        // Registration depends on the kind of spec the field lands on.
        f.registered = is_registered_field(&f.name, existing_kind);
        extras.fields.set(f);
    }
    Ok(())
}

/// The names read so far in one prim's body: a linear search per statement is quadratic
/// in a prim with many children or properties.
struct SeenNames {
    /// Scanned while short, then hashed into positions in the prim's children: no
    /// set of the names' copies.
    children: ListIndex,
    /// Name -> index in the reader's property list, built at the first name that may
    /// repeat once the prim has [`Self::SCANNED_PROPERTIES`] (a scan is cheaper below,
    /// and nearly all prims are).
    properties: HashMap<Name, usize>,
    /// The property names so far, to tell most new names new without a search.
    property_names: NameBits,
}

/// Interned names as a bit each, picked by the name's allocation: a name whose bit is
/// clear was never inserted; one whose bit is set may have been (names share bits).
#[derive(Default)]
struct NameBits(u64);

impl NameBits {
    /// Inserts `name`: whether it may have been inserted before (false: certainly not).
    #[inline]
    fn insert_may_repeat(&mut self, name: &Name) -> bool {
        // The top six bits of a multiplicative hash of the address.
        let hash = (name.address() as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let bit = 1u64 << (hash >> 58);
        let held = self.0 & bit != 0;
        self.0 |= bit;
        held
    }
}

impl SeenNames {
    const SCANNED_PROPERTIES: usize = 32;
}

/// Where an item already is in a list being read, by hash. Target and connection lists
/// (collection includes), dictionaries and a prim's children can hold 10^5 entries, where comparing each
/// with every earlier one took seconds. Short lists, nearly all of them, are scanned.
#[derive(Default)]
struct ListIndex {
    /// Hash of an item -> its first position. The keys are hashes already, so
    /// the map mixes them only cheaply.
    positions: HashMap<u64, usize, BuildHasherDefault<NameHasher>>,
    /// How many items of the list are in `positions`.
    indexed: usize,
}

impl ListIndex {
    const SCANNED: usize = 8;

    /// The position of `item` in `earlier` (the items read before it, in order; the
    /// caller appends an item this does not find).
    fn position<'e, T>(
        &mut self,
        earlier: &'e [T],
        key_of: impl Fn(&'e T) -> &'e str,
        item: &str,
    ) -> Option<usize> {
        let scan = || earlier.iter().position(|e| key_of(e) == item);
        if earlier.len() < Self::SCANNED {
            return scan();
        }
        for (at, e) in earlier.iter().enumerate().skip(self.indexed) {
            self.positions
                .entry(NameHasher::hash_of(key_of(e)))
                .or_insert(at);
        }
        self.indexed = earlier.len();
        let hash = NameHasher::hash_of(item);
        match self.positions.get(&hash) {
            Some(&at) if key_of(&earlier[at]) == item => Some(at),
            // Two keys with one hash: rare enough to settle by a scan.
            Some(_) => scan(),
            None => {
                // Where the caller appends it: each item is hashed once.
                self.positions.insert(hash, earlier.len());
                self.indexed += 1;
                None
            }
        }
    }
}

/// A path as [`Reader::path_list_value`] read it: the span of its `<...>`, and whether
/// it is a plain absolute prim path.
struct WrittenPath {
    span: Span,
    plain: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_targets(targets: &[String]) -> Result<super::super::model::Layer, String> {
        let text = format!(
            "#usda 1.0\ndef \"A\"\n{{\n    rel r = [{}]\n}}\n",
            targets.join(", ")
        );
        parse_layer(&text, HeaderMode::Usda).map_err(|e| e.message)
    }

    /// A property's name span is derived from where the name starts: it must cover exactly
    /// the authored name, for attributes, relationships, list edits and re-declarations
    /// (the first declaration's name is kept).
    #[test]
    fn name_spans_cover_the_authored_names() {
        let text = "#usda 1.0\ndef \"A\"\n{\n    custom uniform float3 inputs:shaping:focusTint = (1, 2, 3)\n    prepend rel light:filters = </F>\n    float  x.connect = </B.y>\n    varying   rel   r\n    float x.timeSamples = { 1: 2 }\n}\n";
        let layer = parse_layer(text, HeaderMode::Usda).expect("a valid layer");
        let properties = &layer.root_prims[0].properties;
        assert_eq!(properties.len(), 4);
        for property in properties {
            let span = property.name_span();
            assert_eq!(
                &text[span.start as usize..span.end as usize],
                property.name()
            );
        }
        let x = layer.root_prims[0].property("x").expect("x");
        assert_eq!(x.name_start(), text.find("x.connect").unwrap());
    }

    /// Each `apiSchemas` item keeps the span of its quoted text, however the list is
    /// written, so a diagnostic can point at one entry.
    #[test]
    fn api_schema_items_span_their_quoted_text() {
        let items = ["\"ShapingAPI\"", "'ShadowAPI'", "\"\"\"Light\nAPI\"\"\""];
        for list in [
            format!("[{}]", items.join(", ")),
            format!(
                "[ {} ,\n  {} , # note\n {} , ]",
                items[0], items[1], items[2]
            ),
        ] {
            let text =
                format!("#usda 1.0\ndef \"A\" (\n    prepend apiSchemas = {list}\n)\n{{\n}}\n");
            let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
            let field = layer.root_prims[0]
                .fields
                .get("apiSchemas")
                .expect("apiSchemas");
            let FieldValue::Tokens(op) = &field.value else {
                panic!("a token list op: {field:?}");
            };
            let edit = op.items(ListOpKind::Prepend).expect("prepended");
            let written: Vec<&str> = edit
                .items
                .iter()
                .map(|item| &text[item.span.start as usize..item.span.end as usize])
                .collect();
            assert_eq!(written, items, "{list}");
            let names: Vec<&str> = edit.items.iter().map(|item| item.value.as_str()).collect();
            assert_eq!(names, ["ShapingAPI", "ShadowAPI", "Light\nAPI"], "{list}");
        }
    }

    /// A property statement repeated later in a prim with many properties (past the
    /// scanned prefix) merges into the first one, as in a short prim.
    #[test]
    fn repeated_property_statements_merge_in_long_prims() {
        for count in [3, 2 * SeenNames::SCANNED_PROPERTIES] {
            let attributes: String = (0..count)
                .map(|i| format!("    float a{i} = {i}\n"))
                .collect();
            // An early one, and the last (found by the table once the prim is long).
            let last = count - 1;
            let text = format!(
                "#usda 1.0\ndef \"A\"\n{{\n{attributes}    float a1.timeSamples = {{ 1: 5 }}\n    \
                 float a{last}.timeSamples = {{ 1: 6 }}\n}}\n"
            );
            let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
            let prim = &layer.root_prims[0];
            assert_eq!(prim.properties.len(), count, "{count}");
            for name in ["a1".to_string(), format!("a{last}")] {
                let merged = prim.property(&name).expect("merged");
                let PropertyKind::Attribute { default, .. } = &merged.kind else {
                    panic!("{name} is an attribute");
                };
                assert!(
                    default.is_some() && merged.time_samples().is_some(),
                    "{count}: {merged:?}"
                );
            }
        }
    }

    /// Later statements of a property merge into its first: metadata always, time samples
    /// and connections only from an attribute into an attribute (usd-core keeps a
    /// relationship's kind, and the dump of such a layer matches usd-core's).
    #[test]
    fn later_statements_merge_their_extras_by_kind() {
        let text = "#usda 1.0\ndef \"A\"\n{\n    rel r = </A>\n    custom rel r (doc = \"d\")\n    \
                    uniform float r.timeSamples = { 1: 5 }\n    uniform float r.connect = </A.x>\n    \
                    float x\n    float x (doc = \"e\")\n    float x.timeSamples = { 1: 5 }\n}\n";
        let layer = parse_layer(text, HeaderMode::Usda).expect("a valid layer");
        let prim = &layer.root_prims[0];
        let r = prim.property("r").expect("r");
        assert!(!r.is_attribute());
        assert!(
            r.time_samples().is_none() && r.connections().is_none(),
            "{r:?}"
        );
        assert_eq!(r.fields().entries.len(), 1, "{r:?}");
        let x = prim.property("x").expect("x");
        assert!(x.fields().get("documentation").is_some(), "{x:?}");
        assert!(x.time_samples().is_some(), "{x:?}");
        let plain = parse_layer(
            "#usda 1.0\ndef \"A\"\n{\n    float y = 1\n}\n",
            HeaderMode::Usda,
        )
        .expect("a valid layer");
        assert!(plain.root_prims[0].properties[0].extras.is_none());
    }

    /// An attribute's type span is the type as written: derived from 16 bits in the record
    /// when written plainly near the statement's start, kept whole when padded (`T [ ]`) or
    /// past 64 KiB of padding; a redeclaration keeps the first declaration's.
    #[test]
    fn type_spans_are_the_type_as_written() {
        let far = " ".repeat(70_000);
        let text = format!(
            "#usda 1.0\ndef \"A\"\n{{\n    float a = 1\n    custom uniform float[] b\n    \
             double [ ] c\n    custom{far}color3f d\n    prepend token e.connect = </A.a>\n    \
             float a (doc = \"x\")\n    rel r\n}}\n"
        );
        let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
        let prim = &layer.root_prims[0];
        let written = |name: &str| {
            let spec = prim.property(name).expect(name);
            spec.type_span()
                .map(|span| &text[span.start as usize..span.end as usize])
        };
        assert_eq!(written("a"), Some("float"));
        assert_eq!(written("b"), Some("float[]"));
        assert_eq!(written("c"), Some("double [ ]"));
        assert_eq!(written("d"), Some("color3f"));
        assert_eq!(written("e"), Some("token"));
        assert_eq!(written("r"), None);
        let plain = ["b", "e"].map(|name| prim.property(name).expect(name).extras.is_none());
        assert_eq!(plain, [true, false], "only the connection needs the box");
    }

    /// The record derives its name, default value and flags from offsets into the first
    /// statement; what those cannot reach (a name or value 64 KiB in, metadata 64 KiB long
    /// after the value, a default a later statement authors) is kept whole.
    #[test]
    fn default_and_name_spans_are_as_written() {
        let far = " ".repeat(70_000);
        let long_doc = "x".repeat(70_000);
        let text = format!(
            "#usda 1.0\ndef \"A\"\n{{\n    float a = 1\n    custom uniform float b = 2 (doc = \"x\")\n    \
             float c = 3 (doc = \"{long_doc}\")\n    float [{far}] d = [4]\n    float e\n    \
             float e = 5\n    float f = 6\n    float f (doc = \"later\")\n    custom rel r\n}}\n"
        );
        let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
        let prim = &layer.root_prims[0];
        let written = |span: Span| &text[span.start as usize..span.end as usize];
        for (name, value) in [
            ("a", "1"),
            ("b", "2"),
            ("c", "3"),
            ("d", "[4]"),
            ("e", "5"),
            ("f", "6"),
        ] {
            let spec = prim.property(name).expect(name);
            assert_eq!(written(spec.name_span()), name);
            let default = spec.default().expect(name);
            assert_eq!(written(default.span), value, "{name}");
            assert!(
                written(spec.span).starts_with("float") || name == "b",
                "{name}"
            );
        }
        assert!(written(prim.property("e").unwrap().span).ends_with('e'));
        let flags = |name: &str| {
            let spec = prim.property(name).unwrap();
            (spec.custom(), spec.variability())
        };
        assert_eq!(flags("a"), (false, Variability::Varying));
        assert_eq!(flags("b"), (true, Variability::Uniform));
        assert_eq!(flags("r"), (true, Variability::Uniform));
        let plain = ["a", "b", "f"].map(|name| prim.property(name).unwrap().extras.is_none());
        assert_eq!(plain, [true, false, false], "metadata needs the box");
        let r = prim.property("r").unwrap();
        assert_eq!((written(r.name_span()), r.default()), ("r", None));
    }

    /// Statements written alike share their key's layout and need no box, whatever the
    /// layout (spacing, flags, `=` unspaced); a name written in more layouts than its keys
    /// keep apart still reads every part where it was written.
    #[test]
    fn properties_in_many_layouts_read_as_written() {
        let layouts: Vec<String> = (0..40)
            .map(|i| {
                let pad = " ".repeat(1 + i % 4);
                let eq = if i % 5 == 0 {
                    "=".to_string()
                } else {
                    format!("{pad}={pad}")
                };
                let custom = if i % 3 == 0 { "custom " } else { "" };
                let uniform = if i % 7 == 0 { "uniform " } else { "" };
                format!("{custom}{uniform}float{pad}a{eq}{i}")
            })
            .collect();
        let mut text = String::from("#usda 1.0\n");
        for (i, statement) in layouts.iter().enumerate() {
            // Twice each: the second statement written alike needs no box of its own.
            for copy in 0..2 {
                text.push_str(&format!(
                    "def \"P{i}_{copy}\" {{\n    {statement}\n    rel{} r\n}}\n",
                    " ".repeat(1 + i % 3)
                ));
            }
        }
        let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
        let written = |span: Span| &text[span.start as usize..span.end as usize];
        for (i, statement) in layouts.iter().enumerate() {
            for copy in 0..2 {
                let prim = layer.root_prim(&format!("P{i}_{copy}")).unwrap();
                let a = prim.property("a").unwrap();
                assert_eq!(written(a.span), statement);
                assert_eq!(written(a.name_span()), "a");
                assert_eq!(written(a.type_span().unwrap()), "float");
                assert_eq!(written(a.default().unwrap().span), i.to_string());
                assert_eq!(a.custom(), i % 3 == 0, "{statement}");
                let uniform = if i % 7 == 0 {
                    Variability::Uniform
                } else {
                    Variability::Varying
                };
                assert_eq!(a.variability(), uniform, "{statement}");
                let r = prim.property("r").unwrap();
                assert_eq!(written(r.name_span()), "r");
                if i < 10 {
                    assert!(a.extras.is_none() && r.extras.is_none(), "{statement}");
                }
            }
        }
    }

    /// A layer of root prims, each named and holding its statements, one to a line.
    fn layer_of_prims(prims: &[(String, Vec<&str>)]) -> String {
        let mut text = String::from("#usda 1.0\n");
        for (name, statements) in prims {
            text.push_str(&format!("def \"{name}\" {{\n"));
            for statement in statements {
                text.push_str(&format!("    {statement}\n"));
            }
            text.push_str("}\n");
        }
        text
    }

    /// A statement whose head text was read before takes that head again: every part
    /// still reads where it is written, for heads that end at `=`, `(`, a line end or
    /// another part of the statement, and for names that only start like a head read
    /// before.
    #[test]
    fn statements_with_a_head_read_before_read_as_written() {
        let statements = [
            "float a = 1",
            "float ab = 2",
            "float a:b = 3",
            "float a\u{e9} = 4",
            "custom uniform float c=5",
            "float d (doc = \"x\")",
            "float e",
            "float f.connect = </P0.a>",
            "float g.timeSamples = { 1: 2 }",
            "uniform token[] h = [\"x\"]",
            "uniform token [ ] i = []",
            "double3  j  =  (1, 2, 3)",
        ];
        let copies: Vec<_> = (0..3)
            .map(|copy| (format!("P{copy}"), statements.to_vec()))
            .collect();
        let text = layer_of_prims(&copies);
        let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
        let written = |span: Span| &text[span.start as usize..span.end as usize];
        let read = |copy: usize| {
            let prim = layer.root_prim(&format!("P{copy}")).unwrap();
            let parts: Vec<_> = prim
                .properties
                .iter()
                .map(|p| {
                    let default = p.default().map(|slot| written(slot.span));
                    (
                        written(p.span),
                        written(p.name_span()),
                        p.type_span().map(written),
                        default,
                        p.custom(),
                        p.variability(),
                        p.connections().is_some(),
                        p.time_samples().is_some(),
                    )
                })
                .collect();
            parts
        };
        let first = read(0);
        let names: Vec<_> = first.iter().map(|parts| parts.1).collect();
        assert_eq!(
            names,
            [
                "a", "ab", "a:b", "a\u{e9}", "c", "d", "e", "f", "g", "h", "i", "j"
            ]
        );
        assert!(first[4].4);
        assert_eq!(first[4].5, Variability::Uniform);
        assert!(first[7].6 && first[7].3.is_none(), "{:?}", first[7]);
        assert!(first[8].7, "{:?}", first[8]);
        assert_eq!(first[10].2, Some("token [ ]"));
        for copy in 1..3 {
            assert_eq!(read(copy), first, "copy {copy}");
        }
        for (parts, statement) in first.iter().zip(statements) {
            assert_eq!(parts.0, statement);
        }
    }

    /// A statement after a kept head is first tried as the heads that followed that one
    /// before: one whose text only starts with such a head's text (`float bc`, `float
    /// b:c` after `float b` followed `float a`), or has it with padding a cut would keep
    /// (`float b\t`), is read as written.
    #[test]
    fn statements_after_a_kept_head_read_as_written() {
        let mut prims = Vec::new();
        for copy in 0..3 {
            prims.push((format!("P{copy}"), vec!["float a = 1", "float b = 2"]));
        }
        for (k, second) in [
            "float bc = 3",
            "float b:c = 4",
            "float b\t= 5",
            "float b.connect = </Q.a>",
            "float b (doc = \"x\")",
            "float b",
            "float b = 6",
        ]
        .into_iter()
        .enumerate()
        {
            prims.push((format!("Q{k}"), vec!["float a = 1", second]));
        }
        let text = layer_of_prims(&prims);
        let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
        let written = |span: Span| &text[span.start as usize..span.end as usize];
        for (name, statements) in &prims {
            let prim = layer.root_prim(name).unwrap();
            let read: Vec<_> = (prim.properties.iter())
                .map(|p| (written(p.span), written(p.name_span())))
                .collect();
            let names: Vec<_> = (statements.iter())
                .map(|s| {
                    s["float ".len()..]
                        .split([' ', '\t', '.', '='])
                        .next()
                        .unwrap()
                })
                .collect();
            let expected: Vec<_> = statements.iter().copied().zip(names).collect();
            assert_eq!(read, expected, "{name}");
        }
    }

    /// Type names that start with the letters of `rel`, `def`, `over` or `class` are the
    /// types of attributes (kept untyped, as usd-core keeps an unknown type), not those
    /// keywords, which start a relationship or a child prim.
    #[test]
    fn types_spelled_like_a_keyword_start_attributes() {
        let text = "#usda 1.0\ndef \"P\" {\n    relx a = 1\n    defy b = 2\n    overt c\n    classic d = 4\n    rel e\n    over \"C\" {\n    }\n}\n";
        let layer = parse_layer(text, HeaderMode::Usda).expect("a valid layer");
        let prim = layer.root_prim("P").unwrap();
        let properties: Vec<_> = prim
            .properties
            .iter()
            .map(|p| (p.name(), p.is_attribute(), p.default().is_some()))
            .collect();
        assert_eq!(
            properties,
            [
                ("a", true, true),
                ("b", true, true),
                ("c", true, false),
                ("d", true, true),
                ("e", false, false)
            ]
        );
        assert_eq!(prim.children.len(), 1);
    }

    /// A later statement's flags change its spec alone: the key the spec shares with the
    /// statements written alike keeps the first statement's flags, and the positions stay
    /// the first statement's.
    #[test]
    fn later_flags_change_one_spec() {
        let text = "#usda 1.0\ndef \"A\" {\n    rel r\n    custom varying rel r\n    float a = 1\n    custom float a = 2\n}\ndef \"B\" {\n    rel r\n    float a = 1\n}\n";
        let layer = parse_layer(text, HeaderMode::Usda).expect("a valid layer");
        let flags = |prim: &str, name: &str| {
            let spec = layer.root_prim(prim).unwrap().property(name).unwrap();
            let at = spec.name_span();
            (
                spec.custom(),
                spec.variability(),
                &text[at.start as usize..at.end as usize],
            )
        };
        assert_eq!(flags("A", "r"), (true, Variability::Varying, "r"));
        assert_eq!(flags("A", "a"), (true, Variability::Varying, "a"));
        assert_eq!(flags("B", "r"), (false, Variability::Uniform, "r"));
        assert_eq!(flags("B", "a"), (false, Variability::Varying, "a"));
        let a = layer.root_prim("A").unwrap().property("a").unwrap();
        let default = a.default().unwrap().span;
        assert_eq!(&text[default.start as usize..default.end as usize], "2");
    }

    /// A key repeated in a long dictionary keeps its first place and takes the later value,
    /// as in a short one.
    #[test]
    fn repeated_dictionary_keys_keep_the_later_value() {
        for count in [3, 4 * ListIndex::SCANNED] {
            let keys: String = (0..count)
                .map(|i| format!("        int k{i} = {i}\n"))
                .collect();
            let text = format!(
                "#usda 1.0\ndef \"A\" (\n    customData = {{\n{keys}        int k1 = 99\n    }}\n)\n{{\n}}\n"
            );
            let layer = parse_layer(&text, HeaderMode::Usda).expect("a valid layer");
            let Some(Value::Dictionary(entries)) = layer.root_prims[0].fields.value("customData")
            else {
                panic!("customData is a dictionary");
            };
            assert_eq!(entries.len(), count, "{count}");
            assert_eq!(entries[1].0, "k1");
            assert_eq!(
                entries[1].1.as_f64(),
                Some(99.0),
                "{count}: {:?}",
                entries[1]
            );
        }
    }

    /// A target is held as written when that is its absolute path, and rewritten
    /// (anchored to its prim) when it is relative; repeats are found among the paths as
    /// usd-core holds them, not as written.
    #[test]
    fn targets_hold_their_absolute_paths() {
        let text = "#usda 1.0\ndef \"A\"\n{\n    rel r = [</E>, <B>, <../C>, <.x>, </D.y>, </A/B.r[/T].x>]\n}\n";
        let layer = parse_layer(text, HeaderMode::Usda).expect("a valid layer");
        let spec = layer.root_prims[0].property("r").expect("r");
        let paths: Vec<&str> = spec.target_paths(text).map(|(path, _)| path).collect();
        assert_eq!(paths, ["/E", "/A/B", "/C", "/A.x", "/D.y", "/A/B.r[/T].x"]);
        let items = &spec.targets().expect("targets").edits[0].items;
        let as_written: Vec<bool> = (items.iter())
            .map(|item| item.value == Target::AS_WRITTEN)
            .collect();
        assert_eq!(as_written, [true, false, false, false, true, true]);
        let error = with_targets(&["</A/B>".into(), "<B>".into()]).expect_err("a repeat");
        assert!(error.contains("duplicate items"), "{error}");
    }

    /// A child prim that repeats a sibling's name is found among few and many children
    /// (early and late), and distinct names are still accepted.
    #[test]
    fn repeated_child_prims_are_found_among_few_and_many() {
        for count in [2, ListIndex::SCANNED, 3 * ListIndex::SCANNED] {
            let mut names: Vec<String> = (0..count).map(|i| format!("C{i}")).collect();
            let layer = |names: &[String]| {
                let children: String = (names.iter())
                    .map(|name| format!("    def \"{name}\"\n    {{\n    }}\n"))
                    .collect();
                let text = format!("#usda 1.0\ndef \"A\"\n{{\n{children}}}\n");
                parse_layer(&text, HeaderMode::Usda).map_err(|e| e.message)
            };
            let read = layer(&names).expect("distinct children");
            assert_eq!(read.root_prims[0].children.len(), count);
            for (repeat_at, of) in [(count - 1, 0), (count / 2, count / 2 - 1)] {
                let repeated = names[of].clone();
                let original = std::mem::replace(&mut names[repeat_at], repeated);
                let error = layer(&names).expect_err("a repeated child");
                assert!(error.contains("duplicate prim"), "{count}: {error}");
                names[repeat_at] = original;
            }
        }
    }

    /// Long target lists are checked for repeats by hash: a repeat is still found (short
    /// and long lists, early and late), and distinct paths are still accepted.
    #[test]
    fn repeated_targets_are_found_in_short_and_long_lists() {
        for count in [2, ListIndex::SCANNED, 3 * ListIndex::SCANNED, 2000] {
            let mut targets: Vec<String> = (0..count).map(|i| format!("</T{i}>")).collect();
            assert!(with_targets(&targets).is_ok(), "{count} distinct targets");
            for (repeat_at, of) in [(count - 1, 0), (count / 2, count / 2 - 1)] {
                let repeated = targets[of].clone();
                let original = std::mem::replace(&mut targets[repeat_at], repeated);
                let error = with_targets(&targets).expect_err("a repeated target");
                assert!(error.contains("duplicate items"), "{count}: {error}");
                targets[repeat_at] = original;
            }
        }
    }
}
