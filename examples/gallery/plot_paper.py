"""
Reproduce the paper
===================

Singh & Juvekar's Figs 1-6 are quasi-steady relaxations of the stress
σ̂c = σc/σ* after the puller stops, each figure varying one bond parameter.
:func:`softbond.paper.paper_figures` computes all six with the paper's
γ̂ = 0.1895 and judges each stated trend; here two of them are drawn, and
Fig 7 (gelatin on glass) in physical units.
"""

import matplotlib.pyplot as plt

import softbond as sb
from softbond.paper import gelatin_figure, paper_figures

figures = paper_figures(n=200)
for f in figures:
    print(f"Fig {f.number} ({f.title}): {f.verdict}; {f.headline}")

# %%
# Figs 2 and 3 on a log time axis: each curve is a :class:`softbond.RelaxationResult`.
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
for ax, f in zip(axes, [figures[1], figures[2]], strict=True):
    for label, r in zip(f.labels, f.results, strict=True):
        ax.semilogx(r.t_hat[1:], r.sigma_hat[1:], label=label)
    ax.set_title(f"Fig {f.number}: {f.title}", fontsize=10)
    ax.set_xlabel(r"time since stop $\hat t = t/t^*$")
    ax.set_ylabel(r"stress $\hat\sigma_c$")
    ax.legend(frameon=False, fontsize=8)

# %%
# Fig 7: the ``gelatin-5pct`` experiment (σ* = 1.77 kPa, V* = 0.243 mm/s,
# K_b = 230 kPa/m, V0 = 0.37 mm/s). With the physical system the same
# result plots in seconds and pascals.
g = gelatin_figure(t_end_s=60.0, n=300)
e = sb.experiment("gelatin-5pct")
g.result.plot(system=e.system)
