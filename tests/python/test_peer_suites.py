"""The peers' own test suites run against modalspace (issue 17).

Each peer test file (from the SciPy and python-control that test.sh pins)
runs in a child pytest with tests/python/peers/plugin.py, which substitutes
modalspace's functions for the peer's (only the functions under test) and
records each test's outcome and how often it called a substitute. Per file:

- pass: the test called modalspace and passed with the peer's own assertions
  and tolerances;
- not applicable: the test called modalspace and failed for a reason listed
  in NOT_APPLICABLE below (by test id, parameters included), or whose message
  shows one documented refusal (NOT_APPLICABLE_BY_MESSAGE: the real-only
  TypeError of the matrix equations), each a decision in
  docs/coming-from-python-control.md. A listed
  test that passes fails this harness, so the list stays honest;
- unexercised: the test called none of the substitutes (their tests of
  transfer functions, plotting, their own internals): not counted;
- skipped: skipped by the peer itself (slycot not installed, ...).

Any other failure fails the harness, and so does a pass count below the
floor. The counts are printed and written to target/peer-suites.json; with
MODALSPACE_PEER_TIMING=1 each file also runs without substitution, one run at
a time, and the time of the cases that pass with ours, ours vs the peer's, is
added (docs/benchmarks.md).
"""

from __future__ import annotations

import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import pytest

pytest.importorskip("scipy")
pytest.importorskip("control")

ROOT = pathlib.Path(__file__).resolve().parents[2]
PEERS = pathlib.Path(__file__).resolve().parent / "peers"


def _peer_file(package: str, rel: str) -> pathlib.Path:
    spec = importlib.util.find_spec(package)
    assert spec is not None and spec.origin, package
    return pathlib.Path(spec.origin).parent / rel


# key: (package, test file inside it, -k selection or None, pass floor). The
# selections keep the classes and tests that call the substituted functions
# (the rest of those files tests other functions and would only cost time).
FILES = {
    "scipy_solvers": ("scipy", "linalg/tests/test_solvers.py", None, 125),
    "scipy_ltisys": ("scipy", "signal/tests/test_ltisys.py", "TestPlacePoles or TestLsim", 10),
    "control_mateqn": ("control", "tests/mateqn_test.py", None, 10),
    "control_statefbk": ("control", "tests/statefbk_test.py", None, 49),
    # test_mhe and test_oep (12 s) test their estimators, not lqe/dlqe.
    "control_stochsys": ("control", "tests/stochsys_test.py", "not test_mhe and not test_oep", 8),
    "control_timeresp": (
        "control",
        "tests/timeresp_test.py",
        "forced_response or lsim or squeeze or aliases or interpolation",
        13,
    ),
}

