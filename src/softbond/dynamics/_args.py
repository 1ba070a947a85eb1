"""Argument checks of the time-dependent model: thin names over softbond._checks."""

from __future__ import annotations

from typing import Any

from .._checks import as_real, check_range
from ..inputs.params import StrongBondParams, as_params

#: the stiffest block the model is run with, κ = K_b/(M N0) (dimensionless): a
#: block 1e6 times stiffer than the bond layer is rigid to every digit; beyond
#: it the relaxation scale κ t̂ overflows for long protocols
KAPPA_MAX = 1e6


def _real(value: Any, name: str) -> float:
    return as_real(value, name)


def _check_params(params: Any) -> StrongBondParams:
    return as_params(params)


def _positive(value: Any, name: str, *, allow_inf: bool = False) -> float:
    return as_real(value, name, positive=True, finite=not allow_inf)


def check_kappa(value: Any, name: str = "kappa (block-to-bond stiffness ratio K_b/(M N0))"
                ) -> float:
    """κ as a float in (0, KAPPA_MAX], or ParameterError naming it."""
    k = as_real(value, name, positive=True, finite=True)
    check_range(k, name, hi=KAPPA_MAX, reason=" (a stiffer block is rigid to every digit: use 1e6)")
    return k
