//! Generalized real Schur (QZ) decomposition of a matrix pair and the real
//! Schur decomposition of a single matrix.
//!
//! faer 0.24 exports the Hessenberg-triangular reduction
//! (`faer::linalg::gevd::gen_hessenberg::generalized_hessenberg`) and the
//! real QZ iteration (`faer::linalg::gevd::qz_real::hessenberg_to_qz`) but
//! no real Schur form; this module wraps both and derives the real Schur
//! form of `A` from the QZ form of `(A, I)`.

use super::{check_matrix, is_finite, LinalgError};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::ComputeEigenvectors;
use faer::linalg::gevd::{gen_hessenberg, qz_real, GeneralizedSchurParams};
use faer::{auto, Mat, MatRef, Par};

/// Generalized real Schur form `A = Q S Z^T`, `B = Q T Z^T` of an `n x n`
/// pair: `S` upper quasi-triangular (1x1 and 2x2 diagonal blocks), `T`
/// upper triangular, `Q` and `Z` orthogonal. All four are `n x n`.
#[derive(Clone, Debug)]
pub(crate) struct GeneralizedSchur {
    /// Upper quasi-triangular factor `S`.
    pub s: Mat<f64>,
    /// Upper triangular factor `T`.
    pub t: Mat<f64>,
    /// Left orthogonal factor `Q`.
    pub q: Mat<f64>,
    /// Right orthogonal factor `Z`.
    pub z: Mat<f64>,
}

/// Real Schur form `A = U T U^T` of an `n x n` matrix: `U` orthogonal, `T`
/// upper quasi-triangular with 2x2 blocks for complex conjugate pairs.
#[derive(Clone, Debug)]
pub(crate) struct RealSchur {
    /// Orthogonal factor `U` (`n x n`).
    pub u: Mat<f64>,
    /// Quasi-triangular factor `T` (`n x n`).
    pub t: Mat<f64>,
}

/// A generalized eigenvalue `lambda = (re + i im) / beta`. For 2x2 blocks
/// (complex pairs) `beta = 1`; an infinite eigenvalue has `beta = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct GenEig {
    /// Real part of the numerator.
    pub re: f64,
    /// Imaginary part of the numerator.
    pub im: f64,
    /// Denominator (non-negative).
    pub beta: f64,
}

impl GenEig {
    /// The finite eigenvalue `(re, im)`, or `None` if `beta == 0`.
    pub(crate) fn finite(&self) -> Option<(f64, f64)> {
        if self.beta == 0.0 {
            None
        } else {
            Some((self.re / self.beta, self.im / self.beta))
        }
    }
}

