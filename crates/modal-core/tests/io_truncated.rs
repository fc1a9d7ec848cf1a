//! Readers on files cut short and on a zip bomb (issue 16): a reader that
//! finds fewer records than the file's own structure implies says so in
//! `ReadReport::incomplete`, `ReadReport::strict` refuses it, and an NPZ
//! entry larger than its limit is refused from its header, before anything
//! is inflated.

use modal_core::io::npz::{npy_bytes, MAX_ENTRY};
use modal_core::io::{read_csv, read_model, read_npz, read_pch, write_csv, IoError};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::io::Write;
use std::path::Path;

fn fixture(rel: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(rel);
    std::fs::read_to_string(p).unwrap()
}

fn first_lines(text: &str, n: usize) -> String {
    text.split_inclusive('\n').take(n).collect()
}

#[test]
fn truncated_pch_reads_two_of_three_modes_and_says_so() {
    let full = fixture("nastran/beam_modes.pch");
    let (m, report) = read_pch(full.as_bytes()).unwrap();
    assert_eq!(m.n_modes(), 3);
    assert!(report.incomplete.is_empty(), "{:?}", report.incomplete);
    // Cut in the header of mode 3's eigenvector block.
    let n = full.lines().position(|l| l.contains("MODE =     3")).unwrap();
    let cut = first_lines(&full, n);
    let (m, report) = read_pch(cut.as_bytes()).unwrap();
    assert_eq!(m.n_modes(), 2);
    assert_eq!(report.incomplete.len(), 1, "{:?}", report.incomplete);
    let w = &report.incomplete[0];
    assert!(
        w.contains(&format!("line {n}")) && w.contains("after mode 2 is cut off"),
        "{w}"
    );
    match report.strict() {
        Err(e @ IoError::Incomplete { .. }) => assert!(e.to_string().contains("after mode 2 is cut off"), "{e}"),
        other => panic!("{other:?}"),
    }
    // Cut inside a number of the last record: no line end.
    let mid = &full[..full.trim_end().len() - 30];
    match read_pch(mid.as_bytes()) {
        Ok((_, r)) => assert!(
            r.incomplete.iter().any(|w| w.contains("no line end")),
            "{:?}",
            r.incomplete
        ),
        Err(e) => assert!(matches!(e, IoError::Truncated { .. } | IoError::Parse { .. }), "{e}"),
    }
}

#[test]
fn truncated_csv_reads_12_of_21_nodes_and_says_so() {
    let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    assert_eq!((beam.n_nodes(), beam.dofs().len()), (21, 1));
    let mut buf = Vec::new();
    write_csv(&beam, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with("# rows = 21\n"), "{text}");
    let (_, report) = read_csv(text.as_bytes()).unwrap();
    assert!(report.incomplete.is_empty(), "{:?}", report.incomplete);
    // rows line, header, freq_hz, damping, then 12 shape rows.
    let cut = first_lines(&text, 4 + 12);
    let (m, report) = read_csv(cut.as_bytes()).unwrap();
    assert_eq!(m.n_nodes(), 12);
    assert_eq!(report.incomplete.len(), 1, "{:?}", report.incomplete);
    let w = &report.incomplete[0];
    assert!(
        w.contains("line 1 states 21 shape rows") && w.contains("after 12"),
        "{w}"
    );
    assert!(matches!(report.strict(), Err(IoError::Incomplete { .. })));
    // More rows than stated: an error at the rows line.
    let more = text.replace("# rows = 21", "# rows = 20");
    match read_csv(more.as_bytes()) {
        Err(IoError::Invalid { line: 1, message }) => assert!(message.contains("21 shape rows"), "{message}"),
        other => panic!("{other:?}"),
    }
    // A hand-made table without a rows line, its last line cut inside the
    // mantissa of its last value: a number still, but not the file's.
    let cut = &text["# rows = 21\n".len()..text.rfind('e').unwrap() - 2];
    let (_, report) = read_csv(cut.as_bytes()).unwrap();
    assert!(
        report.incomplete.iter().any(|w| w.contains("no line end")),
        "{:?}",
        report.incomplete
    );
}

#[test]
fn npz_zip_bomb_is_refused_before_inflating() {
    // A 2 GiB zero-filled f8 array (2^28 values), compressed: about 2 MB.
    let n: usize = 1 << 28;
    let dir = std::env::temp_dir().join(format!("modal-core-bomb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bomb.npz");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(1));
    let small = |zip: &mut zip::ZipWriter<std::fs::File>, name: &str, descr: &str, shape: &[usize], data: &[u8]| {
        zip.start_file(format!("{name}.npy"), opts).unwrap();
        zip.write_all(&npy_bytes(descr, shape, data)).unwrap();
    };
    small(&mut zip, "node_ids", "<i8", &[1], &1i64.to_le_bytes());
    small(&mut zip, "freqs_hz", "<f8", &[1], &10f64.to_le_bytes());
    small(&mut zip, "damping", "<f8", &[1], &0f64.to_le_bytes());
    small(&mut zip, "dofs", "<U1", &[1], &(b'y' as u32).to_le_bytes());
    zip.start_file("shapes.npy", opts).unwrap();
    // The header alone (no data), then the zeros it announces.
    zip.write_all(&npy_bytes("<f8", &[n / 8, 8, 1], &[])).unwrap();
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..(8 * n) >> 20 {
        zip.write_all(&zeros).unwrap();
    }
    zip.finish().unwrap();
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(size < 16 << 20, "the bomb is {size} B");
    let t = std::time::Instant::now();
    let err = read_model(&path).unwrap_err();
    assert!(t.elapsed() < std::time::Duration::from_secs(2), "{:?}", t.elapsed());
    match &err {
        IoError::Array { array, expected, found } => {
            assert_eq!(array, "shapes");
            assert!(expected.contains(&format!("at most {MAX_ENTRY} bytes")), "{expected}");
            assert!(found.contains(&format!("{} bytes", 8 * n)), "{found}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // A header that claims less than the entry holds: read up to the claim.
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let o = zip::write::SimpleFileOptions::default();
    for (name, bytes) in [
        ("node_ids", npy_bytes("<i8", &[1], &1i64.to_le_bytes())),
        ("freqs_hz", npy_bytes("<f8", &[1], &10f64.to_le_bytes())),
        ("damping", npy_bytes("<f8", &[1], &0f64.to_le_bytes())),
        ("dofs", npy_bytes("<U1", &[1], &(b'y' as u32).to_le_bytes())),
        ("shapes", npy_bytes("<f8", &[1, 1, 1], &[0u8; 80])),
    ] {
        zip.start_file(format!("{name}.npy"), o).unwrap();
        zip.write_all(&bytes).unwrap();
    }
    let bytes = zip.finish().unwrap().into_inner();
    match read_npz(std::io::Cursor::new(bytes)) {
        Err(IoError::Array { array, found, .. }) => assert_eq!((array.as_str(), found.as_str()), ("shapes", "more")),
        other => panic!("{other:?}"),
    }
}
