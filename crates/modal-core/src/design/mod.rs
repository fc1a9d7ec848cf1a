//! Controller and observer design: Riccati equations (LQR, Kalman),
//! pole placement, IMSC, coupled control, observers.

pub mod coupled;
mod error;
pub mod force_limit;
pub mod imsc;
pub mod lqr;
pub mod observer;
pub mod place;
pub mod placement;
pub mod riccati;

pub use error::DesignError;
/// The structured doubling algorithm, now [`riccati::doubling`].
pub use riccati::doubling;
