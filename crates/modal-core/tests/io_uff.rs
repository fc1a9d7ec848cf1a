//! UFF reader and writer against the real fixture files (see
//! `tests/fixtures/ORIGIN.md`) and against broken input.

use modal_core::io::uff::{read_uff, write_uff};
use modal_core::io::{read_model, CoordinateSystems, Format, IoError, MassNormalisation, ReadReport};
use modal_core::model::{Dof, ModalModel};

fn fixture(name: &str) -> String {
    format!("{}/../../tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn read(name: &str) -> (ModalModel, ReadReport) {
    read_model(fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

fn max_abs(m: &ModalModel, j: usize) -> f64 {
    let n = m.n_modes();
    m.shapes().iter().skip(j).step_by(n).fold(0.0f64, |a, v| a.max(v.abs()))
}

#[test]
fn uff55_translation_three_modes_of_four_nodes() {
    let (m, r) = read("uff55_translation.uff");
    assert_eq!(r.format, Format::Uff);
    assert_eq!(
        (m.n_nodes(), m.dofs(), m.n_modes()),
        (4, &[Dof::X, Dof::Y, Dof::Z][..], 3)
    );
    assert_eq!(m.node_ids(), &[1, 2, 3, 4]);
    assert_eq!(m.mode_numbers(), &[1, 2, 3]);
    for (f, e) in m.frequencies_hz().iter().zip([10.0, 12.0, 13.0]) {
        assert!(close(*f, e, 1e-12));
    }
    assert_eq!(r.mass_normalisation, MassNormalisation::Unknown);
    assert_eq!(r.coordinate_systems, CoordinateSystems::Global);
    assert!(r.notes.iter().any(|n| n.contains("damping ratio 0")));
    assert_eq!(m.damping(), &[0.0; 3]);
    assert!(m.coordinates().is_none());
    // T1 = T2 = T3 at every node (the file's random test values).
    for id in 1..=4 {
        let x = m.mode_shape(id, Dof::X).unwrap();
        assert_eq!(x, m.mode_shape(id, Dof::Y).unwrap());
        assert_eq!(x, m.mode_shape(id, Dof::Z).unwrap());
    }
    assert_eq!(m.mode_shape(1, Dof::X).unwrap(), &[-1.46518, 1.82904, -0.634670]);
    assert_eq!(m.mode_shape(4, Dof::Z).unwrap()[2], -0.795555);
}

#[test]
fn uff55_translation_rotation_one_mode_without_number() {
    let (m, r) = read("uff55_translation_rotation.uff");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (43, 6, 1));
    assert_eq!(m.node_ids().first(), Some(&1));
    assert_eq!(m.node_ids().last(), Some(&43));
    assert!(close(m.frequencies_hz()[0], 97.013, 1e-12));
    // The file's mode number is 0 ("not stated"): numbered 1, with a note.
    assert_eq!(m.mode_numbers(), &[1]);
    assert!(r.notes.iter().any(|n| n.contains("mode numbers not stated")));
    assert_eq!(r.mass_normalisation, MassNormalisation::Unknown);
    assert_eq!(m.damping(), &[0.0]);
    let max_t1 = m
        .node_ids()
        .iter()
        .map(|&id| m.mode_shape(id, Dof::X).unwrap()[0].abs())
        .fold(0.0, f64::max);
    assert_eq!(max_t1, 1.0);
    assert_eq!(m.mode_shape(1, Dof::X).unwrap(), &[5.3569e-02]);
    for &id in m.node_ids() {
        for d in [Dof::Rx, Dof::Ry, Dof::Rz] {
            assert_eq!(m.mode_shape(id, d).unwrap(), &[0.0]);
        }
    }
}

#[test]
fn permas_2411_2414_plate() {
    let (m, r) = read("2411_and_2414.uff");
    assert_eq!((m.n_nodes(), m.dofs(), m.n_modes()), (441, &Dof::ALL[..], 10));
    assert_eq!(m.mode_numbers(), &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]);
    let expect = [
        0.956363, 2.34163, 5.88075, 7.50675, 8.54122, 14.9563, 17.0424, 17.818, 19.7208, 25.7643,
    ];
    for (f, e) in m.frequencies_hz().iter().zip(expect) {
        assert!(close(*f, e, 1e-12), "{f} vs {e}");
    }
    assert_eq!(r.mass_normalisation, MassNormalisation::Unknown);
    assert!(r.notes.iter().any(|n| n.contains("no modal mass")));
    assert_eq!(r.coordinate_systems, CoordinateSystems::Global);
    assert!(r.notes.iter().any(|n| n.contains("dataset 2412")));
    // 21 x 21 nodes at 0.05 spacing in z = 0.
    let c = m.coordinates().unwrap();
    assert!(c
        .iter()
        .all(|p| p[2] == 0.0 && (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1])));
    assert_eq!(c[0], [1.0, 0.0, 0.0]);
    assert_eq!(c[440], [0.0, 1.0, 0.0]);
    // The 21 nodes of the x = 0 edge are zero in every mode.
    let edge: Vec<u64> = m
        .node_ids()
        .iter()
        .zip(c)
        .filter(|(_, p)| p[0] == 0.0)
        .map(|(&id, _)| id)
        .collect();
    assert_eq!(edge.len(), 21);
    for id in edge {
        for d in Dof::ALL {
            assert!(m.mode_shape(id, d).unwrap().iter().all(|&v| v == 0.0));
        }
    }
    // Largest component of every mode is exactly 1.
    for j in 0..10 {
        assert_eq!(max_abs(&m, j), 1.0, "mode {}", j + 1);
    }
    assert_eq!(m.mode_shape(1, Dof::Ry).unwrap()[0], 1.0);
    assert_eq!(m.mode_shape(1, Dof::Z).unwrap()[0], -7.08571e-01);
}

