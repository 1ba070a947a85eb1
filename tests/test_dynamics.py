"""The time-dependent population balance (softbond.dynamics).

References come from independent routes: the closed-form steady state
(Eq 42 via E1/G1), the quasi-steady relaxation (softbond.relax, a
quadrature), conservation of bonds, and the kinematics of a stuck base.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import softbond as sb
from softbond.dynamics import (
    DEFAULT_DT,
    hold,
    quasi_steady_validity,
    slide,
    slide_hold_slide,
)
from softbond.dynamics import simulate as _simulate

# These tests are of the cohort solver itself (orders of accuracy, conservation,
# transients): method="direct". The hybrid is tested in tests/test_hybrid.py.
simulate = functools.partial(_simulate, method="direct")

BASE = sb.preset("base")
GELATIN = sb.preset("gelatin-5pct")


def _steady_errors(V, p, dt=DEFAULT_DT, duration=60.0):
    r = simulate([slide(V, duration)], p, kappa=1.0, initial="rest", dt=dt)
    s = sb.steady_state(V, p)
    return (r.sigma_hat[-1] / float(s.sigma_hat) - 1.0,
            r.bonds[-1] - float(s.bonds), r.strong_bonds[-1] - float(s.strong_bonds))


@pytest.mark.parametrize("p,V", [(BASE, 0.5), (BASE, 5.0), (BASE, 14.0),
                                 (GELATIN, 1.0), (GELATIN, 9.0)],
                         ids=["base-0.5", "base-5", "base-14", "gelatin-1", "gelatin-9"])
def test_steady_sliding_from_rest_reaches_closed_form(p, V):
    d_sigma, d_N, d_Ns = _steady_errors(V, p)
    assert abs(d_sigma) < 1e-5
    assert abs(d_N) < 1e-5
    assert abs(d_Ns) < 1e-5


def test_steady_error_is_second_order_in_dt():
    errs = [_steady_errors(5.0, BASE, dt=dt, duration=40.0)[0] for dt in (0.02, 0.01, 0.005)]
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 3.5 < r1 < 4.5 and 3.5 < r2 < 4.5, errs


def test_transient_is_second_order_in_dt():
    """Self-convergence of a stop-and-relax trajectory (not a steady state)."""
    times = np.array([0.05, 0.3, 1.0])
    out = []
    for dt in (0.04, 0.02, 0.01):
        r = simulate([hold(1.0 / 1e-2)], BASE, kappa=1e-2, initial="steady", initial_V_hat=5.0,
                     dt=dt)
        out.append(np.interp(times, r.t_relax, r.sigma_hat))
    ratio = np.abs(out[0] - out[1]) / np.abs(out[1] - out[2])
    assert np.all((ratio > 3.0) & (ratio < 5.0)), ratio


def _first_order_reference(prot, kappa, h, p=BASE):
    """An independent, plain scheme: cohorts on a fixed step h, rupture rates
    from the stretch at the start of the step and the previous velocity,
    births at the old N, then the force balance (linear in the new base
    position). First order in h. Starts from the rest distribution."""
    cw, cs, lam, g, tw = (p.weak_rest_rate, p.strong_rest_rate, p.lambda_ws, p.gamma_hat,
                          p.t_wsw)
    n_steps = round(sum(s.duration for s in prot) / h)
    a = (np.arange(round(150 / h)) + 0.5) * h
    lng = -cw * np.minimum(a, tw) - cs * np.maximum(a - tw, 0.0)
    m0 = h * np.exp(lng) / (1 + h * np.exp(lng).sum())
    cap = n_steps + a.size
    tb, xi, m = np.empty(cap), np.zeros(cap), np.empty(cap)
    tb[:a.size], m[:a.size] = -a, m0
    lo, hi = 0, a.size
    ends = np.cumsum([s.duration for s in prot])
    t = x = Xp = V = 0.0
    out = np.empty((n_steps, 2))
    for i in range(n_steps):
        Vp = prot[min(np.searchsorted(ends, t + 0.5 * h), len(prot) - 1)].V_hat
        c = slice(lo, hi)
        f = (x - xi[c]) - g * V
        rate = np.where(t - tb[c] >= tw, cs * np.exp(f / lam), cw * np.exp(f))
        m[c] *= np.exp(-rate * h)
        tb[hi], xi[hi], m[hi] = t + 0.5 * h, x, h * (1.0 - m[c].sum())
        hi += 1
        c = slice(lo, hi)
        Xp += Vp * h
        x_new = (kappa * Xp + (m[c] * xi[c]).sum()) / (kappa + m[c].sum())
        V, x, t = (x_new - x) / h, x_new, t + h
        out[i] = t, kappa * (Xp - x)
        while m[lo] < 1e-17:  # the oldest bonds are gone
            lo += 1
    return out


def test_transient_agrees_with_an_independent_first_order_scheme():
    """Load from rest and stop: a plain explicit scheme converges to the
    cohort solver at first order, and its Richardson extrapolation at second."""
    prot = [slide(2.0, 10.0), hold(10.0)]
    t = np.array([1.0, 3.0, 10.0, 12.0, 20.0])
    ours = simulate(prot, BASE, kappa=0.1)
    s_ours = np.interp(t, ours.t_hat, ours.sigma_hat)
    ref = [np.interp(t, *_first_order_reference(prot, 0.1, h).T) for h in (0.01, 0.005)]
    e1, e2 = (np.max(np.abs(r - s_ours)) for r in ref)
    assert 1.8 < e1 / e2 < 2.2                      # first order, converging to ours
    assert np.max(np.abs(2 * ref[1] - ref[0] - s_ours)) < 1e-4   # extrapolated: O(h²)


def test_bonds_conserved_through_a_protocol():
    prot = [slide(2.0, 15.0), hold(20.0), slide(6.0, 10.0), hold(5.0)]
    for initial in ("empty", "rest"):
        r = simulate(prot, BASE, kappa=0.1, initial=initial)
        assert np.all(r.bonds >= 0) and np.all(r.bonds <= 1)
        assert np.all(r.strong_bonds >= 0) and np.all(r.strong_bonds <= r.bonds + 1e-15)
        balance = r.bonds - r.bonds[0] - (r.births - r.ruptures)
        assert np.max(np.abs(balance)) < 1e-10
        # births are the integral of the birth rate 1 - N (trapezoid on the rows)
        tr = np.concatenate([[0.0], np.cumsum(0.5 * (2 - r.bonds[1:] - r.bonds[:-1])
                                              * np.diff(r.t_hat))])
        assert np.max(np.abs(tr - r.births)) < 1e-4 * r.births[-1]


def test_weak_bond_limit_does_not_depend_on_t_wsw():
    """u_ws = τ_ws = λ_ws = 1: weak and strong bonds are the same, so t_wsw = 0
    (all strong), 2 and ∞ (all weak) are one model (docs/model.md)."""
    prot = [slide(3.0, 20.0), hold(30.0), slide(1.0, 10.0)]
    runs = [simulate(prot, sb.preset("weak").replace(t_wsw=tw), kappa=0.05)
            for tw in (0.0, 2.0, np.inf)]
    grid = np.linspace(0, 60, 121)
    ref = np.interp(grid, runs[0].t_hat, runs[0].sigma_hat)
    for r in runs[1:]:
        assert np.max(np.abs(np.interp(grid, r.t_hat, r.sigma_hat) - ref)) < 1e-9
    assert runs[0].strong_bonds[-1] == pytest.approx(runs[0].bonds[-1])
    assert runs[2].strong_bonds[-1] == 0.0


def test_memory_cap_merges_cohorts():
    prot = [slide(2.0, 10.0), hold(20.0)]
    free = simulate(prot, BASE, kappa=0.1)
    capped = simulate(prot, BASE, kappa=0.1, max_cohorts=1000)
    assert free.stats["max_cohorts"] > 2000 and free.stats["forced_merges"] == 0
    assert capped.stats["max_cohorts"] <= 1000 and capped.stats["forced_merges"] > 0
    assert np.max(np.abs(capped.bonds - capped.bonds[0] - capped.births + capped.ruptures)) < 1e-10
    assert np.max(np.abs(capped.sigma_hat[-1] / free.sigma_hat[-1] - 1)) < 1e-2


def test_initial_steady_state_stays_put():
    r = simulate([slide(5.0, 20.0)], BASE, kappa=0.3, initial="steady", initial_V_hat=5.0)
    s0 = sb.steady_stress(5.0, BASE)
    assert np.max(np.abs(r.sigma_hat / s0 - 1)) < 1e-5
    assert np.max(np.abs(r.V_hat - 5.0)) < 1e-4


def test_snapshot_matches_steady_age_density():
    r = simulate([slide(2.0, 40.0)], BASE, kappa=1.0, initial="rest", snapshot_times=[40.0])
    (snap,) = r.snapshots
    assert snap.t_hat == pytest.approx(40.0)
    assert snap.bonds.sum() == pytest.approx(r.bonds[-1], abs=1e-14)
    s = sb.steady_state(2.0, BASE)
    nw, ns = s.age_density(snap.a_hat)
    ref = (nw + ns).ravel()
    big = ref > 1e-3 * ref.max()
    assert np.max(np.abs(snap.density[big] / ref[big] - 1)) < 2e-3
    # steady stretch is V̂ â
    assert np.allclose(snap.stretch, 2.0 * snap.a_hat, rtol=1e-6, atol=1e-9)


def test_stop_converges_to_quasi_steady_relaxation_as_kappa_falls():
    """After steady sliding at V̂0 = 5 and a stop, the distance from relax()
    (time rescaled by κ) shrinks with κ and is < 1% of σ̂0 at κ = 1e-4."""
    q = sb.relax(5.0, BASE, t_end=1.0)
    s0 = sb.steady_stress(5.0, BASE)
    diffs = {}
    for kappa in (1e-2, 1e-3, 1e-4):
        r = simulate([hold(0.5 / kappa)], BASE, kappa=kappa, initial="steady",
                     initial_V_hat=5.0, dt=0.02)
        diffs[kappa] = np.max(np.abs(r.sigma_hat - q.sigma_at(r.t_relax))) / s0
    assert diffs[1e-4] < 0.01
    from softbond.plotting import plot_simulation

    fig = plot_simulation(r, time="t_relax", quasi_steady=q)
    assert len(fig.axes[0].lines) == 2   # simulation and quasi-steady curve
    assert diffs[1e-2] / diffs[1e-3] > 4 and diffs[1e-3] / diffs[1e-4] > 6
    assert 25 < diffs[1e-2] / diffs[1e-4] < 200


def test_eq5_validity_measure_along_a_relaxation():
    """At κ = 1e-3 the Eq 5 ratio along the simulated relaxation agrees with
    the same measure on relax()'s quasi-steady trajectory, and it is ≪ 1
    (the approximation holds); at κ = 1e-2 early on it does not agree."""
    q = sb.relax(5.0, BASE, t_end=2.0)
    t = np.array([0.2, 0.5, 1.0])
    h = 1e-4
    dV_relax = (q.V_at(t + h) - q.V_at(t - h)) / (2 * h)
    eps = {}
    for kappa in (1e-2, 1e-3):
        r = simulate([hold(1.2 / kappa)], BASE, kappa=kappa, initial="steady",
                     initial_V_hat=5.0, dt=0.02)
        eps[kappa] = (np.interp(t, r.t_relax, r.eq5_ratio()),
                      quasi_steady_validity(q.V_at(t), kappa * dV_relax, BASE))
    sim, qs = eps[1e-3]
    assert np.allclose(sim, qs, rtol=0.1)
    assert np.allclose(sb.relaxation_validity(q, 1e-3, t), qs, rtol=1e-3)
    assert np.all(sim < 1e-3)
    sim, qs = eps[1e-2]
    assert sim[0] > 1.5 * qs[0]


def test_quasi_steady_validity_of_a_steady_state_is_zero():
    assert np.all(quasi_steady_validity([0.5, 5.0], [0.0, 0.0], BASE) == 0)
    e = quasi_steady_validity([5.0], [1e-3], BASE)
    assert e[0] > 0 and np.isfinite(e[0])


def test_velocity_weakening_loading_stick_slip_and_steady_slip(tmp_path):
    """γ̂ = 0, V̂ = 8 beyond the peak of σ̂0: a soft block (κ = 0.01) sticks
    and slips, a stiff one (κ = 0.1) slides steadily; no solver failure."""
    p = sb.StrongBondParams(gamma_hat=0.0)
    peak = sb.stress_maximum(p)
    V = 8.0
    assert V > peak.V_hat
    s0 = sb.steady_stress(V, p)
    soft = simulate([slide(V, 25.0)], p, kappa=0.01, initial="rest", dt=0.02)
    late = soft.t_hat > 8.0
    sig = soft.sigma_hat[late]
    assert sig.max() - sig.min() > 0.5 * s0            # large stress drops
    assert soft.V_hat[late].max() > 100 * V            # slips far faster than the puller
    # while stuck, the block loads at κ V̂ (base at rest, dσ/dt = κ dX_p/dt)
    rate = np.diff(soft.sigma_hat) / np.diff(soft.t_hat)
    assert np.max(rate) == pytest.approx(0.01 * V, rel=0.05, abs=0)
    assert np.all(np.isfinite(soft.sigma_hat)) and np.all(soft.bonds <= 1)
    stiff = simulate([slide(V, 40.0)], p, kappa=0.1, initial="rest", dt=0.02)
    assert stiff.sigma_hat[-1] == pytest.approx(s0, rel=2e-5, abs=0)
    from softbond.plotting import plot_simulation

    fig = plot_simulation(soft, title="stick-slip, gamma_hat = 0, V_hat = 8")
    fig.savefig(tmp_path / "stick_slip.png")
    assert (tmp_path / "stick_slip.png").stat().st_size > 10_000


def test_slide_hold_slide_static_friction_grows_and_saturates():
    V = 1.0
    holds = [1.0, 10.0, 100.0, 1000.0]
    s = slide_hold_slide(V, holds, BASE, kappa=0.01, dt=0.02)
    assert np.all(np.diff(s.peak_sigma_hat) >= -1e-9)     # grows with waiting time
    assert s.peak_minus_steady[1] > 0.01 and np.all(s.interior_peak[1:])
    assert s.steady_sigma_hat == pytest.approx(sb.steady_stress(V, BASE))
    # after a long hold the bonds are at rest: the peak is that of loading from rest
    fresh = simulate([slide(V, 60.0)], BASE, kappa=0.01, initial="rest", dt=0.02)
    assert s.peak_sigma_hat[-1] == pytest.approx(fresh.sigma_hat.max(), rel=2e-3, abs=0)
    df = s.to_dataframe()
    assert list(df["hold_t_hat"]) == holds
    from softbond.plotting import plot_hold_slide

    fig = plot_hold_slide(s)
    assert len(fig.axes) == 2
    assert np.allclose(df["hold_t_relax"], 0.01 * np.array(holds))


def test_result_table_and_relaxation_time():
    r = simulate([slide(1.0, 2.0), hold(2.0)], BASE, kappa=0.5)
    cols = r.columns()
    assert list(cols)[:4] == ["t_hat", "t_relax", "sigma_hat", "V_hat"]
    assert np.allclose(r.t_relax, 0.5 * r.t_hat)
    assert r.t_hat[-1] == pytest.approx(4.0, abs=1e-12)
    assert set(np.unique(r.segment)) == {-1, 0, 1}
    text = r.to_csv()
    assert text.splitlines()[0].startswith("t_hat,t_relax,sigma_hat,V_hat")
    assert np.allclose(r.weak_bonds + r.strong_bonds, r.bonds)
    # the puller stops at t = 2: the stress falls from there on
    after = r.t_hat > 2.0
    assert np.all(np.diff(r.sigma_hat[after]) <= 1e-15)


@pytest.mark.parametrize("kwargs,needle", [
    ({"kappa": 0}, "kappa"),
    ({"kappa": 1, "dt": -1}, "dt"),
    ({"kappa": 1, "initial": "moving"}, "initial"),
    ({"kappa": 1, "initial": "steady"}, "initial_V_hat"),
    ({"kappa": 1, "snapshot_times": [99.0]}, "snapshot_times"),
])
def test_bad_arguments(kwargs, needle):
    with pytest.raises(sb.ParameterError, match=needle):
        simulate([slide(1.0, 1.0)], BASE, **kwargs)


def test_bad_segments():
    with pytest.raises(sb.ParameterError, match="V_hat"):
        slide(-1.0, 1.0)
    with pytest.raises(sb.ParameterError, match="duration"):
        hold(0.0)
    with pytest.raises(sb.ParameterError, match="protocol"):
        simulate([], BASE, kappa=1.0)


def test_integer_beyond_the_float_range_is_a_parameter_error():
    with pytest.raises(sb.ParameterError, match="duration"):  # was OverflowError
        hold(10**400)


def test_solver_gives_up_with_a_reason():
    with pytest.raises(sb.SolverError, match="max_steps"):
        simulate([slide(5.0, 10.0)], BASE, kappa=1.0, max_steps=20)


def test_long_hold_to_rounding_level_stress_does_not_fail():
    # κ = 1: during a 100 τ_w hold the stress relaxes to ~1e-14, where the
    # force balance is at its rounding floor; the solver must go on
    p = sb.StrongBondParams().replace(u_s=1.0)
    r = sb.slide_hold_slide(1.0, [100.0], p, kappa=1.0, reslide_duration=30.0, dt=0.02)
    assert np.all(np.isfinite(r.peak_sigma_hat))
    assert r.hold_end_sigma_hat[0] < 1e-10
    # re-sliding reloads: the peak exceeds the relaxed stress by far
    assert r.peak_sigma_hat[0] > 0.1 * sb.steady_stress(1.0, p)


def test_long_lived_strong_bonds_start_from_rest_within_the_cohort_cap():
    # u_s tau_ws = 6e-5: the rest population spans ages to 6e5 tau_w; on a
    # uniform birth-cell grid that was 1.6e8 cohorts (MemoryError, or the OOM
    # killer). The bond numbers at t = 0 must still be the rest state's,
    # N = I/(1 + I) from the elementary rest integrals.
    from softbond.steady import rest_integrals

    p = sb.StrongBondParams(u_w=0.25, u_ws=184.0, t_wsw=3.27, tau_ws=0.046,
                            lambda_ws=0.434, gamma_hat=2.75)
    r = simulate([slide(1.7, 5.0), hold(5.0)], p, kappa=0.03, initial="rest")
    i_w, i_s, _, _ = rest_integrals(p)
    assert r.bonds[0] == pytest.approx((i_w + i_s) / (1 + i_w + i_s), rel=1e-8, abs=0)
    assert r.strong_bonds[0] == pytest.approx(i_s / (1 + i_w + i_s), rel=1e-8, abs=0)
    assert r.stats["max_cohorts"] <= 200_000
    balance = r.bonds - r.bonds[0] - (r.births - r.ruptures)
    assert np.max(np.abs(balance)) < 1e-12


def test_a_resolution_whose_initial_population_exceeds_the_cap_is_an_error():
    # dt = 1e-7 asked for 8e8 initial age cells: the OOM killer, before
    with pytest.raises(sb.ParameterError, match=r"age cells at dt = 1e-07, more than 2,000,000"):
        simulate([slide(1.0, 0.01)], BASE, kappa=0.03, initial="rest", dt=1e-7)


def test_eq5_measure_of_a_saturated_population_is_zero_without_warnings():
    # gamma_hat = 1e30: the force is hugely compressive, bonds never rupture, N = 1 to
    # the last double and no density is left to change with V (the analytic limit is 0);
    # found by the whole-command fuzzer as a 0/0 RuntimeWarning from simulate --validity
    import warnings

    p = sb.StrongBondParams(gamma_hat=1e30)
    assert sb.steady_state(8.0, p).bonds == 1.0  # the premise: saturated in doubles
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        eps = sb.quasi_steady_validity([8.0, 1.0], [1.0, 0.5], p)
    np.testing.assert_array_equal(eps, [0.0, 0.0])
