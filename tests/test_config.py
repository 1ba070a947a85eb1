"""softbond.inputs.config: TOML parameter files with units."""

from __future__ import annotations

from pathlib import Path

import pytest
import scipy.constants as const

import softbond as sb
from softbond.errors import ConfigError
from softbond.inputs.config import dumps_config, load_config, loads_config

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

GOOD = """
[system]
sigma_star = "1.77 kPa"
V_star = "2.43e-4 m/s"
K_b = "230 kPa/m"
[bonds]
u_w = 1.0
u_ws = 1.5
t_wsw = 2.85
tau_ws = 1.0
lambda_ws = 2.5
gamma_hat = 0.1895
[experiment]
V0 = "0.37 mm/s"
"""


def _write(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_good_file_by_hand(tmp_path):
    e = load_config(_write(tmp_path, GOOD))
    assert e.params == sb.StrongBondParams(u_w=1, u_ws=1.5, t_wsw=2.85, tau_ws=1,
                                           lambda_ws=2.5, gamma_hat=0.1895)
    assert (e.system.sigma_star, e.system.V_star, e.system.K_b) == (1770.0, 2.43e-4, 230e3)
    assert e.V0_hat == pytest.approx(0.37e-3 / 2.43e-4, rel=1e-15, abs=0)
    assert e.system.t_star == pytest.approx(1770 / (230e3 * 2.43e-4), rel=1e-15, abs=0)


def test_example_gelatin_equals_preset():
    e = load_config(EXAMPLES / "gelatin.toml")
    g = sb.experiment("gelatin-5pct")
    assert e.params == g.params
    assert (e.system.sigma_star, e.system.V_star, e.system.K_b) == (
        g.system.sigma_star, g.system.V_star, g.system.K_b)
    assert e.V0_hat == g.V0_hat


def test_example_molecular_scales_by_hand():
    e = load_config(EXAMPLES / "molecular.toml")
    kT = const.k * (25 + 273.15)
    assert e.system.origin == "molecular"
    assert e.system.sigma_star == pytest.approx(kT * 1e16 / 1e-9, rel=1e-14, abs=0)
    assert e.system.V_star == pytest.approx(kT / (1e-6 * 1e-9 * 1e-4), rel=1e-14, abs=0)
    assert e.V0_hat == pytest.approx(0.37e-3 / (kT / (1e-6 * 1e-9 * 1e-4)), rel=1e-14)
    assert e.params == sb.preset("gelatin-5pct")


@pytest.mark.parametrize("sigma", ['"1770 Pa"', '"1.77e3 N/m^2"', '"1.77 kPa"',
                                   '"0.01770 bar"'])
def test_any_unit(sigma):
    e = loads_config(GOOD.replace('"1.77 kPa"', sigma))
    assert e.system.sigma_star == pytest.approx(1770.0, rel=1e-14, abs=0)


def test_preset_base_and_overrides():
    e = loads_config('preset = "gelatin-5pct"\n[bonds]\nu_ws = 3.0\n[system]\nK_b = "1 MPa/m"')
    g = sb.experiment("gelatin-5pct")
    assert e.params == g.params.replace(u_ws=3.0)
    assert e.system.K_b == 1e6 and e.system.sigma_star == 1770.0
    # the measured V0 is kept; V0_hat follows the (unchanged) V*
    assert e.V0 == pytest.approx(0.37e-3, rel=1e-15, abs=0)
    e = loads_config('preset = "gelatin-5pct"\n[system]\nV_star = "1 mm/s"')
    assert e.V0_hat == pytest.approx(0.37, rel=1e-14, abs=0)
    e = loads_config('preset = "base"\n[experiment]\nV0_hat = 9')
    assert e.system is None and e.V0_hat == 9.0 and e.params == sb.preset("base")
    e = loads_config('preset = "base"')
    assert e.V0_hat == 5.0
    e = loads_config(GOOD.replace("u_ws = 1.5", "u_s = 0.5"))
    assert e.params.u_ws == pytest.approx(2.0)
    e = loads_config(GOOD.replace("t_wsw = 2.85", "t_wsw = inf"))
    assert e.params.t_wsw == float("inf")


@pytest.mark.parametrize("name", list(sb.experiment_names()))
def test_dump_and_read_back(name, tmp_path):
    e = sb.experiment(name)
    back = load_config(_write(tmp_path, dumps_config(e)))
    assert back.params == e.params
    assert back.system == e.system
    if e.V0_hat:
        assert back.V0_hat == pytest.approx(e.V0_hat, rel=1e-15, abs=0)
    else:
        assert back.V0_hat is None


def test_molecular_file_read_back(tmp_path):
    e = load_config(EXAMPLES / "molecular.toml")
    back = loads_config(dumps_config(e))
    assert back.system == e.system and back.system.origin == "molecular"


BAD = {
    "misspelled key": (GOOD.replace("sigma_star", "sigma_str"), "system.sigma_str",
                       "unknown key"),
    "misspelled bond": (GOOD.replace("lambda_ws", "lamda_ws"), "bonds.lamda_ws",
                        "unknown key"),
    "number missing unit": (GOOD.replace('"2.43e-4 m/s"', "2.43e-4"), "system.V_star",
                            "no unit"),
    "string missing unit": (GOOD.replace('"2.43e-4 m/s"', '"2.43e-4"'), "system.V_star",
                            "no unit"),
    "velocity in kPa": (GOOD.replace('"0.37 mm/s"', '"0.37 kPa"'), "experiment.V0",
                        "not a velocity"),
    "stiffness in Pa": (GOOD.replace('"230 kPa/m"', '"230 kPa"'), "system.K_b",
                        "not a stiffness"),
    "unknown unit": (GOOD.replace('"1.77 kPa"', '"1.77 kilopascalz"'), "system.sigma_star",
                     "cannot read"),
    "negative": (GOOD.replace('"1.77 kPa"', '"-1.77 kPa"'), "system.sigma_star", "> 0"),
    "unknown table": (GOOD + "\n[sytem]\nx = 1\n", "sytem", "unknown table"),
    "unknown top key": ('pressets = "base"\n' + GOOD, "pressets", "unknown key"),
    "malformed": (GOOD.replace('V_star = "2.43e-4 m/s"', "V_star = 2.43e-4 m/s"), "",
                  "not valid TOML"),
    "bond as string": (GOOD.replace("u_w = 1.0", 'u_w = "1.0"'), "bonds.u_w",
                       "plain number"),
    "bond out of range": (GOOD.replace("u_w = 1.0", "u_w = 0.0"), "bonds.u_w", "> 0"),
    "missing bonds": (GOOD.replace("t_wsw = 2.85\n", ""), "bonds", "missing t_wsw"),
    "missing V_star": (GOOD.replace('V_star = "2.43e-4 m/s"\n', ""), "system.V_star",
                       "missing"),
    "incomplete molecular": ('preset = "base"\n[molecular]\ntau_w = "1 us"\n', "molecular",
                             "missing lambda_w, M, N0, temperature"),
    "temperature and kT": ('preset = "base"\n[molecular]\ntemperature = "300 K"\n'
                           'kT = "4e-21 J"\n', "molecular", "not both"),
    "V0 without scales": ('preset = "base"\n[experiment]\nV0 = "1 mm/s"\n', "experiment.V0",
                          "needs physical scales"),
    "V0 and V0_hat": (GOOD.replace('V0 = "0.37 mm/s"', 'V0 = "0.37 mm/s"\nV0_hat = 2'),
                      "experiment", "not both"),
    "unknown preset": ('preset = "gelatine"\n', "preset", "unknown preset"),
    "K_b alone": ('preset = "base"\n[system]\nK_b = "1 kPa/m"\n', "system.K_b",
                  "without scales"),
    "empty": ("", "", "nothing to read"),
    "table as value": ('system = 3\n', "system", "must be a table"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_files_name_file_key_reason(case, tmp_path):
    text, where, reason = BAD[case]
    path = _write(tmp_path, text, name="bad-params.toml")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert msg.startswith(str(path))
    assert where in msg and reason in msg


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read parameter file"):
        load_config(tmp_path / "nope.toml")
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError, match="UTF-8"):
        load_config(p)


def test_molecular_without_K_b_read_back():
    m = sb.PhysicalSystem.from_molecular("1 us", "1 nm", "0.1 mN/m", "1e16 m^-2", kT="4e-21 J")
    e = sb.Experiment.create(sb.preset("base"), m, V0="1 mm/s")
    text = dumps_config(e)
    assert "[system]" not in text
    back = loads_config(text)
    assert back.system == m
    assert back.V0_hat == pytest.approx(1e-3 / (4e-21 / 1e-19), rel=1e-14, abs=0)


# -- found by fuzz/fuzz_readers.py ------------------------------------------------------
@pytest.mark.parametrize("text,reason", [
    ("preset = " + "9" * 4400 + "\n", "a number is too long"),  # tomllib's ValueError
    ("bonds = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply"),  # RecursionError
    (GOOD.replace("u_w = 1.0", "u_w = 1" + "0" * 400),
     "bonds.u_w: must be finite; got an integer too large for a float"),  # OverflowError
    ('preset = "base"\n[bonds]\nu_s = -1' + "0" * 400 + "\n", "integer too large"),
    (GOOD.replace('"1.77 kPa"', '"s]"'), "system.sigma_star: cannot read"),  # TokenError
    (GOOD.replace('"1.77 kPa"', '"2**99999999999 Pa"'), "out of the floating-point range"),
])
def test_fuzzed_files_are_config_errors(tmp_path, text, reason):
    path = _write(tmp_path, text, name="fuzzed.toml")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and reason in msg, msg


def test_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"  # as Notepad writes it; used to be "not valid TOML"
    path.write_bytes(GOOD.encode("utf-8-sig"))
    assert load_config(path).V0 == pytest.approx(3.7e-4)


@pytest.mark.parametrize("call", [lambda: loads_config(None), lambda: dumps_config(None),
                                  lambda: loads_config(b"preset = 'base'")])
def test_none_and_wrong_types_are_parameter_errors(call):
    # issue 27 item 11: a TypeError/AttributeError before
    with pytest.raises(sb.ParameterError, match="takes"):
        call()


def test_provenance_of_every_value():
    e = loads_config('preset = "gelatin-5pct"\n[bonds]\nu_ws = 1.7\n[experiment]\n'
                     'kappa = 1e-3\n', "p.toml")
    assert e.provenance("u_ws") == "file p.toml [bonds]"
    assert e.provenance("u_w") == "preset gelatin-5pct"
    assert e.provenance("kappa") == "file p.toml [experiment]" and e.kappa == 1e-3
    assert e.provenance("x_max") == "default"
    with pytest.raises(sb.ParameterError, match="unknown quantity"):
        e.provenance("nope")
    with pytest.raises(sb.ConfigError, match=r"experiment\.kappa: must be > 0 and <= 1e\+06"):
        loads_config('preset = "base"\n[experiment]\nkappa = 0\n', "p.toml")
    back = loads_config(dumps_config(e))
    assert back.kappa == 1e-3 and back.params == e.params


def test_kinetics_keys_read_and_written_back():
    e = loads_config('preset = "base"\n[bonds]\nforce_law = "fene"\nx_max = 40\n'
                     'transition = "erlang"\nshape = 3\n')
    assert e.params.kinetics() == {"force_law": "fene", "x_max": 40.0,
                                   "transition": "erlang", "shape": 3}
    assert loads_config(dumps_config(e)).params == e.params
    with pytest.raises(sb.ConfigError, match=r"bonds\.force_law: .*must be one of"):
        loads_config('preset = "base"\n[bonds]\nforce_law = "hooke"\n')
    with pytest.raises(sb.ConfigError, match=r"bonds\.shape: must be an integer"):
        loads_config('preset = "base"\n[bonds]\nshape = 1.5\n')
    # the paper's model writes no kinetics key (files of 0.1 stay as they were)
    assert "force_law" not in dumps_config(sb.experiment("base"))
