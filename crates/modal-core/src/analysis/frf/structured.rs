//! The structured closed-loop route ([`LoopFrf`]): modal 2x2 resolvents
//! of the plant and the observer closed by the Woodbury identity.

use super::{check_frequencies, lu_solve, Frf, FrfError};
use crate::analysis::closed_loop::ClosedLoop;
use crate::error::ArgumentError;
use crate::linalg::check_matrix;
use crate::plant::ModalPlant;
use faer::{c64, Mat};
use std::f64::consts::PI;

/// Row-major dense complex helpers for the small per-frequency systems.
fn cmul(a: &[c64], b: &[c64], n: usize, k: usize, m: usize, out: &mut [c64]) {
    for i in 0..n {
        for j in 0..m {
            out[i * m + j] = (0..k).map(|l| a[i * k + l] * b[l * m + j]).sum();
        }
    }
}

/// The closed-loop responses of [`LoopFrf::eval`], all at the same
/// frequencies. The external control input v adds to the actuator command:
/// u = -K x_hat + v (or -K x_o + v without an observer).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopResponse {
    /// Sensors from the disturbances, (n_sensors, n_disturbances).
    pub y_w: Frf,
    /// Sensors from the control input v, (n_sensors, n_actuators).
    pub y_v: Frf,
    /// Actuator commands (forces) from the disturbances, (n_actuators, n_disturbances).
    pub u_w: Frf,
    /// Actuator commands from v, (n_actuators, n_actuators).
    pub u_v: Frf,
}

/// Exact closed-loop FRF of the loop [`closed_loop`](crate::analysis::closed_loop::closed_loop)
/// assembles from the same arguments, evaluated through the transfer
/// functions of its modal parts instead of the resolvent of the 2N + 2 m_o
/// closed-loop matrix.
///
/// Per frequency s = jw, with R(s) = (sI - A)^-1 of the plant and R_o(s) of
/// the observer's modes (2x2 blocks, closed form):
/// - plant: y = G_yu u + G_yw w, G_yu = C R B + D, G_yw = C R B_w + D_w;
/// - observer and gain: (I + P C_o + Q K) x_hat = P y + Q v with
///   P = R_o L, Q = R_o (B_o - L D_o); by the Woodbury identity
///   x_hat = U (I + V U)^-1 [y; v], U = [P, Q], V = [C_o; K], so
///   u = F_y y + F_v v with an (n_s + n_a)-square solve;
/// - loop: y = (I - G_yu F_y)^-1 (G_yw w + G_yu F_v v), u = F_y y + F_v v.
///
/// Without an observer: u = (I + K S R B)^-1 (v - K S R B_w w). Every solve
/// is n_s or n_a + n_s square, so the cost is O(N (n_s + n_a)^2) per
/// frequency and the accuracy that of the modal sums: no eigenvectors of the
/// non-normal closed-loop matrix, no orthogonal reduction mixing its
/// entries of 1 to 1e13.
#[derive(Clone, Debug)]
pub struct LoopFrf {
    ns: usize,
    na: usize,
    nw: usize,
    /// Plant per mode (omega^2, 2 zeta omega).
    plant_modes: Vec<(f64, f64)>,
    /// Every scalar transfer function needed, in the order G_yu (ns x na),
    /// G_yw (ns x nw), then I + V U (r x r) with an observer, or I + K S R B
    /// (na x na) and K S R B_w (na x nw) without.
    table: Vec<ModalSum>,
    observer: bool,
    max_real_part: f64,
}

/// constant + sum_r g_r(s) (alpha_r + s beta_r) over the plant modes, with
/// g_r = 1 / (omega_r^2 + 2 zeta_r omega_r s + s^2).
#[derive(Clone, Debug)]
struct ModalSum {
    constant: f64,
    alpha: Vec<f64>,
    beta: Vec<f64>,
}

impl ModalSum {
    fn zero(n: usize, constant: f64) -> Self {
        Self {
            constant,
            alpha: vec![0.0; n],
            beta: vec![0.0; n],
        }
    }
}

fn eye(n: usize, i: usize, j: usize) -> f64 {
    if i == j && i < n {
        1.0
    } else {
        0.0
    }
}