#[test]
fn nx_local_systems_units_and_complex_data() {
    let (m, r) = read("NX_simulation_output.uff");
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (18, 3, 176));
    assert_eq!(&m.node_ids()[..3], &[3992, 9581, 9592]);
    assert_eq!(m.node_ids()[17], 9761);
    assert_eq!(m.mode_numbers()[175], 176);
    let f = m.frequencies_hz();
    for (f, e) in f.iter().zip([23383.2, 23384.1, 37317.1, 54308.9, 54313.4, 60860.4]) {
        assert!(close(*f, e, 1e-12));
    }
    assert!(close(f[175], 449992.0, 1e-12));
    // Modal mass 1 in every mode.
    assert_eq!(r.mass_normalisation, MassNormalisation::Stated);
    // Node n in CSn: everything transformed to global, and said so.
    match &r.coordinate_systems {
        CoordinateSystems::TransformedToGlobal { nodes } => assert_eq!(nodes.len(), 18),
        other => panic!("{other:?}"),
    }
    assert!(r.notes.iter().any(|n| n.contains("mm (milli-newton)")));
    // Coordinates in metres: a slender rod along global -x.
    let c = m.coordinates().unwrap();
    let i = m.node_index(3992).unwrap();
    assert!(
        (c[i][0] + 0.039683).abs() < 1e-6 && (c[i][1] + 0.020921).abs() < 1e-6 && (c[i][2] - 0.013101).abs() < 1e-6
    );
    for p in c {
        assert!(
            (-0.0397..-0.001).contains(&p[0]) && (-0.022..-0.020).contains(&p[1]) && (0.012..0.0145).contains(&p[2]),
            "{p:?}"
        );
    }
    // Mode 1 is a planar bending mode: global z only (local y at 3992 = 13.0354).
    for &id in m.node_ids() {
        let (x, y, z) = (
            m.mode_shape(id, Dof::X).unwrap()[0],
            m.mode_shape(id, Dof::Y).unwrap()[0],
            m.mode_shape(id, Dof::Z).unwrap()[0],
        );
        assert!(
            x.abs() < 1e-5 * z.abs().max(1.0) && y.abs() < 1e-4 * z.abs().max(1.0),
            "{id}: {x} {y} {z}"
        );
    }
    assert!((m.mode_shape(3992, Dof::Z).unwrap()[0] - 13.0354).abs() < 1e-3);
}

