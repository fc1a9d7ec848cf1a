//! Reordering of a generalized real Schur form by adjacent block swaps.
//!
//! The swap of two adjacent diagonal blocks `(S11, T11)` (`p x p`) and
//! `(S22, T22)` (`q x q`), `p, q in {1, 2}`, follows the direct swapping
//! method of Kagstrom (1993) used by LAPACK `tgex2`:
//!
//! 1. solve the generalized Sylvester equation
//!    `S11 R - L S22 = -S12`, `T11 R - L T22 = -T12` (a `2pq x 2pq`
//!    Kronecker system, Gaussian elimination with complete pivoting);
//! 2. `[R; I]` spans the right and `[L; I]` the left deflating subspace of
//!    `(S22, T22)`; orthogonal completions `Zs`, `Qs` of them (Householder)
//!    give the swapped pencil `Qs^T (S, T) Zs`;
//! 3. the swap is accepted only if the new `q x p` lower-left blocks are
//!    below `100 eps ||(S, T)_local||_F` (LAPACK's weak stability test),
//!    then they are set to zero and 2x2 blocks are re-standardised
//!    (`T` block upper triangular, real pairs split into 1x1 blocks).
//!
//! [`reorder`] moves all selected blocks to the top (as LAPACK `tgsen`)
//! by bubbling each selected block upwards with [`swap_adjacent`].

use super::qz::{block_eigenvalue, blocks, GenEig, GeneralizedSchur};
use super::small::{givens, orthogonal_completion, solve_complete_pivoting, Small8};
use super::LinalgError;
use faer::MatMut;

/// Applies `[c s; -s c]` to rows `k`, `k+1` of `m` in columns `cols`.
fn rot_rows(mut m: MatMut<'_, f64>, k: usize, c: f64, s: f64, cols: core::ops::Range<usize>) {
    for j in cols {
        let (x, y) = (m[(k, j)], m[(k + 1, j)]);
        m[(k, j)] = c * x + s * y;
        m[(k + 1, j)] = -s * x + c * y;
    }
}

/// Applies `[c -s; s c]` from the right to columns `k`, `k+1` of `m` in
/// rows `rows`.
fn rot_cols(mut m: MatMut<'_, f64>, k: usize, c: f64, s: f64, rows: core::ops::Range<usize>) {
    for i in rows {
        let (x, y) = (m[(i, k)], m[(i, k + 1)]);
        m[(i, k)] = c * x + s * y;
        m[(i, k + 1)] = -s * x + c * y;
    }
}

/// Makes the `T` part of the 2x2 block at `k` upper triangular by a left
/// rotation.
fn triangularize_t_block(gs: &mut GeneralizedSchur, k: usize) {
    let n = gs.s.nrows();
    let (c, s) = givens(gs.t[(k, k)], gs.t[(k + 1, k)]);
    rot_rows(gs.s.as_mut(), k, c, s, k..n);
    rot_rows(gs.t.as_mut(), k, c, s, k..n);
    rot_cols(gs.q.as_mut(), k, c, s, 0..n);
    gs.t[(k + 1, k)] = 0.0;
}

