//! Exact frequency response functions (FRF) of the modal plant and of the
//! closed loop, at any frequencies (Hz).
//!
//! # Open loop: the modal pole-residue sum
//!
//! For sensor i and input j (actuator or disturbance),
//!
//! H_ij(jw) = D_ij + sum_r phi_s[i, r] b[r, j] q_i(w) / (omega_r^2 - w^2 + 2 i zeta_r omega_r w)
//!
//! with q = 1 for a displacement sensor, jw for velocity and (jw)^2 for
//! acceleration. The acceleration form needs no separate D: since
//! s^2 / (s^2 + 2 zeta omega s + omega^2) = 1 - (omega^2 + 2 zeta omega s) / (...),
//! it equals C (jwI - A)^-1 B + D of [`ModalPlant::matrices`] exactly.
//! Cost O(m n_out n_in) per frequency, no factorisation.
//!
//! # Closed loop
//!
//! Two routes, chosen by accuracy (figures: tests/frf.rs and
//! docs/benchmarks-frf.md, on the thesis 5.2.2.1 loop with an observer on all
//! 6 modes at 5x, 24 states, matrix entries from 1e-2 to 8e12):
//!
//! **[`LoopFrf`], the structured route (recommended for loops built by
//! `closed_loop`)**: the loop's transfer functions from the plant's and the
//! observer's modal 2x2 resolvents (closed form), closed by the Woodbury
//! identity with solves of size n_sensors + n_actuators only. Relative error
//! about 6e-9 against a 50-digit reference of the assembled matrix (the
//! rounding of the assembled entries themselves is of that order), and the
//! fastest: about 50 us for 1000 frequencies. It also gives the responses
//! from the control input (u = -K x_hat + v) and to the actuator forces.
//!
//! **[`StateSpaceFrf`], the general route**: any real (A, B, C, D), after an
//! exact power-of-two balancing of A ([`balance`]). Kernels:
//!
//! - [`ResolventMethod::Eigen`]: A = V diag(lambda) V^-1, H = D + sum_k
//!   (C v_k)(w_k^T B) / (jw - lambda_k), summed per conjugate pair as one
//!   real-coefficient second-order term, vectorised over frequencies.
//!   Accurate to about eps * kappa * |A| / |jw - lambda| with kappa the
//!   eigenvalue condition numbers: 1e-13 on true-state loops, but 2e-3 on
//!   the observer loop above (kappa = 7.6e7).
//! - [`ResolventMethod::Hessenberg`]: orthogonal reduction H = Q^T A Q once,
//!   one O(n^2) Hessenberg LU per frequency (Laub 1981, SLICOT TB05AD).
//!   Normwise backward stable, but the orthogonal mixing of entries of very
//!   different size costs 5e-4 relative on the observer loop (LAPACK's
//!   `gehrd` does no better: 3.5e-5).
//! - [`ResolventMethod::DenseLu`]: Gaussian elimination with partial
//!   pivoting of (jwI - A) per frequency, O(n^3): 2e-8 on the observer loop,
//!   as accurate as python-control's per-frequency solve, and as slow.
//! - [`ResolventMethod::Auto`] (default): at the first evaluation, compares
//!   the Eigen kernel (if max kappa <= [`AUTO_MAX_CONDITION`]) and then the
//!   Hessenberg kernel with DenseLu at check frequencies (both ends and the
//!   middle of the request, and every pole's damped frequency in its range),
//!   and keeps the first within [`AUTO_CHECK_TOL`]; else DenseLu. Which one
//!   ran is reported by [`StateSpaceFrf::method`].
//!
//! # Stability guard
//!
//! A frequency response is the steady-state response only for a stable
//! system: [`StateSpaceFrf::new`] (hence [`closed_loop_frf`]) refuses a
//! system with an eigenvalue of real part >= 0, [`LoopFrf::new`] a
//! [`ClosedLoop`] that is not stable, both with [`FrfError::Unstable`], and
//! [`plant_frf`] refuses negative damping. So no dB figure of an unstable
//! loop leaves this module.

use crate::analysis::closed_loop::ClosedLoop;
use crate::linalg::eig::balance;
use crate::plant::{ModalPlant, Quantity};
use faer::linalg::solvers::DenseSolveCore;
use faer::{c64, Mat, MatRef};
use std::f64::consts::PI;

/// Largest eigenvalue condition number |v_k| |w_k| (w_k^T v_k = 1) for which
/// [`ResolventMethod::Auto`] considers the eigen kernel.
pub const AUTO_MAX_CONDITION: f64 = 1e6;

/// Relative agreement with the dense LU kernel that a faster kernel needs at
/// the check frequencies of [`ResolventMethod::Auto`].
pub const AUTO_CHECK_TOL: f64 = 1e-6;

/// What is wrong with an FRF request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FrfError {
    /// A matrix of the wrong size.
    #[error("{arg} is {rows}x{cols}, expected {expected}")]
    Shape {
        /// "A", "B", "C" or "D".
        arg: &'static str,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
        /// The expected size.
        expected: String,
    },
    /// NaN or inf in a matrix.
    #[error("{0} has non-finite entries")]
    NonFinite(&'static str),
    /// A frequency that is NaN or infinite.
    #[error("frequency {index} is not finite ({value})")]
    BadFrequency {
        /// Position in the request.
        index: usize,
        /// The value (Hz).
        value: f64,
    },
    /// The system is not asymptotically stable: its frequency response is
    /// not a steady-state response, and no figure is produced.
    #[error("the system is unstable (largest eigenvalue real part {max_real_part:.6e} 1/s): no frequency response")]
    Unstable {
        /// Largest real part of the eigenvalues (1/s), >= 0; for a plant,
        /// the most negative -zeta_r omega_r.
        max_real_part: f64,
    },
    /// The eigenvalue solver failed.
    #[error("the eigendecomposition failed")]
    NoConvergence,
}

