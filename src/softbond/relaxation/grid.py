"""The grid engine: a fast quasi-steady relaxation curve for fitting (many model evaluations).

Called through the front, :func:`softbond.relaxation.relaxation_stress`
(``engine="grid"``). :func:`softbond.relax` solves the quasi-steady relaxation to full accuracy
with adaptive spectral panels and Newton inversion, about 3 ms a curve. A
fit evaluates the model hundreds of times, so here the same quadrature
(docs/model.md §6, "Quasi-steady relaxation") is done on one fixed grid, which also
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

Where F' <= 0 at V̂0 the quasi-steady solution does not exist (a runaway;
:class:`RelaxationEnded`). Where F' reaches 0 further down (a fold: a local
minimum V̂_b of F) the creep velocity jumps at constant stress to the lower
rising branch, V̂_c < V̂_b with F(V̂_c) = F(V̂_b), and t̂ goes on from there,
as in :func:`softbond.relax` (docs/model.md §6 "Quasi-steady relaxation"). Both are
found on the grid's own interpolant: g_h, the cubic Hermite interpolant of
g in w, gives F = g_h e^w and F' = g_h' + g_h, so V̂_b is the root of that
F' and V̂_c the crossing of that F, and t̂(w) on each interval is the exact
integral of the interpolant (a quartic). A curve with a fold is inverted
by safeguarded Newton steps on that quartic in every interval (w(t̂) has a
square-root singularity at a fold, which a Hermite interpolant in t̂ cannot
follow); a curve without one keeps the Hermite interpolant of w(t̂).
``at_fold="stop"`` ends at the fold instead (an "impasse").
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._numba import jit
from ..errors import SolverError
from ..params import StrongBondParams
from ..steady import zero_velocity_slope
from .events import IMPASSE, RUNAWAY, RelaxationEnded

__all__ = ["relaxation_from_grid", "velocity_grid"]

_N = 768
_W_FLOOR = math.log(1e-9)


def velocity_grid(V0_hat: float) -> NDArray[np.float64]:
    """The creep velocities V̂ at which :func:`relaxation_from_grid` needs F = σ̂0.

    Several curves (and a steady curve) with the same parameters can then share
    one call of the friction law, whose fixed cost dominates at these sizes.
    """
    w0 = math.log(V0_hat)
    return np.exp(np.linspace(w0, min(_W_FLOOR, w0 - 4.0), _N))


def relaxation_from_grid(V0_hat: float, params: StrongBondParams, t_hat: NDArray[np.float64],
                         F: NDArray[np.float64], *, at_fold: str = "jump") -> NDArray[np.float64]:
    """σ̂c at *t_hat* after a stop from *V0_hat*, given F = σ̂0 on :func:`velocity_grid`
    (V0_hat); the front :func:`softbond.relaxation.relaxation_stress` documents it
    (``engine="grid"``) and raises :class:`RelaxationEnded` as it does."""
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
    if slope[0] <= 0:
        raise RelaxationEnded(RUNAWAY, 0.0, V0_hat)
    bad = np.flatnonzero((np.diff(t) <= 0) | (slope[1:] <= 0))
    if bad.size:
        grid = _Grid(w, h, g, dg, t)
        fold = _next_fold(grid, bad, 0, 0.0)
        if fold is not None:
            if at_fold == "stop":
                t_b = grid.time(fold[0], fold[1])
                if t_max >= t_b:
                    raise RelaxationEnded(IMPASSE, t_b, V0_hat)
                return _invert_folded(grid, [(0, 0.0, fold, 0.0)], t_hat, params, F)
            return _invert_folded(grid, _branches(grid, bad, fold), t_hat, params, F)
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


class _Grid:
    """The interpolant of one curve: on interval i (nodes i, i+1), s in [0, 1],
    w = w_i + s h, g_h(s) the cubic Hermite interpolant of g with slopes dg/dw."""

    def __init__(self, w, h, g, dg, t):
        self.w, self.h, self.g, self.dg, self.t = w, h, g, dg, t

    def parts(self, i, s):
        """(g_h, dg_h/ds, ∫_0^s g_h du) on interval(s) i at s (arrays or scalars)."""
        y0, y1 = self.g[i], self.g[i + 1]
        m0, m1 = self.h * self.dg[i], self.h * self.dg[i + 1]
        if isinstance(i, int) and np.ndim(s) == 0:  # root finding: the compiled scalar
            return _parts_scalar(y0, y1, m0, m1, float(s))
        return _hermite_parts(y0, y1, m0, m1, s)

    def coeffs(self, i: int):
        """(y0, y1, m0, m1, h) of interval i, for the compiled kernels."""
        return self.g[i], self.g[i + 1], self.h * self.dg[i], self.h * self.dg[i + 1], self.h

    def time(self, i, s):
        """T(w) = ∫_w^{w0} F' dw' at (i, s) along the unfolded grid."""
        val, _, integ = self.parts(i, s)
        return self.t[i] + self.g[i] - val - self.h * integ

    def slope(self, i, s):
        """F'(V) = dg_h/dw + g_h at (i, s)."""
        val, der, _ = self.parts(i, s)
        return der / self.h + val

    def stress(self, i, s):
        val, _, _ = self.parts(i, s)
        if np.ndim(val) == 0:
            return val * math.exp(self.w[i] + s * self.h)
        return val * np.exp(self.w[i] + s * self.h)


