"""Argument checks of the time-dependent model: thin names over softbond._checks."""

from __future__ import annotations

from typing import Any

from .._checks import as_real, check_range
from ..inputs.catalog import KAPPA_MAX
from ..inputs.params import StrongBondParams, as_params

__all__ = ["KAPPA_MAX", "check_kappa"]  # KAPPA_MAX's home: the catalog's kappa row


def _real(value: Any, name: str) -> float:
    return as_real(value, name)


def _check_params(params: Any) -> StrongBondParams:
    return as_params(params)


def _positive(value: Any, name: str, *, allow_inf: bool = False) -> float:
    return as_real(value, name, positive=True, finite=not allow_inf)


def check_kappa(value: Any, name: str = "kappa (block-to-bond stiffness ratio K_b/(M N0))"
                ) -> float:
    """κ as a float in (0, KAPPA_MAX], or ParameterError naming it (the range
    of the catalog's kappa row: a block 1e6 times stiffer than the bond layer
    is rigid to every digit; beyond it κ t̂ overflows for long protocols)."""
    k = as_real(value, name, positive=True, finite=True)
    check_range(k, name, hi=KAPPA_MAX, reason=" (a stiffer block is rigid to every digit: use 1e6)")
    return k
