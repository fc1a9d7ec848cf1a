//! The runtime's controller forms from the design side: the current
//! estimator (thesis 5.2.2.1 loop against an independent implementation,
//! its gains), the modal-structured form (refusal of a coupled Ad,
//! equality with the dense form).

mod common;

use faer::Mat;
use modal_core::design::place::PlaceOptions;
use modal_core::design::{ControllerForm, DesignError, DiscreteDesign, DiscreteObserverGain};
use modal_core::error::{Classify, ErrorKind};
use modal_core::export::{c_header, rust_source, CScalar};
use modal_core::linalg::{eigenvalues, expm};
use modal_core::model::Dof;
use modal_core::plant::{ModalPlant, Quantity, Sensor};
use modal_core::runtime::ControllerStep;
use modal_core::sim::{simulate, Control, Integrator, Recorder, Scenario, SimOptions};

const TS: f64 = 1e-4;

/// The thesis 5.2.2.1 plant and the discrete design: mode 1 controlled
/// (IMSC pole placement to 1/sqrt(2)), the observer on all 6 modes (K
/// zero on modes 2-6) with poles omega_r (-0.6 +- 0.8 i), damping 0.6 at
/// each mode's frequency.
fn thesis_design() -> (ModalPlant, ModalPlant, DiscreteDesign) {
    let (_, plant) = common::thesis_plant();
    let k1 = common::mode1_gain(&plant);
    let modes = [1u32, 2, 3, 4, 5, 6];
    let (obs, _) = plant.split(&modes).unwrap();
    let mut k = Mat::zeros(1, 12);
    k[(0, 0)] = k1[(0, 0)];
    k[(0, 6)] = k1[(0, 1)];
    let poles: Vec<faer::c64> = [-1.0, 1.0]
        .iter()
        .flat_map(|&sign| {
            obs.omega()
                .iter()
                .map(move |&w| faer::c64::new(-0.6 * w, sign * 0.8 * w))
        })
        .collect();
    let d = DiscreteDesign::new(
        &obs,
        &k,
        DiscreteObserverGain::ContinuousPoles(&poles),
        TS,
        &PlaceOptions::default(),
    )
    .unwrap();
    (plant, obs, d)
}

/// The plant's zero-order-hold discretisation from expm of the augmented
/// matrix [[A, B], [0, 0]] Ts (independent of the simulator's per-mode
/// closed form) for the input matrix `b`: (Phi, Gamma).
fn zoh(plant: &ModalPlant, b: &Mat<f64>) -> (Mat<f64>, Mat<f64>) {
    let a = plant.a();
    let (n, nu) = (a.nrows(), b.ncols());
    let aug = Mat::from_fn(n + nu, n + nu, |i, j| {
        if i >= n {
            0.0
        } else if j < n {
            a[(i, j)] * TS
        } else {
            b[(i, j - n)] * TS
        }
    });
    let e = expm(aug.as_ref()).unwrap();
    (
        Mat::from_fn(n, n, |i, j| e[(i, j)]),
        Mat::from_fn(n, nu, |i, j| e[(i, n + j)]),
    )
}

