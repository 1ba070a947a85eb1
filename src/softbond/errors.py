"""The package's own exception types.

Every error softbond raises on bad input is a :class:`SoftbondError`; the
subclasses also derive from the built-in type a caller would expect
(``ValueError`` for bad values, ``RuntimeError`` for a solver that cannot go
on), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "DataFileError",
    "OptionalDependencyError",
    "ParameterError",
    "SoftbondError",
    "SoftbondWarning",
    "SolverError",
    "warn",
]


class SoftbondError(Exception):
    """Base class of every error raised by softbond on purpose.

    Besides its message, an error about one value carries it as data:

    Attributes
    ----------
    key : str or None
        What was refused: a parameter name (``"u_ws"``), or a file's dotted
        key path (``"bonds.u_ws"``, ``"segment[0].kind"``).
    value : object
        The value refused (None when there is none, or it is not known).
    reason : str
        What is wrong and what is allowed, without the name (``"must be
        finite and > 0; got -1.0"``); the message itself when not given.
    source : str or None
        The file (or "command line") the value came from, if any.
    """

    def __init__(self, message: str = "", *, key: str | None = None, value: object = None,
                 reason: str | None = None, source: str | None = None) -> None:
        super().__init__(message)
        self.key = key
        self.value = value
        self.reason = message if reason is None else reason
        self.source = source


class ParameterError(SoftbondError, ValueError):
    """A parameter or argument is out of its allowed range or of the wrong kind."""


class ConfigError(SoftbondError, ValueError):
    """A parameter or protocol file is malformed (names the file and the key)."""


class DataFileError(SoftbondError, ValueError):
    """A measured-data file is malformed (names the file, the line and the problem)."""


class SolverError(SoftbondError, RuntimeError):
    """A numerical solver cannot go on; the message says why."""


class OptionalDependencyError(SoftbondError, ImportError):
    """An optional package is missing; the message names the extra that
    installs it (``pip install 'softbond[pandas]'``)."""


class SoftbondWarning(UserWarning):
    """A result or input that is legal but questionable (for example molecular
    parameters that do not give the fitted scales); never raised, only warned."""


def warn(message: str, category: type[Warning] = SoftbondWarning) -> None:
    """Issue a warning that points at the first line outside softbond (the
    caller's), however deep in the package it was raised."""
    import os
    import sys
    import warnings

    package = os.path.dirname(os.path.abspath(__file__)) + os.sep
    level, frame = 2, sys._getframe(1)
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package):
        frame = frame.f_back
        level += 1
    warnings.warn(category(message), stacklevel=level)
