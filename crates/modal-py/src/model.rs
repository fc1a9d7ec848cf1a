//! `ModalModel` and `StateSpace` for Python.

use crate::convert::{computation_error, core_error_at, f64_array, f64_array_any, matrix_to_numpy, vector_to_numpy};
use crate::convert::{core_error, input_error, mode_arg, modes_arg, parse_name, u64_arg, usize_arg};
use modal_core::error::ArgumentError;
use modal_core::model::{Dof, ModalData, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PatternEntry, PlantSpec, Quantity, Sensor};
use modal_core::structures::{
    simply_supported_beam, AnalyticBeamOptions, Beam, BeamTheory, FeBeam, Material, RectangularSection, StructureError,
};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict, PyList, PyTuple};

pub(crate) fn parse_dof(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Dof> {
    let s: String = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: a DOF label must be a string (x, y, z, rx, ry, rz)")))?;
    parse_name(obj.py(), what, &s)
}

pub(crate) fn parse_node(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    u64_arg(obj, what)
}

fn structure_error(py: Python<'_>, e: StructureError) -> PyErr {
    core_error(py, &e)
}

/// Modal data of a structure: natural frequencies, damping ratios and
/// mass-normalised mode shapes at the user's nodes.
#[pyclass(name = "ModalModel", module = "modalspace")]
#[derive(Clone)]
pub struct PyModalModel {
    pub inner: ModalModel,
}

#[pymethods]
impl PyModalModel {
    /// ModalModel(frequencies_hz, damping, shapes, node_ids, dofs, coordinates=None, mode_numbers=None)
    ///
    /// frequencies_hz: (m,) natural frequencies in Hz.
    /// damping: scalar or (m,) modal damping ratios in [0, 1).
    /// shapes: (n_nodes, n_dofs, n_modes) mass-normalised shapes (1/sqrt(kg)).
    /// node_ids: (n_nodes,) user node ids (non-negative integers, all different).
    /// dofs: labels per node, e.g. ["y", "rz"] or ["x", "y", "z"].
    /// coordinates: optional (n_nodes, 3) node coordinates in m.
    /// mode_numbers: optional (m,) mode numbers; default 1..m.
    #[new]
    #[pyo3(signature = (frequencies_hz, damping, shapes, node_ids, dofs, coordinates=None, mode_numbers=None))]
    fn new(
        py: Python<'_>,
        frequencies_hz: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        shapes: &Bound<'_, PyAny>,
        node_ids: &Bound<'_, PyAny>,
        dofs: &Bound<'_, PyAny>,
        coordinates: Option<&Bound<'_, PyAny>>,
        mode_numbers: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mode_numbers = mode_numbers.map(|m| modes_arg(m, "mode_numbers")).transpose()?;
        // ModalModel::new checks every value, naming the mode.
        let freqs = f64_array_any(frequencies_hz, "frequencies_hz", 1)?.0;
        let damping = match damping.extract::<f64>() {
            Ok(d) => vec![d],
            Err(_) => f64_array_any(damping, "damping", 1)?.0,
        };
        let (shape_data, shape_dims) = f64_array_any(shapes, "shapes", 3)?;
        let ids: Vec<u64> = node_ids
            .try_iter()
            .map_err(|_| PyTypeError::new_err("node_ids: expected a sequence of integers"))?
            .map(|o| parse_node(&o?, "node_ids"))
            .collect::<PyResult<_>>()?;
        let dofs: Vec<Dof> = if let Ok(s) = dofs.extract::<String>() {
            vec![parse_dof(&s.into_pyobject(py)?.into_any(), "dofs")?]
        } else {
            dofs.try_iter()
                .map_err(|_| PyTypeError::new_err("dofs: expected a list of DOF labels"))?
                .map(|o| parse_dof(&o?, "dofs"))
                .collect::<PyResult<_>>()?
        };
        let expect = [ids.len(), dofs.len(), freqs.len()];
        if shape_dims != expect {
            return Err(input_error(py, format!(
                "shapes: expected shape (n_nodes, n_dofs, n_modes) = {:?} from node_ids, dofs and frequencies_hz, got {:?}",
                expect, shape_dims
            )));
        }
        let coordinates = match coordinates {
            None => None,
            Some(c) => {
                let (data, dims) = f64_array(c, "coordinates", 2)?;
                if dims != [ids.len(), 3] {
                    return Err(input_error(
                        py,
                        format!("coordinates: expected shape ({}, 3), got {:?}", ids.len(), dims),
                    ));
                }
                Some(data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
            }
        };
        let inner = ModalModel::new(ModalData {
            frequencies_hz: freqs,
            damping,
            node_ids: ids,
            dofs,
            shapes: shape_data,
            coordinates,
            mode_numbers,
        })
        .map_err(|e| core_error(py, &e))?;
        Ok(Self { inner })
    }

    /// simply_supported_beam(length_m=1.0, width_m=0.1, height_m=0.01, youngs_modulus_pa=70e9, density_kg_m3=2700.0, n_modes=6, n_nodes=21, damping=0.01, rotations=False)
    ///
    /// The analytic simply supported Euler-Bernoulli beam (thesis ch. 2):
    /// phi_r(x) = sqrt(2/(m L)) sin(r pi x / L) at n_nodes equally spaced
    /// nodes, ids 1..n_nodes; DOF "y" (and "rz", the slope, if rotations).
    #[staticmethod]
    #[pyo3(signature = (length_m=1.0, width_m=0.1, height_m=0.01, youngs_modulus_pa=70e9, density_kg_m3=2700.0, n_modes=None, n_nodes=None, damping=0.01, rotations=false))]
    fn simply_supported_beam(
        py: Python<'_>,
        length_m: f64,
        width_m: f64,
        height_m: f64,
        youngs_modulus_pa: f64,
        density_kg_m3: f64,
        n_modes: Option<&Bound<'_, PyAny>>,
        n_nodes: Option<&Bound<'_, PyAny>>,
        damping: f64,
        rotations: bool,
    ) -> PyResult<Self> {
        let n_modes = n_modes.map(|n| usize_arg(n, "n_modes")).transpose()?.unwrap_or(6);
        let n_nodes = n_nodes.map(|n| usize_arg(n, "n_nodes")).transpose()?.unwrap_or(21);
        let beam = Beam {
            length_m,
            section: RectangularSection { width_m, height_m },
            material: Material {
                youngs_modulus_pa,
                density_kg_m3,
                poisson_ratio: 0.33,
            },
        };
        let opts = AnalyticBeamOptions {
            n_modes,
            n_nodes,
            damping,
            rotations,
        };
        simply_supported_beam(&beam, &opts)
            .map(|inner| Self { inner })
            .map_err(|e| structure_error(py, e))
    }

    /// fe_beam(length_m=1.0, width_m=0.1, height_m=0.01, youngs_modulus_pa=70e9, density_kg_m3=2700.0, poisson_ratio=0.33, n_elements=20, theory="timoshenko", shear_factor=5/6, left="pinned", right="pinned", n_modes=6, damping=0.01)
    ///
    /// FE beam in bending (x-y plane): Euler-Bernoulli ("euler-bernoulli")
    /// or Timoshenko ("timoshenko") elements, consistent mass, ends
    /// "pinned", "clamped" or "free". Nodes 1..n_elements+1, DOFs "y", "rz";
    /// modes mass-normalised (Phi^T M Phi = I).
    #[staticmethod]
    #[pyo3(signature = (length_m=1.0, width_m=0.1, height_m=0.01, youngs_modulus_pa=70e9, density_kg_m3=2700.0, poisson_ratio=0.33, n_elements=None, theory="timoshenko", shear_factor=5.0/6.0, left="pinned", right="pinned", n_modes=None, damping=0.01))]
    fn fe_beam(
        py: Python<'_>,
        length_m: f64,
        width_m: f64,
        height_m: f64,
        youngs_modulus_pa: f64,
        density_kg_m3: f64,
        poisson_ratio: f64,
        n_elements: Option<&Bound<'_, PyAny>>,
        theory: &str,
        shear_factor: f64,
        left: &str,
        right: &str,
        n_modes: Option<&Bound<'_, PyAny>>,
        damping: f64,
    ) -> PyResult<Self> {
        let n_elements = n_elements
            .map(|n| usize_arg(n, "n_elements"))
            .transpose()?
            .unwrap_or(20);
        let n_modes = n_modes.map(|n| usize_arg(n, "n_modes")).transpose()?.unwrap_or(6);
        let theory = match parse_name(py, "theory", theory)? {
            BeamTheory::Timoshenko { .. } => BeamTheory::Timoshenko { shear_factor },
            BeamTheory::EulerBernoulli => BeamTheory::EulerBernoulli,
        };
        let fe = FeBeam {
            beam: Beam {
                length_m,
                section: RectangularSection { width_m, height_m },
                material: Material {
                    youngs_modulus_pa,
                    density_kg_m3,
                    poisson_ratio,
                },
            },
            n_elements,
            theory,
            left: parse_name(py, "left", left)?,
            right: parse_name(py, "right", right)?,
        };
        py.detach(|| fe.solve(n_modes, damping))
            .map(|m| Self { inner: m.model })
            .map_err(|e| structure_error(py, e))
    }

    /// from_file(path, strict=False) -> ModalModel from any supported file
    /// (see `modalspace.read_model` for the formats, the read report and
    /// `strict`).
    #[staticmethod]
    #[pyo3(signature = (path, strict = false))]
    fn from_file(py: Python<'_>, path: std::path::PathBuf, strict: bool) -> PyResult<Self> {
        read_model(py, path, strict).map(|(m, _)| m)
    }

    /// Natural frequencies (Hz), shape (m,).
    #[getter]
    fn frequencies_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, &self.inner.frequencies_hz())
    }

    /// Natural frequencies omega (rad/s), shape (m,).
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, self.inner.omega())
    }

    /// Modal damping ratios, shape (m,).
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, self.inner.damping())
    }

    /// Mode numbers (1-based labels), shape (m,).
    #[getter]
    fn mode_numbers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.inner.mode_numbers().to_vec().into_pyarray(py)
    }

    /// Node ids, shape (n_nodes,).
    #[getter]
    fn node_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.inner.node_ids().to_vec().into_pyarray(py)
    }

    /// DOF labels carried at every node.
    #[getter]
    fn dofs(&self) -> Vec<&'static str> {
        self.inner.dofs().iter().map(|d| d.as_str()).collect()
    }

    /// Node coordinates (m), shape (n_nodes, 3), or None.
    #[getter]
    fn coordinates<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.inner
            .coordinates()
            .map(|c| numpy::ndarray::Array2::from_shape_fn((c.len(), 3), |(i, k)| c[i][k]).into_pyarray(py))
    }

    /// Number of modes.
    #[getter]
    fn n_modes(&self) -> usize {
        self.inner.n_modes()
    }

    /// The whole shape array, shape (n_nodes, n_dofs, n_modes).
    #[getter]
    fn shapes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let dims = (self.inner.n_nodes(), self.inner.dofs().len(), self.inner.n_modes());
        let a = numpy::ndarray::Array3::from_shape_vec(dims, self.inner.shapes().to_vec())
            .map_err(|e| computation_error(py, e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// mode_shape(node, dof) -> (m,) values of every mode at (node id, DOF).
    fn mode_shape<'py>(
        &self,
        py: Python<'py>,
        node: &Bound<'py, PyAny>,
        dof: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let node = parse_node(node, "node")?;
        let dof = parse_dof(dof, "dof")?;
        let v = self.inner.mode_shape(node, dof).map_err(|e| core_error(py, &e))?;
        Ok(vector_to_numpy(py, v))
    }

    /// select_modes(modes) -> ModalModel with the given mode numbers, in that order.
    fn select_modes(&self, py: Python<'_>, modes: &Bound<'_, PyAny>) -> PyResult<Self> {
        let modes = modes_arg(modes, "modes")?;
        self.inner
            .select_modes(&modes)
            .map(|inner| Self { inner })
            .map_err(|e| core_error(py, &e))
    }

    /// truncate(n) -> ModalModel with the first n modes.
    fn truncate(&self, py: Python<'_>, n: &Bound<'_, PyAny>) -> PyResult<Self> {
        let n = usize_arg(n, "n")?;
        self.inner
            .truncate(n)
            .map(|inner| Self { inner })
            .map_err(|e| core_error(py, &e))
    }

    /// Mode numbers of rigid-body modes (below 1e-3 Hz).
    fn rigid_body_modes(&self) -> Vec<u32> {
        self.inner.rigid_body_modes()
    }

    /// with_damping(damping, mode=None) -> a copy with the damping ratio set
    /// on one mode (by number) or, with mode=None, on every mode.
    #[pyo3(signature = (damping, mode=None))]
    fn with_damping(&self, py: Python<'_>, damping: f64, mode: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let mode = mode.map(|m| mode_arg(m, "mode")).transpose()?;
        let mut inner = self.inner.clone();
        match mode {
            Some(n) => inner.set_damping(n, damping),
            None => inner.set_damping_all(damping),
        }
        .map_err(|e| core_error(py, &e))?;
        Ok(Self { inner })
    }

    /// state_space(actuators=(), sensors=(), disturbances=(), modes=None) -> StateSpace
    ///
    /// actuators / disturbances: items (node, dof), (node, dof, weight) or
    /// {"name": str, "entries": [(node, dof, weight), ...]} (a moment couple
    /// or a distributed load).
    /// sensors: items (node, dof, quantity), (node, dof, quantity, gain) or
    /// {"name", "quantity", "gain", "entries"}; quantity is "displacement",
    /// "velocity" or "acceleration".
    /// modes: mode numbers to keep (default: all).
    #[pyo3(signature = (actuators=None, sensors=None, disturbances=None, modes=None))]
    fn state_space(
        &self,
        py: Python<'_>,
        actuators: Option<&Bound<'_, PyAny>>,
        sensors: Option<&Bound<'_, PyAny>>,
        disturbances: Option<&Bound<'_, PyAny>>,
        modes: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyStateSpace> {
        let modes = modes.map(|m| modes_arg(m, "modes")).transpose()?;
        let act = load_patterns(actuators, "actuators")?;
        let dist = load_patterns(disturbances, "disturbances")?;
        let sens = sensor_list(sensors)?;
        let spec = PlantSpec {
            modes: modes.as_deref(),
            actuators: &act,
            disturbances: &dist,
            sensors: &sens,
        };
        ModalPlant::new(&self.inner, &spec)
            .map(|plant| PyStateSpace { plant })
            .map_err(|e| core_error(py, &e))
    }

    fn __repr__(&self) -> String {
        let f = self.inner.frequencies_hz();
        let shown: Vec<String> = f.iter().take(6).map(|v| format!("{v:.3}")).collect();
        format!(
            "ModalModel({} modes [{}{}] Hz, {} nodes, dofs [{}])",
            f.len(),
            shown.join(", "),
            if f.len() > 6 { ", ..." } else { "" },
            self.inner.n_nodes(),
            self.dofs().join(", ")
        )
    }
}

fn items<'py>(obj: Option<&Bound<'py, PyAny>>, what: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    match obj {
        None => Ok(vec![]),
        Some(o) => o
            .try_iter()
            .map_err(|_| PyTypeError::new_err(format!("{what}: expected a list")))?
            .collect(),
    }
}

