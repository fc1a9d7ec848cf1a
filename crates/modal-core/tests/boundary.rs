//! Issue 16's core reproducers, each a named regression test: sizes refused
//! before anything is allocated (with the size, the memory and the limit),
//! explicit solvers refused past their stability limit (with the pole, the
//! limit and what would work), overflowed records refused, an FRF at an
//! undamped resonance refused, designs of practically uncontrollable or
//! unobservable modes refused, the force-limited search bounded, a
//! discrete design with a non-finite observer gain refused (it would step
//! NaN forces on the rig), and a cancelled simulation stopped early.
//!
//! `memory_is_bounded_by_what_is_kept` lowers the process-wide memory limit
//! to 1 MB for its duration; the tests that need more hold the same lock.

mod common;

use faer::{mat, Mat};
use modal_core::analysis::filters::butter_lowpass_sos;
use modal_core::analysis::frf::{plant_frf, FrfError, PlantInput};
use modal_core::cancel::{with_token, Cancel};
use modal_core::design::force_limit::{DesignFamily, ForceLimitProblem, ForceLimitSettings};
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::place::PlaceOptions;
use modal_core::design::{coupled_pole_placement, luenberger, DesignError, DiscreteDesign, DiscreteObserverGain};
use modal_core::error::{ArgumentError, Classify, ErrorKind};
use modal_core::memory;
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{
    lsim, simulate, Control, Controller, Integrator, Length, LsimMethod, Lti, Method, Recorder, RunRequest, Scenario,
    Signal, SimError, SimOptions, StepLimit,
};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam, FeBeam};

const STEP: [Signal; 1] = [Signal::Step {
    amplitude: 1.0,
    t0: 0.0,
}];

fn too_large(e: &SimError) -> &ArgumentError {
    match e {
        SimError::Argument(a @ ArgumentError::TooLarge { .. }) => a,
        other => panic!("not a size refusal: {other}"),
    }
}

/// Held by the tests that read or lower the process-wide memory limit.
static LIMIT: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn run_sizes_are_refused_before_allocating() {
    let _limit = LIMIT.lock().unwrap_or_else(|e| e.into_inner());
    let (_, plant) = common::thesis_plant();
    // 10^9 steps: 8 GB up front and growing before; 1e9 s at 0.1 ms; the
    // exact stepper at 2^62 steps (112 GB at once at 10^9 before).
    for (length, solver, arg) in [
        (Length::Steps(1_000_000_000), "rk4", "n_steps"),
        (Length::Steps(usize::MAX), "rk4", "n_steps"),
        (Length::DurationS(1e9), "rk4", "duration_s"),
        (Length::Steps(1 << 62), "exact", "n_steps"),
    ] {
        let mut request = RunRequest::new(1e-4, length);
        request.disturbances = &STEP;
        request.solver = solver.parse().unwrap();
        let e = request.run(&plant).unwrap_err();
        let a = too_large(&e);
        assert_eq!(a.arg(), arg, "{e}");
        assert_eq!(e.kind(), ErrorKind::Input);
        let text = e.to_string();
        assert!(text.contains("over the memory limit of 4.3 GB"), "{text}");
        assert!(text.contains("decimation"), "{text}");
    }
}

#[test]
fn memory_is_bounded_by_what_is_kept() {
    let _limit = LIMIT.lock().unwrap_or_else(|e| e.into_inner());
    let (_, plant) = common::thesis_plant();
    memory::set_limit_bytes(1_000_000).unwrap();
    // 20 000 samples of t, w, y, u (4 values) and 12 + 12 states: 4.5 MB.
    let run = |keep_states: bool, decimation: usize| {
        let mut request = RunRequest::new(1e-4, Length::Steps(20_000));
        request.disturbances = &STEP;
        request.keep_states = keep_states;
        request.decimation = decimation;
        request.run(&plant)
    };
    let full = run(true, 1);
    let lean = run(false, 1);
    let decimated = run(true, 10);
    let lsim_big = {
        let a = mat![[-1.0, 0.0], [0.0, -2.0]];
        let (b, c, d) = (mat![[1.0], [1.0]], mat![[1.0, 1.0]], mat![[0.0]]);
        let times: Vec<f64> = (0..100_000).map(|k| k as f64 * 1e-3).collect();
        let u = Mat::<f64>::zeros(times.len(), 1);
        let sys = Lti {
            a: a.as_ref(),
            b: b.as_ref(),
            c: c.as_ref(),
            d: d.as_ref(),
        };
        lsim(sys, u.as_ref(), &times, None, LsimMethod::Zoh)
    };
    let freqs: Vec<f64> = (0..100_000).map(|k| 1.0 + k as f64 * 1e-3).collect();
    let frf = plant_frf(&plant, PlantInput::Disturbance, &freqs);
    memory::set_limit_bytes(memory::DEFAULT_LIMIT_BYTES).unwrap();
    let e = full.unwrap_err();
    assert!(e.to_string().contains("20000 recorded samples of 224 B"), "{e}");
    assert_eq!(too_large(&e).arg(), "n_steps");
    // Without states: 20 000 x 32 B = 640 kB; every 10th sample: 448 kB.
    assert_eq!(lean.unwrap().t.len(), 20_000);
    let decimated = decimated.unwrap();
    assert_eq!(decimated.t.len(), 2_000);
    assert_eq!(decimated.x.len(), 2_000 * 12);
    assert_eq!(too_large(&lsim_big.unwrap_err()).arg(), "T");
    match frf.unwrap_err() {
        FrfError::Argument(a @ ArgumentError::TooLarge { .. }) => assert_eq!(a.arg(), "frequencies_hz"),
        other => panic!("{other}"),
    }
}

