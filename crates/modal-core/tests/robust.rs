//! Robustness to model error (analysis::robust) on the thesis 5.2.2.1 loop:
//! the assembled loop against `closed_loop`, the delay margin against its
//! closed form, sampling reproducibility and the byte round trip. The
//! margins against a numpy brute force are in tests/python/test_robust.py.

mod common;

use common::{mode1_loop, thesis_plant};
use faer::Mat;
use modal_core::analysis::closed_loop::closed_loop;
use modal_core::analysis::filters::{closed_loop_filtered, Butterworth};
use modal_core::analysis::robust::{LoopController, Param, RobustOptions, RobustProblem, Uncertainty};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::plant::ModalPlant;

fn max_re(e: &[faer::c64]) -> f64 {
    e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
}

fn sorted(mut e: Vec<faer::c64>) -> Vec<faer::c64> {
    e.sort_by(|a, b| a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re)));
    e
}

fn problem(plant: &ModalPlant, ctrl: LoopController, u: Uncertainty) -> RobustProblem {
    RobustProblem::new(plant, None, ctrl, &[1], u, RobustOptions::default()).unwrap()
}

#[test]
fn assembled_loop_has_the_eigenvalues_of_closed_loop() {
    let (plant, k, l) = mode1_loop(2.0);
    // Observer on mode 1, true-state feedback, and a prefiltered observer on all 6 modes.
    let all: Vec<u32> = plant.mode_numbers().to_vec();
    let (obs6, _) = plant.split(&all).unwrap();
    let l6 = luenberger(&obs6, 2.0, &PlaceOptions::default()).unwrap().l;
    let mut k6 = Mat::zeros(1, 12);
    k6[(0, 0)] = k[(0, 0)];
    k6[(0, 6)] = k[(0, 1)];
    let filter = Butterworth::lowpass(2, 400.0).analog().unwrap();
    type Case = (Vec<u32>, Mat<f64>, Option<Mat<f64>>, bool);
    let cases: Vec<Case> = vec![
        (vec![1], k.clone(), Some(l.clone()), false),
        (vec![1], k.clone(), None, false),
        (all.clone(), k6.clone(), Some(l6.clone()), true),
    ];
    for (modes, kk, ll, filtered) in cases {
        let reference = if filtered {
            closed_loop_filtered(&plant, &modes, &kk, ll.as_ref().unwrap(), &filter).unwrap()
        } else {
            closed_loop(&plant, &modes, &kk, ll.as_ref()).unwrap()
        };
        let ctrl = LoopController::new(&plant, &modes, &kk, ll.as_ref(), filtered.then_some(&filter)).unwrap();
        let p = problem(&plant, ctrl, Uncertainty::default());
        let ours = sorted(p.eigenvalues(p.nominal()).unwrap());
        let theirs = sorted(reference.eigenvalues.clone());
        assert_eq!(ours.len(), theirs.len());
        let scale = theirs.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for (a, b) in ours.iter().zip(&theirs) {
            // Same matrix up to an exact power-of-two similarity: rounding of
            // the eigenvalue solver only (measured 2e-13 of the spectral radius).
            assert!((a - b).norm() <= 1e-10 * scale, "{a} vs {b}");
        }
        assert!((max_re(&ours) - reference.max_real_part).abs() <= 1e-10 * scale);
    }
}