fn entry(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<PatternEntry> {
    let t = obj
        .cast::<PyTuple>()
        .map(|t| t.to_list())
        .or_else(|_| obj.cast::<PyList>().cloned())
        .map_err(|_| PyTypeError::new_err(format!("{what}: an entry must be (node, dof, weight)")))?;
    if t.len() != 3 {
        return Err(input_error(
            obj.py(),
            format!("{what}: an entry must be (node, dof, weight), got {} items", t.len()),
        ));
    }
    Ok(PatternEntry {
        node: parse_node(&t.get_item(0)?, what)?,
        dof: parse_dof(&t.get_item(1)?, what)?,
        weight: number(&t.get_item(2)?, what, "weight")?,
    })
}

/// A float item `key` of `what` (a weight or a gain).
fn number(obj: &Bound<'_, PyAny>, what: &str, key: &str) -> PyResult<f64> {
    obj.extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: {key} must be a number")))
}

/// The keys of a load pattern dict and of a sensor dict.
const PATTERN_KEYS: &[&str] = &["name", "entries"];
const SENSOR_KEYS: &[&str] = &["name", "quantity", "gain", "entries"];

/// A pattern dict's "name" and "entries"; any key not in `keys` is an
/// `InputError` naming it and the known keys (a typo such as "weigth"
/// must not be ignored).
fn dict_entries(d: &Bound<'_, PyDict>, what: &str, keys: &[&str]) -> PyResult<(Option<String>, Vec<PatternEntry>)> {
    let py = d.py();
    for key in d.keys() {
        let k: String = key.str()?.to_string();
        if !keys.contains(&k.as_str()) {
            return Err(core_error(
                py,
                &ArgumentError::unknown_name(format!("{what} key"), &k, keys),
            ));
        }
    }
    let name = d
        .get_item("name")?
        .map(|n| n.extract())
        .transpose()
        .map_err(|_| PyTypeError::new_err(format!("{what}: \"name\" must be a string")))?;
    let entries = d
        .get_item("entries")?
        .ok_or_else(|| input_error(py, format!("{what}: a pattern dict needs \"entries\"")))?;
    let entries = items(Some(&entries), what)?
        .iter()
        .enumerate()
        .map(|(i, e)| entry(e, &format!("{what}[\"entries\"][{i}]")))
        .collect::<PyResult<_>>()?;
    Ok((name, entries))
}

pub(crate) fn tuple_items<'py>(obj: &Bound<'py, PyAny>, what: &str, shape: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let t: Vec<Bound<'py, PyAny>> = obj
        .try_iter()
        .map_err(|_| PyTypeError::new_err(format!("{what}: each item must be {shape}")))?
        .collect::<PyResult<_>>()?;
    Ok(t)
}

