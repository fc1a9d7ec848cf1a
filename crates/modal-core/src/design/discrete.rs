//! The discrete modal controller of a design: ZOH discretisation of the
//! observer-mode model and a discrete observer gain, ready for the
//! [`runtime`](crate::runtime).

use super::dyn_controller::{ControllerForm, DynController, FormConfig};
use super::place::{place_observer_with, PlaceOptions};
use super::DesignError;
use crate::error::ArgumentError;
use crate::plant::ModalPlant;
use crate::plant::ModeTransition;
use crate::runtime::{check_matrices, CurrentConfig, FaultPolicy, Float, Guard, ModalBlockConfig, ModalController};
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
    /// Lowest accepted measurement per sensor (sensor units), n_y;
    /// default -inf.
    pub y_min: Vec<f64>,
    /// Highest accepted measurement per sensor (sensor units), n_y;
    /// default +inf.
    pub y_max: Vec<f64>,
    /// What a sample with a faulty measurement does (see
    /// [`FaultPolicy`]); default [`FaultPolicy::Predict`].
    pub fault_policy: FaultPolicy,
}

/// The gains of the current-estimator form of a [`DiscreteDesign`]
/// (Franklin-Powell), from the design's predictor gain Ld:
/// M = Ad^-1 Ld, so that the predictor update with Ld = Ad M has the
/// estimation-error poles of Ad - Ld Cd, the predictor form's;
/// x_hat = x_bar + M (y - Cd x_bar - Dd u), u = clamp(-K x_hat), which the
/// runtime evaluates as u = clamp(v - G y), v = -H x_bar.
#[derive(Clone, Debug, PartialEq)]
pub struct CurrentEstimator {
    /// (n_x, n_y) M = Ad^-1 Ld.
    pub m: Mat<f64>,
    /// (n_u, n_y) G = (I - K M Dd)^-1 K M.
    pub g: Mat<f64>,
    /// (n_u, n_x) H = (I - K M Dd)^-1 K (I - M Cd).
    pub h: Mat<f64>,
}

