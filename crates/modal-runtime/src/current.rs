//! The current-estimator form (Franklin-Powell): the force of sample k
//! uses y_k, split into the latency path [`CurrentConfig::output`] and
//! [`CurrentConfig::update`].

use super::controller::{check_matrices, NonFiniteMatrix};
use super::fault::{Counters, Guard, Status};
use super::kernel::{current_output, current_update, precompute, CurrentMut, CurrentRef, DenseAd, ObserverRef};
use super::layout::columns;
use super::Float;

/// The configuration of a current-estimator observer controller
/// (dense): the predictor matrices Ad, Bd, Ld (= Ad M), Cd, Dd, K and the
/// host-computed G = (I - K M Dd)^-1 K M (NU, NY) and
/// H = (I - K M Dd)^-1 K (I - M Cd) (NU, NX); see the
/// [crate docs](crate#the-current-estimator-form).
#[derive(Clone, Debug, PartialEq)]
pub struct CurrentConfig<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    ad: [[T; NX]; NX],
    bd: [[T; NX]; NU],
    ld: [[T; NX]; NY],
    cd: [[T; NY]; NX],
    dd: [[T; NY]; NU],
    k: [[T; NU]; NX],
    g: [[T; NU]; NY],
    h: [[T; NU]; NX],
    /// Force limits, sensor ranges and fault policy.
    pub guard: Guard<T, NY, NU>,
}

/// The state of one channel of a [`CurrentConfig`]: plain data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurrentState<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    /// The prediction x_bar the next `output` corrects with its y
    /// ([`Self::estimate`]; set it with [`CurrentConfig::set_estimate`],
    /// which keeps v consistent).
    x: [T; NX],
    /// The force written last (N or N m).
    pub u_last: [T; NU],
    /// Saturation and fault counts.
    pub counters: Counters,
    /// v = -H x_bar (kept consistent with `x` by `update`, `reset` and
    /// [`CurrentConfig::set_estimate`]).
    v: [T; NU],
    /// The measurements `output` read, for `update`.
    y: [T; NY],
    /// `output` refused them.
    fault: bool,
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> CurrentState<T, NX, NY, NU> {
    /// Zero estimate (so v = 0), zero force, no event.
    pub const fn new() -> Self {
        Self {
            x: [T::ZERO; NX],
            u_last: [T::ZERO; NU],
            counters: Counters::ZERO,
            v: [T::ZERO; NU],
            y: [T::ZERO; NY],
            fault: false,
        }
    }
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> CurrentState<T, NX, NY, NU> {
    /// The prediction x_bar the next `output` starts from.
    pub fn estimate(&self) -> &[T; NX] {
        &self.x
    }

    /// Zero estimate and force (so v = 0); the counters stay.
    pub fn reset(&mut self) {
        let counters = self.counters;
        *self = Self::new();
        self.counters = counters;
    }
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> Default for CurrentState<T, NX, NY, NU> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> CurrentConfig<T, NX, NY, NU> {
    /// From the row-major matrices (shapes as [`DenseConfig::new`](crate::DenseConfig::new),
    /// with `ld` = Ad M) and G (NU, NY), H (NU, NX); [`Guard::new`].
    #[allow(clippy::too_many_arguments)]
    pub const fn new(
        ad: [[T; NX]; NX],
        bd: [[T; NU]; NX],
        ld: [[T; NY]; NX],
        cd: [[T; NX]; NY],
        dd: [[T; NU]; NY],
        k: [[T; NX]; NU],
        g: [[T; NY]; NU],
        h: [[T; NX]; NU],
    ) -> Self {
        Self {
            ad: columns(&ad),
            bd: columns(&bd),
            ld: columns(&ld),
            cd: columns(&cd),
            dd: columns(&dd),
            k: columns(&k),
            g: columns(&g),
            h: columns(&h),
            guard: Guard::new(),
        }
    }

    /// [`Self::new`] after [`check_matrices`] (G and H named `"G"`, `"H"`).
    #[allow(clippy::too_many_arguments)]
    pub fn try_new(
        ad: [[T; NX]; NX],
        bd: [[T; NU]; NX],
        ld: [[T; NY]; NX],
        cd: [[T; NX]; NY],
        dd: [[T; NU]; NY],
        k: [[T; NX]; NU],
        g: [[T; NY]; NU],
        h: [[T; NX]; NU],
    ) -> Result<Self, NonFiniteMatrix> {
        check_matrices(&[
            ("Ad", ad.as_flattened()),
            ("Bd", bd.as_flattened()),
            ("Ld", ld.as_flattened()),
            ("Cd", cd.as_flattened()),
            ("Dd", dd.as_flattened()),
            ("K", k.as_flattened()),
            ("G", g.as_flattened()),
            ("H", h.as_flattened()),
        ])?;
        Ok(Self::new(ad, bd, ld, cd, dd, k, g, h))
    }

    /// Replaces the force limits, sensor ranges and fault policy.
    pub const fn with_guard(mut self, guard: Guard<T, NY, NU>) -> Self {
        self.guard = guard;
        self
    }

    /// The slice view the [kernel](crate::kernel) runs on.
    #[inline(always)]
    pub fn view(&self) -> CurrentRef<'_, T, DenseAd<'_, T>> {
        CurrentRef {
            observer: ObserverRef {
                ad: DenseAd(self.ad.as_flattened()),
                bd: self.bd.as_flattened(),
                ld: self.ld.as_flattened(),
                cd: self.cd.as_flattened(),
                dd: self.dd.as_flattened(),
                k: self.k.as_flattened(),
                guard: self.guard.view(),
            },
            g: self.g.as_flattened(),
            h: self.h.as_flattened(),
        }
    }

    /// The latency path of sample k: reads y_k, writes the forces
    /// u_k = clamp(v - G y_k) (one NU x NY product and the clamp). Call
    /// [`Self::update`] after the forces are written, before the next
    /// `output`.
    #[inline(always)]
    pub fn output(&self, state: &mut CurrentState<T, NX, NY, NU>, y: &[T; NY], u: &mut [T; NU]) -> Status {
        current_output(&self.view(), Self::parts(state), y, u)
    }

    /// The rest of sample k: x_bar <- Ad x_bar + Bd u_k + Ld e_k, then
    /// v <- -H x_bar for the next [`Self::output`].
    #[inline(always)]
    pub fn update(&self, state: &mut CurrentState<T, NX, NY, NU>) {
        let (mut innov, mut x_next) = ([T::ZERO; NY], [T::ZERO; NX]);
        current_update(&self.view(), Self::parts(state), &mut innov, &mut x_next);
    }

    /// `output` then `update`.
    #[inline]
    pub fn step(&self, state: &mut CurrentState<T, NX, NY, NU>, y: &[T; NY], u: &mut [T; NU]) -> Status {
        let status = self.output(state, y, u);
        self.update(state);
        status
    }

    /// Sets the prediction x_bar of channel `state` (and its v).
    pub fn set_estimate(&self, state: &mut CurrentState<T, NX, NY, NU>, x: [T; NX]) {
        state.x = x;
        precompute(self.h.as_flattened(), &state.x, &mut state.v);
    }

    #[inline(always)]
    fn parts(state: &mut CurrentState<T, NX, NY, NU>) -> CurrentMut<'_, T> {
        CurrentMut {
            x: &mut state.x,
            u_last: &mut state.u_last,
            v: &mut state.v,
            y: &mut state.y,
            fault: &mut state.fault,
            counters: &mut state.counters,
        }
    }
}
