"""The exact engine: adaptive Chebyshev panels of the quasi-steady relaxation (Eqs 43-45).

With w = ln V̂ and g(w) = F(e^w) e^{-w} (F = σ̂0, the steady law), t̂(w) =
g(w0) - g(w) + ∫_w^{w0} g ds. From w0 = ln V̂0 downwards, g is represented on
adaptive panels by 16-point Chebyshev interpolants (each accepted when its
last coefficients fall below 1e-14 of the largest; F is analytic in w, so
this is spectrally accurate), built in one compiled pass by
:mod:`._path`. t̂(w), its antiderivative and F' then follow exactly from
the series; σ̂c at any time is found by safeguarded third-order steps on
t̂(w) on the panel that holds it (from the previous root when the times come
in order), and σ̂c = g(w) e^w.
F' <= 0 at V̂0 is a runaway; F' = 0 further down (a root of the series of
F') is a fold, where V̂ jumps at constant stress to the lower rising branch
(the first crossing of the series of F below the fold, polished by Newton
steps on F itself) and the panels go on from there (docs/model.md §6
"Quasi-steady relaxation"). The front is :func:`softbond.relaxation.relax`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

from .._numba import jit
from ..errors import SolverError
from . import _path as _pk
from ._chebyshev import cheb_basis, cheb_der, clenshaw
from .events import IMPASSE, RUNAWAY, FoldJump
from .laws import FrictionLaw

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


class _Path:
    """Panels k = 0, 1, ... from w0 = ln V̂0 downwards: the rows of the table
    :func:`._path.path_kernel` fills (its columns ``C_*``), read as views.

    Panel k spans w in [lo[k], hi[k]] (hi[0] = w0, hi[k+1] = lo[k]),
    w = mid + half·x with x in [-1, 1]; ``coef[k]`` is the Chebyshev series
    of g(w) = F(e^w) e^{-w} in x, ``icoef[k]`` its antiderivative in x (zero
    at x = -1), and ``t_hi[k]`` the time at the panel's upper edge. After a
    jump at a fold the panels go on from V̂_c (``branch[k]`` counts the jumps
    before panel k), so ``lo[k] != hi[k+1]`` there while ``t_lo[k] = t_hi[k+1]``.
    """

    __slots__ = ("table",)

    def __init__(self, table: NDArray[np.float64]) -> None:
        self.table = table  # C-contiguous, one row a panel (the compiled inversion reads it)

    hi = property(lambda self: self.table[:, _pk.C_HI])
    lo = property(lambda self: self.table[:, _pk.C_LO])
    t_hi = property(lambda self: self.table[:, _pk.C_THI])
    t_lo = property(lambda self: self.table[:, _pk.C_TLO])
    coef = property(lambda self: self.table[:, _pk.C_COEF:_pk.C_COEF + _pk.M])
    dcoef = property(lambda self: self.table[:, _pk.C_DCOEF:_pk.C_DCOEF + _pk.M])
    icoef = property(lambda self: self.table[:, _pk.C_ICOEF:_pk.C_ICOEF + _pk.M + 1])
    branch = property(lambda self: self.table[:, _pk.C_BRANCH].astype(np.int64))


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


_MESSAGES = {
    _pk.NONFINITE: "the friction law gave a non-finite stress near V_hat = {v:.6g} (a stress "
                   "beyond the largest double, 1.8e308, or a law that is not defined there)",
    _pk.NOT_SMOOTH: "the friction law is not smooth near V_hat = {v:.6g}: panels of width "
                    f"{_pk.H_MIN:g} in ln V do not resolve it",
    _pk.T_DECREASED: "t(V) decreased on the panel below V_hat = {v:.6g}",
    _pk.NO_LOWER_BRANCH: "no quasi-steady state below the fold at V_hat = {v:.6g}: the "
                         "friction law never falls below sigma_hat = {s:.6g}",
    _pk.DEGENERATE: "the jump at the fold V_hat = {v:.10g} found no lower branch below it (a "
                    "degenerate fold of the friction law)",
}


def _build_path(law: FrictionLaw, w0: float, t_end: float, at_fold: str = "jump",
                t0: float = 0.0, h0: float = _pk.H_START):
    """Panels from w0 (at t̂ = t0; first width h0) down until t̂ > t_end, jumping at
    every fold (at_fold="jump").

    Returns (path, event, x_event, jumps): event is None, "runaway" (F' <= 0
    at V̂0) or "impasse" (a fold with at_fold="stop"; x on the last panel
    where F' = 0). The strong bond model's law runs compiled; any other law
    runs the same algorithm with its Python callable (:mod:`._path`).
    """
    args = law._kernel_args()
    compiled = args is not None
    kernel = _pk.path_kernel_compiled if compiled else _pk.path_kernel
    lawarg = args if compiled else law
    table = np.empty((64, _pk.N_COLUMNS))
    jumps: list[FoldJump] = []
    n, w, t, h = 0, float(w0), float(t0), float(h0)
    while True:  # a segment of panels: from V̂0, then from V̂_c after each jump
        st, m, ev, x_ev, w_at, s_at = kernel(lawarg, w, t, h, float(t_end), at_fold == "stop",
                                             table, n, len(jumps))
        if st == _pk.FULL:  # a larger table, the segments so far kept
            table = np.concatenate([table[:n], np.empty((3 * table.shape[0], _pk.N_COLUMNS))])
            continue
        if st != _pk.OK:
            raise SolverError(_MESSAGES[st].format(v=math.exp(w_at), s=s_at))
        n = m
        if ev != _pk.EV_FOLD:
            break
        w_b, t_b = w_at, s_at
        jump = _pk.jump_kernel_compiled if compiled else _pk.jump_kernel
        st, sigma_b, w_c = jump(lawarg, w_b)
        if st == _pk.OK and not w_c < w_b - 1e-12 * max(1.0, abs(w_b)):
            st, w_c = _pk.DEGENERATE, w_b
        if st != _pk.OK:
            raise SolverError(_MESSAGES[st].format(v=math.exp(w_c), s=sigma_b))
        jumps.append(FoldJump(float(t_b), float(sigma_b), math.exp(w_b), math.exp(w_c)))
        w, t, h = w_c, t_b, _pk.H_START  # at least one panel on the new branch, even past t_end
    path = _Path(table[:n])  # its first n rows: C-contiguous still
    event = {_pk.EV_NONE: None, _pk.EV_RUNAWAY: RUNAWAY, _pk.EV_IMPASSE: IMPASSE}[ev]
    return path, event, (x_ev if event else None), jumps


def _continue(p: _Path, law: FrictionLaw, t_end: float, at_fold: str = "jump"):
    """Path *p* continued from its last panel down until t̂ > t_end (or V̂ <=
    1e-300 for t_end = inf), through any folds on the way.

    Returns (path, jumps, event, x_event) as :func:`_build_path` does for the
    part added: the jumps there, and event "impasse" (at_fold="stop") if it
    meets a fold, the path then ending at the fold (x_event on its last panel).
    """
    h0 = min(2.0 * float(p.hi[-1] - p.lo[-1]), _pk.H_MAX)
    q, event, x_ev, jumps = _build_path(law, float(p.lo[-1]), t_end, at_fold,
                                        float(p.t_lo[-1]), h0)
    added = q.table.copy()
    added[:, _pk.C_BRANCH] += p.table[-1, _pk.C_BRANCH]  # jumps before the first added panel
    return _Path(np.concatenate([p.table, added])), jumps, event, x_ev


def _extend(p: _Path, law: FrictionLaw, t_end: float) -> _Path | None:
    """Path *p* (no jumps) continued until t̂ > t_end, or None if the
    continuation meets a fold or an event (then relax from scratch)."""
    q, jumps, event, _ = _continue(p, law, t_end)
    return None if event is not None or jumps else q


@jit(nogil=True)
def _panel_series_t(coef, dcoef, icoef, half, t_hi, tser, d1, d2):
    """The series in x of t̂ (tser), dt̂/dx (d1) and d²t̂/dx² (d2) on one panel:
    t̂ = t_hi + g(1) - g(x) + half·(G(1) - G(x)), so dt̂/dx = -(g' + half·g)."""
    m = coef.shape[0]
    const = t_hi
    for j in range(m):
        const += coef[j] + half * icoef[j]
    const += half * icoef[m]
    for j in range(m + 1):
        tser[j] = -half * icoef[j]
    for j in range(m):
        tser[j] -= coef[j]
        d1[j] = -(dcoef[j] + half * coef[j])
    tser[0] += const
    dd = cheb_der(d1)
    for j in range(m):
        d2[j] = dd[j]


@jit(nogil=True, inline="always")
def _series_at(tser, d1, d2, coef, basis):
    """(t̂, dt̂/dx, d²t̂/dx², g) from the Chebyshev basis at one x: four dot
    products, each in two partial sums (half the chain of dependent adds)."""
    m = coef.shape[0]
    a0 = a1 = b0 = b1 = c0 = c1 = e0 = e1 = 0.0
    for j in range(0, m - 1, 2):
        a0 += tser[j] * basis[j]
        a1 += tser[j + 1] * basis[j + 1]
        b0 += d1[j] * basis[j]
        b1 += d1[j + 1] * basis[j + 1]
        c0 += d2[j] * basis[j]
        c1 += d2[j + 1] * basis[j + 1]
        e0 += coef[j] * basis[j]
        e1 += coef[j + 1] * basis[j + 1]
    for j in range(m - m % 2, m):
        a0 += tser[j] * basis[j]
        b0 += d1[j] * basis[j]
        c0 += d2[j] * basis[j]
        e0 += coef[j] * basis[j]
    return a0 + a1 + tser[m] * basis[m], b0 + b1, c0 + c1, e0 + e1


@jit(nogil=True, inline="always")
def _solve_x(t, x, xa, xb, tser, d1, d2, coef, half, basis):
    """x in [xa, xb] with t̂(x) = t from the start x: safeguarded third-order
    steps δx = s - (t̂''/2t̂') s², s = -(t̂ - t)/t̂' (the inverse function's
    Taylor series; one Chebyshev basis per step for t̂, its two derivatives and
    g). Returns (x, g(x), 1/t̂'(x), t̂''(x))."""
    for _ in range(100):
        cheb_basis(x, basis)
        tv, t1, t2, gx = _series_at(tser, d1, d2, coef, basis)
        r = tv - t
        inv = 1.0 / t1 if t1 < 0 else 0.0
        if r == 0.0:
            return x, gx, inv, t2
        if r > 0:  # t̂ decreases in x: the root is above x
            xa = x
        else:
            xb = x
        s = -r * inv
        q = 0.5 * t2 * inv
        step = s - q * s * s if t1 < 0 else 2.0  # 2.0: outside any bracket, bisect
        x_new = x + step
        if not (xa <= x_new <= xb):
            x_new = 0.5 * (xa + xb)
            if abs(x_new - x) <= 1e-15:
                return x_new, gx - (x_new - x) * (t1 + half * gx), inv, t2
        elif abs(step) <= 1e-7 and abs(step * q) <= 1e-7:
            # third order: the error after this step is ~1e-21; g there to
            # first order (dg/dx = -dt̂/dx - half·g)
            return x_new, gx - step * (t1 + half * gx), inv, t2
        x = x_new
    return x, gx, inv, t2


@jit(nogil=True)
def _invert_kernel(table, c, targets):
    """(V̂, σ̂) at each time of *targets*, on the panels of *table* (see :func:`_invert`)."""
    n = targets.shape[0]
    m = table.shape[0]
    w = _pk.M
    v = np.empty(n)
    sig = np.empty(n)
    c_coef, c_dcoef, c_icoef = _pk.C_COEF, _pk.C_DCOEF, _pk.C_ICOEF
    lo_end, t_end = table[m - 1, _pk.C_LO], table[m - 1, _pk.C_TLO]
    g_end = clenshaw(table[m - 1, c_coef:c_coef + w], -1.0)
    tser, d1, d2, gser = np.empty(w + 1), np.empty(w), np.empty(w), np.empty(w)
    basis = np.empty(w + 1)
    k_cur, t_prev, x_prev, inv1, t2p = -1, 0.0, 0.0, 0.0, 0.0
    hi_k = lo_k = half = 0.0
    finite = True
    for i in range(n):
        t = targets[i]
        if t >= t_end:  # F = c V below the last panel: V = V_end e^{-(t - t_end)/c}
            ve = math.exp(lo_end - (t - t_end) / c)
            v[i] = ve
            sig[i] = g_end * ve
            finite = finite and math.isfinite(sig[i]) and math.isfinite(ve)
            continue
        # panel k: the last with t_hi[k] <= t (t_hi increasing); the previous one first
        k = k_cur
        if not (k >= 0 and table[k, _pk.C_THI] <= t
                and (k == m - 1 or t < table[k + 1, _pk.C_THI])):
            k_lo, k_hi = 0, m - 1
            while k_lo < k_hi:
                mid = (k_lo + k_hi + 1) // 2
                if table[mid, _pk.C_THI] <= t:
                    k_lo = mid
                else:
                    k_hi = mid - 1
            k = k_lo
        t_hi = table[k, _pk.C_THI]
        span = table[k, _pk.C_TLO] - t_hi
        if k != k_cur:
            hi_k, lo_k = table[k, _pk.C_HI], table[k, _pk.C_LO]
            half = 0.5 * (hi_k - lo_k)
            _panel_series_t(table[k, c_coef:c_coef + w], table[k, c_dcoef:c_dcoef + w],
                            table[k, c_icoef:c_icoef + w + 1], half, t_hi, tser, d1, d2)
            for j in range(w):  # a copy: no view (and its refcount) per time; element by
                gser[j] = table[k, c_coef + j]  # element: no shape check to compile
            k_cur = k
            x = 1.0 - 2.0 * (t - t_hi) / span if span > 0 else 1.0
        elif inv1 < 0:  # from the previous root: x(t) to second order in t - t_prev
            s = (t - t_prev) * inv1
            x = x_prev + s - 0.5 * t2p * inv1 * s * s
        else:
            x = 1.0 - 2.0 * (t - t_hi) / span if span > 0 else 1.0
        if not -1.0 <= x <= 1.0:
            x = 1.0 if x > 0 else -1.0
        x, gx, inv1, t2p = _solve_x(t, x, -1.0, 1.0, tser, d1, d2, gser, half, basis)
        t_prev, x_prev = t, x
        vi = math.exp(0.5 * (hi_k + lo_k) + half * x)
        v[i] = vi
        sig[i] = gx * vi
        finite = finite and math.isfinite(sig[i]) and math.isfinite(vi)
    return v, sig, finite


def _invert(p: _Path, c: float, t: NDArray[np.float64]):
    """(V̂, σ̂) with t̂(V̂) = t, elementwise; exponential tail past the path.

    Safeguarded Halley steps (bisection where they leave the bracket) on the
    Chebyshev series of the panel holding each time, from the previous root
    when the times come in order. A non-finite V̂ or σ̂ raises SolverError.
    """
    if type(t) is not np.ndarray or t.dtype != np.float64 or not t.flags.c_contiguous:
        t = np.ascontiguousarray(t, dtype=np.float64)
    v, s, finite = _invert_kernel(p.table, float(c), t)
    if not finite:
        raise SolverError("non-finite stress or velocity on the relaxation path")
    return v, s


def _time_at_stress(p: _Path, target: float) -> float | None:
    """The first t̂ on the panels of *p* where σ̂c falls to *target*, or None if
    it stays above it to the last panel (σ̂c decreases along the path)."""
    from scipy.optimize import brentq  # (lazy, as scipy.integrate)

    below = np.nonzero(cheb.chebval(-1.0, p.coef.T) * np.exp(p.lo) <= target)[0]
    if below.size == 0:
        return None
    k = int(below[0])
    half = 0.5 * (p.hi[k] - p.lo[k])
    mid = 0.5 * (p.hi[k] + p.lo[k])

    def resid(x):
        return float(cheb.chebval(x, p.coef[k]) * math.exp(mid + half * x)) - target

    if resid(1.0) <= 0:  # (at the panel's upper edge already: a jump's landing)
        return float(p.t_hi[k])
    x = brentq(resid, -1.0, 1.0, xtol=1e-15, rtol=1e-15)
    return float(_t_of_x(p, np.array([k]), np.array([x]))[0])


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
    ok = w >= _pk.U_FLOOR
    vals = np.zeros_like(w)
    vals[ok] = law._values(np.exp(w[ok])) * np.exp(-w[ok]) - c
    integral = float(np.sum(half * (vals @ _GL_W)))
    a = t0 + g0 - c + integral
    return math.exp(min(math.log(c) + w0 + a / c, 700.0))
