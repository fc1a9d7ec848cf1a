"""robustness() against independent oracles.

Every loop is rebuilt here in numpy from the plant's (A, B, C, D) and the
designs' K and L (thesis 4.4: z = [x; x_hat], the observer keeps the
nominal A_o, B_o, C_o, D_o and the true D enters through -L (D - D_o) K),
never through modal-core's robust module. The oracles: a brute-force walk
of the largest closed-loop real part over frequency scalings; fine
frequency sweeps of the loop transfer L(jw) = K_c(jw) G(jw) (positive
feedback at the actuator inputs, python-control's loop is -L); python-
control's stability_margins; an eigenvalue walk over each actuator's gain;
Pade-delayed closed loops; a D-scaled mu upper bound with
scipy.optimize.minimize_scalar; numpy / scipy Monte-Carlo runs of the same
distributions; a local Dask cluster.
"""

import math
import os

import control
import numpy as np
import pytest
import scipy.optimize as so
import scipy.signal
import scipy.stats as st

import modalspace as ms

ZD = 1 / np.sqrt(2)
DISP = "displacement"


# ---------------------------------------------------------------- numpy loop


def widen(design, obs_modes):
    """K (na, 2 m_c) over the controlled modes -> (na, 2 m_o) over the observer's modes (zeros elsewhere)."""
    k, mc, mo = design.K, list(design.modes), len(obs_modes)
    out = np.zeros((k.shape[0], 2 * mo))
    for q, mode in enumerate(mc):
        p = list(obs_modes).index(mode)
        out[:, p], out[:, mo + p] = k[:, q], k[:, len(mc) + q]
    return out


class Loop:
    """The loop of `design` (+ `obs`) on a structure, in numpy.

    The structure is (omega, zeta, Phi_a^T (m, na), phi_s (ns, m)) read back
    from the plant's matrices; `perturbed` applies a robustness perturbation
    dict (uncertainty.rs table) to it; `closed` assembles the closed loop.
    """

    def __init__(self, plant, design, obs=None, quantities=None):
        a, b, c = plant.A, plant.B, plant.C
        m = a.shape[0] // 2
        self.m = m
        self.omega = np.sqrt(-np.diag(a[m:, :m]))
        self.zeta = -np.diag(a[m:, m:]) / (2 * self.omega)
        self.phia = b[m:, :].copy()
        self.q = list(quantities or [DISP] * c.shape[0])
        rows = []
        for i, qq in enumerate(self.q):
            rows.append(c[i, :m] if qq == DISP else c[i, m:] if qq == "velocity" else -c[i, :m] / self.omega**2)
        self.phis = np.array(rows)
        self.obs = obs
        if obs is None:
            modes = list(plant.mode_numbers)
            self.K = np.zeros((design.K.shape[0], 2 * m))
            mc = len(design.modes)
            for q, mode in enumerate(design.modes):
                p = modes.index(mode)
                self.K[:, p], self.K[:, m + p] = design.K[:, q], design.K[:, mc + q]
        else:
            self.K = widen(design, obs.modes)
            sub, _ = plant.split(obs.modes)
            self.ao, self.bo, self.co, self.do = sub.A, sub.B, sub.C, sub.D
            self.L = obs.L
            # Controller x_hat' = A_k x_hat + L y, u = -K x_hat (all nominal).
            self.ak = self.ao - self.bo @ self.K - self.L @ self.co + self.L @ self.do @ self.K
        assert np.allclose(self.matrices()[0], plant.A, rtol=1e-14, atol=0)

    def params(self):
        return self.omega, self.zeta, self.phia, self.phis

    def perturbed(self, p):
        m, na, ns = self.m, self.phia.shape[1], self.phis.shape[0]
        om = self.omega * (1 + np.asarray(p["frequency"]))
        ze = self.zeta * (1 + np.asarray(p["damping"]))
        pa = self.phia * (1 + np.reshape(p["actuator_shape"], (m, na))) * (1 + np.asarray(p["actuator_gain"]))[None, :]
        ps = self.phis * (1 + np.reshape(p["sensor_shape"], (ns, m))) * (1 + np.asarray(p["sensor_gain"]))[:, None]
        return om, ze, pa, ps

    def matrices(self, params=None):
        omega, zeta, phia, phis = params or self.params()
        m = self.m
        a = np.zeros((2 * m, 2 * m))
        a[:m, m:] = np.eye(m)
        a[m:, :m] = -np.diag(omega**2)
        a[m:, m:] = -np.diag(2 * zeta * omega)
        b = np.vstack([np.zeros_like(phia), phia])
        c = np.zeros((phis.shape[0], 2 * m))
        d = np.zeros((phis.shape[0], phia.shape[1]))
        for i, qq in enumerate(self.q):
            if qq == DISP:
                c[i, :m] = phis[i]
            elif qq == "velocity":
                c[i, m:] = phis[i]
            else:
                c[i, :m], c[i, m:] = -phis[i] * omega**2, -phis[i] * 2 * zeta * omega
                d[i] = phis[i] @ phia
        return a, b, c, d

    def closed(self, params=None):
        a, b, c, d = self.matrices(params)
        if self.obs is None:
            return a - b @ self.K
        K, L = self.K, self.L
        return np.block([[a, -b @ K], [L @ c, self.ao - self.bo @ K - L @ self.co - L @ (d - self.do) @ K]])

    def alpha(self, params=None):
        return np.linalg.eigvals(self.closed(params)).real.max()

    def open_loop(self, params=None):
        """(A, B, C) of the positive-feedback loop at the actuator inputs: u = L(s) u_applied."""
        a, b, c, d = self.matrices(params)
        if self.obs is None:
            return a, b, -self.K
        n, nk, na = a.shape[0], self.ak.shape[0], b.shape[1]
        al = np.block([[a, np.zeros((n, nk))], [self.L @ c, self.ak]])
        return al, np.vstack([b, self.L @ d]), np.hstack([np.zeros((na, n)), -self.K])

    def loop_at(self, w, params=None):
        """L(jw) by a dense solve (na, na)."""
        al, bl, cl = self.open_loop(params)
        return cl @ np.linalg.solve(1j * w * np.eye(al.shape[0]) - al, bl)

    def sweep(self, w, params=None):
        """L(jw) on an array of w by the eigendecomposition of the open loop (for the screens)."""
        al, bl, cl = self.open_loop(params)
        lam, v = np.linalg.eig(al)
        cv, vb = cl @ v, np.linalg.solve(v, bl)
        out = np.empty((len(w), cl.shape[0], bl.shape[1]), complex)
        for k in range(0, len(w), 20000):
            ww = np.asarray(w[k : k + 20000])
            out[k : k + len(ww)] = np.einsum("ik,nk,kj->nij", cv, 1.0 / (1j * ww[:, None] - lam[None, :]), vb)
        return out

    def grid(self, n_log=20000, params=None):
        """A log grid plus +-40 half-widths around every open- and closed-loop pole."""
        poles = np.concatenate([np.linalg.eigvals(self.open_loop(params)[0]), np.linalg.eigvals(self.closed(params))])
        mags = np.abs(poles)
        w = [np.geomspace(0.01 * mags[mags > 0].min(), 100 * mags.max(), n_log)]
        for p in poles[poles.imag > 0]:
            w.append(p.imag + max(abs(p.real), 1e-6 * abs(p)) * np.linspace(-40, 40, 801))
        w = np.unique(np.concatenate(w))
        return w[w > 0]


