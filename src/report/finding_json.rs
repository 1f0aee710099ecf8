//! One finding of the JSON report as serde_json's pretty text, written directly: the same
//! bytes `serde_json::to_writer_pretty` writes for [`Located`] (the tests hold it to that),
//! without the serializer's dozens of small writes per finding and its byte-by-byte
//! escaping, which were a tenth of a JSON report's CPU. The `data` numbers are serde_json's
//! compact text, re-indented.

use std::cell::RefCell;
use std::path::Path;
use std::sync::Arc;

use crate::check::{Located, LocatedEdit};
use crate::check::{LocatedLabel, Position};

thread_local! {
    /// The file last written and its text as a JSON string: the positions of a report
    /// share one `Arc` per file, and reading and escaping its name at each one was a
    /// third of a position's cost. The `Arc` kept here keeps its address from being
    /// reused by another file.
    static FILE_TEXT: RefCell<Option<(Arc<Path>, Vec<u8>)>> = const { RefCell::new(None) };
}

/// Writes pretty JSON into `out`, every line after the first indented by `indent`.
pub(super) struct PrettyWriter<'w> {
    out: &'w mut Vec<u8>,
    indent: &'w [u8],
    /// Whether `indent` is spaces only (the report's always is): then a comma, the line
    /// break and all of the indentation are one copy.
    spaces_only: bool,
}

