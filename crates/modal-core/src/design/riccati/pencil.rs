//! The extended-pencil route for the equations the Hamiltonian routes
//! cannot take: a descriptor matrix `E != I`, an `R` that is not positive
//! definite (the DARE needs only `R + B^T X B > 0`) and the anti-stabilising
//! solution.
//!
//! The `(2n+m)` pencil of Van Dooren (1981) (SciPy's
//! `solve_continuous_are` / `solve_discrete_are`, SLICOT `sg02ad`), with
//! columns `[x; mu; u]`:
//!
//! * continuous: `L = [[A, 0, B], [-Q, -A^T, -S], [S^T, B^T, R]]`,
//!   `M = diag(E, E^T, 0)`;
//! * discrete: `L = [[A, 0, B], [-Q, E^T, -S], [S^T, 0, R]]`,
//!   `M = [[E, 0, 0], [0, A^T, 0], [0, -B^T, 0]]`;
//!
//! balanced by one power-of-two scaling of rows and columns that keeps the
//! symplectic pairing (Parlett-Reinsch on `|L| + |M|`, then
//! `diag(D1, D1^-1, D3)` as SciPy does), compressed to `2n x 2n` by a QR of
//! its last `m` columns (no inverse of `R` or `E` is formed), then QZ and
//! reordering of the `n` stable (or, for the anti-stabilising solution,
//! unstable) eigenvalues to the top. With the basis `[U1; U2]` of that
//! deflating subspace `mu = X E x`, so `X = U2 (E U1)^-1`, computed from an
//! orthonormal basis of `[E U1; U2]`.

use super::data::Checked;
use super::error::RiccatiError;
use super::settings::{CareMethod, RiccatiSolution};
use super::subspace::{compress, select, solution_from_subspace};
use crate::error::ArgumentError;
use crate::linalg::balance::Balancing;
use crate::linalg::qz::{block_eigenvalues, qz};
use crate::linalg::qz_reorder::standardize;
use crate::linalg::{check_matrix, eigenvalues, norm_fro, rcond_1, symmetrize, LinalgError};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat, MatRef};

/// The data of a generalized equation: the checked arguments and `E`
/// (`None`: the identity; checked by [`check_e`]).
pub(super) struct General<'a> {
    pub(super) c: Checked<'a>,
    pub(super) e: Option<MatRef<'a, f64>>,
}

/// Checks `e` (`n x n`, finite, nonsingular: a singular `E` gives the
/// pencil infinite eigenvalues and the equation no solution).
pub(super) fn check_e(e: MatRef<'_, f64>, n: usize) -> Result<(), RiccatiError> {
    check_matrix(e, "e", n, n)?;
    let rcond = rcond_1(e);
    if rcond <= f64::EPSILON {
        return Err(ArgumentError::out_of_range(
            "e",
            format!("a singular matrix (reciprocal condition {rcond:.1e})"),
            "a nonsingular descriptor matrix",
        )
        .into());
    }
    Ok(())
}

/// Refuses a (numerically) singular `m` (named `arg`) that the gain needs.
fn nonsingular(m: MatRef<'_, f64>, arg: &'static str) -> Result<(), RiccatiError> {
    let rcond = rcond_1(m);
    if rcond <= f64::EPSILON {
        return Err(RiccatiError::Singular { arg, rcond });
    }
    Ok(())
}

/// `E` or the identity, owned.
fn e_or_identity(g: &General<'_>, n: usize) -> Mat<f64> {
    g.e.map_or_else(|| Mat::identity(n, n), |e| e.to_owned())
}

/// The extended pencil `(L, M)` (`(2n+m) x (2n+m)`) of the module docs.
fn pencil(g: &General<'_>, discrete: bool) -> (Mat<f64>, Mat<f64>) {
    let (n, m) = (g.c.a.nrows(), g.c.b.ncols());
    let e = e_or_identity(g, n);
    let nn = 2 * n + m;
    let mut l = Mat::<f64>::zeros(nn, nn);
    let mut mm = Mat::<f64>::zeros(nn, nn);
    for i in 0..n {
        for j in 0..n {
            l[(i, j)] = g.c.a[(i, j)];
            l[(n + i, j)] = -g.c.q[(i, j)];
            mm[(i, j)] = e[(i, j)];
            if discrete {
                l[(n + i, n + j)] = e[(j, i)];
                mm[(n + i, n + j)] = g.c.a[(j, i)];
            } else {
                l[(n + i, n + j)] = -g.c.a[(j, i)];
                mm[(n + i, n + j)] = e[(j, i)];
            }
        }
        for j in 0..m {
            l[(i, 2 * n + j)] = g.c.b[(i, j)];
            l[(n + i, 2 * n + j)] = -g.c.s[(i, j)];
            l[(2 * n + j, i)] = g.c.s[(i, j)];
            if discrete {
                mm[(2 * n + j, n + i)] = -g.c.b[(i, j)];
            } else {
                l[(2 * n + j, n + i)] = g.c.b[(i, j)];
            }
        }
    }
    for i in 0..m {
        for j in 0..m {
            l[(2 * n + i, 2 * n + j)] = g.c.r[(i, j)];
        }
    }
    (l, mm)
}

