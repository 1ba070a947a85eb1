"""The compiled Chebyshev routines of the exact engine are numpy's, and the
relaxation package keeps its size rules and its one front."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from numpy.polynomial import chebyshev as cheb

import softbond as sb
from softbond.relaxation import EVENTS, RelaxationEnded, relaxation_stress
from softbond.relaxation._chebyshev import cheb_der, cheb_int, clenshaw

RNG = np.random.default_rng(20261215)
SERIES = [RNG.standard_normal(n) * np.exp(-0.3 * np.arange(n)) for n in (1, 2, 3, 4, 16, 17)]


@pytest.mark.parametrize("c", SERIES, ids=lambda c: f"n{c.size}")
def test_clenshaw_is_chebval(c):
    for x in (-1.0, -0.37, 0.0, 0.5, 1.0):
        assert clenshaw(c, x) == pytest.approx(cheb.chebval(x, c), rel=1e-14, abs=1e-15)


@pytest.mark.parametrize("c", SERIES, ids=lambda c: f"n{c.size}")
def test_cheb_der_is_chebder(c):
    d = cheb_der(c)
    ref = cheb.chebder(c) if c.size > 1 else np.zeros(1)
    assert d.size == c.size  # zero-padded to the input's length
    np.testing.assert_allclose(d[:ref.size], ref, rtol=1e-14, atol=1e-15)
    assert np.all(d[ref.size:] == 0)


@pytest.mark.parametrize("c", SERIES, ids=lambda c: f"n{c.size}")
def test_cheb_int_is_chebint_from_minus_one(c):
    i = cheb_int(c)
    np.testing.assert_allclose(i, cheb.chebint(c, lbnd=-1), rtol=1e-14, atol=1e-15)
    assert cheb.chebval(-1.0, i) == pytest.approx(0.0, abs=1e-15)
    # differentiation inverts integration
    np.testing.assert_allclose(cheb_der(i)[:c.size], c, rtol=1e-13, atol=1e-15)


def test_front_runaway_is_one_vocabulary():
    """A velocity-weakening start ends in "runaway" from the fitting front and relax()."""
    p = sb.StrongBondParams().replace(gamma_hat=0.0)  # F has a maximum below V0 = 9
    v0 = 9.0
    assert sb.steady_stress_slope(v0, p) < 0  # independent of the engines: the law itself
    assert sb.relax(v0, p).event == "runaway"
    for engine in (None, "exact"):
        with pytest.raises(RelaxationEnded) as err:
            relaxation_stress(v0, p, np.array([0.0, 1.0]), engine=engine)
        assert err.value.event == "runaway" and err.value.event in EVENTS
        assert isinstance(err.value, sb.errors.SoftbondError)


def test_sweep_codes_follow_the_relaxation_events():
    from softbond.sweep import EVENT_CODES

    assert list(EVENT_CODES)[:len(EVENTS)] == list(EVENTS)
    assert EVENT_CODES == {"completed": 0, "runaway": 1, "impasse": 2, "solver_error": 3,
                           "out_of_range": 4}  # the netCDF format


PACKAGE = Path(sb.__file__).parent / "relaxation"


@pytest.mark.parametrize("path", sorted(PACKAGE.glob("*.py")), ids=lambda p: p.name)
def test_relaxation_module_and_function_sizes(path):
    text = path.read_text()
    assert text.count("\n") <= 600, f"{path.name} has more than 600 lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1
            assert n <= 100, f"{path.name}: {node.name} has {n} lines"


def test_a_subclass_overriding_stress_is_what_relax_follows():
    """F = 2 V̂ (a subclass overriding stress): σ̂c = 2 V̂0 e^{-t̂/2} exactly (Eq 45)."""
    from softbond.relaxation import FrictionLaw

    class Linear(FrictionLaw):
        def __init__(self):
            super().__init__(lambda v: np.full_like(v, np.nan), name="overridden")

        def stress(self, V_hat):
            return 2.0 * np.asarray(V_hat, dtype=np.float64)

    t = np.array([0.0, 0.5, 3.0, 20.0])
    r = sb.relax(1.5, Linear(), times=t)
    np.testing.assert_allclose(r.sigma_hat, 3.0 * np.exp(-t / 2.0), rtol=1e-12)
