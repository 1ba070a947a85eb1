"""Exponential integrals E1 and G1, plain and exponentially scaled.

The steady sliding state of the strong bond model (MODEL.md, the paper's
Eqs 29-42) is written in terms of

.. math::

    E_1(x) = \\int_x^\\infty \\frac{e^{-y}}{y}\\,dy, \\qquad
    G_1(x) = \\int_x^\\infty \\frac{e^{-y}\\ln y}{y}\\,dy ,

(the paper's Eqs 30 and 33) and, because :math:`e^x` overflows long before
the products do, of their scaled forms :math:`e^x E_1(x)` and
:math:`e^x G_1(x)`, and of the cancellation-free combination

.. math::

    K(x) = e^x\\left[G_1(x) - \\ln x\\,E_1(x)\\right]
         = \\int_0^\\infty \\frac{e^{-s}\\ln(1 + s/x)}{x + s}\\,ds .

Algorithm
---------
* :math:`x \\le 1`: the ascending series (L = ln x, γ Euler's constant)
  ``E1 = -γ - L + Ein(x)``, ``Ein = Σ (-1)^{n+1} xⁿ/(n·n!)``, and
  ``G1 - L·E1 = (γ² + π²/6)/2 + L²/2 + γL + Σ (-1)ⁿ xⁿ/(n²·n!)``.
* :math:`x > 1`: the Legendre continued fraction of the upper incomplete
  gamma function, :math:`Γ(a, x) = e^{-x} x^a C(a, x)`, evaluated backwards
  at fixed depth together with its derivative in *a*. At *a = 0*,
  ``C = e^x E1(x)`` and ``dC/da = K(x)``, so ``e^x G1 = ln x · C + dC/da``
  with no overflow.
* Near the zero of G1, :math:`x_0 = 0.53963143810154912872…`, G1 is the
  integral of its derivative from :math:`x_0`,
  :math:`G_1(x) = -\\int_{x_0}^{x} e^{-s}\\ln s / s\\,ds`, by 24-point
  Gauss-Legendre quadrature, on 0.25 <= x <= 1; this keeps the relative
  error small right up to the zero (the series loses it to cancellation
  there).

All functions accept scalars or arrays of real ``x >= 0`` (``x = inf``
allowed) and return float64 of the same shape; negative or NaN input raises
``ValueError``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "G1_ZERO",
    "e1",
    "e1_g1",
    "e1_scaled",
    "g1",
    "g1_scaled",
    "k_scaled",
]

EULER_GAMMA = 0.57721566490153286061
#: (γ² + π²/6)/2, the constant term of G1's ascending series.
_G1_CONST = 0.98905599532797255540
#: The one real zero of G1 (mpmath, 40 digits: 0.5396314381015491287234…).
G1_ZERO = 0.53963143810154912872

_N_SERIES = 26  # terms of the ascending series; 1e-19 at x = 1
_ZERO_BAND = (0.25, 1.0)  # G1 by quadrature from its zero on this band of x
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)

# Depth of the backward continued fraction by band of x, chosen so that the
# truncation error is below 1e-17 relative at the band's lower edge
# (measured against mpmath; see tests/test_special.py).
_CF_BANDS = (
    (0.0, 2.0, 120),  # callers pass x > 1 (x = 1 within rounding also converges)
    (2.0, 4.0, 60),
    (4.0, 10.0, 34),
    (10.0, 30.0, 18),
    (30.0, 100.0, 11),
    (100.0, 1000.0, 7),
    (1000.0, 1e6, 4),
    (1e6, np.inf, 3),
)


def _as_argument(x: ArrayLike, name: str = "x") -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=np.float64)
    if np.any(np.isnan(arr)):
        raise ValueError(f"{name} must be a real number >= 0; got NaN")
    if np.any(arr < 0):
        bad = float(arr[arr < 0].flat[0])
        raise ValueError(f"{name} must be >= 0 (E1 and G1 are real only there); got {bad!r}")
    return arr


def _series(x: NDArray[np.float64], logx: NDArray[np.float64]):
    """Ascending series for 0 <= x <= 1: returns (E1, G1 - ln x E1)."""
    return _series_kernel(np.ascontiguousarray(x, dtype=np.float64),
                          np.ascontiguousarray(logx, dtype=np.float64))


def _continued_fraction(x: NDArray[np.float64]):
    """For x > 1: returns (C, dC/da) at a = 0, i.e. (e^x E1, K).

    Even form of Legendre's fraction, C = 1/(b0 - a1/(b1 - a2/(b2 - ...))),
    b_n = x + 2n + 1 - a, a_n = n (n - a); evaluated from the tail up with
    the derivative carried along (db_n/da = -1, da_n/da = -n), at the depth
    of x's band in ``_CF_BANDS``.
    """
    return _cf_kernel(np.ascontiguousarray(x, dtype=np.float64), _CF_EDGES, _CF_DEPTHS)


def _series_py(x, logx):  # pragma: no cover - compiled by numba below
    n = x.shape[0]
    e1v = np.empty(n)
    kv = np.empty(n)
    for i in range(n):
        xi = x[i]
        ein = 0.0
        s2 = 0.0
        term = 1.0  # (-x)^m / m!
        for m in range(1, _N_SERIES + 1):
            term = term * (-xi) / m
            ein -= term / m
            s2 += term / (m * m)
        lx = logx[i]
        e1v[i] = -EULER_GAMMA - lx + ein
        kv[i] = _G1_CONST + 0.5 * lx * lx + EULER_GAMMA * lx + s2
    return e1v, kv


def _cf_py(x, edges, depths):  # pragma: no cover - compiled by numba below
    n = x.shape[0]
    c = np.empty(n)
    dc = np.empty(n)
    nb = edges.shape[0]
    for i in range(n):
        xi = x[i]
        depth = depths[nb - 1]
        for j in range(nb):
            if xi <= edges[j]:
                depth = depths[j]
                break
        t = xi + (2 * depth + 1)
        dt = -1.0
        for m in range(depth - 1, -1, -1):
            an1 = float((m + 1) * (m + 1))
            inv = 1.0 / t
            # T_m = b_m - a_{m+1}/T_{m+1}, and its a-derivative
            dt = -1.0 + (m + 1) * inv + an1 * dt * inv * inv
            t = (xi + (2 * m + 1)) - an1 * inv
        c[i] = 1.0 / t
        dc[i] = -(dt / t) / t
    return c, dc


_CF_EDGES = np.array([hi for _, hi, _ in _CF_BANDS], dtype=np.float64)
_CF_DEPTHS = np.array([d for _, _, d in _CF_BANDS], dtype=np.int64)

try:  # numba compiles the two loops (cached on disk); plain Python otherwise
    import numba as _numba

    _series_kernel = _numba.njit(cache=True, nogil=True)(_series_py)
    _cf_kernel = _numba.njit(cache=True, nogil=True)(_cf_py)
except ImportError:  # pragma: no cover - numba is a declared dependency
    _series_kernel = _series_py
    _cf_kernel = _cf_py


def _g1_near_zero(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """G1(x) = -∫_{x0}^{x} e^{-s} ln s / s ds for x near the zero x0."""
    half = 0.5 * (x - G1_ZERO)
    mid = 0.5 * (x + G1_ZERO)
    s = mid[..., None] + half[..., None] * _GL_NODES
    integrand = np.exp(-s) * np.log(s) / s
    return -half * (integrand @ _GL_WEIGHTS)


def _core(x: NDArray[np.float64]):
    """(e^x E1, K, E1, G1) for x >= 0 (x = 0 and inf included)."""
    es = np.empty_like(x)
    kk = np.empty_like(x)
    e1v = np.empty_like(x)
    g1v = np.empty_like(x)

    zero = x == 0.0
    big = np.isinf(x)
    small = (x > 0.0) & (x <= 1.0)
    large = (x > 1.0) & ~big

    if np.any(small):
        xs = x[small]
        ls = np.log(xs)
        e, k = _series(xs, ls)
        ex = np.exp(xs)
        e1v[small] = e
        g1v[small] = k + ls * e
        es[small] = ex * e
        kk[small] = ex * k
    if np.any(large):
        xl = x[large]
        ll = np.log(xl)
        c, dc = _continued_fraction(xl)
        es[large] = c
        kk[large] = dc
        emx = np.exp(-xl)
        e1v[large] = emx * c
        g1v[large] = emx * (ll * c + dc)
    near = (x >= _ZERO_BAND[0]) & (x <= _ZERO_BAND[1])
    if np.any(near):
        xn = x[near]
        g1n = _g1_near_zero(xn)
        g1v[near] = g1n
        kk[near] = np.exp(xn) * (g1n - np.log(xn) * e1v[near])
    if np.any(zero):
        es[zero] = np.inf
        kk[zero] = np.inf
        e1v[zero] = np.inf
        g1v[zero] = -np.inf
    if np.any(big):
        es[big] = 0.0
        kk[big] = 0.0
        e1v[big] = 0.0
        g1v[big] = 0.0
    return es, kk, e1v, g1v


def _evaluate(x: ArrayLike):
    arr = _as_argument(x)
    scalar = arr.ndim == 0
    flat = np.atleast_1d(arr).astype(np.float64, copy=False).ravel()
    out = _core(flat)
    if scalar:
        return tuple(float(o[0]) for o in out)
    return tuple(o.reshape(arr.shape) for o in out)


def e1(x: ArrayLike):
    """Exponential integral :math:`E_1(x)` (the paper's Eq 30).

    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    float or ndarray
        :math:`E_1(x)`; ``inf`` at ``x = 0``, 0 at ``x = inf`` (and wherever
        it underflows, beyond x ≈ 740).
    """
    return _evaluate(x)[2]


def g1(x: ArrayLike):
    """:math:`G_1(x) = \\int_x^\\infty e^{-y} \\ln y / y\\,dy` (the paper's Eq 33).

    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    float or ndarray
        :math:`G_1(x)`; ``-inf`` at ``x = 0`` (it falls like -ln²x/2), 0 at
        ``x = inf``. One real zero, :data:`G1_ZERO`; negative below it.
    """
    return _evaluate(x)[3]


def e1_scaled(x: ArrayLike):
    """Scaled exponential integral :math:`e^x E_1(x)`, finite for all x > 0.

    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    float or ndarray
        :math:`e^x E_1(x)` (≈ 1/x for large x); ``inf`` at 0, 0 at ``inf``.
    """
    return _evaluate(x)[0]


def g1_scaled(x: ArrayLike):
    """Scaled integral :math:`e^x G_1(x)`, finite for all x > 0.

    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    float or ndarray
        :math:`e^x G_1(x)` (≈ ln x / x for large x); ``-inf`` at 0, 0 at
        ``inf``.
    """
    arr = _as_argument(x)
    es, kk, _, g1v = _evaluate(arr)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(arr <= 1.0, np.exp(np.minimum(arr, 1.0)) * g1v,
                       np.log(np.maximum(arr, 1.0)) * es + kk)
    out = np.where(np.isinf(arr), 0.0, out)
    out = np.where(arr == 0.0, -np.inf, out)
    return float(out) if np.ndim(out) == 0 else out


def k_scaled(x: ArrayLike):
    """Cancellation-free :math:`K(x) = e^x [G_1(x) - \\ln x\\,E_1(x)]`.

    Equal to :math:`\\int_0^\\infty e^{-s}\\ln(1+s/x)/(x+s)\\,ds`, positive,
    ≈ 1/x² for large x. It is the combination in which G1 enters the steady
    stress (MODEL.md, "Special functions").

    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    float or ndarray
        :math:`K(x)`; ``inf`` at 0, 0 at ``inf``.
    """
    return _evaluate(x)[1]


def e1_g1(x: ArrayLike):
    """Both :math:`E_1(x)` and :math:`G_1(x)` from one evaluation.

    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    (e1, g1) : tuple of float or ndarray
        See :func:`e1` and :func:`g1`.
    """
    out = _evaluate(x)
    return out[2], out[3]


def scaled_log_form(x: NDArray[np.float64], logx: NDArray[np.float64]):
    """:math:`e^xE_1(x)` and :math:`K(x)` as mantissa and log-scale pairs.

    For use inside the steady-state formulas, where arguments run from
    below the smallest double to beyond the largest: returns
    ``(m_e, s_e, m_k, s_k)`` with ``e^x E1(x) = m_e·exp(s_e)`` and
    ``K(x) = m_k·exp(s_k)``. For ``x > 1``, ``m_e = x e^x E1(x)`` and
    ``m_k = x² K(x)`` (both → 1 as x → ∞) with ``s_e = -ln x``,
    ``s_k = -2 ln x``; for ``x <= 1`` the scales are 0. *logx* must be
    ``ln x`` computed independently of *x* (so it stays finite where *x*
    has underflowed to 0 or overflowed to inf). Arrays of equal shape; no
    input checks (private to the package).
    """
    x = np.asarray(x, dtype=np.float64)
    logx = np.asarray(logx, dtype=np.float64)
    m_e = np.empty_like(x)
    m_k = np.empty_like(x)
    s_e = np.zeros_like(x)
    s_k = np.zeros_like(x)

    huge = logx > 690.0  # x > 1e299: asymptotic values, error ~ 1/x
    large = (logx > 0.0) & ~huge
    small = (logx <= 0.0) & (x > 0.0)
    under = (logx <= 0.0) & (x == 0.0)

    if np.any(huge):
        m_e[huge] = 1.0
        m_k[huge] = 1.0
    if np.any(large):
        xl = x[large]
        c, dc = _continued_fraction(xl)
        m_e[large] = xl * c
        m_k[large] = (xl * dc) * xl
    if np.any(small):
        es, kk, _, _ = _core(x[small])
        m_e[small] = es
        m_k[small] = kk
    if np.any(under):
        e, k = _series(np.zeros(np.count_nonzero(under)), logx[under])
        m_e[under] = e
        m_k[under] = k
    s_e[large | huge] = -logx[large | huge]
    s_k[large | huge] = -2.0 * logx[large | huge]
    return m_e, s_e, m_k, s_k
