//! Constrained control allocation: the actuator forces that best realise a
//! demanded modal force within the force limits,
//! F = argmin ||B_L F - f||^2 subject to |F_i| <= F_max,i,
//! a small QP solved with clarabel at each controller sample, against the
//! plain pseudo-inverse plus saturation F = clamp(B_L^+ f) (what the runtime
//! does). The comparison tells a user what saturation costs in realised
//! modal force.
//!
//! B_L is the (m_c, n_a) modal participation of the actuators on the
//! controlled modes; f (m_c) is the modal force demand (N per sqrt(kg)).
//! A Tikhonov term eps ||F||^2 (eps = 1e-8 ||B_L||_F^2, a relative bias of that order in the fit) makes the QP's
//! solution unique when B_L has more columns than rank: with loose limits it
//! is then the minimum-norm least-squares force, the pseudo-inverse's.
//!
//! Each solve is scaled: with s = ||f|| / ||B_L||_F the QP is solved for
//! z = F / s (unit-size demand, limits F_max / s) and F = s z. Without it
//! clarabel reported demands of 1e5-1e6 N/sqrt(kg) (observer peaking) as
//! dual infeasible. Limits above the a-priori bound on the optimum,
//! ||z*|| <= ||f / s|| / sqrt(eps) = 1e4, never bind and are capped there,
//! so a 1e6 N limit next to a 0.02 N one does not spoil the scaling.

use super::discrete::DiscreteDesign;
use super::dyn_controller::{ControllerForm, FormConfig};
use crate::error::{name_enum, ArgumentError};
use crate::runtime::kernel::{observe, DenseAd};
use crate::runtime::ControllerStep;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT};
use faer::Mat;

/// How the forces are allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AllocationMethod {
    /// The box-constrained least-squares QP (clarabel).
    ConstrainedQp,
    /// F = clamp(B_L^+ f, -F_max, F_max).
    PseudoInverseSaturation,
}

// "saturate" (also "saturation") and "qp".
name_enum!(AllocationMethod, "method", {
    PseudoInverseSaturation => "saturate" | "saturation",
    ConstrainedQp => "qp",
});

/// What is wrong with an allocation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AllocationError {
    /// A bad argument, named as in Python (`B_L`, `f`, `F_max`) or by the
    /// Rust parameter (`out`, `g`, `allocator`).
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// The QP solver failed.
    #[error("the allocation QP did not solve (clarabel status {0})")]
    Solver(String),
}

impl crate::error::Classify for AllocationError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) => ErrorKind::Input,
            Self::Solver(_) => ErrorKind::Computation,
        }
    }
}

/// Allocates modal force demands to limited actuators; holds its solver
/// and scratch, so [`Allocator::allocate`] does not allocate for the
/// pseudo-inverse and reuses the factorised QP structure.
pub struct Allocator {
    method: AllocationMethod,
    /// (m, n) row-major.
    b_l: Vec<f64>,
    /// (n, m) row-major pseudo-inverse.
    pinv: Vec<f64>,
    f_max: Vec<f64>,
    m: usize,
    /// ||B_L||_F.
    b_norm: f64,
    q: Vec<f64>,
    /// Scaled constraint right-hand side [F_max / s; F_max / s] (2 n_a).
    bounds: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
}

/// Scaled limits above this never bind (see the module doc) and are capped.
const SCALED_LIMIT_CAP: f64 = 2e4;

impl core::fmt::Debug for Allocator {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Allocator")
            .field("method", &self.method)
            .field("m", &self.m)
            .field("f_max", &self.f_max)
            .finish()
    }
}

