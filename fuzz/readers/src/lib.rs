//! The readers of modal-core, built from its own source files (no copy):
//! `io` and the `model` it returns. Fuzz targets use this crate under the
//! name `modal_core`, so they read exactly as against modal-core itself.

#[path = "../../../crates/modal-core/src/model/mod.rs"]
pub mod model;

#[path = "../../../crates/modal-core/src/io/mod.rs"]
pub mod io;
