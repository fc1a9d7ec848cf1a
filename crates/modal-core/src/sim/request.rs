//! One run request: everything a time simulation is asked for, checked in
//! one place, so that the Python package and the CLI (which only convert
//! their arguments into a [`RunRequest`]) validate, broadcast, seed and
//! choose the stepper the same way.
//!
//! What the request decides:
//! - the step count of a [`Length`] (refused, naming the argument, when it
//!   is zero, not finite or does not fit the machine);
//! - scalar-or-per-channel noise levels and force limits, broadcast to every
//!   channel;
//! - the noise seeds: sensor noise draws from `seed`, actuator noise from
//!   `seed ^ ACTUATOR_SEED_SALT`, so one seed gives independent streams;
//! - the stepper: a continuous linear loop (true-state feedback or a
//!   continuous observer) with [`Integrator::Exact`] is stepped exactly in
//!   its eigenbasis ([`simulate_outputs_into`]);
//!   everything else through [`simulate`];
//! - which combinations cannot be: a digital prefilter without a sampled
//!   controller, force limits on a sampled controller (it applies its own),
//!   noise, limits or extra outputs on the exact continuous loop.
//!
//! # Examples
//!
//! A 1 N step on the thesis beam, open loop, 0.5 s at 0.1 ms with RK4:
//!
//! ```
//! use modal_core::model::Dof;
//! use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
//! use modal_core::sim::{Length, RunRequest, Signal};
//! use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
//!
//! let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
//! let plant = ModalPlant::new(&beam, &PlantSpec {
//!     modes: None,
//!     actuators: &[],
//!     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
//!     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
//! })?;
//! let step = [Signal::Step { amplitude: 1.0, t0: 0.0 }];
//! let mut request = RunRequest::new(1e-4, Length::DurationS(0.5));
//! request.disturbances = &step;
//! request.solver = "rk4".parse()?;
//! let rec = request.run(&plant)?;
//! assert_eq!(rec.len(), 5001); // t_k = k dt_s <= 0.5 s
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::closed_loop_sim::{simulate, Control, Integrator, OutputRow, Recorder, Sample, Scenario, SimOptions, Sink};
use super::eigen::{simulate_outputs_into, Channels};
use super::prefilter::PrefilteredController;
use super::signals::{Noise, Signal};
use super::SimError;
use crate::analysis::closed_loop::closed_loop;
use crate::error::{ArgName, ArgumentError};
use crate::plant::{widen_gain, ModalPlant};
use crate::runtime::ControllerStep;
use faer::{c64, Mat};

/// XOR-ed into the request's seed for the actuator noise.
pub const ACTUATOR_SEED_SALT: u64 = 0x0005_eed0_fac7;

/// How long a run is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// `n` steps, t_k = k dt_s for k = 0 .. n - 1 (argument `n_steps`).
    Steps(usize),
    /// Every t_k = k dt_s <= the duration (s): floor(duration_s / dt_s) + 1
    /// steps, with 1e-9 steps of slack for rounding (argument `duration_s`).
    DurationS(f64),
}

impl Length {
    /// The number of steps at `dt_s` (s), >= 1.
    pub fn n_steps(self, dt_s: f64) -> Result<usize, SimError> {
        check_dt(dt_s)?;
        let n = match self {
            Self::Steps(n) => n,
            Self::DurationS(d) => {
                let steps = d / dt_s + 1e-9;
                // 2^52 steps: beyond it the step count is not exact in f64.
                if !(d.is_finite() && d >= 0.0 && steps < 4.5e15) {
                    return Err(ArgumentError::out_of_range(
                        "duration_s",
                        d,
                        format!("finite, >= 0 and < 4.5e15 steps of dt_s = {dt_s} s"),
                    )
                    .into());
                }
                steps.floor() as usize + 1
            }
        };
        if n == 0 {
            return Err(ArgumentError::out_of_range("n_steps", 0, ">= 1").into());
        }
        Ok(n)
    }
}

