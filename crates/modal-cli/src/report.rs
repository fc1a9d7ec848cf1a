//! `modalspace run`: build a case, design its controllers, and report.

use crate::case::Case;
use crate::check::check_report;
use crate::designs::design_all;
use crate::error::CliError;
use crate::performance::{reductions, step_response, StepFigures};
use std::path::Path;

/// Builds `case`, prints its modes and state space, designs every
/// controller and prints each full closed loop's verdict.
pub fn run(case: &Case, base: &Path) -> Result<(), CliError> {
    let built = case.build(base)?;
    let (model, plant) = (&built.model, &built.plant);
    println!("modalspace: {}", case.title.as_deref().unwrap_or("case"));
    println!(
        "model: {}, {} nodes, DOFs {}, {} modes",
        built.model_description,
        model.n_nodes(),
        model.dofs().iter().map(|d| d.as_str()).collect::<Vec<_>>().join(", "),
        model.n_modes()
    );
    println!();
    println!("{:>5} {:>12} {:>14} {:>8}", "mode", "f (Hz)", "omega (rad/s)", "zeta");
    for (j, f) in model.frequencies_hz().iter().enumerate() {
        println!(
            "{:>5} {:>12.3} {:>14.2} {:>8.3}",
            model.mode_numbers()[j],
            f,
            model.omega()[j],
            model.damping()[j]
        );
    }
    let ss = plant.matrices();
    println!();
    println!(
        "state space: {} states (eta, eta_dot), {} actuator(s) [{}], {} disturbance(s) [{}], {} sensor(s) [{}]",
        plant.n_states(),
        ss.b.ncols(),
        plant.actuator_names().join(", "),
        ss.b_w.ncols(),
        plant.disturbance_names().join(", "),
        ss.c.nrows(),
        plant.sensor_names().join(", ")
    );
    let row = |v: Vec<f64>| v.iter().map(|x| format!("{x:10.4}")).collect::<Vec<_>>().join(" ");
    let m = plant.n_modes();
    for (j, name) in plant.actuator_names().iter().enumerate() {
        let limit = built.limits_n[j];
        let limit = if limit.is_finite() {
            format!("  |F| <= {limit} N")
        } else {
            String::new()
        };
        println!(
            "  B_L ({name:<18}) {}{limit}",
            row((0..m).map(|r| ss.b[(m + r, j)]).collect())
        );
    }
    for (j, name) in plant.disturbance_names().iter().enumerate() {
        println!(
            "  B_w ({name:<18}) {}",
            row((0..m).map(|r| ss.b_w[(m + r, j)]).collect())
        );
    }
    println!();
    let (text, warnings) = check_report(case, plant)?;
    print!("{text}");
    let (loops, obs) = design_all(case, plant)?;
    if !loops.is_empty() {
        println!();
        println!("Achieved closed-loop poles (natural frequency Hz, damping):");
        for l in &loops {
            let poles: Vec<String> = l
                .closed
                .poles
                .iter()
                .take(4)
                .map(|p| format!("{:.2} Hz / {:.4}", p.natural_frequency_hz, p.damping))
                .collect();
            println!("  {:<40} {}", l.label, poles.join(", "));
        }
    }
    if !loops.is_empty() {
        println!();
        let sensor = plant.sensor_names().first().cloned().unwrap_or_default();
        let dist = plant.disturbance_names().first().cloned().unwrap_or_default();
        println!("Performance ({dist} -> {sensor}; step: 1 N at t = 0):");
        println!(
            "  {:<40} {:>12} {:>12} {:>14}  resonance peak reduction (dB) per mode",
            "controller", "peak (m)", "settle (s)", "peak force (N)"
        );
        let fmt_step = |f: &Option<StepFigures>| match f {
            Some(f) => (
                format!("{:.4e}", f.peak),
                f.settling_s.map_or("> run".to_string(), |s| format!("{s:.4}")),
                format!("{:.4}", f.peak_force_n),
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        let open = step_response(case, plant, None, None)?;
        let (p, s, _) = fmt_step(&open);
        println!("  {:<40} {p:>12} {s:>12} {:>14}", "open loop", "0");
        for l in &loops {
            let red = match reductions(plant, l)? {
                Ok(peaks) => peaks
                    .iter()
                    .map(|m| format!("{}: {:+.1}", m.mode, m.reduction_db))
                    .collect::<Vec<_>>()
                    .join("  "),
                Err(re) => format!("UNSTABLE (real part {re:+.3} 1/s): no dB figure"),
            };
            let step = if l.closed.is_stable(1e-9) {
                step_response(case, plant, Some(l), obs.as_ref())?
            } else {
                None
            };
            let (p, s, f) = fmt_step(&step);
            println!("  {:<40} {p:>12} {s:>12} {f:>14}  {red}", l.label);
        }
    }
    for n in &case.notes {
        println!("note: {n}");
    }
    for w in &warnings {
        println!("warning: {w}");
    }
    Ok(())
}
