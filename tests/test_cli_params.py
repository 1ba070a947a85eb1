"""The shared parameter flags (--params FILE, --preset, scale flags) through
``softbond steady`` and the installed console script."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import scipy.constants as const

import softbond as sb

from clitools import run_cli

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
GELATIN = (EXAMPLES / "gelatin.toml").read_text()
DIMLESS_COLS = "V_hat,sigma_hat,bonds,weak_bonds,strong_bonds"


def _table(text):
    header = text.splitlines()[0]
    return header, np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.parametrize("how", [["--preset", "gelatin-5pct"],
                                 ["--params", str(EXAMPLES / "gelatin.toml")],
                                 ["--preset", "gelatin-5pct", "--sigma-star", "1.77 kPa"],
                                 ["--sigma-star", "1770", "--v-star", "0.243 mm/s",
                                  "--t-wsw", "2.85", "--tau-ws", "1", "--lambda-ws", "2.5"]])
@pytest.mark.slow
def test_steady_si_columns(how):
    r = run_cli("steady", "--v", "0.5", "1.5226", "14", *how)
    assert r.returncode == 0, r.stderr
    header, data = _table(r.stdout)
    assert header == DIMLESS_COLS + ",V_m_per_s,sigma_Pa"
    assert np.allclose(data[:, 5], data[:, 0] * 2.43e-4, rtol=1e-15, atol=0)
    assert np.allclose(data[:, 6], data[:, 1] * 1770.0, rtol=1e-15, atol=0)
    ref = sb.steady_stress([0.5, 1.5226, 14], sb.preset("gelatin-5pct"), method="quadrature")
    assert np.allclose(data[:, 1], ref, rtol=1e-10, atol=0)


def test_steady_without_scales_has_no_si_columns():
    r = run_cli("steady", "--v", "1", "--preset", "base")
    assert r.returncode == 0 and r.stdout.splitlines()[0] == DIMLESS_COLS


@pytest.mark.slow
def test_flags_override_file(tmp_path):
    r = run_cli("steady", "--v", "2", "--params", EXAMPLES / "gelatin.toml", "--u-ws", "3",
                "--v-star", "1 mm/s")
    assert r.returncode == 0, r.stderr
    _, data = _table(r.stdout)
    p = sb.preset("gelatin-5pct").replace(u_ws=3.0)
    assert data[0, 1] == pytest.approx(sb.steady_stress(2.0, p, method="quadrature"),
                                       rel=1e-10)
    assert data[0, 5] == pytest.approx(2e-3, rel=1e-15, abs=0)      # V_m_per_s with the new V*
    # --preset replaces the file's base set; the file's [bonds] still apply on top
    f = tmp_path / "p.toml"
    f.write_text('preset = "gelatin-5pct"\n[bonds]\nu_w = 2.0\n')
    r = run_cli("steady", "--v", "2", "--params", f, "--preset", "base")
    assert r.returncode == 0, r.stderr
    header, data = _table(r.stdout)
    assert header == DIMLESS_COLS
    ref = sb.steady_stress(2.0, sb.preset("base").replace(u_w=2.0), method="quadrature")
    assert data[0, 1] == pytest.approx(ref, rel=1e-10, abs=0)


@pytest.mark.slow
def test_molecular_file_scales_and_warning(tmp_path):
    r = run_cli("steady", "--v", "1", "--params", EXAMPLES / "molecular.toml")
    assert r.returncode == 0, r.stderr
    kT = const.k * 298.15
    _, data = _table(r.stdout)
    assert data[0, 5] == pytest.approx(kT / (1e-6 * 1e-9 * 1e-4), rel=1e-14, abs=0)
    assert data[0, 6] == pytest.approx(data[0, 1] * kT * 1e16 / 1e-9, rel=1e-14, abs=0)
    assert r.stderr == ""                 # scales made from molecular values: consistent
    # molecular estimates beside fitted scales: each mismatch warned, still exit 0
    f = tmp_path / "both.toml"
    f.write_text(GELATIN + '\n[molecular]\ntau_w = "1 us"\nlambda_w = "1 nm"\n'
                 'M = "0.1 mN/m"\nN0 = "1e16 m^-2"\ntemperature = "298.15 K"\n')
    r = run_cli("steady", "--v", "1", "--params", f)
    assert r.returncode == 0, r.stderr
    warn = [ln for ln in r.stderr.splitlines() if ln.startswith("softbond: warning:")]
    assert len(warn) == 3 and "Traceback" not in r.stderr
    assert any("V_star" in w and "169.4 times" in w for w in warn)


@pytest.mark.parametrize("edit,needle", [
    (("sigma_star", "sigma_str"), "system.sigma_str"),
    (('"2.43e-4 m/s"', "2.43e-4"), "system.V_star"),
    (('"0.37 mm/s"', '"0.37 kPa"'), "experiment.V0"),
    (('V_star = "2.43e-4 m/s"', "V_star = 2.43e-4 m/s"), "not valid TOML"),
])
def test_bad_file_exit_2_no_output(edit, needle, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(GELATIN.replace(*edit))
    out = tmp_path / "out.csv"
    r = run_cli("steady", "--v", "1", "--params", f, "--out", out, cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert str(f) in r.stderr and needle in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


@pytest.mark.parametrize("args,needle", [
    (["--params", "missing.toml"], "missing.toml"),
    (["--v-star", "1 kPa", "--sigma-star", "1 kPa"], "--v-star"),
    (["--sigma-star", "-3 Pa", "--v-star", "1 m/s"], "--sigma-star"),
    (["--u-w", "-1", "--params", str(EXAMPLES / "gelatin.toml")], "u_w"),
    (["--preset", "gelatine"], "unknown preset"),
])
def test_bad_flags_exit_2(args, needle, tmp_path):
    r = run_cli("steady", "--v", "1", *args, "--out", tmp_path / "o.csv", cwd=tmp_path)
    assert r.returncode == 2 and needle in r.stderr
    assert "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())
