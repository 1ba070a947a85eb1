"""Quasi-steady relaxation through a fold of the steady law: the jump to the slow branch.

References are independent of softbond: the stress from docs/model.md's closed form
in mpmath's E1 and G1 (conftest.mp_closed_stress), the fold V̂_b as the mpmath
root of dF/dV, V̂_c as the root of F(V) = F(V̂_b) on the lower branch, and
t̂(V) = F(V̂s)/V̂s - F(V)/V + ∫_V^{V̂s} F(v)/v² dv (the by-parts form of
∫F'(v)/v dv) by Gauss-Legendre panels in ln v, from V̂s = V̂0 on the upper
branch and from V̂s = V̂_c (adding the jump time) on the lower one.
"""

from __future__ import annotations

import functools
import math

import mpmath as mp
import numpy as np
import pytest

import softbond as sb
from softbond.relaxation import FrictionLaw, RelaxationEnded, relaxation_stress

from conftest import mp_closed_stress

BASE = sb.StrongBondParams()  # V̂0 = 5, u_w = 1, u_ws = 1.5, t_wsw = 2, τ_ws = 0.5, λ_ws = 3
FOLD_SETS = {
    "u_s=0.3": BASE.replace(u_s=0.3),  # Fig 2 (u_s = u_w/u_ws)
    "t_wsw=1.5": BASE.replace(t_wsw=1.5),  # Fig 3
    "tau_ws=0.3": BASE.replace(tau_ws=0.3),  # Fig 4
}
V0 = 5.0
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
DPS = 30


def _integral(F, v_lo, v_hi):
    """∫_{v_lo}^{v_hi} F(v)/v² dv = ∫ F(e^u) e^{-u} du, 8-point Gauss-Legendre panels
    of width <= 0.5 in u (the integrand is analytic in u)."""
    a, b = mp.log(v_lo), mp.log(v_hi)
    n = max(1, math.ceil(float(b - a) / 0.5))
    total = mp.mpf(0)
    for k in range(n):
        lo, hi = a + (b - a) * k / n, a + (b - a) * (k + 1) / n
        half, mid = (hi - lo) / 2, (hi + lo) / 2
        for x, w in zip(_GL_X, _GL_W, strict=True):
            u = mid + half * mp.mpf(x)
            total += half * mp.mpf(w) * F(mp.exp(u)) * mp.exp(-u)
    return total


@functools.cache
def _reference(name, n_scan=61):
    """(params, V_b, V_c, t_b, F(V_b), F) for the relaxation from V̂0 = 5, in mpmath."""
    p = FOLD_SETS[name]
    with mp.workdps(DPS):
        F = functools.cache(lambda v: mp_closed_stress(v, p, DPS))

        def dF(v):  # central difference at 30 digits: truncation ~1e-14 F'''
            h = v * mp.mpf("1e-7")
            return (F(v + h) - F(v - h)) / (2 * h)

        # bracket the minimum V_b and the maximum below it from a coarse log scan
        vs = [mp.mpf(x) for x in np.geomspace(0.005, V0, n_scan)]
        fs = [F(v) for v in vs]
        i_min = max(i for i in range(1, n_scan - 1) if fs[i] < fs[i - 1] and fs[i] <= fs[i + 1])
        v_b = mp.findroot(dF, (vs[i_min - 1], vs[i_min + 1]), solver="illinois")
        f_b = F(v_b)
        i_max = max(i for i in range(1, i_min) if fs[i] >= fs[i - 1] and fs[i] > fs[i + 1])
        i_c = max(i for i in range(i_max) if fs[i] < f_b)
        v_c = mp.findroot(lambda v: F(v) - f_b, (vs[i_c], vs[i_c + 1]), solver="illinois")
        t_b = F(V0) / V0 - f_b / v_b + _integral(F, v_b, V0)
    return p, v_b, v_c, t_b, f_b, F


def _times(F, v_start, t_start, vs):
    """t̂ at the velocities vs (descending, below v_start) along one branch, cumulatively."""
    out, t_acc, v_prev = [], mp.mpf(0), v_start
    with mp.workdps(DPS):
        for v in vs:
            t_acc += _integral(F, mp.mpf(v), v_prev)
            v_prev = mp.mpf(v)
            out.append(t_start + F(v_start) / v_start - F(v) / v + t_acc)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FOLD_SETS))
