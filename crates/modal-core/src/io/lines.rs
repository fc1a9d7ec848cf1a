//! A streaming line reader that counts lines (1-based) and reuses one buffer.

use std::io::BufRead;

use super::IoError;

/// Reads `\n`-terminated lines (a trailing `\r` is dropped) from a `BufRead`
/// without holding more than one line in memory.
pub(crate) struct Lines<R> {
    inner: R,
    buf: Vec<u8>,
    line: usize,
    bytes: u64,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(inner: R) -> Self {
        Self {
            inner,
            buf: Vec::with_capacity(256),
            line: 0,
            bytes: 0,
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

    /// The next line, without its end-of-line bytes; `None` at end of file.
    pub(crate) fn next_line(&mut self) -> Result<Option<&[u8]>, IoError> {
        self.buf.clear();
        let n = self.inner.read_until(b'\n', &mut self.buf)?;
        if n == 0 {
            return Ok(None);
        }
        self.line += 1;
        self.bytes += n as u64;
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        Ok(Some(&self.buf))
    }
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
