//! Real Schur form of a single matrix: Householder reduction to upper
//! Hessenberg form, then the implicit double-shift (Francis) QR iteration
//! with the deflation criterion of Ahues and Tisseur and exceptional shifts
//! after 10 and 20 stalled sweeps (Golub and Van Loan, "Matrix
//! Computations", 4th ed., algorithms 7.4.2 and 7.5.1; the criterion and the
//! shift strategy are those described for LAPACK `dlahqr`). 2x2 diagonal
//! blocks are put in standard form (equal diagonal, complex eigenvalues;
//! real pairs split), as LAPACK `dlanv2` specifies.
//!
//! Unblocked and in place: the only allocation is one vector of length `n`
//! per call. It replaces the QZ of `(A, I)` for real Schur forms, about
//! three times cheaper at small sizes (`docs/benchmarks-riccati.md`).

use super::LinalgError;
use faer::MatMut;

/// Sweeps without deflation after which the norm-wise deflation test
/// `|h_k,k-1| <= n ulp ||H||_F` (backward stable, the order of the QR
/// iteration's own backward error, but not relative to the local diagonal)
/// is also accepted.
const STALL_ITS: usize = 25;

/// Euclidean norm of `x`, scaled by its largest entry (no overflow, no
/// `hypot` calls).
fn norm2(x: &[f64]) -> f64 {
    // Plain sum of squares unless it could overflow or lose digits to
    // underflow (the scaled sum costs a division per entry).
    let ss: f64 = x.iter().map(|v| v * v).sum();
    if ss.is_finite() && ss >= 1e-280 {
        return ss.sqrt();
    }
    let amax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if amax == 0.0 || !amax.is_finite() {
        return amax;
    }
    let inv = 1.0 / amax;
    x.iter().map(|v| (v * inv) * (v * inv)).sum::<f64>().sqrt() * amax
}

/// Householder reflector `I - tau v v^T` with `v[0] = 1` mapping `x` to
/// `(beta, 0, ..., 0)`; overwrites `x[1..]` with `v[1..]` and returns
/// `(beta, tau)`.
fn householder(x: &mut [f64]) -> (f64, f64) {
    let alpha = x[0];
    let xnorm = norm2(&x[1..]);
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let beta = -alpha.signum() * norm2(&[alpha, xnorm]);
    let tau = (beta - alpha) / beta;
    let sc = 1.0 / (alpha - beta);
    for v in &mut x[1..] {
        *v *= sc;
    }
    (beta, tau)
}

/// Pointer to entry `(i, j)` of `h`.
///
/// # Safety
/// `(i, j)` must be in bounds.
#[inline(always)]
unsafe fn at(h: &mut MatMut<'_, f64>, i: usize, j: usize) -> *mut f64 {
    h.as_ptr_mut()
        .offset(i as isize * h.row_stride() + j as isize * h.col_stride())
}

/// Applies `I - tau v v^T` (`v[0] = 1`, acting on rows `k..k + v.len()`)
/// from the left to columns `cols` of `h`.
fn reflect_rows(h: &mut MatMut<'_, f64>, k: usize, v: &[f64], tau: f64, cols: core::ops::Range<usize>) {
    assert!(k + v.len() <= h.nrows() && cols.end <= h.ncols());
    for j in cols {
        // SAFETY: rows k..k + v.len() and column j are in bounds (asserted).
        unsafe {
            let mut s = *at(h, k, j);
            for (r, vr) in v.iter().enumerate().skip(1) {
                s += vr * *at(h, k + r, j);
            }
            s *= tau;
            *at(h, k, j) -= s;
            for (r, vr) in v.iter().enumerate().skip(1) {
                *at(h, k + r, j) -= s * vr;
            }
        }
    }
}

/// Applies `I - tau v v^T` from the right to columns `k..k + v.len()` of
/// `h` in rows `rows`; `w` (length `>= rows.end`) is workspace. Column
/// oriented (`w = H v`, then `H -= tau w v^T`), for long reflectors.
fn reflect_cols(h: &mut MatMut<'_, f64>, k: usize, v: &[f64], tau: f64, rows: core::ops::Range<usize>, w: &mut [f64]) {
    assert!(k + v.len() <= h.ncols() && rows.end <= h.nrows() && w.len() >= rows.end);
    let w = &mut w[rows.clone()];
    w.fill(0.0);
    for (r, vr) in v.iter().enumerate() {
        for (wi, i) in w.iter_mut().zip(rows.clone()) {
            // SAFETY: row i and column k + r are in bounds (asserted).
            *wi += vr * unsafe { *at(h, i, k + r) };
        }
    }
    for (r, vr) in v.iter().enumerate() {
        let f = tau * vr;
        for (wi, i) in w.iter().zip(rows.clone()) {
            // SAFETY: as above.
            unsafe { *at(h, i, k + r) -= f * wi };
        }
    }
}

