//! Controllability and observability: the Kalman matrices, a scaled Kalman
//! rank test, and the Popov-Belevitch-Hautus (PBH) test per eigenvalue.
//!
//! Conventions follow python-control: `ctrb(A, B) = [B, AB, ..., A^(n-1) B]`
//! and `obsv(A, C) = [C; CA; ...; C A^(n-1)]`.
//!
//! # Which test to trust
//!
//! The Kalman rank test ([`kalman_rank`]) is a textbook criterion but a poor
//! numerical one for stiff systems, and modal models of flexible structures
//! are stiff: see [`kalman_rank`] for why. The PBH test
//! ([`pbh_controllable_modes`]) works one eigenvalue at a time, never forms a
//! power of `A`, and is the one to trust. It also says *which* mode is
//! uncontrollable ("the actuator at node 11 cannot act on mode 2").

use crate::error::ArgumentError;
use crate::linalg::eig::balance;
use faer::{c64, Mat, MatRef};

/// Relative threshold on the PBH measure below which an eigenvalue is
/// declared uncontrollable (or unobservable).
///
/// The measure of [`pbh_controllable_modes`] is scale-free; for an exactly
/// uncontrollable mode it is at round-off level (about `1e-16`), for
/// well-actuated modes it is typically `1e-4` to `1`. `1e-10` sits well
/// between the two; a mode with a measure below it cannot be moved by any gain
/// of sensible size.
pub(crate) const PBH_TOL: f64 = 1e-10;

/// Errors of the analysis functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A bad argument (shape, non-finite), named (`"A"`, `"B"`, `"C"`, ...).
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// An eigenvalue or singular value decomposition did not converge.
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

impl crate::error::Classify for AnalysisError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) => ErrorKind::Input,
            Self::NoConvergence(_) => ErrorKind::Computation,
        }
    }
}

/// PBH measure of one eigenvalue of `A`, see [`pbh_controllable_modes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PbhMode {
    /// The eigenvalue `lambda` of `A`.
    pub eigenvalue: c64,
    /// Normalised smallest singular value of `[A - lambda I, B]`, in `[0, 1]`.
    /// Zero (to round-off) means the mode is uncontrollable.
    pub measure: f64,
}

impl PbhMode {
    /// Whether the measure is at least `1e-10`.
    pub fn is_controllable(&self) -> bool {
        self.measure >= PBH_TOL
    }
}

