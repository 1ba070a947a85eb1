"""softbond.inputs._tables: the one checker of the TOML files, and one spelling of the
bond parameters across parameter files, protocol files and sweep specs."""

from __future__ import annotations

import math
import warnings

import pytest

import softbond as sb
from softbond import sweep as sw
from softbond.errors import ConfigError, SoftbondWarning
from softbond.inputs import _tables as tb
from softbond.inputs.config import loads_config
from softbond.inputs.protocol import loads_protocol

KEYS = (tb.Key("rate", what="a rate, 1/s", required=True, ranges={"positive": True}),
        tb.Key("count", "integer", default=3, ranges={"lo": 1, "hi": 10}),
        tb.Key("mode", "string", default="fast", choices=("fast", "exact")),
        tb.Key("times", "numbers", ranges={"nonneg": True, "distinct": True}))


def _err(data, where="solver"):
    with pytest.raises(ConfigError) as info:
        tb.read_table("f.toml", where, data, KEYS)
    return str(info.value)


def test_read_table_fills_defaults_in_declared_order():
    out = tb.read_table("f.toml", "solver", {"times": [0, 2.5], "rate": 2}, KEYS)
    assert out == {"rate": 2.0, "count": 3, "mode": "fast", "times": (0.0, 2.5)}
    assert list(out) == ["rate", "count", "mode", "times"]
    assert isinstance(out["rate"], float) and isinstance(out["count"], int)


@pytest.mark.parametrize("data,needle", [
    ({"rat": 1}, "f.toml: solver.rat: unknown key (did you mean 'rate'?); allowed in solver: "
                 "rate, count, mode, times"),
    ({}, "f.toml: solver.rate: missing (a rate, 1/s)"),
    ({"rate": 0}, "f.toml: solver.rate: must be > 0; got 0.0"),
    ({"rate": -1e-300}, "solver.rate: must be > 0"),
    ({"rate": math.nan}, "solver.rate: must be a number; got NaN"),
    ({"rate": math.inf}, "solver.rate: must be finite; got inf"),
    ({"rate": True}, "solver.rate: must be a number"),
    ({"rate": "1"}, "solver.rate: must be a number"),
    ({"rate": 10 ** 400}, "solver.rate: must be finite; got an integer too large"),
    ({"rate": 1, "count": 11}, "solver.count: must be an integer >= 1 and <= 10; got 11"),
    ({"rate": 1, "count": 2.0}, "solver.count: must be an integer"),
    ({"rate": 1, "mode": "exakt"}, "solver.mode: must be one of 'fast', 'exact'; got 'exakt' "
                                   "(did you mean 'exact'?)"),
    ({"rate": 1, "times": [1, -1]}, "solver.times[1]: must be >= 0; got -1.0"),
    ({"rate": 1, "times": [1, 1]}, "solver.times: values must be distinct"),
    ({"rate": 1, "times": []}, "solver.times: must be a non-empty list"),
    ({"rate": 1, "times": 1}, "solver.times: must be a list of numbers"),
])
def test_read_table_refusals_name_file_key_and_allowed(data, needle):
    msg = _err(data)
    assert needle in msg, msg


def test_table_that_is_not_a_table():
    assert "f.toml: solver: must be a table ([solver]); got 3" in _err(3)


def test_number_allows_inf_only_when_asked():
    assert tb.number("f", "k", math.inf, finite=False) == math.inf
    with pytest.raises(ConfigError, match="k: must be a number; got NaN"):
        tb.number("f", "k", math.nan, finite=False)


def test_time_key_one_of_two_spellings():
    assert tb.time_key("f", "s", {"hold_times_relax": [1]}, "hold_times",
                       required=True) == "hold_times_relax"
    assert tb.time_key("f", "s", {}, "reslide_duration", required=False) is None
    with pytest.raises(ConfigError, match=r"s\.hold_times: give hold_times .* not both"):
        tb.time_key("f", "s", {"hold_times": 1, "hold_times_relax": 1}, "hold_times",
                    required=False)
    with pytest.raises(ConfigError, match=r"s\.hold_times: missing"):
        tb.time_key("f", "s", {}, "hold_times", required=True)


