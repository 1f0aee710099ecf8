//! Lexical layer of the USDA reader: padding, comments, keywords, numbers, strings, asset
//! references and identifiers, as usd-core's text grammar defines them. The cursor walks
//! the layer text; the recognisers are hand-written loops over it.

use std::borrow::Cow;

use unicode_ident::is_xid_continue;

use super::names::{NameTable, same_short_text};
use super::numeric_array::{WORD, digit_run, word_at, word_byte};
use super::path::{ascii_identifier_end, identifier_len, is_ascii_identifier_start};

/// The first error of a layer (usd-core stops at its first error too).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    pub offset: usize,
    pub message: String,
}

pub type PResult<T> = Result<T, ParseError>;

/// Declares the grammar's reserved words once: their list (for [`KEYWORD_LENGTHS`]) and
/// `is_listed_keyword`, a `match` on them, which compiles to a switch on the length and a
/// few compares where a scan of the list would compare a word against all of them.
macro_rules! keywords {
    ($($word:literal,)*) => {
        const KEYWORDS: [&str; [$($word),*].len()] = [$($word),*];

        fn is_listed_keyword(word: &str) -> bool {
            matches!(word, $($word)|*)
        }
    };
}

// Words the grammar reserves: never an identifier, always allowed as a name part.
keywords! {
    "add",
    "def",
    "doc",
    "pre",
    "rel",
    "None",
    "held",
    "kind",
    "loop",
    "none",
    "over",
    "post",
    "class",
    "curve",
    "reset",
    "scale",
    "append",
    "bezier",
    "config",
    "custom",
    "delete",
    "linear",
    "offset",
    "repeat",
    "sloped",
    "spline",
    "connect",
    "default",
    "hermite",
    "payload",
    "prepend",
    "reorder",
    "uniform",
    "varying",
    "inherits",
    "variants",
    "oscillate",
    "relocates",
    "rootPrims",
    "subLayers",
    "customData",
    "dictionary",
    "permission",
    "properties",
    "references",
    "variantSet",
    "displayUnit",
    "specializes",
    "timeSamples",
    "variantSets",
    "nameChildren",
    "AnimationBlock",
    "symmetryFunction",
    "symmetryArguments",
    "prefixSubstitutions",
    "suffixSubstitutions",
}

/// For each first byte, a bit per length of the keywords that start with it: most
/// identifiers (type names nearly all) are told apart from every keyword by one load.
static KEYWORD_LENGTHS: [u32; 128] = {
    let mut lengths = [0u32; 128];
    let mut i = 0;
    while i < KEYWORDS.len() {
        let word = KEYWORDS[i].as_bytes();
        lengths[word[0] as usize] |= 1 << word.len();
        i += 1;
    }
    lengths
};

