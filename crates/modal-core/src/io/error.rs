//! The one error type of every reader and writer ([`IoError`]), and the
//! shortening of file text for its messages.
//!
//! Every error that comes from the file carries the 1-based line number (or
//! the array, for NPZ) and says what was expected there.

use crate::model::ModelError;

/// Why a file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system failed to read or write. A failure in the middle
    /// of a text file names the last line read in its message.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    /// A line holds something other than what the format requires there.
    #[error("line {line}: expected {expected}, found {found}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What the format requires here.
        expected: String,
        /// What the file holds (shortened and quoted, or a phrase such as
        /// `end of file`).
        found: String,
    },
    /// The file ended before something the file itself announced.
    #[error("file ends at line {line}: expected {expected}")]
    Truncated {
        /// Last line of the file.
        line: usize,
        /// What was still due.
        expected: String,
    },
    /// Values that parse but are inconsistent: NaN, a node twice, a mode
    /// missing, a different node or DOF set in one mode.
    #[error("line {line}: {message}")]
    Invalid {
        /// 1-based line number of the offending record.
        line: usize,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// The eigenvalues are not normal modes (buckling, complex modes).
    #[error("line {line}: not a real normal-modes result: {reason}")]
    NotNormalModes {
        /// Line that shows it.
        line: usize,
        /// Why.
        reason: String,
    },
    /// No real normal modes in the file.
    #[error("no real normal modes found in {lines} lines: expected {expected}")]
    NoModes {
        /// Number of lines read.
        lines: usize,
        /// What the reader looked for.
        expected: String,
    },
    /// An array of a binary file (NPZ) has the wrong type, shape or content.
    #[error("array {array}: expected {expected}, found {found}")]
    Array {
        /// The array (NPZ entry) name.
        array: String,
        /// What the format requires.
        expected: String,
        /// What the file holds.
        found: String,
    },
    /// The file parsed, but its data do not make a valid modal model.
    #[error("invalid modal data: {0}")]
    Model(#[from] ModelError),
    /// Strict reading ([`ReadReport::strict`](super::ReadReport::strict)):
    /// the file holds fewer records than its own structure implies.
    #[error("incomplete file (strict reading): {what}")]
    Incomplete {
        /// What is missing, with its line.
        what: String,
    },
    /// A format this build recognises but cannot read.
    #[error("{format:?} files are not supported here: {reason}")]
    Unsupported {
        /// The detected format.
        format: super::Format,
        /// Why, and what to do instead.
        reason: String,
    },
}

/// Every read error is the input's: a missing or unreadable file, or one
/// that is not what it claims to be (Python maps `Io` to `OSError`).
impl crate::error::Classify for IoError {
    fn kind(&self) -> crate::error::ErrorKind {
        crate::error::ErrorKind::Input
    }
}

/// The name the FE-solver readers ([`nastran`](super::nastran),
/// [`calculix`](super::calculix)) gave their errors: the same type as
/// [`IoError`].
pub type FeReadError = IoError;

/// [`IoError::Parse`] at `line`.
pub(crate) fn perr(line: usize, expected: impl Into<String>, found: impl Into<String>) -> IoError {
    IoError::Parse {
        line,
        expected: expected.into(),
        found: found.into(),
    }
}

/// [`IoError::Parse`] at `line` whose `found` is file text, shortened to 57
/// characters (`...` after) and quoted: the FE readers' form.
pub(crate) fn syntax(line: usize, expected: impl Into<String>, found: &str) -> IoError {
    perr(line, expected, format!("{:?}", clip(found, 57)))
}

/// [`IoError::Invalid`] at `line`.
pub(crate) fn invalid(line: usize, message: impl Into<String>) -> IoError {
    IoError::Invalid {
        line,
        message: message.into(),
    }
}

/// `s` without trailing blanks, cut to `keep` characters plus `...` if it is
/// longer than 60.
fn clip(s: &str, keep: usize) -> String {
    let t = s.trim_end();
    if t.chars().count() > 60 {
        let mut out: String = t.chars().take(keep).collect();
        out.push_str("...");
        out
    } else {
        t.to_string()
    }
}

/// Shortens what a file holds for an error message (at most 60 characters,
/// non-printable bytes escaped).
pub(crate) fn show(bytes: &[u8]) -> String {
    let s = String::from_utf8_lossy(bytes);
    if s.trim_end().is_empty() {
        return "an empty line".to_string();
    }
    format!("{:?}", clip(&s, 60))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shown_text_is_short() {
        assert_eq!(show(b"   "), "an empty line");
        assert_eq!(show(b"abc  "), "\"abc\"");
        assert!(show(&[b'x'; 200]).len() < 70);
        let long = "y".repeat(80);
        match syntax(3, "z", &long) {
            IoError::Parse { line: 3, found, .. } => assert_eq!(found, format!("\"{}...\"", &long[..57])),
            other => panic!("{other:?}"),
        }
    }
}
