//! modal-core: active vibration control of flexible structures in modal space.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "std")]
pub mod design;
#[cfg(feature = "std")]
pub mod linalg;