/// Applies the 3-element reflector `I - tau v v^T`, `v = (1, v1, v2)`,
/// from the right to columns `k..k + 3` of `h` in rows `rows` (bulge
/// chase). On column-major storage the three columns are disjoint
/// contiguous slices and the loop vectorises.
fn reflect_cols3(h: &mut MatMut<'_, f64>, k: usize, v1: f64, v2: f64, tau: f64, rows: core::ops::Range<usize>) {
    assert!(k + 3 <= h.ncols() && rows.end <= h.nrows());
    let (t1, t2) = (tau * v1, tau * v2);
    let cs = h.col_stride();
    if h.row_stride() == 1 && cs.unsigned_abs() >= h.nrows() && !rows.is_empty() {
        let len = rows.end - rows.start;
        // SAFETY: unit row stride and |col stride| >= nrows, so the three
        // columns are disjoint; rows and columns are in bounds (asserted).
        let (a, b, c) = unsafe {
            let p = at(h, rows.start, k);
            (
                core::slice::from_raw_parts_mut(p, len),
                core::slice::from_raw_parts_mut(p.offset(cs), len),
                core::slice::from_raw_parts_mut(p.offset(2 * cs), len),
            )
        };
        for ((a, b), c) in a.iter_mut().zip(b.iter_mut()).zip(c.iter_mut()) {
            let s = *a + v1 * *b + v2 * *c;
            *a -= s * tau;
            *b -= s * t1;
            *c -= s * t2;
        }
        return;
    }
    for i in rows {
        // SAFETY: row i and columns k..k + 3 are in bounds (asserted).
        unsafe {
            let (a, b, c) = (at(h, i, k), at(h, i, k + 1), at(h, i, k + 2));
            let s = *a + v1 * *b + v2 * *c;
            *a -= s * tau;
            *b -= s * t1;
            *c -= s * t2;
        }
    }
}

/// Left application of the same reflector to rows `k..k + 3`, columns
/// `cols`.
fn reflect_rows3(h: &mut MatMut<'_, f64>, k: usize, v1: f64, v2: f64, tau: f64, cols: core::ops::Range<usize>) {
    assert!(k + 3 <= h.nrows() && cols.end <= h.ncols());
    let (t1, t2) = (tau * v1, tau * v2);
    for j in cols {
        // SAFETY: rows k..k + 3 and column j are in bounds (asserted).
        unsafe {
            let (a, b, c) = (at(h, k, j), at(h, k + 1, j), at(h, k + 2, j));
            let s = *a + v1 * *b + v2 * *c;
            *a -= s * tau;
            *b -= s * t1;
            *c -= s * t2;
        }
    }
}

/// Applies the rotation `x' = c x + s y`, `y' = c y - s x` to rows `k`,
/// `k + 1` of `h` (columns `cols`).
pub(super) fn rot_rows(h: &mut MatMut<'_, f64>, k: usize, c: f64, s: f64, cols: core::ops::Range<usize>) {
    for j in cols {
        let (x, y) = (h[(k, j)], h[(k + 1, j)]);
        h[(k, j)] = c * x + s * y;
        h[(k + 1, j)] = c * y - s * x;
    }
}

/// The same rotation applied to columns `k`, `k + 1` (rows `rows`).
pub(super) fn rot_cols(h: &mut MatMut<'_, f64>, k: usize, c: f64, s: f64, rows: core::ops::Range<usize>) {
    for i in rows {
        let (x, y) = (h[(i, k)], h[(i, k + 1)]);
        h[(i, k)] = c * x + s * y;
        h[(i, k + 1)] = c * y - s * x;
    }
}