/// Computes the generalized real Schur form of the `n x n` pair `(a, b)`.
///
/// Uses faer's unblocked double-shift QZ: in faer 0.24 the blocked variant
/// (multishift sweeps with aggressive early deflation, used from `n = 75`
/// by default) is erratic on Hamiltonian-like pencils (12 s instead of
/// 0.06 s for a 100 x 100 pair on the benchmark machine) and underflows an
/// index (panics) on pencils with many multiple eigenvalues such as the
/// circulant CAREX 3.2 Hamiltonian.
///
/// # Errors
/// [`LinalgError::Argument`] for bad input (shape, non-finite) and
/// [`LinalgError::NoConvergence`] if the QZ iteration fails.
pub(crate) fn qz(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<GeneralizedSchur, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "a", n, n)?;
    check_matrix(b, "b", n, n)?;
    // Make B upper triangular: B = Q0 R, A <- Q0^T A.
    let qr = b.qr();
    let q0 = qr.compute_Q();
    let mut t = Mat::<f64>::from_fn(n, n, |i, j| if i <= j { qr.R()[(i, j)] } else { 0.0 });
    let mut s = q0.transpose() * a;
    let mut q = q0;
    let mut z = Mat::<f64>::identity(n, n);
    let mut alphar = faer::Col::<f64>::zeros(n);
    let mut alphai = faer::Col::<f64>::zeros(n);
    let mut beta = faer::Col::<f64>::zeros(n);
    let mut params: GeneralizedSchurParams = auto!(f64);
    params.blocking_threshold = usize::MAX;
    let req = StackReq::any_of(&[
        gen_hessenberg::generalized_hessenberg_scratch::<f64>(n, auto!(f64)),
        qz_real::hessenberg_to_qz_scratch::<f64>(n, Par::Seq, params),
    ]);
    let mut mem = MemBuffer::new(req);
    let stack = MemStack::new(&mut mem);
    gen_hessenberg::generalized_hessenberg(
        s.as_mut(),
        t.as_mut(),
        Some(q.as_mut()),
        Some(z.as_mut()),
        Par::Seq,
        stack,
        auto!(f64),
    );
    qz_real::hessenberg_to_qz(
        s.as_mut(),
        t.as_mut(),
        Some(q.as_mut()),
        Some(z.as_mut()),
        alphar.as_mut(),
        alphai.as_mut(),
        beta.as_mut(),
        ComputeEigenvectors::Yes,
        Par::Seq,
        params,
        stack,
    );
    if !is_finite(s.as_ref()) || !is_finite(t.as_ref()) || !is_finite(q.as_ref()) || !is_finite(z.as_ref()) {
        return Err(LinalgError::NoConvergence);
    }
    // Clean the structure: exact zeros below the quasi-diagonal of S and
    // below the diagonal of T.
    for j in 0..n {
        for i in j + 1..n {
            t[(i, j)] = 0.0;
            if i > j + 1 {
                s[(i, j)] = 0.0;
            }
        }
    }
    let snorm = s.norm_l2();
    for k in 0..n.saturating_sub(1) {
        if s[(k + 1, k)].abs() <= f64::EPSILON * snorm {
            s[(k + 1, k)] = 0.0;
        }
    }
    // Two consecutive non-zero subdiagonals mean the iteration stalled.
    for k in 0..n.saturating_sub(2) {
        if s[(k + 1, k)] != 0.0 && s[(k + 2, k + 1)] != 0.0 {
            return Err(LinalgError::NoConvergence);
        }
    }
    Ok(GeneralizedSchur { s, t, q, z })
}

/// Computes the real Schur form `A = U T U^T` of the `n x n` matrix `a`
/// ([`super::schur::schur_in_place`]: Hessenberg reduction and Francis
/// double-shift QR; 2x2 blocks in standard form).
///
/// # Errors
/// [`LinalgError::Argument`] for bad input (shape, non-finite) and
/// [`LinalgError::NoConvergence`] if the QR iteration fails.
pub(crate) fn real_schur(a: MatRef<'_, f64>) -> Result<RealSchur, LinalgError> {
    let n = a.nrows();
    check_matrix(a, "a", n, n)?;
    let mut t = a.to_owned();
    let mut u = Mat::<f64>::identity(n, n);
    super::schur::schur_in_place(t.as_mut(), u.as_mut())?;
    Ok(RealSchur { u, t })
}

/// Diagonal block structure `(start, size)` of a quasi-triangular matrix
/// (a 2x2 block where the subdiagonal entry is non-zero).
pub(crate) fn blocks(s: MatRef<'_, f64>) -> Vec<(usize, usize)> {
    let n = s.nrows();
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        if k + 1 < n && s[(k + 1, k)] != 0.0 {
            out.push((k, 2));
            k += 2;
        } else {
            out.push((k, 1));
            k += 1;
        }
    }
    out
}

