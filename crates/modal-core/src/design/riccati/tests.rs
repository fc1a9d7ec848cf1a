use super::*;
use crate::error::ArgumentError;
use crate::linalg::{symmetrize, LinalgError};
use faer::linalg::solvers::DenseSolveCore;
use faer::mat;
use faer::Mat;

fn settings(method: CareMethod) -> RiccatiSettings {
    RiccatiSettings {
        method,
        ..RiccatiSettings::default()
    }
}

#[test]
fn scalar_care_and_dare_closed_forms() {
    // 2 a x - b^2 x^2 / r + q = 0 -> x = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
    let (a, b, q, r) = (0.5f64, 2.0f64, 3.0f64, 0.7f64);
    let exact = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
    for method in [CareMethod::Schur, CareMethod::EigenNewton, CareMethod::Doubling] {
        let sol = care_with(
            mat![[a]].as_ref(),
            mat![[b]].as_ref(),
            mat![[q]].as_ref(),
            mat![[r]].as_ref(),
            None,
            &settings(method),
        )
        .unwrap();
        assert!((sol.x[(0, 0)] - exact).abs() < 1e-14 * exact, "{method:?}");
        assert!((sol.gain[(0, 0)] - b * exact / r).abs() < 1e-13 * exact);
        assert!(sol.closed_loop_eigs[0].re < 0.0);
    }
    // a = 2, b = q = r = 1: x^2 - 4x - 1 = 0 -> x = 2 + sqrt(5).
    let sol = dare(
        mat![[2.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        None,
    )
    .unwrap();
    assert!((sol.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-14 * 4.3);
    assert!(sol.closed_loop_eigs[0].norm() < 1.0);
}

/// Deterministic pseudo-random numbers in [-1, 1) (64-bit LCG).
fn rand_mat(rows: usize, cols: usize, seed: u64) -> Mat<f64> {
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    Mat::from_fn(rows, cols, |_, _| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    })
}

/// `(A, B, Q, R, S)`.
type System = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

fn random_system(n: usize, m: usize) -> System {
    let a = rand_mat(n, n, 1);
    let b = rand_mat(n, m, 2);
    let c = Mat::from_fn(n, n, |i, j| ((i + 2 * j) as f64 * 0.3).sin());
    let q = c.transpose() * &c + Mat::<f64>::identity(n, n);
    let r = Mat::from_fn(m, m, |i, j| if i == j { 2.0 } else { 0.3 });
    let s = Mat::from_fn(n, m, |i, j| 0.05 * ((i * 5 + j) as f64).sin());
    (a, b, q, r, s)
}

#[test]
fn cross_term_matches_transformed_problem() {
    // With S, the CARE equals the one with A~ = A - B R^-1 S^T,
    // Q~ = Q - S R^-1 S^T and no cross term (independent identity).
    let (a, b, q, r, s) = random_system(12, 3);
    let sol = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), Some(s.as_ref())).unwrap();
    let rinv = r.partial_piv_lu().inverse();
    let at = &a - &b * &rinv * s.transpose();
    let qt = &q - &s * &rinv * s.transpose();
    let qt = symmetrize(qt.as_ref());
    let sol2 = care(at.as_ref(), b.as_ref(), qt.as_ref(), r.as_ref(), None).unwrap();
    assert!((&sol.x - &sol2.x).norm_l2() < 1e-12 * sol.x.norm_l2());
    assert!(sol.residual < 1e-14, "{}", sol.residual);
    let sol3 = care_with(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(s.as_ref()),
        &settings(CareMethod::EigenNewton),
    )
    .unwrap();
    assert!((&sol.x - &sol3.x).norm_l2() < 1e-12 * sol.x.norm_l2());
}

#[test]
fn dare_random_residual_and_stability() {
    let (a, b, q, r, s) = random_system(15, 2);
    let a = a * faer::Scale(0.4);
    let sol = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), Some(s.as_ref())).unwrap();
    // Independent residual.
    let x = &sol.x;
    let rr = &r + b.transpose() * x * &b;
    let nt = b.transpose() * x * &a + s.transpose();
    let k = rr.partial_piv_lu().inverse() * &nt;
    let res = a.transpose() * x * &a - x - nt.transpose() * &k + &q;
    assert!(res.norm_l2() < 1e-13 * (q.norm_l2() + x.norm_l2()), "{}", res.norm_l2());
    let ac = &a - &b * &k;
    for l in ac.eigenvalues().unwrap() {
        assert!(l.norm() < 1.0);
    }
    assert!((&k - &sol.gain).norm_l2() < 1e-12 * k.norm_l2());
}

