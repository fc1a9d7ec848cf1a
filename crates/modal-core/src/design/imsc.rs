//! Independent modal space control (IMSC, thesis 4.1-4.2; Meirovitch).
//!
//! Each controlled mode r gets its own modal force
//! f_r = -g_r eta_r - h_r d(eta_r)/dt, so its closed loop is
//! eta_r'' + (2 zeta_r omega_r + h_r) eta_r' + (omega_r^2 + g_r) eta_r = 0.
//! The physical actuator forces are F = B_L^+ f (B_L = Phi_a^T of the
//! controlled modes, `^+` the pseudo-inverse), so u = F = -K x_c with
//! K = B_L^+ [diag(g), diag(h)]. The modal forces are realised exactly only
//! when B_L has full row rank (at least as many independent actuators as
//! controlled modes); otherwise the design is inexact and must be accepted
//! explicitly ([`Allocation::AllowInexact`]).

use super::DesignError;
use crate::error::{name_enum, ArgumentError};
use crate::plant::ModalPlant;
use faer::{c64, Mat};

/// The closed-loop target of one mode under IMSC pole placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImscTarget {
    /// Damping ratio zeta_d at the same *undamped* natural frequency omega_r:
    /// pole -zeta_d omega_r +- i omega_r sqrt(1 - zeta_d^2), so g_r = 0 and
    /// h_r = 2 omega_r (zeta_d - zeta_r) (thesis eq. 4.14). The default
    /// reading.
    Damping(f64),
    /// The thesis's eq. 4.13 read literally: real part -zeta_d omega_r and
    /// *damped* frequency kept at omega_r, so g_r = zeta_d^2 omega_r^2 and
    /// h_r = 2 omega_r (zeta_d - zeta_r). The achieved damping ratio is
    /// zeta_d / sqrt(1 + zeta_d^2), not zeta_d.
    DampingKeepDampedFrequency(f64),
    /// An explicit closed-loop pole `re + i im` (rad/s, re < 0, im >= 0);
    /// its conjugate is implied.
    Pole {
        /// Real part (1/s), negative.
        re: f64,
        /// Imaginary part (rad/s), non-negative.
        im: f64,
    },
}

/// Which frequency a damping target keeps: the front ends' name for
/// [`ImscTarget::Damping`] and [`ImscTarget::DampingKeepDampedFrequency`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum KeptFrequency {
    /// The undamped natural frequency ([`ImscTarget::Damping`]).
    #[default]
    Natural,
    /// The damped frequency, thesis eq. 4.13
    /// ([`ImscTarget::DampingKeepDampedFrequency`]).
    Damped,
}

name_enum!(KeptFrequency, "keep", {
    Natural => "natural",
    Damped => "damped",
});

impl KeptFrequency {
    /// The target of damping ratio `zeta` keeping this frequency.
    pub fn target(self, zeta: f64) -> ImscTarget {
        match self {
            KeptFrequency::Natural => ImscTarget::Damping(zeta),
            KeptFrequency::Damped => ImscTarget::DampingKeepDampedFrequency(zeta),
        }
    }
}

/// How to treat a modal-to-physical allocation that is not exact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Allocation {
    /// Refuse (a [`DesignError::InexactAllocation`]) unless B_L B_L^+ = I.
    #[default]
    RequireExact,
    /// Accept a least-squares allocation; the design reports its error.
    AllowInexact,
}

/// The modal gains of one controlled mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalGain {
    /// Mode number.
    pub mode: u32,
    /// Displacement gain g_r (1/s^2).
    pub g: f64,
    /// Velocity gain h_r (1/s).
    pub h: f64,
}

