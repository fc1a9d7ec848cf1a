//! Per-loop performance: resonance peak reduction from the exact FRF, and
//! the response to a 1 N step disturbance (peak, 2 % settling, peak force).

use crate::case::Case;
use crate::designs::Loop;
use crate::error::CliError;
use faer::linalg::solvers::Solve;
use faer::Mat;
use modal_core::analysis::metrics::{
    peak_reductions, settling_time, signal_stats, ModePeak, PeakSearch, SettlingReference, Verdict,
};
use modal_core::design::observer::ObserverDesign;
use modal_core::plant::ModalPlant;
use modal_core::sim::{simulate, Control, Integrator, Method, Recorder, Scenario, Signal, SimOptions};

/// Step-response figures of one run (first sensor, all actuators).
pub struct StepFigures {
    /// max |y| (sensor units).
    pub peak: f64,
    /// 2 % settling time (s), `None` when it does not settle in the run.
    pub settling_s: Option<f64>,
    /// max |u| over all actuators (N).
    pub peak_force_n: f64,
}

/// The step response of `plant` with `lp` (open loop when `None`).
pub fn step_response(
    case: &Case,
    plant: &ModalPlant,
    lp: Option<&Loop>,
    obs: Option<&ObserverDesign>,
) -> Result<Option<StepFigures>, CliError> {
    let Some(sim) = &case.simulation else { return Ok(None) };
    if plant.disturbance_names().is_empty() || plant.sensor_names().is_empty() {
        return Ok(None);
    }
    let method = Method::from_name(&sim.solver).ok_or_else(|| {
        CliError::Input(format!(
            "simulation.solver: expected ode1, ode2, ode3, ode4, ode5 or ode8, got {:?}",
            sim.solver
        ))
    })?;
    if !(sim.dt_s > 0.0 && sim.duration_s > sim.dt_s) {
        return Err(CliError::Input(format!(
            "simulation: need 0 < dt_s < duration_s, got dt_s = {}, duration_s = {}",
            sim.dt_s, sim.duration_s
        )));
    }
    let n_steps = (sim.duration_s / sim.dt_s).round() as usize;
    let mut signals = vec![Signal::Zero; plant.disturbance_names().len()];
    signals[0] = Signal::Step {
        amplitude: 1.0,
        t0: 0.0,
    };
    let scenario = Scenario {
        disturbances: &signals,
        x0: None,
        x_hat0: None,
    };
    let control = match (lp, obs) {
        (None, _) => Control::Open,
        (Some(l), Some(o)) => Control::Observer {
            modes: &l.state_modes,
            k: &l.k,
            l: &o.l,
        },
        (Some(l), None) => Control::StateFeedback {
            modes: &l.state_modes,
            k: &l.k,
        },
    };
    let mut rec = Recorder::default();
    simulate(
        plant,
        &[],
        &scenario,
        &SimOptions::new(sim.dt_s, n_steps, Integrator::RungeKutta(method)),
        control,
        &mut rec,
    )
    .map_err(|e| CliError::Computation(format!("simulation: {e}")))?;
    let ny = plant.sensor_names().len();
    let y: Vec<f64> = rec.y.iter().step_by(ny).copied().collect();
    let stats = signal_stats(&y, sim.dt_s).map_err(|e| CliError::Computation(e.to_string()))?;
    // The exact static response -C A^-1 B_w + D_w is the final value: a
    // record that has not settled is reported as such.
    let final_value = match lp {
        None => {
            let m = plant.matrices();
            dc_gain(&m.a, &m.b_w, &m.c, &m.d_w)
        }
        Some(l) => dc_gain(&l.closed.a, &l.closed.b_w, &l.closed.c_y, &l.closed.d_y),
    };
    let settling = settling_time(&y, sim.dt_s, 0.02, SettlingReference::Final(Some(final_value)))
        .map_err(|e| CliError::Computation(e.to_string()))?;
    let peak_force_n = rec.u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Ok(Some(StepFigures {
        peak: stats.peak,
        settling_s: settling,
        peak_force_n,
    }))
}

/// Static gain from the first disturbance to the first sensor.
fn dc_gain(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>) -> f64 {
    let x = a.partial_piv_lu().solve(b.as_ref().get(.., 0..1));
    d[(0, 0)] - (c.as_ref().get(0..1, ..) * &x)[(0, 0)]
}

/// Resonance peak reductions (dB) at the first sensor from the first
/// disturbance; `Err(max real part)` for an unstable loop (no dB figure).
pub fn reductions(plant: &ModalPlant, lp: &Loop) -> Result<Result<Vec<ModePeak>, f64>, CliError> {
    if plant.disturbance_names().is_empty() || plant.sensor_names().is_empty() {
        return Ok(Ok(vec![]));
    }
    let search = PeakSearch { band: 0.1, points: 401 };
    match peak_reductions(plant, &lp.closed, 0, 0, &search).map_err(|e| CliError::Computation(e.to_string()))? {
        Verdict::Stable(p) => Ok(Ok(p)),
        Verdict::Unstable { max_real_part } => Ok(Err(max_real_part)),
    }
}
