"""Special functions and the steady stress."""

from __future__ import annotations

import numpy as np
import scipy.special as sc

import softbond as sb

from run import Case

X = np.logspace(-10, 2.8, 1_000_000)  # scipy's exp(x)*exp1(x) is NaN beyond x ~ 715
V = np.logspace(-8, 5, 10_000)
V_SMALL = np.logspace(-8, 5, 100)
P = sb.preset("base")


def _scipy_pair():
    e = sc.exp1(X)
    return np.exp(X) * e


CASES = [
    Case("e1_scaled, 1e6 points", lambda: sb.e1_scaled(X), reference=_scipy_pair,
         reference_name="scipy exp(x)*exp1(x)", repeat=5),
    Case("e1 + g1 together, 1e6 points", lambda: sb.e1_g1(X), reference=lambda: sc.exp1(X),
         reference_name="scipy exp1 alone", repeat=5),
    Case("steady_stress closed form, 1e4 velocities", lambda: sb.steady_stress(V, P),
         repeat=7),
    Case("steady_stress, 100 velocities", lambda: sb.steady_stress(V_SMALL, P),
         reference=lambda: sb.steady_stress(V_SMALL, P, method="quadrature"),
         reference_name="direct quadrature (scipy.quad)", repeat=3),
]
