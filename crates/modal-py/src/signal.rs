//! `Signal`: the input signals of a simulation (modal-core's
//! `sim::Signal`), built by named constructors with units in the names.

use crate::convert::{f64_vector, input_error, u64_arg};
use modal_core::sim::{ChirpKind, Signal};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyAny;

/// A scalar input signal w(t) (N or N m), zero before its start time.
/// Build one with `Signal.step`, `.impulse`, `.sine`, `.chirp`, `.sampled`
/// or `.white_noise`; `signal(t)` evaluates it at times t (s).
#[pyclass(name = "Signal", module = "modalspace", frozen)]
#[derive(Clone)]
pub struct PySignal {
    pub(crate) inner: Signal,
}

/// `value` of parameter `name` when finite (and > 0 if `positive`).
fn finite(py: Python<'_>, name: &str, value: f64, positive: bool) -> PyResult<f64> {
    if !value.is_finite() || (positive && value <= 0.0) {
        let need = if positive { "finite and > 0" } else { "finite" };
        return Err(input_error(py, format!("{name}: must be {need}, got {value}")));
    }
    Ok(value)
}

#[pymethods]
impl PySignal {
    /// Signal.step(amplitude_n=1.0, *, t0_s=0.0): amplitude_n (N) from t0_s (s) on.
    #[staticmethod]
    #[pyo3(signature = (amplitude_n=1.0, *, t0_s=0.0))]
    fn step(py: Python<'_>, amplitude_n: f64, t0_s: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Signal::Step {
                amplitude: finite(py, "amplitude_n", amplitude_n, false)?,
                t0: finite(py, "t0_s", t0_s, false)?,
            },
        })
    }

    /// Signal.impulse(area_ns=1.0, *, t0_s=0.0): a Dirac impulse of area_ns
    /// (N s) at t0_s (s), applied exactly by the simulator as a jump of the
    /// modal velocities at the first step time >= t0_s. Its value is 0.
    #[staticmethod]
    #[pyo3(signature = (area_ns=1.0, *, t0_s=0.0))]
    fn impulse(py: Python<'_>, area_ns: f64, t0_s: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Signal::Impulse {
                area: finite(py, "area_ns", area_ns, false)?,
                t0: finite(py, "t0_s", t0_s, false)?,
            },
        })
    }

    /// Signal.sine(frequency_hz, amplitude_n=1.0, *, phase_rad=0.0, t0_s=0.0):
    /// amplitude_n sin(2 pi frequency_hz (t - t0_s) + phase_rad) from t0_s on.
    #[staticmethod]
    #[pyo3(signature = (frequency_hz, amplitude_n=1.0, *, phase_rad=0.0, t0_s=0.0))]
    fn sine(py: Python<'_>, frequency_hz: f64, amplitude_n: f64, phase_rad: f64, t0_s: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Signal::Sine {
                amplitude: finite(py, "amplitude_n", amplitude_n, false)?,
                frequency_hz: finite(py, "frequency_hz", frequency_hz, false)?,
                phase_rad: finite(py, "phase_rad", phase_rad, false)?,
                t0: finite(py, "t0_s", t0_s, false)?,
            },
        })
    }

    /// Signal.chirp(f0_hz, f1_hz, duration_s, amplitude_n=1.0, *, kind="linear", t0_s=0.0):
    /// a swept sine from f0_hz at t0_s to f1_hz at t0_s + duration_s (the
    /// sweep law continues after), as Simulink's chirp. kind "linear":
    /// f(t) = f0 + (f1 - f0) t / duration; "log": f0 (f1 / f0)^(t / duration)
    /// (both frequencies > 0).
    #[staticmethod]
    #[pyo3(signature = (f0_hz, f1_hz, duration_s, amplitude_n=1.0, *, kind="linear", t0_s=0.0))]
    fn chirp(
        py: Python<'_>,
        f0_hz: f64,
        f1_hz: f64,
        duration_s: f64,
        amplitude_n: f64,
        kind: &str,
        t0_s: f64,
    ) -> PyResult<Self> {
        let kind = match kind {
            "linear" => ChirpKind::Linear,
            "log" | "logarithmic" => ChirpKind::Logarithmic,
            _ => {
                return Err(input_error(
                    py,
                    format!("kind: expected \"linear\" or \"log\", got {kind:?}"),
                ))
            }
        };
        let positive = kind == ChirpKind::Logarithmic;
        Ok(Self {
            inner: Signal::Chirp {
                amplitude: finite(py, "amplitude_n", amplitude_n, false)?,
                f0_hz: finite(py, "f0_hz", f0_hz, positive)?,
                f1_hz: finite(py, "f1_hz", f1_hz, positive)?,
                t1: finite(py, "duration_s", duration_s, true)?,
                kind,
                t0: finite(py, "t0_s", t0_s, false)?,
            },
        })
    }

    /// Signal.sampled(values, dt_s, *, t0_s=0.0): samples values[i] (N) at
    /// t0_s + i dt_s, linearly interpolated (as scipy.signal.lsim), the last
    /// value held after the end. values: (n,) float64, n >= 1, finite.
    #[staticmethod]
    #[pyo3(signature = (values, dt_s, *, t0_s=0.0))]
    fn sampled(py: Python<'_>, values: &Bound<'_, PyAny>, dt_s: f64, t0_s: f64) -> PyResult<Self> {
        Ok(Self {
            inner: sampled_signal(py, f64_vector(values, "values")?, "values", dt_s, t0_s)?,
        })
    }

    /// Signal.white_noise(psd_n2s, sample_time_s, *, seed=0): band-limited
    /// white noise as Simulink's block: held over sample_time_s (s), each
    /// value normal with variance psd_n2s / sample_time_s (psd in N^2 s).
    /// Seeded and counter-based: the same seed gives the same values.
    #[staticmethod]
    #[pyo3(signature = (psd_n2s, sample_time_s, *, seed=None))]
    fn white_noise(
        py: Python<'_>,
        psd_n2s: f64,
        sample_time_s: f64,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let seed = seed.map(|s| u64_arg(s, "seed")).transpose()?.unwrap_or(0);
        if !(psd_n2s.is_finite() && psd_n2s >= 0.0) {
            return Err(input_error(
                py,
                format!("psd_n2s: must be finite and >= 0, got {psd_n2s}"),
            ));
        }
        Ok(Self {
            inner: Signal::WhiteNoise {
                psd: psd_n2s,
                sample_time: finite(py, "sample_time_s", sample_time_s, true)?,
                seed,
            },
        })
    }

    /// signal(t) -> (n,) values (N) at the times t (s), (n,) or scalar.
    fn __call__<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = f64_vector(t, "t")?;
        let v: Vec<f64> = t.iter().map(|&t| self.inner.value(t)).collect();
        Ok(PyArray1::from_vec(py, v))
    }

    fn __repr__(&self) -> String {
        match &self.inner {
            Signal::Sampled { t0, dt, values } => {
                format!("Signal.sampled({} values, dt_s={dt}, t0_s={t0})", values.len())
            }
            s => format!("Signal({s:?})"),
        }
    }
}

/// A `Signal::Sampled` after checking its samples (finite, as converted:
/// at least one) and spacing.
pub(crate) fn sampled_signal(py: Python<'_>, values: Vec<f64>, name: &str, dt_s: f64, t0_s: f64) -> PyResult<Signal> {
    if values.is_empty() {
        return Err(input_error(py, format!("{name}: empty (need at least one sample)")));
    }
    Ok(Signal::Sampled {
        t0: finite(py, "t0_s", t0_s, false)?,
        dt: finite(py, "dt_s", dt_s, true)?,
        values,
    })
}
