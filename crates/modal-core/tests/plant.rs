//! Modal state-space assembly against thesis section 3.6 and the static
//! deflection of a simply supported beam (tests/fixtures/thesis-figures.md
//! sections 1-2).

use faer::Mat;
use modal_core::model::{Dof, ModalData, ModalModel, ModelError};
use modal_core::plant::*;
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

/// The thesis's complex structure at the three nodes it publishes: node 120
/// (actuator/disturbance, Z), node 130 (accelerometer Y), node 235
/// (accelerometer X); modes 1-5, damping r %.
fn complex_structure() -> ModalModel {
    let freqs = vec![48.917, 98.345, 156.46, 324.06, 619.55];
    let n120z = [-2.013535, 2.597269, 3.264399, 1.182970, 14.493186];
    let n130y = [4.758248, -0.188935, 4.694722, 8.892684, -2.919328];
    let n235x = [-0.303674, -7.200803, -0.890994, 8.593676, 1.375139];
    let zero = [0.0; 5];
    // Nodes 120, 130, 235 with DOFs x, y, z; only the published values set.
    let rows: [[&[f64; 5]; 3]; 3] = [[&zero, &zero, &n120z], [&zero, &n130y, &zero], [&n235x, &zero, &zero]];
    let shapes = rows
        .iter()
        .flat_map(|node| node.iter().flat_map(|v| v.iter().copied()))
        .collect();
    ModalModel::new(ModalData {
        frequencies_hz: freqs,
        damping: vec![0.01, 0.02, 0.03, 0.04, 0.05],
        node_ids: vec![120, 130, 235],
        dofs: vec![Dof::X, Dof::Y, Dof::Z],
        shapes,
        coordinates: None,
        mode_numbers: None,
    })
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn complex_structure_matrices_of_section_3_6() {
    let model = complex_structure();
    let act = [LoadPattern::point("f1", 120, Dof::Z)];
    let sens = [
        Sensor::point("acc130y", 130, Dof::Y, Quantity::Acceleration),
        Sensor::point("acc235x", 235, Dof::X, Quantity::Acceleration),
    ];
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            actuators: &act,
            sensors: &sens,
            ..Default::default()
        },
    )
    .unwrap();
    let ss = plant.matrices();
    // omega^2 and 2 zeta omega, as printed (5 significant digits).
    let w2 = [9.4467e4, 3.8182e5, 9.6642e5, 4.1458e6, 1.5153e7];
    let tzw = [6.1471, 24.7168, 58.9840, 162.8903, 389.2747];
    for r in 0..5 {
        assert!(
            rel(-ss.a[(5 + r, r)], w2[r]) < 5e-5,
            "omega^2 mode {}: {}",
            r + 1,
            -ss.a[(5 + r, r)]
        );
        assert!(
            rel(-ss.a[(5 + r, 5 + r)], tzw[r]) < 5e-6,
            "2 zeta omega mode {}: {}",
            r + 1,
            -ss.a[(5 + r, 5 + r)]
        );
        assert_eq!(ss.a[(r, 5 + r)], 1.0);
    }
    // B: zero upper half, node 120 Z values below.
    let n120z = [-2.013535, 2.597269, 3.264399, 1.182970, 14.493186];
    for (r, &v) in n120z.iter().enumerate() {
        assert_eq!(ss.b[(r, 0)], 0.0);
        assert_eq!(ss.b[(5 + r, 0)], v);
    }
    // C = [-phi_s omega^2, -phi_s 2 zeta omega]: the formula, exactly, and the
    // printed numbers as a sanity check (the thesis rounded, ~0.5 %).
    let c1 = [
        [-0.0450, 0.0073, -0.4533, -3.6856, 4.4097],
        [0.0028, 0.2749, 0.0860, -3.5613, -2.0912],
    ];
    let c2 = [
        [-0.0293, 0.0047, -0.2766, -1.4481, 1.1328],
        [0.0018, 0.1780, 0.0525, -1.3992, -0.5372],
    ];
    let phi_s = plant.modal_output();
    let omega = plant.omega();
    let zeta = plant.damping();
    for i in 0..2 {
        for r in 0..5 {
            let f1 = -phi_s[(i, r)] * omega[r] * omega[r];
            let f2 = -phi_s[(i, r)] * 2.0 * zeta[r] * omega[r];
            assert!((ss.c[(i, r)] - f1).abs() <= 1e-12 * f1.abs());
            assert!((ss.c[(i, 5 + r)] - f2).abs() <= 1e-12 * f2.abs());
            // Printed to 4 decimals of 1e7 / 1e3 from rounded intermediates:
            // within 0.5 %, or 1.5 printed units on the smallest entries
            // (C1[0][1]: 0.00721 computed, 0.0073 printed).
            assert!(
                (ss.c[(i, r)] / 1e7 - c1[i][r]).abs() <= (0.005 * c1[i][r].abs()).max(1.5e-4),
                "C1[{i}][{r}] = {}",
                ss.c[(i, r)]
            );
            assert!(
                (ss.c[(i, 5 + r)] / 1e3 - c2[i][r]).abs() <= (0.005 * c2[i][r].abs()).max(1.5e-4),
                "C2[{i}][{r}] = {}",
                ss.c[(i, 5 + r)]
            );
        }
    }
    // D = phi_s phi_f^T = [-26.54, 9.10] (computed from the published values).
    assert!((ss.d[(0, 0)] - -26.54).abs() < 0.005, "D[0] = {}", ss.d[(0, 0)]);
    assert!((ss.d[(1, 0)] - 9.10).abs() < 0.005, "D[1] = {}", ss.d[(1, 0)]);
}

