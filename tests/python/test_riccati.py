"""Riccati solvers and gains against SciPy and python-control (oracles).

At least 50 random stabilisable systems each, and the lightly damped modal
systems of the design issue (zeta 0.001-0.05, w_r = w_1 r^2).
"""

import control
import numpy as np
import pytest
import scipy.linalg

import modalspace as ms


def random_care(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 9)), int(rng.integers(1, 4))
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, m))
    c = rng.normal(size=(n, n))
    q = c @ c.T + 1e-3 * np.eye(n)
    r = np.eye(m) * rng.uniform(0.1, 10)
    return a, b, q, r


def modal_system(n_modes, seed=0, n_inputs=2):
    rng = np.random.default_rng(seed)
    r = np.arange(1, n_modes + 1)
    w = 2 * np.pi * 5.0 * r**2
    z = rng.uniform(0.001, 0.05, n_modes)
    a = np.block([[np.zeros((n_modes, n_modes)), np.eye(n_modes)], [-np.diag(w**2), -np.diag(2 * z * w)]])
    b = np.vstack([np.zeros((n_modes, n_inputs)), rng.normal(size=(n_modes, n_inputs))])
    q = 0.5 * np.diag(np.concatenate([w**2, np.ones(n_modes)]))
    return a, b, q, np.eye(n_inputs) * 1e-3


def care_residual(a, b, q, r, x):
    res = a.T @ x + x @ a - x @ b @ np.linalg.solve(r, b.T @ x) + q
    return np.linalg.norm(res) / (np.linalg.norm(q) + 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(x @ b @ np.linalg.solve(r, b.T @ x)))


