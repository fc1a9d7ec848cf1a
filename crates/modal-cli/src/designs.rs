//! Every controller a case asks for, with its observer and the verdict of
//! the full closed loop (all modelled modes, spillover included).

use crate::case::{Case, ControllerSpec, ObserverSpec, OneOrMany};
use crate::error::CliError;
use faer::Mat;
use modal_core::analysis::closed_loop::{closed_loop, ClosedLoop};
use modal_core::analysis::filters::closed_loop_filtered;
use modal_core::design::coupled::coupled_pole_placement;
use modal_core::design::force_limit::{FamilyName, ForceLimitError, ForceLimitProblem, ForceLimitSettings};
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget, KeptFrequency};
use modal_core::design::lqr::{coupled_lqr, kalman_observer};
use modal_core::design::observer::{luenberger, ObserverDesign};
use modal_core::design::place::PlaceOptions;
use modal_core::design::DesignError;
use modal_core::plant::widen_gain;
use modal_core::plant::ModalPlant;

/// One designed loop.
pub struct Loop {
    /// Label, e.g. "imsc-optimal R=0.001".
    pub label: String,
    /// Gain over the controller-state modes: u = -K x_hat.
    pub k: Mat<f64>,
    /// Modes of the controller state (the observer's, or the controlled ones).
    pub state_modes: Vec<u32>,
    /// The full closed loop.
    pub closed: ClosedLoop,
    /// The regulator alone: true-state feedback on the controlled modes
    /// (the designed poles, no observer, no spillover).
    pub regulator: ClosedLoop,
    /// With a `[control.prefilter]`: the loop without it (`closed` is the
    /// loop with the analog filter on every sensor).
    pub unfiltered: Option<ClosedLoop>,
}

/// The observer of a case, if any, and its description.
pub fn observer(case: &Case, plant: &ModalPlant, controlled: &[u32]) -> Result<Option<ObserverDesign>, CliError> {
    let Some(ctrl) = &case.control else { return Ok(None) };
    let Some(spec) = &ctrl.observer else { return Ok(None) };
    let (ObserverSpec::Luenberger { modes, .. } | ObserverSpec::Kalman { modes, .. }) = spec;
    let modes = modes.clone().unwrap_or_else(|| controlled.to_vec());
    if let Some(m) = controlled.iter().find(|m| !modes.contains(m)) {
        return Err(case.err(
            "control.observer",
            format!("modes must include every controlled mode; mode {m} is missing"),
        ));
    }
    let (obs_plant, _) = plant.split(&modes).map_err(|e| case.err("control.observer", e))?;
    match spec {
        ObserverSpec::Luenberger { factor, .. } => luenberger(&obs_plant, *factor, &PlaceOptions::default())
            .map(Some)
            .map_err(|e| case.core_err(&format!("control.observer (Luenberger, factor {factor})"), &e)),
        ObserverSpec::Kalman {
            process_noise,
            sensor_noise,
            ..
        } => {
            let sol = kalman_observer(&obs_plant, &process_noise.values(), &sensor_noise.values())
                .map_err(|e| case.core_err("control.observer", &e))?;
            Ok(Some(ObserverDesign {
                modes,
                l: sol.gain,
                poles: sol.eigenvalues.clone(),
                achieved_poles: sol.eigenvalues,
            }))
        }
    }
}

/// A one-line description of the case's observer.
pub fn observer_label(case: &Case) -> String {
    match case.control.as_ref().and_then(|c| c.observer.as_ref()) {
        None => "none (true-state feedback, a reference run)".into(),
        Some(ObserverSpec::Luenberger { factor, .. }) => format!("Luenberger, poles {factor} x the plant's"),
        Some(ObserverSpec::Kalman {
            process_noise,
            sensor_noise,
            ..
        }) => format!(
            "Kalman, process noise {} N^2 s, sensor noise {}",
            fmt_plain(&process_noise.values()),
            fmt_plain(&sensor_noise.values())
        ),
    }
}

fn targets(d: &OneOrMany, keep: KeptFrequency) -> Vec<ImscTarget> {
    d.values().into_iter().map(|z| keep.target(z)).collect()
}

