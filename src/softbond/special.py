"""Exponential integrals E1 and G1, plain and exponentially scaled.

The steady sliding state of the strong bond model (docs/model.md, the paper's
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
  :math:`G_1(x) = -\\int_{x_0}^{x} e^{-s}\\ln s / s\\,ds`, by 16-point
  Gauss-Legendre quadrature (truncation below 1e-22), on 0.25 <= x <= 1;
  this keeps the relative error small right up to the zero (the series
  loses it to cancellation there, and the switch at 0.75 it once had left
  a 9-ulp step).

The loops are compiled by numba (cached on disk after the first import).
All functions accept scalars or arrays of real ``x >= 0`` (``x = inf``
allowed) and return float64 of the same shape; negative or NaN input raises
:class:`~softbond.errors.ParameterError` (a ``ValueError``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import as_real_array
from ._numba import jit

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
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)

# Depth of the backward continued fraction by band of x, chosen so that the
# truncation error is below 1e-17 relative at the band's lower edge
# (measured against mpmath; see tests/test_special.py).
_CF_BANDS = (
    (0.0, 1.5, 110),  # callers pass x > 1 (x = 1 within rounding also converges)
    (1.5, 2.0, 76),
    (2.0, 3.0, 60),
    (3.0, 4.0, 46),
    (4.0, 6.0, 34),
    (6.0, 10.0, 26),
    (10.0, 20.0, 18),
    (20.0, 30.0, 12),
    (30.0, 60.0, 10),
    (60.0, 100.0, 8),
    (100.0, 300.0, 6),
    (300.0, 1000.0, 5),
    (1000.0, 1e4, 4),
    (1e4, np.inf, 3),
)


_CF_EDGES = np.array([hi for _, hi, _ in _CF_BANDS], dtype=np.float64)
_CF_DEPTHS = np.array([d for _, _, d in _CF_BANDS], dtype=np.int64)
_NB = len(_CF_BANDS)


# Taylor expansions of C = e^x E1 and K about the centres 1.125, 1.375, ...,
# 3.875 (|x - centre| <= 1/8), used for 1 < x < 4, where the continued
# fraction needs 46-110 terms: C' = C - 1/x and K' = K - C/x give every
# coefficient from the two values at the centre (mpmath, 50 digits), and the
# recurrence in doubles adds below 3e-17 relative to the sum (measured
# against the same recurrence at 50 digits); the terms kept make the
# truncation below 1e-19 relative.
_TAYLOR_BAND = (1.0, 4.0)
_TAYLOR_STEP = 0.25
_TAYLOR_C0 = (  # e^c E1(c) at c = 1.125 + 0.25 j
    0.550135130314249, 0.477452105347217, 0.4226097637823574, 0.37957997735336896,
    0.3448215886508828, 0.3161033385332597, 0.2919427424594487, 0.27131291545385705,
    0.2534782133824123, 0.2378967810371892, 0.22416006752820822, 0.21195382865938625,
)
_TAYLOR_K0 = (  # K(c) = e^c [G1(c) - ln c E1(c)]
    0.22933798983600548, 0.17664871953754616, 0.14097587019727756, 0.11551613445171519,
    0.096615410268425, 0.08214698325997685, 0.07079541461104481, 0.061707147089645795,
    0.054306435525296626, 0.0481922668299553, 0.04307768157801505, 0.03875253830920197,
)


def _taylor_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Centres, term counts, and the coefficient rows of C and K (highest first)."""
    nc = len(_TAYLOR_C0)
    centres = _TAYLOR_BAND[0] + _TAYLOR_STEP * (np.arange(nc) + 0.5)
    terms = np.ceil(19 * math.log(10) / np.log(centres / (_TAYLOR_STEP / 2))).astype(np.int64) + 1
    nmax = int(terms.max())
    ca = np.zeros((nc, nmax + 1))
    cb = np.zeros((nc, nmax + 1))
    for j, c in enumerate(centres):
        inv = [(-1.0) ** m / c ** (m + 1) for m in range(nmax + 1)]  # 1/x about c
        a, b = [_TAYLOR_C0[j]], [_TAYLOR_K0[j]]
        for n in range(1, nmax + 1):
            a.append((a[n - 1] - inv[n - 1]) / n)
            b.append((b[n - 1] - sum(a[i] * inv[n - 1 - i] for i in range(n))) / n)
        ca[j, : terms[j] + 1] = a[terms[j]::-1]
        cb[j, : terms[j] + 1] = b[terms[j]::-1]
    return centres, terms, ca, cb


