//! Per-loop performance: resonance peak reduction from the exact FRF, and
//! the response to each simulated run (peak, 2 % settling, peak force).

use crate::case::{Case, SignalSpec};
use crate::designs::Loop;
use crate::error::CliError;
use crate::runs::{run_setup, Run};
use faer::linalg::solvers::Solve;
use faer::Mat;
use modal_core::analysis::metrics::{
    peak_reductions, settling_time, signal_stats, ModePeak, PeakSearch, SettlingReference, Verdict,
};
use modal_core::design::allocation::{AllocatingController, AllocationMethod, Allocator};
use modal_core::design::observer::ObserverDesign;
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::plant::ModalPlant;
use modal_core::runtime::ControllerStep;
use modal_core::sim::lsim::{lsim, LsimMethod, Lti};
use modal_core::sim::{Controller, Integrator, Length, Recorder, RunRequest, Signal, SimOptions};
use serde::Serialize;

/// Response figures of one run (first sensor, all actuators).
#[derive(Clone, Debug, Serialize)]
pub struct RunFigures {
    /// max |y| of the first sensor (sensor units: m, m/s or m/s^2).
    pub peak: f64,
    /// RMS of the first sensor over the run.
    pub rms: f64,
    /// 2 % settling time (s) for steps and impulses; `None` when it does not
    /// settle in the run or the signal does not settle (chirp, sine, noise).
    pub settling_s: Option<f64>,
    /// max |u| over all actuators (N).
    pub peak_force_n: f64,
}

/// One run through the sampled observer controller with force allocation.
#[derive(Clone, Debug, Serialize)]
pub struct AllocationFigures {
    /// "saturate" (clamp(B_L^+ f)) or "qp" (box-constrained least squares).
    pub method: String,
    /// The method `[control] allocation` names.
    pub chosen: bool,
    /// max |F| over all actuators (N).
    pub peak_force_n: f64,
    /// RMS over the samples of ||B_L F - f|| (N/sqrt(kg), modal force):
    /// the demanded modal force the limited forces leave unrealised.
    pub rms_residual: f64,
    /// max |y| of the first sensor (sensor units).
    pub peak: f64,
}

/// Simulates `run` on `plant` with `lp` (open loop when `None`), actuator
/// forces saturated at `limits_n`.
pub fn simulate_run(
    case: &Case,
    plant: &ModalPlant,
    limits_n: &[f64],
    lp: Option<&Loop>,
    obs: Option<&ObserverDesign>,
    run: &Run,
) -> Result<(Recorder, RunFigures), CliError> {
    let (signals, options) = run_setup(case, plant, run)?;
    let dt_s = options.dt;
    if let (Some(l), Some(o)) = (lp.filter(|l| l.unfiltered.is_some()), obs) {
        if !limits_n.iter().any(|l| l.is_finite()) {
            return filtered_run(case, plant, l, run, &signals, &options);
        }
        // Force limits: the sampled runtime controller (Ts = dt_s, its own
        // saturation) behind the digital prefilter.
        let (design, rows) = sampled(case, plant, l, o, dt_s)?;
        let lo: Vec<f64> = limits_n.iter().map(|v| -v).collect();
        let design = design.with_limits(&lo, limits_n).map_err(|e| CliError::of(&e))?;
        let mut ctrl = design.to_dyn();
        let rec = run_sampled(plant, &signals, &options, &mut ctrl, rows.as_deref())
            .map_err(|e| case.run_err("simulation", &format!("simulation {}", run.name), &e))?;
        return figures(plant, lp, run, rec, dt_s);
    }
    let controller = match (lp, obs) {
        (None, _) => Controller::Open,
        (Some(l), Some(o)) => Controller::Observer {
            modes: &l.state_modes,
            k: &l.k,
            observer_modes: &o.modes,
            l: &o.l,
        },
        (Some(l), None) => Controller::StateFeedback {
            modes: &l.state_modes,
            k: &l.k,
        },
    };
    let rec = RunRequest {
        controller,
        u_max_n: limits_n.iter().any(|l| l.is_finite()).then_some(limits_n),
        ..request(&signals, &options)
    }
    .run(plant)
    .map_err(|e| case.run_err("simulation", &format!("simulation {}", run.name), &e))?;
    figures(plant, lp, run, rec, dt_s)
}

