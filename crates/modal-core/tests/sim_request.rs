//! The one run request (`sim::RunRequest`) that both front ends convert
//! into: step counts, argument-named refusals, noise seeds, the widened
//! observer gain, the exact-versus-Runge-Kutta choice and sampled
//! controllers, on the thesis 5.2.2.1 loop (tests/common).

mod common;

use faer::Mat;
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::error::{ArgumentError, Classify, ErrorKind};
use modal_core::sim::{
    simulate, Control, Controller, Integrator, Length, Method, Recorder, RunRequest, Scenario, Signal, SimError,
    SimOptions,
};

const STEP: [Signal; 1] = [Signal::Step {
    amplitude: 1.0,
    t0: 0.0,
}];

fn arg_of(e: &SimError) -> String {
    match e {
        SimError::Argument(a) => a.arg().to_string(),
        SimError::Unsupported { arg, .. } => arg.to_string(),
        other => panic!("not an argument error: {other}"),
    }
}

#[test]
fn step_counts_of_a_duration_and_their_refusals() {
    // t_k = k dt <= duration: floor(d / dt) + 1, exact at an integer ratio.
    assert_eq!(Length::DurationS(0.5).n_steps(1e-4).unwrap(), 5001);
    assert_eq!(Length::DurationS(0.0).n_steps(1e-4).unwrap(), 1);
    assert_eq!(Length::DurationS(0.30000000000000004).n_steps(0.1).unwrap(), 4);
    assert_eq!(Length::Steps(7).n_steps(1e-3).unwrap(), 7);
    for (length, dt, arg) in [
        (Length::Steps(0), 1e-3, "n_steps"),
        (Length::DurationS(f64::NAN), 1e-3, "duration_s"),
        (Length::DurationS(-1.0), 1e-3, "duration_s"),
        // 1e300 s would wrap the step count to 0 if converted unchecked.
        (Length::DurationS(1e300), 1e-3, "duration_s"),
        (Length::Steps(3), 0.0, "dt_s"),
        (Length::Steps(3), f64::INFINITY, "dt_s"),
    ] {
        let e = length.n_steps(dt).unwrap_err();
        assert_eq!(arg_of(&e), arg, "{e}");
        assert_eq!(e.kind(), ErrorKind::Input);
    }
}

#[test]
fn solver_names_parse_and_unknown_names_are_named() {
    for (name, want) in [
        ("ode4", Integrator::RungeKutta(Method::Rk4)),
        ("RK4", Integrator::RungeKutta(Method::Rk4)),
        ("ode8", Integrator::RungeKutta(Method::DormandPrince8)),
        ("exact", Integrator::Exact),
        ("zoh", Integrator::Exact),
    ] {
        assert_eq!(name.parse::<Integrator>().unwrap(), want, "{name}");
    }
    let e = "ode9".parse::<Integrator>().unwrap_err();
    assert!(
        matches!(&e, ArgumentError::UnknownName { arg, name, .. } if arg == "solver" && name == "ode9"),
        "{e}"
    );
}

#[test]
fn every_bad_argument_is_refused_by_its_name() {
    let (plant, k, l) = common::mode1_loop(2.0);
    let base = || RunRequest {
        disturbances: &STEP,
        ..RunRequest::new(1e-4, Length::Steps(10))
    };
    let cases: Vec<(&str, RunRequest<'_>)> = vec![
        (
            "decimation",
            RunRequest {
                decimation: 0,
                ..base()
            },
        ),
        (
            "x0",
            RunRequest {
                x0: Some(&[0.0; 5]),
                ..base()
            },
        ),
        (
            "x0",
            RunRequest {
                x0: Some(&[f64::NAN; 12]),
                ..base()
            },
        ),
        (
            "sensor_noise",
            RunRequest {
                sensor_noise: Some(&[1.0, 2.0]),
                ..base()
            },
        ),
        (
            "actuator_noise_n",
            RunRequest {
                actuator_noise_n: Some(&[-1.0]),
                ..base()
            },
        ),
        (
            "u_max_n",
            RunRequest {
                u_max_n: Some(&[f64::NAN]),
                ..base()
            },
        ),
        (
            "u_min_n, u_max_n",
            RunRequest {
                u_min_n: Some(&[2.0]),
                u_max_n: Some(&[1.0]),
                ..base()
            },
        ),
        (
            "sensor_noise",
            RunRequest {
                solver: Integrator::Exact,
                controller: Controller::StateFeedback { modes: &[1], k: &k },
                sensor_noise: Some(&[1e-9]),
                ..base()
            },
        ),
        (
            "observer",
            RunRequest {
                controller: Controller::Observer {
                    modes: &[1],
                    k: &k,
                    observer_modes: &[2],
                    l: &l,
                },
                ..base()
            },
        ),
    ];
    for (arg, request) in cases {
        let e = request.run(&plant).unwrap_err();
        assert_eq!(arg_of(&e), arg, "{e}");
        assert!(e.to_string().contains(arg), "{e}");
        assert_eq!(e.kind(), ErrorKind::Input, "{e}");
    }
}

