"""rate_state: the RSF parameters implied by the bond population."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._checks import as_int, as_real
from ..dynamics import DEFAULT_DT
from ..dynamics._args import _check_params, check_kappa
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..steady import steady_stress_slope
from .fit import fit_steps
from .integrator import STATE_LAWS, check_law
from .result import RateStateResult, check_system
from .steps import DEFAULT_STEPS, WINDOW_SLIP, check_steps, velocity_step


def rate_state(params: StrongBondParams | None, V_hat: float, kappa: float, *,
               steps: Sequence[float] = DEFAULT_STEPS, laws: Sequence[str] = STATE_LAWS,
               joint: bool = False, duration: float | None = None, n_points: int = 400,
               window_slip: float = WINDOW_SLIP, dt: float = DEFAULT_DT, system: Any = None,
               kappa_c: float | None = None, profiles: bool = True,
               callback: Callable[[int, int], None] | None = None) -> RateStateResult:
    """Rate-and-state friction parameters A, B, D_c implied by the bond model.

    Runs velocity steps of the full time-dependent model (population balance
    Eq 3 coupled to the block of stiffness κ, :func:`softbond.simulate`) from
    steady sliding at V̂, and fits each with the RSF law
    σ̂ = σ̂_ref + A ln(V/V̂) + B ln(V̂θ/D_c) under the Dieterich (aging) and
    Ruina (slip) state laws, loaded through the same spring
    dσ̂/dt̂ = κ(V_lp - V) (see :mod:`softbond.rsf.integrator`).

    Parameters
    ----------
    params : StrongBondParams or None
        The bond parameters (None: the base set).
    V_hat : float
        Steady velocity before each step, dimensionless, > 0.
    kappa : float
        κ = K_b/(M N0), dimensionless, > 0 (the full model and the RSF slider
        share it). In a velocity-weakening regime it must exceed the critical
        stiffness, or the steps stick-slip.
    steps : sequence of float
        Step factors V_after/V̂; default up and down by e and by 10.
    laws : sequence of {"aging", "slip"}
    joint : bool
        Also fit all steps together with one (A, B, D_c) per law. Off by
        default: the bond model's steady law is not RSF's straight line in
        ln V over a factor 100, so one parameter set fits the steps of both
        directions badly and can land on a degenerate optimum (huge D_c); its
        rms, beside the single steps', says so.
    duration : float, optional
        Run length of each step, τ_w (default: 100 slip units at the slower
        velocity and ten spring loading times, whichever is longer).
    n_points : int
        Samples of each step kept for the fit, uniform in time over the fit
        window.
    window_slip : float
        Load-point displacement after each step that the fit sees, in
        k_BT/(λ_w M) (default 100, some 50 D_c; the window always holds the
        whole transient). The RSF form does not fit a bond population exactly,
        so A, B and D_c depend somewhat on this weighting, and A - B approaches
        the steady law's value as the window grows.
    dt : float
        Resolution of the cohort solver.
    system : PhysicalSystem, optional
        Physical scales: the table then gives A, B in Pa, D_c in m and
        (B - A)/D_c in Pa/m (to compare with K_b).
    kappa_c : float, optional
        The full model's critical stiffness at V̂ (from the linear-stability
        analysis), dimensionless; the table then gives (B - A)/D_c / κ_c.
    profiles : bool
        Profile-likelihood intervals (most of the cost); False gives NaN
        intervals.
    callback : callable, optional
        ``callback(done, total)`` after each run and fit.

    Returns
    -------
    RateStateResult

    Raises
    ------
    ParameterError
        On bad arguments.
    SolverError
        If a full-model run fails (e.g. a step that stick-slips wildly).
    """
    p = _check_params(params)
    V = as_real(V_hat, "V_hat", "sliding velocity", positive=True, finite=True)
    kappa = check_kappa(kappa)
    ratios = check_steps(steps)
    if isinstance(laws, str):
        laws = (laws,)
    laws = tuple(dict.fromkeys(check_law(law) for law in laws))
    if not laws:
        raise ParameterError("laws: name at least one state law ('aging', 'slip')")
    n_points = as_int(n_points, "n_points", "samples per step", lo=20, hi=100_000)
    if kappa_c is not None:
        kappa_c = as_real(kappa_c, "kappa_c", "the full model's critical stiffness",
                          positive=True, finite=True)
    system = check_system(system)
    total = len(ratios) * (1 + len(laws)) + (len(laws) if joint and len(ratios) > 1 else 0)
    done = 0

    def tick():
        nonlocal done
        done += 1
        if callback is not None:
            callback(done, total)

    runs = []
    for r in ratios:
        runs.append(velocity_step(p, V, r, kappa, duration=duration, n_points=n_points,
                                  window_slip=window_slip, dt=dt))
        tick()
    fits = []
    for law in laws:
        for s in runs:
            fits.append(fit_steps([s], law, kappa, with_profiles=profiles))
            tick()
    chi = {law: sum(f.chisqr for f in fits if f.law == law) for law in laws}
    if joint and len(runs) > 1:
        for law in laws:
            fits.append(fit_steps(runs, law, kappa, with_profiles=profiles))
            tick()
    better = min(chi, key=chi.get)
    slope = float(V * np.asarray(steady_stress_slope(V, p)))
    return RateStateResult(params=p, V_hat=V, kappa=kappa, steps=tuple(runs),
                           fits=tuple(fits), steady_log_slope=slope, better_law=better,
                           system=system, kappa_c=kappa_c)
