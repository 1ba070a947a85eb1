"""The parametric study's numbers and verdicts, against an independent route.

Reference: the steady law from direct quadrature of its definition
(docs/model.md M4-M6: elementary survival, scipy.quad, no E1/G1), the fold
and its jump by root finding on that law, and the relaxation time by the
by-parts quadrature (M15) of g = F/V along both branches, tabulated and
integrated by a cubic spline. The decay constant c also has a closed form at
rest (M11). Nothing here calls relax() to make a reference value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq, minimize_scalar

import softbond as sb
from softbond.paper import (
    FAILS,
    FIG1_C_TOLERANCE,
    HOLDS,
    LATE_TIME,
    NOT_CHECKABLE,
    PARTLY,
    T_END,
    gelatin_figure,
    gelatin_report_markdown,
    paper_figures,
    report_markdown,
)

# -- independent reference -----------------------------------------------------------

def steady_ref(v: float, p: sb.StrongBondParams) -> float:
    """σ̂0(V̂) = V̂ ∫ â g / (1 + ∫ g), g from the elementary survival (M4)."""
    u_s_tau = p.u_s * p.tau_ws
    lam, t, g_ = p.lambda_ws, p.t_wsw, p.gamma_hat

    def h_weak(a):
        return p.u_w * math.exp(-g_ * v) * math.expm1(v * a) / v

    h_t = h_weak(t)

    def h_strong(a):
        x = v * (a - t) / lam
        if x > 700:
            return math.inf
        return h_t + u_s_tau * math.exp(-g_ * v / lam) * lam / v * math.exp(v * t / lam) \
            * math.expm1(x)

    def surv(h):
        return math.exp(-h) if h < 745 else 0.0

    opts = dict(epsabs=0.0, epsrel=1e-12, limit=400)
    i_w = quad(lambda a: surv(h_weak(a)), 0, t, **opts)[0] if t > 0 else 0.0
    j_w = quad(lambda a: a * surv(h_weak(a)), 0, t, **opts)[0] if t > 0 else 0.0
    i_s = quad(lambda a: surv(h_strong(a)), t, math.inf, **opts)[0]
    j_s = quad(lambda a: a * surv(h_strong(a)), t, math.inf, **opts)[0]
    return v * (j_w + j_s) / (1 + i_w + i_s)


def c_rest(p: sb.StrongBondParams) -> float:
    """c = Ĵ0/(1 + Î0) at rest, closed form (M11)."""
    k, u, t = p.u_s * p.tau_ws, p.u_w, p.t_wsw
    e = math.exp(-u * t)
    i0 = (1 - e) / u + e / k
    j0 = (1 - e * (1 + u * t)) / u**2 + e * (t / k + 1 / k**2)
    return j0 / (1 + i0)


class Reference:
    """Jump-continued quasi-steady relaxation from V̂0, by quadrature (M15-M16)."""

    def __init__(self, v0: float, p: sb.StrongBondParams, w_min: float = -30.0):
        self.p, self.c = p, c_rest(p)
        F = self.F = lambda w: steady_ref(math.exp(w), p)
        w0 = math.log(v0)
        self.sigma0 = F(w0)
        # scan the law for a fold below V̂0 (a local minimum after a maximum)
        ws = np.linspace(math.log(1e-3), w0, 90)
        fs = np.array([F(w) for w in ws])
        self.jump = None
        mins = [i for i in range(1, len(ws) - 1) if fs[i] < fs[i - 1] and fs[i] <= fs[i + 1]]
        if mins:
            i = mins[-1]
            wb = minimize_scalar(F, bounds=(ws[i - 1], ws[i + 1]), method="bounded",
                                 options={"xatol": 1e-12}).x
            fb = F(wb)
            k = max(j for j in range(i) if fs[j] > fb and fs[j] >= fs[j + 1])  # the maximum
            lo = next(j for j in range(k, -1, -1) if fs[j] < fb)
            wc = brentq(lambda w: F(w) - fb, ws[lo], ws[k], xtol=1e-14)
            self.jump = (wb, wc, fb)
        def g(w):
            return F(w) * math.exp(-w)

        self.branches = []
        t_start, top = 0.0, w0
        ends = [(self.jump[0], self.jump[1])] if self.jump else []
        for bottom, next_top in [*ends, (w_min, None)]:
            n = 120 if next_top is not None else 260
            grid = np.linspace(bottom, top, n)
            spl = CubicSpline(grid, [g(w) for w in grid])
            self.branches.append((bottom, top, t_start, spl))
            t_start = t_start + spl(top) - spl(bottom) + spl.integrate(bottom, top)
            if next_top is not None:
                self.t_jump = t_start
                top = next_top

    def _t(self, w: float) -> float:
        for bottom, top, t0, spl in self.branches:
            if bottom <= w <= top:
                return float(t0 + spl(top) - spl(w) + spl.integrate(w, top))
        raise ValueError(w)

    def sigma(self, t: float) -> float:
        for bottom, top, t0, spl in self.branches:
            if t0 <= t <= self._t(bottom):
                w = brentq(lambda w: self._t(w) - t, bottom, top, xtol=1e-13)
                return float(spl(w) * math.exp(w))
        raise ValueError(t)

    def time_to(self, fraction: float) -> float:
        target = fraction * self.sigma0
        for bottom, top, _t0, spl in self.branches:
            if spl(bottom) * math.exp(bottom) <= target <= spl(top) * math.exp(top):
                w = brentq(lambda w, s=spl: s(w) * math.exp(w) - target, bottom, top,
                           xtol=1e-13)
                return self._t(w)
        raise ValueError(fraction)


# -- tests ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def figs():
    return paper_figures(n=60)


def test_every_curve_runs_to_the_end(figs):
    assert [f.number for f in figs] == [1, 2, 3, 4, 5, 6]
    curves = [r for f in figs for r in f.results]
    assert len(curves) == 16
    for r in curves:
        assert r.event == "completed" and r.t_hat[-1] == pytest.approx(T_END)
        assert np.all(np.diff(r.sigma_hat) <= 0)
    # the fold sets of Figs 2-5 jump (docs/model.md §9); the base set does not
    jumped = {lab for f in figs for lab, r in zip(f.labels, f.results, strict=True)
              if r.jumps}
    assert jumped == {"u_s=0.3", "u_s=0.1", "t_wsw=1", "t_wsw=1.5", "tau_ws=0.1",
                      "tau_ws=0.3", "lambda_ws=4"}


def test_decay_constants_against_the_rest_closed_form(figs):
    for f in figs:
        for r in f.results:
            assert r.decay_constant == pytest.approx(c_rest(r.params), rel=1e-12)
    c = {f.number: [c_rest(r.params) for r in f.results] for f in figs}
    assert c[2][0] < c[2][1] < c[2][2]          # grows as u_s falls
    assert c[3][0] > c[3][1] > c[3][2]          # falls as t_wsw rises
    assert c[4][0] > c[4][1] > c[4][2]          # falls as tau_ws rises: Fig 4 fails
    assert c[5][0] == c[5][1] == c[5][2]        # lambda_ws does not enter at rest
    assert c[6][0] == pytest.approx(0.5, abs=1e-15)  # weak bonds: 1/(u_w (1 + u_w))


@pytest.mark.parametrize("fig, curve", [(2, 1), (2, 2), (3, 0), (4, 0)])
def test_fold_jump_against_root_finding(figs, fig, curve):
    r = figs[fig - 1].results[curve]
    ref = Reference(5.0, r.params)
    wb, wc, fb = ref.jump
    (j,) = r.jumps
    assert j.V_before == pytest.approx(math.exp(wb), rel=1e-6)
    assert j.V_after == pytest.approx(math.exp(wc), rel=1e-8)
    assert j.sigma_hat == pytest.approx(fb, rel=1e-9)
    assert j.t_hat == pytest.approx(ref.t_jump, rel=1e-6)


def _independent(figs):
    """Per figure, the numbers the verdict rests on, by the reference route."""
    out = {}
    for f in figs[1:5]:
        refs = [Reference(r.V0_hat, r.params) for r in f.results]
        out[f.number] = {"late": [x.sigma(LATE_TIME) for x in refs],
                         "t10": [x.time_to(0.1) for x in refs]}
    return out


@pytest.fixture(scope="module")
def reference(figs):
    return _independent(figs)


@pytest.mark.slow
def test_verdicts_follow_the_independent_numbers(figs, reference):
    late = {k: v["late"] for k, v in reference.items()}
    t10 = {k: v["t10"] for k, v in reference.items()}
    c = {f.number: [c_rest(r.params) for r in f.results] for f in figs}
    expect = {
        2: HOLDS if late[2][0] < late[2][1] < late[2][2] and c[2][0] < c[2][2] else FAILS,
        3: HOLDS if late[3][0] > late[3][1] > late[3][2] and c[3][0] > c[3][2] else FAILS,
        4: HOLDS if t10[4][0] < t10[4][1] < t10[4][2] and c[4][0] < c[4][2] else FAILS,
        5: HOLDS if t10[5][0] < t10[5][1] < t10[5][2] else FAILS,
    }
    assert expect == {2: HOLDS, 3: HOLDS, 4: FAILS, 5: HOLDS}
    for n, verdict in expect.items():
        assert figs[n - 1].verdict == verdict, figs[n - 1].finding
    # Fig 1: "the same level" holds (one c), "non-zero" does not; Fig 6 decays to zero
    assert figs[0].verdict == PARTLY and figs[5].verdict == HOLDS


def test_reported_numbers_against_the_independent_route(figs, reference):
    for n, vals in reference.items():
        for r, late, t10 in zip(figs[n - 1].results, vals["late"], vals["t10"], strict=True):
            assert float(r.sigma_at(LATE_TIME)) == pytest.approx(late, rel=2e-6)
            assert r.time_to_fraction(0.1) == pytest.approx(t10, rel=2e-7)


def test_fig1_and_fig6_tails_against_the_independent_route(figs):
    # Fig 1: one c; the tails' amplitudes C = σ e^{t/c} deep in the tail agree
    for r in figs[0].results:
        ref = Reference(r.V0_hat, r.params)
        t = 30.0
        assert r.tail_amplitude == pytest.approx(ref.sigma(t) * math.exp(t / ref.c), rel=1e-5)
    w = Reference(5.0, sb.StrongBondParams.weak_bond(), w_min=-60.0)
    assert w.sigma(LATE_TIME) / w.sigma0 < 1e-3
    assert float(figs[5].results[0].sigma_at(LATE_TIME)) == pytest.approx(
        w.sigma(LATE_TIME), rel=1e-5)


def test_report_says_each_thing_once(figs):
    text = report_markdown(figs)
    assert text.startswith("# The paper's Figs 1-7")
    assert text.count("*Verdict*") == 6
    assert "cannot be judged" not in text
    assert text.count("No non-zero residual stress") == 1
    assert text.count("jumps at constant stress") == 1
    for f in figs:
        assert f"**{f.verdict}**" in text and f.headline in text


def test_gamma_zero_runs_away_and_says_why():
    figs = paper_figures(0.0, n=10)
    for f in figs:
        assert f.verdict == "not shown" and f.runaways == f.labels and not f.relaxed
        assert f.finding.startswith("all curves run away: " + ", ".join(f.labels))
    text = report_markdown(figs, 0.0)
    assert text.count("**Runaways.**") == 1 and "softbond simulate" in text
    assert "velocity-weakening branch" in text and "16 of the 16 curves" in text
    # the base set's maximum of σ̂0 (at V̂ ≈ 4.50, below V̂0 = 5) is named
    p = sb.StrongBondParams(gamma_hat=0.0)
    v_max = minimize_scalar(lambda w: -steady_ref(math.exp(w), p), bounds=(1.0, 1.7),
                            method="bounded", options={"xatol": 1e-10}).x
    assert f"{math.exp(v_max):.4g}" in figs[0].finding


def test_fig1_headline_gives_the_measured_spread_and_the_rule_the_checked_tolerance(figs):
    # the amplitudes C = σ e^{t/c} deep in the tail, by the reference route
    amps = []
    for r in figs[0].results:
        ref = Reference(r.V0_hat, r.params)
        amps.append(ref.sigma(30.0) * math.exp(30.0 / ref.c))
    spread = max(amps) / min(amps) - 1
    assert 0.01 < spread < FIG1_C_TOLERANCE  # the verdict ("holds in part") rests on this
    f = figs[0]
    assert f"the amplitudes C differ by {spread:.1%}, within the rule's 10%" in f.headline
    assert "amplitudes C within 10% of one another" in f.rule
    assert FIG1_C_TOLERANCE == 0.1


def test_fig7_is_not_checkable_and_the_text_estimates_are_inconsistent():
    # the paper's molecular estimates (its text): tau_w ~ 1 µs, lambda_w ~ 1 nm,
    # N0 ~ 1e16 m^-2, M ~ 0.1 mN/m at room temperature, against its fitted
    # sigma* = 1.77 kPa and V* = 2.43e-4 m/s (Eqs 35, 41)
    from scipy.constants import k as k_B

    kT = k_B * 298.15
    sigma_mol = kT * 1e16 / 1e-9
    v_mol = kT / (1e-6 * 1e-9 * 1e-4)
    f_sigma, f_v = sigma_mol / 1770.0, v_mol / 2.43e-4
    assert 20 < f_sigma < 30 and 150 < f_v < 200
    g = gelatin_figure(n=20)
    assert g.verdict == NOT_CHECKABLE == "fit not checkable (data not tabulated)"
    assert g.headline == ("the molecular estimates in the text are inconsistent "
                          f"({f_sigma:.0f}× and {f_v:.0f}×, for σ* and V*)")
    assert g.verdict_row()[2:] == (g.verdict, g.headline)
    text = gelatin_report_markdown(g)
    assert f"**{NOT_CHECKABLE}**" in text and g.headline in text
    assert "does not hold" not in text
