//! What `modalspace run` computes and reports: design every controller of a
//! case, simulate and compute the FRFs (`compute`), the JSON summary and
//! the terminal table (`print_run`).

use crate::case::{Built, Case};
use crate::check::check_report;
use crate::designs::{design_all, observer_label, Loop};
use crate::error::CliError;
use crate::margins::MarginsJson;
use crate::performance::{allocation_runs, reductions, simulate_run, AllocationFigures, RunFigures};
use crate::runs::runs;
use crate::ui::Ui;
use modal_core::analysis::frf::{closed_loop_frf, logspace, plant_frf, ClosedLoopOutput, PlantInput, ResolventMethod};
use modal_core::sim::Recorder;
use serde::Serialize;

/// One mode of the model.
#[derive(Debug, Serialize)]
pub struct ModeRow {
    /// Mode number.
    pub mode: u32,
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping: f64,
}

/// One closed-loop pole.
#[derive(Debug, Serialize)]
pub struct PoleRow {
    /// Re (1/s).
    pub re: f64,
    /// Im >= 0 (rad/s).
    pub im: f64,
    /// |pole| / 2 pi (Hz).
    pub natural_frequency_hz: f64,
    /// Damping ratio.
    pub damping: f64,
}

/// One resonance's reduction.
#[derive(Clone, Debug, Serialize)]
pub struct Reduction {
    /// Mode number.
    pub mode: u32,
    /// Open-loop peak frequency (Hz).
    pub open_hz: f64,
    /// Open-loop peak (dB re 1 sensor unit / N).
    pub open_db: f64,
    /// Closed-loop peak in the band (dB).
    pub closed_db: f64,
    /// open - closed (dB), positive is a reduction.
    pub reduction_db: f64,
}

/// One designed loop.
#[derive(Debug, Serialize)]
pub struct Design {
    /// Label.
    pub label: String,
    /// Closed loop stable (all modelled modes, spillover included).
    pub stable: bool,
    /// Largest real part of the closed-loop eigenvalues (1/s); negative is stable.
    pub max_real_part: f64,
    /// Gain K (n_actuators rows of 2 m_o), u = -K x_hat.
    pub gain: Vec<Vec<f64>>,
    /// Modes of the controller state.
    pub state_modes: Vec<u32>,
    /// Closed-loop poles with Im >= 0, by natural frequency.
    pub poles: Vec<PoleRow>,
    /// The regulator's poles (true-state feedback on the controlled modes,
    /// by natural frequency): the damping the design achieves.
    pub regulator_poles: Vec<PoleRow>,
    /// Open-loop maximum minus closed-loop maximum of |H| over the whole FRF
    /// band (dB), first disturbance to first sensor: a new resonance (an
    /// observer pole, a shifted mode) shows here and not in `reductions`.
    pub band_peak_reduction_db: Option<f64>,
    /// Resonance reductions at the first sensor (empty when unstable).
    pub reductions: Vec<Reduction>,
    /// The same at every sensor, by sensor name (compares placements:
    /// co-located, cross-axis, non-co-located).
    pub reductions_by_sensor: Vec<(String, Vec<Reduction>)>,
    /// Per run name: response figures (absent when unstable).
    pub runs: Vec<(String, RunFigures)>,
    /// With a prefilter (`stable` and `max_real_part` are then the filtered
    /// loop's): the verdict and largest real part (1/s) without it.
    pub unfiltered: Option<UnfilteredLoop>,
    /// With `[control] allocation`: per run name, the sampled controller
    /// with saturation and with the QP allocation.
    pub allocation: Vec<(String, Vec<AllocationFigures>)>,
    /// How far the structure may be from the model before the loop goes
    /// unstable (nominal model, controller and observer kept as designed).
    pub margins: MarginsJson,
}

/// The loop without its prefilter.
#[derive(Debug, Serialize)]
pub struct UnfilteredLoop {
    /// Stable.
    pub stable: bool,
    /// Largest real part (1/s).
    pub max_real_part: f64,
}

