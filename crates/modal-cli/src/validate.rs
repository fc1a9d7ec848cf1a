//! What a case file is refused for before anything is built: values no
//! computation can use (a zero sensor gain, a NaN amplitude, an observer
//! without sensors, an empty sweep, duplicate run names) and sizes beyond
//! the documented limits, each named by its file, line and key.
//!
//! The size limits (`docs/cli.md`, "Sizes") are checked with overflow-safe
//! arithmetic against the memory they imply, before anything is allocated.
//! The built-in examples stay far inside them (the largest: 15 000 steps,
//! 3000 FRF points, 3 designs).

use crate::case::{Case, ControllerSpec, ModelSource, ObserverSpec, SignalSpec};
use crate::error::CliError;
use modal_core::plant::ModalPlant;
use std::collections::HashMap;

/// Most simulation runs of a case.
pub const MAX_RUNS: usize = 100;
/// Most controller designs of a case (every value of an `r` sweep is one).
pub const MAX_DESIGNS: usize = 100;
/// Most FRF points (`[frf] points`).
pub const MAX_FRF_POINTS: usize = 1_000_000;
/// Most FE beam elements (`model.n_elements`): the dense stiffness and mass
/// matrices of 2 (n + 1) DOFs take 64 MB at this size.
pub const MAX_FE_ELEMENTS: usize = 1000;
/// Highest prefilter prototype order (`control.prefilter.order`); higher
/// Butterworth orders add states, not a sharper usable filter.
pub const MAX_PREFILTER_ORDER: usize = 20;
/// Most bytes the time records of all runs may take together (runs x
/// (designs + 1) x (steps + 1) x values per sample x 8 B): 2 GiB.
pub const MAX_RECORD_BYTES: u128 = 2 << 30;

/// `bytes` in words: "3.2e9 B (3.0 GiB)".
pub fn bytes_text(bytes: u128) -> String {
    format!(
        "{:.3e} B ({:.1} GiB)",
        bytes as f64,
        bytes as f64 / f64::from(1u32 << 30)
    )
}

impl Case {
    /// Number of controller designs (one per value of an `r` sweep).
    pub fn n_designs(&self) -> usize {
        self.control.as_ref().map_or(0, |c| {
            c.controllers
                .iter()
                .map(|spec| match spec {
                    ControllerSpec::ImscOptimal { r } => r.values().len(),
                    _ => 1,
                })
                .sum()
        })
    }

    /// Refuses values no computation can use and sizes beyond the limits
    /// (called by [`Case::parse`]).
    pub(crate) fn validate(&self) -> Result<(), CliError> {
        for (k, s) in self.sensors.iter().enumerate() {
            if !(s.gain.is_finite() && s.gain != 0.0) {
                return Err(self.err(
                    &format!("sensors[{k}].gain"),
                    format!("expected a finite, nonzero gain (output per SI unit), got {}", s.gain),
                ));
            }
        }
        if self.model.source == ModelSource::FeBeam {
            if let Some(n) = self.model.n_elements.filter(|&n| n > MAX_FE_ELEMENTS) {
                let dofs = 2 * (n as u128 + 1);
                return Err(self.err(
                    "model.n_elements",
                    format!(
                        "{n} elements: the dense stiffness and mass matrices of {dofs} DOFs need {}; the limit is {MAX_FE_ELEMENTS} elements",
                        bytes_text(2 * dofs * dofs * 8)
                    ),
                ));
            }
        }
        if let Some(c) = &self.control {
            self.validate_control(c)?;
        }
        if let Some(frf) = &self.frf {
            if frf.points > MAX_FRF_POINTS {
                return Err(self.err(
                    "frf.points",
                    format!(
                        "{} points need {} per curve and sensor (16 B a complex value); the limit is {MAX_FRF_POINTS} points",
                        frf.points,
                        bytes_text(frf.points as u128 * 16)
                    ),
                ));
            }
        }
        if self.output.as_ref().is_some_and(|o| o.decimation == 0) {
            return Err(self.err(
                "output.decimation",
                "expected >= 1 (keep every decimation-th sample), got 0",
            ));
        }
        if let Some(sim) = &self.simulation {
            if self.disturbances.is_empty() || self.sensors.is_empty() {
                return Err(self.err(
                    "simulation",
                    "every run drives a disturbance and records the sensors: add [[disturbances]] and [[sensors]] entries, or remove [simulation]",
                ));
            }
            if sim.runs.len() > MAX_RUNS {
                return Err(self.err(
                    &format!("simulation.runs[{MAX_RUNS}]"),
                    format!("{} runs; the limit is {MAX_RUNS}", sim.runs.len()),
                ));
            }
            let mut seen = HashMap::new();
            for (k, run) in sim.runs.iter().enumerate() {
                if let Some(first) = seen.insert(run.name.as_str(), k) {
                    return Err(self.err(
                        &format!("simulation.runs[{k}].name"),
                        format!(
                            "{:?} is also the name of simulation.runs[{first}] (names name the output files)",
                            run.name
                        ),
                    ));
                }
                self.validate_signal(&run.signal, &format!("simulation.runs[{k}].signal"))?;
            }
        }
        Ok(())
    }

