//! LQR and steady-state Kalman gains with python-control's semantics, on
//! the Riccati solvers of [`super::riccati`]; and the modal versions: coupled
//! LQR with the energy weighting, and a Kalman observer on chosen modes.

use super::riccati::{care, dare, RiccatiError, RiccatiSolution};
use super::DesignError;
use crate::error::ArgumentError;
use crate::linalg::{check_matrix, is_symmetric, LinalgError};
use crate::plant::ModalPlant;
use faer::{c64, Mat, MatRef};

/// A regulator or estimator gain with its Riccati solution.
#[derive(Clone, Debug)]
pub struct GainSolution {
    /// The gain: K (m, n) of u = -K x for [`lqr`]/[`dlqr`]; L (n, p) for
    /// [`lqe`]/[`dlqe`].
    pub gain: Mat<f64>,
    /// The stabilising Riccati solution (X for a regulator, the error
    /// covariance P for an estimator).
    pub x: Mat<f64>,
    /// Closed-loop eigenvalues: of A - B K, or of A - L C.
    pub eigenvalues: Vec<c64>,
    /// Relative residual of the Riccati equation.
    pub residual: f64,
    /// Reciprocal condition estimate of the Riccati equation.
    pub rcond: f64,
}

fn from_regulator(sol: RiccatiSolution) -> GainSolution {
    GainSolution {
        gain: sol.gain,
        x: sol.x,
        eigenvalues: sol.closed_loop_eigs,
        residual: sol.residual,
        rcond: sol.rcond,
    }
}

fn from_dual(sol: RiccatiSolution) -> GainSolution {
    GainSolution {
        gain: sol.gain.transpose().to_owned(),
        x: sol.x,
        eigenvalues: sol.closed_loop_eigs,
        residual: sol.residual,
        rcond: sol.rcond,
    }
}

/// `lqr(A, B, Q, R, N)`: u = -K x minimising the integral of
/// x'Qx + u'Ru + 2x'Nu; K = R^-1 (B'X + N').
///
/// # Examples
///
/// The double integrator with Q = I, R = 1: K = [1, sqrt 3].
///
/// ```
/// use faer::Mat;
/// use modal_core::design::lqr;
///
/// let a = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
/// let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
/// let q = Mat::<f64>::identity(2, 2);
/// let r = Mat::<f64>::identity(1, 1);
/// let sol = lqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None)?;
/// assert!((sol.gain[(0, 0)] - 1.0).abs() < 1e-10);
/// assert!((sol.gain[(0, 1)] - 3f64.sqrt()).abs() < 1e-10);
/// assert!(sol.eigenvalues.iter().all(|z| z.re < 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn lqr(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<GainSolution, RiccatiError> {
    care(a, b, q, r, n)
        .map(from_regulator)
        .map_err(|e| renamed(e, &REGULATOR_NAMES))
}

/// The Riccati solvers' argument names (`a`, `b`, `q`, `r`, `s`) and the
/// python-control names of the regulators' arguments they stand for.
const REGULATOR_NAMES: [(&str, &str); 5] = [("a", "A"), ("b", "B"), ("q", "Q"), ("r", "R"), ("s", "N")];

/// The same for the estimators, which solve the dual regulator
/// (A', C', G QN G', RN, G NN): [`estimator`] checks G, QN and NN itself,
/// so an error of the dual `q` or `s` is one of `QN` or `NN`.
const ESTIMATOR_NAMES: [(&str, &str); 5] = [("a", "A"), ("b", "C"), ("q", "QN"), ("r", "RN"), ("s", "NN")];

