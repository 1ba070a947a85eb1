"""The one argument checker of softbond's public functions.

Like numpy.polynomial's ``polyutils.as_series``: every public function turns
its numeric arguments into floats or float arrays here, so that each check
and its message exist once. A refused argument raises
:class:`~softbond.errors.ParameterError` naming the argument (and what it
is) and what is allowed, never numpy's own ``TypeError``/``ValueError``.

Accepted: Python and numpy reals, lists and tuples of them, integer and
float arrays, 0-d arrays, pandas Series (anything ``np.asarray`` turns into
a real array), masked arrays with nothing masked. Refused: ``None``,
strings and bytes, booleans, complex numbers (no silent cast to real),
dates and time spans (``np.datetime64``, ``np.timedelta64``: give the
number in the unit asked for), arbitrary objects, ragged lists, integers
beyond the float range, NaN (always) and, unless allowed, ±inf. A masked
array with masked values is refused, never silently unmasked (``np.asarray``
would compute with the hidden values): what a masked value should mean
(drop the point, fill it) depends on the argument, so the caller says so.

Ranges are given as ``lo``/``hi`` with ``lo_open``/``hi_open`` (open ends
by default at 0 for ``positive``); the message says the range in words.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import ParameterError

__all__ = ["as_float_array", "as_int", "as_real", "as_real_array", "check_range", "describe",
           "is_real_scalar"]


def _error(label: str, reason: str, *more: str) -> ParameterError:
    """ParameterError "*label* *reason*", the reason (what is wrong and what is
    allowed, without the name) kept as data for readers that name the value
    their own way (a file's key path)."""
    reason = reason + "".join(more)
    return ParameterError(f"{label} {reason}", key=label, reason=reason)


def describe(name: str, what: str | None = None) -> str:
    """``name (what)`` for a message, or just the name."""
    return f"{name} ({what})" if what else name


def _short(value: Any, limit: int = 60) -> str:
    """repr of *value* for a message, cut to about *limit* characters (the one
    home of this cut: the TOML checker and the unit parser use it too)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 3]}... ({len(text)} characters)"


def _range_text(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool,
                finite: bool) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    text = " and ".join(parts)
    if finite:
        text = f"finite and {text}" if text else "finite"
    return text or "a real number"


def _refuse_kind(value: Any, label: str, plural: bool) -> ParameterError:
    kind = "a real number or an array of real numbers" if plural else "a real number"
    if isinstance(value, (complex, np.complexfloating)) or (
            isinstance(value, np.ndarray) and value.dtype.kind == "c"):
        why = "complex values are not accepted (no silent cast to real)"
        return _error(label, f"must be {kind}; got {_short(value)}: {why}")
    if value is None:
        return _error(label, f"must be {kind} and is required; got None")
    return _error(label, f"must be {kind}; got {type(value).__name__} "
                          f"{_short(value)}")


def is_real_scalar(x: Any) -> bool:
    """True for a Python or numpy real number that is not a bool (nor a numpy
    time span: ``np.timedelta64`` derives from ``np.signedinteger``)."""
    return isinstance(x, (numbers.Real, np.integer, np.floating)) and not isinstance(
        x, (bool, np.bool_, np.timedelta64))


def _holds(seq: list | tuple, kinds: tuple[type, ...]) -> bool:
    return any(isinstance(x, kinds) or (isinstance(x, (list, tuple)) and _holds(x, kinds))
               for x in seq)


def _refuse_masked(value: np.ma.MaskedArray, label: str) -> None:
    """A masked array is taken for its data only when nothing is masked: a masked
    value is never silently unmasked (np.asarray would), nor dropped or filled,
    whose meaning depends on the argument; the message says how to do either."""
    mask = np.ma.getmaskarray(value)
    if mask.any():
        first = int(np.flatnonzero(mask.ravel())[0])
        where = "" if mask.ndim == 0 else f" (first at flat index {first})"
        raise ParameterError(
            f"{label} must be unmasked real numbers; got a masked array with "
            f"{int(mask.sum())} masked value(s){where}, which softbond does not unmask: drop "
            "them (a.compressed(), or keep the points where the mask is False) or fill them "
            "(a.filled(value)) first")


def _float_array(value: Any, label: str) -> NDArray[np.float64]:
    """*value* as a float64 array, refusing what is not real numbers."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_, dict, set)):
        raise _refuse_kind(value, label, True)
    if isinstance(value, np.ma.MaskedArray):
        _refuse_masked(value, label)
        value = value.data
    if isinstance(value, (list, tuple)):
        if _holds(value, (bool, np.bool_)):  # numpy would make it 0/1
            raise _error(label, "must be real numbers; got a boolean in ", _short(value))
        if _holds(value, (np.ma.MaskedArray,)):  # numpy would make a masked element NaN
            raise _error(label, "must be real numbers; got a masked value in ", _short(value),
                         " (softbond does not unmask it)")
    try:
        arr = np.asarray(value)
    except Exception:  # ragged lists, objects whose __array__ fails, ...
        raise _refuse_kind(value, label, True) from None
    kind = arr.dtype.kind
    if kind == "O":
        flat = arr.ravel()
        if not all(is_real_scalar(x) for x in flat):
            bad = next(x for x in flat if not is_real_scalar(x))
            raise _refuse_kind(bad if arr.ndim else value, label, True)
        try:
            return np.array([float(x) for x in flat], dtype=np.float64).reshape(arr.shape)
        except OverflowError:
            raise _error(label, "must be a real number; got an integer too large "
                                 "for a float") from None
    if kind not in "iuf":
        raise _refuse_kind(value, label, True)
    return arr.astype(np.float64, copy=False)


def check_range(arr: NDArray[np.float64] | float, label: str, *, lo: float | None = None,
                hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
                finite: bool = True, reason: str = "") -> None:
    """Raise ParameterError naming *label* for the first value of *arr* out of range."""
    a = np.asarray(arr, dtype=np.float64)
    if np.isnan(a).any():
        raise _error(label, "must be a number; got NaN")
    bad = np.zeros(a.shape, dtype=bool)
    if finite:
        bad |= ~np.isfinite(a)
    if lo is not None:
        bad |= (a <= lo) if lo_open else (a < lo)
    if hi is not None:
        bad |= (a >= hi) if hi_open else (a > hi)
    if bad.any():
        first = float(a[bad].flat[0])
        allowed = _range_text(lo, hi, lo_open, hi_open, finite)
        where = "" if a.ndim == 0 else " (first at flat index " \
            f"{int(np.flatnonzero(bad.ravel())[0])})"
        err = _error(label, f"must be {allowed}{reason}; got {first!r}{where}")
        err.value = first
        raise err


def as_real(value: Any, name: str, what: str | None = None, *, positive: bool = False,
            lo: float | None = None, hi: float | None = None, lo_open: bool = False,
            hi_open: bool = False, finite: bool = False, reason: str = "") -> float:
    """*value* as a Python float, or ParameterError naming *name*.

    Parameters
    ----------
    value : real scalar (Python or numpy number, 0-d array)
    name, what : str
        The argument's name and, optionally, what it is (for the message).
    positive : bool
        Shorthand for ``lo=0, lo_open=True``.
    lo, hi, lo_open, hi_open : range, closed ends unless open
    finite : bool
        Refuse ±inf (NaN is always refused).
    reason : str
        Appended to the range in the message (e.g. " (E1 is real only there)").
    """
    label = describe(name, what)
    if is_real_scalar(value):
        try:
            v = float(value)
        except OverflowError:
            raise _error(label, "must be a real number; got an integer too large "
                                 "for a float") from None
    else:
        arr = _float_array(value, label) if isinstance(value, np.ndarray) else None
        if arr is None or arr.ndim != 0:
            if arr is not None:
                raise _error(label, f"must be a single real number; got an array "
                                     f"of shape {arr.shape}")
            raise _refuse_kind(value, label, False)
        v = float(arr)
    if positive:
        lo, lo_open = 0.0, True
    check_range(v, label, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, finite=finite,
                reason=reason)
    return v


def as_real_array(value: Any, name: str, what: str | None = None, *,
                  positive: bool = False, lo: float | None = None, hi: float | None = None,
                  lo_open: bool = False, hi_open: bool = False, finite: bool = False,
                  reason: str = "") -> NDArray[np.float64]:
    """*value* (a real scalar or array-like) as a float64 array, or ParameterError.

    Same ranges as :func:`as_real`; a scalar gives a 0-d array.
    """
    label = describe(name, what)
    if is_real_scalar(value):
        arr = np.asarray(as_real(value, name, what), dtype=np.float64)
    else:
        arr = _float_array(value, label)
    if positive:
        lo, lo_open = 0.0, True
    check_range(arr, label, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, finite=finite,
                reason=reason)
    return arr


def as_float_array(value: Any, name: str, what: str | None = None) -> NDArray[np.float64]:
    """*value* as a float64 array with the kinds of :func:`as_real_array`, or
    ParameterError naming *name*; no range check (NaN and ±inf pass, for a
    caller that reports them in its own terms, such as a data point's index)."""
    if is_real_scalar(value):
        return np.asarray(as_real(value, name, what), dtype=np.float64)
    return _float_array(value, describe(name, what))


def as_int(value: Any, name: str, what: str | None = None, *, lo: int | None = None,
           hi: int | None = None) -> int:
    """*value* as a Python int (an integer, not a bool or a float), or ParameterError."""
    label = describe(name, what)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_, np.timedelta64)) or not isinstance(
            value, (numbers.Integral, np.integer)):
        got = "None" if value is None else f"{type(value).__name__} {_short(value)}"
        raise _error(label, f"must be an integer; got {got}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        allowed = " and ".join(t for t in (None if lo is None else f">= {lo}",
                                           None if hi is None else f"<= {hi}") if t)
        shown = str(v) if len(str(v)) <= 30 else f"an integer of {len(str(v))} digits"
        raise _error(label, f"must be an integer {allowed}; got {shown}")
    return v
