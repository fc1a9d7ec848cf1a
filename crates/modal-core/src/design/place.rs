//! Pole placement by state feedback (`eig(A - B K) = poles`) and, by duality,
//! observer gains (`eig(A - L C) = poles`).
//!
//! Semantics follow `scipy.signal.place_poles` / python-control `place`: the
//! gain `K` (`m x n`) is such that the eigenvalues of `A - B K` are the
//! requested poles; complex poles come in conjugate pairs and a pole may be
//! repeated at most `rank(B)` times.
//!
//! # Method
//!
//! 1. The pair is balanced by an exact diagonal similarity of powers of two,
//!    `A <- D^-1 A D`, `B <- D^-1 B` (the gain is mapped back as `K D^-1`).
//!    This matters for modal models whose blocks `[[0, 1], [-w^2, -2 zeta w]]`
//!    span many orders of magnitude.
//! 2. Controllability is checked with the PBH test
//!    ([`crate::analysis::kalman::pbh_controllable_modes`]), never with the
//!    Kalman rank test.
//! 3. With `B = U0 Z` (`Z` from the SVD of `B`, `U1` the orthogonal complement
//!    of `range(B)`), the closed-loop eigenvector `x_j` of pole `lambda_j` must
//!    lie in `S_j = null(U1^T (A - lambda_j I))` (Kautsky, Nichols and Van
//!    Dooren 1985). An orthonormal basis of every `S_j` comes from a QR
//!    factorisation of `(A - lambda_j I)^H U1`.
//! 4. The eigenvectors `X = [x_1 ... x_n]` are chosen in the `S_j`:
//!    * single input (`rank B = 1`): every `S_j` is one-dimensional, `X` is
//!      unique up to scaling and so is `K` (the eigenvector method, not
//!      Ackermann's formula);
//!    * multi input: a greedy initialisation followed by sweeps of KNV
//!      "method 0": column `j` is replaced by the unit vector of `S_j` closest
//!      to the normal of the hyperplane spanned by the other columns, which
//!      increases `|det X|` (columns of unit norm) and thereby reduces the
//!      eigenvalue sensitivity `cond(X)`. The normals are the columns of
//!      `X^-H`, kept up to date with Sherman-Morrison updates and refactored
//!      every sweep. A complex pole's column is updated together with its
//!      conjugate partner, which keeps `K` real; a real pole's column is kept
//!      real by maximising over real combinations of its basis.
//! 5. `K = Z^+ U0^T (A - X Lambda X^-1)`, evaluated in real arithmetic with the
//!    real Schur-like basis `[Re x, Im x]` of each complex pair.
//! 6. The achieved poles are recomputed as the eigenvalues of `A - B K` (with
//!    faer, after an exact power-of-two balancing as LAPACK `geev` does) and
//!    compared with the requested ones. A gain that misses them by more than
//!    [`PlaceOptions::pole_tol`] is refused with [`PlaceError::Inaccurate`],
//!    which reports the achieved poles.

use crate::analysis::kalman::{self, AnalysisError, PBH_TOL};
use crate::error::ArgumentError;
use faer::{c64, Col, Mat, MatRef, Side};

/// Options of [`place_with`] and [`place_observer_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaceOptions {
    /// Maximum number of KNV sweeps (multi-input only). Default 30.
    pub max_iter: usize,
    /// Stop the sweeps when the relative change of `|det X|` over one sweep
    /// is below this. Default `1e-3` (as SciPy's `rtol`).
    pub tol: f64,
    /// Largest accepted relative error of an achieved pole,
    /// `|achieved - requested| / max(|requested|, 1e-8 max_k |requested_k|)`.
    /// A gain exceeding it is refused. Default `1e-6`.
    pub pole_tol: f64,
}

impl Default for PlaceOptions {
    fn default() -> Self {
        Self {
            max_iter: 30,
            tol: 1e-3,
            pole_tol: 1e-6,
        }
    }
}

/// A successful pole placement.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceResult {
    /// The gain: `K` (`m x n`) for [`place`], `L` (`n x p`) for
    /// [`place_observer`].
    pub k: Mat<f64>,
    /// Eigenvalues of `A - B K` (or `A - L C`), recomputed from the returned
    /// gain, listed in the order of the requested poles (`achieved_poles[i]`
    /// is the eigenvalue matched to `poles[i]`).
    pub achieved_poles: Vec<c64>,
    /// Largest relative error between achieved and requested poles (see
    /// [`PlaceOptions::pole_tol`]).
    pub max_rel_error: f64,
    /// 2-norm condition number of the closed-loop eigenvector matrix (unit
    /// columns, balanced coordinates): the sensitivity of the placed poles.
    pub eigvec_cond: f64,
    /// Number of KNV sweeps performed (0 for single input).
    pub iterations: usize,
    /// Relative change of `|det X|` over the last KNV sweep (0 when no
    /// sweep ran): below [`PlaceOptions::tol`] when the sweeps converged,
    /// SciPy's `place_poles(...).rtol`.
    pub rel_change: f64,
}

