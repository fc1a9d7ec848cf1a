"""Result objects of :func:`simulate` and :func:`frf`, and the two functions.

Plain Python objects holding numpy arrays, with ``to_dict()`` and an optional
``plot()`` (matplotlib, imported lazily: ``pip install modalspace[plot]``).
The numerics run in modal-core (``modalspace._native``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _native
from ._conventions import _as_abcd, _is_system
from .errors import InputError

__all__ = ["SimulationResult", "FrequencyResponse", "simulate", "frf"]


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            "plot() needs matplotlib: pip install modalspace[plot] (or pip install matplotlib)"
        ) from e
    return plt


@dataclass
class SimulationResult:
    """A time simulation, one row per recorded step.

    t: (n,) times (s). y: (n, n_sensors) sensor readings as the controller
    saw them (sensor units: m, m/s or m/s^2, noise included). u: (n,
    n_actuators) forces applied over the following step (N, after
    saturation and actuator noise). w: (n, n_disturbances) disturbance
    values (N). x: (n, 2N) modal plant state [eta; eta_dot] over every
    modelled mode (eta in sqrt(kg) m). x_hat: (n, 2 m_o) observer estimate
    used for u (empty columns without an observer). x and x_hat are None
    when simulate ran with keep_states=False. outputs: (n, n_outputs) the
    extra physical outputs asked for (m, m/s or m/s^2), output_names theirs.
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    w: np.ndarray
    x: Optional[np.ndarray]
    x_hat: Optional[np.ndarray]
    sensor_names: list = field(default_factory=list)
    actuator_names: list = field(default_factory=list)
    disturbance_names: list = field(default_factory=list)
    mode_numbers: list = field(default_factory=list)
    outputs: Optional[np.ndarray] = None
    output_names: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """Every field; arrays stay numpy arrays."""
        return {
            "outputs": self.outputs,
            "output_names": list(self.output_names),
            "t": self.t,
            "y": self.y,
            "u": self.u,
            "w": self.w,
            "x": self.x,
            "x_hat": self.x_hat,
            "sensor_names": list(self.sensor_names),
            "actuator_names": list(self.actuator_names),
            "disturbance_names": list(self.disturbance_names),
            "mode_numbers": list(self.mode_numbers),
        }

    def plot(self, ax=None):
        """Sensors and forces against time on two axes; returns the axes."""
        plt = _pyplot()
        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True)
        for j, name in enumerate(self.sensor_names):
            ax[0].plot(self.t, self.y[:, j], label=name)
        ax[0].set_ylabel("sensor")
        ax[0].legend(loc="upper right")
        for j, name in enumerate(self.actuator_names):
            ax[1].plot(self.t, self.u[:, j], label=name)
        ax[1].set_ylabel("force (N)")
        ax[1].set_xlabel("time (s)")
        ax[1].legend(loc="upper right")
        return ax


@dataclass
class FrequencyResponse:
    """A sampled frequency response.

    frequencies_hz: (n_f,) frequencies (Hz). response: (n_f, n_out, n_in)
    complex128, output units per input unit (e.g. m/N). magnitude_db:
    20 log10 |response| (dB). phase_deg: angle in (-180, 180] (degrees).
    route: which modal-core evaluation ran.
    """

    frequencies_hz: np.ndarray
    response: np.ndarray
    output_names: list
    input_names: list
    route: str

    @property
    def magnitude_db(self) -> np.ndarray:
        """(n_f, n_out, n_in) 20 log10 |H| (dB)."""
        return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """(n_f, n_out, n_in) phase (degrees) in (-180, 180]."""
        return np.angle(self.response, deg=True)

    def to_dict(self) -> dict:
        """Every field plus magnitude_db and phase_deg."""
        return {
            "frequencies_hz": self.frequencies_hz,
            "response": self.response,
            "magnitude_db": self.magnitude_db,
            "phase_deg": self.phase_deg,
            "output_names": list(self.output_names),
            "input_names": list(self.input_names),
            "route": self.route,
        }

    def plot(self, ax=None, output: int = 0, input: int = 0):
        """Bode plot (magnitude in dB, phase in degrees) of one channel; returns the axes."""
        plt = _pyplot()
        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True)
        f = self.frequencies_hz
        ax[0].semilogx(f, self.magnitude_db[:, output, input])
        ax[0].set_ylabel("magnitude (dB)")
        ax[0].set_title(f"{self.output_names[output]} / {self.input_names[input]}")
        ax[1].semilogx(f, self.phase_deg[:, output, input])
        ax[1].set_ylabel("phase (deg)")
        ax[1].set_xlabel("frequency (Hz)")
        return ax