/// Words the grammar reserves: never an identifier, always allowed as a name part.
pub fn is_keyword(word: &str) -> bool {
    let Some(&first) = word.as_bytes().first() else {
        return false;
    };
    let lengths = KEYWORD_LENGTHS
        .get(usize::from(first))
        .copied()
        .unwrap_or(0);
    word.len() < 32 && lengths & (1 << word.len()) != 0 && is_listed_keyword(word)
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
#[inline]
pub fn number_value(text: &str) -> NumberLiteral {
    match short_number(text.as_bytes()) {
        Some((number, len)) if len == text.len() => number,
        _ => general_number_value(text),
    }
}

/// The number literal at the start of `i`, converted, and its length: what [`scan_number`]
/// then [`number_value`] give, in one pass for the literals [`short_number`] takes. None
/// where the scan finds no literal or an error (the caller's general path reports it).
#[inline]
pub fn number_at(i: &str) -> Option<(NumberLiteral, usize)> {
    short_number(i.as_bytes()).or_else(|| match scan_number(i) {
        NumberScan::Ok(text) => Some((number_value(text), text.len())),
        _ => None,
    })
}

/// Powers of ten that f64 holds exactly.
const EXACT_POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The literal [`scan_number`] finds at the start of `bytes`, converted as
/// [`number_value`] converts it, with its length, in one pass over the bytes, for the
/// literals usda text nearly always holds: integers of up to 19 digits, and reals whose
/// digits make an integer below 2^53 scaled by at most 10^22 (exponents of up to four
/// digits). Such a real is that integer times or divided by an exact power of ten: one
/// IEEE operation, so correctly rounded, the same f64 as `str::parse` (Clinger's fast
/// path). None for anything else (inf, nan, long or huge literals, no literal, a
/// malformed one): the scan and [`general_number_value`] take those.
#[inline]
pub(super) fn short_number(bytes: &[u8]) -> Option<(NumberLiteral, usize)> {
    match short_number_by_words(bytes) {
        Some(read) => read,
        None => short_number_bytewise(bytes),
    }
}

/// [`short_number`] of the commonest literals, `-`? Digits (`.` Digits?)? with up to
/// seven digits in each part and no exponent, read a word a part: the digits of a part
/// are found and valued in a few word operations, not a dozen instructions a digit. None
/// (not decided) for anything else, and within a word of the text's end, which
/// [`short_number_bytewise`] reads.
#[inline(always)]
fn short_number_by_words(bytes: &[u8]) -> Option<Option<(NumberLiteral, usize)>> {
    let word = word_at(bytes, 0)?;
    let negative = word_byte(word, 0) == b'-';
    let sign = usize::from(negative);
    let word = word >> (8 * sign);
    let whole = digit_run(word);
    // The byte after the digits must be in the word, and not a sign's shifted-in zero.
    if whole == 0 || whole + sign >= WORD {
        return None;
    }
    let mut mantissa = digits_value(word, whole);
    let mut end = sign + whole;
    let mut after = word_byte(word, whole);
    let mut fraction_digits = 0;
    let fraction = after == b'.';
    if fraction {
        let word = word_at(bytes, end + 1)?;
        fraction_digits = digit_run(word);
        if fraction_digits == WORD {
            return None;
        }
        if fraction_digits > 0 {
            mantissa =
                mantissa * POWERS_OF_TEN[fraction_digits] + digits_value(word, fraction_digits);
        }
        end += 1 + fraction_digits;
        after = word_byte(word, fraction_digits);
    }
    if matches!(after, b'e' | b'E') {
        return None;
    }
    if !fraction {
        return Some(Some((
            match (negative, mantissa) {
                (false, _) => NumberLiteral::Unsigned(mantissa),
                (true, 0) => NumberLiteral::Real(-0.0),
                // Seven digits: far inside an i64.
                (true, _) => NumberLiteral::Signed(-(mantissa as i64)),
            },
            end,
        )));
    }
    // At most 14 digits: below 2^53, so exact, and scaled by one exact power of ten.
    let magnitude = mantissa as f64 / EXACT_POWERS_OF_TEN[fraction_digits];
    let real = if negative { -magnitude } else { magnitude };
    Some(Some((NumberLiteral::Real(real), end)))
}

/// Powers of ten as integers, for joining a literal's parts.
const POWERS_OF_TEN: [u64; 8] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000];

/// The value of the `n` (1..=8) ASCII digits in `word`'s lowest bytes, the first digit
/// lowest (as loaded from the text): the digits moved to the top, where the bytes below
/// them are leading zeros, then summed pairwise in three multiplies (the SWAR scheme of
/// simdjson's eight-digit parse).
#[inline(always)]
fn digits_value(word: u64, n: usize) -> u64 {
    const ONES: u64 = u64::from_le_bytes([1; WORD]);
    let digits = (word ^ (ONES * u64::from(b'0'))) << (8 * (WORD - n));
    // Each pair of bytes into its low byte as a two-digit value, then each pair of those.
    let pairs = digits.wrapping_mul(10).wrapping_add(digits >> 8);
    const LOW: u64 = 0x0000_00ff_0000_00ff;
    const HIGH_PAIR: u64 = 100 + (1_000_000 << 32);
    const LOW_PAIR: u64 = 1 + (10_000 << 32);
    (pairs & LOW)
        .wrapping_mul(HIGH_PAIR)
        .wrapping_add((pairs >> 16 & LOW).wrapping_mul(LOW_PAIR))
        >> 32
}

