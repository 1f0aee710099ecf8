//! SdfPath text: validation (the grammar of `<...>` path references) and anchoring of
//! relative paths, as the text reader stores them.

use unicode_ident::{is_xid_continue, is_xid_start};

/// What a parsed path is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PathShape {
    pub absolute: bool,
    /// Ends in a property (`.name`), possibly with a target or mapper.
    pub property: bool,
    pub variant_selection: bool,
    /// Has `[target]`, `.mapper[...]` or `.expression`.
    pub target: bool,
    /// The absolute root `/` alone, or `.` alone.
    pub root_only: bool,
}

impl PathShape {
    /// A prim path: not a property, not the root, no target.
    pub fn is_prim(self) -> bool {
        !self.property && !self.root_only && !self.target
    }
}

/// Identifier = (XID_Start | '_') XID_Continue*. Returns its byte length.
#[inline]
pub fn identifier_len(s: &str) -> usize {
    // ASCII fast path: most names are ASCII; fall back to Unicode at the first other byte.
    let bytes = s.as_bytes();
    match bytes.first() {
        Some(&b) if is_ascii_identifier_start(b) => {
            let n = ascii_identifier_end(bytes, 1);
            if n == bytes.len() || bytes[n].is_ascii() {
                return n;
            }
        }
        Some(b) if b.is_ascii() => return 0,
        _ => {}
    }
    identifier_len_unicode(s)
}

/// What an ASCII byte is to an identifier: one table load per byte instead of the
/// range compares of `is_ascii_alphanumeric`.
const OTHER: u8 = 0;
const START: u8 = 1;
const DIGIT: u8 = 2;
static IDENTIFIER_BYTE: [u8; 256] = {
    let mut table = [OTHER; 256];
    let mut b = 0;
    while b < 128 {
        let byte = b as u8;
        table[b] = if byte.is_ascii_alphabetic() || byte == b'_' {
            START
        } else if byte.is_ascii_digit() {
            DIGIT
        } else {
            OTHER
        };
        b += 1;
    }
    table
};

/// A letter or '_': an ASCII byte that starts an identifier.
#[inline]
pub(super) fn is_ascii_identifier_start(byte: u8) -> bool {
    IDENTIFIER_BYTE[usize::from(byte)] == START
}

/// The end of the run of ASCII identifier characters (letters, digits, '_') from `at`.
#[inline]
pub(super) fn ascii_identifier_end(bytes: &[u8], mut at: usize) -> usize {
    while let Some(&b) = bytes.get(at)
        && IDENTIFIER_BYTE[usize::from(b)] != OTHER
    {
        at += 1;
    }
    at
}

/// [`identifier_len`] past the ASCII fast path.
#[cold]
fn identifier_len_unicode(s: &str) -> usize {
    let mut chars = s.char_indices();
    match chars.next() {
        Some((_, c)) if c == '_' || is_xid_start(c) => {}
        _ => return 0,
    }
    for (i, c) in chars {
        if !is_xid_continue(c) {
            return i;
        }
    }
    s.len()
}

struct PathCursor<'a> {
    s: &'a str,
    pos: usize,
    shape: PathShape,
    /// Nesting of `[target]` paths, bounded like every other nesting in the reader.
    depth: usize,
}

