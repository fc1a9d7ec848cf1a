"""The boundary probe (issue 16): every risky call of the issue's reproducers in a child
process of its own, under a memory cap (RLIMIT_AS) and a timeout, classified as

- clean: the expected outcome (an `InputError` or `ComputationError` whose message names the
  argument, a CLI exit 2 naming the case file and line, or a correct result);
- panic: a `PanicException` crossed the boundary;
- kill: the process died (a signal, "memory allocation of N bytes failed", `MemoryError`);
- hang: the timeout passed;
- wrong: a result where an error was due, a check on the result failed, or an error of the
  wrong class or not naming the argument.

The counts per category are printed at the end of the pytest run (conftest's terminal summary)
and written to target/probe-summary.json; every count but "clean" must be zero.
"""

import json
import os
import pathlib
import re
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
#: Memory cap of a child (bytes): far below what the refused sizes would take.
CAP_BYTES = 2 << 30
TIMEOUT_S = 60.0

PRELUDE = """
import json, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({cap}, {cap}))
import numpy as np
import modalspace as ms
beam = ms.simply_supported_beam(n_modes=6, damping=0.01)
io = dict(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])
p = beam.state_space(**io)
design = ms.imsc_pole_placement(p, [1], damping=0.7)
step = [ms.Signal.step(1.0)]
def done(kind, msg="", classes=()):
    print("PROBE " + json.dumps({{"kind": kind, "msg": msg[:2000], "classes": list(classes)}}), flush=True)
    sys.exit(0)
try:
{code}
except BaseException as e:
    done(type(e).__name__, str(e), [c.__name__ for c in type(e).__mro__])
done("returned")
"""

