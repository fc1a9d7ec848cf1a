//! IMSC, observers and the closed loop with spillover on the thesis beam
//! (thesis ch. 4-5; tests/fixtures/thesis-figures.md sections 3-4).

use faer::c64;
use modal_core::analysis::closed_loop::closed_loop;
use modal_core::analysis::kalman::pbh_controllable_modes;
use modal_core::design::imsc::{optimal_gain, Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::design::DesignError;
use modal_core::error::ArgumentError;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

const ZETA_D: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn beam() -> ModalModel {
    simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap()
}

/// Thesis 5.2.2.1: disturbance node 6, displacement sensor node 10, actuator node 11.
fn plant_5221(model: &ModalModel, actuator_node: u64) -> ModalPlant {
    ModalPlant::new(
        model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", actuator_node, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap()
}

#[test]
fn imsc_optimal_gains_of_the_thesis_beam_mode_1() {
    // The thesis figures g = 494.196, h = 41.785 belong to its NASTRAN mode 1
    // (23.086 Hz); the analytic 23.0885 Hz gives g = 494.1975, h = 41.7843.
    let omega = 2.0 * std::f64::consts::PI * 23.086;
    let (g, h) = optimal_gain(omega, 0.01, 1e-3).unwrap();
    assert!((g - 494.196).abs() < 5e-4, "g = {g}");
    assert!((h - 41.785).abs() < 5e-4, "h = {h}");
}

#[test]
fn imsc_pole_placement_reaches_the_requested_damping() {
    let model = beam();
    let plant = plant_5221(&model, 11);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::RequireExact).unwrap();
    assert!(design.is_exact() && design.allocation_error < 1e-15);
    // True-state feedback on the 1-mode plant: its poles are the design's.
    let cl = closed_loop(&ctrl, &[1], &design.k, None).unwrap();
    assert_eq!(cl.poles.len(), 1);
    let p = cl.poles[0];
    assert!((p.damping - ZETA_D).abs() < 1e-12, "damping {}", p.damping);
    assert!((p.natural_frequency_hz / model.frequencies_hz()[0] - 1.0).abs() < 1e-12);
    // The literal reading of eq. 4.13 lands on zeta_d / sqrt(1 + zeta_d^2).
    let literal = ImscDesign::pole_placement(
        &ctrl,
        &[ImscTarget::DampingKeepDampedFrequency(ZETA_D)],
        Allocation::RequireExact,
    )
    .unwrap();
    let cl = closed_loop(&ctrl, &[1], &literal.k, None).unwrap();
    let expect = ZETA_D / (1.0 + ZETA_D * ZETA_D).sqrt();
    assert!((cl.poles[0].damping - expect).abs() < 1e-12);
}

#[test]
fn luenberger_error_dynamics_have_the_requested_poles() {
    let model = beam();
    let plant = plant_5221(&model, 11);
    let (obs_plant, _) = plant.split(&[1]).unwrap();
    let obs = luenberger(&obs_plant, 5.0, &PlaceOptions::default()).unwrap();
    let err = obs_plant.a() - &obs.l * obs_plant.c();
    let eig = modal_core::linalg::eigenvalues(err.as_ref()).unwrap();
    for p in obs_plant.poles() {
        let want = p * 5.0;
        let best = eig.iter().map(|z| (z - want).norm()).fold(f64::INFINITY, f64::min);
        assert!(best < 1e-9 * want.norm(), "pole {want:?}: nearest at distance {best}");
    }
}

#[test]
fn actuator_on_a_node_of_mode_2_cannot_control_it() {
    let model = beam();
    // Thesis 5.2.2.2: node 11 (mid-span) is a node of mode 2; node 14 is not.
    for (node, controllable) in [(11u64, false), (14, true)] {
        let plant = plant_5221(&model, node);
        let (ctrl, _) = plant.split(&[1, 2]).unwrap();
        let res = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::AllowInexact);
        match (controllable, res) {
            (false, Err(DesignError::Uncontrollable { mode: 2, detail })) => {
                assert!(detail.contains("mode 2"), "{detail}")
            }
            (true, Ok(d)) => assert!(
                !d.is_exact(),
                "one actuator cannot realise two independent modal forces"
            ),
            (c, r) => panic!("node {node}: controllable {c}, got {r:?}"),
        }
        // PBH: entries 2r, 2r+1 belong to mode r+1.
        let pbh = pbh_controllable_modes(ctrl.a().as_ref(), ctrl.b().as_ref()).unwrap();
        assert_eq!(pbh[2].is_controllable(), controllable, "node {node}: {:?}", pbh[2]);
        assert!(pbh[0].is_controllable());
    }
    // One actuator, two modes: exact IMSC is refused unless accepted explicitly.
    let plant = plant_5221(&model, 14);
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
    let refused = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::RequireExact);
    assert!(matches!(
        refused,
        Err(DesignError::InexactAllocation {
            n_actuators: 1,
            n_modes: 2,
            rank: 1,
            ..
        })
    ));
}