/// The controller of a run.
pub enum Controller<'a> {
    /// No control (u = 0).
    Open,
    /// u = -K x on the true modal states of `modes` (reference runs).
    StateFeedback {
        /// Controlled modes (mode numbers).
        modes: &'a [u32],
        /// (n_u, 2 m) gain on [eta; eta'] of `modes`.
        k: &'a Mat<f64>,
    },
    /// u = -K x_hat with a continuous observer on `observer_modes` (which
    /// hold every controlled mode), integrated with the plant; K acts on
    /// the estimates of the controlled modes only.
    Observer {
        /// Controlled modes (mode numbers).
        modes: &'a [u32],
        /// (n_u, 2 m) gain on [eta; eta'] of `modes`.
        k: &'a Mat<f64>,
        /// Observer modes (mode numbers), a superset of `modes`.
        observer_modes: &'a [u32],
        /// (2 m_o, n_y) observer gain.
        l: &'a Mat<f64>,
    },
    /// A discrete controller (the object that runs on the rig) sampled
    /// every `sample_time_s`, its force held, with an optional digital
    /// prefilter on every sensor at its rate. It starts from its own
    /// estimate and applies its own force limits.
    Sampled {
        /// The controller; advanced by the run.
        controller: &'a mut dyn ControllerStep<f64>,
        /// Sample time (s): an integer multiple of the request's dt_s.
        sample_time_s: f64,
        /// Second-order sections [b0, b1, b2, a0, a1, a2] (argument
        /// `prefilter`), finite, a0 != 0.
        prefilter: Option<&'a [[f64; 6]]>,
    },
}

/// A simulation request: [`RunRequest::new`] gives every default, the
/// fields say what else to do.
pub struct RunRequest<'a> {
    /// Integration step (s), finite and > 0.
    pub dt_s: f64,
    /// Number of steps or duration.
    pub length: Length,
    /// How the plant is advanced (default RK4; parse a name with `str::parse`).
    pub solver: Integrator,
    /// The controller (default open loop).
    pub controller: Controller<'a>,
    /// One signal per plant disturbance (N); empty: none.
    pub disturbances: &'a [Signal],
    /// Initial plant state [eta; eta'] (2N); zero when `None`.
    pub x0: Option<&'a [f64]>,
    /// Initial continuous-observer estimate (2 m_o); zero when `None`.
    pub x_hat0: Option<&'a [f64]>,
    /// Record every `decimation`-th step (>= 1).
    pub decimation: usize,
    /// Sensor noise standard deviations (sensor units): one for every
    /// sensor or one each.
    pub sensor_noise: Option<&'a [f64]>,
    /// Actuator noise standard deviations (N): one for every actuator or one each.
    pub actuator_noise_n: Option<&'a [f64]>,
    /// Seed of the noise streams.
    pub seed: u64,
    /// Lower force limits (N) of a continuous controller: one for every
    /// actuator or one each; default -`u_max_n`.
    pub u_min_n: Option<&'a [f64]>,
    /// Upper force limits (N): one for every actuator or one each; default +inf.
    pub u_max_n: Option<&'a [f64]>,
    /// Extra physical outputs.
    pub outputs: &'a [OutputRow],
    /// Record the plant states and estimates (memory of long runs).
    pub keep_states: bool,
}

impl<'a> RunRequest<'a> {
    /// An open-loop RK4 run of `length` at steps of `dt_s` (s): no
    /// disturbances, zero initial state, every step recorded with states,
    /// no noise, no limits, no extra outputs, seed 0.
    pub fn new(dt_s: f64, length: Length) -> Self {
        Self {
            dt_s,
            length,
            solver: Integrator::RungeKutta(super::Method::Rk4),
            controller: Controller::Open,
            disturbances: &[],
            x0: None,
            x_hat0: None,
            decimation: 1,
            sensor_noise: None,
            actuator_noise_n: None,
            seed: 0,
            u_min_n: None,
            u_max_n: None,
            outputs: &[],
            keep_states: true,
        }
    }

