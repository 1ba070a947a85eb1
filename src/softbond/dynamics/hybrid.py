"""The hybrid solver: the cohort population where it is out of quasi-steady
state, the quasi-steady law where Eq 5 says that is valid.

Why it is safe
--------------
With time in τ_w the block changes the stress at dσ̂/dt̂ = κ(V̂_p - V̂c), so
the velocity moves at a rate O(κ) and Eq 5's ratio ε (see
:func:`~softbond.dynamics.quasi_steady_validity`) is O(κ) except near a fold
(F'(V̂) → 0) and in the first bond lifetimes after the population is put out of
steady state (loading an empty contact, say). Where ε is small the
population is its steady age distribution at the current velocity to first
order in ε, so σ̂ = F(V̂) = σ̂0(V̂) (Eq 42) and the block obeys

.. math::

    F'(\\hat V)\\,\\frac{d\\hat V}{d\\hat t_{relax}} = \\hat V_p - \\hat V,
    \\qquad \\hat t_{relax} = κ\\hat t,

one ordinary differential equation whose cost does not depend on κ (for a
hold, V̂_p = 0, it is the quasi-steady relaxation of Eqs 43-45).

Error estimate
--------------
Let δ(t̂) = σ̂ - F(V̂c) be the stress lag of the full population behind its
steady state (first order in ε: δ ≈ r(V̂) ε). If the quasi-steady solution
starts from the full model's stress, their difference e obeys
de/dt̂_relax = -(e - δ)/F'(V̂): it relaxes towards δ and never exceeds
sup |δ| over the past. The solver measures δ and ε on the cohort solution
just before it hands over (so δ includes the cohort solver's own
discretisation error against the closed form), takes r = |δ|/ε from there,
predicts the lag r ε(t̂) along the quasi-steady solution and reports

    error_sigma_hat(t̂) = 2 · sup_{s ≤ t̂} max(|δ_switch|, r ε(s)),

the factor 2 covering the change of r with V̂. It hands back to the cohort
solver (the population rebuilt as the steady age distribution at V̂) when
the predicted lag would exceed the tolerance or ε exceeds 0.05 (a fold
ahead). The estimate is compared with the direct method in
``tests/test_dynamics.py`` and ``benchmarks/bench_dynamics.py``.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SolverError
from ..inputs.params import StrongBondParams
from ..steady import (
    closed_form_slope,
    closed_form_stress,
    steady_state,
    steady_stress,
    steady_stress_slope,
    survival_log,
)
from .validity import quasi_steady_validity

#: safety factor on the predicted lag in the reported error estimate
SAFETY = 1.5
#: largest Eq 5 ratio at which the quasi-steady law is used
EPS_MAX = 0.05
#: velocities below this are treated as at rest in the law's tables
_V_FLOOR = 1e-9


def lag_coefficient(V: float, p: StrongBondParams, n: int = 2000) -> float:
    """First-order κ-expansion: σ̂ - σ̂0(V̂) = Φ(V̂) dV̂/dt̂ + O((dV̂/dt̂)²).

    A population that has seen the velocity history V̂(t̂ - s) = V̂ - V̂' s
    (V̂' = dV̂/dt̂, t̂ in τ_w) differs from the steady one at V̂ in three ways,
    each linear in V̂': a cohort of age â carries the stretch
    V̂â - V̂'â²/2; its force at age b̂ was lower by V̂'(âb̂ - b̂²/2) - γ̂V̂'(â - b̂),
    so ln g changes by V̂' ∫0^â k(b̂)/λ(b̂) [(âb̂ - b̂²/2) - γ̂(â - b̂)] db̂
    (k the steady rupture rate, λ = 1 weak, λ_ws strong); and it was born
    at the rate 1 - N(t̂ - â) = 1 - N + N_ss'(V̂) V̂' â. Integrating
    σ̂ = ∫ n̂ ΔL̂ dâ and N = ∫ n̂ dâ to first order gives Φ; dimensionless·τ_w.
    """
    k1, lam, g, t = p.weak_rest_rate, p.lambda_ws, p.gamma_hat, p.t_wsw
    cand = np.geomspace(1.0, 1e30, 171)
    below = np.flatnonzero(survival_log(V, cand, p) <= math.log(1e-18))
    if not below.size:  # bonds outlive 1e30 tau_w at V: no steady state to lag behind
        return math.inf  # (the hand-over's tests then never pass)
    a_end = float(cand[below[0]])
    if math.isfinite(t) and 0 < t < a_end:
        a = np.unique(np.concatenate([np.linspace(0, t, n // 2), np.linspace(t, a_end, n // 2)]))
        strong = a > t
        strong[np.searchsorted(a, t)] = False
    else:
        a = np.linspace(0, a_end, n)
        strong = np.zeros(a.size, bool)
    lnk = np.where(strong, p.log_strong_rest_rate + (V * a - g * V) / lam,
                   math.log(k1) + V * a - g * V)
    k_lam = np.exp(np.minimum(lnk, 700.0)) / np.where(strong, lam, 1.0)

    def cum(y):
        return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(a))])

    def total(y):
        return float(np.trapezoid(y, a))

    dlng = a * cum(k_lam * (a - g)) - cum(k_lam * (0.5 * a * a - g * a))
    g0 = np.exp(survival_log(V, a, p))
    I0, J0, S2 = total(g0), total(a * g0), total(a * a * g0)
    # g0 dlng where the cohort survives (where it does not, e^700-sized rates can make
    # dlng infinite, and 0·inf would be NaN)
    g0_dlng = np.multiply(g0, dlng, out=np.zeros_like(g0), where=g0 > 0)
    P0, P1 = total(g0_dlng), total(a * g0_dlng)
    B0 = 1.0 / (1.0 + I0)
    h = 1e-4 * max(V, 1e-6)
    Ns = steady_state(np.array([V + h, max(V - h, 0.0)]), p).bonds
    dN = float(Ns[0] - Ns[1]) / (V + h - max(V - h, 0.0))
    delta_N = (dN * J0 + B0 * P0) / (1.0 + I0)
    return -V * J0 * delta_N + dN * V * S2 + B0 * V * P1 - 0.5 * B0 * S2


class QuasiSteadyLaw:
    """F = σ̂0, F', the bond fractions and Eq 5's velocity factor at one
    parameter set (dimensionless).

    Φ and Eq 5's factor L are tabulated on 161 velocities, ln V̂ evenly
    spaced, and interpolated linearly in ln V̂. A table entry is computed when
    an interpolation first needs it (Φ costs half a millisecond per velocity;
    a run usually visits a few decades of V̂, so most entries are never
    needed); the values are those of the whole table computed at once.
    :func:`quasi_steady_law` keeps recent laws for the next run.
    """

    def __init__(self, p: StrongBondParams, V_hi: float):
        if not (p.weak_rest_rate > 0 and (not math.isfinite(p.t_wsw) or p.strong_rest_rate > 0)):
            raise ParameterError("the bonds never rupture at rest (a rest rupture rate "
                                 "underflows to 0): no steady state to hand over to")
        self.p = p
        self._stress, self._slope = closed_form_stress(p), closed_form_slope(p)
        lv = np.linspace(math.log(_V_FLOOR), math.log(max(V_hi, 1.0) * 3.0), 161)
        self.lnV = lv
        self._lnV_list = lv.tolist()
        self.V_nodes = np.exp(lv)
        # ε = |dV̂/dt̂| L(V̂): the velocity factor of quasi_steady_validity
        self.L_tab = np.full(lv.size, np.nan)
        self.Phi_tab = np.full(lv.size, np.nan)
        st = steady_state(self.V_nodes, p)
        self.life_tab = np.asarray(st.sigma_hat) / self.V_nodes / np.asarray(st.bonds)

    def F(self, V):
        """σ̂0(V̂) (Eq 42), dimensionless: a float or a 1-D array."""
        return self._trusted(V, self._stress, steady_stress)

    def dF(self, V):
        """dσ̂0/dV̂, dimensionless: a float or a 1-D array."""
        return self._trusted(V, self._slope, steady_stress_slope)

    def _trusted(self, V, fast, checked):
        """*fast* (the unchecked closed form) at finite V̂ > 0 where its values are
        finite (the solver's own velocities, once or twice a step: the checks of
        *checked*, the public function, would cost five times the law); *checked*
        otherwise, which says what is wrong."""
        v = np.asarray(V, dtype=np.float64)
        if v.ndim <= 1 and v.size and bool(np.all((v > 0) & (v < math.inf))):
            out = fast(np.atleast_1d(v))
            if bool(np.all(np.isfinite(out))):
                return float(out[0]) if v.ndim == 0 else out
        return checked(V, self.p)

    def L(self, V):
        return self._interp(V, self.L_tab)

    def Phi(self, V):
        """The stress lag per unit acceleration, δ = Φ(V̂) dV̂/dt̂ (τ_w)."""
        return self._interp(V, self.Phi_tab)

    def _interp(self, V, tab):
        """Linear interpolation of *tab* in ln V̂, its entries filled on demand."""
        x = np.log(np.maximum(V, _V_FLOOR))
        # the entries the interpolation reads: the two nodes around each x
        if np.ndim(x) == 0:  # (the switch's tests, once per step: no array work)
            j = min(max(bisect.bisect_right(self._lnV_list, x) - 1, 0), self.lnV.size - 2)
            if math.isnan(tab[j]) or math.isnan(tab[j + 1]):
                self._fill(tab, np.array([j, j + 1]))
            return np.interp(x, self.lnV, tab)
        j = np.clip(np.searchsorted(self.lnV, x, side="right") - 1, 0, self.lnV.size - 2)
        need = np.unique(np.concatenate([np.ravel(j), np.ravel(j) + 1]))
        missing = need[np.isnan(tab[need])]
        if missing.size:
            self._fill(tab, missing)
        return np.interp(x, self.lnV, tab)

    def _fill(self, tab, idx) -> None:
        v = self.V_nodes[idx]
        # (a hazard that overflows at old ages means survival 0 there: no warning)
        with np.errstate(over="ignore", under="ignore"):
            if tab is self.L_tab:
                tab[idx] = quasi_steady_validity(v, np.ones(v.size), self.p)
            else:
                tab[idx] = [lag_coefficient(x, self.p) for x in v]

    def lifetime(self, V: float) -> float:
        """Mean bond age at steady sliding, τ_w: σ̂0/(V̂ N) (tabulated)."""
        return float(np.interp(math.log(max(V, _V_FLOOR)), self.lnV, self.life_tab))

    def invert(self, sigma: float, V_guess: float) -> float | None:
        """V̂ on the rising branch through V_guess with F(V̂) = σ̂ (Newton in
        ln V̂), or None."""
        if not (sigma > 0 and V_guess > 0):
            return None
        u = math.log(V_guess)
        for _ in range(60):
            V = math.exp(u)
            f = float(self.F(V)) - sigma
            d = float(self.dF(V)) * V
            if not d > 0:
                return None
            du = max(min(-f / d, 1.0), -1.0)
            u += du
            if abs(du) < 1e-13:
                return math.exp(u)
        return None


@functools.lru_cache(maxsize=16)
def quasi_steady_law(p: StrongBondParams, V_hi: float) -> QuasiSteadyLaw:
    """The :class:`QuasiSteadyLaw` of *p* up to V_hi, kept for the next run at
    the same parameters (a slide-hold-slide series runs one per hold)."""
    return QuasiSteadyLaw(p, V_hi)


@dataclass
class QSPhase:
    """Rows of one quasi-steady phase and why it ended."""

    t: np.ndarray      # τ_w
    V: np.ndarray
    sigma: np.ndarray
    N: np.ndarray
    Ns: np.ndarray
    lag: np.ndarray    # predicted lag r ε (before the running sup)
    ended: str         # "end" (the leg's end) or "invalid" (hand back)
    dense: QSDense | None = None  # V̂ between the rows (None: a phase of one point)


@dataclass(frozen=True)
class QSDense:
    """V̂(t̂) on one quasi-steady phase from t0 to t1 (τ_w): the integrator's own
    dense output (DOP853's 7th-order interpolant, rtol 1e-10) in s = κ t̂, of
    ln V̂ in a hold and of V̂ in a slide; :meth:`Simulation.sigma_at` reads it."""

    t0: float
    t1: float
    kappa: float
    sol: object        # scipy's OdeSolution
    log_state: bool

    def V(self, t: np.ndarray) -> np.ndarray:
        y = np.asarray(self.sol(self.kappa * t))[0]
        return np.exp(y) if self.log_state else np.maximum(y, 0.0)


def run_quasi_steady(law: QuasiSteadyLaw, kappa: float, t0: float, V0: float, Vp: float,
                     t_end: float, bias: float, tol_abs: float, n_min: int = 64) -> QSPhase:
    """Integrate F'(V̂) dV̂/dt̂_relax = V̂_p - V̂ from V̂0 at t̂0 (τ_w) until
    t_end, or until the error bound SAFETY |Φ dV̂/dt̂| + bias exceeds tol_abs
    or ε exceeds EPS_MAX."""

    def accel(V):  # dV̂/dt̂ (τ_w), inf at or past a fold
        dF = float(law.dF(V))
        return kappa * (Vp - V) / dF if dF > 0 else math.copysign(math.inf, Vp - V)

    # state: ln V̂ in a hold (V̂ decays exponentially), V̂ itself in a slide
    # (from V̂ ≈ 0 after a long hold ln V̂ would be stiff)
    log_state = Vp == 0.0

    def vel(y):
        if log_state:
            return math.exp(min(max(y, -690.0), 60.0))  # (a trial step may overshoot)
        return max(y, 0.0)

    def rhs(_s, y):
        V = vel(y[0])
        a = accel(V)
        if not math.isfinite(a):
            return [math.copysign(1e30, a)]
        return [a / (kappa * V) if log_state else a / kappa]

    def lag(V):
        a = accel(V)
        return abs(float(law.Phi(V)) * a) if math.isfinite(a) else math.inf

    def invalid(_s, y):
        V = vel(y[0])
        a = accel(V)
        if not math.isfinite(a):
            return 1.0
        e = abs(a) * float(law.L(V))
        return max((SAFETY * lag(V) + bias) / tol_abs, e / EPS_MAX) - 1.0

    invalid.terminal = True
    invalid.direction = 1.0
    from scipy.integrate import solve_ivp  # (lazy: scipy.integrate costs 0.3-0.9 s to import)

    s0, s1 = kappa * t0, kappa * t_end
    y0 = math.log(V0) if log_state else V0
    dense = None
    if invalid(s0, [y0]) > 0:
        ended, grid, V = "invalid", np.array([s0]), np.array([V0])
    else:
        sol = solve_ivp(rhs, (s0, s1), [y0], method="DOP853", rtol=1e-10,
                        atol=1e-12 * max(Vp, 1e-300) if not log_state else 1e-12,
                        events=invalid, dense_output=True)
        if sol.status < 0:
            raise SolverError(f"the quasi-steady law could not be integrated from t_hat = "
                              f"{t0:.6g} (V_hat = {V0:.6g}): {sol.message}")
        ended = "invalid" if sol.status == 1 else "end"
        s_stop = float(sol.t[-1])
        grid = np.union1d(sol.t, np.linspace(s0, s_stop, n_min))
        y = sol.sol(grid)[0]
        V = np.exp(y) if log_state else np.maximum(y, 0.0)
        V[0] = V0
        dense = QSDense(t0, t_end if ended == "end" else s_stop / kappa, kappa, sol.sol,
                        log_state)
    st = steady_state(V, law.p)
    acc = kappa * (Vp - V) / np.maximum(law.dF(V), 1e-300)
    lags = np.abs(law.Phi(V) * acc)
    t = grid / kappa
    t[0] = t0
    if ended == "end":
        t[-1] = t_end
    return QSPhase(t, V, np.asarray(st.sigma_hat, float), np.asarray(st.bonds, float),
                   np.asarray(st.strong_bonds, float), lags, ended, dense)


class _Switch:
    """Decides, after each cohort step, whether to hand over to the law."""

    def __init__(self, law: QuasiSteadyLaw, kappa: float, tol_abs: float, rec,
                 t: float, V: float, Vp: float):
        self.law, self.kappa, self.tol_abs, self.rec = law, kappa, tol_abs, rec
        # the hand-over found by the last test that passed: velocity, lag, bias
        self.V_q = self.lag = self.bias = 0.0
        self.reset(t, V, Vp)

    def reset(self, t: float, V: float, Vp: float) -> None:
        """A cohort spell starts at t (velocity V, puller at Vp): wait five
        bond lifetimes before the lag is measured (it takes about one to form)."""
        self.Vp = Vp
        self.next_check = t + 5.0 * self.law.lifetime(abs(V))
        self.spell_row = self.rec.n

    def __call__(self, it) -> bool:
        if it.t < self.next_check:
            return False
        rows = self.rec.buf[self.spell_row:self.rec.n]
        if rows.shape[0] < 12:
            return False
        self.next_check = it.t + 0.5 * self.law.lifetime(abs(it.V_mid_prev))
        # node velocity and its rate from chord velocities (step midpoints)
        i2, i1 = rows.shape[0] - 1, rows.shape[0] - 11
        tm2 = 0.5 * (rows[i2, 0] + rows[i2 - 1, 0])
        tm1 = 0.5 * (rows[i1, 0] + rows[i1 - 1, 0])
        dVdt = (rows[i2, 2] - rows[i1, 2]) / (tm2 - tm1)
        V_d = rows[i2, 2] + dVdt * (it.t - tm2)
        law = self.law
        # cheap tests first (tables): the predicted lag and Eq 5's ratio
        # (written so that a NaN fails: Φ = inf, no steady state, times dV/dt = 0)
        if not (V_d > 0 and SAFETY * abs(float(law.Phi(V_d)) * dVdt) <= self.tol_abs):
            return False
        e_d = abs(dVdt) * float(law.L(V_d))
        if e_d > EPS_MAX or not float(law.dF(V_d)) > 0:
            return False
        # measured lag against the first-order prediction: the rest is the
        # cohort solver's own discretisation error (and higher orders)
        lag_d = abs(float(law.Phi(V_d)) * dVdt)
        bias = abs(it.sigma - float(law.F(V_d)) - float(law.Phi(V_d)) * dVdt)
        if not SAFETY * lag_d + bias <= self.tol_abs:  # (lag >= lag_d below: no inversion)
            return False
        V_q = law.invert(it.sigma, V_d)
        if V_q is None or abs(V_q / V_d - 1.0) > 0.1:
            return False
        a_q = self.kappa * (self.Vp - V_q) / float(law.dF(V_q))
        e_q = abs(a_q) * float(law.L(V_q))
        lag = max(lag_d, abs(float(law.Phi(V_q)) * a_q))
        if SAFETY * lag + bias > self.tol_abs or e_q > EPS_MAX:
            return False
        self.bias, self.lag, self.V_q = bias, lag, V_q
        return True


def _qs_rows(ph: QSPhase, it, Vp: float, k: int, kappa: float):
    """Recorder rows of a quasi-steady phase (its first point is the current state)."""
    Xp = it.Xp + Vp * (ph.t - it.t)
    births = it.births.s + np.concatenate(
        [[0.0], np.cumsum(0.5 * (2.0 - ph.N[1:] - ph.N[:-1]) * np.diff(ph.t))])
    ruptures = it.ruptures.s + (births - it.births.s) - (ph.N - it.N)
    rows = np.column_stack([ph.t, ph.sigma, ph.V, np.full(ph.t.size, Vp), Xp - ph.sigma / kappa,
                            ph.N, ph.Ns, births, ruptures, np.full(ph.t.size, k),
                            np.ones(ph.t.size)])
    return rows[1:]


def run_hybrid(it, rec, segs, p: StrongBondParams, V0: float, tol: float, callback) -> dict:
    """Drive the cohort integrator *it* and the quasi-steady law leg by leg;
    returns the per-row error estimate and the hybrid's statistics."""
    from .integrator import _run_leg

    kappa = it.kappa
    V_top = max([s.V_hat for s in segs] + [V0])
    t_total = float(sum(s.duration for s in segs))
    try:
        law = quasi_steady_law(p, max(V_top, 1.0))
        tol_abs = tol * max(float(law.F(V_top)), 1e-300)
    except (ParameterError, ArithmeticError) as exc:  # no quasi-steady law: direct only
        t0 = 0.0
        for k, seg in enumerate(segs):
            _run_leg(it, rec, seg, k, t0 + seg.duration, [], 0, [], t_total, callback)
            t0 += seg.duration
        return {"error": np.zeros(rec.n), "stats": {"hybrid_unavailable": str(exc)}}
    sw = _Switch(law, kappa, tol_abs, rec, 0.0, V0, segs[0].V_hat)
    err_rows = [0.0]         # one per recorded row
    err_now = 0.0
    mode = "direct"
    qs_time = 0.0
    handovers = 0
    rebuilt = 0.0
    t_start = 0.0
    V_qs = 0.0
    dense: list[QSDense] = []  # the quasi-steady phases' dense output (Simulation.sigma_at)
    for k, seg in enumerate(segs):
        t_end = t_start + seg.duration
        eps_t = 1e-12 * max(1.0, abs(t_end))
        while it.t < t_end - eps_t:
            if mode == "direct":
                sw.Vp = seg.V_hat
                n0 = rec.n
                done = _run_leg(it, rec, seg, k, t_end, [], 0, [], t_total, callback, until=sw)
                err_rows.extend([err_now] * (rec.n - n0))
                if not done:
                    mode, V_qs = "qs", sw.V_q
                    handovers += 1
                    err_now = max(err_now, SAFETY * sw.lag + sw.bias)
                continue
            ph = run_quasi_steady(law, kappa, it.t, V_qs, seg.V_hat, t_end, sw.bias, tol_abs)
            rows = _qs_rows(ph, it, seg.V_hat, k, kappa)
            if rows.shape[0]:
                rec.add_rows(rows)
                if ph.dense is not None:
                    dense.append(ph.dense)
                lag = SAFETY * np.maximum.accumulate(ph.lag[1:]) + sw.bias
                err_rows.extend(np.maximum(lag, err_now).tolist())
                err_now = max(err_now, float(lag[-1]))
                qs_time += ph.t[-1] - it.t
                last = rows[-1]
                it.t, it.sigma, it.N, it.Ns = last[0], last[1], last[5], last[6]
                it.Xp += seg.V_hat * (ph.t[-1] - ph.t[0])
                it.x = last[4]
                it.births.s, it.births.c = last[7], 0.0
                it.ruptures.s, it.ruptures.c = last[8], 0.0
                V_qs = float(ph.V[-1])
                if callback is not None:
                    callback(it.t, t_total)
            if ph.ended == "invalid":
                N_before = it.N
                it.restart_steady(V_qs, it.t, it.x, it.Xp)
                # the rebuilt cohorts hold N to O(dt²): book the difference as
                # ruptures (or negative ones) so that births - ruptures = ΔN exactly
                it.ruptures.add(N_before - it.N)
                rebuilt += abs(N_before - it.N)
                it.V_mid_prev = V_qs
                mode = "direct"
                handovers += 1
                sw.reset(it.t, V_qs, seg.V_hat)
        t_start = t_end
        if mode == "direct":
            sw.reset(it.t, it.V_mid_prev, segs[k + 1].V_hat if k + 1 < len(segs) else 0.0)
    return {"error": np.asarray(err_rows), "dense": tuple(dense), "stats": {
        "handovers": handovers, "quasi_steady_t_hat": qs_time,
        "rebuild_bond_adjustment": rebuilt,
        "error_estimate_max": float(max(err_rows))}}
