"""The Python first cut of the foundation: ModalModel, beams, state space.

Oracles: the thesis figures (tests/fixtures/thesis-figures.md), closed
forms, and SciPy (scipy.signal) for the state-space interop.
"""

import numpy as np
import pytest

import modalspace as ms

NASTRAN_HZ = [23.086, 92.306, 207.55, 368.6, 575.12, 826.57]


def test_version_and_exceptions():
    assert isinstance(ms.__version__, str) and ms.__version__.count(".") == 2
    assert issubclass(ms.InputError, ms.ModalSpaceError)
    assert issubclass(ms.InputError, ValueError)
    assert issubclass(ms.ComputationError, RuntimeError)


def test_analytic_beam_matches_the_closed_form():
    beam = ms.simply_supported_beam(n_modes=8)
    ei = 70e9 * 0.1 * 0.01**3 / 12
    m = 2700 * 0.1 * 0.01
    r = np.arange(1, 9)
    omega = (r * np.pi) ** 2 * np.sqrt(ei / m)
    np.testing.assert_allclose(beam.omega, omega, rtol=1e-14)
    np.testing.assert_allclose(beam.frequencies_hz, omega / (2 * np.pi), rtol=1e-14)
    x = 0.3
    np.testing.assert_allclose(beam.mode_shape(7, "y"), np.sqrt(2 / m) * np.sin(r * np.pi * x), atol=1e-14)
    assert list(beam.node_ids) == list(range(1, 22))
    assert beam.dofs == ["y"]
    np.testing.assert_allclose(beam.coordinates[:, 0], np.linspace(0, 1, 21))


def test_timoshenko_fe_beam_matches_the_nastran_column():
    beam = ms.fe_beam()
    np.testing.assert_allclose(beam.frequencies_hz, NASTRAN_HZ, rtol=1e-3)
    assert beam.dofs == ["y", "rz"]
    assert beam.shapes.shape == (21, 2, 6)
    eb = ms.fe_beam(theory="euler-bernoulli")
    exact = ms.simply_supported_beam().frequencies_hz
    np.testing.assert_allclose(eb.frequencies_hz, exact, rtol=1e-3)


def test_constructor_round_trip_and_fortran_order():
    rng = np.random.default_rng(1)
    shapes = np.asfortranarray(rng.normal(size=(4, 3, 2)))
    model = ms.ModalModel(
        frequencies_hz=[10.0, 20.0], damping=0.02, shapes=shapes, node_ids=[5, 9, 11, 2], dofs=["x", "y", "z"]
    )
    np.testing.assert_array_equal(model.shapes, shapes)
    np.testing.assert_array_equal(model.mode_shape(11, "z"), shapes[2, 2, :])
    np.testing.assert_array_equal(model.damping, [0.02, 0.02])
    sub = model.select_modes([2])
    np.testing.assert_array_equal(sub.mode_shape(11, "z"), shapes[2, 2, 1:])
    assert list(sub.mode_numbers) == [2]
    assert model.truncate(1).n_modes == 1
    assert list(model.with_damping(0.05, mode=2).damping) == [0.02, 0.05]


def test_state_space_reproduces_the_static_deflection_and_scipy():
    beam = ms.simply_supported_beam(n_modes=5)
    plant = beam.state_space(actuators=[(7, "y")], sensors=[(11, "y", "displacement")])
    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    assert A.shape == (10, 10) and B.shape == (10, 1) and C.shape == (1, 10) and D.shape == (1, 1)
    static = (-C @ np.linalg.solve(A, B) + D)[0, 0]
    a, x, l, ei = 0.3, 0.5, 1.0, 70e9 * 0.1 * 0.01**3 / 12
    closed = a * (l - x) * (x * x + a * a - 2 * l * x) / (6 * ei * l)
    assert abs(static / -closed - 1) < 1e-4
    sys = plant.to_scipy()
    for ours, theirs in zip((A, B, C, D), (sys.A, sys.B, sys.C, sys.D)):
        np.testing.assert_array_equal(ours, theirs)
    # python-control's DC gain of the same system (its own evaluation).
    import control

    assert abs(control.dcgain(plant.to_control()) / static - 1) < 1e-10