/// "00" to "99".
const DIGIT_PAIRS: [u8; 200] = {
    let mut pairs = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        pairs[2 * i] = b'0' + (i / 10) as u8;
        pairs[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    pairs
};

/// Room for a key's comma, line break, indentation and quoted name: the report's longest,
/// a fix edit's `"replacement"` below the four spaces of a report element, takes 29.
const KEY_ROOM: usize = 48;

/// A comma, a line break and the longest indentation written in one copy.
const BREAK: &[u8; 34] = b",\n                                ";

impl<'w> PrettyWriter<'w> {
    pub(super) fn new(out: &'w mut Vec<u8>, indent: &'w [u8]) -> Self {
        let spaces_only = indent.iter().all(|&b| b == b' ');
        PrettyWriter {
            out,
            indent,
            spaces_only,
        }
    }

    /// A line break (after a comma when `comma`), then the indentation of `depth` levels
    /// below the first line. Inlined: a finding breaks two dozen lines.
    #[inline]
    fn break_line(&mut self, depth: usize, comma: bool) {
        let spaces = self.indent.len() + 2 * depth;
        if self.spaces_only && spaces <= BREAK.len() - 2 {
            self.out
                .extend_from_slice(&BREAK[usize::from(!comma)..2 + spaces]);
            return;
        }
        if comma {
            self.out.push(b',');
        }
        self.out.push(b'\n');
        self.out.extend_from_slice(self.indent);
        self.out.resize(self.out.len() + 2 * depth, b' ');
    }

    /// A line break, then the indentation of `depth` levels below the first line.
    fn line(&mut self, depth: usize) {
        self.break_line(depth, false);
    }

    /// `"name": ` on a line of its own (after a comma unless it is the first key); the
    /// names are the report's own and need no escapes. Inlined, every call's name is a
    /// constant: the comma, the break, the indentation and the name are put together in
    /// one buffer and appended in one copy, not four (the keys, 17 a finding, were a third
    /// of the JSON writer's instructions).
    #[inline(always)]
    fn key(&mut self, depth: usize, name: &str, first: bool) {
        let spaces = self.indent.len() + 2 * depth;
        let end = 2 + spaces + 1 + name.len() + 3;
        if self.spaces_only && end <= KEY_ROOM {
            let mut text = [b' '; KEY_ROOM];
            text[..2].copy_from_slice(b",\n");
            text[2 + spaces] = b'"';
            text[end - 3 - name.len()..end - 3].copy_from_slice(name.as_bytes());
            text[end - 3..end].copy_from_slice(b"\": ");
            self.out.extend_from_slice(&text[usize::from(first)..end]);
            return;
        }
        self.break_line(depth, !first);
        self.out.push(b'"');
        self.out.extend_from_slice(name.as_bytes());
        self.out.extend_from_slice(b"\": ");
    }

    /// A JSON string, escaped as serde_json escapes: `"`, `\` and control characters
    /// (the short forms where JSON has one, else `\u00XX` in lowercase hex).
    fn string(&mut self, text: &str) {
        self.out.push(b'"');
        let bytes = text.as_bytes();
        if !needs_escapes(bytes) {
            self.out.extend_from_slice(bytes);
            self.out.push(b'"');
            return;
        }
        let mut plain = 0;
        for (i, &byte) in bytes.iter().enumerate() {
            let short: &[u8] = match byte {
                b'"' => b"\\\"",
                b'\\' => b"\\\\",
                b'\n' => b"\\n",
                b'\r' => b"\\r",
                b'\t' => b"\\t",
                0x08 => b"\\b",
                0x0c => b"\\f",
                0x00..=0x1f => b"",
                _ => continue,
            };
            self.out.extend_from_slice(&bytes[plain..i]);
            plain = i + 1;
            if short.is_empty() {
                const HEX: &[u8; 16] = b"0123456789abcdef";
                let code = [
                    b'\\',
                    b'u',
                    b'0',
                    b'0',
                    HEX[usize::from(byte >> 4)],
                    HEX[usize::from(byte & 0xf)],
                ];
                self.out.extend_from_slice(&code);
            } else {
                self.out.extend_from_slice(short);
            }
        }
        self.out.extend_from_slice(&bytes[plain..]);
        self.out.push(b'"');
    }

    fn optional_string(&mut self, text: Option<&str>) {
        match text {
            Some(text) => self.string(text),
            None => self.out.extend_from_slice(b"null"),
        }
    }

    /// A decimal, two digits at a time (a report writes four per position).
    fn number(&mut self, mut n: u32) {
        let mut digits = [0u8; 10];
        let mut at = digits.len();
        while n >= 100 {
            let pair = 2 * (n % 100) as usize;
            n /= 100;
            at -= 2;
            digits[at..at + 2].copy_from_slice(&DIGIT_PAIRS[pair..pair + 2]);
        }
        if n >= 10 {
            at -= 2;
            let pair = 2 * n as usize;
            digits[at..at + 2].copy_from_slice(&DIGIT_PAIRS[pair..pair + 2]);
        } else {
            at -= 1;
            digits[at] = b'0' + n as u8;
        }
        self.out.extend_from_slice(&digits[at..]);
    }

    /// The file's name as a JSON string.
    fn file(&mut self, file: &Arc<Path>) {
        FILE_TEXT.with_borrow_mut(|cached| {
            let text = match cached {
                Some((known, text)) if Arc::ptr_eq(known, file) => text,
                _ => {
                    let mut text = Vec::new();
                    PrettyWriter::new(&mut text, b"").string(&file.to_string_lossy());
                    &mut cached.insert((Arc::clone(file), text)).1
                }
            };
            self.out.extend_from_slice(text);
        });
    }

    /// The position's fields, first among the keys of the object at `depth`.
    fn position(&mut self, depth: usize, position: &Position, first: bool) {
        self.key(depth, "file", first);
        self.file(&position.file);
        for (name, value) in [
            ("line", position.line),
            ("column", position.column),
            ("end_line", position.end_line),
            ("end_column", position.end_column),
        ] {
            self.key(depth, name, false);
            self.number(value);
        }
    }

    /// An array of objects whose opening bracket is at `depth`.
    fn objects<T>(&mut self, depth: usize, items: &[T], object: impl Fn(&mut Self, &T)) {
        if items.is_empty() {
            self.out.extend_from_slice(b"[]");
            return;
        }
        self.out.push(b'[');
        for (i, item) in items.iter().enumerate() {
            if i > 0 {
                self.out.push(b',');
            }
            self.line(depth + 1);
            self.out.push(b'{');
            object(self, item);
            self.line(depth + 1);
            self.out.push(b'}');
        }
        self.line(depth);
        self.out.push(b']');
    }

    fn label(&mut self, depth: usize, label: &LocatedLabel) {
        self.position(depth, &label.position, true);
        self.key(depth, "message", false);
        self.string(&label.message);
    }

    fn edit(&mut self, depth: usize, edit: &LocatedEdit) {
        self.position(depth, &edit.position, true);
        self.key(depth, "replacement", false);
        self.string(&edit.replacement);
    }

    /// Compact JSON as serde_json's pretty text, its first line where the writer stands
    /// and the rest `depth` levels in. Compact and pretty text hold the same tokens: only
    /// the breaks and indentation after `{`, `[` and `,`, before `}` and `]`, and the space
    /// after `:` differ (empty containers stay `{}` and `[]`), so parsing the value again
    /// to print it, 7,700 instructions per finding, is not needed.
    fn pretty(&mut self, depth: usize, compact: &str) {
        let bytes = compact.as_bytes();
        let mut depth = depth;
        let mut in_string = false;
        let mut plain = 0;
        let mut i = 0;
        while i < bytes.len() {
            let byte = bytes[i];
            if in_string {
                match byte {
                    b'\\' => i += 1,
                    b'"' => in_string = false,
                    _ => {}
                }
                i += 1;
                continue;
            }
            match byte {
                b'"' => in_string = true,
                b'{' | b'[' | b',' | b':' | b'}' | b']' => {
                    self.out.extend_from_slice(&bytes[plain..=i]);
                    plain = i + 1;
                    match byte {
                        b':' => self.out.push(b' '),
                        b',' => self.line(depth),
                        b'{' | b'[' if matches!(bytes.get(i + 1), Some(b'}' | b']')) => {
                            self.out.push(bytes[i + 1]);
                            plain = i + 2;
                            i += 1;
                        }
                        b'{' | b'[' => {
                            depth += 1;
                            self.line(depth);
                        }
                        _ => {
                            // The closing bracket goes on a line of its own.
                            self.out.pop();
                            depth -= 1;
                            self.line(depth);
                            self.out.push(byte);
                        }
                    }
                }
                _ => {}
            }
            i += 1;
        }
        self.out.extend_from_slice(&bytes[plain..]);
    }

    /// The finding, its opening brace where the writer stands.
    pub(super) fn finding(&mut self, d: &Located) {
        self.out.push(b'{');
        self.key(1, "rule", true);
        self.string(d.rule);
        self.key(1, "severity", false);
        self.string(d.severity.as_str());
        self.key(1, "message", false);
        self.string(&d.message);
        self.position(1, &d.position, false);
        self.key(1, "prim", false);
        self.optional_string(d.prim.as_deref());
        self.key(1, "property", false);
        self.optional_string(d.property.as_deref());
        self.key(1, "labels", false);
        self.objects(1, &d.labels, |w, label| w.label(3, label));
        self.key(1, "help", false);
        self.optional_string(d.help.as_deref());
        self.key(1, "fix", false);
        match &d.fix {
            None => self.out.extend_from_slice(b"null"),
            Some(fix) => {
                self.out.push(b'{');
                self.key(2, "applicability", true);
                self.string(fix.applicability.as_str());
                self.key(2, "message", false);
                self.string(&fix.message);
                self.key(2, "edits", false);
                self.objects(2, &fix.edits, |w, edit| w.edit(4, edit));
                self.line(1);
                self.out.push(b'}');
            }
        }
        self.key(1, "data", false);
        match &d.data {
            None => self.out.extend_from_slice(b"null"),
            Some(data) => self.pretty(1, data.compact()),
        }
        self.line(0);
        self.out.push(b'}');
    }
}

/// Whether any byte needs an escape. Most texts need none: a test over 16 bytes at a time
/// without stopping early (which the compiler turns into vector instructions) says so at
/// a fraction of a byte-by-byte scan. The bytes past the last whole 16 are tested as the
/// last 16 (a short text padded with spaces), not one by one: that tail was most of the
/// scan of a 60-byte message.
fn needs_escapes(bytes: &[u8]) -> bool {
    let escaped = |byte: u8| byte < 0x20 || byte == b'"' || byte == b'\\';
    let any = |chunk: &[u8; 16]| chunk.iter().fold(false, |any, &byte| any | escaped(byte));
    let Some(last) = bytes.len().checked_sub(16) else {
        let mut padded = [b' '; 16];
        padded[..bytes.len()].copy_from_slice(bytes);
        return any(&padded);
    };
    let whole = bytes
        .chunks_exact(16)
        .any(|chunk| <&[u8; 16]>::try_from(chunk).is_ok_and(any));
    whole || <&[u8; 16]>::try_from(&bytes[last..]).is_ok_and(any)
}

#[cfg(test)]
mod tests {
    use super::{PrettyWriter, needs_escapes};

    #[test]
    fn numbers_are_written_in_decimal() {
        let mut state = 1u32;
        let mut numbers = vec![0, 1, 9, 10, 99, 100, 101, 1000, 10_010, u32::MAX];
        for _ in 0..10_000 {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            numbers.push(state >> (state % 32));
        }
        for n in numbers {
            let mut out = Vec::new();
            PrettyWriter::new(&mut out, b"").number(n);
            assert_eq!(String::from_utf8(out).unwrap(), n.to_string());
        }
    }

    #[test]
    fn escapes_are_found_wherever_they_fall() {
        let escaped = |byte: u8| byte < 0x20 || byte == b'"' || byte == b'\\';
        assert!(!needs_escapes(b""));
        // Every length around one and two chunks, every place, every byte.
        for len in 1..40 {
            for at in 0..len {
                for byte in 0..=255u8 {
                    let mut text = vec![b'a'; len];
                    text[at] = byte;
                    assert_eq!(needs_escapes(&text), escaped(byte), "{len} {at} {byte}");
                }
            }
        }
    }
}
