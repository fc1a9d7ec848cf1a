"""Issue 16, "Safe at the boundaries", the Python side: each reproducer of the issue
is a named test asserting the exact error class and that the message names the
argument."""

import threading
import time

import numpy as np
import pytest

import modalspace as ms

A = np.array([[0.0, 1.0], [-4.0, -0.4]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])
I1 = np.eye(1)


def raises(exc, *names):
    """pytest.raises(exc) whose message names each of `names` in backticks or as `name:`."""

    class Check:
        def __enter__(self):
            self.ctx = pytest.raises(exc)
            self.info = self.ctx.__enter__()
            return self.info

        def __exit__(self, *a):
            handled = self.ctx.__exit__(*a)
            msg = str(self.info.value)
            assert type(self.info.value) is exc, f"{type(self.info.value).__name__}: {msg}"
            for n in names:
                assert f"`{n}`" in msg or msg.startswith(f"{n}:"), f"{n!r} not named in: {msg}"
            return handled

    return Check()


# ---- 1. integers and names -------------------------------------------------------


@pytest.mark.parametrize("n_steps", [-1, 2**64, 2**70])
def test_simulate_n_steps_out_of_range_is_an_input_error(thesis_plant, n_steps):
    with raises(ms.InputError, "n_steps"):
        ms.simulate(thesis_plant, dt_s=1e-3, n_steps=n_steps)


def test_simulate_negative_seed_and_decimation_are_input_errors(thesis_plant):
    with raises(ms.InputError, "seed"):
        ms.simulate(thesis_plant, dt_s=1e-3, n_steps=10, seed=-1)
    with raises(ms.InputError, "decimation"):
        ms.simulate(thesis_plant, dt_s=1e-3, n_steps=10, decimation=-3)


def test_a_float_for_an_integer_is_a_type_error_naming_it(thesis_plant):
    with pytest.raises(TypeError, match="n_steps"):
        ms.simulate(thesis_plant, dt_s=1e-3, n_steps=10.5)


def test_truncate_minus_one_is_an_input_error(thesis_beam):
    with raises(ms.InputError, "n"):
        thesis_beam.truncate(-1)


def test_integer_arguments_of_constructors_and_signals(thesis_beam, thesis_plant, thesis_design):
    with raises(ms.InputError, "n_modes"):
        ms.simply_supported_beam(n_modes=-2)
    with raises(ms.InputError, "n_elements"):
        ms.ModalModel.fe_beam(n_elements=-1)
    with raises(ms.InputError, "seed"):
        ms.Signal.white_noise(1.0, 1e-3, seed=-5)
    with raises(ms.InputError, "order"):
        ms.butter_sos(-1, 100.0, fs_hz=1e3)
    with raises(ms.InputError, "modes[0]"):
        ms.imsc_pole_placement(thesis_plant, [-1])
    with raises(ms.InputError, "mode"):
        thesis_beam.with_damping(0.02, mode=-1)
    with raises(ms.InputError, "disturbance"):
        ms.RobustProblem(thesis_plant, thesis_design, disturbance=-1)


def test_unknown_dof_quantity_theory_method_are_input_errors(thesis_beam, thesis_plant):
    with raises(ms.InputError, "dof"):
        thesis_beam.mode_shape(3, "w")
    with raises(ms.InputError, "sensors[0]"):
        thesis_beam.state_space(sensors=[(10, "y", "speed")])
    with raises(ms.InputError, "theory"):
        ms.ModalModel.fe_beam(theory="bernoulli")
    with raises(ms.InputError, "method"):
        ms.lsim(A, B, C, np.zeros((1, 1)), np.zeros(5), np.arange(5) * 1e-3, method="ode9")
    with raises(ms.InputError, "solver"):
        ms.simulate(thesis_plant, dt_s=1e-3, n_steps=10, solver="rk9")
    with raises(ms.InputError, "type"):
        ms.gram(A, B, "x")


