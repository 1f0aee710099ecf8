//! Lexical layer of the USDA reader: padding, comments, keywords, numbers, strings, asset
//! references and identifiers, as usd-core's text grammar defines them. The cursor walks
//! the layer text; the recognisers are hand-written loops over it.

use unicode_ident::is_xid_continue;

use super::names::NameTable;
use super::path::identifier_len;

/// The first error of a layer (usd-core stops at its first error too).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    pub offset: usize,
    pub message: String,
}

pub type PResult<T> = Result<T, ParseError>;

/// Words the grammar reserves: never an identifier, always allowed as a name part.
/// A `match` compiles to a switch on the length and a few compares, where a table scan
/// compared every identifier against all 56 words.
pub fn is_keyword(word: &str) -> bool {
    matches!(
        word,
        "add"
            | "def"
            | "doc"
            | "pre"
            | "rel"
            | "None"
            | "held"
            | "kind"
            | "loop"
            | "none"
            | "over"
            | "post"
            | "class"
            | "curve"
            | "reset"
            | "scale"
            | "append"
            | "bezier"
            | "config"
            | "custom"
            | "delete"
            | "linear"
            | "offset"
            | "repeat"
            | "sloped"
            | "spline"
            | "connect"
            | "default"
            | "hermite"
            | "payload"
            | "prepend"
            | "reorder"
            | "uniform"
            | "varying"
            | "inherits"
            | "variants"
            | "oscillate"
            | "relocates"
            | "rootPrims"
            | "subLayers"
            | "customData"
            | "dictionary"
            | "permission"
            | "properties"
            | "references"
            | "variantSet"
            | "displayUnit"
            | "specializes"
            | "timeSamples"
            | "variantSets"
            | "nameChildren"
            | "AnimationBlock"
            | "symmetryFunction"
            | "symmetryArguments"
            | "prefixSubstitutions"
            | "suffixSubstitutions"
    )
}

/// A number literal, classified the way usd-core's lexer stores it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NumberLiteral {
    /// A non-negative integer that fits u64.
    Unsigned(u64),
    /// A negative integer that fits i64.
    Signed(i64),
    /// Anything else (fractions, exponents, inf, nan, -0, integers too large).
    Real(f64),
}

/// Result of scanning a number at the cursor.
pub enum NumberScan<'a> {
    None,
    Ok(&'a str),
    /// The grammar committed (`1e` with no digits, `.` with no digit): a hard error.
    Error(&'static str),
}

/// Number = '-'? (Digits ('.' Digits?)? | '.' Digits) Exponent? | '-'? 'inf' | 'nan',
/// where Exponent = [eE] [+-]? Digits. A byte loop rather than combinators: every element
/// of a deferred million-number array goes through here.
pub fn scan_number(i: &str) -> NumberScan<'_> {
    let bytes = i.as_bytes();
    let sign = usize::from(bytes.first() == Some(&b'-'));
    // Only a literal starting with 'n' or 'i' can be nan or inf: test one byte, not
    // two keywords, before every number.
    match bytes.get(sign) {
        Some(b'n') if sign == 0 && keyword_at(i, "nan") => return NumberScan::Ok(&i[..3]),
        Some(b'i') if keyword_at(&i[sign..], "inf") => return NumberScan::Ok(&i[..sign + 3]),
        _ => {}
    }
    let digits_at = |from: usize| {
        bytes.get(from..).map_or(0, |rest| {
            rest.iter().take_while(|b| b.is_ascii_digit()).count()
        })
    };
    let integer_digits = digits_at(sign);
    let mut end = sign + integer_digits;
    if integer_digits == 0 {
        if bytes.get(end) != Some(&b'.') {
            return NumberScan::None;
        }
        // A leading dot commits to a fraction.
        let fraction_digits = digits_at(end + 1);
        if fraction_digits == 0 {
            return NumberScan::Error("expected a digit after '.'");
        }
        end += 1 + fraction_digits;
    } else if bytes.get(end) == Some(&b'.') {
        end += 1 + digits_at(end + 1);
    }
    if matches!(bytes.get(end), Some(b'e' | b'E')) {
        let mut exponent = end + 1;
        if matches!(bytes.get(exponent), Some(b'+' | b'-')) {
            exponent += 1;
        }
        let exponent_digits = digits_at(exponent);
        if exponent_digits == 0 {
            return NumberScan::Error("expected digits in the exponent");
        }
        end = exponent + exponent_digits;
    }
    NumberScan::Ok(&i[..end])
}

