//! The modal model: natural frequencies, damping ratios and mass-normalised
//! mode shapes at the nodes of a structure, addressed by (node id, DOF).
//!
//! # Conventions
//! - Frequencies are stored as circular frequencies omega (rad/s); the `_hz`
//!   accessors give f = omega / (2 pi).
//! - Modes are addressed by their *mode number* (1-based, as the source
//!   numbered them); numbers survive selection, so mode 2 stays mode 2 after
//!   `select_modes(&[2, 5])`.
//! - Nodes are addressed by the user's node ids, DOFs by [`Dof`] labels.
//! - Shapes are mass-normalised: Phi^T M Phi = I, so a shape value has units
//!   of 1/sqrt(kg) (translations) or rad/(m sqrt(kg)) (rotations).
//!
//! # Rigid-body modes
//! A mode with a natural frequency below [`RIGID_BODY_HZ`] is a rigid-body
//! mode. Such modes are accepted (a free structure has them) and kept, in the
//! state space as a double integrator; [`ModalModel::rigid_body_modes`] lists
//! them and [`ModalModel::without_rigid_body_modes`] drops them. Negative
//! frequencies are an error (readers clamp tiny negative eigenvalues of FE
//! solvers to zero and say so).

mod dof;
mod error;

pub use dof::Dof;
pub use error::ModelError;

use crate::error::ArgumentError;
use std::collections::HashMap;

/// Natural frequencies below this (Hz) mark a rigid-body mode.
pub const RIGID_BODY_HZ: f64 = 1e-3;

const TWO_PI: f64 = 2.0 * core::f64::consts::PI;

/// Input to [`ModalModel::new`]: the raw arrays of a modal model.
#[derive(Clone, Debug, Default)]
pub struct ModalData {
    /// Natural frequencies (Hz), one per mode.
    pub frequencies_hz: Vec<f64>,
    /// Modal damping ratios (dimensionless, in [0, 1)): one per mode, or a
    /// single value for every mode.
    pub damping: Vec<f64>,
    /// User node ids, one per node, all different.
    pub node_ids: Vec<u64>,
    /// DOF labels carried at every node, all different.
    pub dofs: Vec<Dof>,
    /// Mass-normalised shapes, row-major (n_nodes, n_dofs, n_modes): the value
    /// of mode j at node i, DOF k is `shapes[(i * n_dofs + k) * n_modes + j]`.
    pub shapes: Vec<f64>,
    /// Optional node coordinates (m), one `[x, y, z]` per node.
    pub coordinates: Option<Vec<[f64; 3]>>,
    /// Optional mode numbers; default 1, 2, ..., n_modes.
    pub mode_numbers: Option<Vec<u32>>,
}

/// A validated modal model. See the [module docs](self) for conventions.
#[derive(Clone, Debug)]
pub struct ModalModel {
    omega: Vec<f64>,
    zeta: Vec<f64>,
    mode_numbers: Vec<u32>,
    node_ids: Vec<u64>,
    node_index: HashMap<u64, usize>,
    coordinates: Option<Vec<[f64; 3]>>,
    dofs: Vec<Dof>,
    shapes: Vec<f64>,
    /// max |phi_r| over every node and DOF, per mode.
    amplitude: Vec<f64>,
}

/// `Err(non_finite(arg()))` unless `v` is finite; `arg` names the entry
/// (`"coordinates[node 3]"`) and is built only on failure.
fn check_finite(v: f64, arg: impl FnOnce() -> String) -> Result<(), ArgumentError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ArgumentError::non_finite(arg()))
    }
}

/// A damping ratio `zeta` for the argument `arg`: finite and in [0, 1).
fn check_damping(arg: impl Into<crate::error::ArgName>, zeta: f64) -> Result<(), ArgumentError> {
    if zeta.is_finite() && (0.0..1.0).contains(&zeta) {
        Ok(())
    } else {
        Err(ArgumentError::out_of_range(arg, zeta, "a damping ratio in [0, 1)"))
    }
}

/// Position of `mode` in `numbers` (mode numbers in model or state order);
/// an unknown mode is an error about `mode` listing the numbers.
pub(crate) fn mode_position(numbers: &[u32], mode: u32) -> Result<usize, ArgumentError> {
    numbers
        .iter()
        .position(|&n| n == mode)
        .ok_or_else(|| ArgumentError::unknown("mode", mode, format!("one of the modes {}", short_list(numbers))))
}