/// Why a placement was refused. Each variant names the argument at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlaceError {
    /// A bad argument (shape, non-finite, an option out of range), named
    /// (`"A"`, `"B"`, `"C"`, `"poles"`, `"tol"`, `"pole_tol"`).
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// `poles` is not closed under complex conjugation.
    #[error("`poles`: pole {pole} at index {index} has no complex-conjugate partner")]
    NotConjugateClosed {
        /// Index in `poles`.
        index: usize,
        /// The pole.
        pole: c64,
    },
    /// A pole is repeated more often than the number of independent inputs
    /// (outputs, for an observer).
    #[error("`poles`: {pole} is repeated {multiplicity} times but rank(`{arg}`) = {rank}")]
    Multiplicity {
        /// The repeated pole.
        pole: c64,
        /// How often it appears.
        multiplicity: usize,
        /// `"B"` (or `"C"` for an observer).
        arg: &'static str,
        /// Numerical rank of that matrix.
        rank: usize,
    },
    /// `(A, B)` is not controllable: some eigenvalue of `A` fails the PBH test.
    #[error(
        "(`A`, `B`) is not controllable: eigenvalue {eigenvalue} of `A` has PBH measure \
         {measure:.3e} < {tol:.1e}"
    )]
    Uncontrollable {
        /// The least controllable eigenvalue of `A`.
        eigenvalue: c64,
        /// Its PBH measure.
        measure: f64,
        /// The threshold (`1e-10`).
        tol: f64,
    },
    /// `(A, C)` is not observable: some eigenvalue of `A` fails the PBH test.
    #[error(
        "(`A`, `C`) is not observable: eigenvalue {eigenvalue} of `A` has PBH measure \
         {measure:.3e} < {tol:.1e}"
    )]
    Unobservable {
        /// The least observable eigenvalue of `A`.
        eigenvalue: c64,
        /// Its PBH measure.
        measure: f64,
        /// The threshold (`1e-10`).
        tol: f64,
    },
    /// The closed-loop eigenvector matrix is numerically singular, so no
    /// usable gain could be formed.
    #[error("closed-loop eigenvector matrix is numerically singular (cond = {eigvec_cond:.3e})")]
    SingularEigenvectors {
        /// Condition number estimate (may be infinite).
        eigvec_cond: f64,
    },
    /// The computed gain does not place the poles to within `pole_tol`: the
    /// placement is too ill-conditioned. The gain is withheld.
    #[error(
        "placement refused: achieved poles miss the requested ones by a relative error of \
         {max_rel_error:.3e} > pole_tol = {pole_tol:.1e} (eigenvector condition number \
         {eigvec_cond:.3e}); achieved poles: {achieved_poles:?}"
    )]
    Inaccurate {
        /// The requested poles.
        requested: Vec<c64>,
        /// The eigenvalues of the closed loop with the withheld gain, matched
        /// to `requested`.
        achieved_poles: Vec<c64>,
        /// Largest relative error.
        max_rel_error: f64,
        /// The tolerance that was exceeded.
        pole_tol: f64,
        /// Condition number of the closed-loop eigenvector matrix.
        eigvec_cond: f64,
    },
    /// An eigenvalue, singular value or QR decomposition failed.
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

impl crate::error::Classify for PlaceError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::SingularEigenvectors { .. } | Self::Inaccurate { .. } | Self::NoConvergence(_) => {
                ErrorKind::Computation
            }
            _ => ErrorKind::Input,
        }
    }
}

impl From<AnalysisError> for PlaceError {
    fn from(e: AnalysisError) -> Self {
        match e {
            AnalysisError::Argument(a) => PlaceError::Argument(a),
            AnalysisError::NoConvergence(what) => PlaceError::NoConvergence(what),
        }
    }
}

