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
use crate::plant::Quantity;
use faer::{c64, Mat};

/// Largest numbers of actuators and sensors the fast path handles (stack
/// arrays).
const NA_MAX: usize = 8;
const NS_MAX: usize = 16;
/// Iterations before the fast path gives up.
const MAX_ITER: usize = 30;
/// Largest eigenvector condition number of the controller for its modal form.
const MAX_CONDITION: f64 = 1e8;

/// The controller in its modal form: K_c(s) = sum_k c_k b_k^T / (s - mu_k).
#[derive(Clone, Debug)]
pub(crate) struct ModalController {
    /// Eigenvalues mu_k (n_k).
    pub mu: Vec<c64>,
    /// (na, n_k) C_k V, row-major.
    pub c: Vec<c64>,
    /// (n_k, ns) V^-1 B_k, row-major.
    pub b: Vec<c64>,
}

impl ModalController {
    /// The modal form of (A, B, C) (na outputs, ns inputs), or `None` when
    /// the eigendecomposition fails or is too ill-conditioned to trust.
    pub fn new(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) -> Option<Self> {
        use faer::linalg::solvers::DenseSolveCore;
        let n = a.nrows();
        let (na, ns) = (c.nrows(), b.ncols());
        let evd = a.eigen().ok()?;
        let mu: Vec<c64> = (0..n).map(|k| evd.S()[k]).collect();
        let v = evd.U();
        let w = v.partial_piv_lu().inverse();
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let vk: f64 = (0..n).map(|l| v[(l, k)].norm_sqr()).sum::<f64>().sqrt();
            let wk: f64 = (0..n).map(|l| w[(k, l)].norm_sqr()).sum::<f64>().sqrt();
            worst = worst.max(vk * wk);
        }
        if !(worst.is_finite() && worst <= MAX_CONDITION) {
            return None;
        }
        let mut cv = vec![c64::new(0.0, 0.0); na * n];
        for i in 0..na {
            for k in 0..n {
                cv[i * n + k] = (0..n).map(|l| v[(l, k)] * c[(i, l)]).sum();
            }
        }
        let mut wb = vec![c64::new(0.0, 0.0); n * ns];
        for k in 0..n {
            for j in 0..ns {
                wb[k * ns + j] = (0..n).map(|l| w[(k, l)] * b[(l, j)]).sum();
            }
        }
        Some(Self { mu, c: cv, b: wb })
    }

    /// (na, ns) K_c(s) and its derivative, row-major, into `kc`, `dkc`.
    pub fn eval(&self, s: c64, na: usize, ns: usize, kc: &mut [c64], dkc: &mut [c64]) {
        let nk = self.mu.len();
        kc[..na * ns].fill(c64::new(0.0, 0.0));
        dkc[..na * ns].fill(c64::new(0.0, 0.0));
        for k in 0..nk {
            let r = (s - self.mu[k]).inv();
            let r2 = -r * r;
            for i in 0..na {
                let ci = self.c[i * nk + k];
                let (cr, cr2) = (ci * r, ci * r2);
                for j in 0..ns {
                    let bj = self.b[k * ns + j];
                    kc[i * ns + j] += cr * bj;
                    dkc[i * ns + j] += cr2 * bj;
                }
            }
        }
    }
}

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

/// What the characteristic function needs of the controller.
pub(crate) enum Feedback<'a> {
    /// Observer controller in modal form.
    Modal(&'a ModalController),
    /// u = -K x_O on the structure's modes at `pos` (K: na x 2 m_o).
    State { k: &'a Mat<f64>, pos: &'a [usize] },
}

/// Scratch of [`log_derivative`]: K_c, K_c' (na x ns), G, G' (ns x na).
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    kc: Vec<c64>,
    dkc: Vec<c64>,
    g: Vec<c64>,
    dg: Vec<c64>,
}

