//! The sampled loop: the runtime's discrete observer controller at Ts on the
//! structure, discretised exactly, with an exact actuator delay.
//!
//! The controller is the predictor-form observer controller the runtime
//! runs (`runtime::kernel::predictor_step`, without saturation): at sample k it
//! outputs u_k = -K x_k (x its estimate) and updates
//! x_(k+1) = (Ad - Ld Cd) x_k + (Bd - Ld Dd) u_k + Ld y_k. The command u_k
//! reaches the structure tau = (d + f) Ts later (d whole samples, 0 <= f < 1)
//! and is held to the next command (zero-order hold), so over
//! [t_k, t_k + f Ts) the structure feels u_(k-d-1) and over
//! [t_k + f Ts, t_(k+1)) u_(k-d). Per mode, exactly:
//!
//! q_(k+1) = Phi(Ts) q_k + Gamma((1 - f) Ts) u_(k-d) + Phi((1 - f) Ts) Gamma(f Ts) u_(k-d-1),
//!
//! with Phi, Gamma the closed-form modal transition
//! ([`ModeTransition`](crate::plant::ModeTransition)); the sensors read
//! y_k = C q_k + D F(t_k), F(t_k) the force held at t_k. The loop state is
//! [q (2 m); x (n_x); u_(k-1) .. u_(k-d-1)], and the loop is stable when
//! its spectral radius is below 1.

use super::loops::PlantParameters;
use super::margins::ShiftMargin;
use super::RobustError;
use crate::error::ArgumentError;
use crate::linalg::check_matrix;
use crate::linalg::eig::eigenvalues;
use crate::plant::{ModeTransition, Quantity};
use faer::Mat;

/// The discrete observer controller (predictor form) of a sampled loop, as
/// the runtime runs it: n_x states, `ns` sensors in, `na` forces (N) out.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledController {
    /// Sample time Ts (s).
    pub ts: f64,
    /// (n_x, n_x) Ad - Ld Cd.
    pub(crate) a: Mat<f64>,
    /// (n_x, na) Bd - Ld Dd.
    pub(crate) b: Mat<f64>,
    /// (n_x, ns) Ld.
    pub(crate) l: Mat<f64>,
    /// (na, n_x) K.
    pub(crate) k: Mat<f64>,
}

