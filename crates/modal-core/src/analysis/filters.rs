//! Butterworth sensor prefilters against observation spillover: the
//! digital design as second-order sections (as `scipy.signal.butter(N, Wn,
//! btype, output='sos', fs=fs)`), the analog prototype as a state space, and
//! the closed loop of [`closed_loop`](super::closed_loop::closed_loop)
//! extended with the filter states on every sensor.
//!
//! Low-pass of order N, cutoff f_c (Hz): analog sections
//! w_c^2 / (s^2 + 2 zeta_k w_c s + w_c^2), zeta_k = sin(pi (2k + 1) / (2N)),
//! k = 0 .. N/2, and for odd N one first-order section w_c / (s + w_c).
//! Band-pass of order N (2N poles), band [f_1, f_2] (Hz): the normalised
//! prototype poles p_k mapped by s^2 - p_k b s + w_0^2 = 0, w_0 = sqrt(w_1
//! w_2), b = w_2 - w_1, giving N sections b s / (s^2 + a_1 s + a_0).
//! Digital sections by the bilinear transform prewarped at the cutoffs,
//! ordered by pole radius (the section nearest the unit circle last) with the
//! whole gain in the first section, as scipy orders them; numerators are
//! [1, 2, 1] (low-pass), [1, 1, 0] (first order) and [1, 0, -1] (band-pass).

use super::closed_loop::{ClosedLoop, ClosedLoopError};
use crate::error::{name_enum, ArgumentError};
use crate::plant::ModalPlant;
use core::f64::consts::PI;
use faer::{c64, Mat};

/// What is wrong with a filter request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// A bad argument, named: order 0 (`order`), an edge or sample rate
    /// that is not finite and > 0, a band edge at or above the Nyquist
    /// frequency or `high_hz` not above `low_hz` (`cutoff_hz`, `low_hz`,
    /// `high_hz`, `fs_hz`; Hz).
    #[error(transparent)]
    Argument(#[from] ArgumentError),
}

impl crate::error::Classify for FilterError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) => ErrorKind::Input,
        }
    }
}

/// The pass band of a Butterworth filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Band {
    /// Pass below `cutoff_hz` (Hz, -3 dB).
    LowPass {
        /// -3 dB frequency (Hz).
        cutoff_hz: f64,
    },
    /// Pass between `low_hz` and `high_hz` (Hz, both -3 dB).
    BandPass {
        /// Lower -3 dB frequency (Hz).
        low_hz: f64,
        /// Upper -3 dB frequency (Hz).
        high_hz: f64,
    },
}

/// The name of a [`Band`]: "lowpass" or "bandpass" (scipy's `btype`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BandKind {
    /// [`Band::LowPass`].
    LowPass,
    /// [`Band::BandPass`].
    BandPass,
}

name_enum!(BandKind, "btype", {
    LowPass => "lowpass",
    BandPass => "bandpass",
});

/// A Butterworth filter: order (low-pass: N poles; band-pass: 2N poles) and
/// band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Butterworth {
    /// Prototype order N >= 1.
    pub order: usize,
    /// Pass band.
    pub band: Band,
}

/// One analog section: denominator s^2 + a1 s + a0 (or s + a0 for
/// `first`), numerator by kind.
#[derive(Clone, Copy, Debug)]
struct Section {
    kind: Kind,
    a1: f64,
    a0: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// a0 / (s + a0).
    First,
    /// a0 / (s^2 + a1 s + a0).
    LowPass,
    /// b s / (s^2 + a1 s + a0).
    BandPass(f64),
}

/// The highest Butterworth order: its poles lie 90/order degrees apart on
/// the circle, and past this a filter is no design a rig runs (scipy's
/// `butter` takes any order; 64 gives 32 second-order sections).
pub const MAX_ORDER: usize = 64;

/// A frequency `arg` (Hz): finite and > 0.
fn positive(arg: &'static str, value: f64) -> Result<(), ArgumentError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ArgumentError::out_of_range(arg, value, "finite and > 0 (Hz)"))
    }
}

impl Butterworth {
    /// Low-pass of `order` with -3 dB frequency `cutoff_hz` (Hz).
    pub fn lowpass(order: usize, cutoff_hz: f64) -> Self {
        Self {
            order,
            band: Band::LowPass { cutoff_hz },
        }
    }

