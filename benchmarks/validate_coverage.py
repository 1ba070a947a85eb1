"""Coverage of the fit's confidence intervals under realistic absolute noise.

Synthetic data sets from the paper's Fig 7 set for gelatin on glass
(σ* = 1.77 kPa, V* = 0.243 mm/s, K_b = 230 kPa/m; softbond preset
"gelatin-5pct"): one relaxation curve after a stop from V0 = 0.37 mm/s,
300 points over 0-300 s (log-spaced), Gaussian noise of 3 Pa on every
point (a force gauge's absolute noise; the peak stress is about 430 Pa).
Each set is fitted with sigma_star, V_star and t_wsw free (K_b fixed),
started from a random point within ±25% of the truth, and the script counts
how often the generating value lies inside

* the profile-likelihood 1σ (68.3%) and 2σ (95.4%) intervals, and
* the Jacobian intervals value ± 1 and ± 2 standard errors.

Usage::

    python benchmarks/validate_coverage.py --n 200 --out coverage.json

The figures go to standard output (and the JSON file). A reduced version
(20 sets, a loose binomial bound) runs in tests/test_fit_intervals.py.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

import softbond as sb
from softbond.fitting import fit, model_stress
from softbond.inputs.data import RelaxationData

P = sb.preset("gelatin-5pct")
TRUTH = {**P.to_dict(), "sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
FREE = ("sigma_star", "V_star", "t_wsw")
V0 = 0.37e-3  # m/s
NOISE = 3.0  # Pa
T = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])  # s


def one_set(seed: int) -> dict[str, dict[str, bool]]:
    """Fit one synthetic set; which intervals contain the truth, per parameter."""
    rng = np.random.default_rng(seed)
    clean = model_stress("relaxation", T, TRUTH, V0, engine="exact")
    d = RelaxationData(T, clean + NOISE * rng.standard_normal(T.size),
                       np.full(T.size, NOISE), V0=V0)
    init = {n: TRUTH[n] * (1 + 0.25 * rng.uniform(-1, 1)) for n in FREE}
    r = fit(d, FREE, params=P, values={"K_b": TRUTH["K_b"], **init}, seed=seed)
    out = {}
    for p in r.profiles:
        n, v, se, tv = p.name, r.values[p.name], r.stderr[p.name], TRUTH[p.name]
        out[n] = {f"profile_{k}": bool(p.intervals[k][0] <= tv <= p.intervals[k][1])
                  for k in (1, 2)}
        out[n].update({f"jacobian_{k}": bool(math.isfinite(se) and abs(v - tv) <= k * se)
                       for k in (1, 2)})
    return out


def coverage(n: int, seed0: int = 0, log=None) -> dict[str, dict[str, float]]:
    """Fraction of *n* sets whose intervals contain the truth, per parameter and kind."""
    hits: dict[str, dict[str, int]] = {}
    for i in range(n):
        for name, h in one_set(seed0 + i).items():
            for kind, ok in h.items():
                hits.setdefault(name, {}).setdefault(kind, 0)
                hits[name][kind] += ok
        if log is not None and (i + 1) % 10 == 0:
            log(f"{i + 1}/{n} sets")
    return {name: {k: c / n for k, c in h.items()} for name, h in hits.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=200, help="synthetic data sets (default 200)")
    ap.add_argument("--seed", type=int, default=1000, help="seed of the first set")
    ap.add_argument("--out", default=None, help="write the figures as JSON here")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    cov = coverage(a.n, a.seed, log=lambda s: print(s, file=sys.stderr, flush=True))
    dt = time.perf_counter() - t0
    print(f"{a.n} sets, {NOISE} Pa noise, free {', '.join(FREE)}; {dt:.0f} s "
          f"({dt / a.n:.2f} s a set)")
    print(f"{'parameter':12s} {'profile 68%':>12s} {'profile 95%':>12s} "
          f"{'Jacobian 68%':>13s} {'Jacobian 95%':>13s}")
    for name, c in cov.items():
        print(f"{name:12s} {c['profile_1']:12.3f} {c['profile_2']:12.3f} "
              f"{c['jacobian_1']:13.3f} {c['jacobian_2']:13.3f}")
    if a.out:
        with open(a.out, "w") as fh:
            json.dump({"n": a.n, "seed": a.seed, "noise_Pa": NOISE, "free": FREE,
                       "elapsed_s": dt, "coverage": cov}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
