//! Figures of merit of a vibration controller (thesis ch. 5): resonance peak
//! reduction per mode (dB), peak and RMS of a response or actuator force
//! record, 2 % settling time, and the damping achieved, identified from a
//! free decay.
//!
//! Stability guard: a dB figure of a closed loop is produced only after its
//! stability was checked. [`peak_reductions`] returns
//! [`Verdict::Unstable`] in place of the figures for an unstable loop, and
//! the FRF functions it calls refuse one as well.

use crate::analysis::closed_loop::ClosedLoop;
use crate::analysis::frf::{closed_loop_frf, plant_frf, ClosedLoopOutput, FrfError, PlantInput, ResolventMethod};
use crate::error::ArgumentError;
use crate::plant::ModalPlant;
use std::f64::consts::PI;

/// What is wrong with a metrics request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// The FRF evaluation failed.
    #[error(transparent)]
    Frf(#[from] FrfError),
    /// A bad argument (a channel index, a record too short or with NaN, a
    /// parameter out of range), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// The part of a record above the floor is too short for the figure.
    #[error("{what}: the record has {samples} samples, {needed} needed")]
    TooShort {
        /// The figure.
        what: &'static str,
        /// Samples given.
        samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A decay that is not an underdamped oscillation (too few peaks, or
    /// real roots of the fitted recurrence).
    #[error("not an underdamped decay: {0}")]
    NotOscillatory(&'static str),
}

impl crate::error::Classify for MetricsError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Frf(e) => crate::error::Classify::kind(e),
            Self::Argument(_) | Self::TooShort { .. } | Self::NotOscillatory(_) => ErrorKind::Input,
        }
    }
}

/// A figure of a closed loop, or the reason there is none.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict<T> {
    /// The loop is stable: the figure.
    Stable(T),
    /// The loop is unstable: no figure.
    Unstable {
        /// Largest real part of the closed-loop eigenvalues (1/s), >= 0.
        max_real_part: f64,
    },
}

impl<T> Verdict<T> {
    /// The figure of a stable loop.
    pub fn stable(self) -> Option<T> {
        match self {
            Verdict::Stable(t) => Some(t),
            Verdict::Unstable { .. } => None,
        }
    }

    /// Whether the loop was found stable.
    pub fn is_stable(&self) -> bool {
        matches!(self, Verdict::Stable(_))
    }
}

/// Where [`peak_reductions`] looks for each resonance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeakSearch {
    /// Half-width of the band around each f_r, relative to f_r: the band is
    /// [f_r (1 - band), f_r (1 + band)], clipped at the geometric means with
    /// the neighbouring modes' frequencies.
    pub band: f64,
    /// Frequencies evaluated per band (linear grid).
    pub points: usize,
}

impl Default for PeakSearch {
    /// +-10 % of f_r, 2001 points (relative spacing 1e-4, so a 1 %-damped peak
    /// is found to about 1e-4 dB).
    fn default() -> Self {
        Self {
            band: 0.1,
            points: 2001,
        }
    }
}

/// The resonance of one mode, open and closed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModePeak {
    /// Mode number.
    pub mode: u32,
    /// The searched band (Hz).
    pub band_hz: (f64, f64),
    /// Frequency of the open-loop maximum in the band (Hz).
    pub open_hz: f64,
    /// Open-loop maximum, 20 log10 |H| (dB re 1 sensor unit / N).
    pub open_db: f64,
    /// Frequency of the closed-loop maximum in the band (Hz).
    pub closed_hz: f64,
    /// Closed-loop maximum in the band (dB).
    pub closed_db: f64,
    /// open_db - closed_db (dB); positive is a reduction.
    pub reduction_db: f64,
}

