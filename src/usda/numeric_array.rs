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
    let mut scanner = Scanner { bytes, pos: start };
    if !scanner.eat(b'[') {
        return None;
    }
    scanner.skip_multiline();
    // `[]` and `[ ]` are the general path's (cheap) empty-list case; `[\n]` is an error.
    if scanner.peek() == b']' {
        return None;
    }
    loop {
        if arity == 0 {
            scanner.number(rule)?;
        } else {
            scanner.tuple(rule, arity)?;
        }
        scanner.skip_inline();
        if scanner.eat(b',') {
            scanner.skip_multiline();
            if scanner.eat(b']') {
                return Some(scanner.pos);
            }
            continue;
        }
        // No separator: only line ends may come before the closing bracket.
        scanner.skip_multiline();
        return scanner.eat(b']').then_some(scanner.pos);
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
    let mut scanner = Scanner { bytes, pos: start };
    scanner.tuple_with(NumberRule::Real, arity, |from, to| {
        numbers[count] = (from, to);
        count += 1;
    })?;
    Some((numbers, scanner.pos))
}

/// A position in the text; reading past the end yields 0, which no rule accepts.
struct Scanner<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Scanner<'_> {
    #[inline(always)]
    fn peek(&self) -> u8 {
        self.bytes.get(self.pos).copied().unwrap_or(0)
    }

    #[inline(always)]
    fn eat(&mut self, byte: u8) -> bool {
        let found = self.peek() == byte;
        self.pos += usize::from(found);
        found
    }

    /// Spaces and tabs (InlinePadding without comments).
    #[inline(always)]
    fn skip_inline(&mut self) {
        while matches!(self.peek(), b' ' | b'\t') {
            self.pos += 1;
        }
    }

    /// Spaces, tabs and line ends (MultilinePadding without comments).
    #[inline(always)]
    fn skip_multiline(&mut self) {
        while matches!(self.peek(), b' ' | b'\t' | b'\n' | b'\r') {
            self.pos += 1;
        }
    }

    #[inline(always)]
    fn digits(&mut self) -> usize {
        let run = self.bytes[self.pos.min(self.bytes.len())..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count();
        self.pos += run;
        run
    }

    /// `(` n numbers `)`, with the padding and trailing comma a tuple allows.
    #[inline(always)]
    fn tuple(&mut self, rule: NumberRule, arity: usize) -> Option<()> {
        self.tuple_with(rule, arity, |_, _| {})
    }

    /// [`Self::tuple`], telling `number_at` where each number starts and ends.
    #[inline(always)]
    fn tuple_with(
        &mut self,
        rule: NumberRule,
        arity: usize,
        mut number_at: impl FnMut(usize, usize),
    ) -> Option<()> {
        if !self.eat(b'(') {
            return None;
        }
        self.skip_multiline();
        for index in 0..arity {
            if index > 0 {
                self.skip_inline();
                if !self.eat(b',') {
                    return None;
                }
                self.skip_multiline();
            }
            let number_start = self.pos;
            self.number(rule)?;
            number_at(number_start, self.pos);
        }
        // An optional trailing comma, then padding up to the closing parenthesis.
        self.skip_inline();
        self.eat(b',');
        self.skip_multiline();
        self.eat(b')').then_some(())
    }

    /// One number literal valid for `rule`. What follows it is the caller's to check.
    #[inline(always)]
    fn number(&mut self, rule: NumberRule) -> Option<()> {
        match rule {
            NumberRule::Real => self.real(),
            NumberRule::Integer {
                negative_limit,
                max,
            } => self.integer(negative_limit, max),
        }
    }

    /// The number grammar: `-`? (Digits (`.` Digits?)? | `.` Digits) Exponent?, or `inf`,
    /// `-inf`, `nan`. `-nan` and the committed errors (`1e`, `.`) are not accepted.
    fn real(&mut self) -> Option<()> {
        let negative = self.eat(b'-');
        match self.peek() {
            b'i' => return self.word(b"inf"),
            b'n' if !negative => return self.word(b"nan"),
            _ => {}
        }
        let integer_digits = self.digits();
        if self.eat(b'.') {
            let fraction_digits = self.digits();
            if integer_digits == 0 && fraction_digits == 0 {
                return None;
            }
        } else if integer_digits == 0 {
            return None;
        }
        if matches!(self.peek(), b'e' | b'E') {
            self.pos += 1;
            if matches!(self.peek(), b'+' | b'-') {
                self.pos += 1;
            }
            if self.digits() == 0 {
                return None;
            }
        }
        Some(())
    }

    /// A keyword number (`inf`, `nan`). An identifier character after it would make it an
    /// identifier; that byte is not a separator, so the caller hands off there anyway.
    fn word(&mut self, word: &[u8]) -> Option<()> {
        let end = self.pos + word.len();
        (self.bytes.get(self.pos..end) == Some(word)).then(|| self.pos = end)
    }

    /// `-`? Digits, not followed by a fraction or exponent, within the range.
    #[inline(always)]
    fn integer(&mut self, negative_limit: u64, max: u64) -> Option<()> {
        let negative = self.eat(b'-');
        let from = self.pos;
        let count = self.digits();
        if count == 0 || count > MAX_INTEGER_DIGITS || matches!(self.peek(), b'.' | b'e' | b'E') {
            return None;
        }
        let magnitude = self.bytes[from..self.pos]
            .iter()
            .fold(0u64, |value, digit| value * 10 + u64::from(digit - b'0'));
        // `-0` is the real -0.0 to usd-core's lexer, which truncates to 0 for every type.
        let limit = if negative && magnitude != 0 {
            negative_limit
        } else {
            max
        };
        (magnitude <= limit).then_some(())
    }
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
        // A small linear congruential generator: deterministic, no dependency.
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = |bound: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 33) as usize) % bound
        };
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
