//! A byte-level checker for the common shape of a large numeric array: `[` numbers `]` or
//! `[` fixed-size tuples of numbers `]`, one level deep, with spaces, tabs, line ends and
//! an optional trailing comma, and nothing else.
//!
//! It only ever says "this is valid, and it ends here". It gives up (`None`) on everything
//! else: comments, nested lists, strings, identifiers, a real where an integer is needed,
//! an integer out of its type's range, the wrong tuple arity, a malformed number or any
//! other byte it does not expect. The caller then reads the array with the general value
//! path from its start, which decides validity and reports the error and its span. So the
//! accepted set is a subset of what the general path (and usd-core's grammar) accepts,
//! with the same end, and the verdict on a layer never depends on this module.
//!
//! This is the reader's hot loop on geometry (a 100 MB mesh layer is almost all arrays), so
//! the scanners are free functions that take and return a byte offset: the offset stays in
//! a register instead of being stored and reloaded through a struct for every byte. A
//! number's digit runs are measured eight bytes at a time ([`digit_run`]), which also hands
//! over the byte after the run without another bounds-checked load; the byte loops read
//! what the word scanners do not take (long runs, rare forms, the last bytes of the text).

use std::cell::{Cell, RefCell};

use super::lex::{NumberLiteral, number_value, short_number};
use super::types::{Number, Scalar};

/// What one number in the array must be.
#[derive(Clone, Copy)]
enum NumberRule {
    /// Any real literal (`1`, `-2.5e3`, `.5`, `5.`, `inf`, `-inf`, `nan`): a real of any
    /// width takes them all (out-of-range magnitudes become infinities, not errors).
    Real,
    /// An integer literal (digits with an optional `-`) within its range. Reals, which the
    /// general path truncates, are left to it.
    Integer(IntegerRange),
}

/// The integers one type holds: `[-negative_limit, max]`.
#[derive(Clone, Copy)]
struct IntegerRange {
    negative_limit: u64,
    max: u64,
    /// How many digits (at most a word's) always fit, without and with a `-`: such a
    /// number is accepted without computing its value.
    digits_fit: usize,
    negative_digits_fit: usize,
}

impl IntegerRange {
    fn new(min: i64, max: u64) -> Self {
        let negative_limit = min.unsigned_abs();
        // The most digits d, up to a word's, with 10^d - 1 <= limit.
        let digits_fit = |limit: u64| {
            let mut digits = 0;
            let mut power: u64 = 10;
            while digits < WORD && power - 1 <= limit {
                digits += 1;
                power *= 10;
            }
            digits
        };
        IntegerRange {
            negative_limit,
            max,
            digits_fit: digits_fit(max),
            // An unsigned type takes `-0` only: left to the byte loop.
            negative_digits_fit: if negative_limit == 0 {
                0
            } else {
                digits_fit(negative_limit)
            },
        }
    }
}

impl NumberRule {
    /// The rule for the numbers of `scalar`, and how many make one element (0: a bare
    /// number, n: an n-tuple). None for types this checker leaves to the general path
    /// (bool, matrices, non-numeric types).
    fn for_scalar(scalar: Scalar) -> Option<(Self, usize)> {
        let integer = |min: i64, max: u64| Some(NumberRule::Integer(IntegerRange::new(min, max)));
        let rule = |number: Number| match number {
            Number::Real(_) | Number::TimeCode => Some(NumberRule::Real),
            Number::Int => integer(i32::MIN.into(), i32::MAX as u64),
            Number::UInt => integer(0, u32::MAX.into()),
            Number::Int64 => integer(i64::MIN, i64::MAX as u64),
            Number::UInt64 => integer(0, u64::MAX),
            Number::UChar => integer(0, u8::MAX.into()),
            Number::Bool => None,
        };
        match scalar {
            Scalar::Number(number) => Some((rule(number)?, 0)),
            Scalar::Vector(number, arity) => Some((rule(number)?, arity)),
            Scalar::Quat(_) => Some((NumberRule::Real, 4)),
            _ => None,
        }
    }
}

/// Integer literals longer than this are left to the general path: 19 digits always fit
/// a u64, so the accumulation below cannot overflow.
const MAX_INTEGER_DIGITS: usize = 19;

/// The end offset of the numeric array of `scalar` elements whose `[` is at `start` in
/// `bytes`, if it has the common shape and is valid; None to hand it to the general path.
pub fn check(bytes: &[u8], start: usize, scalar: Scalar) -> Option<usize> {
    let (rule, arity) = NumberRule::for_scalar(scalar)?;
    if byte_at(bytes, start) != b'[' {
        return None;
    }
    let pos = skip_multiline(bytes, start + 1);
    // `[]` and `[ ]` are the general path's (cheap) empty-list case; `[\n]` is an error.
    if byte_at(bytes, pos) == b']' {
        return None;
    }
    // One loop per item shape, so the shape is not matched again for every item.
    match (rule, arity) {
        (NumberRule::Integer(range), 0) => list_of_integers(bytes, pos, range),
        (NumberRule::Real, 0) => list(bytes, pos, Real),
        (NumberRule::Integer(range), _) => list(bytes, pos, Tuple(range, arity)),
        (NumberRule::Real, _) => list(bytes, pos, RealTuple(arity)),
    }
}

