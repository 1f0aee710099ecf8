//! One finding of the JSON report as serde_json's compact text, written directly: the
//! same bytes `serde_json::to_writer` writes for [`Located`] (the tests hold it to that),
//! without the serializer's dozens of small writes per finding and its byte-by-byte
//! escaping, which were a tenth of a JSON report's CPU.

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

/// The keys of a finding's objects, each written with its quotes and colon.
#[derive(Clone, Copy)]
enum Key {
    Rule,
    Severity,
    Message,
    File,
    Line,
    Column,
    EndLine,
    EndColumn,
    Prim,
    Property,
    Labels,
    Help,
    Fix,
    Data,
    Applicability,
    Edits,
    Replacement,
}

impl Key {
    /// `"name":`, the comma before it left to the caller. Inlined with a constant key,
    /// a copy of a constant length: a few moves.
    #[inline(always)]
    fn text(self) -> &'static [u8] {
        match self {
            Key::Rule => b"\"rule\":",
            Key::Severity => b"\"severity\":",
            Key::Message => b"\"message\":",
            Key::File => b"\"file\":",
            Key::Line => b"\"line\":",
            Key::Column => b"\"column\":",
            Key::EndLine => b"\"end_line\":",
            Key::EndColumn => b"\"end_column\":",
            Key::Prim => b"\"prim\":",
            Key::Property => b"\"property\":",
            Key::Labels => b"\"labels\":",
            Key::Help => b"\"help\":",
            Key::Fix => b"\"fix\":",
            Key::Data => b"\"data\":",
            Key::Applicability => b"\"applicability\":",
            Key::Edits => b"\"edits\":",
            Key::Replacement => b"\"replacement\":",
        }
    }
}

/// Writes a finding as serde_json's compact text into `out`.
pub(super) struct FindingWriter<'w> {
    out: &'w mut Vec<u8>,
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

impl<'w> FindingWriter<'w> {
    pub(super) fn new(out: &'w mut Vec<u8>) -> Self {
        FindingWriter { out }
    }

    /// `"name":`, after a comma unless it is the first key of its object.
    #[inline(always)]
    fn key(&mut self, key: Key, first: bool) {
        if !first {
            self.out.push(b',');
        }
        self.out.extend_from_slice(key.text());
    }

    fn string(&mut self, text: &str) {
        write_string(self.out, text);
    }

    fn optional_string(&mut self, text: Option<&str>) {
        match text {
            Some(text) => self.string(text),
            None => self.out.extend_from_slice(b"null"),
        }
    }

    fn number(&mut self, n: u32) {
        write_number(self.out, n);
    }

    /// The file's name as a JSON string.
    fn file(&mut self, file: &Arc<Path>) {
        FILE_TEXT.with_borrow_mut(|cached| {
            let text = match cached {
                Some((known, text)) if Arc::ptr_eq(known, file) => text,
                _ => {
                    let mut text = Vec::new();
                    write_string(&mut text, &file.to_string_lossy());
                    &mut cached.insert((Arc::clone(file), text)).1
                }
            };
            self.out.extend_from_slice(text);
        });
    }

    /// The position's fields, first among the keys of their object.
    fn position(&mut self, position: &Position, first: bool) {
        self.key(Key::File, first);
        self.file(&position.file);
        for (key, value) in [
            (Key::Line, position.line),
            (Key::Column, position.column),
            (Key::EndLine, position.end_line),
            (Key::EndColumn, position.end_column),
        ] {
            self.key(key, false);
            self.number(value);
        }
    }

    /// An array of objects.
    fn objects<T>(&mut self, items: &[T], object: impl Fn(&mut Self, &T)) {
        self.out.push(b'[');
        for (i, item) in items.iter().enumerate() {
            if i > 0 {
                self.out.push(b',');
            }
            self.out.push(b'{');
            object(self, item);
            self.out.push(b'}');
        }
        self.out.push(b']');
    }

    fn label(&mut self, label: &LocatedLabel) {
        self.position(&label.position, true);
        self.key(Key::Message, false);
        self.string(&label.message);
    }