# Why a case does not apply: each a decision in docs/coming-from-python-control.md.
WORDING = (
    "python-control's message wording (match=): modalspace's messages name the argument in its own "
    "words (docs: errors)"
)
METHOD = (
    "method='slycot' or an unknown method: modalspace has one solver and refuses other names with "
    "InputError (a ValueError); python-control raises ControlSlycot/ControlArgument (TypeErrors)"
)
TF_DESIGN = (
    "a transfer function given to a state-space design: TypeError (a wrong type, by the error rule); "
    "python-control raises ValueError 'must be StateSpace'"
)
NN = (
    "lqe with NN: modalspace solves the correlated-noise case that python-control refuses "
    "(ControlNotImplemented)"
)
REAL_ONLY = (
    "complex matrices: the Riccati and Lyapunov solvers are real-only and refuse complex input with "
    "a TypeError that says so (docs: matrix equations)"
)
NOT_STABILISING = (
    "no stabilising solution: the Hamiltonian has eigenvalues on the imaginary axis (the closed loop "
    "of SciPy's X has poles -3.8e-8 +- 1j, a rounding of +-1j); modalspace raises LinAlgError, as for "
    "every CARE/DARE without a stabilising solution (docs: stabilising solutions only)"
)
EXACT_TOL = (
    "the case's tolerance, atol 1.5e-18 on a residual whose terms are O(1), is below one rounding "
    "(eps = 2.2e-16): SciPy's X happens to be exactly I, modalspace's is I to 6.5e-17 (residual "
    "8.9e-16, 4 eps)"
)
ANTI_STABILISING = (
    "stabilizing=False: modalspace computes the anti-stabilising solution (as python-control does "
    "with slycot, whose branch of this test passes); without slycot python-control refuses it "
    "(ControlArgument) and this branch of its test expects the refusal"
)
NONSYMMETRIC_Q = (
    "a non-symmetric Q: modalspace raises InputError (a ValueError: a bad value, not a wrong type, by "
    "the error rule); python-control raises ControlArgument (a TypeError)"
)
INDEFINITE_R = (
    "a CARE with an indefinite R: refused as bad input (InputError, a ValueError) naming r before any "
    "solve; SciPy attempts the pencil and raises LinAlgError (docs: matrix equations)"
)
DISCRETE = (
    "a discrete-time system: lsim simulates continuous time (docs: discrete-time responses stay "
    "python-control's)"
)
LAYOUT = (
    "forced_response's response-object keywords (squeeze=, interpolate=, transpose=): lsim returns "
    "control.matlab.lsim's arrays (docs)"
)
TF_X0 = (
    "X0 with a transfer function: lsim realizes it through to_ss() and takes X0 as that realization's"
    " state; python-control warns that X0 of a transfer function is ill-defined"
)
LEGACY = (
    "python-control's legacy configuration (use_legacy_defaults('0.8.4') makes forced_response return"
    " x): lsim's layout does not follow their config"
)
NO_T = (
    "no T for python-control's unspecified timebase (dt=None, stepped as dt = 1): lsim needs T "
    "(continuous time)"
)
DSYS = (
    "dlqr/dlqe of a continuous-time system: modalspace raises InputError (a ValueError); python-"
    "control raises ControlArgument (a TypeError)"
)
KNV0 = (
    "method='KNV0' with complex poles: SciPy's KNV0 refuses them (ValueError); modalspace's KNV "
    "sweeps place complex pairs with either method name (docs)"
)
FULLRANK = (
    "B of full rank n: SciPy reports rtol = nb_iter = NaN (it takes X = I without iterating); "
    "modalspace runs and reports its sweep (docs)"
)
TF_TUPLE = (
    "a (num, den) tuple: modalspace.signal.lsim takes state-space tuples and lti objects only (no "
    "transfer-function conversion of its own; docs)"
)

