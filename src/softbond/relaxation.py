"""Quasi-steady stress relaxation after the puller stops (the paper's Eqs 43-45).

With the bonds always at the steady age distribution of the current creep
velocity, the stress is the steady friction law at that velocity,
:math:`\\hat σ_c(\\hat t) = F(\\hat V_c(\\hat t))` with :math:`F = \\hat σ_0`,
and the block unloads as :math:`d\\hat σ_c/d\\hat t = -\\hat V_c` (Eq 45),
from :math:`\\hat V_c(0) = \\hat V_0`. The problem is autonomous and
one-dimensional, so it is a quadrature (docs/model.md). With w = ln V̂ and
g(w) = F(e^w) e^{-w},

.. math::

    \\hat t(w) = \\int_{w}^{w_0} F'(e^s)\\,ds
      = g(w_0) - g(w) + \\int_{w}^{w_0} g(s)\\,ds ,
    \\qquad F'(e^w) = g'(w) + g(w) .

Method: from w0 = ln V̂0 downwards, g is represented on adaptive panels by
16-point Chebyshev interpolants (panel width halved until the last
coefficients fall below 1e-14 of the largest; F is analytic in w, so this is
spectrally accurate). t̂(w), its antiderivative and F' then follow exactly
from the series; σ̂c at any time is found by safeguarded Newton inversion of
t̂(w) on the panel that holds it, and σ̂c = g(w) e^w. Where F' ≤ 0 at V̂0
itself the quasi-steady solution does not exist: a **runaway** (steady
sliding before the stop is unstable for a soft block; the time-dependent
model, :func:`softbond.simulate`, shows the stick-slip instead). Where F'
reaches 0 further down (a local minimum V̂_b of F: a **fold**, located as a
root of the series of F'), σ̂ keeps falling at the rate V̂_b and the only
quasi-steady states below F(V̂_b) lie on the lower rising branch: V̂ jumps
at constant stress to the largest V̂_c < V̂_b with F(V̂_c) = F(V̂_b) (the
first crossing of the Chebyshev series of F below the fold, polished by
Newton steps on F itself), and the panels go on from V̂_c with
t̂ adding ∫F'/v dv along the new branch (:class:`FoldJump`; docs/model.md §6
"Quasi-steady relaxation"). The stress is continuous, the velocity is not.
``at_fold="stop"`` ends there instead, as an **impasse**.

Late times: F ≈ c V̂, so σ̂c ≈ C e^{-t̂/c} with c = lim F/V̂
(:func:`softbond.zero_velocity_slope`); beyond the last panel the solution is
continued by that exponential (exact once V̂ is below ~1e-250, where F is
linear to rounding).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import ArrayLike, NDArray

from ._checks import as_int, as_real, as_real_array
from ._numba import jit
from ._results import TableResult
from .errors import ParameterError, SoftbondError, SolverError
from .params import StrongBondParams
from .steady import closed_form_stress, steady_state, zero_velocity_slope

__all__ = [
    "BondFrictionLaw",
    "FoldJump",
    "FrictionLaw",
    "RelaxationResult",
    "relax",
]

EVENTS = ("completed", "runaway", "impasse")
#: what relax() does at a fold of the steady law: jump to the slow branch, or stop
AT_FOLD = ("jump", "stop")
#: a cut panel narrower than this (in ln V̂) is dropped: it adds < 1e-14 to t̂ at a fold
_W_CUT_MIN = 1e-7

_M = 16  # Chebyshev points per panel (Lobatto, endpoints included)
_XN = np.cos(np.pi * np.arange(_M) / (_M - 1))  # from +1 down to -1
_VINV = np.linalg.inv(cheb.chebvander(_XN, _M - 1))
_TAIL_TOL = 1e-14  # accept a panel when its last coefficients are below this (relative)
_H_START, _H_MAX, _H_MIN = 0.25, 8.0, 1e-4
_H_NOISE, _TAIL_TOL_NOISE = 1.0 / 128, 1e-10  # panels narrower than this: noise tolerance
_U_FLOOR = math.log(1e-300)
_SIGN_X = np.linspace(1.0, -1.0, 65)  # where F' is checked on each panel
_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


class FrictionLaw:
    """A steady friction law σ̂0 = F(V̂) that a relaxation can follow.

    Parameters
    ----------
    stress : callable
        F(V̂): vectorised over a 1-D array of V̂ > 0, dimensionless,
        analytic in ln V̂, with F(V̂)/V̂ → c > 0 as V̂ → 0.
    name : str
        Label for reports.
    """

    def __init__(self, stress: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                 name: str = "custom friction law") -> None:
        if not callable(stress):
            raise ParameterError(f"a FrictionLaw needs a callable F(V_hat); got "
                                 f"{type(stress).__name__}")
        self._stress = stress
        self.name = name

    def stress(self, V_hat: ArrayLike) -> NDArray[np.float64]:
        """F(V̂), dimensionless."""
        v = as_real_array(V_hat, "V_hat", "dimensionless sliding velocity")
        try:
            out = np.asarray(self._stress(v), dtype=np.float64)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, SoftbondError):
                raise
            raise SolverError(f"the friction law {self.name!r} did not return numbers: "
                              f"{exc}") from exc
        if out.shape != v.shape:
            raise SolverError(f"the friction law {self.name!r} returned shape {out.shape} for "
                              f"V_hat of shape {v.shape}; it must be vectorised (one stress "
                              "per velocity)")
        return out

    def zero_velocity_slope(self) -> float:
        """c = lim F(V̂)/V̂ as V̂ → 0 (here F(1e-12)/1e-12)."""
        v = 1e-12
        return float(self.stress(np.array([v]))[0] / v)

    def state(self, V_hat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(N/N0, N_s/N0) along the path; zeros for a law without bonds."""
        v = as_real_array(V_hat, "V_hat", "dimensionless sliding velocity")
        return np.zeros_like(v), np.zeros_like(v)

    def describe(self) -> dict[str, Any]:
        return {"law": self.name}


