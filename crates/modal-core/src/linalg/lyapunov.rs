//! Continuous and discrete Lyapunov equations.
//!
//! * [`lyap`]: `A X + X A^T + Q = 0` (python-control `lyap` semantics);
//! * [`dlyap`]: `A X A^T - X + Q = 0` (python-control `dlyap` semantics).
//!
//! Both use the Bartels-Stewart algorithm: real Schur form
//! `A = U T U^T` ([`real_schur`]), then block back substitution on the
//! quasi-triangular `T` (1x1/2x2 blocks, Kronecker systems of size <= 4
//! solved with complete pivoting), `O(n^3)` flops.
//!
//! `EigenLyapunov` is a cheaper eigenvector-based solver
//! (`A = V diag(l) V^-1`); its error grows with `cond(V)^2`, so it is used
//! only for defect-correction steps (Newton refinement of Riccati
//! solutions), where the equation's right-hand side is a small residual.

use super::eig::balance;
use super::qz::{block_eigenvalue, blocks, real_schur, RealSchur};
use super::schur::schur_in_place;
use super::small::{solve_complete_pivoting, Small4};
use super::{check_matrix, is_symmetric, symmetrize, LinalgError};
use faer::linalg::solvers::DenseSolveCore;
use faer::{c64, Mat, MatRef};

/// Solves `A X + X A^T + Q = 0` for `X` (`A`, `Q`, `X` all `n x n`).
///
/// If `Q` is symmetric the returned `X` is exactly symmetric.
///
/// # Errors
/// Shape/finiteness errors naming `a` or `q`;
/// [`LinalgError::SingularLyapunov`] if `A` has eigenvalues `l_i + l_j ~ 0`
/// (numerically relative to `||A||`); [`LinalgError::NoConvergence`] if the
/// Schur form fails.
pub fn lyap(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "a", n, n)?;
    check_matrix(q, "q", n, n)?;
    let schur = real_schur(a)?;
    lyap_schur(&schur, q)
}

/// Solves `A X A^T - X + Q = 0` for `X` (`A`, `Q`, `X` all `n x n`).
///
/// # Errors
/// As [`lyap`], with singularity meaning `l_i l_j ~ 1`.
pub fn dlyap(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "a", n, n)?;
    check_matrix(q, "q", n, n)?;
    let schur = real_schur(a)?;
    dlyap_schur(&schur, q)
}

/// [`lyap`] given the real Schur form `A = U T U^T`.
///
/// # Errors
/// Shape/finiteness of `q`, [`LinalgError::SingularLyapunov`].
pub(crate) fn lyap_schur(schur: &RealSchur, q: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let n = schur.t.nrows();
    check_matrix(q, "q", n, n)?;
    check_separation(schur.t.as_ref(), schur.t.as_ref(), false)?;
    let c = -(schur.u.transpose() * q * &schur.u);
    let y = solve_continuous_quasi_triangular(schur.t.as_ref(), schur.t.as_ref(), c.as_ref());
    let x = &schur.u * y * schur.u.transpose();
    Ok(if is_symmetric(q) { symmetrize(x.as_ref()) } else { x })
}

/// [`dlyap`] given the real Schur form `A = U T U^T`.
///
/// # Errors
/// Shape/finiteness of `q`, [`LinalgError::SingularLyapunov`].
pub(crate) fn dlyap_schur(schur: &RealSchur, q: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let n = schur.t.nrows();
    check_matrix(q, "q", n, n)?;
    check_separation(schur.t.as_ref(), schur.t.as_ref(), true)?;
    let c = -(schur.u.transpose() * q * &schur.u);
    let y = solve_discrete_quasi_triangular(schur.t.as_ref(), schur.t.as_ref(), c.as_ref());
    let x = &schur.u * y * schur.u.transpose();
    Ok(if is_symmetric(q) { symmetrize(x.as_ref()) } else { x })
}

