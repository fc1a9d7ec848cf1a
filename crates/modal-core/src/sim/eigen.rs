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
use crate::analysis::closed_loop::closed_loop;
use crate::error::ArgumentError;
use crate::linalg::eigenbasis::{ConjugateEigenbasis, Kept};
use crate::plant::ModalPlant;
use faer::{c64, Mat, MatRef};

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

/// Coordinates handled together in the stepper's inner loops (four f64:
/// two SSE2 registers, or one AVX register when the target has it).
const LANES: usize = 4;

/// One group of [`LANES`] coordinates.
type Lane = [f64; LANES];

/// The loop z' = A z + B w, y = C z + D w stepped exactly in the
/// eigenbasis of A with a quadratic hold of w over each step of `dt`.
///
/// The stored state is not xi = V^-1 z but eta_k = xi_k - G1 w(t_k), where
/// G1 weights w(t_k + dt) in the hold: then
/// eta_(k+1) = E eta_k + (E G1 + G0) w(t_k) + Gm w(t_k + dt/2)
/// (exactly the same recurrence, one input sample fewer per step), and
/// y_k = C V eta_k + (D + C V G1) w(t_k). Coordinates are stored as real
/// and imaginary groups of `LANES` (padded with zero coordinates) so the
/// inner loops vectorise; no allocation after construction.
#[derive(Clone, Debug)]
pub struct EigenStepper {
    n_w: usize,
    n_y: usize,
    /// Kept (complex) coordinates, before padding.
    n_keep: usize,
    /// Per group of coordinates, 2 + 4 n_w lanes: Re and Im of
    /// e^(lambda dt), then per input j Re and Im of E G1 + G0 (weight of
    /// w_j(t_k)) and of Gm (weight of w_j(t_k + dt/2)).
    coef: Vec<Lane>,
    /// (n_y, groups, 2) lanes: Re and Im of factor * C V (factor 2 for a pair).
    c: Vec<Lane>,
    /// (n_y, n_w) D + Re(factor C V G1), row-major.
    d: Vec<f64>,
    /// (n_keep, n_w) G1 (to set the state), row-major.
    g1_re: Vec<f64>,
    g1_im: Vec<f64>,
    /// (n_keep, n) rows of V^-1 (to set the state).
    vinv_re: Vec<f64>,
    vinv_im: Vec<f64>,
    /// The state eta, per group.
    eta_re: Vec<Lane>,
    eta_im: Vec<Lane>,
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
            return Err(ArgumentError::Shape {
                arg: "a, b, c, d".into(),
                expected: format!("A {n}x{n}, B {n}x{n_w}, C {n_y}x{n}, D {n_y}x{n_w}"),
                found: format!(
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
            }
            .into());
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ArgumentError::out_of_range("dt", dt, "finite and > 0").into());
        }
        // Balance first (exact, powers of two): the modal A spans 1 to
        // omega^2 ~ 1e7, and unbalanced eigenvalues of the slow modes lose
        // digits that show as phase drift over long runs. A step loses
        // about log10(cond) digits, and a (nearly) defective A has no
        // usable basis.
        let basis = ConjugateEigenbasis::new(a)?;
        let keep = basis.kept();
        let nk = keep.len();
        let groups = nk.div_ceil(LANES);
        let stride = 2 + 4 * n_w;
        // With v, vinv of A_b: V^-1 B = vinv (D^-1 B), C V = (C D) v.
        let vib = basis.input(b);
        let cv = basis.output(c);
        let mut st = Self {
            n_w,
            n_y,
            n_keep: nk,
            coef: vec![[0.0; LANES]; groups * stride],
            c: vec![[0.0; LANES]; n_y * groups * 2],
            d: (0..n_y).flat_map(|i| (0..n_w).map(move |j| d[(i, j)])).collect(),
            g1_re: vec![0.0; nk * n_w],
            g1_im: vec![0.0; nk * n_w],
            vinv_re: vec![0.0; nk * n],
            vinv_im: vec![0.0; nk * n],
            eta_re: vec![[0.0; LANES]; groups],
            eta_im: vec![[0.0; LANES]; groups],
        };
        for (q, &Kept { lambda: l, pair }) in keep.iter().enumerate() {
            let (grp, lane) = (q / LANES, q % LANES);
            let z = l * dt;
            let e = c64::new(z.re.exp() * z.im.cos(), z.re.exp() * z.im.sin());
            let base = grp * stride;
            st.coef[base][lane] = e.re;
            st.coef[base + 1][lane] = e.im;
            let [p1, p2, p3] = phi123(z);
            // Quadratic through w0, wm, w1: c0 = w0, c1 = -3 w0 + 4 wm - w1,
            // c2 = 2 w0 - 4 wm + 2 w1, weighted by h phi1, h phi2, 2 h phi3.
            let w0g = (p1 - p2 * 3.0 + p3 * 4.0) * dt;
            let wmg = (p2 * 4.0 - p3 * 8.0) * dt;
            let w1g = (p3 * 4.0 - p2) * dt;
            let factor = if pair { 2.0 } else { 1.0 };
            for j in 0..n_w {
                let bj = vib[(q, j)];
                let g1 = w1g * bj;
                let h = e * g1 + w0g * bj;
                let gm = wmg * bj;
                let at = base + 2 + 4 * j;
                for (k, x) in [h.re, h.im, gm.re, gm.im].into_iter().enumerate() {
                    st.coef[at + k][lane] = x;
                }
                st.g1_re[q * n_w + j] = g1.re;
                st.g1_im[q * n_w + j] = g1.im;
                for i in 0..n_y {
                    st.d[i * n_w + j] += factor * (cv[(i, q)] * g1).re;
                }
            }
            for i in 0..n_y {
                let at = (i * groups + grp) * 2;
                st.c[at][lane] = factor * cv[(i, q)].re;
                st.c[at + 1][lane] = factor * cv[(i, q)].im;
            }
            for j in 0..n {
                let w = basis.coordinate(q, j);
                st.vinv_re[q * n + j] = w.re;
                st.vinv_im[q * n + j] = w.im;
            }
        }
        Ok(st)
    }

    /// Number of stepped (complex) coordinates: real eigenvalues plus one
    /// per conjugate pair.
    pub fn n_coordinates(&self) -> usize {
        self.n_keep
    }

    /// Sets the loop state z (length n) at a time where the disturbances
    /// are `w` (length n_w).
    pub fn set_state(&mut self, z: &[f64], w: &[f64]) {
        let n = self.vinv_re.len() / self.n_keep.max(1);
        assert_eq!(z.len(), n, "state length");
        assert_eq!(w.len(), self.n_w, "disturbance length");
        for q in 0..self.n_keep {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, &x) in z.iter().enumerate() {
                re += self.vinv_re[q * n + j] * x;
                im += self.vinv_im[q * n + j] * x;
            }
            for (j, &x) in w.iter().enumerate() {
                re -= self.g1_re[q * self.n_w + j] * x;
                im -= self.g1_im[q * self.n_w + j] * x;
            }
            self.eta_re[q / LANES][q % LANES] = re;
            self.eta_im[q / LANES][q % LANES] = im;
        }
    }

    /// Adds `area` times the plant rows (the first `n_plant`) of column j of
    /// `b` to the loop state: a Dirac impulse of disturbance j, which moves
    /// the plant's modal velocities but not a continuous observer (whose
    /// input from w is L D_w w, bounded).
    pub fn kick_plant(&mut self, j: usize, area: f64, b: MatRef<'_, f64>, n_plant: usize) {
        let n = b.nrows();
        for q in 0..self.n_keep {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..n_plant {
                re += self.vinv_re[q * n + i] * b[(i, j)];
                im += self.vinv_im[q * n + i] * b[(i, j)];
            }
            self.eta_re[q / LANES][q % LANES] += re * area;
            self.eta_im[q / LANES][q % LANES] += im * area;
        }
    }

    /// y = C z + D w at the current state, `w` = w(t_k) (length n_w), `y`
    /// of length n_y.
    #[inline(always)]
    pub fn output(&self, w: &[f64], y: &mut [f64]) {
        let (groups, nw) = (self.eta_re.len(), self.n_w);
        for (i, (yi, ci)) in y.iter_mut().zip(self.c.chunks_exact(2 * groups)).enumerate() {
            let mut acc = [0.0; LANES];
            for (cg, (er, ei)) in ci.chunks_exact(2).zip(self.eta_re.iter().zip(&self.eta_im)) {
                for l in 0..LANES {
                    acc[l] += cg[0][l] * er[l] - cg[1][l] * ei[l];
                }
            }
            let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
            for (dj, wj) in self.d[i * nw..(i + 1) * nw].iter().zip(w) {
                s += dj * wj;
            }
            *yi = s;
        }
    }

    /// One step from t_k to t_k + dt with w(t_k) = `w0` and w(t_k + dt/2)
    /// = `wm` (w(t_k + dt) enters through the state; see the type's doc).
    #[inline(always)]
    pub fn step(&mut self, w0: &[f64], wm: &[f64]) {
        let nw = w0.len();
        assert!(nw == self.n_w && wm.len() == nw, "disturbance length");
        for (cf, (er, ei)) in self
            .coef
            .chunks_exact(2 + 4 * nw)
            .zip(self.eta_re.iter_mut().zip(self.eta_im.iter_mut()))
        {
            let (xr, xi) = (*er, *ei);
            let (fr, fi) = (cf[0], cf[1]);
            let (mut nr, mut ni) = ([0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                nr[l] = fr[l] * xr[l] - fi[l] * xi[l];
                ni[l] = fr[l] * xi[l] + fi[l] * xr[l];
            }
            for j in 0..nw {
                let (a, m) = (w0[j], wm[j]);
                let g = &cf[2 + 4 * j..6 + 4 * j];
                for l in 0..LANES {
                    nr[l] += g[0][l] * a + g[2][l] * m;
                    ni[l] += g[1][l] * a + g[3][l] * m;
                }
            }
            *er = nr;
            *ei = ni;
        }
    }
}

