"""simulate(solver="exact") on continuous loops (the eigenbasis path)
against Runge-Kutta runs of the same loop and against scipy.signal.lsim on
the closed loop assembled in numpy (test_simulate.numpy_closed_loop).

Thesis 5.2.2.1: 6 modes, mode 1 by IMSC pole placement, Luenberger observer
on mode 1 at 2x; the thesis chirp (2-100 Hz over 100 s) over its first 2 s.
"""

import numpy as np
import pytest
import scipy.signal

import modalspace as ms
from test_simulate import numpy_closed_loop


def chirp():
    return ms.Signal.chirp(2.0, 100.0, 100.0)


def err(a, ref):
    return np.abs(np.asarray(a) - ref).max() / np.abs(ref).max()


@pytest.mark.parametrize("with_observer", [True, False])
def test_exact_matches_ode8_and_beats_rk4(with_observer, thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    dt, n = 1e-4, 20000
    kw = dict(disturbances=[chirp()], controller=design, observer=obs if with_observer else None)
    ref = ms.simulate(plant, dt_s=dt / 2, n_steps=2 * n, decimation=2, solver="ode8", **kw)
    rk4 = ms.simulate(plant, dt_s=dt, n_steps=n, solver="rk4", **kw)
    r = ms.simulate(plant, dt_s=dt, n_steps=n, solver="exact", **kw)
    assert r.t.shape == (n,) and r.y.shape == (n, 1) and r.u.shape == (n, 1) and r.w.shape == (n, 1)
    assert r.x.shape == (n, 12) and r.x_hat.shape == ((n, 2) if with_observer else (n, 0))
    np.testing.assert_array_equal(r.t, ref.t)
    # Measured: y 3e-14, u 2.6e-13 (1.8e-12 without observer), x 2.6e-12, x_hat 2.6e-13, w 2e-14;
    # rk4 y 6.8e-8.
    for name, tol in [("y", 1e-11), ("u", 1e-11), ("x", 1e-10), ("w", 1e-10)]:
        assert err(getattr(r, name), getattr(ref, name)) < tol, name
    if with_observer:
        assert err(r.x_hat, ref.x_hat) < 1e-11
    assert err(r.y, ref.y) < 1e-3 * err(rk4.y, ref.y)


def test_exact_against_scipy_lsim_with_sampled_input_and_decimation(thesis_plant, thesis_design, thesis_observer):
    # A sampled (linearly interpolated) input is within the quadratic hold,
    # so "exact" and lsim's FOH solve the same problem; both exact up to rounding.
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    dt, n, dec = 1e-4, 10001, 4
    t = np.arange(n) * dt
    w = np.sin(2 * np.pi * (10 * t + 0.5 * (40 - 10) / 2.0 * t * t))
    a_cl, b_cl, c_cl, _ = numpy_closed_loop(plant, design, obs)
    _, y_ref, _ = scipy.signal.lsim((a_cl, b_cl, c_cl, np.zeros((1, 1))), w, t)
    r = ms.simulate(plant, dt_s=dt, n_steps=n, disturbances=w, controller=design, observer=obs,
                    solver="exact", decimation=dec, keep_states=False)
    assert r.x is None and r.y.shape == ((n + dec - 1) // dec, 1)
    np.testing.assert_allclose(r.t, t[::dec], rtol=0, atol=1e-12)
    assert err(r.y[:, 0], y_ref[::dec]) < 1e-11  # measured 1.6e-14


def test_exact_refuses_what_is_not_lti(thesis_beam, thesis_plant, thesis_design, thesis_observer):
    beam, plant, design, obs = thesis_beam, thesis_plant, thesis_design, thesis_observer
    base = dict(dt_s=1e-4, n_steps=10, controller=design, observer=obs, solver="exact")
    with pytest.raises(ms.InputError, match="actuator_noise_n"):
        ms.simulate(plant, actuator_noise_n=0.1, **base)
    with pytest.raises(ms.InputError, match="u_min_n"):
        ms.simulate(plant, u_max_n=1.0, **base)
    with pytest.raises(ms.InputError, match="outputs"):
        ms.simulate(plant, outputs=[(11, "y", "displacement")], model=beam, **base)