/// A sampled frequency response: one complex (n_outputs, n_inputs) matrix per
/// frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct Frf {
    frequencies_hz: Vec<f64>,
    n_outputs: usize,
    n_inputs: usize,
    /// Row-major per frequency: index (k * n_outputs + i) * n_inputs + j.
    data: Vec<c64>,
}

impl Frf {
    /// The frequencies (Hz).
    pub fn frequencies_hz(&self) -> &[f64] {
        &self.frequencies_hz
    }

    /// Number of outputs (rows of each response matrix).
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// Number of inputs (columns of each response matrix).
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// The (n_outputs, n_inputs) response at frequency index `k`, in output
    /// units per input unit (e.g. m/N).
    pub fn at(&self, k: usize) -> MatRef<'_, c64> {
        let size = self.n_outputs * self.n_inputs;
        MatRef::from_row_major_slice(&self.data[k * size..(k + 1) * size], self.n_outputs, self.n_inputs)
    }

    /// The complex response of `output` to `input` at every frequency.
    pub fn response(&self, output: usize, input: usize) -> Vec<c64> {
        assert!(output < self.n_outputs && input < self.n_inputs, "channel out of range");
        let size = self.n_outputs * self.n_inputs;
        let off = output * self.n_inputs + input;
        self.data.iter().skip(off).step_by(size).copied().collect()
    }

    /// 20 log10 |H| (dB re 1 output unit per input unit) of one channel.
    pub fn magnitude_db(&self, output: usize, input: usize) -> Vec<f64> {
        self.response(output, input).into_iter().map(magnitude_db).collect()
    }

    /// Phase (degrees) of one channel, in (-180, 180], or unwrapped along the
    /// frequencies (jumps over 180 degrees removed) when `unwrap` is set.
    pub fn phase_deg(&self, output: usize, input: usize, unwrap: bool) -> Vec<f64> {
        let mut p: Vec<f64> = self
            .response(output, input)
            .into_iter()
            .map(|h| h.im.atan2(h.re).to_degrees())
            .collect();
        if unwrap {
            unwrap_deg(&mut p);
        }
        p
    }
}

/// 20 log10 |h| (dB).
pub fn magnitude_db(h: c64) -> f64 {
    20.0 * h.norm().log10()
}

/// Removes jumps of more than 180 degrees between successive entries by
/// adding multiples of 360 degrees.
pub fn unwrap_deg(phase: &mut [f64]) {
    let mut offset = 0.0;
    for k in 1..phase.len() {
        let prev = phase[k - 1];
        let mut cur = phase[k] + offset;
        while cur - prev > 180.0 {
            cur -= 360.0;
            offset -= 360.0;
        }
        while cur - prev < -180.0 {
            cur += 360.0;
            offset += 360.0;
        }
        phase[k] = cur;
    }
}

fn check_frequencies(freqs_hz: &[f64]) -> Result<(), FrfError> {
    match freqs_hz.iter().position(|f| !f.is_finite()) {
        Some(index) => Err(FrfError::BadFrequency {
            index,
            value: freqs_hz[index],
        }),
        None => Ok(()),
    }
}

/// Which plant input an open-loop FRF starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantInput {
    /// The actuators u (B = [0; Phi_a^T], D).
    Control,
    /// The disturbances w (B_w = [0; Phi_w^T], D_w).
    Disturbance,
}

/// Exact open-loop FRF (n_sensors, n_inputs) of `plant` from `input` to its
/// sensors at `freqs_hz` (Hz) by the modal sum (module docs). Sensor
/// quantities give m/N, m/s/N or m/s^2/N (per unit modal participation).
/// Undamped modes (zeta = 0) are allowed and give inf at their exact
/// resonance; negative damping is refused as unstable.
///
/// # Examples
///
/// From the disturbance to the sensor of the thesis beam (plant as in
/// [`ModalPlant::new`]): at 0 Hz the static compliance
/// sum_r phi_s,r phi_w,r / omega_r^2, and the largest peak at mode 1.
///
/// ```
/// # use modal_core::model::Dof;
/// # use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// # use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
/// # let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// # let plant = ModalPlant::new(&beam, &PlantSpec {
/// #     modes: None,
/// #     actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
/// #     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
/// #     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// # })?;
/// use modal_core::analysis::frf::{linspace, plant_frf, PlantInput};
///
/// let h0 = plant_frf(&plant, PlantInput::Disturbance, &[0.0])?.response(0, 0)[0];
/// let (phi_s, phi_w) = (beam.mode_shape(10, Dof::Y)?, beam.mode_shape(6, Dof::Y)?);
/// let stat: f64 = (0..6).map(|r| phi_s[r] * phi_w[r] / beam.omega()[r].powi(2)).sum();
/// assert!((h0.re / stat - 1.0).abs() < 1e-12 && h0.im.abs() < 1e-12 * stat.abs());
///
/// let f = linspace(5.0, 300.0, 2951); // 0.1 Hz apart
/// let db = plant_frf(&plant, PlantInput::Disturbance, &f)?.magnitude_db(0, 0);
/// let k = (0..f.len()).max_by(|&i, &j| db[i].total_cmp(&db[j])).unwrap();
/// assert!((f[k] - beam.frequencies_hz()[0]).abs() < 0.1, "peak at {} Hz", f[k]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plant_frf(plant: &ModalPlant, input: PlantInput, freqs_hz: &[f64]) -> Result<Frf, FrfError> {
    check_frequencies(freqs_hz)?;
    let (omega, zeta) = (plant.omega(), plant.damping());
    if let Some(r) = zeta.iter().position(|&z| z < 0.0) {
        return Err(FrfError::Unstable {
            max_real_part: -zeta[r] * omega[r],
        });
    }
    let b = match input {
        PlantInput::Control => plant.modal_input(),
        PlantInput::Disturbance => plant.modal_disturbance(),
    };
    let phi_s = plant.modal_output();
    let (ns, ni, m) = (phi_s.nrows(), b.ncols(), plant.n_modes());
    // Residue products phi_s[i, r] b[r, j], (i, j, r) contiguous in r.
    let res: Vec<f64> = (0..ns)
        .flat_map(|i| (0..ni).flat_map(move |j| (0..m).map(move |r| phi_s[(i, r)] * b[(r, j)])))
        .collect();
    let mut data = Vec::with_capacity(freqs_hz.len() * ns * ni);
    let mut g = vec![c64::new(0.0, 0.0); m];
    for &f in freqs_hz {
        let w = 2.0 * PI * f;
        for r in 0..m {
            g[r] = c64::new(omega[r] * omega[r] - w * w, 2.0 * zeta[r] * omega[r] * w).inv();
        }
        for i in 0..ns {
            let q = match plant.quantities()[i] {
                Quantity::Displacement => c64::new(1.0, 0.0),
                Quantity::Velocity => c64::new(0.0, w),
                Quantity::Acceleration => c64::new(-w * w, 0.0),
            };
            for j in 0..ni {
                let row = &res[(i * ni + j) * m..(i * ni + j + 1) * m];
                let h: c64 = row.iter().zip(&g).map(|(&p, &gr)| gr * p).sum();
                data.push(h * q);
            }
        }
    }
    Ok(Frf {
        frequencies_hz: freqs_hz.to_vec(),
        n_outputs: ns,
        n_inputs: ni,
        data,
    })
}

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