def walk(alpha_of, xs, chunk=1000):
    """First x of xs (ordered outward from a stable nominal point) where alpha_of(x) >= 0, bisected to 1e-13
    relative between it and the previous point; nan when there is none."""
    prev = None
    for k in range(0, len(xs), chunk):
        part = xs[k : k + chunk]
        bad = np.nonzero(alpha_of(part) >= 0)[0]
        if len(bad):
            j = bad[0]
            s = part[j - 1] if j > 0 else prev
            assert s is not None, "unstable at the first step"
            u = part[j]
            while abs(u - s) > 1e-13 * abs(u):
                mid = 0.5 * (s + u)
                if alpha_of(np.array([mid]))[0] >= 0:
                    u = mid
                else:
                    s = mid
            return u
        prev = part[-1]
    return np.nan


def shift_alpha(loop, which=None):
    """alpha(s) on an array of s for omega -> s omega (every mode, or mode index `which`), by patching the
    frequency entries of the nominal closed loop (displacement / velocity sensors: C does not change)."""
    assert all(q != "acceleration" for q in loop.q)
    base, m = loop.closed(), loop.m
    r, c = np.arange(m) + m, np.arange(m)
    sel = np.ones(m, bool) if which is None else np.arange(m) == which

    def alpha_of(s):
        s = np.asarray(s)
        mats = np.broadcast_to(base, (len(s),) + base.shape).copy()
        om = np.where(sel[None, :], loop.omega[None, :] * s[:, None], loop.omega[None, :])
        mats[:, r, c] = -(om**2)
        mats[:, r, r] = -2 * loop.zeta[None, :] * om
        return np.linalg.eigvals(mats).real.max(axis=1)

    return alpha_of


def brute_shift(loop, which=None, lo=0.5, hi=2.0, h=1e-4):
    """(low, high) destabilising scalings, walking from 1 with steps h in log(s) (20x finer than the feature's
    largest step)."""
    f = shift_alpha(loop, which)
    down = np.exp(-h * np.arange(1, math.ceil(-np.log(lo) / h) + 1))
    up = np.exp(h * np.arange(1, math.ceil(np.log(hi) / h) + 1))
    return walk(f, np.maximum(down, lo)), walk(f, np.minimum(up, hi))


def siso_delay_margin(loop, params=None, n_log=20000):
    """Smallest destabilising actuator delay of a SISO loop: |L(jw)| = 1 crossings of a fine sweep, refined by
    brentq on the dense L(jw); tau = ((pi + arg L_neg) mod 2 pi) / w, L_neg = -L."""
    w = loop.grid(n_log, params)
    g = np.abs(loop.sweep(w, params)[:, 0, 0]) - 1
    best = (np.inf, np.nan)
    for i in np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]:
        wc = so.brentq(lambda x: abs(loop.loop_at(x, params)[0, 0]) - 1, w[i], w[i + 1], xtol=1e-15 * w[i], rtol=1e-15)
        tau = np.mod(np.pi + np.angle(-loop.loop_at(wc, params)[0, 0]), 2 * np.pi) / wc
        best = min(best, (tau, wc))
    return best


def rel(a, b):
    return abs(a / b - 1)


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def thesis():
    """Thesis 5.2.2.1: Timoshenko FE beam, 6 modes, 1 % damping; actuator 11, disturbance 6, sensor 10; IMSC on
    mode 1 at zeta = 1/sqrt 2; the three observers of the brief."""
    beam = ms.fe_beam(n_elements=20, theory="timoshenko", n_modes=6, damping=0.01)
    plant = beam.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", DISP)])
    imsc = ms.imsc_pole_placement(plant, [1], damping=ZD)
    obs = {
        "mode1_2x": ms.luenberger(plant, [1], factor=2.0),
        "modes6_2x": ms.luenberger(plant, [1, 2, 3, 4, 5, 6], factor=2.0),
        "modes6_5x": ms.luenberger(plant, [1, 2, 3, 4, 5, 6], factor=5.0),
    }
    margins = {
        k: ms.robustness(plant, imsc, o, n_samples=1, seed=1, reductions=False, worst_case=False).margins
        for k, o in obs.items()
    }
    return {"beam": beam, "plant": plant, "imsc": imsc, "obs": obs, "margins": margins}


@pytest.fixture(scope="module")
def mimo():
    """Two actuators (nodes 5, 14), displacement sensors at 7 and 14, disturbance at 6: coupled LQR on modes 1-2
    with a 6-mode Luenberger observer (2x), and IMSC on modes 1-2 with the same observer and with a Kalman one."""
    beam = ms.fe_beam(n_elements=20, theory="timoshenko", n_modes=6, damping=0.01)
    plant = beam.state_space(
        actuators=[(5, "y"), (14, "y")], disturbances=[(6, "y")], sensors=[(7, "y", DISP), (14, "y", DISP)]
    )
    lu6 = ms.luenberger(plant, [1, 2, 3, 4, 5, 6], factor=2.0)
    cases = {
        "clqr_lu6": (ms.coupled_lqr(plant, [1, 2]), lu6),
        "imsc_lu6": (ms.imsc_pole_placement(plant, [1, 2], damping=ZD), lu6),
        "imsc_kalman": (
            ms.imsc_pole_placement(plant, [1, 2], damping=ZD),
            ms.kalman(plant, [1, 2, 3, 4, 5, 6], process_noise=1.0, sensor_noise=1e-8),
        ),
    }
    margins = {
        k: ms.robustness(plant, d, o, n_samples=1, seed=1, reductions=False, worst_case=False).margins
        for k, (d, o) in cases.items()
    }
    return {"plant": plant, "cases": cases, "margins": margins}


def test_numpy_loop_matches_closed_loop(thesis, mimo):
    # The numpy assembly against modal-core's nominal closed_loop (same matrix, entry for entry).
    p = thesis["plant"]
    for o in thesis["obs"].values():
        lp = Loop(p, thesis["imsc"], o)
        cl = ms.closed_loop(p, o.modes, lp.K, o.L)
        assert np.array_equal(cl.A, lp.closed())
    for d, o in mimo["cases"].values():
        lp = Loop(mimo["plant"], d, o)
        assert np.array_equal(ms.closed_loop(mimo["plant"], o.modes, lp.K, o.L).A, lp.closed())
    # With an acceleration sensor (D != 0): rebuilt from the modal data, within rounding.
    beam = thesis["beam"]
    q = [DISP, "acceleration"]
    pa = beam.state_space(actuators=[(5, "y"), (14, "y")], sensors=[(7, "y", q[0]), (14, "y", q[1])])
    d, o = ms.coupled_lqr(pa, [1, 2]), ms.luenberger(pa, [1, 2, 3, 4, 5, 6], factor=2.0)
    lp = Loop(pa, d, o, q)
    ref = ms.closed_loop(pa, o.modes, lp.K, o.L).A
    assert np.abs(lp.closed() - ref).max() <= 1e-14 * np.abs(ref).max()


# ---------------------------------------------------------------- 1. shift margins


@pytest.mark.parametrize(
    "key, expected",
    [("mode1_2x", (0.6500, 1.1201)), ("modes6_2x", (0.9372, 1.0901)), ("modes6_5x", (0.99906, 1.00080))],
)
def test_frequency_shift_margins_match_brute_force(thesis, key, expected):
    lp = Loop(thesis["plant"], thesis["imsc"], thesis["obs"][key])
    ref = brute_shift(lp)
    got = thesis["margins"][key]["frequency_shift"]
    # Measured relative error (low, high): mode1_2x 3.4e-14, 2.2e-14; modes6_2x 6.1e-14, 4.1e-13;
    # modes6_5x 4.3e-10, 2.1e-10 (its closed-loop eigenvalues are ill-conditioned: 3e-8 between the
    # sorted eigenvalues of the same matrix from two routines).
    for r_, g_ in zip(ref, got):
        assert rel(g_, r_) < 1e-6
    # The thesis figures (4 or 5 digits).
    np.testing.assert_allclose(got, expected, rtol=1e-4 if key != "modes6_5x" else 1e-5)


