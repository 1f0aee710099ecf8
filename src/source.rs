//! Byte spans into a layer's text, and their line / column form.

use serde::Serialize;

/// A half-open byte range `[start, end)` into one layer's text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Self {
        Span {
            start: start as u32,
            end: end as u32,
        }
    }

    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }

    pub fn len(self) -> usize {
        (self.end - self.start) as usize
    }

    pub fn is_empty(self) -> bool {
        self.end == self.start
    }

    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
}

/// One-based line and column (column counted in Unicode scalar values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LineCol {
    pub line: u32,
    pub column: u32,
}

/// Maps byte offsets to lines and columns; built once per layer, on demand.
#[derive(Clone, Debug)]
pub struct LineIndex {
    line_starts: Vec<u32>,
    /// For each block of [`BLOCK_BYTES`] of text, the line its first byte is on (0-based):
    /// a lookup searches only the lines of its block, which stay in the cache. A binary
    /// search of a 100 MB layer's 2.7 M line starts missed the cache at most of its 21
    /// steps, for each of the 10^5 findings located.
    block_lines: Vec<u32>,
    /// An ASCII text's columns are byte distances: no counting of chars along a line,
    /// which made many findings on one long line quadratic.
    ascii: bool,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let parts = if text.len() < PARALLEL_INDEX_BYTES {
            1
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        };
        let line_starts = line_starts_in_parts(text.as_bytes(), parts);
        LineIndex {
            block_lines: block_lines(&line_starts, text.len()),
            line_starts,
            ascii: text.is_ascii(),
        }
    }

    pub fn line_col(&self, text: &str, offset: u32) -> LineCol {
        self.on_line(text, offset, self.line_of(offset))
    }

    /// The line and column of `span`'s start and of its end (at the start, if it ends
    /// before it). Most spans end on the line they start on: the next line's start, in
    /// the cache beside the first's, says so without a second search.
    pub fn span_line_cols(&self, text: &str, span: Span) -> (LineCol, LineCol) {
        let start_line = self.line_of(span.start);
        let end = span.end.max(span.start);
        let end_line = match self.line_starts.get(start_line + 1) {
            Some(&next) if end >= next => self.line_of(end),
            _ => start_line,
        };
        (
            self.on_line(text, span.start, start_line),
            self.on_line(text, end, end_line),
        )
    }

    /// The line and column of byte `offset`, on 0-based `line`. An ASCII text is not
    /// read: its column is a byte distance (reading it was a cache miss a lookup in a
    /// large layer).
    fn on_line(&self, text: &str, offset: u32, line: usize) -> LineCol {
        let start = self.line_starts[line] as usize;
        let end = (offset as usize).min(text.len());
        let bytes = end.saturating_sub(start);
        let column = if self.ascii {
            bytes
        } else {
            text.get(start..end)
                .map_or(bytes, |prefix| prefix.chars().count())
        };
        LineCol {
            line: line as u32 + 1,
            column: column as u32 + 1,
        }
    }
}

impl LineIndex {
    /// The 0-based line of byte `offset` (the last line for offsets past the end).
    fn line_of(&self, offset: u32) -> usize {
        let block = (offset / BLOCK_BYTES) as usize;
        let (first, last) = match self.block_lines.get(block) {
            Some(&first) => (
                first as usize,
                self.block_lines
                    .get(block + 1)
                    .map_or(self.line_starts.len() - 1, |&next| next as usize),
            ),
            None => (self.line_starts.len() - 1, self.line_starts.len() - 1),
        };
        // The line is one of the block's: the last whose start is at or before `offset`.
        first + self.line_starts[first + 1..=last].partition_point(|&start| start <= offset)
    }
}

/// The bytes of text per entry of [`LineIndex`]'s block table: about 80 lines of layer
/// text, 320 bytes of line starts to search.
const BLOCK_BYTES: u32 = 4096;

/// The line (0-based) at the first byte of each [`BLOCK_BYTES`] block of a `len`-byte text
/// whose lines start at `line_starts`.
fn block_lines(line_starts: &[u32], len: usize) -> Vec<u32> {
    let blocks = len / BLOCK_BYTES as usize + 1;
    let mut lines = Vec::with_capacity(blocks);
    let mut line = 0;
    for block in 0..blocks {
        let block_start = block as u64 * u64::from(BLOCK_BYTES);
        while line_starts
            .get(line + 1)
            .is_some_and(|&next| u64::from(next) <= block_start)
        {
            line += 1;
        }
        lines.push(line as u32);
    }
    lines
}

/// Files this large are read in pieces on every core: reading 100 MB is 0.1 s of page
/// faults and copying on one core, before any parsing can start.
const PARALLEL_READ_BYTES: u64 = 8 << 20;

