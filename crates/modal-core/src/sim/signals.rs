//! Input signals (disturbances, reference forces) and seeded noise.
//!
//! Every signal is a pure function of time, so a Runge-Kutta stage can ask
//! for its value at any t and a run is reproducible to the bit. Noise uses
//! a counter-based generator (SplitMix64 of seed and sample index) instead of
//! a sequential state for the same reason.

use crate::error::name_enum;
use core::f64::consts::PI;

use crate::linalg::random::{mix64, normal};

/// Sweep law of a [`Signal::Chirp`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChirpKind {
    /// Frequency f0 + (f1 - f0) t / t1.
    Linear,
    /// Frequency f0 (f1 / f0)^(t / t1) (exponential sweep).
    Logarithmic,
}

name_enum!(ChirpKind, "kind", {
    Linear => "linear",
    Logarithmic => "log" | "logarithmic",
});

/// A scalar input signal u(t). Zero before its start time `t0` (s).
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// Always zero.
    Zero,
    /// `amplitude` from `t0` on.
    Step {
        /// Height (N).
        amplitude: f64,
        /// Start (s).
        t0: f64,
    },
    /// A Dirac impulse of `area` (N s) at `t0`. [`Signal::value`] is zero: the
    /// simulator applies it exactly, as a jump of the modal velocities by
    /// B_w * area at the first sample time >= t0 (feedthrough of the Dirac
    /// into acceleration sensors is not represented).
    Impulse {
        /// Area (N s).
        area: f64,
        /// Time (s).
        t0: f64,
    },
    /// `amplitude` sin(2 pi f (t - t0) + phase) from `t0` on.
    Sine {
        /// Amplitude (N).
        amplitude: f64,
        /// Frequency (Hz).
        frequency_hz: f64,
        /// Phase at t0 (rad).
        phase_rad: f64,
        /// Start (s).
        t0: f64,
    },
    /// A swept sine `amplitude` sin(phase(t - t0)) from f0 at t0 to f1 at
    /// t0 + t1 (the sweep law continues after that), as Simulink's chirp.
    Chirp {
        /// Amplitude (N).
        amplitude: f64,
        /// Start frequency (Hz).
        f0_hz: f64,
        /// Frequency reached after `t1` (Hz).
        f1_hz: f64,
        /// Sweep duration (s).
        t1: f64,
        /// Sweep law.
        kind: ChirpKind,
        /// Start (s).
        t0: f64,
    },
    /// Samples `values[i]` at t0 + i dt, linearly interpolated, the last
    /// value held.
    Sampled {
        /// Time of the first sample (s).
        t0: f64,
        /// Sample spacing (s).
        dt: f64,
        /// Samples (N).
        values: Vec<f64>,
    },
    /// Band-limited white noise as Simulink's block: piecewise constant over
    /// `sample_time`, each value normal with variance `psd / sample_time`
    /// (so the two-sided power spectral density is `psd` below
    /// 1 / (2 sample_time)).
    WhiteNoise {
        /// Noise power (N^2 s).
        psd: f64,
        /// Hold time (s).
        sample_time: f64,
        /// Seed.
        seed: u64,
    },
}

impl Signal {
    /// The value at t (s).
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            Signal::Zero | Signal::Impulse { .. } => 0.0,
            Signal::Step { amplitude, t0 } => {
                if t >= t0 {
                    amplitude
                } else {
                    0.0
                }
            }
            Signal::Sine {
                amplitude,
                frequency_hz,
                phase_rad,
                t0,
            } => {
                if t < t0 {
                    0.0
                } else {
                    amplitude * (2.0 * PI * frequency_hz * (t - t0) + phase_rad).sin()
                }
            }
            Signal::Chirp {
                amplitude,
                f0_hz,
                f1_hz,
                t1,
                kind,
                t0,
            } => {
                if t < t0 {
                    return 0.0;
                }
                let s = t - t0;
                let phase = match kind {
                    ChirpKind::Linear => 2.0 * PI * (f0_hz * s + 0.5 * (f1_hz - f0_hz) / t1 * s * s),
                    ChirpKind::Logarithmic => {
                        let k = (f1_hz / f0_hz).ln() / t1;
                        2.0 * PI * f0_hz * (k * s).exp_m1() / k
                    }
                };
                amplitude * phase.sin()
            }
            Signal::Sampled { t0, dt, ref values } => {
                if t < t0 || values.is_empty() {
                    return 0.0;
                }
                let p = (t - t0) / dt;
                let i = p.floor();
                let iu = i as usize;
                if iu + 1 >= values.len() {
                    return values[values.len() - 1];
                }
                let f = p - i;
                values[iu] + f * (values[iu + 1] - values[iu])
            }
            Signal::WhiteNoise { psd, sample_time, seed } => {
                if t < 0.0 {
                    return 0.0;
                }
                let i = (t / sample_time).floor() as u64;
                (psd / sample_time).sqrt() * normal(seed, i)
            }
        }
    }

    /// (time, area) of an impulse.
    pub fn impulse(&self) -> Option<(f64, f64)> {
        match *self {
            Signal::Impulse { area, t0 } => Some((t0, area)),
            _ => None,
        }
    }
}

/// Seeded white noise added per sample to a vector of channels (sensor or
/// actuator noise): channel c at sample k gets `std[c]` * normal.
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Standard deviation per channel (channel units).
    pub std: Vec<f64>,
    /// Seed.
    pub seed: u64,
}

impl Noise {
    /// Adds the sample-k noise to `v` (length = channels).
    pub fn add(&self, k: u64, v: &mut [f64]) {
        for (c, (x, s)) in v.iter_mut().zip(&self.std).enumerate() {
            if *s != 0.0 {
                *x += s * normal(self.seed ^ mix64(c as u64 + 1), k);
            }
        }
    }
}
