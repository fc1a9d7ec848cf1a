//! CalculiX frd/dat reader against files written by ccx 2.20 (decks in
//! tests/fixtures/calculix and tests/fixtures/bracket; the bracket's results are
//! in crates/modal-cli/data, which embeds them) and broken variants.

use modal_core::io::calculix::{self, FeReadError, MassNormalisation};
use modal_core::model::Dof;
use std::io::Cursor;

fn fixture(path: &str) -> Vec<u8> {
    let p = format!("{}/../../tests/fixtures/{path}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn text(path: &str) -> String {
    String::from_utf8(fixture(path)).unwrap()
}

#[test]
fn cantilever_frd_and_dat() {
    let frd = fixture("calculix/cantilever.frd");
    let (m, rep) = calculix::read_frd(Cursor::new(&frd)).unwrap();
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (68, 3, 4));
    assert_eq!(m.dofs(), &[Dof::X, Dof::Y, Dof::Z]);
    assert_eq!(m.mode_numbers(), &[1, 2, 3, 4]);
    assert_eq!(rep.mass_normalisation, MassNormalisation::Stated);
    let f = m.frequencies_hz();
    for (got, want) in f.iter().zip([427.0488, 841.8437, 2655.206, 5077.540]) {
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }
    // Clamped face x = 0 does not move; coordinates come from the node block.
    let c = m.coordinates().unwrap();
    for (i, id) in m.node_ids().iter().enumerate() {
        if c[i][0] == 0.0 {
            for d in [Dof::X, Dof::Y, Dof::Z] {
                assert!(m.mode_shape(*id, d).unwrap().iter().all(|&v| v == 0.0));
            }
        }
    }
    let (m2, rep2) =
        calculix::read_frd_with_dat(Cursor::new(&frd), Cursor::new(fixture("calculix/cantilever.dat"))).unwrap();
    assert_eq!(m2.shapes(), m.shapes());
    assert!(
        rep2.notes.iter().any(|n| n.contains("checked against the .dat")),
        "{:?}",
        rep2.notes
    );
    let dat = calculix::read_dat_modes(Cursor::new(fixture("calculix/cantilever.dat"))).unwrap();
    assert_eq!(dat.len(), 4);
    assert_eq!(dat[0].eigenvalue, 0.7199705E+07);
    assert!(dat[0].participation.is_some() && dat[0].effective_mass.is_some());
}

#[test]
fn bracket_frd_and_dat() {
    let (m, rep) = calculix::read_frd_with_dat(
        Cursor::new(fixture("../../crates/modal-cli/data/bracket.frd")),
        Cursor::new(fixture("../../crates/modal-cli/data/bracket.dat")),
    )
    .unwrap();
    assert_eq!((m.n_nodes(), m.dofs().len(), m.n_modes()), (1430, 3, 10));
    assert_eq!(rep.mass_normalisation, MassNormalisation::Stated);
    let want = [
        37.03705, 76.88702, 146.9410, 335.5795, 776.9675, 979.1817, 1061.534, 1530.595, 1726.511, 1876.929,
    ];
    for (got, w) in m.frequencies_hz().iter().zip(want) {
        assert!((got - w).abs() < 2e-6 * w, "{got} vs {w}");
    }
    // Node 2 of mode 1: ` -1         2-3.83155E-03-1.97966E-03-1.15736E-02`.
    assert_eq!(m.mode_shape(2, Dof::X).unwrap()[0], -3.83155E-03);
    assert_eq!(m.mode_shape(2, Dof::Y).unwrap()[0], -1.97966E-03);
    assert_eq!(m.mode_shape(2, Dof::Z).unwrap()[0], -1.15736E-02);
    assert!(m.rigid_body_modes().is_empty());
    assert_eq!(rep.format, modal_core::io::Format::CalculixFrd);
}

#[test]
fn frd_detection() {
    for f in ["calculix/cantilever.frd", "../../crates/modal-cli/data/bracket.frd"] {
        assert!(calculix::looks_like_frd(&fixture(f)[..4096]), "{f}");
    }
    for f in [
        "calculix/cantilever.dat",
        "calculix/cantilever.inp",
        "nastran/crop.f06",
        "nastran/beam_modes.pch",
    ] {
        let b = fixture(f);
        assert!(!calculix::looks_like_frd(&b[..b.len().min(4096)]), "{f}");
    }
}

fn read(s: &str) -> Result<(modal_core::model::ModalModel, calculix::ReadReport), FeReadError> {
    calculix::read_frd(Cursor::new(s.as_bytes().to_vec()))
}

