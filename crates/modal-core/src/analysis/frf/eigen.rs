//! The `Eigen` kernel: the pole-residue sum of the balanced conjugate
//! eigenbasis ([`ConjugateEigenbasis`]), conjugate pairs folded into real
//! second-order terms.

use crate::linalg::eigenbasis::ConjugateEigenbasis;
use faer::{c64, MatRef};
use std::f64::consts::PI;

/// Pole-residue data of the eigen kernel: conjugate pairs folded into
/// second-order terms (b + a s) / (s^2 + p1 s + p0), real poles as
/// r / (s - lambda).
#[derive(Clone, Debug)]
pub(super) struct EigenKernel {
    /// Per pair: (p0, p1) = (|lambda|^2, -2 Re lambda).
    pair_den: Vec<(f64, f64)>,
    /// Per pair and channel (pair-major): (a, b) = (2 Re R, -2 Re(R conj(lambda))).
    pair_num: Vec<(f64, f64)>,
    /// Real poles lambda.
    real_poles: Vec<f64>,
    /// Per real pole and channel: the real residue.
    real_res: Vec<f64>,
    /// Largest eigenvalue condition number.
    pub(super) max_condition: f64,
}

impl EigenKernel {
    /// The pole-residue form of the balanced system `(D^-1 B, C D)` on the
    /// conjugate eigenbasis `basis` (kept coordinates only: a pair's lower
    /// member is its upper member's conjugate).
    pub(super) fn new(basis: &ConjugateEigenbasis, b: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Self {
        let (no, ni) = (c.nrows(), b.ncols());
        let size = no * ni;
        let cv = basis.output(c);
        let wb = basis.input(b);
        let mut kernel = EigenKernel {
            pair_den: Vec::new(),
            pair_num: Vec::new(),
            real_poles: Vec::new(),
            real_res: Vec::new(),
            max_condition: basis.condition(),
        };
        for (k, kept) in basis.kept().iter().enumerate() {
            let z = kept.lambda;
            let residue = |i: usize, j: usize| cv[(i, k)] * wb[(k, j)];
            if kept.pair {
                kernel.pair_den.push((z.norm_sqr(), -2.0 * z.re));
                for i in 0..no {
                    for j in 0..ni {
                        let r = residue(i, j);
                        kernel.pair_num.push((2.0 * r.re, -2.0 * (r * z.conj()).re));
                    }
                }
            } else {
                kernel.real_poles.push(z.re);
                kernel.real_res.extend(
                    (0..no)
                        .flat_map(|i| (0..ni).map(move |j| (i, j)))
                        .map(|(i, j)| residue(i, j).re),
                );
            }
        }
        debug_assert_eq!(kernel.pair_num.len(), kernel.pair_den.len() * size);
        kernel
    }

    /// The response at `freqs_hz` plus the feedthrough `d` (row-major,
    /// one entry per channel), frequency-major.
    pub(super) fn eval(&self, d: &[f64], freqs_hz: &[f64]) -> Vec<c64> {
        let e = self;
        let nf = freqs_hz.len();
        let size = d.len();
        let w: Vec<f64> = freqs_hz.iter().map(|f| 2.0 * PI * f).collect();
        let w2: Vec<f64> = w.iter().map(|x| x * x).collect();
        // Channel-major accumulators, contiguous in frequency (vectorises).
        let mut re = vec![0.0; size * nf];
        let mut im = vec![0.0; size * nf];
        let mut t_re = vec![0.0; nf];
        let mut t_im = vec![0.0; nf];
        for (p, &(p0, p1)) in e.pair_den.iter().enumerate() {
            // 1 / (p0 - w^2 + i p1 w)
            for k in 0..nf {
                let (x, y) = (p0 - w2[k], p1 * w[k]);
                let inv = 1.0 / (x * x + y * y);
                t_re[k] = x * inv;
                t_im[k] = -y * inv;
            }
            for ch in 0..size {
                let (a, b) = e.pair_num[p * size + ch];
                let (r, i) = (&mut re[ch * nf..(ch + 1) * nf], &mut im[ch * nf..(ch + 1) * nf]);
                // (b + i a w) (t_re + i t_im)
                for k in 0..nf {
                    let nim = a * w[k];
                    r[k] += b * t_re[k] - nim * t_im[k];
                    i[k] += b * t_im[k] + nim * t_re[k];
                }
            }
        }
        for (p, &lambda) in e.real_poles.iter().enumerate() {
            // 1 / (i w - lambda)
            for k in 0..nf {
                let inv = 1.0 / (lambda * lambda + w2[k]);
                t_re[k] = -lambda * inv;
                t_im[k] = -w[k] * inv;
            }
            for ch in 0..size {
                let res = e.real_res[p * size + ch];
                let (r, i) = (&mut re[ch * nf..(ch + 1) * nf], &mut im[ch * nf..(ch + 1) * nf]);
                for k in 0..nf {
                    r[k] += res * t_re[k];
                    i[k] += res * t_im[k];
                }
            }
        }
        let mut data = Vec::with_capacity(nf * size);
        for k in 0..nf {
            for ch in 0..size {
                data.push(c64::new(re[ch * nf + k] + d[ch], im[ch * nf + k]));
            }
        }
        data
    }
}
