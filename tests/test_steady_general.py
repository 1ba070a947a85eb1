"""The general steady route (issue 25): FENE and WLC chains, Erlang transition.

References here are independent of softbond: the closed form (for the paper's
model, itself checked against mpmath in test_steady.py), and an ODE along the
age axis solved by scipy's DOP853 at rtol 1e-13, written below from the
issue's equations (cumulative hazards K, survivals e^{-K}, the strong
survival's own linear ODE).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import gammaincc, gammaln

import softbond as sb
from softbond.errors import ParameterError
from softbond.steady._closed import _closed_integrals
from softbond.steady.general import general_integrals

BASE = sb.preset("base")
FOLD = BASE.replace(u_s=0.3)  # N-shaped: u_ws = u_w/0.3


# -- the reference: an ODE along the age axis (no softbond code) ------------------------
def _force(x, law, xm):
    if law == "hookean" or math.isinf(xm):
        return x
    q = x / xm
    if q >= 1.0:
        return math.inf
    if law == "fene":
        return x / (1.0 - q * q)
    return (2.0 * xm / 3.0) * (0.25 / (1.0 - q) ** 2 - 0.25 + q)


def reference(V, p, law="hookean", xm=math.inf, m=None, rtol=1e-13):
    """(σ̂0, N/N0, N_s/N0) from the issue's definitions, m=None: sharp transition."""
    u_w, k2, lam, g, t = p.u_w, p.u_w / p.u_ws * p.tau_ws, p.lambda_ws, p.gamma_hat, p.t_wsw
    end = xm / V if math.isfinite(xm) and law != "hookean" else math.inf
    r = None if m is None else m / t

    def rates(a):
        f = _force(V * a, law, xm)
        return f, u_w * math.exp(min(f - g * V, 700.0)), k2 * math.exp(min((f - g * V) / lam,
                                                                            700.0))

    def erl(a):
        if a <= 0.0:
            return 1.0, (r if m == 1 else 0.0)
        lp = m * math.log(r) + (m - 1) * math.log(a) - r * a - gammaln(m)
        return float(gammaincc(m, r * a)), math.exp(lp)

    def rhs(a, y, phase):
        kw_, ps = y[0], y[1]
        f, kw, ks = rates(a)
        ew = math.exp(-kw_)
        if m is None:
            pw = ew if phase == 0 else 0.0
            dps = -ks * ps if phase == 1 else 0.0
        else:
            q, pt = erl(a)
            pw = ew * q
            dps = pt * ew - ks * ps
        return [kw if pw > 0 or m is not None else 0.0, dps, pw, ps, pw * f, ps * f]

    def dead(a, y, phase):  # every survival below 1e-22
        _f, _kw, _ks = rates(a)
        q = 1.0 if m is None else erl(a)[0]
        alive = (math.exp(-y[0]) * q if (m is not None or phase == 0) else 0.0) + y[1]
        return math.log(max(alive, 1e-300)) + 50.0
    dead.terminal = True

    def snapped(a, y, phase):  # near x̂_max: hazards past 1e15, survivals gone within 1e-15
        return math.log(max(rates(a)[1 if (m is not None or phase == 0) else 2], 1e-300)) - 34.5
    snapped.terminal = True

    kw_opts = dict(method="DOP853", rtol=rtol, atol=1e-18)
    span_end = min(end * (1 - 1e-12), 1e6)
    if m is None:
        y = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        t1 = min(t, span_end)
        s1 = solve_ivp(rhs, (0.0, t1), y, args=(0,), events=(dead, snapped), **kw_opts)
        y = s1.y[:, -1].copy()
        if s1.status == 0 and t1 == t and math.exp(-y[0]) > 1e-300:
            y[1] = math.exp(-y[0])
            s2 = solve_ivp(rhs, (t, span_end), y, args=(1,), events=(dead, snapped), **kw_opts)
            y = s2.y[:, -1]
    else:
        s = solve_ivp(rhs, (0.0, span_end), [0.0] * 6, args=(0,), events=(dead, snapped), **kw_opts)
        y = s.y[:, -1]
    i_w, i_s, s_w, s_s = y[2:]
    denom = 1.0 + i_w + i_s
    return (s_w + s_s) / denom, (i_w + i_s) / denom, i_s / denom


