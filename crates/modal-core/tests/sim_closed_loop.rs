//! The closed loop of thesis 5.2.2.1 in the time domain: mode 1 controlled
//! by IMSC pole placement to damping 1/sqrt(2), disturbance node 6, sensor
//! node 10, actuator node 11, 6 modes with 1 % damping.

mod common;

use faer::{c64, Mat};
use modal_core::analysis::closed_loop::closed_loop;
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::linalg::eigenvalues;
use modal_core::model::ModalModel;
use modal_core::plant::ModalPlant;
use modal_core::runtime::{ControllerStep, ModalController};
use modal_core::sim::{simulate, Control, Integrator, Method, Noise, Recorder, Scenario, Signal, SimOptions};

use common::ZETA_D;

fn setup() -> (ModalModel, ModalPlant, Mat<f64>) {
    let (model, plant) = common::thesis_plant();
    let k = common::mode1_gain(&plant);
    (model, plant, k)
}

/// The mode-1 gain spread over an observer on `modes` (zero elsewhere).
fn gain_on(k1: &Mat<f64>, modes: &[u32]) -> Mat<f64> {
    let mo = modes.len();
    let j = modes.iter().position(|&m| m == 1).unwrap();
    let mut k = Mat::zeros(1, 2 * mo);
    k[(0, j)] = k1[(0, 0)];
    k[(0, mo + j)] = k1[(0, 1)];
    k
}

