//! Sensor and actuator placement: rank single (node, DOF) locations and
//! choose k of them, by the lightly damped closed-form modal Gramians
//! ([`modal_controllability`], [`modal_observability`]).
//!
//! Measure. For candidate j and mode r let W_rj be the closed-form Gramian
//! entry. Each *target* mode is normalised by its best candidate,
//! t_rj = W_rj / max_j W_rj (dimensionless, in [0, 1]), so every target
//! mode counts alike. The spillover of candidate j is what it adds to the
//! *residual* modes, normalised the same way and averaged:
//! p_j = mean_(r residual) W_rj / max_j W_rj (in [0, 1]). A mode's frequency
//! and damping scale its Gramian alike at every candidate, so after this
//! normalisation the measure says where each mode is best reached (the
//! squared mode shape relative to its best candidate), and lambda trades the
//! targets against the residual modes. For a set S (selection vector z,
//! z_j = 1 for j in S) with N_r(z) = sum_j z_j t_rj the measure is
//!
//! - [`Criterion::GeometricMean`]: (prod_r N_r)^(1/m_t) - lambda sum_j z_j p_j
//!   (det^(1/m) of the diagonal target Gramian: the log-det criterion of
//!   Joshi and Boyd, in a form that stays concave with the penalty),
//! - [`Criterion::WorstMode`]: min_r N_r - lambda sum_j z_j p_j,
//!
//! with lambda = [`PlacementSettings::spillover_weight`]. Both are concave in
//! z, so maximising over 0 <= z <= 1, sum z = k (solved with clarabel: a
//! generalised power cone or an LP) gives an upper bound on the measure of
//! every k-set. The relaxed z is rounded to its k largest entries and
//! improved by single swaps. A candidate on a node of a target mode has
//! t_rj = 0, so its single-location score is -lambda p_j <= 0.

use crate::analysis::gramian::{modal_controllability, modal_observability};
use crate::error::{name_enum, ArgumentError};
use crate::model::{Dof, ModalModel};
use crate::plant::{LoadPattern, ModalPlant, PlantError, PlantSpec, Quantity, Sensor};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT, SupportedConeT::GenPowerConeT,
    SupportedConeT::NonnegativeConeT, SupportedConeT::ZeroConeT,
};
use faer::Mat;

/// What is wrong with a placement request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// No target modes.
    #[error("no target modes: give at least one mode to control or observe")]
    NoTargets,
    /// A mode both a target and residual.
    #[error("mode {0} is both a target and a residual mode")]
    Overlap(u32),
    /// No candidate locations.
    #[error("no candidate locations")]
    NoCandidates,
    /// A bad argument (`k`, an index of `set`, a setting out of range, a
    /// mode or location the model lacks), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// A mode with zero damping (its Gramian is infinite).
    #[error("mode {0} has zero damping: the Gramian measure needs damping > 0")]
    Undamped(u32),
    /// A target mode zero at every candidate.
    #[error("target mode {0} is zero at every candidate location: no choice can reach it")]
    Unreachable(u32),
    /// The candidate plant could not be assembled.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// The convex relaxation did not solve.
    #[error("the convex relaxation did not solve (clarabel status {0})")]
    Solver(String),
}

impl crate::error::Classify for PlacementError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Plant(e) => crate::error::Classify::kind(e),
            Self::Solver(_) => ErrorKind::Computation,
            Self::Argument(_)
            | Self::NoTargets
            | Self::Overlap(_)
            | Self::NoCandidates
            | Self::Undamped(_)
            | Self::Unreachable(_) => ErrorKind::Input,
        }
    }
}

/// What is being placed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Point actuators (unit force or moment at the DOF): controllability.
    Actuator,
    /// Point sensors of this quantity: observability.
    Sensor(Quantity),
}

/// The set measure maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Criterion {
    /// Geometric mean over target modes of the normalised set Gramian.
    #[default]
    GeometricMean,
    /// Smallest normalised set Gramian over the target modes.
    WorstMode,
}

// "geomean" (also "geometric_mean") and "worst" (also "worst_mode").
name_enum!(Criterion, "criterion", {
    GeometricMean => "geomean" | "geometric-mean",
    WorstMode => "worst" | "worst-mode",
});

/// A candidate location (user node id, DOF).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Candidate {
    /// User node id.
    pub node: u64,
    /// DOF at the node.
    pub dof: Dof,
}

