"""The forward model of a dataset and the names of the fit's parameters.

With the scales of docs/model.md (σ* in Pa, V* in m/s, K_b in Pa/m,
t* = σ*/(K_b V*) in s):

* steady friction: :math:`σ(V) = σ^*\\,\\hat σ_0(V/V^*)` (Eq 42);
* relaxation after a stop from V0:
  :math:`σ(t) = σ^*\\,\\hat σ_c(t/t^*;\\ \\hat V_0 = V_0/V^*)` (Eqs 43-45).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, SoftbondError
from ..inputs.params import StrongBondParams
from ..inputs.physical import complete_scales
from ..relaxation import RelaxationEnded, relaxation_stresses
from ..steady import steady_stress

DIMENSIONLESS = StrongBondParams.field_names()
SCALES = ("sigma_star", "V_star", "t_star", "K_b")
#: Every name :func:`fit` accepts as free or fixed.
PARAMETER_NAMES = (*DIMENSIONLESS, *SCALES)

_UNITS = {"sigma_star": ("stress", "Pa"), "V_star": ("velocity", "m/s"),
          "t_star": ("time", "s"), "K_b": ("stiffness", "Pa/m")}
_POSITIVE = {"u_w", "u_ws", "tau_ws", "lambda_ws", *SCALES}
_DESCRIPTIONS = {
    **{n: StrongBondParams.describe(n) for n in DIMENSIONLESS},
    "sigma_star": "stress scale sigma* = k_BT N0/lambda_w, Pa",
    "V_star": "velocity scale V*_w = k_BT/(tau_w lambda_w M), m/s",
    "t_star": "relaxation time scale t* = sigma*/(K_b V*), s",
    "K_b": "block stiffness per area K_b = G/h, Pa/m",
}


class _Rejected(Exception):
    """A trial parameter set for which the model has no valid curve."""


# -- the forward model ---------------------------------------------------------

def _scales(v: Mapping[str, float], need_time: bool) -> tuple[float, float, float, float]:
    """(σ*, V*, t*, K_b) from the given ones, using t* = σ*/(K_b V*)
    (:func:`softbond.inputs.physical.complete_scales`, the one home of t*)."""
    s = v.get("sigma_star")
    if s is None:
        raise ParameterError("sigma_star (stress scale, Pa) needs a value")
    V, t, K = complete_scales(s, v.get("V_star"), v.get("t_star"), v.get("K_b"))
    if V is None:
        raise ParameterError("V_star (velocity scale, m/s) needs a value, or t_star and K_b "
                             "to derive it from t* = sigma*/(K_b V*)")
    if t is None:
        if need_time:
            raise ParameterError("relaxation data need t_star or K_b (block stiffness, "
                                 "Pa/m) to set the time scale t* = sigma*/(K_b V*)")
        K = t = math.nan
    return s, V, t, K


#: the relaxation engine's one name (softbond.relax's exact Chebyshev panels), the same
#: vocabulary as softbond.relaxation.ENGINES; "fast" is a deprecated alias of it
ENGINES = ("exact",)


def check_engine(engine: str | None) -> None:
    """ParameterError for an unknown *engine*; DeprecationWarning for the alias "fast"."""
    if engine is None or engine == "exact":
        return
    if engine == "fast":
        warnings.warn("engine='fast' is deprecated: softbond has one relaxation engine, "
                      "'exact' (softbond.relax's); drop engine=", DeprecationWarning,
                      stacklevel=3)
        return
    raise ParameterError(f"engine must be {ENGINES[0]!r} (or omitted); got {engine!r}")


def _relaxation_stress_hat(V0_hats: list[float], p: StrongBondParams,
                           t_hats: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """σ̂c at each *t_hats[i]* after a stop from *V0_hats[i]*, through the relaxation
    front (one path shared where it can be); raises _Rejected if a relaxation
    ends before its last time."""
    try:
        return relaxation_stresses(V0_hats, p, t_hats)
    except RelaxationEnded as exc:
        raise _Rejected(str(exc)) from None


def model_stress(kind: str, x: Any, values: Mapping[str, float], V0: float | None = None,
                 *, engine: str | None = None) -> NDArray[np.float64]:
    """The model's stress, Pa, for a dataset of *kind* at abscissae *x*.

    Parameters
    ----------
    kind : {"relaxation", "steady"}
        ``"relaxation"``: *x* is time since the stop, s (increasing, >= 0),
        and *V0* the pull velocity before the stop, m/s.
        ``"steady"``: *x* is the sliding velocity, m/s (> 0).
    x : array_like
        Abscissae in SI units.
    values : mapping
        Parameter values: the six dimensionless ones (missing ones take
        :class:`StrongBondParams`' defaults) and the scales in SI
        (``sigma_star`` Pa; ``V_star`` m/s or ``t_star`` s; ``K_b`` Pa/m).
    V0 : float, optional
        Pull velocity, m/s (relaxation only).
    engine : {"exact"}, optional
        The one relaxation engine, :func:`softbond.relax`'s (about 0.1 ms a
        curve); ``"fast"`` is a deprecated alias of it.

    Returns
    -------
    ndarray
        Stress, Pa.
    """
    x = np.asarray(x, dtype=np.float64)
    p = StrongBondParams(**{n: float(values[n]) for n in DIMENSIONLESS if n in values})
    s, V, t, _ = _scales(values, need_time=kind == "relaxation")
    if kind == "steady":
        return s * np.asarray(steady_stress(x / V, p), dtype=np.float64)
    if kind == "relaxation":
        if V0 is None:
            raise ParameterError("relaxation model needs V0 (pull velocity before the stop, m/s)")
        check_engine(engine)
        try:
            return s * _relaxation_stress_hat([V0 / V], p, [x / t])[0]
        except _Rejected as exc:
            raise SoftbondError(str(exc)) from None
    raise ParameterError(f"kind must be 'relaxation' or 'steady'; got {kind!r}")

