"""Argument checks of the time-dependent model: thin names over softbond._checks."""

from __future__ import annotations

from typing import Any

from .._checks import as_real
from ..params import StrongBondParams, as_params


def _real(value: Any, name: str) -> float:
    return as_real(value, name)


def _check_params(params: Any) -> StrongBondParams:
    return as_params(params)


def _positive(value: Any, name: str, *, allow_inf: bool = False) -> float:
    return as_real(value, name, positive=True, finite=not allow_inf)
