"""Steady sliding state: closed form against quadrature and mpmath."""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbond as sb

from conftest import PARAM_SETS, mp_steady_integrals, mp_steady_stress

V_GRID = np.logspace(-8, 5, 40)


def test_closed_form_matches_quadrature(param_set):
    closed = sb.steady_stress(V_GRID, param_set)
    quad = sb.steady_stress(V_GRID, param_set, method="quadrature")
    assert np.all(np.isfinite(closed))
    assert np.max(np.abs(closed / quad - 1)) <= 1e-10


@pytest.mark.parametrize("V", [1e-8, 1e-3, 0.3, 5.0, 14.0, 300.0, 1e5])
@pytest.mark.parametrize("name", ["base", "gelatin", "stiff-strong"])
@pytest.mark.slow
def test_closed_form_matches_mpmath(name, V):
    p = PARAM_SETS[name]
    ref = float(mp_steady_stress(V, p))
    assert sb.steady_stress(V, p) == pytest.approx(ref, rel=1e-13, abs=0)


def test_bond_fractions_against_mpmath():
    p = PARAM_SETS["base"]
    for V in [1e-6, 0.5, 3.0]:
        i_w, i_s, _, _ = (float(x) for x in mp_steady_integrals(V, p))
        s = sb.steady_state(V, p)
        assert float(s.weak_bonds) == pytest.approx(i_w / (1 + i_w + i_s), rel=1e-13, abs=0)
        assert float(s.strong_bonds) == pytest.approx(i_s / (1 + i_w + i_s), rel=1e-12, abs=0)


def test_fractions_consistent(param_set):
    s = sb.steady_state(V_GRID, param_set)
    assert np.all(s.weak_bonds >= 0) and np.all(s.strong_bonds >= 0)
    assert np.all(s.bonds < 1)
    assert np.max(np.abs(s.weak_bonds + s.strong_bonds - s.bonds)) <= 1e-14


def test_weak_limit_two_routes():
    # u_ws = tau_ws = lambda_ws = 1: any t_wsw gives the same model, equal to
    # the one-kind formula sigma = e^z[G1(z) - ln z E1(z)]/V / (1 + e^z E1(z)/V)
    v = np.logspace(-3, 2, 30)
    for g in (0.0, 0.1895):
        ref = None
        for t in (0.0, 0.7, 3.0, math.inf):
            p = sb.StrongBondParams(u_w=1.3, u_ws=1.0, t_wsw=t, tau_ws=1.0, lambda_ws=1.0,
                                    gamma_hat=g)
            s = sb.steady_stress(v, p)
            ref = s if ref is None else ref
            assert np.allclose(s, ref, rtol=1e-12, atol=0)
        z = 1.3 / v * np.exp(-g * v)
        one_kind = (sb.k_scaled(z) / v) / (1 + sb.e1_scaled(z) / v)
        assert np.allclose(ref, one_kind, rtol=1e-13, atol=0)


def test_zero_velocity_slope_limit(param_set):
    c = sb.zero_velocity_slope(param_set)
    for v in (1e-8, 1e-9, 1e-12):
        assert sb.steady_stress(v, param_set) / v == pytest.approx(c, rel=1e-6, abs=0)
    # and from the quadrature of the rest survival function
    i_w, i_s, j_w, j_s = (float(x) for x in mp_steady_integrals(1e-14, param_set))
    assert c == pytest.approx((j_w + j_s) / (1 + i_w + i_s), rel=1e-10, abs=0)


def test_extreme_velocities_finite():
    p = PARAM_SETS["base"]
    v = np.array([0.0, 1e-300, 1e-200, 1e-30, 1e5, 1e7])
    s = sb.steady_state(v, p)
    assert np.all(np.isfinite(s.sigma_hat)) and s.sigma_hat[0] == 0.0
    c = sb.zero_velocity_slope(p)
    assert s.sigma_hat[1] / 1e-300 == pytest.approx(c, rel=1e-12, abs=0)


