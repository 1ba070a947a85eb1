"""Profile-likelihood intervals, the confidence band, and what fit() accepts.

Reference values come from independent routes: for a model linear in σ*
(the relaxation curve with t* and V* fixed, σ(t) = σ* σ̂c(t/t*)), the best σ*
for the other parameters is the linear least-squares amplitude, so the
profile χ² is computed here directly (and its crossings by brentq); the
coverage of the intervals is counted over synthetic data sets.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import softbond as sb
from softbond.errors import SoftbondWarning
from softbond.fitting import fit, model_stress
from softbond.inputs.data import RelaxationData

P = sb.preset("gelatin-5pct")
SC = {"sigma_star": 1770.0, "V_star": 2.43e-4, "t_star": 1770.0 / (230e3 * 2.43e-4)}
TRUTH = {**P.to_dict(), **SC}
V0 = 0.37e-3
T = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 119)])
NOISE = 3.0


@pytest.fixture(scope="module")
def data():
    c = model_stress("relaxation", T, TRUTH, V0, engine="exact")
    y = c + NOISE * np.random.default_rng(7).standard_normal(T.size)
    return RelaxationData(T, y, np.full(T.size, NOISE), V0=V0)


def _shape(**over):
    """σ̂c(t/t*) for sigma_star = 1 (the model is linear in sigma_star)."""
    return model_stress("relaxation", T, {**TRUTH, "sigma_star": 1.0, **over}, V0)


def _profile_chi2(d, t_wsw: float) -> float:
    """min over sigma_star of χ², by linear least squares (independent route)."""
    m = _shape(t_wsw=t_wsw) / NOISE
    y = d.sigma / NOISE
    a = float(m @ y / (m @ m))
    r = a * m - y
    return float(r @ r)


def test_linear_parameter_profile_is_the_jacobian_interval(data):
    # σ* alone free: χ²(σ*) is exactly quadratic; the n-sigma interval is
    # σ̂ ± n / sqrt(Σ (σ̂c/σ_err)²)
    r = fit(data, ("sigma_star",), params=P, values={**SC, "sigma_star": 1500.0})
    m = _shape() / NOISE
    se = 1 / math.sqrt(float(m @ m))
    best = float(m @ (data.sigma / NOISE) / (m @ m))
    assert r.values["sigma_star"] == pytest.approx(best, rel=1e-7)
    (prof,) = r.profiles
    for k in (1, 2):
        lo, hi = prof.intervals[k]
        assert lo == pytest.approx(best - k * se, abs=2e-3 * se)
        assert hi == pytest.approx(best + k * se, abs=2e-3 * se)


def test_nonlinear_profile_matches_direct_profile(data):
    # t_wsw and σ* free: the profile of t_wsw against the directly minimised χ²
    r = fit(data, ("sigma_star", "t_wsw"), params=P,
            values={**SC, "sigma_star": 1500.0, "t_wsw": 3.3})
    chi0 = _profile_chi2(data, r.values["t_wsw"])
    assert r.chisqr == pytest.approx(chi0, rel=1e-6)
    prof = next(p for p in r.profiles if p.name == "t_wsw")
    best = r.values["t_wsw"]
    for k in (1, 2):
        def g(x, k=k):
            return _profile_chi2(data, x) - chi0 - k * k
        lo = brentq(g, best * 0.5, best, xtol=1e-10)
        hi = brentq(g, best, best * 2.0, xtol=1e-10)
        width = hi - lo
        assert prof.intervals[k][0] == pytest.approx(lo, abs=5e-3 * width)
        assert prof.intervals[k][1] == pytest.approx(hi, abs=5e-3 * width)
    # the profile's points themselves lie on the direct profile
    for v, dchi in zip(prof.values, prof.delta_chisqr, strict=True):
        assert dchi == pytest.approx(_profile_chi2(data, v) - chi0, abs=1e-3 * (1 + dchi))


def test_correlated_profiles_match_lmfit_conf_interval(data):
    # σ*, V*, t_wsw (|correlation| 0.9998 for σ*, V*): lmfit's conf_interval with a
    # Δχ² probability (chi2 with 1 degree of freedom), an independent implementation
    lmfit = pytest.importorskip("lmfit")
    from scipy.stats import chi2

    free = ("sigma_star", "V_star", "t_wsw")
    vals = {"K_b": 230e3, "sigma_star": 1770.0, "V_star": 2.43e-4}
    r = fit(data, free, params=P, values=vals)
    truth = {**P.to_dict(), **vals}

    def resid(pars):
        v = {**truth, **pars.valuesdict()}
        return (model_stress("relaxation", T, v, V0) - data.sigma) / NOISE

    pars = lmfit.Parameters()
    for n in free:
        pars.add(n, value=r.values[n], min=0)
    mini = lmfit.Minimizer(resid, pars)
    best = mini.minimize(method="leastsq")
    ci = lmfit.conf_interval(mini, best, sigmas=[1, 2],
                             prob_func=lambda b, new: chi2.cdf(new.chisqr - b.chisqr, 1))
    for p in r.profiles:
        ref = [v for _, v in ci[p.name]]  # 2σ lo, 1σ lo, best, 1σ hi, 2σ hi
        width = ref[4] - ref[0]
        assert p.intervals[1] == pytest.approx((ref[1], ref[3]), abs=2e-3 * width)
        assert p.intervals[2] == pytest.approx((ref[0], ref[4]), abs=2e-3 * width)


def test_flat_profile_when_the_data_do_not_determine_a_parameter():
    # weak-bond limit: t_wsw has no effect at all (docs/model.md, "Weak-bond limit")
    p = sb.preset("weak").replace(t_wsw=1.0)
    truth = {**p.to_dict(), **SC}
    c = model_stress("relaxation", T, truth, V0)
    d = RelaxationData(T, c + NOISE * np.random.default_rng(1).standard_normal(T.size),
                       np.full(T.size, NOISE), V0=V0)
    r = fit(d, ("sigma_star", "t_wsw"), params=p, values=SC, n_starts=1)
    flat = {q.name: q.flat for q in r.profiles}
    assert flat == {"sigma_star": False, "t_wsw": True}
    assert "flat profile" in r.report()


def test_band_of_a_linear_parameter(data):
    # σ* alone: the curve's standard error is σ̂c(t) × se(σ*), exactly
    r = fit(data, ("sigma_star",), params=P, values={**SC, "sigma_star": 1500.0}, profile=False)
    _, lo, hi = r.band(0, T, n_sigma=2.0)
    se = r.stderr["sigma_star"]
    np.testing.assert_allclose((hi - lo) / 4, _shape() * se, rtol=1e-4, atol=1e-9)


def _coverage_script():
    path = Path(__file__).parents[1] / "benchmarks" / "validate_coverage.py"
    spec = importlib.util.spec_from_file_location("validate_coverage", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_profile_interval_coverage_reduced():
    # 20 of the validation script's sets (the full run uses 300): the number of
    # sets whose 68.3% (95.4%) interval holds the truth is binomial(20, p); the
    # bounds below fail with probability < 1% each for a correct interval
    cov = _coverage_script().coverage(20, seed0=77)
    for name, c in cov.items():
        assert 8 <= round(20 * c["profile_1"]) <= 19, (name, c)
        assert round(20 * c["profile_2"]) >= 16, (name, c)


class TestInputs:
    def test_arrays_frame_and_experiment(self, data):
        ref = fit(data, ("sigma_star", "t_wsw"), params=P, values=SC, profile=False)
        a = fit((data.t, data.sigma, data.sigma_err), ("sigma_star", "t_wsw"), params=P,
                values=SC, V0=V0, profile=False)
        f = fit(data.to_dataframe(), ("sigma_star", "t_wsw"), params=P, values=SC,
                V0="0.37 mm/s", profile=False)
        for r in (a, f):
            for n in ("sigma_star", "t_wsw"):
                assert r.values[n] == pytest.approx(ref.values[n], rel=1e-9)

    def test_V0_from_an_experiment_is_announced(self, data):
        import dataclasses

        no_v0 = dataclasses.replace(data, V0=None)
        exp = sb.experiment("gelatin-5pct")
        with pytest.warns(SoftbondWarning, match="no V0 in the data"):
            r = fit(no_v0, ("sigma_star", "t_wsw"), params=exp, profile=False)
        assert r.datasets[0]["V0"] == pytest.approx(exp.V0)
        assert r.values["K_b"] == pytest.approx(exp.system.K_b)

    def test_chisqr_units_and_correlation_table(self, data):
        unweighted = RelaxationData(data.t, data.sigma, V0=V0)
        r = fit(unweighted, ("sigma_star", "t_wsw"), params=P, values=SC, profile=False)
        rms = math.sqrt(np.mean(np.asarray(r.datasets[0]["residual"]) ** 2))
        assert f"RMS residual {rms:.4g} Pa" in r.report()
        assert "Pa^2" in r.report()
        tab = r.correlation_table()
        assert list(tab.index) == list(tab.columns) == ["sigma_star", "t_wsw"]
        assert tab.loc["t_wsw", "sigma_star"] == pytest.approx(r.correlation[1, 0])

    def test_profile_table_columns(self, data):
        r = fit(data, ("sigma_star", "t_wsw"), params=P, values=SC)
        df = r.to_dataframe()
        row = df[df.name == "t_wsw"].iloc[0]
        p = next(q for q in r.profiles if q.name == "t_wsw")
        assert (row.profile_lo_1sigma, row.profile_hi_1sigma) == p.intervals[1]
        assert "[[Confidence Intervals]]" in r.report()


class TestPlots:
    def test_profiles_plot_and_ax(self, data):
        pytest.importorskip("matplotlib")
        from matplotlib.figure import Figure

        from softbond.plotting import plot_fit, plot_profiles

        r = fit(data, ("sigma_star", "t_wsw"), params=P, values=SC)
        fig = plot_profiles(r)
        assert isinstance(fig, Figure) and len(fig.axes) == 2
        own = Figure()
        axes = own.subplots(1, 2)
        assert plot_profiles(r, ax=axes) is own
        fig = plot_fit(r)
        assert any("band" in t.get_text() for t in fig.axes[0].get_legend().get_texts())

    def test_corner_labels_are_scaled(self, data):
        pytest.importorskip("corner")
        import dataclasses

        from softbond.fitting import Posterior
        from softbond.plotting import plot_corner

        r = fit(data, ("sigma_star", "V_star"), params=P,
                values={"K_b": 230e3, "sigma_star": 1770.0, "V_star": 2.43e-4}, profile=False)
        rng = np.random.default_rng(0)
        s = np.column_stack([1770 + 10 * rng.standard_normal(500),
                             2.43e-4 + 1e-6 * rng.standard_normal(500)])
        post = Posterior(("sigma_star", "V_star"), s, {}, {}, {}, {}, 16, 500, 0, 1, True, "",
                         0.5)
        fig = plot_corner(dataclasses.replace(r, posterior=post))
        labels = {a.get_xlabel() for a in fig.axes} | {a.get_ylabel() for a in fig.axes}
        # engineering powers of ten outside [1e-2, 1e3): V* of order 243e-6 m/s, σ* 1.77e3 Pa
        assert "V_star ($10^{-6}$ m/s)" in labels  # numbers of order 243, not 0.000243
        assert "sigma_star ($10^{3}$ Pa)" in labels  # 1.77, not 1770
        # into a figure of the caller's: a SubFigure (its parent comes back) or a
        # Figure with the 2 x 2 axes already; any other grid is refused by name
        from matplotlib.figure import Figure

        parent = Figure()
        left, right = parent.subfigures(1, 2)
        assert plot_corner(dataclasses.replace(r, posterior=post), fig=right) is parent
        assert len(right.axes) == 4 and not left.axes
        mine = Figure()
        mine.subplots(2, 2)
        assert plot_corner(dataclasses.replace(r, posterior=post), fig=mine) is mine
        assert len(mine.axes) == 4
        wrong = Figure()
        wrong.subplots(1, 3)
        with pytest.raises(sb.ParameterError, match="fig must be empty or hold 2 x 2 axes"):
            plot_corner(dataclasses.replace(r, posterior=post), fig=wrong)


@pytest.mark.slow
def test_default_mcmc_passes_its_autocorrelation_check(data):
    pytest.importorskip("emcee")
    r = fit(data, ("sigma_star", "t_wsw"), params=P, values=SC, sample=True)
    po = r.posterior
    tau = max(po.autocorr_time.values())
    assert po.converged and po.n_steps >= 50 * tau
    assert "chain too short" not in r.report()
    # the posterior's 16-84% interval against the profile's 1-sigma one (two
    # different routes to the same, nearly Gaussian, likelihood)
    for p in r.profiles:
        lo, hi = p.intervals[1]
        width = hi - lo
        assert po.lower[p.name] == pytest.approx(lo, abs=0.15 * width)
        assert po.upper[p.name] == pytest.approx(hi, abs=0.15 * width)