/// Prony / linear-prediction fit of `order` damped exponentials to the
/// uniformly sampled `s` (spacing `dt`): the continuous poles.
fn prony(s: &[f64], dt: f64, order: usize) -> Vec<c64> {
    let rows = s.len() - order;
    let a = Mat::from_fn(rows, order, |i, j| s[order + i - 1 - j]);
    let b = Mat::from_fn(rows, 1, |i, _| s[order + i]);
    let scale = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let a = &a * (1.0 / scale);
    let b = &b * (1.0 / scale);
    let svd = a.thin_svd().unwrap();
    let (u, sv, v) = (svd.U(), svd.S(), svd.V());
    let coef: Vec<f64> = (0..order)
        .map(|i| {
            (0..order)
                .filter(|&q| sv[q] > 1e-13 * sv[0])
                .map(|q| v[(i, q)] * (0..rows).map(|r| u[(r, q)] * b[(r, 0)]).sum::<f64>() / sv[q])
                .sum()
        })
        .collect();
    // Companion matrix of z^p - c1 z^(p-1) - ... - cp.
    let comp = Mat::from_fn(order, order, |i, j| {
        if i == 0 {
            coef[j]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    eigenvalues(comp.as_ref())
        .unwrap()
        .into_iter()
        .map(|z| {
            let (r, th) = (z.norm(), z.im.atan2(z.re));
            c64::new(r.ln() / dt, th / dt)
        })
        .collect()
}

/// Damping of the identified pole nearest to the design's mode-1 pole.
fn identified_damping(eta1: &[f64], dt: f64, order: usize, omega1: f64) -> f64 {
    let target = c64::new(-ZETA_D * omega1, ZETA_D * omega1);
    let poles = prony(eta1, dt, order);
    let p = poles
        .iter()
        .min_by(|a, b| (**a - target).norm().total_cmp(&(**b - target).norm()))
        .unwrap();
    -p.re / p.norm()
}

fn impulse() -> [Signal; 1] {
    [Signal::Impulse { area: 1e-3, t0: 0.0 }]
}

#[test]
fn identified_mode_1_damping_equals_the_design_with_a_continuous_observer() {
    let (_, plant, k1) = setup();
    let omega1 = plant.omega()[0];
    for (modes, factor, order) in [(&[1u32, 2, 3, 4, 5, 6][..], 5.0, 14), (&[1u32][..], 2.0, 14)] {
        let (obs_plant, _) = plant.split(modes).unwrap();
        let obs = luenberger(&obs_plant, factor, &PlaceOptions::default()).unwrap();
        let k = gain_on(&k1, modes);
        let mut rec = Recorder::default();
        let dt = 1e-4;
        let mut opts = SimOptions::new(dt, 600, Integrator::RungeKutta(Method::DormandPrince8));
        opts.decimation = 2;
        simulate(
            &plant,
            &[],
            &Scenario {
                disturbances: &impulse(),
                ..Default::default()
            },
            &opts,
            Control::Observer {
                modes,
                k: &k,
                l: &obs.l,
            },
            &mut rec,
        )
        .unwrap();
        let zeta = identified_damping(&rec.state(0), 2.0 * dt, order, omega1);
        // The spillover analysis's closed-loop pole nearest the design.
        let cl = closed_loop(&plant, modes, &k, Some(&obs.l)).unwrap();
        let near = cl.nearest_pole(c64::new(-ZETA_D * omega1, ZETA_D * omega1)).unwrap();
        println!(
            "observer on {modes:?} at {factor}x: identified mode-1 damping {zeta:.6}, analysis {:.6} (rel. {:.2e}), design {ZETA_D:.6} (rel. {:.2e})",
            near.damping,
            zeta / near.damping - 1.0,
            zeta / ZETA_D - 1.0
        );
        // Measured relative differences 4.0e-6 (6 modes, 5x) and 8.8e-6
        // (mode 1, 2x); 1e-4 is about 10x the larger (was 1e-3).
        assert!((zeta / near.damping - 1.0).abs() < 1e-4, "{zeta} vs {}", near.damping);
        if modes.len() == 6 {
            // No observation spillover: the design's damping. Measured 4.0e-6
            // relative; 5e-5 is about 10x (was 1 %).
            assert!((zeta / ZETA_D - 1.0).abs() < 5e-5, "{zeta}");
        }
    }
}

fn discrete_design(plant: &ModalPlant, k1: &Mat<f64>, ts: f64) -> DiscreteDesign {
    let modes = [1u32, 2, 3, 4, 5, 6];
    let (obs_plant, _) = plant.split(&modes).unwrap();
    DiscreteDesign::new(
        &obs_plant,
        &gain_on(k1, &modes),
        DiscreteObserverGain::PoleFactor(5.0),
        ts,
        &PlaceOptions::default(),
    )
    .unwrap()
}

#[test]
fn discrete_runtime_controller_in_the_loop() {
    let (_, plant, k1) = setup();
    let omega1 = plant.omega()[0];
    let ts = 1e-4;
    let design = discrete_design(&plant, &k1, ts);
    let mut ctrl: ModalController<f64, 12, 1, 1> = design.to_runtime().unwrap();
    let mut rec = Recorder::default();
    let mut opts = SimOptions::new(ts, 600, Integrator::Exact);
    opts.decimation = 2;
    simulate(
        &plant,
        &[],
        &Scenario {
            disturbances: &impulse(),
            ..Default::default()
        },
        &opts,
        Control::Discrete {
            controller: &mut ctrl,
            substeps: 1,
        },
        &mut rec,
    )
    .unwrap();
    let zeta = identified_damping(&rec.state(0), 2.0 * ts, 14, omega1);
    println!("discrete observer (all 6 modes, 5x, 10 kHz, predictor form): identified damping {zeta:.6}");
    // One sample of computational delay plus the hold shift the pole by 0.5 %.
    assert!((zeta / ZETA_D - 1.0).abs() < 0.01, "{zeta}");
}

#[test]
fn runtime_step_equals_the_simulated_controller_to_the_bit() {
    let (_, plant, k1) = setup();
    let ts = 2e-4;
    let design = discrete_design(&plant, &k1, ts).with_limits(&[-0.05], &[0.05]).unwrap();
    let mut in_loop: ModalController<f64, 12, 1, 1> = design.to_runtime().unwrap();
    let mut rec = Recorder::default();
    let mut opts = SimOptions::new(ts / 4.0, 4000, Integrator::RungeKutta(Method::Rk4));
    opts.sensor_noise = Some(Noise {
        std: vec![1e-7],
        seed: 7,
    });
    let dist = [Signal::Chirp {
        amplitude: 1.0,
        f0_hz: 2.0,
        f1_hz: 100.0,
        t1: 0.4,
        kind: modal_core::sim::ChirpKind::Linear,
        t0: 0.0,
    }];
    simulate(
        &plant,
        &[],
        &Scenario {
            disturbances: &dist,
            ..Default::default()
        },
        &opts,
        Control::Discrete {
            controller: &mut in_loop,
            substeps: 4,
        },
        &mut rec,
    )
    .unwrap();
    // Replay the recorded measurements through a fresh runtime object and
    // through the heap-backed one.
    let mut fresh: ModalController<f64, 12, 1, 1> = design.to_runtime().unwrap();
    let mut dynamic = design.to_dyn();
    let mut saturated = 0;
    for (k, y) in rec.y.chunks_exact(1).enumerate().step_by(4) {
        let (mut u1, mut u2) = ([0.0], [0.0]);
        fresh.step(y, &mut u1);
        dynamic.step(y, &mut u2);
        assert_eq!(u1[0].to_bits(), rec.u[k].to_bits(), "sample {k}");
        assert_eq!(u2[0].to_bits(), rec.u[k].to_bits(), "sample {k}");
        saturated += (u1[0].abs() == 0.05) as usize;
    }
    assert!(saturated > 0, "the limits were exercised");
    assert_eq!(fresh.estimate(), in_loop.estimate());
    // Runs are reproducible to the bit.
    let mut again: ModalController<f64, 12, 1, 1> = design.to_runtime().unwrap();
    let mut rec2 = Recorder::default();
    simulate(
        &plant,
        &[],
        &Scenario {
            disturbances: &dist,
            ..Default::default()
        },
        &opts,
        Control::Discrete {
            controller: &mut again,
            substeps: 4,
        },
        &mut rec2,
    )
    .unwrap();
    assert!(rec.x.iter().zip(&rec2.x).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn true_state_feedback_reference_run() {
    let (_, plant, k1) = setup();
    let mut rec = Recorder::default();
    let dt = 1e-4;
    let mut opts = SimOptions::new(dt, 600, Integrator::RungeKutta(Method::DormandPrince8));
    opts.decimation = 2;
    simulate(
        &plant,
        &[],
        &Scenario {
            disturbances: &impulse(),
            ..Default::default()
        },
        &opts,
        Control::StateFeedback { modes: &[1], k: &k1 },
        &mut rec,
    )
    .unwrap();
    // Only the controlled pole is in eta_1 now: a 2-pole fit suffices.
    let zeta = identified_damping(&rec.state(0), 2.0 * dt, 2, plant.omega()[0]);
    assert!((zeta / ZETA_D - 1.0).abs() < 1e-6, "{zeta}");
}
