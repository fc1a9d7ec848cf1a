//! `modalspace run` on the built-in default case.

use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::FeBeam;
use std::fmt;

/// A CLI failure with its exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: exit code 2.
    Input(String),
    /// A failure of the computation: exit code 1.
    Computation(String),
}

impl CliError {
    /// 2 for bad input, 1 for a failed computation.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Computation(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Computation(m) => f.write_str(m),
        }
    }
}

/// The thesis 5.2.2.1 set-up: FE beam (20 Timoshenko elements, pinned-pinned),
/// 6 modes at 1 % damping, disturbance at node 6, actuator at node 11,
/// displacement sensor at node 10.
pub fn run_default() -> Result<(), CliError> {
    let fe = FeBeam::thesis();
    let modes = fe.solve(6, 0.01).map_err(|e| CliError::Computation(e.to_string()))?;
    let model = &modes.model;
    println!("modalspace: thesis 5.2.2.1 beam (aluminium, L = 1 m, 0.1 m x 0.01 m, pinned-pinned)");
    println!(
        "model: FE beam, {} Timoshenko elements, {} nodes, DOFs {}, mass-normalisation error {:.1e}",
        fe.n_elements,
        model.n_nodes(),
        model.dofs().iter().map(|d| d.as_str()).collect::<Vec<_>>().join(", "),
        modes.mass_normalisation_error()
    );
    println!();
    println!(
        "{:>5} {:>12} {:>14} {:>8} {:>14} {:>14}",
        "mode", "f (Hz)", "omega (rad/s)", "zeta", "phi(node 10)", "phi(node 11)"
    );
    let at = |node| {
        model
            .mode_shape(node, Dof::Y)
            .map_err(|e| CliError::Computation(e.to_string()))
    };
    let (p10, p11) = (at(10)?, at(11)?);
    for (j, f) in model.frequencies_hz().iter().enumerate() {
        println!(
            "{:>5} {:>12.3} {:>14.2} {:>8.3} {:>14.6} {:>14.6}",
            model.mode_numbers()[j],
            f,
            model.omega()[j],
            model.damping()[j],
            p10[j],
            p11[j]
        );
    }
    let act = [LoadPattern::point("actuator@11", 11, Dof::Y)];
    let dist = [LoadPattern::point("disturbance@6", 6, Dof::Y)];
    let sens = [Sensor::point("displacement@10", 10, Dof::Y, Quantity::Displacement)];
    let plant = ModalPlant::new(
        model,
        &PlantSpec {
            modes: None,
            actuators: &act,
            disturbances: &dist,
            sensors: &sens,
        },
    )
    .map_err(|e| CliError::Input(e.to_string()))?;
    let ss = plant.matrices();
    println!();
    println!(
        "state space: {} states (eta, eta_dot), {} actuator, {} disturbance, {} sensor",
        plant.n_states(),
        ss.b.ncols(),
        ss.b_w.ncols(),
        ss.c.nrows()
    );
    println!(
        "  A = [[0, I], [-diag(omega^2), -diag(2 zeta omega)]] ({0} x {0})",
        ss.a.nrows()
    );
    let row = |v: Vec<f64>| v.iter().map(|x| format!("{x:10.4}")).collect::<Vec<_>>().join(" ");
    println!(
        "  B lower half (actuator @ node 11):    {}",
        row((0..6).map(|r| ss.b[(6 + r, 0)]).collect())
    );
    println!(
        "  B_w lower half (disturbance @ node 6): {}",
        row((0..6).map(|r| ss.b_w[(6 + r, 0)]).collect())
    );
    println!(
        "  C (displacement @ node 10), eta part: {}",
        row((0..6).map(|r| ss.c[(0, r)]).collect())
    );
    println!("  D = {:.3e}", ss.d[(0, 0)]);
    let zero_modes: Vec<String> = (0..6)
        .filter(|&r| ss.b[(6 + r, 0)].abs() < 1e-9)
        .map(|r| plant.mode_numbers()[r].to_string())
        .collect();
    if !zero_modes.is_empty() {
        println!(
            "  note: the actuator at node 11 sits on a node of mode(s) {}: it cannot act on them",
            zero_modes.join(", ")
        );
    }
    Ok(())
}
