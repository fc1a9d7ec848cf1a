"""Time the Monte-Carlo of modalspace.robustness against a numpy loop.

The loop is the ssb-modes12 example (thesis 5.2.2.2): Timoshenko FE beam, 6
modes, 1 % damping, actuator at node 14, disturbance at node 6, displacement
sensors at nodes 7 and 14; coupled pole placement of modes 1-2 at zeta =
1/sqrt 2 and a Kalman observer on all 6 modes (process noise 1 at the
disturbance, sensor noise 1e-11): 24 closed-loop states. The uncertainty is
{"frequency": 0.02, "damping": 0.3} (uniform, per mode).

The peer: per sample, numpy draws the same kind of perturbation (uniform
frequency and damping factors per mode), builds the perturbed closed-loop
matrix z = [x; x_hat] (thesis 4.4, the observer on the nominal model) and
calls numpy.linalg.eigvals for the largest real part. A batched variant
(one stacked eigvals call) is timed as well. Both runs must agree on the
probability of instability within their sampling error.

    python3 benches/robust_peers.py [n_samples]

Prints the per-sample times, the ratios and a markdown table row.
"""

import os
import platform
import sys
import time

import numpy as np

import modalspace as ms

ZD = 1 / np.sqrt(2)
UNC = {"frequency": 0.02, "damping": 0.3}


def loop():
    beam = ms.fe_beam(n_elements=20, theory="timoshenko", n_modes=6, damping=0.01)
    plant = beam.state_space(
        actuators=[(14, "y")],
        disturbances=[(6, "y")],
        sensors=[(7, "y", "displacement"), (14, "y", "displacement")],
    )
    design = ms.coupled_pole_placement(plant, [1, 2], damping=ZD)
    obs = ms.kalman(plant, [1, 2, 3, 4, 5, 6], process_noise=1.0, sensor_noise=1e-11)
    return plant, design, obs


class NumpyLoop:
    """The closed loop of `design` + `obs` on a structure with scaled frequencies and damping ratios."""

    def __init__(self, plant, design, obs):
        a = plant.A
        m = a.shape[0] // 2
        self.m = m
        self.omega = np.sqrt(-np.diag(a[m:, :m]))
        self.zeta = -np.diag(a[m:, m:]) / (2 * self.omega)
        b, c = plant.B, plant.C  # displacement sensors: C and B do not change with omega, zeta
        mo, mc = len(obs.modes), len(design.modes)
        k = np.zeros((design.K.shape[0], 2 * mo))
        for q, mode in enumerate(design.modes):
            p = list(obs.modes).index(mode)
            k[:, p], k[:, mo + p] = design.K[:, q], design.K[:, mc + q]
        sub, _ = plant.split(obs.modes)
        l = obs.L
        self.base = np.block([[a, -b @ k], [l @ c, sub.A - sub.B @ k - l @ sub.C - l @ (plant.D - sub.D) @ k]])
        self.rows = np.arange(m) + m
        self.cols = np.arange(m)

    def closed(self, f, d):
        """The closed-loop matrix with omega (1 + f), zeta (1 + d)."""
        a = self.base.copy()
        om = self.omega * (1 + f)
        a[self.rows, self.cols] = -(om**2)
        a[self.rows, self.rows] = -2 * self.zeta * (1 + d) * om
        return a

    def run(self, n, seed):
        rng = np.random.default_rng(seed)
        out = np.empty(n)
        for i in range(n):
            f = rng.uniform(-UNC["frequency"], UNC["frequency"], self.m)
            d = rng.uniform(-UNC["damping"], UNC["damping"], self.m)
            out[i] = np.linalg.eigvals(self.closed(f, d)).real.max()
        return out

    def run_batched(self, n, seed):
        rng = np.random.default_rng(seed)
        f = rng.uniform(-UNC["frequency"], UNC["frequency"], (n, self.m))
        d = rng.uniform(-UNC["damping"], UNC["damping"], (n, self.m))
        a = np.broadcast_to(self.base, (n,) + self.base.shape).copy()
        om = self.omega[None, :] * (1 + f)
        a[:, self.rows, self.cols] = -(om**2)
        a[:, self.rows, self.rows] = -2 * self.zeta[None, :] * (1 + d) * om
        return np.linalg.eigvals(a).real.max(axis=1)