def test_per_mode_shift_margins_match_brute_force(thesis):
    got1 = thesis["margins"]["mode1_2x"]["per_mode_shift"]
    got6 = thesis["margins"]["modes6_2x"]["per_mode_shift"]
    assert sorted(got1) == [1, 2, 3, 4, 5, 6]
    lp1 = Loop(thesis["plant"], thesis["imsc"], thesis["obs"]["mode1_2x"])
    lp6 = Loop(thesis["plant"], thesis["imsc"], thesis["obs"]["modes6_2x"])
    # Mode-1 observer: mode 1 (nan, 1.1303), mode 2 (nan, nan), mode 3 (0.6502, nan);
    # 6-mode observer: mode 3 (0.93719, 1.94520), mode 5 (0.73812, 1.22234).
    # Measured relative error <= 4.5e-14; every nan side is nan in the walk too.
    for lp, got, modes in [(lp1, got1, [1, 2, 3]), (lp6, got6, [3, 5])]:
        for mode in modes:
            ref = brute_shift(lp, which=mode - 1)
            for r_, g_ in zip(ref, got[mode]):
                if np.isnan(r_):
                    assert np.isnan(g_), (mode, ref, got[mode])
                else:
                    assert rel(g_, r_) < 1e-11, (mode, ref, got[mode])
    assert np.isnan(got1[1][0]) and np.isnan(got1[2][0]) and np.isnan(got1[2][1]) and np.isnan(got1[3][1])
    np.testing.assert_allclose(got6[5], (0.7381208, 1.2223364), rtol=1e-6)


def test_shift_range_limits_the_search(thesis):
    # A narrower range: the mode-1 loop's low margin 0.65 lies outside (0.7, 1.1) and its high 1.1201 too.
    p, o = thesis["plant"], thesis["obs"]["mode1_2x"]
    m = ms.robustness(p, thesis["imsc"], o, n_samples=1, shift_range=(0.7, 1.1), reductions=False, worst_case=False)
    assert all(np.isnan(m.margins["frequency_shift"]))
    m = ms.robustness(p, thesis["imsc"], o, n_samples=1, shift_range=(0.7, 1.2), reductions=False, worst_case=False)
    assert np.isnan(m.margins["frequency_shift"][0])
    assert rel(m.margins["frequency_shift"][1], thesis["margins"]["mode1_2x"]["frequency_shift"][1]) < 1e-12


# ---------------------------------------------------------------- 2. delay and gain margins


@pytest.mark.parametrize("key", ["mode1_2x", "modes6_2x"])
def test_delay_margin_matches_a_loop_transfer_sweep(thesis, key):
    lp = Loop(thesis["plant"], thesis["imsc"], thesis["obs"][key])
    tau, wc = siso_delay_margin(lp)
    m = thesis["margins"][key]
    # Measured relative error (delay, its frequency): mode1_2x 2.2e-13, 7.8e-15 (tau 3.4956e-4 s at
    # 45.008 Hz); modes6_2x 4.3e-12, 1.0e-13 (1.0506e-4 s at 1177.15 Hz). The 1e-6 of the brief.
    assert rel(m["delay_s"], tau) < 1e-6
    assert rel(m["delay_frequency_hz"], wc / (2 * np.pi)) < 1e-6


def pade_alpha(lp, tau, n=10):
    """Largest real part of the loop with an order-n Pade delay tau on every actuator input."""
    num, den = control.pade(tau, n)
    pd = control.tf2ss(control.tf(num, den))
    a, b, c, d = lp.matrices()
    na = b.shape[1]
    I = np.eye(na)
    ad, bd, cd, dd = np.kron(I, pd.A), np.kron(I, pd.B), np.kron(I, pd.C), np.kron(I, pd.D)
    K, L = lp.K, lp.L
    n1, n2 = a.shape[0], ad.shape[0]
    big = np.block(
        [
            [a, b @ cd, -b @ dd @ K],
            [np.zeros((n2, n1)), ad, -bd @ K],
            [L @ c, L @ d @ cd, lp.ak - L @ d @ dd @ K],
        ]
    )
    return np.linalg.eigvals(big).real.max()


@pytest.mark.parametrize("case", ["thesis", "clqr_lu6", "imsc_lu6"])
def test_delay_margin_matches_pade_delayed_loops(thesis, mimo, case):
    # The delay margin is where the Pade-delayed closed loop (order 10) loses stability: bisect its largest
    # real part over tau. Also MIMO (one delay on both actuators).
    if case == "thesis":
        lp, m = Loop(thesis["plant"], thesis["imsc"], thesis["obs"]["mode1_2x"]), thesis["margins"]["mode1_2x"]
    else:
        d, o = mimo["cases"][case]
        lp, m = Loop(mimo["plant"], d, o), mimo["margins"][case]
    tau = m["delay_s"]
    # Stable for delays below the margin.
    assert all(pade_alpha(lp, f * tau) < 0 for f in (0.25, 0.5, 0.9, 0.999))
    ref = so.brentq(lambda t: pade_alpha(lp, t), 0.99 * tau, 1.01 * tau, xtol=1e-16, rtol=1e-12)
    # Measured relative error: thesis 8.8e-13, clqr_lu6 3.7e-12, imsc_lu6 1.7e-12 (Pade of order 10 at
    # w tau ~ 0.1-2).
    assert rel(tau, ref) < 5e-11


def lneg_control(lp):
    """-L for python-control's margins, as the transfer function scipy's ss2tf gives: the conversion
    python-control makes without slycot. With slycot it converts by tb04ad, 2.2e-9 off on the thesis
    loop (the numpy path agrees with ours to 4e-12): pinned, so the oracle does not depend on the backend."""
    al, bl, cl = lp.open_loop()
    num, den = scipy.signal.ss2tf(al, bl, -cl, np.zeros((cl.shape[0], bl.shape[1])))
    return control.tf(num[0], den)


def gain_db_from_control(gm):
    gdb = 20 * np.log10(np.asarray(gm, float))
    gdb = gdb[np.isfinite(gdb) & (np.abs(gdb) < 200)]  # python-control's spurious w=0 / huge-w roots (1e14, 1e28)
    lo = gdb[gdb < 0].max() if (gdb < 0).any() else np.nan
    hi = gdb[gdb > 0].min() if (gdb > 0).any() else np.nan
    return lo, hi


def test_siso_margins_match_python_control(thesis):
    cases = []
    p = thesis["plant"]
    cases.append(("thesis mode1_2x", p, thesis["imsc"], thesis["obs"]["mode1_2x"], 5e-11, 2e-12))
    beam3 = ms.fe_beam(n_elements=20, theory="timoshenko", n_modes=3, damping=0.01)
    p3 = beam3.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", DISP)])
    i3 = ms.imsc_pole_placement(p3, [1], damping=ZD)
    cases.append(("3 modes, 3-mode observer 5x", p3, i3, ms.luenberger(p3, [1, 2, 3], factor=5.0), 5e-11, 2e-12))
    # Measured relative error against python-control (gain low / high dB, delay, its frequency): thesis -,
    # 4.1e-12, 1.0e-13, 2.9e-15; 3-mode 5x 2.9e-12, 7.5e-13, 1.7e-13, 4.1e-14.
    for name, plant, design, obs, tol_g, tol_d in cases:
        lp = Loop(plant, design, obs)
        gm, pm, _, _, wgc, _ = control.stability_margins(lneg_control(lp), returnall=True)
        r = ms.robustness(plant, design, obs, n_samples=1, reductions=False, worst_case=False)
        lo, hi = gain_db_from_control(gm)
        got = r.margins["gain_db"][plant.actuator_names[0]]
        for ref_, got_ in zip((lo, hi), got):
            if np.isnan(ref_):
                assert np.isnan(got_), name
            else:
                assert rel(got_, ref_) < tol_g, (name, ref_, got_)
        taus = np.mod(np.deg2rad(pm), 2 * np.pi) / wgc
        assert rel(r.margins["delay_s"], taus.min()) < tol_d, name
        assert rel(r.margins["delay_frequency_hz"], wgc[np.argmin(taus)] / (2 * np.pi)) < 1e-9, name
    assert not np.isnan(got[0]) and not np.isnan(got[1])  # the 3-mode 5x loop has both gain margins
    # True-state velocity feedback (observer None): delay = phase margin / crossover; measured 5.6e-16.
    lp = Loop(p, thesis["imsc"], None)
    _, pm, _, _, wgc, _ = control.stability_margins(lneg_control(lp), returnall=True)
    r = ms.robustness(p, thesis["imsc"], None, n_samples=1, reductions=False, worst_case=False)
    assert rel(r.margins["delay_s"], (np.mod(np.deg2rad(pm), 2 * np.pi) / wgc).min()) < 1e-12
    assert np.isnan(r.margins["gain_db"]["y@11"]).all()  # positive real: no gain destabilises


