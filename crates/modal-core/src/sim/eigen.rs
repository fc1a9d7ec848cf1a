//! Exact stepping of a linear time-invariant loop in its eigenbasis, and
//! input signals sampled on a uniform grid by recurrence.
//!
//! A loop with a continuous observer (or state feedback on the true modal
//! states), no saturation and no noise is LTI: z' = A z + B w, y = C z + D w
//! (the matrices of [`crate::analysis::closed_loop::closed_loop`]). With
//! A = V diag(lambda) V^-1 each eigen-coordinate xi_i = (V^-1 z)_i evolves
//! alone, so one step of length h costs O(n (1 + n_w)) and one output
//! O(n n_y), against O(n^2) for a dense discretisation (`scipy.signal.lsim`)
//! and s derivative evaluations for an s-stage Runge-Kutta method.
//!
//! The disturbances are held as the quadratic through w(t_k), w(t_k + h/2)
//! and w(t_k + h) (exact for inputs quadratic over the step; the leading
//! interpolation error integrates to zero over the step, so the global error
//! is O(h^4), against O(h^2) for the first-order hold of lsim). Only one of
//! each complex-conjugate pair of eigenvalues is stepped; outputs take twice
//! its real part.

use super::closed_loop_sim::{Control, Integrator, Scenario, SimOptions};
use super::signals::{ChirpKind, Signal};
use super::SimError;
use crate::analysis::closed_loop::{closed_loop, ClosedLoopError};
use crate::linalg::eig::balance;
use crate::plant::ModalPlant;
use faer::linalg::solvers::DenseSolveCore;
use faer::{c64, Mat, MatRef};

/// Largest accepted condition number ||V||_F ||V^-1||_F of the (balanced)
/// eigenvector basis (at least eight of sixteen digits left).
pub const MAX_BASIS_CONDITION: f64 = 1e8;

/// phi_1, phi_2, phi_3 of z: phi_j(z) = sum_k z^k / (k + j)!, so that
/// int_0^h e^(lambda (h - s)) (s / h)^j ds = h j! phi_(j+1)(lambda h).
fn phi123(z: c64) -> [c64; 3] {
    if z.norm() < 1.0 {
        // Taylor series; 1/25! is below the rounding of the sum.
        let mut out = [c64::new(0.0, 0.0); 3];
        for (j, o) in out.iter_mut().enumerate() {
            let mut term = c64::new(1.0, 0.0);
            for f in 1..=(j + 1) {
                term /= f as f64;
            }
            let mut sum = term;
            for k in 1..25 {
                term = term * z / ((k + j + 1) as f64);
                sum += term;
            }
            *o = sum;
        }
        out
    } else {
        // phi_(j+1) = (phi_j - 1/j!) / z from phi_0 = e^z.
        let e = c64::new(z.re.exp() * z.im.cos(), z.re.exp() * z.im.sin());
        let p1 = (e - 1.0) / z;
        let p2 = (p1 - 1.0) / z;
        let p3 = (p2 - 0.5) / z;
        [p1, p2, p3]
    }
}

/// The loop z' = A z + B w, y = C z + D w stepped exactly in the
/// eigenbasis of A with a quadratic hold of w over each step of `dt`.
/// Coordinates are stored as separate real and imaginary arrays so the
/// inner loops vectorise; no allocation after construction.
#[derive(Clone, Debug)]
pub struct EigenStepper {
    n_w: usize,
    n_y: usize,
    /// e^(lambda_i dt) of the kept coordinates.
    e_re: Vec<f64>,
    e_im: Vec<f64>,
    /// (n_keep, n_w) weights of w(t_k), w(t_k + dt/2), w(t_k + dt), row-major.
    g_re: [Vec<f64>; 3],
    g_im: [Vec<f64>; 3],
    /// (n_y, n_keep) factor * C V, row-major (factor 2 for a pair).
    c_re: Vec<f64>,
    c_im: Vec<f64>,
    /// (n_y, n_w) D, row-major.
    d: Vec<f64>,
    /// (n_keep, n) rows of V^-1 (to set the state).
    vinv_re: Vec<f64>,
    vinv_im: Vec<f64>,
    /// The state xi of the kept coordinates.
    xi_re: Vec<f64>,
    xi_im: Vec<f64>,
}

