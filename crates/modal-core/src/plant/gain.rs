//! State-feedback gains over mode lists.

use faer::Mat;

/// A gain `k` (n_actuators, 2 m_c) over the controlled modes `controlled`
/// spread onto the state of an observer on `state_modes` (which must hold
/// every controlled mode): zeros on the observed but uncontrolled modes.
/// `None` when a controlled mode is not observed or `k` has the wrong width.
pub fn widen_gain(k: &Mat<f64>, controlled: &[u32], state_modes: &[u32]) -> Option<Mat<f64>> {
    let (mc, mo) = (controlled.len(), state_modes.len());
    if k.ncols() != 2 * mc {
        return None;
    }
    let mut out = Mat::zeros(k.nrows(), 2 * mo);
    for (jc, m) in controlled.iter().enumerate() {
        let jo = state_modes.iter().position(|x| x == m)?;
        for i in 0..k.nrows() {
            out[(i, jo)] = k[(i, jc)];
            out[(i, mo + jo)] = k[(i, mc + jc)];
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spreads_columns_by_mode_and_refuses_what_does_not_fit() {
        // K over modes [3, 1]: [eta_3 eta_1 vel_3 vel_1] = [1 2 3 4].
        let k = Mat::from_fn(1, 4, |_, j| (j + 1) as f64);
        let w = widen_gain(&k, &[3, 1], &[1, 2, 3]).unwrap();
        let want = [2.0, 0.0, 1.0, 4.0, 0.0, 3.0];
        assert_eq!((0..6).map(|j| w[(0, j)]).collect::<Vec<_>>(), want);
        assert!(widen_gain(&k, &[3, 1], &[1, 2]).is_none(), "mode 3 not observed");
        assert!(widen_gain(&k, &[3], &[1, 2, 3]).is_none(), "K too wide");
    }
}
