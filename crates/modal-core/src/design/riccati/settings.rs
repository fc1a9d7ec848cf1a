//! The method choice, the settings and the solution of the Riccati solvers.

use faer::{c64, Mat};

/// Algorithm selection for [`care_with`](super::care_with).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CareMethod {
    /// `Doubling` for `n < DOUBLING_MAX_N` or a small spectral spread,
    /// else `EigenNewton`; a failed
    /// path (error, or relative residual above `AUTO_FALLBACK_RESIDUAL`)
    /// falls back to `EigenNewton` (`n >= EIGEN_NEWTON_MIN_N`, if not yet
    /// tried) and then to `Schur`.
    Auto,
    /// Extended-pencil QZ + reordering + Newton refinement.
    Schur,
    /// Eigenvector basis of the stable subspace + Newton-Kleinman.
    EigenNewton,
    /// Structured doubling algorithm (SDA) +
    /// Newton-Kleinman refinement.
    Doubling,
    /// QZ of the extended `(2n+m)` pencil with the descriptor matrix `E`,
    /// no inverse of `R` formed (SciPy's and SLICOT `sg02ad`'s method),
    /// then one Newton step when the residual is above `2 eps`: what [`care_general`](super::care_general) and
    /// [`dare_general`](super::dare_general) use when `E` is given, `R` is
    /// not positive definite or the anti-stabilising solution is asked for.
    Pencil,
}

crate::error::name_enum!(CareMethod, "method", {
    Auto => "auto",
    Schur => "schur",
    EigenNewton => "eigen-newton",
    Doubling => "doubling",
    Pencil => "pencil",
});

/// Settings of [`care_with`](super::care_with) and [`dare_with`](super::dare_with).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiSettings {
    /// Algorithm. [`dare_with`](super::dare_with) uses Schur for any
    /// method but [`CareMethod::Pencil`]; the Pencil path is taken anyway
    /// when `E` is given, `R` is not positive definite or
    /// [`stabilizing`](Self::stabilizing) is `false`.
    pub method: CareMethod,
    /// Apply symplectic balancing before the eigenvalue computation.
    pub balance: bool,
    /// Maximum number of Newton refinement steps after the Schur and the
    /// doubling methods.
    pub refine_steps: usize,
    /// Maximum number of Newton steps of [`CareMethod::EigenNewton`].
    pub newton_max_iter: usize,
    /// The largest relative residual ([`RiccatiSolution::residual`]) a
    /// result may have (default 1e-8); a worse one is refused as
    /// [`RiccatiError::Inaccurate`](super::RiccatiError::Inaccurate). Every
    /// path aims at 1e-12; badly scaled equations can miss it (SciPy then
    /// returns its result silently).
    pub max_residual: f64,
    /// The stabilising solution (default); `false` asks for the
    /// anti-stabilising one (closed loop in the open right half plane /
    /// outside the unit circle), which only [`CareMethod::Pencil`] computes.
    pub stabilizing: bool,
}

impl Default for RiccatiSettings {
    fn default() -> Self {
        Self {
            method: CareMethod::Auto,
            balance: true,
            refine_steps: 2,
            newton_max_iter: 12,
            max_residual: 1e-8,
            stabilizing: true,
        }
    }
}

/// Solution of an algebraic Riccati equation.
#[derive(Clone, Debug)]
pub struct RiccatiSolution {
    /// Stabilising solution `X` (`n x n`, symmetric).
    pub x: Mat<f64>,
    /// Feedback gain `K` (`m x n`), closed loop `A - B K`.
    pub gain: Mat<f64>,
    /// Relative residual `||Res(X)||_F / (||Q||_F + 2 ||A^T X||_F +
    /// ||(XB+S) K||_F)` (continuous) or `||Res(X)||_F / (||Q||_F +
    /// ||A^T X A||_F + ||X||_F + ||(A^T X B + S) K||_F)` (discrete): a
    /// backward-error measure.
    pub residual: f64,
    /// Reciprocal of an estimate of the relative condition number of the
    /// equation (Byers / Kenney-Hewer bound
    /// `||Omega^-1|| (||Q|| + 2||A|| ||X|| + ||G|| ||X||^2) / ||X||` with
    /// `||Omega^-1|| ~ ||P||_F`, `P` the solution of the closed-loop Lyapunov
    /// (Stein) equation with identity right-hand side, for the closed loop
    /// of the last Newton iterate before `X`; discrete: `||A||`
    /// replaced by `||A||^2`). In `[0, 1]`; small means ill-conditioned.
    /// [`CareMethod::Pencil`]: the reciprocal 1-norm condition number of
    /// `E U1` in the orthonormal basis of the deflating subspace (SLICOT
    /// `sg02ad`'s `RCONDU`), a bound on how accurately `X` is formed.
    pub rcond: f64,
    /// Eigenvalues of `A - B K` (`n` values).
    pub closed_loop_eigs: Vec<c64>,
    /// Method actually used.
    pub method: CareMethod,
    /// Newton steps applied (refinement or iteration).
    pub newton_steps: usize,
}
