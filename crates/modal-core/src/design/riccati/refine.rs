//! Residuals of both equations, Newton defect correction, and the final
//! checks and condition estimate of a solution.

use super::data::Data;
use super::error::RiccatiError;
use super::settings::{CareMethod, RiccatiSolution};
use super::subspace::boundary_distance;
use crate::linalg::lyapunov::BalancedLyapunov;
use crate::linalg::{is_finite, norm_fro, symmetrize};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat, MatRef, Side};

/// Residual of the CARE: `(Res, relative residual, K)`.
pub(super) fn care_residual(d: &Data<'_>, x: MatRef<'_, f64>) -> (Mat<f64>, f64, Mat<f64>) {
    let nt = d.b.transpose() * x + d.s.transpose(); // B^T X + S^T (m x n)
    let k = d.r_llt.solve(&nt);
    let nk = nt.transpose() * &k;
    let atx = d.a.transpose() * x;
    let res = &atx + atx.transpose() - &nk + d.q;
    let res = symmetrize(res.as_ref());
    let denom = norm_fro(d.q) + 2.0 * norm_fro(atx.as_ref()) + norm_fro(nk.as_ref());
    let rel = norm_fro(res.as_ref()) / denom.max(f64::MIN_POSITIVE);
    (res, rel, k)
}

/// Residual of the DARE: `(Res, relative residual, K)`; `None` if
/// `R + B^T X B` is not positive definite.
pub(super) fn dare_residual(d: &Data<'_>, x: MatRef<'_, f64>) -> Option<(Mat<f64>, f64, Mat<f64>)> {
    let bx = d.b.transpose() * x;
    let rr = symmetrize((d.r + &bx * d.b).as_ref());
    let llt = rr.llt(Side::Lower).ok()?;
    let nt = &bx * d.a + d.s.transpose();
    let k = llt.solve(&nt);
    let nk = nt.transpose() * &k;
    let atxa = d.a.transpose() * x * d.a;
    let res = symmetrize((&atxa - x - &nk + d.q).as_ref());
    let denom = norm_fro(d.q) + norm_fro(atxa.as_ref()) + norm_fro(x) + norm_fro(nk.as_ref());
    let rel = norm_fro(res.as_ref()) / denom.max(f64::MIN_POSITIVE);
    Some((res, rel, k))
}

/// Residual of either equation: `(Res, relative residual, K)`; `None` if
/// the discrete `R + B^T X B` is not positive definite.
fn residual(d: &Data<'_>, x: MatRef<'_, f64>, discrete: bool) -> Option<(Mat<f64>, f64, Mat<f64>)> {
    if discrete {
        dare_residual(d, x)
    } else {
        Some(care_residual(d, x))
    }
}

/// A Riccati solution after defect correction: `X`, its relative residual
/// and gain, the closed-loop eigenvalues `eig(A - B K)`, and a balanced
/// decomposition of a transposed closed loop for the condition estimate
/// (`None` if it failed): that of `A - B K` itself, or, after an accepted
/// Newton step, that of the previous iterate's closed loop, which differs
/// from the final one by the last (small) correction.
pub(super) struct Refined {
    x: Mat<f64>,
    rel: f64,
    gain: Mat<f64>,
    eigs: Vec<c64>,
    closed_loop: Option<BalancedLyapunov>,
    steps: usize,
}

/// Relative change of the closed loop in the last Newton step, per state
/// and measured in the balanced coordinates of its factorisation
/// ([`BalancedLyapunov::balanced_distance`]), below which the eigenvalues
/// of the previous closed loop (computed with its factorisation) are
/// reported: with `EIGS_REUSE_TOL n`, i.e. `n eps`, they are the exact
/// eigenvalues of a perturbation of `A - B K` within the `O(n) eps`
/// backward-error bound of the Householder-based QR algorithm run on
/// `A - B K` itself. Measured changes on the modal benchmark systems:
/// `1.7e-16` (n = 10), `3.7e-16` (n = 20), `1.9e-15` (n = 100).
const EIGS_REUSE_TOL: f64 = f64::EPSILON;