def test_gamma_zero_high_velocity_weakening():
    # gamma_hat = 0: sigma falls like ln^2 V / V past its maximum near V = 5
    p = PARAM_SETS["base-gamma0"]
    peak = sb.stress_maximum(p)
    assert peak is not None and 3.0 < peak.V_hat < 8.0
    v = np.array([1e4, 1e5])
    s = sb.steady_stress(v, p)
    ratio = (s[1] / s[0]) / ((np.log(1e5) ** 2 / 1e5) / (np.log(1e4) ** 2 / 1e4))
    assert 0.7 < ratio < 1.3
    # the maximum is a maximum: neighbours lower
    for f in (0.99, 1.01):
        assert sb.steady_stress(peak.V_hat * f, p) < peak.sigma_hat
    # and a second, lower maximum with a minimum between (strong bonds vanishing)
    kinds = [e.kind for e in sb.steady_extrema(p)]
    assert kinds == ["maximum", "minimum", "maximum"]


def test_monotone_with_paper_gamma():
    assert sb.stress_maximum(PARAM_SETS["base"], V_range=(1e-3, 20.0)) is None
    s = sb.steady_stress([5.0, 9.0, 14.0], PARAM_SETS["base"])
    assert s[0] < s[1] < s[2]


def test_slope_against_difference_of_mpmath():
    p = PARAM_SETS["base"]
    for v in (0.1, 2.0, 9.0):
        h = 1e-4 * v
        ref = float((mp_steady_stress(v + h, p, 30) - mp_steady_stress(v - h, p, 30)) / (2 * h))
        assert sb.steady_stress_slope(v, p) == pytest.approx(ref, rel=1e-7, abs=0)
    assert sb.steady_stress_slope(0.0, p) == sb.zero_velocity_slope(p)


@pytest.mark.parametrize("name", ["base", "gelatin", "stiff-strong"])
def test_closed_form_slope_against_difference_of_mpmath(name):
    """The unchecked slope the hybrid solver calls every step (closed_form_slope)."""
    from softbond.steady import closed_form_slope

    p = PARAM_SETS[name]
    v = np.array([1e-3, 0.1, 2.0, 9.0, 40.0])
    got = closed_form_slope(p)(v)
    for vi, g in zip(v, got, strict=True):
        h = 1e-4 * vi
        ref = float((mp_steady_stress(vi + h, p, 30) - mp_steady_stress(vi - h, p, 30)) / (2 * h))
        assert g == pytest.approx(ref, rel=1e-7, abs=0)


def test_age_density_integrates_to_fractions():
    from scipy.integrate import quad

    p = PARAM_SETS["base"]
    s = sb.steady_state(0.5, p)
    nw = quad(lambda a: s.age_density(a)[0], 0, p.t_wsw, epsrel=1e-12)[0]
    ns = quad(lambda a: s.age_density(a)[1], p.t_wsw, np.inf, epsrel=1e-12)[0]
    assert nw == pytest.approx(float(s.weak_bonds), rel=1e-9, abs=0)
    assert ns == pytest.approx(float(s.strong_bonds), rel=1e-9, abs=0)
    n_w, n_s = s.age_density(np.array([0.0, 1.0, 3.0]))
    assert n_w[0] == pytest.approx(1 - float(s.bonds))  # births at rate 1 - N
    assert n_s[0] == 0.0 and n_w[2] == 0.0


@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf, "fast"])
def test_bad_velocity(bad):
    with pytest.raises(sb.ParameterError, match="V_hat"):
        sb.steady_stress(bad)


def test_bad_method_and_params():
    with pytest.raises(sb.ParameterError, match="method"):
        sb.steady_stress(1.0, method="euler")
    with pytest.raises(sb.ParameterError, match="StrongBondParams"):
        sb.steady_stress(1.0, {"u_w": 1})


def test_result_tables(tmp_path):
    s = sb.steady_state([0.5, 1.0], PARAM_SETS["base"])
    df = s.to_dataframe()
    assert list(df.columns) == ["V_hat", "sigma_hat", "bonds", "weak_bonds", "strong_bonds"]
    path = tmp_path / "s.csv"
    s.to_csv(path)
    back = np.genfromtxt(path, delimiter=",", names=True)
    assert np.array_equal(back["sigma_hat"], s.sigma_hat)  # 17 digits round-trip
    import json

    meta = json.loads(s.to_json())["metadata"]
    assert meta["params"]["u_ws"] == 1.5