/// Per-mode resonance peak reduction from disturbance `disturbance` to sensor
/// `sensor`: the maximum of the open-loop |H| of `plant` and of the
/// closed-loop |H| of `cl` (the same plant with its controller) in a band
/// around each mode's natural frequency (see [`PeakSearch`]), both exact.
/// Where the controller removes the peak, the closed-loop figure is the
/// largest magnitude left in the band. An unstable loop gives
/// [`Verdict::Unstable`].
///
/// # Examples
///
/// IMSC at 70.7 % damping on mode 1 of the thesis beam (plant as in
/// [`ModalPlant::new`]), true-state feedback: the mode-1 resonance drops by
/// about 20 log10(0.707 / 0.01) = 37 dB, the others hardly move.
///
/// ```
/// # use modal_core::model::Dof;
/// # use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// # use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
/// # let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// # let plant = ModalPlant::new(&beam, &PlantSpec {
/// #     modes: None,
/// #     actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
/// #     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
/// #     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// # })?;
/// use modal_core::analysis::{closed_loop::closed_loop, peak_reductions, PeakSearch};
/// use modal_core::design::{Allocation, ImscDesign, ImscTarget};
///
/// let (mode1, _) = plant.split(&[1])?;
/// let imsc = ImscDesign::pole_placement(&mode1, &[ImscTarget::Damping(0.707)], Allocation::RequireExact)?;
/// let cl = closed_loop(&plant, &[1], &imsc.k, None)?;
/// let peaks = peak_reductions(&plant, &cl, 0, 0, &PeakSearch::default())?.stable().unwrap();
/// assert_eq!(peaks.len(), 6);
/// assert!(peaks[0].reduction_db > 30.0, "{:?}", peaks[0]);
/// assert!(peaks[2].reduction_db.abs() < 1.0, "{:?}", peaks[2]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn peak_reductions(
    plant: &ModalPlant,
    cl: &ClosedLoop,
    sensor: usize,
    disturbance: usize,
    search: &PeakSearch,
) -> Result<Verdict<Vec<ModePeak>>, MetricsError> {
    let (ns, nw) = (plant.sensor_names().len(), plant.disturbance_names().len());
    if sensor >= ns {
        return Err(ArgumentError::out_of_range("sensor", sensor, format!("< {ns} (the plant's sensors)")).into());
    }
    if disturbance >= nw {
        let expected = format!("< {nw} (the plant's disturbances)");
        return Err(ArgumentError::out_of_range("disturbance", disturbance, expected).into());
    }
    if cl.c_y.nrows() != ns || cl.b_w.ncols() != nw {
        return Err(ArgumentError::Shape {
            arg: "cl".into(),
            expected: format!("{ns} sensors and {nw} disturbances (the plant's)"),
            found: format!("{} sensors and {} disturbances", cl.c_y.nrows(), cl.b_w.ncols()),
        }
        .into());
    }
    if !(search.band > 0.0 && search.band < 1.0) {
        return Err(ArgumentError::out_of_range("band", search.band, "in (0, 1)").into());
    }
    if search.points < 3 {
        return Err(ArgumentError::out_of_range("points", search.points, ">= 3").into());
    }
    if !cl.is_stable(0.0) {
        return Ok(Verdict::Unstable {
            max_real_part: cl.max_real_part,
        });
    }
    let f: Vec<f64> = plant.omega().iter().map(|w| w / (2.0 * PI)).collect();
    let mut sorted = f.clone();
    sorted.sort_by(f64::total_cmp);
    let bands: Vec<(f64, f64)> = f
        .iter()
        .map(|&fr| {
            let mut lo = fr * (1.0 - search.band);
            let mut hi = fr * (1.0 + search.band);
            for &g in &sorted {
                if g < fr {
                    lo = lo.max((g * fr).sqrt());
                } else if g > fr {
                    hi = hi.min((g * fr).sqrt());
                }
            }
            (lo, hi)
        })
        .collect();
    let grid: Vec<f64> = bands
        .iter()
        .flat_map(|&(lo, hi)| (0..search.points).map(move |k| lo + (hi - lo) * k as f64 / (search.points - 1) as f64))
        .collect();
    let open = plant_frf(plant, PlantInput::Disturbance, &grid)?.magnitude_db(sensor, disturbance);
    let closed =
        closed_loop_frf(cl, ClosedLoopOutput::Sensors, &grid, ResolventMethod::Auto)?.magnitude_db(sensor, disturbance);
    let argmax = |v: &[f64]| {
        v.iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, &x)| (k, x))
            .unwrap_or((0, f64::NAN))
    };
    let peaks = bands
        .iter()
        .enumerate()
        .map(|(r, &band_hz)| {
            let span = r * search.points..(r + 1) * search.points;
            let (ko, open_db) = argmax(&open[span.clone()]);
            let (kc, closed_db) = argmax(&closed[span.clone()]);
            ModePeak {
                mode: plant.mode_numbers()[r],
                band_hz,
                open_hz: grid[span.start + ko],
                open_db,
                closed_hz: grid[span.start + kc],
                closed_db,
                reduction_db: open_db - closed_db,
            }
        })
        .collect();
    Ok(Verdict::Stable(peaks))
}

