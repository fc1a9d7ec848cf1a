"""Matrix equations in the peers' forms: python-control's care/dare/lyap/dlyap/gram
and modalspace.linalg's SciPy entries, against SciPy (the oracle; python-control
without slycot calls SciPy too) and closed forms.

The measured worst errors over the random cases are written beside each
tolerance (about 10x headroom).
"""

import numpy as np
import pytest
import scipy.linalg as sl

import modalspace as ms
from modalspace import linalg as msl


def random_problem(seed, descriptor=True, cross=True, spread=0.3):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 7)), int(rng.integers(1, 3))
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, m))
    c = rng.normal(size=(n, n))
    q = c @ c.T + 0.1 * np.eye(n)
    r = np.eye(m) * rng.uniform(0.5, 2.0)
    e = np.eye(n) + spread * rng.normal(size=(n, n)) if descriptor else None
    s = 0.1 * rng.normal(size=(n, m)) if cross else None
    return a, b, q, r, s, e


def rel(x, ref):
    return np.linalg.norm(x - ref) / np.linalg.norm(ref)


def spectrum_distance(l, ref):
    """Largest distance from an eigenvalue of `ref` to the nearest of `l`, relative."""
    return max(np.abs(l - z).min() for z in ref) / np.abs(ref).max()


def care_residual(a, b, q, r, s, e, x):
    g = np.linalg.solve(r, b.T @ x @ e + s.T)
    res = a.T @ x @ e + e.T @ x @ a - (e.T @ x @ b + s) @ g + q
    return np.linalg.norm(res) / (np.linalg.norm(q) + 2 * np.linalg.norm(a.T @ x @ e) + np.linalg.norm((e.T @ x @ b + s) @ g))


def dare_residual(a, b, q, r, s, e, x):
    g = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a + s.T)
    res = a.T @ x @ a - e.T @ x @ e - (a.T @ x @ b + s) @ g + q
    return np.linalg.norm(res) / (np.linalg.norm(q) + np.linalg.norm(a.T @ x @ a) + np.linalg.norm(e.T @ x @ e))


@pytest.mark.parametrize("seed", range(20))
def test_descriptor_care_matches_scipy_and_returns_x_l_g(seed):
    a, b, q, r, s, e = random_problem(seed)
    x, l, g = ms.care(a, b, q, r, s, e)
    ref = sl.solve_continuous_are(a, b, q, r, e=e, s=s, balanced=False)
    # SciPy 1.17 with balanced=True and e fails on 11 of these 20 cases ("eigenvalues
    # too close to the imaginary axis"): it scales the pencil, then multiplies the
    # scaled basis by the unscaled E. Its balanced=False is the oracle.
    # Measured worst: X 1.4e-12 from SciPy, residual 4.2e-15 (SciPy's 6.3e-13;
    # ours 2.1e-13 before the Newton step), L 3.7e-13, G 1.2e-14.
    assert rel(x, ref) < 2e-11
    assert care_residual(a, b, q, r, s, e, x) < 5e-14
    g_ref = np.linalg.solve(r, b.T @ x @ e + s.T)
    assert np.abs(g - g_ref).max() < 2e-13 * np.abs(g_ref).max()
    ref_l = sl.eigvals(a - b @ g, e)
    assert spectrum_distance(l, ref_l) < 5e-12
    assert l.real.max() < 0
    # modalspace.linalg: SciPy's call and return.
    np.testing.assert_allclose(msl.solve_continuous_are(a, b, q, r, e, s), x, rtol=1e-13, atol=1e-14 * np.abs(x).max())
    xb = msl.solve_continuous_are(a, b, q, r, e=e, s=s, balanced=False)
    # Measured worst: 1.4e-12.
    assert rel(xb, ref) < 2e-11


@pytest.mark.parametrize("seed", range(20))
def test_descriptor_dare_matches_scipy(seed):
    a, b, q, r, s, e = random_problem(100 + seed, spread=0.1)
    x, l, g = ms.dare(a, b, q, r, s, e)
    ref = sl.solve_discrete_are(a, b, q, r, e=e, s=s, balanced=False)
    # Measured worst: X 2.1e-13 from SciPy (balanced=False, as above), residual
    # 6.0e-16 (SciPy's 4.8e-14; ours 1.5e-13 before the Newton step), G 1.5e-15.
    assert rel(x, ref) < 3e-12
    assert dare_residual(a, b, q, r, s, e, x) < 1e-14
    g_ref = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a + s.T)
    assert np.abs(g - g_ref).max() < 2e-14 * np.abs(g_ref).max()
    assert np.abs(l).max() < 1
    np.testing.assert_allclose(msl.solve_discrete_are(a, b, q, r, e, s), x, rtol=1e-13, atol=1e-14 * np.abs(x).max())


