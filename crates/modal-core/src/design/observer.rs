//! Observers on a modal plant (thesis 4.3): Luenberger by dual pole
//! placement with poles a chosen factor faster than the plant's.

use super::place::{place_observer_with, PlaceOptions};
use super::DesignError;
use crate::error::ArgumentError;
use crate::plant::ModalPlant;
use faer::{c64, Mat};

/// A full-order observer x_hat' = A x_hat + B u + L (y - C x_hat - D u) on
/// the modes of the plant it was designed for.
#[derive(Clone, Debug)]
pub struct ObserverDesign {
    /// Mode numbers of the observer state [eta_hat; eta_hat'], in order.
    pub modes: Vec<u32>,
    /// (2 m_o, n_sensors) observer gain L.
    pub l: Mat<f64>,
    /// Requested poles of A - L C.
    pub poles: Vec<c64>,
    /// Achieved poles of A - L C (recomputed), matched to `poles`.
    pub achieved_poles: Vec<c64>,
}

/// A Luenberger observer on every mode of `plant` whose poles are `factor`
/// times the plant's poles (the thesis uses 5-10). The placement is checked:
/// a gain whose achieved poles miss the request (ill-conditioned placement
/// over widely spread modes) is an error reporting the achieved poles.
pub fn luenberger(plant: &ModalPlant, factor: f64, options: &PlaceOptions) -> Result<ObserverDesign, DesignError> {
    if !(factor.is_finite() && factor > 0.0) {
        return Err(ArgumentError::out_of_range("factor", factor, "finite and > 0").into());
    }
    let poles: Vec<c64> = plant.poles().into_iter().map(|p| p * factor).collect();
    luenberger_at(plant, &poles, options)
}

/// A Luenberger observer on every mode of `plant` with explicit poles
/// (conjugate pairs, 2 m of them).
pub fn luenberger_at(plant: &ModalPlant, poles: &[c64], options: &PlaceOptions) -> Result<ObserverDesign, DesignError> {
    if plant.sensor_names().is_empty() {
        return Err(DesignError::NoSensors);
    }
    super::error::require_seen(plant)?;
    let res = place_observer_with(plant.a().as_ref(), plant.c().as_ref(), poles, options)?;
    Ok(ObserverDesign {
        modes: plant.mode_numbers().to_vec(),
        l: res.k,
        poles: poles.to_vec(),
        achieved_poles: res.achieved_poles,
    })
}
