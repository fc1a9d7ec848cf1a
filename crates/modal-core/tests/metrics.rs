//! Controller figures of merit on the thesis 5.2.2.1 case (IMSC on mode 1 of
//! the simply supported beam, observer on all 6 modes at 5x).

use faer::Mat;
use modal_core::analysis::closed_loop::{closed_loop, ClosedLoop};
use modal_core::analysis::metrics::{
    log_decrement, peak_reductions, prony_damping, settling_time, signal_stats, MetricsError, ModePeak, PeakSearch,
    SettlingReference, Verdict,
};
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::error::ArgumentError;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::f64::consts::{FRAC_1_SQRT_2, PI};

fn plant_5221(model: &ModalModel) -> ModalPlant {
    ModalPlant::new(
        model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap()
}

/// IMSC design of mode 1 lifted onto an observer of `observer_modes` at 5x.
fn loop_with_observer(plant: &ModalPlant, design: &ImscDesign, observer_modes: &[u32]) -> ClosedLoop {
    let (obs_plant, _) = plant.split(observer_modes).unwrap();
    let obs = luenberger(&obs_plant, 5.0, &PlaceOptions::default()).unwrap();
    let mo = observer_modes.len();
    let j = observer_modes.iter().position(|&m| m == 1).unwrap();
    let mut k = Mat::zeros(1, 2 * mo);
    k[(0, j)] = design.k[(0, 0)];
    k[(0, mo + j)] = design.k[(0, 1)];
    closed_loop(plant, observer_modes, &k, Some(&obs.l)).unwrap()
}

fn reductions(plant: &ModalPlant, cl: &ClosedLoop) -> Vec<ModePeak> {
    match peak_reductions(plant, cl, 0, 0, &PeakSearch::default()).unwrap() {
        Verdict::Stable(p) => p,
        Verdict::Unstable { max_real_part } => panic!("unstable: {max_real_part}"),
    }
}

#[test]
fn thesis_5221_resonance_reductions() {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = plant_5221(&model);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let all = [1, 2, 3, 4, 5, 6];
    let pp =
        ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(FRAC_1_SQRT_2)], Allocation::RequireExact).unwrap();
    let opt = ImscDesign::optimal(&ctrl, &[1e-3], Allocation::RequireExact).unwrap();
    for (name, design, at_least) in [("pole placement", &pp, 30.0), ("optimal R = 1e-3", &opt, 20.0)] {
        let cl = loop_with_observer(&plant, design, &all);
        let peaks = reductions(&plant, &cl);
        for p in &peaks {
            println!(
                "{name}: mode {} open {:.3} dB at {:.3} Hz, closed {:.3} dB at {:.3} Hz, reduction {:.3} dB",
                p.mode, p.open_db, p.open_hz, p.closed_db, p.closed_hz, p.reduction_db
            );
        }
        assert_eq!(peaks[0].mode, 1);
        assert!(peaks[0].reduction_db > at_least, "{name}: {:?}", peaks[0]);
        assert!((peaks[0].open_hz - 23.0885).abs() < 0.01);
        // Mode 2 (92 Hz): node 11 is a node of mode 2, unchanged.
        assert!(peaks[1].reduction_db.abs() < 1.0, "{name}: {:?}", peaks[1]);
    }
}

#[test]
fn unstable_loop_yields_a_verdict_not_a_figure() {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = plant_5221(&model);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let pp =
        ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(FRAC_1_SQRT_2)], Allocation::RequireExact).unwrap();
    // Observer on mode 1 alone at 5x: observation spillover destabilises it.
    let cl = loop_with_observer(&plant, &pp, &[1]);
    let v = peak_reductions(&plant, &cl, 0, 0, &PeakSearch::default()).unwrap();
    assert!(
        matches!(v, Verdict::Unstable { max_real_part } if max_real_part > 20.0),
        "{v:?}"
    );
    assert!(!v.is_stable() && v.stable().is_none());
    // Bad channel: an error.
    assert!(matches!(
        peak_reductions(&plant, &cl, 1, 0, &PeakSearch::default()),
        Err(MetricsError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "sensor"
    ));
}

