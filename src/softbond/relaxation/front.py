"""The one relaxation front: :func:`relax` (a full result) and
:func:`relaxation_stress` / :func:`relaxation_stresses` (the stress at given
times, for fitting), over the one engine (:mod:`.exact`, :mod:`._path`)."""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_int, as_real, as_real_array
from ..errors import ParameterError, SolverError
from ..inputs.params import StrongBondParams
from ._path import t_at
from .events import COMPLETED, IMPASSE, RUNAWAY, RelaxationEnded, check_at_fold
from .exact import _build_path, _extend, _invert, _slope_of_x, _t_of_x
from .laws import FrictionLaw, as_law
from .result import RelaxationResult

#: the relaxation engine's one name: the adaptive Chebyshev panels of :func:`relax`
#: ("grid", the fixed-grid engine fitting used while relax was slow, is a deprecated
#: alias that runs it)
ENGINES = ("exact",)

MAX_POINTS = 10_000_000


def _geometric(lo: float, hi: float, m: int) -> NDArray[np.float64]:
    """m times geometric from lo to hi (0 < lo < hi; the ends exact), computed as
    hi·e^{x} with x <= 0, so that nothing overflows for hi up to 1.8e308."""
    out = np.linspace(math.log(lo) - math.log(hi), 0.0, m)
    np.exp(out, out=out)
    out *= hi
    out[0], out[-1] = lo, hi
    return out


def _default_grid(t_end: float, n: int, t_drop: float | None = None) -> NDArray[np.float64]:
    """relax's default output times: t̂ = 0 and n - 1 times geometric from 1e-5·t_drop.

    *t_drop* is the time scale of the initial drop (:func:`_drop_time`; t_end
    if None or later). Up to four decades between the drop and 1e-3·t_end
    the times are geometric from 1e-5·t_drop to t_end; with more (a fold to a
    slow branch, a large decay constant c: t_end = 10 c), the n - 1 times are
    split 5 : 4 : 3 between the drop (five decades up to t_drop), the gap up
    to 1e-3·t_end and the last three decades (the slow tail), so that the
    drop keeps 5/12 of them for every c.
    """
    t_d = t_drop if t_drop is not None and 0.0 < t_drop < t_end else t_end
    lo = 1e-5 * t_d
    if not lo > 0:
        return np.linspace(0.0, t_end, n)
    t_c = max(t_d, 1e-3 * t_end)
    m = n - 1
    if t_c <= 1e4 * t_d or m < 12:
        return np.concatenate([[0.0], _geometric(lo, t_end, m)])
    n_a, n_c = (5 * m) // 12, (3 * m) // 12
    n_b = m - n_a - n_c
    return np.concatenate([[0.0], _geometric(lo, t_d, n_a),
                           _geometric(t_d, t_c, n_b + 2)[1:-1], _geometric(t_c, t_end, n_c)])


def _drop_time(path, c: float, sigma0: float, jumps, t_end: float) -> float:
    """The initial drop's time scale: the first e-fold of σ̂c (σ̂c = σ̂0/e) or the
    first jump at a fold, whichever comes first, capped at t_end. The e-fold is
    bracketed on the panel where σ̂c first falls below σ̂0/e and located to
    1/32 of that panel's time span (an upper bound: the grid only needs its scale)."""
    t_first = min(jumps[0].t_hat if jumps else math.inf, t_end)
    target = sigma0 / math.e
    coef = path.coef  # σ̂c at each panel's lower edge, x = -1 (T_j(-1) = (-1)^j)
    below = np.nonzero((coef[:, ::2].sum(1) - coef[:, 1::2].sum(1)) * np.exp(path.lo)
                       <= target)[0]
    if below.size == 0:
        return t_first
    k = int(below[0])
    if path.t_hi[k] >= t_first:
        return t_first
    probe = np.linspace(float(path.t_hi[k]), float(path.t_lo[k]), 33)[1:]
    _, s = _invert(path, c, probe)
    crossed = np.flatnonzero(s <= target)
    t_e = float(probe[crossed[0]]) if crossed.size else float(path.t_lo[k])
    return min(t_e, t_first)


