//! How far the real structure may be from the model: bounds (for margins
//! and the worst case) and distributions (for sampling) of each kind of
//! model error, and one drawn or chosen set of errors, a [`Perturbation`].
//!
//! Every error is relative (dimensionless) except the delay (s):
//!
//! | field | acts on | one value per |
//! |---|---|---|
//! | `frequency` | omega_r -> omega_r (1 + e) | mode |
//! | `damping` | zeta_r -> zeta_r (1 + e) | mode |
//! | `actuator_shape` | Phi_a[r, j] -> Phi_a[r, j] (1 + e) | (mode, actuator) |
//! | `sensor_shape` | phi_s[i, r] -> phi_s[i, r] (1 + e) | (sensor, mode) |
//! | `actuator_gain` | force of actuator j -> (1 + e) u_j | actuator |
//! | `sensor_gain` | reading of sensor i -> (1 + e) y_i | sensor |
//! | `delay_s` | u(t) -> u(t - tau), tau = \|e\| (s) | loop (one for all actuators) |
//!
//! Sampling is counter-based (SplitMix64): sample `i` of seed
//! `s` has its own stream, keyed by [`sample_seed`]`(s, i)`, and draws its
//! values in the table's order. The same (seed, index) gives the same
//! perturbation whatever the thread count or the split over processes.

use crate::error::name_enum;
use crate::linalg::random::{mix64, SplitMix64};

/// How one kind of error is distributed within its bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// Uniform on [-bound, bound] (the delay: on [0, bound]).
    Uniform,
    /// Normal with standard deviation `sigma`, truncated to [-bound, bound]
    /// (the delay: the absolute value of such a deviate).
    Normal {
        /// Standard deviation (same unit as the bound).
        sigma: f64,
    },
}

/// The name of a [`Distribution`], as the front ends write it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DistributionKind {
    /// [`Distribution::Uniform`].
    #[default]
    Uniform,
    /// [`Distribution::Normal`] (needs a sigma).
    Normal,
}

name_enum!(DistributionKind, "distribution", {
    Uniform => "uniform",
    Normal => "normal",
});

impl Distribution {
    /// Its name.
    pub fn kind(&self) -> DistributionKind {
        match self {
            Distribution::Uniform => DistributionKind::Uniform,
            Distribution::Normal { .. } => DistributionKind::Normal,
        }
    }
}

/// One kind of error: its bound and its distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Largest |error| (relative, or s for the delay), finite and >= 0;
    /// 0 switches the kind off.
    pub bound: f64,
    /// Distribution for sampling.
    pub distribution: Distribution,
}

impl Param {
    /// No error of this kind.
    pub const NONE: Param = Param {
        bound: 0.0,
        distribution: Distribution::Uniform,
    };

    /// Uniform on [-bound, bound].
    pub fn uniform(bound: f64) -> Self {
        Self {
            bound,
            distribution: Distribution::Uniform,
        }
    }

    /// Normal with standard deviation `sigma` truncated at +-`bound`.
    pub fn normal(sigma: f64, bound: f64) -> Self {
        Self {
            bound,
            distribution: Distribution::Normal { sigma },
        }
    }

    /// Whether the kind is switched on.
    pub fn is_active(&self) -> bool {
        self.bound > 0.0
    }

    /// The value of the error at the uniform deviate `u` in [0, 1): the
    /// inverse CDF of the distribution on [-bound, bound].
    pub fn at(&self, u: f64) -> f64 {
        if self.bound == 0.0 {
            return 0.0;
        }
        match self.distribution {
            Distribution::Uniform => self.bound * (2.0 * u - 1.0),
            Distribution::Normal { sigma } => {
                let t = self.bound / sigma;
                let (lo, hi) = (normal_cdf(-t), normal_cdf(t));
                // Keep p strictly inside (lo, hi) so the inverse is finite.
                let p = lo + (hi - lo) * u.clamp(1e-300, 1.0 - f64::EPSILON);
                (sigma * normal_quantile(p)).clamp(-self.bound, self.bound)
            }
        }
    }

    fn check(&self, name: &'static str) -> Result<(), UncertaintyError> {
        let bad = |why| UncertaintyError { name, why };
        if !(self.bound.is_finite() && self.bound >= 0.0) {
            return Err(bad(format!(
                "bound = {} is invalid: expected finite and >= 0",
                self.bound
            )));
        }
        if let Distribution::Normal { sigma } = self.distribution {
            if !(sigma.is_finite() && sigma > 0.0) {
                return Err(bad(format!("sigma = {sigma} is invalid: expected finite and > 0")));
            }
        }
        if name != "delay_s" && self.bound >= 1.0 {
            return Err(bad(format!(
                "bound = {} is invalid: a relative error must stay below 1 (100 %) so that no frequency, damping, shape or gain changes sign",
                self.bound
            )));
        }
        Ok(())
    }
}

