"""Exceptions raised by modalspace.

Every error the Rust core reports arrives as a subclass of
:class:`ModalSpaceError`: :class:`InputError` (also a ``ValueError``) when the
input is at fault, :class:`ComputationError` (also a ``RuntimeError``) when a
computation fails on valid input. Wrong argument types raise ``TypeError``
and wrong array shapes ``ValueError``, naming the argument.
"""


class ModalSpaceError(Exception):
    """Base class of modalspace's errors."""


class InputError(ModalSpaceError, ValueError):
    """The input is invalid: unknown node or DOF, NaN, bad damping, ..."""


class ComputationError(ModalSpaceError, RuntimeError):
    """A computation failed on valid input (no convergence, no stabilising solution, ...)."""