/// Pole-residue data of the eigen kernel: conjugate pairs folded into
/// second-order terms (b + a s) / (s^2 + p1 s + p0), real poles as
/// r / (s - lambda).
#[derive(Clone, Debug)]
struct EigenKernel {
    /// Per pair: (p0, p1) = (|lambda|^2, -2 Re lambda).
    pair_den: Vec<(f64, f64)>,
    /// Per pair and channel (pair-major): (a, b) = (2 Re R, -2 Re(R conj(lambda))).
    pair_num: Vec<(f64, f64)>,
    /// Real poles lambda.
    real_poles: Vec<f64>,
    /// Per real pole and channel: the real residue.
    real_res: Vec<f64>,
    /// Largest eigenvalue condition number.
    max_condition: f64,
}

/// The Hessenberg kernel: H = Q^T A_bal Q, Q^T B_bal, C_bal Q, row-major.
#[derive(Clone, Debug)]
struct HessenbergKernel {
    /// n x n upper Hessenberg matrix.
    h: Vec<f64>,
    /// (n, n_in) Q^T B.
    qb: Vec<f64>,
    /// (n_out, n) C Q.
    cq: Vec<f64>,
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

fn check_mat(arg: &'static str, m: MatRef<'_, f64>, rows: usize, cols: usize) -> Result<(), FrfError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(FrfError::Shape {
            arg,
            rows: m.nrows(),
            cols: m.ncols(),
            expected: format!("{rows}x{cols}"),
        });
    }
    if (0..cols).any(|j| (0..rows).any(|i| !m[(i, j)].is_finite())) {
        return Err(FrfError::NonFinite(arg));
    }
    Ok(())
}

