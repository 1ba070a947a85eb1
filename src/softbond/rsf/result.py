"""RateStateResult: the RSF parameters a bond population implies."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._results import TableResult
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..inputs.physical import PhysicalSystem
from .fit import NAMES, RSFFit
from .steps import VelocityStep


def check_system(system: Any) -> Any:
    """*system*, checked: None or a PhysicalSystem that can give the SI slip unit."""
    if system is None:
        return None
    if not isinstance(system, PhysicalSystem):
        raise ParameterError("system must be a softbond.PhysicalSystem (e.g. "
                             f"sb.experiment('gelatin-5pct').system); got {type(system).__name__}")
    if system.K_b is None and system.tau_w is None:
        raise ParameterError("system: SI slips and hold times need tau_w (molecular) or K_b (then "
                             "tau_w = kappa t*); this system has neither")
    return system


@dataclass(frozen=True)
class RateStateResult(TableResult):
    """Rate-and-state parameters of the full model at V̂ and κ (frozen).

    One table row per fit: each velocity step alone with each state law,
    and (with ``joint=True``) all steps together.

    Attributes
    ----------
    params : StrongBondParams
    V_hat : float
        Velocity before the steps, dimensionless.
    kappa : float
        κ = K_b/(M N0) of the block, dimensionless.
    steps : tuple of VelocityStep
        The full model's responses.
    fits : tuple of RSFFit
        Per step and law, then the joint fits (``ratios`` has every step).
    steady_log_slope : float
        V̂ dσ̂0/dV̂ from the steady law (Eq 42), dimensionless: the A - B of
        an RSF law in the limit of small steps. Positive: velocity
        strengthening; negative: weakening.
    better_law : str
        The state law with the smaller total χ² over the single-step fits.
    system : PhysicalSystem or None
        Physical scales for the SI columns.
    kappa_c : float or None
        The full model's critical stiffness κ_c(V̂) (linear stability of
        steady sliding), when known; the table then gives the ratio
        (B - A)/D_c / κ_c. None: not computed here.
    """

    params: StrongBondParams
    V_hat: float
    kappa: float
    steps: tuple[VelocityStep, ...]
    fits: tuple[RSFFit, ...]
    steady_log_slope: float
    better_law: str
    system: Any = None
    kappa_c: float | None = None

    _plot_function = "plot_rate_state"

    @property
    def regime(self) -> str:
        """``"velocity strengthening"`` or ``"velocity weakening"`` at V̂."""
        return "velocity strengthening" if self.steady_log_slope > 0 else "velocity weakening"

    def fit(self, ratio: float | None = None, law: str | None = None) -> RSFFit:
        """The fit of the step *ratio* (None: the joint fit) with *law*
        (default :attr:`better_law`)."""
        law = law or self.better_law
        for f in self.fits:
            joint = len(f.ratios) > 1
            if f.law == law and ((ratio is None and joint) or
                                 (ratio is not None and not joint and
                                  math.isclose(f.ratios[0], ratio, rel_tol=1e-9))):
                return f
        raise ParameterError(f"no {law}-law fit of step {ratio!r}; steps: "
                             f"{[s.ratio for s in self.steps]}")

    def length_unit_m(self) -> float:
        """The SI length of the slip unit k_BT/(λ_w M) = V*_w τ_w [m]: τ_w from
        the system's molecular values, else τ_w = κ t* with this run's κ."""
        s = self.system
        tau_w = s.tau_w if s.tau_w is not None else self.kappa * s.t_star
        return s.V_star * tau_w

    def _repr_title(self) -> str:
        return (f"RSF from the bond model at V_hat = {self.V_hat:.6g}, kappa = "
                f"{self.kappa:.6g} ({self.regime}); better law: {self.better_law}")

    def _repr_items(self) -> list[tuple[str, Any]]:
        items: list[tuple[str, Any]] = [("V_hat dsigma0/dV_hat", self.steady_log_slope)]
        for f in self.fits:
            if f.law != self.better_law:
                continue
            tag = "joint" if len(f.ratios) > 1 else f"x{f.ratios[0]:.4g}"
            items.append((f"{tag}", f"A {f.A:.4g}, B {f.B:.4g}, D_c {f.D_c:.4g}, A-B "
                                    f"{f.A_minus_B:.4g}, (B-A)/D_c {f.critical_stiffness:.4g}"
                                    f", rms {f.rms:.2g}"))
        if self.kappa_c is not None:
            items.append(("kappa_c", self.kappa_c))
        return items

    def columns(self) -> dict[str, NDArray[Any]]:
        secant = {s.ratio: s.secant_slope for s in self.steps}
        rows: dict[str, list] = {k: [] for k in (
            "law", "step_ratio", "A", "A_lo", "A_hi", "B", "B_lo", "B_hi", "D_c", "D_c_lo",
            "D_c_hi", "A_minus_B", "steady_secant_slope", "critical_stiffness", "rms")}
        for f in self.fits:
            joint = len(f.ratios) > 1
            rows["law"].append(f.law)
            rows["step_ratio"].append(math.nan if joint else f.ratios[0])
            for n in NAMES:
                rows[n].append(getattr(f, n))
                rows[f"{n}_lo"].append(f.intervals[n][1][0])
                rows[f"{n}_hi"].append(f.intervals[n][1][1])
            rows["A_minus_B"].append(f.A_minus_B)
            rows["steady_secant_slope"].append(
                self.steady_log_slope if joint else secant[f.ratios[0]])
            rows["critical_stiffness"].append(f.critical_stiffness)
            rows["rms"].append(f.rms)
        cols = {k: np.asarray(v) for k, v in rows.items()}
        if self.kappa_c is not None:
            cols["critical_stiffness_over_kappa_c"] = cols["critical_stiffness"] / self.kappa_c
        if self.system is not None:
            s = self.system
            L = self.length_unit_m()
            for n in ("A", "B"):
                cols[f"{n}_Pa"] = cols[n] * s.sigma_star
            cols["D_c_m"] = cols["D_c"] * L
            cols["critical_stiffness_Pa_per_m"] = cols["critical_stiffness"] * s.sigma_star / L
        return cols

    def metadata(self) -> dict[str, Any]:
        d = {"V_hat": self.V_hat, "kappa": self.kappa, "params": self.params.to_dict(),
             "steady_log_slope": self.steady_log_slope, "regime": self.regime,
             "better_law": self.better_law, "kappa_c": self.kappa_c,
             "steps": [{"ratio": s.ratio, "steady_change": s.steady_change,
                        "settle_error": s.settle_error} for s in self.steps],
             "note": "step_ratio NaN marks the joint fit of all steps; A_lo/A_hi etc. are "
                     "the 1-sigma profile intervals (errors scaled by the reduced chi2)"}
        if self.system is not None:
            d["system"] = self.system.to_dict()
            d["length_unit_m"] = self.length_unit_m()
        return d
