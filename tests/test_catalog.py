"""softbond.inputs.catalog: one row per model quantity, and StrongBondParams
validated from it."""

from __future__ import annotations

import dataclasses
import math

import pytest

import softbond as sb
from softbond.errors import ParameterError
from softbond.inputs import catalog
from softbond.inputs.catalog import CATALOG, KAPPA_MAX, quantities, quantity


def test_every_field_of_the_bond_parameters_has_a_row_and_back():
    fields = {f.name for f in dataclasses.fields(sb.StrongBondParams)}
    held = {q.name for q in quantities("bonds") if q.sets is None}
    assert fields == held
    # u_s is an input only: it sets u_ws
    assert quantity("u_s").sets == "u_ws"


def test_defaults_are_the_papers_base_set_hookean_and_sharp():
    # typed in from the paper (Figs 1-6 base set, gamma_hat of Fig 7)
    p = sb.StrongBondParams()
    assert (p.u_w, p.u_ws, p.t_wsw, p.tau_ws, p.lambda_ws, p.gamma_hat) == \
        (1.0, 1.5, 2.0, 0.5, 3.0, 0.1895)
    assert (p.force_law, p.x_max, p.transition, p.shape) == ("hookean", math.inf, "sharp", 1)
    assert p.changed_kinetics() == {}
    assert repr(p) == ("StrongBondParams(u_w=1.0, u_ws=1.5, t_wsw=2.0, tau_ws=0.5, "
                       "lambda_ws=3.0, gamma_hat=0.1895)")


@pytest.mark.parametrize("name, good, bad", [
    ("u_w", [1e-300, 1e300], [0.0, -1.0, math.inf]),
    ("t_wsw", [0.0, math.inf], [-1e-300]),
    ("gamma_hat", [0.0, 5.0], [-1e-9, math.inf]),
    ("x_max", [1e-6, math.inf], [0.0, -1.0]),
    ("kappa", [1e-300, KAPPA_MAX], [0.0, KAPPA_MAX * (1 + 1e-15), math.inf]),
])
def test_range_ends_open_and_closed(name, good, bad):
    q = quantity(name)
    for v in good:
        assert q.check(v) == v
    for v in bad:
        with pytest.raises(ParameterError, match=f"^{name} ") as info:
            q.check(v)
        assert info.value.key == name and info.value.value == v
        assert info.value.reason.startswith("must be ")


def test_integer_and_choice_rows():
    assert quantity("shape").check(3) == 3
    for bad in (0, 2.0, True, "2"):
        with pytest.raises(ParameterError, match=r"shape .* must be an integer"):
            quantity("shape").check(bad)
    assert quantity("force_law").check("wlc") == "wlc"
    with pytest.raises(ParameterError, match="must be one of 'hookean', 'fene', 'wlc'; "
                                             "got 'FENE'"):
        quantity("force_law").check("FENE")


def test_kinetics_fields_are_validated_and_kept():
    p = sb.StrongBondParams(force_law="fene", x_max=30, transition="erlang", shape=4)
    assert p.x_max == 30.0 and isinstance(p.x_max, float)
    assert p.changed_kinetics() == {"force_law": "fene", "x_max": 30.0,
                                    "transition": "erlang", "shape": 4}
    assert "force_law='fene'" in repr(p)
    with pytest.raises(ParameterError, match=r"x_max .* must be > 0"):
        sb.StrongBondParams(x_max=0.0)
    with pytest.raises(ParameterError, match="transition"):
        sb.StrongBondParams().replace(transition="smooth")
    # to_dict: the six bond parameters and the kinetics fields that are not the paper's
    assert set(p.to_dict()) == {*sb.StrongBondParams.field_names(), *p.changed_kinetics()}
    assert set(sb.StrongBondParams().to_dict()) == set(sb.StrongBondParams.field_names())


def test_unknown_quantity_lists_the_names():
    with pytest.raises(ParameterError, match="unknown quantity 'u_x'; known: u_w, u_ws"):
        quantity("u_x")


def test_flags_help_and_range_text():
    assert quantity("u_ws").flag == "--u-ws"
    assert quantity("V0_hat").flag == "--v0-hat"
    assert quantity("kappa").range_text == "> 0 and <= 1e+06"
    assert quantity("t_wsw").range_text == ">= 0 (inf allowed)"
    assert quantity("sigma_star").help.startswith("stress scale sigma* = k_BT N0/lambda_w [Pa]")


