"""The steady sliding state of the strong bond model (the paper's Eqs 11-42).

At steady sliding speed :math:`\\hat V` a bond of age :math:`\\hat a` (in
units of τ_w) carries the force :math:`\\hat f = \\hat V(\\hat a - \\hat γ)`
and ruptures at the rate

.. math::

    k(\\hat a) = u_w e^{\\hat f}\\ (\\hat a < t_{wsw}), \\qquad
    k(\\hat a) = u_s τ_{ws} e^{\\hat f/λ_{ws}}\\ (\\hat a > t_{wsw}),

so it survives to age â with probability
:math:`g(\\hat a) = \\exp(-\\int_0^{\\hat a} k)`. With
:math:`\\hat I = \\int_0^\\infty g` and :math:`\\hat J = \\int_0^\\infty \\hat a g`,

.. math::

    N/N_0 = \\hat I/(1+\\hat I), \\qquad
    \\hat σ_0(\\hat V) = \\hat V \\hat J/(1 + \\hat I)

(docs/model.md §4, "Steady sliding"). :func:`steady_stress` uses the closed form in
E1 and G1 written with scaled functions in log space, so it holds from
V̂ = 1e-300 to beyond 1e5 without overflow; ``method="quadrature"``
integrates the survival function directly instead (slow; the independent
check).

Layout: :mod:`._common` (checks, rest integrals, the one ln(e^x - 1)),
:mod:`._closed` (the closed form and its compiled kernels),
:mod:`.quadrature` (direct quadrature, the independent check),
:mod:`.state` (stress, slope, state, survival) and :mod:`.extrema`.
"""

from __future__ import annotations

# the package's names as before the split (softbond.steady.<name>); the private
# helpers live in their modules (softbond.steady._closed._closed_scalar, ...).
# __all__ is the steady law's public API, and softbond.__all__ takes it whole.
from ._closed import closed_form_stress as closed_form_stress
from ._common import log_expm1 as log_expm1
from ._common import log_expm1_array as log_expm1_array
from ._common import rest_integrals as rest_integrals
from .extrema import StressExtremum, steady_extrema, stress_maximum
from .state import (
    SteadyState,
    steady_state,
    steady_stress,
    steady_stress_slope,
    zero_velocity_slope,
)
from .state import closed_form_slope as closed_form_slope
from .state import survival_log as survival_log

__all__ = [
    "SteadyState",
    "StressExtremum",
    "steady_extrema",
    "steady_state",
    "steady_stress",
    "steady_stress_slope",
    "stress_maximum",
    "zero_velocity_slope",
]
