"""``softbond figures`` end to end: complete curves, a verdict per figure, formats,
and the runaway case (--gamma-hat 0)."""

from __future__ import annotations

import csv
import itertools
import re
from collections import defaultdict

import pytest

from softbond.paper import T_END

from clitools import run_cli


def _curves(path):
    """{curve: [(t_hat, sigma_hat), ...]} from a long-format CSV."""
    out = defaultdict(list)
    with open(path) as fh:
        for row in csv.DictReader(fh):
            out[row["curve"]].append((float(row["t_hat"]), float(row["sigma_hat"])))
    return out


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("figs") / "figs"
    r = run_cli("figures", "--out", out, timeout=600)
    return out, r


@pytest.mark.slow
def test_seventeen_complete_curves(default_run):
    out, r = default_run
    assert r.returncode == 0, r.stderr
    curves = {}
    for k in range(1, 7):
        assert (out / f"fig{k}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        curves.update({(k, name): c for name, c in _curves(out / f"fig{k}.csv").items()})
    curves.update({(7, name): c for name, c in _curves(out / "fig7.csv").items()})
    assert len(curves) == 17
    for key, c in curves.items():
        assert c[0][0] == 0.0 and c[-1][0] == pytest.approx(T_END, rel=1e-12), key
        assert all(b[1] <= a[1] for a, b in itertools.pairwise(c)), key


def test_report_has_a_verdict_for_every_figure_and_the_console_says_the_same(default_run):
    out, r = default_run
    report = (out / "report.md").read_text()
    assert report.startswith("# The paper's Figs 1-7")
    assert "cannot be judged" not in report and "ended" not in report
    verdicts = dict(re.findall(r"^\| (\d) \| [^|]+ \| \*\*([a-z ()]+)\*\* \|", report, re.M))
    assert sorted(verdicts) == [str(k) for k in range(1, 9)]
    console = re.findall(r"^softbond figures: Fig (\d) \([^)]*(?:\([^)]*\)[^)]*)*\): "
                         r"(holds in part|holds|does not hold|fit not checkable \(data not "
                         r"tabulated\)): (.*)$", r.stderr, re.M)
    assert [n for n, _, _ in console] == [str(k) for k in range(1, 9)]
    for n, verdict, headline in console:
        assert verdicts[n] == verdict
        assert headline.replace("|", "\\|") in report
    assert "Warning" not in r.stderr and "Traceback" not in r.stderr


def test_fig8_table(default_run):
    out, _ = default_run
    assert (out / "fig8.png").stat().st_size > 1000
    rows = list(csv.DictReader(open(out / "fig8.csv")))
    assert [float(row["kappa"]) for row in rows] == [1e-2, 1e-3, 1e-4]
    dev = [float(row["max_rel_deviation"]) for row in rows]
    assert dev[0] > dev[1] > dev[2] and dev[2] < 0.015
    report = (out / "report.md").read_text()
    assert "## Fig 8" in report and f"{dev[2]:.3g}" in report


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<?xml")])
@pytest.mark.slow
def test_format(tmp_path, fmt, magic):
    out = tmp_path / "figs"
    r = run_cli("figures", "--out", out, "--format", fmt, "--no-full-model", "--n", "20")
    assert r.returncode == 0, r.stderr
    for k in range(1, 8):
        assert (out / f"fig{k}.{fmt}").read_bytes()[:len(magic)] == magic
    assert not list(out.glob("*.png")) and not (out / f"fig8.{fmt}").exists()


@pytest.mark.slow
def test_gamma_zero_names_the_runaways_and_draws_no_empty_figure(tmp_path):
    out = tmp_path / "figs"
    r = run_cli("figures", "--out", out, "--gamma-hat", "0", "--no-full-model", "--n", "20")
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert "run away" in last and "velocity-weakening" in last and "softbond simulate" in last
    for name in ("V0_hat=5", "V0_hat=14", "u_s=0.1", "t_wsw=1.5", "tau_ws=0.3",
                 "lambda_ws=4", "weak-bond limit"):
        assert name in last
    assert "not drawn: fig1, fig2, fig3, fig4, fig5, fig6" in last
    assert sorted(p.name for p in out.iterdir()) == ["fig7.csv", "fig7.png", "report.md"]
    report = (out / "report.md").read_text()
    assert report.count("**not shown**") == 12  # six table rows, six sections
    assert "4.503" in report  # the maximum of the base law, which V0_hat = 5 lies past


def test_n_has_a_cost_guard(tmp_path):
    # issue 27 item 13: --n 10000000 ran for minutes (after 200 s only fig1.png existed);
    # it is refused before any work, naming --n and the allowed size, nothing written
    from softbond.cli.figures import MAX_N

    out = tmp_path / "figs"
    r = run_cli("figures", "--out", out, "--n", "10000000", "--no-full-model", timeout=60)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("softbond: error: --n: 10000000") and f"at most {MAX_N}" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()
