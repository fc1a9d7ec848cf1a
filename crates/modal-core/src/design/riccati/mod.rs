//! Continuous and discrete algebraic Riccati equations.
//!
//! * [`care`]: `A^T X + X A - (X B + S) R^-1 (B^T X + S^T) + Q = 0`
//!   (python-control `care` / SciPy `solve_continuous_are` semantics);
//! * [`dare`]: `A^T X A - X - (A^T X B + S) (R + B^T X B)^-1 (B^T X A + S^T)
//!   + Q = 0` (SciPy `solve_discrete_are` semantics).
//!
//! Shapes: `A` is `n x n`, `B` is `n x m`, `Q` is `n x n` symmetric, `R` is
//! `m x m` symmetric positive definite, `S` (optional, zero if `None`) is
//! `n x m`. The stabilising solution `X` (`n x n`, symmetric) is returned in
//! a [`RiccatiSolution`] together with the gain `K = R^-1 (B^T X + S^T)`
//! (continuous) or `K = (R + B^T X B)^-1 (B^T X A + S^T)` (discrete), a
//! relative residual, a condition estimate and the closed-loop eigenvalues
//! `eig(A - B K)`.
//!
//! # Methods
//!
//! [`CareMethod::Schur`] (Laub's Schur method): symplectic balancing
//! (`Balancing::symplectic`) and a scalar scaling of `Q` and `G`, then the
//! real Schur form of the balanced Hamiltonian `[[A, -G], [-Q, -A^T]]` by
//! this crate's Hessenberg / Francis QR (`schur_in_place`) when `R` is
//! well conditioned (`cond(R) <= 1e6`); otherwise
//! (or if that fails) the QZ form (`qz`) of the extended `(2n+m)` pencil
//! compressed to `2n x 2n` by a QR factorisation of its last `m` columns
//! (Van Dooren / Arnold-Laub, as SLICOT `sb02od` and SciPy; no inverse of
//! `R` is formed). Then reordering of the stable eigenvalues to the top by
//! block swaps (standard swaps, `schur_reorder::reorder`, on the Schur
//! form of the Hamiltonian; generalized swaps, `qz_reorder::reorder`, on the QZ form),
//! `X = U21 U11^-1` by LU, symmetrisation, and
//! up to [`RiccatiSettings::refine_steps`] Newton-Kleinman
//! defect-correction steps (each a Bartels-Stewart Lyapunov solve, accepted
//! only if it lowers the residual).
//!
//! [`CareMethod::EigenNewton`]: an orthonormal basis of the stable
//! invariant subspace of the balanced Hamiltonian from its eigenvectors
//! (faer's `eigen()`, multishift QR, much faster than faer's QZ at large
//! sizes), `X0 = U21 U11^-1`, then Newton-Kleinman defect correction to
//! convergence; each correction solves a Lyapunov equation with the
//! closed-loop matrix through its eigendecomposition. The correction is
//! small, so the eigenvector conditioning only slows convergence; the final
//! residual is at machine precision as for the Schur path.
//!
//! [`CareMethod::Doubling`]: the structured doubling algorithm
//! (`doubling`: Cayley transform, then the SDA recursion on
//! `n x n` matrices with LU solves and products only, blocked SIMD kernels
//! of faer), then the same Newton-Kleinman refinement. Converged results
//! whose closed loop has eigenvalues within `1e-6` (relative) of the axis
//! are refused ([`RiccatiError::DoublingBreakdown`]): this path has no
//! eigenvalue test of the Hamiltonian.
//!
//! [`CareMethod::Auto`] (default) uses `Doubling` for
//! `n < 256`, and above it if the spectral spread estimated
//! from norms of `A` and `A^-1` is at most
//! `1e3`, else `EigenNewton`; if a path fails or
//! does not reach a relative residual of `1e-12`, it
//! falls back to `EigenNewton` (for `n >= 30`, once)
//! and then to `Schur`, whose eigenvalue tests give the typed error when no
//! stabilising solution exists. A result that passes is the stabilising
//! solution: backward error below `1e-12` and a stable closed loop away
//! from the axis. The thresholds were chosen by measurement on this
//! project's 2-core benchmark machine (`docs/benchmarks-riccati.md`,
//! section "Doubling"): Doubling is the fastest path at n = 10, 20 and 100
//! on the modal and the random systems (0.5x-0.75x of Schur, 0.4x-0.8x of
//! EigenNewton) and at n = 400 on the random one (0.55x), but at n = 400
//! on the modal one it needs 21 doubling steps and takes 1.2x the time of
//! EigenNewton; the modal crossover lies between n = 200 and 300.
//!
//! [`dare`] uses the Schur method on the extended symplectic pencil.
//!
//! [`CareMethod::Pencil`] ([`care_general`], [`dare_general`]; module
//! `pencil`): the descriptor equations (`E != I`), a DARE whose `R` is only
//! positive semidefinite, and the anti-stabilising solution
//! ([`RiccatiSettings::stabilizing`]) by the QZ of SciPy's extended
//! `(2n+m)` pencil with `E`, then one Newton step.
//!
//! # Errors
//!
//! Inputs are validated (shapes, finiteness, symmetry of `Q` and `R`,
//! positive definiteness of `R`); a missing stabilising solution is
//! reported as [`RiccatiError::EigenvaluesOnBoundary`] (eigenvalues within
//! `10 eps * ||H||` of the imaginary axis / unit circle),
//! [`RiccatiError::NoStabilizingSolution`] (wrong number of stable
//! eigenvalues), [`RiccatiError::NotStabilizable`] (singular `U11`) or
//! [`RiccatiError::NotStabilizing`] (the final closed loop is not stable).
//! No function in this module panics on bad input.
//!
//! # Layout
//!
//! This module holds the public entries and the `Auto` policy; by concern:
//! `settings` (method, settings and solution types), `error`, `data`
//! (validation, scaling, the Hamiltonian), `subspace` (boundary tests,
//! stable-subspace selection, `X = U21 U11^-1`), `schur` and `eigen` (the
//! two invariant-subspace routes), `doubling` (the SDA route) and
//! `refine` (residuals, Newton defect correction, final checks). The
//! dependencies run one way: `error` <- `data` <- `subspace` <- the routes
//! <- this module, with `refine` after `settings`.

