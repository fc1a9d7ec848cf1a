//! The one number parser of the text formats, and Fortran-style formatting.
//!
//! Parsing uses `fast-float2` (correctly rounded, like `str::parse`) and
//! accepts the Fortran `D` exponent (`1.0D+00`); [`parse_fortran`] also takes
//! the Nastran short forms without the exponent letter (`2.59-3`). Formatting
//! writes Fortran `Ew.d` fields: `-1.23457E-01`, exponent sign and at least
//! two digits.

use core::fmt::Write as _;

/// Splits a line at ASCII blanks.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty())
}

/// Parses a real number (`E`, `e`, `D` or `d` exponent). `None` if the text
/// is not a number; NaN and infinities are returned as parsed (the caller
/// rejects them with its own message).
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    match fast_float2::parse::<f64, _>(tok) {
        Ok(v) => Some(v),
        Err(_) => parse_rewritten(tok, false),
    }
}

/// Parses a Fortran real as FE solvers print it: [`parse_f64`] of the text
/// without surrounding blanks, and also the Nastran short forms with an
/// exponent sign but no letter (`2.59-3` = 2.59e-3, `1.+5`).
pub(crate) fn parse_fortran(s: &str) -> Option<f64> {
    let t = s.trim().as_bytes();
    match fast_float2::parse::<f64, _>(t) {
        Ok(v) => Some(v),
        Err(_) => parse_rewritten(t, true),
    }
}

/// The slow path of both: `D`/`d` become `E` and, with `bare_exponent`, an
/// `E` goes before the first sign that follows neither the start nor an
/// exponent letter; then the text is parsed again. `None` if nothing was to
/// rewrite (the fast parse already said no).
fn parse_rewritten(tok: &[u8], bare_exponent: bool) -> Option<f64> {
    let is_d = |b: &u8| *b == b'D' || *b == b'd';
    let sign_at = if bare_exponent {
        (1..tok.len()).find(|&i| matches!(tok[i], b'+' | b'-') && !matches!(tok[i - 1], b'E' | b'e' | b'D' | b'd'))
    } else {
        None
    };
    if sign_at.is_none() && !tok.iter().any(is_d) {
        return None;
    }
    let mut stack = [0u8; 72];
    let mut heap = Vec::new();
    let buf: &mut [u8] = if tok.len() < stack.len() {
        &mut stack[..tok.len() + usize::from(sign_at.is_some())]
    } else {
        heap.resize(tok.len() + 1, 0);
        &mut heap[..]
    };
    let mut o = 0;
    for (i, b) in tok.iter().enumerate() {
        if sign_at == Some(i) {
            buf[o] = b'E';
            o += 1;
        }
        buf[o] = if is_d(b) { b'E' } else { *b };
        o += 1;
    }
    fast_float2::parse::<f64, _>(&buf[..o]).ok()
}

/// Parses a (signed) integer.
pub(crate) fn parse_i64(tok: &[u8]) -> Option<i64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// Parses every real field of `line` into `out` (appending). Fields are
/// blank-separated; if that fails (Fortran fields that run together, such as
/// `4.1E+03-3.1E+03`), the line is cut into fixed fields of `width`
/// characters. Returns the text of the first field that is not a number.
pub(crate) fn parse_reals<'a>(line: &'a [u8], width: usize, out: &mut Vec<f64>) -> Result<(), &'a [u8]> {
    let start = out.len();
    let mut bad = None;
    for t in tokens(line) {
        match parse_f64(t) {
            Some(v) => out.push(v),
            None => {
                bad = Some(t);
                break;
            }
        }
    }
    let Some(bad) = bad else { return Ok(()) };
    out.truncate(start);
    for chunk in line.chunks(width.max(1)) {
        let t = trim(chunk);
        if t.is_empty() {
            continue;
        }
        match parse_f64(t) {
            Some(v) => out.push(v),
            None => {
                out.truncate(start);
                return Err(bad);
            }
        }
    }
    Ok(())
}

/// Parses every integer field of `line` (blank-separated, else fixed fields
/// of `width` characters) into `out` (cleared first).
pub(crate) fn parse_ints<'a>(line: &'a [u8], width: usize, out: &mut Vec<i64>) -> Result<(), &'a [u8]> {
    out.clear();
    let mut bad = None;
    for t in tokens(line) {
        match parse_i64(t) {
            Some(v) => out.push(v),
            None => {
                bad = Some(t);
                break;
            }
        }
    }
    let Some(bad) = bad else { return Ok(()) };
    out.clear();
    for chunk in line.chunks(width.max(1)) {
        let t = trim(chunk);
        if t.is_empty() {
            continue;
        }
        match parse_i64(t) {
            Some(v) => out.push(v),
            None => return Err(bad),
        }
    }
    Ok(())
}

/// Splits blank-separated Fortran reals ([`parse_fortran`]), also where
/// E-format values run together (`-1.23456E-01-2.34567E+00`): a token that
/// is not a number is cut before each sign that follows a digit, where the
/// piece before holds an exponent letter. `None` if any piece is not a
/// number.
pub(crate) fn split_reals(s: &str) -> Option<Vec<f64>> {
    let mut out = Vec::new();
    for tok in s.split_whitespace() {
        if let Some(v) = parse_fortran(tok) {
            out.push(v);
            continue;
        }
        let b = tok.as_bytes();
        let mut start = 0;
        for i in 1..b.len() {
            if (b[i] == b'-' || b[i] == b'+') && b[i - 1].is_ascii_digit() && i > start {
                let piece = &tok[start..i];
                if piece.contains(['E', 'e', 'D', 'd']) {
                    out.push(parse_fortran(piece)?);
                    start = i;
                }
            }
        }
        out.push(parse_fortran(&tok[start..])?);
    }
    Some(out)
}

