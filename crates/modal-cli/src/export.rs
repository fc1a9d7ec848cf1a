//! `modalspace export-controller`: a designed loop as a discrete observer
//! controller (zero-order hold), written by `modal_core::export`.

use crate::case::{Built, Case};
use crate::designs::design_all;
use crate::error::CliError;
use crate::performance::discrete_design;
use modal_core::design::ControllerForm;
use modal_core::export::{c_header, rust_source, CScalar};

/// The source text of controller `index` of `case` sampled at `ts` (s), in
/// the runtime form named `form` (`dense`, `modal`, `current`).
pub fn export(
    case: &Case,
    built: &Built,
    index: usize,
    ts: f64,
    lang: &str,
    scalar: &str,
    form: &str,
) -> Result<String, CliError> {
    let form: ControllerForm = form.parse().map_err(|e| CliError::of(&e))?;
    let (loops, obs) = design_all(case, &built.plant)?;
    let Some(lp) = loops.get(index) else {
        return Err(CliError::Input(format!(
            "--controller {index}: the case designs {} controller(s) (0..{})",
            loops.len(),
            loops.len().saturating_sub(1)
        )));
    };
    let Some(obs) = obs else {
        return Err(case.err(
            "control.observer",
            "an exported controller needs an observer (it runs on sensor readings)",
        ));
    };
    if !(ts.is_finite() && ts > 0.0) {
        return Err(CliError::Input(format!("--sample-time-s: expected > 0, got {ts}")));
    }
    let design = discrete_design(&built.plant, lp, &obs, ts)?;
    let lim = &built.limits_n;
    let design = design
        .with_limits(&lim.iter().map(|l| -l).collect::<Vec<_>>(), lim)
        .map_err(|e| CliError::of(&e))?;
    let header = format!(
        "// controller {index}: {} (observer modes {:?}, Ts = {ts} s, closed loop {} with margin {:+.4} 1/s)",
        lp.label,
        obs.modes,
        if lp.closed.is_stable(1e-9) {
            "stable"
        } else {
            "UNSTABLE"
        },
        lp.closed.max_real_part
    );
    Ok(match lang {
        "c" => {
            let scalar = if scalar == "float" {
                CScalar::Float
            } else {
                CScalar::Double
            };
            let src = c_header(&design, "modal", scalar, form).map_err(|e| CliError::of(&e))?;
            format!("{header}\n{src}")
        }
        _ => {
            let src = rust_source(&design, form).map_err(|e| CliError::of(&e))?;
            format!("{header}\n{src}")
        }
    })
}