def best_of(f, repeat):
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000
    plant, design, obs = loop()
    ref = NumpyLoop(plant, design, obs)
    # The numpy matrix is the feature's nominal closed loop.
    problem = ms.RobustProblem(plant, design, obs, uncertainty=UNC, reductions=False, threads=1)
    e_ref = np.sort_complex(np.linalg.eigvals(ref.base))
    e_ours = np.sort_complex(np.linalg.eigvals(problem.closed_matrix()))
    # (Mode 4 and its observer pole form a near-double pair at 2315 rad/s: 1.5e-9 relative there.)
    assert np.abs(e_ref - e_ours).max() <= 1e-8 * np.abs(e_ref).max()
    assert abs(e_ref.real.max() / e_ours.real.max() - 1) < 1e-12

    cores = os.cpu_count()
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, modalspace {getattr(ms, '__version__', '?')}, "
        f"{cores} cores, {platform.processor() or platform.machine()}"
    )
    print(f"ssb-modes12 loop: {ref.base.shape[0]} closed-loop states, uncertainty {UNC}, {n} samples")

    # Ours: the samples alone (RobustProblem.samples, what robustness() runs per chunk), on 1 thread and on all
    # cores, and the whole public call (margins + samples + summary + worst case) once.
    p1 = ms.RobustProblem(plant, design, obs, uncertainty=UNC, reductions=False, threads=1)
    pn = ms.RobustProblem(plant, design, obs, uncertainty=UNC, reductions=False, threads=0)
    pr = ms.RobustProblem(plant, design, obs, uncertainty=UNC, reductions=True, threads=0)
    p1r = ms.RobustProblem(plant, design, obs, uncertainty=UNC, reductions=True, threads=1)
    t1, s1 = best_of(lambda: p1.samples(1, 0, n), 3)
    tn, sn = best_of(lambda: pn.samples(1, 0, n), 3)
    tr1, _ = best_of(lambda: p1r.samples(1, 0, n), 1)
    tr, _ = best_of(lambda: pr.samples(1, 0, n), 1)
    assert all(sn[k].tobytes() == s1[k].tobytes() for k in s1)  # the same bits on any thread count
    t0 = time.perf_counter()
    full = ms.robustness(plant, design, obs, uncertainty=UNC, n_samples=n, seed=1, reductions=False)
    t_full = time.perf_counter() - t0
    assert full.samples["max_real_part"].tobytes() == s1["max_real_part"].tobytes()

    # The numpy peers.
    tp, a_np = best_of(lambda: ref.run(n, 2024), 1)
    tb, a_nb = best_of(lambda: ref.run_batched(n, 2025), 3)

    p_ours = float(np.mean(~s1["stable"]))
    p_np = float(np.mean(a_np >= 0))
    p_nb = float(np.mean(a_nb >= 0))

    def z(p1_, p2_):
        p = 0.5 * (p1_ + p2_)
        return 0.0 if p in (0.0, 1.0) else abs(p1_ - p2_) / np.sqrt(p * (1 - p) * 2 / n)

    us = lambda t: 1e6 * t / n
    print()
    print(f"ours, samples only, 1 thread        : {us(t1):8.2f} us/sample")
    print(f"ours, samples only, {cores} threads       : {us(tn):8.2f} us/sample")
    print(f"ours, reductions=True, 1 thread     : {us(tr1):8.2f} us/sample")
    print(f"ours, reductions=True, {cores} threads    : {us(tr):8.2f} us/sample")
    print(f"ours, robustness() end to end       : {us(t_full):8.2f} us/sample ({t_full:.3f} s, margins and worst case included)")
    print(f"numpy per-sample loop (eigvals)     : {us(tp):8.2f} us/sample")
    print(f"numpy batched (one stacked eigvals) : {us(tb):8.2f} us/sample")
    print(f"ratio numpy loop / ours 1 thread    : {tp / t1:8.1f}x")
    print(f"ratio numpy loop / ours {cores} threads   : {tp / tn:8.1f}x")
    print(f"ratio numpy batched / ours 1 thread : {tb / t1:8.1f}x")
    print(
        f"P(unstable): ours {p_ours:.4f} (Wilson 95 % {full.confidence_interval[0]:.4f}-{full.confidence_interval[1]:.4f}), "
        f"numpy loop {p_np:.4f} (z = {z(p_ours, p_np):.2f}), numpy batched {p_nb:.4f} (z = {z(p_ours, p_nb):.2f})"
    )
    ok = z(p_ours, p_np) < 4 and z(p_ours, p_nb) < 4
    print("statistical agreement:", "yes" if ok else "NO")
    mr = [np.percentile(x, [5, 50, 95]) for x in (s1["max_real_part"], a_np)]
    print(f"largest real part p5/p50/p95 (1/s): ours {np.round(mr[0], 3)}, numpy {np.round(mr[1], 3)}")
    print()
    print(
        "| loop | samples | ours 1 thread | ours all cores | ours reductions=True (all cores) | numpy loop | numpy batched "
        "| numpy loop / ours (1 thread) | P(unstable) ours / numpy |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    print(
        f"| ssb-modes12, {ref.base.shape[0]} states, freq 2 % + damping 30 % | {n} | {us(t1):.1f} us | {us(tn):.1f} us "
        f"| {us(tr):.1f} us | {us(tp):.1f} us | {us(tb):.1f} us | {tp / t1:.1f}x | {p_ours:.3f} / {p_np:.3f} |"
    )
    if not ok:
        sys.exit(1)


if __name__ == "__main__":
    main()
