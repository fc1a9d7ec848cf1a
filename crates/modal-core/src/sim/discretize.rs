//! Exact discretisation: zero- and first-order hold through the matrix
//! exponential, and the closed form of one modal 2x2 block.
//!
//! The matrix exponential is [`crate::linalg::expm()`] (Pade 13, Higham 2005).

use crate::linalg::{expm, LinalgError};
use faer::{Mat, MatRef};

/// Zero-order-hold discretisation over `dt` (s) of x' = A x + B u:
/// x_(k+1) = Ad x_k + Bd u_k, from exp([[A, B], [0, 0]] dt).
pub fn zoh(a: MatRef<'_, f64>, b: MatRef<'_, f64>, dt: f64) -> Result<(Mat<f64>, Mat<f64>), LinalgError> {
    let (n, m) = (a.nrows(), b.ncols());
    let big = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)] * dt,
        (true, false) => b[(i, j - n)] * dt,
        _ => 0.0,
    });
    let e = expm(big.as_ref())?;
    Ok((
        e.as_ref().get(0..n, 0..n).to_owned(),
        e.as_ref().get(0..n, n..n + m).to_owned(),
    ))
}

/// First-order-hold (triangle hold) discretisation of x' = A x + B u for
/// inputs linear between samples:
/// x_(k+1) = phi x_k + gamma_k u_k + gamma_k1 u_(k+1).
#[derive(Clone, Debug)]
pub struct Foh {
    /// (n, n) exp(A dt).
    pub phi: Mat<f64>,
    /// (n, m) weight of u_k: Gamma - Gamma2.
    pub gamma_k: Mat<f64>,
    /// (n, m) weight of u_(k+1): Gamma2 = int_0^dt e^(A (dt - s)) B s / dt ds.
    pub gamma_k1: Mat<f64>,
}

/// First-order-hold discretisation over `dt` (s), from
/// exp([[A dt, B dt, 0], [0, 0, I], [0, 0, 0]]) = [[phi, Gamma, Gamma2], ..].
pub fn foh(a: MatRef<'_, f64>, b: MatRef<'_, f64>, dt: f64) -> Result<Foh, LinalgError> {
    let (n, m) = (a.nrows(), b.ncols());
    let big = Mat::from_fn(n + 2 * m, n + 2 * m, |i, j| {
        if i < n && j < n {
            a[(i, j)] * dt
        } else if i < n && j < n + m {
            b[(i, j - n)] * dt
        } else if i >= n && i < n + m && j == i + m {
            1.0
        } else {
            0.0
        }
    });
    let e = expm(big.as_ref())?;
    let g1 = e.as_ref().get(0..n, n..n + m).to_owned();
    let g2 = e.as_ref().get(0..n, n + m..n + 2 * m).to_owned();
    Ok(Foh {
        phi: e.as_ref().get(0..n, 0..n).to_owned(),
        gamma_k: &g1 - &g2,
        gamma_k1: g2,
    })
}

pub use crate::plant::ModeTransition;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_closed_form_equals_block_exponential() {
        for &(w, z, dt) in &[
            (145.07, 0.01, 1e-4),
            (3626.0, 0.05, 1e-4),
            (10.0, 0.0, 0.3),
            (10.0, 1.0, 0.1),
            (10.0, 2.5, 0.1),
            (0.0, 0.0, 0.1),
            (500.0, 0.3, 0.01),
        ] {
            let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
                (0, 1) => 1.0,
                (1, 0) => -w * w,
                (1, 1) => -2.0 * z * w,
                _ => 0.0,
            });
            let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
            let f = foh(a.as_ref(), b.as_ref(), dt).unwrap();
            let (ad, bd) = zoh(a.as_ref(), b.as_ref(), dt).unwrap();
            let m = ModeTransition::new(w, z, dt);
            let scale = |i: usize| if i == 0 { 1.0 } else { 1.0 + w };
            for i in 0..2 {
                for j in 0..2 {
                    assert!(
                        (m.phi[2 * i + j] - ad[(i, j)]).abs() < 1e-12 * scale(i) * (1.0 + w * (j == 0) as u8 as f64),
                        "phi {w} {z} {i}{j}"
                    );
                    assert!((f.phi[(i, j)] - ad[(i, j)]).abs() < 1e-12 * (1.0 + w * w));
                }
                let tol = 1e-11 * dt * scale(i);
                assert!((m.gamma[i] - bd[(i, 0)]).abs() < tol, "gamma {w} {z} {i}");
                assert!(
                    (m.gamma2[i] - f.gamma_k1[(i, 0)]).abs() < tol,
                    "gamma2 {w} {z} {i}: {} vs {}",
                    m.gamma2[i],
                    f.gamma_k1[(i, 0)]
                );
                assert!((m.gamma[i] - m.gamma2[i] - f.gamma_k[(i, 0)]).abs() < tol);
            }
        }
    }
}
