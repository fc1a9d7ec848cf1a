//! The robustness margins of every designed loop (frequency shift, delay,
//! gain, disk, the sampled loop's), as `check`, `run` and `robust` print
//! and write them, and the case's uncertainty description and robust problem.

use crate::case::{Case, ErrorSpec};
use crate::designs::Loop;
use crate::error::CliError;
use modal_core::analysis::robust::{
    DiskMargin, DistributionKind, LoopController, Margins, Param, RobustOptions, RobustProblem, SampledController,
    SampledMargins, ShiftMargin, Uncertainty,
};
use modal_core::design::observer::ObserverDesign;
use modal_core::error::Classify;
use modal_core::plant::ModalPlant;
use serde::Serialize;

/// A loop that a uniform frequency error smaller than this (relative)
/// destabilises is flagged: it works only on the exact model.
pub const FRAGILE_SHIFT: f64 = 0.05;

/// A shift margin in JSON: factors, null where none in the search range.
#[derive(Clone, Debug, Serialize)]
pub struct ShiftJson {
    /// Largest destabilising factor below 1.
    pub low: Option<f64>,
    /// Smallest destabilising factor above 1.
    pub high: Option<f64>,
}

impl From<&ShiftMargin> for ShiftJson {
    fn from(s: &ShiftMargin) -> Self {
        Self {
            low: s.low,
            high: s.high,
        }
    }
}

/// A per-mode shift margin in JSON.
#[derive(Clone, Debug, Serialize)]
pub struct ModeShiftJson {
    /// Mode number.
    pub mode: u32,
    /// Largest destabilising factor below 1.
    pub low: Option<f64>,
    /// Smallest destabilising factor above 1.
    pub high: Option<f64>,
}

/// Gain margins of one actuator loop in JSON (dB).
#[derive(Clone, Debug, Serialize)]
pub struct GainJson {
    /// Actuator name.
    pub actuator: String,
    /// 20 log10 of the largest destabilising factor below 1 (dB).
    pub low_db: Option<f64>,
    /// 20 log10 of the smallest destabilising factor above 1 (dB).
    pub high_db: Option<f64>,
}

/// A disk margin in JSON.
#[derive(Clone, Debug, Serialize)]
pub struct DiskJson {
    /// alpha (disk size).
    pub alpha: f64,
    /// Guaranteed gain range (dB); null for an unbounded side.
    pub gain_db: (Option<f64>, Option<f64>),
    /// Guaranteed phase change (deg).
    pub phase_deg: f64,
    /// Frequency of the worst case (Hz).
    pub frequency_hz: f64,
}

impl From<&DiskMargin> for DiskJson {
    fn from(d: &DiskMargin) -> Self {
        let db = |g: f64| {
            let v = 20.0 * g.log10();
            v.is_finite().then_some(v)
        };
        Self {
            alpha: d.alpha,
            gain_db: (db(d.gain.0), db(d.gain.1)),
            phase_deg: d.phase_deg,
            frequency_hz: d.frequency_hz,
        }
    }
}

/// Every margin of one loop in JSON (`"margins"` of a design).
#[derive(Clone, Debug, Serialize)]
pub struct MarginsJson {
    /// Uniform scaling of every natural frequency.
    pub frequency_shift: ShiftJson,
    /// One mode at a time.
    pub per_mode_shift: Vec<ModeShiftJson>,
    /// Smallest destabilising actuator delay (s).
    pub delay_s: Option<f64>,
    /// Gain margins per actuator loop.
    pub gain: Vec<GainJson>,
    /// Multiloop disk margin at the actuator inputs.
    pub disk: Option<DiskJson>,
    /// Whether a uniform frequency error below 5 % destabilises the loop.
    pub fragile: bool,
    /// The sampled loop (`[robustness] sample_time_s`): null without one.
    pub sampled: Option<SampledJson>,
}

/// The sampled loop's figures in JSON.
#[derive(Clone, Debug, Serialize)]
pub struct SampledJson {
    /// Sample time (s).
    pub sample_time_s: f64,
    /// Spectral radius of the undelayed sampled loop.
    pub spectral_radius: f64,
    /// Spectral radius < 1.
    pub stable: bool,
    /// Smallest destabilising actuator delay (s), exact; null if none
    /// within 200 samples.
    pub delay_s: Option<f64>,
    /// Uniform frequency-shift margin of the sampled loop.
    pub frequency_shift: ShiftJson,
}

