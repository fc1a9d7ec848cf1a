//! Integration tests of pole placement, observer placement and the
//! controllability analysis.

use faer::{c64, mat, Mat, MatRef};
use modal_core::analysis::kalman::{
    ctrb, kalman_rank, obsv, pbh_controllable_modes, pbh_observable_modes, AnalysisError,
};
use modal_core::design::place::{
    place, place_observer, place_observer_with, place_with, PlaceError, PlaceOptions, PlaceResult,
};
use modal_core::error::ArgumentError;
use std::f64::consts::PI;

mod common;
use common::rng::Lcg;

fn c(re: f64, im: f64) -> c64 {
    c64::new(re, im)
}

fn real(poles: &[f64]) -> Vec<c64> {
    poles.iter().map(|&p| c(p, 0.0)).collect()
}

/// Random systems from the shared test LCG (Knuth's MMIX constants,
/// uniform in [-1, 1)): the same streams as this file's former own copy.
trait RandomSystem {
    fn mat(&mut self, rows: usize, cols: usize) -> Mat<f64>;
    /// `n` stable poles, about half of them in complex pairs.
    fn poles(&mut self, n: usize) -> Vec<c64>;
}

impl RandomSystem for Lcg {
    fn mat(&mut self, rows: usize, cols: usize) -> Mat<f64> {
        Mat::from_fn(rows, cols, |_, _| self.symmetric())
    }
    fn poles(&mut self, n: usize) -> Vec<c64> {
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let re = -0.5 - 2.5 * (self.symmetric() + 1.0) / 2.0;
            if n - out.len() >= 2 && self.symmetric() > 0.0 {
                let im = 0.5 + 2.5 * (self.symmetric() + 1.0) / 2.0;
                out.push(c(re, im));
                out.push(c(re, -im));
            } else {
                out.push(c(re, 0.0));
            }
        }
        out
    }
}

/// Independent check: eigenvalues of `closed` (faer, no balancing) matched to
/// `poles`, largest relative error.
fn independent_error(closed: MatRef<'_, f64>, poles: &[c64]) -> f64 {
    let mut eig = closed.eigenvalues().unwrap();
    let mut worst: f64 = 0.0;
    for p in poles {
        let (idx, dist) = eig
            .iter()
            .enumerate()
            .map(|(i, e)| (i, (e - p).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        eig.remove(idx);
        worst = worst.max(dist / p.norm());
    }
    worst
}

fn check_result(a: MatRef<'_, f64>, b: MatRef<'_, f64>, poles: &[c64], r: &PlaceResult, tol: f64) {
    assert_eq!(r.k.nrows(), b.ncols());
    assert_eq!(r.k.ncols(), a.nrows());
    assert_eq!(r.achieved_poles.len(), poles.len());
    for (ach, req) in r.achieved_poles.iter().zip(poles) {
        assert!((ach - req).norm() <= tol * req.norm(), "{ach} vs {req}");
    }
    assert!(r.max_rel_error <= tol, "max_rel_error {}", r.max_rel_error);
    // Unbalanced eigen-solve of the closed loop: less accurate than the
    // balanced one used by `place`, allow a factor 10 (see the beam tests).
    let closed = a - b * &r.k;
    let e = independent_error(closed.as_ref(), poles);
    assert!(
        e <= 10.0 * tol,
        "independent error {e}, reported {:.2e}, cond {:.2e}",
        r.max_rel_error,
        r.eigvec_cond
    );
}

// ---------------------------------------------------------------- closed forms

#[test]
fn companion_2x2_real_poles_closed_form() {
    // s^2 + 3 s + 2 -> (s + 5)(s + 6) = s^2 + 11 s + 30: K = [30 - 2, 11 - 3].
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let poles = real(&[-5.0, -6.0]);
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    assert!((r.k[(0, 0)] - 28.0).abs() < 1e-12, "{:?}", r.k);
    assert!((r.k[(0, 1)] - 8.0).abs() < 1e-12, "{:?}", r.k);
    assert_eq!(r.iterations, 0);
    assert_eq!(r.rel_change, 0.0);
    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-14);
}

#[test]
fn companion_2x2_complex_poles_closed_form() {
    // (s + 1 - 2i)(s + 1 + 2i) = s^2 + 2 s + 5: K = [5 - 2, 2 - 3].
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let poles = [c(-1.0, 2.0), c(-1.0, -2.0)];
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    assert!((r.k[(0, 0)] - 3.0).abs() < 1e-12, "{:?}", r.k);
    assert!((r.k[(0, 1)] + 1.0).abs() < 1e-12, "{:?}", r.k);
    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-14);
}