/// Settings of a placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacementSettings {
    /// lambda: weight of the residual-mode (spillover) penalty, >= 0
    /// (dimensionless; 0 ignores spillover).
    pub spillover_weight: f64,
    /// The set measure.
    pub criterion: Criterion,
    /// Upper limit of single-swap improvement passes after the greedy pass
    /// or the rounding.
    pub max_swap_passes: usize,
    /// A candidate whose normalised measure t_rj is below this for some
    /// target mode sits on (or next to) a node of that mode and is never
    /// chosen (it is still ranked). Dimensionless, in [0, 1).
    pub min_target_fraction: f64,
}

impl Default for PlacementSettings {
    fn default() -> Self {
        Self {
            spillover_weight: 0.25,
            criterion: Criterion::GeometricMean,
            max_swap_passes: 20,
            min_target_fraction: 1e-6,
        }
    }
}

/// A placement problem: the model, the modes, the candidates and what is
/// placed, with the Gramian measures precomputed.
#[derive(Clone, Debug)]
pub struct PlacementProblem {
    candidates: Vec<Candidate>,
    targets: Vec<u32>,
    residual: Vec<u32>,
    settings: PlacementSettings,
    /// (m_t + m_r, n_c) closed-form Gramians, targets first.
    gramian: Mat<f64>,
    /// (m_t, n_c) normalised target measure, row-major per mode.
    t: Vec<f64>,
    /// n_c spillover penalties p_j.
    p: Vec<f64>,
    /// Candidates that reach every target mode (may be chosen).
    eligible: Vec<bool>,
}

/// Single-location scores.
#[derive(Clone, Debug)]
pub struct Ranking {
    /// Score of each candidate (the set measure of {j}), in candidate order.
    pub score: Vec<f64>,
    /// Target part of the score (without the penalty), in candidate order.
    pub target_measure: Vec<f64>,
    /// Spillover penalty p_j (before lambda), in candidate order.
    pub spillover: Vec<f64>,
    /// Candidate indices, best score first.
    pub order: Vec<usize>,
}

/// A chosen set of k locations.
#[derive(Clone, Debug)]
pub struct Selection {
    /// Chosen candidate indices, in the order picked (greedy) or by
    /// decreasing relaxed weight (relaxation).
    pub indices: Vec<usize>,
    /// The chosen locations.
    pub chosen: Vec<Candidate>,
    /// The set measure of the choice.
    pub measure: f64,
    /// The set measure of the greedy pass or of the rounded relaxation,
    /// before the single-swap improvement.
    pub measure_before_swaps: f64,
    /// Relaxation only: the relaxed optimum, an upper bound on the measure
    /// of every k-set (the larger of clarabel's primal and dual values).
    pub upper_bound: Option<f64>,
    /// Relaxation only: the relaxed selection vector z (n_c).
    pub relaxed: Vec<f64>,
}

