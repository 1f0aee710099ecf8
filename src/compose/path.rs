//! Prim paths as Sdf spells them (`/A/B{set=sel}C`), handled element by element: a child
//! name or a variant selection is one element, as in `SdfPath`.

use std::hash::Hasher;
use std::sync::{Arc, OnceLock};

use crate::usda::names::NameHasher;

/// The elements of an absolute prim path, one by one: indexing asks for counts, names
/// and parents of long paths so often that it must not collect them.
struct Elements<'a> {
    rest: &'a str,
}

impl<'a> Iterator for Elements<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        loop {
            let rest = self.rest;
            if rest.is_empty() {
                return None;
            }
            if rest.starts_with('{') {
                let end = rest.find('}').map_or(rest.len(), |i| i + 1);
                self.rest = &rest[end..];
                return Some(&rest[..end]);
            }
            let rest_trimmed = rest.strip_prefix('/').unwrap_or(rest);
            // Bytes, not chars: both separators are ASCII, which no other character's
            // UTF-8 contains, and a char-set search decodes every character (every
            // target a collection names is looked up by its text).
            let end = (rest_trimmed.bytes())
                .position(|b| b == b'/' || b == b'{')
                .unwrap_or(rest_trimmed.len());
            if end == 0 {
                // A stray separator: skip it rather than loop forever.
                self.rest = &rest_trimmed[rest_trimmed.len().min(1)..];
                continue;
            }
            self.rest = &rest_trimmed[end..];
            return Some(&rest_trimmed[..end]);
        }
    }
}

fn iter(path: &str) -> Elements<'_> {
    Elements {
        rest: path.strip_prefix('/').unwrap_or(path),
    }
}

/// The elements of an absolute prim path: names and `{set=sel}` selections.
pub fn elements(path: &str) -> Vec<&str> {
    iter(path).collect()
}

/// Joins elements back into a path; a name right after a selection attaches directly.
pub fn join(elements: &[&str]) -> String {
    join_iter(elements.iter().copied(), 0)
}

fn join_iter<'a>(elements: impl Iterator<Item = &'a str>, capacity: usize) -> String {
    let mut out = String::with_capacity(capacity.max(1));
    out.push('/');
    let mut after_name = false;
    for e in elements {
        let selection = e.starts_with('{');
        if after_name && !selection {
            out.push('/');
        }
        out.push_str(e);
        after_name = !selection;
    }
    out
}

pub fn element_count(path: &str) -> usize {
    iter(path).count()
}

/// Elements that are not variant selections (namespace depth).
pub fn non_variant_count(path: &str) -> usize {
    iter(path).filter(|e| !e.starts_with('{')).count()
}

/// True when `prefix`'s elements begin `path`'s (`/` prefixes every absolute path).
pub fn has_prefix(path: &str, prefix: &str) -> bool {
    if prefix == "/" {
        return path.starts_with('/');
    }
    if !path.starts_with('/') || !prefix.starts_with('/') {
        return false;
    }
    match path.strip_prefix(prefix) {
        Some(rest) => rest.is_empty() || rest.starts_with(['/', '{']) || prefix.ends_with('}'),
        None => false,
    }
}

/// `path` with its prefix `old` replaced by `new`; None when `old` is no prefix.
pub fn replace_prefix(path: &str, old: &str, new: &str) -> Option<String> {
    if !has_prefix(path, old) {
        return None;
    }
    let skip = element_count(old);
    let capacity = path.len() + new.len();
    Some(join_iter(iter(new).chain(iter(path).skip(skip)), capacity))
}

/// The parent path (`/A{v=x}` -> `/A`, `/A` -> `/`); empty for `/`.
pub fn parent(path: &str) -> String {
    if path == "/" || path.is_empty() {
        return String::new();
    }
    let keep = element_count(path).saturating_sub(1);
    join_iter(iter(path).take(keep), path.len())
}

/// The last element's name (empty for `/`).
pub fn name(path: &str) -> &str {
    iter(path).last().unwrap_or("")
}

pub fn append_child(path: &str, child: &str) -> String {
    if path == "/" {
        format!("/{child}")
    } else if path.ends_with('}') {
        format!("{path}{child}")
    } else {
        format!("{path}/{child}")
    }
}

pub fn append_variant(path: &str, set: &str, selection: &str) -> String {
    format!("{path}{{{set}={selection}}}")
}

