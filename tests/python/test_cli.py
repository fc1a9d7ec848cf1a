"""The modalspace command installed by `pip install .`."""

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
    assert float(perf[-1].split("1: ")[1].split()[0]) >= 30.0


def test_check_reports_spillover_verdicts():
    p = run("check", "--example", "ssb-modes12")
    assert p.returncode == 0, p.stderr
    assert "coupled-pole-placement" in p.stdout and "stable" in p.stdout


def test_no_argument_runs_the_default_case():
    assert run().returncode == 0


def test_unknown_command_is_exit_code_2():
    p = run("frobnicate")
    assert p.returncode == 2
    assert "frobnicate" in p.stderr


def test_python_module_runs_the_same_cli():
    p = subprocess.run([sys.executable, "-m", "modalspace", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and "modalspace" in p.stdout
