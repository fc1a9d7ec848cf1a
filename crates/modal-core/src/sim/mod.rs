//! Time simulation: fixed-step Runge-Kutta solvers, exact discretisation,
//! input signals and the closed loop with spillover, driving the same
//! [`runtime`](crate::runtime) controller object that runs on the rig.

pub mod closed_loop_sim;
pub mod discretize;
pub mod eigen;
pub mod integrators;
pub mod lsim;
pub(crate) mod modal;
pub mod prefilter;
pub mod request;
pub mod signals;

pub use closed_loop_sim::{
    simulate, Control, Integrator, NullSink, OutputRow, Recorder, Sample, Scenario, SimOptions, Sink,
};
pub use discretize::{foh, zoh, Foh};
pub use eigen::{simulate_outputs, simulate_outputs_into, Channels, EigenStepper, SignalGrid};
pub use integrators::{Method, OdeSystem, RungeKutta, Tableau};
pub use lsim::{lsim, LsimMethod, Lti};
pub use prefilter::PrefilteredController;
pub use request::{Controller, Length, RunRequest};
pub use signals::{ChirpKind, Noise, Signal};

/// What is wrong with a simulation request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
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
    /// The continuous loop could not be formed.
    #[error(transparent)]
    ClosedLoop(#[from] crate::analysis::closed_loop::ClosedLoopError),
    /// The loop has no usable eigenvector basis for the exact stepper.
    #[error("the loop: {0}; use a Runge-Kutta integrator")]
    Eigenbasis(#[from] crate::linalg::EigenbasisError),
    /// The exact discretisation of `lsim` failed.
    #[error("discretisation failed: {0}")]
    Linalg(#[from] crate::linalg::LinalgError),
}

impl crate::error::Classify for SimError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) | Self::Unsupported { .. } => ErrorKind::Input,
            Self::Plant(e) => e.kind(),
            Self::ClosedLoop(e) => e.kind(),
            Self::Eigenbasis(e) => e.kind(),
            Self::Linalg(e) => e.kind(),
        }
    }
}