/// chi'/chi at s for the structure `p` (module docs).
pub(crate) fn log_derivative(p: &PlantParameters, fb: &Feedback<'_>, s: c64, sc: &mut Scratch) -> c64 {
    let m = p.n_modes();
    let (na, ns) = (p.na, p.ns);
    let zero = c64::new(0.0, 0.0);
    let one = c64::new(1.0, 0.0);
    let mut total = zero;
    // L and L' (na x na).
    let mut l = [zero; NA_MAX * NA_MAX];
    let mut dl = [zero; NA_MAX * NA_MAX];
    let (l, dl) = (&mut l[..na * na], &mut dl[..na * na]);
    match fb {
        Feedback::Modal(mc) => {
            for &mu in &mc.mu {
                total += (s - mu).inv();
            }
            // K_c, K_c' (na x ns) and G, G' (ns x na).
            for v in [&mut sc.kc, &mut sc.dkc, &mut sc.g, &mut sc.dg] {
                v.clear();
                v.resize(na * ns, zero);
            }
            let Scratch { kc, dkc, g, dg } = sc;
            mc.eval(s, na, ns, kc, dkc);
            for r in 0..m {
                let (w, z) = (p.omega[r], p.zeta[r]);
                let q = s * s + s * (2.0 * z * w) + w * w;
                let dq = s * 2.0 + 2.0 * z * w;
                let iq = q.inv();
                total += dq * iq;
                for i in 0..ns {
                    let (sp, dsp) = match p.quantities[i] {
                        Quantity::Displacement => (one, zero),
                        Quantity::Velocity => (s, one),
                        Quantity::Acceleration => (s * s, s * 2.0),
                    };
                    let f = sp * iq;
                    let df = (dsp - sp * dq * iq) * iq;
                    let ph = p.phi_s[i * m + r];
                    for j in 0..na {
                        let a = ph * p.phi_a[r * na + j];
                        g[i * na + j] += f * a;
                        dg[i * na + j] += df * a;
                    }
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
                total += (s * 2.0 + 2.0 * z * w) * q.inv();
            }
            for (qi, &r) in pos.iter().enumerate() {
                let (w, z) = (p.omega[r], p.zeta[r]);
                let q = s * s + s * (2.0 * z * w) + w * w;
                let dq = s * 2.0 + 2.0 * z * w;
                let iq = q.inv();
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
    // tr((I - L)^-1 L'): solve (I - L) X = L' by Gaussian elimination with
    // partial pivoting on the stack.
    let mut a = [zero; NA_MAX * NA_MAX];
    let a = &mut a[..na * na];
    for i in 0..na {
        for j in 0..na {
            a[i * na + j] = if i == j { one - l[i * na + j] } else { -l[i * na + j] };
        }
    }
    let x = dl;
    for col in 0..na {
        let piv = (col..na)
            .max_by(|&u, &v| a[u * na + col].norm().total_cmp(&a[v * na + col].norm()))
            .unwrap_or(col);
        if piv != col {
            for j in 0..na {
                a.swap(col * na + j, piv * na + j);
                x.swap(col * na + j, piv * na + j);
            }
        }
        let d = a[col * na + col].inv();
        for row in col + 1..na {
            let f = a[row * na + col] * d;
            if f == zero {
                continue;
            }
            for j in col..na {
                let t = a[col * na + j];
                a[row * na + j] -= f * t;
            }
            for j in 0..na {
                let t = x[col * na + j];
                x[row * na + j] -= f * t;
            }
        }
    }
    for col in (0..na).rev() {
        let d = a[col * na + col].inv();
        for j in 0..na {
            let mut v = x[col * na + j];
            for k in col + 1..na {
                v -= a[col * na + k] * x[k * na + j];
            }
            x[col * na + j] = v * d;
        }
    }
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
    iterate(p, fb, start, trace, w)
}

fn iterate(p: &PlantParameters, fb: &Feedback<'_>, start: &NominalRoots, trace: f64, w: &mut RootWork) -> Option<f64> {
    w.upper.clear();
    w.upper.extend_from_slice(&start.upper);
    for (z, f) in w.upper.iter_mut().zip(&start.follow) {
        if let Some(r) = *f {
            let (wn, zn) = (nominal_pole(start, r), p.omega[r]);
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
    const TOL: f64 = 1e-12;
    for _ in 0..MAX_ITER {
        let mut all = true;
        for k in 0..nu {
            if w.done_upper[k] {
                continue;
            }
            let s = w.upper[k];
            let d = log_derivative(p, fb, s, &mut w.scratch);
            let newton = d.inv();
            let step = {
                // Repulsion by every other root: its own conjugate, the
                // other pairs and the real roots.
                let mut rep = (s - s.conj()).inv();
                for (j, &t) in w.upper.iter().enumerate() {
                    if j != k {
                        rep += (s - t).inv() + (s - t.conj()).inv();
                    }
                }
                for &x in &w.real {
                    rep += (s - c64::new(x, 0.0)).inv();
                }
                newton / (c64::new(1.0, 0.0) - newton * rep)
            };
            let next = s - step;
            if !(next.re.is_finite() && next.im.is_finite()) || next.im <= 1e-9 * next.norm() {
                return None;
            }
            w.upper[k] = next;
            if step.norm() <= TOL * next.norm() {
                w.done_upper[k] = true;
            } else {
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
                    rep += ((s - t).inv() + (s - t.conj()).inv()).re;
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
            if step.abs() <= TOL * next.abs().max(f64::MIN_POSITIVE) {
                w.done_real[k] = true;
            } else {
                all = false;
            }
        }
        if all {
            return certify(w, trace);
        }
    }
    None
}

fn nominal_pole(start: &NominalRoots, r: usize) -> c64 {
    start.poles[r]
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
            if (a - b).norm() <= sep * a.norm().max(b.norm()) {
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
