//! Eigenvalues of real non-symmetric matrices, with exact balancing.
//!
//! faer's `eigenvalues()` does not balance; on badly scaled matrices such as
//! the closed loop of a lightly damped modal system (entries from 1 to
//! omega^2 ~ 1e7 and gains ~ 1e13) that costs whole digits. Balancing by
//! powers of two is exact, so it changes no eigenvalue, only their accuracy.

use faer::{c64, Mat, MatRef};

/// Balance a square matrix by a diagonal similarity of powers of two
/// (Parlett-Reinsch / EISPACK `balanc` without permutations).
///
/// Returns `(D^-1 A D, d)` with `D = diag(d)`. The transformation is exact in
/// floating point, so the eigenvalues are unchanged; their computed accuracy
/// improves for badly scaled matrices.
pub fn balance(a: MatRef<'_, f64>) -> (Mat<f64>, Vec<f64>) {
    const RADIX: f64 = 2.0;
    const MAX_SWEEPS: usize = 200;
    let n = a.nrows();
    let mut m = a.to_owned();
    let mut d = vec![1.0; n];
    for _ in 0..MAX_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            while c < g && f < 1e150 {
                f *= RADIX;
                c *= RADIX * RADIX;
            }
            g = r * RADIX;
            while c >= g && f > 1e-150 {
                f /= RADIX;
                c /= RADIX * RADIX;
            }
            if (c + r) / f < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    m[(i, j)] /= f;
                    m[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (m, d)
}

/// Eigenvalues of a square real matrix after [`balance`]; `None` when the
/// matrix has non-finite entries or the eigensolver fails.
pub fn eigenvalues(m: MatRef<'_, f64>) -> Option<Vec<c64>> {
    let finite = (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()));
    if !finite || m.nrows() != m.ncols() {
        return None;
    }
    let (bal, _) = balance(m);
    bal.eigenvalues().ok()
}
