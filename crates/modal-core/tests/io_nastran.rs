//! Nastran f06 / pch readers against the real files (figures from
//! tests/fixtures/nastran/ORIGIN.md and the shared fixtures' ORIGIN.md) and
//! against broken variants.

use modal_core::io::nastran::{self, CdHandling, FeReadError, Format, LocalCdGrid, MassNormalisation};
use modal_core::io::CoordinateSystems;
use modal_core::model::{Dof, ModalModel};
use std::io::Cursor;

fn fixture(name: &str) -> Vec<u8> {
    let p = format!("{}/../../tests/fixtures/nastran/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn f06(name: &str) -> (ModalModel, nastran::ReadReport) {
    nastran::read_f06(Cursor::new(fixture(name))).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn assert_freqs(m: &ModalModel, expected: &[(usize, f64)]) {
    let f = m.frequencies_hz();
    for &(j, want) in expected {
        let tol = 1e-6 * want.max(1.0);
        assert!(
            (f[j] - want).abs() < tol,
            "mode index {j}: {} Hz, expected {want}",
            f[j]
        );
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-30)
}

#[test]
fn beam_modes_max_normalised_is_rescaled() {
    let (m, rep) = f06("beam_modes.f06");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (12, 6, 10));
    assert_eq!(m.dofs(), &Dof::ALL);
    assert_eq!(m.mode_numbers(), &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]);
    let want = [
        456.6603, 456.6603, 2674.588, 2674.588, 3554.923, 4507.487, 6626.104, 6626.104, 11111.59, 11111.59,
    ];
    assert_freqs(&m, &want.iter().copied().enumerate().collect::<Vec<_>>());
    let MassNormalisation::Rescaled {
        modal_masses: generalised_mass,
    } = &rep.mass_normalisation
    else {
        panic!("{:?}", rep.mass_normalisation)
    };
    let gm = [
        8.801022E-03,
        8.801022E-03,
        1.383258E-02,
        1.383258E-02,
        3.668128E-03,
        1.334596E-02,
        1.790228E-02,
        1.790228E-02,
        2.216687E-02,
        2.216687E-02,
    ];
    assert_eq!(generalised_mass.as_slice(), &gm);
    // Grid 11 T3 is 1.0 in mode 1 (NORM=MAX); rescaled by 1/sqrt(gm).
    let v = m.mode_shape(11, Dof::Z).unwrap()[0];
    assert!(close(v, 1.0 / gm[0].sqrt(), 1e-12), "{v}");
    // Grid 1 clamped, grid 12 unconnected: all zero.
    for g in [1, 12] {
        for d in Dof::ALL {
            assert!(m.mode_shape(g, d).unwrap().iter().all(|&x| x == 0.0));
        }
    }
    let c = m.coordinates().expect("GRID echo gives coordinates");
    assert_eq!(c[m.node_index(12).unwrap()], [5.49607, 0.0, 0.0]);
    assert!(rep.local_cd_grids.is_empty());
    assert!(m.rigid_body_modes().is_empty());
    assert_eq!(rep.coordinate_systems, CoordinateSystems::Global);
}

#[test]
fn mode_solid_shell_bar_mass_normalised_without_echo() {
    let (m, rep) = f06("mode_solid_shell_bar.f06");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (25, 6, 3));
    assert_freqs(&m, &[(0, 71.26832), (1, 75.95746), (2, 125.7872)]);
    assert_eq!(rep.mass_normalisation, MassNormalisation::Stated);
    assert!(m.coordinates().is_none(), "ECHO = NONE: no GRID cards");
    assert!(rep.notes.iter().any(|n| n.contains("no GRID cards")));
    for g in 22..=25 {
        for d in Dof::ALL {
            assert!(m.mode_shape(g, d).unwrap().iter().all(|&x| x == 0.0), "grid {g}");
        }
    }
    for g in 5..=13 {
        for d in [Dof::Rx, Dof::Ry, Dof::Rz] {
            assert!(m.mode_shape(g, d).unwrap().iter().all(|&x| x == 0.0), "grid {g}");
        }
    }
    // A value of mode 3 (taken from its vector table, not the kinetic-energy table).
    assert_eq!(m.mode_shape(1, Dof::X).unwrap()[2], -3.676105E-01);
    assert_eq!(m.mode_shape(6, Dof::Y).unwrap()[2], 8.138672E-01);
}

