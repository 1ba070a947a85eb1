"""Quasi-steady relaxation: softbond.relax against a generic ODE integrator."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

import softbond as sb

from run import Case

P = sb.preset("base")
TIMES = np.linspace(0.0, 20.0, 500)


def _reference():
    """dV/dt = -V / F'(V) from V0 = 5 with scipy's LSODA at rtol 1e-10 (the
    generic route docs/model.md describes; F' by softbond's steady_stress_slope)."""
    def rhs(_t, y):
        v = np.exp(y[0])
        return [-1.0 / sb.steady_stress_slope(v, P)]  # d ln V/dt = -1/F'(V)

    sol = solve_ivp(rhs, (0.0, 20.0), [np.log(5.0)], method="LSODA", t_eval=TIMES,
                    rtol=1e-10, atol=1e-12)
    return sb.steady_stress(np.exp(sol.y[0]), P)


GRID = np.concatenate([[0.0], np.geomspace(5e-4, 50.0, 999)])


def _reference_quadrature_law():
    """The issue's reference: solve_ivp on d ln V/dt = -1/F'(V) with F from the
    direct-quadrature steady law (F' by a central difference), 1,000 outputs."""
    def slope(v):
        h = 1e-6 * v
        f = sb.steady_stress(np.array([v + h, v - h]), P, method="quadrature")
        return (f[0] - f[1]) / (2 * h)

    sol = solve_ivp(lambda _t, y: [-1.0 / slope(float(np.exp(y[0])))], (0.0, 50.0),
                    [np.log(5.0)], method="LSODA", t_eval=GRID, rtol=1e-8, atol=1e-10)
    return sol.y[0]


def _accuracy() -> str:
    a = sb.relax(5.0, P, times=TIMES).sigma_hat
    b = _reference()
    return f"max rel. difference {np.max(np.abs(a[1:] / b[1:] - 1)):.1e}"


CASES = [
    Case("relax base set V0=5, 500 times to t=20", lambda: sb.relax(5.0, P, times=TIMES),
         reference=_reference, reference_name="scipy LSODA rtol 1e-10", repeat=7,
         info=_accuracy),
    Case("relax default grid (1000 times, t_end=50)", lambda: sb.relax(5.0, P), repeat=15,
         reference=_reference_quadrature_law,
         reference_name="solve_ivp LSODA + quadrature steady law", reference_repeat=1),
    Case("paper Figs 1-6 (16 relaxations, 400 times)",
         lambda: __import__("softbond.paper", fromlist=["x"]).paper_figures(n=400), repeat=3),
]
