//! Constrained control allocation: the clarabel QP against an exhaustive
//! active-set solution on small cases, the pseudo-inverse with loose
//! limits, and the comparison with pseudo-inverse plus saturation in the
//! closed-loop simulator.

use faer::linalg::solvers::Solve;
use faer::Mat;
use modal_core::design::allocation::{AllocatingController, AllocationError, AllocationMethod, Allocator};
use modal_core::design::imsc::{Allocation, ImscDesign};
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::error::ArgumentError;
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{simulate, Control, Integrator, Recorder, Scenario, Signal, SimOptions};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

mod common;
use common::rng::Lcg;

fn objective(b: &Mat<f64>, x: &[f64], f: &[f64]) -> f64 {
    (0..b.nrows())
        .map(|i| ((0..b.ncols()).map(|j| b[(i, j)] * x[j]).sum::<f64>() - f[i]).powi(2))
        .sum()
}

/// Exhaustive active set: every actuator free, at +limit or at -limit; the
/// free ones by least squares (normal equations); the best feasible one.
fn active_set(b: &Mat<f64>, f: &[f64], lim: &[f64]) -> (Vec<f64>, f64) {
    let n = b.ncols();
    let mut best = (vec![0.0; n], f64::INFINITY);
    for code in 0..3usize.pow(n as u32) {
        let mut state = vec![0i8; n];
        let mut c = code;
        for s in state.iter_mut() {
            *s = (c % 3) as i8 - 1;
            c /= 3;
        }
        let free: Vec<usize> = (0..n).filter(|&j| state[j] == 0).collect();
        let mut x: Vec<f64> = (0..n).map(|j| state[j] as f64 * lim[j]).collect();
        if !free.is_empty() {
            let r: Vec<f64> = (0..b.nrows())
                .map(|i| f[i] - (0..n).filter(|j| state[*j] != 0).map(|j| b[(i, j)] * x[j]).sum::<f64>())
                .collect();
            let bf = Mat::from_fn(b.nrows(), free.len(), |i, j| b[(i, free[j])]);
            let ata = bf.transpose() * &bf;
            let atr = Mat::from_fn(free.len(), 1, |i, _| (0..b.nrows()).map(|k| bf[(k, i)] * r[k]).sum());
            let sol = ata.full_piv_lu().solve(&atr);
            for (k, &j) in free.iter().enumerate() {
                x[j] = sol[(k, 0)];
            }
            if free.iter().any(|&j| x[j].abs() > lim[j] * (1.0 + 1e-12)) {
                continue;
            }
        }
        let o = objective(b, &x, f);
        if o < best.1 {
            best = (x, o);
        }
    }
    best
}

#[test]
fn qp_matches_the_exhaustive_active_set_solution() {
    let mut rng = Lcg(7);
    let mut worst: f64 = 0.0;
    for &(m, n) in &[(3usize, 2usize), (4, 3), (2, 2), (5, 3)] {
        for _ in 0..20 {
            let b = Mat::from_fn(m, n, |_, _| rng.symmetric());
            let f: Vec<f64> = (0..m).map(|_| 3.0 * rng.symmetric()).collect();
            let lim: Vec<f64> = (0..n).map(|_| 0.2 + rng.symmetric().abs()).collect();
            let mut qp = Allocator::new(&b, &lim, AllocationMethod::ConstrainedQp).unwrap();
            let mut x = vec![0.0; n];
            qp.allocate(&f, &mut x).unwrap();
            let (x_ref, o_ref) = active_set(&b, &f, &lim);
            let o = objective(&b, &x, &f);
            assert!(x.iter().zip(&lim).all(|(v, l)| v.abs() <= *l));
            assert!(
                o <= o_ref + 1e-7 * (1.0 + o_ref),
                "{m}x{n}: QP {o} vs active set {o_ref}"
            );
            for (a, r) in x.iter().zip(&x_ref) {
                assert!((a - r).abs() < 1e-4, "{m}x{n}: {x:?} vs {x_ref:?}");
            }
            // Saturating the pseudo-inverse is never better.
            let mut ps = Allocator::new(&b, &lim, AllocationMethod::PseudoInverseSaturation).unwrap();
            let mut xs = vec![0.0; n];
            ps.allocate(&f, &mut xs).unwrap();
            assert!(objective(&b, &xs, &f) >= o - 1e-7 * (1.0 + o));
            worst = worst.max((o - o_ref).abs() / (1.0 + o_ref));
        }
    }
    eprintln!("allocation QP vs exhaustive active set: worst relative objective difference {worst:.2e}");
}

