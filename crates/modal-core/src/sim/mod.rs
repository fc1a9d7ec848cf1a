//! Time simulation: fixed-step Runge-Kutta solvers, exact discretisation,
//! input signals and the closed loop with spillover, driving the same
//! [`runtime`](crate::runtime) controller object that runs on the rig.

pub mod closed_loop_sim;
pub mod discretize;
pub mod eigen;
pub mod hil;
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
pub use hil::{hil_plant, HilMethod};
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
    /// An explicit solver past its stability limit on a decaying pole.
    #[error(transparent)]
    StepTooLarge(Box<StepLimit>),
    /// The record holds NaN or infinity although every argument was
    /// finite: the loop grew until it overflowed.
    #[error(
        "the simulation overflowed at t = {t_s} s ({channel} is {value}): the loop grows faster than f64 can follow"
    )]
    Overflow {
        /// First time with a non-finite sample (s).
        t_s: f64,
        /// Which channel, e.g. `"sensor \"s1\""`.
        channel: String,
        /// The value, as text (`"NaN"`, `"inf"`).
        value: String,
    },
    /// The exact discretisation of `lsim` failed.
    #[error("discretisation failed: {0}")]
    Linalg(#[from] crate::linalg::LinalgError),
}

/// Why a Runge-Kutta step is refused: the pole it would amplify, and the
/// step that works ([`Method::check_step`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "`dt_s` = {dt_s} s is past the stability limit of {solver} for the pole {pole_re:.4} +/- {pole_im:.4}i 1/s \
     ({hz:.4} Hz): each step multiplies it by {amplification:.4} where the true response does not grow, so the \
     result would grow and overflow; {solver} needs dt_s < {max_dt_s:.4e} s for every pole, or use {alternative}",
    hz = (pole_re * pole_re + pole_im * pole_im).sqrt() / (2.0 * std::f64::consts::PI)
)]
pub struct StepLimit {
    /// The solver's name.
    pub solver: String,
    /// The step asked for (s).
    pub dt_s: f64,
    /// Real part of the pole (1/s).
    pub pole_re: f64,
    /// |imaginary part| of the pole (1/s).
    pub pole_im: f64,
    /// |R(pole dt_s)| > 1.
    pub amplification: f64,
    /// A step below which every decaying pole is damped (s).
    pub max_dt_s: f64,
    /// What would work instead, in words.
    pub alternative: String,
}

impl crate::error::Classify for SimError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) | Self::Unsupported { .. } | Self::StepTooLarge(_) => ErrorKind::Input,
            Self::Overflow { .. } => ErrorKind::Computation,
            Self::Plant(e) => e.kind(),
            Self::ClosedLoop(e) => e.kind(),
            Self::Eigenbasis(e) => e.kind(),
            Self::Linalg(e) => e.kind(),
        }
    }
}
