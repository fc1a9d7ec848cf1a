//! Sensor faults and force saturation: what a step reports and what it
//! does when a measurement cannot be trusted.

use super::Float;

/// What a step does in a sample whose measurements have a fault. In every
/// policy the faulty sample's measurements never enter the estimate: the
/// observer runs on its model alone (x <- Ad x + Bd u, the innovation
/// taken as zero) with the force `u` that was written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FaultPolicy {
    /// Write the force of the previous sample again.
    HoldForce,
    /// Write zero force.
    ZeroForce,
    /// Run the control law on the prediction: u = clamp(-K x_bar), the
    /// estimate before this sample's (discarded) measurements.
    #[default]
    Predict,
}

/// Why a measurement was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultKind {
    /// NaN or infinite.
    NonFinite,
    /// Finite but outside the sensor's configured range [y_min, y_max].
    OutOfRange,
}

/// The first (lowest-index) faulty sensor of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorFault {
    /// Index of the sensor in the measurement vector (0-based).
    pub sensor: usize,
    /// What was wrong with its value.
    pub kind: FaultKind,
}

/// What one step (or `output`) did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status {
    /// The first faulty sensor of this sample, if any (the policy was then
    /// applied and no measurement entered the estimate).
    pub fault: Option<SensorFault>,
    /// At least one force was clamped to its limit in this sample.
    pub saturated: bool,
}

impl Status {
    /// No fault and no saturation.
    pub const OK: Status = Status {
        fault: None,
        saturated: false,
    };

    /// Neither a fault nor a saturation.
    pub fn is_ok(&self) -> bool {
        *self == Self::OK
    }
}

/// Event counters a controller state keeps (saturating at `u32::MAX`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Samples in which at least one force was clamped.
    pub saturated_samples: u32,
    /// Samples with a sensor fault.
    pub fault_samples: u32,
}

impl Counters {
    /// No event yet.
    pub const ZERO: Counters = Counters {
        saturated_samples: 0,
        fault_samples: 0,
    };

    /// Counts the events of `status`.
    #[inline(always)]
    pub fn record(&mut self, status: Status) {
        self.saturated_samples = self.saturated_samples.saturating_add(status.saturated as u32);
        self.fault_samples = self.fault_samples.saturating_add(status.fault.is_some() as u32);
    }
}

/// The first sensor whose value is non-finite or outside
/// [`y_min[i]`, `y_max[i]`] (a NaN bound never refuses a value).
#[inline(always)]
pub fn check_sensors<T: Float>(y: &[T], y_min: &[T], y_max: &[T]) -> Option<SensorFault> {
    let mut bad = false;
    for ((&v, &lo), &hi) in y.iter().zip(y_min).zip(y_max) {
        bad |= !v.is_finite() | (v < lo) | (v > hi);
    }
    if !bad {
        return None;
    }
    // The slow path: which sensor, and why.
    y.iter()
        .zip(y_min)
        .zip(y_max)
        .enumerate()
        .find_map(|(sensor, ((&v, &lo), &hi))| {
            let kind = if !v.is_finite() {
                FaultKind::NonFinite
            } else if v < lo || v > hi {
                FaultKind::OutOfRange
            } else {
                return None;
            };
            Some(SensorFault { sensor, kind })
        })
}

/// The force limits, sensor ranges and fault policy of a configuration
/// (`NY` sensors, `NU` actuators): the part every controller form shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guard<T: Float, const NY: usize, const NU: usize> {
    /// Lower force limits (N or N m); default the most negative finite value.
    pub u_min: [T; NU],
    /// Upper force limits (N or N m); default the largest finite value.
    pub u_max: [T; NU],
    /// Lowest accepted measurement per sensor (sensor units); default -inf.
    pub y_min: [T; NY],
    /// Highest accepted measurement per sensor (sensor units); default +inf.
    pub y_max: [T; NY],
    /// What a sample with a faulty measurement does.
    pub policy: FaultPolicy,
}

impl<T: Float, const NY: usize, const NU: usize> Guard<T, NY, NU> {
    /// No force limit, every finite measurement accepted, [`FaultPolicy::Predict`].
    pub const fn new() -> Self {
        Self {
            u_min: [T::LOWEST; NU],
            u_max: [T::MAX; NU],
            y_min: [T::NEG_INFINITY; NY],
            y_max: [T::INFINITY; NY],
            policy: FaultPolicy::Predict,
        }
    }

    /// Sets the force limits (N or N m).
    pub const fn with_limits(mut self, u_min: [T; NU], u_max: [T; NU]) -> Self {
        self.u_min = u_min;
        self.u_max = u_max;
        self
    }

    /// Sets the accepted range of each sensor (sensor units).
    pub const fn with_sensor_range(mut self, y_min: [T; NY], y_max: [T; NY]) -> Self {
        self.y_min = y_min;
        self.y_max = y_max;
        self
    }

    /// Sets the fault policy.
    pub const fn with_policy(mut self, policy: FaultPolicy) -> Self {
        self.policy = policy;
        self
    }

    /// The slice view the kernels take.
    #[inline(always)]
    pub fn view(&self) -> GuardRef<'_, T> {
        GuardRef {
            u_min: &self.u_min,
            u_max: &self.u_max,
            y_min: &self.y_min,
            y_max: &self.y_max,
            policy: self.policy,
        }
    }
}

impl<T: Float, const NY: usize, const NU: usize> Default for Guard<T, NY, NU> {
    fn default() -> Self {
        Self::new()
    }
}

/// [`Guard`] as slices (run-time sizes): `u_min`/`u_max` n_u long,
/// `y_min`/`y_max` n_y long.
#[derive(Clone, Copy, Debug)]
pub struct GuardRef<'a, T> {
    /// Lower force limits.
    pub u_min: &'a [T],
    /// Upper force limits.
    pub u_max: &'a [T],
    /// Lowest accepted measurements.
    pub y_min: &'a [T],
    /// Highest accepted measurements.
    pub y_max: &'a [T],
    /// The fault policy.
    pub policy: FaultPolicy,
}
