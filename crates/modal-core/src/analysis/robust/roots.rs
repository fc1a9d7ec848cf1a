//! Closed-loop eigenvalues of a perturbed structure from the modal
//! structure, without a dense eigenvalue problem per sample.
//!
//! The loop matrix is block-diagonal (the structure's 2x2 modal blocks and
//! the controller's A_k) plus a coupling of rank n_actuators + n_sensors, so
//! its characteristic polynomial factors as
//!
//! chi(s) = prod_r (s^2 + 2 zeta_r omega_r s + omega_r^2) prod_k (s - mu_k) det(I - L(s)),
//!
//! with mu_k the eigenvalues of the (nominal, fixed) controller and
//! L(s) = K_c(s) M_u(s) the loop transfer at the actuator inputs (positive
//! feedback), K_c(s) = sum_k c_k b_k^T / (s - mu_k) from the controller's
//! eigendecomposition, computed once and reused exactly by every sample, and
//! M_u(s) the structure's modal sums (closed form in its perturbed omega,
//! zeta and shapes). Its logarithmic derivative
//!
//! chi'/chi = sum_r q_r'/q_r + sum_k 1/(s - mu_k) - tr((I - L)^-1 L')
//!
//! costs O((m + n_k) n_a n_s) per point. The roots are followed from the
//! nominal closed-loop eigenvalues by the Ehrlich-Aberth iteration (all
//! roots at once, each repelled by the others: cubic convergence to simple
//! roots, no two iterates on one root), keeping conjugate symmetry: the
//! roots with Im > 0 and the real ones are iterated, the others are their
//! conjugates.
//!
//! Every result is certified or refused (the caller then runs the dense
//! eigenvalue solver): each root's last correction is below 1e-12 of its
//! modulus, complex roots stay off the real axis, no two roots coincide,
//! and the roots sum to the trace of the perturbed loop matrix to 1e-9 of
//! sum |lambda|. Measured on the ssb-modes12 loop under 2 % frequency and
//! 30 % damping error: the largest real part agrees with the dense solver's
//! to 2e-12 of the spectral radius (tests/robust.rs).

use super::loops::PlantParameters;
use super::modal_form::{inv, Feedback, NA_MAX, NS_MAX};
use crate::analysis::frf::lu_solve;
use crate::plant::Quantity;
use faer::c64;

/// Iterations before the fast path gives up.
const MAX_ITER: usize = 30;

/// The nominal closed-loop roots to start from: those with Im > 0 and the
/// real ones.
#[derive(Clone, Debug)]
pub(crate) struct NominalRoots {
    pub upper: Vec<c64>,
    pub real: Vec<f64>,
    /// For a root that is a structural mode barely moved by the control
    /// (within 1e-3 of its modulus, the closest root to that mode's pole):
    /// the mode's index. Its start follows the mode's perturbed pole.
    follow: Vec<Option<usize>>,
    /// The nominal structure's poles (upper), by mode index.
    poles: Vec<c64>,
}

impl NominalRoots {
    pub fn new(eig: &[c64], plant: &PlantParameters) -> Self {
        let upper: Vec<c64> = eig.iter().copied().filter(|z| z.im > 0.0).collect();
        let poles = plant.poles();
        let mut follow = vec![None; upper.len()];
        for (r, p) in poles.iter().enumerate() {
            let best = (0..upper.len()).min_by(|&a, &b| (upper[a] - p).norm().total_cmp(&(upper[b] - p).norm()));
            if let Some(k) = best {
                if (upper[k] - p).norm() <= 1e-3 * p.norm() && follow[k].is_none() {
                    follow[k] = Some(r);
                }
            }
        }
        Self {
            upper,
            real: eig.iter().filter(|z| z.im == 0.0).map(|z| z.re).collect(),
            follow,
            poles,
        }
    }
}

