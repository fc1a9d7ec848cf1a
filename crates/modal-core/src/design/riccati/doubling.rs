//! Structured doubling algorithm (SDA) for the continuous-time algebraic
//! Riccati equation, the initial solution of [`CareMethod::Doubling`].
//!
//! Written from Chu, Fan and Lin, "A structure-preserving doubling
//! algorithm for continuous-time algebraic Riccati equations" (Linear
//! Algebra Appl. 396, 2005) and Huang, Li and Lin, "Structure-Preserving
//! Doubling Algorithms for Nonlinear Matrix Equations" (SIAM, 2018).
//!
//! # Algorithm
//!
//! In the scaled (balanced) coordinates of the other paths the equation is
//! `A^T X + X A - X G X + Q = 0` with the Hamiltonian
//! `[[A, -G], [-Q, -A^T]]` ([`hamiltonian`]: cross term removed). With a
//! shift `gamma > 0` the Cayley transform `(H - gamma)^-1 (H + gamma)` maps
//! the stable eigenvalues `l` to `(l + gamma) / (l - gamma)` inside the
//! unit disc; written as a symplectic pencil in standard form
//! `([[E, 0], [-H0, I]], [[I, G0], [0, E^T]])` it has, with
//! `A_g = A - gamma I` and `W = A_g^T + Q A_g^-1 G`,
//!
//! ```text
//! E0 = I + 2 gamma W^-T,  G0 = 2 gamma A_g^-1 G W^-1,  H0 = 2 gamma W^-1 Q A_g^-1
//! ```
//!
//! (derived by block elimination of `(H - gamma, H + gamma)`; `W^-T` by the
//! Sherman-Morrison-Woodbury identity). The doubling recursion
//!
//! ```text
//! M_k = I + G_k H_k
//! E_k+1 = E_k M_k^-1 E_k
//! G_k+1 = G_k + E_k M_k^-1 G_k E_k^T
//! H_k+1 = H_k + E_k^T H_k M_k^-1 E_k
//! ```
//!
//! squares the transformed pencil: `H_k -> X` quadratically with
//! `||X - H_k|| = O(r^(2^(k+1)))`, `r = max |(l + gamma) / (l - gamma)|`
//! over the closed-loop eigenvalues `l`. Each step is one LU of an
//! `n x n` matrix, two solves with `n` right-hand sides and five `n x n`
//! products (two of them symmetric, lower triangle only): blocked, SIMD dense kernels of faer (about `15 n^3` flops), no
//! QR iteration.
//!
//! # Shift
//!
//! For a lightly damped pair `l = -zeta w +- i w` the factor per doubling
//! is `r^2 ~ 1 - 4 gamma zeta w / (gamma^2 + w^2)`, best at `gamma = w`;
//! over a band of frequencies `[w_lo, w_hi]` the worst end is best balanced
//! by the geometric mean `gamma = sqrt(w_lo w_hi)`. `shift` takes
//! `w_hi = ||A||_1` (bound of the spectral radius) and
//! `w_lo = 1 / ||A^-1||_1` (bound of the smallest eigenvalue modulus), both
//! of the balanced `A`; if `A` is singular, `w_lo = sqrt(||G|| ||Q||)`, the
//! magnitude to which the feedback moves an eigenvalue at zero. The lower
//! end dominates the iteration count for lightly damped modal systems.
//!
//! # Stopping and breakdown
//!
//! The iteration stops when the relative change `||H_k+1 - H_k||_1 /
//! ||H_k+1||_1` falls below [`DOUBLING_TOL`]; by the quadratic convergence
//! the last iterate is then accurate to about the square of that change.
//! A singular `A - gamma I`, `W` or `I + G_k H_k` (pivot growth below
//! [`DOUBLING_MIN_PIVOT`]), a non-finite iterate, or no convergence within
//! [`DOUBLING_MAX_ITER`] steps (eigenvalues near the imaginary axis) is
//! [`RiccatiError::DoublingBreakdown`]. A converged `H_k` is not checked
//! here: the caller refines it by Newton-Kleinman and verifies that the
//! closed loop is stable, so a missing stabilising solution is still a
//! typed error.
//!
//! # Measurements and the Auto rule
//!
//! Criterion medians on the benchmark systems of `benches/benches/riccati.rs`
//! (one run, 2-core VM; `docs/benchmarks-riccati.md`, section "Doubling"):
//!
//! | system | n | doubling steps | Doubling | Schur | EigenNewton |
//! |---|---|---|---|---|---|
//! | modal | 10 | 8 | 0.134 ms | 0.231 ms | 0.301 ms |
//! | modal | 20 | 12 | 0.53-0.69 ms | 0.784 ms | 1.145 ms |
//! | modal | 100 | 18 | 19.3 ms | - | 22.9 ms |
//! | modal | 400 | 21 | 784 ms | - | 666 ms |
//! | random | 10 | 5 | 0.103 ms | 0.187 ms | 0.268 ms |
//! | random | 20 | 5 | 0.314 ms | 0.768 ms | 1.060 ms |
//! | random | 100 | 6 | 13.9 ms | - | 37.7 ms |
//! | random | 400 | 6 | 468 ms | - | 847 ms |
//!
//! Doubling is the fastest path except on the lightly damped modal system
//! at n = 400, whose spectrum spreads over 4.6 decades (1 to 4e4 rad/s);
//! the modal crossover lies between n = 200 (107 vs 135 ms) and n = 300
//! (497 vs 446 ms). Hence `CareMethod::Auto` uses Doubling for
//! `n < DOUBLING_MAX_N = 256`, and above only when the spread estimate
//! `||A||_1 ||A^-1||_1` of `shift` is at most [`DOUBLING_MAX_SPREAD`]
//! (random n = 400: 13; modal n = 400: 3.9e5), else EigenNewton.
//!
//! [`CareMethod::Doubling`]: super::CareMethod::Doubling
//! [`hamiltonian`]: super#methods

