#!/usr/bin/env python3
"""Times scipy.signal.lsim and control.forced_response against modal-core on
the thesis 5.2.2.1 closed loop (6-mode beam, mode-1 IMSC + mode-1 observer at
2x, 14 states) driven by the thesis chirp (2-100 Hz over 100 s, 1e6 samples at
10 kHz), all in the same run, and compares each with a reference (modal-core
ode8 at dt/2). Usage: python3 benches/sim_peers.py (from the workspace root).
"""
import pathlib
import subprocess
import time

import numpy as np
import scipy.signal
import control

out = pathlib.Path("target/sim_peers")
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


m = read_matrices(out / "matrices.txt")
n, dt = 1_000_000, 1e-4
t = np.arange(n) * dt
u = np.sin(2 * np.pi * (2.0 * t + 0.5 * (100.0 - 2.0) / 100.0 * t * t))
ref = np.fromfile(out / "reference.bin", dtype="<f8")
peak = np.abs(ref).max()


def err(y):
    return np.abs(np.asarray(y).ravel() - ref).max() / peak


sys_ss = scipy.signal.StateSpace(m["A"], m["B"], m["C"], m["D"])
t0 = time.perf_counter()
_, y_lsim, _ = scipy.signal.lsim(sys_ss, u, t)
t_lsim = time.perf_counter() - t0
csys = control.ss(m["A"], m["B"], m["C"], m["D"])
t0 = time.perf_counter()
resp = control.forced_response(csys, T=t, U=u)
t_ctrl = time.perf_counter() - t0

rows = [("scipy.signal.lsim (FOH)", t_lsim, err(y_lsim)),
        ("control.forced_response", t_ctrl, err(resp.outputs))]
for name in ("rk4", "ode5"):
    y = np.fromfile(out / f"{name}.bin", dtype="<f8")
    rows.append((f"modal-core {name}, continuous observer", rust[name], err(y)))
y = np.fromfile(out / "eigen.bin", dtype="<f8")
rows.append(("modal-core exact eigenbasis, continuous obs.", rust["eigen"], err(y)))
y = np.fromfile(out / "discrete.bin", dtype="<f8")
rows.append(("modal-core runtime at 10 kHz + exact plant*", rust["discrete"], err(y)))
print(f"{'method':46s} {'time (s)':>10s} {'max error / peak':>18s} {'vs lsim':>8s} {'vs control':>10s}")
for name, tt, e in rows:
    print(f"{name:46s} {tt:10.4f} {e:18.3e} {t_lsim / tt:8.1f}x {t_ctrl / tt:9.1f}x")
print("* a sampled controller (ZOH, one-sample delay): a different system from the continuous loop, so its")
print("  'error' is the sampling effect, not integration error.")
