//! modal-core: active vibration control of flexible structures in modal space.
//!
//! Data flows one way: modal data ([`structures`], readers) gives a
//! [`model::ModalModel`]; [`plant`] turns it, with actuators, disturbances and
//! sensors at (node, DOF), into the modal state space.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "std")]
pub mod linalg;
#[cfg(feature = "std")]
pub mod model;
#[cfg(feature = "std")]
pub mod plant;
#[cfg(feature = "std")]
pub mod structures;
#[cfg(feature = "std")]
pub mod io;
