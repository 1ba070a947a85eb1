"""Property-based tests (hypothesis) over the foundation's parameter box.

The box: u_w in [0.01, 100], u_ws in [1, 1e3], t_wsw in [0, 50],
tau_ws in [0.01, 100], lambda_ws in [0.1, 20], gamma_hat in [0, 5], V̂ in
[1e-8, 1e5]. Each property is checked by a route independent of the code
under test: the functions' defining derivatives (integrated by numpy's
Gauss-Legendre nodes), direct quadrature of the survival function, the
steady state's own conservation of bonds, and the sign of the slope that
decides how a relaxation ends.

Continuity across the numerical branches is measured where it can fail:
exactly at each switch (the series/quadrature/continued-fraction edges
x = 0.25 and 1, the continued fraction's depth bands, the asymptotic
branch at ln x = 300, 1e-300, the subnormal edge), with the two neighbours
a relative 1e-9 (and 1e-12) apart; and in V̂ wherever z, Z or Y sits on one. The
difference f(b) - f(a) must equal the derivative's integral over [a, b]
up to a few units in the last place of f: a jump between branches larger
than that fails, however small against f itself.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import softbond as sb
from softbond.special import _CF_BANDS, _ZERO_BAND, scaled_log_form

EPS = np.finfo(float).eps
GL_X, GL_W = np.polynomial.legendre.leggauss(30)


def cfg(n: int = 100) -> settings:
    """Reproducible runs (derandomized), no per-example deadline."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


# -- the derivatives, integrated independently ---------------------------------

def _gl(f, a: float, b: float) -> float:
    """∫_a^b f by 30-point Gauss-Legendre (exact to rounding on short spans)."""
    half, mid = 0.5 * (b - a), 0.5 * (b + a)
    return half * float(np.dot(GL_W, f(mid + half * GL_X)))


def d_e1(s):  # E1' = -e^{-x}/x
    return -np.exp(-s) / s


def d_g1(s):  # G1' = -e^{-x} ln x / x
    return -np.exp(-s) * np.log(s) / s


def d_e1_scaled(s):  # (e^x E1)' = e^x E1 - 1/x
    return sb.e1_scaled(s) - 1.0 / s


def d_g1_scaled(s):  # (e^x G1)' = e^x G1 - ln x / x
    return sb.g1_scaled(s) - np.log(s) / s


def d_k_scaled(s):  # K = e^x [G1 - ln x E1]:  K' = K - e^x E1 / x
    return sb.k_scaled(s) - sb.e1_scaled(s) / s


FUNCTIONS = {
    "e1": (sb.e1, d_e1),
    "g1": (sb.g1, d_g1),
    "e1_scaled": (sb.e1_scaled, d_e1_scaled),
    "g1_scaled": (sb.g1_scaled, d_g1_scaled),
    "k_scaled": (sb.k_scaled, d_k_scaled),
}

#: every x where the evaluation changes branch (special.py)
SWITCHES = sorted({_ZERO_BAND[0], _ZERO_BAND[1], 1.0} | {hi for _, hi, _ in _CF_BANDS[:-1]})

#: units in the last place allowed for a jump across a switch (measured: <= 4.6)
JUMP_ULPS = 8.0


def _jump(f, df, a: float, b: float) -> float:
    """|f(b) - f(a) - ∫_a^b f'| in units of the last place of f."""
    fa, fb = float(f(a)), float(f(b))
    # the integral of f' uses the package's own f only in the scaled forms'
    # derivatives, where it enters multiplied by (b - a) ~ 1e-9 x
    integral = _gl(df, a, b)
    scale = max(abs(fa), abs(fb)) * EPS
    return abs(fb - fa - integral) / scale


@pytest.mark.parametrize("name", list(FUNCTIONS))
@pytest.mark.parametrize("x0", SWITCHES)
def test_continuous_across_each_branch_switch(name, x0):
    f, df = FUNCTIONS[name]
    if float(f(x0)) == 0.0:  # E1, G1 underflow beyond x ~ 740: nothing to compare
        return
    for rel in (1e-9, 1e-12):
        a, b = x0 * (1 - rel / 2), x0 * (1 + rel / 2)
        assert _jump(f, df, a, b) <= JUMP_ULPS, (name, x0, rel)


