//! Robustness of a designed loop to model error: how far the real structure
//! may be from the model before the loop goes unstable, and how much
//! vibration reduction is left.
//!
//! The controller (gain, observer, prefilter) is kept as designed on the
//! nominal model; the structure it runs on changes ([`Uncertainty`]:
//! frequencies, damping, mode shapes at actuators and sensors, actuator and
//! sensor gains, an actuator delay, and modes the design left out).
//!
//! - [`RobustProblem::margins`]: the smallest uniform frequency scaling
//!   below and above 1 that destabilises the loop, the same per mode, the
//!   delay margin (s), the gain margin of each actuator loop and the
//!   multiloop disk margin at the actuator inputs (as MATLAB's
//!   `diskmargin`, balanced disks: skew 0).
//! - [`RobustProblem::monte_carlo`]: N sampled structures (counter-based,
//!   seeded; parallel threads; the same bits for any split), each with its
//!   stability, largest closed-loop real part and dB reduction at each
//!   controlled resonance; the probability of instability with a 95 %
//!   Wilson interval, percentiles, and the worst sample's seed.
//! - [`RobustProblem::worst_case`]: a reproducible pattern search over the
//!   uncertainty box for the largest closed-loop real part, started from a
//!   given (sampled worst) perturbation.
//!
//! # Which test to trust
//!
//! Stability without delay is decided on the eigenvalues of the assembled
//! closed loop (exactly balanced, as
//! [`closed_loop`](crate::analysis::closed_loop::closed_loop) does): a loop
//! is unstable when its largest real part is >= 0. With a delay tau the
//! loop is stable when the delay-free loop is stable and tau is below the
//! delay margin, found from the frequency response (an exact criterion
//! for a pure delay: the loop first loses stability where an eigenvalue of
//! L(jw) e^{-jw tau} reaches 1). Frequency-domain margins use a grid that
//! resolves every open- and closed-loop pole (points at fractions of each
//! pole's half-power width around its damped frequency, plus 60 points per
//! decade) and refine each crossing by bisection to 1e-12 relative; a
//! crossing pair narrower than the grid spacing near a pole can be missed.
//! The frequency-shift search steps in log(scale) by at most 2e-3 (at
//! least 1e-6, smaller where the largest real part nears 0) and bisects
//! the sign change to 1e-12 relative; an instability window narrower than
//! the step is missed.
//!
//! With a sampled loop ([`RobustProblem::with_sampled`], the runtime's
//! discrete observer controller at Ts on the exactly discretised
//! structure), a delay is exact in whole and fractional samples (module
//! `sampled`): a sample is stable when that loop's spectral radius is
//! below 1, and its delay margin is searched on a grid of Ts / 2 and
//! bisected.

mod loops;
mod margins;
mod modal_form;
mod montecarlo;
mod roots;
mod sampled;
mod serial;
pub mod uncertainty;

pub use loops::{LoopAt, LoopController, PlantParameters};
pub use margins::{DiskMargin, GainMargin, Margins, SampledMargins, ShiftMargin};
pub use montecarlo::{MonteCarlo, Percentiles, Sample, WorstCase};
pub use sampled::SampledController;
pub use uncertainty::{
    sample_seed, Distribution, DistributionKind, Param, Perturbation, Uncertainty, UncertaintyError,
};

use crate::error::ArgumentError;
use crate::plant::ModalPlant;
use faer::Mat;

/// What went wrong in a robustness analysis.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobustError {
    /// A bad argument (shape, non-finite, unknown mode, option out of range), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// A request that does not fit the plant (residual plant, reductions,
    /// a prefilter without an observer).
    #[error("{0}")]
    Input(String),
    /// A bad uncertainty description.
    #[error(transparent)]
    Uncertainty(#[from] UncertaintyError),
    /// An eigenvalue computation failed.
    #[error("the {0} computation failed")]
    NoConvergence(&'static str),
    /// A serialised problem that cannot be read back.
    #[error("robustness problem data: {0}")]
    Data(String),
}

impl crate::error::Classify for RobustError {
    fn kind(&self) -> crate::error::ErrorKind {
        match self {
            RobustError::Argument(_) | RobustError::Input(_) | RobustError::Uncertainty(_) | RobustError::Data(_) => {
                crate::error::ErrorKind::Input
            }
            RobustError::NoConvergence(_) => crate::error::ErrorKind::Computation,
        }
    }
}

/// Settings of a robustness analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustOptions {
    /// Frequency scalings searched for the shift margins: (low, high), with
    /// 0 < low < 1 < high.
    pub shift_range: (f64, f64),
    /// Disturbance (input index) of the reductions.
    pub disturbance: usize,
    /// Sensor (output index) of the reductions.
    pub sensor: usize,
    /// Half-width of the band around each resonance for the reductions,
    /// relative to its frequency (clipped at the geometric means with the
    /// neighbouring modes), as [`PeakSearch`](crate::analysis::metrics::PeakSearch).
    pub peak_band: f64,
    /// Whether each sample computes its dB reductions (the costlier part).
    pub reductions: bool,
    /// Worker threads for the samples (0: as many as the machine has).
    pub threads: usize,
    /// Largest number of closed-loop evaluations of the worst-case search.
    pub worst_case_evaluations: usize,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            shift_range: (0.5, 2.0),
            disturbance: 0,
            sensor: 0,
            peak_band: 0.1,
            reductions: true,
            threads: 0,
            worst_case_evaluations: 20_000,
        }
    }
}