#[test]
fn crop_local_output_system_is_rotated_to_basic() {
    let (m, rep) = f06("crop.f06");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (17, 6, 5));
    assert_freqs(
        &m,
        &[
            (0, 4.612711),
            (1, 11.69717),
            (2, 33.06583),
            (3, 43.12386),
            (4, 71.32120),
        ],
    );
    assert_eq!(rep.mass_normalisation, MassNormalisation::Stated);
    assert_eq!(
        rep.local_cd_grids,
        vec![LocalCdGrid {
            grid: 10404,
            cd: 111,
            handling: CdHandling::RotatedToBasic
        }]
    );
    assert_eq!(rep.format, Format::NastranF06);
    assert_eq!(
        rep.coordinate_systems,
        CoordinateSystems::TransformedToGlobal { nodes: vec![10404] }
    );
    // Printed in CORD2R 111 as T2 = 1.566373, T3 = 0; local y = global -Z,
    // local z = global Y. In basic it moves in Z like its neighbours.
    assert!(close(m.mode_shape(10404, Dof::Z).unwrap()[0], -1.566373, 1e-12));
    assert!(m.mode_shape(10404, Dof::Y).unwrap()[0].abs() < 1e-12);
    assert!(close(m.mode_shape(10404, Dof::Rx).unwrap()[0], -1.563803E-02, 1e-12));
    assert!(close(m.mode_shape(10404, Dof::Ry).unwrap()[0], 1.190655E-02, 1e-12));
    assert_eq!(m.mode_shape(10403, Dof::Z).unwrap()[0], -1.304427);
    let c = m.coordinates().unwrap();
    assert_eq!(c[m.node_index(10404).unwrap()], [100.0, 100.0, 0.0]);
    assert_eq!(c[m.node_index(10101).unwrap()], [30.0, 0.0, 0.0]);
}

#[test]
fn buckled_is_normal_modes_with_page_breaks_and_local_systems() {
    let (m, rep) = f06("buckled.f06");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (72, 6, 15));
    assert_freqs(
        &m,
        &[
            (0, 0.0),
            (1, 1.932836),
            (2, 2.110310),
            (3, 3.620916),
            (4, 3.875110),
            (5, 5.854200),
            (14, 18.13819),
        ],
    );
    assert_eq!(rep.mass_normalisation, MassNormalisation::Stated);
    assert_eq!(m.rigid_body_modes(), vec![1]);
    assert!(rep.notes.iter().any(|n| n == "rigid-body modes (frequency 0): [1]"));
    let mut cd: Vec<(u64, u32)> = rep.local_cd_grids.iter().map(|g| (g.grid, g.cd)).collect();
    cd.sort();
    assert_eq!(cd, vec![(43, 222), (8035, 111), (8041, 111)]);
    assert!(rep
        .local_cd_grids
        .iter()
        .all(|g| g.handling == CdHandling::RotatedToBasic));
    let CoordinateSystems::TransformedToGlobal { nodes } = &rep.coordinate_systems else {
        panic!("{:?}", rep.coordinate_systems)
    };
    let mut nodes = nodes.clone();
    nodes.sort();
    assert_eq!(nodes, vec![43, 8035, 8041]);
    // Ids 1-63 and 8001-8041 (those printed), the last row after the page break.
    assert!(m.node_index(63).is_ok() && m.node_index(8041).is_ok());
    assert!(m
        .node_ids()
        .iter()
        .all(|&g| (1..=63).contains(&g) || (8001..=8041).contains(&g)));
    // Mode 1 (rigid body) grid 1 T3 is printed -1.143947E-02 (CD = 0).
    assert_eq!(m.mode_shape(1, Dof::Z).unwrap()[0], -1.143947E-02);
}

