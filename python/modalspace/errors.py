"""Exceptions raised by modalspace.

Every error the Rust core reports arrives as a subclass of
:class:`ModalSpaceError`: :class:`InputError` (also a ``ValueError``) when the
input is at fault, :class:`ComputationError` (also a ``RuntimeError``) when a
computation fails on valid input. A linear-algebra failure of the matrix
equations (no stabilising Riccati solution, a singular Lyapunov operator) is
a :class:`LinAlgError`: a ``ComputationError`` that is also
``numpy.linalg.LinAlgError``, the class SciPy's and python-control's users
catch. Wrong argument types raise ``TypeError`` and wrong array shapes
``ValueError``, naming the argument as the caller wrote it.
"""

import numpy as np


class ModalSpaceError(Exception):
    """Base class of modalspace's errors."""


class InputError(ModalSpaceError, ValueError):
    """The input is invalid: unknown node or DOF, NaN, bad damping, ..."""


class ComputationError(ModalSpaceError, RuntimeError):
    """A computation failed on valid input (no convergence, no stabilising solution, ...)."""


class LinAlgError(ComputationError, np.linalg.LinAlgError):
    """A matrix equation has no (stabilising) solution or its solver failed.

    Caught by ``except ComputationError`` and by ``except numpy.linalg.LinAlgError``
    (what ``scipy.linalg.solve_continuous_are`` raises in the same case).
    """