/// The whole content of `path`, as [`std::fs::read`] gives it. A large file is read in
/// one piece per core into one buffer, each piece on its own thread, so the fresh pages are
/// faulted in (zeroed by the kernel) and filled in parallel.
#[cfg(unix)]
pub fn read_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::{Read, Seek};
    let mut file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let Ok(size) = usize::try_from(len) else {
        return std::fs::read(path);
    };
    if len < PARALLEL_READ_BYTES || threads < 2 {
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)?;
        return Ok(bytes);
    }
    let Ok(mut bytes) = read_in_pieces(&file, size, threads) else {
        // The file shrank, or a piece failed: read it again the plain way, which reports
        // the error or gives the bytes as they are now.
        return std::fs::read(path);
    };
    // Bytes the file gained since its length was taken come too, as `fs::read` would.
    file.seek(std::io::SeekFrom::Start(len))?;
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// The first `len` bytes of `file`, read in `parts` pieces on as many threads.
#[cfg(unix)]
fn read_in_pieces(file: &std::fs::File, len: usize, parts: usize) -> std::io::Result<Vec<u8>> {
    use std::os::unix::fs::FileExt;
    let mut bytes = vec![0u8; len];
    let piece = len.div_ceil(parts.max(1)).max(1);
    std::thread::scope(|scope| {
        let mut pieces = bytes.chunks_mut(piece).enumerate();
        let first = pieces.next();
        let workers: Vec<_> = pieces
            .map(|(k, part)| scope.spawn(move || file.read_exact_at(part, (k * piece) as u64)))
            .collect();
        let mut result = first.map_or(Ok(()), |(_, part)| file.read_exact_at(part, 0));
        for worker in workers {
            let read = worker
                .join()
                .unwrap_or_else(|_| Err(std::io::Error::other("a read thread failed")));
            result = result.and(read);
        }
        result
    })?;
    Ok(bytes)
}

/// [`std::fs::read`]: positioned reads from several threads are a Unix interface.
#[cfg(not(unix))]
pub fn read_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    std::fs::read(path)
}

/// Texts this long have their lines found on every core: the index is built on the
/// serial path before findings are located (0.1 s for a 100 MB layer on one core).
const PARALLEL_INDEX_BYTES: usize = 8 << 20;

/// [`line_starts`] of `bytes` cut into `parts` pieces, each searched on a thread of its
/// own; the same offsets for any count.
fn line_starts_in_parts(bytes: &[u8], parts: usize) -> Vec<u32> {
    let piece = bytes.len().div_ceil(parts.max(1)).max(1);
    let mut starts = Vec::with_capacity(bytes.len() / 32 + 1);
    starts.push(0);
    std::thread::scope(|scope| {
        let workers: Vec<_> = bytes
            .chunks(piece)
            .enumerate()
            .skip(1)
            .map(|(k, part)| {
                let base = (k * piece) as u32;
                let search = move || line_starts(part, base);
                // Without a thread (the system is out of them) the piece is searched here.
                (
                    std::thread::Builder::new().spawn_scoped(scope, search).ok(),
                    part,
                    base,
                )
            })
            .collect();
        push_line_starts(&bytes[..piece.min(bytes.len())], 0, &mut starts);
        for (worker, part, base) in workers {
            match worker.and_then(|w| w.join().ok()) {
                Some(found) => starts.extend(found),
                None => push_line_starts(part, base, &mut starts),
            }
        }
    });
    starts
}

/// The offset (plus `base`) just past every newline of `bytes`.
fn line_starts(bytes: &[u8], base: u32) -> Vec<u32> {
    let mut starts = Vec::with_capacity(bytes.len() / 32 + 1);
    push_line_starts(bytes, base, &mut starts);
    starts
}

