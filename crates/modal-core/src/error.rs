//! The one error vocabulary of the crate: every error says whether it is the
//! caller's ([`ErrorKind::Input`]: bad arguments, an impossible request) or
//! the computation's ([`ErrorKind::Computation`]: an iteration that did not
//! converge, a result refused as inaccurate), through [`Classify`], and a
//! bad argument is an [`ArgumentError`] that carries the argument's name.
//!
//! The front ends derive what the user sees from [`Classify::kind`] alone:
//! the Python package raises `InputError` or `ComputationError`, the CLI
//! exits with 2 or 1. So one bad input is classified the same everywhere.
//!
//! # Examples
//!
//! ```
//! use modal_core::error::{ArgumentError, Classify, ErrorKind};
//! let e = ArgumentError::NonFinite { arg: "q".into() };
//! assert_eq!(e.kind(), ErrorKind::Input);
//! assert_eq!(e.arg(), "q");
//! assert_eq!(e.to_string(), "`q` contains NaN or infinite entries");
//! ```

use std::borrow::Cow;

/// Whose fault an error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// Bad input: a wrong shape, a non-finite or out-of-range value, an
    /// unknown name, an uncontrollable mode, a request that cannot be met.
    /// The caller changes the request. (Python `InputError`, CLI exit 2.)
    Input,
    /// The computation failed on a valid request: no convergence, a result
    /// refused as inaccurate, no stabilising solution found numerically.
    /// (Python `ComputationError`, CLI exit 1.)
    Computation,
}

/// What every error of the crate answers: whose fault it is.
pub trait Classify: core::fmt::Display {
    /// Input or computation.
    fn kind(&self) -> ErrorKind;

    /// `true` for [`ErrorKind::Input`].
    fn is_input(&self) -> bool {
        self.kind() == ErrorKind::Input
    }
}

/// An argument name: a `&'static str` for a function's own parameters, a
/// `String` for one built at run time (`"actuators[2]"`).
pub type ArgName = Cow<'static, str>;

/// A bad argument, always named as the user wrote it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ArgumentError {
    /// The argument has the wrong shape or length.
    #[error("`{arg}` has shape {found}, expected {expected}")]
    Shape {
        /// The argument.
        arg: ArgName,
        /// The required shape, e.g. `"(4, 4)"` or `"length 3"`.
        expected: String,
        /// The shape that came.
        found: String,
    },
    /// The argument holds NaN or infinity.
    #[error("`{arg}` contains NaN or infinite entries")]
    NonFinite {
        /// The argument.
        arg: ArgName,
    },
    /// A matrix that must be symmetric is not.
    #[error("`{arg}` is not symmetric")]
    NotSymmetric {
        /// The argument.
        arg: ArgName,
    },
    /// A value outside its range.
    #[error("`{arg}` = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The argument.
        arg: ArgName,
        /// The value that came, as text.
        value: String,
        /// The range, in words (`"finite and > 0"`).
        expected: String,
    },
    /// A name (method, solver, mode, node) the argument does not know.
    #[error("`{arg}`: unknown {name:?}, expected {expected}")]
    UnknownName {
        /// The argument.
        arg: ArgName,
        /// The name that came.
        name: String,
        /// The names it knows, in words.
        expected: String,
    },
    /// A size whose memory is over the limit (`modal_core::memory`): refused
    /// before anything is allocated.
    #[error(
        "`{arg}` asks for {what} = {}, over the memory limit of {} ({hint}, or raise the limit with {})",
        human_bytes(*bytes),
        human_bytes(*limit),
        MEMORY_LIMIT_ENV
    )]
    TooLarge {
        /// The argument whose value sets the size.
        arg: ArgName,
        /// The size in words: `"30000001 recorded samples of 88 B"`.
        what: String,
        /// The memory it implies (bytes; u64::MAX for more).
        bytes: u64,
        /// The limit (bytes).
        limit: u64,
        /// What to change: `"record fewer samples with decimation"`.
        hint: &'static str,
    },
}

/// The environment variable that sets the memory limit (`modal_core::memory`).
pub const MEMORY_LIMIT_ENV: &str = "MODALSPACE_MEMORY_LIMIT_BYTES";

impl ArgumentError {
    /// A matrix `arg` of shape `found` (rows, cols) where `expected` was required.
    pub fn shape(arg: impl Into<ArgName>, expected: (usize, usize), found: (usize, usize)) -> Self {
        Self::Shape {
            arg: arg.into(),
            expected: format!("{expected:?}"),
            found: format!("{found:?}"),
        }
    }

    /// A list `arg` of `found` entries where `expected` were required.
    pub fn length(arg: impl Into<ArgName>, expected: usize, found: usize) -> Self {
        Self::Shape {
            arg: arg.into(),
            expected: format!("length {expected}"),
            found: format!("length {found}"),
        }
    }

