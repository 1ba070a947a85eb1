"""``softbond relax`` and ``softbond figures`` through the console script."""

from __future__ import annotations

import numpy as np
import pytest

import softbond as sb

from clitools import run_cli


@pytest.mark.slow
def test_relax_csv_matches_library(tmp_path):
    out = tmp_path / "r.csv"
    r = run_cli("relax", "--v0", "5", "--t-end", "10", "--n", "50", "--out", out,
                "--plot", tmp_path / "r.png")
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data.dtype.names == ("t_hat", "sigma_hat", "V_hat", "bonds", "strong_bonds",
                                "branch")
    assert np.all(data["branch"] == 0) and r.stderr == ""
    assert len(data) == 50 and data["t_hat"][-1] == pytest.approx(10.0)
    # stress on the grid is the steady law at the creep velocity (Eq 44)
    assert np.allclose(data["sigma_hat"], sb.steady_stress(data["V_hat"]), rtol=1e-13)
    assert np.all(np.diff(data["sigma_hat"]) < 0)
    assert (tmp_path / "r.png").stat().st_size > 1000


def test_relax_runaway_exit_3(tmp_path):
    out = tmp_path / "r.csv"
    r = run_cli("relax", "--v0", "9", "--gamma-hat", "0", "--out", out)
    assert r.returncode == 3
    assert "runaway" in r.stderr and "Traceback" not in r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert np.atleast_1d(data["t_hat"])[0] == 0.0


def test_relax_impasse_exit_3_with_at_fold_stop(tmp_path):
    r = run_cli("relax", "--v0", "3", "--gamma-hat", "0", "--at-fold", "stop")
    assert r.returncode == 3 and "impasse" in r.stderr
    assert r.stdout.startswith("t_hat,sigma_hat,V_hat,bonds,strong_bonds,branch")


def test_relax_through_a_fold_exit_0_with_a_note(tmp_path):
    # tau_ws = 0.3 (the paper's Fig 4): used to end "impasse" at t_hat = 0.083, exit 3
    out = tmp_path / "r.csv"
    r = run_cli("relax", "--v0", "5", "--tau-ws", "0.3", "--t-end", "10", "--n", "100",
                "--out", out)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "fold" in lines[0] and "Traceback" not in r.stderr
    d = np.genfromtxt(out, delimiter=",", names=True)
    assert len(d) == 102 and d["t_hat"][-1] == pytest.approx(10.0)
    p = sb.StrongBondParams(tau_ws=0.3)
    (j,) = sb.relax(5.0, p, t_end=10.0).jumps
    rows = np.flatnonzero(d["t_hat"] == j.t_hat)
    assert list(d["branch"][rows]) == [0, 1]
    assert list(d["V_hat"][rows]) == [j.V_before, j.V_after]
    assert np.all(np.diff(d["branch"]) >= 0) and d["branch"][-1] == 1
    assert np.allclose(d["sigma_hat"], sb.steady_stress(d["V_hat"], p), rtol=1e-12)


@pytest.mark.parametrize("args,needle", [
    (["relax", "--v0", "-2"], "V0_hat"),
    (["relax", "--v0", "5", "--t-end", "0"], "t_end"),
    (["relax", "--v0", "5", "--n", "0"], "--n"),
    (["relax", "--v0", "5", "--tau-ws", "-1"], "tau_ws"),
    (["figures", "--gamma-hat", "-1"], "gamma_hat"),
])
def test_relax_bad_input_exit_2(args, needle, tmp_path):
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_figures_command(tmp_path):
    out = tmp_path / "figs"
    r = run_cli("figures", "--out", out, "--n", "60")
    assert r.returncode == 0, r.stderr
    for k in range(1, 7):
        assert (out / f"fig{k}.png").stat().st_size > 1000
        lines = (out / f"fig{k}.csv").read_text().splitlines()
        assert lines[0].startswith("curve,t_hat,sigma_hat")  # V_hat,branch appended
    assert (out / "fig7.png").stat().st_size > 1000
    assert (out / "fig7.csv").read_text().startswith("curve,t_s,sigma_Pa,t_hat,sigma_hat")
    report = (out / "report.md").read_text()
    assert "γ̂ = 0.1895" in report and "Fig 6" in report
    # Fig 1's data: each curve starts at the steady stress of its V0
    import csv

    rows = list(csv.DictReader(open(out / "fig1.csv")))
    first = {row["curve"]: float(row["sigma_hat"]) for row in reversed(rows)}
    for v0 in (5, 9, 14):
        assert first[f"V0_hat={v0}"] == pytest.approx(sb.steady_stress(v0), rel=1e-14, abs=0)


def test_relax_gelatin_si_columns(tmp_path):
    # gelatin preset: t* = σ*/(K_b V*) and V̂0 = V0/V*, computed here by hand
    sigma_star, v_star, k_b, v0 = 1770.0, 2.43e-4, 230e3, 0.37e-3
    t_star = sigma_star / (k_b * v_star)
    out = tmp_path / "g.csv"
    r = run_cli("relax", "--preset", "gelatin-5pct", "--t-end", "2", "--n", "40", "--out", out)
    assert r.returncode == 0, r.stderr
    d = np.genfromtxt(out, delimiter=",", names=True)
    assert d.dtype.names[-3:] == ("t_s", "sigma_Pa", "V_m_per_s")
    assert d["V_hat"][0] == pytest.approx(v0 / v_star, rel=1e-15, abs=0)
    assert np.allclose(d["t_s"], d["t_hat"] * t_star, rtol=1e-14, atol=0)
    assert np.allclose(d["sigma_Pa"], d["sigma_hat"] * sigma_star, rtol=1e-14, atol=0)
    assert np.allclose(d["V_m_per_s"], d["V_hat"] * v_star, rtol=1e-14, atol=0)


def test_gelatin_figure_in_seconds_and_pascals():
    from softbond.paper import gelatin_figure

    sigma_star, v_star, k_b = 1770.0, 2.43e-4, 230e3
    t_star = sigma_star / (k_b * v_star)
    assert t_star == pytest.approx(31.67, abs=5e-3)
    g = gelatin_figure()
    ref = sb.relax(0.37e-3 / v_star, sb.preset("gelatin-5pct"), t_end=2.0)
    for t_s in (0.0, 1.0, 10.0, 30.0):
        want = sigma_star * float(ref.sigma_at(t_s / t_star))
        got = float(g.experiment.system.stress_from_hat(g.result.sigma_at(t_s / t_star)))
        assert got == pytest.approx(want, rel=1e-10, abs=0)
    assert np.allclose(g.sigma_Pa, g.result.sigma_hat * sigma_star, rtol=1e-14)
    assert np.allclose(g.t_s, g.result.t_hat * t_star, rtol=1e-14)
