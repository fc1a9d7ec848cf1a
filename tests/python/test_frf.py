"""frf() against a direct numpy resolvent and python-control's frequency_response.

The closed loops are assembled here in numpy from the plant's matrices and
the design's K, L (not modal-core's closed_loop), and the thesis 5.2.2.1
figures are checked through the Python API.
"""

import control
import numpy as np
import pytest

import modalspace as ms

ZD = 1 / np.sqrt(2)
F = np.linspace(1.0, 1000.0, 1000)


def resolvent(a, b, c, d, f_hz):
    n = a.shape[0]
    return np.array([c @ np.linalg.solve(2j * np.pi * f * np.eye(n) - a, b) + d for f in f_hz])


def numpy_observer_loop(plant, k, l, modes):
    sub, _ = plant.split(modes)
    a, b, c, bw = plant.A, plant.B, plant.C, plant.B_w
    ao, bo, co = sub.A, sub.B, sub.C
    a_cl = np.block([[a, -b @ k], [l @ c, ao - bo @ k - l @ co]])
    b_cl = np.vstack([bw, np.zeros((ao.shape[0], bw.shape[1]))])
    c_cl = np.hstack([c, np.zeros((c.shape[0], ao.shape[0]))])
    return a_cl, b_cl, c_cl


def rel_err(h, ref):
    return float(np.max(np.abs(h - ref) / np.abs(ref)))


def test_open_loop_against_the_resolvent(thesis_plant, thesis_beam):
    p = thesis_plant
    for which, b, d in [("disturbance", p.B_w, p.D_w), ("control", p.B, p.D)]:
        h = ms.frf(p, F, input=which)
        assert h.response.shape == (1000, 1, 1) and h.response.dtype == np.complex128
        assert rel_err(h.response, resolvent(p.A, b, p.C, d, F)) < 1e-9
    # Acceleration sensors carry a feedthrough D.
    beam = thesis_beam
    q = beam.state_space(actuators=[(11, "y")], sensors=[(10, "y", "acceleration"), (3, "y", "velocity")])
    h = ms.frf(q, F, input="control")
    assert h.response.shape == (1000, 2, 1)
    assert rel_err(h.response, resolvent(q.A, q.B, q.C, q.D, F)) < 1e-9


def test_closed_loop_against_python_control(thesis_plant):
    p = thesis_plant
    design = ms.imsc_pole_placement(p, [1], damping=ZD)
    obs = ms.luenberger(p, [1], factor=2.0)
    a, b, c = numpy_observer_loop(p, design.K, obs.L, [1])
    # The numpy resolvent is the tight oracle: python-control's own answer
    # depends on its backend (slycot's tb05ad when importable is accurate to
    # 1.016e-7 here, its numpy path to ~1e-9), so it is held to 1e-6 only.
    ref = resolvent(a, b, c, np.zeros((1, 1)), F)[:, 0, 0]
    sys = control.ss(a, b, c, np.zeros((1, 1)))
    ref_pc = control.frequency_response(sys, 2 * np.pi * F).complex.reshape(-1)
    assert rel_err(ref_pc, ref) < 1e-6
    h = ms.frf(p, F, controller=design, observer=obs)
    assert rel_err(h.response[:, 0, 0], ref) < 1e-7
    assert rel_err(h.response[:, 0, 0], ref_pc) < 1e-6
    # The same loop as a ClosedLoop object and as (A, B, C, D).
    cl = ms.closed_loop(p, [1], design.K, obs.L)
    assert rel_err(ms.frf(cl, F).response[:, 0, 0], ref) < 1e-6
    assert rel_err(ms.frf((a, b, c, np.zeros((1, 1))), F, method="lu").response[:, 0, 0], ref) < 1e-6
    # Forces: u = -K x_hat.
    c_u = np.hstack([np.zeros((1, 12)), -design.K])
    ref_u = resolvent(a, b, c_u, np.zeros((1, 1)), F)[:, 0, 0]
    assert rel_err(ms.frf(p, F, controller=design, observer=obs, output="actuators").response[:, 0, 0], ref_u) < 1e-7


def test_true_state_loop_from_the_control_input(thesis_plant):
    p = thesis_plant
    fb = ms.coupled_lqr(p, [1, 2], R=1e-3)
    k_full = np.zeros((1, 12))
    k_full[0, [0, 1, 6, 7]] = fb.K[0]
    a = p.A - p.B @ k_full
    ref = resolvent(a, p.B, p.C, p.D, F)
    h = ms.frf(p, F, controller=fb, input="control")
    assert rel_err(h.response, ref) < 1e-9


