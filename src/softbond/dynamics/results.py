"""Results of the time-dependent model: the trajectory and age snapshots."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real_array
from .._results import BoolArray, FloatArray, IntArray, ResultRepr, TableResult
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..steady import steady_state
from .segments import Segment
from .validity import _node_derivative, quasi_steady_validity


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
    a_hat: FloatArray
    stretch: FloatArray
    bonds: FloatArray
    width: FloatArray
    strong: BoolArray
    strong_share: FloatArray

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
        pruned bonds; for the hybrid also ``handovers``,
        ``quasi_steady_t_hat`` (τ_w spent on the quasi-steady law) and
        ``error_estimate_max``.
    method : str
        ``"direct"`` or ``"hybrid"`` (see :func:`simulate`).
    error_sigma_hat : ndarray or None
        Hybrid only: the estimated bound on ``|σ̂ - σ̂_direct|`` at each row
        (the direct method at the same ``dt``), dimensionless.
    quasi_steady : ndarray of bool or None
        Hybrid only: rows computed from the quasi-steady law.
    dense_phases : tuple
        Hybrid only: each quasi-steady phase's V̂(t̂) from its integrator's
        dense output, read by :meth:`sigma_at` and :meth:`V_at`, which
        evaluate the run between its rows (there far apart at small κ).
    """

    t_hat: FloatArray
    sigma_hat: FloatArray
    V_hat: FloatArray
    puller_V_hat: FloatArray
    x_hat: FloatArray
    bonds: FloatArray
    strong_bonds: FloatArray
    births: FloatArray
    ruptures: FloatArray
    segment: IntArray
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
        return (f"time-dependent run ({self.method}), {len(self.protocol)} segment(s), "
                f"kappa = {self.kappa:.6g}, {self.t_hat.size} points")

    def _repr_items(self) -> list[tuple[str, Any]]:
        names = ("t_hat", "sigma_hat", "V_hat", "bonds", "strong_bonds", "protocol",
                 "initial", "dt", "params")
        items = [(n, getattr(self, n)) for n in names]
        return [*items, ("snapshots", f"{len(self.snapshots)} AgeSnapshot(s)")]
    method: str = "direct"
    error_sigma_hat: FloatArray | None = None
    quasi_steady: BoolArray | None = None
    #: the hybrid's quasi-steady phases, each V̂(t̂) from its integrator's dense
    #: output (:class:`~softbond.dynamics.hybrid.QSDense`): what sigma_at reads there
    dense_phases: tuple[Any, ...] = field(default=(), repr=False, compare=False)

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
            if not 0 <= index < len(self.protocol):
                raise ParameterError(f"no protocol leg {index}; there are {len(self.protocol)} "
                                     f"(0 to {len(self.protocol) - 1})")
            # a leg too short for a step at the resolution of the times (1e-300 tau_w
            # after t_hat = 0): it starts and ends at the last row before it
            before = np.flatnonzero(self.segment < index)
            i = int(before[-1]) if before.size else 0
            return slice(i, i + 1)
        return slice(max(int(rows[0]) - 1, 0), int(rows[-1]) + 1)

    def sigma_at(self, t_hat: ArrayLike):
        """Stress σ̂ at any times *t_hat* of the run (τ_w), between the rows too.

        On the hybrid's quasi-steady phases (``quasi_steady`` rows) σ̂ = σ̂0(V̂)
        at the V̂ of the integrator's dense output (7th order, rtol 1e-10: the
        rows there can be far apart, up to 0.8 t* at κ = 3e-8, where linear
        interpolation of the rows is off by 1e-3 σ̂0). Between the cohort
        solver's rows, a cubic Hermite interpolant with the exact rates
        dσ̂/dt̂ = κ(V̂_p - V̂) at both ends (error O(h⁴) in the step h, far below
        the solver's own O(dt²)). So the stated accuracy holds between rows:
        ``error_sigma_hat`` (hybrid) or the resolution *dt* (direct).

        Parameters
        ----------
        t_hat : float or array_like
            Times, τ_w, within ``[t_hat[0], t_hat[-1]]``.

        Returns
        -------
        float or ndarray
            σ̂, dimensionless, the shape of *t_hat*.
        """
        return self.evaluate(t_hat)["sigma_hat"]

    def V_at(self, t_hat: ArrayLike):
        """Base velocity V̂c at times *t_hat* (τ_w), dimensionless: the dense
        output on quasi-steady phases, linear between the cohort solver's rows
        (second order, as the rows' ``V_hat`` itself)."""
        return self.evaluate(t_hat)["V_hat"]

    def evaluate(self, t_hat: ArrayLike) -> dict[str, Any]:
        """σ̂, V̂c, N/N0 and N_s/N0 at times *t_hat* (τ_w), between rows too.

        σ̂ as :meth:`sigma_at`, V̂c as :meth:`V_at`; the bond fractions are
        the steady state's at V̂c on quasi-steady phases (as their rows are)
        and linear between the cohort solver's rows.

        Returns
        -------
        dict
            ``t_hat``, ``sigma_hat``, ``V_hat``, ``bonds``, ``strong_bonds``
            (dimensionless), each a float or an array of the shape of *t_hat*.
        """
        t_all = self.t_hat
        t = as_real_array(t_hat, "t_hat", "time / tau_w", lo=float(t_all[0]),
                          hi=float(t_all[-1]), finite=True)
        tt = np.atleast_1d(t).ravel()
        out = {k: np.empty(tt.size) for k in ("sigma_hat", "V_hat", "bonds", "strong_bonds")}
        done = np.zeros(tt.size, dtype=bool)
        for ph in self.dense_phases:
            on = ~done & (tt >= ph.t0) & (tt <= ph.t1)
            if on.any():
                v = ph.V(tt[on])
                st = steady_state(v, self.params)
                for k, x in (("V_hat", v), ("sigma_hat", st.sigma_hat), ("bonds", st.bonds),
                             ("strong_bonds", st.strong_bonds)):
                    out[k][on] = x
                done |= on
        rest = np.flatnonzero(~done)
        if rest.size:
            for k, x in _between_rows(self, tt[rest]).items():
                out[k][rest] = x
        out["t_hat"] = tt
        if t.ndim == 0:
            return {k: float(x[0]) for k, x in out.items()}
        return {k: x.reshape(t.shape) for k, x in out.items()}

    def eq5_ratio(self) -> NDArray[np.float64]:
        """The validity measure of the quasi-steady approximation (Eq 5)
        along the trajectory; see :func:`quasi_steady_validity`."""
        dVdt = _node_derivative(self.t_hat, self.V_hat, self.segment)
        return quasi_steady_validity(self.V_hat, dVdt, self.params)

    def columns(self) -> dict[str, NDArray[Any]]:
        cols = {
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
        if self.error_sigma_hat is not None:
            cols["error_sigma_hat"] = self.error_sigma_hat
        if self.quasi_steady is not None:
            cols["quasi_steady"] = self.quasi_steady.astype(np.int64)
        return cols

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
                "dt": self.dt, "stats": dict(self.stats), "method": self.method,
                "snapshot_times": [s.t_hat for s in self.snapshots]}