impl From<&SampledMargins> for SampledJson {
    fn from(s: &SampledMargins) -> Self {
        Self {
            sample_time_s: s.sample_time_s,
            spectral_radius: s.spectral_radius,
            stable: s.stable,
            delay_s: s.delay_s,
            frequency_shift: (&s.frequency_shift).into(),
        }
    }
}

impl MarginsJson {
    /// The JSON form of `m` for the actuators `actuators`.
    pub fn new(m: &Margins, actuators: &[String]) -> Self {
        let db = |g: Option<f64>| g.map(|v| 20.0 * v.log10());
        Self {
            frequency_shift: (&m.frequency_shift).into(),
            per_mode_shift: m
                .per_mode_shift
                .iter()
                .map(|(mode, s)| ModeShiftJson {
                    mode: *mode,
                    low: s.low,
                    high: s.high,
                })
                .collect(),
            delay_s: m.delay_s,
            gain: m
                .gain
                .iter()
                .map(|g| GainJson {
                    actuator: actuators[g.actuator].clone(),
                    low_db: db(g.low),
                    high_db: db(g.high),
                })
                .collect(),
            disk: m.disk.as_ref().map(DiskJson::from),
            fragile: is_fragile(m),
            sampled: m.sampled.as_ref().map(SampledJson::from),
        }
    }
}

fn is_fragile(m: &Margins) -> bool {
    !m.stable || m.frequency_shift.relative() < FRAGILE_SHIFT
}

/// "-6.28 % / +9.01 %" of a shift margin (relative errors), "none" sides.
pub fn shift_text(s: &ShiftMargin) -> String {
    let side = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{:+.3} %", 100.0 * (v - 1.0)));
    format!("{} / {}", side(s.low), side(s.high))
}

/// One line of a loop's margins (`actuators` names the gain margins when
/// there are several).
pub fn margin_line(m: &Margins, actuators: &[String]) -> String {
    if !m.stable {
        return "no margins: the nominal loop is unstable".into();
    }
    let gain: Vec<String> = m
        .gain
        .iter()
        .map(|g| {
            let db = |x: Option<f64>| x.map_or("none".into(), |v| format!("{:+.2}", 20.0 * v.log10()));
            let name = if actuators.len() > 1 {
                format!("{} ", actuators[g.actuator])
            } else {
                String::new()
            };
            format!("{name}{} / {} dB", db(g.low), db(g.high))
        })
        .collect();
    let sampled = m.sampled.map_or(String::new(), |s| {
        if s.stable {
            format!(
                "; sampled at {:.3e} s: frequency shift {}, delay {}",
                s.sample_time_s,
                shift_text(&s.frequency_shift),
                s.delay_s.map_or("none".into(), |t| format!("{t:.3e} s"))
            )
        } else {
            format!(
                "; sampled at {:.3e} s: UNSTABLE (spectral radius {:.6})",
                s.sample_time_s, s.spectral_radius
            )
        }
    });
    format!(
        "frequency shift {}, delay {}, gain {}, disk alpha {}{sampled}",
        shift_text(&m.frequency_shift),
        m.delay_s.map_or("none".into(), |t| format!("{t:.3e} s")),
        gain.join(", "),
        m.disk.map_or("-".into(), |d| format!("{:.3}", d.alpha)),
    )
}

/// The warning for a loop that a small model error destabilises.
pub fn fragile_warning(label: &str, m: &Margins) -> Option<String> {
    if let Some(s) = m.sampled.filter(|s| m.stable && !s.stable) {
        return Some(format!(
            "{label}: stable as an analog loop but unstable sampled at {:.3e} s (spectral radius {:.6}): the runtime controller at that rate would not hold",
            s.sample_time_s, s.spectral_radius
        ));
    }
    if !m.stable || !is_fragile(m) {
        return None;
    }
    Some(format!(
        "{label}: stable on the exact model only: a uniform frequency error of {} destabilises it (margin below {:.0} %); do not run it on a rig, choose a slower observer or gains (`modalspace robust` for the figures)",
        shift_text(&m.frequency_shift),
        100.0 * FRAGILE_SHIFT
    ))
}

fn param(case: &Case, key: &str, spec: &Option<ErrorSpec>) -> Result<Param, CliError> {
    let key = format!("robustness.{key}");
    match spec {
        None => Ok(Param::NONE),
        Some(ErrorSpec::Bound(b)) => Ok(Param::uniform(*b)),
        Some(ErrorSpec::Table(t)) => match t.distribution {
            DistributionKind::Uniform => t
                .bound
                .map(Param::uniform)
                .ok_or_else(|| case.err(&key, "a uniform distribution needs `bound`")),
            DistributionKind::Normal => {
                let sigma = t
                    .sigma
                    .ok_or_else(|| case.err(&key, "a normal distribution needs `sigma`"))?;
                Ok(Param::normal(sigma, t.bound.unwrap_or(3.0 * sigma)))
            }
        },
    }
}

