//! The loop under model error: the structure's modal data, which the
//! uncertainty changes, and the controller, which it does not.
//!
//! The controller is what was designed on the nominal model and runs on the
//! rig, written as one strictly proper state space from the sensors to the
//! actuator commands (positive feedback, u = K_c(s) y):
//!
//! - observer controller on the modes O (thesis 4.3-4.4), with an optional
//!   analog prefilter on every sensor, state xi = [x_f; x_hat]:
//!   x_hat' = (A_o - B_o K - L C_o + L D_o K) x_hat + L y_f, u = -K x_hat,
//!   all of A_o, B_o, C_o, D_o the *nominal* plant's;
//! - true-state feedback (a reference run): u = -K x_O, read from the
//!   structure's own modal states of the modes O.
//!
//! With the structure's (perturbed) modal state space (A_p, B_p, C_p, D_p)
//! the closed loop is
//! z' = [[A_p, B_p C_k], [B_k C_p, A_k + B_k D_p C_k]] z, z = [x; xi],
//! the same matrix as [`closed_loop`](crate::analysis::closed_loop::closed_loop)
//! (and `closed_loop_filtered`) on the nominal plant.
//!
//! Frequency responses are built from the pieces: the structure's modal
//! pole-residue sums (closed form, exact for any perturbation) and the
//! controller's K_c(jw) by a dense LU of (jw I - A_k) on its exactly
//! balanced form (A_k is fixed, small: 2 m_o + filter states).

use super::modal_form::{Feedback, ModalController};
use super::uncertainty::Perturbation;
use super::RobustError;
use crate::analysis::filters::AnalogFilter;
use crate::error::ArgumentError;
use crate::linalg::check_matrix;
use crate::linalg::eig::{balance, eigenvalues};
use crate::plant::{ModalPlant, Quantity};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};

/// The modal data of a structure that model error acts on (row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParameters {
    /// Mode numbers, in state order.
    pub mode_numbers: Vec<u32>,
    /// Natural frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Damping ratios.
    pub zeta: Vec<f64>,
    /// (m, na) actuator participation Phi_a^T.
    pub phi_a: Vec<f64>,
    /// (m, nw) disturbance participation.
    pub phi_w: Vec<f64>,
    /// (ns, m) gain-weighted shape rows at the sensors.
    pub phi_s: Vec<f64>,
    /// Sensor quantities (ns).
    pub quantities: Vec<Quantity>,
    /// Number of actuators.
    pub na: usize,
    /// Number of disturbances.
    pub nw: usize,
    /// Number of sensors.
    pub ns: usize,
}

impl PlantParameters {
    /// The modal data of `plant`, followed by the modes of `residual` that
    /// `plant` lacks (modes the design left out; same actuators,
    /// disturbances and sensors, by name).
    pub fn new(plant: &ModalPlant, residual: Option<&ModalPlant>) -> Result<Self, RobustError> {
        let (na, nw, ns) = (
            plant.actuator_names().len(),
            plant.disturbance_names().len(),
            plant.sensor_names().len(),
        );
        let mut p = Self {
            mode_numbers: Vec::new(),
            omega: Vec::new(),
            zeta: Vec::new(),
            phi_a: Vec::new(),
            phi_w: Vec::new(),
            phi_s: Vec::new(),
            quantities: plant.quantities().to_vec(),
            na,
            nw,
            ns,
        };
        let mut cols: Vec<(&ModalPlant, usize)> = (0..plant.n_modes()).map(|r| (plant, r)).collect();
        if let Some(res) = residual {
            if res.actuator_names() != plant.actuator_names()
                || res.disturbance_names() != plant.disturbance_names()
                || res.sensor_names() != plant.sensor_names()
                || res.quantities() != plant.quantities()
            {
                return Err(RobustError::Input(
                    "residual_modes: the residual plant must have the same actuators, disturbances and sensors (names and quantities) as the plant".into(),
                ));
            }
            for r in 0..res.n_modes() {
                if !plant.mode_numbers().contains(&res.mode_numbers()[r]) {
                    cols.push((res, r));
                }
            }
        }
        let m = cols.len();
        p.phi_s = vec![0.0; ns * m];
        for (q, &(src, r)) in cols.iter().enumerate() {
            p.mode_numbers.push(src.mode_numbers()[r]);
            p.omega.push(src.omega()[r]);
            p.zeta.push(src.damping()[r]);
            p.phi_a.extend((0..na).map(|j| src.modal_input()[(r, j)]));
            p.phi_w.extend((0..nw).map(|j| src.modal_disturbance()[(r, j)]));
            for i in 0..ns {
                p.phi_s[i * m + q] = src.modal_output()[(i, r)];
            }
        }
        Ok(p)
    }