/// One item of a list: its end if it is at `pos` and valid. A trait, not closures, so
/// that each item's scanner is inlined into its list's loop.
trait Item: Copy {
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize>;
}

/// A real literal.
#[derive(Clone, Copy)]
struct Real;

impl Item for Real {
    #[inline(always)]
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize> {
        real(bytes, pos)
    }
}

impl Item for IntegerRange {
    #[inline(always)]
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize> {
        integer(bytes, pos, self)
    }
}

/// A tuple of this many numbers.
#[derive(Clone, Copy)]
struct Tuple<N>(N, usize);

impl<N: Item> Item for Tuple<N> {
    #[inline(always)]
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize> {
        tuple(bytes, pos, self.1, self.0, |_, _| {})
    }
}

/// A tuple of reals, the common shape first.
#[derive(Clone, Copy)]
struct RealTuple(usize);

impl Item for RealTuple {
    #[inline(always)]
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize> {
        plain_real_tuple(bytes, pos, self.0).or_else(|| tuple(bytes, pos, self.0, Real, |_, _| {}))
    }
}

/// [`list`] of plain integers, which first passes, a word each, over the common run of
/// `digits, ` items that are in range by their length.
#[inline(always)]
fn list_of_integers(bytes: &[u8], mut pos: usize, range: IntegerRange) -> Option<usize> {
    // The word must hold the digits and `, `.
    let most_digits = range.digits_fit.min(WORD - 2);
    // The last offset a word is read from, found once (each item compares against it).
    let last_word = bytes.len().checked_sub(WORD);
    loop {
        // At an item or past a separator: the word loop takes `digits, ` items, and what
        // follows the last separator taken is what follows one in `list` (padding, then
        // the next item or `]`). At an item the padding and `]` tests find nothing.
        if let Some(last_word) = last_word {
            while pos <= last_word {
                let word = u64::from_le_bytes(*bytes[pos..].first_chunk::<WORD>()?);
                let digits = digit_run(word);
                if digits == 0
                    || digits > most_digits
                    || (word >> (8 * digits)) as u16 != u16::from_le_bytes(*b", ")
                {
                    break;
                }
                pos += digits + 2;
            }
        }
        pos = skip_multiline(bytes, pos);
        if byte_at(bytes, pos) == b']' {
            return Some(pos + 1);
        }
        // One item the common way (a sign, a long number, other padding, the last item).
        pos = integer(bytes, pos, range)?;
        let Some(next) = comma(bytes, pos) else {
            pos = skip_multiline(bytes, pos);
            return (byte_at(bytes, pos) == b']').then_some(pos + 1);
        };
        pos = next;
    }
}

/// The items and separators of a non-empty list whose first item is at `pos`, up to and
/// including its `]`.
#[inline(always)]
fn list(bytes: &[u8], mut pos: usize, item: impl Item) -> Option<usize> {
    loop {
        pos = item.end(bytes, pos)?;
        if let Some(next) = comma(bytes, pos) {
            pos = next;
            if byte_at(bytes, pos) == b']' {
                return Some(pos + 1);
            }
            continue;
        }
        // No separator: only line ends may come before the closing bracket.
        pos = skip_multiline(bytes, pos);
        return (byte_at(bytes, pos) == b']').then_some(pos + 1);
    }
}

/// A real literal converted as it is scanned, into the cell: [`short_number`] reads the
/// common forms in one pass (ending where [`real`] ends them), [`real`] then
/// [`number_value`] the others. The same literals as [`Real`], converted as
/// [`number_value`] converts each.
#[derive(Clone, Copy)]
struct ConvertedReal<'a>(&'a Cell<NumberLiteral>);

impl Item for ConvertedReal<'_> {
    #[inline(always)]
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize> {
        if let Some((literal, len)) = short_number(bytes.get(pos..)?) {
            self.0.set(literal);
            return Some(pos + len);
        }
        let end = real(bytes, pos)?;
        self.0
            .set(number_value(std::str::from_utf8(&bytes[pos..end]).ok()?));
        Some(end)
    }
}

/// A [`ConvertedReal`] that also appends each number it converts to a list.
#[derive(Clone, Copy)]
struct Collected<'a> {
    number: ConvertedReal<'a>,
    numbers: &'a RefCell<Vec<NumberLiteral>>,
}

impl Item for Collected<'_> {
    #[inline(always)]
    fn end(self, bytes: &[u8], pos: usize) -> Option<usize> {
        let end = self.number.end(bytes, pos)?;
        self.numbers.borrow_mut().push(self.number.0.get());
        Some(end)
    }
}

