"""Linear stability of steady sliding: κ_c(V̂) and ω_c for 200 velocities (issue 26).

Target: κ_c for 200 velocities within 2 s. The reference is the same answer the
naive way, through the public pieces: per velocity, a steady population, a
scan of Re Z(iω) and scipy's brentq on the first sign change (one ω per call).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

import softbond as sb
from softbond.linear_stability import hookean_sharp_population, stress_response

from run import Case

BASE0 = sb.StrongBondParams(gamma_hat=0.0)
FOLD = sb.StrongBondParams(u_ws=1 / 0.3)
V = np.logspace(-1.0, 2.0, 200)


def _naive(p):
    out = np.zeros(V.size)
    state = sb.steady_state(V, p)
    abar = state.sigma_hat / (V * state.bonds)
    for i, (v, a) in enumerate(zip(V, abar, strict=True)):
        pop = hookean_sharp_population(v, p, omega_max=10.0 / a)
        w = np.logspace(-3, 1, 13) / a
        fr = stress_response(1j * w, pop).real
        j = np.nonzero(np.sign(fr[1:]) != np.sign(fr[:-1]))[0]
        if j.size:
            wc = brentq(lambda x, pop=pop: stress_response(1j * x, pop).real,
                        w[j[0]], w[j[0] + 1], xtol=1e-14, rtol=1e-12)
            out[i] = wc * stress_response(1j * wc, pop).imag
    return out


def _info(p):
    r = sb.stability(V, p)
    ref = _naive(p)
    err = float(np.max(np.abs(r.kappa_c - ref)) / np.max(r.kappa_c))
    return f"{int(np.count_nonzero(r.kappa_c))} unstable velocities; max |kappa_c - naive| = " \
           f"{err:.1e} max kappa_c"


CASES = [
    Case("stability, 200 velocities, base set gamma = 0", lambda: sb.stability(V, BASE0),
         reference=lambda: _naive(BASE0), reference_name="per velocity, scipy brentq",
         repeat=5, reference_repeat=3, note="(target: <= 2 s)", info=lambda: _info(BASE0)),
    Case("stability, 200 velocities, fold set u_s = 0.3", lambda: sb.stability(V, FOLD),
         reference=lambda: _naive(FOLD), reference_name="per velocity, scipy brentq",
         repeat=5, reference_repeat=3, note="(target: <= 2 s)", info=lambda: _info(FOLD)),
]
