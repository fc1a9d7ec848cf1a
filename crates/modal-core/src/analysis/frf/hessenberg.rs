//! The `Hessenberg` kernel: orthogonal reduction once, one O(n^2)
//! Hessenberg solve per frequency (Laub 1981, SLICOT TB05AD).

use super::row_major;
use super::solve::back_substitute;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder;
use faer::linalg::qr::no_pivoting::factor::recommended_block_size;
use faer::{c64, Conj, Mat, Par};
use std::f64::consts::PI;

/// The Hessenberg kernel: H = Q^T A_bal Q, Q^T B_bal, C_bal Q, row-major.
#[derive(Clone, Debug)]
pub(super) struct HessenbergKernel {
    /// State dimension.
    n: usize,
    /// n x n upper Hessenberg matrix.
    h: Vec<f64>,
    /// (n, n_in) Q^T B.
    qb: Vec<f64>,
    /// (n_out, n) C Q.
    cq: Vec<f64>,
}

impl HessenbergKernel {
    /// Reduces the balanced system `(A, B, C)` by faer's blocked Householder
    /// Hessenberg reduction `A = Q H Q^T`, and applies `Q` to `B` and `C`
    /// (its reflectors, without forming `Q`).
    pub(super) fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>) -> Self {
        let n = a.nrows();
        let (mut h, mut qb, mut cq) = (a, b, c);
        if n > 2 {
            let par = Par::Seq;
            let bs = recommended_block_size::<f64>(n - 1, n - 1);
            let mut reflectors = Mat::<f64>::zeros(bs, n - 1);
            let mut mem = MemBuffer::new(StackReq::any_of(&[
                hessenberg_in_place_scratch::<f64>(n, bs, par, Default::default()),
                householder::apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<f64>(
                    n - 1,
                    bs,
                    qb.ncols(),
                ),
                householder::apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(
                    n - 1,
                    bs,
                    cq.nrows(),
                ),
            ]));
            let stack = MemStack::new(&mut mem);
            hessenberg_in_place(h.as_mut(), reflectors.as_mut(), par, stack, Default::default());
            let basis = h.as_ref().submatrix(1, 0, n - 1, n - 1);
            let rows = qb.nrows();
            householder::apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
                basis,
                reflectors.as_ref(),
                Conj::No,
                qb.as_mut().subrows_mut(1, rows - 1),
                par,
                stack,
            );
            householder::apply_block_householder_sequence_on_the_right_in_place_with_conj(
                basis,
                reflectors.as_ref(),
                Conj::No,
                cq.as_mut().subcols_mut(1, n - 1),
                par,
                stack,
            );
            for j in 0..n {
                for i in j + 2..n {
                    h[(i, j)] = 0.0;
                }
            }
        }
        HessenbergKernel {
            n,
            h: row_major(h.as_ref()),
            qb: row_major(qb.as_ref()),
            cq: row_major(cq.as_ref()),
        }
    }

    /// The response at `freqs_hz` plus the feedthrough `d` (`n_out x
    /// n_in`, row-major), frequency-major.
    pub(super) fn eval(&self, d: &[f64], n_in: usize, freqs_hz: &[f64]) -> Vec<c64> {
        let hk = self;
        let (n, ni, no) = (hk.n, n_in, d.len() / n_in.max(1));
        let mut m = vec![c64::new(0.0, 0.0); n * n];
        let mut x = vec![c64::new(0.0, 0.0); n * ni];
        let mut data = Vec::with_capacity(freqs_hz.len() * no * ni);
        for &f in freqs_hz {
            if crate::cancel::cancelled() {
                data.resize(freqs_hz.len() * no * ni, c64::new(f64::NAN, f64::NAN)); // cancelled: NaN from here
                break;
            }
            let w = 2.0 * PI * f;
            // M = jw I - H (upper Hessenberg, row-major), X = Q^T B.
            for i in 0..n {
                for j in i.saturating_sub(1)..n {
                    m[i * n + j] = c64::new(-hk.h[i * n + j], if i == j { w } else { 0.0 });
                }
            }
            for (xv, &bv) in x.iter_mut().zip(&hk.qb) {
                *xv = c64::new(bv, 0.0);
            }
            hessenberg_solve(&mut m, &mut x, n, ni);
            for i in 0..no {
                for j in 0..ni {
                    let s: c64 = (0..n).map(|l| x[l * ni + j] * hk.cq[i * n + l]).sum();
                    data.push(s + d[i * ni + j]);
                }
            }
        }
        data
    }
}

/// Solves M X = X0 in place for upper Hessenberg row-major M (n x n) and X
/// (n x ni, row-major) by Gaussian elimination with partial pivoting between
/// adjacent rows.
fn hessenberg_solve(m: &mut [c64], x: &mut [c64], n: usize, ni: usize) {
    for k in 0..n.saturating_sub(1) {
        if m[(k + 1) * n + k].norm_sqr() > m[k * n + k].norm_sqr() {
            for j in k..n {
                m.swap(k * n + j, (k + 1) * n + j);
            }
            for j in 0..ni {
                x.swap(k * ni + j, (k + 1) * ni + j);
            }
        }
        let l = m[(k + 1) * n + k] / m[k * n + k];
        for j in k + 1..n {
            let v = m[k * n + j];
            m[(k + 1) * n + j] -= l * v;
        }
        for j in 0..ni {
            let v = x[k * ni + j];
            x[(k + 1) * ni + j] -= l * v;
        }
    }
    back_substitute(m, x, n, ni);
}