use super::data::{hamiltonian, scale, unscale, Data};
use super::error::RiccatiError;
use crate::linalg::{is_finite, norm_1};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// Stopping tolerance on the relative change of `H_k` (1-norm).
pub(crate) const DOUBLING_TOL: f64 = 1e-9;

/// Maximum number of doubling steps (`2^40` steps of the underlying
/// fixed-point iteration).
pub(crate) const DOUBLING_MAX_ITER: usize = 40;

/// Factor on the geometric mean `sqrt(w_lo w_hi)` of the spectrum bounds
/// (module docs): measured on the benchmark systems, `2` takes at most as
/// many doubling steps as `1` on all of them (modal n = 100: 18 vs 19
/// steps; random: the same), larger factors help the modal systems by one
/// or two steps more but slow the random ones.
pub(crate) const SHIFT_FACTOR: f64 = 2.0;

/// Largest estimated spectral spread `w_hi / w_lo` (`shift`) for which
/// [`CareMethod::Auto`] uses the doubling path at `n >=`
/// [`DOUBLING_MAX_N`]: the number of doubling steps grows with the spread
/// (lightly damped modes over decades), while the cost of the
/// eigenvector path does not. Calibrated on the n = 400 benchmark systems:
/// random (spread 13, 6 steps, doubling 0.55x the time of EigenNewton) and
/// modal (spread 3.9e5, 21 steps, 1.18x).
///
/// [`CareMethod::Auto`]: super::CareMethod::Auto
/// [`DOUBLING_MAX_N`]: super::DOUBLING_MAX_N
pub(crate) const DOUBLING_MAX_SPREAD: f64 = 1e3;

/// Smallest accepted ratio `min |u_ii| / max |u_ii|` of the LU pivots of
/// `I + G_k H_k` (numerically singular below; the pivots of a regular
/// `I + G_k H_k` legitimately spread over many orders, CAREX 2.4).
pub(crate) const DOUBLING_MIN_PIVOT: f64 = f64::EPSILON;

