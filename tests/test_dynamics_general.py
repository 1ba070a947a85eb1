"""The cohort solver for FENE and worm-like chains (softbond.dynamics, sharp
transition): checked against the general steady route (softbond.steady, an
independent quadrature of the survival), against the Hookean kernels in the
limit x̂_max → ∞, by bond conservation when cohorts reach x̂_max, by its order
in dt, and against the quasi-steady relaxation (softbond.relax) as κ → 0."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import softbond as sb
from softbond.dynamics import hold, slide
from softbond.dynamics import simulate as _simulate
from softbond.errors import ParameterError

simulate = functools.partial(_simulate, method="direct")
BASE = sb.preset("base")


def _chain(law, x_max):
    return BASE.replace(force_law=law, x_max=x_max)


def _steady_errors(p, V, dt, duration=60.0):
    r = simulate([slide(V, duration)], p, kappa=1.0, initial="rest", dt=dt)
    s = sb.steady_state(V, p)
    return (r.sigma_hat[-1] / float(s.sigma_hat) - 1.0,
            r.bonds[-1] - float(s.bonds), r.strong_bonds[-1] - float(s.strong_bonds))


@pytest.mark.parametrize("law,x_max,V", [("fene", 10.0, 1.0), ("fene", 4.0, 5.0),
                                         ("wlc", 6.0, 2.0)])
@pytest.mark.slow
def test_steady_sliding_from_rest_reaches_the_general_steady_route(law, x_max, V):
    d_sigma, d_N, d_Ns = _steady_errors(_chain(law, x_max), V, dt=0.02)
    assert abs(d_sigma) < 5e-5
    assert abs(d_N) < 5e-5
    assert abs(d_Ns) < 5e-5


@pytest.mark.parametrize("law,x_max,V", [("fene", 10.0, 1.0), ("wlc", 6.0, 2.0)])
def test_steady_error_is_second_order_in_dt(law, x_max, V):
    p = _chain(law, x_max)
    e1, e2 = (_steady_errors(p, V, dt=dt)[0] for dt in (0.02, 0.01))
    assert 3.0 < e1 / e2 < 5.0, (e1, e2)


@pytest.mark.parametrize("law", ["fene", "wlc"])
@pytest.mark.slow
def test_a_long_chain_is_the_hookean_model(law):
    """x̂_max = 1e6: the general kernels agree with the Hookean ones (another
    code path: closed-form hazards) to the chain's correction ~ (x̂/x̂_max)²."""
    prot = [slide(3.0, 15.0), hold(10.0), slide(1.0, 5.0)]
    ref = simulate(prot, BASE, kappa=0.2)
    gen = simulate(prot, _chain(law, 1e6), kappa=0.2)
    grid = np.linspace(0.0, 30.0, 61)
    d = np.interp(grid, gen.t_hat, gen.sigma_hat) - np.interp(grid, ref.t_hat, ref.sigma_hat)
    # wlc's stiffness at small stretch is M to first order in x̂/x̂_max
    assert np.max(np.abs(d)) < (1e-4 if law == "wlc" else 1e-6) * np.max(ref.sigma_hat)


@pytest.mark.slow
def test_bonds_conserved_when_cohorts_reach_x_max():
    """x̂_max = 2 at V̂ = 5: a cohort reaches x̂_max at age 0.4, where its FENE
    force diverges; it breaks there and counts among the ruptures."""
    p = _chain("fene", 2.0)
    prot = [slide(5.0, 10.0), hold(5.0), slide(8.0, 5.0)]
    r = simulate(prot, p, kappa=0.5, initial="rest", dt=0.02, snapshot_times=[10.0, 20.0])
    assert np.all(np.isfinite(r.sigma_hat))
    assert np.all(r.bonds >= 0) and np.all(r.bonds <= 1)
    assert np.all(r.strong_bonds <= r.bonds + 1e-15)
    balance = r.bonds - r.bonds[0] - (r.births - r.ruptures)
    assert np.max(np.abs(balance)) < 1e-10
    assert r.ruptures[-1] > 0.5 * r.births[-1]
    for snap in r.snapshots:  # no surviving cohort is stretched to x_max
        assert np.max(snap.stretch) < 2.0
        assert snap.bonds.sum() == pytest.approx(np.interp(snap.t_hat, r.t_hat, r.bonds),
                                                 abs=1e-12)
    s = sb.steady_state(8.0, p)
    assert r.sigma_hat[-1] == pytest.approx(float(s.sigma_hat), rel=2e-3)


def test_initial_steady_state_of_a_fene_chain_stays_put():
    p = _chain("fene", 4.0)
    r = simulate([slide(5.0, 10.0)], p, kappa=0.3, initial="steady", initial_V_hat=5.0)
    s0 = sb.steady_stress(5.0, p)
    assert np.max(np.abs(r.sigma_hat / s0 - 1)) < 1e-4
    assert np.max(np.abs(r.V_hat - 5.0)) < 1e-3


def test_stop_of_a_fene_chain_converges_to_quasi_steady_relaxation_as_kappa_falls():
    p = _chain("fene", 6.0)
    q = sb.relax(3.0, p, t_end=1.0)
    s0 = sb.steady_stress(3.0, p)
    diffs = {}
    for kappa in (1e-1, 1e-2, 1e-3):
        r = simulate([hold(0.5 / kappa)], p, kappa=kappa, initial="steady",
                     initial_V_hat=3.0, dt=0.02)
        diffs[kappa] = np.max(np.abs(r.sigma_hat - q.sigma_at(r.t_relax))) / s0
    assert diffs[1e-3] < diffs[1e-2] < diffs[1e-1]
    assert diffs[1e-3] < 0.02, diffs


def test_erlang_transition_is_refused_with_a_reason():
    p = BASE.replace(transition="erlang", shape=4)
    with pytest.raises(ParameterError, match="transition='sharp' only"):
        simulate([slide(1.0, 1.0)], p, kappa=1.0)


@pytest.mark.parametrize("method", ["hybrid"])
def test_hybrid_refuses_a_general_chain_and_auto_picks_direct(method):
    p = _chain("fene", 5.0)
    with pytest.raises(ParameterError, match="method='direct'"):
        _simulate([slide(1.0, 1.0)], p, kappa=1e-3, method=method)
    r = _simulate([slide(1.0, 2.0)], p, kappa=1e-3, method="auto")
    assert r.method == "direct"