/// The column scaling `c` (powers of two) of the balanced pencil
/// `diag(c)^-1 (L, M) diag(c)`: Parlett-Reinsch on `|L| + |M|` without its
/// diagonal, then `c = [2^-s, 2^s, d3]` with `s` the rounded mean of the
/// log2 scalings of `x_i` and `mu_i`, so that `X' = D1 X D1` stays
/// symmetric (SciPy's symplectic constraint, Benner 2000).
fn pencil_scaling(l: MatRef<'_, f64>, mm: MatRef<'_, f64>, n: usize) -> Vec<f64> {
    let nn = l.nrows();
    let abs = Mat::from_fn(nn, nn, |i, j| {
        if i == j {
            0.0
        } else {
            l[(i, j)].abs() + mm[(i, j)].abs()
        }
    });
    let (_, bal) = Balancing::of_matrix(abs.as_ref());
    let d = bal.d();
    let mut c = d.to_vec();
    for i in 0..n {
        let s = ((d[n + i].log2() - d[i].log2()) / 2.0).round();
        c[i] = 2f64.powf(-s);
        c[n + i] = 2f64.powf(s);
    }
    c
}

/// `X` (`n x n`, symmetric) of the generalized equation and the
/// reciprocal 1-norm condition of `E U1` in the orthonormal basis (SLICOT
/// `sg02ad`'s `RCONDU`).
fn pencil_solution(
    g: &General<'_>,
    discrete: bool,
    stabilizing: bool,
    balance: bool,
) -> Result<(Mat<f64>, f64), RiccatiError> {
    let (n, m) = (g.c.a.nrows(), g.c.b.ncols());
    let (mut l, mut mm) = pencil(g, discrete);
    let nn = 2 * n + m;
    let c = if balance {
        pencil_scaling(l.as_ref(), mm.as_ref(), n)
    } else {
        vec![1.0; nn]
    };
    for j in 0..nn {
        for i in 0..nn {
            l[(i, j)] *= c[j] / c[i];
            mm[(i, j)] *= c[j] / c[i];
        }
    }
    let w = l.as_ref().subcols(2 * n, m).to_owned();
    let (lt, mt) = compress(
        l.as_ref().subcols(0, 2 * n).to_owned(),
        mm.as_ref().subcols(0, 2 * n).to_owned(),
        w,
    );
    let mut gs = qz(lt.as_ref(), mt.as_ref())?;
    let hnorm = norm_fro(lt.as_ref()) + norm_fro(mt.as_ref());
    select(&mut gs, n, hnorm, discrete, stabilizing)?;
    // The basis in the unscaled coordinates, then [E U1; U2].
    let e = e_or_identity(g, n);
    let u1 = Mat::from_fn(n, n, |i, j| gs.z[(i, j)] * c[i]);
    let u2 = Mat::from_fn(n, n, |i, j| gs.z[(n + i, j)] * c[n + i]);
    let eu1 = &e * &u1;
    let stacked = Mat::from_fn(2 * n, n, |i, j| if i < n { eu1[(i, j)] } else { u2[(i - n, j)] });
    let basis = stacked.qr().compute_thin_Q();
    solution_from_subspace(basis.as_ref(), n)
}

