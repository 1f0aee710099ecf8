//! Prim paths as Sdf spells them (`/A/B{set=sel}C`), handled element by element: a child
//! name or a variant selection is one element, as in `SdfPath`.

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
            let end = rest_trimmed.find(['/', '{']).unwrap_or(rest_trimmed.len());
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_and_joins() {
        assert_eq!(elements("/A/B{v=x}C"), vec!["A", "B", "{v=x}", "C"]);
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
