//! The full closed loop with spillover (thesis 4.4): the plant with every
//! modelled mode, and a controller and observer that know only their own
//! modes.
//!
//! Plant (N modes, state x, 2N): x' = A x + B u + B_w w, y = C x + D u + D_w w.
//! Controller on the modes O (state x_o, a subset of x): u = -K x_hat.
//! Observer on O: x_hat' = A_o x_hat + B_o u + L (y - C_o x_hat - D_o u),
//! i.e. it predicts the outputs from its own modes only; what the other
//! modes put into y reaches it as *observation spillover* L C_r, and what u
//! does to the other modes is *control spillover* B_r K.
//!
//! With z = [x; x_hat]:
//! z' = [[A, -B K], [L C, A_o - B_o K - L C_o - L (D - D_o) K]] z
//!      + [B_w; L D_w] w.
//! Without an observer (reference runs on true modal states): u = -K S x,
//! S selecting x_o from x, and z = x.

use crate::error::ArgumentError;
use crate::linalg::check_matrix;
use crate::linalg::eig::eigenvalues;
use crate::plant::ModalPlant;
use faer::{c64, Mat};

/// What is wrong with a closed-loop request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ClosedLoopError {
    /// A gain (`K`, `L`) of the wrong shape or with NaN entries, named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// A controller mode the plant does not have.
    #[error(transparent)]
    Plant(#[from] crate::plant::PlantError),
    /// The eigenvalue solver failed.
    #[error("the closed-loop eigenvalue computation failed")]
    NoConvergence,
}

impl crate::error::Classify for ClosedLoopError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::NoConvergence => ErrorKind::Computation,
            Self::Plant(e) => crate::error::Classify::kind(e),
            Self::Argument(_) => ErrorKind::Input,
        }
    }
}

/// One closed-loop eigenvalue pair (or real eigenvalue) with its natural
/// frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoopPole {
    /// The eigenvalue (1/s); for a pair, the one with Im >= 0.
    pub pole: c64,
    /// |pole| / (2 pi) (Hz).
    pub natural_frequency_hz: f64,
    /// -Re(pole) / |pole|.
    pub damping: f64,
}

/// The closed loop as a state-space system, its eigenvalues and verdict.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// Closed-loop state matrix (2N or 2N + 2 m_o square).
    pub a: Mat<f64>,
    /// Disturbance input matrix of the closed loop.
    pub b_w: Mat<f64>,
    /// Sensor outputs y = c_y z + d_y w.
    pub c_y: Mat<f64>,
    /// Sensor feedthrough from w.
    pub d_y: Mat<f64>,
    /// Actuator commands u = c_u z.
    pub c_u: Mat<f64>,
    /// Every eigenvalue of `a`.
    pub eigenvalues: Vec<c64>,
    /// Poles with Im >= 0, by increasing natural frequency.
    pub poles: Vec<ClosedLoopPole>,
    /// Largest real part of the eigenvalues (1/s): the stability margin
    /// (negative = stable).
    pub max_real_part: f64,
    /// Control spillover B_r K: (2 N_r, 2 m_o), zero when every mode is controlled.
    pub control_spillover: Mat<f64>,
    /// Observation spillover L C_r: (2 m_o, 2 N_r), empty without an observer.
    pub observation_spillover: Mat<f64>,
}

impl ClosedLoop {
    /// Stable when every eigenvalue has a real part below -`tol` (1/s).
    pub fn is_stable(&self, tol: f64) -> bool {
        self.max_real_part < -tol
    }

    /// The closed-loop pole nearest (in the complex plane) to `target`.
    pub fn nearest_pole(&self, target: c64) -> Option<ClosedLoopPole> {
        self.poles
            .iter()
            .copied()
            .min_by(|a, b| (a.pole - target).norm().total_cmp(&(b.pole - target).norm()))
    }
}

/// Positions of the controller modes' states within the plant state.
fn state_positions(plant: &ModalPlant, modes: &[u32]) -> Vec<usize> {
    let n = plant.n_modes();
    let idx: Vec<usize> = modes
        .iter()
        .map(|m| plant.mode_numbers().iter().position(|x| x == m).unwrap_or(usize::MAX))
        .collect();
    idx.iter().copied().chain(idx.iter().map(|&i| i + n)).collect()
}

