//! Symmetric-definite generalised eigenproblem K v = lambda M v.

use crate::error::ArgumentError;
use faer::{Mat, MatRef, Side};

/// Why a symmetric-definite eigenproblem could not be solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GenEigenError {
    /// `k` or `m` of the wrong shape (both square, of one size), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// The Cholesky factorisation of M failed: M is not positive definite.
    #[error("the mass matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// The symmetric eigensolver did not converge.
    #[error("the symmetric eigensolver did not converge")]
    NoConvergence,
}

impl crate::error::Classify for GenEigenError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) | Self::MassNotPositiveDefinite => ErrorKind::Input,
            Self::NoConvergence => ErrorKind::Computation,
        }
    }
}

/// Eigenpairs of K v = lambda M v for symmetric K and symmetric positive
/// definite M.
///
/// Returns the eigenvalues in ascending order and the M-orthonormal
/// eigenvectors (V^T M V = I) as the columns of an (n, n) matrix. Only the
/// lower triangles of K and M are read. Method: Jacobi scaling
/// S = diag(M)^-1/2 (FE mass matrices mix translations and rotations whose
/// diagonals differ by orders of magnitude), S M S = L L^T (Cholesky),
/// C = L^-1 S K S L^-T, C = Y diag(lambda) Y^T, V = S L^-T Y.
pub(crate) fn gen_sym_eigen(k: MatRef<'_, f64>, m: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>), GenEigenError> {
    let n = k.nrows();
    if k.ncols() != n {
        return Err(ArgumentError::shape("k", (n, n), (k.nrows(), k.ncols())).into());
    }
    if m.nrows() != n || m.ncols() != n {
        return Err(ArgumentError::shape("m", (n, n), (m.nrows(), m.ncols())).into());
    }
    let mut scale = Vec::with_capacity(n);
    for i in 0..n {
        let d = m[(i, i)];
        if !(d.is_finite() && d > 0.0) {
            return Err(GenEigenError::MassNotPositiveDefinite);
        }
        scale.push(1.0 / d.sqrt());
    }
    let lower = |a: MatRef<'_, f64>, i: usize, j: usize| if i >= j { a[(i, j)] } else { a[(j, i)] };
    let ms = Mat::from_fn(n, n, |i, j| scale[i] * lower(m, i, j) * scale[j]);
    let llt = ms
        .llt(Side::Lower)
        .map_err(|_| GenEigenError::MassNotPositiveDefinite)?;
    let l = llt.L();
    // C = L^-1 (S K S) L^-T, built from the symmetrised K.
    let ksym = Mat::from_fn(n, n, |i, j| scale[i] * lower(k, i, j) * scale[j]);
    let mut t = ksym;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, t.as_mut(), faer::Par::Seq);
    let mut c = t.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, c.as_mut(), faer::Par::Seq);
    // faer 0.24.4's self_adjoint_eigen returns wrong pairs for matrices with
    // large entries (seen: norm 4.6e13, an 800x800 Timoshenko beam), yet is
    // right on the same matrix scaled to O(1). Scale by an exact power of two
    // and check the residual, so a wrong decomposition is an error.
    let cmax = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .fold(0.0f64, |a, (i, j)| a.max(c[(i, j)].abs()));
    let pow = if cmax > 0.0 && cmax.is_finite() {
        -cmax.log2().round()
    } else {
        0.0
    };
    let s2 = 2f64.powf(pow);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]) * s2);
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| GenEigenError::NoConvergence)?;
    let (u, sv) = (evd.U(), evd.S());
    let cu = &c * u;
    let mut resid = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            resid = resid.max((cu[(i, j)] - u[(i, j)] * sv[j]).abs());
        }
    }
    let cnorm = cmax * s2;
    let ok = resid <= 1e-11 * cnorm.max(f64::MIN_POSITIVE) * (n as f64).sqrt();
    if !ok {
        return Err(GenEigenError::NoConvergence);
    }
    let lambda: Vec<f64> = (0..n).map(|i| sv[i] / s2).collect();
    // V = S L^-T Y.
    let mut v = evd.U().to_owned();
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), v.as_mut(), faer::Par::Seq);
    for (i, s) in scale.iter().enumerate() {
        for j in 0..n {
            v[(i, j)] *= s;
        }
    }
    Ok((lambda, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_dof_spring_mass_chain() {
        // m1 = 2, m2 = 1, k1 = k2 = 1 (ground-m1-m2): closed form
        // lambda = (2 -/+ sqrt(2)) / 2.
        let k = faer::mat![[2.0, -1.0], [-1.0, 1.0]];
        let m = faer::mat![[2.0, 0.0], [0.0, 1.0]];
        let (lam, v) = gen_sym_eigen(k.as_ref(), m.as_ref()).unwrap();
        let s2 = 2f64.sqrt();
        assert!((lam[0] - (2.0 - s2) / 2.0).abs() < 1e-14);
        assert!((lam[1] - (2.0 + s2) / 2.0).abs() < 1e-14);
        let vtmv = v.transpose() * &m * &v;
        let kv = &k * &v;
        let mv = &m * &v;
        for i in 0..2 {
            for j in 0..2 {
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((vtmv[(i, j)] - id).abs() < 1e-14);
                assert!((kv[(i, j)] - lam[j] * mv[(i, j)]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn rejects_indefinite_mass_and_bad_shapes() {
        let k = faer::mat![[1.0, 0.0], [0.0, 1.0]];
        let m = faer::mat![[1.0, 0.0], [0.0, -1.0]];
        assert_eq!(
            gen_sym_eigen(k.as_ref(), m.as_ref()).unwrap_err(),
            GenEigenError::MassNotPositiveDefinite
        );
        let m3 = Mat::<f64>::identity(3, 3);
        assert!(matches!(
            gen_sym_eigen(k.as_ref(), m3.as_ref()),
            Err(GenEigenError::Argument(ArgumentError::Shape { arg, .. })) if arg == "m"
        ));
    }
}
