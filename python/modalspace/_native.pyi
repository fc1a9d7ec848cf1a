"""Type stubs of the Rust extension (shapes and units in the docstrings)."""

import os
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
PatternSpec = Union[Tuple[int, str], Tuple[int, str, float], Mapping[str, Any]]
SensorSpec = Union[Tuple[int, str, str], Tuple[int, str, str, float], Mapping[str, Any]]

class ModalModel:
    """Natural frequencies, damping ratios and mass-normalised mode shapes at the user's nodes."""

    def __init__(
        self,
        frequencies_hz: ArrayLike,
        damping: Union[float, ArrayLike],
        shapes: ArrayLike,
        node_ids: Sequence[int],
        dofs: Union[str, Sequence[str]],
        coordinates: Optional[ArrayLike] = None,
        mode_numbers: Optional[Sequence[int]] = None,
    ) -> None:
        """shapes: (n_nodes, n_dofs, n_modes) in 1/sqrt(kg); frequencies in Hz; damping ratios in [0, 1)."""
    @staticmethod
    def simply_supported_beam(
        length_m: float = 1.0,
        width_m: float = 0.1,
        height_m: float = 0.01,
        youngs_modulus_pa: float = 70e9,
        density_kg_m3: float = 2700.0,
        n_modes: int = 6,
        n_nodes: int = 21,
        damping: float = 0.01,
        rotations: bool = False,
    ) -> "ModalModel": ...
    @staticmethod
    def fe_beam(
        length_m: float = 1.0,
        width_m: float = 0.1,
        height_m: float = 0.01,
        youngs_modulus_pa: float = 70e9,
        density_kg_m3: float = 2700.0,
        poisson_ratio: float = 0.33,
        n_elements: int = 20,
        theory: str = "timoshenko",
        shear_factor: float = 5.0 / 6.0,
        left: str = "pinned",
        right: str = "pinned",
        n_modes: int = 6,
        damping: float = 0.01,
    ) -> "ModalModel": ...
    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"], strict: bool = False) -> "ModalModel":
        """A model from UFF, Nastran f06/pch, CalculiX frd, NPZ, JSON or CSV (detected from content); strict as read_model."""
    @property
    def frequencies_hz(self) -> npt.NDArray[np.float64]:
        """(m,) natural frequencies in Hz."""
    @property
    def omega(self) -> npt.NDArray[np.float64]:
        """(m,) natural frequencies in rad/s."""
    @property
    def damping(self) -> npt.NDArray[np.float64]:
        """(m,) modal damping ratios."""
    @property
    def mode_numbers(self) -> npt.NDArray[np.uint32]: ...
    @property
    def node_ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def dofs(self) -> list[str]: ...
    @property
    def coordinates(self) -> Optional[npt.NDArray[np.float64]]:
        """(n_nodes, 3) node coordinates in m, or None."""
    @property
    def n_modes(self) -> int: ...
    @property
    def shapes(self) -> npt.NDArray[np.float64]:
        """(n_nodes, n_dofs, n_modes) mass-normalised shapes."""
    def mode_shape(self, node: int, dof: str) -> npt.NDArray[np.float64]:
        """(m,) values of every mode at (node id, DOF)."""
    def select_modes(self, modes: Sequence[int]) -> "ModalModel": ...
    def truncate(self, n: int) -> "ModalModel": ...
    def rigid_body_modes(self) -> list[int]: ...
    def with_damping(self, damping: float, mode: Optional[int] = None) -> "ModalModel": ...
    def state_space(
        self,
        actuators: Optional[Sequence[PatternSpec]] = None,
        sensors: Optional[Sequence[SensorSpec]] = None,
        disturbances: Optional[Sequence[PatternSpec]] = None,
        modes: Optional[Sequence[int]] = None,
    ) -> "StateSpace": ...

