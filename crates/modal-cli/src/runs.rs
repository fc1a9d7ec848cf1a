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
    let n_steps = steps(case)?;
    case.check_record_size(plant, n_steps, sim.runs.len().max(1))?;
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

/// The number of steps of every run, duration_s / dt_s rounded (as f64:
/// not yet checked against any limit).
fn steps(case: &Case) -> Result<f64, CliError> {
    let sim = case.simulation.as_ref().expect("steps exist only with [simulation]");
    if !(sim.dt_s > 0.0 && sim.duration_s > sim.dt_s && sim.duration_s.is_finite()) {
        return Err(case.err(
            "simulation.dt_s",
            format!(
                "need 0 < dt_s < duration_s (finite), got dt_s = {}, duration_s = {}",
                sim.dt_s, sim.duration_s
            ),
        ));
    }
    Ok((sim.duration_s / sim.dt_s).round())
}

/// The disturbance signals (one per plant disturbance, zero but the run's)
/// and the simulation options (time grid, integrator; no limits) of `run`.
pub fn run_setup(case: &Case, plant: &ModalPlant, run: &Run) -> Result<(Vec<Signal>, SimOptions), CliError> {
    let sim = case.simulation.as_ref().expect("runs exist only with [simulation]");
    // Within the record limit (checked by `runs`), so it fits a usize.
    let n_steps = steps(case)? as usize;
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