/// IMSC pole placement of mode 1 to damping 1/sqrt(2) with a Luenberger
/// observer on `observer_modes` at `factor` times the plant's poles; returns
/// the largest closed-loop real part (1/s).
fn spillover_case(model: &ModalModel, observer_modes: &[u32], factor: f64) -> f64 {
    let plant = plant_5221(model, 11);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::RequireExact).unwrap();
    let (obs_plant, _) = plant.split(observer_modes).unwrap();
    let obs = luenberger(&obs_plant, factor, &PlaceOptions::default()).unwrap();
    // The gain acts on the mode-1 part of the observer state.
    let mo = observer_modes.len();
    let mut k = faer::Mat::zeros(1, 2 * mo);
    let j = observer_modes.iter().position(|&m| m == 1).unwrap();
    k[(0, j)] = design.k[(0, 0)];
    k[(0, mo + j)] = design.k[(0, 1)];
    let cl = closed_loop(&plant, observer_modes, &k, Some(&obs.l)).unwrap();
    assert_eq!(cl.observation_spillover.nrows(), 2 * mo);
    cl.max_real_part
}

#[test]
fn spillover_analysis_catches_observation_spillover() {
    let model = beam();
    // Observer on mode 1 alone at 5x: unstable through observation spillover.
    let unstable = spillover_case(&model, &[1], 5.0);
    assert!(unstable > 20.0 && unstable < 28.0, "max real part {unstable}");
    // At 2x it is stable.
    let slow = spillover_case(&model, &[1], 2.0);
    assert!(slow < 0.0, "max real part {slow}");
    // Observing all 6 modes at 5x removes the spillover: stable.
    let full = spillover_case(&model, &[1, 2, 3, 4, 5, 6], 5.0);
    assert!(full < 0.0, "max real part {full}");
}

#[test]
fn true_state_feedback_leaves_uncontrolled_modes_alone() {
    let model = beam();
    let plant = plant_5221(&model, 11);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::RequireExact).unwrap();
    let cl = closed_loop(&plant, &[1], &design.k, None).unwrap();
    // Control spillover onto modes 3 and 5 (node 11 moves in them) changes
    // nothing in their poles: A is block-triangular under true-state feedback.
    for (j, p) in plant.poles().iter().enumerate().filter(|(j, _)| j % 2 == 0 && *j > 0) {
        let near = cl.nearest_pole(*p).unwrap();
        assert!(
            (near.pole - p).norm() < 1e-9 * p.norm(),
            "mode {}: {:?} vs {p:?}",
            j / 2 + 1,
            near.pole
        );
    }
    assert!(cl.is_stable(0.0));
    assert_eq!(cl.control_spillover.nrows(), 10);
    let want = c64::new(-ZETA_D * plant.omega()[0], plant.omega()[0] * ZETA_D);
    assert!((cl.nearest_pole(want).unwrap().pole - want).norm() < 1e-9 * want.norm());
}