#[test]
fn every_fixture_survives_a_write_read_round_trip() {
    for name in [
        "uff55_translation.uff",
        "uff55_translation_rotation.uff",
        "2411_and_2414.uff",
        "NX_simulation_output.uff",
    ] {
        let (m, _) = read(name);
        let mut buf = Vec::new();
        write_uff(&m, &mut buf).unwrap();
        let (b, r) = read_uff(&buf[..]).unwrap();
        assert_eq!(r.mass_normalisation, MassNormalisation::Stated, "{name}");
        assert_eq!(
            (b.node_ids(), b.dofs(), b.mode_numbers()),
            (m.node_ids(), m.dofs(), m.mode_numbers())
        );
        for (x, y) in b.shapes().iter().zip(m.shapes()) {
            assert!((x - y).abs() <= 5e-6 * y.abs() + 1e-300, "{name}: {x} vs {y}");
        }
        for (x, y) in b.frequencies_hz().iter().zip(m.frequencies_hz()) {
            assert!(close(*x, y, 5e-6));
        }
        match (b.coordinates(), m.coordinates()) {
            (Some(p), Some(q)) => assert_eq!(p, q),
            (None, None) => {}
            _ => panic!("{name}: coordinates lost"),
        }
    }
}

// ---------------------------------------------------------------- bad files

const GOOD: &str = "    -1
  2411
         1         0         0        11
   0.0000000000000000D+00   0.0000000000000000D+00   0.0000000000000000D+00
         2         0         0        11
   1.0000000000000000D+00   0.0000000000000000D+00   0.0000000000000000D+00
    -1
    -1
    55
NONE
NONE
NONE
NONE
NONE
         1         2         2         8         2         3
         2         4         1         1
  1.00000e+01  1.00000e+00  1.00000e-02  0.00000e+00
         1
  1.00000e+00  2.00000e+00  3.00000e+00
         2
  4.00000e+00  5.00000e+00  6.00000e+00
    -1
    -1
    55
NONE
NONE
NONE
NONE
NONE
         1         2         2         8         2         3
         2         4         1         2
  2.00000e+01  1.00000e+00  2.00000e-02  0.00000e+00
         2
  1.00000e+00  2.00000e+00  3.00000e+00
         1
  4.00000e+00  5.00000e+00  6.00000e+00
    -1
";

fn parse_err(text: &str) -> (usize, String) {
    match read_uff(text.as_bytes()) {
        Err(IoError::Parse { line, expected, found }) => (line, format!("{expected} / {found}")),
        Err(e) => panic!("not a parse error: {e}"),
        Ok(_) => panic!("accepted a bad file"),
    }
}

#[test]
fn the_good_file_reads() {
    let (m, r) = read_uff(GOOD.as_bytes()).unwrap();
    assert_eq!(m.mode_shape(1, Dof::Z).unwrap(), &[3.0, 6.0]);
    assert_eq!(m.mode_shape(2, Dof::X).unwrap(), &[4.0, 1.0]);
    assert_eq!(m.damping(), &[0.01, 0.02]);
    assert_eq!(r.mass_normalisation, MassNormalisation::Stated);
    assert_eq!(m.coordinates().unwrap()[1], [1.0, 0.0, 0.0]);
}

#[test]
fn truncated_files_name_the_missing_record() {
    let lines: Vec<&str> = GOOD.lines().collect();
    // Every cut but the one after mode 1's closing line (a complete file).
    for cut in (1..lines.len() - 1).filter(|&c| c != 22) {
        let text = lines[..cut].join("\n");
        assert!(read_uff(text.as_bytes()).is_err(), "cut after line {cut} accepted");
    }
    let (line, msg) = parse_err(&lines[..20].join("\n"));
    assert_eq!(line, 21);
    assert!(
        msg.contains("3 values for node 2") && msg.contains("end of file"),
        "{msg}"
    );
    let (line, msg) = parse_err(&lines[..21].join("\n"));
    assert_eq!(line, 22, "{msg}");
    assert!(msg.contains("closing dataset 55"), "{msg}");
}