/// A bound or distribution that cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("uncertainty {name}: {why}")]
pub struct UncertaintyError {
    /// The field ("frequency", "damping", ...).
    pub name: &'static str,
    /// What is wrong.
    pub why: String,
}

impl crate::error::Classify for UncertaintyError {
    fn kind(&self) -> crate::error::ErrorKind {
        crate::error::ErrorKind::Input
    }
}

/// The model error of a structure, kind by kind (module docs). Modes
/// that the design left out are added through
/// [`RobustProblem::new`](super::RobustProblem::new)'s residual plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uncertainty {
    /// Relative natural-frequency error, per mode.
    pub frequency: Param,
    /// Relative damping-ratio error, per mode.
    pub damping: Param,
    /// Relative mode-shape error at each actuator, per (mode, actuator).
    pub actuator_shape: Param,
    /// Relative mode-shape error at each sensor, per (sensor, mode).
    pub sensor_shape: Param,
    /// Relative gain error of each actuator.
    pub actuator_gain: Param,
    /// Relative gain error of each sensor.
    pub sensor_gain: Param,
    /// Pure delay on the actuator path (s).
    pub delay_s: Param,
}

impl Default for Uncertainty {
    /// No error at all: every sample is the nominal structure.
    fn default() -> Self {
        Self {
            frequency: Param::NONE,
            damping: Param::NONE,
            actuator_shape: Param::NONE,
            sensor_shape: Param::NONE,
            actuator_gain: Param::NONE,
            sensor_gain: Param::NONE,
            delay_s: Param::NONE,
        }
    }
}

/// The names of the fields, in sampling order.
pub const FIELDS: [&str; 7] = [
    "frequency",
    "damping",
    "actuator_shape",
    "sensor_shape",
    "actuator_gain",
    "sensor_gain",
    "delay_s",
];

impl Uncertainty {
    /// The fields in sampling order ([`FIELDS`]).
    pub fn params(&self) -> [Param; 7] {
        [
            self.frequency,
            self.damping,
            self.actuator_shape,
            self.sensor_shape,
            self.actuator_gain,
            self.sensor_gain,
            self.delay_s,
        ]
    }

    /// Checks every bound and distribution.
    pub fn validate(&self) -> Result<(), UncertaintyError> {
        for (p, name) in self.params().iter().zip(FIELDS) {
            p.check(name)?;
        }
        Ok(())
    }

    /// Whether any kind is switched on.
    pub fn is_active(&self) -> bool {
        self.params().iter().any(Param::is_active)
    }

    /// The perturbation of sample seed `seed` ([`sample_seed`]) for a plant
    /// of `m` modes, `na` actuators and `ns` sensors.
    pub fn sample(&self, seed: u64, m: usize, na: usize, ns: usize) -> Perturbation {
        let mut p = Perturbation::nominal(m, na, ns);
        self.sample_into(seed, &mut p);
        p
    }

    /// [`sample`](Self::sample) into an existing perturbation of the right
    /// sizes (no allocation).
    pub fn sample_into(&self, seed: u64, p: &mut Perturbation) {
        let mut g = SplitMix64::new(seed);
        let mut fill = |param: &Param, v: &mut [f64]| {
            for x in v {
                *x = param.at(g.uniform());
            }
        };
        fill(&self.frequency, &mut p.frequency);
        fill(&self.damping, &mut p.damping);
        fill(&self.actuator_shape, &mut p.actuator_shape);
        fill(&self.sensor_shape, &mut p.sensor_shape);
        fill(&self.actuator_gain, &mut p.actuator_gain);
        fill(&self.sensor_gain, &mut p.sensor_gain);
        let mut d = [0.0];
        fill(&self.delay_s, &mut d);
        p.delay_s = d[0].abs();
    }
}

/// The seed of sample `index` of a Monte-Carlo run with seed `seed`.
pub fn sample_seed(seed: u64, index: u64) -> u64 {
    mix64(seed ^ mix64(index.wrapping_add(0x5851_f42d_4c95_7f2d)))
}

/// One structure's errors (relative, dimensionless; the delay in s), laid
/// out like the plant: `m` modes, `na` actuators, `ns` sensors.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbation {
    /// Per mode, in plant state order (m).
    pub frequency: Vec<f64>,
    /// Per mode (m).
    pub damping: Vec<f64>,
    /// Per (mode, actuator), row-major (m x na).
    pub actuator_shape: Vec<f64>,
    /// Per (sensor, mode), row-major (ns x m).
    pub sensor_shape: Vec<f64>,
    /// Per actuator (na).
    pub actuator_gain: Vec<f64>,
    /// Per sensor (ns).
    pub sensor_gain: Vec<f64>,
    /// Actuator delay (s), >= 0.
    pub delay_s: f64,
}

