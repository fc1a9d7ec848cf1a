#!/usr/bin/env python3
"""modalspace (Python API) against SciPy and python-control, same problems, one process.

Problems:
- CARE on the lightly damped modal systems of benches/scipy_care.py, n = 10, 20, 100, 400;
- the thesis 5.2.2.1 closed loop (6-mode beam, mode-1 IMSC + mode-1 observer at 2x,
  14 states) driven by the thesis chirp (2-100 Hz over 100 s, 1e6 steps at 10 kHz),
  as benches/sim_peers.py: modalspace.simulate (RK4, continuous observer; and the
  RuntimeController at 10 kHz on the exact plant) against scipy.signal.lsim and
  control.forced_response of the same loop assembled in numpy;
- FRF of the same loop at 1000 frequencies 1-1000 Hz (benches/frf_peers.py):
  modalspace.frf (structured loop route, and the (A, B, C, D) route) against
  control.frequency_response and scipy.signal.freqresp;
- pole placement, n = 12 and 40, two inputs, random systems with the poles shifted
  left by 0.1 (as benches/place.rs): modalspace.place against
  scipy.signal.place_poles and control.place.

Prints a markdown table: median wall time (s) of each call, the ratio peer / modalspace
(higher is better for modalspace) and an accuracy figure. Install the release wheel
first (maturin build --release); a dev wheel times opt-level 1 code.
Usage: nice python3 benches/python_vs_peers.py
"""

import os
import platform
import sys
import time
import warnings

import control
import numpy as np
import scipy
import scipy.linalg as sl
import scipy.signal

sys.path.insert(0, os.path.dirname(__file__))
from scipy_care import modal_system, residual  # noqa: E402

import modalspace as ms  # noqa: E402


def timed(f, reps):
    """(median seconds, last result) over reps calls after one warm-up when reps > 1."""
    out = f() if reps > 1 else None
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), out


ROWS = []
FAILURES = []


def peer_timed(name, f, reps):
    """timed(), or (nan, None) when the peer raises (the failure is listed under the table)."""
    try:
        return timed(f, reps)
    except Exception as e:  # noqa: BLE001
        FAILURES.append(f"{name}: {type(e).__name__}: {' '.join(str(e).split())[:160]}")
        return float("nan"), None


def row(problem, ours_name, t_ours, peers, accuracy=""):
    for name, t in peers:
        ROWS.append((problem, ours_name, t_ours, name, t, t / t_ours, accuracy))
    if not peers:
        ROWS.append((problem, ours_name, t_ours, "-", float("nan"), float("nan"), accuracy))


def bench_care():
    for n in [10, 20, 100, 400]:
        a, b, q, r = modal_system(n)
        reps = 15 if n <= 20 else (5 if n == 100 else 1)
        t_ms, x_ms = timed(lambda: ms.care(a, b, q, r)[0], max(reps, 3))
        t_sp, x_sp = peer_timed(f"scipy CARE n={n}", lambda: sl.solve_continuous_are(a, b, q, r), reps)
        t_ct, _ = peer_timed(f"control.care n={n}", lambda: control.care(a, b, q, r), reps)
        sp = "failed" if x_sp is None else f"{residual(a, b, q, r, x_sp):.1e}"
        acc = f"residual {residual(a, b, q, r, x_ms):.1e} (scipy {sp})"
        row(f"CARE modal n={n}", "ms.care", t_ms,
            [("scipy.linalg.solve_continuous_are", t_sp), ("control.care", t_ct)], acc)


def thesis_case():
    beam = ms.simply_supported_beam(n_modes=6, damping=0.01)
    plant = beam.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])
    design = ms.imsc_pole_placement(plant, [1], damping=1 / np.sqrt(2))
    obs = ms.luenberger(plant, [1], factor=2.0)
    sub, _ = plant.split([1])
    k, l = design.K, obs.L
    a_cl = np.block([[plant.A, -plant.B @ k], [l @ plant.C, sub.A - sub.B @ k - l @ sub.C]])
    b_cl = np.vstack([plant.B_w, np.zeros((2, 1))])
    c_cl = np.hstack([plant.C, np.zeros((1, 2))])
    return plant, design, obs, (a_cl, b_cl, c_cl, np.zeros((1, 1)))


def bench_sim():
    plant, design, obs, (a, b, c, d) = thesis_case()
    n, dt = 1_000_000, 1e-4
    t = np.arange(n) * dt
    chirp = ms.Signal.chirp(2.0, 100.0, 100.0)
    w = chirp(t)
    kw = dict(dt_s=dt, n_steps=n, disturbances=[chirp], keep_states=False)
    ref = ms.simulate(plant, controller=design, observer=obs, solver="ode8", **kw).y[:, 0]
    peak = np.abs(ref).max()
    t_rk4, r = timed(lambda: ms.simulate(plant, controller=design, observer=obs, solver="rk4", **kw), 3)
    e_rk4 = np.abs(r.y[:, 0] - ref).max() / peak
    ctrl = ms.RuntimeController(plant, design, sample_time_s=dt, observer_factor=2.0)
    t_rt, _ = timed(lambda: ms.simulate(plant, controller=ctrl, solver="exact", **kw), 3)
    t_ls, (_, y_ls, _) = timed(lambda: scipy.signal.lsim((a, b, c, d), w, t), 1)
    t_fr, resp = timed(lambda: control.forced_response(control.ss(a, b, c, d), T=t, U=w), 1)
    e_ls = np.abs(y_ls - ref).max() / peak
    e_fr = np.abs(np.asarray(resp.outputs).ravel() - ref).max() / peak
    peers = [("scipy.signal.lsim", t_ls), ("control.forced_response", t_fr)]
    row("thesis chirp, 1e6 steps, 14 states", "ms.simulate rk4 (observer)", t_rk4, peers,
        f"err/peak vs ode8: ms {e_rk4:.1e}, lsim {e_ls:.1e}, control {e_fr:.1e}")
    row("thesis chirp, 1e6 steps, 14 states", "ms.simulate RuntimeController 10 kHz, exact", t_rt, peers,
        "sampled loop (ZOH, one-sample delay): a different system")