impl<'a> PathCursor<'a> {
    fn rest(&self) -> &'a str {
        &self.s[self.pos..]
    }

    fn eat(&mut self, c: char) -> bool {
        if self.rest().starts_with(c) {
            self.pos += c.len_utf8();
            true
        } else {
            false
        }
    }

    fn identifier(&mut self) -> bool {
        let n = identifier_len(self.rest());
        self.pos += n;
        n > 0
    }

    fn blanks(&mut self) {
        while self.eat(' ') || self.eat('\t') {}
    }

    /// `{set=variant}`: set names allow '-', variant names an optional leading '.' then
    /// identifier characters, '|' and '-'.
    fn variant_selection(&mut self) -> Result<bool, ()> {
        let start = self.pos;
        self.blanks();
        if !self.eat('{') {
            self.pos = start;
            return Ok(false);
        }
        self.blanks();
        let rest = self.rest();
        let mut chars = rest.char_indices();
        match chars.next() {
            Some((_, c)) if c == '_' || is_xid_start(c) => {}
            _ => return Err(()),
        }
        let mut end = rest.len();
        for (i, c) in chars {
            if !(is_xid_continue(c) || c == '-') {
                end = i;
                break;
            }
        }
        self.pos += end;
        self.blanks();
        if !self.eat('=') {
            return Err(());
        }
        self.blanks();
        self.eat('.');
        while let Some(c) = self.rest().chars().next() {
            if is_xid_continue(c) || c == '|' || c == '-' {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
        self.blanks();
        if !self.eat('}') {
            return Err(());
        }
        self.shape.variant_selection = true;
        Ok(true)
    }

    fn variant_selections(&mut self) -> Result<bool, ()> {
        let mut any = false;
        while self.variant_selection()? {
            any = true;
        }
        Ok(any)
    }

    /// PrimName (('/' | VariantSelections) PrimName)* VariantSelections?
    fn prim_elements(&mut self) -> Result<bool, ()> {
        if !self.identifier() {
            return Ok(false);
        }
        loop {
            let save = self.pos;
            let separated = if self.eat('/') {
                true
            } else {
                self.variant_selections()?
            };
            if !separated {
                break;
            }
            if !self.identifier() {
                // A trailing variant selection ends the prim part; a trailing '/' is not ours.
                if self.s[save..self.pos].starts_with('/') {
                    self.pos = save;
                }
                break;
            }
        }
        Ok(true)
    }

    fn property_name(&mut self) -> bool {
        if !self.identifier() {
            return false;
        }
        loop {
            let save = self.pos;
            if self.eat(':') && self.identifier() {
                continue;
            }
            self.pos = save;
            return true;
        }
    }

    fn bracket_path(&mut self) -> Result<bool, ()> {
        if !self.eat('[') {
            return Ok(false);
        }
        self.depth += 1;
        if self.depth > super::lex::MAX_PATH_DEPTH {
            return Err(());
        }
        self.path()?;
        if !self.eat(']') {
            return Err(());
        }
        self.depth -= 1;
        self.shape.target = true;
        Ok(true)
    }

    /// '.' PropertyName ( [target] (.relattr ...)? | .mapper[path](.arg)? | .expression )?
    fn property_elements(&mut self) -> Result<bool, ()> {
        let save = self.pos;
        if !self.eat('.') || !self.property_name() {
            self.pos = save;
            return Ok(false);
        }
        self.shape.property = true;
        if self.bracket_path()? {
            let save = self.pos;
            if self.eat('.') {
                if !self.property_name() {
                    return Err(());
                }
                if !self.bracket_path()? && !self.mapper_or_expression()? {
                    // plain relational attribute
                }
            } else {
                self.pos = save;
            }
        } else {
            self.mapper_or_expression()?;
        }
        Ok(true)
    }

    fn mapper_or_expression(&mut self) -> Result<bool, ()> {
        let rest = self.rest();
        if let Some(after) = rest.strip_prefix(".mapper")
            && !after.starts_with(|c: char| is_xid_continue(c))
        {
            {
                self.pos += ".mapper".len();
                if !self.bracket_path()? {
                    return Err(());
                }
                let save = self.pos;
                if !(self.eat('.') && self.identifier()) {
                    self.pos = save;
                }
                return Ok(true);
            }
        }
        if let Some(after) = rest.strip_prefix(".expression")
            && !after.starts_with(|c: char| is_xid_continue(c))
        {
            {
                self.pos += ".expression".len();
                self.shape.target = true;
                return Ok(true);
            }
        }
        Ok(false)
    }

    fn path_elements(&mut self) -> Result<bool, ()> {
        if self.prim_elements()? {
            self.property_elements()?;
            Ok(true)
        } else {
            self.property_elements()
        }
    }

    fn path(&mut self) -> Result<(), ()> {
        if self.eat('/') {
            self.shape.absolute = true;
            if self.prim_elements()? {
                self.property_elements()?;
            } else {
                self.shape.root_only = true;
            }
            return Ok(());
        }
        if self.rest().starts_with("..") {
            self.pos += 2;
            loop {
                let save = self.pos;
                if self.eat('/') && self.rest().starts_with("..") {
                    self.pos += 2;
                } else {
                    self.pos = save;
                    break;
                }
            }
            let save = self.pos;
            if !(self.eat('/') && self.path_elements()?) {
                self.pos = save;
            }
            return Ok(());
        }
        if self.path_elements()? {
            return Ok(());
        }
        if self.eat('.') {
            self.shape.root_only = true;
            return Ok(());
        }
        Err(())
    }
}

/// Parses a whole path string; None if it is not a valid SdfPath.
pub fn parse_path(s: &str) -> Option<PathShape> {
    let mut cursor = PathCursor {
        s,
        pos: 0,
        shape: PathShape::default(),
        depth: 0,
    };
    cursor.path().ok()?;
    (cursor.pos == s.len()).then_some(cursor.shape)
}

/// The longest prefix of `s` that is a valid path, if any (for `<...>` references).
pub fn path_prefix_len(s: &str) -> Option<usize> {
    let mut cursor = PathCursor {
        s,
        pos: 0,
        shape: PathShape::default(),
        depth: 0,
    };
    cursor.path().ok()?;
    Some(cursor.pos)
}

/// Removes `{set=sel}` selections: `/A{v=x}B` -> `/A/B`.
pub fn strip_variant_selections(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut depth = 0;
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 && chars.peek().is_some_and(|&n| n != '.' && n != '{') {
                    out.push('/');
                }
            }
            _ if depth == 0 => out.push(c),
            _ => {}
        }
    }
    out
}

