"""The package's one pint unit registry and a strict quantity parser.

Shared by the units layer (physical systems, parameter files) and the data
reader, so a unit string means the same thing everywhere.
"""

from __future__ import annotations

import functools
import math
import numbers
import operator
from typing import Any

from .._checks import _short
from ..errors import ParameterError

__all__ = [
    "DIMENSIONS",
    "MAX_QUANTITY_LENGTH",
    "QuantitySyntaxError",
    "describe",
    "parse_quantity",
    "registry",
    "to_si",
]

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


#: Longest quantity or unit string read (pint's parser is recursive; real
#: quantities are a few dozen characters).
MAX_QUANTITY_LENGTH = 200

#: An integer power whose result would have more bits than this is computed in
#: floating point (a float cannot hold more anyway), so ``"10**10**10 s"``
#: overflows at once instead of building a gigantic integer.
_MAX_INT_POWER_BITS = 4096


def _safe_power(left: Any, right: Any) -> Any:
    import pint

    exponent = right
    if isinstance(exponent, pint.Quantity) and exponent.unitless:
        exponent = exponent.magnitude
    base = left.magnitude if isinstance(left, pint.Quantity) else left
    if (isinstance(exponent, numbers.Integral) and isinstance(base, numbers.Integral)
            and abs(int(exponent)) * max(1, int(base).bit_length()) > _MAX_INT_POWER_BITS):
        left = left * 1.0  # OverflowError for an integer beyond the float range
        right = exponent
    return operator.pow(left, right)


_OPERATORS = {
    "**": _safe_power,
    "*": operator.mul,
    "": operator.mul,  # implicit multiplication: "kg m"
    "/": operator.truediv,
    "+": operator.add,
    "-": operator.sub,
    "%": operator.mod,
    "//": operator.floordiv,
}


class QuantitySyntaxError(ValueError):
    """A string that is not a quantity pint can read; the message says why."""


def parse_quantity(text: str):
    """*text* parsed by pint (``"0.37 mm/s"``, ``"kPa"``, ``"3.2"``).

    The grammar of :meth:`pint.UnitRegistry.parse_expression` (pint's own
    tokenizer, tree and token evaluator; without ``+/-``, which needs the
    uncertainties package), made safe for untrusted text: at most
    :data:`MAX_QUANTITY_LENGTH` characters, integer powers too large for a
    float computed in floating point (so ``"10**10**10"`` overflows at once
    instead of hanging), and every failure one exception type.

    Returns
    -------
    pint.Quantity or number
        A bare number for text without a unit.

    Raises
    ------
    QuantitySyntaxError
        For anything pint cannot read (unknown unit, bad syntax, division by
        zero, overflow, too long); the message says why.
    """
    import tokenize

    import pint
    from pint import pint_eval
    from pint.util import string_preprocessor

    if len(text) > MAX_QUANTITY_LENGTH:
        raise QuantitySyntaxError(f"too long ({len(text)} characters; at most "
                                  f"{MAX_QUANTITY_LENGTH})")
    ureg = registry()
    try:
        s = text
        for p in ureg.preprocessors:
            s = p(s)
        s = string_preprocessor(s)
        if not s.strip():
            raise QuantitySyntaxError("empty")
        eval_token = getattr(ureg, "_eval_token", None)  # pint's private API (0.23 ... 0.25)
        tokenize_ = getattr(pint_eval, "tokenizer", None)
        if eval_token is None or tokenize_ is None:  # a pint without it: its public parser
            q = ureg.parse_expression(s)
        else:
            tree = pint_eval.build_eval_tree(tokenize_(s))
            q = tree.evaluate(eval_token, _OPERATORS)  # as parse_expression, safe "**"
        if isinstance(q, pint.Quantity) and not all(math.isfinite(e)
                                                    for _, e in q.unit_items()):
            raise QuantitySyntaxError("a unit's exponent is not finite")
        return q
    except QuantitySyntaxError:
        raise
    except OverflowError:
        raise QuantitySyntaxError("a number is out of the floating-point range") from None
    except ZeroDivisionError:
        raise QuantitySyntaxError("division by zero") from None
    except RecursionError:
        raise QuantitySyntaxError("nested too deeply") from None
    except (pint.errors.PintError, tokenize.TokenError, SyntaxError, ArithmeticError,
            ValueError, TypeError, AttributeError, KeyError, IndexError,
            AssertionError) as exc:
        reason = str(exc) or type(exc).__name__
        if isinstance(exc, tokenize.TokenError):
            reason = "unbalanced brackets" if "multi-line" in reason else reason
        raise QuantitySyntaxError(reason) from None


