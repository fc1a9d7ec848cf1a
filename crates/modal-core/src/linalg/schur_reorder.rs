//! Reordering of a real Schur form `A = U T U^T` by swaps of adjacent
//! diagonal blocks (Bai and Demmel, "On swapping diagonal blocks in real
//! Schur form", 1993; the method LAPACK documents for `dtrexc`/`dlaexc`).
//!
//! The swap of adjacent blocks `T11` (`p x p`) and `T22` (`q x q`),
//! `p, q in {1, 2}`, of the window `D = [[T11, T12], [0, T22]]`:
//!
//! * `p = q = 1`: the Givens rotation whose first column is the eigenvector
//!   `(t12, t22 - t11)` of `D` for `t22` (always stable);
//! * otherwise: solve the Sylvester equation `T11 X - X T22 = T12` (a
//!   `pq x pq` Kronecker system, Gaussian elimination with complete
//!   pivoting); `[-X; I_q]` spans the invariant subspace of `D` belonging to
//!   `T22`, and the orthogonal `W` of its QR factorisation (Householder)
//!   gives `W^T D W = [[T22', *], [E, T11']]`. The swap is accepted only if
//!   `E` and the change of a moved 1x1 block are at most
//!   `10 eps max|D|` (the stability test of `dlaexc`); then `E` is set to
//!   zero, a moved 1x1 block keeps its exact value, and 2x2 blocks are put
//!   back in standard form ([`super::schur`]'s `standard_2x2`: equal
//!   diagonal, complex eigenvalues, real pairs split).
//!
//! [`reorder`] moves all selected blocks to the top (the ordering step of
//! LAPACK `dtrsen`), bubbling each upwards block by block as `dtrexc` does.
//! Everything is in place; the only allocation is the block list of one
//! [`reorder`] call.

use super::schur::{rot_cols, rot_rows, standardize_block};
use super::small::{givens, orthogonal_completion, solve_complete_pivoting, Small4};
use super::{is_finite, LinalgError};
use faer::{MatMut, MatRef};

/// Diagonal blocks of the quasi-triangular `t` with 2x2 blocks in standard
/// form: `((start, size), (re, im))` per block, one eigenvalue per complex
/// pair (`im > 0`; `im = 0` for a 1x1 block).
pub(crate) fn block_eigenvalues(t: MatRef<'_, f64>) -> Vec<((usize, usize), (f64, f64))> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            let im = t[(k, k + 1)].abs().sqrt() * t[(k + 1, k)].abs().sqrt();
            out.push(((k, 2), (t[(k, k)], im)));
            k += 2;
        } else {
            out.push(((k, 1), (t[(k, k)], 0.0)));
            k += 1;
        }
    }
    out
}

/// `true` if the 2x2 block at `k` is in standard form.
fn is_standard(t: MatRef<'_, f64>, k: usize) -> bool {
    t[(k, k)] == t[(k + 1, k + 1)] && t[(k, k + 1)] * t[(k + 1, k)] < 0.0
}

/// Swaps the adjacent diagonal blocks of sizes `p` (at row/column `j`) and
/// `q` (at `j + p`) of the quasi-triangular `t` (`n x n`, 2x2 blocks in
/// standard form) and accumulates the transformation into the columns of
/// `u` (`nu x n`): with `W` the orthogonal transformation, `t <- W^T t W`
/// and `u <- u W`, so `U T U^T` is preserved. Afterwards the block of size
/// `q` starts at `j` and the one of size `p` at `j + q`; a 2x2 block whose
/// eigenvalues became real is split into two 1x1 blocks.
///
/// # Errors
/// [`LinalgError::SwapFailed`] (`position = j`) if the swap fails the
/// stability test (the eigenvalues of the blocks are too close, the swap is
/// ill-conditioned); `t` and `u` are then unchanged.
///
/// # Panics
/// If `p` or `q` is not 1 or 2, or the window `j..j + p + q` does not fit.
#[cfg(test)]
fn swap_adjacent(
    mut t: MatMut<'_, f64>,
    mut u: MatMut<'_, f64>,
    j: usize,
    p: usize,
    q: usize,
) -> Result<(), LinalgError> {
    swap(&mut t, &mut u, j, p, q)
}