# -- one spelling of the bond parameters ---------------------------------------------
BONDS = "[bonds]\nu_s = 0.5\ntau_ws = 0.25\ngamma_hat = 0.0\n"
#: the same parameters built by hand: u_ws = u_w/u_s with the preset's u_w = 1
EXPECTED = sb.preset("base").replace(u_ws=1.0 / 0.5, tau_ws=0.25, gamma_hat=0.0)
SWEEP_REST = "[grid]\nlambda_ws = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n"


def test_one_bonds_table_in_all_three_formats():
    top = 'preset = "base"\n'
    assert loads_config(top + BONDS).params == EXPECTED
    proto = loads_protocol("kappa = 1\n" + top + BONDS
                           + "[[segment]]\nkind = 'hold'\nduration = 1\n")
    assert proto.params == EXPECTED
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new spelling warns of nothing
        spec = sw.parse_spec(top + BONDS + SWEEP_REST, "s.toml")
    assert spec.base.replace(lambda_ws=EXPECTED.lambda_ws) == EXPECTED
    assert spec.fixed == {"preset": "base", "u_s": 0.5, "tau_ws": 0.25, "gamma_hat": 0.0}


@pytest.mark.parametrize("kind", ["config", "protocol", "sweep"])
def test_same_misspelling_same_message(kind):
    text = 'preset = "base"\n[bonds]\nlamda_ws = 2.0\n'
    with pytest.raises(ConfigError) as info:
        if kind == "config":
            loads_config(text, "f.toml")
        elif kind == "protocol":
            loads_protocol("kappa = 1\n" + text + "[[segment]]\nkind = 'hold'\nduration = 1\n",
                           "f.toml")
        else:
            sw.parse_spec(text + SWEEP_REST, "f.toml")
    assert str(info.value).startswith("f.toml: bonds.lamda_ws: unknown key (did you mean "
                                      "'lambda_ws'?); allowed in bonds: u_w, u_ws")


def test_old_sweep_spelling_warns_and_gives_the_same_spec():
    new = sw.parse_spec('preset = "base"\n' + BONDS + SWEEP_REST, "s.toml")
    old_text = ("[fixed]\npreset = 'base'\nu_s = 0.5\ntau_ws = 0.25\ngamma_hat = 0.0\n"
                + SWEEP_REST)
    with pytest.warns(SoftbondWarning) as record:
        old = sw.parse_spec(old_text, "s.toml")
    messages = [str(w.message) for w in record]
    assert any("fixed.u_s is deprecated; write bonds.u_s" in m for m in messages)
    assert any("fixed.preset is deprecated; write preset" in m for m in messages)
    assert old.base == new.base and old.fixed == new.fixed
    assert old.hash == new.hash  # a sweep started with the old spelling resumes


@pytest.mark.parametrize("text,needle", [
    ("[bonds]\nu_w = 2.0\n[fixed]\nu_w = 2.0\n", "fixed.u_w: is also given as bonds.u_w"),
    ("preset = 'base'\n[fixed]\npreset = 'base'\n", "fixed.preset: is also given as preset"),
    ("[fixed]\nu_w = 2.0\n[grid]\nu_w = [1.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     "grid.u_w: is also given as fixed.u_w"),
    ("[bonds]\nV0 = 2.0\n", "bonds.V0: unknown key"),
    ("[bonds]\nu_w = 0.0\n", "bonds.u_w: u_w"),
    ("preset = 'nope'\n", "preset: unknown preset 'nope'"),
    ("[fixed]\npreset = 'nope'\n", "fixed.preset: unknown preset 'nope'"),  # as written
])
def test_sweep_bonds_refusals(text, needle):
    if "[grid]" not in text:
        text += SWEEP_REST
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SoftbondWarning)
        with pytest.raises(ConfigError) as info:
            sw.parse_spec(text, "s.toml")
    assert str(info.value).startswith("s.toml: ") and needle in str(info.value), info.value