/// Eigenvalues of a quasi-triangular matrix, conjugate pairs expanded.
fn quasi_triangular_eigenvalues(t: MatRef<'_, f64>) -> Vec<(f64, f64)> {
    let id = Mat::<f64>::identity(t.nrows(), t.nrows());
    let mut out = Vec::with_capacity(t.nrows());
    for (k, sz) in blocks(t) {
        let e = block_eigenvalue(t, id.as_ref(), k, sz);
        if sz == 2 && e.im != 0.0 {
            out.push((e.re, e.im));
            out.push((e.re, -e.im));
        } else if sz == 2 {
            // 2x2 block with real eigenvalues (not standardised): use trace.
            let tr = t[(k, k)] + t[(k + 1, k + 1)];
            out.push((e.re, 0.0));
            out.push((tr - e.re, 0.0));
        } else {
            out.push((e.re / e.beta, 0.0));
        }
    }
    out
}

fn to_c64(ev: Vec<(f64, f64)>) -> Vec<c64> {
    ev.into_iter().map(|(re, im)| c64::new(re, im)).collect()
}

/// Rejects (numerically) singular Lyapunov/Stein operators, and their
/// Sylvester forms: eigenvalues `l_i` of `t1` and `m_j` of `t2` (both
/// quasi-triangular) with `l_i + m_j ~ 0` (continuous) or `l_i m_j ~ 1`
/// (discrete), relative to the norms.
pub(crate) fn check_separation(t1: MatRef<'_, f64>, t2: MatRef<'_, f64>, discrete: bool) -> Result<(), LinalgError> {
    let n = t1.nrows().max(t2.nrows());
    let (ev1, ev2) = (quasi_triangular_eigenvalues(t1), quasi_triangular_eigenvalues(t2));
    let tn = t1.norm_l2().max(t2.norm_l2()).max(f64::MIN_POSITIVE);
    let mut sep = f64::INFINITY;
    for &(ar, ai) in &ev1 {
        for &(br, bi) in &ev2 {
            let d = if discrete {
                // |1 - l_i m_j|
                let (pr, pi) = (ar * br - ai * bi, ar * bi + ai * br);
                (1.0 - pr).hypot(pi) / (1.0 + tn * tn)
            } else {
                (ar + br).hypot(ai + bi) / tn
            };
            sep = sep.min(d);
        }
    }
    if sep <= 10.0 * (n as f64) * f64::EPSILON {
        Err(LinalgError::SingularLyapunov { separation: sep })
    } else {
        Ok(())
    }
}

/// Solves the small Sylvester-type system for one block `Y` (`kb x lb`):
/// continuous `Tk Y + Y Tl^T = R`, discrete `Tk Y Tl^T - Y = R`, with `Tk`
/// the diagonal block of `t1` at `k0` and `Tl` that of `t2` at `l0`.
fn small_block_solve(
    (t1, t2): (MatRef<'_, f64>, MatRef<'_, f64>),
    (k0, kb): (usize, usize),
    (l0, lb): (usize, usize),
    rhs: &[[f64; 2]; 2],
    discrete: bool,
) -> [[f64; 2]; 2] {
    let nn = kb * lb;
    let mut m: Small4 = [[0.0; 4]; 4];
    let mut b = [0.0; 4];
    // Unknown Y[r][c] has index r + c kb.
    for r in 0..kb {
        for c in 0..lb {
            let row = r + c * kb;
            b[row] = rhs[r][c];
            if discrete {
                for mm in 0..kb {
                    for rr in 0..lb {
                        m[row][mm + rr * kb] += t1[(k0 + r, k0 + mm)] * t2[(l0 + c, l0 + rr)];
                    }
                }
                m[row][row] -= 1.0;
            } else {
                for mm in 0..kb {
                    m[row][mm + c * kb] += t1[(k0 + r, k0 + mm)];
                }
                for mm in 0..lb {
                    m[row][r + mm * kb] += t2[(l0 + c, l0 + mm)];
                }
            }
        }
    }
    solve_complete_pivoting(&mut m, &mut b, nn);
    let mut y = [[0.0; 2]; 2];
    for r in 0..kb {
        for c in 0..lb {
            y[r][c] = b[r + c * kb];
        }
    }
    y
}