/// Largest condition number of Ad and of I - K M Dd the current form
/// accepts (beyond it G and H would carry no correct digit in f32).
const MAX_CONDITION: f64 = 1e10;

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
            ("Ad", &columns(&ad)),
            ("Bd", &columns(&bd)),
            ("Ld", &columns(&ld)),
            ("Cd", &columns(&cd)),
            ("Dd", &columns(&dd)),
            ("K", &columns(k)),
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
            y_min: vec![f64::NEG_INFINITY; ny],
            y_max: vec![f64::INFINITY; ny],
            fault_policy: FaultPolicy::Predict,
        })
    }

    /// Sets the accepted range of each sensor (sensor units): a
    /// measurement outside it (or non-finite) is a fault and never enters
    /// the estimate.
    pub fn with_sensor_range(mut self, y_min: &[f64], y_max: &[f64]) -> Result<Self, DesignError> {
        ordered_pairs(y_min, y_max, self.cd.nrows(), "y_min, y_max")?;
        self.y_min = y_min.to_vec();
        self.y_max = y_max.to_vec();
        Ok(self)
    }

    /// Sets the fault policy.
    pub fn with_fault_policy(mut self, policy: FaultPolicy) -> Self {
        self.fault_policy = policy;
        self
    }

    /// Sets the force limits (N), one per actuator.
    pub fn with_limits(mut self, u_min: &[f64], u_max: &[f64]) -> Result<Self, DesignError> {
        ordered_pairs(u_min, u_max, self.k.nrows(), "u_min, u_max")?;
        self.u_min = u_min.to_vec();
        self.u_max = u_max.to_vec();
        Ok(self)
    }

    /// (n_x, n_y, n_u).
    pub fn sizes(&self) -> (usize, usize, usize) {
        (self.ad.nrows(), self.cd.nrows(), self.k.nrows())
    }

    /// The const-generic runtime controller (dense predictor form), each
    /// entry rounded to `T`.
    pub fn to_runtime<T: Float, const NX: usize, const NY: usize, const NU: usize>(
        &self,
    ) -> Result<ModalController<T, NX, NY, NU>, DesignError> {
        self.check_sizes(NX, NY, NU)?;
        let mut c = ModalController::new(
            arr(&self.ad),
            arr(&self.bd),
            arr(&self.ld),
            arr(&self.cd),
            arr(&self.dd),
            arr(&self.k),
        );
        c.config.guard = self.guard();
        Ok(c)
    }

    /// The modal-structured runtime configuration on NM = n_x / 2 modes;
    /// [`DesignError::NotBlockDiagonal`] if Ad has a non-zero entry outside
    /// the 2x2 blocks of its modes (state [eta; eta']).
    pub fn to_modal_blocks<T: Float, const NM: usize, const NY: usize, const NU: usize>(
        &self,
    ) -> Result<ModalBlockConfig<T, NM, NY, NU>, DesignError> {
        self.check_sizes(2 * NM, NY, NU)?;
        let blocks = self.modal_blocks()?;
        let halves = |m: &Mat<f64>| -> [[[T; NU]; NM]; 2] {
            core::array::from_fn(|h| {
                core::array::from_fn(|r| core::array::from_fn(|j| T::from_f64(m[(h * NM + r, j)])))
            })
        };
        let ld_halves: [[[T; NY]; NM]; 2] = core::array::from_fn(|h| {
            core::array::from_fn(|r| core::array::from_fn(|j| T::from_f64(self.ld[(h * NM + r, j)])))
        });
        let col_halves = |m: &Mat<f64>, i: usize| -> [[T; NM]; 2] {
            core::array::from_fn(|h| core::array::from_fn(|r| T::from_f64(m[(i, h * NM + r)])))
        };
        Ok(ModalBlockConfig::new(
            core::array::from_fn(|r| blocks[r].map(T::from_f64)),
            halves(&self.bd),
            ld_halves,
            core::array::from_fn(|i| col_halves(&self.cd, i)),
            arr(&self.dd),
            core::array::from_fn(|i| col_halves(&self.k, i)),
        )
        .with_guard(self.guard()))
    }

    /// The current-estimator gains M, G, H; [`DesignError::IllConditioned`]
    /// if Ad or I - K M Dd (the algebraic loop through the feedthrough) is
    /// singular to working precision.
    pub fn current_estimator(&self) -> Result<CurrentEstimator, DesignError> {
        let (nx, _, nu) = self.sizes();
        // `scale` / sigma_min(a) is the condition number; for I - K M Dd the
        // scale is 1 + ||K M Dd|| (relative to its parts, as a scalar loop
        // 1 - k m d has no condition of its own).
        let solve =
            |a: &Mat<f64>, b: &Mat<f64>, what: &'static str, scale: Option<f64>| -> Result<Mat<f64>, DesignError> {
                let s = a
                    .singular_values()
                    .map_err(|_| DesignError::NoConvergence("the SVD of the current form"))?;
                let (hi, lo) = (s.first().copied().unwrap_or(0.0), s.last().copied().unwrap_or(0.0));
                let condition = scale.unwrap_or(hi) / lo;
                if condition.is_nan() || condition > MAX_CONDITION {
                    return Err(DesignError::IllConditioned {
                        matrix: what,
                        condition,
                    });
                }
                Ok(faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), b))
            };
        let m = solve(&self.ad, &self.ld, "Ad", None)?;
        let km = &self.k * &m;
        let kmd = &km * &self.dd;
        let norm = kmd
            .singular_values()
            .map_err(|_| DesignError::NoConvergence("the SVD of the current form"))?;
        let loop_ = Mat::<f64>::identity(nu, nu) - &kmd;
        let scale = Some(1.0 + norm.first().copied().unwrap_or(0.0));
        let g = solve(&loop_, &km, "I - K M Dd", scale)?;
        let h = solve(&loop_, &(&self.k - &km * &self.cd), "I - K M Dd", scale)?;
        debug_assert_eq!(h.ncols(), nx);
        Ok(CurrentEstimator { m, g, h })
    }

    /// The const-generic current-estimator configuration (dense), each
    /// entry rounded to `T` (G and H computed in f64 first).
    pub fn to_current<T: Float, const NX: usize, const NY: usize, const NU: usize>(
        &self,
    ) -> Result<CurrentConfig<T, NX, NY, NU>, DesignError> {
        self.check_sizes(NX, NY, NU)?;
        let c = self.current_estimator()?;
        Ok(CurrentConfig::new(
            arr(&self.ad),
            arr(&self.bd),
            arr(&self.ld),
            arr(&self.cd),
            arr(&self.dd),
            arr(&self.k),
            arr(&c.g),
            arr(&c.h),
        )
        .with_guard(self.guard()))
    }

    /// The configuration of `form` at run-time size (f64, the runtime's
    /// column storage): what [`Self::to_dyn_form`] runs and the C export
    /// writes.
    pub fn form_config(&self, form: ControllerForm) -> Result<FormConfig, DesignError> {
        let (ad, g, h) = match form {
            ControllerForm::DensePredictor => (columns(&self.ad), vec![], vec![]),
            ControllerForm::ModalPredictor => {
                let b = self.modal_blocks()?;
                let ad = (0..4).flat_map(|p| b.iter().map(move |blk| blk[p])).collect();
                (ad, vec![], vec![])
            }
            ControllerForm::CurrentEstimator => {
                let c = self.current_estimator()?;
                (columns(&self.ad), columns(&c.g), columns(&c.h))
            }
        };
        Ok(FormConfig {
            form,
            ad,
            bd: columns(&self.bd),
            ld: columns(&self.ld),
            cd: columns(&self.cd),
            dd: columns(&self.dd),
            k: columns(&self.k),
            g,
            h,
            u_min: self.u_min.clone(),
            u_max: self.u_max.clone(),
            y_min: self.y_min.clone(),
            y_max: self.y_max.clone(),
            policy: self.fault_policy,
        })
    }

    /// A heap-backed controller of run-time size running the runtime's
    /// dense predictor kernel (the same arithmetic as [`ModalController`]).
    pub fn to_dyn(&self) -> DynController {
        DynController::new(
            self.form_config(ControllerForm::DensePredictor)
                .expect("the dense predictor form has no precondition"),
        )
    }

    /// A heap-backed controller of run-time size running the runtime's
    /// kernel of `form`.
    pub fn to_dyn_form(&self, form: ControllerForm) -> Result<DynController, DesignError> {
        Ok(DynController::new(self.form_config(form)?))
    }

    /// The 2x2 blocks [p11, p12, p21, p22] of Ad per mode (rows/columns r
    /// and m + r), or the first entry outside them that is not zero.
    pub fn modal_blocks(&self) -> Result<Vec<[f64; 4]>, DesignError> {
        let n = self.ad.nrows();
        let m = n / 2;
        let mode = |i: usize| if i < m { i } else { i - m };
        for j in 0..n {
            for i in 0..n {
                let v = self.ad[(i, j)];
                if (!n.is_multiple_of(2) || mode(i) != mode(j)) && v != 0.0 {
                    return Err(DesignError::NotBlockDiagonal {
                        row: i,
                        col: j,
                        value: v,
                    });
                }
            }
        }
        Ok((0..m)
            .map(|r| {
                [
                    self.ad[(r, r)],
                    self.ad[(r, m + r)],
                    self.ad[(m + r, r)],
                    self.ad[(m + r, m + r)],
                ]
            })
            .collect())
    }

    fn check_sizes(&self, nx: usize, ny: usize, nu: usize) -> Result<(), DesignError> {
        if self.sizes() != (nx, ny, nu) {
            return Err(ArgumentError::Shape {
                arg: "NX, NY, NU".into(),
                expected: format!("{:?}", self.sizes()),
                found: format!("({nx}, {ny}, {nu})"),
            }
            .into());
        }
        Ok(())
    }

    fn guard<T: Float, const NY: usize, const NU: usize>(&self) -> Guard<T, NY, NU> {
        let v = |x: &[f64]| -> [T; NU] { core::array::from_fn(|i| T::from_f64(x[i])) };
        let w = |x: &[f64]| -> [T; NY] { core::array::from_fn(|i| T::from_f64(x[i])) };
        Guard::new()
            .with_limits(v(&self.u_min), v(&self.u_max))
            .with_sensor_range(w(&self.y_min), w(&self.y_max))
            .with_policy(self.fault_policy)
    }
}

