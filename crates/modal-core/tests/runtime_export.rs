//! Exported controller sources, every form: the Rust numbers round-trip
//! exactly; the generated C (double and float) and the generated Rust,
//! compiled, step to the same bits as the simulator's kernel
//! (`DynController`) and the const-generic runtime, with a NaN and an
//! out-of-range measurement injected mid-run (when a C compiler / rustc
//! is available).

use faer::Mat;
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::place::PlaceOptions;
use modal_core::design::{ControllerForm, DiscreteDesign, DiscreteObserverGain};
use modal_core::export::{c_header, rust_source, CScalar};
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::runtime::{
    ControllerStep, CurrentState, DenseState, FaultKind, FaultPolicy, ModalBlockState, SensorFault, Status,
};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::path::{Path, PathBuf};
use std::process::Command;

const FORMS: [ControllerForm; 3] = [
    ControllerForm::DensePredictor,
    ControllerForm::ModalPredictor,
    ControllerForm::CurrentEstimator,
];

/// Modes 1-2 of the thesis beam, actuators at nodes 7 and 14, a
/// displacement sensor at node 7 and an accelerometer at node 14 (so
/// Dd != 0), IMSC damping 0.7, force limits that saturate, sensor ranges.
fn design(policy: FaultPolicy) -> DiscreteDesign {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[
                LoadPattern::point("a7", 7, Dof::Y),
                LoadPattern::point("a14", 14, Dof::Y),
            ],
            disturbances: &[],
            sensors: &[
                Sensor::point("d7", 7, Dof::Y, Quantity::Displacement),
                Sensor::point("acc14", 14, Dof::Y, Quantity::Acceleration),
            ],
        },
    )
    .unwrap();
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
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
    .with_limits(&[-500.0, -400.0], &[500.0, 400.0])
    .unwrap()
    .with_sensor_range(&[-5e-2, -1e3], &[5e-2, 1e3])
    .unwrap()
    .with_fault_policy(policy)
}

const N: usize = 300;

/// Sample k's measurements: two sines; sensor 1 NaN at 120, sensor 0 out
/// of range at 200.
fn input(k: usize) -> [f64; 2] {
    let t = k as f64;
    let mut y = [2e-3 * (0.03 * t).sin() * (1.0 + t / 50.0), 40.0 * (0.11 * t).cos()];
    if k == 120 {
        y[1] = f64::NAN;
    }
    if k == 200 {
        y[0] = 0.5;
    }
    y
}

/// The simulator's run: forces and status per sample.
fn simulator(d: &DiscreteDesign, form: ControllerForm) -> Vec<([f64; 2], Status)> {
    let mut c = d.to_dyn_form(form).unwrap();
    (0..N)
        .map(|k| {
            let mut u = [0.0; 2];
            c.step(&input(k), &mut u);
            (u, c.status())
        })
        .collect()
}

/// The const-generic runtime at `f32`.
fn runtime_f32(d: &DiscreteDesign, form: ControllerForm) -> Vec<([f32; 2], Status)> {
    let mut out = Vec::with_capacity(N);
    let y = |k: usize| input(k).map(|v| v as f32);
    let mut u = [0.0f32; 2];
    match form {
        ControllerForm::DensePredictor => {
            let (cfg, mut s) = (d.to_runtime::<f32, 4, 2, 2>().unwrap().config, DenseState::new());
            out.extend(
                (0..N)
                    .map(|k| (cfg.step(&mut s, &y(k), &mut u), u))
                    .map(|(st, u)| (u, st)),
            );
        }
        ControllerForm::ModalPredictor => {
            let (cfg, mut s) = (d.to_modal_blocks::<f32, 2, 2, 2>().unwrap(), ModalBlockState::new());
            out.extend(
                (0..N)
                    .map(|k| (cfg.step(&mut s, &y(k), &mut u), u))
                    .map(|(st, u)| (u, st)),
            );
        }
        ControllerForm::CurrentEstimator => {
            let (cfg, mut s) = (d.to_current::<f32, 4, 2, 2>().unwrap(), CurrentState::new());
            out.extend(
                (0..N)
                    .map(|k| (cfg.step(&mut s, &y(k), &mut u), u))
                    .map(|(st, u)| (u, st)),
            );
        }
    }
    out
}

