//! The runtime's kernels at run-time sizes: a designed controller in one
//! of the runtime's forms, as the simulator and the Python
//! `RuntimeController` run it (the same [`kernel`](crate::runtime::kernel)
//! functions as the firmware, so the same bits).

use crate::runtime::kernel::{
    current_output, current_update, precompute, predictor_step, CurrentMut, CurrentRef, DenseAd, ModalAd, ObserverRef,
    StateMut,
};
use crate::runtime::{ControllerStep, Counters, FaultPolicy, GuardRef, Status};

/// The forms of the discrete controller the runtime runs and the export
/// writes (see the [runtime docs](crate::runtime)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ControllerForm {
    /// Predictor form, dense Ad (`DenseConfig`, `ModalController`).
    #[default]
    DensePredictor,
    /// Predictor form, Ad as one 2x2 block per mode (`ModalBlockConfig`);
    /// needs an Ad that is block diagonal in modal coordinates.
    ModalPredictor,
    /// Current estimator (`CurrentConfig`): the force of sample k uses y_k.
    CurrentEstimator,
}

crate::error::name_enum!(ControllerForm, "form", {
    DensePredictor => "dense" | "dense-predictor",
    ModalPredictor => "modal" | "modal-predictor",
    CurrentEstimator => "current" | "current-estimator",
});

/// A controller configuration of run-time size in the runtime's storage:
/// matrices by columns (f64), limits, sensor ranges and fault policy.
/// Built by [`DiscreteDesign::form_config`](super::DiscreteDesign::form_config).
#[derive(Clone, Debug, PartialEq)]
pub struct FormConfig {
    /// The form.
    pub form: ControllerForm,
    /// Dense Ad by columns (n_x * n_x), or for
    /// [`ControllerForm::ModalPredictor`] the blocks
    /// [p11 (m); p12 (m); p21 (m); p22 (m)].
    pub ad: Vec<f64>,
    /// Bd (n_x, n_u) by columns.
    pub bd: Vec<f64>,
    /// Ld (n_x, n_y) by columns (the current form's Ad M).
    pub ld: Vec<f64>,
    /// Cd (n_y, n_x) by columns.
    pub cd: Vec<f64>,
    /// Dd (n_y, n_u) by columns.
    pub dd: Vec<f64>,
    /// K (n_u, n_x) by columns.
    pub k: Vec<f64>,
    /// Current form: G (n_u, n_y) by columns; empty otherwise.
    pub g: Vec<f64>,
    /// Current form: H (n_u, n_x) by columns; empty otherwise.
    pub h: Vec<f64>,
    /// Force limits (N), n_u.
    pub u_min: Vec<f64>,
    /// Force limits (N), n_u.
    pub u_max: Vec<f64>,
    /// Sensor ranges (sensor units), n_y.
    pub y_min: Vec<f64>,
    /// Sensor ranges (sensor units), n_y.
    pub y_max: Vec<f64>,
    /// The fault policy.
    pub policy: FaultPolicy,
}

impl FormConfig {
    /// (n_x, n_y, n_u).
    pub fn sizes(&self) -> (usize, usize, usize) {
        let nx = match self.form {
            ControllerForm::ModalPredictor => self.ad.len() / 2,
            _ => self.ad.len().isqrt(),
        };
        (nx, self.y_min.len(), self.u_min.len())
    }

    fn guard(&self) -> GuardRef<'_, f64> {
        GuardRef {
            u_min: &self.u_min,
            u_max: &self.u_max,
            y_min: &self.y_min,
            y_max: &self.y_max,
            policy: self.policy,
        }
    }

    /// The kernel view with transition `ad` (built from [`Self::ad`]).
    pub(crate) fn observer<A>(&self, ad: A) -> ObserverRef<'_, f64, A> {
        ObserverRef {
            ad,
            bd: &self.bd,
            ld: &self.ld,
            cd: &self.cd,
            dd: &self.dd,
            k: &self.k,
            guard: self.guard(),
        }
    }
}

/// The runtime controller with run-time sizes: a [`FormConfig`] and its
/// state; [`ControllerStep`] runs the runtime's kernel of the form, as
/// the const-generic configurations do.
#[derive(Clone, Debug)]
pub struct DynController {
    config: FormConfig,
    x: Vec<f64>,
    x_next: Vec<f64>,
    innov: Vec<f64>,
    u_last: Vec<f64>,
    v: Vec<f64>,
    y: Vec<f64>,
    fault: bool,
    counters: Counters,
    status: Status,
}

impl DynController {
    /// A controller running `config` from a zero state.
    pub fn new(config: FormConfig) -> Self {
        let (nx, ny, nu) = config.sizes();
        Self {
            config,
            x: vec![0.0; nx],
            x_next: vec![0.0; nx],
            innov: vec![0.0; ny],
            u_last: vec![0.0; nu],
            v: vec![0.0; nu],
            y: vec![0.0; ny],
            fault: false,
            counters: Counters::ZERO,
            status: Status::OK,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &FormConfig {
        &self.config
    }

    /// Sets the observer estimate (length n_x; the current form's
    /// prediction x_bar, whose precomputed force part follows).
    pub fn set_estimate(&mut self, x_hat: &[f64]) {
        self.x.copy_from_slice(x_hat);
        if self.config.form == ControllerForm::CurrentEstimator {
            precompute(&self.config.h, &self.x, &mut self.v);
        }
    }

    /// What the last step reported.
    pub fn status(&self) -> Status {
        self.status
    }

    /// Samples with a clamped force and with a sensor fault so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }
}

impl ControllerStep<f64> for DynController {
    fn n_inputs(&self) -> usize {
        self.innov.len()
    }
    fn n_outputs(&self) -> usize {
        self.u_last.len()
    }
    fn n_states(&self) -> usize {
        self.x.len()
    }
    fn step(&mut self, measurements: &[f64], forces_out: &mut [f64]) {
        assert_eq!(measurements.len(), self.innov.len(), "measurements");
        assert_eq!(forces_out.len(), self.u_last.len(), "forces_out");
        let Self {
            config: c,
            x,
            x_next,
            innov,
            u_last,
            v,
            y,
            fault,
            counters,
            status,
        } = self;
        let state = StateMut {
            x,
            u_last,
            innov,
            x_next,
            counters,
        };
        *status = match c.form {
            ControllerForm::DensePredictor => {
                predictor_step(&c.observer(DenseAd(&c.ad)), state, measurements, forces_out)
            }
            ControllerForm::ModalPredictor => {
                predictor_step(&c.observer(ModalAd(&c.ad)), state, measurements, forces_out)
            }
            ControllerForm::CurrentEstimator => {
                let m = CurrentRef {
                    observer: c.observer(DenseAd(&c.ad)),
                    g: &c.g,
                    h: &c.h,
                };
                let StateMut {
                    x,
                    u_last,
                    innov,
                    x_next,
                    counters,
                } = state;
                let s = current_output(
                    &m,
                    CurrentMut {
                        x,
                        u_last,
                        v,
                        y,
                        fault,
                        counters,
                    },
                    measurements,
                    forces_out,
                );
                let s2 = CurrentMut {
                    x,
                    u_last,
                    v,
                    y,
                    fault,
                    counters,
                };
                current_update(&m, s2, innov, x_next);
                s
            }
        };
    }
    fn reset(&mut self) {
        for v in [&mut self.x, &mut self.u_last, &mut self.v] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
        self.status = Status::OK;
    }
    fn estimate(&self) -> &[f64] {
        &self.x
    }
}
