//! The eigenvector route: an orthonormal basis of the stable invariant
//! subspace of the balanced Hamiltonian from its eigenvectors.

use super::data::{hamiltonian, scale, unscale, Data};
use super::error::RiccatiError;
use super::subspace::{boundary_distance, check_near_axis, near_axis, solution_from_subspace};
use crate::linalg::LinalgError;
use faer::{c64, Mat};

/// Initial `X` from an eigenvector basis of the stable invariant subspace
/// of the balanced Hamiltonian.
pub(super) fn care_eigen_initial(d: &Data<'_>, balance: bool) -> Result<Mat<f64>, RiccatiError> {
    let n = d.n;
    let sc = scale(d, balance);
    let h = hamiltonian(d, &sc);
    let hnorm = h.norm_l2().max(f64::MIN_POSITIVE);
    let evd = h.eigen().map_err(|_| LinalgError::NoConvergence)?;
    let (u, s) = (evd.U(), evd.S());
    let mut basis = Mat::<f64>::zeros(2 * n, n);
    let mut col = 0;
    let mut dist = f64::INFINITY;
    for i in 0..2 * n {
        let l = s[i];
        dist = dist.min(boundary_distance(l.re, l.im, hnorm, false));
        if l.re < 0.0 && l.im >= 0.0 {
            let needed = if l.im == 0.0 { 1 } else { 2 };
            if col + needed > n {
                return Err(RiccatiError::NoStabilizingSolution {
                    stable: col + needed,
                    expected: n,
                });
            }
            for r in 0..2 * n {
                basis[(r, col)] = u[(r, i)].re;
                if needed == 2 {
                    basis[(r, col + 1)] = u[(r, i)].im;
                }
            }
            col += needed;
        }
    }
    if dist <= 1.0 {
        return Err(RiccatiError::EigenvaluesOnBoundary { distance: dist });
    }
    let lam: Vec<c64> = (0..2 * n).map(|i| s[i]).collect();
    check_near_axis(hnorm, u, &lam, &near_axis(&lam))?;
    if col != n {
        return Err(RiccatiError::NoStabilizingSolution {
            stable: col,
            expected: n,
        });
    }
    let qb = basis.qr().compute_thin_Q();
    let (xs, _) = solution_from_subspace(qb.as_ref(), n)?;
    Ok(unscale(xs.as_ref(), &sc))
}
