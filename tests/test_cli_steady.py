"""``softbond steady`` through the installed console script."""

from __future__ import annotations

import io

import numpy as np
import pytest

import softbond as sb

from clitools import run_cli


def test_version_and_help():
    r = run_cli("--version")
    assert r.returncode == 0 and sb.__version__ in r.stdout
    r = run_cli("--help")
    assert r.returncode == 0 and "steady" in r.stdout


def test_steady_csv_stdout_matches_library():
    r = run_cli("steady", "--v", "0.5", "5", "14", "--preset", "base", "--u-ws", "2")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "V_hat,sigma_hat,bonds,weak_bonds,strong_bonds"
    data = np.loadtxt(io.StringIO(r.stdout), delimiter=",", skiprows=1)
    p = sb.StrongBondParams(u_ws=2.0)
    # sigma from the independent quadrature route
    ref = sb.steady_stress([0.5, 5, 14], p, method="quadrature")
    assert np.allclose(data[:, 1], ref, rtol=1e-10, atol=0)
    assert np.allclose(data[:, 3] + data[:, 4], data[:, 2], rtol=0, atol=1e-15)


@pytest.mark.slow
def test_steady_range_out_and_plot(tmp_path):
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    r = run_cli("steady", "--v-range", "1e-3", "1e2", "20", "--out", out, "--plot", png)
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert len(data) == 20 and data["V_hat"][0] == pytest.approx(1e-3)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp*"))


@pytest.mark.parametrize("args,needle", [
    (["steady", "--v", "-1"], "V_hat"),
    (["steady", "--v", "1", "--u-w", "0"], "u_w"),
    (["steady", "--v", "1", "--preset", "nope"], "unknown preset"),
    (["steady", "--v-range", "5", "1", "10"], "--v-range"),
    (["steady", "--v", "abc"], "not a number"),
    (["steady"], "required"),
    (["steady", "--v", "1", "--plot", "x.gif"], "--plot"),
    (["steady", "--v", "1", "--out", "/nonexistent/dir/x.csv"], "does not exist"),
])
def test_steady_bad_input_exit_2(args, needle, tmp_path):
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())


def test_issue_examples():
    r = run_cli("steady", "--v-range", "1e-3", "100", "50")
    assert r.returncode == 0
    lines = r.stdout.strip().splitlines()
    assert lines[0] == "V_hat,sigma_hat,bonds,weak_bonds,strong_bonds" and len(lines) == 51
    r = run_cli("steady", "--u-ws", "-1", "--v", "1")
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "u_ws" in r.stderr