def test_acceleration_sensor_rows_and_feedthrough():
    beam = ms.simply_supported_beam(n_modes=3)
    plant = beam.state_space(
        actuators=[(4, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "acceleration", 2.0)]
    )
    phi_s = 2.0 * beam.mode_shape(10, "y")
    w, z = beam.omega, beam.damping
    np.testing.assert_allclose(plant.C[0], np.concatenate([-phi_s * w**2, -phi_s * 2 * z * w]), rtol=1e-14)
    np.testing.assert_allclose(plant.D[0, 0], phi_s @ beam.mode_shape(4, "y"), rtol=1e-14)
    np.testing.assert_allclose(plant.D_w[0, 0], phi_s @ beam.mode_shape(6, "y"), rtol=1e-14)
    np.testing.assert_allclose(plant.B_w[3:, 0], beam.mode_shape(6, "y"), rtol=1e-14)
    c, r = plant.split([1, 3])
    assert c.mode_numbers == [1, 3] and r.mode_numbers == [2]
    np.testing.assert_allclose(c.D + r.D, plant.D, rtol=1e-14)


def test_moment_couple_pattern():
    beam = ms.simply_supported_beam(n_modes=2, rotations=True)
    couple = {"name": "piezo", "entries": [(5, "rz", 1.0), (7, "rz", -1.0)]}
    plant = beam.state_space(actuators=[couple])
    expected = beam.mode_shape(5, "rz") - beam.mode_shape(7, "rz")
    np.testing.assert_allclose(plant.B[2:, 0], expected, rtol=1e-14)
    assert plant.actuator_names == ["piezo"]


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        (dict(frequencies_hz=[np.nan, 2.0]), ms.InputError, r"`frequencies_hz\[mode 1\]` contains NaN or infinite"),
        (dict(frequencies_hz=[-1.0, 2.0]), ms.InputError, r"`frequencies_hz\[mode 1\]` = -1 is out of range"),
        (dict(damping=1.2), ms.InputError, r"`damping\[mode 1\]` = 1.2 is out of range: expected a damping ratio"),
        (dict(node_ids=[1, 1, 2]), ms.InputError, "node id 1 appears more than once"),
        (dict(shapes=np.zeros((3, 2, 5))), ValueError, "shapes: expected shape"),
        (dict(shapes=np.zeros((3, 2))), ValueError, "shapes: expected a 3-D array"),
        (dict(shapes=np.zeros((3, 2, 2), dtype=complex)), TypeError, "shapes: expected a real numeric"),
        (dict(dofs=["y", "w"]), ms.InputError, 'dofs`: unknown "w", expected "x", "y"'),
        (dict(node_ids=[1, -2, 3]), ValueError, "out of range"),
        (dict(frequencies_hz="abc"), TypeError, "frequencies_hz"),
    ],
)
def test_bad_input_names_the_offender(kwargs, exc, text):
    args = dict(frequencies_hz=[1.0, 2.0], damping=0.01, shapes=np.zeros((3, 2, 2)), node_ids=[1, 2, 3], dofs=["y", "rz"])
    args.update(kwargs)
    with pytest.raises(exc, match=text):
        ms.ModalModel(**args)


def test_bad_lookups_and_patterns(thesis_beam):
    beam = thesis_beam
    with pytest.raises(ms.InputError, match=r'`node`: unknown "99", expected a node id of the model \(nearest: 17, 18, 19, 20, 21\)'):
        beam.mode_shape(99, "y")
    with pytest.raises(ms.InputError, match=r'`dof`: unknown "z", expected a DOF the model carries at node 3 \(y\)'):
        beam.mode_shape(3, "z")
    with pytest.raises(ms.InputError, match='actuator "y@42": `node`: unknown "42"'):
        beam.state_space(actuators=[(42, "y")])
    with pytest.raises(ms.InputError, match='unknown "jerk", expected "displacement", "velocity" or "acceleration"'):
        beam.state_space(sensors=[(3, "y", "jerk")])
    with pytest.raises(ms.InputError, match='`mode`: unknown "9"'):
        beam.state_space(modes=[9])
    with pytest.raises(ms.InputError, match='`mode`: unknown "7"'):
        beam.state_space().split([7])
    with pytest.raises(ms.InputError, match="`length_m` = -1 is out of range: expected finite and > 0"):
        ms.fe_beam(length_m=-1)
    with pytest.raises(ms.InputError, match='`left`: unknown "welded", expected "pinned", "clamped" or "free"'):
        ms.fe_beam(left="welded")


def test_rigid_body_policy():
    free = ms.fe_beam(left="free", right="free", n_modes=4)
    # Round-off leaves the rigid-body frequencies near, not at, zero: they
    # are flagged by the 1e-3 Hz threshold and kept.
    assert free.rigid_body_modes() == [1, 2]
    assert np.all(free.frequencies_hz[:2] < 1e-3)
    assert free.frequencies_hz[2] > 50.0