fn row_major(m: MatRef<'_, f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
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
        check_mat("A", a, n, n)?;
        let n_in = b.ncols();
        check_mat("B", b, n, n_in)?;
        let n_out = c.nrows();
        check_mat("C", c, n_out, n)?;
        check_mat("D", d, n_out, n_in)?;
        let (ab, scale) = balance(a);
        let bb = Mat::from_fn(n, n_in, |i, j| b[(i, j)] / scale[i]);
        let cb = Mat::from_fn(n_out, n, |i, j| c[(i, j)] * scale[j]);
        let (eigen, eigenvalues) = match method {
            ResolventMethod::Auto | ResolventMethod::Eigen => eigen_kernel(ab.as_ref(), bb.as_ref(), cb.as_ref())?,
            _ => (None, ab.eigenvalues().map_err(|_| FrfError::NoConvergence)?),
        };
        let max_real_part = eigenvalues.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        if max_real_part >= 0.0 {
            return Err(FrfError::Unstable { max_real_part });
        }
        if method == ResolventMethod::Eigen && eigen.is_none() {
            // No conjugate structure to fold (defective or degenerate
            // spectrum): only the solve kernels are sound.
            return Err(FrfError::NoConvergence);
        }
        let hessenberg = matches!(method, ResolventMethod::Auto | ResolventMethod::Hessenberg)
            .then(|| hessenberg_kernel(ab.clone(), bb.clone(), cb.clone()));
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
        check_frequencies(freqs_hz)?;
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
            (ResolventMethod::Eigen, Some(e), _) => self.eval_eigen(e, freqs_hz),
            (ResolventMethod::Hessenberg, _, Some(h)) => self.eval_hessenberg(h, freqs_hz),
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

    fn eval_dense(&self, freqs_hz: &[f64]) -> Vec<c64> {
        let (n, ni, no) = (self.n, self.n_in, self.n_out);
        let mut m = vec![c64::new(0.0, 0.0); n * n];
        let mut x = vec![c64::new(0.0, 0.0); n * ni];
        let mut data = Vec::with_capacity(freqs_hz.len() * no * ni);
        for &f in freqs_hz {
            let w = 2.0 * PI * f;
            for i in 0..n {
                for j in 0..n {
                    m[i * n + j] = c64::new(-self.a[i * n + j], if i == j { w } else { 0.0 });
                }
            }
            for (xv, &bv) in x.iter_mut().zip(&self.b) {
                *xv = c64::new(bv, 0.0);
            }
            lu_solve(&mut m, &mut x, n, ni);
            for i in 0..no {
                for j in 0..ni {
                    let s: c64 = (0..n).map(|l| x[l * ni + j] * self.c[i * n + l]).sum();
                    data.push(s + self.d[i * ni + j]);
                }
            }
        }
        data
    }

    fn eval_eigen(&self, e: &EigenKernel, freqs_hz: &[f64]) -> Vec<c64> {
        let nf = freqs_hz.len();
        let size = self.n_out * self.n_in;
        let w: Vec<f64> = freqs_hz.iter().map(|f| 2.0 * PI * f).collect();
        let w2: Vec<f64> = w.iter().map(|x| x * x).collect();
        // Channel-major accumulators, contiguous in frequency (vectorises).
        let mut re = vec![0.0; size * nf];
        let mut im = vec![0.0; size * nf];
        let mut t_re = vec![0.0; nf];
        let mut t_im = vec![0.0; nf];
        for (p, &(p0, p1)) in e.pair_den.iter().enumerate() {
            // 1 / (p0 - w^2 + i p1 w)
            for k in 0..nf {
                let (x, y) = (p0 - w2[k], p1 * w[k]);
                let inv = 1.0 / (x * x + y * y);
                t_re[k] = x * inv;
                t_im[k] = -y * inv;
            }
            for ch in 0..size {
                let (a, b) = e.pair_num[p * size + ch];
                let (r, i) = (&mut re[ch * nf..(ch + 1) * nf], &mut im[ch * nf..(ch + 1) * nf]);
                // (b + i a w) (t_re + i t_im)
                for k in 0..nf {
                    let nim = a * w[k];
                    r[k] += b * t_re[k] - nim * t_im[k];
                    i[k] += b * t_im[k] + nim * t_re[k];
                }
            }
        }
        for (p, &lambda) in e.real_poles.iter().enumerate() {
            // 1 / (i w - lambda)
            for k in 0..nf {
                let inv = 1.0 / (lambda * lambda + w2[k]);
                t_re[k] = -lambda * inv;
                t_im[k] = -w[k] * inv;
            }
            for ch in 0..size {
                let res = e.real_res[p * size + ch];
                let (r, i) = (&mut re[ch * nf..(ch + 1) * nf], &mut im[ch * nf..(ch + 1) * nf]);
                for k in 0..nf {
                    r[k] += res * t_re[k];
                    i[k] += res * t_im[k];
                }
            }
        }
        let mut data = Vec::with_capacity(nf * size);
        for k in 0..nf {
            for ch in 0..size {
                data.push(c64::new(re[ch * nf + k] + self.d[ch], im[ch * nf + k]));
            }
        }
        data
    }

    fn eval_hessenberg(&self, hk: &HessenbergKernel, freqs_hz: &[f64]) -> Vec<c64> {
        let (n, ni, no) = (self.n, self.n_in, self.n_out);
        let mut m = vec![c64::new(0.0, 0.0); n * n];
        let mut x = vec![c64::new(0.0, 0.0); n * ni];
        let mut data = Vec::with_capacity(freqs_hz.len() * no * ni);
        for &f in freqs_hz {
            let w = 2.0 * PI * f;
            // M = jw I - H (upper Hessenberg, row-major), X = Q^T B.
            for i in 0..n {
                for j in i.saturating_sub(1)..n {
                    m[i * n + j] = c64::new(-hk.h[i * n + j], if i == j { w } else { 0.0 });
                }
            }
            for (xv, &bv) in x.iter_mut().zip(&hk.qb) {
                *xv = c64::new(bv, 0.0);
            }
            hessenberg_solve(&mut m, &mut x, n, ni);
            for i in 0..no {
                for j in 0..ni {
                    let s: c64 = (0..n).map(|l| x[l * ni + j] * hk.cq[i * n + l]).sum();
                    data.push(s + self.d[i * ni + j]);
                }
            }
        }
        data
    }
}

/// Solves M X = X0 in place for upper Hessenberg row-major M (n x n) and X
/// (n x ni, row-major) by Gaussian elimination with partial pivoting between
/// adjacent rows.
fn hessenberg_solve(m: &mut [c64], x: &mut [c64], n: usize, ni: usize) {
    for k in 0..n.saturating_sub(1) {
        if m[(k + 1) * n + k].norm_sqr() > m[k * n + k].norm_sqr() {
            for j in k..n {
                m.swap(k * n + j, (k + 1) * n + j);
            }
            for j in 0..ni {
                x.swap(k * ni + j, (k + 1) * ni + j);
            }
        }
        let l = m[(k + 1) * n + k] / m[k * n + k];
        for j in k + 1..n {
            let v = m[k * n + j];
            m[(k + 1) * n + j] -= l * v;
        }
        for j in 0..ni {
            let v = x[k * ni + j];
            x[(k + 1) * ni + j] -= l * v;
        }
    }
    for k in (0..n).rev() {
        let inv = m[k * n + k].inv();
        for j in 0..ni {
            let mut s = x[k * ni + j];
            for l in k + 1..n {
                s -= m[k * n + l] * x[l * ni + j];
            }
            x[k * ni + j] = s * inv;
        }
    }
}