# ---- 2. the argument named is the one the user wrote -----------------------------


@pytest.mark.parametrize("solve", [ms.lqe, ms.dlqe])
def test_lqe_errors_name_g_c_qn_rn(solve):
    a = A if solve is ms.lqe else 0.1 * A
    with raises(ms.InputError, "G"):
        solve(a, np.zeros((3, 1)), C, I1, I1)
    with raises(ms.InputError, "C"):
        solve(a, B, np.zeros((1, 3)), I1, I1)
    with raises(ms.InputError, "QN"):
        solve(a, B, C, np.eye(2), I1)
    with raises(ms.InputError, "QN"):
        solve(a, B, C, [[np.nan]], I1)
    with raises(ms.InputError, "RN"):
        solve(a, B, C, I1, -I1)


@pytest.mark.parametrize("solve", [ms.lqe, ms.dlqe])
def test_lqe_with_a_wrong_shape_nn_names_nn_instead_of_panicking(solve):
    a = A if solve is ms.lqe else 0.1 * A
    with raises(ms.InputError, "NN"):
        solve(a, B, C, I1, I1, np.zeros((3, 2)))


@pytest.mark.parametrize("solve", [ms.lqr, ms.dlqr])
def test_lqr_errors_name_n_and_r(solve):
    a = A if solve is ms.lqr else 0.1 * A
    with raises(ms.InputError, "N"):
        solve(a, B, np.eye(2), I1, np.zeros((3, 1)))
    # R = [[0]] is a valid DARE weight (only R + B'XB must be definite): an indefinite R.
    with raises(ms.InputError, "R"):
        solve(a, B, np.eye(2), [[-1.0]])


def test_gram_names_bc():
    with raises(ms.InputError, "BC"):
        ms.gram(A, np.zeros((3, 1)), "c")
    with raises(ms.InputError, "BC"):
        ms.gram(A, np.zeros((1, 3)), "o")


def test_closed_loop_filtered_with_nan_k_is_an_input_error_naming_k(thesis_plant, thesis_observer):
    with raises(ms.InputError, "K"):
        ms.closed_loop_filtered(thesis_plant, [1], np.full((1, 2), np.nan), thesis_observer.L, order=2, cutoff_hz=200.0)


# ---- 3. gram of an unstable system ------------------------------------------------


def test_gram_of_an_unstable_system_is_refused_naming_a():
    unstable = np.array([[0.0, 1.0], [-4.0, 0.1]])
    for kind, bc in [("c", B), ("o", C)]:
        with raises(ms.InputError, "A"):
            ms.gram(unstable, bc, kind)
    w = ms.gram(A, B, "c")
    assert np.all(np.linalg.eigvalsh(w) > 0)


# ---- 4. pattern dicts ----------------------------------------------------------


def test_pattern_dict_with_an_unknown_key_is_refused(thesis_beam):
    with raises(ms.InputError, "actuators[0] key"):
        thesis_beam.state_space(actuators=[{"name": "a", "entries": [(11, "y", 1.0)], "weigth": 2.0}])
    with raises(ms.InputError, "sensors[0] key"):
        thesis_beam.state_space(sensors=[{"name": "s", "quantity": "displacement", "entries": [(10, "y", 1.0)], "gian": 2}])


def test_sensor_gain_zero_is_refused(thesis_beam):
    with raises(ms.InputError, "gain"):
        thesis_beam.state_space(sensors=[(10, "y", "displacement", 0.0)])
    with raises(ms.InputError, "gain"):
        thesis_beam.state_space(sensors=[{"quantity": "velocity", "gain": 0, "entries": [(10, "y", 1.0)]}])


def test_actuator_weight_zero_is_refused(thesis_beam):
    with raises(ms.InputError, "weight"):
        thesis_beam.state_space(actuators=[(11, "y", 0.0)])
    with raises(ms.InputError, "weight"):
        thesis_beam.state_space(actuators=[{"name": "couple", "entries": [(5, "y", 1.0), (6, "y", 0.0)]}])