impl LoopFrf {
    /// Prepares the loop of `plant` with the gain `k` (n_actuators, 2 m_o) on
    /// the modes `modes` and the optional observer gain `l` (2 m_o,
    /// n_sensors): the loop `cl`, which must be what
    /// `closed_loop(plant, modes, k, l)` returned (its gain blocks are
    /// checked against `k` and `l`). Refuses an unstable `cl`
    /// ([`FrfError::Unstable`]).
    pub fn new(
        plant: &ModalPlant,
        modes: &[u32],
        k: &Mat<f64>,
        l: Option<&Mat<f64>>,
        cl: &ClosedLoop,
    ) -> Result<Self, FrfError> {
        if !cl.is_stable(0.0) {
            return Err(FrfError::Unstable {
                max_real_part: cl.max_real_part,
            });
        }
        let n = plant.n_modes();
        let ss = plant.matrices();
        let (ns, na, nw) = (ss.c.nrows(), ss.b.ncols(), ss.b_w.ncols());
        let (obs, _) = plant.split(modes).map_err(|_| {
            ArgumentError::out_of_range("modes", format!("{modes:?}"), "distinct mode numbers of the plant")
        })?;
        let mo = obs.n_modes();
        check_matrix(k.as_ref(), "K", na, 2 * mo)?;
        // The loop must be this one: u = c_u z carries -K on the controller states.
        let off = cl.a.nrows() - if l.is_some() { 2 * mo } else { 2 * n };
        let pos: Vec<usize> = modes
            .iter()
            .map(|m| plant.mode_numbers().iter().position(|x| x == m).unwrap_or(0))
            .collect();
        let k_col = |q: usize| {
            if l.is_some() {
                off + q
            } else {
                pos[q % mo] + (q / mo) * n
            }
        };
        let same = cl.c_u.nrows() == na
            && cl.b_w.ncols() == nw
            && cl.c_y.nrows() == ns
            && (0..na).all(|i| (0..2 * mo).all(|q| cl.c_u[(i, k_col(q))] == -k[(i, q)]));
        if !same {
            return Err(ArgumentError::Shape {
                arg: "cl".into(),
                expected: "the loop closed_loop(plant, modes, k, l) returns".into(),
                found: format!("a loop of {} states", cl.a.nrows()),
            }
            .into());
        }
        let plant_modes: Vec<(f64, f64)> = plant
            .omega()
            .iter()
            .zip(plant.damping())
            .map(|(&w, &z)| (w * w, 2.0 * z * w))
            .collect();
        // Plant: C R [0; b] = sum_r g_r (C[i, r] + s C[i, N + r]) b_r.
        let plant_sum = |bm: &Mat<f64>, d: &Mat<f64>, i: usize, j: usize| {
            let mut m = ModalSum::zero(n, d[(i, j)]);
            for r in 0..n {
                m.alpha[r] = ss.c[(i, r)] * bm[(n + r, j)];
                m.beta[r] = ss.c[(i, n + r)] * bm[(n + r, j)];
            }
            m
        };
        let mut table = Vec::new();
        for (bm, d, p) in [(&ss.b, &ss.d, na), (&ss.b_w, &ss.d_w, nw)] {
            for i in 0..ns {
                for j in 0..p {
                    table.push(plant_sum(bm, d, i, j));
                }
            }
        }
        match l {
            Some(l) => {
                check_matrix(l.as_ref(), "L", 2 * mo, ns)?;
                let o = obs.matrices();
                let e = &o.b - l * &o.d;
                let r = ns + na;
                // I + V U, V = [C_o; K], U = R_o [L, E]; with
                // R_q = g [[s + 2 zeta omega, 1], [-omega^2, s]] on mode q:
                // V_i R_q U_j = g (alpha + s beta).
                let v = |i: usize, c: usize| if i < ns { o.c[(i, c)] } else { k[(i - ns, c)] };
                let u = |c: usize, j: usize| if j < ns { l[(c, j)] } else { e[(c, j - ns)] };
                for i in 0..r {
                    for j in 0..r {
                        let mut m = ModalSum::zero(n, eye(r, i, j));
                        for (q, &p) in pos.iter().enumerate() {
                            let (w2, tzw) = plant_modes[p];
                            let (vi_e, vi_r) = (v(i, q), v(i, mo + q));
                            let (uj_e, uj_r) = (u(q, j), u(mo + q, j));
                            m.alpha[p] += vi_e * (tzw * uj_e + uj_r) - w2 * vi_r * uj_e;
                            m.beta[p] += vi_e * uj_e + vi_r * uj_r;
                        }
                        table.push(m);
                    }
                }
            }
            None => {
                // K S R [0; b] = sum_q g_p (K[i, q] + s K[i, m_o + q]) b_p.
                for (bm, p_cols, unit) in [(&ss.b, na, true), (&ss.b_w, nw, false)] {
                    for i in 0..na {
                        for j in 0..p_cols {
                            let mut m = ModalSum::zero(n, if unit { eye(na, i, j) } else { 0.0 });
                            for (q, &p) in pos.iter().enumerate() {
                                m.alpha[p] += k[(i, q)] * bm[(n + p, j)];
                                m.beta[p] += k[(i, mo + q)] * bm[(n + p, j)];
                            }
                            table.push(m);
                        }
                    }
                }
            }
        }
        Ok(Self {
            ns,
            na,
            nw,
            plant_modes,
            table,
            observer: l.is_some(),
            max_real_part: cl.max_real_part,
        })
    }

