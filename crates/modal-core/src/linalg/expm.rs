//! Matrix exponential by scaling and squaring with Pade approximants
//! (Higham, "The scaling and squaring method for the matrix exponential
//! revisited", SIAM J. Matrix Anal. Appl. 26, 2005, Algorithm 2.3).

use super::{check_matrix, norm_1, LinalgError};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Scale};

/// `theta_m` of Higham (2005), Table 2.3, for `m = 3, 5, 7, 9, 13`.
const THETA: [(usize, f64); 5] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068e0),
    (13, 5.371_920_351_148_152e0),
];

/// Coefficients of the diagonal Pade approximant `r_m` (numerator).
fn pade_coefficients(m: usize) -> &'static [f64] {
    match m {
        3 => &[120.0, 60.0, 12.0, 1.0],
        5 => &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
        7 => &[17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0],
        9 => &[
            17643225600.0,
            8821612800.0,
            2075673600.0,
            302702400.0,
            30270240.0,
            2162160.0,
            110880.0,
            3960.0,
            90.0,
            1.0,
        ],
        _ => &[
            64764752532480000.0,
            32382376266240000.0,
            7771770303897600.0,
            1187353796428800.0,
            129060195264000.0,
            10559470521600.0,
            670442572800.0,
            33522128640.0,
            1323241920.0,
            40840800.0,
            960960.0,
            16380.0,
            182.0,
            1.0,
        ],
    }
}

/// Computes `exp(A)` for an `n x n` matrix `a`.
///
/// Uses the lowest Pade degree `m in {3, 5, 7, 9}` with
/// `||A||_1 <= theta_m`, otherwise degree 13 after scaling `A / 2^s` and
/// `s` squarings. Backward error `<= u` in exact arithmetic (Higham 2005).
///
/// # Errors
/// Shape/finiteness errors naming `a`.
pub fn expm(a: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "a", n, n)?;
    let id = Mat::<f64>::identity(n, n);
    if n == 0 {
        return Ok(id);
    }
    let norm = norm_1(a);
    for &(m, theta) in &THETA[..4] {
        if norm <= theta {
            let b = pade_coefficients(m);
            let a2 = a * a;
            // U = A (b_m A^{m-1} + ... + b_1 I), V = b_{m-1} A^{m-1} + ... + b_0 I
            let mut u_inner = &id * Scale(b[1]);
            let mut v = &id * Scale(b[0]);
            let mut pow = id.clone(); // A^{2k}
            for k in 1..=m / 2 {
                pow = &pow * &a2;
                u_inner += &pow * Scale(b[2 * k + 1]);
                v += &pow * Scale(b[2 * k]);
            }
            let u = a * u_inner;
            return Ok(solve_pade(u, v));
        }
    }
    let theta13 = THETA[4].1;
    let s = if norm > theta13 {
        (norm / theta13).log2().ceil() as i32
    } else {
        0
    };
    let a = a * Scale(0.5f64.powi(s));
    let b = pade_coefficients(13);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_hi = &a6 * Scale(b[13]) + &a4 * Scale(b[11]) + &a2 * Scale(b[9]);
    let u_inner = &a6 * u_hi + &a6 * Scale(b[7]) + &a4 * Scale(b[5]) + &a2 * Scale(b[3]) + &id * Scale(b[1]);
    let u = &a * u_inner;
    let v_hi = &a6 * Scale(b[12]) + &a4 * Scale(b[10]) + &a2 * Scale(b[8]);
    let v = &a6 * v_hi + &a6 * Scale(b[6]) + &a4 * Scale(b[4]) + &a2 * Scale(b[2]) + &id * Scale(b[0]);
    let mut r = solve_pade(u, v);
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}

/// `(V - U)^-1 (V + U)`.
fn solve_pade(u: Mat<f64>, v: Mat<f64>) -> Mat<f64> {
    let p = &v + &u;
    let q = &v - &u;
    q.partial_piv_lu().solve(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat<f64>, b: &Mat<f64>, tol: f64) {
        let e = (a - b).norm_l2() / b.norm_l2();
        assert!(e < tol, "relative error {e:e}");
    }

    #[test]
    fn diagonal_nilpotent_and_rotation() {
        // Diagonal, spanning all Pade degrees and scaling.
        for &l in &[1e-3f64, 0.1, 0.5, 1.5, 3.0, 20.0, -40.0] {
            let a = faer::mat![[l, 0.0], [0.0, -0.5 * l]];
            let e = faer::mat![[l.exp(), 0.0], [0.0, (-0.5 * l).exp()]];
            close(&expm(a.as_ref()).unwrap(), &e, 1e-13);
        }
        // Nilpotent: exp([[0, t], [0, 0]]) = [[1, t], [0, 1]].
        let a = faer::mat![[0.0, 7.0], [0.0, 0.0]];
        close(&expm(a.as_ref()).unwrap(), &faer::mat![[1.0, 7.0], [0.0, 1.0]], 1e-15);
        // Rotation generator.
        let t = 10.0f64;
        let a = faer::mat![[0.0, -t], [t, 0.0]];
        let e = faer::mat![[t.cos(), -t.sin()], [t.sin(), t.cos()]];
        close(&expm(a.as_ref()).unwrap(), &e, 1e-13);
    }

    #[test]
    fn inverse_and_semigroup_identities() {
        let n = 8;
        let a = Mat::from_fn(n, n, |i, j| ((i * 3 + j * 7) as f64 * 0.45).sin());
        let e = expm(a.as_ref()).unwrap();
        let em = expm((&a * Scale(-1.0)).as_ref()).unwrap();
        close(&(&e * &em), &Mat::identity(n, n), 1e-13);
        let eh = expm((&a * Scale(0.5)).as_ref()).unwrap();
        close(&(&eh * &eh), &e, 1e-13);
        // det(exp(A)) = exp(tr A).
        let tr: f64 = (0..n).map(|i| a[(i, i)]).sum();
        let det = e.determinant();
        assert!((det - tr.exp()).abs() < 1e-12 * tr.exp());
    }
}