_S = np.linspace(0.0, 1.0, 17)


def _next_fold(grid: _Grid, bad, i0: int, s0: float):
    """(i, s) of the first root of F' after (i0, s0) on a flagged interval, or None."""
    for i in bad[bad >= i0]:
        i = int(i)
        lo = s0 if i == i0 else 0.0
        ss = lo + (1.0 - lo) * _S
        f = grid.slope(i, ss)
        neg = np.flatnonzero(f <= 0)
        if neg.size == 0:
            continue
        k = int(neg[0])
        if k == 0:
            return i, lo
        return i, _root_kernel(*grid.coeffs(i), 0.0, 0.0, float(ss[k - 1]), float(ss[k]))
    return None


def _crossing(grid: _Grid, fold) -> tuple[int, float]:
    """(i, s) of V̂_c: the first point below the fold where F_h falls below F_h(V̂_b)."""
    i_b, s_b = fold
    f_b = float(grid.stress(i_b, s_b))
    floor = f_b * (1.0 - 1e-13)
    # within the fold's own interval (a narrow N), else at the first node below f_b
    ss = s_b + (1.0 - s_b) * _S
    f = grid.stress(i_b, ss)
    k = np.flatnonzero(f[1:] < floor)
    if k.size:
        i, a, b = i_b, ss[int(k[0])], ss[int(k[0]) + 1]
    else:
        node = np.flatnonzero(grid.g[i_b + 2:] * np.exp(grid.w[i_b + 2:]) < floor)
        if node.size == 0:
            raise SolverError(f"no quasi-steady state below the fold at V_hat = "
                              f"{math.exp(grid.w[i_b] + s_b * grid.h):.6g} on the grid")
        i, a, b = i_b + 1 + int(node[0]), 0.0, 1.0
        ss = np.linspace(0.0, 1.0, 17)
        f = grid.stress(i, ss)
        j = int(np.flatnonzero(f < floor)[0])
        a, b = (ss[j - 1], ss[j]) if j > 0 else (0.0, 0.0)
    if grid.stress(i, a) - f_b <= 0:
        return i, a
    return i, _root_kernel(*grid.coeffs(i), grid.w[i], f_b, float(a), float(b))


def _branches(grid: _Grid, bad, fold):
    """[(i_start, s_start, fold or None, t_offset)] for each branch of the path."""
    out = []
    start, offset = (0, 0.0), 0.0
    while True:
        out.append((start[0], start[1], fold, offset))
        if fold is None:
            return out
        t_b = offset + grid.time(*fold) - grid.time(*start)
        start = _crossing(grid, fold)
        if start <= fold or len(out) > grid.w.size:  # (i, s) must move down the grid
            raise SolverError(f"the jump at the fold V_hat = "
                              f"{math.exp(grid.w[fold[0]] + fold[1] * grid.h):.10g} found no "
                              "lower branch below it on the grid (a degenerate fold)")
        offset = t_b
        fold = _next_fold(grid, bad, start[0], start[1])


def _invert_folded(grid: _Grid, branches, t_hat, params, F):
    """σ̂c at t_hat on a path with jumps: Newton on the quartic T(s) per interval."""
    out = np.empty_like(t_hat)
    done = np.zeros(t_hat.shape, dtype=bool)
    n_int = grid.w.size - 1
    for i0, s0, fold, off in branches:
        i1, s1 = fold if fold is not None else (n_int - 1, 1.0)
        # nodes of this branch: start point, interior nodes, end point
        idx = np.arange(i0 + 1, i1 + 1)
        t0 = off - grid.time(i0, s0)  # t̂ = t0 + T along this branch
        t_nodes = np.concatenate([[off], t0 + grid.t[idx], [t0 + grid.time(i1, s1)]])
        sel = ~done & (t_hat <= t_nodes[-1])
        if not np.any(sel):
            continue
        tq = t_hat[sel]
        j = np.clip(np.searchsorted(t_nodes, tq, side="right") - 1, 0, t_nodes.size - 2)
        # piece j spans interval i0 + j, s from (s0 if j == 0) to (s1 if last piece)
        ii = i0 + j
        lo = np.where(j == 0, s0, 0.0)
        hi = np.where(ii == i1, s1, 1.0)
        out[sel] = _newton_stress(grid, ii, lo, hi, tq - t0)
        done |= sel
    if np.any(~done):  # F = c V below the grid: exponential tail
        c = zero_velocity_slope(params)
        i0, s0, _, off = branches[-1]
        t_last = off - grid.time(i0, s0) + grid.t[-1]
        out[~done] = F[-1] * np.exp(-(t_hat[~done] - t_last) / c)
    return out


