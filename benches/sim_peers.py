#!/usr/bin/env python3
"""Times scipy.signal.lsim and control.forced_response against modal-core on
the thesis 5.2.2.1 closed loop (6-mode beam, mode-1 IMSC + mode-1 observer at
2x, 14 states) driven by the thesis chirp (2-100 Hz over 100 s, 1e6 samples at
10 kHz), all in the same run, and compares each with a reference (modal-core
ode8 at dt/2). Every time is the best of REPEATS runs (environment variable,
default 3) for every method. Prints the load average and a markdown table
ready for docs/benchmarks-sim.md. Usage: python3 benches/sim_peers.py (from
the workspace root); the modalspace row needs the package installed (a
release wheel: a dev build is not optimised).
"""
import os
import pathlib
import subprocess
import time

import numpy as np
import scipy.signal
import control

REPEATS = int(os.environ.get("REPEATS", "3"))
out = pathlib.Path("target/sim_peers")
load_before = os.getloadavg()
res = subprocess.run(
    ["cargo", "run", "--release", "-q", "-p", "modal-benches", "--example", "sim_peers", "--", str(out)],
    check=True, capture_output=True, text=True)
rust = {line.split()[0]: float(line.split()[1]) for line in res.stdout.strip().splitlines()}


def read_matrices(path):
    mats, lines = {}, path.read_text().splitlines()
    i = 0
    while i < len(lines):
        name, r, c = lines[i].split()
        r, c = int(r), int(c)
        mats[name] = np.array([[float(v) for v in lines[i + 1 + k].split()] for k in range(r)]).reshape(r, c)
        i += 1 + r
    return mats


def best(run):
    """(result of the fastest run, its wall time in s) over REPEATS runs."""
    runs = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        r = run()
        runs.append((time.perf_counter() - t0, r))
    t, r = min(runs, key=lambda p: p[0])
    return r, t


m = read_matrices(out / "matrices.txt")
n, dt = 1_000_000, 1e-4
t = np.arange(n) * dt
u = np.sin(2 * np.pi * (2.0 * t + 0.5 * (100.0 - 2.0) / 100.0 * t * t))
ref = np.fromfile(out / "reference.bin", dtype="<f8")
peak = np.abs(ref).max()


def err(y):
    return np.abs(np.asarray(y).ravel() - ref).max() / peak


sys_ss = scipy.signal.StateSpace(m["A"], m["B"], m["C"], m["D"])
(_, y_lsim, _), t_lsim = best(lambda: scipy.signal.lsim(sys_ss, u, t))
csys = control.ss(m["A"], m["B"], m["C"], m["D"])
resp, t_ctrl = best(lambda: control.forced_response(csys, T=t, U=u))

rows = [("scipy.signal.lsim (FOH)", t_lsim, err(y_lsim)),
        ("control.forced_response", t_ctrl, err(resp.outputs))]
for name in ("rk4", "ode5"):
    y = np.fromfile(out / f"{name}.bin", dtype="<f8")
    rows.append((f"modal-core {name}, continuous observer", rust[name], err(y)))
y = np.fromfile(out / "eigen.bin", dtype="<f8")
rows.append(("**modal-core exact eigenbasis, continuous observer**", rust["eigen"], err(y)))
try:
    import modalspace as ms

    beam = ms.simply_supported_beam(n_modes=6, damping=0.01)
    plant = beam.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])
    design = ms.imsc_pole_placement(plant, [1], damping=1 / np.sqrt(2))
    obs = ms.luenberger(plant, [1], factor=2.0)
    r, t_py = best(lambda: ms.simulate(plant, dt_s=dt, n_steps=n, disturbances=[ms.Signal.chirp(2.0, 100.0, 100.0)],
                                      controller=design, observer=obs, solver="exact", keep_states=False))
    rows.append(('modalspace.simulate(solver="exact") from Python', t_py, err(r.y[:, 0])))
except ImportError:
    print("(modalspace not installed: no Python row)")
y = np.fromfile(out / "discrete.bin", dtype="<f8")
rows.append(("modal-core runtime at 10 kHz + exact plant*", rust["discrete"], err(y)))
load_after = os.getloadavg()
print(f"load average (1, 5, 15 min) before: {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
      f"after: {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}; "
      f"nproc {os.cpu_count()}; best of {REPEATS} runs each")
print()
print("| method | time (s) | max error / peak | vs lsim | vs control |")
print("|---|---|---|---|---|")
for name, tt, e in rows:
    print(f"| {name} | {tt:.4f} | {e:.2e} | {t_lsim / tt:.1f}x | {t_ctrl / tt:.1f}x |")
print()
print("\\* a sampled controller (ZOH, one-sample delay): a different system from the continuous loop, so its")
print("'error' is the sampling effect, not integration error.")
