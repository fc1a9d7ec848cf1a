//! Time simulation of the closed loop with spillover.
//!
//! The plant carries every modelled mode; the controller and observer know
//! only their own modes, so control and observation spillover act as on the
//! real structure (see [`crate::analysis::closed_loop`](mod@crate::analysis::closed_loop) for the equations).
//!
//! Time grid: step k covers [t_k, t_k + dt), t_k = k dt. At t_k the loop
//! (1) applies impulses due, (2) samples the sensors, (3) runs the
//! controller, (4) hands a [`Sample`] to the sink (every `decimation`-th
//! step) and (5) advances the plant (and a continuous observer) to t_(k+1).
//! A discrete controller runs every `substeps` steps (sample time
//! Ts = substeps dt) and its force is held (zero-order hold); it reads
//! y_k = C x_k + D u_(k-1) + D_w w(t_k) + noise, the force in effect when
//! the converter samples. Sensor and actuator noise are drawn per controller
//! sample (per step for continuous controllers) and held.

use super::discretize::ModeTransition;
use super::integrators::{Method, OdeSystem, RungeKutta};
use super::modal::{ModalDynamics, OutputMap};
use super::signals::{Noise, Signal};
use super::SimError;
use crate::error::ArgumentError;
use crate::model::{Dof, ModalModel};
use crate::plant::{ModalPlant, Quantity};
use crate::runtime::ControllerStep;
use faer::Mat;

/// An extra physical output: quantity of sum_r `shape[r]` eta_r over the
/// plant's modes (in the plant's mode order).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputRow {
    /// Name for reports.
    pub name: String,
    /// Displacement, velocity or acceleration.
    pub quantity: Quantity,
    /// Mode-shape values at the point, one per plant mode.
    pub shape: Vec<f64>,
}

impl OutputRow {
    /// The response at (node, dof) of `model`, for the modes of `plant`
    /// (from [`ModalModel::mode_shape`]).
    pub fn at(
        model: &ModalModel,
        plant: &ModalPlant,
        node: u64,
        dof: Dof,
        quantity: Quantity,
    ) -> Result<Self, SimError> {
        let row = model.mode_shape(node, dof)?;
        let shape = plant
            .mode_numbers()
            .iter()
            .map(|&n| model.mode_index(n).map(|j| row[j]))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            name: format!("{node} {dof:?} {}", quantity.as_str()),
            quantity,
            shape,
        })
    }
}

/// How the plant is advanced over a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// A fixed-step Runge-Kutta method (inputs evaluated at the stage times).
    RungeKutta(Method),
    /// The exact per-mode 2x2 transition: actuator forces held over the
    /// step (zero-order hold, exact for a discrete controller) and
    /// disturbances linear between t_k and t_(k+1) (first-order hold).
    /// Only for open loop and discrete controllers.
    Exact,
}

impl core::str::FromStr for Integrator {
    type Err = crate::error::ArgumentError;

    /// A Runge-Kutta name of [`Method`]'s `FromStr` ("ode1" .. "ode8",
    /// "rk4", ...) or "exact" (aliases "zoh", "foh"), any case; the error
    /// names the argument `solver`.
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        match name.to_ascii_lowercase().as_str() {
            "exact" | "zoh" | "foh" => Ok(Self::Exact),
            n => {
                n.parse::<Method>()
                    .ok()
                    .map(Self::RungeKutta)
                    .ok_or_else(|| crate::error::ArgumentError::UnknownName {
                        arg: "solver".into(),
                        name: name.into(),
                        expected: "ode1, ode2, ode3, ode4 (rk4), ode5, ode8 or exact (zoh, foh)".into(),
                    })
            }
        }
    }
}

/// The controller in the loop.
pub enum Control<'a> {
    /// No control (u = 0).
    Open,
    /// u = -K x_o on the *true* modal states of `modes` (reference runs).
    StateFeedback {
        /// Controlled modes (mode numbers); K acts on [eta; eta'] of these.
        modes: &'a [u32],
        /// (n_u, 2 m_o) gain.
        k: &'a Mat<f64>,
    },
    /// A continuous Luenberger observer on `modes`, integrated with the
    /// plant: x_hat' = A_o x_hat + B_o u + L (y - C_o x_hat - D_o u), u = -K x_hat.
    Observer {
        /// Observer modes (mode numbers).
        modes: &'a [u32],
        /// (n_u, 2 m_o) gain.
        k: &'a Mat<f64>,
        /// (2 m_o, n_y) observer gain.
        l: &'a Mat<f64>,
    },
    /// A discrete controller (e.g. a [`crate::runtime::ModalController`])
    /// sampled every `substeps` integration steps, its forces held.
    Discrete {
        /// The controller object; the same one runs on the rig.
        controller: &'a mut dyn ControllerStep<f64>,
        /// Integration steps per controller sample (>= 1).
        substeps: usize,
    },
}