/// The response figures of a recorded run.
fn figures(
    plant: &ModalPlant,
    lp: Option<&Loop>,
    run: &Run,
    rec: Recorder,
    dt_s: f64,
) -> Result<(Recorder, RunFigures), CliError> {
    let y = rec.sensor(0);
    let stats = signal_stats(&y, dt_s).map_err(|e| CliError::of(&e))?;
    let settling_s = match run.spec {
        SignalSpec::Step { amplitude_n, .. } => {
            // The exact static response -C A^-1 B_w + D_w is the final value
            // (saturation aside): a record that has not settled says so.
            let gain = match lp {
                None => {
                    let m = plant.matrices();
                    dc_gain(&m.a, &m.b_w, &m.c, &m.d_w, run.disturbance)
                }
                Some(l) => dc_gain(
                    &l.closed.a,
                    &l.closed.b_w,
                    &l.closed.c_y,
                    &l.closed.d_y,
                    run.disturbance,
                ),
            };
            settling_time(&y, dt_s, 0.02, SettlingReference::Final(Some(gain * amplitude_n)))
                .map_err(|e| CliError::of(&e))?
        }
        SignalSpec::Impulse { .. } => {
            settling_time(&y, dt_s, 0.02, SettlingReference::Peak).map_err(|e| CliError::of(&e))?
        }
        _ => None,
    };
    let peak_force_n = rec.u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Ok((
        rec,
        RunFigures {
            peak: stats.peak,
            rms: stats.rms,
            settling_s,
            peak_force_n,
        },
    ))
}

/// A run of a loop with a sensor prefilter and no force limits: the filtered closed loop
/// (plant, analog filter on every sensor, continuous observer) as one
/// linear system through `lsim` with the case's Runge-Kutta method.
fn filtered_run(
    case: &Case,
    plant: &ModalPlant,
    lp: &Loop,
    run: &Run,
    signals: &[Signal],
    options: &SimOptions,
) -> Result<(Recorder, RunFigures), CliError> {
    if matches!(run.spec, SignalSpec::Impulse { .. }) {
        return Err(case.err(
            &format!("simulation.runs[{}]", run.disturbance),
            format!(
                "run {}: an impulse is not simulated with a prefilter; use a step, chirp, sine or noise",
                run.name
            ),
        ));
    }
    let Integrator::RungeKutta(method) = options.integrator else {
        return Err(CliError::Computation(
            "a prefiltered run needs a Runge-Kutta solver".into(),
        ));
    };
    let cl = &lp.closed;
    let (n, size) = (plant.n_states(), cl.a.nrows());
    let (ny, nu, nw) = (cl.c_y.nrows(), cl.c_u.nrows(), signals.len());
    let nt = options.n_steps;
    let dt_s = options.dt;
    let t: Vec<f64> = (0..nt).map(|k| k as f64 * dt_s).collect();
    let w = Mat::from_fn(nt, nw, |k, j| signals[j].value(t[k]));
    let c = Mat::from_fn(
        ny + nu,
        size,
        |i, j| if i < ny { cl.c_y[(i, j)] } else { cl.c_u[(i - ny, j)] },
    );
    let d = Mat::from_fn(ny + nu, nw, |i, j| if i < ny { cl.d_y[(i, j)] } else { 0.0 });
    let sys = Lti {
        a: cl.a.as_ref(),
        b: cl.b_w.as_ref(),
        c: c.as_ref(),
        d: d.as_ref(),
    };
    let (out, x) = lsim(sys, w.as_ref(), &t, None, LsimMethod::RungeKutta(method))
        .map_err(|e| case.run_err("simulation", &format!("simulation {}", run.name), &e))?;
    let rows = |m: &Mat<f64>, cols: std::ops::Range<usize>| -> Vec<f64> {
        (0..nt).flat_map(|k| cols.clone().map(move |j| m[(k, j)])).collect()
    };
    let rec = Recorder {
        t,
        w: rows(&w, 0..nw),
        y: rows(&out, 0..ny),
        u: rows(&out, ny..ny + nu),
        x: rows(&x, 0..n),
        x_hat: rows(&x, size - 2 * lp.state_modes.len()..size),
        extra: vec![],
    };
    figures(plant, Some(lp), run, rec, dt_s)
}

/// Digital prefilter sections [b0, b1, b2, a0, a1, a2].
type SosRows = Vec<[f64; 6]>;

/// `lp`'s observer controller discretised at `ts` s (zero-order hold; the
/// discrete observer poles are the continuous observer's mapped by
/// exp(s Ts)).
pub(crate) fn discrete_design(
    plant: &ModalPlant,
    lp: &Loop,
    obs: &ObserverDesign,
    ts: f64,
) -> Result<DiscreteDesign, CliError> {
    let (obs_plant, _) = plant.split(&obs.modes).map_err(|e| CliError::of(&e))?;
    DiscreteDesign::new(
        &obs_plant,
        &lp.k,
        DiscreteObserverGain::ContinuousPoles(&obs.achieved_poles),
        ts,
        &PlaceOptions::default(),
    )
    .map_err(|e| CliError::core(&format!("{}: discretisation", lp.label), &e))
}

