"""Regression guard of issue 15: the built-in examples' summaries stay what they were before
the redesign (tests/regression/README.md says how they were written and when to regenerate).
Not an oracle: the other tests check the numbers against independent references."""

import json
import math
import pathlib
import shutil
import subprocess

import pytest

HERE = pathlib.Path(__file__).resolve().parents[1] / "regression"
CASES = sorted(p.stem for p in HERE.glob("*.json"))
# Relative tolerance on numbers: the guard files are byte-identical on the machine that wrote
# them; 1e-9 admits another CPU's SIMD reduction order in faer and nothing a change of logic does.
RTOL = 1e-9
# Except where a number is the place of an extremum: the frequency at which the disk margin is
# smallest sits at a flat minimum, so a rounding-level change of the loop (faer's SVD
# pseudo-inverse for pinv since issue 15) moves it by about sqrt(eps) of itself (measured on
# bracket-modes12: 1.7e-8 relative, the margin itself unchanged to 1e-9).
EXTREMUM_RTOL = 1e-6
EXTREMUM_PATHS = (".disk.frequency_hz",)


def differences(a, b, path="$"):
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            yield f"{path}: keys {sorted(a.keys() ^ b.keys())} differ"
            return
        for k in a:
            yield from differences(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path}: length {len(a)} != {len(b)}"
            return
        for i, (x, y) in enumerate(zip(a, b)):
            yield from differences(x, y, f"{path}[{i}]")
    elif isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
        if a != b:
            yield f"{path}: {a!r} != {b!r}"
    else:
        rtol = EXTREMUM_RTOL if path.endswith(EXTREMUM_PATHS) else RTOL
        if not (a == b or math.isclose(a, b, rel_tol=rtol, abs_tol=1e-300)):
            yield f"{path}: {a!r} != {b!r}"


def test_the_guard_covers_run_and_robust_of_every_example():
    exe = shutil.which("modalspace")
    names = [l.split()[0] for l in subprocess.run([exe, "examples"], capture_output=True, text=True).stdout.splitlines() if l.strip()]
    assert sorted(f"{c}-{n}" for c in ("robust", "run") for n in names) == CASES


def test_differences_sees_a_changed_number_and_a_changed_word():
    assert list(differences({"a": [1.0, "stable"]}, {"a": [1.0 + 1e-12, "stable"]})) == []
    assert len(list(differences({"a": [1.0, "stable"]}, {"a": [1.0 + 1e-6, "unstable"]}))) == 2
    assert list(differences({"disk": {"frequency_hz": 50.0}}, {"disk": {"frequency_hz": 50.0 + 1e-6}})) == []
    assert len(list(differences({"disk": {"frequency_hz": 50.0}}, {"disk": {"frequency_hz": 50.001}}))) == 1


@pytest.mark.parametrize("case", CASES)
def test_summary_is_unchanged(case):
    command, example = case.split("-", 1)
    exe = shutil.which("modalspace")
    p = subprocess.run([exe, command, "--example", example, "--json"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    want = json.loads((HERE / f"{case}.json").read_text())
    diff = list(differences(json.loads(p.stdout), want))
    assert not diff, "\n".join(diff[:20])