fn load_patterns(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Vec<LoadPattern>> {
    let mut out = Vec::new();
    for (k, item) in items(obj, what)?.iter().enumerate() {
        let label = format!("{what}[{k}]");
        if let Ok(d) = item.cast::<PyDict>() {
            let (name, entries) = dict_entries(d, &label, PATTERN_KEYS)?;
            out.push(LoadPattern::new(name.unwrap_or_else(|| format!("{what}{k}")), entries));
            continue;
        }
        let t = tuple_items(item, &label, "(node, dof) or (node, dof, weight)")?;
        if !(2..=3).contains(&t.len()) {
            return Err(input_error(
                item.py(),
                format!(
                    "{label}: expected (node, dof) or (node, dof, weight), got {} items",
                    t.len()
                ),
            ));
        }
        let node = parse_node(&t[0], &label)?;
        let dof = parse_dof(&t[1], &label)?;
        let weight = if t.len() == 3 {
            number(&t[2], &label, "weight")?
        } else {
            1.0
        };
        out.push(LoadPattern::new(
            format!("{dof}@{node}"),
            vec![PatternEntry { node, dof, weight }],
        ));
    }
    Ok(out)
}

pub(crate) fn parse_quantity(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Quantity> {
    let s: String = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: quantity must be a string")))?;
    parse_name(obj.py(), what, &s)
}

fn sensor_list(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Sensor>> {
    let mut out = Vec::new();
    for (k, item) in items(obj, "sensors")?.iter().enumerate() {
        let label = format!("sensors[{k}]");
        if let Ok(d) = item.cast::<PyDict>() {
            let (name, entries) = dict_entries(d, &label, SENSOR_KEYS)?;
            let quantity = parse_quantity(
                &d.get_item("quantity")?
                    .ok_or_else(|| input_error(item.py(), format!("{label}: needs \"quantity\"")))?,
                &label,
            )?;
            let gain = d
                .get_item("gain")?
                .map(|g| number(&g, &label, "gain"))
                .transpose()?
                .unwrap_or(1.0);
            out.push(Sensor {
                name: name.unwrap_or_else(|| format!("sensor{k}")),
                quantity,
                gain,
                entries,
            });
            continue;
        }
        let t = tuple_items(item, &label, "(node, dof, quantity) or (node, dof, quantity, gain)")?;
        if !(3..=4).contains(&t.len()) {
            return Err(input_error(
                item.py(),
                format!(
                    "{label}: expected (node, dof, quantity) or (node, dof, quantity, gain), got {} items",
                    t.len()
                ),
            ));
        }
        let node = parse_node(&t[0], &label)?;
        let dof = parse_dof(&t[1], &label)?;
        let quantity = parse_quantity(&t[2], &label)?;
        let mut s = Sensor::point(format!("{}:{dof}@{node}", quantity.as_str()), node, dof, quantity);
        if t.len() == 4 {
            s.gain = number(&t[3], &label, "gain")?;
        }
        out.push(s);
    }
    Ok(out)
}

/// The modal state space x' = A x + B u + B_w w, y = C x + D u + D_w w with
/// x = [eta; eta_dot] (thesis eq. 3.18-3.22).
#[pyclass(name = "StateSpace", module = "modalspace")]
#[derive(Clone)]
pub struct PyStateSpace {
    pub plant: ModalPlant,
}

#[pymethods]
impl PyStateSpace {
    /// (2m, 2m) state matrix.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.plant.a())
    }
    /// (2m, n_actuators) input matrix.
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.plant.b())
    }
    /// (n_sensors, 2m) output matrix.
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.plant.c())
    }
    /// (n_sensors, n_actuators) feedthrough.
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.plant.d())
    }
    /// (2m, n_disturbances) disturbance input matrix.
    #[getter(B_w)]
    fn b_w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.plant.b_w())
    }
    /// (n_sensors, n_disturbances) disturbance feedthrough.
    #[getter(D_w)]
    fn d_w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.plant.d_w())
    }
    /// Mode numbers in state order.
    #[getter]
    fn mode_numbers(&self) -> Vec<u32> {
        self.plant.mode_numbers().to_vec()
    }
    /// Natural frequencies (rad/s) in state order.
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, self.plant.omega())
    }
    /// Damping ratios in state order.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, self.plant.damping())
    }
    /// Actuator names, in input order.
    #[getter]
    fn actuator_names(&self) -> Vec<String> {
        self.plant.actuator_names().to_vec()
    }
    /// Disturbance names, in input order.
    #[getter]
    fn disturbance_names(&self) -> Vec<String> {
        self.plant.disturbance_names().to_vec()
    }
    /// Sensor names, in output order.
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.plant.sensor_names().to_vec()
    }
    /// Number of states 2m.
    #[getter]
    fn n_states(&self) -> usize {
        self.plant.n_states()
    }

    /// split(controlled) -> (controlled StateSpace, residual StateSpace or None)
    ///
    /// Thesis 4.4: the plant of the controlled modes and of the rest.
    fn split(&self, py: Python<'_>, controlled: &Bound<'_, PyAny>) -> PyResult<(PyStateSpace, Option<PyStateSpace>)> {
        let controlled = modes_arg(controlled, "controlled")?;
        let (c, r) = self.plant.split(&controlled).map_err(|e| core_error(py, &e))?;
        Ok((PyStateSpace { plant: c }, r.map(|plant| PyStateSpace { plant })))
    }

    /// to_scipy() -> scipy.signal.StateSpace(A, B, C, D) (control input only).
    fn to_scipy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let signal = py.import("scipy.signal")?;
        signal
            .getattr("StateSpace")?
            .call1((self.a(py), self.b(py), self.c(py), self.d(py)))
    }

    /// to_control() -> control.StateSpace(A, B, C, D) (python-control).
    fn to_control<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let control = py.import("control")?;
        control
            .getattr("ss")?
            .call1((self.a(py), self.b(py), self.c(py), self.d(py)))
    }

    fn __repr__(&self) -> String {
        format!(
            "StateSpace({} states, modes {:?}, {} actuators, {} disturbances, {} sensors)",
            self.plant.n_states(),
            self.plant.mode_numbers(),
            self.plant.actuator_names().len(),
            self.plant.disturbance_names().len(),
            self.plant.sensor_names().len()
        )
    }
}

