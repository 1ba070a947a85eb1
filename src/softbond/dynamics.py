"""The time-dependent bond population coupled to the block (Eq 3, no
quasi-steady approximation).

Model (docs/model.md §7, "The time-dependent model"; all quantities dimensionless,
time :math:`\\hat t` in units of τ_w)
---------------------------------------------------------------------
Bonds form a population over age â. A bond born at time s, when the base
was at :math:`\\hat x_b(s)`, carries at time t̂ the stretch
:math:`Δ\\hat L = \\hat x_b(\\hat t) - \\hat x_b(s)` and the force
:math:`\\hat f = Δ\\hat L - \\hatγ \\hat V_c` with
:math:`\\hat V_c = d\\hat x_b/d\\hat t` the base velocity. Along each
characteristic (Eq 3)

.. math::

    \\frac{d\\hat n}{d\\hat t} = -k(\\hat a, \\hat f)\\,\\hat n,\\qquad
    k = u_w e^{\\hat f}\\ (\\hat a < t_{wsw}),\\quad
    k = u_s τ_{ws} e^{\\hat f/λ_{ws}}\\ (\\hat a > t_{wsw}),

with births :math:`\\hat n(0, \\hat t) = 1 - N(\\hat t)` (Eq 8). The
stress is :math:`\\hat σ = \\int \\hat n\\, Δ\\hat L\\, d\\hat a` and the
block closes the system: :math:`\\hat σ = κ(\\hat X_p - \\hat x_b)`, with
:math:`\\hat X_p` the puller position and :math:`κ = K_b/(M N_0) = τ_w/t^*`.
The relaxation time of the paper is :math:`\\hat t_{relax} = t/t^* = κ\\hat t`;
the quasi-steady model (Eqs 43-45) is the limit κ → 0 at fixed κ t̂.

Method
------
Cohort tracking along characteristics. Each step [t̂, t̂ + h]:

* the base moves on the chord :math:`\\hat x_b = x + Dτ/h`; the
  displacement D solves the force balance at t̂ + h by safeguarded Newton
  iteration (D enters through the stretch and, via γ̂V̂c = γ̂D/h, the
  rates);
* every cohort's density decays by the *exact* hazard integral along the
  chord (closed form; the weak-to-strong switch at age t_wsw split exactly);
* bonds born during the step fill ``nsub`` sub-cells of width ≤ δ (the age
  resolution), each placed at its cell midpoint and decayed exactly over
  the rest of the step; the birth rate 1 - N is interpolated across the
  step as :math:`b(τ) = (1-β)b(t̂) + βb(t̂+h)`,
  :math:`β = (1 - e^{-τ})/(1 - e^{-h})`, which is exact for a constant
  rupture rate and keeps 0 ≤ N ≤ 1 at any step;
* cohorts whose density falls below ``prune_tol`` are removed (their bonds
  counted as ruptured), and neighbouring cohorts born in very short steps
  are merged (mass and stress conserved exactly), so memory stays bounded.

**Order of accuracy: 2** in the resolution ``dt``. The chord, the midpoint
sub-cells and the birth interpolation are each second order. The step is the
smallest of :math:`\\mathrm{dt}\\sqrt{2\\min(1, \\barΔ)/|\\ddot x_b|}` (the
chord's deviation h²|ẍ_b|/8 kept below dt²/4 times the mean stretch
:math:`\\barΔ = \\hatσ/N`, capped at 1: rates go as e^Δ, the stress as Δ),
:math:`\\mathrm{dt}/\\sqrt{|\\ddot N|}`, twice the last step, ``max_step`` and
``max_stretch_step``/|V̂c|; the sub-cell width is
:math:`δ = 0.6\\,\\mathrm{dt}/\\max(1, u_w, u_sτ_{ws}, |\\hat V_c|)`. Every
length the method uses scales with ``dt``, and halving ``dt`` divides the
error by 4 (measured: 3.9-4.0 for steady sliding, 3-5 for a stop-and-relax
transient; ``tests/test_dynamics.py``). At rest or in
steady sliding nothing changes and the step grows to ``max_step``; in a
slip event the acceleration is large and it shrinks.

Bond conservation is exact by construction: N(t̂) - N(0) equals the
births minus the ruptures (pruned bonds included) to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _cohorts
from ._results import ResultRepr, TableResult
from .errors import ParameterError, SolverError
from .params import StrongBondParams
from .steady import steady_state, survival_log

__all__ = [
    "DEFAULT_DT",
    "AgeSnapshot",
    "HoldSlideSeries",
    "Segment",
    "Simulation",
    "hold",
    "quasi_steady_validity",
    "relaxation_validity",
    "simulate",
    "slide",
    "slide_hold_slide",
]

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
_SEGMENT_KINDS = ("slide", "hold")


# -- protocol -------------------------------------------------------------------

@dataclass(frozen=True)
class Segment:
    """One leg of a loading protocol: the puller slides at V̂ or holds still.

    Attributes
    ----------
    kind : {"slide", "hold"}
        ``"hold"`` is a slide at V̂ = 0 (the puller stopped; the block relaxes).
    duration : float
        Length of the leg in τ_w (t̂), > 0, finite.
    V_hat : float
        Puller velocity V_p/V*_w, dimensionless, >= 0 (0 for a hold).
    """

    kind: str
    duration: float
    V_hat: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in _SEGMENT_KINDS:
            raise ParameterError(f"segment kind must be 'slide' or 'hold'; got {self.kind!r}")
        d = _real(self.duration, "duration (segment length in tau_w)")
        if not (d > 0 and math.isfinite(d)):
            raise ParameterError(
                f"duration (segment length in tau_w) must be finite and > 0; got {d!r}")
        v = _real(self.V_hat, "V_hat (puller velocity)")
        if not (v >= 0 and math.isfinite(v)):
            raise ParameterError(f"V_hat (puller velocity) must be finite and >= 0; got {v!r}")
        if self.kind == "hold" and v != 0.0:
            raise ParameterError(f"a hold has V_hat = 0; got {v!r}")
        object.__setattr__(self, "duration", d)
        object.__setattr__(self, "V_hat", v)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "duration": self.duration, "V_hat": self.V_hat}


def slide(V_hat: float, duration: float) -> Segment:
    """A leg in which the puller moves at V̂ (dimensionless) for *duration* τ_w."""
    return Segment("slide", duration, V_hat)


def hold(duration: float) -> Segment:
    """A leg in which the puller is held still for *duration* τ_w."""
    return Segment("hold", duration, 0.0)


def _real(value: Any, name: str) -> float:
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a real number; got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be a real number; got {value!r}") from None
    if math.isnan(v):
        raise ParameterError(f"{name} must be a number; got NaN")
    return v


# -- results ----------------------------------------------------------------------

@dataclass(frozen=True)
class AgeSnapshot(ResultRepr):
    """The bond population at one instant, cohort by cohort.

    Attributes
    ----------
    t_hat : float
        Time, τ_w.
    a_hat : ndarray
        Cohort ages â, τ_w (increasing).
    stretch : ndarray
        Cohort stretch ΔL̂ = x̂_b(t̂) - x̂_b(birth), dimensionless.
    bonds : ndarray
        Bonds in each cohort, fraction of N0; sums to N/N0.
    width : ndarray
        Birth-cell width of each cohort, τ_w; ``bonds/width`` estimates the
        age density n̂(â).
    strong : ndarray of bool
        Whether each cohort is strong now (â >= t_wsw; its rupture rate).
    strong_share : ndarray
        Share of each cohort's birth cell beyond t_wsw, the weight with which
        it counts in N_s (second-order quadrature of ∫_{t_wsw} n̂ dâ).
    """

    t_hat: float
    a_hat: NDArray[np.float64]
    stretch: NDArray[np.float64]
    bonds: NDArray[np.float64]
    width: NDArray[np.float64]
    strong: NDArray[np.bool_]
    strong_share: NDArray[np.float64]

    @property
    def density(self) -> NDArray[np.float64]:
        """Estimated age density n̂(â) = bonds/width, dimensionless."""
        return self.bonds / self.width

    def to_dict(self) -> dict[str, Any]:
        return {"t_hat": self.t_hat, "a_hat": self.a_hat, "stretch": self.stretch,
                "bonds": self.bonds, "width": self.width, "strong": self.strong,
                "strong_share": self.strong_share}


@dataclass(frozen=True)
class Simulation(TableResult):
    """Trajectory of the time-dependent model (one row per time step).

    Attributes
    ----------
    t_hat : ndarray
        Time t/τ_w.
    sigma_hat : ndarray
        Friction stress σ/σ* = ∫ n̂ ΔL̂ dâ, dimensionless.
    V_hat : ndarray
        Base (creep) velocity V̂c = dx̂_b/dt̂, dimensionless: the chord
        velocity of each step interpolated to the step ends (second order).
    puller_V_hat : ndarray
        Puller velocity at t̂ (the velocity of the leg ending there).
    x_hat : ndarray
        Base position x̂_b, in k_BT/(λ_w M).
    bonds, strong_bonds : ndarray
        N/N0 and N_s/N0, dimensionless.
    births, ruptures : ndarray
        Cumulative bonds born and ruptured since t̂ = 0 (fraction of N0);
        N(t̂) - N(0) = births - ruptures.
    segment : ndarray of int
        Index of the protocol leg each row belongs to (row 0: -1).
    kappa : float
        κ = K_b/(M N0) = τ_w/t*, dimensionless.
    params : StrongBondParams
    protocol : tuple of Segment
    initial : str
        ``"rest"``, ``"empty"`` or ``"steady"``; ``initial_V_hat`` for the last.
    dt : float
        The resolution used.
    snapshots : tuple of AgeSnapshot
        Age distributions at the requested times.
    stats : dict
        Steps, rejected steps, Newton iterations, largest cohort count,
        pruned bonds.
    """

    t_hat: NDArray[np.float64]
    sigma_hat: NDArray[np.float64]
    V_hat: NDArray[np.float64]
    puller_V_hat: NDArray[np.float64]
    x_hat: NDArray[np.float64]
    bonds: NDArray[np.float64]
    strong_bonds: NDArray[np.float64]
    births: NDArray[np.float64]
    ruptures: NDArray[np.float64]
    segment: NDArray[np.int64]
    kappa: float
    params: StrongBondParams
    protocol: tuple[Segment, ...]
    initial: str
    initial_V_hat: float | None
    dt: float
    snapshots: tuple[AgeSnapshot, ...] = ()
    stats: dict[str, Any] = field(default_factory=dict)

    _plot_function = "plot_simulation"
    _si_rescale = (("t_hat", "kappa"), ("x_hat", "kappa"))  # tau_w = kappa t*, V* tau_w

    def _repr_title(self) -> str:
        return (f"time-dependent run, {len(self.protocol)} segment(s), kappa = "
                f"{self.kappa:.6g}, {self.t_hat.size} points")

    def _repr_items(self) -> list[tuple[str, Any]]:
        names = ("t_hat", "sigma_hat", "V_hat", "bonds", "strong_bonds", "protocol",
                 "initial", "dt", "params")
        items = [(n, getattr(self, n)) for n in names]
        return [*items, ("snapshots", f"{len(self.snapshots)} AgeSnapshot(s)")]

    @property
    def t_relax(self) -> NDArray[np.float64]:
        """Time in the relaxation scale t/t* = κ t̂ (the paper's t̂)."""
        return self.kappa * self.t_hat

    @property
    def weak_bonds(self) -> NDArray[np.float64]:
        """N_w/N0 = N/N0 - N_s/N0, dimensionless."""
        return self.bonds - self.strong_bonds

    def segment_slice(self, index: int) -> slice:
        """Rows of leg *index*, including the row where it starts."""
        rows = np.flatnonzero(self.segment == index)
        if rows.size == 0:
            raise ParameterError(f"no protocol leg {index}; there are {len(self.protocol)}")
        return slice(max(int(rows[0]) - 1, 0), int(rows[-1]) + 1)

    def eq5_ratio(self) -> NDArray[np.float64]:
        """The validity measure of the quasi-steady approximation (Eq 5)
        along the trajectory; see :func:`quasi_steady_validity`."""
        dVdt = _node_derivative(self.t_hat, self.V_hat, self.segment)
        return quasi_steady_validity(self.V_hat, dVdt, self.params)

    def columns(self) -> dict[str, NDArray[Any]]:
        return {
            "t_hat": self.t_hat,
            "t_relax": self.t_relax,
            "sigma_hat": self.sigma_hat,
            "V_hat": self.V_hat,
            "puller_V_hat": self.puller_V_hat,
            "x_hat": self.x_hat,
            "bonds": self.bonds,
            "weak_bonds": self.weak_bonds,
            "strong_bonds": self.strong_bonds,
            "births": self.births,
            "ruptures": self.ruptures,
            "segment": self.segment,
        }

    def snapshot_columns(self) -> dict[str, NDArray[Any]]:
        """The age snapshots as one long table, a row per cohort.

        Columns ``t_hat`` (time of the snapshot, τ_w), ``a_hat`` (cohort
        age, τ_w), ``stretch`` (ΔL̂), ``bonds`` (fraction of N0 in the
        cohort), ``width`` (its birth cell, τ_w), ``density`` (n̂ ≈
        bonds/width), ``strong`` (1 if strong now, else 0) and
        ``strong_share``; all dimensionless. Empty without snapshots.
        """
        names = ("t_hat", "a_hat", "stretch", "bonds", "width", "density", "strong",
                 "strong_share")
        if not self.snapshots:
            return {n: np.zeros(0) for n in names}
        parts = [(np.full(sn.a_hat.size, sn.t_hat), sn.a_hat, sn.stretch, sn.bonds, sn.width,
                  sn.density, sn.strong.astype(np.int64), sn.strong_share)
                 for sn in self.snapshots]
        return {n: np.concatenate([q[i] for q in parts]) for i, n in enumerate(names)}

    def metadata(self) -> dict[str, Any]:
        return {"kappa": self.kappa, "params": self.params.to_dict(),
                "protocol": [s.to_dict() for s in self.protocol],
                "initial": self.initial, "initial_V_hat": self.initial_V_hat,
                "dt": self.dt, "stats": dict(self.stats),
                "snapshot_times": [s.t_hat for s in self.snapshots]}


def _node_derivative(t, y, segment):
    """dy/dt at the rows by centred differences within each leg."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = np.zeros_like(y)
    if t.size < 3:
        return out
    seg = np.asarray(segment)
    for s in np.unique(seg[1:]):
        rows = np.flatnonzero(seg == s)
        lo = max(rows[0] - 1, 0)
        idx = np.arange(lo, rows[-1] + 1)
        if idx.size >= 2:
            out[idx] = np.gradient(y[idx], t[idx])
    return out


def quasi_steady_validity(V_hat: ArrayLike, dV_dt_hat: ArrayLike,
                          params: StrongBondParams | None = None, *,
                          n_age: int = 400) -> NDArray[np.float64]:
    """Eq 5's ratio ``|∂n/∂t| / |∂n/∂t_a|`` for a population at the steady
    distribution of a changing velocity.

    If the bonds follow :math:`\\hat n = \\hat n_{ss}(\\hat a; \\hat V_c(\\hat t))`
    then :math:`∂\\hat n/∂\\hat t = (∂\\hat n_{ss}/∂\\hat V)\\,d\\hat V_c/d\\hat t`,
    while :math:`∂\\hat n/∂\\hat a` has total variation
    :math:`\\hat n(0) = 1 - N/N_0` (the steady density falls monotonically
    from 1 - N to 0). The measure returned is

    .. math::

        ε = |d\\hat V_c/d\\hat t| \\int_0^\\infty |∂\\hat n_{ss}/∂\\hat V|\\,d\\hat a
            \\,\\big/\\, (1 - N/N_0),

    the ratio of the L1 norms of the two sides of Eq 5; the quasi-steady
    approximation holds where ε ≪ 1. With time in τ_w, a quasi-steady
    relaxation has dV̂c/dt̂ = κ dV̂c/dt̂_relax, so ε ∝ κ.

    Parameters
    ----------
    V_hat : array_like
        Velocities V̂c, dimensionless, >= 0.
    dV_dt_hat : array_like
        dV̂c/dt̂ with t̂ in τ_w, same shape.
    params : StrongBondParams, optional
    n_age : int
        Age nodes per bond kind for the quadrature.

    Returns
    -------
    ndarray
        ε, dimensionless, same shape as *V_hat*.
    """
    p = _check_params(params)
    v = np.atleast_1d(np.asarray(V_hat, dtype=float))
    a_dot = np.abs(np.atleast_1d(np.asarray(dV_dt_hat, dtype=float)))
    v, a_dot = np.broadcast_arrays(v, a_dot)
    if np.any(~np.isfinite(v)) or np.any(v < 0):
        raise ParameterError("V_hat must be finite and >= 0")
    out = np.empty(v.shape)
    flat_v, flat_a, flat_o = v.ravel(), a_dot.ravel(), out.ravel()
    for i0 in range(0, flat_v.size, 256):
        vv = flat_v[i0:i0 + 256]
        flat_o[i0:i0 + 256] = flat_a[i0:i0 + 256] * _dn_dV_l1(vv, p, n_age)
    return out.reshape(np.shape(V_hat)) if np.ndim(V_hat) else out


def relaxation_validity(relaxation, kappa: float, t_hat: ArrayLike | None = None,
                        params: StrongBondParams | None = None) -> NDArray[np.float64]:
    """Eq 5's ratio along a quasi-steady relaxation (:func:`softbond.relax`)
    for a block with stiffness ratio κ.

    With time in τ_w the creep velocity changes at dV̂c/dt̂ = κ dV̂c/dt̂_relax,
    so the measure of :func:`quasi_steady_validity` is proportional to κ: it
    says for which κ the quasi-steady solution can be trusted.

    Parameters
    ----------
    relaxation : softbond.RelaxationResult
    kappa : float
        κ = K_b/(M N0), dimensionless, > 0.
    t_hat : array_like, optional
        Relaxation times t/t* (default the result's own grid).
    params : StrongBondParams, optional
        Default the relaxation's own parameters.

    Returns
    -------
    ndarray
        ε at each time, dimensionless.
    """
    kappa = _positive(kappa, "kappa (block-to-bond stiffness ratio K_b/(M N0))")
    p = params if params is not None else relaxation.params
    t = np.asarray(relaxation.t_hat if t_hat is None else t_hat, dtype=float)
    h = 1e-6 * np.maximum(t, 1e-3)
    V = np.asarray(relaxation.V_at(t), dtype=float)
    dV = (np.asarray(relaxation.V_at(t + h)) - np.asarray(relaxation.V_at(np.maximum(t - h, 0))))
    dV = dV / (t + h - np.maximum(t - h, 0))
    return quasi_steady_validity(V, kappa * dV, p)


def _dn_dV_l1(v, p, n_age):
    """∫|∂n_ss/∂V| dâ / (1 - N) at each v (central difference in V)."""
    hrel = 1e-4
    dv = np.maximum(hrel * v, 1e-7)
    vp, vm = v + dv, np.maximum(v - dv, 0.0)
    # age grid: up to where the rest survival is < 1e-18, denser for fast velocities
    k_min = min(p.weak_rest_rate, p.strong_rest_rate if math.isfinite(p.t_wsw) else np.inf)
    a_end = 42.0 / k_min
    if math.isfinite(p.t_wsw) and p.t_wsw > 0:
        a = np.concatenate([np.linspace(0, min(p.t_wsw, a_end), n_age),
                            p.t_wsw + np.geomspace(1e-6, max(a_end, p.t_wsw) - p.t_wsw + 1e-6,
                                                   n_age)])
    else:
        a = np.concatenate([np.linspace(0, 2.0, n_age), np.geomspace(2.0, a_end, n_age)[1:]])
    a = np.unique(a)

    def dens(vel):
        s = steady_state(vel, p)
        return (1.0 - s.bonds)[:, None] * np.exp(survival_log(vel[:, None], a[None, :], p))

    n_p, n_m = dens(vp), dens(vm)
    deriv = (n_p - n_m) / (vp - vm)[:, None]
    l1 = np.trapezoid(np.abs(deriv), a, axis=1)
    n0 = 1.0 - steady_state(v, p).bonds
    return l1 / n0


# -- the solver -------------------------------------------------------------------

def _check_params(params: Any) -> StrongBondParams:
    if params is None:
        return StrongBondParams()
    if not isinstance(params, StrongBondParams):
        raise ParameterError(
            f"params must be a softbond.StrongBondParams; got {type(params).__name__}")
    return params


def _positive(value: Any, name: str, *, allow_inf: bool = False) -> float:
    v = _real(value, name)
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ParameterError(f"{name} must be {'> 0' if allow_inf else 'finite and > 0'}; "
                             f"got {v!r}")
    return v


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
        self.max_steps = max_steps
        self.cohort_cap = max_cohorts
        self.forced_merges = 0
        self.t_wsw = p.t_wsw
        self.ln_cw = math.log(p.weak_rest_rate)
        self.ln_cs = p.log_strong_rest_rate  # the rate itself may underflow
        self.inv_lam = 1.0 / p.lambda_ws
        self.g = p.gamma_hat
        self.rate_scale = max(1.0, p.weak_rest_rate,
                              p.strong_rest_rate if math.isfinite(p.t_wsw) else 0.0)
        cap = 4096
        self.C = np.zeros((6, cap))  # rows: _cohorts.TB, XI, M, W, DXI, E
        self.strong = np.zeros(cap, dtype=np.bool_)
        self.kind = np.zeros(cap, dtype=np.int8)
        self.mnew = np.zeros(cap)
        self.nb = np.zeros((5, 64))  # newborn work rows: ALPHA, BETA, THETA, HNEW, DHNEW
        self.nc = 0
        self.t = 0.0
        self.x = 0.0
        self.Xp = 0.0
        self.N = 0.0
        self.Ns = 0.0
        self.sigma = 0.0
        self.births = _Kahan()
        self.ruptures = _Kahan()
        self.pruned = 0.0
        self.V_mid_prev = 0.0  # chord velocity of the last step
        self.steps = 0
        self.rejected = 0
        self.newton = 0
        self.max_cohorts = 0
        self.merge_mark = 0
        self.merge_every = 512

    # -- initial populations ----------------------------------------------------
    def age_cell(self, V: float) -> float:
        return _AGE_CELL * self.dt / max(self.rate_scale, abs(V))

    def start(self, kind: str, V0: float | None) -> None:
        p = self.p
        if kind == "empty":
            self._load(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0))
            self.Xp = 0.0
            return
        V = 0.0 if kind == "rest" else float(V0)
        edges = self._initial_edges(V)
        a = 0.5 * (edges[:-1] + edges[1:])
        w = np.diff(edges)
        g = np.exp(survival_log(V, a, p))
        S = float(np.sum(w * g))
        N = S / (1.0 + S)
        m = w * (1.0 - N) * g
        keep = m >= self.prune_tol
        a, m, w = a[keep], m[keep], w[keep]
        order = np.argsort(-a)  # oldest first
        a, m, w = a[order], m[order], w[order]
        self._load(-a, -V * a, m, w, V * w)
        self.Xp = self.sigma / self.kappa
        self.V_mid_prev = V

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
        l0 = float(survival_log(V, weak_end, p)) if weak_end < a_end else 0.0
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
                above = survival_log(V, mid, p) > levels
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
        p = self.p
        a_hi = 1.0
        for _ in range(200):
            if survival_log(V, a_hi, p) < math.log(1e-18):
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
        for name in ("strong", "kind", "mnew"):
            arr = getattr(self, name)
            g = np.zeros(new, dtype=arr.dtype)
            g[:cap] = arr
            setattr(self, name, g)

    def _ensure_nb(self, nsub: int) -> None:
        if nsub > self.nb.shape[1]:
            self.nb = np.zeros((5, max(nsub, 2 * self.nb.shape[1])))

    # -- one step ---------------------------------------------------------------
    def try_step(self, h: float, Vp: float, V_guess: float):
        """Solve a step of length h; returns (D, N_new, sigma, nsub) or None."""
        delta = self.age_cell(max(abs(V_guess), Vp))
        nsub = max(math.ceil(h / delta * (1.0 - 1e-12)), 1)
        self._ensure(self.nc + nsub)
        self._ensure_nb(nsub)
        Xp_new = self.Xp + Vp * h
        D, N_new, sig, status, its = _cohorts.solve_step(
            V_guess * h, self.nc, self.C, self.strong, self.kind, self.mnew, self.nb,
            self.t, self.x, Xp_new, h, nsub, self.N, self.kappa, self.t_wsw, self.ln_cw,
            self.ln_cs, self.inv_lam, self.g)
        self.newton += its
        if status != _cohorts.STATUS_OK:
            return None
        return D, N_new, sig, nsub

    def commit(self, h: float, Vp: float, D: float, N_new: float, nsub: int) -> None:
        nc, births, rupt, pruned, N, Ns, sig = _cohorts.commit_step(
            self.nc, self.C, self.strong, self.kind, self.mnew, self.nb, self.t, self.x, D, h,
            nsub, self.N, N_new, self.prune_tol, self.t_wsw, self.ln_cw, self.ln_cs,
            self.inv_lam)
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
        self.buf = np.empty((1024, 10))
        self.n = 0

    def add(self, it: _Integrator, V_mid: float, Vp: float, seg: int) -> None:
        if self.n == self.buf.shape[0]:
            self.buf = np.concatenate([self.buf, np.empty_like(self.buf)])
        self.buf[self.n] = (it.t, it.sigma, V_mid, Vp, it.x, it.N, it.Ns, it.births.s,
                            it.ruptures.s, seg)
        self.n += 1

    def arrays(self) -> NDArray[np.float64]:
        return self.buf[:self.n].copy()


def simulate(protocol: Sequence[Segment] | Segment, params: StrongBondParams | None = None, *,
             kappa: float, initial: str = "rest", initial_V_hat: float | None = None,
             dt: float = DEFAULT_DT, max_step: float = 5.0, min_step: float = 1e-13,
             prune_tol: float = 1e-17, max_stretch_step: float = 0.5,
             snapshot_times: Iterable[float] = (), max_steps: int = 5_000_000,
             max_cohorts: int = 200_000,
             callback: Callable[[float, float], None] | None = None,
             progress: bool = False) -> Simulation:
    """Integrate the time-dependent strong bond model (Eq 3) through a protocol.

    Parameters
    ----------
    protocol : Segment or sequence of Segment
        Legs of the puller's motion (:func:`slide`, :func:`hold`), in order.
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    kappa : float
        κ = K_b/(M N0) = τ_w/t*, dimensionless, > 0: the block's stiffness
        against the bonds'. The quasi-steady model is κ → 0.
    initial : {"rest", "empty", "steady"}
        The population at t̂ = 0: ``"rest"``, the steady distribution at
        V̂ = 0 (unstretched, σ̂ = 0); ``"empty"``, no bonds (fresh contact);
        ``"steady"``, steady sliding at *initial_V_hat* with the block
        loaded to σ̂0.
    initial_V_hat : float, optional
        Velocity of the initial steady sliding, dimensionless, > 0.
    dt : float
        Resolution, τ_w at unit velocity (see the module notes); the error
        is O(dt²). The default gives ~1e-5 relative in steady sliding.
    max_step, min_step : float
        Bounds on the time step, τ_w. A step that cannot be solved even at
        *min_step* raises :class:`SolverError`.
    prune_tol : float
        Cohorts with fewer bonds than this (fraction of N0) are dropped and
        counted as ruptured.
    max_stretch_step : float
        Largest base displacement per step (robustness), dimensionless.
    snapshot_times : iterable of float
        Times (τ_w) at which to keep the age distribution
        (:class:`AgeSnapshot`); the steps are made to land on them.
    max_steps : int
        Give up (SolverError) after this many steps.
    max_cohorts : int
        Memory cap: above it, neighbouring cohorts are merged with
        progressively looser criteria (counted in ``stats["forced_merges"]``;
        the accuracy is then no longer O(dt²)).
    callback : callable, optional
        ``callback(t_hat, t_end)`` after every step (progress bars).
    progress : bool
        Show a progress bar (simulated time, τ_w) on stderr.

    Returns
    -------
    Simulation

    Raises
    ------
    ParameterError
        On bad arguments.
    SolverError
        If a step cannot be solved (the message says where and why).
    """
    if progress:  # a bar on stderr, moved by the solver's callback
        from ._progress import progress_callback

        with progress_callback(None, unit="tau_w", desc="simulate", chain=callback) as cb:
            return simulate(protocol, params, kappa=kappa, initial=initial,
                            initial_V_hat=initial_V_hat, dt=dt, max_step=max_step,
                            min_step=min_step, prune_tol=prune_tol,
                            max_stretch_step=max_stretch_step, snapshot_times=snapshot_times,
                            max_steps=max_steps, max_cohorts=max_cohorts, callback=cb)
    p = _check_params(params)
    segs = (protocol,) if isinstance(protocol, Segment) else tuple(protocol)
    if not segs or not all(isinstance(s, Segment) for s in segs):
        raise ParameterError("protocol must be a non-empty sequence of softbond Segment "
                             "(see softbond.slide, softbond.hold)")
    kappa = _positive(kappa, "kappa (block-to-bond stiffness ratio K_b/(M N0))")
    dt = _positive(dt, "dt (resolution, tau_w)")
    max_step = _positive(max_step, "max_step (tau_w)")
    min_step = _positive(min_step, "min_step (tau_w)")
    prune_tol = _positive(prune_tol, "prune_tol")
    max_stretch_step = _positive(max_stretch_step, "max_stretch_step")
    if initial not in _INITIAL_KINDS:
        raise ParameterError(f"initial must be one of {', '.join(_INITIAL_KINDS)}; "
                             f"got {initial!r}")
    if initial == "steady":
        if initial_V_hat is None:
            raise ParameterError("initial='steady' needs initial_V_hat (the sliding velocity)")
        initial_V_hat = _positive(initial_V_hat, "initial_V_hat (initial sliding velocity)")
    elif initial_V_hat is not None:
        raise ParameterError(f"initial_V_hat is only for initial='steady' (got initial="
                             f"{initial!r})")
    t_total = float(sum(s.duration for s in segs))
    snaps = sorted(_real(s, "snapshot_times") for s in snapshot_times)
    if snaps and (snaps[0] < 0 or snaps[-1] > t_total):
        raise ParameterError(f"snapshot_times must lie in [0, {t_total:g}] (the protocol's "
                             f"length in tau_w); got {snaps[0]:g} ... {snaps[-1]:g}")

    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise ParameterError(f"max_steps must be an integer >= 1; got {max_steps!r}")
    if isinstance(max_cohorts, bool) or not isinstance(max_cohorts, int) or max_cohorts < 1000:
        raise ParameterError(f"max_cohorts must be an integer >= 1000; got {max_cohorts!r}")
    it = _Integrator(p, kappa, dt, max_step, min_step, prune_tol, max_stretch_step, max_steps,
                     max_cohorts)
    it.start(initial, initial_V_hat)
    it.merge()
    it.enforce_cap()
    it.max_cohorts = it.nc
    rec = _Recorder()
    V0 = initial_V_hat if initial == "steady" else 0.0
    rec.add(it, V0, V0, -1)
    snapshots: list[AgeSnapshot] = []
    snap_i = 0
    while snap_i < len(snaps) and snaps[snap_i] <= 0.0:
        snapshots.append(it.snapshot())
        snap_i += 1

    t_start = 0.0
    for k, seg in enumerate(segs):
        t_end = t_start + seg.duration
        _run_leg(it, rec, seg, k, t_end, snaps, snap_i, snapshots, t_total, callback)
        snap_i = len(snapshots)
        t_start = t_end

    arr = rec.arrays()
    seg_col = arr[:, 9].astype(np.int64)
    V_nodes = _velocity_at_nodes(arr[:, 0], arr[:, 2], seg_col)
    return Simulation(
        t_hat=arr[:, 0], sigma_hat=arr[:, 1], V_hat=V_nodes, puller_V_hat=arr[:, 3],
        x_hat=arr[:, 4], bonds=arr[:, 5], strong_bonds=arr[:, 6], births=arr[:, 7],
        ruptures=arr[:, 8], segment=seg_col, kappa=kappa, params=p, protocol=segs,
        initial=initial, initial_V_hat=initial_V_hat, dt=dt, snapshots=tuple(snapshots),
        stats={"steps": it.steps, "rejected_steps": it.rejected,
               "newton_iterations": it.newton, "max_cohorts": it.max_cohorts,
               "final_cohorts": it.nc, "pruned_bonds": it.pruned,
               "forced_merges": it.forced_merges},
    )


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
             callback) -> None:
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
                if abs(D) > 2.0 * it.max_stretch_step and h > it.min_step:
                    it.rejected += 1
                    V_guess = V_mid
                    h = max(h * it.max_stretch_step / abs(D), it.min_step)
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
            h_new = min(h_new, it.max_stretch_step / abs(V_mid))
        h = max(min(h_new, it.max_step), it.min_step)


# -- slide-hold-slide ----------------------------------------------------------------

@dataclass(frozen=True)
class HoldSlideSeries(TableResult):
    """Peak friction on re-sliding after holds of different lengths.

    Attributes
    ----------
    hold_t_hat : ndarray
        Hold durations, τ_w.
    peak_sigma_hat : ndarray
        Highest stress while re-sliding (the static friction), dimensionless.
    peak_minus_steady : ndarray
        peak_sigma_hat - σ̂0(V̂), dimensionless (the overshoot).
    peak_delay_t_hat : ndarray
        Time from the start of the re-slide to the peak, τ_w.
    hold_end_sigma_hat : ndarray
        Stress at the end of the hold (relaxed), dimensionless.
    hold_end_strong_bonds : ndarray
        N_s/N0 at the end of the hold.
    interior_peak : ndarray of bool
        True when the peak lies inside the re-slide leg (an overshoot), False
        when the stress was still rising at its end.
    V_hat : float
        Sliding velocity before and after the holds.
    steady_sigma_hat : float
        σ̂0(V̂), closed form (Eq 42).
    kappa : float
    params : StrongBondParams
    runs : tuple of Simulation
        The simulations, when kept.
    """

    hold_t_hat: NDArray[np.float64]
    peak_sigma_hat: NDArray[np.float64]
    peak_minus_steady: NDArray[np.float64]
    peak_delay_t_hat: NDArray[np.float64]
    hold_end_sigma_hat: NDArray[np.float64]
    hold_end_strong_bonds: NDArray[np.float64]
    interior_peak: NDArray[np.bool_]
    V_hat: float
    steady_sigma_hat: float
    kappa: float
    params: StrongBondParams
    runs: tuple[Simulation, ...] = ()

    _plot_function = "plot_hold_slide"

    def _repr_title(self) -> str:
        return (f"slide-hold-slide at V_hat = {self.V_hat:.6g}, {self.hold_t_hat.size} "
                f"hold(s), kappa = {self.kappa:.6g}")

    @property
    def hold_t_relax(self) -> NDArray[np.float64]:
        """Hold durations in the relaxation scale κ t̂."""
        return self.kappa * self.hold_t_hat

    def columns(self) -> dict[str, NDArray[Any]]:
        return {"hold_t_hat": self.hold_t_hat, "hold_t_relax": self.hold_t_relax,
                "peak_sigma_hat": self.peak_sigma_hat,
                "peak_minus_steady": self.peak_minus_steady,
                "peak_delay_t_hat": self.peak_delay_t_hat,
                "hold_end_sigma_hat": self.hold_end_sigma_hat,
                "hold_end_strong_bonds": self.hold_end_strong_bonds,
                "interior_peak": self.interior_peak.astype(np.int64)}

    def metadata(self) -> dict[str, Any]:
        return {"V_hat": self.V_hat, "steady_sigma_hat": self.steady_sigma_hat,
                "kappa": self.kappa, "params": self.params.to_dict()}


def slide_hold_slide(V_hat: float, hold_times: ArrayLike,
                     params: StrongBondParams | None = None, *, kappa: float,
                     reslide_duration: float | None = None, dt: float = DEFAULT_DT,
                     keep_runs: bool = False,
                     callback: Callable[[float, float], None] | None = None,
                     progress: bool = False, **solver_options: Any) -> HoldSlideSeries:
    """Static friction against waiting time: slide, hold, re-slide.

    For each hold time t_h: steady sliding at V̂ (the initial state), a hold
    of t_h τ_w (the puller stopped, the block relaxing while bonds age and
    turn strong), then re-sliding at V̂; the peak stress of the re-slide is
    the static friction after waiting t_h.

    Parameters
    ----------
    V_hat : float
        Sliding velocity, dimensionless, > 0.
    hold_times : array_like
        Hold durations, τ_w, > 0.
    params : StrongBondParams, optional
    kappa : float
        κ = K_b/(M N0), dimensionless, > 0.
    reslide_duration : float, optional
        Length of the re-slide, τ_w. Default: long enough for the puller to
        travel three times the steady spring stretch σ̂0/κ, and at least
        20 τ_w.
    dt : float
        Resolution (see :func:`simulate`).
    keep_runs : bool
        Keep every :class:`Simulation` in ``runs``.
    callback : callable, optional
        ``callback(done, total)`` with the summed simulated time.
    progress : bool
        Show a progress bar (summed simulated time, τ_w) on stderr.
    **solver_options
        Passed to :func:`simulate`.

    Returns
    -------
    HoldSlideSeries
    """
    if progress:
        from ._progress import progress_callback

        with progress_callback(None, unit="tau_w", desc="slide-hold-slide",
                               chain=callback) as cb:
            return slide_hold_slide(V_hat, hold_times, params, kappa=kappa,
                                    reslide_duration=reslide_duration, dt=dt,
                                    keep_runs=keep_runs, callback=cb, **solver_options)
    p = _check_params(params)
    V = _positive(V_hat, "V_hat (sliding velocity)")
    kappa = _positive(kappa, "kappa (block-to-bond stiffness ratio K_b/(M N0))")
    holds = np.atleast_1d(np.asarray(hold_times, dtype=float))
    if holds.ndim != 1 or holds.size == 0 or np.any(~np.isfinite(holds)) or np.any(holds <= 0):
        raise ParameterError("hold_times must be a non-empty list of finite durations > 0 "
                             "(tau_w)")
    sigma0 = float(steady_state(V, p).sigma_hat)
    if reslide_duration is None:
        reslide_duration = max(20.0, 3.0 * sigma0 / (kappa * V))
    reslide_duration = _positive(reslide_duration, "reslide_duration (tau_w)")
    total = float(np.sum(holds) + holds.size * reslide_duration)
    done = 0.0
    out = {k: np.empty(holds.size) for k in ("peak", "delay", "hs", "hn")}
    interior = np.zeros(holds.size, dtype=bool)
    runs = []
    for i, th in enumerate(holds):
        cb = None
        if callback is not None:
            def cb(t, _tot, base=done):
                callback(base + t, total)
        sim = simulate([hold(th), slide(V, reslide_duration)], p, kappa=kappa,
                       initial="steady", initial_V_hat=V, dt=dt, callback=cb,
                       **solver_options)
        done += th + reslide_duration
        s_hold = sim.segment_slice(0)
        s_re = sim.segment_slice(1)
        sig = sim.sigma_hat[s_re]
        j = int(np.argmax(sig))
        out["peak"][i] = sig[j]
        out["delay"][i] = sim.t_hat[s_re][j] - th
        out["hs"][i] = sim.sigma_hat[s_hold][-1]
        out["hn"][i] = sim.strong_bonds[s_hold][-1]
        interior[i] = j < sig.size - 1 and sig[j] > sig[-1] * (1 + 1e-9)
        if keep_runs:
            runs.append(sim)
    return HoldSlideSeries(
        hold_t_hat=holds, peak_sigma_hat=out["peak"], peak_minus_steady=out["peak"] - sigma0,
        peak_delay_t_hat=out["delay"], hold_end_sigma_hat=out["hs"],
        hold_end_strong_bonds=out["hn"], interior_peak=interior, V_hat=V,
        steady_sigma_hat=sigma0, kappa=kappa, params=p, runs=tuple(runs))