def _assert_close(got, want, rel, absolute, what):
    got, want = np.asarray(got, float), np.asarray(want, float)
    err = np.abs(got - want)
    ok = err <= np.maximum(rel * np.abs(want), absolute)
    assert ok.all(), f"{what}: worst {err.max():.3g} (got {got[~ok]}, want {want[~ok]})"


# -- the paper's model through the general route equals the closed form ---------------
PAPER_SETS = [BASE] + [BASE.replace(**{k: v}) for k, vals in
                       [("u_s", (0.66, 0.3, 0.1)), ("t_wsw", (1.0, 1.5)),
                        ("tau_ws", (0.1, 0.3)), ("lambda_ws", (1.0, 2.0, 4.0))]
                       for v in vals] + [sb.preset("weak"), BASE.replace(gamma_hat=0.0)]


@pytest.mark.parametrize("p", PAPER_SETS, ids=lambda p: str(p.to_dict()))
def test_hookean_sharp_general_equals_closed_form(p):
    v = np.logspace(-4, 3, 400)
    g = general_integrals(v, p)
    c = _closed_integrals(v, p)
    dg, dc = 1 + g.I_w + g.I_s, 1 + c.I_w + c.I_s
    _assert_close((g.VJ_w + g.VJ_s) / dg, (c.VJ_w + c.VJ_s) / dc, 1e-12, 0.0, "sigma")
    _assert_close((g.I_w + g.I_s) / dg, (c.I_w + c.I_s) / dc, 1e-12, 0.0, "N/N0")
    _assert_close(g.I_s / dg, c.I_s / dc, 1e-12, 1e-15, "N_s/N0")


def test_method_general_routes_and_records():
    s = sb.steady_state([0.5, 2.0], BASE, method="general")
    assert s.method == "general"
    c = sb.steady_state([0.5, 2.0], BASE)
    np.testing.assert_allclose(s.sigma_hat, c.sigma_hat, rtol=1e-12)
    f = sb.steady_state(1.0, BASE.replace(force_law="fene", x_max=10.0))
    assert f.method == "general"  # the closed form does not exist for it


# -- against the ODE reference ---------------------------------------------------------
V_REF = [0.05, 0.3, 1.0, 3.0, 8.0]
CASES = [("fene", xm, None) for xm in (3.0, 10.0, 40.0)] + \
        [("wlc", xm, None) for xm in (3.0, 10.0, 40.0)] + \
        [("hookean", math.inf, m) for m in (1, 3, 30)]


@pytest.mark.slow
@pytest.mark.parametrize("base", [BASE, FOLD], ids=["base", "fold"])
@pytest.mark.parametrize(("law", "xm", "m"), CASES, ids=lambda x: str(x))
def test_general_route_against_ode_reference(base, law, xm, m):
    kw = {"force_law": law, "x_max": xm}
    if m is not None:
        kw.update(transition="erlang", shape=m)
    p = base.replace(**kw)
    s = sb.steady_state(V_REF, p)
    ref = np.array([reference(v, base, law, xm, m) for v in V_REF]).T
    _assert_close(s.sigma_hat, ref[0], 1e-9, 1e-12, "sigma")
    _assert_close(s.bonds, ref[1], 1e-9, 1e-12, "N/N0")
    _assert_close(s.strong_bonds, ref[2], 1e-9, 1e-12, "N_s/N0")


def test_reference_reproduces_closed_form():
    """The ODE reference itself, on the paper's model (so a failure above is the route's)."""
    for v in (0.05, 1.0, 8.0):
        want = sb.steady_state(v, FOLD)
        got = reference(v, FOLD)
        assert abs(got[0] / float(want.sigma_hat) - 1) < 1e-10