#[test]
fn ha144ds_rigid_body_modes_and_varying_generalised_mass() {
    let (m, rep) = f06("ha144ds.f06");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (14, 6, 21));
    assert_eq!(m.mode_numbers(), &(1..=21).collect::<Vec<u32>>()[..]);
    assert_freqs(
        &m,
        &[
            (0, 0.0),
            (1, 0.0),
            (2, 0.0),
            (3, 9.830175),
            (4, 18.23395),
            (5, 36.60172),
            (6, 42.89482),
            (20, 1804.011),
        ],
    );
    assert_eq!(m.rigid_body_modes(), vec![1, 2, 3]);
    let MassNormalisation::Rescaled {
        modal_masses: generalised_mass,
    } = &rep.mass_normalisation
    else {
        panic!("{:?}", rep.mass_normalisation)
    };
    assert_eq!(
        &generalised_mass[..5],
        &[250.2021, 250.2021, 94.34031, 45.95222, 150.5968]
    );
    assert_eq!(generalised_mass[20], 2.048653);
    // Mode 1 grid 90 T1 = 1.0 as printed (MAX), rescaled by 1/sqrt(250.2021).
    assert!(close(
        m.mode_shape(90, Dof::X).unwrap()[0],
        1.0 / 250.2021f64.sqrt(),
        1e-12
    ));
}

#[test]
fn format_detection_uses_content() {
    for f in [
        "beam_modes.f06",
        "mode_solid_shell_bar.f06",
        "crop.f06",
        "buckled.f06",
        "ha144ds.f06",
    ] {
        let b = fixture(f);
        let head = &b[..b.len().min(4096)];
        assert!(nastran::looks_like_f06(head), "{f}");
        assert!(!nastran::looks_like_pch(head), "{f}");
    }
    for f in ["beam_modes.pch", "two_subcases.pch"] {
        let b = fixture(f);
        assert!(nastran::looks_like_pch(&b[..b.len().min(4096)]), "{f}");
        assert!(!nastran::looks_like_f06(&b[..b.len().min(4096)]), "{f}");
    }
    assert!(!nastran::looks_like_f06(b"    1C\n    2C  \n"));
    assert!(!nastran::looks_like_pch(b"hello"));
}

#[test]
fn buckling_run_is_rejected() {
    let err = nastran::read_f06(Cursor::new(fixture("synthetic_sol105.f06"))).unwrap_err();
    let FeReadError::NotNormalModes { line, reason } = &err else {
        panic!("{err}")
    };
    assert_eq!(*line, 1, "{err}");
    assert!(reason.contains("SOL 105"), "{err}");
}

fn text(name: &str) -> String {
    String::from_utf8(fixture(name)).unwrap()
}

fn read_str(s: &str) -> Result<(ModalModel, nastran::ReadReport), FeReadError> {
    nastran::read_f06(Cursor::new(s.as_bytes().to_vec()))
}

#[test]
fn truncated_f06_says_what_is_missing() {
    let t = text("crop.f06");
    // Cut inside the last eigenvector table (after its 5th row).
    let lines: Vec<&str> = t.lines().collect();
    let title = lines.iter().position(|l| l.contains("N O .          5")).unwrap();
    let cut = lines[..title + 8].join("\n");
    match read_str(&cut).unwrap_err() {
        FeReadError::Truncated { line, expected } => {
            assert_eq!(line, title + 8);
            assert!(expected.contains("eigenvector 5"), "{expected}");
        }
        e => panic!("{e}"),
    }
    // Cut before the last table: mode 5 of the eigenvalue table has no vector.
    let cut = lines[..title - 2].join("\n");
    match read_str(&cut).unwrap_err() {
        FeReadError::Truncated { expected, .. } => {
            assert!(expected.contains("mode 5"), "{expected}")
        }
        e => panic!("{e}"),
    }
}