/// `e` with the Riccati solver's argument name replaced by the caller's
/// (`names`: solver name, caller name), so the user reads the name they
/// wrote.
fn renamed(e: RiccatiError, names: &[(&'static str, &'static str)]) -> RiccatiError {
    let caller = |arg: &str| names.iter().find(|(solver, _)| *solver == arg).map(|(_, c)| *c);
    match e {
        RiccatiError::NotPositiveDefinite { arg } => RiccatiError::NotPositiveDefinite {
            arg: caller(arg).unwrap_or(arg),
        },
        RiccatiError::Linalg(LinalgError::Argument(a)) => match caller(a.arg()) {
            Some(c) => LinalgError::Argument(a.with_arg(c)).into(),
            None => LinalgError::Argument(a).into(),
        },
        other => other,
    }
}

/// `dlqr(A, B, Q, R, N)`: the discrete-time regulator,
/// K = (B'XB + R)^-1 (B'XA + N').
pub fn dlqr(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<GainSolution, RiccatiError> {
    dare(a, b, q, r, n)
        .map(from_regulator)
        .map_err(|e| renamed(e, &REGULATOR_NAMES))
}

fn noise_weight(g: MatRef<'_, f64>, qn: MatRef<'_, f64>) -> Mat<f64> {
    g * qn * g.transpose()
}

type Solver = fn(
    MatRef<'_, f64>,
    MatRef<'_, f64>,
    MatRef<'_, f64>,
    MatRef<'_, f64>,
    Option<MatRef<'_, f64>>,
) -> Result<RiccatiSolution, RiccatiError>;

/// The estimator as the dual regulator: solve(A', C', G QN G', RN, G NN),
/// gain transposed. G, QN and NN are checked (shapes, finite, QN
/// symmetric) before any product; errors name the python-control arguments.
fn estimator(
    solve: Solver,
    a: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    qn: MatRef<'_, f64>,
    rn: MatRef<'_, f64>,
    nn: Option<MatRef<'_, f64>>,
) -> Result<GainSolution, RiccatiError> {
    check_noise(a, g, c, qn, nn)?;
    let q = noise_weight(g, qn);
    let s = nn.map(|nn| g * nn);
    solve(
        a.transpose(),
        c.transpose(),
        q.as_ref(),
        rn,
        s.as_ref().map(|s| s.as_ref()),
    )
    .map(from_dual)
    .map_err(|e| renamed(e, &ESTIMATOR_NAMES))
}

/// `lqe(A, G, C, QN, RN, NN)`: the steady-state Kalman gain of
/// x' = A x + G w, y = C x + v with E[ww'] = QN, E[vv'] = RN, E[wv'] = NN:
/// L = (P C' + G NN) RN^-1, P the stabilising solution of the dual CARE.
pub fn lqe(
    a: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    qn: MatRef<'_, f64>,
    rn: MatRef<'_, f64>,
    nn: Option<MatRef<'_, f64>>,
) -> Result<GainSolution, RiccatiError> {
    estimator(care, a, g, c, qn, rn, nn)
}

/// `dlqe(A, G, C, QN, RN, NN)`: the discrete steady-state Kalman gain in
/// python-control's predictor form x[k+1] = A x + B u + L (y - C x):
/// L = (A P C' + G NN)(C P C' + RN)^-1 from the dual DARE.
pub fn dlqe(
    a: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    qn: MatRef<'_, f64>,
    rn: MatRef<'_, f64>,
    nn: Option<MatRef<'_, f64>>,
) -> Result<GainSolution, RiccatiError> {
    estimator(dare, a, g, c, qn, rn, nn)
}

/// A (n, n), C (p, n), G (n, k), QN (k, k) symmetric, NN (k, p); all
/// finite (the dual problem holds A' and C', whose shapes would read
/// transposed in an error).
fn check_noise(
    a: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    qn: MatRef<'_, f64>,
    nn: Option<MatRef<'_, f64>>,
) -> Result<(), RiccatiError> {
    let (n, k) = (a.nrows(), g.ncols());
    check_matrix(a, "A", n, n)?;
    check_matrix(c, "C", c.nrows(), n)?;
    check_matrix(g, "G", n, k)?;
    check_matrix(qn, "QN", k, k)?;
    if !is_symmetric(qn) {
        return Err(ArgumentError::not_symmetric("QN").into());
    }
    if let Some(nn) = nn {
        check_matrix(nn, "NN", k, c.nrows())?;
    }
    Ok(())
}

/// The energy weighting of the modal state (thesis 4.2.2):
/// Q = 1/2 blockdiag(Omega^2, I), so x'Qx is the modal strain plus kinetic
/// energy (J).
pub fn energy_weighting(plant: &ModalPlant) -> Mat<f64> {
    let m = plant.n_modes();
    Mat::from_fn(2 * m, 2 * m, |i, j| match (i == j, i < m) {
        (true, true) => 0.5 * plant.omega()[i] * plant.omega()[i],
        (true, false) => 0.5,
        _ => 0.0,
    })
}

/// Coupled LQR on every mode of `plant` (the controlled plant) with the
/// energy weighting and R = r I (one weight for all actuators) or
/// diag(r) (one per actuator).
///
/// # Examples
///
/// Modes 1 and 2 of the thesis beam (plant as in [`ModalPlant::new`], but
/// with the actuator at node 8, off the mid-span node of mode 2), R = 1e-4;
/// the loop on the full 6-mode plant is stable:
///
/// ```
/// # use modal_core::model::Dof;
/// # use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// # use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
/// # let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// # let plant = ModalPlant::new(&beam, &PlantSpec {
/// #     modes: None,
/// #     actuators: &[LoadPattern::point("actuator", 8, Dof::Y)],
/// #     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
/// #     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// # })?;
/// use modal_core::analysis::closed_loop::closed_loop;
/// use modal_core::design::coupled_lqr;
///
/// let (modes12, _) = plant.split(&[1, 2])?;
/// let lqr = coupled_lqr(&modes12, &[1e-4])?;
/// assert_eq!((lqr.gain.nrows(), lqr.gain.ncols()), (1, 4));
/// assert!(lqr.eigenvalues.iter().all(|z| z.re < 0.0));
/// let cl = closed_loop(&plant, &[1, 2], &lqr.gain, None)?;
/// assert!(cl.is_stable(0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn coupled_lqr(plant: &ModalPlant, r: &[f64]) -> Result<GainSolution, DesignError> {
    let na = plant.actuator_names().len();
    if na == 0 {
        return Err(DesignError::NoActuators);
    }
    let weights = super::one_or_each(r, na, "R", "actuator")?;
    if let Some(&bad) = weights.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(ArgumentError::out_of_range("R", bad, "finite and > 0").into());
    }
    let rm = Mat::from_fn(na, na, |i, j| if i == j { weights[i] } else { 0.0 });
    let q = energy_weighting(plant);
    lqr(plant.a().as_ref(), plant.b().as_ref(), q.as_ref(), rm.as_ref(), None).map_err(DesignError::from)
}