def simulate(
    plant: "_native.StateSpace",
    *,
    dt_s: float,
    duration_s: Optional[float] = None,
    n_steps: Optional[int] = None,
    disturbances: Union[None, Sequence["_native.Signal"], "_native.Signal", Any] = None,
    controller: Any = None,
    observer: Optional["_native.Observer"] = None,
    solver: str = "rk4",
    x0: Any = None,
    x_hat0: Any = None,
    decimation: int = 1,
    sensor_noise: Any = None,
    actuator_noise_n: Any = None,
    seed: int = 0,
    u_min_n: Any = None,
    u_max_n: Any = None,
    keep_states: bool = True,
    outputs: Optional[Sequence[tuple]] = None,
    model: Optional["_native.ModalModel"] = None,
    prefilter: Any = None,
) -> SimulationResult:
    """Simulates `plant` (every modelled mode, so spillover acts) in open or closed loop.

    Time grid t_k = k dt_s for k = 0 .. n_steps - 1 (give n_steps, or
    duration_s for floor(duration_s / dt_s) + 1 steps); every
    `decimation`-th step is recorded.

    disturbances: one :class:`Signal` per plant disturbance (a list, or one
    Signal), or an array (n_samples,) / (n_samples, n_disturbances) (N)
    sampled at dt_s and linearly interpolated (as scipy.signal.lsim).
    Default: zero.

    controller: None (open loop); an ImscDesign or StateFeedback, u = -K x
    on the true modal states of its modes, or u = -K x_hat with
    `observer` (an Observer on the controller's modes or more, integrated
    with the plant; K is zero on the observed but uncontrolled modes);
    or a :class:`RuntimeController`, sampled every sample_time_s / dt_s
    steps (an integer) with its force held, exactly the firmware loop (a
    copy runs: the object itself is not advanced).

    solver: "ode1" (Euler), "ode2", "ode3", "ode4" = "rk4", "ode5", "ode8";
    or "exact" (aliases "zoh", "foh"). For open loop and RuntimeController,
    "exact" is the per-mode transition with forces held over each step and
    disturbances linear between steps. For a continuous controller (true
    state feedback or with `observer`) it steps the whole LTI loop exactly
    in its eigenbasis with the quadratic through w(t_k), w(t_k + dt_s/2),
    w(t_k + dt_s) (10-20 times faster than "rk4" in the benchmarks, and more
    accurate than "ode5"); no noise, force limits or `outputs` there, and a loop whose
    eigenvector basis is ill-conditioned (nearly defective) is refused.

    x0: (2N,) initial plant state [eta; eta_dot]; x_hat0: initial observer
    estimate (2 m_o,). sensor_noise (sensor units) and actuator_noise_n (N):
    standard deviations, scalar or one per channel, drawn per controller
    sample from the counter-based generator seeded by `seed`
    (reproducible). u_min_n / u_max_n: force limits (N) for continuous
    controllers (u_max_n alone: symmetric). keep_states=False drops x and
    x_hat (memory for long runs). outputs: extra physical responses
    [(node, dof, quantity), ...] at the user's node ids of `model` (the
    ModalModel the plant was built from), quantity "displacement",
    "velocity" or "acceleration", over every plant mode. The GIL is
    released during the run.

    prefilter: with a RuntimeController, digital second-order sections
    (n_sections, 6) [b0, b1, b2, a0, a1, a2] (e.g. butter_sos(2, 50.0,
    fs_hz=1 / sample_time_s)) applied to every sensor reading at the
    controller's rate before it (the runtime Sos block).

    Raises InputError (a ValueError) naming the argument on bad input,
    TypeError for wrong argument types.
    """
    d = _native.simulate(
        plant,
        dt_s=dt_s,
        duration_s=duration_s,
        n_steps=n_steps,
        disturbances=disturbances,
        controller=controller,
        observer=observer,
        solver=solver,
        x0=x0,
        x_hat0=x_hat0,
        decimation=decimation,
        sensor_noise=sensor_noise,
        actuator_noise_n=actuator_noise_n,
        seed=seed,
        u_min_n=u_min_n,
        u_max_n=u_max_n,
        keep_states=keep_states,
        outputs=outputs,
        model=model,
        prefilter=prefilter,
    )
    return SimulationResult(
        t=d["t"],
        y=d["y"],
        u=d["u"],
        w=d["w"],
        x=d.get("x"),
        x_hat=d.get("x_hat"),
        sensor_names=d["sensor_names"],
        actuator_names=d["actuator_names"],
        disturbance_names=d["disturbance_names"],
        mode_numbers=d["mode_numbers"],
        outputs=d["outputs"],
        output_names=d["output_names"],
    )


def frf(
    system: Any,
    frequencies_hz: Any,
    *,
    controller: Any = None,
    observer: Optional["_native.Observer"] = None,
    input: str = "disturbance",
    output: str = "sensors",
    method: str = "auto",
) -> FrequencyResponse:
    """Frequency response at `frequencies_hz` ((n_f,) Hz, finite).

    system:
    - a StateSpace without controller: the exact open-loop modal sum from
      `input` ("disturbance" or "control", the actuators) to the sensors;
    - a StateSpace with controller (ImscDesign or StateFeedback) and
      optional observer (same modes): the closed loop over every modelled
      mode, from `input` ("disturbance" w, or "control": an input v added
      to the commanded force, u = -K x_hat + v) to `output` ("sensors" or
      "actuators", the forces in N), by modal-core's structured loop FRF;
    - a ClosedLoop (from closed_loop): from its disturbances to `output`;
    - a tuple (A, B, C, D): C (jwI - A)^-1 B + D of any real stable system;
    - a python-control StateSpace, a SciPy StateSpace or lti: the same,
      from its matrices (continuous time only).
    method ("auto", "eigen", "hessenberg", "lu") picks the resolvent
    kernel for the last two (see modal-core analysis::frf).

    Returns a FrequencyResponse with response (n_f, n_out, n_in). Raises
    InputError for an unstable system (no steady-state response), bad
    shapes, NaN, empty frequencies; the GIL is released.
    """
    if not isinstance(system, (_native.StateSpace, _native.ClosedLoop, tuple)) and _is_system(system):
        a, b, c, d_mat, discrete = _as_abcd(system, "system", realize=True)
        if discrete:
            raise InputError("system: a discrete-time system; frf takes continuous-time systems")
        system = (a, b, c, d_mat)
    d = _native.frf(
        system,
        frequencies_hz,
        controller=controller,
        observer=observer,
        input=input,
        output=output,
        method=method,
    )
    return FrequencyResponse(
        frequencies_hz=np.array(frequencies_hz, dtype=float).reshape(-1),
        response=d["re"] + 1j * d["im"],
        output_names=d["output_names"],
        input_names=d["input_names"],
        route=d["route"],
    )