impl Perturbation {
    /// No error: the nominal structure.
    pub fn nominal(m: usize, na: usize, ns: usize) -> Self {
        Self {
            frequency: vec![0.0; m],
            damping: vec![0.0; m],
            actuator_shape: vec![0.0; m * na],
            sensor_shape: vec![0.0; ns * m],
            actuator_gain: vec![0.0; na],
            sensor_gain: vec![0.0; ns],
            delay_s: 0.0,
        }
    }

    /// Every error but the delay as one vector, in [`FIELDS`] order.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.len());
        for part in self.parts() {
            v.extend_from_slice(part);
        }
        v
    }

    /// Number of errors but the delay.
    pub fn len(&self) -> usize {
        self.parts().iter().map(|p| p.len()).sum()
    }

    /// Whether there is no error to vary (a plant without modes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn parts(&self) -> [&[f64]; 6] {
        [
            &self.frequency,
            &self.damping,
            &self.actuator_shape,
            &self.sensor_shape,
            &self.actuator_gain,
            &self.sensor_gain,
        ]
    }

    /// Sets the errors from a vector laid out like [`to_vec`](Self::to_vec).
    pub fn set_from(&mut self, v: &[f64]) {
        let mut k = 0;
        for part in [
            &mut self.frequency,
            &mut self.damping,
            &mut self.actuator_shape,
            &mut self.sensor_shape,
            &mut self.actuator_gain,
            &mut self.sensor_gain,
        ] {
            for x in part.iter_mut() {
                *x = v[k];
                k += 1;
            }
        }
    }

    /// The bound of every entry of [`to_vec`](Self::to_vec) under `u`.
    pub fn bounds(&self, u: &Uncertainty) -> Vec<f64> {
        let params = u.params();
        let mut v = Vec::with_capacity(self.len());
        for (part, p) in self.parts().iter().zip(params) {
            v.extend(std::iter::repeat_n(p.bound, part.len()));
        }
        v
    }
}

/// Standard normal CDF, Phi(x) = erfc(-x / sqrt 2) / 2.
pub(crate) fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / core::f64::consts::SQRT_2)
}

/// Standard normal quantile Phi^-1(p), p in (0, 1): Acklam's rational
/// approximation (relative error 1.2e-9) refined by one Halley step on
/// [`normal_cdf`] (to a few ulp).
pub(crate) fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - P_LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // One Halley step: e = Phi(x) - p, u = e sqrt(2 pi) exp(x^2 / 2).
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * core::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_inverts_the_cdf() {
        // Reference values of Phi^-1 (scipy.stats.norm.ppf).
        for (p, x) in [
            (0.5, 0.0),
            (0.975, 1.959963984540054),
            (0.01, -2.3263478740408408),
            (1e-10, -6.361340902404056),
            (0.8413447460685429, 1.0),
        ] {
            let got = normal_quantile(p);
            assert!((got - x).abs() <= 1e-13 * (1.0 + x.abs()), "p = {p}: {got} vs {x}");
        }
    }

    #[test]
    fn truncated_normal_stays_in_its_bound_and_is_symmetric() {
        let p = Param::normal(0.01, 0.02);
        assert_eq!(p.at(0.5), 0.0);
        assert!((p.at(0.25) + p.at(0.75)).abs() < 1e-15);
        for k in 0..1000 {
            let v = p.at(k as f64 / 1000.0);
            assert!(v.abs() <= 0.02);
        }
        // at(u) inverts the CDF of the normal truncated at 2 sigma:
        // (Phi(x / sigma) - Phi(-2)) / (Phi(2) - Phi(-2)) = u.
        let mass = normal_cdf(2.0) - normal_cdf(-2.0);
        for u in [0.01, 0.2, 0.5, 0.75, 0.999] {
            let x = p.at(u);
            assert!(
                ((normal_cdf(x / 0.01) - normal_cdf(-2.0)) / mass - u).abs() < 1e-13,
                "u = {u}: {x}"
            );
        }
    }

    #[test]
    fn samples_depend_on_the_seed_only() {
        let u = Uncertainty {
            frequency: Param::uniform(0.02),
            sensor_gain: Param::normal(0.05, 0.1),
            delay_s: Param::uniform(1e-4),
            ..Default::default()
        };
        let a = u.sample(sample_seed(7, 3), 6, 1, 2);
        let b = u.sample(sample_seed(7, 3), 6, 1, 2);
        assert_eq!(a, b);
        assert_ne!(a, u.sample(sample_seed(7, 4), 6, 1, 2));
        assert!(a.frequency.iter().all(|e| e.abs() <= 0.02));
        assert!(a.damping.iter().all(|&e| e == 0.0));
        assert!((0.0..=1e-4).contains(&a.delay_s));
        assert!(Uncertainty {
            damping: Param::uniform(1.5),
            ..Default::default()
        }
        .validate()
        .is_err());
    }
}
