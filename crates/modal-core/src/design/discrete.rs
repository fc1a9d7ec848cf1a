//! The discrete modal controller of a design: ZOH discretisation of the
//! observer-mode model and a discrete observer gain, ready for the
//! [`runtime`](crate::runtime).

use super::place::{place_observer_with, PlaceOptions};
use super::DesignError;
use crate::error::ArgumentError;
use crate::plant::ModalPlant;
use crate::plant::ModeTransition;
use crate::runtime::{check_matrices, step_slices, ControllerStep, Float, ModalController};
use faer::{c64, Mat};

/// How the discrete observer gain Ld is chosen.
#[derive(Clone, Copy, Debug)]
pub enum DiscreteObserverGain<'a> {
    /// An explicit (2 m_o, n_sensors) gain of the predictor form.
    Gain(&'a Mat<f64>),
    /// Continuous-time poles s_i (2 m_o of them, conjugate pairs): Ld places
    /// the eigenvalues of Ad - Ld Cd at z_i = exp(s_i Ts).
    ContinuousPoles(&'a [c64]),
    /// `factor` times the observer plant's own poles (as
    /// [`luenberger`](crate::design::observer::luenberger)), mapped by
    /// exp(s Ts).
    PoleFactor(f64),
}

/// A discrete observer controller on the modes of an observer plant,
/// sampled at `ts`, in the runtime's predictor form (see
/// [`runtime`](crate::runtime)). Matrices are dense faer matrices; the
/// state is [eta_hat (m_o); eta_hat' (m_o)].
#[derive(Clone, Debug)]
pub struct DiscreteDesign {
    /// Observer mode numbers, in state order.
    pub modes: Vec<u32>,
    /// Sample time Ts (s).
    pub ts: f64,
    /// (2 m_o, 2 m_o) Ad = exp(A_o Ts), per-mode closed form.
    pub ad: Mat<f64>,
    /// (2 m_o, n_u) Bd = int_0^Ts exp(A_o s) ds B_o (zero-order hold).
    pub bd: Mat<f64>,
    /// (2 m_o, n_y) Ld.
    pub ld: Mat<f64>,
    /// (n_y, 2 m_o) C_o.
    pub cd: Mat<f64>,
    /// (n_y, n_u) D_o.
    pub dd: Mat<f64>,
    /// (n_u, 2 m_o) state-feedback gain K.
    pub k: Mat<f64>,
    /// Lower force limits (N), n_u.
    pub u_min: Vec<f64>,
    /// Upper force limits (N), n_u.
    pub u_max: Vec<f64>,
}

impl DiscreteDesign {
    /// Discretises `obs_plant` (the plant restricted to the observer's
    /// modes) at `ts` (s; named `sample_time_s` in errors) with gain `k`
    /// (n_u, 2 m_o) and observer `gain`.
    pub fn new(
        obs_plant: &ModalPlant,
        k: &Mat<f64>,
        gain: DiscreteObserverGain<'_>,
        ts: f64,
        options: &PlaceOptions,
    ) -> Result<Self, DesignError> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(ArgumentError::out_of_range("sample_time_s", ts, "finite and > 0").into());
        }
        let m = obs_plant.n_modes();
        let n = 2 * m;
        let (nu, ny) = (obs_plant.actuator_names().len(), obs_plant.sensor_names().len());
        if k.nrows() != nu || k.ncols() != n {
            return Err(ArgumentError::Shape {
                arg: "K".into(),
                expected: format!("{nu}x{n}"),
                found: format!("{}x{}", k.nrows(), k.ncols()),
            }
            .into());
        }
        let bl = obs_plant.modal_input();
        let mut ad = Mat::zeros(n, n);
        let mut bd = Mat::zeros(n, nu);
        for r in 0..m {
            let t = ModeTransition::new(obs_plant.omega()[r], obs_plant.damping()[r], ts);
            ad[(r, r)] = t.phi[0];
            ad[(r, m + r)] = t.phi[1];
            ad[(m + r, r)] = t.phi[2];
            ad[(m + r, m + r)] = t.phi[3];
            for j in 0..nu {
                bd[(r, j)] = t.gamma[0] * bl[(r, j)];
                bd[(m + r, j)] = t.gamma[1] * bl[(r, j)];
            }
        }
        let cd = obs_plant.c();
        let dd = obs_plant.d();
        let z_poles = |s: &[c64]| -> Vec<c64> {
            s.iter()
                .map(|p| {
                    let e = (p.re * ts).exp();
                    c64::new(e * (p.im * ts).cos(), e * (p.im * ts).sin())
                })
                .collect()
        };
        let ld = match gain {
            DiscreteObserverGain::Gain(l) => {
                if l.nrows() != n || l.ncols() != ny {
                    return Err(ArgumentError::Shape {
                        arg: "Ld".into(),
                        expected: format!("{n}x{ny}"),
                        found: format!("{}x{}", l.nrows(), l.ncols()),
                    }
                    .into());
                }
                l.clone()
            }
            DiscreteObserverGain::ContinuousPoles(s) => place(&ad, &cd, &z_poles(s), options)?,
            DiscreteObserverGain::PoleFactor(f) => {
                let s: Vec<c64> = obs_plant.poles().into_iter().map(|p| p * f).collect();
                place(&ad, &cd, &z_poles(&s), options)?
            }
        };
        check_matrices(&[
            ("Ad", &row_major(&ad)),
            ("Bd", &row_major(&bd)),
            ("Ld", &row_major(&ld)),
            ("Cd", &row_major(&cd)),
            ("Dd", &row_major(&dd)),
            ("K", &row_major(k)),
        ])
        .map_err(|e| ArgumentError::non_finite(e.matrix))?;
        Ok(Self {
            modes: obs_plant.mode_numbers().to_vec(),
            ts,
            ad,
            bd,
            ld,
            cd,
            dd,
            k: k.clone(),
            u_min: vec![f64::MIN; nu],
            u_max: vec![f64::MAX; nu],
        })
    }

    /// Sets the force limits (N), one per actuator.
    pub fn with_limits(mut self, u_min: &[f64], u_max: &[f64]) -> Result<Self, DesignError> {
        let nu = self.k.nrows();
        if u_min.len() != nu
            || u_max.len() != nu
            || u_min.iter().zip(u_max).any(|(a, b)| {
                !matches!(
                    a.partial_cmp(b),
                    Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
                )
            })
        {
            return Err(ArgumentError::out_of_range(
                "u_min, u_max",
                format!("{} and {} values", u_min.len(), u_max.len()),
                format!("{nu} pairs with u_min <= u_max"),
            )
            .into());
        }
        self.u_min = u_min.to_vec();
        self.u_max = u_max.to_vec();
        Ok(self)
    }

    /// (n_x, n_y, n_u).
    pub fn sizes(&self) -> (usize, usize, usize) {
        (self.ad.nrows(), self.cd.nrows(), self.k.nrows())
    }

    /// The const-generic runtime controller, each entry rounded to `T`.
    pub fn to_runtime<T: Float, const NX: usize, const NY: usize, const NU: usize>(
        &self,
    ) -> Result<ModalController<T, NX, NY, NU>, DesignError> {
        if self.sizes() != (NX, NY, NU) {
            return Err(ArgumentError::Shape {
                arg: "NX, NY, NU".into(),
                expected: format!("{:?}", self.sizes()),
                found: format!("({NX}, {NY}, {NU})"),
            }
            .into());
        }
        fn arr<T: Float, const R: usize, const C: usize>(m: &Mat<f64>) -> [[T; C]; R] {
            core::array::from_fn(|i| core::array::from_fn(|j| T::from_f64(m[(i, j)])))
        }
        Ok(ModalController::new(
            arr(&self.ad),
            arr(&self.bd),
            arr(&self.ld),
            arr(&self.cd),
            arr(&self.dd),
            arr(&self.k),
        )
        .with_limits(
            core::array::from_fn(|i| T::from_f64(self.u_min[i])),
            core::array::from_fn(|i| T::from_f64(self.u_max[i])),
        ))
    }

    /// A heap-backed controller of run-time size running the runtime's
    /// kernel (the same arithmetic as [`ModalController`]).
    pub fn to_dyn(&self) -> DynController {
        let (nx, ny, _) = self.sizes();
        DynController {
            ad: row_major(&self.ad),
            bd: row_major(&self.bd),
            ld: row_major(&self.ld),
            cd: row_major(&self.cd),
            dd: row_major(&self.dd),
            k: row_major(&self.k),
            u_min: self.u_min.clone(),
            u_max: self.u_max.clone(),
            x_hat: vec![0.0; nx],
            x_next: vec![0.0; nx],
            innov: vec![0.0; ny],
        }
    }
}

