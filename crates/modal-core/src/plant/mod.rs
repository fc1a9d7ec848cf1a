//! From a modal model plus actuators, disturbances and sensors at
//! (node, DOF) to the modal state space.

pub mod gain;
pub mod modal_plant;
pub mod pattern;
pub mod transition;

pub use gain::widen_gain;
pub use modal_plant::{ModalPlant, PlantError, PlantSpec, StateSpaceMatrices};
pub use pattern::{LoadPattern, PatternEntry, Quantity, Sensor};
pub use transition::ModeTransition;