mod data;
mod doubling;
mod eigen;
mod error;
mod pencil;
mod refine;
mod schur;
mod settings;
mod subspace;
#[cfg(test)]
mod tests;

pub use error::RiccatiError;
pub use settings::{CareMethod, RiccatiSettings, RiccatiSolution};

use crate::error::ArgumentError;
use data::{care_boundary_norm, check, Checked, Data};
use eigen::care_eigen_initial;
use faer::{Mat, MatRef};
use pencil::{check_e, General};
use refine::{finish, refine};
use schur::{care_schur_initial, dare_schur_initial};
use subspace::near_axis;

/// State dimension from which [`CareMethod::EigenNewton`] is the
/// fallback of [`CareMethod::Doubling`] under [`CareMethod::Auto`] (below,
/// [`CareMethod::Schur`] is), and from which the Newton steps of the
/// doubling path use eigendecomposition Lyapunov solves.
const EIGEN_NEWTON_MIN_N: usize = 30;

/// State dimension from which [`CareMethod::Auto`] uses
/// [`CareMethod::Doubling`] only if the estimated spectral spread is at
/// most `1e3`, else
/// [`CareMethod::EigenNewton`] (measured crossover on the modal benchmark
/// systems between n = 200 and n = 300, `docs/benchmarks-riccati.md`).
const DOUBLING_MAX_N: usize = 256;

/// Relative residual that [`CareMethod::Doubling`] and
/// [`CareMethod::EigenNewton`] must reach under [`CareMethod::Auto`],
/// otherwise the next method is used.
const AUTO_FALLBACK_RESIDUAL: f64 = 1e-12;

fn care_schur(d: &Data<'_>, st: &RiccatiSettings) -> Result<RiccatiSolution, RiccatiError> {
    let x0 = care_schur_initial(d, st.balance)?;
    let refined = refine(d, x0, st.refine_steps, false, false)?;
    finish(d, refined, CareMethod::Schur, care_boundary_norm(d), false)
}

fn care_eigen_newton(d: &Data<'_>, st: &RiccatiSettings) -> Result<RiccatiSolution, RiccatiError> {
    let x0 = care_eigen_initial(d, st.balance)?;
    let refined = refine(d, x0, st.newton_max_iter, true, false)?;
    finish(d, refined, CareMethod::EigenNewton, care_boundary_norm(d), false)
}

/// The doubling path; it declines (an error) when the estimated spectral
/// spread exceeds `max_spread` (see [`doubling::DOUBLING_MAX_SPREAD`]).
fn care_doubling(d: &Data<'_>, st: &RiccatiSettings, max_spread: f64) -> Result<RiccatiSolution, RiccatiError> {
    let (x0, sda_steps) = doubling::care_doubling_initial(d, st.balance, max_spread)?;
    let refined = refine(d, x0, st.refine_steps, d.n >= EIGEN_NEWTON_MIN_N, false)?;
    let sol = finish(d, refined, CareMethod::Doubling, care_boundary_norm(d), false)?;
    // No eigenvalue test of the Hamiltonian on this path: a closed loop
    // with eigenvalues near the axis cannot be certified (CAREX 2.5 with
    // eps = 0, no stabilising solution, converges to -1.7e-8 +- i).
    if !near_axis(&sol.closed_loop_eigs).is_empty() {
        return Err(RiccatiError::DoublingBreakdown { iteration: sda_steps });
    }
    Ok(sol)
}

