//! Eigenvalues of real non-symmetric matrices, with exact balancing.
//!
//! faer's `eigenvalues()` does not balance; on badly scaled matrices such as
//! the closed loop of a lightly damped modal system (entries from 1 to
//! omega^2 ~ 1e7 and gains ~ 1e13) that costs whole digits. Balancing by
//! powers of two is exact, so it changes no eigenvalue, only their accuracy.

use super::balance::Balancing;
use faer::{c64, Mat, MatRef};

/// Balance a square matrix by a diagonal similarity of powers of two
/// (Parlett-Reinsch / EISPACK `balanc` without permutations,
/// [`Balancing::of_matrix`]).
///
/// Returns `(D^-1 A D, d)` with `D = diag(d)`. The transformation is exact in
/// floating point, so the eigenvalues are unchanged; their computed accuracy
/// improves for badly scaled matrices.
pub(crate) fn balance(a: MatRef<'_, f64>) -> (Mat<f64>, Vec<f64>) {
    let (m, bal) = Balancing::of_matrix(a);
    (m, bal.into_d())
}

/// Eigenvalues of a square real matrix after exact balancing; `None` when the
/// matrix has non-finite entries or the eigensolver fails.
pub fn eigenvalues(m: MatRef<'_, f64>) -> Option<Vec<c64>> {
    let finite = (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()));
    if !finite || m.nrows() != m.ncols() {
        return None;
    }
    let (bal, _) = balance(m);
    bal.eigenvalues().ok()
}
