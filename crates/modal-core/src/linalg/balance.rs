//! Symplectic balancing of Hamiltonian matrices (Benner 2000, "Symplectic
//! balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22).
//!
//! For `H = [[A, G], [Q, -A^T]]` (`G`, `Q` symmetric, all blocks `n x n`)
//! a symplectic diagonal similarity `D = diag(D1, D1^-1)` keeps the
//! Hamiltonian structure:
//! `D^-1 H D = [[D1^-1 A D1, D1^-1 G D1^-1], [D1 Q D1, -(D1^-1 A D1)^T]]`.
//! Index `i` of `D1` scales column `i` and row `n+i` of `H` by `d_i` and
//! row `i` and column `n+i` by `1/d_i`; the Parlett-Reinsch iteration
//! balances the 1-norms of these two groups with powers of two (exact in
//! floating point).

use faer::{Mat, MatRef};

/// Returns `d` (length `n`, powers of two) balancing the Hamiltonian built
/// from `a`, `g`, `q` (each `n x n`; only magnitudes matter, signs are
/// ignored).
///
/// For the Riccati equation `A^T X + X A - X G X + Q = 0` this corresponds
/// to the data `A' = D1^-1 A D1`, `B' = D1^-1 B`, `Q' = D1 Q D1`,
/// `S' = D1 S` and solution `X' = D1 X D1`.
pub fn symplectic_scaling(a: MatRef<'_, f64>, g: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut a = Mat::from_fn(n, n, |i, j| a[(i, j)].abs());
    let mut g = Mat::from_fn(n, n, |i, j| g[(i, j)].abs());
    let mut q = Mat::from_fn(n, n, |i, j| q[(i, j)].abs());
    let mut d = vec![1.0f64; n];
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            // Group growing with d_i: column i and row n+i of H.
            let mut c = 0.0;
            // Group shrinking with d_i: row i and column n+i of H.
            let mut r = 0.0;
            for k in 0..n {
                if k != i {
                    c += 2.0 * a[(k, i)];
                    r += 2.0 * a[(i, k)];
                }
                c += q[(k, i)] + q[(i, k)];
                r += g[(i, k)] + g[(k, i)];
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0f64;
            let (mut cc, mut rr) = (c, r);
            while cc * 2.0 <= rr / 2.0 {
                f *= 2.0;
                cc *= 2.0;
                rr /= 2.0;
            }
            while cc / 2.0 >= rr * 2.0 {
                f /= 2.0;
                cc /= 2.0;
                rr *= 2.0;
            }
            if f != 1.0 && cc + rr < 0.95 * (c + r) {
                changed = true;
                d[i] *= f;
                for k in 0..n {
                    a[(k, i)] *= f;
                    a[(i, k)] /= f;
                    q[(k, i)] *= f;
                    q[(i, k)] *= f;
                    g[(k, i)] /= f;
                    g[(i, k)] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balances_badly_scaled_oscillator() {
        // Modal oscillator with w = 1e3: A = [[0, 1], [-w^2, -2 z w]].
        let w = 1.0e3;
        let a = faer::mat![[0.0, 1.0], [-w * w, -0.02 * w]];
        let g = faer::mat![[0.0, 0.0], [0.0, 1.0]];
        let q = faer::mat![[w * w, 0.0], [0.0, 1.0]];
        let d = symplectic_scaling(a.as_ref(), g.as_ref(), q.as_ref());
        for v in &d {
            assert_eq!(v.log2().fract(), 0.0, "power of two");
        }
        let h_norm = |d: &[f64]| {
            let s = |i: usize, j: usize| a[(i, j)] * d[j] / d[i];
            let mut m = 0.0f64;
            for i in 0..2 {
                for j in 0..2 {
                    m = m
                        .max(s(i, j).abs())
                        .max((g[(i, j)] / (d[i] * d[j])).abs())
                        .max((q[(i, j)] * d[i] * d[j]).abs());
                }
            }
            m
        };
        assert!(
            h_norm(&d) < 0.1 * h_norm(&[1.0, 1.0]),
            "{} vs {}",
            h_norm(&d),
            h_norm(&[1.0, 1.0])
        );
    }
}