/// Solves the continuous-time algebraic Riccati equation
/// `A^T X + X A - (X B + S) R^-1 (B^T X + S^T) + Q = 0` for the stabilising
/// `X` with default [`RiccatiSettings`] (see the module documentation).
///
/// Shapes: `a` `n x n`, `b` `n x m`, `q` `n x n`, `r` `m x m`, `s` `n x m`.
///
/// # Errors
/// See [`RiccatiError`].
pub fn care(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
) -> Result<RiccatiSolution, RiccatiError> {
    care_with(a, b, q, r, s, &RiccatiSettings::default())
}

/// [`care`] with explicit settings (method, balancing, refinement).
///
/// # Errors
/// See [`RiccatiError`].
pub fn care_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    settings: &RiccatiSettings,
) -> Result<RiccatiSolution, RiccatiError> {
    care_general(a, b, q, r, s, None, settings)
}

/// The generalized (descriptor) continuous-time equation
/// `A^T X E + E^T X A - (E^T X B + S) R^-1 (B^T X E + S^T) + Q = 0`
/// (python-control `care(A, B, Q, R, S, E)`, SciPy
/// `solve_continuous_are(a, b, q, r, e, s)`), gain
/// `K = R^-1 (B^T X E + S^T)`, closed loop the pencil `(A - B K, E)`.
///
/// Shapes: as [`care`], `e` `n x n` nonsingular (`None`: the identity).
/// With `e = None`, `R` positive definite and the stabilising solution
/// asked for, this is [`care_with`]; otherwise (or with
/// [`CareMethod::Pencil`]) the extended pencil ([`CareMethod::Pencil`]).
/// `R` must be positive definite.
///
/// # Errors
/// See [`RiccatiError`]; a singular `e` is an argument error naming it.
pub fn care_general(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    e: Option<MatRef<'_, f64>>,
    settings: &RiccatiSettings,
) -> Result<RiccatiSolution, RiccatiError> {
    let sol = match prepare(false, check(a, b, q, r, s)?, e, settings)? {
        Prepared::Standard(d) => match settings.method {
            CareMethod::Schur => care_schur(&d, settings),
            CareMethod::EigenNewton => care_eigen_newton(&d, settings),
            CareMethod::Doubling => care_doubling(&d, settings, f64::INFINITY),
            CareMethod::Auto | CareMethod::Pencil => care_auto(&d, settings),
        },
        Prepared::Pencil(g) => pencil::solve(&g, false, settings.stabilizing, settings.balance),
    }?;
    accurate(sol, settings)
}

/// Which route the checked arguments take.
enum Prepared<'a> {
    /// `E = I`, `R` positive definite, the stabilising solution.
    Standard(Data<'a>),
    /// The extended pencil.
    Pencil(General<'a>),
}

/// `true` if the symmetric `r` is positive semidefinite: `r + delta I`
/// positive definite with `delta = 100 eps m ||r||_F`.
fn semidefinite(r: MatRef<'_, f64>) -> bool {
    let m = r.nrows();
    let delta = 100.0 * f64::EPSILON * m as f64 * crate::linalg::norm_fro(r);
    delta == 0.0
        || (r + Mat::<f64>::identity(m, m) * faer::Scale(delta))
            .llt(faer::Side::Lower)
            .is_ok()
}

/// Checks the arguments and the settings and picks the route: the
/// Hamiltonian routes when they apply, else the extended pencil. `R` must
/// be positive definite in the continuous equation (`discrete = false`),
/// positive semidefinite in the discrete one.
fn prepare<'a>(
    discrete: bool,
    c: Checked<'a>,
    e: Option<MatRef<'a, f64>>,
    settings: &RiccatiSettings,
) -> Result<Prepared<'a>, RiccatiError> {
    if !(settings.max_residual.is_finite() && settings.max_residual > 0.0) {
        return Err(ArgumentError::out_of_range("max_residual", settings.max_residual, "finite and > 0").into());
    }
    if let Some(e) = e {
        check_e(e, c.a.nrows())?;
    }
    let standard = e.is_none() && settings.stabilizing && settings.method != CareMethod::Pencil;
    match Data::new(&c) {
        Ok(d) if standard => Ok(Prepared::Standard(d)),
        Ok(_) => Ok(Prepared::Pencil(General { c, e })),
        Err(RiccatiError::NotPositiveDefinite { .. }) if discrete && semidefinite(c.r) => {
            Ok(Prepared::Pencil(General { c, e }))
        }
        Err(err) => Err(err),
    }
}

