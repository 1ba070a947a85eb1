"""The cohort integrator's state machine: one run's mutable state, the step
control of one protocol leg and the per-step record (see the package notes)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, SolverError
from ..inputs.params import StrongBondParams
from ..steady import survival_log
from ..steady.general import general_args, general_survivals
from . import _cohorts, _cohorts_general
from .results import AgeSnapshot
from .segments import Segment

#: Default resolution ``dt`` of :func:`simulate` (τ_w at unit velocity).
DEFAULT_DT = 0.01
_INITIAL_KINDS = ("rest", "empty", "steady")
#: birth-cell width δ = _AGE_CELL dt / max(1, u_w, u_s τ_ws, |V̂c|)
_AGE_CELL = 0.6
#: most initial age cells built (~100 MB) before the cohort cap merges them
_INITIAL_CELLS_LIMIT = 2_000_000
#: chord deviation h²|ẍ|/8 allowed: dt²/8 times _REL_CHORD min(1, mean stretch)
_STRETCH_FLOOR = 1e-9
_REL_CHORD = 2.0
#: a general chain force: stretch step D <= _CURV_STEP (dt / max f̂_e'')^{1/2} (the
#: force's deviation from its chord over a step, f̂_e'' D²/8, stays ~dt/4: the
#: Gauss-Legendre correction of _cohorts_general is then as accurate as the
#: Hookean kernel), over the cohorts whose survival exceeds _CURV_SURVIVAL
_CURV_STEP = 2.6
_CURV_SURVIVAL = 1e-3


class _Integrator:
    """Mutable state of one run; :func:`simulate` drives it leg by leg."""

    def __init__(self, p: StrongBondParams, kappa: float, dt: float, max_step: float,
                 min_step: float, prune_tol: float, max_stretch_step: float,
                 max_steps: int, max_cohorts: int = 200_000):
        self.p = p
        self.kappa = kappa
        self.dt = dt
        self.max_step = max_step
        self.min_step = min_step
        self.prune_tol = prune_tol
        self.max_stretch_step = max_stretch_step
        self.stretch_step = max_stretch_step  # the limit in force (update_stretch_step)
        self.max_steps = max_steps
        self.cohort_cap = max_cohorts
        self.t_wsw = p.t_wsw
        self.ln_cw = math.log(p.weak_rest_rate)
        self.ln_cs = p.log_strong_rest_rate  # the rate itself may underflow
        self.inv_lam = 1.0 / p.lambda_ws
        self.g = p.gamma_hat
        self.rate_scale = max(1.0, p.weak_rest_rate,
                              p.strong_rest_rate if math.isfinite(p.t_wsw) else 0.0)
        # a general chain force (FENE, WLC at finite x̂_max) runs the kernels of
        # _cohorts_general; the Hookean chain keeps those of _cohorts
        args = general_args(p)
        self.law, self.xm, self.table = args[0], args[1], args[2]
        self.general = self.law != 0
        self.force_args = (self.law, self.xm, self.table)
        cap = 4096
        self.f0 = np.zeros(cap)
        self.C = np.zeros((6, cap))  # rows: _cohorts.TB, XI, M, W, DXI, E
        self.strong = np.zeros(cap, dtype=np.bool_)
        self.kind = np.zeros(cap, dtype=np.int8)
        self.mnew = np.zeros(cap)
        self.nb = np.zeros((_cohorts.NB_ROWS, 64))  # newborn work rows (_cohorts.ALPHA ...)
        self.nc = 0  # cohorts in use (columns of C)
        # time (τ_w), base and puller positions, bond fractions N and N_s, stress
        self.t = self.x = self.Xp = 0.0
        self.N = self.Ns = self.sigma = 0.0
        self.births, self.ruptures = _Kahan(), _Kahan()
        self.V_mid_prev = 0.0  # chord velocity of the last step
        # counters (the Simulation's stats) and the merge schedule
        self.steps = self.rejected = self.newton = self.max_cohorts = self.forced_merges = 0
        self.pruned = 0.0
        self.merge_mark, self.merge_every = 0, 512

    # -- initial populations ----------------------------------------------------
    def age_cell(self, V: float) -> float:
        return _AGE_CELL * self.dt / max(self.rate_scale, abs(V))

    def start(self, kind: str, V0: float | None) -> None:
        if kind == "empty":
            self._load(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0))
            self.Xp = 0.0
            return
        V = 0.0 if kind == "rest" else float(V0)
        edges = self._initial_edges(V)
        a = 0.5 * (edges[:-1] + edges[1:])
        w = np.diff(edges)
        g = np.exp(self._survival_log(V, a))
        S = float(np.sum(w * g))
        N = S / (1.0 + S)
        m = w * (1.0 - N) * g
        keep = m >= self.prune_tol
        a, m, w = a[keep], m[keep], w[keep]
        order = np.argsort(-a)  # oldest first
        a, m, w = a[order], m[order], w[order]
        self._load(self.t - a, self.x - V * a, m, w, V * w)
        self.Xp = self.x + self.sigma / self.kappa
        self.V_mid_prev = V
        self.update_stretch_step()

    def update_stretch_step(self) -> None:
        """The stretch step allowed now: max_stretch_step, and for a general chain
        force the bound of _CURV_STEP by the force's curvature."""
        if not self.general:
            return
        c = _cohorts_general.max_curvature(self.nc, self.C, self.x, *self.force_args,
                                           _CURV_SURVIVAL * max(1.0 - self.N, 0.0))
        lim = _CURV_STEP * math.sqrt(self.dt / c) if c > 0 else math.inf
        self.stretch_step = min(self.max_stretch_step, lim)

    def _survival_log(self, V: float, a):
        """ln of the steady survival P_w + P_s at V of bonds of ages a (any law)."""
        if not self.general or V == 0.0:  # (at rest the chains carry no force)
            return survival_log(V, a, self.p)
        pw, ps = general_survivals(V, a, self.p)
        with np.errstate(divide="ignore"):
            return np.log(pw + ps)

    def restart_steady(self, V: float, t: float, x: float, Xp: float) -> None:
        """Replace the population by the steady one at V (the hybrid's hand-back)
        at time t, base position x; the puller stays at Xp."""
        self.t, self.x = t, x
        self.start("steady", V)
        self.Xp = Xp
        self.merge()
        self.enforce_cap()

    def _initial_edges(self, V: float) -> NDArray[np.float64]:
        """Age-cell edges of the steady (or rest) population at V, 0 … lifetime.

        Cells of the birth-cell width δ where that takes at most the cohort
        cap. Otherwise (long-lived strong bonds: u_s τ_ws = 6e-5 gave 1.6e8
        cells and ran out of memory) weak bonds (â < t_wsw, the switch still
        ahead) keep width δ and strong bonds get the cells :meth:`merge`
        would leave: ln g falls by at most dt/2 and the stretch V̂·width stays
        <= dt across each, so the midpoint rule is as accurate as in a fresh
        cell.
        """
        p = self.p
        delta = self.age_cell(V)
        a_end = self._lifetime_span(V)  # survival below 1e-18 beyond it
        if a_end / delta <= self.cohort_cap:
            return np.linspace(0.0, a_end, max(math.ceil(a_end / delta), 1) + 1)
        weak_end = min(p.t_wsw, a_end)
        half = 0.5 * self.dt
        l0 = float(self._survival_log(V, weak_end)) if weak_end < a_end else 0.0
        n_weak = max(math.ceil(weak_end / delta), 1)
        n_lev = math.ceil((l0 - math.log(1e-18)) / half) if weak_end < a_end else 0
        n_stretch = math.ceil((a_end - weak_end) * V / self.dt) if weak_end < a_end else 0
        n_cells = n_weak + n_lev + n_stretch
        limit = max(self.cohort_cap, _INITIAL_CELLS_LIMIT)
        if n_cells > limit:  # (up to the limit, the cap's forced merges thin them out)
            raise ParameterError(
                f"the initial bond population needs {n_cells:,} age cells at dt = "
                f"{self.dt:g}, more than {limit:,} (max_cohorts = {self.cohort_cap:,}); use "
                "a larger dt or a larger max_cohorts")
        edges = [np.linspace(0.0, weak_end, n_weak + 1)]
        if weak_end < a_end:
            levels = l0 - half * np.arange(1, n_lev + 1)
            lo = np.full(n_lev, weak_end)
            hi = np.full(n_lev, a_end)
            for _ in range(200):  # bisection: ln g is decreasing in age
                mid = 0.5 * (lo + hi)
                above = self._survival_log(V, mid) > levels
                lo = np.where(above, mid, lo)
                hi = np.where(above, hi, mid)
                if np.all(hi - lo <= 1e-12 * hi):
                    break
            edges.append(hi)
            if V > 0:
                edges.append(np.arange(weak_end, a_end, self.dt / V))
            edges.append(np.array([a_end]))
        out = np.unique(np.concatenate(edges))
        return out[out <= a_end]

    def _lifetime_span(self, V: float) -> float:
        """Age beyond which a steady-state cohort at V has survival < 1e-18."""
        a_hi = 1.0
        for _ in range(200):
            if self._survival_log(V, a_hi) < math.log(1e-18):
                return a_hi
            a_hi *= 1.5
        raise SolverError("bonds never rupture in the initial state (their survival stays "
                          "above 1e-18 at every age); start from initial='empty'")

    def _load(self, tb, xi, m, w, dxi) -> None:
        self._ensure(tb.size + 64)
        n = tb.size
        C = self.C
        C[_cohorts.TB, :n], C[_cohorts.XI, :n], C[_cohorts.M, :n] = tb, xi, m
        C[_cohorts.W, :n], C[_cohorts.DXI, :n] = w, dxi
        strong = -tb >= self.t_wsw
        self.strong[:n] = strong
        stretch = self.x - xi
        if self.general:  # the chains' forces in place of their stretches
            f = np.empty(n)
            _cohorts_general.forces(np.ascontiguousarray(stretch), *self.force_args, f)
            stretch = f
        lnE = np.where(strong, self.ln_cs + self.inv_lam * stretch, self.ln_cw + stretch)
        C[_cohorts.E, :n] = np.exp(np.minimum(lnE, 700.0))
        self.nc = n
        self.N = float(np.sum(m))
        self.Ns = float(np.sum(m * _strong_share(-tb, w, self.t_wsw)))
        self.sigma = float(np.sum(m * stretch))

    def _ensure(self, need: int) -> None:
        cap = self.C.shape[1]
        if need <= cap:
            return
        new = max(need, 2 * cap)
        grown = np.zeros((6, new))
        grown[:, :cap] = self.C
        self.C = grown
        for name in ("strong", "kind", "mnew", "f0"):
            arr = getattr(self, name)
            g = np.zeros(new, dtype=arr.dtype)
            g[:cap] = arr
            setattr(self, name, g)

    def _ensure_nb(self, nsub: int) -> None:
        if nsub > self.nb.shape[1]:
            self.nb = np.zeros((_cohorts.NB_ROWS, max(nsub, 2 * self.nb.shape[1])))

    # -- one step ---------------------------------------------------------------
    def try_step(self, h: float, Vp: float, V_guess: float):
        """Solve a step of length h; returns (D, N_new, sigma, nsub) or None."""
        delta = self.age_cell(max(abs(V_guess), Vp))
        nsub = max(math.ceil(h / delta * (1.0 - 1e-12)), 1)
        self._ensure(self.nc + nsub)
        self._ensure_nb(nsub)
        Xp_new = self.Xp + Vp * h
        if self.general:
            D, N_new, sig, status, its = _cohorts_general.solve_step(
                V_guess * h, self.nc, self.C, self.strong, self.kind, self.f0, self.mnew,
                self.nb, self.t, self.x, Xp_new, h, nsub, self.N, self.kappa, self.t_wsw,
                self.ln_cw, self.ln_cs, self.inv_lam, self.g, *self.force_args)
        else:
            D, N_new, sig, status, its = _cohorts.solve_step(
                V_guess * h, self.nc, self.C, self.strong, self.kind, self.mnew, self.nb,
                self.t, self.x, Xp_new, h, nsub, self.N, self.kappa, self.t_wsw, self.ln_cw,
                self.ln_cs, self.inv_lam, self.g)
        self.newton += its
        if status != _cohorts.STATUS_OK:
            return None
        return D, N_new, sig, nsub

    def commit(self, h: float, Vp: float, D: float, N_new: float, nsub: int) -> None:
        kernels = _cohorts_general if self.general else _cohorts
        extra = self.force_args if self.general else ()
        nc, births, rupt, pruned, N, Ns, sig = kernels.commit_step(
            self.nc, self.C, self.strong, self.kind, self.mnew, self.nb, self.t, self.x, D, h,
            nsub, self.N, N_new, self.prune_tol, self.t_wsw, self.ln_cw, self.ln_cs,
            self.inv_lam, *extra)
        self.nc = nc
        self.t += h
        self.x += D
        self.Xp += Vp * h
        self.N, self.Ns, self.sigma = N, Ns, sig
        self.births.add(births)
        self.ruptures.add(rupt)
        self.pruned += pruned
        self.V_mid_prev = D / h
        self.steps += 1
        self.update_stretch_step()
        if not (math.isfinite(sig) and math.isfinite(N) and math.isfinite(self.x)):
            raise SolverError(f"the state became non-finite at t_hat = {self.t:.6g} "
                              f"(sigma_hat = {sig!r}, N = {N!r})")
        if nc > self.merge_mark + self.merge_every:
            self.merge()
        self.enforce_cap()
        self.max_cohorts = max(self.max_cohorts, self.nc)

    def enforce_cap(self) -> None:
        if self.nc > self.cohort_cap:
            # over the memory cap: merge with ever looser criteria (less accurate)
            factor = 2.0
            while self.nc > 0.75 * self.cohort_cap and factor < 1e6:
                self.merge(factor)
                factor *= 2.0
            self.forced_merges += 1

    def merge(self, factor: float = 1.0) -> None:
        self.nc = _cohorts.merge_cohorts(self.nc, self.C, self.strong, self.x, self.t,
                                         self.t_wsw, self.dt * factor,
                                         2.0 * factor * self.age_cell(0.0), self.ln_cw,
                                         self.ln_cs, self.inv_lam)
        if self.general:  # (the merge set E from the stretch: the force's instead)
            _cohorts_general.refresh_prefactors(self.nc, self.C, self.strong, self.x,
                                                self.ln_cw, self.ln_cs, self.inv_lam,
                                                *self.force_args)
        self.merge_mark = self.nc

    def snapshot(self) -> AgeSnapshot:
        n = self.nc
        C = self.C
        age = self.t - C[_cohorts.TB, :n]
        o = np.argsort(age)
        w = C[_cohorts.W, :n][o]
        return AgeSnapshot(t_hat=self.t, a_hat=age[o], stretch=(self.x - C[_cohorts.XI, :n])[o],
                           bonds=C[_cohorts.M, :n][o].copy(), width=w,
                           strong=age[o] >= self.t_wsw,
                           strong_share=_strong_share(age[o], w, self.t_wsw))