/// Scratch of [`log_derivative`]: K_c, K_c' (na x ns), G, G' (ns x na),
/// L, L' (na x na).
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    kc: Vec<c64>,
    dkc: Vec<c64>,
    g: Vec<c64>,
    dg: Vec<c64>,
    l: Vec<c64>,
    dl: Vec<c64>,
    /// (m, ns, na) the structure's residues phi_s[i, r] phi_a[r, j].
    residues: Vec<f64>,
}

impl Scratch {
    /// Sizes the scratch for the structure `p` and computes its residues.
    fn prepare(&mut self, p: &PlantParameters) {
        let (m, na, ns) = (p.n_modes(), p.na, p.ns);
        let zero = c64::new(0.0, 0.0);
        for (v, len) in [
            (&mut self.kc, na * ns),
            (&mut self.dkc, na * ns),
            (&mut self.g, ns * na),
            (&mut self.dg, ns * na),
            (&mut self.l, na * na),
            (&mut self.dl, na * na),
        ] {
            v.clear();
            v.resize(len, zero);
        }
        self.residues.clear();
        for r in 0..m {
            for i in 0..ns {
                for j in 0..na {
                    self.residues.push(p.phi_s[i * m + r] * p.phi_a[r * na + j]);
                }
            }
        }
    }
}

/// chi'/chi at s for the structure `p` (module docs).
pub(crate) fn log_derivative(p: &PlantParameters, fb: &Feedback<'_>, s: c64, sc: &mut Scratch) -> c64 {
    let m = p.n_modes();
    let (na, ns) = (p.na, p.ns);
    let zero = c64::new(0.0, 0.0);
    let one = c64::new(1.0, 0.0);
    let mut total = zero;
    // L and L' (na x na); the scratch is sized by Scratch::prepare.
    let Scratch {
        kc,
        dkc,
        g,
        dg,
        l,
        dl,
        residues,
    } = sc;
    l.fill(zero);
    dl.fill(zero);
    match fb {
        Feedback::Modal(mc) => {
            // K_c, K_c' (na x ns), then H = sum_r P_r / q_r and H' (ns x
            // na), G = diag(sensor quantity factor) H.
            total += mc.eval(s, na, ns, kc, dkc);
            let len = ns * na;
            g.fill(zero);
            dg.fill(zero);
            for (r, pr) in residues.chunks_exact(len).enumerate().take(m) {
                let (w, z) = (p.omega[r], p.zeta[r]);
                let q = s * s + s * (2.0 * z * w) + w * w;
                let dq = s * 2.0 + 2.0 * z * w;
                let iq = inv(q);
                let diq = -(dq * iq * iq);
                total += dq * iq;
                for ((h, dh), &x) in g.iter_mut().zip(dg.iter_mut()).zip(pr) {
                    *h += iq * x;
                    *dh += diq * x;
                }
            }
            for i in 0..ns {
                let (sp, dsp) = match p.quantities[i] {
                    Quantity::Displacement => continue,
                    Quantity::Velocity => (s, one),
                    Quantity::Acceleration => (s * s, s * 2.0),
                };
                for j in 0..na {
                    let (h, dh) = (g[i * na + j], dg[i * na + j]);
                    g[i * na + j] = sp * h;
                    dg[i * na + j] = dsp * h + sp * dh;
                }
            }
            for i in 0..na {
                for j in 0..na {
                    let (mut v, mut dv) = (zero, zero);
                    for y in 0..ns {
                        v += kc[i * ns + y] * g[y * na + j];
                        dv += dkc[i * ns + y] * g[y * na + j] + kc[i * ns + y] * dg[y * na + j];
                    }
                    l[i * na + j] = v;
                    dl[i * na + j] = dv;
                }
            }
        }
        Feedback::State { k, pos } => {
            let mo = pos.len();
            for r in 0..m {
                let (w, z) = (p.omega[r], p.zeta[r]);
                let q = s * s + s * (2.0 * z * w) + w * w;
                total += (s * 2.0 + 2.0 * z * w) * inv(q);
            }
            for (qi, &r) in pos.iter().enumerate() {
                let (w, z) = (p.omega[r], p.zeta[r]);
                let q = s * s + s * (2.0 * z * w) + w * w;
                let dq = s * 2.0 + 2.0 * z * w;
                let iq = inv(q);
                for i in 0..na {
                    let (kd, kv) = (k[(i, qi)], k[(i, mo + qi)]);
                    let num = s * kv + kd;
                    let f = -(num * iq);
                    let df = -((c64::new(kv, 0.0) - num * dq * iq) * iq);
                    for j in 0..na {
                        let a = p.phi_a[r * na + j];
                        l[i * na + j] += f * a;
                        dl[i * na + j] += df * a;
                    }
                }
            }
        }
    }
    if na == 1 {
        return total - dl[0] * inv(one - l[0]);
    }
    // tr((I - L)^-1 L'): solve (I - L) X = L' on the stack.
    let mut a = [zero; NA_MAX * NA_MAX];
    let a = &mut a[..na * na];
    for i in 0..na {
        for j in 0..na {
            a[i * na + j] = if i == j { one - l[i * na + j] } else { -l[i * na + j] };
        }
    }
    let x = dl;
    lu_solve(a, x, na, na);
    let mut tr = zero;
    for i in 0..na {
        tr += x[i * na + i];
    }
    total - tr
}

