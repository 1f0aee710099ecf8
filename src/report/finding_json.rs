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

/// The keys of a finding's objects.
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
    const ALL: [Key; 17] = [
        Key::Rule,
        Key::Severity,
        Key::Message,
        Key::File,
        Key::Line,
        Key::Column,
        Key::EndLine,
        Key::EndColumn,
        Key::Prim,
        Key::Property,
        Key::Labels,
        Key::Help,
        Key::Fix,
        Key::Data,
        Key::Applicability,
        Key::Edits,
        Key::Replacement,
    ];

    fn name(self) -> &'static str {
        match self {
            Key::Rule => "rule",
            Key::Severity => "severity",
            Key::Message => "message",
            Key::File => "file",
            Key::Line => "line",
            Key::Column => "column",
            Key::EndLine => "end_line",
            Key::EndColumn => "end_column",
            Key::Prim => "prim",
            Key::Property => "property",
            Key::Labels => "labels",
            Key::Help => "help",
            Key::Fix => "fix",
            Key::Data => "data",
            Key::Applicability => "applicability",
            Key::Edits => "edits",
            Key::Replacement => "replacement",
        }
    }
}

/// Object levels of a finding below its first line: an edit's keys are the deepest.
const DEPTHS: usize = 5;

/// The formatting text of a report's findings, made once for the report's indentation:
/// each line break with its indentation, and each key on its own line with the comma
/// before it (the keys, 17 a finding, and their indentation were built byte by byte, a
/// third of the JSON writer's instructions). Each piece is also kept in a slot of
/// [`SLOT`] bytes: a copy of a fixed size is a few moves, where one of any size is a
/// call of `memcpy`, and a finding writes about 40 pieces.
pub(super) struct Layout {
    indent: Vec<u8>,
    /// The pieces: a line break at each depth, then each key at each depth, after a comma
    /// or first in its object.
    pieces: Vec<Vec<u8>>,
    /// The pieces padded to a slot each, when every one fits (the report indents its
    /// findings four spaces, and its longest piece is then 30 bytes).
    slots: Option<Vec<[u8; SLOT]>>,
}

/// See [`Layout`].
const SLOT: usize = 32;

impl Layout {
    pub(super) fn new(indent: &[u8]) -> Layout {
        let piece = |comma: bool, depth: usize, key: Option<Key>| {
            let mut text = Vec::new();
            if comma {
                text.push(b',');
            }
            text.push(b'\n');
            text.extend_from_slice(indent);
            text.resize(text.len() + 2 * depth, b' ');
            if let Some(key) = key {
                text.push(b'"');
                text.extend_from_slice(key.name().as_bytes());
                text.extend_from_slice(b"\": ");
            }
            text
        };
        let mut pieces: Vec<Vec<u8>> = (0..DEPTHS).map(|depth| piece(false, depth, None)).collect();
        for depth in 0..DEPTHS {
            for key in Key::ALL {
                for first in [false, true] {
                    pieces.push(piece(!first, depth, Some(key)));
                }
            }
        }
        let slots = pieces
            .iter()
            .map(|piece| {
                let mut slot = [b' '; SLOT];
                slot.get_mut(..piece.len())?.copy_from_slice(piece);
                Some(slot)
            })
            .collect();
        Layout {
            indent: indent.to_vec(),
            pieces,
            slots,
        }
    }
}

/// Writes pretty JSON into `out`, every line after the first indented as its layout says.
pub(super) struct PrettyWriter<'w> {
    out: &'w mut Vec<u8>,
    layout: &'w Layout,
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

impl<'w> PrettyWriter<'w> {
    pub(super) fn new(out: &'w mut Vec<u8>, layout: &'w Layout) -> Self {
        PrettyWriter { out, layout }
    }

    /// A line break, then the indentation of `depth` levels below the first line.
    fn line(&mut self, depth: usize) {
        if depth < DEPTHS {
            self.piece(depth);
            return;
        }
        // Deeper than a finding's own objects: inside its data.
        self.out.push(b'\n');
        self.out.extend_from_slice(&self.layout.indent);
        self.out.resize(self.out.len() + 2 * depth, b' ');
    }

    /// `"name": ` on a line of its own, `depth` levels in (after a comma unless it is the
    /// first key of its object). Inlined, as is `piece`: a finding writes 40 pieces.
    #[inline(always)]
    fn key(&mut self, depth: usize, key: Key, first: bool) {
        self.piece(DEPTHS + 2 * (depth * Key::ALL.len() + key as usize) + usize::from(first));
    }

    /// The layout's piece `at`.
    #[inline(always)]
    fn piece(&mut self, at: usize) {
        let layout = self.layout;
        let piece = &layout.pieces[at];
        match &layout.slots {
            Some(slots) => {
                let end = self.out.len() + piece.len();
                self.out.extend_from_slice(&slots[at]);
                self.out.truncate(end);
            }
            None => self.out.extend_from_slice(piece),
        }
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

    /// The position's fields, first among the keys of the object at `depth`.
    fn position(&mut self, depth: usize, position: &Position, first: bool) {
        self.key(depth, Key::File, first);
        self.file(&position.file);
        for (key, value) in [
            (Key::Line, position.line),
            (Key::Column, position.column),
            (Key::EndLine, position.end_line),
            (Key::EndColumn, position.end_column),
        ] {
            self.key(depth, key, false);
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
        self.key(depth, Key::Message, false);
        self.string(&label.message);
    }

    fn edit(&mut self, depth: usize, edit: &LocatedEdit) {
        self.position(depth, &edit.position, true);
        self.key(depth, Key::Replacement, false);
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
        self.key(1, Key::Rule, true);
        self.string(d.rule);
        self.key(1, Key::Severity, false);
        self.string(d.severity.as_str());
        self.key(1, Key::Message, false);
        self.string(&d.message);
        self.position(1, &d.position, false);
        self.key(1, Key::Prim, false);
        self.optional_string(d.prim.as_deref());
        self.key(1, Key::Property, false);
        self.optional_string(d.property.as_deref());
        self.key(1, Key::Labels, false);
        self.objects(1, &d.labels, |w, label| w.label(3, label));
        self.key(1, Key::Help, false);
        self.optional_string(d.help.as_deref());
        self.key(1, Key::Fix, false);
        match &d.fix {
            None => self.out.extend_from_slice(b"null"),
            Some(fix) => {
                self.out.push(b'{');
                self.key(2, Key::Applicability, true);
                self.string(fix.applicability.as_str());
                self.key(2, Key::Message, false);
                self.string(&fix.message);
                self.key(2, Key::Edits, false);
                self.objects(2, &fix.edits, |w, edit| w.edit(4, edit));
                self.line(1);
                self.out.push(b'}');
            }
        }
        self.key(1, Key::Data, false);
        match &d.data {
            None => self.out.extend_from_slice(b"null"),
            Some(data) => self.pretty(1, data.compact()),
        }
        self.line(0);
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