    fn edit(&mut self, edit: &LocatedEdit) {
        self.position(&edit.position, true);
        self.key(Key::Replacement, false);
        self.string(&edit.replacement);
    }

    /// The finding, its opening brace where the writer stands.
    pub(super) fn finding(&mut self, d: &Located) {
        self.out.push(b'{');
        self.key(Key::Rule, true);
        self.string(d.rule);
        self.key(Key::Severity, false);
        self.string(d.severity.as_str());
        self.key(Key::Message, false);
        self.string(&d.message);
        self.position(&d.position, false);
        self.key(Key::Prim, false);
        self.optional_string(d.prim.as_deref());
        self.key(Key::Property, false);
        self.optional_string(d.property.as_deref());
        self.key(Key::Labels, false);
        self.objects(&d.labels, |w, label| w.label(label));
        self.key(Key::Help, false);
        self.optional_string(d.help.as_deref());
        self.key(Key::Fix, false);
        match &d.fix {
            None => self.out.extend_from_slice(b"null"),
            Some(fix) => {
                self.out.push(b'{');
                self.key(Key::Applicability, true);
                self.string(fix.applicability.as_str());
                self.key(Key::Message, false);
                self.string(&fix.message);
                self.key(Key::Edits, false);
                self.objects(&fix.edits, |w, edit| w.edit(edit));
                self.out.push(b'}');
            }
        }
        self.key(Key::Data, false);
        match &d.data {
            None => self.out.extend_from_slice(b"null"),
            // Already serde_json's compact text.
            Some(data) => self.out.extend_from_slice(data.compact().as_bytes()),
        }
        self.out.push(b'}');
    }
}

/// A JSON string, escaped as serde_json escapes: `"`, `\` and control characters
/// (the short forms where JSON has one, else `\u00XX` in lowercase hex).
fn write_string(out: &mut Vec<u8>, text: &str) {
    out.push(b'"');
    let bytes = text.as_bytes();
    if !needs_escapes(bytes) {
        out.extend_from_slice(bytes);
        out.push(b'"');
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
        out.extend_from_slice(&bytes[plain..i]);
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
            out.extend_from_slice(&code);
        } else {
            out.extend_from_slice(short);
        }
    }
    out.extend_from_slice(&bytes[plain..]);
    out.push(b'"');
}

/// A decimal, two digits at a time (a report writes four per position).
fn write_number(out: &mut Vec<u8>, mut n: u32) {
    let mut digits = [0u8; 10];
    let len = n.checked_ilog10().map_or(1, |log| log as usize + 1);
    let mut at = len;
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
    // All ten bytes are copied, a few moves, and those past the number dropped.
    let end = out.len() + len;
    out.extend_from_slice(&digits);
    out.truncate(end);
}

/// Whether any byte needs an escape. Most texts need none: a test over 16 bytes at a time
/// without stopping early (which the compiler turns into vector instructions) says so at
/// a fraction of a byte-by-byte scan. The bytes past the last whole 16 are tested as the
/// last 16 (a short text padded with spaces), not one by one: that tail was most of the
/// scan of a 60-byte message.
fn needs_escapes(bytes: &[u8]) -> bool {
    let Some(last) = bytes.len().checked_sub(16) else {
        let mut padded = [b' '; 16];
        padded[..bytes.len()].copy_from_slice(bytes);
        return any_escaped(&padded);
    };
    // Loops, not `Iterator::any`, which the compiler left a call per text.
    for chunk in bytes.as_chunks::<16>().0 {
        if any_escaped(chunk) {
            return true;
        }
    }
    for chunk in bytes[last..].as_chunks::<16>().0 {
        if any_escaped(chunk) {
            return true;
        }
    }
    false
}

/// Whether any of 16 bytes needs an escape. Inlined: called as a function, the call
/// cost more than the test.
#[inline(always)]
fn any_escaped(chunk: &[u8; 16]) -> bool {
    chunk.iter().fold(false, |any, &byte| {
        any | (byte < 0x20) | (byte == b'"') | (byte == b'\\')
    })
}

#[cfg(test)]
mod tests {
    use super::{needs_escapes, write_number};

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
            write_number(&mut out, n);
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
