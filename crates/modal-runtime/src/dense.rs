//! The dense predictor-form controller: configuration and state apart.

use super::controller::{check_matrices, NonFiniteMatrix};
use super::fault::{Counters, Guard, Status};
use super::kernel::{predictor_step, DenseAd, ObserverRef, StateMut};
use super::layout::columns;
use super::Float;

/// The configuration of a dense predictor-form observer controller:
/// `NX` observer states ([eta_hat; eta_hat'], 2 per mode), `NY`
/// measurements, `NU` actuators; the matrices (stored by columns), the
/// [`Guard`]. Read-only while running: one configuration can drive any
/// number of [`DenseState`]s (channels).
#[derive(Clone, Debug, PartialEq)]
pub struct DenseConfig<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    ad: [[T; NX]; NX],
    bd: [[T; NX]; NU],
    ld: [[T; NX]; NY],
    cd: [[T; NY]; NX],
    dd: [[T; NY]; NU],
    k: [[T; NU]; NX],
    /// Force limits, sensor ranges and fault policy.
    pub guard: Guard<T, NY, NU>,
}

/// The state of one channel of a [`DenseConfig`]: plain data (can live
/// in a `static`), no scratch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseState<T: Float, const NX: usize, const NU: usize> {
    /// The estimate x_bar the next step starts from (the prediction of the
    /// state at the next sample).
    pub x: [T; NX],
    /// The force written last (N or N m).
    pub u_last: [T; NU],
    /// Saturation and fault counts.
    pub counters: Counters,
}

impl<T: Float, const NX: usize, const NU: usize> DenseState<T, NX, NU> {
    /// Zero estimate, zero force, no event.
    pub const fn new() -> Self {
        Self {
            x: [T::ZERO; NX],
            u_last: [T::ZERO; NU],
            counters: Counters::ZERO,
        }
    }
}

impl<T: Float, const NX: usize, const NU: usize> Default for DenseState<T, NX, NU> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> DenseConfig<T, NX, NY, NU> {
    /// From the row-major matrices: Ad (NX, NX), Bd (NX, NU), Ld (NX, NY),
    /// Cd (NY, NX), Dd (NY, NU), K (NU, NX); [`Guard::new`] (no limits).
    /// Taken as they are (`const`, for generated firmware whose matrices
    /// the design checked); [`Self::try_new`] refuses non-finite ones.
    pub const fn new(
        ad: [[T; NX]; NX],
        bd: [[T; NU]; NX],
        ld: [[T; NY]; NX],
        cd: [[T; NX]; NY],
        dd: [[T; NU]; NY],
        k: [[T; NX]; NU],
    ) -> Self {
        Self {
            ad: columns(&ad),
            bd: columns(&bd),
            ld: columns(&ld),
            cd: columns(&cd),
            dd: columns(&dd),
            k: columns(&k),
            guard: Guard::new(),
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

    /// Replaces the force limits, sensor ranges and fault policy.
    pub const fn with_guard(mut self, guard: Guard<T, NY, NU>) -> Self {
        self.guard = guard;
        self
    }

    /// The slice view the [kernel](crate::kernel) runs on.
    #[inline(always)]
    pub fn view(&self) -> ObserverRef<'_, T, DenseAd<'_, T>> {
        ObserverRef {
            ad: DenseAd(self.ad.as_flattened()),
            bd: self.bd.as_flattened(),
            ld: self.ld.as_flattened(),
            cd: self.cd.as_flattened(),
            dd: self.dd.as_flattened(),
            k: self.k.as_flattened(),
            guard: self.guard.view(),
        }
    }

    /// One sample of channel `state`: reads `y` (sensor units), writes the
    /// forces `u` (N or N m), updates the estimate; see the
    /// [crate docs](crate#the-predictor-form) and
    /// [`FaultPolicy`](crate::FaultPolicy) for a fault.
    #[inline(always)]
    pub fn step(&self, state: &mut DenseState<T, NX, NU>, y: &[T; NY], u: &mut [T; NU]) -> Status {
        let (mut innov, mut x_next) = ([T::ZERO; NY], [T::ZERO; NX]);
        predictor_step(
            &self.view(),
            StateMut {
                x: &mut state.x,
                u_last: &mut state.u_last,
                innov: &mut innov,
                x_next: &mut x_next,
                counters: &mut state.counters,
            },
            y,
            u,
        )
    }
}
