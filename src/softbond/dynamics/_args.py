"""Argument checks of the time-dependent model: thin names over softbond._checks."""

from __future__ import annotations

from typing import Any

from .._checks import as_real, check_range
from ..errors import ParameterError
from ..inputs.catalog import KAPPA_MAX
from ..inputs.params import StrongBondParams, as_params

__all__ = ["KAPPA_MAX", "check_kappa"]  # KAPPA_MAX's home: the catalog's kappa row


def _real(value: Any, name: str) -> float:
    return as_real(value, name)


def _check_params(params: Any, *, hybrid: bool = False) -> StrongBondParams:
    """The parameters, or ParameterError where the time-dependent model lacks them:
    the cohorts take every chain force law with the sharp transition; the Erlang
    stages are not in them yet, nor is a general law in the hybrid's hand-over
    (*hybrid*: the hybrid or Eq 5's ratio is asked for)."""
    p = as_params(params)
    if getattr(p, "transition", "sharp") != "sharp":
        # refuse rather than compute the paper's model under another model's name
        raise ParameterError(
            f"the time-dependent model (simulate, slide-hold-slide, the hybrid) covers "
            f"transition='sharp' only; got transition={p.transition!r} (shape "
            f"{getattr(p, 'shape', 1)}). Steady sliding and the quasi-steady relaxation "
            "(relax) take every model")
    if hybrid and not getattr(p, "is_hookean_sharp", True):
        raise ParameterError(
            f"the hybrid solver and Eq 5's validity ratio cover force_law='hookean' (or "
            f"x_max=inf) only; got force_law={p.force_law!r}, x_max={p.x_max:g}: use "
            "simulate(..., method='direct') (the default for this law)")
    return p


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