# (category, name, code, expected): expected is ("InputError", "arg") / ("ComputationError", text)
# for an error whose message holds the text, or ("ok", "") for a call that must return (the code
# asserts what it returns).
CASES = [
    # Sizes: refused before allocating.
    ("sizes", "simulate n_steps=2**63", "ms.simulate(p, dt_s=1e-4, n_steps=2**63, disturbances=step)", ("InputError", "n_steps")),
    ("sizes", "simulate n_steps=10**9", "ms.simulate(p, dt_s=1e-4, n_steps=10**9, disturbances=step)", ("InputError", "n_steps")),
    ("sizes", "simulate duration_s=1e15", "ms.simulate(p, dt_s=1e-4, duration_s=1e15, disturbances=step)", ("InputError", "duration_s")),
    ("sizes", "simulate duration_s=1e300", "ms.simulate(p, dt_s=1e-4, duration_s=1e300, disturbances=step)", ("InputError", "duration_s")),
    ("sizes", "simulate exact n_steps=2**62", "ms.simulate(p, dt_s=1e-4, n_steps=2**62, disturbances=step, controller=design, solver='exact')", ("InputError", "n_steps")),
    ("sizes", "simulate exact n_steps=10**9", "ms.simulate(p, dt_s=1e-4, n_steps=10**9, disturbances=step, controller=design, solver='exact')", ("InputError", "n_steps")),
    ("sizes", "fe_beam n_elements=100_000", "ms.fe_beam(n_elements=100_000)", ("InputError", "n_elements")),
    ("sizes", "simply_supported_beam n_modes=2**62", "ms.simply_supported_beam(n_modes=2**62)", ("InputError", "n_modes")),
    ("sizes", "simply_supported_beam n_modes=10**9", "ms.simply_supported_beam(n_modes=10**9)", ("InputError", "n_modes")),
    ("sizes", "butter_sos 2**62", "ms.butter_sos(2**62, 100.0, fs_hz=1e4)", ("InputError", "order")),
    ("sizes", "butter_sos 10**9", "ms.butter_sos(10**9, 100.0, fs_hz=1e4)", ("InputError", "order")),
    ("sizes", "lsim 1e7 samples x 100 states", textwrap.dedent("""\
        n = 100
        A = -np.eye(n); B = np.ones((n, 1)); C = np.ones((1, n)); D = np.zeros((1, 1))
        T = np.arange(10**7) * 1e-4
        ms.lsim(A, B, C, D, np.zeros((10**7, 1)), T, method='zoh')"""), ("InputError", "T")),
    ("sizes", "frf on 1e9 frequencies (broadcast)", "ms.frf(p, np.broadcast_to(10.0, (10**9,)))", ("InputError", "frequencies_hz")),
    ("sizes", "force_limited_design duration_s=1e9", "ms.force_limited_design(p, [1], 1.0, disturbances=step, dt_s=1e-4, duration_s=1e9)", ("InputError", "duration_s")),
    ("sizes", "300 s at 0.1 ms, decimation 1000, under the cap", textwrap.dedent("""\
        r = ms.simulate(p, dt_s=1e-4, duration_s=300.0, disturbances=step, controller=design, decimation=1000, keep_states=False, solver='exact')
        assert len(r.t) == 3001, len(r.t)
        assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < 500_000, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss"""), ("ok", "")),
    # Silently wrong results: refused now.
    ("wrong results", "lsim X0=[nan, 0]", "ms.lsim([[-1.0, 0], [0, -2]], [[1.0], [1]], [[1.0, 1]], [[0.0]], np.zeros((10, 1)), np.arange(10) * 0.1, X0=[np.nan, 0])", ("InputError", "X0")),
    ("wrong results", "gram of an unstable system", "ms.gram([[1.0]], [[1.0]], 'c')", ("InputError", "A")),
    ("wrong results", "coupled_pole_placement, actuator on a node", "ms.coupled_pole_placement(p, [1, 2], damping=0.5)", ("InputError", "mode 2")),
    ("wrong results", "luenberger, sensor on a node", textwrap.dedent("""\
        q = beam.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(11, "y", "displacement")])
        ms.luenberger(q, [1, 2], factor=2.0)"""), ("InputError", "mode 2")),
    ("wrong results", "simulate rk4 past its step limit", "ms.simulate(p, dt_s=1e-2, n_steps=100, disturbances=step, solver='rk4')", ("InputError", "dt_s")),
    ("wrong results", "lsim ode4 past its step limit", "ms.lsim([[-1e4]], [[1.0]], [[1.0]], [[0.0]], np.zeros((10, 1)), np.arange(10) * 1e-2, method='ode4')", ("InputError", "dt_s")),
    ("wrong results", "frf at an undamped resonance", textwrap.dedent("""\
        b0 = ms.simply_supported_beam(n_modes=6, damping=0.0)
        ms.frf(b0.state_space(disturbances=[(6, "y")], sensors=[(10, "y", "displacement")]), [b0.frequencies_hz[1]])"""), ("InputError", "frequencies_hz")),
    ("wrong results", "Signal.step(1)(t=nan)", "ms.Signal.step(1.0)(np.nan)", ("InputError", "t")),
    ("wrong results", "badly scaled random CARE", textwrap.dedent("""\
        rng = np.random.default_rng(156)
        n = int(rng.integers(3, 12)); m = int(rng.integers(1, 4))
        d = 10 ** rng.uniform(-4, 4, n)
        A = np.diag(d) @ rng.standard_normal((n, n)) @ np.diag(1 / d)
        B = np.diag(d) @ rng.standard_normal((n, m))
        ms.care(A, B, np.eye(n), np.eye(m))"""), ("ComputationError", "residual")),
    ("wrong results", "RuntimeController Ld=nan", "ms.RuntimeController(p, design, sample_time_s=1e-4, Ld=[[np.nan], [0.1]])", ("InputError", "Ld")),
    ("wrong results", "RuntimeController Ld=inf", "ms.RuntimeController(p, design, sample_time_s=1e-4, Ld=[[np.inf], [0.1]])", ("InputError", "Ld")),
    # Errors that name the wrong argument, or the wrong class.
    ("errors", "lqe G of a wrong shape", "ms.lqe(-np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.eye(1), np.eye(1))", ("InputError", "G")),
    ("errors", "lqe C of a wrong shape", "ms.lqe(-np.eye(2), np.ones((2, 1)), np.ones((1, 3)), np.eye(1), np.eye(1))", ("InputError", "C")),
    ("errors", "lqe QN of a wrong shape", "ms.lqe(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.eye(2), np.eye(1))", ("InputError", "QN")),
    ("errors", "lqe RN of a wrong shape", "ms.lqe(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.eye(1), np.eye(2))", ("InputError", "RN")),
    ("errors", "lqe NN of a wrong shape", "ms.lqe(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.eye(1), np.eye(1), np.ones((3, 3)))", ("InputError", "NN")),
    ("errors", "dlqe NN of a wrong shape", "ms.dlqe(0.5 * np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.eye(1), np.eye(1), np.ones((3, 3)))", ("InputError", "NN")),
    ("errors", "lqr N of a wrong shape", "ms.lqr(-np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(1), np.ones((3, 1)))", ("InputError", "N")),
    ("errors", "dlqr N of a wrong shape", "ms.dlqr(0.5 * np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(1), np.ones((3, 1)))", ("InputError", "N")),
    ("errors", "gram BC of a wrong shape", "ms.gram(-np.eye(2), np.ones((3, 1)), 'c')", ("InputError", "BC")),
    ("errors", "closed_loop_filtered K=nan", textwrap.dedent("""\
        obs = ms.luenberger(p, [1], factor=2.0)
        ms.closed_loop_filtered(p, [1], np.full_like(design.K, np.nan), obs.L, order=2, cutoff_hz=200.0)"""), ("InputError", "K")),
    ("errors", "simulate n_steps=-1", "ms.simulate(p, dt_s=1e-4, n_steps=-1, disturbances=step)", ("InputError", "n_steps")),
    ("errors", "simulate n_steps=2**64", "ms.simulate(p, dt_s=1e-4, n_steps=2**64, disturbances=step)", ("InputError", "n_steps")),
    ("errors", "simulate seed=-1", "ms.simulate(p, dt_s=1e-4, n_steps=10, disturbances=step, seed=-1, sensor_noise=1e-9)", ("InputError", "seed")),
    ("errors", "truncate(-1)", "beam.truncate(-1)", ("InputError", "n")),
    ("errors", "unknown DOF", "beam.state_space(actuators=[(11, 'q')], sensors=[(10, 'y', 'displacement')])", ("InputError", "actuators[0]")),
    ("errors", "unknown quantity", "beam.state_space(actuators=[(11, 'y')], sensors=[(10, 'y', 'jerk')])", ("InputError", "sensors[0]")),
    ("errors", "unknown theory", "ms.fe_beam(theory='stringy')", ("InputError", "theory")),
    ("errors", "unknown lsim method", "ms.lsim([[-1.0]], [[1.0]], [[1.0]], [[0.0]], np.zeros((10, 1)), np.arange(10) * 0.1, method='ode6')", ("InputError", "method")),
    ("errors", "pattern dict with an unknown key", "beam.state_space(actuators=[{'name': 'a', 'entries': [(11, 'y', 1.0)], 'weigth': 2.0}], sensors=[(10, 'y', 'displacement')])", ("InputError", "weigth")),
    ("errors", "sensor gain 0", "beam.state_space(actuators=[(11, 'y')], sensors=[{'entries': [(10, 'y', 1.0)], 'quantity': 'displacement', 'gain': 0.0}])", ("InputError", "gain")),
    ("errors", "actuator weight 0", "beam.state_space(actuators=[{'entries': [(11, 'y', 0.0)]}], sensors=[(10, 'y', 'displacement')])", ("InputError", "weight")),
    ("errors", "duplicate actuator names", "beam.state_space(actuators=[{'name': 'a', 'entries': [(11, 'y', 1.0)]}, {'name': 'a', 'entries': [(12, 'y', 1.0)]}], sensors=[(10, 'y', 'displacement')])", ("InputError", "two entries named \"a\"")),
    ("errors", "mode number 0", "beam.select_modes([0])", ("InputError", "mode")),
]


