"""Quasi-steady relaxation through the general steady law (issue 25): FENE, WLC, Erlang.

The reference is the relaxation's own definition, t̂(V̂) = F(V̂0)/V̂0 - F(V̂)/V̂ +
∫_V̂^V̂0 F(v)/v² dv with F = σ̂0 (checked against an ODE in test_steady_general.py),
by scipy's quad, and the fold's jump found by brentq on F: no relaxation code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

import softbond as sb

FOLD = sb.preset("base").replace(u_s=0.3)
LAWS = [FOLD.replace(force_law="fene", x_max=10.0), FOLD.replace(force_law="wlc", x_max=10.0),
        FOLD.replace(transition="erlang", shape=3)]


def _t_of_v(F, v0, v):
    return F(v0) / v0 - F(v) / v + quad(lambda x: F(x) / x**2, v, v0, epsabs=0, epsrel=1e-12,
                                        limit=200)[0]


@pytest.mark.parametrize("p", LAWS, ids=lambda p: f"{p.force_law}-{p.transition}")
def test_relax_general_jumps_at_the_fold(p):
    def F(v):
        return float(sb.steady_stress(v, p))
    v0 = 5.0
    r = sb.relax(v0, p)
    assert len(r.jumps) == 1
    j = r.jumps[0]
    # the local minimum of F below V0 and the lower branch at the same stress
    vb0 = j.V_before
    res = minimize_scalar(lambda u: F(math.exp(u)), bracket=(math.log(vb0) - 0.3, math.log(vb0),
                                                            math.log(vb0) + 0.3),
                          options={"xtol": 1e-12})
    v_b = math.exp(res.x)
    assert j.V_before == pytest.approx(v_b, rel=1e-5)
    v_c = brentq(lambda v: F(v) - F(v_b), 1e-6, 0.9 * v_b, xtol=1e-15, rtol=1e-13)
    assert j.V_after == pytest.approx(v_c, rel=1e-8)
    assert j.t_hat == pytest.approx(_t_of_v(F, v0, v_b), rel=1e-8)
    # after the jump: t̂(V) = t_b + ∫ along the lower branch
    k = np.searchsorted(r.t_hat, j.t_hat) + 40
    v = float(r.V_hat[k])
    t_ref = j.t_hat + _t_of_v(F, v_c, v)
    assert r.t_hat[k] == pytest.approx(t_ref, rel=1e-7)
    assert r.sigma_hat[k] == pytest.approx(F(v), rel=1e-9)
    # and the extrema of the general law
    ext = sb.steady_extrema(p, V_range=(1e-3, 4.9))
    assert [e.kind for e in ext][-1] == "minimum"
    assert ext[-1].V_hat == pytest.approx(v_b, rel=1e-6)


def test_relax_decay_constant_is_the_general_slope():
    p = LAWS[2]
    r = sb.relax(5.0, p)
    assert r.decay_constant == pytest.approx(sb.zero_velocity_slope(p), rel=1e-12)
    assert sb.zero_velocity_slope(p) != sb.zero_velocity_slope(FOLD)


def test_time_dependent_model_refuses_the_erlang_transition():
    """The cohort solver takes FENE and WLC chains (tests/test_dynamics_general.py);
    the Erlang stages it does not have yet, and says so."""
    from softbond.errors import ParameterError

    with pytest.raises(ParameterError, match="time-dependent model"):
        sb.simulate(sb.slide(1.0, 1.0), FOLD.replace(transition="erlang", shape=3),
                    kappa=1e-2)
