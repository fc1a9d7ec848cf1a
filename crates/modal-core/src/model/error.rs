//! Errors of modal-model construction and lookup.

use super::Dof;

/// What is wrong with modal data, naming the offending mode, node or DOF.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A model needs at least one mode, node and DOF label.
    #[error("{what} is empty: a modal model needs at least one")]
    Empty {
        /// Which collection is empty ("modes", "node ids", "dofs").
        what: &'static str,
    },
    /// NaN or infinity in an input array.
    #[error("{what} has a non-finite value ({value}) at {location}")]
    NonFinite {
        /// Which input ("frequencies_hz", "damping", "shapes", "coordinates").
        what: &'static str,
        /// Where, in the user's terms (mode number, node id, DOF).
        location: String,
        /// The offending value.
        value: f64,
    },
    /// A natural frequency below zero.
    #[error("mode {mode} has a negative natural frequency ({value_hz} Hz)")]
    NegativeFrequency {
        /// Mode number.
        mode: u32,
        /// The frequency in Hz.
        value_hz: f64,
    },
    /// A damping ratio outside [0, 1).
    #[error("mode {mode} has damping ratio {value}, outside [0, 1)")]
    DampingOutOfRange {
        /// Mode number.
        mode: u32,
        /// The damping ratio.
        value: f64,
    },
    /// The same node id twice.
    #[error("node id {node} appears more than once")]
    DuplicateNode {
        /// The repeated node id.
        node: u64,
    },
    /// The same DOF label twice in the DOF list.
    #[error("DOF {dof} appears more than once in the DOF list")]
    DuplicateDof {
        /// The repeated label.
        dof: Dof,
    },
    /// The same mode number twice.
    #[error("mode {mode} appears more than once")]
    DuplicateMode {
        /// The repeated mode number.
        mode: u32,
    },
    /// Array dimensions that disagree with each other.
    #[error("{what} has length {got}, expected {expected}")]
    ShapeMismatch {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A node id the model does not have.
    #[error("unknown node {node}: the model has no node with this id")]
    UnknownNode {
        /// The node id asked for.
        node: u64,
    },
    /// A DOF the model does not carry.
    #[error("unknown DOF {dof} at node {node}: the model carries only {available}")]
    UnknownDof {
        /// The node id.
        node: u64,
        /// The DOF asked for.
        dof: Dof,
        /// The DOF labels the model carries, comma-separated.
        available: String,
    },
    /// A mode number the model does not have.
    #[error("unknown mode {mode}: the model has modes {available}")]
    UnknownMode {
        /// The mode number asked for.
        mode: u32,
        /// The mode numbers present, as a short list.
        available: String,
    },
}

impl crate::error::Classify for ModelError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        ErrorKind::Input
    }
}