#[test]
fn model_and_filter_sizes_are_refused() {
    let huge = AnalyticBeamOptions {
        n_modes: 1 << 62,
        ..Default::default()
    };
    let e = simply_supported_beam(&Beam::THESIS, &huge).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(e.to_string().contains("`n_modes` asks for"), "{e}");
    let many_nodes = AnalyticBeamOptions {
        n_nodes: 1 << 62,
        ..Default::default()
    };
    let e = simply_supported_beam(&Beam::THESIS, &many_nodes).unwrap_err();
    assert!(e.to_string().contains("`n_nodes` asks for"), "{e}");
    // The dense FE beam says where its limit is.
    let fe = FeBeam {
        n_elements: 100_000,
        ..FeBeam::thesis()
    };
    let e = fe.solve(6, 0.01).unwrap_err();
    assert!(
        e.to_string()
            .contains("`n_elements` = 100000 is out of range: expected <= 2000"),
        "{e}"
    );
    for order in [1 << 62, 1_000_000_000, 65] {
        let e = butter_lowpass_sos(order, 100.0, 1e4).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Input);
        assert!(
            e.to_string().starts_with(&format!("`order` = {order} is out of range")),
            "{e}"
        );
    }
    assert_eq!(butter_lowpass_sos(64, 100.0, 1e4).unwrap().len(), 32);
}

/// |R(z)| of RK4 written out: 1 + z + z^2/2 + z^3/6 + z^4/24.
fn rk4_gain(z: faer::c64) -> f64 {
    let one = faer::c64::new(1.0, 0.0);
    (one + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0).norm()
}

#[test]
fn explicit_step_past_the_stability_limit_is_refused_with_the_pole() {
    let (_, plant) = common::thesis_plant();
    let (w6, z6) = (plant.omega()[5], plant.damping()[5]);
    let pole6 = faer::c64::new(-z6 * w6, w6 * (1.0 - z6 * z6).sqrt());
    let request = |dt: f64, solver: &str| {
        let mut r = RunRequest::new(dt, Length::Steps(2000));
        r.disturbances = &STEP;
        r.solver = solver.parse().unwrap();
        r.run(&plant)
    };
    // RK4 at 10 ms (the reproducer), Euler at 0.1 ms.
    for (dt, solver) in [(1e-2, "rk4"), (1e-4, "ode1")] {
        let e = request(dt, solver).unwrap_err();
        let SimError::StepTooLarge(limit) = &e else {
            panic!("{e}");
        };
        let StepLimit {
            pole_re,
            pole_im,
            max_dt_s,
            amplification,
            ..
        } = **limit;
        assert_eq!(e.kind(), ErrorKind::Input);
        // Mode 6, the fastest, decides; the message says which step and solver work.
        assert!((pole_re - pole6.re).abs() <= 1e-9 * w6 && (pole_im - pole6.im).abs() <= 1e-9 * w6);
        assert!(amplification > 1.0);
        let text = e.to_string();
        assert!(text.contains("solver \"exact\""), "{text}");
        let name = solver.parse::<Method>().unwrap().to_string();
        assert!(text.contains(&format!("{name} needs dt_s <")), "{text}");
        if solver == "ode1" {
            // Forward Euler: |1 + lambda dt| = 1 at dt = 2 zeta / omega (to
            // ~5e-9: the check allows |R| up to 1 + 1e-12, on a slope of
            // zeta omega dt = 2e-4 per unit of relative step).
            assert!((max_dt_s / (2.0 * z6 / w6) - 1.0).abs() < 2e-8, "{max_dt_s}");
        } else {
            // The RK4 polynomial, written out, crosses 1 at the reported step.
            assert!(rk4_gain(pole6 * max_dt_s) <= 1.0 + 1e-12);
            assert!(rk4_gain(pole6 * (max_dt_s * 1.001)) > 1.0);
            // Just inside the limit, it runs; just outside, the unchecked loop grows.
            assert!(request(0.999 * max_dt_s, solver).is_ok());
            let mut grown = Recorder::default();
            let scenario = Scenario {
                disturbances: &STEP,
                ..Default::default()
            };
            let dt = 1.01 * max_dt_s;
            // Enough steps for RK4's gain on mode 6 to compound to 1e6.
            let gain = rk4_gain(pole6 * dt);
            let n = 1000 + (1e6f64.ln() / gain.ln()).ceil() as usize;
            let opts = SimOptions::new(dt, n, Integrator::RungeKutta(Method::Rk4));
            simulate(&plant, &[], &scenario, &opts, Control::Open, &mut grown).unwrap();
            // Mode 6's displacement (state 6 of 12) over the first and the last 1000 steps.
            let eta6 = |k: std::ops::Range<usize>| k.map(|k| grown.x[12 * k + 5].abs()).fold(0.0f64, f64::max);
            let growth = eta6(n - 1000..n) / eta6(0..1000);
            let predicted = gain.powi((n - 1000) as i32);
            assert!(predicted > 1e5, "{predicted}");
            assert!(growth > 0.1 * predicted, "grew {growth}, predicted {predicted}");
        }
    }
    assert!(request(1e-2, "exact").is_ok());
}