/// [`swap_adjacent`] on borrowed views.
fn swap(t: &mut MatMut<'_, f64>, u: &mut MatMut<'_, f64>, j: usize, p: usize, q: usize) -> Result<(), LinalgError> {
    let (n, nu) = (t.nrows(), u.nrows());
    let m = p + q;
    assert!((1..=2).contains(&p) && (1..=2).contains(&q) && j + m <= n && u.ncols() == n);
    if m == 2 {
        let (t11, t12, t22) = (t[(j, j)], t[(j, j + 1)], t[(j + 1, j + 1)]);
        let (c, s) = givens(t12, t22 - t11);
        rot_rows(t, j, c, s, j + 2..n);
        rot_cols(t, j, c, s, 0..j);
        rot_cols(u, j, c, s, 0..nu);
        // W^T D W = [[t22, t12], [0, t11]] exactly in exact arithmetic.
        t[(j, j)] = t22;
        t[(j + 1, j + 1)] = t11;
        return Ok(());
    }
    let mut d = [[0.0f64; 4]; 4];
    let mut dnorm = 0.0f64;
    for (r, row) in d.iter_mut().enumerate().take(m) {
        for (c, v) in row.iter_mut().enumerate().take(m) {
            *v = t[(j + r, j + c)];
            dnorm = dnorm.max(v.abs());
        }
    }
    // Kronecker system of T11 X - X T22 = T12, unknown X[r][c] at r + c p.
    let mut kmat: Small4 = [[0.0; 4]; 4];
    let mut rhs = [0.0; 4];
    for r in 0..p {
        for c in 0..q {
            let row = r + c * p;
            rhs[row] = d[r][p + c];
            for l in 0..p {
                kmat[row][l + c * p] += d[r][l];
            }
            for l in 0..q {
                kmat[row][r + l * p] -= d[p + l][p + c];
            }
        }
    }
    solve_complete_pivoting(&mut kmat, &mut rhs, p * q);
    if rhs.iter().take(p * q).any(|v| !v.is_finite()) {
        return Err(LinalgError::SwapFailed { position: j });
    }
    // W: orthogonal, first q columns span [-X; I_q].
    let mut basis = [[0.0; 4]; 4];
    for c in 0..q {
        for r in 0..p {
            basis[r][c] = -rhs[r + c * p];
        }
        basis[p + c][c] = 1.0;
    }
    let w = orthogonal_completion(&basis, m, q);
    // Local result W^T D W and the stability test.
    let mut dw = [[0.0; 4]; 4];
    for r in 0..m {
        for c in 0..m {
            dw[r][c] = (0..m).map(|k| d[r][k] * w[k][c]).sum();
        }
    }
    let mut nd = [[0.0; 4]; 4];
    for r in 0..m {
        for c in 0..m {
            nd[r][c] = (0..m).map(|k| w[k][r] * dw[k][c]).sum();
        }
    }
    let mut err = 0.0f64;
    for row in nd.iter().take(m).skip(q) {
        for v in row.iter().take(q) {
            err = err.max(v.abs());
        }
    }
    // A moved 1x1 block must keep its eigenvalue.
    if p == 1 {
        err = err.max((nd[q][q] - d[0][0]).abs());
    }
    if q == 1 {
        err = err.max((nd[0][0] - d[p][p]).abs());
    }
    let thresh = (10.0 * f64::EPSILON * dnorm).max(f64::MIN_POSITIVE);
    if err > thresh || nd.iter().flatten().any(|v| !v.is_finite()) {
        return Err(LinalgError::SwapFailed { position: j });
    }
    // Apply W: rows j..j+m right of the window, columns j..j+m above it,
    // the columns of u; the window itself from the local result.
    let mut tmp = [0.0; 4];
    for c in j + m..n {
        for (r, v) in tmp.iter_mut().enumerate().take(m) {
            *v = (0..m).map(|i| w[i][r] * t[(j + i, c)]).sum();
        }
        for (r, v) in tmp.iter().enumerate().take(m) {
            t[(j + r, c)] = *v;
        }
    }
    for mut x in [t.as_mut().subrows_mut(0, j), u.as_mut()] {
        for r in 0..x.nrows() {
            for (c, v) in tmp.iter_mut().enumerate().take(m) {
                *v = (0..m).map(|k| x[(r, j + k)] * w[k][c]).sum();
            }
            for (c, v) in tmp.iter().enumerate().take(m) {
                x[(r, j + c)] = *v;
            }
        }
    }
    for (r, row) in nd.iter_mut().enumerate().take(m) {
        for (c, v) in row.iter_mut().enumerate().take(m) {
            if r >= q && c < q {
                *v = 0.0;
            }
            t[(j + r, j + c)] = *v;
        }
    }
    if p == 1 {
        t[(j + q, j + q)] = d[0][0];
    }
    if q == 1 {
        t[(j, j)] = d[p][p];
    }
    if q == 2 {
        standardize_block(t, u, j);
    }
    if p == 2 {
        standardize_block(t, u, j + q);
    }
    Ok(())
}

