//! The discrete modal controller: observer, control law and saturation.

use super::dense::{DenseConfig, DenseState};
use super::fault::Status;
use super::Float;

/// Anything that turns one sample of measurements into actuator forces:
/// the interface the simulator drives and the firmware calls.
pub trait ControllerStep<T: Float> {
    /// Number of measurements per sample.
    fn n_inputs(&self) -> usize;
    /// Number of actuator forces per sample.
    fn n_outputs(&self) -> usize;
    /// Number of observer states.
    fn n_states(&self) -> usize;
    /// One sample: reads `measurements` (sensor units), writes `forces_out`
    /// (N or N m) and advances the internal state.
    fn step(&mut self, measurements: &[T], forces_out: &mut [T]);
    /// Back to the initial state (observer estimate zero).
    fn reset(&mut self);
    /// The observer estimate x_hat = [eta_hat; eta_hat'] the *next* call to
    /// `step` will use (the prediction of the state at the next sample).
    fn estimate(&self) -> &[T];
}

/// A controller matrix with a NaN or infinite entry, refused by
/// [`check_matrices`] and [`ModalController::try_new`]: a step would turn
/// it into NaN forces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NonFiniteMatrix {
    /// The matrix, by its name in the [module docs](super): `"Ad"`, `"Bd"`,
    /// `"Ld"`, `"Cd"`, `"Dd"` or `"K"`.
    pub matrix: &'static str,
}

impl core::fmt::Display for NonFiniteMatrix {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "`{}` contains NaN or infinite entries", self.matrix)
    }
}

/// `Err` naming the first of the `named` matrices (any layout) that has a
/// NaN or infinite entry: the check every controller constructor runs.
pub fn check_matrices<T: Float>(named: &[(&'static str, &[T])]) -> Result<(), NonFiniteMatrix> {
    match named.iter().find(|(_, m)| !m.iter().all(|v| v.is_finite())) {
        Some((matrix, _)) => Err(NonFiniteMatrix { matrix }),
        None => Ok(()),
    }
}

/// A dense predictor-form controller with compile-time sizes: one
/// [`DenseConfig`] and one [`DenseState`] in a struct (`NX` observer
/// states, 2 per observed mode, [eta_hat; eta_hat'], `NY` measurements,
/// `NU` actuators). Plain data, no allocation; see the [crate docs](crate).
#[derive(Clone, Debug)]
pub struct ModalController<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    /// The matrices, limits, sensor ranges and fault policy.
    pub config: DenseConfig<T, NX, NY, NU>,
    /// The estimate, the last force and the event counters.
    pub state: DenseState<T, NX, NU>,
    /// What the last step reported.
    status: Status,
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> ModalController<T, NX, NY, NU> {
    /// A controller from its row-major matrices (see [`DenseConfig::new`]),
    /// without force limits and with a zero initial estimate. The matrices
    /// are taken as they are (a `const fn` for generated firmware, whose
    /// matrices the design checked); [`Self::try_new`] refuses non-finite
    /// ones.
    pub const fn new(
        ad: [[T; NX]; NX],
        bd: [[T; NU]; NX],
        ld: [[T; NY]; NX],
        cd: [[T; NX]; NY],
        dd: [[T; NU]; NY],
        k: [[T; NX]; NU],
    ) -> Self {
        Self::from_config(DenseConfig::new(ad, bd, ld, cd, dd, k))
    }

    /// A controller running `config` from a zero state.
    pub const fn from_config(config: DenseConfig<T, NX, NY, NU>) -> Self {
        Self {
            config,
            state: DenseState::new(),
            status: Status::OK,
        }
    }

    /// [`Self::new`] after [`check_matrices`]: refuses a matrix with a NaN
    /// or infinite entry, naming it.
    pub fn try_new(
        ad: [[T; NX]; NX],
        bd: [[T; NU]; NX],
        ld: [[T; NY]; NX],
        cd: [[T; NX]; NY],
        dd: [[T; NU]; NY],
        k: [[T; NX]; NU],
    ) -> Result<Self, NonFiniteMatrix> {
        Ok(Self::from_config(DenseConfig::try_new(ad, bd, ld, cd, dd, k)?))
    }

    /// Sets symmetric or asymmetric force limits (N or N m).
    pub const fn with_limits(mut self, u_min: [T; NU], u_max: [T; NU]) -> Self {
        self.config.guard = self.config.guard.with_limits(u_min, u_max);
        self
    }

    /// Sets the observer estimate (e.g. a known initial state).
    pub fn set_estimate(&mut self, x_hat: [T; NX]) {
        self.state.x = x_hat;
    }

    /// One sample: see [`ControllerStep::step`]. Panics if the slices are
    /// not NY and NU long.
    #[inline]
    pub fn step(&mut self, measurements: &[T], forces_out: &mut [T]) {
        let y: &[T; NY] = measurements.try_into().expect("measurements must have NY entries");
        let u: &mut [T; NU] = forces_out.try_into().expect("forces_out must have NU entries");
        self.step_arrays(y, u);
    }

    /// One sample on arrays (no length checks at run time); returns (and
    /// keeps, see [`Self::status`]) what it did.
    #[inline]
    pub fn step_arrays(&mut self, measurements: &[T; NY], forces_out: &mut [T; NU]) -> Status {
        self.status = self.config.step(&mut self.state, measurements, forces_out);
        self.status
    }

    /// What the last step reported ([`Status::OK`] before the first).
    pub fn status(&self) -> Status {
        self.status
    }

    /// Zeroes the observer estimate and the last force (the counters stay).
    pub fn reset(&mut self) {
        self.state.x = [T::ZERO; NX];
        self.state.u_last = [T::ZERO; NU];
        self.status = Status::OK;
    }
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> ControllerStep<T> for ModalController<T, NX, NY, NU> {
    fn n_inputs(&self) -> usize {
        NY
    }
    fn n_outputs(&self) -> usize {
        NU
    }
    fn n_states(&self) -> usize {
        NX
    }
    fn step(&mut self, measurements: &[T], forces_out: &mut [T]) {
        ModalController::step(self, measurements, forces_out)
    }
    fn reset(&mut self) {
        ModalController::reset(self)
    }
    fn estimate(&self) -> &[T] {
        &self.state.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn try_new_refuses_a_non_finite_ld_naming_it() {
        let (ad, bd, cd, dd, k) = (
            [[0.9, 0.0], [0.0, 0.9]],
            [[0.0], [1.0]],
            [[1.0, 0.0]],
            [[0.0]],
            [[0.1, 0.2]],
        );
        for bad in [f64::NAN, f64::INFINITY] {
            let ld = [[bad], [0.1]];
            let e = ModalController::<f64, 2, 1, 1>::try_new(ad, bd, ld, cd, dd, k).unwrap_err();
            assert_eq!(e, NonFiniteMatrix { matrix: "Ld" });
            assert_eq!(e.to_string(), "`Ld` contains NaN or infinite entries");
        }
        let e = ModalController::<f32, 2, 1, 1>::try_new(
            [[0.9, 0.0], [0.0, 0.9]],
            [[0.0], [1.0]],
            [[0.1], [0.1]],
            [[1.0, 0.0]],
            [[0.0]],
            [[f32::NAN, 0.2]],
        )
        .unwrap_err();
        assert_eq!(e.matrix, "K");
        assert!(ModalController::<f64, 2, 1, 1>::try_new(ad, bd, [[0.1], [0.1]], cd, dd, k).is_ok());
    }
}
