//! Errors of the modal controller and observer designs.

use super::place::PlaceError;
use crate::error::ArgumentError;
use crate::plant::{ModalPlant, PlantError};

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
    /// The modal-structured controller form needs an Ad that is block
    /// diagonal in modal coordinates.
    #[error(
        "Ad is not block diagonal in modal coordinates: entry ({row}, {col}) = {value:e} lies outside the 2x2 \
         blocks of the modes; use the dense form"
    )]
    NotBlockDiagonal {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Its value.
        value: f64,
    },
    /// A matrix the design must invert is singular to working precision.
    #[error("{matrix} is singular to working precision (condition number {condition:.1e})")]
    IllConditioned {
        /// Which matrix.
        matrix: &'static str,
        /// Its 2-norm condition number.
        condition: f64,
    },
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
            | Self::InexactAllocation { .. }
            | Self::NotBlockDiagonal { .. }
            | Self::IllConditioned { .. } => ErrorKind::Input,
        }
    }
}

/// Refuses a design on `plant` (the designed modes) when some mode no
/// actuator reaches ([`ModalPlant::actuator_reaches`]): its gain would be
/// that of a practically uncontrollable mode (1e14 N/m on a node).
pub(crate) fn require_reach(plant: &ModalPlant) -> Result<(), DesignError> {
    let b_l = plant.modal_input();
    for r in 0..plant.n_modes() {
        if !(0..b_l.ncols()).any(|j| plant.actuator_reaches(r, j)) {
            let reach = (0..b_l.ncols()).fold(0.0f64, |a, j| a.max(b_l[(r, j)].abs()));
            let mode = plant.mode_numbers()[r];
            return Err(DesignError::Uncontrollable {
                mode,
                detail: format!(
                    "no actuator can act on mode {mode} (its mode shape is {reach:.1e} at every actuator: an \
                     actuator sits on a node of the mode); leave the mode out or move an actuator"
                ),
            });
        }
    }
    Ok(())
}

/// Refuses an observer on `plant` when some mode no sensor sees
/// ([`ModalPlant::sensor_sees`]): its gain would be that of a practically
/// unobservable mode.
pub(crate) fn require_seen(plant: &ModalPlant) -> Result<(), DesignError> {
    let phi_s = plant.modal_output();
    for r in 0..plant.n_modes() {
        if !(0..phi_s.nrows()).any(|i| plant.sensor_sees(i, r)) {
            let seen = (0..phi_s.nrows()).fold(0.0f64, |a, i| a.max(phi_s[(i, r)].abs()));
            let mode = plant.mode_numbers()[r];
            return Err(DesignError::Unobservable {
                mode,
                detail: format!(
                    "no sensor can see mode {mode} (its mode shape is {seen:.1e} at every sensor: a sensor sits \
                     on a node of the mode); leave the mode out of the observer or move a sensor"
                ),
            });
        }
    }
    Ok(())
}