#[test]
fn coupled_pole_placement_controls_two_modes_with_one_actuator() {
    use modal_core::design::coupled::coupled_pole_placement;
    // Thesis 5.2.2.2: actuator at node 14, modes 1 and 2.
    let model = beam();
    let plant = plant_5221(&model, 14);
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
    let d = coupled_pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], &PlaceOptions::default()).unwrap();
    assert_eq!(d.k.ncols(), 4);
    // True-state feedback on all 6 modelled modes: modes 1-2 at the requested
    // damping, the rest untouched, stable.
    let cl = closed_loop(&plant, &[1, 2], &d.k, None).unwrap();
    for r in 0..2 {
        let want = c64::new(-ZETA_D * plant.omega()[r], ZETA_D * plant.omega()[r]);
        let near = cl.nearest_pole(want).unwrap();
        assert!(
            (near.damping - ZETA_D).abs() < 1e-8,
            "mode {}: damping {}",
            r + 1,
            near.damping
        );
    }
    assert!(cl.is_stable(0.0));
    // At node 11 (a node of mode 2) the pair is uncontrollable.
    let plant11 = plant_5221(&model, 11);
    let (ctrl11, _) = plant11.split(&[1, 2]).unwrap();
    let e = coupled_pole_placement(&ctrl11, &[ImscTarget::Damping(ZETA_D)], &PlaceOptions::default()).unwrap_err();
    assert!(matches!(e, DesignError::Uncontrollable { mode: 2, .. }), "{e:?}");
}

#[test]
fn imsc_optimal_equals_lqr_of_the_modal_2x2() {
    use modal_core::design::lqr::lqr;
    let model = beam();
    let (w, z) = (model.omega()[0], 0.01);
    let a = faer::mat![[0.0, 1.0], [-w * w, -2.0 * z * w]];
    let b = faer::mat![[0.0], [1.0]];
    let q = faer::mat![[w * w, 0.0], [0.0, 1.0]];
    let r = faer::mat![[1e-3]];
    let sol = lqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None).unwrap();
    let (g, h) = optimal_gain(w, z, 1e-3).unwrap();
    assert!(
        (sol.gain[(0, 0)] / g - 1.0).abs() < 1e-10,
        "{} vs {g}",
        sol.gain[(0, 0)]
    );
    assert!(
        (sol.gain[(0, 1)] / h - 1.0).abs() < 1e-10,
        "{} vs {h}",
        sol.gain[(0, 1)]
    );
    assert!(sol.residual < 1e-13);
}

#[test]
fn coupled_lqr_and_kalman_observer_close_a_stable_loop() {
    use modal_core::design::lqr::{coupled_lqr, energy_weighting, kalman_observer};
    let model = beam();
    let plant = plant_5221(&model, 14);
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
    let q = energy_weighting(&ctrl);
    assert_eq!(q[(0, 0)], 0.5 * ctrl.omega()[0].powi(2));
    assert_eq!(q[(3, 3)], 0.5);
    let lq = coupled_lqr(&ctrl, &[1e-4]).unwrap();
    assert!(lq.eigenvalues.iter().all(|e| e.re < 0.0));
    let kf = kalman_observer(&ctrl, &[1.0], &[1e-12]).unwrap();
    assert_eq!((kf.gain.nrows(), kf.gain.ncols()), (4, 1));
    // The observer's own error dynamics are stable (A - L C).
    let err = ctrl.a() - &kf.gain * ctrl.c();
    let eig = modal_core::linalg::eigenvalues(err.as_ref()).unwrap();
    assert!(eig.iter().all(|e| e.re < 0.0));
    // Bad weights are typed errors.
    assert!(matches!(
        coupled_lqr(&ctrl, &[-1.0]),
        Err(DesignError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "R"
    ));
    assert!(matches!(
        kalman_observer(&ctrl, &[1.0, 2.0, 3.0], &[1.0]),
        Err(DesignError::Argument(ArgumentError::Shape { arg, .. })) if arg == "process_noise"
    ));
}

#[test]
fn a_lone_mode_on_an_actuator_node_is_still_uncontrollable() {
    // Regression: with mode 2 alone in the controlled plant, its tiny
    // participation at node 11 (round-off of sin(pi)) must not pass as
    // "the best this actuator can do".
    let model = beam();
    let plant = plant_5221(&model, 11);
    let (ctrl, _) = plant.split(&[2]).unwrap();
    let e = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::RequireExact).unwrap_err();
    assert!(matches!(e, DesignError::Uncontrollable { mode: 2, .. }), "{e:?}");
    assert!(!ctrl.actuator_reaches(0, 0));
    let (ctrl1, _) = plant.split(&[1]).unwrap();
    assert!(ctrl1.actuator_reaches(0, 0));
}
