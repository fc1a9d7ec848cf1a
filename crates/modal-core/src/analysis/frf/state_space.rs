//! The general route: any real (A, B, C, D) after exact balancing, with
//! the `Eigen`, `Hessenberg` and `DenseLu` kernels and the `Auto` choice
//! between them (module docs of [`super`]).

use super::eigen::EigenKernel;
use super::hessenberg::HessenbergKernel;
use super::{check_frequencies, row_major, Frf, FrfError};
use crate::analysis::closed_loop::ClosedLoop;
use crate::linalg::balance::Balancing;
use crate::linalg::check_matrix;
use crate::linalg::eigenbasis::{ConjugateEigenbasis, EigenbasisError};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{c64, Mat, MatRef, Par};
use std::f64::consts::PI;

/// Largest eigenvalue condition number |v_k| |w_k| (w_k^T v_k = 1) for which
/// [`ResolventMethod::Auto`] considers the eigen kernel.
pub(crate) const AUTO_MAX_CONDITION: f64 = 1e6;

/// Relative agreement with the dense LU kernel that a faster kernel needs at
/// the check frequencies of [`ResolventMethod::Auto`].
pub(crate) const AUTO_CHECK_TOL: f64 = 1e-6;

/// How [`StateSpaceFrf`] evaluates the resolvent (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ResolventMethod {
    /// The fastest kernel that passes the accuracy check against `DenseLu`.
    #[default]
    Auto,
    /// Pole-residue sum of the eigendecomposition.
    Eigen,
    /// Hessenberg reduction once, Hessenberg solve per frequency.
    Hessenberg,
    /// Dense LU of (jwI - A) per frequency.
    DenseLu,
}

/// A real state-space system (A, B, C, D) prepared for FRF evaluation at
/// many frequencies.
#[derive(Clone, Debug)]
pub struct StateSpaceFrf {
    n: usize,
    n_out: usize,
    n_in: usize,
    /// The balanced system, row-major: A (n, n), B (n, n_in), C (n_out, n).
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    /// (n_out, n_in) D, row-major.
    d: Vec<f64>,
    eigenvalues: Vec<c64>,
    max_real_part: f64,
    eigen: Option<EigenKernel>,
    hessenberg: Option<HessenbergKernel>,
    requested: ResolventMethod,
    method: ResolventMethod,
    check_error: Option<f64>,
}

impl StateSpaceFrf {
    /// Prepares A (n, n), B (n, n_in), C (n_out, n), D (n_out, n_in) for
    /// frequency evaluation with `method`. Refuses an unstable A
    /// ([`FrfError::Unstable`]: some eigenvalue has real part >= 0).
    pub fn new(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        c: MatRef<'_, f64>,
        d: MatRef<'_, f64>,
        method: ResolventMethod,
    ) -> Result<Self, FrfError> {
        let n = a.nrows();
        check_matrix(a, "A", n, n)?;
        let n_in = b.ncols();
        check_matrix(b, "B", n, n_in)?;
        let n_out = c.nrows();
        check_matrix(c, "C", n_out, n)?;
        check_matrix(d, "D", n_out, n_in)?;
        let (ab, bal) = Balancing::of_matrix(a);
        let (bb, cb) = (bal.input(b), bal.output(c));
        let (eigen, eigenvalues) = match method {
            ResolventMethod::Auto | ResolventMethod::Eigen => {
                match ConjugateEigenbasis::from_balanced(ab.clone(), bal) {
                    Ok(basis) => (Some(EigenKernel::new(&basis, b, c)), basis.eigenvalues().to_vec()),
                    Err(EigenbasisError::NoConvergence) => return Err(FrfError::NoConvergence),
                    // No usable basis (not conjugate, or an eigenvalue too
                    // ill-conditioned): only the solve kernels are sound.
                    Err(_) => (None, ab.eigenvalues().map_err(|_| FrfError::NoConvergence)?),
                }
            }
            _ => (None, ab.eigenvalues().map_err(|_| FrfError::NoConvergence)?),
        };
        let max_real_part = eigenvalues.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        if max_real_part >= 0.0 {
            return Err(FrfError::Unstable { max_real_part });
        }
        if method == ResolventMethod::Eigen && eigen.is_none() {
            return Err(FrfError::NoConvergence);
        }
        let hessenberg = matches!(method, ResolventMethod::Auto | ResolventMethod::Hessenberg)
            .then(|| HessenbergKernel::new(ab.clone(), bb.clone(), cb.clone()));
        Ok(Self {
            n,
            n_out,
            n_in,
            a: row_major(ab.as_ref()),
            b: row_major(bb.as_ref()),
            c: row_major(cb.as_ref()),
            d: row_major(d),
            eigenvalues,
            max_real_part,
            eigen,
            hessenberg,
            requested: method,
            method,
            check_error: None,
        })
    }

