"""What softbond does at and beyond the edges of the tested parameter box.

The README's "Tested ranges" table is measured here. References are
independent of softbond: mpmath quadrature (conftest.mp_steady_stress), an
mpmath evaluation of the closed form with K by quadrature of its integral
representation (``mp_closed_stress`` below), and limit laws derived from the
definitions (linear at V̂ → 0; σ̂0/V̂ → γ̂²/(2(1+γ̂)) at V̂ → ∞ with γ̂ > 0).
"""

from __future__ import annotations

import math
import warnings

import mpmath as mp
import numpy as np
import pytest

import softbond as sb

from conftest import mp_steady_stress

P = sb.StrongBondParams

#: corners and middle of the box tested by tests/test_properties.py, and the paper's sets
EDGE_SETS = {
    "base": P(),
    "base-gamma0": P(gamma_hat=0.0),
    "weak": P.weak_bond(),
    "slow-strong": P(u_w=0.1, u_ws=20.0, t_wsw=5.0, tau_ws=0.05, lambda_ws=5.0, gamma_hat=0.5),
    "fast-strong": P(u_w=10.0, u_ws=1.0, t_wsw=0.0, tau_ws=5.0, lambda_ws=0.5, gamma_hat=0.0),
    "early-transition": P(u_w=3.0, u_ws=5.0, t_wsw=0.1, tau_ws=1.0, lambda_ws=2.0, gamma_hat=0.3),
}


def mp_rest_slope(p: sb.StrongBondParams) -> mp.mpf:
    """c = Ĵ/(1 + Î) at rest, by mpmath quadrature of g(â) = exp(-∫k)."""
    k1 = mp.mpf(p.u_w)
    k2 = mp.mpf(p.u_w) / p.u_ws * p.tau_ws
    t = mp.mpf(p.t_wsw)

    def g(a):
        return mp.exp(-k1 * a) if a < t else mp.exp(-k1 * t - k2 * (a - t))

    pts = [0, t, t + 1 / k2, t + 10 / k2, mp.inf] if t > 0 else [0, 1 / k2, 10 / k2, mp.inf]
    i = mp.quad(g, pts)
    j = mp.quad(lambda a: a * g(a), pts)
    return j / (1 + i)


def mp_k(x) -> mp.mpf:
    """K(x) = ∫0^∞ e^-s ln(1 + s/x)/(x + s) ds by quadrature in ln s."""
    x = mp.mpf(x)
    lx = mp.log(x)

    def f(u):
        s = mp.exp(u)
        return mp.exp(-s) * mp.log1p(s / x) / (x + s) * s

    pts = sorted({lx - 60, lx - 5, lx, lx + 5, mp.mpf(-5), mp.mpf(0), mp.mpf(2), mp.mpf(4.5)})
    pts = [q for q in pts if q <= 4.5]
    return mp.quad(f, [pts[0] - 100, *pts])


def mp_closed_stress(V: float, p: sb.StrongBondParams, dps: int = 30) -> mp.mpf:
    """docs/model.md's closed form in mpmath (unbounded exponents), E1 from mp.e1."""
    with mp.workdps(dps):
        V = mp.mpf(V)
        g, t, lam = mp.mpf(p.gamma_hat), mp.mpf(p.t_wsw), mp.mpf(p.lambda_ws)
        z = mp.mpf(p.u_w) / V * mp.exp(-g * V)
        Z = z * mp.exp(V * t)

        def ee(x):
            return mp.exp(x) * mp.e1(x)

        if Z - z > 10**4:  # g_w < e^-10000: the strong segment is below any double
            return (mp_k(z) / V) / (1 + ee(z) / V)
        gw = mp.exp(-(Z - z))
        zs = mp.mpf(p.u_w) / p.u_ws * p.tau_ws * lam / V * mp.exp(-g * V / lam)
        Y = zs * mp.exp(V * t / lam)
        a = V / lam
        i_w = (ee(z) - gw * ee(Z)) / V
        j_w = (mp_k(z) - gw * (mp_k(Z) + V * t * ee(Z))) / V**2
        i_s = gw * ee(Y) / a
        j_s = gw * (mp_k(Y) + a * t * ee(Y)) / a**2
        return V * (j_w + j_s) / (1 + i_w + i_s)