@pytest.mark.parametrize("seed", range(50))
def test_care_matches_scipy_on_random_systems(seed):
    a, b, q, r = random_care(seed)
    x, _, _ = ms.care(a, b, q, r)
    ref = scipy.linalg.solve_continuous_are(a, b, q, r)
    assert care_residual(a, b, q, r, x) < 1e-12
    np.testing.assert_allclose(x, ref, rtol=1e-6, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("seed", range(50))
def test_lqr_matches_python_control(seed):
    a, b, q, r = random_care(1000 + seed)
    k, x, e = ms.lqr(a, b, q, r)
    kr, xr, er = control.lqr(a, b, q, r)
    np.testing.assert_allclose(k, kr, rtol=1e-6, atol=1e-9 * np.abs(kr).max())
    np.testing.assert_allclose(np.sort_complex(e), np.sort_complex(er), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("seed", range(50))
def test_lqe_matches_python_control(seed):
    rng = np.random.default_rng(2000 + seed)
    n, p, g_cols = int(rng.integers(2, 8)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    a = rng.normal(size=(n, n))
    g = rng.normal(size=(n, g_cols))
    c = rng.normal(size=(p, n))
    qn = np.eye(g_cols) * rng.uniform(0.5, 2)
    rn = np.eye(p) * rng.uniform(0.1, 1)
    # python-control demands exact symmetry of G QN G', which round-off in
    # its own product breaks: give both solvers the symmetrised weight.
    w = g @ qn @ g.T + 1e-3 * np.eye(n)
    w = (w + w.T) / 2
    lr, pr, er = control.lqe(a, np.eye(n), c, w, rn)
    l, p_, e = ms.lqe(a, np.eye(n), c, w, rn)
    # And with G itself, against the same weight.
    l_g, _, _ = ms.lqe(a, g, c, qn, rn)
    lr_g, _, _ = control.lqe(a, np.eye(n), c, (g @ qn @ g.T + (g @ qn @ g.T).T) / 2, rn)
    np.testing.assert_allclose(l_g, lr_g, rtol=1e-6, atol=1e-9 * np.abs(lr_g).max())
    np.testing.assert_allclose(l, lr, rtol=1e-6, atol=1e-9 * np.abs(lr).max())
    np.testing.assert_allclose(p_, pr, rtol=1e-6, atol=1e-9 * np.abs(pr).max())


@pytest.mark.parametrize("seed", range(20))
def test_dare_dlqr_dlqe_match_scipy_and_control(seed):
    rng = np.random.default_rng(3000 + seed)
    n, m = int(rng.integers(2, 7)), int(rng.integers(1, 3))
    a = rng.normal(size=(n, n)) / 1.5
    b = rng.normal(size=(n, m))
    q = np.eye(n)
    r = np.eye(m)
    x, _, _ = ms.dare(a, b, q, r)
    np.testing.assert_allclose(x, scipy.linalg.solve_discrete_are(a, b, q, r), rtol=1e-7, atol=1e-10)
    k, _, _ = ms.dlqr(a, b, q, r)
    np.testing.assert_allclose(k, control.dlqr(a, b, q, r)[0], rtol=1e-7, atol=1e-10)
    c = rng.normal(size=(1, n))
    l, _, _ = ms.dlqe(a, np.eye(n), c, np.eye(n), np.eye(1))
    np.testing.assert_allclose(l, control.dlqe(a, np.eye(n), c, np.eye(n), np.eye(1))[0], rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize("n_modes", [5, 10, 50, 100])
def test_care_on_lightly_damped_modal_systems(n_modes):
    a, b, q, r = modal_system(n_modes)
    x, _, _ = ms.care(a, b, q, r)
    assert care_residual(a, b, q, r, x) < 1e-13
    k, _, e = ms.lqr(a, b, q, r)
    assert e.real.max() < 0
    if n_modes <= 10:
        ref = scipy.linalg.solve_continuous_are(a, b, q, r)
        np.testing.assert_allclose(x, ref, rtol=1e-5, atol=1e-8 * np.abs(ref).max())


def test_no_stabilising_solution_is_an_error():
    # An unstable mode that no input reaches: not stabilisable.
    a = np.diag([1.0, -2.0])
    b = np.array([[0.0], [1.0]])
    with pytest.raises(ms.ComputationError, match="stabilising"):
        ms.care(a, b, np.eye(2), np.eye(1))
    with pytest.raises(ms.InputError, match="positive definite"):
        ms.care(-np.eye(2), np.eye(2), np.eye(2), -np.eye(2))
    with pytest.raises(ms.InputError, match="symmetric"):
        ms.care(-np.eye(2), np.eye(2), np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))
    with pytest.raises(ms.InputError, match="NaN"):
        ms.care(np.full((2, 2), np.nan), np.eye(2), np.eye(2), np.eye(2))
    with pytest.raises(ms.InputError, match="shape"):
        ms.care(np.eye(3), np.eye(2), np.eye(3), np.eye(2))


def test_gram_and_lyap_match_scipy():
    # python-control's gram/lyap need slycot; SciPy's Bartels-Stewart is the oracle.
    rng = np.random.default_rng(5)
    a = rng.normal(size=(5, 5)) - 4 * np.eye(5)
    b = rng.normal(size=(5, 2))
    c = rng.normal(size=(1, 5))
    lyap = scipy.linalg.solve_continuous_lyapunov
    np.testing.assert_allclose(ms.gram(a, b, "c"), lyap(a, -b @ b.T), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ms.gram(a, c, "o"), lyap(a.T, -c.T @ c), rtol=1e-9, atol=1e-12)
    q = np.eye(5)
    np.testing.assert_allclose(ms.lyap(a, q), lyap(a, -q), rtol=1e-9, atol=1e-12)


def test_modal_coupled_designs_and_kalman(thesis_beam):
    beam = thesis_beam
    plant = beam.state_space(actuators=[(14, "y")], disturbances=[(6, "y")], sensors=[(7, "y", "displacement")])
    c, _ = plant.split([1, 2])
    lq = ms.coupled_lqr(plant, [1, 2], R=1e-4)
    w = c.omega
    q = 0.5 * np.diag(np.concatenate([w**2, np.ones(2)]))
    k_ref, _, _ = control.lqr(c.A, c.B, q, np.array([[1e-4]]))
    np.testing.assert_allclose(lq.K, k_ref, rtol=1e-7)
    pp = ms.coupled_pole_placement(plant, [1, 2])
    zeta = -np.linalg.eigvals(c.A - c.B @ pp.K).real / np.abs(np.linalg.eigvals(c.A - c.B @ pp.K))
    np.testing.assert_allclose(zeta, 1 / np.sqrt(2), rtol=1e-8)
    kf = ms.kalman(plant, [1, 2], process_noise=1.0, sensor_noise=1e-12)
    # Oracle: SciPy's CARE of the dual problem (relative residual 5e-13 here);
    # control.lqe (0.10.2) returns a P with relative residual 1.5e-3 on this
    # RN = 1e-12 problem, so it is not used.
    p_ref = scipy.linalg.solve_continuous_are(c.A.T, c.C.T, c.B_w @ c.B_w.T, np.eye(1) * 1e-12)
    l_ref = p_ref @ c.C.T / 1e-12
    np.testing.assert_allclose(kf.L, l_ref, rtol=1e-6)