def relax(V0_hat: float, params: StrongBondParams | FrictionLaw | None = None,
          t_end: float | None = None, n: int = 1000, *,
          times: ArrayLike | None = None, at_fold: str = "jump") -> RelaxationResult:
    """Quasi-steady stress relaxation after the puller stops (Eqs 43-45).

    Parameters
    ----------
    V0_hat : float
        Pulling velocity before the stop, V0/V*, dimensionless, > 0.
    params : StrongBondParams or FrictionLaw, optional
        Bond-model parameters (default the paper's base set) or any steady
        friction law F(V̂) to relax along.
    t_end : float, optional
        Last time of the output grid, t/t*, dimensionless; default
        ``max(50, 10 c)``. :meth:`RelaxationResult.sigma_at` also works
        beyond it (the panels continued).
    n : int
        Points on the output grid: t̂ = 0 and n - 1 geometric from 1e-5 of
        the initial drop's time (its first e-fold, σ̂c = σ̂0/e, or the first
        fold if sooner), which resolves the fast drop for every c (5/12 of
        the points within it when the slow tail is far away) and the slow
        tail; each jump adds two rows at its time (one on either branch).
    times : array_like, optional
        Output times instead of the default grid (t/t*, >= 0, increasing);
        *t_end* then defaults to the last of them. A row at a jump's time
        is on the new branch (V̂_c).
    at_fold : {"jump", "stop"}
        At a fold of the steady law (a local minimum V̂_b of σ̂0 reached on
        the way down): ``"jump"`` (default) continues at constant stress on
        the lower branch from V̂_c (:class:`FoldJump`); ``"stop"`` ends the
        relaxation there as an ``"impasse"``.

    Returns
    -------
    RelaxationResult
        With ``event`` "completed" (also through folds), "runaway" or, with
        ``at_fold="stop"``, "impasse"; an early end keeps the solution up to
        the event (the grid stops there).

    Examples
    --------
    >>> import softbond as sb
    >>> r = sb.relax(5.0, sb.StrongBondParams())   # the base set, stopped from V̂0 = 5
    >>> r.event
    'completed'
    >>> round(r.sigma0_hat, 4), round(r.decay_constant, 4)   # σ̂0, and c of the tail
    (0.4048, 1.1556)
    >>> round(float(r.sigma_at(1.0)), 4), round(r.time_to_fraction(0.1), 3)
    (0.0604, 1.4)
    """
    law = as_law(params)
    v0 = _velocity(V0_hat)
    check_at_fold(at_fold)
    grid, t_end, n, c = _check_grid(law, times, t_end, n)

    sigma0 = float(law._values(np.array([v0]))[0])
    if not math.isfinite(sigma0):
        raise SolverError(f"the friction law gives sigma_hat = {sigma0!r} at V0_hat = {v0:g}")
    w0 = math.log(v0)
    path, event, x_ev, all_jumps = _build_path(law, w0, t_end, at_fold)
    jumps = tuple(j for j in all_jumps if j.t_hat <= t_end)
    ctx = (law, path, v0, sigma0, c, jumps, at_fold)
    if event == RUNAWAY:
        slope0 = float(_slope_of_x(path, np.array([0]), np.array([1.0]))[0])
        msg = (f"runaway: V0_hat = {v0:g} is on a velocity-weakening branch "
               f"(dsigma0/dV = {slope0:.4g} <= 0): steady sliding before the stop is "
               "unstable for a soft block and the quasi-steady model does not apply; "
               "the time-dependent model shows what happens instead (`softbond simulate`, "
               "softbond.simulate)")
        return _build(ctx, np.array([0.0]), RUNAWAY, 0.0, v0, msg)
    if event == IMPASSE:
        k = len(path.hi) - 1
        ev_t = float(_t_of_x(path, np.array([k]), np.array([x_ev]))[0])
        half = 0.5 * (path.hi[k] - path.lo[k])
        ev_v = math.exp(0.5 * (path.hi[k] + path.lo[k]) + half * x_ev)
        if ev_t > t_end:
            event = COMPLETED
        else:
            msg = (f"impasse: dsigma0/dV reaches 0 at V_hat = {ev_v:.10g} (a local minimum "
                   f"of the friction law) at t_hat = {ev_t:.10g}; stopped there as asked "
                   "(at_fold='stop'; the default at_fold='jump' continues on the slow branch)")
            if grid is None:
                grid = _default_grid(ev_t, n, _drop_time(path, c, sigma0, jumps, ev_t))
            else:
                grid = grid[grid <= ev_t]
            return _build(ctx, grid, IMPASSE, ev_t, ev_v, msg)
    if grid is None:
        grid = _default_grid(t_end, n, _drop_time(path, c, sigma0, jumps, t_end))
        if jumps:  # a row on either side of each jump
            tj = np.array([j.t_hat for j in jumps])
            grid = np.sort(np.concatenate([grid, tj, tj]))
    msg = f"completed: relaxed to t_hat = {t_end:g}"
    if jumps:
        parts = "; ".join(f"V_hat {j.V_before:.6g} -> {j.V_after:.6g} at t_hat = {j.t_hat:.6g}"
                          for j in jumps)
        msg += (f" through {len(jumps)} fold{'s' if len(jumps) > 1 else ''} of the steady "
                f"law, the creep velocity jumping at constant stress ({parts})")
    return _build(ctx, grid, COMPLETED, t_end, None, msg)




