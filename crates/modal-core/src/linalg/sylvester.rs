//! Sylvester equations and descriptor Lyapunov equations (python-control's
//! `lyap(A, Q, C)`, `dlyap(A, Q, C)`, `lyap(A, Q, None, E)`,
//! `dlyap(A, Q, None, E)`):
//!
//! * [`sylvester`]: `A X + X B + C = 0`;
//! * [`dsylvester`]: `A X B^T - X + C = 0`;
//! * [`lyap_descriptor`]: `A X E^T + E X A^T + Q = 0`;
//! * [`dlyap_descriptor`]: `A X A^T - E X E^T + Q = 0`.
//!
//! The Sylvester forms by Bartels-Stewart on the real Schur forms of `A`
//! and `B` (the kernels of [`lyap`](super::lyap) with two triangular
//! factors). The descriptor forms by the reduction to `E^-1 A` and
//! `E^-1 Q E^-T` (`E` nonsingular, as the equations need for a unique
//! solution): `(E^-1 A) X + X (E^-1 A)^T + E^-1 Q E^-T = 0`, then
//! [`lyap`](super::lyap) / [`dlyap`](super::dlyap), and one step of
//! iterative refinement on the original equation. The reduction is
//! accurate while `E` is well conditioned (its error grows like
//! `cond(E) eps`); `E` with a reciprocal condition number below
//! `sqrt(eps)` (`1.5e-8`) is refused rather than solved inaccurately.

use super::lyapunov::{
    check_separation, dlyap_schur, lyap_schur, solve_continuous_quasi_triangular, solve_discrete_quasi_triangular,
};
use super::qz::real_schur;
use super::{check_matrix, rcond_1, symmetrize, LinalgError};
use crate::error::ArgumentError;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// Solves `A X + X B + C = 0` (`A` `n x n`, `B` `m x m`, `C` and `X`
/// `n x m`).
///
/// # Errors
/// Shape/finiteness errors naming `a`, `b` or `c`;
/// [`LinalgError::SingularLyapunov`] if `A` and `-B` share an eigenvalue
/// (numerically); [`LinalgError::NoConvergence`] if a Schur form fails.
pub fn sylvester(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let (n, m) = (a.nrows(), b.nrows());
    check_matrix(a, "a", n, n)?;
    check_matrix(b, "b", m, m)?;
    check_matrix(c, "c", n, m)?;
    // A = U T1 U^T, B^T = V T2 V^T: T1 Y + Y T2^T = -U^T C V, X = U Y V^T.
    let (sa, sb) = (real_schur(a)?, real_schur(b.transpose())?);
    check_separation(sa.t.as_ref(), sb.t.as_ref(), false)?;
    let rhs = -(sa.u.transpose() * c * &sb.u);
    let y = solve_continuous_quasi_triangular(sa.t.as_ref(), sb.t.as_ref(), rhs.as_ref());
    Ok(&sa.u * y * sb.u.transpose())
}

/// Solves `A X B^T - X + C = 0` (`A` `n x n`, `B` `m x m`, `C` and `X`
/// `n x m`).
///
/// # Errors
/// As [`sylvester`], with singularity meaning `l_i(A) l_j(B) ~ 1`.
pub fn dsylvester(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let (n, m) = (a.nrows(), b.nrows());
    check_matrix(a, "a", n, n)?;
    check_matrix(b, "b", m, m)?;
    check_matrix(c, "c", n, m)?;
    // A = U T1 U^T, B = V T2 V^T: T1 Y T2^T - Y = -U^T C V, X = U Y V^T.
    let (sa, sb) = (real_schur(a)?, real_schur(b)?);
    check_separation(sa.t.as_ref(), sb.t.as_ref(), true)?;
    let rhs = -(sa.u.transpose() * c * &sb.u);
    let y = solve_discrete_quasi_triangular(sa.t.as_ref(), sb.t.as_ref(), rhs.as_ref());
    Ok(&sa.u * y * sb.u.transpose())
}

/// Solves `A X E^T + E X A^T + Q = 0` (all `n x n`, `E` nonsingular).
/// If `Q` is symmetric, `X` is exactly symmetric.
///
/// # Errors
/// Shape/finiteness errors naming `a`, `q` or `e`; an `e` with a
/// reciprocal condition number below `sqrt(eps)` is out of range; the
/// errors of [`lyap`](super::lyap) for the reduced equation.
pub fn lyap_descriptor(a: MatRef<'_, f64>, q: MatRef<'_, f64>, e: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    descriptor(a, q, e, false)
}

/// Solves `A X A^T - E X E^T + Q = 0` (all `n x n`, `E` nonsingular).
///
/// # Errors
/// As [`lyap_descriptor`], the reduced equation by [`dlyap`](super::dlyap).
pub fn dlyap_descriptor(a: MatRef<'_, f64>, q: MatRef<'_, f64>, e: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    descriptor(a, q, e, true)
}