    /// Number of modes m.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// The structure `self` with the errors of `p` (same sizes), into `out`
    /// (a copy of `self` in size; no allocation).
    pub fn perturb_into(&self, p: &Perturbation, out: &mut Self) {
        let (m, na, ns) = (self.n_modes(), self.na, self.ns);
        for r in 0..m {
            out.omega[r] = self.omega[r] * (1.0 + p.frequency[r]);
            out.zeta[r] = self.zeta[r] * (1.0 + p.damping[r]);
            for j in 0..na {
                out.phi_a[r * na + j] =
                    self.phi_a[r * na + j] * (1.0 + p.actuator_shape[r * na + j]) * (1.0 + p.actuator_gain[j]);
            }
        }
        for i in 0..ns {
            for r in 0..m {
                out.phi_s[i * m + r] =
                    self.phi_s[i * m + r] * (1.0 + p.sensor_shape[i * m + r]) * (1.0 + p.sensor_gain[i]);
            }
        }
    }

    /// Poles of the structure (1/s), upper one of each pair.
    pub fn poles(&self) -> Vec<c64> {
        self.omega
            .iter()
            .zip(&self.zeta)
            .map(|(&w, &z)| c64::new(-z * w, w * (1.0 - z * z).max(0.0).sqrt()))
            .collect()
    }

    /// The state-space matrices (A_p, B_p, C_p, D_p) of the structure.
    pub fn matrices(&self) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
        let (m, na, ns) = (self.n_modes(), self.na, self.ns);
        let mut a = Mat::zeros(2 * m, 2 * m);
        let mut b = Mat::zeros(2 * m, na);
        let mut c = Mat::zeros(ns, 2 * m);
        let mut d = Mat::zeros(ns, na);
        for r in 0..m {
            let (w, z) = (self.omega[r], self.zeta[r]);
            a[(r, m + r)] = 1.0;
            a[(m + r, r)] = -w * w;
            a[(m + r, m + r)] = -2.0 * z * w;
            for j in 0..na {
                b[(m + r, j)] = self.phi_a[r * na + j];
            }
            for i in 0..ns {
                let p = self.phi_s[i * m + r];
                let (cd, cv) = match self.quantities[i] {
                    Quantity::Displacement => (p, 0.0),
                    Quantity::Velocity => (0.0, p),
                    Quantity::Acceleration => (-p * w * w, -p * 2.0 * z * w),
                };
                c[(i, r)] = cd;
                c[(i, m + r)] = cv;
                if self.quantities[i] == Quantity::Acceleration {
                    for j in 0..na {
                        d[(i, j)] += p * self.phi_a[r * na + j];
                    }
                }
            }
        }
        (a, b, c, d)
    }

    /// Modal second-order factor 1 / (omega^2 - w^2 + 2 i zeta omega w) of
    /// mode r at w (rad/s).
    fn modal(&self, r: usize, w: f64) -> c64 {
        let (om, z) = (self.omega[r], self.zeta[r]);
        c64::new(om * om - w * w, 2.0 * z * om * w).inv()
    }

    /// The open-loop response (sensor units per N) from disturbance `j` to
    /// sensor `i` at `w` (rad/s).
    pub(crate) fn open_entry(&self, i: usize, j: usize, w: f64) -> c64 {
        let m = self.n_modes();
        let q = self.quantity_factor(i, w);
        let mut h = c64::new(0.0, 0.0);
        for r in 0..m {
            h += self.modal(r, w) * (self.phi_s[i * m + r] * self.phi_w[r * self.nw + j]);
        }
        h * q
    }

    /// Sensor i's factor (jw)^k of its quantity.
    fn quantity_factor(&self, i: usize, w: f64) -> c64 {
        match self.quantities[i] {
            Quantity::Displacement => c64::new(1.0, 0.0),
            Quantity::Velocity => c64::new(0.0, w),
            Quantity::Acceleration => c64::new(-w * w, 0.0),
        }
    }
}

