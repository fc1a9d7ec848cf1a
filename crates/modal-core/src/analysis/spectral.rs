//! FRF estimates from sampled records, as the thesis measures them (chirp
//! simulation then FFT, thesis 5.2.2 and appendix A), to set beside the exact
//! FRF of [`super::frf`].
//!
//! - [`h1_estimate`]: H1 = S_yx / S_xx from an input record x and an output
//!   record y sampled at fs, with a window and Welch averaging (segments with
//!   overlap), plus H2 = S_yy / S_xy and the coherence
//!   gamma^2 = |S_yx|^2 / (S_xx S_yy).
//! - [`amplitude_spectrum`]: the thesis's appendix A figure, the one-sided
//!   amplitude 2 |fft(s, NFFT)| / L with NFFT the next power of two of the
//!   record length L (an output-only spectrum: it is an FRF only up to the
//!   input's own spectrum).
//!
//! Spectra are one-sided densities: S_ab(f_k) = c conj(X_a(f_k)) X_b(f_k)
//! summed over segments, c = 2 / (fs sum(w^2) n_segments) (1 at DC and
//! Nyquist instead of 2), in unit^2/Hz. H1, H2 and the coherence do not depend
//! on c.
//!
//! A swept sine (chirp) is not stationary, so Welch segments see responses
//! to frequencies outside their own band (the ring-down of a lightly damped
//! mode the sweep has passed). For a noise-free simulated record the most
//! faithful estimate is one segment over the whole record with a
//! rectangular window, the record running until the response has decayed
//! (a zero-input tail): then Y/X is the exact DFT relation of the sampled
//! system. Averaging helps against noise, not against that transient.

use crate::error::ArgumentError;
use faer::c64;
use rustfft::FftPlanner;
use std::f64::consts::PI;

/// What is wrong with a spectral request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectralError {
    /// A bad argument (records of different lengths or with NaN, a sample
    /// rate, overlap, segment or FFT length out of range), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
}

impl crate::error::Classify for SpectralError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        ErrorKind::Input
    }
}

/// Data window applied to each segment (periodic, "DFT-even" forms, as for
/// spectral estimation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Window {
    /// No window (boxcar).
    #[default]
    Rectangular,
    /// 0.5 - 0.5 cos(2 pi k / N).
    Hann,
    /// 0.54 - 0.46 cos(2 pi k / N).
    Hamming,
    /// 0.42 - 0.5 cos(2 pi k / N) + 0.08 cos(4 pi k / N).
    Blackman,
    /// SRS flat top (5 terms), for amplitude accuracy of sinusoids.
    FlatTop,
}

impl Window {
    /// The `n` window coefficients.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        let terms: &[f64] = match self {
            Window::Rectangular => &[1.0],
            Window::Hann => &[0.5, 0.5],
            Window::Hamming => &[0.54, 0.46],
            Window::Blackman => &[0.42, 0.5, 0.08],
            Window::FlatTop => &[1.0, 1.93, 1.29, 0.388, 0.028],
        };
        (0..n)
            .map(|k| {
                let x = 2.0 * PI * k as f64 / n as f64;
                terms
                    .iter()
                    .enumerate()
                    .map(|(j, &a)| if j % 2 == 0 { a } else { -a } * (j as f64 * x).cos())
                    .sum()
            })
            .collect()
    }
}

/// What is removed from each segment before windowing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Detrend {
    /// Nothing.
    #[default]
    None,
    /// The segment mean.
    Mean,
}

/// Windowing and averaging of [`h1_estimate`]. The default is the thesis's
/// set-up: one segment over the whole record, rectangular window.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WelchOptions {
    /// Samples per segment; `None`: the whole record as one segment.
    pub segment_len: Option<usize>,
    /// Fraction of a segment shared with the next one, in [0, 1) (0.5 is usual
    /// with Hann).
    pub overlap: f64,
    /// The data window.
    pub window: Window,
    /// Detrending per segment.
    pub detrend: Detrend,
    /// FFT length (zero padding) >= the segment length; `None`: the segment
    /// length.
    pub nfft: Option<usize>,
}

