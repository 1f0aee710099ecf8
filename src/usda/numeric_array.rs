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
//! a register instead of being stored and reloaded through a struct for every byte.

use super::types::{Number, Scalar};

/// What one number in the array must be.
#[derive(Clone, Copy)]
enum NumberRule {
    /// Any real literal (`1`, `-2.5e3`, `.5`, `5.`, `inf`, `-inf`, `nan`): a real of any
    /// width takes them all (out-of-range magnitudes become infinities, not errors).
    Real,
    /// An integer literal (digits with an optional `-`) within `[-negative_limit, max]`.
    /// Reals, which the general path truncates, are left to it.
    Integer { negative_limit: u64, max: u64 },
}

impl NumberRule {
    fn integer(min: i64, max: u64) -> Self {
        NumberRule::Integer {
            negative_limit: min.unsigned_abs(),
            max,
        }
    }

    /// The rule for the numbers of `scalar`, and how many make one element (0: a bare
    /// number, n: an n-tuple). None for types this checker leaves to the general path
    /// (bool, matrices, non-numeric types).
    fn for_scalar(scalar: Scalar) -> Option<(Self, usize)> {
        let rule = |number: Number| match number {
            Number::Real(_) | Number::TimeCode => Some(NumberRule::Real),
            Number::Int => Some(NumberRule::integer(i32::MIN.into(), i32::MAX as u64)),
            Number::UInt => Some(NumberRule::integer(0, u32::MAX.into())),
            Number::Int64 => Some(NumberRule::integer(i64::MIN, i64::MAX as u64)),
            Number::UInt64 => Some(NumberRule::integer(0, u64::MAX)),
            Number::UChar => Some(NumberRule::integer(0, u8::MAX.into())),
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
    let mut pos = skip_multiline(bytes, start + 1);
    // `[]` and `[ ]` are the general path's (cheap) empty-list case; `[\n]` is an error.
    if byte_at(bytes, pos) == b']' {
        return None;
    }
    loop {
        pos = match (rule, arity) {
            (
                NumberRule::Integer {
                    negative_limit,
                    max,
                },
                0,
            ) => integer(bytes, pos, negative_limit, max)?,
            (NumberRule::Real, 0) => real(bytes, pos)?,
            _ => tuple(bytes, pos, rule, arity, |_, _| {})?,
        };
        pos = skip_inline(bytes, pos);
        if byte_at(bytes, pos) == b',' {
            pos = skip_multiline(bytes, pos + 1);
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

/// The numbers of one real tuple value (a vector or quaternion of `arity` <= 4 reals)
/// whose `(` is at `start`, as byte ranges, and the tuple's end; None to hand it to the
/// general path (the same shapes as inside [`check`]).
pub fn real_tuple(
    bytes: &[u8],
    start: usize,
    arity: usize,
) -> Option<([(usize, usize); 4], usize)> {
    if arity > 4 {
        return None;
    }
    let mut numbers = [(0, 0); 4];
    let mut count = 0;
    let end = tuple(bytes, start, NumberRule::Real, arity, |from, to| {
        numbers[count] = (from, to);
        count += 1;
    })?;
    Some((numbers, end))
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

/// Past the ASCII digits at `pos`.
#[inline(always)]
fn skip_digits(bytes: &[u8], mut pos: usize) -> usize {
    while byte_at(bytes, pos).is_ascii_digit() {
        pos += 1;
    }
    pos
}

/// `(` n numbers `)` at `pos`, with the padding and trailing comma a tuple allows; tells
/// `number_at` where each number starts and ends.
#[inline(always)]
fn tuple(
    bytes: &[u8],
    pos: usize,
    rule: NumberRule,
    arity: usize,
    mut number_at: impl FnMut(usize, usize),
) -> Option<usize> {
    if byte_at(bytes, pos) != b'(' {
        return None;
    }
    let mut pos = skip_multiline(bytes, pos + 1);
    for index in 0..arity {
        if index > 0 {
            pos = skip_inline(bytes, pos);
            if byte_at(bytes, pos) != b',' {
                return None;
            }
            pos = skip_multiline(bytes, pos + 1);
        }
        let number_start = pos;
        pos = match rule {
            NumberRule::Real => real(bytes, pos)?,
            NumberRule::Integer {
                negative_limit,
                max,
            } => integer(bytes, pos, negative_limit, max)?,
        };
        number_at(number_start, pos);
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
/// exponent, within `[-negative_limit, max]`.
#[inline(always)]
fn integer(bytes: &[u8], pos: usize, negative_limit: u64, max: u64) -> Option<usize> {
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
        negative_limit
    } else {
        max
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
