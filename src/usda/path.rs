//! SdfPath text: validation (the grammar of `<...>` path references) and anchoring of
//! relative paths, as the text reader stores them.

use unicode_ident::{is_xid_continue, is_xid_start};

/// What the last element of a path is: the SdfPath node kinds the text grammar makes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PathKind {
    /// The absolute root `/`.
    #[default]
    Root,
    /// A prim name, or `..`.
    Prim,
    /// Ends in `{set=variant}`.
    VariantSelection,
    /// `.name`.
    Property,
    /// `.name[path]`.
    Target,
    /// `.name[path].name`.
    RelationalAttribute,
    /// `.name.mapper[path]`.
    Mapper,
    /// `.name.mapper[path].arg`.
    MapperArg,
    /// `.name.expression`.
    Expression,
}

/// What a parsed path is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PathShape {
    pub absolute: bool,
    pub kind: PathKind,
    /// Variant selections among the prims (SdfPath::ContainsPrimVariantSelection): those
    /// inside a bracketed path do not count.
    pub prim_variant_selection: bool,
}

impl PathShape {
    /// SdfPath::IsPrimPath: a prim (also `..`), not a variant selection or the root.
    pub fn is_prim(self) -> bool {
        self.kind == PathKind::Prim
    }

    /// SdfPath::IsPropertyPath: a property of a prim or a relational attribute.
    pub fn is_property(self) -> bool {
        matches!(
            self.kind,
            PathKind::Property | PathKind::RelationalAttribute
        )
    }

    /// SdfPath::IsMapperPath.
    pub fn is_mapper(self) -> bool {
        self.kind == PathKind::Mapper
    }
}

/// Why text is not a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathError {
    /// Not the grammar's.
    Invalid,
    /// A `[` nested deeper than the levels allowed, at this byte offset.
    TooDeep(usize),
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

/// The length of the plain absolute prim path at the start of `bytes` (`/A/B_1`: ASCII
/// identifiers, each after a `/`), the form nearly every target and include is written
/// in; None when the text does not start so. What follows is the caller's to check: a
/// path that goes on (`.attr`, `{v=x}`, a non-ASCII letter) is the grammar's to read.
#[inline]
pub fn plain_prim_path_len(bytes: &[u8]) -> Option<usize> {
    let mut at = 0;
    while bytes.get(at) == Some(&b'/') {
        if !bytes
            .get(at + 1)
            .is_some_and(|&b| is_ascii_identifier_start(b))
        {
            return None;
        }
        at = ascii_identifier_end(bytes, at + 2);
    }
    (at > 0).then_some(at)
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
    /// Nesting of `[path]` brackets: each level recurses, so the caller bounds it.
    depth: usize,
    max_depth: usize,
}

type Step<T> = Result<T, PathError>;