_T_CENTRES, _T_TERMS, _T_C, _T_K = _taylor_tables()


@jit(nogil=True)
def _ek_scalar(x: float, lx: float):
    """The one evaluation behind every function here, at one 0 < x < inf (lx = ln x).

    * x > 1: ``(C, K, 0.0)`` with C = e^x E1: below 4 the Taylor tables
      about the nearest centre (Horner), above it the backward continued
      fraction, (C, dC/da) at a = 0, at the depth of x's band in
      ``_CF_BANDS`` (even form of Legendre's fraction,
      C = 1/(b0 - a1/(b1 - a2/(b2 - ...))), b_n = x + 2n + 1 - a,
      a_n = n (n - a), derivative carried along: db_n/da = -1, da_n/da = -n).
    * x <= 1: ``(E1, G1 - ln x E1, G1)`` from the ascending series; on
      ``_ZERO_BAND`` G1 = -∫_{x0}^{x} e^{-s} ln s / s ds (16-point
      Gauss-Legendre) and the middle entry is G1 - ln x·E1 from it.

    One kernel with no calls to others, on purpose: numba compiles every
    kernel it calls as a module of its own and optimises it again inside
    each caller, so the seven small functions this once was cost twice the
    compile time of this one (benchmarks/README.md, "First use").
    """
    if x > 1.0:
        if x < _TAYLOR_BAND[1]:
            j = int((x - _TAYLOR_BAND[0]) / _TAYLOR_STEP)
            if j > _T_CENTRES.shape[0] - 1:
                j = _T_CENTRES.shape[0] - 1
            h = x - _T_CENTRES[j]
            c = _T_C[j, 0]
            k = _T_K[j, 0]
            for n in range(1, _T_TERMS[j] + 1):
                c = c * h + _T_C[j, n]
                k = k * h + _T_K[j, n]
            return c, k, 0.0
        depth = _CF_DEPTHS[_NB - 1]
        for j in range(_NB):
            if x <= _CF_EDGES[j]:
                depth = _CF_DEPTHS[j]
                break
        t = x + (2 * depth + 1)
        dt = -1.0
        for m in range(depth - 1, -1, -1):
            an1 = float((m + 1) * (m + 1))
            inv = 1.0 / t
            dt = -1.0 + (m + 1) * inv + an1 * dt * inv * inv
            t = (x + (2 * m + 1)) - an1 * inv
        return 1.0 / t, -(dt / t) / t, 0.0
    ein = 0.0
    s2 = 0.0
    term = 1.0  # (-x)^m / m!
    for m in range(1, _N_SERIES + 1):
        term = term * (-x) / m
        ein -= term / m
        s2 += term / (m * m)
        if abs(term) < 1e-18 * m:  # the rest is below 1e-18 absolute
            break
    e = -EULER_GAMMA - lx + ein
    k = _G1_CONST + 0.5 * lx * lx + EULER_GAMMA * lx + s2
    if x < _ZERO_BAND[0]:
        return e, k, k + lx * e
    half = 0.5 * (x - G1_ZERO)
    mid = 0.5 * (x + G1_ZERO)
    acc = 0.0
    for i in range(_GL_NODES.shape[0]):
        si = mid + half * _GL_NODES[i]
        acc += _GL_WEIGHTS[i] * math.exp(-si) * math.log(si) / si
    g = -half * acc
    return e, g - lx * e, g


