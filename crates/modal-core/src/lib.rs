//! modal-core: active vibration control of flexible structures in modal space.
//!
//! Data flows one way: modal data ([`structures`], readers) gives a
//! [`model::ModalModel`]; [`plant`] turns it, with actuators, disturbances and
//! sensors at (node, DOF), into the modal state space; [`design`] finds
//! gains; [`sim`] simulates the closed loop with spillover; [`runtime`] is
//! the `no_std` controller that runs on the rig, and [`export`] writes it
//! out as Rust or C source.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "std")]
pub mod analysis;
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
pub mod model;
#[cfg(feature = "std")]
pub mod plant;
pub mod runtime;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod structures;