impl EigenStepper {
    /// Diagonalises `a` (n x n) and discretises over `dt` (s). `b` is
    /// (n, n_w), `c` (n_y, n), `d` (n_y, n_w). Refuses an `a` whose
    /// eigenvector matrix does not invert to working accuracy (a defective
    /// or nearly defective loop): use a Runge-Kutta method there.
    pub fn new(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        c: MatRef<'_, f64>,
        d: MatRef<'_, f64>,
        dt: f64,
    ) -> Result<Self, SimError> {
        let n = a.nrows();
        let (n_w, n_y) = (b.ncols(), c.nrows());
        if a.ncols() != n || b.nrows() != n || c.ncols() != n || d.nrows() != n_y || d.ncols() != n_w {
            return Err(SimError::Shape {
                what: "LTI loop (A, B, C, D)",
                expected: format!("A {n}x{n}, B {n}x{n_w}, C {n_y}x{n}, D {n_y}x{n_w}"),
                got: format!(
                    "A {}x{}, B {}x{}, C {}x{}, D {}x{}",
                    a.nrows(),
                    a.ncols(),
                    b.nrows(),
                    b.ncols(),
                    c.nrows(),
                    c.ncols(),
                    d.nrows(),
                    d.ncols()
                ),
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::Invalid(format!("dt = {dt} must be finite and > 0")));
        }
        // Balance first (exact, powers of two): the modal A spans 1 to
        // omega^2 ~ 1e7, and unbalanced eigenvalues of the slow modes lose
        // digits that show as phase drift over long runs. A = D A_b D^-1,
        // V = D V_b.
        let (ab, dsc) = balance(a);
        let evd = ab
            .eigen()
            .map_err(|_| SimError::Invalid("eigenvalues of the loop did not converge".into()))?;
        let (u, s) = (evd.U(), evd.S());
        // Kept coordinates: real eigenvalues (factor 1) and the upper member
        // of each conjugate pair (factor 2); the full V pairs each kept
        // vector with its exact conjugate so that xi stays conjugate-symmetric.
        let mut keep: Vec<(c64, usize, bool)> = Vec::new();
        let (mut n_up, mut n_down) = (0, 0);
        for i in 0..n {
            let l = s[i];
            if l.im > 0.0 {
                keep.push((l, i, true));
                n_up += 1;
            } else if l.im < 0.0 {
                n_down += 1;
            } else {
                keep.push((l, i, false));
            }
        }
        if n_up != n_down {
            return Err(SimError::Invalid(
                "eigenvalues of the loop are not in conjugate pairs".into(),
            ));
        }
        let mut v = Mat::<c64>::zeros(n, n);
        let mut col = 0;
        for &(_, i, _) in &keep {
            for r in 0..n {
                v[(r, col)] = u[(r, i)];
            }
            col += 1;
        }
        for &(_, i, pair) in &keep {
            if pair {
                for r in 0..n {
                    v[(r, col)] = u[(r, i)].conj();
                }
                col += 1;
            }
        }
        let vinv = v.partial_piv_lu().inverse();
        // Condition of the (balanced) eigenvector basis: a step loses about log10(cond)
        // digits, and a (nearly) defective A has no usable basis.
        let cond = v.norm_l2() * vinv.norm_l2();
        if cond.is_nan() || cond >= MAX_BASIS_CONDITION {
            return Err(SimError::Invalid(format!(
                "the loop matrix is not diagonalisable to working accuracy (eigenvector condition {cond:.1e}); \
                 use a Runge-Kutta integrator"
            )));
        }
        let nk = keep.len();
        // With v, vinv of A_b: V^-1 B = vinv (D^-1 B), C V = (C D) v.
        let bc = Mat::<c64>::from_fn(n, n_w, |i, j| c64::new(b[(i, j)] / dsc[i], 0.0));
        let vib = &vinv * &bc;
        let cc = Mat::<c64>::from_fn(n_y, n, |i, j| c64::new(c[(i, j)] * dsc[j], 0.0));
        let cv = &cc * &v;
        let mut st = Self {
            n_w,
            n_y,
            e_re: vec![0.0; nk],
            e_im: vec![0.0; nk],
            g_re: [vec![0.0; nk * n_w], vec![0.0; nk * n_w], vec![0.0; nk * n_w]],
            g_im: [vec![0.0; nk * n_w], vec![0.0; nk * n_w], vec![0.0; nk * n_w]],
            c_re: vec![0.0; n_y * nk],
            c_im: vec![0.0; n_y * nk],
            d: (0..n_y).flat_map(|i| (0..n_w).map(move |j| d[(i, j)])).collect(),
            vinv_re: vec![0.0; nk * n],
            vinv_im: vec![0.0; nk * n],
            xi_re: vec![0.0; nk],
            xi_im: vec![0.0; nk],
        };
        for (q, &(l, _, pair)) in keep.iter().enumerate() {
            let z = l * dt;
            let e = c64::new(z.re.exp() * z.im.cos(), z.re.exp() * z.im.sin());
            st.e_re[q] = e.re;
            st.e_im[q] = e.im;
            let [p1, p2, p3] = phi123(z);
            // Quadratic through w0, wm, w1: c0 = w0, c1 = -3 w0 + 4 wm - w1,
            // c2 = 2 w0 - 4 wm + 2 w1, weighted by h phi1, h phi2, 2 h phi3.
            let weights = [
                (p1 - p2 * 3.0 + p3 * 4.0) * dt,
                (p2 * 4.0 - p3 * 8.0) * dt,
                (p3 * 4.0 - p2) * dt,
            ];
            for j in 0..n_w {
                let bj = vib[(q, j)];
                for (h, wgt) in weights.iter().enumerate() {
                    let g = *wgt * bj;
                    st.g_re[h][q * n_w + j] = g.re;
                    st.g_im[h][q * n_w + j] = g.im;
                }
            }
            let factor = if pair { 2.0 } else { 1.0 };
            for i in 0..n_y {
                st.c_re[i * nk + q] = factor * cv[(i, q)].re;
                st.c_im[i * nk + q] = factor * cv[(i, q)].im;
            }
            for j in 0..n {
                st.vinv_re[q * n + j] = vinv[(q, j)].re / dsc[j];
                st.vinv_im[q * n + j] = vinv[(q, j)].im / dsc[j];
            }
        }
        Ok(st)
    }

    /// Number of stepped (complex) coordinates: real eigenvalues plus one
    /// per conjugate pair.
    pub fn n_coordinates(&self) -> usize {
        self.e_re.len()
    }

    /// Sets the loop state z (length n).
    pub fn set_state(&mut self, z: &[f64]) {
        let n = self.vinv_re.len() / self.e_re.len().max(1);
        assert_eq!(z.len(), n, "state length");
        for q in 0..self.e_re.len() {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, &x) in z.iter().enumerate() {
                re += self.vinv_re[q * n + j] * x;
                im += self.vinv_im[q * n + j] * x;
            }
            self.xi_re[q] = re;
            self.xi_im[q] = im;
        }
    }