def gain_walk(lp, j, lo=0.05, hi=20.0, h=2e-3):
    """(low, high) destabilising gain factors of actuator j (its force scaled by g), by an eigenvalue walk."""

    def alpha_of(gs):
        out = []
        for g in gs:
            pa = lp.phia.copy()
            pa[:, j] *= g
            out.append(lp.closed((lp.omega, lp.zeta, pa, lp.phis)))
        return np.linalg.eigvals(np.array(out)).real.max(axis=1)

    down = np.exp(-h * np.arange(1, math.ceil(np.log(1 / lo) / h) + 1))
    up = np.exp(h * np.arange(1, math.ceil(np.log(hi) / h) + 1))
    return walk(alpha_of, down, 500), walk(alpha_of, up, 500)


def test_gain_margins_match_an_eigenvalue_walk(thesis, mimo):
    # Each actuator's gain margin (the others closed) is where the closed loop with that actuator's force
    # scaled by g loses stability. Walked over g in [0.05, 20]: the feature's nan sides have no crossing there.
    # Measured relative error (dB): thesis 6-mode 2x 8.5e-14 / 8.5e-13; imsc_lu6 y@5 - / 1.4e-12,
    # y@14 7.0e-13 / 1.3e-12.
    checks = [
        (Loop(thesis["plant"], thesis["imsc"], thesis["obs"]["modes6_2x"]), thesis["margins"]["modes6_2x"], ["y@11"]),
        (Loop(mimo["plant"], *mimo["cases"]["imsc_lu6"]), mimo["margins"]["imsc_lu6"], ["y@5", "y@14"]),
    ]
    for lp, m, names in checks:
        for j, name in enumerate(names):
            ref = 20 * np.log10(gain_walk(lp, j))
            got = m["gain_db"][name]
            for r_, g_ in zip(ref, got):
                if np.isnan(r_):
                    assert np.isnan(g_) or abs(g_) > 20 * np.log10(20) - 1e-9, (name, ref, got)
                else:
                    assert rel(g_, r_) < 2e-11, (name, ref, got)
    np.testing.assert_allclose(thesis["margins"]["modes6_2x"]["gain_db"]["y@11"], (-3.35264, 0.607236), rtol=1e-5)
    np.testing.assert_allclose(mimo["margins"]["imsc_lu6"]["gain_db"]["y@14"], (-9.052017, 3.148350), rtol=1e-6)


# ---------------------------------------------------------------- 3. disk margins


def disk_formulae(d):
    a = d["alpha"]
    g = ((2 - a) / (2 + a), (2 + a) / (2 - a)) if a < 2 else (0.0, np.inf)
    np.testing.assert_allclose(d["gain"], g, rtol=1e-14)
    assert abs(d["phase_deg"] - np.degrees(2 * np.arctan(a / 2))) < 1e-12
    with np.errstate(divide="ignore"):
        np.testing.assert_allclose(d["gain_db"], 20 * np.log10(g), rtol=1e-12)


@pytest.mark.parametrize("key", ["mode1_2x", "modes6_2x"])
def test_siso_disk_margin_matches_a_sweep(thesis, key):
    lp = Loop(thesis["plant"], thesis["imsc"], thesis["obs"][key])
    w = lp.grid(20000)
    v = np.abs(1 / (1 - lp.sweep(w)[:, 0, 0]) - 0.5)  # S = 1 / (1 + L_neg) = 1 / (1 - L)
    k = np.argmax(v)
    res = so.minimize_scalar(
        lambda x: -abs(1 / (1 - lp.loop_at(x)[0, 0]) - 0.5),
        bounds=(w[k - 1], w[k + 1]),
        method="bounded",
        options={"xatol": 1e-12 * w[k]},
    )
    peak = max(v[k], -res.fun)
    d = thesis["margins"][key]["disk"]
    # Measured relative error (alpha, its frequency): mode1_2x 6.1e-15, 6.2e-11 (alpha 0.067746 at 45.847 Hz),
    # modes6_2x 5.8e-13, 1.2e-9 (0.050076 at 46.165 Hz; a flat maximum locates less well).
    assert rel(d["alpha"], 1 / peak) < 1e-11
    assert rel(d["frequency_hz"], res.x / (2 * np.pi)) < 2e-8
    disk_formulae(d)
    per = thesis["margins"][key]["disk_per_actuator"]["y@11"]
    assert per == d  # one actuator: the same disk
    # The disk is conservative: its gain range lies within the gain margins.
    g_lo, g_hi = thesis["margins"][key]["gain_db"]["y@11"]
    assert (np.isnan(g_lo) or d["gain_db"][0] >= g_lo) and d["gain_db"][1] <= g_hi


def mu_bound(M):
    """min over D = diag(1, d) of sigma_max(D M D^-1), by minimize_scalar on log d."""
    f = lambda x: np.linalg.svd(
        np.array([[M[0, 0], M[0, 1] * np.exp(-x)], [M[1, 0] * np.exp(x), M[1, 1]]]), compute_uv=False
    )[0]
    r = so.minimize_scalar(f, bounds=(-30, 30), method="bounded", options={"xatol": 1e-10})
    return min(r.fun, f(0.0))