/// State-feedback gain `K` with `eig(A - B K) = poles`, default options.
///
/// `a`: `n x n`, `b`: `n x m`, `poles`: `n` values closed under conjugation,
/// each repeated at most `rank(B)` times. Returns `K` (`m x n`) with the
/// achieved poles; see [`place_with`].
///
/// # Examples
///
/// The double integrator to poles -1 and -2: s^2 + k2 s + k1 = (s + 1)(s + 2),
/// so K = [2, 3].
///
/// ```
/// use faer::{c64, Mat};
/// use modal_core::design::place;
///
/// let a = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
/// let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
/// let res = place(a.as_ref(), b.as_ref(), &[c64::new(-1.0, 0.0), c64::new(-2.0, 0.0)])?;
/// assert!((res.k[(0, 0)] - 2.0).abs() < 1e-10 && (res.k[(0, 1)] - 3.0).abs() < 1e-10);
/// assert!(res.max_rel_error < 1e-10);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn place(a: MatRef<'_, f64>, b: MatRef<'_, f64>, poles: &[c64]) -> Result<PlaceResult, PlaceError> {
    place_with(a, b, poles, &PlaceOptions::default())
}

/// State-feedback gain `K` with `eig(A - B K) = poles`.
///
/// `a`: `n x n`, `b`: `n x m`, `poles`: `n` values. See the [module
/// documentation](self) for the method. Errors: wrong shapes, non-finite
/// entries, poles not closed under conjugation, multiplicity above `rank(B)`,
/// an uncontrollable pair (PBH), and a gain whose achieved poles miss the
/// requested ones by more than `opts.pole_tol` ([`PlaceError::Inaccurate`]).
/// Never panics.
pub fn place_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    poles: &[c64],
    opts: &PlaceOptions,
) -> Result<PlaceResult, PlaceError> {
    kalman::check_square("A", a)?;
    kalman::check_rows("B", b, a.nrows(), "n rows (n = A.nrows())")?;
    kalman::check_finite("A", a)?;
    kalman::check_finite("B", b)?;
    let core = place_core(a, b, poles, opts, Role::Controller)?;
    let closed = a - b * &core.k;
    finish(closed.as_ref(), poles, core, opts.pole_tol)
}

/// Observer gain `L` with `eig(A - L C) = poles`, default options.
///
/// `a`: `n x n`, `c`: `p x n`. Returns `L` (`n x p`) in [`PlaceResult::k`];
/// see [`place_observer_with`].
pub fn place_observer(a: MatRef<'_, f64>, c: MatRef<'_, f64>, poles: &[c64]) -> Result<PlaceResult, PlaceError> {
    place_observer_with(a, c, poles, &PlaceOptions::default())
}

/// Observer gain `L` with `eig(A - L C) = poles`, by duality: `L = K^T` with
/// `K = place(A^T, C^T, poles)`.
///
/// `a`: `n x n`, `c`: `p x n`; `L` is `n x p`. Errors as for [`place_with`],
/// with observability (PBH on `(A^T, C^T)`) in place of controllability and
/// `rank(C)` bounding the multiplicities. The achieved poles are recomputed
/// from `A - L C`.
pub fn place_observer_with(
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    poles: &[c64],
    opts: &PlaceOptions,
) -> Result<PlaceResult, PlaceError> {
    kalman::check_square("A", a)?;
    kalman::check_cols("C", c, a.nrows(), "n columns (n = A.nrows())")?;
    kalman::check_finite("A", a)?;
    kalman::check_finite("C", c)?;
    let mut core = place_core(a.transpose(), c.transpose(), poles, opts, Role::Observer)?;
    core.k = core.k.transpose().to_owned();
    let closed = a - &core.k * c;
    finish(closed.as_ref(), poles, core, opts.pole_tol)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Controller,
    Observer,
}

/// How a requested pole enters the eigenvector matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Real,
    /// Positive imaginary part; the conjugate sits at the given index.
    Upper(usize),
    /// Negative imaginary part; its column is the conjugate of the column at
    /// the given index.
    Lower(usize),
}

struct Core {
    k: Mat<f64>,
    eigvec_cond: f64,
    iterations: usize,
    rel_change: f64,
}

