"""The hybrid time-dependent solver (softbond.dynamics.hybrid).

References by independent routes: the direct cohort solver (method="direct"),
the quasi-steady relaxation by quadrature (softbond.relax), and the stress
lag measured on the cohort solution against the first-order κ-expansion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbond as sb
from softbond.dynamics.hybrid import QuasiSteadyLaw

BASE = sb.preset("base")
V0 = 5.0


def _stop_and_relax(kappa, t_relax, method, **kw):
    return sb.simulate([sb.hold(t_relax / kappa)], BASE, kappa=kappa, initial="steady",
                       initial_V_hat=V0, method=method, **kw)


def test_lag_coefficient_matches_the_cohort_solver():
    # the full population's stress lag behind sigma0(V) in a relaxation, measured
    # on the direct solver, against Phi(V) dV/dt (first order in kappa)
    kappa = 1e-3
    d = _stop_and_relax(kappa, 2.0, "direct")
    law = QuasiSteadyLaw(BASE, V0)
    rows = [min(np.searchsorted(d.t_relax, tr), d.t_hat.size - 1)
            for tr in (0.01, 0.03, 0.1, 0.5, 1.0, 2.0)]
    V = d.V_hat[rows]
    measured = d.sigma_hat[rows] - law.F(V)
    accel = kappa * (-V) / law.dF(V)
    predicted = law.Phi(V) * accel
    # first order holds where Eq 5's ratio is small (near V = 0.7 the base set is
    # almost flat, F' = 0.02, and the ratio reaches 0.005); the lag changes sign
    # near V = 0.2, so compare against its largest size
    eps = np.abs(accel) * law.L(V)
    ok = eps < 5e-3
    assert ok.sum() >= 4
    err = np.abs(measured - predicted)[ok]
    assert np.max(err) <= 0.05 * np.max(np.abs(predicted[ok]))


@pytest.mark.slow
def test_hybrid_agrees_with_direct_within_its_error_estimate():
    kappa = 3e-3
    h = _stop_and_relax(kappa, 10.0, "hybrid")
    d = _stop_and_relax(kappa, 10.0, "direct")
    assert h.stats["quasi_steady_t_hat"] > 0.5 * h.t_hat[-1]  # it did hand over
    assert h.stats["steps"] < 0.6 * d.stats["steps"]
    diff = np.abs(h.sigma_hat - np.interp(h.t_hat, d.t_hat, d.sigma_hat))
    s0 = float(sb.steady_stress(V0, BASE))
    # the estimate bounds the true difference (interpolating the direct rows adds ~1e-9)
    assert np.all(diff <= h.error_sigma_hat + 1e-8 * s0)
    assert diff.max() <= 1e-4 * s0
    assert h.error_sigma_hat.max() <= 1e-4 * s0 * (1 + 1e-12)


def test_hybrid_at_tiny_kappa_is_the_quasi_steady_relaxation():
    # kappa -> 0: the relaxation of Eqs 43-45 (softbond.relax, a quadrature)
    kappa = 1e-7
    h = _stop_and_relax(kappa, 5.0, "auto")
    assert h.method == "hybrid" and h.stats["steps"] < 200
    q = sb.relax(V0, BASE, times=h.t_relax)
    s0 = float(sb.steady_stress(V0, BASE))
    assert np.max(np.abs(h.sigma_hat - q.sigma_hat)) <= 2e-6 * s0
    # bonds balance through the hand-over (births - ruptures = change in N)
    balance = h.bonds - h.bonds[0] - (h.births - h.ruptures)
    assert np.max(np.abs(balance)) <= 1e-12 * (1 + h.births[-1])


def test_hybrid_slide_hold_slide_at_small_kappa_runs_through_a_reslide():
    # re-sliding after a long hold starts from V ~ 0: the law is integrated in V
    p = sb.preset("gelatin-5pct")
    kappa = 1e-7
    s = sb.slide_hold_slide(1.5, [10.0 / kappa], p, kappa=kappa, keep_runs=True)
    r = s.runs[0]
    assert r.method == "hybrid" and np.all(np.isfinite(r.sigma_hat))
    # quasi-steady re-loading on a rising F: the stress climbs to sigma0(V)
    # (Eq 42) from below without an overshoot (no static peak at this stiffness)
    sig = r.sigma_hat[r.segment_slice(1)]
    assert np.all(np.diff(sig) >= -1e-12) and not s.interior_peak[0]
    assert s.steady_sigma_hat * 0.99 <= sig[-1] <= s.steady_sigma_hat


def test_method_and_tol_are_checked():
    with pytest.raises(sb.ParameterError, match="method"):
        _stop_and_relax(1e-2, 0.1, "fast")
    with pytest.raises(sb.ParameterError, match="tol"):
        _stop_and_relax(1e-2, 0.1, "hybrid", tol=0.0)
    with pytest.raises(sb.ParameterError, match="snapshot_times"):
        _stop_and_relax(1e-2, 0.1, "hybrid", snapshot_times=[1.0])
    # auto with snapshots is the direct method
    r = _stop_and_relax(1e-2, 0.1, "auto", snapshot_times=[1.0])
    assert r.method == "direct" and len(r.snapshots) == 1


def test_law_tables_filled_on_demand_equal_the_whole_table():
    # the law computes a table entry when an interpolation first reads it; the
    # values must be those of the whole table computed at once (as the solver
    # did before), in any order of use, scalar or array, inside and outside the grid
    from softbond.dynamics.hybrid import lag_coefficient, quasi_steady_law
    from softbond.dynamics.validity import quasi_steady_validity

    p = sb.preset("gelatin-5pct")
    law = QuasiSteadyLaw(p, 2.0)
    V_nodes = np.exp(law.lnV)
    with np.errstate(over="ignore", under="ignore"):
        L_full = quasi_steady_validity(V_nodes, np.ones(V_nodes.size), p)
    Phi_full = np.array([lag_coefficient(v, p) for v in V_nodes])
    rng = np.random.default_rng(3)
    V = np.concatenate([np.exp(rng.uniform(np.log(1e-10), np.log(20.0), 40)),
                        V_nodes[[0, 7, 80, -1]], [0.0, 1e-12]])
    for v in V[:10]:  # scalars first: only their neighbours are filled
        assert law.Phi(v) == np.interp(np.log(max(v, 1e-9)), law.lnV, Phi_full)
        assert law.L(float(v)) == np.interp(np.log(max(v, 1e-9)), law.lnV, L_full)
    x = np.log(np.maximum(V, 1e-9))
    assert np.array_equal(law.Phi(V), np.interp(x, law.lnV, Phi_full))
    assert np.array_equal(law.L(V), np.interp(x, law.lnV, L_full))
    assert np.isnan(law.Phi_tab).sum() > 0  # not every entry was needed
    # kept for the next run at the same parameters, a new one for others
    assert quasi_steady_law(p, 2.0) is quasi_steady_law(p, 2.0)
    assert quasi_steady_law(p, 2.0) is not quasi_steady_law(BASE, 2.0)


def test_quasi_steady_law_checks_what_its_fast_path_does_not():
    """F and dF take the unchecked closed form at the solver's own velocities and
    the public functions elsewhere: V̂ = 0 gives the exact limit c, bad input the
    public functions' errors, and arrays the same values as scalars."""
    p = sb.preset("base")
    law = QuasiSteadyLaw(p, 10.0)
    assert law.dF(0.0) == sb.zero_velocity_slope(p)
    assert law.F(0.0) == 0.0
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(sb.ParameterError, match="V_hat"):
            law.dF(bad)
        with pytest.raises(sb.ParameterError, match="V_hat"):
            law.F(bad)
    v = np.array([0.01, 0.5, 5.0])
    assert np.array_equal(law.F(v), [law.F(x) for x in v])
    assert np.array_equal(law.dF(v), [law.dF(x) for x in v])
    # the exact limit as V̂ -> 0: F/V̂ -> c and F' -> c
    c = sb.zero_velocity_slope(p)
    assert law.F(1e-9) / 1e-9 == pytest.approx(c, rel=1e-6)
    assert law.dF(1e-9) == pytest.approx(c, rel=1e-6)