/// Assembles the closed loop of `plant` (every modelled mode) with the
/// state-feedback gain `k` (n_actuators, 2 m_o) on the modes `modes`, and
/// optionally the observer gain `l` (2 m_o, n_sensors) on the same modes.
/// Without `l`, the gain acts on the true modal states.
///
/// # Examples
///
/// IMSC on mode 1 of the thesis beam (plant as in [`ModalPlant::new`]) with
/// a Luenberger observer on mode 1 at 2x the plant poles: the loop on all 6
/// modes has 12 + 2 states and observation spillover from modes 2-6.
///
/// ```
/// # use modal_core::model::Dof;
/// # use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// # use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
/// # let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// # let plant = ModalPlant::new(&beam, &PlantSpec {
/// #     modes: None,
/// #     actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
/// #     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
/// #     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// # })?;
/// use modal_core::analysis::closed_loop::closed_loop;
/// use modal_core::design::{luenberger, Allocation, ImscDesign, ImscTarget, PlaceOptions};
///
/// let (mode1, _) = plant.split(&[1])?;
/// let imsc = ImscDesign::pole_placement(&mode1, &[ImscTarget::Damping(0.707)], Allocation::RequireExact)?;
/// let obs = luenberger(&mode1, 2.0, &PlaceOptions::default())?;
/// let cl = closed_loop(&plant, &[1], &imsc.k, Some(&obs.l))?;
/// assert_eq!(cl.a.nrows(), 14);
/// assert_eq!(cl.observation_spillover.ncols(), 10);
/// assert_eq!(cl.is_stable(0.0), cl.max_real_part < 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn closed_loop(
    plant: &ModalPlant,
    modes: &[u32],
    k: &Mat<f64>,
    l: Option<&Mat<f64>>,
) -> Result<ClosedLoop, ClosedLoopError> {
    let (obs, rest) = plant.split(modes)?;
    let n = plant.n_states();
    let no = obs.n_states();
    let (na, ns, nw) = (
        plant.actuator_names().len(),
        plant.sensor_names().len(),
        plant.disturbance_names().len(),
    );
    check_matrix(k.as_ref(), "K", na, no)?;
    let pos = state_positions(plant, modes);
    let ss = plant.matrices();
    let bk = &ss.b * k; // (n, no)
    let dk = &ss.d * k; // (ns, no)
    let control_spillover = match &rest {
        Some(r) => &r.b() * k,
        None => Mat::zeros(0, no),
    };
    let (a, b_w, c_y, c_u, observation_spillover) = match l {
        None => {
            let mut a = ss.a.clone();
            for (jo, &j) in pos.iter().enumerate() {
                for i in 0..n {
                    a[(i, j)] -= bk[(i, jo)];
                }
            }
            let mut c_y = ss.c.clone();
            let mut c_u = Mat::zeros(na, n);
            for (jo, &j) in pos.iter().enumerate() {
                for i in 0..ns {
                    c_y[(i, j)] -= dk[(i, jo)];
                }
                for i in 0..na {
                    c_u[(i, j)] = -k[(i, jo)];
                }
            }
            (a, ss.b_w.clone(), c_y, c_u, Mat::zeros(0, 0))
        }
        Some(l) => {
            check_matrix(l.as_ref(), "L", no, ns)?;
            let o = obs.matrices();
            let lc = l * &ss.c;
            let d_minus = &ss.d - &o.d;
            let obs_block = &o.a - &o.b * k - l * &o.c - l * &d_minus * k;
            let size = n + no;
            let mut a = Mat::zeros(size, size);
            a.as_mut().get_mut(0..n, 0..n).copy_from(&ss.a);
            a.as_mut().get_mut(0..n, n..size).copy_from(-&bk);
            a.as_mut().get_mut(n..size, 0..n).copy_from(&lc);
            a.as_mut().get_mut(n..size, n..size).copy_from(&obs_block);
            let mut b_w = Mat::zeros(size, nw);
            b_w.as_mut().get_mut(0..n, ..).copy_from(&ss.b_w);
            b_w.as_mut().get_mut(n..size, ..).copy_from(l * &ss.d_w);
            let mut c_y = Mat::zeros(ns, size);
            c_y.as_mut().get_mut(.., 0..n).copy_from(&ss.c);
            c_y.as_mut().get_mut(.., n..size).copy_from(-&dk);
            let mut c_u = Mat::zeros(na, size);
            c_u.as_mut().get_mut(.., n..size).copy_from(-k);
            let obs_spill = match &rest {
                Some(r) => l * &r.c(),
                None => Mat::zeros(no, 0),
            };
            (a, b_w, c_y, c_u, obs_spill)
        }
    };
    ClosedLoop::from_parts(a, b_w, c_y, ss.d_w, c_u, control_spillover, observation_spillover)
}

impl ClosedLoop {
    /// The loop of the given matrices with its eigenvalues and poles.
    pub(crate) fn from_parts(
        a: Mat<f64>,
        b_w: Mat<f64>,
        c_y: Mat<f64>,
        d_y: Mat<f64>,
        c_u: Mat<f64>,
        control_spillover: Mat<f64>,
        observation_spillover: Mat<f64>,
    ) -> Result<Self, ClosedLoopError> {
        let eig = eigenvalues(a.as_ref()).ok_or(ClosedLoopError::NoConvergence)?;
        let max_real_part = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        let mut poles: Vec<ClosedLoopPole> = eig
            .iter()
            .filter(|z| z.im >= 0.0)
            .map(|&z| {
                let r = z.norm();
                ClosedLoopPole {
                    pole: z,
                    natural_frequency_hz: r / (2.0 * core::f64::consts::PI),
                    damping: if r > 0.0 { -z.re / r } else { 0.0 },
                }
            })
            .collect();
        poles.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
        Ok(ClosedLoop {
            a,
            b_w,
            c_y,
            d_y,
            c_u,
            eigenvalues: eig,
            poles,
            max_real_part,
            control_spillover,
            observation_spillover,
        })
    }
}
