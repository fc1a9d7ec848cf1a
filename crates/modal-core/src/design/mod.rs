//! Controller and observer design: Riccati equations (LQR, Kalman),
//! pole placement, IMSC, coupled control, observers, the discrete observer
//! controller for the runtime and constrained control allocation.

pub mod allocation;
pub mod coupled;
pub mod discrete;
mod error;
pub mod force_limit;
pub mod imsc;
pub mod lqr;
pub mod observer;
pub mod place;
pub mod placement;
pub mod riccati;

pub use discrete::{DiscreteDesign, DiscreteObserverGain, DynController};
pub use error::DesignError;
/// The structured doubling algorithm, now [`riccati::doubling`].
pub use riccati::doubling;