#[test]
fn lsim_refuses_a_non_finite_start_and_an_unstable_step() {
    let (a, b, c, d) = (mat![[-1.0]], mat![[1.0]], mat![[1.0]], mat![[0.0]]);
    let sys = Lti {
        a: a.as_ref(),
        b: b.as_ref(),
        c: c.as_ref(),
        d: d.as_ref(),
    };
    let times = |dt: f64| (0..50).map(|k| k as f64 * dt).collect::<Vec<f64>>();
    let u = Mat::<f64>::zeros(50, 1);
    let e = lsim(sys, u.as_ref(), &times(0.1), Some(&[f64::NAN]), LsimMethod::Foh).unwrap_err();
    assert!(matches!(&e, SimError::Argument(a) if a.arg() == "X0"), "{e}");
    // Euler on x' = -x: stable for dt < 2 s exactly.
    let euler = LsimMethod::RungeKutta(Method::Euler);
    let e = lsim(sys, u.as_ref(), &times(2.5), Some(&[1.0]), euler).unwrap_err();
    match e {
        SimError::StepTooLarge(limit) => assert!((limit.max_dt_s - 2.0).abs() < 1e-9, "{}", limit.max_dt_s),
        other => panic!("{other}"),
    }
    let (y, _) = lsim(sys, u.as_ref(), &times(1.5), Some(&[1.0]), euler).unwrap();
    // (1 - 1.5)^49 = -(0.5^49).
    assert!((y[(49, 0)] + 0.5f64.powi(49)).abs() < 1e-25);
}

#[test]
fn an_overflowing_loop_is_an_error_not_a_record_of_nan() {
    let (_, plant) = common::thesis_plant();
    // Positive feedback of 1e7 on mode 1: real poles near -/+ 2.9e3 1/s;
    // RK4 follows the growing one (no step limit applies) until f64 overflows.
    // (At 1e9 the decaying pole, -2.9e4 1/s, is past RK4's limit at 0.1 ms.)
    let k = mat![[-1e7, 0.0]];
    let mut request = RunRequest::new(1e-4, Length::Steps(20_000));
    request.disturbances = &STEP;
    request.controller = Controller::StateFeedback { modes: &[1], k: &k };
    let e = request.run(&plant).unwrap_err();
    let SimError::Overflow { t_s, ref channel, .. } = e else {
        panic!("{e}");
    };
    assert_eq!(e.kind(), ErrorKind::Computation);
    assert!(t_s > 0.0 && t_s < 2.0, "{t_s}");
    assert!(
        channel.starts_with("sensor") || channel.starts_with("actuator"),
        "{channel}"
    );
}