/// The controller that runs on the rig, fixed under model error.
#[derive(Clone, Debug)]
pub struct LoopController {
    pub(super) kind: Kind,
    /// Modes of the controller state (observer modes, or the modes whose
    /// true states are fed back).
    pub(super) state_modes: Vec<u32>,
    /// (na, 2 m_o) gain K over the state modes.
    pub(super) k: Mat<f64>,
    /// Whether a prefilter is part of the controller.
    pub(super) filtered: bool,
    /// The modal form of a dynamic controller, when well conditioned.
    pub(super) modal: Option<ModalController>,
}

#[derive(Clone, Debug)]
pub(super) enum Kind {
    /// xi' = A_k xi + B_k y, u = C_k xi; `a`, `b`, `c` on the balanced
    /// state (an exact similarity), `poles` the eigenvalues of A_k.
    Dynamic {
        a: Mat<f64>,
        b: Mat<f64>,
        c: Mat<f64>,
        poles: Vec<c64>,
    },
    /// u = -K x_O on the structure's true modal states.
    StateFeedback,
}

impl LoopController {
    /// The controller of the gain `k` (na, 2 m_o) on the modes `modes` of
    /// the nominal `plant`, with the observer gain `l` (2 m_o, ns) (and an
    /// analog prefilter on every sensor), or true-state feedback without
    /// `l`.
    pub fn new(
        plant: &ModalPlant,
        modes: &[u32],
        k: &Mat<f64>,
        l: Option<&Mat<f64>>,
        filter: Option<&AnalogFilter>,
    ) -> Result<Self, RobustError> {
        let (obs, _) = plant
            .split(modes)
            .map_err(|e| RobustError::Input(format!("modes: {e}")))?;
        let (na, ns, no) = (plant.actuator_names().len(), plant.sensor_names().len(), obs.n_states());
        check_matrix(k.as_ref(), "K", na, no)?;
        let kind = match l {
            None => {
                if filter.is_some() {
                    return Err(RobustError::Input(
                        "prefilter: a prefilter needs an observer (true-state feedback reads no sensor)".into(),
                    ));
                }
                Kind::StateFeedback
            }
            Some(l) => {
                check_matrix(l.as_ref(), "L", no, ns)?;
                let o = obs.matrices();
                let obs_block = &o.a - &o.b * k - l * &o.c + l * &o.d * k;
                let (nf, ff) = match filter {
                    None => (0, None),
                    Some(f) => (f.a.nrows(), Some(f)),
                };
                let nfa = ns * nf;
                let n = nfa + no;
                let mut a = Mat::zeros(n, n);
                let mut b = Mat::zeros(n, ns);
                let mut c = Mat::zeros(na, n);
                a.as_mut().get_mut(nfa..n, nfa..n).copy_from(&obs_block);
                c.as_mut().get_mut(.., nfa..n).copy_from(-k);
                match ff {
                    None => b.as_mut().get_mut(nfa..n, ..).copy_from(l),
                    Some(f) => {
                        for i in 0..ns {
                            let f0 = i * nf;
                            a.as_mut().get_mut(f0..f0 + nf, f0..f0 + nf).copy_from(&f.a);
                            for p in 0..nf {
                                b[(f0 + p, i)] = f.b[(p, 0)];
                            }
                            for r in 0..no {
                                for p in 0..nf {
                                    a[(nfa + r, f0 + p)] += l[(r, i)] * f.c[(0, p)];
                                }
                                b[(nfa + r, i)] += l[(r, i)] * f.d;
                            }
                        }
                    }
                }
                let poles = eigenvalues(a.as_ref()).ok_or(RobustError::NoConvergence("controller eigenvalues"))?;
                let (ab, s) = balance(a.as_ref());
                let bb = Mat::from_fn(n, ns, |i, j| b[(i, j)] / s[i]);
                let cb = Mat::from_fn(na, n, |i, j| c[(i, j)] * s[j]);
                Kind::Dynamic {
                    a: ab,
                    b: bb,
                    c: cb,
                    poles,
                }
            }
        };
        Ok(Self::from_kind(kind, modes.to_vec(), k.clone(), filter.is_some()))
    }

