"""simulate() against independent oracles.

Oracles: scipy.signal.lsim on the closed loop assembled here in numpy from
the plant's (A, B, C) and the design's K and L (not modal-core's
closed_loop); the analytic impulse response of each damped mode; the static
deflection of the thesis beam (reference figures 1); the numpy formula of
the chirp.
"""

import threading

import numpy as np
import pytest
import scipy.signal

import modalspace as ms

def numpy_closed_loop(plant, design, obs):
    """[x; x_hat]' = A_cl [x; x_hat] + B_cl w, y = C x (displacement sensor, D = 0)."""
    a, b, c, bw = plant.A, plant.B, plant.C, plant.B_w
    sub, _ = plant.split(design.modes)
    ao, bo, co = sub.A, sub.B, sub.C
    k, l = design.K, obs.L
    n, no = a.shape[0], ao.shape[0]
    a_cl = np.block([[a, -b @ k], [l @ c, ao - bo @ k - l @ co]])
    b_cl = np.vstack([bw, np.zeros((no, bw.shape[1]))])
    c_cl = np.hstack([c, np.zeros((c.shape[0], no))])
    return a_cl, b_cl, c_cl, n


def test_observer_loop_matches_scipy_lsim_on_the_thesis_case(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    dt, n = 1e-4, 20001
    t = np.arange(n) * dt
    # A chirp across mode 1 (23 Hz), sampled: both sides interpolate it linearly.
    w = np.sin(2 * np.pi * (10 * t + 0.5 * (40 - 10) / 2.0 * t * t))
    a_cl, b_cl, c_cl, nx = numpy_closed_loop(plant, design, obs)
    _, y_ref, x_ref = scipy.signal.lsim((a_cl, b_cl, c_cl, np.zeros((1, 1))), w, t)
    u_ref = -(design.K @ x_ref[:, nx:].T).T
    peak = np.abs(y_ref).max()
    # Measured (max error / peak, y u x_hat | x): ode8 6e-14 | 1.1e-12, ode5 5.9e-9 | 1.4e-7,
    # rk4 3.5e-7 | 7.2e-6; x is dominated by the velocities of the fast modes 5 and 6.
    for solver, tol, tol_x in [("ode8", 1e-12, 1e-11), ("ode5", 3e-8, 1e-6), ("rk4", 2e-6, 5e-5)]:
        r = ms.simulate(plant, dt_s=dt, n_steps=n, disturbances=w, controller=design, observer=obs, solver=solver)
        assert r.t.shape == (n,) and r.y.shape == (n, 1) and r.u.shape == (n, 1)
        assert r.x.shape == (n, 12) and r.x_hat.shape == (n, 2) and r.w.shape == (n, 1)
        np.testing.assert_allclose(r.t, t, rtol=0, atol=1e-12)
        assert np.abs(r.y[:, 0] - y_ref).max() / peak < tol, solver
        assert np.abs(r.u - u_ref).max() / np.abs(u_ref).max() < tol, solver
        assert np.abs(r.x - x_ref[:, :nx]).max() / np.abs(x_ref[:, :nx]).max() < tol_x, solver
        assert np.abs(r.x_hat - x_ref[:, nx:]).max() / np.abs(x_ref[:, nx:]).max() < tol, solver


def test_true_state_feedback_matches_lsim(thesis_plant, thesis_design):
    plant, design = thesis_plant, thesis_design
    dt, n = 1e-4, 5001
    t = np.arange(n) * dt
    a = plant.A.copy()
    sub_idx = [0, 6]  # mode 1's eta and eta_dot in the 12-state plant
    k_full = np.zeros((1, 12))
    k_full[0, sub_idx] = design.K[0]
    a_cl = a - plant.B @ k_full
    w = np.ones(n)
    _, y_ref, _ = scipy.signal.lsim((a_cl, plant.B_w, plant.C, plant.D_w), w, t)
    r = ms.simulate(plant, dt_s=dt, n_steps=n, disturbances=[ms.Signal.step(1.0)], controller=design, solver="ode8")
    assert r.x_hat.shape == (n, 0)
    assert np.abs(r.y[:, 0] - y_ref).max() / np.abs(y_ref).max() < 1e-9


def test_static_deflection_of_the_thesis_beam():
    # Reference figures section 1 (tests/fixtures/thesis-figures.md): 1 N
    # step at x = 0.3 m (node 7), response at 0.5 m (node 11), 5 modes:
    # modal sum 2.82849e-5 m; analytic -2.8286e-5 m.
    beam = ms.simply_supported_beam(n_modes=5, damping=0.05)
    p = beam.state_space(disturbances=[(7, "y")], sensors=[(11, "y", "displacement")])
    r = ms.simulate(p, dt_s=1e-4, duration_s=3.0, disturbances=[ms.Signal.step(1.0)], solver="exact")
    static = np.sum(beam.mode_shape(7, "y") * beam.mode_shape(11, "y") / beam.omega**2)
    assert abs(r.y[-1, 0] - static) < 1e-9 * abs(static)
    assert abs(abs(r.y[-1, 0]) - 2.82849e-5) < 1e-5 * 2.82849e-5
    assert abs(abs(r.y[-1, 0]) - 2.8286e-5) < 1e-3 * 2.8286e-5


@pytest.mark.parametrize("solver,tol", [("exact", 1e-12), ("ode8", 1e-10), ("rk4", 1e-5)])
def test_impulse_response_against_the_analytic_modal_solution(solver, tol):
    beam = ms.simply_supported_beam(n_modes=4, damping=0.02)
    p = beam.state_space(disturbances=[(7, "y")], sensors=[(11, "y", "displacement")])
    r = ms.simulate(p, dt_s=1e-5, n_steps=20001, disturbances=[ms.Signal.impulse(0.5)], solver=solver)
    t = r.t
    y = np.zeros_like(t)
    for w, z, pw, ps in zip(beam.omega, beam.damping, beam.mode_shape(7, "y"), beam.mode_shape(11, "y")):
        wd = w * np.sqrt(1 - z * z)
        y += ps * 0.5 * pw / wd * np.exp(-z * w * t) * np.sin(wd * t)
    assert np.abs(r.y[:, 0] - y).max() < tol * np.abs(y).max()


def test_signals_match_their_formulas():
    t = np.linspace(0, 3, 3001)
    lin = ms.Signal.chirp(2.0, 100.0, 100.0, 1.5)(t)
    np.testing.assert_allclose(lin, 1.5 * np.sin(2 * np.pi * (2 * t + 0.5 * 98 / 100 * t * t)), atol=1e-12)
    log = ms.Signal.chirp(1.0, 1000.0, 2.0, kind="log")(t)
    k = np.log(1000.0) / 2.0
    np.testing.assert_allclose(log, np.sin(2 * np.pi * (np.exp(k * t) - 1) / k), atol=1e-9)
    np.testing.assert_allclose(ms.Signal.sine(5.0, 2.0, t0_s=1.0)(t), np.where(t >= 1, 2 * np.sin(2 * np.pi * 5 * (t - 1)), 0), atol=1e-12)
    np.testing.assert_array_equal(ms.Signal.step(3.0, t0_s=0.5)(t), np.where(t >= 0.5, 3.0, 0.0))
    s = ms.Signal.sampled([0.0, 1.0, 4.0], 0.5)
    np.testing.assert_allclose(s([0.0, 0.25, 0.75, 1.0, 7.0]), [0.0, 0.5, 2.5, 4.0, 4.0], atol=1e-15)


def test_thesis_chirp_resonance_drop(thesis_plant, thesis_design, thesis_observer):
    # Thesis 5.2.2.1: chirp 2-100 Hz over 100 s at 10 kHz; the mode-1
    # resonance drops > 30 dB with pole placement and mode 2 (92 Hz) stays.
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    chirp = [ms.Signal.chirp(2.0, 100.0, 100.0)]
    kw = dict(dt_s=1e-4, n_steps=1_000_001, disturbances=chirp, solver="rk4", keep_states=False)
    open_ = ms.simulate(plant, **kw)
    closed = ms.simulate(plant, controller=design, observer=obs, **kw)
    f_inst = 2 + 98 * open_.t / 100

    def peak(r, f0, f1):
        sel = (f_inst > f0) & (f_inst < f1)
        return np.abs(r.y[sel, 0]).max()

    drop1 = 20 * np.log10(peak(open_, 18, 30) / peak(closed, 18, 30))
    drop2 = 20 * np.log10(peak(open_, 85, 99) / peak(closed, 85, 99))
    # The thesis: > 30 dB. Measured 32.50 dB; bound 0.5 dB below (was 30).
    assert drop1 > 32.0, drop1
    assert abs(drop2) < 1.0, drop2


def test_noise_is_seeded_and_has_the_requested_size(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    kw = dict(dt_s=1e-4, n_steps=20000, controller=design, observer=obs, sensor_noise=1e-6, actuator_noise_n=0.1)
    a = ms.simulate(plant, seed=7, **kw)
    b = ms.simulate(plant, seed=7, **kw)
    c = ms.simulate(plant, seed=8, **kw)
    np.testing.assert_array_equal(a.y, b.y)
    assert np.abs(a.y - c.y).max() > 0
    # Open loop, no disturbance: the sensor sees the noise alone.
    o = ms.simulate(plant, dt_s=1e-4, n_steps=20000, sensor_noise=1e-6, seed=3)
    assert abs(o.y.std() / 1e-6 - 1) < 0.05
    assert abs(o.y.mean()) < 5 * 1e-6 / np.sqrt(20000)


def test_decimation_keeps_every_kth_step_and_to_dict(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    full = ms.simulate(plant, dt_s=1e-4, n_steps=101, disturbances=[ms.Signal.step()], controller=design, observer=obs)
    dec = ms.simulate(
        plant, dt_s=1e-4, n_steps=101, disturbances=[ms.Signal.step()], controller=design, observer=obs, decimation=10
    )
    np.testing.assert_array_equal(dec.t, full.t[::10])
    np.testing.assert_array_equal(dec.y, full.y[::10])
    d = dec.to_dict()
    assert set(d) >= {"t", "y", "u", "x", "x_hat", "w", "sensor_names", "actuator_names"}
    assert d["mode_numbers"] == [1, 2, 3, 4, 5, 6]


def test_force_limits_saturate_a_continuous_controller(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    kw = dict(dt_s=1e-4, n_steps=2000, disturbances=[ms.Signal.sine(23.09, 10.0)], controller=design, observer=obs)
    free = ms.simulate(plant, **kw)
    lim = 0.3 * np.abs(free.u).max()
    sat = ms.simulate(plant, u_max_n=lim, **kw)
    assert np.abs(sat.u).max() <= lim * (1 + 1e-12)
    assert np.isclose(np.abs(sat.u).max(), lim)


def test_the_gil_is_released_during_a_run(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    started = threading.Event()
    out = {}

    def run():
        started.set()
        out["r"] = ms.simulate(plant, dt_s=1e-5, n_steps=400_000, controller=design, observer=obs, keep_states=False)

    th = threading.Thread(target=run)
    th.start()
    started.wait()
    count = 0
    while th.is_alive():
        count += 1
    th.join()
    assert "r" in out
    assert count > 10_000


def test_simulate_bad_input(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    with pytest.raises(ms.InputError, match="dt_s"):
        ms.simulate(plant, dt_s=float("nan"), n_steps=10)
    with pytest.raises(ms.InputError, match="dt_s"):
        ms.simulate(plant, dt_s=-1e-4, n_steps=10)
    with pytest.raises(ms.InputError, match="n_steps"):
        ms.simulate(plant, dt_s=1e-4, n_steps=0)
    with pytest.raises(ms.InputError, match="duration_s"):
        ms.simulate(plant, dt_s=1e-4)
    with pytest.raises(ms.InputError, match="duration_s, n_steps"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, duration_s=1.0)
    with pytest.raises(ms.InputError, match="solver"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, solver="ode6")
    with pytest.raises(ms.InputError, match="disturbances"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, disturbances=np.zeros((3, 2)))
    with pytest.raises(ms.InputError, match="disturbances"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, disturbances=[ms.Signal.step(), ms.Signal.step()])
    with pytest.raises(ms.InputError, match="disturbances.*NaN"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, disturbances=np.array([0.0, np.nan, 1.0]))
    with pytest.raises(ms.InputError, match="disturbances.*empty"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, disturbances=np.zeros((0, 1)))
    with pytest.raises(TypeError, match="disturbances"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, disturbances=np.array(["a", "b"]))
    with pytest.raises(TypeError, match="disturbances"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, disturbances=np.ones(3) * 1j)
    with pytest.raises(TypeError, match="controller"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, controller="imsc")
    with pytest.raises(ms.InputError, match="observer"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, observer=obs)
    # An observer must hold every controlled mode (more is allowed: K is widened).
    other = ms.luenberger(plant, [2, 3], factor=2.0)
    with pytest.raises(ms.InputError, match=r"observer.*mode 1 is missing"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, controller=design, observer=other)
    with pytest.raises(ms.InputError, match="x0"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, x0=np.zeros(5))
    with pytest.raises(ms.InputError, match="x0"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, x0=np.full(12, np.nan))
    with pytest.raises(ms.InputError, match="sensor_noise.*exact"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, controller=design, observer=obs, solver="exact", sensor_noise=1e-6)
    with pytest.raises(ms.InputError, match="sensor_noise"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, sensor_noise=[1.0, 2.0])
    with pytest.raises(ms.InputError, match="u_min_n"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, controller=design, u_min_n=1.0, u_max_n=-1.0)
    with pytest.raises(ms.InputError, match="f1_hz"):
        ms.Signal.chirp(1.0, float("nan"), 1.0)
    with pytest.raises(ms.InputError, match="f0_hz"):
        ms.Signal.chirp(0.0, 10.0, 1.0, kind="log")
    with pytest.raises(ms.InputError, match="kind"):
        ms.Signal.chirp(1.0, 10.0, 1.0, kind="quadratic")
    with pytest.raises(ms.InputError, match="values"):
        ms.Signal.sampled([], 0.1)
    with pytest.raises(ms.InputError, match="dt_s"):
        ms.Signal.sampled([1.0], 0.0)
    with pytest.raises(ValueError, match="values"):
        ms.Signal.sampled(np.zeros((2, 2)), 0.1)


def test_extra_outputs_at_user_nodes(thesis_beam, thesis_plant, thesis_design, thesis_observer):
    beam, plant, design, obs = thesis_beam, thesis_plant, thesis_design, thesis_observer
    r = ms.simulate(
        plant, dt_s=1e-4, n_steps=2000, disturbances=[ms.Signal.step()], controller=design, observer=obs,
        outputs=[(10, "y", "displacement"), (7, "y", "velocity")], model=beam,
    )
    assert r.outputs.shape == (2000, 2) and len(r.output_names) == 2
    # The output at the sensor's point is the sensor reading.
    np.testing.assert_allclose(r.outputs[:, 0], r.y[:, 0], rtol=0, atol=1e-15 * np.abs(r.y).max())
    # Velocity at node 7 from the modal velocities.
    m = plant.mode_numbers
    phi7 = beam.mode_shape(7, "y")[np.array(m) - 1]
    np.testing.assert_allclose(r.outputs[:, 1], r.x[:, 6:] @ phi7, rtol=1e-12, atol=1e-18)
    with pytest.raises(ms.InputError, match=r"outputs\[0\].*99"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, outputs=[(99, "y", "displacement")], model=beam)
    with pytest.raises(ms.InputError, match="model"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, outputs=[(10, "y", "displacement")])
    with pytest.raises(ValueError, match="outputs"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, outputs=[(10, "q", "displacement")], model=beam)
    with pytest.raises(ValueError, match="outputs"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, outputs=[(10, "y", "strain")], model=beam)
    with pytest.raises(TypeError, match="outputs"):
        ms.simulate(plant, dt_s=1e-4, n_steps=3, outputs=[("ten", "y", "displacement")], model=beam)


def test_cli_and_python_run_the_same_request(tmp_path):
    """The ssb-modes12 example (coupled pole placement of modes 1-2, a Kalman
    observer on all 6 modes, a 1 N step, RK4 at 0.1 ms for 0.5 s) through the
    CLI and rebuilt through `simulate`: one run request in the core, so the
    recorded sensors agree to rounding (measured 2.8e-15 of the peak; bound
    3e-14)."""
    import shutil
    import subprocess

    out = tmp_path / "res"
    p = subprocess.run(
        [shutil.which("modalspace"), "run", "--example", "ssb-modes12", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    with np.load(out / "time_step.npz") as z:
        y_cli = z["y"][1]
    model = ms.ModalModel.fe_beam(n_modes=6, damping=0.01)
    plant = model.state_space(
        actuators=[(14, "y")],
        disturbances=[(6, "y")],
        sensors=[(7, "y", "displacement"), (14, "y", "displacement")],
    )
    design = ms.coupled_pole_placement(plant, [1, 2], damping=1 / np.sqrt(2))
    # The observer holds more modes than the design: the request widens K.
    observer = ms.kalman(plant, [1, 2, 3, 4, 5, 6], process_noise=1.0, sensor_noise=1e-11)
    r = ms.simulate(
        plant,
        dt_s=1e-4,
        n_steps=y_cli.shape[0],
        disturbances=[ms.Signal.step(1.0)],
        controller=design,
        observer=observer,
        solver="ode4",
    )
    assert r.y.shape == y_cli.shape == (5000, 2)
    np.testing.assert_allclose(r.y, y_cli, rtol=0, atol=3e-14 * np.abs(y_cli).max())