/// The numbers of a numeric array that [`check`] accepted at `start` (a tuple's numbers
/// one after another), converted as [`number_value`] converts each, and the array's end.
/// Only after `check`: the scan takes any real literal, an integer type's range is
/// `check`'s to test.
pub fn numbers(bytes: &[u8], start: usize, scalar: Scalar) -> Option<(Vec<NumberLiteral>, usize)> {
    let (_, arity) = NumberRule::for_scalar(scalar)?;
    // `check` accepted a list here: it opens at `start`.
    debug_assert_eq!(bytes.get(start), Some(&b'['));
    let pos = skip_multiline(bytes, start + 1);
    let literal = Cell::new(NumberLiteral::Unsigned(0));
    let numbers = RefCell::new(Vec::new());
    let number = Collected {
        number: ConvertedReal(&literal),
        numbers: &numbers,
    };
    let end = match arity {
        0 => list(bytes, pos, number)?,
        _ => list(bytes, pos, Tuple(number, arity))?,
    };
    Some((numbers.into_inner(), end))
}

/// The numbers of one real tuple value (a vector or quaternion of `arity` <= 4 reals)
/// whose `(` is at `start`, converted, and the tuple's end; None to hand it to the
/// general path (the same shapes as inside [`check`]).
pub fn real_tuple(bytes: &[u8], start: usize, arity: usize) -> Option<([NumberLiteral; 4], usize)> {
    if arity > 4 {
        return None;
    }
    let literal = Cell::new(NumberLiteral::Unsigned(0));
    let mut numbers = [NumberLiteral::Unsigned(0); 4];
    let mut count = 0;
    let end = tuple(bytes, start, arity, ConvertedReal(&literal), |_, _| {
        numbers[count] = literal.get();
        count += 1;
    })?;
    Some((numbers, end))
}

/// The numbers of one real matrix value (`n` <= 4 rows of `n` reals, `((1, 0), (0, 1))`)
/// whose `(` is at `start`, row-major and converted, and the matrix's end; None to hand
/// it to the general path (any other shape: a comment, a number among the rows).
pub fn real_matrix(bytes: &[u8], start: usize, n: usize) -> Option<([NumberLiteral; 16], usize)> {
    if n > 4 || byte_at(bytes, start) != b'(' {
        return None;
    }
    let literal = Cell::new(NumberLiteral::Unsigned(0));
    let mut numbers = [NumberLiteral::Unsigned(0); 16];
    let mut count = 0;
    let mut pos = skip_multiline(bytes, start + 1);
    for row in 0..n {
        if row > 0 {
            pos = comma(bytes, pos)?;
        }
        pos = tuple(bytes, pos, n, ConvertedReal(&literal), |_, _| {
            numbers[count] = literal.get();
            count += 1;
        })?;
    }
    Some((numbers, tuple_close(bytes, pos)?))
}

/// Bytes per word of the word-at-a-time scanners.
pub(super) const WORD: usize = 8;

/// The eight bytes at `pos` as one word, the byte at `pos` lowest; None within a word of
/// the end, which the byte loops read.
#[inline(always)]
pub(super) fn word_at(bytes: &[u8], pos: usize) -> Option<u64> {
    // One compare against a bound the loops hoist (`get` tests for overflow as well).
    let last = bytes.len().checked_sub(WORD)?;
    if pos > last {
        return None;
    }
    let chunk = bytes[pos..].first_chunk::<WORD>()?;
    Some(u64::from_le_bytes(*chunk))
}

/// The byte `index` (< 8) of `word`, counted from its lowest.
#[inline(always)]
pub(super) fn word_byte(word: u64, index: usize) -> u8 {
    (word >> (8 * index)) as u8
}

/// How many of `word`'s bytes, from its lowest, are ASCII digits before the first that is
/// not (8: all of them).
#[inline(always)]
pub(super) fn digit_run(word: u64) -> usize {
    const ONES: u64 = u64::from_le_bytes([1; WORD]);
    const HIGH: u64 = ONES * 0x80;
    // A byte xor '0' is 0..=9 exactly for a digit. On the low seven bits, adding 0x76 sets
    // the high bit exactly from 10 up and never carries into the next byte; a byte of
    // 0x80 or more has its high bit already.
    let offset = word ^ (ONES * u64::from(b'0'));
    let not_digit = (((offset & !HIGH) + ONES * 0x76) | offset) & HIGH;
    (not_digit.trailing_zeros() / 8) as usize
}

/// The byte at `pos`; 0 past the end, which no rule accepts.
#[inline(always)]
fn byte_at(bytes: &[u8], pos: usize) -> u8 {
    bytes.get(pos).copied().unwrap_or(0)
}

/// Past the spaces and tabs at `pos` (InlinePadding without comments).
#[inline(always)]
fn skip_inline(bytes: &[u8], mut pos: usize) -> usize {
    while matches!(byte_at(bytes, pos), b' ' | b'\t') {
        pos += 1;
    }
    pos
}