/// An IMSC design on a set of controlled modes.
#[derive(Clone, Debug)]
pub struct ImscDesign {
    /// Per-mode gains, in the controlled plant's mode order.
    pub gains: Vec<ModalGain>,
    /// (n_actuators, 2 m_c) physical gain: u = -K x_c with
    /// x_c = [eta_c; eta_c'] (N per unit modal state).
    pub k: Mat<f64>,
    /// (m_c, 2 m_c) modal gain G = [diag(g), diag(h)].
    pub modal_gain: Mat<f64>,
    /// ||B_L K - G||_F / ||G||_F: 0 when the actuators realise the modal
    /// forces exactly.
    pub allocation_error: f64,
    /// Rank of B_L found by the pseudo-inverse.
    pub rank: usize,
}

fn check_finite_positive(name: &'static str, v: f64) -> Result<f64, DesignError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ArgumentError::out_of_range(name, v, "finite and > 0").into())
    }
}

/// The closed-loop pole (Im >= 0) that `target` asks of a mode with natural
/// frequency `omega` (rad/s).
pub(crate) fn target_pole(omega: f64, target: ImscTarget) -> Result<c64, DesignError> {
    match target {
        ImscTarget::Damping(zd) => {
            check_damping_target(zd)?;
            Ok(c64::new(-zd * omega, omega * (1.0 - zd * zd).sqrt()))
        }
        ImscTarget::DampingKeepDampedFrequency(zd) => {
            check_damping_target(zd)?;
            Ok(c64::new(-zd * omega, omega))
        }
        ImscTarget::Pole { re, im } => {
            if re.is_finite() && im.is_finite() && re < 0.0 && im >= 0.0 {
                Ok(c64::new(re, im))
            } else {
                Err(ArgumentError::out_of_range("poles", c64::new(re, im), "finite with re < 0 and im >= 0").into())
            }
        }
    }
}

/// The IMSC pole-placement gains (g, h) of a mode with natural frequency
/// `omega` (rad/s) and damping `zeta`, for `target` (thesis eq. 4.9-4.10:
/// g = a^2 + b^2 - omega^2, h = 2 a - 2 zeta omega for the pole -a + i b).
pub(crate) fn pole_placement_gain(omega: f64, zeta: f64, target: ImscTarget) -> Result<(f64, f64), DesignError> {
    let p = target_pole(omega, target)?;
    let (a, b) = (-p.re, p.im);
    Ok((a * a + b * b - omega * omega, 2.0 * a - 2.0 * zeta * omega))
}

fn check_damping_target(zd: f64) -> Result<(), DesignError> {
    if zd.is_finite() && zd > 0.0 && zd < 1.0 {
        Ok(())
    } else {
        Err(ArgumentError::out_of_range("damping", zd, "in (0, 1)").into())
    }
}

/// The Meirovitch steady-state optimal IMSC gains for control weight `r`
/// (unit modal input): the LQR gain of the mode's 2x2 system with
/// Q_r = diag(omega^2, 1), R = r.
///
/// g = -omega^2 + omega sqrt(omega^2 + 1/r),
/// h = -2 zeta omega + sqrt(4 zeta^2 omega^2 + 1/r - 2 omega^2 + 2 omega sqrt(omega^2 + 1/r)).
///
/// # Examples
///
/// The thesis's mode 1 (23.086 Hz, 1 % damping) with R = 1e-3:
///
/// ```
/// use modal_core::design::optimal_gain;
///
/// let (g, h) = optimal_gain(2.0 * std::f64::consts::PI * 23.086, 0.01, 1e-3)?;
/// assert!((g - 494.196).abs() < 5e-4 && (h - 41.785).abs() < 5e-4, "g = {g}, h = {h}");
/// # Ok::<(), modal_core::design::DesignError>(())
/// ```
pub fn optimal_gain(omega: f64, zeta: f64, r: f64) -> Result<(f64, f64), DesignError> {
    let r = check_finite_positive("R", r)?;
    // With s = sqrt(omega^2 + 1/r) and d = s - omega = (1/r) / (s + omega)
    // (no cancellation when 1/r << omega^2): g = omega d and
    // 1/r - 2 omega^2 + 2 omega s = d (d + 4 omega).
    let s = (omega * omega + 1.0 / r).sqrt();
    let d = (1.0 / r) / (s + omega);
    let g = omega * d;
    let h = -2.0 * zeta * omega + (4.0 * zeta * zeta * omega * omega + d * (d + 4.0 * omega)).sqrt();
    Ok((g, h))
}