@jit(nogil=True)
def _core_scalar(x: float):
    """(e^x E1, K, E1, G1, e^x G1) at one x >= 0 (0 and inf included)."""
    if x == 0.0:
        return math.inf, math.inf, math.inf, -math.inf, -math.inf
    if math.isinf(x):
        return 0.0, 0.0, 0.0, 0.0, 0.0
    lx = math.log(x)
    a, b, g = _ek_scalar(x, lx)
    if x <= 1.0:
        ex = math.exp(x)
        return ex * a, ex * b, a, g, ex * g
    emx = math.exp(-x)
    gs = lx * a + b
    return a, b, emx * a, emx * gs, gs


#: the columns _core_kernel can fill, in _core_scalar's order
_COLUMNS = {"e1_scaled": 0, "k_scaled": 1, "e1": 2, "g1": 3, "g1_scaled": 4}


@jit(nogil=True)
def _core_kernel(x, which, out):
    """out[j, i] = column which[j] of _core_scalar(x[i]): the one kernel of every
    public function here (one pass, only the arrays asked for)."""
    for i in range(x.shape[0]):
        vals = _core_scalar(x[i])
        for j in range(which.shape[0]):
            out[j, i] = vals[which[j]]


@jit(nogil=True)
def scaled_log_scalar(x: float, lx: float):
    """Mantissa/log-scale form of (e^x E1, K) at one point; see
    :func:`scaled_log_form`."""
    if lx > 300.0:  # x > 1e130: asymptotic series (K = (1 - 3/x + ...)/x²), error ~ 1/x²;
        # the continued fraction's dC/da ~ 1/x² would be subnormal beyond x ~ 1e154
        inv = 1.0 / x if x < math.inf else 0.0
        return 1.0 - inv, -lx, 1.0 - 3.0 * inv, -2.0 * lx
    if x > 1.0:  # the same switch as _core_scalar, so both give one value at x = 1
        c, dc, _ = _ek_scalar(x, lx)
        return x * c, -lx, (x * dc) * x, -2.0 * lx
    if x > 1e-300:  # as _core_scalar(x), from its own ln x
        e, kk, _ = _ek_scalar(x, math.log(x))
        ex = math.exp(x)
        return ex * e, 0.0, ex * kk, 0.0
    # x <= 1e-300, perhaps subnormal (imprecise) or underflowed to 0: from L =
    # ln x alone, E1 = -γ - L and K = C + γL + L²/2 to rounding (the series'
    # remaining terms are below x); K is carried as (K/L²)·exp(2 ln(-L)) since
    # L² overflows once -L > 1.3e154 (a fast slide with γ̂ > 0: ln z ≈ -γ̂V̂).
    return -EULER_GAMMA - lx, 0.0, (_G1_CONST / lx + EULER_GAMMA) / lx + 0.5, 2.0 * math.log(-lx)


@jit(nogil=True)
def _slf_kernel(x, lx):
    n = x.shape[0]
    m_e = np.empty(n)
    s_e = np.empty(n)
    m_k = np.empty(n)
    s_k = np.empty(n)
    for i in range(n):
        m_e[i], s_e[i], m_k[i], s_k[i] = scaled_log_scalar(x[i], lx[i])
    return m_e, s_e, m_k, s_k


def _evaluate(x: ArrayLike, *names: str):
    """The functions *names* (keys of _COLUMNS) at x, checked, in x's shape."""
    arr = as_real_array(x, "x", lo=0.0, reason=" (E1 and G1 are real only there)")
    flat = np.ascontiguousarray(arr, dtype=np.float64).ravel()
    which = np.array([_COLUMNS[n] for n in names], dtype=np.int64)
    out = np.empty((which.size, flat.size))
    _core_kernel(flat, which, out)
    if arr.ndim == 0:
        res = tuple(float(o[0]) for o in out)
    else:
        res = tuple(o.reshape(arr.shape) for o in out)
    return res if len(res) > 1 else res[0]