class StateSpace:
    """x' = A x + B u + B_w w, y = C x + D u + D_w w with x = [eta; eta_dot]."""

    @property
    def A(self) -> npt.NDArray[np.float64]:
        """(2m, 2m)."""
    @property
    def B(self) -> npt.NDArray[np.float64]:
        """(2m, n_actuators)."""
    @property
    def C(self) -> npt.NDArray[np.float64]:
        """(n_sensors, 2m)."""
    @property
    def D(self) -> npt.NDArray[np.float64]:
        """(n_sensors, n_actuators)."""
    @property
    def B_w(self) -> npt.NDArray[np.float64]:
        """(2m, n_disturbances)."""
    @property
    def D_w(self) -> npt.NDArray[np.float64]:
        """(n_sensors, n_disturbances)."""
    @property
    def mode_numbers(self) -> list[int]: ...
    @property
    def omega(self) -> npt.NDArray[np.float64]: ...
    @property
    def damping(self) -> npt.NDArray[np.float64]: ...
    @property
    def actuator_names(self) -> list[str]: ...
    @property
    def disturbance_names(self) -> list[str]: ...
    @property
    def sensor_names(self) -> list[str]: ...
    @property
    def n_states(self) -> int: ...
    def split(self, controlled: Sequence[int]) -> Tuple["StateSpace", Optional["StateSpace"]]: ...
    def to_scipy(self) -> Any: ...
    def to_control(self) -> Any: ...

class ImscDesign:
    """IMSC gains: g (1/s^2), h (1/s) per mode and K (n_actuators, 2 m_c), u = -K x_c."""

    @property
    def K(self) -> npt.NDArray[np.float64]: ...
    @property
    def g(self) -> list[float]: ...
    @property
    def h(self) -> list[float]: ...
    @property
    def modes(self) -> list[int]: ...
    @property
    def allocation_error(self) -> float: ...
    @property
    def exact(self) -> bool: ...
    def to_dict(self) -> dict[str, Any]:
        """modes, g, h, K (nested lists), allocation_error, exact."""

class Observer:
    """Observer gain L (2 m_o, n_sensors) on `modes`."""

    @property
    def L(self) -> npt.NDArray[np.float64]: ...
    @property
    def modes(self) -> list[int]: ...
    @property
    def poles(self) -> npt.NDArray[np.complex128]: ...
    @property
    def achieved_poles(self) -> npt.NDArray[np.complex128]: ...
    def to_dict(self) -> dict[str, Any]:
        """modes, L (nested lists), poles, achieved_poles (complex, 1/s)."""

class ClosedLoop:
    """The full closed loop with spillover: z' = A z + B_w w, y = C_y z + D_y w, u = C_u z."""

    @property
    def A(self) -> npt.NDArray[np.float64]: ...
    @property
    def B_w(self) -> npt.NDArray[np.float64]: ...
    @property
    def C_y(self) -> npt.NDArray[np.float64]: ...
    @property
    def D_y(self) -> npt.NDArray[np.float64]: ...
    @property
    def C_u(self) -> npt.NDArray[np.float64]: ...
    @property
    def eigenvalues(self) -> npt.NDArray[np.complex128]: ...
    @property
    def max_real_part(self) -> float:
        """Largest real part (1/s); negative means stable."""
    @property
    def stable(self) -> bool: ...
    @property
    def control_spillover(self) -> npt.NDArray[np.float64]: ...
    @property
    def observation_spillover(self) -> npt.NDArray[np.float64]: ...
    @property
    def modal_damping(self) -> list[Tuple[float, float]]:
        """(natural frequency in Hz, damping ratio) per pole with Im >= 0."""
    def to_dict(self) -> dict[str, Any]: ...

def place(A: ArrayLike, B: ArrayLike, poles: ArrayLike, *, pole_tol: Optional[float] = None) -> npt.NDArray[np.float64]:
    """K (m, n) with eig(A - B K) = poles; refuses inaccurate placements."""
def place_poles(
    A: ArrayLike, B: ArrayLike, poles: ArrayLike, *, rtol: float = 1e-3, maxiter: Optional[int] = None, pole_tol: Optional[float] = None
) -> dict[str, Any]:
    """Native part of modalspace.signal.place_poles: gain_matrix, computed_poles, nb_iter, rtol."""
def place_observer(A: ArrayLike, C: ArrayLike, poles: ArrayLike, *, pole_tol: Optional[float] = None) -> npt.NDArray[np.float64]:
    """L (n, p) with eig(A - L C) = poles."""
def ctrb(A: ArrayLike, B: ArrayLike) -> npt.NDArray[np.float64]: ...
def obsv(A: ArrayLike, C: ArrayLike) -> npt.NDArray[np.float64]: ...
def pbh(A: ArrayLike, B: ArrayLike) -> Tuple[npt.NDArray[np.complex128], list[float]]:
    """Per-eigenvalue PBH controllability measure (0 = uncontrollable)."""