DAREX_SINGULAR_R = [
    # SciPy's test_solve_discrete_are cases 6 and 7 (DAREX 3 and 4).
    (np.array([[2.0, -1], [1, 0]]), np.array([[1.0], [0]]), np.array([[0.0, 0], [0, 1]]), np.array([[0.0]])),
    (np.array([[0.0, 1], [0, -1]]), np.array([[1.0, 0], [2, 1]]), np.array([[-4.0, -4], [-4, 7]]) / 11, np.array([[9.0, 3], [3, 1]])),
]


@pytest.mark.parametrize("case", range(2))
def test_dare_with_a_singular_r_matches_scipy(case):
    a, b, q, r = DAREX_SINGULAR_R[case]
    x, l, g = ms.dare(a, b, q, r)
    ref = sl.solve_discrete_are(a, b, q, r)
    n, m = b.shape
    res = dare_residual(a, b, q, r, np.zeros((n, m)), np.eye(n), x)
    res_scipy = dare_residual(a, b, q, r, np.zeros((n, m)), np.eye(n), ref)
    # Measured: residual 1.1e-16 / 4.8e-16 (SciPy 0 / 6.0e-16), X 4.8e-16 / 2.6e-15 from SciPy.
    assert res < 5e-15, (res, res_scipy)
    assert rel(x, ref) < 3e-14
    assert np.abs(l).max() < 1
    np.testing.assert_allclose(msl.solve_discrete_are(a, b, q, r), x, rtol=1e-14, atol=1e-15)


def test_anti_stabilising_solutions_are_the_other_root():
    # Scalar: 2x - x^2 + 1 = 0 -> 1 +- sqrt 2; with e = 2: (1 +- sqrt 2) / 2.
    x, l, g = ms.care(1.0, 1.0, 1.0, stabilizing=False)
    assert abs(x[0, 0] - (1 - np.sqrt(2))) < 1e-15 and l[0].real > 0
    x, l, g = ms.care(1.0, 1.0, 1.0, 1.0, None, 2.0, stabilizing=False)
    assert abs(x[0, 0] - (1 - np.sqrt(2)) / 2) < 1e-15
    # DARE a = 2, b = q = r = 1: x^2 - 4x - 1 = 0 -> 2 +- sqrt 5.
    x, l, g = ms.dare(2.0, 1.0, 1.0, 1.0, stabilizing=False)
    assert abs(x[0, 0] - (2 - np.sqrt(5))) < 1e-14 and abs(l[0]) > 1
    # A random system: every closed-loop eigenvalue unstable, residual at rounding level.
    a, b, q, r, _, _ = random_problem(7, descriptor=False, cross=False)
    x, l, g = ms.care(a, b, q, r, stabilizing=False)
    n, m = b.shape
    assert l.real.min() > 0
    # Measured: 5.6e-16.
    assert care_residual(a, b, q, r, np.zeros((n, m)), np.eye(n), x) < 1e-14


def test_python_control_conventions():
    # R = None is the identity; scalars and 1-D arrays as np.array(x, ndmin=2).
    a = np.array([[-2.0, -1], [-1, -1]])
    b = np.array([[1.0, 0], [0, 4]])
    q = np.array([[0.0, 0], [0, 1]])
    x, l, g = ms.care(a, b, q)
    np.testing.assert_allclose(x, sl.solve_continuous_are(a, b, q, np.eye(2)), rtol=1e-13)
    np.testing.assert_allclose(g, b.T @ x, rtol=1e-13)
    x = ms.lyap(5, np.array([[4.0, 3], [4, 3]]), np.array([2.0, 1]))
    np.testing.assert_allclose(5 * x + x @ np.array([[4.0, 3], [4, 3]]) + np.array([[2.0, 1]]), 0, atol=1e-14)
    x, _, g = ms.dare(np.array([[1.0, 0], [-1, 1]]), np.array([[1.0], [0]]), np.array([[0.0, 1], [1, 1]]), 2)
    assert g.shape == (1, 2)
    # A SciPy-style positional E is no longer taken for S: the 5th argument is S.
    a, b, q, r, s, e = random_problem(3)
    x_s, _, _ = ms.care(a, b, q, r, s)
    np.testing.assert_allclose(x_s, sl.solve_continuous_are(a, b, q, r, s=s), rtol=1e-11)


