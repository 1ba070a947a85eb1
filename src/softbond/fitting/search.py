"""The search: multi-start local least squares in the optimiser's coordinates.

lmfit has no multi-start; this screens Latin-hypercube points around the
initial values and runs :func:`scipy.optimize.least_squares` (trust-region
reflective) from the best of them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..errors import ParameterError
from .objective import _Objective
from .parameters import _Space


def _starts(x0, lo, hi, space: _Space, n: int, spread: float, rng) -> list[NDArray]:
    """Latin-hypercube points around x0: ±ln(spread) for log parameters,
    ±(spread - 1) relative for linear ones, cut to the bounds."""
    k = x0.size
    half = np.array([math.log(spread) if lg else (spread - 1.0) for lg in space.log])
    a = np.maximum(x0 - half, lo)
    b = np.minimum(x0 + half, hi)
    from scipy.stats import qmc  # imported here: scipy.stats costs ~0.3 s to import

    sampler = qmc.LatinHypercube(d=k, seed=rng)
    u = sampler.random(n)
    pts = a + u * (b - a)
    return [p for p in pts]



def _search(obj: _Objective, x0, lo, hi, space: _Space, n_starts: int, n_screen: int | None,
            spread: float, rng, per_fit: int, progress: bool = False):
    """Multi-start local least squares; returns (best local fit, χ² of each local fit).

    Screens Latin-hypercube points by one evaluation each, then runs local fits from
    *x0* and from the best ``n_starts - 1`` screened points to a coarse tolerance
    (1e-4), and polishes the best of them to the default one (1e-8). (Stopping early once two
    fits agree was tried and rejected: on a plateau where some parameters have no
    effect, e.g. t_wsw beyond every bond's lifetime, two starts agree on a wrong answer.)
    """
    k = x0.size
    r0 = obj(x0)
    if obj.rejections:
        raise ParameterError("the model has no valid curve at the initial values "
                             f"({obj.last_rejection}); change them")
    worst = float(np.max(np.abs(r0)))
    starts = [x0]
    if n_starts > 1:
        n_scr = n_screen if n_screen is not None else 8 * k
        cand = _starts(x0, lo, hi, space, max(n_scr, n_starts - 1), spread, rng)
        costs = []
        for c in cand:
            before = obj.rejections
            r = obj(c)
            if obj.rejections > before:
                costs.append(math.inf)  # no valid curve here: never a starting point
            else:
                costs.append(float(r @ r))
                worst = max(worst, float(np.max(np.abs(r))))
        order = [i for i in np.argsort(costs) if math.isfinite(costs[i])]
        starts += [cand[i] for i in order[: n_starts - 1]]
    # a rejected trial must cost more than anything seen at a valid one, so the
    # optimiser always steps back from it (the residuals there are constant)
    obj.penalty = max(obj.penalty, 10.0 * worst)
    # every start to a coarse tolerance; then only the best is polished
    coarse = 1e-4 if len(starts) > 1 else 1e-8
    fits = []
    from .._progress import progress_bar

    with progress_bar(len(starts) + (len(starts) > 1), unit="local fit", desc="fit",
                      enabled=progress) as bar:
        for s0 in starts:
            r = least_squares(obj, np.clip(s0, lo, hi), bounds=(lo, hi), method="trf",
                              jac="2-point", x_scale="jac", max_nfev=per_fit, ftol=coarse,
                              xtol=coarse, gtol=coarse)
            fits.append(r)
            bar.update(1)
        chi = np.array([2 * f.cost for f in fits])
        best = fits[int(np.argmin(chi))]
        if len(starts) > 1:
            best = least_squares(obj, best.x, bounds=(lo, hi), method="trf", jac="2-point",
                                 x_scale="jac", max_nfev=per_fit)
            bar.update(1)
    if len(starts) > 1:
        chi = np.append(chi, 2 * best.cost)
        chi[int(np.argmin(chi[:-1]))] = chi[-1]
        chi = chi[:-1]
    return best, chi