/// Samples of one [`Signal`] at t_n = (n + `offset`) dt, n = 0, 1, 2, ...
/// ([`EigenStepper`] uses offsets 0 and 1/2). Sines and linear chirps are
/// advanced by the rotation recurrence z_(n+1) = z_n r_n, r_(n+1) = r_n c
/// on z_n = e^(i phase_n) (two complex products instead of a `sin`),
/// re-anchored with `sin_cos` every [`SignalGrid::RESYNC`] samples so
/// rounding cannot accumulate (difference from [`Signal::value`] below
/// 1e-10 of the amplitude over 1e6 samples; the exact `sin` of a phase of
/// 3e4 rad is itself uncertain by 7e-12). Every other signal calls
/// [`Signal::value`].
#[derive(Clone, Debug)]
pub struct SignalGrid<'a> {
    signal: &'a Signal,
    dt: f64,
    offset: f64,
    n: usize,
    /// Quadratic phase p0 + p1 s + p2 s^2 (s = t - t0) and amplitude, for
    /// a sine or a linear chirp.
    phase: Option<(f64, f64, f64, f64, f64)>,
    /// e^(i phase_n), e^(i (phase_(n+1) - phase_n)), e^(i second difference).
    z: c64,
    r: c64,
    c: c64,
    /// Sample index of the next re-anchoring.
    sync_at: usize,
}