/// A steady-state Kalman observer on every mode of `plant` (the observer
/// plant): process noise enters through the disturbance inputs (if the
/// plant has none, through the actuators) with covariance `process_noise`
/// (one value per input, or one for all, N^2 s), sensor noise covariance
/// `sensor_noise` (one per sensor or one for all).
pub fn kalman_observer(
    plant: &ModalPlant,
    process_noise: &[f64],
    sensor_noise: &[f64],
) -> Result<GainSolution, DesignError> {
    let g = if plant.disturbance_names().is_empty() {
        plant.b()
    } else {
        plant.b_w()
    };
    let ns = plant.sensor_names().len();
    if ns == 0 {
        return Err(DesignError::NoSensors);
    }
    let diag = |v: &[f64], n: usize, name: &'static str, each: &str| -> Result<Mat<f64>, DesignError> {
        let v = super::one_or_each(v, n, name, each)?;
        if let Some(&bad) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(ArgumentError::out_of_range(name, bad, "finite and > 0").into());
        }
        Ok(Mat::from_fn(n, n, |i, j| if i == j { v[i] } else { 0.0 }))
    };
    let qn = diag(process_noise, g.ncols(), "process_noise", "noise input")?;
    let rn = diag(sensor_noise, ns, "sensor_noise", "sensor")?;
    lqe(
        plant.a().as_ref(),
        g.as_ref(),
        plant.c().as_ref(),
        qn.as_ref(),
        rn.as_ref(),
        None,
    )
    .map_err(DesignError::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arg_of(e: &RiccatiError) -> &str {
        match e {
            RiccatiError::NotPositiveDefinite { arg } => arg,
            RiccatiError::Linalg(LinalgError::Argument(a)) => a.arg(),
            other => panic!("not an argument error: {other}"),
        }
    }

    fn eye(n: usize) -> Mat<f64> {
        Mat::identity(n, n)
    }

    /// A stable 2-state system with one input and one output.
    fn system() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        (
            faer::mat![[0.0, 1.0], [-4.0, -0.4]],
            faer::mat![[0.0], [1.0]],
            faer::mat![[1.0, 0.0]],
        )
    }

    #[test]
    fn lqe_and_dlqe_name_their_own_arguments() {
        let (a, g, c) = system();
        let (qn, rn) = (eye(1), eye(1));
        for solve in [lqe, dlqe] {
            let bad_g = Mat::<f64>::zeros(3, 1);
            let e = solve(a.as_ref(), bad_g.as_ref(), c.as_ref(), qn.as_ref(), rn.as_ref(), None).unwrap_err();
            assert_eq!(arg_of(&e), "G", "{e}");
            let bad_c = Mat::<f64>::zeros(1, 3);
            let e = solve(a.as_ref(), g.as_ref(), bad_c.as_ref(), qn.as_ref(), rn.as_ref(), None).unwrap_err();
            assert_eq!(arg_of(&e), "C", "{e}");
            let bad_qn = faer::mat![[f64::NAN]];
            let e = solve(a.as_ref(), g.as_ref(), c.as_ref(), bad_qn.as_ref(), rn.as_ref(), None).unwrap_err();
            assert_eq!(arg_of(&e), "QN", "{e}");
            let bad_rn = faer::mat![[-1.0]];
            let e = solve(a.as_ref(), g.as_ref(), c.as_ref(), qn.as_ref(), bad_rn.as_ref(), None).unwrap_err();
            assert_eq!(arg_of(&e), "RN", "{e}");
            let nn = faer::mat![[0.1]];
            assert!(solve(
                a.as_ref(),
                g.as_ref(),
                c.as_ref(),
                qn.as_ref(),
                rn.as_ref(),
                Some(nn.as_ref())
            )
            .is_ok());
        }
    }

    #[test]
    fn lqe_with_a_wrong_shape_nn_is_an_error_naming_nn_not_a_panic() {
        let (a, g, c) = system();
        let (qn, rn) = (eye(1), eye(1));
        let nn = Mat::<f64>::zeros(3, 2);
        for solve in [lqe, dlqe] {
            let e = solve(
                a.as_ref(),
                g.as_ref(),
                c.as_ref(),
                qn.as_ref(),
                rn.as_ref(),
                Some(nn.as_ref()),
            )
            .unwrap_err();
            assert_eq!(arg_of(&e), "NN", "{e}");
        }
    }

    #[test]
    fn lqr_and_dlqr_name_n_and_r() {
        let (a, b, _) = system();
        let (q, r) = (eye(2), eye(1));
        for solve in [lqr, dlqr] {
            let n = Mat::<f64>::zeros(3, 1);
            let e = solve(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), Some(n.as_ref())).unwrap_err();
            assert_eq!(arg_of(&e), "N", "{e}");
            assert!(e.to_string().contains("`N`"), "{e}");
            // Indefinite: refused by both (dlqr takes a semidefinite R, as SciPy).
            let bad_r = faer::mat![[-1.0]];
            let e = solve(a.as_ref(), b.as_ref(), q.as_ref(), bad_r.as_ref(), None).unwrap_err();
            assert_eq!(arg_of(&e), "R", "{e}");
        }
    }
}