/// Eigenvalue(s) of the diagonal block of `(s, t)` at `start` of `size` 1 or
/// 2 (`t` upper triangular on the block). For a 2x2 block the eigenvalue
/// with non-negative imaginary part is returned; if the 2x2 block has real
/// eigenvalues, `im` is `0` and the one of larger modulus is returned.
pub(crate) fn block_eigenvalue(s: MatRef<'_, f64>, t: MatRef<'_, f64>, start: usize, size: usize) -> GenEig {
    let k = start;
    if size == 1 {
        let (a, b) = (s[(k, k)], t[(k, k)]);
        return if b < 0.0 {
            GenEig {
                re: -a,
                im: 0.0,
                beta: -b,
            }
        } else {
            GenEig {
                re: a,
                im: 0.0,
                beta: b,
            }
        };
    }
    let (s11, s12, s21, s22) = (s[(k, k)], s[(k, k + 1)], s[(k + 1, k)], s[(k + 1, k + 1)]);
    let (t11, t12, t22) = (t[(k, k)], t[(k, k + 1)], t[(k + 1, k + 1)]);
    // det(S - l T) = qa l^2 + qb l + qc.
    let qa = t11 * t22;
    let qb = -(s11 * t22 + s22 * t11 - s21 * t12);
    let qc = s11 * s22 - s12 * s21;
    if qa == 0.0 {
        return GenEig {
            re: 1.0,
            im: 0.0,
            beta: 0.0,
        };
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        GenEig {
            re: -qb / (2.0 * qa),
            im: (-disc).sqrt() / (2.0 * qa).abs(),
            beta: 1.0,
        }
    } else {
        let root = -qb - qb.signum() * disc.sqrt();
        let l = root / (2.0 * qa);
        GenEig {
            re: l,
            im: 0.0,
            beta: 1.0,
        }
    }
}

/// All generalized eigenvalues of a quasi-triangular pair, each complex
/// pair listed once (non-negative imaginary part) together with its block.
pub(crate) fn block_eigenvalues(s: MatRef<'_, f64>, t: MatRef<'_, f64>) -> Vec<((usize, usize), GenEig)> {
    blocks(s)
        .into_iter()
        .map(|(k, sz)| ((k, sz), block_eigenvalue(s, t, k, sz)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_matrix(n: usize) -> Mat<f64> {
        Mat::from_fn(n, n, |i, j| {
            ((i * 13 + j * 7) as f64 * 0.37).sin() + if i == j { 0.5 } else { 0.0 }
        })
    }

    #[test]
    fn qz_reconstructs_pair() {
        let n = 12;
        let a = test_matrix(n);
        let b = Mat::from_fn(n, n, |i, j| ((i + 2 * j) as f64).cos() + if i == j { 4.0 } else { 0.0 });
        let gs = qz(a.as_ref(), b.as_ref()).unwrap();
        let ea = &gs.q * &gs.s * gs.z.transpose() - &a;
        let eb = &gs.q * &gs.t * gs.z.transpose() - &b;
        assert!(ea.norm_l2() < 1e-13 * a.norm_l2(), "{}", ea.norm_l2());
        assert!(eb.norm_l2() < 1e-13 * b.norm_l2(), "{}", eb.norm_l2());
        let oq = gs.q.transpose() * &gs.q - Mat::<f64>::identity(n, n);
        assert!(oq.norm_l2() < 1e-13);
    }

    #[test]
    fn real_schur_reconstructs_and_eigenvalues_match() {
        let n = 9;
        let a = test_matrix(n);
        let rs = real_schur(a.as_ref()).unwrap();
        let e = &rs.u * &rs.t * rs.u.transpose() - &a;
        assert!(e.norm_l2() < 1e-13 * a.norm_l2(), "{}", e.norm_l2());
        // Trace = sum of eigenvalues of the blocks.
        let id = Mat::<f64>::identity(n, n);
        let mut tr = 0.0;
        for ((_, sz), ev) in block_eigenvalues(rs.t.as_ref(), id.as_ref()) {
            tr += if sz == 2 { 2.0 * ev.re } else { ev.re / ev.beta };
        }
        let tra: f64 = (0..n).map(|i| a[(i, i)]).sum();
        assert!((tr - tra).abs() < 1e-12, "{tr} vs {tra}");
    }
}