/// Smallest accepted pivot ratio of `A - gamma I` and `W` (the Cayley
/// transform); below it the next shift candidate is tried (`gamma` on an
/// eigenvalue of `A`). Not larger: `W` of CAREX 2.2 (`cond(R) = 4e8`) has
/// a pivot ratio near `1e-9` and the doubling still converges.
pub(crate) const CAYLEY_MIN_PIVOT: f64 = f64::EPSILON;

/// Initial `X` (unscaled) of the CARE by the structured doubling algorithm
/// and the number of doubling steps taken. `max_spread` bounds the
/// estimated spectral spread `w_hi / w_lo` (`shift`) for which the
/// iteration is started (`f64::INFINITY`: always).
///
/// # Errors
/// [`RiccatiError::DoublingBreakdown`] (see the module documentation;
/// iteration 0 also when the spread exceeds `max_spread`).
pub(super) fn care_doubling_initial(
    d: &Data<'_>,
    balance: bool,
    max_spread: f64,
) -> Result<(Mat<f64>, usize), RiccatiError> {
    let n = d.n;
    let sc = scale(d, balance);
    let hm = hamiltonian(d, &sc);
    let a = hm.submatrix(0, 0, n, n);
    let g = -hm.submatrix(0, n, n, n);
    let q = -hm.submatrix(n, 0, n, n);
    let mut sda = Doubling::new(n);
    let (gamma, spread) = shift(a, g.as_ref(), q.as_ref(), &mut sda);
    if spread > max_spread {
        return Err(RiccatiError::DoublingBreakdown { iteration: 0 });
    }
    // A shift near an eigenvalue of A (or of the Hamiltonian) makes the
    // Cayley transform inaccurate: move it by a factor of 4 either way.
    let mut init = Err(RiccatiError::DoublingBreakdown { iteration: 0 });
    for gm in [gamma, 4.0 * gamma, 0.25 * gamma] {
        init = sda.initialise(a, g.as_ref(), q.as_ref(), gm);
        if init.is_ok() {
            break;
        }
    }
    init?;
    let steps = sda.iterate()?;
    Ok((unscale(sda.h.as_ref(), &sc), steps))
}

/// Shift `gamma = SHIFT_FACTOR sqrt(w_lo w_hi)` of the Cayley transform
/// and the spread `w_hi / w_lo` (see the module documentation); `ws`
/// provides the LU workspace.
fn shift(a: MatRef<'_, f64>, g: MatRef<'_, f64>, q: MatRef<'_, f64>, ws: &mut Doubling) -> (f64, f64) {
    let hi = norm_1(a).max(f64::MIN_POSITIVE);
    ws.lu.m.copy_from(a);
    let inv_norm = if ws.lu.factor(DOUBLING_MIN_PIVOT) {
        ws.t.fill(0.0);
        ws.t.diagonal_mut().fill(1.0);
        ws.lu.solve(ws.t.as_mut(), false);
        norm_1(ws.t.as_ref())
    } else {
        f64::INFINITY
    };
    let lo = if inv_norm.is_finite() && inv_norm > 0.0 {
        1.0 / inv_norm
    } else {
        (norm_1(g) * norm_1(q)).sqrt()
    };
    let lo = if lo.is_finite() && lo > 0.0 { lo.min(hi) } else { hi };
    (SHIFT_FACTOR * (lo * hi).sqrt(), hi / lo)
}

