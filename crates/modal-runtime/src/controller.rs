//! The discrete modal controller: observer, control law and saturation.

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

/// One sample of the predictor-form modal observer controller on flat
/// row-major slices. Sizes: `ad` nx*nx, `bd` nx*nu, `ld` nx*ny, `cd` ny*nx,
/// `dd` ny*nu, `k` nu*nx, `u_min`/`u_max`/`u` nu, `y`/`innov` ny, `x`/`x_next` nx.
///
/// u = clamp(-K x, u_min, u_max); e = y - Cd x - Dd u;
/// x <- Ad x + Bd u + Ld e. Sums run in index order, so every caller gets
/// the same rounding. `innov` and `x_next` are scratch.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn step_slices<T: Float>(
    ad: &[T],
    bd: &[T],
    ld: &[T],
    cd: &[T],
    dd: &[T],
    k: &[T],
    u_min: &[T],
    u_max: &[T],
    x: &mut [T],
    y: &[T],
    u: &mut [T],
    innov: &mut [T],
    x_next: &mut [T],
) {
    let (nx, ny, nu) = (x.len(), y.len(), u.len());
    for i in 0..nu {
        let row = &k[i * nx..(i + 1) * nx];
        let mut acc = T::ZERO;
        for j in 0..nx {
            acc = acc - row[j] * x[j];
        }
        if acc > u_max[i] {
            acc = u_max[i];
        }
        if acc < u_min[i] {
            acc = u_min[i];
        }
        u[i] = acc;
    }
    for i in 0..ny {
        let mut acc = y[i];
        let crow = &cd[i * nx..(i + 1) * nx];
        for j in 0..nx {
            acc = acc - crow[j] * x[j];
        }
        let drow = &dd[i * nu..(i + 1) * nu];
        for j in 0..nu {
            acc = acc - drow[j] * u[j];
        }
        innov[i] = acc;
    }
    for i in 0..nx {
        let mut acc = T::ZERO;
        let arow = &ad[i * nx..(i + 1) * nx];
        for j in 0..nx {
            acc = acc + arow[j] * x[j];
        }
        let brow = &bd[i * nu..(i + 1) * nu];
        for j in 0..nu {
            acc = acc + brow[j] * u[j];
        }
        let lrow = &ld[i * ny..(i + 1) * ny];
        for j in 0..ny {
            acc = acc + lrow[j] * innov[j];
        }
        x_next[i] = acc;
    }
    x.copy_from_slice(x_next);
}

/// A discrete modal observer controller with compile-time sizes: `NX`
/// observer states (2 per observed mode, [eta_hat; eta_hat']), `NY`
/// measurements, `NU` actuators. Plain data, no allocation, `Copy`-able
/// matrices; see the [module docs](super) for the update.
#[derive(Clone, Debug)]
pub struct ModalController<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    /// (NX, NX) discrete state transition Ad = exp(A_o Ts).
    pub ad: [[T; NX]; NX],
    /// (NX, NU) discrete input matrix Bd (zero-order hold).
    pub bd: [[T; NU]; NX],
    /// (NX, NY) discrete observer gain Ld (predictor form).
    pub ld: [[T; NY]; NX],
    /// (NY, NX) output matrix of the observer modes.
    pub cd: [[T; NX]; NY],
    /// (NY, NU) feedthrough of the observer modes (acceleration sensors).
    pub dd: [[T; NU]; NY],
    /// (NU, NX) state-feedback gain: u = -K x_hat (N per unit modal state).
    pub k: [[T; NX]; NU],
    /// Lower force limits (N or N m).
    pub u_min: [T; NU],
    /// Upper force limits (N or N m).
    pub u_max: [T; NU],
    x_hat: [T; NX],
    x_next: [T; NX],
    innov: [T; NY],
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> ModalController<T, NX, NY, NU> {
    /// A controller from its matrices, without force limits and with a zero
    /// initial estimate. The matrices are taken as they are (a `const fn`
    /// for generated firmware, whose matrices the design checked);
    /// [`Self::try_new`] refuses non-finite ones.
    pub const fn new(
        ad: [[T; NX]; NX],
        bd: [[T; NU]; NX],
        ld: [[T; NY]; NX],
        cd: [[T; NX]; NY],
        dd: [[T; NU]; NY],
        k: [[T; NX]; NU],
    ) -> Self {
        Self {
            ad,
            bd,
            ld,
            cd,
            dd,
            k,
            u_min: [T::LOWEST; NU],
            u_max: [T::MAX; NU],
            x_hat: [T::ZERO; NX],
            x_next: [T::ZERO; NX],
            innov: [T::ZERO; NY],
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
        check_matrices(&[
            ("Ad", ad.as_flattened()),
            ("Bd", bd.as_flattened()),
            ("Ld", ld.as_flattened()),
            ("Cd", cd.as_flattened()),
            ("Dd", dd.as_flattened()),
            ("K", k.as_flattened()),
        ])?;
        Ok(Self::new(ad, bd, ld, cd, dd, k))
    }

    /// Sets symmetric or asymmetric force limits (N or N m).
    pub fn with_limits(mut self, u_min: [T; NU], u_max: [T; NU]) -> Self {
        self.u_min = u_min;
        self.u_max = u_max;
        self
    }

    /// Sets the observer estimate (e.g. a known initial state).
    pub fn set_estimate(&mut self, x_hat: [T; NX]) {
        self.x_hat = x_hat;
    }

    /// One sample: see [`ControllerStep::step`]. Panics if the slices are
    /// not NY and NU long.
    #[inline]
    pub fn step(&mut self, measurements: &[T], forces_out: &mut [T]) {
        let y: &[T; NY] = measurements.try_into().expect("measurements must have NY entries");
        let u: &mut [T; NU] = forces_out.try_into().expect("forces_out must have NU entries");
        self.step_arrays(y, u);
    }

    /// One sample on arrays (no length checks at run time).
    #[inline]
    pub fn step_arrays(&mut self, measurements: &[T; NY], forces_out: &mut [T; NU]) {
        step_slices(
            self.ad.as_flattened(),
            self.bd.as_flattened(),
            self.ld.as_flattened(),
            self.cd.as_flattened(),
            self.dd.as_flattened(),
            self.k.as_flattened(),
            &self.u_min,
            &self.u_max,
            &mut self.x_hat,
            measurements,
            forces_out,
            &mut self.innov,
            &mut self.x_next,
        );
    }

    /// Zeroes the observer estimate.
    pub fn reset(&mut self) {
        self.x_hat = [T::ZERO; NX];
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
        &self.x_hat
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