/// An FRF estimate on the FFT grid f_k = k fs / nfft, k = 0 ..= nfft / 2.
#[derive(Clone, Debug, PartialEq)]
pub struct FrfEstimate {
    /// Frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// H1 = S_yx / S_xx (output unit per input unit); NaN where S_xx = 0.
    pub h1: Vec<c64>,
    /// H2 = S_yy / S_xy; NaN where S_xy = 0.
    pub h2: Vec<c64>,
    /// Ordinary coherence |S_yx|^2 / (S_xx S_yy) in [0, 1]; 0 where a
    /// spectrum vanishes. Identically 1 for a single segment.
    pub coherence: Vec<f64>,
    /// Input auto-spectrum (input unit^2/Hz).
    pub s_xx: Vec<f64>,
    /// Output auto-spectrum (output unit^2/Hz).
    pub s_yy: Vec<f64>,
    /// Cross-spectrum conj(X) Y (input unit output unit/Hz).
    pub s_yx: Vec<c64>,
    /// Segments averaged.
    pub n_segments: usize,
}

impl FrfEstimate {
    /// 20 log10 |H1| (dB).
    pub fn h1_db(&self) -> Vec<f64> {
        self.h1.iter().map(|h| 20.0 * h.norm().log10()).collect()
    }
}

/// `fs` (Hz) must be finite and positive.
fn check_rate(fs: f64) -> Result<(), ArgumentError> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(ArgumentError::out_of_range("fs", fs, "finite and > 0 (Hz)"))
    }
}

