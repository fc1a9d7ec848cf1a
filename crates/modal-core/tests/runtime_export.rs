//! Exported controller sources: the Rust numbers round-trip exactly and the
//! C header compiles (and, compiled, steps to the same bits as the Rust
//! runtime) when a C compiler is available.

use faer::Mat;
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::export::{c_header, rust_source, CScalar};
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::runtime::ModalController;
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::process::Command;

fn design() -> DiscreteDesign {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap();
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let k = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(0.7)], Allocation::RequireExact)
        .unwrap()
        .k;
    DiscreteDesign::new(
        &ctrl,
        &k,
        DiscreteObserverGain::PoleFactor(2.0),
        1e-4,
        &PlaceOptions::default(),
    )
    .unwrap()
    .with_limits(&[-2e-3], &[2e-3])
    .unwrap()
}

/// The numbers of `const NAME: ... = [...];` in `src`.
fn numbers_of(src: &str, name: &str) -> Vec<f64> {
    let start = src.find(&format!("pub const {name}:")).unwrap();
    let body = &src[start..];
    let body = &body[body.find('=').unwrap() + 1..];
    let body = &body[..body.find(';').unwrap()];
    body.split(|c: char| c == ',' || c == '[' || c == ']' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().unwrap())
        .collect()
}

fn flat(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

#[test]
fn rust_export_round_trips_every_number() {
    let d = design();
    let src = rust_source(&d);
    for (name, m) in [
        ("AD", &d.ad),
        ("BD", &d.bd),
        ("LD", &d.ld),
        ("CD", &d.cd),
        ("DD", &d.dd),
        ("K", &d.k),
    ] {
        let got = numbers_of(&src, name);
        let want = flat(m);
        assert_eq!(got.len(), want.len(), "{name}");
        assert!(got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()), "{name}");
    }
    assert_eq!(numbers_of(&src, "U_MAX"), vec![2e-3]);
    assert!(src.contains("pub fn controller<T: Float>() -> ModalController<T, NX, NY, NU>"));
    assert!(src.contains("pub const NX: usize = 2;"));
}

fn cc() -> Option<&'static str> {
    ["cc", "gcc", "clang"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn c_header_compiles_and_steps_like_the_runtime() {
    let Some(cc) = cc() else {
        eprintln!("no C compiler: skipped");
        return;
    };
    let d = design();
    let dir = std::env::temp_dir().join(format!("modal_export_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (scalar, file) in [(CScalar::Double, "ctrl.h"), (CScalar::Float, "ctrl_f.h")] {
        std::fs::write(dir.join(file), c_header(&d, "beam", scalar)).unwrap();
    }
    let n = 200;
    let main = format!(
        "#include <stdio.h>\n#include \"ctrl.h\"\nint main(void) {{\n  beam_state s = {{{{0}}}};\n  \
         int k; for (k = 0; k < {n}; k++) {{ double y[1], u[1]; y[0] = 1e-3 * sin(0.05 * k) * (double)k / {n}.0; \
         beam_step(&s, y, u); printf(\"%.17e\\n\", u[0]); }}\n  return 0;\n}}\n"
    );
    // The float header in its own translation unit (same names): syntax only.
    std::fs::write(dir.join("main.c"), main).unwrap();
    std::fs::write(dir.join("float.c"), "#include \"ctrl_f.h\"\n").unwrap();
    let syntax = Command::new(cc)
        .current_dir(&dir)
        .args(["-std=c99", "-Wall", "-Werror", "-fsyntax-only", "float.c"])
        .output()
        .unwrap();
    assert!(syntax.status.success(), "{}", String::from_utf8_lossy(&syntax.stderr));
    let build = Command::new(cc)
        .current_dir(&dir)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Werror",
            "-ffp-contract=off",
            "main.c",
            "-o",
            "main",
            "-lm",
        ])
        .output()
        .unwrap();
    assert!(build.status.success(), "{}", String::from_utf8_lossy(&build.stderr));
    let run = Command::new(dir.join("main")).output().unwrap();
    let text = String::from_utf8(run.stdout).unwrap();
    let c_u: Vec<f64> = text.lines().map(|l| l.parse().unwrap()).collect();
    let mut rt: ModalController<f64, 2, 1, 1> = d.to_runtime().unwrap();
    for (k, cu) in c_u.iter().enumerate() {
        let y = [1e-3 * (0.05 * k as f64).sin() * k as f64 / n as f64];
        let mut u = [0.0];
        rt.step(&y, &mut u);
        assert_eq!(u[0].to_bits(), cu.to_bits(), "sample {k}: {} vs {cu}", u[0]);
    }
    assert_eq!(c_u.len(), n);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The firmware quick start (`crates/modal-runtime/examples/firmware.rs`)
/// embeds this design's export, number for number, and the root README
/// quotes its sample loop verbatim.
#[test]
fn firmware_example_embeds_the_export_and_the_readme_quotes_its_loop() {
    let example = include_str!("../../modal-runtime/examples/firmware.rs");
    let exported = rust_source(&design());
    for name in ["AD", "BD", "LD", "CD", "DD", "K", "U_MIN", "U_MAX"] {
        let (ours, theirs) = (numbers_of(example, name), numbers_of(&exported, name));
        assert!(!ours.is_empty(), "{name}");
        assert_eq!(
            ours.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            theirs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "{name}: the example's numbers are not the export's"
        );
    }
    let begin = example.find("// README: firmware loop begin\n").expect("begin marker");
    let end = example.find("    // README: firmware loop end").expect("end marker");
    let body = &example[example[begin..].find('\n').unwrap() + begin + 1..end];
    let dedented: String = body
        .lines()
        .map(|l| format!("{}\n", l.strip_prefix("    ").unwrap_or(l)))
        .collect();
    let readme = include_str!("../../../README.md");
    assert!(
        readme.contains(&format!("```rust\n{dedented}```")),
        "README.md's firmware loop differs from the example's:\n{dedented}"
    );
}