/// The const-generic runtime at `f64` gives the simulator's bits too.
fn runtime_f64(d: &DiscreteDesign, form: ControllerForm) -> Vec<([f64; 2], Status)> {
    let mut u = [0.0; 2];
    match form {
        ControllerForm::DensePredictor => {
            let mut c = d.to_runtime::<f64, 4, 2, 2>().unwrap();
            (0..N)
                .map(|k| (c.step_arrays(&input(k), &mut u), u))
                .map(|(st, u)| (u, st))
                .collect()
        }
        ControllerForm::ModalPredictor => {
            let (cfg, mut s) = (d.to_modal_blocks::<f64, 2, 2, 2>().unwrap(), ModalBlockState::new());
            (0..N)
                .map(|k| (cfg.step(&mut s, &input(k), &mut u), u))
                .map(|(st, u)| (u, st))
                .collect()
        }
        ControllerForm::CurrentEstimator => {
            let (cfg, mut s) = (d.to_current::<f64, 4, 2, 2>().unwrap(), CurrentState::new());
            (0..N)
                .map(|k| (cfg.output(&mut s, &input(k), &mut u), cfg.update(&mut s), u))
                .map(|(st, _, u)| (u, st))
                .collect()
        }
    }
}

fn expected_status(k: usize, saturated: bool) -> Status {
    let fault = match k {
        120 => Some(SensorFault {
            sensor: 1,
            kind: FaultKind::NonFinite,
        }),
        200 => Some(SensorFault {
            sensor: 0,
            kind: FaultKind::OutOfRange,
        }),
        _ => None,
    };
    Status { fault, saturated }
}

#[test]
fn every_form_runs_the_same_bits_in_the_simulator_and_the_runtime() {
    for (form, policy) in FORMS
        .into_iter()
        .zip([FaultPolicy::HoldForce, FaultPolicy::ZeroForce, FaultPolicy::Predict])
    {
        let d = design(policy);
        let sim = simulator(&d, form);
        let rt = runtime_f64(&d, form);
        for (k, ((us, ss), (ur, sr))) in sim.iter().zip(&rt).enumerate() {
            assert_eq!(us.map(f64::to_bits), ur.map(f64::to_bits), "{form} sample {k}");
            assert_eq!(ss, sr, "{form} sample {k}");
            assert_eq!(*ss, expected_status(k, ss.saturated), "{form} sample {k}");
        }
        let saturated = sim.iter().filter(|(_, s)| s.saturated).count();
        assert!(
            saturated > 5 && saturated < N - 5,
            "{form}: {saturated} saturated samples"
        );
        match policy {
            FaultPolicy::HoldForce => assert_eq!(sim[120].0, sim[119].0),
            FaultPolicy::ZeroForce => assert_eq!(sim[120].0, [0.0; 2]),
            FaultPolicy::Predict => assert!(sim[120].0 != [0.0; 2]),
        }
        // f32 follows f64: measured 7.1e-6 of the largest force at most
        // (current form; dense 4.3e-6, modal 3.8e-6).
        let peak = sim.iter().flat_map(|(u, _)| u).fold(0.0f64, |m, v| m.max(v.abs()));
        let r32 = runtime_f32(&d, form);
        let err = sim
            .iter()
            .zip(&r32)
            .flat_map(|((a, _), (b, _))| a.iter().zip(b).map(|(x, y)| (x - *y as f64).abs()))
            .fold(0.0, f64::max);
        assert!(err < 1e-4 * peak, "{form}: f32 {err} of {peak}");
    }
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
    let d = design(FaultPolicy::Predict);
    let same = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    for form in FORMS {
        let src = rust_source(&d, form).unwrap();
        for (name, m) in [("BD", &d.bd), ("LD", &d.ld), ("CD", &d.cd), ("DD", &d.dd), ("K", &d.k)] {
            assert!(same(&numbers_of(&src, name), &flat(m)), "{form} {name}");
        }
        assert_eq!(numbers_of(&src, "U_MAX"), vec![500.0, 400.0]);
        assert!(src.contains("use modal_runtime::") && !src.contains("modal_core"));
        match form {
            ControllerForm::ModalPredictor => {
                let blocks: Vec<f64> = d.modal_blocks().unwrap().concat();
                assert!(same(&numbers_of(&src, "AD_BLOCKS"), &blocks));
            }
            _ => assert!(same(&numbers_of(&src, "AD"), &flat(&d.ad))),
        }
        if form == ControllerForm::CurrentEstimator {
            let c = d.current_estimator().unwrap();
            assert!(same(&numbers_of(&src, "G"), &flat(&c.g)) && same(&numbers_of(&src, "H"), &flat(&c.h)));
        }
    }
}

