//! Time simulation: fixed-step Runge-Kutta solvers, exact discretisation,
//! input signals and the closed loop with spillover, driving the same
//! [`runtime`](crate::runtime) controller object that runs on the rig.

pub mod closed_loop_sim;
pub mod discretize;
pub mod eigen;
pub mod integrators;
pub mod lsim;
pub mod modal;
pub mod prefilter;
pub mod request;
pub mod signals;

pub use closed_loop_sim::{
    simulate, Control, Integrator, NullSink, OutputRow, Recorder, Sample, Scenario, SimOptions, Sink,
};
pub use eigen::{simulate_outputs, simulate_outputs_into, Channels, EigenStepper, SignalGrid};
pub use integrators::{Method, OdeSystem, RungeKutta, Tableau};
pub use request::{Controller, Length, RunRequest};
pub use signals::{ChirpKind, Noise, Signal};

/// What is wrong with a simulation request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A matrix or list of the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// What was given.
        what: &'static str,
        /// What was expected.
        expected: String,
        /// What came.
        got: String,
    },
    /// An invalid parameter.
    #[error("{0}")]
    Invalid(String),
    /// A bad argument, named.
    #[error(transparent)]
    Argument(#[from] crate::error::ArgumentError),
    /// An argument that cannot go with the rest of the request.
    #[error("`{arg}`: {reason}")]
    Unsupported {
        /// The argument.
        arg: crate::error::ArgName,
        /// Why, in words.
        reason: String,
    },
    /// A mode list that does not fit the plant.
    #[error(transparent)]
    Plant(#[from] crate::plant::PlantError),
}

impl crate::error::Classify for SimError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Plant(e) => crate::error::Classify::kind(e),
            Self::Shape { .. } | Self::Invalid(_) | Self::Argument(_) | Self::Unsupported { .. } => ErrorKind::Input,
        }
    }
}