/// Sensor and actuator noise of one seed are independent streams (the
/// actuator seed is salted): their sample correlation over 200 000 draws is
/// within 4 standard errors (4 / sqrt(n) = 0.009) of zero, where unsalted
/// streams would correlate at exactly 1. The same seed repeats the run.
#[test]
fn one_seed_gives_independent_sensor_and_actuator_noise() {
    let (plant, _, _) = common::mode1_loop(2.0);
    let n = 200_000;
    let noisy = |seed: u64, sensor: bool| {
        RunRequest {
            sensor_noise: sensor.then_some(&[1.0][..]),
            actuator_noise_n: Some(&[1.0]),
            seed,
            ..RunRequest::new(1e-4, Length::Steps(n))
        }
        .run(&plant)
        .unwrap()
    };
    let rec = noisy(7, true);
    assert_eq!(rec.y, noisy(7, true).y);
    assert_ne!(rec.y, noisy(8, true).y);
    // Open loop from rest: u is the actuator noise; y less the run with
    // the actuator noise alone is the sensor noise.
    let e_y: Vec<f64> = rec.y.iter().zip(&noisy(7, false).y).map(|(a, b)| a - b).collect();
    let e_u = &rec.u;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (my, mu) = (mean(&e_y), mean(e_u));
    let cov: f64 = e_y.iter().zip(e_u).map(|(a, b)| (a - my) * (b - mu)).sum();
    let var = |v: &[f64], m: f64| v.iter().map(|a| (a - m) * (a - m)).sum::<f64>();
    let rho = cov / (var(&e_y, my) * var(e_u, mu)).sqrt();
    assert!(rho.abs() < 4.0 / (n as f64).sqrt(), "correlation {rho}");
    // Unit standard deviations, to 4 standard errors of a variance estimate.
    for v in [&e_y[..], &e_u[..]] {
        let s2 = var(v, mean(v)) / n as f64;
        assert!((s2 - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(), "variance {s2}");
    }
}

/// A gain on mode 1 with an observer on modes 1 and 2: the request spreads
/// K over the observer state, zero on mode 2, K = [k_eta 0 k_vel 0] written
/// out here, and runs exactly that loop.
#[test]
fn a_wider_observer_gets_the_gain_spread_with_zeros() {
    let (plant, k, _) = common::mode1_loop(2.0);
    let (obs_plant, _) = plant.split(&[1, 2]).unwrap();
    let l = modal_core::design::observer::luenberger(&obs_plant, 2.0, &PlaceOptions::default())
        .unwrap()
        .l;
    let wide = Mat::from_fn(1, 4, |_, j| match j {
        0 => k[(0, 0)],
        2 => k[(0, 1)],
        _ => 0.0,
    });
    let via_request = RunRequest {
        controller: Controller::Observer {
            modes: &[1],
            k: &k,
            observer_modes: &[1, 2],
            l: &l,
        },
        disturbances: &STEP,
        ..RunRequest::new(1e-4, Length::Steps(3000))
    }
    .run(&plant)
    .unwrap();
    let mut by_hand = Recorder::default();
    let scenario = Scenario {
        disturbances: &STEP,
        ..Default::default()
    };
    let opts = SimOptions::new(1e-4, 3000, Integrator::RungeKutta(Method::Rk4));
    let control = Control::Observer {
        modes: &[1, 2],
        k: &wide,
        l: &l,
    };
    simulate(&plant, &[], &scenario, &opts, control, &mut by_hand).unwrap();
    assert_eq!(via_request.y, by_hand.y);
    assert_eq!(via_request.x_hat.len(), 3000 * 4);
}

/// "exact" on a continuous loop takes the eigenbasis stepper: it agrees
/// with ode8 at dt / 4 to 2e-13 of the peak (measured 2.1e-14), where RK4
/// at dt is 2.2e-5 off (measured); without states it records none.
#[test]
fn exact_continuous_loops_step_in_the_eigenbasis() {
    let (plant, k, l) = common::mode1_loop(2.0);
    let run = |solver: Integrator, dt: f64, n: usize, keep_states: bool| {
        RunRequest {
            solver,
            controller: Controller::Observer {
                modes: &[1],
                k: &k,
                observer_modes: &[1],
                l: &l,
            },
            disturbances: &STEP,
            keep_states,
            ..RunRequest::new(dt, Length::Steps(n))
        }
        .run(&plant)
        .unwrap()
    };
    let exact = run(Integrator::Exact, 1e-4, 2000, false);
    let fine = run(Integrator::RungeKutta(Method::DormandPrince8), 2.5e-5, 8000, true);
    let y_ref: Vec<f64> = fine.y.iter().step_by(4).copied().collect();
    let peak = y_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = exact
        .y
        .iter()
        .zip(&y_ref)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / peak;
    let rk4 = run(Integrator::RungeKutta(Method::Rk4), 1e-4, 2000, false);
    let err_rk4 = rk4.y.iter().zip(&y_ref).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / peak;
    assert!(err < 2e-13 && err_rk4 > 1e-6, "exact {err:e}, rk4 {err_rk4:e} vs ode8");
    assert!(exact.x.is_empty() && exact.x_hat.is_empty());
    assert_eq!(exact.t.len(), 2000);
    assert_eq!(fine.x.len(), 8000 * 12);
}

/// A sampled controller at twice dt holds its force over two steps; a
/// sample time that is no integer multiple of dt, force limits and a
/// starting estimate are refused by name.
#[test]
fn sampled_controllers_run_at_their_own_rate() {
    let (plant, k, l) = common::mode1_loop(2.0);
    let dt = 1e-4;
    let (obs_plant, _) = plant.split(&[1]).unwrap();
    let poles = modal_core::design::observer::luenberger(&obs_plant, 2.0, &PlaceOptions::default())
        .unwrap()
        .achieved_poles;
    let _ = l;
    let design = DiscreteDesign::new(
        &obs_plant,
        &k,
        DiscreteObserverGain::ContinuousPoles(&poles),
        2.0 * dt,
        &PlaceOptions::default(),
    )
    .unwrap();
    let run = |ts: f64, limits: bool| {
        let mut ctrl = design.to_dyn();
        RunRequest {
            controller: Controller::Sampled {
                controller: &mut ctrl,
                sample_time_s: ts,
                prefilter: None,
            },
            disturbances: &STEP,
            u_max_n: limits.then_some(&[1.0][..]),
            ..RunRequest::new(dt, Length::Steps(400))
        }
        .run(&plant)
    };
    let rec = run(2.0 * dt, false).unwrap();
    assert!(rec.u.iter().any(|u| *u != 0.0));
    for pair in rec.u.chunks_exact(2) {
        assert_eq!(pair[0], pair[1]);
    }
    assert_eq!(arg_of(&run(1.5 * dt, false).unwrap_err()), "dt_s");
    assert_eq!(arg_of(&run(2.0 * dt, true).unwrap_err()), "u_min_n, u_max_n");
    let mut ctrl = design.to_dyn();
    let bad_rows = [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]];
    let e = RunRequest {
        controller: Controller::Sampled {
            controller: &mut ctrl,
            sample_time_s: 2.0 * dt,
            prefilter: Some(&bad_rows),
        },
        ..RunRequest::new(dt, Length::Steps(4))
    }
    .run(&plant)
    .unwrap_err();
    assert_eq!(arg_of(&e), "prefilter");
}