    /// `arg` = `value` lies outside `expected` (in words: `"finite and > 0"`).
    pub fn out_of_range(arg: impl Into<ArgName>, value: impl std::fmt::Display, expected: impl Into<String>) -> Self {
        Self::OutOfRange {
            arg: arg.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// `arg` names `name`, which is not one of `expected` (in words, e.g.
    /// `"a mode number of the plant"`); [`Self::unknown_name`] lists names.
    pub fn unknown(arg: impl Into<ArgName>, name: impl std::fmt::Display, expected: impl Into<String>) -> Self {
        Self::UnknownName {
            arg: arg.into(),
            name: name.to_string(),
            expected: expected.into(),
        }
    }

    /// `Err(non_finite(arg))` unless every value is finite.
    pub fn check_finite(arg: impl Into<ArgName>, values: &[f64]) -> Result<(), Self> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Self::non_finite(arg))
        }
    }

    /// `arg` holds NaN or infinity.
    pub fn non_finite(arg: impl Into<ArgName>) -> Self {
        Self::NonFinite { arg: arg.into() }
    }

    /// `arg` must be symmetric and is not.
    pub fn not_symmetric(arg: impl Into<ArgName>) -> Self {
        Self::NotSymmetric { arg: arg.into() }
    }

    /// `name` is none of the names `known` of `arg`; the message lists
    /// them: `"a", "b" or "c"`.
    pub fn unknown_name(arg: impl Into<ArgName>, name: &str, known: &[&str]) -> Self {
        let quoted: Vec<String> = known.iter().map(|k| format!("{k:?}")).collect();
        let expected = match quoted.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => "no name".into(),
        };
        Self::UnknownName {
            arg: arg.into(),
            name: name.to_string(),
            expected,
        }
    }

    /// The same error about `arg`: a front end names the argument as its
    /// user wrote it (a `FromStr` impl can only say `"method"`).
    pub fn with_arg(mut self, name: impl Into<ArgName>) -> Self {
        let (Self::Shape { arg, .. }
        | Self::NonFinite { arg }
        | Self::NotSymmetric { arg }
        | Self::OutOfRange { arg, .. }
        | Self::UnknownName { arg, .. }
        | Self::TooLarge { arg, .. }) = &mut self;
        *arg = name.into();
        self
    }

    /// The argument's name.
    pub fn arg(&self) -> &str {
        match self {
            Self::Shape { arg, .. }
            | Self::NonFinite { arg }
            | Self::NotSymmetric { arg }
            | Self::OutOfRange { arg, .. }
            | Self::UnknownName { arg, .. }
            | Self::TooLarge { arg, .. } => arg,
        }
    }
}

impl Classify for ArgumentError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Input
    }
}

/// `FromStr` and `Display` of a name enum (unit variants): each variant's
/// canonical name, shown by `Display` and listed in the error, then its
/// aliases. Parsing ignores case and surrounding space and reads `_` as
/// `-`, so aliases are written in lower case with `-`. An unknown name is
/// an [`ArgumentError::UnknownName`] about `$arg` (front ends re-name it
/// with [`ArgumentError::with_arg`]). The type also gets `NAMES`, the
/// canonical names, and `as_str()`, its canonical name.
macro_rules! name_enum {
    ($ty:ident, $arg:literal, { $($var:ident => $name:literal $(| $alias:literal)*),+ $(,)? }) => {
        impl $ty {
            /// The canonical names, as `Display` writes them.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The canonical name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($ty::$var => $name,)+
                }
            }
        }

        impl core::str::FromStr for $ty {
            type Err = $crate::error::ArgumentError;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
                    $($name $(| $alias)* => Ok($ty::$var),)+
                    _ => Err($crate::error::ArgumentError::unknown_name($arg, s, Self::NAMES)),
                }
            }
        }

        impl core::fmt::Display for $ty {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}
pub(crate) use name_enum;

/// `bytes` in words, decimal units: `"56.0 GB"`, `"512 B"`.
fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["kB", "MB", "GB", "TB", "PB", "EB"];
    if bytes < 1000 {
        return format!("{bytes} B");
    }
    let mut v = bytes as f64 / 1000.0;
    let mut unit = 0;
    while v >= 1000.0 && unit + 1 < UNITS.len() {
        v /= 1000.0;
        unit += 1;
    }
    if v >= 1000.0 {
        return format!("{:.1e} B", bytes as f64);
    }
    format!("{v:.1} {}", UNITS[unit])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_names_list_the_known_ones_and_take_the_front_end_name() {
        let e = ArgumentError::unknown_name("method", "foo", &["saturate", "qp"]);
        assert_eq!(
            e.to_string(),
            "`method`: unknown \"foo\", expected \"saturate\" or \"qp\""
        );
        let e = e.with_arg("control.allocation");
        assert_eq!(e.arg(), "control.allocation");
        let e = ArgumentError::unknown_name("law", "x", &["a", "b", "c"]);
        assert!(e.to_string().ends_with("expected \"a\", \"b\" or \"c\""), "{e}");
        assert!(ArgumentError::unknown_name("law", "x", &["a"])
            .to_string()
            .ends_with("expected \"a\""));
    }
}
