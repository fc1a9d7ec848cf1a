//! Sensor and actuator placement by closed-form modal Gramians: closed-form
//! checks on the simply supported beam, brute force on small cases, the
//! relaxation's bound, and the 3-D bracket over all its DOFs.

use modal_core::analysis::gramian::{gram, modal_observability, GramKind};
use modal_core::design::placement::{Candidate, Criterion, PlacementError, PlacementProblem, PlacementSettings, Role};
use modal_core::error::ArgumentError;
use modal_core::io::calculix;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::f64::consts::PI;
use std::io::Cursor;

fn beam(rotations: bool) -> ModalModel {
    simply_supported_beam(
        &Beam::THESIS,
        &AnalyticBeamOptions {
            rotations,
            ..Default::default()
        },
    )
    .unwrap()
}

fn settings(criterion: Criterion, lambda: f64) -> PlacementSettings {
    PlacementSettings {
        spillover_weight: lambda,
        criterion,
        ..Default::default()
    }
}

#[test]
fn sensor_observability_is_the_lyapunov_gramian_velocity_entry() {
    // One mode of the beam, a point sensor at node 6 of each quantity: the
    // closed form against the exact 2x2 observability Gramian.
    let model = beam(false);
    for q in [Quantity::Displacement, Quantity::Velocity, Quantity::Acceleration] {
        let plant = ModalPlant::new(
            &model,
            &PlantSpec {
                modes: Some(&[2]),
                sensors: &[Sensor::point("s", 6, Dof::Y, q)],
                ..Default::default()
            },
        )
        .unwrap();
        let wo = gram(plant.a().as_ref(), plant.c().as_ref(), GramKind::Observability).unwrap();
        let closed = modal_observability(&plant)[(0, 0)];
        // Leading term in zeta = 0.01: exact to O(zeta^2).
        assert!(
            (closed / wo[(1, 1)] - 1.0).abs() < 1e-3,
            "{q:?}: {closed} vs {}",
            wo[(1, 1)]
        );
    }
}

#[test]
fn beam_score_vs_node_is_the_squared_mode_shape() {
    // Target mode r alone, no penalty: the score of node i is
    // sin^2(r pi x_i) / max (nodes 0.05 m apart, the maximum is sampled).
    let model = beam(false);
    for r in [1u32, 2, 3] {
        let prob = PlacementProblem::new(
            &model,
            &[r],
            None,
            None,
            Role::Actuator,
            settings(Criterion::GeometricMean, 0.0),
        )
        .unwrap();
        let rank = prob.rank();
        assert_eq!(prob.candidates().len(), 21);
        for (j, c) in prob.candidates().iter().enumerate() {
            let x = (c.node - 1) as f64 * 0.05;
            let want = (r as f64 * PI * x).sin().powi(2);
            assert!(
                (rank.score[j] - want).abs() < 1e-12,
                "mode {r} node {}: {}",
                c.node,
                rank.score[j]
            );
        }
    }
}