impl<'a> SignalGrid<'a> {
    /// Samples between re-anchorings of the recurrence.
    pub const RESYNC: usize = 64;

    /// The grid of `signal` at t_n = (n + `offset`) `dt` (s); t_n is
    /// bit-equal to n dt for offset 0.
    pub fn new(signal: &'a Signal, dt: f64, offset: f64) -> Self {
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
            dt,
            offset,
            n: 0,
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

    /// The next sample (the first call gives t = offset dt).
    #[inline]
    pub fn next_value(&mut self) -> f64 {
        let n = self.n;
        self.n += 1;
        let t = (n as f64 + self.offset) * self.dt;
        let Some((amp, t0, p0, p1, p2)) = self.phase else {
            return self.signal.value(t);
        };
        if t < t0 {
            self.sync_at = n + 1;
            return 0.0;
        }
        if n >= self.sync_at {
            let s = t - t0;
            let h = self.dt;
            self.z = Self::cis(p0 + p1 * s + p2 * s * s);
            self.r = Self::cis(p1 * h + p2 * (2.0 * s * h + h * h));
            self.c = Self::cis(2.0 * p2 * h * h);
            self.sync_at = n + Self::RESYNC;
        }
        let v = amp * self.z.im;
        self.z *= self.r;
        self.r *= self.c;
        v
    }
}

/// What the eigenbasis path records at each kept step, in this order in
/// each row: the sensors (n_y, always), the actuator forces u (n_u, N)
/// when `forces`, the loop state z = [x; x_hat] (2N + 2 m_o) when `states`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Channels {
    /// Record the actuator forces (N).
    pub forces: bool,
    /// Record the plant state [eta; eta_dot] and the observer estimate.
    pub states: bool,
}

