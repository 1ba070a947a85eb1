"""The one checker of softbond's TOML files (parameter files, protocol files, sweep specs).

A table is described by a tuple of :class:`Key` (name, kind, range, required
or default, what it is); :func:`read_table` checks a parsed TOML table against
it and returns its values, with the defaults filled in. Every refusal is a
:class:`~softbond.errors.ConfigError` worded one way::

    FILE: TABLE.KEY: what is wrong; what is allowed

with the key written as a TOML dotted path (``bonds.u_w``,
``quantities.steady.V_hat``, ``segment[0].kind``), an unknown key answered
with a suggestion (``did you mean 'dt'?``) and the allowed keys. Numbers go
through the package's one argument checker (:mod:`softbond._checks`), so a
range reads the same in a file's message as in a function's.

The readers keep only what is particular to their format (units, the preset,
which keys exclude each other); the rest is here.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .._checks import _short, as_int, as_real, check_range
from ..errors import ConfigError, ParameterError, warn
from .catalog import quantities

__all__ = ["Key", "check_keys", "deprecated", "did_you_mean", "fail", "join", "number",
           "numbers_list", "read_table", "table"]

def fail(source: str, where: str, reason: str, value: Any = None) -> ConfigError:
    """The error for *where* (a dotted key, or "" for the whole file) in *source*;
    the key path, the value and the reason travel as the error's attributes."""
    return ConfigError(f"{source}: {where}: {reason}" if where else f"{source}: {reason}",
                       key=where or None, value=value, reason=reason, source=source)


