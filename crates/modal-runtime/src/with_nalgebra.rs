//! `nalgebra` interop (feature `nalgebra`, `no_std`): build the controller
//! and the plant step from `SMatrix` and step them on `SVector`, for
//! firmware that already keeps its matrices in nalgebra. The steps are the
//! array kernels themselves, so the results are bit-identical.

use crate::controller::{ModalController, NonFiniteMatrix};
use crate::plant::{ModeUpdate, PlantStep};
use crate::Float;
use nalgebra::{SMatrix, SVector, Scalar};

/// The rows of `m` as a row-major array.
fn rows<T: Float + Scalar, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> [[T; C]; R] {
    core::array::from_fn(|i| core::array::from_fn(|j| m[(i, j)]))
}

impl<T: Float + Scalar, const NX: usize, const NY: usize, const NU: usize> ModalController<T, NX, NY, NU> {
    /// [`ModalController::try_new`] from nalgebra matrices of the same
    /// shapes: `ad` (NX, NX), `bd` (NX, NU), `ld` (NX, NY), `cd` (NY, NX),
    /// `dd` (NY, NU), `k` (NU, NX).
    pub fn from_nalgebra(
        ad: &SMatrix<T, NX, NX>,
        bd: &SMatrix<T, NX, NU>,
        ld: &SMatrix<T, NX, NY>,
        cd: &SMatrix<T, NY, NX>,
        dd: &SMatrix<T, NY, NU>,
        k: &SMatrix<T, NU, NX>,
    ) -> Result<Self, NonFiniteMatrix> {
        Self::try_new(rows(ad), rows(bd), rows(ld), rows(cd), rows(dd), rows(k))
    }

    /// One sample ([`ModalController::step_arrays`]): the forces (N or N m)
    /// for the measurements `y`.
    #[inline]
    pub fn step_vector(&mut self, y: &SVector<T, NY>) -> SVector<T, NU> {
        let mut u = [T::ZERO; NU];
        self.step_arrays(&y.data.0[0], &mut u);
        SVector::from(u)
    }
}

impl<T: Float + Scalar, const NM: usize, const NU: usize, const NY: usize> PlantStep<T, NM, NU, NY> {
    /// [`PlantStep::new`] from nalgebra matrices: `input` (NM, NU),
    /// `c_eta` and `c_vel` (NY, NM), `d` (NY, NU).
    pub fn from_nalgebra(
        update: ModeUpdate<T, NM>,
        input: &SMatrix<T, NM, NU>,
        c_eta: &SMatrix<T, NY, NM>,
        c_vel: &SMatrix<T, NY, NM>,
        d: &SMatrix<T, NY, NU>,
    ) -> Result<Self, NonFiniteMatrix> {
        Self::new(update, rows(input), rows(c_eta), rows(c_vel), rows(d))
    }

    /// One sample ([`PlantStep::step`]): applies `u`, returns the sensor
    /// readings at the end of the sample.
    #[inline]
    pub fn step_vector(&mut self, u: &SVector<T, NU>) -> SVector<T, NY> {
        let mut y = [T::ZERO; NY];
        self.step(&u.data.0[0], &mut y);
        SVector::from(y)
    }
}