@pytest.mark.parametrize("name", list(FUNCTIONS))
@cfg()
@given(lx=st.floats(math.log(1e-8), math.log(700.0)), rel=st.floats(1e-9, 0.3))
def test_consistent_with_derivative(name, lx, rel):
    # f(x(1 + r)) - f(x) = ∫ f' on spans from 1e-9 x to 0.3 x, anywhere on
    # 1e-8 .. 700, switches included or not
    f, df = FUNCTIONS[name]
    a = math.exp(lx)
    b = a * (1 + min(rel, 2.0 / a))  # e^{-x} falls by at most e² over the span
    fa, fb = float(f(a)), float(f(b))
    integral = _gl(df, a, b)
    tol = 6 * EPS * (abs(fa) + abs(fb)) + 1e-13 * abs(integral)
    assert abs(fb - fa - integral) <= tol


@cfg()
@given(lx=st.floats(math.log(1e-300), math.log(1e300)))
def test_scaled_log_form_equals_the_plain_scaled_functions(lx):
    # the mantissa/log-scale pairs used by the steady state are the same
    # numbers as e^x E1 and K wherever those are normal doubles
    x = math.exp(lx)
    m_e, s_e, m_k, s_k = (float(q[0]) for q in scaled_log_form(np.array([x]), np.array([lx])))
    e_ref, k_ref = float(sb.e1_scaled(x)), float(sb.k_scaled(x))
    assert m_e * math.exp(s_e) == pytest.approx(e_ref, rel=4 * EPS * (1 + abs(lx)), abs=0)
    if k_ref > 1e-300:
        assert m_k * math.exp(s_k) == pytest.approx(k_ref, rel=4 * EPS * (1 + abs(lx)), abs=0)


@pytest.mark.parametrize("lx0", [300.0, math.log(1e-300), -745.2])
def test_scaled_log_form_continuous_at_its_own_switches(lx0):
    # ln x = 300: continued fraction -> asymptotic mantissas (1 - 1/x, 1 - 3/x);
    # x = 1e-300: series -> evaluation from ln x alone; ln x = -745.2: x
    # rounds to the smallest subnormal on one side and to 0 on the other
    lx = lx0 + np.array([-1e-9, 1e-9]) * abs(lx0)
    m_e, s_e, m_k, s_k = scaled_log_form(np.exp(lx), lx)
    # ln of the represented value; its change must be what the leading
    # behaviour allows (e^x E1 ~ 1/x, K ~ 1/x² above; ~ -ln x, ln²x/2 below)
    le = np.log(m_e) + s_e
    lk = np.log(m_k) + s_k
    dl = lx[1] - lx[0]
    if lx0 > 0:
        expect_e, expect_k = -dl, -2 * dl
    else:  # e^x E1 ≈ -γ - ln x and K ≈ C + γ ln x + ln²x/2 (x below 1e-300)
        def lek(q):
            return (math.log(-0.5772156649015329 - q),
                    math.log(0.989055995327972555 + 0.5772156649015329 * q + 0.5 * q * q))
        (e0, k0), (e1_, k1) = lek(lx[0]), lek(lx[1])
        expect_e, expect_k = e1_ - e0, k1 - k0
    ulp = 8 * EPS * np.abs(lx).max()
    assert abs((le[1] - le[0]) - expect_e) <= ulp
    assert abs((lk[1] - lk[0]) - expect_k) <= ulp


# -- the steady state over the parameter box -------------------------------------

def _logu(lo: float, hi: float):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


PARAMS = st.builds(
    sb.StrongBondParams,
    u_w=_logu(0.01, 100), u_ws=_logu(1, 1e3), t_wsw=st.floats(0, 50),
    tau_ws=_logu(0.01, 100), lambda_ws=_logu(0.1, 20), gamma_hat=st.floats(0, 5),
)
VELOCITY = _logu(1e-8, 1e5)


