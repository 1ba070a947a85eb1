"""The one home of the relaxation time t* and of κ (docs/model.md §2, Eq 41).

Plain functions of SI floats, below :class:`~softbond.inputs.physical.PhysicalSystem`
and :mod:`~softbond.inputs.consistency`, which both use them
(:mod:`softbond.inputs.physical` re-exports them):

* :func:`relaxation_time`: t* = σ*/(K_b V*) [s], with its two inversions in
  :func:`complete_scales`;
* :func:`kappa_from_times`, :func:`kappa_from_stiffness`: κ = τ_w/t* =
  K_b/(M N0), dimensionless, the kinetics-to-relaxation ratio that
  ``softbond simulate`` and :func:`softbond.simulate` take;
* :func:`relax_to_tau_w`: a time in relaxation units κ t̂ = t/t* in τ_w
  (the ``*_relax`` keys of protocol files and sweep specs).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .molecular import _derived_scale

__all__ = ["complete_scales", "kappa_from_stiffness", "kappa_from_times", "relax_to_tau_w",
           "relaxation_time"]


def relaxation_time(sigma_star: float, V_star: float, K_b: float) -> float:
    """Relaxation time scale t* = σ*/(K_b V*) [s] (Eq 41).

    *sigma_star* in Pa, *V_star* in m/s, *K_b* in Pa/m (SI floats).

    Raises
    ------
    ParameterError
        If t* is not a positive finite double (the scales too far apart).
    """
    return _derived_scale(sigma_star, K_b * V_star, "t_star = sigma*/(K_b V*)")


def complete_scales(sigma_star: float, V_star: float | None = None,
                    t_star: float | None = None, K_b: float | None = None
                    ) -> tuple[float | None, float | None, float | None]:
    """(V*, t*, K_b) with a missing one derived from σ* = K_b V* t* (Eq 41).

    Give at least two of *V_star* [m/s], *t_star* [s], *K_b* [Pa/m] to get
    all three; with fewer, the missing ones stay ``None``. Given values are
    returned as they are (not checked against each other).
    """
    if V_star is None and t_star is not None and K_b is not None:
        V_star = _derived_scale(sigma_star, K_b * t_star, "V_star = sigma*/(K_b t*)")
    elif t_star is None and V_star is not None and K_b is not None:
        t_star = relaxation_time(sigma_star, V_star, K_b)
    elif K_b is None and V_star is not None and t_star is not None:
        K_b = _derived_scale(sigma_star, t_star * V_star, "K_b = sigma*/(t* V*)")
    return V_star, t_star, K_b


def kappa_from_times(tau_w: float, t_star: float) -> float:
    """κ = τ_w/t*, dimensionless: bond kinetics time over relaxation time
    (*tau_w*, *t_star* in s)."""
    return tau_w / t_star


def kappa_from_stiffness(K_b: float, M: float, N0: float) -> float:
    """κ = K_b/(M N0), dimensionless: block stiffness per area (Pa/m) over
    the chains' stiffness per area (chain stiffness *M* in N/m times chains
    per area *N0* in 1/m²). Equals τ_w/t* when σ*, V* come from the same
    molecular values."""
    return K_b / (M * N0)


def relax_to_tau_w(t_relax, kappa: float, name: str = "time"):
    """A time in relaxation units, κ t̂ = t/t*, in τ_w: t̂ = (κ t̂)/κ
    (dimensionless; a float or an array).

    Raises
    ------
    ParameterError
        If a time in τ_w is not a finite number (κ too small for it); the
        message names *name*.
    """
    with np.errstate(over="ignore"):  # an overflow is refused just below
        t = np.asarray(t_relax, dtype=np.float64) / kappa
    if not np.all(np.isfinite(t)):
        bad = float(np.asarray(t_relax, dtype=np.float64).flat[
            int(np.flatnonzero(~np.isfinite(t).ravel())[0])])
        raise ParameterError(f"{name}: {bad!r} / kappa = {bad / kappa!r} tau_w; the time in "
                             "tau_w must be finite (kappa is too small for it)",
                             key=name, value=bad,
                             reason=f"{bad!r} / kappa = {bad / kappa!r} tau_w; the time in "
                                    "tau_w must be finite (kappa is too small for it)")
    return float(t) if t.ndim == 0 else t