/// The record `s` (at least `needed` samples for `what`, finite) and its
/// step `dt` (s, finite and > 0).
fn check_signal(s: &[f64], dt: f64, what: &'static str, needed: usize) -> Result<(), MetricsError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ArgumentError::out_of_range("dt", dt, "finite and > 0 (s)").into());
    }
    if s.len() < needed {
        return Err(ArgumentError::Shape {
            arg: "s".into(),
            expected: format!("at least {needed} samples ({what})"),
            found: format!("length {}", s.len()),
        }
        .into());
    }
    Ok(ArgumentError::check_finite("s", s)?)
}

/// Peak and RMS of a sampled record (a response, or an actuator force).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignalStats {
    /// max |s| (signal units).
    pub peak: f64,
    /// Time of the peak, sample k at t = k dt (s).
    pub peak_time: f64,
    /// sqrt(mean(s^2)) (signal units).
    pub rms: f64,
}

/// Peak |s| and RMS of `s` sampled every `dt` seconds.
pub fn signal_stats(s: &[f64], dt: f64) -> Result<SignalStats, MetricsError> {
    check_signal(s, dt, "signal statistics", 1)?;
    let (k, peak) = s
        .iter()
        .map(|v| v.abs())
        .enumerate()
        .fold((0, 0.0), |acc, (k, v)| if v > acc.1 { (k, v) } else { acc });
    let rms = (s.iter().map(|v| v * v).sum::<f64>() / s.len() as f64).sqrt();
    Ok(SignalStats {
        peak,
        peak_time: k as f64 * dt,
        rms,
    })
}

/// The band a record must stay in for [`settling_time`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SettlingReference {
    /// Decay to rest (impulse, initial condition, removed disturbance):
    /// |s| <= fraction * max |s|.
    Peak,
    /// Step response: |s - s_final| <= fraction * |s_final|, s_final the
    /// given final value, or the last sample when `None`.
    Final(Option<f64>),
}

