//! Force-limited design: the most aggressive design of a family whose
//! simulated peak actuator force stays within a limit, by bisection on
//! simulated peaks (what the thesis does by trial, choosing R until the
//! force fits the actuator).
//!
//! The closed loop is simulated on the full plant (every modelled mode, so
//! control spillover is in) with true-state feedback u = -K x_c on the
//! controlled modes, under the given disturbance signals. The peak force is
//! max_k max_i |u_i(t_k)| (N). Bisection assumes the peak grows with
//! aggressiveness (smaller R, higher damping target), which holds for the
//! designs here on lightly damped structures; the result reports both ends
//! of the final interval, so a user sees the limit is bracketed.

use super::imsc::{Allocation, ImscDesign, ImscTarget};
use super::lqr::coupled_lqr;
use super::DesignError;
use crate::analysis::closed_loop::{closed_loop, ClosedLoopError};
use crate::error::{name_enum, ArgumentError};
use crate::plant::ModalPlant;
use crate::sim::{simulate, Control, Sample, Scenario, Signal, SimError, SimOptions, Sink};
use faer::Mat;

/// The design family and the range of its parameter searched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DesignFamily {
    /// Coupled LQR with the energy weighting, R = r I: search r in
    /// [r_min, r_max] (smaller is more aggressive), geometric bisection.
    Lqr {
        /// Most aggressive R tried (> 0).
        r_min: f64,
        /// Least aggressive R tried (> r_min).
        r_max: f64,
    },
    /// IMSC steady-state optimal control with one R for every mode.
    ImscOptimal {
        /// Most aggressive R tried (> 0).
        r_min: f64,
        /// Least aggressive R tried (> r_min).
        r_max: f64,
        /// How to accept an inexact modal allocation.
        allocation: Allocation,
    },
    /// IMSC pole placement to damping ratio zeta_d (same undamped
    /// frequency): search zeta_d in [zeta_min, zeta_max] (higher is more
    /// aggressive), arithmetic bisection.
    ImscDamping {
        /// Least aggressive damping target (in (0, 1)).
        zeta_min: f64,
        /// Most aggressive damping target (in (zeta_min, 1)).
        zeta_max: f64,
        /// How to accept an inexact modal allocation.
        allocation: Allocation,
    },
}

/// The name of a [`DesignFamily`]: "coupled-lqr" (also "lqr"),
/// "imsc-optimal", "imsc-pole-placement" (also "imsc-damping").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FamilyName {
    /// [`DesignFamily::Lqr`].
    Lqr,
    /// [`DesignFamily::ImscOptimal`].
    ImscOptimal,
    /// [`DesignFamily::ImscDamping`].
    ImscDamping,
}

name_enum!(FamilyName, "family", {
    ImscOptimal => "imsc-optimal",
    Lqr => "coupled-lqr" | "lqr",
    ImscDamping => "imsc-pole-placement" | "imsc-damping",
});

impl FamilyName {
    /// The family searching R in `r_range` = (r_min, r_max) (LQR, IMSC
    /// optimal) or the damping target in `zeta_range` = (zeta_min,
    /// zeta_max) (IMSC pole placement).
    pub fn family(self, r_range: (f64, f64), zeta_range: (f64, f64), allocation: Allocation) -> DesignFamily {
        match self {
            FamilyName::Lqr => DesignFamily::Lqr {
                r_min: r_range.0,
                r_max: r_range.1,
            },
            FamilyName::ImscOptimal => DesignFamily::ImscOptimal {
                r_min: r_range.0,
                r_max: r_range.1,
                allocation,
            },
            FamilyName::ImscDamping => DesignFamily::ImscDamping {
                zeta_min: zeta_range.0,
                zeta_max: zeta_range.1,
                allocation,
            },
        }
    }
}

/// The most integration steps a search may take over all its simulations
/// (1e9: minutes of CPU on a small plant); past it, the request is refused
/// instead of running for hours.
pub const MAX_SEARCH_STEPS: u128 = 1_000_000_000;

/// A force-limited design request.
#[derive(Clone, Copy, Debug)]
pub struct ForceLimitProblem<'a> {
    /// The full plant (every modelled mode).
    pub plant: &'a ModalPlant,
    /// Controlled modes (mode numbers).
    pub modes: &'a [u32],
    /// Peak force limit per actuator (N), > 0.
    pub limit_n: f64,
    /// One signal per plant disturbance (N): step, chirp, recorded ...
    pub disturbances: &'a [Signal],
    /// Time grid and integrator of the simulations (limits are ignored:
    /// the search is on the unsaturated force).
    pub sim: &'a SimOptions,
    /// The family and its parameter range.
    pub family: DesignFamily,
}