@pytest.mark.parametrize("case", ["clqr_lu6", "imsc_kalman"])
def test_mimo_disk_margin_matches_a_d_scaled_mu_bound(mimo, case):
    d, o = mimo["cases"][case]
    lp = Loop(mimo["plant"], d, o)
    w = lp.grid(6000)
    lw = lp.sweep(w)
    I = np.eye(2)
    M = np.linalg.inv(I[None] - lw) - 0.5 * I[None]
    # Screen by the closed form of min_d sigma_max for 2 x 2 (d^2 = |m12| / |m21|), then minimize_scalar on the
    # 30 largest, then a bounded refinement in w around the best.
    F = np.abs(M[:, 0, 0]) ** 2 + np.abs(M[:, 1, 1]) ** 2 + 2 * np.abs(M[:, 0, 1] * M[:, 1, 0])
    det2 = np.abs(np.linalg.det(M)) ** 2
    screen = np.sqrt((F + np.sqrt(np.maximum(F * F - 4 * det2, 0))) / 2)
    top = np.argsort(screen)[::-1][:30]
    vals = [mu_bound(M[k]) for k in top]
    k = top[int(np.argmax(vals))]
    res = so.minimize_scalar(
        lambda x: -mu_bound(np.linalg.inv(I - lp.loop_at(x)) - 0.5 * I),
        bounds=(w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)]),
        method="bounded",
        options={"xatol": 1e-12 * w[k]},
    )
    alpha = 1 / max(max(vals), -res.fun)
    m = mimo["margins"][case]
    # Measured relative error: clqr_lu6 7.2e-13 (alpha 0.083884 at 46.167 Hz); imsc_kalman 2.7e-15 (1.14874,
    # peak at w -> 0: a controller pole near the origin).
    assert rel(m["disk"]["alpha"], alpha) < 1e-11
    disk_formulae(m["disk"])
    # Per actuator (the other loop closed): L_j = L_jj + L_ji L_ij / (1 - L_ii); measured <= 6.0e-13.
    for j, name in enumerate(mimo["plant"].actuator_names):
        i = 1 - j
        lj = lambda l: l[..., j, j] + l[..., j, i] * l[..., i, j] / (1 - l[..., i, i])
        v = np.abs(1 / (1 - lj(lw)) - 0.5)
        kk = np.argmax(v)
        r2 = so.minimize_scalar(
            lambda x: -abs(1 / (1 - lj(lp.loop_at(x))) - 0.5),
            bounds=(w[max(kk - 1, 0)], w[min(kk + 1, len(w) - 1)]),
            method="bounded",
            options={"xatol": 1e-12 * w[kk]},
        )
        assert rel(m["disk_per_actuator"][name]["alpha"], 1 / max(v[kk], -r2.fun)) < 1e-11, name
        # The multiloop disk is never larger than a single loop's.
        assert m["disk"]["alpha"] <= m["disk_per_actuator"][name]["alpha"] * (1 + 1e-12)


def test_disk_margin_of_a_positive_real_loop_is_two(thesis):
    # True-state velocity feedback: Re L_neg(jw) >= 0, so |S - 1/2| <= 1/2 with equality only as w -> 0 or
    # infinity: alpha = 2 exactly. The feature evaluates a finite grid and reports 2.0000002 (2-mode plant:
    # 2.0000174), an overstatement of 1.1e-7 (8.7e-6); gain (0, inf) either way.
    r = ms.robustness(thesis["plant"], thesis["imsc"], None, n_samples=1, reductions=False, worst_case=False)
    d = r.margins["disk"]
    assert abs(d["alpha"] - 2) < 1e-5
    assert d["gain"] == (0.0, np.inf)


# ---------------------------------------------------------------- 4. Monte-Carlo probability


def numpy_mc(lp, draw, n, seed):
    """Independent Monte-Carlo: `draw(rng)` gives a perturbation dict; returns the unstable fraction."""
    rng = np.random.default_rng(seed)
    mats = np.array([lp.closed(lp.perturbed(draw(rng))) for _ in range(n)])
    alpha = np.linalg.eigvals(mats).real.max(axis=1)
    return float(np.mean(alpha >= 0))


def zero_perturbation(lp):
    m, na, ns = lp.m, lp.phia.shape[1], lp.phis.shape[0]
    return dict(
        frequency=np.zeros(m),
        damping=np.zeros(m),
        actuator_shape=np.zeros(m * na),
        sensor_shape=np.zeros(ns * m),
        actuator_gain=np.zeros(na),
        sensor_gain=np.zeros(ns),
    )


def agree(p1, n1, p2, n2):
    p = (p1 * n1 + p2 * n2) / (n1 + n2)
    return abs(p1 - p2) / np.sqrt(p * (1 - p) * (1 / n1 + 1 / n2))


def wilson(k, n, z=1.959963984540054):
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(c - h, 0.0), min(c + h, 1.0)


def test_monte_carlo_uniform_frequency_matches_numpy(thesis):
    p, o = thesis["plant"], thesis["obs"]["modes6_2x"]
    lp = Loop(p, thesis["imsc"], o)
    n = 2000
    r = ms.robustness(p, thesis["imsc"], o, uncertainty={"frequency": 0.12}, n_samples=n, seed=3, reductions=False)

    def draw(rng):
        z = zero_perturbation(lp)
        z["frequency"] = rng.uniform(-0.12, 0.12, lp.m)
        return z

    p_ref = numpy_mc(lp, draw, 2000, 12345)
    # Measured: ours 0.323, numpy 0.3065 (z = 1.12).
    assert agree(r.probability_unstable, n, p_ref, 2000) < 4
    assert 0.2 < r.probability_unstable < 0.6
    # The summary against numpy on the samples.
    s = r.samples
    k = int(np.sum(~s["stable"]))
    assert r.probability_unstable == k / n and r.summary["n_unstable"] == k
    np.testing.assert_allclose(r.confidence_interval, wilson(k, n), rtol=1e-14)
    pc = r.summary["max_real_part"]
    np.testing.assert_allclose([pc["p5"], pc["p50"], pc["p95"]], np.percentile(s["max_real_part"], [5, 50, 95]), rtol=1e-14)
    assert np.array_equal(s["stable"], s["max_real_part"] < 0)
    assert np.isnan(s["reductions_db"]).all()  # reductions=False
    worst = int(np.argmax(s["max_real_part"]))
    assert r.worst["index"] == worst and r.worst["seed"] == s["seed"][worst]
    # The worst-case search starts from the worst sample, stays in the box and reproduces in numpy.
    wc = r.worst_case
    assert wc["max_real_part"] >= r.worst["max_real_part"]
    assert np.abs(wc["perturbation"]["frequency"]).max() <= 0.12
    assert rel(lp.alpha(lp.perturbed(wc["perturbation"])), wc["max_real_part"]) < 2e-11  # measured 1.9e-12


def test_monte_carlo_normal_damping_matches_numpy(thesis):
    # A truncated normal damping error on the fragile 5x loop.
    p, o = thesis["plant"], thesis["obs"]["modes6_5x"]
    lp = Loop(p, thesis["imsc"], o)
    n = 2000
    u = {"damping": {"distribution": "normal", "sigma": 0.3, "bound": 0.9}}
    r = ms.robustness(p, thesis["imsc"], o, uncertainty=u, n_samples=n, seed=3, reductions=False, worst_case=False)
    tn = st.truncnorm(-3.0, 3.0, scale=0.3)

    def draw(rng):
        z = zero_perturbation(lp)
        z["damping"] = tn.rvs(size=lp.m, random_state=rng)
        return z

    p_ref = numpy_mc(lp, draw, 2000, 54321)
    # Measured: ours 0.288, numpy 0.2755 (z = 0.88).
    assert agree(r.probability_unstable, n, p_ref, 2000) < 4
    assert 0.2 < r.probability_unstable < 0.6


def test_sampled_errors_follow_their_distributions(thesis):
    # The perturbations of 1000 samples: uniform on [-b, b], truncated normal, the delay uniform on [0, b];
    # independent across modes (correlation).
    p, o = thesis["plant"], thesis["obs"]["mode1_2x"]
    u = {
        "frequency": 0.05,
        "damping": {"distribution": "normal", "sigma": 0.1},  # bound 3 sigma
        "actuator_gain": {"distribution": "normal", "sigma": 0.1, "bound": 0.15},
        "delay_s": 1e-4,
    }
    r = ms.robustness(p, thesis["imsc"], o, uncertainty=u, n_samples=1000, seed=7, reductions=False, worst_case=False)
    per = [r.sample(int(s))["perturbation"] for s in r.samples["seed"]]
    f = np.array([x["frequency"] for x in per])
    dmp = np.array([x["damping"] for x in per])
    g = np.array([x["actuator_gain"] for x in per])[:, 0]
    tau = np.array([x["delay_s"] for x in per])
    assert np.array_equal(tau, r.samples["delay_s"])
    assert np.abs(f).max() <= 0.05 and np.abs(dmp).max() <= 0.3 and np.abs(g).max() <= 0.15
    assert (tau >= 0).all() and tau.max() <= 1e-4
    assert np.all(np.array([x["sensor_shape"] for x in per]) == 0)
    # Kolmogorov-Smirnov p-values (measured, seed 7): frequency >= 0.24 for every mode, damping >= 0.12,
    # gain 0.30, delay 0.41 (the seed fixes them: no flakiness).
    for k in range(6):
        assert st.kstest(f[:, k], st.uniform(-0.05, 0.1).cdf).pvalue > 1e-3
        assert st.kstest(dmp[:, k], st.truncnorm(-3, 3, scale=0.1).cdf).pvalue > 1e-3
    assert st.kstest(g, st.truncnorm(-1.5, 1.5, scale=0.1).cdf).pvalue > 1e-3
    assert st.kstest(tau, st.uniform(0, 1e-4).cdf).pvalue > 1e-3
    c = np.corrcoef(np.hstack([f, dmp]).T)
    assert np.abs(c - np.eye(12)).max() < 0.15  # measured 0.087 (1/sqrt(1000) = 0.032)


