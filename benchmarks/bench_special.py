"""Special functions and the steady stress."""

from __future__ import annotations

import statistics

import numpy as np
import scipy.special as sc

import softbond as sb

from run import Case, _median_time, timed

X = np.logspace(-10, 2.8, 1_000_000)  # scipy's exp(x)*exp1(x) is NaN beyond x ~ 715
V = np.logspace(-8, 5, 10_000)
V_SMALL = np.logspace(-8, 5, 100)
P = sb.preset("base")


def _scipy_pair():
    e = sc.exp1(X)
    return np.exp(X) * e


X_MP = np.logspace(-10, 2.8, 200)


def _mpmath_pair():
    import mpmath as mp

    mp.mp.dps = 17
    return [(mp.e1(x), mp.diff(lambda s, x=x: mp.gammainc(s, x), 0)) for x in X_MP]


CASES = [
    Case("g1_scaled, 1e6 points", lambda: sb.g1_scaled(X), reference=lambda: sc.exp1(X),
         reference_name="scipy exp1 (target: ratio >= 0.5)", repeat=5,
         info=lambda: f"{1e6 / _median_time(lambda: sb.g1_scaled(X), 3) / 1e6:.1f} Mpts/s"),
    Case("e1 + g1 together, 200 points", lambda: sb.e1_g1(X_MP), reference=_mpmath_pair,
         reference_name="mpmath e1 + diff(gammainc) at 17 digits", repeat=5,
         reference_repeat=1),
    Case("e1_scaled, 1e6 points", lambda: sb.e1_scaled(X), reference=_scipy_pair,
         reference_name="scipy exp(x)*exp1(x)", repeat=5),
    Case("e1 + g1 together, 1e6 points", lambda: sb.e1_g1(X), reference=lambda: sc.exp1(X),
         reference_name="scipy exp1 alone", repeat=5),
    Case("steady_stress closed form, 1e4 velocities", lambda: sb.steady_stress(V, P),
         repeat=7,
         info=lambda: f"{1e4 / _median_time(lambda: sb.steady_stress(V, P), 3) / 1e6:.2f}e6 V/s"),
    Case("steady_stress, 100 velocities", lambda: sb.steady_stress(V_SMALL, P),
         reference=lambda: sb.steady_stress(V_SMALL, P, method="quadrature"),
         reference_name="direct quadrature (scipy.quad)", repeat=3),
]


# -- steady_stress per velocity, in scipy-exp1-call equivalents (target <= 4) ----------
def _per_velocity_case(n: int) -> Case:
    Vn = np.logspace(-8, 5, n)
    times: dict[str, list[float]] = {"s": [], "e": []}

    def info():
        ts, te = statistics.median(times["s"][1:]), statistics.median(times["e"][1:])
        return f"[{ts / (n * te / X.size):.2f} exp1-call equivalents per velocity]"

    return Case(f"steady_stress, {n:.0e} velocities",
                timed(times["s"], lambda: sb.steady_stress(Vn, P)),
                reference=timed(times["e"], lambda: sc.exp1(X)),
                reference_name="scipy exp1 on 1e6 points", repeat=3 if n >= 10**7 else 7,
                note="(target: <= 4 per velocity)", info=info)


CASES += [_per_velocity_case(n) for n in (10**4, 10**6, 10**7)]


# -- first use after a fresh install: numba compiling (issue 15, item 5; target <= 2) --
def _first_use_case() -> Case:
    """`softbond relax --v0 5` with an empty numba cache (a fresh NUMBA_CACHE_DIR)
    against the same command run again on the cache the first run wrote; CPU
    time of the child (resource.getrusage(RUSAGE_CHILDREN)), not wall time."""
    import os
    import resource
    import shutil
    import subprocess
    import sys
    import tempfile

    cpu: dict[str, list[float]] = {"first": [], "second": []}
    state = {"dir": None}
    out = os.path.join(tempfile.mkdtemp(prefix="softbond-bench-"), "relax.csv")
    cmd = [sys.executable, "-c", "import _softbond_cli; _softbond_cli.run()",
           "relax", "--v0", "5", "--out", out]

    def run(key: str, cache: str) -> None:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu[key].append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)

    def first() -> None:
        if state["dir"] is not None:
            shutil.rmtree(state["dir"], ignore_errors=True)
        state["dir"] = tempfile.mkdtemp(prefix="softbond-numba-bench-")
        run("first", state["dir"])

    def second() -> None:
        run("second", state["dir"])

    def info() -> str:
        f, s = statistics.median(cpu["first"]), statistics.median(cpu["second"])
        return f"[CPU {f:.2f} s first, {s:.2f} s second: {f / s:.2f}x]"

    return Case("relax --v0 5, first run on an empty numba cache", first, reference=second,
                reference_name="the same command again (cache written by the first)",
                repeat=3, note="(target: first <= 2x second, CPU)", info=info)


CASES.append(_first_use_case())