def join(where: str, key: str | int) -> str:
    """The dotted path of *key* inside the table at *where* (``[i]`` for an index)."""
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def did_you_mean(name: str, allowed: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of *allowed*, or ""."""
    close = difflib.get_close_matches(str(name), list(allowed), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_keys(source: str, where: str, data: Mapping[str, Any],
               allowed: Sequence[str]) -> None:
    """Refuse the first key of *data* that is not in *allowed*."""
    for key in data:
        if key not in allowed:
            kind = "table" if isinstance(data[key], Mapping) and not where else "key"
            raise fail(source, join(where, key),
                       f"unknown {kind}{did_you_mean(key, allowed)}; allowed"
                       f"{' in ' + where if where else ''}: {', '.join(allowed)}")


def table(source: str, where: str, value: Any) -> dict[str, Any]:
    """*value* (the TOML value at *where*) as a table, or ConfigError."""
    if not isinstance(value, Mapping):
        raise fail(source, where, f"must be a table ([{where}]); got {_short(value)}")
    return dict(value)


def number(source: str, where: str, value: Any, *, positive: bool = False,
           nonneg: bool = False, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False, hi_open: bool = False, finite: bool = True) -> float:
    """A TOML number (not a bool, not a string) as a float in the given range.

    NaN is always refused, ±inf unless ``finite=False``; the range is checked
    by :func:`softbond._checks.check_range` and worded as there.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise fail(source, where, f"must be a number (a plain number, dimensionless); got "
                                  f"{_short(value)}")
    if isinstance(value, int) and abs(value) > 2 ** 1024:
        raise fail(source, where, "must be finite; got an integer too large for a float")
    try:
        v = as_real(value, where)
    except ParameterError as exc:
        raise fail(source, where, exc.reason, value) from None
    if finite and not math.isfinite(v):
        raise fail(source, where, f"must be finite; got {value!r}")
    if positive:
        lo, lo_open = 0.0, True
    elif nonneg:
        lo, lo_open = 0.0, False
    try:
        check_range(v, where, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, finite=False)
    except ParameterError as exc:
        raise fail(source, where, exc.reason, value) from None
    return v


def integer(source: str, where: str, value: Any, *, lo: int | None = None,
            hi: int | None = None) -> int:
    """A TOML integer in [lo, hi], or ConfigError (through _checks.as_int)."""
    try:
        return as_int(value, where, lo=lo, hi=hi)
    except ParameterError as exc:
        raise fail(source, where, exc.reason, value) from None


def numbers_list(source: str, where: str, value: Any, *, allow_empty: bool = False,
                 distinct: bool = False, **ranges: Any) -> tuple[float, ...]:
    """A TOML array of numbers, each checked by :func:`number` (``where[i]`` in messages)."""
    if not isinstance(value, list):
        raise fail(source, where, f"must be a list of numbers; got {_short(value)}")
    if not value and not allow_empty:
        raise fail(source, where, "must be a non-empty list of numbers; got []")
    out = tuple(number(source, join(where, i), v, **ranges) for i, v in enumerate(value))
    if distinct and len(set(out)) != len(out):
        raise fail(source, where, "values must be distinct")
    return out


@dataclass(frozen=True)
class Key:
    """One key of a TOML table.

    Attributes
    ----------
    name : str
    kind : str
        ``"number"``, ``"integer"``, ``"numbers"`` (an array of numbers),
        ``"string"``, ``"table"`` or ``"any"`` (read by *read*).
    what : str
        What the value is, with its unit or "dimensionless", for the
        message of a missing key.
    required : bool
    default : Any
        The value when the key is absent (None: left out of the result).
    choices : tuple of str
        The allowed strings (``kind="string"``).
    ranges : dict
        Keyword arguments of :func:`number` (``positive``, ``lo``, ...) or
        of :func:`integer` (``lo``, ``hi``), and for ``"numbers"``
        ``allow_empty`` and ``distinct``.
    read : callable, optional
        ``read(source, where, value)``: a reader of its own (units, say).
    """

    name: str
    kind: str = "number"
    what: str = ""
    required: bool = False
    default: Any = None
    choices: tuple[str, ...] = ()
    ranges: Mapping[str, Any] | None = None
    read: Callable[[str, str, Any], Any] | None = None

    def value(self, source: str, where: str, value: Any) -> Any:
        """The checked *value* of this key (at the dotted path *where*)."""
        opts = dict(self.ranges or {})
        if self.read is not None:
            return self.read(source, where, value)
        if self.kind == "number":
            return number(source, where, value, **opts)
        if self.kind == "integer":
            return integer(source, where, value, **opts)
        if self.kind == "numbers":
            return numbers_list(source, where, value, **opts)
        if self.kind == "table":
            return table(source, where, value)
        if self.kind == "string":
            if not isinstance(value, str):
                what = f"{self.what} (a string)" if self.what else "a string"
                raise fail(source, where, f"must be {what}; got {_short(value)}")
            if self.choices and value not in self.choices:
                allowed = ", ".join(repr(c) for c in self.choices)
                raise fail(source, where, f"must be one of {allowed}; got {value!r}"
                                          f"{did_you_mean(value, self.choices)}")
            return value
        return value


def read_table(source: str, where: str, data: Any, keys: Sequence[Key]) -> dict[str, Any]:
    """Check the table *data* (at dotted path *where*) against *keys*.

    Returns key -> checked value for every key given, plus the defaults
    (those not None) of the keys not given, in the order of *keys*.

    Raises
    ------
    ConfigError
        An unknown key (with a suggestion), a missing required key (saying
        what it is), a value of the wrong type or out of range.
    """
    data = table(source, where, data) if where else dict(data)
    check_keys(source, where, data, tuple(k.name for k in keys))
    out: dict[str, Any] = {}
    for key in keys:
        path = join(where, key.name)
        if key.name in data:
            out[key.name] = key.value(source, path, data[key.name])
        elif key.required:
            raise fail(source, path, f"missing ({key.what})" if key.what else "missing")
        elif key.default is not None:
            out[key.name] = key.default
    return out


def deprecated(source: str, old: str, new: str) -> None:
    """Warn (SoftbondWarning) that the key *old* is now spelled *new*."""
    warn(f"{source}: {old} is deprecated; write {new} (read as {new} this time)")


def catalog_key(q) -> Key:
    """The key of a catalog row in a file: its kind's TOML type (numbers read
    here, their ranges checked once, where the value is used)."""
    if q.kind == "choice":
        return Key(q.name, "string", what=q.description)
    if q.kind == "integer":
        return Key(q.name, "integer", what=q.description)
    return Key(q.name, ranges={"finite": False}, what=q.description)


def bond_keys() -> tuple[Key, ...]:
    """The keys of a ``[bonds]`` table: the catalog's ``bonds`` rows (the
    fields of :class:`~softbond.inputs.params.StrongBondParams` and ``u_s``,
    which sets u_ws = u_w/u_s); their ranges are the rows' own."""
    return tuple(catalog_key(q) for q in quantities("bonds"))


def read_bonds(source: str, where: str, data: Any, base):
    """The ``[bonds]`` table at *where* applied to the parameters *base*.

    Returns
    -------
    values : dict
        The values given (key -> float, int or str).
    params : StrongBondParams
        *base* with them replaced (u_s sets u_ws = u_w/u_s).

    Raises
    ------
    ConfigError
        An unknown key, a value of the wrong type, or a parameter out of its
        range (the error's key path names it).
    """
    values = read_table(source, where, data, bond_keys())
    if not values:
        return values, base
    try:
        return values, base.replace(_source=f"[{where}]", **values)
    except ParameterError as exc:
        if exc.key in values:
            raise fail(source, join(where, exc.key), str(exc), exc.value) from None
        raise fail(source, where, str(exc), exc.value) from None


def time_key(source: str, where: str, data: Mapping[str, Any], key: str, *,
             required: bool) -> str | None:
    """Which of *key* (a time in tau_w) and *key*_relax (the same in kappa
    t_hat = t/t*) the table at *where* gives: one of them (or none, unless
    *required*), never both."""
    given = [k for k in (key, f"{key}_relax") if k in data]
    what = f"{key} (tau_w) or {key}_relax (kappa t_hat = t/t*)"
    if len(given) > 1:
        raise fail(source, join(where, key), f"give {what}, not both")
    if required and not given:
        raise fail(source, join(where, key), f"missing: give {what}")
    return given[0] if given else None