@pytest.mark.parametrize("seed", range(10))
def test_lyap_dlyap_sylvester_and_descriptor_forms_match_scipy(seed):
    rng = np.random.default_rng(500 + seed)
    n, m = int(rng.integers(2, 7)), int(rng.integers(1, 5))
    a = rng.normal(size=(n, n)) - 3 * np.eye(n)
    qm = rng.normal(size=(m, m)) - 3 * np.eye(m)
    c = rng.normal(size=(n, m))
    g = rng.normal(size=(n, n))
    q = g @ g.T
    e = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    ad = a / (2 * np.abs(np.linalg.eigvals(a)).max())
    qd = qm / (2 * np.abs(np.linalg.eigvals(qm)).max())
    xe, xde = ms.lyap(a, q, None, e), ms.dlyap(ad, q, None, e)
    f, g_red = np.linalg.solve(e, ad), np.linalg.solve(e, np.linalg.solve(e, q).T)
    xd_ref = sl.solve_discrete_lyapunov(f, g_red)

    def dres(x):
        return np.linalg.norm(ad @ x @ ad.T - e @ x @ e.T + q) / np.linalg.norm(q)

    errs = {
        # A X + X Q + C = 0 against SciPy's Bartels-Stewart.
        "sylvester": (rel(ms.lyap(a, qm, c), sl.solve_sylvester(a, qm, -c)), 1e-12),  # measured 8.0e-14
        "lyap": (rel(ms.lyap(a, q), sl.solve_continuous_lyapunov(a, -q)), 2e-13),  # 1.6e-14
        "dlyap": (rel(ms.dlyap(ad, q), sl.solve_discrete_lyapunov(ad, q)), 3e-14),  # 3.0e-15
        # Descriptor forms against SciPy on the reduced equation (cond(E) <= 6.9).
        "lyap E": (rel(xe, sl.solve_continuous_lyapunov(np.linalg.solve(e, a), -np.linalg.solve(e, np.linalg.solve(e, q).T))), 1e-13),  # 8.8e-15
        "dlyap E": (rel(xde, xd_ref), 3e-14),  # 2.4e-15
        "lyap E residual": (np.linalg.norm(a @ xe @ e.T + e @ xe @ a.T + q) / np.linalg.norm(q), 1e-14),  # 9.4e-16
        "dlyap E residual": (dres(xde), 1e-13),  # 1.1e-14 (SciPy's on the reduced form: 2.5e-14)
        "scipy names": (
            rel(msl.solve_sylvester(a, qm, c), sl.solve_sylvester(a, qm, c))
            + rel(msl.solve_continuous_lyapunov(a, q), sl.solve_continuous_lyapunov(a, q))
            + rel(msl.solve_discrete_lyapunov(ad, q), sl.solve_discrete_lyapunov(ad, q)),
            1e-12,
        ),  # 8.6e-14
    }
    assert all(err < tol for err, tol in errs.values()), errs
    # The discrete Sylvester form A X Q' - X + C = 0: its own residual (measured 1.8e-15).
    x = ms.dlyap(ad, qd, c)
    assert np.linalg.norm(ad @ x @ qd.T - x + c) < 2e-14 * np.linalg.norm(c)


def test_gram_cholesky_factors():
    rng = np.random.default_rng(11)
    a = rng.normal(size=(5, 5)) - 4 * np.eye(5)
    b = rng.normal(size=(5, 2))
    c = rng.normal(size=(2, 5))
    for kind, bc, w in [("cf", b, sl.solve_continuous_lyapunov(a, -b @ b.T)), ("of", c, sl.solve_continuous_lyapunov(a.T, -c.T @ c))]:
        rf = ms.gram(a, bc, kind)
        np.testing.assert_allclose(rf, np.triu(rf), atol=0)
        np.testing.assert_allclose(rf.T @ rf, w, rtol=1e-12, atol=1e-14 * np.abs(w).max())
        np.testing.assert_allclose(rf, np.linalg.cholesky(w).T, rtol=1e-10)
    ad = a / 8
    np.testing.assert_allclose(ms.gram(ad, b, "c", discrete=True), sl.solve_discrete_lyapunov(ad, b @ b.T), rtol=1e-12)


