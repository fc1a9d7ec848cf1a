//! modal-core: active vibration control of flexible structures in modal space.
//!
//! Data flows one way: modal data ([`structures`], readers) gives a
//! [`model::ModalModel`]; [`plant`] turns it, with actuators, disturbances and
//! sensors at (node, DOF), into the modal state space; [`design`] finds
//! gains; [`sim`] simulates the closed loop with spillover; [`runtime`] is
//! the `no_std` controller that runs on the rig, and [`export`] writes it
//! out as Rust or C source.
//!
//! ## Features
//!
//! | feature | default | enables |
//! |---|---|---|
//! | `std` | yes | every module: `model`, `structures`, `io` (UFF, Nastran, CalculiX, NPZ, JSON, CSV), `plant`, `design`, `analysis`, `sim`, `export`, `linalg`; pulls in faer, clarabel, rustfft, zip, serde/serde_json, fast-float2, libm and `thiserror/std` |
//! | none (`default-features = false`) | | the `no_std` runtime only: [`runtime`] (the allocation-free [`runtime::ModalController`] step and second-order sections, generic over `f32`/`f64`), no `alloc`; depends on `thiserror` (no std) alone |
//!
//! Design on a workstation with `std`, then run the same [`runtime`] code on
//! the rig with `modal-core = { version = "0.1", default-features = false }`
//! (or paste the source that [`export`] writes).
//!
//! ## Quick start
//!
//! The thesis beam (1 m of simply supported aluminium, 6 modes at 1 %
//! damping), an actuator at mid-span (node 11), a disturbance at node 6 and a
//! displacement sensor at node 10 (thesis 5.2.2.1); IMSC pole placement puts
//! mode 1 at 70.7 % damping; the loop on all 6 modes (spillover included) is
//! stable, cuts the mode-1 resonance by 36.1 dB and the RMS of the sensor's
//! impulse response over 0.5 s to 0.156 of the open loop's. `cargo run -p
//! modal-core --example quickstart` prints more.
//!
//! ```
//! use modal_core::analysis::{closed_loop::closed_loop, peak_reductions, signal_stats, PeakSearch};
//! use modal_core::design::{Allocation, ImscDesign, ImscTarget};
//! use modal_core::model::Dof;
//! use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
//! use modal_core::sim::{simulate, Control, Integrator, Method, Recorder, Scenario, Signal, SimOptions};
//! use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
//!
//! // The model: 6 modes, 21 nodes 0.05 m apart, DOF y.
//! let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
//! assert!((beam.frequencies_hz()[0] - 23.0885).abs() < 1e-3);
//!
//! // The plant: x = [eta; eta'], 12 states.
//! let plant = ModalPlant::new(
//!     &beam,
//!     &PlantSpec {
//!         modes: None,
//!         actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
//!         disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
//!         sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
//!     },
//! )?;
//!
//! // IMSC on mode 1, designed on the controlled plant only.
//! let (mode1, _) = plant.split(&[1])?;
//! let imsc = ImscDesign::pole_placement(&mode1, &[ImscTarget::Damping(0.707)], Allocation::RequireExact)?;
//!
//! // The closed loop on the full plant, and the resonance peak reduction.
//! let cl = closed_loop(&plant, &[1], &imsc.k, None)?;
//! assert!(cl.is_stable(0.0));
//! let peaks = peak_reductions(&plant, &cl, 0, 0, &PeakSearch::default())?.stable().unwrap();
//! assert!((peaks[0].reduction_db - 36.14).abs() < 0.05, "{} dB", peaks[0].reduction_db);
//!
//! // A 1 mN s impulse at the disturbance, 0.5 s, RK4 at 10 kHz.
//! let impulse = [Signal::Impulse { area: 1e-3, t0: 0.0 }];
//! let scenario = Scenario { disturbances: &impulse, ..Default::default() };
//! let opts = SimOptions::new(1e-4, 5000, Integrator::RungeKutta(Method::Rk4));
//! let (mut open, mut closed) = (Recorder::default(), Recorder::default());
//! simulate(&plant, &[], &scenario, &opts, Control::Open, &mut open)?;
//! let control = Control::StateFeedback { modes: &[1], k: &imsc.k };
//! simulate(&plant, &[], &scenario, &opts, control, &mut closed)?;
//! let (rms_open, rms_closed) = (signal_stats(&open.y, 1e-4)?.rms, signal_stats(&closed.y, 1e-4)?.rms);
//! assert!((rms_closed / rms_open - 0.156).abs() < 0.005, "RMS ratio {}", rms_closed / rms_open);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Each main entry point has an example of its own: [`model::ModalModel::new`],
//! [`structures::simply_supported_beam`], [`io::read_model`],
//! [`io::read_uff`], [`plant::ModalPlant::new`],
//! [`design::ImscDesign::pole_placement`], [`design::lqr()`],
//! [`design::coupled_lqr`], [`design::place()`],
//! [`analysis::closed_loop::closed_loop`], [`analysis::plant_frf`],
//! [`analysis::peak_reductions`], [`sim::simulate`].
//!
//! ## Public surface
//!
//! Each module re-exports its main items at its root (`design::lqr`,
//! `design::care`, `analysis::plant_frf`, `sim::lsim`, `io::read_uff`);
//! the submodules stay public for their less common items. Numerical
//! building blocks (Schur and QZ forms and their reordering, balancing,
//! eigenbases) and tuning constants (tolerances, iteration caps,
//! thresholds) are crate-internal and not part of the semver surface.
//!
//! ## Module graph
//!
//! Layers, lowest first; a module uses only modules of lower layers (never
//! one above it) and no two modules import each other, down to files. The
//! table is the graph as the code has it: `tests/test_layers.py` reads the
//! imports from the source and fails when they and this table differ, when
//! a module imports one above it, or when any import cycle appears.
//! [`runtime`] is not a module of this crate but the `modal-runtime` crate
//! (the controller step, `no_std`, depending on nothing), re-exported; `sim`,
//! `design` and `export` use it.
//!
//! | module | uses | holds |
//! |---|---|---|
//! | `cancel` | (nothing) | [`cancel::Cancel`]: the flag long loops poll to stop early |
//! | `error` | (nothing) | [`error::ErrorKind`], [`error::Classify`], [`error::ArgumentError`] |
//! | `memory` | `error` | the memory limit every size is checked against before allocating |
//! | `linalg` | `error` | Schur/QZ, Lyapunov, balancing, `pinv`, eigenbases, random numbers |
//! | `model` | `error` | [`model::ModalModel`]: frequencies, damping, shapes at user node ids |
//! | `structures` | `error`, `memory`, `linalg`, `model` | analytic and FE beams |
//! | `io` | `error`, `model` | UFF, Nastran, CalculiX, NPZ, JSON, CSV readers |
//! | `plant` | `error`, `model` | the modal state space, actuators, sensors |
//! | `analysis` | `cancel`, `error`, `memory`, `linalg`, `plant` | closed loops, FRFs, metrics, filters, robustness |
//! | `sim` | `cancel`, `error`, `memory`, `linalg`, `model`, `plant`, `analysis` | integrators, signals, the closed-loop simulation, the HIL plant step |
//! | `design` | `error`, `linalg`, `model`, `plant`, `analysis`, `sim` | Riccati, pole placement, IMSC, LQR, observers, the discrete design, allocation, force-limited design |
//! | `export` | `design` | generated Rust and C controllers |
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "std")]
pub mod analysis;
pub mod cancel;
#[cfg(feature = "std")]
pub mod design;
#[cfg(feature = "std")]
pub mod error;
#[cfg(feature = "std")]
pub mod export;
#[cfg(feature = "std")]
pub mod io;
#[cfg(feature = "std")]
pub mod linalg;
#[cfg(feature = "std")]
pub mod memory;
#[cfg(feature = "std")]
pub mod model;
#[cfg(feature = "std")]
pub mod plant;
/// The controller step: the [`modal_runtime`] crate (`no_std`, no allocation),
/// re-exported so that `modal_core::runtime::*` paths keep working.
pub use modal_runtime as runtime;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod structures;
