//! Controller and observer design: pole placement, IMSC, observers.

pub mod coupled;
mod error;
pub mod imsc;
pub mod observer;
pub mod place;

pub use error::DesignError;