    fn validate_control(&self, c: &crate::case::ControlSection) -> Result<(), CliError> {
        if let Some(obs) = &c.observer {
            if self.sensors.is_empty() {
                return Err(self.err(
                    "control.observer",
                    "an observer reads sensors: add a [[sensors]] entry, or remove the observer (true-state feedback)",
                ));
            }
            if let ObserverSpec::Luenberger { factor, .. } = obs {
                if !(factor.is_finite() && *factor > 0.0) {
                    return Err(self.err(
                        "control.observer.factor",
                        format!("expected a finite factor > 0 (observer poles = factor x the plant's), got {factor}"),
                    ));
                }
            }
        }
        if let Some(p) = &c.prefilter {
            if p.order > MAX_PREFILTER_ORDER {
                let states = p.order as u128 * 2 * self.sensors.len().max(1) as u128;
                return Err(self.err(
                    "control.prefilter.order",
                    format!(
                        "order {}: its {states} filter states alone make a closed-loop matrix of {}; the limit is order {MAX_PREFILTER_ORDER}",
                        p.order,
                        bytes_text(states * states * 8)
                    ),
                ));
            }
        }
        for (i, spec) in c.controllers.iter().enumerate() {
            let lists = match spec {
                ControllerSpec::ImscOptimal { r } | ControllerSpec::CoupledLqr { r } => vec![("r", r)],
                ControllerSpec::ImscPolePlacement { damping, .. }
                | ControllerSpec::CoupledPolePlacement { damping } => {
                    vec![("damping", damping)]
                }
                ControllerSpec::ForceLimited { .. } => vec![],
            };
            for (leaf, list) in lists {
                if list.values().is_empty() {
                    return Err(self.err(
                        &format!("control.controllers[{i}].{leaf}"),
                        "expected a value or a non-empty list, got []",
                    ));
                }
            }
        }
        let n = self.n_designs();
        if n > MAX_DESIGNS {
            let i = c
                .controllers
                .iter()
                .position(|s| matches!(s, ControllerSpec::ImscOptimal { r } if r.values().len() > 1))
                .unwrap_or(0);
            return Err(self.err(
                &format!("control.controllers[{i}].r"),
                format!("{n} designs (every value of an r sweep is one); the limit is {MAX_DESIGNS}"),
            ));
        }
        Ok(())
    }

    fn validate_signal(&self, signal: &SignalSpec, key: &str) -> Result<(), CliError> {
        let values: Vec<(&str, f64)> = match signal {
            SignalSpec::Step { amplitude_n, t0_s } => vec![("amplitude_n", *amplitude_n), ("t0_s", *t0_s)],
            SignalSpec::Impulse { area_ns, t0_s } => vec![("area_ns", *area_ns), ("t0_s", *t0_s)],
            SignalSpec::Sine {
                amplitude_n, phase_rad, ..
            } => vec![("amplitude_n", *amplitude_n), ("phase_rad", *phase_rad)],
            SignalSpec::Chirp { amplitude_n, .. } => vec![("amplitude_n", *amplitude_n)],
            SignalSpec::Noise { .. } => vec![],
        };
        match values.iter().find(|(_, v)| !v.is_finite()) {
            Some((leaf, v)) => Err(self.err(&format!("{key}.{leaf}"), format!("expected a finite value, got {v}"))),
            None => Ok(()),
        }
    }

    /// Refuses runs whose time records would take more than
    /// [`MAX_RECORD_BYTES`]: every run records the open loop and each
    /// design, per step the time, the disturbances, sensors and forces,
    /// and at most 4 values per mode (plant state and observer estimate).
    pub fn check_record_size(&self, plant: &ModalPlant, n_steps: f64, n_runs: usize) -> Result<(), CliError> {
        let per_sample = 1
            + plant.disturbance_names().len()
            + plant.sensor_names().len()
            + plant.actuator_names().len()
            + 4 * plant.mode_numbers().len();
        let records = (n_runs as f64) * (self.n_designs() as f64 + 1.0);
        let bytes = (n_steps + 1.0) * records * per_sample as f64 * 8.0;
        if bytes > MAX_RECORD_BYTES as f64 {
            let sim = self.simulation.as_ref();
            return Err(self.err(
                "simulation.dt_s",
                format!(
                    "duration_s / dt_s = {:e} / {:e} = {n_steps:.4e} steps for {n_runs} run(s) x {records} record(s) of {per_sample} values need {:.3e} B ({:.1} GiB); the limit is {} (shorten duration_s, lengthen dt_s, or drop runs)",
                    sim.map_or(f64::NAN, |s| s.duration_s),
                    sim.map_or(f64::NAN, |s| s.dt_s),
                    bytes,
                    bytes / f64::from(1u32 << 30),
                    bytes_text(MAX_RECORD_BYTES)
                ),
            ));
        }
        Ok(())
    }
}
