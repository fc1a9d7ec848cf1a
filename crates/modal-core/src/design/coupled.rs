//! Coupled control in modal coordinates: one gain on the whole controlled
//! modal state (A_c, B_c), by pole placement. Unlike IMSC it needs no more
//! actuators than modes: a single actuator can place the poles of several
//! modes, as long as it moves in each of them.

use super::imsc::{target_pole, ImscTarget};
use super::place::{place_with, PlaceOptions};
use super::DesignError;
use crate::plant::ModalPlant;
use faer::{c64, Mat};

/// A state-feedback design on the controlled modes: u = -K x_c.
#[derive(Clone, Debug)]
pub struct CoupledDesign {
    /// Controlled mode numbers, in state order.
    pub modes: Vec<u32>,
    /// (n_actuators, 2 m_c) gain.
    pub k: Mat<f64>,
    /// Requested closed-loop poles of A_c - B_c K (both of each pair).
    pub poles: Vec<c64>,
    /// Achieved poles, recomputed from K, matched to `poles`.
    pub achieved_poles: Vec<c64>,
}

/// Coupled pole placement on every mode of `plant` (the controlled plant):
/// `targets` has one entry per mode, or one for all; each gives a conjugate
/// pole pair (see [`ImscTarget`]).
pub fn coupled_pole_placement(
    plant: &ModalPlant,
    targets: &[ImscTarget],
    options: &PlaceOptions,
) -> Result<CoupledDesign, DesignError> {
    let m = plant.n_modes();
    if plant.actuator_names().is_empty() {
        return Err(DesignError::NoActuators);
    }
    let per_mode = super::one_or_each(targets, m, "targets", "controlled mode")?;
    super::error::require_reach(plant)?;
    let mut poles = Vec::with_capacity(2 * m);
    for (r, t) in per_mode.iter().enumerate() {
        let p = target_pole(plant.omega()[r], *t)?;
        poles.push(p);
        poles.push(p.conj());
    }
    let res = place_with(plant.a().as_ref(), plant.b().as_ref(), &poles, options)?;
    Ok(CoupledDesign {
        modes: plant.mode_numbers().to_vec(),
        k: res.k,
        poles,
        achieved_poles: res.achieved_poles,
    })
}