/// LU factors of an `n x n` matrix in place, with their permutation and
/// scratch space (allocated once).
struct Lu {
    m: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl Lu {
    fn new(n: usize) -> Self {
        let req = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
            solve::solve_in_place_scratch::<usize, f64>(n, n, Par::Seq),
            solve::solve_transpose_in_place_scratch::<usize, f64>(n, n, Par::Seq),
        ]);
        Self {
            m: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
        }
    }

    /// LU of `m` in place; `false` if the pivot ratio
    /// `min |u_ii| / max |u_ii|` is below `min_ratio` or not finite.
    fn factor(&mut self, min_ratio: f64) -> bool {
        factor::lu_in_place(
            self.m.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..self.m.nrows() {
            let p = self.m[(i, i)].abs();
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let ratio = lo / hi;
        ratio.is_finite() && ratio >= min_ratio
    }

    /// `rhs <- M^-1 rhs` (`transpose`: `M^-T rhs`) with the factors in `m`.
    fn solve(&mut self, rhs: MatMut<'_, f64>, transpose: bool) {
        // `perm` and `perm_inv` are the inverse permutations written by
        // `lu_in_place` (checked again here, O(n)).
        let p = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, self.m.nrows());
        let (m, stack) = (self.m.as_ref(), MemStack::new(&mut self.mem));
        if transpose {
            solve::solve_transpose_in_place(m, m, p, rhs, Par::Seq, stack);
        } else {
            solve::solve_in_place(m, m, p, rhs, Par::Seq, stack);
        }
    }
}

/// `dst (+)= lhs rhs`, sequential.
fn product(dst: MatMut<'_, f64>, beta: Accum, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>) {
    matmul(dst, beta, lhs, rhs, 1.0, Par::Seq);
}

/// Iterates and workspaces of the doubling recursion (`n x n` each).
struct Doubling {
    e: Mat<f64>,
    g: Mat<f64>,
    h: Mat<f64>,
    /// `M = I + G H` (and the Cayley matrices) and its LU factors.
    lu: Lu,
    /// `M^-1 E`.
    y1: Mat<f64>,
    /// `M^-1 G`.
    y2: Mat<f64>,
    t: Mat<f64>,
    dh: Mat<f64>,
}

impl Doubling {
    fn new(n: usize) -> Self {
        Self {
            e: Mat::zeros(n, n),
            g: Mat::zeros(n, n),
            h: Mat::zeros(n, n),
            lu: Lu::new(n),
            y1: Mat::zeros(n, n),
            y2: Mat::zeros(n, n),
            t: Mat::zeros(n, n),
            dh: Mat::zeros(n, n),
        }
    }

    /// Factors `A_g = a - gamma I`.
    fn factor_shifted(&mut self, a: MatRef<'_, f64>, gamma: f64) -> bool {
        self.lu.m.copy_from(a);
        for i in 0..a.nrows() {
            self.lu.m[(i, i)] -= gamma;
        }
        self.lu.factor(CAYLEY_MIN_PIVOT)
    }

    /// `E0, G0, H0` of the Cayley-transformed pencil (module docs).
    fn initialise(
        &mut self,
        a: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        gamma: f64,
    ) -> Result<(), RiccatiError> {
        let n = a.nrows();
        let breakdown = Err(RiccatiError::DoublingBreakdown { iteration: 0 });
        // y1 = A_g^-1 G and t = A_g^-T Q (so Q A_g^-1 = t^T).
        if !self.factor_shifted(a, gamma) {
            return breakdown;
        }
        self.y1.copy_from(g);
        self.lu.solve(self.y1.as_mut(), false);
        self.t.copy_from(q);
        self.lu.solve(self.t.as_mut(), true);
        // W = A_g^T + Q A_g^-1 G.
        self.lu.m.copy_from(a.transpose());
        for i in 0..n {
            self.lu.m[(i, i)] -= gamma;
        }
        product(self.lu.m.as_mut(), Accum::Add, q, self.y1.as_ref());
        if !self.lu.factor(CAYLEY_MIN_PIVOT) {
            return breakdown;
        }
        // H0 = 2 gamma W^-1 (Q A_g^-1).
        self.h.copy_from(self.t.transpose());
        self.lu.solve(self.h.as_mut(), false);
        // E0 = I + 2 gamma W^-T: e <- W^-T.
        self.e.fill(0.0);
        self.e.diagonal_mut().fill(1.0);
        self.lu.solve(self.e.as_mut(), true);
        // G0 = 2 gamma (A_g^-1 G) W^-1 = 2 gamma y1 e^T.
        let two_gamma = 2.0 * gamma;
        matmul(
            self.g.as_mut(),
            Accum::Replace,
            self.y1.as_ref(),
            self.e.transpose(),
            two_gamma,
            Par::Seq,
        );
        for j in 0..n {
            for i in 0..n {
                self.h[(i, j)] *= two_gamma;
                self.e[(i, j)] *= two_gamma;
            }
            self.e[(j, j)] += 1.0;
        }
        symmetrize_in_place(self.g.as_mut());
        symmetrize_in_place(self.h.as_mut());
        if !(is_finite(self.e.as_ref()) && is_finite(self.g.as_ref()) && is_finite(self.h.as_ref())) {
            return breakdown;
        }
        Ok(())
    }