#[test]
fn nan_wrong_columns_duplicates_and_missing_modes() {
    let t = text("crop.f06");
    let lines: Vec<&str> = t.lines().collect();
    let row = lines
        .iter()
        .position(|l| l.trim_start().starts_with("10102      G"))
        .unwrap();
    let edit = |i: usize, new: &str| {
        let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        v[i] = new.to_string();
        v.join("\n")
    };
    // NaN.
    let bad = edit(row, &lines[row].replace("-2.682208E-03", "NaN"));
    match read_str(&bad).unwrap_err() {
        FeReadError::Invalid { line, message } => {
            assert_eq!(line, row + 1);
            assert!(message.contains("non-finite"), "{message}");
        }
        e => panic!("{e}"),
    }
    // Wrong columns: a row with 5 components.
    let bad = edit(row, &lines[row].replace("-6.512418E-04", ""));
    match read_str(&bad).unwrap_err() {
        FeReadError::Parse { line, expected, .. } => {
            assert_eq!(line, row + 1);
            assert!(expected.contains("6 components"), "{expected}");
        }
        e => panic!("{e}"),
    }
    // Duplicate grid.
    let bad = edit(row, lines[row - 1]);
    match read_str(&bad).unwrap_err() {
        FeReadError::Invalid { line, message } => {
            assert_eq!(line, row + 1);
            assert!(message.contains("twice"), "{message}");
        }
        e => panic!("{e}"),
    }
    // A mode missing in the middle: drop the title of vector 3.
    let t3 = lines.iter().position(|l| l.contains("N O .          3")).unwrap();
    let bad = edit(t3, "0");
    match read_str(&bad).unwrap_err() {
        FeReadError::Invalid { message, .. } => assert!(message.contains("mode 3"), "{message}"),
        e => panic!("{e}"),
    }
    // Mixed grid counts: one grid fewer in mode 2.
    let t2 = lines.iter().position(|l| l.contains("N O .          2")).unwrap();
    let mut v: Vec<&str> = lines.clone();
    v.remove(t2 + 4);
    match read_str(&v.join("\n")).unwrap_err() {
        FeReadError::Invalid { line, message } => {
            assert_eq!(line, t2 + 1);
            assert!(message.contains("16 grids, expected 17"), "{message}");
        }
        e => panic!("{e}"),
    }
    // Not an f06 at all.
    assert!(matches!(
        read_str("hello\nworld\n"),
        Err(FeReadError::NoModes { lines: 2, .. })
    ));
}

#[test]
fn pch_reads_punched_beam_modes() {
    let (p, rep) = nastran::read_pch(Cursor::new(fixture("beam_modes.pch"))).unwrap();
    assert_eq!((p.n_nodes(), p.dofs().len(), p.n_modes()), (12, 6, 3));
    assert_freqs(&p, &[(0, 456.6603), (1, 456.6603), (2, 2674.588)]);
    assert!(matches!(rep.mass_normalisation, MassNormalisation::Unknown));
    assert!(p.coordinates().is_none());
    // Same vectors as the f06 (which the f06 reader rescaled by 1/sqrt(gm)).
    let (f, frep) = f06("beam_modes.f06");
    let MassNormalisation::Rescaled {
        modal_masses: generalised_mass,
    } = frep.mass_normalisation
    else {
        panic!()
    };
    for &g in p.node_ids() {
        for d in Dof::ALL {
            let a = p.mode_shape(g, d).unwrap();
            let b = f.mode_shape(g, d).unwrap();
            for j in 0..3 {
                let printed = b[j] * generalised_mass[j].sqrt();
                assert!(
                    close(a[j], printed, 1e-9) || (a[j] - printed).abs() < 1e-20,
                    "grid {g} {d} mode {}",
                    j + 1
                );
            }
        }
    }
    // Mode 3 is punched with 18-character values that run together.
    assert_eq!(p.mode_shape(2, Dof::X).unwrap()[2], -1.70477e-17);
    assert_eq!(p.mode_shape(2, Dof::Rx).unwrap()[2], -1.236536e-16);
    assert_eq!(p.mode_shape(2, Dof::Ry).unwrap()[2], -4.893741e-2);
}

