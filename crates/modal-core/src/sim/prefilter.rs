//! Sensor prefilters in the simulated loop: every measurement passes
//! through its own [`Sos`] cascade (the runtime block) before a discrete
//! controller sees it.

use crate::runtime::sos::Sos;
use crate::runtime::ControllerStep;

/// A discrete controller behind per-sensor SOS prefilters (`S` sections
/// each), sampled at the controller's rate.
pub struct PrefilteredController<'a, const S: usize> {
    inner: &'a mut dyn ControllerStep<f64>,
    filters: Vec<Sos<f64, S>>,
    filtered: Vec<f64>,
}

impl<'a, const S: usize> PrefilteredController<'a, S> {
    /// `inner` behind one copy of `filter` per measurement.
    pub fn new(inner: &'a mut dyn ControllerStep<f64>, filter: Sos<f64, S>) -> Self {
        let n = inner.n_inputs();
        Self {
            inner,
            filters: vec![filter; n],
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
        for ((o, f), y) in self.filtered.iter_mut().zip(&mut self.filters).zip(measurements) {
            *o = f.process(*y);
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
