"""Compiled kernels of the general steady route: any force law, sharp or Erlang transition.

In steady sliding at V̂ a bond of age â has stretch x̂ = V̂â and carries the
elastic force f̂_e(x̂); it ruptures at k_w = u_w e^{f̂_e - γ̂V̂} while weak and
k_s = u_s τ_ws e^{(f̂_e - γ̂V̂)/λ_ws} once strong (issue 25; docs/model.md,
"The general model"). With K the cumulative hazards and T the age at which a
bond turns strong (sharp: T = t_wsw; Erlang(m) of mean t_wsw),

    P_w(â) = e^{-K_w(â)} P(T > â),
    P_s(â) = e^{-K_s(â)} ∫_0^â p_T(s) e^{K_s(s) - K_w(s)} ds,

and the kernel returns Î_w = ∫P_w, Î_s = ∫P_s, Ŝ_w = ∫P_w f̂_e, Ŝ_s = ∫P_s f̂_e
(all dimensionless), from which σ̂0 = (Ŝ_w + Ŝ_s)/(1 + Î).

Algorithm: panels of N Gauss-Legendre nodes along the age axis. On a panel
the hazards k are sampled at the nodes, K at each node is K at the panel's
start plus the spectral partial integral (the matrix ``_S``: exact for
polynomials of degree < N), the survivals are e^{-K} (smooth, never stiff),
and P_s is carried through the panel by its integrating factor, so that every
exponent stays bounded on the panel. Panel widths are chosen a priori from the
hazard k and its log-slope s = d ln k/dâ at the panel's start: the growth of K
over the panel is at most ``_C1``, and the interpolation error of e^{s â}
(bounded by c^N e^c/(2^{N-1} N!) with c = s h/2) times that growth is at most
``_TAU``. Before the onset age, where both cumulative hazards are below
``_EPS`` (found by inverting f̂_e: the log-hazard grows at least at V̂ per unit
age, so K ≤ k/V̂), the hazards are left out. FENE and WLC forces diverge at
x̂_max, so the age axis ends at x̂_max/V̂: panels are at most half the distance
to it, and never step past it. An Erlang transition adds the log-slope of its
density p_T to the width rule while weak bonds survive.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial import legendre as leg

from .._numba import jit

#: nodes per panel
N = 24
_X, _W = leg.leggauss(N)


def _partial_integrals() -> np.ndarray:
    """_S[i, j] = ∫_{-1}^{x_i} ℓ_j(x) dx for the Lagrange basis ℓ_j of the nodes."""
    vinv = np.linalg.inv(leg.legvander(_X, N - 1))
    out = np.empty((N, N))
    for j in range(N):
        out[:, j] = leg.legval(_X, leg.legint(vinv[:, j], lbnd=-1.0))
    return out


_S = _partial_integrals()
_ST = np.ascontiguousarray(_S.T)
#: ln(2^{N-1} N!), the interpolation error's denominator
_LN_INTERP = (N - 1) * math.log(2.0) + math.lgamma(N + 1.0)
#: a cumulative hazard below this is left out (relative error of a survival)
_EPS = 1e-18
#: largest growth of a cumulative hazard over one panel: Gauss-Legendre integrates
#: e^{-K} over it to ~1e-18; while an Erlang transition feeds strong bonds, the
#: partial integrals interpolate e^{-(K_w - K_s)}, which allows less
_C1 = 24.0
_C1_ERLANG = 6.5
#: target for (interpolation error of a hazard) × (its growth over the panel)
_TAU = 1e-16
#: a panel is at most this fraction of the distance to the end of the age axis
_POLE = 0.5
#: largest half-width times log-slope of a hazard on a panel
_C_MAX = 10.0
#: relative size of a neglected tail
_TAIL = 1e-17
#: panels per velocity before the kernel gives up (status 1)
MAX_PANELS = 5000

#: force-law codes
HOOKEAN, FENE, WLC, TABLE = 0, 1, 2, 3


@jit(nogil=True)
def force(x, law, xm, table):
    """f̂_e(x̂) and df̂_e/dx̂ (dimensionless) for one stretch 0 <= x̂ < x̂_max."""
    if law == HOOKEAN:
        return x, 1.0
    if law == FENE:
        q = x / xm
        d = (1.0 - q) * (1.0 + q)
        if d <= 0.0:  # at or past x̂_max: the chain cannot hold
            return math.inf, math.inf
        return x / d, (1.0 + q * q) / (d * d)
    if law == WLC:
        e = 1.0 - x / xm
        if e <= 0.0:
            return math.inf, math.inf
        # (2x̂_max/3)[1/(4e²) - 1/4 + ξ] with 1/e² - 1 = ξ(2 - ξ)/e², free of cancellation
        q = x / xm
        return (2.0 * x / 3.0) * (0.25 * (2.0 - q) / (e * e) + 1.0), (1.0 / (e * e * e) + 2.0) / 3.0
    return table_force(x, table)


@jit(nogil=True)
def table_force(x, table):
    """A tabulated law: table[0] the knots x̂_k (increasing, from 0), table[1:5]
    the cubic's coefficients on each interval (c0 + c1 d + c2 d² + c3 d³, d =
    x̂ - x̂_k); the last knot is the end of the chain (infinite force there)."""
    knots = table[0]
    n = knots.shape[0] - 1
    if x >= knots[n]:  # the table's end is the chain's end: no bond holds past it
        return math.inf, math.inf
    lo, hi = 0, n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if knots[mid] <= x:
            lo = mid
        else:
            hi = mid
    d = x - knots[lo]
    c0, c1, c2, c3 = table[1, lo], table[2, lo], table[3, lo], table[4, lo]
    return c0 + d * (c1 + d * (c2 + d * c3)), c1 + d * (2.0 * c2 + 3.0 * d * c3)


@jit(nogil=True)
def stretch_at_force(target, law, xm, table):
    """The stretch x̂ with f̂_e(x̂) = target (0 if target <= 0), by safeguarded Newton
    (closed forms for Hookean and FENE); at most x̂_max."""
    if target <= 0.0:
        return 0.0
    if law == HOOKEAN:
        return target
    if law == FENE:  # F x²/xm² + x - F = 0, the positive root written without cancellation
        r = 2.0 * target / xm
        return 2.0 * target / (1.0 + math.sqrt(1.0 + r * r))
    lo, hi = 0.0, xm if law == WLC else max(xm, 1.0)
    if law == TABLE:
        while force(hi, law, xm, table)[0] < target and hi < 1e300:
            hi *= 2.0
    x = min(target, 0.5 * (lo + hi))
    for _ in range(200):
        f, fp = force(x, law, xm, table)
        if f > target:
            hi = x
        else:
            lo = x
        nx = x - (f - target) / fp
        if not (lo < nx < hi):
            nx = 0.5 * (lo + hi)
        if abs(nx - x) <= 1e-15 * x:
            return nx
        x = nx
    return x


@jit(nogil=True)
def erlang_terms(a, r, m, lg_m):
    """P(T > â) and p_T(â) for T ~ Erlang(m, rate r) at one age â >= 0."""
    y = r * a
    if y == 0.0:
        return 1.0, (r if m == 1 else 0.0)
    ly = math.log(y)
    ln_p = (m - 1) * ly - y - lg_m  # ln(y^{m-1} e^{-y}/(m-1)!)
    p = math.exp(ln_p)
    if y > m:  # backwards from j = m-1: terms ((m-1)!/j!) y^{j-m+1} fall
        total, term = 0.0, 1.0
        for j in range(m - 1, -1, -1):
            total += term
            term *= j / y
            if term < 1e-17 * total:
                break
        return p * total, r * p
    if y < 700.0:  # forwards: e^{-y} Σ y^j/j!
        total, term = 0.0, 1.0
        for j in range(m):
            total += term
            term *= y / (j + 1)
        return math.exp(-y) * total, r * p
    total, term = 0.0, 0.0  # y <= m with m > 700: terms in log space
    for j in range(m):
        total += math.exp(term - y)
        term += ly - math.log(j + 1.0)
    return total, r * p


def _rate_table(lo: float = -60.0, hi: float = 10.0, n: int = 141) -> np.ndarray:
    """c at ln ε = lo, lo + 0.5, ..., hi where c^N e^c/(2^{N-1} N!) = ε (Newton on
    N ln c + c), for :func:`_interp_rate`'s lookup."""
    out = np.empty(n)
    for i, ln_eps in enumerate(np.linspace(lo, hi, n)):
        target = ln_eps + _LN_INTERP
        c = math.exp(target / N)
        for _ in range(50):
            c = max(c - (N * math.log(c) + c - target) / (N / c + 1.0), 1e-6)
        out[i] = c
    return out


