//! Text forms of predicate argument values, as usd-core writes and reads them.

/// Formats a double as `TfStringify(double)` does: the shortest digits that
/// round-trip (f64, the width usd-core parses arguments at), in fixed
/// notation when the decimal exponent is in [-6, 15), else `1.5e-7` style.
pub(super) fn format_double(value: f64) -> String {
    if value.is_nan() {
        return "nan".to_owned();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.to_owned();
    }
    // `{:e}` yields the shortest round-trip digits: "-1.2345e17", "0e0".
    let scientific = format!("{value:e}");
    let (mantissa, exponent) = scientific.split_once('e').unwrap_or((&scientific, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(rest) => ("-", rest),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let mut out = String::from(sign);
    if (-6..15).contains(&exponent) {
        let point = exponent + 1;
        if point <= 0 {
            out.push_str("0.");
            out.extend(std::iter::repeat_n('0', point.unsigned_abs() as usize));
            out.push_str(&digits);
        } else {
            let point = point as usize;
            if digits.len() <= point {
                out.push_str(&digits);
                out.extend(std::iter::repeat_n('0', point - digits.len()));
            } else {
                out.push_str(&digits[..point]);
                out.push('.');
                out.push_str(&digits[point..]);
            }
        }
    } else {
        out.push_str(&digits[..1]);
        if digits.len() > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        out.push('e');
        out.push_str(&exponent.to_string());
    }
    out
}

/// Quotes a string as `Sdf_FileIOUtility::Quote` does: double quotes unless
/// the text has `"` and no `'`; triple quotes when it has a line break.
pub(super) fn quote(text: &str) -> String {
    let quote = if text.contains('"') && !text.contains('\'') {
        '\''
    } else {
        '"'
    };
    let triple = text.contains('\n');
    let mut out = String::new();
    let delimiter: String = std::iter::repeat_n(quote, if triple { 3 } else { 1 }).collect();
    out.push_str(&delimiter);
    for c in text.chars() {
        match c {
            '\n' => out.push('\n'),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\\' => out.push_str("\\\\"),
            c if c == quote => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                out.push_str(&format!("\\x{:02x}", c as u32));
            }
            c => out.push(c),
        }
    }
    out.push_str(&delimiter);
    out
}

/// Evaluates backslash escapes as `Sdf_EvalQuotedString` does (after the
/// caller trimmed any quotes): `\n`-style letters, `\xHH`, octal `\NNN`,
/// and any other escaped character standing for itself. A NUL ends the
/// text, as it ends usd-core's C string.
pub(super) fn unescape(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        let Some(escaped) = chars.next() else {
            break;
        };
        let decoded = match escaped {
            'a' => '\x07',
            'b' => '\x08',
            'f' => '\x0c',
            'n' => '\n',
            'r' => '\r',
            't' => '\t',
            'v' => '\x0b',
            'x' => {
                let mut code = 0u32;
                for _ in 0..2 {
                    match chars.peek().and_then(|d| d.to_digit(16)) {
                        Some(digit) => {
                            code = code * 16 + digit;
                            chars.next();
                        }
                        None => break,
                    }
                }
                char::from_u32(code).unwrap_or('\0')
            }
            '0'..='7' => {
                let mut code = escaped.to_digit(8).unwrap_or(0);
                for _ in 0..2 {
                    match chars.peek().and_then(|d| d.to_digit(8)) {
                        Some(digit) => {
                            code = code * 8 + digit;
                            chars.next();
                        }
                        None => break,
                    }
                }
                char::from_u32(code & 0xff).unwrap_or('\0')
            }
            other => other,
        };
        if decoded == '\0' {
            break;
        }
        out.push(decoded);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_switch_to_exponent_outside_the_fixed_range() {
        assert_eq!(format_double(1e14), "100000000000000");
        assert_eq!(format_double(1e15), "1e15");
        assert_eq!(format_double(1e-6), "0.000001");
        assert_eq!(format_double(1.5e-7), "1.5e-7");
        assert_eq!(format_double(-0.0), "-0");
        assert_eq!(format_double(0.0), "0");
        assert_eq!(format_double(5e-324), "5e-324");
        assert_eq!(format_double(f64::MAX), "1.7976931348623157e308");
        assert_eq!(format_double(f64::NEG_INFINITY), "-inf");
        assert_eq!(format_double(123456.7), "123456.7");
    }

    #[test]
    fn quoting_picks_the_quote_the_text_lacks() {
        assert_eq!(quote("a\"b"), "'a\"b'");
        assert_eq!(quote("a'b"), "\"a'b\"");
        assert_eq!(quote("a\"b'c"), "\"a\\\"b'c\"");
        assert_eq!(quote("x\ny"), "\"\"\"x\ny\"\"\"");
        assert_eq!(quote("\x08\t"), "\"\\x08\\t\"");
        assert_eq!(quote(""), "\"\"");
    }

    #[test]
    fn escapes_decode_like_sdf() {
        assert_eq!(unescape("a\\qb"), "aqb");
        assert_eq!(unescape("a\\x41b"), "aAb");
        assert_eq!(unescape("a\\101b"), "aAb");
        assert_eq!(unescape("a\\"), "a");
        assert_eq!(unescape("\\a\\v\\0z"), "\x07\x0b");
    }
}