/// Eigendecomposition of the balanced system folded into pole-residue form;
/// the kernel is `None` when the spectrum lacks the conjugate structure of
/// a real matrix.
fn eigen_kernel(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Result<(Option<EigenKernel>, Vec<c64>), FrfError> {
    let n = a.nrows();
    let evd = a.eigen().map_err(|_| FrfError::NoConvergence)?;
    let lambda: Vec<c64> = (0..n).map(|k| evd.S()[k]).collect();
    let v = evd.U();
    let lu = v.partial_piv_lu();
    let w = lu.inverse();
    if (0..n).any(|j| (0..n).any(|i| !w[(i, j)].is_finite())) {
        return Ok((None, lambda));
    }
    let (no, ni) = (c.nrows(), b.ncols());
    let size = no * ni;
    let cv = Mat::from_fn(no, n, |i, k| (0..n).map(|l| v[(l, k)] * c[(i, l)]).sum::<c64>());
    let wb = Mat::from_fn(n, ni, |k, j| (0..n).map(|l| w[(k, l)] * b[(l, j)]).sum::<c64>());
    let mut max_condition: f64 = 0.0;
    let mut kernel = EigenKernel {
        pair_den: Vec::new(),
        pair_num: Vec::new(),
        real_poles: Vec::new(),
        real_res: Vec::new(),
        max_condition: 0.0,
    };
    let (mut n_up, mut n_down) = (0usize, 0usize);
    for k in 0..n {
        let vk: f64 = (0..n).map(|l| v[(l, k)].norm_sqr()).sum::<f64>().sqrt();
        let wk: f64 = (0..n).map(|l| w[(k, l)].norm_sqr()).sum::<f64>().sqrt();
        max_condition = max_condition.max(vk * wk);
        let z = lambda[k];
        if z.im < 0.0 {
            n_down += 1;
            continue;
        }
        let residue = |i: usize, j: usize| cv[(i, k)] * wb[(k, j)];
        if z.im > 0.0 {
            n_up += 1;
            kernel.pair_den.push((z.norm_sqr(), -2.0 * z.re));
            for i in 0..no {
                for j in 0..ni {
                    let r = residue(i, j);
                    kernel.pair_num.push((2.0 * r.re, -2.0 * (r * z.conj()).re));
                }
            }
        } else {
            kernel.real_poles.push(z.re);
            kernel.real_res.extend(
                (0..no)
                    .flat_map(|i| (0..ni).map(move |j| (i, j)))
                    .map(|(i, j)| residue(i, j).re),
            );
        }
    }
    debug_assert_eq!(kernel.pair_num.len(), kernel.pair_den.len() * size);
    kernel.max_condition = max_condition;
    let ok = n_up == n_down && max_condition.is_finite();
    Ok((ok.then_some(kernel), lambda))
}

/// Householder reduction of the balanced system to Hessenberg form.
fn hessenberg_kernel(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>) -> HessenbergKernel {
    let n = a.nrows();
    let (mut h, mut qb, mut cq) = (a, b, c);
    let mut v = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        let alpha_norm = (k + 1..n).map(|i| h[(i, k)] * h[(i, k)]).sum::<f64>().sqrt();
        if alpha_norm == 0.0 {
            continue;
        }
        let x0 = h[(k + 1, k)];
        let alpha = if x0 >= 0.0 { -alpha_norm } else { alpha_norm };
        for i in k + 1..n {
            v[i] = h[(i, k)];
        }
        v[k + 1] -= alpha;
        let vnorm2: f64 = (k + 1..n).map(|i| v[i] * v[i]).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        let beta = 2.0 / vnorm2;
        // H <- P H, Q^T B <- P Q^T B (rows k+1..)
        for j in 0..n {
            let s: f64 = beta * (k + 1..n).map(|i| v[i] * h[(i, j)]).sum::<f64>();
            for i in k + 1..n {
                h[(i, j)] -= s * v[i];
            }
        }
        for j in 0..qb.ncols() {
            let s: f64 = beta * (k + 1..n).map(|i| v[i] * qb[(i, j)]).sum::<f64>();
            for i in k + 1..n {
                qb[(i, j)] -= s * v[i];
            }
        }
        // H <- H P, C Q <- C Q P (columns k+1..)
        for i in 0..n {
            let s: f64 = beta * (k + 1..n).map(|j| h[(i, j)] * v[j]).sum::<f64>();
            for j in k + 1..n {
                h[(i, j)] -= s * v[j];
            }
        }
        for i in 0..cq.nrows() {
            let s: f64 = beta * (k + 1..n).map(|j| cq[(i, j)] * v[j]).sum::<f64>();
            for j in k + 1..n {
                cq[(i, j)] -= s * v[j];
            }
        }
        h[(k + 1, k)] = alpha;
        for i in k + 2..n {
            h[(i, k)] = 0.0;
        }
    }
    HessenbergKernel {
        h: row_major(h.as_ref()),
        qb: row_major(qb.as_ref()),
        cq: row_major(cq.as_ref()),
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

/// `n` frequencies (Hz) spaced linearly from `f0` to `f1` inclusive.
pub fn linspace(f0: f64, f1: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![f0],
        _ => (0..n).map(|k| f0 + (f1 - f0) * k as f64 / (n - 1) as f64).collect(),
    }
}

/// `n` frequencies (Hz) spaced logarithmically from `f0` to `f1` inclusive
/// (both > 0).
pub fn logspace(f0: f64, f1: f64, n: usize) -> Vec<f64> {
    linspace(f0.ln(), f1.ln(), n).into_iter().map(f64::exp).collect()
}

/// Solves M X = X0 in place for a square row-major M (n x n) and X (n x ni,
/// row-major) by Gaussian elimination with partial pivoting. A zero pivot
/// (singular M) gives non-finite entries.
pub(crate) fn lu_solve(m: &mut [c64], x: &mut [c64], n: usize, ni: usize) {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].norm_sqr().total_cmp(&m[j * n + k].norm_sqr()))
            .unwrap_or(k);
        if p != k {
            for j in 0..n {
                m.swap(k * n + j, p * n + j);
            }
            for j in 0..ni {
                x.swap(k * ni + j, p * ni + j);
            }
        }
        let inv = m[k * n + k].inv();
        for i in k + 1..n {
            let l = m[i * n + k] * inv;
            if l == c64::new(0.0, 0.0) {
                continue;
            }
            for j in k + 1..n {
                let v = m[k * n + j];
                m[i * n + j] -= l * v;
            }
            for j in 0..ni {
                let v = x[k * ni + j];
                x[i * ni + j] -= l * v;
            }
        }
    }
    for k in (0..n).rev() {
        let inv = m[k * n + k].inv();
        for j in 0..ni {
            let mut s = x[k * ni + j];
            for l in k + 1..n {
                s -= m[k * n + l] * x[l * ni + j];
            }
            x[k * ni + j] = s * inv;
        }
    }
}

/// Row-major dense complex helpers for the small per-frequency systems.
fn cmul(a: &[c64], b: &[c64], n: usize, k: usize, m: usize, out: &mut [c64]) {
    for i in 0..n {
        for j in 0..m {
            out[i * m + j] = (0..k).map(|l| a[i * k + l] * b[l * m + j]).sum();
        }
    }
}

