//! The real-time plant step of a hardware-in-the-loop bench, built from a
//! [`ModalPlant`]: [`hil_plant`] fills a [`PlantStep`] (the `no_std`,
//! allocation-free step of [`crate::runtime`]) with the plant's modes,
//! inputs and sensors.

use super::integrators::Method;
use super::request::check_dt;
use super::SimError;
use crate::error::ArgumentError;
use crate::plant::{ModalPlant, ModeTransition};
use crate::runtime::{Float, ModeUpdate, PlantStep};
use core::num::NonZeroU32;

/// How the plant step advances each mode over a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HilMethod {
    /// The exact zero-order hold of every 2x2 modal block (closed form,
    /// [`ModeTransition`]): no step limit.
    Zoh,
    /// Fixed-step classic RK4, `substeps` steps of dt / substeps per sample.
    /// Refused when a step would amplify a plant pole (see [`hil_plant`]).
    Rk4 {
        /// RK4 steps per sample.
        substeps: NonZeroU32,
    },
}

/// The plant step of `plant` at the sample time `dt_s` (s): `NM` modes (the
/// plant's, in its order), `NU` inputs = the actuators then the
/// disturbances (N or N m, in the plant's order), `NY` outputs = the
/// sensors (y = C x + D u, D nonzero on acceleration rows).
///
/// With [`HilMethod::Rk4`] the step h = dt_s / substeps must keep every
/// plant pole lambda (damped or undamped) inside RK4's stability region,
/// |R(h lambda)| <= 1: on the imaginary axis that is h omega <= 2 sqrt(2)
/// for the fastest mode, a little less with damping. A larger step is
/// refused with [`SimError::StepTooLarge`] (the rule of
/// [`Method::check_step`], undamped poles included), naming the pole and
/// the largest step that works.
///
/// Errors: `dt_s` not finite and > 0, sizes that differ from the plant's
/// (`plant`), a matrix that does not fit in `T` (named, e.g. `C` in `f32`).
///
/// # Examples
///
/// ```
/// use modal_core::model::Dof;
/// use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// use modal_core::sim::{hil_plant, HilMethod};
/// use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
///
/// let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// let plant = ModalPlant::new(&beam, &PlantSpec {
///     modes: None,
///     actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
///     disturbances: &[],
///     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// })?;
/// // 6 modes, 1 input, 1 output at 10 kHz.
/// let mut rig = hil_plant::<f64, 6, 1, 1>(&plant, 1e-4, HilMethod::Zoh)?;
/// let mut y = [0.0];
/// rig.step(&[1.0], &mut y); // 1 N for 0.1 ms
/// assert!(y[0] != 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn hil_plant<T: Float, const NM: usize, const NU: usize, const NY: usize>(
    plant: &ModalPlant,
    dt_s: f64,
    method: HilMethod,
) -> Result<PlantStep<T, NM, NU, NY>, SimError> {
    check_dt(dt_s)?;
    let m = plant.n_modes();
    let (na, nw) = (plant.actuator_names().len(), plant.disturbance_names().len());
    let ny = plant.sensor_names().len();
    if (m, na + nw, ny) != (NM, NU, NY) {
        return Err(ArgumentError::Shape {
            arg: "plant".into(),
            expected: format!("(modes, actuators + disturbances, sensors) = ({NM}, {NU}, {NY})"),
            found: format!("({m}, {}, {ny})", na + nw),
        }
        .into());
    }
    let (omega, zeta) = (plant.omega(), plant.damping());
    let t = T::from_f64;
    let update = match method {
        HilMethod::Zoh => {
            let modes: [ModeTransition; NM] = core::array::from_fn(|r| ModeTransition::new(omega[r], zeta[r], dt_s));
            ModeUpdate::Zoh {
                phi: modes.map(|mt| mt.phi.map(t)),
                gamma: modes.map(|mt| mt.gamma.map(t)),
            }
        }
        HilMethod::Rk4 { substeps } => {
            let h_s = dt_s / f64::from(substeps.get());
            Method::Rk4.check_step_on(h_s, &plant.poles(), "method Zoh (exact, no step limit)", |p| {
                p.re <= 0.0
            })?;
            ModeUpdate::Rk4 {
                omega2: core::array::from_fn(|r| t(omega[r] * omega[r])),
                two_zeta_omega: core::array::from_fn(|r| t(2.0 * zeta[r] * omega[r])),
                h_s: t(h_s),
                substeps,
            }
        }
    };
    let (b_a, b_w) = (plant.modal_input(), plant.modal_disturbance());
    let input =
        core::array::from_fn(|r| core::array::from_fn(|j| t(if j < na { b_a[(r, j)] } else { b_w[(r, j - na)] })));
    let (c, d, d_w) = (plant.c(), plant.d(), plant.d_w());
    let c_eta = core::array::from_fn(|i| core::array::from_fn(|r| t(c[(i, r)])));
    let c_vel = core::array::from_fn(|i| core::array::from_fn(|r| t(c[(i, m + r)])));
    let d = core::array::from_fn(|i| core::array::from_fn(|j| t(if j < na { d[(i, j)] } else { d_w[(i, j - na)] })));
    PlantStep::new(update, input, c_eta, c_vel, d).map_err(|e| ArgumentError::non_finite(e.matrix).into())
}
