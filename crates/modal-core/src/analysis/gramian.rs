//! Controllability and observability Gramians: exact, by Lyapunov solves
//! (python-control's `gram`), and the per-mode closed form of a lightly
//! damped modal system.

use crate::error::ArgumentError;
use crate::linalg::{check_matrix, eigenvalues, lyap, LinalgError};
use crate::plant::{ModalPlant, Quantity};
use faer::{Mat, MatRef};

/// Which Gramian.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GramKind {
    /// W_c: A W + W A' + B B' = 0 (pass B).
    Controllability,
    /// W_o: A' W + W A + C' C = 0 (pass C).
    Observability,
}

/// The Gramian of a stable system (A Hurwitz); `bc` is B (n, m) for
/// [`GramKind::Controllability`] or C (p, n) for [`GramKind::Observability`].
///
/// # Errors
/// An [`ArgumentError`] naming `A` (not square, non-finite, or unstable: an
/// eigenvalue with Re >= 0 1/s, where the Lyapunov solution is not the
/// Gramian; python-control refuses it too) or `BC` (wrong shape,
/// non-finite); a singular Lyapunov operator as [`lyap`].
pub fn gram(a: MatRef<'_, f64>, bc: MatRef<'_, f64>, kind: GramKind) -> Result<Mat<f64>, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "A", n, n)?;
    match kind {
        GramKind::Controllability => check_matrix(bc, "BC", n, bc.ncols())?,
        GramKind::Observability => check_matrix(bc, "BC", bc.nrows(), n)?,
    }
    let eigs = eigenvalues(a).ok_or(LinalgError::NoConvergence)?;
    if let Some(z) = eigs.iter().find(|z| z.re >= 0.0) {
        return Err(ArgumentError::out_of_range(
            "A",
            format!("a system with the eigenvalue {:e}{:+e}i 1/s", z.re, z.im),
            "a stable system (every eigenvalue with Re < 0) for a Gramian",
        )
        .into());
    }
    match kind {
        GramKind::Controllability => lyap(a, (bc * bc.transpose()).as_ref()),
        GramKind::Observability => lyap(a.transpose(), (bc.transpose() * bc).as_ref()),
    }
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