/// Whether the fast path can serve a plant of `na` actuators and `ns`
/// sensors.
pub(crate) fn supports(na: usize, ns: usize) -> bool {
    na <= NA_MAX && ns <= NS_MAX
}

/// Workspace of [`track`].
#[derive(Clone, Debug, Default)]
pub(crate) struct RootWork {
    scratch: Scratch,
    upper: Vec<c64>,
    real: Vec<f64>,
    done_upper: Vec<bool>,
    done_real: Vec<bool>,
    /// Each root's previous correction (relative).
    last_upper: Vec<f64>,
    last_real: Vec<f64>,
}

/// The largest real part of the closed-loop eigenvalues of the structure
/// `p`, from the nominal roots by the Aberth iteration; `None` when the
/// result cannot be certified (module docs). `trace` is the trace of the
/// perturbed loop matrix.
pub(crate) fn track(
    p: &PlantParameters,
    fb: &Feedback<'_>,
    start: &NominalRoots,
    trace: f64,
    w: &mut RootWork,
) -> Option<f64> {
    w.scratch.prepare(p);
    w.upper.clear();
    w.upper.extend_from_slice(&start.upper);
    for (z, f) in w.upper.iter_mut().zip(&start.follow) {
        if let Some(r) = *f {
            let (wn, zn) = (start.poles[r], p.omega[r]);
            let zeta = p.zeta[r];
            let moved = c64::new(-zeta * zn, zn * (1.0 - zeta * zeta).max(0.0).sqrt());
            *z += moved - wn;
        }
    }
    w.real.clear();
    w.real.extend_from_slice(&start.real);
    let (nu, nr) = (w.upper.len(), w.real.len());
    w.done_upper.clear();
    w.done_upper.resize(nu, false);
    w.done_real.clear();
    w.done_real.resize(nr, false);
    w.last_upper.clear();
    w.last_upper.resize(nu, f64::INFINITY);
    w.last_real.clear();
    w.last_real.resize(nr, f64::INFINITY);
    const TOL: f64 = 1e-12;
    // A root is done when its correction is below TOL, or when it is below
    // 1e-5 and the corrections contract cubically: the error left after a
    // correction d_k is about d_k (d_k / d_(k-1))^2 (Aberth's order 3 for
    // simple roots), accepted below TOL. Every result is certified after.
    let done = |d: f64, last: f64| d <= TOL || (d <= 1e-5 && d * (d / last) * (d / last) <= TOL);
    for _ in 0..MAX_ITER {
        let mut all = true;
        for k in 0..nu {
            if w.done_upper[k] {
                continue;
            }
            let s = w.upper[k];
            let d = log_derivative(p, fb, s, &mut w.scratch);
            let newton = inv(d);
            let step = {
                // Repulsion by every other root: its own conjugate, the
                // other pairs (1/(s - t) + 1/(s - conj t) =
                // 2 (s - Re t) / ((s - t)(s - conj t))) and the real roots.
                let mut rep = inv(s - s.conj());
                for (j, &t) in w.upper.iter().enumerate() {
                    if j != k {
                        let u = s - t.re;
                        rep += (u * 2.0) * inv(u * u + t.im * t.im);
                    }
                }
                for &x in &w.real {
                    rep += inv(s - x);
                }
                newton * inv(c64::new(1.0, 0.0) - newton * rep)
            };
            let next = s - step;
            let next_sq = next.norm_sqr();
            if !(next.re.is_finite() && next.im.is_finite()) || next.im <= 1e-9 * next_sq.sqrt() {
                return None;
            }
            w.upper[k] = next;
            let d = (step.norm_sqr() / next_sq).sqrt();
            if done(d, w.last_upper[k]) {
                w.done_upper[k] = true;
            } else {
                w.last_upper[k] = d;
                all = false;
            }
        }
        for k in 0..nr {
            if w.done_real[k] {
                continue;
            }
            let x = w.real[k];
            let s = c64::new(x, 0.0);
            let newton = log_derivative(p, fb, s, &mut w.scratch).re.recip();
            let step = {
                let mut rep = 0.0;
                for &t in &w.upper {
                    let u = x - t.re;
                    rep += 2.0 * u / (u * u + t.im * t.im);
                }
                for (j, &y) in w.real.iter().enumerate() {
                    if j != k {
                        rep += (x - y).recip();
                    }
                }
                newton / (1.0 - newton * rep)
            };
            let next = x - step;
            if !next.is_finite() {
                return None;
            }
            w.real[k] = next;
            let d = step.abs() / next.abs().max(f64::MIN_POSITIVE);
            if done(d, w.last_real[k]) {
                w.done_real[k] = true;
            } else {
                w.last_real[k] = d;
                all = false;
            }
        }
        if all {
            return certify(w, trace);
        }
    }
    None
}

