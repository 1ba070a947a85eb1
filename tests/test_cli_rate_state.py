"""``softbond rate-state`` through the installed console script."""

from __future__ import annotations

import csv
import io
import math

import pytest

import softbond as sb

from clitools import run_cli


def _rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


@pytest.mark.slow
def test_rate_state_table_to_stdout_and_plot(tmp_path):
    png = tmp_path / "rs.png"
    r = run_cli("rate-state", "--V-hat", "1", "--kappa", "0.1", "--steps", "2.718281828459045",
                "--laws", "aging", "--no-profiles", "--plot", png, "--quiet")
    assert r.returncode == 0, r.stderr
    rows = _rows(r.stdout)
    assert len(rows) == 1 and rows[0]["law"] == "aging"
    p = sb.preset("base")
    secant = sb.steady_stress(math.e, p) - sb.steady_stress(1.0, p)  # over ln e = 1
    assert float(rows[0]["A_minus_B"]) == pytest.approx(secant, rel=0.01)
    assert float(rows[0]["steady_secant_slope"]) == pytest.approx(secant, rel=1e-9)
    assert png.stat().st_size > 0


@pytest.mark.slow
def test_rate_state_si_columns_with_a_physical_preset(tmp_path):
    out = tmp_path / "rs.csv"
    r = run_cli("rate-state", "--preset", "gelatin-5pct", "--kappa", "0.1", "--steps", "2.7",
                "--laws", "slip", "--no-profiles", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    row = _rows(out.read_text())[0]
    s = sb.experiment("gelatin-5pct").system
    assert float(row["A_Pa"]) == pytest.approx(float(row["A"]) * s.sigma_star, rel=1e-12)
    assert float(row["D_c_m"]) == pytest.approx(float(row["D_c"]) * s.V_star * s.tau_w,
                                                rel=1e-12)


@pytest.mark.parametrize(("args", "message"), [
    (("--V-hat", "1"), "--kappa is required"),
    (("--kappa", "0.1", "--steps", "1"), "steps"),
    (("--kappa", "-1"), "--kappa"),
    (("--kappa", "0.1", "--plot", "x.txt"), ".png, .pdf or .svg"),
    (("--healing", "0"), "--healing"),
])
def test_rate_state_bad_input_exits_2_without_traceback(tmp_path, args, message):
    r = run_cli("rate-state", *args, "--quiet", cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []  # no partial file


def test_rate_state_output_never_replaces_an_input(tmp_path):
    params = tmp_path / "p.toml"
    params.write_text('preset = "base"\n')
    r = run_cli("rate-state", "--kappa", "0.1", "--params", params, "--out", params)
    assert r.returncode == 2
    assert params.read_text() == 'preset = "base"\n'


@pytest.mark.slow
def test_healing_mode_rows_per_kappa_and_hold(tmp_path):
    r = run_cli("rate-state", "--V-hat", "1", "--healing", "0.001", "0.1", "--holds", "10",
                "100", "--no-threshold", "--quiet")
    assert r.returncode == 0, r.stderr
    rows = _rows(r.stdout)
    assert [(float(x["kappa"]), float(x["hold_t_hat"])) for x in rows] == [
        (0.001, 10.0), (0.001, 100.0), (0.1, 10.0), (0.1, 100.0)]
    assert [int(x["interior_peak"]) for x in rows] == [0, 0, 1, 1]


def test_a_failing_trial_integration_is_rejected_without_scipy_warning(tmp_path):
    """Found by fuzz/fuzz_cli.py (seed 41): a fit trial whose RSF slider LSODA
    cannot follow let scipy's ODEintWarning ("Repeated convergence failures")
    through, besides the SolverError that rejects the trial. ODEPACK's status is
    now read without the warning."""
    import os
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "softbond", "rate-state", "--quiet", "--kappa", "0.25",
         "--duration", "1", "--V-hat", "0.05", "--laws", "aging", "--joint",
         "--no-profiles"], capture_output=True, text=True, timeout=600, cwd=tmp_path,
        env={**os.environ, "PYTHONWARNINGS": "error::Warning"})
    assert proc.returncode == 0, proc.stderr
    assert "ODEintWarning" not in proc.stderr and "Traceback" not in proc.stderr


def test_a_duration_past_the_time_budget_is_refused_at_once(tmp_path):
    """Found by fuzz/fuzz_cli.py (seed 44): ``--duration 1e300`` ran the full model
    for ever; the steps' run time is now estimated (softbond._budget) and held to
    --max-hours like simulate's."""
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "softbond", "rate-state", "--quiet", "--kappa", "0.001",
         "--steps", "0.1", "--duration", "1e300", "--laws", "aging", "--no-profiles"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2
    assert "--max-hours" in proc.stderr and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_duration_too_short_to_show_slip_is_refused(tmp_path):
    """Found by fuzz/fuzz_cli.py (seed 45): ``--duration 2.2e-308`` gave steps with no
    stress change and a ZeroDivisionError traceback in the fit's scaled bounds."""
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "softbond", "rate-state", "--quiet", "--kappa", "123",
         "--duration", "2.2250738585072014e-308", "--no-profiles"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "too short" in proc.stderr and "Traceback" not in proc.stderr
