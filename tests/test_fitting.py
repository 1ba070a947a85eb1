"""Fitting: recovery of known parameters, honest error bars, flags, joint fits.

Synthetic data are made with the exact solver (softbond.relax) and fitted
with the fast fixed-grid one, so recovery also checks the two against each
other. The truths are the generating parameters and the observed scatter
over noise realisations, never numbers printed by the fit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbond as sb
from softbond.errors import DataFileError, ParameterError
from softbond.fitting import fit, model_stress
from softbond.fitting.objective import _Objective
from softbond.fitting.parameters import _Space
from softbond.inputs.data import RelaxationData, SteadyData
from softbond.relaxation import RelaxationEnded, relax, relaxation_stress

P = sb.preset("gelatin-5pct")
SCALES = {"sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
TRUTH = {**P.to_dict(), **SCALES}
V0 = 0.37e-3
T = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])  # 300 points, s
FREE = ("sigma_star", "V_star", "t_wsw")


@pytest.fixture(scope="module")
def clean_relaxation():
    return model_stress("relaxation", T, TRUTH, V0, engine="exact")


def noisy(clean, seed, rel=0.01):
    rng = np.random.default_rng(seed)
    return clean * (1 + rel * rng.standard_normal(clean.size))


def start_30pct_away(names):
    return {n: TRUTH[n] * (1.3 if i % 2 == 0 else 0.7) for i, n in enumerate(names)}


def fixed_scales(names):
    return {k: v for k, v in SCALES.items() if k not in names}


class TestFastRelaxation:
    """The fitting engine against softbond.relax (an independent solver)."""

    @pytest.mark.parametrize("name", ["base", "gelatin-5pct", "weak"])
    @pytest.mark.parametrize("V0_hat", [0.01, 1.5, 5.0])
    def test_agrees_with_relax(self, name, V0_hat):
        p = sb.preset(name)
        t = np.concatenate([[0.0], np.geomspace(1e-4, 80.0, 199)])
        exact = relax(V0_hat, p, times=t).sigma_hat
        fast = relaxation_stress(V0_hat, p, t)
        assert np.max(np.abs(fast - exact) / exact) < 1e-6

    def test_runaway_and_impasse_are_reported(self):
        p = sb.StrongBondParams(gamma_hat=0.0)  # velocity weakening past V_hat ~ 5
        with pytest.raises(RelaxationEnded) as exc:
            relaxation_stress(7.0, p, np.linspace(0, 10, 50))
        assert exc.value.event == "runaway" == relax(7.0, p, t_end=10.0).event
        r = relax(3.0, p, t_end=10.0, at_fold="stop")
        with pytest.raises(RelaxationEnded) as exc:
            relaxation_stress(3.0, p, np.linspace(0, 10, 50), at_fold="stop")
        assert exc.value.event == "impasse" == r.event
        assert isinstance(exc.value, sb.SolverError)
        # by default both engines jump at the fold and agree past it
        t = np.linspace(0, 10, 50)
        np.testing.assert_allclose(relaxation_stress(3.0, p, t), relax(3.0, p, t_end=10.0)
                                   .sigma_at(t), rtol=1e-6)
        assert exc.value.t_hat == pytest.approx(r.event_t_hat, rel=1e-3, abs=0)
        # times before the impasse are fine
        t = np.linspace(0, 0.9 * r.event_t_hat, 20)
        np.testing.assert_allclose(relaxation_stress(3.0, p, t), r.sigma_at(t), rtol=1e-6)

    def test_failed_trial_gives_finite_residuals(self):
        p = sb.StrongBondParams(gamma_hat=0.0)
        d = RelaxationData(np.linspace(0, 100, 30), np.linspace(1000, 10, 30), V0=7.0 * 2.43e-4)
        space = _Space(("sigma_star",), (True,), (1.0,), (0.0,), (math.inf,))
        obj = _Objective([d], space, {**p.to_dict(), "V_star": 2.43e-4, "K_b": 230e3})
        r = obj(np.array([math.log(1770.0)]))
        assert np.all(np.isfinite(r)) and np.all(r > 0)
        assert obj.rejections == 1 and "runaway" in obj.last_rejection


class TestRecovery:
    def test_relaxation_recovery_from_30pct_away(self, clean_relaxation):
        y = noisy(clean_relaxation, seed=7)
        d = RelaxationData(T, y, 0.01 * clean_relaxation, V0=V0)
        r = fit(d, FREE, params=P, values={**fixed_scales(FREE), **start_30pct_away(FREE)})
        assert r.success
        assert r.ndata == 300 and r.nvarys == 3 and not r.errors_scaled
        assert all(r.identifiable.values()), r.flags
        for n in FREE:
            err = r.values[n] - TRUTH[n]
            assert abs(err) < 3 * r.stderr[n], (n, err, r.stderr[n])
            assert abs(err) < 0.05 * TRUTH[n], (n, err)
        # derived t* = sigma*/(K_b V*) and its propagated error
        t_true = SCALES["sigma_star"] / (SCALES["K_b"] * SCALES["V_star"])
        assert "t_star" in r.derived
        assert abs(r.values["t_star"] - t_true) < 3 * r.stderr["t_star"]
        # chi-square of a correct model with correct errors: N - n within ~4 sigma
        assert abs(r.chisqr - r.nfree) < 4 * math.sqrt(2 * r.nfree)

    @pytest.mark.slow
    def test_standard_errors_match_scatter_over_20_realisations(self, clean_relaxation):
        vals, ses = [], []
        for seed in range(20):
            d = RelaxationData(T, noisy(clean_relaxation, 100 + seed), 0.01 * clean_relaxation,
                               V0=V0)
            r = fit(d, FREE, params=P, values={**fixed_scales(FREE), **start_30pct_away(FREE)})
            assert not r.flags
            vals.append([r.values[n] for n in FREE])
            ses.append([r.stderr[n] for n in FREE])
        scatter = np.std(vals, axis=0, ddof=1)
        ratio = np.mean(ses, axis=0) / scatter
        assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), dict(zip(FREE, ratio, strict=True))
        bias = np.abs(np.mean(vals, axis=0) - [TRUTH[n] for n in FREE])
        assert np.all(bias < 3 * scatter / math.sqrt(20))

    def test_unweighted_fit_scales_errors_by_reduced_chisqr(self, clean_relaxation):
        y = noisy(clean_relaxation, seed=3)
        d = RelaxationData(T, y, V0=V0)  # no uncertainty column
        free = ("sigma_star", "u_ws")
        r = fit(d, free, params=P, values={**SCALES, **start_30pct_away(free)})
        assert r.errors_scaled
        assert "scaled by sqrt(reduced chi-square)" in r.report()
        for n in free:
            assert abs(r.values[n] - TRUTH[n]) < 3 * r.stderr[n]

    def test_steady_recovery(self):
        v = np.geomspace(1e-6, 3e-3, 60)
        clean = model_stress("steady", v, TRUTH)
        d = SteadyData(v, noisy(clean, 11), 0.01 * clean)
        free = ("sigma_star", "V_star")
        r = fit(d, free, params=P, values=start_30pct_away(free))
        for n in free:
            assert abs(r.values[n] - TRUTH[n]) < 3 * r.stderr[n]
            assert abs(r.values[n] - TRUTH[n]) < 0.05 * TRUTH[n]

    def test_joint_fit_two_relaxations_and_steady_curve(self):
        v = np.geomspace(1e-6, 3e-3, 40)
        sets = []
        for i, v0 in enumerate((0.37e-3, 0.08e-3)):
            t = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 149)])
            c = model_stress("relaxation", t, TRUTH, v0, engine="exact")
            sets.append(RelaxationData(t, noisy(c, 20 + i), 0.01 * c, V0=v0, name=f"r{i}"))
        c = model_stress("steady", v, TRUTH)
        sets.append(SteadyData(v, noisy(c, 30), 0.01 * c))
        free = ("sigma_star", "V_star", "t_wsw", "gamma_hat")
        r = fit(sets, free, params=P, values={"K_b": 230e3, **start_30pct_away(free)})
        assert r.ndata == 340 and len(r.datasets) == 3
        assert all(r.identifiable.values()), r.flags
        for n in free:
            assert abs(r.values[n] - TRUTH[n]) < 3 * r.stderr[n], n
            assert abs(r.values[n] - TRUTH[n]) < 0.05 * TRUTH[n], n


class TestIdentifiability:
    def test_weak_limit_makes_t_wsw_singular(self):
        # with u_ws = tau_ws = lambda_ws = 1 both bond kinds are the same:
        # t_wsw has no effect at all (docs/model.md §4, "Weak-bond limit")
        p = sb.preset("weak").replace(t_wsw=1.0)
        v = np.geomspace(1e-6, 3e-3, 40)
        clean = model_stress("steady", v, {**p.to_dict(), **SCALES})
        d = SteadyData(v, noisy(clean, 1), 0.01 * clean)
        r = fit(d, ("sigma_star", "t_wsw"), params=p, values={"V_star": 2.43e-4}, n_starts=1)
        assert "t_wsw" in r.flags and "singular" in r.flags["t_wsw"]
        assert math.isnan(r.stderr["t_wsw"])
        assert "not identifiable" in r.report()

    def test_parameter_at_a_bound_is_flagged(self, clean_relaxation):
        d = RelaxationData(T, noisy(clean_relaxation, 5), 0.01 * clean_relaxation, V0=V0)
        r = fit(d, ("sigma_star", "u_ws"), params=P, values={**SCALES, "u_ws": 2.0},
                bounds={"u_ws": (1.7, 3.0)}, n_starts=2)
        assert r.flags.get("u_ws", "").startswith("at its bound")
        assert r.values["u_ws"] == pytest.approx(1.7, rel=1e-6, abs=0)

    def test_strong_correlation_is_flagged(self):
        # a steady curve over a narrow velocity window cannot separate the scales
        v = np.geomspace(1e-5, 3e-5, 30)
        clean = model_stress("steady", v, TRUTH)
        d = SteadyData(v, noisy(clean, 2), 0.01 * clean)
        r = fit(d, ("sigma_star", "V_star"), params=P, values=SCALES, n_starts=1)
        assert abs(r.correlation[0, 1]) > 0.99
        assert "correlation" in r.flags["sigma_star"]


class TestResult:
    @pytest.fixture(scope="class")
    @classmethod
    def result(cls):
        v = np.geomspace(1e-6, 3e-3, 40)
        clean = model_stress("steady", v, TRUTH)
        d = SteadyData(v, noisy(clean, 4), 0.01 * clean, source="steady.csv")
        return fit(d, ("sigma_star", "V_star", "u_ws"), params=P,
                   values=start_30pct_away(("sigma_star", "V_star", "u_ws")))

    def test_frozen(self, result):
        with pytest.raises(AttributeError):
            result.chisqr = 0.0

    def test_statistics_follow_their_definitions(self, result):
        d = result.datasets[0]
        r = (np.asarray(d["sigma"]) - np.asarray(d["model"])) / np.asarray(d["sigma_err"])
        assert result.chisqr == pytest.approx(float(r @ r), rel=1e-9, abs=0)
        n, k = result.ndata, result.nvarys
        assert result.redchi == pytest.approx(result.chisqr / (n - k))
        assert result.aic == pytest.approx(n * math.log(result.chisqr / n) + 2 * k)
        assert result.bic == pytest.approx(n * math.log(result.chisqr / n) + math.log(n) * k)
        c = result.correlation
        np.testing.assert_allclose(c, c.T)
        np.testing.assert_allclose(np.diag(c), 1.0)

    def test_report_has_lmfit_sections(self, result):
        text = result.report()
        for s in ("[[Fit Statistics]]", "[[Variables]]", "chi-square", "reduced chi-square",
                  "Akaike info crit", "Bayesian info crit", "(init = ", "(fixed: "):
            assert s in text
        line = next(ln for ln in text.splitlines() if ln.strip().startswith("u_ws:"))
        assert "+/-" in line and "%" in line

    def test_json_and_dataframe(self, result):
        import json

        d = json.loads(result.to_json())
        assert set(d["parameters"]) >= {"u_w", "u_ws", "t_wsw", "tau_ws", "lambda_ws",
                                        "gamma_hat", "sigma_star", "V_star"}
        assert d["parameters"]["u_ws"]["role"] == "free"
        assert d["parameters"]["u_w"]["role"] == "fixed"
        assert d["statistics"]["ndata"] == 40
        df = result.to_dataframe()
        assert set(df["name"]) >= {"sigma_star", "u_ws", "gamma_hat"}


class TestArguments:
    def test_unknown_names(self):
        d = SteadyData(np.geomspace(1e-5, 1e-3, 10), np.ones(10))
        with pytest.raises(ParameterError, match=r"unknown parameter.*u_x"):
            fit(d, "u_x", values=SCALES)
        with pytest.raises(ParameterError, match="values: unknown"):
            fit(d, "u_ws", values={**SCALES, "bogus": 1})

    def test_over_determined_scales(self):
        d = SteadyData(np.geomspace(1e-5, 1e-3, 10), np.ones(10))
        with pytest.raises(ParameterError, match="at most three"):
            fit(d, "u_ws", values={**SCALES, "t_star": 30.0})

    def test_initial_value_outside_bounds_is_an_error_not_clipped(self):
        d = SteadyData(np.geomspace(1e-5, 1e-3, 10), np.ones(10))
        with pytest.raises(ParameterError, match="outside its bounds"):
            fit(d, "u_ws", values=SCALES, bounds={"u_ws": (2.0, 3.0)})

    def test_too_few_points(self):
        d = SteadyData(np.array([1e-5, 1e-4]), np.ones(2), source="two.csv")
        with pytest.raises(DataFileError, match=r"two\.csv: 2 data point"):
            fit(d, "u_ws,sigma_star", values=SCALES)

    def test_relaxation_needs_V0(self):
        d = RelaxationData(np.linspace(0, 1, 10), np.ones(10), source="r.csv")
        with pytest.raises(DataFileError, match=r"r\.csv: relaxation data need V0"):
            fit(d, "u_ws", values=SCALES)


class TestPosterior:
    def test_mcmc_medians_intervals_and_short_chain_warning(self):
        pytest.importorskip("emcee")
        v = np.geomspace(1e-6, 3e-3, 40)
        clean = model_stress("steady", v, TRUTH)
        d = SteadyData(v, noisy(clean, 9), 0.01 * clean)
        free = ("sigma_star", "u_ws")
        r = fit(d, free, params=P, values={"V_star": 2.43e-4, "u_ws": 1.6},
                sample=True, n_steps=400, n_walkers=16, seed=1)
        po = r.posterior
        assert po is not None and po.samples.shape[1] == 2
        for n in free:
            half = 0.5 * (po.upper[n] - po.lower[n])
            # a near-Gaussian posterior: 68% half-width ~ the Jacobian error bar
            assert 0.6 < half / r.stderr[n] < 1.6, (n, half, r.stderr[n])
            assert abs(po.median[n] - r.values[n]) < 0.5 * r.stderr[n]
        short = fit(d, free, params=P, values={"V_star": 2.43e-4, "u_ws": 1.6},
                    sample=True, n_steps=30, n_walkers=16, seed=1, n_starts=1)
        assert not short.posterior.converged
        assert "chain too short" in short.posterior.message
        assert "chain too short" in short.report()


@pytest.mark.parametrize(("scale", "err", "match"), [
    (0.0, None, "every stress is 0"),
    (1e300, None, "largest stress in Pa is 1e\\+300"),
    (1e-300, None, "largest stress in Pa is 1e-300"),
    (1.0, 1e-120, "largest stress/uncertainty"),
])
def test_stresses_a_fit_cannot_handle_are_rejected_before_fitting(scale, err, match):
    # these gave NaN standard errors (chi2 or the Jacobian's singular values
    # over- or underflowed) where they should have said the unit looks wrong
    t = np.linspace(0.0, 100.0, 40)
    s = scale * np.linspace(1.0, 0.5, 40)
    e = None if err is None else np.full(40, err)
    d = RelaxationData(t, s, e, V0=3.7e-4)
    with pytest.raises(DataFileError, match=match):
        fit(d, ["sigma_star", "V_star"], params=sb.preset("gelatin-5pct"),
            values={"K_b": 230e3, "V_star": 3e-4})


def test_one_engine_vocabulary():
    # fitting and the relaxation front name their one engine the same way; the old
    # names are deprecated aliases, anything else is refused by name
    from softbond.fitting.model import ENGINES as FIT_ENGINES
    from softbond.relaxation.front import ENGINES as FRONT_ENGINES

    assert FIT_ENGINES == FRONT_ENGINES == ("exact",)
    t = np.array([0.0, 1.0, 10.0])
    exact = model_stress("relaxation", t, TRUTH, V0, engine="exact")
    with pytest.warns(DeprecationWarning, match="one relaxation engine"):
        alias = model_stress("relaxation", t, TRUTH, V0, engine="fast")
    np.testing.assert_array_equal(alias, exact)
    with pytest.raises(sb.ParameterError, match="engine must be 'exact'"):
        model_stress("relaxation", t, TRUTH, V0, engine="grid")


def test_fitting_exports_no_private_names():
    import softbond.fitting as fitting

    assert not [n for n in fitting.__all__ if n.startswith("_")]
