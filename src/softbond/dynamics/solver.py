"""simulate: integrate the time-dependent model through a protocol."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from .. import _budget
from .._checks import as_int, as_real_array
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ._args import _check_params, _positive, check_kappa
from .hybrid import run_hybrid
from .integrator import (
    _INITIAL_KINDS,
    DEFAULT_DT,
    _Integrator,
    _Recorder,
    _run_leg,
    _velocity_at_nodes,
)
from .results import AgeSnapshot, Simulation
from .segments import Segment


def simulate(protocol: Sequence[Segment] | Segment, params: StrongBondParams | None = None, *,
             kappa: float, initial: str = "rest", initial_V_hat: float | None = None,
             dt: float = DEFAULT_DT, max_step: float = 5.0, min_step: float = 1e-13,
             prune_tol: float = 1e-17, max_stretch_step: float = 0.5,
             snapshot_times: Iterable[float] = (), max_steps: int = 5_000_000,
             max_cohorts: int = 200_000,
             callback: Callable[[float, float], None] | None = None,
             method: str = "auto", tol: float = 1e-4, progress: bool = False) -> Simulation:
    """Integrate the time-dependent strong bond model (Eq 3) through a protocol.

    Parameters
    ----------
    protocol : Segment or sequence of Segment
        Legs of the puller's motion (:func:`slide`, :func:`hold`), in order.
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    kappa : float
        κ = K_b/(M N0) = τ_w/t*, dimensionless, > 0: the block's stiffness
        against the bonds'. The quasi-steady model is κ → 0.
    initial : {"rest", "empty", "steady"}
        The population at t̂ = 0: ``"rest"``, the steady distribution at
        V̂ = 0 (unstretched, σ̂ = 0); ``"empty"``, no bonds (fresh contact);
        ``"steady"``, steady sliding at *initial_V_hat* with the block
        loaded to σ̂0.
    initial_V_hat : float, optional
        Velocity of the initial steady sliding, dimensionless, > 0.
    dt : float
        Resolution, τ_w at unit velocity (see the module notes); the error
        is O(dt²). The default gives ~1e-5 relative in steady sliding.
    max_step, min_step : float
        Bounds on the time step, τ_w. A step that cannot be solved even at
        *min_step* raises :class:`SolverError`.
    prune_tol : float
        Cohorts with fewer bonds than this (fraction of N0) are dropped and
        counted as ruptured.
    max_stretch_step : float
        Largest base displacement per step (robustness), dimensionless.
    snapshot_times : iterable of float
        Times (τ_w) at which to keep the age distribution
        (:class:`AgeSnapshot`); the steps are made to land on them.
    max_steps : int
        Give up (SolverError) after this many steps.
    max_cohorts : int
        Memory cap: above it, neighbouring cohorts are merged with
        progressively looser criteria (counted in ``stats["forced_merges"]``;
        the accuracy is then no longer O(dt²)).
    callback : callable, optional
        ``callback(t_hat, t_end)`` after every step (progress bars).
    method : {"auto", "direct", "hybrid"}
        ``"direct"``: the cohort solver throughout (cost grows like 1/κ for
        a relaxation to a given κ t̂). ``"hybrid"``: the cohort solver where
        the population is out of quasi-steady state and the quasi-steady
        law F'(V̂) dV̂/dt̂_relax = V̂_p - V̂ where Eq 5's measure and the
        measured stress lag say that is within *tol* (see
        :mod:`softbond.dynamics.hybrid`); its cost does not grow as κ → 0
        and ``error_sigma_hat`` bounds its difference from the direct method.
        ``"auto"`` (default): ``"hybrid"``, unless *snapshot_times* are
        asked for (they need the population itself: ``"direct"``). The
        hybrid falls back to the direct method wherever its error estimate
        would exceed *tol*, so it is never less accurate than that.
    tol : float
        Hybrid only: the largest error estimate allowed, as a fraction of
        the largest steady stress of the protocol (σ̂0 at its fastest
        velocity), > 0.
    progress : bool
        Show a progress bar (simulated time, τ_w) on stderr.

    Returns
    -------
    Simulation

    Raises
    ------
    ParameterError
        On bad arguments.
    SolverError
        If a step cannot be solved (the message says where and why).

    Examples
    --------
    A stop after steady sliding at V̂ = 5, held for 100 τ_w at κ = 0.01:

    >>> import softbond as sb
    >>> sim = sb.simulate([sb.hold(100.0)], sb.StrongBondParams(), kappa=1e-2,
    ...                   initial="steady", initial_V_hat=5.0)
    >>> sim.method, round(float(sim.t_hat[-1]), 1)
    ('hybrid', 100.0)
    >>> round(float(sim.sigma_hat[0]), 4), round(float(sim.sigma_hat[-1]), 4)
    (0.4048, 0.0561)
    """
    if progress:  # a bar on stderr, moved by the solver's callback
        from .._progress import progress_callback

        with progress_callback(None, unit="tau_w", desc="simulate", chain=callback) as cb:
            return simulate(protocol, params, kappa=kappa, initial=initial,
                            initial_V_hat=initial_V_hat, dt=dt, max_step=max_step,
                            min_step=min_step, prune_tol=prune_tol,
                            max_stretch_step=max_stretch_step, snapshot_times=snapshot_times,
                            max_steps=max_steps, max_cohorts=max_cohorts, callback=cb,
                            method=method, tol=tol)
    p, segs, opts = _check_options(protocol, params, locals())
    if method == "auto":  # (the hand-over covers the Hookean chain only)
        method = "direct" if opts["snaps"] or not p.is_hookean_sharp else "hybrid"
    if method == "hybrid":
        _check_params(p, hybrid=True)
    if method == "hybrid" and opts["snaps"]:
        raise ParameterError("snapshot_times need method='direct' (the hybrid does not keep "
                             "the population in its quasi-steady phases)")
    it = _Integrator(p, opts["kappa"], opts["dt"], opts["max_step"], opts["min_step"],
                     opts["prune_tol"], opts["max_stretch_step"], max_steps, max_cohorts)
    it.start(initial, opts["initial_V_hat"])
    it.merge()
    it.enforce_cap()
    it.max_cohorts = it.nc
    rec = _Recorder()
    V0 = opts["initial_V_hat"] if initial == "steady" else 0.0
    rec.add(it, V0, V0, -1)
    snapshots: list[AgeSnapshot] = []
    extra: dict = {}
    if method == "direct":
        _run_direct(it, rec, segs, opts["snaps"], snapshots, callback)
    else:
        extra = run_hybrid(it, rec, segs, p, V0, tol, callback)
    arr = rec.arrays()
    seg_col = arr[:, 9].astype(np.int64)
    qs = arr[:, 10] > 0
    groups = seg_col + (len(segs) + 1) * np.cumsum(np.r_[0, np.diff(qs.astype(int)) != 0])
    groups[0] = -1
    V_nodes = _velocity_at_nodes(arr[:, 0], arr[:, 2], groups)
    V_nodes[qs] = arr[qs, 2]
    stats = {"steps": it.steps, "rejected_steps": it.rejected,
             "newton_iterations": it.newton, "max_cohorts": it.max_cohorts,
             "final_cohorts": it.nc, "pruned_bonds": it.pruned,
             "forced_merges": it.forced_merges}
    stats.update(extra.get("stats", {}))
    return Simulation(
        t_hat=arr[:, 0], sigma_hat=arr[:, 1], V_hat=V_nodes, puller_V_hat=arr[:, 3],
        x_hat=arr[:, 4], bonds=arr[:, 5], strong_bonds=arr[:, 6], births=arr[:, 7],
        ruptures=arr[:, 8], segment=seg_col, kappa=opts["kappa"], params=p, protocol=segs,
        initial=initial, initial_V_hat=opts["initial_V_hat"], dt=opts["dt"],
        snapshots=tuple(snapshots), stats=stats, method=method,
        error_sigma_hat=extra.get("error"), quasi_steady=qs if method == "hybrid" else None,
        dense_phases=extra.get("dense", ()))


def _run_direct(it, rec, segs, snaps, snapshots, callback) -> None:
    t_total = float(sum(s.duration for s in segs))
    snap_i = 0
    while snap_i < len(snaps) and snaps[snap_i] <= 0.0:
        snapshots.append(it.snapshot())
        snap_i += 1
    t_start = 0.0
    for k, seg in enumerate(segs):
        t_end = t_start + seg.duration
        _run_leg(it, rec, seg, k, t_end, snaps, snap_i, snapshots, t_total, callback)
        snap_i = len(snapshots)
        t_start = t_end


def _check_options(protocol, params, a) -> tuple[StrongBondParams, tuple[Segment, ...], dict]:
    """Check simulate's arguments (``a``: its locals); return params, legs, options."""
    p = _check_params(params)
    segs = _check_protocol(protocol)
    o = {"kappa": check_kappa(a["kappa"]),
         "dt": _positive(a["dt"], "dt (resolution, tau_w)"),
         "max_step": _positive(a["max_step"], "max_step (tau_w)"),
         "min_step": _positive(a["min_step"], "min_step (tau_w)"),
         "prune_tol": _positive(a["prune_tol"], "prune_tol"),
         "max_stretch_step": _positive(a["max_stretch_step"], "max_stretch_step")}
    _budget.check_solver_accuracy(o["dt"], o["min_step"], o["prune_tol"])
    initial, initial_V_hat = a["initial"], a["initial_V_hat"]
    if not isinstance(initial, str) or initial not in _INITIAL_KINDS:
        raise ParameterError(f"initial must be one of {', '.join(_INITIAL_KINDS)}; "
                             f"got {initial!r}")
    if initial == "steady":
        if initial_V_hat is None:
            raise ParameterError("initial='steady' needs initial_V_hat (the sliding velocity)")
        initial_V_hat = _positive(initial_V_hat, "initial_V_hat (initial sliding velocity)")
    elif initial_V_hat is not None:
        raise ParameterError(f"initial_V_hat is only for initial='steady' (got initial="
                             f"{initial!r})")
    o["initial_V_hat"] = initial_V_hat
    t_total = float(sum(s.duration for s in segs))
    snaps = _check_snapshot_times(a["snapshot_times"])
    if snaps and (snaps[0] < 0 or snaps[-1] > t_total):
        raise ParameterError(f"snapshot_times must lie in [0, {t_total:g}] (the protocol's "
                             f"length in tau_w); got {snaps[0]:g} ... {snaps[-1]:g}")
    o["snaps"] = snaps
    # (an int64 bound: both reach compiled code)
    as_int(a["max_steps"], "max_steps", "most solver steps", lo=1, hi=2**62)
    as_int(a["max_cohorts"], "max_cohorts", "most cohorts kept", lo=1000, hi=2**62)
    if not isinstance(a["method"], str) or a["method"] not in ("auto", "direct", "hybrid"):
        raise ParameterError(f"method must be 'auto', 'direct' or 'hybrid'; got {a['method']!r}")
    tol = _positive(a["tol"], "tol (hybrid error tolerance, fraction of the steady stress)")
    if tol >= 1:
        raise ParameterError(f"tol (hybrid error tolerance) must be in (0, 1); got {tol!r}")
    return p, segs, o


