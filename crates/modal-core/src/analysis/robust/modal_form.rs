//! The observer controller in its modal form, K_c(s) = sum_k c_k b_k^T / (s - mu_k),
//! and the two kinds of feedback the root tracker and the closed-loop entries evaluate.

use faer::{c64, Mat};

/// 1 / z with one division (num-complex's `inv` takes two).
#[inline(always)]
pub(crate) fn inv(z: c64) -> c64 {
    let d = (z.re * z.re + z.im * z.im).recip();
    c64::new(z.re * d, -z.im * d)
}

/// Largest numbers of actuators and sensors the fast path handles (stack
/// arrays).
pub(crate) const NA_MAX: usize = 8;
pub(crate) const NS_MAX: usize = 16;
/// Largest eigenvector condition number of the controller for its modal form.
const MAX_CONDITION: f64 = 1e8;

/// The controller in its modal form: K_c(s) = sum_k c_k b_k^T / (s - mu_k).
#[derive(Clone, Debug)]
pub(crate) struct ModalController {
    /// Eigenvalues mu_k (n_k).
    pub mu: Vec<c64>,
    /// (n_k, na, ns) the residues c_k b_k^T, row-major per pole.
    residues: Vec<c64>,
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
        let mut residues = vec![c64::new(0.0, 0.0); n * na * ns];
        for k in 0..n {
            for i in 0..na {
                for j in 0..ns {
                    residues[(k * na + i) * ns + j] = cv[i * n + k] * wb[k * ns + j];
                }
            }
        }
        Some(Self { mu, residues })
    }

    /// (na, ns) K_c(s) and its derivative, row-major, into `kc`, `dkc`;
    /// returns sum_k 1 / (s - mu_k) (the controller's share of chi'/chi).
    pub fn eval(&self, s: c64, na: usize, ns: usize, kc: &mut [c64], dkc: &mut [c64]) -> c64 {
        let len = na * ns;
        let (kc, dkc) = (&mut kc[..len], &mut dkc[..len]);
        kc.fill(c64::new(0.0, 0.0));
        dkc.fill(c64::new(0.0, 0.0));
        let mut total = c64::new(0.0, 0.0);
        for (&mu, res) in self.mu.iter().zip(self.residues.chunks_exact(len)) {
            let r = inv(s - mu);
            let r2 = -(r * r);
            total += r;
            for ((k, d), &x) in kc.iter_mut().zip(dkc.iter_mut()).zip(res) {
                *k += r * x;
                *d += r2 * x;
            }
        }
        total
    }
}

/// What the characteristic function needs of the controller.
pub(crate) enum Feedback<'a> {
    /// Observer controller in modal form.
    Modal(&'a ModalController),
    /// u = -K x_O on the structure's modes at `pos` (K: na x 2 m_o).
    State { k: &'a Mat<f64>, pos: &'a [usize] },
}
