"""Linear stability of steady sliding (softbond.linear_stability).

Independent routes: the steady law's closed-form slope (Z(0) = dσ̂0/dV̂), a
direct ODE solution in age of the linearised population balance (scipy's
DOP853 on the defining equations, with the steady survival written out here,
no softbond code), the quasi-steady growth rate −κ/σ̂0', the instantaneous
stiffness N/N0 as s → ∞, and the time-dependent model itself
(softbond.simulate from a perturbed steady sliding).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

import softbond as sb
from softbond.errors import ParameterError
from softbond.linear_stability import (
    AgePopulation,
    characteristic_function,
    hookean_sharp_population,
    stress_response,
)
from softbond.linear_stability.population import age_nodes

BASE0 = sb.StrongBondParams(gamma_hat=0.0)  # base set, gamma = 0: sigma0 peaks near V = 4.5
FOLD = sb.StrongBondParams(u_ws=1 / 0.3)  # u_s = 0.3, gamma = 0.1895: N-shaped (a fold)
#: the fold set with FENE chains (x̂_max = 10; issue 25): the cohort solver's general law
FENE_FOLD = sb.StrongBondParams(u_ws=1 / 0.3, force_law="fene", x_max=10.0)


# -- an independent evaluation of Z(s): the linearised balance as ODEs in age --------

def _hazard_parts(V, p):
    """Rupture rate k(a), its inverse activation length and the cumulative hazard K(a)."""
    t, lam, g = p.t_wsw, p.lambda_ws, p.gamma_hat
    cw, cs = p.u_w, p.u_s * p.tau_ws

    def rate(a):
        return (cw * math.exp(V * (a - g)), 1.0) if a < t else \
            (cs * math.exp(V * (a - g) / lam), 1.0 / lam)

    def K(a):
        kw = cw * math.exp(-V * g) * math.expm1(V * min(a, t)) / V
        if a <= t:
            return kw
        return kw + cs * lam * math.exp(-V * g / lam) * (math.exp(V * a / lam)
                                                         - math.exp(V * t / lam)) / V
    return rate, K


def z_ode(s: complex, V: float, p: sb.StrongBondParams) -> complex:
    """Z(s) from the linearised population balance, (s + d/da) δn = −k δn − δk n0,
    δn(0) = −δN, δk = k/λ (δΔ − γ̂ δV), δΔ = D(a) δV, σ = ∫ n Δ, births 1 − N."""
    rate, K = _hazard_parts(V, p)
    t, g = p.t_wsw, p.gamma_hat
    a_max = brentq(lambda a: K(a) - 80.0, 0.0, 200.0)
    cut = [0.0, a_max] if a_max <= t else [0.0, t, a_max]
    I = sum(quad(lambda a: math.exp(-K(a)), lo, hi, epsabs=0, epsrel=1e-13, limit=200)[0]
            for lo, hi in itertools.pairwise(cut))
    b0 = 1.0 / (1.0 + I)

    def rhs(a, y):
        k, inv_lam = rate(a)
        n0 = b0 * math.exp(-K(a))
        D = -np.expm1(-s * a) / s
        dk = k * inv_lam * (D - g)
        nV, nN = y[0], y[1]
        return [-(s + k) * nV - dk * n0, -(s + k) * nN, nV, nN, nV * V * a, nN * V * a, n0 * D]

    y = np.array([0, -1, 0, 0, 0, 0, 0], dtype=complex)
    for lo, hi in itertools.pairwise(cut):
        y = solve_ivp(rhs, (lo, hi), y, method="DOP853", rtol=1e-13, atol=1e-16).y[:, -1]
    IV, IN, FV, FN, E = y[2:]
    return complex(FV + FN * IV / (1 - IN) + E)


def kappa_c_ode(V, p, omega_bracket):
    """κ_c from z_ode: the root of Re Z(iω) = 0 in the bracket, κ = ω Im Z(iω)."""
    w = brentq(lambda w: z_ode(1j * w, V, p).real, *omega_bracket, xtol=1e-13, rtol=1e-13)
    return w * z_ode(1j * w, V, p).imag, w


# -- Z(s) ---------------------------------------------------------------------------

@pytest.mark.parametrize("p, V", [(BASE0, 0.2), (BASE0, 8.0), (FOLD, 0.6), (FOLD, 5.0),
                                  (sb.StrongBondParams(), 30.0),
                                  # gamma V = 1000: no hazard until a = gamma (the grid's
                                  # stopping rule once overflowed its stretch here)
                                  (sb.StrongBondParams.weak_bond(), 5400.0),
                                  (sb.StrongBondParams(u_w=1e-6, u_ws=1e3), 1e-6)])
def test_response_at_zero_is_the_steady_slope(p, V):
    pop = hookean_sharp_population(V, p)
    assert pop.stress == pytest.approx(sb.steady_stress(V, p), rel=1e-11)
    z0 = stress_response(0.0, pop)
    assert z0.imag == 0.0
    assert z0.real == pytest.approx(sb.steady_stress_slope(V, p), rel=1e-8)


@pytest.mark.parametrize("p, V", [(BASE0, 8.0), (FOLD, 0.6), (FOLD, 3.0)])
def test_response_against_the_linearised_balance_in_age(p, V):
    omegas = np.array([0.05, 0.5, 3.0, 10.0])
    pop = hookean_sharp_population(V, p, omega_max=omegas.max())
    z = stress_response(1j * omegas, pop)
    ref = np.array([z_ode(1j * w, V, p) for w in omegas])
    np.testing.assert_allclose(z, ref, rtol=1e-9, atol=0)
    s_real = 0.3  # and off the imaginary axis
    assert stress_response(s_real, pop) == pytest.approx(z_ode(s_real, V, p), rel=1e-9)


def test_instantaneous_stiffness_is_the_bond_fraction():
    """s Z(s) → (N/N0) f̂_e' = N/N0 as s → ∞ (every bond a spring, no time to rupture)."""
    V = 8.0
    pop = hookean_sharp_population(V, BASE0, omega_max=1e5)
    N = sb.steady_state(V, BASE0).bonds
    s = 1j * 1e5
    assert (s * stress_response(s, pop)).real == pytest.approx(float(N), rel=1e-3)


