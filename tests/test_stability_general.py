"""Linear stability of steady sliding for FENE and worm-like chains and the
Erlang transition (softbond.linear_stability.general).

Independent routes: the general steady law's slope (Z(0) = dσ̂0/dV̂), the bond
fraction (s Z(s) → N/N0 f̂_e'(0) = N/N0 as s → ∞, every bond a spring), and
the linearised population balance solved here as ODEs in age with scipy's
DOP853 (the force laws written from issue 25, the Erlang transition as m weak
stages each left at rate m/t_wsw; no softbond code).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import softbond as sb
from softbond.linear_stability import stress_response
from softbond.linear_stability.general import general_population

FOLD = {"u_ws": 1 / 0.3}  # u_s = 0.3: N-shaped, falling between its maximum and minimum
FENE10 = sb.StrongBondParams(**FOLD, force_law="fene", x_max=10.0)
FENE3 = sb.StrongBondParams(**FOLD, force_law="fene", x_max=3.0)
WLC3 = sb.StrongBondParams(**FOLD, force_law="wlc", x_max=3.0)
WLC10 = sb.StrongBondParams(**FOLD, force_law="wlc", x_max=10.0)
ERL3 = sb.StrongBondParams(**FOLD, transition="erlang", shape=3)
ERL3_FENE = sb.StrongBondParams(**FOLD, transition="erlang", shape=3, force_law="fene",
                                x_max=10.0)
CASES = [FENE10, FENE3, WLC3, WLC10, ERL3, ERL3_FENE]


def _force_law(p):
    """f̂_e(x̂) and f̂_e'(x̂) as issue 25 writes them."""
    xm = p.x_max
    if p.force_law == "fene" and math.isfinite(xm):
        return (lambda x: x / (1 - (x / xm) ** 2),
                lambda x: (1 + (x / xm) ** 2) / (1 - (x / xm) ** 2) ** 2)
    if p.force_law == "wlc" and math.isfinite(xm):
        return (lambda x: (2 * xm / 3) * (1 / (4 * (1 - x / xm) ** 2) - 0.25 + x / xm),
                lambda x: (2 / 3) * (1 / (2 * (1 - x / xm) ** 3) + 1))
    return (lambda x: x), (lambda x: 1.0)


def z_ode(s: complex, V: float, p: sb.StrongBondParams) -> complex:
    """Z(s) from the linearised balance in age: stages j = weak 1..m (left at
    rate r = m/t_wsw; sharp: one weak stage up to t_wsw) and strong,
    (s + d/da) δn_j = flows − k_j δn_j − δk_j n_j, δk_j = k_j/λ_j (f̂_e' D − γ̂),
    D = (1 − e^{−sa})/s, δn_1(0) = −δN; σ̂ = ∫ Σ n_j f̂_e(Δ)."""
    fe, fep = _force_law(p)
    g, lam, t = p.gamma_hat, p.lambda_ws, p.t_wsw
    cw, cs = p.u_w, p.u_s * p.tau_ws
    erl = p.transition == "erlang"
    m = p.shape if erl else 1
    r = m / t if erl else 0.0
    n = m + 1  # stages: weak 0..m-1, strong m

    def rhs(a, y, strong_only):
        P, dV, dN = y[:n], y[n:2 * n], y[2 * n:3 * n]
        x = V * a
        f, fp = fe(x), fep(x)
        kw, ks = cw * math.exp(f - g * V), cs * math.exp((f - g * V) / lam)
        k = np.full(n, kw)
        k[m] = ks
        dk = k * (fp * (-np.expm1(-s * a) / s) - g)
        dk[m] /= lam
        out_rate = np.where(np.arange(n) < m, r, 0.0)

        def flow(u):
            du = -(k + out_rate) * u
            du[1:] += r * u[:-1]
            if strong_only:
                du[:m] = 0.0
            return du

        D = -np.expm1(-s * a) / s
        tot = P.sum()
        return np.concatenate([flow(P), flow(dV) - s * dV - dk * P, flow(dN) - s * dN,
                               [tot, dV.sum(), dN.sum(), dV.sum() * f, dN.sum() * f,
                                tot * fp * D]])

    def gone(a, y, strong_only):  # survival e^-70: the rest is negligible
        return y[:n].real.sum() - 1e-30
    gone.terminal = True

    y = np.zeros(3 * n + 6, dtype=complex)
    y[0] = 1.0
    y[2 * n] = -1.0
    x_end = p.x_max if p.force_law != "hookean" and math.isfinite(p.x_max) else math.inf
    a_pole = x_end / V
    segments = [(0.0, min(a_pole, 1e4), False)] if erl else \
        [(0.0, min(t, a_pole), False), (t, a_pole, True)]
    for lo, hi, strong_only in segments:
        if hi <= lo:
            continue
        if strong_only:  # the sharp transition: the weak stage turns strong at t_wsw
            for blk in (0, n, 2 * n):
                y[blk + m] += y[blk]
                y[blk] = 0.0
        sol = solve_ivp(rhs, (lo, hi * (1 - 1e-12)), y, method="DOP853", rtol=1e-13,
                        atol=1e-30, args=(strong_only,), events=gone)
        y = sol.y[:, -1]
        if sol.status == 1:
            break
    I, IV, IN, FV, FN, E = y[3 * n:]
    b0 = 1.0 / (1.0 + I.real)
    IV, FV, E = b0 * IV, b0 * FV, b0 * E
    return complex(FV + FN * IV / (1 - IN) + E)


def _falling(p):
    """A velocity on the falling branch between the first maximum and the minimum."""
    ext = sb.steady_extrema(p)
    vmax = next(e.V_hat for e in ext if e.kind == "maximum")
    vmin = next(e.V_hat for e in ext if e.kind == "minimum" and e.V_hat > vmax)
    return math.sqrt(vmax * vmin)


