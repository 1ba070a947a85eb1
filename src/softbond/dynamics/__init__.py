"""The time-dependent bond population coupled to the block (Eq 3, no
quasi-steady approximation).

Model (docs/model.md §7, "The time-dependent model"; all quantities dimensionless,
time :math:`\\hat t` in units of τ_w)
---------------------------------------------------------------------
Bonds form a population over age â. A bond born at time s, when the base
was at :math:`\\hat x_b(s)`, carries at time t̂ the stretch
:math:`Δ\\hat L = \\hat x_b(\\hat t) - \\hat x_b(s)` and the force
:math:`\\hat f = Δ\\hat L - \\hatγ \\hat V_c` with
:math:`\\hat V_c = d\\hat x_b/d\\hat t` the base velocity. Along each
characteristic (Eq 3)

.. math::

    \\frac{d\\hat n}{d\\hat t} = -k(\\hat a, \\hat f)\\,\\hat n,\\qquad
    k = u_w e^{\\hat f}\\ (\\hat a < t_{wsw}),\\quad
    k = u_s τ_{ws} e^{\\hat f/λ_{ws}}\\ (\\hat a > t_{wsw}),

with births :math:`\\hat n(0, \\hat t) = 1 - N(\\hat t)` (Eq 8). The
stress is :math:`\\hat σ = \\int \\hat n\\, Δ\\hat L\\, d\\hat a` and the
block closes the system: :math:`\\hat σ = κ(\\hat X_p - \\hat x_b)`, with
:math:`\\hat X_p` the puller position and :math:`κ = K_b/(M N_0) = τ_w/t^*`.
The relaxation time of the paper is :math:`\\hat t_{relax} = t/t^* = κ\\hat t`;
the quasi-steady model (Eqs 43-45) is the limit κ → 0 at fixed κ t̂.

Method
------
Cohort tracking along characteristics. Each step [t̂, t̂ + h]:

* the base moves on the chord :math:`\\hat x_b = x + Dτ/h`; the
  displacement D solves the force balance at t̂ + h by safeguarded Newton
  iteration (D enters through the stretch and, via γ̂V̂c = γ̂D/h, the
  rates);
* every cohort's density decays by the *exact* hazard integral along the
  chord (closed form; the weak-to-strong switch at age t_wsw split exactly);
* bonds born during the step fill ``nsub`` sub-cells of width ≤ δ (the age
  resolution), each placed at its cell midpoint and decayed exactly over
  the rest of the step; the birth rate 1 - N is interpolated across the
  step as :math:`b(τ) = (1-β)b(t̂) + βb(t̂+h)`,
  :math:`β = (1 - e^{-τ})/(1 - e^{-h})`, which is exact for a constant
  rupture rate and keeps 0 ≤ N ≤ 1 at any step;
* cohorts whose density falls below ``prune_tol`` are removed (their bonds
  counted as ruptured), and neighbouring cohorts born in very short steps
  are merged (mass and stress conserved exactly), so memory stays bounded.

**Order of accuracy: 2** in the resolution ``dt``. The chord, the midpoint
sub-cells and the birth interpolation are each second order. The step is the
smallest of :math:`\\mathrm{dt}\\sqrt{2\\min(1, \\barΔ)/|\\ddot x_b|}` (the
chord's deviation h²|ẍ_b|/8 kept below dt²/4 times the mean stretch
:math:`\\barΔ = \\hatσ/N`, capped at 1: rates go as e^Δ, the stress as Δ),
:math:`\\mathrm{dt}/\\sqrt{|\\ddot N|}`, twice the last step, ``max_step`` and
``max_stretch_step``/|V̂c|; the sub-cell width is
:math:`δ = 0.6\\,\\mathrm{dt}/\\max(1, u_w, u_sτ_{ws}, |\\hat V_c|)`. Every
length the method uses scales with ``dt``, and halving ``dt`` divides the
error by 4 (measured: 3.9-4.0 for steady sliding, 3-5 for a stop-and-relax
transient; ``tests/test_dynamics.py``). At rest or in
steady sliding nothing changes and the step grows to ``max_step``; in a
slip event the acceleration is large and it shrinks.

Bond conservation is exact by construction: N(t̂) - N(0) equals the
births minus the ruptures (pruned bonds included) to rounding.
"""

from __future__ import annotations

from ._args import KAPPA_MAX
from .holdslide import HoldSlideSeries, slide_hold_slide
from .integrator import DEFAULT_DT
from .results import AgeSnapshot, Simulation
from .segments import Segment, hold, slide
from .solver import simulate
from .validity import quasi_steady_validity, relaxation_validity

__all__ = [
    "DEFAULT_DT",
    "KAPPA_MAX",
    "AgeSnapshot",
    "HoldSlideSeries",
    "Segment",
    "Simulation",
    "hold",
    "quasi_steady_validity",
    "relaxation_validity",
    "simulate",
    "slide",
    "slide_hold_slide",
]