/// If the 2x2 block at `k` has real eigenvalues, splits it into two 1x1
/// blocks; returns `true` if it did.
fn split_if_real(gs: &mut GeneralizedSchur, k: usize) -> bool {
    let n = gs.s.nrows();
    let ev = block_eigenvalue(gs.s.as_ref(), gs.t.as_ref(), k, 2);
    if ev.im != 0.0 {
        return false;
    }
    // Null vector of S - l T (or of T for an infinite eigenvalue).
    let m = |i: usize, j: usize| {
        if ev.beta == 0.0 {
            gs.t[(k + i, k + j)]
        } else {
            gs.s[(k + i, k + j)] - ev.re / ev.beta * gs.t[(k + i, k + j)]
        }
    };
    let (r0, r1) = ((m(0, 0).hypot(m(0, 1))), (m(1, 0).hypot(m(1, 1))));
    let (v0, v1) = if r0 >= r1 {
        (-m(0, 1), m(0, 0))
    } else {
        (-m(1, 1), m(1, 0))
    };
    let nv = v0.hypot(v1);
    let (c, s) = if nv == 0.0 { (1.0, 0.0) } else { (v0 / nv, v1 / nv) };
    rot_cols(gs.s.as_mut(), k, c, s, 0..k + 2);
    rot_cols(gs.t.as_mut(), k, c, s, 0..k + 2);
    rot_cols(gs.z.as_mut(), k, c, s, 0..n);
    // Now S e_k and T e_k are parallel on rows k, k+1: zero the (k+1, k)
    // entry of the larger one with a left rotation.
    let use_t = gs.t[(k, k)].hypot(gs.t[(k + 1, k)]) >= gs.s[(k, k)].hypot(gs.s[(k + 1, k)]) * 1e-3;
    let (f, g) = if use_t {
        (gs.t[(k, k)], gs.t[(k + 1, k)])
    } else {
        (gs.s[(k, k)], gs.s[(k + 1, k)])
    };
    let (c, s) = givens(f, g);
    rot_rows(gs.s.as_mut(), k, c, s, k..n);
    rot_rows(gs.t.as_mut(), k, c, s, k..n);
    rot_cols(gs.q.as_mut(), k, c, s, 0..n);
    gs.s[(k + 1, k)] = 0.0;
    gs.t[(k + 1, k)] = 0.0;
    true
}

/// Puts every 2x2 diagonal block in standard form: `T` block upper
/// triangular and complex eigenvalues (blocks with real eigenvalues are split
/// into 1x1 blocks).
pub(crate) fn standardize(gs: &mut GeneralizedSchur) {
    for (k, sz) in blocks(gs.s.as_ref()) {
        if sz == 2 {
            triangularize_t_block(gs, k);
            split_if_real(gs, k);
        }
    }
}