#[test]
fn invalid_input_is_a_typed_error() {
    let a = Mat::<f64>::identity(3, 3);
    let b = Mat::<f64>::ones(3, 1);
    let q = Mat::<f64>::identity(3, 3);
    let r = Mat::<f64>::identity(1, 1);
    let e = care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(&e, RiccatiError::Linalg(LinalgError::Argument(ArgumentError::Shape { arg, .. })) if arg == "r"),
        "{e}"
    );
    let e = care(
        a.as_ref(),
        Mat::<f64>::ones(2, 1).as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(&e, RiccatiError::Linalg(LinalgError::Argument(ArgumentError::Shape { arg, .. })) if arg == "b"),
        "{e}"
    );
    let e = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(Mat::<f64>::ones(2, 1).as_ref()),
    )
    .unwrap_err();
    assert!(
        matches!(&e, RiccatiError::Linalg(LinalgError::Argument(ArgumentError::Shape { arg, .. })) if arg == "s"),
        "{e}"
    );
    let mut qn = q.clone();
    qn[(1, 2)] = f64::NAN;
    let e = care(a.as_ref(), b.as_ref(), qn.as_ref(), r.as_ref(), None).unwrap_err();
    assert!(e == RiccatiError::Linalg(ArgumentError::non_finite("q").into()), "{e}");
    let mut qs = q.clone();
    qs[(0, 2)] = 0.5;
    let e = care(a.as_ref(), b.as_ref(), qs.as_ref(), r.as_ref(), None).unwrap_err();
    assert!(
        e == RiccatiError::Linalg(ArgumentError::not_symmetric("q").into()),
        "{e}"
    );
    let e = care(a.as_ref(), b.as_ref(), q.as_ref(), mat![[-1.0]].as_ref(), None).unwrap_err();
    assert!(matches!(e, RiccatiError::NotPositiveDefinite { arg: "r" }), "{e}");
    // R = 0 is accepted by the DARE (the extended pencil needs only
    // R + B'XB > 0); A = I has three unit-circle modes one input cannot all move.
    let e = dare(a.as_ref(), b.as_ref(), q.as_ref(), mat![[0.0]].as_ref(), None).unwrap_err();
    assert!(matches!(e, RiccatiError::EigenvaluesOnBoundary { .. }), "{e}");
}

#[test]
fn no_stabilising_solution_is_a_typed_error() {
    // Unstable mode 1 not reachable from B: (A, B) not stabilisable.
    let a = mat![[1.0, 0.0], [0.0, -1.0]];
    let b = mat![[0.0], [1.0]];
    let q = Mat::<f64>::identity(2, 2);
    let r = mat![[1.0]];
    for method in [CareMethod::Schur, CareMethod::EigenNewton, CareMethod::Doubling] {
        let e = care_with(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &settings(method)).unwrap_err();
        assert!(
            matches!(
                e,
                RiccatiError::NotStabilizable { .. }
                    | RiccatiError::NoStabilizingSolution { .. }
                    | RiccatiError::EigenvaluesOnBoundary { .. }
                    | RiccatiError::NotStabilizing { .. }
                    | RiccatiError::DoublingBreakdown { .. }
            ),
            "{method:?}: {e}"
        );
    }
    // Undamped unobservable oscillator: Hamiltonian eigenvalues +-i.
    let a = mat![[0.0, 1.0], [-1.0, 0.0]];
    let q = Mat::<f64>::zeros(2, 2);
    for method in [CareMethod::Schur, CareMethod::EigenNewton, CareMethod::Doubling] {
        let e = care_with(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &settings(method));
        // Q = 0: X = 0 is the unique PSD solution but A - B K = A is not
        // stable; it must not be returned as stabilising.
        assert!(e.is_err(), "{method:?}: {e:?}");
    }
    // Discrete: eigenvalue on the unit circle, not reachable.
    let a = mat![[1.0, 0.0], [0.0, 0.5]];
    let e = dare(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
        r.as_ref(),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            RiccatiError::NotStabilizable { .. }
                | RiccatiError::NoStabilizingSolution { .. }
                | RiccatiError::EigenvaluesOnBoundary { .. }
        ),
        "{e}"
    );
}