/// read_model(path) -> (ModalModel, report): a modal model from any
/// supported file (UFF/UNV, Nastran f06/pch, CalculiX frd (+dat), NPZ, JSON,
/// CSV; the format is detected from the content). `report` is a dict:
/// "format", "mass_normalisation" ("stated", "rescaled" or "unknown"),
/// "modal_masses" (when rescaled), "coordinate_systems" ("global",
/// "transformed-to-global" or "local") with "local_nodes", "notes", and
/// "incomplete": what the reader found missing (fewer records than the
/// file's own structure implies, e.g. a truncated file), each also issued
/// as a `UserWarning`; with `strict=True` that is an `InputError` instead.
#[pyfunction]
#[pyo3(signature = (path, strict = false))]
pub fn read_model<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    strict: bool,
) -> PyResult<(PyModalModel, Bound<'py, PyDict>)> {
    use modal_core::io::{CoordinateSystems, IoError, MassNormalisation};
    let read = || {
        let (m, r) = modal_core::io::read_model(&path)?;
        Ok::<_, IoError>((m, if strict { r.strict()? } else { r }))
    };
    let (inner, report) = py.detach(read).map_err(|e| match e {
        IoError::Io(_) => pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display())),
        _ => core_error_at(py, &path.display().to_string(), &e),
    })?;
    for w in &report.incomplete {
        let msg = std::ffi::CString::new(format!("{}: incomplete file: {w}", path.display()))
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &msg, 1)?;
    }
    let d = PyDict::new(py);
    d.set_item("format", format!("{:?}", report.format))?;
    match &report.mass_normalisation {
        MassNormalisation::Stated => d.set_item("mass_normalisation", "stated")?,
        MassNormalisation::Rescaled { modal_masses } => {
            d.set_item("mass_normalisation", "rescaled")?;
            d.set_item("modal_masses", modal_masses.clone())?;
        }
        MassNormalisation::Unknown => d.set_item("mass_normalisation", "unknown")?,
    }
    let (kind, nodes) = match &report.coordinate_systems {
        CoordinateSystems::Global => ("global", vec![]),
        CoordinateSystems::TransformedToGlobal { nodes } => ("transformed-to-global", nodes.clone()),
        CoordinateSystems::Local { nodes } => ("local", nodes.clone()),
    };
    d.set_item("coordinate_systems", kind)?;
    d.set_item("local_nodes", nodes)?;
    d.set_item("notes", report.notes.clone())?;
    d.set_item("incomplete", report.incomplete.clone())?;
    Ok((PyModalModel { inner }, d))
}
