"""modalspace: active vibration control of flexible structures in modal space.

Modal data (natural frequencies, damping ratios, mass-normalised mode shapes
at the user's nodes) in; the modal state space, controller and observer
design, simulation and analysis out. The numerics run in Rust (modal-core).

Units: frequencies in Hz where a name says ``_hz``, otherwise rad/s; forces
in N, moments in N m, displacements in m; mode shapes mass-normalised
(1/sqrt(kg)). Nodes are addressed by the user's node ids, DOFs by the labels
``x, y, z, rx, ry, rz``; modes by their 1-based mode numbers.
"""

from ._native import (
    ClosedLoop,
    ImscDesign,
    StateFeedback,
    ModalModel,
    Observer,
    StateSpace,
    __version__,
    care,
    closed_loop,
    coupled_lqr,
    coupled_pole_placement,
    dare,
    dlyap,
    imsc_optimal,
    imsc_pole_placement,
    kalman,
    luenberger,
    lyap,
    pbh,
    place,
    place_observer,
    read_model,
)
from ._native import RuntimeController, Signal
from ._conventions import ctrb, dlqe, dlqr, gram, lqe, lqr, lsim, obsv
from .errors import ComputationError, InputError, LinAlgError, ModalSpaceError
from .results import FrequencyResponse, SimulationResult, frf, simulate

simply_supported_beam = ModalModel.simply_supported_beam
fe_beam = ModalModel.fe_beam

__all__ = [
    "ModalModel",
    "StateSpace",
    "ImscDesign",
    "Observer",
    "ClosedLoop",
    "place",
    "place_observer",
    "ctrb",
    "obsv",
    "pbh",
    "imsc_pole_placement",
    "imsc_optimal",
    "luenberger",
    "closed_loop",
    "StateFeedback",
    "care",
    "dare",
    "lqr",
    "dlqr",
    "lqe",
    "dlqe",
    "lyap",
    "dlyap",
    "gram",
    "coupled_pole_placement",
    "coupled_lqr",
    "kalman",
    "lsim",
    "read_model",
    "ModalSpaceError",
    "InputError",
    "ComputationError",
    "LinAlgError",
    "simply_supported_beam",
    "fe_beam",
    "__version__",
    "Signal",
    "RuntimeController",
    "simulate",
    "SimulationResult",
    "frf",
    "FrequencyResponse",
]

# Beyond the thesis (issue 8): placement, prefilters, allocation.
from ._native import allocate, butter_sos, force_limited_design, placement  # noqa: E402

__all__ += ["placement", "butter_sos", "allocate", "force_limited_design"]

from ._native import closed_loop_filtered  # noqa: E402

__all__ += ["closed_loop_filtered"]

# Robustness to model error (issue 14).
from ._native import RobustProblem  # noqa: E402
from .robust import RobustnessResult, robustness  # noqa: E402

__all__ += ["robustness", "RobustnessResult", "RobustProblem"]

# Matrix equations in SciPy's form (issue 17): modalspace.linalg.
from . import linalg  # noqa: E402

__all__ += ["linalg"]