    /// Adds `area` times the plant rows (the first `n_plant`) of column j of
    /// `b` to the loop state: a Dirac impulse of disturbance j, which moves
    /// the plant's modal velocities but not a continuous observer (whose
    /// input from w is L D_w w, bounded).
    pub fn kick_plant(&mut self, j: usize, area: f64, b: MatRef<'_, f64>, n_plant: usize) {
        let n = b.nrows();
        for q in 0..self.e_re.len() {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..n_plant {
                re += self.vinv_re[q * n + i] * b[(i, j)];
                im += self.vinv_im[q * n + i] * b[(i, j)];
            }
            self.xi_re[q] += re * area;
            self.xi_im[q] += im * area;
        }
    }

    /// y = C z + D w at the current state (`w` of length n_w, `y` n_y).
    #[inline]
    pub fn output(&self, w: &[f64], y: &mut [f64]) {
        let nk = self.e_re.len();
        for (i, yi) in y.iter_mut().enumerate().take(self.n_y) {
            let cr = &self.c_re[i * nk..(i + 1) * nk];
            let ci = &self.c_im[i * nk..(i + 1) * nk];
            let mut acc = 0.0;
            for q in 0..nk {
                acc += cr[q] * self.xi_re[q] - ci[q] * self.xi_im[q];
            }
            for (dj, wj) in self.d[i * self.n_w..(i + 1) * self.n_w].iter().zip(w) {
                acc += dj * wj;
            }
            *yi = acc;
        }
    }

    /// One step from t_k to t_k + dt with w(t_k) = `w0`, w(t_k + dt/2) =
    /// `wm`, w(t_k + dt) = `w1`.
    #[inline]
    pub fn step(&mut self, w0: &[f64], wm: &[f64], w1: &[f64]) {
        let nw = self.n_w;
        for q in 0..self.e_re.len() {
            let (xr, xi) = (self.xi_re[q], self.xi_im[q]);
            let mut re = self.e_re[q] * xr - self.e_im[q] * xi;
            let mut im = self.e_re[q] * xi + self.e_im[q] * xr;
            for (h, w) in [w0, wm, w1].into_iter().enumerate() {
                let gr = &self.g_re[h][q * nw..(q + 1) * nw];
                let gi = &self.g_im[h][q * nw..(q + 1) * nw];
                for j in 0..nw {
                    re += gr[j] * w[j];
                    im += gi[j] * w[j];
                }
            }
            self.xi_re[q] = re;
            self.xi_im[q] = im;
        }
    }
}

