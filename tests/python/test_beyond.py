"""Placement, Butterworth prefilter design and constrained allocation from Python,
against scipy and closed forms."""

import itertools

import numpy as np
import pytest
import scipy.signal as sg

import modalspace as ms


def beam():
    return ms.simply_supported_beam()


def test_placement_score_vs_node_is_the_squared_mode_shape():
    out = ms.placement(beam(), [1], k=1, spillover_weight=0.0)
    x = (out["nodes"] - 1) * 0.05
    np.testing.assert_allclose(out["score"], np.sin(np.pi * x) ** 2, atol=1e-12)
    assert out["chosen_nodes"] == [11]
    assert out["upper_bound"] >= out["measure"] - 1e-9


def test_placement_never_picks_node_11_for_mode_2():
    for method in ["greedy", "relaxed"]:
        out = ms.placement(beam(), [1, 2], k=2, method=method)
        assert 11 not in out["chosen_nodes"]
        assert out["score"][list(out["nodes"]).index(11)] <= 0.0


def test_placement_errors_name_the_argument():
    with pytest.raises(ms.InputError, match="k"):
        ms.placement(beam(), [1], k=0)
    with pytest.raises(ms.InputError, match="role"):
        ms.placement(beam(), [1], role="motor")
    with pytest.raises(ms.InputError, match="spillover_weight"):
        ms.placement(beam(), [1], spillover_weight=-1.0)
    with pytest.raises(ValueError, match="candidates"):
        ms.placement(beam(), [1], candidates=[(1, "q")])


@pytest.mark.parametrize("order,fc,fs", [(2, 100.0, 1000.0), (4, 50.0, 2000.0), (8, 300.0, 10000.0)])
def test_butter_sos_matches_scipy(order, fc, fs):
    np.testing.assert_allclose(ms.butter_sos(order, fc, fs_hz=fs), sg.butter(order, fc, output="sos", fs=fs), rtol=1e-11, atol=1e-16)


def test_butter_sos_errors_name_the_argument():
    with pytest.raises(ms.InputError, match="order"):
        ms.butter_sos(3, 10.0, fs_hz=100.0)
    with pytest.raises(ms.InputError, match="fs_hz"):
        ms.butter_sos(2, 60.0, fs_hz=100.0)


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
    with pytest.raises(ms.InputError, match="method"):
        ms.allocate(b, f, 1.0, method="lp")


def thesis_plant():
    """Thesis 5.2.2.1: 6 modes, 1 % damping, disturbance node 6, sensor node 10, actuator node 11."""
    b = ms.simply_supported_beam(n_modes=6, damping=0.01)
    return b.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])


def test_force_limited_design_brackets_the_limit_with_the_public_simulator():
    # The found R, designed again and simulated by ms.simulate (an
    # independent path through the public API), peaks within the limit; a
    # design 1 % more aggressive (R 1 % smaller, beyond the 1e-3 bisection
    # tolerance) exceeds it.
    plant = thesis_plant()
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


def test_force_limited_design_errors_name_the_argument():
    plant = thesis_plant()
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
