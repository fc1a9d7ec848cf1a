//! `const` conversions from the row-major matrices users write to the
//! column storage of the [kernels](crate::kernel).

use super::Float;

/// The columns of an (R, C) row-major matrix: `out[j][i] = m[i][j]`.
pub(crate) const fn columns<T: Float, const R: usize, const C: usize>(m: &[[T; C]; R]) -> [[T; R]; C] {
    let mut out = [[T::ZERO; R]; C];
    let mut i = 0;
    while i < R {
        let mut j = 0;
        while j < C {
            out[j][i] = m[i][j];
            j += 1;
        }
        i += 1;
    }
    out
}

/// The columns of a (2 NM, C) matrix whose rows are split by state half
/// (`m[h][r]` is row h NM + r): `out[j][h][r] = m[h][r][j]`.
pub(crate) const fn state_row_columns<T: Float, const NM: usize, const C: usize>(
    m: &[[[T; C]; NM]; 2],
) -> [[[T; NM]; 2]; C] {
    let mut out = [[[T::ZERO; NM]; 2]; C];
    let mut h = 0;
    while h < 2 {
        let mut r = 0;
        while r < NM {
            let mut j = 0;
            while j < C {
                out[j][h][r] = m[h][r][j];
                j += 1;
            }
            r += 1;
        }
        h += 1;
    }
    out
}

/// The columns of an (R, 2 NM) matrix whose columns are split by state
/// half (`m[i][h][r]` is column h NM + r): `out[h][r][i] = m[i][h][r]`.
pub(crate) const fn state_col_columns<T: Float, const R: usize, const NM: usize>(
    m: &[[[T; NM]; 2]; R],
) -> [[[T; R]; NM]; 2] {
    let mut out = [[[T::ZERO; R]; NM]; 2];
    let mut i = 0;
    while i < R {
        let mut h = 0;
        while h < 2 {
            let mut r = 0;
            while r < NM {
                out[h][r][i] = m[i][h][r];
                r += 1;
            }
            h += 1;
        }
        i += 1;
    }
    out
}