/// A designed loop and the model error it must survive.
#[derive(Clone, Debug)]
pub struct RobustProblem {
    nominal: PlantParameters,
    /// Nominal closed-loop roots, the start of the fast path.
    roots: roots::NominalRoots,
    controller: LoopController,
    positions: Vec<usize>,
    controlled: Vec<u32>,
    uncertainty: Uncertainty,
    options: RobustOptions,
    /// The sampled loop, when the analysis is of the runtime controller.
    sampled: Option<SampledController>,
}

impl RobustProblem {
    /// The loop of `controller` on `plant` (plus the modes of `residual`
    /// that `plant` lacks), with `controlled` the modes whose resonance
    /// reductions are reported.
    pub fn new(
        plant: &ModalPlant,
        residual: Option<&ModalPlant>,
        controller: LoopController,
        controlled: &[u32],
        uncertainty: Uncertainty,
        options: RobustOptions,
    ) -> Result<Self, RobustError> {
        uncertainty.validate()?;
        let nominal = PlantParameters::new(plant, residual)?;
        Self::from_parts(nominal, controller, controlled.to_vec(), uncertainty, options)
    }

    pub(crate) fn from_parts(
        nominal: PlantParameters,
        controller: LoopController,
        controlled: Vec<u32>,
        uncertainty: Uncertainty,
        options: RobustOptions,
    ) -> Result<Self, RobustError> {
        let positions = controller.positions(&nominal)?;
        for m in &controlled {
            if !nominal.mode_numbers.contains(m) {
                return Err(ArgumentError::unknown("controlled", m, "a mode number of the plant").into());
            }
        }
        let (lo, hi) = options.shift_range;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < 1.0 && hi > 1.0) {
            return Err(
                ArgumentError::out_of_range("shift_range", format!("({lo}, {hi})"), "0 < low < 1 < high").into(),
            );
        }
        if options.reductions && (options.disturbance >= nominal.nw || options.sensor >= nominal.ns) {
            return Err(RobustError::Input(format!(
                "the reductions need disturbance {} and sensor {}: the plant has {} disturbances and {} sensors",
                options.disturbance, options.sensor, nominal.nw, nominal.ns
            )));
        }
        if !(options.peak_band.is_finite() && options.peak_band > 0.0 && options.peak_band < 1.0) {
            return Err(ArgumentError::out_of_range("peak_band", options.peak_band, "in (0, 1)").into());
        }
        let a = {
            let mut a = Mat::zeros(0, 0);
            controller.closed_matrix(&nominal, &positions, &mut a);
            a
        };
        let eig =
            crate::linalg::eig::eigenvalues(a.as_ref()).ok_or(RobustError::NoConvergence("closed-loop eigenvalue"))?;
        Ok(Self {
            roots: roots::NominalRoots::new(&eig, &nominal),
            nominal,
            controller,
            positions,
            controlled,
            uncertainty,
            options,
            sampled: None,
        })
    }

    /// The nominal structure (with the residual modes).
    pub fn nominal(&self) -> &PlantParameters {
        &self.nominal
    }

    /// The controller.
    pub fn controller(&self) -> &LoopController {
        &self.controller
    }

    /// The uncertainty.
    pub fn uncertainty(&self) -> &Uncertainty {
        &self.uncertainty
    }

    /// The options.
    pub fn options(&self) -> &RobustOptions {
        &self.options
    }

    /// The modes whose reductions are reported.
    pub fn controlled(&self) -> &[u32] {
        &self.controlled
    }

    /// The same problem with the sampled loop of `controller` (the runtime's
    /// discrete observer controller): every sample's verdict (with its
    /// delay, exact) and the margins' `sampled` figures are the sampled
    /// loop's; the continuous loop's margins stay as they are.
    pub fn with_sampled(mut self, controller: SampledController) -> Result<Self, RobustError> {
        let (na, ns) = (controller.k.nrows(), controller.l.ncols());
        if (na, ns) != (self.nominal.na, self.nominal.ns) {
            return Err(RobustError::Input(format!(
                "sampled controller: {na} actuators and {ns} sensors, the plant has {} and {}",
                self.nominal.na, self.nominal.ns
            )));
        }
        self.sampled = Some(controller);
        Ok(self)
    }

    /// The sampled controller, if any.
    pub fn sampled(&self) -> Option<&SampledController> {
        self.sampled.as_ref()
    }

    /// The structure with the errors `p`.
    pub fn perturbed(&self, p: &Perturbation) -> PlantParameters {
        let mut out = self.nominal.clone();
        self.nominal.perturb_into(p, &mut out);
        out
    }

    /// A perturbation with no error, sized for this problem.
    pub fn nominal_perturbation(&self) -> Perturbation {
        Perturbation::nominal(self.nominal.n_modes(), self.nominal.na, self.nominal.ns)
    }

    /// The perturbation of sample seed `seed` ([`sample_seed`]).
    pub fn sample_perturbation(&self, seed: u64) -> Perturbation {
        let mut p = self.nominal_perturbation();
        self.uncertainty.sample_into(seed, &mut p);
        p
    }

    /// The closed-loop state matrix on the structure `p`.
    pub fn closed_matrix(&self, p: &PlantParameters) -> Mat<f64> {
        let mut a = Mat::zeros(0, 0);
        self.controller.closed_matrix(p, &self.positions, &mut a);
        a
    }

    /// Every closed-loop eigenvalue on the structure `p` (1/s).
    pub fn eigenvalues(&self, p: &PlantParameters) -> Result<Vec<faer::c64>, RobustError> {
        crate::linalg::eig::eigenvalues(self.closed_matrix(p).as_ref())
            .ok_or(RobustError::NoConvergence("closed-loop eigenvalue"))
    }
}