# -- kappa_c and omega_c --------------------------------------------------------------

@pytest.mark.parametrize("p, V, bracket", [(BASE0, 8.0, (2.0, 5.0)), (FOLD, 0.6, (0.1, 0.4))])
def test_kappa_c_against_an_independent_characteristic_function(p, V, bracket):
    r = sb.stability(V, p)
    k_ref, w_ref = kappa_c_ode(V, p, bracket)
    assert float(r.kappa_c) == pytest.approx(k_ref, rel=1e-6)
    assert float(r.omega_c) == pytest.approx(w_ref, rel=1e-6)


@pytest.mark.parametrize("p", [BASE0, FOLD])
def test_unstable_at_small_kappa_exactly_where_the_stress_falls(p):
    """The quasi-steady criterion (κ → 0): κ_c > 0 iff dσ̂0/dV̂ < 0."""
    V = np.logspace(-1.5, 1.5, 61)
    r = sb.stability(V, p)
    slope = sb.steady_stress_slope(V, p)
    np.testing.assert_array_equal(r.kappa_c > 0, slope < 0)
    assert np.all(r.crossings == (slope < 0))
    assert np.all(np.isnan(r.omega_c[slope > 0]))
    assert np.all(r.stable(1e-12)[slope > 0]) and not np.any(r.stable(1e-12)[slope < 0])


