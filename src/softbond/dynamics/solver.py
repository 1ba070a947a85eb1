"""simulate: integrate the time-dependent model through a protocol."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from ..errors import ParameterError
from ..params import StrongBondParams
from ._args import _check_params, _positive, _real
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
             callback: Callable[[float, float], None] | None = None) -> Simulation:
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

    Returns
    -------
    Simulation

    Raises
    ------
    ParameterError
        On bad arguments.
    SolverError
        If a step cannot be solved (the message says where and why).
    """
    p = _check_params(params)
    segs = (protocol,) if isinstance(protocol, Segment) else tuple(protocol)
    if not segs or not all(isinstance(s, Segment) for s in segs):
        raise ParameterError("protocol must be a non-empty sequence of softbond Segment "
                             "(see softbond.slide, softbond.hold)")
    kappa = _positive(kappa, "kappa (block-to-bond stiffness ratio K_b/(M N0))")
    dt = _positive(dt, "dt (resolution, tau_w)")
    max_step = _positive(max_step, "max_step (tau_w)")
    min_step = _positive(min_step, "min_step (tau_w)")
    prune_tol = _positive(prune_tol, "prune_tol")
    max_stretch_step = _positive(max_stretch_step, "max_stretch_step")
    if initial not in _INITIAL_KINDS:
        raise ParameterError(f"initial must be one of {', '.join(_INITIAL_KINDS)}; "
                             f"got {initial!r}")
    if initial == "steady":
        if initial_V_hat is None:
            raise ParameterError("initial='steady' needs initial_V_hat (the sliding velocity)")
        initial_V_hat = _positive(initial_V_hat, "initial_V_hat (initial sliding velocity)")
    elif initial_V_hat is not None:
        raise ParameterError(f"initial_V_hat is only for initial='steady' (got initial="
                             f"{initial!r})")
    t_total = float(sum(s.duration for s in segs))
    snaps = sorted(_real(s, "snapshot_times") for s in snapshot_times)
    if snaps and (snaps[0] < 0 or snaps[-1] > t_total):
        raise ParameterError(f"snapshot_times must lie in [0, {t_total:g}] (the protocol's "
                             f"length in tau_w); got {snaps[0]:g} ... {snaps[-1]:g}")

    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise ParameterError(f"max_steps must be an integer >= 1; got {max_steps!r}")
    if isinstance(max_cohorts, bool) or not isinstance(max_cohorts, int) or max_cohorts < 1000:
        raise ParameterError(f"max_cohorts must be an integer >= 1000; got {max_cohorts!r}")
    it = _Integrator(p, kappa, dt, max_step, min_step, prune_tol, max_stretch_step, max_steps,
                     max_cohorts)
    it.start(initial, initial_V_hat)
    it.merge()
    it.enforce_cap()
    it.max_cohorts = it.nc
    rec = _Recorder()
    V0 = initial_V_hat if initial == "steady" else 0.0
    rec.add(it, V0, V0, -1)
    snapshots: list[AgeSnapshot] = []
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

    arr = rec.arrays()
    seg_col = arr[:, 9].astype(np.int64)
    V_nodes = _velocity_at_nodes(arr[:, 0], arr[:, 2], seg_col)
    return Simulation(
        t_hat=arr[:, 0], sigma_hat=arr[:, 1], V_hat=V_nodes, puller_V_hat=arr[:, 3],
        x_hat=arr[:, 4], bonds=arr[:, 5], strong_bonds=arr[:, 6], births=arr[:, 7],
        ruptures=arr[:, 8], segment=seg_col, kappa=kappa, params=p, protocol=segs,
        initial=initial, initial_V_hat=initial_V_hat, dt=dt, snapshots=tuple(snapshots),
        stats={"steps": it.steps, "rejected_steps": it.rejected,
               "newton_iterations": it.newton, "max_cohorts": it.max_cohorts,
               "final_cohorts": it.nc, "pruned_bonds": it.pruned,
               "forced_merges": it.forced_merges},
    )
