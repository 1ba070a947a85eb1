"""
Rate-and-state parameters of a bond population
==============================================

Friction people fit velocity steps with rate-and-state friction (RSF):
σ = σ_ref + A ln(V/V_ref) + B ln(V_ref θ/D_c), with the aging (Dieterich) or
slip (Ruina) state law, loaded through a spring. :func:`softbond.rate_state`
runs such steps in the full time-dependent bond model
(:func:`softbond.simulate`) at a block stiffness κ and fits A, B and D_c to
each, with profile-likelihood intervals.

The base set (γ̂ = 0.1895) is velocity strengthening at V̂ = 1: A − B > 0,
and the RSF critical stiffness (B − A)/D_c is negative (stable at any κ).
"""

import math

import softbond as sb

p = sb.preset("base")
result = sb.rate_state(p, 1.0, 0.1, steps=(math.e, 1 / math.e))
result

# %%
# A − B of each step against the steady law's own secant slope, and the
# tangent V̂ dσ̂0/dV̂ (the limit of small steps):
for f in result.fits:
    print(f"{f.law:5s} steps {f.ratios}: A - B = {f.A_minus_B:.5f}, "
          f"(B - A)/D_c = {f.critical_stiffness:.4f}, rms {f.rms:.2g}")
print("secant slopes:", [round(s.secant_slope, 5) for s in result.steps])
print("tangent V dsigma0/dV =", round(result.steady_log_slope, 5))

# %%
# The steps and their fits:
result.plot()

# %%
# The finite steps see the secant of the steady law, which curves strongly in
# ln V̂. Small steps up and down (10%) fitted together give the RSF parameters
# of the linearised response, whose A − B is the tangent V̂ dσ̂0/dV̂:
lin = sb.rate_state(p, 1.0, 0.1, steps=(1.1, 1 / 1.1), laws=("aging",), joint=True)
f = lin.fit()  # the joint fit
print(f"A = {f.A:.4f}, B = {f.B:.4f}, D_c = {f.D_c:.3f}: A - B = {f.A_minus_B:.5f} "
      f"against {lin.steady_log_slope:.5f}")

# %%
# A velocity-weakening case: the base set without the viscous term (γ̂ = 0)
# past its maximum, at V̂ = 10, on a block stiff enough to slide steadily.
weak = sb.rate_state(p.replace(gamma_hat=0.0), 10.0, 1.0, steps=(math.e,), profiles=False)
f = weak.fit(math.e)
print(weak.regime, f"A = {f.A:.4f}, B = {f.B:.4f}, D_c = {f.D_c:.3f}, "
      f"(B - A)/D_c = {f.critical_stiffness:.4f}")
weak.plot()
