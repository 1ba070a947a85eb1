"""The critical stiffness κ_c(V̂) and onset frequency ω_c of steady sliding.

On the imaginary axis s = iω, χ(iω) = Z(iω) + κ/(iω) = 0 needs
Re Z(iω) = 0 and κ = ω Im Z(iω): the curve W(ω) = iω Z(iω) crosses the
negative real axis at −κ. W(0) = 0 and W(∞) = N/N0 · f̂_e' > 0, so the
argument principle counts the roots of χ with Re s > 0 as the windings of
W around −κ: above the largest crossing κ_c steady sliding is stable, just
below it a pair of complex roots has crossed at ±iω_c (a Hopf onset of
stick-slip with period 2π/ω_c τ_w). Where dσ̂0/dV̂ < 0 (W ≈ iω dσ̂0/dV̂ near
0) a crossing must exist; where dσ̂0/dV̂ > 0 none has been found for the
paper's sets (stable at every κ; ``crossings`` says so per velocity).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import SolverError
from .population import AgePopulation
from .response import _batch, _response

#: ``builder(V_hat, omega_max) -> AgePopulation``: the steady population at V̂ on a
#: grid that resolves frequencies up to omega_max (per τ_w).
PopulationBuilder = Callable[[float, float], AgePopulation]

#: The frequency scan, in units of 1/ā (ā the steady bonds' mean age): the
#: onsets of the paper's sets lie at ω ā = 1e-3 ... 1 (lower near an extremum,
#: where the scan extends down).
SCAN = np.logspace(-3.0, 1.0, 9)
#: Lowest ω ā searched below the scan before giving up.
SCAN_FLOOR = 1e-14
#: Velocities per batch (memory: batch × scan × panels × nodes complex numbers).
BATCH = 16
#: Relative width in ω at which a crossing counts as found.
OMEGA_RTOL = 1e-12


def _take(b: dict, idx: np.ndarray) -> dict:
    return {k: (None if v is None else (v[:, idx] if v.ndim == 4 else v[idx]))
            for k, v in b.items()}


def _zr(b: dict, omega: np.ndarray) -> np.ndarray:
    """Z(iω), one ω per row of the batch *b*."""
    return _response(1j * omega[:, None], b)[:, 0]


def _refine(b: dict, lo: np.ndarray, hi: np.ndarray, f_lo: np.ndarray,
            f_hi: np.ndarray) -> np.ndarray:
    """Roots of Re Z(iω) in [lo, hi] (one bracket per row of *b*), by the
    Illinois variant of regula falsi in ln ω."""
    x0, x1 = np.log(lo), np.log(hi)
    y0, y1 = f_lo.astype(float), f_hi.astype(float)
    for _ in range(200):
        if np.all((np.abs(x1 - x0) < OMEGA_RTOL) | (y1 == 0)):
            return np.exp(x1)
        with np.errstate(invalid="ignore", divide="ignore"):
            x = x1 - y1 * (x1 - x0) / (y1 - y0)
        x = np.where(np.isfinite(x), x, 0.5 * (x0 + x1))
        y = _zr(b, np.exp(x)).real
        cross = np.sign(y) != np.sign(y1)
        x0 = np.where(cross, x1, x0)
        y0 = np.where(cross, y1, 0.5 * y0)
        x1, y1 = x, y
    raise SolverError("the onset frequency (a root of Re Z(i omega)) did not converge "
                      "in 200 regula-falsi steps")


def _below_scan(b: dict, row: int, V: float, omega_lo: float, f_lo: float, slope: float,
                abar: float) -> tuple[float, float, float, float]:
    """A bracket of the crossing below the scan (dσ̂0/dV̂ < 0 near an extremum)."""
    one = _take(b, np.array([row]))
    hi, f_hi = omega_lo, f_lo
    while hi * abar > SCAN_FLOOR:
        lo = hi / 100.0
        f = float(_zr(one, np.array([lo])).real[0])
        if np.sign(f) == np.sign(slope):
            return lo, hi, f, f_hi
        hi, f_hi = lo, f
    raise SolverError(f"no onset frequency above omega = {SCAN_FLOOR / abar:.3g} per tau_w "
                      f"although dsigma0/dV_hat = {slope:.3g} < 0 (at V_hat = {V:.6g})")


def critical_stiffness(V: np.ndarray, builder: PopulationBuilder, abar: np.ndarray,
                       slope: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """κ_c, ω_c (per τ_w; NaN where there is no onset) and the number of
    crossings at each velocity *V* (> 0), given the population *builder*
    (``builder(V_hat, omega_max) -> AgePopulation``), the mean bond ages
    *abar* (τ_w) and the steady slopes dσ̂0/dV̂."""
    kappa = np.zeros(V.size)
    omega = np.full(V.size, np.nan)
    count = np.zeros(V.size, dtype=np.int64)
    for start in range(0, V.size, BATCH):
        sl = slice(start, min(start + BATCH, V.size))
        k, w, c = _critical_batch(V[sl], builder, abar[sl], slope[sl])
        kappa[sl], omega[sl], count[sl] = k, w, c
    return kappa, omega, count


def _critical_batch(V, builder, abar, slope):
    pops = [builder(float(v), SCAN[-1] / a) for v, a in zip(V, abar, strict=True)]
    b = _batch(pops)
    omegas = SCAN[None, :] / abar[:, None]
    Z = _response(1j * omegas, b)
    fr = Z.real
    rows, los, his, flo, fhi = [], [], [], [], []
    for i in range(V.size):
        change = np.nonzero(np.sign(fr[i, 1:]) != np.sign(fr[i, :-1]))[0]
        for j in change:
            rows.append(i)
            los.append(omegas[i, j])
            his.append(omegas[i, j + 1])
            flo.append(fr[i, j])
            fhi.append(fr[i, j + 1])
        if slope[i] < 0 and np.sign(fr[i, 0]) != np.sign(slope[i]):
            lo, hi, fl, fh = _below_scan(b, i, float(V[i]), omegas[i, 0], fr[i, 0],
                                         slope[i], abar[i])
            rows.append(i)
            los.append(lo)
            his.append(hi)
            flo.append(fl)
            fhi.append(fh)
    kappa = np.zeros(V.size)
    omega = np.full(V.size, np.nan)
    count = np.zeros(V.size, dtype=np.int64)
    if not rows:
        return kappa, omega, count
    idx = np.array(rows)
    sub = _take(b, idx)
    w = _refine(sub, np.array(los), np.array(his), np.array(flo), np.array(fhi))
    k = w * _zr(sub, w).imag  # κ = ω Im Z(iω) at Re Z(iω) = 0
    for r, wr, kr in zip(idx, w, k, strict=True):
        if kr > 0 and math.isfinite(kr):  # a crossing of the negative real axis
            count[r] += 1
            if kr > kappa[r]:
                kappa[r], omega[r] = kr, wr
    return kappa, omega, count