#[test]
fn beam_never_picks_a_node_of_a_target_mode() {
    // Node 11 (mid-span) is a node of mode 2 (and of 4, 6); nodes 1, 21 are
    // the supports.
    let model = beam(false);
    let forbidden = [1u64, 11, 21];
    for targets in [&[2u32][..], &[1, 2], &[2, 3], &[1, 2, 3]] {
        for criterion in [Criterion::GeometricMean, Criterion::WorstMode] {
            for role in [Role::Actuator, Role::Sensor(Quantity::Displacement)] {
                let prob = PlacementProblem::new(&model, targets, None, None, role, settings(criterion, 0.25)).unwrap();
                let rank = prob.rank();
                let node11 = prob.candidates().iter().position(|c| c.node == 11).unwrap();
                assert!(
                    rank.score[node11] <= 0.0,
                    "{targets:?}: node 11 scores {}",
                    rank.score[node11]
                );
                let best = prob.candidates()[rank.order[0]].node;
                assert!(!forbidden.contains(&best), "{targets:?}: best single node {best}");
                for k in 1..=4 {
                    for sel in [prob.greedy(k).unwrap(), prob.relaxed(k).unwrap()] {
                        assert_eq!(sel.chosen.len(), k);
                        for c in &sel.chosen {
                            assert!(
                                !forbidden.contains(&c.node),
                                "{targets:?} {criterion:?} k={k}: {:?}",
                                sel.chosen
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Best measure over every k-subset of the eligible candidates.
fn brute_force(prob: &PlacementProblem, k: usize) -> f64 {
    let pool: Vec<usize> = (0..prob.candidates().len()).filter(|&j| prob.eligible()[j]).collect();
    let n = pool.len();
    let mut best = f64::NEG_INFINITY;
    let mut idx: Vec<usize> = (0..k).collect();
    loop {
        let set: Vec<usize> = idx.iter().map(|&i| pool[i]).collect();
        best = best.max(prob.measure(&set).unwrap());
        // Next combination in lexicographic order.
        let mut i = k;
        while i > 0 && idx[i - 1] == n - k + i - 1 {
            i -= 1;
        }
        if i == 0 {
            return best;
        }
        idx[i - 1] += 1;
        for j in i..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

#[test]
fn small_cases_reach_the_brute_force_optimum_and_the_bound_holds() {
    // Beam with y and rz at 21 nodes: 42 candidates; targets 1-3, residual 4-6.
    let model = beam(true);
    let mut worst_ratio = f64::INFINITY;
    let mut worst_gap: f64 = 0.0;
    for criterion in [Criterion::GeometricMean, Criterion::WorstMode] {
        for lambda in [0.0, 0.25, 1.0] {
            for role in [Role::Actuator, Role::Sensor(Quantity::Acceleration)] {
                let prob =
                    PlacementProblem::new(&model, &[1, 2, 3], None, None, role, settings(criterion, lambda)).unwrap();
                assert_eq!(prob.candidates().len(), 42);
                for k in [2usize, 3] {
                    let opt = brute_force(&prob, k);
                    assert!(opt > 0.0);
                    let greedy = prob.greedy(k).unwrap();
                    let relaxed = prob.relaxed(k).unwrap();
                    let bound = relaxed.upper_bound.unwrap();
                    let tag = format!("{criterion:?} lambda={lambda} {role:?} k={k}");
                    assert!(bound >= opt * (1.0 - 1e-7), "{tag}: bound {bound} < optimum {opt}");
                    for (name, sel) in [("greedy", &greedy), ("relaxed", &relaxed)] {
                        assert!(sel.measure <= opt * (1.0 + 1e-12), "{tag} {name}");
                        eprintln!(
                            "{tag} {name}: {:.4} of the optimum ({:.4} before swaps), bound/optimum {:.4}",
                            sel.measure / opt,
                            sel.measure_before_swaps / opt,
                            bound / opt
                        );
                        // The acceptance figure: k = 2 within 5 % by both methods (the
                        // relaxation also at k = 3).
                        if k == 2 || name == "relaxed" {
                            assert!(
                                sel.measure >= 0.95 * opt,
                                "{tag} {name}: {} vs optimum {opt}",
                                sel.measure
                            );
                            worst_ratio = worst_ratio.min(sel.measure / opt);
                        }
                    }
                    let z_sum: f64 = relaxed.relaxed.iter().sum();
                    assert!((z_sum - k as f64).abs() < 1e-6, "{tag}: sum z = {z_sum}");
                    worst_gap = worst_gap.max(bound / opt - 1.0);
                }
            }
        }
    }
    eprintln!("placement: worst chosen/optimum (k = 2) = {worst_ratio:.4}, largest bound gap = {worst_gap:.4}");
}

#[test]
fn spillover_penalty_moves_the_choice_off_residual_antinodes() {
    // Target mode 1, residual mode 3: without penalty mid-span (node 11)
    // wins; node 11 is an antinode of mode 3, so a large penalty moves the
    // choice to where mode 3 vanishes (x = 1/3, 2/3: nearest nodes 8, 14).
    let model = beam(false);
    let pick = |lambda| {
        let prob = PlacementProblem::new(
            &model,
            &[1],
            Some(&[3]),
            None,
            Role::Actuator,
            settings(Criterion::GeometricMean, lambda),
        )
        .unwrap();
        prob.candidates()[prob.rank().order[0]].node
    };
    assert_eq!(pick(0.0), 11);
    // lambda = 1: node 11 scores 1 - 1 = 0; node 8 (x = 0.35 m) scores
    // sin^2(0.35 pi) - sin^2(1.05 pi) = 0.770.
    let far = pick(1.0);
    assert!(far == 8 || far == 14, "node {far}");
}

#[test]
fn placement_errors_name_the_problem() {
    let model = beam(false);
    let s = PlacementSettings::default();
    let new = |t: &[u32], r: Option<&[u32]>, c: Option<&[Candidate]>, s| {
        PlacementProblem::new(&model, t, r, c, Role::Actuator, s)
    };
    assert!(matches!(new(&[], None, None, s), Err(PlacementError::NoTargets)));
    assert!(matches!(new(&[9], None, None, s), Err(PlacementError::Argument(e)) if e.arg() == "mode"));
    assert!(matches!(
        new(&[1], Some(&[1]), None, s),
        Err(PlacementError::Overlap(1))
    ));
    assert!(matches!(
        new(&[1], None, Some(&[]), s),
        Err(PlacementError::NoCandidates)
    ));
    let bad = PlacementSettings {
        spillover_weight: -1.0,
        ..s
    };
    assert!(matches!(
        new(&[1], None, None, bad),
        Err(PlacementError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "spillover_weight"
    ));
    // Only the supports: mode 1 is zero there.
    let supports = [Candidate { node: 1, dof: Dof::Y }, Candidate { node: 21, dof: Dof::Y }];
    assert!(matches!(
        new(&[1], None, Some(&supports), s),
        Err(PlacementError::Unreachable(1))
    ));
    let missing = [Candidate { node: 99, dof: Dof::Y }];
    assert!(matches!(
        new(&[1], None, Some(&missing), s),
        Err(PlacementError::Plant(_))
    ));
    let prob = new(&[1], None, None, s).unwrap();
    let out_of_range = |r: Result<_, PlacementError>, name: &str, value: &str| match r {
        Err(PlacementError::Argument(ArgumentError::OutOfRange { arg, value: v, .. })) => {
            assert_eq!((arg.as_ref(), v.as_str()), (name, value))
        }
        other => panic!("{name}: {:?}", other.err()),
    };
    out_of_range(prob.greedy(0).map(|_| ()), "k", "0");
    out_of_range(prob.relaxed(22).map(|_| ()), "k", "22");
    out_of_range(prob.measure(&[30]).map(|_| ()), "set", "30");
}

fn bracket() -> ModalModel {
    let dir = format!("{}/../modal-cli/data", env!("CARGO_MANIFEST_DIR"));
    let read = |n: &str| std::fs::read(format!("{dir}/{n}")).unwrap();
    let (mut m, _) =
        calculix::read_frd_with_dat(Cursor::new(read("bracket.frd")), Cursor::new(read("bracket.dat"))).unwrap();
    m.set_damping_all(0.02).unwrap();
    m
}

#[test]
fn bracket_placement_over_every_dof() {
    let model = bracket();
    let prob = PlacementProblem::new(
        &model,
        &[1, 2, 3],
        None,
        None,
        Role::Actuator,
        settings(Criterion::GeometricMean, 0.25),
    )
    .unwrap();
    let n = prob.candidates().len();
    assert_eq!(n, model.n_nodes() * model.dofs().len());
    let greedy = prob.greedy(3).unwrap();
    let relaxed = prob.relaxed(3).unwrap();
    let bound = relaxed.upper_bound.unwrap();
    assert!(bound >= relaxed.measure * (1.0 - 1e-9) && bound >= greedy.measure * (1.0 - 1e-9));
    assert!(relaxed.measure > 0.0 && greedy.measure > 0.0);
    eprintln!(
        "bracket, {n} candidates: greedy {:.4}, relaxed {:.4}, bound {bound:.4} ({:?})",
        greedy.measure, relaxed.measure, relaxed.chosen
    );
}