/// x = A^-1 b by a dense LU (faer), for the static check.
fn solve(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    use faer::linalg::solvers::Solve;
    a.partial_piv_lu().solve(b)
}

#[test]
fn static_deflection_of_the_simply_supported_beam() {
    // 1 N step at x = a = 0.3 m (node 7), read at x = 0.5 m (node 11), 5 modes.
    let model = simply_supported_beam(
        &Beam::THESIS,
        &AnalyticBeamOptions {
            n_modes: 5,
            ..Default::default()
        },
    )
    .unwrap();
    let act = [LoadPattern::point("F", 7, Dof::Y)];
    let sens = [Sensor::point("y", 11, Dof::Y, Quantity::Displacement)];
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            actuators: &act,
            sensors: &sens,
            ..Default::default()
        },
    )
    .unwrap();
    let ss = plant.matrices();
    let x = solve(&ss.a, &ss.b);
    let y_static = -(&ss.c * &x)[(0, 0)] + ss.d[(0, 0)];
    let (f, a, x, l) = (1.0, 0.3, 0.5, 1.0);
    let exact = f * a * (l - x) * (x * x + a * a - 2.0 * l * x) / (6.0 * Beam::THESIS.bending_stiffness() * l);
    assert!((exact - -2.8286e-5).abs() < 1e-9, "closed form {exact}");
    // The closed form counts deflection positive against the load; the modal
    // model positive along it. The 5-mode modal sum is 0.003 % off.
    assert!(rel(y_static, -exact) < 1e-4, "{y_static} vs {}", -exact);
}

#[test]
fn velocity_and_displacement_rows_and_disturbances() {
    let model = complex_structure();
    let w = [LoadPattern::point("w", 130, Dof::Y)];
    let act = [LoadPattern::moment_couple("couple", 120, 130, Dof::Z)];
    let sens = [
        Sensor {
            gain: 2.0,
            ..Sensor::point("d", 235, Dof::X, Quantity::Displacement)
        },
        Sensor::point("v", 130, Dof::Y, Quantity::Velocity),
        Sensor::point("a", 130, Dof::Y, Quantity::Acceleration),
    ];
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: Some(&[2, 4]),
            actuators: &act,
            disturbances: &w,
            sensors: &sens,
        },
    )
    .unwrap();
    let ss = plant.matrices();
    assert_eq!(plant.mode_numbers(), &[2, 4]);
    // Mode 2 and 4 values: node 235 X -7.200803, 8.593676; node 130 Y -0.188935, 8.892684; node 120 Z 2.597269, 1.182970.
    assert_eq!(ss.c[(0, 0)], 2.0 * -7.200803);
    assert_eq!(ss.c[(0, 2)], 0.0);
    assert_eq!(ss.c[(1, 0)], 0.0);
    assert_eq!(ss.c[(1, 3)], 8.892684);
    // Couple: +1 at node 120 Z, -1 at node 130 Z (zero there) -> node 120 Z values.
    assert_eq!(ss.b[(2, 0)], 2.597269);
    assert_eq!(ss.b_w[(3, 0)], 8.892684);
    // Feedthrough only on the acceleration row.
    assert_eq!(ss.d[(0, 0)], 0.0);
    assert_eq!(ss.d[(1, 0)], 0.0);
    let dw = -0.188935 * -0.188935 + 8.892684 * 8.892684;
    assert!((ss.d_w[(2, 0)] - dw).abs() < 1e-12);
    assert_eq!(plant.n_states(), 4);
}