def test_delay_uncertainty(thesis):
    p, o = thesis["plant"], thesis["obs"]["mode1_2x"]
    lp = Loop(p, thesis["imsc"], o)
    dm, _ = siso_delay_margin(lp)
    # (a) Delay only: unstable exactly when the sampled delay reaches the nominal margin; P = 1 - dm / b.
    b, n = 7e-4, 1000
    r = ms.robustness(p, thesis["imsc"], o, uncertainty={"delay_s": b}, n_samples=n, seed=2, worst_case=False)
    s = r.samples
    assert np.array_equal(s["stable"], s["delay_s"] < dm)
    assert (s["max_real_part"] < 0).all()  # the delay-free loop is nominal
    p_ref = 1 - dm / b
    # Measured: 0.472 against 0.5006 (z = -1.81).
    assert abs(r.probability_unstable - p_ref) < 4 * np.sqrt(p_ref * (1 - p_ref) / n)
    assert np.isnan(s["reductions_db"][~s["stable"]]).all() and np.isfinite(s["reductions_db"][s["stable"]]).all()
    # (b) Frequency error and delay: each of 40 samples rebuilt (perturbation -> numpy loop, its own delay
    # margin by a sweep); stable iff the delay-free loop is stable and tau < its margin.
    u = {"frequency": 0.05, "delay_s": 6e-4}
    r = ms.robustness(p, thesis["imsc"], o, uncertainty=u, n_samples=40, seed=4, reductions=False, worst_case=False)
    n_unstable = 0
    for k in range(40):
        pert = r.sample(int(r.samples["seed"][k]))["perturbation"]
        prm = lp.perturbed(pert)
        a = lp.alpha(prm)
        assert rel(a, r.samples["max_real_part"][k]) < 2e-12  # measured 1.5e-13
        stable = a < 0 and pert["delay_s"] < siso_delay_margin(lp, prm, 4000)[0]
        assert stable == r.samples["stable"][k], k
        n_unstable += not stable
    assert 5 < n_unstable < 35  # measured 16: both outcomes are exercised


# ---------------------------------------------------------------- reductions


def band_peak(f, lo, hi, n=20001):
    w = np.linspace(lo, hi, n)
    v = f(w)
    k = np.argmax(v)
    res = so.minimize_scalar(
        lambda x: -f(np.array([x]))[0],
        bounds=(w[max(k - 1, 0)], w[min(k + 1, n - 1)]),
        method="bounded",
        options={"xatol": 1e-10 * w[k]},
    )
    return max(v[k], -res.fun)


def numpy_reductions(lp, prm, bw, modes, sensor, delay=0.0):
    """Open-loop / closed-loop peak of |H| from disturbance 0 to `sensor` in the band around each mode, closed
    loop on the output side: y = (I - G_yu e^{-jw tau} K_c)^-1 G_yw w."""
    a, b, c, d = lp.matrices(prm)
    om = prm[0]
    ns = c.shape[0]

    def gyw(w):
        return np.array([c @ np.linalg.solve(1j * x * np.eye(a.shape[0]) - a, bw) for x in w])

    def closed(w):
        out = []
        for x in w:
            g = np.linalg.solve(1j * x * np.eye(a.shape[0]) - a, np.hstack([b, bw]))
            gyu, gw = c @ g[:, : b.shape[1]] + d, c @ g[:, b.shape[1] :]
            kc = -lp.K @ np.linalg.solve(1j * x * np.eye(lp.ak.shape[0]) - lp.ak, lp.L) * np.exp(-1j * x * delay)
            out.append(np.linalg.solve(np.eye(ns) - gyu @ kc, gw))
        return np.array(out)

    ref = []
    for mode in modes:
        w0 = om[mode - 1]
        lo, hi = 0.9 * w0, 1.1 * w0
        for x in om:
            if x < w0:
                lo = max(lo, np.sqrt(x * w0))
            elif x > w0:
                hi = min(hi, np.sqrt(x * w0))
        po = band_peak(lambda w: np.abs(gyw(w)[:, sensor, 0]), lo, hi, 2001)
        pc = band_peak(lambda w: np.abs(closed(w)[:, sensor, 0]), lo, hi, 2001)
        ref.append(20 * np.log10(po / pc))
    return np.array(ref)


def test_reductions_match_numpy_frequency_responses(thesis, mimo):
    # Nominal (no uncertainty: every sample is the nominal structure), MIMO loop, sensor 1, modes 1-3.
    # Measured abs error (dB): 1.2e-12.
    plant = mimo["plant"]
    d, o = mimo["cases"]["clqr_lu6"]
    lp = Loop(plant, d, o)
    r = ms.robustness(plant, d, o, n_samples=2, seed=1, sensor=1, controlled=[1, 2, 3], worst_case=False)
    ref = numpy_reductions(lp, lp.params(), plant.B_w, [1, 2, 3], 1)
    assert r.controlled == [1, 2, 3]
    assert np.abs(r.samples["reductions_db"] - ref[None]).max() < 2e-11
    np.testing.assert_allclose(ref, (17.4512, 9.62987, 0.0086138), rtol=1e-4)
    # Perturbed, delayed thesis samples. Measured abs error <= 2.1e-14 dB.
    p, ob = thesis["plant"], thesis["obs"]["mode1_2x"]
    lp = Loop(p, thesis["imsc"], ob)
    u = {"frequency": 0.03, "delay_s": 1e-4}
    r = ms.robustness(p, thesis["imsc"], ob, uncertainty=u, n_samples=3, seed=9, worst_case=False)
    for k in range(3):
        assert r.samples["stable"][k]
        pert = r.sample(int(r.samples["seed"][k]))["perturbation"]
        ref = numpy_reductions(lp, lp.perturbed(pert), p.B_w, [1], 0, pert["delay_s"])
        assert abs(r.samples["reductions_db"][k, 0] - ref[0]) < 2e-11


# ---------------------------------------------------------------- 5. reproducibility


def test_every_sample_rebuilds_in_numpy():
    # Every kind of error on a 2-actuator loop with an acceleration sensor (the true D enters the observer):
    # each sample's largest real part from its perturbation, in numpy. Measured relative error 1.1e-11.
    beam = ms.fe_beam(n_elements=20, theory="timoshenko", n_modes=6, damping=0.01)
    q = [DISP, "acceleration"]
    plant = beam.state_space(
        actuators=[(5, "y"), (14, "y")], disturbances=[(6, "y")], sensors=[(7, "y", q[0]), (14, "y", q[1])]
    )
    d, o = ms.coupled_lqr(plant, [1, 2]), ms.luenberger(plant, [1, 2, 3, 4, 5, 6], factor=2.0)
    lp = Loop(plant, d, o, q)
    u = {"frequency": 0.05, "damping": 0.3, "actuator_shape": 0.1, "sensor_shape": 0.1}
    u.update(actuator_gain=0.2, sensor_gain=0.2)
    r = ms.robustness(plant, d, o, uncertainty=u, n_samples=300, seed=5, reductions=False, worst_case=False)
    assert 0.02 < r.probability_unstable < 0.5  # measured 0.077
    for k in range(300):
        pert = r.sample(int(r.samples["seed"][k]))["perturbation"]
        assert all(np.abs(pert[key]).max() <= b for key, b in u.items())
        a = lp.alpha(lp.perturbed(pert))
        assert abs(a - r.samples["max_real_part"][k]) <= 1e-10 * max(1.0, abs(a)), k


