"""RuntimeController: the firmware loop from Python.

Checks: stepping the object over the sensor record of a simulation gives the
simulator's forces bit for bit; a numpy reimplementation of the documented
predictor-form update gives them to 1e-12; Ad, Bd against scipy's matrix
exponential / cont2discrete; the discrete loop against a sampled-data
closed loop assembled in numpy.
"""

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

import modalspace as ms

ZD = 1 / np.sqrt(2)
TS = 1e-4


def numpy_predictor(ctrl, Y):
    """u = clip(-K x, lo, hi); e = y - Cd x - Dd u; x <- Ad x + Bd u + Ld e."""
    x = np.zeros(ctrl.n_states)
    out = []
    for y in Y:
        u = np.clip(-ctrl.K @ x, ctrl.u_min_n, ctrl.u_max_n)
        e = y - ctrl.Cd @ x - ctrl.Dd @ u
        x = ctrl.Ad @ x + ctrl.Bd @ u + ctrl.Ld @ e
        out.append(u)
    return np.array(out)


def test_python_stepping_reproduces_the_simulator_bit_for_bit(thesis_plant, thesis_design):
    plant, design = thesis_plant, thesis_design
    ctrl = ms.RuntimeController(plant, design, sample_time_s=TS, observer_factor=2.0)
    r = ms.simulate(
        plant, dt_s=TS, n_steps=30001, disturbances=[ms.Signal.chirp(10.0, 40.0, 3.0)], controller=ctrl, solver="exact"
    )
    # simulate ran a copy: the object is untouched.
    np.testing.assert_array_equal(ctrl.estimate, np.zeros(2))
    np.testing.assert_array_equal(ctrl.run(r.y), r.u)
    ctrl.reset()
    stepped = np.array([ctrl.step(y) for y in r.y[:500]])
    np.testing.assert_array_equal(stepped, r.u[:500])
    np.testing.assert_array_equal(r.x_hat[500], ctrl.estimate)
    ref = numpy_predictor(ctrl, r.y)
    assert np.abs(ref - r.u).max() <= 1e-12 * np.abs(r.u).max()


def test_matrices_against_scipy_discretisation(thesis_plant, thesis_design):
    plant, design = thesis_plant, thesis_design
    ctrl = ms.RuntimeController(plant, design, sample_time_s=TS, observer_factor=2.0)
    sub, _ = plant.split([1])
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((sub.A, sub.B, sub.C, sub.D), TS, method="zoh")
    np.testing.assert_allclose(ctrl.Ad, scipy.linalg.expm(sub.A * TS), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(ctrl.Ad, ad, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(ctrl.Bd, bd, rtol=1e-9, atol=1e-20)
    np.testing.assert_array_equal(ctrl.Cd, cd)
    np.testing.assert_array_equal(ctrl.K, design.K)
    # Ld places eig(Ad - Ld Cd) at exp(2 s Ts), s the plant's mode-1 poles.
    s = np.linalg.eigvals(sub.A) * 2.0
    z = np.sort_complex(np.exp(s * TS))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ctrl.Ad - ctrl.Ld @ ctrl.Cd)), z, rtol=1e-9)


def test_observer_poles_route(thesis_plant, thesis_design):
    plant, design = thesis_plant, thesis_design
    obs = ms.luenberger(plant, [1], factor=5.0)
    ctrl = ms.RuntimeController(plant, design, sample_time_s=TS, observer=obs)
    z = np.sort_complex(np.exp(obs.poles * TS))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ctrl.Ad - ctrl.Ld @ ctrl.Cd)), z, rtol=1e-9)
    explicit = ms.RuntimeController(plant, design, sample_time_s=TS, Ld=ctrl.Ld)
    np.testing.assert_array_equal(explicit.Ld, ctrl.Ld)


