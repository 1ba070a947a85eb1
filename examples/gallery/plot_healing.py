"""
Healing: static friction against hold time, and where it vanishes
=================================================================

After steady sliding, a hold of t_h and a re-slide, the stress overshoots
the steady friction: Δσ̂_peak grows with log t_h, the RSF community's
healing rate. :func:`softbond.healing` runs :func:`softbond.slide_hold_slide`
across block stiffnesses κ and brackets the κ below which the re-slide shows
no peak at all: a soft block reloads so slowly that the bonds re-form before
the stress can overshoot.

For the base set at V̂ = 1 with holds of 10-1000 τ_w the threshold is about
κ = 1.3e-3; for gelatin-5pct it is about 0.05-0.06, while the real gelatin
block has κ ≈ 3e-8: the model predicts no static-friction peak there.
"""

import softbond as sb

p = sb.preset("base")
result = sb.healing(p, 1.0, [1e-3, 3e-3, 1e-2, 0.1], hold_times=(1.0, 10.0, 100.0, 1000.0),
                    threshold_rtol=0.05)
result

# %%
# Peaks against hold time (crosses: no peak) and the healing rate against κ,
# with the threshold. The peak saturates after some 100 τ_w: the population
# has reached its rest state, so healing in the bond model is not log-linear
# for ever.
result.plot()

# %%
# The threshold in numbers:
lo, hi = result.threshold_bracket
print(f"no re-slide peak below kappa = {result.threshold_kappa:.3g} "
      f"(between {lo:.3g} and {hi:.3g})")
