"""
Fit your own relaxation data
============================

A measured relaxation is a table of times and stresses with the pulling
velocity V0. Here the "measurement" is made up: the model for gelatin on
glass plus Gaussian noise of a fixed **absolute** size (3 Pa, as a force
sensor gives), so the last seconds are noise-dominated — as real data are.
The fit adjusts σ*, V* and the transition age t_wsw; K_b is known from the
block's shear modulus and height.
"""

import numpy as np

import softbond as sb
from softbond.fitting import fit, model_stress

rng = np.random.default_rng(7)
true = {**sb.preset("gelatin-5pct").to_dict(),
        "sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}   # Pa, m/s, Pa/m
t = np.concatenate([[0.0], np.geomspace(0.05, 300.0, 199)])    # s, dense after the stop
noise = 3.0                                                      # Pa, one standard deviation
sigma = model_stress("relaxation", t, true, 0.37e-3) + noise * rng.standard_normal(t.size)
relaxation = sb.RelaxationData(t, sigma, sigma_err=np.full(t.size, noise), V0="0.37 mm/s")

# %%
# Wrap the arrays (SI units: s, Pa; V0 may be a string with a unit) and fit
# from a start 20-30 % away from the truth. With absolute noise the slow
# tail is lost in it, and one curve cannot tell σ* from V*: the fit says so
# (``not identifiable``) instead of quoting error bars.
start = {"K_b": "230 kPa/m", "sigma_star": "1.4 kPa", "V_star": 3e-4, "t_wsw": 2.2}
free = ["sigma_star", "V_star", "t_wsw"]
alone = fit(relaxation, free, params=sb.preset("gelatin-5pct"), values=start)
alone

# %%
# A steady friction curve σ0(V) of the same interface (25 velocities, the
# same noise) separates them: fitted jointly, with shared parameters, all
# three are determined.
V = np.geomspace(1e-6, 1e-1, 25)                                  # m/s
steady = sb.SteadyData(V, model_stress("steady", V, true) + noise * rng.standard_normal(V.size),
                       sigma_err=np.full(V.size, noise))
result = fit([relaxation, steady], free, params=sb.preset("gelatin-5pct"), values=start)
result

# %%
# The lmfit-style report: with the noise's true size as uncertainty the
# reduced χ² is close to 1 and the error bars are the data's.
print(result.report())
for name in ("sigma_star", "V_star", "t_wsw"):
    print(f"{name}: fitted {result.values[name]:.4g} +/- {result.stderr[name]:.2g}, "
          f"true {true[name]:.4g}")

# %%
# Data, fitted curves and residuals (in standard uncertainties):
result.plot(log_time=True)