/// Swaps the adjacent diagonal blocks of sizes `p` (at `j`) and `q` (at
/// `j + p`) of the generalized Schur form `gs`, updating `S`, `T`, `Q`, `Z`.
///
/// # Errors
/// [`LinalgError::SwapFailed`] if the swap would not be backward stable; `gs`
/// is then left unchanged.
pub(crate) fn swap_adjacent(gs: &mut GeneralizedSchur, j: usize, p: usize, q: usize) -> Result<(), LinalgError> {
    let n = gs.s.nrows();
    let m = p + q;
    let mut a = [[0.0; 4]; 4];
    let mut b = [[0.0; 4]; 4];
    let mut dnorm = 0.0f64;
    for i in 0..m {
        for k in 0..m {
            a[i][k] = gs.s[(j + i, j + k)];
            b[i][k] = gs.t[(j + i, j + k)];
            dnorm = dnorm.hypot(a[i][k]).hypot(b[i][k]);
        }
    }
    // Kronecker system for R (p x q, unknown index r + c p) and L (p x q,
    // unknown index pq + r + c p):
    //   sum_l A11[r][l] R[l][c] - sum_l L[r][l] A22[l][c] = -A12[r][c]
    //   sum_l B11[r][l] R[l][c] - sum_l L[r][l] B22[l][c] = -B12[r][c]
    let pq = p * q;
    let nn = 2 * pq;
    let mut kmat: Small8 = [[0.0; 8]; 8];
    let mut rhs = [0.0; 8];
    for (blk, mat) in [(0usize, &a), (1usize, &b)] {
        for r in 0..p {
            for c in 0..q {
                let row = blk * pq + r + c * p;
                rhs[row] = -mat[r][p + c];
                for l in 0..p {
                    kmat[row][l + c * p] += mat[r][l];
                }
                for l in 0..q {
                    kmat[row][pq + r + l * p] -= mat[p + l][p + c];
                }
            }
        }
    }
    solve_complete_pivoting(&mut kmat, &mut rhs, nn);
    if rhs.iter().take(nn).any(|v| !v.is_finite()) {
        return Err(LinalgError::SwapFailed { position: j });
    }
    // [R; I_q] and [L; I_q] (m x q).
    let mut rr = [[0.0; 4]; 4];
    let mut ll = [[0.0; 4]; 4];
    for c in 0..q {
        for r in 0..p {
            rr[r][c] = rhs[r + c * p];
            ll[r][c] = rhs[pq + r + c * p];
        }
        rr[p + c][c] = 1.0;
        ll[p + c][c] = 1.0;
    }
    let zs = orthogonal_completion(&rr, m, q);
    let qs = orthogonal_completion(&ll, m, q);
    // Local result Qs^T (A, B) Zs and the weak stability test.
    let local = |x: &[[f64; 4]; 4]| {
        let mut out = [[0.0; 4]; 4];
        for (r, row) in out.iter_mut().enumerate().take(m) {
            for (c, v) in row.iter_mut().enumerate().take(m) {
                let mut acc = 0.0;
                for i in 0..m {
                    for k in 0..m {
                        acc += qs[i][r] * x[i][k] * zs[k][c];
                    }
                }
                *v = acc;
            }
        }
        out
    };
    let (na, nb) = (local(&a), local(&b));
    let mut low = 0.0f64;
    for r in q..m {
        for c in 0..q {
            low = low.hypot(na[r][c]).hypot(nb[r][c]);
        }
    }
    let thresh = (100.0 * f64::EPSILON * dnorm).max(f64::MIN_POSITIVE);
    if low.is_nan() || low > thresh {
        return Err(LinalgError::SwapFailed { position: j });
    }
    // Apply globally: rows j..j+m (columns j..n) by Qs^T, columns j..j+m
    // (rows 0..j+m) by Zs, Q and Z columns.
    let apply_left = |mut x: MatMut<'_, f64>| {
        let mut tmp = [0.0; 4];
        for c in j..n {
            for (r, t) in tmp.iter_mut().enumerate().take(m) {
                *t = (0..m).map(|i| qs[i][r] * x[(j + i, c)]).sum();
            }
            for (r, t) in tmp.iter().enumerate().take(m) {
                x[(j + r, c)] = *t;
            }
        }
    };
    let apply_right = |mut x: MatMut<'_, f64>, w: &[[f64; 4]; 4], rows: usize| {
        let mut tmp = [0.0; 4];
        for r in 0..rows {
            for (c, t) in tmp.iter_mut().enumerate().take(m) {
                *t = (0..m).map(|k| x[(r, j + k)] * w[k][c]).sum();
            }
            for (c, t) in tmp.iter().enumerate().take(m) {
                x[(r, j + c)] = *t;
            }
        }
    };
    apply_left(gs.s.as_mut());
    apply_left(gs.t.as_mut());
    apply_right(gs.s.as_mut(), &zs, j + m);
    apply_right(gs.t.as_mut(), &zs, j + m);
    apply_right(gs.q.as_mut(), &qs, n);
    apply_right(gs.z.as_mut(), &zs, n);
    for r in q..m {
        for c in 0..q {
            gs.s[(j + r, j + c)] = 0.0;
            gs.t[(j + r, j + c)] = 0.0;
        }
    }
    // Re-standardise the new blocks (sizes q at j and p at j + q).
    for (start, size) in [(j, q), (j + q, p)] {
        if size == 2 {
            triangularize_t_block(gs, start);
            split_if_real(gs, start);
        }
    }
    if size_one_tail_cleanup(gs, j, m) {
        Ok(())
    } else {
        Err(LinalgError::SwapFailed { position: j })
    }
}

/// Zeroes the strictly lower part of `T` inside the swapped window and
/// checks that the window is still finite.
fn size_one_tail_cleanup(gs: &mut GeneralizedSchur, j: usize, m: usize) -> bool {
    for c in j..j + m {
        for r in c + 1..j + m {
            gs.t[(r, c)] = 0.0;
        }
    }
    (j..j + m).all(|r| (j..j + m).all(|c| gs.s[(r, c)].is_finite() && gs.t[(r, c)].is_finite()))
}