/// Standard form of the real 2x2 block `[[a, b], [c, d]]`: returns the new
/// block and `(cs, sn)` with `new = G^T old G`, `G = [[cs, -sn], [sn, cs]]`.
/// The new block is upper triangular (real eigenvalues) or has `a = d` and
/// `b c < 0` (complex pair).
#[allow(clippy::many_single_char_names)]
fn standard_2x2(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], f64, f64) {
    let eps = f64::EPSILON;
    if c == 0.0 {
        return ([a, b, c, d], 1.0, 0.0);
    }
    if b == 0.0 {
        // Swap rows and columns.
        return ([d, -c, 0.0, a], 0.0, 1.0);
    }
    if a - d == 0.0 && b.signum() != c.signum() {
        return ([a, b, c, d], 1.0, 0.0);
    }
    let temp = a - d;
    let p = 0.5 * temp;
    let bcmax = b.abs().max(c.abs());
    let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
    let scale = p.abs().max(bcmax);
    let z = p / scale * p + bcmax / scale * bcmis;
    if z >= 4.0 * eps {
        // Real eigenvalues: make the block upper triangular.
        let z = p + p.signum() * scale.sqrt() * z.sqrt();
        let a1 = d + z;
        let d1 = d - bcmax / z * bcmis;
        let tau = c.hypot(z);
        return ([a1, b - c, 0.0, d1], z / tau, c / tau);
    }
    // Complex or nearly equal real eigenvalues: equalise the diagonal.
    let sigma = b + c;
    let tau = sigma.hypot(temp);
    let mut cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
    let mut sn = -(p / (tau * cs)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
    let (aa, bb) = (a * cs + b * sn, -a * sn + b * cs);
    let (cc, dd) = (c * cs + d * sn, -c * sn + d * cs);
    let mut b = bb * cs + dd * sn;
    let mut c = -aa * sn + cc * cs;
    let mid = 0.5 * ((aa * cs + cc * sn) + (-bb * sn + dd * cs));
    let (mut a, mut d) = (mid, mid);
    if c != 0.0 {
        if b != 0.0 {
            if b.signum() == c.signum() {
                // Real eigenvalues after all: triangularise.
                let (sab, sac) = (b.abs().sqrt(), c.abs().sqrt());
                let p = (sab * sac).copysign(c);
                let tau = 1.0 / (b + c).abs().sqrt();
                a = mid + p;
                d = mid - p;
                b -= c;
                c = 0.0;
                let (cs1, sn1) = (sab * tau, sac * tau);
                let t = cs * cs1 - sn * sn1;
                sn = cs * sn1 + sn * cs1;
                cs = t;
            }
        } else {
            b = -c;
            c = 0.0;
            let t = cs;
            cs = -sn;
            sn = t;
        }
    }
    ([a, b, c, d], cs, sn)
}

/// Puts the 2x2 block of `t` at `k` in standard form, updating the rest of
/// `t` and the columns of `u`.
pub(super) fn standardize_block(t: &mut MatMut<'_, f64>, u: &mut MatMut<'_, f64>, k: usize) {
    let (n, nu) = (t.nrows(), u.nrows());
    let (blk, cs, sn) = standard_2x2(t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
    t[(k, k)] = blk[0];
    t[(k, k + 1)] = blk[1];
    t[(k + 1, k)] = blk[2];
    t[(k + 1, k + 1)] = blk[3];
    rot_rows(t, k, cs, sn, k + 2..n);
    rot_cols(t, k, cs, sn, 0..k);
    rot_cols(u, k, cs, sn, 0..nu);
}

/// Reduces the square `h` in place to real Schur form `T` and multiplies
/// `u` from the right by the orthogonal transformation: on return
/// `H_in = U_acc T U_acc^T` and `u <- u U_acc` (pass the identity for the
/// Schur vectors). `T` is upper quasi-triangular with exact zeros below its
/// 1x1 and 2x2 diagonal blocks; 2x2 blocks are in standard form (complex
/// eigenvalues, equal diagonal entries).
///
/// # Errors
/// [`LinalgError::NoConvergence`] if the QR iteration does not converge in
/// `30 max(10, n)` sweeps in total, or produces non-finite values.
pub(crate) fn schur_in_place(mut h: MatMut<'_, f64>, mut u: MatMut<'_, f64>) -> Result<(), LinalgError> {
    let n = h.nrows();
    let nu = u.nrows();
    let mut v = vec![0.0f64; n];
    let mut w = vec![0.0f64; n.max(nu)];
    // Hessenberg reduction.
    for k in 0..n.saturating_sub(2) {
        let len = n - k - 1;
        for (r, vr) in v[..len].iter_mut().enumerate() {
            *vr = h[(k + 1 + r, k)];
        }
        let (beta, tau) = householder(&mut v[..len]);
        if tau == 0.0 {
            continue;
        }
        v[0] = 1.0;
        reflect_rows(&mut h, k + 1, &v[..len], tau, k + 1..n);
        reflect_cols(&mut h, k + 1, &v[..len], tau, 0..n, &mut w);
        reflect_cols(&mut u, k + 1, &v[..len], tau, 0..nu, &mut w);
        h[(k + 1, k)] = beta;
        for r in k + 2..n {
            h[(r, k)] = 0.0;
        }
    }
    if n == 0 {
        return Ok(());
    }
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let max_its = 30 * n.max(10);
    // Total sweeps over all deflations (a Francis sweep usually deflates
    // one or two eigenvalues in 2-4 sweeps): bounds the work at
    // about 300 n^2 max(10, n) flops before NoConvergence, so a pathological
    // matrix cannot run for hours.
    let mut budget = max_its;
    // Frobenius norm of the Hessenberg matrix, for the norm-wise deflation
    // test used only when the local test stalls (a multiple eigenvalue
    // whose subdiagonal noise, a few ulp of ||H||, stays above
    // `ulp (|h_kk| + |h_k-1,k-1|)`).
    let hnorm = (0..n)
        .map(|j| (0..(j + 2).min(n)).map(|r| h[(r, j)] * h[(r, j)]).sum::<f64>())
        .sum::<f64>()
        .sqrt();
    let stall_tol = n as f64 * ulp * hnorm;
    // Active window l..=i.
    let mut i = n - 1;
    loop {
        let mut l = 0;
        let mut converged = false;
        for its in 0..=max_its {
            // Small subdiagonal entry.
            let mut k = i;
            while k > l {
                let hkk1 = h[(k, k - 1)].abs();
                if hkk1 <= smlnum || (its >= STALL_ITS && hkk1 <= stall_tol) {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= l + 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k < i {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let hk1k = h[(k - 1, k)].abs();
                    let (ab, ba) = (hkk1.max(hk1k), hkk1.min(hk1k));
                    let dkk = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
                    let (aa, bb) = (h[(k, k)].abs().max(dkk), h[(k, k)].abs().min(dkk));
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            if its == max_its || budget == 0 {
                break;
            }
            budget -= 1;
            // Shifts: trace s and determinant t of the trailing 2x2 block
            // (or an exceptional pair).
            let (h11, h12, h21, h22) = if its == 10 {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                let h11 = 0.75 * s + h[(l, l)];
                (h11, -0.4375 * s, s, h11)
            } else if its == 20 {
                let s = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
                let h11 = 0.75 * s + h[(i, i)];
                (h11, -0.4375 * s, s, h11)
            } else {
                (h[(i - 1, i - 1)], h[(i - 1, i)], h[(i, i - 1)], h[(i, i)])
            };
            let tr = h11 + h22;
            let det = h11 * h22 - h12 * h21;
            // Start of the bulge: look for two consecutive small
            // subdiagonal entries.
            let mut m = i - 2;
            let mut xyz;
            loop {
                let h21s = h[(m + 1, m)];
                let mut x = h[(m, m)] * h[(m, m)] + h[(m, m + 1)] * h21s - tr * h[(m, m)] + det;
                let mut y = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - tr);
                let mut z = h21s * h[(m + 2, m + 1)];
                let s = x.abs() + y.abs() + z.abs();
                if s != 0.0 {
                    x /= s;
                    y /= s;
                    z /= s;
                }
                xyz = [x, y, z];
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (y.abs() + z.abs());
                let h01 = x.abs() * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // Bulge chase.
            for k in m..i {
                let nr = 3.min(i - k + 1);
                let mut x = [0.0f64; 3];
                if k > m {
                    for (r, xr) in x[..nr].iter_mut().enumerate() {
                        *xr = h[(k + r, k - 1)];
                    }
                } else {
                    x[..nr].copy_from_slice(&xyz[..nr]);
                }
                let (beta, tau) = householder(&mut x[..nr]);
                x[0] = 1.0;
                if k > m {
                    h[(k, k - 1)] = beta;
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 2 <= i {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    h[(k, k - 1)] *= 1.0 - tau;
                }
                if tau == 0.0 {
                    continue;
                }
                let last = (k + 3).min(i);
                if nr == 3 {
                    reflect_rows3(&mut h, k, x[1], x[2], tau, k..n);
                    reflect_cols3(&mut h, k, x[1], x[2], tau, 0..last + 1);
                    reflect_cols3(&mut u, k, x[1], x[2], tau, 0..nu);
                } else {
                    reflect_rows(&mut h, k, &x[..nr], tau, k..n);
                    reflect_cols(&mut h, k, &x[..nr], tau, 0..last + 1, &mut w);
                    reflect_cols(&mut u, k, &x[..nr], tau, 0..nu, &mut w);
                }
            }
        }
        if !converged {
            return Err(LinalgError::NoConvergence);
        }
        if l + 1 == i {
            standardize_block(&mut h, &mut u, l);
        }
        if l < 2 {
            break;
        }
        i = l - 1;
    }
    for j in 0..n {
        for r in j + 2..n {
            h[(r, j)] = 0.0;
        }
    }
    let finite =
        (0..n).all(|j| (0..n).all(|r| h[(r, j)].is_finite())) && (0..n).all(|j| (0..nu).all(|r| u[(r, j)].is_finite()));
    if !finite {
        return Err(LinalgError::NoConvergence);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::small::lcg;
    use super::*;
    use faer::Mat;

    /// Checks `A = U T U^T`, `U^T U = I`, quasi-triangular `T` with
    /// standard 2x2 blocks, and the eigenvalues against faer's.
    fn check(a: &Mat<f64>) {
        let n = a.nrows();
        let mut t = a.clone();
        let mut u = Mat::<f64>::identity(n, n);
        schur_in_place(t.as_mut(), u.as_mut()).unwrap();
        let scale = a.norm_l2().max(1.0);
        let back = (&u * &t * u.transpose() - a).norm_l2() / scale;
        assert!(back < 1e-14 * n as f64, "backward error {back:e}");
        let orth = (u.transpose() * &u - Mat::<f64>::identity(n, n)).norm_l2();
        assert!(orth < 1e-14 * n as f64, "orthogonality {orth:e}");
        let mut k = 0;
        let mut ours = Vec::new();
        while k < n {
            for r in k + 2..n {
                assert_eq!(t[(r, k)], 0.0);
            }
            if k + 1 < n && t[(k + 1, k)] != 0.0 {
                assert_eq!(t[(k, k)], t[(k + 1, k + 1)], "equal diagonal in a 2x2 block");
                let prod = t[(k, k + 1)] * t[(k + 1, k)];
                assert!(prod < 0.0, "complex pair");
                let im = (-prod).sqrt();
                ours.push((t[(k, k)], im));
                ours.push((t[(k, k)], -im));
                k += 2;
            } else {
                ours.push((t[(k, k)], 0.0));
                k += 1;
            }
        }
        let mut theirs: Vec<(f64, f64)> = a.eigenvalues().unwrap().iter().map(|l| (l.re, l.im)).collect();
        let key = |p: &(f64, f64)| (p.0, p.1);
        ours.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        theirs.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        for (o, t) in ours.iter().zip(&theirs) {
            let d = (o.0 - t.0).hypot(o.1 - t.1);
            assert!(d < 1e-10 * scale, "eigenvalue {o:?} vs faer {t:?}");
        }
    }

    #[test]
    fn random_matrices() {
        let mut next = lcg(7);
        for n in [1usize, 2, 3, 5, 10, 20, 41, 80] {
            let a = Mat::from_fn(n, n, |_, _| next());
            check(&a);
        }
    }

    #[test]
    fn hamiltonian_of_a_modal_system() {
        // H = [[A, -G], [-Q, -A^T]] for 4 lightly damped modes.
        let modes = 4;
        let n = 2 * modes;
        let mut h = Mat::<f64>::zeros(2 * n, 2 * n);
        for r in 0..modes {
            let w = ((r + 1) * (r + 1)) as f64;
            h[(r, modes + r)] = 1.0;
            h[(modes + r, r)] = -w * w;
            h[(modes + r, modes + r)] = -0.02 * w;
            h[(modes + r, n + modes + r)] = -1.0;
            h[(n + r, r)] = -w * w;
            h[(n + modes + r, modes + r)] = -1.0;
        }
        for i in 0..n {
            for j in 0..n {
                h[(n + j, n + i)] = -h[(i, j)];
            }
        }
        check(&h);
    }

    #[test]
    fn rotation_and_defective_blocks() {
        // Exact rotation (complex pair already standard), a Jordan block
        // and a permutation (real pair to split).
        check(&faer::mat![[0.0, 1.0], [-1.0, 0.0]]);
        check(&faer::mat![[2.0, 1.0, 0.0], [0.0, 2.0, 1.0], [0.0, 0.0, 2.0]]);
        check(&faer::mat![[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        check(&faer::mat![[0.0, 1.0], [1.0, 0.0]]);
        // Rank 2 plus 0.5 I: a 7-fold semisimple eigenvalue, on which the
        // local deflation test alone stalls.
        let n = 9;
        check(&Mat::from_fn(n, n, |i, j| {
            ((i * 13 + j * 7) as f64 * 0.37).sin() + if i == j { 0.5 } else { 0.0 }
        }));
    }
}
