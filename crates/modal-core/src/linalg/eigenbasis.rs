//! The balanced conjugate eigenbasis of a real matrix: `A = D V diag(lambda)
//! V^-1 D^-1` with `D` the exact balancing ([`Balancing::of_matrix`]) and
//! `V` holding, for each conjugate pair, one computed eigenvector and its
//! exact conjugate, so that coordinates of a real vector stay
//! conjugate-symmetric. Used by the eigenbasis stepper
//! ([`crate::sim::EigenStepper`]) and the pole-residue FRF kernel
//! ([`crate::analysis::frf::ResolventMethod::Eigen`]).
//!
//! One policy: a basis is refused ([`EigenbasisError`]) when the
//! eigensolver fails, when the eigenvalues are not in conjugate pairs, or
//! when an eigenvalue is too ill-conditioned for `V` to invert to working
//! accuracy: the largest eigenvalue condition number `|v_k| |w_k|`
//! (`w_k^T` row `k` of `V^-1`) is not finite or at least
//! [`MAX_CONDITION`]. This is the one threshold of both users: a (nearly)
//! defective matrix has no usable basis. (It is at most the basis
//! condition `||V||_F ||V^-1||_F`, which the stepper used to bound by the
//! same number: every loop it accepted is still accepted, with the same
//! basis; the FRF kernel used to accept any finite `V^-1`.) Whether a
//! usable basis is accurate enough for a purpose is the user's decision
//! (the FRF's `Auto` kernel selection checks against a dense solve).

use super::balance::Balancing;
use faer::linalg::solvers::DenseSolveCore;
use faer::{c64, Mat, MatRef};

/// Largest accepted eigenvalue condition number `|v_k| |w_k|` of the
/// (balanced) eigenvector basis (at least eight of sixteen digits left).
pub const MAX_CONDITION: f64 = 1e8;

/// Why a matrix has no usable conjugate eigenbasis.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EigenbasisError {
    /// The eigenvalue solver failed.
    #[error("the eigendecomposition did not converge")]
    NoConvergence,
    /// The eigenvalues of the real matrix are not in conjugate pairs.
    #[error("the eigenvalues are not in conjugate pairs")]
    NotConjugate,
    /// The eigenvector basis does not invert to working accuracy (a
    /// defective or nearly defective matrix).
    #[error("the matrix is not diagonalisable to working accuracy (eigenvalue condition {condition:.1e})")]
    IllConditioned {
        /// The largest eigenvalue condition number (NaN or infinite when
        /// `V` is singular).
        condition: f64,
    },
}

impl crate::error::Classify for EigenbasisError {
    /// A (nearly) defective matrix is the caller's: no eigenbasis exists to
    /// step or evaluate in (another method is needed); a solver failure is
    /// the computation's.
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::IllConditioned { .. } => ErrorKind::Input,
            Self::NoConvergence | Self::NotConjugate => ErrorKind::Computation,
        }
    }
}

/// One kept coordinate: a real eigenvalue, or the upper member
/// (`Im lambda > 0`) of a conjugate pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kept {
    /// The eigenvalue (1/s for a state matrix).
    pub lambda: c64,
    /// `true` for the upper member of a pair (its conjugate is implied).
    pub pair: bool,
}

/// The balanced conjugate eigenbasis (module docs).
#[derive(Clone, Debug)]
pub struct ConjugateEigenbasis {
    balancing: Balancing,
    eigenvalues: Vec<c64>,
    kept: Vec<Kept>,
    v: Mat<c64>,
    vinv: Mat<c64>,
    condition: f64,
}

impl ConjugateEigenbasis {
    /// Balances the square matrix `a` and diagonalises it (module docs for
    /// when it refuses).
    pub fn new(a: MatRef<'_, f64>) -> Result<Self, EigenbasisError> {
        let (balanced, balancing) = Balancing::of_matrix(a);
        Self::from_balanced(balanced, balancing)
    }