# -- limits ----------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["fene", "wlc"])
def test_x_max_to_infinity_converges_at_the_predicted_rate(law):
    """f̂_e = x̂ + O(x̂²/x̂_max) (WLC) or O(x̂³/x̂_max²) (FENE): the error in σ̂0 falls
    by 4 (FENE) or 2 (WLC) per doubling of x̂_max."""
    v = np.array([0.3, 1.0, 3.0])
    hook = sb.steady_stress(v, BASE)
    xs = [50.0, 100.0, 200.0, 400.0]
    err = np.array([sb.steady_stress(v, BASE.replace(force_law=law, x_max=x)) - hook
                    for x in xs])
    ratios = err[:-1] / err[1:]
    want = 4.0 if law == "fene" else 2.0
    np.testing.assert_allclose(ratios[-1], want, rtol=0.03)
    assert np.all(np.abs(err[-1]) < np.abs(err[0]))


def test_erlang_converges_to_sharp():
    v = np.array([0.05, 0.5, 2.0, 6.0])
    sharp = sb.steady_stress(v, BASE)
    errs = [np.max(np.abs(sb.steady_stress(v, BASE.replace(transition="erlang", shape=m))
                          / sharp - 1)) for m in (10, 40, 160, 640)]
    assert all(a > b for a, b in itertools.pairwise(errs))
    assert errs[-1] < 0.3 * errs[0] / 4  # at least like 1/sqrt(m)


def test_zero_velocity_slope():
    """c is unchanged by x̂_max and changed by the transition; σ̂0/V̂ → c."""
    c0 = sb.zero_velocity_slope(BASE)
    for law in ("fene", "wlc"):
        p = BASE.replace(force_law=law, x_max=3.0)
        assert sb.zero_velocity_slope(p) == c0
        assert abs(sb.steady_stress(1e-7, p) / 1e-7 / c0 - 1) < 1e-5
    for m in (1, 3, 30):
        p = BASE.replace(transition="erlang", shape=m)
        c = sb.zero_velocity_slope(p)
        assert abs(c / c0 - 1) > 1e-3
        # the ODE at rest: Ĵ = ∫ â P dâ is the stress at V̂ → 0 over V̂
        sig = reference(1e-6, BASE, m=m, rtol=1e-12)[0]
        assert abs(sig / 1e-6 / c - 1) < 1e-5


def test_age_densities_integrate_to_the_fractions():
    a = np.linspace(0.0, 400.0, 400_001)
    for p in (BASE.replace(force_law="fene", x_max=10.0),
              BASE.replace(transition="erlang", shape=3)):
        s = sb.steady_state([0.2, 3.0], p)
        nw, ns = s.age_density(a)
        np.testing.assert_allclose(np.trapezoid(nw + ns, a, axis=-1), s.bonds, rtol=1e-7)
        if p.transition == "erlang":  # smooth: the trapezoid is accurate per kind
            np.testing.assert_allclose(np.trapezoid(ns, a, axis=-1), s.strong_bonds,
                                       rtol=1e-7)


def test_fene_bonds_never_outlive_x_max():
    p = BASE.replace(force_law="fene", x_max=3.0)
    s = sb.steady_state(2.0, p)
    nw, ns = s.age_density(np.array([1.49, 1.4999, 1.5, 2.0]))
    assert nw[-1] == 0 and ns[-1] == 0 and nw[-2] == 0


def test_quadrature_refuses_general_models():
    with pytest.raises(ParameterError, match="general"):
        sb.steady_stress(1.0, BASE.replace(force_law="fene", x_max=5.0), method="quadrature")


def test_tabulated_force_law_reproduces_fene():
    from softbond.steady.general import TabulatedForce, tabulated_stress

    xm = 10.0
    x = np.linspace(0.0, xm * (1 - 1e-4), 20001)
    force = TabulatedForce(x, x / (1 - (x / xm) ** 2))
    v = np.array([0.05, 0.5, 2.0, 6.0])
    got = tabulated_stress(BASE, force)(v)
    want = [reference(float(u), BASE, "fene", xm) for u in v]
    np.testing.assert_allclose(got, [w[0] for w in want], rtol=1e-7)
    r = sb.relax(5.0, sb.FrictionLaw(tabulated_stress(FOLD, force), name="table"), t_end=2.0)
    assert r.sigma_hat[-1] < r.sigma_hat[0]
    with pytest.raises(ParameterError, match="increasing"):
        TabulatedForce([0.0, 2.0, 1.0], [0.0, 1.0, 2.0])