/// The generalized continuous (`discrete = false`) or discrete equation by
/// the extended pencil: `X`, the gain, the relative residual and the
/// closed-loop eigenvalues (generalized eigenvalues of `(A - B K, E)`);
/// `rcond` is that of `E U1` (see [`pencil_solution`]). One Newton step
/// follows when the relative residual is above `2 eps`, kept if it lowers
/// it (SciPy and SLICOT take none).
///
/// # Errors
/// [`RiccatiError::Singular`] for a singular `R` (continuous) or
/// `R + B^T X B` (discrete); the eigenvalue and subspace errors of the
/// Schur route; [`RiccatiError::NotStabilizing`] when the stabilising
/// solution leaves a closed-loop eigenvalue unstable.
pub(super) fn solve(
    g: &General<'_>,
    discrete: bool,
    stabilizing: bool,
    balance: bool,
) -> Result<RiccatiSolution, RiccatiError> {
    let n = g.c.a.nrows();
    if !discrete {
        nonsingular(g.c.r, "r")?;
    }
    let (x, rcond) = pencil_solution(g, discrete, stabilizing, balance)?;
    let e = e_or_identity(g, n);
    let first = evaluate(g, &e, x, discrete)?;
    // One Newton step unless the residual is at rounding level already (as
    // `refine`: a step there only moves X within the equation's condition,
    // CAREX 2.4), kept only if it lowers the residual.
    let step = if first.rel > 2.0 * f64::EPSILON {
        newton_step(g, &e, &first, discrete)
    } else {
        None
    };
    let (
        Evaluated {
            x, k, rel: residual, ..
        },
        steps,
    ) = match step {
        Some(next) if next.rel < first.rel => (next, 1),
        _ => (first, 0),
    };
    let ac = g.c.a - g.c.b * &k;
    let eigs = closed_loop_eigenvalues(ac.as_ref(), g.e)?;
    if stabilizing {
        let margin = eigs
            .iter()
            .map(|l| if discrete { l.norm() - 1.0 } else { l.re })
            .fold(f64::NEG_INFINITY, f64::max);
        if margin.is_nan() || margin >= 0.0 {
            return Err(RiccatiError::NotStabilizing { margin });
        }
    }
    Ok(RiccatiSolution {
        x,
        gain: k,
        residual,
        rcond,
        closed_loop_eigs: eigs,
        method: CareMethod::Pencil,
        newton_steps: steps,
    })
}

/// A candidate `X` with its gain `K`, residual matrix and relative residual.
struct Evaluated {
    x: Mat<f64>,
    k: Mat<f64>,
    res: Mat<f64>,
    rel: f64,
}

/// Gain and residual of `x`: continuous `K = R^-1 (B^T X E + S^T)`,
/// `Res = A^T X E + E^T X A - (E^T X B + S) K + Q`; discrete
/// `K = (R + B^T X B)^-1 (B^T X A + S^T)`,
/// `Res = A^T X A - E^T X E - (A^T X B + S) K + Q`; the relative residual
/// divides by the norms of the terms.
fn evaluate(g: &General<'_>, e: &Mat<f64>, x: Mat<f64>, discrete: bool) -> Result<Evaluated, RiccatiError> {
    let xe = &x * e;
    let (lhs, nt) = if discrete {
        (
            symmetrize((g.c.r + g.c.b.transpose() * &x * g.c.b).as_ref()),
            g.c.b.transpose() * &x * g.c.a + g.c.s.transpose(),
        )
    } else {
        (g.c.r.to_owned(), g.c.b.transpose() * &xe + g.c.s.transpose())
    };
    nonsingular(lhs.as_ref(), if discrete { "r + b'xb" } else { "r" })?;
    let k = lhs.partial_piv_lu().solve(&nt);
    let nk = nt.transpose() * &k;
    let (res, denom) = if discrete {
        let atxa = g.c.a.transpose() * &x * g.c.a;
        let etxe = e.transpose() * &xe;
        let res = &atxa - &etxe - &nk + g.c.q;
        let denom = norm_fro(g.c.q) + norm_fro(atxa.as_ref()) + norm_fro(etxe.as_ref()) + norm_fro(nk.as_ref());
        (res, denom)
    } else {
        let atxe = g.c.a.transpose() * &xe;
        let res = &atxe + atxe.transpose() - &nk + g.c.q;
        let denom = norm_fro(g.c.q) + 2.0 * norm_fro(atxe.as_ref()) + norm_fro(nk.as_ref());
        (res, denom)
    };
    let res = symmetrize(res.as_ref());
    let rel = norm_fro(res.as_ref()) / denom.max(f64::MIN_POSITIVE);
    Ok(Evaluated { x, k, res, rel })
}