/// Converts a recognised number literal as usd-core's lexer does.
pub fn number_value(text: &str) -> NumberLiteral {
    let is_integer = !text.contains(['.', 'e', 'E', 'i', 'n']);
    if is_integer {
        if let Some(magnitude) = text.strip_prefix('-') {
            if magnitude.bytes().all(|b| b == b'0') {
                return NumberLiteral::Real(-0.0);
            }
            if let Ok(v) = text.parse::<i64>() {
                return NumberLiteral::Signed(v);
            }
        } else if let Ok(v) = text.parse::<u64>() {
            return NumberLiteral::Unsigned(v);
        }
    }
    NumberLiteral::Real(match text {
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        "nan" => f64::NAN,
        _ => text.parse::<f64>().unwrap_or(f64::NAN),
    })
}

/// `i` starts with `prefix`, compared byte by byte: the prefixes are constants, so this
/// inlines to a few compares that usually fail on the first byte, where `str::starts_with`
/// calls memcmp (5-8% of reading a light-heavy layer).
#[inline(always)]
pub fn starts_with(i: &str, prefix: &str) -> bool {
    let bytes = i.as_bytes();
    bytes.len() >= prefix.len() && bytes.iter().zip(prefix.as_bytes()).all(|(a, b)| a == b)
}

/// `word` at the start of `i`, not followed by an identifier character.
#[inline]
pub fn keyword_at(i: &str, word: &str) -> bool {
    if !starts_with(i, word) {
        return false;
    }
    let rest = &i[word.len()..];
    match rest.as_bytes().first() {
        None => true,
        // The ASCII identifier characters, without a Unicode table lookup.
        Some(&byte) if byte.is_ascii() => !(byte.is_ascii_alphanumeric() || byte == b'_'),
        Some(_) => !rest.starts_with(|c: char| is_xid_continue(c)),
    }
}

/// What one nesting level is, for the stack usd-core spends on it.
#[derive(Clone, Copy)]
pub enum Nesting {
    Prim,
    /// A variant (in its variant set), whose contents are a prim's.
    Variant,
    Dictionary,
    List,
    Tuple,
}

impl Nesting {
    /// The bytes of usd-core 26.11's 8 MiB stack ([`USD_CORE_STACK`]) one level takes:
    /// 8 MiB over the deepest chain of one kind it read with `Sdf.Layer.FindOrOpen`
    /// (58,000 prims, 26,125 variants, 34,875 dictionaries, 174,000 lists, 104,500
    /// tuples), rounded down so every depth it reads is read; it died within 0.5% deeper.
    /// Kinds add up: 18,062 levels of a prim in a variant killed it (8 MiB / (144 + 321)).
    pub const fn usd_core_bytes(self) -> usize {
        match self {
            Nesting::Prim => 144,
            Nesting::Variant => 321,
            Nesting::Dictionary => 240,
            Nesting::List => 48,
            Nesting::Tuple => 80,
        }
    }
}

/// The stack usd-core reads a layer on (the main thread's 8 MiB). usd-core has no limit
/// of its own: a layer nested past what this holds kills it (SIGSEGV), so such a layer
/// is an error here, at the level that would not fit.
pub const USD_CORE_STACK: usize = 8 << 20;

/// The nesting a read handles on whatever stack its caller has (2 MiB: cargo's test
/// threads; a prim level costs about 9 KiB of stack in a debug build). A layer nested
/// deeper is read again on a thread of its own with [`DEEP_READ_STACK_BYTES`] of stack.
pub const STACK_SAFE_DEPTH: usize = 128;

/// The stack of a read past [`STACK_SAFE_DEPTH`]: as deep as usd-core reads, of the kind
/// that costs this reader the most stack for it, in a debug build. Only the pages used
/// are touched.
pub const DEEP_READ_STACK_BYTES: usize = 1 << 30;

/// Nesting deeper than this inside a path (`</A.r[/B.r[/C]]>` target paths) is
/// rejected: paths are read on any thread, well after the layer's read.
pub const MAX_PATH_DEPTH: usize = 128;