#[test]
fn current_estimator_closes_the_thesis_loop_like_an_independent_implementation() {
    let (plant, obs, d) = thesis_design();
    let n = plant.n_modes();
    let steps = 1000; // 0.1 s
                      // The thesis's 1 N step at node 6 from rest.
    let step = [modal_core::sim::Signal::Step {
        amplitude: 1.0,
        t0: 0.0,
    }];
    // The simulator with the runtime's current form (exact plant).
    let mut ctrl = d.to_dyn_form(ControllerForm::CurrentEstimator).unwrap();
    let mut rec = Recorder::default();
    simulate(
        &plant,
        &[],
        &Scenario {
            disturbances: &step,
            ..Default::default()
        },
        &SimOptions::new(TS, steps, Integrator::Exact),
        Control::Discrete {
            controller: &mut ctrl,
            substeps: 1,
        },
        &mut rec,
    )
    .unwrap();
    // Independent: the textbook current estimator on the expm ZOH plant,
    // with M = exp(-A_o Ts) Ld (Ad^-1 by the matrix exponential).
    let (phi, gamma) = zoh(&plant, &plant.b());
    let (_, gamma_w) = zoh(&plant, &plant.b_w());
    let ad_inv = expm((obs.a() * (-TS)).as_ref()).unwrap();
    let m = &ad_inv * &d.ld;
    let c = plant.c();
    let (mut q, mut xb) = (Mat::<f64>::zeros(2 * n, 1), Mat::<f64>::zeros(12, 1));
    let mut u_ref = Vec::with_capacity(steps);
    let law = |xb: &Mat<f64>, y: &Mat<f64>| -> (Mat<f64>, f64) {
        let xh = xb + &m * (y - &d.cd * xb);
        let u = -(&d.k * &xh)[(0, 0)];
        (&d.ad * &xh + &d.bd * u, u)
    };
    for _ in 0..steps {
        let (next, u) = law(&xb, &(&c * &q));
        xb = next;
        q = &phi * &q + &gamma * u + &gamma_w * 1.0;
        u_ref.push(u);
    }
    let peak = u_ref.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let err = rec.u.iter().zip(&u_ref).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));

    // Measured: 1.1e-11 of the peak force (the two plant discretisations,
    // expm and the simulator's closed-form modal transition, differ in the
    // last digits; the observer gain |M| ~ 5e3 amplifies that).
    assert!(err < 1e-10 * peak, "{err} of {peak}");
    // The loop damps mode 1 as designed (thesis: the vibration is gone
    // within 0.05 s): after 0.05 s its modal displacement stays within
    // 3 % of its largest swing about the final value (measured 1.3 %).
    let eta1: Vec<f64> = rec.x.chunks(2 * n).map(|x| x[0]).collect();
    let end = eta1[steps - 1];
    let swing = eta1.iter().fold(0.0f64, |a, v| a.max((v - end).abs()));
    let late = eta1[500..].iter().fold(0.0f64, |a, v| a.max((v - end).abs()));
    assert!(late < 0.03 * swing, "{late} vs {swing}");
    // The current form reacts in the sample of the measurement: the
    // predictor form's force of sample 1 is zero (it has seen y_0 = 0
    // only), the current form's is not (y_1 > 0).
    assert!(rec.u[1] != 0.0);
}

fn accelerometer_design() -> DiscreteDesign {
    let (model, _) = common::thesis_plant();
    let plant = ModalPlant::new(
        &model,
        &modal_core::plant::PlantSpec {
            modes: None,
            actuators: &[modal_core::plant::LoadPattern::point("a", 7, Dof::Y)],
            disturbances: &[],
            sensors: &[
                Sensor::point("d", 7, Dof::Y, Quantity::Displacement),
                Sensor::point("acc", 14, Dof::Y, Quantity::Acceleration),
            ],
        },
    )
    .unwrap();
    let (obs, _) = plant.split(&[1, 2]).unwrap();
    let k = Mat::from_fn(1, 4, |_, j| [3e2, -1e2, 40.0, 7.0][j]);
    DiscreteDesign::new(
        &obs,
        &k,
        DiscreteObserverGain::PoleFactor(3.0),
        TS,
        &PlaceOptions::default(),
    )
    .unwrap()
}

fn max_abs(m: &Mat<f64>) -> f64 {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .fold(0.0f64, |a, (i, j)| a.max(m[(i, j)].abs()))
}