/// [`short_number`] a byte at a time: every literal it takes.
#[inline]
fn short_number_bytewise(bytes: &[u8]) -> Option<(NumberLiteral, usize)> {
    let negative = bytes.first() == Some(&b'-');
    let start = usize::from(negative);
    let mut mantissa = 0u64;
    let mut i = accumulate_digits(bytes, start, &mut mantissa);
    let integer_digits = i - start;
    let mut fraction_digits = 0;
    let fraction = bytes.get(i) == Some(&b'.');
    if fraction {
        let fraction_start = i + 1;
        i = accumulate_digits(bytes, fraction_start, &mut mantissa);
        fraction_digits = i - fraction_start;
    }
    // No digit: `.`, `-`, nan, inf or no number at all.
    if integer_digits + fraction_digits == 0 || integer_digits + fraction_digits > 19 {
        return None;
    }
    let exponent_follows = matches!(bytes.get(i), Some(b'e' | b'E'));
    if !fraction && !exponent_follows {
        // 19 digits always fit a u64; a negative one must fit an i64 (and -0 is a real).
        return Some((
            match (negative, mantissa) {
                (false, _) => NumberLiteral::Unsigned(mantissa),
                (true, 0) => NumberLiteral::Real(-0.0),
                (true, _) => NumberLiteral::Signed(0i64.checked_sub_unsigned(mantissa)?),
            },
            i,
        ));
    }
    let mut exponent = -(fraction_digits as i32);
    if exponent_follows {
        i += 1;
        let exponent_negative = match bytes.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let exponent_start = i;
        let mut written = 0i32;
        while let Some(&byte) = bytes.get(i)
            && byte.is_ascii_digit()
            && i - exponent_start < 4
        {
            written = written * 10 + i32::from(byte - b'0');
            i += 1;
        }
        // No digits (an error), or more than four.
        if i == exponent_start || bytes.get(i).is_some_and(u8::is_ascii_digit) {
            return None;
        }
        exponent += if exponent_negative { -written } else { written };
    }
    if mantissa > 1 << 53 {
        return None;
    }
    let power = *EXACT_POWERS_OF_TEN.get(exponent.unsigned_abs() as usize)?;
    let magnitude = if exponent < 0 {
        mantissa as f64 / power
    } else {
        mantissa as f64 * power
    };
    let real = if negative { -magnitude } else { magnitude };
    Some((NumberLiteral::Real(real), i))
}

/// [`number_value`] of any literal.
/// Past the ASCII digits of `digits` from `at`, each appended to `mantissa` (wrapping:
/// the caller rejects literals of more than 19 digits).
#[inline]
fn accumulate_digits(digits: &[u8], mut at: usize, mantissa: &mut u64) -> usize {
    while let Some(&byte) = digits.get(at)
        && byte.is_ascii_digit()
    {
        *mantissa = mantissa
            .wrapping_mul(10)
            .wrapping_add(u64::from(byte - b'0'));
        at += 1;
    }
    at
}

fn general_number_value(text: &str) -> NumberLiteral {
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
    /// A `[path]` bracket inside a path (`</A.r[/B.r[/C]]>`).
    PathBracket,
}

impl Nesting {
    /// The bytes of usd-core 26.11's 8 MiB stack ([`USD_CORE_STACK`]) one level takes:
    /// 8 MiB over the deepest chain of one kind it read with `Sdf.Layer.FindOrOpen`
    /// (58,000 prims, 26,125 variants, 34,875 dictionaries, 174,000 lists, 104,500
    /// tuples, 32,696 path brackets), rounded down so every depth it reads is read; it
    /// died within 0.5% deeper.
    /// Kinds add up: 18,062 levels of a prim in a variant killed it (8 MiB / (144 + 321)).
    pub const fn usd_core_bytes(self) -> usize {
        match self {
            Nesting::Prim => 144,
            Nesting::Variant => 321,
            Nesting::Dictionary => 240,
            Nesting::List => 48,
            Nesting::Tuple => 80,
            Nesting::PathBracket => 256,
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
            return self.too_deep(self.pos, 0);
        }
        self.usd_core_stack += level.usd_core_bytes();
        if self.usd_core_stack > USD_CORE_STACK {
            return self.too_deep(self.pos, 0);
        }
        Ok(())
    }