impl SampledController {
    /// The controller of a discrete design (`design::DiscreteDesign`'s
    /// matrices): sample time `ts` (s), Ad, Bd (n_x, na), Ld (n_x, ns),
    /// Cd (ns, n_x), Dd (ns, na), K (na, n_x).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ts: f64,
        ad: &Mat<f64>,
        bd: &Mat<f64>,
        ld: &Mat<f64>,
        cd: &Mat<f64>,
        dd: &Mat<f64>,
        k: &Mat<f64>,
    ) -> Result<Self, RobustError> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(ArgumentError::out_of_range("sample_time_s", ts, "finite and > 0").into());
        }
        let (nx, na, ns) = (ad.nrows(), bd.ncols(), ld.ncols());
        for (m, name, rows, cols) in [
            (ad, "Ad", nx, nx),
            (bd, "Bd", nx, na),
            (ld, "Ld", nx, ns),
            (cd, "Cd", ns, nx),
            (dd, "Dd", ns, na),
            (k, "K", na, nx),
        ] {
            check_matrix(m.as_ref(), name, rows, cols)?;
        }
        Ok(Self {
            ts,
            a: ad - ld * cd,
            b: bd - ld * dd,
            l: ld.clone(),
            k: k.clone(),
        })
    }

    /// Number of controller states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// The loop matrix on the structure `p` with an actuator delay
    /// `delay_s` (s, >= 0) (module docs).
    pub fn loop_matrix(&self, p: &PlantParameters, delay_s: f64) -> Mat<f64> {
        let (m, na, ns, nx) = (p.n_modes(), p.na, p.ns, self.n_states());
        let steps = delay_s / self.ts;
        let d = steps.floor().max(0.0) as usize;
        let f = (steps - d as f64).clamp(0.0, 1.0);
        let nq = 2 * m;
        // Columns of the command u_(k-j) (j = 0: -K x, not a state).
        let slot = |j: usize| nq + nx + (j - 1) * na;
        let n = nq + nx + (d + 1) * na;
        let mut z = Mat::<f64>::zeros(n, n);
        // Adds `v` times the column block of u_(k-j) to row `r`.
        let add_u = |z: &mut Mat<f64>, r: usize, j: usize, a: usize, v: f64| {
            if j == 0 {
                for c in 0..nx {
                    z[(r, nq + c)] -= v * self.k[(a, c)];
                }
            } else {
                z[(r, slot(j) + a)] += v;
            }
        };
        for r in 0..m {
            let full = ModeTransition::new(p.omega[r], p.zeta[r], self.ts);
            let late = ModeTransition::new(p.omega[r], p.zeta[r], (1.0 - f) * self.ts);
            let early = ModeTransition::new(p.omega[r], p.zeta[r], f * self.ts);
            let (i0, i1) = (r, m + r);
            z[(i0, i0)] = full.phi[0];
            z[(i0, i1)] = full.phi[1];
            z[(i1, i0)] = full.phi[2];
            z[(i1, i1)] = full.phi[3];
            // Gamma of the late part (u_(k-d)) and Phi(late) Gamma(early) (u_(k-d-1)).
            let g_new = late.gamma;
            let g_old = [
                late.phi[0] * early.gamma[0] + late.phi[1] * early.gamma[1],
                late.phi[2] * early.gamma[0] + late.phi[3] * early.gamma[1],
            ];
            for a in 0..na {
                let b = p.phi_a[r * na + a];
                for (row, gn, go) in [(i0, g_new[0], g_old[0]), (i1, g_new[1], g_old[1])] {
                    add_u(&mut z, row, d, a, gn * b);
                    if f > 0.0 {
                        add_u(&mut z, row, d + 1, a, go * b);
                    }
                }
            }
        }
        // Controller: x_(k+1) = A x + B u_k + L y_k, y_k = C q + D F(t_k).
        let held = if f > 0.0 { d + 1 } else { d };
        for i in 0..nx {
            let row = nq + i;
            for c in 0..nx {
                z[(row, nq + c)] += self.a[(i, c)];
            }
            for a in 0..na {
                add_u(&mut z, row, 0, a, self.b[(i, a)]);
            }
            for s in 0..ns {
                let l = self.l[(i, s)];
                if l == 0.0 {
                    continue;
                }
                for r in 0..m {
                    let ph = p.phi_s[s * m + r];
                    let (w, zt) = (p.omega[r], p.zeta[r]);
                    match p.quantities[s] {
                        Quantity::Displacement => z[(row, r)] += l * ph,
                        Quantity::Velocity => z[(row, m + r)] += l * ph,
                        Quantity::Acceleration => {
                            z[(row, r)] -= l * ph * w * w;
                            z[(row, m + r)] -= l * ph * 2.0 * zt * w;
                            for a in 0..na {
                                add_u(&mut z, row, held, a, l * ph * p.phi_a[r * na + a]);
                            }
                        }
                    }
                }
            }
        }
        // Shift register: u_(k-1) <- u_k = -K x, u_(k-j-1) <- u_(k-j).
        for a in 0..na {
            add_u(&mut z, slot(1) + a, 0, a, 1.0);
            for j in 1..=d {
                z[(slot(j + 1) + a, slot(j) + a)] = 1.0;
            }
        }
        z
    }

    /// Spectral radius of the loop on `p` with delay `delay_s` (s).
    pub fn spectral_radius(&self, p: &PlantParameters, delay_s: f64) -> Result<f64, RobustError> {
        let z = self.loop_matrix(p, delay_s);
        let e = eigenvalues(z.as_ref()).ok_or(RobustError::NoConvergence("sampled-loop eigenvalue"))?;
        Ok(e.iter().map(|x| x.norm()).fold(0.0, f64::max))
    }

    /// The uniform frequency-shift margin of the undelayed sampled loop on
    /// `p`: the largest scaling of every natural frequency below 1 and the
    /// smallest above 1 with spectral radius >= 1, searched in `range`
    /// (0 < low < 1 < high) on log steps of 2e-3 and bisected to 1e-12
    /// relative (a window narrower than a step can be missed).
    pub fn shift_margin(&self, p: &PlantParameters, range: (f64, f64)) -> Result<ShiftMargin, RobustError> {
        let mut q = p.clone();
        let mut unstable = |scale: f64| -> Result<bool, RobustError> {
            for (w, &w0) in q.omega.iter_mut().zip(&p.omega) {
                *w = w0 * scale;
            }
            Ok(self.spectral_radius(&q, 0.0)? >= 1.0)
        };
        let mut side = |end: f64| -> Result<Option<f64>, RobustError> {
            let n = (end.ln().abs() / 2e-3).ceil().max(1.0) as usize;
            let mut inside = 1.0;
            for i in 1..=n {
                let s = (end.ln() * i as f64 / n as f64).exp();
                if unstable(s)? {
                    return bisect(&mut unstable, inside, s).map(Some);
                }
                inside = s;
            }
            Ok(None)
        };
        Ok(ShiftMargin {
            low: side(range.0)?,
            high: side(range.1)?,
        })
    }

    /// The smallest actuator delay (s) that destabilises the loop on `p`,
    /// searched up to `max_delay_s` on a grid of Ts / 2 and bisected to
    /// 1e-12 relative; `Some(0)` when the undelayed loop is unstable, `None`
    /// when no delay up to `max_delay_s` destabilises it (an instability
    /// window narrower than Ts / 2 can be missed).
    pub fn delay_margin(&self, p: &PlantParameters, max_delay_s: f64) -> Result<Option<f64>, RobustError> {
        let mut unstable = |t: f64| self.spectral_radius(p, t).map(|r| r >= 1.0);
        if unstable(0.0)? {
            return Ok(Some(0.0));
        }
        let h = self.ts / 2.0;
        let n = (max_delay_s / h).ceil().min(1e6) as usize;
        let mut lo = 0.0;
        for i in 1..=n {
            let t = (i as f64 * h).min(max_delay_s);
            if unstable(t)? {
                return bisect(&mut unstable, lo, t).map(Some);
            }
            lo = t;
        }
        Ok(None)
    }
}

/// The boundary between `stable` (not `unstable`) and `unstable`, bisected
/// to 1e-12 relative; returns the unstable end.
fn bisect(
    unstable: &mut impl FnMut(f64) -> Result<bool, RobustError>,
    mut stable: f64,
    mut unstable_at: f64,
) -> Result<f64, RobustError> {
    while (stable - unstable_at).abs() > 1e-12 * stable.abs().max(unstable_at.abs()) {
        let mid = 0.5 * (stable + unstable_at);
        if unstable(mid)? {
            unstable_at = mid;
        } else {
            stable = mid;
        }
    }
    Ok(unstable_at)
}