def imsc_pole_placement(
    plant: StateSpace,
    modes: Sequence[int],
    *,
    damping: Union[float, Sequence[float], None] = None,
    keep: str = "natural",
    poles: Optional[ArrayLike] = None,
    allow_inexact: bool = False,
) -> ImscDesign: ...
def imsc_optimal(
    plant: StateSpace, modes: Sequence[int], *, R: Union[float, Sequence[float], None] = None, allow_inexact: bool = False
) -> ImscDesign: ...
def luenberger(
    plant: StateSpace,
    modes: Sequence[int],
    *,
    factor: float = 5.0,
    poles: Optional[ArrayLike] = None,
    pole_tol: Optional[float] = None,
) -> Observer: ...
def closed_loop(plant: StateSpace, modes: Sequence[int], K: ArrayLike, L: Optional[ArrayLike] = None) -> ClosedLoop: ...
class StateFeedback:
    """A gain K (n_actuators, 2 m_c) on the controlled modes, u = -K x_c."""

    @property
    def K(self) -> npt.NDArray[np.float64]: ...
    @property
    def modes(self) -> list[int]: ...
    @property
    def poles(self) -> npt.NDArray[np.complex128]: ...
    def to_dict(self) -> dict[str, Any]:
        """modes, K (nested lists), poles (complex, 1/s)."""

Gain = Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.complex128]]

Xlg = Tuple[npt.NDArray[np.float64], npt.NDArray[np.complex128], npt.NDArray[np.float64]]

def care(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: Optional[ArrayLike] = None,
    S: Optional[ArrayLike] = None,
    E: Optional[ArrayLike] = None,
    *,
    stabilizing: bool = True,
    method: Optional[str] = None,
) -> Xlg:
    """(X, L, G): python-control's care; G = R^-1 (B'XE + S'), L = eig(A - B G, E)."""
def dare(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: Optional[ArrayLike] = None,
    S: Optional[ArrayLike] = None,
    E: Optional[ArrayLike] = None,
    *,
    stabilizing: bool = True,
    method: Optional[str] = None,
) -> Xlg:
    """(X, L, G): python-control's dare; G = (B'XB + R)^-1 (B'XA + S')."""
def _solve_are(
    a: ArrayLike,
    b: ArrayLike,
    q: ArrayLike,
    r: ArrayLike,
    e: Optional[ArrayLike],
    s: Optional[ArrayLike],
    balanced: bool,
    discrete: bool,
) -> npt.NDArray[np.float64]: ...
def _solve_lyapunov(kind: str, a: ArrayLike, q: ArrayLike, b: Optional[ArrayLike] = None) -> npt.NDArray[np.float64]: ...
def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, N: Optional[ArrayLike] = None) -> Gain:
    """(K, X, E): u = -K x, E = eig(A - B K)."""
def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, N: Optional[ArrayLike] = None) -> Gain: ...
def lqe(A: ArrayLike, G: ArrayLike, C: ArrayLike, QN: ArrayLike, RN: ArrayLike, NN: Optional[ArrayLike] = None) -> Gain:
    """(L, P, E): steady-state Kalman gain, E = eig(A - L C)."""
def dlqe(A: ArrayLike, G: ArrayLike, C: ArrayLike, QN: ArrayLike, RN: ArrayLike, NN: Optional[ArrayLike] = None) -> Gain: ...
def lyap(
    A: ArrayLike, Q: ArrayLike, C: Optional[ArrayLike] = None, E: Optional[ArrayLike] = None, *, method: Optional[str] = None
) -> npt.NDArray[np.float64]:
    """X with A X + X A' + Q = 0; A X + X Q + C = 0 with C; A X E' + E X A' + Q = 0 with E."""
def dlyap(
    A: ArrayLike, Q: ArrayLike, C: Optional[ArrayLike] = None, E: Optional[ArrayLike] = None, *, method: Optional[str] = None
) -> npt.NDArray[np.float64]:
    """X with A X A' - X + Q = 0; A X Q' - X + C = 0 with C; A X A' - E X E' + Q = 0 with E."""