# -- V̂ -> 0 -------------------------------------------------------------------

@pytest.mark.parametrize("name", list(EDGE_SETS))
def test_small_velocity_is_linear_down_to_1e_300(name):
    # σ̂0 = c V̂ (1 + O(V̂)); below 1e-16 the correction is below rounding, which
    # is |ln V̂|·eps from the logarithms (1.5e-13 at 1e-300). This caught a
    # 79% error below V̂ = 1e-162 (K(z) ≈ 1/z² underflowing in the continued
    # fraction for 1e154 < z < 1e299).
    p = EDGE_SETS[name]
    c = float(mp_rest_slope(p))
    v = 10.0 ** -np.arange(16, 301, 3.5)
    s = sb.steady_state(v, p)
    assert np.all(np.abs(s.sigma_hat / (c * v) - 1) <= 1e-12)
    assert np.all(np.isfinite(s.bonds)) and np.all(s.bonds < 1)


@pytest.mark.parametrize("V", [1e-200, 1e-160, 1e-100])
def test_small_velocity_matches_survival_quadrature(V):
    p = P()
    ref = float(mp_steady_stress(V, p))
    assert sb.steady_stress(V, p) == pytest.approx(ref, rel=1e-12, abs=0)


# -- V̂ -> ∞ --------------------------------------------------------------------

@pytest.mark.parametrize("name", [n for n, p in EDGE_SETS.items() if p.gamma_hat > 0])
def test_large_velocity_limit_with_chain_friction(name):
    # With γ̂ > 0 a bond's force V̂(â - γ̂) is negative until â = γ̂ and then
    # enormous: every bond lives exactly γ̂, so Î = γ̂, Ĵ = γ̂²/2 and
    # σ̂0/V̂ -> γ̂²/(2(1 + γ̂)), N/N0 -> γ̂/(1 + γ̂). Relative corrections are
    # O(ln V̂/(γ̂V̂)), far below rounding from 1e20 on. Before the fix this
    # was NaN from V̂ ≈ 1e160 (K of an underflowed argument overflowed).
    p = EDGE_SETS[name]
    g = p.gamma_hat
    v = np.array([1e20, 1e50, 1e100, 1e160, 1e200, 1e300, 1.7e308])
    s = sb.steady_state(v, p)
    assert np.all(np.abs(s.sigma_hat / v / (g * g / (2 * (1 + g))) - 1) <= 2e-13)
    assert np.all(np.abs(s.bonds / (g / (1 + g)) - 1) <= 2e-13)


@pytest.mark.parametrize("V", [1e7, 1e20, 1e100, 1e200, 1e300, 1.7e308])
def test_large_velocity_without_chain_friction_matches_mpmath(V):
    # γ̂ = 0: σ̂0 ≈ ln²V̂/(2V̂) becomes tiny but stays a normal double; it
    # used to underflow to 0 from V̂ ≈ 1e155 because Ĵ ≈ σ̂0/V̂ was formed first.
    p = P(gamma_hat=0.0)
    ref = float(mp_closed_stress(V, p))
    assert ref > 1e-305
    assert sb.steady_stress(V, p) == pytest.approx(ref, rel=2e-13, abs=0)


# -- parameters outside the box -------------------------------------------------

OUTSIDE = [
    (1e-8, P(u_w=1e-6)), (1e5, P(u_w=1e-6)), (1e-8, P(u_w=1e6)), (1.0, P(u_w=1e6)),
    (1e-8, P(gamma_hat=5.0)), (5.0, P(gamma_hat=5.0)), (1e3, P(gamma_hat=5.0)),
    (1e-8, P(u_ws=1e6)), (1.0, P(tau_ws=1e-6)), (1.0, P(lambda_ws=1e6)),
    (1.0, P(t_wsw=50.0)), (1.0, P(t_wsw=np.inf)),
]


