"""Command-line polish: one spelling for quiet, times with a unit, the
benchmark runner's --help."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from pathlib import Path

import pytest

from softbond.cli import build_parser

from clitools import run_cli

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("argv", [["simulate", "p.toml"], ["fit", "d.csv", "--free", "t_wsw"],
                                  ["sweep", "s.toml", "--out", "o.nc"]])
@pytest.mark.parametrize("flag", ["--quiet", "--no-progress"])
def test_quiet_is_spelled_one_way_everywhere(argv, flag):
    args = build_parser().parse_args([*argv, flag])
    assert (getattr(args, "quiet", None) or getattr(args, "no_progress", None)) is True


@pytest.mark.slow
def test_relax_t_end_with_a_unit():
    # gelatin-5pct: t* = 1770 Pa / (230 kPa/m * 0.243 mm/s) = 31.67 s, so 60 s is t_hat 1.894...
    r = run_cli("relax", "--preset", "gelatin-5pct", "--t-end", "1 min", "--n", "5")
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert float(rows[-1]["t_s"]) == pytest.approx(60.0, rel=1e-12)
    assert float(rows[-1]["t_hat"]) == pytest.approx(60.0 / (1770.0 / (230e3 * 2.43e-4)),
                                                    rel=1e-12)
    bad = run_cli("relax", "--v0", "5", "--t-end", "60 s")  # no scales: refused, exit 2
    assert bad.returncode == 2 and "needs physical scales" in bad.stderr
    assert "Traceback" not in bad.stderr and bad.stdout == ""


def test_benchmark_runner_help():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--help"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "usage:" in r.stdout and "relax" in r.stdout
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "nosuch"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "unknown benchmark" in r.stderr
