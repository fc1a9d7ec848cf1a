//! CLI failures and their exit codes.

use std::fmt;

/// A CLI failure with its exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad input (arguments, case files, models): exit code 2.
    Input(String),
    /// A failure of the computation: exit code 1.
    Computation(String),
}

impl CliError {
    /// Input (exit 2) or computation (exit 1) as `kind` says.
    pub fn from_kind(kind: modal_core::error::ErrorKind, msg: String) -> Self {
        match kind {
            modal_core::error::ErrorKind::Input => CliError::Input(msg),
            modal_core::error::ErrorKind::Computation => CliError::Computation(msg),
        }
    }

    /// A modal-core error, its message as it is, classified by its
    /// [`kind`](modal_core::error::Classify::kind).
    pub fn of(e: &impl modal_core::error::Classify) -> Self {
        Self::from_kind(e.kind(), e.to_string())
    }

    /// A modal-core error with what failed before its message, classified by
    /// its [`kind`](modal_core::error::Classify::kind).
    pub fn core(context: &str, e: &impl modal_core::error::Classify) -> Self {
        Self::from_kind(e.kind(), format!("{context}: {e}"))
    }

    /// 2 for bad input, 1 for a failed computation.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Computation(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Computation(m) => f.write_str(m),
        }
    }
}