/// Moves the block of size `nb` at `here` up to `ilst` (a block boundary,
/// `ilst <= here`) by adjacent swaps; a 2x2 block that splits on the way
/// continues as two 1x1 blocks.
fn move_up(
    t: &mut MatMut<'_, f64>,
    u: &mut MatMut<'_, f64>,
    mut here: usize,
    nb: usize,
    ilst: usize,
) -> Result<(), LinalgError> {
    while here > ilst {
        let prev = if here >= ilst + 2 && t[(here - 1, here - 2)] != 0.0 {
            2
        } else {
            1
        };
        swap(t, u, here - prev, prev, nb)?;
        here -= prev;
        if nb == 2 && t[(here + 1, here)] == 0.0 {
            move_up(t, u, here, 1, ilst)?;
            return move_up(t, u, here + 1, 1, ilst + 1);
        }
    }
    Ok(())
}

/// Reorders the real Schur form `A = U T U^T` (`t` is `n x n`
/// quasi-triangular with exact zeros below its 1x1 and 2x2 diagonal blocks,
/// as [`super::schur::schur_in_place`] returns it; `u` is `nu x n`) so that
/// the blocks whose eigenvalue `(re, im)` satisfies `select` come first;
/// `t` and `u` are updated in place (`t <- W^T t W`, `u <- u W`). The
/// predicate sees one eigenvalue per complex pair (`im > 0`) and the pair
/// moves as a whole. Returns the dimension of the selected invariant
/// subspace (the leading columns of `u` span it). 2x2 blocks are put in
/// standard form first if they are not.
///
/// # Errors
/// [`LinalgError::Argument`] (a shape error) if `t` is not square or `u` does not have `n`
/// columns; [`LinalgError::SwapFailed`] if a swap is rejected (`t`, `u` are
/// then a valid but partially reordered Schur form).
pub(crate) fn reorder(
    mut t: MatMut<'_, f64>,
    mut u: MatMut<'_, f64>,
    select: impl Fn(f64, f64) -> bool,
) -> Result<usize, LinalgError> {
    let n = t.nrows();
    if t.ncols() != n {
        return Err(LinalgError::from(crate::error::ArgumentError::shape(
            "t",
            (n, n),
            (n, t.ncols()),
        )));
    }
    if u.ncols() != n {
        return Err(LinalgError::from(crate::error::ArgumentError::shape(
            "u",
            (u.nrows(), n),
            (u.nrows(), u.ncols()),
        )));
    }
    if !is_finite(t.as_ref()) {
        return Err(LinalgError::from(crate::error::ArgumentError::non_finite("t")));
    }
    let mut k = 0;
    while k + 1 < n {
        if t[(k + 1, k)] != 0.0 && !is_standard(t.as_ref(), k) {
            standardize_block(&mut t, &mut u, k);
        }
        k += if t[(k + 1, k)] != 0.0 { 2 } else { 1 };
    }
    // Later blocks keep their position while earlier ones are moved.
    let mut ks = 0;
    for ((k, sz), (re, im)) in block_eigenvalues(t.as_ref()) {
        if select(re, im) {
            move_up(&mut t, &mut u, k, sz, ks)?;
            ks += sz;
        }
    }
    Ok(ks)
}

#[cfg(test)]
mod tests {
    use super::super::schur::schur_in_place;
    use super::super::small::lcg;
    use super::*;
    use faer::Mat;