/// Strips blanks at both ends.
pub(crate) fn trim(b: &[u8]) -> &[u8] {
    let s = b.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(b.len());
    let e = b.iter().rposition(|c| !c.is_ascii_whitespace()).map_or(s, |e| e + 1);
    &b[s..e]
}

/// Appends `v` as a Fortran `E` field of `width` characters with `decimals`
/// digits after the point and exponent letter `exp` (`E` or `D`),
/// right-aligned: `fmt_e(s, -0.123456, 13, 5, 'E')` gives ` -1.23456E-01`.
pub(crate) fn fmt_e(out: &mut String, v: f64, width: usize, decimals: usize, exp: char) {
    let mut tmp = String::with_capacity(32);
    // Rust prints `1.23456e-1`; rewrite the exponent as `E-01`.
    let _ = write!(tmp, "{v:.decimals$e}");
    let (mant, e) = tmp.split_once('e').unwrap_or((tmp.as_str(), "0"));
    let e: i32 = e.parse().unwrap_or(0);
    let sign = if e < 0 { '-' } else { '+' };
    let body = format!("{mant}{exp}{sign}{:02}", e.unsigned_abs());
    for _ in body.len()..width {
        out.push(' ');
    }
    out.push_str(&body);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_match_the_standard_parser() {
        for s in [
            "1.5",
            "-0.00000E+00",
            "9.4999999999999996D-01",
            "1.2e-308",
            "4.9e-324",
            "1e308",
            "-2.5d3",
            "1.7976931348623157e308",
            "0.1",
            "123456789012345678901234567890",
        ] {
            let std: f64 = s.replace(['D', 'd'], "E").parse().unwrap();
            assert_eq!(parse_f64(s.as_bytes()).unwrap().to_bits(), std.to_bits(), "{s}");
        }
        // A pseudo-random sweep of round-trips, against str::parse.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if !v.is_finite() {
                continue;
            }
            for s in [format!("{v:e}"), format!("{v:.5e}"), format!("{v}")] {
                let std: f64 = s.parse().unwrap();
                assert_eq!(parse_f64(s.as_bytes()).unwrap().to_bits(), std.to_bits(), "{s}");
            }
        }
        assert!(parse_f64(b"abc").is_none());
        assert!(parse_f64(b"1.0E").is_none());
        assert!(parse_f64(b"nan").unwrap().is_nan());
        assert!(parse_f64(b"2.59-3").is_none(), "the short form is Nastran's only");
    }

    #[test]
    fn fortran_reals() {
        assert_eq!(parse_fortran("2.5900-3"), Some(2.59e-3));
        assert_eq!(parse_fortran("+30."), Some(30.0));
        assert_eq!(parse_fortran("-3.6-05"), Some(-3.6e-5));
        assert_eq!(parse_fortran("1.+5"), Some(1e5));
        assert_eq!(parse_fortran("1.0D+00"), Some(1.0));
        assert_eq!(parse_fortran("2.5d-3"), Some(2.5e-3));
        assert_eq!(parse_fortran(" -1.5E+01 "), Some(-15.0));
        assert_eq!(parse_fortran("1.0E+03-3.0E+03"), None);
        assert_eq!(parse_fortran("G"), None);
        assert_eq!(parse_fortran("-"), None);
        assert_eq!(parse_fortran(""), None);
        assert!(parse_fortran("NaN").unwrap().is_nan());
        assert_eq!(parse_fortran("-Infinity"), Some(f64::NEG_INFINITY));
        let long = format!("1.{}D+00", "0".repeat(80));
        assert_eq!(parse_fortran(&long), Some(1.0));
        assert_eq!(parse_fortran(&format!("1.{}-3", "0".repeat(80))), Some(1e-3));
        assert_eq!(
            split_reals("-1.23456E-01-2.34567E+00 3.0").unwrap(),
            vec![-0.123456, -2.34567, 3.0]
        );
        assert_eq!(split_reals("1.0E+00x"), None);
    }

    #[test]
    fn fields_that_run_together_are_cut_at_their_width() {
        let mut v = Vec::new();
        parse_reals(b" 4.111111E+03-3.111111E+03", 13, &mut v).unwrap();
        assert_eq!(v, vec![4111.111, -3111.111]);
        v.clear();
        parse_reals(b" 1.0 2.0D+00", 13, &mut v).unwrap();
        assert_eq!(v, vec![1.0, 2.0]);
        assert_eq!(parse_reals(b" 1.0 x", 13, &mut v), Err(&b"x"[..]));
        let mut i = Vec::new();
        parse_ints(b"         1         2", 10, &mut i).unwrap();
        assert_eq!(i, vec![1, 2]);
        parse_ints(b"1234567890-123456789", 10, &mut i).unwrap();
        assert_eq!(i, vec![1234567890, -123456789]);
    }

    #[test]
    fn fortran_fields() {
        let mut s = String::new();
        fmt_e(&mut s, -0.123456, 13, 5, 'E');
        assert_eq!(s, " -1.23456E-01");
        s.clear();
        fmt_e(&mut s, 1.0, 25, 16, 'D');
        assert_eq!(s, "   1.0000000000000000D+00");
        s.clear();
        fmt_e(&mut s, 1e-300, 13, 5, 'E');
        assert_eq!(s, " 1.00000E-300");
        s.clear();
        fmt_e(&mut s, 0.0, 13, 5, 'E');
        assert_eq!(parse_f64(trim(s.as_bytes())), Some(0.0));
    }
}
