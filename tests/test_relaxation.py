"""Quasi-steady relaxation against independent quadratures and exact laws."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

import softbond as sb
from softbond.relaxation import FrictionLaw

from conftest import PARAM_SETS


def _t_reference(V: float, V0: float, p) -> float:
    """t(V) = F(V0)/V0 - F(V)/V + ∫_V^{V0} F(v)/v² dv by mpmath tanh-sinh
    (F from the steady closed form, itself checked against mpmath)."""
    F = lambda v: float(sb.steady_stress(float(v), p))  # noqa: E731
    with mp.workdps(20):
        pts = np.geomspace(V, V0, 12)
        integral = mp.quad(lambda v: F(v) / v**2, [mp.mpf(x) for x in pts])
        return float(F(V0) / V0 - F(V) / V + integral)


CASES = [("base", 5.0), ("base", 14.0), ("gelatin", 1.5226), ("stiff-strong", 0.5),
         ("weak", 5.0)]


@pytest.mark.parametrize("name,V0", CASES)
def test_sigma_matches_independent_quadrature(name, V0):
    p = PARAM_SETS[name]
    r = sb.relax(V0, p, t_end=10.0)
    assert r.event == "completed"
    # pick velocities whose reference times span 0.01 .. 10
    v_lo = float(r.V_at(10.0))
    v_hi = float(r.V_at(0.01))
    worst = 0.0
    for V in np.geomspace(v_lo * 1.0001, v_hi * 0.9999, 12):
        t = _t_reference(V, V0, p)
        assert 0.009 < t < 10.01
        sigma_ref = float(sb.steady_stress(V, p))
        worst = max(worst, abs(r.sigma_at(t) / sigma_ref - 1))
    assert worst <= 1e-7


@pytest.mark.parametrize("name,V0", CASES)
def test_monotone_and_finite(name, V0):
    r = sb.relax(V0, PARAM_SETS[name], t_end=30.0)
    assert np.all(np.isfinite(r.sigma_hat)) and np.all(np.isfinite(r.V_hat))
    assert np.all(np.diff(r.sigma_hat) < 0) and np.all(np.diff(r.V_hat) < 0)
    assert r.sigma_hat[0] == r.sigma0_hat == pytest.approx(sb.steady_stress(V0, PARAM_SETS[name]))
    # sigma_hat on the grid is F(V_hat) and dσ/dt = -V (Eq 45) by differences
    assert np.allclose(r.sigma_hat, sb.steady_stress(r.V_hat, PARAM_SETS[name]),
                       rtol=1e-12, atol=0)
    t = np.array([0.3, 2.0])
    h = 1e-5
    dsdt = (r.sigma_at(t + h) - r.sigma_at(t - h)) / (2 * h)
    assert np.allclose(-dsdt, r.V_at(t), rtol=1e-6)


def test_exact_law_linear_plus_quadratic():
    # F = cV + bV²: t(V) = c ln(V0/V) + 2b (V0 - V) exactly
    c, b, V0 = 0.7, 0.3, 4.0
    law = FrictionLaw(lambda v: c * v + b * v * v, name="test")
    r = sb.relax(V0, law, t_end=15.0)
    V = np.geomspace(1e-5, 3.9, 40)
    t = c * np.log(V0 / V) + 2 * b * (V0 - V)
    assert np.max(np.abs(r.sigma_at(t) / (c * V + b * V * V) - 1)) < 1e-12
    assert r.decay_constant == pytest.approx(c, rel=1e-10, abs=0)
    # tail amplitude: σ ≈ C e^{-t/c} with C = c V0 e^{2 b V0 / c}
    assert r.tail_amplitude == pytest.approx(c * V0 * math.exp(2 * b * V0 / c), rel=1e-9, abs=0)


def test_impasse_of_test_law_at_predicted_time():
    # F' = (V - a)(V - b): from V0 > b the path meets F' = 0 at V = b (at_fold="stop";
    # the default jumps there, tests/test_fold.py)
    a, b, V0 = 1.0, 2.0, 4.0
    law = FrictionLaw(lambda v: v**3 / 3 - (a + b) * v**2 / 2 + a * b * v, name="cubic")

    def prim(v):
        return v * v / 2 - (a + b) * v + a * b * math.log(v)

    r = sb.relax(V0, law, at_fold="stop")
    assert r.event == "impasse"
    assert r.event_t_hat == pytest.approx(prim(V0) - prim(b), rel=1e-6, abs=0)
    assert r.event_V_hat == pytest.approx(b, rel=1e-6, abs=0)
    assert r.t_hat[-1] == pytest.approx(r.event_t_hat, rel=1e-12, abs=0)
    with pytest.raises(sb.ParameterError, match="past the end"):
        r.sigma_at(r.event_t_hat * 1.01)


def test_impasse_of_bond_model_gamma_zero():
    # base set, gamma_hat = 0: a local minimum of σ̂0 near V = 0.705
    p = PARAM_SETS["base-gamma0"]
    minimum = next(e for e in sb.steady_extrema(p) if e.kind == "minimum")
    r = sb.relax(3.0, p, at_fold="stop")
    assert r.event == "impasse"
    assert r.event_V_hat == pytest.approx(minimum.V_hat, rel=1e-6, abs=0)
    assert r.event_t_hat == pytest.approx(_t_reference(minimum.V_hat, 3.0, p), rel=1e-6, abs=0)
    # by default it jumps there and goes on, ending "completed"
    j = sb.relax(3.0, p)
    assert j.event == "completed" and len(j.jumps) == 1
    assert j.jumps[0].V_before == pytest.approx(minimum.V_hat, rel=1e-6, abs=0)
    assert j.jumps[0].t_hat == pytest.approx(r.event_t_hat, rel=1e-12, abs=0)


def test_runaway_base_gamma_zero():
    r = sb.relax(9.0, PARAM_SETS["base-gamma0"])
    assert r.event == "runaway" and r.ended_early
    assert sb.steady_stress_slope(9.0, PARAM_SETS["base-gamma0"]) < 0
    assert len(r.t_hat) == 1 and "velocity-weakening" in r.message


def test_decay_constant_and_tail():
    for name in ("base", "gelatin", "weak"):
        p = PARAM_SETS[name]
        r = sb.relax(5.0, p, t_end=60.0)
        c_steady = sb.steady_stress(1e-10, p) / 1e-10
        assert r.decay_constant == pytest.approx(c_steady, rel=1e-8, abs=0)
        t = np.array([30.0, 40.0, 60.0, 200.0])
        amp = r.sigma_at(t) * np.exp(t / r.decay_constant)
        assert np.allclose(amp, r.tail_amplitude, rtol=1e-8, atol=0)


def test_summary_and_time_to_fraction():
    p = PARAM_SETS["base"]
    r = sb.relax(5.0, p)
    t_half = r.time_to_fraction(0.5)
    assert r.sigma_at(t_half) == pytest.approx(0.5 * r.sigma0_hat, rel=1e-12, abs=0)
    s = r.summary()
    assert s["sigma_at_5"] == pytest.approx(r.sigma_at(5.0), rel=0, abs=0)
    assert s["time_to_0.5"] == t_half
    # far fraction, reached in the exponential tail
    t_tiny = r.time_to_fraction(1e-30)
    assert r.sigma_at(t_tiny) == pytest.approx(1e-30 * r.sigma0_hat, rel=1e-8, abs=0)


def test_past_t_end_the_panels_are_continued():
    """Regression: past t_end, sigma_at, time_to_fraction and the tail used
    σ̂ ∝ e^{-t̂/c} from the last panel, 20% off for the stiff-strong set at
    t̂ = 100 after t_end = 10 (σ̂0 is not yet cV̂ there); now the panels are continued."""
    p = PARAM_SETS["stiff-strong"]
    r = sb.relax(0.5, p, t_end=10.0)
    v_end = float(r.V_at(10.0))
    for V in (0.5 * v_end, 1e-3 * v_end):
        t = _t_reference(V, 0.5, p)
        assert t > 12.0
        sigma_ref = float(sb.steady_stress(V, p))
        assert r.sigma_at(t) == pytest.approx(sigma_ref, rel=1e-7, abs=0)
        assert r.time_to_fraction(sigma_ref / r.sigma0_hat) == pytest.approx(t, rel=1e-7)


def test_tail_after_a_fold_past_t_end():
    """Regression: with the fold (u_s = 0.3, jump at t̂ = 0.079) past t_end, the
    tail amplitude came from the branch before it; σ̂c e^{t̂/c} tends to it."""
    p = sb.StrongBondParams().replace(u_s=0.3)
    r = sb.relax(5.0, p, t_end=0.01)
    assert not r.jumps
    t = np.array([60.0, 200.0])
    amp = r.sigma_at(t) * np.exp(t / r.decay_constant)
    assert np.allclose(amp, r.tail_amplitude, rtol=1e-8, atol=0)
    stop = sb.relax(5.0, p, t_end=0.01, at_fold="stop")
    with pytest.raises(sb.ParameterError, match="past a fold"):
        stop.sigma_at(1.0)
    with pytest.raises(sb.ParameterError, match="never falls"):
        stop.time_to_fraction(0.01)


def test_strong_bonds_strengthen_tail():
    # c grows as u_s falls (stronger bonds), so the tail is slower
    cs = [sb.relax(5.0, sb.StrongBondParams().replace(u_s=u)).decay_constant
          for u in (0.66, 0.3, 0.1)]
    assert cs[0] < cs[1] < cs[2]


def test_bad_input():
    with pytest.raises(sb.ParameterError, match="V0_hat"):
        sb.relax(-1.0)
    with pytest.raises(sb.ParameterError, match="t_end"):
        sb.relax(5.0, t_end=-1)
    with pytest.raises(sb.ParameterError, match="n "):
        sb.relax(5.0, n=1)
    with pytest.raises(sb.ParameterError, match="times"):
        sb.relax(5.0, times=[0.0, 2.0, 1.0])
    r = sb.relax(5.0, t_end=1.0)
    with pytest.raises(sb.ParameterError, match="t_hat"):
        r.sigma_at(-1.0)


def test_tables_and_times_argument(tmp_path):
    r = sb.relax(5.0, times=np.linspace(0, 3, 31))
    assert r.t_hat.size == 31 and r.t_hat[0] == 0.0
    df = r.to_dataframe()
    assert list(df.columns) == ["t_hat", "sigma_hat", "V_hat", "bonds", "strong_bonds",
                                "branch"]
    r.to_csv(tmp_path / "r.csv")
    back = np.genfromtxt(tmp_path / "r.csv", delimiter=",", names=True)
    assert np.array_equal(back["sigma_hat"], r.sigma_hat)
    assert np.allclose(r.bonds, sb.steady_state(r.V_hat, r.params).bonds, rtol=0, atol=0)


def test_random_parameter_sets_never_fail():
    # the parameter box of the steady-state checks; every relaxation either
    # completes or reports its event, with finite, decreasing output
    rng = np.random.default_rng(1)
    for _ in range(150):
        p = sb.StrongBondParams(
            u_w=float(np.exp(rng.uniform(np.log(0.01), np.log(100)))),
            u_ws=float(np.exp(rng.uniform(0, np.log(1e3)))),
            t_wsw=float(rng.uniform(0, 50)),
            tau_ws=float(np.exp(rng.uniform(np.log(0.01), np.log(100)))),
            lambda_ws=float(np.exp(rng.uniform(np.log(0.1), np.log(20)))),
            gamma_hat=float(rng.uniform(0, 5)))
        v0 = float(np.exp(rng.uniform(np.log(1e-3), np.log(100))))
        r = sb.relax(v0, p, t_end=20.0, n=40)
        assert r.event in ("completed", "runaway")  # folds are jumped, never an impasse
        assert np.all(np.isfinite(r.sigma_hat)) and np.all(np.diff(r.sigma_hat) <= 0)
        assert np.all(np.diff(r.branch) >= 0) and r.branch[-1] == len(r.jumps)
        if r.event == "runaway":
            assert sb.steady_stress_slope(v0, p) <= 1e-9 * sb.steady_stress(v0, p) / v0


@pytest.mark.parametrize(("law", "match"), [
    (lambda v: np.ones(3), "returned shape"),
    (lambda v: None, "did not return numbers|returned shape"),
    (lambda v: ["a"] * len(v), "did not return numbers"),
])
def test_a_friction_law_that_returns_the_wrong_thing_is_named(law, match):
    with pytest.raises(sb.SolverError, match=match):
        sb.relax(2.0, FrictionLaw(law, name="mine"), t_end=5.0)


def test_a_friction_law_must_be_callable():
    with pytest.raises(sb.ParameterError, match="callable"):
        FrictionLaw(3.0)


def test_results_pickle():
    """Regression: a relaxation of the bond model did not pickle (its law held a
    closure), so results could not go through multiprocessing, dask or joblib."""
    import pickle

    r = sb.relax(5.0, PARAM_SETS["base"].replace(u_s=0.3))
    back = pickle.loads(pickle.dumps(r))
    t = np.array([0.05, 1.0, 80.0])
    assert np.array_equal(back.sigma_at(t), r.sigma_at(t))
    assert back.jumps == r.jumps and back.params == r.params


def test_stress_up_to_an_impasse():
    """Regression: with at_fold="stop" the last panel ran past the fold, where t̂(V̂)
    falls again, so times within ~7e-5 of the impasse got the exponential tail
    (2e-4 to 3e-4 off); the panel is now cut at the fold, as for a jump."""
    p = sb.StrongBondParams().replace(u_s=0.3)
    r = sb.relax(5.0, p, at_fold="stop")
    assert r.event == "impasse"
    for f in (1e-2, 1e-3, 1e-4):
        V = r.event_V_hat * (1 + f)
        t = _t_reference(V, 5.0, p)
        assert t < r.event_t_hat
        assert r.sigma_at(t) == pytest.approx(float(sb.steady_stress(V, p)), rel=1e-9, abs=0)
    assert r.sigma_hat[-1] == pytest.approx(float(sb.steady_stress(r.event_V_hat, p)),
                                            rel=1e-12, abs=0)


def test_default_grid_to_the_largest_double_for_every_n():
    """Regression (fuzz_cli seed 19): the grid's last point rounded to
    (1 + 2e-16)·t_end before its end was set, an overflow warning for t_end =
    1.8e308 at some n (12 among them); the old test used n = 60 only."""
    import warnings

    big = np.finfo(float).max
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for n in range(2, 200):
            r = sb.relax(5.0, PARAM_SETS["base"], t_end=big, n=n)
            assert r.t_hat[-1] == big and r.t_hat.size == n
            assert n == 2 or 0 < r.t_hat[1] < 1e-5  # (from the drop's scale, 0.25)
            assert np.all(np.diff(r.t_hat) > 0)


@pytest.mark.parametrize("changes,V0", [
    ({"u_ws": 1e4}, 5.0),     # the case: a fold at 0.055, t_end = 10 c = 2e5
    ({"u_ws": 10.0}, 5.0), ({"u_ws": 1e3}, 5.0), ({"u_ws": 1e10}, 5.0),
    ({"u_ws": 1e100}, 5.0), ({"u_ws": 1e100}, 0.01),
    ({"u_w": 1e3}, 5.0),      # c = 1e-6, t_end = 50: the drop 7 decades below t_end
    ({}, 5.0), ({"u_ws": 0.5}, 50.0)])
def test_default_grid_resolves_the_drop_for_every_c(changes, V0):
    """Issue 27 item 9: the grid was 5 decades below t_end = max(50, 10 c), so with a
    large c (or a tiny one) no row fell inside the initial drop. Now at least 50 rows
    lie within the first e-fold of sigma_c and before the first fold's jump; the
    e-fold time from mpmath quadrature of t(V) (its V where F(V) = sigma0/e)."""
    from scipy.optimize import brentq

    p = sb.StrongBondParams(**changes)
    r = sb.relax(V0, p)
    assert r.event == "completed"
    target = r.sigma0_hat / math.e
    if r.jumps and r.jumps[0].sigma_hat <= target:
        raise AssertionError("no case here falls by e before its first fold")
    if r.jumps:  # the e-fold comes on the slow branch, after the jump
        drop_end, t_e = r.jumps[0].t_hat, r.time_to_fraction(1 / math.e)
    else:  # F(V_e) = sigma0/e on the one rising branch, t(V_e) by mpmath
        u_e = brentq(lambda u: float(sb.steady_stress(math.exp(u), p)) - target,
                     math.log(V0) - 690.0, math.log(V0), xtol=1e-14)
        drop_end = t_e = _t_reference(math.exp(u_e), V0, p)
        assert r.time_to_fraction(1 / math.e) == pytest.approx(t_e, rel=1e-6, abs=0)
    inside = np.count_nonzero((r.t_hat > 0) & (r.t_hat <= t_e))
    in_drop = np.count_nonzero((r.t_hat > 0) & (r.t_hat < drop_end))
    assert inside >= 50 and in_drop >= 50
