"""Does the design analysis predict what fits to real data give?

For experiment sets of the gelatin system (softbond preset "gelatin-5pct",
σ* = 1.77 kPa, V* = 0.243 mm/s, K_b = 230 kPa/m; 3 Pa absolute noise):

A. one relaxation after a stop from V0 = 0.37 mm/s (300 points over 300 s),
   free sigma_star, V_star, t_wsw;
B. relaxations from 0.37 and 0.08 mm/s and a steady curve (60 points,
   1 µm/s - 3 mm/s), free sigma_star, V_star, t_wsw, gamma_hat, u_ws;

the script compares the standard errors that :func:`softbond.fitting.design.design`
predicts from the Fisher information at the generating values with the
scatter (standard deviation) of the best-fit values over N synthetic
realisations (data made with the exact solver, fits started ±20% away),
and prints their ratio (the issue asks for 1/1.5 ... 1.5). Then

C. the weak-bond limit (u_ws = tau_ws = lambda_ws = 1: t_wsw has no effect),
   a relaxation and a steady curve, free sigma_star, V_star, t_wsw: the
   parameters the design calls undetermined must be those whose profile is
   flat in a fit to a noisy realisation.

Usage: ``python benchmarks/validate_design.py --n 30``.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import softbond as sb
from softbond.fitting import design as D
from softbond.fitting import fit, model_stress
from softbond.inputs.data import RelaxationData, SteadyData

P = sb.preset("gelatin-5pct")
SCALES = {"sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
NOISE = 3.0  # Pa

SETS = {
    "A": ([D.relaxation(0.37e-3, noise=NOISE)], ("sigma_star", "V_star", "t_wsw")),
    "B": ([D.relaxation(0.37e-3, noise=NOISE), D.relaxation(0.08e-3, noise=NOISE),
           D.steady(1e-6, 3e-3, noise=NOISE)],
          ("sigma_star", "V_star", "t_wsw", "gamma_hat", "u_ws")),
}


def realise(plan, truth, rng):
    """Noisy datasets of *plan* at *truth* (exact solver for the relaxations)."""
    out = []
    for p in plan:
        c = model_stress(p.kind, p.x, truth, p.V0,
                         **({"engine": "exact"} if p.kind == "relaxation" else {}))
        err = np.sqrt(p.noise ** 2 + (p.rel_noise * c) ** 2)
        y = c + err * rng.standard_normal(c.size)
        out.append(SteadyData(p.x, y, err) if p.kind == "steady"
                   else RelaxationData(p.x, y, err, V0=p.V0))
    return out


def scatter_ratio(plan, free, n: int, seed: int = 0, params=P, scales=SCALES):
    """(predicted stderr, scatter, predicted/scatter) per parameter over *n* fits."""
    truth = {**params.to_dict(), **scales}
    d = D.design(plan, free, values=scales, params=params, profile=False, propose=False)
    rng = np.random.default_rng(seed)
    vals = []
    for _ in range(n):
        init = {k: truth[k] * (1 + 0.2 * rng.uniform(-1, 1)) for k in free}
        r = fit(realise(plan, truth, rng), free, params=params,
                values={**scales, **init}, profile=False, seed=int(rng.integers(1 << 30)))
        vals.append([r.values[k] for k in free])
    sd = np.std(vals, axis=0, ddof=1)
    return {k: (d.stderr[k], float(s), d.stderr[k] / float(s))
            for k, s in zip(free, sd, strict=True)}


def undetermined_vs_flat(seed: int = 0):
    """(design's undetermined, flat profiles) in the weak-bond limit."""
    p = sb.preset("weak").replace(t_wsw=1.0)
    plan = [D.relaxation(0.37e-3, noise=NOISE), D.steady(1e-6, 3e-3, noise=NOISE)]
    free = ("sigma_star", "V_star", "t_wsw")
    d = D.design(plan, free, values=SCALES, params=p, profile=False, propose=False)
    data = realise(plan, {**p.to_dict(), **SCALES}, np.random.default_rng(seed))
    r = fit(data, free, params=p, values=SCALES, n_starts=1)
    return set(d.undetermined), {q.name for q in r.profiles if q.flat}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=30, help="realisations per set (default 30)")
    a = ap.parse_args(argv)
    ok = True
    for name, (plan, free) in SETS.items():
        t0 = time.perf_counter()
        res = scatter_ratio(plan, free, a.n)
        print(f"set {name}: {'; '.join(p.label() for p in plan)} ({a.n} fits, "
              f"{time.perf_counter() - t0:.0f} s)")
        for k, (pred, sd, ratio) in res.items():
            good = 1 / 1.5 <= ratio <= 1.5
            ok &= good
            print(f"    {k:11s} predicted {pred:.4g}  scatter {sd:.4g}  ratio {ratio:.3f}"
                  f"{'' if good else '  OUTSIDE 1/1.5-1.5'}")
    und, flat = undetermined_vs_flat()
    print(f"set C (weak-bond limit): design undetermined {sorted(und)}; flat profiles "
          f"{sorted(flat)}")
    ok &= und == flat and "t_wsw" in und
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