    /// The controller of `kind` with its modal form computed.
    pub(super) fn from_kind(kind: Kind, state_modes: Vec<u32>, k: Mat<f64>, filtered: bool) -> Self {
        let modal = match &kind {
            Kind::Dynamic { a, b, c, .. } => ModalController::new(a, b, c),
            Kind::StateFeedback => None,
        };
        Self {
            kind,
            state_modes,
            k,
            filtered,
            modal,
        }
    }

    /// The controller as the characteristic function needs it, when the
    /// fast path applies (module docs of `roots`).
    pub(super) fn feedback<'a>(&'a self, pos: &'a [usize]) -> Option<Feedback<'a>> {
        match &self.kind {
            Kind::StateFeedback => Some(Feedback::State { k: &self.k, pos }),
            Kind::Dynamic { .. } => self.modal.as_ref().map(Feedback::Modal),
        }
    }

    /// Trace of the closed-loop matrix on the structure `p`:
    /// tr(A_p) + tr(A_k) + tr(B_k D_p C_k) (observer), tr(A_p - B_p K S)
    /// (state feedback).
    pub(super) fn closed_trace(&self, p: &PlantParameters, pos: &[usize]) -> f64 {
        let m = p.n_modes();
        let (na, ns) = (p.na, p.ns);
        let mut t: f64 = (0..m).map(|r| -2.0 * p.zeta[r] * p.omega[r]).sum();
        match &self.kind {
            Kind::StateFeedback => {
                let mo = pos.len();
                for (q, &r) in pos.iter().enumerate() {
                    for j in 0..na {
                        t -= p.phi_a[r * na + j] * self.k[(j, mo + q)];
                    }
                }
            }
            Kind::Dynamic { a, b, c, .. } => {
                t += (0..a.nrows()).map(|i| a[(i, i)]).sum::<f64>();
                for i in 0..ns {
                    if p.quantities[i] != Quantity::Acceleration {
                        continue;
                    }
                    for j in 0..na {
                        // D_p[i, j] (C_k B_k)[j, i].
                        let d: f64 = (0..m).map(|r| p.phi_s[i * m + r] * p.phi_a[r * na + j]).sum();
                        let cb: f64 = (0..a.nrows()).map(|l| c[(j, l)] * b[(l, i)]).sum();
                        t += d * cb;
                    }
                }
            }
        }
        t
    }

    /// Number of controller states.
    pub fn n_states(&self) -> usize {
        match &self.kind {
            Kind::Dynamic { a, .. } => a.nrows(),
            Kind::StateFeedback => 0,
        }
    }

    /// Modes of the controller state.
    pub fn state_modes(&self) -> &[u32] {
        &self.state_modes
    }

    /// Whether the controller reads the sensors (an observer) rather than
    /// the true modal states.
    pub fn has_observer(&self) -> bool {
        matches!(self.kind, Kind::Dynamic { .. })
    }

    /// Whether a prefilter is part of the controller.
    pub fn is_filtered(&self) -> bool {
        self.filtered
    }

    /// Eigenvalues of the controller's own A_k (empty for state feedback).
    pub fn poles(&self) -> &[c64] {
        match &self.kind {
            Kind::Dynamic { poles, .. } => poles,
            Kind::StateFeedback => &[],
        }
    }

    /// Positions of the state modes in `p` (an error for a mode it lacks).
    pub fn positions(&self, p: &PlantParameters) -> Result<Vec<usize>, RobustError> {
        self.state_modes
            .iter()
            .map(|m| {
                p.mode_numbers
                    .iter()
                    .position(|x| x == m)
                    .ok_or_else(|| RobustError::from(ArgumentError::unknown("modes", m, "a mode number of the plant")))
            })
            .collect()
    }