    /// Band-pass of prototype `order` between `low_hz` and `high_hz` (Hz).
    pub fn bandpass(order: usize, low_hz: f64, high_hz: f64) -> Self {
        Self {
            order,
            band: Band::BandPass { low_hz, high_hz },
        }
    }

    /// Checks the order and band; with `fs_hz`, also that every edge is
    /// below the Nyquist frequency.
    pub fn validate(&self, fs_hz: Option<f64>) -> Result<(), FilterError> {
        if self.order == 0 || self.order > MAX_ORDER {
            let expected = format!("1 ..= {MAX_ORDER} (a section per pole pair, each a multiply-add chain per sample)");
            return Err(ArgumentError::out_of_range("order", self.order, expected).into());
        }
        let edges: [(&'static str, f64); 2] = match self.band {
            Band::LowPass { cutoff_hz } => [("cutoff_hz", cutoff_hz), ("cutoff_hz", cutoff_hz)],
            Band::BandPass { low_hz, high_hz } => [("low_hz", low_hz), ("high_hz", high_hz)],
        };
        for (name, f) in edges {
            positive(name, f)?;
        }
        if let Band::BandPass { low_hz, high_hz } = self.band {
            if low_hz >= high_hz {
                let expected = format!("> low_hz = {low_hz} Hz (low_hz < high_hz)");
                return Err(ArgumentError::out_of_range("high_hz", high_hz, expected).into());
            }
        }
        if let Some(fs) = fs_hz {
            positive("fs_hz", fs)?;
            for (name, f) in edges {
                if f >= 0.5 * fs {
                    let expected = format!("< the Nyquist frequency {} Hz", 0.5 * fs);
                    return Err(ArgumentError::out_of_range(name, f, expected).into());
                }
            }
        }
        Ok(())
    }

    /// Number of filter states (low-pass: N; band-pass: 2N).
    pub fn n_states(&self) -> usize {
        match self.band {
            Band::LowPass { .. } => self.order,
            Band::BandPass { .. } => 2 * self.order,
        }
    }

    /// Analog sections at the edges `warp(f)` (rad/s).
    fn sections(&self, warp: impl Fn(f64) -> f64) -> Vec<Section> {
        let n = self.order;
        let pole_angle = |k: usize| PI * (2 * k + 1) as f64 / (2 * n) as f64;
        match self.band {
            Band::LowPass { cutoff_hz } => {
                let w = warp(cutoff_hz);
                let first = (n % 2 == 1).then_some(Section {
                    kind: Kind::First,
                    a1: 0.0,
                    a0: w,
                });
                first
                    .into_iter()
                    .chain((0..n / 2).rev().map(|k| Section {
                        kind: Kind::LowPass,
                        a1: 2.0 * pole_angle(k).sin() * w,
                        a0: w * w,
                    }))
                    .collect()
            }
            Band::BandPass { low_hz, high_hz } => {
                let (w1, w2) = (warp(low_hz), warp(high_hz));
                let (b, w0sq) = (w2 - w1, w1 * w2);
                let mut out = Vec::with_capacity(n);
                // Prototype poles -sin(theta_k) + j cos(theta_k), upper half.
                for k in 0..n / 2 {
                    let p = c64::new(-pole_angle(k).sin(), pole_angle(k).cos());
                    let pb = p * b;
                    let disc = (pb * pb - c64::new(4.0 * w0sq, 0.0)).sqrt();
                    for r in [(pb + disc) * 0.5, (pb - disc) * 0.5] {
                        out.push(Section {
                            kind: Kind::BandPass(b),
                            a1: -2.0 * r.re,
                            a0: r.re * r.re + r.im * r.im,
                        });
                    }
                }
                if n % 2 == 1 {
                    out.push(Section {
                        kind: Kind::BandPass(b),
                        a1: b,
                        a0: w0sq,
                    });
                }
                out
            }
        }
    }

    /// Digital design at the sample rate `fs_hz` (Hz) as rows
    /// [b0, b1, b2, a0 = 1, a1, a2]; ceil(N/2) rows (low-pass) or N rows
    /// (band-pass).
    pub fn sos(&self, fs_hz: f64) -> Result<Vec<[f64; 6]>, FilterError> {
        self.validate(Some(fs_hz))?;
        let kb = 2.0 * fs_hz;
        let mut gain = 1.0;
        let mut rows: Vec<[f64; 6]> = self
            .sections(|f| kb * (PI * f / fs_hz).tan())
            .into_iter()
            .map(|s| {
                let (num, d0, d1, d2) = match s.kind {
                    Kind::First => ([1.0, 1.0, 0.0], kb + s.a0, s.a0 - kb, 0.0),
                    _ => {
                        let num = if s.kind == Kind::LowPass {
                            [1.0, 2.0, 1.0]
                        } else {
                            [1.0, 0.0, -1.0]
                        };
                        (
                            num,
                            kb * kb + s.a1 * kb + s.a0,
                            2.0 * (s.a0 - kb * kb),
                            kb * kb - s.a1 * kb + s.a0,
                        )
                    }
                };
                gain *= match s.kind {
                    Kind::BandPass(b) => b * kb,
                    _ => s.a0,
                } / d0;
                [num[0], num[1], num[2], 1.0, d1 / d0, d2 / d0]
            })
            .collect();
        // Pole radius^2: a2 for a pair, a1^2 for a first-order section.
        let radius = |r: &[f64; 6]| if r[5] == 0.0 { r[4] * r[4] } else { r[5].abs() };
        rows.sort_by(|x, y| radius(x).total_cmp(&radius(y)));
        for b in &mut rows[0][..3] {
            *b *= gain;
        }
        Ok(rows)
    }

    /// Analog design: the sections in series, each in the state [v, v']
    /// (first order: `[v]`), input gain on the highest derivative.
    pub fn analog(&self) -> Result<AnalogFilter, FilterError> {
        self.validate(None)?;
        let n = self.n_states();
        let mut a = Mat::zeros(n, n);
        let mut b = Mat::zeros(n, 1);
        let mut c = Mat::zeros(1, n);
        // Output of the previous section: (state index, gain).
        let mut prev: Option<(usize, f64)> = None;
        let mut i = 0;
        for s in self.sections(|f| 2.0 * PI * f) {
            let (drive, input, out) = match s.kind {
                Kind::First => {
                    a[(i, i)] = -s.a0;
                    (i, s.a0, (i, 1.0))
                }
                kind => {
                    a[(i, i + 1)] = 1.0;
                    a[(i + 1, i)] = -s.a0;
                    a[(i + 1, i + 1)] = -s.a1;
                    match kind {
                        Kind::BandPass(bw) => (i + 1, 1.0, (i + 1, bw)),
                        _ => (i + 1, s.a0, (i, 1.0)),
                    }
                }
            };
            match prev {
                None => b[(drive, 0)] = input,
                Some((j, g)) => a[(drive, j)] = input * g,
            }
            prev = Some(out);
            i = drive + 1;
        }
        if let Some((j, g)) = prev {
            c[(0, j)] = g;
        }
        Ok(AnalogFilter { a, b, c, d: 0.0 })
    }
}

/// Digital Butterworth low-pass of `order` at `cutoff_hz` (Hz), sampled at
/// `fs_hz` (Hz): [`Butterworth::sos`].
pub fn butter_lowpass_sos(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<Vec<[f64; 6]>, FilterError> {
    Butterworth::lowpass(order, cutoff_hz).sos(fs_hz)
}

/// A continuous SISO filter x_f' = A x_f + B u, y = C x_f + D u.
#[derive(Clone, Debug)]
pub struct AnalogFilter {
    /// (n_f, n_f).
    pub a: Mat<f64>,
    /// (n_f, 1).
    pub b: Mat<f64>,
    /// (1, n_f).
    pub c: Mat<f64>,
    /// Feedthrough.
    pub d: f64,
}

/// The analog Butterworth low-pass of `order` and cutoff `cutoff_hz` (Hz):
/// [`Butterworth::analog`].
pub fn butter_lowpass_analog(order: usize, cutoff_hz: f64) -> Result<AnalogFilter, FilterError> {
    Butterworth::lowpass(order, cutoff_hz).analog()
}

/// The closed loop of [`closed_loop`](super::closed_loop::closed_loop) with
/// an observer `l` on `modes` whose sensor readings pass through `filter`
/// (one copy per sensor) before the observer, over the state
/// z = [x (2N); x_f (n_y n_f, sensor by sensor); x_hat (2 m_o)]:
/// x' = A x - B K x_hat + B_w w, x_f' = A_f x_f + B_f y,
/// x_hat' = (A_o - B_o K + L D_o K - L C_o) x_hat + L (C_f x_f + D_f y),
/// with the raw sensor reading y = C x - D K x_hat + D_w w (`c_y`, `d_y`)
/// and u = -K x_hat (`c_u`). The spillover matrices are the unfiltered
/// loop's.
pub fn closed_loop_filtered(
    plant: &ModalPlant,
    modes: &[u32],
    k: &Mat<f64>,
    l: &Mat<f64>,
    filter: &AnalogFilter,
) -> Result<ClosedLoop, ClosedLoopError> {
    let (obs, rest) = plant.split(modes)?;
    let ss = plant.matrices();
    let o = obs.matrices();
    let (n, no) = (plant.n_states(), obs.n_states());
    let (na, ny, nw) = (
        plant.actuator_names().len(),
        plant.sensor_names().len(),
        plant.disturbance_names().len(),
    );
    crate::linalg::check_matrix(k.as_ref(), "K", na, no)?;
    crate::linalg::check_matrix(l.as_ref(), "L", no, ny)?;
    let nf = filter.a.nrows();
    let nfa = ny * nf;
    let size = n + nfa + no;
    let (fx, hx) = (n, n + nfa);
    // Raw sensor readings y = C_y z + D_w w.
    let mut c_y = Mat::zeros(ny, size);
    c_y.as_mut().get_mut(.., 0..n).copy_from(&ss.c);
    c_y.as_mut().get_mut(.., hx..size).copy_from(-&ss.d * k);
    let mut a = Mat::zeros(size, size);
    let mut b_w = Mat::zeros(size, nw);
    a.as_mut().get_mut(0..n, 0..n).copy_from(&ss.a);
    a.as_mut().get_mut(0..n, hx..size).copy_from(-&ss.b * k);
    b_w.as_mut().get_mut(0..n, ..).copy_from(&ss.b_w);
    // Observer: L (y_f - C_o x_hat - D_o u), u = -K x_hat.
    let obs_block = &o.a - &o.b * k - l * &o.c + l * &o.d * k;
    a.as_mut().get_mut(hx..size, hx..size).copy_from(&obs_block);
    // Filter of sensor i on y_i; y_f,i = C_f x_f,i + D_f y_i into the observer.
    for i in 0..ny {
        let f0 = fx + i * nf;
        a.as_mut().get_mut(f0..f0 + nf, f0..f0 + nf).copy_from(&filter.a);
        for (rows, gain) in [(f0..f0 + nf, None), (hx..size, Some(filter.d))] {
            for (p, r) in rows.enumerate() {
                // Coefficient of y_i in row r.
                let g = match gain {
                    None => filter.b[(p, 0)],
                    Some(d) => l[(p, i)] * d,
                };
                if g == 0.0 {
                    continue;
                }
                for j in 0..size {
                    a[(r, j)] += g * c_y[(i, j)];
                }
                for j in 0..nw {
                    b_w[(r, j)] += g * ss.d_w[(i, j)];
                }
            }
        }
        for r in 0..no {
            for p in 0..nf {
                a[(hx + r, f0 + p)] += l[(r, i)] * filter.c[(0, p)];
            }
        }
    }
    let mut c_u = Mat::zeros(na, size);
    c_u.as_mut().get_mut(.., hx..size).copy_from(-k);
    let control_spillover = match &rest {
        Some(r) => &r.b() * k,
        None => Mat::zeros(0, no),
    };
    let observation_spillover = match &rest {
        Some(r) => l * &r.c(),
        None => Mat::zeros(no, 0),
    };
    ClosedLoop::from_parts(
        a,
        b_w,
        c_y,
        ss.d_w.clone(),
        c_u,
        control_spillover,
        observation_spillover,
    )
}
