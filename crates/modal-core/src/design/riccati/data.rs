//! The validated problem data, its scaling (symplectic balancing and a
//! scalar scaling), the balanced Hamiltonian and the norms of the data.

use super::error::RiccatiError;
use crate::linalg::balance::Balancing;
use crate::linalg::{check_matrix, is_finite, is_symmetric, norm_fro, symmetrize, LinalgError};
use faer::linalg::solvers::{Llt, Solve};
use faer::{Mat, MatRef, Side};

/// Validated problem data.
pub(super) struct Data<'a> {
    pub(super) a: MatRef<'a, f64>,
    pub(super) b: MatRef<'a, f64>,
    pub(super) q: MatRef<'a, f64>,
    pub(super) r: MatRef<'a, f64>,
    pub(super) s: Mat<f64>,
    pub(super) r_llt: Llt<f64>,
    /// `G = B R^-1 B^T`.
    pub(super) g: Mat<f64>,
    pub(super) n: usize,
    pub(super) m: usize,
}

/// The arguments after the checks of shapes, finiteness and symmetry
/// (`S` zero if absent).
pub(super) struct Checked<'a> {
    pub(super) a: MatRef<'a, f64>,
    pub(super) b: MatRef<'a, f64>,
    pub(super) q: MatRef<'a, f64>,
    pub(super) r: MatRef<'a, f64>,
    pub(super) s: Mat<f64>,
}

/// Checks shapes (`a` `n x n`, `b` `n x m`, `q` `n x n`, `r` `m x m`, `s`
/// `n x m`), finiteness and the symmetry of `q` and `r`.
pub(super) fn check<'a>(
    a: MatRef<'a, f64>,
    b: MatRef<'a, f64>,
    q: MatRef<'a, f64>,
    r: MatRef<'a, f64>,
    s: Option<MatRef<'a, f64>>,
) -> Result<Checked<'a>, RiccatiError> {
    let n = a.nrows().max(1);
    check_matrix(a, "a", n, n)?;
    let m = b.ncols().max(1);
    check_matrix(b, "b", n, m)?;
    check_matrix(q, "q", n, n)?;
    check_matrix(r, "r", m, m)?;
    let s = match s {
        Some(s) => {
            check_matrix(s, "s", n, m)?;
            s.to_owned()
        }
        None => Mat::zeros(n, m),
    };
    if !is_symmetric(q) {
        return Err(LinalgError::from(crate::error::ArgumentError::not_symmetric("q")).into());
    }
    if !is_symmetric(r) {
        return Err(LinalgError::from(crate::error::ArgumentError::not_symmetric("r")).into());
    }
    Ok(Checked { a, b, q, r, s })
}

impl<'a> Data<'a> {
    /// The data of checked arguments; [`RiccatiError::NotPositiveDefinite`]
    /// if `R` is not positive definite.
    pub(super) fn new(c: &Checked<'a>) -> Result<Self, RiccatiError> {
        let (a, b, q, r, s) = (c.a, c.b, c.q, c.r, c.s.clone());
        let rs = symmetrize(r);
        let r_llt = rs
            .llt(Side::Lower)
            .map_err(|_| RiccatiError::NotPositiveDefinite { arg: "r" })?;
        let rinv_bt = r_llt.solve(b.transpose());
        let g = symmetrize((b * rinv_bt).as_ref());
        if !is_finite(g.as_ref()) {
            return Err(RiccatiError::NotPositiveDefinite { arg: "r" });
        }
        Ok(Data {
            a,
            b,
            q,
            r,
            s,
            r_llt,
            g,
            n: a.nrows().max(1),
            m: b.ncols().max(1),
        })
    }
}