#[test]
fn pch_subcases_and_clamped_eigenvalue() {
    let (p, rep) = nastran::read_pch(Cursor::new(fixture("two_subcases.pch"))).unwrap();
    assert_eq!((p.n_nodes(), p.n_modes()), (2, 2));
    assert_eq!(p.node_ids(), &[101, 102]);
    assert_eq!(p.frequencies_hz()[0], 0.0);
    assert!(close(
        p.frequencies_hz()[1],
        3.9478418e5f64.sqrt() / (2.0 * std::f64::consts::PI),
        1e-12
    ));
    assert_eq!(p.rigid_body_modes(), vec![1]);
    assert_eq!(rep.format, Format::NastranPunch);
    assert!(rep.notes.iter().any(|n| n.contains("clamped to 0")), "{:?}", rep.notes);
    assert!(
        rep.notes.iter().any(|n| n.contains("subcases [2] skipped")),
        "{:?}",
        rep.notes
    );
    assert_eq!(p.mode_shape(101, Dof::Z).unwrap(), &[0.5, -0.5]);
}

#[test]
fn bad_pch_files() {
    let t = text("beam_modes.pch");
    let lines: Vec<&str> = t.lines().collect();
    let n = lines.len();
    // Truncated before the last -CONT- record.
    match nastran::read_pch(Cursor::new(lines[..n - 1].join("\n"))).unwrap_err() {
        FeReadError::Truncated { line, expected } => {
            assert_eq!(line, n - 1);
            assert!(expected.contains("-CONT-"), "{expected}");
        }
        e => panic!("{e}"),
    }
    // Truncated after a whole grid: mode 3 short of grids.
    match nastran::read_pch(Cursor::new(lines[..n - 2].join("\n"))).unwrap_err() {
        FeReadError::Truncated { expected, .. } => {
            assert!(expected.contains("12 grids"), "{expected}")
        }
        e => panic!("{e}"),
    }
    // A -CONT- record missing in the middle.
    let first_g = lines.iter().position(|l| l.contains("       G ")).unwrap();
    let mut v = lines.clone();
    v.remove(first_g + 1);
    match nastran::read_pch(Cursor::new(v.join("\n"))).unwrap_err() {
        FeReadError::Parse { line, expected, .. } => {
            assert_eq!(line, first_g + 2);
            assert!(expected.contains("-CONT-"), "{expected}");
        }
        e => panic!("{e}"),
    }
    // NaN in a value.
    let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    v[first_g] = v[first_g].replacen("0.000000E+00", "         NaN", 1);
    match nastran::read_pch(Cursor::new(v.join("\n"))).unwrap_err() {
        FeReadError::Invalid { line, .. } => assert_eq!(line, first_g + 1),
        e => panic!("{e}"),
    }
    // Only element forces: no modes.
    let forces: Vec<&str> = lines.iter().take(14).copied().collect();
    assert!(matches!(
        nastran::read_pch(Cursor::new(forces.join("\n"))),
        Err(FeReadError::NoModes { .. })
    ));
}

#[test]
fn never_panics_on_prefixes_and_garbage() {
    for f in ["crop.f06", "beam_modes.pch", "synthetic_sol105.f06"] {
        let b = fixture(f);
        for cut in (0..b.len()).step_by(61) {
            let _ = nastran::read_f06(Cursor::new(&b[..cut]));
            let _ = nastran::read_pch(Cursor::new(&b[..cut]));
        }
    }
    let garbage: Vec<u8> = (0..5000u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    let _ = nastran::read_f06(Cursor::new(&garbage));
    let _ = nastran::read_pch(Cursor::new(&garbage));
}

#[test]
fn read_model_returns_the_readers_own_report() {
    for name in ["crop.f06", "buckled.f06", "beam_modes.pch"] {
        let path = format!("{}/../../tests/fixtures/nastran/{name}", env!("CARGO_MANIFEST_DIR"));
        let (m, rep) = modal_core::io::read_model(&path).unwrap();
        let (m2, rep2) = if name.ends_with(".pch") {
            nastran::read_pch(Cursor::new(fixture(name))).unwrap()
        } else {
            nastran::read_f06(Cursor::new(fixture(name))).unwrap()
        };
        assert_eq!(rep, rep2, "{name}");
        assert_eq!(m.shapes(), m2.shapes(), "{name}");
    }
}
