//! CARE benchmark systems shared by `benches/riccati.rs` and
//! `examples/care_loop.rs` (the same definitions as `benches/scipy_care.py`).

use faer::Mat;

/// Modal system with `n / 2` modes, `w_r = r^2`, `zeta_r` in [0.001, 0.05],
/// three actuators (same definition as `benches/scipy_care.py`).
pub fn modal_system(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let modes = n / 2;
    let xs = [0.13, 0.37, 0.71];
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, 3);
    let mut q = Mat::<f64>::zeros(n, n);
    for r in 0..modes {
        let w = ((r + 1) * (r + 1)) as f64;
        let zeta = 0.001 + 0.049 * ((r * 7) % 10) as f64 / 9.0;
        a[(r, modes + r)] = 1.0;
        a[(modes + r, r)] = -w * w;
        a[(modes + r, modes + r)] = -2.0 * zeta * w;
        q[(r, r)] = w * w;
        q[(modes + r, modes + r)] = 1.0;
        for (j, x) in xs.iter().enumerate() {
            b[(modes + r, j)] = ((r + 1) as f64 * std::f64::consts::PI * x).sin();
        }
    }
    let r = Mat::from_fn(3, 3, |i, j| if i == j { 0.1 } else { 0.0 });
    (a, b, q, r)
}

/// Random system: `A = M / sqrt(n) - 1.5 I` with `M` from the shared LCG
/// ([`crate::rng::Lcg`], seed 12345) in [-1, 1), `B` n x 3 from the same
/// stream, `Q = I`, `R = I` (same generator as `benches/scipy_care.py`).
pub fn random_system(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut rng = crate::rng::Lcg(12345);
    let mut next = move || rng.symmetric();
    let sc = 1.0 / (n as f64).sqrt();
    let a = Mat::from_fn(n, n, |i, j| next() * sc - if i == j { 1.5 } else { 0.0 });
    let b = Mat::from_fn(n, 3, |_, _| next());
    (a, b, Mat::identity(n, n), Mat::identity(3, 3))
}