# Test id (file-relative, with its [parameters]) -> why it does not apply.
NOT_APPLICABLE: dict[str, dict[str, str]] = {
    "scipy_solvers": {
        "TestSolveContinuousAre::test_solve_continuous_are[10-case10]": NOT_STABILISING,
        "TestSolveDiscreteAre::test_solve_discrete_are[6-case6]": EXACT_TOL,
        "TestSolveDiscreteAre::test_infeasible": INDEFINITE_R,
    },
    "scipy_ltisys": {
        "TestLsim::test_nonequal_timesteps": TF_TUPLE,
        "TestPlacePoles::test_errors": KNV0,
        "TestPlacePoles::test_tricky_B": FULLRANK,
    },
    "control_mateqn": {
        "TestMatrixEquations::test_raise": NONSYMMETRIC_Q,
    },
    "control_statefbk": {
        "TestStatefbk::testCtrbRejectMismatch": WORDING,
        "TestStatefbk::testGramsys": TF_DESIGN,
        "TestStatefbk::testObsvRejectMismatch": WORDING,
        "TestStatefbk::test_care": ANTI_STABILISING,
        "TestStatefbk::test_lqr_badmethod[dlqr]": METHOD,
        "TestStatefbk::test_lqr_badmethod[lqr]": METHOD,
        "TestStatefbk::test_lqr_call_format[dlqr]": WORDING,
        "TestStatefbk::test_lqr_call_format[lqr]": WORDING,
        "TestStatefbk::test_lqr_discrete": DSYS,
        "TestStatefbk::test_lqr_errors[drss-dlqr]": WORDING,
        "TestStatefbk::test_lqr_errors[rss-lqr]": WORDING,
        "TestStatefbk::test_lqr_slycot_not_installed[dlqr]": METHOD,
        "TestStatefbk::test_lqr_slycot_not_installed[lqr]": METHOD,
    },
    "control_stochsys": {
        "test_lqe_call_format[dlqe]": NN,
        "test_lqe_call_format[lqe]": NN,
        "test_lqe_discrete": DSYS,
    },
    "control_timeresp": {
        "TestTimeresp::test_forced_response_T_U[dt with rounding error, no T]": DISCRETE,
        "TestTimeresp::test_forced_response_T_U[dt=0.2, no T]": DISCRETE,
        "TestTimeresp::test_forced_response_T_U[dt=None, no T]": NO_T,
        "TestTimeresp::test_forced_response_T_U[dt=True, no T]": DISCRETE,
        "TestTimeresp::test_forced_response_T_U[dt=True, no U]": DISCRETE,
        "TestTimeresp::test_forced_response_initial[siso_tf2-0]": TF_X0,
        "TestTimeresp::test_forced_response_initial[siso_tf2-u0]": TF_X0,
        "TestTimeresp::test_forced_response_invalid_c[siso_ss1]": WORDING,
        "TestTimeresp::test_forced_response_invalid_d[siso_dss2]": WORDING,
        "TestTimeresp::test_forced_response_legacy": LEGACY,
        "TestTimeresp::test_forced_response_mimo[mimo_dss2-False]": DISCRETE,
        "TestTimeresp::test_forced_response_mimo[mimo_dss2-True]": DISCRETE,
        "TestTimeresp::test_squeeze[1-1-1-None-shape10-shape20-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[1-1-1-None-shape10-shape20-tf]": LAYOUT,
        "TestTimeresp::test_squeeze[2-1-1-True-shape11-shape21-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[2-1-1-True-shape11-shape21-tf]": LAYOUT,
        "TestTimeresp::test_squeeze[3-1-1-False-shape12-shape22-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[3-1-1-False-shape12-shape22-tf]": LAYOUT,
        "TestTimeresp::test_squeeze[3-1-2-None-shape16-shape26-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[3-2-1-None-shape13-shape23-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[4-1-2-True-shape17-shape27-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[4-2-1-True-shape14-shape24-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[4-2-2-None-shape19-shape29-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[5-1-2-False-shape18-shape28-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[5-2-1-False-shape15-shape25-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[5-2-2-True-shape110-shape210-ss]": LAYOUT,
        "TestTimeresp::test_squeeze[6-2-2-False-shape111-shape211-ss]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-mimo_dss1]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-mimo_ss2]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-siso_dss1]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-siso_dss2]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-siso_dtf1]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-siso_dtf2]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-siso_ss2]": LAYOUT,
        "TestTimeresp::test_time_vector[False-forced_response-siso_ss2_dtnone]": LAYOUT,
        "TestTimeresp::test_time_vector[None-forced_response-mimo_dss1]": DISCRETE,
        "TestTimeresp::test_time_vector[None-forced_response-siso_dss1]": DISCRETE,
        "TestTimeresp::test_time_vector[None-forced_response-siso_dss2]": DISCRETE,
        "TestTimeresp::test_time_vector[None-forced_response-siso_dtf1]": DISCRETE,
        "TestTimeresp::test_time_vector[None-forced_response-siso_dtf2]": DISCRETE,
        "TestTimeresp::test_time_vector[True-forced_response-mimo_dss1]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-mimo_ss2]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-siso_dss1]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-siso_dss2]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-siso_dtf1]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-siso_dtf2]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-siso_ss2]": LAYOUT,
        "TestTimeresp::test_time_vector[True-forced_response-siso_ss2_dtnone]": LAYOUT,
        "TestTimeresp::test_time_vector_interpolation[siso_dtf2-False]": LAYOUT,
        "TestTimeresp::test_time_vector_interpolation[siso_dtf2-None]": LAYOUT,
        "TestTimeresp::test_time_vector_interpolation[siso_dtf2-True]": LAYOUT,
    },
}