/// One Newton (Kleinman / Hewer) step of the generalized equation: with
/// `F = (A - B K) E^-1`, `F^T D + D F + E^-T Res E^-1 = 0` (continuous) or
/// `F^T D F - D + E^-T Res E^-1 = 0` (discrete), then `X + D`; `None` if
/// a solve fails.
fn newton_step(g: &General<'_>, e: &Mat<f64>, cur: &Evaluated, discrete: bool) -> Option<Evaluated> {
    let ac = g.c.a - g.c.b * &cur.k;
    let lu = e.transpose().partial_piv_lu();
    // F^T = E^-T Ac^T, E^-T Res E^-1.
    let ft = lu.solve(ac.transpose());
    let rhs = symmetrize(lu.solve(lu.solve(cur.res.as_ref()).transpose()).as_ref());
    let d = if discrete {
        crate::linalg::dlyap(ft.as_ref(), rhs.as_ref())
    } else {
        crate::linalg::lyap(ft.as_ref(), rhs.as_ref())
    }
    .ok()?;
    evaluate(g, e, symmetrize((&cur.x + &d).as_ref()), discrete).ok()
}

/// Eigenvalues of `A - B K` (`e = None`) or generalized eigenvalues of the
/// pair `(A - B K, E)` (QZ; `E` nonsingular, so all are finite).
fn closed_loop_eigenvalues(ac: MatRef<'_, f64>, e: Option<MatRef<'_, f64>>) -> Result<Vec<c64>, RiccatiError> {
    let Some(e) = e else {
        return eigenvalues(ac).ok_or(RiccatiError::Linalg(LinalgError::NoConvergence));
    };
    let mut gs = qz(ac, e)?;
    standardize(&mut gs);
    let mut out = Vec::with_capacity(ac.nrows());
    for ((_, sz), l) in block_eigenvalues(gs.s.as_ref(), gs.t.as_ref()) {
        let (re, im) = l.finite().unwrap_or((f64::INFINITY, 0.0));
        out.push(c64::new(re, im));
        if sz == 2 {
            out.push(c64::new(re, -im));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::design::riccati::{care_general, dare_general, CareMethod, RiccatiError, RiccatiSettings};
    use faer::linalg::solvers::Solve;
    use faer::{mat, Mat, MatRef};

    fn settings(stabilizing: bool) -> RiccatiSettings {
        RiccatiSettings {
            stabilizing,
            ..RiccatiSettings::default()
        }
    }

    /// The generalized DARE residual, computed here:
    /// `A'XA - E'XE - (A'XB + S)(R + B'XB)^-1 (B'XA + S') + Q`, and `K`.
    fn dare_residual([a, b, q, r, s, e]: [MatRef<'_, f64>; 6], x: MatRef<'_, f64>) -> (f64, Mat<f64>) {
        let nt = b.transpose() * x * a + s.transpose();
        let k = (r + b.transpose() * x * b).partial_piv_lu().solve(&nt);
        let res = a.transpose() * x * a - e.transpose() * x * e - nt.transpose() * &k + q;
        (res.norm_l2() / x.norm_l2(), k)
    }

    fn spectral_radius(m: MatRef<'_, f64>) -> f64 {
        m.eigenvalues().unwrap().iter().map(|l| l.norm()).fold(0.0, f64::max)
    }

    #[test]
    fn scalar_closed_forms_with_e_and_the_anti_stabilising_solution() {
        // a = b = q = r = 1, e = 2: 4x - 4x^2 + 1 = 0 -> x = (1 +- sqrt 2) / 2.
        let one = mat![[1.0]];
        let e = mat![[2.0]];
        for (stab, exact) in [(true, (1.0 + 2f64.sqrt()) / 2.0), (false, (1.0 - 2f64.sqrt()) / 2.0)] {
            let sol = care_general(
                one.as_ref(),
                one.as_ref(),
                one.as_ref(),
                one.as_ref(),
                None,
                Some(e.as_ref()),
                &settings(stab),
            )
            .unwrap();
            let err = (sol.x[(0, 0)] - exact).abs();
            let kerr = (sol.gain[(0, 0)] - 2.0 * exact).abs();
            let lerr = (sol.closed_loop_eigs[0].re - (1.0 - 2.0 * exact) / 2.0).abs();
            println!("stabilizing {stab}: x error {err:.1e}, gain error {kerr:.1e}, eigenvalue error {lerr:.1e}");
            // Measured (stabilising): 8.9e-16, 1.8e-15, 8.9e-16 (no Newton step: residual < 2 eps).
            assert!(err < 1e-14, "{stab}: {}", sol.x[(0, 0)]);
            assert_eq!(sol.method, CareMethod::Pencil);
            // K = R^-1 B X E, closed loop (a - k) / e.
            assert!(kerr < 2e-14, "{kerr:e}");
            assert!(lerr < 1e-14, "{lerr:e}");
        }
        // Without E, the anti-stabilising CARE solution: x = 1 - sqrt 2.
        let sol = care_general(
            one.as_ref(),
            one.as_ref(),
            one.as_ref(),
            one.as_ref(),
            None,
            None,
            &settings(false),
        )
        .unwrap();
        assert!((sol.x[(0, 0)] - (1.0 - 2f64.sqrt())).abs() < 1e-14);
        assert!(sol.closed_loop_eigs[0].re > 0.0);
        // DARE a = 2, b = q = 1, r = 0 (singular): 4x - x - 4x + 1 = 0 -> x = 1,
        // K = a / b, closed loop 0.
        let sol = dare_general(
            mat![[2.0]].as_ref(),
            one.as_ref(),
            one.as_ref(),
            mat![[0.0]].as_ref(),
            None,
            None,
            &RiccatiSettings::default(),
        )
        .unwrap();
        assert!((sol.x[(0, 0)] - 1.0).abs() < 1e-14, "{}", sol.x[(0, 0)]);
        assert!(sol.closed_loop_eigs[0].norm() < 1e-14);
    }

    #[test]
    fn darex_cases_with_a_singular_r() {
        // SciPy's test_solve_discrete_are cases 6 and 7 (DAREX 3 and 4):
        // R = [[0]] and R = [[9, 3], [3, 1]] (rank 1).
        let cases = [
            (
                mat![[2.0, -1.0], [1.0, 0.0]],
                mat![[1.0], [0.0]],
                mat![[0.0, 0.0], [0.0, 1.0]],
                mat![[0.0]],
            ),
            (
                mat![[0.0, 1.0], [0.0, -1.0]],
                mat![[1.0, 0.0], [2.0, 1.0]],
                mat![[-4.0, -4.0], [-4.0, 7.0]] * faer::Scale(1.0 / 11.0),
                mat![[9.0, 3.0], [3.0, 1.0]],
            ),
        ];
        for (i, (a, b, q, r)) in cases.iter().enumerate() {
            let (n, m) = (a.nrows(), b.ncols());
            let sol = dare_general(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                None,
                &settings(true),
            )
            .unwrap_or_else(|e| panic!("case {i}: {e}"));
            let (s, e) = (Mat::<f64>::zeros(n, m), Mat::<f64>::identity(n, n));
            let (res, k) = dare_residual(
                [a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref(), e.as_ref()],
                sol.x.as_ref(),
            );
            println!("DAREX case {i}: residual {res:.1e}");
            // Measured: 6.3e-16 and 1.2e-15.
            assert!(res < 1e-14, "case {i}: residual {res:e}");
            assert!((&k - &sol.gain).norm_l2() < 1e-13 * k.norm_l2().max(1.0));
            assert!(spectral_radius((a - b * &k).as_ref()) < 1.0, "case {i}");
        }
    }

    #[test]
    fn a_singular_e_is_refused_naming_it_and_care_keeps_r_positive_definite() {
        let one = mat![[1.0]];
        let e = care_general(
            one.as_ref(),
            one.as_ref(),
            one.as_ref(),
            one.as_ref(),
            None,
            Some(mat![[0.0]].as_ref()),
            &settings(true),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("`e`") && e.to_string().contains("singular"),
            "{e}"
        );
        let e = care_general(
            one.as_ref(),
            one.as_ref(),
            one.as_ref(),
            mat![[-1.0]].as_ref(),
            None,
            Some(mat![[2.0]].as_ref()),
            &settings(true),
        )
        .unwrap_err();
        assert!(matches!(e, RiccatiError::NotPositiveDefinite { arg: "r" }), "{e}");
        // The DARE takes a semidefinite R (above), not an indefinite one.
        let e = dare_general(
            mat![[2.0]].as_ref(),
            one.as_ref(),
            one.as_ref(),
            mat![[-1.0]].as_ref(),
            None,
            None,
            &settings(true),
        )
        .unwrap_err();
        assert!(matches!(e, RiccatiError::NotPositiveDefinite { arg: "r" }), "{e}");
    }
}
