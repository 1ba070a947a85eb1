"""Linear stability of steady sliding in the time-dependent model: when does a
block on a bond population stick-slip? (docs/model.md §7.1)

The block is a spring, dσ̂/dt̂ = κ(V̂_p − V̂_b) (time in τ_w, κ = K_b/(M N0) =
τ_w/t*), on the population of Eq 3. A perturbation δV e^{st} of the base
velocity about steady sliding at V̂ changes the stress by Z(s) δV, with Z
the population's stress response (:func:`stress_response`, by quadrature
over the steady age distribution: stretch, hazard and force of each bond
linearised, births through 1 − N). The spring closes it: χ(s) = Z(s) + κ/s
= 0 (:func:`characteristic_function`). Steady sliding is stable above the
critical stiffness κ_c(V̂) and starts to oscillate at ω_c below it
(:func:`stability`, a :class:`StabilityResult` whose ``.plot()`` draws the
stability map).

Layout: :mod:`.population` (the seam: :class:`AgePopulation`, the steady age
distribution on a panel grid, and the paper's Hookean sharp model),
:mod:`.response` (Z(s)), :mod:`.critical` (κ_c, ω_c) and :mod:`.result`.
Another force law or a gradual transition enters as another
:class:`AgePopulation` builder.
"""

from __future__ import annotations

from .population import AgePopulation, hookean_sharp_population
from .response import characteristic_function, stress_response
from .result import StabilityResult, stability

__all__ = [
    "AgePopulation",
    "StabilityResult",
    "characteristic_function",
    "hookean_sharp_population",
    "stability",
    "stress_response",
]
