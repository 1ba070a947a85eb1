"""Physical units (softbond.inputs.molecular, physical, experiments): scales,
conversions, consistency report, experiments.

Reference values are computed here by hand (scipy.constants for k_B), never
taken from the code under test.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pint
import pytest
import scipy.constants as const

import softbond as sb
from softbond.errors import ParameterError, SoftbondWarning
from softbond.inputs._pint import registry
from softbond.inputs.experiments import Experiment, experiment
from softbond.inputs.molecular import MolecularParameters
from softbond.inputs.physical import PhysicalSystem

# The paper's Fig 7 numbers (docs/model.md), in SI, typed in by hand.
SIGMA, VSTAR, KB, V0 = 1770.0, 2.43e-4, 230e3, 0.37e-3
TAU_W, LAMBDA_W, M, N0 = 1e-6, 1e-9, 1e-4, 1e16

KINDS = ["velocity", "stress", "time", "length", "age"]


@pytest.fixture
def gel() -> PhysicalSystem:
    return PhysicalSystem.from_scales("1.77 kPa", "2.43e-4 m/s", "230 kPa/m",
                                      molecular={"tau_w": "1 us"})


def _pair(system, kind):
    return getattr(system, f"{kind}_to_hat"), getattr(system, f"{kind}_from_hat")


# -- round trips ----------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_round_trip_physical_hat_physical(gel, kind):
    rng = np.random.default_rng(4)
    x = 10.0 ** rng.uniform(-12, 12, 2000) * rng.choice([-1, 1], 2000)
    to_hat, from_hat = _pair(gel, kind)
    back = from_hat(to_hat(x))
    assert isinstance(back, np.ndarray) and back.shape == x.shape
    assert np.max(np.abs(back / x - 1)) <= 1e-14
    hat = 10.0 ** rng.uniform(-12, 12, 2000)
    assert np.max(np.abs(to_hat(from_hat(hat)) / hat - 1)) <= 1e-14


@pytest.mark.parametrize("kind", KINDS)
def test_round_trip_molecular_system(kind):
    s = PhysicalSystem.from_molecular("2 us", "0.7 nm", "3 mN/m", "2e15 m^-2", "50 kPa/m",
                                      temperature="310 K")
    to_hat, from_hat = _pair(s, kind)
    x = np.geomspace(1e-9, 1e9, 301)
    assert np.max(np.abs(from_hat(to_hat(x)) / x - 1)) <= 1e-14


def test_scales_by_hand(gel):
    # each conversion against the defining formula, computed here
    t_star = SIGMA / (KB * VSTAR)
    assert gel.velocity_to_hat(1e-3) == pytest.approx(1e-3 / VSTAR, rel=1e-15, abs=0)
    assert gel.stress_from_hat(2.0) == pytest.approx(2 * SIGMA, rel=1e-15, abs=0)
    assert gel.time_from_hat(3.0) == pytest.approx(3 * t_star, rel=1e-15, abs=0)
    assert gel.length_from_hat(1.0) == pytest.approx(SIGMA / KB, rel=1e-15, abs=0)
    assert gel.length_star == pytest.approx(VSTAR * t_star, rel=1e-15, abs=0)
    assert gel.age_from_hat(2.85) == pytest.approx(2.85e-6, rel=1e-15, abs=0)


def test_gelatin_t_star_and_V0_hat():
    e = experiment("gelatin-5pct")
    t_star = 1770 / (230e3 * 2.43e-4)
    assert e.system.t_star == pytest.approx(t_star, rel=1e-15, abs=0)
    assert round(e.system.t_star, 2) == 31.67           # the 31.67 s
    assert e.V0_hat == pytest.approx(0.37e-3 / 2.43e-4, rel=1e-15, abs=0)
    assert round(e.V0_hat, 4) == 1.5226                 # the 1.5226
    assert e.V0 == pytest.approx(V0, rel=1e-15, abs=0)
    assert e.params == sb.preset("gelatin-5pct")


# -- inputs ---------------------------------------------------------------------

def test_units_strings_quantities_and_si_agree(gel):
    ureg = registry()
    a = gel.velocity_to_hat("0.37 mm/s")
    b = gel.velocity_to_hat(ureg.Quantity(0.37, "mm/s"))
    c = gel.velocity_to_hat(0.37e-3)
    d = gel.velocity_to_hat("1.332 m/h")
    assert a == b == pytest.approx(c, rel=1e-15, abs=0)
    assert d == pytest.approx(1.332 / 3600 / VSTAR, rel=1e-14, abs=0)
    arr = gel.stress_to_hat(ureg.Quantity(np.array([1.0, 2.0]), "kPa"))
    assert np.allclose(arr, [1000 / SIGMA, 2000 / SIGMA], rtol=1e-15, atol=0)
    # a quantity from a different registry is accepted too
    other = pint.UnitRegistry()
    assert gel.time_to_hat(other.Quantity(1, "minute")) == pytest.approx(
        60 / (SIGMA / (KB * VSTAR)), rel=1e-15)
    assert isinstance(gel.velocity_to_hat(1.0), float)
    assert isinstance(gel.velocity_to_hat([1.0]), np.ndarray)


def test_as_quantity(gel):
    q = gel.velocity_from_hat([1.0, 2.0], as_quantity=True)
    assert np.allclose(q.to("mm/s").magnitude, [0.243, 0.486], rtol=1e-14)
    assert gel.time_from_hat(1.0, as_quantity=True).to("s").magnitude == pytest.approx(
        SIGMA / (KB * VSTAR), rel=1e-15)


@pytest.mark.parametrize("method,value,needle", [
    ("velocity_to_hat", "0.37 kPa", "velocity"),
    ("stress_to_hat", "1 m/s", "stress"),
    ("time_to_hat", "3 m", "time"),
    ("length_to_hat", "2 s", "length"),
    ("velocity_to_hat", "0.37", "no unit"),
    ("velocity_to_hat", "0.37 blorps", "cannot read"),
    ("stress_to_hat", [1.0, np.nan], "NaN"),
    ("stress_to_hat", {"a": 1}, "stress"),
    ("velocity_from_hat", "1 m/s", "dimensionless"),
])
def test_wrong_dimension_names_quantity_and_dimension(gel, method, value, needle):
    with pytest.raises(ParameterError, match=needle):
        getattr(gel, method)(value)


def test_wrong_dimension_in_constructors():
    with pytest.raises(ParameterError, match=r"V_star.*velocity"):
        PhysicalSystem.from_scales("1.77 kPa", "2.43e-4 kPa", "230 kPa/m")
    with pytest.raises(ParameterError, match=r"K_b.*stiffness.*Pa/m"):
        PhysicalSystem.from_scales("1.77 kPa", "2.43e-4 m/s", "230 kPa")
    with pytest.raises(ParameterError, match=r"sigma_star.*> 0"):
        PhysicalSystem.from_scales(-1.0, 1.0)
    with pytest.raises(ParameterError, match=r"M \(chain stiffness M\).*force per length"):
        PhysicalSystem.from_molecular("1 us", "1 nm", "0.1 mN", "1e16 m^-2", kT="4e-21 J")
    with pytest.raises(ParameterError, match="exactly one of temperature"):
        PhysicalSystem.from_molecular("1 us", "1 nm", "0.1 mN/m", "1e16 m^-2")
    with pytest.raises(ParameterError, match="exactly one"):
        PhysicalSystem.from_molecular("1 us", "1 nm", "0.1 mN/m", "1e16 m^-2",
                                      temperature="300 K", kT="4e-21 J")
    with pytest.raises(ParameterError, match="unknown molecular"):
        MolecularParameters.create(tau=1.0)


def test_missing_K_b_and_tau_w_are_clear_errors():
    s = PhysicalSystem.from_scales("1 kPa", "1 mm/s")
    assert s.velocity_to_hat("1 mm/s") == pytest.approx(1.0)
    with pytest.raises(ParameterError, match="K_b"):
        s.t_star
    with pytest.raises(ParameterError, match="tau_w"):
        PhysicalSystem.from_scales("1 kPa", "1 mm/s", "1 kPa/m").age_to_hat(1.0)
    assert not s.has_kappa
    with pytest.raises(ParameterError, match="kappa"):
        PhysicalSystem.from_scales("1 kPa", "1 mm/s", "1 kPa/m").kappa


def test_frozen(gel):
    with pytest.raises(dataclasses.FrozenInstanceError):
        gel.sigma_star = 1.0


# -- molecular scales -------------------------------------------------------------

@pytest.mark.parametrize("thermal", [{"temperature": "300 K"}, {"temperature": "26.85 degC"},
                                     {"temperature": 300.0}, {"kT": const.k * 300}])
def test_scales_from_molecular_by_hand(thermal):
    s = PhysicalSystem.from_molecular("1 us", "1 nm", "0.1 mN/m", "1e16 m^-2", "230 kPa/m",
                                      **thermal)
    kT = const.k * 300.0
    sigma = kT * N0 / LAMBDA_W
    vstar = kT / (TAU_W * LAMBDA_W * M)
    assert s.sigma_star == pytest.approx(sigma, rel=1e-14, abs=0)
    assert s.V_star == pytest.approx(vstar, rel=1e-14, abs=0)
    assert s.t_star == pytest.approx(sigma / (KB * vstar), rel=1e-14, abs=0)
    assert s.kappa == pytest.approx(KB / (M * N0), rel=1e-14, abs=0)
    assert s.kappa == pytest.approx(TAU_W / s.t_star, rel=1e-14, abs=0)
    assert s.origin == "molecular"
    # scales made from molecular values are consistent with them
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert s.consistency().ok


def test_gamma_hat_from_molecular():
    m = MolecularParameters.create(tau_w="1 us", M="0.1 mN/m", gamma="2e-11 N*s/m")
    assert m.gamma_hat == pytest.approx(2e-11 / (1e-6 * 1e-4), rel=1e-15, abs=0)
    with pytest.raises(ParameterError, match="gamma"):
        MolecularParameters.create(gamma="1 N/m")


# -- consistency report -------------------------------------------------------------

def test_paper_estimates_are_inconsistent_with_fitted_scales():
    e = experiment("gelatin-5pct")
    kT = const.k * 298.15
    v_ratio = kT / (TAU_W * LAMBDA_W * M) / VSTAR
    s_ratio = kT * N0 / LAMBDA_W / SIGMA
    assert 160 < v_ratio < 180                      # "about 170 times"
    with pytest.warns(SoftbondWarning) as rec:
        report = e.consistency()
    msgs = [str(w.message) for w in rec]
    assert len(msgs) == len(report.mismatches) == 3
    assert {c.quantity for c in report.mismatches} == {"V_star", "sigma_star", "kappa"}
    assert report["V_star"].ratio == pytest.approx(v_ratio, rel=1e-12, abs=0)
    assert report["sigma_star"].ratio == pytest.approx(s_ratio, rel=1e-12, abs=0)
    assert report["kappa"].implied == pytest.approx(KB / (M * N0), rel=1e-12, abs=0)
    assert report["kappa"].given == pytest.approx(TAU_W * KB * VSTAR / SIGMA, rel=1e-12, abs=0)
    assert any("169.4" in m and "V_star" in m for m in msgs)
    assert any("23.26" in m and "sigma_star" in m for m in msgs)
    # the dimensionless ratios the paper quotes (tau_s, lambda_s, t_ws) do agree
    for q in ("tau_ws", "lambda_ws", "t_wsw"):
        assert report[q].ok
    assert not report.ok and "MISMATCH" in str(report)


def test_consistency_never_raises_and_can_be_quiet():
    e = experiment("gelatin-5pct")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        report = e.consistency(warn=False)
    assert len(report.mismatches) == 3
    assert Experiment().consistency(warn=False).ok
    d = report.to_dict()
    assert d["ok"] is False and len(d["checks"]) == 6


def test_consistency_tolerance():
    s = PhysicalSystem.from_scales(const.k * 300 * N0 / LAMBDA_W * 1.05, "1 m/s",
                                   molecular={"N0": N0, "lambda_w": LAMBDA_W,
                                              "temperature": 300.0})
    assert s.consistency(warn=False, rtol=0.1).ok
    assert not s.consistency(warn=False, rtol=0.01).ok


# -- experiments ----------------------------------------------------------------------

def test_experiments():
    assert sb.experiment("base").system is None and sb.experiment("base").V0_hat == 5.0
    assert sb.experiment("base").params == sb.preset("base")
    assert sb.physical_preset_names() == ("gelatin-5pct",)
    with pytest.raises(ParameterError, match="unknown preset"):
        sb.experiment("nope")
    with pytest.raises(ParameterError, match="needs a physical system"):
        Experiment.create(V0="1 mm/s")
    with pytest.raises(ParameterError, match="not both"):
        Experiment.create(V0_hat=1.0, V0=1.0)
    e = Experiment.create(sb.preset("base"), PhysicalSystem.from_scales(1.0, 2.0), V0="4 m/s")
    assert e.V0_hat == 2.0 and e.V0 == 4.0
    with pytest.warns(DeprecationWarning, match="as_tuple"):
        p, s, v = e.as_tuple()
    assert p == sb.preset("base") and s.V_star == 2.0 and v == 2.0


def test_with_si_columns(gel):
    cols = {"t_hat": [0.0, 1.0], "sigma_hat": [0.4, 0.2], "V_hat": [1.5, 0.1], "n": [1, 2]}
    out = gel.with_si_columns(cols)
    assert list(out) == ["t_hat", "sigma_hat", "V_hat", "n", "t_s", "sigma_Pa", "V_m_per_s"]
    t_star = SIGMA / (KB * VSTAR)
    assert np.allclose(out["t_s"], [0.0, t_star], rtol=1e-15, atol=0)
    assert np.allclose(out["sigma_Pa"], [0.4 * SIGMA, 0.2 * SIGMA], rtol=1e-15, atol=0)
    assert np.allclose(out["V_m_per_s"], [1.5 * VSTAR, 0.1 * VSTAR], rtol=1e-15, atol=0)
    with pytest.raises(ParameterError, match="K_b"):
        PhysicalSystem.from_scales(1.0, 1.0).with_si_columns({"t_hat": [1.0]})


def test_conversions_that_leave_the_doubles_are_errors_not_inf():
    # 1e308 x 1 kPa used to come back as inf with a RuntimeWarning
    P = sb.PhysicalSystem.from_scales("1 kPa", "1 mm/s", "1 kPa/m")
    with pytest.raises(sb.ParameterError, match=r"sigma_hat = 1e\+308 .*largest double"):
        P.stress_from_hat(np.array([1.0, 1e308]))
    with pytest.raises(sb.ParameterError, match=r"V = 1e\+307"):
        P.velocity_to_hat("1e307 m/s")
    assert P.time_from_hat([1.0, 2.0]) == pytest.approx([1000.0, 2000.0], rel=1e-15, abs=0)


def test_scales_whose_derived_time_is_not_a_double_are_an_error():
    # K_b V* underflowed to 0: t* = sigma*/(K_b V*) was a ZeroDivisionError
    P = sb.PhysicalSystem.from_scales("1e300 kPa", "1e-300 mm/s", "1e-300 kPa/m")
    with pytest.raises(sb.ParameterError, match=r"t_star .* not a positive finite double"):
        _ = P.t_star


# -- untrusted quantity strings (found by fuzz/fuzz_readers.py) --------------------------
@pytest.mark.parametrize("text,reason", [
    ("10**10**10 s", "out of the floating-point range"),  # used to build a huge int: a hang
    ("2**99999999999 s", "out of the floating-point range"),
    ("(2 s)**99999999999", "out of the floating-point range"),
    ("((9**64)**64)**64 s", "out of the floating-point range"),
    ("1 (s", "unbalanced brackets"),  # used to raise tokenize.TokenError
    ("1 s)", "unbalanced brackets"),
    ("1 0**-1 s", "division by zero"),
    ("1 s**nan", "exponent is not finite"),  # used to raise pint's DimensionalityError
    ("1 " + "s*" * 300 + "s", "too long"),  # used to raise RecursionError
    ("10**400 s", "int too large"),  # used to raise OverflowError on conversion
])
def test_malicious_quantity_strings_are_parameter_errors(text, reason):
    from softbond.inputs._pint import to_si

    with pytest.raises(ParameterError, match=r"^V0: cannot (read|convert) ") as exc:
        to_si(text, "time", "V0")
    assert reason in str(exc.value)
    assert len(str(exc.value)) < 300  # a long input is cut in the message


def test_safe_parser_agrees_with_pint():
    from softbond.inputs._pint import parse_quantity

    ureg = registry()
    for text in ("0.37 mm/s", "1.77e3 N/m^2", "25 degC", "1e16 m^-2", "kg m / s**2", "1/s",
                 "2 * 3 Pa", "-5 Pa", "3.2", "1 µm/s", "2**10 Pa", "(2 s)**3"):
        assert parse_quantity(text) == ureg.parse_expression(text), text
