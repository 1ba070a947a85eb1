"""Shared pieces of the steady law: argument checks, the rest integrals, ln(e^x - 1).

``log_expm1`` is the package's one ln(e^x - 1) (compiled; a scalar for the
kernels and :func:`log_expm1_array` for arrays); every other module of
:mod:`softbond.steady` uses it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real_array
from .._numba import jit
from ..errors import ParameterError
from ..inputs.params import StrongBondParams

_METHODS = ("closed", "general", "quadrature")


def _check_velocity(V_hat: ArrayLike, name: str = "V_hat") -> NDArray[np.float64]:
    return as_real_array(V_hat, name, "dimensionless sliding velocity", lo=0.0, finite=True)


def first_nonfinite(x: NDArray[np.float64], v: NDArray[np.float64]) -> float | None:
    """The first velocity V̂ (of *v*) where *x* is not a finite double, or None."""
    bad = ~np.isfinite(x)
    return float(np.asarray(v)[bad].flat[0]) if np.any(bad) else None


def _check_finite(sigma: NDArray[np.float64], v: NDArray[np.float64],
                  p: StrongBondParams) -> NDArray[np.float64]:
    """σ̂0 as computed, or ParameterError where it is not a finite double.

    σ̂0 ≈ V̂γ̂²/(2(1 + γ̂)) at the fastest slides, so with a large γ̂ the true
    value itself exceeds the largest double before V̂ does; say so rather
    than return inf or NaN.
    """
    vb = first_nonfinite(sigma, v)
    if vb is not None:
        raise ParameterError(
            f"the steady stress at V_hat = {vb:.6g} (gamma_hat = {p.gamma_hat:g}) exceeds the "
            "largest double (1.8e308); velocities up to 1e300 are supported with "
            "gamma_hat <= 5 (see the table of tested ranges in docs/tour.md)"
        )
    return sigma


def _ln_us_over_beta(p: StrongBondParams) -> float:
    """ln(u_s/β) = ln(u_s τ_ws λ_ws), from logarithms (the ratio may underflow)."""
    return p.log_strong_rest_rate + math.log(p.lambda_ws)


@jit(nogil=True)
def log_expm1(x: float) -> float:
    """ln(e^x - 1) for one x, without overflow; -inf at x <= 0."""
    if x > 30.0:
        return x + math.log1p(-math.exp(-x))
    if x <= 0.0:
        return -math.inf
    return math.log(math.expm1(x))


@jit(nogil=True)
def _log_expm1_kernel(x, out):
    for i in range(x.shape[0]):
        out[i] = log_expm1(x[i])


def log_expm1_array(x: ArrayLike) -> NDArray[np.float64]:
    """:func:`log_expm1` elementwise, any shape (-inf where x <= 0)."""
    arr = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty(arr.shape)
    _log_expm1_kernel(arr.reshape(-1), out.reshape(-1))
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
    below t_wsw and e^{-k1 t_wsw - k2(â - t_wsw)} above it. Each rate divides
    once at a time (Ĵ_s = g_w(t_wsw)(t_wsw + 1/k2)/k2, never 1/k2²), so a rate
    up to the largest double gives finite integrals.

    Raises
    ------
    ParameterError
        If a rest rupture rate is so small that the bond numbers at rest
        exceed the largest double.
    """
    k1 = params.weak_rest_rate
    k2 = params.strong_rest_rate
    t = params.t_wsw
    try:
        if math.isinf(t):
            out = (1.0 / k1, 0.0, 1.0 / k1 / k1, 0.0)
        else:
            gw = math.exp(-k1 * t)
            i_w = -math.expm1(-k1 * t) / k1
            # ∫0^t â e^{-k1 â} dâ = [1 - e^{-k1 t}(1 + k1 t)]/k1², without cancellation
            j_w = _one_minus_exp_poly(k1 * t) / k1 / k1
            if gw == 0.0:  # no bond lives to turn strong
                i_s = j_s = 0.0
            else:
                i_s = gw / k2
                j_s = gw * (t + 1.0 / k2) / k2
            out = (i_w, i_s, j_w, j_s)
    except ZeroDivisionError:  # a rest rate that underflowed to 0
        out = (math.inf,) * 4
    check_rest_integrals(out, k1, k2, ", and the relaxation's decay constant c,")
    return out


def check_rest_integrals(out: tuple[float, ...], k1: float, k2: float, also: str = "") -> None:
    """ParameterError unless the rest integrals *out* are finite: bonds whose
    rest rupture rates (u_w = *k1*, u_s τ_ws = *k2*, per τ_w) are too small
    to count in doubles; *also* names what else overflows."""
    if not all(math.isfinite(q) for q in out):
        raise ParameterError(
            f"bonds at rest practically never rupture with these parameters (rest rupture "
            f"rates u_w = {k1:.3g} and u_s tau_ws = {k2:.3g} per tau_w): the bond numbers "
            f"at V_hat = 0{also} exceed the largest double")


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
