"""Placement, Butterworth prefilter design and constrained allocation from Python,
against scipy and closed forms."""

import itertools

import numpy as np
import pytest
import scipy.signal as sg

import modalspace as ms


def test_placement_score_vs_node_is_the_squared_mode_shape(thesis_beam):
    out = ms.placement(thesis_beam, [1], k=1, spillover_weight=0.0)
    x = (out["nodes"] - 1) * 0.05
    np.testing.assert_allclose(out["score"], np.sin(np.pi * x) ** 2, atol=1e-12)
    assert out["chosen_nodes"] == [11]
    assert out["upper_bound"] >= out["measure"] - 1e-9


def test_placement_never_picks_node_11_for_mode_2(thesis_beam):
    for method in ["greedy", "relaxed"]:
        out = ms.placement(thesis_beam, [1, 2], k=2, method=method)
        assert 11 not in out["chosen_nodes"]
        assert out["score"][list(out["nodes"]).index(11)] <= 0.0


def test_placement_errors_name_the_argument(thesis_beam):
    with pytest.raises(ms.InputError, match="k"):
        ms.placement(thesis_beam, [1], k=0)
    with pytest.raises(ms.InputError, match="role"):
        ms.placement(thesis_beam, [1], role="motor")
    with pytest.raises(ms.InputError, match="spillover_weight"):
        ms.placement(thesis_beam, [1], spillover_weight=-1.0)
    with pytest.raises(ValueError, match="candidates"):
        ms.placement(thesis_beam, [1], candidates=[(1, "q")])


@pytest.mark.parametrize("order,fc,fs", [(2, 100.0, 1000.0), (4, 50.0, 2000.0), (8, 300.0, 10000.0)])
def test_butter_sos_matches_scipy(order, fc, fs):
    np.testing.assert_allclose(ms.butter_sos(order, fc, fs_hz=fs), sg.butter(order, fc, output="sos", fs=fs), rtol=1e-11, atol=1e-16)


def response(sos, fs, freqs):
    return sg.sosfreqz(sos, worN=freqs, fs=fs)[1]


BUTTER_CASES = [
    (1, 100.0, "lowpass", 1000.0),
    (3, 100.0, "lowpass", 1000.0),
    (5, 37.0, "lowpass", 400.0),
    (7, 300.0, "lowpass", 10000.0),
    (1, (50.0, 150.0), "bandpass", 1000.0),
    (2, (50.0, 150.0), "bandpass", 1000.0),
    (3, (50.0, 150.0), "bandpass", 1000.0),
    (4, (20.0, 60.0), "bandpass", 2000.0),
    (5, (2.0, 450.0), "bandpass", 1000.0),
    (6, (80.0, 90.0), "bandpass", 1000.0),
]


@pytest.mark.parametrize("order,cutoff,btype,fs", BUTTER_CASES)
def test_butter_sos_response_and_poles_match_scipy(order, cutoff, btype, fs):
    got = ms.butter_sos(order, cutoff, fs_hz=fs, btype=btype)
    want = sg.butter(order, cutoff, btype=btype, output="sos", fs=fs)
    assert got.shape == want.shape
    # Complex response on a grid up to Nyquist, relative to the passband gain 1.
    f = np.linspace(0.0, 0.5 * fs, 2001)
    h, h0 = response(got, fs, f), response(want, fs, f)
    err = np.abs(h - h0) / np.maximum(np.abs(h0), 1e-3)
    assert err.max() < 1e-10, err.max()
    # Same poles (and zeros), same gain.
    zg, pg, kg = sg.sos2zpk(got)
    zw, pw, kw = sg.sos2zpk(want)
    key = lambda v: (np.round(v.real, 9), np.round(v.imag, 9))
    np.testing.assert_allclose(sorted(pg, key=key), sorted(pw, key=key), rtol=0, atol=1e-10)
    assert abs(kg - kw) <= 1e-10 * abs(kw)
    # -3 dB at every edge.
    edges = np.atleast_1d(cutoff)
    np.testing.assert_allclose(np.abs(response(got, fs, edges)), np.sqrt(0.5), rtol=1e-12)