def test_fold_jump_matches_mpmath(name):
    p, v_b, v_c, t_b, f_b, F = _reference(name)
    r = sb.relax(V0, p, t_end=10.0)
    assert r.event == "completed" and len(r.jumps) == 1
    j = r.jumps[0]
    assert abs(j.V_before / float(v_b) - 1) < 1e-9
    assert abs(j.V_after / float(v_c) - 1) < 1e-9
    assert abs(j.t_hat / float(t_b) - 1) < 1e-9
    assert abs(j.sigma_hat / float(f_b) - 1) < 1e-9
    # σ̂c(t̂) on both branches, t̂ from 0.01 to 10
    worst = 0.0
    pts = []
    if float(t_b) > 0.01:
        vs = np.geomspace(float(r.V_at(0.01)), float(v_b) * 1.0001, 4)
        pts += list(zip(vs, _times(F, mp.mpf(V0), mp.mpf(0), vs), strict=True))
    vs = np.geomspace(float(v_c) * 0.9999, float(r.V_at(10.0)) * 1.0001, 7)
    pts += list(zip(vs, _times(F, v_c, t_b, vs), strict=True))
    for v, t in pts:
        t = float(t)
        assert 0.0099 < t < 10.0001
        worst = max(worst, abs(float(r.sigma_at(t)) / float(F(v)) - 1))
    assert worst < 1e-7


@pytest.mark.parametrize("name", list(FOLD_SETS))
def test_fold_curve_continuous_and_decreasing(name):
    p = FOLD_SETS[name]
    r = sb.relax(V0, p, t_end=10.0, n=400)
    (j,) = r.jumps
    # two rows at the jump, one on each branch; the stress equal, the velocity not
    rows = np.flatnonzero(r.t_hat == j.t_hat)
    assert rows.size == 2 and list(r.branch[rows]) == [0, 1]
    assert r.V_hat[rows[0]] == j.V_before and r.V_hat[rows[1]] == j.V_after
    assert r.sigma_hat[rows[0]] == r.sigma_hat[rows[1]] == j.sigma_hat
    assert np.all(r.branch[: rows[0] + 1] == 0) and np.all(r.branch[rows[1]:] == 1)
    keep = np.ones(r.t_hat.size, bool)
    keep[rows[1]] = False
    assert np.all(np.diff(r.sigma_hat[keep]) < 0)
    # σ̂ on the grid is the steady law (checked by quadrature elsewhere) at V̂c
    assert np.allclose(r.sigma_hat, sb.steady_stress(r.V_hat, p), rtol=1e-12, atol=0)
    # continuity of sigma_at across the jump; dσ/dt = -V on either side (Eq 45)
    eps = 1e-9
    s_minus, s_plus = r.sigma_at(j.t_hat - eps), r.sigma_at(j.t_hat + eps)
    assert abs(s_minus - j.sigma_hat) < 2 * eps * j.V_before
    assert abs(s_plus - j.sigma_hat) < 2 * eps * j.V_before
    assert r.V_at(j.t_hat - eps) == pytest.approx(j.V_before, rel=1e-3)
    assert r.V_at(j.t_hat + eps) == pytest.approx(j.V_after, rel=1e-6)
    # times to fall to fractions of σ̂0 just above, just below the jump's stress, and later
    for f in (j.sigma_hat / r.sigma0_hat * (1 + 1e-4), j.sigma_hat / r.sigma0_hat * (1 - 1e-4),
              0.1):
        t_f = r.time_to_fraction(f)
        assert (t_f < j.t_hat) == (f > j.sigma_hat / r.sigma0_hat)
        assert r.sigma_at(t_f) == pytest.approx(f * r.sigma0_hat, rel=1e-12)
    # V_c is on a rising branch below V_b at the same stress
    assert j.V_after < j.V_before
    assert sb.steady_stress(j.V_after, p) == pytest.approx(j.sigma_hat, rel=1e-13)
    assert sb.steady_stress_slope(j.V_after, p) > 0


def test_cubic_law_jump_exact():
    # F = v³/3 - 3v²/2 + 2v: F' = (v - 1)(v - 2), minimum at 2 (F = 2/3), and
    # F(v) = 2/3 again at v = 1/2 ((v - 2)²(2v - 1) = 0): V_b = 2, V_c = 1/2
    law = FrictionLaw(lambda v: v**3 / 3 - 1.5 * v**2 + 2 * v, name="cubic")

    def q(v):  # ∫ F'(v)/v dv
        return v * v / 2 - 3 * v + 2 * np.log(v)

    r = sb.relax(4.0, law, t_end=60.0)
    (j,) = r.jumps
    t_b = q(4.0) - q(2.0)
    assert j.V_before == pytest.approx(2.0, rel=1e-12)
    assert j.V_after == pytest.approx(0.5, rel=1e-12)
    assert j.t_hat == pytest.approx(t_b, rel=1e-12)
    assert j.sigma_hat == pytest.approx(2 / 3, rel=1e-13)
    v = np.geomspace(1e-4, 0.49, 30)
    t = t_b + q(0.5) - q(v)
    assert np.max(np.abs(r.sigma_at(t) / law.stress(v) - 1)) < 1e-11
    v = np.linspace(2.01, 3.9, 10)
    assert np.max(np.abs(r.sigma_at(q(4.0) - q(v)) / law.stress(v) - 1)) < 1e-11
    # the tail on the last branch: t = t_b + q(1/2) - q(V) -> V ≈ e^{(t_b + q(1/2) - t)/2},
    # so σ ≈ 2V ≈ C e^{-t/2} with C = 2 e^{(t_b + q(1/2))/2}
    assert r.tail_amplitude == pytest.approx(2 * math.exp((t_b + q(0.5)) / 2), rel=1e-9)
    big_t = np.array([50.0, 58.0])
    assert np.allclose(r.sigma_at(big_t) * np.exp(big_t / 2), r.tail_amplitude, rtol=1e-8)