/// Past the spaces, tabs and line ends at `pos` (MultilinePadding without comments).
#[inline(always)]
fn skip_multiline(bytes: &[u8], mut pos: usize) -> usize {
    while matches!(byte_at(bytes, pos), b' ' | b'\t' | b'\n' | b'\r') {
        pos += 1;
    }
    pos
}

/// Past the ASCII digits at `pos`, a byte at a time.
#[inline(always)]
fn skip_digits(bytes: &[u8], mut pos: usize) -> usize {
    while byte_at(bytes, pos).is_ascii_digit() {
        pos += 1;
    }
    pos
}

/// Past the spaces and tabs at `pos`, a `,` and the padding after it; None without the
/// comma.
#[inline(always)]
fn comma(bytes: &[u8], pos: usize) -> Option<usize> {
    // The common `, ` in one compare.
    if bytes.get(pos..).and_then(<[u8]>::first_chunk::<2>) == Some(b", ") {
        return Some(skip_multiline(bytes, pos + 2));
    }
    let pos = skip_inline(bytes, pos);
    (byte_at(bytes, pos) == b',').then(|| skip_multiline(bytes, pos + 1))
}

/// `(` n numbers `)` at `pos`, with the padding and trailing comma a tuple allows; tells
/// `number_at` where each number starts and ends.
#[inline(always)]
fn tuple(
    bytes: &[u8],
    pos: usize,
    arity: usize,
    number: impl Item,
    mut number_at: impl FnMut(usize, usize),
) -> Option<usize> {
    if byte_at(bytes, pos) != b'(' {
        return None;
    }
    let mut pos = skip_multiline(bytes, pos + 1);
    for index in 0..arity {
        if index > 0 {
            pos = comma(bytes, pos)?;
        }
        let number_start = pos;
        pos = number.end(bytes, pos)?;
        number_at(number_start, pos);
    }
    tuple_close(bytes, pos)
}

/// Past the `)` of a tuple whose last item ends at `pos`, with the padding and trailing
/// comma a tuple allows.
#[inline(always)]
fn tuple_close(bytes: &[u8], mut pos: usize) -> Option<usize> {
    // The common `)` right after the last item.
    if byte_at(bytes, pos) == b')' {
        return Some(pos + 1);
    }
    // An optional trailing comma, then padding up to the closing parenthesis.
    pos = skip_inline(bytes, pos);
    pos += usize::from(byte_at(bytes, pos) == b',');
    pos = skip_multiline(bytes, pos);
    (byte_at(bytes, pos) == b')').then_some(pos + 1)
}

/// The end of the real literal at `pos`, by the number grammar: `-`? (Digits (`.`
/// Digits?)? | `.` Digits) Exponent?, or `inf`, `-inf`, `nan`. `-nan` and the committed
/// errors (`1e`, `.`) are not accepted. What follows is the caller's to check.
#[inline(always)]
fn real(bytes: &[u8], pos: usize) -> Option<usize> {
    plain_real(bytes, pos).or_else(|| real_bytewise(bytes, pos))
}

/// The end of a real of the common form `-`? Digits (`.` Digits?)? without an exponent
/// at `pos`, read a word at a time; None for [`real_bytewise`] to read (any other form, a
/// whole part that does not end within the first word, the last bytes of the text).
#[inline(always)]
fn plain_real(bytes: &[u8], pos: usize) -> Option<usize> {
    plain_real_and_rest(bytes, pos).map(|(end, ..)| end)
}

/// [`plain_real`], and the bytes that follow it as far as its last word holds them: a
/// word whose lowest `known` (>= 1) bytes are the text's from the end on.
#[inline(always)]
fn plain_real_and_rest(bytes: &[u8], pos: usize) -> Option<(usize, u64, usize)> {
    let word = word_at(bytes, pos)?;
    let negative = usize::from(word_byte(word, 0) == b'-');
    let word = word >> (8 * negative);
    let whole = digit_run(word);
    // The byte after the whole part must be in the word (a shifted word's top byte is 0).
    if whole == 0 || negative + whole == WORD {
        return None;
    }
    let mut end = pos + negative + whole;
    let mut rest = word >> (8 * whole);
    let mut known = WORD - negative - whole;
    if rest as u8 == b'.' {
        let fraction = word_at(bytes, end + 1)?;
        let digits = digit_run(fraction);
        if digits == WORD {
            end = skip_digits(bytes, end + 1 + WORD);
            rest = byte_at(bytes, end).into();
            known = 1;
        } else {
            end += 1 + digits;
            rest = fraction >> (8 * digits);
            known = WORD - digits;
        }
    }
    (!matches!(rest as u8, b'e' | b'E')).then_some((end, rest, known))
}