fn short_list<T: core::fmt::Display>(items: &[T]) -> String {
    let shown: Vec<String> = items.iter().take(12).map(|x| x.to_string()).collect();
    if items.len() > 12 {
        format!("{}, ... ({} in all)", shown.join(", "), items.len())
    } else {
        shown.join(", ")
    }
}

impl ModalModel {
    /// Validates `data` and builds the model.
    ///
    /// Errors name the offender: non-finite values, negative frequencies,
    /// damping outside [0, 1), duplicate node ids / DOFs / mode numbers, and
    /// arrays whose lengths disagree.
    ///
    /// # Examples
    ///
    /// Two nodes carrying `y`, two modes; `shapes` is row-major (node, DOF,
    /// mode):
    ///
    /// ```
    /// use modal_core::model::{Dof, ModalData, ModalModel};
    ///
    /// let model = ModalModel::new(ModalData {
    ///     frequencies_hz: vec![10.0, 40.0],
    ///     damping: vec![0.02], // one value for every mode
    ///     node_ids: vec![1, 2],
    ///     dofs: vec![Dof::Y],
    ///     shapes: vec![0.5, 0.8, 0.9, -0.3],
    ///     ..Default::default()
    /// })?;
    /// assert_eq!((model.n_modes(), model.n_nodes()), (2, 2));
    /// assert_eq!(model.mode_numbers(), &[1, 2]);
    /// assert_eq!(model.damping(), &[0.02, 0.02]);
    /// assert!((model.omega()[1] - 2.0 * std::f64::consts::PI * 40.0).abs() < 1e-12);
    /// assert_eq!(model.mode_shape(2, Dof::Y)?, &[0.9, -0.3]);
    ///
    /// // Bad input is refused, naming the offender.
    /// let bad = ModalModel::new(ModalData {
    ///     frequencies_hz: vec![10.0],
    ///     damping: vec![0.02],
    ///     node_ids: vec![7, 7],
    ///     dofs: vec![Dof::Y],
    ///     shapes: vec![1.0, 1.0],
    ///     ..Default::default()
    /// });
    /// assert!(bad.is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(data: ModalData) -> Result<Self, ModelError> {
        let ModalData {
            frequencies_hz,
            damping,
            node_ids,
            dofs,
            shapes,
            coordinates,
            mode_numbers,
        } = data;
        let m = frequencies_hz.len();
        if m == 0 {
            return Err(ModelError::Empty { what: "modes" });
        }
        if node_ids.is_empty() {
            return Err(ModelError::Empty { what: "node ids" });
        }
        if dofs.is_empty() {
            return Err(ModelError::Empty { what: "dofs" });
        }
        let mode_numbers = match mode_numbers {
            Some(n) if n.len() != m => return Err(ArgumentError::length("mode_numbers", m, n.len()).into()),
            Some(n) => n,
            None => (1..=m as u32).collect(),
        };
        let mut seen_modes = HashMap::with_capacity(m);
        for &n in &mode_numbers {
            if seen_modes.insert(n, ()).is_some() {
                return Err(ModelError::DuplicateMode { mode: n });
            }
        }
        let mut omega = Vec::with_capacity(m);
        for (j, &f) in frequencies_hz.iter().enumerate() {
            let mode = mode_numbers[j];
            let arg = || format!("frequencies_hz[mode {mode}]");
            check_finite(f, arg)?;
            if f < 0.0 {
                return Err(ArgumentError::out_of_range(arg(), f, "a natural frequency >= 0 (Hz)").into());
            }
            omega.push(TWO_PI * f);
        }
        let zeta = match damping.len() {
            1 => vec![damping[0]; m],
            n if n == m => damping,
            n => {
                return Err(ArgumentError::Shape {
                    arg: "damping".into(),
                    expected: format!("length 1 or {m} (one value, or one per mode)"),
                    found: format!("length {n}"),
                }
                .into())
            }
        };
        for (&n, &z) in mode_numbers.iter().zip(&zeta) {
            check_damping(format!("damping[mode {n}]"), z)?;
        }
        for (k, d) in dofs.iter().enumerate() {
            if dofs[..k].contains(d) {
                return Err(ModelError::DuplicateDof { dof: *d });
            }
        }
        let n_nodes = node_ids.len();
        let mut node_index = HashMap::with_capacity(n_nodes);
        for (i, &id) in node_ids.iter().enumerate() {
            if node_index.insert(id, i).is_some() {
                return Err(ModelError::DuplicateNode { node: id });
            }
        }
        let expected = n_nodes * dofs.len() * m;
        if shapes.len() != expected {
            return Err(ArgumentError::Shape {
                arg: "shapes".into(),
                expected: format!("length {expected} (n_nodes * n_dofs * n_modes)"),
                found: format!("length {}", shapes.len()),
            }
            .into());
        }
        if let Some(pos) = shapes.iter().position(|v| !v.is_finite()) {
            let j = pos % m;
            let k = (pos / m) % dofs.len();
            let i = pos / (m * dofs.len());
            let arg = format!(
                "shapes[node {}, DOF {}, mode {}]",
                node_ids[i], dofs[k], mode_numbers[j]
            );
            return Err(ArgumentError::non_finite(arg).into());
        }
        let mut amplitude = vec![0.0f64; m];
        for row in shapes.chunks_exact(m) {
            for (a, v) in amplitude.iter_mut().zip(row) {
                *a = a.max(v.abs());
            }
        }
        if let Some(c) = &coordinates {
            if c.len() != n_nodes {
                return Err(ArgumentError::length("coordinates", n_nodes, c.len()).into());
            }
            for (i, xyz) in c.iter().enumerate() {
                for &v in xyz {
                    check_finite(v, || format!("coordinates[node {}]", node_ids[i]))?;
                }
            }
        }
        Ok(Self {
            omega,
            zeta,
            mode_numbers,
            node_ids,
            node_index,
            coordinates,
            dofs,
            shapes,
            amplitude,
        })
    }

    /// max |phi_r| over every node and DOF, per mode in model order: the
    /// scale against which "this point does not move in mode r" is judged.
    pub fn mode_amplitudes(&self) -> &[f64] {
        &self.amplitude
    }

    /// Number of modes m.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.node_ids.len()
    }

    /// Natural frequencies omega_r (rad/s), in model order.
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }

    /// Natural frequencies f_r (Hz), in model order.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega.iter().map(|w| w / TWO_PI).collect()
    }

    /// Modal damping ratios zeta_r, in model order.
    pub fn damping(&self) -> &[f64] {
        &self.zeta
    }

    /// Mode numbers (1-based labels), in model order.
    pub fn mode_numbers(&self) -> &[u32] {
        &self.mode_numbers
    }

    /// Node ids, in model order.
    pub fn node_ids(&self) -> &[u64] {
        &self.node_ids
    }

    /// DOF labels carried at every node.
    pub fn dofs(&self) -> &[Dof] {
        &self.dofs
    }

    /// Node coordinates (m), if the source gave them.
    pub fn coordinates(&self) -> Option<&[[f64; 3]]> {
        self.coordinates.as_deref()
    }

    /// The whole shape array, row-major (n_nodes, n_dofs, n_modes).
    pub fn shapes(&self) -> &[f64] {
        &self.shapes
    }

    /// Position of a mode number in model order; an unknown mode is an
    /// error about `mode` listing the model's modes.
    pub fn mode_index(&self, mode: u32) -> Result<usize, ArgumentError> {
        mode_position(&self.mode_numbers, mode)
    }

    /// Position of a node id in model order; an unknown id is an error
    /// about `node` listing the model's ids nearest to it.
    pub fn node_index(&self, node: u64) -> Result<usize, ArgumentError> {
        self.node_index.get(&node).copied().ok_or_else(|| {
            let mut near = self.node_ids.clone();
            near.sort_by_key(|&id| (id.abs_diff(node), id));
            near.truncate(5);
            near.sort_unstable();
            ArgumentError::unknown(
                "node",
                node,
                format!("a node id of the model (nearest: {})", short_list(&near)),
            )
        })
    }

    /// Values of every mode at (node, dof): a slice of length m, in model
    /// order (1/sqrt(kg) for translations). An unknown node or DOF is an
    /// error about `node` or `dof`.
    pub fn mode_shape(&self, node: u64, dof: Dof) -> Result<&[f64], ArgumentError> {
        let i = self.node_index(node)?;
        let k = self.dofs.iter().position(|&d| d == dof).ok_or_else(|| {
            ArgumentError::unknown(
                "dof",
                dof,
                format!("a DOF the model carries at node {node} ({})", short_list(&self.dofs)),
            )
        })?;
        let m = self.n_modes();
        let start = (i * self.dofs.len() + k) * m;
        Ok(&self.shapes[start..start + m])
    }

    /// Mode numbers of the rigid-body modes (frequency below [`RIGID_BODY_HZ`]).
    pub fn rigid_body_modes(&self) -> Vec<u32> {
        self.omega
            .iter()
            .zip(&self.mode_numbers)
            .filter(|(w, _)| **w / TWO_PI < RIGID_BODY_HZ)
            .map(|(_, &n)| n)
            .collect()
    }

    /// A model with the given modes, in the given order (mode numbers kept).
    pub fn select_modes(&self, modes: &[u32]) -> Result<Self, ModelError> {
        if modes.is_empty() {
            return Err(ModelError::Empty { what: "modes" });
        }
        let mut idx = Vec::with_capacity(modes.len());
        for (k, &n) in modes.iter().enumerate() {
            if modes[..k].contains(&n) {
                return Err(ModelError::DuplicateMode { mode: n });
            }
            idx.push(self.mode_index(n)?);
        }
        let m_old = self.n_modes();
        let rows = self.shapes.len() / m_old;
        let mut shapes = Vec::with_capacity(rows * idx.len());
        for row in self.shapes.chunks_exact(m_old) {
            shapes.extend(idx.iter().map(|&j| row[j]));
        }
        Ok(Self {
            omega: idx.iter().map(|&j| self.omega[j]).collect(),
            zeta: idx.iter().map(|&j| self.zeta[j]).collect(),
            mode_numbers: modes.to_vec(),
            node_ids: self.node_ids.clone(),
            node_index: self.node_index.clone(),
            coordinates: self.coordinates.clone(),
            dofs: self.dofs.clone(),
            shapes,
            amplitude: idx.iter().map(|&j| self.amplitude[j]).collect(),
        })
    }

    /// The first `n` modes in model order.
    pub fn truncate(&self, n: usize) -> Result<Self, ModelError> {
        if n > self.n_modes() {
            let expected = format!("at most {} (the number of modes)", self.n_modes());
            return Err(ArgumentError::out_of_range("n", n, expected).into());
        }
        self.select_modes(&self.mode_numbers[..n])
    }

    /// The model without its rigid-body modes.
    pub fn without_rigid_body_modes(&self) -> Result<Self, ModelError> {
        let rigid = self.rigid_body_modes();
        let keep: Vec<u32> = self
            .mode_numbers
            .iter()
            .copied()
            .filter(|n| !rigid.contains(n))
            .collect();
        self.select_modes(&keep)
    }

    /// Sets the damping ratio of one mode.
    pub fn set_damping(&mut self, mode: u32, zeta: f64) -> Result<(), ModelError> {
        let j = self.mode_index(mode)?;
        check_damping(format!("damping[mode {mode}]"), zeta)?;
        self.zeta[j] = zeta;
        Ok(())
    }

    /// Sets the same damping ratio on every mode.
    pub fn set_damping_all(&mut self, zeta: f64) -> Result<(), ModelError> {
        check_damping("damping", zeta)?;
        self.zeta.iter_mut().for_each(|z| *z = zeta);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_node_model() -> ModalData {
        // 2 nodes x 2 DOFs x 3 modes.
        ModalData {
            frequencies_hz: vec![0.0, 10.0, 25.0],
            damping: vec![0.02],
            node_ids: vec![101, 7],
            dofs: vec![Dof::Y, Dof::Rz],
            shapes: (0..12).map(|v| v as f64).collect(),
            coordinates: Some(vec![[0.0; 3], [1.0, 0.0, 0.0]]),
            mode_numbers: None,
        }
    }

    #[test]
    fn shapes_are_addressed_by_node_id_and_dof() {
        let m = ModalModel::new(two_node_model()).unwrap();
        assert_eq!(m.mode_shape(7, Dof::Y).unwrap(), &[6.0, 7.0, 8.0]);
        assert_eq!(m.mode_shape(101, Dof::Rz).unwrap(), &[3.0, 4.0, 5.0]);
        assert_eq!(m.damping(), &[0.02, 0.02, 0.02]);
        assert!((m.frequencies_hz()[2] - 25.0).abs() < 1e-12);
        assert!((m.omega()[1] - 20.0 * core::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn selection_keeps_mode_numbers_and_values() {
        let m = ModalModel::new(two_node_model()).unwrap();
        let s = m.select_modes(&[3, 2]).unwrap();
        assert_eq!(s.mode_numbers(), &[3, 2]);
        assert_eq!(s.mode_shape(7, Dof::Y).unwrap(), &[8.0, 7.0]);
        assert_eq!(s.mode_index(2).unwrap(), 1);
        assert_eq!(
            s.mode_index(1).unwrap_err().to_string(),
            "`mode`: unknown \"1\", expected one of the modes 3, 2"
        );
        let t = m.truncate(2).unwrap();
        assert_eq!(t.mode_numbers(), &[1, 2]);
        assert_eq!(
            m.truncate(4).unwrap_err().to_string(),
            "`n` = 4 is out of range: expected at most 3 (the number of modes)"
        );
        assert!(matches!(
            m.select_modes(&[2, 2]),
            Err(ModelError::DuplicateMode { mode: 2 })
        ));
    }

    #[test]
    fn rigid_body_policy() {
        let m = ModalModel::new(two_node_model()).unwrap();
        assert_eq!(m.rigid_body_modes(), vec![1]);
        let f = m.without_rigid_body_modes().unwrap();
        assert_eq!(f.mode_numbers(), &[2, 3]);
        assert!(f.rigid_body_modes().is_empty());
        let mut d = two_node_model();
        d.frequencies_hz[0] = -1e-9;
        assert_eq!(
            ModalModel::new(d).unwrap_err().to_string(),
            "`frequencies_hz[mode 1]` = -0.000000001 is out of range: expected a natural frequency >= 0 (Hz)"
        );
    }

    #[test]
    fn damping_updates_are_validated() {
        let mut m = ModalModel::new(two_node_model()).unwrap();
        m.set_damping(2, 0.05).unwrap();
        assert_eq!(m.damping(), &[0.02, 0.05, 0.02]);
        assert_eq!(
            m.set_damping(2, 1.0).unwrap_err().to_string(),
            "`damping[mode 2]` = 1 is out of range: expected a damping ratio in [0, 1)"
        );
        assert!(m.set_damping(9, 0.1).is_err());
        m.set_damping_all(0.01).unwrap();
        assert_eq!(m.damping(), &[0.01; 3]);
        assert!(matches!(
            m.set_damping_all(f64::NAN),
            Err(ModelError::Argument(e)) if e.arg() == "damping"
        ));
    }

    #[test]
    fn bad_input_names_the_offender() {
        let mut d = two_node_model();
        d.shapes[7] = f64::NAN;
        let e = ModalModel::new(d).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`shapes[node 7, DOF y, mode 2]` contains NaN or infinite entries"
        );

        let mut d = two_node_model();
        d.node_ids = vec![7, 7];
        assert_eq!(ModalModel::new(d).unwrap_err(), ModelError::DuplicateNode { node: 7 });

        let mut d = two_node_model();
        d.shapes.pop();
        assert_eq!(
            ModalModel::new(d).unwrap_err().to_string(),
            "`shapes` has shape length 11, expected length 12 (n_nodes * n_dofs * n_modes)"
        );

        let mut d = two_node_model();
        d.damping = vec![0.1, 0.2];
        assert_eq!(
            ModalModel::new(d).unwrap_err().to_string(),
            "`damping` has shape length 2, expected length 1 or 3 (one value, or one per mode)"
        );

        let mut d = two_node_model();
        d.damping = vec![-0.1];
        assert!(matches!(
            ModalModel::new(d),
            Err(ModelError::Argument(e)) if e.arg() == "damping[mode 1]"
        ));

        let mut d = two_node_model();
        d.frequencies_hz[1] = f64::INFINITY;
        assert_eq!(
            ModalModel::new(d).unwrap_err(),
            ArgumentError::non_finite("frequencies_hz[mode 2]").into()
        );

        let mut d = two_node_model();
        d.dofs = vec![Dof::Y, Dof::Y];
        assert_eq!(
            ModalModel::new(d).unwrap_err(),
            ModelError::DuplicateDof { dof: Dof::Y }
        );

        let mut d = two_node_model();
        d.coordinates = Some(vec![[0.0; 3]]);
        assert!(ModalModel::new(d).is_err());

        let m = ModalModel::new(two_node_model()).unwrap();
        assert_eq!(
            m.mode_shape(8, Dof::Y).unwrap_err().to_string(),
            "`node`: unknown \"8\", expected a node id of the model (nearest: 7, 101)"
        );
        assert_eq!(
            m.mode_shape(7, Dof::Z).unwrap_err().to_string(),
            "`dof`: unknown \"z\", expected a DOF the model carries at node 7 (y, rz)"
        );
        assert!(ModalModel::new(ModalData::default()).is_err());
    }
}
