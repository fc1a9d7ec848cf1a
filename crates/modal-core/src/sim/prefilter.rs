//! Sensor prefilters in the simulated loop: every measurement passes
//! through its own [`Sos`] cascade (the runtime block) before a discrete
//! controller sees it.

use crate::runtime::sos::Sos;
use crate::runtime::ControllerStep;

/// A discrete controller behind per-sensor SOS prefilters (`S` sections
/// each), sampled at the controller's rate.
pub struct PrefilteredController<'a, const S: usize> {
    inner: &'a mut dyn ControllerStep<f64>,
    /// `sections` cascaded blocks per measurement, measurement by measurement.
    filters: Vec<Sos<f64, S>>,
    sections: usize,
    filtered: Vec<f64>,
}

impl<'a, const S: usize> PrefilteredController<'a, S> {
    /// `inner` behind one copy of `filter` per measurement.
    pub fn new(inner: &'a mut dyn ControllerStep<f64>, filter: Sos<f64, S>) -> Self {
        let n = inner.n_inputs();
        Self {
            inner,
            filters: vec![filter; n],
            sections: 1,
            filtered: vec![0.0; n],
        }
    }
}

impl<'a> PrefilteredController<'a, 1> {
    /// `inner` behind the cascade of `rows` ([b0, b1, b2, a0, a1, a2] each,
    /// as [`Butterworth::sos`](crate::analysis::filters::Butterworth::sos)
    /// gives them; any number) on every measurement.
    pub fn from_rows(inner: &'a mut dyn ControllerStep<f64>, rows: &[[f64; 6]]) -> Self {
        let n = inner.n_inputs();
        let cascade: Vec<Sos<f64, 1>> = rows.iter().map(|r| Sos::from_rows(&[*r])).collect();
        Self {
            inner,
            filters: (0..n).flat_map(|_| cascade.iter().copied()).collect(),
            sections: rows.len(),
            filtered: vec![0.0; n],
        }
    }
}

impl<const S: usize> ControllerStep<f64> for PrefilteredController<'_, S> {
    fn n_inputs(&self) -> usize {
        self.filtered.len()
    }
    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    fn step(&mut self, measurements: &[f64], forces_out: &mut [f64]) {
        let s = self.sections;
        for (i, (o, y)) in self.filtered.iter_mut().zip(measurements).enumerate() {
            *o = self.filters[i * s..(i + 1) * s]
                .iter_mut()
                .fold(*y, |v, f| f.process(v));
        }
        self.inner.step(&self.filtered, forces_out);
    }
    fn reset(&mut self) {
        self.filters.iter_mut().for_each(Sos::reset);
        self.inner.reset();
    }
    fn estimate(&self) -> &[f64] {
        self.inner.estimate()
    }
}