/// The closed-loop responses of [`LoopFrf::eval`], all at the same
/// frequencies. The external control input v adds to the actuator command:
/// u = -K x_hat + v (or -K x_o + v without an observer).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopResponse {
    /// Sensors from the disturbances, (n_sensors, n_disturbances).
    pub y_w: Frf,
    /// Sensors from the control input v, (n_sensors, n_actuators).
    pub y_v: Frf,
    /// Actuator commands (forces) from the disturbances, (n_actuators, n_disturbances).
    pub u_w: Frf,
    /// Actuator commands from v, (n_actuators, n_actuators).
    pub u_v: Frf,
}

/// Exact closed-loop FRF of the loop [`closed_loop`](crate::analysis::closed_loop::closed_loop)
/// assembles from the same arguments, evaluated through the transfer
/// functions of its modal parts instead of the resolvent of the 2N + 2 m_o
/// closed-loop matrix.
///
/// Per frequency s = jw, with R(s) = (sI - A)^-1 of the plant and R_o(s) of
/// the observer's modes (2x2 blocks, closed form):
/// - plant: y = G_yu u + G_yw w, G_yu = C R B + D, G_yw = C R B_w + D_w;
/// - observer and gain: (I + P C_o + Q K) x_hat = P y + Q v with
///   P = R_o L, Q = R_o (B_o - L D_o); by the Woodbury identity
///   x_hat = U (I + V U)^-1 [y; v], U = [P, Q], V = [C_o; K], so
///   u = F_y y + F_v v with an (n_s + n_a)-square solve;
/// - loop: y = (I - G_yu F_y)^-1 (G_yw w + G_yu F_v v), u = F_y y + F_v v.
///
/// Without an observer: u = (I + K S R B)^-1 (v - K S R B_w w). Every solve
/// is n_s or n_a + n_s square, so the cost is O(N (n_s + n_a)^2) per
/// frequency and the accuracy that of the modal sums: no eigenvectors of the
/// non-normal closed-loop matrix, no orthogonal reduction mixing its
/// entries of 1 to 1e13.
#[derive(Clone, Debug)]
pub struct LoopFrf {
    ns: usize,
    na: usize,
    nw: usize,
    /// Plant per mode (omega^2, 2 zeta omega).
    plant_modes: Vec<(f64, f64)>,
    /// Every scalar transfer function needed, in the order G_yu (ns x na),
    /// G_yw (ns x nw), then I + V U (r x r) with an observer, or I + K S R B
    /// (na x na) and K S R B_w (na x nw) without.
    table: Vec<ModalSum>,
    observer: bool,
    max_real_part: f64,
}

/// constant + sum_r g_r(s) (alpha_r + s beta_r) over the plant modes, with
/// g_r = 1 / (omega_r^2 + 2 zeta_r omega_r s + s^2).
#[derive(Clone, Debug)]
struct ModalSum {
    constant: f64,
    alpha: Vec<f64>,
    beta: Vec<f64>,
}

impl ModalSum {
    fn zero(n: usize, constant: f64) -> Self {
        Self {
            constant,
            alpha: vec![0.0; n],
            beta: vec![0.0; n],
        }
    }
}

fn eye(n: usize, i: usize, j: usize) -> f64 {
    if i == j && i < n {
        1.0
    } else {
        0.0
    }
}

impl LoopFrf {
    /// Prepares the loop of `plant` with the gain `k` (n_actuators, 2 m_o) on
    /// the modes `modes` and the optional observer gain `l` (2 m_o,
    /// n_sensors): the loop `cl`, which must be what
    /// `closed_loop(plant, modes, k, l)` returned (its gain blocks are
    /// checked against `k` and `l`). Refuses an unstable `cl`
    /// ([`FrfError::Unstable`]).
    pub fn new(
        plant: &ModalPlant,
        modes: &[u32],
        k: &Mat<f64>,
        l: Option<&Mat<f64>>,
        cl: &ClosedLoop,
    ) -> Result<Self, FrfError> {
        if !cl.is_stable(0.0) {
            return Err(FrfError::Unstable {
                max_real_part: cl.max_real_part,
            });
        }
        let n = plant.n_modes();
        let ss = plant.matrices();
        let (ns, na, nw) = (ss.c.nrows(), ss.b.ncols(), ss.b_w.ncols());
        let (obs, _) = plant.split(modes).map_err(|_| FrfError::Shape {
            arg: "modes",
            rows: modes.len(),
            cols: 1,
            expected: "mode numbers of the plant".into(),
        })?;
        let mo = obs.n_modes();
        check_mat("K", k.as_ref(), na, 2 * mo)?;
        // The loop must be this one: u = c_u z carries -K on the controller states.
        let off = cl.a.nrows() - if l.is_some() { 2 * mo } else { 2 * n };
        let pos: Vec<usize> = modes
            .iter()
            .map(|m| plant.mode_numbers().iter().position(|x| x == m).unwrap_or(0))
            .collect();
        let k_col = |q: usize| {
            if l.is_some() {
                off + q
            } else {
                pos[q % mo] + (q / mo) * n
            }
        };
        let same = cl.c_u.nrows() == na
            && cl.b_w.ncols() == nw
            && cl.c_y.nrows() == ns
            && (0..na).all(|i| (0..2 * mo).all(|q| cl.c_u[(i, k_col(q))] == -k[(i, q)]));
        if !same {
            return Err(FrfError::Shape {
                arg: "closed loop",
                rows: cl.a.nrows(),
                cols: cl.a.ncols(),
                expected: "the loop closed_loop(plant, modes, k, l) returns".into(),
            });
        }
        let plant_modes: Vec<(f64, f64)> = plant
            .omega()
            .iter()
            .zip(plant.damping())
            .map(|(&w, &z)| (w * w, 2.0 * z * w))
            .collect();
        // Plant: C R [0; b] = sum_r g_r (C[i, r] + s C[i, N + r]) b_r.
        let plant_sum = |bm: &Mat<f64>, d: &Mat<f64>, i: usize, j: usize| {
            let mut m = ModalSum::zero(n, d[(i, j)]);
            for r in 0..n {
                m.alpha[r] = ss.c[(i, r)] * bm[(n + r, j)];
                m.beta[r] = ss.c[(i, n + r)] * bm[(n + r, j)];
            }
            m
        };
        let mut table = Vec::new();
        for (bm, d, p) in [(&ss.b, &ss.d, na), (&ss.b_w, &ss.d_w, nw)] {
            for i in 0..ns {
                for j in 0..p {
                    table.push(plant_sum(bm, d, i, j));
                }
            }
        }
        match l {
            Some(l) => {
                check_mat("L", l.as_ref(), 2 * mo, ns)?;
                let o = obs.matrices();
                let e = &o.b - l * &o.d;
                let r = ns + na;
                // I + V U, V = [C_o; K], U = R_o [L, E]; with
                // R_q = g [[s + 2 zeta omega, 1], [-omega^2, s]] on mode q:
                // V_i R_q U_j = g (alpha + s beta).
                let v = |i: usize, c: usize| if i < ns { o.c[(i, c)] } else { k[(i - ns, c)] };
                let u = |c: usize, j: usize| if j < ns { l[(c, j)] } else { e[(c, j - ns)] };
                for i in 0..r {
                    for j in 0..r {
                        let mut m = ModalSum::zero(n, eye(r, i, j));
                        for (q, &p) in pos.iter().enumerate() {
                            let (w2, tzw) = plant_modes[p];
                            let (vi_e, vi_r) = (v(i, q), v(i, mo + q));
                            let (uj_e, uj_r) = (u(q, j), u(mo + q, j));
                            m.alpha[p] += vi_e * (tzw * uj_e + uj_r) - w2 * vi_r * uj_e;
                            m.beta[p] += vi_e * uj_e + vi_r * uj_r;
                        }
                        table.push(m);
                    }
                }
            }
            None => {
                // K S R [0; b] = sum_q g_p (K[i, q] + s K[i, m_o + q]) b_p.
                for (bm, p_cols, unit) in [(&ss.b, na, true), (&ss.b_w, nw, false)] {
                    for i in 0..na {
                        for j in 0..p_cols {
                            let mut m = ModalSum::zero(n, if unit { eye(na, i, j) } else { 0.0 });
                            for (q, &p) in pos.iter().enumerate() {
                                m.alpha[p] += k[(i, q)] * bm[(n + p, j)];
                                m.beta[p] += k[(i, mo + q)] * bm[(n + p, j)];
                            }
                            table.push(m);
                        }
                    }
                }
            }
        }
        Ok(Self {
            ns,
            na,
            nw,
            plant_modes,
            table,
            observer: l.is_some(),
            max_real_part: cl.max_real_part,
        })
    }

