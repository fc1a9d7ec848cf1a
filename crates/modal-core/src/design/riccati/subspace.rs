//! The stable (deflating) subspace: stability-boundary tests of the
//! spectrum, selection of the stable eigenvalues by block swaps, and
//! `X = U21 U11^-1`.

use super::error::RiccatiError;
use crate::linalg::qz::{block_eigenvalues, GeneralizedSchur};
use crate::linalg::qz_reorder::{reorder, standardize};
use crate::linalg::schur_reorder;
use crate::linalg::{norm_1, symmetrize, LinalgError};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat, MatRef};

/// Absolute stability-boundary test: eigenvalues with
/// `|Re l| <= BOUNDARY_TOL ||H||_F` (continuous) or
/// `||l| - 1| <= BOUNDARY_TOL max(1, ||H||_F)` (discrete) count as on the
/// boundary (`||H||_F` = norm of the balanced data `A, G, Q`).
pub(crate) const BOUNDARY_TOL: f64 = 10.0 * f64::EPSILON;

/// Continuous time: Hamiltonian eigenvalues with `|Re l| <= SUSPECT_REL |l|`
/// are examined further: they count as on the imaginary axis if
/// `|Re l| <= 10 eps cond(l) ||H||_F`, i.e. if the eigenvalue and its mirror
/// image `-conj(l)` cannot be separated by their perturbation bound
/// (`cond(l) = ||x|| ||y|| / |y^H x|` from right/left eigenvectors). A double
/// eigenvalue on the axis (CAREX 2.5 with `eps = 0`) is perturbed by
/// `O(sqrt(eps))` but has `cond ~ 1e8`; a genuine weakly damped pair (CAREX
/// 2.8, `Re l = -5e-13`, `cond = 1`) is accepted.
pub(crate) const SUSPECT_REL: f64 = 1e-6;

/// Relative distance of `l` from the stability boundary, compared with 1
/// (`<= 1` means on the boundary), absolute test only.
pub(super) fn boundary_distance(re: f64, im: f64, hnorm: f64, discrete: bool) -> f64 {
    if discrete {
        (re.hypot(im) - 1.0).abs() / (BOUNDARY_TOL * hnorm.max(1.0))
    } else {
        re.abs() / (BOUNDARY_TOL * hnorm)
    }
}

/// Conditioning test of the near-axis eigenvalues `lam[i]` (`suspects`) of
/// the Hamiltonian `h` with right eigenvectors `v` (see [`SUSPECT_REL`]).
pub(super) fn check_near_axis(
    h_norm: f64,
    v: MatRef<'_, c64>,
    lam: &[c64],
    suspects: &[usize],
) -> Result<(), RiccatiError> {
    if suspects.is_empty() {
        return Ok(());
    }
    let w = v.partial_piv_lu().inverse();
    for &i in suspects {
        let vn = v.col(i).norm_l2();
        let wn = w.row(i).norm_l2();
        let bound = 10.0 * f64::EPSILON * vn * wn * h_norm;
        let d = lam[i].re.abs() / bound;
        if d.is_nan() || d <= 1.0 {
            return Err(RiccatiError::EigenvaluesOnBoundary {
                distance: if d.is_finite() { d } else { 0.0 },
            });
        }
    }
    Ok(())
}

/// Indices of the eigenvalues with `|Re l| <= SUSPECT_REL |l|`.
pub(super) fn near_axis(lam: &[c64]) -> Vec<usize> {
    (0..lam.len())
        .filter(|&i| lam[i].re.abs() <= SUSPECT_REL * lam[i].norm())
        .collect()
}

/// Compresses the extended `(2n+m)` pencil `(L, M)` (given by its first
/// `2n` columns and its last `m` columns `W`) to a `2n x 2n` pencil:
/// `Q2^T (L, M)` with `Q2` the orthogonal complement of `range(W)`.
pub(super) fn compress(l: Mat<f64>, mm: Mat<f64>, w: Mat<f64>) -> (Mat<f64>, Mat<f64>) {
    let m = w.ncols();
    let nn = l.ncols();
    let qw = w.qr().compute_Q();
    let q2 = qw.as_ref().subcols(m, nn);
    (q2.transpose() * l, q2.transpose() * mm)
}

