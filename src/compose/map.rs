//! Namespace mapping across composition arcs (a PcpMapFunction): a set of
//! source-prefix -> target-prefix pairs; a path maps through its longest matching source.

/// Maps paths of a node's namespace to another namespace.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathMap {
    /// (source prefix, target prefix); `("/", "/")` is the root identity.
    pairs: Vec<(String, String)>,
}

/// True when `path` is `prefix` or below it (`/A` prefixes `/A/B`, `/A.x`, `/A{v=s}`).
pub fn has_prefix(path: &str, prefix: &str) -> bool {
    if prefix == "/" {
        return path.starts_with('/');
    }
    // After a variant selection a child name follows directly: `/A{v=x}Child`.
    path.strip_prefix(prefix).is_some_and(|rest| {
        rest.is_empty() || prefix.ends_with('}') || rest.starts_with(['/', '.', '{', '['])
    })
}

fn replace_prefix(path: &str, from: &str, to: &str) -> String {
    let rest = if from == "/" {
        &path[1..]
    } else {
        &path[from.len()..]
    };
    // What follows the prefix: a child needs '/' unless the prefix ends in a variant
    // selection (`/A{v=x}Child`); properties and selections attach directly.
    let rest = rest.strip_prefix('/').unwrap_or(rest);
    if rest.is_empty() {
        return to.to_string();
    }
    if rest.starts_with(['.', '{', '[']) || to.ends_with('}') {
        return format!("{}{rest}", if to == "/" { "" } else { to });
    }
    if to == "/" {
        format!("/{rest}")
    } else {
        format!("{to}/{rest}")
    }
}

impl PathMap {
    pub fn identity() -> Self {
        PathMap {
            pairs: vec![("/".into(), "/".into())],
        }
    }

    /// `source` -> `target`, plus the root identity (as references and class arcs have, so
    /// that paths outside the arc's source, such as global classes, map unchanged).
    pub fn arc(source: &str, target: &str) -> Self {
        let mut pairs = vec![(source.to_string(), target.to_string())];
        if source != "/" {
            pairs.push(("/".into(), "/".into()));
        }
        PathMap { pairs }
    }

    /// Maps a path; None when no pair covers it, or when the result would be claimed by a
    /// more specific pair's target (it is not reachable through this map).
    pub fn map(&self, path: &str) -> Option<String> {
        let (from, to) = self
            .pairs
            .iter()
            .filter(|(from, _)| has_prefix(path, from))
            .max_by_key(|(from, _)| from.len())?;
        let mapped = replace_prefix(path, from, to);
        // A path mapped by the root identity must not land inside a more specific target.
        let shadowed = self.pairs.iter().any(|(f, t)| {
            f.len() > from.len() && t != "/" && has_prefix(&mapped, t) && !has_prefix(path, f)
        });
        (!shadowed).then_some(mapped)
    }

    /// The inverse direction: target-namespace path back to the source namespace.
    pub fn map_inverse(&self, path: &str) -> Option<String> {
        let inverse = PathMap {
            pairs: self
                .pairs
                .iter()
                .map(|(a, b)| (b.clone(), a.clone()))
                .collect(),
        };
        inverse.map(path)
    }

    /// `outer ∘ self`: first this map, then `outer`.
    pub fn then(&self, outer: &PathMap) -> PathMap {
        let mut pairs: Vec<(String, String)> = Vec::new();
        for (from, to) in &self.pairs {
            if let Some(mapped) = outer.map(to) {
                pairs.push((from.clone(), mapped));
            }
        }
        // Pairs of the outer map whose sources lie under one of our targets also apply.
        for (from, to) in &outer.pairs {
            if let Some(source) = self.map_inverse(from)
                && !pairs.iter().any(|(f, _)| *f == source)
            {
                pairs.push((source, to.clone()));
            }
        }
        PathMap { pairs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_maps_its_source_and_global_paths() {
        let map = PathMap::arc("/Asset", "/World/Ref");
        assert_eq!(
            map.map("/Asset/Geom.x").as_deref(),
            Some("/World/Ref/Geom.x")
        );
        assert_eq!(map.map("/_class").as_deref(), Some("/_class"));
        // /World/Ref/X in the asset namespace would collide with the mapped target.
        assert_eq!(map.map("/World/Ref/X"), None);
        assert_eq!(
            map.map_inverse("/World/Ref/Geom").as_deref(),
            Some("/Asset/Geom")
        );
    }

    #[test]
    fn composition() {
        let inner = PathMap::arc("/Class", "/Asset");
        let outer = PathMap::arc("/Asset", "/World/Ref");
        let both = inner.then(&outer);
        assert_eq!(
            both.map("/Class/Child").as_deref(),
            Some("/World/Ref/Child")
        );
        assert!(has_prefix("/A{v=x}B", "/A"));
        let variant = PathMap::arc("/A{v=x}", "/A");
        assert_eq!(variant.map("/A{v=x}B.c").as_deref(), Some("/A/B.c"));
        assert_eq!(variant.map_inverse("/A/B").as_deref(), Some("/A{v=x}B"));
        assert_eq!(PathMap::arc("/A", "/").map("/A/B").as_deref(), Some("/B"));
        assert!(!has_prefix("/AB", "/A"));
    }
}