/// The whole machine-readable summary (summary.json, `--json`).
#[derive(Debug, Serialize)]
pub struct Summary {
    /// Case title.
    pub title: String,
    /// Model description.
    pub model: String,
    /// Number of nodes.
    pub n_nodes: usize,
    /// DOF labels.
    pub dofs: Vec<String>,
    /// Modes.
    pub modes: Vec<ModeRow>,
    /// Actuators, disturbances, sensors.
    pub actuators: Vec<String>,
    /// Disturbance names.
    pub disturbances: Vec<String>,
    /// Sensor names.
    pub sensors: Vec<String>,
    /// Controlled modes.
    pub controlled_modes: Vec<u32>,
    /// Observer description.
    pub observer: String,
    /// Sensor prefilter description, if any.
    pub prefilter: Option<String>,
    /// The open loop per run.
    pub open_loop: Vec<(String, RunFigures)>,
    /// Designs.
    pub designs: Vec<Design>,
    /// Every closed loop stable.
    pub all_stable: bool,
    /// Case notes and reader notes.
    pub notes: Vec<String>,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// Time series of one run: the open loop and each stable design.
pub struct RunSeries {
    /// Run name.
    pub name: String,
    /// (label, record) with the open loop first.
    pub records: Vec<(String, Recorder)>,
}

/// The FRF of the first disturbance to every sensor, open loop and each
/// stable design, as magnitudes (dB).
pub struct FrfTable {
    /// Frequencies (Hz).
    pub freqs_hz: Vec<f64>,
    /// Sensor names.
    pub sensors: Vec<String>,
    /// (label, per sensor the dB values).
    pub curves: Vec<(String, Vec<Vec<f64>>)>,
}

/// What a command computes.
#[derive(Clone, Copy, Debug)]
pub struct Work {
    /// Time simulations.
    pub simulate: bool,
    /// FRFs.
    pub frf: bool,
}

/// Everything computed for a case.
pub struct Outcome {
    /// The summary.
    pub summary: Summary,
    /// Time series per run.
    pub series: Vec<RunSeries>,
    /// FRFs.
    pub frf: Option<FrfTable>,
    /// The designs with their closed loops.
    pub loops: Vec<Loop>,
    /// Printable check report.
    pub check_text: String,
}

fn pole_rows(cl: &modal_core::analysis::closed_loop::ClosedLoop) -> Vec<PoleRow> {
    cl.poles
        .iter()
        .map(|p| PoleRow {
            re: p.pole.re,
            im: p.pole.im,
            natural_frequency_hz: p.natural_frequency_hz,
            damping: p.damping,
        })
        .collect()
}

/// Computes everything `work` asks for.
pub fn compute(case: &Case, built: &Built, work: Work, ui: &Ui) -> Result<Outcome, CliError> {
    let (model, plant) = (&built.model, &built.plant);
    let (check_text, mut warnings, margins) = check_report(case, plant)?;
    let (loops, obs) = design_all(case, plant)?;
    let controlled: Vec<u32> = case.control.as_ref().map_or_else(Vec::new, |c| c.modes.clone());
    let run_list = if work.simulate { runs(case, plant)? } else { vec![] };
    let n_jobs = (run_list.len() * (loops.len() + 1) + usize::from(work.frf)) as u64;
    let bar = ui.progress(n_jobs, "simulating");
    let mut series = Vec::new();
    let mut open_loop = Vec::new();
    let mut loop_runs: Vec<Vec<(String, RunFigures)>> = vec![vec![]; loops.len()];
    let mut loop_allocs: Vec<Vec<(String, Vec<AllocationFigures>)>> = (0..loops.len()).map(|_| vec![]).collect();
    let allocation = match case.control.as_ref().and_then(|c| c.allocation) {
        None => None,
        Some(m) => {
            let Some(o) = &obs else {
                return Err(case.err(
                    "control.allocation",
                    "needs an observer (the sampled controller reads sensors)",
                ));
            };
            if !built.limits_n.iter().all(|l| l.is_finite()) {
                return Err(case.err("control.allocation", "needs a limit_n on every actuator"));
            }
            Some((m, o))
        }
    };
    for run in &run_list {
        let mut records = Vec::new();
        let (rec, fig) = simulate_run(case, plant, &built.limits_n, None, None, run)?;
        bar.inc(1);
        records.push(("open loop".to_string(), rec));
        open_loop.push((run.name.clone(), fig));
        for (i, l) in loops.iter().enumerate() {
            if l.closed.is_stable(1e-9) {
                let (rec, fig) = simulate_run(case, plant, &built.limits_n, Some(l), obs.as_ref(), run)?;
                records.push((l.label.clone(), rec));
                loop_runs[i].push((run.name.clone(), fig));
                if let Some((method, o)) = allocation {
                    let figs = allocation_runs(case, plant, &built.limits_n, l, o, run, method)?;
                    loop_allocs[i].push((run.name.clone(), figs));
                }
            }
            bar.inc(1);
        }
        series.push(RunSeries {
            name: run.name.clone(),
            records,
        });
    }
    let frf = if work.frf && !plant.disturbance_names().is_empty() && !plant.sensor_names().is_empty() {
        let f = model.frequencies_hz();
        let sec = case.frf.as_ref();
        let f0 = sec.and_then(|s| s.f0_hz).unwrap_or(0.5 * f[0]);
        let f1 = sec.and_then(|s| s.f1_hz).unwrap_or(1.5 * f[f.len() - 1]);
        let points = sec.map_or(2000, |s| s.points);
        if !(f0 > 0.0 && f1 > f0 && points >= 2) {
            return Err(case.err(
                "frf.f0_hz",
                format!("need 0 < f0_hz < f1_hz and points >= 2, got {f0}, {f1}, {points}"),
            ));
        }
        let freqs = logspace(f0, f1, points);
        let ns = plant.sensor_names().len();
        let open =
            plant_frf(plant, PlantInput::Disturbance, &freqs).map_err(|e| case.run_err("frf", "open-loop FRF", &e))?;
        let mut curves = vec![(
            "open loop".to_string(),
            (0..ns).map(|s| open.magnitude_db(s, 0)).collect(),
        )];
        for l in loops.iter().filter(|l| l.closed.is_stable(1e-9)) {
            let h = closed_loop_frf(&l.closed, ClosedLoopOutput::Sensors, &freqs, ResolventMethod::Auto)
                .map_err(|e| case.run_err("frf", &format!("{}: FRF", l.label), &e))?;
            curves.push((l.label.clone(), (0..ns).map(|s| h.magnitude_db(s, 0)).collect()));
        }
        bar.inc(1);
        Some(FrfTable {
            freqs_hz: freqs,
            sensors: plant.sensor_names().to_vec(),
            curves,
        })
    } else {
        None
    };
    bar.finish_and_clear();
    let mut designs = Vec::new();
    for (i, l) in loops.iter().enumerate() {
        let mut by_sensor = Vec::new();
        for (j, name) in plant.sensor_names().iter().enumerate() {
            let red: Vec<Reduction> = match reductions(plant, l, j)? {
                Ok(peaks) => peaks
                    .iter()
                    .map(|m| Reduction {
                        mode: m.mode,
                        open_hz: m.open_hz,
                        open_db: m.open_db,
                        closed_db: m.closed_db,
                        reduction_db: m.reduction_db,
                    })
                    .collect(),
                Err(_) => vec![],
            };
            by_sensor.push((name.clone(), red));
        }
        let red = by_sensor.first().map(|r| r.1.clone()).unwrap_or_default();
        let band_peak_reduction_db = frf.as_ref().and_then(|t| {
            let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let open = max(&t.curves[0].1[0]);
            t.curves.iter().find(|c| c.0 == l.label).map(|c| open - max(&c.1[0]))
        });
        let stable = l.closed.is_stable(1e-9);
        if !stable {
            warnings.push(format!(
                "{}: the closed loop is unstable (eigenvalue with real part {:+.3} 1/s): spillover",
                l.label, l.closed.max_real_part
            ));
        }
        designs.push(Design {
            label: l.label.clone(),
            stable,
            max_real_part: l.closed.max_real_part,
            gain: (0..l.k.nrows())
                .map(|r| (0..l.k.ncols()).map(|c| l.k[(r, c)]).collect())
                .collect(),
            state_modes: l.state_modes.clone(),
            poles: pole_rows(&l.closed),
            regulator_poles: pole_rows(&l.regulator),
            band_peak_reduction_db,
            reductions: red,
            reductions_by_sensor: by_sensor,
            runs: std::mem::take(&mut loop_runs[i]),
            allocation: std::mem::take(&mut loop_allocs[i]),
            unfiltered: l.unfiltered.as_ref().map(|u| UnfilteredLoop {
                stable: u.is_stable(1e-9),
                max_real_part: u.max_real_part,
            }),
            margins: MarginsJson::new(&margins[i], plant.actuator_names()),
        });
    }
    warnings.dedup();
    let mut notes = case.notes.clone();
    notes.extend(built.model_notes.iter().cloned());
    let summary = Summary {
        title: case.title.clone().unwrap_or_else(|| "case".into()),
        model: built.model_description.clone(),
        n_nodes: model.n_nodes(),
        dofs: model.dofs().iter().map(|d| d.as_str().to_string()).collect(),
        modes: model
            .frequencies_hz()
            .iter()
            .enumerate()
            .map(|(j, &f)| ModeRow {
                mode: model.mode_numbers()[j],
                frequency_hz: f,
                damping: model.damping()[j],
            })
            .collect(),
        actuators: plant.actuator_names().to_vec(),
        disturbances: plant.disturbance_names().to_vec(),
        sensors: plant.sensor_names().to_vec(),
        controlled_modes: controlled,
        observer: observer_label(case),
        prefilter: case
            .control
            .as_ref()
            .and_then(|c| c.prefilter.as_ref())
            .map(|p| p.label()),
        open_loop,
        all_stable: designs.iter().all(|d| d.stable),
        designs,
        notes,
        warnings,
    };
    Ok(Outcome {
        summary,
        series,
        frf,
        loops,
        check_text,
    })
}

/// Prints the model, the state space, the check report, the poles and the
/// performance table of `out`.
pub fn print_run(case: &Case, built: &Built, out: &Outcome, ui: &Ui) {
    let (model, plant) = (&built.model, &built.plant);
    let s = &out.summary;
    println!("{}", ui.bold(&format!("modalspace: {}", s.title)));
    println!(
        "model: {}, {} nodes, DOFs {}, {} modes",
        s.model,
        s.n_nodes,
        s.dofs.join(", "),
        model.n_modes()
    );
    println!();
    println!("{:>5} {:>12} {:>14} {:>8}", "mode", "f (Hz)", "omega (rad/s)", "zeta");
    for (j, m) in s.modes.iter().enumerate() {
        println!(
            "{:>5} {:>12.3} {:>14.2} {:>8.3}",
            m.mode,
            m.frequency_hz,
            model.omega()[j],
            m.damping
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
    if m <= 12 {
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
    }
    println!();
    print!("{}", out.check_text);
    if !s.designs.is_empty() {
        println!();
        println!("Observer: {}", s.observer);
        println!("Achieved closed-loop poles (natural frequency Hz / damping), first four:");
        for d in &s.designs {
            let poles: Vec<String> = d
                .poles
                .iter()
                .take(4)
                .map(|p| format!("{:.2} Hz / {:.4}", p.natural_frequency_hz, p.damping))
                .collect();
            println!("  {:<40} {}", d.label, poles.join(", "));
        }
        print_table(case, out, ui);
        if s.sensors.len() > 1 {
            println!();
            println!("Resonance peak reduction (dB) at every sensor:");
            for d in s.designs.iter().filter(|d| d.stable) {
                println!("  {}", d.label);
                for (name, red) in &d.reductions_by_sensor {
                    let r: Vec<String> = red
                        .iter()
                        .map(|m| format!("{}: {:+.1}", m.mode, m.reduction_db))
                        .collect();
                    println!("    {name:<28} {}", r.join("  "));
                }
            }
        }
    }
    for n in &s.notes {
        println!("note: {n}");
    }
    for w in &s.warnings {
        println!("{}", ui.warn(&format!("warning: {w}")));
    }
}

/// The terminal summary table: per controller and run, peak response,
/// settling, peak force, dB reduction per resonance, damping and margin.
fn print_table(case: &Case, out: &Outcome, ui: &Ui) {
    let s = &out.summary;
    let sensor = s.sensors.first().cloned().unwrap_or_default();
    let dist = s.disturbances.first().cloned().unwrap_or_default();
    let unit = "sensor units";
    let _ = case;
    let runs: Vec<&str> = s.open_loop.iter().map(|(n, _)| n.as_str()).collect();
    if runs.is_empty() {
        println!();
        println!("Performance ({dist} -> {sensor}):");
        println!(
            "  {:<40} {:>10} {:>10}  resonance peak reduction (dB) per mode",
            "controller", "margin", "damping"
        );
        for d in &s.designs {
            println!("  {:<40} {}", d.label, reduction_text(d, ui));
        }
        return;
    }
    for run in runs {
        println!();
        println!("Performance, run {run} ({dist} -> {sensor}; response in {unit}):");
        println!(
            "  {:<40} {:>11} {:>10} {:>14} {:>11} {:>9}  resonance peak reduction (dB) per mode | over the band",
            "controller", "peak", "settle (s)", "peak force (N)", "margin(1/s)", "damping"
        );
        let fig = |f: Option<&RunFigures>| match f {
            Some(f) => (
                format!("{:.4e}", f.peak),
                f.settling_s.map_or("-".to_string(), |t| format!("{t:.4}")),
                format!("{:.4}", f.peak_force_n),
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        let open = s.open_loop.iter().find(|(n, _)| n == run).map(|(_, f)| f);
        let (p, t, _) = fig(open);
        println!("  {:<40} {p:>11} {t:>10} {:>14}", "open loop", "0");
        for d in &s.designs {
            let f = d.runs.iter().find(|(n, _)| n == run).map(|(_, f)| f);
            let (p, t, force) = fig(f);
            println!(
                "  {:<40} {p:>11} {t:>10} {force:>14} {}",
                d.label,
                reduction_text(d, ui)
            );
            if let Some((_, figs)) = d.allocation.iter().find(|(n, _)| n == run) {
                let row: Vec<String> = figs
                    .iter()
                    .map(|a| {
                        format!(
                            "{}{}: peak force {:.4} N, RMS residual {:.4e}, peak {:.4e}",
                            a.method,
                            if a.chosen { " (chosen)" } else { "" },
                            a.peak_force_n,
                            a.rms_residual,
                            a.peak
                        )
                    })
                    .collect();
                println!("    sampled, allocated: {}", row.join("; "));
            }
        }
    }
}

fn reduction_text(d: &Design, ui: &Ui) -> String {
    let damping = d
        .regulator_poles
        .iter()
        .map(|p| format!("{:.3}", p.damping))
        .collect::<Vec<_>>()
        .join(",");
    if !d.stable {
        return ui.warn(&format!(
            "{:>11.3} {damping:>9}  UNSTABLE (real part {:+.3} 1/s): no dB figure",
            d.max_real_part, d.max_real_part
        ));
    }
    let red = d
        .reductions
        .iter()
        .map(|m| format!("{}: {:+.1}", m.mode, m.reduction_db))
        .collect::<Vec<_>>()
        .join("  ");
    let band = d
        .band_peak_reduction_db
        .map_or(String::new(), |b| format!("  | band max {b:+.1}"));
    format!("{:>11.3} {damping:>9}  {red}{band}", d.max_real_part)
}