/// A tuple of `arity` plain reals in the common shape, `(` numbers separated by `, `
/// `)` with nothing else, at `pos`: its end, read a word at a time, or None for [`tuple`]
/// to read (it then gives the same end wherever this one gives one).
#[inline(always)]
fn plain_real_tuple(bytes: &[u8], pos: usize, arity: usize) -> Option<usize> {
    if byte_at(bytes, pos) != b'(' {
        return None;
    }
    let mut pos = pos + 1;
    for _ in 1..arity {
        let (end, rest, known) = plain_real_and_rest(bytes, pos)?;
        let rest = if known >= 3 {
            rest
        } else {
            word_at(bytes, end)?
        };
        // `, ` and then no more padding: the next number starts right there.
        if rest as u16 != u16::from_le_bytes(*b", ")
            || matches!(word_byte(rest, 2), b' ' | b'\t' | b'\n' | b'\r')
        {
            return None;
        }
        pos = end + 2;
    }
    let (end, rest, _) = plain_real_and_rest(bytes, pos)?;
    (rest as u8 == b')').then_some(end + 1)
}

/// [`real`] a byte at a time: every form.
#[cold]
#[inline(never)]
fn real_bytewise(bytes: &[u8], pos: usize) -> Option<usize> {
    let negative = byte_at(bytes, pos) == b'-';
    let start = pos + usize::from(negative);
    let mut pos = skip_digits(bytes, start);
    let mut digits = pos - start;
    if byte_at(bytes, pos) == b'.' {
        let fraction = pos + 1;
        pos = skip_digits(bytes, fraction);
        digits += pos - fraction;
    } else if digits == 0 {
        // `inf` and `nan` are the only literals without a digit or a dot. An identifier
        // character after one makes it an identifier: the caller hands off at that byte.
        let word: &[u8] = match byte_at(bytes, start) {
            b'i' => b"inf",
            b'n' if !negative => b"nan",
            _ => return None,
        };
        let end = start + word.len();
        return (bytes.get(start..end) == Some(word)).then_some(end);
    }
    if digits == 0 {
        return None;
    }
    if matches!(byte_at(bytes, pos), b'e' | b'E') {
        pos += 1;
        pos += usize::from(matches!(byte_at(bytes, pos), b'+' | b'-'));
        let exponent = pos;
        pos = skip_digits(bytes, exponent);
        if pos == exponent {
            return None;
        }
    }
    Some(pos)
}

/// The end of the integer literal at `pos`: `-`? Digits, not followed by a fraction or
/// exponent, within `range`.
#[inline(always)]
fn integer(bytes: &[u8], pos: usize, range: IntegerRange) -> Option<usize> {
    if let Some(word) = word_at(bytes, pos) {
        let negative = usize::from(word_byte(word, 0) == b'-');
        let word = word >> (8 * negative);
        let digits = digit_run(word);
        let fit = if negative == 1 {
            range.negative_digits_fit
        } else {
            range.digits_fit
        };
        // In range by its length alone, and the byte after it is in the word.
        if digits > 0 && digits <= fit && negative + digits < WORD {
            let next = word_byte(word, digits);
            return (!matches!(next, b'.' | b'e' | b'E')).then_some(pos + negative + digits);
        }
    }
    integer_bytewise(bytes, pos, range)
}