def _ln_arguments(v: np.ndarray, p: sb.StrongBondParams) -> dict[str, np.ndarray]:
    """ln of the three E1/G1 arguments of docs/model.md's closed form at each V̂:
    z = (u_w/V̂) e^{-γ̂V̂}, Z = z e^{V̂ t_wsw}, Y = (u_s/(βV̂)) e^{(t_wsw - γ̂)V̂/λ}."""
    lv = np.log(v)
    ln_z = math.log(p.u_w) - lv - p.gamma_hat * v
    out = {"z": ln_z}
    if math.isfinite(p.t_wsw):
        out["Z"] = ln_z + v * p.t_wsw
        out["Y"] = (math.log(p.u_s / p.beta) - lv
                    + (p.t_wsw - p.gamma_hat) * v / p.lambda_ws)
    return out


def _switch_velocities(p: sb.StrongBondParams) -> list[float]:
    """Every V̂ in 1e-8..1e5 where z, Z or Y crosses a branch switch."""
    from scipy.optimize import brentq

    u = np.linspace(math.log(1e-8), math.log(1e5), 4001)
    found = []
    for key in ("z", "Z", "Y"):
        def g(w, key=key):
            return float(_ln_arguments(np.array([math.exp(w)]), p)[key][0])

        if key not in _ln_arguments(np.array([1.0]), p):
            continue
        vals = _ln_arguments(np.exp(u), p)[key]
        for lx0 in [math.log(x) for x in SWITCHES] + [300.0]:
            s = np.sign(vals - lx0)
            for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
                found.append(math.exp(brentq(lambda w, c=lx0: g(w) - c, u[i], u[i + 1],
                                             xtol=1e-15, rtol=4 * EPS)))
    return found


@cfg(150)
@given(p=PARAMS)
def test_steady_stress_continuous_across_branch_switches(p):
    # at each V̂ where an argument of E1/G1 sits on a switch, σ̂0 at V̂(1 ± 5e-10)
    # differs by the slope times the step, up to rounding of the formula
    # (a few ulp times the size of the terms, which carry ln V̂)
    vs = _switch_velocities(p)
    assume(vs)
    v = np.array(vs)
    a, b = v * (1 - 5e-10), v * (1 + 5e-10)
    fa, fb = sb.steady_stress(a, p), sb.steady_stress(b, p)
    slope = sb.steady_stress_slope(v, p)
    resid = np.abs(fb - fa - slope * (b - a))
    # the slope's own error (Richardson, <= 1e-9 relative) times the step is
    # below 1e-18 relative. Rounding: every term is a mantissa times the
    # exponential of a sum of logarithms, so each carries ~ |ln| ulp; a
    # mismatch between branches would show as a jump above that.
    logs = np.max(np.abs(np.vstack(list(_ln_arguments(v, p).values()))), axis=0)
    tol = 8 * EPS * (1 + np.abs(np.log(v)) + logs) * np.maximum(np.abs(fa), np.abs(fb))
    assert np.all(resid <= tol), (v[np.argmax(resid / tol)], np.max(resid / tol))


@cfg(300)
@given(p=PARAMS, v=st.lists(VELOCITY, min_size=1, max_size=20))
def test_steady_state_is_finite_and_conserves_bonds(p, v):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = sb.steady_state(np.array(v), p)
    assert np.all(np.isfinite(s.sigma_hat)) and np.all(s.sigma_hat >= 0)
    assert np.all(s.weak_bonds >= 0) and np.all(s.strong_bonds >= 0)
    assert np.all(s.bonds < 1)
    # N = N_w + N_s: each is I_k/(1 + I_w + I_s), computed separately
    assert np.all(np.abs(s.weak_bonds + s.strong_bonds - s.bonds) <= 4 * EPS * s.bonds)


@cfg(200)
@given(p=PARAMS, v=VELOCITY)
def test_closed_form_equals_quadrature(p, v):
    closed = sb.steady_state(v, p)
    quad = sb.steady_state(v, p, method="quadrature")
    for name in ("sigma_hat", "bonds", "weak_bonds", "strong_bonds"):
        got, ref = float(getattr(closed, name)), float(getattr(quad, name))
        # strong fractions below 1e-250 are limited by the quadrature's
        # own absolute floor, not the closed form
        if ref < 1e-250 and got < 1e-250:
            continue
        assert got == pytest.approx(ref, rel=1e-10, abs=0), name