/// The reduced equation in `F = E^-1 A` with right-hand side
/// `E^-1 Q E^-T`, then one step of iterative refinement on the original
/// equation (its residual `Res`, reduced the same way, gives the
/// correction): the reduction's rounding then no longer limits the
/// residual (measured on the discrete form, ten random cases with
/// `cond(E) <= 7`: worst relative residual `2.3e-13` without the step,
/// `1.1e-14` with it; SciPy on the reduced equation `2.5e-14`).
fn descriptor(
    a: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    e: MatRef<'_, f64>,
    discrete: bool,
) -> Result<Mat<f64>, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "a", n, n)?;
    check_matrix(q, "q", n, n)?;
    check_matrix(e, "e", n, n)?;
    let rcond = rcond_1(e);
    if rcond < f64::EPSILON.sqrt() {
        return Err(ArgumentError::out_of_range(
            "e",
            format!("a matrix of reciprocal condition number {rcond:.1e}"),
            "a nonsingular descriptor matrix (reciprocal condition number >= 1.5e-8)",
        )
        .into());
    }
    let lu = e.partial_piv_lu();
    let schur = real_schur(lu.solve(a).as_ref())?;
    let symmetric = super::is_symmetric(q);
    // E^-1 M E^-T, symmetrised when Q is symmetric.
    let reduce = |m: MatRef<'_, f64>| {
        let g = lu.solve(lu.solve(m).transpose()).transpose().to_owned();
        if symmetric {
            symmetrize(g.as_ref())
        } else {
            g
        }
    };
    let solve = |rhs: Mat<f64>| {
        if discrete {
            dlyap_schur(&schur, rhs.as_ref())
        } else {
            lyap_schur(&schur, rhs.as_ref())
        }
    };
    let x = solve(reduce(q))?;
    let res = if discrete {
        a * &x * a.transpose() - e * &x * e.transpose() + q
    } else {
        a * &x * e.transpose() + e * &x * a.transpose() + q
    };
    let x = &x + solve(reduce(res.as_ref()))?;
    Ok(if symmetric { symmetrize(x.as_ref()) } else { x })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::random::SplitMix64;

    fn random(rows: usize, cols: usize, seed: u64) -> Mat<f64> {
        let mut rng = SplitMix64::new(seed);
        Mat::from_fn(rows, cols, |_, _| rng.uniform() - 0.5)
    }

    #[test]
    fn sylvester_forms_solve_their_equations() {
        let (a, b, c) = (random(5, 5, 1), random(3, 3, 2), random(5, 3, 3));
        let a = a - Mat::<f64>::identity(5, 5) * faer::Scale(2.0);
        let x = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
        let res = (&a * &x + &x * &b + &c).norm_l2() / c.norm_l2();
        let xd = dsylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
        let resd = (&a * &xd * b.transpose() - &xd + &c).norm_l2() / c.norm_l2();
        println!("sylvester residual {res:.1e}, discrete {resd:.1e}");
        // Measured: 1.2e-15 and 5.6e-15.
        assert!(res < 2e-14 && resd < 6e-14, "{res:e} {resd:e}");
        // A and -B sharing an eigenvalue: refused.
        let e = sylvester(mat1(1.0).as_ref(), mat1(-1.0).as_ref(), mat1(1.0).as_ref()).unwrap_err();
        assert!(matches!(e, LinalgError::SingularLyapunov { .. }), "{e}");
    }

    fn mat1(v: f64) -> Mat<f64> {
        Mat::from_fn(1, 1, |_, _| v)
    }

    #[test]
    fn descriptor_lyapunov_forms_solve_their_equations() {
        let n = 6;
        let a = random(n, n, 4) - Mat::<f64>::identity(n, n) * faer::Scale(3.0);
        let e = random(n, n, 5) + Mat::<f64>::identity(n, n) * faer::Scale(2.0);
        let g = random(n, 2, 6);
        let q = &g * g.transpose();
        let x = lyap_descriptor(a.as_ref(), q.as_ref(), e.as_ref()).unwrap();
        let res = (&a * &x * e.transpose() + &e * &x * a.transpose() + &q).norm_l2() / q.norm_l2();
        let ad = &a * faer::Scale(0.1);
        let xd = dlyap_descriptor(ad.as_ref(), q.as_ref(), e.as_ref()).unwrap();
        let resd = (&ad * &xd * ad.transpose() - &e * &xd * e.transpose() + &q).norm_l2() / q.norm_l2();
        println!("descriptor lyap residual {res:.1e}, discrete {resd:.1e}");
        // Measured: 1.4e-16 and 2.1e-16 (9.8e-16 and 1.5e-15 without the refinement step).
        assert!(res < 2e-15 && resd < 2e-15, "{res:e} {resd:e}");
        assert!((&x - x.transpose()).norm_max() == 0.0);
        let singular = Mat::<f64>::zeros(n, n);
        let err = lyap_descriptor(a.as_ref(), q.as_ref(), singular.as_ref()).unwrap_err();
        assert!(err.to_string().contains("`e`"), "{err}");
    }
}
