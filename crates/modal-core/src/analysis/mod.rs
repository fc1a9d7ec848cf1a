pub mod closed_loop;
pub mod filters;
pub mod frf;
pub mod gramian;
pub mod kalman;
pub mod metrics;
pub mod robust;
pub mod spectral;

pub use closed_loop::{closed_loop, ClosedLoop, ClosedLoopError, ClosedLoopPole};
pub use filters::{
    butter_lowpass_analog, butter_lowpass_sos, closed_loop_filtered, AnalogFilter, Band, BandKind, Butterworth,
};
pub use frf::{closed_loop_frf, plant_frf, Frf, FrfError, LoopFrf, PlantInput, ResolventMethod, StateSpaceFrf};
pub use gramian::{dgram, gram, modal_controllability, modal_observability, GramKind};
pub use kalman::{ctrb, kalman_rank, obsv, pbh_controllable_modes, pbh_observable_modes, AnalysisError, PbhMode};
pub use metrics::{
    log_decrement, peak_reductions, prony_damping, settling_time, signal_stats, DampingEstimate, MetricsError,
    ModePeak, PeakSearch, SettlingReference, SignalStats, Verdict,
};
pub use robust::{Margins, MonteCarlo, RobustError, RobustOptions, RobustProblem, Uncertainty};
pub use spectral::{
    amplitude_spectrum, h1_estimate, AmplitudeSpectrum, Detrend, FrfEstimate, SpectralError, WelchOptions, Window,
};
