//! The modal-structured predictor-form controller: Ad as one 2x2 block
//! per observer mode (4 numbers), the thin Bd, Ld, Cd, Dd, K dense.

use super::controller::{check_matrices, NonFiniteMatrix};
use super::fault::{Counters, Guard, Status};
use super::kernel::{predictor_step, ModalAd, ObserverRef, StateMut};
use super::layout::{columns, state_col_columns, state_row_columns};
use super::Float;

/// The configuration of a predictor-form observer controller on `NM`
/// modes whose Ad is block diagonal in modal coordinates (state
/// [eta (NM); eta' (NM)], so 2 NM states), `NY` measurements, `NU`
/// actuators. The step is the dense one ([`DenseConfig`](crate::DenseConfig))
/// with the Ad product replaced by 4 NM multiplications; on the same
/// matrices it gives the same numbers (the dense sums only add exact zeros).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalBlockConfig<T: Float, const NM: usize, const NY: usize, const NU: usize> {
    /// [p11 (NM); p12 (NM); p21 (NM); p22 (NM)].
    phi: [[T; NM]; 4],
    bd: [[[T; NM]; 2]; NU],
    ld: [[[T; NM]; 2]; NY],
    cd: [[[T; NY]; NM]; 2],
    dd: [[T; NY]; NU],
    k: [[[T; NU]; NM]; 2],
    /// Force limits, sensor ranges and fault policy.
    pub guard: Guard<T, NY, NU>,
}

/// The state of one channel of a [`ModalBlockConfig`]: plain data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalBlockState<T: Float, const NM: usize, const NU: usize> {
    /// The estimate x_bar: `x[0]` the modal displacements eta, `x[1]` the
    /// velocities eta' (`x.as_flattened()` is the dense form's state).
    pub x: [[T; NM]; 2],
    /// The force written last (N or N m).
    pub u_last: [T; NU],
    /// Saturation and fault counts.
    pub counters: Counters,
}

impl<T: Float, const NM: usize, const NU: usize> ModalBlockState<T, NM, NU> {
    /// Zero estimate, zero force, no event.
    pub const fn new() -> Self {
        Self {
            x: [[T::ZERO; NM]; 2],
            u_last: [T::ZERO; NU],
            counters: Counters::ZERO,
        }
    }
}

impl<T: Float, const NM: usize, const NU: usize> Default for ModalBlockState<T, NM, NU> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Float, const NM: usize, const NY: usize, const NU: usize> ModalBlockConfig<T, NM, NY, NU> {
    /// From `blocks[r] = [p11, p12, p21, p22]`, the 2x2 block of Ad of mode
    /// r (rows/columns r and NM + r of the dense Ad), and the dense
    /// matrices with the state index split by half (`[0]` eta, `[1]` eta'):
    /// `bd[h][r][j]` = Bd(h NM + r, j), `ld[h][r][i]` = Ld(h NM + r, i),
    /// `cd[i][h][r]` = Cd(i, h NM + r), `dd[i][j]` = Dd(i, j),
    /// `k[j][h][r]` = K(j, h NM + r). [`Guard::new`] (no limits).
    pub const fn new(
        blocks: [[T; 4]; NM],
        bd: [[[T; NU]; NM]; 2],
        ld: [[[T; NY]; NM]; 2],
        cd: [[[T; NM]; 2]; NY],
        dd: [[T; NU]; NY],
        k: [[[T; NM]; 2]; NU],
    ) -> Self {
        Self {
            phi: columns(&blocks),
            bd: state_row_columns(&bd),
            ld: state_row_columns(&ld),
            cd: state_col_columns(&cd),
            dd: columns(&dd),
            k: state_col_columns(&k),
            guard: Guard::new(),
        }
    }

    /// [`Self::new`] after [`check_matrices`] (the blocks named `"Ad"`).
    pub fn try_new(
        blocks: [[T; 4]; NM],
        bd: [[[T; NU]; NM]; 2],
        ld: [[[T; NY]; NM]; 2],
        cd: [[[T; NM]; 2]; NY],
        dd: [[T; NU]; NY],
        k: [[[T; NM]; 2]; NU],
    ) -> Result<Self, NonFiniteMatrix> {
        check_matrices(&[
            ("Ad", blocks.as_flattened()),
            ("Bd", bd.as_flattened().as_flattened()),
            ("Ld", ld.as_flattened().as_flattened()),
            ("Cd", cd.as_flattened().as_flattened()),
            ("Dd", dd.as_flattened()),
            ("K", k.as_flattened().as_flattened()),
        ])?;
        Ok(Self::new(blocks, bd, ld, cd, dd, k))
    }

    /// Replaces the force limits, sensor ranges and fault policy.
    pub const fn with_guard(mut self, guard: Guard<T, NY, NU>) -> Self {
        self.guard = guard;
        self
    }

    /// The slice view the [kernel](crate::kernel) runs on.
    #[inline(always)]
    pub fn view(&self) -> ObserverRef<'_, T, ModalAd<'_, T>> {
        ObserverRef {
            ad: ModalAd(self.phi.as_flattened()),
            bd: self.bd.as_flattened().as_flattened(),
            ld: self.ld.as_flattened().as_flattened(),
            cd: self.cd.as_flattened().as_flattened(),
            dd: self.dd.as_flattened(),
            k: self.k.as_flattened().as_flattened(),
            guard: self.guard.view(),
        }
    }

    /// One sample of channel `state`, as [`DenseConfig::step`](crate::DenseConfig::step).
    #[inline(always)]
    pub fn step(&self, state: &mut ModalBlockState<T, NM, NU>, y: &[T; NY], u: &mut [T; NU]) -> Status {
        let (mut innov, mut x_next) = ([T::ZERO; NY], [[T::ZERO; NM]; 2]);
        predictor_step(
            &self.view(),
            StateMut {
                x: state.x.as_flattened_mut(),
                u_last: &mut state.u_last,
                innov: &mut innov,
                x_next: x_next.as_flattened_mut(),
                counters: &mut state.counters,
            },
            y,
            u,
        )
    }
}