    /// The closed-loop state matrix of the structure `p` with this
    /// controller (module docs), into `a` (resized).
    pub fn closed_matrix(&self, p: &PlantParameters, pos: &[usize], a: &mut Mat<f64>) {
        let m = p.n_modes();
        let (na, ns) = (p.na, p.ns);
        let np = 2 * m;
        let nk = self.n_states();
        let n = np + nk;
        a.resize_with(n, n, |_, _| 0.0);
        a.fill(0.0);
        for r in 0..m {
            let (w, z) = (p.omega[r], p.zeta[r]);
            a[(r, m + r)] = 1.0;
            a[(m + r, r)] = -w * w;
            a[(m + r, m + r)] = -2.0 * z * w;
        }
        match &self.kind {
            Kind::StateFeedback => {
                let mo = pos.len();
                // A_p - B_p K S.
                for r in 0..m {
                    for (q, &pq) in pos.iter().enumerate() {
                        let (mut kd, mut kv) = (0.0, 0.0);
                        for j in 0..na {
                            let bj = p.phi_a[r * na + j];
                            kd += bj * self.k[(j, q)];
                            kv += bj * self.k[(j, mo + q)];
                        }
                        a[(m + r, pq)] -= kd;
                        a[(m + r, m + pq)] -= kv;
                    }
                }
            }
            Kind::Dynamic {
                a: ak, b: bk, c: ck, ..
            } => {
                // B_p C_k.
                for r in 0..m {
                    for c in 0..nk {
                        let mut s = 0.0;
                        for j in 0..na {
                            s += p.phi_a[r * na + j] * ck[(j, c)];
                        }
                        a[(m + r, np + c)] = s;
                    }
                }
                // B_k C_p and B_k D_p C_k.
                let mut dck = vec![0.0; ns * nk];
                for i in 0..ns {
                    for r in 0..m {
                        let ph = p.phi_s[i * m + r];
                        let (w, z) = (p.omega[r], p.zeta[r]);
                        let (cd, cv) = match p.quantities[i] {
                            Quantity::Displacement => (ph, 0.0),
                            Quantity::Velocity => (0.0, ph),
                            Quantity::Acceleration => {
                                for c in 0..nk {
                                    let mut s = 0.0;
                                    for j in 0..na {
                                        s += p.phi_a[r * na + j] * ck[(j, c)];
                                    }
                                    dck[i * nk + c] += ph * s;
                                }
                                (-ph * w * w, -ph * 2.0 * z * w)
                            }
                        };
                        for row in 0..nk {
                            let g = bk[(row, i)];
                            a[(np + row, r)] += g * cd;
                            a[(np + row, m + r)] += g * cv;
                        }
                    }
                }
                for row in 0..nk {
                    for c in 0..nk {
                        let mut s = ak[(row, c)];
                        for i in 0..ns {
                            s += bk[(row, i)] * dck[i * nk + c];
                        }
                        a[(np + row, np + c)] = s;
                    }
                }
            }
        }
    }