    /// Eigenvalues of the standard-form quasi-triangular `t`, both members
    /// of each complex pair.
    fn all_eigenvalues(t: MatRef<'_, f64>) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for ((_, sz), (re, im)) in block_eigenvalues(t) {
            out.push((re, im));
            if sz == 2 {
                out.push((re, -im));
            }
        }
        out
    }

    /// Sorted eigenvalues compared pairwise with tolerance `tol`.
    fn assert_same_spectrum(mut ours: Vec<(f64, f64)>, mut theirs: Vec<(f64, f64)>, tol: f64) {
        assert_eq!(ours.len(), theirs.len());
        let cmp = |x: &(f64, f64), y: &(f64, f64)| x.partial_cmp(y).unwrap();
        ours.sort_by(cmp);
        theirs.sort_by(cmp);
        for (o, t) in ours.iter().zip(&theirs) {
            assert!((o.0 - t.0).hypot(o.1 - t.1) <= tol, "eigenvalue {o:?} vs {t:?}");
        }
    }

    /// `A = U T U^T`, `U^T U = I`, exact zeros below the blocks, 2x2 blocks
    /// in standard form; returns the backward error `||U T U^T - A|| / ||A||`.
    fn check_schur(a: &Mat<f64>, t: &Mat<f64>, u: &Mat<f64>) -> f64 {
        let n = a.nrows();
        let back = (u * t * u.transpose() - a).norm_l2() / a.norm_l2();
        assert!(back < 1e-15 * (n as f64).max(4.0), "backward error {back:e} (n = {n})");
        let orth = (u.transpose() * u - Mat::<f64>::identity(n, n)).norm_l2();
        assert!(orth < 1e-15 * (n as f64).max(4.0), "orthogonality {orth:e} (n = {n})");
        for ((k, sz), _) in block_eigenvalues(t.as_ref()) {
            for c in k..k + sz {
                for r in k + sz..n {
                    assert_eq!(t[(r, c)], 0.0, "entry ({r}, {c}) below the block at {k}");
                }
            }
            if sz == 2 {
                assert!(is_standard(t.as_ref(), k), "block at {k} not in standard form");
            }
        }
        back
    }

    /// Schur form of `a`, reordered by `select`: checks the decomposition,
    /// the spectrum against faer's `eigenvalues()` and that exactly the
    /// selected blocks are on top.
    fn check_reorder(a: &Mat<f64>, select: impl Fn(f64, f64) -> bool) -> usize {
        let n = a.nrows();
        let mut t = a.clone();
        let mut u = Mat::<f64>::identity(n, n);
        schur_in_place(t.as_mut(), u.as_mut()).unwrap();
        let expected: usize = block_eigenvalues(t.as_ref())
            .iter()
            .filter(|(_, (re, im))| select(*re, *im))
            .map(|((_, sz), _)| *sz)
            .sum();
        let dim = reorder(t.as_mut(), u.as_mut(), &select).unwrap();
        assert_eq!(dim, expected);
        check_schur(a, &t, &u);
        let theirs = a.eigenvalues().unwrap().iter().map(|l| (l.re, l.im)).collect();
        assert_same_spectrum(all_eigenvalues(t.as_ref()), theirs, 1e-12 * a.norm_l2());
        for ((k, sz), (re, im)) in block_eigenvalues(t.as_ref()) {
            assert_eq!(select(re, im), k + sz <= dim, "block at {k}: ({re}, {im}), dim {dim}");
        }
        dim
    }

    #[test]
    fn random_matrices_several_selections() {
        let mut next = lcg(11);
        let mut moved = 0;
        for n in [2usize, 3, 4, 5, 7, 10, 16, 25, 40] {
            let a = Mat::from_fn(n, n, |_, _| next());
            moved += check_reorder(&a, |re, _| re < 0.0);
            moved += check_reorder(&a, |_, im| im != 0.0);
            moved += check_reorder(&a, |_, im| im == 0.0);
            moved += check_reorder(&a, |re, im| re.hypot(im) > 1.0);
            moved += check_reorder(&a, |re, im| re > 0.3 || im > 1.5);
        }
        assert!(moved > 300, "{moved}");
    }

    #[test]
    fn random_quasi_triangular() {
        // Prescribed blocks: 1x1 diagonal entries and standard 2x2 blocks
        // (a, b; c, a) with b c < 0, random above; reordered twice.
        let mut next = lcg(3);
        for n in [2usize, 3, 6, 9, 20, 33, 40] {
            let mut a = Mat::<f64>::zeros(n, n);
            let mut k = 0;
            while k < n {
                if k + 1 < n && next() > 0.0 {
                    let re = 2.0 * next();
                    a[(k, k)] = re;
                    a[(k + 1, k + 1)] = re;
                    a[(k, k + 1)] = 0.5 + next().abs();
                    a[(k + 1, k)] = -(0.5 + next().abs());
                    k += 2;
                } else {
                    a[(k, k)] = 2.0 * next();
                    k += 1;
                }
            }
            for j in 0..n {
                for i in 0..j {
                    if a[(i, j)] == 0.0 && !(i + 1 == j && a[(j, i)] != 0.0) {
                        a[(i, j)] = next();
                    }
                }
            }
            let before = all_eigenvalues(a.as_ref());
            let mut t = a.clone();
            let mut u = Mat::<f64>::identity(n, n);
            let dim = reorder(t.as_mut(), u.as_mut(), |re, _| re > 0.0).unwrap();
            check_schur(&a, &t, &u);
            assert_same_spectrum(all_eigenvalues(t.as_ref()), before.clone(), 1e-13);
            let dim2 = reorder(t.as_mut(), u.as_mut(), |re, _| re <= 0.0).unwrap();
            assert_eq!(dim + dim2, n);
            check_schur(&a, &t, &u);
            assert_same_spectrum(all_eigenvalues(t.as_ref()), before, 1e-13);
        }
    }

    /// Swaps the blocks of `t0` (sizes `p`, `q` at 0) and checks the
    /// result; returns the swapped form.
    fn check_swap(t0: Mat<f64>, p: usize, q: usize) -> Mat<f64> {
        let n = t0.nrows();
        let mut t = t0.clone();
        let mut u = Mat::<f64>::identity(n, n);
        swap_adjacent(t.as_mut(), u.as_mut(), 0, p, q).unwrap();
        check_schur(&t0, &t, &u);
        let ev0 = block_eigenvalues(t0.as_ref());
        let ev = block_eigenvalues(t.as_ref());
        assert_eq!(ev.len(), 2);
        assert_eq!(ev[0].0, (0, q));
        assert_eq!(ev[1].0, (q, p));
        for (new, old) in [(ev[0].1, ev0[1].1), (ev[1].1, ev0[0].1)] {
            assert!(
                (new.0 - old.0).hypot(new.1 - old.1) < 1e-14 * t0.norm_l2(),
                "{new:?} vs {old:?}"
            );
        }
        t
    }

    #[test]
    fn explicit_swaps_of_all_block_sizes() {
        let t = check_swap(faer::mat![[1.0, 2.0], [0.0, -3.0]], 1, 1);
        assert_eq!((t[(0, 0)], t[(1, 1)], t[(0, 1)]), (-3.0, 1.0, 2.0));
        // 1x1 then 2 +- 2i.
        check_swap(faer::mat![[1.0, 2.0, 3.0], [0.0, 2.0, 4.0], [0.0, -1.0, 2.0]], 1, 2);
        // -1 +- 0.5i then 1x1.
        check_swap(faer::mat![[-1.0, 0.5, 3.0], [-0.5, -1.0, 4.0], [0.0, 0.0, 5.0]], 2, 1);
        // 0.5 +- 1.41i then -2 +- 1.73i.
        check_swap(
            faer::mat![
                [0.5, 1.0, 0.3, -2.0],
                [-2.0, 0.5, 1.2, 0.7],
                [0.0, 0.0, -2.0, 3.0],
                [0.0, 0.0, -1.0, -2.0]
            ],
            2,
            2,
        );
        // Inside a larger matrix at j = 2, with rows above and columns to
        // the right to update.
        let mut next = lcg(5);
        let n = 7;
        let mut a = Mat::from_fn(n, n, |i, j| if i <= j { next() } else { 0.0 });
        a[(2, 2)] = 0.4;
        a[(3, 3)] = 0.4;
        a[(2, 3)] = 1.5;
        a[(3, 2)] = -0.25;
        a[(4, 4)] = -0.7;
        a[(5, 5)] = -0.7;
        a[(4, 5)] = 0.6;
        a[(5, 4)] = -3.0;
        let mut t = a.clone();
        let mut u = Mat::<f64>::identity(n, n);
        swap_adjacent(t.as_mut(), u.as_mut(), 2, 2, 2).unwrap();
        check_schur(&a, &t, &u);
        assert_eq!(t[(2, 2)], t[(3, 3)]);
        assert!((t[(2, 2)] + 0.7).abs() < 1e-14 && (t[(4, 4)] - 0.4).abs() < 1e-14);
        assert_eq!(t[(6, 6)], a[(6, 6)]);
    }

    #[test]
    fn nearly_equal_eigenvalues() {
        // 1x1 pair 1e-13 apart, and two complex pairs 1e-9 apart: the
        // swaps are accepted and backward stable.
        let t = check_swap(faer::mat![[1.0, 3.0], [0.0, 1.0 + 1e-13]], 1, 1);
        assert_eq!(t[(0, 0)], 1.0 + 1e-13);
        check_swap(
            faer::mat![
                [1.0, 2.0, 0.3, -0.2],
                [-0.5, 1.0, 0.4, 0.1],
                [0.0, 0.0, 1.0 + 1e-9, 2.0],
                [0.0, 0.0, -0.5, 1.0 + 1e-9]
            ],
            2,
            2,
        );
        // A random matrix with a 6-fold eigenvalue pair structure: every
        // real eigenvalue moved to the top.
        let n = 12;
        let mut next = lcg(9);
        let mut t0 = Mat::from_fn(n, n, |i, j| if i < j { next() } else { 0.0 });
        for k in 0..n {
            t0[(k, k)] = if k % 2 == 0 { 0.5 } else { 0.5 + 1e-12 * k as f64 };
        }
        let mut t = t0.clone();
        let mut u = Mat::<f64>::identity(n, n);
        let dim = reorder(t.as_mut(), u.as_mut(), |re, _| re > 0.5).unwrap();
        assert_eq!(dim, n / 2);
        check_schur(&t0, &t, &u);
        assert!((0..dim).all(|k| t[(k, k)] > 0.5) && (dim..n).all(|k| t[(k, k)] == 0.5));
    }

    #[test]
    fn ill_conditioned_swap_is_rejected() {
        // 0.3 +- 1e-150 i next to 0.3 with a coupling of 1e300: the
        // Sylvester solution X ~ 1e300 / sep overflows; the swap is refused
        // and T, U are left as they were.
        let mut next = lcg(13);
        let n = 6;
        let mut a = Mat::from_fn(n, n, |i, j| if i <= j { next() } else { 0.0 });
        a[(0, 0)] = -1.0;
        a[(1, 1)] = 0.3;
        a[(2, 2)] = 0.3;
        a[(1, 2)] = 1.0;
        a[(2, 1)] = -1e-300;
        a[(1, 3)] = 1e300;
        a[(2, 3)] = -1e300;
        a[(3, 3)] = 0.3;
        let mut t = a.clone();
        let mut u = Mat::<f64>::identity(n, n);
        assert_eq!(
            swap_adjacent(t.as_mut(), u.as_mut(), 1, 2, 1),
            Err(LinalgError::SwapFailed { position: 1 })
        );
        assert_eq!(t, a);
        assert_eq!(u, Mat::<f64>::identity(n, n));
        // reorder stops at the same swap: the 1x1 block 0.3 at row 3 cannot
        // pass the pair, T and U are still a Schur form of the input.
        let err = reorder(t.as_mut(), u.as_mut(), |re, im| re == 0.3 && im == 0.0);
        assert_eq!(err, Err(LinalgError::SwapFailed { position: 1 }));
        assert!(is_finite(t.as_ref()) && is_finite(u.as_ref()));
        assert_eq!(t, a);
        // Non-finite input is refused before any swap.
        let mut bad = a.clone();
        bad[(0, 4)] = f64::NAN;
        assert_eq!(
            reorder(bad.as_mut(), u.as_mut(), |_, _| true),
            Err(LinalgError::from(crate::error::ArgumentError::non_finite("t")))
        );
    }

    #[test]
    fn nearly_real_pair_splits_on_the_way_up() {
        // 0.5 +- 1e-10 i (a nearly defective pair, eigenvalue condition
        // ~1e8) moved past six 1x1 blocks: rounding in the swaps makes its
        // eigenvalues real, the block splits (the two-1x1 branch of the
        // move) and both halves still arrive on top, backward stably.
        let mut next = lcg(21);
        let n = 8;
        let mut a = Mat::from_fn(n, n, |i, j| if i < j { next() } else { 0.0 });
        for k in 0..6 {
            a[(k, k)] = -1.0 - k as f64;
        }
        a[(6, 6)] = 0.5;
        a[(7, 7)] = 0.5;
        a[(6, 7)] = 1.0;
        a[(7, 6)] = -1e-20;
        let mut t = a.clone();
        let mut u = Mat::<f64>::identity(n, n);
        assert_eq!(reorder(t.as_mut(), u.as_mut(), |re, _| re > 0.0), Ok(2));
        check_schur(&a, &t, &u);
        assert_eq!(t[(1, 0)], 0.0, "the pair split into two 1x1 blocks");
        for k in 0..2 {
            assert!((t[(k, k)] - 0.5).abs() < 1e-7, "{}", t[(k, k)]);
        }
        assert!((t[(0, 0)] + t[(1, 1)] - 1.0).abs() < 1e-14);
        for k in 2..n {
            assert_eq!(t[(k, k)], -1.0 - (k - 2) as f64);
        }
    }
}