/// Pushes [`line_starts`]. memchr's iterator finds the newlines with a vector search that
/// is set up once: on a layer of short lines it costs what a test of each 16 bytes did,
/// and on the long lines of a mesh layer (megabytes of arrays) a third of it (7.5 M of a
/// 10 MB geometry layer's 111 M instructions were the tests).
fn push_line_starts(bytes: &[u8], base: u32, starts: &mut Vec<u32>) {
    starts.extend(memchr::memchr_iter(b'\n', bytes).map(|at| base + at as u32 + 1));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_starts_are_found_wherever_the_newlines_fall() {
        // Every byte value around newlines at every alignment and run length, plus the
        // bytes whose low seven bits equal a newline's (0x8a) or that carry (0x7f, 0xff).
        let mut text = Vec::new();
        for i in 0..600u32 {
            let byte = [b'\n', 0x8a, 0x7f, 0xff, 0x0b, 0x09, b'a', 0][(i * 7 % 11 % 8) as usize];
            text.extend(std::iter::repeat_n(byte, (i % 5) as usize + 1));
        }
        for start in 0..9 {
            let bytes = &text[start..];
            let expected: Vec<u32> = std::iter::once(0)
                .chain(
                    bytes
                        .iter()
                        .enumerate()
                        .filter(|&(_, &b)| b == b'\n')
                        .map(|(i, _)| i as u32 + 1),
                )
                .collect();
            // Pieces cut at every alignment.
            for parts in [1, 2, 3, 7, 64] {
                assert_eq!(
                    line_starts_in_parts(bytes, parts),
                    expected,
                    "text from byte {start} in {parts} parts"
                );
            }
        }
        // More pieces than bytes.
        assert_eq!(line_starts_in_parts(b"", 2), [0]);
        assert_eq!(line_starts_in_parts(b"a\n\nb\n", 9), [0, 2, 3, 5]);
    }

    #[test]
    fn a_file_read_in_pieces_is_the_file() {
        let dir = std::env::temp_dir().join(format!("luxlint-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // Bytes that differ at every offset, so a misplaced piece shows, in a length no
        // piece count below divides.
        let len = 10_007;
        let bytes: Vec<u8> = (0..len).map(|i| (i * 7 + i / 251) as u8).collect();
        let path = dir.join("layer");
        std::fs::write(&path, &bytes).unwrap();
        let file = std::fs::File::open(&path).unwrap();
        for parts in [1, 2, 3, 7, 64, len + 5] {
            assert!(
                read_in_pieces(&file, len, parts).unwrap() == bytes,
                "{parts} parts"
            );
        }
        // Past the end of the file is an error, which `read_file` answers by reading again.
        assert!(read_in_pieces(&file, len + 1, 2).is_err());
        // Large enough to be read in pieces.
        let big: Vec<u8> = bytes
            .iter()
            .cycle()
            .take(PARALLEL_READ_BYTES as usize + 13)
            .copied()
            .collect();
        std::fs::write(&path, &big).unwrap();
        assert!(read_file(&path).unwrap() == big);
        let missing = read_file(&dir.join("missing")).unwrap_err();
        assert_eq!(missing.kind(), std::io::ErrorKind::NotFound);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The block table only narrows the search: every offset, past the end included, gets
    /// the line a search of all line starts gives, for lines shorter and longer than a
    /// block and for blocks with no line start at all.
    #[test]
    fn lines_found_through_the_blocks_are_the_lines_of_a_full_search() {
        let mut text = String::new();
        for (i, len) in [0, 1, 5, 4095, 4096, 4097, 9000, 3, 0, 0, 12000, 40, 2]
            .iter()
            .cycle()
            .take(40)
            .enumerate()
        {
            text.push_str(&"x".repeat(*len));
            if i % 7 != 6 {
                text.push('\n');
            }
        }
        let index = LineIndex::new(&text);
        let starts: Vec<u32> = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i as u32 + 1))
            .collect();
        assert_eq!(index.line_starts, starts);
        for offset in (0..text.len() as u32 + 3 * BLOCK_BYTES).step_by(7) {
            let expected = match starts.binary_search(&offset) {
                Ok(i) => i,
                Err(i) => i - 1,
            };
            assert_eq!(index.line_of(offset), expected, "offset {offset}");
        }
    }

    /// A span's two ends are where each one alone is: spans within a line, across lines,
    /// ending at a line's first byte or past the text, and ending before they start, in
    /// ASCII text and in text with multi-byte characters.
    #[test]
    fn a_span_s_ends_are_where_each_alone_is() {
        for text in [
            "ab\n\ncd\nefgh\n\n",
            "a\u{e9}\n\ncd\u{e9}\u{e9}\nefgh\n\u{e9}",
        ] {
            let index = LineIndex::new(text);
            let past = text.len() as u32 + 2;
            for start in 0..past {
                for end in 0..past {
                    let alone = (
                        index.line_col(text, start),
                        index.line_col(text, end.max(start)),
                    );
                    let span = Span { start, end };
                    assert_eq!(index.span_line_cols(text, span), alone, "{text:?} {span:?}");
                }
            }
        }
    }

    #[test]
    fn line_and_column_are_one_based() {
        let text = "ab\ncdé\nf";
        let index = LineIndex::new(text);
        assert_eq!(index.line_col(text, 0), LineCol { line: 1, column: 1 });
        assert_eq!(index.line_col(text, 3), LineCol { line: 2, column: 1 });
        // 'é' is two bytes: the 'f' after the newline is line 3 column 1.
        assert_eq!(index.line_col(text, 8), LineCol { line: 3, column: 1 });
        assert_eq!(index.line_col(text, 7), LineCol { line: 2, column: 4 });
    }
}