#[test]
fn wrong_columns_nan_and_bad_numbers() {
    let (line, msg) = parse_err(&GOOD.replace(
        "  4.00000e+00  5.00000e+00  6.00000e+00\n    -1\n    -1",
        "  4.00000e+00  5.00000e+00\n    -1\n    -1",
    ));
    assert_eq!(line, 22);
    assert!(msg.contains("3 values for node 2 (have 2)"), "{msg}");
    let (line, msg) = parse_err(&GOOD.replacen(
        "  1.00000e+00  2.00000e+00  3.00000e+00",
        "  1.00000e+00  2.00000e+00  3.00000e+00  4.0",
        1,
    ));
    assert_eq!(line, 19);
    assert!(msg.contains("4 values"), "{msg}");
    let (line, msg) = parse_err(&GOOD.replacen("  2.00000e+00  3.00000e+00", "  NaN  3.00000e+00", 1));
    assert_eq!(line, 19);
    assert!(msg.contains("finite") && msg.contains("NaN"), "{msg}");
    let (line, msg) = parse_err(&GOOD.replacen("  2.00000e+00  3.00000e+00", "  2.0x0e+00  3.00000e+00", 1));
    assert_eq!(line, 19);
    assert!(msg.contains("2.0x0e+00"), "{msg}");
    let (line, msg) = parse_err(&GOOD.replacen(
        "         2         4         1         1",
        "         2         4         1         x",
        1,
    ));
    assert_eq!(line, 16);
    assert!(msg.contains("record 7"), "{msg}");
    let (line, _) = parse_err(&GOOD.replacen("  1.00000e+01  1.00000e+00", "  1.00000e+01  -1.00000e+00", 1));
    assert_eq!(line, 8, "the dataset start");
    let (line, msg) = parse_err(&format!("garbage\n{GOOD}"));
    assert_eq!(line, 1);
    assert!(msg.contains("garbage"));
}

#[test]
fn duplicate_nodes_missing_nodes_and_mixed_dofs() {
    // A node twice in the first mode.
    let (line, msg) = parse_err(&GOOD.replacen("         2\n  4.00000e+00", "         1\n  4.00000e+00", 1));
    assert_eq!(line, 20);
    assert!(msg.contains("node 1 is repeated"), "{msg}");
    // A node twice in the geometry.
    let (line, msg) = parse_err(&GOOD.replacen(
        "         2         0         0        11",
        "         1         0         0        11",
        1,
    ));
    assert_eq!(line, 5);
    assert!(msg.contains("duplicate"), "{msg}");
    // Mode 2 lacks node 1.
    let bad = GOOD.replacen(
        "         1\n  4.00000e+00  5.00000e+00  6.00000e+00\n    -1\n",
        "    -1\n",
        1,
    );
    let (line, msg) = parse_err(&bad);
    assert_eq!(line, 35);
    assert!(msg.contains("e.g. node 1") && msg.contains("1 nodes"), "{msg}");
    // Mode 2 has a node mode 1 does not.
    let (line, msg) = parse_err(&GOOD.replacen("         2\n  1.00000e+00", "         3\n  1.00000e+00", 1));
    assert_eq!(line, 33);
    assert!(msg.contains("node 3"), "{msg}");
    // The same mode twice.
    let (line, msg) = parse_err(&GOOD.replacen(
        "         2         4         1         2",
        "         2         4         1         1",
        1,
    ));
    assert_eq!(line, 23);
    assert!(msg.contains("mode 1 was given before"), "{msg}");
    // Mode 2 with 6 DOF after a 3-DOF mode 1.
    let six = GOOD.replacen(
        "         1         2         2         8         2         3\n         2         4         1         2",
        "         1         2         3         8         2         6\n         2         4         1         2",
        1,
    );
    let (line, msg) = parse_err(&six);
    assert_eq!(line, 30);
    assert!(msg.contains("3 values per node, as the first mode (line 15)"), "{msg}");
}

#[test]
fn a_file_without_modes_says_what_it_holds() {
    let text = GOOD.split("    -1\n    -1\n    55").next().unwrap().to_string() + "    -1\n";
    let (line, msg) = parse_err(&text);
    assert_eq!(line, 7);
    assert!(msg.contains("normal-mode dataset") && msg.contains("none"), "{msg}");
    let (_, msg) = parse_err("    -1\n   151\nx\n    -1\n");
    assert!(msg.contains("1 x dataset 151"), "{msg}");
    assert!(matches!(
        read_uff(&b"    -1\n    58b     1     1\n"[..]),
        Err(IoError::Unsupported { .. })
    ));
}
