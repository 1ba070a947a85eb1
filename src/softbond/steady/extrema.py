"""Local extrema of the steady stress σ̂0(V̂): the peak friction and its neighbours."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_int, as_real_array
from .._results import ResultRepr
from ..errors import ParameterError
from ..inputs.params import StrongBondParams, as_params
from .state import steady_stress


@dataclass(frozen=True)
class StressExtremum(ResultRepr):
    """A local extremum of σ̂0(V̂).

    Attributes
    ----------
    V_hat : float
        Velocity of the extremum, dimensionless.
    sigma_hat : float
        σ̂0 there, dimensionless.
    kind : str
        ``"maximum"`` (velocity weakening beyond it) or ``"minimum"``.
    """

    V_hat: float
    sigma_hat: float
    kind: str

    def to_dict(self) -> dict[str, Any]:
        return {"V_hat": self.V_hat, "sigma_hat": self.sigma_hat, "kind": self.kind}


def _v_range(V_range: Any) -> tuple[float, float]:
    rng = as_real_array(V_range, "V_range", "(min, max) of V_hat", positive=True, finite=True)
    if rng.shape != (2,) or not rng[0] < rng[1]:
        raise ParameterError(f"V_range must be (min, max) with 0 < min < max < inf; got "
                             f"{V_range!r}")
    return float(rng[0]), float(rng[1])


def steady_extrema(params: StrongBondParams | None = None, *,
                   V_range: tuple[float, float] = (1e-8, 1e5),
                   points_per_decade: int = 40) -> list[StressExtremum]:
    """All local maxima and minima of σ̂0(V̂) in *V_range*, by increasing V̂.

    A log-spaced scan followed by Brent refinement of each bracketed
    extremum in ln V̂ (location to ~1e-8 relative).

    Parameters
    ----------
    params : StrongBondParams, optional
        Model parameters.
    V_range : (float, float)
        Velocities searched, dimensionless, 0 < min < max.
    points_per_decade : int
        Scan density.

    Examples
    --------
    >>> import softbond as sb
    >>> p = sb.StrongBondParams().replace(u_s=0.3)   # strong bonds: an N-shaped law
    >>> [(e.kind, round(e.V_hat, 3), round(e.sigma_hat, 4)) for e in sb.steady_extrema(p)]
    [('maximum', 0.349, 0.2904), ('minimum', 1.028, 0.2189)]
    """
    from scipy.optimize import minimize_scalar

    p = as_params(params)
    lo, hi = _v_range(V_range)
    points_per_decade = as_int(points_per_decade, "points_per_decade", lo=1, hi=10_000)
    n = max(int(points_per_decade * (math.log10(hi) - math.log10(lo))) + 1, 8)
    u = np.linspace(math.log(lo), math.log(hi), n)
    f = steady_stress(np.exp(u), p)
    df = np.diff(f)
    out = []
    for i in range(1, n - 1):
        if df[i - 1] > 0 and df[i] <= 0:
            kind, sign = "maximum", -1.0
        elif df[i - 1] < 0 and df[i] >= 0:
            kind, sign = "minimum", 1.0
        else:
            continue
        res = minimize_scalar(lambda x, s=sign: s * float(steady_stress(math.exp(x), p)),
                              bracket=(u[i - 1], u[i], u[i + 1]),
                              options={"xtol": 1e-10})
        vx = math.exp(res.x)
        out.append(StressExtremum(vx, float(steady_stress(vx, p)), kind))
    return out


def stress_maximum(params: StrongBondParams | None = None, *,
                   V_range: tuple[float, float] = (1e-8, 1e5)) -> StressExtremum | None:
    """The highest local maximum of σ̂0(V̂) in *V_range*, the peak friction
    beyond which it is velocity weakening; ``None`` when σ̂0 has no interior
    maximum there. :func:`steady_extrema` lists every extremum (a set may
    have several: the base set with γ̂ = 0 has maxima near V̂ = 0.53 and 4.5).

    Parameters
    ----------
    params : StrongBondParams, optional
        Model parameters.
    V_range : (float, float)
        Velocities searched, dimensionless.
    """
    maxima = [e for e in steady_extrema(params, V_range=V_range) if e.kind == "maximum"]
    return max(maxima, key=lambda e: e.sigma_hat) if maxima else None
