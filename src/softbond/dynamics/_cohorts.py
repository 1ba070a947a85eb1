"""Compiled kernels of the cohort solver (:mod:`softbond.dynamics`).

The cohorts live in the rows of one array ``C`` (see the ``TB`` ... ``E``
row indices): birth time ``tb``, base position at birth ``xi``, bonds ``m``
(fraction of N0), birth-cell width ``w`` (τ_w), its stretch span ``dxi``,
and ``E = c e^{Δ/λ}``, the cohort's rupture-rate prefactor at the current
stretch Δ (c = u_w, λ = 1 while weak; c = u_s τ_ws, λ = λ_ws once strong;
``strong`` says which), kept up to date by one multiplication per step.
One time step from t to t + h advances every cohort along its characteristic
with the rupture hazard integrated exactly over the step, given a base
position that moves linearly across the step (the chord
x̂_b(t+τ) = x + D τ/h). The base displacement D over the step solves the
force balance

    R(D) = κ (X̂_p(t+h) - x - D) - Σ m_i e^{-H_i(D)} (x + D - ξ_i) = 0

by safeguarded Newton iteration. Everything here is dimensionless (time in
τ_w, stretch in k_BT/(λ_w M), densities in N0).

Hazard of one cohort over [τ_a, τ_b] inside the step, weak branch
(λ = 1, prefactor u_w) or strong branch (λ = λ_ws, prefactor u_s τ_ws),
with v = D/h the base velocity and Δ(τ_a) the stretch at τ_a::

    H = c ∫ exp[(Δ(τ_a) + v(τ - τ_a) - γ̂ v)/λ] dτ
      = c exp[(Δ(τ_a) - γ̂ v)/λ] w φ1(v w/λ),   w = τ_b - τ_a,

with φ1(y) = (e^y - 1)/y, and d ln φ1/dy = ψ(y) = 1/(1 - e^{-y}) - 1/y.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import jit

#: ln H above which a cohort is taken as fully ruptured over the step.
_LN_H_CAP = 700.0

TB, XI, M, W, DXI, E = range(6)
#: rows of the newborn work array
ALPHA, BETA, THETA, HNEW, DHNEW, FNEW, DFNEW = range(7)
#: rows of the newborn work array (see :func:`newborn_balance`)
NB_ROWS = 7

STATUS_OK = 0
STATUS_NO_CONVERGENCE = 1
STATUS_NOT_FINITE = 2


@jit(fastmath=False)
def _ln_phi1(y):
    """ln((e^y - 1)/y), exact at 0, without overflow."""
    if y == 0.0:
        return 0.0
    if y > 700.0:
        return y - math.log(y)
    if abs(y) < 1e-8:
        return 0.5 * y
    return math.log(math.expm1(y) / y)


@jit(fastmath=False)
def _psi(y):
    """d ln φ1 / dy = 1/(1 - e^{-y}) - 1/y (1/2 at 0)."""
    if abs(y) < 1e-4:
        return 0.5 + y / 12.0
    return 1.0 / (-math.expm1(-y)) - 1.0 / y


@jit(fastmath=False)
def _hazard(a_s, delta_s, tau_s, h, v, t_wsw, ln_cw, ln_cs, inv_lam, g):
    """Rupture hazard H of a cohort over [τ_s, h] and dH/dv.

    The cohort has age ``a_s`` and stretch ``delta_s`` at τ_s; it is weak
    until its age reaches ``t_wsw``, strong after (Eq 6).
    """
    H = 0.0
    dH = 0.0
    tau_sw = tau_s + (t_wsw - a_s)  # when the cohort turns strong
    if tau_sw > tau_s:  # weak part on [τ_s, min(h, τ_sw)]
        tb = h if tau_sw > h else tau_sw
        w = tb - tau_s
        if w > 0.0:
            y = v * w
            lnH = ln_cw + (delta_s - g * v) + math.log(w) + _ln_phi1(y)
            Hw = math.exp(lnH if lnH < _LN_H_CAP else _LN_H_CAP)
            H += Hw
            dH += Hw * (-g + w * _psi(y))
    ta = tau_s if tau_sw < tau_s else tau_sw
    if ta < h:  # strong part on [max(τ_s, τ_sw), h]
        w = h - ta
        da = ta - tau_s
        y = inv_lam * v * w
        lnH = ln_cs + inv_lam * (delta_s + v * da - g * v) + math.log(w) + _ln_phi1(y)
        Hs = math.exp(lnH if lnH < _LN_H_CAP else _LN_H_CAP)
        H += Hs
        dH += Hs * inv_lam * (da - g + w * _psi(y))
    return H, dH


@jit(fastmath=False)
def _birth_weights(h, nsub, alpha, beta, theta):
    """Sub-cell midpoints θ_k and the exponential birth-rate interpolation.

    Over the step the birth rate b = 1 - N is taken as
    b(τ) = α(τ) b(t) + β(τ) b(t+h) with β = (1 - e^{-τ})/(1 - e^{-h}),
    α = 1 - β: exact when the total rupture rate is constant over the step,
    linear interpolation to O(h) as h → 0, and never negative.
    """
    den = -math.expm1(-h)
    for k in range(nsub):
        th = (k + 0.5) / nsub
        theta[k] = th
        b = -math.expm1(-th * h) / den
        beta[k] = b
        alpha[k] = 1.0 - b


@jit(fastmath=False)
def rate_prefactor(strong, stretch, ln_cw, ln_cs, inv_lam):
    """E = c e^{Δ/λ} of a weak (``strong`` False) or strong cohort, capped."""
    lnE = ln_cs + inv_lam * stretch if strong else ln_cw + stretch
    return math.exp(lnE if lnE < _LN_H_CAP else _LN_H_CAP)


@jit(fastmath=False)
def _prepare(nc, C, strong, kind, t, x, h, t_wsw, ln_cw, ln_cs, inv_lam):
    """Classify the old cohorts for this step: ``kind`` 0 weak over the
    whole step, 1 strong, 2 turns strong inside it (general formula).
    Cohorts that have just reached t_wsw get their strong prefactor."""
    for i in range(nc):
        a = t - C[TB, i]
        if a >= t_wsw:
            kind[i] = 1
            if not strong[i]:
                strong[i] = True
                C[E, i] = rate_prefactor(True, x - C[XI, i], ln_cw, ln_cs, inv_lam)
        elif a + h <= t_wsw:
            kind[i] = 0
        else:
            kind[i] = 2


@jit(fastmath=False)
def _evaluate(D, nc, C, kind, mnew, nb, t, x, Xp_new, h, nsub, N_old, kappa,
              t_wsw, ln_cw, ln_cs, inv_lam, g):
    """Residual R(D) of the force balance, its derivative dR/dD (exact) and
    N(t+h). Writes the survivors of the old cohorts into ``mnew`` and the
    hazards of the newborn sub-cohorts (and dH/dD) into ``nb``."""
    v = D / h
    x_new = x + D
    # whole-step hazards are E times F = e^{-γ̂v/λ} h φ1(v h/λ)
    yw = v * h
    lnFw = -g * v + math.log(h) + _ln_phi1(yw)
    Fw = math.exp(lnFw if lnFw < _LN_H_CAP else _LN_H_CAP)
    dFw = -g + h * _psi(yw)  # d ln Fw / dv
    ys = inv_lam * v * h
    lnFs = inv_lam * (-g * v) + math.log(h) + _ln_phi1(ys)
    Fs = math.exp(lnFs if lnFs < _LN_H_CAP else _LN_H_CAP)
    dFs = inv_lam * (-g + h * _psi(ys))
    S = 0.0
    dS = 0.0
    sig = 0.0
    dsig = 0.0
    for i in range(nc):
        ki = kind[i]
        if ki == 0:
            Hi = C[E, i] * Fw
            dHi = Hi * dFw
        elif ki == 1:
            Hi = C[E, i] * Fs
            dHi = Hi * dFs
        else:
            Hi, dHi = _hazard(t - C[TB, i], x - C[XI, i], 0.0, h, v, t_wsw, ln_cw, ln_cs,
                              inv_lam, g)
        mi = C[M, i] * math.exp(-Hi)
        mnew[i] = mi
        if mi > 0.0:
            st = x_new - C[XI, i]
            q = mi * dHi / h  # -d(m e^{-H})/dD
            S += mi
            dS -= q
            sig += mi * st
            dsig += mi - st * q
    for k in range(nsub):
        Hk, dHk = _hazard(0.0, 0.0, nb[THETA, k] * h, h, v, t_wsw, ln_cw, ln_cs, inv_lam, g)
        nb[HNEW, k] = Hk
        nb[DHNEW, k] = dHk / h
        nb[FNEW, k] = D * (1.0 - nb[THETA, k])  # a Hookean chain's force is its stretch
        nb[DFNEW, k] = 1.0 - nb[THETA, k]
    N_new, sig_new, dsig_new = newborn_balance(nb, nsub, h, N_old, S, dS)
    sig += sig_new
    dsig += dsig_new
    R = kappa * (Xp_new - x_new) - sig
    dR = -kappa - dsig
    return R, dR, N_new, sig


@jit(fastmath=False)
def newborn_balance(nb, nsub, h, N_old, S, dS):
    """N(t+h) and the newborn sub-cohorts' stress and its D-derivative, from
    the survivors' bonds S (and dS/dD) and, per newborn k, its hazard
    ``nb[HNEW, k]`` (and d/dD ``nb[DHNEW, k]``) and its force at the step's end
    ``nb[FNEW, k]`` (and d/dD ``nb[DFNEW, k]``), which the kernel of each force
    law sets. Births at rate 1 - N are weighted by ALPHA (start) and BETA (end),
    so N(t+h) solves a linear equation.

    Returns
    -------
    (N_new, sigma_newborn, dsigma_newborn/dD)
    """
    wk = h / nsub
    A = 0.0
    B = 0.0
    dA = 0.0
    dB = 0.0
    for k in range(nsub):
        ek = math.exp(-nb[HNEW, k])
        if ek > 0.0:
            A += wk * ek * nb[ALPHA, k]
            B += wk * ek * nb[BETA, k]
            dA -= wk * ek * nb[ALPHA, k] * nb[DHNEW, k]
            dB -= wk * ek * nb[BETA, k] * nb[DHNEW, k]
    b_old = 1.0 - N_old
    N_new = (S + A * b_old + B) / (1.0 + B)
    b_new = 1.0 - N_new
    dN = (dS + dA * b_old + dB * b_new) / (1.0 + B)
    sig = 0.0
    dsig = 0.0
    for k in range(nsub):
        ek = math.exp(-nb[HNEW, k])
        if ek > 0.0:
            bk = wk * (nb[ALPHA, k] * b_old + nb[BETA, k] * b_new)
            fk = nb[FNEW, k]
            sig += bk * ek * fk
            dsig += (-wk * nb[BETA, k] * dN * fk + bk * nb[DFNEW, k]
                     - bk * fk * nb[DHNEW, k]) * ek
    return N_new, sig, dsig


@jit(fastmath=False)
def solve_step(D0, nc, C, strong, kind, mnew, nb, t, x, Xp_new, h, nsub, N_old, kappa,
               t_wsw, ln_cw, ln_cs, inv_lam, g):
    """Solve the force balance for the base displacement D over one step.

    Newton iteration (exact derivative) from the guess ``D0``, safeguarded
    (:func:`newton_next`, :func:`newton_done`).

    Returns
    -------
    (D, N_new, sigma, status, iterations)
    """
    _birth_weights(h, nsub, nb[ALPHA], nb[BETA], nb[THETA])
    _prepare(nc, C, strong, kind, t, x, h, t_wsw, ln_cw, ln_cs, inv_lam)
    lo = -np.inf
    hi = np.inf
    width = np.inf
    stalled = 0
    step = np.inf
    D = D0
    R, dR, N_new, sig = _evaluate(D, nc, C, kind, mnew, nb, t, x, Xp_new, h, nsub, N_old,
                                  kappa, t_wsw, ln_cw, ln_cs, inv_lam, g)
    for it in range(80):
        if not (math.isfinite(R) and math.isfinite(dR)):
            return D, N_new, sig, STATUS_NOT_FINITE, it
        D_new, lo, hi, width, stalled, scale, exact = newton_next(D, R, dR, sig, lo, hi, it,
                                                                  width, stalled, step)
        if exact:
            return D, N_new, sig, STATUS_OK, it
        step = D_new - D
        D = D_new
        R, dR, N_new, sig = _evaluate(D, nc, C, kind, mnew, nb, t, x, Xp_new, h, nsub, N_old,
                                      kappa, t_wsw, ln_cw, ln_cs, inv_lam, g)
        status = newton_done(step, scale, R, N_new, lo, hi, kappa, Xp_new, x, D)
        if status >= 0:
            return D, N_new, sig, status, it + 1
    return D, N_new, sig, STATUS_NO_CONVERGENCE, 80


@jit(fastmath=False)
def newton_next(D, R, dR, sig, lo, hi, it, width, stalled, prev_step):
    """The safeguarded Newton iteration of the force balance R(D) = 0 (R falls
    with D): the bracket [lo, hi] updated with (D, R), and the next D. A step
    that leaves the bracket is replaced by bisection, or by expansion while one
    side is still open; bisection also when Newton shrinks the bracket by less
    than half in two iterations, and D = 0 (no motion) when no bracket has been
    found and the steps stop shrinking (a sawtooth R, from cohorts that break at
    x̂_max, can walk Newton away for ever).

    Returns
    -------
    (D_new, lo, hi, width, stalled, scale, exact): *exact* True when R == 0.
    """
    if R > 0.0:
        lo = D
    elif R < 0.0:
        hi = D
    else:
        return D, lo, hi, width, stalled, 0.0, True
    scale = abs(D) + abs(sig) / (abs(dR) + 1e-300) + 1e-300
    D_new = D - R / dR if dR < 0.0 else np.nan
    bracketed = math.isfinite(lo) and math.isfinite(hi)
    if bracketed and hi - lo > 0.5 * width:
        stalled += 1
    else:
        stalled = 0
    if bracketed:
        width = hi - lo
    if not bracketed and it >= 2 and lo < 0.0 < hi and abs(D_new - D) > 0.5 * abs(prev_step):
        D_new = 0.0
    elif stalled >= 2:
        D_new = 0.5 * (lo + hi)
        stalled = 0
    if not (D_new > lo and D_new < hi):  # also catches NaN
        if math.isfinite(lo) and math.isfinite(hi):
            D_new = 0.5 * (lo + hi)
        elif math.isfinite(lo):
            D_new = lo + max(2.0 * abs(lo), 1e-3 * (1.0 + scale))
        else:
            D_new = hi - max(2.0 * abs(hi), 1e-3 * (1.0 + scale))
    return D_new, lo, hi, width, stalled, scale, False


@jit(fastmath=False)
def newton_done(step, scale, R, N_new, lo, hi, kappa, Xp_new, x, D):
    """-1 while the iteration goes on, else its status: the derivative is exact,
    so convergence is quadratic (once the correction is 1e-7 of the scale, D
    carries ~1e-14 of it); below the rounding floor of R itself (block and bond
    terms carry the positions, ~eps |x| each) no further step can mean
    anything; or the bracket has shrunk to rounding."""
    bracketed = math.isfinite(lo) and math.isfinite(hi)
    noise = 4.5e-16 * (kappa + 1.0) * (abs(Xp_new) + abs(x) + abs(D) + 1.0)
    if abs(step) <= 1e-7 * scale or abs(R) <= noise or (
            bracketed and hi - lo <= 4e-16 * (abs(lo) + abs(hi))):
        if not (math.isfinite(R) and math.isfinite(N_new)):
            return STATUS_NOT_FINITE
        return STATUS_OK
    return -1


@jit(fastmath=False)
def strong_share(a, w, t_wsw):
    """Share of a cohort's bonds counted strong: the part of its birth cell
    [a - w/2, a + w/2] (ages) beyond t_wsw, so N_s is a second-order
    quadrature of ∫_{t_wsw}^∞ n dâ."""
    if w <= 0.0:
        return 1.0 if a >= t_wsw else 0.0
    f = (a + 0.5 * w - t_wsw) / w
    if f <= 0.0:
        return 0.0
    if f >= 1.0:
        return 1.0
    return f


@jit(fastmath=False)
def commit_step(nc, C, strong, kind, mnew, nb, t, x, D, h, nsub, N_old, N_new, prune_tol,
                t_wsw, ln_cw, ln_cs, inv_lam):
    """Apply a solved step in place: decay the old cohorts (``mnew``), append
    the newborn ones, prune cohorts below ``prune_tol`` (counted as
    ruptured). ``C`` must have room for ``nc + nsub`` cohorts.

    Returns
    -------
    (nc_new, births, ruptured, pruned, N, N_s, sigma)
    """
    x_new = x + D
    t_new = t + h
    fw = math.exp(D)
    fs = math.exp(inv_lam * D)
    ruptured = 0.0
    for i in range(nc):
        mi = C[M, i]
        mn = mnew[i]
        ruptured += mi - mn
        C[M, i] = mn
        ki = kind[i]
        if ki == 0:
            C[E, i] *= fw
        elif ki == 1:
            C[E, i] *= fs
        else:
            strong[i] = t_new - C[TB, i] >= t_wsw
            C[E, i] = rate_prefactor(strong[i], x_new - C[XI, i], ln_cw, ln_cs, inv_lam)
    births, born_ruptured = append_newborn(nc, C, strong, nb, t, x, D, h, nsub, N_old, N_new,
                                           t_wsw)
    for k in range(nsub):
        j = nc + k
        C[E, j] = rate_prefactor(strong[j], D * (1.0 - nb[THETA, k]), ln_cw, ln_cs, inv_lam)
    j, pruned, N, Ns = compact(nc + nsub, C, strong, prune_tol, t_new, t_wsw)
    sig = 0.0
    for i in range(j):
        sig += C[M, i] * (x_new - C[XI, i])
    return j, births, ruptured + born_ruptured + pruned, pruned, N, Ns, sig


@jit(fastmath=False)
def append_newborn(nc, C, strong, nb, t, x, D, h, nsub, N_old, N_new, t_wsw):
    """Append the step's *nsub* newborn sub-cohorts after the *nc* old ones (all
    but their rate prefactor E, which depends on the force law), from the birth
    weights and hazards in *nb*. Returns (births, ruptured within the step)."""
    wk = h / nsub
    births = 0.0
    ruptured = 0.0
    b_old = 1.0 - N_old
    b_new = 1.0 - N_new
    for k in range(nsub):
        th = nb[THETA, k]
        bk = wk * (nb[ALPHA, k] * b_old + nb[BETA, k] * b_new)
        mk = bk * math.exp(-nb[HNEW, k])
        births += bk
        ruptured += bk - mk
        j = nc + k
        C[TB, j] = t + th * h
        C[XI, j] = x + D * th
        C[M, j] = mk
        C[W, j] = wk
        C[DXI, j] = abs(D) / nsub
        strong[j] = (1.0 - th) * h >= t_wsw
    return births, ruptured


@jit(fastmath=False)
def compact(n_all, C, strong, prune_tol, t_new, t_wsw):
    """Drop the cohorts below *prune_tol* (moving the rest down in place).
    Returns (count kept, bonds pruned, N, N_s)."""
    j = 0
    pruned = 0.0
    N = 0.0
    Ns = 0.0
    for i in range(n_all):
        mi = C[M, i]
        if mi < prune_tol:
            pruned += mi
            continue
        if j != i:
            for r in range(6):
                C[r, j] = C[r, i]
            strong[j] = strong[i]
        N += mi
        Ns += mi * strong_share(t_new - C[TB, j], C[W, j], t_wsw)
        j += 1
    return j, pruned, N, Ns


@jit(fastmath=False)
def merge_cohorts(nc, C, strong, x, t, t_wsw, dt, max_w_weak, ln_cw, ln_cs, inv_lam):
    """Merge neighbouring cohorts where one coarser cell does as well.

    Two neighbours (same kind of bond, both weak or both strong) merge when
    the joint cell keeps the midpoint rule's relative error within that of
    a fresh cell, W²G²/24 <= dt²/24 with G the log-density gradient between
    them (|ln(n_i/n_j)| <= dt/2), and the joint stretch span stays <= dt.
    The merged cohort takes the mass-weighted birth time and birth
    position, so bonds and stress are conserved exactly. Weak cohorts, which
    still have the switch to strong ahead of them, merge only while the
    joint cell is at most ``max_w_weak`` wide. Returns the new count.
    """
    if nc < 2:
        return nc
    half = 0.5 * dt
    j = 0
    i = 1
    while i < nc:
        ok = (strong[i] == strong[j]) and ((t - C[TB, j] >= t_wsw) == (t - C[TB, i] >= t_wsw))
        if ok and not strong[j] and C[W, j] + C[W, i] > max_w_weak:
            ok = False
        if ok and C[DXI, j] + C[DXI, i] <= dt:
            mj = C[M, j]
            mi = C[M, i]
            if mj > 0.0 and mi > 0.0:
                lr = math.log((mj / C[W, j]) / (mi / C[W, i]))
                ok = abs(lr) <= half
            else:
                ok = False
        else:
            ok = False
        if ok:
            mt = mj + mi
            C[TB, j] = (mj * C[TB, j] + mi * C[TB, i]) / mt
            C[XI, j] = (mj * C[XI, j] + mi * C[XI, i]) / mt
            C[M, j] = mt
            C[W, j] += C[W, i]
            C[DXI, j] += C[DXI, i]
            C[E, j] = rate_prefactor(strong[j], x - C[XI, j], ln_cw, ln_cs, inv_lam)
        else:
            j += 1
            if j != i:
                for r in range(6):
                    C[r, j] = C[r, i]
                strong[j] = strong[i]
        i += 1
    return j + 1
