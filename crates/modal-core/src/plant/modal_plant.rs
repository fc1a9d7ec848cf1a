//! The modal state space (thesis eq. 2.59-2.70, 3.18-3.22), assembled from
//! the selected DOFs only.
//!
//! State x = [eta_1 .. eta_m, d(eta_1)/dt .. d(eta_m)/dt] (modal coordinates,
//! sqrt(kg) m), inputs u = actuator commands (N or N m), disturbances w
//! (N or N m), outputs y = sensor readings.
//!
//! - A = [[0, I], [-Omega^2, -2 Z Omega]]
//! - B = [0; Phi_a^T], B_w = [0; Phi_w^T]
//! - C row of a displacement sensor: [phi_s, 0]; velocity: [0, phi_s];
//!   acceleration: [-phi_s Omega^2, -phi_s 2 Z Omega]
//! - D row of an acceleration sensor: phi_s Phi_a^T (zero otherwise); D_w alike.
//!
//! Only the rows of Phi at the pattern entries are read, so assembly costs
//! O(entries x modes), never O(n_dof^2).

use super::pattern::{check_unique_names, LoadPattern, PatternEntry, Quantity, Sensor};
use crate::error::ArgumentError;
use crate::model::{mode_position, ModalModel, ModelError};
use faer::Mat;

/// What is wrong with a plant definition.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A bad argument, named: a mode the model or plant lacks.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// A bad entry of a pattern, named by the pattern: a node or DOF the
    /// model lacks (`node`, `dof`), a non-finite `weight` or `gain`.
    #[error("{kind} {name:?}: {source}")]
    Pattern {
        /// "actuator", "disturbance" or "sensor".
        kind: &'static str,
        /// The pattern's name.
        name: String,
        /// The bad entry (boxed: keeps the plant's errors small).
        source: Box<ArgumentError>,
    },
    /// A pattern with no entries.
    #[error("{kind} {name:?} has no (node, dof) entries")]
    EmptyPattern {
        /// "actuator", "disturbance" or "sensor".
        kind: &'static str,
        /// The pattern's name.
        name: String,
    },
    /// A mode list that is empty or repeats a mode.
    #[error(transparent)]
    Modes(#[from] ModelError),
}

impl crate::error::Classify for PlantError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Modes(e) => crate::error::Classify::kind(e),
            Self::Argument(_) | Self::Pattern { .. } | Self::EmptyPattern { .. } => ErrorKind::Input,
        }
    }
}

/// Which modes, inputs and outputs make up a plant.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlantSpec<'a> {
    /// Modes to keep, by mode number, in this order; `None` keeps every mode
    /// of the model.
    pub modes: Option<&'a [u32]>,
    /// Actuators (the control input u).
    pub actuators: &'a [LoadPattern],
    /// Disturbances (the input w).
    pub disturbances: &'a [LoadPattern],
    /// Sensors (the output y).
    pub sensors: &'a [Sensor],
}

/// The dense matrices of a plant, for other tools.
#[derive(Clone, Debug)]
pub struct StateSpaceMatrices {
    /// (2m, 2m) state matrix.
    pub a: Mat<f64>,
    /// (2m, n_actuators) control input matrix.
    pub b: Mat<f64>,
    /// (2m, n_disturbances) disturbance input matrix.
    pub b_w: Mat<f64>,
    /// (n_sensors, 2m) output matrix.
    pub c: Mat<f64>,
    /// (n_sensors, n_actuators) feedthrough from u.
    pub d: Mat<f64>,
    /// (n_sensors, n_disturbances) feedthrough from w.
    pub d_w: Mat<f64>,
}

/// A modal plant in its structured form: per-mode frequencies and damping,
/// and the mode-shape rows at the actuators, disturbances and sensors.
#[derive(Clone, Debug)]
pub struct ModalPlant {
    mode_numbers: Vec<u32>,
    omega: Vec<f64>,
    zeta: Vec<f64>,
    actuator_names: Vec<String>,
    disturbance_names: Vec<String>,
    sensor_names: Vec<String>,
    quantities: Vec<Quantity>,
    /// (m, n_actuators): B_L = Phi_a^T.
    phi_a: Mat<f64>,
    /// (m, n_disturbances): Phi_w^T.
    phi_w: Mat<f64>,
    /// (n_sensors, m): gain times the weighted shape rows at each sensor.
    phi_s: Mat<f64>,
    /// max |phi_r| over the whole model, per mode.
    amplitude: Vec<f64>,
    /// Sum of |weight| of each actuator's entries.
    actuator_weight: Vec<f64>,
    /// |gain| times the sum of |weight| of each sensor's entries.
    sensor_weight: Vec<f64>,
}