fn place_core(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    poles: &[c64],
    opts: &PlaceOptions,
    role: Role,
) -> Result<Core, PlaceError> {
    let n = a.nrows();
    let input_arg = match role {
        Role::Controller => "B",
        Role::Observer => "C",
    };
    if poles.len() != n {
        return Err(ArgumentError::length("poles", n, poles.len()).into());
    }
    if poles.iter().any(|p| !(p.re.is_finite() && p.im.is_finite())) {
        return Err(ArgumentError::non_finite("poles").into());
    }
    if !(opts.tol.is_finite() && opts.tol >= 0.0) {
        return Err(ArgumentError::out_of_range("tol", opts.tol, "finite and >= 0").into());
    }
    if !(opts.pole_tol.is_finite() && opts.pole_tol > 0.0) {
        return Err(ArgumentError::out_of_range("pole_tol", opts.pole_tol, "finite and > 0").into());
    }
    let (poles, kinds) = pair_poles(poles)?;

    // Balance; the gain of the balanced pair maps back as K D^-1.
    let (a_bal, d) = crate::linalg::eig::balance(a);
    let b_bal = Mat::from_fn(n, b.ncols(), |i, j| b[(i, j)] / d[i]);

    // SVD of B: B = U S V^T, rank r.
    let svd = b_bal
        .svd()
        .map_err(|_| PlaceError::NoConvergence("singular value decomposition"))?;
    let s = svd.S().column_vector();
    let smax = if s.nrows() > 0 { s[0] } else { 0.0 };
    let rank_tol = (n.max(b.ncols()) as f64) * f64::EPSILON * smax;
    let r = (0..s.nrows()).filter(|&i| s[i] > rank_tol).count();

    let modes = kalman::pbh_measures(a_bal.as_ref(), b_bal.as_ref())?;
    if let Some(worst) = modes.iter().min_by(|x, y| x.measure.total_cmp(&y.measure)) {
        if worst.measure < PBH_TOL {
            return Err(match role {
                Role::Controller => PlaceError::Uncontrollable {
                    eigenvalue: worst.eigenvalue,
                    measure: worst.measure,
                    tol: PBH_TOL,
                },
                Role::Observer => PlaceError::Unobservable {
                    eigenvalue: worst.eigenvalue,
                    measure: worst.measure,
                    tol: PBH_TOL,
                },
            });
        }
    }

    if let Some((pole, multiplicity)) = max_multiplicity(&poles) {
        if multiplicity > r {
            return Err(PlaceError::Multiplicity {
                pole,
                multiplicity,
                arg: input_arg,
                rank: r,
            });
        }
    }

    let u = svd.U();
    let u0 = u.get(.., 0..r);
    let u1 = u.get(.., r..n);

    // Orthonormal bases of the admissible eigenvector subspaces (leaders only).
    let mut bases: Vec<Option<Mat<c64>>> = Vec::with_capacity(n);
    for (j, kind) in kinds.iter().enumerate() {
        bases.push(match kind {
            Kind::Lower(_) => None,
            _ => Some(null_basis(a_bal.as_ref(), u1, poles[j], r)),
        });
    }

    let mut x = initial_eigenvectors(n, &kinds, &bases);
    let (mut iterations, mut rel_change) = (0, 0.0);
    if r > 1 {
        (iterations, rel_change) = knv_sweeps(&mut x, &kinds, &bases, opts);
    }
    let eigvec_cond = condition_number(x.as_ref())?;

    // Real eigenvector basis X_R and Y = X_R Lambda_R.
    let mut xr = Mat::<f64>::zeros(n, n);
    let mut yr = Mat::<f64>::zeros(n, n);
    for (j, kind) in kinds.iter().enumerate() {
        match *kind {
            Kind::Real => {
                for i in 0..n {
                    xr[(i, j)] = x[(i, j)].re;
                    yr[(i, j)] = poles[j].re * x[(i, j)].re;
                }
            }
            Kind::Upper(p) => {
                let (re, im) = (poles[j].re, poles[j].im);
                for i in 0..n {
                    let (uu, vv) = (x[(i, j)].re, x[(i, j)].im);
                    xr[(i, j)] = uu;
                    xr[(i, p)] = vv;
                    yr[(i, j)] = re * uu - im * vv;
                    yr[(i, p)] = im * uu + re * vv;
                }
            }
            Kind::Lower(_) => {}
        }
    }
    // M = Y X_R^-1, i.e. X_R^T M^T = Y^T.
    let lu = xr.partial_piv_lu();
    let mt = faer::linalg::solvers::Solve::solve_transpose(&lu, yr.transpose());
    let resid = &a_bal - mt.transpose();
    let v = svd.V();
    // K_bal = V_r S_r^-1 U0^T (A - M)
    let mut w = u0.transpose() * &resid;
    for i in 0..r {
        let si = s[i];
        for j in 0..n {
            w[(i, j)] /= si;
        }
    }
    let k_bal = v.get(.., 0..r) * &w;
    let k = Mat::from_fn(k_bal.nrows(), n, |i, j| k_bal[(i, j)] / d[j]);
    if !all_finite(k.as_ref()) {
        return Err(PlaceError::SingularEigenvectors { eigvec_cond });
    }
    Ok(Core {
        k,
        eigvec_cond,
        iterations,
        rel_change,
    })
}