@pytest.mark.parametrize(("V", "p"), OUTSIDE, ids=[f"{v:g}-{i}" for i, (v, _) in
                                                   enumerate(OUTSIDE)])
def test_outside_the_box_matches_survival_quadrature(V, p):
    ref = float(mp_steady_stress(V, p))
    assert sb.steady_stress(V, p) == pytest.approx(ref, rel=1e-12, abs=0)


BAD_VELOCITIES = [-1.0, -1e-300, math.nan, math.inf, "abc", 1j, [1.0, "x"]]


@pytest.mark.parametrize("bad", BAD_VELOCITIES, ids=repr)
def test_bad_velocity_is_an_error_that_names_it(bad):
    with pytest.raises(sb.ParameterError, match="V_hat"):
        sb.steady_stress(bad)
    with pytest.raises(sb.ParameterError, match="V_hat"):
        sb.steady_state([0.5, bad] if not isinstance(bad, list) else bad)
    with pytest.raises(sb.ParameterError, match="V0_hat"):
        sb.relax(bad)


BAD_PARAMS = [
    ("u_w", 0.0), ("u_w", -1.0), ("u_w", math.inf), ("u_w", math.nan), ("u_w", "1"),
    ("u_w", True), ("u_ws", 0.0), ("u_ws", math.inf), ("tau_ws", -0.5), ("tau_ws", math.nan),
    ("lambda_ws", 0.0), ("lambda_ws", math.inf), ("t_wsw", -1e-300), ("t_wsw", math.nan),
    ("gamma_hat", -0.1), ("gamma_hat", math.inf), ("gamma_hat", None), ("u_s", 0.0),
]


@pytest.mark.parametrize(("field", "value"), BAD_PARAMS, ids=repr)
def test_bad_parameter_is_an_error_that_names_it(field, value):
    with pytest.raises(sb.ParameterError, match=field):
        P().replace(**{field: value})


# -- relaxation from the extremes ------------------------------------------------

@pytest.mark.parametrize("V0", [1e-300, 1e-250, 1e-100])
def test_relaxation_from_a_tiny_start_is_the_exponential_tail(V0):
    # F = c V̂ throughout, so σ̂c = σ̂0 e^{-t̂/c} exactly and C = σ̂0 (Eq 45).
    # tail_amplitude used to be NaN below V̂0 ≈ 1e-258 (e^{-w} overflowed).
    p = P()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = sb.relax(V0, p)
    c = float(mp_rest_slope(p))
    assert r.decay_constant == pytest.approx(c, rel=1e-14, abs=0)
    assert r.tail_amplitude == pytest.approx(r.sigma0_hat, rel=1e-10, abs=0)
    t = np.array([0.5, 2.0, 10.0])
    assert np.allclose(r.sigma_at(t), r.sigma0_hat * np.exp(-t / c), rtol=1e-10, atol=0)


def test_steady_extrema_over_the_whole_double_range():
    # V_range = (1e-300, 1e300) used to raise OverflowError (hi/lo = inf)
    p = P(gamma_hat=0.0)
    wide = sb.steady_extrema(p, V_range=(1e-300, 1e300))
    narrow = sb.steady_extrema(p)
    assert [e.kind for e in wide] == [e.kind for e in narrow]
    assert np.allclose([e.V_hat for e in wide], [e.V_hat for e in narrow], rtol=1e-6)


def test_a_stress_beyond_the_largest_double_is_an_error_that_says_so():
    # σ̂0 ≈ V̂γ̂²/(2(1 + γ̂)) = 2.08 V̂ at γ̂ = 5: above 8.6e307 it is not a double
    # (and γ̂V̂ itself overflows above 3.6e307)
    p = P(gamma_hat=5.0)
    assert sb.steady_stress(1e300, p) == pytest.approx(1e300 * 25 / 12, rel=1e-13, abs=0)
    with pytest.raises(sb.ParameterError, match="largest double"):
        sb.steady_stress(1.7e308, p)
    with pytest.raises(sb.ParameterError, match="largest double"):
        sb.steady_state([1.0, 1.7e308], p)