def _quartic_law():
    # F' = (v - 0.5)(v - 1)(v - 3)(v - 4): minima at 4 and 1, maxima at 3 and 0.5
    from numpy.polynomial import polynomial as P

    fp = P.polyfromroots([0.5, 1.0, 3.0, 4.0])
    F = P.polyint(fp)
    return FrictionLaw(lambda v: P.polyval(v, F), name="two folds"), F, fp


def test_two_folds_on_one_curve():
    from numpy.polynomial import polynomial as P

    law, F, fp = _quartic_law()
    # ∫ F'(v)/v dv = ∫ (fp - fp0)/v + fp0 ln v
    qpoly = P.polyint(fp[1:])

    def q(v):
        return P.polyval(v, qpoly) + fp[0] * np.log(v)

    def crossing(level, below):
        roots = np.roots((F - np.r_[level, np.zeros(F.size - 1)])[::-1])
        real = roots[np.abs(roots.imag) < 1e-9].real
        return float(max(x for x in real if 0 < x < below - 1e-6))

    f4, f1 = P.polyval(4.0, F), P.polyval(1.0, F)
    vc1 = crossing(f4, 3.0)
    vc2 = crossing(f1, 0.5)
    assert 1.0 < vc1 < 3.0 and vc2 < 0.5
    t1 = q(5.0) - q(4.0)
    t2 = t1 + q(vc1) - q(1.0)
    r = sb.relax(5.0, law, t_end=60.0)
    assert r.event == "completed" and len(r.jumps) == 2
    got = [(j.V_before, j.V_after, j.t_hat) for j in r.jumps]
    want = [(4.0, vc1, t1), (1.0, vc2, t2)]
    assert np.allclose(got, want, rtol=1e-11, atol=0)
    assert set(np.unique(r.branch)) == {0, 1, 2}
    v = np.geomspace(1e-3, vc2 * 0.999, 12)
    t = t2 + q(vc2) - q(v)
    assert np.max(np.abs(r.sigma_at(t) / P.polyval(v, F) - 1)) < 1e-11
    v = np.linspace(1.01, vc1 * 0.999, 8)
    assert np.max(np.abs(r.sigma_at(t1 + q(vc1) - q(v)) / P.polyval(v, F) - 1)) < 1e-11


@pytest.mark.parametrize("name", list(FOLD_SETS))
def test_regression_no_impasse_any_more(name):
    # before the jump these relaxations ended "impasse" at t_hat < 0.1
    r = sb.relax(V0, FOLD_SETS[name])
    assert r.event == "completed" and not r.ended_early
    assert r.t_hat[-1] == pytest.approx(max(50.0, 10 * r.decay_constant))
    stop = sb.relax(V0, FOLD_SETS[name], at_fold="stop")
    assert stop.event == "impasse" and stop.event_t_hat == pytest.approx(r.jumps[0].t_hat,
                                                                        rel=1e-12)
    assert stop.jumps == () and np.all(stop.branch == 0)


def test_at_fold_checked():
    with pytest.raises(sb.ParameterError, match="at_fold"):
        sb.relax(5.0, at_fold="leap")


def test_jumps_in_tables(tmp_path):
    r = sb.relax(V0, FOLD_SETS["u_s=0.3"], t_end=5.0, n=50)
    df = r.to_dataframe()
    assert list(df.columns)[-1] == "branch" and df["branch"].dtype.kind == "i"
    assert df.attrs["jumps"][0]["V_after"] == r.jumps[0].V_after
    r.to_csv(tmp_path / "r.csv")
    back = np.genfromtxt(tmp_path / "r.csv", delimiter=",", names=True)
    assert np.array_equal(back["branch"], r.branch)
    import json

    meta = json.loads(r.to_json())["metadata"]
    assert meta["jumps"][0]["t_hat"] == r.jumps[0].t_hat and meta["event"] == "completed"
    assert isinstance(r.jumps[0], sb.FoldJump)