#[test]
fn current_gains_keep_the_observer_poles_and_solve_the_feedthrough_loop() {
    let d = accelerometer_design();
    assert!(max_abs(&d.dd) > 0.0);
    let c = d.current_estimator().unwrap();
    // Ad M = Ld: measured 1e-16 of |Ld|.
    assert!(max_abs(&(&d.ad * &c.m - &d.ld)) < 1e-13 * max_abs(&d.ld));
    // The filtered estimate's error x_hat - x evolves by (I - M Cd) Ad,
    // similar to Ad - Ld Cd: the same poles (measured 2e-15).
    let n = d.ad.nrows();
    let filtered = (Mat::<f64>::identity(n, n) - &c.m * &d.cd) * &d.ad;
    let mut a: Vec<_> = eigenvalues(filtered.as_ref()).unwrap();
    let mut b: Vec<_> = eigenvalues((&d.ad - &d.ld * &d.cd).as_ref()).unwrap();
    let key = |z: &faer::c64| (z.re, z.im);
    a.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
    b.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).norm() < 1e-12), "{a:?} vs {b:?}");
    // u = v - G y with v = -H x_bar solves u = -K (x_bar + M (y - Cd x_bar - Dd u)).
    let xb = Mat::from_fn(n, 1, |i, _| 1e-4 * (i as f64 + 1.0));
    let y = Mat::from_fn(2, 1, |i, _| [2e-4, -3.0][i]);
    let u = -(&c.h * &xb) - &c.g * &y;
    let xh = &xb + &c.m * (&y - &d.cd * &xb - &d.dd * &u);
    let resid = &u + &d.k * &xh;
    // Measured 1e-16 of |u|.
    assert!(max_abs(&resid) < 1e-12 * max_abs(&u), "{resid:?} vs {u:?}");
}

#[test]
fn a_feedthrough_loop_without_solution_is_refused() {
    let mut d = accelerometer_design();
    // K M Dd = 1 makes I - K M Dd singular.
    let c = d.current_estimator().unwrap();
    let kmd = (&d.k * &c.m * &d.dd)[(0, 0)];
    d.k = &d.k * (1.0 / kmd);
    let e = d.current_estimator().unwrap_err();
    assert!(
        matches!(
            e,
            DesignError::IllConditioned {
                matrix: "I - K M Dd",
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(d.to_dyn_form(ControllerForm::CurrentEstimator).is_err());
}

#[test]
fn the_modal_form_refuses_a_coupled_ad_and_otherwise_equals_the_dense_form() {
    let (_, plant) = common::thesis_plant();
    let (obs, _) = plant.split(&[1, 2, 3]).unwrap();
    let k = Mat::from_fn(1, 6, |_, j| [5.0, 0.0, 1.0, 20.0, 0.0, 2.0][j]);
    let d3 = DiscreteDesign::new(
        &obs,
        &k,
        DiscreteObserverGain::PoleFactor(2.0),
        TS,
        &PlaceOptions::default(),
    )
    .unwrap()
    .with_limits(&[-0.02], &[0.02])
    .unwrap();
    let mut dense = d3.to_dyn();
    let mut modal = d3.to_dyn_form(ControllerForm::ModalPredictor).unwrap();
    let mut saturated = 0;
    for i in 0..2000 {
        let y = [1e-3 * (0.01 * i as f64).sin()];
        let (mut a, mut b) = ([0.0], [0.0]);
        dense.step(&y, &mut a);
        modal.step(&y, &mut b);
        assert_eq!(a, b, "sample {i}");
        assert_eq!(dense.estimate(), modal.estimate(), "sample {i}");
        saturated += modal.status().saturated as u32;
    }
    assert!(saturated > 0 && modal.counters().saturated_samples == saturated);
    let mut coupled = d3.clone();
    coupled.ad[(0, 1)] = 1e-9;
    let e = coupled.to_modal_blocks::<f64, 3, 1, 1>().unwrap_err();
    assert!(matches!(e, DesignError::NotBlockDiagonal { row: 0, col: 1, .. }), "{e}");
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(coupled.to_dyn_form(ControllerForm::ModalPredictor).is_err());
    assert!(rust_source(&coupled, ControllerForm::ModalPredictor).is_err());
    assert!(c_header(&coupled, "x", CScalar::Double, ControllerForm::ModalPredictor).is_err());
    // The dense forms still take it.
    assert!(rust_source(&coupled, ControllerForm::DensePredictor).is_ok());
}