class BondFrictionLaw(FrictionLaw):
    """The strong bond model's steady law σ̂0(V̂; params) (Eq 42)."""

    def __init__(self, params: StrongBondParams) -> None:
        self.params = params
        super().__init__(closed_form_stress(params), name="strong bond model")

    def zero_velocity_slope(self) -> float:
        return zero_velocity_slope(self.params)

    def state(self, V_hat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        s = steady_state(V_hat, self.params)
        return np.asarray(s.bonds), np.asarray(s.strong_bonds)

    def describe(self) -> dict[str, Any]:
        return {"law": self.name, "params": self.params.to_dict()}


def _as_law(params: StrongBondParams | FrictionLaw | None) -> FrictionLaw:
    if params is None:
        return BondFrictionLaw(StrongBondParams())
    if isinstance(params, FrictionLaw):
        return params
    if isinstance(params, StrongBondParams):
        return BondFrictionLaw(params)
    raise ParameterError(
        f"params must be a StrongBondParams or a FrictionLaw; got {type(params).__name__}"
    )


@dataclass(frozen=True)
class _Path:
    """Panels k = 0, 1, ... from w0 = ln V̂0 downwards.

    Panel k spans w in [lo[k], hi[k]] (hi[0] = w0, hi[k+1] = lo[k]),
    w = mid + half·x with x in [-1, 1]; ``coef[k]`` is the Chebyshev series
    of g(w) = F(e^w) e^{-w} in x, ``icoef[k]`` its antiderivative in x (zero
    at x = -1), and ``t_hi[k]`` the time at the panel's upper edge. After a
    jump at a fold the panels go on from V̂_c (``branch[k]`` counts the jumps
    before panel k), so ``lo[k] != hi[k+1]`` there while ``t_lo[k] = t_hi[k+1]``.
    """

    hi: NDArray[np.float64]
    lo: NDArray[np.float64]
    coef: NDArray[np.float64]
    dcoef: NDArray[np.float64]
    icoef: NDArray[np.float64]
    t_hi: NDArray[np.float64]
    t_lo: NDArray[np.float64]
    branch: NDArray[np.int64]


def _g(coef: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Series (rows of coef) evaluated at x elementwise."""
    return cheb.chebval(x, coef.T, tensor=False)


def _t_of_x(p: _Path, k: NDArray[np.int64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """t̂ at x on panel k: t_hi + g(1) - g(x) + half·(G(1) - G(x))."""
    half = 0.5 * (p.hi[k] - p.lo[k])
    c, ic = p.coef[k], p.icoef[k]
    return (p.t_hi[k] + np.sum(c, axis=1) - _g(c, x)
            + half * (np.sum(ic, axis=1) - _g(ic, x)))


def _slope_of_x(p: _Path, k, x) -> NDArray[np.float64]:
    """F'(e^w) = g'(w) + g(w) at x on panel k, dimensionless."""
    half = 0.5 * (p.hi[k] - p.lo[k])
    return _g(p.dcoef[k], x) / half + _g(p.coef[k], x)


def _fit_panel(law: FrictionLaw, hi: float, h: float):
    """Chebyshev series of g on [hi - h, hi], halving h until it resolves g."""
    while True:
        lo = hi - h
        w = 0.5 * (hi + lo) + 0.5 * h * _XN
        v = np.exp(w)
        vals = law.stress(v) / v
        if not np.all(np.isfinite(vals)):
            raise SolverError(f"the friction law gave a non-finite stress near V_hat = "
                              f"{math.exp(hi):.6g} (a stress beyond the largest double, "
                              "1.8e308, or a law that is not defined there)")
        coef = _VINV @ vals
        scale = np.max(np.abs(coef))
        # on narrow panels the tail is rounding noise of F (up to ~1e-12 where the
        # closed form cancels), not missing resolution: accept it there
        tol = _TAIL_TOL if h > _H_NOISE else _TAIL_TOL_NOISE
        if np.max(np.abs(coef[-3:])) <= tol * scale or h <= _H_MIN:
            if h <= _H_MIN:
                raise SolverError(f"the friction law is not smooth near V_hat = "
                                  f"{math.exp(hi):.6g}: panels of width {h:g} in ln V "
                                  "do not resolve it")
            return lo, coef, h
        h *= 0.5


@jit(nogil=True)
def _cheb_der(c):
    """Derivative of a Chebyshev series (numpy.polynomial.chebyshev.chebder)."""
    c = c.copy()
    n = c.shape[0] - 1
    der = np.zeros(c.shape[0])
    for j in range(n, 2, -1):
        der[j - 1] = (2 * j) * c[j]
        c[j - 2] += (j * c[j]) / (j - 2)
    if n > 1:
        der[1] = 4 * c[2]
    der[0] = c[1]
    return der


@jit(nogil=True)
def _cheb_int(c):
    """Antiderivative of a Chebyshev series, zero at x = -1 (chebint, lbnd=-1)."""
    n = c.shape[0]
    tmp = np.zeros(n + 1)
    tmp[1] = c[0]
    if n > 1:
        tmp[2] = c[1] / 4
    for j in range(2, n):
        tmp[j + 1] = c[j] / (2 * (j + 1))
        tmp[j - 1] -= c[j] / (2 * (j - 1))
    tmp[0] -= _clenshaw(tmp, -1.0)
    return tmp


@jit(nogil=True)
def _panel_analysis(coef, half, sign_x):
    """(dcoef, icoef, F' at sign_x, t(lo) - t(hi)) of one panel's series."""
    dcoef = _cheb_der(coef)
    icoef = _cheb_int(coef)
    fp = np.empty(sign_x.shape[0])
    for i in range(sign_x.shape[0]):
        fp[i] = _clenshaw(dcoef, sign_x[i]) / half + _clenshaw(coef, sign_x[i])
    s_c = 0.0
    for j in range(coef.shape[0]):
        s_c += coef[j]
    s_ic = 0.0
    for j in range(icoef.shape[0]):
        s_ic += icoef[j]
    dt = s_c - _clenshaw(coef, -1.0) + half * (s_ic - _clenshaw(icoef, -1.0))
    return dcoef, icoef, fp, dt


@dataclass(frozen=True)
class FoldJump:
    """One jump of the creep velocity at a fold of the steady law.

    At a local minimum V̂_b of F = σ̂0 reached on the way down, the stress
    goes on falling and V̂ jumps at constant stress to the lower rising
    branch, to V̂_c < V̂_b with F(V̂_c) = F(V̂_b) (docs/model.md §6 "Quasi-steady
    relaxation").

    Attributes
    ----------
    t_hat : float
        Time of the jump, t/t*, dimensionless.
    sigma_hat : float
        Stress at the jump, F(V̂_b) = F(V̂_c), dimensionless.
    V_before : float
        Creep velocity V̂_b just before it (the local minimum of F), dimensionless.
    V_after : float
        Creep velocity V̂_c just after it, dimensionless.
    """

    t_hat: float
    sigma_hat: float
    V_before: float
    V_after: float

    def to_dict(self) -> dict[str, float]:
        return {"t_hat": self.t_hat, "sigma_hat": self.sigma_hat,
                "V_before": self.V_before, "V_after": self.V_after}


class _PathBuilder:
    """Accumulates panels (and the branch each is on) for a _Path."""

    def __init__(self) -> None:
        self.rows: dict[str, list] = {k: [] for k in ("hi", "lo", "coef", "dcoef", "icoef",
                                                      "t_hi", "t_lo", "branch")}

    def add(self, hi, lo, coef, dcoef, icoef, t_hi, t_lo, branch) -> None:
        for key, val in (("hi", hi), ("lo", lo), ("coef", coef), ("dcoef", dcoef),
                         ("icoef", icoef), ("t_hi", t_hi), ("t_lo", t_lo),
                         ("branch", branch)):
            self.rows[key].append(val)

    def pop(self) -> None:
        for v in self.rows.values():
            v.pop()

    def __len__(self) -> int:
        return len(self.rows["hi"])

    def path(self) -> _Path:
        r = self.rows
        return _Path(np.array(r["hi"]), np.array(r["lo"]), _pad(r["coef"]), _pad(r["dcoef"]),
                     _pad(r["icoef"]), np.array(r["t_hi"]), np.array(r["t_lo"]),
                     np.array(r["branch"], dtype=np.int64))


def _fold_root(coef, dcoef, half, j) -> float:
    """x where F' (series) first reaches 0, between samples j - 1 and j of _SIGN_X."""
    from scipy.optimize import brentq

    if j == 0:
        return 1.0

    def fprime(x):
        return _clenshaw(dcoef, x) / half + _clenshaw(coef, x)

    return brentq(fprime, _SIGN_X[j], _SIGN_X[j - 1], xtol=1e-15, rtol=1e-15)


def _fit_exact(law: FrictionLaw, hi: float, lo: float, builder: _PathBuilder, t_hi: float,
               branch: int) -> float:
    """Panels covering exactly [lo, hi] (a panel cut at a fold); returns t̂ at lo."""
    while hi - lo > 0:
        h = hi - lo
        while True:
            plo = lo if h == hi - lo else hi - h
            w = 0.5 * (hi + plo) + 0.5 * (hi - plo) * _XN
            v = np.exp(w)
            coef = _VINV @ (law.stress(v) / v)
            tol = _TAIL_TOL if h > _H_NOISE else _TAIL_TOL_NOISE
            if np.max(np.abs(coef[-3:])) <= tol * np.max(np.abs(coef)) or h <= _H_MIN:
                break
            h *= 0.5
        half = 0.5 * (hi - plo)
        dcoef, icoef, _, dt = _panel_analysis(coef, half, _SIGN_X)
        builder.add(hi, plo, coef, dcoef, icoef, t_hi, t_hi + dt, branch)
        hi, t_hi = plo, t_hi + dt
    return t_hi


_SCAN_X = np.linspace(1.0, -1.0, 257)  # where F is sampled on the way to V̂_c


@jit(nogil=True)
def _first_below(coef, mid, half, floor, xs):
    """Index of the first x in xs (descending) where the series' F = g e^w < floor; -1 if none."""
    for k in range(xs.shape[0]):
        if _clenshaw(coef, xs[k]) * math.exp(mid + half * xs[k]) < floor:
            return k
    return -1


def _slow_branch(law: FrictionLaw, w_b: float, sigma_b: float) -> float:
    """ln V̂_c: the largest w < w_b with F(e^w) = sigma_b (on a rising branch).

    Walks panels (Chebyshev series of g, as on the path) down from w_b and
    samples F = g e^w at 257 points per panel: the first sample below
    sigma_b brackets the crossing (F first rises from its minimum at w_b,
    passes a maximum and falls back through sigma_b, so F' > 0 there),
    found by Brent's method on the series and polished by Newton steps on F
    itself. A dip below sigma_b narrower than 1/128 of a panel is not seen.
    """
    from scipy.optimize import brentq

    floor = sigma_b * (1.0 - 1e-13)  # a crossing must clear F's rounding at the fold
    hi, h = w_b, _H_START
    while hi > _U_FLOOR:
        lo, coef, h_used = _fit_panel(law, hi, h)
        half, mid = 0.5 * h_used, 0.5 * (hi + lo)
        k = _first_below(coef, mid, half, floor, _SCAN_X)
        if k < 0:
            hi = lo
            h = min(2.0 * h_used, _H_MAX)
            continue

        def sig(x, c=coef, m=mid, hf=half):
            return _clenshaw(c, x) * math.exp(m + hf * x) - sigma_b

        xa, xb = (_SCAN_X[k - 1], _SCAN_X[k]) if k > 0 else (1.0, 1.0)
        x = xa if sig(xa) <= 0 else brentq(sig, xb, xa, xtol=1e-15, rtol=1e-15)
        w = mid + half * x
        dcoef = _cheb_der(coef)
        for _ in range(3):  # Newton on F itself: dF/dw = F'(V) V from the series
            xx = (w - mid) / half
            slope_w = (_clenshaw(dcoef, xx) / half + _clenshaw(coef, xx)) * math.exp(w)
            step = (float(law.stress(np.array([math.exp(w)]))[0]) - sigma_b) / slope_w
            if not (math.isfinite(step) and abs(step) < half):
                break
            w -= step
            if abs(step) < 1e-15 * max(1.0, abs(w)):
                break
        return min(w, w_b)
    raise SolverError(f"no quasi-steady state below the fold at V_hat = {math.exp(w_b):.6g}: "
                      f"the friction law never falls below sigma_hat = {sigma_b:.6g}")


def _build_path(law: FrictionLaw, w0: float, t_end: float, at_fold: str = "jump"):
    """Panels from w0 down until t̂ > t_end, jumping at every fold (at_fold="jump").

    Returns (path, event, x_event, jumps): event is None, "runaway" (F' <= 0
    at V̂0) or "impasse" (a fold with at_fold="stop"; x on the last panel
    where F' = 0).
    """
    b = _PathBuilder()
    jumps: list[FoldJump] = []
    hi, t_hi, h, branch = w0, 0.0, _H_START, 0
    event, x_ev = None, None
    while True:
        lo, coef, h_used = _fit_panel(law, hi, h)
        half = 0.5 * h_used
        dcoef, icoef, fp, dt = _panel_analysis(coef, half, _SIGN_X)
        t_lo = t_hi + dt
        b.add(hi, lo, coef, dcoef, icoef, t_hi, t_lo, branch)
        nonpos = np.nonzero(fp <= 0)[0]
        if nonpos.size:
            x_ev = _fold_root(coef, dcoef, half, int(nonpos[0]))
            if len(b) == 1 and x_ev == 1.0:
                return b.path(), "runaway", x_ev, jumps
            if at_fold == "stop":
                event = "impasse"
                break
            # jump: cut this panel at the fold, then go on from V̂_c
            w_b = 0.5 * (hi + lo) + half * x_ev
            t_b = _t_at(coef, icoef, half, t_hi, x_ev)
            b.pop()
            if hi - w_b > _W_CUT_MIN:
                _fit_exact(law, hi, w_b, b, t_hi, branch)
            sigma_b = float(law.stress(np.array([math.exp(w_b)]))[0])
            w_c = _slow_branch(law, w_b, sigma_b)
            if not w_c < w_b - 1e-12 * max(1.0, abs(w_b)):
                raise SolverError(f"the jump at the fold V_hat = {math.exp(w_b):.10g} found no "
                                  "lower branch below it (a degenerate fold of the friction "
                                  "law)")
            jumps.append(FoldJump(t_b, sigma_b, math.exp(w_b), math.exp(w_c)))
            branch += 1
            hi, t_hi, h = w_c, t_b, _H_START
            continue  # at least one panel on the new branch, even past t_end
        if not (t_lo >= t_hi and math.isfinite(t_lo)):
            raise SolverError(f"t(V) decreased on the panel below V_hat = {math.exp(hi):.6g}")
        hi, t_hi = lo, t_lo
        h = min(2.0 * h_used, _H_MAX)
        if t_hi > t_end or hi <= _U_FLOOR:
            break
    return b.path(), event, x_ev, jumps


def _t_at(coef, icoef, half, t_hi, x) -> float:
    """t̂ at x on one panel (see _t_of_x)."""
    return float(t_hi + np.sum(coef) - _clenshaw(coef, x)
                 + half * (np.sum(icoef) - _clenshaw(icoef, x)))


def _pad(rows: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    width = max(len(r) for r in rows)
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


@jit(nogil=True)
def _clenshaw(c, x):
    """Chebyshev series c (1-D) at x."""
    b1 = 0.0
    b2 = 0.0
    for j in range(c.shape[0] - 1, 0, -1):
        b1, b2 = 2.0 * x * b1 - b2 + c[j], b1
    return x * b1 - b2 + c[0]


@jit(nogil=True)
def _invert_kernel(hi, lo, coef, dcoef, icoef, t_hi, t_lo, c, targets):
    n = targets.shape[0]
    m = hi.shape[0]
    v = np.empty(n)
    sig = np.empty(n)
    g_end = _clenshaw(coef[m - 1], -1.0)
    for i in range(n):
        t = targets[i]
        if t >= t_lo[m - 1]:  # F = c V below the last panel: V = V_end e^{-(t - t_end)/c}
            ve = math.exp(lo[m - 1] - (t - t_lo[m - 1]) / c)
            v[i] = ve
            sig[i] = g_end * ve
            continue
        # panel k with t_hi[k] <= t < t_lo[k] (t_hi increasing)
        k_lo, k_hi = 0, m - 1
        while k_lo < k_hi:
            mid = (k_lo + k_hi + 1) // 2
            if t_hi[mid] <= t:
                k_lo = mid
            else:
                k_hi = mid - 1
        k = k_lo
        half = 0.5 * (hi[k] - lo[k])
        s_c = 0.0
        for j in range(coef.shape[1]):
            s_c += coef[k, j]
        s_ic = 0.0
        for j in range(icoef.shape[1]):
            s_ic += icoef[k, j]
        span = t_lo[k] - t_hi[k]
        x = 1.0 - 2.0 * (t - t_hi[k]) / span if span > 0 else 1.0
        xa, xb = -1.0, 1.0  # t(xb) <= t <= t(xa); t decreases in x
        for _ in range(100):
            gx = _clenshaw(coef[k], x)
            r = t_hi[k] + s_c - gx + half * (s_ic - _clenshaw(icoef[k], x)) - t
            if r > 0:
                xa = x
            elif r < 0:
                xb = x
            else:
                break
            dtdx = -(_clenshaw(dcoef[k], x) + half * gx)
            newton = x - r / dtdx if dtdx < 0 else 2.0  # 2.0: outside, forces bisection
            x_new = newton if xa <= newton <= xb else 0.5 * (xa + xb)
            if abs(x_new - x) <= 1e-15:
                x = x_new
                break
            x = x_new
        w = 0.5 * (hi[k] + lo[k]) + half * x
        vi = math.exp(w)
        v[i] = vi
        sig[i] = _clenshaw(coef[k], x) * vi
    return v, sig


def _invert(p: _Path, c: float, t_last: float, t: NDArray[np.float64]):
    """(V̂, σ̂) with t̂(V̂) = t, elementwise; exponential tail past the path.

    Safeguarded Newton (bisection where Newton leaves the bracket) on the
    Chebyshev series of the panel holding each time.
    """
    return _invert_kernel(p.hi, p.lo, np.ascontiguousarray(p.coef), p.dcoef,
                          np.ascontiguousarray(p.icoef), p.t_hi, p.t_lo, float(c),
                          np.ascontiguousarray(t, dtype=np.float64))


@dataclass(frozen=True)
class RelaxationResult(TableResult):
    """Quasi-steady relaxation σ̂c(t̂) after the puller stops (Eqs 43-45).

    Attributes
    ----------
    t_hat : ndarray
        Time since the stop, t/t*, dimensionless (t* = σ*/(K_b V*)).
    sigma_hat : ndarray
        Stress σ̂c = σ_c/σ*, dimensionless.
    V_hat : ndarray
        Creep velocity V̂c = V_c/V*, dimensionless.
    bonds : ndarray
        Total bond fraction N/N0 along the relaxation, dimensionless.
    strong_bonds : ndarray
        Strong bond fraction N_s/N0, dimensionless.
    V0_hat : float
        Pulling velocity before the stop, dimensionless.
    sigma0_hat : float
        Steady stress before the stop, σ̂0(V̂0), dimensionless.
    branch : ndarray of int
        Branch of the steady law each row is on: 0 before the first jump, k
        after the k-th. At a jump the default grid has two rows at the jump
        time, the first on the old branch (V̂_b), the second on the new (V̂_c).
    event : str
        How it ended: ``"completed"`` (reached t_end, through any folds),
        ``"runaway"`` (V̂0 on a velocity-weakening branch, F'(V̂0) <= 0:
        the interface slips) or, with ``at_fold="stop"`` only,
        ``"impasse"`` (F' reaches 0 on the way down at ``event_t_hat``,
        ``event_V_hat``).
    jumps : tuple of FoldJump
        The jumps of V̂c at folds of the steady law up to t_end, in time
        order (empty when none).
    event_t_hat, event_V_hat : float
        Time and velocity where it ended (t_end and V̂c(t_end) when
        completed), dimensionless.
    message : str
        A sentence saying how it ended.
    decay_constant : float
        c = lim σ̂0/V̂ (V̂ → 0): the late-time decay σ̂c ≈ C e^{-t̂/c},
        dimensionless.
    tail_amplitude : float
        C of that tail, dimensionless.
    """

    t_hat: NDArray[np.float64]
    sigma_hat: NDArray[np.float64]
    V_hat: NDArray[np.float64]
    branch: NDArray[np.int64]
    V0_hat: float
    sigma0_hat: float
    event: str
    event_t_hat: float
    event_V_hat: float
    message: str
    decay_constant: float
    jumps: tuple[FoldJump, ...]
    law: FrictionLaw = field(repr=False, compare=False)
    _path: _Path = field(repr=False, compare=False)
    at_fold: str = "jump"

    _plot_function = "plot_relaxation"

    def _repr_title(self) -> str:
        return f"quasi-steady relaxation from V0_hat = {self.V0_hat:.6g}, {self.event}"

    @functools.cached_property
    def _state(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.law.state(self.V_hat)

    @property
    def bonds(self) -> NDArray[np.float64]:
        """Total bond fraction N/N0 on the grid (computed on first use)."""
        return self._state[0]

    @property
    def strong_bonds(self) -> NDArray[np.float64]:
        """Strong bond fraction N_s/N0 on the grid (computed on first use)."""
        return self._state[1]

    @functools.cached_property
    def tail_amplitude(self) -> float:
        """C in the late-time tail σ̂c ≈ C e^{-t̂/c}, dimensionless."""
        p = self._path
        last = int(np.flatnonzero(p.branch == p.branch[-1])[0])  # first panel, last branch
        if last == 0:
            w_s, g_s = math.log(self.V0_hat), self.sigma0_hat / self.V0_hat
        else:
            w_s, g_s = float(p.hi[last]), float(np.sum(p.coef[last]))  # g at x = 1
        return _tail_amplitude(self.law, w_s, g_s, self.decay_constant, float(p.t_hi[last]))

    @property
    def params(self) -> StrongBondParams | None:
        """The bond-model parameters (None for a custom friction law)."""
        return getattr(self.law, "params", None)

    @property
    def ended_early(self) -> bool:
        """True for a runaway or an impasse."""
        return self.event != "completed"

    def _eval(self, t_hat: ArrayLike):
        t = as_real_array(t_hat, "t_hat", "time since the stop / t*", lo=0.0, finite=True)
        tt = np.atleast_1d(t).ravel()
        if self.event != "completed" and np.any(tt > self.event_t_hat):
            raise ParameterError(
                f"t_hat = {float(tt.max()):g} is past the end of the quasi-steady solution "
                f"({self.event} at t_hat = {self.event_t_hat:.10g})"
            )
        if self.event == "runaway":
            v, s = np.full_like(tt, self.V0_hat), np.full_like(tt, self.sigma0_hat)
        else:
            v, s = _invert(self._path, self.decay_constant, self.event_t_hat, tt)
        if t.ndim == 0:
            return float(v[0]), float(s[0])
        return v.reshape(t.shape), s.reshape(t.shape)

    def V_at(self, t_hat: ArrayLike):
        """Creep velocity V̂c at times *t_hat* (dimensionless), to full accuracy."""
        return self._eval(t_hat)[0]

    def sigma_at(self, t_hat: ArrayLike):
        """Stress σ̂c at times *t_hat* (dimensionless), to full accuracy.

        t̂(V̂) is inverted by Newton's method on the spectrally accurate
        panel holding each time (no table interpolation). Times past a
        runaway or impasse raise :class:`~softbond.errors.ParameterError`.
        """
        return self._eval(t_hat)[1]

    def time_to_fraction(self, fraction: float) -> float:
        """Time t̂ at which σ̂c falls to ``fraction · σ̂0(V̂0)`` (0 < fraction < 1).

        Raises ParameterError if the solution ends (runaway, impasse) first.
        """
        from scipy.optimize import brentq

        fraction = as_real(fraction, "fraction", "of sigma0", lo=0.0, hi=1.0, lo_open=True,
                           hi_open=True)
        target = fraction * self.sigma0_hat
        if self.event == "runaway":
            raise ParameterError("the relaxation ran away at t_hat = 0")
        p = self._path
        n = len(p.hi)
        sig_lo = np.array([cheb.chebval(-1.0, p.coef[k]) for k in range(n)]) * np.exp(p.lo)
        below = np.nonzero(sig_lo <= target)[0]
        if below.size == 0:
            if self.event != "completed":
                raise ParameterError(
                    f"the stress never falls to {fraction:g} of sigma0 before the "
                    f"{self.event} at t_hat = {self.event_t_hat:.6g}")
            # exponential tail: σ = σ_end e^{-(t - t_end)/c}
            return float(p.t_lo[-1] + self.decay_constant * math.log(sig_lo[-1] / target))
        k = int(below[0])
        half = 0.5 * (p.hi[k] - p.lo[k])
        mid = 0.5 * (p.hi[k] + p.lo[k])

        def resid(x):
            return float(cheb.chebval(x, p.coef[k]) * math.exp(mid + half * x)) - target

        x = brentq(resid, -1.0, 1.0, xtol=1e-15, rtol=1e-15)
        t = float(_t_of_x(p, np.array([k]), np.array([x]))[0])
        if self.event != "completed" and t > self.event_t_hat:
            raise ParameterError(
                f"the stress never falls to {fraction:g} of sigma0 before the "
                f"{self.event} at t_hat = {self.event_t_hat:.6g}")
        return t

    # -- tables -----------------------------------------------------------------
    def columns(self) -> dict[str, NDArray[np.float64]]:
        return {"t_hat": self.t_hat, "sigma_hat": self.sigma_hat, "V_hat": self.V_hat,
                "bonds": self.bonds, "strong_bonds": self.strong_bonds, "branch": self.branch}

    def metadata(self) -> dict[str, Any]:
        return {"V0_hat": self.V0_hat, "sigma0_hat": self.sigma0_hat, "event": self.event,
                "event_t_hat": self.event_t_hat, "event_V_hat": self.event_V_hat,
                "message": self.message, "decay_constant": self.decay_constant,
                "tail_amplitude": self.tail_amplitude, "at_fold": self.at_fold,
                "jumps": [j.to_dict() for j in self.jumps], **self.law.describe()}

    def summary(self, observation_times: tuple[float, ...] = (1.0, 5.0, 20.0),
                fractions: tuple[float, ...] = (0.5, 0.1)) -> dict[str, Any]:
        """The numbers a paper quotes: σ̂c at observation times, the times to
        fall to fractions of σ̂0, c and C; entries past an early end are None."""
        out: dict[str, Any] = {"V0_hat": self.V0_hat, "sigma0_hat": self.sigma0_hat,
                               "event": self.event, "event_t_hat": self.event_t_hat,
                               "decay_constant": self.decay_constant,
                               "tail_amplitude": self.tail_amplitude}
        observation_times = as_real_array(observation_times, "observation_times", lo=0.0,
                                          finite=True).ravel().tolist()
        fractions = as_real_array(fractions, "fractions").ravel().tolist()
        for t in observation_times:
            try:
                out[f"sigma_at_{t:g}"] = float(self.sigma_at(t))
            except ParameterError:
                out[f"sigma_at_{t:g}"] = None
        for f in fractions:
            try:
                out[f"time_to_{f:g}"] = self.time_to_fraction(f)
            except ParameterError:
                out[f"time_to_{f:g}"] = None
        return out


#: most output points of :func:`relax` (eight columns of doubles: 800 MB)
MAX_POINTS = 10_000_000


def _default_grid(t_end: float, n: int) -> NDArray[np.float64]:
    """t̂ = 0 and n - 1 times geometric from 1e-5·t_end (linear if that underflows)."""
    if 1e-5 * t_end > 0:
        return np.concatenate([[0.0], np.geomspace(1e-5 * t_end, t_end, n - 1)])
    return np.linspace(0.0, t_end, n)


def relax(V0_hat: float, params: StrongBondParams | FrictionLaw | None = None,
          t_end: float | None = None, n: int = 1000, *,
          times: ArrayLike | None = None, at_fold: str = "jump") -> RelaxationResult:
    """Quasi-steady stress relaxation after the puller stops (Eqs 43-45).

    Parameters
    ----------
    V0_hat : float
        Pulling velocity before the stop, V0/V*, dimensionless, > 0.
    params : StrongBondParams or FrictionLaw, optional
        Bond-model parameters (default the paper's base set) or any steady
        friction law F(V̂) to relax along.
    t_end : float, optional
        Last time of the output grid, t/t*, dimensionless; default
        ``max(50, 10 c)``. :meth:`RelaxationResult.sigma_at` also works
        beyond it (exponential tail).
    n : int
        Points on the output grid: t̂ = 0 and n - 1 geometric from
        1e-5·t_end, which resolves the fast initial drop and the slow tail;
        each jump adds two rows at its time (one on either branch).
    times : array_like, optional
        Output times instead of the default grid (t/t*, >= 0, increasing);
        *t_end* then defaults to the last of them. A row at a jump's time
        is on the new branch (V̂_c).
    at_fold : {"jump", "stop"}
        At a fold of the steady law (a local minimum V̂_b of σ̂0 reached on
        the way down): ``"jump"`` (default) continues at constant stress on
        the lower branch from V̂_c (:class:`FoldJump`); ``"stop"`` ends the
        relaxation there as an ``"impasse"``.

    Returns
    -------
    RelaxationResult
        With ``event`` "completed" (also through folds), "runaway" or, with
        ``at_fold="stop"``, "impasse"; an early end keeps the solution up to
        the event (the grid stops there).
    """
    law = _as_law(params)
    v0 = as_real(V0_hat, "V0_hat", "pulling velocity / V*", positive=True, finite=True)
    if at_fold not in AT_FOLD:
        raise ParameterError(f"at_fold must be one of {', '.join(AT_FOLD)} (what to do at a fold "
                             f"of the steady law); got {at_fold!r}")
    grid = None
    if times is not None:
        grid = as_real_array(times, "times", "output times / t*", lo=0.0, finite=True).ravel()
        if grid.size == 0 or np.any(np.diff(grid) < 0):
            raise ParameterError("times must be finite, >= 0 and non-decreasing")
        if t_end is None:
            t_end = max(float(grid[-1]), 1e-12)
    else:
        n = as_int(n, "n", "number of output points", lo=2, hi=MAX_POINTS)
    c = float(law.zero_velocity_slope())
    if not (c > 0 and math.isfinite(c)):
        raise SolverError(f"the friction law's zero-velocity slope c = {c!r} is not finite "
                          "and positive; the relaxation has no exponential tail")
    if t_end is None:
        t_end = max(50.0, 10.0 * c)
    t_end = as_real(t_end, "t_end", "last output time / t*", positive=True, finite=True)

    sigma0 = float(law.stress(np.array([v0]))[0])
    w0 = math.log(v0)
    path, event, x_ev, all_jumps = _build_path(law, w0, t_end, at_fold)
    jumps = tuple(j for j in all_jumps if j.t_hat <= t_end)
    ctx = (law, path, v0, sigma0, c, jumps, at_fold)
    if event == "runaway":
        slope0 = float(_slope_of_x(path, np.array([0]), np.array([1.0]))[0])
        msg = (f"runaway: V0_hat = {v0:g} is on a velocity-weakening branch "
               f"(dsigma0/dV = {slope0:.4g} <= 0): steady sliding before the stop is "
               "unstable for a soft block and the quasi-steady model does not apply; "
               "the time-dependent model shows what happens instead (`softbond simulate`, "
               "softbond.simulate)")
        return _build(ctx, np.array([0.0]), "runaway", 0.0, v0, msg)
    if event == "impasse":
        k = len(path.hi) - 1
        ev_t = float(_t_of_x(path, np.array([k]), np.array([x_ev]))[0])
        half = 0.5 * (path.hi[k] - path.lo[k])
        ev_v = math.exp(0.5 * (path.hi[k] + path.lo[k]) + half * x_ev)
        if ev_t > t_end:
            event = "completed"
        else:
            msg = (f"impasse: dsigma0/dV reaches 0 at V_hat = {ev_v:.10g} (a local minimum "
                   f"of the friction law) at t_hat = {ev_t:.10g}; stopped there as asked "
                   "(at_fold='stop'; the default at_fold='jump' continues on the slow branch)")
            if grid is None:
                grid = _default_grid(ev_t, n)
            else:
                grid = grid[grid <= ev_t]
            return _build(ctx, grid, "impasse", ev_t, ev_v, msg)
    if grid is None:
        grid = _default_grid(t_end, n)
        if jumps:  # a row on either side of each jump
            tj = np.array([j.t_hat for j in jumps])
            grid = np.sort(np.concatenate([grid, tj, tj]))
    v_end, _ = _invert(path, c, t_end, np.array([t_end]))
    msg = f"completed: relaxed to t_hat = {t_end:g}"
    if jumps:
        parts = "; ".join(f"V_hat {j.V_before:.6g} -> {j.V_after:.6g} at t_hat = {j.t_hat:.6g}"
                          for j in jumps)
        msg += (f" through {len(jumps)} fold{'s' if len(jumps) > 1 else ''} of the steady "
                f"law, the creep velocity jumping at constant stress ({parts})")
    return _build(ctx, grid, "completed", t_end, float(v_end[0]), msg)


def _tail_amplitude(law: FrictionLaw, w0: float, g0: float, c: float,
                    t0: float = 0.0) -> float:
    """C in σ̂c ≈ C e^{-t̂/c}, on the last branch, which starts at t̂ = t0 from
    w0 = ln V̂ (V̂0, or V̂_c of the last jump): t̂ ≈ A + c ln(e^{w0}/V̂) as
    V̂ → 0 with A = t0 + g(w0) - c + ∫_{-∞}^{w0} (g(w) - c) dw, so
    C = c e^{w0} e^{A/c}."""
    edges = np.concatenate([w0 - np.arange(0, 61) * 0.5, [w0 - 120.0]])
    ua, ub = edges[1:], edges[:-1]
    half = 0.5 * (ub - ua)
    mid = 0.5 * (ub + ua)
    w = mid[:, None] + half[:, None] * _GL_X
    # below V̂ = 1e-300, F = cV̂ to rounding (g - c = 0), and e^{-w} would overflow
    ok = w >= _U_FLOOR
    vals = np.zeros_like(w)
    vals[ok] = law.stress(np.exp(w[ok])) * np.exp(-w[ok]) - c
    integral = float(np.sum(half * (vals @ _GL_W)))
    a = t0 + g0 - c + integral
    return math.exp(min(math.log(c) + w0 + a / c, 700.0))


def _build(ctx, grid, event, ev_t, ev_v, msg) -> RelaxationResult:
    law, path, v0, sigma0, c, jumps, at_fold = ctx
    branch = np.zeros(grid.shape, dtype=np.int64)
    if event == "runaway":
        v, s = np.array([v0]), np.array([sigma0])
    else:
        v, s = _invert(path, c, ev_t, grid)
        at0 = grid == 0
        v[at0], s[at0] = v0, sigma0
        if jumps:
            tj = np.array([j.t_hat for j in jumps])
            branch = np.searchsorted(tj, grid, side="right").astype(np.int64)
            for k, j in enumerate(jumps):
                rows = np.flatnonzero(grid == j.t_hat)
                s[rows] = j.sigma_hat  # the stress is continuous: F(V_c) = F(V_b)
                v[rows] = j.V_after
                if rows.size >= 2:  # the first row at the jump is on the old branch
                    v[rows[0]], branch[rows[0]] = j.V_before, k
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(v))):
        raise SolverError("non-finite stress or velocity on the relaxation path")
    return RelaxationResult(
        t_hat=grid, sigma_hat=s, V_hat=v, branch=branch, V0_hat=v0, sigma0_hat=sigma0,
        event=event, event_t_hat=float(ev_t), event_V_hat=float(ev_v), message=msg,
        decay_constant=c, jumps=jumps, law=law, _path=path, at_fold=at_fold,
    )
