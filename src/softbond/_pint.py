"""The package's one pint unit registry and a strict quantity parser.

Shared by the units layer (physical systems, parameter files) and the data
reader, so a unit string means the same thing everywhere.
"""

from __future__ import annotations

import functools
import math
import numbers
from typing import Any

from .errors import ParameterError

__all__ = ["DIMENSIONS", "registry", "to_si"]

#: Dimension names used in messages -> pint dimensionality strings, and SI unit.
DIMENSIONS = {
    "stress": ("[mass] / [length] / [time] ** 2", "Pa"),
    "velocity": ("[length] / [time]", "m/s"),
    "time": ("[time]", "s"),
    "length": ("[length]", "m"),
    "stiffness": ("[mass] / [length] ** 2 / [time] ** 2", "Pa/m"),  # stress per length
    "force per length": ("[mass] / [time] ** 2", "N/m"),  # chain stiffness M
    "friction coefficient": ("[mass] / [time]", "N*s/m"),  # chain friction gamma
    "areal density": ("1 / [length] ** 2", "1/m^2"),
    "energy": ("[mass] * [length] ** 2 / [time] ** 2", "J"),
    "temperature": ("[temperature]", "K"),
    "dimensionless": ("", ""),
}


@functools.cache
def registry():
    """The shared :class:`pint.UnitRegistry` (created on first use)."""
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return ureg


def to_si(value: Any, dimension: str, name: str) -> float:
    """*value* converted to the SI unit of *dimension*, as a float.

    Accepts a string with a unit (``"0.37 mm/s"``), a :class:`pint.Quantity`,
    or a plain real number, taken to be in SI already. A wrong dimension, a
    missing or unknown unit, or a non-finite number raises
    :class:`~softbond.errors.ParameterError` naming *name* and the dimension
    expected.
    """
    dims, si = DIMENSIONS[dimension]
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a {dimension} (in {si or 'no unit'}); got {value!r}")
    if isinstance(value, numbers.Real):  # SI already: no need to load pint
        out = float(value)
    else:
        import pint

        ureg = registry()
        if isinstance(value, str):
            text = value.strip()
            if not text:
                raise ParameterError(f"{name}: empty value; expected a {dimension}")
            try:
                q = ureg.Quantity(text)
            except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError,
                    ValueError, TypeError, AttributeError, SyntaxError, KeyError,
                    AssertionError, IndexError, ZeroDivisionError, OverflowError) as exc:
                raise ParameterError(
                    f"{name}: cannot read {value!r} as a {dimension} ({exc})"
                ) from None
        elif isinstance(value, pint.Quantity):
            q = value
            if q._REGISTRY is not ureg:
                q = ureg.Quantity(q.magnitude, str(q.units))
        else:
            raise ParameterError(
                f"{name} must be a number or a quantity with a unit; got {type(value).__name__}"
            )
        if not isinstance(q, pint.Quantity):  # a bare number in a string: "3.2"
            q = ureg.Quantity(float(q), "")
        if dims and q.dimensionless and q.unitless:
            raise ParameterError(
                f"{name}: {value!r} has no unit; expected a {dimension} such as '1 {si}'"
            )
        expected = ureg.get_dimensionality(dims) if dims else ureg.get_dimensionality("")
        if q.dimensionality != expected:
            raise ParameterError(
                f"{name}: {value!r} is a {_describe(q)}, not a {dimension} (expected units of "
                f"{si or 'nothing (dimensionless)'})"
            )
        try:
            out = float(q.to(si).magnitude) if si else float(q.to("").magnitude)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{name}: cannot convert {value!r} ({exc})") from None
    if not math.isfinite(out):
        raise ParameterError(f"{name} must be finite; got {value!r}")
    return out


def _describe(q) -> str:
    for dim, (dims, _) in DIMENSIONS.items():
        if dims and q.dimensionality == registry().get_dimensionality(dims):
            return dim
    return f"quantity of dimension {q.dimensionality}"
