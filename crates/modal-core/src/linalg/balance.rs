//! Balancing by diagonal similarities of powers of two: one Parlett-Reinsch
//! iteration (EISPACK `balanc` without permutations) behind both
//!
//! * [`Balancing::of_matrix`]: a square matrix, `D^-1 A D` (the general
//!   eigenvalue problems, the FRF and the eigenbasis stepper), and
//! * [`Balancing::symplectic`]: a Hamiltonian matrix
//!   `H = [[A, G], [Q, -A^T]]` (`G`, `Q` symmetric, all blocks `n x n`;
//!   Benner 2000, "Symplectic balancing of Hamiltonian matrices", SIAM J.
//!   Sci. Comput. 22) by `D = diag(D1, D1^-1)`, which keeps the structure:
//!   `D^-1 H D = [[D1^-1 A D1, D1^-1 G D1^-1], [D1 Q D1, -(D1^-1 A D1)^T]]`.
//!   Index `i` of `D1` scales column `i` and row `n+i` of `H` by `d_i` and
//!   row `i` and column `n+i` by `1/d_i`.
//!
//! Both balance, index by index, the 1-norm of the group of entries that
//! grows with `d_i` against the group that shrinks with it; only the groups
//! and the accepted band of their ratio differ (`Band`). Powers of two
//! make every scaling exact in floating point, so the eigenvalues are
//! unchanged and only their computed accuracy improves.

use faer::{Mat, MatRef};

/// The diagonal `D = diag(d)` (powers of two) of a balancing, and its
/// application to the matrices that go with the balanced one.
#[derive(Clone, Debug, PartialEq)]
pub struct Balancing {
    d: Vec<f64>,
}

/// Where the Parlett-Reinsch search stops, in terms of the ratio
/// `rho = c f^2 / r` of the growing group `c` and the shrinking group `r`
/// after a scaling by `f`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Band {
    /// EISPACK `balanc`: `rho` in `[1/2, 2)`, `f` within `1e+-150`, at most
    /// 200 sweeps.
    Eispack,
    /// Benner's symplectic balancing as written here: `rho` in `(1/4, 4)`,
    /// at most 100 sweeps.
    Symplectic,
}

impl Band {
    fn max_sweeps(self) -> usize {
        match self {
            Band::Eispack => 200,
            Band::Symplectic => 100,
        }
    }

    /// The power of two `f` that brings `c f^2 / r` into the band.
    fn factor(self, c: f64, r: f64) -> f64 {
        let mut f = 1.0f64;
        match self {
            Band::Eispack => {
                // `c` tracks c f^2 (exact: powers of two).
                let mut c = c;
                while c < r / 2.0 && f < 1e150 {
                    f *= 2.0;
                    c *= 4.0;
                }
                while c >= r * 2.0 && f > 1e-150 {
                    f /= 2.0;
                    c /= 4.0;
                }
            }
            Band::Symplectic => {
                // `cc` tracks c f, `rr` tracks r / f.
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
            }
        }
        f
    }
}

/// What the iteration balances: `n` indices, each with a growing and a
/// shrinking group of entries.
trait Groups {
    fn n(&self) -> usize;
    /// `(c, r)`: the 1-norms of the group that grows with `d_i` and of the
    /// one that shrinks with it.
    fn norms(&self, i: usize) -> (f64, f64);
    /// Scales index `i` by `f` (the growing group by `f`, the other by `1/f`).
    fn scale(&mut self, i: usize, f: f64);
}