    /// The kernel that [`eval`](Self::eval) uses; an `Auto` request stays
    /// `Auto` until the first `eval` resolves it.
    pub fn method(&self) -> ResolventMethod {
        self.method
    }

    /// Every eigenvalue of A (1/s).
    pub fn eigenvalues(&self) -> &[c64] {
        &self.eigenvalues
    }

    /// Largest real part of the eigenvalues (1/s), < 0.
    pub fn max_real_part(&self) -> f64 {
        self.max_real_part
    }

    /// Largest eigenvalue condition number |v_k| |w_k| of the balanced A,
    /// when the eigendecomposition was computed.
    pub fn max_condition(&self) -> Option<f64> {
        self.eigen.as_ref().map(|e| e.max_condition)
    }

    /// For an `Auto` request, after the first `eval`: the relative
    /// discrepancy against `DenseLu` of the kernel chosen, at the check
    /// frequencies (0 when `DenseLu` itself was chosen).
    pub fn check_error(&self) -> Option<f64> {
        self.check_error
    }

    /// The (n_out, n_in) frequency response at `freqs_hz` (Hz). With `Auto`,
    /// the first call picks the kernel (module docs).
    pub fn eval(&mut self, freqs_hz: &[f64]) -> Result<Frf, FrfError> {
        check_frequencies(freqs_hz, self.n_out, self.n_in)?;
        if self.method == ResolventMethod::Auto {
            self.resolve_auto(freqs_hz);
        }
        Ok(Frf {
            frequencies_hz: freqs_hz.to_vec(),
            n_outputs: self.n_out,
            n_inputs: self.n_in,
            data: self.eval_with(self.method, freqs_hz),
        })
    }

    fn eval_with(&self, method: ResolventMethod, freqs_hz: &[f64]) -> Vec<c64> {
        match (method, &self.eigen, &self.hessenberg) {
            (ResolventMethod::Eigen, Some(e), _) => e.eval(&self.d, freqs_hz),
            (ResolventMethod::Hessenberg, _, Some(h)) => h.eval(&self.d, self.n_in, freqs_hz),
            _ => self.eval_dense(freqs_hz),
        }
    }

    /// Check frequencies: both ends and the middle of the request, and the
    /// damped frequency of each pole within its range. Picks the first of
    /// Eigen (when its condition number allows), Hessenberg that agrees with
    /// DenseLu to [`AUTO_CHECK_TOL`] there; else DenseLu.
    fn resolve_auto(&mut self, freqs_hz: &[f64]) {
        let mut check: Vec<f64> = Vec::new();
        if let (Some(&first), Some(&last)) = (freqs_hz.first(), freqs_hz.last()) {
            check.extend([first, freqs_hz[freqs_hz.len() / 2], last]);
            let (lo, hi) = (first.abs().min(last.abs()), first.abs().max(last.abs()));
            check.extend(
                self.eigenvalues
                    .iter()
                    .filter(|z| z.im > 0.0)
                    .map(|z| z.im / (2.0 * PI))
                    .filter(|f| *f >= lo && *f <= hi),
            );
        }
        let reference = self.eval_dense(&check);
        let size = self.n_out * self.n_in;
        let discrepancy = |data: &[c64]| {
            (0..check.len())
                .map(|k| {
                    let span = k * size..(k + 1) * size;
                    let num: f64 = data[span.clone()]
                        .iter()
                        .zip(&reference[span.clone()])
                        .map(|(x, y)| (x - y).norm_sqr())
                        .sum();
                    let den: f64 = reference[span].iter().map(|y| y.norm_sqr()).sum();
                    if den > 0.0 {
                        (num / den).sqrt()
                    } else {
                        num.sqrt()
                    }
                })
                .fold(0.0, f64::max)
        };
        self.method = ResolventMethod::DenseLu;
        self.check_error = Some(0.0);
        let eigen_ok = self
            .eigen
            .as_ref()
            .is_some_and(|e| e.max_condition <= AUTO_MAX_CONDITION);
        for (candidate, usable) in [
            (ResolventMethod::Eigen, eigen_ok),
            (ResolventMethod::Hessenberg, self.hessenberg.is_some()),
        ] {
            if usable {
                let err = discrepancy(&self.eval_with(candidate, &check));
                if err <= AUTO_CHECK_TOL {
                    self.method = candidate;
                    self.check_error = Some(err);
                    return;
                }
            }
        }
    }

