"""The one relaxation front: :func:`relax` (a full result) and
:func:`relaxation_stress` (the stress at given times, for fitting), over the
exact engine (:mod:`.exact`) and the grid engine (:mod:`.grid`)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_int, as_real, as_real_array
from ..errors import ParameterError, SolverError
from ..params import StrongBondParams
from ..steady import steady_stress
from . import grid as _grid
from .events import COMPLETED, IMPASSE, RUNAWAY, RelaxationEnded, check_at_fold
from .exact import _build_path, _invert, _slope_of_x, _t_of_x
from .laws import FrictionLaw, as_law
from .result import RelaxationResult

#: the engines of :func:`relaxation_stress`: adaptive Chebyshev panels, or one fixed grid
ENGINES = ("exact", "grid")

MAX_POINTS = 10_000_000


def _default_grid(t_end: float, n: int) -> NDArray[np.float64]:
    """t̂ = 0 and n - 1 times geometric from 1e-5·t_end (linear if that underflows)."""
    if 1e-5 * t_end > 0:  # (scaled after: geomspace up to t_end itself overflows near 1.8e308)
        return np.concatenate([[0.0], np.geomspace(1e-5, 1.0, n - 1) * t_end])
    return np.linspace(0.0, t_end, n)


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
        beyond it (exponential tail).
    n : int
        Points on the output grid: t̂ = 0 and n - 1 geometric from
        1e-5·t_end, which resolves the fast initial drop and the slow tail;
        each jump adds two rows at its time (one on either branch).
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
    """
    law = as_law(params)
    v0 = as_real(V0_hat, "V0_hat", "pulling velocity / V*", positive=True, finite=True)
    check_at_fold(at_fold)
    grid, t_end, n, c = _check_grid(law, times, t_end, n)

    sigma0 = float(law.stress(np.array([v0]))[0])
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
                grid = _default_grid(ev_t, n)
            else:
                grid = grid[grid <= ev_t]
            return _build(ctx, grid, IMPASSE, ev_t, ev_v, msg)
    if grid is None:
        grid = _default_grid(t_end, n)
        if jumps:  # a row on either side of each jump
            tj = np.array([j.t_hat for j in jumps])
            grid = np.sort(np.concatenate([grid, tj, tj]))
    v_end, _ = _invert(path, c, np.array([t_end]))
    msg = f"completed: relaxed to t_hat = {t_end:g}"
    if jumps:
        parts = "; ".join(f"V_hat {j.V_before:.6g} -> {j.V_after:.6g} at t_hat = {j.t_hat:.6g}"
                          for j in jumps)
        msg += (f" through {len(jumps)} fold{'s' if len(jumps) > 1 else ''} of the steady "
                f"law, the creep velocity jumping at constant stress ({parts})")
    return _build(ctx, grid, COMPLETED, t_end, float(v_end[0]), msg)




def _check_grid(law: FrictionLaw, times, t_end, n):
    """(grid or None, t_end, n, c) of :func:`relax`'s arguments, checked."""
    grid = None
    if times is not None:
        grid = as_real_array(times, "times", "output times / t*", lo=0.0, finite=True).ravel()
        if grid.size == 0 or np.any(np.diff(grid) < 0):
            raise ParameterError("times must be finite, >= 0 and non-decreasing")
        if t_end is None:
            t_end = max(float(grid[-1]), 1e-12)
    else:
        n = as_int(n, "n", "number of output points", lo=2, hi=MAX_POINTS)
    c = float(law.zero_velocity_slope())
    if not (c > 0 and math.isfinite(c)):
        raise SolverError(f"the friction law's zero-velocity slope c = {c!r} is not finite "
                          "and positive; the relaxation has no exponential tail")
    if t_end is None:
        t_end = max(50.0, 10.0 * c)
    t_end = as_real(t_end, "t_end", "last output time / t*", positive=True, finite=True)
    return grid, t_end, n, c


def _build(ctx, grid, event, ev_t, ev_v, msg) -> RelaxationResult:
    law, path, v0, sigma0, c, jumps, at_fold = ctx
    branch = np.zeros(grid.shape, dtype=np.int64)
    if event == RUNAWAY:
        v, s = np.array([v0]), np.array([sigma0])
    else:
        v, s = _invert(path, c, grid)
        at0 = grid == 0
        v[at0], s[at0] = v0, sigma0
        if jumps:
            tj = np.array([j.t_hat for j in jumps])
            branch = np.searchsorted(tj, grid, side="right").astype(np.int64)
            for k, j in enumerate(jumps):
                rows = np.flatnonzero(grid == j.t_hat)
                s[rows] = j.sigma_hat  # the stress is continuous: F(V_c) = F(V_b)
                v[rows] = j.V_after
                if rows.size >= 2:  # the first row at the jump is on the old branch
                    v[rows[0]], branch[rows[0]] = j.V_before, k
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(v))):
        raise SolverError("non-finite stress or velocity on the relaxation path")
    return RelaxationResult(
        t_hat=grid, sigma_hat=s, V_hat=v, branch=branch, V0_hat=v0, sigma0_hat=sigma0,
        event=event, event_t_hat=float(ev_t), event_V_hat=float(ev_v), message=msg,
        decay_constant=c, jumps=jumps, law=law, _path=path, at_fold=at_fold,
    )



def relaxation_stress(V0_hat: float, params: StrongBondParams, t_hat: ArrayLike, *,
                      engine: str = "grid", at_fold: str = "jump",
                      F: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """σ̂c at times *t_hat* after a stop from *V0_hat* (Eqs 43-45), by either engine.

    Parameters
    ----------
    V0_hat : float
        Pull velocity before the stop, V0/V*, dimensionless, > 0.
    params : StrongBondParams
        Model parameters.
    t_hat : array_like
        Times since the stop, t/t*, dimensionless, >= 0 and increasing.
    engine : {"grid", "exact"}
        ``"grid"`` (default): one fixed 768-point Hermite grid in ln V̂
        (:mod:`softbond.relaxation.grid`; about 0.5 ms a curve, within ~1e-7
        of the exact one, and smooth in the parameters, as a fit needs);
        ``"exact"``: :func:`relax`'s adaptive Chebyshev panels.
    at_fold : {"jump", "stop"}
        At a fold: jump to the slow branch (default) or end in an impasse.
    F : ndarray, optional
        Grid engine only: σ̂0 already evaluated on
        :func:`velocity_grid` (V0_hat), so that several curves share one
        call of the friction law.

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
    t = np.asarray(t_hat, dtype=np.float64)
    if engine == "grid":
        if F is None:
            F = np.asarray(steady_stress(_grid.velocity_grid(V0_hat), params), dtype=np.float64)
        return _grid.relaxation_from_grid(V0_hat, params, t, F, at_fold=at_fold)
    if engine != "exact":
        raise ParameterError(f"engine must be one of {', '.join(ENGINES)}; got {engine!r}")
    t_end = float(t[-1]) if t.size else 0.0
    r = relax(V0_hat, params, t_end=t_end if t_end > 0 else None, at_fold=at_fold)
    if r.event != COMPLETED:
        raise RelaxationEnded(r.event, r.event_t_hat, V0_hat)
    return np.asarray(r.sigma_at(t), dtype=np.float64)