/// Stopping rule of the bisection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceLimitSettings {
    /// Stop when the bracket is narrower than this: relative for R
    /// (r_hi / r_lo - 1), absolute for the damping target.
    pub tolerance: f64,
    /// Upper limit of simulations.
    pub max_simulations: usize,
}

impl Default for ForceLimitSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-3,
            max_simulations: 80,
        }
    }
}

/// What is wrong with a force-limited design.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ForceLimitError {
    /// A parameter outside its range, named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// Even the least aggressive design exceeds the limit.
    #[error("even the least aggressive design ({parameter}) peaks at {peak_force_n} N, above the limit {limit_n} N")]
    Infeasible {
        /// Its parameter.
        parameter: f64,
        /// Its peak force (N).
        peak_force_n: f64,
        /// The limit (N).
        limit_n: f64,
    },
    /// A design of the family failed.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The closed-loop analysis failed.
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
}

impl crate::error::Classify for ForceLimitError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) | Self::Infeasible { .. } => ErrorKind::Input,
            Self::Design(e) => crate::error::Classify::kind(e),
            Self::Sim(e) => crate::error::Classify::kind(e),
            Self::ClosedLoop(e) => crate::error::Classify::kind(e),
        }
    }
}

/// The design found, with its metrics.
#[derive(Clone, Debug)]
pub struct ForceLimitSolution {
    /// The parameter of the design (R, or the damping target).
    pub parameter: f64,
    /// (n_actuators, 2 m_c) gain, u = -K x_c.
    pub k: Mat<f64>,
    /// Its simulated peak force (N), <= the limit.
    pub peak_force_n: f64,
    /// Its RMS force over the run, all actuators pooled (N).
    pub rms_force_n: f64,
    /// Its peak |y| over the sensors (sensor units; 0 without sensors).
    pub peak_output: f64,
    /// Largest real part of the closed-loop eigenvalues (1/s).
    pub max_real_part: f64,
    /// The more aggressive end of the final bracket (`None` when the most
    /// aggressive design of the range is within the limit) and its peak (N).
    pub exceeding: Option<(f64, f64)>,
    /// Simulations run.
    pub simulations: usize,
}

/// Peak and RMS of the forces and the peak sensor reading of a run.
#[derive(Default)]
struct Peaks {
    force: f64,
    force_sq: f64,
    count: usize,
    output: f64,
}

