//! The Schur route: the real Schur form of the balanced Hamiltonian, or the
//! QZ form of the extended pencil (continuous and discrete), then the
//! stable subspace.

use super::data::{hamiltonian, r_condition, scale, unscale, Data, Scaled};
use super::error::RiccatiError;
use super::subspace::{check_near_axis, compress, near_axis, select, select_stable_schur, solution_from_subspace};
use crate::linalg::qz::{qz, GeneralizedSchur};
use crate::linalg::schur::schur_in_place;
use crate::linalg::{norm_fro, LinalgError};
use faer::{c64, Mat};

/// Largest `cond(R)` (estimated from its Cholesky factor) for which the
/// Schur method works on the Hamiltonian `[[A, -B R^-1 B^T], [-Q, -A^T]]`
/// itself; above it the extended pencil (no `R^-1`) is used, as for CAREX
/// 2.2 (`cond(R) = 4e8`).
pub(crate) const HAMILTONIAN_MAX_COND_R: f64 = 1e6;

/// The parts that the continuous and the discrete extended `(2n+m)`
/// pencils `(L, M)` share, from the scaled data: `L` with its `A`, `-Q` and
/// `S^T` blocks, an empty `M`, and the last `m` columns
/// `W = [B; -S; R]` (compressed away by [`compress`]).
fn extended_pencil(sc: &Scaled) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let (n, m) = (sc.b.nrows(), sc.b.ncols());
    let nn = 2 * n + m;
    let mut l = Mat::<f64>::zeros(nn, 2 * n);
    let mm = Mat::<f64>::zeros(nn, 2 * n);
    let mut w = Mat::<f64>::zeros(nn, m);
    for i in 0..n {
        for j in 0..n {
            l[(i, j)] = sc.a[(i, j)];
            l[(n + i, j)] = -sc.q[(i, j)];
        }
        for j in 0..m {
            l[(2 * n + j, i)] = sc.s[(i, j)];
            w[(i, j)] = sc.b[(i, j)];
            w[(n + i, j)] = -sc.s[(i, j)];
        }
    }
    for i in 0..m {
        for j in 0..m {
            w[(2 * n + i, j)] = sc.r[(i, j)];
        }
    }
    (l, mm, w)
}

/// QZ of the extended `(2n+m)` pencil of the scaled data, compressed to
/// `2n x 2n` (no inverse of `R` is formed).
fn extended_pencil_qz(d: &Data<'_>, sc: &Scaled) -> Result<GeneralizedSchur, RiccatiError> {
    let n = d.n;
    let (mut l, mut mm, w) = extended_pencil(sc);
    for i in 0..n {
        for j in 0..n {
            l[(n + i, n + j)] = -sc.a[(j, i)];
        }
        mm[(i, i)] = 1.0;
        mm[(n + i, n + i)] = 1.0;
        for j in 0..d.m {
            l[(2 * n + j, n + i)] = sc.b[(i, j)];
        }
    }
    let (lt, mt) = compress(l, mm, w);
    // faer's QZ occasionally fails on the compressed pencil (CAREX 4.1:
    // non-finite output); the Hamiltonian pencil (H, I) is then used.
    Ok(match qz(lt.as_ref(), mt.as_ref()) {
        Ok(gs) => gs,
        Err(_) => qz(hamiltonian(d, sc).as_ref(), Mat::<f64>::identity(2 * n, 2 * n).as_ref())?,
    })
}

/// Initial `X` by the Schur method: the real Schur form of the balanced
/// Hamiltonian ([`schur_in_place`]) when `cond(R) <=`
/// [`HAMILTONIAN_MAX_COND_R`], else (or if that fails) the QZ form of the
/// extended pencil, which never forms `R^-1`.
pub(super) fn care_schur_initial(d: &Data<'_>, balance: bool) -> Result<Mat<f64>, RiccatiError> {
    let n = d.n;
    let sc = scale(d, balance);
    let hnorm = (norm_fro(sc.a.as_ref()) + norm_fro(sc.g.as_ref()) + norm_fro(sc.q.as_ref())).max(f64::MIN_POSITIVE);
    let hamiltonian_schur = if r_condition(d) <= HAMILTONIAN_MAX_COND_R {
        let mut t = hamiltonian(d, &sc);
        let mut u = Mat::<f64>::identity(2 * n, 2 * n);
        schur_in_place(t.as_mut(), u.as_mut()).ok().map(|()| (t, u))
    } else {
        None
    };
    let (suspect, z) = match hamiltonian_schur {
        Some((mut t, mut u)) => (select_stable_schur(&mut t, &mut u, n, hnorm)?, u),
        None => {
            let mut gs = extended_pencil_qz(d, &sc)?;
            (select(&mut gs, n, hnorm, false, true)?, gs.z)
        }
    };
    if suspect {
        let h = hamiltonian(d, &sc);
        let evd = h.eigen().map_err(|_| LinalgError::NoConvergence)?;
        let lam: Vec<c64> = (0..2 * n).map(|i| evd.S()[i]).collect();
        check_near_axis(h.norm_l2(), evd.U(), &lam, &near_axis(&lam))?;
    }
    let (xs, _) = solution_from_subspace(z.as_ref(), n)?;
    Ok(unscale(xs.as_ref(), &sc))
}

/// Initial `X` of the DARE by the Schur method on the extended symplectic
/// pencil of the scaled data, and the norm `||A||_F + ||G||_F + ||Q||_F`
/// of the scaled data (the scale of the boundary tests).
pub(super) fn dare_schur_initial(d: &Data<'_>, balance: bool) -> Result<(Mat<f64>, f64), RiccatiError> {
    let n = d.n;
    let sc = scale(d, balance);
    // Extended symplectic pencil (L - z M), columns [x; mu] and [u]:
    // L = [[A, 0, B], [-Q, I, -S], [S^T, 0, R]],
    // M = [[I, 0, 0], [0, A^T, 0], [0, -B^T, 0]].
    let (mut l, mut mm, w) = extended_pencil(&sc);
    for i in 0..n {
        for j in 0..n {
            mm[(n + i, n + j)] = sc.a[(j, i)];
        }
        l[(n + i, n + i)] = 1.0;
        mm[(i, i)] = 1.0;
        for j in 0..d.m {
            mm[(2 * n + j, n + i)] = -sc.b[(i, j)];
        }
    }
    let (lt, mt) = compress(l, mm, w);
    let mut gs = qz(lt.as_ref(), mt.as_ref())?;
    let hnorm = norm_fro(sc.a.as_ref()) + norm_fro(sc.g.as_ref()) + norm_fro(sc.q.as_ref());
    select(&mut gs, n, hnorm, true, true)?;
    let (xs, _) = solution_from_subspace(gs.z.as_ref(), n)?;
    Ok((unscale(xs.as_ref(), &sc), hnorm))
}