/// The controllability matrix `[B, AB, A^2 B, ..., A^(n-1) B]`.
///
/// `a`: `n x n`, `b`: `n x m`; the result is `n x (n m)`. Same semantics as
/// python-control's `ctrb`. Note that for stiff systems this matrix is badly
/// scaled (see [`kalman_rank`]).
pub fn ctrb(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>, AnalysisError> {
    check_square("A", a)?;
    check_rows("B", b, a.nrows(), "n rows (n = A.nrows())")?;
    check_finite("A", a)?;
    check_finite("B", b)?;
    Ok(krylov(a, b))
}

/// The observability matrix `[C; CA; C A^2; ...; C A^(n-1)]`.
///
/// `a`: `n x n`, `c`: `p x n`; the result is `(n p) x n`. Same semantics as
/// python-control's `obsv`; it is the transpose of `ctrb(A^T, C^T)`.
pub fn obsv(a: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Result<Mat<f64>, AnalysisError> {
    check_square("A", a)?;
    check_cols("C", c, a.nrows(), "n columns (n = A.nrows())")?;
    check_finite("A", a)?;
    check_finite("C", c)?;
    Ok(krylov(a.transpose(), c.transpose()).transpose().to_owned())
}

/// Scaled Kalman rank test: the numerical rank of the controllability matrix.
///
/// `a`: `n x n`, `b`: `n x m`. The pair is controllable iff the result is `n`.
/// For observability call `kalman_rank(A^T, C^T)`.
///
/// # Scaling and tolerance
///
/// To remove the trivial scale effects, `A` is divided by its Frobenius norm
/// (this does not change the rank of `[B, AB, ...]`) and every column of the
/// resulting Krylov matrix is normalised to unit length. The rank is the
/// number of singular values larger than `max(n, n m) * eps * sigma_max`
/// (the tolerance of `numpy.linalg.matrix_rank`), with `eps = f64::EPSILON`.
///
/// # Why not to trust it for modal systems
///
/// The columns `A^k B` are a Krylov sequence: the contribution of a mode with
/// frequency `omega_r` grows like `omega_r^k`. A modal model of `N` modes has
/// `n = 2N` states, so the powers `A^0 ... A^(n-1)` span a dynamic range of
/// `(omega_max / omega_min)^(2N-1)`, and in physical units the entries of
/// `A^(n-1) B` are of order `omega_max^(2N)`. For the 6-mode simply supported
/// beam (23 Hz to 830 Hz, ratio 36; `n = 12`) this is `36^11 ~ 1e17 > 1 / eps`:
/// the later columns are numerically parallel to the highest mode and the
/// decisive singular values sit at round-off level. Measured on that beam:
///
/// | actuator at | true rank | unscaled `ctrb` + `numpy.linalg.matrix_rank` | this function |
/// |-------------|-----------|----------------------------------------------|---------------|
/// | 0.45 m      | 12        | 4 (`cond = 2e41`)                            | 12            |
/// | 0.5 m       | 6         | 3                                            | 7             |
///
/// The unscaled test declares a controllable beam uncontrollable; the scaled
/// one fixes that case but still miscounts the midspan actuator (its 7th
/// singular value, `1.7e-14`, is just above the tolerance). No tolerance
/// separates the two cases reliably. The PBH test
/// ([`pbh_controllable_modes`]) does not form powers of `A`, separates them by
/// more than ten orders of magnitude, and should be used instead.
pub fn kalman_rank(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<usize, AnalysisError> {
    check_square("A", a)?;
    check_rows("B", b, a.nrows(), "n rows (n = A.nrows())")?;
    check_finite("A", a)?;
    check_finite("B", b)?;
    let n = a.nrows();
    let m = b.ncols();
    let norm_a = a.norm_l2();
    let a_scaled = if norm_a > 0.0 {
        Mat::from_fn(n, n, |i, j| a[(i, j)] / norm_a)
    } else {
        a.to_owned()
    };
    let mut k = krylov(a_scaled.as_ref(), b);
    for j in 0..k.ncols() {
        let norm = k.col(j).norm_l2();
        if norm > 0.0 {
            for i in 0..n {
                k[(i, j)] /= norm;
            }
        }
    }
    let s = k
        .singular_values()
        .map_err(|_| AnalysisError::NoConvergence("singular value decomposition"))?;
    let smax = s.first().copied().unwrap_or(0.0);
    let tol = (n.max(n * m) as f64) * f64::EPSILON * smax;
    Ok(s.iter().filter(|&&x| x > tol).count())
}

/// PBH controllability measure for every eigenvalue of `A`.
///
/// `a`: `n x n`, `b`: `n x m`. For each eigenvalue `lambda` of `A` returns
/// `sigma_min([A - lambda I, B]) / ||[A, B]||_F`, computed on a rescaled but
/// equivalent pair:
///
/// * `A` is balanced by a diagonal similarity `D` of powers of two
///   (Parlett-Reinsch, as LAPACK `gebal`), `A <- D^-1 A D`, `B <- D^-1 B`. For a
///   modal model this turns the blocks `[[0, 1], [-w^2, -2 zeta w]]` into
///   blocks of size `w` on both off-diagonals, so that modes with very
///   different frequencies are compared fairly;
/// * `B` is multiplied by the scalar `||A||_F / ||B||_F` (an input scaling).
///
/// Neither step changes controllability, and the measure is invariant to
/// diagonal state scaling (up to powers of two) and to scalar input scaling.
/// It is zero exactly when the PBH rank condition `rank [A - lambda I, B] = n`
/// fails, i.e. when the mode of `lambda` cannot be influenced by the inputs.
/// Compare with `1e-10` (the threshold of [`PbhMode::is_controllable`]).
///
/// The result is sorted by increasing `|lambda|`, and for equal modulus by
/// decreasing imaginary part, so that for a lightly damped modal model the
/// entries `2r, 2r + 1` belong to mode `r + 1`.
pub fn pbh_controllable_modes(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Vec<PbhMode>, AnalysisError> {
    check_square("A", a)?;
    check_rows("B", b, a.nrows(), "n rows (n = A.nrows())")?;
    check_finite("A", a)?;
    check_finite("B", b)?;
    pbh_unchecked(a, b)
}

/// PBH observability measure for every eigenvalue of `A`, by duality:
/// `pbh_controllable_modes(A^T, C^T)`.
///
/// `a`: `n x n`, `c`: `p x n`. Zero measure means the mode is invisible to
/// the sensors (for example a displacement sensor at a node of the mode).
pub fn pbh_observable_modes(a: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Result<Vec<PbhMode>, AnalysisError> {
    check_square("A", a)?;
    check_cols("C", c, a.nrows(), "n columns (n = A.nrows())")?;
    check_finite("A", a)?;
    check_finite("C", c)?;
    pbh_unchecked(a.transpose(), c.transpose())
}

/// [`pbh_controllable_modes`] of a checked pair: balance, then measure.
fn pbh_unchecked(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Vec<PbhMode>, AnalysisError> {
    let (a_bal, d) = balance(a);
    let b_bal = Mat::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] / d[i]);
    pbh_measures(a_bal.as_ref(), b_bal.as_ref())
}

/// PBH measures of an already balanced pair (see [`pbh_controllable_modes`]).
pub(crate) fn pbh_measures(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Vec<PbhMode>, AnalysisError> {
    let n = a.nrows();
    let m = b.ncols();
    let norm_a = a.norm_l2();
    let norm_b = b.norm_l2();
    let input_scale = if norm_a > 0.0 && norm_b > 0.0 {
        norm_a / norm_b
    } else {
        1.0
    };
    let norm = (norm_a * norm_a + (norm_b * input_scale).powi(2)).sqrt();
    let mut eig = a
        .eigenvalues()
        .map_err(|_| AnalysisError::NoConvergence("eigenvalue decomposition"))?;
    sort_eigenvalues(&mut eig);
    let mut out: Vec<PbhMode> = Vec::with_capacity(n);
    for &lambda in &eig {
        // A conjugate eigenvalue has the same singular values.
        if let Some(prev) = out
            .iter()
            .find(|p| p.eigenvalue.im != 0.0 && p.eigenvalue == lambda.conj())
        {
            out.push(PbhMode {
                eigenvalue: lambda,
                measure: prev.measure,
            });
            continue;
        }
        let sigma_min = if lambda.im == 0.0 {
            let mat = Mat::from_fn(n, n + m, |i, j| {
                if j < n {
                    a[(i, j)] - if i == j { lambda.re } else { 0.0 }
                } else {
                    b[(i, j - n)] * input_scale
                }
            });
            smallest_singular_value(mat.as_ref())?
        } else {
            let mat = Mat::from_fn(n, n + m, |i, j| {
                if j < n {
                    c64::new(a[(i, j)], 0.0) - if i == j { lambda } else { c64::new(0.0, 0.0) }
                } else {
                    c64::new(b[(i, j - n)] * input_scale, 0.0)
                }
            });
            smallest_singular_value(mat.as_ref())?
        };
        let measure = if norm > 0.0 { sigma_min / norm } else { 0.0 };
        out.push(PbhMode {
            eigenvalue: lambda,
            measure,
        });
    }
    Ok(out)
}

fn smallest_singular_value<T>(mat: MatRef<'_, T>) -> Result<f64, AnalysisError>
where
    T: faer::traits::ComplexField<Real = f64>,
{
    let s = mat
        .singular_values()
        .map_err(|_| AnalysisError::NoConvergence("singular value decomposition"))?;
    Ok(s.last().copied().unwrap_or(0.0))
}

/// Sort by increasing modulus, then by decreasing imaginary part.
pub(crate) fn sort_eigenvalues(eig: &mut [c64]) {
    eig.sort_by(|x, y| {
        x.norm()
            .total_cmp(&y.norm())
            .then(y.im.total_cmp(&x.im))
            .then(x.re.total_cmp(&y.re))
    });
}

/// `[B, AB, ..., A^(n-1) B]` without checks.
fn krylov(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    let m = b.ncols();
    let mut out = Mat::<f64>::zeros(n, n * m);
    out.as_mut().get_mut(.., 0..m).copy_from(b);
    for k in 1..n {
        let prev = out.as_ref().get(.., (k - 1) * m..k * m).to_owned();
        let next = a * &prev;
        out.as_mut().get_mut(.., k * m..(k + 1) * m).copy_from(&next);
    }
    out
}

/// The shape error of `m` (argument `arg`): its `(rows, cols)`, `expected` in words.
fn shape_error(arg: &'static str, m: MatRef<'_, f64>, expected: String) -> AnalysisError {
    ArgumentError::Shape {
        arg: arg.into(),
        expected,
        found: format!("({}, {})", m.nrows(), m.ncols()),
    }
    .into()
}

/// `m` (argument `arg`) must be square and non-empty.
pub(crate) fn check_square(arg: &'static str, m: MatRef<'_, f64>) -> Result<(), AnalysisError> {
    if m.nrows() != m.ncols() || m.nrows() == 0 {
        return Err(shape_error(arg, m, "square and non-empty".into()));
    }
    Ok(())
}

/// `m` (argument `arg`) must have `rows` rows (`expected` in words) and a column.
pub(crate) fn check_rows(
    arg: &'static str,
    m: MatRef<'_, f64>,
    rows: usize,
    expected: &str,
) -> Result<(), AnalysisError> {
    if m.nrows() != rows || m.ncols() == 0 {
        return Err(shape_error(arg, m, format!("{expected} and at least one column")));
    }
    Ok(())
}

/// `m` (argument `arg`) must have `cols` columns (`expected` in words) and a row.
pub(crate) fn check_cols(
    arg: &'static str,
    m: MatRef<'_, f64>,
    cols: usize,
    expected: &str,
) -> Result<(), AnalysisError> {
    if m.ncols() != cols || m.nrows() == 0 {
        return Err(shape_error(arg, m, format!("{expected} and at least one row")));
    }
    Ok(())
}

/// `m` (argument `arg`) must be finite.
pub(crate) fn check_finite(arg: &'static str, m: MatRef<'_, f64>) -> Result<(), AnalysisError> {
    Ok(crate::linalg::check_finite(m, arg)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn ctrb_obsv_small() {
        let a = mat![[0.0, 1.0], [-2.0, -3.0]];
        let b = mat![[0.0], [1.0]];
        let c = mat![[1.0, 0.0]];
        let k = ctrb(a.as_ref(), b.as_ref()).unwrap();
        assert_eq!(k, mat![[0.0, 1.0], [1.0, -3.0]]);
        let o = obsv(a.as_ref(), c.as_ref()).unwrap();
        assert_eq!(o, mat![[1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(kalman_rank(a.as_ref(), b.as_ref()).unwrap(), 2);
        let b0 = mat![[1.0], [0.0]];
        let a_diag = mat![[1.0, 0.0], [0.0, 2.0]];
        assert_eq!(kalman_rank(a_diag.as_ref(), b0.as_ref()).unwrap(), 1);
    }

    #[test]
    fn ctrb_multi_input_layout() {
        let a = mat![[1.0, 2.0], [3.0, 4.0]];
        let b = mat![[1.0, 0.0], [0.0, 1.0]];
        let k = ctrb(a.as_ref(), b.as_ref()).unwrap();
        assert_eq!(k, mat![[1.0, 0.0, 1.0, 2.0], [0.0, 1.0, 3.0, 4.0]]);
    }

    #[test]
    fn shape_and_nan_errors() {
        let a = mat![[0.0, 1.0], [-2.0, -3.0]];
        let b = mat![[0.0], [1.0], [2.0]];
        let arg = |e: AnalysisError| match e {
            AnalysisError::Argument(a) => a,
            other => panic!("{other}"),
        };
        let e = arg(ctrb(a.as_ref(), b.as_ref()).unwrap_err());
        assert!(matches!(e, ArgumentError::Shape { .. }) && e.arg() == "B", "{e}");
        let c = mat![[1.0, f64::NAN]];
        assert_eq!(
            arg(pbh_observable_modes(a.as_ref(), c.as_ref()).unwrap_err()),
            ArgumentError::non_finite("C")
        );
        let rect = Mat::<f64>::zeros(2, 3);
        let e = arg(kalman_rank(rect.as_ref(), b.as_ref()).unwrap_err());
        assert!(matches!(e, ArgumentError::Shape { .. }) && e.arg() == "A", "{e}");
    }

    #[test]
    fn pbh_flags_decoupled_state() {
        // Second state is not reachable from the input.
        let a = mat![[-1.0, 0.0], [0.0, -2.0]];
        let b = mat![[1.0], [0.0]];
        let modes = pbh_controllable_modes(a.as_ref(), b.as_ref()).unwrap();
        assert_eq!(modes.len(), 2);
        assert!(modes[0].is_controllable());
        assert_eq!(modes[1].eigenvalue, c64::new(-2.0, 0.0));
        assert!(modes[1].measure < 1e-15);
    }

    #[test]
    fn balance_is_exact_similarity() {
        let a = mat![[0.0, 1.0], [-1e8, -2e2]];
        let (m, d) = balance(a.as_ref());
        for i in 0..2 {
            for j in 0..2 {
                assert_eq!(m[(i, j)], a[(i, j)] * d[j] / d[i]);
            }
        }
        // Off-diagonal entries within a factor 4 of each other.
        let ratio = (m[(0, 1)] / m[(1, 0)]).abs();
        assert!((0.25..=4.0).contains(&ratio), "ratio {ratio}");
    }
}
