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
    assert!(reduction(&out, "imsc-pole-placement", 1) >= 30.0, "{out}");
    assert!(reduction(&out, "imsc-optimal", 1) >= 20.0, "{out}");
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
    assert!(reduction(&out, "coupled-pole-placement", 1) >= 20.0, "{out}");
    assert!(reduction(&out, "coupled-pole-placement", 2) >= 20.0, "{out}");
    assert!(!out.contains("UNSTABLE"));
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
    assert!(out.contains("stable") && out.contains("actuator actuator@11 cannot act on mode 2"));
    let p = write_case("good.toml", GOOD);
    let (code, out, err) = modalspace(&["check", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("imsc-pole-placement"));
}

#[test]
fn broken_case_files_exit_2_with_file_line_and_key() {
    let cases: [(&str, String, &[&str]); 7] = [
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
            // Inside the flattened [model] table the toml span is the table's
            // header line (2), not the key's line.
            GOOD.replace("n_modes = 6", "n_modes = \"six\""),
            &[":2:", "invalid type", "expected usize"],
        ),
        (
            "unknown.toml",
            GOOD.replace("damping = 0.01", "damping = 0.01\ndampening = 0.02"),
            &[":2:", "unknown field `dampening`"],
        ),
        (
            "node.toml",
            GOOD.replace("node = 11", "node = 99"),
            &["unknown node 99"],
        ),
        (
            "uncontrollable.toml",
            GOOD.replace("modes = [1]", "modes = [2]"),
            &["mode 2 is uncontrollable"],
        ),
        (
            "quantity.toml",
            GOOD.replace("\"displacement\"", "\"jerk\""),
            &["sensors[0].quantity", "unknown sensor quantity"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write_case(name, &text);
        let (code, _, err) = modalspace(&["run", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err:?}");
        }
        if !name.starts_with("node") && !name.starts_with("uncontrollable") && !name.starts_with("quantity") {
            assert!(err.contains(name), "{name}: the message must name the file: {err}");
        }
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
