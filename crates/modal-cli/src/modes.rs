//! `modalspace modes MODEL`: frequencies, damping, DOF layout and the
//! mass-normalisation check of a model.

use crate::case::{bracket_model, file_model, Case};
use crate::error::CliError;
use crate::examples;
use crate::ui::Ui;
use modal_core::model::{Dof, ModalModel};
use modal_core::structures::FeBeam;
use serde::Serialize;
use std::path::Path;

/// The machine-readable modes report.
#[derive(Debug, Serialize)]
pub struct ModesReport {
    /// Where the model came from.
    pub source: String,
    /// Number of nodes.
    pub n_nodes: usize,
    /// Node id range (first, last).
    pub node_ids: (u64, u64),
    /// DOF labels per node.
    pub dofs: Vec<String>,
    /// (mode, frequency Hz, damping ratio).
    pub modes: Vec<(u32, f64, f64)>,
    /// The mass-normalisation check, in words.
    pub mass_normalisation: String,
    /// Reader notes.
    pub notes: Vec<String>,
}

/// Mass normalisation of a uniform beam's y shapes by the trapezoid rule on
/// the nodes: max over modes of |m' integral phi^2 dx - 1|.
fn beam_generalised_mass_error(model: &ModalModel, mass_per_length: f64, length_m: f64) -> Option<f64> {
    let n = model.n_nodes();
    let dx = length_m / (n - 1) as f64;
    let mut worst: f64 = 0.0;
    for j in 0..model.n_modes() {
        let mut sum = 0.0;
        for (i, &id) in model.node_ids().iter().enumerate() {
            let phi = model.mode_shape(id, Dof::Y).ok()?[j];
            let w = if i == 0 || i == n - 1 { 0.5 } else { 1.0 };
            sum += w * phi * phi * dx;
        }
        worst = worst.max((mass_per_length * sum - 1.0).abs());
    }
    Some(worst)
}

/// Resolves MODEL and builds its report.
/// `strict`: see [`file_model`].
pub fn report(name: &str, strict: bool) -> Result<(ModalModel, ModesReport), CliError> {
    let (model, source, check, notes) = match name {
        "beam" | "ssb" => {
            let case = Case::parse("[model]\nsource = \"beam\"\n", "built-in beam")?;
            let (m, d, _) = case.build_model(Path::new("."))?;
            let beam = modal_core::structures::Beam::THESIS;
            let err = beam_generalised_mass_error(&m, beam.mass_per_length(), beam.length_m);
            let check = match err {
                Some(e) => format!(
                    "analytic shapes sqrt(2/(m' L)) sin(r pi x/L): |m' int phi^2 dx - 1| <= {e:.1e} (trapezoid on the nodes)"
                ),
                None => "analytic shapes (not checked)".into(),
            };
            (m, d, check, vec![])
        }
        "fe-beam" => {
            let solved = FeBeam::thesis().solve(6, 0.01).map_err(|e| CliError::of(&e))?;
            let check = format!(
                "max |Phi^T M Phi - I| = {:.1e} with the assembled consistent mass matrix",
                solved.mass_normalisation_error()
            );
            (
                solved.model,
                "FE beam (thesis: 20 Timoshenko elements, pinned-pinned)".into(),
                check,
                vec![],
            )
        }
        "bracket" => {
            let (m, notes) = bracket_model().map_err(CliError::Input)?;
            (
                m,
                "CalculiX bracket (built in, tests/fixtures/bracket)".into(),
                "CalculiX *FREQUENCY writes mass-normalised shapes (generalised mass 1 in bracket.dat)".into(),
                notes,
            )
        }
        n if examples::lookup(n).is_some() => {
            let case = Case::parse(examples::lookup(n).unwrap_or_default(), &format!("example {n}"))?;
            let (m, d, notes) = case.build_model(Path::new("."))?;
            (
                m,
                format!("example {n}: {d}"),
                "as its source (see `modalspace modes <source>`)".into(),
                notes,
            )
        }
        path => {
            let (m, mut notes) = file_model(Path::new(path), strict).map_err(CliError::Input)?;
            let check = notes.remove(0);
            (m, format!("file {path}"), check, notes)
        }
    };
    let ids = model.node_ids();
    let rep = ModesReport {
        source,
        n_nodes: model.n_nodes(),
        node_ids: (ids.first().copied().unwrap_or(0), ids.last().copied().unwrap_or(0)),
        dofs: model.dofs().iter().map(|d| d.as_str().to_string()).collect(),
        modes: model
            .frequencies_hz()
            .iter()
            .enumerate()
            .map(|(j, &f)| (model.mode_numbers()[j], f, model.damping()[j]))
            .collect(),
        mass_normalisation: check,
        notes,
    };
    Ok((model, rep))
}

/// `modalspace modes`.
pub fn run(name: &str, strict: bool, ui: &Ui, out: Option<&Path>) -> Result<(), CliError> {
    let (model, rep) = report(name, strict)?;
    let json = serde_json::to_string_pretty(&rep).map_err(|e| CliError::Computation(e.to_string()))?;
    if let Some(dir) = out {
        crate::outdir::stage(dir, |tmp| {
            std::fs::write(tmp.join("summary.json"), &json).map_err(|e| CliError::Input(e.to_string()))?;
            crate::plots::mode_shapes(tmp, &model)
        })?;
    }
    if ui.json {
        println!("{json}");
        return Ok(());
    }
    if ui.quiet {
        return Ok(());
    }
    println!("{}", ui.bold(&format!("model: {}", rep.source)));
    println!(
        "{} nodes (ids {}..{}), DOFs per node: {}",
        rep.n_nodes,
        rep.node_ids.0,
        rep.node_ids.1,
        rep.dofs.join(", ")
    );
    println!("mass normalisation: {}", rep.mass_normalisation);
    println!();
    println!("{:>5} {:>12} {:>8}", "mode", "f (Hz)", "zeta");
    for (m, f, z) in &rep.modes {
        println!("{m:>5} {f:>12.3} {z:>8.4}");
    }
    for n in &rep.notes {
        println!("note: {n}");
    }
    if let Some(dir) = out {
        println!("wrote {}", dir.display());
    }
    Ok(())
}