impl Sink for Peaks {
    fn record(&mut self, s: &Sample<'_>) {
        for u in s.u {
            self.force = self.force.max(u.abs());
            self.force_sq += u * u;
            self.count += 1;
        }
        for y in s.y {
            self.output = self.output.max(y.abs());
        }
    }
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> ForceLimitError {
    ArgumentError::out_of_range(name, value, expected).into()
}

impl ForceLimitProblem<'_> {
    /// The gain of the family at `parameter`.
    pub fn gain(&self, parameter: f64) -> Result<Mat<f64>, ForceLimitError> {
        let (ctrl, _) = self.plant.split(self.modes).map_err(DesignError::from)?;
        Ok(match self.family {
            DesignFamily::Lqr { .. } => coupled_lqr(&ctrl, &[parameter])?.gain,
            DesignFamily::ImscOptimal { allocation, .. } => ImscDesign::optimal(&ctrl, &[parameter], allocation)?.k,
            DesignFamily::ImscDamping { allocation, .. } => {
                ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(parameter)], allocation)?.k
            }
        })
    }

    fn run(&self, k: &Mat<f64>) -> Result<Peaks, ForceLimitError> {
        let mut options = self.sim.clone();
        options.limits = None;
        let mut peaks = Peaks::default();
        simulate(
            self.plant,
            &[],
            &Scenario {
                disturbances: self.disturbances,
                ..Default::default()
            },
            &options,
            Control::StateFeedback { modes: self.modes, k },
            &mut peaks,
        )?;
        Ok(peaks)
    }

    /// Simulated peak force (N) of the design at `parameter`.
    pub fn peak_force(&self, parameter: f64) -> Result<f64, ForceLimitError> {
        Ok(self.run(&self.gain(parameter)?)?.force)
    }

    /// Bisection for the most aggressive design within the limit.
    pub fn solve(&self, settings: &ForceLimitSettings) -> Result<ForceLimitSolution, ForceLimitError> {
        if !(self.limit_n.is_finite() && self.limit_n > 0.0) {
            return Err(invalid("limit_n", self.limit_n, "finite and > 0"));
        }
        if !(settings.tolerance.is_finite() && settings.tolerance > 0.0) {
            return Err(invalid("tolerance", settings.tolerance, "finite and > 0"));
        }
        let steps = (self.sim.n_steps as u128).saturating_mul(settings.max_simulations as u128);
        if steps > MAX_SEARCH_STEPS {
            let expected = format!(
                "at most {MAX_SEARCH_STEPS:.0e} steps over the search's up to {} simulations, i.e. <= {} steps each \
                 (shorten duration_s or lengthen dt_s)",
                settings.max_simulations,
                MAX_SEARCH_STEPS / (settings.max_simulations.max(1) as u128)
            );
            let value = format!("{} steps of dt_s", self.sim.n_steps);
            return Err(ArgumentError::out_of_range("duration_s", value, expected).into());
        }
        // (safe end, aggressive end, geometric?)
        let (safe, aggressive, geometric) = match self.family {
            DesignFamily::Lqr { r_min, r_max } | DesignFamily::ImscOptimal { r_min, r_max, .. } => {
                if !(r_min.is_finite() && r_min > 0.0) {
                    return Err(invalid("r_min", r_min, "finite and > 0"));
                }
                if !(r_max.is_finite() && r_max > r_min) {
                    return Err(invalid("r_max", r_max, "finite and > r_min"));
                }
                (r_max, r_min, true)
            }
            DesignFamily::ImscDamping { zeta_min, zeta_max, .. } => {
                if !(zeta_min > 0.0 && zeta_min < 1.0) {
                    return Err(invalid("zeta_min", zeta_min, "in (0, 1)"));
                }
                if !(zeta_max > zeta_min && zeta_max < 1.0) {
                    return Err(invalid("zeta_max", zeta_max, "in (zeta_min, 1)"));
                }
                (zeta_min, zeta_max, false)
            }
        };
        let sims = core::cell::Cell::new(0usize);
        let eval = |p: f64| -> Result<(Mat<f64>, Peaks), ForceLimitError> {
            sims.set(sims.get() + 1);
            let k = self.gain(p)?;
            let peaks = self.run(&k)?;
            Ok((k, peaks))
        };
        let (mut k_ok, mut peaks_ok) = eval(safe)?;
        if peaks_ok.force > self.limit_n {
            return Err(ForceLimitError::Infeasible {
                parameter: safe,
                peak_force_n: peaks_ok.force,
                limit_n: self.limit_n,
            });
        }
        let mut ok = safe;
        let (k_hi, peaks_hi) = eval(aggressive)?;
        let mut exceeding = None;
        if peaks_hi.force <= self.limit_n {
            (ok, k_ok, peaks_ok) = (aggressive, k_hi, peaks_hi);
        } else {
            let mut bad = (aggressive, peaks_hi.force);
            let width = |a: f64, b: f64| {
                if geometric {
                    a.max(b) / a.min(b) - 1.0
                } else {
                    (a - b).abs()
                }
            };
            while width(ok, bad.0) > settings.tolerance && sims.get() < settings.max_simulations {
                let mid = if geometric {
                    (ok * bad.0).sqrt()
                } else {
                    0.5 * (ok + bad.0)
                };
                let (k, peaks) = eval(mid)?;
                if peaks.force <= self.limit_n {
                    (ok, k_ok, peaks_ok) = (mid, k, peaks);
                } else {
                    bad = (mid, peaks.force);
                }
            }
            exceeding = Some(bad);
        }
        let cl = closed_loop(self.plant, self.modes, &k_ok, None)?;
        Ok(ForceLimitSolution {
            parameter: ok,
            peak_force_n: peaks_ok.force,
            rms_force_n: (peaks_ok.force_sq / peaks_ok.count.max(1) as f64).sqrt(),
            peak_output: peaks_ok.output,
            max_real_part: cl.max_real_part,
            k: k_ok,
            exceeding,
            simulations: sims.get(),
        })
    }
}