/// The [`CareMethod::Auto`] chain: each path until one reaches
/// [`AUTO_FALLBACK_RESIDUAL`]; when none does, the result of least residual
/// (the last path's error when every path failed).
fn care_auto(d: &Data<'_>, settings: &RiccatiSettings) -> Result<RiccatiSolution, RiccatiError> {
    let spread = if d.n < DOUBLING_MAX_N {
        f64::INFINITY
    } else {
        doubling::DOUBLING_MAX_SPREAD
    };
    let mut best: Option<RiccatiSolution> = None;
    // An accurate result ends the chain; an inaccurate one is kept if best so far.
    let mut accept = |r: Result<RiccatiSolution, RiccatiError>| match r {
        Ok(sol) if sol.residual <= AUTO_FALLBACK_RESIDUAL => Some(sol),
        Ok(sol) => {
            if best.as_ref().is_none_or(|b| sol.residual < b.residual) {
                best = Some(sol);
            }
            None
        }
        Err(_) => None,
    };
    if let Some(sol) = accept(care_doubling(d, settings, spread)) {
        return Ok(sol);
    }
    if d.n >= EIGEN_NEWTON_MIN_N {
        if let Some(sol) = accept(care_eigen_newton(d, settings)) {
            return Ok(sol);
        }
    }
    // Schur's eigenvalue tests give the typed error when no stabilising
    // solution exists; an inaccurate result of an earlier path still counts.
    match care_schur(d, settings) {
        Ok(sol) if best.as_ref().is_none_or(|b| sol.residual <= b.residual) => Ok(sol),
        Ok(_) => best.ok_or(RiccatiError::NotStabilizing { margin: f64::NAN }),
        Err(e) => best.ok_or(e),
    }
}

/// `sol`, unless its residual is above the accepted one.
fn accurate(sol: RiccatiSolution, settings: &RiccatiSettings) -> Result<RiccatiSolution, RiccatiError> {
    if sol.residual <= settings.max_residual {
        return Ok(sol);
    }
    Err(RiccatiError::Inaccurate {
        residual: sol.residual,
        max_residual: settings.max_residual,
        rcond: sol.rcond,
        method: sol.method,
    })
}

/// Solves the discrete-time algebraic Riccati equation
/// `A^T X A - X - (A^T X B + S) (R + B^T X B)^-1 (B^T X A + S^T) + Q = 0`
/// for the stabilising `X` (closed loop `A - B K` inside the unit circle),
/// with default settings.
///
/// Shapes: `a` `n x n`, `b` `n x m`, `q` `n x n`, `r` `m x m` (positive
/// definite), `s` `n x m`.
///
/// # Errors
/// See [`RiccatiError`].
pub fn dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
) -> Result<RiccatiSolution, RiccatiError> {
    dare_with(a, b, q, r, s, &RiccatiSettings::default())
}

/// [`dare`] with explicit settings (`method` other than
/// [`CareMethod::Pencil`] is ignored: the Schur method on the extended
/// symplectic pencil with Newton refinement is used when it applies).
///
/// # Errors
/// See [`RiccatiError`].
pub fn dare_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    settings: &RiccatiSettings,
) -> Result<RiccatiSolution, RiccatiError> {
    dare_general(a, b, q, r, s, None, settings)
}

/// The generalized (descriptor) discrete-time equation
/// `A^T X A - E^T X E - (A^T X B + S) (R + B^T X B)^-1 (B^T X A + S^T) + Q
/// = 0` (python-control `dare(A, B, Q, R, S, E)`, SciPy
/// `solve_discrete_are(a, b, q, r, e, s)`), gain
/// `K = (R + B^T X B)^-1 (B^T X A + S^T)`, closed loop `(A - B K, E)`.
///
/// Shapes: as [`dare`], `e` `n x n` nonsingular (`None`: the identity).
/// `R` need only be positive semidefinite (SciPy and SLICOT need only
/// `R + B^T X B > 0` at the solution; an indefinite `R` is refused as
/// [`RiccatiError::NotPositiveDefinite`]): then, with `e`, for the
/// anti-stabilising solution or with [`CareMethod::Pencil`], the extended
/// pencil ([`CareMethod::Pencil`]); otherwise
/// [`dare_with`]'s Schur method.
///
/// # Errors
/// See [`RiccatiError`]; a singular `e` is an argument error naming it.
pub fn dare_general(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    e: Option<MatRef<'_, f64>>,
    settings: &RiccatiSettings,
) -> Result<RiccatiSolution, RiccatiError> {
    let sol = match prepare(true, check(a, b, q, r, s)?, e, settings)? {
        Prepared::Standard(d) => {
            let (x0, hnorm) = dare_schur_initial(&d, settings.balance)?;
            let refined = refine(&d, x0, settings.refine_steps, false, true)?;
            finish(&d, refined, CareMethod::Schur, hnorm, true)
        }
        Prepared::Pencil(g) => pencil::solve(&g, true, settings.stabilizing, settings.balance),
    }?;
    accurate(sol, settings)
}