/// The entries of `m`, row by row.
fn row_major(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

fn place(ad: &Mat<f64>, cd: &Mat<f64>, z: &[c64], options: &PlaceOptions) -> Result<Mat<f64>, DesignError> {
    Ok(place_observer_with(ad.as_ref(), cd.as_ref(), z, options)?.k)
}

/// The runtime controller with run-time sizes (matrices row-major in
/// `Vec`s); [`ControllerStep`] runs [`step_slices`], as the const-generic
/// [`ModalController`] does.
#[derive(Clone, Debug)]
pub struct DynController {
    ad: Vec<f64>,
    bd: Vec<f64>,
    ld: Vec<f64>,
    cd: Vec<f64>,
    dd: Vec<f64>,
    k: Vec<f64>,
    u_min: Vec<f64>,
    u_max: Vec<f64>,
    x_hat: Vec<f64>,
    x_next: Vec<f64>,
    innov: Vec<f64>,
}

impl DynController {
    /// Sets the observer estimate (length n_x).
    pub fn set_estimate(&mut self, x_hat: &[f64]) {
        self.x_hat.copy_from_slice(x_hat);
    }
}

impl ControllerStep<f64> for DynController {
    fn n_inputs(&self) -> usize {
        self.innov.len()
    }
    fn n_outputs(&self) -> usize {
        self.u_min.len()
    }
    fn n_states(&self) -> usize {
        self.x_hat.len()
    }
    fn step(&mut self, measurements: &[f64], forces_out: &mut [f64]) {
        assert_eq!(measurements.len(), self.innov.len(), "measurements");
        assert_eq!(forces_out.len(), self.u_min.len(), "forces_out");
        step_slices(
            &self.ad,
            &self.bd,
            &self.ld,
            &self.cd,
            &self.dd,
            &self.k,
            &self.u_min,
            &self.u_max,
            &mut self.x_hat,
            measurements,
            forces_out,
            &mut self.innov,
            &mut self.x_next,
        );
    }
    fn reset(&mut self) {
        self.x_hat.iter_mut().for_each(|x| *x = 0.0);
    }
    fn estimate(&self) -> &[f64] {
        &self.x_hat
    }
}
