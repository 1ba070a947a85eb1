"""Results of the time-dependent model: the trajectory and age snapshots."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._results import BoolArray, FloatArray, IntArray, ResultRepr, TableResult
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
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
