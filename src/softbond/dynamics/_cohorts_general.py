"""Compiled kernels of the cohort solver for a general chain force (FENE, WLC).

The counterpart of :mod:`._cohorts` for ``force_law`` "fene" or "wlc" with a
finite x̂_max (sharp transition). The cohorts and their rows are those of
:mod:`._cohorts`; a cohort with stretch Δ carries the elastic force f̂_e(Δ)
(the law of :func:`softbond.steady._general.force`, extended as an odd
function to compressed chains), which enters the stress σ̂ = Σ m f̂_e(Δ) and the
rupture rates c e^{(f̂_e(Δ) - γ̂V̂)/λ}; ``E = c e^{f̂_e(Δ)/λ}``.

Over a step the base moves linearly (as in :mod:`._cohorts`), so each
cohort's stretch is linear in time, Δ(τ) = Δ0 + vτ. The force along it is
taken as its chord from f̂_e(Δ0) to f̂_e(Δ0 + D), so that the hazard keeps the
closed form of the Hookean kernel with the force's rise in place of the
stretch's,

    H = c exp[(f̂_e(Δ0) - γ̂ v)/λ] h φ1((f̂_e(Δ0 + D) - f̂_e(Δ0))/λ),

exact for a Hookean chain, plus the force's deviation from that chord
(O(f̂_e'' D²)) by 3-point Gauss-Legendre; the integrator keeps that quadrature
at the Hookean kernel's accuracy by limiting the stretch step to
D <= 2.6 (dt/max f̂_e'')^{1/2} over the living cohorts (see
:meth:`~softbond.dynamics.integrator._Integrator.update_stretch_step`).
A cohort that turns strong inside the step takes that rule on each side of
its switch; a newborn sub-cohort on the rest of the step from its birth. The derivative
with respect to D is exact (Newton converges quadratically). A cohort whose
stretch reaches x̂_max (|Δ| >= x̂_max, infinite force) breaks at once: its
bonds are counted as ruptured, so bond conservation stays exact.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import jit
from ..steady._general import force as _force
from ._cohorts import (
    _LN_H_CAP,
    ALPHA,
    BETA,
    DFNEW,
    DHNEW,
    FNEW,
    HNEW,
    STATUS_NO_CONVERGENCE,
    STATUS_NOT_FINITE,
    STATUS_OK,
    TB,
    THETA,
    XI,
    E,
    M,
    W,
    _birth_weights,
    append_newborn,
    compact,
    newborn_balance,
    newton_done,
    newton_next,
)

#: the hazard of a broken cohort (its survival is 0)
_H_BROKEN = math.exp(_LN_H_CAP)


@jit(fastmath=False)
def fe(x, law, xm, table):
    """f̂_e(Δ) and df̂_e/dΔ for any stretch Δ (odd in Δ; ±inf at |Δ| >= x̂_max)."""
    if x >= 0.0:
        return _force(x, law, xm, table)
    f, fp = _force(-x, law, xm, table)
    return -f, fp


@jit(fastmath=False)
def forces(x, law, xm, table, out):
    """out[i] = f̂_e(x[i]) for a 1-D array of stretches."""
    for i in range(x.shape[0]):
        out[i] = fe(x[i], law, xm, table)[0]


@jit(fastmath=False)
def prefactor(strong, f, ln_cw, ln_cs, inv_lam):
    """E = c e^{f̂_e/λ} of a weak (``strong`` False) or strong cohort, capped."""
    lnE = ln_cs + inv_lam * f if strong else ln_cw + f
    return math.exp(lnE if lnE < _LN_H_CAP else _LN_H_CAP)


@jit(fastmath=False)
def _phi_psi(y):
    """φ1(y) = (e^y - 1)/y and ψ(y) = d ln φ1/dy from one expm1 (|y| <= 700)."""
    if abs(y) < 1e-4:
        return 1.0 + y * (0.5 + y / 6.0), 0.5 + y / 12.0
    em = math.expm1(y)
    return em / y, 1.0 + 1.0 / em - 1.0 / y


#: Gauss-Legendre nodes and weights on [0, 1] for the force's deviation from its chord
_GT = np.array([0.5 - 0.5 * math.sqrt(0.6), 0.5, 0.5 + 0.5 * math.sqrt(0.6)])
_GW = np.array([5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0])


@jit(fastmath=False)
def _whole_step(EG, d0, f0, f1, fp1, D, h, lam, g, law, xm, table):
    """Hazard H = EG ∫_0^1 e^{(f̂_e(Δ0 + D s) - f̂_e(Δ0))/λ} ds of a cohort that keeps its
    kind over the whole step, and dH/dv (v = D/h); EG = E h e^{-γ̂v/λ}.

    The integral is the chord's closed form φ1(y), y = (f1 - f0)/λ (exact for a
    Hookean chain), plus the deviation from the chord, ∫ e^{ys}(e^{δ(s)} - 1) ds, by
    3-point Gauss-Legendre (δ vanishes at both ends and is O(f̂_e'' D²))."""
    y = (f1 - f0) / lam
    if y > _LN_H_CAP:
        return _H_BROKEN, 0.0
    ph, ps = _phi_psi(y)
    corr = 0.0
    dcorr = 0.0
    for k in range(3):
        tk = _GT[k]
        fk, fpk = fe(d0 + D * tk, law, xm, table)
        if not abs(fk) < math.inf:
            return _H_BROKEN, 0.0
        ek = math.exp(min((fk - f0) / lam, _LN_H_CAP))
        eyk = math.exp(y * tk)
        corr += _GW[k] * (ek - eyk)
        dcorr += _GW[k] * tk * (ek * fpk - eyk * fp1)
    integral = ph + corr
    H = EG * integral
    # dH/dv = h dH/dD: the rate's -γ̂/λ, and the integral's rise with D
    dH = -H * g / lam + EG * h * (ph * ps * fp1 + dcorr) / lam
    return H, dH


@jit(fastmath=False)
def _segment(a0, d0, f0, f1, fp1, D, h, v, t_wsw, ln_cw, ln_cs, inv_lam, g, law, xm, table):
    """Hazard H and dH/dv of a cohort over a segment of length h in which its
    stretch rises linearly from d0 (force f0) by D = v h (force f1, slope fp1 at
    the end); the cohort has age a0 at the segment's start and turns strong at
    age t_wsw (Eq 6): :func:`_whole_step` on each side of the switch."""
    if not (abs(f1) < math.inf and abs(f0) < math.inf):
        return _H_BROKEN, 0.0
    lam = 1.0 / inv_lam
    tsw = t_wsw - a0  # the switch, from the segment's start
    if tsw >= h:  # weak throughout
        EG = math.exp(min(ln_cw + f0, _LN_H_CAP)) * h * math.exp(max(-g * v, -745.0))
        return _whole_step(EG, d0, f0, f1, fp1, D, h, 1.0, g, law, xm, table)
    if tsw <= 0.0:  # strong throughout
        EG = math.exp(min(ln_cs + inv_lam * f0, _LN_H_CAP)) * h * math.exp(
            max(-inv_lam * g * v, -745.0))
        return _whole_step(EG, d0, f0, f1, fp1, D, h, lam, g, law, xm, table)
    dsw = d0 + v * tsw
    fsw, fpsw = fe(dsw, law, xm, table)
    if not abs(fsw) < math.inf:
        return _H_BROKEN, 0.0
    EGw = math.exp(min(ln_cw + f0, _LN_H_CAP)) * tsw * math.exp(max(-g * v, -745.0))
    Hw, dHw = _whole_step(EGw, d0, f0, fsw, fpsw, v * tsw, tsw, 1.0, g, law, xm, table)
    w = h - tsw
    EGs = math.exp(min(ln_cs + inv_lam * fsw, _LN_H_CAP)) * w * math.exp(
        max(-inv_lam * g * v, -745.0))
    Hs, dHs = _whole_step(EGs, dsw, fsw, f1, fp1, v * w, w, lam, g, law, xm, table)
    # the strong side starts from the stretch at the switch, which moves with v
    # (its force's slope taken as the mean of its ends': a derivative to O(f̂_e''))
    dHs += Hs * tsw * 0.5 * (fpsw + fp1) * inv_lam
    return Hw + Hs, dHw + dHs


@jit(fastmath=False)
def _prepare(nc, C, strong, kind, f0, t, x, h, t_wsw, ln_cw, ln_cs, inv_lam, law, xm, table):
    """As :func:`._cohorts._prepare`, and f0[i] = f̂_e of each cohort at t."""
    for i in range(nc):
        a = t - C[TB, i]
        f = fe(x - C[XI, i], law, xm, table)[0]
        f0[i] = f
        if a >= t_wsw:
            kind[i] = 1
            if not strong[i]:
                strong[i] = True
                C[E, i] = prefactor(True, f, ln_cw, ln_cs, inv_lam)
        elif a + h <= t_wsw:
            kind[i] = 0
        else:
            kind[i] = 2


@jit(fastmath=False)
def _evaluate(D, nc, C, kind, f0, mnew, nb, t, x, Xp_new, h, nsub, N_old, kappa,
              t_wsw, ln_cw, ln_cs, inv_lam, g, law, xm, table):
    """R(D), dR/dD (exact) and N(t+h), as :func:`._cohorts._evaluate`."""
    v = D / h
    x_new = x + D
    Gw = h * math.exp(max(-g * v, -745.0))
    Gs = h * math.exp(max(-inv_lam * g * v, -745.0))
    S = 0.0
    dS = 0.0
    sig = 0.0
    dsig = 0.0
    for i in range(nc):
        f1, fp1 = fe(x_new - C[XI, i], law, xm, table)
        if not abs(f1) < math.inf:  # stretched to x̂_max: the cohort breaks
            mnew[i] = 0.0
            continue
        ki = kind[i]
        if ki == 2:
            Hi, dHi = _segment(t - C[TB, i], x - C[XI, i], f0[i], f1, fp1, D, h, v, t_wsw,
                               ln_cw, ln_cs, inv_lam, g, law, xm, table)
        else:
            lam = 1.0 if ki == 0 else 1.0 / inv_lam
            Hi, dHi = _whole_step(C[E, i] * (Gw if ki == 0 else Gs), x - C[XI, i], f0[i],
                                  f1, fp1, D, h, lam, g, law, xm, table)
        mi = C[M, i] * math.exp(-Hi)
        mnew[i] = mi
        if mi > 0.0:
            q = mi * dHi / h
            S += mi
            dS -= q
            sig += mi * f1
            dsig += mi * fp1 - f1 * q
    for k in range(nsub):
        th = nb[THETA, k]
        fk, fpk = fe(D * (1.0 - th), law, xm, table)
        Hk, dHk = _segment(0.0, 0.0, 0.0, fk, fpk, D * (1.0 - th), (1.0 - th) * h, v, t_wsw,
                           ln_cw, ln_cs, inv_lam, g, law, xm, table)
        nb[HNEW, k] = Hk
        nb[DHNEW, k] = dHk / h
        nb[FNEW, k] = fk
        nb[DFNEW, k] = fpk * (1.0 - th)
    N_new, sig_new, dsig_new = newborn_balance(nb, nsub, h, N_old, S, dS)
    sig += sig_new
    dsig += dsig_new
    R = kappa * (Xp_new - x_new) - sig
    dR = -kappa - dsig
    return R, dR, N_new, sig


@jit(fastmath=False)
def solve_step(D0, nc, C, strong, kind, f0, mnew, nb, t, x, Xp_new, h, nsub, N_old, kappa,
               t_wsw, ln_cw, ln_cs, inv_lam, g, law, xm, table):
    """Solve the force balance for D over one step (as :func:`._cohorts.solve_step`).

    Returns
    -------
    (D, N_new, sigma, status, iterations)
    """
    _birth_weights(h, nsub, nb[ALPHA], nb[BETA], nb[THETA])
    _prepare(nc, C, strong, kind, f0, t, x, h, t_wsw, ln_cw, ln_cs, inv_lam, law, xm, table)
    lo = -np.inf
    hi = np.inf
    width = np.inf
    stalled = 0
    step = np.inf
    D = D0
    R, dR, N_new, sig = _evaluate(D, nc, C, kind, f0, mnew, nb, t, x, Xp_new, h, nsub, N_old,
                                  kappa, t_wsw, ln_cw, ln_cs, inv_lam, g, law, xm, table)
    for it in range(80):
        if not (math.isfinite(R) and math.isfinite(dR)):
            return D, N_new, sig, STATUS_NOT_FINITE, it
        D_new, lo, hi, width, stalled, scale, exact = newton_next(D, R, dR, sig, lo, hi, it,
                                                                  width, stalled, step)
        if exact:
            return D, N_new, sig, STATUS_OK, it
        step = D_new - D
        D = D_new
        R, dR, N_new, sig = _evaluate(D, nc, C, kind, f0, mnew, nb, t, x, Xp_new, h, nsub,
                                      N_old, kappa, t_wsw, ln_cw, ln_cs, inv_lam, g, law, xm,
                                      table)
        status = newton_done(step, scale, R, N_new, lo, hi, kappa, Xp_new, x, D)
        if status >= 0:
            return D, N_new, sig, status, it + 1
    return D, N_new, sig, STATUS_NO_CONVERGENCE, 80


@jit(fastmath=False)
def commit_step(nc, C, strong, kind, mnew, nb, t, x, D, h, nsub, N_old, N_new, prune_tol,
                t_wsw, ln_cw, ln_cs, inv_lam, law, xm, table):
    """Apply a solved step (as :func:`._cohorts.commit_step`); broken cohorts
    (mnew = 0) are pruned and counted as ruptured.

    Returns
    -------
    (nc_new, births, ruptured, pruned, N, N_s, sigma)
    """
    x_new = x + D
    t_new = t + h
    ruptured = 0.0
    for i in range(nc):
        mn = mnew[i]
        ruptured += C[M, i] - mn
        C[M, i] = mn
        if kind[i] == 2:
            strong[i] = t_new - C[TB, i] >= t_wsw
        C[E, i] = prefactor(strong[i], fe(x_new - C[XI, i], law, xm, table)[0], ln_cw, ln_cs,
                            inv_lam)
    births, born_ruptured = append_newborn(nc, C, strong, nb, t, x, D, h, nsub, N_old, N_new,
                                           t_wsw)
    for k in range(nsub):
        j = nc + k
        C[E, j] = prefactor(strong[j], fe(D * (1.0 - nb[THETA, k]), law, xm, table)[0], ln_cw,
                            ln_cs, inv_lam)
    j, pruned, N, Ns = compact(nc + nsub, C, strong, prune_tol, t_new, t_wsw)
    sig = 0.0
    for i in range(j):
        sig += C[M, i] * fe(x_new - C[XI, i], law, xm, table)[0]
    return j, births, ruptured + born_ruptured + pruned, pruned, N, Ns, sig


@jit(fastmath=False)
def refresh_prefactors(nc, C, strong, x, ln_cw, ln_cs, inv_lam, law, xm, table):
    """E of every cohort from its current force (after a merge)."""
    for i in range(nc):
        C[E, i] = prefactor(strong[i], fe(x - C[XI, i], law, xm, table)[0], ln_cw, ln_cs,
                            inv_lam)


@jit(fastmath=False)
def max_curvature(nc, C, x, law, xm, table, floor):
    """Largest |f̂_e''| (a centred difference of f̂_e') over the cohorts, each
    weighted by min(1, (n/floor)^{1/2}) with n = m/w its bond density: it sets the
    force's deviation from its chord over a step, f̂_e'' D²/8, whose effect on
    the stress goes as its square times the cohort's bonds."""
    out = 0.0
    for i in range(nc):
        dens = C[M, i] / C[W, i] if C[W, i] > 0.0 else 0.0
        wgt = 1.0 if dens >= floor else math.sqrt(dens / floor)
        if wgt <= 0.0:
            continue
        d = x - C[XI, i]
        e = 1e-4 * (1.0 + abs(d))
        fa = fe(d - e, law, xm, table)[1]
        fb = fe(d + e, law, xm, table)[1]
        if abs(fa) < math.inf and abs(fb) < math.inf:
            c = wgt * abs(fb - fa) / (2.0 * e)
            if c > out:
                out = c
    return out