def _start(key: str, out: pathlib.Path, baseline: bool = False) -> subprocess.Popen:
    package, rel, select, _ = FILES[key]
    path = _peer_file(package, rel)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(PEERS)] + [p for p in [env.get("PYTHONPATH")] if p])
    env["MODALSPACE_PEER_TABLE"] = key
    env["MODALSPACE_PEER_OUT"] = str(out)
    env["MODALSPACE_PEER_BASELINE"] = "1" if baseline else "0"
    cmd = [sys.executable, "-m", "pytest", str(path), "-p", "plugin", "-q", "-p", "no:cacheprovider"]
    cmd += ["-W", "ignore::DeprecationWarning", "--rootdir", str(path.parent), "-o", "addopts="]
    if select:
        cmd += ["-k", select]
    # Output to a file: a pipe would fill (the n.a. cases print their tracebacks) and block the child.
    with open(out.with_suffix(".log"), "w") as log:
        return subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)


def _finish(key: str, proc: subprocess.Popen, out: pathlib.Path) -> dict:
    proc.wait(timeout=600)
    log = out.with_suffix(".log").read_text()
    assert out.exists(), f"{key}: the child pytest wrote no results\n{log[-3000:]}"
    return json.loads(out.read_text())


def _keys() -> list:
    return list(FILES)


# A failure whose message holds the text is not applicable for the reason given: cases too many
# to list by id that all meet one documented refusal (the message proves which).
NOT_APPLICABLE_BY_MESSAGE: dict[str, list] = {
    "scipy_solvers": [("TypeError: a: complex matrices are not supported", REAL_ONLY),
                      ("TypeError: b: complex matrices are not supported", REAL_ONLY),
                      ("TypeError: q: complex matrices are not supported", REAL_ONLY),
                      ("TypeError: r: complex matrices are not supported", REAL_ONLY)],
}


def _short(nodeid: str) -> str:
    return nodeid.split("::", 1)[1] if "::" in nodeid else nodeid


def _reason(key: str, test_id: str):
    return NOT_APPLICABLE[key].get(test_id)


def _reason_by_message(key: str, message: str):
    return next((why for text, why in NOT_APPLICABLE_BY_MESSAGE.get(key, []) if text in message), None)


def classify(key: str, results: dict) -> dict:
    counts = {"passed": 0, "failed": [], "not_applicable": 0, "unexercised": 0, "skipped": 0, "stale": []}
    for nodeid, r in sorted(results.items()):
        test_id = _short(nodeid)
        reason = _reason(key, test_id)
        outcome = r.get("outcome")
        if outcome in ("skipped", "xfailed"):
            counts["skipped"] += 1
        elif r.get("calls", 0) == 0:
            counts["unexercised"] += 1
            if reason is not None:
                counts["stale"].append(f"{test_id}: listed, but calls no modalspace function")
        elif outcome in ("passed", "xpassed"):
            counts["passed"] += 1
            if reason is not None:
                counts["stale"].append(f"{test_id}: listed as not applicable ({reason}), but passes")
        elif reason is not None or _reason_by_message(key, " ".join(r.get("message", []))):
            counts["not_applicable"] += 1
        else:
            counts["failed"].append(f"{test_id}: {' '.join(r.get('message', []))}")
    return counts


_SUMMARY: dict = {}