impl<'a> PathCursor<'a> {
    fn new(s: &'a str, max_depth: usize) -> Self {
        PathCursor {
            s,
            pos: 0,
            shape: PathShape::default(),
            depth: 0,
            max_depth,
        }
    }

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
    fn variant_selection(&mut self) -> Step<bool> {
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
            _ => return Err(PathError::Invalid),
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
            return Err(PathError::Invalid);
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
            return Err(PathError::Invalid);
        }
        self.shape.prim_variant_selection = true;
        Ok(true)
    }

    fn variant_selections(&mut self) -> Step<bool> {
        let mut any = false;
        while self.variant_selection()? {
            any = true;
        }
        Ok(any)
    }

    /// PrimName (('/' | VariantSelections) PrimName)* VariantSelections?
    fn prim_elements(&mut self) -> Step<bool> {
        if !self.identifier() {
            return Ok(false);
        }
        self.shape.kind = PathKind::Prim;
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
                } else {
                    self.shape.kind = PathKind::VariantSelection;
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

    /// `[path]`: the bracketed path's own shape is not this path's.
    fn bracket_path(&mut self) -> Step<bool> {
        if !self.eat('[') {
            return Ok(false);
        }
        if self.depth == self.max_depth {
            return Err(PathError::TooDeep(self.pos - 1));
        }
        self.depth += 1;
        let outer = std::mem::take(&mut self.shape);
        self.path()?;
        self.shape = outer;
        if !self.eat(']') {
            return Err(PathError::Invalid);
        }
        self.depth -= 1;
        Ok(true)
    }

    /// '.' PropertyName ( [target] (.relattr ...)? | .mapper[path](.arg)? | .expression )?
    fn property_elements(&mut self) -> Step<bool> {
        let save = self.pos;
        if !self.eat('.') || !self.property_name() {
            self.pos = save;
            return Ok(false);
        }
        self.shape.kind = PathKind::Property;
        if self.bracket_path()? {
            self.shape.kind = PathKind::Target;
            let save = self.pos;
            if self.eat('.') {
                if !self.property_name() {
                    return Err(PathError::Invalid);
                }
                self.shape.kind = PathKind::RelationalAttribute;
                if self.bracket_path()? {
                    self.shape.kind = PathKind::Target;
                } else {
                    self.mapper_or_expression()?;
                }
            } else {
                self.pos = save;
            }
        } else {
            self.mapper_or_expression()?;
        }
        Ok(true)
    }

    fn mapper_or_expression(&mut self) -> Step<bool> {
        let rest = self.rest();
        if let Some(after) = rest.strip_prefix(".mapper")
            && !after.starts_with(|c: char| is_xid_continue(c))
        {
            self.pos += ".mapper".len();
            if !self.bracket_path()? {
                return Err(PathError::Invalid);
            }
            self.shape.kind = PathKind::Mapper;
            let save = self.pos;
            if self.eat('.') && self.identifier() {
                self.shape.kind = PathKind::MapperArg;
            } else {
                self.pos = save;
            }
            return Ok(true);
        }
        if let Some(after) = rest.strip_prefix(".expression")
            && !after.starts_with(|c: char| is_xid_continue(c))
        {
            self.pos += ".expression".len();
            self.shape.kind = PathKind::Expression;
            return Ok(true);
        }
        Ok(false)
    }

    fn path_elements(&mut self) -> Step<bool> {
        if self.prim_elements()? {
            self.property_elements()?;
            Ok(true)
        } else {
            self.property_elements()
        }
    }

    /// '/' PrimFirstPathElts? | DotDots ('/' PathElts)? | PathElts. usd-core's grammar also
    /// lists a lone '.', but a '.' must start a property there, so no text path is one.
    fn path(&mut self) -> Step<()> {
        if self.eat('/') {
            self.shape.absolute = true;
            if self.prim_elements()? {
                self.property_elements()?;
            }
            return Ok(());
        }
        if self.rest().starts_with("..") {
            self.pos += 2;
            self.shape.kind = PathKind::Prim;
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
        Err(PathError::Invalid)
    }
}

/// Parses a whole path string that a `<...>` reference was read from ([`path_prefix`]
/// bounded its nesting); None if it is not a valid SdfPath.
pub fn parse_path(s: &str) -> Option<PathShape> {
    let mut cursor = PathCursor::new(s, usize::MAX);
    cursor.path().ok()?;
    (cursor.pos == s.len()).then_some(cursor.shape)
}

/// The longest prefix of `s` that is a valid path (for `<...>` references), with brackets
/// nested at most `max_depth` deep.
pub fn path_prefix(s: &str, max_depth: usize) -> Result<usize, PathError> {
    let mut cursor = PathCursor::new(s, max_depth);
    cursor.path()?;
    Ok(cursor.pos)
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

/// Anchors a relative path at an absolute prim path, as SdfPath::MakeAbsolutePath does
/// (but for the path's targets: see [`make_absolute_with_targets`]). Returns None when
/// `..` climbs above the root.
pub fn make_absolute(path: &str, anchor: &str) -> Option<String> {
    if path.starts_with('/') {
        return Some(path.to_string());
    }
    let mut prims = anchor_elements(anchor);
    let mut rest = path;
    while let Some(r) = rest.strip_prefix("..") {
        prims.pop()?;
        rest = r.strip_prefix('/').unwrap_or(r);
    }
    let mut out = String::new();
    let mut after_selection = false;
    for p in &prims {
        // A selection follows its prim, and a prim its selection, without a '/'.
        let selection = p.starts_with('{');
        if !(selection || after_selection) {
            out.push('/');
        }
        out.push_str(p);
        after_selection = selection;
    }
    if rest.starts_with('.') {
        // A property of the absolute root (`/.b`) is what SdfPath makes of `../.b` at `/A`.
        if out.is_empty() {
            out.push('/');
        }
        out.push_str(rest);
    } else if !rest.is_empty() {
        if !after_selection {
            out.push('/');
        }
        out.push_str(rest);
    }
    if out.is_empty() {
        out.push('/');
    }
    Some(out)
}

/// The elements of an absolute prim path, which `..` removes one by one: prim names and
/// `{set=variant}` selections (`/A{v=x}B`: `A`, `{v=x}`, `B`).
fn anchor_elements(anchor: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while let Some(&byte) = anchor.as_bytes().get(i) {
        match byte {
            b'/' | b'{' if i > start => out.push(&anchor[start..i]),
            _ => {}
        }
        match byte {
            b'/' => start = i + 1,
            b'{' => {
                let end = anchor[i..].find('}').map_or(anchor.len(), |e| i + e + 1);
                out.push(&anchor[i..end]);
                start = end;
                i = end;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    if start < anchor.len() {
        out.push(&anchor[start..]);
    }
    out
}

/// SdfPath::MakeAbsolutePath whole: [`make_absolute`], then the path's target (its last
/// `[path]`, which is what SdfPath::GetTargetPath gives) is anchored at the path's prim,
/// that target's target at its prim, and so on inwards; the other brackets stay as they
/// are. None when one of them climbs above the root.
pub fn make_absolute_with_targets(path: &str, anchor: &str) -> Option<String> {
    let outer = make_absolute(path, anchor)?;
    if !outer.contains('[') {
        return Some(outer);
    }
    // The '[' of each ']', in the order of the ']'s.
    let bytes = outer.as_bytes();
    let mut open = Vec::new();
    let mut pairs = Vec::new();
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            b'[' => open.push(i),
            b']' => pairs.push((i, open.pop()?)),
            _ => {}
        }
    }
    let mut out = String::with_capacity(outer.len());
    let mut copied = 0;
    let mut prim = outer[..prim_part_len(&outer)].to_string();
    let (mut lo, mut hi) = (0, outer.len());
    // A region's last ']' closes its last top-level bracket: every inner ']' is followed
    // by its enclosing one. Each search passes only the tail after that ']'.
    while let Some(close) = outer[lo..hi].rfind(']').map(|i| lo + i) {
        let at = pairs.binary_search_by_key(&close, |&(c, _)| c).ok()?;
        let start = pairs[at].1 + 1;
        let target = &outer[start..close];
        let prim_len = prim_part_len(target);
        let target_prim = make_absolute(&target[..prim_len], &prim)?;
        out.push_str(&outer[copied..start]);
        out.push_str(&target_prim);
        copied = start + prim_len;
        prim = target_prim;
        (lo, hi) = (start, close);
    }
    out.push_str(&outer[copied..]);
    Some(out)
}

/// The length of a path's prim part: its leading `..`s, prim names and variant selections,
/// up to the '.' of its property (variant names may hold a '.', inside their braces).
fn prim_part_len(path: &str) -> usize {
    let mut braces = 0;
    let mut at = 0;
    while path[at..].starts_with("..") {
        at += 2;
        if path[at..].starts_with('/') {
            at += 1;
        }
    }
    for (i, &b) in path.as_bytes()[at..].iter().enumerate() {
        match b {
            b'{' => braces += 1,
            b'}' => braces -= 1,
            b'.' if braces == 0 => return at + i,
            _ => {}
        }
    }
    path.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every text the plain-path scan takes is, to the path grammar, a valid absolute prim
    /// path without variant selections that ends where the scan does (inside `<...>` and
    /// as a whole); and the texts it leaves to the grammar include each way a path can go
    /// on or be invalid.
    #[test]
    fn plain_prim_paths_are_what_the_grammar_reads() {
        let mut texts: Vec<String> = [
            "/",
            "//",
            "/A",
            "/A/",
            "/A//B",
            "/_",
            "/_1",
            "/A1/B_2/c3",
            "/1A",
            "/A/1",
            "/A.b",
            "/A/B.c",
            "/A{v=x}",
            "/A{v=x}B",
            "/A[/B]",
            "/A/B[",
            "/A::B",
            "/A:B",
            "/A/..",
            "/A/./B",
            "/../A",
            "A",
            "A/B",
            "",
            "/é",
            "/Aé",
            "/A/Bé",
            "/A /B",
            "/A\t",
            "/A\n",
            "/def",
            "/over/class/rel",
            "/A-B",
            "/A$",
            "/World/Lights/Zone_003/Rig_02/Light_000083",
        ]
        .iter()
        .map(|t| t.to_string())
        .collect();
        texts.push(format!("/{}", vec!["N"; 500].join("/")));
        let mut scanned = 0;
        for text in &texts {
            let whole = plain_prim_path_len(text.as_bytes()) == Some(text.len());
            if whole {
                scanned += 1;
                let shape = parse_path(text).unwrap_or_else(|| panic!("{text}"));
                assert!(shape.absolute && shape.is_prim() && !shape.prim_variant_selection);
                assert_eq!(
                    make_absolute(text, "/Anchor").as_deref(),
                    Some(&text[..]),
                    "{text}"
                );
            }
            // The reader's flag for a path it read says the same.
            let written = format!("<{text}>");
            let mut cursor = super::super::lex::Cursor::new(&written);
            if let Ok((path, plain)) = cursor.path_ref_text() {
                assert_eq!((path, plain), (&text[..], whole), "{text}");
            }
            let reference = format!("{text}>");
            if let Some(n) = plain_prim_path_len(reference.as_bytes())
                && reference.as_bytes()[n] == b'>'
            {
                assert_eq!(path_prefix(&reference, 0), Ok(n), "{text}");
                assert!(whole, "{text}");
            }
        }
        assert_eq!(scanned, 8);
    }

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
            // usd-core's grammar wants a property name after a '.', even a lone one.
            ".",
            "/A.r[.]",
        ] {
            assert!(parse_path(bad).is_none(), "{bad} should not parse");
        }
    }

    #[test]
    fn shapes() {
        let prop = parse_path("/A.b").unwrap();
        assert!(prop.is_property() && prop.absolute && !prop.is_prim());
        assert!(parse_path("/A/B").unwrap().is_prim());
        assert!(parse_path("../..").unwrap().is_prim());
        assert_eq!(parse_path("/").unwrap().kind, PathKind::Root);
        let kinds = [
            ("/A{v=x}", PathKind::VariantSelection),
            ("/A{v=x}B", PathKind::Prim),
            ("/A.r[/B]", PathKind::Target),
            ("/A.r[/B].c", PathKind::RelationalAttribute),
            ("/A.r[/B].c[/D]", PathKind::Target),
            ("/A.r[/B].c.mapper[/D]", PathKind::Mapper),
            ("/A.r[/B].c.expression", PathKind::Expression),
            ("/A.a.mapper[/B.c]", PathKind::Mapper),
            ("/A.a.mapper[/B.c].d", PathKind::MapperArg),
            ("/A.a.expression", PathKind::Expression),
            // A bracketed path's kind is its own: this is a relational attribute.
            ("/A.r[/B.r[/C]].d", PathKind::RelationalAttribute),
            ("/A.r[/].d", PathKind::RelationalAttribute),
        ];
        for (path, kind) in kinds {
            assert_eq!(parse_path(path).map(|s| s.kind), Some(kind), "{path}");
        }
        // Only the selections among the prims count, not those inside a target.
        assert!(parse_path("/A{v=x}B").unwrap().prim_variant_selection);
        assert!(parse_path("/A{v=x}B.c").unwrap().prim_variant_selection);
        assert!(
            !parse_path("/A.r[/B{v=x}C].d")
                .unwrap()
                .prim_variant_selection
        );
    }

    #[test]
    fn nesting_past_the_bound_is_too_deep() {
        let nested = |n: usize| format!("{}/E{}", "/B.r[".repeat(n), "]".repeat(n));
        assert_eq!(path_prefix(&nested(3), 3), Ok(nested(3).len()));
        // The offset is the bracket one level too deep.
        assert_eq!(path_prefix(&nested(4), 3), Err(PathError::TooDeep(19)));
        assert_eq!(path_prefix("/B.r[/E", 3), Err(PathError::Invalid));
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
        // `..` leaves a variant selection, then its prim (SdfPath's parent paths).
        assert_eq!(make_absolute("..", "/A{v=x}B").unwrap(), "/A{v=x}");
        assert_eq!(make_absolute("../C", "/A{v=x}B").unwrap(), "/A{v=x}C");
        assert_eq!(make_absolute("../..", "/A{v=x}B").unwrap(), "/A");
    }

    #[test]
    fn anchoring_targets() {
        // usd-core 26.11's Sdf.Path(path).MakeAbsolutePath('/A/C') for each.
        for (path, absolute) in [
            ("/B.r[D].y", "/B.r[/B/D].y"),
            ("/B.r[../D].y", "/B.r[/D].y"),
            ("B.r[D].y", "/A/C/B.r[/A/C/B/D].y"),
            ("/B/C.r[D].y", "/B/C.r[/B/C/D].y"),
            ("/B.r[D.r[E]].y", "/B.r[/B/D.r[/B/D/E]].y"),
            ("/B.r[/X.r[E]].y", "/B.r[/X.r[/X/E]].y"),
            ("/B.r[.y].z", "/B.r[/B.y].z"),
            ("../.r[D].y", "/A.r[/A/D].y"),
            ("/B.x.mapper[D.y].a", "/B.x.mapper[/B/D.y].a"),
            // Only the last bracket (GetTargetPath's) is anchored.
            ("/B.r[D].y[E]", "/B.r[D].y[/B/E]"),
            ("/B.r[D].y.mapper[E]", "/B.r[D].y.mapper[/B/E]"),
            ("/B{v=a}C.r[D].y", "/B{v=a}C.r[/B{v=a}C/D].y"),
            ("/B.r[/D{v=a}E.r[..].z].y", "/B.r[/D{v=a}E.r[/D{v=a}].z].y"),
            ("/B.r[/D].y", "/B.r[/D].y"),
            ("/B.r[..].y", "/B.r[/].y"),
        ] {
            assert_eq!(
                make_absolute_with_targets(path, "/A/C").as_deref(),
                Some(absolute),
                "{path}"
            );
        }
        assert_eq!(make_absolute_with_targets("/B.r[../..].y", "/A/C"), None);
        assert_eq!(
            make_absolute_with_targets("../.r[../../..].y", "/A/C"),
            None
        );
    }
}
