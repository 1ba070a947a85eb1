"""A small rate-and-state (RSF) integrator: a spring-slider with the Dieterich
(aging) or Ruina (slip) state law.

Model (docs/model.md, "Rate-and-state parameters of a bond population"; all
quantities in the time-dependent model's units: time t̂ in τ_w, slip and
D_c in k_BT/(λ_w M), velocity V̂ = V/V*_w, stress σ̂ = σ/σ*)
-------------------------------------------------------------------------

.. math::

    \\hatσ = \\hatσ_{ref} + A \\ln\\frac{V}{V_{ref}} + B \\ln\\frac{V_{ref}θ}{D_c},
    \\qquad \\frac{d\\hatσ}{d\\hat t} = κ (V_{lp} - V),

    \\text{aging: } \\dotθ = 1 - \\frac{Vθ}{D_c},\\qquad
    \\text{slip: } \\dotθ = -\\frac{Vθ}{D_c}\\ln\\frac{Vθ}{D_c}.

It is integrated in the logarithms φ = ln(V/V_ref), ψ = ln(V_ref θ/D_c)
(both O(1) however far V and θ range), with
ψ' = (V_ref/D_c)(e^{-ψ} - e^{φ}) (aging) or -(V_ref/D_c) e^{φ}(φ + ψ) (slip)
and A φ' = κ(V_lp - V_ref e^{φ}) - B ψ', by LSODA (:func:`scipy.integrate.odeint`)
with the analytic Jacobian. Steady sliding at V: θ = D_c/V and
σ̂_ss = σ̂_ref + (A - B) ln(V/V_ref).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real, as_real_array
from ..errors import ParameterError, SolverError

#: The state laws, by name.
STATE_LAWS = ("aging", "slip")

#: Integrator tolerances (relative, absolute on φ and ψ).
RTOL = 1e-10
ATOL = 1e-13

#: Largest |φ| or |ψ| (V or θ changed by e^50) before the integrator says the
#: slider ran away (stick-slip of an unstable RSF slider).
_RUNAWAY = 50.0


def check_law(law: str) -> str:
    """The state law's name, checked."""
    if law not in STATE_LAWS:
        raise ParameterError(f"law (state law) must be 'aging' (Dieterich) or 'slip' (Ruina); "
                             f"got {law!r}")
    return law


def _rhs(law: str, A: float, B: float, rho: float, kappa: float, V_ref: float, V_lp: float):
    if law == "aging":
        def state(phi, psi):
            return rho * (math.exp(-psi) - math.exp(phi))

        def dstate(phi, psi):
            return -rho * math.exp(phi), -rho * math.exp(-psi)
    else:
        def state(phi, psi):
            return -rho * math.exp(phi) * (phi + psi)

        def dstate(phi, psi):
            e = rho * math.exp(phi)
            return -e * (phi + psi + 1.0), -e

    def clip(y):  # a diverging trial step must not overflow: the runaway check says it
        return (min(max(float(y[0]), -_RUNAWAY), _RUNAWAY),
                min(max(float(y[1]), -_RUNAWAY), _RUNAWAY))

    def f(y, _t):
        phi, psi = clip(y)
        dpsi = state(phi, psi)
        return [(kappa * (V_lp - V_ref * math.exp(phi)) - B * dpsi) / A, dpsi]

    def jac(y, _t):
        phi, psi = clip(y)
        a, b = dstate(phi, psi)
        return [[(-kappa * V_ref * math.exp(phi) - B * a) / A, -B * b / A], [a, b]]

    return f, jac