/// The LTI loop of `control` as (A, B, C, D) with C, D stacked for
/// `channels`, and the observer's state count.
type LtiLoop = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, usize);

fn lti_loop(plant: &ModalPlant, control: Control<'_>, channels: Channels) -> Result<LtiLoop, SimError> {
    let nu = plant.actuator_names().len();
    let (a, b, c, d, c_u) = match control {
        Control::Open => {
            let ss = plant.matrices();
            let n = ss.a.nrows();
            (ss.a, ss.b_w, ss.c, ss.d_w, Mat::zeros(nu, n))
        }
        Control::StateFeedback { modes, k } => {
            let cl = closed_loop(plant, modes, k, None)?;
            (cl.a, cl.b_w, cl.c_y, cl.d_y, cl.c_u)
        }
        Control::Observer { modes, k, l } => {
            let cl = closed_loop(plant, modes, k, Some(l))?;
            (cl.a, cl.b_w, cl.c_y, cl.d_y, cl.c_u)
        }
        Control::Discrete { .. } => {
            return Err(SimError::Unsupported {
                arg: "control".into(),
                reason: "simulate_outputs needs a continuous loop; a discrete controller runs in simulate".into(),
            })
        }
    };
    let n_obs = a.nrows() - plant.n_states();
    let (nz, ny, nw) = (a.nrows(), c.nrows(), b.ncols());
    let rows = ny + if channels.forces { nu } else { 0 } + if channels.states { nz } else { 0 };
    let cs = Mat::from_fn(rows, nz, |i, j| {
        if i < ny {
            c[(i, j)]
        } else if channels.forces && i < ny + nu {
            c_u[(i - ny, j)]
        } else {
            let r = i - ny - if channels.forces { nu } else { 0 };
            if r == j {
                1.0
            } else {
                0.0
            }
        }
    });
    let ds = Mat::from_fn(rows, nw, |i, j| if i < ny { d[(i, j)] } else { 0.0 });
    Ok((a, b, cs, ds, n_obs))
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
/// are refused (use [`simulate`](super::simulate)). Deterministic to the
/// bit. [`simulate_outputs_into`] writes into buffers instead (faster: no
/// call per sample) and can record forces and states too.
pub fn simulate_outputs(
    plant: &ModalPlant,
    scenario: &Scenario<'_>,
    options: &SimOptions,
    control: Control<'_>,
    out: &mut dyn FnMut(usize, &[f64]),
) -> Result<(), SimError> {
    run(
        plant,
        scenario,
        options,
        control,
        Channels::default(),
        &mut |k, y, _| out(k, y),
    )
}

/// [`simulate_outputs`] into preallocated row-major buffers: `rows` (n_rec,
/// n_y [+ n_u] [+ 2N + 2 m_o]) as selected by `channels` (see
/// [`Channels`]), and `w` (n_rec, n_w) the disturbances w(t_k) (or empty:
/// not recorded), with n_rec = ceil(n_steps / decimation) kept steps
/// t_k = k dt, k = 0, decimation, 2 decimation, ...
pub fn simulate_outputs_into(
    plant: &ModalPlant,
    scenario: &Scenario<'_>,
    options: &SimOptions,
    control: Control<'_>,
    channels: Channels,
    rows: &mut [f64],
    w: &mut [f64],
) -> Result<(), SimError> {
    let n_rec = options.n_steps.div_ceil(options.decimation.max(1));
    let nw = plant.disturbance_names().len();
    let n_obs = match control {
        Control::Observer { modes, .. } => 2 * modes.len(),
        _ => 0,
    };
    let width = plant.sensor_names().len()
        + if channels.forces {
            plant.actuator_names().len()
        } else {
            0
        }
        + if channels.states { plant.n_states() + n_obs } else { 0 };
    if rows.len() != n_rec * width {
        return Err(ArgumentError::Shape {
            arg: "rows".into(),
            expected: format!("{n_rec} x {width}"),
            found: rows.len().to_string(),
        }
        .into());
    }
    if !w.is_empty() && w.len() != n_rec * nw {
        return Err(ArgumentError::Shape {
            arg: "w".into(),
            expected: format!("{n_rec} x {nw} or empty"),
            found: w.len().to_string(),
        }
        .into());
    }
    let (mut ry, mut rw) = (rows.chunks_exact_mut(width.max(1)), w.chunks_exact_mut(nw.max(1)));
    run(plant, scenario, options, control, channels, &mut |_, y, wk| {
        // Element by element: rows are a few values, a memcpy call each costs more.
        for (r, v) in [(ry.next(), y), (rw.next(), wk)] {
            if let Some(r) = r {
                r.iter_mut().zip(v).for_each(|(d, s)| *d = *s);
            }
        }
    })
}

/// The checks, the loop assembly and the stepping shared by
/// [`simulate_outputs`] and [`simulate_outputs_into`]: `emit(k, row, w_k)`
/// for every kept step.
fn run<F: FnMut(usize, &[f64], &[f64])>(
    plant: &ModalPlant,
    scenario: &Scenario<'_>,
    options: &SimOptions,
    control: Control<'_>,
    channels: Channels,
    emit: &mut F,
) -> Result<(), SimError> {
    if options.integrator != Integrator::Exact {
        return Err(SimError::Unsupported {
            arg: "integrator".into(),
            reason: "simulate_outputs steps the loop exactly: set integrator to Integrator::Exact".into(),
        });
    }
    if options.limits.is_some() || options.sensor_noise.is_some() || options.actuator_noise.is_some() {
        return Err(SimError::Unsupported {
            arg: "options".into(),
            reason: "simulate_outputs needs a linear loop: no limits, sensor or actuator noise (use simulate)".into(),
        });
    }
    if options.decimation == 0 {
        return Err(ArgumentError::out_of_range("decimation", 0, ">= 1").into());
    }
    let nw = plant.disturbance_names().len();
    if !scenario.disturbances.is_empty() && scenario.disturbances.len() != nw {
        return Err(ArgumentError::Shape {
            arg: "disturbances".into(),
            expected: format!("{nw} (one per disturbance) or none"),
            found: scenario.disturbances.len().to_string(),
        }
        .into());
    }
    let (a, b, c, d, n_obs) = lti_loop(plant, control, channels)?;
    let mut stepper = EigenStepper::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), options.dt)?;
    let n = plant.n_states();
    let mut z0 = vec![0.0; n + n_obs];
    if let Some(x0) = scenario.x0 {
        if x0.len() != n {
            return Err(ArgumentError::length("x0", n, x0.len()).into());
        }
        z0[..n].copy_from_slice(x0);
    }
    if let Some(xh0) = scenario.x_hat0 {
        if xh0.len() != n_obs {
            return Err(ArgumentError::length("x_hat0", n_obs, xh0.len()).into());
        }
        z0[n..].copy_from_slice(xh0);
    }
    let dt = options.dt;
    // Impulses kick the velocities by B_w area; in loop coordinates that is
    // column j of B (the observer part of B carries L D_w, zero for a Dirac).
    let mut kicks: Vec<(usize, usize, f64)> = scenario
        .disturbances
        .iter()
        .enumerate()
        .filter_map(|(j, s)| {
            s.impulse()
                .map(|(t0, area)| (j, (t0 / dt - 1e-9).ceil().max(0.0) as usize, area))
        })
        .collect();
    kicks.sort_by_key(|&(j, k, _)| (k, j));
    let zero = Signal::Zero;
    let grid = |offset: f64| -> Vec<SignalGrid<'_>> {
        (0..nw)
            .map(|j| SignalGrid::new(scenario.disturbances.get(j).unwrap_or(&zero), dt, offset))
            .collect()
    };
    let lp = Stepping {
        b: b.as_ref(),
        n_plant: n,
        kicks: &kicks,
        n_steps: options.n_steps,
        decimation: options.decimation,
    };
    let (mut on_step, mut mid_step) = (grid(0.0), grid(0.5));
    // One input (the usual case) gets its own copy of the loop with the
    // input count a constant; any other count runs the general one.
    match nw {
        1 => lp.drive::<1, F>(&mut stepper, &z0, &mut on_step, &mut mid_step, emit),
        _ => lp.drive::<0, F>(&mut stepper, &z0, &mut on_step, &mut mid_step, emit),
    }
    Ok(())
}