/// The cursor over one layer's text, with the nesting depth of the construct it is in.
pub struct Cursor<'a> {
    pub src: &'a str,
    pub pos: usize,
    pub depth: usize,
    /// The levels this read allows: [`STACK_SAFE_DEPTH`], or any number (the deep read,
    /// which [`USD_CORE_STACK`] limits).
    pub depth_limit: usize,
    /// Whether the read stopped at `depth_limit`.
    pub depth_limit_hit: bool,
    /// The stack usd-core would spend on the open levels, up to [`USD_CORE_STACK`].
    pub usd_core_stack: usize,
    /// usd-core leaves its value reader in a broken state after the time samples of an
    /// unknown-type attribute that hold no value (none, or only None / paths): the next
    /// registered list-op field (apiSchemas, clipSets, inactiveIds) then fails the layer.
    /// Any atom read in between repairs it.
    pub untyped_samples_pending: bool,
    /// `framesPerSecond` / `timeCodesPerSecond` on a spec other than the layer fail a layer
    /// read with `ImportFromString`; `FindOrOpen` only logs the same failed verification.
    pub layer_hints_checked: bool,
    /// Names and tokens of this read, each distinct text allocated once.
    pub(crate) names: NameTable,
}

impl<'a> Cursor<'a> {
    pub fn new(src: &'a str) -> Self {
        Cursor {
            src,
            pos: 0,
            depth: 0,
            depth_limit: STACK_SAFE_DEPTH,
            depth_limit_hit: false,
            usd_core_stack: 0,
            untyped_samples_pending: false,
            layer_hints_checked: false,
            names: NameTable::default(),
        }
    }

    /// Enters one nesting level; errors past the read's `depth_limit`, or where usd-core
    /// would run out of stack. Every successful `enter` is paired with a `leave` of the
    /// same kind; an error ends the whole read, so it needs none.
    pub fn enter(&mut self, level: Nesting) -> PResult<()> {
        self.depth += 1;
        if self.depth > self.depth_limit {
            self.depth_limit_hit = true;
            let limit = self.depth_limit;
            return self.error(self.pos, format!("nesting deeper than {limit} levels"));
        }
        self.usd_core_stack += level.usd_core_bytes();
        if self.usd_core_stack > USD_CORE_STACK {
            let depth = self.depth;
            return self.error(
                self.pos,
                format!(
                    "nesting {depth} levels deep, past what usd-core can read (it would overflow its 8 MiB stack)"
                ),
            );
        }
        Ok(())
    }

    pub fn leave(&mut self, level: Nesting) {
        self.depth = self.depth.saturating_sub(1);
        self.usd_core_stack = self.usd_core_stack.saturating_sub(level.usd_core_bytes());
    }

    /// Whether one more level of `level` is allowed here.
    pub fn can_enter(&self, level: Nesting) -> bool {
        self.depth < self.depth_limit
            && self.usd_core_stack + level.usd_core_bytes() <= USD_CORE_STACK
    }