/// [`integer`] a byte at a time, with the value: any length and range.
#[cold]
#[inline(never)]
fn integer_bytewise(bytes: &[u8], pos: usize, range: IntegerRange) -> Option<usize> {
    let negative = byte_at(bytes, pos) == b'-';
    let start = pos + usize::from(negative);
    let mut pos = start;
    let mut magnitude: u64 = 0;
    loop {
        let digit = byte_at(bytes, pos).wrapping_sub(b'0');
        if digit > 9 {
            break;
        }
        if pos - start == MAX_INTEGER_DIGITS {
            return None;
        }
        magnitude = magnitude * 10 + u64::from(digit);
        pos += 1;
    }
    // `-0` is the real -0.0 to usd-core's lexer, which truncates to 0 for every type.
    let limit = if negative && magnitude != 0 {
        range.negative_limit
    } else {
        range.max
    };
    let well_formed = pos > start && !matches!(byte_at(bytes, pos), b'.' | b'e' | b'E');
    (well_formed && magnitude <= limit).then_some(pos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::usda::lex::{Cursor, PResult};
    use crate::usda::types::value_type;

    /// The general path's verdict on `text` as an array of `type_name`: the end offset,
    /// or the error's offset and message.
    fn general(type_name: &str, text: &str) -> PResult<usize> {
        let ty = value_type(type_name).expect("a known type");
        let mut cursor = Cursor::new(text);
        cursor.general_array_value(ty.scalar, false)?;
        Ok(cursor.pos)
    }

    /// The reader's verdict with the fast path in front.
    fn with_fast_path(type_name: &str, text: &str) -> PResult<usize> {
        let ty = value_type(type_name).expect("a known type");
        let mut cursor = Cursor::new(text);
        cursor.typed_value(ty, false)?;
        Ok(cursor.pos)
    }

    /// Runs the fast checker and the general path on the same text: an acceptance must
    /// agree with the general path's, end included, and the reader's verdict with the fast
    /// path in front must be the general path's. Returns whether the fast path accepted.
    fn compare(type_name: &str, text: &str) -> bool {
        let scalar = value_type(type_name).expect("a known type").scalar;
        let fast = check(text.as_bytes(), 0, scalar);
        let general = general(type_name, text);
        if let Some(end) = fast {
            assert_eq!(
                general,
                Ok(end),
                "fast path accepted {text:?} as {type_name} to byte {end}, general path: {general:?}"
            );
        }
        assert_eq!(
            with_fast_path(type_name, text),
            general,
            "{type_name} {text:?}"
        );
        fast.is_some()
    }

    fn accepted(type_name: &str, text: &str) {
        assert!(
            compare(type_name, text),
            "fast path gave up on {text:?} ({type_name})"
        );
    }

    fn handed_off(type_name: &str, text: &str) {
        assert!(
            !compare(type_name, text),
            "fast path accepted {text:?} ({type_name})"
        );
    }

    #[test]
    fn integer_limits_per_type() {
        for (type_name, min, max) in [
            ("int[]", i32::MIN as i128, i32::MAX as i128),
            ("uint[]", 0, u32::MAX as i128),
            ("int64[]", i64::MIN as i128, i64::MAX as i128),
            ("uchar[]", 0, u8::MAX as i128),
        ] {
            accepted(type_name, &format!("[{min}, {max}]"));
            handed_off(type_name, &format!("[{}]", max + 1));
            // Followed by the common `, ` rhythm that the word loop takes.
            accepted(type_name, &format!("[{max}, 1, 2, 3]"));
            handed_off(type_name, &format!("[{}, 1, 2, 3]", max + 1));
            if min < 0 {
                handed_off(type_name, &format!("[{}]", min - 1));
            } else {
                handed_off(type_name, "[-1]");
            }
            accepted(type_name, "[-0, 0, 007]");
        }
        accepted("uint64[]", "[0, 9999999999999999999]");
        // 20 digits: beyond the checker's accumulator, left to the general path (valid).
        handed_off("uint64[]", &format!("[{}]", u64::MAX));
        handed_off("uint64[]", "[18446744073709551616]");
        handed_off("int64[]", "[-9223372036854775809]");
        handed_off("int[]", "[00000000000000000000001]");
    }

    /// The word loop of integer lists takes `digits, ` items whatever follows them: what
    /// follows its last separator must be read as what follows any separator.
    #[test]
    fn integer_runs_end_as_a_separator_does() {
        // Longer than a word, so that the word loop is not stopped by the text's end.
        const AFTER: &str = "\n    float x = 1\n";
        for text in [
            "[1, 2, ]",
            "[1, 2, \n]",
            "[1, 2,  \t3]",
            "[1, 2, \r\n  3, 4]",
            "[1, -2, 3, -4]",
            "[123456, 1234567, 12345678, 1]",
            "[5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17]",
        ] {
            accepted("int[]", text);
            // With text after the list, the word loop reaches its last separator too.
            accepted("int[]", &format!("{text}{AFTER}"));
        }
        for text in [
            "[1, 2, , 3]",
            "[1, 2, ,]",
            "[1, 2, # c\n 3]",
            "[1, 2, 3.5]",
            "[1, 2, x]",
            "[1, 2, 2147483648]",
        ] {
            handed_off("int[]", text);
            handed_off("int[]", &format!("{text}{AFTER}"));
        }
        accepted("uchar[]", "[1, 25, 255, 0]");
        handed_off("uchar[]", "[1, 2, 256]");
    }

    #[test]
    fn reals_in_integer_arrays_are_left_to_the_general_path() {
        for text in ["[1.5]", "[5.]", "[1e3]", "[.5]", "[inf]", "[nan]", "[-inf]"] {
            handed_off("int[]", text);
        }
    }

    #[test]
    fn number_forms() {
        for text in [
            "[1, -2, 3.25, .5, 5., -.5, 1e5, 1E-5, 2.5e+3, 1.e5, 0]",
            "[inf, -inf, nan]",
            "[3.5e38, 1e400, -1e400, 1e-400]",
        ] {
            for type_name in ["float[]", "double[]", "half[]", "timecode[]"] {
                accepted(type_name, text);
            }
        }
        for text in [
            "[1e]",
            "[1e+]",
            "[.]",
            "[-.]",
            "[-]",
            "[-nan]",
            "[+1]",
            "[0x10]",
            "[1.5.5]",
            "[infinity]",
            "[nan1]",
            "[inf_]",
            "[Inf]",
            "[NaN]",
            "[1 2]",
            "[1,,2]",
            "[,1]",
            "[1",
            "[1,",
            "[\"1\"]",
            "[x]",
            "[1e5.3]",
        ] {
            handed_off("float[]", text);
        }
    }

    #[test]
    fn padding_and_trailing_commas() {
        for text in [
            "[1,2]",
            "[ 1 , 2 ]",
            "[\t1,\t2\t]",
            "[1,\n2]",
            "[\n1,\r\n2\n]",
            "[1,]",
            "[1, ]",
            "[1,\n]",
            "[1 ,\n\n 2 ,\n]",
        ] {
            accepted("float[]", text);
        }
        // A line end before a comma ends the list (then `,` is an error).
        handed_off("float[]", "[1\n, 2]");
    }

    #[test]
    fn comments_and_nesting_are_left_to_the_general_path() {
        for text in [
            "[1, # two\n 2]",
            "[1, /* two */ 2]",
            "[1 // one\n]",
            "[[1, 2], [3, 4]]",
            "[[1, 2], [3]]",
            "[1, [2]]",
        ] {
            handed_off("float[]", text);
        }
    }

    #[test]
    fn long_arrays_are_deferred_or_handed_off_whole() {
        let numbers = vec!["1.25"; 2000].join(", ");
        accepted("float[]", &format!("[{numbers}]"));
        handed_off("float[]", &format!("[{numbers} # the end\n]"));
        handed_off("float[]", &format!("[{numbers}, -nan]"));
        let points = vec!["(1, 2, 3)"; 1000].join(",\n");
        accepted("point3f[]", &format!("[{points}]"));
        handed_off("point3f[]", &format!("[{points}, (1, 2)]"));
    }

    #[test]
    fn empty_lists_are_left_to_the_general_path() {
        for text in ["[]", "[ ]", "[\n]", "[ # c\n]", "[,]"] {
            handed_off("float[]", text);
            handed_off("point3f[]", text);
        }
    }

    #[test]
    fn tuples() {
        for text in [
            "[(1, 2, 3)]",
            "[(1,2,3), (4, 5, 6),]",
            "[( 1 , 2 , 3 ), (\n4,\n5,\n6\n)]",
            "[(1, 2, 3,), (inf, -inf, nan)]",
        ] {
            for type_name in ["point3f[]", "color3d[]", "half3[]", "Vec3f[]"] {
                accepted(type_name, text);
            }
        }
        accepted("float2[]", "[(0, 0), (0.5, 1)]");
        accepted("quatf[]", "[(1, 0, 0, 0)]");
        accepted("int3[]", "[(1, -2, 2147483647)]");
        for text in [
            "[(1, 2)]",
            "[(1, 2, 3, 4)]",
            "[1, 2, 3]",
            "[(1, 2, 3), 4]",
            "[((1, 2, 3))]",
            "[(1, 2, 3) (4, 5, 6)]",
            "[(1,, 2, 3)]",
            "[(1 2 3)]",
            "[(1, 2, /* c */ 3)]",
            "[(1, 2, 3]",
            "[()]",
        ] {
            handed_off("point3f[]", text);
        }
        handed_off("int3[]", "[(1, 2, 2147483648)]");
        handed_off("int3[]", "[(1, 2, 3.5)]");
        // Matrices and bools are the general path's.
        handed_off("matrix2d[]", "[((1, 0), (0, 1))]");
        handed_off("bool[]", "[1, 0]");
    }

    #[test]
    fn offsets_past_the_start_and_what_follows() {
        let text = "x = [1, 2] (doc = \"a\")";
        let scalar = value_type("float[]").expect("float[]").scalar;
        assert_eq!(check(text.as_bytes(), 4, scalar), Some(10));
        assert_eq!(check(text.as_bytes(), 0, scalar), None);
    }

    /// A random number literal: mostly valid, the forms and lengths the word scanners
    /// split on (digit runs of 1 to 20, mostly up to `typical` long; 8-digit fractions,
    /// signs, exponents).
    fn random_number(next: &mut impl FnMut(usize) -> usize, real: bool, typical: usize) -> String {
        let digits = |next: &mut dyn FnMut(usize) -> usize, count: usize| -> String {
            (0..count)
                .map(|_| char::from(b'0' + next(10) as u8))
                .collect()
        };
        let length = |next: &mut dyn FnMut(usize) -> usize| match next(4) {
            0 => 1 + next(20),
            _ => 1 + next(typical),
        };
        let mut text = String::new();
        if next(6) == 0 {
            text.push('-');
        }
        if !real {
            let count = length(next);
            text += &digits(next, count);
            return text;
        }
        match next(10) {
            0 => text += ["inf", "nan", "5.", ".25"][next(4)],
            _ => {
                let count = length(next);
                text += &digits(next, count);
                if next(4) != 0 {
                    text.push('.');
                    let count = next(13);
                    text += &digits(next, count);
                }
                if next(8) == 0 {
                    text += ["e", "E", "e-", "e+"][next(4)];
                    let count = 1 + next(3);
                    text += &digits(next, count);
                }
            }
        }
        text
    }

    /// Random arrays of every numeric type and arity, each also mutated at every
    /// position (a byte deleted, replaced or a token inserted), compared with the general
    /// path alone and with text after them (so that the word scanners read across the
    /// array's end, and the byte loops take its last bytes when nothing follows).
    #[test]
    fn random_arrays_of_every_type_agree_at_every_position() {
        let types = [
            "int[]",
            "uint[]",
            "int64[]",
            "uint64[]",
            "uchar[]",
            "half[]",
            "float[]",
            "double[]",
            "timecode[]",
            "int2[]",
            "int3[]",
            "int4[]",
            "half2[]",
            "float2[]",
            "double2[]",
            "half3[]",
            "point3f[]",
            "double3[]",
            "half4[]",
            "color4f[]",
            "double4[]",
            "quath[]",
            "quatf[]",
            "quatd[]",
        ];
        let pool: &[&str] = &[
            "-", ".", "e", ",", ", ", " ", "\n", "\t", "(", ")", "]", "#", ":", "/", "0", "9",
            "\u{e9}", "x",
        ];
        let separators = [", ", ", ", ", ", ",", " , ", ",\n", ",\t", " ,\r\n  "];
        let mut seeded = crate::seeded::Seeded::new(0x2545_f491_4f6c_dd1d);
        let mut next = |bound: usize| seeded.below(bound);
        let (mut accepted_count, mut compared) = (0, 0);
        for round in 0..600 {
            let type_name = types[round % types.len()];
            let scalar = value_type(type_name).expect("a known type").scalar;
            let (rule, arity) = NumberRule::for_scalar(scalar).expect("a numeric type");
            // Integers mostly in their type's range, so that one out-of-range item is
            // often the only error of its array.
            let (real, typical) = match rule {
                NumberRule::Real => (true, 9),
                NumberRule::Integer(range) => (false, range.max.to_string().len()),
            };
            let mut text = String::from("[");
            for item in 0..1 + next(8) {
                if item > 0 {
                    text += separators[next(separators.len())];
                }
                if arity == 0 {
                    text += &random_number(&mut next, real, typical);
                    continue;
                }
                text.push('(');
                for index in 0..arity {
                    if index > 0 {
                        text += separators[next(separators.len())];
                    }
                    text += &random_number(&mut next, real, typical);
                }
                text += [")", ")", ",)", " )", ", \n)"][next(5)];
            }
            text += ["]", "]", ",]", ", ]", "\n]"][next(5)];
            let mut variants = vec![text.clone()];
            for at in 1..text.len() {
                let mut mutated = text.clone();
                let token = pool[next(pool.len())];
                match next(3) {
                    0 => mutated.insert_str(at, token),
                    1 => {
                        mutated.remove(at);
                    }
                    _ => mutated.replace_range(at..at + 1, token),
                }
                variants.push(mutated);
            }
            for variant in variants {
                let followed = format!("{variant}\n    float x = 1\n");
                for candidate in [&variant, &followed] {
                    compared += 1;
                    if compare(type_name, candidate) {
                        accepted_count += 1;
                    }
                }
            }
        }
        assert!(
            accepted_count * 20 > compared,
            "{accepted_count} of {compared} accepted"
        );
    }

    /// Seeded mutations of valid arrays (edge tokens inserted or put in place of a byte,
    /// bytes deleted), each compared against the general path.
    #[test]
    fn mutations_agree_with_the_general_path() {
        let pool: &[&str] = &[
            "-",
            "+",
            ".",
            "e",
            "E",
            "inf",
            "nan",
            "-nan",
            "1e",
            ",",
            " ",
            "\n",
            "\r",
            "\t",
            "(",
            ")",
            "[",
            "]",
            "#",
            "/*x*/",
            "0",
            "9",
            "2147483648",
            "-2147483649",
            "x",
            "\"",
            "1.5",
            "4294967296",
            // The bytes next to the digits, for the word scanner's classification.
            ":",
            "/",
        ];
        let seeds = [
            ("float[]", "[1.5, -2, .25e3, inf]"),
            ("int[]", "[0, -1, 2147483647, -2147483648]"),
            ("uint[]", "[0, 4294967295, 7]"),
            ("point3f[]", "[(1, 2, 3), (4.5, -5, 6e1)]"),
            ("texCoord2f[]", "[(0, 0), (1, 1),]"),
            ("int2[]", "[(1, 2), (3, 4)]"),
        ];
        let mut seeded = crate::seeded::Seeded::new(0x9e37_79b9_7f4a_7c15);
        let mut next = |bound: usize| seeded.below(bound);
        let mut accepted_count = 0;
        for round in 0..4000 {
            let (type_name, seed) = seeds[round % seeds.len()];
            let mut text = seed.to_string();
            for _ in 0..1 + next(3) {
                // The opening bracket stays: without it this is not an array value.
                let at = 1 + next(text.len());
                match next(3) {
                    0 => text.insert_str(at, pool[next(pool.len())]),
                    1 if at < text.len() => {
                        text.remove(at);
                    }
                    _ => {
                        let end = (at + 1).min(text.len());
                        text.replace_range(at..end, pool[next(pool.len())]);
                    }
                }
            }
            if compare(type_name, &text) {
                accepted_count += 1;
            }
        }
        // The mutations must exercise both outcomes.
        assert!(accepted_count > 100, "only {accepted_count} accepted");
        assert!(accepted_count < 3900, "{accepted_count} accepted");
    }
}