/// The one Parlett-Reinsch loop: sweeps over the indices, scaling one by
/// the power of two of `band` when that lowers `c + r` by 5 % or more,
/// until a sweep changes nothing.
fn parlett_reinsch(groups: &mut impl Groups, band: Band) -> Vec<f64> {
    let n = groups.n();
    let mut d = vec![1.0f64; n];
    for _ in 0..band.max_sweeps() {
        let mut changed = false;
        for (i, di) in d.iter_mut().enumerate() {
            let (c, r) = groups.norms(i);
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let f = band.factor(c, r);
            if c * f + r / f < 0.95 * (c + r) {
                changed = true;
                *di *= f;
                groups.scale(i, f);
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// A square matrix: column `i` grows, row `i` shrinks (off-diagonal parts).
struct Square(Mat<f64>);

impl Groups for Square {
    fn n(&self) -> usize {
        self.0.nrows()
    }

    fn norms(&self, i: usize) -> (f64, f64) {
        let m = &self.0;
        let (mut c, mut r) = (0.0, 0.0);
        for j in 0..m.nrows() {
            if j != i {
                c += m[(j, i)].abs();
                r += m[(i, j)].abs();
            }
        }
        (c, r)
    }

    fn scale(&mut self, i: usize, f: f64) {
        let m = &mut self.0;
        for j in 0..m.nrows() {
            m[(i, j)] /= f;
            m[(j, i)] *= f;
        }
    }
}

/// The magnitudes of the blocks of a Hamiltonian: column `i` and row `n+i`
/// of `H` grow, row `i` and column `n+i` shrink.
struct Hamiltonian {
    a: Mat<f64>,
    g: Mat<f64>,
    q: Mat<f64>,
}

impl Groups for Hamiltonian {
    fn n(&self) -> usize {
        self.a.nrows()
    }

    fn norms(&self, i: usize) -> (f64, f64) {
        let (a, g, q) = (&self.a, &self.g, &self.q);
        let (mut c, mut r) = (0.0, 0.0);
        for k in 0..a.nrows() {
            if k != i {
                c += 2.0 * a[(k, i)];
                r += 2.0 * a[(i, k)];
            }
            c += q[(k, i)] + q[(i, k)];
            r += g[(i, k)] + g[(k, i)];
        }
        (c, r)
    }

    fn scale(&mut self, i: usize, f: f64) {
        for k in 0..self.a.nrows() {
            self.a[(k, i)] *= f;
            self.a[(i, k)] /= f;
            self.q[(k, i)] *= f;
            self.q[(i, k)] *= f;
            self.g[(k, i)] /= f;
            self.g[(i, k)] /= f;
        }
    }
}

impl Balancing {
    /// Balances the square matrix `a`: returns `(D^-1 A D, D)`.
    pub fn of_matrix(a: MatRef<'_, f64>) -> (Mat<f64>, Self) {
        let mut m = Square(a.to_owned());
        let d = parlett_reinsch(&mut m, Band::Eispack);
        (m.0, Self { d })
    }

    /// Balances the Hamiltonian built from `a`, `g`, `q` (each `n x n`; only
    /// magnitudes matter, signs are ignored): `D1` of the module docs.
    ///
    /// For the Riccati equation `A^T X + X A - X G X + Q = 0` this
    /// corresponds to the data `A' = D1^-1 A D1`, `B' = D1^-1 B`,
    /// `Q' = D1 Q D1`, `S' = D1 S` and solution `X' = D1 X D1`.
    pub fn symplectic(a: MatRef<'_, f64>, g: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Self {
        let n = a.nrows();
        let abs = |m: MatRef<'_, f64>| Mat::from_fn(n, n, |i, j| m[(i, j)].abs());
        let mut h = Hamiltonian {
            a: abs(a),
            g: abs(g),
            q: abs(q),
        };
        Self {
            d: parlett_reinsch(&mut h, Band::Symplectic),
        }
    }

    /// No scaling (`D = I`) of size `n`.
    pub fn identity(n: usize) -> Self {
        Self { d: vec![1.0; n] }
    }

    /// The diagonal of `D`.
    pub fn d(&self) -> &[f64] {
        &self.d
    }

    /// The diagonal of `D`, by value.
    pub fn into_d(self) -> Vec<f64> {
        self.d
    }

    /// `D^-1 A D`.
    pub fn similarity(&self, a: MatRef<'_, f64>) -> Mat<f64> {
        let d = &self.d;
        Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * d[j] / d[i])
    }

    /// `D^-1 B`: the input matrix of the balanced system.
    pub fn input(&self, b: MatRef<'_, f64>) -> Mat<f64> {
        let d = &self.d;
        Mat::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] / d[i])
    }

    /// `C D`: the output matrix of the balanced system.
    pub fn output(&self, c: MatRef<'_, f64>) -> Mat<f64> {
        let d = &self.d;
        Mat::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)] * d[j])
    }

    /// `D Q D`.
    pub fn congruence(&self, q: MatRef<'_, f64>) -> Mat<f64> {
        let d = &self.d;
        Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] * d[i] * d[j])
    }

    /// `D^-1 G D^-1`.
    pub fn inverse_congruence(&self, g: MatRef<'_, f64>) -> Mat<f64> {
        let d = &self.d;
        Mat::from_fn(g.nrows(), g.ncols(), |i, j| g[(i, j)] / (d[i] * d[j]))
    }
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
        let d = Balancing::symplectic(a.as_ref(), g.as_ref(), q.as_ref()).into_d();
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

    #[test]
    fn matrix_balancing_is_the_similarity_it_reports() {
        let w = 1.0e3;
        let a = faer::mat![[0.0, 1.0, 0.0], [-w * w, -0.02 * w, 5.0], [1e4, 0.0, -3.0]];
        let (m, bal) = Balancing::of_matrix(a.as_ref());
        assert_ne!(bal.d(), &[1.0, 1.0, 1.0][..]);
        assert_eq!(m, bal.similarity(a.as_ref()));
        let b = faer::mat![[1.0], [2.0], [3.0]];
        let c = faer::mat![[1.0, 2.0, 3.0]];
        // (C D)(D^-1 B) = C B exactly.
        let cb = bal.output(c.as_ref()) * bal.input(b.as_ref());
        assert_eq!(cb[(0, 0)], 14.0);
    }
}
