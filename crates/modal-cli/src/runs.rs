//! The simulated runs of a case: each run's signal on its disturbance, and
//! the disturbance signals and simulation options that run needs.

use crate::case::{Case, RunSpec, SignalSpec};
use crate::error::CliError;
use modal_core::plant::ModalPlant;
use modal_core::sim::{Integrator, Signal, SimOptions};

/// A run of the case with its resolved signal and disturbance index.
pub struct Run {
    /// Name.
    pub name: String,
    /// The signal spec.
    pub spec: SignalSpec,
    /// Index of the driven disturbance.
    pub disturbance: usize,
}

/// The runs of a case (the default: a 1 N step on the first disturbance).
pub fn runs(case: &Case, plant: &ModalPlant) -> Result<Vec<Run>, CliError> {
    let Some(sim) = &case.simulation else { return Ok(vec![]) };
    if plant.disturbance_names().is_empty() || plant.sensor_names().is_empty() {
        return Ok(vec![]);
    }
    if sim.runs.is_empty() {
        return Ok(vec![Run {
            name: "step".into(),
            spec: SignalSpec::Step {
                amplitude_n: 1.0,
                t0_s: 0.0,
            },
            disturbance: 0,
        }]);
    }
    let mut out = Vec::new();
    for (
        k,
        RunSpec {
            name,
            disturbance,
            signal,
        },
    ) in sim.runs.iter().enumerate()
    {
        let d = match disturbance {
            None => 0,
            Some(d) => plant.disturbance_names().iter().position(|n| n == d).ok_or_else(|| {
                case.err(
                    &format!("simulation.runs[{k}].disturbance"),
                    format!(
                        "unknown disturbance {d:?}; the disturbances are {}",
                        plant.disturbance_names().join(", ")
                    ),
                )
            })?,
        };
        signal
            .signal(sim.duration_s, sim.dt_s)
            .map_err(|e| case.err(&format!("simulation.runs[{k}].signal"), e))?;
        if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') || name.is_empty() {
            return Err(case.err(
                &format!("simulation.runs[{k}].name"),
                format!("expected letters, digits, '-' or '_' (it names files), got {name:?}"),
            ));
        }
        out.push(Run {
            name: name.clone(),
            spec: signal.clone(),
            disturbance: d,
        });
    }
    Ok(out)
}

/// The disturbance signals (one per plant disturbance, zero but the run's)
/// and the simulation options (time grid, integrator; no limits) of `run`.
pub fn run_setup(case: &Case, plant: &ModalPlant, run: &Run) -> Result<(Vec<Signal>, SimOptions), CliError> {
    let sim = case.simulation.as_ref().expect("runs exist only with [simulation]");
    if !(sim.dt_s > 0.0 && sim.duration_s > sim.dt_s) {
        return Err(case.err(
            "simulation.dt_s",
            format!(
                "need 0 < dt_s < duration_s, got dt_s = {}, duration_s = {}",
                sim.dt_s, sim.duration_s
            ),
        ));
    }
    let n_steps = (sim.duration_s / sim.dt_s).round() as usize;
    let mut signals = vec![Signal::Zero; plant.disturbance_names().len()];
    signals[run.disturbance] = run
        .spec
        .signal(sim.duration_s, sim.dt_s)
        .map_err(|e| CliError::Input(e.to_string()))?;
    Ok((
        signals,
        SimOptions::new(sim.dt_s, n_steps, Integrator::RungeKutta(sim.solver)),
    ))
}
