//! The robustness analysis (modal-core `analysis::robust`): argument
//! conversion only. The orchestration over threads or a Dask cluster is in
//! `python/modalspace/robust.py`; every sample is computed here, by index.

use crate::beyond::butterworth;
use crate::convert::{computation_error, input_error, vector_to_numpy};
use crate::convert::{core_error, modes_arg, parse_name, u64_arg, usize_arg};
use crate::design::{gain_of, PyObserver};
use crate::model::PyStateSpace;
use modal_core::analysis::robust::{
    DiskMargin, DistributionKind, LoopController, Param, Percentiles, Perturbation, RobustError, RobustOptions,
    RobustProblem, Sample, SampledController, ShiftMargin, Uncertainty,
};
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::plant::widen_gain;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyBytes, PyDict, PyList, PyTuple};

pub(crate) fn robust_error(py: Python<'_>, e: RobustError) -> PyErr {
    core_error(py, &e)
}

/// One kind of error: a bound (uniform), or a dict {"bound", "distribution",
/// "sigma"} (normal: bound defaults to 3 sigma).
fn param(py: Python<'_>, key: &str, v: &Bound<'_, PyAny>) -> PyResult<Param> {
    let bad = |why: String| input_error(py, format!("uncertainty[{key:?}]: {why}"));
    if let Ok(b) = v.extract::<f64>() {
        return Ok(Param::uniform(b));
    }
    let d = v
        .cast::<PyDict>()
        .map_err(|_| bad("expected a bound (float) or a dict with \"bound\", \"distribution\", \"sigma\"".into()))?;
    for k in d.keys() {
        let k: String = k.extract().unwrap_or_default();
        if !["bound", "distribution", "sigma"].contains(&k.as_str()) {
            return Err(bad(format!(
                "unknown key {k:?}: expected \"bound\", \"distribution\", \"sigma\""
            )));
        }
    }
    let get = |name: &str| -> PyResult<Option<f64>> {
        match d.get_item(name)? {
            None => Ok(None),
            Some(x) => x
                .extract::<f64>()
                .map(Some)
                .map_err(|_| bad(format!("{name}: expected a float"))),
        }
    };
    let dist = match d.get_item("distribution")? {
        None => DistributionKind::Uniform,
        Some(x) => {
            let name: String = x
                .extract()
                .map_err(|_| bad("distribution: expected \"uniform\" or \"normal\"".into()))?;
            parse_name(py, &format!("uncertainty[{key:?}][\"distribution\"]"), &name)?
        }
    };
    match dist {
        DistributionKind::Uniform => Ok(Param::uniform(
            get("bound")?.ok_or_else(|| bad("a uniform distribution needs \"bound\"".into()))?,
        )),
        DistributionKind::Normal => {
            let sigma = get("sigma")?.ok_or_else(|| bad("a normal distribution needs \"sigma\"".into()))?;
            Ok(Param::normal(sigma, get("bound")?.unwrap_or(3.0 * sigma)))
        }
    }
}

fn uncertainty(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Uncertainty, Option<modal_core::plant::ModalPlant>)> {
    let mut u = Uncertainty::default();
    let mut residual = None;
    let Some(obj) = obj else { return Ok((u, None)) };
    let d = obj
        .cast::<PyDict>()
        .map_err(|_| PyTypeError::new_err("uncertainty: expected a dict"))?;
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| input_error(py, "uncertainty: keys must be strings"))?;
        let slot = match key.as_str() {
            "frequency" => &mut u.frequency,
            "damping" => &mut u.damping,
            "actuator_shape" => &mut u.actuator_shape,
            "sensor_shape" => &mut u.sensor_shape,
            "actuator_gain" => &mut u.actuator_gain,
            "sensor_gain" => &mut u.sensor_gain,
            "delay_s" => &mut u.delay_s,
            "residual_modes" => {
                let p = v.cast::<PyStateSpace>().map_err(|_| {
                    PyTypeError::new_err(
                        "uncertainty[\"residual_modes\"]: expected a StateSpace built with more modes (same actuators and sensors)",
                    )
                })?;
                residual = Some(p.borrow().plant.clone());
                continue;
            }
            other => {
                return Err(input_error(
                    py,
                    format!(
                        "uncertainty: unknown key {other:?}: expected frequency, damping, actuator_shape, sensor_shape, actuator_gain, sensor_gain, delay_s, residual_modes"
                    ),
                ))
            }
        };
        *slot = param(py, &key, &v)?;
    }
    u.validate().map_err(|e| core_error(py, &e))?;
    Ok((u, residual))
}