impl Allocator {
    /// An allocator for `b_l` (m_c, n_a) and per-actuator limits `f_max`
    /// (N, n_a values, or one for all).
    pub fn new(b_l: &Mat<f64>, f_max: &[f64], method: AllocationMethod) -> Result<Self, AllocationError> {
        let (m, n) = (b_l.nrows(), b_l.ncols());
        let f_max = super::one_or_each(f_max, n, "F_max", "actuator")?;
        if let Some((index, &value)) = f_max.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v > 0.0)) {
            return Err(ArgumentError::out_of_range(format!("F_max[{index}]"), value, "finite and > 0 (N)").into());
        }
        crate::linalg::check_finite(b_l.as_ref(), "B_L")?;
        let flat: Vec<f64> = (0..m).flat_map(|i| (0..n).map(move |j| b_l[(i, j)])).collect();
        let (pinv, _) = crate::linalg::pinv(b_l).map_err(|e| AllocationError::Solver(e.to_string()))?;
        let pinv: Vec<f64> = (0..n)
            .flat_map(|i| (0..m).map(move |j| (i, j)))
            .map(|(i, j)| pinv[(i, j)])
            .collect();
        let solver = match method {
            AllocationMethod::PseudoInverseSaturation => None,
            AllocationMethod::ConstrainedQp => {
                // P = 2 (B'B + eps I), upper triangle; constraints F <= Fmax, -F <= Fmax.
                let btb = b_l.transpose() * b_l;
                let eps = 1e-8 * b_l.norm_l2().powi(2);
                let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
                for j in 0..n {
                    for i in 0..=j {
                        ri.push(i);
                        ci.push(j);
                        vi.push(2.0 * (btb[(i, j)] + if i == j { eps } else { 0.0 }));
                    }
                }
                let p = CscMatrix::new_from_triplets(n, n, ri, ci, vi);
                let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
                for j in 0..n {
                    ri.extend([j, n + j]);
                    ci.extend([j, j]);
                    vi.extend([1.0, -1.0]);
                }
                let a = CscMatrix::new_from_triplets(2 * n, n, ri, ci, vi);
                let b: Vec<f64> = f_max.iter().chain(&f_max).copied().collect();
                let settings = DefaultSettings {
                    verbose: false,
                    presolve_enable: false,
                    ..Default::default()
                };
                let q = vec![0.0; n];
                Some(
                    DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(2 * n)], settings)
                        .map_err(|e| AllocationError::Solver(format!("{e:?}")))?,
                )
            }
        };
        Ok(Self {
            method,
            b_l: flat,
            pinv,
            f_max,
            m,
            b_norm: b_l.norm_l2(),
            q: vec![0.0; n],
            bounds: vec![0.0; 2 * n],
            solver,
        })
    }

    /// Number of actuators.
    pub fn n_actuators(&self) -> usize {
        self.f_max.len()
    }

    /// Number of modal force demands.
    pub fn n_modes(&self) -> usize {
        self.m
    }

    /// The method.
    pub fn method(&self) -> AllocationMethod {
        self.method
    }

    /// Forces `out` (N, n_a) for the modal demand `f` (m_c); returns the
    /// residual ||B_L F - f||.
    pub fn allocate(&mut self, f: &[f64], out: &mut [f64]) -> Result<f64, AllocationError> {
        let (m, n) = (self.m, self.f_max.len());
        if f.len() != m {
            return Err(ArgumentError::length("f", m, f.len()).into());
        }
        if out.len() != n {
            return Err(ArgumentError::length("out", n, out.len()).into());
        }
        ArgumentError::check_finite("f", f)?;
        match self.solver.as_mut() {
            None => {
                for (i, o) in out.iter_mut().enumerate() {
                    let v: f64 = (0..m).map(|j| self.pinv[i * m + j] * f[j]).sum();
                    *o = v.clamp(-self.f_max[i], self.f_max[i]);
                }
            }
            Some(_) if f.iter().all(|v| *v == 0.0) || self.b_norm == 0.0 => out.fill(0.0),
            Some(solver) => {
                let scale = f.iter().map(|v| v * v).sum::<f64>().sqrt() / self.b_norm;
                // q = -2 B' f / s; limits F_max / s, capped where they cannot bind.
                for (j, q) in self.q.iter_mut().enumerate() {
                    *q = -2.0 * (0..m).map(|i| self.b_l[i * n + j] * f[i]).sum::<f64>() / scale;
                }
                for (j, l) in self.f_max.iter().enumerate() {
                    let b = (l / scale).min(SCALED_LIMIT_CAP);
                    self.bounds[j] = b;
                    self.bounds[n + j] = b;
                }
                solver
                    .update_q(&self.q)
                    .and_then(|_| solver.update_b(&self.bounds))
                    .map_err(|e| AllocationError::Solver(format!("{e:?}")))?;
                solver.solve();
                match solver.solution.status {
                    SolverStatus::Solved | SolverStatus::AlmostSolved => {}
                    s => return Err(AllocationError::Solver(format!("{s:?}"))),
                }
                for ((o, x), l) in out.iter_mut().zip(&solver.solution.x).zip(&self.f_max) {
                    *o = (x * scale).clamp(-l, *l);
                }
            }
        }
        Ok((0..m)
            .map(|i| {
                let r: f64 = (0..n).map(|j| self.b_l[i * n + j] * out[j]).sum::<f64>() - f[i];
                r * r
            })
            .sum::<f64>()
            .sqrt())
    }
}