/// Designs every controller of the case and closes each loop.
pub fn design_all(case: &Case, plant: &ModalPlant) -> Result<(Vec<Loop>, Option<ObserverDesign>), CliError> {
    let Some(ctrl) = &case.control else {
        return Ok((vec![], None));
    };
    let controlled = ctrl.modes.clone();
    let (cplant, _) = plant.split(&controlled).map_err(|e| case.err("control.modes", e))?;
    let obs = observer(case, plant, &controlled)?;
    let state_modes = obs.as_ref().map_or_else(|| controlled.clone(), |o| o.modes.clone());
    let prefilter = match &ctrl.prefilter {
        None => None,
        Some(spec) => {
            let f = spec
                .butterworth()
                .map_err(|(leaf, m)| case.err(&format!("control.prefilter.{leaf}"), m))?;
            let Some(o) = &obs else {
                return Err(case.err(
                    "control.prefilter",
                    "a prefilter needs an observer: true-state feedback reads no sensor",
                ));
            };
            Some((f.analog().map_err(|e| case.err("control.prefilter", e))?, &o.l))
        }
    };
    let mut loops = Vec::new();
    for (i, spec) in ctrl.controllers.iter().enumerate() {
        let what = |e: &DesignError| case.core_err(&format!("control.controllers[{i}]"), e);
        let designs: Vec<(String, Mat<f64>)> = match spec {
            ControllerSpec::ImscPolePlacement { damping, keep } => {
                let t = targets(damping, *keep);
                let d = ImscDesign::pole_placement(&cplant, &t, Allocation::RequireExact).map_err(|e| what(&e))?;
                vec![(format!("imsc-pole-placement zeta={}", fmt_list(&damping.values())), d.k)]
            }
            ControllerSpec::ImscOptimal { r } => r
                .values()
                .into_iter()
                .map(|r| {
                    ImscDesign::optimal(&cplant, &[r], Allocation::RequireExact)
                        .map(|d| (format!("imsc-optimal R={r}"), d.k))
                        .map_err(|e| what(&e))
                })
                .collect::<Result<_, _>>()?,
            ControllerSpec::CoupledPolePlacement { damping } => {
                let t = targets(damping, KeptFrequency::Natural);
                let d = coupled_pole_placement(&cplant, &t, &PlaceOptions::default()).map_err(|e| what(&e))?;
                vec![(
                    format!("coupled-pole-placement zeta={}", fmt_list(&damping.values())),
                    d.k,
                )]
            }
            ControllerSpec::ForceLimited {
                family,
                limit_n,
                run,
                r_min,
                r_max,
                damping_min,
                damping_max,
            } => {
                let key = format!("control.controllers[{i}]");
                let runs = crate::runs::runs(case, plant)?;
                let chosen = match run {
                    None => runs.first(),
                    Some(name) => runs.iter().find(|r| &r.name == name),
                }
                .ok_or_else(|| {
                    case.err(
                        &format!("{key}.run"),
                        "a force-limited design needs a [simulation] run (with a disturbance and a sensor) by that name",
                    )
                })?;
                let (signals, options) = crate::runs::run_setup(case, plant, chosen)?;
                let fam = family.family((*r_min, *r_max), (*damping_min, *damping_max), Allocation::RequireExact);
                let problem = ForceLimitProblem {
                    plant,
                    modes: &controlled,
                    limit_n: *limit_n,
                    disturbances: &signals,
                    sim: &options,
                    family: fam,
                };
                let sol = problem.solve(&ForceLimitSettings::default()).map_err(|e| match e {
                    ForceLimitError::Sim(_) | ForceLimitError::ClosedLoop(_) => case.run_err(&key, &key, &e),
                    _ => case.core_err(&format!("{key}.limit_n"), &e),
                })?;
                let what = if *family == FamilyName::ImscDamping {
                    "zeta"
                } else {
                    "R"
                };
                vec![(
                    format!(
                        "force-limited {family} {what}={:.4e} (true-state peak {:.4} N <= {limit_n} N, run {})",
                        sol.parameter, sol.peak_force_n, chosen.name
                    ),
                    sol.k,
                )]
            }
            ControllerSpec::CoupledLqr { r } => {
                let d = coupled_lqr(&cplant, &r.values()).map_err(|e| what(&e))?;
                vec![(format!("coupled-lqr R={}", fmt_plain(&r.values())), d.gain)]
            }
        };
        let ctrl_key = format!("control.controllers[{i}]");
        for (label, k_c) in designs {
            let regulator = closed_loop(&cplant, &controlled, &k_c, None)
                .map_err(|e| case.run_err(&ctrl_key, &format!("{label}: regulator"), &e))?;
            // The observer holds every controlled mode (checked in `observer`).
            let k = widen_gain(&k_c, &controlled, &state_modes)
                .ok_or_else(|| CliError::Computation(format!("{label}: gain does not fit the observer state")))?;
            let closed = closed_loop(plant, &state_modes, &k, obs.as_ref().map(|o| &o.l))
                .map_err(|e| case.run_err(&ctrl_key, &format!("{label}: closed loop"), &e))?;
            let (closed, unfiltered) = match &prefilter {
                None => (closed, None),
                Some((filter, l)) => (
                    closed_loop_filtered(plant, &state_modes, &k, l, filter)
                        .map_err(|e| case.run_err(&ctrl_key, &format!("{label}: filtered closed loop"), &e))?,
                    Some(closed),
                ),
            };
            loops.push(Loop {
                label,
                k,
                state_modes: state_modes.clone(),
                closed,
                regulator,
                unfiltered,
            });
        }
    }
    Ok((loops, obs))
}

fn fmt_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(",")
}

fn fmt_plain(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(",")
}
