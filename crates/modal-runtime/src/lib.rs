#![cfg_attr(not(test), no_std)]
//! The real-time controller runtime (firmware side): `no_std`, no heap, no
//! `alloc`, no dependency, generic over `f32` and `f64` and over its sizes
//! (const generics).
//!
//! # Configuration and state
//!
//! Each controller comes as a read-only *configuration* (the matrices,
//! stored by columns, and a [`Guard`]: force limits, sensor ranges, fault
//! policy) and a *state* (the estimate, the last force, the event
//! [`Counters`]): plain data without scratch, so it can live in a
//! `static`, and one configuration can drive several channels, each with
//! its own state (in the style of `idsp`'s `Biquad` and its state).
//!
//! | form | configuration | state | per sample |
//! |---|---|---|---|
//! | dense predictor | [`DenseConfig<T, NX, NY, NU>`] | [`DenseState<T, NX, NU>`] | `step(&mut state, &y, &mut u) -> Status` |
//! | modal-structured predictor | [`ModalBlockConfig<T, NM, NY, NU>`] | [`ModalBlockState<T, NM, NU>`] | `step(..) -> Status` |
//! | current estimator | [`CurrentConfig<T, NX, NY, NU>`] | [`CurrentState<T, NX, NY, NU>`] | `output(&mut state, &y, &mut u) -> Status`, then `update(&mut state)` |
//!
//! ```
//! use modal_runtime::{DenseConfig, DenseState, FaultKind, FaultPolicy, Guard};
//!
//! // One configuration in flash, built at compile time ...
//! static CONFIG: DenseConfig<f32, 2, 1, 1> = DenseConfig::new(
//!     [[0.9, 0.1], [-0.1, 0.9]], // Ad
//!     [[0.0], [0.1]],            // Bd
//!     [[0.2], [0.1]],            // Ld
//!     [[1.0, 0.0]],              // Cd
//!     [[0.0]],                   // Dd
//!     [[0.3, 0.4]],              // K
//! )
//! .with_guard(Guard::new().with_limits([-1.0], [1.0]).with_policy(FaultPolicy::HoldForce));
//! // ... driving two channels, each with its own state.
//! let mut channels = [DenseState::new(); 2];
//! let mut u = [0.0f32];
//! assert!(CONFIG.step(&mut channels[0], &[0.01], &mut u).is_ok());
//! let status = CONFIG.step(&mut channels[1], &[f32::NAN], &mut u);
//! assert_eq!(status.fault.map(|f| (f.sensor, f.kind)), Some((0, FaultKind::NonFinite)));
//! assert!(channels[1].x.iter().all(|x| x.is_finite()));
//! ```
//!
//! [`ModalController`] is a dense configuration and one state in a struct
//! (the [`ControllerStep`] object the simulator drives). The [`kernel`]
//! module holds the same steps on slices (run-time sizes), which the
//! simulator's `modal_core::design::DynController` runs: one kernel
//! everywhere.
//!
//! # The predictor form
//!
//! State x_bar = [eta_hat; eta_hat'] (observer modes), matrices Ad, Bd, Ld,
//! Cd, Dd from the zero-order-hold discretisation of the observer-mode
//! model, the state-feedback gain K. One step with measurements y:
//!
//! 1. u = clamp(-K x_bar, u_min, u_max)              (control law, saturation)
//! 2. e = y - Cd x_bar - Dd u                          (innovation)
//! 3. x_bar <- Ad x_bar + Bd u + Ld e                  (predictor update)
//!
//! The force of sample k depends on the measurements up to k - 1 only, so
//! it can be written to the DAC as soon as y_k has been read, and the
//! observer update uses the saturated force that was actually applied (no
//! observer wind-up). The modal-structured form is the same step with Ad
//! stored as one 2x2 block per mode (the ZOH transition of the mode: 4
//! numbers), for an Ad that is block diagonal in modal coordinates.
//!
//! # The current-estimator form
//!
//! Franklin-Powell's current estimator: the force of sample k uses y_k,
//! x_hat = x_bar + M (y - Cd x_bar - Dd u), u = clamp(-K x_hat). With
//! Dd != 0 the two equations form an algebraic loop, solved on the host:
//! u = clamp(v - G y) with G = (I - K M Dd)^-1 K M and v = -H x_bar,
//! H = (I - K M Dd)^-1 K (I - M Cd). [`CurrentConfig::output`] (the
//! latency path) is that one (NU, NY) product, the add of the precomputed
//! v and the clamp; [`CurrentConfig::update`], called after the force is
//! written, runs the predictor update with the applied force,
//! x_bar <- Ad x_bar + Bd u + Ld e with Ld = Ad M (so the estimation error
//! has the poles of Ad - Ld Cd, as in the predictor form), and computes
//! the next v. The design side (M = Ad^-1 Ld, G, H) is
//! `modal_core::design::DiscreteDesign::current_estimator`.
//!
//! # Summation order
//!
//! Every kernel produces each entry of a matrix-vector product with one
//! accumulator, starting from the value stated, adding (or subtracting)
//! one rounded product per column in column order j = 0, 1, .., with no
//! fused multiply-add and no reassociation. The loops run column by
//! column over column-stored matrices, so the compiler vectorises *across
//! the rows* (independent accumulators) while each row's order stays the
//! one written here; the exported C does the same with
//! `-ffp-contract=off` (no `-ffast-math`), so the simulator, the runtime,
//! the exported Rust and C give the same bits. Per entry, in this order:
//!
//! - force: u_i = clamp((..((0 - K_i0 x_0) - K_i1 x_1) ..) - K_i,nx-1 x_nx-1);
//!   current form: u_i = clamp(v_i - G_i0 y_0 - G_i1 y_1 - ..), and
//!   v_i = 0 - H_i0 x_0 - H_i1 x_1 - ..;
//! - clamp: first `if u > u_max { u = u_max }`, then `if u < u_min { u = u_min }`;
//! - innovation: e_i = y_i - Cd_i0 x_0 - .. - Cd_i,nx-1 x_nx-1 - Dd_i0 u_0 - .. ;
//! - update: x_i = 0 + Ad_i0 x_0 + .. + Ad_i,nx-1 x_nx-1 + Bd_i0 u_0 + .. + Ld_i0 e_0 + ..;
//!   modal-structured: the Ad terms are (0 + p11_r eta_r) + p12_r eta'_r and
//!   (0 + p21_r eta_r) + p22_r eta'_r, the same numbers as the dense sum
//!   (whose other terms are exact zeros), then the Bd and Ld terms as above.
//!
//! # Faults and saturation
//!
//! Before anything else a step checks each measurement: a NaN or infinite
//! value, or one outside the sensor's range [y_min, y_max] (default
//! +-inf), is a fault. In a faulty sample no measurement enters the
//! estimate (the update runs with e = 0: the model's prediction with the
//! force written), the [`FaultPolicy`] decides the force (hold the last,
//! zero, or the control law on the prediction), and the returned
//! [`Status`] names the first faulty sensor and the [`FaultKind`]. The
//! state counts the samples with a fault and those with a clamped force.
//! Constructors `try_new` refuse non-finite matrices ([`NonFiniteMatrix`]).

//! For hardware-in-the-loop benches, [`PlantStep`] is the other side: the
//! modal plant (exact zero-order hold per mode, or fixed-step RK4) as a
//! real-time step, so the structure can be run against a real controller.
//!
//! Feature `nalgebra` (off by default, `no_std`): `from_nalgebra`
//! constructors from `SMatrix` and `step_vector` on `SVector` for
//! [`ModalController`] and [`PlantStep`], bit-identical to the array API.

mod controller;
mod current;
mod dense;
mod fault;
pub mod kernel;
mod layout;
mod modal;
pub mod plant;
pub mod sos;
#[cfg(feature = "nalgebra")]
mod with_nalgebra;

pub use controller::{check_matrices, ControllerStep, ModalController, NonFiniteMatrix};
pub use current::{CurrentConfig, CurrentState};
pub use dense::{DenseConfig, DenseState};
pub use fault::{check_sensors, Counters, FaultKind, FaultPolicy, Guard, GuardRef, SensorFault, Status};
pub use float::Float;
pub use modal::{ModalBlockConfig, ModalBlockState};
pub use plant::{ModeUpdate, PlantStep};
pub use sos::Sos;

mod float;
#[cfg(test)]
mod tests;