def _check_protocol(protocol) -> tuple[Segment, ...]:
    """*protocol* (a Segment or a non-empty list/tuple of them) as a tuple, or
    ParameterError saying what was given."""
    if isinstance(protocol, Segment):
        return (protocol,)
    segs = tuple(protocol) if isinstance(protocol, (list, tuple)) else None
    if segs and all(isinstance(s, Segment) for s in segs):
        return segs
    if segs is None:
        got = "None" if protocol is None else f"{type(protocol).__name__} {protocol!r}"[:80]
    elif not segs:
        got = "an empty sequence"
    else:
        bad = next(s for s in segs if not isinstance(s, Segment))
        got = f"{type(bad).__name__} {bad!r}"[:80] + " among its legs"
    raise ParameterError("protocol must be a softbond Segment or a non-empty list of them "
                         f"(see softbond.slide, softbond.hold); got {got}")


def _check_snapshot_times(times) -> list[float]:
    """*times* (a sequence of times in τ_w, possibly empty) sorted, or ParameterError."""
    if isinstance(times, (list, tuple)) and not times:
        return []
    ok = isinstance(times, (list, tuple, range, np.ndarray))
    t = as_real_array(times, "snapshot_times", "times in tau_w", finite=True) if ok else None
    if t is None or t.ndim != 1:
        got = "None" if times is None else f"{type(times).__name__} {times!r}"[:80]
        raise ParameterError("snapshot_times must be a sequence of times in tau_w (a list or "
                             f"1-D array, e.g. [5.0]); got {got}")
    return sorted(t.tolist())