    /// Refuses a record of `n_rec` samples whose memory is over the limit
    /// ([`crate::memory`]), before anything is allocated: per sample the
    /// time, disturbances, sensors, forces and extra outputs, and with
    /// `keep_states` the plant states and the largest estimate (twice that
    /// on the exact stepper, which splits its rows into columns).
    fn check_memory(&self, plant: &ModalPlant, n_rec: usize) -> Result<(), SimError> {
        let n_obs = match &self.controller {
            Controller::Observer { observer_modes, .. } => 2 * observer_modes.len(),
            _ => 0,
        };
        let mut per_sample = 1
            + plant.disturbance_names().len()
            + plant.sensor_names().len()
            + plant.actuator_names().len()
            + self.outputs.len();
        if self.keep_states {
            per_sample += plant.n_states() + n_obs.max(plant.n_states());
        }
        // The exact stepper fills row-major rows, then splits them into columns.
        let exact_loop = self.solver == Integrator::Exact
            && matches!(
                self.controller,
                Controller::StateFeedback { .. } | Controller::Observer { .. }
            );
        if exact_loop {
            per_sample *= 2;
        }
        let arg = match self.length {
            Length::Steps(_) => "n_steps",
            Length::DurationS(_) => "duration_s",
        };
        let hint = if self.keep_states {
            "record fewer samples with decimation, or drop the states with keep_states=False"
        } else {
            "record fewer samples with decimation"
        };
        crate::memory::check(arg, n_rec as u128, "recorded samples", 8 * per_sample as u128, hint)?;
        Ok(())
    }