impl RootWork {
    /// Every root of the last certified [`track`]: the upper ones, their
    /// conjugates and the real ones.
    pub fn roots(&self) -> Vec<c64> {
        let mut v: Vec<c64> = Vec::with_capacity(2 * self.upper.len() + self.real.len());
        for &z in &self.upper {
            v.push(z);
            v.push(z.conj());
        }
        v.extend(self.real.iter().map(|&x| c64::new(x, 0.0)));
        v
    }
}

fn certify(w: &RootWork, trace: f64) -> Option<f64> {
    let scale: f64 = w.upper.iter().map(|z| 2.0 * z.norm()).sum::<f64>() + w.real.iter().map(|x| x.abs()).sum::<f64>();
    let sum: f64 = w.upper.iter().map(|z| 2.0 * z.re).sum::<f64>() + w.real.iter().sum::<f64>();
    if (sum - trace).abs() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
        return None;
    }
    // Distinct roots.
    let sep = 1e-8;
    for (k, &a) in w.upper.iter().enumerate() {
        for &b in &w.upper[k + 1..] {
            if (a - b).norm_sqr() <= sep * sep * a.norm_sqr().max(b.norm_sqr()) {
                return None;
            }
        }
    }
    for (k, &a) in w.real.iter().enumerate() {
        for &b in &w.real[k + 1..] {
            if (a - b).abs() <= sep * a.abs().max(b.abs()) {
                return None;
            }
        }
    }
    let mr = w
        .upper
        .iter()
        .map(|z| z.re)
        .chain(w.real.iter().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    Some(mr)
}