_ARGUMENT = """
    Parameters
    ----------
    x : float or array_like
        Argument, dimensionless, ``x >= 0``.

    Returns
    -------
    """


def _public(name: str, summary: str, returns: str):
    """A public function of x computing column *name*, with its numpydoc docstring."""
    def fn(x: ArrayLike):
        return _evaluate(x, name)

    fn.__name__ = fn.__qualname__ = name
    fn.__module__ = __name__
    fn.__doc__ = f"{summary}\n{_ARGUMENT}{returns}\n    "
    return fn


e1 = _public("e1", "Exponential integral :math:`E_1(x)` (the paper's Eq 30).", """float or ndarray
        :math:`E_1(x)`; ``inf`` at ``x = 0``, 0 at ``x = inf`` (and wherever
        it underflows, beyond x ≈ 740).""")
g1 = _public("g1", ":math:`G_1(x) = \\int_x^\\infty e^{-y} \\ln y / y\\,dy` (the paper's Eq 33).",
             """float or ndarray
        :math:`G_1(x)`; ``-inf`` at ``x = 0`` (it falls like -ln²x/2), 0 at
        ``x = inf``. One real zero, :data:`G1_ZERO`; negative below it.""")
e1_scaled = _public("e1_scaled",
                    "Scaled exponential integral :math:`e^x E_1(x)`, finite for all x > 0.",
                    """float or ndarray
        :math:`e^x E_1(x)` (≈ 1/x for large x); ``inf`` at 0, 0 at ``inf``.""")
g1_scaled = _public("g1_scaled", "Scaled integral :math:`e^x G_1(x)`, finite for all x > 0.",
                    """float or ndarray
        :math:`e^x G_1(x)` (≈ ln x / x for large x); ``-inf`` at 0, 0 at
        ``inf``.""")
k_scaled = _public("k_scaled", """Cancellation-free :math:`K(x) = e^x [G_1(x) - \\ln x\\,E_1(x)]`.

    Equal to :math:`\\int_0^\\infty e^{-s}\\ln(1+s/x)/(x+s)\\,ds`, positive,
    ≈ 1/x² for large x. It is the combination in which G1 enters the steady
    stress (docs/model.md §5, "Special functions").""", """float or ndarray
        :math:`K(x)`; ``inf`` at 0, 0 at ``inf``.""")


def e1_g1(x: ArrayLike):
    return _evaluate(x, "e1", "g1")


e1_g1.__doc__ = f"""Both :math:`E_1(x)` and :math:`G_1(x)` from one evaluation.
{_ARGUMENT}(e1, g1) : tuple of float or ndarray
        See :func:`e1` and :func:`g1`.
    """


def scaled_log_form(x: NDArray[np.float64], logx: NDArray[np.float64]):
    """:math:`e^xE_1(x)` and :math:`K(x)` as mantissa and log-scale pairs.

    For use inside the steady-state formulas, where arguments run from
    below the smallest double to beyond the largest: returns
    ``(m_e, s_e, m_k, s_k)`` with ``e^x E1(x) = m_e·exp(s_e)`` and
    ``K(x) = m_k·exp(s_k)``. For ``x > 1``, ``m_e = x e^x E1(x)`` and
    ``m_k = x² K(x)`` (both → 1 as x → ∞) with ``s_e = -ln x``,
    ``s_k = -2 ln x``; for ``x <= 1`` the scales are 0, except for
    ``x <= 1e-300`` (subnormal or underflowed to 0), evaluated from ln x
    alone: there ``m_k = K/ln²x``, ``s_k = 2 ln(-ln x)``
    (K ≈ ln²x/2 would overflow once -ln x > 1.3e154). *logx* must be
    ``ln x`` computed independently of *x* (so it stays finite where *x*
    has underflowed to 0 or overflowed to inf). 1-D arrays of equal shape;
    no input checks (private to the package).
    """
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    logx = np.ascontiguousarray(logx, dtype=np.float64).ravel()
    return _slf_kernel(x, logx)
