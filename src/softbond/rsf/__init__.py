"""Rate-and-state (RSF) friction from the bond population, and healing.

(The package is ``rsf`` so that ``softbond.rate_state`` stays the function.)

Friction people describe sliding by rate-and-state laws (Dieterich, Ruina):
σ = σ_ref + A ln(V/V_ref) + B ln(V_ref θ/D_c). This package asks which A, B
and D_c the strong bond model implies:

* :mod:`.integrator` — a small RSF spring-slider integrator (aging and slip
  state laws, the same spring dσ̂/dt̂ = κ(V_lp - V) as the full model);
* :mod:`.steps` — velocity steps of the full time-dependent model
  (:func:`softbond.simulate`);
* :mod:`.fit` — the least-squares RSF fit of the steps with profile
  intervals (:mod:`softbond.fitting.profile`);
* :mod:`.api` — :func:`rate_state`, the front, and :class:`RateStateResult`
  (:mod:`.result`);
* :mod:`.healing` — slide-hold-slide peaks against log t_hold across κ
  (:func:`healing`), and the stiffness below which there is no peak.

Units are the time-dependent model's: time τ_w, slip k_BT/(λ_w M), stress σ*,
velocity V*_w; κ and (B - A)/D_c are both in units of M N0.
"""

from .api import rate_state
from .fit import RSFFit, fit_steps
from .healing import DEFAULT_HOLDS, HealingResult, healing, healing_rate, peak_threshold
from .integrator import STATE_LAWS, rsf_steady_stress, rsf_step
from .result import RateStateResult
from .steps import DEFAULT_STEPS, WINDOW_SLIP, VelocityStep, fit_window, velocity_step

__all__ = [
    "DEFAULT_HOLDS",
    "DEFAULT_STEPS",
    "STATE_LAWS",
    "WINDOW_SLIP",
    "HealingResult",
    "RSFFit",
    "RateStateResult",
    "VelocityStep",
    "fit_steps",
    "fit_window",
    "healing",
    "healing_rate",
    "peak_threshold",
    "rate_state",
    "rsf_steady_stress",
    "rsf_step",
    "velocity_step",
]