/// Solves `T1 Y + Y T2^T = C` for upper quasi-triangular `T1` (`n x n`)
/// and `T2` (`m x m`); `C` and `Y` are `n x m` (the Lyapunov form has
/// `T1 = T2`).
pub(crate) fn solve_continuous_quasi_triangular(
    t1: MatRef<'_, f64>,
    t2: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Mat<f64> {
    let (n, m) = (t1.nrows(), t2.nrows());
    let (blk1, blk2) = (blocks(t1), blocks(t2));
    let mut y = Mat::<f64>::zeros(n, m);
    for &(l0, lb) in blk2.iter().rev() {
        let le = l0 + lb;
        // W = C[:, l] - Y[:, le..] T2[l, le..]^T
        let mut w = c.subcols(l0, lb).to_owned();
        if le < m {
            w -= y.as_ref().subcols(le, m - le) * t2.submatrix(l0, le, lb, m - le).transpose();
        }
        for &(k0, kb) in blk1.iter().rev() {
            let ke = k0 + kb;
            let mut rhs = [[0.0; 2]; 2];
            for r in 0..kb {
                for cc in 0..lb {
                    let mut acc = w[(k0 + r, cc)];
                    for i in ke..n {
                        acc -= t1[(k0 + r, i)] * y[(i, l0 + cc)];
                    }
                    rhs[r][cc] = acc;
                }
            }
            let yk = small_block_solve((t1, t2), (k0, kb), (l0, lb), &rhs, false);
            for r in 0..kb {
                for cc in 0..lb {
                    y[(k0 + r, l0 + cc)] = yk[r][cc];
                }
            }
        }
    }
    y
}

/// Solves `T1 Y T2^T - Y = C` for upper quasi-triangular `T1` (`n x n`)
/// and `T2` (`m x m`); `C` and `Y` are `n x m` (the Stein form has
/// `T1 = T2`).
pub(crate) fn solve_discrete_quasi_triangular(
    t1: MatRef<'_, f64>,
    t2: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Mat<f64> {
    let (n, m) = (t1.nrows(), t2.nrows());
    let (blk1, blk2) = (blocks(t1), blocks(t2));
    let mut y = Mat::<f64>::zeros(n, m);
    for &(l0, lb) in blk2.iter().rev() {
        let le = l0 + lb;
        // W = C[:, l] - T1 P, P = Y[:, le..] T2[l, le..]^T
        let mut w = c.subcols(l0, lb).to_owned();
        if le < m {
            let p = y.as_ref().subcols(le, m - le) * t2.submatrix(l0, le, lb, m - le).transpose();
            w -= t1 * p;
        }
        for &(k0, kb) in blk1.iter().rev() {
            let ke = k0 + kb;
            // V = sum_{i > k} T_ki Y_il  (kb x lb), rhs = W_k - V T_ll^T
            let mut v = [[0.0; 2]; 2];
            for r in 0..kb {
                for cc in 0..lb {
                    let mut acc = 0.0;
                    for i in ke..n {
                        acc += t1[(k0 + r, i)] * y[(i, l0 + cc)];
                    }
                    v[r][cc] = acc;
                }
            }
            let mut rhs = [[0.0; 2]; 2];
            for r in 0..kb {
                for cc in 0..lb {
                    let mut acc = w[(k0 + r, cc)];
                    for mm in 0..lb {
                        acc -= v[r][mm] * t2[(l0 + cc, l0 + mm)];
                    }
                    rhs[r][cc] = acc;
                }
            }
            let yk = small_block_solve((t1, t2), (k0, kb), (l0, lb), &rhs, true);
            for r in 0..kb {
                for cc in 0..lb {
                    y[(k0 + r, l0 + cc)] = yk[r][cc];
                }
            }
        }
    }
    y
}

/// Eigendecomposition-based Lyapunov solver `A = V diag(l) W`, `W = V^-1`
/// (complex). Accurate to about `cond(V)^2 eps`; meant for defect
/// correction where only a small correction is computed.
pub(crate) struct EigenLyapunov {
    v: Mat<c64>,
    w: Mat<c64>,
    lam: Vec<c64>,
}

impl EigenLyapunov {
    /// Diagonalises the `n x n` matrix `a`.
    pub(crate) fn new(a: MatRef<'_, f64>) -> Result<Self, LinalgError> {
        let evd = a.eigen().map_err(|_| LinalgError::NoConvergence)?;
        let v = evd.U().to_owned();
        let lam: Vec<c64> = (0..a.nrows()).map(|i| evd.S()[i]).collect();
        let w = v.partial_piv_lu().inverse();
        if !w.as_ref().norm_l2().is_finite() {
            return Err(LinalgError::NoConvergence);
        }
        Ok(Self { v, w, lam })
    }

    /// Solves `A X + X A^T + Q = 0` (`discrete == false`) or
    /// `A X A^T - X + Q = 0` (`discrete == true`); returns the real part.
    pub(crate) fn solve(&self, q: MatRef<'_, f64>, discrete: bool) -> Mat<f64> {
        let n = q.nrows();
        let qc = Mat::<c64>::from_fn(n, n, |i, j| c64::new(q[(i, j)], 0.0));
        let mut h = &self.w * qc * self.w.transpose();
        for j in 0..n {
            for i in 0..n {
                let d = if discrete {
                    c64::new(1.0, 0.0) - self.lam[i] * self.lam[j]
                } else {
                    -(self.lam[i] + self.lam[j])
                };
                h[(i, j)] /= d;
            }
        }
        let x = &self.v * h * self.v.transpose();
        Mat::from_fn(n, n, |i, j| x[(i, j)].re)
    }
}

/// Decomposition of an `n x n` matrix `A` for repeated Lyapunov or Stein
/// solves, computed on the exactly balanced `B = D^-1 A D` ([`balance`],
/// powers of two): the real Schur form of `B` ([`lyap_schur`] semantics,
/// Bartels-Stewart) or its eigendecomposition ([`EigenLyapunov`], cheaper at
/// large `n`). Balancing first keeps the eigenvalues and the solutions of
/// badly scaled matrices (closed loops of stiff modal systems) accurate; the
/// eigenvalues come with the decomposition, so a caller that needs both
/// factors `A` once.
pub(crate) struct BalancedLyapunov {
    d: Vec<f64>,
    kind: LyapunovKind,
}

enum LyapunovKind {
    Schur(RealSchur),
    Eigen(EigenLyapunov),
}

impl BalancedLyapunov {
    /// Balances and factors `a` (`n x n`): real Schur form, or
    /// eigendecomposition when `eigen` is `true`.
    pub(crate) fn new(a: MatRef<'_, f64>, eigen: bool) -> Result<Self, LinalgError> {
        let (b, d) = balance(a);
        let kind = if eigen {
            LyapunovKind::Eigen(EigenLyapunov::new(b.as_ref())?)
        } else {
            LyapunovKind::Schur(real_schur(b.as_ref())?)
        };
        Ok(Self { d, kind })
    }

    /// Eigenvalues of `A` (conjugate pairs adjacent).
    pub(crate) fn eigenvalues(&self) -> Vec<c64> {
        match &self.kind {
            LyapunovKind::Schur(s) => to_c64(quasi_triangular_eigenvalues(s.t.as_ref())),
            LyapunovKind::Eigen(e) => e.lam.clone(),
        }
    }

    /// Relative distance `||D^-1 (A' - A) D||_F / ||D^-1 A' D||_F` of `a_new`
    /// (`A'`) from the factored `a_old` (`A`), in the balanced coordinates
    /// of the factorisation, where the eigensolver's backward error is
    /// measured (`n x n` both).
    pub(crate) fn balanced_distance(&self, a_old: MatRef<'_, f64>, a_new: MatRef<'_, f64>) -> f64 {
        let d = &self.d;
        let (mut num, mut den) = (0.0, 0.0);
        for j in 0..d.len() {
            for i in 0..d.len() {
                let f = d[j] / d[i];
                let (e, a) = ((a_new[(i, j)] - a_old[(i, j)]) * f, a_new[(i, j)] * f);
                num += e * e;
                den += a * a;
            }
        }
        (num / den).sqrt()
    }

    /// The eigenvalues [`Self::eigenvalues`] of `new(a, eigen)` would give,
    /// without the Schur or eigenvectors (about a third of the work).
    ///
    /// # Errors
    /// [`LinalgError::NoConvergence`] (also for non-finite `a`).
    pub(crate) fn eigenvalues_of(a: MatRef<'_, f64>, eigen: bool) -> Result<Vec<c64>, LinalgError> {
        let (mut b, _) = balance(a);
        if eigen {
            return b.eigenvalues().map_err(|_| LinalgError::NoConvergence);
        }
        let mut none = Mat::<f64>::zeros(0, b.ncols());
        schur_in_place(b.as_mut(), none.as_mut())?;
        Ok(to_c64(quasi_triangular_eigenvalues(b.as_ref())))
    }

    /// Solves `A X + X A^T + Q = 0` (`discrete == false`) or
    /// `A X A^T - X + Q = 0` (`discrete == true`) for `X` (`n x n`): with
    /// `A = D B D^-1`, `Y = D^-1 X D^-1` solves the same equation for `B`
    /// and `D^-1 Q D^-1`.
    ///
    /// # Errors
    /// Shape/finiteness of `q`; [`LinalgError::SingularLyapunov`] (Schur
    /// kind only; the eigen kind is meant for well-separated spectra).
    pub(crate) fn solve(&self, q: MatRef<'_, f64>, discrete: bool) -> Result<Mat<f64>, LinalgError> {
        let n = self.d.len();
        check_matrix(q, "q", n, n)?;
        let d = &self.d;
        let qb = Mat::from_fn(n, n, |i, j| q[(i, j)] / (d[i] * d[j]));
        let y = match &self.kind {
            LyapunovKind::Schur(s) if discrete => dlyap_schur(s, qb.as_ref())?,
            LyapunovKind::Schur(s) => lyap_schur(s, qb.as_ref())?,
            LyapunovKind::Eigen(e) => e.solve(qb.as_ref(), discrete),
        };
        Ok(Mat::from_fn(n, n, |i, j| y[(i, j)] * d[i] * d[j]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stable_matrix(n: usize) -> Mat<f64> {
        Mat::from_fn(n, n, |i, j| {
            ((i * 17 + j * 5) as f64 * 0.3).sin() * 0.5 + if i == j { -2.0 - i as f64 * 0.1 } else { 0.0 }
        })
    }

    #[test]
    fn lyap_residual_and_closed_form() {
        // Scalar closed form: a x + x a + q = 0 -> x = -q / (2a).
        let x = lyap(faer::mat![[-3.0]].as_ref(), faer::mat![[6.0]].as_ref()).unwrap();
        assert!((x[(0, 0)] - 1.0).abs() < 1e-15);
        // Oscillator: A = [[0, 1], [-w^2, -2 z w]], Q = diag(0, 1) has
        // X = [[1/(4 z w^3), 0], [0, 1/(4 z w)]].
        let (w, z) = (3.0, 0.05);
        let a = faer::mat![[0.0, 1.0], [-w * w, -2.0 * z * w]];
        let q = faer::mat![[0.0, 0.0], [0.0, 1.0]];
        let x = lyap(a.as_ref(), q.as_ref()).unwrap();
        let exact = faer::mat![[1.0 / (4.0 * z * w * w * w), 0.0], [0.0, 1.0 / (4.0 * z * w)]];
        assert!((&x - &exact).norm_l2() < 1e-13 * exact.norm_l2());
        // Random stable 30 x 30 with non-symmetric Q: residual.
        let n = 30;
        let a = stable_matrix(n);
        let q = Mat::from_fn(n, n, |i, j| ((i + 3 * j) as f64).cos());
        let x = lyap(a.as_ref(), q.as_ref()).unwrap();
        let r = &a * &x + &x * a.transpose() + &q;
        assert!(
            r.norm_l2() < 1e-13 * (q.norm_l2() + 2.0 * a.norm_l2() * x.norm_l2()),
            "{}",
            r.norm_l2()
        );
    }

    #[test]
    fn dlyap_residual_and_closed_form() {
        // Scalar: a^2 x - x + q = 0 -> x = q / (1 - a^2).
        let x = dlyap(faer::mat![[0.5]].as_ref(), faer::mat![[3.0]].as_ref()).unwrap();
        assert!((x[(0, 0)] - 4.0).abs() < 1e-14);
        let n = 25;
        let a = stable_matrix(n) * faer::Scale(0.2);
        let q = Mat::from_fn(n, n, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let x = dlyap(a.as_ref(), q.as_ref()).unwrap();
        let r = &a * &x * a.transpose() - &x + &q;
        assert!(r.norm_l2() < 1e-13 * (q.norm_l2() + x.norm_l2()), "{}", r.norm_l2());
        // X is the sum of A^k Q A^kT: compare with 200 terms of the series.
        let mut s = q.clone();
        let mut term = q.clone();
        for _ in 0..200 {
            term = &a * &term * a.transpose();
            s += &term;
        }
        assert!((&s - &x).norm_l2() < 1e-12 * x.norm_l2());
    }

    #[test]
    fn singular_operators_are_rejected() {
        // Eigenvalues +1 and -1: l_1 + l_2 = 0.
        let a = faer::mat![[1.0, 0.0], [0.0, -1.0]];
        let q = Mat::<f64>::identity(2, 2);
        assert!(matches!(
            lyap(a.as_ref(), q.as_ref()),
            Err(LinalgError::SingularLyapunov { .. })
        ));
        // Eigenvalue on the unit circle.
        let a = faer::mat![[0.0, 1.0], [-1.0, 0.0]];
        assert!(matches!(
            dlyap(a.as_ref(), q.as_ref()),
            Err(LinalgError::SingularLyapunov { .. })
        ));
        assert!(matches!(
            lyap(a.as_ref(), Mat::<f64>::zeros(3, 3).as_ref()),
            Err(LinalgError::Argument(crate::error::ArgumentError::Shape { arg, .. })) if arg == "q"
        ));
    }

    #[test]
    fn eigen_solver_matches_schur_solver() {
        let n = 20;
        let a = stable_matrix(n);
        let q = Mat::from_fn(n, n, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let x1 = lyap(a.as_ref(), q.as_ref()).unwrap();
        let x2 = EigenLyapunov::new(a.as_ref()).unwrap().solve(q.as_ref(), false);
        assert!((&x1 - &x2).norm_l2() < 1e-11 * x1.norm_l2());
        let a = a * faer::Scale(0.2);
        let x1 = dlyap(a.as_ref(), q.as_ref()).unwrap();
        let x2 = EigenLyapunov::new(a.as_ref()).unwrap().solve(q.as_ref(), true);
        assert!((&x1 - &x2).norm_l2() < 1e-11 * x1.norm_l2());
    }
}