# -- relaxation ----------------------------------------------------------------

@cfg(250)
@given(p=PARAMS, v0=_logu(1e-3, 100.0))
def test_relaxation_decreases_from_sigma0_and_ends_as_the_slope_says(p, v0):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = sb.relax(v0, p, t_end=20.0, n=200)
    event(r.event)  # --hypothesis-show-statistics: all three ends occur
    s = r.sigma_hat
    assert np.all(np.isfinite(s)) and np.all(s >= 0)
    assert s[0] == pytest.approx(float(sb.steady_stress(v0, p)), rel=1e-14, abs=0)
    assert np.all(s <= r.sigma0_hat)
    assert np.all(np.diff(s) <= 0)
    assert np.all(np.diff(r.V_hat) <= 0)
    slope0 = float(sb.steady_stress_slope(v0, p))
    if r.event == "runaway":
        # velocity weakening at V̂0 itself: dσ̂0/dV̂ <= 0 there
        assert slope0 <= 1e-8 * r.sigma0_hat / v0
        return
    assert slope0 > -1e-8 * r.sigma0_hat / v0
    # the velocities passed on the way down, branch by branch (jumps skip the
    # velocity-weakening stretches between V_c and V_b)
    ends = [(j.V_before, j.V_after) for j in r.jumps]
    tops = [v0] + [va for _, va in ends]
    lows = [vb for vb, _ in ends] + [r.event_V_hat if r.event == "impasse"
                                     else float(r.V_hat[-1])]
    for top, lo in zip(tops, lows, strict=True):
        grid = np.geomspace(max(lo, 1e-300) * (1 + 1e-6), top * (1 - 1e-6), 100)
        if grid.size and grid[0] < grid[-1]:
            slopes = sb.steady_stress_slope(grid, p)
            sig = sb.steady_stress(grid, p)
            # strengthening all the way down each branch (else it would have jumped)
            assert np.all(slopes > -1e-7 * sig / grid)
    for j in r.jumps:
        # a jump leaves a local minimum of σ̂0 and lands, at the same stress, lower down
        assert j.V_after < j.V_before
        assert abs(float(sb.steady_stress_slope(j.V_before, p))) <= \
            1e-5 * j.sigma_hat / j.V_before
        assert float(sb.steady_stress(j.V_after, p)) == pytest.approx(j.sigma_hat, rel=1e-10)
    if r.event == "impasse":
        # it stops where the slope vanishes: a local minimum of σ̂0
        sig_ev = float(sb.steady_stress(r.event_V_hat, p))
        assert abs(float(sb.steady_stress_slope(r.event_V_hat, p))) <= 1e-5 * sig_ev / r.event_V_hat
        assert float(sb.steady_stress(r.event_V_hat * 0.99, p)) >= sig_ev * (1 - 1e-12)


# -- time-dependent model ---------------------------------------------------------

@cfg(50)
@given(p=PARAMS, v=_logu(1e-2, 1e2), kappa=_logu(1e-3, 1.0))
@pytest.mark.slow
def test_slide_hold_slide_stays_physical_over_the_box(p, v, kappa):
    # from rest: slide, hold, re-slide. Bonds stay in [0, 1] and balance
    # births against ruptures; the stress is finite; memory stays under the
    # cohort cap (a long-lived strong population once needed 1.6e8 cohorts)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = sb.simulate([sb.slide(v, 10.0), sb.hold(10.0), sb.slide(v, 3.0)], p,
                        kappa=kappa, initial="rest")
    assert np.all(np.isfinite(r.sigma_hat))
    assert np.all(r.bonds >= 0) and np.all(r.bonds <= 1)
    assert np.all(r.strong_bonds >= 0) and np.all(r.strong_bonds <= r.bonds * (1 + 4 * EPS))
    balance = r.bonds - r.bonds[0] - (r.births - r.ruptures)
    # rounding accumulates with the bonds turned over (compensated sums)
    assert np.max(np.abs(balance)) <= 1e-13 * (1 + r.births[-1])
    assert r.stats["max_cohorts"] <= 200_000