/// What drives the plant.
#[derive(Clone, Copy, Debug, Default)]
pub struct Scenario<'a> {
    /// One signal per plant disturbance (N); empty for none.
    pub disturbances: &'a [Signal],
    /// Initial plant state [eta; eta'] (2N); zero when `None`.
    pub x0: Option<&'a [f64]>,
    /// Initial continuous-observer estimate (2 m_o); zero when `None`.
    pub x_hat0: Option<&'a [f64]>,
}

/// Step size, length and output options of a run.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Integration step (s).
    pub dt: f64,
    /// Number of steps.
    pub n_steps: usize,
    /// Integrator.
    pub integrator: Integrator,
    /// Hand every `decimation`-th step to the sink (>= 1).
    pub decimation: usize,
    /// Noise on the sensor readings (sensor units).
    pub sensor_noise: Option<Noise>,
    /// Noise on the applied actuator forces (N).
    pub actuator_noise: Option<Noise>,
    /// Force limits for continuous controllers (N): (u_min, u_max). A
    /// discrete controller applies its own.
    pub limits: Option<(Vec<f64>, Vec<f64>)>,
}

impl SimOptions {
    /// `n_steps` steps of `dt` with `integrator`, every step recorded, no
    /// noise, no limits.
    pub fn new(dt: f64, n_steps: usize, integrator: Integrator) -> Self {
        Self {
            dt,
            n_steps,
            integrator,
            decimation: 1,
            sensor_noise: None,
            actuator_noise: None,
            limits: None,
        }
    }
}

/// One recorded instant. Slices are valid for the call only.
#[derive(Debug)]
pub struct Sample<'a> {
    /// Step index k.
    pub step: usize,
    /// t_k (s).
    pub t: f64,
    /// Disturbances w(t_k) (N).
    pub w: &'a [f64],
    /// Sensor readings as the controller saw them (with noise).
    pub y: &'a [f64],
    /// Forces applied over the coming step (N), after saturation and noise.
    pub u: &'a [f64],
    /// Plant modal state [eta; eta'] at t_k (2N).
    pub x: &'a [f64],
    /// Observer estimate used for u (2 m_o; empty without an observer).
    pub x_hat: &'a [f64],
    /// The extra output rows at t_k.
    pub extra: &'a [f64],
}

/// Receives the samples of a run (streaming: memory stays bounded).
pub trait Sink {
    /// One sample.
    fn record(&mut self, sample: &Sample<'_>);
}

/// Discards everything (for timing).
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl Sink for NullSink {
    fn record(&mut self, _: &Sample<'_>) {}
}

/// Keeps every sample handed to it, channel-interleaved (row k of each
/// field is sample k).
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// Times (s).
    pub t: Vec<f64>,
    /// Disturbances, `n_w` per sample.
    pub w: Vec<f64>,
    /// Sensor readings, `n_y` per sample.
    pub y: Vec<f64>,
    /// Forces, `n_u` per sample.
    pub u: Vec<f64>,
    /// Plant states, 2N per sample.
    pub x: Vec<f64>,
    /// Observer estimates, 2 m_o per sample.
    pub x_hat: Vec<f64>,
    /// Extra outputs, one per row per sample.
    pub extra: Vec<f64>,
}

impl Sink for Recorder {
    fn record(&mut self, s: &Sample<'_>) {
        self.t.push(s.t);
        self.w.extend_from_slice(s.w);
        self.y.extend_from_slice(s.y);
        self.u.extend_from_slice(s.u);
        self.x.extend_from_slice(s.x);
        self.x_hat.extend_from_slice(s.x_hat);
        self.extra.extend_from_slice(s.extra);
    }
}

impl Recorder {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    fn column(data: &[f64], n: usize, j: usize) -> Vec<f64> {
        if n == 0 {
            return Vec::new();
        }
        data.chunks_exact(n).map(|r| r[j]).collect()
    }