/// The uncertainty of the case's `[robustness]` section (none without it).
pub fn uncertainty(case: &Case) -> Result<Uncertainty, CliError> {
    let Some(r) = &case.robustness else {
        return Ok(Uncertainty::default());
    };
    let u = Uncertainty {
        frequency: param(case, "frequency", &r.frequency)?,
        damping: param(case, "damping", &r.damping)?,
        actuator_shape: param(case, "actuator_shape", &r.actuator_shape)?,
        sensor_shape: param(case, "sensor_shape", &r.sensor_shape)?,
        actuator_gain: param(case, "actuator_gain", &r.actuator_gain)?,
        sensor_gain: param(case, "sensor_gain", &r.sensor_gain)?,
        delay_s: param(case, "delay_s", &r.delay_s)?,
    };
    u.validate()
        .map_err(|e| case.err(&format!("robustness.{}", e.name), &e.why))?;
    Ok(u)
}

/// The robustness problem of one designed loop.
pub fn problem(
    case: &Case,
    plant: &ModalPlant,
    residual: Option<&ModalPlant>,
    l: &Loop,
    obs: Option<&ObserverDesign>,
    uncertainty: Uncertainty,
) -> Result<RobustProblem, CliError> {
    let filter = match case.control.as_ref().and_then(|c| c.prefilter.as_ref()) {
        None => None,
        Some(spec) => Some(
            spec.butterworth()
                .map_err(|(leaf, m)| case.err(&format!("control.prefilter.{leaf}"), m))?
                .analog()
                .map_err(|e| case.err("control.prefilter", e))?,
        ),
    };
    let computation = |e: modal_core::analysis::robust::RobustError| {
        if e.is_input() {
            case.err("robustness", e)
        } else {
            CliError::Computation(format!("{}: robustness: {e}", l.label))
        }
    };
    let ctrl =
        LoopController::new(plant, &l.state_modes, &l.k, obs.map(|o| &o.l), filter.as_ref()).map_err(computation)?;
    let controlled = case.control.as_ref().map_or_else(Vec::new, |c| c.modes.clone());
    let section = case.robustness.clone().unwrap_or_default();
    let mut options = RobustOptions {
        reductions: !plant.disturbance_names().is_empty() && !plant.sensor_names().is_empty(),
        ..Default::default()
    };
    if let Some([lo, hi]) = section.shift_range {
        options.shift_range = (lo, hi);
    }
    let problem = RobustProblem::new(plant, residual, ctrl, &controlled, uncertainty, options).map_err(|e| {
        if e.is_input() && section.shift_range.is_some() {
            case.err("robustness.shift_range", e)
        } else {
            computation(e)
        }
    })?;
    let Some(ts) = section.sample_time_s else {
        return Ok(problem);
    };
    let key = "robustness.sample_time_s";
    let Some(o) = obs else {
        return Err(case.err(key, "the sampled loop needs an observer ([control] observer)"));
    };
    if case.control.as_ref().is_some_and(|c| c.prefilter.is_some()) {
        return Err(case.err(key, "the sampled loop with a prefilter is not supported"));
    }
    if !(ts.is_finite() && ts > 0.0) {
        return Err(case.err(key, format!("expected finite and > 0, got {ts}")));
    }
    let d = crate::performance::discrete_design(plant, l, o, ts)?;
    let s = SampledController::new(ts, &d.ad, &d.bd, &d.ld, &d.cd, &d.dd, &d.k).map_err(|e| case.err(key, e))?;
    problem.with_sampled(s).map_err(computation)
}

/// The margins of every loop of the case (nominal model, no residual
/// modes): what `check` and `run` print.
pub fn margins_all(
    case: &Case,
    plant: &ModalPlant,
    loops: &[Loop],
    obs: Option<&ObserverDesign>,
) -> Result<Vec<Margins>, CliError> {
    loops
        .iter()
        .map(|l| {
            problem(case, plant, None, l, obs, Uncertainty::default())?
                .margins()
                .map_err(|e| case.run_err("robustness", &format!("{}: margins", l.label), &e))
        })
        .collect()
}
