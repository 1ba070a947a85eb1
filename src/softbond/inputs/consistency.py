"""Molecular estimates against fitted scales: :func:`check_consistency`.

When a :class:`~softbond.inputs.physical.PhysicalSystem` carries molecular values
beside its scales, :func:`check_consistency` (also
:meth:`PhysicalSystem.consistency`) compares each scale with the value the
molecular parameters imply and warns (:class:`~softbond.errors.SoftbondWarning`)
about each mismatch. The result is a :class:`ConsistencyReport` of
:class:`ConsistencyCheck` rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .._checks import as_real
from .._results import ResultRepr
from ..errors import ParameterError
from ..errors import warn as warn_at_caller
from .molecular import MolecularParameters
from .params import StrongBondParams
from .scales import kappa_from_stiffness, kappa_from_times

if TYPE_CHECKING:
    from .physical import PhysicalSystem

__all__ = ["ConsistencyCheck", "ConsistencyReport", "check_consistency"]


def check_consistency(system: PhysicalSystem, params: StrongBondParams | None = None, *,
                      rtol: float = 0.1, warn: bool = True) -> ConsistencyReport:
    """Compare *system*'s scales with what its molecular values imply
    (see :meth:`softbond.inputs.physical.PhysicalSystem.consistency` for the checks
    and the arguments)."""
    rtol = as_real(rtol, "rtol", "relative tolerance", positive=True, finite=True)
    m = system.molecular or MolecularParameters()
    checks: list[ConsistencyCheck] = []

    def add(quantity, unit, implied, given, route, hint=""):
        checks.append(ConsistencyCheck(quantity=quantity, unit=unit, implied=implied,
                                       given=given, route=route, rtol=rtol, hint=hint))

    if m.sigma_star is not None:
        n0 = system.sigma_star * m.lambda_w / m.kT
        add("sigma_star", "Pa", m.sigma_star, system.sigma_star, "k_B T N0 / lambda_w",
            f"the given sigma_star and lambda_w, kT imply N0 = {n0:.4g} 1/m^2")
    if m.V_star is not None:
        mm = m.kT / (m.tau_w * m.lambda_w * system.V_star)
        add("V_star", "m/s", m.V_star, system.V_star, "k_B T / (tau_w lambda_w M)",
            f"the given V_star and tau_w, lambda_w, kT imply M = {mm:.4g} N/m")
    if system.K_b is not None and m.tau_w is not None and m.M is not None \
            and m.N0 is not None:
        add("kappa", "", kappa_from_stiffness(system.K_b, m.M, m.N0),
            kappa_from_times(m.tau_w, system.t_star),
            "K_b / (M N0)", "the given value is tau_w / t* = tau_w K_b V_star / "
            "sigma_star, the kappa that goes with the scales")
    if params is not None:
        if not isinstance(params, StrongBondParams):
            raise ParameterError("params must be a StrongBondParams; "
                                 f"got {type(params).__name__}")
        if m.gamma_hat is not None:
            add("gamma_hat", "", m.gamma_hat, params.gamma_hat, "gamma / (tau_w M)")
        if m.tau_w is not None and m.tau_s is not None:
            add("tau_ws", "", m.tau_w / m.tau_s, params.tau_ws, "tau_w / tau_s")
        if m.lambda_w is not None and m.lambda_s is not None:
            add("lambda_ws", "", m.lambda_w / m.lambda_s, params.lambda_ws,
                "lambda_w / lambda_s")
        if m.t_ws is not None and m.tau_w is not None:
            add("t_wsw", "", m.t_ws / m.tau_w, params.t_wsw, "t_ws / tau_w")
    report = ConsistencyReport(checks=tuple(checks), rtol=rtol)
    if warn:
        for c in report.mismatches:
            warn_at_caller(c.message)  # a SoftbondWarning at the caller's line
    return report


@dataclass(frozen=True, slots=True)
class ConsistencyCheck(ResultRepr):
    """One comparison of a given value with the value molecular parameters imply.

    Attributes
    ----------
    quantity : str
        Name of the compared quantity (``"V_star"``, ``"sigma_star"``, ...).
    unit : str
        SI unit of *implied* and *given* (``""``: dimensionless).
    implied : float
        Value computed from the molecular parameters (*route*).
    given : float
        Value held by the system or parameter set.
    route : str
        The formula that gives *implied*.
    rtol : float
        Tolerance of the check (see :meth:`PhysicalSystem.consistency`).
    hint : str
        What the given value would imply instead, where useful.
    """

    quantity: str
    unit: str
    implied: float
    given: float
    route: str
    rtol: float = 0.1
    hint: str = ""

    @property
    def ratio(self) -> float:
        """implied / given, dimensionless."""
        return self.implied / self.given if self.given != 0 else math.inf

    @property
    def ok(self) -> bool:
        """True when the ratio is within [1/(1+rtol), 1+rtol]."""
        if self.given == 0 or self.implied == 0:
            return self.given == self.implied
        return 1 / (1 + self.rtol) <= self.ratio <= 1 + self.rtol

    @property
    def message(self) -> str:
        """One line with the numbers."""
        unit = f" {self.unit}" if self.unit else ""
        verdict = "consistent" if self.ok else "MISMATCH"
        text = (f"{self.quantity}: molecular parameters give {self.route} = "
                f"{self.implied:.4g}{unit}, {self.ratio:.4g} times the given "
                f"{self.given:.4g}{unit} ({verdict})")
        return f"{text}; {self.hint}" if self.hint and not self.ok else text

    def to_dict(self) -> dict[str, Any]:
        return {"quantity": self.quantity, "unit": self.unit, "implied": self.implied,
                "given": self.given, "ratio": self.ratio, "ok": self.ok, "route": self.route,
                "message": self.message}


@dataclass(frozen=True, slots=True)
class ConsistencyReport(ResultRepr):
    """All checks made by :meth:`PhysicalSystem.consistency`."""

    checks: tuple[ConsistencyCheck, ...] = ()
    rtol: float = 0.1

    def _repr_title(self) -> str:
        if not self.checks:
            return "nothing to check"
        bad = len(self.mismatches)
        return f"{len(self.checks)} check(s), {bad} mismatch(es), rtol = {self.rtol:g}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        return [(c.quantity, f"implied/given = {c.ratio:.4g} "
                             f"({'consistent' if c.ok else 'MISMATCH'})") for c in self.checks]

    @property
    def mismatches(self) -> tuple[ConsistencyCheck, ...]:
        """The failed checks."""
        return tuple(c for c in self.checks if not c.ok)

    @property
    def ok(self) -> bool:
        """True when no check failed (also when nothing could be checked)."""
        return not self.mismatches

    def __getitem__(self, quantity: str) -> ConsistencyCheck:
        for c in self.checks:
            if c.quantity == quantity:
                return c
        raise KeyError(f"no check of {quantity!r}; checked: "
                       f"{', '.join(c.quantity for c in self.checks) or 'nothing'}")

    def __str__(self) -> str:
        if not self.checks:
            return "consistency: nothing to check (no molecular parameters with the scales)"
        return "\n".join(c.message for c in self.checks)

    def to_dict(self) -> dict[str, Any]:
        return {"rtol": self.rtol, "ok": self.ok, "checks": [c.to_dict() for c in self.checks]}
