//! Dense linear algebra that faer 0.24 does not export.
//!
//! Public: [`lyap()`] and [`dlyap()`] (continuous and discrete Lyapunov
//! equations, Bartels-Stewart on the real Schur form), their Sylvester
//! forms [`sylvester()`] and [`dsylvester()`] and descriptor forms
//! [`lyap_descriptor()`] and [`dlyap_descriptor()`], [`expm()`] (matrix
//! exponential by scaling and squaring, Higham 2005), [`eigenvalues()`] (of a
//! real matrix after exact balancing), [`pinv()`] (the Moore-Penrose
//! pseudo-inverse by faer's SVD) and their errors.
//!
//! Crate-internal building blocks: the real Schur form (Hessenberg reduction
//! and Francis double-shift QR) and its reordering by adjacent block swaps
//! (Bai and Demmel 1993, LAPACK `dtrexc`/`dlaexc`); the generalized real
//! Schur form (QZ, around faer's Hessenberg-triangular reduction) and its
//! reordering (Kagstrom 1993, LAPACK `tgexc`/`tgex2`); exact balancing by
//! powers of two (Parlett-Reinsch, and symplectic for a Hamiltonian); the
//! balanced conjugate eigenbasis; the symmetric-definite problem
//! K v = lambda M v; counter-based random numbers (SplitMix64).
//!
//! All functions take `faer::MatRef<'_, f64>` and return `faer::Mat<f64>`.

pub(crate) mod balance;
pub(crate) mod eig;
pub(crate) mod eigenbasis;
mod expm;
pub(crate) mod gen_sym_eigen;
pub(crate) mod lyapunov;
mod pinv;
pub(crate) mod qz;
pub(crate) mod qz_reorder;
pub(crate) mod random;
pub(crate) mod schur;
pub(crate) mod schur_reorder;
mod small;
mod sylvester;

pub use eig::eigenvalues;
pub use eigenbasis::EigenbasisError;
pub use expm::expm;
pub use gen_sym_eigen::GenEigenError;
pub use lyapunov::{dlyap, lyap};
pub use pinv::pinv;
pub use sylvester::{dlyap_descriptor, dsylvester, lyap_descriptor, sylvester};

use crate::error::ArgumentError;

/// Errors of the dense kernels in this module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// A bad argument (shape, non-finite, not symmetric), named.
    #[error(transparent)]
    Argument(#[from] crate::error::ArgumentError),
    /// The QZ iteration did not converge (or produced non-finite values).
    #[error("QZ iteration did not converge")]
    NoConvergence,
    /// The singular value decomposition did not converge.
    #[error("singular value decomposition did not converge")]
    SvdNoConvergence,
    /// Two adjacent diagonal blocks of a (generalized) Schur form could not
    /// be swapped stably (their eigenvalues are too close).
    #[error("Schur block swap at position {position} failed: eigenvalues too close")]
    SwapFailed {
        /// Row/column index of the first block.
        position: usize,
    },
    /// The Lyapunov/Stein operator is (numerically) singular: `A` has
    /// eigenvalues with `l_i + l_j = 0` (continuous) or `l_i l_j = 1`
    /// (discrete).
    #[error("the Lyapunov operator is singular: separation {separation:e}")]
    SingularLyapunov {
        /// Smallest `|l_i + l_j|` (continuous) or `|1 - l_i l_j|` (discrete)
        /// relative to the norm of `A`.
        separation: f64,
    },
}

impl crate::error::Classify for LinalgError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) => ErrorKind::Input,
            _ => ErrorKind::Computation,
        }
    }
}

/// Checks that `m` (argument `arg`) is `rows x cols` and finite.
pub(crate) fn check_matrix(
    m: faer::MatRef<'_, f64>,
    arg: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), ArgumentError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ArgumentError::shape(arg, (rows, cols), (m.nrows(), m.ncols())));
    }
    check_finite(m, arg)
}

/// Checks that every entry of `m` (argument `arg`) is finite.
pub(crate) fn check_finite(m: faer::MatRef<'_, f64>, arg: &'static str) -> Result<(), ArgumentError> {
    if is_finite(m) {
        Ok(())
    } else {
        Err(ArgumentError::non_finite(arg))
    }
}

/// `true` if every entry is finite.
pub(crate) fn is_finite(m: faer::MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

/// Checks that `m` (argument `arg`) is square and symmetric up to
/// `100 eps max|m|` (the test of the Riccati solvers, for callers with
/// their own names).
///
/// # Errors
/// [`ArgumentError::Shape`] (not square) or [`ArgumentError::NotSymmetric`],
/// naming `arg`.
pub fn check_symmetric(m: faer::MatRef<'_, f64>, arg: impl Into<crate::error::ArgName>) -> Result<(), ArgumentError> {
    if m.nrows() != m.ncols() {
        return Err(ArgumentError::shape(
            arg,
            (m.nrows(), m.nrows()),
            (m.nrows(), m.ncols()),
        ));
    }
    if is_symmetric(m) {
        Ok(())
    } else {
        Err(ArgumentError::not_symmetric(arg))
    }
}

/// `true` if `m` is symmetric up to `100 eps max|m|`.
pub(crate) fn is_symmetric(m: faer::MatRef<'_, f64>) -> bool {
    let scale = m.norm_max();
    let tol = 100.0 * f64::EPSILON * scale;
    (0..m.ncols()).all(|j| (0..j).all(|i| (m[(i, j)] - m[(j, i)]).abs() <= tol))
}

/// `(m + m^T) / 2`.
pub(crate) fn symmetrize(m: faer::MatRef<'_, f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// Matrix 1-norm (maximum absolute column sum).
pub(crate) fn norm_1(m: faer::MatRef<'_, f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The reciprocal 1-norm condition number of a square matrix, by its LU
/// inverse (0 when it is exactly singular or the estimate is not finite).
pub(crate) fn rcond_1(m: faer::MatRef<'_, f64>) -> f64 {
    use faer::linalg::solvers::DenseSolveCore;
    let inv = m.partial_piv_lu().inverse();
    let rcond = 1.0 / (norm_1(m) * norm_1(inv.as_ref()));
    if rcond.is_finite() {
        rcond
    } else {
        0.0
    }
}

/// Frobenius norm by a plain sum of squares (faer's `norm_l2` is built for
/// large matrices; at the sizes of the Riccati kernels its set-up costs
/// more than the sum). Falls back to faer's scaled norm when the plain sum
/// overflows or underflows.
pub(crate) fn norm_fro(m: faer::MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            s += v * v;
        }
    }
    if s.is_finite() && s >= f64::MIN_POSITIVE / f64::EPSILON {
        s.sqrt()
    } else if s == 0.0 {
        0.0
    } else {
        m.norm_l2()
    }
}