#[test]
fn delay_margin_of_velocity_feedback_matches_the_closed_form() {
    // One mode, u = -h eta': L_neg(s) = h b s / (s^2 + 2 zeta w s + w^2).
    let (_, full) = thesis_plant();
    let plant = full.subset(&[1]).unwrap();
    let (w, z, b) = (plant.omega()[0], plant.damping()[0], plant.modal_input()[(0, 0)]);
    let h = 40.0 * w / b.abs() * b.signum() * 0.1;
    let mut k = Mat::zeros(1, 2);
    k[(0, 1)] = h;
    let ctrl = LoopController::new(&plant, &[1], &k, None, None).unwrap();
    let p = problem(&plant, ctrl, Uncertainty::default());
    let (tau, wc) = p.delay_margin(p.nominal()).unwrap().unwrap();
    // |L| = 1: x^2 - (2 w^2 - 4 zeta^2 w^2 + c^2) x + w^4 = 0, x = w_c^2, c = h b.
    let c = h * b;
    let bb = 2.0 * w * w - 4.0 * z * z * w * w + c * c;
    let best = [1.0, -1.0]
        .iter()
        .map(|s| {
            let x = 0.5 * (bb + s * (bb * bb - 4.0 * w.powi(4)).sqrt());
            let wx = x.sqrt();
            // arg L_neg(j wx) = pi/2 - arg(w^2 - wx^2 + 2 j zeta w wx); tau = (pi + arg) mod 2 pi / wx.
            let arg = std::f64::consts::FRAC_PI_2 - (2.0 * z * w * wx).atan2(w * w - wx * wx);
            (
                (std::f64::consts::PI + arg).rem_euclid(2.0 * std::f64::consts::PI) / wx,
                wx,
            )
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert!((tau - best.0).abs() <= 1e-9 * best.0, "tau {tau} vs {}", best.0);
    assert!((wc - best.1).abs() <= 1e-9 * best.1, "w_c {wc} vs {}", best.1);
}

#[test]
fn samples_do_not_depend_on_threads_or_chunks_and_survive_bytes() {
    let (plant, k, l) = mode1_loop(2.0);
    let u = Uncertainty {
        frequency: Param::uniform(0.05),
        damping: Param::normal(0.2, 0.5),
        sensor_gain: Param::uniform(0.1),
        ..Default::default()
    };
    let ctrl = LoopController::new(&plant, &[1], &k, Some(&l), None).unwrap();
    let mut opts = RobustOptions {
        threads: 1,
        ..Default::default()
    };
    let one = RobustProblem::new(&plant, None, ctrl.clone(), &[1], u, opts).unwrap();
    opts.threads = 3;
    let three = RobustProblem::new(&plant, None, ctrl, &[1], u, opts).unwrap();
    let a = one.samples(11, 0, 40);
    let mut b = three.samples(11, 0, 17);
    b.extend(three.samples(11, 17, 23));
    assert_eq!(a.len(), 40);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.max_real_part.to_bits(), y.max_real_part.to_bits());
        assert_eq!(x.seed, y.seed);
        assert_eq!(x.reductions_db.len(), 1);
    }
    let back = RobustProblem::from_bytes(&one.to_bytes()).unwrap();
    let c = back.samples(11, 0, 40);
    for (x, y) in a.iter().zip(&c) {
        assert_eq!(x.max_real_part.to_bits(), y.max_real_part.to_bits());
        assert_eq!(x.reductions_db[0].to_bits(), y.reductions_db[0].to_bits());
    }
    let worst = back.summarize(11, &c).worst.unwrap();
    let again = back.sample(worst.index, worst.seed);
    assert_eq!(again.max_real_part.to_bits(), worst.max_real_part.to_bits());
}

#[test]
fn shift_margins_bracket_the_dense_eigenvalue_crossing() {
    // Thesis 5.2.2.1, IMSC pole placement with the mode-1 observer at 2x:
    // stable from -35.0 % to +12.0 % (the numpy brute force of
    // tests/python/test_robust.py finds 0.6500 and 1.1201; the issue's
    // "-20 %" was the end of its search range). Just inside each
    // margin the dense eigenvalues of the rebuilt loop are stable, just
    // outside unstable (the numpy brute force is in tests/python).
    let (plant, k, l) = mode1_loop(2.0);
    let ctrl = LoopController::new(&plant, &[1], &k, Some(&l), None).unwrap();
    let p = problem(&plant, ctrl, Uncertainty::default());
    let m = p.margins().unwrap();
    assert!(m.stable && m.max_real_part < 0.0);
    let (low, high) = (m.frequency_shift.low.unwrap(), m.frequency_shift.high.unwrap());
    assert!(
        (0.645..0.655).contains(&low) && (1.115..1.125).contains(&high),
        "{low} {high}"
    );
    let at = |factor: f64| {
        let mut q = p.nominal_perturbation();
        q.frequency.iter_mut().for_each(|f| *f = factor - 1.0);
        max_re(&p.eigenvalues(&p.perturbed(&q)).unwrap())
    };
    for (edge, inside) in [(low, 1.0 + 1e-7), (high, 1.0 - 1e-7)] {
        assert!(at(edge * inside) < 0.0, "stable just inside {edge}");
        assert!(at(edge / inside) > 0.0, "unstable just outside {edge}");
    }
    // Per mode: each side found destabilises on the dense eigenvalues.
    for (mode, s) in &m.per_mode_shift {
        for f in [s.low, s.high].into_iter().flatten() {
            let mut q = p.nominal_perturbation();
            q.frequency[(*mode - 1) as usize] = f * (1.0 + 1e-7 * (f - 1.0).signum()) - 1.0;
            assert!(
                max_re(&p.eigenvalues(&p.perturbed(&q)).unwrap()) > 0.0,
                "mode {mode} at {f}"
            );
        }
    }
}