/// `X = U21 U11^-1` from the leading `n` columns of `z` (`2n x 2n`, or
/// `2n x n`), with the reciprocal 1-norm condition number of `U11`.
pub(super) fn solution_from_subspace(z: MatRef<'_, f64>, n: usize) -> Result<(Mat<f64>, f64), RiccatiError> {
    let u11 = z.submatrix(0, 0, n, n);
    let u21 = z.submatrix(n, 0, n, n);
    let lu = u11.transpose().partial_piv_lu();
    let inv = lu.inverse();
    let rcond = 1.0 / (norm_1(u11) * norm_1(inv.as_ref()));
    if rcond.is_nan() || rcond <= f64::EPSILON {
        return Err(RiccatiError::NotStabilizable {
            rcond: if rcond.is_finite() { rcond } else { 0.0 },
        });
    }
    // U11^T X^T = U21^T.
    let xt = lu.solve(u21.transpose());
    Ok((symmetrize(xt.transpose()), rcond))
}

/// `true` if `re + i im` is stable (open left half-plane, or inside the unit
/// circle for `discrete`).
pub(super) fn is_stable(re: f64, im: f64, discrete: bool) -> bool {
    if discrete {
        re.hypot(im) < 1.0
    } else {
        re < 0.0
    }
}

/// Checks boundary distance and the stable count of the spectrum `eigs`
/// (`(block size, eigenvalue or None if infinite)` per diagonal block), then
/// reorders the stable blocks (`stabilizing`; else the unstable ones,
/// infinite eigenvalues included) to the top with `reorder` (given the
/// selection predicate on finite eigenvalues, returns the selected
/// dimension). Returns `true` if an eigenvalue is near the imaginary axis
/// (see [`SUSPECT_REL`]).
pub(super) fn check_and_select(
    eigs: impl Iterator<Item = (usize, Option<(f64, f64)>)>,
    n: usize,
    hnorm: f64,
    (discrete, stabilizing): (bool, bool),
    reorder: impl FnOnce(&dyn Fn(f64, f64) -> bool) -> Result<usize, LinalgError>,
) -> Result<bool, RiccatiError> {
    let mut count = 0;
    let mut dist = f64::INFINITY;
    let mut suspect = false;
    for (sz, e) in eigs {
        if let Some((re, im)) = e {
            dist = dist.min(boundary_distance(re, im, hnorm, discrete));
            suspect |= !discrete && re.abs() <= SUSPECT_REL * re.hypot(im);
            if is_stable(re, im, discrete) == stabilizing {
                count += sz;
            }
        } else if !stabilizing {
            count += sz;
        }
    }
    if dist <= 1.0 {
        return Err(RiccatiError::EigenvaluesOnBoundary { distance: dist });
    }
    if count != n {
        return Err(RiccatiError::NoStabilizingSolution {
            stable: count,
            expected: n,
        });
    }
    let dim = reorder(&|re, im| is_stable(re, im, discrete) == stabilizing)?;
    if dim != n {
        return Err(RiccatiError::NoStabilizingSolution {
            stable: dim,
            expected: n,
        });
    }
    Ok(suspect)
}

/// [`check_and_select`] on a QZ form (generalized block swaps): the stable
/// eigenvalues to the top, or (not `stabilizing`) the unstable ones.
pub(super) fn select(
    gs: &mut GeneralizedSchur,
    n: usize,
    hnorm: f64,
    discrete: bool,
    stabilizing: bool,
) -> Result<bool, RiccatiError> {
    standardize(gs);
    let eigs = block_eigenvalues(gs.s.as_ref(), gs.t.as_ref());
    check_and_select(
        eigs.iter().map(|((_, sz), e)| (*sz, e.finite())),
        n,
        hnorm,
        (discrete, stabilizing),
        |chosen| reorder(gs, |e| e.finite().map_or(!stabilizing, |(re, im)| chosen(re, im))),
    )
}

/// [`check_and_select`] on the real Schur form `H = U T U^T` of a
/// Hamiltonian (standard block swaps).
pub(super) fn select_stable_schur(
    t: &mut Mat<f64>,
    u: &mut Mat<f64>,
    n: usize,
    hnorm: f64,
) -> Result<bool, RiccatiError> {
    let eigs = schur_reorder::block_eigenvalues(t.as_ref());
    check_and_select(
        eigs.iter().map(|((_, sz), e)| (*sz, Some(*e))),
        n,
        hnorm,
        (false, true),
        |stable| schur_reorder::reorder(t.as_mut(), u.as_mut(), stable),
    )
}