_RATE_LO, _RATE_STEP = -60.0, 0.5
_RATES = _rate_table()


@jit(nogil=True)
def _interp_rate(eps):
    """The largest c with c^N e^c/(2^{N-1} N!) <= eps (the interpolation error of
    e^{cx} on [-1, 1] by the N nodes), from a table in ln ε rounded down (so never
    larger than allowed)."""
    x = (math.log(eps) - _RATE_LO) / _RATE_STEP
    if x < 0.0:
        return _RATES[0] * math.exp(x * _RATE_STEP / N)  # c ~ ε^{1/N} below the table
    i = int(x)
    if i >= _RATES.shape[0]:
        return _RATES[-1]
    return _RATES[i]


@jit(nogil=True)
def _hazard_width(k, s, c1):
    """Widest panel for a hazard k with log-slope s at its start: growth of K at most
    c1, and interpolation error of the hazard × its growth at most _TAU."""
    if k <= 0.0:
        return math.inf
    if s <= 0.0:
        return c1 / k
    h_grow = math.log1p(c1 * s / k) / s
    h = h_grow
    for _ in range(2):
        sh = s * h
        grow = k * math.expm1(sh) / s if sh > 1e-12 else k * h
        c = min(_interp_rate(_TAU / max(grow, 1e-300)), _C_MAX)
        if sh <= 2.0 * c:
            break
        h = 2.0 * c / s
    return h


