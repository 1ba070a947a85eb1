"""Argument checks shared by the time-dependent model's modules."""

from __future__ import annotations

import math
from typing import Any

from ..errors import ParameterError
from ..params import StrongBondParams


def _real(value: Any, name: str) -> float:
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a real number; got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be a real number; got {value!r}") from None
    if math.isnan(v):
        raise ParameterError(f"{name} must be a number; got NaN")
    return v


def _check_params(params: Any) -> StrongBondParams:
    if params is None:
        return StrongBondParams()
    if not isinstance(params, StrongBondParams):
        raise ParameterError(
            f"params must be a softbond.StrongBondParams; got {type(params).__name__}")
    return params


def _positive(value: Any, name: str, *, allow_inf: bool = False) -> float:
    v = _real(value, name)
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ParameterError(f"{name} must be {'> 0' if allow_inf else 'finite and > 0'}; "
                             f"got {v!r}")
    return v
