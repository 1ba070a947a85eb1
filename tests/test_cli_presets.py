"""``softbond presets`` through the installed console script."""

from __future__ import annotations

import json

import pytest
import scipy.constants as const

import softbond as sb

from clitools import run_cli


def test_presets_text_lists_all():
    r = run_cli("presets")
    assert r.returncode == 0, r.stderr
    for name in ("base", "weak", "gelatin-5pct"):
        assert f"{name}:" in r.stdout
    assert "Dimensionless presets" in r.stdout and "Physical presets" in r.stdout
    assert "t_star = 31.6694 s" in r.stdout            # 1770/(230e3*2.43e-4) = 31.669...
    assert "MISMATCH" in r.stdout                       # the paper's estimates disagree
    assert r.stderr == ""                               # listed, not warned


def test_presets_json_values_by_hand():
    r = run_cli("presets", "--format", "json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert set(data) == set(sb.experiment_names())
    g = data["gelatin-5pct"]
    assert g["params"] == sb.preset("gelatin-5pct").to_dict()
    s = g["system"]
    assert (s["sigma_star"], s["V_star"], s["K_b"]) == (1770.0, 2.43e-4, 230e3)
    assert s["t_star"] == pytest.approx(1770 / (230e3 * 2.43e-4), rel=1e-15, abs=0)
    assert g["V0"] == pytest.approx(0.37e-3, rel=1e-15, abs=0)
    assert g["V0_hat"] == pytest.approx(0.37e-3 / 2.43e-4, rel=1e-15, abs=0)
    kT = const.k * 298.15
    checks = {c["quantity"]: c for c in g["consistency"]["checks"]}
    assert checks["V_star"]["ratio"] == pytest.approx(kT / (1e-6 * 1e-9 * 1e-4) / 2.43e-4,
                                                      rel=1e-12)
    assert checks["V_star"]["ok"] is False
    assert data["base"]["V0_hat"] == 5.0 and "system" not in data["base"]


def test_presets_toml_reads_back(tmp_path):
    out = tmp_path / "g.toml"
    r = run_cli("presets", "gelatin-5pct", "--format", "toml", "--out", out)
    assert r.returncode == 0, r.stderr
    e = sb.load_config(out)
    g = sb.experiment("gelatin-5pct")
    assert e.params == g.params and e.system == g.system
    assert e.V0_hat == pytest.approx(g.V0_hat, rel=1e-15, abs=0)


@pytest.mark.parametrize("args,needle", [
    (["presets", "nope"], "unknown preset"),
    (["presets", "--format", "toml"], "needs a preset NAME"),
])
def test_presets_bad_input(args, needle, tmp_path):
    r = run_cli(*args, "--out", tmp_path / "x.txt")
    assert r.returncode == 2 and needle in r.stderr
    assert "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())
