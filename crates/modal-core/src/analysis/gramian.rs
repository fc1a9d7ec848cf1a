//! Controllability and observability Gramians: exact, by Lyapunov solves
//! (python-control's `gram`, continuous and discrete, the Gramians or their
//! Cholesky factors), and the per-mode closed form of a lightly damped modal
//! system.

use crate::error::ArgumentError;
use crate::linalg::{check_matrix, dlyap, eigenvalues, lyap, symmetrize, LinalgError};
use crate::plant::{ModalPlant, Quantity};
use faer::{Mat, MatRef, Side};

/// Which Gramian.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GramKind {
    /// W_c: A W + W A' + B B' = 0 (pass B).
    Controllability,
    /// W_o: A' W + W A + C' C = 0 (pass C).
    Observability,
    /// The upper triangular Cholesky factor `R_c` of W_c, `W_c = R_c' R_c`
    /// with a positive diagonal (python-control's `'cf'`; pass B).
    ControllabilityFactor,
    /// The upper triangular Cholesky factor `R_o` of W_o, `W_o = R_o' R_o`
    /// (python-control's `'of'`; pass C).
    ObservabilityFactor,
}

/// The Gramian of a stable continuous system (A Hurwitz); `bc` is B (n, m)
/// for the controllability kinds or C (p, n) for the observability ones.
/// The factor kinds return the Cholesky factor of the Gramian computed
/// first (not Hammarling's direct factorisation): a Gramian that is not
/// numerically positive definite (a state that `bc` barely reaches) is
/// refused.
///
/// # Errors
/// An [`ArgumentError`] naming `A` (not square, non-finite, or unstable: an
/// eigenvalue with Re >= 0 1/s, where the Lyapunov solution is not the
/// Gramian; python-control refuses it too) or `BC` (wrong shape,
/// non-finite, or a Gramian without a Cholesky factor); a singular
/// Lyapunov operator as [`lyap`].
pub fn gram(a: MatRef<'_, f64>, bc: MatRef<'_, f64>, kind: GramKind) -> Result<Mat<f64>, LinalgError> {
    gramian(a, bc, kind, false)
}

/// [`gram`] of a stable discrete system (every eigenvalue of A inside the
/// unit circle): `A W A' - W + B B' = 0` or `A' W A - W + C' C = 0`
/// ([`dlyap`]).
///
/// # Errors
/// As [`gram`], with stability meaning `|z| < 1`.
pub fn dgram(a: MatRef<'_, f64>, bc: MatRef<'_, f64>, kind: GramKind) -> Result<Mat<f64>, LinalgError> {
    gramian(a, bc, kind, true)
}

fn gramian(a: MatRef<'_, f64>, bc: MatRef<'_, f64>, kind: GramKind, discrete: bool) -> Result<Mat<f64>, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "A", n, n)?;
    let controllability = matches!(kind, GramKind::Controllability | GramKind::ControllabilityFactor);
    if controllability {
        check_matrix(bc, "BC", n, bc.ncols())?;
    } else {
        check_matrix(bc, "BC", bc.nrows(), n)?;
    }
    let eigs = eigenvalues(a).ok_or(LinalgError::NoConvergence)?;
    let unstable = |z: &&faer::c64| if discrete { z.norm() >= 1.0 } else { z.re >= 0.0 };
    if let Some(z) = eigs.iter().find(unstable) {
        let (unit, want) = if discrete {
            ("", "a stable system (every eigenvalue with |z| < 1) for a Gramian")
        } else {
            (" 1/s", "a stable system (every eigenvalue with Re < 0) for a Gramian")
        };
        return Err(ArgumentError::out_of_range(
            "A",
            format!("a system with the eigenvalue {:e}{:+e}i{unit}", z.re, z.im),
            want,
        )
        .into());
    }
    let solve = if discrete { dlyap } else { lyap };
    let w = if controllability {
        solve(a, (bc * bc.transpose()).as_ref())?
    } else {
        solve(a.transpose(), (bc.transpose() * bc).as_ref())?
    };
    if matches!(kind, GramKind::Controllability | GramKind::Observability) {
        return Ok(w);
    }
    let llt = symmetrize(w.as_ref()).llt(Side::Lower).map_err(|_| {
        ArgumentError::out_of_range(
            "BC",
            "a pair whose Gramian is not numerically positive definite",
            "a pair (A, BC) that reaches every state, for a Cholesky factor",
        )
    })?;
    Ok(llt.L().transpose().to_owned())
}

/// Per-mode controllability from each actuator: the displacement entry of
/// the mode's own 2x2 Gramian, b_rj^2 / (4 zeta_r omega_r^3) (s m^2 / N^2
/// scale), exact for an isolated mode and the leading term for well
/// separated, lightly damped modes. An (m, n_actuators) matrix; infinite
/// for an undamped or rigid-body mode that the actuator moves.
pub fn modal_controllability(plant: &ModalPlant) -> Mat<f64> {
    let b = plant.modal_input();
    Mat::from_fn(plant.n_modes(), b.ncols(), |r, j| {
        let (w, z) = (plant.omega()[r], plant.damping()[r]);
        let num = b[(r, j)] * b[(r, j)];
        if num == 0.0 {
            0.0
        } else {
            num / (4.0 * z * w * w * w)
        }
    })
}