fn tool(candidates: &[&str]) -> Option<String> {
    candidates.iter().map(|c| c.to_string()).find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("modal_export_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{:?}: {}",
        cmd,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Lines "u0 u1 sensor kind saturated" (sensor -1: no fault; kind 1
/// non-finite, 2 out of range).
fn parse(text: &str) -> Vec<([f64; 2], Status)> {
    text.lines()
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            let sensor: i64 = w[2].parse().unwrap();
            let kind = match w[3] {
                "1" => FaultKind::NonFinite,
                _ => FaultKind::OutOfRange,
            };
            let fault = (sensor >= 0).then_some(SensorFault {
                sensor: sensor as usize,
                kind,
            });
            (
                [w[0].parse().unwrap(), w[1].parse().unwrap()],
                Status {
                    fault,
                    saturated: w[4] == "1",
                },
            )
        })
        .collect()
}

fn c_input(scalar: &str) -> String {
    let items: Vec<String> = (0..N)
        .flat_map(input)
        .map(|v| if v.is_nan() { "NAN".into() } else { format!("{v:.16e}") })
        .collect();
    format!(
        "static const double inputs[{}] = {{{}}};\ntypedef {scalar} T;\n",
        2 * N,
        items.join(", ")
    )
}

fn compile_c(cc: &str, dir: &Path, header: &str, scalar: &str, form: ControllerForm) -> Vec<([f64; 2], Status)> {
    std::fs::write(dir.join("ctrl.h"), header).unwrap();
    let step = if form == ControllerForm::CurrentEstimator {
        "st = beam_output(&s, y, u); beam_update(&s);"
    } else {
        "st = beam_step(&s, y, u);"
    };
    let main = format!(
        "#include <stdio.h>\n#include \"ctrl.h\"\n{}int main(void) {{\n  static beam_state s;\n  int k;\n  \
         for (k = 0; k < {N}; k++) {{\n    T y[2], u[2]; beam_status st;\n    y[0] = (T)inputs[2 * k]; y[1] = (T)inputs[2 * k + 1];\n    \
         {step}\n    printf(\"%.17e %.17e %d %d %d\\n\", (double)u[0], (double)u[1], st.sensor, st.kind, st.saturated);\n  }}\n  return 0;\n}}\n",
        c_input(scalar)
    );
    std::fs::write(dir.join("main.c"), main).unwrap();
    run(Command::new(cc).current_dir(dir).args([
        "-std=c99",
        "-O3",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-ffp-contract=off",
        "main.c",
        "-o",
        "main",
        "-lm",
    ]));
    parse(&run(&mut Command::new(dir.join("main"))))
}

#[test]
fn c_headers_compile_and_step_like_the_runtime_in_every_form() {
    let Some(cc) = tool(&["cc", "gcc", "clang"]) else {
        eprintln!("no C compiler: skipped");
        return;
    };
    let dir = scratch("c");
    for (form, policy) in FORMS
        .into_iter()
        .zip([FaultPolicy::HoldForce, FaultPolicy::ZeroForce, FaultPolicy::Predict])
    {
        let d = design(policy);
        let want = simulator(&d, form);
        let got = compile_c(
            &cc,
            &dir,
            &c_header(&d, "beam", CScalar::Double, form).unwrap(),
            "double",
            form,
        );
        assert_eq!(got.len(), N);
        for (k, ((a, sa), (b, sb))) in want.iter().zip(&got).enumerate() {
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{form} double, sample {k}");
            assert_eq!(sa, sb, "{form} double, sample {k}");
        }
        let want = runtime_f32(&d, form);
        let got = compile_c(
            &cc,
            &dir,
            &c_header(&d, "beam", CScalar::Float, form).unwrap(),
            "float",
            form,
        );
        for (k, ((a, sa), (b, sb))) in want.iter().zip(&got).enumerate() {
            assert_eq!(a.map(|v| v as f64), *b, "{form} float, sample {k}");
            assert_eq!(sa, sb, "{form} float, sample {k}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn generated_rust_compiles_against_modal_runtime_alone_and_steps_like_the_simulator() {
    let rustc = std::env::var("RUSTC")
        .ok()
        .into_iter()
        .chain(["rustc".to_string()])
        .find(|c| tool(&[c]).is_some());
    let Some(rustc) = rustc else {
        eprintln!("no rustc: skipped");
        return;
    };
    let dir = scratch("rust");
    let runtime_src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../modal-runtime/src/lib.rs");
    run(Command::new(&rustc)
        .current_dir(&dir)
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "rlib",
            "--crate-name",
            "modal_runtime",
            "-O",
        ])
        .arg(&runtime_src));
    let inputs: Vec<String> = (0..N)
        .map(input)
        .map(|y| {
            format!(
                "[{}]",
                y.map(|v| if v.is_nan() {
                    "f64::NAN".into()
                } else {
                    format!("{v:.16e}")
                })
                .join(", ")
            )
        })
        .collect();
    for (form, policy) in FORMS
        .into_iter()
        .zip([FaultPolicy::HoldForce, FaultPolicy::ZeroForce, FaultPolicy::Predict])
    {
        let d = design(policy);
        std::fs::write(dir.join("ctrl.rs"), rust_source(&d, form).unwrap()).unwrap();
        let (state, step) = match form {
            ControllerForm::DensePredictor => (
                "modal_runtime::DenseState::<f64, { ctrl::NX }, { ctrl::NU }>::new()",
                "cfg.step(&mut s, y, &mut u)",
            ),
            ControllerForm::ModalPredictor => (
                "modal_runtime::ModalBlockState::<f64, { ctrl::NM }, { ctrl::NU }>::new()",
                "cfg.step(&mut s, y, &mut u)",
            ),
            ControllerForm::CurrentEstimator => (
                "modal_runtime::CurrentState::<f64, { ctrl::NX }, { ctrl::NY }, { ctrl::NU }>::new()",
                "{ let st = cfg.output(&mut s, y, &mut u); cfg.update(&mut s); st }",
            ),
        };
        let main = format!(
            "mod ctrl;\nconst INPUTS: [[f64; 2]; {N}] = [{}];\nfn main() {{\n    let cfg = ctrl::config::<f64>();\n    let mut s = {state};\n    \
             for y in &INPUTS {{\n        let mut u = [0.0; ctrl::NU];\n        let st = {step};\n        \
             let (sensor, kind) = match st.fault {{ None => (-1, 0), Some(f) => (f.sensor as i64, if f.kind == modal_runtime::FaultKind::NonFinite {{ 1 }} else {{ 2 }}) }};\n        \
             println!(\"{{:.16e}} {{:.16e}} {{}} {{}} {{}}\", u[0], u[1], sensor, kind, st.saturated as u8);\n    }}\n}}\n",
            inputs.join(", ")
        );
        std::fs::write(dir.join("main.rs"), main).unwrap();
        run(Command::new(&rustc).current_dir(&dir).args([
            "--edition",
            "2021",
            "-O",
            "-D",
            "warnings",
            "-A",
            "dead_code",
            "--extern",
            "modal_runtime=libmodal_runtime.rlib",
            "-L",
            ".",
            "main.rs",
            "-o",
            "main",
        ]));
        let got = parse(&run(&mut Command::new(dir.join("main"))));
        let want = simulator(&d, form);
        assert_eq!(got.len(), N);
        for (k, ((a, sa), (b, sb))) in want.iter().zip(&got).enumerate() {
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{form} rust, sample {k}");
            assert_eq!(sa, sb, "{form} rust, sample {k}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The design of the firmware quick start: the thesis beam's mode 1, an
/// actuator at node 11 and a displacement sensor at node 10, IMSC to
/// damping 0.7, a Luenberger observer at twice the plant's poles, 10 kHz,
/// +-2 mN.
fn thesis_mode1_design() -> DiscreteDesign {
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

/// The firmware quick start (`crates/modal-runtime/examples/firmware.rs`)
/// embeds the export of [`thesis_mode1_design`], number for number, and
/// the root README quotes its sample loop verbatim.
#[test]
fn firmware_example_embeds_the_export_and_the_readme_quotes_its_loop() {
    let example = include_str!("../../modal-runtime/examples/firmware.rs");
    let exported = rust_source(&thesis_mode1_design(), ControllerForm::DensePredictor).unwrap();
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