#[test]
fn poles_are_the_eigenvalues_of_a() {
    let plant = ModalPlant::new(
        &complex_structure(),
        &PlantSpec {
            actuators: &[LoadPattern::point("a", 120, Dof::Z)],
            ..Default::default()
        },
    )
    .unwrap();
    let mut eig: Vec<faer::c64> = plant.a().eigenvalues().unwrap();
    let mut poles = plant.poles();
    assert_eq!(poles.len(), 10);
    for v in [&mut eig, &mut poles] {
        v.sort_by(|a, b| a.im.total_cmp(&b.im));
    }
    for (p, e) in poles.iter().zip(&eig) {
        // Measured: 3e-12 relative at worst (faer's eigenvalues of the 10x10 A, whose
        // 2x2 blocks are far from normal at 620 Hz).
        assert!((p - e).norm() < 3e-11 * e.norm(), "{p:?} vs {e:?}");
    }
}

#[test]
fn controlled_and_residual_parts_add_up() {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let act = [LoadPattern::point("a", 11, Dof::Y)];
    let sens = [Sensor::point("acc", 10, Dof::Y, Quantity::Acceleration)];
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            actuators: &act,
            sensors: &sens,
            ..Default::default()
        },
    )
    .unwrap();
    let (c, r) = plant.split(&[1, 3]).unwrap();
    let r = r.unwrap();
    assert_eq!(c.mode_numbers(), &[1, 3]);
    assert_eq!(r.mode_numbers(), &[2, 4, 5, 6]);
    let d = plant.d()[(0, 0)];
    assert!((c.d()[(0, 0)] + r.d()[(0, 0)] - d).abs() < 1e-12 * d.abs());
    // A_c is the 4x4 modal block of modes 1 and 3.
    let ac = c.a();
    assert_eq!(ac[(2, 0)], -plant.omega()[0].powi(2));
    assert_eq!(ac[(3, 1)], -plant.omega()[2].powi(2));
    let (_, none) = plant.split(&[1, 2, 3, 4, 5, 6]).unwrap();
    assert!(none.is_none());
    assert_eq!(
        plant.split(&[7]).unwrap_err().to_string(),
        "`mode`: unknown \"7\", expected one of the modes 1, 2, 3, 4, 5, 6"
    );
}

#[test]
fn bad_patterns_name_the_offender() {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let spec_err = |act: &[LoadPattern], sens: &[Sensor]| {
        ModalPlant::new(
            &model,
            &PlantSpec {
                actuators: act,
                sensors: sens,
                ..Default::default()
            },
        )
        .unwrap_err()
    };
    let e = spec_err(&[LoadPattern::point("shaker", 99, Dof::Y)], &[]);
    assert_eq!(
        e.to_string(),
        "actuator \"shaker\": `node`: unknown \"99\", expected a node id of the model (nearest: 17, 18, 19, 20, 21)"
    );
    let e = spec_err(&[], &[Sensor::point("s", 3, Dof::Z, Quantity::Velocity)]);
    assert_eq!(
        e.to_string(),
        "sensor \"s\": `dof`: unknown \"z\", expected a DOF the model carries at node 3 (y)"
    );
    let e = spec_err(&[LoadPattern::new("empty", vec![])], &[]);
    assert!(matches!(e, PlantError::EmptyPattern { kind: "actuator", .. }));
    let mut bad = LoadPattern::point("nan", 3, Dof::Y);
    bad.entries[0].weight = f64::NAN;
    assert_eq!(
        spec_err(&[bad], &[]).to_string(),
        "actuator \"nan\": `weight` contains NaN or infinite entries"
    );
    let mut s = Sensor::point("g", 3, Dof::Y, Quantity::Displacement);
    s.gain = f64::INFINITY;
    assert!(matches!(
        spec_err(&[], &[s]),
        PlantError::Pattern { kind: "sensor", source, .. } if source.arg() == "gain"
    ));
    let e = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: Some(&[1, 1]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, PlantError::Modes(ModelError::DuplicateMode { mode: 1 })));
}
