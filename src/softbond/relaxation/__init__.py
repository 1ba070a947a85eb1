"""Quasi-steady stress relaxation after the puller stops (the paper's Eqs 43-45).

With the bonds always at the steady age distribution of the current creep
velocity, the stress is the steady friction law at that velocity,
:math:`\\hat σ_c(\\hat t) = F(\\hat V_c(\\hat t))` with :math:`F = \\hat σ_0`,
and the block unloads as :math:`d\\hat σ_c/d\\hat t = -\\hat V_c` (Eq 45),
from :math:`\\hat V_c(0) = \\hat V_0`. The problem is autonomous and
one-dimensional, so it is a quadrature (docs/model.md). With w = ln V̂ and
g(w) = F(e^w) e^{-w},

.. math::

    \\hat t(w) = \\int_{w}^{w_0} F'(e^s)\\,ds
      = g(w_0) - g(w) + \\int_{w}^{w_0} g(s)\\,ds ,
    \\qquad F'(e^w) = g'(w) + g(w) .

Method: from w0 = ln V̂0 downwards, g is represented on adaptive panels by
16-point Chebyshev interpolants (panel width halved until the last
coefficients fall below 1e-14 of the largest; F is analytic in w, so this is
spectrally accurate). t̂(w), its antiderivative and F' then follow exactly
from the series; σ̂c at any time is found by safeguarded Newton inversion of
t̂(w) on the panel that holds it, and σ̂c = g(w) e^w. Where F' ≤ 0 at V̂0
itself the quasi-steady solution does not exist: a **runaway** (steady
sliding before the stop is unstable for a soft block; the time-dependent
model, :func:`softbond.simulate`, shows the stick-slip instead). Where F'
reaches 0 further down (a local minimum V̂_b of F: a **fold**, located as a
root of the series of F'), σ̂ keeps falling at the rate V̂_b and the only
quasi-steady states below F(V̂_b) lie on the lower rising branch: V̂ jumps
at constant stress to the largest V̂_c < V̂_b with F(V̂_c) = F(V̂_b) (the
first crossing of the Chebyshev series of F below the fold, polished by
Newton steps on F itself), and the panels go on from V̂_c with
t̂ adding ∫F'/v dv along the new branch (:class:`FoldJump`; docs/model.md §6
"Quasi-steady relaxation"). The stress is continuous, the velocity is not.
``at_fold="stop"`` ends there instead, as an **impasse**.

Late times: F ≈ c V̂, so σ̂c ≈ C e^{-t̂/c} with c = lim F/V̂
(:func:`softbond.zero_velocity_slope`); beyond the last panel the solution is
continued by that exponential (exact once V̂ is below ~1e-250, where F is
linear to rounding).

Where things are: :mod:`.front` (:func:`relax`, :func:`relaxation_stress`,
:func:`relaxation_stresses`: the one front), :mod:`.events` (the event
vocabulary :data:`EVENTS`, :class:`FoldJump`, :class:`RelaxationEnded`),
:mod:`.result` (:class:`RelaxationResult`), :mod:`.laws` (:class:`FrictionLaw`,
:class:`BondFrictionLaw`), :mod:`._path` (the panels, folds and jumps, built
in one compiled pass), :mod:`.exact` (the path as an object, its inversion
and tail) and :mod:`._chebyshev` (the compiled Chebyshev routines the
kernels need).
"""

from __future__ import annotations

from .events import AT_FOLD, EVENTS, FoldJump, RelaxationEnded
from .front import (
    ENGINES,
    MAX_POINTS,
    relax,
    relaxation_stress,
    relaxation_stresses,
    velocity_grid,
)
from .laws import BondFrictionLaw, FrictionLaw
from .result import RelaxationResult

__all__ = [
    "AT_FOLD",
    "ENGINES",
    "EVENTS",
    "MAX_POINTS",
    "BondFrictionLaw",
    "FoldJump",
    "FrictionLaw",
    "RelaxationEnded",
    "RelaxationResult",
    "relax",
    "relaxation_stress",
    "relaxation_stresses",
    "velocity_grid",
]