/// Settling time (s): the time after which `s` (sampled every `dt` seconds,
/// sample k at t = k dt) stays within `fraction` (0.02 for the usual 2 %
/// criterion) of its reference, i.e. the time of the first sample after the
/// last one outside the band; 0 when no sample is outside. `None` when the
/// last sample is still outside: the record does not show it settling.
///
/// # Examples
///
/// exp(-t) enters the 2 % band around 0 at t = ln 50 = 3.912 s:
///
/// ```
/// use modal_core::analysis::{settling_time, SettlingReference};
///
/// let dt = 1e-3;
/// let s: Vec<f64> = (0..10_000).map(|k| (-(k as f64) * dt).exp()).collect();
/// let ts = settling_time(&s, dt, 0.02, SettlingReference::Peak)?.unwrap();
/// assert!((ts - 50f64.ln()).abs() <= dt, "{ts}");
/// # Ok::<(), modal_core::analysis::metrics::MetricsError>(())
/// ```
pub fn settling_time(
    s: &[f64],
    dt: f64,
    fraction: f64,
    reference: SettlingReference,
) -> Result<Option<f64>, MetricsError> {
    check_signal(s, dt, "settling time", 1)?;
    if !(fraction > 0.0 && fraction < 1.0) {
        return Err(ArgumentError::out_of_range("fraction", fraction, "in (0, 1)").into());
    }
    let (centre, tol) = match reference {
        SettlingReference::Peak => (0.0, fraction * s.iter().fold(0.0f64, |m, v| m.max(v.abs()))),
        SettlingReference::Final(v) => {
            let fin = v.unwrap_or(s[s.len() - 1]);
            if !fin.is_finite() {
                return Err(ArgumentError::out_of_range("reference", fin, "a finite final value").into());
            }
            (fin, fraction * fin.abs())
        }
    };
    match s.iter().rposition(|v| (v - centre).abs() > tol) {
        None => Ok(Some(0.0)),
        Some(k) if k + 1 == s.len() => Ok(None),
        Some(k) => Ok(Some((k + 1) as f64 * dt)),
    }
}

/// Damping identified from a free decay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampingEstimate {
    /// Damping ratio zeta.
    pub damping: f64,
    /// Undamped natural frequency omega_n / (2 pi) (Hz).
    pub natural_frequency_hz: f64,
    /// Damped frequency omega_d / (2 pi) (Hz).
    pub damped_frequency_hz: f64,
    /// Cycles (peak-to-peak intervals) used; for the Prony fit, the samples
    /// used.
    pub count: usize,
}

fn from_sigma_omega_d(sigma: f64, omega_d: f64, count: usize) -> DampingEstimate {
    let wn = (sigma * sigma + omega_d * omega_d).sqrt();
    DampingEstimate {
        damping: sigma / wn,
        natural_frequency_hz: wn / (2.0 * PI),
        damped_frequency_hz: omega_d / (2.0 * PI),
        count,
    }
}

/// Logarithmic decrement of a single-mode free decay `s` sampled every `dt`
/// seconds: the positive local maxima (refined by a parabola through three
/// samples) above `floor` times the largest one, then a least-squares line
/// through ln(peak) and through the peak times against the peak index gives
/// delta = ln(x_k / x_(k+1)) and the damped period T_d;
/// zeta = delta / sqrt(4 pi^2 + delta^2). Needs two peaks. The record must
/// decay towards zero (no offset) and carry one mode (filter others out).
pub fn log_decrement(s: &[f64], dt: f64, floor: f64) -> Result<DampingEstimate, MetricsError> {
    check_signal(s, dt, "log decrement", 3)?;
    if !(0.0..1.0).contains(&floor) {
        return Err(ArgumentError::out_of_range("floor", floor, "in [0, 1)").into());
    }
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for k in 1..s.len() - 1 {
        let (a, b, c) = (s[k - 1], s[k], s[k + 1]);
        if b > 0.0 && b >= a && b > c {
            let den = a - 2.0 * b + c;
            let off = if den < 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            let value = b - 0.25 * (a - c) * off;
            peaks.push(((k as f64 + off) * dt, value));
        }
    }
    let top = peaks.iter().fold(0.0f64, |m, p| m.max(p.1));
    let first = peaks.iter().position(|p| p.1 == top).unwrap_or(0);
    let used: Vec<(f64, f64)> = peaks[first..]
        .iter()
        .copied()
        .take_while(|p| p.1 > floor * top)
        .collect();
    if used.len() < 2 {
        return Err(MetricsError::NotOscillatory("fewer than two positive peaks"));
    }
    let n = used.len() as f64;
    let mean_i = (n - 1.0) / 2.0;
    let sxx: f64 = (0..used.len()).map(|i| (i as f64 - mean_i).powi(2)).sum();
    let slope = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let mean = used.iter().map(f).sum::<f64>() / n;
        used.iter()
            .enumerate()
            .map(|(i, p)| (i as f64 - mean_i) * (f(p) - mean))
            .sum::<f64>()
            / sxx
    };
    let delta = -slope(&|p| p.1.ln());
    let period = slope(&|p| p.0);
    if !(delta > 0.0 && period > 0.0) {
        return Err(MetricsError::NotOscillatory("the peaks do not decay"));
    }
    let zeta = delta / (4.0 * PI * PI + delta * delta).sqrt();
    let omega_d = 2.0 * PI / period;
    let omega_n = omega_d / (1.0 - zeta * zeta).sqrt();
    Ok(from_sigma_omega_d(zeta * omega_n, omega_d, used.len() - 1))
}