    /// How many more levels of `level` [`Cursor::enter`] would allow here.
    pub fn levels_that_fit(&self, level: Nesting) -> usize {
        let by_depth = self.depth_limit.saturating_sub(self.depth);
        let by_stack = USD_CORE_STACK.saturating_sub(self.usd_core_stack) / level.usd_core_bytes();
        by_depth.min(by_stack)
    }

    /// The error of a level, `more` levels below the current depth, that does not fit:
    /// past this read's `depth_limit` (so a deeper read is tried), or past usd-core's stack.
    #[cold]
    pub fn too_deep<T>(&mut self, offset: usize, more: usize) -> PResult<T> {
        let depth = self.depth + more;
        if depth > self.depth_limit {
            self.depth_limit_hit = true;
            let limit = self.depth_limit;
            return self.error(offset, format!("nesting deeper than {limit} levels"));
        }
        self.error(
            offset,
            format!(
                "nesting {depth} levels deep, past what usd-core can read (it would overflow its 8 MiB stack)"
            ),
        )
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

    /// Inline wherever it is used: `s` is a constant there, so this is a compare or two.
    #[inline(always)]
    pub fn at(&self, s: &str) -> bool {
        starts_with(self.rest(), s)
    }

    #[inline(always)]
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

    #[inline(always)]
    pub fn keyword(&mut self, word: &str) -> bool {
        if self.at_keyword(word) {
            self.pos += word.len();
            true
        } else {
            false
        }
    }

    /// Most tries fail at the first two bytes (`double` and `color3f` against `def` and
    /// `class`): that test is inline, the rest a call.
    #[inline(always)]
    pub fn at_keyword(&self, word: &str) -> bool {
        let (bytes, lead) = (self.src.as_bytes(), word.as_bytes());
        bytes.get(self.pos) == lead.first()
            && (lead.len() < 2 || bytes.get(self.pos + 1) == lead.get(1))
            && keyword_at(self.rest(), word)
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

    /// SinglelinePadding*: spaces, tabs and any comment. None at all (a statement's line
    /// end, nearly always) is told inline, without the loop's call.
    #[inline(always)]
    pub fn singleline_pad(&mut self) -> PResult<()> {
        if matches!(self.peek(), Some(b' ' | b'\t' | b'/' | b'#')) {
            self.padded_singleline()
        } else {
            Ok(())
        }
    }

    fn padded_singleline(&mut self) -> PResult<()> {
        loop {
            match self.peek() {
                Some(b' ' | b'\t') => self.pos += 1,
                Some(b'/') if self.block_comment()? => {}
                Some(b'#' | b'/') if self.line_comment() => {}
                _ => return Ok(()),
            }
        }
    }

    /// MultilinePadding*: spaces, tabs, line ends and comments. The next line's
    /// indentation and then no more padding (before nearly every item) is told inline,
    /// without the loop's call.
    #[inline(always)]
    pub fn multiline_pad(&mut self) -> PResult<()> {
        if self.peek() == Some(b' ') {
            self.pos = spaces_end(self.src.as_bytes(), self.pos);
        }
        if matches!(
            self.peek(),
            Some(b' ' | b'\t' | b'\r' | b'\n' | b'/' | b'#')
        ) {
            self.padded_lines()
        } else {
            Ok(())
        }
    }

    fn padded_lines(&mut self) -> PResult<()> {
        loop {
            match self.peek() {
                // The indentation of the next line, a word at a time.
                Some(b' ') => self.pos = spaces_end(self.src.as_bytes(), self.pos),
                Some(b'\t' | b'\r' | b'\n') => self.pos += 1,
                Some(b'/') if self.block_comment()? => {}
                Some(b'#' | b'/') if self.line_comment() => {}
                _ => return Ok(()),
            }
        }
    }

    /// A single space before an identifier or digit: all the padding there is here, told
    /// without the padding loop (`float inputs:intensity`, `uniform token`).
    #[inline(always)]
    pub fn at_lone_space(&self) -> bool {
        let bytes = self.src.as_bytes();
        bytes.get(self.pos) == Some(&b' ')
            && bytes
                .get(self.pos + 1)
                .is_some_and(|&b| b.is_ascii_alphanumeric() || b == b'_')
    }

    /// TokenSeparator: /* */ comments, then at least one space or tab, then inline padding.
    /// The usual lone space inline, other padding in a call.
    #[inline(always)]
    pub fn token_sep(&mut self) -> PResult<bool> {
        if self.at_lone_space() {
            self.pos += 1;
            return Ok(true);
        }
        self.padded_token_sep()
    }

    fn padded_token_sep(&mut self) -> PResult<bool> {
        // Spaces or tabs (more than the lone space): no comment to try first.
        if matches!(self.peek(), Some(b' ' | b'\t')) {
            self.inline_pad()?;
            return Ok(true);
        }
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
    #[inline(always)]
    pub fn assignment(&mut self) -> PResult<bool> {
        // ` = ` before a value (nearly every one): inline, no padding loops.
        let bytes = self.src.as_bytes();
        if bytes.get(self.pos..self.pos + 3) == Some(b" = ")
            && !matches!(bytes.get(self.pos + 3), Some(b' ' | b'\t' | b'/'))
        {
            self.pos += 3;
            return Ok(true);
        }
        self.padded_assignment()
    }

    fn padded_assignment(&mut self) -> PResult<bool> {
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
        // One pass over an ASCII identifier that no '::' or other character continues
        // (every type name nearly); the rest takes the general path below.
        let bytes = self.src.as_bytes();
        if bytes
            .get(start)
            .is_some_and(|&b| is_ascii_identifier_start(b))
        {
            let end = ascii_identifier_end(bytes, start + 1);
            let continued = match bytes.get(end) {
                Some(b':') => bytes.get(end + 1) == Some(&b':'),
                Some(b) => !b.is_ascii(),
                None => false,
            };
            if !continued {
                let word = &self.src[start..end];
                if is_keyword(word) {
                    return None;
                }
                self.pos = end;
                return Some(word);
            }
        }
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
        // ASCII names in one pass (every property name nearly); at the first other
        // character the general path below reads the name from its start.
        let bytes = self.src.as_bytes();
        let mut end = start;
        while bytes
            .get(end)
            .is_some_and(|&b| is_ascii_identifier_start(b))
        {
            end = ascii_identifier_end(bytes, end + 1);
            match bytes.get(end) {
                Some(b':')
                    if bytes
                        .get(end + 1)
                        .is_some_and(|&b| is_ascii_identifier_start(b)) =>
                {
                    end += 1
                }
                Some(b':') if bytes.get(end + 1).is_some_and(|b| !b.is_ascii()) => break,
                Some(b) if !b.is_ascii() => break,
                _ => {
                    self.pos = end;
                    return Some(&self.src[start..end]);
                }
            }
        }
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
        Ok(self.string_text()?.map(Cow::into_owned))
    }

    /// [`Self::string`] borrowed from the text when it holds no escape: a token or asset
    /// path is interned from it without a copy of its own.
    pub fn string_text(&mut self) -> PResult<Option<Cow<'a, str>>> {
        let start = self.pos;
        let rest = self.rest();
        let quote = match rest.as_bytes().first() {
            Some(&byte @ (b'"' | b'\'')) => byte,
            _ => return Ok(None),
        };
        let triple = rest.as_bytes().get(1..3) == Some(&[quote, quote][..]);
        let quote_len = if triple { 3 } else { 1 };
        let body_start = self.pos + quote_len;
        let bytes = self.src.as_bytes();
        let mut i = body_start;
        loop {
            // Past the bytes that are none of those tested below, a word at a time.
            while let Some(word) = word_at(bytes, i) {
                let stops = string_stops(word, quote);
                if stops != 0 {
                    i += (stops.trailing_zeros() / 8) as usize;
                    break;
                }
                i += WORD;
            }
            if i >= bytes.len() {
                return self.error(start, "unterminated string");
            }
            // The quote byte first, not a slice compare (a memcmp call): this runs for
            // every byte of every string.
            if bytes[i] == quote
                && (!triple || bytes.get(i + 1..i + 3) == Some(&[quote, quote][..]))
            {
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
        self.pos = body_end + quote_len;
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

/// The longest attribute statement head (`uniform token[] xformOpOrder`) found by its
/// text, in bytes.
const HEAD_TEXT_LIMIT: usize = 128;

/// The end of the head text of an attribute statement starting at `start`: up to the
/// first `=`, `(` or line end, without the spaces before it; None when there is none
/// within [`HEAD_TEXT_LIMIT`]. A head that is all of such a text ends where a name ends
/// before any of these bytes, so the same text reads to the same head.
#[inline]
pub(super) fn attribute_head_end(bytes: &[u8], start: usize) -> Option<usize> {
    let limit = bytes.len().min(start + HEAD_TEXT_LIMIT);
    let mut end = start + memchr::memchr3(b'=', b'(', b'\n', &bytes[start..limit])?;
    while end > start && bytes[end - 1] == b' ' {
        end -= 1;
    }
    Some(end)
}

/// Whether [`attribute_head_end`] at `start` would cut `text`, a text it cut before
/// (so holding no `=`, `(` or line end, and no space at its end): the bytes there are
/// `text`, then spaces, then one of those within [`HEAD_TEXT_LIMIT`].
#[inline(always)]
pub(super) fn is_attribute_head_text(bytes: &[u8], start: usize, text: &[u8]) -> bool {
    let end = start + text.len();
    if !bytes
        .get(start..end)
        .is_some_and(|written| same_short_text(written, text))
    {
        return false;
    }
    let at = spaces_end(bytes, end);
    at < start + HEAD_TEXT_LIMIT && matches!(bytes.get(at), Some(b'=' | b'(' | b'\n'))
}

/// The end of the run of spaces from `at`, a word at a time.
#[inline]
fn spaces_end(bytes: &[u8], mut at: usize) -> usize {
    const SPACES: u64 = u64::from_le_bytes([b' '; WORD]);
    while let Some(word) = word_at(bytes, at) {
        let other = word ^ SPACES;
        if other != 0 {
            return at + (other.trailing_zeros() / 8) as usize;
        }
        at += WORD;
    }
    while bytes.get(at) == Some(&b' ') {
        at += 1;
    }
    at
}

/// The bytes of a quoted string's body that end a run the scan skips: the quote, a
/// backslash and the line ends. Which of `word`'s bytes is one, as its high bit.
#[inline(always)]
fn string_stops(word: u64, quote: u8) -> u64 {
    const ONES: u64 = u64::from_le_bytes([1; WORD]);
    const HIGH: u64 = ONES * 0x80;
    // The high bit of each byte equal to `byte`, exactly (no borrow between bytes).
    let equal = |byte: u8| {
        let x = word ^ (ONES * u64::from(byte));
        !(((x & !HIGH) + !HIGH) | x) & HIGH
    };
    equal(quote) | equal(b'\\') | equal(b'\n') | equal(b'\r')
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
fn unescape(raw: &str) -> Cow<'_, str> {
    if !raw.contains('\\') {
        return Cow::Borrowed(raw);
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
    Cow::Owned(out)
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

    /// [`number_at`] of `text` is what the scan finds, converted by the general path.
    fn read_as_scanned(text: &str) {
        let scanned = match scan_number(text) {
            NumberScan::Ok(t) => Some((general_number_value(t), t.len())),
            _ => None,
        };
        let bits = |found: Option<(NumberLiteral, usize)>| {
            found.map(|(number, len)| (literal_bits(number), len))
        };
        assert_eq!(bits(number_at(text)), bits(scanned), "{text}");
    }

    /// A literal's kind and bits: two reals are the same only bit for bit.
    fn literal_bits(number: NumberLiteral) -> (u8, u64) {
        match number {
            NumberLiteral::Real(v) => (2, v.to_bits()),
            NumberLiteral::Signed(v) => (1, v as u64),
            NumberLiteral::Unsigned(v) => (0, v),
        }
    }

    /// The one-pass conversion of short literals gives exactly what the general one
    /// gives: the same kind, and bit for bit the same f64 (so the same f32 and f16 after
    /// rounding), on edge literals and on a million random ones of every shape.
    #[test]
    fn short_numbers_convert_as_the_general_path() {
        fn same(text: &str) {
            let (short, general) = (number_value(text), general_number_value(text));
            assert_eq!(literal_bits(short), literal_bits(general), "{text}");
        }
        let edges = [
            "0",
            "-0",
            "00",
            "-000",
            "0.0",
            "-0.0",
            ".0",
            "-.0",
            "0.",
            "-0.",
            "1",
            "-1",
            "9007199254740992",
            "9007199254740993",
            "-9007199254740993",
            "1.5",
            ".5",
            "5.",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "18446744073709551615",
            "18446744073709551616",
            "9999999999999999999",
            "-9999999999999999999",
            "0000000000000000000001",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "1E5",
            "1e+5",
            "1e-5",
            "1.e5",
            ".1e1",
            "0e999",
            "1e0000",
            "1e00022",
            "123456789012345678.9",
            "1234567890123456789e-5",
            "0.1",
            "0.2",
            "0.3",
            "2.2250738585072014e-308",
            "1.7976931348623157e308",
            "9007199254740991.5",
            "4.35",
            "-55.67702",
            "18.41163",
            "0.8547275",
            "inf",
            "-inf",
            "nan",
            "1e400",
            "1e-400",
            "3.4028236e38",
            "65504",
            "65520",
            "6.1035156e-5",
            "5.9604645e-8",
            "0.33333334",
            "0.1000000000000000055511151231257827",
        ];
        for text in edges {
            same(text);
        }
        // The common literals do take the one-pass conversion.
        for text in [
            "0",
            "-3",
            "18.41163",
            "-55.67702",
            ".5",
            "1e-5",
            "9007199254740992",
        ] {
            assert!(short_number(text.as_bytes()).is_some(), "{text}");
        }
        let mut random = crate::seeded::Seeded::new(12);
        let mut text = String::new();
        for _ in 0..1_000_000 {
            text.clear();
            if random.below(2) == 0 {
                text.push('-');
            }
            let digits = |random: &mut crate::seeded::Seeded, text: &mut String, most: usize| {
                for _ in 0..random.below(most + 1) {
                    // Many zeros and nines: the edges of rounding and of the limits.
                    let d = match random.below(4) {
                        0 => 0,
                        1 => 9,
                        _ => random.below(10),
                    };
                    text.push(char::from(b'0' + d as u8));
                }
            };
            digits(&mut random, &mut text, 20);
            if random.below(3) > 0 {
                text.push('.');
                digits(&mut random, &mut text, 20);
            }
            if random.below(3) == 0 {
                text.push(['e', 'E'][random.below(2)]);
                text.push_str(["", "+", "-"][random.below(3)]);
                digits(&mut random, &mut text, 3);
            }
            // Only what the scanner accepts reaches the conversion.
            if matches!(scan_number(&text), NumberScan::Ok(t) if t.len() == text.len()) {
                same(&text);
            }
        }
    }

    /// A number read in one pass ends where the scan ends and converts as the general
    /// path converts the scanned text, whatever follows it (a separator, another digit or
    /// exponent, a second dot or sign); where the scan finds no literal or an error, so
    /// does it.
    #[test]
    fn numbers_read_in_one_pass_are_the_scans() {
        let mut random = crate::seeded::Seeded::new(31);
        let pieces = [
            "0",
            "7",
            "9",
            "00",
            "12",
            "-",
            "+",
            ".",
            "e",
            "E",
            "e-",
            "e+",
            "inf",
            "nan",
            ",",
            ")",
            " ",
            "x",
            "99999",
            "12345678901234567890",
        ];
        let mut text = String::new();
        for _ in 0..300_000 {
            text.clear();
            for _ in 0..1 + random.below(6) {
                text.push_str(pieces[random.below(pieces.len())]);
            }
            read_as_scanned(&text);
        }
        // The common literals are read in one pass, up to what follows them.
        for (text, len) in [("18.41163,", 8), ("-3)", 2), ("1e-5 ", 4), ("5.", 2)] {
            assert_eq!(
                short_number(text.as_bytes()).map(|(_, n)| n),
                Some(len),
                "{text}"
            );
        }
    }

    /// The literals read a word a part (up to seven digits a part, before anything) are
    /// the scan's, converted as the general path converts them, at every length of each
    /// part and whatever follows; and these do take that path.
    #[test]
    fn numbers_read_a_word_a_part_are_the_scans() {
        let mut random = crate::seeded::Seeded::new(47);
        let after = [
            ", 1, 2)",
            ")        ",
            "e5      ",
            "E-3, 0) ",
            ".5      ",
            "\n    }  ",
            "9999999999",
        ];
        let mut text = String::new();
        let mut by_words = 0;
        for _ in 0..300_000 {
            text.clear();
            if random.below(2) == 0 {
                text.push('-');
            }
            let digits = |random: &mut crate::seeded::Seeded, text: &mut String, most: usize| {
                for _ in 0..random.below(most + 1) {
                    let d = [0, 9, random.below(10)][random.below(3)];
                    text.push(char::from(b'0' + d as u8));
                }
            };
            digits(&mut random, &mut text, 9);
            if random.below(3) > 0 {
                text.push('.');
                digits(&mut random, &mut text, 9);
            }
            text.push_str(after[random.below(after.len())]);
            read_as_scanned(&text);
            by_words += usize::from(short_number_by_words(text.as_bytes()).is_some());
        }
        assert!(by_words > 50_000, "{by_words}");
        // Eight bytes from each part on: every word loaded is the text's.
        for text in [
            "18.41163, 1, 2)",
            "-55.67702)       ",
            "-263.4717, 0, 0)",
            "0.8547275, 0, 0)",
            "1234567)  ",
            "5.)       ",
        ] {
            assert!(short_number_by_words(text.as_bytes()).is_some(), "{text}");
        }
    }

    /// The one-pass scans of ASCII names hand every other character to the general path,
    /// which reads the same names it did alone.
    #[test]
    fn names_read_the_same_in_one_pass() {
        let namespaced = |text: &str| Cursor::new(text).namespaced_name().map(str::to_string);
        for (text, name) in [
            ("inputs:intensity = 1", Some("inputs:intensity")),
            ("a:b:c", Some("a:b:c")),
            ("a:", Some("a")),
            ("a:1", Some("a")),
            ("a::b", Some("a")),
            ("_x9:_y", Some("_x9:_y")),
            ("a:\u{e9}t\u{e9}:b", Some("a:\u{e9}t\u{e9}:b")),
            ("\u{e9}:a", Some("\u{e9}:a")),
            ("a\u{e9}:b c", Some("a\u{e9}:b")),
            ("a\u{2014}", Some("a")),
            ("def", Some("def")),
            ("9a", None),
            (":a", None),
        ] {
            assert_eq!(namespaced(text).as_deref(), name, "{text}");
        }
        let identifier = |text: &str| Cursor::new(text).identifier().map(str::to_string);
        for (text, name) in [
            ("float inputs", Some("float")),
            ("float[]", Some("float")),
            ("color3f", Some("color3f")),
            ("a::b::c x", Some("a::b::c")),
            ("a::def", Some("a")),
            ("a:b", Some("a")),
            ("a\u{e9}b", Some("a\u{e9}b")),
            ("def", None),
            ("uniform", None),
            ("9a", None),
        ] {
            assert_eq!(identifier(text).as_deref(), name, "{text}");
        }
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
        // The first-byte and length table lets every listed word through.
        for word in KEYWORDS {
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
        // A triple-quoted string ends only at three quotes; a single one ends at one.
        for (text, value, rest) in [
            (r#""""a"b''c""" x"#, r#"a"b''c"#, " x"),
            ("'''it's\n'''", "it's\n", ""),
            (r#""" x"#, "", " x"),
            (r#"'a"b' x"#, r#"a"b"#, " x"),
            (r#""""""""#, "", ""),
        ] {
            let mut c = Cursor::new(text);
            assert_eq!(c.string().unwrap().as_deref(), Some(value), "{text}");
            assert_eq!(c.rest(), rest, "{text}");
        }
        assert!(Cursor::new(r#""""a"""#).string().is_err());
    }
}