/// Newton defect correction from `x0`: Kleinman
/// `Ac^T D + D Ac + Res(X) = 0` (continuous) or Hewer
/// `Ac^T D Ac - D + Res(X) = 0` (discrete), `X <- X + D`, at most `max_steps` steps, each accepted only while the residual
/// decreases (stops after a step that does not halve it). Each step factors
/// its closed loop once ([`BalancedLyapunov`], eigendecomposition when
/// `eigen`) and reuses it for the condition estimate; the final closed loop
/// then only needs its eigenvalues, and not even those when it differs from
/// the last factored one by at most `n` [`EIGS_REUSE_TOL`] (relative, balanced).
pub(super) fn refine(
    d: &Data<'_>,
    x0: Mat<f64>,
    max_steps: usize,
    eigen: bool,
    discrete: bool,
) -> Result<Refined, RiccatiError> {
    if !is_finite(x0.as_ref()) {
        return Err(RiccatiError::NotStabilizable { rcond: 0.0 });
    }
    let mut x = x0;
    let (mut res, mut rel, mut k) =
        residual(d, x.as_ref(), discrete).ok_or(RiccatiError::NotPositiveDefinite { arg: "r" })?;
    let mut steps = 0;
    let mut more = true;
    // The previous iterate's transposed closed loop and its factorisation.
    let mut previous: Option<(Mat<f64>, BalancedLyapunov)> = None;
    loop {
        let act = (d.a - d.b * &k).transpose().to_owned();
        let step = more && steps < max_steps && rel > 2.0 * f64::EPSILON;
        if let Some((prev_act, prev)) = previous.take().filter(|_| !step) {
            // The previous eigenvalues are exact for `A - B K - E` up to the
            // eigensolver's own backward error; with `E` at rounding level
            // (balanced coordinates) they are backward stable for `A - B K`.
            let shift = prev.balanced_distance(prev_act.as_ref(), act.as_ref());
            let eigs = if shift <= EIGS_REUSE_TOL * d.n as f64 {
                prev.eigenvalues()
            } else {
                BalancedLyapunov::eigenvalues_of(act.as_ref(), eigen)?
            };
            return Ok(Refined {
                x,
                rel,
                gain: k,
                eigs,
                closed_loop: Some(prev),
                steps,
            });
        }
        let cl = BalancedLyapunov::new(act.as_ref(), eigen).ok();
        let next = match &cl {
            Some(cl) if step => cl
                .solve(res.as_ref(), discrete)
                .ok()
                .and_then(|delta| {
                    let xn = symmetrize((&x + &delta).as_ref());
                    residual(d, xn.as_ref(), discrete).map(|r| (xn, r))
                })
                .filter(|(_, (_, reln, _))| *reln < rel),
            _ => None,
        };
        let Some((xn, (rn, reln, kn))) = next else {
            let eigs = match &cl {
                Some(cl) => cl.eigenvalues(),
                None => BalancedLyapunov::eigenvalues_of(act.as_ref(), eigen)?,
            };
            return Ok(Refined {
                x,
                rel,
                gain: k,
                eigs,
                closed_loop: cl,
                steps,
            });
        };
        previous = cl.map(|cl| (act, cl));
        more = reln <= 0.5 * rel;
        x = xn;
        res = rn;
        rel = reln;
        k = kn;
        steps += 1;
    }
}

/// Closed-loop eigenvalues, stability check and condition estimate of a
/// refined solution: `kappa = ||P||_F (||Q|| + c_A ||X|| + ||G|| c_A
/// ||X||^2) / ||X||` with `P` the closed-loop Lyapunov (Stein) solution for
/// the identity, `c_A = 2 ||A||` (continuous) or `||A||^2` (discrete; the
/// `G` term then also carries `||A||^2`).
pub(super) fn finish(
    d: &Data<'_>,
    refined: Refined,
    method: CareMethod,
    bnorm: f64,
    discrete: bool,
) -> Result<RiccatiSolution, RiccatiError> {
    let Refined {
        x,
        rel,
        gain,
        eigs,
        closed_loop,
        steps,
    } = refined;
    let margin = eigs
        .iter()
        .map(|l| if discrete { l.norm() - 1.0 } else { l.re })
        .fold(f64::NEG_INFINITY, f64::max);
    let on_boundary = eigs.iter().any(|l| {
        boundary_distance(l.re, l.im, bnorm, discrete).partial_cmp(&1.0) != Some(core::cmp::Ordering::Greater)
    });
    if margin.is_nan() || margin >= 0.0 || on_boundary {
        return Err(RiccatiError::NotStabilizing { margin });
    }
    let id = Mat::<f64>::identity(d.n, d.n);
    let xn = norm_fro(x.as_ref());
    let an = norm_fro(d.a);
    let ca = if discrete { an * an } else { 2.0 * an };
    let cg = if discrete { an * an } else { 1.0 };
    let rcond = match closed_loop.map(|cl| cl.solve(id.as_ref(), discrete)) {
        Some(Ok(p)) if xn > 0.0 => {
            let kappa = norm_fro(p.as_ref()) * (norm_fro(d.q) + ca * xn + norm_fro(d.g.as_ref()) * cg * xn * xn) / xn;
            (1.0 / kappa).min(1.0)
        }
        Some(Ok(_)) => 1.0,
        _ => 0.0,
    };
    Ok(RiccatiSolution {
        x,
        gain,
        residual: rel,
        rcond,
        closed_loop_eigs: eigs,
        method,
        newton_steps: steps,
    })
}