def test_worst_sample_is_reproducible_bit_for_bit(thesis):
    p, o = thesis["plant"], thesis["obs"]["modes6_2x"]
    r = ms.robustness(p, thesis["imsc"], o, uncertainty={"frequency": 0.1}, n_samples=500, seed=21, reductions=False)
    seed, idx = r.worst["seed"], r.worst["index"]
    assert r.samples["seed"][idx] == seed and r.samples["index"][idx] == idx
    a, b = r.sample(seed), r.sample(seed)
    assert np.array_equal(a["eigenvalues"], b["eigenvalues"]) and np.array_equal(a["A"], b["A"])
    assert a["perturbation"] == b["perturbation"] == r.worst["perturbation"]
    assert a["eigenvalues"].real.max() == r.samples["max_real_part"][idx] == r.worst["max_real_part"]
    # numpy's eigenvalues of the sample's matrix and of the loop rebuilt here from its perturbation.
    # Measured max |e - e_ref| / max |e|: 2.5e-15 and 2.1e-15.
    e = np.sort_complex(a["eigenvalues"])
    lp = Loop(p, thesis["imsc"], o)
    for m_ in (a["A"], lp.closed(lp.perturbed(a["perturbation"]))):
        e_ref = np.sort_complex(np.linalg.eigvals(m_))
        assert np.abs(e - e_ref).max() <= 1e-9 * np.abs(e).max()


def same_samples(a, b):
    return a.keys() == b.keys() and all(a[k].dtype == b[k].dtype and a[k].tobytes() == b[k].tobytes() for k in a)


def test_samples_do_not_depend_on_threads_chunks_or_repeats(thesis):
    p, o = thesis["plant"], thesis["obs"]["mode1_2x"]
    kw = dict(uncertainty={"frequency": 0.3, "damping": 0.2, "delay_s": 3e-4}, n_samples=120, seed=99, worst_case=False)
    ref = ms.robustness(p, thesis["imsc"], o, **kw)
    assert np.array_equal(ref.samples["index"], np.arange(120))
    assert 0 < ref.probability_unstable < 1  # measured 0.375: both kinds of sample (NaN reductions too)
    for extra in ({}, {"threads": 1}, {"threads": 2}, {"chunk_size": 7}, {"threads": 2, "chunk_size": 50}):
        r = ms.robustness(p, thesis["imsc"], o, **kw, **extra)
        assert same_samples(r.samples, ref.samples), extra
        assert r.summary == ref.summary and r.worst == ref.worst
    other = ms.robustness(p, thesis["imsc"], o, **{**kw, "seed": 100})
    assert not np.array_equal(other.samples["seed"], ref.samples["seed"])
    # A prefix of a run is the shorter run.
    short = ms.robustness(p, thesis["imsc"], o, **{**kw, "n_samples": 30})
    assert all(short.samples[k].tobytes() == ref.samples[k][:30].tobytes() for k in ref.samples)


# ---------------------------------------------------------------- 6. Dask


def test_dask_cluster_matches_local_run(thesis):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        if os.environ.get("MODALSPACE_REQUIRE_DASK"):
            raise
        pytest.skip("dask.distributed is not installed (set MODALSPACE_REQUIRE_DASK=1 to make this a failure)")
    p, o = thesis["plant"], thesis["obs"]["modes6_2x"]
    kw = dict(uncertainty={"frequency": 0.1, "damping": 0.2}, n_samples=200, seed=11, worst_case=False)
    local = ms.robustness(p, thesis["imsc"], o, **kw)
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            remote = ms.robustness(p, thesis["imsc"], o, client=client, **kw)
            chunked = ms.robustness(p, thesis["imsc"], o, client=client, chunk_size=33, **kw)
    assert same_samples(remote.samples, local.samples)
    assert same_samples(chunked.samples, local.samples)
    assert remote.summary == local.summary
    assert 0 < local.probability_unstable < 1  # measured 0.21


# ---------------------------------------------------------------- 7. errors


def test_errors(thesis):
    p, imsc, o = thesis["plant"], thesis["imsc"], thesis["obs"]["mode1_2x"]

    def run(**kw):
        return ms.robustness(p, imsc, kw.pop("observer", o), worst_case=False, reductions=False, **{"n_samples": 2, **kw})

    with pytest.raises(ms.InputError, match="frequence"):
        run(uncertainty={"frequence": 0.1})
    with pytest.raises(ms.InputError, match="damping"):
        run(uncertainty={"damping": 1.0})
    with pytest.raises(ms.InputError, match="actuator_gain"):
        run(uncertainty={"actuator_gain": 1.5})
    with pytest.raises(ms.InputError, match="sensor_shape"):
        run(uncertainty={"sensor_shape": {"distribution": "normal", "sigma": 0.4}})  # 3 sigma = 1.2
    with pytest.raises(ms.InputError, match="frequency"):
        run(uncertainty={"frequency": -0.1})
    with pytest.raises(ms.InputError, match="sigma"):
        run(uncertainty={"frequency": {"distribution": "normal"}})
    with pytest.raises(ms.InputError, match="foo"):
        run(uncertainty={"frequency": {"bound": 0.1, "foo": 1}})
    with pytest.raises(ms.InputError, match="n_samples"):
        run(n_samples=0)
    with pytest.raises(ms.InputError, match="n_samples"):
        run(n_samples=True)
    with pytest.raises(ms.InputError, match="seed"):
        run(seed=-1)
    with pytest.raises(ms.InputError, match="seed"):
        run(seed=2**64)
    with pytest.raises(ms.InputError, match="observer"):
        run(observer=ms.luenberger(p, [2, 3], factor=2.0))
    with pytest.raises(ms.InputError, match="shift_range"):
        run(shift_range=(1.0, 2.0))
    with pytest.raises(ms.InputError, match="controlled"):
        run(controlled=[9])
    for bad in (0, -5, 2.5, "10"):
        with pytest.raises(ms.InputError, match="chunk_size"):
            run(chunk_size=bad)
    for bad in (-1, 1.5, None):
        with pytest.raises(ms.InputError, match="threads"):
            run(threads=bad)
    assert issubclass(ms.InputError, ValueError)
    # Edges that work: the largest seed, a numpy integer count, a delay bound above 1 s (not relative).
    assert len(run(seed=2**64 - 1, n_samples=np.int64(3)).samples["index"]) == 3
    assert len(run(uncertainty={"delay_s": 1.5}).samples["delay_s"]) == 2


def test_residual_modes_join_the_structure(thesis):
    # Design on 3 modes; the structure has 6 (residual_modes): the loop is the numpy loop of the 6-mode plant with
    # the 3-mode observer. Measured relative error: max real part 3.1e-14, shift margins 9.3e-15, 3.9e-15.
    beam = thesis["beam"]
    p6 = thesis["plant"]
    p3 = beam.select_modes([1, 2, 3]).state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", DISP)])
    i3 = ms.imsc_pole_placement(p3, [1], damping=ZD)
    o3 = ms.luenberger(p3, [1, 2, 3], factor=2.0)
    r = ms.robustness(p3, i3, o3, uncertainty={"residual_modes": p6}, n_samples=1, reductions=False, worst_case=False)
    r3 = ms.robustness(p3, i3, o3, n_samples=1, reductions=False, worst_case=False)
    lp = Loop(p6, i3, o3)
    assert rel(r.margins["max_real_part"], lp.alpha()) < 1e-12
    ref = brute_shift(lp)
    for r_, g_ in zip(ref, r.margins["frequency_shift"]):
        assert (np.isnan(r_) and np.isnan(g_)) or rel(g_, r_) < 1e-6
    assert sorted(r.margins["per_mode_shift"]) == [1, 2, 3, 4, 5, 6] and sorted(r3.margins["per_mode_shift"]) == [1, 2, 3]


