//! `modalspace place CASE`: where a case's actuators and sensors should go
//! to reach its controlled modes while leaving the other modes alone
//! (modal_core::design::placement: closed-form modal Gramians, greedy and a
//! clarabel relaxation with its upper bound).

use crate::case::Case;
use crate::error::CliError;
use crate::ui::Ui;
use modal_core::design::placement::{
    Candidate, Criterion, PlacementError, PlacementProblem, PlacementSettings, Ranking, Role, Selection,
};
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::Quantity;
use serde::Serialize;
use std::path::Path;

/// What the user asked of `place` beyond the case file.
#[derive(Debug, Clone)]
pub struct PlaceRequest {
    /// Target modes (default: the case's `control.modes`).
    pub targets: Option<Vec<u32>>,
    /// Number of actuators to choose (default: the case's count, at least 1).
    pub actuators: Option<usize>,
    /// Number of sensors to choose (default: the case's count, at least 1).
    pub sensors: Option<usize>,
    /// Candidate DOFs at every node (default: every DOF of the model).
    pub dofs: Option<Vec<String>>,
    /// lambda, the weight of the residual-mode (spillover) penalty.
    pub spillover_weight: f64,
    /// The set measure.
    pub criterion: Criterion,
    /// How many of the best single locations to list.
    pub top: usize,
}

/// One chosen set.
#[derive(Debug, Serialize)]
pub struct SetReport {
    /// (node id, DOF) chosen.
    pub chosen: Vec<(u64, String)>,
    /// The set measure (dimensionless).
    pub measure: f64,
    /// The relaxation's upper bound on every k-set's measure (relaxed only).
    pub upper_bound: Option<f64>,
    /// 100 (bound - measure) / |bound|: how far the set can be from the optimum.
    pub gap_percent: Option<f64>,
}

/// Placement for one role (actuators or sensors).
#[derive(Debug, Serialize)]
pub struct RoleReport {
    /// "actuator" or "sensor (displacement)" and so on.
    pub role: String,
    /// How many were chosen.
    pub k: usize,
    /// The best single locations: (node id, DOF, score, spillover).
    pub best_single: Vec<(u64, String, f64, f64)>,
    /// Greedy choice with single-swap improvement.
    pub greedy: SetReport,
    /// Convex relaxation (clarabel), rounded and improved by swaps.
    pub relaxed: SetReport,
}

/// The machine-readable placement report.
#[derive(Debug, Serialize)]
pub struct PlaceReport {
    /// The case's title or origin.
    pub case: String,
    /// Target modes (thesis numbering).
    pub targets: Vec<u32>,
    /// Residual modes (every other mode of the model).
    pub residual: Vec<u32>,
    /// Candidate locations considered (actuators, sensors).
    pub n_candidates: (usize, usize),
    /// Spillover weight lambda and criterion.
    pub spillover_weight: f64,
    /// "geomean" or "worst".
    pub criterion: String,
    /// Actuator placement.
    pub actuators: RoleReport,
    /// Sensor placement.
    pub sensors: RoleReport,
}

/// `flag` names the command-line option behind a bad count (`k`); other
/// request errors point at `control.modes`. The exit code is the error's kind.
fn placement_err(case: &Case, flag: &str, e: PlacementError) -> CliError {
    let msg = match &e {
        PlacementError::Solver(_) => e.to_string(),
        PlacementError::Argument(a) if a.arg() == "k" => format!("{flag}: {e}"),
        _ => case.message("control.modes", &e),
    };
    CliError::from_kind(modal_core::error::Classify::kind(&e), msg)
}

fn set_report(problem: &PlacementProblem, s: &Selection) -> SetReport {
    let chosen = s
        .indices
        .iter()
        .map(|&i| {
            let c = problem.candidates()[i];
            (c.node, c.dof.to_string())
        })
        .collect();
    SetReport {
        chosen,
        measure: s.measure,
        upper_bound: s.upper_bound,
        gap_percent: s.upper_bound.map(|b| {
            if b == 0.0 {
                0.0
            } else {
                100.0 * (b - s.measure) / b.abs()
            }
        }),
    }
}