def to_si(value: Any, dimension: str, name: str) -> float:
    """*value* converted to the SI unit of *dimension*, as a float.

    Accepts a string with a unit (``"0.37 mm/s"``), a :class:`pint.Quantity`,
    or a plain real number, taken to be in SI already. A wrong dimension, a
    missing or unknown unit, a string pint cannot read (see
    :func:`parse_quantity`) or a non-finite number raises
    :class:`~softbond.errors.ParameterError` naming *name* and the dimension
    expected.
    """
    dims, si = DIMENSIONS[dimension]
    # (a bool is no number here, nor a numpy time span: np.timedelta64 registers as
    # a numbers.Integral but float() refuses it)
    if isinstance(value, bool) or type(value).__name__ in ("bool_", "timedelta64",
                                                           "datetime64"):
        raise _refused(name, f"must be a {dimension} (in {si or 'no unit'}); got {value!r}")
    if isinstance(value, numbers.Real):  # SI already: no need to load pint
        try:
            out = float(value)
        except OverflowError:
            raise _refused(name, "must be finite; got an integer beyond the "
                                 "floating-point range") from None
    else:
        import pint

        ureg = registry()
        if isinstance(value, str):
            text = value.strip()
            if not text:
                raise _refused(name, f"empty value; expected a {dimension}")
            try:
                q = parse_quantity(text)
            except QuantitySyntaxError as exc:
                raise _refused(name,
                    f"cannot read {_short(value)} as a {dimension} ({exc})"
                ) from None
        elif isinstance(value, pint.Quantity):
            q = value
            if q._REGISTRY is not ureg:
                q = ureg.Quantity(q.magnitude, str(q.units))
        else:
            raise _refused(name,
                f"must be a number or a quantity with a unit; got {type(value).__name__}"
            )
        if not isinstance(q, pint.Quantity):  # a bare number in a string: "3.2"
            try:
                q = ureg.Quantity(float(q), "")
            except (TypeError, ValueError, OverflowError):
                raise _refused(name, f"cannot read {_short(value)} as a "
                                     f"{dimension}") from None
        if dims and q.dimensionless and q.unitless:
            raise _refused(name,
                f"{_short(value)} has no unit; expected a {dimension} such as '1 {si}'"
            )
        expected = ureg.get_dimensionality(dims) if dims else ureg.get_dimensionality("")
        if q.dimensionality != expected:
            raise _refused(name,
                f"{_short(value)} is a {describe(q)}, not a {dimension} (expected "
                f"units of {si or 'nothing (dimensionless)'})"
            )
        try:
            out = float(q.to(si).magnitude) if si else float(q.to("").magnitude)
        except (pint.errors.PintError, ArithmeticError, TypeError, ValueError) as exc:
            raise _refused(name, f"cannot convert {_short(value)} to "
                                 f"{si or 'a plain number'} ({exc})") from None
    if not math.isfinite(out):
        raise _refused(name, f"must be finite; got {_short(value)}")
    return out


def _refused(name: str, reason: str) -> ParameterError:
    """ParameterError naming *name*, the *reason* kept as data (a file's reader
    names the value by its key path instead)."""
    message = f"{name} {reason}" if reason.startswith("must") else f"{name}: {reason}"
    return ParameterError(message, key=name, reason=reason)


def describe(q) -> str:
    """What *q* is, for messages: a dimension's name ("velocity") or its dimensionality."""
    for dim, (dims, _) in DIMENSIONS.items():
        if dims and q.dimensionality == registry().get_dimensionality(dims):
            return dim
    return f"quantity of dimension {q.dimensionality}"