@pytest.fixture(scope="module")
def children(tmp_path_factory):
    """Every child run started at once (they wait mostly on imports), then the summary written.
    For timing, one run at a time (ours, then the peer's, per file), so they do not share the cores."""
    tmp = tmp_path_factory.mktemp("peers")
    timing = os.environ.get("MODALSPACE_PEER_TIMING") == "1"
    runs = {}
    for key in _keys():
        runs[key] = (_start(key, tmp / f"{key}.json"), tmp / f"{key}.json")
        if timing:
            runs[key][0].wait()
            runs[key + "-peer"] = (_start(key, tmp / f"{key}-peer.json", baseline=True), tmp / f"{key}-peer.json")
            runs[key + "-peer"][0].wait()
    yield runs
    for proc, _ in runs.values():
        if proc.poll() is None:
            proc.kill()
    target = ROOT / "target"
    target.mkdir(exist_ok=True)
    (target / "peer-suites.json").write_text(json.dumps(_SUMMARY, indent=1, sort_keys=True))


@pytest.mark.parametrize("key", _keys())
def test_peer_suite(key, children, capsys):
    results = _finish(key, *children[key])
    c = classify(key, results)
    timing = {}
    if key + "-peer" in children:
        base = _finish(key, *children[key + "-peer"])
        exercised = [n for n, r in results.items() if r.get("calls", 0) > 0 and r.get("outcome") == "passed"]
        timing = {
            "cases": len(exercised),
            "modalspace_s": sum(results[n].get("seconds", 0.0) for n in exercised),
            "peer_s": sum(base.get(n, {}).get("seconds", 0.0) for n in exercised),
        }
    _SUMMARY[key] = {
        "pass": c["passed"],
        "fail": len(c["failed"]),
        "not_applicable": c["not_applicable"],
        "unexercised": c["unexercised"],
        "skipped_by_peer": c["skipped"],
        **({"timing": timing} if timing else {}),
    }
    line = (
        f"{key}: pass {c['passed']} / fail {len(c['failed'])} / n.a. {c['not_applicable']}"
        f" (unexercised {c['unexercised']}, skipped by the peer {c['skipped']}) {timing or ''}"
    )
    with capsys.disabled():  # the counts show without -s
        print("\n" + line)
    assert not c["failed"], f"{key}: failures:\n" + "\n".join(c["failed"])
    assert not c["stale"], f"{key}: stale not-applicable entries:\n" + "\n".join(c["stale"])
    assert c["passed"] >= FILES[key][3], f"{key}: {c['passed']} passes, below the floor {FILES[key][3]}"


def test_classify_keeps_the_list_honest(monkeypatch):
    """The rules on synthetic outcomes: a listed case that passes, or that no longer calls
    modalspace, is stale; an unlisted failure fails; peer skips and unexercised cases count apart."""
    listed = {"T::a": "a reason", "T::b": "a reason", "T::c": "a reason"}
    monkeypatch.setitem(NOT_APPLICABLE, "control_mateqn", listed)
    monkeypatch.setitem(NOT_APPLICABLE_BY_MESSAGE, "control_mateqn", [("TypeError: a: real-only", "why")])
    results = {
        "f.py::T::a": {"outcome": "passed", "calls": 1},  # listed, passes: stale
        "f.py::T::b": {"outcome": "failed", "calls": 2},  # listed, fails: not applicable
        "f.py::T::c": {"outcome": "failed", "calls": 0},  # listed, calls nothing: stale
        "f.py::T::d": {"outcome": "failed", "calls": 1, "message": ["x TypeError: a: real-only y"]},  # by message
        "f.py::T::e": {"outcome": "failed", "calls": 1, "message": ["boom"]},  # unlisted failure
        "f.py::T::f": {"outcome": "passed", "calls": 3},
        "f.py::T::g": {"outcome": "passed", "calls": 0},
        "f.py::T::h": {"outcome": "skipped", "calls": 0},
    }
    c = classify("control_mateqn", results)
    assert c["passed"] == 2 and c["not_applicable"] == 2 and c["unexercised"] == 2 and c["skipped"] == 1
    assert c["failed"] == ["T::e: boom"]
    assert [s.split(":")[2] for s in c["stale"]] == ["a", "c"]
