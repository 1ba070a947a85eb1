"""
The quasi-steady model against the full model
=============================================

:func:`softbond.relax` assumes the bonds sit at the steady age distribution
of the current creep velocity (the paper's Eq 4). :func:`softbond.simulate`
solves the full population balance instead; it depends on one more number,
κ = K_b/(M N0), and approaches the quasi-steady relaxation as κ → 0, on the
relaxation time t̂ = κ × (time in τ_w). ``method="direct"`` asks for the
cohort solver throughout (the default hybrid would hand over to the
quasi-steady law where its error estimate allows).
"""

import matplotlib.pyplot as plt
import numpy as np

import softbond as sb

p = sb.StrongBondParams()
V0 = 5.0
qs = sb.relax(V0, p, t_end=5.0)

fig, (ax, axd) = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
ax.plot(qs.t_hat, qs.sigma_hat, "k-", lw=2, label="quasi-steady (relax)")
for kappa, style in [(1e-2, "C3--"), (1e-3, "C0-.")]:
    sim = sb.simulate([sb.hold(5.0 / kappa)], p, kappa=kappa, initial="steady",
                      initial_V_hat=V0, dt=0.02, method="direct")  # the cohort solver
    t = sim.t_relax                                   # kappa t_hat = t/t*
    ax.plot(t, sim.sigma_hat, style, label=rf"full model, $\kappa$ = {kappa:g}")
    diff = np.abs(sim.sigma_hat - qs.sigma_at(t)) / qs.sigma0_hat
    axd.semilogy(t[1:], diff[1:], style, label=rf"$\kappa$ = {kappa:g}")
    print(f"kappa = {kappa:g}: max |difference| = {diff.max():.2%} of sigma0")
ax.set_xlabel(r"time since stop $\hat t = t/t^*$")
ax.set_ylabel(r"stress $\hat\sigma$")
ax.legend(frameon=False)
axd.set_xlabel(r"$\hat t$")
axd.set_ylabel(r"$|\hat\sigma - \hat\sigma_c| / \hat\sigma_0$")
axd.legend(frameon=False)
