"""A fast quasi-steady relaxation curve for fitting (many model evaluations).

:func:`softbond.relax` solves the quasi-steady relaxation to full accuracy
with adaptive spectral panels and Newton inversion, about 20 ms a curve. A
fit evaluates the model hundreds of times, so here the same quadrature
(MODEL.md, "Quasi-steady relaxation") is done on one fixed grid, which also
makes the curve a smooth function of the parameters (no adaptive choices
that jump between trial parameter sets):

with w = ln V̂ and g(w) = F(e^w) e^{-w}, F = σ̂0,

.. math::

    \\hat t(w) = g(w_0) - g(w) + \\int_w^{w_0} g(s)\\,ds ,

evaluated on 768 points from w0 down to ln 1e-9 (or w0 - 4 if lower) by
cumulative Simpson; w(t̂) is a cubic spline through the nodes and
σ̂c = F(e^{w(t̂)}) is evaluated exactly at the data times. Below the grid
F = cV̂ to 1e-9, so the tail is the exponential σ̂ ∝ e^{-t̂/c}. The tests hold
this against :func:`softbond.relax` (agreement ~1e-8 relative).

Where t̂ stops increasing along the grid (F' <= 0: a velocity-weakening
branch) the quasi-steady solution ends: at V̂0 it is a runaway, further down
an impasse; asking for times past it raises :class:`RelaxationEnded`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import cumulative_simpson
from scipy.interpolate import CubicSpline

from .params import StrongBondParams
from .steady import steady_stress, zero_velocity_slope

__all__ = ["RelaxationEnded", "relaxation_stress"]

_N = 768
_W_FLOOR = math.log(1e-9)


class RelaxationEnded(Exception):
    """The quasi-steady relaxation ends (runaway or impasse) before the times asked."""

    def __init__(self, event: str, t_hat: float, V0_hat: float):
        self.event = event
        self.t_hat = t_hat
        super().__init__(f"quasi-steady relaxation from V0_hat = {V0_hat:.6g} ends in {event} "
                         f"at t_hat = {t_hat:.6g}")


def relaxation_stress(V0_hat: float, params: StrongBondParams,
                      t_hat: NDArray[np.float64]) -> NDArray[np.float64]:
    """σ̂c at times *t_hat* (dimensionless, >= 0, increasing) after a stop from *V0_hat*.

    Parameters
    ----------
    V0_hat : float
        Pull velocity before the stop, V0/V*, dimensionless, > 0.
    params : StrongBondParams
        Model parameters.
    t_hat : ndarray
        Times since the stop, t/t*, dimensionless.

    Returns
    -------
    ndarray
        σ̂c(t̂), dimensionless.

    Raises
    ------
    RelaxationEnded
        If a runaway or impasse comes before the last time.
    """
    w0 = math.log(V0_hat)
    w_end = min(_W_FLOOR, w0 - 4.0)
    w = np.linspace(w0, w_end, _N)
    ev = np.exp(w)
    F = np.asarray(steady_stress(ev, params), dtype=np.float64)
    g = F / ev
    integral = cumulative_simpson(g, x=-w, initial=0.0)  # ∫_w^{w0} g ds (w decreasing)
    t = g[0] - g + integral
    t[0] = 0.0
    t_max = float(t_hat[-1]) if t_hat.size else 0.0
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        j = int(bad[0])
        if j == 0:
            raise RelaxationEnded("runaway", 0.0, V0_hat)
        if t_max >= t[j]:
            raise RelaxationEnded("impasse", float(t[j]), V0_hat)
        t, w, F = t[: j + 1], w[: j + 1], F[: j + 1]
    spline = CubicSpline(t, w)
    out = np.empty_like(t_hat)
    inside = t_hat <= t[-1]
    if np.any(inside):
        wi = spline(t_hat[inside])
        wi = np.clip(wi, w[-1], w0)
        out[inside] = steady_stress(np.exp(wi), params)
    if np.any(~inside):  # F = c V below the grid: exponential tail
        c = zero_velocity_slope(params)
        out[~inside] = F[-1] * np.exp(-(t_hat[~inside] - t[-1]) / c)
    return out