/// Per-mode observability at each sensor, the dual of
/// [`modal_controllability`]: the energy of the sensor's reading after a
/// unit initial modal velocity of the mode alone, c_eff^2 / (4 zeta_r
/// omega_r^3), with c_eff = phi_s omega_r^p (p = 0, 1, 2 for displacement,
/// velocity, acceleration sensors): the velocity entry of the mode's own 2x2
/// observability Gramian, leading term for lightly damped modes. An
/// (m, n_sensors) matrix; infinite for an undamped mode the sensor sees.
pub fn modal_observability(plant: &ModalPlant) -> Mat<f64> {
    let c = plant.modal_output();
    Mat::from_fn(plant.n_modes(), c.nrows(), |r, i| {
        let (w, z) = (plant.omega()[r], plant.damping()[r]);
        let p = match plant.quantities()[i] {
            Quantity::Displacement => 0,
            Quantity::Velocity => 1,
            Quantity::Acceleration => 2,
        };
        let ce = c[(i, r)] * w.powi(p);
        if ce == 0.0 {
            0.0
        } else {
            ce * ce / (4.0 * z * w * w * w)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_mode_closed_form_equals_the_lyapunov_gramian() {
        let (w, z, b) = (145.0, 0.01, 0.86);
        let a = faer::mat![[0.0, 1.0], [-w * w, -2.0 * z * w]];
        let bm = faer::mat![[0.0], [b]];
        let wc = gram(a.as_ref(), bm.as_ref(), GramKind::Controllability).unwrap();
        let closed = b * b / (4.0 * z * w * w * w);
        assert!((wc[(0, 0)] / closed - 1.0).abs() < 1e-10);
        assert!((wc[(1, 1)] / (closed * w * w) - 1.0).abs() < 1e-10);
        assert!(wc[(0, 1)].abs() < 1e-10 * closed * w);
        // Observability of a displacement sensor: the dual.
        let c = faer::mat![[b, 0.0]];
        let wo = gram(a.as_ref(), c.as_ref(), GramKind::Observability).unwrap();
        let res = a.transpose() * &wo + &wo * &a + c.transpose() * &c;
        assert!(res.norm_max() < 1e-10 * wo.norm_max());
    }

    #[test]
    fn factors_and_discrete_gramians_match_python_control() {
        // python-control's testGramRc / testGramRo (slycot sb03od values, 8
        // decimals) and the discrete Gramian of testGramWc2's c2d(sys, 0.2).
        let a = faer::mat![[1.0, -2.0], [3.0, -4.0]];
        let b = faer::mat![[5.0, 6.0], [7.0, 8.0]];
        let c = faer::mat![[4.0, 5.0], [6.0, 7.0]];
        let rc = gram(a.as_ref(), b.as_ref(), GramKind::ControllabilityFactor).unwrap();
        let ro = gram(a.as_ref(), c.as_ref(), GramKind::ObservabilityFactor).unwrap();
        let rc_true = faer::mat![[4.30116263, 5.6961343], [0.0, 0.23249528]];
        let ro_true = faer::mat![[16.04680654, -5.8890222], [0.0, 4.67112593]];
        // The references carry 8 decimals (rounding <= 5e-9).
        assert!((&rc - &rc_true).norm_max() < 1e-8, "{:?}", rc);
        assert!((&ro - &ro_true).norm_max() < 1e-8, "{:?}", ro);
        // A discrete system: the Stein residual, and the factor squares back.
        let ad = faer::mat![[0.5, 0.2], [-0.1, 0.3]];
        let wd = dgram(ad.as_ref(), b.as_ref(), GramKind::Controllability).unwrap();
        let res = &ad * &wd * ad.transpose() - &wd + &b * b.transpose();
        assert!(res.norm_max() < 1e-12 * wd.norm_max(), "{:e}", res.norm_max());
        let rd = dgram(ad.as_ref(), b.as_ref(), GramKind::ControllabilityFactor).unwrap();
        assert!((rd.transpose() * &rd - &wd).norm_max() < 1e-13 * wd.norm_max());
        let e = dgram(
            faer::mat![[1.5]].as_ref(),
            faer::mat![[1.0]].as_ref(),
            GramKind::Controllability,
        )
        .unwrap_err();
        assert!(e.to_string().contains("|z| < 1"), "{e}");
    }

    #[test]
    fn gram_of_an_unstable_system_is_refused_naming_a() {
        // An unstable mode (negative damping): the Lyapunov solution exists
        // but is negative definite, not a Gramian.
        let a = faer::mat![[0.0, 1.0], [-4.0, 0.1]];
        let b = faer::mat![[0.0], [1.0]];
        let e = gram(a.as_ref(), b.as_ref(), GramKind::Controllability).unwrap_err();
        assert!(
            matches!(&e, LinalgError::Argument(ArgumentError::OutOfRange { arg, .. }) if arg == "A"),
            "{e}"
        );
        assert!(e.to_string().contains("stable"), "{e}");
        let c = faer::mat![[1.0, 0.0, 0.0]];
        let e = gram(a.as_ref(), c.as_ref(), GramKind::Observability).unwrap_err();
        assert!(
            matches!(&e, LinalgError::Argument(ArgumentError::Shape { arg, .. }) if arg == "BC"),
            "{e}"
        );
    }
}