    /// Doubling steps until the relative change of `H` is below
    /// [`DOUBLING_TOL`]; returns the number of steps.
    fn iterate(&mut self) -> Result<usize, RiccatiError> {
        for k in 1..=DOUBLING_MAX_ITER {
            let breakdown = Err(RiccatiError::DoublingBreakdown { iteration: k });
            // M = I + G H.
            self.lu.m.fill(0.0);
            self.lu.m.diagonal_mut().fill(1.0);
            product(self.lu.m.as_mut(), Accum::Add, self.g.as_ref(), self.h.as_ref());
            if !self.lu.factor(DOUBLING_MIN_PIVOT) {
                return breakdown;
            }
            self.y1.copy_from(&self.e);
            self.lu.solve(self.y1.as_mut(), false);
            self.y2.copy_from(&self.g);
            self.lu.solve(self.y2.as_mut(), false);
            // H += E^T (H M^-1 E); the increments are symmetric: lower
            // triangles only, mirrored.
            product(self.t.as_mut(), Accum::Replace, self.h.as_ref(), self.y1.as_ref());
            lower_product(self.dh.as_mut(), Accum::Replace, self.e.transpose(), self.t.as_ref());
            mirror_lower(self.dh.as_mut());
            self.h += &self.dh;
            // G += (E M^-1 G) E^T.
            product(self.t.as_mut(), Accum::Replace, self.e.as_ref(), self.y2.as_ref());
            lower_product(self.g.as_mut(), Accum::Add, self.t.as_ref(), self.e.transpose());
            mirror_lower(self.g.as_mut());
            // E = E M^-1 E.
            product(self.t.as_mut(), Accum::Replace, self.e.as_ref(), self.y1.as_ref());
            core::mem::swap(&mut self.e, &mut self.t);
            let change = norm_1(self.dh.as_ref()) / norm_1(self.h.as_ref());
            if !change.is_finite() || !is_finite(self.g.as_ref()) {
                return breakdown;
            }
            if change <= DOUBLING_TOL {
                return Ok(k);
            }
        }
        Err(RiccatiError::DoublingBreakdown {
            iteration: DOUBLING_MAX_ITER,
        })
    }
}

/// Lower triangle (with the diagonal) of `dst (+)= lhs rhs`.
fn lower_product(dst: MatMut<'_, f64>, beta: Accum, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>) {
    triangular::matmul(
        dst,
        BlockStructure::TriangularLower,
        beta,
        lhs,
        BlockStructure::Rectangular,
        rhs,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
}

/// Copies the strict lower triangle of a square `x` to its upper triangle.
fn mirror_lower(mut x: MatMut<'_, f64>) {
    let n = x.nrows();
    for j in 0..n {
        for i in j + 1..n {
            x[(j, i)] = x[(i, j)];
        }
    }
}

/// `x <- (x + x^T) / 2` for a square `x`.
fn symmetrize_in_place(mut x: MatMut<'_, f64>) {
    let n = x.nrows();
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (x[(i, j)] + x[(j, i)]);
            x[(i, j)] = v;
            x[(j, i)] = v;
        }
    }
}