    /// Checks the request against `plant` and runs it. The record holds
    /// ceil(n_steps / decimation) samples; `x` and `x_hat` are empty
    /// without `keep_states`, `extra` holds the `outputs`.
    pub fn run(self, plant: &ModalPlant) -> Result<Recorder, SimError> {
        let (nu, ny) = (plant.actuator_names().len(), plant.sensor_names().len());
        let mut options = SimOptions::new(self.dt_s, self.length.n_steps(self.dt_s)?, self.solver);
        if self.decimation == 0 {
            return Err(ArgumentError::out_of_range("decimation", 0, ">= 1").into());
        }
        options.decimation = self.decimation;
        for (arg, v) in [("x0", self.x0), ("x_hat0", self.x_hat0)] {
            if v.is_some_and(|v| v.iter().any(|x| !x.is_finite())) {
                return Err(ArgumentError::non_finite(arg).into());
            }
        }
        if let Some(x0) = self.x0 {
            if x0.len() != plant.n_states() {
                return Err(ArgumentError::length("x0", plant.n_states(), x0.len()).into());
            }
        }
        options.sensor_noise = noise("sensor_noise", self.sensor_noise, ny, self.seed)?;
        options.actuator_noise = noise(
            "actuator_noise_n",
            self.actuator_noise_n,
            nu,
            self.seed ^ ACTUATOR_SEED_SALT,
        )?;
        options.limits = limits(self.u_min_n, self.u_max_n, nu)?;
        let scenario = Scenario {
            disturbances: self.disturbances,
            x0: self.x0,
            x_hat0: self.x_hat0,
        };
        let n_rec = options.n_steps.div_ceil(options.decimation);
        self.check_memory(plant, n_rec)?;
        let mut keep = Keep::new(self.keep_states, n_rec);
        let widened;
        let control = match self.controller {
            Controller::Open => Control::Open,
            Controller::StateFeedback { modes, k } => Control::StateFeedback { modes, k },
            Controller::Observer {
                modes,
                k,
                observer_modes,
                l,
            } => {
                let k = if modes == observer_modes {
                    k
                } else {
                    if let Some(m) = modes.iter().find(|m| !observer_modes.contains(m)) {
                        return Err(unsupported(
                            "observer",
                            &format!(
                                "its modes {observer_modes:?} must include every controlled mode; mode {m} is missing"
                            ),
                        ));
                    }
                    let shape = ArgumentError::shape("k", (k.nrows(), 2 * modes.len()), (k.nrows(), k.ncols()));
                    widened = widen_gain(k, modes, observer_modes).ok_or(shape)?;
                    &widened
                };
                Control::Observer {
                    modes: observer_modes,
                    k,
                    l,
                }
            }
            Controller::Sampled {
                controller,
                sample_time_s,
                prefilter,
            } => {
                let substeps = substeps(sample_time_s, self.dt_s)?;
                // The solver integrates the plant alone, its force held.
                check_step(self.solver, self.dt_s, &plant.poles())?;
                if options.limits.is_some() {
                    return Err(unsupported(
                        "u_min_n, u_max_n",
                        "a sampled controller applies its own limits",
                    ));
                }
                if self.x_hat0.is_some() {
                    return Err(unsupported(
                        "x_hat0",
                        "a sampled controller starts from its own estimate",
                    ));
                }
                let Some(rows) = prefilter else {
                    simulate(
                        plant,
                        self.outputs,
                        &scenario,
                        &options,
                        Control::Discrete { controller, substeps },
                        &mut keep,
                    )?;
                    return finite(keep.rec, plant);
                };
                check_sections(rows)?;
                let mut filtered = PrefilteredController::from_rows(controller, rows);
                let control = Control::Discrete {
                    controller: &mut filtered,
                    substeps,
                };
                simulate(plant, self.outputs, &scenario, &options, control, &mut keep)?;
                return finite(keep.rec, plant);
            }
        };
        if matches!(control, Control::Open) || self.solver != Integrator::Exact {
            check_step(self.solver, self.dt_s, &loop_poles(plant, &control)?)?;
            simulate(plant, self.outputs, &scenario, &options, control, &mut keep)?;
            return finite(keep.rec, plant);
        }
        for (given, arg) in [
            (options.sensor_noise.is_some(), "sensor_noise"),
            (options.actuator_noise.is_some(), "actuator_noise_n"),
            (options.limits.is_some(), "u_min_n, u_max_n"),
            (!self.outputs.is_empty(), "outputs"),
        ] {
            if given {
                return Err(unsupported(
                    arg,
                    "solver \"exact\" steps a continuous loop as one LTI system (no noise, limits or extra \
                     outputs); use a Runge-Kutta solver",
                ));
            }
        }
        finite(
            exact_loop(plant, &scenario, &options, control, self.keep_states)?,
            plant,
        )
    }
}

/// The refusal of a prefilter on anything but a sampled controller, for
/// front ends that take the prefilter apart from the controller.
pub fn prefilter_needs_sampled() -> SimError {
    unsupported(
        "prefilter",
        "digital sections need a sampled controller (they run at its rate); the continuous loop with an \
         analog filter is analysis::filters::closed_loop_filtered",
    )
}

