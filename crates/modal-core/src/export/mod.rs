//! A designed discrete controller as source code for a firmware project,
//! in any of the runtime's forms ([`ControllerForm`](crate::design::ControllerForm)): Rust (const arrays
//! and a constructor of the `modal_runtime` configuration, [`rust_source`])
//! or a C header (`static const` arrays and the step functions doing the
//! runtime's arithmetic in the same order, [`c_header`]).
//!
//! Every `f64` is written with 17 significant digits (`{:.16e}`), which
//! round-trips it exactly; a C `float` header writes each number rounded
//! to `f32` first, with 9 digits, so that the C compiler reads the same
//! `f32` the Rust runtime rounds to.

mod c;
mod rust;

pub use c::c_header;
pub use rust::rust_source;

/// A number that reads back as the same `f64`.
pub fn literal(v: f64) -> String {
    format!("{v:.16e}")
}

/// Scalar type of the C export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CScalar {
    /// `double`.
    Double,
    /// `float` (each number rounded to `f32`, suffix `f`).
    Float,
}