def _check_grid(law: FrictionLaw, times, t_end, n):
    """(grid or None, t_end, n, c) of :func:`relax`'s arguments, checked."""
    grid = None
    if times is not None:
        grid = as_real_array(times, "times", "output times / t*", lo=0.0, finite=True).ravel()
        if grid.size == 0 or np.any(np.diff(grid) < 0):
            raise ParameterError("times must be finite, >= 0 and non-decreasing")
        if t_end is None:
            t_end = max(float(grid[-1]), 1e-12)
    elif not (type(n) is int and 2 <= n <= MAX_POINTS):  # the common case without the checker
        n = as_int(n, "n", "number of output points", lo=2, hi=MAX_POINTS)
    c = _decay_constant(law)
    if t_end is None:
        t_end = max(50.0, 10.0 * c)
    if not (type(t_end) is float and 0.0 < t_end < math.inf):
        t_end = as_real(t_end, "t_end", "last output time / t*", positive=True, finite=True)
    return grid, t_end, n, c


def _build(ctx, grid, event, ev_t, ev_v, msg) -> RelaxationResult:
    law, path, v0, sigma0, c, jumps, at_fold = ctx
    branch = np.zeros(grid.shape, dtype=np.int64)
    if event == RUNAWAY:
        v, s = np.array([v0]), np.array([sigma0])
    else:
        v, s = _invert(path, c, grid)
        k0 = int(np.searchsorted(grid, 0.0, side="right"))  # rows at t̂ = 0 (grid sorted)
        v[:k0], s[:k0] = v0, sigma0
        if jumps:
            tj = np.array([j.t_hat for j in jumps])
            branch = np.searchsorted(tj, grid, side="right").astype(np.int64)
            for k, j in enumerate(jumps):
                rows = np.flatnonzero(grid == j.t_hat)
                s[rows] = j.sigma_hat  # the stress is continuous: F(V_c) = F(V_b)
                v[rows] = j.V_after
                if rows.size >= 2:  # the first row at the jump is on the old branch
                    v[rows[0]], branch[rows[0]] = j.V_before, k
    if ev_v is None:  # V̂ at the last time asked: the last row if it is there
        ev_v = v[-1] if grid[-1] == ev_t else _invert(path, c, np.array([ev_t]))[0][0]
    return RelaxationResult(
        t_hat=grid, sigma_hat=s, V_hat=v, branch=branch, V0_hat=v0, sigma0_hat=sigma0,
        event=event, event_t_hat=float(ev_t), event_V_hat=float(ev_v), message=msg,
        decay_constant=c, jumps=jumps, law=law, _path=path, at_fold=at_fold,
    )


