"""Time-dependent model: load to steady sliding, stop, relax to κ t̂ = 10.

softbond.simulate (second-order cohort solver, numba, adaptive steps) against
a plain first-order version in numpy: the same cohorts on a fixed step h,
rupture rates from the stretch at the start of the step and the previous
step's velocity, births at the old N, and the force balance then linear in
the new base position.
"""

from __future__ import annotations

import numpy as np

import softbond as sb

from run import Case

P = sb.preset("base")
KAPPA = 1e-3
V0 = 5.0
T_LOAD = 1000.0            # tau_w of sliding at V0 from rest (steady to ~1e-6)
T_RELAX = 10.0 / KAPPA     # tau_w of relaxation: kappa t_hat = 10
PROBE = np.array([0.01, 0.1, 1.0, 3.0])  # relaxation times compared


def _softbond():
    r = sb.simulate([sb.slide(V0, T_LOAD), sb.hold(T_RELAX)], P, kappa=KAPPA, initial="rest")
    _softbond.last = r
    return r


def _probe(t_relax, sigma):
    return np.interp(PROBE + KAPPA * T_LOAD, t_relax, sigma)


def _reference(h: float = 0.05):
    """First-order explicit cohort scheme, fixed step h (numpy)."""
    cw, cs = P.weak_rest_rate, P.strong_rest_rate
    lam, g, tw = P.lambda_ws, P.gamma_hat, P.t_wsw
    n_steps = round((T_LOAD + T_RELAX) / h)
    cap = n_steps + 5000
    tb = np.empty(cap)
    xi = np.empty(cap)
    m = np.empty(cap)
    # rest population at t = 0
    a = (np.arange(int(150 / h)) + 0.5) * h
    lng = -cw * np.minimum(a, tw) - cs * np.maximum(a - tw, 0.0)
    S = h * np.exp(lng).sum()
    m0 = h * np.exp(lng) / (1 + S)
    k = m0.size
    tb[:k], xi[:k], m[:k] = -a[::-1], 0.0, m0[::-1]
    lo, hi = 0, k
    t = x = Xp = V = 0.0
    out_t, out_s = np.empty(n_steps), np.empty(n_steps)
    for i in range(n_steps):
        Vp = V0 if t < T_LOAD - 1e-9 else 0.0
        sl = slice(lo, hi)
        age = t - tb[sl]
        f = (x - xi[sl]) - g * V
        rate = np.where(age >= tw, cs * np.exp(np.minimum(f / lam, 700)),
                        cw * np.exp(np.minimum(f, 700)))
        m[sl] *= np.exp(-rate * h)
        N = m[sl].sum()
        tb[hi], xi[hi], m[hi] = t + 0.5 * h, x, h * (1.0 - N)
        hi += 1
        Xp += Vp * h
        sl = slice(lo, hi)
        ms = m[sl]
        x_new = (KAPPA * Xp + (ms * xi[sl]).sum()) / (KAPPA + ms.sum())
        V = (x_new - x) / h
        x, t = x_new, t + h
        while m[lo] < 1e-17 and lo < hi - 1:
            lo += 1
        out_t[i], out_s[i] = t, KAPPA * (Xp - x)
    _reference.last = (KAPPA * out_t, out_s)
    return out_s


def _info():
    r = _softbond.last
    s = _probe(r.t_relax, r.sigma_hat)
    tr, sr = _reference.last
    d = np.max(np.abs(_probe(tr, sr) / s - 1))
    return (f"[{r.stats['steps']} steps, <= {r.stats['max_cohorts']} cohorts; "
            f"first-order h = 0.05 differs by {d:.1e} (rel.) at kappa t = "
            f"{', '.join(f'{v:g}' for v in PROBE)}]")


CASES = [
    Case("simulate: load, stop, relax to kappa t = 10", _softbond, reference=_reference,
         reference_name="numpy first-order fixed step h = 0.05", repeat=3, info=_info),
]