impl ImscDesign {
    fn from_modal_gains(
        plant: &ModalPlant,
        gains: Vec<ModalGain>,
        allocation: Allocation,
    ) -> Result<Self, DesignError> {
        let m = plant.n_modes();
        let b_l = plant.modal_input();
        if b_l.ncols() == 0 {
            return Err(DesignError::NoActuators);
        }
        // A mode no actuator reaches cannot be controlled at all.
        super::error::require_reach(plant)?;
        let modal_gain = Mat::from_fn(m, 2 * m, |i, j| {
            if j == i {
                gains[i].g
            } else if j == m + i {
                gains[i].h
            } else {
                0.0
            }
        });
        let (pinv, rank) =
            crate::linalg::pinv(b_l).map_err(|_| DesignError::NoConvergence("singular value decomposition"))?;
        let k = &pinv * &modal_gain;
        let realised = b_l * &k;
        let num = (0..m)
            .flat_map(|i| (0..2 * m).map(move |j| (i, j)))
            .map(|(i, j)| (realised[(i, j)] - modal_gain[(i, j)]).powi(2))
            .sum::<f64>()
            .sqrt();
        let den = modal_gain.norm_l2().max(f64::MIN_POSITIVE);
        let allocation_error = num / den;
        if rank < m && allocation == Allocation::RequireExact {
            return Err(DesignError::InexactAllocation {
                n_actuators: b_l.ncols(),
                n_modes: m,
                rank,
                error: allocation_error,
            });
        }
        Ok(Self {
            gains,
            k,
            modal_gain,
            allocation_error,
            rank,
        })
    }

    /// IMSC pole placement on every mode of `plant` (the controlled plant):
    /// `targets` has one entry per mode, or one for all.
    ///
    /// # Examples
    ///
    /// Mode 1 of the thesis beam (plant as in [`ModalPlant::new`]) to 70.7 %
    /// damping at its undamped frequency; the closed loop of the full 6-mode
    /// plant has that pole:
    ///
    /// ```
    /// # use modal_core::model::Dof;
    /// # use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
    /// # use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
    /// # let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
    /// # let plant = ModalPlant::new(&beam, &PlantSpec {
    /// #     modes: None,
    /// #     actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
    /// #     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
    /// #     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
    /// # })?;
    /// use modal_core::analysis::closed_loop::closed_loop;
    /// use modal_core::design::{Allocation, ImscDesign, ImscTarget};
    ///
    /// let (mode1, _) = plant.split(&[1])?; // the controlled plant
    /// let imsc = ImscDesign::pole_placement(&mode1, &[ImscTarget::Damping(0.707)], Allocation::RequireExact)?;
    /// let (w1, z1) = (plant.omega()[0], plant.damping()[0]);
    /// assert_eq!(imsc.gains[0].g, 0.0);
    /// assert!((imsc.gains[0].h - 2.0 * w1 * (0.707 - z1)).abs() < 1e-9);
    /// assert!(imsc.is_exact());
    ///
    /// let cl = closed_loop(&plant, &[1], &imsc.k, None)?;
    /// assert!(cl.is_stable(0.0));
    /// let p = cl.nearest_pole(faer::c64::new(-0.707 * w1, 0.707 * w1)).unwrap();
    /// assert!((p.damping - 0.707).abs() < 1e-9);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn pole_placement(
        plant: &ModalPlant,
        targets: &[ImscTarget],
        allocation: Allocation,
    ) -> Result<Self, DesignError> {
        let per_mode = per_mode(targets, plant.n_modes(), "targets")?;
        let gains = (0..plant.n_modes())
            .map(|r| {
                let (g, h) = pole_placement_gain(plant.omega()[r], plant.damping()[r], per_mode[r])?;
                Ok(ModalGain {
                    mode: plant.mode_numbers()[r],
                    g,
                    h,
                })
            })
            .collect::<Result<Vec<_>, DesignError>>()?;
        Self::from_modal_gains(plant, gains, allocation)
    }

    /// IMSC steady-state optimal control (Meirovitch) on every mode of
    /// `plant`: `r` has one control weight per mode, or one for all.
    pub fn optimal(plant: &ModalPlant, r: &[f64], allocation: Allocation) -> Result<Self, DesignError> {
        let per_mode = per_mode(r, plant.n_modes(), "R")?;
        let gains = (0..plant.n_modes())
            .map(|i| {
                let (g, h) = optimal_gain(plant.omega()[i], plant.damping()[i], per_mode[i])?;
                Ok(ModalGain {
                    mode: plant.mode_numbers()[i],
                    g,
                    h,
                })
            })
            .collect::<Result<Vec<_>, DesignError>>()?;
        Self::from_modal_gains(plant, gains, allocation)
    }

    /// Whether the actuators realise the modal forces exactly.
    pub fn is_exact(&self) -> bool {
        self.rank == self.gains.len()
    }
}