def test_duplicate_pattern_names_are_refused(thesis_beam):
    twice = [{"name": "a", "entries": [(11, "y", 1.0)]}, {"name": "a", "entries": [(12, "y", 1.0)]}]
    with raises(ms.InputError, "actuators"):
        thesis_beam.state_space(actuators=twice)
    with raises(ms.InputError, "sensors"):
        thesis_beam.state_space(sensors=[(10, "y", "displacement"), (10, "y", "displacement")])


def test_mode_number_zero_is_refused(thesis_beam):
    with raises(ms.InputError, "modes[0]"):
        thesis_beam.state_space(actuators=[(11, "y")], modes=[0, 1])
    with raises(ms.InputError, "mode_numbers[0]"):
        ms.ModalModel([1.0, 2.0], 0.01, np.ones((1, 1, 2)), [1], ["y"], mode_numbers=[0, 1])


# ---- 5. non-finite arrays, threads ----------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_runtime_controller_refuses_a_non_finite_ld(thesis_plant, thesis_design, bad):
    with raises(ms.InputError, "Ld"):
        ms.RuntimeController(thesis_plant, thesis_design, sample_time_s=1e-3, Ld=[[bad], [0.1]])


def test_runtime_controller_in_use_by_another_thread_is_a_modalspace_error(thesis_plant, thesis_design):
    rc = ms.RuntimeController(thesis_plant, thesis_design, sample_time_s=1e-4)
    Y = np.zeros((4_000_000, 1))
    errors = []
    runner = threading.Thread(target=lambda: errors.append(rc.run(Y).shape))
    runner.start()
    deadline = time.monotonic() + 5.0
    seen = None
    while seen is None and runner.is_alive() and time.monotonic() < deadline:
        try:
            rc.step([0.0])
        except ms.ModalSpaceError as e:
            seen = e
    runner.join()
    assert seen is not None, "run() ended before a step could collide with it"
    assert type(seen) is ms.ModalSpaceError and "in use by another thread" in str(seen)
    assert errors == [(4_000_000, 1)]
    assert "another thread" in ms.RuntimeController.__doc__


def test_lsim_nan_x0_is_an_input_error_naming_x0():
    with raises(ms.InputError, "X0"):
        ms.lsim(A, B, C, np.zeros((1, 1)), np.zeros(5), np.arange(5) * 1e-3, X0=[np.nan, 0.0])


def test_lsim_checks_u_shape_before_copying_a_broadcast_u():
    huge = np.broadcast_to(np.zeros((1, 1)), (10**9, 1))  # 8 GB if copied
    with raises(ms.InputError, "U"):
        ms.lsim(A, B, C, np.zeros((1, 1)), huge, np.arange(5) * 1e-3)


def test_nan_arrays_anywhere_are_input_errors(thesis_plant, thesis_design):
    with raises(ms.InputError, "x0"):
        ms.simulate(thesis_plant, dt_s=1e-4, n_steps=10, x0=[np.nan] + [0.0] * 11)
    with raises(ms.InputError, "A"):
        ms.place([[np.inf, 1.0], [0.0, 1.0]], B, [-1.0, -2.0])
    with raises(ms.InputError, "u_max_n[0]"):
        ms.simulate(thesis_plant, dt_s=1e-4, n_steps=10, controller=thesis_design, u_max_n=np.nan)
    # Infinite force limits stay allowed (no limit).
    ms.simulate(thesis_plant, dt_s=1e-4, n_steps=10, controller=thesis_design, u_max_n=np.inf)


def test_signal_at_nan_time_is_an_input_error_naming_t():
    with raises(ms.InputError, "t"):
        ms.Signal.step(1)(t=np.nan)
    with raises(ms.InputError, "t"):
        ms.Signal.step(1)(t=[0.0, np.inf])