pub fn is_variant_selection_path(path: &str) -> bool {
    path.ends_with('}')
}

pub fn contains_variant(path: &str) -> bool {
    path.contains('{')
}

/// The set and selection of a path's last element, when it is a selection.
pub fn variant_selection(path: &str) -> Option<(&str, &str)> {
    let last = iter(path).last()?;
    last.strip_prefix('{')?.strip_suffix('}')?.split_once('=')
}

pub fn strip_variants(path: &str) -> String {
    join_iter(iter(path).filter(|e| !e.starts_with('{')), path.len())
}

/// The path without its trailing variant selections (`SdfPath::GetPrimPath`).
pub fn prim_path(path: &str) -> String {
    let mut e = elements(path);
    while e.last().is_some_and(|l| l.starts_with('{')) {
        e.pop();
    }
    join(&e)
}

/// A root prim's path: one element, not a selection.
pub fn is_root_prim_path(path: &str) -> bool {
    let mut e = iter(path);
    e.next().is_some_and(|first| !first.starts_with('{')) && e.next().is_none()
}

/// A prim path as a chain of shared elements, as `SdfPath` keeps its nodes: a child's
/// path costs its own element however deep it is, where a string of the whole path costs
/// the depth (a chain of 1.5 * 10^4 nested prims held 0.8 GB of path strings). An element
/// is a name or a variant selection `{set=sel}` (index sites below a variant arc). The
/// text is made on first use and kept; code that only passes a path on never makes it.
#[derive(Clone)]
pub struct PrimPath(Arc<PathNode>);

struct PathNode {
    /// None at the absolute root `/`.
    parent: Option<PrimPath>,
    /// A prim name or a `{set=sel}` selection; empty at the root.
    name: Box<str>,
    /// Names from the root (selections not counted): 0 at the root.
    depth: u32,
    /// Elements from the root, selections counted.
    elements: u32,
    /// Bytes of the text.
    len: usize,
    /// The [`text_hash`] of the text, kept so that a table of paths needs no text.
    hash: u64,
    text: OnceLock<Box<str>>,
}

/// A path's hash, element by element as [`PrimPath`] keeps it.
fn chain_hash(parent: u64, element: &str) -> u64 {
    let mut hasher = NameHasher::default();
    hasher.write_u64(parent);
    hasher.write(element.as_bytes());
    hasher.finish()
}

const ROOT_HASH: u64 = 0;

/// The hash [`PrimPath::hash`] gives the path spelled `text`, from its text.
pub fn text_hash(text: &str) -> u64 {
    iter(text).fold(ROOT_HASH, chain_hash)
}

impl PrimPath {
    /// The absolute root `/`, the pseudo-root's path.
    pub fn root() -> PrimPath {
        PrimPath(Arc::new(PathNode {
            parent: None,
            name: "".into(),
            depth: 0,
            elements: 0,
            len: 1,
            hash: ROOT_HASH,
            text: OnceLock::new(),
        }))
    }

    /// The path one element below: a name, or a `{set=sel}` selection.
    pub fn child(&self, name: &str) -> PrimPath {
        let selection = name.starts_with('{');
        PrimPath(Arc::new(PathNode {
            parent: Some(self.clone()),
            name: name.into(),
            depth: self.0.depth + u32::from(!selection),
            elements: self.0.elements + 1,
            len: self.0.len + usize::from(self.separates(name)) + name.len(),
            hash: chain_hash(self.0.hash, name),
            text: OnceLock::new(),
        }))
    }

    /// Whether a `/` comes between this path and a child element: a name after a name.
    fn separates(&self, child: &str) -> bool {
        !self.is_root() && !child.starts_with('{') && !self.is_variant_selection()
    }

    /// The path with a variant selection appended (`/A` -> `/A{set=sel}`).
    pub fn variant(&self, set: &str, selection: &str) -> PrimPath {
        self.child(&format!("{{{set}={selection}}}"))
    }

    /// Whether the last element is a variant selection.
    pub fn is_variant_selection(&self) -> bool {
        self.0.name.starts_with('{')
    }

    /// The path of a prim path's text (`/A/B`, `/A{v=x}B`), built element by element.
    pub fn from_text(text: &str) -> PrimPath {
        iter(text).fold(PrimPath::root(), |path, name| path.child(name))
    }