    #[inline]
    pub fn rest(&self) -> &'a str {
        &self.src[self.pos..]
    }

    pub fn at_end(&self) -> bool {
        self.pos >= self.src.len()
    }

    #[inline]
    pub fn peek(&self) -> Option<u8> {
        self.src.as_bytes().get(self.pos).copied()
    }

    #[inline]
    pub fn at(&self, s: &str) -> bool {
        starts_with(self.rest(), s)
    }

    #[inline]
    pub fn eat(&mut self, s: &str) -> bool {
        if self.at(s) {
            self.pos += s.len();
            true
        } else {
            false
        }
    }

    pub fn error<T>(&self, offset: usize, message: impl Into<String>) -> PResult<T> {
        Err(ParseError {
            offset,
            message: message.into(),
        })
    }

    pub fn expected<T>(&self, what: &str) -> PResult<T> {
        self.error(self.pos, format!("expected {what}"))
    }

    #[inline]
    pub fn keyword(&mut self, word: &str) -> bool {
        if keyword_at(self.rest(), word) {
            self.pos += word.len();
            true
        } else {
            false
        }
    }

    #[inline]
    pub fn at_keyword(&self, word: &str) -> bool {
        keyword_at(self.rest(), word)
    }

    fn block_comment(&mut self) -> PResult<bool> {
        if !self.at("/*") {
            return Ok(false);
        }
        match self.rest()[2..].find("*/") {
            Some(end) => {
                self.pos += end + 4;
                Ok(true)
            }
            None => self.expected("'*/' closing the comment"),
        }
    }

    /// `#` or `//` up to the end of the line. Only `\n` and `\r\n` end it (a lone `\r` is
    /// part of the comment, as in usd-core's grammar, where comments run to `eolf`).
    fn line_comment(&mut self) -> bool {
        if self.at("#") || self.at("//") {
            self.pos += line_len(self.rest());
            true
        } else {
            false
        }
    }

    /// InlinePadding*: spaces, tabs and /* */ comments.
    pub fn inline_pad(&mut self) -> PResult<()> {
        loop {
            match self.peek() {
                Some(b' ' | b'\t') => self.pos += 1,
                Some(b'/') if self.block_comment()? => {}
                _ => return Ok(()),
            }
        }
    }

    /// SinglelinePadding*: spaces, tabs and any comment.
    pub fn singleline_pad(&mut self) -> PResult<()> {
        loop {
            match self.peek() {
                Some(b' ' | b'\t') => self.pos += 1,
                Some(b'/') if self.block_comment()? => {}
                Some(b'#' | b'/') if self.line_comment() => {}
                _ => return Ok(()),
            }
        }
    }

    /// MultilinePadding*: spaces, tabs, line ends and comments.
    pub fn multiline_pad(&mut self) -> PResult<()> {
        loop {
            match self.peek() {
                Some(b' ' | b'\t' | b'\r' | b'\n') => self.pos += 1,
                Some(b'/') if self.block_comment()? => {}
                Some(b'#' | b'/') if self.line_comment() => {}
                _ => return Ok(()),
            }
        }
    }

    /// TokenSeparator: /* */ comments, then at least one space or tab, then inline padding.
    pub fn token_sep(&mut self) -> PResult<bool> {
        let start = self.pos;
        while self.block_comment()? {}
        if matches!(self.peek(), Some(b' ' | b'\t')) {
            self.inline_pad()?;
            Ok(true)
        } else {
            self.pos = start;
            Ok(false)
        }
    }

    /// Assignment: '=' with inline padding around it.
    pub fn assignment(&mut self) -> PResult<bool> {
        let start = self.pos;
        self.inline_pad()?;
        if self.eat("=") {
            self.inline_pad()?;
            Ok(true)
        } else {
            self.pos = start;
            Ok(false)
        }
    }

    pub fn must_assign(&mut self) -> PResult<()> {
        if self.assignment()? {
            Ok(())
        } else {
            self.expected("'='")
        }
    }

    pub fn statement_separator(&mut self) -> bool {
        matches!(self.peek(), Some(b'\n' | b'\r' | b';')) && {
            self.pos += 1;
            true
        }
    }

    pub fn eol(&mut self) -> bool {
        matches!(self.peek(), Some(b'\n' | b'\r')) && {
            self.pos += 1;
            true
        }
    }

    /// An identifier (keywords included): its text.
    pub fn base_identifier(&mut self) -> Option<&'a str> {
        let n = identifier_len(self.rest());
        if n == 0 {
            return None;
        }
        let s = &self.rest()[..n];
        self.pos += n;
        Some(s)
    }

    fn keywordless_identifier(&mut self) -> Option<&'a str> {
        let start = self.pos;
        let word = self.base_identifier()?;
        if is_keyword(word) {
            self.pos = start;
            None
        } else {
            Some(word)
        }
    }

    /// Identifier = KeywordlessIdentifier ('::' KeywordlessIdentifier)*.
    pub fn identifier(&mut self) -> Option<&'a str> {
        let start = self.pos;
        self.keywordless_identifier()?;
        loop {
            let save = self.pos;
            if self.eat("::") && self.keywordless_identifier().is_some() {
                continue;
            }
            self.pos = save;
            return Some(&self.src[start..self.pos]);
        }
    }

    /// NamespacedName = BaseIdentifier (':' BaseIdentifier)* | a keyword.
    pub fn namespaced_name(&mut self) -> Option<&'a str> {
        let start = self.pos;
        self.base_identifier()?;
        loop {
            let save = self.pos;
            if self.eat(":") && self.base_identifier().is_some() {
                continue;
            }
            self.pos = save;
            return Some(&self.src[start..self.pos]);
        }
    }

    /// A quoted string (single, double, or triple-quoted): its unescaped value.
    pub fn string(&mut self) -> PResult<Option<String>> {
        let start = self.pos;
        let rest = self.rest();
        let (quote, triple) = if rest.starts_with("\"\"\"") {
            ("\"\"\"", true)
        } else if rest.starts_with("'''") {
            ("'''", true)
        } else if rest.starts_with('"') {
            ("\"", false)
        } else if rest.starts_with('\'') {
            ("'", false)
        } else {
            return Ok(None);
        };
        let body_start = self.pos + quote.len();
        let bytes = self.src.as_bytes();
        let mut i = body_start;
        loop {
            if i >= bytes.len() {
                return self.error(start, "unterminated string");
            }
            if bytes[i..].starts_with(quote.as_bytes()) {
                break;
            }
            match bytes[i] {
                // Only `\\` and `\<quote>` are escapes to the grammar; a backslash before a
                // line end does not continue a single-line string.
                b'\\'
                    if i + 1 < bytes.len()
                        && (triple || !matches!(bytes[i + 1], b'\n' | b'\r')) =>
                {
                    i += 2
                }
                b'\n' | b'\r' if !triple => {
                    return self
                        .error(start, "unterminated string (a line end in a quoted string)");
                }
                _ => i += 1,
            }
        }
        // `i` may land inside a multi-byte char only after a backslash escape of one.
        let body_end = i;
        self.pos = body_end + quote.len();
        let raw = self.src.get(body_start..body_end).unwrap_or_default();
        Ok(Some(unescape(raw)))
    }

    /// An asset reference `@path@` or `@@@path@@@`: its path.
    pub fn asset_ref(&mut self) -> PResult<Option<String>> {
        let start = self.pos;
        if self.eat("@@@") {
            let body_start = self.pos;
            let rest = self.rest();
            let mut i = 0;
            let bytes = rest.as_bytes();
            loop {
                if i >= bytes.len() || bytes[i] == b'\n' || bytes[i] == b'\r' {
                    return self.error(start, "unterminated asset path");
                }
                if bytes[i..].starts_with(b"\\@@@") {
                    i += 4;
                    continue;
                }
                if bytes[i..].starts_with(b"@@@") {
                    // 3 to 5 '@' close it: the last three are the delimiter.
                    let mut n = 3;
                    while n < 5 && bytes.get(i + n) == Some(&b'@') {
                        n += 1;
                    }
                    let body = rest[..i + n - 3].replace("\\@@@", "@@@");
                    check_asset_path(&body, false).or_else(|m| self.error(start, m))?;
                    self.pos = body_start + i + n;
                    return Ok(Some(body));
                }
                i += 1;
            }
        }
        if self.eat("@") {
            let rest = self.rest();
            match rest.find(['@', '\n', '\r']) {
                Some(end) if rest.as_bytes()[end] == b'@' => {
                    let body = rest[..end].to_string();
                    check_asset_path(&body, false).or_else(|m| self.error(start, m))?;
                    self.pos += end + 1;
                    return Ok(Some(body));
                }
                _ => return self.error(start, "unterminated asset path"),
            }
        }
        Ok(None)
    }
}

