"""Direct quadrature of the survival function (``method="quadrature"``): the independent check."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, SoftbondWarning
from ..inputs.params import StrongBondParams
from ._common import _Integrals, _ln_us_over_beta, _log1p_exp, log_expm1

_NORMAL_MIN = np.finfo(float).tiny  # 2.2e-308, the smallest normal double


def _quadrature_integrals(v: NDArray[np.float64], p: StrongBondParams) -> _Integrals:
    """Î and Ĵ by adaptive quadrature of g(â) itself (no E1, G1)."""
    from scipy.integrate import quad

    # the strong bonds' age scale V̂/λ_ws must be a normal double: below it the
    # hazard's rate underflows (to 0 at 5e-324) and the breakpoints divide by it
    tiny = v / p.lambda_ws < _NORMAL_MIN
    if np.any(tiny) or np.any(v < _NORMAL_MIN):
        bad = float(v[tiny | (v < _NORMAL_MIN)][0])
        raise ParameterError(
            f"V_hat = {bad:.6g} is too small for method='quadrature': it needs V_hat >= "
            f"{_NORMAL_MIN * max(p.lambda_ws, 1.0):.3g} (V_hat and V_hat/lambda_ws normal "
            "doubles, >= 2.2e-308); method='closed' covers it")
    out = np.empty((4, v.size))
    rough: list[float] = []
    for i, vi in enumerate(v):
        # scipy's quad says it missed its tolerance in its return value (full_output)
        # rather than by an IntegrationWarning: catching warnings would swap the
        # process-wide filters and is not thread-safe
        *values, missed = _quadrature_one(float(vi), p, quad)
        out[:, i] = values
        if missed:
            rough.append(float(vi))
    if rough:  # scipy's own warning (a foreign one) said once, as the package's
        warnings.warn(f"method='quadrature' did not reach its tolerance at {len(rough)} "
                      f"velocit{'y' if len(rough) == 1 else 'ies'} (first V_hat = "
                      f"{rough[0]:.6g}; scipy's quad: the integrand is too steep there); "
                      "method='closed' is the accurate route", SoftbondWarning, stacklevel=4)
    out[2:] *= v  # V̂·Ĵ
    return _Integrals(*out)


def _quadrature_one(v: float, p: StrongBondParams,
                    quad) -> tuple[float, float, float, float, bool]:
    """Î_w, Î_s, Ĵ_w, Ĵ_s at one V̂, and whether any piece missed quad's tolerance."""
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
        return math.exp(min(ln_z + log_expm1(x), 700.0))

    def h_strong(s: float) -> float:  # s = â - t_wsw >= 0
        x = a * s
        if x == 0.0:
            return 0.0
        return math.exp(min(ln_Y + log_expm1(x), 700.0))

    def age_at_weak(hval: float) -> float:  # z expm1(V â) = h  ->  â = log1p(h/z)/V
        return _log1p_exp(math.log(hval) - ln_z) / v

    def age_at_strong(hval: float) -> float:  # Y expm1(a s) = h
        return _log1p_exp(math.log(hval) - ln_Y) / a

    # breakpoints where the cumulative hazard H reaches these values: below
    # H = 1e-16 the integrand is polynomial to rounding, so no bump is missed
    levels = (1e-16, 1e-12, 1e-9, 1e-6, 1e-3, 0.1, 1.0, 3.0, 8.0, 20.0, 45.0)
    kw = dict(epsabs=0.0, epsrel=1e-13, limit=400)
    missed = [False]

    def segment(hazard, age_at, end: float, age0: float) -> tuple[float, float]:
        """∫_0^end (1, age0 + s) e^{-hazard(s)} ds, split where the hazard reaches *levels*."""
        pts = sorted({0.0, end, *(min(age_at(h), end) for h in levels)})
        i = j = 0.0
        for lo, hi in itertools.pairwise(pts):
            if hi <= lo:
                continue
            ri = quad(lambda s: math.exp(-hazard(s)), lo, hi, full_output=1, **kw)
            rj = quad(lambda s: (age0 + s) * math.exp(-hazard(s)), lo, hi, full_output=1,
                      **kw)
            i += ri[0]
            j += rj[0]
            missed[0] |= len(ri) > 3 or len(rj) > 3  # (a 4th item: quad's complaint)
        return i, j

    # weak segment [0, min(t, end)]
    t_end_w = t if math.isfinite(t) else age_at_weak(80.0)
    i_w, j_w = segment(h_weak, age_at_weak, t_end_w, 0.0)
    if not math.isfinite(t):
        return i_w, 0.0, j_w, 0.0, missed[0]
    ln_gw = -h_weak(t)
    gw = math.exp(ln_gw)
    if gw == 0.0:
        return i_w, 0.0, j_w, 0.0, missed[0]
    # strong segment, s = â - t from 0 to where the strong hazard reaches 80
    s_end = age_at_strong(80.0)
    i_s, j_s = segment(h_strong, age_at_strong, s_end, t)
    return i_w, gw * i_s, j_w, gw * j_s, missed[0]
