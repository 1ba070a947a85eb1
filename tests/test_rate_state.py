"""softbond.rate_state and softbond.rsf: the RSF integrator, the fit of the full model's
velocity steps, and healing.

Reference values come from independent routes: the RSF steady state
σ_ss = σ_ref + (A - B) ln(V/V_ref) (algebra), the closed-form response of
the linearised RSF + spring to a small velocity step (derived below), a
second integrator on the untransformed variables (scipy's Radau), the
steady law's closed form (Eq 42) for A - B, and the independent solver's
healing threshold (MODEL.md, "Stability of steady sliding (notes)").
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import softbond as sb
from softbond.errors import ParameterError, SolverError
from softbond.rsf import (
    fit_steps,
    healing,
    healing_rate,
    peak_threshold,
    rsf_steady_stress,
    rsf_step,
    velocity_step,
)

LAWS = ("aging", "slip")


# -- the integrator ----------------------------------------------------------------

@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize(("A", "B", "D_c", "kappa", "ratio"), [
    (0.05, 0.03, 1.0, 0.1, math.e),      # strengthening, step up
    (0.05, 0.03, 2.0, 0.5, 0.1),         # strengthening, step down
    (0.02, 0.04, 1.0, 0.5, math.e),      # weakening, stiff enough: (B - A)/D_c = 0.02
])
def test_integrator_reaches_the_analytic_steady_state(law, A, B, D_c, kappa, ratio):
    V_ref = 1.3
    t = np.array([0.0, 1e4])
    s, V, theta = rsf_step(t, ratio * V_ref, A=A, B=B, D_c=D_c, kappa=kappa, V_ref=V_ref,
                           law=law, sigma_ref=0.2)
    ss = 0.2 + (A - B) * math.log(ratio)  # sigma_ss = sigma_ref + (A - B) ln(V/V_ref)
    assert s[0] == 0.2
    assert abs(s[-1] - ss) < 1e-10
    assert V[-1] == pytest.approx(ratio * V_ref, rel=1e-10)
    assert theta[-1] == pytest.approx(D_c / (ratio * V_ref), rel=1e-10)
    assert rsf_steady_stress(ratio * V_ref, A=A, B=B, V_ref=V_ref, sigma_ref=0.2) == \
        pytest.approx(ss, abs=1e-15)


def _linear_step(t, eps, A, B, D_c, kappa, V_ref):
    """Δσ(t) of the linearised RSF + spring after V_lp: V_ref -> V_ref e^eps.

    With φ = ln(V/V_ref), ψ = ln(V_ref θ/D_c), L = D_c/V_ref, k = κ V_ref, both
    state laws linearise to ψ' = -(φ + ψ)/L, and A φ' + B ψ' = k(ε - φ). In
    Laplace space Ψ = -Φ/(Ls + 1) and
    S(s) = kε (A L s + A - B) / (s P(s)),  P(s) = A L s² + (A - B + kL) s + k,
    so Δσ(t) = ε(A - B) + Σ_roots kε (A L r + A - B) e^{rt} / (r P'(r)).
    """
    L, k = D_c / V_ref, kappa * V_ref
    roots = np.roots([A * L, A - B + k * L, k]).astype(complex)
    out = np.full(t.shape, eps * (A - B), dtype=complex)
    for r in roots:
        out += k * eps * (A * L * r + A - B) * np.exp(r * t) / (r * (2 * A * L * r +
                                                                      A - B + k * L))
    return out.real


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize(("A", "B", "D_c", "kappa"), [
    (0.05, 0.03, 1.0, 0.1),    # real roots
    (0.02, 0.04, 1.0, 0.03),   # weakening, kappa above (B - A)/D_c = 0.02: damped oscillation
    (0.1, 0.12, 3.0, 0.5),
])
def test_small_step_matches_the_linearised_response(law, A, B, D_c, kappa):
    V_ref, eps = 0.7, 1e-6
    t = np.linspace(0.0, 200.0, 801)
    s, _, _ = rsf_step(t, V_ref * math.exp(eps), A=A, B=B, D_c=D_c, kappa=kappa,
                       V_ref=V_ref, law=law, atol=1e-18)
    ref = _linear_step(t, eps, A, B, D_c, kappa, V_ref)
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(s - ref)) / scale < 1e-4


@pytest.mark.parametrize("law", LAWS)
def test_integrator_against_radau_on_v_theta_sigma(law):
    """A finite step, against scipy's Radau on (σ, θ) with V from the friction law."""
    from scipy.integrate import solve_ivp

    A, B, D_c, kappa, V_ref, V_lp = 0.05, 0.04, 1.5, 0.2, 1.0, 10.0

    def rhs(_t, y):
        sig, th = y
        V = V_ref * math.exp((sig - B * math.log(V_ref * th / D_c)) / A)
        dth = 1 - V * th / D_c if law == "aging" else -(V * th / D_c) * math.log(V * th / D_c)
        return [kappa * (V_lp - V), dth]

    t = np.linspace(0, 60, 121)
    ref = solve_ivp(rhs, (0, 60), [0.0, D_c / V_ref], method="Radau", t_eval=t, rtol=1e-11,
                    atol=1e-13)
    assert ref.success
    s, _, theta = rsf_step(t, V_lp, A=A, B=B, D_c=D_c, kappa=kappa, V_ref=V_ref, law=law)
    assert np.max(np.abs(s - ref.y[0])) < 1e-7
    assert np.max(np.abs(theta / ref.y[1] - 1)) < 1e-6


def test_integrator_is_thread_safe():
    """Eight problems at once in threads give what each gives alone (the fits of
    a sweep may run in threads)."""
    from concurrent.futures import ThreadPoolExecutor

    t = np.linspace(0.0, 100.0, 200)
    cases = [{"A": 0.05 + 0.01 * i, "B": 0.03, "D_c": 1.0 + i, "kappa": 0.1, "V_ref": 1.0,
              "law": LAWS[i % 2]} for i in range(8)]
    alone = [rsf_step(t, math.e, **c)[0] for c in cases]
    with ThreadPoolExecutor(8) as ex:
        together = list(ex.map(lambda c: rsf_step(t, math.e, **c)[0], cases * 3))
    for i, s in enumerate(together):
        assert np.array_equal(s, alone[i % 8])


def test_integrator_refuses_bad_input_and_says_when_it_runs_away():
    kw = {"A": 0.05, "B": 0.03, "D_c": 1.0, "kappa": 0.1, "V_ref": 1.0}
    with pytest.raises(ParameterError, match="state law"):
        rsf_step([0, 1], 2.0, law="ageing", **kw)
    with pytest.raises(ParameterError, match="increasing"):
        rsf_step([0, 2, 1], 2.0, **kw)
    with pytest.raises(ParameterError, match="A"):
        rsf_step([0, 1], 2.0, **{**kw, "A": 0.0})
    # strongly weakening, far below the RSF critical stiffness (B - A)/D_c = 2: runaway
    with pytest.raises(SolverError, match="ran away"):
        rsf_step(np.linspace(0, 1e4, 50), 10.0, A=1e-3, B=2.0, D_c=1.0, kappa=1e-4,
                 V_ref=1.0, law="aging")


# -- the fit of the full model's steps ---------------------------------------------

@pytest.fixture(scope="module")
def base_steps():
    p = sb.preset("base")  # gamma_hat = 0.1895: velocity strengthening at V_hat = 1
    return p, [velocity_step(p, 1.0, r, 0.1) for r in (math.e, 1 / math.e)]


@pytest.mark.parametrize("law", LAWS)
def test_fit_a_minus_b_is_the_steady_secant_slope(base_steps, law):
    p, steps = base_steps
    for s in steps:
        assert s.settle_error < 1e-3
        f = fit_steps([s], law, 0.1, with_profiles=False)
        secant = (sb.steady_stress(s.V_after, p) - sb.steady_stress(1.0, p)) / math.log(s.ratio)
        assert f.A_minus_B == pytest.approx(secant, rel=0.01)
        assert f.A > 0 and f.D_c > 0
        assert f.rms < 0.05 * abs(s.steady_change)


@pytest.mark.slow
def test_small_steps_give_a_minus_b_equal_to_the_steady_slope():
    """Up and down by 5%: A - B -> V dsigma0/dV (the secant's curvature cancels
    between the two)."""
    p = sb.preset("base")
    V = 1.0
    steps = [velocity_step(p, V, r, 0.1, n_points=200) for r in (1.05, 1 / 1.05)]
    f = fit_steps(steps, "aging", 0.1, with_profiles=False)
    # V dsigma0/dV by a central difference of the closed form, independent of the
    # package's Richardson slope
    h = 1e-4
    slope = (sb.steady_stress(V * math.exp(h), p) - sb.steady_stress(V * math.exp(-h), p)) / (
        2 * h)
    assert f.A_minus_B == pytest.approx(slope, rel=0.01)
    assert V * sb.steady_stress_slope(V, p) == pytest.approx(slope, rel=1e-6)


@pytest.mark.slow
def test_profile_intervals_bracket_the_fit_and_cross_at_one(base_steps):
    _, steps = base_steps
    f = fit_steps(steps[:1], "aging", 0.1)
    for name, prof in zip(("A", "B", "D_c"), f.profiles, strict=True):
        best = getattr(f, name)
        lo, hi = f.intervals[name][1]
        lo2, hi2 = f.intervals[name][2]
        assert lo2 <= lo < best < hi <= hi2
        # the profile itself crosses delta chi2 = 1 at the interval's ends
        v, d = np.asarray(prof.values), np.asarray(prof.delta_chisqr)
        for end, side in ((lo, v < best), (hi, v > best)):
            order = np.argsort(v[side])
            assert np.interp(end, v[side][order], d[side][order]) == pytest.approx(1.0, abs=0.15)


@pytest.mark.slow
def test_rate_state_result_table_si_and_law_comparison():
    exp = sb.experiment("gelatin-5pct")
    r = sb.rate_state(exp.params, 1.5, 0.1, steps=(math.e,), system=exp.system,
                      kappa_c=0.02, profiles=False)
    assert r.better_law in LAWS
    chi = {f.law: f.chisqr for f in r.fits}
    assert chi[r.better_law] == min(chi.values())
    assert len(repr(r).splitlines()) <= 15
    cols = r.columns()
    s = exp.system
    assert np.allclose(cols["A_Pa"], cols["A"] * s.sigma_star)
    assert np.allclose(cols["D_c_m"], cols["D_c"] * s.V_star * s.tau_w)  # tau_w = 1 us
    assert np.allclose(cols["critical_stiffness_over_kappa_c"],
                       (cols["B"] - cols["A"]) / cols["D_c"] / 0.02)
    data = json.loads(r.to_json())
    assert data["metadata"]["regime"] == r.regime
    assert r.to_csv().splitlines()[0].startswith("law,step_ratio,A,")


def test_rate_state_refuses_bad_arguments():
    with pytest.raises(ParameterError, match="steps"):
        sb.rate_state(None, 1.0, 0.1, steps=(1.0,))
    with pytest.raises(ParameterError, match="state law"):
        sb.rate_state(None, 1.0, 0.1, laws=("rate",))
    with pytest.raises(ParameterError, match="kappa"):
        sb.rate_state(None, 1.0, -1.0)
    with pytest.raises(ParameterError, match="system"):
        sb.rate_state(None, 1.0, 0.1, system="gelatin")


# -- healing -------------------------------------------------------------------------

def test_healing_rate_is_the_slope_over_holds_with_a_peak():
    t = np.array([10.0, 100.0, 1000.0, 1e4])
    y = 0.01 + 0.003 * np.log10(t)
    assert healing_rate(t, y, [True] * 4) == pytest.approx(0.003, rel=1e-12)
    bumped = y + np.array([5.0, 0, 0, 0])  # a hold without a peak does not count
    assert healing_rate(t, bumped, [False, True, True, True]) == pytest.approx(0.003)
    assert math.isnan(healing_rate(t, y, [False, False, True, False]))


@pytest.mark.slow
def test_no_peak_threshold_of_the_base_set_matches_the_independent_solver():
    """MODEL.md: base set at V_hat = 1, holds 10-1000 tau_w: peaks need kappa
    above about 1.3e-3 (an independent solver)."""
    p = sb.preset("base")
    holds = (10.0, 100.0, 1000.0)
    lo, hi = peak_threshold(p, 1.0, holds, bracket=(1e-3, 2e-3), rtol=0.05)
    assert 1.15e-3 < lo < hi < 1.45e-3


@pytest.mark.slow
def test_healing_peaks_grow_with_hold_and_kappa():
    p = sb.preset("base")
    r = healing(p, 1.0, [1e-3, 1e-2, 0.1], hold_times=(1.0, 10.0, 100.0), threshold=False)
    assert not r.interior_peak[0].any() and r.interior_peak[2].all()
    pk = r.peak_minus_steady
    assert np.all(np.diff(pk[2]) > 0)          # longer hold, higher peak
    assert np.all(pk[2] > pk[1])               # stiffer block, higher peak
    assert math.isnan(r.healing_rate[0]) and r.healing_rate[2] > 0
    assert len(repr(r).splitlines()) <= 15
    assert r.columns()["kappa"].size == 9


@pytest.mark.slow
def test_a_step_that_stick_slips_is_warned_about():
    """Velocity weakening (gamma_hat = 0 past its maximum) on a soft block: steady
    sliding is unstable as kappa -> 0 where dsigma0/dV < 0 (MODEL.md), so the step
    does not settle, and the fit's data say so."""
    p = sb.preset("base").replace(gamma_hat=0.0)
    assert sb.steady_stress_slope(10.0, p) < 0
    with pytest.warns(sb.SoftbondWarning, match="stick-slip"):
        velocity_step(p, 10.0, math.e, 0.005)