def _newton_stress(grid: _Grid, i, lo, hi, target):
    """F_h at the s in [lo, hi] of interval i with T(i, s) = target (T increasing in s)."""
    return _newton_kernel(grid.w, grid.h, grid.g, grid.dg, grid.t, i.astype(np.int64),
                          np.ascontiguousarray(lo, dtype=np.float64),
                          np.ascontiguousarray(hi, dtype=np.float64),
                          np.ascontiguousarray(target, dtype=np.float64))


def _hermite_parts(y0, y1, m0, m1, s):
    """(g_h, dg_h/ds, ∫_0^s g_h du) of the cubic Hermite interpolant with values
    y0, y1 and slopes m0, m1 (per unit s) at s = 0, 1: plain arithmetic, so it
    serves numpy arrays as written and scalars compiled (:func:`_parts_scalar`)."""
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    val = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * m0 \
        + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * m1
    der = (6 * s2 - 6 * s) * y0 + (3 * s2 - 4 * s + 1) * m0 \
        + (-6 * s2 + 6 * s) * y1 + (3 * s2 - 2 * s) * m1
    integ = (s4 / 2 - s3 + s) * y0 + (s4 / 4 - 2 * s3 / 3 + s2 / 2) * m0 \
        + (-s4 / 2 + s3) * y1 + (s4 / 4 - s3 / 3) * m1
    return val, der, integ


_parts_scalar = jit(nogil=True)(_hermite_parts)


@jit(nogil=True)
def _root_fn(y0, y1, m0, m1, h, w_i, f_b, s):
    val, der, _ = _parts_scalar(y0, y1, m0, m1, s)
    if f_b == 0.0:  # F'(V) = dg_h/dw + g_h (f_b = 0 selects the slope: F_h > 0 always)
        return der / h + val
    return val * math.exp(w_i + s * h) - f_b  # F_h - f_b


@jit(nogil=True)
def _root_kernel(y0, y1, m0, m1, h, w_i, f_b, a, b):
    """Root in [a, b] of F' (f_b = 0) or of F_h - f_b on one interval: Illinois
    regula falsi on a bracket with a sign change, to 1e-15 in s."""
    fa = _root_fn(y0, y1, m0, m1, h, w_i, f_b, a)
    fb = _root_fn(y0, y1, m0, m1, h, w_i, f_b, b)
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    side = 0
    c_prev = a
    for _ in range(200):
        c = (a * fb - b * fa) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc = _root_fn(y0, y1, m0, m1, h, w_i, f_b, c)
        if fc == 0.0 or abs(b - a) <= 1e-15 or abs(c - c_prev) <= 1e-16:
            return c
        c_prev = c
        if (fc > 0) == (fb > 0):
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
    return 0.5 * (a + b)


@jit(nogil=True)
def _newton_kernel(w, h, g, dg, t, ii, lo, hi, target):
    n = target.shape[0]
    out = np.empty(n)
    for q in range(n):
        i = ii[q]
        y0, y1, m0, m1 = g[i], g[i + 1], h * dg[i], h * dg[i + 1]
        base = t[i] + y0
        a, b = lo[q], hi[q]
        va, _, ia = _parts_scalar(y0, y1, m0, m1, a)
        vb, _, ib = _parts_scalar(y0, y1, m0, m1, b)
        ta, tb = base - va - h * ia, base - vb - h * ib
        s = a
        if tb > ta:
            s = a + (b - a) * min(max((target[q] - ta) / (tb - ta), 0.0), 1.0)
        for _ in range(60):
            val, der, integ = _parts_scalar(y0, y1, m0, m1, s)
            r = base - val - h * integ - target[q]
            if r < 0:
                a = s
            elif r > 0:
                b = s
            else:
                break
            dtds = -der - h * val  # = -h F'(V) >= 0 on a rising branch
            s_new = 0.5 * (a + b)
            if dtds > 0:
                newton = s - r / dtds
                if a <= newton <= b:
                    s_new = newton
            if abs(s_new - s) <= 1e-15 or b - a <= 1e-15:
                s = s_new
                break
            s = s_new
        val, _, _ = _parts_scalar(y0, y1, m0, m1, s)
        out[q] = val * math.exp(w[i] + s * h)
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