    /// Largest real part of the closed-loop eigenvalues (1/s), < 0.
    pub fn max_real_part(&self) -> f64 {
        self.max_real_part
    }

    /// Every modal sum of the table at every frequency: (re, im), each
    /// (table entry, frequency) row-major. Contiguous in frequency, so the
    /// loops vectorise.
    fn sums(&self, w: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let nf = w.len();
        let n = self.plant_modes.len();
        let mut g_re = vec![0.0; n * nf];
        let mut g_im = vec![0.0; n * nf];
        for (r, &(w2, tzw)) in self.plant_modes.iter().enumerate() {
            let (gr, gi) = (&mut g_re[r * nf..(r + 1) * nf], &mut g_im[r * nf..(r + 1) * nf]);
            for k in 0..nf {
                let (x, y) = (w2 - w[k] * w[k], tzw * w[k]);
                let inv = 1.0 / (x * x + y * y);
                gr[k] = x * inv;
                gi[k] = -y * inv;
            }
        }
        let nq = self.table.len();
        let mut re = vec![0.0; nq * nf];
        let mut im = vec![0.0; nq * nf];
        for (q, m) in self.table.iter().enumerate() {
            let (qr, qi) = (&mut re[q * nf..(q + 1) * nf], &mut im[q * nf..(q + 1) * nf]);
            qr.fill(m.constant);
            for r in 0..n {
                let (a, b) = (m.alpha[r], m.beta[r]);
                if a == 0.0 && b == 0.0 {
                    continue;
                }
                let (gr, gi) = (&g_re[r * nf..(r + 1) * nf], &g_im[r * nf..(r + 1) * nf]);
                // g (a + i w b)
                for k in 0..nf {
                    let wb = w[k] * b;
                    qr[k] += gr[k] * a - gi[k] * wb;
                    qi[k] += gi[k] * a + gr[k] * wb;
                }
            }
        }
        (re, im)
    }

    /// One sensor, one actuator: the small solves in closed form.
    /// Observer: with M = I + V U = [[m11, m12], [m21, m22]] and
    /// det = det M, F_y = -m21 / det and F_v = m11 / det. True state:
    /// u = (v - K S R B_w w) / (1 + K S R B).
    fn eval_siso(
        &self,
        at: &dyn Fn(usize, usize) -> c64,
        nf: usize,
        y_w: &mut Vec<c64>,
        y_v: &mut Vec<c64>,
        u_w: &mut Vec<c64>,
        u_v: &mut Vec<c64>,
    ) {
        let nw = self.nw;
        let o_fb = 1 + nw;
        for k in 0..nf {
            let gyu = at(0, k);
            if self.observer {
                let (m11, m12, m21, m22) = (at(o_fb, k), at(o_fb + 1, k), at(o_fb + 2, k), at(o_fb + 3, k));
                let inv_det = (m11 * m22 - m12 * m21).inv();
                let (fy, fv) = (-m21 * inv_det, m11 * inv_det);
                let inv_t = (c64::new(1.0, 0.0) - gyu * fy).inv();
                let yv = gyu * fv * inv_t;
                for j in 0..nw {
                    let yw = at(1 + j, k) * inv_t;
                    y_w.push(yw);
                    u_w.push(fy * yw);
                }
                y_v.push(yv);
                u_v.push(fy * yv + fv);
            } else {
                let inv_m = at(o_fb, k).inv();
                for j in 0..nw {
                    let uw = -at(o_fb + 1 + j, k) * inv_m;
                    y_w.push(gyu * uw + at(1 + j, k));
                    u_w.push(uw);
                }
                y_v.push(gyu * inv_m);
                u_v.push(inv_m);
            }
        }
    }