/// A discrete observer controller whose state feedback demands modal forces
/// f = -G x_hat, realised by an [`Allocator`]; the observer is the
/// runtime's predictor form and uses the allocated (applied) forces.
#[derive(Debug)]
pub struct AllocatingController {
    /// The observer (dense predictor form; its K and limits unused).
    observer: FormConfig,
    /// (m_c, n_x) modal gain, row-major.
    g: Vec<f64>,
    allocator: Allocator,
    x: Vec<f64>,
    x_next: Vec<f64>,
    innov: Vec<f64>,
    f: Vec<f64>,
    forces: Vec<f64>,
    /// Sum of squared allocation residuals over the samples so far.
    pub residual_sq_sum: f64,
    /// Samples so far.
    pub samples: usize,
    /// First allocation failure, if any (the force is then zero).
    pub failure: Option<AllocationError>,
}

impl AllocatingController {
    /// From a discrete design (its K is not used; its limits neither) and
    /// the modal gain `g` (m_c, n_x) on the observer state.
    pub fn new(design: &DiscreteDesign, g: &Mat<f64>, allocator: Allocator) -> Result<Self, AllocationError> {
        let (nx, ny, nu) = design.sizes();
        if g.ncols() != nx || g.nrows() != allocator.n_modes() {
            return Err(ArgumentError::shape("g", (allocator.n_modes(), nx), (g.nrows(), g.ncols())).into());
        }
        if allocator.n_actuators() != nu {
            return Err(ArgumentError::Shape {
                arg: "allocator".into(),
                expected: format!("{nu} actuators"),
                found: format!("{} actuators", allocator.n_actuators()),
            }
            .into());
        }
        let flat = |m: &Mat<f64>| -> Vec<f64> {
            (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
                .collect()
        };
        Ok(Self {
            observer: design
                .form_config(ControllerForm::DensePredictor)
                .expect("the dense predictor form has no precondition"),
            g: flat(g),
            x: vec![0.0; nx],
            x_next: vec![0.0; nx],
            innov: vec![0.0; ny],
            f: vec![0.0; g.nrows()],
            forces: vec![0.0; nu],
            allocator,
            residual_sq_sum: 0.0,
            samples: 0,
            failure: None,
        })
    }

    /// Sets the observer estimate (n_x values).
    pub fn set_estimate(&mut self, x_hat: &[f64]) {
        self.x.copy_from_slice(x_hat);
    }

    /// RMS allocation residual ||B_L F - f|| over the samples so far.
    pub fn rms_residual(&self) -> f64 {
        (self.residual_sq_sum / self.samples.max(1) as f64).sqrt()
    }
}

impl ControllerStep<f64> for AllocatingController {
    fn n_inputs(&self) -> usize {
        self.innov.len()
    }
    fn n_outputs(&self) -> usize {
        self.forces.len()
    }
    fn n_states(&self) -> usize {
        self.x.len()
    }
    fn step(&mut self, measurements: &[f64], forces_out: &mut [f64]) {
        let nx = self.x.len();
        for (i, f) in self.f.iter_mut().enumerate() {
            *f = -(0..nx).map(|j| self.g[i * nx + j] * self.x[j]).sum::<f64>();
        }
        match self.allocator.allocate(&self.f, &mut self.forces) {
            Ok(r) => self.residual_sq_sum += r * r,
            Err(e) => {
                self.forces.iter_mut().for_each(|v| *v = 0.0);
                self.failure.get_or_insert(e);
            }
        }
        self.samples += 1;
        // The runtime's observer update with the applied forces (no
        // measurement check: the allocation is a simulation model).
        let c = &self.observer;
        let m = c.observer(DenseAd(&c.ad));
        observe(
            &m,
            false,
            &mut self.x,
            measurements,
            &self.forces,
            &mut self.innov,
            &mut self.x_next,
        );
        forces_out.copy_from_slice(&self.forces);
    }
    fn reset(&mut self) {
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.residual_sq_sum = 0.0;
        self.samples = 0;
        self.failure = None;
    }
    fn estimate(&self) -> &[f64] {
        &self.x
    }
}
