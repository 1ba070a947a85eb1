"""Quasi-steady relaxation: softbond.relax against a generic ODE integrator,
and the cost of a jump at a fold of the steady law.

``python benchmarks/bench_relax.py`` prints the fold pairs alone: a curve
with one jump (u_s = 0.3, the paper's Fig 2) against one without (the base
set), both from V0 = 5 to the same t_end = 50, timed in interleaved pairs
A B A B in one process; medians and their ratio, for relax() and for the
fitting's front (relaxation_stress).
"""

from __future__ import annotations

import statistics
import sys
import time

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


# -- the cost of a jump: interleaved pairs --------------------------------------------
FOLD = sb.StrongBondParams().replace(u_s=0.3)  # one fold below V0 = 5 (jump at t = 0.079)
FIT_TIMES = np.concatenate([[0.0], np.geomspace(1e-3, 50.0, 299)])


def interleaved(a, b, pairs: int = 41, clock=time.process_time) -> tuple[float, float]:
    """Medians of a() and b() (s), timed alternately a b a b after one warm-up each.

    The default clock is the process's CPU time: on a shared, overloaded machine
    a run of a few ms is often preempted, which inflates wall times at random;
    pass ``clock=time.perf_counter`` for wall time on a quiet one.
    """
    a()
    b()
    ta, tb = [], []
    for _ in range(pairs):
        t0 = clock()
        a()
        t1 = clock()
        b()
        t2 = clock()
        ta.append(t1 - t0)
        tb.append(t2 - t1)
    return statistics.median(ta), statistics.median(tb)


def fold_pairs(pairs: int = 41, clock=time.process_time) -> dict[str, tuple[float, float]]:
    """{engine: (median without fold, median with one jump)} in seconds."""
    from softbond.relaxation import relaxation_stress

    return {
        "relax, default grid (1000 times, t_end = 50)": interleaved(
            lambda: sb.relax(5.0, P, t_end=50.0), lambda: sb.relax(5.0, FOLD, t_end=50.0),
            pairs, clock),
        "relaxation_stress (fitting), 300 times": interleaved(
            lambda: relaxation_stress(5.0, P, FIT_TIMES),
            lambda: relaxation_stress(5.0, FOLD, FIT_TIMES), pairs, clock),
    }


def _fold_info() -> str:
    out = []
    for name, (a, b) in fold_pairs(21).items():
        out.append(f"[{name}: {a * 1e3:.3f} ms / {b * 1e3:.3f} ms = {b / a:.2f}x]")
    return "no fold / one jump, interleaved, CPU time: " + " ".join(out)


CASES.append(Case("relax u_s=0.3 V0=5 (one jump), t_end=50",
                  lambda: sb.relax(5.0, FOLD, t_end=50.0), repeat=15,
                  reference=lambda: sb.relax(5.0, P, t_end=50.0),
                  reference_name="relax base set (no fold)", info=_fold_info))


# -- relax() per output point, in scipy-exp1-call equivalents (issue 15: target <= 6) ----
X_EXP1 = np.logspace(-10, 2.8, 1_000_000)  # as bench_special: exp1's cost per call
#: relax calls per pair: the first right after the exp1 reference, then the rest in a
#: row, then one more after a 50 ms sleep
RELAX_CALLS = 6
SLEEP = 0.05


def _per_point_case() -> Case:
    """Pairs A B A B ...: A = RELAX_CALLS relax() calls one after another and one
    more after a 50 ms sleep, B = exp1 on 1e6 points. Three figures per clock:
    *in a row* (the median of the calls after the first of each A: relax's cost
    when it is called repeatedly, as a fit, a sweep or a figure calls it), *after
    exp1* (the first call of each A) and *after a sleep* (the last). The last two
    are a call on a cold core: exp1's 16 MB of arrays have evicted the caches,
    and a sleep leaves the core to other processes and its idle states; either
    way the call pays for refilling caches, predictors and clocks, and a sleep
    costs it as much as exp1 does or more."""
    from scipy import special as sc

    t: dict[str, list[float]] = {k: [] for k in ("first", "row", "slept", "first_cpu",
                                                  "row_cpu", "slept_cpu", "e", "e_cpu")}

    def timed(key):
        w0, c0 = time.perf_counter(), time.process_time()
        sb.relax(5.0, P, t_end=50.0, n=1000)
        w1, c1 = time.perf_counter(), time.process_time()
        t[key].append(w1 - w0)
        t[key + "_cpu"].append(c1 - c0)

    def relax_calls():
        for i in range(RELAX_CALLS):
            timed("first" if i == 0 else "row")
        time.sleep(SLEEP)
        timed("slept")

    def exp1():
        w0, c0 = time.perf_counter(), time.process_time()
        sc.exp1(X_EXP1)
        t["e"].append(time.perf_counter() - w0)
        t["e_cpu"].append(time.process_time() - c0)

    def info():
        out = []
        for clock, sfx in (("wall", ""), ("CPU", "_cpu")):
            per_call = 1000 * statistics.median(t["e" + sfx][1:]) / X_EXP1.size
            row = statistics.median(t["row" + sfx][RELAX_CALLS - 1:]) / per_call
            first = statistics.median(t["first" + sfx][1:]) / per_call
            slept = statistics.median(t["slept" + sfx][1:]) / per_call
            out.append(f"{clock}: {row:.2f} in a row, {first:.2f} after exp1, "
                       f"{slept:.2f} after a {SLEEP * 1e3:g} ms sleep")
        return f"[exp1-call equivalents per point, {'; '.join(out)}]"

    return Case(f"relax 1000 points, t_hat 0..50, per point ({RELAX_CALLS} calls, a "
                f"{SLEEP * 1e3:g} ms sleep and a call a pair)",
                relax_calls, reference=exp1, reference_name="scipy exp1 on 1e6 points",
                repeat=9, note="(target: <= 6 per point: see the info column; the times "
                "include the sleep)", info=info)


CASES.append(_per_point_case())


if __name__ == "__main__":
    for label, clock in (("CPU", time.process_time), ("wall", time.perf_counter)):
        for name, (a, b) in fold_pairs(clock=clock).items():
            print(f"{label:4s} {name:46s} no fold {a * 1e3:7.3f} ms   one jump "
                  f"{b * 1e3:7.3f} ms   ratio {b / a:5.2f}")
    sys.exit(0)
