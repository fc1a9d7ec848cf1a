//! Butterworth sensor prefilters against observation spillover: the
//! digital design as second-order sections (as `scipy.signal.butter(N, fc,
//! output='sos', fs=fs)`), the analog prototype as a state space, and the
//! closed loop of [`closed_loop`](super::closed_loop::closed_loop) extended
//! with the filter states on every sensor.
//!
//! Low-pass of even order N, cutoff f_c (Hz): analog sections
//! w_c^2 / (s^2 + 2 zeta_k w_c s + w_c^2), zeta_k = sin(pi (2k + 1) / (2N)),
//! k = 0 .. N/2; digital sections by the bilinear transform prewarped at
//! f_c, the most damped section first and the whole gain in the first
//! section (scipy's ordering).

use super::closed_loop::ClosedLoopError;
use crate::linalg::eig::eigenvalues;
use crate::plant::ModalPlant;
use core::f64::consts::PI;
use faer::{c64, Mat};

/// What is wrong with a filter request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// An order that is not a positive even number.
    #[error("order = {0} is invalid: expected an even number >= 2")]
    Order(usize),
    /// A frequency outside its range.
    #[error("{name} = {value} Hz is invalid: expected {expected}")]
    Frequency {
        /// "cutoff_hz" or "fs_hz".
        name: &'static str,
        /// Value (Hz).
        value: f64,
        /// Range.
        expected: &'static str,
    },
}

fn check(order: usize, cutoff_hz: f64) -> Result<(), FilterError> {
    if order == 0 || order % 2 != 0 {
        return Err(FilterError::Order(order));
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
        return Err(FilterError::Frequency {
            name: "cutoff_hz",
            value: cutoff_hz,
            expected: "finite and > 0",
        });
    }
    Ok(())
}

/// Damping ratios of the analog sections, most damped first.
fn section_damping(order: usize) -> impl Iterator<Item = f64> {
    (0..order / 2)
        .rev()
        .map(move |k| (PI * (2 * k + 1) as f64 / (2 * order) as f64).sin())
}