/// A continuous linear loop stepped exactly in its eigenbasis: the same
/// record as the Runge-Kutta path, without extra outputs.
fn exact_loop(
    p: &ModalPlant,
    scenario: &Scenario<'_>,
    opts: &SimOptions,
    control: Control<'_>,
    keep_states: bool,
) -> Result<Recorder, SimError> {
    let (ny, nu, nw, n) = (
        p.sensor_names().len(),
        p.actuator_names().len(),
        p.disturbance_names().len(),
        p.n_states(),
    );
    let n_obs = match &control {
        Control::Observer { modes, .. } => 2 * modes.len(),
        _ => 0,
    };
    let n_rec = opts.n_steps.div_ceil(opts.decimation);
    let width = ny + nu + if keep_states { n + n_obs } else { 0 };
    let mut rows = vec![0.0; n_rec * width];
    let mut w = vec![0.0; n_rec * nw];
    let channels = Channels {
        forces: true,
        states: keep_states,
    };
    simulate_outputs_into(p, scenario, opts, control, channels, &mut rows, &mut w)?;
    // Columns by iterator (a copy call per 1-value row costs more than the copy).
    let cols = |from: usize, to: usize| -> Vec<f64> {
        rows.chunks_exact(width.max(1))
            .flat_map(|r| r[from..to].iter().copied())
            .collect()
    };
    let (x, x_hat) = match keep_states {
        true => (cols(ny + nu, ny + nu + n), cols(ny + nu + n, width)),
        false => (Vec::new(), Vec::new()),
    };
    Ok(Recorder {
        t: (0..n_rec).map(|r| (r * opts.decimation) as f64 * opts.dt).collect(),
        w,
        y: cols(0, ny),
        u: cols(ny, ny + nu),
        x,
        x_hat,
        extra: Vec::new(),
    })
}

/// The poles of the continuous loop a Runge-Kutta solver integrates (1/s):
/// the plant's in open loop, the closed loop's (observer included) otherwise.
fn loop_poles(plant: &ModalPlant, control: &Control<'_>) -> Result<Vec<c64>, SimError> {
    let cl = match *control {
        Control::StateFeedback { modes, k } => closed_loop(plant, modes, k, None)?,
        Control::Observer { modes, k, l } => closed_loop(plant, modes, k, Some(l))?,
        _ => return Ok(plant.poles()),
    };
    Ok(cl.eigenvalues)
}

/// Refuses a Runge-Kutta step past the solver's stability limit on `poles`.
fn check_step(solver: Integrator, dt_s: f64, poles: &[c64]) -> Result<(), SimError> {
    match solver {
        Integrator::RungeKutta(method) => method.check_step(dt_s, poles, "solver \"exact\" (no step limit)"),
        Integrator::Exact => Ok(()),
    }
}

/// The record, or [`SimError::Overflow`] at its first non-finite sample.
fn finite(rec: Recorder, plant: &ModalPlant) -> Result<Recorder, SimError> {
    let (ny, nu) = (plant.sensor_names().len(), plant.actuator_names().len());
    let bad = |v: &[f64], width: usize| {
        v.iter()
            .position(|x| !x.is_finite())
            .map(|i| (i / width.max(1), i % width.max(1)))
    };
    let y = bad(&rec.y, ny).map(|(k, j)| (k, format!("sensor {:?}", plant.sensor_names()[j]), rec.y[k * ny + j]));
    let u = bad(&rec.u, nu).map(|(k, j)| {
        (
            k,
            format!("actuator {:?}", plant.actuator_names()[j]),
            rec.u[k * nu + j],
        )
    });
    // The earlier of the two; a sensor first at a tie.
    let found = match (y, u) {
        (Some(y), Some(u)) => Some(if u.0 < y.0 { u } else { y }),
        (y, u) => y.or(u),
    };
    match found {
        None => Ok(rec),
        Some((k, channel, v)) => Err(SimError::Overflow {
            t_s: rec.t[k],
            channel,
            value: v.to_string(),
        }),
    }
}

/// Keeps the samples, states only when asked.
struct Keep {
    states: bool,
    rec: Recorder,
}

impl Keep {
    fn new(states: bool, n_rec: usize) -> Self {
        Self {
            states,
            rec: Recorder {
                t: Vec::with_capacity(n_rec),
                ..Default::default()
            },
        }
    }
}

impl Sink for Keep {
    fn record(&mut self, s: &Sample<'_>) {
        let r = &mut self.rec;
        r.t.push(s.t);
        r.w.extend_from_slice(s.w);
        r.y.extend_from_slice(s.y);
        r.u.extend_from_slice(s.u);
        r.extra.extend_from_slice(s.extra);
        if self.states {
            r.x.extend_from_slice(s.x);
            r.x_hat.extend_from_slice(s.x_hat);
        }
    }
}