/// A designed loop and its model error, ready for margins and samples
/// (modalspace.robustness builds it; picklable, so Dask can ship it).
#[pyclass(name = "RobustProblem", module = "modalspace")]
pub struct PyRobustProblem {
    inner: RobustProblem,
    actuators: Vec<String>,
}

fn opt(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

fn shift<'py>(py: Python<'py>, s: &ShiftMargin) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, [opt(s.low), opt(s.high)])
}

fn disk<'py>(py: Python<'py>, d: &DiskMargin) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("alpha", d.alpha)?;
    out.set_item("gain", (d.gain.0, d.gain.1))?;
    out.set_item("gain_db", (20.0 * d.gain.0.log10(), 20.0 * d.gain.1.log10()))?;
    out.set_item("phase_deg", d.phase_deg)?;
    out.set_item("frequency_hz", d.frequency_hz)?;
    Ok(out)
}

fn percentiles<'py>(py: Python<'py>, p: &Percentiles) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("p5", p.p5)?;
    d.set_item("p50", p.p50)?;
    d.set_item("p95", p.p95)?;
    Ok(d)
}

fn perturbation_dict<'py>(py: Python<'py>, p: &Perturbation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("frequency", p.frequency.clone())?;
    d.set_item("damping", p.damping.clone())?;
    d.set_item("actuator_shape", p.actuator_shape.clone())?;
    d.set_item("sensor_shape", p.sensor_shape.clone())?;
    d.set_item("actuator_gain", p.actuator_gain.clone())?;
    d.set_item("sensor_gain", p.sensor_gain.clone())?;
    d.set_item("delay_s", p.delay_s)?;
    Ok(d)
}

fn column<'py, T: Copy + numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    v.into_pyarray(py)
}