@pytest.mark.parametrize("order,fc,fs", [(3, 100.0, 1000.0), (5, 37.0, 400.0)])
def test_butter_sos_odd_lowpass_has_one_first_order_row(order, fc, fs):
    got = ms.butter_sos(order, fc, fs_hz=fs)
    assert got[0, 2] == 0.0 and got[0, 5] == 0.0
    np.testing.assert_allclose(got[0, :2] / got[0, 0], [1.0, 1.0])
    # Its pole is scipy's real pole.
    real = [p.real for p in sg.butter(order, fc, output="zpk", fs=fs)[1] if abs(p.imag) < 1e-12]
    np.testing.assert_allclose(-got[0, 4], real[0], rtol=1e-12)
    # Denominators row by row as scipy's (same section order).
    np.testing.assert_allclose(got[:, 3:], sg.butter(order, fc, output="sos", fs=fs)[:, 3:], rtol=1e-10, atol=1e-14)


def test_butter_sos_errors_name_the_argument():
    with pytest.raises(ms.InputError, match="order"):
        ms.butter_sos(0, 10.0, fs_hz=100.0)
    with pytest.raises(ms.InputError, match="cutoff_hz.*Nyquist"):
        ms.butter_sos(2, 60.0, fs_hz=100.0)
    with pytest.raises(ms.InputError, match="cutoff_hz.*Nyquist"):
        ms.butter_sos(2, (10.0, 50.0), fs_hz=100.0, btype="bandpass")
    with pytest.raises(ms.InputError, match="cutoff_hz.*low_hz < high_hz"):
        ms.butter_sos(2, (30.0, 20.0), fs_hz=100.0, btype="bandpass")
    with pytest.raises(ms.InputError, match="cutoff_hz"):
        ms.butter_sos(2, float("nan"), fs_hz=100.0)
    with pytest.raises(ms.InputError, match="fs_hz"):
        ms.butter_sos(2, 10.0, fs_hz=float("nan"))
    with pytest.raises(ms.InputError, match="cutoff_hz.*pair"):
        ms.butter_sos(2, 10.0, fs_hz=100.0, btype="bandpass")
    with pytest.raises(ms.InputError, match="btype"):
        ms.butter_sos(2, 10.0, fs_hz=100.0, btype="highpass")


def brute_force(b, f, lim):
    """Exhaustive active set of the box-constrained least squares."""
    n = b.shape[1]
    best = (None, np.inf)
    for states in itertools.product([-1, 0, 1], repeat=n):
        x = np.array([s * l for s, l in zip(states, lim)], dtype=float)
        free = [j for j in range(n) if states[j] == 0]
        if free:
            fixed = [j for j in range(n) if states[j] != 0]
            r = f - b[:, fixed] @ x[fixed]
            x[free] = np.linalg.lstsq(b[:, free], r, rcond=None)[0]
            if np.any(np.abs(x[free]) > lim[free] * (1 + 1e-12)):
                continue
        o = np.sum((b @ x - f) ** 2)
        if o < best[1]:
            best = (x, o)
    return best


def test_allocate_matches_brute_force_and_pinv():
    rng = np.random.default_rng(3)
    for _ in range(10):
        b = rng.uniform(-1, 1, (4, 3))
        f = rng.uniform(-3, 3, 4)
        lim = rng.uniform(0.2, 1.2, 3)
        x = ms.allocate(b, f, lim)
        x_ref, o_ref = brute_force(b, f, lim)
        assert np.all(np.abs(x) <= lim)
        assert np.sum((b @ x - f) ** 2) <= o_ref + 1e-7 * (1 + o_ref)
        np.testing.assert_allclose(x, x_ref, atol=1e-4)
    b = rng.uniform(-1, 1, (3, 2))
    f = rng.uniform(-1, 1, 3)
    np.testing.assert_allclose(ms.allocate(b, f, 1e6), np.linalg.pinv(b) @ f, rtol=1e-5)
    np.testing.assert_allclose(ms.allocate(b, f, 1e6, method="saturation"), np.linalg.pinv(b) @ f, rtol=1e-12)
    with pytest.raises(ms.InputError, match="F_max"):
        ms.allocate(b, f, [-1.0])
    # The CLI's name "saturate" is accepted beside "saturation".
    np.testing.assert_array_equal(ms.allocate(b, f, 0.1, method="saturate"), ms.allocate(b, f, 0.1, method="saturation"))
    with pytest.raises(ms.InputError, match='`method`: unknown "lp", expected "saturate" or "qp"'):
        ms.allocate(b, f, 1.0, method="lp")