#: The case every CLI probe edits.
BASE_CASE = ROOT / "crates" / "modal-cli" / "src" / "examples" / "ssb-mode1.toml"

# (name, replace this, by that, the key the exit-2 message must name): `modalspace run` on the
# edited case must exit 2 with the case file, a line and the key.
CLI_CASES = [
    ("duration_s = 1e9", "duration_s = 1.0", "duration_s = 1e9", "duration_s"),
    ("dt_s = 1e-12", "dt_s = 1e-4", "dt_s = 1e-12", "dt_s"),
    ("[frf] points = 2**62", "\n[robustness]\n", "\n[frf]\npoints = 4611686018427387904\n\n[robustness]\n", "points"),
    ("n_elements = 1e5", 'n_modes = 6', 'n_modes = 6\nn_elements = 100000', "n_elements"),
    ("prefilter order = 1e9", "[[control.controllers]]", '[control.prefilter]\ntype = "lowpass"\norder = 1000000000\ncutoff_hz = 200.0\n\n[[control.controllers]]', "order"),
    ("observer factor = 0", 'observer = { type = "kalman", process_noise = 1.0, sensor_noise = 1e-12, modes = [1, 2, 3, 4, 5, 6] }', 'observer = { type = "luenberger", factor = 0.0 }', "factor"),
    ("amplitude_n = nan", 'signal = { type = "step", amplitude_n = 1.0 }', 'signal = { type = "step", amplitude_n = nan }', "amplitude_n"),
    ("sensor gain = 0", 'quantity = "displacement"', 'quantity = "displacement"\ngain = 0.0', "gain"),
    ("r = []", "r = 0.001", "r = []", "r"),
    ("duplicate run names", 'name = "chirp"', 'name = "step"', "name"),
]


