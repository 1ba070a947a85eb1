"""Velocity steps of the full time-dependent model (the data an RSF fit reads)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_real, as_real_array
from .._results import FloatArray, ResultRepr
from ..dynamics import DEFAULT_DT, simulate, slide
from ..errors import ParameterError, warn
from ..inputs.params import StrongBondParams
from ..steady import steady_stress

#: The issue's steps: up and down by a factor e and a factor 10.
DEFAULT_STEPS = (math.e, 10.0, 1.0 / math.e, 0.1)


@dataclass(frozen=True)
class VelocityStep(ResultRepr):
    """The full model's response to a step of the puller velocity.

    The block slides steadily at V̂ (population and spring in steady state);
    at t̂ = 0 the puller's velocity jumps to r V̂.

    Attributes
    ----------
    ratio : float
        Step factor r = V_after/V_before, dimensionless.
    V_before, V_after : float
        Puller velocities before and after, dimensionless.
    t_hat : ndarray
        Sample times after the step, τ_w: uniform (as a load-point displacement
        record) over the fit window (:func:`fit_window`: a load-point travel of
        ``window_slip``, and at least 1.5 times the transient's decay to 1%).
    delta_sigma_hat : ndarray
        σ̂(t̂) - σ̂(0) of the full model (Eq 3 with the block), dimensionless.
    steady_change : float
        σ̂0(r V̂) - σ̂0(V̂) from the steady law (Eq 42), dimensionless: where
        *delta_sigma_hat* must end.
    settle_error : float
        |Δσ̂(end of run) - steady_change| / max(|steady_change|, 1e-12): how far
        from steady sliding the run ended (small when it was long enough).
    """

    ratio: float
    V_before: float
    V_after: float
    t_hat: FloatArray
    delta_sigma_hat: FloatArray
    steady_change: float
    settle_error: float

    @property
    def secant_slope(self) -> float:
        """[σ̂0(rV̂) - σ̂0(V̂)]/ln r, dimensionless: the A - B a steady RSF law
        through both steady states has (→ V̂ dσ̂0/dV̂ as r → 1)."""
        return self.steady_change / math.log(self.ratio)

    def _repr_title(self) -> str:
        return (f"velocity step x{self.ratio:.4g} from V_hat = {self.V_before:.4g}, "
                f"{self.t_hat.size} samples")

    def to_dict(self) -> dict[str, Any]:
        return {"ratio": self.ratio, "V_before": self.V_before, "V_after": self.V_after,
                "t_hat": self.t_hat, "delta_sigma_hat": self.delta_sigma_hat,
                "steady_change": self.steady_change, "settle_error": self.settle_error}


def check_steps(steps: Sequence[float] | float) -> tuple[float, ...]:
    """Step factors: positive, finite, not 1, none repeated."""
    r = np.atleast_1d(as_real_array(steps, "steps", "velocity step factors V_after/V_before",
                                    positive=True, finite=True))
    if r.ndim != 1 or r.size == 0:
        raise ParameterError("steps must be a non-empty list of velocity step factors > 0")
    if np.any(np.abs(np.log(r)) < 1e-6):
        raise ParameterError(f"steps: a factor of 1 is no step (|ln r| must be >= 1e-6); "
                             f"got {r.tolist()}")
    if np.unique(r).size != r.size:
        raise ParameterError(f"steps: a factor is given twice; got {r.tolist()}")
    return tuple(float(x) for x in r)


def default_duration(V_hat: float, ratio: float, kappa: float, sigma_max: float) -> float:
    """Length of a step run, τ_w: 100 units of slip at the slower velocity (some
    tens of D_c) and ten spring loading times σ̂0/(κ V̂), whichever is longer."""
    v = min(V_hat, ratio * V_hat)
    return max(100.0 / v, 10.0 * sigma_max / (kappa * v))


#: Default load-point displacement recorded after each step (the fit window), in
#: k_BT/(λ_w M): some 50 D_c, as an RSF experiment records tens of D_c per step.
WINDOW_SLIP = 100.0
#: The window always holds the transient: until it has decayed below this fraction
#: of its largest excursion from the new steady state, times WINDOW_FACTOR.
SETTLE_FRACTION = 0.01
WINDOW_FACTOR = 1.5


def fit_window(t: np.ndarray, delta_sigma: np.ndarray, change: float, V_after: float,
               window_slip: float = WINDOW_SLIP) -> float:
    """End of the fit window, τ_w: the time for the load point to travel
    *window_slip*, but at least WINDOW_FACTOR times the last time at which
    |Δσ̂ - change| exceeds SETTLE_FRACTION of its largest value; at most the run."""
    dev = np.abs(delta_sigma - change)
    big = np.flatnonzero(dev > SETTLE_FRACTION * dev.max())
    settle = float(t[-1]) if big.size and big[-1] + 1 >= t.size else \
        (WINDOW_FACTOR * float(t[big[-1] + 1]) if big.size else 0.0)
    return float(min(t[-1], max(settle, window_slip / V_after)))


def velocity_step(params: StrongBondParams, V_hat: float, ratio: float, kappa: float, *,
                  duration: float | None = None, n_points: int = 400,
                  window_slip: float = WINDOW_SLIP, dt: float = DEFAULT_DT,
                  **solver_options: Any) -> VelocityStep:
    """Run one velocity step of the full model (:func:`softbond.simulate`).

    Parameters
    ----------
    params : StrongBondParams
    V_hat : float
        Velocity before the step, dimensionless, > 0.
    ratio : float
        Step factor, > 0, ≠ 1.
    kappa : float
        κ = K_b/(M N0), dimensionless, > 0.
    duration : float, optional
        Run length after the step, τ_w (default :func:`default_duration`).
    n_points : int
        Samples kept for the fit (uniform over the fit window).
    window_slip : float
        Load-point displacement of the fit window, k_BT/(λ_w M), > 0.
    dt : float
        Resolution of the cohort solver.
    **solver_options
        Passed to :func:`softbond.simulate` (default ``method="direct"``: the
        population is out of quasi-steady state throughout a step).
    """
    V2 = V_hat * ratio
    s1, s2 = (float(steady_stress(v, params)) for v in (V_hat, V2))
    window_slip = as_real(window_slip, "window_slip", "load-point travel of the fit window",
                          positive=True, finite=True)
    if duration is None:
        duration = max(default_duration(V_hat, ratio, kappa, max(s1, s2)),
                       window_slip / V2)
    duration = as_real(duration, "duration", "step run length, tau_w", positive=True,
                       finite=True)
    opts = {"method": "direct", **solver_options}
    sim = simulate(slide(V2, duration), params, kappa=kappa, initial="steady",
                   initial_V_hat=V_hat, dt=dt, **opts)
    change = s2 - s1
    full = sim.sigma_hat - sim.sigma_hat[0]
    settle = abs(full[-1] - change) / max(abs(change), 1e-12)
    if settle > 1e-2:
        warn(f"velocity step x{ratio:.4g} from V_hat = {V_hat:.4g} (kappa = {kappa:.4g}): the "
             f"full model ended {settle:.2g} (relative) away from steady sliding at "
             f"{V2:.4g}; a longer duration, or kappa below the critical stiffness "
             "(stick-slip)?")
    t = np.linspace(0.0, fit_window(sim.t_hat, full, change, V2, window_slip), n_points)
    ds = np.interp(t, sim.t_hat, full)
    for a in (t, ds):
        a.setflags(write=False)
    return VelocityStep(ratio=float(ratio), V_before=float(V_hat), V_after=float(V2),
                        t_hat=t, delta_sigma_hat=ds, steady_change=change,
                        settle_error=float(settle))
