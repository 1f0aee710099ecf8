//! A byte cursor that reads lines (for the header) and delimited tokens (for the numbers),
//! tracking one-based line and byte column. `\n`, `\r\n` and a lone `\r` all end a line.

/// A run of non-delimiter bytes and where it starts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Token<'a> {
    pub text: &'a [u8],
    pub line: u32,
    pub column: u32,
}

pub(crate) struct Scanner<'a> {
    bytes: &'a [u8],
    position: usize,
    line: u32,
    line_start: usize,
    /// (line, column) just past the last token read: where a missing number was expected.
    last_token_end: (u32, u32),
}

/// LM-63 delimiters are spaces, commas and line ends; tabs and form feeds occur in practice.
fn is_delimiter(byte: u8) -> bool {
    matches!(byte, b' ' | b',' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

impl<'a> Scanner<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Scanner {
            bytes,
            position: 0,
            line: 1,
            line_start: 0,
            last_token_end: (1, 1),
        }
    }

    /// The current (line, column).
    pub fn location(&self) -> (u32, u32) {
        (self.line, self.column_of(self.position))
    }

    /// Where the last token ended, or the start of the data if none was read.
    pub fn last_token_end(&self) -> (u32, u32) {
        self.last_token_end
    }

    fn column_of(&self, offset: usize) -> u32 {
        u32::try_from(offset - self.line_start + 1).unwrap_or(u32::MAX)
    }

    /// Steps over one line end at the cursor, if there is one.
    fn skip_line_end(&mut self) -> bool {
        let width = match self.bytes.get(self.position..) {
            Some([b'\r', b'\n', ..]) => 2,
            Some([b'\r' | b'\n', ..]) => 1,
            _ => return false,
        };
        self.position += width;
        self.line = self.line.saturating_add(1);
        self.line_start = self.position;
        true
    }

    /// The next line without its terminator, and its line number; `None` at end of input.
    pub fn next_line(&mut self) -> Option<(&'a [u8], u32)> {
        if self.position >= self.bytes.len() {
            return None;
        }
        let start = self.position;
        let rest = &self.bytes[start..];
        let length = rest
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .unwrap_or(rest.len());
        let line = self.line;
        self.position += length;
        self.skip_line_end();
        Some((&rest[..length], line))
    }

    /// The next token, skipping delimiters; `None` at end of input.
    pub fn next_token(&mut self) -> Option<Token<'a>> {
        while let Some(&byte) = self.bytes.get(self.position) {
            if !is_delimiter(byte) {
                break;
            }
            if !self.skip_line_end() {
                self.position += 1;
            }
        }
        if self.position >= self.bytes.len() {
            return None;
        }
        let start = self.position;
        let length = self.bytes[start..]
            .iter()
            .position(|&b| is_delimiter(b))
            .unwrap_or(self.bytes.len() - start);
        self.position += length;
        let token = Token {
            text: &self.bytes[start..start + length],
            line: self.line,
            column: self.column_of(start),
        };
        self.last_token_end = (self.line, self.column_of(self.position));
        Some(token)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_end_at_lf_crlf_and_lone_cr() {
        let mut scanner = Scanner::new(b"a\r\nb\rc\nd");
        let lines: Vec<_> = std::iter::from_fn(|| scanner.next_line()).collect();
        assert_eq!(
            lines,
            vec![
                (&b"a"[..], 1),
                (&b"b"[..], 2),
                (&b"c"[..], 3),
                (&b"d"[..], 4)
            ]
        );
    }

    #[test]
    fn tokens_know_their_line_and_column_across_crlf_and_commas() {
        let mut scanner = Scanner::new(b"  1,2\r\n\r\n 3.5e1 ,x");
        let tokens: Vec<_> = std::iter::from_fn(|| scanner.next_token())
            .map(|t| {
                (
                    String::from_utf8_lossy(t.text).into_owned(),
                    t.line,
                    t.column,
                )
            })
            .collect();
        assert_eq!(
            tokens,
            vec![
                ("1".to_owned(), 1, 3),
                ("2".to_owned(), 1, 5),
                ("3.5e1".to_owned(), 3, 2),
                ("x".to_owned(), 3, 9)
            ]
        );
        assert_eq!(scanner.last_token_end(), (3, 10));
    }

    #[test]
    fn empty_and_delimiter_only_inputs_have_no_tokens() {
        assert!(Scanner::new(b"").next_token().is_none());
        assert!(Scanner::new(b" ,\r\n\t").next_token().is_none());
        assert!(Scanner::new(b"").next_line().is_none());
    }
}