fn role_report(
    problem: &PlacementProblem,
    ranking: &Ranking,
    role: &str,
    (k, flag): (usize, &str),
    top: usize,
    case: &Case,
) -> Result<RoleReport, CliError> {
    let best_single = ranking
        .order
        .iter()
        .take(top)
        .map(|&i| {
            let c = problem.candidates()[i];
            (c.node, c.dof.to_string(), ranking.score[i], ranking.spillover[i])
        })
        .collect();
    let greedy = problem.greedy(k).map_err(|e| placement_err(case, flag, e))?;
    let relaxed = problem.relaxed(k).map_err(|e| placement_err(case, flag, e))?;
    Ok(RoleReport {
        role: role.to_string(),
        k,
        best_single,
        greedy: set_report(problem, &greedy),
        relaxed: set_report(problem, &relaxed),
    })
}

/// Every node of the model at the DOFs `dofs` (the --dofs list), or at the
/// DOFs `case_dofs` the case's own actuators or sensors use (forces and
/// moments, or translations and rotations, are not compared with each
/// other unless asked), or at every DOF of the model.
fn candidates(
    case: &Case,
    model: &ModalModel,
    dofs: &Option<Vec<String>>,
    case_dofs: Vec<String>,
) -> Result<Vec<Candidate>, CliError> {
    let list: Vec<String> = match dofs {
        Some(list) => list.clone(),
        None => {
            let mut d = case_dofs;
            d.sort();
            d.dedup();
            if d.is_empty() {
                model.dofs().iter().map(|d| d.to_string()).collect()
            } else {
                d
            }
        }
    };
    let dofs: Vec<Dof> = list
        .iter()
        .map(|d| {
            let dof = d
                .parse::<Dof>()
                .map_err(|e| CliError::Input(e.with_arg("--dofs").to_string()))?;
            if model.dofs().contains(&dof) {
                Ok(dof)
            } else {
                Err(CliError::Input(case.message(
                    "model",
                    format!("DOF {d}: the model has no {dof} DOF (it has {:?})", model.dofs()),
                )))
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(model
        .node_ids()
        .iter()
        .flat_map(|&node| dofs.iter().map(move |&dof| Candidate { node, dof }))
        .collect())
}

/// A score-vs-node curve: label, one score per node in node order.
type ScoreCurve = (String, Vec<f64>);

/// The DOF labels a case pattern uses (`dof`, or those of its `entries`).
fn pattern_dofs(dof: &Option<Dof>, entries: &Option<Vec<(u64, String, f64)>>) -> Vec<String> {
    dof.iter()
        .map(Dof::to_string)
        .chain(entries.iter().flatten().map(|e| e.1.clone()))
        .collect()
}

/// Runs the placement and returns the report plus, for beams, the
/// score-vs-x curves (label, score per node) of each candidate DOF.
pub fn report(
    case: &Case,
    base: &Path,
    origin: &str,
    req: &PlaceRequest,
) -> Result<(PlaceReport, ModalModel, Vec<ScoreCurve>), CliError> {
    let (model, _, _) = case.build_model(base)?;
    let targets = match &req.targets {
        Some(t) => t.clone(),
        None => case.control.as_ref().map(|c| c.modes.clone()).unwrap_or_default(),
    };
    if targets.is_empty() {
        return Err(CliError::Input(format!(
            "{origin}: no target modes: give --targets or a [control] section with `modes`"
        )));
    }
    let settings = PlacementSettings {
        spillover_weight: req.spillover_weight,
        criterion: req.criterion,
        ..PlacementSettings::default()
    };
    let act_dofs = case
        .actuators
        .iter()
        .flat_map(|a| pattern_dofs(&a.dof, &a.entries))
        .collect();
    let sen_dofs = case
        .sensors
        .iter()
        .flat_map(|a| pattern_dofs(&a.dof, &a.entries))
        .collect();
    let act_cands = candidates(case, &model, &req.dofs, act_dofs)?;
    let sen_cands = candidates(case, &model, &req.dofs, sen_dofs)?;
    let quantity = case.sensors.first().map_or(Quantity::Displacement, |s| s.quantity);
    let k_act = req.actuators.unwrap_or(case.actuators.len().max(1));
    let k_sens = req.sensors.unwrap_or(case.sensors.len().max(1));

    let act = PlacementProblem::new(&model, &targets, None, Some(&act_cands), Role::Actuator, settings)
        .map_err(|e| placement_err(case, "--targets", e))?;
    let sen = PlacementProblem::new(
        &model,
        &targets,
        None,
        Some(&sen_cands),
        Role::Sensor(quantity),
        settings,
    )
    .map_err(|e| placement_err(case, "--targets", e))?;
    let act_rank = act.rank();
    let sen_rank = sen.rank();
    let rep = PlaceReport {
        case: case.title.clone().unwrap_or_else(|| origin.to_string()),
        targets: act.targets().to_vec(),
        residual: act.residual().to_vec(),
        n_candidates: (act_cands.len(), sen_cands.len()),
        spillover_weight: req.spillover_weight,
        criterion: req.criterion.to_string(),
        actuators: role_report(&act, &act_rank, "actuators", (k_act, "--actuators"), req.top, case)?,
        sensors: role_report(
            &sen,
            &sen_rank,
            &format!("sensors ({})", quantity.as_str()),
            (k_sens, "--sensors"),
            req.top,
            case,
        )?,
    };
    // Score per node for each candidate DOF (actuators), in node order.
    let mut curves = Vec::new();
    let dofs: Vec<Dof> = {
        let mut d: Vec<Dof> = act_cands.iter().map(|c| c.dof).collect();
        d.dedup();
        d.sort_by_key(|d| d.to_string());
        d.dedup();
        d
    };
    for dof in dofs {
        let score: Vec<f64> = model
            .node_ids()
            .iter()
            .map(|&n| {
                act_cands
                    .iter()
                    .position(|c| c.node == n && c.dof == dof)
                    .map_or(f64::NAN, |i| act_rank.score[i])
            })
            .collect();
        curves.push((format!("actuator score, {dof}"), score));
    }
    Ok((rep, model, curves))
}

fn print_set(name: &str, s: &SetReport) {
    let chosen: Vec<String> = s.chosen.iter().map(|(n, d)| format!("{d}@{n}")).collect();
    let bound = match (s.upper_bound, s.gap_percent) {
        (Some(b), Some(g)) => format!("  (bound {b:.4}, at most {g:.1} % from the optimum)"),
        _ => String::new(),
    };
    println!("  {name:<8} {:<32} measure {:.4}{bound}", chosen.join(", "), s.measure);
}

fn print_role(ui: &Ui, r: &RoleReport) {
    println!("{}", ui.bold(&format!("{} (k = {})", r.role, r.k)));
    println!("  best single locations (score = target measure - lambda x spillover):");
    for (node, dof, score, spill) in &r.best_single {
        println!("    {dof:>3}@{node:<8} score {score:>8.4}   spillover {spill:>7.4}");
    }
    print_set("greedy", &r.greedy);
    print_set("relaxed", &r.relaxed);
}

/// `modalspace place`.
pub fn run(
    case: &Case,
    base: &Path,
    origin: &str,
    req: &PlaceRequest,
    ui: &Ui,
    out: Option<&Path>,
) -> Result<(), CliError> {
    let (rep, model, curves) = report(case, base, origin, req)?;
    let json = serde_json::to_string_pretty(&rep).map_err(|e| CliError::Computation(e.to_string()))?;
    if let Some(dir) = out {
        crate::outdir::stage(dir, |tmp| {
            std::fs::write(tmp.join("summary.json"), &json).map_err(|e| CliError::Input(e.to_string()))?;
            crate::plots::placement_scores(tmp, &model, &curves)
        })?;
    }
    if ui.json {
        println!("{json}");
        return Ok(());
    }
    if ui.quiet {
        return Ok(());
    }
    println!(
        "{}",
        ui.bold(&format!(
            "placement for {}: target modes {:?}, residual modes {:?}, {} actuator and {} sensor candidates, lambda = {}, criterion {}",
            rep.case, rep.targets, rep.residual, rep.n_candidates.0, rep.n_candidates.1, rep.spillover_weight, rep.criterion
        ))
    );
    print_role(ui, &rep.actuators);
    print_role(ui, &rep.sensors);
    if let Some(dir) = out {
        println!("wrote {}", dir.display());
    }
    Ok(())
}
