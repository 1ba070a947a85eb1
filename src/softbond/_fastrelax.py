"""A fast quasi-steady relaxation curve for fitting (many model evaluations).

:func:`softbond.relax` solves the quasi-steady relaxation to full accuracy
with adaptive spectral panels and Newton inversion, about 3 ms a curve. A
fit evaluates the model hundreds of times, so here the same quadrature
(MODEL.md, "Quasi-steady relaxation") is done on one fixed grid, which also
makes the curve a smooth function of the parameters (no adaptive choices
that jump between trial parameter sets):

with w = ln V̂ and g(w) = F(e^w) e^{-w}, F = σ̂0,

.. math::

    \\hat t(w) = g(w_0) - g(w) + \\int_w^{w_0} g(s)\\,ds ,

evaluated on 768 points from w0 down to ln 1e-9 (or w0 - 4 if lower) with
the cubic Hermite rule (g' by fourth-order differences); w(t̂) is the cubic
Hermite interpolant through the nodes with slopes dw/dt̂ = -1/F', and
σ̂c = g(w) e^w with g interpolated the same way (one call of the friction law
per curve). Below the grid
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

from .params import StrongBondParams
from .steady import steady_stress, zero_velocity_slope

__all__ = ["RelaxationEnded", "relaxation_from_grid", "relaxation_stress", "velocity_grid"]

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
    ev = velocity_grid(V0_hat)
    F = np.asarray(steady_stress(ev, params), dtype=np.float64)
    return relaxation_from_grid(V0_hat, params, t_hat, F)


def velocity_grid(V0_hat: float) -> NDArray[np.float64]:
    """The creep velocities V̂ at which :func:`relaxation_from_grid` needs F = σ̂0.

    Several curves (and a steady curve) with the same parameters can then share
    one call of the friction law, whose fixed cost dominates at these sizes.
    """
    w0 = math.log(V0_hat)
    return np.exp(np.linspace(w0, min(_W_FLOOR, w0 - 4.0), _N))


def relaxation_from_grid(V0_hat: float, params: StrongBondParams, t_hat: NDArray[np.float64],
                         F: NDArray[np.float64]) -> NDArray[np.float64]:
    """As :func:`relaxation_stress`, given F = σ̂0 on :func:`velocity_grid` (V0_hat)."""
    w0 = math.log(V0_hat)
    w = np.linspace(w0, min(_W_FLOOR, w0 - 4.0), _N)
    h = w[1] - w[0]  # < 0
    ev = np.exp(w)
    g = F / ev
    dg = _derivative(g, h)  # dg/dw
    # ∫ g dw over each interval by the cubic Hermite rule (O(h^4))
    step = 0.5 * h * (g[:-1] + g[1:]) + h * h / 12.0 * (dg[:-1] - dg[1:])
    integral = np.concatenate([[0.0], -np.cumsum(step)])  # ∫_w^{w0} g ds
    t = g[0] - g + integral
    t[0] = 0.0
    slope = dg + g  # F'(V) = dt/d(-w)
    t_max = float(t_hat[-1]) if t_hat.size else 0.0
    bad = np.flatnonzero((np.diff(t) <= 0) | (slope[1:] <= 0))
    if slope[0] <= 0:
        raise RelaxationEnded("runaway", 0.0, V0_hat)
    if bad.size:
        j = int(bad[0])
        if j == 0:
            raise RelaxationEnded("runaway", 0.0, V0_hat)
        if t_max >= t[j]:
            raise RelaxationEnded("impasse", float(t[j]), V0_hat)
        t, w, F, slope = t[: j + 1], w[: j + 1], F[: j + 1], slope[: j + 1]
        g, dg = g[: j + 1], dg[: j + 1]
    out = np.empty_like(t_hat)
    inside = t_hat <= t[-1]
    if np.any(inside):
        wi = _hermite(t, w, -1.0 / slope, t_hat[inside])
        wi = np.clip(wi, w[-1], w0)
        # σ̂ = g(w) e^w with g by Hermite interpolation in -w (nodes ascending)
        out[inside] = _hermite(-w, g, -dg, -wi) * np.exp(wi)
    if np.any(~inside):  # F = c V below the grid: exponential tail
        c = zero_velocity_slope(params)
        out[~inside] = F[-1] * np.exp(-(t_hat[~inside] - t[-1]) / c)
    return out


def _derivative(f: NDArray[np.float64], h: float) -> NDArray[np.float64]:
    """df/dx on a uniform grid of step h, fourth order everywhere."""
    d = np.empty_like(f)
    d[2:-2] = (f[:-4] - 8.0 * f[1:-3] + 8.0 * f[3:-1] - f[4:]) / (12.0 * h)
    d[0] = (-25.0 * f[0] + 48.0 * f[1] - 36.0 * f[2] + 16.0 * f[3] - 3.0 * f[4]) / (12.0 * h)
    d[1] = (-3.0 * f[0] - 10.0 * f[1] + 18.0 * f[2] - 6.0 * f[3] + f[4]) / (12.0 * h)
    d[-1] = (25.0 * f[-1] - 48.0 * f[-2] + 36.0 * f[-3] - 16.0 * f[-4] + 3.0 * f[-5]) / (12.0 * h)
    d[-2] = (3.0 * f[-1] + 10.0 * f[-2] - 18.0 * f[-3] + 6.0 * f[-4] - f[-5]) / (12.0 * h)
    return d


def _hermite(x, y, m, xq):
    """Cubic Hermite interpolation through (x, y) with slopes m (x increasing)."""
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
    dx = x[i + 1] - x[i]
    s = (xq - x[i]) / dx
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y[i] + (s3 - 2 * s2 + s) * dx * m[i]
            + (-2 * s3 + 3 * s2) * y[i + 1] + (s3 - s2) * dx * m[i + 1])