/// [`discrete_design`], and the case's prefilter
/// as digital sections at 1 / ts, if any.
fn sampled(
    case: &Case,
    plant: &ModalPlant,
    lp: &Loop,
    obs: &ObserverDesign,
    ts: f64,
) -> Result<(DiscreteDesign, Option<SosRows>), CliError> {
    let design = discrete_design(plant, lp, obs, ts)?;
    let rows = match case.control.as_ref().and_then(|c| c.prefilter.as_ref()) {
        Some(p) => Some(
            p.butterworth()
                .map_err(|(leaf, m)| case.err(&format!("control.prefilter.{leaf}"), m))?
                .sos(1.0 / ts)
                .map_err(|e| case.err("control.prefilter", format!("at the sample rate 1 / dt_s: {e}")))?,
        ),
        None => None,
    };
    Ok((design, rows))
}

/// The request of a run of the case: its signals, time grid and solver.
fn request<'a>(signals: &'a [Signal], options: &SimOptions) -> RunRequest<'a> {
    RunRequest {
        solver: options.integrator,
        disturbances: signals,
        ..RunRequest::new(options.dt, Length::Steps(options.n_steps))
    }
}

/// Simulates `controller` (sampled every step) behind the digital
/// prefilter `rows`, if any.
fn run_sampled(
    plant: &ModalPlant,
    signals: &[Signal],
    options: &SimOptions,
    controller: &mut dyn ControllerStep<f64>,
    rows: Option<&[[f64; 6]]>,
) -> Result<Recorder, modal_core::sim::SimError> {
    RunRequest {
        controller: Controller::Sampled {
            controller,
            sample_time_s: options.dt,
            prefilter: rows,
        },
        ..request(signals, options)
    }
    .run(plant)
}

/// `run` with `lp`'s sampled observer controller (Ts = dt_s, see
/// [`sampled`]) demanding the modal force f = B_L (-K x_hat) on the
/// controlled modes (B_L: their (m_c, n_a) participation), allocated to the actuators within `limits_n` by both
/// methods (sim::allocation), behind the digital prefilter if the case has
/// one.
pub fn allocation_runs(
    case: &Case,
    plant: &ModalPlant,
    limits_n: &[f64],
    lp: &Loop,
    obs: &ObserverDesign,
    run: &Run,
    chosen: AllocationMethod,
) -> Result<Vec<AllocationFigures>, CliError> {
    let (signals, options) = run_setup(case, plant, run)?;
    let comp = |e: &dyn modal_core::error::Classify| {
        CliError::from_kind(e.kind(), format!("{}: allocation run {}: {e}", lp.label, run.name))
    };
    let (design, rows) = sampled(case, plant, lp, obs, options.dt)?;
    let controlled = case.control.as_ref().map_or(&[][..], |c| &c.modes[..]);
    let (ctrl_plant, _) = plant.split(controlled).map_err(|e| comp(&e))?;
    let b_l = ctrl_plant.modal_input();
    let g = b_l * &lp.k;
    let mut out = Vec::new();
    for method in [
        AllocationMethod::PseudoInverseSaturation,
        AllocationMethod::ConstrainedQp,
    ] {
        let alloc = Allocator::new(b_l, limits_n, method).map_err(|e| comp(&e))?;
        let mut ctrl = AllocatingController::new(&design, &g, alloc).map_err(|e| comp(&e))?;
        let rec = run_sampled(plant, &signals, &options, &mut ctrl, rows.as_deref()).map_err(|e| comp(&e))?;
        if let Some(e) = &ctrl.failure {
            return Err(comp(e));
        }
        let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        out.push(AllocationFigures {
            method: method.to_string(),
            chosen: method == chosen,
            peak_force_n: max_abs(&rec.u),
            rms_residual: ctrl.rms_residual(),
            peak: max_abs(&rec.sensor(0)),
        });
    }
    Ok(out)
}

/// Static gain from disturbance `j` to the first sensor.
fn dc_gain(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, j: usize) -> f64 {
    let x = a.partial_piv_lu().solve(b.as_ref().get(.., j..j + 1));
    d[(0, j)] - (c.as_ref().get(0..1, ..) * &x)[(0, 0)]
}

/// Resonance peak reductions (dB) at `sensor` from the first disturbance;
/// `Err(max real part)` for an unstable loop (no dB figure).
pub fn reductions(plant: &ModalPlant, lp: &Loop, sensor: usize) -> Result<Result<Vec<ModePeak>, f64>, CliError> {
    if plant.disturbance_names().is_empty() || plant.sensor_names().is_empty() {
        return Ok(Ok(vec![]));
    }
    let search = PeakSearch { band: 0.1, points: 401 };
    match peak_reductions(plant, &lp.closed, sensor, 0, &search).map_err(|e| CliError::of(&e))? {
        Verdict::Stable(p) => Ok(Ok(p)),
        Verdict::Unstable { max_real_part } => Ok(Err(max_real_part)),
    }
}