def test_missing_velocity_is_named_as_missing():
    with pytest.raises(sb.ParameterError, match=r"V_hat .* required; got None"):
        sb.steady_stress(None)


@pytest.mark.parametrize("V", [1e-300, 1e-100, 1e100, 1e300])
def test_slope_is_finite_at_the_extremes(V):
    # dσ̂0/dV̂ -> c as V̂ -> 0 and -> γ̂²/(2(1 + γ̂)) as V̂ -> ∞ (base set)
    p = P()
    g = p.gamma_hat
    ref = float(mp_rest_slope(p)) if V < 1 else g * g / (2 * (1 + g))
    assert sb.steady_stress_slope(V, p) == pytest.approx(ref, rel=1e-8, abs=0)


@pytest.mark.parametrize("bad", [-1.0, -1e-300, math.nan, None, "abc", [1.0, "x"]], ids=repr)
@pytest.mark.parametrize("fn", [sb.e1, sb.g1, sb.e1_scaled, sb.g1_scaled, sb.k_scaled, sb.e1_g1])
def test_special_function_bad_argument_is_a_parameter_error(fn, bad):
    with pytest.raises(sb.ParameterError, match="x must be"):
        fn(bad)


def test_special_functions_at_the_ends_of_their_domain():
    # x = 0: E1 = inf, G1 = -inf (log singularities); x = inf: all 0
    assert sb.e1(0.0) == math.inf and sb.g1(0.0) == -math.inf
    assert sb.e1(math.inf) == 0.0 and sb.g1_scaled(math.inf) == 0.0
    # scaled forms stay finite to the largest double: e^x E1 ~ 1/x
    assert sb.e1_scaled(1e300) == pytest.approx(1e-300, rel=1e-15, abs=0)


def test_strong_bonds_that_never_rupture_at_rest_are_reported_not_nan():
    # u_s/β = u_w λ τ/u_ws = 1e-400 underflows: ln of it was a math domain error
    # (ValueError) in steady_state; at rest the bond numbers are infinite
    p = P(u_ws=1e200, tau_ws=1e-200)
    s = sb.steady_state(np.array([1e-3, 1.0, 10.0]), p)
    assert np.all(np.isfinite(s.sigma_hat)) and np.all(s.bonds < 1)
    # sliding, they rupture once stretched: the closed form = direct quadrature
    quad = sb.steady_state(np.array([1e-3, 1.0, 10.0]), p, method="quadrature")
    assert np.allclose(s.sigma_hat, quad.sigma_hat, rtol=1e-10, atol=0)
    for call in (lambda: sb.steady_stress(0.0, p), lambda: sb.zero_velocity_slope(p),
                 lambda: sb.relax(1.0, p)):
        with pytest.raises(sb.ParameterError, match="never rupture"):
            call()
    with pytest.raises(sb.SolverError, match="initial='empty'"):
        sb.simulate([sb.slide(1.0, 1.0)], p, kappa=0.1, initial="rest")
    r = sb.simulate([sb.slide(1.0, 1.0)], p, kappa=0.1, initial="empty")
    assert np.all(np.isfinite(r.sigma_hat))


def test_short_weak_segment_at_the_slowest_slides():
    # V = 1e-300 with t_wsw = 1e-88: V t_wsw underflows to 0 while z = u_w/V
    # overflows; the short-segment quadrature works from ln z (z * 0 was NaN)
    p = P(u_w=1e10, t_wsw=1e-88)
    v = np.array([1e-300, 1e-8, 1.0])
    closed = sb.steady_stress(v, p)
    assert np.all(np.isfinite(closed))
    assert np.allclose(closed, sb.steady_stress(v, p, method="quadrature"), rtol=1e-10, atol=0)