/// Scaled data: `D^-1 A D`, `D^-1 B`, `D Q D / rho`, `R / rho`,
/// `D S / rho` and `rho D^-1 G D^-1`; the solution of the scaled equation
/// is `X' = D X D / rho`.
///
/// `D` is the symplectic balancing ([`Balancing::symplectic`]) and `rho` (a
/// power of two near `sqrt(||Q'|| / ||G'||)`) balances the norms of the
/// quadratic and constant terms (the scalar scaling of SLICOT `sb02md`),
/// which the similarity `D` cannot do (CAREX 2.6).
pub(super) struct Scaled {
    pub(super) a: Mat<f64>,
    pub(super) b: Mat<f64>,
    pub(super) q: Mat<f64>,
    pub(super) r: Mat<f64>,
    pub(super) s: Mat<f64>,
    pub(super) g: Mat<f64>,
    pub(super) d: Vec<f64>,
    pub(super) rho: f64,
}

pub(super) fn scale(d: &Data<'_>, balance: bool) -> Scaled {
    let (n, m) = (d.n, d.m);
    let bal = if balance {
        Balancing::symplectic(d.a, d.g.as_ref(), d.q)
    } else {
        Balancing::identity(n)
    };
    let g = bal.inverse_congruence(d.g.as_ref());
    let q = bal.congruence(d.q);
    let (gn, qn) = (norm_fro(g.as_ref()), norm_fro(q.as_ref()));
    let rho = if balance && gn > 0.0 && qn > 0.0 {
        2f64.powi((qn / gn).sqrt().log2().round() as i32)
    } else {
        1.0
    };
    Scaled {
        a: bal.similarity(d.a),
        b: bal.input(d.b),
        q: Mat::from_fn(n, n, |i, j| q[(i, j)] / rho),
        r: Mat::from_fn(m, m, |i, j| d.r[(i, j)] / rho),
        s: Mat::from_fn(n, m, |i, j| d.s[(i, j)] * bal.d()[i] / rho),
        g: Mat::from_fn(n, n, |i, j| g[(i, j)] * rho),
        d: bal.into_d(),
        rho,
    }
}

/// `X = rho D^-1 X' D^-1`.
pub(super) fn unscale(xs: MatRef<'_, f64>, sc: &Scaled) -> Mat<f64> {
    let d = &sc.d;
    Mat::from_fn(xs.nrows(), xs.ncols(), |i, j| sc.rho * xs[(i, j)] / (d[i] * d[j]))
}

/// The balanced Hamiltonian `[[A~, -G], [-Q~, -A~^T]]` (`2n x 2n`) of the
/// scaled data, with the cross term removed: `A~ = A - B R^-1 S^T`,
/// `Q~ = Q - S R^-1 S^T` (in scaled coordinates `R_s^-1 = rho R^-1`).
pub(super) fn hamiltonian(d: &Data<'_>, sc: &Scaled) -> Mat<f64> {
    let n = d.n;
    let rst = d.r_llt.solve(sc.s.transpose()) * faer::Scale(sc.rho);
    let at = &sc.a - &sc.b * &rst;
    let qt = symmetrize((&sc.q - &sc.s * &rst).as_ref());
    let mut h = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            h[(i, j)] = at[(i, j)];
            h[(n + j, n + i)] = -at[(i, j)];
            h[(i, n + j)] = -sc.g[(i, j)];
            h[(n + i, j)] = -qt[(i, j)];
        }
    }
    h
}

/// Largest ratio `cond(R) ~ (max l_ii / min l_ii)^2` from the Cholesky
/// factor of `R` (a lower bound of the 2-norm condition number).
pub(super) fn r_condition(d: &Data<'_>) -> f64 {
    let l = d.r_llt.L();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..d.m {
        lo = lo.min(l[(i, i)].abs());
        hi = hi.max(l[(i, i)].abs());
    }
    (hi / lo).powi(2)
}

/// `||A||_F + ||G||_F + ||Q||_F` of the unscaled data: the scale of the
/// closed-loop stability-boundary test.
pub(super) fn care_boundary_norm(d: &Data<'_>) -> f64 {
    norm_fro(d.a) + norm_fro(d.g.as_ref()) + norm_fro(d.q)
}
