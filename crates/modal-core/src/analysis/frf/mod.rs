//! Exact frequency response functions (FRF) of the modal plant and of the
//! closed loop, at any frequencies (Hz).
//!
//! # Open loop: the modal pole-residue sum
//!
//! For sensor i and input j (actuator or disturbance),
//!
//! H_ij(jw) = D_ij + sum_r phi_s[i, r] b[r, j] q_i(w) / (omega_r^2 - w^2 + 2 i zeta_r omega_r w)
//!
//! with q = 1 for a displacement sensor, jw for velocity and (jw)^2 for
//! acceleration. The acceleration form needs no separate D: since
//! s^2 / (s^2 + 2 zeta omega s + omega^2) = 1 - (omega^2 + 2 zeta omega s) / (...),
//! it equals C (jwI - A)^-1 B + D of [`ModalPlant::matrices`](crate::plant::ModalPlant::matrices) exactly.
//! Cost O(m n_out n_in) per frequency, no factorisation.
//!
//! # Closed loop
//!
//! Two routes, chosen by accuracy (figures: tests/frf.rs and
//! docs/benchmarks-frf.md, on the thesis 5.2.2.1 loop with an observer on all
//! 6 modes at 5x, 24 states, matrix entries from 1e-2 to 8e12):
//!
//! **[`LoopFrf`], the structured route (recommended for loops built by
//! `closed_loop`)**: the loop's transfer functions from the plant's and the
//! observer's modal 2x2 resolvents (closed form), closed by the Woodbury
//! identity with solves of size n_sensors + n_actuators only. Relative error
//! about 6e-9 against a 50-digit reference of the assembled matrix (the
//! rounding of the assembled entries themselves is of that order), and the
//! fastest: about 50 us for 1000 frequencies. It also gives the responses
//! from the control input (u = -K x_hat + v) and to the actuator forces.
//!
//! **[`StateSpaceFrf`], the general route**: any real (A, B, C, D), after an
//! exact power-of-two balancing of A (`Balancing`). Kernels:
//!
//! - [`ResolventMethod::Eigen`]: A = V diag(lambda) V^-1, H = D + sum_k
//!   (C v_k)(w_k^T B) / (jw - lambda_k), summed per conjugate pair as one
//!   real-coefficient second-order term, vectorised over frequencies.
//!   Accurate to about eps * kappa * |A| / |jw - lambda| with kappa the
//!   eigenvalue condition numbers: 1e-13 on true-state loops, but 2e-3 on
//!   the observer loop above (kappa = 7.6e7).
//! - [`ResolventMethod::Hessenberg`]: orthogonal reduction H = Q^T A Q once
//!   (faer's blocked Householder `hessenberg_in_place`), one O(n^2)
//!   Hessenberg LU per frequency (Laub 1981, SLICOT TB05AD). Normwise
//!   backward stable, but the orthogonal mixing of entries of very
//!   different size costs 2e-3 relative on the observer loop (tests/frf.rs;
//!   the hand-written reduction this replaced: 5e-4; LAPACK's `gehrd`:
//!   3.5e-5): rounding of the reduction amplified by the loop's conditioning.
//! - [`ResolventMethod::DenseLu`]: faer's LU with partial
//!   pivoting of (jwI - A) per frequency, O(n^3): 2e-8 on the observer loop,
//!   as accurate as python-control's per-frequency solve, and as slow.
//! - [`ResolventMethod::Auto`] (default): at the first evaluation, compares
//!   the Eigen kernel (if max kappa <= 1e6) and then the
//!   Hessenberg kernel with DenseLu at check frequencies (both ends and the
//!   middle of the request, and every pole's damped frequency in its range),
//!   and keeps the first within 1e-6; else DenseLu. Which one
//!   ran is reported by [`StateSpaceFrf::method`].
//!
//! # Stability guard
//!
//! A frequency response is the steady-state response only for a stable
//! system: [`StateSpaceFrf::new`] (hence [`closed_loop_frf`]) refuses a
//! system with an eigenvalue of real part >= 0, [`LoopFrf::new`] a
//! [`ClosedLoop`](crate::analysis::closed_loop::ClosedLoop) that is not stable, both with [`FrfError::Unstable`], and
//! [`plant_frf`] refuses negative damping. So no dB figure of an unstable
//! loop leaves this module.
//!
//! # Layout
//!
//! `modal` (the open-loop modal sum), `structured` ([`LoopFrf`]),
//! `state_space` ([`StateSpaceFrf`] and its `Auto` choice) with its
//! kernels `eigen` and `hessenberg` (the dense one is in
//! `state_space`), `response` (the sampled [`Frf`] and frequency grids)
//! and `solve` (the small allocation-free complex solver shared with
//! `analysis::robust`).

mod eigen;
mod hessenberg;
mod modal;
mod response;
mod solve;
mod state_space;
mod structured;

pub use modal::{plant_frf, PlantInput};
pub use response::{linspace, logspace, magnitude_db, unwrap_deg, Frf};
pub(crate) use solve::lu_solve;
pub use state_space::{closed_loop_frf, closed_loop_resolvent, ClosedLoopOutput, ResolventMethod, StateSpaceFrf};
pub use structured::{LoopFrf, LoopResponse};

use crate::error::ArgumentError;
use faer::MatRef;

/// What is wrong with an FRF request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FrfError {
    /// A bad argument (a matrix of the wrong shape, NaN in a matrix or in
    /// `frequencies_hz`), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// The system is not asymptotically stable: its frequency response is
    /// not a steady-state response, and no figure is produced.
    #[error("the system is unstable (largest eigenvalue real part {max_real_part:.6e} 1/s): no frequency response")]
    Unstable {
        /// Largest real part of the eigenvalues (1/s), >= 0; for a plant,
        /// the most negative -zeta_r omega_r.
        max_real_part: f64,
    },
    /// A frequency at the resonance of an undamped mode, where the
    /// response is infinite.
    #[error(
        "`frequencies_hz`: {frequency_hz} Hz is the resonance of mode {mode}, which has no damping: the response \
         is infinite there; give the mode damping or leave that frequency out"
    )]
    UndampedResonance {
        /// The frequency (Hz).
        frequency_hz: f64,
        /// The mode number.
        mode: u32,
    },
    /// The eigenvalue solver failed.
    #[error("the eigendecomposition failed")]
    NoConvergence,
}

impl crate::error::Classify for FrfError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::NoConvergence => ErrorKind::Computation,
            Self::Argument(_) | Self::Unstable { .. } | Self::UndampedResonance { .. } => ErrorKind::Input,
        }
    }
}

/// The frequencies (Hz) must be finite, and the (n_freq, n_out, n_in)
/// complex response within the memory limit.
pub(crate) fn check_frequencies(freqs_hz: &[f64], n_out: usize, n_in: usize) -> Result<(), FrfError> {
    ArgumentError::check_finite("frequencies_hz", freqs_hz)?;
    let per = 16 * (n_out as u128) * (n_in as u128) + 8;
    crate::memory::check(
        "frequencies_hz",
        freqs_hz.len() as u128,
        "frequencies",
        per,
        "ask for fewer frequencies",
    )?;
    Ok(())
}

pub(crate) fn row_major(m: MatRef<'_, f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}