# -- Z(s) ------------------------------------------------------------------------------

@pytest.mark.parametrize("p", CASES, ids=lambda p: f"{p.force_law}-{p.x_max}-{p.transition}")
@pytest.mark.parametrize("V", [0.2, 0.6, 3.0])
def test_response_at_zero_is_the_general_steady_slope(p, V):
    pop = general_population(V, p)
    assert pop.stress == pytest.approx(float(sb.steady_stress(V, p)), rel=1e-11)
    assert pop.bonds == pytest.approx(float(sb.steady_state(V, p).bonds), rel=1e-11)
    h = 1e-4 * V  # a central difference of the general law (error ~ h² σ''')
    fd = (sb.steady_stress(V + h, p) - sb.steady_stress(V - h, p)) / (2 * h)
    z0 = stress_response(0.0, pop)
    assert z0.imag == 0.0
    assert z0.real == pytest.approx(float(fd), rel=1e-6, abs=1e-9)
    assert z0.real == pytest.approx(float(sb.steady_stress_slope(V, p)), rel=1e-7, abs=1e-10)


@pytest.mark.parametrize("gamma", [0.0, None])
@pytest.mark.parametrize("p", [FENE3, WLC10, ERL3], ids=["fene3", "wlc10", "erlang3"])
def test_instantaneous_stiffness(p, gamma):
    """s Z(s) → ∫ Σ n̂_j (f̂_e' + γ̂ f̂_e k_j/λ_j) dâ as s → ∞ (error O(s⁻²)): every
    bond a spring of its own tangent stiffness, plus the ruptures that the
    −γ̂δV̂ part of the force triggers at once; at γ̂ = 0 and for Hookean chains
    the bond fraction N/N0."""
    import dataclasses

    if gamma is not None:
        p = dataclasses.replace(p, gamma_hat=gamma)
    V, w = 2.0, 1e3
    pop = general_population(V, p, omega_max=w)
    lam = np.array([1.0, p.lambda_ws])[:, None, None]
    fe, fep = _force_law(p)
    x = V * pop.ages
    integrand = pop.density * (fep(x) + p.gamma_hat * fe(x) * pop.hazard / lam)
    limit = float(np.sum(integrand.sum(axis=0) * pop.weights))
    assert (1j * w * stress_response(1j * w, pop)).real == pytest.approx(limit, rel=1e-4)
    if p.force_law == "hookean" and p.gamma_hat == 0.0:
        assert limit == pytest.approx(float(sb.steady_state(V, p).bonds), rel=1e-12)


# the reference ODEs are pure Python: the worm-like chain near x_max and the Erlang
# stages take minutes there, so they are checked through Z(0), s Z(s) and the map
@pytest.mark.parametrize("p", [FENE10, FENE3], ids=["fene10", "fene3"])
def test_response_against_the_linearised_balance_in_age(p):
    V = _falling(p)
    omegas = np.array([0.05, 0.5, 3.0])
    pop = general_population(V, p, omega_max=omegas.max())
    z = stress_response(1j * omegas, pop)
    ref = np.array([z_ode(1j * w, V, p) for w in omegas])
    np.testing.assert_allclose(z, ref, rtol=1e-8, atol=0)


# -- kappa_c and omega_c -------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("p", [FENE10, FENE3], ids=["fene10", "fene3"])
def test_kappa_c_against_an_independent_characteristic_function(p):
    V = _falling(p)
    r = sb.stability(V, p)
    w_c = float(r.omega_c)
    assert float(r.slope) < 0 < float(r.kappa_c)
    w_ref = brentq(lambda w: z_ode(1j * w, V, p).real, 0.8 * w_c, 1.25 * w_c,
                   xtol=1e-14, rtol=1e-12)
    k_ref = w_ref * z_ode(1j * w_ref, V, p).imag
    assert w_c == pytest.approx(w_ref, rel=1e-6)
    assert float(r.kappa_c) == pytest.approx(k_ref, rel=1e-6)


@pytest.mark.parametrize("p", [FENE10, WLC3, ERL3], ids=["fene10", "wlc3", "erlang3"])
def test_unstable_at_small_kappa_exactly_where_the_general_stress_falls(p):
    V = np.logspace(-1.0, 1.0, 25)
    r = sb.stability(V, p)
    slope = sb.steady_stress_slope(V, p)
    assert np.any(slope < 0) and np.any(slope > 0)
    np.testing.assert_array_equal(r.kappa_c > 0, slope < 0)
    assert np.all(np.isnan(r.omega_c[slope > 0]))
    assert len(r.extrema) >= 2  # the general law's extrema are marked on the map


def test_hookean_params_through_the_general_builder_agree_with_the_paper_builder():
    """The general builder on the paper's model reproduces κ_c of the Hookean builder."""
    from softbond.linear_stability import hookean_sharp_population
    from softbond.linear_stability.critical import critical_stiffness

    p = sb.StrongBondParams(**FOLD)
    V = np.array([0.5, 0.6])
    ref = sb.stability(V, p)
    abar = ref.sigma_hat / (V * sb.steady_state(V, p).bonds)
    k, w, _ = critical_stiffness(V, lambda v, om: general_population(v, p, omega_max=om),
                                 abar, ref.slope)
    np.testing.assert_allclose(k, ref.kappa_c, rtol=1e-9)
    np.testing.assert_allclose(w, ref.omega_c, rtol=1e-9)
    assert hookean_sharp_population(0.5, p).stress == pytest.approx(
        general_population(0.5, p).stress, rel=1e-12)