@jit(nogil=True)
def _checked_width(a, h, f, v, law, xm, table, ln_k0, scale, c1):
    """Shrink a width chosen from the hazard's log-slope at the panel's start until
    the log-growth over the whole panel (a curved force law steepens towards x̂_max)
    meets the same rules as :func:`_hazard_width`."""
    for _ in range(30):
        f_end = force(v * (a + h), law, xm, table)[0]
        dphi = (f_end - f) * scale
        if not dphi < math.inf:
            h *= 0.5
            continue
        k = math.exp(min(ln_k0 + f * scale, 700.0))
        grow = k * h * (math.expm1(dphi) / dphi if dphi > 1e-12 else 1.0)
        c = min(_interp_rate(_TAU / max(grow, 1e-300)), _C_MAX)
        if dphi <= 2.0 * c and grow <= 1.5 * c1:
            return h
        h *= max(0.25, min(0.9, 2.0 * c / dphi))
    return h


#: half-width times slope allowed for the Erlang density (interpolation error _TAU)
_C_ERLANG = 3.5


@jit(nogil=True)
def _width(a, a_end, a_axis, a_on, v, law, xm, table, ln_kw0, ln_ks0, lam,
           weak_on, strong_on, erl, r, m, a_t):
    """Width of the next panel from age â (see the module's docstring)."""
    h = a_end - a
    if a_axis < math.inf:
        h = min(h, _POLE * (a_axis - a))
    if a < a_on:
        h = min(h, a_on - a)
    else:
        f, fp = force(v * a, law, xm, table)
        c1 = _C1_ERLANG if (erl and weak_on) else _C1
        if weak_on:
            h = min(h, _hazard_width(math.exp(min(ln_kw0 + f, 700.0)), v * fp, c1))
        if strong_on:
            h = min(h, _hazard_width(math.exp(min(ln_ks0 + f / lam, 700.0)), v * fp / lam,
                                     c1))
        if law != HOOKEAN and (weak_on or strong_on):
            h = _checked_width(a, h, f, v, law, xm, table, ln_kw0 if weak_on else ln_ks0,
                               1.0 if weak_on else 1.0 / lam, c1)
    if erl and weak_on:
        if a < a_t:
            h = min(h, a_t - a)
        else:
            # ln p_T = (m-1) ln â - r â + const: the power is a polynomial the nodes
            # interpolate exactly while m - 1 < N/2, so only e^{-r â} (and P(T > â),
            # whose hazard is below r) limit the width; past that the log-slope does,
            # and near the mode (where it vanishes) the density's width σ
            slope = r if m - 1 < N // 2 else abs((m - 1) / a - r)
            sigma = math.sqrt(max(m - 1.0, 1.0)) / r
            near_mode = abs(a - (m - 1) / r) < 3.0 * sigma
            h_e = 2.0 * _C_ERLANG / slope if slope > 0.0 else math.inf
            h = min(h, min(h_e, 3.0 * sigma) if near_mode else h_e)
    return h