/// Samples of one [`Signal`] at t_j = (j / 2) dt, j = 0, 1, 2, ... (the
/// half-step grid of [`EigenStepper`]). Sines and linear chirps are advanced
/// by the rotation recurrence z_(j+1) = z_j r_j, r_(j+1) = r_j c on
/// z_j = e^(i phase_j) (two complex products instead of a `sin`), re-anchored
/// with `sin_cos` every [`SignalGrid::RESYNC`] samples so rounding cannot
/// accumulate (difference from [`Signal::value`] below 1e-10 of the
/// amplitude over 2e6 samples; the exact `sin` of a phase of 3e4 rad is
/// itself uncertain by 7e-12). Every other signal calls [`Signal::value`].
#[derive(Clone, Debug)]
pub struct SignalGrid<'a> {
    signal: &'a Signal,
    half_dt: f64,
    dt: f64,
    j: usize,
    /// Quadratic phase p0 + p1 s + p2 s^2 (s = t - t0) and amplitude, for
    /// a sine or a linear chirp.
    phase: Option<(f64, f64, f64, f64, f64)>,
    /// e^(i phase_j), e^(i (phase_(j+1) - phase_j)), e^(i second difference).
    z: c64,
    r: c64,
    c: c64,
    /// Sample index of the next re-anchoring.
    sync_at: usize,
}

impl<'a> SignalGrid<'a> {
    /// Samples between re-anchorings of the recurrence.
    pub const RESYNC: usize = 64;

    /// The grid of `signal` with step `dt` (s): samples every dt / 2.
    pub fn new(signal: &'a Signal, dt: f64) -> Self {
        let phase = match *signal {
            Signal::Sine {
                amplitude,
                frequency_hz,
                phase_rad,
                t0,
            } => Some((
                amplitude,
                t0,
                phase_rad,
                2.0 * core::f64::consts::PI * frequency_hz,
                0.0,
            )),
            Signal::Chirp {
                amplitude,
                f0_hz,
                f1_hz,
                t1,
                kind: ChirpKind::Linear,
                t0,
            } => Some((
                amplitude,
                t0,
                0.0,
                2.0 * core::f64::consts::PI * f0_hz,
                core::f64::consts::PI * (f1_hz - f0_hz) / t1,
            )),
            _ => None,
        };
        Self {
            signal,
            half_dt: 0.5 * dt,
            dt,
            j: 0,
            phase,
            z: c64::new(1.0, 0.0),
            r: c64::new(1.0, 0.0),
            c: c64::new(1.0, 0.0),
            sync_at: 0,
        }
    }

    fn cis(x: f64) -> c64 {
        let (s, c) = x.sin_cos();
        c64::new(c, s)
    }

    /// The next sample (the first call gives t = 0).
    #[inline]
    pub fn next_value(&mut self) -> f64 {
        let j = self.j;
        self.j += 1;
        // t_j = (j / 2) dt, bit-equal to k dt at the integer steps j = 2k.
        let t = (j as f64 * 0.5) * self.dt;
        let Some((amp, t0, p0, p1, p2)) = self.phase else {
            return self.signal.value(t);
        };
        if t < t0 {
            self.sync_at = j + 1;
            return 0.0;
        }
        if j >= self.sync_at {
            let s = t - t0;
            let h = self.half_dt;
            self.z = Self::cis(p0 + p1 * s + p2 * s * s);
            self.r = Self::cis(p1 * h + p2 * (2.0 * s * h + h * h));
            self.c = Self::cis(2.0 * p2 * h * h);
            self.sync_at = j + Self::RESYNC;
        }
        let v = amp * self.z.im;
        self.z *= self.r;
        self.r *= self.c;
        v
    }
}

