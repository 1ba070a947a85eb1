"""The closed form of the steady integrals (docs/model.md §4) and its compiled kernels.

Î_w, Î_s, V̂Ĵ_w, V̂Ĵ_s at each V̂ > 0 in E1 and G1 written as scaled
functions in log space (:func:`softbond.special.scaled_log_scalar`), so
that no intermediate under- or overflows from V̂ = 1e-300 to beyond 1e5.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real_array
from .._numba import jit
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..special import scaled_log_scalar
from ._common import _check_finite, _Integrals, _ln_us_over_beta, log_expm1, rest_integrals


def _closed_integrals(v: NDArray[np.float64], p: StrongBondParams) -> _Integrals:
    """Closed form of docs/model.md in scaled functions, for v > 0 (1-D).

    Arguments z, Z, Y may under- or overflow as doubles; their logarithms
    never do, and every term is one mantissa times one exponential of a
    sum of logarithms, so no intermediate overflows.
    """
    v = np.ascontiguousarray(v, dtype=np.float64)
    out = np.empty((4, v.shape[0]))
    _closed_kernel(v, out, True, False, *_kernel_args(p))
    return _Integrals(*out)


def closed_form_stress(params: StrongBondParams):
    """A fast σ̂0(V̂) for trusted input: 1-D float arrays of V̂ > 0, no checks.

    For solvers that call the steady law many times on arrays they built
    themselves (the relaxation's panels); users call :func:`steady_stress`.
    """
    args = _kernel_args(params)

    def stress(v: NDArray[np.float64]) -> NDArray[np.float64]:
        v = np.ascontiguousarray(v, dtype=np.float64)
        out = np.empty((1, v.shape[0]))
        _closed_kernel(v, out, False, False, *args)
        return out[0]

    return stress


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
        gk = _SHORT_W[k] * math.exp(-math.exp(min(ln_z + log_expm1(v * a), 800.0)))
        i_w += gk
        j_w += a * gk
    return half * i_w, half * j_w


@jit(nogil=True)
def _closed_scalar(v, ln_u_w, ln_us_over_beta, lam, ln_lam, t, finite_t, g):
    """Î_w, Î_s, V̂Ĵ_w, V̂Ĵ_s at one v > 0 (docs/model.md closed form, log space)."""
    lnv = math.log(v)
    # weak segment: z = (u_w/V) e^{-γV}, Z = z e^{V t}, g_w(t) = exp(-(Z - z))
    ln_z = ln_u_w - lnv - g * v
    ln_h = -math.inf  # ln of the weak hazard at t_wsw, and ln g_w = -hazard
    ln_gw = 0.0
    if finite_t:
        ln_h = ln_z + log_expm1(v * t)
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
    ln_a = lnv - ln_lam
    ln_Y = ln_us_over_beta - lnv - g * v / lam + v * t / lam
    Y = math.exp(min(ln_Y, 800.0))
    me_Y, se_Y, mk_Y, sk_Y = scaled_log_scalar(Y, ln_Y)
    i_s = me_Y * math.exp(se_Y + ln_gw - ln_a)
    vj_s = (_v_times(mk_Y, sk_Y + ln_gw - 2.0 * ln_a, v, lnv)
            + t * _v_times(me_Y, se_Y + ln_gw - ln_a, v, lnv))
    return i_w, i_s, vj_w, vj_s


@jit(nogil=True)
def _closed_kernel(v, out, integrals, strict, u_w, ln_us_over_beta, lam, t, finite_t, g):
    """The closed form at every v[i], one pass, no temporaries: the one kernel of
    :func:`steady_stress`, :func:`steady_state` and :func:`closed_form_stress`.

    *integrals*: out[:, i] = (Î_w, Î_s, V̂Ĵ_w, V̂Ĵ_s) (out has 4 rows); else
    out[0, i] = σ̂0 = (V̂Ĵ_w + V̂Ĵ_s)/(1 + Î_w + Î_s). *strict* checks as it
    goes and returns (code, index) of the first bad entry: 1 NaN, 2 negative
    or infinite, 3 a non-finite stress; else (0, number of zero velocities),
    a zero velocity giving σ̂0 = 0. Not strict: v > 0 trusted, no checks.
    """
    zeros = 0
    ln_u_w = math.log(u_w)  # once, not per velocity
    ln_lam = math.log(lam)
    for i in range(v.shape[0]):
        x = v[i]
        if strict:
            if x != x:
                return 1, i
            if x < 0.0 or x == math.inf:
                return 2, i
            if x == 0.0:
                out[0, i] = 0.0
                zeros += 1
                continue
        a, b, c, d = _closed_scalar(x, ln_u_w, ln_us_over_beta, lam, ln_lam, t, finite_t, g)
        if integrals:
            out[0, i] = a
            out[1, i] = b
            out[2, i] = c
            out[3, i] = d
            continue
        sig = (c + d) / (1.0 + a + b)
        if strict and not math.isfinite(sig):
            return 3, i
        out[0, i] = sig
    return 0, zeros


def _kernel_args(p: StrongBondParams) -> tuple:
    """The parameters as _closed_kernel takes them (after v, out, integrals, strict)."""
    t = p.t_wsw
    return (p.u_w, _ln_us_over_beta(p), p.lambda_ws, t if math.isfinite(t) else 0.0,
            math.isfinite(t), p.gamma_hat)


def _closed_stress(V_hat: ArrayLike, p: StrongBondParams):
    """steady_stress(method="closed") streamed through :func:`_closed_kernel`
    (linear in the number of velocities: the output is the only array made)."""
    # types refused here, ranges checked by the kernel in the same pass (no temporaries)
    v = as_real_array(V_hat, "V_hat", "dimensionless sliding velocity")
    flat = np.ascontiguousarray(v).reshape(-1)
    out = np.empty((1, flat.size))
    code, i = _closed_kernel(flat, out, False, True, *_kernel_args(p))
    if code == 1:
        raise ParameterError("V_hat (dimensionless sliding velocity) must not be NaN")
    if code == 2:
        raise ParameterError("V_hat (dimensionless sliding velocity) must be finite and >= 0; "
                             f"got {float(flat[i])!r}")
    if code == 3:
        _check_finite(np.array([np.inf]), flat[i:i + 1], p)
    if i > 0:
        rest_integrals(p)  # at rest: says so if the bonds never rupture
    out = out[0].reshape(v.shape)
    return float(out) if out.ndim == 0 else out
