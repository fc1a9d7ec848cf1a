//! `modalspace check`: per-mode controllability and observability from each
//! actuator and sensor, and the spillover stability of every designed loop.

use crate::case::Case;
use crate::designs::{design_all, observer_label};
use crate::error::CliError;
use crate::margins::{fragile_warning, margin_line, margins_all};
use modal_core::analysis::robust::Margins;
use modal_core::plant::{ModalPlant, Quantity};
use std::fmt::Write;

/// Relative participation below which a mode counts as unreachable.
const UNREACHABLE: f64 = 1e-6;

/// Per-mode participation of one input or output: |phi| at it, and the
/// fraction of the largest over all modes.
fn participation(values: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let v: Vec<f64> = values.map(f64::abs).collect();
    let max = v.iter().copied().fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
    v.into_iter().map(|x| (x, x / max)).collect()
}

/// The report text, its warnings, and the margins of every designed loop
/// (in design order).
pub fn check_report(case: &Case, plant: &ModalPlant) -> Result<(String, Vec<String>, Vec<Margins>), CliError> {
    let mut out = String::new();
    let mut warnings = Vec::new();
    let modes = plant.mode_numbers();
    let b = plant.modal_input();
    let s = plant.modal_output();
    let _ = writeln!(
        out,
        "Controllability: |phi| at each actuator, per mode (relative to its best mode)"
    );
    for (j, name) in plant.actuator_names().iter().enumerate() {
        let p = participation((0..plant.n_modes()).map(|r| b[(r, j)]));
        let row: Vec<String> = p
            .iter()
            .map(|(a, rel)| format!("{a:.4} ({:.0}%)", 100.0 * rel))
            .collect();
        let _ = writeln!(out, "  {name:<20} {}", row.join("  "));
        for (r, (_, rel)) in p.iter().enumerate() {
            if *rel < UNREACHABLE {
                warnings.push(format!(
                    "actuator {name} cannot act on mode {} (it sits on a node of the mode)",
                    modes[r]
                ));
            }
        }
    }
    let _ = writeln!(
        out,
        "Observability: |phi| x omega^k at each sensor (k = 0, 1, 2 for displacement, velocity, acceleration)"
    );
    for (i, name) in plant.sensor_names().iter().enumerate() {
        let k = match plant.quantities()[i] {
            Quantity::Displacement => 0,
            Quantity::Velocity => 1,
            Quantity::Acceleration => 2,
        };
        let p = participation((0..plant.n_modes()).map(|r| s[(i, r)] * plant.omega()[r].powi(k)));
        let row: Vec<String> = p.iter().map(|(_, rel)| format!("{:.0}%", 100.0 * rel)).collect();
        let _ = writeln!(out, "  {name:<20} {}", row.join("  "));
        for (r, (_, rel)) in p.iter().enumerate() {
            if *rel < UNREACHABLE {
                warnings.push(format!(
                    "sensor {name} cannot see mode {} (it sits on a node of the mode)",
                    modes[r]
                ));
            }
        }
    }
    let (loops, obs) = design_all(case, plant)?;
    if let Some(o) = &obs {
        let _ = writeln!(out, "Observer: {} on modes {:?}", observer_label(case), o.modes);
    } else if case.control.is_some() {
        let _ = writeln!(out, "Observer: none (true-state feedback, a reference run)");
    }
    let _ = writeln!(
        out,
        "Closed loops (all {} modelled modes, spillover included):",
        plant.n_modes()
    );
    if let Some(p) = case.control.as_ref().and_then(|c| c.prefilter.as_ref()) {
        let _ = writeln!(out, "Prefilter: {} on every sensor (analog, in the loop)", p.label());
    }
    let margins = margins_all(case, plant, &loops, obs.as_ref())?;
    for (l, m) in loops.iter().zip(&margins) {
        if let Some(u) = &l.unfiltered {
            let verdict = if u.is_stable(1e-9) { "stable" } else { "UNSTABLE" };
            let _ = writeln!(
                out,
                "  {:<40} {verdict:<9} largest real part {:+.4} 1/s (without the prefilter)",
                l.label, u.max_real_part
            );
        }
        let verdict = if l.closed.is_stable(1e-9) { "stable" } else { "UNSTABLE" };
        let _ = writeln!(
            out,
            "  {:<40} {verdict:<9} largest real part {:+.4} 1/s{}",
            l.label,
            l.closed.max_real_part,
            if l.unfiltered.is_some() {
                " (with the prefilter)"
            } else {
                ""
            }
        );
        let _ = writeln!(out, "  {:<40} margins: {}", "", margin_line(m, plant.actuator_names()));
        if !l.closed.is_stable(1e-9) {
            warnings.push(format!(
                "{}: the closed loop is unstable (eigenvalue with real part {:+.3} 1/s): spillover",
                l.label, l.closed.max_real_part
            ));
        }
        warnings.extend(fragile_warning(&l.label, m));
    }
    Ok((out, warnings, margins))
}