@pytest.mark.parametrize("name", list(FOLD_SETS))
def test_relaxation_stress_through_the_fold(name):
    # the fitting front against relax (itself checked against mpmath above)
    p = FOLD_SETS[name]
    r = sb.relax(V0, p, t_end=20.0)
    t = np.concatenate([np.geomspace(1e-4, 20.0, 200), [r.jumps[0].t_hat]])
    t.sort()
    fast = relaxation_stress(V0, p, t)
    assert np.max(np.abs(fast / r.sigma_at(t) - 1)) < 2e-7
    with pytest.raises(RelaxationEnded, match="impasse") as info:
        relaxation_stress(V0, p, t, at_fold="stop")
    assert isinstance(info.value, sb.SolverError) and info.value.event == "impasse"
    assert info.value.t_hat == pytest.approx(r.jumps[0].t_hat, rel=1e-6)


def test_relaxation_stress_runaway():
    # runaway stays a runaway (base set, gamma_hat = 0, V0 = 9 past the maximum)
    with pytest.raises(RelaxationEnded, match="runaway"):
        relaxation_stress(9.0, sb.StrongBondParams(gamma_hat=0.0), np.array([0.0, 1.0]))
    r = sb.relax(9.0, sb.StrongBondParams(gamma_hat=0.0))
    assert r.event == "runaway" and "softbond simulate" in r.message


def _max_deviation(kappa, p, t_max=5.0):
    """max over t̂ in [0, t_max] of |σ̂_sim - σ̂c|/σ̂0 for a stop from steady sliding at 5."""
    r = sb.relax(V0, p, t_end=t_max)
    # the cohort solver itself (the hybrid would hand over to the quasi-steady law)
    sim = sb.simulate([sb.hold(t_max / kappa)], p, kappa=kappa, initial="steady",
                      initial_V_hat=V0, method="direct")
    t = np.clip(sim.t_relax, 0.0, t_max)
    assert sim.t_relax[-1] == pytest.approx(t_max, rel=1e-9)
    return float(np.max(np.abs(sim.sigma_hat - r.sigma_at(t))) / r.sigma0_hat), sim


def test_full_model_approaches_the_jump_continued_curve():
    # the time-dependent model (Eq 3, an independent solver) passes the fold smoothly;
    # as kappa falls it comes closer to the jump-continued quasi-steady curve (the
    # table down to 1e-4: examples/fold_convergence.py)
    p = FOLD_SETS["u_s=0.3"]
    d2, _ = _max_deviation(1e-2, p)
    d3, sim = _max_deviation(1e-3, p)
    assert d3 < d2 / 2.5
    # after the fold the creep velocity has dropped to about V_c (not stuck at V_b)
    (j,) = sb.relax(V0, p, t_end=5.0).jumps
    late = sim.t_relax > 3 * j.t_hat
    assert np.max(sim.V_hat[late]) < 0.5 * j.V_before


@pytest.mark.slow
def test_full_model_within_1p5_percent_at_kappa_1e4():
    d4, _ = _max_deviation(1e-4, FOLD_SETS["u_s=0.3"])
    d3, _ = _max_deviation(1e-3, FOLD_SETS["u_s=0.3"])
    assert d4 < 0.015 and d4 < d3 / 2.5


def test_fit_across_a_fold_recovers_the_generating_values():
    # synthetic relaxation (exact engine) for u_s = 0.3 through its fold at t ≈ 2.5 s,
    # 1% noise, fitted through the relaxation front (before the jump every trial ended in an
    # impasse and was rejected)
    from softbond.fitting import fit, model_stress
    from softbond.inputs.data import RelaxationData

    p = FOLD_SETS["u_s=0.3"]
    truth = {**p.to_dict(), "sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
    v0 = V0 * truth["V_star"]
    t = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])  # s; t* = 31.7 s
    clean = model_stress("relaxation", t, truth, v0, engine="exact")
    rng = np.random.default_rng(7)
    d = RelaxationData(t, clean * (1 + 0.01 * rng.standard_normal(clean.size)), 0.01 * clean,
                       V0=v0)
    free = ("sigma_star", "V_star", "u_ws")
    start = {n: truth[n] * (1.2 if i % 2 == 0 else 0.8) for i, n in enumerate(free)}
    r = fit(d, free, params=p, values={"K_b": 230e3, **start})
    assert r.success and not r.flags
    for n in free:
        assert abs(r.values[n] - truth[n]) < 3 * r.stderr[n], (n, r.values[n], r.stderr[n])
    assert abs(r.chisqr - r.nfree) < 4 * math.sqrt(2 * r.nfree)
