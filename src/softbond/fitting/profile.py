"""Profile-likelihood confidence intervals (as lmfit's ``conf_interval``).

For each free parameter p_i the profile Δχ²(p_i) = min over the other free
parameters of χ² - χ²(best) (divided by the reduced χ² when the errors are
scaled). The n σ interval is where Δχ² ≤ n² (Wilks: 68.3% for n = 1, 95.4%
for n = 2); it is asymmetric where the χ² surface is, and open (to the
bound, or ±inf) on a side where the profile stays below n². The profile is
walked outward from the best fit in the optimiser's coordinates, in steps
of half the Jacobian standard error, each point re-fitted from the previous
one (warm start shifted along the valley), and the crossings found by
interpolating √Δχ² (linear for a quadratic surface), refined once.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.optimize import least_squares

from .objective import _Objective
from .result import Profile

#: offsets walked from the best fit, in units of the step (half a standard error)
_OFFSETS = (1, 2, 3, 4, 5, 6, 8, 10, 13, 17, 22, 30, 40)
SIGMAS = (1, 2)


class _Profiler:
    """Δχ² with parameter *i* held at a value, the others re-fitted."""

    def __init__(self, obj: _Objective, th, lo, hi, chisqr: float, scale: float, cov_int):
        self.obj, self.th, self.lo, self.hi = obj, th, lo, hi
        self.chisqr, self.scale = chisqr, scale
        self.cov = cov_int

    def delta(self, i: int, t: float, warm: np.ndarray) -> tuple[float, np.ndarray]:
        x = warm.copy()
        x[i] = t
        others = [j for j in range(x.size) if j != i]
        if others:
            def res(y):
                z = x.copy()
                z[others] = y
                return self.obj(z)

            lo, hi = self.lo[others], self.hi[others]
            y0 = np.clip(x[others], lo, hi)
            fit = least_squares(res, y0, bounds=(lo, hi), method="trf", jac="2-point",
                                x_scale="jac", max_nfev=100 * (len(others) + 1))
            x[others] = fit.x
            c = 2 * fit.cost
        else:
            r = self.obj(x)
            c = float(r @ r)
        return (c - self.chisqr) / self.scale, x

    def slope(self, i: int) -> np.ndarray:
        """d(others)/d(p_i) along the valley floor, from the Jacobian covariance."""
        c = self.cov
        if not np.all(np.isfinite(c)) or not c[i, i] > 0:
            return np.zeros(self.th.size)
        s = c[:, i] / c[i, i]
        s[i] = 1.0
        return s

    def side(self, i: int, sign: int, step: float, target: float) -> list[tuple]:
        """(internal value, Δχ², solution) from the best fit outward on one side."""
        pts = [(float(self.th[i]), 0.0, self.th.copy())]
        sol, slope = self.th.copy(), self.slope(i)
        for off in _OFFSETS:
            prev = pts[-1][0]
            t = self.th[i] + sign * off * step
            at_bound = not self.lo[i] <= t <= self.hi[i]
            t = float(np.clip(t, self.lo[i], self.hi[i]))
            if t == prev:
                break
            d, new = self.delta(i, t, sol + slope * (t - prev))
            s = (new - sol) / (t - prev)
            if np.all(np.isfinite(s)):
                slope = s
            sol = new
            pts.append((t, d, new))
            if d > target + 1.0 or at_bound:
                break
        return pts


def _crossing(pts: list[tuple], level: float) -> float | None:
    """Where √Δχ² first reaches √level along *pts* (linear in √Δχ²), or None."""
    for (t0, d0, _), (t1, d1, _) in itertools.pairwise(pts):
        if d1 >= level:
            a, b = math.sqrt(max(d0, 0.0)), math.sqrt(d1)
            f = (math.sqrt(level) - a) / (b - a) if b > a else 1.0
            return t0 + min(max(f, 0.0), 1.0) * (t1 - t0)
    return None


def profile_parameter(pr: _Profiler, i: int, se_int: float) -> Profile:
    """The profile of free parameter *i* and its 1σ, 2σ intervals."""
    space = pr.obj.space
    step = 0.5 * se_int if math.isfinite(se_int) and se_int > 0 else 0.05
    step = min(step, 0.5)
    target = max(SIGMAS) ** 2
    sides = {}
    for sign in (-1, 1):
        pts = pr.side(i, sign, step, target)
        for k in SIGMAS:  # refine each crossing once with a point at the estimate
            t = _crossing(pts, k * k)
            if t is not None and all(abs(t - p[0]) > 1e-3 * step for p in pts):
                near = min(pts, key=lambda p: abs(p[0] - t))
                d, x = pr.delta(i, t, near[2])
                pts = sorted([*pts, (t, d, x)], key=lambda p: sign * (p[0] - pr.th[i]))
        sides[sign] = pts
    ext = _to_external(space, i)
    intervals = {}
    for k in SIGMAS:
        lim = []
        for sign, bound in ((-1, pr.lo[i]), (1, pr.hi[i])):
            t = _crossing(sides[sign], k * k)
            lim.append(ext(t) if t is not None else ext(bound))  # open: to the bound
        intervals[k] = (lim[0], lim[1])
    flat = all(_crossing(sides[s], 1.0) is None for s in (-1, 1))
    pts = sorted(sides[-1][1:] + sides[1], key=lambda p: p[0])
    vals = np.array([ext(p[0]) for p in pts])
    dchi = np.array([p[1] for p in pts])
    vals.setflags(write=False)
    dchi.setflags(write=False)
    return Profile(space.names[i], vals, dchi, intervals, flat)


def _to_external(space, i: int):
    def ext(t: float) -> float:
        if not math.isfinite(t):
            return (0.0 if t < 0 else math.inf) if space.log[i] else t * space.scale[i]
        return math.exp(min(t, 700.0)) if space.log[i] else t * space.scale[i]
    return ext


def profiles(obj: _Objective, th, lo, hi, chisqr: float, scale: float,
             cov_int) -> tuple[Profile, ...]:
    """Profiles of every free parameter (internal covariance *cov_int*, scaled)."""
    pr = _Profiler(obj, th, lo, hi, chisqr, scale, cov_int)
    se = np.sqrt(np.clip(np.diag(cov_int), 0, None)) if np.all(np.isfinite(cov_int)) \
        else np.full(th.size, math.nan)
    return tuple(profile_parameter(pr, i, float(se[i])) for i in range(th.size))