/// `Err` (naming `arg`, "lo_name, hi_name") unless `lo` and `hi` are `n`
/// long with lo <= hi pairwise (no NaN).
fn ordered_pairs(lo: &[f64], hi: &[f64], n: usize, arg: &'static str) -> Result<(), ArgumentError> {
    let ordered = |(a, b): (&f64, &f64)| {
        matches!(
            a.partial_cmp(b),
            Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
        )
    };
    if lo.len() != n || hi.len() != n || !lo.iter().zip(hi).all(ordered) {
        let (lo_name, hi_name) = arg.split_once(", ").unwrap_or((arg, arg));
        return Err(ArgumentError::out_of_range(
            arg,
            format!("{} and {} values", lo.len(), hi.len()),
            format!("{n} pairs with {lo_name} <= {hi_name}"),
        ));
    }
    Ok(())
}

/// `m` as a const-size row-major array, each entry rounded to `T`.
fn arr<T: Float, const R: usize, const C: usize>(m: &Mat<f64>) -> [[T; C]; R] {
    core::array::from_fn(|i| core::array::from_fn(|j| T::from_f64(m[(i, j)])))
}

/// The entries of `m`, column by column (the runtime's storage).
fn columns(m: &Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}

fn place(ad: &Mat<f64>, cd: &Mat<f64>, z: &[c64], options: &PlaceOptions) -> Result<Mat<f64>, DesignError> {
    Ok(place_observer_with(ad.as_ref(), cd.as_ref(), z, options)?.k)
}