def test_the_docs_table_has_a_line_per_row():
    table = catalog.markdown_table().splitlines()
    assert len(table) == 2 + len(CATALOG)
    assert any(line.startswith("| `x_max` |") and "inf" in line for line in table)


def test_a_bad_row_is_refused():
    with pytest.raises(ParameterError, match="kind must be one of"):
        catalog.Quantity("q", "q", "a test", kind="complex")
    with pytest.raises(ParameterError, match="default 'c' is not one of its choices"):
        catalog.Quantity("q", "q", "a test", kind="choice", choices=("a", "b"), default="c")


# -- a quantity added to the catalog (here only) appears everywhere ------------------
@pytest.fixture
def drag(monkeypatch):
    """A test-only quantity of the run, in (0, 10], log-scaled, with a slider box."""
    q = catalog.Quantity("drag_hat", "d̂", "test-only drag ratio d/d*", lo=0.0, lo_open=True,
                         hi=10.0, log=True, group="experiment", axis="drag_hat",
                         soft=(0.1, 10.0), example=1.0)
    monkeypatch.setitem(catalog.CATALOG, q.name, q)
    return q


def test_an_added_quantity_is_a_cli_flag(drag, capsys):
    from softbond.cli import main

    with pytest.raises(SystemExit) as info:
        main(["simulate", "--help"])
    assert info.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "--drag-hat X test-only drag ratio d/d*; > 0 and <= 10" in out


def test_an_added_quantity_is_a_toml_key_with_its_range(drag):
    from softbond.errors import ConfigError
    from softbond.inputs.config import loads_config

    e = loads_config('preset = "base"\n[experiment]\ndrag_hat = 2.5\n', "p.toml")
    assert e.extra == {"drag_hat": 2.5}
    assert e.provenance("drag_hat") == "file p.toml [experiment]"
    with pytest.raises(ConfigError, match=r"^p\.toml: experiment\.drag_hat: must be > 0 and "
                                          r"<= 10; got 11") as info:
        loads_config('preset = "base"\n[experiment]\ndrag_hat = 11\n', "p.toml")
    assert info.value.key == "experiment.drag_hat" and info.value.value == 11
    with pytest.raises(ConfigError, match="must be a number"):
        loads_config('preset = "base"\n[experiment]\ndrag_hat = "x"\n', "p.toml")


def test_an_added_quantity_is_an_explorer_control(drag):
    from softbond.explore import _model

    field = {f.name: f for f in _model.FIELDS}["drag_hat"]
    assert (field.low, field.high, field.log, field.default) == (0.1, 10.0, True, 1.0)
    assert "d̂" in field.label


def test_an_added_quantity_is_a_sweep_axis(drag):
    from softbond import sweep as sw
    from softbond.errors import ConfigError

    text = "[grid]\nu_w = [1.0, 2.0]\ndrag_hat = {{ log = [0.5, {hi}, 3] }}\n" \
           "[quantities.steady]\nV_hat = [1.0]\n"
    spec = sw.parse_spec(text.format(hi=5.0), "s.toml")
    axis = {a.name: a for a in spec.axes}["drag_hat"]
    assert axis.values == pytest.approx((0.5, 0.5 * 10 ** 0.5, 5.0), rel=1e-15)
    assert "drag_hat" in sw.types.axis_names()
    with pytest.raises(ConfigError, match=r"grid\.drag_hat: values must be > 0 and <= 10; "
                                          r"got 20"):
        sw.parse_spec(text.format(hi=20.0), "s.toml")


@pytest.mark.parametrize("name, value", [
    ("u_w", math.nan), ("u_w", 0), ("u_w", -0.0), ("u_w", math.inf), ("u_w", 10**400),
    ("t_wsw", -math.inf), ("kappa", math.inf), ("kappa", KAPPA_MAX * 2), ("gamma_hat", -1),
])
def test_the_fast_path_refuses_what_the_checker_refuses(name, value):
    # plain numbers take a path without numpy; out of range they still get the message
    with pytest.raises(ParameterError, match=f"^{name} "):
        quantity(name).check(value)


def test_the_fast_path_keeps_what_the_checker_keeps():
    assert quantity("t_wsw").check(math.inf) == math.inf
    assert quantity("kappa").check(KAPPA_MAX) == KAPPA_MAX
    assert quantity("gamma_hat").check(0) == 0.0 and type(quantity("u_w").check(2)) is float
