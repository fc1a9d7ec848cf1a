#![cfg_attr(not(test), no_std)]
//! The real-time controller runtime (firmware side): `no_std`, no heap, no
//! `alloc`, generic over `f32` and `f64`.
//!
//! A [`ModalController`] holds a discrete observer on the controller's modes
//! (matrices Ad, Bd, Ld, Cd, Dd from the zero-order-hold discretisation of
//! the observer-mode model), the state-feedback gain K and the actuator
//! limits. One [`ModalController::step`] per sample does, in this order:
//!
//! 1. u = clamp(-K x_hat, u_min, u_max)            (control law, saturation)
//! 2. e = y - Cd x_hat - Dd u                        (innovation)
//! 3. x_hat <- Ad x_hat + Bd u + Ld e                (predictor-form update)
//!
//! This is the *predictor* (a-priori) observer form: the force of sample k
//! depends on the measurements up to k - 1 only, so it can be written to the
//! DAC as soon as y_k has been read, and the observer update uses the
//! saturated force that was actually applied (no observer wind-up).
//!
//! The same kernel ([`step_slices`]) runs in the simulator
//! (`modal_core::sim`), so a simulation reproduces the rig's arithmetic bit for
//! bit.
//!
//! For hardware-in-the-loop benches, [`PlantStep`] is the other side: the
//! modal plant (exact zero-order hold per mode, or fixed-step RK4) as a
//! real-time step, so the structure can be run against a real controller.
//!
//! Feature `nalgebra` (off by default, `no_std`): `from_nalgebra`
//! constructors from `SMatrix` and `step_vector` on `SVector` for both,
//! bit-identical to the array API.

mod controller;
mod float;
pub mod plant;
pub mod sos;
#[cfg(feature = "nalgebra")]
mod with_nalgebra;

pub use controller::{check_matrices, step_slices, ControllerStep, ModalController, NonFiniteMatrix};
pub use float::Float;
pub use plant::{ModeUpdate, PlantStep};
pub use sos::Sos;