def relaxation_stress(V0_hat: float, params: StrongBondParams | FrictionLaw, t_hat: ArrayLike,
                      *, engine: str | None = None, at_fold: str = "jump",
                      F: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """σ̂c at times *t_hat* after a stop from *V0_hat* (Eqs 43-45), as a fit needs it.

    The same engine as :func:`relax` (its adaptive Chebyshev panels, built in
    compiled code, and the inversion at *t_hat*), without the result object
    and its output grid: about 0.1 ms a curve.

    Parameters
    ----------
    V0_hat : float
        Pull velocity before the stop, V0/V*, dimensionless, > 0.
    params : StrongBondParams or FrictionLaw
        Model parameters (or a steady friction law).
    t_hat : array_like
        Times since the stop, t/t*, dimensionless, >= 0 and increasing.
    engine : {"exact"}, optional
        Deprecated: ``"exact"`` is the only engine; ``"grid"`` (the fixed-grid
        engine fitting used while :func:`relax` was slow) warns and runs it.
    at_fold : {"jump", "stop"}
        At a fold: jump to the slow branch (default) or end in an impasse.
    F : ndarray, optional
        Deprecated and ignored (σ̂0 on the grid engine's velocities).

    Returns
    -------
    ndarray
        σ̂c(t̂), dimensionless.

    Raises
    ------
    RelaxationEnded
        If a runaway (or, with at_fold="stop", an impasse) comes before the
        last time.
    """
    check_at_fold(at_fold)
    _check_engine(engine, F)
    return _exact_stress(as_law(params), V0_hat, np.asarray(t_hat, dtype=np.float64), at_fold)


def relaxation_stresses(V0_hats, params: StrongBondParams | FrictionLaw, t_hats, *,
                        at_fold: str = "jump") -> list[NDArray[np.float64]]:
    """:func:`relaxation_stress` for several stops with the same law, one path shared.

    The relaxation from a lower V̂0' is the one from the highest V̂0 shifted
    by the time t̂(V̂0') that one takes to reach V̂0' (Eq 45 is autonomous),
    so where the highest one's path passes V̂0' with no fold or event on the
    way and covers t̂(V̂0') + the last time asked, its panels serve all
    (within rounding of relaxing each separately); otherwise each is solved
    on its own.

    Parameters
    ----------
    V0_hats : sequence of float
        Pull velocities before the stops, V0/V*, dimensionless, > 0.
    params : StrongBondParams or FrictionLaw
        Model parameters (or a steady friction law).
    t_hats : sequence of array_like
        Times since each stop, t/t*, dimensionless, >= 0 and increasing.
    at_fold : {"jump", "stop"}
        At a fold: jump to the slow branch (default) or end in an impasse.

    Returns
    -------
    list of ndarray
        σ̂c(t̂) of each stop, dimensionless.
    """
    check_at_fold(at_fold)
    law = as_law(params)
    v0s = [_velocity(v) for v in V0_hats]
    ts = [np.asarray(t, dtype=np.float64) for t in t_hats]
    if len(v0s) != len(ts):
        raise ParameterError(f"V0_hats and t_hats must have the same length; got {len(v0s)} "
                             f"and {len(ts)}")
    out: list[NDArray[np.float64] | None] = [None] * len(v0s)
    if not v0s:
        return []
    c = _decay_constant(law)
    top = int(np.argmax(v0s))
    ends = [float(t[-1]) if t.size and t[-1] > 0 else max(50.0, 10.0 * c) for t in ts]
    path, event, _, jumps = _build_path(law, math.log(v0s[top]), max(ends), at_fold)
    offs = [0.0 if i == top else None for i in range(len(v0s))]
    if event is None and not jumps:
        offs = [0.0 if i == top else _time_at(path, math.log(v)) for i, v in enumerate(v0s)]
        need = max((o + e for o, e in zip(offs, ends, strict=True) if o is not None))
        if need > path.t_lo[-1]:  # a lower stop relaxes beyond the top one's path
            longer = _extend(path, law, need)
            if longer is None:
                offs = [0.0 if i == top else None for i in range(len(v0s))]
            else:
                path = longer
    for i, off in enumerate(offs):
        if off is None or event is not None:
            out[i] = _exact_stress(law, v0s[i], ts[i], at_fold)
            continue
        _, s = _invert(path, c, np.ascontiguousarray(ts[i].ravel() + off))
        out[i] = s.reshape(ts[i].shape)
    return out


def _time_at(path, w: float) -> float | None:
    """t̂ where a path without jumps passes w = ln V̂, or None if it does not."""
    k = int(np.searchsorted(-path.lo, -w))  # the first panel with lo <= w
    if k >= len(path.hi) or w > path.hi[k]:
        return None
    half = 0.5 * (path.hi[k] - path.lo[k])
    x = min(max((w - 0.5 * (path.hi[k] + path.lo[k])) / half, -1.0), 1.0) if half else 1.0
    return float(t_at(path.coef[k], path.icoef[k], half, path.t_hi[k], x))


def _check_engine(engine: str | None, F) -> None:
    if engine is not None and engine not in (*ENGINES, "grid"):
        raise ParameterError(f"engine must be {ENGINES[0]!r} (or omitted); got {engine!r}")
    if engine == "grid" or F is not None:
        warnings.warn("relaxation_stress(engine='grid', F=...) is deprecated: the grid engine "
                      "is gone, relax's exact engine is as fast (drop engine= and F=)",
                      DeprecationWarning, stacklevel=3)


def _velocity(V0_hat) -> float:
    """V0_hat as a float if it is a finite positive number (the fast way a fit's
    trials take), else :func:`as_real`'s check and message."""
    if type(V0_hat) is float and 0.0 < V0_hat < math.inf:
        return V0_hat
    return as_real(V0_hat, "V0_hat", "pulling velocity / V*", positive=True, finite=True)


def _decay_constant(law: FrictionLaw) -> float:
    c = float(law.zero_velocity_slope())
    if not (c > 0 and math.isfinite(c)):
        raise SolverError(f"the friction law's zero-velocity slope c = {c!r} is not finite "
                          "and positive; the relaxation has no exponential tail")
    return c


def _exact_stress(law: FrictionLaw, V0_hat: float, t: NDArray[np.float64], at_fold: str
                  ) -> NDArray[np.float64]:
    """σ̂c at t by the exact engine, as :func:`relax` then ``sigma_at(t)`` would give
    it, without the result and its output grid (a fit calls this per trial)."""
    v0 = _velocity(V0_hat)
    c = _decay_constant(law)
    t_end = float(t[-1]) if t.size and t[-1] > 0 else max(50.0, 10.0 * c)
    path, event, x_ev, _ = _build_path(law, math.log(v0), t_end, at_fold)
    if event == RUNAWAY:
        raise RelaxationEnded(RUNAWAY, 0.0, V0_hat)
    if event == IMPASSE:
        ev_t = float(_t_of_x(path, np.array([len(path.hi) - 1]), np.array([x_ev]))[0])
        if ev_t <= t_end:
            raise RelaxationEnded(IMPASSE, ev_t, V0_hat)
    _, s = _invert(path, c, t.ravel())
    return s.reshape(t.shape)


def velocity_grid(V0_hat: float) -> NDArray[np.float64]:
    """Deprecated (the grid engine is gone): the 768 creep velocities, geometric
    from V̂0 down to 1e-9 (or V̂0 e^-4 if lower), at which it needed σ̂0."""
    warnings.warn("softbond.relaxation.velocity_grid is deprecated: the grid engine it served "
                  "is gone", DeprecationWarning, stacklevel=2)
    w0 = math.log(V0_hat)
    return np.exp(np.linspace(w0, min(math.log(1e-9), w0 - 4.0), 768))