def rsf_step(t_hat: ArrayLike, V_lp: float, *, A: float, B: float, D_c: float, kappa: float,
             V_ref: float, law: str = "aging", sigma_ref: float = 0.0,
             initial_V: float | None = None, initial_theta: float | None = None,
             rtol: float = RTOL, atol: float = ATOL
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """A spring-slider obeying rate-and-state friction, loaded at V_lp from t̂ = 0.

    Parameters
    ----------
    t_hat : array_like
        Increasing times ≥ 0 at which to report, τ_w.
    V_lp : float
        Load-point velocity for t̂ > 0, dimensionless, > 0.
    A, B : float
        Direct-effect and evolution-effect coefficients, dimensionless
        (stress in σ*); A > 0, B any sign.
    D_c : float
        Characteristic slip, k_BT/(λ_w M) (the unit of x̂_b), > 0.
    kappa : float
        Spring stiffness κ = K_b/(M N0), dimensionless, > 0.
    V_ref : float
        Reference velocity, dimensionless, > 0.
    law : {"aging", "slip"}
        Dieterich (aging) or Ruina (slip) state law.
    sigma_ref : float
        Steady stress at V_ref, dimensionless.
    initial_V, initial_theta : float, optional
        Slip velocity (dimensionless) and state (τ_w) at t̂ = 0; default
        steady sliding at V_ref (V = V_ref, θ = D_c/V_ref).
    rtol, atol : float
        Integrator tolerances (on ln V and ln θ).

    Returns
    -------
    sigma_hat, V, theta : ndarray
        Stress (dimensionless), slip velocity (dimensionless) and state
        (τ_w) at *t_hat*.

    Raises
    ------
    ParameterError
        On bad arguments.
    SolverError
        If the integrator fails or V or θ run away by more than e^50 (an
        unstable slider at this stiffness).
    """
    t = np.atleast_1d(as_real_array(t_hat, "t_hat", "times in tau_w", lo=0.0, finite=True))
    if t.ndim != 1 or t.size == 0 or np.any(np.diff(t) <= 0):
        raise ParameterError("t_hat must be a non-empty increasing list of times >= 0 (tau_w)")
    law = check_law(law)
    A = as_real(A, "A", "direct effect, dimensionless", positive=True, finite=True)
    B = as_real(B, "B", "evolution effect, dimensionless", finite=True)
    D_c = as_real(D_c, "D_c", "characteristic slip", positive=True, finite=True)
    kappa = as_real(kappa, "kappa", "spring stiffness K_b/(M N0)", positive=True, finite=True)
    V_ref = as_real(V_ref, "V_ref", "reference velocity", positive=True, finite=True)
    V_lp = as_real(V_lp, "V_lp", "load-point velocity", positive=True, finite=True)
    V0 = V_ref if initial_V is None else as_real(initial_V, "initial_V", positive=True,
                                                 finite=True)
    th0 = D_c / V_ref if initial_theta is None else as_real(initial_theta, "initial_theta",
                                                            positive=True, finite=True)
    y0 = [math.log(V0 / V_ref), math.log(V_ref * th0 / D_c)]
    f, jac = _rhs(law, A, B, V_ref / D_c, kappa, V_ref, V_lp)
    grid = t if t[0] == 0.0 else np.concatenate([[0.0], t])
    y, istate = _lsoda(f, jac, y0, grid, rtol, atol)
    if t[0] != 0.0:
        y = y[1:]
    if istate < 0 or not np.all(np.isfinite(y)):
        raise SolverError(f"RSF integrator ({law} law, A = {A:.4g}, B = {B:.4g}, "
                          f"D_c = {D_c:.4g}, kappa = {kappa:.4g}): "
                          f"{_ISTATE.get(istate, f'LSODA istate {istate}')}")
    if np.max(np.abs(y)) >= _RUNAWAY:
        raise SolverError(f"RSF slider ran away ({law} law, A = {A:.4g}, B = {B:.4g}, "
                          f"D_c = {D_c:.4g}, kappa = {kappa:.4g}): V or theta changed by "
                          f"more than e^{_RUNAWAY:g} (unstable at this stiffness; "
                          f"(B - A)/D_c = {(B - A) / D_c:.4g})")
    sigma = sigma_ref + A * y[:, 0] + B * y[:, 1]
    return sigma, V_ref * np.exp(y[:, 0]), (D_c / V_ref) * np.exp(y[:, 1])


#: LSODA's failures (ODEPACK's istate), as odeint words them
_ISTATE = {-1: "excess work done on this call (the slider is too stiff for the step "
               "budget)",
           -2: "excess accuracy requested (tolerances too small)",
           -3: "illegal input detected", -4: "repeated error test failures",
           -5: "repeated convergence failures (perhaps bad Jacobian or tolerances)",
           -6: "error weight became zero during problem", -7: "internal workspace "
           "insufficient to finish"}


def _lsoda(f, jac, y0, grid, rtol, atol):
    """(y, istate) of ODEPACK's LSODA on *grid* (odeint's solver, called where it
    reports a failure without scipy's ODEintWarning: a failure here is a
    SolverError of the caller, and a trial of a fit that it rejects)."""
    from scipy.integrate import _odepack  # lazy: scipy.integrate is slow to import

    try:
        y, _info, istate = _odepack.odeint(f, list(y0), np.array(grid, dtype=np.float64), (),
                                           jac, 0, -1, -1, 1, rtol, atol, None, 0.0, 0.0,
                                           0.0, 0, 200_000, 0, 12, 5, 0)
    except TypeError:  # another scipy's private signature: the public odeint
        from scipy.integrate import odeint

        y, info = odeint(f, y0, grid, Dfun=jac, rtol=rtol, atol=atol, full_output=True,
                         mxstep=200_000)
        istate = 2 if info["message"] == "Integration successful." else -5
    return y, int(istate)


def rsf_steady_stress(V: ArrayLike, *, A: float, B: float, V_ref: float,
                      sigma_ref: float = 0.0) -> NDArray[np.float64] | float:
    """Steady RSF stress σ̂_ss = σ̂_ref + (A - B) ln(V/V_ref), dimensionless."""
    v = as_real_array(V, "V", "slip velocity", positive=True, finite=True)
    out = sigma_ref + (A - B) * np.log(v / V_ref)
    return float(out) if np.ndim(out) == 0 else out