    /// Largest real part of the closed-loop eigenvalues (1/s), < 0.
    pub fn max_real_part(&self) -> f64 {
        self.max_real_part
    }

    /// Every modal sum of the table at every frequency: (re, im), each
    /// (table entry, frequency) row-major. Contiguous in frequency, so the
    /// loops vectorise.
    fn sums(&self, w: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let nf = w.len();
        let n = self.plant_modes.len();
        let mut g_re = vec![0.0; n * nf];
        let mut g_im = vec![0.0; n * nf];
        for (r, &(w2, tzw)) in self.plant_modes.iter().enumerate() {
            let (gr, gi) = (&mut g_re[r * nf..(r + 1) * nf], &mut g_im[r * nf..(r + 1) * nf]);
            for k in 0..nf {
                let (x, y) = (w2 - w[k] * w[k], tzw * w[k]);
                let inv = 1.0 / (x * x + y * y);
                gr[k] = x * inv;
                gi[k] = -y * inv;
            }
        }
        let nq = self.table.len();
        let mut re = vec![0.0; nq * nf];
        let mut im = vec![0.0; nq * nf];
        for (q, m) in self.table.iter().enumerate() {
            let (qr, qi) = (&mut re[q * nf..(q + 1) * nf], &mut im[q * nf..(q + 1) * nf]);
            qr.fill(m.constant);
            for r in 0..n {
                let (a, b) = (m.alpha[r], m.beta[r]);
                if a == 0.0 && b == 0.0 {
                    continue;
                }
                let (gr, gi) = (&g_re[r * nf..(r + 1) * nf], &g_im[r * nf..(r + 1) * nf]);
                // g (a + i w b)
                for k in 0..nf {
                    let wb = w[k] * b;
                    qr[k] += gr[k] * a - gi[k] * wb;
                    qi[k] += gi[k] * a + gr[k] * wb;
                }
            }
        }
        (re, im)
    }

    /// One sensor, one actuator: the small solves in closed form.
    /// Observer: with M = I + V U = [[m11, m12], [m21, m22]] and
    /// det = det M, F_y = -m21 / det and F_v = m11 / det. True state:
    /// u = (v - K S R B_w w) / (1 + K S R B).
    fn eval_siso(
        &self,
        at: &dyn Fn(usize, usize) -> c64,
        nf: usize,
        y_w: &mut Vec<c64>,
        y_v: &mut Vec<c64>,
        u_w: &mut Vec<c64>,
        u_v: &mut Vec<c64>,
    ) {
        let nw = self.nw;
        let o_fb = 1 + nw;
        for k in 0..nf {
            let gyu = at(0, k);
            if self.observer {
                let (m11, m12, m21, m22) = (at(o_fb, k), at(o_fb + 1, k), at(o_fb + 2, k), at(o_fb + 3, k));
                let inv_det = (m11 * m22 - m12 * m21).inv();
                let (fy, fv) = (-m21 * inv_det, m11 * inv_det);
                let inv_t = (c64::new(1.0, 0.0) - gyu * fy).inv();
                let yv = gyu * fv * inv_t;
                for j in 0..nw {
                    let yw = at(1 + j, k) * inv_t;
                    y_w.push(yw);
                    u_w.push(fy * yw);
                }
                y_v.push(yv);
                u_v.push(fy * yv + fv);
            } else {
                let inv_m = at(o_fb, k).inv();
                for j in 0..nw {
                    let uw = -at(o_fb + 1 + j, k) * inv_m;
                    y_w.push(gyu * uw + at(1 + j, k));
                    u_w.push(uw);
                }
                y_v.push(gyu * inv_m);
                u_v.push(inv_m);
            }
        }
    }