#[test]
fn broken_frd_files() {
    let t = text("calculix/cantilever.frd");
    let lines: Vec<&str> = t.lines().collect();
    let join = |v: &[&str]| v.join("\n");
    let disp: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.starts_with(" -4  DISP"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(disp.len(), 4);
    let row = disp[1] + 6; // a node record of mode 2
                           // Truncated inside a DISP block.
    match read(&join(&lines[..row])).unwrap_err() {
        FeReadError::Truncated { line, expected } => {
            assert_eq!(line, row);
            assert!(expected.contains("-3"), "{expected}");
        }
        e => panic!("{e}"),
    }
    // NaN.
    let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    v[row] = format!("{}         NaN{}", &lines[row][..13], &lines[row][25..]);
    match read(&v.join("\n")).unwrap_err() {
        FeReadError::Invalid { line, message } => {
            assert_eq!(line, row + 1);
            assert!(message.contains("non-finite"), "{message}");
        }
        e => panic!("{e}"),
    }
    // Wrong columns: a value missing.
    let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    v[row] = lines[row][..37].to_string();
    match read(&v.join("\n")).unwrap_err() {
        FeReadError::Parse { line, expected, .. } => {
            assert_eq!(line, row + 1);
            assert!(expected.contains("12-column"), "{expected}");
        }
        e => panic!("{e}"),
    }
    // Duplicate node.
    let mut v: Vec<&str> = lines.clone();
    v[row] = lines[row - 1];
    match read(&join(&v)).unwrap_err() {
        FeReadError::Invalid { line, message } => {
            assert_eq!(line, row + 1);
            assert!(message.contains("twice"), "{message}");
        }
        e => panic!("{e}"),
    }
    // Mixed node counts: one node fewer in mode 3.
    let mut v: Vec<&str> = lines.clone();
    v.remove(disp[2] + 6);
    match read(&join(&v)).unwrap_err() {
        FeReadError::Invalid { message, .. } => {
            assert!(message.contains("mode 3 has 67 nodes, expected 68"), "{message}")
        }
        e => panic!("{e}"),
    }
    // A mode missing: drop mode 2's block (its 1PSTEP record to its -3).
    let start = lines[..disp[1]]
        .iter()
        .rposition(|l| l.starts_with("    1PSTEP"))
        .unwrap();
    let end = disp[1] + lines[disp[1]..].iter().position(|l| l.starts_with(" -3")).unwrap();
    let v: Vec<&str> = lines[..start].iter().chain(&lines[end + 1..]).copied().collect();
    match read(&join(&v)).unwrap_err() {
        FeReadError::Invalid { message, .. } => {
            assert!(message.contains("mode 2 is missing"), "{message}")
        }
        e => panic!("{e}"),
    }
    // Duplicate node in the node block.
    let n1 = lines.iter().position(|l| l.starts_with(" -1         2")).unwrap();
    let mut v: Vec<&str> = lines.clone();
    v[n1] = lines[n1 - 1];
    assert!(matches!(read(&join(&v)), Err(FeReadError::Invalid { line, .. }) if line == n1 + 1));
    // Not an frd.
    assert!(matches!(read("hello\n"), Err(FeReadError::Parse { line: 1, .. })));
}

#[test]
fn dat_cross_checks() {
    let frd = fixture("calculix/cantilever.frd");
    // Another run's .dat: different number of modes.
    let err = calculix::read_frd_with_dat(
        Cursor::new(&frd),
        Cursor::new(fixture("../../crates/modal-cli/data/bracket.dat")),
    )
    .unwrap_err();
    assert!(matches!(err, FeReadError::Invalid { .. }), "{err}");
    // Effective mass inconsistent with mass-normalised vectors.
    let dat = text("calculix/cantilever.dat");
    let lines: Vec<&str> = dat.lines().collect();
    let eff = lines.iter().position(|l| l.contains("E F F E C T I V E")).unwrap();
    let row = eff
        + 1
        + lines[eff + 1..]
            .iter()
            .position(|l| l.trim_start().starts_with("1 "))
            .unwrap();
    let toks: Vec<&str> = lines[row].split_whitespace().collect();
    let doubled: Vec<String> = toks[1..]
        .iter()
        .map(|s| format!("{:.7E}", 2.0 * s.parse::<f64>().unwrap()))
        .collect();
    let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    v[row] = format!("      1   {}", doubled.join("   "));
    match calculix::read_frd_with_dat(Cursor::new(&frd), Cursor::new(v.join("\n"))).unwrap_err() {
        FeReadError::Invalid { message, .. } => {
            assert!(message.contains("generalised mass"), "{message}")
        }
        e => panic!("{e}"),
    }
}

#[test]
fn never_panics_on_prefixes_and_garbage() {
    let b = fixture("calculix/cantilever.frd");
    let d = fixture("calculix/cantilever.dat");
    for cut in (0..b.len()).step_by(37) {
        let _ = calculix::read_frd(Cursor::new(&b[..cut]));
    }
    for cut in (0..d.len()).step_by(7) {
        let _ = calculix::read_frd_with_dat(Cursor::new(&b), Cursor::new(&d[..cut]));
    }
    let garbage: Vec<u8> = b"    1C\n"
        .iter()
        .copied()
        .chain((0..4000u32).map(|i| (i.wrapping_mul(2654435761) >> 11) as u8))
        .collect();
    let _ = calculix::read_frd(Cursor::new(&garbage));
}