#[test]
fn companion_2x2_open_loop_poles_give_zero_gain() {
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let r = place(a.as_ref(), b.as_ref(), &real(&[-1.0, -2.0])).unwrap();
    assert!(r.k.norm_l2() < 1e-13, "{:?}", r.k);
}

#[test]
fn double_integrator_closed_form() {
    // x'' = u: K = [w^2, 2 zeta w] for poles -zeta w +- i w sqrt(1 - zeta^2).
    let (w, zeta) = (10.0_f64, 0.3_f64);
    let a = mat![[0.0, 1.0], [0.0, 0.0]];
    let b = mat![[0.0], [1.0]];
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let poles = [c(-zeta * w, wd), c(-zeta * w, -wd)];
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    assert!((r.k[(0, 0)] - w * w).abs() < 1e-12 * w * w, "{:?}", r.k);
    assert!((r.k[(0, 1)] - 2.0 * zeta * w).abs() < 1e-12 * w, "{:?}", r.k);
}

#[test]
fn observer_companion_closed_form() {
    // A - L C = [[-l1, 1], [-2 - l2, -3]]: s^2 + (3 + l1) s + (3 l1 + 2 + l2).
    // Poles -5, -6: l1 = 8, l2 = 4.
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let cm = mat![[1.0, 0.0]];
    let poles = real(&[-5.0, -6.0]);
    let r = place_observer(a.as_ref(), cm.as_ref(), &poles).unwrap();
    assert_eq!((r.k.nrows(), r.k.ncols()), (2, 1));
    assert!((r.k[(0, 0)] - 8.0).abs() < 1e-12, "{:?}", r.k);
    assert!((r.k[(1, 0)] - 4.0).abs() < 1e-12, "{:?}", r.k);
    let closed = &a - &r.k * &cm;
    assert!(independent_error(closed.as_ref(), &poles) < 1e-14);
}

// --------------------------------------------------------------- random systems

#[test]
fn random_single_input() {
    // Single-input placement is intrinsically ill-conditioned as n grows (the
    // eigenvector matrix is unique): every case must be either accurate or
    // refused because cond(X) is large, never a wrong gain.
    let mut rng = Lcg(0x5eed_0001);
    let mut worst: f64 = 0.0;
    let (mut ok, mut refused) = (0, 0);
    for &n in &[1usize, 2, 3, 4, 6, 8] {
        for _ in 0..10 {
            let a = rng.mat(n, n);
            let b = rng.mat(n, 1);
            let poles = rng.poles(n);
            match place(a.as_ref(), b.as_ref(), &poles) {
                Ok(r) => {
                    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-6);
                    worst = worst.max(r.max_rel_error);
                    ok += 1;
                }
                Err(PlaceError::Inaccurate {
                    eigvec_cond,
                    max_rel_error,
                    ..
                }) => {
                    assert!(n >= 6 && eigvec_cond > 1e6, "n = {n}, cond {eigvec_cond:.2e}");
                    assert!(max_rel_error > 1e-6);
                    refused += 1;
                }
                Err(e) => panic!("unexpected {e}"),
            }
        }
    }
    eprintln!("random single input, n <= 8: {ok} placed (worst max_rel_error {worst:.2e}), {refused} refused");
    assert!(refused <= 3);
}

#[test]
fn random_multi_input() {
    let mut rng = Lcg(0x5eed_0002);
    let mut worst: f64 = 0.0;
    let mut worst_cond: f64 = 0.0;
    for &(n, m) in &[(3usize, 2usize), (4, 2), (6, 2), (6, 3), (10, 2), (10, 4), (16, 3)] {
        for _ in 0..5 {
            let a = rng.mat(n, n);
            let b = rng.mat(n, m);
            let poles = rng.poles(n);
            let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
            check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-8);
            worst = worst.max(r.max_rel_error);
            worst_cond = worst_cond.max(r.eigvec_cond);
        }
    }
    eprintln!("random multi input, n <= 16: worst max_rel_error {worst:.2e}, worst cond(X) {worst_cond:.2e}");
}

