//! The Moore-Penrose pseudo-inverse (numpy's `pinv`), by faer's thin SVD.

use super::LinalgError;
use faer::Mat;

/// The pseudo-inverse of the `m x n` matrix `a` (`n x m`) and the rank used,
/// with the usual rank tolerance `max(m, n) eps s_max` (numpy's and faer's
/// default): singular values at or below it count as zero.
pub fn pinv(a: &Mat<f64>) -> Result<(Mat<f64>, usize), LinalgError> {
    let svd = a.thin_svd().map_err(|_| LinalgError::SvdNoConvergence)?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).fold(0.0f64, |m, i| m.max(s[i].abs()));
    let tol = a.nrows().max(a.ncols()) as f64 * f64::EPSILON * smax;
    let rank = (0..s.nrows()).filter(|&i| s[i].abs() > tol).count();
    Ok((svd.pseudoinverse(), rank))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rank-1 3x2 matrix u v^T has the pseudo-inverse v u^T / (|u|^2 |v|^2).
    #[test]
    fn rank_one_matches_the_closed_form() {
        let (u, v) = ([1.0, 2.0, -2.0], [3.0, 4.0]);
        let a = Mat::from_fn(3, 2, |i, j| u[i] * v[j]);
        let (p, rank) = pinv(&a).unwrap();
        assert_eq!(rank, 1);
        let d = 9.0 * 25.0;
        for i in 0..2 {
            for j in 0..3 {
                assert!((p[(i, j)] - v[i] * u[j] / d).abs() < 1e-15, "{i},{j}");
            }
        }
    }

    /// A square invertible matrix: the pseudo-inverse is the inverse.
    #[test]
    fn full_rank_square_is_the_inverse() {
        let a = Mat::from_fn(2, 2, |i, j| [[2.0, 1.0], [1.0, 3.0]][i][j]);
        let (p, rank) = pinv(&a).unwrap();
        assert_eq!(rank, 2);
        let inv = [[0.6, -0.2], [-0.2, 0.4]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((p[(i, j)] - inv[i][j]).abs() < 1e-15);
            }
        }
    }
}