/// Digital Butterworth low-pass as rows [b0, b1, b2, a0 = 1, a1, a2].
pub fn butter_lowpass_sos(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<Vec<[f64; 6]>, FilterError> {
    check(order, cutoff_hz)?;
    if !(fs_hz.is_finite() && fs_hz > 2.0 * cutoff_hz) {
        return Err(FilterError::Frequency {
            name: "fs_hz",
            value: fs_hz,
            expected: "finite and > 2 cutoff_hz",
        });
    }
    let kb = 2.0 * fs_hz;
    let w = kb * (PI * cutoff_hz / fs_hz).tan();
    let mut gain = 1.0;
    let mut rows: Vec<[f64; 6]> = section_damping(order)
        .map(|z| {
            let a0 = kb * kb + 2.0 * z * w * kb + w * w;
            gain *= w * w / a0;
            let a1 = 2.0 * (w * w - kb * kb) / a0;
            let a2 = (kb * kb - 2.0 * z * w * kb + w * w) / a0;
            [1.0, 2.0, 1.0, 1.0, a1, a2]
        })
        .collect();
    for b in &mut rows[0][..3] {
        *b *= gain;
    }
    Ok(rows)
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

/// The analog Butterworth low-pass of even `order` and cutoff `cutoff_hz`
/// (Hz): the sections in series, each in the state [v, v'].
pub fn butter_lowpass_analog(order: usize, cutoff_hz: f64) -> Result<AnalogFilter, FilterError> {
    check(order, cutoff_hz)?;
    let w = 2.0 * PI * cutoff_hz;
    let n = order;
    let mut a = Mat::zeros(n, n);
    let mut b = Mat::zeros(n, 1);
    for (s, z) in section_damping(order).enumerate() {
        let (i, j) = (2 * s, 2 * s + 1);
        a[(i, j)] = 1.0;
        a[(j, i)] = -w * w;
        a[(j, j)] = -2.0 * z * w;
        // Input: the previous section's output w^2 v_prev (or u).
        if s == 0 {
            b[(j, 0)] = w * w;
        } else {
            a[(j, i - 2)] = w * w;
        }
    }
    let mut c = Mat::zeros(1, n);
    c[(0, n - 2)] = 1.0;
    Ok(AnalogFilter { a, b, c, d: 0.0 })
}

/// The filtered closed loop: its state matrix and eigenvalues.
#[derive(Clone, Debug)]
pub struct FilteredClosedLoop {
    /// State matrix over z = [x (2N); x_f (n_y n_f); x_hat (2 m_o)].
    pub a: Mat<f64>,
    /// Every eigenvalue of `a`.
    pub eigenvalues: Vec<c64>,
    /// Largest real part (1/s): negative = stable.
    pub max_real_part: f64,
}

/// The closed loop of [`closed_loop`](super::closed_loop::closed_loop) with
/// an observer `l` on `modes` whose sensor readings pass through `filter`
/// (one copy per sensor) before the observer:
/// x' = A x - B K x_hat, x_f' = A_f x_f + B_f (C x - D K x_hat),
/// x_hat' = (A_o - B_o K + L D_o K - L C_o) x_hat + L (C_f x_f + D_f y).
pub fn closed_loop_filtered(
    plant: &ModalPlant,
    modes: &[u32],
    k: &Mat<f64>,
    l: &Mat<f64>,
    filter: &AnalogFilter,
) -> Result<FilteredClosedLoop, ClosedLoopError> {
    let (obs, _) = plant.split(modes)?;
    let ss = plant.matrices();
    let o = obs.matrices();
    let (n, no) = (plant.n_states(), obs.n_states());
    let (na, ny) = (plant.actuator_names().len(), plant.sensor_names().len());
    let shape = |arg, m: &Mat<f64>, r, c| {
        if m.nrows() != r || m.ncols() != c {
            Err(ClosedLoopError::Shape {
                arg,
                rows: m.nrows(),
                cols: m.ncols(),
                expected: format!("{r}x{c}"),
            })
        } else {
            Ok(())
        }
    };
    shape("K", k, na, no)?;
    shape("L", l, no, ny)?;
    let nf = filter.a.nrows();
    let nfa = ny * nf;
    let size = n + nfa + no;
    let (fx, hx) = (n, n + nfa);
    let mut a = Mat::zeros(size, size);
    let bk = &ss.b * k;
    let dk = &ss.d * k; // (ny, no)
    a.as_mut().get_mut(0..n, 0..n).copy_from(&ss.a);
    a.as_mut().get_mut(0..n, hx..size).copy_from(-&bk);
    // Filter of sensor i on y_i = C_i x - (D K)_i x_hat.
    for i in 0..ny {
        let f0 = fx + i * nf;
        a.as_mut().get_mut(f0..f0 + nf, f0..f0 + nf).copy_from(&filter.a);
        for p in 0..nf {
            let bf = filter.b[(p, 0)];
            if bf != 0.0 {
                for j in 0..n {
                    a[(f0 + p, j)] += bf * ss.c[(i, j)];
                }
                for j in 0..no {
                    a[(f0 + p, hx + j)] -= bf * dk[(i, j)];
                }
            }
        }
    }
    // Observer: L (y_f - C_o x_hat - D_o u), u = -K x_hat; y_f = C_f x_f + D_f y.
    let obs_block = &o.a - &o.b * k - l * &o.c + l * &o.d * k;
    a.as_mut().get_mut(hx..size, hx..size).copy_from(&obs_block);
    for i in 0..ny {
        let f0 = fx + i * nf;
        for r in 0..no {
            let li = l[(r, i)];
            for p in 0..nf {
                a[(hx + r, f0 + p)] += li * filter.c[(0, p)];
            }
            if filter.d != 0.0 {
                for j in 0..n {
                    a[(hx + r, j)] += li * filter.d * ss.c[(i, j)];
                }
                for j in 0..no {
                    a[(hx + r, hx + j)] -= li * filter.d * dk[(i, j)];
                }
            }
        }
    }
    let eig = eigenvalues(a.as_ref()).ok_or(ClosedLoopError::NoConvergence)?;
    let max_real_part = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    Ok(FilteredClosedLoop {
        a,
        eigenvalues: eig,
        max_real_part,
    })
}
