"""The modalspace command installed by `pip install .`."""

import re
import shutil
import subprocess
import sys


def run(*args):
    exe = shutil.which("modalspace")
    assert exe is not None, "pip install . must put `modalspace` on PATH"
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=120)


def test_run_prints_the_thesis_case():
    p = run("run")
    assert p.returncode == 0, p.stderr
    assert "23.085" in p.stdout and "826.803" in p.stdout
    assert "12 states" in p.stdout
    assert "actuator@11 cannot act on mode 2" in p.stdout
    perf = [l for l in p.stdout.splitlines() if l.strip().startswith("imsc-pole-placement") and "1: " in l]
    assert perf, p.stdout
    # The thesis: > 30 dB. Measured +33.0 dB (chirp run, printed to 0.1 dB);
    # bound 0.5 dB below (was 30).
    assert float(perf[-1].split("1: ")[1].split()[0]) >= 32.5


def test_check_reports_spillover_verdicts():
    p = run("check", "--example", "ssb-modes12")
    assert p.returncode == 0, p.stderr
    # The verdict word of each closed-loop line, exactly ("stable" in
    # p.stdout would also accept "unstable").
    verdicts = re.findall(r"^\s+(\S.*?)\s+(\S+)\s+largest real part", p.stdout, flags=re.M)
    assert verdicts == [("coupled-pole-placement zeta=0.7071", "stable")], p.stdout
    assert not re.search(r"\bunstable\b", p.stdout, flags=re.I), p.stdout


def test_no_argument_runs_the_default_case():
    assert run().returncode == 0


def test_unknown_command_is_exit_code_2():
    p = run("frobnicate")
    assert p.returncode == 2
    assert "frobnicate" in p.stderr


def test_python_module_runs_the_same_cli():
    p = subprocess.run([sys.executable, "-m", "modalspace", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and "modalspace" in p.stdout


def test_json_summary_and_output_folder(tmp_path):
    import json

    out = tmp_path / "res"
    p = run("run", "--example", "ssb-modes12", "--json", "--out", str(out))
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["all_stable"]
    red = {r["mode"]: r["reduction_db"] for r in s["designs"][0]["reductions"]}
    # Measured 34.40 and 23.95 dB; bounds about 0.4 dB below (were 20, 20).
    assert red[1] >= 34.0 and red[2] >= 23.5
    assert json.loads((out / "summary.json").read_text()) == s
    import numpy as np

    with np.load(out / "time_step.npz") as z:
        assert z["y"].shape == (2, 5000, 2)
        assert list(z["labels"]) == ["open loop", s["designs"][0]["label"]]
        # The recorded peak of the first sensor is the summary's open-loop peak.
        assert abs(np.abs(z["y"][0, :, 0]).max() - s["open_loop"][0][1]["peak"]) <= 1e-12 * s["open_loop"][0][1]["peak"]


def test_broken_case_leaves_no_folder(tmp_path):
    case = tmp_path / "bad.toml"
    case.write_text('[model]\nsource = "beam"\nn_modes = "six"\n')
    out = tmp_path / "res"
    p = run("run", str(case), "--out", str(out))
    assert p.returncode == 2
    assert "bad.toml:3" in p.stderr and "invalid type" in p.stderr
    assert not out.exists()
    assert [f.name for f in tmp_path.iterdir()] == ["bad.toml"]
