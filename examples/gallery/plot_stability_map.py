"""
Stick-slip or steady sliding: the stability map
===============================================

A block of stiffness κ = K_b/(M N0) = τ_w/t* slides on the bond population
at a steady velocity V̂. :func:`softbond.stability` linearises the full
(time-dependent) model about steady sliding and finds the critical
stiffness κ_c(V̂): steady sliding is stable above it, and below it the block
oscillates at ω_c and grows into stick-slip (docs/model.md §7.1). κ_c is
positive exactly where the steady law σ̂0(V̂) falls, and it vanishes at the
law's extrema (dashed: maxima, dotted: minima).

Two sets are shown: the paper's base set with γ̂ = 0, whose stress peaks
near V̂ = 4.5, and the N-shaped u_s = 0.3 set of Fig 2, whose falling branch
between its maximum and minimum is the fold that quasi-steady relaxations
jump across. The second map is drawn again in SI units, on the gelatin
scales of the paper's Fig 7. In those units the critical block stiffness
K_b,c is of order 1e11 Pa/m, against the real block's 2.3e5 Pa/m.
"""

import matplotlib.pyplot as plt
import numpy as np

import softbond as sb
from softbond.plotting import plot_stability

base0 = sb.StrongBondParams(gamma_hat=0.0)
fold = sb.StrongBondParams(u_ws=1 / 0.3)
gelatin = sb.experiment("gelatin-5pct").system

r_base = sb.stability(np.logspace(-1, 2, 160), base0)
r_fold = sb.stability(np.logspace(-1, 1, 120), fold, system=gelatin)

fig = plt.figure(figsize=(13, 4), layout="constrained")
axes = fig.subplots(1, 3)
plot_stability(r_base, ax=axes[0], kappa=0.01)
axes[0].set_title(r"base set, $\hat\gamma = 0$")
plot_stability(r_fold, ax=axes[1:])
axes[1].set_title(r"$u_s = 0.3$ (a fold)")
axes[2].set_title("the same, gelatin scales (SI)")

for name, r, Vs in [("base, gamma = 0", r_base, (7.0, 8.0, 10.0)),
                    ("u_s = 0.3", r_fold, (0.45, 0.6, 0.8))]:
    at = sb.stability(Vs, r.params)
    for V, k, w in zip(Vs, at.kappa_c, at.omega_c, strict=True):
        print(f"{name}: V_hat = {V:g}: kappa_c = {k:.4g}, omega_c = {w:.4g} per tau_w, "
              f"period {2 * np.pi / w:.4g} tau_w")

# %%
# The onset, checked in the time domain
# -------------------------------------
# From steady sliding at V̂ = 8 (base set, γ̂ = 0), a 0.1% step of the
# puller's velocity: below κ_c the oscillation grows into stick-slip, above
# it the block settles, and at κ_c it keeps the period 2π/ω_c.

V = 8.0
r = sb.stability(V, base0)
kc, period = float(r.kappa_c), float(r.period)
fig2, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
for factor, style in [(0.7, "C3-"), (1.0, "k-"), (1.4, "C0-")]:
    sim = sb.simulate(sb.slide(V * 1.001, 10 * period), base0, kappa=factor * kc,
                      initial="steady", initial_V_hat=V, method="direct")
    ax.plot(sim.t_hat / period, sim.V_hat / V - 1.001, style, lw=1.2,
            label=rf"$\kappa$ = {factor:g} $\kappa_c$")
ax.set_yscale("symlog", linthresh=1e-4)
ax.set_xlabel(r"time / $(2\pi/\omega_c)$")
ax.set_ylabel(r"$\hat V_b/\hat V - 1.001$")
ax.legend(frameon=False)
plt.show()