impl PlacementProblem {
    /// Sets up placement of `role` for the `targets` on `model`. `residual`
    /// defaults to every other mode of the model; `candidates` to every DOF
    /// of every node.
    pub fn new(
        model: &ModalModel,
        targets: &[u32],
        residual: Option<&[u32]>,
        candidates: Option<&[Candidate]>,
        role: Role,
        settings: PlacementSettings,
    ) -> Result<Self, PlacementError> {
        let lam = settings.spillover_weight;
        let f = settings.min_target_fraction;
        if !(f.is_finite() && (0.0..1.0).contains(&f)) {
            return Err(ArgumentError::out_of_range("min_target_fraction", f, "in [0, 1)").into());
        }
        if !(lam.is_finite() && lam >= 0.0) {
            return Err(ArgumentError::out_of_range("spillover_weight", lam, "finite and >= 0").into());
        }
        if targets.is_empty() {
            return Err(PlacementError::NoTargets);
        }
        let residual: Vec<u32> = match residual {
            Some(r) => r.to_vec(),
            None => model
                .mode_numbers()
                .iter()
                .copied()
                .filter(|m| !targets.contains(m))
                .collect(),
        };
        if let Some(&m) = residual.iter().find(|m| targets.contains(m)) {
            return Err(PlacementError::Overlap(m));
        }
        let candidates: Vec<Candidate> = match candidates {
            Some(c) => c.to_vec(),
            None => model
                .node_ids()
                .iter()
                .flat_map(|&node| model.dofs().iter().map(move |&dof| Candidate { node, dof }))
                .collect(),
        };
        if candidates.is_empty() {
            return Err(PlacementError::NoCandidates);
        }
        let modes: Vec<u32> = targets.iter().chain(&residual).copied().collect();
        for &m in &modes {
            if model.damping()[model.mode_index(m)?] <= 0.0 {
                return Err(PlacementError::Undamped(m));
            }
        }
        let name = |c: &Candidate| format!("{} {}", c.node, c.dof);
        let gramian = match role {
            Role::Actuator => {
                let acts: Vec<LoadPattern> = candidates
                    .iter()
                    .map(|c| LoadPattern::point(name(c), c.node, c.dof))
                    .collect();
                let spec = PlantSpec {
                    modes: Some(&modes),
                    actuators: &acts,
                    ..Default::default()
                };
                modal_controllability(&ModalPlant::new(model, &spec)?)
            }
            Role::Sensor(q) => {
                let sens: Vec<Sensor> = candidates
                    .iter()
                    .map(|c| Sensor::point(name(c), c.node, c.dof, q))
                    .collect();
                let spec = PlantSpec {
                    modes: Some(&modes),
                    sensors: &sens,
                    ..Default::default()
                };
                modal_observability(&ModalPlant::new(model, &spec)?)
            }
        };
        let (mt, nc) = (targets.len(), candidates.len());
        // A target mode whose shape is below 1e-9 of its amplitude at every
        // candidate (W scales with the shape squared) cannot be reached.
        for &m in targets {
            let r = model.mode_index(m)?;
            let amp = model.mode_amplitudes()[r];
            let mut reach = 0.0f64;
            for c in &candidates {
                reach = reach.max(model.mode_shape(c.node, c.dof)?[r].abs());
            }
            if reach <= 1e-9 * amp {
                return Err(PlacementError::Unreachable(m));
            }
        }
        let normalised = |r: usize| -> Vec<f64> {
            let max = (0..nc).map(|j| gramian[(r, j)]).fold(0.0, f64::max);
            (0..nc)
                .map(|j| if max > 0.0 { gramian[(r, j)] / max } else { 0.0 })
                .collect()
        };
        let t: Vec<f64> = (0..mt).flat_map(normalised).collect();
        let mut p = vec![0.0; nc];
        for r in mt..modes.len() {
            for (pj, v) in p.iter_mut().zip(normalised(r)) {
                *pj += v / (modes.len() - mt) as f64;
            }
        }
        let eligible: Vec<bool> = (0..nc).map(|j| (0..mt).all(|r| t[r * nc + j] >= f)).collect();
        Ok(Self {
            eligible,
            candidates,
            targets: targets.to_vec(),
            residual,
            settings,
            gramian,
            t,
            p,
        })
    }

    /// The candidate locations, in index order.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// Target mode numbers (rows 0..m_t of [`Self::gramian`]).
    pub fn targets(&self) -> &[u32] {
        &self.targets
    }

    /// Residual mode numbers (the following rows of [`Self::gramian`]).
    pub fn residual(&self) -> &[u32] {
        &self.residual
    }

    /// (m_t + m_r, n_c) closed-form Gramian entries W_rj (s m^2 / N^2 for a
    /// force actuator and a displacement sensor; see the gramian module).
    pub fn gramian(&self) -> &Mat<f64> {
        &self.gramian
    }

    /// Whether each candidate may be chosen (it reaches every target mode
    /// to at least [`PlacementSettings::min_target_fraction`]).
    pub fn eligible(&self) -> &[bool] {
        &self.eligible
    }

    /// The settings.
    pub fn settings(&self) -> &PlacementSettings {
        &self.settings
    }

    fn n(&self) -> usize {
        self.candidates.len()
    }

    /// Target part of the measure from the per-mode sums N_r.
    fn target_part(&self, sums: &[f64]) -> f64 {
        match self.settings.criterion {
            Criterion::GeometricMean => {
                if sums.iter().any(|&s| s <= 0.0) {
                    0.0
                } else {
                    (sums.iter().map(|s| s.ln()).sum::<f64>() / sums.len() as f64).exp()
                }
            }
            Criterion::WorstMode => sums.iter().copied().fold(f64::INFINITY, f64::min),
        }
    }