def test_thesis_5221_resonance_drops(thesis_plant):
    # Mode 1 (23.09 Hz) drops > 30 dB with pole placement and > 20 dB with
    # optimal IMSC (R = 1e-3); mode 2 (92.35 Hz) unchanged.
    p = thesis_plant
    obs = ms.luenberger(p, [1], factor=2.0)
    f = np.array([23.088, 92.354])
    open_ = ms.frf(p, f).magnitude_db[:, 0, 0]
    # Measured drops at 23.088 Hz: 36.03 dB and 23.64 dB; bounds about
    # 0.5 dB below (were the thesis's 30 and 20). Mode 2 measured -0.24 and
    # -0.01 dB, within the 0.5 dB kept.
    for design, need in [
        (ms.imsc_pole_placement(p, [1], damping=ZD), 35.5),
        (ms.imsc_optimal(p, [1], R=1e-3), 23.0),
    ]:
        closed = ms.frf(p, f, controller=design, observer=obs).magnitude_db[:, 0, 0]
        assert open_[0] - closed[0] > need, open_[0] - closed[0]
        assert abs(open_[1] - closed[1]) < 0.5


def test_magnitude_and_phase_match_python_control(thesis_plant):
    p = thesis_plant
    h = ms.frf(p, F)
    sys = control.ss(p.A, p.B_w, p.C, p.D_w)
    resp = control.frequency_response(sys, 2 * np.pi * F)
    np.testing.assert_allclose(h.magnitude_db[:, 0, 0], 20 * np.log10(resp.magnitude.reshape(-1)), atol=1e-8)
    ph = np.angle(np.exp(1j * resp.phase.reshape(-1)), deg=True)
    np.testing.assert_allclose(h.phase_deg[:, 0, 0], ph, atol=1e-7)
    d = h.to_dict()
    assert set(d) >= {"frequencies_hz", "response", "magnitude_db", "phase_deg"}
    assert h.input_names == p.disturbance_names and h.output_names == p.sensor_names


def test_frf_bad_input(thesis_plant):
    p = thesis_plant
    design = ms.imsc_pole_placement(p, [1], damping=ZD)
    with pytest.raises(ms.InputError, match="frequencies_hz"):
        ms.frf(p, [])
    with pytest.raises(ms.InputError, match="frequencies_hz"):
        ms.frf(p, [1.0, np.nan])
    with pytest.raises(TypeError, match="frequencies_hz"):
        ms.frf(p, ["a"])
    with pytest.raises(ValueError, match="frequencies_hz"):
        ms.frf(p, np.ones((2, 2)))
    with pytest.raises(ms.InputError, match="input"):
        ms.frf(p, F, input="force")
    with pytest.raises(ms.InputError, match="output"):
        ms.frf(p, F, output="strain")
    with pytest.raises(ms.InputError, match="output"):
        ms.frf(p, F, output="actuators")
    with pytest.raises(ms.InputError, match="method"):
        ms.frf((p.A, p.B, p.C, p.D), F, method="qr")
    with pytest.raises(ms.InputError, match="observer"):
        ms.frf(p, F, observer=ms.luenberger(p, [1]))
    with pytest.raises(ms.InputError, match="observer"):
        ms.frf(p, F, controller=design, observer=ms.luenberger(p, [1, 2]))
    with pytest.raises(TypeError, match="controller"):
        ms.frf(p, F, controller=np.eye(2))
    with pytest.raises(TypeError, match="system"):
        ms.frf("plant", F)
    with pytest.raises(TypeError, match="system"):
        ms.frf((p.A, p.B, p.C), F)
    with pytest.raises(ms.InputError, match="A"):
        ms.frf((np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))), F)
    with pytest.raises(ms.InputError, match="B"):
        ms.frf((-np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.zeros((1, 1))), F)
    with pytest.raises(ms.InputError, match="`A` contains NaN or infinite entries"):
        ms.frf((-np.eye(2) * np.nan, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))), F)
    with pytest.raises(ms.InputError, match="unstable"):
        ms.frf((np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))), F)
    with pytest.raises(TypeError, match="A"):
        ms.frf((np.eye(2) * 1j, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))), F)


def test_fortran_order_and_int_arrays_are_accepted(thesis_plant):
    p = thesis_plant
    a, b, c, d = p.A, p.B_w, p.C, p.D_w
    h = ms.frf((a, b, c, d), F[:50]).response
    hf = ms.frf((np.asfortranarray(a), np.asfortranarray(b), np.asfortranarray(c), d.astype(int)), F[:50]).response
    np.testing.assert_array_equal(h, hf)
    np.testing.assert_array_equal(ms.frf(p, list(range(1, 51))).response, ms.frf(p, np.arange(1.0, 51.0)).response)