#[test]
fn fast_roots_agree_with_the_dense_eigenvalues() {
    // Observer (mode 1 at 2x) and true-state loops under 5 % frequency, 50 %
    // damping, 10 % shape and gain error: the structured root tracker's
    // largest real part against the dense eigenvalues of the assembled loop.
    let (plant, k, l) = mode1_loop(2.0);
    let u = Uncertainty {
        frequency: Param::uniform(0.05),
        damping: Param::uniform(0.5),
        actuator_shape: Param::uniform(0.1),
        sensor_shape: Param::uniform(0.1),
        actuator_gain: Param::uniform(0.1),
        sensor_gain: Param::uniform(0.1),
        ..Default::default()
    };
    for l in [Some(&l), None] {
        let ctrl = LoopController::new(&plant, &[1], &k, l, None).unwrap();
        let p = problem(&plant, ctrl, u);
        let mut worst: f64 = 0.0;
        let mut tracked = 0;
        for i in 0..300u64 {
            let seed = modal_core::analysis::robust::sample_seed(5, i);
            let fast = p.sample_eigenvalues(seed).unwrap();
            let dense = p.eigenvalues(&p.perturbed(&p.sample_perturbation(seed))).unwrap();
            let radius = dense.iter().map(|z| z.norm()).fold(0.0, f64::max);
            worst = worst.max((max_re(&fast) - max_re(&dense)).abs() / radius);
            assert_eq!(p.sample(i, seed).max_real_part.to_bits(), max_re(&fast).to_bits());
            tracked += usize::from(p.sample_is_tracked(seed));
        }
        // Measured on the fast path: 293 (observer) and 282 (true state) of 300.
        assert!(tracked >= 270, "only {tracked} of 300 samples on the fast path");
        // Measured: 4e-15 (observer) and 1e-16 (true state) of the spectral radius.
        assert!(
            worst <= 1e-12,
            "largest real part differs by {worst:e} of the spectral radius"
        );
    }
}

#[test]
fn fast_roots_agree_on_a_mimo_loop_with_velocity_and_acceleration_sensors() {
    // Two actuators, three sensors of the three quantities, modes 1-2 by
    // IMSC pole placement with a Luenberger observer at 2x on them: the
    // structured tracker's every root against the dense eigenvalues.
    use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
    use modal_core::model::Dof;
    use modal_core::plant::{LoadPattern, PlantSpec, Quantity, Sensor};
    let (model, _) = thesis_plant();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[
                LoadPattern::point("a5", 5, Dof::Y),
                LoadPattern::point("a14", 14, Dof::Y),
            ],
            disturbances: &[LoadPattern::point("w", 6, Dof::Y)],
            sensors: &[
                Sensor::point("v7", 7, Dof::Y, Quantity::Velocity),
                Sensor::point("acc12", 12, Dof::Y, Quantity::Acceleration),
                Sensor::point("d16", 16, Dof::Y, Quantity::Displacement),
            ],
        },
    )
    .unwrap();
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
    let k = ImscDesign::pole_placement(
        &ctrl,
        &[ImscTarget::Damping(0.5), ImscTarget::Damping(0.5)],
        Allocation::RequireExact,
    )
    .unwrap()
    .k;
    let l = luenberger(&ctrl, 2.0, &PlaceOptions::default()).unwrap().l;
    let u = Uncertainty {
        frequency: Param::uniform(0.03),
        damping: Param::uniform(0.3),
        actuator_shape: Param::uniform(0.05),
        sensor_gain: Param::uniform(0.05),
        ..Default::default()
    };
    let c = LoopController::new(&plant, &[1, 2], &k, Some(&l), None).unwrap();
    let p = RobustProblem::new(&plant, None, c, &[1, 2], u, RobustOptions::default()).unwrap();
    let mut worst: f64 = 0.0;
    let mut tracked = 0;
    for i in 0..100u64 {
        let seed = modal_core::analysis::robust::sample_seed(3, i);
        let fast = sorted(p.sample_eigenvalues(seed).unwrap());
        let dense = sorted(p.eigenvalues(&p.perturbed(&p.sample_perturbation(seed))).unwrap());
        assert_eq!(fast.len(), dense.len());
        tracked += usize::from(p.sample_is_tracked(seed));
        let radius = dense.iter().map(|z| z.norm()).fold(0.0, f64::max);
        worst = worst.max((max_re(&fast) - max_re(&dense)).abs() / radius);
    }
    assert!(
        worst <= 1e-12,
        "largest real part differs by {worst:e} of the spectral radius"
    );
    // Measured: 93 of 100 on the fast path.
    assert!(tracked >= 90, "only {tracked} of 100 samples on the fast path");
}