/// SdfAssetPath's check: no control characters (C0, DEL, C1). The path is a C string to
/// usd-core, so a NUL ends it and nothing after it is checked. `from_escapes` marks text
/// that went through string unescaping, where U+FFFD stands for an escaped byte >= 0x80
/// that is not UTF-8 on its own (usd-core rejects those too).
pub fn check_asset_path(path: &str, from_escapes: bool) -> Result<(), String> {
    for (i, c) in path.chars().enumerate() {
        match c {
            '\0' => return Ok(()),
            '\u{1}'..='\u{1f}' | '\u{7f}'..='\u{9f}' => {
                return Err(format!(
                    "invalid asset path: character {} is control character 0x{:x}",
                    i + 1,
                    c as u32
                ));
            }
            '\u{fffd}' if from_escapes => {
                return Err(format!(
                    "invalid asset path: character {} is an escaped byte that is not UTF-8",
                    i + 1
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The length of the line at the start of `text`, without its `\n` or `\r\n` ending.
pub fn line_len(text: &str) -> usize {
    match text.find('\n') {
        Some(end) if text[..end].ends_with('\r') => end - 1,
        Some(end) => end,
        None => text.len(),
    }
}

/// The character for a `\x..` or octal escape: usd-core stores the byte itself (octal
/// values wrap to a byte), so a byte >= 0x80 alone is not UTF-8: U+FFFD stands for it.
fn escaped_byte(value: u32) -> char {
    match u8::try_from(value & 0xff) {
        Ok(byte) if byte < 0x80 => char::from(byte),
        _ => '\u{fffd}',
    }
}

/// Evaluates the escapes of a quoted string as TfEscapeString does.
fn unescape(raw: &str) -> String {
    if !raw.contains('\\') {
        return raw.to_string();
    }
    let mut out = String::with_capacity(raw.len());
    let mut chars = raw.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        let Some(e) = chars.next() else {
            break;
        };
        match e {
            'n' => out.push('\n'),
            't' => out.push('\t'),
            'r' => out.push('\r'),
            'a' => out.push('\x07'),
            'b' => out.push('\x08'),
            'f' => out.push('\x0c'),
            'v' => out.push('\x0b'),
            'x' => {
                let mut value = 0u32;
                for _ in 0..2 {
                    match chars.peek().and_then(|c| c.to_digit(16)) {
                        Some(d) => {
                            value = value * 16 + d;
                            chars.next();
                        }
                        None => break,
                    }
                }
                out.push(escaped_byte(value));
            }
            '0'..='7' => {
                let mut value = e.to_digit(8).unwrap_or(0);
                for _ in 0..2 {
                    match chars.peek().and_then(|c| c.to_digit(8)) {
                        Some(d) => {
                            value = value * 8 + d;
                            chars.next();
                        }
                        None => break,
                    }
                }
                out.push(escaped_byte(value));
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scanned(s: &str) -> Option<&str> {
        match scan_number(s) {
            NumberScan::Ok(t) => Some(t),
            _ => None,
        }
    }

    #[test]
    fn numbers() {
        assert_eq!(scanned("1.5e3,"), Some("1.5e3"));
        assert_eq!(scanned("-inf)"), Some("-inf"));
        assert_eq!(scanned("nan"), Some("nan"));
        assert_eq!(scanned("-nan"), None);
        assert_eq!(scanned("infinite"), None);
        assert_eq!(scanned("1."), Some("1."));
        assert!(matches!(scan_number("1e"), NumberScan::Error(_)));
        assert_eq!(number_value("-0"), NumberLiteral::Real(-0.0));
        assert_eq!(number_value("-5"), NumberLiteral::Signed(-5));
        assert_eq!(
            number_value("18446744073709551616"),
            NumberLiteral::Real(1.8446744073709552e19)
        );
    }

    #[test]
    fn keyword_boundaries() {
        assert!(keyword_at("def \"A\"", "def"));
        assert!(keyword_at("def", "def"));
        assert!(keyword_at("def(", "def"));
        assert!(!keyword_at("define", "def"));
        assert!(!keyword_at("def_", "def"));
        assert!(!keyword_at("def9", "def"));
        assert!(!keyword_at("defé", "def"));
        assert!(keyword_at("def\u{2014}", "def"));
        assert!(!keyword_at("de", "def"));
    }

    #[test]
    fn keywords() {
        for word in [
            "add",
            "None",
            "none",
            "rel",
            "variantSets",
            "AnimationBlock",
            "config",
        ] {
            assert!(is_keyword(word), "{word}");
        }
        for word in [
            "",
            "ad",
            "adds",
            "NONE",
            "Rel",
            "variantSetsX",
            "inputs",
            "float",
        ] {
            assert!(!is_keyword(word), "{word}");
        }
    }

    #[test]
    fn strings_and_assets() {
        let mut c = Cursor::new(r#""a\"b" rest"#);
        assert_eq!(c.string().unwrap().unwrap(), "a\"b");
        let mut c = Cursor::new("@@@a@b@@@@");
        assert_eq!(c.asset_ref().unwrap().unwrap(), "a@b@");
        let mut c = Cursor::new("\"open\nline\"");
        assert!(c.string().is_err());
    }
}