# -- evaluation between rows (issue 27 item 15) -------------------------------------
def _t_of_V(p, kappa, t_a, V_a, V, Vp):
    """t̂ (τ_w) where the quasi-steady law F'(V̂) dV̂/dt̂_relax = V̂_p - V̂ reaches V
    from (t_a, V_a): t_a + ∫_{V_a}^{V} F'(v)/(V̂_p - v) dv / κ, by adaptive
    quadrature (F' = steady_stress_slope: an independent route from the
    integrator's dense output)."""
    from scipy.integrate import quad

    val, _ = quad(lambda v: float(sb.steady_stress_slope(v, p)) / (Vp - v), V_a, V,
                  epsabs=0.0, epsrel=1e-12, limit=200)
    return t_a + val / kappa


def test_sigma_at_on_quasi_steady_slides_and_holds_against_quadrature():
    """Between the rows of each quasi-steady phase (a slide at V_p = 2, then a
    hold), sigma_at and V_at follow the law's solution t(V) by quadrature."""
    kappa = 1e-4
    r = sb.simulate([sb.slide(2.0, 5.0 / kappa), sb.hold(5.0 / kappa)], BASE, kappa=kappa,
                    initial="steady", initial_V_hat=1.0)
    kinds = {ph.log_state for ph in r.dense_phases}
    assert kinds == {False, True}  # a slide phase (in V) and a hold phase (in ln V)
    for ph in r.dense_phases:
        rows = np.flatnonzero((r.t_hat >= ph.t0) & (r.t_hat <= ph.t1))
        Vp = float(r.puller_V_hat[rows[-1]])
        # the three widest gaps between rows where V is not yet at V_p (there 1/(V_p - v)
        # makes the quadrature ill-conditioned)
        far = np.abs(Vp - r.V_hat[rows]) > 1e-2 * np.maximum(Vp, r.V_hat[rows])
        gaps = np.where(far[:-1] & far[1:], np.diff(r.t_hat[rows]), 0.0)
        assert np.count_nonzero(gaps) >= 3
        for k in np.argsort(gaps)[-3:]:
            a, b = rows[k], rows[k + 1]
            for f in (0.25, 0.5, 0.75):
                V = float(r.V_hat[a] + f * (r.V_hat[b] - r.V_hat[a]))
                t = _t_of_V(BASE, kappa, float(r.t_hat[a]), float(r.V_hat[a]), V, Vp)
                assert r.t_hat[a] < t < r.t_hat[b]
                assert r.V_at(t) == pytest.approx(V, rel=1e-8, abs=0)
                assert r.sigma_at(t) == pytest.approx(float(sb.steady_stress(V, BASE)),
                                                      rel=1e-8, abs=0)