#[test]
fn sampled_loop_is_continuous_in_the_delay_and_refuses_bad_controllers() {
    // The runtime controller of the mode-1 loop at 10 kHz: the spectral
    // radius is continuous across whole samples (f -> 1 meets d + 1, f = 0)
    // and grows towards the delay margin, which the search brackets.
    use modal_core::analysis::robust::SampledController;
    use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
    let (plant, k, _) = mode1_loop(2.0);
    let (obs_plant, _) = plant.split(&[1]).unwrap();
    let ts = 1e-4;
    let d = DiscreteDesign::new(
        &obs_plant,
        &k,
        DiscreteObserverGain::PoleFactor(2.0),
        ts,
        &PlaceOptions::default(),
    )
    .unwrap();
    let s = SampledController::new(ts, &d.ad, &d.bd, &d.ld, &d.cd, &d.dd, &d.k).unwrap();
    let ctrl = LoopController::new(&plant, &[1], &k, None, None).unwrap();
    let p = problem(&plant, ctrl, Uncertainty::default())
        .with_sampled(s.clone())
        .unwrap();
    let nominal = p.nominal();
    for whole in [1.0, 2.0, 3.0] {
        let at = s.spectral_radius(nominal, whole * ts).unwrap();
        let below = s.spectral_radius(nominal, whole * ts * (1.0 - 1e-9)).unwrap();
        assert!((at - below).abs() < 1e-7, "{whole}: {at} vs {below}");
    }
    let m = p.margins().unwrap().sampled.unwrap();
    assert!(m.stable && m.spectral_radius < 1.0);
    let tau = m.delay_s.unwrap();
    assert!(s.spectral_radius(nominal, tau * (1.0 - 1e-9)).unwrap() < 1.0);
    assert!(s.spectral_radius(nominal, tau * (1.0 + 1e-9)).unwrap() >= 1.0);
    // Wrong sizes and sample times are input errors.
    assert!(SampledController::new(0.0, &d.ad, &d.bd, &d.ld, &d.cd, &d.dd, &d.k).is_err());
    assert!(SampledController::new(ts, &d.ad, &d.bd, &d.ld, &d.cd, &d.dd, &d.ld).is_err());
}

#[test]
fn lean_closed_loop_entries_match_the_full_response() {
    // The allocation-free (sensor, disturbance) entry behind the reductions
    // against LoopAt::closed_yw, for the observer loop, true-state feedback
    // and with a delay, over a band around the modes.
    let (plant, k, l) = mode1_loop(2.0);
    let freqs: Vec<f64> = (0..200).map(|q| 5.0 * 1.03f64.powi(q)).collect();
    for obs in [Some(&l), None] {
        let ctrl = LoopController::new(&plant, &[1], &k, obs, None).unwrap();
        let p = problem(&plant, ctrl, Uncertainty::default());
        let pos = p.controller().positions(p.nominal()).unwrap();
        for delay in [0.0, 3e-4] {
            let lean = p.response_db(p.nominal(), delay, &freqs, true);
            let open = p.response_db(p.nominal(), delay, &freqs, false);
            for (q, &f) in freqs.iter().enumerate() {
                let at = p
                    .controller()
                    .response(p.nominal(), &pos, 2.0 * std::f64::consts::PI * f, delay);
                let full = 20.0 * at.closed_yw()[(0, 0)].norm().log10();
                let full_open = 20.0 * at.g_yw[(0, 0)].norm().log10();
                // Measured: 1e-13 dB.
                assert!((lean[q] - full).abs() < 1e-9, "{f} Hz: {} vs {full}", lean[q]);
                assert!((open[q] - full_open).abs() < 1e-9, "{f} Hz open");
            }
        }
    }
}