def test_force_limited_design_brackets_the_limit_with_the_public_simulator(thesis_plant):
    # The found R, designed again and simulated by ms.simulate (an
    # independent path through the public API), peaks within the limit; a
    # design 1 % more aggressive (R 1 % smaller, beyond the 1e-3 bisection
    # tolerance) exceeds it.
    plant = thesis_plant
    limit, dt, dur = 0.6, 2e-4, 0.6
    step = [ms.Signal.step(1.0)]
    out = ms.force_limited_design(plant, [1], limit, disturbances=step, dt_s=dt, duration_s=dur, r_range=(1e-8, 1.0))
    r = out["parameter"]
    assert out["peak_force_n"] <= limit
    assert out["max_real_part"] < 0.0
    design = ms.imsc_optimal(plant, [1], R=r)
    np.testing.assert_allclose(out["K"], design.K, rtol=1e-12)

    def peak(R):
        res = ms.simulate(plant, dt_s=dt, duration_s=dur, disturbances=step,
                          controller=ms.imsc_optimal(plant, [1], R=R), solver="rk4")
        return np.abs(res.u).max()

    assert peak(r) == pytest.approx(out["peak_force_n"], rel=1e-9)
    assert peak(r) <= limit
    assert peak(r * 0.99) > limit


def test_force_limited_design_errors_name_the_argument(thesis_plant):
    plant = thesis_plant
    step = [ms.Signal.step(1.0)]
    kw = dict(disturbances=step, dt_s=2e-4, duration_s=0.2)
    with pytest.raises(ms.InputError, match="family"):
        ms.force_limited_design(plant, [1], 0.6, family="pid", **kw)
    with pytest.raises(ms.InputError, match="r_range"):
        ms.force_limited_design(plant, [1], 0.6, r_range=(1.0, 1e-3), **kw)
    with pytest.raises(ms.InputError, match="limit_n"):
        ms.force_limited_design(plant, [1], float("nan"), **kw)
    # Even R = 1 (the least aggressive end) pushes more than 1 uN: infeasible.
    with pytest.raises(ms.InputError, match="limit_n"):
        ms.force_limited_design(plant, [1], 1e-6, r_range=(1e-6, 1.0), **kw)
    with pytest.raises(ms.InputError, match="dt_s"):
        ms.force_limited_design(plant, [1], 0.6, disturbances=step, dt_s=-1.0, duration_s=0.2)


def spillover_case(plant):
    """Thesis 5.2.2.1 (the `thesis_plant` fixture) with the observer on mode 1 only at 5x: observation spillover."""
    design = ms.imsc_pole_placement(plant, [1], damping=1 / np.sqrt(2))
    obs = ms.luenberger(plant, [1], factor=5.0)
    return plant, design, obs


