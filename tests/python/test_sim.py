"""lsim against scipy.signal.lsim (oracle) and the thesis 2.9 closed form (tests/fixtures/thesis-figures.md section 1)."""

import numpy as np
import pytest
import scipy.signal

import modalspace as ms


def beam_plant():
    beam = ms.simply_supported_beam(n_modes=5, damping=0.05)
    return beam, beam.state_space(actuators=[(7, "y")], sensors=[(11, "y", "displacement")])


def test_lsim_matches_scipy_lsim_on_the_thesis_beam():
    _, p = beam_plant()
    t = np.arange(0, 0.2, 1e-4)
    u = np.sin(2 * np.pi * 50 * t)
    _, y_ref, _ = scipy.signal.lsim((p.A, p.B, p.C, p.D), u, t)
    # Measured (relative to the peak): foh 8.1e-12, ode8 7.0e-14, rk4 2.7e-7,
    # ode5 3.2e-9. Bounds about 10x those (were 1e-9, 1e-9, -, 1e-7; rk4's
    # 1e-6 is within 4x already).
    for method, tol in [("foh", 1e-10), ("ode8", 1e-12), ("rk4", 1e-6), ("ode5", 3e-8)]:
        y, t_out, x = ms.lsim(p.A, p.B, p.C, p.D, u, t, method=method)
        # control.matlab.lsim's layout: one input and one output give a 1-D yout.
        assert y.shape == (len(t),) and x.shape == (len(t), 10) and np.array_equal(t_out, t)
        err = np.abs(y - y_ref).max() / np.abs(y_ref).max()
        assert err < tol, (method, err)


def test_lsim_sine_against_the_analytic_modal_solution():
    # Thesis 2.9: response from rest of each damped mode to F sin(W t), summed.
    beam, p = beam_plant()
    t = np.arange(0, 0.3, 1e-4)
    W = 2 * np.pi * 10.0
    u = np.sin(W * t)
    y_exact = np.zeros_like(t)
    for w, z, pa, ps in zip(beam.omega, beam.damping, beam.mode_shape(7, "y"), beam.mode_shape(11, "y")):
        # eta'' + 2 z w eta' + w^2 eta = pa sin(W t), eta(0) = eta'(0) = 0.
        a, b = np.linalg.solve([[w * w - W * W, -2 * z * w * W], [2 * z * w * W, w * w - W * W]], [pa, 0.0])
        wd = w * np.sqrt(1 - z * z)
        c1 = -b
        c2 = (z * w * c1 - a * W) / wd  # eta'(0) = a W - z w c1 + wd c2 = 0
        eta = a * np.sin(W * t) + b * np.cos(W * t) + np.exp(-z * w * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
        y_exact += ps * eta
    # lsim interpolates the sampled input linearly (scipy semantics): that
    # alone differs from the true sine by up to (W dt)^2 / 8 = 5e-6 relative.
    for method in ("ode8", "foh"):
        y, _, _ = ms.lsim(p.A, p.B, p.C, p.D, u, t, method=method)
        assert np.abs(y - y_exact).max() < 1e-5 * np.abs(y_exact).max()


def test_zoh_holds_each_sample():
    a, b, c, d = np.array([[-2.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]])
    t = np.linspace(0, 1, 11)
    u = (t >= 0.45).astype(float)
    y, _, _ = ms.lsim(a, b, c, d, u, t, method="zoh")
    _, yd, _ = scipy.signal.dlsim(scipy.signal.cont2discrete((a, b, c, d), 0.1, method="zoh"), u)
    np.testing.assert_allclose(y, yd[:, 0], rtol=1e-12, atol=1e-15)


def test_lsim_bad_input():
    a, b, c, d = np.eye(2) * -1, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match="method"):
        ms.lsim(a, b, c, d, np.zeros(5), t, method="ode6")
    with pytest.raises(ms.InputError, match="U"):
        ms.lsim(a, b, c, d, np.zeros(4), t)
    with pytest.raises(ms.InputError, match="equally spaced"):
        ms.lsim(a, b, c, d, np.zeros(5), [0, 0.1, 0.3, 0.4, 0.5])
    with pytest.raises(ms.InputError, match="NaN"):
        ms.lsim(a * np.nan, b, c, d, np.zeros(5), t)
