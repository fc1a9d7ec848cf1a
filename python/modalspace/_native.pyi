"""Type stubs of the Rust extension (shapes and units in the docstrings)."""

from typing import Any, Mapping, Optional, Sequence, Tuple, Union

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

def cli_main(argv: Sequence[str]) -> int: ...