/// Runs the closed loop of `plant` under a *linear* `control` (open loop,
/// state feedback on the true modal states, or a continuous observer) by
/// [`EigenStepper`], handing `out(k, y_k)` the sensor readings at t_k for
/// every `decimation`-th step k (the same time grid, impulse handling and
/// y_k = C x_k + D u_k + D_w w(t_k) as [`simulate`](super::simulate)).
///
/// Outputs only, for long runs where only the sensors are wanted (an FRF
/// estimate, a throughput benchmark): the states are never formed. The
/// integrator in `options` must be [`Integrator::Exact`]; saturation,
/// noise and discrete controllers make the loop nonlinear or sampled and
/// are refused (use [`simulate`](super::simulate)). Deterministic to the bit.
pub fn simulate_outputs(
    plant: &ModalPlant,
    scenario: &Scenario<'_>,
    options: &SimOptions,
    control: Control<'_>,
    out: &mut dyn FnMut(usize, &[f64]),
) -> Result<(), SimError> {
    if options.integrator != Integrator::Exact {
        return Err(SimError::Invalid(
            "simulate_outputs steps the loop exactly: set integrator to Integrator::Exact".into(),
        ));
    }
    if options.limits.is_some() || options.sensor_noise.is_some() || options.actuator_noise.is_some() {
        return Err(SimError::Invalid(
            "simulate_outputs needs a linear loop: no limits, sensor or actuator noise (use simulate)".into(),
        ));
    }
    if options.decimation == 0 {
        return Err(SimError::Invalid("decimation must be >= 1".into()));
    }
    let nw = plant.disturbance_names().len();
    if !scenario.disturbances.is_empty() && scenario.disturbances.len() != nw {
        return Err(SimError::Shape {
            what: "disturbance signals",
            expected: format!("{nw} (one per disturbance) or none"),
            got: scenario.disturbances.len().to_string(),
        });
    }
    let cl_err = |e: ClosedLoopError| SimError::Invalid(e.to_string());
    let (lti, n_obs) = match control {
        Control::Open => {
            let ss = plant.matrices();
            ((ss.a, ss.b_w, ss.c, ss.d_w), 0)
        }
        Control::StateFeedback { modes, k } => {
            let cl = closed_loop(plant, modes, k, None).map_err(cl_err)?;
            ((cl.a, cl.b_w, cl.c_y, cl.d_y), 0)
        }
        Control::Observer { modes, k, l } => {
            let cl = closed_loop(plant, modes, k, Some(l)).map_err(cl_err)?;
            let no = cl.a.nrows() - plant.n_states();
            ((cl.a, cl.b_w, cl.c_y, cl.d_y), no)
        }
        Control::Discrete { .. } => {
            return Err(SimError::Invalid(
                "simulate_outputs needs a continuous loop; a discrete controller runs in simulate".into(),
            ))
        }
    };
    let (a, b, c, d) = lti;
    let mut stepper = EigenStepper::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), options.dt)?;
    let n = plant.n_states();
    let mut z0 = vec![0.0; n + n_obs];
    if let Some(x0) = scenario.x0 {
        if x0.len() != n {
            return Err(SimError::Invalid(format!("x0 needs {n} values")));
        }
        z0[..n].copy_from_slice(x0);
    }
    if let Some(xh0) = scenario.x_hat0 {
        if xh0.len() != n_obs {
            return Err(SimError::Invalid(format!("x_hat0 needs {n_obs} values")));
        }
        z0[n..].copy_from_slice(xh0);
    }
    stepper.set_state(&z0);
    let zero = Signal::Zero;
    let mut grids: Vec<SignalGrid<'_>> = (0..nw)
        .map(|j| SignalGrid::new(scenario.disturbances.get(j).unwrap_or(&zero), options.dt))
        .collect();
    let dt = options.dt;
    // Impulses kick the velocities by B_w area; in loop coordinates that is
    // column j of B (the observer part of B carries L D_w, zero for a Dirac).
    let kicks: Vec<(usize, usize, f64)> = scenario
        .disturbances
        .iter()
        .enumerate()
        .filter_map(|(j, s)| {
            s.impulse()
                .map(|(t0, area)| (j, (t0 / dt - 1e-9).ceil().max(0.0) as usize, area))
        })
        .collect();
    let mut w0: Vec<f64> = grids.iter_mut().map(|g| g.next_value()).collect();
    let mut wm = vec![0.0; nw];
    let mut w1 = vec![0.0; nw];
    let mut y = vec![0.0; c.nrows()];
    for k in 0..options.n_steps {
        for &(j, ks, area) in &kicks {
            if ks == k {
                stepper.kick_plant(j, area, b.as_ref(), n);
            }
        }
        if k % options.decimation == 0 {
            stepper.output(&w0, &mut y);
            out(k, &y);
        }
        for (g, (m, e)) in grids.iter_mut().zip(wm.iter_mut().zip(w1.iter_mut())) {
            *m = g.next_value();
            *e = g.next_value();
        }
        stepper.step(&w0, &wm, &w1);
        core::mem::swap(&mut w0, &mut w1);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_matches_signal_values() {
        let chirp = Signal::Chirp {
            amplitude: 1.5,
            f0_hz: 2.0,
            f1_hz: 100.0,
            t1: 100.0,
            kind: ChirpKind::Linear,
            t0: 0.25,
        };
        let sine = Signal::Sine {
            amplitude: 2.0,
            frequency_hz: 50.0,
            phase_rad: 0.3,
            t0: 0.0,
        };
        let step = Signal::Step {
            amplitude: 1.0,
            t0: 0.5,
        };
        let dt = 1e-4;
        for sig in [&chirp, &sine, &step] {
            let mut g = SignalGrid::new(sig, dt);
            let mut worst: f64 = 0.0;
            for j in 0..2_000_000usize {
                let t = (j as f64 * 0.5) * dt;
                worst = worst.max((g.next_value() - sig.value(t)).abs());
            }
            assert!(worst < 1e-10, "{sig:?}: {worst:e}");
        }
    }

    #[test]
    fn phi_functions_are_continuous_across_the_switch() {
        for arg in [0.3f64, 1.7, -2.4] {
            let dir = c64::new(arg.cos(), arg.sin());
            let lo = phi123(dir * (1.0 - 1e-9));
            let hi = phi123(dir * (1.0 + 1e-9));
            for k in 0..3 {
                assert!((lo[k] - hi[k]).norm() < 1e-8, "{arg} phi{}", k + 1);
            }
        }
        // phi_j(0) = 1/j!.
        let z = phi123(c64::new(0.0, 0.0));
        assert!((z[0].re - 1.0).abs() < 1e-16 && (z[1].re - 0.5).abs() < 1e-16);
        assert!((z[2].re - 1.0 / 6.0).abs() < 1e-16);
    }

    /// A scalar loop z' = lambda z + w with w quadratic in t is stepped
    /// exactly; the 2x2 rotation loop agrees with its closed form.
    #[test]
    fn exact_for_quadratic_inputs() {
        let dt = 0.05;
        let lam = -3.0;
        let a = Mat::from_fn(1, 1, |_, _| lam);
        let b = Mat::from_fn(1, 1, |_, _| 1.0);
        let c = Mat::from_fn(1, 1, |_, _| 1.0);
        let d = Mat::<f64>::zeros(1, 1);
        let mut st = EigenStepper::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), dt).unwrap();
        st.set_state(&[1.0]);
        // w = t^2: z(t) = e^(lam t) (1 + 2/lam^3) - t^2/lam - 2t/lam^2 - 2/lam^3.
        let w = |t: f64| t * t;
        let mut y = [0.0];
        for k in 0..40 {
            let t = k as f64 * dt;
            st.step(&[w(t)], &[w(t + dt / 2.0)], &[w(t + dt)]);
        }
        st.output(&[0.0], &mut y);
        let t = 40.0 * dt;
        let l3 = lam * lam * lam;
        let exact = (lam * t).exp() * (1.0 + 2.0 / l3) - t * t / lam - 2.0 * t / (lam * lam) - 2.0 / l3;
        assert!((y[0] - exact).abs() < 1e-13 * exact.abs(), "{} vs {exact}", y[0]);
        // Undamped oscillator x'' = -4 x from x = 1: x(t) = cos 2t.
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, 0.0]][i][j]);
        let b = Mat::<f64>::zeros(2, 1);
        let c = Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 } else { 0.0 });
        let mut st = EigenStepper::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), dt).unwrap();
        assert_eq!(st.n_coordinates(), 1);
        st.set_state(&[1.0, 0.0]);
        for _ in 0..100 {
            st.step(&[0.0], &[0.0], &[0.0]);
        }
        st.output(&[0.0], &mut y);
        assert!((y[0] - (2.0 * 100.0 * dt).cos()).abs() < 1e-13, "{}", y[0]);
    }

    #[test]
    fn defective_loop_is_refused() {
        // A Jordan block: no eigenvector basis.
        let a = Mat::from_fn(2, 2, |i, j| [[-1.0, 1.0], [0.0, -1.0]][i][j]);
        let b = Mat::<f64>::zeros(2, 1);
        let c = Mat::<f64>::zeros(1, 2);
        let d = Mat::<f64>::zeros(1, 1);
        let err = EigenStepper::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), 1e-3).unwrap_err();
        assert!(matches!(err, SimError::Invalid(_)), "{err}");
    }
}
