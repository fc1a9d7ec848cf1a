//! Errors of modal-model construction and lookup.

use super::Dof;
use crate::error::ArgumentError;

/// What is wrong with modal data, naming the offending mode, node or DOF.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A bad argument, named: a non-finite value, a negative frequency,
    /// damping outside [0, 1), arrays whose lengths disagree, an unknown
    /// node, DOF or mode.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// A model needs at least one mode, node and DOF label.
    #[error("{what} is empty: a modal model needs at least one")]
    Empty {
        /// Which collection is empty ("modes", "node ids", "dofs").
        what: &'static str,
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
}

impl crate::error::Classify for ModelError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_)
            | Self::Empty { .. }
            | Self::DuplicateNode { .. }
            | Self::DuplicateDof { .. }
            | Self::DuplicateMode { .. } => ErrorKind::Input,
        }
    }
}