pub(super) fn check_dt(dt_s: f64) -> Result<(), SimError> {
    if dt_s.is_finite() && dt_s > 0.0 {
        return Ok(());
    }
    Err(ArgumentError::out_of_range("dt_s", dt_s, "finite and > 0").into())
}

/// Integration steps per controller sample: `sample_time_s / dt_s`, an integer >= 1.
fn substeps(sample_time_s: f64, dt_s: f64) -> Result<usize, SimError> {
    let ratio = sample_time_s / dt_s;
    let n = ratio.round();
    if !(n >= 1.0 && (ratio - n).abs() <= 1e-9 * ratio) {
        return Err(ArgumentError::out_of_range(
            "dt_s",
            dt_s,
            format!("the controller's sample time {sample_time_s} s divided by an integer"),
        )
        .into());
    }
    Ok(n as usize)
}

/// `v` with one value for every one of `n` channels, or one each.
fn per_channel(arg: &'static str, v: &[f64], n: usize) -> Result<Vec<f64>, SimError> {
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        m if m == n => Ok(v.to_vec()),
        m => Err(ArgumentError::Shape {
            arg: arg.into(),
            expected: format!("a scalar or length {n}"),
            found: format!("length {m}"),
        }
        .into()),
    }
}

fn noise(arg: &'static str, std: Option<&[f64]>, n: usize, seed: u64) -> Result<Option<Noise>, SimError> {
    let Some(std) = std else { return Ok(None) };
    let std = per_channel(arg, std, n)?;
    if let Some(s) = std.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
        return Err(ArgumentError::out_of_range(arg, s, "standard deviations finite and >= 0").into());
    }
    Ok(Some(Noise { std, seed }))
}

/// Force limits (u_min, u_max) per actuator (N).
type Limits = (Vec<f64>, Vec<f64>);

/// The limits of the request, or `None` when neither side is given.
fn limits(lo: Option<&[f64]>, hi: Option<&[f64]>, nu: usize) -> Result<Option<Limits>, SimError> {
    if lo.is_none() && hi.is_none() {
        return Ok(None);
    }
    for (arg, v) in [("u_min_n", lo), ("u_max_n", hi)] {
        if v.is_some_and(|v| v.iter().any(|x| x.is_nan())) {
            return Err(ArgumentError::non_finite(arg).into());
        }
    }
    let hi = match hi {
        Some(h) => per_channel("u_max_n", h, nu)?,
        None => vec![f64::INFINITY; nu],
    };
    let lo = match lo {
        Some(l) => per_channel("u_min_n", l, nu)?,
        None => hi.iter().map(|h| -h).collect(),
    };
    if lo.iter().zip(&hi).any(|(l, h)| l > h) {
        return Err(unsupported("u_min_n, u_max_n", "need u_min_n <= u_max_n"));
    }
    Ok(Some((lo, hi)))
}

fn check_sections(rows: &[[f64; 6]]) -> Result<(), SimError> {
    if rows.is_empty() {
        return Err(ArgumentError::Shape {
            arg: "prefilter".into(),
            expected: "(n_sections >= 1, 6)".into(),
            found: "(0, 6)".into(),
        }
        .into());
    }
    if rows.iter().any(|r| r.iter().any(|v| !v.is_finite())) {
        return Err(ArgumentError::non_finite("prefilter").into());
    }
    if rows.iter().any(|r| r[3] == 0.0) {
        return Err(ArgumentError::out_of_range("prefilter", 0.0, "a0 != 0 in every section").into());
    }
    Ok(())
}

fn unsupported(arg: impl Into<ArgName>, reason: &str) -> SimError {
    SimError::Unsupported {
        arg: arg.into(),
        reason: reason.into(),
    }
}
