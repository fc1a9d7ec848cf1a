"""Readers and the CLI at their boundaries (issue 16): a truncated model file
is read with a warning (`strict=True` / `--strict`: refused), and the CLI
names the file of every reader error."""

import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

import modalspace as ms

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def cut_pch(tmp_path):
    """beam_modes.pch cut in the header of mode 3's eigenvector block."""
    lines = (FIXTURES / "nastran" / "beam_modes.pch").read_text().splitlines(keepends=True)
    n = next(i for i, l in enumerate(lines) if "MODE =     3" in l)
    p = tmp_path / "cut.pch"
    p.write_text("".join(lines[:n]))
    return p


def test_truncated_pch_warns_and_strict_raises(tmp_path):
    p = cut_pch(tmp_path)
    with pytest.warns(UserWarning, match=r"cut\.pch: incomplete file: .*after mode 2 is cut off"):
        model, report = ms.read_model(p)
    assert model.n_modes == 2
    assert len(report["incomplete"]) == 1
    with pytest.raises(ms.InputError, match=r"cut\.pch: incomplete file \(strict reading\)"):
        ms.read_model(p, strict=True)
    with pytest.raises(ms.InputError, match="after mode 2 is cut off"):
        ms.ModalModel.from_file(p, strict=True)


def test_complete_files_read_without_warning(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model, report = ms.read_model(FIXTURES / "nastran" / "beam_modes.pch", strict=True)
    assert model.n_modes == 3 and report["incomplete"] == []


def run(*args):
    exe = shutil.which("modalspace")
    assert exe is not None, "pip install . must put `modalspace` on PATH"
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=120)


def test_cli_modes_names_the_file_and_strict_refuses(tmp_path):
    p = cut_pch(tmp_path)
    r = run("modes", str(p))
    assert r.returncode == 0, r.stderr
    assert "warning: " in r.stdout and "cut off" in r.stdout
    r = run("modes", str(p), "--strict")
    assert r.returncode == 2
    assert f"{p}: incomplete file" in r.stderr
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"\x00\x01hello")
    r = run("modes", str(junk))
    assert r.returncode == 2
    assert str(junk) in r.stderr


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_the_console_script_stops_on_a_signal_without_a_staging_folder(tmp_path, sig):
    # `python -m modalspace` is the console script: the same handler as the binary.
    base = (Path(__file__).resolve().parents[2] / "crates" / "modal-cli" / "src" / "examples" / "ssb-mode1.toml").read_text()
    case = tmp_path / "long.toml"
    case.write_text(base.replace("dt_s = 1e-4", "dt_s = 1e-5").replace("duration_s = 1.0", "duration_s = 4.0"))
    out = tmp_path / "out"
    child = subprocess.Popen([sys.executable, "-m", "modalspace", "run", str(case), "--quiet", "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    staging = tmp_path / f".out.tmp-{child.pid}"
    t0 = time.monotonic()
    while not staging.exists():
        assert child.poll() is None, "finished before writing: " + child.stderr.read().decode()
        assert time.monotonic() - t0 < 120, "no staging folder"
        time.sleep(0.002)
    child.send_signal(sig)
    sent = time.monotonic()
    code = child.wait(timeout=10)
    assert code == 130, child.stderr.read().decode()
    assert time.monotonic() - sent < 5
    assert not staging.exists(), "staging folder left behind"
    assert not out.exists(), "a half-written output folder"
