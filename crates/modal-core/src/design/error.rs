//! Errors of the modal controller and observer designs.

use super::place::PlaceError;
use crate::error::ArgumentError;
use crate::plant::PlantError;

/// Why a modal design could not be made, naming the offending mode or
/// parameter.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// A bad argument (a weight or target out of range, a list of the
    /// wrong length), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// The plant has no actuators.
    #[error("the plant has no actuators: a controller needs at least one")]
    NoActuators,
    /// The plant has no sensors.
    #[error("the plant has no sensors: an observer needs at least one")]
    NoSensors,
    /// A controlled mode no actuator can reach.
    #[error("mode {mode} is uncontrollable: {detail}")]
    Uncontrollable {
        /// Mode number.
        mode: u32,
        /// Why.
        detail: String,
    },
    /// A mode no sensor can see.
    #[error("mode {mode} is unobservable: {detail}")]
    Unobservable {
        /// Mode number.
        mode: u32,
        /// Why.
        detail: String,
    },
    /// The actuators cannot realise the independent modal forces.
    #[error(
        "the {n_actuators} actuator(s) cannot realise independent forces on {n_modes} controlled modes \
         (rank of B_L = {rank}, allocation error {error:.3}): use coupled control, add actuators, \
         or accept the inexact allocation explicitly"
    )]
    InexactAllocation {
        /// Number of actuators.
        n_actuators: usize,
        /// Number of controlled modes.
        n_modes: usize,
        /// Rank of B_L.
        rank: usize,
        /// ||B_L K - G|| / ||G||.
        error: f64,
    },
    /// Pole placement failed (uncontrollable, ill-conditioned, ...).
    #[error(transparent)]
    Place(#[from] PlaceError),
    /// The plant could not be split or assembled.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// A Riccati equation has no (computable) stabilising solution.
    #[error(transparent)]
    Riccati(#[from] super::riccati::RiccatiError),
    /// A numerical routine did not converge.
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

impl crate::error::Classify for DesignError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Place(e) => crate::error::Classify::kind(e),
            Self::Plant(e) => crate::error::Classify::kind(e),
            Self::Riccati(e) => crate::error::Classify::kind(e),
            Self::NoConvergence(_) => ErrorKind::Computation,
            Self::Argument(_)
            | Self::NoActuators
            | Self::NoSensors
            | Self::Uncontrollable { .. }
            | Self::Unobservable { .. }
            | Self::InexactAllocation { .. } => ErrorKind::Input,
        }
    }
}