/// H1 (and H2, coherence) estimate of the FRF from input `x` to output `y`,
/// both sampled at `fs` (Hz) with the same length; see [`WelchOptions`].
/// Samples after the last whole segment are not used.
pub fn h1_estimate(x: &[f64], y: &[f64], fs: f64, options: &WelchOptions) -> Result<FrfEstimate, SpectralError> {
    if x.len() != y.len() {
        return Err(ArgumentError::length("y", x.len(), y.len()).into());
    }
    check_rate(fs)?;
    if !(0.0..1.0).contains(&options.overlap) {
        return Err(ArgumentError::out_of_range("overlap", options.overlap, "in [0, 1)").into());
    }
    ArgumentError::check_finite("x", x)?;
    ArgumentError::check_finite("y", y)?;
    let seg = options.segment_len.unwrap_or(x.len());
    if seg < 2 || seg > x.len() {
        let expected = format!("2 <= segment_len <= {} (the samples)", x.len());
        return Err(ArgumentError::out_of_range("segment_len", seg, expected).into());
    }
    let nfft = options.nfft.unwrap_or(seg);
    if nfft < seg {
        return Err(ArgumentError::out_of_range("nfft", nfft, format!(">= the segment length {seg}")).into());
    }
    let step = (seg - (options.overlap * seg as f64).round() as usize).max(1);
    let n_segments = 1 + (x.len() - seg) / step;
    let win = options.window.coefficients(seg);
    let fft = FftPlanner::<f64>::new().plan_fft_forward(nfft);
    let nbin = nfft / 2 + 1;
    let mut s_xx = vec![0.0; nbin];
    let mut s_yy = vec![0.0; nbin];
    let mut s_yx = vec![c64::new(0.0, 0.0); nbin];
    let mut bx = vec![c64::new(0.0, 0.0); nfft];
    let mut by = vec![c64::new(0.0, 0.0); nfft];
    let mut scratch = vec![c64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let fill = |buf: &mut [c64], s: &[f64]| {
        let mean = match options.detrend {
            Detrend::None => 0.0,
            Detrend::Mean => s.iter().sum::<f64>() / s.len() as f64,
        };
        for (k, b) in buf.iter_mut().enumerate() {
            *b = if k < s.len() {
                c64::new((s[k] - mean) * win[k], 0.0)
            } else {
                c64::new(0.0, 0.0)
            };
        }
    };
    for q in 0..n_segments {
        let r = q * step..q * step + seg;
        fill(&mut bx, &x[r.clone()]);
        fill(&mut by, &y[r]);
        fft.process_with_scratch(&mut bx, &mut scratch);
        fft.process_with_scratch(&mut by, &mut scratch);
        for k in 0..nbin {
            s_xx[k] += bx[k].norm_sqr();
            s_yy[k] += by[k].norm_sqr();
            s_yx[k] += bx[k].conj() * by[k];
        }
    }
    let norm = fs * win.iter().map(|w| w * w).sum::<f64>() * n_segments as f64;
    for k in 0..nbin {
        let c = if k == 0 || (nfft.is_multiple_of(2) && k == nfft / 2) {
            1.0
        } else {
            2.0
        } / norm;
        s_xx[k] *= c;
        s_yy[k] *= c;
        s_yx[k] *= c;
    }
    let h1 = s_yx.iter().zip(&s_xx).map(|(&sy, &sx)| sy / sx).collect();
    let h2 = s_yx
        .iter()
        .zip(&s_yy)
        .map(|(&sy, &syy)| c64::new(syy, 0.0) / sy.conj())
        .collect();
    let coherence = (0..nbin)
        .map(|k| {
            let den = s_xx[k] * s_yy[k];
            if den > 0.0 {
                (s_yx[k].norm_sqr() / den).min(1.0)
            } else {
                0.0
            }
        })
        .collect();
    Ok(FrfEstimate {
        frequencies_hz: (0..nbin).map(|k| k as f64 * fs / nfft as f64).collect(),
        h1,
        h2,
        coherence,
        s_xx,
        s_yy,
        s_yx,
        n_segments,
    })
}

/// The one-sided amplitude spectrum of thesis appendix A.
#[derive(Clone, Debug, PartialEq)]
pub struct AmplitudeSpectrum {
    /// f_k = k fs / NFFT, k = 0 ..= NFFT / 2 (Hz).
    pub frequencies_hz: Vec<f64>,
    /// 2 |fft(s, NFFT)_k| / L (signal units).
    pub amplitude: Vec<f64>,
}

impl AmplitudeSpectrum {
    /// 20 log10 of the amplitude (dB), as the thesis plots it.
    pub fn db(&self) -> Vec<f64> {
        self.amplitude.iter().map(|a| 20.0 * a.log10()).collect()
    }
}

/// Thesis appendix A: `NFFT = 2^nextpow2(L); A = fft(s, NFFT) / L;` and the
/// amplitude `2 |A(1 : NFFT/2 + 1)|` at `fs / 2 * linspace(0, 1, NFFT/2 + 1)`.
pub fn amplitude_spectrum(s: &[f64], fs: f64) -> Result<AmplitudeSpectrum, SpectralError> {
    check_rate(fs)?;
    if s.is_empty() {
        return Err(ArgumentError::Shape {
            arg: "s".into(),
            expected: "at least 1 sample".into(),
            found: "length 0".into(),
        }
        .into());
    }
    ArgumentError::check_finite("s", s)?;
    let l = s.len();
    let nfft = l.next_power_of_two();
    let mut buf: Vec<c64> = (0..nfft)
        .map(|k| c64::new(if k < l { s[k] } else { 0.0 }, 0.0))
        .collect();
    FftPlanner::<f64>::new().plan_fft_forward(nfft).process(&mut buf);
    let nbin = nfft / 2 + 1;
    Ok(AmplitudeSpectrum {
        frequencies_hz: (0..nbin).map(|k| k as f64 * fs / nfft as f64).collect(),
        amplitude: buf[..nbin].iter().map(|z| 2.0 * z.norm() / l as f64).collect(),
    })
}
