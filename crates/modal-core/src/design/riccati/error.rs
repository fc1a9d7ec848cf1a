//! The errors of the Riccati solvers.

use crate::linalg::LinalgError;

/// Errors of the Riccati solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// `R` is not (numerically) positive definite.
    #[error("argument `{arg}` is not positive definite")]
    NotPositiveDefinite {
        /// Name of the offending argument.
        arg: &'static str,
    },
    /// A matrix that must be inverted is (numerically) singular: `r` in the
    /// continuous equation, `r + b'xb` at the solution of the discrete one.
    #[error("`{arg}` is singular (reciprocal condition {rcond:.1e})")]
    Singular {
        /// The matrix.
        arg: &'static str,
        /// Its reciprocal 1-norm condition number.
        rcond: f64,
    },
    /// The Hamiltonian (symplectic) pencil has eigenvalues on or
    /// numerically near the imaginary axis (unit circle): no stabilising
    /// solution exists, or it cannot be computed reliably.
    #[error("eigenvalues on or near the stability boundary (relative distance {distance:e})")]
    EigenvaluesOnBoundary {
        /// Distance to the boundary relative to the tolerance (`<= 1`; the
        /// tolerance is `10 eps ||H||`, or `1e-6 |l|` on the near-axis test).
        distance: f64,
    },
    /// The pencil does not have exactly `n` stable eigenvalues.
    #[error("no stabilising solution: {stable} stable eigenvalues, expected {expected}")]
    NoStabilizingSolution {
        /// Number of stable eigenvalues found.
        stable: usize,
        /// Required number (`n`).
        expected: usize,
    },
    /// `U11` of the stable deflating subspace is singular: `(A, B)` is not
    /// stabilisable (or the solution is unbounded).
    #[error("no stabilising solution: U11 is singular (rcond {rcond:e}); (A, B) not stabilisable?")]
    NotStabilizable {
        /// Reciprocal 1-norm condition number of `U11`.
        rcond: f64,
    },
    /// The computed `X` does not stabilise `A - B K`.
    #[error("the computed solution is not stabilising (closed-loop margin {margin:e})")]
    NotStabilizing {
        /// Largest real part (continuous) or modulus minus one (discrete)
        /// of the closed-loop eigenvalues.
        margin: f64,
    },
    /// The best solution found misses the accepted residual
    /// ([`RiccatiSettings::max_residual`](super::RiccatiSettings::max_residual)).
    #[error(
        "no solution within the accepted relative residual {max_residual:.1e}: the best found ({method:?}) has \
         {residual:.1e} (condition estimate rcond {rcond:.1e}); the equation is badly scaled or ill-conditioned: \
         rescale the states, or accept a larger residual with RiccatiSettings::max_residual"
    )]
    Inaccurate {
        /// The best relative residual found.
        residual: f64,
        /// The accepted one.
        max_residual: f64,
        /// The condition estimate of that solution.
        rcond: f64,
        /// The method that found it.
        method: super::CareMethod,
    },
    /// Bad input shared with the dense kernels (wrong shape, NaN or
    /// infinite entries, `Q` or `R` not symmetric; the argument is named),
    /// or a dense kernel failed (QR/QZ non-convergence, rejected swap).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// The structured doubling algorithm ([`CareMethod::Doubling`](super::CareMethod::Doubling)) broke
    /// down (singular `A - gamma I` or `I + G_k H_k`, non-finite iterate),
    /// did not converge, or converged to a closed loop with eigenvalues
    /// within `1e-6` (relative) of the imaginary axis, which this path cannot
    /// certify (use [`CareMethod::Schur`](super::CareMethod::Schur)).
    #[error("doubling algorithm broke down, did not converge or is uncertain at step {iteration}")]
    DoublingBreakdown {
        /// Doubling step at which it happened (0: the Cayley transform).
        iteration: usize,
    },
}

impl crate::error::Classify for RiccatiError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::NotPositiveDefinite { .. } => ErrorKind::Input,
            Self::Singular { arg, .. } if *arg == "r" => ErrorKind::Input,
            Self::Linalg(e) => crate::error::Classify::kind(e),
            _ => ErrorKind::Computation,
        }
    }
}

impl From<crate::error::ArgumentError> for RiccatiError {
    fn from(e: crate::error::ArgumentError) -> Self {
        Self::Linalg(e.into())
    }
}
