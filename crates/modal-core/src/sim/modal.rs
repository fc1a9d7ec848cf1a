//! The modal plant in its structured form for time stepping: A is
//! block-diagonal in 2x2 modal blocks, so one derivative costs
//! O(m (1 + n_u + n_w)) and one output row O(m), never O(m^2).

use crate::plant::{ModalPlant, Quantity};

/// Per-mode dynamics and input participations of a modal plant, flat and
/// row-major for the inner loops. State x = [eta (m); eta' (m)].
#[derive(Clone, Debug)]
pub struct ModalDynamics {
    /// omega_r^2 (1/s^2).
    pub omega2: Vec<f64>,
    /// 2 zeta_r omega_r (1/s).
    pub two_zeta_omega: Vec<f64>,
    /// (m, n_u) B_L = Phi_a^T, row-major.
    pub b_u: Vec<f64>,
    /// (m, n_w) Phi_w^T, row-major.
    pub b_w: Vec<f64>,
    /// Number of actuator inputs n_u.
    pub n_u: usize,
    /// Number of disturbance inputs n_w.
    pub n_w: usize,
}

impl ModalDynamics {
    /// The dynamics of `plant`.
    pub fn new(plant: &ModalPlant) -> Self {
        let m = plant.n_modes();
        let (bu, bw) = (plant.modal_input(), plant.modal_disturbance());
        Self {
            omega2: plant.omega().iter().map(|w| w * w).collect(),
            two_zeta_omega: plant
                .omega()
                .iter()
                .zip(plant.damping())
                .map(|(w, z)| 2.0 * z * w)
                .collect(),
            b_u: (0..m).flat_map(|r| (0..bu.ncols()).map(move |j| bu[(r, j)])).collect(),
            b_w: (0..m).flat_map(|r| (0..bw.ncols()).map(move |j| bw[(r, j)])).collect(),
            n_u: bu.ncols(),
            n_w: bw.ncols(),
        }
    }

    /// Number of modes m.
    pub fn n_modes(&self) -> usize {
        self.omega2.len()
    }

    /// Modal force of mode r: B_L u + Phi_w^T w (row r).
    #[inline(always)]
    pub fn modal_force(&self, r: usize, u: &[f64], w: &[f64]) -> f64 {
        let mut f = 0.0;
        for (b, v) in self.b_u[r * self.n_u..(r + 1) * self.n_u].iter().zip(u) {
            f += b * v;
        }
        for (b, v) in self.b_w[r * self.n_w..(r + 1) * self.n_w].iter().zip(w) {
            f += b * v;
        }
        f
    }

    /// x' = A x + B u + B_w w (`w` may be empty for no disturbance).
    #[inline]
    pub fn derivative(&self, x: &[f64], u: &[f64], w: &[f64], dx: &mut [f64]) {
        let m = self.n_modes();
        let (eta, vel) = x.split_at(m);
        let (deta, dvel) = dx.split_at_mut(m);
        deta.copy_from_slice(vel);
        for r in 0..m {
            dvel[r] = -self.omega2[r] * eta[r] - self.two_zeta_omega[r] * vel[r] + self.modal_force(r, u, w);
        }
    }
}

/// Output rows over modal states: row i reads quantity q_i of
/// sum_r `shape[i][r]` eta_r.
#[derive(Clone, Debug)]
pub struct OutputMap {
    /// (n_out, m) shape rows, row-major.
    pub shapes: Vec<f64>,
    /// Quantity of each row.
    pub quantities: Vec<Quantity>,
    m: usize,
}

impl OutputMap {
    /// From rows of length m.
    pub fn new(m: usize, rows: impl IntoIterator<Item = (Quantity, Vec<f64>)>) -> Self {
        let mut shapes = Vec::new();
        let mut quantities = Vec::new();
        for (q, row) in rows {
            assert_eq!(row.len(), m, "output row length");
            shapes.extend(row);
            quantities.push(q);
        }
        Self { shapes, quantities, m }
    }

    /// The sensor rows of `plant`.
    pub fn sensors(plant: &ModalPlant) -> Self {
        let p = plant.modal_output();
        Self::new(
            plant.n_modes(),
            plant
                .quantities()
                .iter()
                .enumerate()
                .map(|(i, &q)| (q, (0..p.ncols()).map(|r| p[(i, r)]).collect())),
        )
    }

    /// Whether any row reads an acceleration (which needs x').
    pub fn needs_derivative(&self) -> bool {
        self.quantities.contains(&Quantity::Acceleration)
    }

    /// Evaluates every row at state `x` with derivative `dx` (only read for
    /// acceleration rows).
    #[inline]
    pub fn eval(&self, x: &[f64], dx: &[f64], out: &mut [f64]) {
        let m = self.m;
        for (i, (o, q)) in out.iter_mut().zip(&self.quantities).enumerate() {
            let src = match q {
                Quantity::Displacement => &x[..m],
                Quantity::Velocity => &x[m..],
                Quantity::Acceleration => &dx[m..],
            };
            let mut acc = 0.0;
            for (s, v) in self.shapes[i * m..(i + 1) * m].iter().zip(src) {
                acc += s * v;
            }
            *o = acc;
        }
    }
}