/// Recompute and check the achieved poles of the closed loop `closed`.
fn finish(closed: MatRef<'_, f64>, requested: &[c64], core: Core, pole_tol: f64) -> Result<PlaceResult, PlaceError> {
    let achieved = balanced_eigenvalues(closed)?;
    let achieved = match_poles(requested, &achieved);
    let max_rel_error = max_relative_error(requested, &achieved);
    if max_rel_error.is_nan() || max_rel_error > pole_tol {
        return Err(PlaceError::Inaccurate {
            requested: requested.to_vec(),
            achieved_poles: achieved,
            max_rel_error,
            pole_tol,
            eigvec_cond: core.eigvec_cond,
        });
    }
    Ok(PlaceResult {
        k: core.k,
        achieved_poles: achieved,
        max_rel_error,
        eigvec_cond: core.eigvec_cond,
        iterations: core.iterations,
        rel_change: core.rel_change,
    })
}

/// Eigenvalues of a real matrix after exact power-of-two balancing.
fn balanced_eigenvalues(m: MatRef<'_, f64>) -> Result<Vec<c64>, PlaceError> {
    if !all_finite(m) {
        return Err(PlaceError::SingularEigenvectors {
            eigvec_cond: f64::INFINITY,
        });
    }
    crate::linalg::eig::eigenvalues(m).ok_or(PlaceError::NoConvergence("eigenvalue decomposition"))
}

/// Pair complex poles with their conjugates. Returns the poles with each
/// partner set to the exact conjugate of its leader, and the kinds.
fn pair_poles(poles: &[c64]) -> Result<(Vec<c64>, Vec<Kind>), PlaceError> {
    let n = poles.len();
    let mut kinds = vec![Kind::Real; n];
    let mut paired = vec![false; n];
    let mut out = poles.to_vec();
    for i in 0..n {
        let p = poles[i];
        if p.im <= 0.0 {
            continue;
        }
        let target = p.conj();
        let tol = 1e-12 * p.norm();
        let partner = (0..n)
            .filter(|&j| !paired[j] && poles[j].im < 0.0)
            .map(|j| (j, (poles[j] - target).norm()))
            .filter(|&(_, dist)| dist <= tol)
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match partner {
            Some((j, _)) => {
                paired[j] = true;
                paired[i] = true;
                kinds[i] = Kind::Upper(j);
                kinds[j] = Kind::Lower(i);
                out[j] = target;
            }
            None => return Err(PlaceError::NotConjugateClosed { index: i, pole: p }),
        }
    }
    if let Some(j) = (0..n).find(|&j| poles[j].im < 0.0 && !paired[j]) {
        return Err(PlaceError::NotConjugateClosed {
            index: j,
            pole: poles[j],
        });
    }
    Ok((out, kinds))
}

/// The most repeated pole (exact equality) and its multiplicity.
fn max_multiplicity(poles: &[c64]) -> Option<(c64, usize)> {
    poles
        .iter()
        .map(|&p| (p, poles.iter().filter(|&&q| q == p).count()))
        .max_by_key(|&(_, count)| count)
}

/// Orthonormal basis (`n x r`) of `null(U1^T (A - lambda I))`, the subspace in
/// which the closed-loop eigenvector of `lambda` must lie.
fn null_basis(a: MatRef<'_, f64>, u1: MatRef<'_, f64>, lambda: c64, r: usize) -> Mat<c64> {
    let n = a.nrows();
    if u1.ncols() == 0 {
        return Mat::from_fn(n, n, |i, j| c64::new(if i == j { 1.0 } else { 0.0 }, 0.0));
    }
    // (U1^T (A - lambda I))^H = (A^T - conj(lambda) I) U1
    let atu1 = a.transpose() * u1;
    if lambda.im == 0.0 {
        let m = Mat::from_fn(n, u1.ncols(), |i, j| atu1[(i, j)] - lambda.re * u1[(i, j)]);
        let q = m.qr().compute_Q();
        Mat::from_fn(n, r, |i, j| c64::new(q[(i, n - r + j)], 0.0))
    } else {
        let lc = lambda.conj();
        let m = Mat::from_fn(n, u1.ncols(), |i, j| c64::new(atu1[(i, j)], 0.0) - lc * u1[(i, j)]);
        let q = m.qr().compute_Q();
        Mat::from_fn(n, r, |i, j| q[(i, n - r + j)])
    }
}