/// Least-squares fit of a damped sinusoid to a single-mode free decay `s`
/// sampled every `dt` seconds (Prony / linear prediction): the samples of
/// e^(-sigma t) (a cos omega_d t + b sin omega_d t) obey
/// s_(k+2) = c1 s_(k+1) + c2 s_k exactly; c1, c2 are fitted by least squares
/// over the samples whose magnitude is above `floor` times the peak, and the
/// roots z = e^((-sigma +- i omega_d) dt) of z^2 - c1 z - c2 give the mode.
/// Exact for a noise-free single mode, any damping below 1; needs the same
/// kind of record as [`log_decrement`].
pub fn prony_damping(s: &[f64], dt: f64, floor: f64) -> Result<DampingEstimate, MetricsError> {
    check_signal(s, dt, "Prony fit", 4)?;
    if !(0.0..1.0).contains(&floor) {
        return Err(ArgumentError::out_of_range("floor", floor, "in [0, 1)").into());
    }
    let top = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // The record up to the last sample above the floor.
    let end = s.iter().rposition(|v| v.abs() > floor * top).map_or(0, |k| k + 1);
    let s = &s[..end];
    if s.len() < 4 {
        return Err(MetricsError::TooShort {
            what: "Prony fit",
            samples: s.len(),
            needed: 4,
        });
    }
    // Least squares [u v] [c1; c2] = t, u = s_(k+1), v = s_k, t = s_(k+2), by
    // modified Gram-Schmidt (no squaring of the condition number, which is
    // large when omega dt is small).
    let m = s.len() - 2;
    let (u, v, t) = (&s[1..m + 1], &s[..m], &s[2..]);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let r11 = dot(u, u).sqrt();
    if r11 == 0.0 {
        return Err(MetricsError::NotOscillatory("the record is zero"));
    }
    let q1: Vec<f64> = u.iter().map(|x| x / r11).collect();
    let r12 = dot(&q1, v);
    let v2: Vec<f64> = v.iter().zip(&q1).map(|(x, q)| x - r12 * q).collect();
    let r22 = dot(&v2, &v2).sqrt();
    if r22 <= 1e-14 * r11 {
        return Err(MetricsError::NotOscillatory("the recurrence fit is singular"));
    }
    let q2: Vec<f64> = v2.iter().map(|x| x / r22).collect();
    let c2 = dot(&q2, t) / r22;
    let c1 = (dot(&q1, t) - r12 * c2) / r11;
    let disc = c1 * c1 + 4.0 * c2;
    if disc >= 0.0 || c2 >= 0.0 {
        return Err(MetricsError::NotOscillatory("the fitted recurrence has real roots"));
    }
    // z = r e^(i theta): r^2 = -c2, cos theta = c1 / (2 r).
    let r = (-c2).sqrt();
    let theta = (c1 / (2.0 * r)).clamp(-1.0, 1.0).acos();
    Ok(from_sigma_omega_d(-r.ln() / dt, theta / dt, s.len()))
}