    pub fn is_root(&self) -> bool {
        self.0.parent.is_none()
    }

    pub fn parent(&self) -> Option<&PrimPath> {
        self.0.parent.as_ref()
    }

    /// The last element's name (empty for `/`).
    pub fn name(&self) -> &str {
        &self.0.name
    }

    /// Names from the root (namespace depth; selections not counted).
    pub fn depth(&self) -> usize {
        self.0.depth as usize
    }

    /// Elements from the root, selections counted ([`element_count`] of the text).
    pub fn element_count(&self) -> usize {
        self.0.elements as usize
    }

    pub fn hash(&self) -> u64 {
        self.0.hash
    }

    /// The text, made once.
    pub fn as_str(&self) -> &str {
        self.0.text.get_or_init(|| self.text().into_boxed_str())
    }

    /// The text, made anew unless it was kept: for callers that need it once, so that a
    /// deep chain's paths are not all kept.
    pub fn text(&self) -> String {
        if let Some(text) = self.0.text.get() {
            return text.to_string();
        }
        let mut names = Vec::with_capacity(self.element_count());
        let mut at = self;
        while let Some(parent) = at.parent() {
            names.push(at.name());
            at = parent;
        }
        join_iter(names.into_iter().rev(), self.0.len)
    }

    /// Whether `text` spells this path, compared name by name from the last.
    pub fn eq_text(&self, text: &str) -> bool {
        if text.len() != self.0.len {
            return false;
        }
        let mut rest = text;
        let mut at = self;
        while let Some(parent) = at.parent() {
            let Some(before) = rest.strip_suffix(at.name()) else {
                return false;
            };
            rest = if !parent.separates(at.name()) {
                before
            } else {
                match before.strip_suffix('/') {
                    Some(before) => before,
                    None => return false,
                }
            };
            at = parent;
        }
        rest == "/"
    }

    /// True when `prefix` is this path or one of its ancestors.
    pub fn has_prefix(&self, prefix: &PrimPath) -> bool {
        let mut at = self;
        while at.element_count() > prefix.element_count() {
            match at.parent() {
                Some(parent) => at = parent,
                None => return false,
            }
        }
        at == prefix
    }
}

impl PartialEq for PrimPath {
    fn eq(&self, other: &PrimPath) -> bool {
        let (mut a, mut b) = (self, other);
        if a.0.hash != b.0.hash || a.0.len != b.0.len || a.0.elements != b.0.elements {
            return false;
        }
        while !Arc::ptr_eq(&a.0, &b.0) {
            match (a.parent(), b.parent()) {
                (Some(pa), Some(pb)) if a.name() == b.name() => (a, b) = (pa, pb),
                // Two roots made apart.
                (None, None) => return true,
                _ => return false,
            }
        }
        true
    }
}

impl Eq for PrimPath {}

impl PartialEq<str> for PrimPath {
    fn eq(&self, other: &str) -> bool {
        self.eq_text(other)
    }
}

impl PartialEq<&str> for PrimPath {
    fn eq(&self, other: &&str) -> bool {
        self.eq_text(other)
    }
}

impl PartialEq<String> for PrimPath {
    fn eq(&self, other: &String) -> bool {
        self.eq_text(other)
    }
}

/// The text, as code that took prim paths as strings reads them.
impl std::ops::Deref for PrimPath {
    type Target = str;

    fn deref(&self) -> &str {
        self.as_str()
    }
}

/// Written without keeping the text: `to_string()` makes a copy and keeps none.
impl std::fmt::Display for PrimPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0.text.get() {
            Some(text) => f.write_str(text),
            None => f.write_str(&self.text()),
        }
    }
}