#[pymethods]
impl PyRobustProblem {
    #[new]
    #[pyo3(signature = (plant, controller, observer=None, *, uncertainty=None, prefilter=None, controlled=None, disturbance=None, sensor=None, reductions=true, shift_range=(0.5, 2.0), threads=None, sample_time_s=None))]
    fn new(
        py: Python<'_>,
        plant: &PyStateSpace,
        controller: &Bound<'_, PyAny>,
        observer: Option<PyRef<'_, PyObserver>>,
        uncertainty: Option<&Bound<'_, PyAny>>,
        prefilter: Option<&Bound<'_, PyDict>>,
        controlled: Option<&Bound<'_, PyAny>>,
        disturbance: Option<&Bound<'_, PyAny>>,
        sensor: Option<&Bound<'_, PyAny>>,
        reductions: bool,
        shift_range: (f64, f64),
        threads: Option<&Bound<'_, PyAny>>,
        sample_time_s: Option<f64>,
    ) -> PyResult<Self> {
        let controlled = controlled.map(|c| modes_arg(c, "controlled")).transpose()?;
        let disturbance = disturbance
            .map(|d| usize_arg(d, "disturbance"))
            .transpose()?
            .unwrap_or(0);
        let sensor = sensor.map(|s| usize_arg(s, "sensor")).transpose()?.unwrap_or(0);
        let threads = threads.map(|t| usize_arg(t, "threads")).transpose()?.unwrap_or(0);
        let (k_c, modes) = gain_of(controller).ok_or_else(|| {
            PyTypeError::new_err(format!(
                "controller: expected an ImscDesign or StateFeedback, got {}",
                controller.get_type().name().map(|n| n.to_string()).unwrap_or_default()
            ))
        })?;
        let (u, residual) = self::uncertainty(py, uncertainty)?;
        let filter = match prefilter {
            None => None,
            Some(d) => {
                let order = usize_arg(
                    &d.get_item("order")?
                        .ok_or_else(|| input_error(py, "prefilter: needs \"order\""))?,
                    "prefilter[\"order\"]",
                )?;
                let cutoff = d
                    .get_item("cutoff_hz")?
                    .ok_or_else(|| input_error(py, "prefilter: needs \"cutoff_hz\""))?;
                let btype: String = match d.get_item("btype")? {
                    None => "lowpass".into(),
                    Some(b) => b.extract()?,
                };
                let f = butterworth(py, order, &cutoff, &btype)?;
                Some(f.analog().map_err(|e| input_error(py, format!("prefilter: {e}")))?)
            }
        };
        let (state_modes, k, l) = match &observer {
            None => (modes.clone(), k_c, None),
            Some(o) => {
                let k = widen_gain(&k_c, &modes, &o.inner.modes).ok_or_else(|| {
                    input_error(
                        py,
                        format!(
                            "observer: its modes {:?} must include every controlled mode {:?}",
                            o.inner.modes, modes
                        ),
                    )
                })?;
                (o.inner.modes.clone(), k, Some(o.inner.l.clone()))
            }
        };
        let ctrl = LoopController::new(&plant.plant, &state_modes, &k, l.as_ref(), filter.as_ref())
            .map_err(|e| robust_error(py, e))?;
        let options = RobustOptions {
            shift_range,
            disturbance,
            sensor,
            reductions,
            threads,
            ..Default::default()
        };
        let controlled = controlled.unwrap_or(modes);
        let mut inner = RobustProblem::new(&plant.plant, residual.as_ref(), ctrl, &controlled, u, options)
            .map_err(|e| robust_error(py, e))?;
        if let Some(ts) = sample_time_s {
            let Some(o) = &observer else {
                return Err(input_error(py, "sample_time_s: the sampled loop needs an observer"));
            };
            if prefilter.is_some() {
                return Err(input_error(
                    py,
                    "sample_time_s: the sampled loop with a prefilter is not supported (analyse the analog loop)",
                ));
            }
            if !(ts.is_finite() && ts > 0.0) {
                return Err(input_error(
                    py,
                    format!("sample_time_s: expected finite and > 0, got {ts}"),
                ));
            }
            let (obs_plant, _) = plant
                .plant
                .split(&o.inner.modes)
                .map_err(|e| input_error(py, format!("observer: {e}")))?;
            let d = DiscreteDesign::new(
                &obs_plant,
                &k,
                DiscreteObserverGain::ContinuousPoles(&o.inner.achieved_poles),
                ts,
                &PlaceOptions::default(),
            )
            .map_err(|e| computation_error(py, format!("sample_time_s: discrete observer: {e}")))?;
            let s =
                SampledController::new(ts, &d.ad, &d.bd, &d.ld, &d.cd, &d.dd, &d.k).map_err(|e| robust_error(py, e))?;
            inner = inner.with_sampled(s).map_err(|e| robust_error(py, e))?;
        }
        Ok(Self {
            inner,
            actuators: plant.plant.actuator_names().to_vec(),
        })
    }

