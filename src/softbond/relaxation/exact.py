"""The exact engine: adaptive Chebyshev panels of the quasi-steady relaxation (Eqs 43-45).

With w = ln V̂ and g(w) = F(e^w) e^{-w} (F = σ̂0, the steady law), t̂(w) =
g(w0) - g(w) + ∫_w^{w0} g ds. From w0 = ln V̂0 downwards, g is represented on
adaptive panels by 16-point Chebyshev interpolants (panel width halved until
the last coefficients fall below 1e-14 of the largest; F is analytic in w,
so this is spectrally accurate). t̂(w), its antiderivative and F' then
follow exactly from the series; σ̂c at any time is found by safeguarded
Newton inversion of t̂(w) on the panel that holds it, and σ̂c = g(w) e^w.
F' <= 0 at V̂0 is a runaway; F' = 0 further down (a root of the series of
F') is a fold, where V̂ jumps at constant stress to the lower rising branch
(the first crossing of the series of F below the fold, polished by Newton
steps on F itself) and the panels go on from there (docs/model.md §6
"Quasi-steady relaxation"). The front is :func:`softbond.relaxation.relax`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

from .._numba import jit
from ..errors import SolverError
from ._chebyshev import cheb_der, cheb_int, clenshaw
from .events import IMPASSE, RUNAWAY, FoldJump
from .laws import FrictionLaw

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


def _fit_panel(law: FrictionLaw, hi: float, h: float, lo_exact: float | None = None):
    """Chebyshev series of g on [hi - h, hi], halving h until it resolves g.

    Returns (lo, coef, h). With *lo_exact* (a panel cut at a fold) the first
    try is exactly [lo_exact, hi] (h = hi - lo_exact), and a panel of width
    _H_MIN or less is accepted, since a cut may be narrower than that.
    """
    while True:
        lo = lo_exact if lo_exact is not None and h == hi - lo_exact else hi - h
        span = h if lo_exact is None else hi - lo
        w = 0.5 * (hi + lo) + 0.5 * span * _XN
        v = np.exp(w)
        coef, finite, tail, scale = _panel_series(law._values(v) / v, _VINV)
        if not finite:
            raise SolverError(f"the friction law gave a non-finite stress near V_hat = "
                              f"{math.exp(hi):.6g} (a stress beyond the largest double, "
                              "1.8e308, or a law that is not defined there)")
        if h <= _H_MIN:
            if lo_exact is not None:
                return lo, coef, h
            raise SolverError(f"the friction law is not smooth near V_hat = "
                              f"{math.exp(hi):.6g}: panels of width {h:g} in ln V "
                              "do not resolve it")
        # on narrow panels the tail is rounding noise of F (up to ~1e-12 where the
        # closed form cancels), not missing resolution: accept it there
        tol = _TAIL_TOL if h > _H_NOISE else _TAIL_TOL_NOISE
        if tail <= tol * scale:
            return lo, coef, h
        h *= 0.5


@jit(nogil=True)
def _panel_series(vals, vinv):
    """(coef, all values finite, max |last 3 coef|, max |coef|) of one panel:
    the Chebyshev series vinv @ vals and its tail, compiled (a dozen numpy
    calls' overhead per panel otherwise)."""
    n = vals.shape[0]
    finite = True
    for j in range(n):
        if not math.isfinite(vals[j]):
            finite = False
    coef = np.zeros(n)
    if not finite:
        return coef, finite, 0.0, 0.0
    tail = 0.0
    scale = 0.0
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += vinv[i, j] * vals[j]
        coef[i] = acc
        scale = max(scale, abs(acc))
        if i >= n - 3:
            tail = max(tail, abs(acc))
    return coef, finite, tail, scale


@jit(nogil=True)
def _panel_analysis(coef, half, sign_x):
    """(dcoef, icoef, F' at sign_x, t(lo) - t(hi)) of one panel's series."""
    dcoef = cheb_der(coef)
    icoef = cheb_int(coef)
    fp = np.empty(sign_x.shape[0])
    for i in range(sign_x.shape[0]):
        fp[i] = clenshaw(dcoef, sign_x[i]) / half + clenshaw(coef, sign_x[i])
    s_c = 0.0
    for j in range(coef.shape[0]):
        s_c += coef[j]
    s_ic = 0.0
    for j in range(icoef.shape[0]):
        s_ic += icoef[j]
    dt = s_c - clenshaw(coef, -1.0) + half * (s_ic - clenshaw(icoef, -1.0))
    return dcoef, icoef, fp, dt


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
        return cheb.chebval(x, dcoef) / half + cheb.chebval(x, coef)

    return brentq(fprime, _SIGN_X[j], _SIGN_X[j - 1], xtol=1e-15, rtol=1e-15)


def _fit_exact(law: FrictionLaw, hi: float, lo: float, builder: _PathBuilder, t_hi: float,
               branch: int) -> float:
    """Panels covering exactly [lo, hi] (a panel cut at a fold); returns t̂ at lo."""
    while hi - lo > 0:
        plo, coef, _ = _fit_panel(law, hi, hi - lo, lo_exact=lo)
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
        if clenshaw(coef, xs[k]) * math.exp(mid + half * xs[k]) < floor:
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
            return cheb.chebval(x, c) * math.exp(m + hf * x) - sigma_b

        xa, xb = (_SCAN_X[k - 1], _SCAN_X[k]) if k > 0 else (1.0, 1.0)
        x = xa if sig(xa) <= 0 else brentq(sig, xb, xa, xtol=1e-15, rtol=1e-15)
        w = mid + half * x
        dcoef = cheb.chebder(coef)
        for _ in range(3):  # Newton on F itself: dF/dw = F'(V) V from the series
            xx = (w - mid) / half
            slope_w = (cheb.chebval(xx, dcoef) / half + cheb.chebval(xx, coef)) * math.exp(w)
            step = (float(law._values(np.array([math.exp(w)]))[0]) - sigma_b) / slope_w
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
                return b.path(), RUNAWAY, x_ev, jumps
            if at_fold == "stop":
                event = IMPASSE
                break
            # jump: cut this panel at the fold, then go on from V̂_c
            w_b = 0.5 * (hi + lo) + half * x_ev
            t_b = _t_at(coef, icoef, half, t_hi, x_ev)
            b.pop()
            if hi - w_b > _W_CUT_MIN:
                _fit_exact(law, hi, w_b, b, t_hi, branch)
            sigma_b = float(law._values(np.array([math.exp(w_b)]))[0])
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
    return float(t_hi + np.sum(coef) - cheb.chebval(x, coef)
                 + half * (np.sum(icoef) - cheb.chebval(x, icoef)))


def _pad(rows: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    width = max(len(r) for r in rows)
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


@jit(nogil=True)
def _invert_kernel(hi, lo, coef, dcoef, icoef, t_hi, t_lo, c, targets):
    n = targets.shape[0]
    m = hi.shape[0]
    v = np.empty(n)
    sig = np.empty(n)
    g_end = clenshaw(coef[m - 1], -1.0)
    k_prev, t_prev, x_prev, x_lin_prev = -1, 0.0, 0.0, 0.0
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
        if k == k_prev and abs(t - t_prev) < 0.05 * span:  # a near neighbour: start there
            x = min(max(x_prev + (x - x_lin_prev), -1.0), 1.0)
        xa, xb = -1.0, 1.0  # t(xb) <= t <= t(xa); t decreases in x
        for _ in range(100):
            gx = clenshaw(coef[k], x)
            r = t_hi[k] + s_c - gx + half * (s_ic - clenshaw(icoef[k], x)) - t
            if r > 0:
                xa = x
            elif r < 0:
                xb = x
            else:
                break
            dtdx = -(clenshaw(dcoef[k], x) + half * gx)
            newton = x - r / dtdx if dtdx < 0 else 2.0  # 2.0: outside, forces bisection
            x_new = newton if xa <= newton <= xb else 0.5 * (xa + xb)
            if abs(x_new - x) <= 1e-15:
                x = x_new
                break
            x = x_new
        k_prev, t_prev, x_prev = k, t, x
        x_lin_prev = 1.0 - 2.0 * (t - t_hi[k]) / span if span > 0 else 1.0
        w = 0.5 * (hi[k] + lo[k]) + half * x
        vi = math.exp(w)
        v[i] = vi
        sig[i] = clenshaw(coef[k], x) * vi
    return v, sig


def _invert(p: _Path, c: float, t: NDArray[np.float64]):
    """(V̂, σ̂) with t̂(V̂) = t, elementwise; exponential tail past the path.

    Safeguarded Newton (bisection where Newton leaves the bracket) on the
    Chebyshev series of the panel holding each time.
    """
    return _invert_kernel(p.hi, p.lo, np.ascontiguousarray(p.coef), p.dcoef,
                          np.ascontiguousarray(p.icoef), p.t_hi, p.t_lo, float(c),
                          np.ascontiguousarray(t, dtype=np.float64))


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
    vals[ok] = law._values(np.exp(w[ok])) * np.exp(-w[ok]) - c
    integral = float(np.sum(half * (vals @ _GL_W)))
    a = t0 + g0 - c + integral
    return math.exp(min(math.log(c) + w0 + a / c, 700.0))
