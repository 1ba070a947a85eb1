"""
Finite extensibility and a gradual transition (PDMS-like chains)
================================================================

The paper's chains are Hookean and its bonds turn strong at one age. Its
closing section points at PDMS, whose short chains stiffen as they approach
full extension (FENE), and it names a gradual weak-to-strong transition as
the other concept. softbond computes both (``force_law``, ``x_max``,
``transition``, ``shape`` of :class:`softbond.StrongBondParams`; docs/model.md,
"The general model"). Here, on the paper's N-shaped set u_s = 0.3, three
questions: how finite extensibility changes the steady law, its N shape and
its fold (x̂_max = 3, 10, 40, ∞); how a gradual transition changes them
(Erlang m = 1, 3, 30, ∞); and the relaxation after a stop from V̂0 = 5.
"""


import matplotlib.pyplot as plt
import numpy as np

import softbond as sb

p0 = sb.preset("base").replace(u_s=0.3)
V = np.logspace(-2, 1.3, 400)
chains = {f"FENE x_max = {x:g}": p0.replace(force_law="fene", x_max=x) for x in (3, 10, 40)}
chains["Hookean (x_max = inf)"] = p0
stages = {f"Erlang m = {m}": p0.replace(transition="erlang", shape=m) for m in (1, 3, 30)}
stages["sharp (m = inf)"] = p0


def describe(label, p):
    ext = sb.steady_extrema(p, V_range=(1e-2, 20.0))
    parts = ", ".join(f"{e.kind} {e.sigma_hat:.4f} at V = {e.V_hat:.3g}" for e in ext)
    r = sb.relax(5.0, p, t_end=5.0)
    jump = (f"jump at t = {r.jumps[0].t_hat:.4f} from V = {r.jumps[0].V_before:.3g} to "
            f"{r.jumps[0].V_after:.3g}") if r.jumps else "no fold on the way"
    print(f"{label:24s} sigma0(5) = {float(sb.steady_stress(5.0, p)):.4f}; {parts or 'monotone'};"
          f" c = {sb.zero_velocity_slope(p):.4f}; sigma(t=1) = {float(r.sigma_at(1.0)):.4f}; "
          f"{jump}")
    return r


fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), layout="constrained")
for row, family in enumerate((chains, stages)):
    ax_s, ax_n, ax_r = axes[row]
    for k, (label, p) in enumerate(family.items()):
        st = sb.steady_state(V, p)
        ax_s.semilogx(V, st.sigma_hat, color=f"C{k}", label=label)
        ax_n.semilogx(V, st.bonds, color=f"C{k}")
        ax_n.semilogx(V, st.strong_bonds, color=f"C{k}", ls="--")
        r = describe(label, p)
        ax_r.plot(r.t_hat, r.sigma_hat, color=f"C{k}")
    ax_s.set(xlabel=r"$\hat V$", ylabel=r"$\hat\sigma_0$")
    ax_n.set(xlabel=r"$\hat V$", ylabel=r"$N/N_0$ (solid), $N_s/N_0$ (dashed)")
    ax_r.set(xlabel=r"$\hat t$ after the stop", ylabel=r"$\hat\sigma_c$", xlim=(0, 5))
    ax_s.legend(fontsize=8)
axes[0, 0].set_title("finite extensibility")
axes[1, 0].set_title("gradual transition")
fig

# %%
# What it shows (the printed lines above). Finite extensibility cuts the age
# axis at x̂_max/V̂: a FENE bond cannot outlive it, so strong bonds (which need
# the age t_wsw = 2) vanish once V̂ t_wsw > x̂_max. At x̂_max = 3 the fold moves
# from V̂ = 1.03 down to 0.825 and deepens (minimum σ̂0 = 0.189 against 0.219),
# σ̂0(5) falls from 0.405 to 0.317 and a second rise follows (maximum 0.319 at
# V̂ = 6.2); at x̂_max = 40 the law is within 0.2% of Hookean. The slope c =
# 3.04 is the same for every x̂_max (bonds at rest carry no force), so the late
# relaxation is unchanged; σ̂(t̂ = 1) after the stop is 0.125 (x̂_max = 3) against
# 0.137 (Hookean). A gradual transition lets bonds turn strong early: c rises
# to 3.12 (m = 30), 3.68 (m = 3) and 4.30 (m = 1); the fold moves up (V̂_b = 1.26
# at m = 30, 3.65 at m = 3) and disappears at m = 1 (σ̂0 monotone: no jump, and
# σ̂(t̂ = 1) = 0.494 against 0.137 for the sharp transition).