def _strong_share(a, w, t_wsw):
    """Vectorised :func:`softbond._cohorts.strong_share`."""
    a = np.asarray(a, dtype=float)
    w = np.asarray(w, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(w > 0, (a + 0.5 * w - t_wsw) / np.where(w > 0, w, 1.0),
                     np.where(a >= t_wsw, 1.0, 0.0))
    return np.clip(f, 0.0, 1.0)


class _Kahan:
    """Compensated running sum."""

    __slots__ = ("c", "s")

    def __init__(self) -> None:
        self.s = 0.0
        self.c = 0.0

    def add(self, v: float) -> None:
        y = v - self.c
        t = self.s + y
        self.c = (t - self.s) - y
        self.s = t


class _Recorder:
    """One row per step in a growing float array (10 columns)."""

    def __init__(self) -> None:
        self.buf = np.empty((1024, 11))
        self.n = 0

    def add(self, it: _Integrator, V_mid: float, Vp: float, seg: int) -> None:
        self.add_row((it.t, it.sigma, V_mid, Vp, it.x, it.N, it.Ns, it.births.s,
                      it.ruptures.s, seg, 0.0))

    def add_row(self, row) -> None:
        """One row: t, σ, V, V_p, x, N, N_s, births, ruptures, leg, quasi-steady flag."""
        if self.n == self.buf.shape[0]:
            self.buf = np.concatenate([self.buf, np.empty_like(self.buf)])
        self.buf[self.n] = row
        self.n += 1

    def add_rows(self, rows) -> None:
        rows = np.asarray(rows, dtype=float)
        while self.n + rows.shape[0] > self.buf.shape[0]:
            self.buf = np.concatenate([self.buf, np.empty_like(self.buf)])
        self.buf[self.n:self.n + rows.shape[0]] = rows
        self.n += rows.shape[0]

    def arrays(self) -> NDArray[np.float64]:
        return self.buf[:self.n].copy()


def _velocity_at_nodes(t, V_mid, seg):
    """Chord velocities (one per step, at the step midpoints) interpolated
    linearly to the step ends within each leg; first row kept as given."""
    out = V_mid.copy()
    for s in np.unique(seg[1:]):
        rows = np.flatnonzero(seg == s)
        if rows.size < 2:
            continue
        tm = 0.5 * (t[rows] + t[rows - 1])  # step midpoints
        vm = V_mid[rows]
        # ends: interior by interpolation, last by linear extrapolation
        te = t[rows]
        out[rows] = np.interp(te, tm, vm)
        slope = (vm[-1] - vm[-2]) / (tm[-1] - tm[-2])
        out[rows[-1]] = vm[-1] + slope * (te[-1] - tm[-1])
    return out


def _run_leg(it: _Integrator, rec: _Recorder, seg: Segment, k: int, t_end: float,
             snaps: list[float], snap_i: int, snapshots: list[AgeSnapshot], t_total: float,
             callback, until=None) -> bool:
    """Step leg *k* to t_end; False if ``until(it)`` asked to stop early."""
    Vp = seg.V_hat
    dt = it.dt
    # restart the step control at every leg: the puller's velocity jumps
    h = 0.05 * it.age_cell(max(Vp, abs(it.V_mid_prev)))
    hist: list[tuple[float, float, float, float]] = []  # (h, V_mid, N, Ns) of past steps
    V_guess = it.V_mid_prev
    eps = 1e-12 * max(1.0, abs(t_end))
    while it.t < t_end - eps:
        if it.steps >= it.max_steps:
            raise SolverError(f"gave up after max_steps = {it.max_steps} steps at t_hat = "
                              f"{it.t:.6g} (leg {k}, {seg.kind} at V_hat = {Vp:g})")
        while snap_i < len(snaps) and snaps[snap_i] - it.t <= eps:
            # at the current time (4e-55 after a leg's start): taken now, since a
            # step that short makes the velocity estimate D/h pure rounding
            snapshots.append(it.snapshot())
            snap_i += 1
        target = t_end
        if snap_i < len(snaps) and snaps[snap_i] < t_end - eps:
            target = snaps[snap_i]
        h = min(h, target - it.t)
        if target - it.t - h < 1e-9 * h:
            h = target - it.t
        while True:
            sol = it.try_step(h, Vp, V_guess)
            if sol is not None:
                D, N_new, _sig, nsub = sol
                V_mid = D / h
                # reject if the sub-cells were too wide for the velocity found
                if abs(D) / nsub > 2.0 * dt and h > it.min_step:
                    it.rejected += 1
                    V_guess = V_mid
                    h = max(h * 0.5, it.min_step)
                    continue
                if abs(D) > 2.0 * it.stretch_step and h > it.min_step:
                    it.rejected += 1
                    V_guess = V_mid
                    h = max(h * it.stretch_step / abs(D), it.min_step)
                    continue
                break
            if h <= it.min_step:
                raise SolverError(
                    f"cannot solve the force balance at t_hat = {it.t:.6g} (leg {k}, "
                    f"{seg.kind} at V_hat = {Vp:g}) even with the step at min_step = "
                    f"{it.min_step:g}; sigma_hat = {it.sigma:.6g}, N = {it.N:.6g}")
            it.rejected += 1
            h = max(h * 0.25, it.min_step)
        it.commit(h, Vp, D, N_new, nsub)
        landed = abs(it.t - target) <= eps
        if landed:
            it.t = target  # remove rounding drift at breakpoints
        rec.add(it, V_mid, Vp, k)
        if callback is not None:
            callback(it.t, t_total)
        if until is not None and it.t < t_end - eps and until(it):
            return False
        if landed and snap_i < len(snaps) and abs(snaps[snap_i] - it.t) <= eps:
            while snap_i < len(snaps) and abs(snaps[snap_i] - it.t) <= eps:
                snapshots.append(it.snapshot())
                snap_i += 1
        # -- next step ----------------------------------------------------------
        hist.append((h, V_mid, it.N, it.Ns))
        h_new = 2.0 * h
        if len(hist) >= 2:
            (h1, v1, _, _), (h2, v2, _, _) = hist[-2], hist[-1]
            acc = abs(v2 - v1) / (0.5 * (h1 + h2))
            if acc > 0:
                # chord deviation h²|ẍ|/8 against dt²/8 times min(1, mean stretch):
                # absolute (rates go as e^Δ) and relative (σ = Σ m Δ) accuracy
                stretch = min(1.0, abs(it.sigma) / it.N) if it.N > 0 else 1.0
                # relative accuracy only down to a stress of _STRETCH_FLOOR per bond:
                # below it the stress has relaxed to rounding level and its
                # velocity is noise, which must not drive the step to zero
                h_new = min(h_new, dt * math.sqrt(_REL_CHORD * max(stretch, _STRETCH_FLOOR)
                                                  / acc))
            V_guess = v2 + (v2 - v1) / (0.5 * (h1 + h2)) * 0.5 * (h2 + min(h_new, 2 * h2))
        else:
            V_guess = V_mid
        if len(hist) >= 3:
            # N'' (not N_s'': N_s moves in small jumps as cohorts pass t_wsw)
            (_, _, n0, _), (h1, _, n1, _), (h2, _, n2, _) = hist[-3:]
            curv = abs((n2 - n1) / h2 - (n1 - n0) / h1) / (0.5 * (h1 + h2))
            if curv > 0:
                h_new = min(h_new, dt / math.sqrt(curv))
            del hist[:-3]
        if abs(V_mid) > 0:
            h_new = min(h_new, it.stretch_step / abs(V_mid))
        h = max(min(h_new, it.max_step), it.min_step)
    return True