def _between_rows(sim: Simulation, t: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """σ̂, V̂, N, N_s at times *t* between rows: σ̂ by cubic Hermite with dσ̂/dt̂ =
    κ(V̂_p - V̂) at both ends (V̂_p of the leg ending at the later row), the rest linear."""
    rows = sim.t_hat
    i = np.clip(np.searchsorted(rows, t, side="right") - 1, 0, max(rows.size - 2, 0))
    j = np.minimum(i + 1, rows.size - 1)
    h = rows[j] - rows[i]
    safe = np.where(h > 0, h, 1.0)
    x = np.where(h > 0, (t - rows[i]) / safe, 0.0)
    vp = sim.puller_V_hat[j]
    d0 = sim.kappa * (vp - sim.V_hat[i]) * h
    d1 = sim.kappa * (vp - sim.V_hat[j]) * h
    s0, s1 = sim.sigma_hat[i], sim.sigma_hat[j]
    x2, x3 = x * x, x * x * x
    sig = (2 * x3 - 3 * x2 + 1) * s0 + (x3 - 2 * x2 + x) * d0 + (-2 * x3 + 3 * x2) * s1 \
        + (x3 - x2) * d1
    out = {"sigma_hat": sig}
    for k in ("V_hat", "bonds", "strong_bonds"):
        y = getattr(sim, k)
        out[k] = y[i] + x * (y[j] - y[i])
    return out