#[test]
fn qp_is_scale_invariant_over_twelve_decades() {
    // Demands of 1e-6 to 1e6 N/sqrt(kg) (observer peaking reaches 3e5) and
    // limits from 0.02 N to 1e6 N in one problem: clarabel reported these as
    // dual infeasible before the per-solve scaling. The answer is checked
    // against the exhaustive active set, relative to the demand.
    let b = Mat::from_fn(1, 2, |_, j| [0.6085806194501845, 0.8185391219807049][j]);
    let b2 = Mat::from_fn(2, 2, |i, j| [[0.9, 0.7], [0.2, -0.5]][i][j]);
    let mut worst: f64 = 0.0;
    for (b, lim) in [
        (&b, vec![0.02, 1e6]),
        (&b, vec![1e5, 1e6]),
        (&b, vec![1e-3, 1e9]),
        (&b2, vec![0.02, 1e6]),
        (&b2, vec![1.0, 1.0]),
    ] {
        let mut qp = Allocator::new(b, &lim, AllocationMethod::ConstrainedQp).unwrap();
        for e in -6..=6 {
            for sign in [1.0, -1.0] {
                let f: Vec<f64> = (0..b.nrows())
                    .map(|i| sign * 10f64.powi(e) * (1.0 - 1.7 * i as f64))
                    .collect();
                let mut x = vec![0.0; 2];
                qp.allocate(&f, &mut x)
                    .unwrap_or_else(|err| panic!("{f:?} {lim:?}: {err}"));
                let (_, o_ref) = active_set(b, &f, &lim);
                let f2: f64 = f.iter().map(|v| v * v).sum();
                let gap = (objective(b, &x, &f) - o_ref) / f2;
                assert!(gap < 1e-7, "{f:?} {lim:?}: relative objective gap {gap:.2e}");
                assert!(x.iter().zip(&lim).all(|(v, l)| v.abs() <= *l));
                worst = worst.max(gap);
            }
        }
    }
    let mut zero = vec![1.0; 2];
    let mut qp = Allocator::new(&b, &[1.0], AllocationMethod::ConstrainedQp).unwrap();
    assert_eq!(qp.allocate(&[0.0], &mut zero).unwrap(), 0.0);
    assert_eq!(zero, vec![0.0, 0.0]);
    eprintln!("scaled allocation QP: worst objective gap / ||f||^2 = {worst:.2e}");
}

#[test]
fn loose_limits_give_the_pseudo_inverse() {
    let mut rng = Lcg(11);
    // Over- and under-actuated (minimum-norm) cases.
    for &(m, n) in &[(3usize, 2usize), (2, 4), (3, 3)] {
        let b = Mat::from_fn(m, n, |_, _| rng.symmetric());
        let f: Vec<f64> = (0..m).map(|_| rng.symmetric()).collect();
        let mut qp = Allocator::new(&b, &[1e6], AllocationMethod::ConstrainedQp).unwrap();
        let mut ps = Allocator::new(&b, &[1e6], AllocationMethod::PseudoInverseSaturation).unwrap();
        let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
        qp.allocate(&f, &mut x).unwrap();
        ps.allocate(&f, &mut y).unwrap();
        let scale = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (a, r) in x.iter().zip(&y) {
            // Unique least squares to solver accuracy; the minimum-norm
            // choice of the under-actuated case to the regularisation (its bias
            // grows with the conditioning of B_L).
            let tol = if n > m { 5e-4 } else { 1e-4 };
            assert!((a - r).abs() < tol * scale, "{m}x{n}: {x:?} vs {y:?}");
        }
    }
}