/// Greedy start: each leader's column is the unit vector of its subspace
/// farthest from the span of the columns chosen before it.
fn initial_eigenvectors(n: usize, kinds: &[Kind], bases: &[Option<Mat<c64>>]) -> Mat<c64> {
    let mut x = Mat::<c64>::zeros(n, n);
    let mut q: Vec<Col<c64>> = Vec::with_capacity(n);
    for (j, kind) in kinds.iter().enumerate() {
        let Some(s) = bases[j].as_ref() else {
            continue;
        };
        // P = (I - Q Q^H) S
        let mut p = s.clone();
        for qk in &q {
            let coeff = qk.adjoint() * &p;
            p -= qk * &coeff;
        }
        let g = p.adjoint() * &p;
        let col = match *kind {
            Kind::Real => {
                let gr = Mat::from_fn(g.nrows(), g.ncols(), |i, k| g[(i, k)].re);
                let w = top_eigenvectors_real(gr.as_ref(), 1);
                s * &real_to_complex_col(&w[0])
            }
            _ => {
                let w = top_eigenvector_hermitian(g.as_ref());
                let mut best = s * &w;
                if s.ncols() >= 2 {
                    // Alternative that keeps x and conj(x) apart when S is
                    // (nearly) real: x = S (w1 + i w2) / sqrt(2).
                    let gr = Mat::from_fn(g.nrows(), g.ncols(), |i, k| g[(i, k)].re);
                    let w2 = top_eigenvectors_real(gr.as_ref(), 2);
                    let wc = Col::from_fn(s.ncols(), |i| {
                        c64::new(w2[0][i], w2[1][i]) * std::f64::consts::FRAC_1_SQRT_2
                    });
                    let alt = s * &wc;
                    if pair_volume(&q, &alt) > pair_volume(&q, &best) {
                        best = alt;
                    }
                }
                best
            }
        };
        let col = normalized(col);
        add_to_basis(&mut q, &col);
        if let Kind::Upper(partner) = *kind {
            let conj = Col::from_fn(n, |i| col[i].conj());
            add_to_basis(&mut q, &conj);
            x.col_mut(partner).copy_from(&conj);
        }
        x.col_mut(j).copy_from(&col);
    }
    x
}

/// KNV method-0 sweeps; returns the number of sweeps and the relative
/// change of `|det X|` over the last one. `x` is replaced by the best
/// (largest `|det|`) matrix seen.
fn knv_sweeps(x: &mut Mat<c64>, kinds: &[Kind], bases: &[Option<Mat<c64>>], opts: &PlaceOptions) -> (usize, f64) {
    let n = x.nrows();
    let Some((mut xinv, mut logdet)) = inverse_logdet(x.as_ref()) else {
        return (0, 0.0);
    };
    let mut best = (logdet, x.clone());
    let (mut sweeps, mut change) = (0, 0.0);
    while sweeps < opts.max_iter {
        sweeps += 1;
        for (j, kind) in kinds.iter().enumerate() {
            let Some(s) = bases[j].as_ref() else {
                continue;
            };
            // Normal of the hyperplane of the other columns: column j of X^-H.
            let y = Col::from_fn(n, |i| xinv[(j, i)].conj());
            let c = s.adjoint() * &y;
            let new = match *kind {
                Kind::Real => {
                    // max |y^H S w| over real unit w.
                    let p = Mat::from_fn(c.nrows(), 2, |i, k| if k == 0 { c[i].re } else { c[i].im });
                    let g = p.transpose() * &p;
                    let v = top_eigenvectors_real(g.as_ref(), 1);
                    let w = &p * Col::from_fn(2, |i| v[0][i]);
                    s * Col::from_fn(w.nrows(), |i| c64::new(w[i], 0.0))
                }
                _ => s * &c,
            };
            let norm = new.norm_l2();
            if norm.is_nan() || norm <= 1e-300 {
                continue;
            }
            let new = normalized(new);
            if !sherman_morrison(x, &mut xinv, j, &new) {
                break;
            }
            if let Kind::Upper(partner) = *kind {
                let conj = Col::from_fn(n, |i| new[i].conj());
                if !sherman_morrison(x, &mut xinv, partner, &conj) {
                    break;
                }
            }
        }
        let Some((fresh, new_logdet)) = inverse_logdet(x.as_ref()) else {
            break;
        };
        xinv = fresh;
        if new_logdet > best.0 {
            best = (new_logdet, x.clone());
        }
        // Relative change of |det X|.
        change = (1.0 - (logdet - new_logdet).exp()).abs();
        logdet = new_logdet;
        if change <= opts.tol {
            break;
        }
    }
    *x = best.1;
    (sweeps, change)
}

