"""Design and analysis from Python, checked against SciPy and python-control.

Oracles: scipy.signal.place_poles, control.ctrb/obsv, control.lqr (for the
IMSC optimum), numpy eigenvalues, and the thesis figures.
"""

import control
import numpy as np
import pytest
import scipy.signal

import modalspace as ms

ZD = 1 / np.sqrt(2)


def random_system(rng, n, m):
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, m))
    return a, b


def random_poles(rng, n):
    """Conjugate-closed, distinct, stable poles."""
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and rng.random() < 0.5:
            re, im = -rng.uniform(0.5, 3), rng.uniform(0.5, 3)
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(-rng.uniform(0.5, 3), 0))
    return np.array(poles)


def matched_error(achieved, wanted):
    achieved = list(achieved)
    err = 0.0
    for w in wanted:
        k = int(np.argmin([abs(a - w) for a in achieved]))
        err = max(err, abs(achieved.pop(k) - w) / abs(w))
    return err


@pytest.mark.parametrize("seed", range(50))
def test_place_matches_scipy_place_poles(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    m = 1 if seed % 2 == 0 else int(rng.integers(2, 4))
    a, b = random_system(rng, n, m)
    poles = random_poles(rng, n)
    k = ms.place(a, b, poles)
    assert k.shape == (m, n)
    assert matched_error(np.linalg.eigvals(a - b @ k), poles) < 1e-6
    ref = scipy.signal.place_poles(a, b, poles).gain_matrix
    assert matched_error(np.linalg.eigvals(a - b @ ref), poles) < 1e-6
    if m == 1:
        # A single-input gain is unique: the two must agree.
        np.testing.assert_allclose(k, ref, rtol=1e-6, atol=1e-8 * np.abs(ref).max())


def test_place_observer_is_the_dual():
    rng = np.random.default_rng(7)
    a, c = rng.normal(size=(4, 4)), rng.normal(size=(2, 4))
    poles = np.array([-1 + 1j, -1 - 1j, -2.0, -3.0])
    l = ms.place_observer(a, c, poles)
    assert matched_error(np.linalg.eigvals(a - l @ c), poles) < 1e-8


@pytest.mark.parametrize("seed", range(10))
def test_ctrb_obsv_match_python_control(seed):
    rng = np.random.default_rng(100 + seed)
    a, b = random_system(rng, 5, 2)
    c = rng.normal(size=(3, 5))
    np.testing.assert_allclose(ms.ctrb(a, b), control.ctrb(a, b), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ms.obsv(a, c), control.obsv(a, c), rtol=1e-12, atol=1e-12)


def test_imsc_optimal_equals_lqr_of_the_modal_2x2(thesis_beam, thesis_plant):
    beam, plant = thesis_beam, thesis_plant
    d = ms.imsc_optimal(plant, [1], R=1e-3)
    w, z = beam.omega[0], beam.damping[0]
    a = np.array([[0, 1], [-w * w, -2 * z * w]])
    k, _, _ = control.lqr(a, np.array([[0.0], [1.0]]), np.diag([w * w, 1.0]), np.array([[1e-3]]))
    np.testing.assert_allclose([d.g[0], d.h[0]], k[0], rtol=1e-9)
    # Physical gain: K = B_L^+ G with B_L = phi(node 11) for mode 1.
    np.testing.assert_allclose(d.K, k / beam.mode_shape(11, "y")[0], rtol=1e-9)
    assert d.exact


def test_imsc_pole_placement_damping_and_node_11(thesis_beam, thesis_plant, thesis_io):
    beam, plant = thesis_beam, thesis_plant
    d = ms.imsc_pole_placement(plant, [1], damping=ZD)
    assert d.g[0] == pytest.approx(0.0, abs=1e-9)
    assert d.h[0] == pytest.approx(2 * beam.omega[0] * (ZD - 0.01), rel=1e-12)
    lit = ms.imsc_pole_placement(plant, [1], damping=ZD, keep="damped")
    assert lit.g[0] == pytest.approx(ZD**2 * beam.omega[0] ** 2, rel=1e-12)
    with pytest.raises(ms.InputError, match="mode 2 is uncontrollable"):
        ms.imsc_pole_placement(plant, [1, 2], allow_inexact=True)
    plant14 = thesis_beam.state_space(**{**thesis_io, "actuators": [(14, "y")]})
    with pytest.raises(ms.InputError, match="cannot realise independent forces"):
        ms.imsc_pole_placement(plant14, [1, 2])
    assert not ms.imsc_pole_placement(plant14, [1, 2], allow_inexact=True).exact
    with pytest.raises(ValueError, match="keep"):
        ms.imsc_pole_placement(plant, [1], keep="both")


def test_pbh_flags_mode_2_at_node_11(thesis_plant):
    plant = thesis_plant
    c, _ = plant.split([1, 2])
    eig, measure = ms.pbh(c.A, c.B)
    # Sorted by |lambda|: entries 2 and 3 are mode 2.
    assert measure[0] > 1e-6 and measure[2] < 1e-12 and measure[3] < 1e-12


def imsc_with_observer(plant, observer_modes, factor):
    d = ms.imsc_pole_placement(plant, [1], damping=ZD)
    obs = ms.luenberger(plant, observer_modes, factor=factor)
    k = np.zeros((1, 2 * len(observer_modes)))
    j = observer_modes.index(1)
    k[0, j], k[0, len(observer_modes) + j] = d.K[0]
    return ms.closed_loop(plant, observer_modes, k, obs.L)


def test_spillover_verdicts_of_thesis_5_2_2_1(thesis_plant):
    plant = thesis_plant
    bad = imsc_with_observer(plant, [1], 5.0)
    assert not bad.stable and 20 < bad.max_real_part < 28
    # Independent check of the verdict: numpy's eigenvalues of the same matrix.
    assert np.linalg.eigvals(bad.A).real.max() == pytest.approx(bad.max_real_part, rel=1e-6)
    assert imsc_with_observer(plant, [1], 2.0).stable
    assert imsc_with_observer(plant, [1, 2, 3, 4, 5, 6], 5.0).stable


def test_observer_poles_and_refusal(thesis_plant):
    plant = thesis_plant
    obs = ms.luenberger(plant, [1], factor=5.0)
    c, _ = plant.split([1])
    eig = np.linalg.eigvals(c.A - obs.L @ c.C)
    assert matched_error(eig, obs.poles) < 1e-9
    # Six lightly damped modes spread over 23-830 Hz at 10x: ill-conditioned, refused.
    with pytest.raises(ms.ComputationError, match="achieved"):
        ms.luenberger(plant, [1, 2, 3, 4, 5, 6], factor=10.0)


def test_bad_input_to_design_functions(thesis_plant):
    with pytest.raises(ValueError, match="A"):
        ms.place(np.zeros((3, 2)), np.zeros((3, 1)), [-1, -2])
    with pytest.raises(TypeError, match="B"):
        ms.place(np.eye(2), "x", [-1, -2])
    with pytest.raises(ms.InputError):
        ms.place(np.array([[np.nan, 0], [0, 1]]), np.ones((2, 1)), [-1, -2])
    with pytest.raises(ms.InputError, match="not controllable"):
        ms.place(np.diag([1.0, 2.0]), np.array([[1.0], [0.0]]), [-1, -2])
    plant = thesis_plant
    with pytest.raises(ms.InputError, match='`mode`: unknown "9"'):
        ms.imsc_optimal(plant, [9])
    with pytest.raises(ms.InputError, match="`R` = -1 is out of range"):
        ms.imsc_optimal(plant, [1], R=-1.0)
    with pytest.raises(ms.InputError, match=r"`K` has shape \(2, 2\), expected \(1, 2\)"):
        ms.closed_loop(plant, [1], np.zeros((2, 2)))