/// One value per mode, or one for all.
fn per_mode<T: Copy>(v: &[T], m: usize, name: &'static str) -> Result<Vec<T>, DesignError> {
    Ok(super::one_or_each(v, m, name, "controlled mode")?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_readings_of_eq_4_13_and_4_14() {
        let (w, z) = (100.0, 0.01);
        let zd = 1.0 / 2f64.sqrt();
        let (g, h) = pole_placement_gain(w, z, ImscTarget::Damping(zd)).unwrap();
        assert!(g.abs() < 1e-9);
        assert!((h - 2.0 * w * (zd - z)).abs() < 1e-12);
        let (g, h) = pole_placement_gain(w, z, ImscTarget::DampingKeepDampedFrequency(zd)).unwrap();
        assert!((g - zd * zd * w * w).abs() < 1e-9);
        assert!((h - 2.0 * w * (zd - z)).abs() < 1e-12);
        // The literal reading reaches zeta_d / sqrt(1 + zeta_d^2).
        let wn = (w * w + g).sqrt();
        let achieved = (2.0 * z * w + h) / (2.0 * wn);
        assert!((achieved - zd / (1.0 + zd * zd).sqrt()).abs() < 1e-12);
        assert!(pole_placement_gain(w, z, ImscTarget::Damping(1.0)).is_err());
        assert!(pole_placement_gain(w, z, ImscTarget::Pole { re: 1.0, im: 2.0 }).is_err());
    }

    #[test]
    fn optimal_gain_is_the_2x2_riccati_solution() {
        // For A = [[0,1],[-w2,-2zw]], B = [0;1], Q = diag(w2, 1), R = r, the
        // stabilising solution satisfies the CARE; check its residual with
        // K = [g, h] = R^-1 B^T X, i.e. X[1][0] = r g, X[1][1] = r h.
        for &(w, z, r) in &[(145.07, 0.01, 1e-3), (10.0, 0.05, 1.0), (5000.0, 0.001, 1e-6)] {
            let (g, h) = optimal_gain(w, z, r).unwrap();
            let w2 = w * w;
            let (x21, x22) = (r * g, r * h);
            // Rows of A^T X + X A - X B R^-1 B^T X + Q = 0 that involve x21, x22:
            // (1,1): -2 w2 x21 - x21^2 / r + w2 = 0
            let e11 = -2.0 * w2 * x21 - x21 * x21 / r + w2;
            // (2,2): 2 x21 - 4 z w x22 - x22^2 / r + 1 = 0
            let e22 = 2.0 * x21 - 4.0 * z * w * x22 - x22 * x22 / r + 1.0;
            assert!(e11.abs() <= 1e-9 * w2, "{e11}");
            assert!(e22.abs() <= 1e-9 * (1.0 + x21.abs()), "{e22}");
            assert!(g > 0.0 && h > 0.0);
        }
    }
}