/// Replace column `j` of `x` by `new` and update `xinv = x^-1` (rank one).
/// Returns false (and leaves `x`, `xinv` unchanged) when the update would
/// make `x` singular.
fn sherman_morrison(x: &mut Mat<c64>, xinv: &mut Mat<c64>, j: usize, new: &Col<c64>) -> bool {
    let n = x.nrows();
    let delta = Col::from_fn(n, |i| new[i] - x[(i, j)]);
    let z = &*xinv * &delta;
    let denom = c64::new(1.0, 0.0) + z[j];
    let denom_norm = denom.norm();
    if denom_norm.is_nan() || denom_norm <= 1e-12 {
        return false;
    }
    let row = xinv.row(j).to_owned();
    let inv_denom = c64::new(1.0, 0.0) / denom;
    for jj in 0..n {
        let rj = row[jj] * inv_denom;
        for i in 0..n {
            let zi = z[i];
            xinv[(i, jj)] -= zi * rj;
        }
    }
    x.col_mut(j).copy_from(new);
    true
}

/// `(x^-1, ln |det x|)`, or `None` if `x` is numerically singular.
fn inverse_logdet(x: MatRef<'_, c64>) -> Option<(Mat<c64>, f64)> {
    use faer::linalg::solvers::DenseSolveCore;
    let lu = x.partial_piv_lu();
    let u = lu.U();
    let mut logdet = 0.0;
    for i in 0..u.nrows() {
        let d = u[(i, i)].norm();
        if !d.is_finite() || d <= 0.0 {
            return None;
        }
        logdet += d.ln();
    }
    let inv = lu.inverse();
    let finite = (0..inv.ncols()).all(|j| (0..inv.nrows()).all(|i| inv[(i, j)].is_finite()));
    finite.then_some((inv, logdet))
}

fn condition_number(x: MatRef<'_, c64>) -> Result<f64, PlaceError> {
    let s = x
        .singular_values()
        .map_err(|_| PlaceError::NoConvergence("singular value decomposition"))?;
    let smax = s.first().copied().unwrap_or(0.0);
    let smin = s.last().copied().unwrap_or(0.0);
    Ok(if smin > 0.0 { smax / smin } else { f64::INFINITY })
}

/// The `count` eigenvectors of the largest eigenvalues of a real symmetric
/// matrix, largest first.
fn top_eigenvectors_real(g: MatRef<'_, f64>, count: usize) -> Vec<Vec<f64>> {
    let k = g.nrows();
    match g.self_adjoint_eigen(Side::Lower) {
        Ok(evd) => (0..count.min(k))
            .map(|c| {
                let col = evd.U().col(k - 1 - c);
                (0..k).map(|i| col[i]).collect()
            })
            .collect(),
        // Not reachable for finite input; fall back to unit vectors.
        Err(_) => (0..count.min(k))
            .map(|c| (0..k).map(|i| if i == c { 1.0 } else { 0.0 }).collect())
            .collect(),
    }
}

fn top_eigenvector_hermitian(g: MatRef<'_, c64>) -> Col<c64> {
    let k = g.nrows();
    match g.self_adjoint_eigen(Side::Lower) {
        Ok(evd) => evd.U().col(k - 1).to_owned(),
        Err(_) => Col::from_fn(k, |i| c64::new(if i == 0 { 1.0 } else { 0.0 }, 0.0)),
    }
}

fn real_to_complex_col(w: &[f64]) -> Col<c64> {
    Col::from_fn(w.len(), |i| c64::new(w[i], 0.0))
}

fn normalized(v: Col<c64>) -> Col<c64> {
    let norm = v.norm_l2();
    if norm > 0.0 {
        Col::from_fn(v.nrows(), |i| v[i] / norm)
    } else {
        v
    }
}

/// Component of `v` orthogonal to the orthonormal set `q` (two passes of
/// Gram-Schmidt).
fn orthogonal_part(q: &[Col<c64>], v: &Col<c64>) -> Col<c64> {
    let mut r = v.clone();
    for _ in 0..2 {
        for qk in q {
            let coeff = qk.adjoint() * &r;
            r -= qk * faer::Scale(coeff);
        }
    }
    r
}

fn add_to_basis(q: &mut Vec<Col<c64>>, v: &Col<c64>) {
    let r = orthogonal_part(q, v);
    let norm = r.norm_l2();
    if norm > 1e-10 * v.norm_l2() {
        q.push(Col::from_fn(r.nrows(), |i| r[i] / norm));
    }
}

/// Volume spanned by `x` and `conj(x)` beyond the span of `q`.
fn pair_volume(q: &[Col<c64>], x: &Col<c64>) -> f64 {
    let x = normalized(x.clone());
    let r1 = orthogonal_part(q, &x);
    let n1 = r1.norm_l2();
    if n1.is_nan() || n1 <= 0.0 {
        return 0.0;
    }
    let mut q2: Vec<Col<c64>> = q.to_vec();
    q2.push(Col::from_fn(r1.nrows(), |i| r1[i] / n1));
    let conj = Col::from_fn(x.nrows(), |i| x[i].conj());
    n1 * orthogonal_part(&q2, &conj).norm_l2()
}

