//! End-to-end tests of the `modalspace` binary on the examples and on
//! broken case files: exit codes and messages.

use std::process::Command;

fn modalspace(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_modalspace"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The mode-`mode` reduction (dB) printed on the line of `controller`.
fn reduction(stdout: &str, controller: &str, mode: u32) -> f64 {
    let line = stdout
        .lines()
        .rfind(|l| l.trim_start().starts_with(controller) && l.contains("1: "))
        .unwrap_or_else(|| panic!("no performance line for {controller}:\n{stdout}"));
    let key = format!("{mode}: ");
    let at = line.find(&key).unwrap() + key.len();
    line[at..].split_whitespace().next().unwrap().parse().unwrap()
}

/// Whether `word` occurs in `text` as a whole word (delimited by anything
/// but letters, digits and `_`): "stable" is not found in "unstable".
fn has_word(text: &str, word: &str) -> bool {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .any(|w| w == word)
}

/// The closed-loop verdicts of `modalspace check`, one per line
/// "  LABEL  VERDICT  largest real part ...": (label, verdict word).
fn verdicts(stdout: &str) -> Vec<(String, String)> {
    stdout
        .lines()
        .filter_map(|l| {
            let (head, _) = l.split_once(" largest real part ")?;
            let mut words: Vec<&str> = head.split_whitespace().collect();
            let verdict = words.pop()?.to_string();
            Some((words.join(" "), verdict))
        })
        .collect()
}

/// Asserts that every closed loop `modalspace check` lists is exactly
/// "stable" (and that there are `n` of them), with no "unstable" anywhere.
fn assert_all_stable(stdout: &str, n: usize) {
    let v = verdicts(stdout);
    assert_eq!(v.len(), n, "{v:?}\n{stdout}");
    assert!(v.iter().all(|(_, w)| w == "stable"), "{v:?}");
    assert!(!has_word(&stdout.to_lowercase(), "unstable"), "{stdout}");
}

fn write_case(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("modalspace-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = r#"
[model]
source = "beam"
n_modes = 6
damping = 0.01

[[actuators]]
node = 11
dof = "y"

[[disturbances]]
node = 6
dof = "y"

[[sensors]]
node = 10
dof = "y"
quantity = "displacement"

[control]
modes = [1]

[[control.controllers]]
type = "imsc-pole-placement"
"#;

#[test]
fn default_run_reproduces_thesis_5_2_2_1() {
    let (code, out, err) = modalspace(&["run"]);
    assert_eq!(code, 0, "{err}");
    // The thesis: > 30 dB (pole placement) and > 20 dB (optimal). Measured
    // (chirp run, printed to 0.1 dB): +33.0 and +23.0 dB; bounds 0.5 dB
    // below those (were 30 and 20).
    assert!(reduction(&out, "imsc-pole-placement", 1) >= 32.5, "{out}");
    assert!(reduction(&out, "imsc-optimal", 1) >= 22.5, "{out}");
    assert!(reduction(&out, "imsc-pole-placement", 2).abs() <= 1.0);
    assert!(reduction(&out, "imsc-optimal", 2).abs() <= 1.0);
    assert!(out.contains("cannot act on mode 2"));
    // Repeated runs give identical numbers.
    assert_eq!(modalspace(&["run"]).1, out);
}

#[test]
fn ssb_modes12_controls_both_resonances() {
    let (code, out, err) = modalspace(&["run", "--example", "ssb-modes12"]);
    assert_eq!(code, 0, "{err}");
    // Measured +34.4 dB (mode 1) and +23.9 dB (mode 2); bounds 0.4-0.5 dB
    // below (were 20 and 20; the thesis reports > 30 dB at both).
    assert!(reduction(&out, "coupled-pole-placement", 1) >= 34.0, "{out}");
    assert!(reduction(&out, "coupled-pole-placement", 2) >= 23.5, "{out}");
    // The run's closed-loop line says exactly "stable" (its notes do
    // mention rejected designs that go unstable, so no blanket word check).
    let v = verdicts(&out);
    assert_eq!(v.len(), 1, "{out}");
    assert_eq!(v[0].1, "stable", "{v:?}");
    assert!(!out.contains("UNSTABLE"), "{out}");
}

#[test]
fn examples_and_check() {
    let (code, out, _) = modalspace(&["examples"]);
    assert_eq!(code, 0);
    assert!(out.contains("ssb-mode1") && out.contains("ssb-modes12"));
    let (code, out, _) = modalspace(&["examples", "--show", "ssb-mode1"]);
    assert_eq!(code, 0);
    assert!(out.contains("[model]"));
    let (code, out, _) = modalspace(&["check", "--example", "ssb-mode1"]);
    assert_eq!(code, 0);
    // Both loops (pole placement, optimal) exactly "stable", not "unstable".
    assert_all_stable(&out, 2);
    assert!(out.contains("actuator actuator@11 cannot act on mode 2"));
    let p = write_case("good.toml", GOOD);
    let (code, out, err) = modalspace(&["check", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("imsc-pole-placement"));
}

#[test]
fn broken_case_files_exit_2_with_file_line_and_key() {
    let cases: [(&str, String, &[&str]); 15] = [
        (
            "model_key.toml",
            GOOD.replace("damping = 0.01", "damping = 0.01\nn_elements = 20"),
            &[":6:", "model.n_elements", "not a key of source = \"beam\""],
        ),
        (
            "signal.toml",
            format!(
                "{GOOD}\n[simulation]\nduration_s = 0.1\n\n[[simulation.runs]]\nname = \"c\"\nsignal = {{ type = \"chirp\", f0_hz = 2.0 }}\n"
            ),
            &[":31:", "missing field `f1_hz`"],
        ),
        (
            "law.toml",
            format!(
                "{GOOD}\n[simulation]\nduration_s = 0.1\n\n[[simulation.runs]]\nname = \"c\"\nsignal = {{ type = \"chirp\", f0_hz = 2.0, f1_hz = 9.0, law = \"cubic\" }}\n"
            ),
            &[":31:", "simulation.runs[0].signal.law: unknown \"cubic\", expected \"linear\" or \"log\""],
        ),
        (
            "sensor_key.toml",
            GOOD.replace("quantity = \"displacement\"", "quantity = \"displacement\"\ngian = 2.0"),
            &[":19:", "unknown field `gian`", "expected one of"],
        ),
        (
            "missing.toml",
            GOOD.replace("[model]\nsource = \"beam\"\nn_modes = 6\ndamping = 0.01\n", ""),
            &["missing field `model`"],
        ),
        (
            "type.toml",
            GOOD.replace("n_modes = 6", "n_modes = \"six\""),
            &[":4:", "invalid type", "expected usize"],
        ),
        (
            "unknown.toml",
            GOOD.replace("damping = 0.01", "damping = 0.01\ndampening = 0.02"),
            &[":6:", "unknown field `dampening`"],
        ),
        (
            "node.toml",
            GOOD.replace("node = 11", "node = 99"),
            &[":8:", "actuators[0].node", "99"],
        ),
        (
            "uncontrollable.toml",
            GOOD.replace("modes = [1]", "modes = [2]"),
            &[":23:", "control.controllers[0]", "mode 2 is uncontrollable"],
        ),
        (
            "quantity.toml",
            GOOD.replace("\"displacement\"", "\"jerk\""),
            &[
                ":18:",
                "sensors[0].quantity: unknown \"jerk\", expected \"displacement\", \"velocity\" or \"acceleration\"",
            ],
        ),
        // Named fields are read by name at their own line and key, also in
        // an [[array]] element after the first and in a tagged table.
        (
            "keep.toml",
            format!("{GOOD}\n[[control.controllers]]\ntype = \"imsc-pole-placement\"\nkeep = \"both\"\n"),
            &[":28:", "control.controllers[1].keep: unknown \"both\", expected \"natural\" or \"damped\""],
        ),
        (
            "solver.toml",
            format!("{GOOD}\n[simulation]\nsolver = \"ode6\"\n"),
            &[
                ":27:",
                "simulation.solver: unknown \"ode6\", expected \"ode1\", \"ode2\", \"ode3\", \"ode4\", \"ode5\" or \"ode8\"",
            ],
        ),
        (
            "source.toml",
            GOOD.replace("source = \"beam\"", "source = \"bem\""),
            &[
                ":3:",
                "model.source: unknown \"bem\", expected \"beam\", \"fe-beam\", \"bracket\" or \"file\"",
            ],
        ),
        (
            "family.toml",
            format!("{GOOD}\n[[control.controllers]]\ntype = \"force-limited\"\nfamily = \"lqg\"\nlimit_n = 1.0\n"),
            &[
                ":28:",
                "control.controllers[1].family: unknown \"lqg\", expected \"imsc-optimal\", \"coupled-lqr\" or \"imsc-pole-placement\"",
            ],
        ),
        (
            "distribution.toml",
            format!("{GOOD}\n[robustness]\ndamping = {{ bound = 0.1, distribution = \"wide\" }}\n"),
            &[":27:", "robustness.damping.distribution: unknown \"wide\", expected \"uniform\" or \"normal\""],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write_case(name, &text);
        let (code, _, err) = modalspace(&["run", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err:?}");
        }
        assert!(err.contains(name), "{name}: the message must name the file: {err}");
        // With --out, a failed run leaves no folder (and no staging folder).
        let out = p.with_extension("out");
        let (code, _, _) = modalspace(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}");
        assert!(!out.exists(), "{name}: output folder left behind");
        let parent = std::fs::read_dir(p.parent().unwrap()).unwrap();
        assert!(
            parent
                .flatten()
                .all(|e| !e.file_name().to_string_lossy().contains(".tmp-")),
            "{name}: staging folder left behind"
        );
    }
    let (code, _, err) = modalspace(&["run", "/nonexistent/case.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/case.toml"));
    let (code, _, err) = modalspace(&["run", "--example", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("ssb-mode1"));
    let (code, _, _) = modalspace(&["frobnicate"]);
    assert_eq!(code, 2);
}

/// A number after `key` in a JSON text (first occurrence after `after`).
fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out).unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{out}"))
}

fn reduction_db(design: &serde_json::Value, mode: u64) -> f64 {
    design["reductions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["mode"].as_u64() == Some(mode))
        .unwrap()["reduction_db"]
        .as_f64()
        .unwrap()
}

#[test]
fn run_out_writes_the_folder_and_json_is_alone_on_stdout() {
    let dir = std::env::temp_dir().join(format!("modalspace-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, out, err) = modalspace(&["run", "--json", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let s = json(&out);
    let designs = s["designs"].as_array().unwrap();
    assert_eq!(designs.len(), 2);
    // Measured 32.986 and 22.986 dB (thesis: > 30 and > 20); bounds 0.5 dB
    // below (were 30 and 20).
    assert!(reduction_db(&designs[0], 1) >= 32.5);
    assert!(reduction_db(&designs[1], 1) >= 22.5);
    assert!(reduction_db(&designs[0], 2).abs() <= 1.0 && reduction_db(&designs[1], 2).abs() <= 1.0);
    assert!(s["all_stable"].as_bool().unwrap());
    assert!(designs[0]["max_real_part"].as_f64().unwrap() < 0.0);
    // The regulator of pole placement achieves the requested damping.
    let z = designs[0]["regulator_poles"][0]["damping"].as_f64().unwrap();
    assert!((z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6, "{z}");
    assert_eq!(s["open_loop"].as_array().unwrap().len(), 2, "step and chirp runs");
    // The folder has every file, and summary.json is the --json text.
    for f in [
        "summary.json",
        "frf.csv",
        "time_step.csv",
        "time_step.npz",
        "time_chirp.csv",
        "time_chirp.npz",
        "time_step.png",
        "time_step.svg",
        "frf.png",
        "frf.svg",
        "poles.png",
        "poles.svg",
        "mode_shapes.png",
        "mode_shapes.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    assert_eq!(json(&std::fs::read_to_string(dir.join("summary.json")).unwrap()), s);
    // The step CSV: header t_s + (open loop + 2 designs) x (1 sensor + 1 force),
    // 1.0 s at 1e-4 s = 10000 rows; the open-loop step response tends to its
    // static value with 1 % damping, and starts at 0.
    let csv = std::fs::read_to_string(dir.join("time_step.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap().split(',').count(), 7);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 10000);
    assert_eq!(rows[0][1], 0.0);
    let peak = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    let reported = s["open_loop"][0][1]["peak"].as_f64().unwrap();
    assert!((peak - reported).abs() <= 1e-12 * reported, "{peak} vs {reported}");
    // FRF CSV: open-loop peak near mode 1 (23.085 Hz) within the grid spacing.
    let frf = std::fs::read_to_string(dir.join("frf.csv")).unwrap();
    let pts: Vec<(f64, f64)> = frf
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect();
    let (f_peak, _) = pts
        .iter()
        .copied()
        .fold((0.0, f64::NEG_INFINITY), |a, p| if p.1 > a.1 { p } else { a });
    assert!((f_peak - 23.085).abs() < 0.1, "{f_peak}");
    // NPZ: a zip whose t.npy holds 10000 float64 values.
    let bytes = std::fs::read(dir.join("time_step.npz")).unwrap();
    assert_eq!(&bytes[..2], b"PK");
    // Repeated runs give identical summaries, and --out replaces the folder.
    let (code, out2, _) = modalspace(&["run", "--json", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert_eq!(out2, out);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn quiet_prints_nothing_and_no_colour_off_a_terminal() {
    let (code, out, _) = modalspace(&["run", "--quiet"]);
    assert_eq!(code, 0);
    assert!(out.is_empty(), "{out}");
    let (_, out, _) = modalspace(&["run"]);
    assert!(!out.contains('\x1b'), "ANSI codes on a pipe");
}

#[test]
fn simulate_frf_modes_and_export() {
    let (code, out, err) = modalspace(&["simulate", "--example", "ssb-mode1", "--json"]);
    assert_eq!(code, 0, "{err}");
    let s = json(&out);
    assert!(s["designs"][0]["reductions"].as_array().unwrap().len() == 6);
    assert!(
        s["designs"][0]["band_peak_reduction_db"].is_null(),
        "no FRF in simulate"
    );
    let (code, out, _) = modalspace(&["frf", "--example", "ssb-modes12", "--json"]);
    assert_eq!(code, 0);
    let s = json(&out);
    assert!(s["open_loop"].as_array().unwrap().is_empty(), "no simulation in frf");
    // Measured 34.34 dB; bound 0.3 dB below (was 20).
    assert!(s["designs"][0]["band_peak_reduction_db"].as_f64().unwrap() >= 34.0);
    // modes: the FE beam's first frequency (thesis 23.085 Hz) and its
    // mass-normalisation check.
    let (code, out, _) = modalspace(&["modes", "fe-beam", "--json"]);
    assert_eq!(code, 0);
    let s = json(&out);
    assert!((s["modes"][0][1].as_f64().unwrap() - 23.085).abs() < 1e-3);
    assert!(s["mass_normalisation"].as_str().unwrap().contains("Phi^T M Phi"));
    let (code, out, _) = modalspace(&["modes", "beam"]);
    assert_eq!(code, 0);
    assert!(out.contains("<= ") && out.contains("trapezoid"));
    let (code, out, _) = modalspace(&["modes", "bracket"]);
    assert_eq!(code, 0);
    assert!(out.contains("1430 nodes") && out.contains("37.037") && out.contains("776.96"));
    let (code, _, err) = modalspace(&["modes", "/nonexistent.uff"]);
    assert_eq!(code, 2, "{err}");
    // export-controller: Rust source and a C header with the sizes of the
    // ssb-mode1 controller (6 observer modes: NX = 12, one sensor, one actuator).
    let (code, out, err) = modalspace(&["export-controller", "--lang", "rust"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("pub const NX: usize = 12;"));
    // The header's verdict is exactly "stable" ("closed loop stable with
    // margin ..."), not "UNSTABLE".
    let header = out
        .lines()
        .find(|l| l.starts_with("// controller 0:"))
        .unwrap_or_else(|| panic!("no controller header:\n{out}"));
    let verdict = header
        .split("closed loop ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next());
    assert_eq!(verdict, Some("stable"), "{header}");
    assert!(!has_word(&header.to_lowercase(), "unstable"), "{header}");
    let (code, out, _) = modalspace(&["export-controller", "--lang", "c", "--controller", "1"]);
    assert_eq!(code, 0);
    assert!(out.contains("imsc-optimal") && out.contains("modal_step"));
    // The other runtime forms.
    let (code, out, err) = modalspace(&["export-controller", "--lang", "c", "--form", "current"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("modal_output") && out.contains("modal_update"));
    let (code, out, err) = modalspace(&["export-controller", "--lang", "rust", "--form", "modal"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("pub const NM: usize = 6;") && out.contains("ModalBlockConfig"));
    let (code, _, err) = modalspace(&["export-controller", "--lang", "c", "--controller", "9"]);
    assert_eq!(code, 2);
    assert!(err.contains("--controller 9"));
    for cmd in [
        "run",
        "simulate",
        "frf",
        "modes",
        "check",
        "export-controller",
        "examples",
        "robust",
    ] {
        let (code, out, _) = modalspace(&[cmd, "--help"]);
        assert_eq!(code, 0);
        assert!(out.contains("Examples:"), "{cmd} --help has no examples");
    }
}

#[test]
fn bracket_examples_are_stable_and_reduce_their_modes() {
    let get = |name: &str| {
        let (code, out, err) = modalspace(&["run", "--example", name, "--json"]);
        assert_eq!(code, 0, "{name}: {err}");
        json(&out)
    };
    // Bounds about 0.5 dB below the measured reductions (were 20, 20/15,
    // 15 and 10 dB).
    let s = get("bracket-mode1");
    assert!(s["all_stable"].as_bool().unwrap());
    // Measured 26.63 dB.
    assert!(reduction_db(&s["designs"][0], 1) >= 26.0);
    let s = get("bracket-modes12");
    assert!(s["all_stable"].as_bool().unwrap());
    for d in s["designs"].as_array().unwrap() {
        // Measured: pole placement 27.12 / 17.66 dB, coupled LQR 33.19 / 19.73 dB.
        assert!(reduction_db(d, 1) >= 26.5 && reduction_db(d, 2) >= 17.0, "{d}");
    }
    let s = get("bracket-local");
    assert!(s["all_stable"].as_bool().unwrap());
    let d = &s["designs"][0];
    // Measured 17.95 dB (mode 5) and 14.57 dB (mode 4).
    assert!(reduction_db(d, 5) >= 17.5);
    assert!(reduction_db(d, 4) >= 14.0, "mode 4 drops with the local mode");
}

/// The bracket-mode1 notes' single-sensor figures: each sensor alone as
/// the feedback.
#[test]
fn bracket_mode1_single_sensor_comparison_holds() {
    let (_, text, _) = modalspace(&["examples", "--show", "bracket-mode1"]);
    let blocks: Vec<&str> = text.split("[[sensors]]").collect();
    let tail_at = blocks[3].find("[control]").unwrap();
    let sensors = [blocks[1], blocks[2], &blocks[3][..tail_at]];
    let rest = &blocks[3][tail_at..];
    let mut margins = Vec::new();
    for (i, s) in sensors.iter().enumerate() {
        let p = write_case(
            &format!("b1_sensor{i}.toml"),
            &format!("{}[[sensors]]{s}{rest}", blocks[0]),
        );
        let (code, out, err) = modalspace(&["run", p.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{err}");
        let s = json(&out);
        margins.push(s["designs"][0]["max_real_part"].as_f64().unwrap());
        if i != 1 {
            assert!(reduction_db(&s["designs"][0], 1) >= 25.0);
        }
    }
    assert!(margins[0] < -10.0, "co-located: {margins:?}");
    assert!(margins[1] > 0.0, "cross-axis alone is unstable: {margins:?}");
    assert!(margins[2] < -5.0, "non-co-located: {margins:?}");
}

/// Force limits saturate the simulated force; seeded noise repeats; an
/// impulse response settles; coupled LQR with a Kalman observer designs.
#[test]
fn limits_noise_impulse_and_lqr_kalman() {
    let case = GOOD
        .replace("node = 11\ndof = \"y\"", "node = 11\ndof = \"y\"\nlimit_n = 0.1")
        .replace(
            "type = \"imsc-pole-placement\"",
            "type = \"imsc-pole-placement\"\n\n[[control.controllers]]\ntype = \"coupled-lqr\"\nr = [1e-3]",
        )
        .replace(
            "modes = [1]\n",
            "modes = [1]\nobserver = { type = \"kalman\", process_noise = 1.0, sensor_noise = 1e-12, modes = [1, 2, 3, 4, 5, 6] }\n",
        )
        + "\n[simulation]\ndt_s = 1e-4\nduration_s = 0.5\n\n[[simulation.runs]]\nname = \"step\"\nsignal = { type = \"step\" }\n\n[[simulation.runs]]\nname = \"impulse\"\nsignal = { type = \"impulse\", area_ns = 0.01 }\n\n[[simulation.runs]]\nname = \"noise\"\nsignal = { type = \"noise\", psd_n2s = 1e-4, seed = 7 }\n";
    let p = write_case("limits.toml", &case);
    let (code, out, err) = modalspace(&["run", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let s = json(&out);
    assert_eq!(s["designs"].as_array().unwrap().len(), 2);
    for d in s["designs"].as_array().unwrap() {
        assert!(d["stable"].as_bool().unwrap(), "{}", d["label"]);
        for (name, fig) in d["runs"].as_array().unwrap().iter().map(|r| (&r[0], &r[1])) {
            let f = fig["peak_force_n"].as_f64().unwrap();
            assert!(f <= 0.1 + 1e-15, "{name}: {f} N over the 0.1 N limit");
        }
    }
    // The step saturates pole placement (its unlimited peak force is 0.34 N).
    let step = &s["designs"][0]["runs"][0][1];
    assert_eq!(step["peak_force_n"].as_f64().unwrap(), 0.1);
    // The open-loop impulse response decays into its 2 % band only after
    // about ln(50) / (zeta omega_1) = 2.7 s: not within 0.5 s.
    assert!(s["open_loop"][1][1]["settling_s"].is_null());
    assert!(s["designs"][0]["runs"][1][1]["settling_s"].as_f64().unwrap() < 0.5);
    // Seeded noise: identical on a second run.
    let (_, out2, _) = modalspace(&["run", p.to_str().unwrap(), "--json"]);
    assert_eq!(out, out2);
    assert!(s["open_loop"][2][1]["rms"].as_f64().unwrap() > 0.0);
}

#[test]
fn place_avoids_the_node_of_a_target_mode_and_reports_a_valid_bound() {
    // Mode 2 of the simply supported beam has its node at node 11 (mid-span):
    // no choice may sit there, and the best single location is at a quarter
    // point (nodes 6 or 16, x = 0.25 or 0.75 m), where mode 2 peaks.
    let (code, out, err) = modalspace(&[
        "place",
        "--example",
        "ssb-mode1",
        "--targets",
        "2",
        "--actuators",
        "2",
        "--sensors",
        "2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["targets"], serde_json::json!([2]));
    assert_eq!(
        v["n_candidates"],
        serde_json::json!([21, 21]),
        "y DOFs of the case only"
    );
    for role in ["actuators", "sensors"] {
        let r = &v[role];
        let best = r["best_single"][0][0].as_u64().unwrap();
        assert!(best == 6 || best == 16, "{role}: best single location {best}");
        for set in ["greedy", "relaxed"] {
            let chosen: Vec<u64> = r[set]["chosen"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c[0].as_u64().unwrap())
                .collect();
            assert_eq!(chosen.len(), 2);
            assert!(!chosen.contains(&11), "{role} {set}: {chosen:?} contains node 11");
        }
        let (m, b) = (
            r["relaxed"]["measure"].as_f64().unwrap(),
            r["relaxed"]["upper_bound"].as_f64().unwrap(),
        );
        assert!(b >= m - 1e-9, "{role}: bound {b} below the chosen measure {m}");
    }
}

#[test]
fn place_on_the_bracket_and_bad_requests() {
    let (code, out, err) = modalspace(&["place", "--example", "bracket-modes12", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["actuators"]["k"], 2);
    let g = v["actuators"]["greedy"]["measure"].as_f64().unwrap();
    let b = v["actuators"]["relaxed"]["upper_bound"].as_f64().unwrap();
    assert!(g > 0.0 && b >= g - 1e-9, "greedy {g}, bound {b}");

    let (code, _, err) = modalspace(&["place", "--example", "ssb-mode1", "--actuators", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--actuators: `k` = 0 is out of range"), "{err}");
    let (code, _, err) = modalspace(&["place", "--example", "ssb-mode1", "--targets", "9"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains('9'), "{err}");
    let (code, _, err) = modalspace(&["place", "--example", "ssb-mode1", "--dofs", "q"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--dofs"), "{err}");
}

#[test]
fn force_limited_controller_keeps_its_peak_within_the_limit() {
    // Thesis 5.2.2.1 with true-state feedback (no observer): the force-limited
    // IMSC optimal design is the smallest R whose simulated peak force under
    // the 1 N step stays within 0.5 N; the run's own simulation (the same
    // loop through the CLI's simulator) must show a peak force <= 0.5 N, and
    // the plain R = 0.001 design of the thesis pushes harder than that.
    let case = GOOD.split("[[control.controllers]]").next().unwrap().to_string()
        + r#"
[[control.controllers]]
type = "force-limited"
family = "imsc-optimal"
limit_n = 0.5

[[control.controllers]]
type = "imsc-optimal"
r = 1e-5

[simulation]
dt_s = 2e-4
duration_s = 0.5
solver = "ode4"
"#;
    let p = write_case("force_limited.toml", &case);
    let (code, out, err) = modalspace(&["run", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}\n{out}");
    let v = json(&out);
    let designs = v["designs"].as_array().unwrap();
    let peak = |d: &serde_json::Value| d["runs"][0][1]["peak_force_n"].as_f64().unwrap();
    let fl = designs
        .iter()
        .find(|d| d["label"].as_str().unwrap().starts_with("force-limited"))
        .unwrap();
    assert!(peak(fl) <= 0.5 + 1e-9, "force-limited peak {} N", peak(fl));
    assert!(peak(fl) > 0.45, "not the most aggressive: {} N", peak(fl));
    let aggressive = designs.iter().find(|d| d["label"] == "imsc-optimal R=0.00001").unwrap();
    assert!(peak(aggressive) > 0.5, "R = 1e-5 peaks at {} N", peak(aggressive));

    let bad = case.replace("limit_n = 0.5", "limit_n = 1e-9");
    let p = write_case("force_limited_bad.toml", &bad);
    let (code, _, err) = modalspace(&["run", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("limit_n"), "{err}");
}

#[test]
fn prefilter_example_is_unstable_without_and_stable_with_the_filter() {
    let (code, out, err) = modalspace(&["run", "--example", "ssb-spillover-filter", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    let d = &v["designs"][0];
    // The core test's figures (tests/spillover_filter.rs): +23.81 1/s
    // without the filter; with the 2nd-order 50 Hz low-pass the slowest pole
    // is the untouched mode 2, -zeta_2 omega_2.
    let before = d["unfiltered"]["max_real_part"].as_f64().unwrap();
    assert_eq!(d["unfiltered"]["stable"], false);
    assert!((before - 23.81).abs() < 0.01, "unfiltered max real part {before}");
    let mode2 = &v["modes"][1];
    let want =
        -mode2["damping"].as_f64().unwrap() * 2.0 * std::f64::consts::PI * mode2["frequency_hz"].as_f64().unwrap();
    let after = d["max_real_part"].as_f64().unwrap();
    assert_eq!(d["stable"], true);
    assert!((after - want).abs() < 1e-6 * want.abs(), "{after} vs {want}");
    assert!((after + 5.803).abs() < 1e-3, "{after}");
    assert!(v["prefilter"].as_str().unwrap().contains("lowpass order 2, 50 Hz"));
    // The simulated filtered loop (lsim of plant + filter + observer) settles
    // to the exact static response within the run.
    let step = &d["runs"][0][1];
    assert!(step["settling_s"].as_f64().is_some_and(|s| s < 1.0), "{step}");
    assert!(step["peak_force_n"].as_f64().unwrap() > 0.0);
    // With a force limit the run is the sampled runtime controller
    // (Ts = dt_s) behind the digital SOS at 10 kHz: within a few % of the
    // continuous filtered loop (analog filter) when the limit is loose.
    let (_, text, _) = modalspace(&["examples", "--show", "ssb-spillover-filter"]);
    let text = text.replace("node = 11\ndof = \"y\"", "node = 11\ndof = \"y\"\nlimit_n = 1000.0");
    let p = write_case("prefilter-limited.toml", &text);
    let (code, out, err) = modalspace(&["run", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let sampled = &json(&out)["designs"][0]["runs"][0][1];
    for key in ["peak", "peak_force_n", "rms"] {
        let (a, b) = (step[key].as_f64().unwrap(), sampled[key].as_f64().unwrap());
        assert!((a - b).abs() < 0.03 * a, "{key}: continuous {a} vs sampled {b}");
    }
    let (code, out, _) = modalspace(&["check", "--example", "ssb-spillover-filter"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("UNSTABLE  largest real part +23.8097 1/s (without the prefilter)"),
        "{out}"
    );
    assert!(
        out.contains("stable    largest real part -5.8028 1/s (with the prefilter)"),
        "{out}"
    );
    // The exact verdict words of the two lines, in order.
    let words: Vec<String> = verdicts(&out).into_iter().map(|(_, w)| w).collect();
    assert_eq!(words, ["UNSTABLE", "stable"], "{out}");
}

#[test]
fn bad_prefilters_exit_2_at_their_key() {
    let (_, base, _) = modalspace(&["examples", "--show", "ssb-spillover-filter"]);
    for (edit, line, key) in [
        (
            ("cutoff_hz = 50.0", "cutoff_hz = [60.0, 20.0]"),
            36,
            "control.prefilter.cutoff_hz",
        ),
        (("order = 2", "order = 0"), 35, "control.prefilter.order"),
        (
            ("type = \"lowpass\"", "type = \"highpass\""),
            34,
            "control.prefilter.type",
        ),
        (
            ("type = \"lowpass\"", "type = \"bandpass\""),
            36,
            "control.prefilter.cutoff_hz",
        ),
        (
            (
                "type = \"lowpass\"\norder = 2\ncutoff_hz = 50.0",
                "type = \"bandpass\"\norder = 2\ncutoff_hz = [90.0, 40.0]",
            ),
            36,
            "low_hz < high_hz",
        ),
        (
            ("observer = { type = \"luenberger\", factor = 5.0, modes = [1] }", ""),
            // The [control.prefilter] header: the key's own line.
            33,
            "a prefilter needs an observer",
        ),
    ] {
        let text = base.replace(edit.0, edit.1);
        let p = write_case("prefilter.toml", &text);
        let (code, _, err) = modalspace(&["check", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{edit:?}: {err}");
        assert!(err.contains(key), "{edit:?}: {err}");
        if line > 0 {
            assert!(err.contains(&format!("prefilter.toml:{line}:")), "{edit:?}: {err}");
        }
    }
}

const ALLOCATION_CASE: &str = r#"title = "allocation"
[model]
source = "beam"
n_modes = 6
damping = 0.01

[[actuators]]
name = "a6"
node = 6
dof = "y"
limit_n = LIMIT6

[[actuators]]
name = "a9"
node = 9
dof = "y"
limit_n = LIMIT9

[[disturbances]]
name = "d4"
node = 4
dof = "y"

[[sensors]]
name = "s10"
node = 10
dof = "y"
quantity = "displacement"

[control]
modes = [1]
observer = { type = "luenberger", factor = 5.0, modes = [1, 2, 3, 4, 5, 6] }
allocation = "qp"

[[control.controllers]]
type = "coupled-lqr"
r = 1e-2

[simulation]
dt_s = 1e-4
duration_s = 0.5
solver = "ode4"

[[simulation.runs]]
name = "step"
signal = { type = "step", amplitude_n = 1.0 }
"#;

/// (method, chosen, peak force N, RMS residual) of the allocation runs of design 0.
fn allocation_figures(limit6: &str, limit9: &str, method: &str) -> Vec<(String, bool, f64, f64)> {
    allocation_figures_r(limit6, limit9, method, "1e-2")
}

fn allocation_figures_r(limit6: &str, limit9: &str, method: &str, r: &str) -> Vec<(String, bool, f64, f64)> {
    let text = ALLOCATION_CASE
        .replace("r = 1e-2", &format!("r = {r}"))
        .replace("LIMIT6", limit6)
        .replace("LIMIT9", limit9)
        .replace("allocation = \"qp\"", &format!("allocation = \"{method}\""));
    let p = write_case(&format!("alloc-{limit6}-{limit9}-{method}-{r}.toml"), &text);
    let (code, out, err) = modalspace(&["run", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    let runs = v["designs"][0]["allocation"][0][1].as_array().unwrap().clone();
    runs.iter()
        .map(|r| {
            (
                r["method"].as_str().unwrap().to_string(),
                r["chosen"].as_bool().unwrap(),
                r["peak_force_n"].as_f64().unwrap(),
                r["rms_residual"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn constrained_allocation_reports_what_saturation_costs() {
    // Two actuators on mode 1, the one at node 6 limited to 0.02 N, the one
    // at node 9 to 1 N: saturation clips both in proportion, the QP moves
    // the demand the first cannot give onto the second.
    let f = allocation_figures("0.02", "1.0", "qp");
    assert_eq!(
        (f[0].0.as_str(), f[0].1, f[1].0.as_str(), f[1].1),
        ("saturate", false, "qp", true)
    );
    for (m, _, peak, _) in &f {
        assert!(*peak <= 1.0 + 1e-6, "{m}: peak {peak} N above the 1 N limit");
    }
    let (sat, qp) = (f[0].3, f[1].3);
    eprintln!("RMS residual: saturate {sat:.4e}, qp {qp:.4e}");
    assert!(qp < 0.5 * sat && qp > 0.0, "qp {qp} vs saturate {sat}");
    // R = 1e-3 drives modal demands to 3e5 (observer peaking) next to a
    // 1e6 N limit: the scaled QP still solves every sample, and its forces
    // stay within the limits.
    for (m, _, peak, _) in &allocation_figures_r("0.02", "1e6", "qp", "1e-3") {
        assert!(*peak <= 1e6 * (1.0 + 1e-9), "{m}: peak {peak} N");
    }
    // With the second actuator unlimited the QP realises every demand.
    let f = allocation_figures("0.02", "1e6", "saturate");
    assert!(f[0].1 && !f[1].1);
    assert!(f[1].3 < 1e-6 * f[0].3, "{f:?}");
    // Loose limits: both realise every demand (residual ~0); the QP's
    // force differs from the minimum-norm one only along the null space of
    // B_L, which its 1e-8 Tikhonov term pins loosely (0.1 % in the peak).
    let f = allocation_figures("1e6", "1e6", "qp");
    assert!(f[0].3 < 1e-9 && f[1].3 < 1e-6, "{f:?}");
    assert!((f[0].2 - f[1].2).abs() < 1e-2 * f[0].2, "{f:?}");
    // Bad requests exit 2 at the key.
    for (edit, msg) in [
        (("allocation = \"qp\"", "allocation = \"greedy\""), "control.allocation"),
        (("limit_n = LIMIT9", ""), "needs a limit_n on every actuator"),
    ] {
        let text = ALLOCATION_CASE
            .replace(edit.0, edit.1)
            .replace("LIMIT6", "1")
            .replace("LIMIT9", "1");
        let p = write_case("alloc-bad.toml", &text);
        let (code, _, err) = modalspace(&["run", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(msg) && err.contains("alloc-bad.toml:"), "{err}");
    }
}

#[test]
fn robust_reports_margins_monte_carlo_and_the_worst_case() {
    let dir = std::env::temp_dir().join(format!("modalspace-robust-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, out, err) = modalspace(&[
        "robust",
        "--example",
        "ssb-mode1",
        "--samples",
        "200",
        "--seed",
        "7",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    let designs = v["designs"].as_array().unwrap();
    assert_eq!(designs.len(), 2, "{out}");
    for d in designs {
        let m = &d["margins"];
        // The Kalman loops: pole placement stable from -44.9 % up, optimal
        // everywhere in [0.5, 2]; neither has an upper limit.
        let low = m["frequency_shift"]["low"].as_f64().unwrap_or(0.0);
        assert!(low < 0.6, "{low}");
        assert!(m["frequency_shift"]["high"].is_null(), "{m}");
        assert!(m["delay_s"].as_f64().unwrap() > 1e-3, "{m}");
        assert_eq!(m["fragile"], false);
        assert_eq!(m["per_mode_shift"].as_array().unwrap().len(), 6);
        assert_eq!(m["gain"][0]["actuator"], "actuator@11");
        assert!(m["gain"][0]["high_db"].as_f64().unwrap() > 3.0, "{m}");
        assert!(m["disk"]["alpha"].as_f64().unwrap() > 0.3, "{m}");
        let mc = &d["monte_carlo"];
        assert_eq!(mc["n_samples"], 200);
        assert_eq!(mc["seed"], 7);
        assert_eq!(mc["n_unstable"], 0, "{mc}");
        let (lo, hi) = (
            mc["confidence_95"][0].as_f64().unwrap(),
            mc["confidence_95"][1].as_f64().unwrap(),
        );
        assert!(lo == 0.0 && hi > 0.0 && hi < 0.03, "{mc}");
        let red = &mc["reductions_db"][0];
        assert_eq!(red[0], 1);
        assert!(red[1].as_f64().unwrap() > 15.0, "{mc}"); // p5 of the mode-1 reduction
        assert!(d["worst_case"]["max_real_part"].as_f64().unwrap() < 0.0, "{d}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, v);
    for png in ["robust_shift.png", "robust_histogram_1.png", "robust_frf_1.png"] {
        assert!(
            dir.join(png).exists(),
            "{png} missing in {:?}",
            std::fs::read_dir(&dir).unwrap().collect::<Vec<_>>()
        );
    }
    // The same seed gives the same numbers; another seed other samples.
    let seeded = |seed: &str| {
        modalspace(&[
            "robust",
            "--example",
            "ssb-mode1",
            "--samples",
            "200",
            "--seed",
            seed,
            "--json",
        ])
    };
    let again = seeded("7");
    assert_eq!(json(&again.1), v);
    let other = seeded("8");
    assert_ne!(
        json(&other.1)["designs"][0]["monte_carlo"],
        v["designs"][0]["monte_carlo"]
    );
    // check and run print the margins beside the verdict; run --json carries them.
    let (code, out, _) = modalspace(&["check", "--example", "ssb-mode1"]);
    assert_eq!(code, 0);
    assert!(out.contains("frequency shift -44.") && out.contains("/ none"), "{out}");
    let (code, out, _) = modalspace(&["run", "--json"]);
    assert_eq!(code, 0);
    let run = json(&out);
    assert!(
        run["designs"][0]["margins"]["frequency_shift"]["low"].as_f64().unwrap() < 0.98,
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // With the runtime's sample time the sampled loop (exact delay) joins the margins.
    let (_, shown, _) = modalspace(&["examples", "--show", "ssb-mode1"]);
    let p = write_case(
        "sampled.toml",
        &shown.replace("samples = 1000", "samples = 20\nsample_time_s = 1e-4"),
    );
    let (code, out, err) = modalspace(&["check", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // The runtime loop at 10 kHz keeps stability only from -10.5 % (the analog one from -44.9 %).
    assert!(out.contains("sampled at 1.000e-4 s: frequency shift -10.4"), "{out}");
    assert!(out.contains("delay 5.911e-3 s"), "{out}");
    let (code, out, err) = modalspace(&["robust", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    let s = &v["designs"][0]["margins"]["sampled"];
    assert_eq!(s["stable"], true);
    let (tau, analog) = (
        s["delay_s"].as_f64().unwrap(),
        v["designs"][0]["margins"]["delay_s"].as_f64().unwrap(),
    );
    assert!((tau - analog).abs() < 2e-4, "sampled {tau} s vs analog {analog} s");
}

#[test]
fn fragile_loops_are_flagged_and_bad_robustness_sections_exit_2() {
    // The thesis's Luenberger observer at 5x on all 6 modes: stable on the exact model only.
    let fragile = GOOD.replace(
        "[control]\nmodes = [1]\n",
        "[control]\nmodes = [1]\nobserver = { type = \"luenberger\", factor = 5.0, modes = [1, 2, 3, 4, 5, 6] }\n",
    );
    let p = write_case("fragile.toml", &fragile);
    let (code, out, err) = modalspace(&["check", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let text = format!("{out}{err}");
    // "LABEL: stable on the exact model only": the word after ": " is
    // exactly "stable" (a substring test would also accept "unstable").
    assert!(text.contains(": stable on the exact model only"), "{text}");
    let (_, out, _) = modalspace(&["robust", p.to_str().unwrap(), "--samples", "50", "--json"]);
    let v = json(&out);
    assert_eq!(v["designs"][0]["margins"]["fragile"], true, "{out}");
    let low = v["designs"][0]["margins"]["frequency_shift"]["low"].as_f64().unwrap();
    assert!(low > 0.99, "{low}");
    assert!(
        v["designs"][0]["monte_carlo"]["n_unstable"].as_u64().unwrap() == 0
            || !v["warnings"].as_array().unwrap().is_empty()
    );
    let bad: [(&str, &str, &[&str]); 6] = [
        (
            "rb_ts.toml",
            "[robustness]\nsample_time_s = 1e-4\n",
            &["robustness.sample_time_s", "needs an observer"],
        ),
        (
            "rb_key.toml",
            "[robustness]\nfrequence = 0.02\n",
            &["unknown field `frequence`"],
        ),
        (
            "rb_bound.toml",
            "[robustness]\nfrequency = -0.1\n",
            &["robustness.frequency"],
        ),
        (
            "rb_dist.toml",
            "[robustness]\ndamping = { distribution = \"normal\" }\n",
            &["robustness.damping", "sigma"],
        ),
        (
            "rb_resid.toml",
            "[robustness]\nresidual_modes = 3\n",
            &["robustness.residual_modes"],
        ),
        (
            "rb_range.toml",
            "[robustness]\nshift_range = [1.0, 2.0]\n",
            &["robustness.shift_range"],
        ),
    ];
    for (name, section, needles) in bad {
        let p = write_case(name, &format!("{GOOD}\n{section}"));
        let (code, _, err) = modalspace(&["robust", p.to_str().unwrap(), "--samples", "5"]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(name), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err:?}");
        }
    }
}
