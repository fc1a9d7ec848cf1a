"""python-control's and SciPy's calling conventions (issue 17): system objects, scalars and
1-D arrays, integral action, lsim's layouts and initial time, place_poles, the error classes.
Oracles: python-control 0.10.2 and SciPy 1.17.1 (pinned in test.sh), closed forms."""

import numpy as np
import pytest
import scipy.signal

import control as ct
import control.matlab
import modalspace as ms
import modalspace.signal as ms_signal

A = np.array([[0.0, 1.0], [-4.0, -0.4]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])
D = np.array([[0.0]])


def systems():
    """The same system as python-control StateSpace, SciPy StateSpace, SciPy lti and ours."""
    beam = ms.simply_supported_beam(n_modes=1, damping=0.05)
    ours = beam.state_space(actuators=[(7, "y")], sensors=[(11, "y", "displacement")])
    a, b, c, d = ours.A, ours.B, ours.C, ours.D
    return (a, b, c, d), [ct.ss(a, b, c, d), scipy.signal.StateSpace(a, b, c, d), scipy.signal.lti(a, b, c, d), ours]


@pytest.mark.parametrize("which", range(4))
def test_lqr_lqe_gram_ctrb_obsv_take_every_system_object(which):
    (a, b, c, d), objs = systems()
    sys = objs[which]
    q, r = np.eye(2), 1e-2
    for got, want in zip(ms.lqr(sys, q, r), ms.lqr(a, b, q, [[r]])):
        np.testing.assert_array_equal(got, want)
    for got, want in zip(ms.lqe(sys, 1.0, 1e-4), ms.lqe(a, b, c, [[1.0]], [[1e-4]])):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(ms.gram(sys, "c"), ms.gram(a, b, "c"))
    np.testing.assert_array_equal(ms.gram(sys, "o"), ms.gram(a, c, "o"))
    np.testing.assert_array_equal(ms.ctrb(sys), ms.ctrb(a, b))
    np.testing.assert_array_equal(ms.obsv(sys), ms.obsv(a, c))


def test_lqr_of_a_system_matches_python_control():
    (a, b, c, d), (sys, *_) = systems()
    k, x, e = ms.lqr(sys, np.diag([10.0, 1.0]), 0.5)
    k_ref, x_ref, _ = ct.lqr(sys, np.diag([10.0, 1.0]), 0.5)
    # Relative to the largest entry; measured on K 4e-14 against python-control's SciPy backend,
    # 7e-12 against slycot (test.sh runs this file with slycot too): the beam mode is badly scaled.
    # E against eig(A - B K) (python-control with slycot returns E in single precision).
    e_ref = np.linalg.eigvals(a - b @ k)
    for got, want in [(k, k_ref), (x, x_ref), (np.sort_complex(e), np.sort_complex(e_ref))]:
        assert np.abs(got - want).max() <= 1e-10 * np.abs(want).max()


def test_lqr_integral_action_matches_python_control():
    ci = np.array([[1.0, 0.0]])
    q, r = np.diag([1.0, 0.1, 5.0]), np.array([[0.1]])
    k, x, _ = ms.lqr(A, B, q, r, integral_action=ci)
    k_ref, x_ref, _ = ct.lqr(A, B, q, r, integral_action=ci)
    assert k.shape == (1, 3)
    # Measured 1.3e-15 relative.
    np.testing.assert_allclose(k, k_ref, rtol=1e-11)
    np.testing.assert_allclose(x, x_ref, rtol=1e-11)
    with pytest.raises(TypeError, match="integral_action"):
        ms.lqr(A, B, q, r, integral_action="C")
    with pytest.raises(ValueError, match="integral_action"):
        ms.lqr(A, B, q, r, integral_action=np.eye(1, 3))


def test_discrete_systems_go_to_dlqr_and_dlqe():
    dsys = ct.ss(np.array([[0.9, 0.1], [0.0, 0.8]]), B, C, D, 0.1)
    # Measured 3.6e-15 (S, entries of order 1).
    for got, want in zip(ms.lqr(dsys, np.eye(2), 1.0), ct.dlqr(dsys, np.eye(2), 1.0)):
        np.testing.assert_allclose(np.sort_complex(np.ravel(got)), np.sort_complex(np.ravel(want)), rtol=1e-12, atol=1e-13)
    for got, want in zip(ms.lqe(dsys, 1.0, 0.1), ct.dlqe(dsys, 1.0, 0.1)):
        np.testing.assert_allclose(np.sort_complex(np.ravel(got)), np.sort_complex(np.ravel(want)), rtol=1e-12, atol=1e-13)
    with pytest.raises(ms.InputError, match="dsys"):
        ms.dlqr(ct.ss(A, B, C, D), np.eye(2), 1.0)


def test_ctrb_obsv_one_dimensional_b_and_c():
    a = np.array([[1.0, 2.0], [3.0, 4.0]])
    # python-control's own cases (statefbk_test testCtrbNdim1 / testObsvNdim1): closed forms.
    np.testing.assert_array_equal(ms.ctrb(a, [5.0, 7.0]), [[5.0, 19.0], [7.0, 43.0]])
    np.testing.assert_array_equal(ms.obsv(a, [5.0, 7.0]), [[5.0, 7.0], [26.0, 38.0]])
    np.testing.assert_array_equal(ms.ctrb(a, np.eye(2), t=1), np.eye(2))
    with pytest.raises(ValueError, match="B"):
        ms.ctrb(a, 1.0)
    with pytest.raises(ValueError, match="t"):
        ms.ctrb(a, [5.0, 7.0], t=3)