    /// The closed-loop responses at `freqs_hz` (Hz).
    pub fn eval(&self, freqs_hz: &[f64]) -> Result<LoopResponse, FrfError> {
        let (ns, na, nw) = (self.ns, self.na, self.nw);
        // Every response block (sensors and forces, from w, v and the sums).
        check_frequencies(freqs_hz, ns + na, nw + ns + na)?;
        let nf = freqs_hz.len();
        let w: Vec<f64> = freqs_hz.iter().map(|f| 2.0 * PI * f).collect();
        let (re, im) = self.sums(&w);
        let at = |q: usize, k: usize| c64::new(re[q * nf + k], im[q * nf + k]);
        let z = c64::new(0.0, 0.0);
        let one = c64::new(1.0, 0.0);
        let (o_yu, o_yw, o_fb) = (0, ns * na, ns * na + ns * nw);
        let r = ns + na;
        let c = nw + na;
        let mut gyu = vec![z; ns * na];
        let mut m = vec![z; r * r];
        let mut zm = vec![z; r * r];
        let mut fy = vec![z; na * ns];
        let mut fv = vec![z; na * na];
        let mut t = vec![z; ns * ns];
        let mut rhs = vec![z; ns.max(na) * c];
        let mut uy = vec![z; ns.max(na) * c];
        let mut low = vec![z; na * r];
        let (mut y_w, mut y_v, mut u_w, mut u_v) = (
            Vec::with_capacity(nf * ns * nw),
            Vec::with_capacity(nf * ns * na),
            Vec::with_capacity(nf * na * nw),
            Vec::with_capacity(nf * na * na),
        );
        if ns == 1 && na == 1 {
            self.eval_siso(&at, nf, &mut y_w, &mut y_v, &mut u_w, &mut u_v);
        }
        for k in (0..nf).filter(|_| ns != 1 || na != 1) {
            for (q, g) in gyu.iter_mut().enumerate() {
                *g = at(o_yu + q, k);
            }
            if self.observer {
                // Z = (I + V U)^-1; F = [F_y, F_v - I] = -(VU)_low Z.
                for (q, mq) in m.iter_mut().enumerate() {
                    *mq = at(o_fb + q, k);
                }
                for (q, zq) in zm.iter_mut().enumerate() {
                    *zq = if q / r == q % r { one } else { z };
                }
                for (q, lq) in low.iter_mut().enumerate() {
                    *lq = m[(ns + q / r) * r + q % r] - eye(r, ns + q / r, q % r);
                }
                lu_solve(&mut m, &mut zm, r, r);
                for i in 0..na {
                    for j in 0..r {
                        let acc: c64 = -(0..r).map(|l| low[i * r + l] * zm[l * r + j]).sum::<c64>();
                        if j < ns {
                            fy[i * ns + j] = acc;
                        } else {
                            fv[i * na + j - ns] = acc + eye(na, i, j - ns);
                        }
                    }
                }
                // (I - G_yu F_y) [y_w, y_v] = [G_yw, G_yu F_v].
                for i in 0..ns {
                    for j in 0..ns {
                        t[i * ns + j] = eye(ns, i, j) - (0..na).map(|l| gyu[i * na + l] * fy[l * ns + j]).sum::<c64>();
                    }
                    for j in 0..nw {
                        rhs[i * c + j] = at(o_yw + i * nw + j, k);
                    }
                    for j in 0..na {
                        rhs[i * c + nw + j] = (0..na).map(|l| gyu[i * na + l] * fv[l * na + j]).sum();
                    }
                }
                lu_solve(&mut t, &mut rhs[..ns * c], ns, c);
                cmul(&fy, &rhs[..ns * c], na, ns, c, &mut uy);
                for i in 0..ns {
                    y_w.extend_from_slice(&rhs[i * c..i * c + nw]);
                }
                for i in 0..ns {
                    y_v.extend_from_slice(&rhs[i * c + nw..(i + 1) * c]);
                }
                for i in 0..na {
                    u_w.extend_from_slice(&uy[i * c..i * c + nw]);
                }
                for i in 0..na {
                    for j in 0..na {
                        u_v.push(uy[i * c + nw + j] + fv[i * na + j]);
                    }
                }
            } else {
                // (I + K S R B) [U_v, U_w] = [I, -K S R B_w].
                let mm = &mut m[..na * na];
                for (q, mq) in mm.iter_mut().enumerate() {
                    *mq = at(o_fb + q, k);
                }
                for i in 0..na {
                    for j in 0..na {
                        rhs[i * c + j] = if i == j { one } else { z };
                    }
                    for j in 0..nw {
                        rhs[i * c + na + j] = -at(o_fb + na * na + i * nw + j, k);
                    }
                }
                lu_solve(mm, &mut rhs[..na * c], na, c);
                // y = G_yu [U_v, U_w] + [0, G_yw].
                cmul(&gyu, &rhs[..na * c], ns, na, c, &mut uy[..ns * c]);
                for i in 0..ns {
                    y_v.extend_from_slice(&uy[i * c..i * c + na]);
                }
                for i in 0..ns {
                    for j in 0..nw {
                        y_w.push(uy[i * c + na + j] + at(o_yw + i * nw + j, k));
                    }
                }
                for i in 0..na {
                    u_w.extend_from_slice(&rhs[i * c + na..(i + 1) * c]);
                }
                for i in 0..na {
                    u_v.extend_from_slice(&rhs[i * c..i * c + na]);
                }
            }
        }
        let frf = |data, no, ni| Frf {
            frequencies_hz: freqs_hz.to_vec(),
            n_outputs: no,
            n_inputs: ni,
            data,
        };
        Ok(LoopResponse {
            y_w: frf(y_w, ns, nw),
            y_v: frf(y_v, ns, na),
            u_w: frf(u_w, na, nw),
            u_v: frf(u_v, na, na),
        })
    }
}