    /// Time history of sensor j.
    pub fn sensor(&self, j: usize) -> Vec<f64> {
        Self::column(&self.y, self.y.len() / self.len().max(1), j)
    }

    /// Time history of actuator j.
    pub fn force(&self, j: usize) -> Vec<f64> {
        Self::column(&self.u, self.u.len() / self.len().max(1), j)
    }

    /// Time history of plant state entry j.
    pub fn state(&self, j: usize) -> Vec<f64> {
        Self::column(&self.x, self.x.len() / self.len().max(1), j)
    }

    /// Time history of observer state entry j.
    pub fn estimate(&self, j: usize) -> Vec<f64> {
        Self::column(&self.x_hat, self.x_hat.len() / self.len().max(1), j)
    }

    /// Time history of extra output row j.
    pub fn output(&self, j: usize) -> Vec<f64> {
        Self::column(&self.extra, self.extra.len() / self.len().max(1), j)
    }
}

/// The continuous-time control law inside the derivative.
enum Law {
    /// u = u_hold (open loop or a discrete controller's held force).
    Hold,
    /// u = sat(-K x[pos]).
    TrueState { pos: Vec<usize>, k: Vec<f64> },
    /// u = sat(-K x_hat), with the observer.
    Observer { k: Vec<f64> },
}

struct ObserverPart {
    dynamics: ModalDynamics,
    sensors: OutputMap,
    /// (2 m_o, n_y) row-major.
    l: Vec<f64>,
}

/// The right-hand side of the loop, with all scratch.
struct Loop<'s> {
    plant: ModalDynamics,
    sensors: OutputMap,
    observer: Option<ObserverPart>,
    law: Law,
    signals: &'s [Signal],
    limits: Option<(Vec<f64>, Vec<f64>)>,
    n_x: usize,
    /// Held part of the force: the discrete command, or zero.
    u_hold: Vec<f64>,
    /// Held actuator noise.
    u_noise: Vec<f64>,
    /// Held sensor noise.
    y_noise: Vec<f64>,
    // Scratch.
    w: Vec<f64>,
    /// The time `w` was evaluated at (NaN: never).
    w_time: f64,
    u_cmd: Vec<f64>,
    u_app: Vec<f64>,
    y: Vec<f64>,
    y_hat: Vec<f64>,
}

impl Loop<'_> {
    fn eval_w(&mut self, t: f64) {
        // Stages at the same time (RK4's two midpoints) share one evaluation.
        if t.to_bits() == self.w_time.to_bits() {
            return;
        }
        self.w_time = t;
        for (w, s) in self.w.iter_mut().zip(self.signals) {
            *w = s.value(t);
        }
    }

    /// Commanded force from the state z = [x; x_hat], then the applied one.
    fn forces(&mut self, z: &[f64]) {
        let nu = self.u_cmd.len();
        match &self.law {
            Law::Hold => self.u_cmd.copy_from_slice(&self.u_hold),
            Law::TrueState { pos, k } => {
                let no = pos.len();
                for i in 0..nu {
                    let mut acc = 0.0;
                    for (kk, &p) in k[i * no..(i + 1) * no].iter().zip(pos) {
                        acc -= kk * z[p];
                    }
                    self.u_cmd[i] = acc;
                }
            }
            Law::Observer { k } => {
                let xh = &z[self.n_x..];
                let no = xh.len();
                for i in 0..nu {
                    let mut acc = 0.0;
                    for (kk, x) in k[i * no..(i + 1) * no].iter().zip(xh) {
                        acc -= kk * x;
                    }
                    self.u_cmd[i] = acc;
                }
            }
        }
        if !matches!(self.law, Law::Hold) {
            if let Some((lo, hi)) = &self.limits {
                for ((u, l), h) in self.u_cmd.iter_mut().zip(lo).zip(hi) {
                    *u = u.clamp(*l, *h);
                }
            }
        }
        for ((a, c), n) in self.u_app.iter_mut().zip(&self.u_cmd).zip(&self.u_noise) {
            *a = c + n;
        }
    }
}

