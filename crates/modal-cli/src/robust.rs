//! `modalspace robust`: the margins of every designed loop, a Monte-Carlo
//! over the case's `[robustness]` section, the worst case, plots.

use crate::case::{Built, Case, RobustnessSection};
use crate::designs::design_all;
use crate::error::CliError;
use crate::margins::{fragile_warning, problem, uncertainty, MarginsJson};
use crate::ui::Ui;
use modal_core::analysis::robust::{MonteCarlo, RobustProblem, Sample, ShiftMargin, WorstCase};
use modal_core::plant::ModalPlant;
use serde::Serialize;
use std::path::Path;

/// One loop's result of `modalspace robust`.
#[derive(Debug, Serialize)]
pub struct LoopRobustness {
    /// Label.
    pub label: String,
    /// Nominal verdict.
    pub stable: bool,
    /// Largest real part of the nominal loop (1/s).
    pub max_real_part: f64,
    /// Margins of the nominal loop.
    pub margins: MarginsJson,
    /// Monte-Carlo summary.
    pub monte_carlo: MonteCarloJson,
    /// Worst case over the uncertainty box.
    pub worst_case: Option<WorstCaseJson>,
}

/// Monte-Carlo summary in JSON.
#[derive(Debug, Serialize)]
pub struct MonteCarloJson {
    /// Samples.
    pub n_samples: usize,
    /// Seed.
    pub seed: u64,
    /// Unstable samples.
    pub n_unstable: usize,
    /// Probability of instability.
    pub probability_unstable: f64,
    /// 95 % Wilson interval.
    pub confidence_95: (f64, f64),
    /// Percentiles of the largest real part (1/s): (p5, p50, p95).
    pub max_real_part: (f64, f64, f64),
    /// Per controlled mode: (mode, p5, p50, p95) of the reduction (dB).
    pub reductions_db: Vec<(u32, f64, f64, f64)>,
    /// The worst sample: index and seed (rebuild it with the same case).
    pub worst_index: Option<u64>,
    /// Seed of the worst sample.
    pub worst_seed: Option<u64>,
    /// Largest real part of the worst sample (1/s).
    pub worst_max_real_part: Option<f64>,
}

impl MonteCarloJson {
    fn new(mc: &MonteCarlo) -> Self {
        let p = |x: &modal_core::analysis::robust::Percentiles| (x.p5, x.p50, x.p95);
        Self {
            n_samples: mc.n_samples,
            seed: mc.seed,
            n_unstable: mc.n_unstable,
            probability_unstable: mc.probability_unstable,
            confidence_95: mc.confidence_95,
            max_real_part: p(&mc.max_real_part),
            reductions_db: mc.reductions_db.iter().map(|(m, x)| (*m, x.p5, x.p50, x.p95)).collect(),
            worst_index: mc.worst.as_ref().map(|w| w.index),
            worst_seed: mc.worst.as_ref().map(|w| w.seed),
            worst_max_real_part: mc.worst.as_ref().map(|w| w.max_real_part),
        }
    }
}

/// The worst case in JSON.
#[derive(Debug, Serialize)]
pub struct WorstCaseJson {
    /// Largest real part found (1/s).
    pub max_real_part: f64,
    /// Stable there (with the delay bound; the sampled loop's verdict when
    /// there is one).
    pub stable: bool,
    /// Spectral radius of the sampled loop there (null without one).
    pub spectral_radius: Option<f64>,
    /// Relative frequency error per mode there.
    pub frequency: Vec<f64>,
    /// Relative damping error per mode there.
    pub damping: Vec<f64>,
    /// Closed-loop evaluations used.
    pub evaluations: usize,
}

impl WorstCaseJson {
    fn new(w: &WorstCase) -> Self {
        Self {
            max_real_part: w.max_real_part,
            stable: w.stable,
            spectral_radius: w.spectral_radius.is_finite().then_some(w.spectral_radius),
            frequency: w.perturbation.frequency.clone(),
            damping: w.perturbation.damping.clone(),
            evaluations: w.evaluations,
        }
    }
}

