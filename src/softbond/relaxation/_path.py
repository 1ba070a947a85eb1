"""The panel path of the exact engine in compiled code (docs/model.md §6).

:func:`path_kernel` builds the panels of a relaxation in one call per branch
of the steady law: from w0 = ln V̂0 downwards, the Chebyshev series of
g(w) = F(e^w) e^{-w} on panels whose width is predicted from the previous
panel's coefficient decay (so that few are rejected), its derivative and
antiderivative, the check of F' = g' + g for a fold and the fold's root,
where it cuts the panel and returns. :func:`jump_kernel` then walks to the
lower branch and polishes V̂_c by Newton steps on F itself, and
:func:`softbond.relaxation.exact._build_path` calls :func:`path_kernel`
again from there (a kernel of its own, so that a relaxation without a fold
never compiles it).

The friction law is evaluated through :func:`law_fill`. Compiled, the law is
the strong bond model's closed form (its parameters as
:func:`softbond.steady._closed._kernel_args` gives them), evaluated in the
same machine code as the path (no Python call per panel). A custom
:class:`~softbond.relaxation.FrictionLaw` (any Python callable) runs the
*same* source uncompiled (the plain functions), the numerics it calls
(series, analysis, roots) compiled: one algorithm, two evaluators. So the
functions here that call the law are plain Python that numba compiles
inline (``register_jitable``); they return status codes, which
:func:`softbond.relaxation.exact._build_path` turns into messages.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.extending import overload, register_jitable
from numpy.polynomial import chebyshev as cheb

from .._numba import jit
from ..steady import _general
from ..steady._closed import _closed_scalar
from ._chebyshev import cheb_der, cheb_int, clenshaw

M = 16  # Chebyshev points per panel (Lobatto, endpoints included)
XN = np.cos(np.pi * np.arange(M) / (M - 1))  # from +1 down to -1
VINV = np.linalg.inv(cheb.chebvander(XN, M - 1))
TAIL_TOL = 1e-14  # accept a panel when its last coefficients are below this (relative)
H_START, H_MAX, H_MIN = 0.25, 16.0, 1e-4
H_NOISE, TAIL_TOL_NOISE = 1.0 / 128, 1e-10  # panels narrower than this: noise tolerance
U_FLOOR = math.log(1e-300)
#: a cut panel narrower than this (in ln V̂) is dropped: it adds < 1e-14 to t̂ at a fold
W_CUT_MIN = 1e-7
SIGN_X = np.linspace(1.0, -1.0, 65)  # where F' is checked on a panel it may vanish on
SCAN_X = np.linspace(1.0, -1.0, 257)  # where F is sampled on the way to V̂_c
#: the last coefficients a width is chosen for (relative): well inside TAIL_TOL
_LN_AIM = math.log(0.3 * TAIL_TOL)

#: columns of the panel table path_kernel fills (one row a panel): edges in ln V̂,
#: times at the edges, branch (jumps before it), then the series of g, of dg/dx and
#: of ∫g dx (zero at x = -1)
C_HI, C_LO, C_THI, C_TLO, C_BRANCH, C_COEF = range(6)
C_DCOEF = C_COEF + M
C_ICOEF = C_DCOEF + M
N_COLUMNS = C_ICOEF + M + 1
#: status codes of the kernels
OK, FULL, NONFINITE, NOT_SMOOTH, T_DECREASED, NO_LOWER_BRANCH, DEGENERATE = range(7)
#: events of the path (exact._build_path maps them to the names of .events)
EV_NONE, EV_RUNAWAY, EV_IMPASSE, EV_FOLD = 0, 1, 2, 3


def law_fill(law, v, out):
    """out[:] = F(v) for a custom law (Python); compiled, the closed form (below)."""
    out[:] = law._values(v)


@overload(law_fill, jit_options={"nogil": True})
def _law_fill_closed(law, v, out):
    if not isinstance(law, types.BaseTuple):
        return None
    if len(law.types) == 11:  # the general route's parameters (steady.general.general_args)
        def impl_general(law, v, out):
            acc = np.empty(4)
            st = np.empty(2)
            wk = np.empty((10, _general.N))
            for i in range(v.shape[0]):
                code = _general.general_scalar(v[i], acc, st, wk, *law)
                out[i] = (acc[2] + acc[3]) / (1.0 + acc[0] + acc[1]) if code == 0 else np.nan
        return impl_general

    def impl(law, v, out):
        u_w, ln_us_over_beta, lam, t, finite_t, g = law
        ln_u_w = math.log(u_w)
        ln_lam = math.log(lam)
        for i in range(v.shape[0]):
            a, b, c, d = _closed_scalar(v[i], ln_u_w, ln_us_over_beta, lam, ln_lam, t,
                                        finite_t, g)
            out[i] = (c + d) / (1.0 + a + b)

    return impl


@jit(nogil=True)
def _series_into(vals, vinv, coef):
    """coef = vinv @ vals; returns (all finite, max |last 3|, max |coef|, ellipse
    parameter ρ estimated from the decay of the coefficients above rounding)."""
    n = vals.shape[0]
    for j in range(n):
        if not math.isfinite(vals[j]):
            return False, 0.0, 0.0, 0.0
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
    # decay |c_k| ≈ A ρ^{-k} from the last coefficient well above rounding, K, and
    # the envelope four before it; returned as the ρ this width would need for the
    # last coefficients to be at the aim, over the ρ it has (a width factor)
    for k in range(n - 1, 0, -1):
        if abs(coef[k]) > 1e-13 * scale:
            if k < 5:
                rho = (scale / abs(coef[k])) ** (1.0 / k)
                ln_a = 0.0
            else:
                env = max(abs(coef[k - 4]), abs(coef[k - 5]))
                rho = max(env / abs(coef[k]), 1.0 + 1e-9) ** 0.25
                ln_a = math.log(abs(coef[k]) / scale) + k * math.log(rho)
            if rho > 1e6:
                break
            # Bernstein ellipse ρ = a + √(a² - 1), a ∝ 1/width: the factor that
            # turns a decay like ρ^{-k} into one like need^{-k}
            need = math.exp((ln_a - _LN_AIM) / (n - 3))
            return True, tail, scale, (rho + 1.0 / rho) / (need + 1.0 / need)
    return True, tail, scale, 1e300


@register_jitable
def _fit_panel(law, hi, h, lo_exact, g_hi, v, vals, coef):
    """Chebyshev series of g on [hi - h, hi] into coef, narrowing h until it resolves g.

    Returns (status, lo, h, the factor by which the next width may grow).
    With a finite *lo_exact* (a panel cut at a fold) the first try is
    exactly [lo_exact, hi] (h = hi - lo_exact), and a panel of width H_MIN or
    less is accepted, since a cut may be narrower. A finite *g_hi* is g at hi
    (the previous panel's last point: the law is not asked for it again).
    """
    exact = lo_exact == lo_exact
    while True:
        lo = lo_exact if exact and h == hi - lo_exact else hi - h
        span = hi - lo if exact else h
        mid = 0.5 * (hi + lo)
        for j in range(M):
            v[j] = math.exp(mid + 0.5 * span * XN[j])
        first = 1 if g_hi == g_hi else 0
        law_fill(law, v[first:], vals[first:])
        for j in range(first, M):
            vals[j] = vals[j] / v[j]
        if first:
            vals[0] = g_hi
        finite, tail, scale, grow = _series_into(vals, VINV, coef)
        if not finite:
            return NONFINITE, lo, h, grow
        if h <= H_MIN:
            return (OK if exact else NOT_SMOOTH), lo, h, grow
        # on narrow panels the tail is rounding noise of F (up to ~1e-12 where the
        # closed form cancels), not missing resolution: accept it there
        tol = TAIL_TOL if h > H_NOISE else TAIL_TOL_NOISE
        if tail <= tol * scale:
            return OK, lo, h, grow
        h *= min(max(grow, 0.2), 0.7)
        if h < H_MIN:
            h = H_MIN


@jit(nogil=True)
def _analyse(coef, half, dcoef, icoef):
    """Derivative and antiderivative series into dcoef, icoef; returns (t(lo) - t(hi),
    j): j the first sample of SIGN_X where F' <= 0, -1 if F' > 0 on the whole panel."""
    d = cheb_der(coef)
    ic = cheb_int(coef)
    for i in range(d.shape[0]):
        dcoef[i] = d[i]
    for i in range(ic.shape[0]):
        icoef[i] = ic[i]
    dt = t_at(coef, ic, half, 0.0, -1.0)  # t̂(lo) - t̂(hi)
    # F' = Σ f_k T_k with f = d/half + coef is > 0 if f_0 > Σ_k≥1 |f_k| (|T_k| <= 1)
    f0 = d[0] / half + coef[0]
    rest = 0.0
    for i in range(1, coef.shape[0]):
        rest += abs(d[i] / half + coef[i])
    if f0 - rest > 1e-12 * (abs(f0) + rest):
        return dt, -1
    for j in range(SIGN_X.shape[0]):
        if clenshaw(d, SIGN_X[j]) / half + clenshaw(coef, SIGN_X[j]) <= 0:
            return dt, j
    return dt, -1


@jit(nogil=True)
def _root_fn(c, mid, half, target, x):
    """The series c at x, times e^{mid + half x} if target > 0, minus target."""
    if target > 0:
        return clenshaw(c, x) * math.exp(mid + half * x) - target
    return clenshaw(c, x)


@jit(nogil=True)
def series_root(c, mid, half, target, a, b):
    """Root in [a, b] of :func:`_root_fn` (a sign change): Illinois regula falsi to 1e-15."""
    fa = _root_fn(c, mid, half, target, a)
    fb = _root_fn(c, mid, half, target, b)
    if fa == 0.0:
        return a
    if fb == 0.0 or (fa > 0) == (fb > 0):
        return b
    side = 0
    x_prev = a
    for _ in range(200):
        x = (a * fb - b * fa) / (fb - fa)
        if not (min(a, b) < x < max(a, b)):
            x = 0.5 * (a + b)
        fx = _root_fn(c, mid, half, target, x)
        if fx == 0.0 or abs(b - a) <= 1e-15 or abs(x - x_prev) <= 1e-16:
            return x
        x_prev = x
        if (fx > 0) == (fb > 0):
            b, fb = x, fx
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = x, fx
            if side == 1:
                fb *= 0.5
            side = 1
    return 0.5 * (a + b)


@jit(nogil=True)
def t_at(coef, icoef, half, t_hi, x):
    """t̂ at x on one panel: t_hi + g(1) - g(x) + half·(G(1) - G(x))."""
    s_c = 0.0
    for i in range(coef.shape[0]):
        s_c += coef[i]
    s_ic = 0.0
    for i in range(icoef.shape[0]):
        s_ic += icoef[i]
    return t_hi + s_c - clenshaw(coef, x) + half * (s_ic - clenshaw(icoef, x))


@jit(nogil=True)
def _first_below(coef, mid, half, floor, xs):
    """Index of the first x in xs (descending) where the series' F = g e^w < floor; -1 if none."""
    for k in range(xs.shape[0]):
        if clenshaw(coef, xs[k]) * math.exp(mid + half * xs[k]) < floor:
            return k
    return -1


@register_jitable
def _polish(law, w, w_b, mid, half, coef, sigma_b, v, vals):
    """Newton steps on F itself (dF/dw = F'(V) V from the series) from w."""
    dcoef = cheb_der(coef)
    for _ in range(3):
        xx = (w - mid) / half
        slope_w = (clenshaw(dcoef, xx) / half + clenshaw(coef, xx)) * math.exp(w)
        v[0] = math.exp(w)
        law_fill(law, v[:1], vals[:1])
        step = (vals[0] - sigma_b) / slope_w
        if not (math.isfinite(step) and abs(step) < half):
            break
        w -= step
        if abs(step) < 1e-15 * max(1.0, abs(w)):
            break
    return min(w, w_b)


@register_jitable
def _slow_branch(law, w_b, v, vals, coef):
    """(status, σ̂_b, ln V̂_c): σ̂_b = F(e^w_b) and the largest w < w_b with
    F(e^w) = σ̂_b (on a rising branch).

    Walks panels (Chebyshev series of g, as on the path) down from w_b and
    samples F = g e^w at 257 points per panel: the first sample below
    sigma_b brackets the crossing (F first rises from its minimum at w_b,
    passes a maximum and falls back through sigma_b, so F' > 0 there),
    found on the series and polished by Newton steps on F itself. A dip
    below sigma_b narrower than 1/128 of a panel is not seen.
    """
    v[0] = math.exp(w_b)
    law_fill(law, v[:1], vals[:1])
    sigma_b = vals[0]
    floor = sigma_b * (1.0 - 1e-13)  # a crossing must clear F's rounding at the fold
    hi, h = w_b, H_START
    while hi > U_FLOOR:
        st, lo, h_used, grow = _fit_panel(law, hi, h, math.nan, math.nan, v, vals, coef)
        if st != OK:
            return st, sigma_b, hi
        half, mid = 0.5 * h_used, 0.5 * (hi + lo)
        k = _first_below(coef, mid, half, floor, SCAN_X)
        if k < 0:
            hi = lo
            h = min(h_used * min(max(grow, 0.5), 2.0), H_MAX)
            continue
        xa, xb = (SCAN_X[k - 1], SCAN_X[k]) if k > 0 else (1.0, 1.0)
        if _root_fn(coef, mid, half, sigma_b, xa) <= 0:
            x = xa
        else:
            x = series_root(coef, mid, half, sigma_b, xb, xa)
        return OK, sigma_b, _polish(law, mid + half * x, w_b, mid, half, coef, sigma_b, v, vals)
    return NO_LOWER_BRANCH, sigma_b, w_b


@register_jitable
def _add_panel(law, hi, h, lo_exact, g_hi, t_hi, branch, row, v, vals):
    """Fit and analyse the panel below hi into *row* (a row of the panel table);
    returns (status, lo, h, growth factor, t̂(lo), first sample where F' <= 0 or -1)."""
    coef = row[C_COEF:C_COEF + M]
    st, lo, h_used, grow = _fit_panel(law, hi, h, lo_exact, g_hi, v, vals, coef)
    if st != OK:
        return st, lo, h_used, grow, t_hi, -1
    half = 0.5 * (hi - lo) if lo_exact == lo_exact else 0.5 * h_used
    dt, j = _analyse(coef, half, row[C_DCOEF:C_DCOEF + M], row[C_ICOEF:C_ICOEF + M + 1])
    row[C_HI] = hi
    row[C_LO] = lo
    row[C_THI] = t_hi
    row[C_TLO] = t_hi + dt
    row[C_BRANCH] = branch
    return OK, lo, h_used, grow, t_hi + dt, j


def path_kernel(law, w0, t0, h0, t_end, stop_at_fold, panels, n0, branch):
    """Panels from w0 (at t̂ = t0, first width h0) down until t̂ > t_end or a fold.

    Fills the rows of *panels* from row *n0* (columns C_HI ... C_ICOEF; *branch*
    the jumps before them). Returns (status, rows filled, event, x of the event
    on the last panel, w, s): on a failure w where it happened and σ̂ there. At
    a fold the panel is cut there: with *stop_at_fold* the event is EV_IMPASSE
    (at x = -1 on the last panel), else EV_FOLD with w = ln V̂_b and s = t̂
    there, and the caller finds V̂_c (:func:`jump_kernel`) and calls again
    from there. Status FULL asks for a larger table. The jump is a kernel of
    its own so that a relaxation without a fold does not compile it
    (benchmarks/README.md, "First use").
    """
    v = np.empty(M)
    vals = np.empty(M)
    n = n0
    hi, t_hi, h = w0, t0, h0
    g_hi = math.nan  # g at hi when known (the last point of the panel above)
    while True:
        if n >= panels.shape[0]:
            return FULL, n, EV_NONE, 0.0, hi, 0.0
        row = panels[n]
        st, lo, h_used, grow, t_lo, j = _add_panel(law, hi, h, math.nan, g_hi, t_hi, branch, row,
                                                  v, vals)
        if st != OK:
            return st, n, EV_NONE, 0.0, hi, 0.0
        n += 1
        if j >= 0:
            half = 0.5 * h_used
            coef = row[C_COEF:C_COEF + M]
            x_ev = 1.0  # where F' (series) first reaches 0, between samples j - 1 and j
            if j > 0:
                x_ev = series_root(row[C_DCOEF:C_DCOEF + M] / half + coef, 0.0, half, 0.0,
                                   SIGN_X[j], SIGN_X[j - 1])
            if n == 1 and x_ev == 1.0:
                return OK, n, EV_RUNAWAY, x_ev, hi, 0.0
            # cut this panel at the fold (panels covering exactly [w_b, hi]), for the
            # jump and for an impasse alike: past the fold t̂(w) falls again, and the
            # inversion must not see that part of the panel
            w_b = 0.5 * (hi + lo) + half * x_ev
            t_b = t_at(coef, row[C_ICOEF:C_ICOEF + M + 1], half, t_hi, x_ev)
            cut = hi - w_b > W_CUT_MIN
            if cut or not stop_at_fold:  # a fold at the very top: the panel above ends there
                n -= 1
            h_cut, t_cut = hi, t_hi
            while cut and h_cut - w_b > 0:
                if n >= panels.shape[0]:
                    return FULL, n, EV_NONE, 0.0, hi, 0.0
                st, lo_cut, _, _, t_lo_cut, _ = _add_panel(law, h_cut, h_cut - w_b, w_b,
                                                           math.nan, t_cut, branch,
                                                           panels[n], v, vals)
                if st != OK:
                    return st, n, EV_NONE, 0.0, hi, 0.0
                n += 1
                h_cut, t_cut = lo_cut, t_lo_cut
            if stop_at_fold:  # the fold: x = -1 on the last (cut) panel
                return OK, n, EV_IMPASSE, -1.0 if cut else x_ev, hi, 0.0
            return OK, n, EV_FOLD, 0.0, w_b, t_b
        if not (t_lo >= t_hi and math.isfinite(t_lo)):
            return T_DECREASED, n, EV_NONE, 0.0, hi, 0.0
        hi, t_hi, g_hi = lo, t_lo, vals[M - 1]  # g at x = -1: the next panel's hi
        h = min(h_used * min(max(grow, 0.5), 2.0), H_MAX)
        if t_hi > t_end or hi <= U_FLOOR:
            return OK, n, EV_NONE, 0.0, hi, 0.0


def jump_kernel(law, w_b):
    """(status, σ̂_b, ln V̂_c) of the jump at the fold w_b = ln V̂_b (:func:`_slow_branch`)."""
    v = np.empty(M)
    vals = np.empty(M)
    scratch = np.empty(M)
    return _slow_branch(law, w_b, v, vals, scratch)


path_kernel_compiled = jit(nogil=True)(path_kernel)
jump_kernel_compiled = jit(nogil=True)(jump_kernel)
