//! The public surface through the module roots (issue 15): every main entry
//! point is named by its short path (this file fails to compile when one
//! moves), and a few calls with closed-form results.

use faer::{c64, mat, Mat};
use modal_core::analysis::{
    self, closed_loop::closed_loop, ctrb, gram, obsv, peak_reductions, plant_frf, PeakSearch, PlantInput,
};
use modal_core::design::{
    self, care, dare, lqe, lqr, place, Allocation, CareMethod, ImscDesign, ImscTarget, RiccatiSettings,
};
use modal_core::io::{read_model, read_uff, write_model, IoError, ReadReport};
use modal_core::linalg::{dlyap, eigenvalues, expm, lyap, pinv};
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::runtime::{ModalController, Sos};
use modal_core::sim::{
    self, lsim, simulate, Control, Integrator, LsimMethod, Lti, Method, Recorder, RunRequest, Scenario, Signal,
    SimOptions,
};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-10 * b.abs().max(1.0)
}

#[test]
fn care_1x1_matches_the_closed_form() {
    let (a, b, q, r) = (1.0, 2.0, 3.0, 4.0);
    let x = (a + f64::sqrt(a * a + b * b * q / r)) * r / (b * b);
    let sol = care(
        mat![[a]].as_ref(),
        mat![[b]].as_ref(),
        mat![[q]].as_ref(),
        mat![[r]].as_ref(),
        None,
    )
    .unwrap();
    assert!(close(sol.x[(0, 0)], x), "{} vs {x}", sol.x[(0, 0)]);
    assert!(close(sol.gain[(0, 0)], b * x / r));
    let schur = RiccatiSettings {
        method: CareMethod::Schur,
        ..Default::default()
    };
    let sol = design::care_with(
        mat![[a]].as_ref(),
        mat![[b]].as_ref(),
        mat![[q]].as_ref(),
        mat![[r]].as_ref(),
        None,
        &schur,
    )
    .unwrap();
    assert!(close(sol.x[(0, 0)], x));
    let k = lqr(
        mat![[a]].as_ref(),
        mat![[b]].as_ref(),
        mat![[q]].as_ref(),
        mat![[r]].as_ref(),
        None,
    )
    .unwrap();
    assert!(close(k.gain[(0, 0)], b * x / r));
}

#[test]
fn dare_and_lqe_1x1() {
    // x = x - x^2 / (1 + x) + 1: x^2 - x - 1 = 0.
    let one = mat![[1.0]];
    let sol = dare(one.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(), None).unwrap();
    assert!(close(sol.x[(0, 0)], (1.0 + 5f64.sqrt()) / 2.0));
    // The dual of care: p = (a + sqrt(a^2 + c^2 qn / rn)) rn / c^2 with a = -1, c = qn = rn = 1.
    let l = lqe(
        mat![[-1.0]].as_ref(),
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        None,
    )
    .unwrap();
    assert!(close(l.gain[(0, 0)], 2f64.sqrt() - 1.0));
}

#[test]
fn linalg_and_kalman_1x1() {
    let x = lyap(mat![[-2.0]].as_ref(), mat![[4.0]].as_ref()).unwrap();
    assert!(close(x[(0, 0)], 1.0));
    let x = dlyap(mat![[0.5]].as_ref(), mat![[3.0]].as_ref()).unwrap();
    assert!(close(x[(0, 0)], 4.0));
    assert!(close(expm(mat![[1.0]].as_ref()).unwrap()[(0, 0)], 1f64.exp()));
    let (p, rank) = pinv(&mat![[2.0]]).unwrap();
    assert!(close(p[(0, 0)], 0.5) && rank == 1);
    let e = eigenvalues(mat![[0.0, 1.0], [-4.0, 0.0]].as_ref()).unwrap();
    assert!(e.iter().all(|l| close(l.re, 0.0) && close(l.im.abs(), 2.0)));
    let (a, b) = (mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]);
    assert_eq!(ctrb(a.as_ref(), b.as_ref()).unwrap(), mat![[0.0, 1.0], [1.0, 0.0]]);
    assert_eq!(obsv(a.as_ref(), b.transpose()).unwrap(), mat![[0.0, 1.0], [0.0, 0.0]]);
    let k = place(mat![[0.0]].as_ref(), mat![[1.0]].as_ref(), &[c64::new(-2.0, 0.0)])
        .unwrap()
        .k;
    assert!(close(k[(0, 0)], 2.0));
}

#[test]
fn lsim_of_an_integrator_is_the_ramp() {
    let (a, b, c, d) = (
        Mat::<f64>::zeros(1, 1),
        mat![[1.0]],
        mat![[1.0]],
        Mat::<f64>::zeros(1, 1),
    );
    let t: Vec<f64> = (0..11).map(|k| 0.1 * k as f64).collect();
    let u = Mat::<f64>::ones(t.len(), 1);
    let sys = Lti {
        a: a.as_ref(),
        b: b.as_ref(),
        c: c.as_ref(),
        d: d.as_ref(),
    };
    let (y, _) = lsim(sys, u.as_ref(), &t, None, LsimMethod::Zoh).unwrap();
    assert!(t.iter().enumerate().all(|(k, &tk)| close(y[(k, 0)], tk)));
    let _ = RunRequest::new;
}

#[test]
fn the_beam_loop_through_the_roots() {
    let beam: ModalModel = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = ModalPlant::new(
        &beam,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap();
    let (mode1, _) = plant.split(&[1]).unwrap();
    let imsc = ImscDesign::pole_placement(&mode1, &[ImscTarget::Damping(0.707)], Allocation::RequireExact).unwrap();
    let cl = closed_loop(&plant, &[1], &imsc.k, None).unwrap();
    assert!(cl.is_stable(0.0));
    let peaks = peak_reductions(&plant, &cl, 0, 0, &PeakSearch::default())
        .unwrap()
        .stable()
        .unwrap();
    assert!(peaks[0].reduction_db > 30.0);
    let frf = plant_frf(&plant, PlantInput::Control, &[10.0, 20.0]).unwrap();
    assert_eq!(frf.frequencies_hz().len(), 2);
    let w = gram(
        plant.a().as_ref(),
        plant.b().as_ref(),
        analysis::GramKind::Controllability,
    )
    .unwrap();
    assert_eq!(w.nrows(), 12);

    let impulse = [Signal::Impulse { area: 1e-3, t0: 0.0 }];
    let scenario = Scenario {
        disturbances: &impulse,
        ..Default::default()
    };
    let opts = SimOptions::new(1e-4, 10, Integrator::RungeKutta(Method::Rk4));
    let mut rec = Recorder::default();
    simulate(
        &plant,
        &[],
        &scenario,
        &opts,
        Control::StateFeedback {
            modes: &[1],
            k: &imsc.k,
        },
        &mut rec,
    )
    .unwrap();
    assert!(!rec.y.is_empty() && rec.y.iter().all(|v| v.is_finite()));
    let _ = (sim::simulate_outputs, read_uff::<&[u8]>);
    let _ = (|p: &str| read_model(p), |m: &ModalModel, p: &str| write_model(m, p));
    let _: Option<(ReadReport, IoError, ModalController<f64, 1, 1, 1>, Sos<f64, 1>)> = None;
}
