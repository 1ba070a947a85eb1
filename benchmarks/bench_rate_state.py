"""Rate-and-state: one velocity-step RSF fit (issue 26: within 10 s).

The data: the full model's response (softbond.simulate, cohort solver) of the
base set to a step of the puller velocity from V̂ = 1 to e at κ = 0.1, 400
samples (made once, at import). The case fits A, B, D_c with the aging law
and walks the three profiles (the 1σ and 2σ intervals); its reference is the
same fit without the profiles, so the ratio says what the intervals cost.
A second case times the full model's step run itself against the RSF
integrator on the same samples.
"""

from __future__ import annotations

import math

import softbond as sb
from softbond.rsf import fit_steps, rsf_step, velocity_step

from run import Case

P = sb.preset("base")
STEP = velocity_step(P, 1.0, math.e, 0.1)
_last: dict[str, object] = {}


def _fit(profiles: bool):
    def run():
        _last[str(profiles)] = fit_steps([STEP], "aging", 0.1, with_profiles=profiles)
    return run


def _info() -> str:
    f = _last.get("True")
    if f is None:
        return ""
    lo, hi = f.intervals["D_c"][1]
    return (f"[A {f.A:.4g}, B {f.B:.4g}, D_c {f.D_c:.4g} (1σ {lo:.4g} … {hi:.4g}), "
            f"A - B {f.A_minus_B:.5g} vs steady secant {STEP.secant_slope:.5g}]")


def _rsf():
    rsf_step(STEP.t_hat, math.e, A=0.14, B=0.03, D_c=2.4, kappa=0.1, V_ref=1.0)


CASES = [
    Case("RSF fit of one velocity step, with profiles", _fit(True),
         reference=_fit(False), reference_name="same fit, no profiles", repeat=3,
         info=_info),
    Case("full-model velocity step x e (cohort solver)",
         lambda: velocity_step(P, 1.0, math.e, 0.1), reference=_rsf,
         reference_name="RSF integrator, same samples", repeat=5),
]