#[test]
fn an_frf_at_an_undamped_resonance_is_refused() {
    let opts = AnalyticBeamOptions {
        damping: 0.0,
        ..Default::default()
    };
    let beam = simply_supported_beam(&Beam::THESIS, &opts).unwrap();
    let plant = ModalPlant::new(
        &beam,
        &PlantSpec {
            modes: None,
            actuators: &[],
            disturbances: &[LoadPattern::point("w", 6, Dof::Y)],
            sensors: &[Sensor::point("s", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap();
    let f2 = plant.omega()[1] / (2.0 * std::f64::consts::PI);
    let e = plant_frf(&plant, PlantInput::Disturbance, &[1.0, f2]).unwrap_err();
    assert!(matches!(e, FrfError::UndampedResonance { mode: 2, .. }), "{e}");
    assert_eq!(e.kind(), ErrorKind::Input);
    let h = plant_frf(&plant, PlantInput::Disturbance, &[1.0, 1.01 * f2]).unwrap();
    assert!(h.response(0, 0).iter().all(|v| v.re.is_finite() && v.im.is_finite()));
}

#[test]
fn designs_of_a_mode_on_a_node_are_refused() {
    // Actuator and sensor at midspan (node 11): a node of modes 2, 4, 6.
    let (model, _) = common::thesis_plant();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: Some(&[1, 2]),
            actuators: &[LoadPattern::point("a", 11, Dof::Y)],
            disturbances: &[],
            sensors: &[Sensor::point("s", 11, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap();
    // Before: a gain of 1.2e14 (coupled) and 1.2e18 (observer).
    let e = coupled_pole_placement(&plant, &[ImscTarget::Damping(0.5)], &PlaceOptions::default()).unwrap_err();
    assert!(matches!(&e, DesignError::Uncontrollable { mode: 2, .. }), "{e}");
    assert_eq!(e.kind(), ErrorKind::Input);
    let e = luenberger(&plant, 2.0, &PlaceOptions::default()).unwrap_err();
    assert!(matches!(&e, DesignError::Unobservable { mode: 2, .. }), "{e}");
    assert!(e.to_string().contains("a sensor sits on a node of the mode"), "{e}");
    // Mode 1 alone is fine.
    let (mode1, _) = plant.split(&[1]).unwrap();
    assert!(luenberger(&mode1, 2.0, &PlaceOptions::default()).is_ok());
}

#[test]
fn the_force_limited_search_is_bounded() {
    let (_, plant) = common::thesis_plant();
    // 1e9 s at 0.1 ms: 1e13 steps per simulation, forever at 100 % CPU before.
    let n_steps = Length::DurationS(1e9).n_steps(1e-4).unwrap();
    let sim = SimOptions::new(1e-4, n_steps, Integrator::RungeKutta(Method::Rk4));
    let problem = ForceLimitProblem {
        plant: &plant,
        modes: &[1],
        limit_n: 1.0,
        disturbances: &STEP,
        sim: &sim,
        family: DesignFamily::ImscOptimal {
            r_min: 1e-8,
            r_max: 1e2,
            allocation: Allocation::RequireExact,
        },
    };
    let e = problem.solve(&ForceLimitSettings::default()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(
        e.to_string().starts_with("`duration_s` = 10000000000001 steps of dt_s"),
        "{e}"
    );
}

#[test]
fn discrete_design_refuses_a_non_finite_ld_naming_it() {
    let (ctrl, _) = common::thesis_plant().1.split(&[1]).unwrap();
    let k = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(0.7)], Allocation::RequireExact)
        .unwrap()
        .k;
    for bad in [f64::NAN, f64::INFINITY] {
        let ld = Mat::from_fn(2, 1, |i, _| if i == 0 { bad } else { 0.1 });
        let e = DiscreteDesign::new(
            &ctrl,
            &k,
            DiscreteObserverGain::Gain(&ld),
            1e-3,
            &PlaceOptions::default(),
        )
        .unwrap_err();
        assert!(e.is_input(), "{e}");
        assert!(
            matches!(&e, DesignError::Argument(ArgumentError::NonFinite { arg }) if arg == "Ld"),
            "{e}"
        );
    }
    let ld = Mat::from_fn(2, 1, |_, _| 0.1);
    assert!(DiscreteDesign::new(
        &ctrl,
        &k,
        DiscreteObserverGain::Gain(&ld),
        1e-3,
        &PlaceOptions::default()
    )
    .is_ok());
}

#[test]
fn a_cancelled_simulation_stops_at_its_next_poll() {
    let _limit = LIMIT.lock().unwrap_or_else(|e| e.into_inner());
    let (_, p) = common::thesis_plant();
    let request = || RunRequest {
        solver: Integrator::RungeKutta(modal_core::sim::Method::Rk4),
        ..RunRequest::new(1e-4, Length::Steps(100_000))
    };
    let full = request().run(&p).unwrap();
    assert_eq!(full.t.len(), 100_000);
    let token = Cancel::new();
    token.cancel();
    let cut = with_token(&token, || request().run(&p)).unwrap();
    assert!(cut.t.len() < 100_000, "{} samples", cut.t.len());
}