/// Reorders `gs` so that the blocks whose eigenvalue satisfies `select`
/// come first, preserving the relative order within both groups. Returns
/// the dimension of the leading selected deflating subspace.
///
/// The predicate receives the eigenvalue of each block (see
/// [`block_eigenvalue`]); a 2x2 block moves as a whole.
///
/// # Errors
/// [`LinalgError::SwapFailed`] if a swap is rejected.
pub(crate) fn reorder(gs: &mut GeneralizedSchur, select: impl Fn(GenEig) -> bool) -> Result<usize, LinalgError> {
    standardize(gs);
    // Current block list (size, selected) in order.
    let mut list: Vec<(usize, bool)> = blocks(gs.s.as_ref())
        .into_iter()
        .map(|(k, sz)| (sz, select(block_eigenvalue(gs.s.as_ref(), gs.t.as_ref(), k, sz))))
        .collect();
    let mut placed = 0usize; // number of leading blocks already selected
    let mut dim = 0usize;
    let mut idx = 0usize;
    while idx < list.len() {
        if list[idx].1 {
            // Bubble block idx up to position `placed`.
            let mut pos = idx;
            while pos > placed {
                let start: usize = list[..pos - 1].iter().map(|b| b.0).sum();
                let (p, q) = (list[pos - 1].0, list[pos].0);
                swap_adjacent(gs, start, p, q)?;
                list.swap(pos - 1, pos);
                pos -= 1;
            }
            dim += list[placed].0;
            placed += 1;
        }
        idx += 1;
    }
    // Swaps may split 2x2 blocks or merge nothing; verify the final
    // structure matches the bookkeeping.
    let final_blocks = blocks(gs.s.as_ref());
    let lead: usize = final_blocks
        .iter()
        .take_while(|(k, _)| *k < dim)
        .map(|(_, sz)| *sz)
        .sum();
    if lead != dim {
        return Err(LinalgError::SwapFailed { position: dim });
    }
    Ok(dim)
}

#[cfg(test)]
mod tests {
    use super::super::qz::qz;
    use super::*;
    use faer::Mat;

    fn check_form(gs: &GeneralizedSchur, a: &Mat<f64>, b: &Mat<f64>) {
        let ea = &gs.q * &gs.s * gs.z.transpose() - a;
        let eb = &gs.q * &gs.t * gs.z.transpose() - b;
        assert!(ea.norm_l2() < 1e-12 * a.norm_l2(), "{}", ea.norm_l2());
        assert!(eb.norm_l2() < 1e-12 * b.norm_l2(), "{}", eb.norm_l2());
        let n = a.nrows();
        for j in 0..n {
            for i in j + 1..n {
                assert_eq!(gs.t[(i, j)], 0.0);
                if i > j + 1 {
                    assert_eq!(gs.s[(i, j)], 0.0);
                }
            }
        }
    }

    #[test]
    fn reorder_moves_left_half_plane_first() {
        let n = 16;
        let a = Mat::from_fn(n, n, |i, j| ((i * 5 + j * 11) as f64 * 0.71).sin());
        let b = Mat::from_fn(n, n, |i, j| {
            ((i * 3 + j) as f64 * 0.2).cos() + if i == j { 3.0 } else { 0.0 }
        });
        let mut gs = qz(a.as_ref(), b.as_ref()).unwrap();
        standardize(&mut gs);
        let eig_before = super::super::qz::block_eigenvalues(gs.s.as_ref(), gs.t.as_ref());
        let n_stable: usize = eig_before
            .iter()
            .filter(|(_, e)| e.beta > 0.0 && e.re < 0.0)
            .map(|((_, sz), _)| *sz)
            .sum();
        assert!(n_stable > 0 && n_stable < n);
        let dim = reorder(&mut gs, |e| e.beta > 0.0 && e.re < 0.0).unwrap();
        assert_eq!(dim, n_stable);
        check_form(&gs, &a, &b);
        for ((k, sz), e) in super::super::qz::block_eigenvalues(gs.s.as_ref(), gs.t.as_ref()) {
            let stable = e.beta > 0.0 && e.re < 0.0;
            assert_eq!(stable, k + sz <= dim, "block at {k}: {e:?}");
        }
    }
}
