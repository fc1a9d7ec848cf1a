//! The `modalspace` binary at its boundaries (issue 16): reader errors name
//! the file, bad values and sizes are input errors at their file, line and
//! key, the output folder never replaces the user's files, interrupts leave
//! no staging folder, and incomplete model files are reported (`--strict`:
//! refused).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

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

/// A fresh folder of this test process, `name`d.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("modalspace-boundary-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(rel)
}

/// The first `n` lines of `from` written to `to`.
fn head_lines(from: &Path, n: usize, to: &Path) {
    let text = std::fs::read_to_string(from).unwrap();
    let kept: String = text.split_inclusive('\n').take(n).collect();
    std::fs::write(to, kept).unwrap();
}

const BASE: &str = r#"[model]
source = "beam"
n_modes = 4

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
type = "imsc-optimal"
r = 1e-3
"#;

/// Runs `modalspace ARGS CASE` on `text` written as `name` and asserts exit
/// 2 with the file, `line` and every needle in the message.
fn assert_input_error(dir: &Path, name: &str, text: &str, line: usize, needles: &[&str]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    let t = Instant::now();
    let (code, _, err) = modalspace(&["run", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{name}: {err}");
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "{name}: refused only after {:?}",
        t.elapsed()
    );
    let at = format!("{}:{line}: ", p.display());
    assert!(err.contains(&at), "{name}: {at:?} not in {err:?}");
    for n in needles {
        assert!(err.contains(n), "{name}: {n:?} not in {err:?}");
    }
    err
}

#[test]
fn modes_reader_errors_name_the_file_and_case_model_files_too() {
    let dir = scratch("modes");
    // A corrupted UFF: a value replaced by text.
    let uff = dir.join("broken.uff");
    let text = std::fs::read_to_string(fixture("pyuff_3dof.uff")).unwrap();
    let at = text
        .find("E+")
        .or_else(|| text.find("e+"))
        .expect("an exponent in the fixture");
    let mut bad = text.clone();
    bad.replace_range(at - 3..at + 4, "xxxxxxx");
    std::fs::write(&uff, &bad).unwrap();
    let (code, _, err) = modalspace(&["modes", uff.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{}: ", uff.display())), "{err}");
    assert!(err.contains("line "), "{err}");
    // Not a model file at all: named once.
    let junk = dir.join("junk.bin");
    std::fs::write(&junk, b"\x00\x01hello").unwrap();
    let (code, _, err) = modalspace(&["modes", junk.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.matches(junk.to_str().unwrap()).count(), 1, "{err}");
    // A case with source = "file": the case file, line, key and the model file.
    let case = BASE.replace(
        "source = \"beam\"\nn_modes = 4",
        "source = \"file\"\npath = \"broken.uff\"\nn_modes = 4",
    );
    let err = assert_input_error(&dir, "file.toml", &case, 3, &["model.path", "broken.uff: line "]);
    assert!(err.contains(uff.to_str().unwrap()), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn type_errors_name_the_key() {
    let dir = scratch("types");
    let sim = format!("{BASE}\n[simulation]\nduration_s = 0.1\ndt_s = \"x\"\n");
    assert_input_error(
        &dir,
        "dt.toml",
        &sim,
        27,
        &["simulation.dt_s: invalid type", "expected f64"],
    );
    let n = BASE.replace("n_modes = 4", "n_modes = \"six\"");
    assert_input_error(&dir, "n_modes.toml", &n, 3, &["model.n_modes: invalid type"]);
    let node = BASE.replace("node = 11", "node = 1.5");
    assert_input_error(&dir, "node.toml", &node, 6, &["actuators[0].node: invalid type"]);
    let gain = BASE.replace("quantity = \"displacement\"", "quantity = \"displacement\"\ngain = [1]");
    assert_input_error(&dir, "gain.toml", &gain, 17, &["sensors[0].gain: invalid type"]);
    // Inside tables read as tagged enums (controllers, observers, signals).
    let r = BASE.replace("r = 1e-3", "r = \"x\"");
    assert_input_error(
        &dir,
        "r.toml",
        &r,
        23,
        &["control.controllers[0].r: invalid type: string \"x\""],
    );
    let r1 = BASE.replace("r = 1e-3", "r = [1e-3, true]");
    assert_input_error(
        &dir,
        "r1.toml",
        &r1,
        23,
        &["control.controllers[0].r[1]: invalid type: boolean"],
    );
    let factor = BASE.replace(
        "modes = [1]\n",
        "modes = [1]\nobserver = { type = \"luenberger\", factor = \"big\" }\n",
    );
    assert_input_error(
        &dir,
        "factor.toml",
        &factor,
        20,
        &["control.observer.factor: invalid type"],
    );
    let amp = format!(
        "{BASE}\n[simulation]\n\n[[simulation.runs]]\nname = \"s\"\nsignal = {{ type = \"step\",\n  amplitude_n = \"x\" }}\n"
    );
    assert_input_error(
        &dir,
        "amp.toml",
        &amp,
        30,
        &["simulation.runs[0].signal.amplitude_n: invalid type"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn observer_signal_and_sensor_values_are_input_errors_at_their_key() {
    let dir = scratch("values");
    let luenberger = BASE.replace(
        "modes = [1]\n",
        "modes = [1]\nobserver = { type = \"luenberger\", factor = 0.0 }\n",
    );
    assert_input_error(
        &dir,
        "factor.toml",
        &luenberger,
        20,
        &["control.observer.factor", "got 0"],
    );
    let no_sensors = BASE
        .replace("[[sensors]]\nnode = 10\ndof = \"y\"\nquantity = \"displacement\"\n", "")
        .replace(
            "modes = [1]\n",
            "modes = [1]\nobserver = { type = \"kalman\", sensor_noise = 1e-6 }\n",
        );
    assert_input_error(
        &dir,
        "no_sensors.toml",
        &no_sensors,
        16,
        &["control.observer", "[[sensors]]"],
    );
    let nan = format!(
        "{BASE}\n[simulation]\nduration_s = 0.1\n\n[[simulation.runs]]\nname = \"s\"\nsignal = {{ type = \"step\", amplitude_n = nan }}\n"
    );
    assert_input_error(
        &dir,
        "nan.toml",
        &nan,
        30,
        &["simulation.runs[0].signal.amplitude_n", "finite", "NaN"],
    );
    let gain = BASE.replace("quantity = \"displacement\"", "quantity = \"displacement\"\ngain = 0.0");
    assert_input_error(&dir, "gain0.toml", &gain, 17, &["sensors[0].gain", "nonzero", "got 0"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sizes_are_refused_with_the_memory_and_the_limit() {
    let dir = scratch("sizes");
    let sim = |extra: &str| format!("{BASE}\n[simulation]\n{extra}\n");
    let sweep: Vec<String> = (0..100_000).map(|k| format!("{:e}", 1e-4 * (1.0 + k as f64))).collect();
    let runs: String = (0..10_000)
        .map(|k| format!("\n[[simulation.runs]]\nname = \"r{k}\"\nsignal = {{ type = \"step\" }}\n"))
        .collect();
    let cases: Vec<(&str, String, usize, Vec<&str>)> = vec![
        (
            "points.toml",
            format!("{BASE}\n[frf]\npoints = 4611686018427387904\n"),
            26,
            vec!["frf.points", "4611686018427387904 points", "GiB", "limit is 1000000 points"],
        ),
        (
            "elements.toml",
            BASE.replace("source = \"beam\"\nn_modes = 4", "source = \"fe-beam\"\nn_modes = 4\nn_elements = 100000"),
            4,
            vec!["model.n_elements", "100000 elements", "GiB", "limit is 1000 elements"],
        ),
        (
            "order.toml",
            BASE.replace(
                "modes = [1]\n",
                "modes = [1]\nobserver = { type = \"luenberger\" }\nprefilter = { type = \"lowpass\", cutoff_hz = 50.0, order = 1000000000 }\n",
            ),
            21,
            vec!["control.prefilter.order", "order 1000000000", "GiB", "limit is order 20"],
        ),
        (
            "duration.toml",
            sim("duration_s = 1e9"),
            25,
            vec!["simulation.dt_s", "1.0000e13 steps", "GiB", "the limit is 2.147e9 B"],
        ),
        (
            "dt.toml",
            sim("dt_s = 1e-12"),
            26,
            vec!["simulation.dt_s", "5.0000e11 steps", "GiB", "the limit is 2.147e9 B"],
        ),
        (
            "sweep.toml",
            BASE.replace("r = 1e-3", &format!("r = [{}]", sweep.join(", "))),
            23,
            vec!["control.controllers[0].r", "100000 designs", "limit is 100"],
        ),
        (
            "runs.toml",
            format!("{BASE}\n[simulation]\nduration_s = 0.1\n{runs}"),
            0,
            vec!["simulation.runs[100]", "10000 runs", "limit is 100"],
        ),
    ];
    for (name, text, line, needles) in cases {
        if line == 0 {
            // The 101st run's header line.
            let line = text.lines().position(|l| l == "name = \"r100\"").unwrap();
            assert_input_error(&dir, name, &text, line, &needles);
        } else {
            assert_input_error(&dir, name, &text, line, &needles);
        }
    }
    // The built-in examples stay inside the limits.
    let (code, out, err) = modalspace(&["examples"]);
    assert_eq!(code, 0, "{err}");
    for name in out.lines().filter_map(|l| l.split_whitespace().next()) {
        let (code, _, err) = modalspace(&["check", "--example", name]);
        assert_eq!(code, 0, "{name}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_sweeps_zero_decimation_runs_without_disturbances_and_duplicate_run_names_are_refused() {
    let dir = scratch("refused");
    let empty = BASE.replace("r = 1e-3", "r = []");
    assert_input_error(
        &dir,
        "empty_r.toml",
        &empty,
        23,
        &["control.controllers[0].r", "got []"],
    );
    let deci = format!("{BASE}\n[output]\ndecimation = 0\n");
    assert_input_error(&dir, "deci.toml", &deci, 26, &["output.decimation", "got 0"]);
    let no_dist =
        format!("{BASE}\n[simulation]\nduration_s = 0.1\n").replace("[[disturbances]]\nnode = 6\ndof = \"y\"\n", "");
    assert_input_error(&dir, "no_dist.toml", &no_dist, 22, &["simulation:", "[[disturbances]]"]);
    let dup = format!(
        "{BASE}\n[simulation]\nduration_s = 0.1\n\n[[simulation.runs]]\nname = \"a\"\nsignal = {{ type = \"step\" }}\n\n[[simulation.runs]]\nname = \"a\"\nsignal = {{ type = \"impulse\" }}\n"
    );
    assert_input_error(
        &dir,
        "dup.toml",
        &dup,
        33,
        &["simulation.runs[1].name", "simulation.runs[0]"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Names of the entries of `dir`.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn out_dir_replaces_only_folders_it_wrote_and_keeps_links() {
    let dir = scratch("outdir");
    let case = dir.join("c.toml");
    std::fs::write(&case, BASE).unwrap();
    let c = case.to_str().unwrap();
    // A folder with a summary.json and the user's data: refused, both kept.
    let user = dir.join("user");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("summary.json"), "{}").unwrap();
    std::fs::write(user.join("data.csv"), "1,2\n").unwrap();
    let (code, _, err) = modalspace(&["frf", c, "--quiet", "--out", user.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(user.to_str().unwrap()) && err.contains("data.csv"),
        "{err}"
    );
    assert_eq!(names(&user), ["data.csv", "summary.json"]);
    // Our own folder is replaced; a file added to it makes it foreign.
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    assert_eq!(modalspace(&["frf", c, "--quiet", "--out", o]).0, 0);
    assert!(names(&out).contains(&".modalspace-manifest".to_string()));
    assert_eq!(modalspace(&["frf", c, "--quiet", "--out", o]).0, 0);
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (code, _, err) = modalspace(&["frf", c, "--quiet", "--out", o]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("notes.txt"), "{err}");
    assert!(out.join("notes.txt").exists());
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    // A link to the output folder stays a link; its target is replaced.
    #[cfg(unix)]
    {
        let link = dir.join("latest");
        std::os::unix::fs::symlink(&out, &link).unwrap();
        let before = std::fs::metadata(out.join("summary.json")).unwrap().modified().unwrap();
        std::thread::sleep(Duration::from_millis(20));
        let (code, _, err) = modalspace(&["frf", c, "--quiet", "--out", link.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        let after = std::fs::metadata(out.join("summary.json")).unwrap().modified().unwrap();
        assert!(after > before, "the link's target was not rewritten");
    }
    assert!(names(&dir).iter().all(|n| !n.contains(".tmp-")), "{:?}", names(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A case whose output takes seconds to write (a long run, CSV, NPZ, plots).
fn long_case(dir: &Path) -> PathBuf {
    let p = dir.join("long.toml");
    std::fs::write(&p, format!("{BASE}\n[simulation]\ndt_s = 1e-5\nduration_s = 4.0\n")).unwrap();
    p
}

#[cfg(unix)]
#[test]
fn sigterm_stops_the_run_and_removes_its_staging_folder() {
    let dir = scratch("sigterm");
    let case = long_case(&dir);
    let out = dir.join("out");
    for signal in ["-TERM", "-INT"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_modalspace"))
            .args(["run", case.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()])
            .spawn()
            .unwrap();
        let staging = dir.join(format!(".out.tmp-{}", child.id()));
        let t = Instant::now();
        while !staging.exists() {
            assert!(child.try_wait().unwrap().is_none(), "finished before writing");
            assert!(t.elapsed() < Duration::from_secs(120), "no staging folder");
            std::thread::sleep(Duration::from_millis(2));
        }
        let sent = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let t = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            assert!(
                t.elapsed() < Duration::from_secs(5),
                "{signal}: still running 5 s after the signal"
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        assert_eq!(status.code(), Some(130), "{signal}");
        assert!(!staging.exists(), "{signal}: staging folder left behind");
        assert!(!out.exists(), "{signal}: a half-written output folder");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_stale_staging_folder_of_a_dead_process_is_removed_by_the_next_run() {
    let dir = scratch("stale");
    let case = dir.join("c.toml");
    std::fs::write(&case, BASE).unwrap();
    // A process that has ended: its pid is free (or reused by a live one,
    // which the next run would keep; ruled out by checking it is gone).
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    assert!(!Path::new(&format!("/proc/{dead}")).exists() || cfg!(not(target_os = "linux")));
    let stale = dir.join(format!(".old.tmp-{dead}"));
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join("summary.json"), "{}").unwrap();
    // A staging folder of a live process (this one) stays.
    let live = dir.join(format!(".other.tmp-{}", std::process::id()));
    std::fs::create_dir_all(&live).unwrap();
    let out = dir.join("out");
    let (code, _, err) = modalspace(&["frf", case.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(!stale.exists(), "stale staging folder kept");
    assert!(live.exists(), "a live process's staging folder removed");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn truncated_model_files_warn_and_strict_refuses_them() {
    let dir = scratch("truncated");
    // Mode 3's block cut after its header: 2 of 3 modes.
    let pch = dir.join("cut.pch");
    let full = std::fs::read_to_string(fixture("nastran/beam_modes.pch")).unwrap();
    let n = full.lines().position(|l| l.contains("MODE =     3")).unwrap();
    head_lines(&fixture("nastran/beam_modes.pch"), n, &pch);
    let (code, out, err) = modalspace(&["modes", pch.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("warning: ") && out.contains("cut off"), "{out}");
    let (code, _, err) = modalspace(&["modes", pch.to_str().unwrap(), "--strict"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(pch.to_str().unwrap()) && err.contains("incomplete file"),
        "{err}"
    );
    // In a case: the warning in the summary, --strict refuses at model.path.
    let case = BASE
        .replace(
            "source = \"beam\"\nn_modes = 4",
            "source = \"file\"\npath = \"cut.pch\"",
        )
        .replace("node = 11", "node = 3")
        .replace("node = 6", "node = 4")
        .replace("node = 10", "node = 3")
        .replace("dof = \"y\"", "dof = \"z\"");
    let c = dir.join("c.toml");
    std::fs::write(&c, case).unwrap();
    let (code, out, err) = modalspace(&["frf", c.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("warning: ") && out.contains("cut off"), "{out}");
    let (code, _, err) = modalspace(&["frf", c.to_str().unwrap(), "--strict"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("model.path") && err.contains("incomplete file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