#[test]
fn allocation_errors() {
    let b = Mat::from_fn(2, 2, |i, j| (i + j) as f64 + 1.0);
    assert!(matches!(
        Allocator::new(&b, &[1.0, 2.0, 3.0], AllocationMethod::ConstrainedQp),
        Err(AllocationError::Argument(ArgumentError::Shape { arg, .. })) if arg == "F_max"
    ));
    assert!(matches!(
        Allocator::new(&b, &[1.0, -2.0], AllocationMethod::ConstrainedQp),
        Err(AllocationError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "F_max[1]"
    ));
    let mut a = Allocator::new(&b, &[1.0], AllocationMethod::ConstrainedQp).unwrap();
    let mut out = vec![0.0; 2];
    assert!(matches!(
        a.allocate(&[1.0], &mut out),
        Err(AllocationError::Argument(ArgumentError::Shape { arg, .. })) if arg == "f"
    ));
    assert_eq!(
        a.allocate(&[f64::NAN, 1.0], &mut out),
        Err(AllocationError::Argument(ArgumentError::non_finite("f")))
    );
}

#[test]
fn simulator_compares_qp_allocation_with_saturation() {
    // Beam, 6 modes; modes 1-3 controlled by two actuators (nodes 6, 14):
    // the allocation is inexact, and a 0.5 N limit is active after a 0.02 N s
    // impulse at node 9.
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[
                LoadPattern::point("a6", 6, Dof::Y),
                LoadPattern::point("a14", 14, Dof::Y),
            ],
            disturbances: &[LoadPattern::point("w", 9, Dof::Y)],
            sensors: &[
                Sensor::point("s4", 4, Dof::Y, Quantity::Displacement),
                Sensor::point("s9", 9, Dof::Y, Quantity::Displacement),
            ],
        },
    )
    .unwrap();
    let modes = [1u32, 2, 3];
    let (ctrl, _) = plant.split(&modes).unwrap();
    let design = ImscDesign::optimal(&ctrl, &[1e-4], Allocation::AllowInexact).unwrap();
    let ts = 5e-4;
    let disc = DiscreteDesign::new(
        &ctrl,
        &design.k,
        DiscreteObserverGain::PoleFactor(3.0),
        ts,
        &Default::default(),
    )
    .unwrap();
    let limit = 0.5;
    let run = |method| {
        let alloc = Allocator::new(ctrl.modal_input(), &[limit], method).unwrap();
        let mut c = AllocatingController::new(&disc, &design.modal_gain, alloc).unwrap();
        // An impulse at node 9 (0.02 N s) as the initial modal velocity; the
        // observer starts at the true state.
        let mut x0 = vec![0.0; 12];
        for r in 0..6 {
            x0[6 + r] = plant.modal_disturbance()[(r, 0)] * 0.02;
        }
        let xh0: Vec<f64> = [0, 1, 2, 6, 7, 8].iter().map(|&i| x0[i]).collect();
        c.set_estimate(&xh0);
        let mut rec = Recorder::default();
        let opts = SimOptions::new(ts / 4.0, 4 * 600, Integrator::Exact);
        simulate(
            &plant,
            &[],
            &Scenario {
                disturbances: &[Signal::Zero],
                x0: Some(&x0),
                ..Default::default()
            },
            &opts,
            Control::Discrete {
                controller: &mut c,
                substeps: 4,
            },
            &mut rec,
        )
        .unwrap();
        assert!(c.failure.is_none(), "{:?}", c.failure);
        let peak = rec.u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let energy: f64 = (0..6)
            .map(|r| {
                let w = plant.omega()[r];
                let e = rec.state(r);
                let v = rec.state(6 + r);
                let k = e.len() - 1;
                0.5 * (w * w * e[k] * e[k] + v[k] * v[k])
            })
            .sum();
        (c.rms_residual(), peak, energy)
    };
    let (res_qp, peak_qp, e_qp) = run(AllocationMethod::ConstrainedQp);
    let (res_sat, peak_sat, e_sat) = run(AllocationMethod::PseudoInverseSaturation);
    eprintln!(
        "allocation in the loop: RMS ||B_L F - f|| QP {res_qp:.4e}, pinv+sat {res_sat:.4e}; peak |F| {peak_qp:.3} / {peak_sat:.3} N; \
         modal energy after 0.3 s {e_qp:.3e} / {e_sat:.3e} J"
    );
    assert!(peak_qp <= limit * (1.0 + 1e-12) && peak_sat <= limit * (1.0 + 1e-12));
    assert!(peak_sat > 0.99 * limit, "the limit must be active: {peak_sat}");
    assert!(res_qp < res_sat, "QP {res_qp} vs saturation {res_sat}");
}