@jit(nogil=True)
def _partial(y, out):
    """out[i] = Σ_j _S[i, j] y[j] (the partial integrals from the panel's start to each
    node), in axpy order so that the inner loop vectorises without reassociation."""
    for i in range(N):
        out[i] = 0.0
    for j in range(N):
        yj = y[j]
        if yj != 0.0:
            for i in range(N):
                out[i] += _ST[j, i] * yj


@jit(nogil=True)
def _panel(a, h, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam, free,
           weak_on, strong_on, erl, r, m, lg_m):
    """Integrate one panel [â, â + h]: adds to acc = (Î_w, Î_s, Ŝ_w, Ŝ_s), advances the
    state st = (e^{-K_w}, P_s). wk: work rows (ages, forces, k_w, k_s, q, P_w, P_s,
    ΔK_w, ΔK_s, ∫q)."""
    half = 0.5 * h
    ew, d = st[0], st[1]
    ages, fs, kw, ks, q, pw, ps = wk[0], wk[1], wk[2], wk[3], wk[4], wk[5], wk[6]
    dkw, dks, cum = wk[7], wk[8], wk[9]
    hz_w = weak_on and not free
    hz_s = strong_on and not free
    end_kw = 0.0
    end_ks = 0.0
    for i in range(N):
        ages[i] = a + half * (1.0 + _X[i])
        fs[i] = force(v * ages[i], law, xm, table)[0]
        # (capped: a hazard past e^700 on a node leaves a survival of 0 there anyway)
        kw[i] = math.exp(min(ln_kw0 + fs[i], 700.0)) if hz_w else 0.0
        ks[i] = math.exp(min(ln_ks0 + fs[i] / lam, 700.0)) if hz_s else 0.0
        end_kw += _W[i] * kw[i]
        end_ks += _W[i] * ks[i]
    _partial(kw, dkw)
    _partial(ks, dks)
    end_q = 0.0
    for i in range(N):
        ps[i] = math.exp(-half * dks[i]) if strong_on else 0.0
        if weak_on:
            ewi = ew * math.exp(-half * dkw[i])
            if erl:
                qt, pt = erlang_terms(ages[i], r, m, lg_m)
                pw[i] = ewi * qt
                q[i] = pt * ew * math.exp(min(half * (dks[i] - dkw[i]), 700.0))
                end_q += _W[i] * q[i]
            else:
                pw[i] = ewi
                q[i] = 0.0
        else:
            pw[i] = 0.0
            q[i] = 0.0
    _partial(q, cum)
    iw = 0.0
    i_s = 0.0
    sw = 0.0
    ss = 0.0
    for i in range(N):
        psi = ps[i] * (d + half * cum[i]) if ps[i] > 0.0 else 0.0
        iw += _W[i] * pw[i]
        i_s += _W[i] * psi
        sw += _W[i] * pw[i] * fs[i]
        ss += _W[i] * psi * fs[i]
    acc[0] += half * iw
    acc[1] += half * i_s
    acc[2] += half * sw
    acc[3] += half * ss
    st[0] = ew * math.exp(-half * end_kw) if weak_on else 0.0
    es = math.exp(-half * end_ks)
    st[1] = es * (d + half * end_q) if (strong_on and es > 0.0) else 0.0


