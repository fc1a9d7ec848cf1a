//! The error type and the local-system record shared by the FE-solver
//! readers ([`super::nastran`], [`super::calculix`]), and the line reader and
//! Fortran number parsing they use. They report in [`ReadReport`], as every
//! reader does.
//!
//! Every error that comes from the file carries the 1-based line number and
//! says what was expected there.

use super::ReadReport;
use crate::model::ModelError;
use std::io::BufRead;

/// What is wrong with an FE result file.
#[derive(Debug, thiserror::Error)]
pub enum FeReadError {
    /// The reader failed (the file could not be read past `line`).
    #[error("read error after line {line}: {source}")]
    Io {
        /// Last line read successfully.
        line: usize,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A line does not hold what the format puts there.
    #[error("line {line}: expected {expected}, found {found:?}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// What the format puts there.
        expected: String,
        /// The offending text (possibly shortened).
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
    /// The data read do not make a valid modal model.
    #[error("the modes read do not make a modal model: {0}")]
    Model(#[from] ModelError),
}

/// What a reader did with a grid whose vector components are given in a
/// local output coordinate system (Nastran GRID field CD != 0).
#[derive(Clone, Debug, PartialEq)]
pub enum CdHandling {
    /// The system is defined in the file (CORD2R chain): T1..T3 and R1..R3
    /// were rotated to the basic system.
    RotatedToBasic,
    /// The system cannot be resolved from the file: the grid was left out
    /// of the model so that local and global components never mix.
    Excluded {
        /// Why the system could not be resolved.
        reason: String,
    },
}

/// One grid with a local output coordinate system.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalCdGrid {
    /// Grid id.
    pub grid: u64,
    /// Output coordinate system id (CD).
    pub cd: u32,
    /// What the reader did about it.
    pub handling: CdHandling,
}

/// Notes the rigid-body modes (frequency below [`RIGID_BODY_HZ`](crate::model::RIGID_BODY_HZ))
/// of `modes` (mode numbers) with `freqs_hz` (Hz, same order).
pub(crate) fn note_rigid_body_modes(report: &mut ReadReport, modes: &[u32], freqs_hz: &[f64]) {
    let rigid: Vec<u32> = modes
        .iter()
        .zip(freqs_hz)
        .filter(|(_, f)| **f < crate::model::RIGID_BODY_HZ)
        .map(|(m, _)| *m)
        .collect();
    if !rigid.is_empty() {
        report.notes.push(format!("rigid-body modes (frequency 0): {rigid:?}"));
    }
}

/// Streaming line reader that counts lines and never fails on bad UTF-8
/// (invalid bytes become U+FFFD).
pub(crate) struct Lines<R> {
    reader: R,
    buf: Vec<u8>,
    /// 1-based number of the line last returned (0 before the first).
    pub line: usize,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(reader: R) -> Self {
        Self {
            reader,
            buf: Vec::new(),
            line: 0,
        }
    }

    /// The next line without its line ending, or `None` at the end.
    pub(crate) fn next_line(&mut self) -> Result<Option<String>, FeReadError> {
        self.buf.clear();
        match self.reader.read_until(b'\n', &mut self.buf) {
            Ok(0) => Ok(None),
            Ok(_) => {
                self.line += 1;
                while matches!(self.buf.last(), Some(b'\n' | b'\r')) {
                    self.buf.pop();
                }
                Ok(Some(String::from_utf8_lossy(&self.buf).into_owned()))
            }
            Err(source) => Err(FeReadError::Io {
                line: self.line,
                source,
            }),
        }
    }
}

/// At most 60 characters of `s`, for error messages.
pub(crate) fn shorten(s: &str) -> String {
    let t = s.trim_end();
    if t.chars().count() > 60 {
        let head: String = t.chars().take(57).collect();
        format!("{head}...")
    } else {
        t.to_string()
    }
}

/// Characters `from..to` (0-based, end exclusive) of `s`, clipped to its
/// length; empty if out of range.
pub(crate) fn cols(s: &str, from: usize, to: usize) -> &str {
    let b = s.as_bytes();
    let to = to.min(b.len());
    if from >= to || !s.is_char_boundary(from) || !s.is_char_boundary(to) {
        return "";
    }
    &s[from..to]
}

/// Parses a Fortran real: `1.5E+01`, `1.5D+01`, `-0.0`, and the Nastran
/// short forms without the exponent letter (`2.59-3` = 2.59e-3, `1.+5`).
/// Returns `None` for text that is not a number; NaN and infinity are
/// returned as parsed (callers reject them with a line number).
pub(crate) fn parse_real(s: &str) -> Option<f64> {
    let t = s.trim();
    match t.to_ascii_lowercase().as_str() {
        "nan" | "+nan" | "-nan" => return Some(f64::NAN),
        "inf" | "+inf" | "infinity" | "+infinity" => return Some(f64::INFINITY),
        "-inf" | "-infinity" => return Some(f64::NEG_INFINITY),
        _ => {}
    }
    if !t.bytes().any(|c| c.is_ascii_digit()) {
        return None;
    }
    if t.bytes().all(|c| c.is_ascii_digit() || b"+-.eEdD".contains(&c)) {
        let mut u = t.replace(['d', 'D'], "E");
        // Exponent sign without a letter: insert one.
        let bytes = u.as_bytes();
        if let Some(p) =
            (1..bytes.len()).find(|&i| (bytes[i] == b'+' || bytes[i] == b'-') && !matches!(bytes[i - 1], b'E' | b'e'))
        {
            u.insert(p, 'E');
        }
        return u.parse().ok();
    }
    None
}

/// Splits whitespace-separated Fortran reals, also where E-format values run
/// together (`-1.23456E-01-2.34567E+00`). `None` if any piece is not a number.
pub(crate) fn split_reals(s: &str) -> Option<Vec<f64>> {
    let mut out = Vec::new();
    for tok in s.split_whitespace() {
        if let Some(v) = parse_real(tok) {
            out.push(v);
            continue;
        }
        // Split before a sign that follows a digit (not an exponent sign).
        let b = tok.as_bytes();
        let mut start = 0;
        for i in 1..b.len() {
            if (b[i] == b'-' || b[i] == b'+') && b[i - 1].is_ascii_digit() && i > start {
                let piece = &tok[start..i];
                if piece.contains(['E', 'e', 'D', 'd']) {
                    out.push(parse_real(piece)?);
                    start = i;
                }
            }
        }
        out.push(parse_real(&tok[start..])?);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fortran_reals() {
        assert_eq!(parse_real("2.5900-3"), Some(2.59e-3));
        assert_eq!(parse_real("+30."), Some(30.0));
        assert_eq!(parse_real("-3.6-05"), Some(-3.6e-5));
        assert_eq!(parse_real("1.0D+00"), Some(1.0));
        assert_eq!(parse_real(" -1.5E+01 "), Some(-15.0));
        assert_eq!(parse_real("G"), None);
        assert_eq!(parse_real("-"), None);
        assert!(parse_real("NaN").unwrap().is_nan());
        assert_eq!(
            split_reals("-1.23456E-01-2.34567E+00 3.0").unwrap(),
            vec![-0.123456, -2.34567, 3.0]
        );
        assert_eq!(split_reals("1.0E+00x"), None);
        assert_eq!(cols("abc", 1, 10), "bc");
        assert_eq!(cols("abc", 5, 10), "");
    }
}