impl OdeSystem for Loop<'_> {
    fn derivative(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        self.eval_w(t);
        self.forces(z);
        let n = self.n_x;
        let (x, xh) = z.split_at(n);
        let (dx, dxh) = dz.split_at_mut(n);
        self.plant.derivative(x, &self.u_app, &self.w, dx);
        if let Some(obs) = &self.observer {
            self.sensors.eval(x, dx, &mut self.y);
            for (y, e) in self.y.iter_mut().zip(&self.y_noise) {
                *y += e;
            }
            obs.dynamics.derivative(xh, &self.u_cmd, &[], dxh);
            obs.sensors.eval(xh, dxh, &mut self.y_hat);
            let ny = self.y.len();
            for (i, d) in dxh.iter_mut().enumerate() {
                let mut acc = 0.0;
                for j in 0..ny {
                    acc += obs.l[i * ny + j] * (self.y[j] - self.y_hat[j]);
                }
                *d += acc;
            }
        }
    }
}

fn flat(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

fn shape(arg: &'static str, m: &Mat<f64>, rows: usize, cols: usize) -> Result<(), SimError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ArgumentError::shape(arg, (rows, cols), (m.nrows(), m.ncols())).into());
    }
    Ok(())
}

/// Runs the closed loop of `plant` (every modelled mode) under `control`,
/// handing samples to `sink`. Extra physical outputs are `extra` rows.
/// Deterministic: the same arguments give the same samples to the bit.
///
/// # Examples
///
/// A 1 N step at the disturbance of the thesis beam (plant as in
/// [`ModalPlant::new`], here 5 % damping), 3 s in steps of 0.1 ms with the
/// exact integrator: the sensor settles on the static deflection
/// sum_r phi_s,r phi_w,r / omega_r^2.
///
/// ```
/// use modal_core::model::Dof;
/// use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// use modal_core::sim::{simulate, Control, Integrator, Recorder, Scenario, Signal, SimOptions};
/// use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
///
/// let opts = AnalyticBeamOptions { damping: 0.05, ..Default::default() };
/// let beam = simply_supported_beam(&Beam::THESIS, &opts)?;
/// let plant = ModalPlant::new(&beam, &PlantSpec {
///     modes: None,
///     actuators: &[],
///     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
///     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// })?;
/// let step = [Signal::Step { amplitude: 1.0, t0: 0.0 }];
/// let scenario = Scenario { disturbances: &step, ..Default::default() };
/// let mut rec = Recorder::default();
/// simulate(&plant, &[], &scenario, &SimOptions::new(1e-4, 30_000, Integrator::Exact), Control::Open, &mut rec)?;
///
/// let (phi_s, phi_w) = (beam.mode_shape(10, Dof::Y)?, beam.mode_shape(6, Dof::Y)?);
/// let stat: f64 = (0..6).map(|r| phi_s[r] * phi_w[r] / beam.omega()[r].powi(2)).sum();
/// let last = *rec.y.last().unwrap();
/// assert_eq!(rec.t.len(), 30_000);
/// assert!((last / stat - 1.0).abs() < 1e-3, "{last} vs {stat}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate(
    plant: &ModalPlant,
    extra: &[OutputRow],
    scenario: &Scenario<'_>,
    options: &SimOptions,
    control: Control<'_>,
    sink: &mut dyn Sink,
) -> Result<(), SimError> {
    let m = plant.n_modes();
    let n = 2 * m;
    let (nu, ny, nw) = (
        plant.actuator_names().len(),
        plant.sensor_names().len(),
        plant.disturbance_names().len(),
    );
    let dt = options.dt;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ArgumentError::out_of_range("dt", dt, "finite and > 0").into());
    }
    if options.decimation == 0 {
        return Err(ArgumentError::out_of_range("decimation", 0, ">= 1").into());
    }
    if scenario.disturbances.len() != nw && !scenario.disturbances.is_empty() {
        return Err(ArgumentError::Shape {
            arg: "disturbances".into(),
            expected: format!("{nw} (one per disturbance) or none"),
            found: scenario.disturbances.len().to_string(),
        }
        .into());
    }
    for r in extra {
        if r.shape.len() != m {
            return Err(ArgumentError::Shape {
                arg: "outputs".into(),
                expected: format!("{m} mode-shape values"),
                found: r.shape.len().to_string(),
            }
            .into());
        }
    }
    let zero_signals: Vec<Signal>;
    let signals = if scenario.disturbances.is_empty() {
        zero_signals = vec![Signal::Zero; nw];
        &zero_signals[..]
    } else {
        scenario.disturbances
    };
    if let Some((lo, hi)) = &options.limits {
        if lo.len() != nu || hi.len() != nu {
            return Err(ArgumentError::length("limits", nu, lo.len().max(hi.len())).into());
        }
    }
    let mut discrete: Option<(&mut dyn ControllerStep<f64>, usize)> = None;
    let (law, observer) = match control {
        Control::Open => (Law::Hold, None),
        Control::StateFeedback { modes, k } => {
            let (sub, _) = plant.split(modes)?;
            shape("K", k, nu, 2 * sub.n_modes())?;
            let idx: Vec<usize> = modes
                .iter()
                .map(|md| plant.mode_numbers().iter().position(|x| x == md).unwrap_or(0))
                .collect();
            let pos = idx.iter().copied().chain(idx.iter().map(|i| i + m)).collect();
            (Law::TrueState { pos, k: flat(k) }, None)
        }
        Control::Observer { modes, k, l } => {
            let (sub, _) = plant.split(modes)?;
            let no = 2 * sub.n_modes();
            shape("K", k, nu, no)?;
            shape("L", l, no, ny)?;
            (
                Law::Observer { k: flat(k) },
                Some(ObserverPart {
                    dynamics: ModalDynamics::new(&sub),
                    sensors: OutputMap::sensors(&sub),
                    l: flat(l),
                }),
            )
        }
        Control::Discrete { controller, substeps } => {
            if substeps == 0 {
                return Err(ArgumentError::out_of_range("substeps", 0, ">= 1").into());
            }
            if controller.n_inputs() != ny || controller.n_outputs() != nu {
                return Err(ArgumentError::Shape {
                    arg: "controller".into(),
                    expected: format!("{ny} inputs, {nu} outputs"),
                    found: format!("{} inputs, {} outputs", controller.n_inputs(), controller.n_outputs()),
                }
                .into());
            }
            discrete = Some((controller, substeps));
            (Law::Hold, None)
        }
    };
    if options.integrator == Integrator::Exact && !matches!(law, Law::Hold) {
        return Err(SimError::Unsupported {
            arg: "integrator".into(),
            reason: "the exact integrator needs held forces: use it open loop or with a discrete controller".into(),
        });
    }
    let n_obs = observer.as_ref().map_or(0, |o| 2 * o.dynamics.n_modes());
    let n_xhat = match &discrete {
        Some((c, _)) => c.n_states(),
        None => n_obs,
    };
    let mut z = vec![0.0; n + n_obs];
    if let Some(x0) = scenario.x0 {
        if x0.len() != n {
            return Err(ArgumentError::length("x0", n, x0.len()).into());
        }
        z[..n].copy_from_slice(x0);
    }
    if let Some(xh0) = scenario.x_hat0 {
        if xh0.len() != n_obs {
            return Err(ArgumentError::length("x_hat0", n_obs, xh0.len()).into());
        }
        z[n..].copy_from_slice(xh0);
    }
    let mut lp = Loop {
        plant: ModalDynamics::new(plant),
        sensors: OutputMap::sensors(plant),
        observer,
        law,
        signals,
        limits: options.limits.clone(),
        n_x: n,
        u_hold: vec![0.0; nu],
        u_noise: vec![0.0; nu],
        y_noise: vec![0.0; ny],
        w: vec![0.0; nw],
        w_time: f64::NAN,
        u_cmd: vec![0.0; nu],
        u_app: vec![0.0; nu],
        y: vec![0.0; ny],
        y_hat: vec![0.0; ny],
    };
    let extra_map = OutputMap::new(m, extra.iter().map(|r| (r.quantity, r.shape.clone())));
    let mut extra_out = vec![0.0; extra.len()];
    let mut x_hat_rec = vec![0.0; n_xhat];
    let mut dz = vec![0.0; n + n_obs];
    // Impulses: the step at which each kicks, and its velocity jump.
    let kicks: Vec<(usize, usize, f64)> = signals
        .iter()
        .enumerate()
        .filter_map(|(j, s)| {
            s.impulse()
                .map(|(t0, a)| (j, (t0 / dt - 1e-9).ceil().max(0.0) as usize, a))
        })
        .collect();
    let need_dx = lp.sensors.needs_derivative() || extra_map.needs_derivative();
    let mut rk = match options.integrator {
        Integrator::RungeKutta(method) => Some(RungeKutta::new(method, n + n_obs)),
        Integrator::Exact => None,
    };
    let modes_exact: Vec<ModeTransition> = if rk.is_none() {
        plant
            .omega()
            .iter()
            .zip(plant.damping())
            .map(|(&w, &zt)| ModeTransition::new(w, zt, dt))
            .collect()
    } else {
        Vec::new()
    };
    let mut w_next = vec![0.0; nw];
    let mut sample_index = 0u64;
    for k in 0..options.n_steps {
        if crate::cancel::requested(k) {
            break;
        }
        let t = k as f64 * dt;
        for &(j, ks, area) in &kicks {
            if ks == k {
                for r in 0..m {
                    z[m + r] += lp.plant.b_w[r * nw + j] * area;
                }
            }
        }
        lp.eval_w(t);
        let record = k % options.decimation == 0;
        let control_sample = match &discrete {
            Some((_, sub)) => k % *sub == 0,
            None => true,
        };
        if let Some((ctrl, _)) = discrete.as_mut() {
            if control_sample {
                // y_k with the force still in effect (u_(k-1)).
                if lp.sensors.needs_derivative() {
                    lp.plant.derivative(&z[..n], &lp.u_app, &lp.w, &mut dz[..n]);
                }
                lp.sensors.eval(&z[..n], &dz[..n], &mut lp.y);
                if let Some(noise) = &options.sensor_noise {
                    noise.add(sample_index, &mut lp.y);
                }
                x_hat_rec.copy_from_slice(ctrl.estimate());
                ctrl.step(&lp.y, &mut lp.u_hold);
                lp.u_noise.iter_mut().for_each(|v| *v = 0.0);
                if let Some(noise) = &options.actuator_noise {
                    noise.add(sample_index, &mut lp.u_noise);
                }
                for ((a, c), e) in lp.u_app.iter_mut().zip(&lp.u_hold).zip(&lp.u_noise) {
                    *a = c + e;
                }
                lp.u_cmd.copy_from_slice(&lp.u_hold);
                sample_index += 1;
            }
        } else {
            lp.y_noise.iter_mut().for_each(|v| *v = 0.0);
            if let Some(noise) = &options.sensor_noise {
                noise.add(k as u64, &mut lp.y_noise);
            }
            lp.u_noise.iter_mut().for_each(|v| *v = 0.0);
            if let Some(noise) = &options.actuator_noise {
                noise.add(k as u64, &mut lp.u_noise);
            }
        }
        if record {
            if discrete.is_none() {
                // Outputs at t_k under the continuous law.
                lp.derivative(t, &z, &mut dz);
                if lp.observer.is_none() {
                    lp.sensors.eval(&z[..n], &dz[..n], &mut lp.y);
                    for (y, e) in lp.y.iter_mut().zip(&lp.y_noise) {
                        *y += e;
                    }
                }
                x_hat_rec.copy_from_slice(&z[n..]);
            } else if need_dx {
                lp.plant.derivative(&z[..n], &lp.u_app, &lp.w, &mut dz[..n]);
            }
            extra_map.eval(&z[..n], &dz[..n], &mut extra_out);
            sink.record(&Sample {
                step: k,
                t,
                w: &lp.w,
                y: &lp.y,
                u: &lp.u_app,
                x: &z[..n],
                x_hat: &x_hat_rec,
                extra: &extra_out,
            });
        }
        match rk.as_mut() {
            Some(rk) => rk.step(&mut lp, t, dt, &mut z),
            None => {
                // Exact: u held, w first-order hold between t_k and t_(k+1).
                let t1 = (k + 1) as f64 * dt;
                for (wn, s) in w_next.iter_mut().zip(signals) {
                    *wn = s.value(t1);
                }
                let (eta, vel) = z.split_at_mut(m);
                for r in 0..m {
                    let tr = &modes_exact[r];
                    let fu = lp.plant.modal_force(r, &lp.u_app, &[]);
                    let fw0 = lp.plant.modal_force(r, &[], &lp.w);
                    let fw1 = lp.plant.modal_force(r, &[], &w_next);
                    let f = fu + fw0;
                    let df = fw1 - fw0;
                    let (e, v) = (eta[r], vel[r]);
                    eta[r] = tr.phi[0] * e + tr.phi[1] * v + tr.gamma[0] * f + tr.gamma2[0] * df;
                    vel[r] = tr.phi[2] * e + tr.phi[3] * v + tr.gamma[1] * f + tr.gamma2[1] * df;
                }
            }
        }
    }
    Ok(())
}