#[test]
fn knv_improves_conditioning_over_initial_guess() {
    // With no sweeps the greedy start is used as is; sweeps may only improve
    // the eigenvector conditioning on average.
    let mut rng = Lcg(0x5eed_0003);
    let no_sweeps = PlaceOptions {
        max_iter: 0,
        ..PlaceOptions::default()
    };
    let (mut sum_start, mut sum_knv) = (0.0, 0.0);
    for _ in 0..10 {
        let a = rng.mat(8, 8);
        let b = rng.mat(8, 3);
        let poles = rng.poles(8);
        let start = place_with(a.as_ref(), b.as_ref(), &poles, &no_sweeps).unwrap();
        let knv = place(a.as_ref(), b.as_ref(), &poles).unwrap();
        assert_eq!(start.iterations, 0);
        assert!(knv.iterations >= 1);
        // The sweeps stop on the change of |det X| (SciPy's rtol) or at max_iter.
        let defaults = PlaceOptions::default();
        assert!(
            knv.rel_change <= defaults.tol || knv.iterations == defaults.max_iter,
            "{} after {} sweeps",
            knv.rel_change,
            knv.iterations
        );
        let capped = place_with(
            a.as_ref(),
            b.as_ref(),
            &poles,
            &PlaceOptions {
                max_iter: 1,
                tol: 0.0,
                ..PlaceOptions::default()
            },
        )
        .unwrap();
        assert_eq!(capped.iterations, 1);
        assert!(capped.rel_change > 0.0);
        sum_start += start.eigvec_cond.log10();
        sum_knv += knv.eigvec_cond.log10();
    }
    eprintln!(
        "mean log10 cond(X): greedy start {:.2}, after KNV0 {:.2}",
        sum_start / 10.0,
        sum_knv / 10.0
    );
    assert!(sum_knv <= sum_start + 1e-9);
}

#[test]
fn full_rank_input_gives_orthonormal_eigenvectors() {
    // B = I: the optimum is a unitary X (cond 1), also with complex pairs.
    let mut rng = Lcg(0x5eed_0004);
    let a = rng.mat(4, 4);
    let b = Mat::<f64>::identity(4, 4);
    for poles in [
        real(&[-1.0, -2.0, -3.0, -4.0]),
        vec![c(-1.0, 1.0), c(-1.0, -1.0), c(-2.0, 3.0), c(-2.0, -3.0)],
    ] {
        let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
        check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-12);
        assert!(r.eigvec_cond < 1.0 + 1e-8, "cond {}", r.eigvec_cond);
    }
}

// ------------------------------------------------------ complex, repeated poles

#[test]
fn repeated_poles_up_to_rank_b() {
    let mut rng = Lcg(0x5eed_0005);
    let a = rng.mat(6, 6);
    let b = rng.mat(6, 3);
    // A real pole three times, a complex pair twice, one simple real pole.
    let poles = vec![
        c(-2.0, 0.0),
        c(-2.0, 0.0),
        c(-2.0, 0.0),
        c(-1.0, 1.5),
        c(-1.0, -1.5),
        c(-3.0, 0.0),
    ];
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-8);
    let pair_twice = vec![
        c(-1.0, 1.5),
        c(-1.0, -1.5),
        c(-1.0, 1.5),
        c(-1.0, -1.5),
        c(-0.5, 0.0),
        c(-0.5, 0.0),
    ];
    let r = place(a.as_ref(), b.as_ref(), &pair_twice).unwrap();
    check_result(a.as_ref(), b.as_ref(), &pair_twice, &r, 1e-8);
    // Two inputs: every pole may be repeated twice.
    let b2 = rng.mat(6, 2);
    let twice = real(&[-1.0, -1.0, -2.0, -2.0, -3.0, -3.0]);
    let r = place(a.as_ref(), b2.as_ref(), &twice).unwrap();
    check_result(a.as_ref(), b2.as_ref(), &twice, &r, 1e-8);
}