def test_sigma_at_between_the_sparse_rows_at_the_real_gelatin_stiffness():
    """The reported case: gelatin-5pct at kappa = 3.2e-8 over 50 t* has ~120 rows up
    to 0.8 t* apart; np.interp on them is off by 2e-3 sigma0 against a stated error
    of 3e-6. sigma_at at the midpoints is within the stated error of softbond.relax
    (the quasi-steady relaxation by its Chebyshev panels, an independent solver)."""
    p = sb.preset("gelatin-5pct")
    kappa, V0_gel = 3.2e-8, 0.37e-3 / 2.43e-4
    r = sb.simulate([sb.hold(50.0 / kappa)], p, kappa=kappa, initial="steady",
                    initial_V_hat=V0_gel)
    s0 = float(sb.steady_stress(V0_gel, p))
    mid = 0.5 * (r.t_hat[1:] + r.t_hat[:-1])
    ref = sb.relax(V0_gel, p, times=mid * kappa).sigma_hat
    stated = r.stats["error_estimate_max"]  # 2.8e-6 sigma0
    assert stated <= 1e-5 * s0
    err = np.abs(r.sigma_at(mid) - ref)
    assert err.max() <= stated
    # interval by interval no worse than the rows at its ends (their own difference
    # from relax: the cohort solver's O(dt^2) and the hybrid's estimate)
    at_rows = np.abs(r.sigma_hat - sb.relax(V0_gel, p, times=r.t_relax).sigma_hat)
    assert np.all(err <= np.maximum(at_rows[1:], at_rows[:-1]) + 1e-9 * s0)
    assert np.max(np.abs(np.interp(mid, r.t_hat, r.sigma_hat) - ref)) > 100 * stated
    # on the quasi-steady phase alone: relax from the phase's start (V at t0) is the
    # same solution by another solver, to ~5e-11 sigma0
    ph = r.dense_phases[0]
    on = (mid > ph.t0) & (mid < ph.t1)
    V_start = float(ph.V(np.array([ph.t0]))[0])
    q = sb.relax(V_start, p, times=(mid[on] - ph.t0) * kappa)
    assert np.count_nonzero(on) > 90
    assert np.max(np.abs(r.sigma_at(mid[on]) - q.sigma_hat)) <= 1e-9 * s0
    at = r.evaluate(mid[on])  # and the bond fractions with it
    assert np.max(np.abs(at["strong_bonds"] - q.strong_bonds)) <= 1e-9
    assert np.max(np.abs(at["bonds"] - q.bonds)) <= 1e-9
    # at the rows themselves it is the rows (a hand-over row: F(V) there is the
    # cohort stress to the inversion's precision)
    np.testing.assert_allclose(r.sigma_at(r.t_hat), r.sigma_hat, rtol=1e-12, atol=0)


def test_sigma_at_between_cohort_rows_and_its_range():
    """Between the cohort solver's rows (method="direct"): cubic Hermite with the
    exact rates at both ends, against a second run whose steps land on the
    midpoints (snapshot_times) - two solutions of the same resolution."""
    kappa = 0.05
    legs = [sb.slide(1.0, 30.0), sb.hold(30.0)]
    d = sb.simulate(legs, BASE, kappa=kappa, method="direct")
    mid = 0.5 * (d.t_hat[1:] + d.t_hat[:-1])[::97]
    e = sb.simulate(legs, BASE, kappa=kappa, method="direct", snapshot_times=mid)
    at = np.array([np.flatnonzero(e.t_hat == m)[0] for m in mid])
    s0 = float(sb.steady_stress(1.0, BASE))
    assert np.max(np.abs(d.sigma_at(mid) - e.sigma_hat[at])) <= 1e-5 * s0
    got = d.evaluate(mid)
    assert np.max(np.abs(got["strong_bonds"] - e.strong_bonds[at])) <= 1e-5
    assert np.array_equal(got["t_hat"], mid) and set(got) == {
        "t_hat", "sigma_hat", "V_hat", "bonds", "strong_bonds"}
    with pytest.raises(sb.ParameterError, match=r"t_hat \(time / tau_w\) must be"):
        d.sigma_at(d.t_hat[-1] * 1.01)
    assert isinstance(d.sigma_at(1.0), float)
