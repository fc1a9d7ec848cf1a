//! `modalspace run`: build a case, design its controllers, and report.

use crate::case::Case;
use crate::check::check_report;
use crate::designs::design_all;
use crate::error::CliError;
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
    let (loops, _) = design_all(case, plant)?;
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
    for n in &case.notes {
        println!("note: {n}");
    }
    for w in &warnings {
        println!("warning: {w}");
    }
    Ok(())
}