@jit(nogil=True)
def _onset(v, law, xm, table, ln_kw0, ln_ks0, lam, weak_on, strong_on):
    """The age up to which both cumulative hazards stay below _EPS (0 for a
    tabulated law, whose slope has no lower bound)."""
    if law == TABLE:
        return 0.0
    lnv = math.log(v)
    x_on = math.inf
    if weak_on:  # K_w <= k_w/V̂, k_w = e^{ln_kw0 + f}
        x_on = stretch_at_force(math.log(_EPS) + lnv - ln_kw0, law, xm, table)
    if strong_on:  # K_s <= λ k_s/V̂
        x_on = min(x_on, stretch_at_force(
            lam * (math.log(_EPS) + lnv - math.log(lam) - ln_ks0), law, xm, table))
    return x_on / v


@jit(nogil=True)
def _flash(a, st, acc, v, law, xm, table, ln_kw0, ln_ks0, lam, weak_on, strong_on, erl, r,
           m, lg_m):
    """Add the survivals' remaining integrals where the hazards are so large that
    bonds live for less than the resolution of the age (force constant meanwhile:
    ∫ e^{-k u} du = 1/k)."""
    f = force(v * a, law, xm, table)[0]
    if weak_on:
        qt = erlang_terms(a, r, m, lg_m)[0] if erl else 1.0
        add = st[0] * qt * math.exp(-min(ln_kw0 + f, 700.0))
        acc[0] += add
        acc[2] += add * f
        st[0] = 0.0
    if strong_on:
        add = st[1] * math.exp(-min(ln_ks0 + f / lam, 700.0))
        acc[1] += add
        acc[3] += add * f
        st[1] = 0.0


@jit(nogil=True)
def _march(a, a_end, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam,
           weak_on, strong_on, erl, r, m, lg_m, a_t):
    """Panels from â to a_end (or until the survivals are negligible); returns a
    status (0 ok, 1 too many panels, 2 no progress) and leaves the state in st."""
    a_axis = xm / v if (law == FENE or law == WLC) else math.inf
    if law == TABLE:
        a_axis = table[0, table.shape[1] - 1] / v
    a_on = _onset(v, law, xm, table, ln_kw0, ln_ks0, lam, weak_on, strong_on)
    for _ in range(MAX_PANELS):
        f = force(v * a, law, xm, table)[0] if a < a_axis else math.inf
        if not f < math.inf:  # at x̂_max (reached by rounding): no bond holds there
            st[0] = 0.0
            st[1] = 0.0
            return 0
        if a > 0.0:  # the tails left out once the survivals are negligible
            scale = 1.0 + acc[0] + acc[1] + acc[2] + acc[3]
            if weak_on:
                qt = erlang_terms(a, r, m, lg_m)[0] if erl else 1.0
                kw = math.exp(min(ln_kw0 + f, 700.0))
                if st[0] * qt * (1.0 + 1.0 / max(kw, 1e-300)) * (1.0 + abs(f)) <= _TAIL * scale:
                    weak_on = False
                    if not strong_on:
                        return 0
            if strong_on and not weak_on:
                ks = math.exp(min(ln_ks0 + f / lam, 700.0))
                if st[1] * (1.0 + 1.0 / max(ks, 1e-300)) * (1.0 + abs(f)) <= _TAIL * scale:
                    return 0
        h = _width(a, a_end, a_axis, a_on, v, law, xm, table, ln_kw0, ln_ks0, lam,
                   weak_on, strong_on, erl, r, m, a_t)
        last = h >= a_end - a
        if last:
            h = a_end - a
        if h < 1e-13 * a and a > 0.0:  # lifetimes below the age's resolution: the rest of
            _flash(a, st, acc, v, law, xm, table, ln_kw0, ln_ks0, lam,  # the survival
                   weak_on, strong_on, erl, r, m, lg_m)  # at constant force
            return 0
        if not (h > 0.0 and h < math.inf):
            return 2
        _panel(a, h, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam, a < a_on,
               weak_on, strong_on, erl, r, m, lg_m)
        if last:
            return 0
        a += h
    return 1