    /// The set measure of the candidate indices `set` (see the module doc).
    pub fn measure(&self, set: &[usize]) -> Result<f64, PlacementError> {
        let n = self.n();
        if let Some(&index) = set.iter().find(|&&j| j >= n) {
            return Err(ArgumentError::out_of_range("set", index, format!("a candidate index < {n}")).into());
        }
        let mut sums = vec![0.0; self.targets.len()];
        Ok(self.measure_into(set, &mut sums))
    }

    fn measure_into(&self, set: &[usize], sums: &mut [f64]) -> f64 {
        let n = self.n();
        for (r, s) in sums.iter_mut().enumerate() {
            *s = set.iter().map(|&j| self.t[r * n + j]).sum();
        }
        self.target_part(sums) - self.settings.spillover_weight * set.iter().map(|&j| self.p[j]).sum::<f64>()
    }

    /// Scores every single location.
    pub fn rank(&self) -> Ranking {
        let n = self.n();
        let mut sums = vec![0.0; self.targets.len()];
        let target_measure: Vec<f64> = (0..n)
            .map(|j| {
                for (r, s) in sums.iter_mut().enumerate() {
                    *s = self.t[r * n + j];
                }
                self.target_part(&sums)
            })
            .collect();
        let lam = self.settings.spillover_weight;
        let score: Vec<f64> = target_measure.iter().zip(&self.p).map(|(t, p)| t - lam * p).collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| score[b].total_cmp(&score[a]));
        Ranking {
            score,
            target_measure,
            spillover: self.p.clone(),
            order,
        }
    }

    fn check_k(&self, k: usize) -> Result<(), PlacementError> {
        let n_eligible = self.eligible.iter().filter(|&&e| e).count();
        if k == 0 || k > n_eligible {
            return Err(ArgumentError::out_of_range(
                "k",
                k,
                format!("1 <= k <= {n_eligible} (the candidates that reach every target mode)"),
            )
            .into());
        }
        Ok(())
    }

    fn selection(&self, mut indices: Vec<usize>, upper_bound: Option<f64>, relaxed: Vec<f64>) -> Selection {
        let mut sums = vec![0.0; self.targets.len()];
        let measure_before_swaps = self.measure_into(&indices, &mut sums);
        self.improve_by_swaps(&mut indices);
        Selection {
            measure_before_swaps,
            measure: self.measure_into(&indices, &mut sums),
            chosen: indices.iter().map(|&j| self.candidates[j]).collect(),
            indices,
            upper_bound,
            relaxed,
        }
    }

    /// Greedy choice of `k` locations: each step adds the candidate that
    /// raises the set measure most.
    pub fn greedy(&self, k: usize) -> Result<Selection, PlacementError> {
        self.check_k(k)?;
        let (n, mt) = (self.n(), self.targets.len());
        let lam = self.settings.spillover_weight;
        let mut base = vec![0.0; mt];
        let mut trial = vec![0.0; mt];
        let mut taken = vec![false; n];
        let mut set = Vec::with_capacity(k);
        let mut penalty = 0.0;
        for _ in 0..k {
            let mut best = (f64::NEG_INFINITY, usize::MAX);
            for j in (0..n).filter(|&j| !taken[j] && self.eligible[j]) {
                for r in 0..mt {
                    trial[r] = base[r] + self.t[r * n + j];
                }
                let v = self.target_part(&trial) - lam * (penalty + self.p[j]);
                if v > best.0 {
                    best = (v, j);
                }
            }
            let j = best.1;
            taken[j] = true;
            set.push(j);
            penalty += self.p[j];
            for (r, b) in base.iter_mut().enumerate() {
                *b += self.t[r * n + j];
            }
        }
        Ok(self.selection(set, None, Vec::new()))
    }

    /// Convex relaxation (clarabel) of the choice of `k` locations, rounded
    /// to the k largest relaxed weights and improved by single swaps;
    /// reports the relaxed optimum as an upper bound.
    pub fn relaxed(&self, k: usize) -> Result<Selection, PlacementError> {
        self.check_k(k)?;
        let (z, bound) = self.solve_relaxation(k)?;
        let mut order: Vec<usize> = (0..self.n()).collect();
        order.sort_by(|&a, &b| z[b].total_cmp(&z[a]));
        Ok(self.selection(order[..k].to_vec(), Some(bound), z))
    }

    /// Single-swap local search: replace a member by an eligible
    /// non-member while the measure rises (at most `max_swap_passes` passes).
    fn improve_by_swaps(&self, set: &mut [usize]) {
        let n = self.n();
        let mut sums = vec![0.0; self.targets.len()];
        let mut inside = vec![false; n];
        for &j in set.iter() {
            inside[j] = true;
        }
        let mut current = self.measure_into(set, &mut sums);
        for _ in 0..self.settings.max_swap_passes {
            let mut improved = false;
            for pos in 0..set.len() {
                let old = set[pos];
                let mut best = (current, old);
                for (j, (&is_in, &ok)) in inside.iter().zip(&self.eligible).enumerate() {
                    if is_in || !ok {
                        continue;
                    }
                    set[pos] = j;
                    let v = self.measure_into(set, &mut sums);
                    if v > best.0 + 1e-12 * best.0.abs() {
                        best = (v, j);
                    }
                }
                set[pos] = best.1;
                if best.1 != old {
                    inside[old] = false;
                    inside[best.1] = true;
                    current = best.0;
                    improved = true;
                }
            }
            if !improved {
                break;
            }
        }
    }

    /// maximise J(z) over 0 <= z <= 1, sum z = k (z_j = 0 off the eligible
    /// candidates): returns (z, upper bound).
    fn solve_relaxation(&self, k: usize) -> Result<(Vec<f64>, f64), PlacementError> {
        let (nc, mt) = (self.n(), self.targets.len());
        let lam = self.settings.spillover_weight;
        let vars: Vec<usize> = (0..nc).filter(|&j| self.eligible[j]).collect();
        let n = vars.len();
        // Variables x = [z (n eligible), N (mt), t]; minimise -t + lam p'z.
        let nx = n + mt + 1;
        let it = n + mt;
        let mut q = vec![0.0; nx];
        for (v, &j) in vars.iter().enumerate() {
            q[v] = lam * self.p[j];
        }
        q[it] = -1.0;
        let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let mut push = |r: usize, c: usize, v: f64| {
            ri.push(r);
            ci.push(c);
            vi.push(v);
        };
        // Zero cone: sum z = k; N_r - sum_j t_rj z_j = 0.
        for v in 0..n {
            push(0, v, 1.0);
        }
        b.push(k as f64);
        for r in 0..mt {
            push(1 + r, n + r, 1.0);
            for (v, &j) in vars.iter().enumerate() {
                push(1 + r, v, -self.t[r * nc + j]);
            }
            b.push(0.0);
        }
        let mut row = 1 + mt;
        // Nonnegative: z >= 0, 1 - z >= 0.
        for v in 0..n {
            push(row + v, v, -1.0);
            push(row + n + v, v, 1.0);
        }
        b.extend(std::iter::repeat_n(0.0, n));
        b.extend(std::iter::repeat_n(1.0, n));
        row += 2 * n;
        let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(1 + mt), NonnegativeConeT(2 * n)];
        match (self.settings.criterion, mt) {
            (Criterion::GeometricMean, m) if m > 1 => {
                // (N, t) in the generalised power cone: prod N_r^(1/m) >= |t|.
                for r in 0..mt {
                    push(row + r, n + r, -1.0);
                }
                push(row + mt, it, -1.0);
                b.extend(std::iter::repeat_n(0.0, mt + 1));
                cones.push(GenPowerConeT(vec![1.0 / mt as f64; mt], 1));
            }
            _ => {
                // N_r - t >= 0 for every target mode.
                for r in 0..mt {
                    push(row + r, it, 1.0);
                    push(row + r, n + r, -1.0);
                }
                b.extend(std::iter::repeat_n(0.0, mt));
                cones.push(NonnegativeConeT(mt));
            }
        }
        let a = CscMatrix::new_from_triplets(b.len(), nx, ri, ci, vi);
        let p = CscMatrix::zeros((nx, nx));
        let settings = DefaultSettings {
            verbose: false,
            ..Default::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| PlacementError::Solver(format!("{e:?}")))?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            s => return Err(PlacementError::Solver(format!("{s:?}"))),
        }
        let mut z = vec![0.0; nc];
        for (v, &j) in vars.iter().enumerate() {
            z[j] = sol.x[v].clamp(0.0, 1.0);
        }
        let bound = (-sol.obj_val).max(-sol.obj_val_dual);
        Ok((z, bound))
    }
}