/// The fixed part of one eigenbasis run.
struct Stepping<'a> {
    b: MatRef<'a, f64>,
    n_plant: usize,
    /// (input, step, area) of each impulse, by step.
    kicks: &'a [(usize, usize, f64)],
    n_steps: usize,
    decimation: usize,
}

impl Stepping<'_> {
    /// Steps from z0 through every step; `NW` is the input count, or 0 for
    /// "read it from the stepper".
    #[inline(always)]
    fn drive<const NW: usize, F: FnMut(usize, &[f64], &[f64])>(
        &self,
        st: &mut EigenStepper,
        z0: &[f64],
        on_step: &mut [SignalGrid<'_>],
        mid_step: &mut [SignalGrid<'_>],
        emit: &mut F,
    ) {
        let nw = if NW == 0 { st.n_w } else { NW };
        let (on_step, mid_step) = (&mut on_step[..nw], &mut mid_step[..nw]);
        let mut w0v: Vec<f64> = on_step.iter_mut().map(|g| g.next_value()).collect();
        let mut wmv = vec![0.0; nw];
        // Slices of length nw: a constant in the one-input copy.
        let (w0, wm) = (&mut w0v[..nw], &mut wmv[..nw]);
        let mut y = vec![0.0; st.n_y];
        st.set_state(z0, w0);
        let (mut next_kick, mut next_out) = (0, 0);
        for k in 0..self.n_steps {
            if crate::cancel::requested(k) {
                break;
            }
            while let Some(&(j, _, area)) = self.kicks.get(next_kick).filter(|kick| kick.1 == k) {
                st.kick_plant(j, area, self.b, self.n_plant);
                next_kick += 1;
            }
            if k == next_out {
                st.output(w0, &mut y);
                emit(k, &y, w0);
                next_out += self.decimation;
            }
            for (m, g) in wm.iter_mut().zip(mid_step.iter_mut()) {
                *m = g.next_value();
            }
            st.step(w0, wm);
            for (v, g) in w0.iter_mut().zip(on_step.iter_mut()) {
                *v = g.next_value();
            }
        }
    }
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
            for offset in [0.0, 0.5] {
                let mut g = SignalGrid::new(sig, dt, offset);
                let mut worst: f64 = 0.0;
                for n in 0..1_000_000usize {
                    let t = (n as f64 + offset) * dt;
                    worst = worst.max((g.next_value() - sig.value(t)).abs());
                }
                assert!(worst < 1e-10, "{sig:?} offset {offset}: {worst:e}");
            }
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
        // w = 1 + t^2 (w(0) != 0, so the shifted state eta = xi - G1 w is
        // exercised): z(t) = e^(lam t) (1 + 1/lam + 2/lam^3) - (1 + t^2)/lam - 2t/lam^2 - 2/lam^3.
        let w = |t: f64| 1.0 + t * t;
        st.set_state(&[1.0], &[w(0.0)]);
        let mut y = [0.0];
        for k in 0..40 {
            let t = k as f64 * dt;
            st.step(&[w(t)], &[w(t + dt / 2.0)]);
        }
        let t = 40.0 * dt;
        st.output(&[w(t)], &mut y);
        let l3 = lam * lam * lam;
        let exact =
            (lam * t).exp() * (1.0 + 1.0 / lam + 2.0 / l3) - (1.0 + t * t) / lam - 2.0 * t / (lam * lam) - 2.0 / l3;
        assert!((y[0] - exact).abs() < 1e-13 * exact.abs(), "{} vs {exact}", y[0]);
        // Undamped oscillator x'' = -4 x from x = 1: x(t) = cos 2t.
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, 0.0]][i][j]);
        let b = Mat::<f64>::zeros(2, 1);
        let c = Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 } else { 0.0 });
        let mut st = EigenStepper::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), dt).unwrap();
        assert_eq!(st.n_coordinates(), 1);
        st.set_state(&[1.0, 0.0], &[0.0]);
        for _ in 0..100 {
            st.step(&[0.0], &[0.0]);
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
        assert!(matches!(err, SimError::Eigenbasis(_)), "{err}");
        assert!(err.to_string().contains("Runge-Kutta"), "{err}");
    }
}
