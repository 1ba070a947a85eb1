"""Identifiability and experiment design (softbond.fitting.design, softbond design).

The predicted standard errors are checked against the scatter of actual fits
to synthetic realisations (Monte Carlo, an independent route) and, for a
model linear in σ*, against the analytic Fisher information; "undetermined"
against a flat profile. The full validation: benchmarks/validate_design.py.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

import softbond as sb
from softbond.errors import ParameterError
from softbond.fitting import design as D
from softbond.fitting import fit, model_stress
from softbond.inputs.data import RelaxationData

from clitools import run_cli

P = sb.preset("gelatin-5pct")
SCALES = {"sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
TRUTH = {**P.to_dict(), **SCALES}
NOISE = 3.0  # Pa


def test_linear_parameter_matches_analytic_fisher():
    # σ* alone, with t* fixed (not K_b): σ(t) = σ* σ̂c(t/t*) and
    # se(σ*) = 1 / sqrt(Σ (σ̂c/noise)²)
    t_star = 1770.0 / (230e3 * 2.43e-4)
    vals = {"sigma_star": 1770.0, "V_star": 2.43e-4, "t_star": t_star}
    plan = [D.relaxation(0.37e-3, 300.0, 120, NOISE)]
    d = D.design(plan, ("sigma_star",), values=vals, params=P, profile=False, propose=False)
    shape = model_stress("relaxation", plan[0].x, {**P.to_dict(), **vals, "sigma_star": 1.0},
                         0.37e-3)
    se = 1 / math.sqrt(float(np.sum((shape / NOISE) ** 2)))
    assert d.stderr["sigma_star"] == pytest.approx(se, rel=1e-5)


def test_mixed_error_model_weights_points():
    # a relative part makes every uncertainty larger: every predicted error grows
    a = D.design([D.relaxation(0.37e-3, noise=NOISE)], "sigma_star,t_wsw", values=SCALES,
                 params=P, profile=False, propose=False)
    b = D.design([D.relaxation(0.37e-3, noise=NOISE, rel_noise=0.02)], "sigma_star,t_wsw",
                 values=SCALES, params=P, profile=False, propose=False)
    assert all(b.stderr[n] > a.stderr[n] for n in a.free)


@pytest.mark.slow
def test_predicted_errors_match_scatter_of_20_fits():
    plan = [D.relaxation(0.37e-3, 300.0, 150, NOISE), D.steady(1e-6, 3e-3, 40, NOISE)]
    free = ("sigma_star", "V_star", "t_wsw")
    d = D.design(plan, free, values=SCALES, params=P, profile=False, propose=False)
    rng = np.random.default_rng(3)
    vals = []
    for _ in range(20):
        sets = []
        for p in plan:
            c = model_stress(p.kind, p.x, TRUTH, p.V0)
            y = c + NOISE * rng.standard_normal(c.size)
            sets.append(RelaxationData(p.x, y, np.full(c.size, NOISE), V0=p.V0)
                        if p.kind == "relaxation" else
                        sb.SteadyData(p.x, y, np.full(c.size, NOISE)))
        init = {n: TRUTH[n] * (1 + 0.1 * rng.uniform(-1, 1)) for n in free}
        r = fit(sets, free, params=P, values={**SCALES, **init}, n_starts=1, profile=False)
        vals.append([r.values[n] for n in free])
    scatter = np.std(vals, axis=0, ddof=1)
    ratio = np.array([d.stderr[n] for n in free]) / scatter
    # the sample standard deviation of 20 values is within ±35% of the true one
    # with probability > 99%; the issue asks for a factor 1.5
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), dict(zip(free, ratio, strict=True))


def test_undetermined_is_flat():
    # weak-bond limit: t_wsw has no effect; the design calls it undetermined and
    # the profile of a fit to noisy data is flat; sigma_star is neither
    p = sb.preset("weak").replace(t_wsw=1.0)
    plan = [D.relaxation(0.37e-3, 300.0, 100, NOISE)]
    d = D.design(plan, ("sigma_star", "t_wsw"), values=SCALES, params=p, profile=True,
                 propose=False)
    assert d.undetermined == ("t_wsw",)
    assert {q.name: q.flat for q in d.profiles} == {"sigma_star": False, "t_wsw": True}
    c = model_stress("relaxation", plan[0].x, {**p.to_dict(), **SCALES}, 0.37e-3)
    data = RelaxationData(plan[0].x, c + NOISE * np.random.default_rng(0).standard_normal(c.size),
                          np.full(c.size, NOISE), V0=0.37e-3)
    r = fit(data, ("sigma_star", "t_wsw"), params=p, values=SCALES, n_starts=1)
    assert {q.name for q in r.profiles if q.flat} == set(d.undetermined)
    assert "UNDETERMINED" in d.report()


def test_proposal_shrinks_the_worst_direction():
    d = D.design([D.relaxation(0.37e-3, 300.0, 100, NOISE)], "sigma_star,V_star,t_wsw",
                 values=SCALES, params=P, profile=False)
    best = d.proposals[0]
    assert best.worst_after < best.worst_before
    # adding the proposed experiment to the plan gives the predicted errors
    d2 = D.design([*d.plan, best.experiment], d.free, values=SCALES, params=P, profile=False,
                  propose=False)
    for n in d.free:
        assert d2.stderr[n] == pytest.approx(best.stderr_after[n], rel=1e-6)
    assert max(d2.relative.values()) < max(d.relative.values())


def test_bad_plan():
    with pytest.raises(ParameterError, match="V0"):
        D.relaxation(-1.0)
    with pytest.raises(ParameterError, match="V_min"):
        D.steady(1e-3, 1e-6)
    with pytest.raises(ParameterError, match="at least one"):
        D.design([], "sigma_star", values=SCALES)


@pytest.mark.slow
def test_cli_design(tmp_path):
    out = tmp_path / "d.json"
    r = run_cli("design", "--preset", "gelatin-5pct", "--free", "sigma_star,V_star,t_wsw",
                "--relaxation", "0.37 mm/s", "--points", "100", "--no-profile", "--out", out)
    assert r.returncode == 0, r.stderr
    for section in ("[[Predicted standard errors]]", "[[Combinations]]", "[[Next experiment]]"):
        assert section in r.stdout
    d = json.loads(out.read_text())
    assert d["free"] == ["sigma_star", "V_star", "t_wsw"] and d["proposals"]


@pytest.mark.slow
def test_cli_design_bad_input():
    r = run_cli("design", "--preset", "gelatin-5pct", "--free", "sigma_star",
                "--steady", "fast:slow")
    assert r.returncode == 2
    assert r.stderr.startswith("softbond: error: --steady") and "Traceback" not in r.stderr


# -- issue 27, item 5: design under the CLI contract ----------------------------------
def _design_cli(capsys, *argv):
    from softbond.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's overflow warnings were the fault
        try:
            status = main(["design", "--preset", "gelatin-5pct", "--no-profile", *argv])
        except SystemExit as exc:
            status = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "nan" not in out, (out, err)
    return status, out, err


def test_design_with_a_singular_information_proposes_without_a_domain_error(capsys):
    # u_ws and tau_ws from one relaxation: F is singular, and v F^-1 v came out
    # negative by rounding (math domain error in math.sqrt)
    status, out, err = _design_cli(capsys, "--free", "u_ws,tau_ws")
    assert status == 0, err
    assert "undetermined" in out and "[[Next experiment]]" in out


@pytest.mark.parametrize("argv, needle", [
    (["--noise", "1e300 Pa"], "noise"),                 # OverflowError in noise ** 2
    (["--rel-noise", "1e300"], "rel_noise"),            # overflow warnings, +/- nan
    (["--relaxation", "1e300 m/s"], "beyond what the design can weigh"),
    (["--steady", "1:1e300"], "beyond what the design can weigh"),
    (["--points", "100000000"], "from 2 to 100000"),   # no cost guard: 1e6 took 11 s
])
def test_design_overflow_and_size_are_refused(capsys, argv, needle):
    status, _out, err = _design_cli(capsys, "--free", "sigma_star", *argv)
    assert status == 2
    line = err.strip().splitlines()[-1]
    assert line.startswith("softbond: error: ") and needle in line, err