def test_finite_and_no_warnings_over_parameter_box():
    """Issue's box: u_w in [0.01, 100], u_ws in [1, 1e3], t_wsw in [0, 50],
    tau_ws in [0.01, 100], lambda_ws in [0.1, 20], gamma_hat in [0, 5]."""
    import warnings

    from hypothesis import given, settings
    from hypothesis import strategies as st

    def logu(lo, hi):
        return st.floats(math.log(lo), math.log(hi)).map(math.exp)

    @settings(max_examples=300, deadline=None, derandomize=True)
    @given(u_w=logu(0.01, 100), u_ws=logu(1, 1e3), t_wsw=st.floats(0, 50),
           tau_ws=logu(0.01, 100), lambda_ws=logu(0.1, 20), gamma_hat=st.floats(0, 5))
    def check(u_w, u_ws, t_wsw, tau_ws, lambda_ws, gamma_hat):
        p = sb.StrongBondParams(u_w, u_ws, t_wsw, tau_ws, lambda_ws, gamma_hat)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            s = sb.steady_state(V_GRID, p)
            c = sb.zero_velocity_slope(p)
        for arr in (s.sigma_hat, s.bonds, s.weak_bonds, s.strong_bonds):
            assert np.all(np.isfinite(arr)) and np.all(arr >= 0)
        assert np.all(s.bonds < 1) and math.isfinite(c) and c > 0

    check()


def test_linear_regime_continuous_through_asymptotic_branch():
    # z = u_w/V passes 1e130 (asymptotic special-function branch) and 1e154
    # (where the continued fraction's K would be subnormal): F/V stays = c
    for p in (PARAM_SETS["base"], PARAM_SETS["gelatin"]):
        v = np.logspace(-170, -120, 200)
        ratio = sb.steady_stress(v, p) / v
        assert np.max(np.abs(ratio / sb.zero_velocity_slope(p) - 1)) < 1e-13


def _mp_rest_slope(p) -> float:
    """c = ∫ â g dâ / (1 + ∫ g dâ) at rest by mpmath quadrature (50 digits), in
    x = k1 â and x = k2 (â - t_wsw), so that huge rates are no trouble."""
    import mpmath as mp

    with mp.workdps(50):
        k1, k2, t = mp.mpf(p.u_w), mp.mpf(p.u_w) / p.u_ws * p.tau_ws, mp.mpf(p.t_wsw)
        ends = [0, *(x for x in (1, 10, 100) if x < k1 * t), k1 * t]
        i_w = mp.quad(lambda x: mp.exp(-x), ends) / k1
        j_w = mp.quad(lambda x: x * mp.exp(-x), ends) / k1 ** 2
        gw = mp.exp(-k1 * t)
        i_s = gw * mp.quad(lambda x: mp.exp(-x), [0, mp.inf]) / k2
        j_s = gw * mp.quad(lambda x: (t + x / k2) * mp.exp(-x), [0, mp.inf]) / k2
        return float((j_w + j_s) / (1 + i_w + i_s))


@pytest.mark.parametrize("changes", [{"u_ws": 1e-160}, {"u_ws": 1e-300},
                                     {"u_ws": 1e-200, "tau_ws": 1e100}, {"u_w": 1e140}])
def test_zero_velocity_slope_with_huge_rest_rates(changes):
    """Issue 27 item 10: a strong rest rate u_s tau_ws beyond 1e154 made k2**2
    overflow, refused with the opposite reason ("practically never rupture")."""
    p = sb.StrongBondParams(**changes)
    assert sb.zero_velocity_slope(p) == pytest.approx(_mp_rest_slope(p), rel=1e-13, abs=0)


def test_zero_velocity_slope_refuses_with_the_true_reason():
    with pytest.raises(sb.ParameterError, match="never rupture"):
        sb.zero_velocity_slope(sb.StrongBondParams(u_w=1e-160))
    with pytest.raises(sb.ParameterError, match=r"rupture almost at once.*smallest normal"):
        sb.zero_velocity_slope(sb.StrongBondParams(u_w=1e160))
    # the bond numbers at rest are still fine there
    assert sb.steady_state(0.0, sb.StrongBondParams(u_w=1e160)).bonds == pytest.approx(
        1e-160, rel=1e-12)