@pytest.mark.parametrize("p, kind", [(BASE0, "maximum"), (FOLD, "maximum"), (FOLD, "minimum")])
def test_kappa_c_vanishes_linearly_at_the_extrema(p, kind):
    """Near an extremum V_e of σ̂0, κ_c ∝ |dσ̂0/dV̂| → 0 (as k_c = (b − a)/D_c)."""
    e = [x for x in sb.steady_extrema(p) if x.kind == kind][-1]
    side = 1.0 if kind == "maximum" else -1.0  # the falling side
    V = e.V_hat * (1.0 + side * np.array([1e-3, 1e-4]))
    r = sb.stability(V, p)
    slope = sb.steady_stress_slope(V, p)
    ratio = r.kappa_c / np.abs(slope)
    assert np.all(r.kappa_c > 0)
    assert ratio[1] == pytest.approx(ratio[0], rel=2e-2)
    assert r.omega_c[1] < r.omega_c[0]  # ω_c → 0 too, like √|σ̂0'|
    assert r.omega_c[0] / r.omega_c[1] == pytest.approx(math.sqrt(10.0), rel=5e-2)


@pytest.mark.parametrize("p, V", [(BASE0, 8.0), (FOLD, 0.6)])
def test_small_kappa_growth_rate_is_quasi_steady(p, V):
    """At κ ≪ κ_c the unstable root is real, s ≈ −κ/σ̂0' (the quasi-steady
    law F'(V̂) dV̂/dt̂_relax = V̂_p − V̂ linearised, t̂_relax = κ t̂)."""
    slope = sb.steady_stress_slope(V, p)
    pop = hookean_sharp_population(V, p)
    for kappa in (1e-5, 1e-6):
        s_qs = -kappa / slope
        root = brentq(lambda s, k=kappa: characteristic_function(s, k, pop).real,
                      0.5 * s_qs, 2.0 * s_qs, xtol=1e-18, rtol=1e-14)
        assert root == pytest.approx(s_qs, rel=30 * kappa / float(sb.stability(V, p).kappa_c))


# -- the time-dependent model ---------------------------------------------------------

def _oscillation(p, V, kappa, periods, period, dt=None):
    """Simulate a 0.1 % puller step from steady sliding; returns (amplitude in
    the first and last quarter, mean period of V̂ in the second half)."""
    T = periods * period
    opts = {} if dt is None else {"dt": dt}
    sim = sb.simulate(sb.slide(V * 1.001, T), p, kappa=kappa, initial="steady",
                      initial_V_hat=V, method="direct", **opts)
    t, v = sim.t_hat, sim.V_hat
    first = np.ptp(v[(t > 0.1 * T) & (t < 0.35 * T)])
    last = np.ptp(v[(t > 0.75 * T)])
    x = v - V * 1.001
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0) & (t[:-1] > 0.5 * T))[0]
    crossings = t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])
    return first, last, float(np.mean(np.diff(crossings)))


@pytest.mark.parametrize("p, V", [(BASE0, 7.0), (BASE0, 8.0), (BASE0, 10.0), (FOLD, 0.45),
                                  (FOLD, 0.6), (FOLD, 0.8), (FENE_FOLD, 0.6)])
@pytest.mark.slow
def test_simulation_grows_below_and_decays_above_kappa_c(p, V):
    r = sb.stability(V, p)
    kc, period = float(r.kappa_c), float(r.period)
    first, last, _ = _oscillation(p, V, 0.7 * kc, 12, period)
    assert last > 10 * first  # stick-slip grows out of the perturbation
    first, last, _ = _oscillation(p, V, 1.4 * kc, 12, period)
    assert last < first / 10  # decays back to steady sliding


@pytest.mark.parametrize("p, V", [(BASE0, 7.0), (BASE0, 8.0), (BASE0, 10.0), (FOLD, 0.45),
                                  (FOLD, 0.6), (FOLD, 0.8), (FENE_FOLD, 0.6)])
@pytest.mark.slow
def test_simulated_period_at_onset_is_two_pi_over_omega_c(p, V):
    r = sb.stability(V, p)
    first, last, measured = _oscillation(p, V, float(r.kappa_c), 12, float(r.period), dt=2.5e-3)
    assert measured == pytest.approx(float(r.period), rel=0.05)
    assert 0.5 < last / first < 2.0  # neither growing nor decaying much at onset