@jit(nogil=True)
def general_scalar(v, acc, st, wk, law, xm, table, ln_u_w, ln_k2, lam, g, t, erl, m, lg_m):
    """(Î_w, Î_s, Ŝ_w, Ŝ_s) into acc at one V̂ > 0; returns the status of _march."""
    for i in range(4):
        acc[i] = 0.0
    ln_kw0 = ln_u_w - g * v
    ln_ks0 = ln_k2 - g * v / lam
    finite_t = t < math.inf
    st[0] = 1.0
    st[1] = 0.0
    if erl and t > 0.0 and finite_t:
        r = m / t
        a_t = math.exp((math.log(_EPS) + math.lgamma(m + 1.0)) / m) / r
        return _march(0.0, math.inf, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam,
                      True, True, True, r, m, lg_m, a_t)
    code = 0
    if t > 0.0:  # weak segment [0, t]
        code = _march(0.0, t, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam,
                      True, False, False, 1.0, 1, 0.0, 0.0)
    if code != 0 or not finite_t or st[0] == 0.0:
        return code
    st[1] = st[0]
    return _march(t, math.inf, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam,
                  False, True, False, 1.0, 1, 0.0, 0.0)


@jit(nogil=True)
def general_kernel(v, out, integrals, law, xm, table, ln_u_w, ln_k2, lam, g, t, erl, m,
                   lg_m):
    """The general route at every v[i] > 0: out[:, i] = (Î_w, Î_s, Ŝ_w, Ŝ_s) when
    *integrals*, else out[0, i] = σ̂0. Returns (status, index) of the first failure
    (0, 0 when none)."""
    acc = np.empty(4)
    st = np.empty(2)
    wk = np.empty((10, N))
    for i in range(v.shape[0]):
        code = general_scalar(v[i], acc, st, wk, law, xm, table, ln_u_w, ln_k2, lam, g, t,
                              erl, m, lg_m)
        if code != 0:
            return code, i
        if integrals:
            for k in range(4):
                out[k, i] = acc[k]
        else:
            out[0, i] = (acc[2] + acc[3]) / (1.0 + acc[0] + acc[1])
    return 0, 0


@jit(nogil=True)
def survival_kernel(v, ages, out, law, xm, table, ln_u_w, ln_k2, lam, g, t, erl, m, lg_m):
    """P_w(â) and P_s(â) (dimensionless) at one V̂ > 0 and sorted ages (1-D), into
    out[0], out[1]; returns the status of the march."""
    acc = np.zeros(4)
    st = np.array([1.0, 0.0])
    wk = np.empty((10, N))
    ln_kw0 = ln_u_w - g * v
    ln_ks0 = ln_k2 - g * v / lam
    gradual = erl and 0.0 < t < math.inf
    r = m / t if gradual else 1.0
    a_t = math.exp((math.log(_EPS) + math.lgamma(m + 1.0)) / m) / r if gradual else 0.0
    a = 0.0
    weak = t > 0.0
    if not weak:
        st[0] = 0.0
        st[1] = 1.0
    for i in range(ages.shape[0]):
        target = ages[i]
        if not gradual and weak and target >= t:  # finish the weak segment, turn strong
            if t > a:
                code = _march(a, t, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam,
                              True, False, False, 1.0, 1, 0.0, 0.0)
                if code != 0:
                    return code
            a = t
            weak = False
            st[1] = st[0] if t < math.inf else 0.0
            st[0] = 0.0
        if target > a and (st[0] > 0.0 or st[1] > 0.0):
            code = _march(a, target, st, acc, wk, v, law, xm, table, ln_kw0, ln_ks0, lam,
                          weak, gradual or not weak, gradual, r, m, lg_m, a_t)
            if code != 0:
                return code
        a = max(a, target)
        qt = erlang_terms(target, r, m, lg_m)[0] if gradual else 1.0
        out[0, i] = st[0] * qt if weak else 0.0
        out[1, i] = st[1]
    return 0