# ---------------------------------------------------------------- the sampled loop (runtime controller at Ts)


def sampled_numpy(plant, design, obs, ts):
    """The sampled loop built independently: the structure and the observer model discretised by
    scipy.linalg.expm of augmented matrices, the observer gain by scipy's place_poles at exp(s Ts) (one sensor:
    unique), the delay by the modified z-transform. Returns rho(tau)."""
    import scipy.linalg as sl
    import scipy.signal as ss

    a, b, c, d = plant.A, plant.B, plant.C, plant.D
    n, na = a.shape[0], b.shape[1]

    def gam(t):  # int_0^t e^(A s) ds B, from exp([[A, B], [0, 0]] t)
        e = sl.expm(np.block([[a, b], [np.zeros((na, n + na))]]) * t)
        return e[:n, :n], e[:n, n:]

    phi, _ = gam(ts)
    sub, _ = plant.split(obs.modes)
    no = sub.A.shape[0]
    e = sl.expm(np.block([[sub.A, sub.B], [np.zeros((na, no + na))]]) * ts)
    ad, bd = e[:no, :no], e[:no, no:]
    zp = np.exp(np.linalg.eigvals(sub.A - obs.L @ sub.C) * ts)
    ld = ss.place_poles(ad.T, sub.C.T, zp).gain_matrix.T
    k = widen(design, obs.modes)
    fa = ad - ld @ sub.C - (bd - ld @ sub.D) @ k

    def rho(tau):
        dd, f = int(np.floor(tau / ts)), tau / ts - np.floor(tau / ts)
        late_phi, g_new = gam((1 - f) * ts)
        _, g_early = gam(f * ts)
        g_old = late_phi @ g_early
        slots = dd + 1
        nz = n + no + slots * na
        z = np.zeros((nz, nz))
        u = lambda j: (slice(None), None) if j == 0 else slice(n + no + (j - 1) * na, n + no + j * na)

        def put(rows, j, m):  # rows += m u_(k-j), u_k = -K x_hat
            if j == 0:
                z[rows, n : n + no] -= m @ k
            else:
                z[rows, u(j)] += m

        z[:n, :n] = phi
        put(slice(0, n), dd, g_new)
        if f > 0:
            put(slice(0, n), dd + 1, g_old)
        xo = slice(n, n + no)
        z[xo, n : n + no] += fa
        z[xo, :n] += ld @ c
        put(xo, dd + 1 if f > 0 else dd, ld @ d)
        put(u(1), 0, np.eye(na))
        for j in range(1, dd + 1):
            z[u(j + 1), u(j)] = np.eye(na)
        return np.abs(np.linalg.eigvals(z)).max()

    return rho


class Scaled:
    """A modal plant's matrices with every natural frequency scaled by f (displacement sensors: B, C, D unchanged);
    split() is the nominal plant's (the controller stays as designed)."""

    def __init__(self, plant, f):
        a = plant.A.copy()
        m = a.shape[0] // 2
        a[m:, :m] *= f**2
        a[m:, m:] *= f
        self.A, self.B, self.C, self.D, self._plant = a, plant.B, plant.C, plant.D, plant

    def split(self, modes):
        return self._plant.split(modes)


@pytest.mark.parametrize("key", ["mode1_2x", "modes6_2x"])
def test_sampled_loop_matches_an_independent_numpy_loop(thesis, key):
    p, o, ts = thesis["plant"], thesis["obs"][key], 1e-4
    rho = sampled_numpy(p, thesis["imsc"], o, ts)
    r = ms.robustness(p, thesis["imsc"], o, uncertainty={"delay_s": 2.5e-3}, n_samples=40, seed=3,
                      reductions=False, worst_case=False, sample_time_s=ts)
    s = r.samples
    ref = np.array([rho(t) for t in s["delay_s"]])
    # Measured: 6.2e-13 (mode1_2x), 6.1e-12 (modes6_2x) relative.
    assert np.abs(s["spectral_radius"] / ref - 1).max() < 1e-10
    assert np.array_equal(s["stable"], s["spectral_radius"] < 1)
    m = r.margins["sampled"]
    assert m["sample_time_s"] == ts and m["stable"] and rel(m["spectral_radius"], rho(0.0)) < 1e-11
    # The delay margin: the first crossing of rho = 1 by a fine scan and bisection of the numpy loop.
    ts_grid = np.arange(0, 200 * ts, ts / 8)
    k = next(i for i, t in enumerate(ts_grid) if rho(t) >= 1)
    root = so.brentq(lambda t: rho(t) - 1, ts_grid[k - 1], ts_grid[k], xtol=1e-14)
    # Measured: 5.5e-12 (357.3 us; analog 349.6 us) and 4.9e-10 (53.2 us; analog 105.1 us).
    assert rel(m["delay_s"], root) < 1e-6
    # It sits near the analog loop's (the sampled loop adds about half a sample of hold).
    assert abs(m["delay_s"] - r.margins["delay_s"]) < 2 * ts
    # The sampled loop's frequency-shift margin: the numpy loop on the scaled structure straddles rho = 1 there.
    for edge in m["frequency_shift"]:
        if not np.isnan(edge):
            inside, outside = (edge * (1 + 1e-7), edge * (1 - 1e-7)) if edge < 1 else (edge * (1 - 1e-7), edge * (1 + 1e-7))
            assert sampled_numpy(Scaled(p, inside), thesis["imsc"], o, ts)(0.0) < 1
            assert sampled_numpy(Scaled(p, outside), thesis["imsc"], o, ts)(0.0) >= 1


def test_sampled_loop_needs_an_observer_and_survives_pickling(thesis):
    p, o = thesis["plant"], thesis["obs"]["mode1_2x"]
    with pytest.raises(ms.InputError, match="sample_time_s"):
        ms.robustness(p, thesis["imsc"], None, n_samples=2, sample_time_s=1e-4)
    with pytest.raises(ms.InputError, match="sample_time_s"):
        ms.robustness(p, thesis["imsc"], o, n_samples=2, sample_time_s=-1.0)
    import pickle

    prob = ms.RobustProblem(p, thesis["imsc"], o, uncertainty={"delay_s": 1e-3}, sample_time_s=1e-4)
    back = pickle.loads(pickle.dumps(prob))
    a, b = prob.samples(1, 0, 20), back.samples(1, 0, 20)
    assert a["spectral_radius"].tobytes() == b["spectral_radius"].tobytes()
    assert np.isnan(ms.RobustProblem(p, thesis["imsc"], o).samples(1, 0, 2)["spectral_radius"]).all()
    # The worst case's verdict is the sampled loop's, at the largest delay of the box.
    r = ms.robustness(p, thesis["imsc"], o, uncertainty={"frequency": 0.02, "delay_s": 2e-4}, n_samples=50,
                      reductions=False, sample_time_s=1e-4)
    wc = r.worst_case
    assert np.isfinite(wc["spectral_radius"]) and wc["stable"] == (wc["spectral_radius"] < 1)
    assert wc["perturbation"]["delay_s"] == 2e-4
    assert r.probability_unstable == np.mean(~r.samples["stable"])
