"""Where each fixed value of a fit came from (softbond.fitting.core, issue 28):
result.provenance, each dataset's V0_source, and the JSON, table and text
reports; a relaxation fit with no V0 anywhere is refused with a message."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import softbond as sb
from softbond.errors import DataFileError
from softbond.fitting import fit, model_stress
from softbond.fitting.report import fit_report
from softbond.inputs.data import RelaxationData

P = sb.preset("gelatin-5pct")
SCALES = {"sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
T = np.geomspace(0.01, 300.0, 40)
V0 = 0.37e-3
SIGMA = model_stress("relaxation", T, {**P.to_dict(), **SCALES}, V0)
BONDS = ("u_w", "u_ws", "t_wsw", "tau_ws", "lambda_ws", "gamma_hat")


def _fit(data, **kw):
    kw.setdefault("values", dict(SCALES))
    return fit(data, ["sigma_star", "V_star"], n_starts=1, profile=False, **kw)


def test_every_fixed_value_says_where_it_came_from():
    r = _fit(RelaxationData(T, SIGMA, V0=V0, source="a.csv"), params=P)
    assert set(r.fixed) == {*BONDS, "K_b"}
    for n in BONDS:
        assert r.provenance[n] == "the params argument"
    assert r.provenance["K_b"] == "the values argument"
    assert r.provenance["t_star"].startswith("derived")
    assert r.datasets[0]["V0_source"] == "the data (a.csv)"
    d = r.to_dict()
    for n in r.fixed:
        assert d["parameters"][n]["source"] == r.provenance[n]
    cols = r.columns()
    assert all(s for s, role in zip(cols["source"], cols["role"], strict=True)
               if role == "fixed")
    text = fit_report(r)
    assert "K_b:" in text and "(fixed: the values argument)" in text
    assert "from the data (a.csv)" in text
    assert "fixed (the params argument)" in repr(r) or "the params argument" in r._repr_html_()


def test_defaults_experiment_and_V0_argument_are_named():
    r = _fit((T, SIGMA), V0="0.37 mm/s")   # arrays: V0 from the argument; bonds default
    assert r.datasets[0]["V0_source"] == "the V0 argument"
    assert all(r.provenance[n].startswith("default") for n in BONDS)
    exp = sb.experiment("gelatin-5pct")
    with pytest.warns(sb.SoftbondWarning, match="V0"):
        r = _fit(RelaxationData(T, SIGMA, source="b.csv"), params=exp, values=None)
    assert r.datasets[0]["V0_source"] == "experiment 'gelatin-5pct'"
    assert r.datasets[0]["V0"] == pytest.approx(exp.V0)
    assert r.provenance["K_b"] == "experiment 'gelatin-5pct' (its physical scales)"
    assert all(r.provenance[n].startswith("experiment 'gelatin-5pct'") for n in BONDS)
    r = _fit(RelaxationData(T, SIGMA, V0=V0), sources={"K_b": "my notebook"})
    assert r.provenance["K_b"] == "my notebook"
    # a tuple of data objects is datasets, each with its own V0, not arrays
    r = _fit((RelaxationData(T, SIGMA, V0=V0, source="c.csv"),), V0="0.5 mm/s")
    assert r.datasets[0]["V0_source"] == "the data (c.csv)"
    assert r.datasets[0]["V0"] == pytest.approx(V0)


def test_no_V0_anywhere_is_refused_with_a_message():
    with pytest.raises(DataFileError, match=r"c\.csv: relaxation data need V0.*--V0"):
        _fit(RelaxationData(T, SIGMA, source="c.csv"), params=P)


@pytest.mark.slow
def test_cli_json_report_names_a_source_for_every_fixed_value(tmp_path):
    data = tmp_path / "r.csv"
    np.savetxt(data, np.column_stack([T, SIGMA]), delimiter=",", header="t_s,sigma_Pa",
               comments="")
    out = tmp_path / "fit.json"
    cmd = [sys.executable, "-m", "softbond", "fit", str(data), "--free", "sigma_star,V_star",
           "--fix", "K_b=230e3", "--init", "sigma_star=1700", "--init", "V_star=2.4e-4",
           "--V0", "0.37 mm/s",
           "--no-progress", "--no-profile", "--starts", "1", "--out", str(out),
           "--u-ws", "1.5", "--t-wsw", "2.85", "--lambda-ws", "2.5"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                          env={**__import__("os").environ, "PYTHONWARNINGS": "ignore"})
    assert proc.returncode == 0, proc.stderr
    d = json.loads(out.read_text())
    pars = d["parameters"]
    fixed = [n for n, e in pars.items() if e["role"] == "fixed"]
    assert set(fixed) == {*BONDS, "K_b"}
    assert pars["K_b"]["source"] == "flag --fix"
    assert pars["u_ws"]["source"] == "flag --u-ws"
    assert pars["u_w"]["source"] == "preset base"   # the CLI's default set
    assert pars["sigma_star"]["source"] == "flag --init"
    assert all(pars[n].get("source") for n in fixed)
    assert d["datasets"][0]["V0_source"]


def test_cli_fit_without_V0_exits_2_with_a_message(tmp_path):
    data = tmp_path / "r.csv"
    np.savetxt(data, np.column_stack([T, SIGMA]), delimiter=",", header="t_s,sigma_Pa",
               comments="")
    proc = subprocess.run([sys.executable, "-m", "softbond", "fit", str(data), "--free",
                           "sigma_star,V_star", "--fix", "K_b=230e3", "--no-progress"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert "V0" in proc.stderr and "Traceback" not in proc.stderr