/// Reorder `achieved` to match `requested`: pairs are assigned greedily by
/// increasing distance.
fn match_poles(requested: &[c64], achieved: &[c64]) -> Vec<c64> {
    let n = requested.len();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * achieved.len());
    for (i, r) in requested.iter().enumerate() {
        for (j, a) in achieved.iter().enumerate() {
            pairs.push(((r - a).norm(), i, j));
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out = vec![c64::new(f64::NAN, f64::NAN); n];
    let mut used_r = vec![false; n];
    let mut used_a = vec![false; achieved.len()];
    for (_, i, j) in pairs {
        if !used_r[i] && !used_a[j] {
            used_r[i] = true;
            used_a[j] = true;
            out[i] = achieved[j];
        }
    }
    out
}

/// Largest `|achieved - requested| / max(|requested|, 1e-8 max_k |requested_k|)`.
fn max_relative_error(requested: &[c64], achieved: &[c64]) -> f64 {
    let scale = requested.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let floor = (1e-8 * scale).max(f64::MIN_POSITIVE);
    requested
        .iter()
        .zip(achieved)
        .map(|(r, a)| {
            let e = (r - a).norm() / r.norm().max(floor);
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        })
        .fold(0.0, f64::max)
}

fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> c64 {
        c64::new(re, im)
    }

    #[test]
    fn pairing_and_conjugate_closure() {
        let (p, k) = pair_poles(&[c(-1.0, 2.0), c(-3.0, 0.0), c(-1.0, -2.0)]).unwrap();
        assert_eq!(k, vec![Kind::Upper(2), Kind::Real, Kind::Lower(0)]);
        assert_eq!(p[2], c(-1.0, -2.0));
        assert_eq!(
            pair_poles(&[c(-1.0, 2.0), c(-1.0, 2.0)]),
            Err(PlaceError::NotConjugateClosed {
                index: 0,
                pole: c(-1.0, 2.0)
            })
        );
        assert_eq!(
            pair_poles(&[c(-2.0, 0.0), c(-1.0, -2.0)]),
            Err(PlaceError::NotConjugateClosed {
                index: 1,
                pole: c(-1.0, -2.0)
            })
        );
    }

    #[test]
    fn multiplicity_counts_exact_repeats() {
        assert_eq!(
            max_multiplicity(&[c(-1.0, 0.0), c(-2.0, 0.0), c(-1.0, 0.0)]),
            Some((c(-1.0, 0.0), 2))
        );
    }

    #[test]
    fn matching_and_relative_error() {
        let req = [c(-1.0, 0.0), c(-2.0, 1.0), c(-2.0, -1.0)];
        let ach = [c(-2.0, -1.0 + 1e-9), c(-1.0 - 1e-9, 0.0), c(-2.0, 1.0)];
        let m = match_poles(&req, &ach);
        assert_eq!(m, vec![ach[1], ach[2], ach[0]]);
        let e = max_relative_error(&req, &m);
        assert!((e - 1e-9).abs() < 1e-12, "{e}");
        // Zero pole: relative to the spectral scale.
        let e0 = max_relative_error(&[c(0.0, 0.0), c(-10.0, 0.0)], &[c(1e-12, 0.0), c(-10.0, 0.0)]);
        assert!((e0 - 1e-12 / 1e-7).abs() < 1e-9, "{e0}");
    }

    #[test]
    fn null_basis_is_admissible() {
        // Random-ish 3x3 with a 1-column B: U1 is 3x2.
        let a = faer::mat![[1.0, 2.0, 0.5], [-1.0, 0.3, 2.0], [0.2, -0.7, -1.5]];
        let b = faer::mat![[1.0], [0.5], [-0.25]];
        let svd = b.svd().unwrap();
        let u1 = svd.U().get(.., 1..3);
        for lambda in [c(-2.0, 0.0), c(-1.0, 3.0)] {
            let s = null_basis(a.as_ref(), u1, lambda, 1);
            // U1^T (A - lambda I) s = 0
            let am = Mat::from_fn(3, 3, |i, j| {
                c(a[(i, j)], 0.0) - if i == j { lambda } else { c(0.0, 0.0) }
            });
            let u1c = Mat::from_fn(3, 2, |i, j| c(u1[(i, j)], 0.0));
            let r = u1c.transpose() * &am * &s;
            assert!(r.norm_l2() < 1e-13, "{}", r.norm_l2());
            assert!((s.norm_l2() - 1.0).abs() < 1e-14);
        }
    }
}