def gram(A: ArrayLike, BC: ArrayLike, type: str, *, discrete: bool = False) -> npt.NDArray[np.float64]:
    """Controllability ("c"), observability ("o") Gramian, or its upper Cholesky factor ("cf", "of": W = R'R)."""
def coupled_pole_placement(
    plant: StateSpace, modes: Sequence[int], *, damping: Union[float, Sequence[float], None] = None, pole_tol: Optional[float] = None
) -> StateFeedback: ...
def coupled_lqr(plant: StateSpace, modes: Sequence[int], *, R: Union[float, Sequence[float], None] = None) -> StateFeedback:
    """LQR with Q = 1/2 blockdiag(Omega^2, I)."""
def kalman(
    plant: StateSpace,
    modes: Sequence[int],
    *,
    process_noise: Union[float, Sequence[float], None] = None,
    sensor_noise: Union[float, Sequence[float], None] = None,
) -> Observer: ...
def lsim(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, U: ArrayLike, T: ArrayLike, *, X0: Optional[ArrayLike] = None, method: str = "foh"
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Native part of modalspace.lsim: (y (n_t, p), x (n_t, n)); U linear between samples except for "zoh"."""
def read_model(path: Union[str, "os.PathLike[str]"], strict: bool = False) -> Tuple[ModalModel, dict[str, Any]]:
    """(model, report): format, mass normalisation, coordinate systems, notes, incomplete.

    A file with fewer records than its own structure implies (truncated) is read
    with a UserWarning per shortfall (also in report["incomplete"]); strict=True
    raises InputError instead."""
def cli_main(argv: Sequence[str], *, handle_interrupts: bool = False) -> int:
    """The CLI in this process; with handle_interrupts (the console script), SIGINT/SIGTERM exit 130 after removing
    the staging folder of --out."""

# --- simulation, FRF and the runtime controller (issue 6) -------------------

class Signal:
    """A scalar input signal w(t) (N or N m), zero before its start time t0_s (s)."""

    @staticmethod
    def step(amplitude_n: float = 1.0, *, t0_s: float = 0.0) -> "Signal":
        """amplitude_n (N) from t0_s (s) on."""
    @staticmethod
    def impulse(area_ns: float = 1.0, *, t0_s: float = 0.0) -> "Signal":
        """Dirac impulse of area_ns (N s) at t0_s, applied exactly as a jump of the modal velocities."""
    @staticmethod
    def sine(frequency_hz: float, amplitude_n: float = 1.0, *, phase_rad: float = 0.0, t0_s: float = 0.0) -> "Signal":
        """amplitude_n sin(2 pi frequency_hz (t - t0_s) + phase_rad)."""
    @staticmethod
    def chirp(
        f0_hz: float, f1_hz: float, duration_s: float, amplitude_n: float = 1.0, *, kind: str = "linear", t0_s: float = 0.0
    ) -> "Signal":
        """Swept sine f0_hz -> f1_hz over duration_s; kind "linear" or "log"."""
    @staticmethod
    def sampled(values: ArrayLike, dt_s: float, *, t0_s: float = 0.0) -> "Signal":
        """(n,) samples (N) at t0_s + i dt_s, linear between samples, last value held."""
    @staticmethod
    def white_noise(psd_n2s: float, sample_time_s: float, *, seed: int = 0) -> "Signal":
        """Band-limited white noise, PSD psd_n2s (N^2 s), held over sample_time_s; seeded."""
    def __call__(self, t: ArrayLike) -> npt.NDArray[np.float64]:
        """(n,) values (N) at times t (s)."""

class RuntimeController:
    """The firmware's discrete modal observer controller (predictor form), one step per sample.

    u = clip(-K x_hat, u_min_n, u_max_n); e = y - Cd x_hat - Dd u; x_hat <- Ad x_hat + Bd u + Ld e.

    Threads: one controller steps one loop at a time. step, run, reset, estimate, set_estimate
    (and simulate with it) while another thread is inside one of them raise ModalSpaceError
    ("in use by another thread"); build one controller per thread. Non-finite matrices (Ld)
    are refused with InputError naming the matrix.
    """

    def __init__(
        self,
        plant: StateSpace,
        design: Union[ImscDesign, StateFeedback],
        *,
        sample_time_s: float,
        observer: Optional[Observer] = None,
        observer_factor: Optional[float] = None,
        Ld: Optional[ArrayLike] = None,
        u_min_n: Union[float, ArrayLike, None] = None,
        u_max_n: Union[float, ArrayLike, None] = None,
        pole_tol: Optional[float] = None,
    ) -> None: ...
    def step(self, y: ArrayLike) -> npt.NDArray[np.float64]:
        """(n_sensors,) measurements -> (n_actuators,) forces (N)."""
    def run(self, Y: ArrayLike) -> npt.NDArray[np.float64]:
        """(n_samples, n_sensors) -> (n_samples, n_actuators) forces (N)."""
    def reset(self) -> None: ...
    @property
    def estimate(self) -> npt.NDArray[np.float64]:
        """(2 m,) x_hat used by the next step."""
    def set_estimate(self, x_hat: ArrayLike) -> None: ...
    @property
    def sample_time_s(self) -> float: ...
    @property
    def modes(self) -> list[int]: ...
    @property
    def Ad(self) -> npt.NDArray[np.float64]:
        """(2 m, 2 m) exp(A_o Ts)."""
    @property
    def Bd(self) -> npt.NDArray[np.float64]:
        """(2 m, n_actuators) zero-order hold."""
    @property
    def Ld(self) -> npt.NDArray[np.float64]:
        """(2 m, n_sensors) predictor-form gain."""
    @property
    def Cd(self) -> npt.NDArray[np.float64]:
        """(n_sensors, 2 m)."""
    @property
    def Dd(self) -> npt.NDArray[np.float64]:
        """(n_sensors, n_actuators)."""
    @property
    def K(self) -> npt.NDArray[np.float64]:
        """(n_actuators, 2 m)."""
    @property
    def u_min_n(self) -> npt.NDArray[np.float64]: ...
    @property
    def u_max_n(self) -> npt.NDArray[np.float64]: ...
    @property
    def n_inputs(self) -> int: ...
    @property
    def n_outputs(self) -> int: ...
    @property
    def n_states(self) -> int: ...
    def to_dict(self) -> dict[str, Any]: ...

def simulate(
    plant: StateSpace,
    *,
    dt_s: float,
    duration_s: Optional[float] = None,
    n_steps: Optional[int] = None,
    disturbances: Any = None,
    controller: Union[None, ImscDesign, StateFeedback, RuntimeController] = None,
    observer: Optional[Observer] = None,
    solver: str = "rk4",
    x0: Optional[ArrayLike] = None,
    x_hat0: Optional[ArrayLike] = None,
    decimation: int = 1,
    sensor_noise: Union[float, ArrayLike, None] = None,
    actuator_noise_n: Union[float, ArrayLike, None] = None,
    seed: int = 0,
    u_min_n: Union[float, ArrayLike, None] = None,
    u_max_n: Union[float, ArrayLike, None] = None,
    keep_states: bool = True,
    outputs: Optional[Sequence[Tuple[int, str, str]]] = None,
    model: Optional[ModalModel] = None,
    prefilter: Optional[ArrayLike] = None,
) -> dict[str, Any]:
    """Native part of modalspace.simulate: a dict of t (n,), y, u, w, x, x_hat (n, .) arrays and names."""
def frf(
    system: Any,
    frequencies_hz: ArrayLike,
    *,
    controller: Union[None, ImscDesign, StateFeedback] = None,
    observer: Optional[Observer] = None,
    input: str = "disturbance",
    output: str = "sensors",
    method: str = "auto",
) -> dict[str, Any]:
    """Native part of modalspace.frf: re, im (n_f, n_out, n_in), output_names, input_names, route."""
def placement(
    model: ModalModel,
    targets: Sequence[int],
    *,
    k: int = 1,
    residual: Optional[Sequence[int]] = None,
    candidates: Optional[Sequence[Tuple[int, str]]] = None,
    role: str = "actuator",
    quantity: str = "displacement",
    method: str = "relaxed",
    criterion: str = "geometric_mean",
    spillover_weight: float = 0.25,
) -> dict[str, Any]:
    """Closed-form Gramian placement: nodes, dofs, score per candidate, chosen_nodes, chosen_dofs, measure, upper_bound."""
def butter_sos(
    order: int, cutoff_hz: Union[float, Tuple[float, float]], *, fs_hz: float, btype: str = "lowpass"
) -> npt.NDArray[np.float64]:
    """Digital Butterworth "lowpass" (cutoff_hz, Hz) or "bandpass" ((low_hz, high_hz)), rows [b0, b1, b2, 1, a1, a2]
    with the response of scipy.signal.butter(order, cutoff_hz, btype, output="sos", fs=fs_hz)."""
def allocate(B_L: ArrayLike, f: ArrayLike, F_max: ArrayLike, *, method: str = "qp") -> npt.NDArray[np.float64]:
    """Forces (N) argmin ||B_L F - f|| with |F_i| <= F_max ("qp", clarabel) or clamp(pinv(B_L) f) ("saturation")."""
def force_limited_design(
    plant: StateSpace,
    modes: Sequence[int],
    limit_n: float,
    *,
    disturbances: Any,
    dt_s: float,
    duration_s: float,
    family: str = "imsc_optimal",
    r_range: Tuple[float, float] = (1e-9, 1.0),
    damping_range: Tuple[float, float] = (0.01, 0.99),
    solver: str = "rk4",
    tolerance: float = 1e-3,
    allow_inexact: bool = False,
) -> Dict[str, Any]:
    """Most aggressive design of `family` ("lqr", "imsc_optimal", "imsc_damping") whose simulated
    peak actuator force (N) stays within limit_n; bisection on simulated peaks. Returns parameter,
    K, peak_force_n, rms_force_n, peak_output, max_real_part (1/s), exceeding, simulations."""
    ...
def closed_loop_filtered(
    plant: StateSpace,
    modes: Sequence[int],
    K: ArrayLike,
    L: ArrayLike,
    *,
    order: int,
    cutoff_hz: Union[float, Tuple[float, float]],
    btype: str = "lowpass",
) -> ClosedLoop:
    """closed_loop with the analog Butterworth filter on every sensor before the observer (spillover with a prefilter)."""
class RobustProblem:
    """One loop (controller + observer as designed on the nominal plant) and an
    uncertainty description; the numerics behind modalspace.robustness. Picklable
    (to_bytes / from_bytes), so that Dask workers can receive it."""

    def __init__(
        self,
        plant: StateSpace,
        controller: Union[ImscDesign, StateFeedback],
        observer: Optional[Observer] = None,
        *,
        uncertainty: Optional[Mapping[str, Any]] = None,
        prefilter: Optional[Mapping[str, Any]] = None,
        controlled: Optional[Sequence[int]] = None,
        disturbance: int = 0,
        sensor: int = 0,
        reductions: bool = True,
        shift_range: Tuple[float, float] = (0.5, 2.0),
        threads: int = 0,
        sample_time_s: Optional[float] = None,
    ) -> None: ...
    def margins(self) -> Dict[str, Any]:
        """frequency_shift (low, high) factors (nan: none in shift_range), per_mode_shift,
        delay_s (s), gain_db per actuator (low_db, high_db), disk, disk_per_actuator,
        stable, max_real_part (1/s) of the nominal loop."""
    def samples(self, seed: int, start: int, count: int) -> Dict[str, npt.NDArray[Any]]:
        """Samples start .. start + count of the stream `seed` (index, seed, max_real_part 1/s,
        delay_s, stable, reductions_db (count, n_controlled)); the GIL is released."""
    def summarize(self, seed: int, samples: Mapping[str, npt.NDArray[Any]]) -> Dict[str, Any]:
        """probability_unstable, confidence_95 (Wilson), percentiles, worst."""
    def worst_case(self, seed: int) -> Dict[str, Any]:
        """Compass search over the uncertainty box from the perturbation of sample `seed`."""
    def perturbation(self, seed: int) -> Dict[str, Any]: ...
    def sample_eigenvalues(self, seed: int) -> npt.NDArray[np.complex128]:
        """Closed-loop eigenvalues (1/s) of sample `seed`, bit for bit as samples() computed them."""
    def closed_matrix(self, seed: Optional[int] = None) -> npt.NDArray[np.float64]:
        """The closed-loop A of sample `seed` (None: the nominal loop)."""
    @property
    def controlled(self) -> list[int]: ...
    @property
    def modes(self) -> list[int]: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes, actuators: Sequence[str]) -> "RobustProblem": ...
