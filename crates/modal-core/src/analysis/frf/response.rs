//! The sampled frequency response and the frequency grids.

use faer::{c64, MatRef};

/// A sampled frequency response: one complex (n_outputs, n_inputs) matrix per
/// frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct Frf {
    pub(super) frequencies_hz: Vec<f64>,
    pub(super) n_outputs: usize,
    pub(super) n_inputs: usize,
    /// Row-major per frequency: index (k * n_outputs + i) * n_inputs + j.
    pub(super) data: Vec<c64>,
}

impl Frf {
    /// The frequencies (Hz).
    pub fn frequencies_hz(&self) -> &[f64] {
        &self.frequencies_hz
    }

    /// Number of outputs (rows of each response matrix).
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// Number of inputs (columns of each response matrix).
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// The (n_outputs, n_inputs) response at frequency index `k`, in output
    /// units per input unit (e.g. m/N).
    pub fn at(&self, k: usize) -> MatRef<'_, c64> {
        let size = self.n_outputs * self.n_inputs;
        MatRef::from_row_major_slice(&self.data[k * size..(k + 1) * size], self.n_outputs, self.n_inputs)
    }

    /// The complex response of `output` to `input` at every frequency.
    pub fn response(&self, output: usize, input: usize) -> Vec<c64> {
        assert!(output < self.n_outputs && input < self.n_inputs, "channel out of range");
        let size = self.n_outputs * self.n_inputs;
        let off = output * self.n_inputs + input;
        self.data.iter().skip(off).step_by(size).copied().collect()
    }

    /// 20 log10 |H| (dB re 1 output unit per input unit) of one channel.
    pub fn magnitude_db(&self, output: usize, input: usize) -> Vec<f64> {
        self.response(output, input).into_iter().map(magnitude_db).collect()
    }

    /// Phase (degrees) of one channel, in (-180, 180], or unwrapped along the
    /// frequencies (jumps over 180 degrees removed) when `unwrap` is set.
    pub fn phase_deg(&self, output: usize, input: usize, unwrap: bool) -> Vec<f64> {
        let mut p: Vec<f64> = self
            .response(output, input)
            .into_iter()
            .map(|h| h.im.atan2(h.re).to_degrees())
            .collect();
        if unwrap {
            unwrap_deg(&mut p);
        }
        p
    }
}

/// 20 log10 |h| (dB).
pub fn magnitude_db(h: c64) -> f64 {
    20.0 * h.norm().log10()
}

/// Removes jumps of more than 180 degrees between successive entries by
/// adding multiples of 360 degrees.
pub fn unwrap_deg(phase: &mut [f64]) {
    let mut offset = 0.0;
    for k in 1..phase.len() {
        let prev = phase[k - 1];
        let mut cur = phase[k] + offset;
        while cur - prev > 180.0 {
            cur -= 360.0;
            offset -= 360.0;
        }
        while cur - prev < -180.0 {
            cur += 360.0;
            offset += 360.0;
        }
        phase[k] = cur;
    }
}

/// `n` frequencies (Hz) spaced linearly from `f0` to `f1` inclusive.
pub fn linspace(f0: f64, f1: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![f0],
        _ => (0..n).map(|k| f0 + (f1 - f0) * k as f64 / (n - 1) as f64).collect(),
    }
}

/// `n` frequencies (Hz) spaced logarithmically from `f0` to `f1` inclusive
/// (both > 0).
pub fn logspace(f0: f64, f1: f64, n: usize) -> Vec<f64> {
    linspace(f0.ln(), f1.ln(), n).into_iter().map(f64::exp).collect()
}
