//! Interoperability with real Python tools: UFF files written by pyuff are
//! read here, UFF files written here are read by pyuff, NPZ files go both ways
//! with numpy.
//!
//! The Python half needs `python3` with pyuff and numpy. Set
//! `MODALSPACE_REQUIRE_PYUFF=1` (the project's CI does) to make a missing
//! module a test failure; without it the Python half is skipped with a
//! message on stderr.

use std::path::PathBuf;
use std::process::Command;

use modal_core::io::npz::read_npz;
use modal_core::io::uff::write_uff_file;
use modal_core::io::{read_model, write_model, MassNormalisation};
use modal_core::model::{Dof, ModalData, ModalModel};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(name)
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("modalspace-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Whether `python3` can import the modules; panics if not and the
/// environment requires them.
fn python_has(modules: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        if std::env::var("MODALSPACE_REQUIRE_PYUFF").is_ok_and(|v| v == "1") {
            panic!("python3 cannot import {modules}, and MODALSPACE_REQUIRE_PYUFF=1 requires it (pip install pyuff)");
        }
        eprintln!("SKIPPED: python3 cannot import {modules}; set MODALSPACE_REQUIRE_PYUFF=1 to make this a failure");
    }
    ok
}

fn python(script: &str, args: &[&str]) -> Value {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "python failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("python printed JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn files_written_by_pyuff_read_back_with_the_sidecar_values() {
    let side: Value = serde_json::from_str(&std::fs::read_to_string(fixture("pyuff_modes.json")).unwrap()).unwrap();
    for case in side["cases"].as_array().unwrap() {
        let file = case["file"].as_str().unwrap();
        let (m, r) = read_model(fixture(file)).unwrap();
        let ids: Vec<u64> = case["node_ids"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        let nd = case["n_dofs"].as_u64().unwrap() as usize;
        assert_eq!(m.node_ids(), &ids[..], "{file}");
        assert_eq!(m.dofs(), &Dof::ALL[..nd]);
        let masses: Vec<f64> = case["modal_mass"].as_array().unwrap().iter().map(f).collect();
        if masses.iter().all(|&x| x == 1.0) {
            assert_eq!(r.mass_normalisation, MassNormalisation::Stated);
        } else {
            assert_eq!(
                r.mass_normalisation,
                MassNormalisation::Rescaled {
                    modal_masses: masses.clone()
                }
            );
        }
        for (a, b) in m.frequencies_hz().iter().zip(case["freqs_hz"].as_array().unwrap()) {
            assert!((a - f(b)).abs() <= 1e-12 * f(b));
        }
        for (a, b) in m.damping().iter().zip(case["damping"].as_array().unwrap()) {
            assert_eq!(*a, f(b));
        }
        for (c, e) in m.coordinates().unwrap().iter().zip(case["coords"].as_array().unwrap()) {
            for k in 0..3 {
                assert!((c[k] - f(&e[k])).abs() <= 1e-15);
            }
        }
        let shapes = case["shapes"].as_array().unwrap();
        for (i, &id) in ids.iter().enumerate() {
            for (k, &d) in Dof::ALL[..nd].iter().enumerate() {
                let got = m.mode_shape(id, d).unwrap();
                for (j, g) in got.iter().enumerate() {
                    let want = f(&shapes[i][k][j]) / masses[j].sqrt();
                    assert!(
                        (g - want).abs() <= 1e-12 * want.abs().max(1e-300),
                        "{file} node {id} {d} mode {j}: {g} vs {want}"
                    );
                }
            }
        }
    }
}

fn sample_model(dofs: Vec<Dof>) -> ModalModel {
    let (n, m) = (6usize, 4usize);
    let d = dofs.len();
    ModalModel::new(ModalData {
        frequencies_hz: vec![3.5, 12.25, 40.0, 97.125],
        damping: vec![0.01, 0.02, 0.0, 0.05],
        node_ids: vec![10, 20, 30, 31, 7, 1000],
        dofs,
        shapes: (0..n * d * m).map(|v| ((v * 37 % 101) as f64 - 50.0) / 17.0).collect(),
        coordinates: Some(
            (0..n)
                .map(|i| [i as f64 * 0.25, 0.5 - i as f64 * 0.125, 1e-3 * i as f64])
                .collect(),
        ),
        mode_numbers: Some(vec![1, 2, 5, 6]),
    })
    .unwrap()
}

const PYUFF_DUMP: &str = r#"
import json, sys
import pyuff
sets = pyuff.UFF(sys.argv[1]).read_sets()
if isinstance(sets, dict):
    sets = [sets]
out = []
for s in sets:
    d = {"type": int(s["type"])}
    if s["type"] == 2411:
        d["node_nums"] = [int(v) for v in s["node_nums"]]
        d["x"] = [float(v) for v in s["x"]]; d["y"] = [float(v) for v in s["y"]]; d["z"] = [float(v) for v in s["z"]]
    if s["type"] == 55:
        d["node_nums"] = [int(v) for v in s["node_nums"]]
        for k in ["freq", "modal_m", "modal_damp_vis"]:
            d[k] = float(s[k])
        d["mode_n"] = int(s["mode_n"])
        d["r"] = [[float(v) for v in s["r%d" % (k + 1)]] for k in range(6) if ("r%d" % (k + 1)) in s]
    out.append(d)
print(json.dumps(out))
"#;

#[test]
fn files_written_here_are_read_by_pyuff() {
    if !python_has("pyuff") {
        return;
    }
    for dofs in [vec![Dof::X, Dof::Y, Dof::Z], Dof::ALL.to_vec(), vec![Dof::Z, Dof::Ry]] {
        let model = sample_model(dofs.clone());
        let path = temp(&format!("ours_{}.uff", dofs.len()));
        write_uff_file(&model, &path).unwrap();
        let sets = python(PYUFF_DUMP, &[path.to_str().unwrap()]);
        let sets = sets.as_array().unwrap();
        assert_eq!(sets.len(), 1 + model.n_modes());
        assert_eq!(sets[0]["type"], 2411);
        let c = model.coordinates().unwrap();
        for (i, id) in model.node_ids().iter().enumerate() {
            assert_eq!(sets[0]["node_nums"][i].as_u64(), Some(*id));
            assert_eq!(f(&sets[0]["x"][i]), c[i][0]);
            assert_eq!(f(&sets[0]["y"][i]), c[i][1]);
            assert_eq!(f(&sets[0]["z"][i]), c[i][2]);
        }
        let freqs = model.frequencies_hz();
        let translations_only = dofs.iter().all(|d| !d.is_rotation());
        for (j, s) in sets[1..].iter().enumerate() {
            assert_eq!(s["type"], 55);
            assert_eq!(s["mode_n"].as_u64(), Some(model.mode_numbers()[j] as u64));
            assert!((f(&s["freq"]) - freqs[j]).abs() <= 5e-6 * freqs[j]);
            assert_eq!(f(&s["modal_m"]), 1.0);
            assert!((f(&s["modal_damp_vis"]) - model.damping()[j]).abs() <= 5e-6 * model.damping()[j]);
            let r = s["r"].as_array().unwrap();
            assert_eq!(r.len(), if translations_only { 3 } else { 6 });
            for (i, &id) in model.node_ids().iter().enumerate() {
                for (k, comp) in r.iter().enumerate() {
                    let want = if dofs.contains(&Dof::ALL[k]) {
                        model.mode_shape(id, Dof::ALL[k]).unwrap()[j]
                    } else {
                        0.0
                    };
                    let got = f(&comp[i]);
                    assert!(
                        (got - want).abs() <= 5e-6 * want.abs(),
                        "node {id} comp {k} mode {j}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn npz_goes_both_ways_with_numpy() {
    if !python_has("numpy") {
        return;
    }
    // Ours, read by numpy without pickle.
    let model = sample_model(vec![Dof::X, Dof::Rz, Dof::Y]);
    let path = temp("ours.npz");
    write_model(&model, &path).unwrap();
    let got = python(
        r#"
import json, sys
import numpy as np
z = np.load(sys.argv[1], allow_pickle=False)
print(json.dumps({k: z[k].tolist() for k in z.files} | {"dtypes": {k: str(z[k].dtype) for k in z.files}}))
"#,
        &[path.to_str().unwrap()],
    );
    assert_eq!(got["dtypes"]["dofs"], "<U2");
    assert_eq!(got["dtypes"]["node_ids"], "int64");
    assert_eq!(got["dofs"], serde_json::json!(["x", "rz", "y"]));
    assert_eq!(
        got["shapes"][4][1][2].as_f64(),
        Some(model.mode_shape(7, Dof::Rz).unwrap()[2])
    );
    assert_eq!(got["coords"][5][0].as_f64(), Some(1.25));
    assert_eq!(got["mode_numbers"], serde_json::json!([1, 2, 5, 6]));

    // numpy's, in both zip flavours and with a Fortran-order array.
    for (name, call) in [
        ("np_savez.npz", "np.savez"),
        ("np_compressed.npz", "np.savez_compressed"),
    ] {
        let path = temp(name);
        python(
            &format!(
                r#"
import sys
import numpy as np
shapes = np.asfortranarray(np.arange(2 * 3 * 2, dtype=float).reshape(2, 3, 2) / 8)
{call}(sys.argv[1], node_ids=np.array([4, 9]), coords=np.array([[0., 0., 0.], [1., 2., 3.]]),
       freqs_hz=np.array([1.5, 9.0]), damping=np.array([0.02, 0.03]),
       dofs=np.array(["x", "y", "rz"]), shapes=shapes, mode_numbers=np.array([3, 4], dtype=np.int32))
print("{{}}")
"#
            ),
            &[path.to_str().unwrap()],
        );
        let (m, _) = read_npz(std::io::BufReader::new(std::fs::File::open(&path).unwrap())).unwrap();
        assert_eq!(m.node_ids(), &[4, 9]);
        assert_eq!(m.dofs(), &[Dof::X, Dof::Y, Dof::Rz]);
        assert_eq!(m.mode_numbers(), &[3, 4]);
        assert_eq!(m.shapes(), &(0..12).map(|v| v as f64 / 8.0).collect::<Vec<_>>()[..]);
        assert_eq!(m.coordinates().unwrap()[1], [1.0, 2.0, 3.0]);
    }
}