/// `modalspace robust` summary.
#[derive(Debug, Serialize)]
pub struct RobustSummary {
    /// Case title.
    pub title: String,
    /// The uncertainty as given (relative bounds; delay in s).
    pub uncertainty: Vec<(String, f64)>,
    /// Modes added beyond the design model.
    pub residual_modes: Vec<u32>,
    /// Per designed loop.
    pub designs: Vec<LoopRobustness>,
    /// Warnings.
    pub warnings: Vec<String>,
}

struct LoopRun {
    shift: ShiftMargin,
    problem: RobustProblem,
    samples: Vec<Sample>,
}

/// `modalspace robust`.
pub fn run(
    case: &Case,
    base: &Path,
    ui: &Ui,
    out_dir: Option<&Path>,
    samples: Option<usize>,
    seed: Option<u64>,
) -> Result<(), CliError> {
    let built = case.build(base)?;
    let section: RobustnessSection = case.robustness.clone().unwrap_or_default();
    let u = uncertainty(case)?;
    let n = samples.or(section.samples).unwrap_or(1000);
    if n == 0 {
        return Err(case.err("robustness.samples", "expected >= 1"));
    }
    let seed = seed.or(section.seed).unwrap_or(0);
    let residual = residual_plant(case, base, &built, section.residual_modes)?;
    let (loops, obs) = design_all(case, &built.plant)?;
    if loops.is_empty() {
        return Err(CliError::Input(
            "the case designs no controller ([control] with controllers): nothing to analyse".into(),
        ));
    }
    let bar = ui.progress(loops.len() as u64, "robustness");
    let mut designs = Vec::new();
    let mut runs = Vec::new();
    let mut warnings = Vec::new();
    for l in &loops {
        let p = problem(case, &built.plant, residual.as_ref(), l, obs.as_ref(), u)?;
        let m = p
            .margins()
            .map_err(|e| case.run_err("robustness", &format!("{}: margins", l.label), &e))?;
        let (mc, s) = p
            .monte_carlo(n, seed)
            .map_err(|e| case.run_err("robustness", &format!("{}: Monte-Carlo", l.label), &e))?;
        let wc = mc.worst.as_ref().map(|w| p.worst_case(&p.sample_perturbation(w.seed)));
        if let Some(w) = fragile_warning(&l.label, &m) {
            warnings.push(w);
        }
        if mc.n_unstable > 0 {
            warnings.push(format!(
                "{}: {} of {} sampled structures are unstable (P = {:.3}, 95 % interval {:.3}-{:.3})",
                l.label, mc.n_unstable, mc.n_samples, mc.probability_unstable, mc.confidence_95.0, mc.confidence_95.1
            ));
        }
        designs.push(LoopRobustness {
            label: l.label.clone(),
            stable: m.stable,
            max_real_part: m.max_real_part,
            margins: MarginsJson::new(&m, built.plant.actuator_names()),
            monte_carlo: MonteCarloJson::new(&mc),
            worst_case: wc.as_ref().map(WorstCaseJson::new),
        });
        runs.push(LoopRun {
            shift: m.frequency_shift,
            problem: p,
            samples: s,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    let fields = [
        ("frequency", u.frequency),
        ("damping", u.damping),
        ("actuator_shape", u.actuator_shape),
        ("sensor_shape", u.sensor_shape),
        ("actuator_gain", u.actuator_gain),
        ("sensor_gain", u.sensor_gain),
        ("delay_s", u.delay_s),
    ];
    let summary = RobustSummary {
        title: case.title.clone().unwrap_or_else(|| "case".into()),
        uncertainty: fields
            .iter()
            .filter(|(_, p)| p.is_active())
            .map(|(k, p)| (k.to_string(), p.bound))
            .collect(),
        residual_modes: runs
            .first()
            .map(|r| {
                r.problem
                    .nominal()
                    .mode_numbers
                    .iter()
                    .copied()
                    .filter(|m| !built.plant.mode_numbers().contains(m))
                    .collect()
            })
            .unwrap_or_default(),
        designs,
        warnings,
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| CliError::Computation(e.to_string()))?;
    if let Some(dir) = out_dir {
        crate::outdir::stage(dir, |tmp| {
            std::fs::write(tmp.join("summary.json"), json.as_bytes())
                .map_err(|e| CliError::Input(format!("{}: {e}", tmp.display())))?;
            let series: Vec<crate::plots::RobustSeries> = runs
                .iter()
                .zip(&summary.designs)
                .map(|(r, d)| plot_series(r, &d.label, &built))
                .collect::<Result<_, _>>()?;
            crate::plots::robustness(tmp, &series)
        })?;
    }
    if ui.json {
        println!("{json}");
    } else if !ui.quiet {
        print_summary(&summary, n, seed, ui);
        if let Some(dir) = out_dir {
            println!("wrote {}", dir.display());
        }
    }
    Ok(())
}

/// The plant of the case built with `residual_modes` modes (the extra ones
/// join every structure), if asked for.
fn residual_plant(
    case: &Case,
    base: &Path,
    built: &Built,
    residual_modes: Option<usize>,
) -> Result<Option<ModalPlant>, CliError> {
    let Some(n) = residual_modes else { return Ok(None) };
    if n <= built.plant.n_modes() {
        return Err(case.err(
            "robustness.residual_modes",
            format!(
                "expected more than the {} modes of the design model (model.n_modes)",
                built.plant.n_modes()
            ),
        ));
    }
    let big = case.build_with(base, Some(n))?;
    if big.plant.n_modes() <= built.plant.n_modes() {
        return Err(case.err(
            "robustness.residual_modes",
            format!("the model has only {} modes", big.plant.n_modes()),
        ));
    }
    Ok(Some(big.plant))
}

fn plot_series(run: &LoopRun, label: &str, built: &Built) -> Result<crate::plots::RobustSeries, CliError> {
    let (p, samples) = (&run.problem, &run.samples);
    let bound = p.uncertainty().frequency.bound;
    // Three times the frequency bound, and the margins found (within the
    // search range) with a fifth more.
    let (lo, hi) = p.options().shift_range;
    let found = [run.shift.low, run.shift.high]
        .into_iter()
        .flatten()
        .map(|f| 1.2 * (f - 1.0).abs())
        .fold(0.0, f64::max);
    let span = (3.0 * bound).max(0.05).max(found).min(1.0 - lo).min(hi - 1.0);
    let scales: Vec<f64> = (0..=200).map(|k| 1.0 - span + 2.0 * span * k as f64 / 200.0).collect();
    let curve = p
        .shift_curve(&scales)
        .map_err(|e| CliError::Computation(format!("{label}: {e}")))?;
    let f = built.model.frequencies_hz();
    let freqs = modal_core::analysis::frf::logspace(0.5 * f[0], 1.5 * f[f.len() - 1], 400);
    let mut bands = None;
    if p.options().reductions {
        let open = p.response_db(p.nominal(), 0.0, &freqs, false);
        // At most 200 stable samples for the percentile bands.
        let stable: Vec<&Sample> = samples.iter().filter(|s| s.stable).take(200).collect();
        if !stable.is_empty() {
            let curves: Vec<Vec<f64>> = stable
                .iter()
                .map(|s| {
                    let plant = p.perturbed(&p.sample_perturbation(s.seed));
                    p.response_db(&plant, s.delay_s, &freqs, true)
                })
                .collect();
            let pct = |q: usize| -> Vec<f64> {
                (0..freqs.len())
                    .map(|k| {
                        let v: Vec<f64> = curves.iter().map(|c| c[k]).collect();
                        let pc = modal_core::analysis::robust::Percentiles::of(&v);
                        [pc.p5, pc.p50, pc.p95][q]
                    })
                    .collect()
            };
            bands = Some((freqs.clone(), open, [pct(0), pct(1), pct(2)]));
        }
    }
    Ok(crate::plots::RobustSeries {
        label: label.to_string(),
        scales,
        shift_curve: curve,
        max_real_parts: samples.iter().map(|s| s.max_real_part).collect(),
        bands,
    })
}

fn print_summary(s: &RobustSummary, n: usize, seed: u64, ui: &Ui) {
    println!("{}", ui.bold(&format!("modalspace robust: {}", s.title)));
    let u: Vec<String> = s
        .uncertainty
        .iter()
        .map(|(k, b)| {
            if k == "delay_s" {
                format!("delay <= {b:.3e} s")
            } else {
                format!("{k} +-{:.3} %", 100.0 * b)
            }
        })
        .collect();
    println!(
        "model error: {}{}; {n} samples, seed {seed}",
        if u.is_empty() { "none".to_string() } else { u.join(", ") },
        if s.residual_modes.is_empty() {
            String::new()
        } else {
            format!(", residual modes {:?}", s.residual_modes)
        }
    );
    for d in &s.designs {
        println!();
        println!("{}", ui.bold(&d.label));
        let verdict = if d.stable { "stable" } else { "UNSTABLE" };
        println!("  nominal: {verdict}, largest real part {:+.4} 1/s", d.max_real_part);
        let side = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{:+.3} %", 100.0 * (v - 1.0)));
        let m = &d.margins;
        println!(
            "  frequency shift margin (all modes): {} / {}",
            side(m.frequency_shift.low),
            side(m.frequency_shift.high)
        );
        let per: Vec<String> = m
            .per_mode_shift
            .iter()
            .map(|x| format!("{}: {} / {}", x.mode, side(x.low), side(x.high)))
            .collect();
        println!("  per mode: {}", per.join("  "));
        println!(
            "  delay margin: {}",
            m.delay_s.map_or("none".into(), |t| format!("{t:.4e} s"))
        );
        for g in &m.gain {
            let db = |x: Option<f64>| x.map_or("none".into(), |v| format!("{v:+.2} dB"));
            println!("  gain margin {}: {} / {}", g.actuator, db(g.low_db), db(g.high_db));
        }
        if let Some(k) = &m.disk {
            let db = |x: Option<f64>| x.map_or("inf".into(), |v| format!("{v:+.2}"));
            println!(
                "  disk margin: alpha {:.4} (gain {} / {} dB, phase +-{:.2} deg, at {:.2} Hz)",
                k.alpha,
                db(k.gain_db.0),
                db(k.gain_db.1),
                k.phase_deg,
                k.frequency_hz
            );
        }
        let mc = &d.monte_carlo;
        println!(
            "  Monte-Carlo: P(unstable) = {:.4} (95 % {:.4}-{:.4}), largest real part p5/p50/p95 {:+.3} / {:+.3} / {:+.3} 1/s",
            mc.probability_unstable,
            mc.confidence_95.0,
            mc.confidence_95.1,
            mc.max_real_part.0,
            mc.max_real_part.1,
            mc.max_real_part.2
        );
        for (mode, p5, p50, p95) in &mc.reductions_db {
            println!("  reduction mode {mode}: p5/p50/p95 {p5:.1} / {p50:.1} / {p95:.1} dB");
        }
        if let (Some(i), Some(seed)) = (mc.worst_index, mc.worst_seed) {
            println!(
                "  worst sample: index {i} (seed {seed}), largest real part {:+.4} 1/s",
                mc.worst_max_real_part.unwrap_or(f64::NAN)
            );
        }
        if let Some(w) = &d.worst_case {
            println!(
                "  worst case in the box: largest real part {:+.4} 1/s ({}), {} evaluations",
                w.max_real_part,
                if w.stable { "stable" } else { "UNSTABLE" },
                w.evaluations
            );
        }
    }
    for w in &s.warnings {
        println!("{}", ui.warn(&format!("warning: {w}")));
    }
}