/// Weighted sum of shape rows over a pattern's entries, restricted to the
/// model-order mode positions `cols`.
fn pattern_row(
    model: &ModalModel,
    cols: &[usize],
    kind: &'static str,
    name: &str,
    entries: &[PatternEntry],
    gain: f64,
) -> Result<Vec<f64>, PlantError> {
    if entries.is_empty() {
        return Err(PlantError::EmptyPattern {
            kind,
            name: name.to_string(),
        });
    }
    let pattern = |source| PlantError::Pattern {
        kind,
        name: name.to_string(),
        source: Box::new(source),
    };
    Sensor::check_gain(gain).map_err(pattern)?;
    let mut row = vec![0.0; cols.len()];
    for e in entries {
        e.check_weight().map_err(pattern)?;
        let shape = model.mode_shape(e.node, e.dof).map_err(pattern)?;
        for (r, &j) in row.iter_mut().zip(cols) {
            *r += gain * e.weight * shape[j];
        }
    }
    Ok(row)
}

impl ModalPlant {
    /// Assembles the plant of `model` described by `spec`.
    ///
    /// # Examples
    ///
    /// Thesis 5.2.2.1: the beam with an actuator at node 11 (mid-span), a
    /// disturbance at node 6 and a displacement sensor at node 10:
    ///
    /// ```
    /// use modal_core::model::Dof;
    /// use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
    /// use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
    ///
    /// let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
    /// let plant = ModalPlant::new(
    ///     &beam,
    ///     &PlantSpec {
    ///         modes: None, // every mode of the model
    ///         actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
    ///         disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
    ///         sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
    ///     },
    /// )?;
    /// assert_eq!((plant.n_modes(), plant.n_states()), (6, 12));
    /// // x = [eta; eta']: A = [[0, I], [-Omega^2, -2 Z Omega]], B = [0; Phi_a^T].
    /// let (a, b) = (plant.a(), plant.b());
    /// let w1 = beam.omega()[0];
    /// assert_eq!(a[(0, 6)], 1.0);
    /// assert_eq!(a[(6, 0)], -w1 * w1);
    /// assert_eq!(b[(6, 0)], beam.mode_shape(11, Dof::Y)?[0]);
    /// // Mid-span is a node of mode 2: the actuator cannot reach it.
    /// assert!(b[(7, 0)].abs() < 1e-12);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(model: &ModalModel, spec: &PlantSpec<'_>) -> Result<Self, PlantError> {
        let cols: Vec<usize> = match spec.modes {
            None => (0..model.n_modes()).collect(),
            Some(modes) => {
                if modes.is_empty() {
                    return Err(ModelError::Empty { what: "modes" }.into());
                }
                let mut cols = Vec::with_capacity(modes.len());
                for (k, &n) in modes.iter().enumerate() {
                    if modes[..k].contains(&n) {
                        return Err(ModelError::DuplicateMode { mode: n }.into());
                    }
                    cols.push(model.mode_index(n)?);
                }
                cols
            }
        };
        check_unique_names("actuators", spec.actuators.iter().map(|p| p.name.as_str()))?;
        check_unique_names("disturbances", spec.disturbances.iter().map(|p| p.name.as_str()))?;
        check_unique_names("sensors", spec.sensors.iter().map(|s| s.name.as_str()))?;
        let m = cols.len();
        let input_matrix = |kind, pats: &[LoadPattern]| -> Result<Mat<f64>, PlantError> {
            let mut mat = Mat::zeros(m, pats.len());
            for (j, p) in pats.iter().enumerate() {
                let row = pattern_row(model, &cols, kind, &p.name, &p.entries, 1.0)?;
                for (i, v) in row.into_iter().enumerate() {
                    mat[(i, j)] = v;
                }
            }
            Ok(mat)
        };
        let phi_a = input_matrix("actuator", spec.actuators)?;
        let phi_w = input_matrix("disturbance", spec.disturbances)?;
        let mut phi_s = Mat::zeros(spec.sensors.len(), m);
        for (i, s) in spec.sensors.iter().enumerate() {
            let row = pattern_row(model, &cols, "sensor", &s.name, &s.entries, s.gain)?;
            for (j, v) in row.into_iter().enumerate() {
                phi_s[(i, j)] = v;
            }
        }
        Ok(Self {
            mode_numbers: cols.iter().map(|&j| model.mode_numbers()[j]).collect(),
            omega: cols.iter().map(|&j| model.omega()[j]).collect(),
            zeta: cols.iter().map(|&j| model.damping()[j]).collect(),
            actuator_names: spec.actuators.iter().map(|p| p.name.clone()).collect(),
            disturbance_names: spec.disturbances.iter().map(|p| p.name.clone()).collect(),
            sensor_names: spec.sensors.iter().map(|s| s.name.clone()).collect(),
            quantities: spec.sensors.iter().map(|s| s.quantity).collect(),
            phi_a,
            phi_w,
            phi_s,
            amplitude: cols.iter().map(|&j| model.mode_amplitudes()[j]).collect(),
            actuator_weight: spec
                .actuators
                .iter()
                .map(|p| p.entries.iter().map(|e| e.weight.abs()).sum())
                .collect(),
            sensor_weight: spec
                .sensors
                .iter()
                .map(|s| s.gain.abs() * s.entries.iter().map(|e| e.weight.abs()).sum::<f64>())
                .collect(),
        })
    }

    /// Whether actuator `j` can act on the mode at state position `r`: its
    /// modal participation |B_L[r, j]| is more than 1e-9 of what the same
    /// pattern would give at the mode's largest amplitude. False when the
    /// actuator sits on a node of the mode.
    pub fn actuator_reaches(&self, r: usize, j: usize) -> bool {
        self.phi_a[(r, j)].abs() > 1e-9 * self.amplitude[r] * self.actuator_weight[j]
    }

    /// Whether sensor `i` sees the mode at state position `r`: its modal
    /// reading |phi_s[i, r]| is more than 1e-9 of what the same pattern
    /// would read at the mode's largest amplitude. False when the sensor
    /// sits on a node of the mode.
    pub fn sensor_sees(&self, i: usize, r: usize) -> bool {
        self.phi_s[(i, r)].abs() > 1e-9 * self.amplitude[r] * self.sensor_weight[i]
    }

    /// Number of modes m (the state has 2m entries).
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Number of states 2m.
    pub fn n_states(&self) -> usize {
        2 * self.n_modes()
    }

    /// Mode numbers, in state order.
    pub fn mode_numbers(&self) -> &[u32] {
        &self.mode_numbers
    }

    /// Natural frequencies omega_r (rad/s), in state order.
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }

    /// Damping ratios zeta_r, in state order.
    pub fn damping(&self) -> &[f64] {
        &self.zeta
    }

    /// The open-loop poles (1/s), two per mode in mode order: the conjugate
    /// pair -zeta w +- i w sqrt(1 - zeta^2) (a model's damping ratios are
    /// below 1).
    pub fn poles(&self) -> Vec<faer::c64> {
        self.omega
            .iter()
            .zip(&self.zeta)
            .flat_map(|(&w, &z)| {
                let (re, im) = (-z * w, w * (1.0 - z * z).sqrt());
                [faer::c64::new(re, im), faer::c64::new(re, -im)]
            })
            .collect()
    }

    /// Actuator names, in input order.
    pub fn actuator_names(&self) -> &[String] {
        &self.actuator_names
    }

    /// Disturbance names, in input order.
    pub fn disturbance_names(&self) -> &[String] {
        &self.disturbance_names
    }

    /// Sensor names, in output order.
    pub fn sensor_names(&self) -> &[String] {
        &self.sensor_names
    }

    /// Sensor quantities, in output order.
    pub fn quantities(&self) -> &[Quantity] {
        &self.quantities
    }

    /// (m, n_actuators) modal participation of the actuators, B_L = Phi_a^T
    /// (the lower half of B).
    pub fn modal_input(&self) -> &Mat<f64> {
        &self.phi_a
    }

    /// (m, n_disturbances) modal participation of the disturbances.
    pub fn modal_disturbance(&self) -> &Mat<f64> {
        &self.phi_w
    }

    /// (n_sensors, m) gain-weighted mode-shape rows at the sensors.
    pub fn modal_output(&self) -> &Mat<f64> {
        &self.phi_s
    }

    /// (2m, 2m) A = [[0, I], [-Omega^2, -2 Z Omega]].
    pub fn a(&self) -> Mat<f64> {
        let m = self.n_modes();
        let mut a = Mat::zeros(2 * m, 2 * m);
        for r in 0..m {
            a[(r, m + r)] = 1.0;
            a[(m + r, r)] = -self.omega[r] * self.omega[r];
            a[(m + r, m + r)] = -2.0 * self.zeta[r] * self.omega[r];
        }
        a
    }

    fn stacked(&self, lower: &Mat<f64>) -> Mat<f64> {
        let m = self.n_modes();
        Mat::from_fn(2 * m, lower.ncols(), |i, j| if i < m { 0.0 } else { lower[(i - m, j)] })
    }

    /// (2m, n_actuators) B = [0; Phi_a^T].
    pub fn b(&self) -> Mat<f64> {
        self.stacked(&self.phi_a)
    }

    /// (2m, n_disturbances) B_w = [0; Phi_w^T].
    pub fn b_w(&self) -> Mat<f64> {
        self.stacked(&self.phi_w)
    }

    /// (n_sensors, 2m) C, one row per sensor by its quantity.
    pub fn c(&self) -> Mat<f64> {
        let m = self.n_modes();
        Mat::from_fn(self.phi_s.nrows(), 2 * m, |i, j| {
            let (r, rate) = if j < m { (j, false) } else { (j - m, true) };
            let p = self.phi_s[(i, r)];
            match (self.quantities[i], rate) {
                (Quantity::Displacement, false) | (Quantity::Velocity, true) => p,
                (Quantity::Displacement, true) | (Quantity::Velocity, false) => 0.0,
                (Quantity::Acceleration, false) => -p * self.omega[r] * self.omega[r],
                (Quantity::Acceleration, true) => -p * 2.0 * self.zeta[r] * self.omega[r],
            }
        })
    }

    fn feedthrough(&self, lower: &Mat<f64>) -> Mat<f64> {
        let mut d = Mat::zeros(self.phi_s.nrows(), lower.ncols());
        for (i, q) in self.quantities.iter().enumerate() {
            if *q == Quantity::Acceleration {
                for j in 0..lower.ncols() {
                    d[(i, j)] = (0..self.n_modes()).map(|r| self.phi_s[(i, r)] * lower[(r, j)]).sum();
                }
            }
        }
        d
    }

    /// (n_sensors, n_actuators) D: phi_s Phi_a^T on acceleration rows.
    pub fn d(&self) -> Mat<f64> {
        self.feedthrough(&self.phi_a)
    }

    /// (n_sensors, n_disturbances) D_w: phi_s Phi_w^T on acceleration rows.
    pub fn d_w(&self) -> Mat<f64> {
        self.feedthrough(&self.phi_w)
    }

    /// All matrices, dense.
    pub fn matrices(&self) -> StateSpaceMatrices {
        StateSpaceMatrices {
            a: self.a(),
            b: self.b(),
            b_w: self.b_w(),
            c: self.c(),
            d: self.d(),
            d_w: self.d_w(),
        }
    }

    /// The plant restricted to `modes` (by mode number, in that order).
    /// Feedthrough D of the result sums over its own modes only.
    pub fn subset(&self, modes: &[u32]) -> Result<Self, PlantError> {
        if modes.is_empty() {
            return Err(ModelError::Empty { what: "modes" }.into());
        }
        let mut idx = Vec::with_capacity(modes.len());
        for (k, &n) in modes.iter().enumerate() {
            if modes[..k].contains(&n) {
                return Err(ModelError::DuplicateMode { mode: n }.into());
            }
            idx.push(mode_position(&self.mode_numbers, n)?);
        }
        let rows = |mat: &Mat<f64>| Mat::from_fn(idx.len(), mat.ncols(), |i, j| mat[(idx[i], j)]);
        Ok(Self {
            mode_numbers: modes.to_vec(),
            omega: idx.iter().map(|&j| self.omega[j]).collect(),
            zeta: idx.iter().map(|&j| self.zeta[j]).collect(),
            actuator_names: self.actuator_names.clone(),
            disturbance_names: self.disturbance_names.clone(),
            sensor_names: self.sensor_names.clone(),
            quantities: self.quantities.clone(),
            phi_a: rows(&self.phi_a),
            phi_w: rows(&self.phi_w),
            phi_s: Mat::from_fn(self.phi_s.nrows(), idx.len(), |i, j| self.phi_s[(i, idx[j])]),
            amplitude: idx.iter().map(|&j| self.amplitude[j]).collect(),
            actuator_weight: self.actuator_weight.clone(),
            sensor_weight: self.sensor_weight.clone(),
        })
    }

    /// Controlled / residual split (thesis 4.4): the plant of the
    /// `controlled` modes and the plant of all other modes, in state order.
    /// The residual plant is `None` when every mode is controlled. Outputs
    /// and feedthrough add up: C x = C_c x_c + C_r x_r, D = D_c + D_r.
    pub fn split(&self, controlled: &[u32]) -> Result<(Self, Option<Self>), PlantError> {
        let c = self.subset(controlled)?;
        let rest: Vec<u32> = self
            .mode_numbers
            .iter()
            .copied()
            .filter(|n| !controlled.contains(n))
            .collect();
        let r = if rest.is_empty() {
            None
        } else {
            Some(self.subset(&rest)?)
        };
        Ok((c, r))
    }
}