/// Anchors a relative path at an absolute prim path, as SdfPath::MakeAbsolutePath does.
/// Returns None when `..` climbs above the root.
pub fn make_absolute(path: &str, anchor: &str) -> Option<String> {
    if path.starts_with('/') {
        return Some(path.to_string());
    }
    let mut prims: Vec<&str> = anchor.split('/').filter(|s| !s.is_empty()).collect();
    let mut rest = path;
    loop {
        if let Some(r) = rest.strip_prefix("..") {
            prims.pop()?;
            rest = r.strip_prefix('/').unwrap_or(r);
        } else if rest == "." {
            rest = "";
        } else if let Some(r) = rest.strip_prefix("./") {
            rest = r;
        } else {
            break;
        }
    }
    let mut out = String::new();
    for p in &prims {
        out.push('/');
        out.push_str(p);
    }
    if rest.starts_with('.') {
        // A property of the absolute root (`/.b`) is what SdfPath makes of `../.b` at `/A`.
        if out.is_empty() {
            out.push('/');
        }
        out.push_str(rest);
    } else if !rest.is_empty() {
        out.push('/');
        out.push_str(rest);
    }
    if out.is_empty() {
        out.push('/');
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn valid_and_invalid_paths() {
        for ok in [
            "/",
            "/A",
            "/A/B.c:d",
            "A/B",
            "../A",
            "..",
            "../..",
            ".",
            ".x",
            "/A{v=x}B",
            "/A{v=}",
            "/A.rel[/B].attr",
            "/A.a.mapper[/B.c]",
            "/A.a.expression",
            "/Ä/ß",
        ] {
            assert!(parse_path(ok).is_some(), "{ok} should parse");
        }
        for bad in [
            "",
            "//A",
            "/A/",
            "/A.",
            "/1A",
            "/A B",
            "A//B",
            "/A{v}",
            "/A.b.c",
            "/A{v=a.b}",
        ] {
            assert!(parse_path(bad).is_none(), "{bad} should not parse");
        }
    }

    #[test]
    fn shapes() {
        let prop = parse_path("/A.b").unwrap();
        assert!(prop.property && prop.absolute && !prop.is_prim());
        assert!(parse_path("/A/B").unwrap().is_prim());
        assert!(parse_path("/A{v=x}B").unwrap().variant_selection);
        assert!(parse_path("/").unwrap().root_only);
    }

    #[test]
    fn anchoring() {
        assert_eq!(make_absolute("B/C", "/A").unwrap(), "/A/B/C");
        assert_eq!(make_absolute("../B", "/A/X").unwrap(), "/A/B");
        assert_eq!(make_absolute(".b", "/A").unwrap(), "/A.b");
        assert_eq!(make_absolute("../.b", "/A/X").unwrap(), "/A.b");
        assert_eq!(make_absolute("..", "/A").unwrap(), "/");
        assert_eq!(make_absolute("/Z", "/A").unwrap(), "/Z");
        assert!(make_absolute("../..", "/A").is_none());
        assert_eq!(make_absolute("../.b", "/A").unwrap(), "/.b");
        assert_eq!(strip_variant_selections("/A{v=x}B/C"), "/A/B/C");
        assert_eq!(strip_variant_selections("/A{v=x}"), "/A");
    }
}
