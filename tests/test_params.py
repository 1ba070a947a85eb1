"""StrongBondParams: validation, derived values, presets."""

from __future__ import annotations

import math

import pytest

import softbond as sb


def test_defaults_are_paper_base_set():
    p = sb.StrongBondParams()
    assert (p.u_w, p.u_ws, p.t_wsw, p.tau_ws, p.lambda_ws, p.gamma_hat) == (
        1.0, 1.5, 2.0, 0.5, 3.0, 0.1895)


def test_derived():
    p = sb.StrongBondParams(u_w=2.0, u_ws=4.0, tau_ws=0.25, lambda_ws=2.0)
    assert p.u_s == 0.5
    assert p.beta == pytest.approx(1 / (2.0 * 0.25))
    assert p.strong_rest_rate == pytest.approx(0.5 * 0.25)


@pytest.mark.parametrize("field,value", [
    ("u_w", 0.0), ("u_w", -1.0), ("u_ws", math.inf), ("tau_ws", -0.1),
    ("lambda_ws", 0.0), ("t_wsw", -1.0), ("gamma_hat", -0.01), ("gamma_hat", math.inf),
    ("u_w", math.nan), ("t_wsw", "2"), ("u_w", True),
])
def test_validation_names_field(field, value):
    with pytest.raises(sb.ParameterError, match=field):
        sb.StrongBondParams(**{field: value})


def test_frozen():
    p = sb.StrongBondParams()
    with pytest.raises(AttributeError):
        p.u_w = 2.0  # type: ignore[misc]


def test_replace_and_unknown_name():
    p = sb.StrongBondParams().replace(u_s=0.1)
    assert p.u_ws == pytest.approx(10.0)
    with pytest.raises(sb.ParameterError, match=r"unknown parameter name.*u_x"):
        sb.StrongBondParams().replace(u_x=1.0)
    with pytest.raises(sb.ParameterError, match="not both"):
        sb.StrongBondParams().replace(u_s=0.1, u_ws=2.0)


def test_weak_bond_constructor():
    p = sb.StrongBondParams.weak_bond(u_w=2.0, gamma_hat=0.0)
    assert p.is_weak_limit and p.t_wsw == 0.0 and p.u_ws == 1.0
    assert sb.StrongBondParams(t_wsw=math.inf).is_weak_limit
    assert not sb.StrongBondParams().is_weak_limit


def test_presets():
    assert set(sb.preset_names()) >= {"base", "gelatin-5pct", "weak"}
    g = sb.preset("gelatin-5pct")
    assert (g.t_wsw, g.tau_ws, g.lambda_ws, g.gamma_hat) == (2.85, 1.0, 2.5, 0.1895)
    with pytest.raises(sb.ParameterError, match="unknown preset 'nope'; available: base"):
        sb.preset("nope")


@pytest.mark.parametrize("field", ["u_w", "t_wsw", "gamma_hat"])
def test_integer_beyond_the_float_range_is_a_parameter_error(field):
    # a TOML integer of 400 digits used to raise OverflowError from float()
    with pytest.raises(sb.ParameterError, match=rf"^{field} .*integer too large for a float"):
        sb.StrongBondParams(**{field: 10**400})
    with pytest.raises(sb.ParameterError, match=r"^u_s .*integer too large"):
        sb.StrongBondParams().replace(u_s=-(10**400))


def test_log_strong_rest_rate_survives_underflow():
    import math

    p = sb.StrongBondParams()
    assert p.log_strong_rest_rate == pytest.approx(math.log(p.strong_rest_rate), rel=1e-15,
                                                   abs=0)
    q = sb.StrongBondParams(u_ws=1e200, tau_ws=1e-200)
    assert q.strong_rest_rate == 0.0  # underflowed
    assert q.log_strong_rest_rate == pytest.approx(-400 * math.log(10), rel=1e-15, abs=0)
