"""Standard errors from the Jacobian: covariance, correlations, identifiability flags.

The covariance of the free parameters is (JᵀJ)⁻¹ of the weighted residuals'
Jacobian J in the optimiser's coordinates (by SVD, numerically null
directions dropped), mapped to the parameters' own units; scaled by the
reduced χ² when the data carry no uncertainties (lmfit's ``scale_covar``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .model import SCALES, _scales
from .objective import _Objective


def _jacobian(obj: _Objective, th, lo, hi, h: float = 1e-5) -> NDArray[np.float64]:
    cols = []
    for i in range(th.size):
        e = np.zeros_like(th)
        e[i] = h
        up, dn = th + e, th - e
        if up[i] > hi[i]:
            cols.append((obj(th) - obj(dn)) / h)
        elif dn[i] < lo[i]:
            cols.append((obj(up) - obj(th)) / h)
        else:
            cols.append((obj(up) - obj(dn)) / (2 * h))
    return np.column_stack(cols)


def _gradient(fn: Callable, th, lo, hi, h: float = 1e-5) -> NDArray[np.float64]:
    g = np.zeros(th.size)
    for i in range(th.size):
        e = np.zeros_like(th)
        e[i] = h
        g[i] = (fn(np.minimum(th + e, hi)) - fn(np.maximum(th - e, lo))) / (
            np.minimum(th + e, hi)[i] - np.maximum(th - e, lo)[i])
    return g


def _covariance(J: NDArray[np.float64]) -> tuple[NDArray[np.float64], list[int]]:
    """(JᵀJ)⁻¹ by SVD; the parameters in numerically null directions."""
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    if S.size == 0 or S[0] == 0:
        return np.full((J.shape[1], J.shape[1]), math.nan), list(range(J.shape[1]))
    keep = S > S[0] * 1e-8
    inv = np.where(keep, 1.0 / np.where(keep, S, 1.0) ** 2, 0.0)
    cov = (Vt.T * inv) @ Vt
    singular = sorted({int(i) for k in np.flatnonzero(~keep)
                       for i in np.flatnonzero(np.abs(Vt[k]) > 0.1)})
    return cov, singular



@dataclass(frozen=True)
class JacobianErrors:
    """Jacobian error analysis at the best fit (covariances in external units)."""

    cov_int: NDArray[np.float64]  # internal coordinates, scaled as cov
    covariance: NDArray[np.float64]
    correlation: NDArray[np.float64]
    stderr: dict[str, float]
    flags: dict[str, str]
    values: dict[str, float]  # free, fixed and derived
    derived: tuple[str, ...]


def _flags(obj: _Objective, th, lo, hi, active, singular, corr) -> dict[str, str]:
    space = obj.space
    free = space.names
    k = len(free)
    flags = {free[i]: "singular Jacobian: the data do not determine it" for i in singular}
    for i in range(k):
        if (active[i] != 0 or th[i] - lo[i] < 1e-7 * (1 + abs(lo[i]))
                or hi[i] - th[i] < 1e-7 * (1 + abs(hi[i]))):
            side = space.lower[i] if th[i] - lo[i] < hi[i] - th[i] else space.upper[i]
            flags.setdefault(free[i], f"at its bound {side:g}")
    for i in range(k):
        for j in range(k):
            if i != j and abs(corr[i, j]) > 0.99 and free[i] not in flags:
                flags[free[i]] = f"|correlation| with {free[j]} = {abs(corr[i, j]):.4f} > 0.99"
    return flags


def _correlation(cov: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    for i in range(sd.size):
        corr[i, i] = 1.0 if sd[i] > 0 else math.nan
    return sd, corr


def jacobian_errors(obj: _Objective, th, lo, hi, active, scale: float) -> JacobianErrors:
    """Errors of the free parameters at *th* and of the derived scale.

    *scale* multiplies the covariance (the reduced χ², or 1 for absolute
    uncertainties).
    """
    free = obj.space.names
    cov_int, singular = _covariance(_jacobian(obj, th, lo, hi))
    cov_int = cov_int * scale
    D = obj.space.jac_diag(th)
    with np.errstate(over="ignore", invalid="ignore"):  # (inf: flagged below)
        cov = cov_int * np.outer(D, D)
    sd, corr = _correlation(cov)
    flags = _flags(obj, th, lo, hi, active, singular, corr)
    for i, n in enumerate(free):
        if not math.isfinite(sd[i]):
            flags.setdefault(n, "its standard error is beyond the largest double")
    ok = [n not in flags or flags[n].startswith("|corr") for n in free]
    stderr = {n: float(sd[i]) if ok[i] else math.nan for i, n in enumerate(free)}
    values = obj.values(th)
    derived = []
    for idx, (n, v) in enumerate(zip(SCALES, _scales(values, obj.need_time), strict=True)):
        if n in values or not math.isfinite(v):
            continue
        values[n] = v
        derived.append(n)
        g = _gradient(lambda x, idx=idx: _scales(obj.values(x), obj.need_time)[idx], th, lo, hi)
        with np.errstate(over="ignore", invalid="ignore"):
            var = float(g @ cov_int @ g)
        stderr[n] = math.sqrt(var) if (0 <= var < math.inf and all(ok)) else math.nan
    return JacobianErrors(cov_int, cov, corr, stderr, flags, values, tuple(derived))
