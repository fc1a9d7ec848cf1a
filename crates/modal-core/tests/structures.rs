//! Built-in beams against the thesis tables and closed forms
//! (reference: tests/fixtures/thesis-figures.md section 1).

use modal_core::error::ArgumentError;
use modal_core::model::Dof;
use modal_core::structures::*;

const ANALYTIC_HZ: [f64; 6] = [23.088, 92.354, 207.80, 369.4, 577.2, 831.2];
const NASTRAN_HZ: [f64; 6] = [23.086, 92.306, 207.55, 368.6, 575.12, 826.57];

fn analytic(n_modes: usize) -> modal_core::model::ModalModel {
    simply_supported_beam(
        &Beam::THESIS,
        &AnalyticBeamOptions {
            n_modes,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn analytic_frequencies_equal_the_thesis_to_the_printed_digits() {
    let f = analytic(6).frequencies_hz();
    // One unit of the last printed decimal: the thesis rounds most values
    // but truncates mode 1 (23.0885 Hz printed as 23.088).
    let unit = [1e-3, 1e-3, 1e-2, 1e-1, 1e-1, 1e-1];
    for (r, &printed) in ANALYTIC_HZ.iter().enumerate() {
        assert!(
            (f[r] - printed).abs() < unit[r],
            "mode {}: {} vs {}",
            r + 1,
            f[r],
            printed
        );
    }
}

#[test]
fn euler_bernoulli_fe_is_within_0p1_percent_of_analytic() {
    let fe = FeBeam {
        theory: BeamTheory::EulerBernoulli,
        ..FeBeam::thesis()
    };
    let f = fe.solve(6, 0.01).unwrap().model.frequencies_hz();
    let exact = analytic(6).frequencies_hz();
    for r in 0..6 {
        let rel = (f[r] / exact[r] - 1.0).abs();
        assert!(
            rel < 1e-3,
            "mode {}: {} vs {} ({:.4} %)",
            r + 1,
            f[r],
            exact[r],
            100.0 * rel
        );
    }
}

#[test]
fn timoshenko_fe_is_within_0p1_percent_of_nastran() {
    let f = FeBeam::thesis().solve(6, 0.01).unwrap().model.frequencies_hz();
    for r in 0..6 {
        let rel = (f[r] / NASTRAN_HZ[r] - 1.0).abs();
        assert!(
            rel < 1e-3,
            "mode {}: {} vs {} ({:.4} %)",
            r + 1,
            f[r],
            NASTRAN_HZ[r],
            100.0 * rel
        );
    }
}

/// Lower root of the simply supported Timoshenko beam's frequency equation
/// (k = r pi / L): (kGA k^2 - rhoA w^2)(EI k^2 + kGA - rhoI w^2) = (kGA k)^2.
fn timoshenko_exact_hz(beam: &Beam, kappa: f64, r: usize) -> f64 {
    let k = r as f64 * std::f64::consts::PI / beam.length_m;
    let ga = kappa * beam.material.shear_modulus_pa() * beam.section.area_m2();
    let ei = beam.bending_stiffness();
    let ra = beam.mass_per_length();
    let ri = beam.material.density_kg_m3 * beam.section.second_moment_m4();
    // a w^4 - b w^2 + c = 0 in w^2.
    let a = ra * ri;
    let b = ra * (ei * k * k + ga) + ri * ga * k * k;
    let c = ga * k * k * ei * k * k;
    let w2 = (b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    w2.sqrt() / (2.0 * std::f64::consts::PI)
}

#[test]
fn timoshenko_fe_converges_to_the_exact_timoshenko_beam() {
    let kappa = 5.0 / 6.0;
    let fe = FeBeam {
        n_elements: 100,
        ..FeBeam::thesis()
    };
    let f = fe.solve(6, 0.0).unwrap().model.frequencies_hz();
    for (r, &fr) in f.iter().enumerate() {
        let exact = timoshenko_exact_hz(&Beam::THESIS, kappa, r + 1);
        // Second-order convergence: mode 6 is 1.5e-5 high at 100 elements.
        assert!((fr / exact - 1.0).abs() < 2e-5, "mode {}: {} vs {}", r + 1, fr, exact);
    }
}

#[test]
fn fe_modes_are_mass_normalised_for_every_support() {
    use EndCondition::*;
    for theory in [
        BeamTheory::EulerBernoulli,
        BeamTheory::Timoshenko {
            shear_factor: 5.0 / 6.0,
        },
    ] {
        for (left, right) in [
            (Pinned, Pinned),
            (Clamped, Free),
            (Clamped, Clamped),
            (Free, Free),
            (Clamped, Pinned),
        ] {
            let fe = FeBeam {
                theory,
                left,
                right,
                ..FeBeam::thesis()
            };
            let modes = fe.solve(10, 0.01).unwrap();
            let e = modes.mass_normalisation_error();
            assert!(e < 1e-10, "{theory:?} {left:?}-{right:?}: |Phi^T M Phi - I| = {e:e}");
        }
    }
}

#[test]
fn cantilever_matches_the_euler_bernoulli_closed_form() {
    // beta_1 L = 1.8751040687, beta_2 L = 4.6940911330.
    let fe = FeBeam {
        theory: BeamTheory::EulerBernoulli,
        left: EndCondition::Clamped,
        right: EndCondition::Free,
        n_elements: 40,
        ..FeBeam::thesis()
    };
    let modes = fe.solve(2, 0.0).unwrap();
    let f = modes.model.frequencies_hz();
    let b = &Beam::THESIS;
    let c = (b.bending_stiffness() / b.mass_per_length()).sqrt() / (2.0 * std::f64::consts::PI);
    for (r, bl) in [1.8751040687f64, 4.6940911330].iter().enumerate() {
        let exact = bl * bl * c;
        assert!(
            (f[r] / exact - 1.0).abs() < 1e-6,
            "mode {}: {} vs {}",
            r + 1,
            f[r],
            exact
        );
    }
    // Constrained DOFs are exactly zero.
    assert_eq!(modes.model.mode_shape(1, Dof::Y).unwrap(), &[0.0, 0.0]);
    assert_eq!(modes.model.mode_shape(1, Dof::Rz).unwrap(), &[0.0, 0.0]);
}

#[test]
fn free_free_beam_has_two_rigid_body_modes() {
    let fe = FeBeam {
        left: EndCondition::Free,
        right: EndCondition::Free,
        ..FeBeam::thesis()
    };
    let m = fe.solve(4, 0.01).unwrap().model;
    assert_eq!(m.rigid_body_modes(), vec![1, 2]);
    let flexible = m.without_rigid_body_modes().unwrap();
    // First free-free flexible mode: beta L = 4.7300407 (EB); Timoshenko is a bit lower.
    let b = &Beam::THESIS;
    let eb = 4.7300407f64.powi(2) * (b.bending_stiffness() / b.mass_per_length()).sqrt() / (2.0 * std::f64::consts::PI);
    let f = flexible.frequencies_hz()[0];
    assert!(f < eb && f > 0.995 * eb, "{f} vs EB {eb}");
}

/// Thesis table 5-3: the 21 x 6 mode-shape matrix (NASTRAN, signs arbitrary per mode).
const TABLE_5_3: [[f64; 6]; 21] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-0.134637, 0.265959, -0.39073, -0.50589, 0.608581, 0.696291],
    [-0.265959, 0.505885, -0.69629, -0.81854, 0.860663, 0.818539],
    [-0.390733, 0.696291, -0.85007, -0.81854, 0.608581, 0.265959],
    [-0.505885, 0.818539, -0.81854, -0.50589, 0.0, -0.50589],
    [-0.608581, 0.860663, -0.60858, 0.0, -0.60858, -0.86066],
    [-0.696291, 0.818539, -0.26596, 0.505885, -0.86066, -0.50589],
    [-0.766856, 0.696291, 0.134637, 0.818539, -0.60858, 0.265959],
    [-0.818539, 0.505885, 0.505885, 0.818539, 0.0, 0.818539],
    [-0.850067, 0.26596, 0.766856, 0.505885, 0.608581, 0.696291],
    [-0.860663, 0.0, 0.860663, 0.0, 0.860663, 0.0],
    [-0.850067, -0.26596, 0.766856, -0.50589, 0.608581, -0.69629],
    [-0.818539, -0.50589, 0.505885, -0.81854, 0.0, -0.81854],
    [-0.766856, -0.69629, 0.134638, -0.81854, -0.60858, -0.26596],
    [-0.696291, -0.81854, -0.26596, -0.50589, -0.86066, 0.505885],
    [-0.608581, -0.86066, -0.60858, 0.0, -0.60858, 0.860663],
    [-0.505885, -0.81854, -0.81854, 0.505885, 0.0, 0.505885],
    [-0.390733, -0.69629, -0.85007, 0.818539, 0.608581, -0.26596],
    [-0.26596, -0.50589, -0.69629, 0.818539, 0.860663, -0.81854],
    [-0.134637, -0.26596, -0.39073, 0.505885, 0.608581, -0.69629],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
];

/// Agreement "to 5 digits": 1e-5 absolute on values of order 1 (the tables
/// print 5 or 6 decimals).
const SHAPE_TOL: f64 = 1e-5;

/// The sign that maps mode `r` of `m` onto the table's column `r`.
fn table_sign(m: &modal_core::model::ModalModel, r: usize) -> f64 {
    let dot: f64 = TABLE_5_3
        .iter()
        .enumerate()
        .map(|(i, row)| row[r] * m.mode_shape(i as u64 + 1, Dof::Y).unwrap()[r])
        .sum();
    dot.signum()
}

#[test]
fn analytic_shapes_equal_table_5_3_up_to_a_sign_per_mode() {
    let m = analytic(6);
    for r in 0..6 {
        let sign = table_sign(&m, r);
        for (i, row) in TABLE_5_3.iter().enumerate() {
            let v = m.mode_shape(i as u64 + 1, Dof::Y).unwrap()[r];
            assert!(
                (sign * v - row[r]).abs() < SHAPE_TOL,
                "node {}, mode {}: {} vs {}",
                i + 1,
                r + 1,
                v,
                row[r]
            );
        }
    }
}

#[test]
fn analytic_shapes_equal_tables_3_2_and_3_3() {
    let m = analytic(8);
    let node7 = [
        0.696291, 0.818539, 0.26596, -0.505885, -0.86066, -0.50589, 0.26596, 0.81854,
    ];
    let v7 = m.mode_shape(7, Dof::Y).unwrap();
    let v11 = m.mode_shape(11, Dof::Y).unwrap();
    for r in 0..8 {
        assert!((v7[r] - node7[r]).abs() < SHAPE_TOL, "node 7 mode {}: {}", r + 1, v7[r]);
        let expect = if r % 2 == 0 { 0.860663 } else { 0.0 };
        assert!(
            (v11[r].abs() - expect).abs() < SHAPE_TOL,
            "node 11 mode {}: {}",
            r + 1,
            v11[r]
        );
    }
}

#[test]
fn fe_nodal_shapes_approach_the_analytic_ones() {
    // The FE eigenvectors of a uniform pinned-pinned mesh are sampled sines; only
    // the consistent-mass normalisation differs slightly from the continuum.
    let fe = FeBeam {
        theory: BeamTheory::EulerBernoulli,
        ..FeBeam::thesis()
    };
    let m = fe.solve(6, 0.01).unwrap().model;
    let a = analytic(6);
    for r in 0..6 {
        let v = m.mode_shape(7, Dof::Y).unwrap()[r];
        let e = a.mode_shape(7, Dof::Y).unwrap()[r];
        assert!((v.abs() / e.abs() - 1.0).abs() < 2e-3, "mode {}: {} vs {}", r + 1, v, e);
    }
}

#[test]
fn analytic_rotations_are_the_slopes() {
    let m = simply_supported_beam(
        &Beam::THESIS,
        &AnalyticBeamOptions {
            n_modes: 3,
            n_nodes: 1001,
            rotations: true,
            ..Default::default()
        },
    )
    .unwrap();
    // Central difference of y against rz at node 301 (x = 0.3 m).
    let h = 0.001;
    for r in 0..3 {
        let dy = (m.mode_shape(302, Dof::Y).unwrap()[r] - m.mode_shape(300, Dof::Y).unwrap()[r]) / (2.0 * h);
        let rz = m.mode_shape(301, Dof::Rz).unwrap()[r];
        assert!(
            (dy - rz).abs() < 1e-4 * rz.abs().max(1.0),
            "mode {}: {} vs {}",
            r + 1,
            dy,
            rz
        );
    }
}

#[test]
fn bad_beam_parameters_are_errors() {
    let mut b = Beam::THESIS;
    b.length_m = -1.0;
    assert!(matches!(
        simply_supported_beam(&b, &AnalyticBeamOptions::default()),
        Err(StructureError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "length_m"
    ));
    let mut b = Beam::THESIS;
    b.material.density_kg_m3 = f64::NAN;
    assert!(simply_supported_beam(&b, &AnalyticBeamOptions::default()).is_err());
    let fe = FeBeam {
        n_elements: 0,
        ..FeBeam::thesis()
    };
    assert!(matches!(
        fe.solve(1, 0.0),
        Err(StructureError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "n_elements"
    ));
    assert_eq!(
        FeBeam::thesis().solve(100, 0.0).unwrap_err(),
        StructureError::Argument(ArgumentError::out_of_range(
            "n_modes",
            100,
            "1 <= n_modes <= 40 (the degrees of freedom)"
        ))
    );
    assert!(FeBeam::thesis().solve(3, 1.5).is_err());
    let mut fe = FeBeam::thesis();
    fe.beam.material.poisson_ratio = 0.7;
    assert_eq!(
        fe.solve(3, 0.0).unwrap_err(),
        StructureError::Argument(ArgumentError::out_of_range("poisson_ratio", 0.7, "in (-1, 0.5)"))
    );
}

#[test]
fn fine_meshes_stay_accurate() {
    // Regression: faer 0.24.4's self_adjoint_eigen loses the lowest pair of
    // this 800-DOF problem unless the matrix is scaled (see gen_sym_eigen).
    let fe = FeBeam {
        n_elements: 400,
        ..FeBeam::thesis()
    };
    let modes = fe.solve(3, 0.0).unwrap();
    let f = modes.model.frequencies_hz();
    for (r, &fr) in f.iter().enumerate() {
        let exact = timoshenko_exact_hz(&Beam::THESIS, 5.0 / 6.0, r + 1);
        assert!((fr / exact - 1.0).abs() < 1e-6, "mode {}: {} vs {}", r + 1, fr, exact);
    }
    assert!(modes.mass_normalisation_error() < 1e-10);
}