# -- the seam: a gradual transition --------------------------------------------------

def _gradual_population(V, p, r_T, edges):
    """A two-kind population with a constant weak-to-strong rate r_T (an
    Erlang(1) transition), built from its steady ODEs solved here."""
    lam, g = p.lambda_ws, p.gamma_hat
    cw, cs = p.u_w, p.u_s * p.tau_ws

    def kw(a):
        return cw * np.exp(V * (a - g))

    def ks(a):
        return cs * np.exp(V * (a - g) / lam)

    sol = solve_ivp(lambda a, y: [-(kw(a) + r_T) * y[0], r_T * y[0] - ks(a) * y[1]],
                    (0, edges[-1]), [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-18,
                    dense_output=True)
    a = age_nodes(edges)
    P = sol.sol(a.ravel()).reshape(2, *a.shape)
    total = quad(lambda x: sol.sol(x).sum(), 0, edges[-1], epsabs=0, epsrel=1e-12, limit=400)[0]
    b0 = 1.0 / (1.0 + total)
    k = np.stack([kw(a), ks(a)])
    inv = np.array([1.0, 1.0 / lam])[:, None, None]
    pop = AgePopulation(V_hat=V, edges=edges, births=b0, density=b0 * P, hazard=k,
                        dhazard_dstretch=k * inv, dhazard_dV=-g * k * inv,
                        force=np.broadcast_to(V * a, (2, *a.shape)).copy(),
                        dforce_dstretch=np.ones((2, *a.shape)),
                        transition_flux=b0 * r_T * P[0])
    return pop, sol, b0, kw, ks


def z_two_kind(s, V, p, r_T, sol, b0, kw, ks, a_end):
    """Z(s) of the two-kind model from its linearised balance as ODEs in age."""
    g, lam = p.gamma_hat, p.lambda_ws

    def rhs(a, y):  # δn_w, δn_s per δV and per δN, and their integrals
        Pw, Ps = sol.sol(a)
        D = -np.expm1(-s * a) / s
        dkw, dks = kw(a) * (D - g), ks(a) / lam * (D - g)
        wV, sV, wN, sN = y[:4]
        dwV = -(s + kw(a) + r_T) * wV - dkw * b0 * Pw
        dsV = r_T * wV - (s + ks(a)) * sV - dks * b0 * Ps
        dwN = -(s + kw(a) + r_T) * wN
        dsN = r_T * wN - (s + ks(a)) * sN
        return [dwV, dsV, dwN, dsN, wV + sV, wN + sN, (wV + sV) * V * a, (wN + sN) * V * a,
                b0 * (Pw + Ps) * D]

    y = solve_ivp(rhs, (0, a_end), np.array([0, 0, -1, 0, 0, 0, 0, 0, 0], complex),
                  method="DOP853", rtol=1e-13, atol=1e-18).y[:, -1]
    IV, IN, FV, FN, E = y[4:]
    return complex(FV + FN * IV / (1 - IN) + E)


def test_gradual_transition_against_two_kind_balance():
    V, p, r_T, s = 3.0, BASE0, 0.8, 0.7j
    edges = np.linspace(0.0, 2.2, 45)
    pop, sol, b0, kw, ks = _gradual_population(V, p, r_T, edges)
    ref = z_two_kind(s, V, p, r_T, sol, b0, kw, ks, edges[-1])
    assert stress_response(s, pop) == pytest.approx(ref, rel=1e-8)


def test_kappa_c_of_a_gradual_transition_through_the_population_seam():
    """stability(population=...) with a two-kind (Erlang(1)) model: at the ω_c
    it returns, the independent two-kind Z(iω) has Re Z = 0 and ω Im Z = κ_c."""
    # both kinds with one activation length, so that the age axis ends before the
    # rates make the independent ODEs stiff; velocity weakening at V = 4
    V, p, r_T = 4.0, sb.StrongBondParams(gamma_hat=0.0, lambda_ws=1.0, u_ws=3.0), 0.8
    a_end = math.log(60.0 * V / (p.u_s * p.tau_ws) + 1.0) / V  # hazard >= 60 beyond it
    edges = np.linspace(0.0, a_end, 81)
    built = {}

    def builder(v, omega_max):
        if v not in built:
            built[v] = _gradual_population(v, p, r_T, edges)
        return built[v][0]

    r = sb.stability(V, p, population=builder)
    pop, sol, b0, kw, ks = built[V]
    assert r.extrema == () and float(r.slope) < 0 < float(r.kappa_c)
    assert float(r.sigma_hat) == pytest.approx(pop.stress, rel=1e-15)
    w = float(r.omega_c)
    z = z_two_kind(1j * w, V, p, r_T, sol, b0, kw, ks, edges[-1])
    assert abs(z.real) < 1e-8 * abs(z)
    assert w * z.imag == pytest.approx(float(r.kappa_c), rel=1e-7)


# -- the result --------------------------------------------------------------------------

def test_result_table_repr_and_si_columns():
    e = sb.experiment("gelatin-5pct")
    r = sb.stability([0.5, 0.6, 2.0], FOLD, system=e.system)
    text = repr(r)
    assert text.startswith("<StabilityResult") and len(text.splitlines()) <= 15
    cols = r.columns()
    assert list(cols)[:5] == ["V_hat", "sigma_hat", "slope", "kappa_c", "omega_c"]
    # K_b,c / K_b = κ_c / κ, with κ = τ_w/t* of the system
    np.testing.assert_allclose(cols["K_b_c_Pa_per_m"] / e.system.K_b,
                               r.kappa_c / e.system.kappa, rtol=1e-12)
    np.testing.assert_allclose(cols["V_m_per_s"], r.V_hat * e.system.V_star, rtol=1e-15)
    tau_w = e.system.kappa * e.system.t_star
    np.testing.assert_allclose(cols["f_c_Hz"][:2], r.omega_c[:2] / (2 * np.pi * tau_w))
    assert r.to_csv().splitlines()[0].startswith("V_hat,sigma_hat")
    assert '"kappa_c"' in r.to_json()
    assert r.stable(1.0).tolist() == [True, True, True]
    assert np.shape(r.stable([1e-9, 1.0])) == (2, 3)


def test_bad_input_is_refused():
    with pytest.raises(ParameterError, match="V_hat"):
        sb.stability(0.0)
    with pytest.raises(ParameterError, match="V_hat"):
        sb.stability([1.0, float("nan")])
    with pytest.raises(ParameterError, match="system"):
        sb.stability(1.0, system="gelatin")
    with pytest.raises(ParameterError, match="physical system"):
        _ = sb.stability(1.0).K_b_c
    with pytest.raises(ParameterError, match="kappa"):
        sb.stability(1.0).stable(-1.0)


def test_plot_returns_a_figure():
    pytest.importorskip("matplotlib")
    r = sb.stability(np.logspace(-0.6, 0.2, 12), FOLD,
                     system=sb.experiment("gelatin-5pct").system)
    fig = r.plot(kappa=1e-2)
    assert len(fig.axes) == 2
    fig = sb.stability([1.0, 2.0], sb.StrongBondParams()).plot()  # stable everywhere
    assert len(fig.axes) == 1


def test_the_map_of_one_velocity_warns_nothing(recwarn):
    """Found by fuzz/fuzz_cli.py (seed 47): ``stability --v 12 --plot`` let
    matplotlib's identical-xlims UserWarning through; one velocity gets a decade."""
    pytest.importorskip("matplotlib")
    r = sb.stability(12.0, sb.preset("base"))
    fig = r.plot(kappa=0.333333)
    lo, hi = fig.axes[0].get_xlim()
    assert lo == pytest.approx(4.0) and hi == pytest.approx(36.0)
    assert [str(w.message) for w in recwarn] == []