def test_errors_name_the_users_arguments_and_complex_is_refused():
    a, b, q, r, s, e = random_problem(1)
    with pytest.raises(ms.InputError, match="`B`"):
        ms.care(a, b[:-1], q, r)
    with pytest.raises(ms.InputError, match="`b`"):
        msl.solve_continuous_are(a, b[:-1], q, r)
    with pytest.raises(ms.InputError, match="`E`"):
        ms.dare(a, b, q, r, None, np.zeros_like(a))
    with pytest.raises(ms.InputError, match="`R`"):
        ms.care(a, b, q, -r)
    with pytest.raises(ms.InputError, match="`Q`"):
        ms.lyap(a, np.triu(q) + 1)
    with pytest.raises(ms.InputError, match="`Q`"):
        ms.lyap(a, np.ones((3, 4)), np.ones((a.shape[0], 2)))
    with pytest.raises(ms.InputError, match="`method`"):
        ms.care(a, b, q, r, method="newton")
    with pytest.raises(ms.InputError, match="`method`"):
        ms.dlyap(a, q, method="bilinear")
    with pytest.raises(ms.InputError, match="not both"):
        ms.lyap(a, q, np.ones_like(a), e)
    with pytest.raises(TypeError, match="real-only"):
        ms.care(a.astype(complex), b, q, r)
    with pytest.raises(TypeError, match="real-only"):
        msl.solve_discrete_lyapunov(a * 1j, q)
    # Our own solver names are accepted.
    for method in ["schur", "eigen-newton", "doubling", "pencil", "scipy", "slycot"]:
        x, _, _ = ms.care(a, b, q, r, method=method)
        assert care_residual(a, b, q, r, np.zeros_like(b), np.eye(len(a)), x) < 1e-12, method


def test_every_bad_input_of_python_controls_test_raise_is_an_input_error():
    # control/tests/mateqn_test.py::test_raise, with modalspace's InputError for
    # python-control's ControlDimension and ControlArgument.
    a = np.array([[1.0, 0], [-1, -1]])
    q = np.array([[2.0, 1], [1, 2]])
    c = np.array([[1.0, 0], [0, 1]])
    e = np.array([[2.0, 1], [1, 2]])
    afq = np.array([[1.0, 0, 0], [-1, -1, 0]])
    qfq = np.array([[2.0, 1, 0], [1, 2, 0]])
    qfs = np.array([[2.0, 1], [-1, 2]])
    cfd = np.array([[1.0, 0, 0], [0, 1, 0]])
    efq = np.array([[2.0, 1, 0], [1, 2, 0]])
    calls = []
    for f in [ms.lyap, ms.dlyap]:
        calls += [(f, (afq, q)), (f, (a, qfq)), (f, (a, qfs)), (f, (afq, q, c)), (f, (a, qfq, c)), (f, (a, q, cfd)),
                  (f, (a, qfq, None, e)), (f, (a, q, None, efq)), (f, (a, qfs, None, e)), (f, (a, q, c, e))]
    b = np.eye(2)
    bf = np.array([[1.0, 0], [0, 1], [1, 1]])
    s = np.zeros((2, 2))
    sf = np.zeros((2, 3))
    ef = np.array([[2.0, 1], [1, 2], [1, 2]])
    calls += [(ms.care, (afq, b, q)), (ms.care, (a, b, qfq)), (ms.care, (a, bf, q)), (ms.care, (1, b, 1)),
              (ms.care, (a, b, qfs)), (ms.dare, (a, b, q, qfs))]
    for f in [ms.care, ms.dare]:
        calls += [(f, (afq, b, q, q, s, e)), (f, (a, b, qfq, q, s, e)), (f, (a, bf, q, q, s, e)), (f, (a, b, q, q, s, ef)),
                  (f, (a, b, q, qfq, s, e)), (f, (a, b, q, q, sf, e)), (f, (a, b, qfs, q, s, e)), (f, (a, b, q, qfs, s, e))]
    for f, args in calls:
        with pytest.raises(ms.InputError):
            f(*args)