def numpy_filtered_loop(plant, K, L, filt):
    """x' = A x - B K xh; xf' = Af xf + Bf (C x - D K xh); xh' = (Ao - Bo K - L Co + L Do K) xh + L (Cf xf + Df y)."""
    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    af, bf, cf, df = filt
    n, nf = A.shape[0], af.shape[0]
    idx = [0, n // 2]  # mode 1: [eta_1, eta_1_dot]
    Ao, Bo, Co = A[np.ix_(idx, idx)], B[idx], C[:, idx]
    y_x, y_h = C, -D @ K  # y = C x - D K xh (one sensor)
    top = np.hstack([A, np.zeros((n, nf)), -B @ K])
    mid = np.hstack([bf @ y_x, af, bf @ y_h])
    bot = np.hstack([L @ (df * y_x), L @ cf, Ao - Bo @ K - L @ Co + L @ D @ K + L @ (df * y_h)])
    return np.vstack([top, mid, bot])


@pytest.mark.parametrize(
    "order,cutoff,btype", [(2, 50.0, "lowpass"), (3, 40.0, "lowpass"), (1, (20.0, 200.0), "bandpass"), (2, (10.0, 120.0), "bandpass")]
)
def test_closed_loop_filtered_matches_a_numpy_assembly_with_scipy_analog_butter(order, cutoff, btype, thesis_plant):
    plant, design, obs = spillover_case(thesis_plant)
    wn = 2 * np.pi * np.atleast_1d(cutoff)
    filt = sg.tf2ss(*sg.butter(order, wn if btype == "bandpass" else wn[0], btype=btype, analog=True))
    want = np.linalg.eigvals(numpy_filtered_loop(plant, design.K, obs.L, filt))
    cl = ms.closed_loop_filtered(plant, [1], design.K, obs.L, order=order, cutoff_hz=cutoff, btype=btype)
    got = cl.eigenvalues
    assert len(got) == len(want)
    key = lambda z: (round(z.real, 6), round(z.imag, 6))
    err = np.abs(np.array(sorted(got, key=key)) - np.array(sorted(want, key=key))).max()
    assert err < 1e-7 * np.abs(want).max(), err
    assert abs(cl.max_real_part - want.real.max()) < 1e-7 * np.abs(want).max()


def test_prefilter_removes_the_observation_spillover_instability(thesis_plant, thesis_beam):
    plant, design, obs = spillover_case(thesis_plant)
    before = ms.closed_loop(plant, [1], design.K, obs.L).max_real_part
    after = ms.closed_loop_filtered(plant, [1], design.K, obs.L, order=2, cutoff_hz=50.0).max_real_part
    # The core test's figures: +23.81 1/s; with the filter the slowest pole
    # is the untouched mode 2 (node 11 is a node of it), -zeta_2 omega_2.
    beam = thesis_beam
    mode2 = -0.01 * 2 * np.pi * beam.frequencies_hz[1]
    assert abs(before - 23.81) < 0.01, before
    assert abs(after - mode2) < 1e-6 * abs(mode2), (after, mode2)
    with pytest.raises(ms.InputError, match="cutoff_hz"):
        ms.closed_loop_filtered(plant, [1], design.K, obs.L, order=2, cutoff_hz=(50.0, 20.0), btype="bandpass")
    with pytest.raises(ms.InputError, match="order"):
        ms.closed_loop_filtered(plant, [1], design.K, obs.L, order=0, cutoff_hz=50.0)


def test_simulate_with_a_digital_prefilter_on_the_runtime_controller(thesis_plant):
    plant, design, _ = spillover_case(thesis_plant)
    ts = 1e-4
    ctrl = ms.RuntimeController(plant, design, sample_time_s=ts, observer_factor=5.0)
    x0 = np.zeros(12)
    x0[0] = 1e-4
    run = lambda **kw: ms.simulate(plant, dt_s=ts, n_steps=10000, controller=ctrl, solver="exact", x0=x0, **kw)
    sos = ms.butter_sos(2, 50.0, fs_hz=1 / ts)
    plain, filtered = run(), run(prefilter=sos)
    # An identity section changes nothing, bit for bit.
    np.testing.assert_array_equal(run(prefilter=[[1.0, 0, 0, 1.0, 0, 0]]).u, plain.u)
    # The controller saw scipy's sosfilt of the sensor record.
    ctrl.reset()
    want = ctrl.run(sg.sosfilt(sos, filtered.y, axis=0))
    assert np.abs(want - filtered.u).max() <= 1e-9 * np.abs(filtered.u).max()
    # Unfiltered: observation spillover diverges; filtered: decays.
    y0 = abs(plain.y[0, 0])
    late = lambda r: np.abs(r.y[9000:, 0]).max()
    assert late(plain) > 1e3 * y0, late(plain)
    assert late(filtered) < 1e-2 * y0, late(filtered)
    with pytest.raises(ms.InputError, match="prefilter"):
        run(prefilter=np.ones((2, 5)))
    with pytest.raises(ms.InputError, match="prefilter"):
        ms.simulate(plant, dt_s=ts, n_steps=10, controller=design, prefilter=sos)