    /// The closed-loop responses at `freqs_hz` (Hz).
    pub fn eval(&self, freqs_hz: &[f64]) -> Result<LoopResponse, FrfError> {
        check_frequencies(freqs_hz)?;
        let (ns, na, nw) = (self.ns, self.na, self.nw);
        let nf = freqs_hz.len();
        let w: Vec<f64> = freqs_hz.iter().map(|f| 2.0 * PI * f).collect();
        let (re, im) = self.sums(&w);
        let at = |q: usize, k: usize| c64::new(re[q * nf + k], im[q * nf + k]);
        let z = c64::new(0.0, 0.0);
        let one = c64::new(1.0, 0.0);
        let (o_yu, o_yw, o_fb) = (0, ns * na, ns * na + ns * nw);
        let r = ns + na;
        let c = nw + na;
        let mut gyu = vec![z; ns * na];
        let mut m = vec![z; r * r];
        let mut zm = vec![z; r * r];
        let mut fy = vec![z; na * ns];
        let mut fv = vec![z; na * na];
        let mut t = vec![z; ns * ns];
        let mut rhs = vec![z; ns.max(na) * c];
        let mut uy = vec![z; ns.max(na) * c];
        let mut low = vec![z; na * r];
        let (mut y_w, mut y_v, mut u_w, mut u_v) = (
            Vec::with_capacity(nf * ns * nw),
            Vec::with_capacity(nf * ns * na),
            Vec::with_capacity(nf * na * nw),
            Vec::with_capacity(nf * na * na),
        );
        if ns == 1 && na == 1 {
            self.eval_siso(&at, nf, &mut y_w, &mut y_v, &mut u_w, &mut u_v);
        }
        for k in (0..nf).filter(|_| ns != 1 || na != 1) {
            for (q, g) in gyu.iter_mut().enumerate() {
                *g = at(o_yu + q, k);
            }
            if self.observer {
                // Z = (I + V U)^-1; F = [F_y, F_v - I] = -(VU)_low Z.
                for (q, mq) in m.iter_mut().enumerate() {
                    *mq = at(o_fb + q, k);
                }
                for (q, zq) in zm.iter_mut().enumerate() {
                    *zq = if q / r == q % r { one } else { z };
                }
                for (q, lq) in low.iter_mut().enumerate() {
                    *lq = m[(ns + q / r) * r + q % r] - eye(r, ns + q / r, q % r);
                }
                lu_solve(&mut m, &mut zm, r, r);
                for i in 0..na {
                    for j in 0..r {
                        let acc: c64 = -(0..r).map(|l| low[i * r + l] * zm[l * r + j]).sum::<c64>();
                        if j < ns {
                            fy[i * ns + j] = acc;
                        } else {
                            fv[i * na + j - ns] = acc + eye(na, i, j - ns);
                        }
                    }
                }
                // (I - G_yu F_y) [y_w, y_v] = [G_yw, G_yu F_v].
                for i in 0..ns {
                    for j in 0..ns {
                        t[i * ns + j] = eye(ns, i, j) - (0..na).map(|l| gyu[i * na + l] * fy[l * ns + j]).sum::<c64>();
                    }
                    for j in 0..nw {
                        rhs[i * c + j] = at(o_yw + i * nw + j, k);
                    }
                    for j in 0..na {
                        rhs[i * c + nw + j] = (0..na).map(|l| gyu[i * na + l] * fv[l * na + j]).sum();
                    }
                }
                lu_solve(&mut t, &mut rhs[..ns * c], ns, c);
                cmul(&fy, &rhs[..ns * c], na, ns, c, &mut uy);
                for i in 0..ns {
                    y_w.extend_from_slice(&rhs[i * c..i * c + nw]);
                }
                for i in 0..ns {
                    y_v.extend_from_slice(&rhs[i * c + nw..(i + 1) * c]);
                }
                for i in 0..na {
                    u_w.extend_from_slice(&uy[i * c..i * c + nw]);
                }
                for i in 0..na {
                    for j in 0..na {
                        u_v.push(uy[i * c + nw + j] + fv[i * na + j]);
                    }
                }
            } else {
                // (I + K S R B) [U_v, U_w] = [I, -K S R B_w].
                let mm = &mut m[..na * na];
                for (q, mq) in mm.iter_mut().enumerate() {
                    *mq = at(o_fb + q, k);
                }
                for i in 0..na {
                    for j in 0..na {
                        rhs[i * c + j] = if i == j { one } else { z };
                    }
                    for j in 0..nw {
                        rhs[i * c + na + j] = -at(o_fb + na * na + i * nw + j, k);
                    }
                }
                lu_solve(mm, &mut rhs[..na * c], na, c);
                // y = G_yu [U_v, U_w] + [0, G_yw].
                cmul(&gyu, &rhs[..na * c], ns, na, c, &mut uy[..ns * c]);
                for i in 0..ns {
                    y_v.extend_from_slice(&uy[i * c..i * c + na]);
                }
                for i in 0..ns {
                    for j in 0..nw {
                        y_w.push(uy[i * c + na + j] + at(o_yw + i * nw + j, k));
                    }
                }
                for i in 0..na {
                    u_w.extend_from_slice(&rhs[i * c + na..(i + 1) * c]);
                }
                for i in 0..na {
                    u_v.extend_from_slice(&rhs[i * c..i * c + na]);
                }
            }
        }
        let frf = |data, no, ni| Frf {
            frequencies_hz: freqs_hz.to_vec(),
            n_outputs: no,
            n_inputs: ni,
            data,
        };
        Ok(LoopResponse {
            y_w: frf(y_w, ns, nw),
            y_v: frf(y_v, ns, na),
            u_w: frf(u_w, na, nw),
            u_v: frf(u_v, na, na),
        })
    }
}
