//! A stable-toolchain stand-in for the cargo-fuzz targets in `fuzz/`: a few
//! thousand mutated copies of real and written files go into every reader;
//! an error is fine, a panic fails the test (naming the seed).

use std::io::{Cursor, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};

use modal_core::io::{csv, json, npz, uff};
use modal_core::model::{Dof, ModalData, ModalModel};

mod common;
use common::rng::XorShift64;

const TOKENS: [&[u8]; 12] = [
    b"    -1\n",
    b"nan",
    b"-1",
    b"1e999",
    b"\n",
    b"  2414\n",
    b"    55\n",
    b"D+",
    b"18446744073709551616",
    b",",
    b"\x93NUMPY",
    b"'shape': (99999999999, 99999999999)",
];

fn mutate(rng: &mut XorShift64, input: &[u8]) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let n = v.len();
        match rng.below(8) {
            0 if n > 0 => {
                let i = rng.below(n);
                v[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = rng.below(n + 1);
                v.insert(i, rng.next_u64() as u8);
            }
            2 if n > 0 => {
                let i = rng.below(n);
                let j = (i + 1 + rng.below(200)).min(n);
                v.drain(i..j);
            }
            3 => v.truncate(rng.below(n + 1)),
            4 => {
                let i = rng.below(n + 1);
                let t = TOKENS[rng.below(TOKENS.len())];
                v.splice(i..i, t.iter().copied());
            }
            5 if n > 0 => {
                // Duplicate a line.
                let i = rng.below(n);
                let s = v[..i].iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
                let e = v[i..].iter().position(|&b| b == b'\n').map_or(n, |p| i + p + 1);
                let line = v[s..e].to_vec();
                v.splice(s..s, line);
            }
            6 if n > 0 => {
                // A digit becomes another character.
                let i = rng.below(n);
                if v[i].is_ascii_digit() {
                    v[i] = b"0123456789.-+ Ex"[rng.below(16)];
                }
            }
            _ => {}
        }
    }
    v
}

fn all_readers(data: &[u8]) {
    let _ = uff::read_uff(data);
    let _ = csv::read_csv(data);
    let _ = json::read_json(data);
    let _ = npz::read_npz(Cursor::new(data));
}

fn sample() -> ModalModel {
    ModalModel::new(ModalData {
        frequencies_hz: vec![0.0, 4.5, 11.0],
        damping: vec![0.01],
        node_ids: vec![1, 2, 40],
        dofs: Dof::ALL.to_vec(),
        shapes: (0..54).map(|v| (v as f64 - 20.0) / 7.0).collect(),
        coordinates: Some(vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.5, 0.0]]),
        mode_numbers: None,
    })
    .unwrap()
}

fn seeds() -> Vec<Vec<u8>> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/");
    let mut out = Vec::new();
    for (name, keep) in [
        ("uff55_translation.uff", usize::MAX),
        ("uff55_translation_rotation.uff", usize::MAX),
        ("pyuff_6dof.uff", usize::MAX),
        ("2411_and_2414.uff", 24_000),
        ("NX_simulation_output.uff", 16_000),
    ] {
        let b = std::fs::read(format!("{dir}{name}")).unwrap();
        out.push(b[..b.len().min(keep)].to_vec());
    }
    let m = sample();
    let mut b = Vec::new();
    uff::write_uff(&m, &mut b).unwrap();
    out.push(b);
    let mut b = Vec::new();
    json::write_json(&m, &mut b).unwrap();
    out.push(b);
    let mut b = Vec::new();
    csv::write_csv(&m, &mut b).unwrap();
    out.push(b);
    let mut b = Cursor::new(Vec::new());
    npz::write_npz(&m, &mut b).unwrap();
    out.push(b.into_inner());
    out
}

#[test]
fn mutated_files_never_panic_any_reader() {
    let seeds = seeds();
    let mut rng = XorShift64(0x5eed_1234_abcd_ef01);
    let mut runs = 0;
    for round in 0..1000 {
        for (s, seed) in seeds.iter().enumerate() {
            let state = rng.0;
            let data = mutate(&mut rng, seed);
            let r = catch_unwind(AssertUnwindSafe(|| all_readers(&data)));
            assert!(r.is_ok(), "panic on round {round}, seed file {s}, rng state {state:#x}");
            runs += 1;
        }
    }
    assert_eq!(runs, 1000 * seeds.len());
}

/// Valid zip archives whose `.npy` members are mutated: reaches the `.npy`
/// header and data parsing past the zip CRC checks.
#[test]
fn mutated_npy_members_never_panic() {
    let mut base = Cursor::new(Vec::new());
    npz::write_npz(&sample(), &mut base).unwrap();
    let mut zip = zip::ZipArchive::new(Cursor::new(base.into_inner())).unwrap();
    let mut members = Vec::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).unwrap();
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut b).unwrap();
        members.push((f.name().to_string(), b));
    }
    let mut rng = XorShift64(0xfeed_beef_0bad_cafe);
    for round in 0..1500 {
        let victim = rng.below(members.len());
        let mut out = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for (k, (name, bytes)) in members.iter().enumerate() {
            let data = if k == victim {
                // Mostly mutate the header region.
                let cut = bytes.len().min(128 + rng.below(bytes.len()));
                let mut d = mutate(&mut rng, &bytes[..cut]);
                d.extend_from_slice(&bytes[cut..]);
                d
            } else {
                bytes.clone()
            };
            out.start_file(name.as_str(), zip::write::SimpleFileOptions::default())
                .unwrap();
            out.write_all(&data).unwrap();
        }
        let bytes = out.finish().unwrap().into_inner();
        let r = catch_unwind(AssertUnwindSafe(|| {
            let _ = npz::read_npz(Cursor::new(&bytes[..]));
        }));
        assert!(r.is_ok(), "panic on round {round}");
    }
}