    /// [`new`](Self::new) for a matrix already balanced: `balanced` is
    /// `D^-1 A D` with `D` of `balancing`.
    pub fn from_balanced(balanced: Mat<f64>, balancing: Balancing) -> Result<Self, EigenbasisError> {
        let n = balanced.nrows();
        let evd = balanced.eigen().map_err(|_| EigenbasisError::NoConvergence)?;
        let (u, s) = (evd.U(), evd.S());
        let eigenvalues: Vec<c64> = (0..n).map(|i| s[i]).collect();
        // Kept coordinates: real eigenvalues (factor 1) and the upper member
        // of each conjugate pair; V pairs each kept vector with its exact
        // conjugate.
        let mut kept_at: Vec<(Kept, usize)> = Vec::new();
        let (mut n_up, mut n_down) = (0, 0);
        for (i, &lambda) in eigenvalues.iter().enumerate() {
            if lambda.im > 0.0 {
                kept_at.push((Kept { lambda, pair: true }, i));
                n_up += 1;
            } else if lambda.im < 0.0 {
                n_down += 1;
            } else {
                kept_at.push((Kept { lambda, pair: false }, i));
            }
        }
        if n_up != n_down {
            return Err(EigenbasisError::NotConjugate);
        }
        let mut v = Mat::<c64>::zeros(n, n);
        let mut col = 0;
        for &(_, i) in &kept_at {
            for r in 0..n {
                v[(r, col)] = u[(r, i)];
            }
            col += 1;
        }
        for &(k, i) in &kept_at {
            if k.pair {
                for r in 0..n {
                    v[(r, col)] = u[(r, i)].conj();
                }
                col += 1;
            }
        }
        let vinv = v.partial_piv_lu().inverse();
        let condition = max_eigenvalue_condition(v.as_ref(), vinv.as_ref());
        if !condition.is_finite() || condition >= MAX_CONDITION {
            return Err(EigenbasisError::IllConditioned { condition });
        }
        Ok(Self {
            balancing,
            eigenvalues,
            kept: kept_at.into_iter().map(|(k, _)| k).collect(),
            v,
            vinv,
            condition,
        })
    }

    /// Every eigenvalue, in the eigensolver's order.
    pub fn eigenvalues(&self) -> &[c64] {
        &self.eigenvalues
    }

    /// The kept coordinates: the first `kept().len()` columns of `V` and
    /// rows of `V^-1`.
    pub fn kept(&self) -> &[Kept] {
        &self.kept
    }

    /// Largest eigenvalue condition number `|v_k| |w_k|` (`w_k^T` row `k`
    /// of `V^-1`, so `w_k^T v_k = 1`) of the balanced matrix, below
    /// [`MAX_CONDITION`].
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// `V^-1 D^-1 B` (`n x n_in`): the inputs in eigen-coordinates.
    pub fn input(&self, b: MatRef<'_, f64>) -> Mat<c64> {
        let bb = self.balancing.input(b);
        let bc = Mat::<c64>::from_fn(bb.nrows(), bb.ncols(), |i, j| c64::new(bb[(i, j)], 0.0));
        &self.vinv * &bc
    }

    /// `C D V` (`n_out x n`): the outputs of the eigen-coordinates.
    pub fn output(&self, c: MatRef<'_, f64>) -> Mat<c64> {
        let cb = self.balancing.output(c);
        let cc = Mat::<c64>::from_fn(cb.nrows(), cb.ncols(), |i, j| c64::new(cb[(i, j)], 0.0));
        &cc * &self.v
    }

    /// Entry `(q, j)` of `V^-1 D^-1`: eigen-coordinate `q` of the unit vector `e_j`.
    pub fn coordinate(&self, q: usize, j: usize) -> c64 {
        self.vinv[(q, j)] / self.balancing.d()[j]
    }
}

/// `max_k |v_k| |w_k|` over the columns of `v` and the rows of `w = v^-1`.
fn max_eigenvalue_condition(v: MatRef<'_, c64>, w: MatRef<'_, c64>) -> f64 {
    let n = v.nrows();
    (0..n)
        .map(|k| {
            let vk: f64 = (0..n).map(|l| v[(l, k)].norm_sqr()).sum::<f64>().sqrt();
            let wk: f64 = (0..n).map(|l| w[(k, l)].norm_sqr()).sum::<f64>().sqrt();
            vk * wk
        })
        .fold(0.0, f64::max)
}