/// Free decay of one mode from eta(0) = 1, eta'(0) = 0, with damping zeta
/// at omega (rad/s), sampled every dt: the closed form.
fn decay(omega: f64, zeta: f64, dt: f64, n: usize) -> Vec<f64> {
    let sigma = zeta * omega;
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin())
        })
        .collect()
}

#[test]
fn damping_identified_from_the_closed_loop_decay() {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = plant_5221(&model);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    // True-state IMSC optimal control of mode 1: its closed-loop pole.
    let opt = ImscDesign::optimal(&ctrl, &[1e-3], Allocation::RequireExact).unwrap();
    let cl = closed_loop(&ctrl, &[1], &opt.k, None).unwrap();
    let pole = cl.poles[0];
    let omega = 2.0 * PI * pole.natural_frequency_hz;
    let dt = 1e-4;
    let s = decay(omega, pole.damping, dt, 4000);
    let ld = log_decrement(&s, dt, 1e-6).unwrap();
    let pr = prony_damping(&s, dt, 1e-9).unwrap();
    println!(
        "pole damping {:.9}, log decrement {:.9} ({} cycles), Prony {:.12}",
        pole.damping, ld.damping, ld.count, pr.damping
    );
    assert!((ld.damping / pole.damping - 1.0).abs() < 1e-3);
    assert!((ld.natural_frequency_hz / pole.natural_frequency_hz - 1.0).abs() < 1e-3);
    assert!((pr.damping / pole.damping - 1.0).abs() < 1e-8);
    assert!((pr.natural_frequency_hz / pole.natural_frequency_hz - 1.0).abs() < 1e-8);
    // Pole placement to 1/sqrt(2): too fast to count peaks well, Prony is exact.
    let s = decay(omega, FRAC_1_SQRT_2, dt, 2000);
    let pr = prony_damping(&s, dt, 1e-9).unwrap();
    assert!((pr.damping - FRAC_1_SQRT_2).abs() < 1e-8, "{}", pr.damping);
    // A monotonic record is no oscillation.
    let mono: Vec<f64> = (0..100).map(|k| (-(k as f64) * 0.1).exp()).collect();
    assert!(matches!(
        log_decrement(&mono, dt, 1e-6),
        Err(MetricsError::NotOscillatory(_))
    ));
    assert!(matches!(
        prony_damping(&mono, dt, 1e-9),
        Err(MetricsError::NotOscillatory(_))
    ));
}

#[test]
fn peak_rms_and_settling_time() {
    let dt = 1e-3;
    // Decay at 10 Hz, zeta 0.1: the envelope e^(-sigma t) reaches 2 % at
    // t = ln(50) / sigma; the response itself last leaves the band before that.
    let (omega, zeta) = (2.0 * PI * 10.0, 0.1);
    let s = decay(omega, zeta, dt, 3000);
    let st = signal_stats(&s, dt).unwrap();
    assert_eq!((st.peak, st.peak_time), (1.0, 0.0));
    let t = settling_time(&s, dt, 0.02, SettlingReference::Peak).unwrap().unwrap();
    let envelope = (50.0f64).ln() / (zeta * omega);
    println!("settling {t:.4} s, envelope bound {envelope:.4} s, rms {:.4}", st.rms);
    assert!(t <= envelope * 1.01 && t > envelope - 0.05, "{t} vs {envelope}");
    // RMS of a sine of amplitude 2 over whole periods: sqrt(2).
    let sine: Vec<f64> = (0..1000)
        .map(|k| 2.0 * (2.0 * PI * 5.0 * k as f64 * dt).sin())
        .collect();
    assert!((signal_stats(&sine, dt).unwrap().rms - 2f64.sqrt()).abs() < 1e-12);
    // Step response: 1 - decay, final value 1.
    let step: Vec<f64> = s.iter().map(|v| 1.0 - v).collect();
    let ts = settling_time(&step, dt, 0.02, SettlingReference::Final(Some(1.0)))
        .unwrap()
        .unwrap();
    assert!((ts - t).abs() < 1e-12);
    // A record that has not settled.
    assert_eq!(
        settling_time(&s[..100], dt, 0.02, SettlingReference::Peak).unwrap(),
        None
    );
    assert!(settling_time(&s, 0.0, 0.02, SettlingReference::Peak).is_err());
}