    /// The method asked for at construction.
    pub fn requested_method(&self) -> ResolventMethod {
        self.requested
    }

    /// The dense kernel: faer's LU with partial pivoting of (jwI - A) per
    /// frequency, in place (matrix, permutation and scratch allocated once
    /// per call).
    fn eval_dense(&self, freqs_hz: &[f64]) -> Vec<c64> {
        let (n, ni, no) = (self.n, self.n_in, self.n_out);
        let mut m = Mat::<c64>::zeros(n, n);
        let mut x = Mat::<c64>::zeros(n, ni);
        let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
        let mut mem = MemBuffer::new(StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, c64>(n, n, Par::Seq, Default::default()),
            solve::solve_in_place_scratch::<usize, c64>(n, ni, Par::Seq),
        ]));
        let mut data = Vec::with_capacity(freqs_hz.len() * no * ni);
        for &f in freqs_hz {
            if crate::cancel::cancelled() {
                data.resize(freqs_hz.len() * no * ni, c64::new(f64::NAN, f64::NAN)); // cancelled: NaN from here
                break;
            }
            let w = 2.0 * PI * f;
            for j in 0..n {
                for i in 0..n {
                    m[(i, j)] = c64::new(-self.a[i * n + j], if i == j { w } else { 0.0 });
                }
            }
            for j in 0..ni {
                for i in 0..n {
                    x[(i, j)] = c64::new(self.b[i * ni + j], 0.0);
                }
            }
            factor::lu_in_place(
                m.as_mut(),
                &mut perm,
                &mut perm_inv,
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            );
            let p = faer::perm::PermRef::new_checked(&perm, &perm_inv, n);
            solve::solve_in_place(m.as_ref(), m.as_ref(), p, x.as_mut(), Par::Seq, MemStack::new(&mut mem));
            for i in 0..no {
                for j in 0..ni {
                    let s: c64 = (0..n).map(|l| x[(l, j)] * self.c[i * n + l]).sum();
                    data.push(s + self.d[i * ni + j]);
                }
            }
        }
        data
    }
}

/// Where a closed-loop FRF ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClosedLoopOutput {
    /// The sensors: y = c_y z + d_y w (n_sensors rows).
    Sensors,
    /// The actuator commands (forces): u = c_u z (n_actuators rows).
    Actuators,
}

/// Prepares the closed-loop response from the disturbances w (b_w) to
/// `output`; refuses an unstable loop ([`FrfError::Unstable`]).
pub fn closed_loop_resolvent(
    cl: &ClosedLoop,
    output: ClosedLoopOutput,
    method: ResolventMethod,
) -> Result<StateSpaceFrf, FrfError> {
    if !cl.is_stable(0.0) {
        return Err(FrfError::Unstable {
            max_real_part: cl.max_real_part,
        });
    }
    match output {
        ClosedLoopOutput::Sensors => {
            StateSpaceFrf::new(cl.a.as_ref(), cl.b_w.as_ref(), cl.c_y.as_ref(), cl.d_y.as_ref(), method)
        }
        ClosedLoopOutput::Actuators => {
            let d = Mat::zeros(cl.c_u.nrows(), cl.b_w.ncols());
            StateSpaceFrf::new(cl.a.as_ref(), cl.b_w.as_ref(), cl.c_u.as_ref(), d.as_ref(), method)
        }
    }
}

/// Exact closed-loop FRF from the disturbances to `output` at `freqs_hz`
/// (Hz): sensor units or N per disturbance N. Refuses an unstable loop.
pub fn closed_loop_frf(
    cl: &ClosedLoop,
    output: ClosedLoopOutput,
    freqs_hz: &[f64],
    method: ResolventMethod,
) -> Result<Frf, FrfError> {
    closed_loop_resolvent(cl, output, method)?.eval(freqs_hz)
}