    /// Every margin of the nominal loop as a dict (module docs of
    /// modalspace.robustness).
    fn margins<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = py.detach(|| self.inner.margins()).map_err(|e| robust_error(py, e))?;
        let d = PyDict::new(py);
        d.set_item("stable", m.stable)?;
        d.set_item("max_real_part", m.max_real_part)?;
        d.set_item("frequency_shift", shift(py, &m.frequency_shift)?)?;
        let per = PyDict::new(py);
        for (mode, s) in &m.per_mode_shift {
            per.set_item(*mode, shift(py, s)?)?;
        }
        d.set_item("per_mode_shift", per)?;
        d.set_item("delay_s", opt(m.delay_s))?;
        d.set_item("delay_frequency_hz", opt(m.delay_frequency_hz))?;
        let gain = PyDict::new(py);
        let gain_hz = PyDict::new(py);
        for g in &m.gain {
            let name = &self.actuators[g.actuator];
            let db = |x: Option<f64>| x.map_or(f64::NAN, |v| 20.0 * v.log10());
            gain.set_item(name, (db(g.low), db(g.high)))?;
            gain_hz.set_item(name, (opt(g.low_hz), opt(g.high_hz)))?;
        }
        d.set_item("gain_db", gain)?;
        d.set_item("gain_frequency_hz", gain_hz)?;
        match &m.disk {
            Some(x) => d.set_item("disk", disk(py, x)?)?,
            None => d.set_item("disk", py.None())?,
        }
        let per_act = PyDict::new(py);
        for (j, x) in m.disk_per_actuator.iter().enumerate() {
            per_act.set_item(&self.actuators[j], disk(py, x)?)?;
        }
        d.set_item("disk_per_actuator", per_act)?;
        match &m.sampled {
            None => d.set_item("sampled", py.None())?,
            Some(s) => {
                let x = PyDict::new(py);
                x.set_item("sample_time_s", s.sample_time_s)?;
                x.set_item("spectral_radius", s.spectral_radius)?;
                x.set_item("stable", s.stable)?;
                x.set_item("delay_s", opt(s.delay_s))?;
                x.set_item("frequency_shift", shift(py, &s.frequency_shift)?)?;
                d.set_item("sampled", x)?;
            }
        }
        Ok(d)
    }

    /// Samples start .. start + count of the run with `seed` as a dict of
    /// arrays: index, seed, max_real_part, delay_s, stable, reductions_db
    /// (n, n_controlled). The GIL is released.
    fn samples<'py>(
        &self,
        py: Python<'py>,
        seed: &Bound<'py, PyAny>,
        start: &Bound<'py, PyAny>,
        count: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (seed, start, count) = (
            u64_arg(seed, "seed")?,
            u64_arg(start, "start")?,
            usize_arg(count, "count")?,
        );
        let s = crate::interrupt::interruptible(py, || self.inner.samples(seed, start, count))?;
        samples_dict(py, &s, self.inner.controlled().len())
    }

    /// The summary of a run's samples (the dict `samples` returns, for the
    /// whole run).
    fn summarize<'py>(
        &self,
        py: Python<'py>,
        seed: &Bound<'py, PyAny>,
        samples: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let seed = u64_arg(seed, "seed")?;
        let s = samples_from(samples)?;
        let mc = self.inner.summarize(seed, &s);
        let d = PyDict::new(py);
        d.set_item("n_samples", mc.n_samples)?;
        d.set_item("n_unstable", mc.n_unstable)?;
        d.set_item("probability_unstable", mc.probability_unstable)?;
        d.set_item("confidence_95", mc.confidence_95)?;
        d.set_item("max_real_part", percentiles(py, &mc.max_real_part)?)?;
        let red = PyDict::new(py);
        for (m, p) in &mc.reductions_db {
            red.set_item(*m, percentiles(py, p)?)?;
        }
        d.set_item("reductions_db", red)?;
        match &mc.worst {
            None => d.set_item("worst", py.None())?,
            Some(w) => {
                let wd = PyDict::new(py);
                wd.set_item("index", w.index)?;
                wd.set_item("seed", w.seed)?;
                wd.set_item("max_real_part", w.max_real_part)?;
                wd.set_item("delay_s", w.delay_s)?;
                wd.set_item("stable", w.stable)?;
                wd.set_item(
                    "perturbation",
                    perturbation_dict(py, &self.inner.sample_perturbation(w.seed))?,
                )?;
                d.set_item("worst", wd)?;
            }
        }
        Ok(d)
    }

    /// The worst case over the uncertainty box, searched from the sample of
    /// seed `seed`.
    fn worst_case<'py>(&self, py: Python<'py>, seed: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let seed = u64_arg(seed, "seed")?;
        let start = self.inner.sample_perturbation(seed);
        let w = py.detach(|| self.inner.worst_case(&start));
        let d = PyDict::new(py);
        d.set_item("max_real_part", w.max_real_part)?;
        d.set_item("stable", w.stable)?;
        d.set_item("spectral_radius", w.spectral_radius)?;
        d.set_item("delay_margin_s", opt(w.delay_margin_s))?;
        d.set_item("evaluations", w.evaluations)?;
        d.set_item("perturbation", perturbation_dict(py, &w.perturbation)?)?;
        Ok(d)
    }

    /// The errors of the sample of seed `seed` (a dict of lists, row-major).
    fn perturbation<'py>(&self, py: Python<'py>, seed: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let seed = u64_arg(seed, "seed")?;
        perturbation_dict(py, &self.inner.sample_perturbation(seed))
    }

    /// The closed-loop eigenvalues of the sample of seed `seed` (1/s), as the
    /// samples computed them.
    fn sample_eigenvalues<'py>(&self, py: Python<'py>, seed: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let seed = u64_arg(seed, "seed")?;
        let e = self.inner.sample_eigenvalues(seed).map_err(|e| robust_error(py, e))?;
        crate::design::complex_to_numpy(py, &e)
    }

    /// The closed-loop state matrix of the sample of seed `seed` (seed None:
    /// the nominal structure).
    #[pyo3(signature = (seed=None))]
    fn closed_matrix<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let seed = seed.map(|s| u64_arg(s, "seed")).transpose()?;
        let p = match seed {
            None => self.inner.nominal().clone(),
            Some(s) => self.inner.perturbed(&self.inner.sample_perturbation(s)),
        };
        Ok(crate::convert::matrix_to_numpy(py, &self.inner.closed_matrix(&p)))
    }

    /// Mode numbers whose reductions are reported.
    #[getter]
    fn controlled(&self) -> Vec<u32> {
        self.inner.controlled().to_vec()
    }

    /// Mode numbers of the structure, in state order.
    #[getter]
    fn modes(&self) -> Vec<u32> {
        self.inner.nominal().mode_numbers.clone()
    }

    /// The whole problem as bytes (`from_bytes` reads them back).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.to_bytes())
    }

    /// A problem written by `to_bytes`.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8], actuators: Vec<String>) -> PyResult<Self> {
        let inner = RobustProblem::from_bytes(data).map_err(|e| robust_error(py, e))?;
        Ok(Self { inner, actuators })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let cls = slf.get_type();
        let ctor = cls.getattr("from_bytes")?;
        let me = slf.borrow();
        let args = PyTuple::new(
            py,
            [
                PyBytes::new(py, &me.inner.to_bytes()).into_any(),
                PyList::new(py, &me.actuators)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [ctor, args.into_any()])
    }
}

