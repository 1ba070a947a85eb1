"""The one home of t* and kappa, the one preset registry, and
``softbond simulate --params / --preset`` taking kappa from it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbond as sb
from softbond.inputs import molecular
from softbond.inputs import params as params_mod

from clitools import run_cli

HOLD = """
[initial]
state = "steady"
V_hat = 2.0
[[segment]]
kind = "hold"
duration = 4.0
"""

# molecular values of a parameter file, written out by hand in SI
TAU_W, LAMBDA_W, M, N0, T, K_B = 1e-6, 1e-9, 1e-4, 1e16, 298.15, 1e11
MOLECULAR_FILE = """
preset = "base"
[molecular]
tau_w = "1 us"
lambda_w = "1 nm"
M = "0.1 mN/m"
N0 = "1e16 m^-2"
temperature = "298.15 K"
[system]
K_b = "1e11 Pa/m"
"""


def _library(kappa, params):
    return sb.simulate([sb.hold(4.0)], params, kappa=kappa, initial="steady",
                       initial_V_hat=2.0)


@pytest.mark.slow
def test_simulate_params_takes_kappa_from_the_molecular_values(tmp_path):
    (tmp_path / "p.toml").write_text(HOLD)
    (tmp_path / "m.toml").write_text(MOLECULAR_FILE)
    out = tmp_path / "sim.csv"
    r = run_cli("simulate", tmp_path / "p.toml", "--params", tmp_path / "m.toml",
                "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    kappa = K_B / (M * N0)  # by hand: 0.1
    assert kappa == pytest.approx(0.1)
    data = np.genfromtxt(out, delimiter=",", names=True)
    # t_relax = kappa t_hat is written by the run with the kappa it used
    assert np.allclose(data["t_relax"][1:] / data["t_hat"][1:], kappa, rtol=1e-9)
    lib = _library(kappa, sb.preset("base"))
    assert np.allclose(data["sigma_hat"], lib.sigma_hat, rtol=1e-9, atol=1e-15)
    # both routes to kappa agree for scales computed from the molecular values
    kT = 1.380649e-23 * T
    sigma_star, V_star = kT * N0 / LAMBDA_W, kT / (TAU_W * LAMBDA_W * M)
    assert TAU_W * K_B * V_star / sigma_star == pytest.approx(kappa, rel=1e-12)


def test_simulate_preset_gelatin_kappa_and_mismatch_warning(tmp_path):
    (tmp_path / "p.toml").write_text(HOLD)
    out = tmp_path / "sim.csv"
    r = run_cli("simulate", tmp_path / "p.toml", "--preset", "gelatin-5pct", "--out", out,
                "--quiet")
    assert r.returncode == 0, r.stderr
    # the paper's Fig 7 scales: kappa = tau_w / t* = tau_w K_b V* / sigma*
    kappa = 1e-6 * 230e3 * 2.43e-4 / 1.77e3
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert np.allclose(data["t_relax"][1:] / data["t_hat"][1:], kappa, rtol=1e-9)
    assert sb.experiment("gelatin-5pct").kappa == pytest.approx(kappa, rel=1e-12)
    # the paper's molecular estimates give K_b/(M N0) = 230e3/(1e-4 * 1e16) instead: the
    # preset says once, in its description, which kappa it uses, and no run warns
    assert "warning" not in r.stderr
    note = sb.experiment("gelatin-5pct").note
    assert "kappa = tau_w/t* = 3.16e-8" in note and "2.3e-7" in note


def test_simulate_params_bonds_from_protocol_win(tmp_path):
    from softbond.inputs.protocol import load_protocol

    prot = tmp_path / "p.toml"
    prot.write_text("kappa = 0.1\n[bonds]\ngamma_hat = 0.3\nu_s = 2.0\n" + HOLD)
    gel = sb.experiment("gelatin-5pct")
    with pytest.raises(sb.ConfigError, match=r"kappa = 0.1, but --preset gelatin-5pct gives"):
        load_protocol(prot, gel, origin="--preset gelatin-5pct")
    prot.write_text("[bonds]\ngamma_hat = 0.3\nu_s = 2.0\n" + HOLD)
    weak = sb.experiment("weak")
    with pytest.raises(sb.ConfigError, match="kappa: missing, and --preset weak has no"):
        load_protocol(prot, weak, origin="--preset weak")
    prot.write_text("kappa = 0.1\n[bonds]\ngamma_hat = 0.3\nu_s = 2.0\n" + HOLD)
    spec = load_protocol(prot, weak, origin="--preset weak")
    assert spec.kappa == 0.1
    assert spec.params.gamma_hat == 0.3  # the protocol's value
    assert spec.params.u_ws == pytest.approx(weak.params.u_w / 2.0)  # u_s = u_w/u_ws
    assert spec.params.t_wsw == weak.params.t_wsw
    assert spec.params.lambda_ws == weak.params.lambda_ws
    assert spec.experiment.provenance("gamma_hat") == f"file {prot} [bonds]"
    assert spec.experiment.provenance("u_ws") == f"file {prot} [bonds]"
    assert spec.experiment.provenance("t_wsw") == "preset weak"


@pytest.mark.parametrize("body, needle", [
    ("kappa = 0.5\n" + HOLD, "kappa = 0.5, but --preset gelatin-5pct gives kappa"),
    ('preset = "base"\n' + HOLD, "both give the base parameter set"),
])
def test_simulate_preset_conflicts_exit_2(tmp_path, body, needle):
    (tmp_path / "p.toml").write_text(body)
    out = tmp_path / "sim.csv"
    r = run_cli("simulate", tmp_path / "p.toml", "--preset", "gelatin-5pct", "--out", out)
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_simulate_preset_without_kappa_exit_2(tmp_path):
    (tmp_path / "p.toml").write_text(HOLD)
    r = run_cli("simulate", tmp_path / "p.toml", "--preset", "base")
    assert r.returncode == 2
    assert "kappa: missing" in r.stderr and "Traceback" not in r.stderr


def test_one_registry_listers():
    names = tuple(params_mod.REGISTRY)
    assert sb.preset_names() == names == sb.experiment_names()
    assert set(names) == {"base", "gelatin-5pct", "weak"}
    # the paper's Fig 7 (gelatin) is the only set with physical scales
    assert sb.physical_preset_names() == ("gelatin-5pct",)
    for name in names:
        assert sb.PRESETS[name] is sb.preset(name) is sb.experiment(name).params
        assert sb.experiment(name).note == params_mod.REGISTRY[name].note != ""
    with pytest.raises(TypeError):
        sb.PRESETS["mine"] = sb.StrongBondParams()  # read-only
    assert not hasattr(params_mod, "preset_note")
    with pytest.raises(sb.ParameterError, match="available: base, gelatin-5pct, weak"):
        sb.experiment("nope")


def test_registry_gelatin_values_are_the_papers():
    e = sb.experiment("gelatin-5pct")
    assert e.V0 == pytest.approx(0.37e-3, rel=1e-12)  # m/s
    assert e.V0_hat == pytest.approx(0.37e-3 / 2.43e-4, rel=1e-12)
    assert e.system.molecular.temperature == molecular.ROOM_TEMPERATURE
    assert e.system.molecular.kT == pytest.approx(1.380649e-23 * 298.15, rel=1e-15)


def test_the_units_shim_is_gone():
    # its names live in softbond.inputs.{molecular, physical, consistency, experiments}
    with pytest.raises(ModuleNotFoundError):
        __import__("softbond.units")
    with pytest.raises(ModuleNotFoundError):
        __import__("softbond.inputs.units")


def test_t_star_one_home_used_by_fitting():
    from softbond.fitting.model import _scales
    from softbond.inputs.physical import complete_scales, relaxation_time

    s, V, K = 1.77e3, 2.43e-4, 230e3  # Pa, m/s, Pa/m
    t = s / (K * V)  # by hand
    assert relaxation_time(s, V, K) == pytest.approx(t, rel=1e-15)
    assert sb.PhysicalSystem.from_scales(s, V, K).t_star == pytest.approx(t, rel=1e-15)
    assert complete_scales(s, None, t, K)[0] == pytest.approx(V, rel=1e-14)
    assert complete_scales(s, V, t, None)[2] == pytest.approx(K, rel=1e-14)
    assert _scales({"sigma_star": s, "t_star": t, "K_b": K}, True) == pytest.approx(
        (s, V, t, K), rel=1e-14)
    got = _scales({"sigma_star": s, "V_star": V}, False)
    assert got[:2] == (s, V) and math.isnan(got[2]) and math.isnan(got[3])
    with pytest.raises(sb.ParameterError, match="t_star"):
        relaxation_time(1e300, 1e-300, 1e-300)