impl std::fmt::Debug for PrimPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// A deep chain is dropped from its leaf: a recursive drop of the parents would take a
/// stack frame per level.
impl Drop for PathNode {
    fn drop(&mut self) {
        let mut next = self.parent.take();
        while let Some(path) = next {
            next = match Arc::try_unwrap(path.0) {
                Ok(mut node) => node.parent.take(),
                Err(_) => None,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_and_joins() {
        assert_eq!(elements("/A/B{v=x}C"), vec!["A", "B", "{v=x}", "C"]);
        // Names are Unicode identifiers: the separators are found between characters.
        assert_eq!(elements("/Äß/Ω{v=é}C"), vec!["Äß", "Ω", "{v=é}", "C"]);
        assert_eq!(join(&["A", "B", "{v=x}", "C"]), "/A/B{v=x}C");
        assert_eq!(join(&[]), "/");
        assert_eq!(parent("/A{v=x}"), "/A");
        assert_eq!(parent("/A"), "/");
        assert_eq!(parent("/"), "");
        assert_eq!(non_variant_count("/A{v=x}B"), 2);
        assert_eq!(strip_variants("/A{v=x}B{w=y}"), "/A/B");
        assert_eq!(prim_path("/A{v=x}{w=y}"), "/A");
        assert_eq!(variant_selection("/A{v=x}"), Some(("v", "x")));
        assert!(is_root_prim_path("/A"));
        assert!(!is_root_prim_path("/A{v=x}"));
    }

    #[test]
    fn prim_paths_read_as_their_text() {
        let root = PrimPath::root();
        let a = root.child("A");
        let b = a.child("B");
        assert_eq!(
            (root.text(), b.text(), b.to_string()),
            ("/".into(), "/A/B".into(), "/A/B".into())
        );
        assert_eq!(&*b, "/A/B");
        assert!(b.eq_text("/A/B") && root.eq_text("/"));
        for other in ["/A/B/", "/A", "/AB", "A/B", "/A//B", "/X/B", "/A/C"] {
            assert!(!b.eq_text(other), "{other}");
        }
        assert_eq!(b.hash(), text_hash("/A/B"));
        assert_eq!(root.hash(), text_hash("/"));
        assert_eq!(PrimPath::from_text("/A/B"), b);
        assert_ne!(PrimPath::from_text("/A/C"), b);
        assert_ne!(PrimPath::from_text("/A"), b);
        assert!(b.has_prefix(&a) && b.has_prefix(&root) && b.has_prefix(&b));
        assert!(!a.has_prefix(&b) && !b.has_prefix(&root.child("X")));
        assert_eq!(
            (b.name(), b.depth(), root.name(), root.depth()),
            ("B", 2, "", 0)
        );
    }

    /// Selections attach to the element before them, and a name after one attaches
    /// directly, as in the text.
    #[test]
    fn prim_paths_hold_variant_selections() {
        let a = PrimPath::root().child("A");
        let v = a.variant("v", "x");
        let b = v.child("B");
        let w = b.variant("w", "y").child("C").child("D");
        assert_eq!((v.text(), b.text()), ("/A{v=x}".into(), "/A{v=x}B".into()));
        assert_eq!(w.text(), "/A{v=x}B{w=y}C/D");
        assert!(w.eq_text("/A{v=x}B{w=y}C/D") && !w.eq_text("/A{v=x}/B{w=y}C/D"));
        assert_eq!(PrimPath::from_text("/A{v=x}B{w=y}C/D"), w);
        assert_eq!(w.hash(), text_hash("/A{v=x}B{w=y}C/D"));
        assert_eq!((w.depth(), w.element_count()), (4, 6));
        assert!(v.is_variant_selection() && !b.is_variant_selection());
        assert!(b.has_prefix(&v) && b.has_prefix(&a) && !v.has_prefix(&b));
        assert_ne!(v, a.variant("v", "z"));
    }

    /// A chain far deeper than a test thread's stack could drop recursively.
    #[test]
    fn deep_chains_drop_without_recursing() {
        let mut path = PrimPath::root();
        for _ in 0..1_000_000 {
            path = path.child("P");
        }
        assert_eq!(path.depth(), 1_000_000);
        drop(path);
    }

    #[test]
    fn prefixes() {
        assert!(has_prefix("/A/B", "/A"));
        assert!(has_prefix("/A{v=x}B", "/A"));
        assert!(has_prefix("/A{v=x}B", "/A{v=x}"));
        assert!(!has_prefix("/AB", "/A"));
        assert!(has_prefix("/A", "/"));
        assert_eq!(
            replace_prefix("/A/B/C", "/A/B", "/X").as_deref(),
            Some("/X/C")
        );
        assert_eq!(
            replace_prefix("/A/C", "/A", "/A{v=x}").as_deref(),
            Some("/A{v=x}C")
        );
        assert_eq!(replace_prefix("/A", "/B", "/C"), None);
    }
}
