"""The steady sliding state of the strong bond model (the paper's Eqs 11-42).

At steady sliding speed :math:`\\hat V` a bond of age :math:`\\hat a` (in
units of τ_w) carries the force :math:`\\hat f = \\hat V(\\hat a - \\hat γ)`
and ruptures at the rate

.. math::

    k(\\hat a) = u_w e^{\\hat f}\\ (\\hat a < t_{wsw}), \\qquad
    k(\\hat a) = u_s τ_{ws} e^{\\hat f/λ_{ws}}\\ (\\hat a > t_{wsw}),

so it survives to age â with probability
:math:`g(\\hat a) = \\exp(-\\int_0^{\\hat a} k)`. With
:math:`\\hat I = \\int_0^\\infty g` and :math:`\\hat J = \\int_0^\\infty \\hat a g`,

.. math::

    N/N_0 = \\hat I/(1+\\hat I), \\qquad
    \\hat σ_0(\\hat V) = \\hat V \\hat J/(1 + \\hat I)

(docs/model.md §4, "Steady sliding"). :func:`steady_stress` uses the closed form in
E1 and G1 written with scaled functions in log space, so it holds from
V̂ = 1e-300 to beyond 1e5 without overflow; ``method="quadrature"``
integrates the survival function directly instead (slow; the independent
check).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import as_int, as_params, as_real, as_real_array
from ._numba import jit
from ._results import ResultRepr, TableResult
from .errors import ParameterError
from .params import StrongBondParams
from .special import scaled_log_scalar

__all__ = [
    "SteadyState",
    "StressExtremum",
    "rest_integrals",
    "steady_extrema",
    "steady_state",
    "steady_stress",
    "steady_stress_slope",
    "stress_maximum",
    "zero_velocity_slope",
]

_METHODS = ("closed", "quadrature")


def _check_velocity(V_hat: ArrayLike, name: str = "V_hat") -> NDArray[np.float64]:
    return as_real_array(V_hat, name, "dimensionless sliding velocity", lo=0.0, finite=True)


def _check_finite(sigma: NDArray[np.float64], v: NDArray[np.float64],
                  p: StrongBondParams) -> NDArray[np.float64]:
    """σ̂0 as computed, or ParameterError where it is not a finite double.

    σ̂0 ≈ V̂γ̂²/(2(1 + γ̂)) at the fastest slides, so with a large γ̂ the true
    value itself exceeds the largest double before V̂ does; say so rather
    than return inf or NaN.
    """
    bad = ~np.isfinite(sigma)
    if np.any(bad):
        vb = float(np.asarray(v)[bad].flat[0])
        raise ParameterError(
            f"the steady stress at V_hat = {vb:.6g} (gamma_hat = {p.gamma_hat:g}) exceeds the "
            "largest double (1.8e308); velocities up to 1e300 are supported with "
            "gamma_hat <= 5 (see the README's table of tested ranges)"
        )
    return sigma


def _ln_us_over_beta(p: StrongBondParams) -> float:
    """ln(u_s/β) = ln(u_s τ_ws λ_ws), from logarithms (the ratio may underflow)."""
    return p.log_strong_rest_rate + math.log(p.lambda_ws)


def _log_expm1(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln(e^x - 1) for x >= 0 without overflow (-inf at 0)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.empty_like(x)
    big = x > 30.0
    out[big] = x[big] + np.log1p(-np.exp(-x[big]))
    with np.errstate(divide="ignore"):
        out[~big] = np.log(np.expm1(x[~big]))
    return out


def _log1p_exp(r: float) -> float:
    """ln(1 + e^r) without overflow."""
    return r + math.log1p(math.exp(-r)) if r > 0 else math.log1p(math.exp(r))


@dataclass(frozen=True)
class _Integrals:
    """Î_w, Î_s, V̂·Ĵ_w, V̂·Ĵ_s (dimensionless) at each V̂.

    Ĵ is carried times V̂: at large V̂ Ĵ itself underflows (Ĵ_w ≈ ln²V̂/2V̂²
    with γ̂ = 0) where σ̂0 = V̂Ĵ/(1 + Î) is still a normal number.
    """

    I_w: NDArray[np.float64]
    I_s: NDArray[np.float64]
    VJ_w: NDArray[np.float64]
    VJ_s: NDArray[np.float64]


def rest_integrals(params: StrongBondParams) -> tuple[float, float, float, float]:
    """Î_w, Î_s, Ĵ_w, Ĵ_s at V̂ = 0 (bonds unstretched), elementary forms.

    With k1 = u_w and k2 = u_s τ_ws the rest rupture rates, g(â) = e^{-k1 â}
    below t_wsw and e^{-k1 t_wsw - k2(â - t_wsw)} above it.
    """
    k1 = params.weak_rest_rate
    k2 = params.strong_rest_rate
    t = params.t_wsw
    try:
        if math.isinf(t):
            out = (1.0 / k1, 0.0, 1.0 / k1**2, 0.0)
        else:
            gw = math.exp(-k1 * t)
            i_w = -math.expm1(-k1 * t) / k1
            # ∫0^t â e^{-k1 â} dâ = [1 - e^{-k1 t}(1 + k1 t)]/k1², without cancellation
            j_w = _one_minus_exp_poly(k1 * t) / k1**2
            if gw == 0.0:  # no bond lives to turn strong
                i_s = j_s = 0.0
            else:
                i_s = gw / k2
                j_s = gw * (t / k2 + 1.0 / k2**2)
            out = (i_w, i_s, j_w, j_s)
    except (ZeroDivisionError, OverflowError):
        out = (math.inf,) * 4
    if not all(math.isfinite(q) for q in out):
        raise ParameterError(
            f"bonds at rest practically never rupture with these parameters (rest rupture "
            f"rates u_w = {k1:.3g} and u_s tau_ws = {k2:.3g} per tau_w): the bond numbers "
            "at V_hat = 0, and the relaxation's decay constant c, exceed the largest double")
    return out


def _one_minus_exp_poly(y: float) -> float:
    """1 - e^{-y}(1 + y) for y >= 0, accurate for small y too."""
    if y < 0.5:
        # Σ_{n≥2} (-1)^n (n-1) yⁿ/n!
        total, term = 0.0, 1.0
        for n in range(1, 30):
            term *= -y / n
            total += term * (n - 1)
        return total
    return -math.expm1(-y) - y * math.exp(-y)


def _closed_integrals(v: NDArray[np.float64], p: StrongBondParams) -> _Integrals:
    """Closed form of docs/model.md in scaled functions, for v > 0 (1-D).

    Arguments z, Z, Y may under- or overflow as doubles; their logarithms
    never do, and every term is one mantissa times one exponential of a
    sum of logarithms, so no intermediate overflows.
    """
    t = p.t_wsw
    out = _closed_kernel(np.ascontiguousarray(v, dtype=np.float64), p.u_w,
                         _ln_us_over_beta(p), p.lambda_ws, t if math.isfinite(t) else 0.0,
                         math.isfinite(t), p.gamma_hat)
    return _Integrals(*out)


def closed_form_stress(params: StrongBondParams):
    """A fast σ̂0(V̂) for trusted input: 1-D float arrays of V̂ > 0, no checks.

    For solvers that call the steady law many times on arrays they built
    themselves (the relaxation's panels); users call :func:`steady_stress`.
    """
    t = params.t_wsw
    args = (params.u_w, _ln_us_over_beta(params), params.lambda_ws,
            t if math.isfinite(t) else 0.0, math.isfinite(t), params.gamma_hat)

    def stress(v: NDArray[np.float64]) -> NDArray[np.float64]:
        v = np.ascontiguousarray(v, dtype=np.float64)
        i_w, i_s, vj_w, vj_s = _closed_kernel(v, *args)
        return (vj_w + vj_s) / (1.0 + i_w + i_s)

    return stress


@jit(nogil=True)
def _log_expm1_scalar(x: float) -> float:
    if x > 30.0:
        return x + math.log1p(-math.exp(-x))
    if x <= 0.0:
        return -math.inf
    return math.log(math.expm1(x))


@jit(nogil=True)
def _v_times(m, e, v, lnv):
    """v·m·exp(e) with no intermediate under- or overflow.

    Where exp(e) is a normal double the product is formed directly (exact
    v, so σ̂0/V̂ = c to rounding as V̂ → 0); otherwise exp(e + ln v), which
    costs |ln v|·ε relative but cannot under- or overflow on the way.
    """
    if -700.0 < e < 700.0:
        return v * (m * math.exp(e))
    return m * math.exp(e + lnv)


_SHORT_X, _SHORT_W = np.polynomial.legendre.leggauss(10)
#: the weak segment is integrated directly when V̂ t_wsw and its hazard are below these
_SHORT_VT = 0.05
_SHORT_HAZARD = 1.0


@jit(nogil=True)
def _weak_segment_quadrature(v, ln_z, t):
    """Î_w and Ĵ_w = ∫_0^t (1, â) exp(-z(e^{V̂â} - 1)) dâ for a short segment.

    Used where V̂t <= 0.05 and the hazard z(e^{V̂t} - 1) <= 1: there the
    closed form's difference e^z E1(z) - g_w e^Z E1(Z) cancels (Z → z as
    V̂t → 0), losing ~ln(1/z)/(V̂t) ulp, while the integrand is within a
    factor e of constant and nearly exponential, so 10 Gauss-Legendre nodes
    give it to ~1e-19 relative.
    """
    half = 0.5 * t
    i_w = 0.0
    j_w = 0.0
    for k in range(_SHORT_X.shape[0]):
        a = half * (1.0 + _SHORT_X[k])
        # the hazard z(e^{V̂â} - 1) from logarithms: z alone may overflow where V̂â
        # underflows (V̂ = 1e-300, tiny t_wsw)
        gk = _SHORT_W[k] * math.exp(-math.exp(min(ln_z + _log_expm1_scalar(v * a), 800.0)))
        i_w += gk
        j_w += a * gk
    return half * i_w, half * j_w


@jit(nogil=True)
def _closed_scalar(v, u_w, ln_us_over_beta, lam, t, finite_t, g):
    """Î_w, Î_s, V̂Ĵ_w, V̂Ĵ_s at one v > 0 (docs/model.md closed form, log space)."""
    lnv = math.log(v)
    # weak segment: z = (u_w/V) e^{-γV}, Z = z e^{V t}, g_w(t) = exp(-(Z - z))
    ln_z = math.log(u_w) - lnv - g * v
    ln_h = -math.inf  # ln of the weak hazard at t_wsw, and ln g_w = -hazard
    ln_gw = 0.0
    if finite_t:
        ln_h = ln_z + _log_expm1_scalar(v * t)
        ln_gw = -math.exp(min(ln_h, 800.0))
    if finite_t and v * t <= _SHORT_VT and ln_h <= math.log(_SHORT_HAZARD):
        i_w, j_w = _weak_segment_quadrature(v, ln_z, t)
        vj_w = v * j_w
    else:
        z = math.exp(min(ln_z, 800.0))
        me_z, se_z, mk_z, sk_z = scaled_log_scalar(z, ln_z)
        # Î_w = [e^z E1(z) - g_w e^Z E1(Z)]/V ; Ĵ_w V² = K(z) - g_w [K(Z) + V t e^Z E1(Z)]
        i_w = me_z * math.exp(se_z - lnv)
        vj_w = _v_times(mk_z, sk_z - 2.0 * lnv, v, lnv)
        if not finite_t:
            return i_w, 0.0, vj_w, 0.0
        if ln_gw < -1500.0 and lnv > 0.0:
            # g_w(t_wsw) = 0 in doubles and every later term carries it with a
            # factor <= e^{20}/V̂: exactly 0 (saves two of the three E1/G1 pairs)
            return i_w, 0.0, vj_w, 0.0
        ln_Z = ln_z + v * t
        Z = math.exp(min(ln_Z, 800.0))
        me_Z, se_Z, mk_Z, sk_Z = scaled_log_scalar(Z, ln_Z)
        i_w -= me_Z * math.exp(se_Z + ln_gw - lnv)
        vj_w -= (_v_times(mk_Z, sk_Z + ln_gw - 2.0 * lnv, v, lnv)
                 + t * _v_times(me_Z, se_Z + ln_gw - lnv, v, lnv))
    # strong segment: z_s = (u_s/(βV)) e^{-γV/λ}, Y = z_s e^{V t/λ}, a = V/λ
    # Î_s = g_w e^Y E1(Y)/a ;  Ĵ_s a² = g_w [K(Y) + a t e^Y E1(Y)]
    ln_a = lnv - math.log(lam)
    ln_Y = ln_us_over_beta - lnv - g * v / lam + v * t / lam
    Y = math.exp(min(ln_Y, 800.0))
    me_Y, se_Y, mk_Y, sk_Y = scaled_log_scalar(Y, ln_Y)
    i_s = me_Y * math.exp(se_Y + ln_gw - ln_a)
    vj_s = (_v_times(mk_Y, sk_Y + ln_gw - 2.0 * ln_a, v, lnv)
            + t * _v_times(me_Y, se_Y + ln_gw - ln_a, v, lnv))
    return i_w, i_s, vj_w, vj_s


@jit(nogil=True)
def _closed_kernel(v, u_w, ln_us_over_beta, lam, t, finite_t, g):
    n = v.shape[0]
    out = np.empty((4, n))
    for i in range(n):
        a, b, c, d = _closed_scalar(v[i], u_w, ln_us_over_beta, lam, t, finite_t, g)
        out[0, i] = a
        out[1, i] = b
        out[2, i] = c
        out[3, i] = d
    return out[0], out[1], out[2], out[3]


@jit(nogil=True)
def _stress_kernel(v, out, u_w, ln_us_over_beta, lam, t, finite_t, g):
    """σ̂0 = (V̂Ĵ_w + V̂Ĵ_s)/(1 + Î_w + Î_s) into *out*, one pass, no temporaries.

    Checks as it goes; returns (0, number of zero velocities), or (code,
    index) of the first bad entry: 1 NaN, 2 negative or infinite, 3 a
    non-finite stress.
    """
    zeros = 0
    for i in range(v.shape[0]):
        x = v[i]
        if x != x:
            return 1, i
        if x < 0.0 or x == math.inf:
            return 2, i
        if x == 0.0:
            out[i] = 0.0
            zeros += 1
            continue
        a, b, c, d = _closed_scalar(x, u_w, ln_us_over_beta, lam, t, finite_t, g)
        sig = (c + d) / (1.0 + a + b)
        if not math.isfinite(sig):
            return 3, i
        out[i] = sig
    return 0, zeros


def _closed_stress(V_hat: ArrayLike, p: StrongBondParams):
    """steady_stress(method="closed") streamed through :func:`_stress_kernel`
    (linear in the number of velocities: the output is the only array made)."""
    # types refused here, ranges checked by the kernel in the same pass (no temporaries)
    v = as_real_array(V_hat, "V_hat", "dimensionless sliding velocity")
    flat = np.ascontiguousarray(v).reshape(-1)
    out = np.empty(flat.size)
    t = p.t_wsw
    code, i = _stress_kernel(flat, out, p.u_w, _ln_us_over_beta(p), p.lambda_ws,
                             t if math.isfinite(t) else 0.0, math.isfinite(t), p.gamma_hat)
    if code == 1:
        raise ParameterError("V_hat (dimensionless sliding velocity) must not be NaN")
    if code == 2:
        raise ParameterError("V_hat (dimensionless sliding velocity) must be finite and >= 0; "
                             f"got {float(flat[i])!r}")
    if code == 3:
        _check_finite(np.array([np.inf]), flat[i:i + 1], p)
    if i > 0:
        rest_integrals(p)  # at rest: says so if the bonds never rupture
    out = out.reshape(v.shape)
    return float(out) if out.ndim == 0 else out


# -- direct quadrature of the survival function -------------------------------

def _quadrature_integrals(v: NDArray[np.float64], p: StrongBondParams) -> _Integrals:
    """Î and Ĵ by adaptive quadrature of g(â) itself (no E1, G1)."""
    from scipy.integrate import quad

    out = np.empty((4, v.size))
    for i, vi in enumerate(v):
        out[:, i] = _quadrature_one(float(vi), p, quad)
    out[2:] *= v  # V̂·Ĵ
    return _Integrals(*out)


def _quadrature_one(v: float, p: StrongBondParams, quad) -> tuple[float, float, float, float]:
    t = p.t_wsw
    g = p.gamma_hat
    lam = p.lambda_ws
    ln_z = math.log(p.u_w) - math.log(v) - g * v  # H_w(â) = z (e^{Vâ} - 1)
    a = v / lam
    ln_Y = _ln_us_over_beta(p) - math.log(v) - g * v / lam
    ln_Y += v * t / lam if math.isfinite(t) else math.inf

    def h_weak(s: float) -> float:
        x = v * s
        if x == 0.0:
            return 0.0
        lx = math.log(math.expm1(x)) if x < 30 else x + math.log1p(-math.exp(-x))
        return math.exp(min(ln_z + lx, 700.0))

    def h_strong(s: float) -> float:  # s = â - t_wsw >= 0
        x = a * s
        if x == 0.0:
            return 0.0
        lx = math.log(math.expm1(x)) if x < 30 else x + math.log1p(-math.exp(-x))
        return math.exp(min(ln_Y + lx, 700.0))

    def age_at_weak(hval: float) -> float:  # z expm1(V â) = h  ->  â = log1p(h/z)/V
        return _log1p_exp(math.log(hval) - ln_z) / v

    def age_at_strong(hval: float) -> float:  # Y expm1(a s) = h
        return _log1p_exp(math.log(hval) - ln_Y) / a

    # breakpoints where the cumulative hazard H reaches these values: below
    # H = 1e-16 the integrand is polynomial to rounding, so no bump is missed
    levels = (1e-16, 1e-12, 1e-9, 1e-6, 1e-3, 0.1, 1.0, 3.0, 8.0, 20.0, 45.0)
    kw = dict(epsabs=0.0, epsrel=1e-13, limit=400)

    # weak segment [0, min(t, end)]
    t_end_w = t if math.isfinite(t) else age_at_weak(80.0)
    pts = sorted({0.0, t_end_w, *(min(age_at_weak(h), t_end_w) for h in levels)})
    i_w = j_w = 0.0
    for lo, hi in itertools.pairwise(pts):
        if hi <= lo:
            continue
        i_w += quad(lambda s: math.exp(-h_weak(s)), lo, hi, **kw)[0]
        j_w += quad(lambda s: s * math.exp(-h_weak(s)), lo, hi, **kw)[0]
    if not math.isfinite(t):
        return i_w, 0.0, j_w, 0.0
    ln_gw = -h_weak(t)
    gw = math.exp(ln_gw)
    if gw == 0.0:
        return i_w, 0.0, j_w, 0.0
    # strong segment, s = â - t from 0 to where the strong hazard reaches 80
    s_end = age_at_strong(80.0)
    pts = sorted({0.0, s_end, *(min(age_at_strong(h), s_end) for h in levels)})
    i_s = j_s = 0.0
    for lo, hi in itertools.pairwise(pts):
        if hi <= lo:
            continue
        i_s += quad(lambda s: math.exp(-h_strong(s)), lo, hi, **kw)[0]
        j_s += quad(lambda s: (t + s) * math.exp(-h_strong(s)), lo, hi, **kw)[0]
    return i_w, gw * i_s, j_w, gw * j_s


def _integrals(v: NDArray[np.float64], p: StrongBondParams, method: str) -> _Integrals:
    if method not in _METHODS:
        raise ParameterError(f"method must be one of {', '.join(_METHODS)}; got {method!r}")
    flat = v.ravel()
    pos = flat > 0
    res = np.empty((4, flat.size))
    if np.any(~pos):  # at rest: Î from the elementary forms, V̂·Ĵ = 0
        i_w, i_s, _, _ = rest_integrals(p)
        res[:, ~pos] = np.array([i_w, i_s, 0.0, 0.0])[:, None]
    if np.any(pos):
        fn = _closed_integrals if method == "closed" else _quadrature_integrals
        r = fn(flat[pos], p)
        res[:, pos] = np.vstack([r.I_w, r.I_s, r.VJ_w, r.VJ_s])
    res = res.reshape((4, *v.shape))
    return _Integrals(*res)


def steady_stress(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
                  method: str = "closed"):
    """Steady friction stress :math:`\\hat σ_0(\\hat V)` (Eq 42; docs/model.md).

    Parameters
    ----------
    V_hat : float or array_like
        Steady sliding velocity :math:`\\hat V = V/V^*_w`, dimensionless,
        >= 0 (0 gives 0).
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    method : {"closed", "quadrature"}
        ``"closed"``: the closed form in E1 and G1 (fast, vectorised).
        ``"quadrature"``: adaptive quadrature of the survival function
        (slow; an independent check).

    Returns
    -------
    float or ndarray
        :math:`\\hat σ_0 = σ_0/σ^*`, dimensionless, same shape as *V_hat*.
    """
    p = as_params(params)
    if method == "closed":
        return _closed_stress(V_hat, p)
    v = _check_velocity(V_hat)
    r = _integrals(v, p, method)
    sigma = (r.VJ_w + r.VJ_s) / (1.0 + r.I_w + r.I_s)
    _check_finite(sigma, v, p)
    return float(sigma) if np.ndim(sigma) == 0 else sigma


def zero_velocity_slope(params: StrongBondParams | None = None) -> float:
    """:math:`c = \\lim_{\\hat V\\to 0} \\hat σ_0/\\hat V` (docs/model.md).

    It is the late-time decay constant of the quasi-steady relaxation
    (σ̂c ≈ C e^{-t̂/c}). Elementary: ``c = Ĵ(0)/(1 + Î(0))`` at rest.

    Returns
    -------
    float
        c, dimensionless.
    """
    p = as_params(params)
    i_w, i_s, j_w, j_s = rest_integrals(p)
    return (j_w + j_s) / (1.0 + i_w + i_s)


def steady_stress_slope(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
                        rel_step: float = 2e-3):
    """Slope :math:`d\\hat σ_0/d\\hat V`, dimensionless.

    By a Richardson-extrapolated central difference in ln V̂ (error
    O(h⁴) ≈ 1e-11 relative at the default step), and the exact limit c at
    V̂ = 0. Its sign tells velocity strengthening (> 0) from weakening.

    Parameters
    ----------
    V_hat : float or array_like
        Velocity, dimensionless, >= 0.
    params : StrongBondParams, optional
        Model parameters.
    rel_step : float
        Step h in ln V̂.
    """
    p = as_params(params)
    v = _check_velocity(V_hat)
    vv = np.atleast_1d(v).ravel()
    out = np.empty_like(vv)
    zero = vv == 0
    out[zero] = zero_velocity_slope(p)
    if np.any(~zero):
        u = np.log(vv[~zero])
        h = as_real(rel_step, "rel_step", "step in ln V_hat", positive=True, finite=True)
        pts = np.concatenate([u + h, u - h, u + h / 2, u - h / 2])
        f = steady_stress(np.exp(pts), p).reshape(4, -1)
        d1 = (f[0] - f[1]) / (2 * h)
        d2 = (f[2] - f[3]) / h
        out[~zero] = (4 * d2 - d1) / 3 / vv[~zero]
    out = out.reshape(v.shape)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class SteadyState(TableResult):
    """Steady sliding state at one or more velocities (Eqs 11-26, 42).

    Attributes
    ----------
    V_hat : ndarray
        Sliding velocity V/V*_w, dimensionless.
    sigma_hat : ndarray
        Friction stress σ0/σ*, dimensionless (Eq 42).
    bonds : ndarray
        Total bond fraction N/N0, dimensionless (Eq 21).
    weak_bonds : ndarray
        Weak bond fraction N_w/N0 (Eq 17), dimensionless.
    strong_bonds : ndarray
        Strong bond fraction N_s/N0 (Eq 18), dimensionless.
    params : StrongBondParams
        The parameters used.
    method : str
        ``"closed"`` or ``"quadrature"``.
    """

    V_hat: NDArray[np.float64]
    sigma_hat: NDArray[np.float64]
    bonds: NDArray[np.float64]
    weak_bonds: NDArray[np.float64]
    strong_bonds: NDArray[np.float64]
    params: StrongBondParams
    method: str = "closed"

    _plot_function = "plot_steady"

    def _repr_title(self) -> str:
        return f"steady sliding at {np.size(self.V_hat)} velocities"

    @property
    def zero_velocity_slope(self) -> float:
        """c = lim σ̂0/V̂ as V̂ → 0, dimensionless."""
        return zero_velocity_slope(self.params)

    @property
    def strong_bond_fraction(self) -> NDArray[np.float64]:
        """N_s/N, the share of bonds that are strong, dimensionless."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.bonds > 0, self.strong_bonds / self.bonds, 0.0)

    def age_density(self, a_hat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Bond age densities n̂_w(â), n̂_s(â) (Eqs 22-23), per τ_w per N0.

        ``n̂(â) = (1 - N/N0) g(â)``, weak below t_wsw and strong above.

        Parameters
        ----------
        a_hat : array_like
            Bond ages â = t_a/τ_w, dimensionless, >= 0.

        Returns
        -------
        (n_w, n_s) : ndarrays of shape ``V_hat.shape + a_hat.shape``
            Densities (dimensionless); ∫ n_w dâ = N_w/N0, ∫ n_s dâ = N_s/N0.
        """
        a = as_real_array(a_hat, "a_hat", "bond age / tau_w", lo=0.0, finite=True)
        p = self.params
        v = np.asarray(self.V_hat)[(...,) + (None,) * a.ndim]
        births = np.asarray(1.0 - self.bonds)[(...,) + (None,) * a.ndim]
        ln_g = survival_log(v, a, p)
        n = births * np.exp(ln_g)
        weak = a < p.t_wsw
        return np.where(weak, n, 0.0), np.where(weak, 0.0, n)

    def columns(self) -> dict[str, NDArray[np.float64]]:
        return {
            "V_hat": np.atleast_1d(self.V_hat),
            "sigma_hat": np.atleast_1d(self.sigma_hat),
            "bonds": np.atleast_1d(self.bonds),
            "weak_bonds": np.atleast_1d(self.weak_bonds),
            "strong_bonds": np.atleast_1d(self.strong_bonds),
        }

    def metadata(self) -> dict[str, Any]:
        return {"params": self.params.to_dict(), "method": self.method,
                "zero_velocity_slope": self.zero_velocity_slope}


def survival_log(V_hat: ArrayLike, a_hat: ArrayLike,
                 params: StrongBondParams) -> NDArray[np.float64]:
    """ln g(â) at steady sliding, the log survival probability (Eqs 12, 14, 36-37).

    Broadcasts *V_hat* against *a_hat*; dimensionless.
    """
    v = np.asarray(V_hat, dtype=np.float64)
    a = np.asarray(a_hat, dtype=np.float64)
    v, a = np.broadcast_arrays(v, a)
    p = params
    t = p.t_wsw
    g = p.gamma_hat
    lam = p.lambda_ws
    k1, k2 = p.weak_rest_rate, p.strong_rest_rate
    aw = np.minimum(a, t)
    out = np.empty(v.shape)
    zero = v == 0
    if math.isfinite(t):
        out[zero] = -k1 * aw[zero] - k2 * np.maximum(a[zero] - t, 0.0)
    else:
        out[zero] = -k1 * a[zero]
    pos = ~zero
    if np.any(pos):
        vp, ap, awp = v[pos], a[pos], aw[pos]
        with np.errstate(divide="ignore"):
            # H_w(â) = z expm1(V â); above t_wsw add H_s = Y expm1(V (â - t)/λ)
            # each hazard capped at e^708 (the survival is 0 long before): no overflow,
            # also in their sum
            hw = np.exp(np.minimum(math.log(k1) - np.log(vp) - g * vp
                                   + _log_expm1_safe(vp * awp), 708.0))
            if math.isfinite(t):
                s = np.maximum(ap - t, 0.0)
                ln_y = (_ln_us_over_beta(p) - np.log(vp) - g * vp / lam + vp * t / lam)
                hs = np.exp(np.minimum(ln_y + _log_expm1_safe(vp * s / lam), 708.0))
            else:
                hs = 0.0
        out[pos] = -(hw + hs)
    return out


def _log_expm1_safe(x: NDArray[np.float64]) -> NDArray[np.float64]:
    with np.errstate(divide="ignore"):
        return np.where(x > 0, _log_expm1(np.maximum(x, 1e-300)), -np.inf)


def steady_state(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
                 method: str = "closed") -> SteadyState:
    """Steady sliding state: stress, bond fractions and age distribution.

    Parameters
    ----------
    V_hat : float or array_like
        Sliding velocity V/V*_w, dimensionless, >= 0.
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    method : {"closed", "quadrature"}
        See :func:`steady_stress`.

    Returns
    -------
    SteadyState
    """
    p = as_params(params)
    v = _check_velocity(V_hat)
    r = _integrals(v, p, method)
    denom = 1.0 + r.I_w + r.I_s
    return SteadyState(
        V_hat=v,
        sigma_hat=_check_finite((r.VJ_w + r.VJ_s) / denom, v, p),
        bonds=(r.I_w + r.I_s) / denom,
        weak_bonds=r.I_w / denom,
        strong_bonds=r.I_s / denom,
        params=p,
        method=method,
    )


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