fn samples_dict<'py>(py: Python<'py>, s: &[Sample], nc: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", column(py, s.iter().map(|x| x.index).collect()))?;
    d.set_item("seed", column(py, s.iter().map(|x| x.seed).collect()))?;
    d.set_item("max_real_part", column(py, s.iter().map(|x| x.max_real_part).collect()))?;
    d.set_item("delay_s", column(py, s.iter().map(|x| x.delay_s).collect()))?;
    d.set_item("stable", column(py, s.iter().map(|x| x.stable).collect()))?;
    d.set_item(
        "spectral_radius",
        column(py, s.iter().map(|x| x.spectral_radius).collect()),
    )?;
    let flat: Vec<f64> = s.iter().flat_map(|x| x.reductions_db.iter().copied()).collect();
    let arr = vector_to_numpy(py, &flat).reshape([s.len(), nc])?;
    d.set_item("reductions_db", arr)?;
    Ok(d)
}

fn samples_from(d: &Bound<'_, PyDict>) -> PyResult<Vec<Sample>> {
    let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(k)?
            .ok_or_else(|| PyTypeError::new_err(format!("samples: missing {k:?}")))
    };
    let index: Vec<u64> = get("index")?.extract()?;
    let seed: Vec<u64> = get("seed")?.extract()?;
    let alpha: Vec<f64> = get("max_real_part")?.extract()?;
    let delay: Vec<f64> = get("delay_s")?.extract()?;
    let stable: Vec<bool> = get("stable")?.extract()?;
    let rho: Vec<f64> = get("spectral_radius")?.extract()?;
    let red: Vec<Vec<f64>> = get("reductions_db")?.call_method0("tolist")?.extract()?;
    let n = index.len();
    if [seed.len(), alpha.len(), delay.len(), stable.len(), rho.len(), red.len()]
        .iter()
        .any(|&l| l != n)
    {
        return Err(PyTypeError::new_err("samples: arrays of different lengths"));
    }
    Ok((0..n)
        .map(|k| Sample {
            index: index[k],
            seed: seed[k],
            max_real_part: alpha[k],
            delay_s: delay[k],
            stable: stable[k],
            spectral_radius: rho[k],
            reductions_db: red[k].clone(),
        })
        .collect())
}
