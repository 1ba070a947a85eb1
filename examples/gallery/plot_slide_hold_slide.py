"""
Slide-hold-slide and static friction
====================================

The time-dependent model (:func:`softbond.simulate`) follows the bond
population through any protocol. After steady sliding at V̂, the puller
holds for a time t_h, then slides again: the stress overshoots the steady
friction σ̂0(V̂), and the overshoot — the static friction — grows with the
hold time as bonds age and turn strong.
"""

import numpy as np

import softbond as sb

p = sb.StrongBondParams()                      # the paper's base set
hold_times = np.geomspace(1.0, 100.0, 5)       # hold durations, tau_w
series = sb.slide_hold_slide(1.0, hold_times, p, kappa=0.1, dt=0.02)
series

# %%
# Peak stress on re-sliding and the peak minus the steady stress:
series.plot()

# %%
# One hold in detail: stress, velocities and bond fractions through
# slide (from the steady state), hold and re-slide.
sim = sb.simulate([sb.hold(30.0), sb.slide(1.0, 40.0)], p, kappa=0.1,
                  initial="steady", initial_V_hat=1.0, dt=0.02)
sim.plot()
