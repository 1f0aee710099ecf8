//! The path of the spec whose text is being read, as a chain of links on the reader's
//! stack: each nesting level adds one link (a parent reference and a name), so a layer
//! nested `n` levels deep costs `n` links, not `n` paths of up to `n` names each. The
//! path is written out only where one is needed: to anchor a relative path, to name the
//! spec in an error, to match a worker's parent.

use std::fmt;

#[derive(Clone, Copy)]
pub(crate) enum SpecPath<'p> {
    /// A path written out: "" (the parent of the root prims), "/" (the layer), or the
    /// parent prim of a worker's read.
    Text(&'p str),
    /// The prim `name` under `parent`: `parent/name`.
    Prim(&'p SpecPath<'p>, &'p str),
    /// A variant of a set on `parent`: `parent{set=variant}`.
    Variant(&'p SpecPath<'p>, &'p str, &'p str),
    /// The property `name` of `parent`: `parent.name`.
    Property(&'p SpecPath<'p>, &'p str),
}

impl SpecPath<'_> {
    /// The path as the reader writes it (a prim under a variant is `/A{v=a}/B`).
    pub(crate) fn text(&self) -> String {
        self.to_string()
    }
}

/// Writes the links from the outermost one, with a loop: a chain may be far deeper than
/// a recursion over it could go.
impl fmt::Display for SpecPath<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut links = Vec::new();
        let mut link = self;
        let root = loop {
            match link {
                SpecPath::Text(text) => break text,
                SpecPath::Prim(parent, _)
                | SpecPath::Variant(parent, ..)
                | SpecPath::Property(parent, _) => {
                    links.push(link);
                    link = parent;
                }
            }
        };
        f.write_str(root)?;
        for link in links.iter().rev() {
            match link {
                SpecPath::Prim(_, name) => write!(f, "/{name}")?,
                SpecPath::Variant(_, set, variant) => write!(f, "{{{set}={variant}}}")?,
                SpecPath::Property(_, name) => write!(f, ".{name}")?,
                SpecPath::Text(_) => unreachable!("only the last link is text"),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::SpecPath;

    #[test]
    fn links_are_written_from_the_outermost() {
        let root = SpecPath::Text("");
        let a = SpecPath::Prim(&root, "A");
        let variant = SpecPath::Variant(&a, "v", "x");
        let b = SpecPath::Prim(&variant, "B");
        let property = SpecPath::Property(&b, "r");
        assert_eq!(property.text(), "/A{v=x}/B.r");
        assert_eq!(variant.text(), "/A{v=x}");
        let worker = SpecPath::Text("/W/X");
        assert_eq!(SpecPath::Prim(&worker, "C").text(), "/W/X/C");
    }
}