def _run_cli(case, tmp):
    name, old, new, key = case
    text = BASE_CASE.read_text()
    assert old in text, old
    path = tmp / (re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_") + ".toml")
    path.write_text(text.replace(old, new, 1))
    try:
        proc = subprocess.run([sys.executable, "-m", "modalspace", "run", str(path)], capture_output=True, text=True, timeout=TIMEOUT_S, cwd=tmp)
    except subprocess.TimeoutExpired:
        return "cli", name, "hang", f"no answer in {TIMEOUT_S} s"
    err = proc.stderr
    if "panicked" in err or proc.returncode == 101:
        return "cli", name, "panic", err[-500:]
    if proc.returncode < 0 or "memory allocation" in err:
        return "cli", name, "kill", f"exit {proc.returncode}: {err[-300:]}"
    if proc.returncode == 2 and re.search(re.escape(path.name) + r":\d+", err) and key in err:
        return "cli", name, "clean", err.strip()
    return "cli", name, "wrong", f"exit {proc.returncode}, wanted 2 naming {path.name}, a line and {key!r}: {err.strip()[-400:]}"


def _run(case):
    category, name, code, expected = case
    script = PRELUDE.format(cap=CAP_BYTES, code=textwrap.indent(code, "    "))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", RAYON_NUM_THREADS="1")
    try:
        proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=TIMEOUT_S, env=env, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return category, name, "hang", f"no answer in {TIMEOUT_S} s"
    lines = [line for line in proc.stdout.splitlines() if line.startswith("PROBE ")]
    if proc.returncode != 0 or not lines:
        return category, name, "kill", f"exit {proc.returncode}: {proc.stderr[-500:]}"
    got = json.loads(lines[-1][len("PROBE "):])
    kind, msg = got["kind"], got["msg"]
    if kind == "PanicException":
        return category, name, "panic", msg
    if kind == "MemoryError":
        return category, name, "kill", "MemoryError"
    want, text = expected
    if want == "ok":
        return category, name, ("clean" if kind == "returned" else "wrong"), f"{kind}: {msg}"
    # A subclass counts (a LinAlgError is a ComputationError).
    if want in got.get("classes", [kind]) and text in msg:
        return category, name, "clean", msg
    return category, name, "wrong", f"wanted {want} naming {text!r}, got {kind}: {msg}"


def test_the_boundary_probe(probe_report, tmp_path):
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_run, CASES))
        results += list(pool.map(lambda c: _run_cli(c, tmp_path), CLI_CASES))
    counts = {}
    for category, _, outcome, _ in results:
        row = counts.setdefault(category, {"tried": 0, "clean": 0, "panic": 0, "kill": 0, "hang": 0, "wrong": 0})
        row["tried"] += 1
        row[outcome] += 1
    probe_report["counts"] = counts
    probe_report["failures"] = [(c, n, o, m) for c, n, o, m in results if o != "clean"]
    out = ROOT / "target" / "probe-summary.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"counts": counts, "results": results}, indent=1))
    bad = [f"[{c}] {n}: {o}: {m}" for c, n, o, m in results if o != "clean"]
    assert not bad, "\n".join(bad)