def test_transfer_functions_are_refused_by_the_designs_and_realized_by_lsim():
    g = ct.tf([1.0], [1.0, 0.4, 4.0])
    with pytest.raises(TypeError, match="sys"):
        ms.lqr(g, np.eye(2), 1.0)
    with pytest.raises(TypeError, match="sys"):
        ms.gram(g, "c")
    t = np.linspace(0, 5, 501)
    y, _, _ = ms.lsim(g, np.ones_like(t), t)
    # Step response of 1/(s^2 + 0.4 s + 4) by python-control; measured 1.7e-15 (both exact).
    _, y_ref = ct.forced_response(g, t, np.ones_like(t))
    np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-10)


def test_lsim_layout_and_initial_time_against_python_control():
    sys = ct.ss(A, B, C, D)
    t = np.linspace(1.0, 6.0, 201)  # a nonzero initial time: X0 is the state at T[0]
    u = np.sin(2 * t)
    yout, t_out, xout = ms.lsim(sys, u, t, [1.0, 0.0])
    yref, tref, xref = ct.matlab.lsim(sys, u, t, [1.0, 0.0])
    assert yout.shape == (201,) and xout.shape == (201, 2)
    np.testing.assert_array_equal(t_out, tref)
    # foh is exact for the interpolated input, as python-control's; measured 1e-14 (x).
    np.testing.assert_allclose(yout, yref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(xout, xref, rtol=0, atol=1e-12)
    # The matrix form, a scalar input (held) and a scalar X0 (every state).
    y2, _, _ = ms.lsim(A, B, C, D, 1.0, t, X0=0.5)
    y2_ref, _, _ = ct.matlab.lsim(sys, np.ones_like(t), t, [0.5, 0.5])
    np.testing.assert_allclose(y2, y2_ref, rtol=0, atol=1e-12)


def test_signal_lsim_takes_x0_at_t_zero_as_scipy():
    sys = scipy.signal.lti(A, B, C, D)
    t = np.linspace(1.0, 6.0, 201)
    u = np.sin(2 * t)
    got = ms_signal.lsim(sys, u, t, X0=[1.0, 0.0])
    want = scipy.signal.lsim(sys, u, t, X0=[1.0, 0.0])
    # SciPy carries X0 from t = 0 to T[0] by expm, ours by the exact free response; measured 1.2e-14.
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)
    # python-control's convention differs exactly by that free response.
    y_pc, _, _ = ms.lsim(sys, u, t, [1.0, 0.0])
    assert np.abs(y_pc - got[1]).max() > 0.1
    with pytest.raises(ValueError, match="T"):
        ms_signal.lsim(sys, u, -t)


def test_place_poles_matches_scipy():
    a = np.array([[1.380, -0.2077, 6.715, -5.676], [-0.5814, -4.290, 0, 0.6750],
                  [1.067, 4.273, -6.654, 5.893], [0.0480, 4.273, 1.343, -2.104]])
    b = np.array([[0, 5.679], [1.136, 1.136], [0, 0], [-3.146, 0]])
    p = np.array([-0.5 + 1j, -0.5 - 1j, -5.0566, -8.6659])
    res = ms_signal.place_poles(a, b, p)
    ref = scipy.signal.place_poles(a, b, p)
    np.testing.assert_allclose(np.sort_complex(res.computed_poles), np.sort_complex(ref.computed_poles), rtol=1e-8)
    # Measured 1e-15 relative (SciPy's own test asks 1e-8).
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(a - b @ res.gain_matrix)), np.sort_complex(p), rtol=1e-8)
    # X: unit eigenvectors of A - B K, column i for computed_poles[i].
    closed = a - b @ res.gain_matrix
    np.testing.assert_allclose(closed @ res.X, res.X * res.computed_poles, atol=1e-13)  # measured 8e-15
    assert 1 <= res.nb_iter <= 30 and 0 <= res.rtol <= 1e-3
    with pytest.warns(UserWarning, match="Convergence was not reached"):
        r = ms_signal.place_poles(a, b, [-1, -2, -3, -4], rtol=1e-16, maxiter=2)
    assert r.nb_iter == 2
    single = ms_signal.place_poles(a, b[:, :1], [-1, -2, -3, -4])
    assert single.nb_iter == 0 and single.rtol == 0
    for kw in [dict(method="foo"), dict(rtol=42), dict(maxiter=0)]:
        with pytest.raises(ValueError):
            ms_signal.place_poles(a, b, p, **kw)


def test_no_stabilising_solution_is_a_numpy_linalg_error():
    # (A, B) not stabilisable: an unstable mode no input reaches.
    a, b = np.diag([1.0, -1.0]), np.array([[0.0], [1.0]])
    for catch in (np.linalg.LinAlgError, ms.ComputationError, ms.LinAlgError):
        with pytest.raises(catch):
            ms.lqr(a, b, np.eye(2), 1.0)
    with pytest.raises(ValueError, match="RN"):
        ms.lqe(A, B, C, 1.0, -1.0)
    with pytest.raises(TypeError, match="Q"):
        ms.lqr(A, B, "Q", 1.0)


def test_frf_takes_a_python_control_system():
    (a, b, c, d), (sys, sp, _, _) = systems()
    f = np.linspace(1, 50, 7)
    want = ms.frf((a, b, c, d), f).response
    for s in (sys, sp):
        np.testing.assert_array_equal(ms.frf(s, f).response, want)
    # And the oracle: python-control's frequency response; measured 2.6e-15 relative.
    ref = ct.frequency_response(sys, 2 * np.pi * f).complex
    np.testing.assert_allclose(want[:, 0, 0], np.ravel(ref), rtol=1e-10)