def bench_frf():
    plant, design, obs, (a, b, c, d) = thesis_case()
    f = np.linspace(1.0, 1000.0, 1000)
    omega = 2 * np.pi * f
    sys_c = control.ss(a, b, c, d)
    lti = scipy.signal.StateSpace(a, b, c, d)
    t_loop, h_loop = timed(lambda: ms.frf(plant, f, controller=design, observer=obs), 25)
    t_abcd, h_abcd = timed(lambda: ms.frf((a, b, c, d), f), 25)
    t_ct, resp = timed(lambda: control.frequency_response(sys_c, omega), 15)
    t_sp, (_, h_sp) = timed(lambda: scipy.signal.freqresp(lti, w=omega), 15)
    # Reference: the numpy LU resolvent per frequency.
    ref = np.array([(c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b) + d)[0, 0] for w in omega])

    def err(h):
        return np.max(np.abs(np.asarray(h).reshape(-1) - ref) / np.abs(ref))

    peers = [("control.frequency_response", t_ct), ("scipy.signal.freqresp", t_sp)]
    acc = (f"max rel diff vs numpy LU: ms loop {err(h_loop.response):.1e}, ms ABCD {err(h_abcd.response):.1e}, "
           f"control {err(resp.complex):.1e}, scipy {err(h_sp):.1e}")
    row("FRF thesis loop, 1000 freqs", "ms.frf (plant + design + observer)", t_loop, peers, acc)
    row("FRF thesis loop, 1000 freqs", f"ms.frf((A,B,C,D)) [{h_abcd.route}]", t_abcd, peers, "")
    t_ol, h_ol = timed(lambda: ms.frf(plant, f), 25)
    sys_o = control.ss(plant.A, plant.B_w, plant.C, plant.D_w)
    t_cto, r_o = timed(lambda: control.frequency_response(sys_o, omega), 15)
    e = np.max(np.abs(h_ol.response.reshape(-1) - r_o.complex.reshape(-1)) / np.abs(r_o.complex.reshape(-1)))
    row("FRF open-loop plant, 1000 freqs", "ms.frf (modal sum)", t_ol, [("control.frequency_response", t_cto)],
        f"max rel diff vs control {e:.1e}")


def lcg_system(n, m, seed):
    state = seed
    mask = (1 << 64) - 1

    def nxt():
        nonlocal state
        state = (state * 6364136223846793005 + 1442695040888963407) & mask
        return ((state >> 11) / float(1 << 53)) * 2.0 - 1.0

    a = np.array([nxt() for _ in range(n * n)]).reshape((n, n), order="F") / np.sqrt(n)
    b = np.array([nxt() for _ in range(n * m)]).reshape((n, m), order="F")
    poles = np.linalg.eigvals(a) - 0.1
    return a, b, poles


def pole_error(a, b, k, poles):
    got = list(np.linalg.eigvals(a - b @ k))
    e = 0.0
    for p in poles:
        i = int(np.argmin([abs(g - p) for g in got]))
        e = max(e, abs(got.pop(i) - p) / abs(p))
    return e


def bench_place():
    for n in [12, 40]:
        a, b, poles = lcg_system(n, 2, 42)
        reps = 15 if n <= 12 else 3
        t_ms, k_ms = timed(lambda: ms.place(a, b, poles), 15)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t_sp, r_sp = timed(lambda: scipy.signal.place_poles(a, b, poles), reps)
            t_ct, k_ct = timed(lambda: control.place(a, b, poles), reps)
        if any("Convergence was not reached" in str(w.message) for w in caught):
            print(f"place n={n}: scipy.signal.place_poles warned: convergence (YT iterations) not reached")
        acc = (f"max rel pole error: ms {pole_error(a, b, k_ms, poles):.1e}, "
               f"scipy {pole_error(a, b, r_sp.gain_matrix, poles):.1e}, control {pole_error(a, b, k_ct, poles):.1e}")
        row(f"place n={n}, 2 inputs", "ms.place", t_ms,
            [("scipy.signal.place_poles", t_sp), ("control.place", t_ct)], acc)


def fmt(t):
    if t != t:
        return "-"
    return f"{t * 1e3:.3f} ms" if t < 1 else f"{t:.2f} s"


def main():
    # freqresp converts the state space to a transfer function and says so.
    warnings.filterwarnings("ignore", category=scipy.signal.BadCoefficients)
    print(f"python {platform.python_version()}, modalspace {ms.__version__}, numpy {np.__version__}, "
          f"scipy {scipy.__version__}, control {control.__version__}, {platform.machine()}, {os.cpu_count()} cpus")
    for part in (bench_care, bench_sim, bench_frf, bench_place):
        part()
        sys.stdout.flush()
    print()
    print("| problem | modalspace | time | peer | time | ratio | accuracy |")
    print("|---|---|---|---|---|---|---|")
    for problem, ours, t_ours, peer, t_peer, ratio, acc in ROWS:
        r = "-" if ratio != ratio else f"{ratio:.1f}x"
        tp = "failed" if t_peer != t_peer and peer != "-" else fmt(t_peer)
        print(f"| {problem} | {ours} | {fmt(t_ours)} | {peer} | {tp} | {r} | {acc} |")
    for f in FAILURES:
        print(f"peer failure: {f}")


if __name__ == "__main__":
    main()
