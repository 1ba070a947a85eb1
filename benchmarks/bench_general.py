"""The general steady route (issue 25): FENE/WLC chains, Erlang transition.

Targets: at most 40 scipy-exp1-call equivalents per velocity at 1e5 velocities;
``relax`` with a general law at most 3x the Hookean ``relax`` of the same curve.
"""

from __future__ import annotations

import statistics

import numpy as np
import scipy.special as sc

import softbond as sb

from run import Case, timed

X = np.logspace(-10, 2.8, 1_000_000)
V = np.logspace(-3, 2, 100_000)
BASE = sb.preset("base")
FOLD = BASE.replace(u_s=0.3)
MODELS = {
    "hookean (general route)": BASE,
    "fene x_max=10": BASE.replace(force_law="fene", x_max=10.0),
    "wlc x_max=10": BASE.replace(force_law="wlc", x_max=10.0),
    "erlang m=1": BASE.replace(transition="erlang", shape=1),
    "erlang m=3": BASE.replace(transition="erlang", shape=3),
    "erlang m=30": BASE.replace(transition="erlang", shape=30),
}


def _per_velocity_case(label: str, p) -> Case:
    times: dict[str, list[float]] = {"s": [], "e": []}
    method = "general"

    def info():
        ts, te = statistics.median(times["s"][1:]), statistics.median(times["e"][1:])
        return f"[{ts / (V.size * te / X.size):.1f} exp1-call equivalents per velocity]"

    return Case(f"general steady route, {label}, 1e5 velocities",
                timed(times["s"], lambda: sb.steady_stress(V, p, method=method)),
                reference=timed(times["e"], lambda: sc.exp1(X)),
                reference_name="scipy exp1 on 1e6 points", repeat=5,
                note="(target: <= 40 per velocity)", info=info)


CASES = [_per_velocity_case(k, p) for k, p in MODELS.items()]

for label, kw in [("fene x_max=10", {"force_law": "fene", "x_max": 10.0}),
                  ("wlc x_max=10", {"force_law": "wlc", "x_max": 10.0}),
                  ("erlang m=3", {"transition": "erlang", "shape": 3})]:
    CASES.append(Case(f"relax from V0=5 through a fold, {label}",
                      lambda kw=kw: sb.relax(5.0, FOLD.replace(**kw)),
                      reference=lambda: sb.relax(5.0, FOLD),
                      reference_name="the Hookean relax of the same curve (target: ratio <= 3)",
                      repeat=7))
