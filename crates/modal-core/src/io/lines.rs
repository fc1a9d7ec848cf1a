//! The one streaming line reader of the text formats (UFF, CSV, Nastran,
//! CalculiX): it counts lines (1-based) and reuses one buffer.

use std::borrow::Cow;
use std::io::BufRead;

use super::IoError;

/// Reads `\n`-terminated lines (a trailing `\r` is dropped) from a `BufRead`
/// without holding more than one line in memory.
pub(crate) struct Lines<R> {
    inner: R,
    buf: Vec<u8>,
    line: usize,
    bytes: u64,
    unterminated: bool,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(inner: R) -> Self {
        Self {
            inner,
            buf: Vec::with_capacity(256),
            line: 0,
            bytes: 0,
            unterminated: false,
        }
    }

    /// Number of the line last returned (0 before the first).
    pub(crate) fn line_no(&self) -> usize {
        self.line
    }

    /// Number of bytes read so far (line ends included).
    pub(crate) fn bytes_read(&self) -> u64 {
        self.bytes
    }

    /// Whether the line last returned ended the file without a line end
    /// (`\n`): the mark of a file cut short, as every writer ends its lines.
    pub(crate) fn unterminated(&self) -> bool {
        self.unterminated
    }

    /// The next line, without its end-of-line bytes; `None` at end of file.
    /// A read failure is an [`IoError::Io`] of the same kind whose message
    /// names the last line read.
    pub(crate) fn next_line(&mut self) -> Result<Option<&[u8]>, IoError> {
        self.buf.clear();
        let n = self
            .inner
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| std::io::Error::new(e.kind(), format!("read error after line {}: {e}", self.line)))?;
        if n == 0 {
            return Ok(None);
        }
        self.line += 1;
        self.bytes += n as u64;
        self.unterminated = self.buf.last() != Some(&b'\n');
        if !self.unterminated {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        Ok(Some(&self.buf))
    }

    /// The next line as text (invalid UTF-8 becomes U+FFFD), without any
    /// trailing `\r`; `None` at end of file.
    pub(crate) fn next_text(&mut self) -> Result<Option<Cow<'_, str>>, IoError> {
        let Some(mut l) = self.next_line()? else {
            return Ok(None);
        };
        while let [rest @ .., b'\r'] = l {
            l = rest;
        }
        Ok(Some(String::from_utf8_lossy(l)))
    }
}

/// Characters `from..to` (0-based byte columns, end exclusive) of `s`, clipped
/// to its length; empty if out of range or not at character boundaries.
pub(crate) fn cols(s: &str, from: usize, to: usize) -> &str {
    let to = to.min(s.len());
    if from >= to || !s.is_char_boundary(from) || !s.is_char_boundary(to) {
        return "";
    }
    &s[from..to]
}

/// True for a UFF dataset delimiter: `    -1` in columns 1-6 and nothing but
/// blanks after it. A line that merely contains `-1` is not one.
pub(crate) fn is_delimiter(line: &[u8]) -> bool {
    line.len() >= 6 && &line[..6] == b"    -1" && line[6..].iter().all(|b| b.is_ascii_whitespace())
}

/// True for a line of blanks only.
pub(crate) fn is_blank(line: &[u8]) -> bool {
    line.iter().all(|b| b.is_ascii_whitespace())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_counted_and_trimmed() {
        let mut l = Lines::new(&b"a\r\nbb\n\nc"[..]);
        assert_eq!(l.next_line().unwrap(), Some(&b"a"[..]));
        assert_eq!(l.next_line().unwrap(), Some(&b"bb"[..]));
        assert_eq!(l.next_line().unwrap(), Some(&b""[..]));
        assert_eq!(l.next_line().unwrap(), Some(&b"c"[..]));
        assert_eq!(l.line_no(), 4);
        assert_eq!(l.bytes_read(), 8);
        assert_eq!(l.next_line().unwrap(), None);
        let mut t = Lines::new(&b"x\r\r\n\xffy"[..]);
        assert_eq!(t.next_text().unwrap().as_deref(), Some("x"));
        assert_eq!(t.next_text().unwrap().as_deref(), Some("\u{fffd}y"));
        assert_eq!(t.line_no(), 2);
        assert_eq!(cols("abc", 1, 10), "bc");
        assert_eq!(cols("abc", 5, 10), "");
    }

    #[test]
    fn only_a_lone_minus_one_delimits() {
        assert!(is_delimiter(b"    -1"));
        assert!(is_delimiter(b"    -1      "));
        assert!(!is_delimiter(b"          13     7    -1           0"));
        assert!(!is_delimiter(b"   -1"));
        assert!(!is_delimiter(b"    -10"));
    }
}