    /// The closed-loop response from disturbance `j` to sensor `i` at `w`
    /// (rad/s) with an actuator delay `delay_s` (s): the (i, j) entry of
    /// [`LoopAt::closed_yw`] without allocation, for the controllers with a
    /// modal form (or true-state feedback) and at most 8 actuators and 16
    /// sensors; `None` otherwise (use [`response`](Self::response)).
    pub(crate) fn closed_entry(
        &self,
        p: &PlantParameters,
        pos: &[usize],
        w: f64,
        delay_s: f64,
        i: usize,
        j: usize,
    ) -> Option<c64> {
        use super::modal_form::{NA_MAX, NS_MAX};
        use crate::analysis::frf::lu_solve;
        let (m, na, ns, nw) = (p.n_modes(), p.na, p.ns, p.nw);
        if na > NA_MAX || ns > NS_MAX {
            return None;
        }
        let zero = c64::new(0.0, 0.0);
        let one = c64::new(1.0, 0.0);
        // L (na x na) and the disturbance's path through the controller kw (na).
        let mut l = [zero; NA_MAX * NA_MAX];
        let mut kw = [zero; NA_MAX];
        // G_yu row i and G_yw entry (i, j).
        let mut gu_i = [zero; NA_MAX];
        let mut gw_i = zero;
        match &self.kind {
            Kind::StateFeedback => {
                let mo = pos.len();
                let jw = c64::new(0.0, w);
                for (q, &r) in pos.iter().enumerate() {
                    let g = p.modal(r, w);
                    for a in 0..na {
                        let f = -((jw * self.k[(a, mo + q)] + self.k[(a, q)]) * g);
                        for b in 0..na {
                            l[a * na + b] += f * p.phi_a[r * na + b];
                        }
                        kw[a] += f * p.phi_w[r * nw + j];
                    }
                }
                let qi = p.quantity_factor(i, w);
                for r in 0..m {
                    let f = p.modal(r, w) * qi * p.phi_s[i * m + r];
                    for (g, &b) in gu_i[..na].iter_mut().zip(&p.phi_a[r * na..(r + 1) * na]) {
                        *g += f * b;
                    }
                    gw_i += f * p.phi_w[r * nw + j];
                }
            }
            Kind::Dynamic { .. } => {
                let mc = self.modal.as_ref()?;
                let mut kc = [zero; NA_MAX * NS_MAX];
                let mut dkc = [zero; NA_MAX * NS_MAX];
                mc.eval(c64::new(0.0, w), na, ns, &mut kc, &mut dkc);
                let mut gu = [zero; NS_MAX * NA_MAX];
                let mut gw = [zero; NS_MAX];
                for s in 0..ns {
                    let qs = p.quantity_factor(s, w);
                    for r in 0..m {
                        let f = p.modal(r, w) * qs * p.phi_s[s * m + r];
                        for a in 0..na {
                            gu[s * na + a] += f * p.phi_a[r * na + a];
                        }
                        gw[s] += f * p.phi_w[r * nw + j];
                    }
                }
                for a in 0..na {
                    for s in 0..ns {
                        let k = kc[a * ns + s];
                        for b in 0..na {
                            l[a * na + b] += k * gu[s * na + b];
                        }
                        kw[a] += k * gw[s];
                    }
                }
                gu_i[..na].copy_from_slice(&gu[i * na..(i + 1) * na]);
                gw_i = gw[i];
            }
        }
        if delay_s != 0.0 {
            let e = c64::new((w * delay_s).cos(), -(w * delay_s).sin());
            for v in l[..na * na].iter_mut().chain(kw[..na].iter_mut()) {
                *v *= e;
            }
        }
        // (I - L) x = kw.
        let mut a = [zero; NA_MAX * NA_MAX];
        for r in 0..na {
            for c in 0..na {
                a[r * na + c] = if r == c { one - l[r * na + c] } else { -l[r * na + c] };
            }
        }
        let x = &mut kw[..na];
        lu_solve(&mut a[..na * na], x, na, 1);
        if !x.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
            return None;
        }
        let mut h = gw_i;
        for c in 0..na {
            h += gu_i[c] * x[c];
        }
        Some(h)
    }

    /// The loop's pieces at w (rad/s) for the structure `p` with an
    /// actuator delay `delay_s` (s): the loop transfer at the actuator
    /// inputs L(jw) = e^{-jw tau} K_c(jw) M_u(jw) (na, na, positive
    /// feedback: u = L u_applied), and e^{-jw tau} K_c M_w (na, nw), G_yu
    /// (ns, na), G_yw (ns, nw) for the closed-loop response from the
    /// disturbances to the sensors.
    pub fn response(&self, p: &PlantParameters, pos: &[usize], w: f64, delay_s: f64) -> LoopAt {
        let m = p.n_modes();
        let (na, ns, nw) = (p.na, p.ns, p.nw);
        let zero = c64::new(0.0, 0.0);
        let g: Vec<c64> = (0..m).map(|r| p.modal(r, w)).collect();
        // Sensor transfers G_yu, G_yw (modal sums, acceleration form exact).
        let mut g_yu = Mat::<c64>::zeros(ns, na);
        let mut g_yw = Mat::<c64>::zeros(ns, nw);
        for i in 0..ns {
            let q = p.quantity_factor(i, w);
            for (r, &gr) in g.iter().enumerate() {
                let f = gr * q * p.phi_s[i * m + r];
                for j in 0..na {
                    g_yu[(i, j)] += f * p.phi_a[r * na + j];
                }
                for j in 0..nw {
                    g_yw[(i, j)] += f * p.phi_w[r * nw + j];
                }
            }
        }
        let (kc_u, kc_w) = match &self.kind {
            Kind::StateFeedback => {
                // u = -K [eta_O; eta_O'], eta_r = g_r phi_r . input, eta_r' = jw eta_r.
                let mo = pos.len();
                let jw = c64::new(0.0, w);
                let mut ku = Mat::<c64>::zeros(na, na);
                let mut kw = Mat::<c64>::zeros(na, nw);
                for i in 0..na {
                    for (q, &r) in pos.iter().enumerate() {
                        let f = (jw * self.k[(i, mo + q)] + self.k[(i, q)]) * g[r] * (-1.0);
                        for j in 0..na {
                            ku[(i, j)] += f * p.phi_a[r * na + j];
                        }
                        for j in 0..nw {
                            kw[(i, j)] += f * p.phi_w[r * nw + j];
                        }
                    }
                }
                (ku, kw)
            }
            Kind::Dynamic { .. } if self.modal.is_some() => {
                let mc = self.modal.as_ref().expect("checked");
                let mut kc = vec![zero; na * ns];
                let mut dkc = vec![zero; na * ns];
                mc.eval(c64::new(0.0, w), na, ns, &mut kc, &mut dkc);
                let kc = Mat::<c64>::from_fn(na, ns, |i, j| kc[i * ns + j]);
                (&kc * &g_yu, &kc * &g_yw)
            }
            Kind::Dynamic { a, b, c, .. } => {
                let nk = a.nrows();
                let mut sys = Mat::<c64>::from_fn(nk, nk, |i, j| c64::new(-a[(i, j)], 0.0));
                for i in 0..nk {
                    sys[(i, i)] += c64::new(0.0, w);
                }
                let rhs = Mat::<c64>::from_fn(nk, ns, |i, j| c64::new(b[(i, j)], 0.0));
                let x = sys.partial_piv_lu().solve(&rhs);
                // K_c = C_k X (na, ns).
                let kc = Mat::<c64>::from_fn(na, ns, |i, j| {
                    let mut s = zero;
                    for l in 0..nk {
                        s += x[(l, j)] * c[(i, l)];
                    }
                    s
                });
                (&kc * &g_yu, &kc * &g_yw)
            }
        };
        let (mut kc_u, mut kc_w) = (kc_u, kc_w);
        if delay_s != 0.0 {
            let e = c64::new((w * delay_s).cos(), -(w * delay_s).sin());
            for v in kc_u
                .col_iter_mut()
                .flat_map(|c| c.iter_mut())
                .chain(kc_w.col_iter_mut().flat_map(|c| c.iter_mut()))
            {
                *v *= e;
            }
        }
        LoopAt {
            loop_gain: kc_u,
            kc_w,
            g_yu,
            g_yw,
        }
    }
}

/// The loop's transfer matrices at one frequency
/// ([`LoopController::response`]).
#[derive(Clone, Debug)]
pub struct LoopAt {
    /// (na, na) L = K_c M_u: u = L u_applied (positive feedback).
    pub loop_gain: Mat<c64>,
    /// (na, nw) K_c M_w.
    pub kc_w: Mat<c64>,
    /// (ns, na) sensor response to the actuators.
    pub g_yu: Mat<c64>,
    /// (ns, nw) sensor response to the disturbances.
    pub g_yw: Mat<c64>,
}

impl LoopAt {
    /// (ns, nw) closed-loop sensor response to the disturbances:
    /// G_yw + G_yu (I - L)^-1 K_c M_w.
    pub fn closed_yw(&self) -> Mat<c64> {
        let na = self.loop_gain.nrows();
        let mut i_l = Mat::<c64>::from_fn(na, na, |i, j| -self.loop_gain[(i, j)]);
        for i in 0..na {
            i_l[(i, i)] += c64::new(1.0, 0.0);
        }
        let u = i_l.partial_piv_lu().solve(&self.kc_w);
        &self.g_yw + &self.g_yu * &u
    }
}