def test_discrete_loop_against_a_numpy_sampled_data_loop(thesis_plant, thesis_design):
    # Step disturbance (constant: hold and linear interpolation agree), controller every 2 steps.
    plant, design = thesis_plant, thesis_design
    dt = TS / 2
    ctrl = ms.RuntimeController(plant, design, sample_time_s=TS, observer_factor=3.0)
    n = 4001
    r = ms.simulate(plant, dt_s=dt, n_steps=n, disturbances=[ms.Signal.step(1.0)], controller=ctrl, solver="exact")
    a, b, bw, c = plant.A, plant.B, plant.B_w, plant.C
    nx = a.shape[0]
    big = np.zeros((nx + 2, nx + 2))
    big[:nx, :nx] = a * dt
    big[:nx, nx:] = np.hstack([b, bw]) * dt
    e = scipy.linalg.expm(big)
    phi, gu, gw = e[:nx, :nx], e[:nx, nx : nx + 1], e[:nx, nx + 1 :]
    x = np.zeros(nx)
    xh = np.zeros(2)
    u = np.zeros(1)
    ys = []
    y = np.zeros(1)
    for k in range(n):
        if k % 2 == 0:
            # The record holds the reading of the last controller sample.
            y = c @ x
            u = -ctrl.K @ xh
            xh = ctrl.Ad @ xh + ctrl.Bd @ u + ctrl.Ld @ (y - ctrl.Cd @ xh - ctrl.Dd @ u)
        ys.append(y)
        x = phi @ x + gu @ u + gw @ np.ones(1)
    ys = np.array(ys)
    assert np.abs(r.y - ys).max() < 1e-9 * np.abs(ys).max()


def test_force_limits_and_reset(thesis_plant, thesis_design):
    plant, design = thesis_plant, thesis_design
    ctrl = ms.RuntimeController(plant, design, sample_time_s=TS, observer_factor=2.0, u_max_n=0.05)
    np.testing.assert_array_equal(ctrl.u_min_n, [-0.05])
    r = ms.simulate(plant, dt_s=TS, n_steps=5000, disturbances=[ms.Signal.sine(23.09, 5.0)], controller=ctrl, solver="exact")
    assert np.abs(r.u).max() == 0.05
    # numpy sums in another order: the observer state drifts by rounding only.
    assert np.abs(numpy_predictor(ctrl, r.y) - r.u).max() <= 1e-11 * 0.05
    np.testing.assert_array_equal(ctrl.run(r.y), r.u)
    ctrl.set_estimate([1e-4, 0.0])
    assert ctrl.step([0.0])[0] != 0.0
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.estimate, [0.0, 0.0])
    d = ctrl.to_dict()
    assert d["sample_time_s"] == TS and d["modes"] == [1] and len(d["Ad"]) == 2


def test_runtime_bad_input(thesis_plant, thesis_design):
    plant, design = thesis_plant, thesis_design
    ctrl = ms.RuntimeController(plant, design, sample_time_s=TS)
    with pytest.raises(ms.InputError, match="y"):
        ctrl.step([0.0, 1.0])
    with pytest.raises(ms.InputError, match="y.*NaN"):
        ctrl.step([np.nan])
    with pytest.raises(ms.InputError, match="Y"):
        ctrl.run(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="Y"):
        ctrl.run(np.zeros(4))
    with pytest.raises(TypeError, match="y"):
        ctrl.step(["a"])
    with pytest.raises(ms.InputError, match="x_hat"):
        ctrl.set_estimate([1.0])
    with pytest.raises(TypeError, match="design"):
        ms.RuntimeController(plant, np.eye(2), sample_time_s=TS)
    with pytest.raises(ms.InputError, match="sample_time_s"):
        ms.RuntimeController(plant, design, sample_time_s=0.0)
    with pytest.raises(ms.InputError, match="give at most one"):
        ms.RuntimeController(plant, design, sample_time_s=TS, observer_factor=2.0, Ld=np.zeros((2, 1)))
    with pytest.raises(ms.InputError, match="Ld"):
        ms.RuntimeController(plant, design, sample_time_s=TS, Ld=np.zeros((3, 1)))
    with pytest.raises(ms.InputError, match="u_min_n"):
        ms.RuntimeController(plant, design, sample_time_s=TS, u_min_n=1.0, u_max_n=-1.0)
    with pytest.raises(ms.InputError, match="u_max_n"):
        ms.RuntimeController(plant, design, sample_time_s=TS, u_max_n=[1.0, 2.0])
    with pytest.raises(ms.InputError, match="dt_s"):
        ms.simulate(plant, dt_s=3e-5, n_steps=10, controller=ctrl, solver="exact")
    with pytest.raises(ms.InputError, match="observer"):
        ms.simulate(plant, dt_s=TS, n_steps=10, controller=ctrl, observer=ms.luenberger(plant, [1]))
