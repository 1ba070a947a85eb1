"""``softbond simulate`` through the installed console script."""

from __future__ import annotations

import numpy as np
import pytest

import softbond as sb
from softbond.steady import survival_log

from clitools import run_cli

SHORT = """
kappa = 0.1
[initial]
state = "steady"
V_hat = 2.0
[[segment]]
kind = "hold"
duration = 5.0
[[segment]]
kind = "slide"
V_hat = 2.0
duration = 5.0
"""


@pytest.mark.slow
def test_simulate_csv_and_plot(tmp_path):
    prot = tmp_path / "p.toml"
    prot.write_text(SHORT)
    out, png = tmp_path / "sim.csv", tmp_path / "sim.png"
    r = run_cli("simulate", prot, "--out", out, "--plot", png, "--validity", "--time",
                "t_relax")
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data.dtype.names[:4] == ("t_hat", "t_relax", "sigma_hat", "V_hat")
    assert "eq5_ratio" in data.dtype.names
    assert data["t_hat"][-1] == pytest.approx(10.0)
    assert np.allclose(data["t_relax"], 0.1 * data["t_hat"])
    # starts in steady sliding at V = 2: the closed-form stress
    assert data["sigma_hat"][0] == pytest.approx(sb.steady_stress(2.0), rel=1e-5, abs=0)
    # the library gives the same run
    lib = sb.simulate([sb.hold(5.0), sb.slide(2.0, 5.0)], kappa=0.1, initial="steady",
                      initial_V_hat=2.0)
    assert np.allclose(data["sigma_hat"], lib.sigma_hat, rtol=1e-12, atol=1e-15)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp*"))


def test_simulate_slide_hold_slide_to_stdout(tmp_path):
    prot = tmp_path / "shs.toml"
    prot.write_text("kappa = 0.05\n[slide_hold_slide]\nV_hat = 1.0\nhold_times = [2, 20]\n"
                    "reslide_duration = 40\n[solver]\ndt = 0.02\n")
    r = run_cli("simulate", prot, "--quiet")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("hold_t_hat,hold_t_relax,peak_sigma_hat,peak_minus_steady")
    assert len(lines) == 3
    assert r.stderr == ""


@pytest.mark.parametrize("body,args,needle", [
    ("kappa = 0\n[[segment]]\nkind='hold'\nduration=1\n", [], "kappa"),
    ("kappa = 1\n[[segment]]\nkind='slide'\nduration=1\n", [], "segment[0].V_hat"),
    ("kappa = 1\n[[segment]]\nkind='hold'\nduration=1\n[solver]\nmax_steps=3\n", [],
     "max_steps"),
    ("kappa = 1\n[[segment]]\nkind='hold'\nduration=1\n", ["--plot", "x.gif"], "--plot"),
    ("kappa = 1\n[[segment]]\nkind='hold'\nduration=1\n", ["--dt", "-1"], "dt"),
    ("kappa = 1\n[[segment]]\nkind='hold'\nduration=1\n",
     ["--out", "/nonexistent/dir/x.csv"], "does not exist"),
])
def test_simulate_bad_input_exit_2_no_output(body, args, needle, tmp_path):
    prot = tmp_path / "p.toml"
    prot.write_text(body)
    r = run_cli("simulate", "p.toml", "--out", "o.csv", "--plot", "o.png", *args,
                cwd=tmp_path)
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]


def test_simulate_missing_file(tmp_path):
    r = run_cli("simulate", "nope.toml", cwd=tmp_path)
    assert r.returncode == 2 and "nope.toml" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_simulate_writes_age_snapshots(tmp_path):
    prot = tmp_path / "p.toml"
    prot.write_text(SHORT)
    out, snaps, png = tmp_path / "sim.csv", tmp_path / "snap.csv", tmp_path / "snap.png"
    r = run_cli("simulate", prot, "--out", out, "--snapshot-times", "0", "5", "10",
                "--snapshots", snaps, "--snapshot-plot", png, "--quiet")
    assert r.returncode == 0, r.stderr
    sim = np.genfromtxt(out, delimiter=",", names=True)
    sn = np.genfromtxt(snaps, delimiter=",", names=True)
    assert sn.dtype.names == ("t_hat", "a_hat", "stretch", "bonds", "width", "density",
                              "strong", "strong_share")
    assert sorted(set(sn["t_hat"])) == [0.0, 5.0, 10.0]
    for t in (0.0, 5.0, 10.0):
        rows = sn["t_hat"] == t
        # the cohorts hold all the bonds: their sum is N/N0 of the main table then
        n_at = np.interp(t, sim["t_hat"], sim["bonds"])
        assert np.sum(sn["bonds"][rows]) == pytest.approx(n_at, rel=1e-9, abs=0)
        assert np.all(np.diff(sn["a_hat"][rows]) > 0)
    # at t = 0 the population is steady sliding at V = 2 (initial state "steady"):
    # density = (1 - N) g(a), g the closed-form survival at V = 2
    rows = sn["t_hat"] == 0.0
    n0 = float(sb.steady_state(2.0).bonds)
    g = np.exp(survival_log(2.0, sn["a_hat"][rows], sb.StrongBondParams()))
    big = sn["density"][rows] > 1e-6
    # (measured 1.6e-7: the midpoint rule of the initial cells)
    assert np.allclose(sn["density"][rows][big], ((1 - n0) * g)[big], rtol=1e-6, atol=0)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("args", "needle"), [
    (["--snapshots", "s.csv"], "need --snapshot-times"),
    (["--snapshot-times", "99", "--snapshots", "s.csv"], "snapshot_times must lie in"),
    (["--snapshot-times", "1", "--snapshot-plot", "s.txt"], "must end in .png"),
])
def test_simulate_snapshot_options_checked(tmp_path, args, needle):
    prot = tmp_path / "p.toml"
    prot.write_text(SHORT)
    r = run_cli("simulate", prot, "--quiet", *args, cwd=tmp_path)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "s.csv").exists()


@pytest.mark.slow
def test_simulate_method_flag(tmp_path):
    # the default (hybrid) adds its error estimate; --method direct gives the
    # cohort solver's columns only, and both agree within that estimate
    prot = tmp_path / "p.toml"
    prot.write_text(SHORT.replace("kappa = 0.1", "kappa = 1e-4").replace(
        "duration = 5.0", "duration = 3000.0"))
    out_h, out_d = tmp_path / "h.csv", tmp_path / "d.csv"
    assert run_cli("simulate", prot, "--out", out_h, "--quiet").returncode == 0
    r = run_cli("simulate", prot, "--out", out_d, "--quiet", "--method", "direct")
    assert r.returncode == 0, r.stderr
    h = np.genfromtxt(out_h, delimiter=",", names=True)
    d = np.genfromtxt(out_d, delimiter=",", names=True)
    assert "error_sigma_hat" in h.dtype.names and "error_sigma_hat" not in d.dtype.names
    assert h["quasi_steady"].max() == 1
    legs = [h["segment"] == k for k in (0, 1)]
    for k, rows in enumerate(legs):
        dk = d["segment"] == k
        diff = np.abs(h["sigma_hat"][rows] - np.interp(h["t_hat"][rows], d["t_hat"][dk],
                                                       d["sigma_hat"][dk]))
        assert np.all(diff <= h["error_sigma_hat"][rows] + 1e-7)
    bad = run_cli("simulate", prot, "--method", "fast")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
