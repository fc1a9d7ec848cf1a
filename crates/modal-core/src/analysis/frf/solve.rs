//! The small allocation-free complex solver of the per-frequency systems
//! (the dense FRF kernel, [`super::LoopFrf`], and `analysis::robust`).

use faer::c64;

/// Solves M X = X0 in place for a square row-major M (n x n) and X (n x ni,
/// row-major) by Gaussian elimination with partial pivoting. A zero pivot
/// (singular M) gives non-finite entries.
pub(crate) fn lu_solve(m: &mut [c64], x: &mut [c64], n: usize, ni: usize) {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].norm_sqr().total_cmp(&m[j * n + k].norm_sqr()))
            .unwrap_or(k);
        if p != k {
            for j in 0..n {
                m.swap(k * n + j, p * n + j);
            }
            for j in 0..ni {
                x.swap(k * ni + j, p * ni + j);
            }
        }
        let inv = m[k * n + k].inv();
        for i in k + 1..n {
            let l = m[i * n + k] * inv;
            if l == c64::new(0.0, 0.0) {
                continue;
            }
            for j in k + 1..n {
                let v = m[k * n + j];
                m[i * n + j] -= l * v;
            }
            for j in 0..ni {
                let v = x[k * ni + j];
                x[i * ni + j] -= l * v;
            }
        }
    }
    back_substitute(m, x, n, ni);
}

/// Solves U X = X0 in place for the upper triangle U of the row-major `m`
/// (n x n) and X (n x ni, row-major): the back substitution of [`lu_solve`]
/// and of the Hessenberg kernel's solve.
#[inline]
pub(super) fn back_substitute(m: &[c64], x: &mut [c64], n: usize, ni: usize) {
    for k in (0..n).rev() {
        let inv = m[k * n + k].inv();
        for j in 0..ni {
            let mut s = x[k * ni + j];
            for l in k + 1..n {
                s -= m[k * n + l] * x[l * ni + j];
            }
            x[k * ni + j] = s * inv;
        }
    }
}