#[test]
fn all_complex_poles_multi_input() {
    let mut rng = Lcg(0x5eed_0006);
    let a = rng.mat(8, 8);
    let b = rng.mat(8, 2);
    let poles: Vec<c64> = (1..=4)
        .flat_map(|k| {
            let k = k as f64;
            [c(-0.2 * k, 2.0 * k), c(-0.2 * k, -2.0 * k)]
        })
        .collect();
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-10);
}

#[test]
fn poles_equal_to_open_loop_eigenvalues() {
    // Placing at eigenvalues of A (subspaces through the open-loop
    // eigenvectors) must work too.
    let a = mat![[-1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -3.0]];
    let b = mat![[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let poles = real(&[-1.0, -2.0, -5.0]);
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-12);
}

#[test]
fn rank_deficient_b() {
    // Two identical input columns: rank(B) = 1, a minimum-norm gain is used.
    let mut rng = Lcg(0x5eed_0007);
    let a = rng.mat(4, 4);
    let col = rng.mat(4, 1);
    let b = Mat::from_fn(4, 2, |i, _| col[(i, 0)]);
    let poles = real(&[-1.0, -2.0, -3.0, -4.0]);
    let r = place(a.as_ref(), b.as_ref(), &poles).unwrap();
    check_result(a.as_ref(), b.as_ref(), &poles, &r, 1e-9);
    // Minimum norm: both inputs get the same gain row.
    for j in 0..4 {
        assert!((r.k[(0, j)] - r.k[(1, j)]).abs() < 1e-9 * r.k.norm_l2());
    }
    let repeated = real(&[-1.0, -1.0, -3.0, -4.0]);
    assert!(matches!(
        place(a.as_ref(), b.as_ref(), &repeated),
        Err(PlaceError::Multiplicity {
            multiplicity: 2,
            rank: 1,
            arg: "B",
            ..
        })
    ));
}

#[test]
fn random_observers() {
    let mut rng = Lcg(0x5eed_0008);
    for &(n, p) in &[(4usize, 1usize), (6, 2), (9, 3)] {
        let a = rng.mat(n, n);
        let cm = rng.mat(p, n);
        let poles = rng.poles(n);
        let r = place_observer(a.as_ref(), cm.as_ref(), &poles).unwrap();
        assert_eq!((r.k.nrows(), r.k.ncols()), (n, p));
        let closed = &a - &r.k * &cm;
        assert!(independent_error(closed.as_ref(), &poles) < 1e-9);
        assert!(r.max_rel_error < 1e-9);
    }
}

// ----------------------------------------------------------------- error cases

/// The argument `e` names and its message, if it is an argument error.
fn argument(e: PlaceError) -> ArgumentError {
    match e {
        PlaceError::Argument(a) => a,
        other => panic!("not an argument error: {other}"),
    }
}

/// `e` is a shape error of argument `arg` whose message holds `text`.
fn assert_shape(e: PlaceError, arg: &str, text: &str) {
    let e = argument(e);
    assert!(matches!(e, ArgumentError::Shape { .. }) && e.arg() == arg, "{e}");
    assert!(e.to_string().contains(text), "{e}");
}

#[test]
fn shape_errors_name_the_argument() {
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let poles = real(&[-1.0, -2.0]);
    let rect = Mat::<f64>::zeros(2, 3);
    assert_shape(
        place(rect.as_ref(), b.as_ref(), &poles).unwrap_err(),
        "A",
        "`A` has shape (2, 3)",
    );
    let b3 = Mat::<f64>::zeros(3, 1);
    assert_shape(place(a.as_ref(), b3.as_ref(), &poles).unwrap_err(), "B", "(3, 1)");
    let b0 = Mat::<f64>::zeros(2, 0);
    assert_shape(place(a.as_ref(), b0.as_ref(), &poles).unwrap_err(), "B", "(2, 0)");
    let empty = Mat::<f64>::zeros(0, 0);
    assert_shape(
        place(empty.as_ref(), Mat::<f64>::zeros(0, 1).as_ref(), &[]).unwrap_err(),
        "A",
        "non-empty",
    );
    assert_shape(
        place(a.as_ref(), b.as_ref(), &real(&[-1.0])).unwrap_err(),
        "poles",
        "`poles` has shape length 1, expected length 2",
    );
    let cm = mat![[1.0, 0.0, 0.0]];
    assert_shape(
        place_observer(a.as_ref(), cm.as_ref(), &poles).unwrap_err(),
        "C",
        "`C` has shape (1, 3)",
    );
}

#[test]
fn non_finite_inputs() {
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let poles = real(&[-1.0, -2.0]);
    let a_nan = mat![[0.0, 1.0], [f64::NAN, -3.0]];
    assert_eq!(
        argument(place(a_nan.as_ref(), b.as_ref(), &poles).unwrap_err()),
        ArgumentError::non_finite("A")
    );
    let b_inf = mat![[0.0], [f64::INFINITY]];
    assert_eq!(
        argument(place(a.as_ref(), b_inf.as_ref(), &poles).unwrap_err()),
        ArgumentError::non_finite("B")
    );
    assert_eq!(
        argument(place(a.as_ref(), b.as_ref(), &[c(-1.0, 0.0), c(f64::NAN, 0.0)]).unwrap_err()),
        ArgumentError::non_finite("poles")
    );
    let c_nan = mat![[f64::NEG_INFINITY, 0.0]];
    assert_eq!(
        argument(place_observer(a.as_ref(), c_nan.as_ref(), &poles).unwrap_err()),
        ArgumentError::non_finite("C")
    );
}

#[test]
fn invalid_options() {
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let poles = real(&[-1.0, -2.0]);
    let bad = PlaceOptions {
        pole_tol: 0.0,
        ..PlaceOptions::default()
    };
    let e = argument(place_with(a.as_ref(), b.as_ref(), &poles, &bad).unwrap_err());
    assert!(
        matches!(e, ArgumentError::OutOfRange { .. }) && e.arg() == "pole_tol",
        "{e}"
    );
    let bad = PlaceOptions {
        tol: f64::NAN,
        ..PlaceOptions::default()
    };
    let e = argument(place_with(a.as_ref(), b.as_ref(), &poles, &bad).unwrap_err());
    assert!(matches!(e, ArgumentError::OutOfRange { .. }) && e.arg() == "tol", "{e}");
}

#[test]
fn poles_not_closed_under_conjugation() {
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let err = place(a.as_ref(), b.as_ref(), &[c(-1.0, 1.0), c(-2.0, 0.0)]).unwrap_err();
    assert_eq!(
        err,
        PlaceError::NotConjugateClosed {
            index: 0,
            pole: c(-1.0, 1.0)
        }
    );
    let err = place(a.as_ref(), b.as_ref(), &[c(-1.0, 1.0), c(-1.0, -1.1)]).unwrap_err();
    assert!(matches!(err, PlaceError::NotConjugateClosed { index: 0, .. }));
}

#[test]
fn multiplicity_above_rank_b() {
    let a = mat![[0.0, 1.0], [-2.0, -3.0]];
    let b = mat![[0.0], [1.0]];
    let err = place(a.as_ref(), b.as_ref(), &real(&[-1.0, -1.0])).unwrap_err();
    assert_eq!(
        err,
        PlaceError::Multiplicity {
            pole: c(-1.0, 0.0),
            multiplicity: 2,
            arg: "B",
            rank: 1
        }
    );
    let cm = mat![[1.0, 0.0]];
    assert!(matches!(
        place_observer(a.as_ref(), cm.as_ref(), &real(&[-4.0, -4.0])),
        Err(PlaceError::Multiplicity { arg: "C", .. })
    ));
}

#[test]
fn uncontrollable_and_unobservable_pairs() {
    let a = mat![[-1.0, 0.0, 0.0], [0.0, -2.0, 1.0], [0.0, -1.0, -2.0]];
    let b = mat![[0.0], [1.0], [0.5]];
    let poles = real(&[-3.0, -4.0, -5.0]);
    let err = place(a.as_ref(), b.as_ref(), &poles).unwrap_err();
    match err {
        PlaceError::Uncontrollable {
            eigenvalue,
            measure,
            tol,
        } => {
            assert!((eigenvalue - c(-1.0, 0.0)).norm() < 1e-12);
            assert!(measure < 1e-15);
            assert_eq!(tol, 1e-10);
        }
        other => panic!("unexpected {other:?}"),
    }
    let cm = mat![[0.0, 1.0, 0.0]];
    assert!(matches!(
        place_observer(a.as_ref(), cm.as_ref(), &poles),
        Err(PlaceError::Unobservable { .. })
    ));
    // B = 0: nothing is controllable.
    let zero = Mat::<f64>::zeros(3, 1);
    assert!(matches!(
        place(a.as_ref(), zero.as_ref(), &poles),
        Err(PlaceError::Uncontrollable { .. })
    ));
}

#[test]
fn ill_conditioned_single_input_is_refused_not_returned() {
    // A chain of integrators driven at the end, 16 poles crowded together:
    // the single-input placement is hopelessly ill-conditioned.
    let n = 16;
    let a = Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let poles: Vec<c64> = (0..n).map(|k| c(-1.0 - 0.01 * k as f64, 0.0)).collect();
    match place(a.as_ref(), b.as_ref(), &poles) {
        Err(PlaceError::Inaccurate {
            achieved_poles,
            max_rel_error,
            pole_tol,
            requested,
            ..
        }) => {
            assert_eq!(achieved_poles.len(), n);
            assert_eq!(requested, poles);
            assert!(max_rel_error > pole_tol);
            eprintln!("clustered 16-pole chain refused: max_rel_error {max_rel_error:.2e}");
        }
        Ok(r) => {
            // Acceptable only if genuinely accurate.
            let closed = &a - &b * &r.k;
            assert!(independent_error(closed.as_ref(), &poles) <= 1e-5);
        }
        Err(e) => panic!("unexpected {e}"),
    }
}

// ------------------------------------------------------------------ analysis

#[test]
fn kalman_matrices_python_control_semantics() {
    let a = mat![[1.0, 2.0, 0.0], [0.0, 1.0, 3.0], [1.0, 0.0, -1.0]];
    let b = mat![[1.0], [0.0], [2.0]];
    let cm = mat![[0.0, 1.0, 1.0]];
    let k = ctrb(a.as_ref(), b.as_ref()).unwrap();
    let ab = &a * &b;
    let aab = &a * &ab;
    for i in 0..3 {
        assert_eq!(k[(i, 0)], b[(i, 0)]);
        assert_eq!(k[(i, 1)], ab[(i, 0)]);
        assert_eq!(k[(i, 2)], aab[(i, 0)]);
    }
    let o = obsv(a.as_ref(), cm.as_ref()).unwrap();
    let ca = &cm * &a;
    let caa = &ca * &a;
    for j in 0..3 {
        assert_eq!(o[(0, j)], cm[(0, j)]);
        assert_eq!(o[(1, j)], ca[(0, j)]);
        assert_eq!(o[(2, j)], caa[(0, j)]);
    }
    assert_eq!(kalman_rank(a.as_ref(), b.as_ref()).unwrap(), 3);
    assert!(matches!(
        obsv(a.as_ref(), b.as_ref()),
        Err(AnalysisError::Argument(ArgumentError::Shape { arg, .. })) if arg == "C"
    ));
}

// ------------------------------------------------------------ modal: the beam

/// Simply supported beam, 6 modes, zeta = 1 %, actuator at `xa`, displacement
/// sensor at `xs`. Returns `(A, B, C)`.
fn beam(xa: f64, xs: f64) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let (ei, m, l, zeta) = (583.333_f64, 2.7_f64, 1.0_f64, 0.01);
    let nm = 6;
    let w: Vec<f64> = (1..=nm)
        .map(|r| (r as f64 * PI).powi(2) * (ei / (m * l.powi(4))).sqrt())
        .collect();
    let phi = |r: usize, x: f64| (2.0 / (m * l)).sqrt() * (r as f64 * PI * x / l).sin();
    let n = 2 * nm;
    let a = Mat::from_fn(n, n, |i, j| {
        if i < nm {
            if j == i + nm {
                1.0
            } else {
                0.0
            }
        } else {
            let r = i - nm;
            if j == r {
                -w[r] * w[r]
            } else if j == i {
                -2.0 * zeta * w[r]
            } else {
                0.0
            }
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| if i < nm { 0.0 } else { phi(i - nm + 1, xa) });
    let cm = Mat::from_fn(1, n, |_, j| if j < nm { phi(j + 1, xs) } else { 0.0 });
    (a, b, cm)
}

fn plant_poles(a: MatRef<'_, f64>) -> Vec<c64> {
    a.eigenvalues().unwrap()
}

#[test]
fn beam_first_mode_is_23_hz() {
    let (a, _, _) = beam(0.5, 0.45);
    let modes = pbh_controllable_modes(a.as_ref(), beam(0.45, 0.45).1.as_ref()).unwrap();
    let f1 = modes[0].eigenvalue.norm() / (2.0 * PI);
    assert!((f1 - 23.088).abs() < 1e-3, "{f1}");
    let f6 = modes[11].eigenvalue.norm() / (2.0 * PI);
    assert!((f6 - 831.2).abs() < 0.1, "{f6}");
}

#[test]
fn beam_actuator_at_midspan_cannot_control_even_modes() {
    let (a, b, _) = beam(0.5, 0.45);
    let poles: Vec<c64> = plant_poles(a.as_ref()).iter().map(|&p| p * 2.0).collect();
    let err = place(a.as_ref(), b.as_ref(), &poles).unwrap_err();
    let PlaceError::Uncontrollable { eigenvalue, .. } = err else {
        panic!("expected Uncontrollable, got {err:?}");
    };
    // The least controllable eigenvalue is one of the even modes.
    let freq = eigenvalue.norm();
    let w1 = PI * PI * (583.333_f64 / 2.7).sqrt();
    let r = (freq / w1).sqrt().round() as usize;
    assert!(r.is_multiple_of(2), "mode {r}");
    // Per-mode PBH measure: modes 2, 4, 6 flagged, 1, 3, 5 clearly controllable.
    let modes = pbh_controllable_modes(a.as_ref(), b.as_ref()).unwrap();
    for (k, mode) in modes.iter().enumerate() {
        let r = k / 2 + 1;
        eprintln!("mode {r}: {} PBH {:.2e}", mode.eigenvalue, mode.measure);
        if r % 2 == 0 {
            assert!(mode.measure < 1e-15, "mode {r}: {}", mode.measure);
            assert!(!mode.is_controllable());
        } else {
            assert!(mode.measure > 1e-3, "mode {r}: {}", mode.measure);
        }
    }
    // Mode 2 specifically (entries 2 and 3).
    assert!(!modes[2].is_controllable() && !modes[3].is_controllable());
    // Moving the actuator off the node makes all modes controllable.
    let (_, b45, _) = beam(0.45, 0.45);
    let modes = pbh_controllable_modes(a.as_ref(), b45.as_ref()).unwrap();
    assert!(modes.iter().all(|m| m.is_controllable()));
}

#[test]
fn beam_sensor_at_045_observes_all_modes() {
    let (a, _, cm) = beam(0.5, 0.45);
    let modes = pbh_observable_modes(a.as_ref(), cm.as_ref()).unwrap();
    assert!(modes.iter().all(|m| m.measure > 1e-3), "{modes:?}");
    // A sensor at midspan cannot see mode 2.
    let (_, _, c_mid) = beam(0.5, 0.5);
    let modes = pbh_observable_modes(a.as_ref(), c_mid.as_ref()).unwrap();
    assert!(!modes[2].is_controllable());
}

#[test]
fn beam_observer_at_5x_plant_poles() {
    let (a, _, cm) = beam(0.5, 0.45);
    let poles: Vec<c64> = plant_poles(a.as_ref()).iter().map(|&p| p * 5.0).collect();
    let r = place_observer(a.as_ref(), cm.as_ref(), &poles).unwrap();
    eprintln!(
        "beam observer 5x: max_rel_error {:.2e}, cond(X) {:.2e}, |L|_F {:.2e}",
        r.max_rel_error,
        r.eigvec_cond,
        r.k.norm_l2()
    );
    assert!(r.max_rel_error <= 1e-6);
    let closed = &a - &r.k * &cm;
    // Independent check in physically scaled coordinates z = [w eta; eta_dot]
    // (x = T z, T = diag(1 / w, 1)); the raw matrix is too badly scaled for
    // an unbalanced eigenvalue solver (its error here is O(1)).
    let w: Vec<f64> = (0..6).map(|r| a[(6 + r, r)].abs().sqrt()).collect();
    let t = |i: usize| if i < 6 { 1.0 / w[i] } else { 1.0 };
    let scaled = Mat::from_fn(12, 12, |i, j| closed[(i, j)] * t(j) / t(i));
    let e = independent_error(scaled.as_ref(), &poles);
    // A 60-digit (mpmath) eigen-solve of the same f64 matrix gives 9e-10;
    // double precision solvers give 3e-8 (LAPACK, balanced), 5e-4 (faer,
    // this scaling) and O(1) (faer, raw): the loop is that sensitive.
    eprintln!("beam observer 5x: independent eig error (energy scaling) {e:.2e}");
    assert!(e <= 1e-3, "{e}");
}

#[test]
fn beam_observer_at_10x_is_accurate_or_refused() {
    let (a, _, cm) = beam(0.5, 0.45);
    let poles: Vec<c64> = plant_poles(a.as_ref()).iter().map(|&p| p * 10.0).collect();
    match place_observer(a.as_ref(), cm.as_ref(), &poles) {
        Ok(r) => {
            let closed = &a - &r.k * &cm;
            assert!(independent_error(closed.as_ref(), &poles) <= 1e-5);
        }
        Err(PlaceError::Inaccurate {
            achieved_poles,
            max_rel_error,
            eigvec_cond,
            ..
        }) => {
            eprintln!("beam observer 10x refused: max_rel_error {max_rel_error:.2e}, cond(X) {eigvec_cond:.2e}");
            assert_eq!(achieved_poles.len(), 12);
            assert!(max_rel_error > 1e-6);
        }
        Err(e) => panic!("unexpected {e}"),
    }
    // A looser tolerance cannot turn a wrong gain into an accepted one
    // silently: whatever is returned reports its true error.
    let loose = PlaceOptions {
        pole_tol: 10.0,
        ..PlaceOptions::default()
    };
    if let Ok(r) = place_observer_with(a.as_ref(), cm.as_ref(), &poles, &loose) {
        assert!(r.max_rel_error > 1e-6, "{}", r.max_rel_error);
    }
}

#[test]
fn beam_two_sensor_observer_at_10x() {
    // Two sensors: the multi-output (KNV) placement is far better conditioned.
    let (a, _, c1) = beam(0.5, 0.45);
    let (_, _, c2) = beam(0.5, 0.8);
    let cm = Mat::from_fn(2, 12, |i, j| if i == 0 { c1[(0, j)] } else { c2[(0, j)] });
    let poles: Vec<c64> = plant_poles(a.as_ref()).iter().map(|&p| p * 10.0).collect();
    match place_observer(a.as_ref(), cm.as_ref(), &poles) {
        Ok(r) => eprintln!(
            "beam 2-sensor observer 10x: max_rel_error {:.2e}, cond(X) {:.2e}",
            r.max_rel_error, r.eigvec_cond
        ),
        Err(PlaceError::Inaccurate { max_rel_error, .. }) => {
            eprintln!("beam 2-sensor observer 10x refused: {max_rel_error:.2e}")
        }
        Err(e) => panic!("unexpected {e}"),
    }
}

#[test]
fn beam_kalman_rank_versus_pbh() {
    // Midspan actuator: true rank 6 (modes 2, 4, 6 uncontrollable). PBH gets
    // it right; the Kalman rank test is reported for comparison only.
    let (a, b, _) = beam(0.5, 0.45);
    let pbh_rank = pbh_controllable_modes(a.as_ref(), b.as_ref())
        .unwrap()
        .iter()
        .filter(|m| m.is_controllable())
        .count();
    assert_eq!(pbh_rank, 6);
    let kr = kalman_rank(a.as_ref(), b.as_ref()).unwrap();
    eprintln!("beam midspan actuator: PBH rank 6, scaled Kalman rank {kr}");
}
