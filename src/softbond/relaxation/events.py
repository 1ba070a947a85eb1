"""The one event vocabulary of a quasi-steady relaxation, shared by every front.

A relaxation ends in one of :data:`EVENTS`: ``"completed"`` (reached the
last time asked, through any folds), ``"runaway"`` (V̂0 on a
velocity-weakening branch: F'(V̂0) <= 0, no quasi-steady solution) or, with
``at_fold="stop"`` only, ``"impasse"`` (F' reaches 0 on the way down).
:class:`RelaxationResult` (:func:`relax`) carries it in ``event``;
:func:`relaxation_stress` raises :class:`RelaxationEnded` with it; sweeps map it to their
netCDF codes (:data:`softbond.sweep.EVENT_CODES`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError, SolverError

#: how a quasi-steady relaxation ends
COMPLETED, RUNAWAY, IMPASSE = "completed", "runaway", "impasse"
EVENTS = (COMPLETED, RUNAWAY, IMPASSE)
#: what a relaxation does at a fold of the steady law: jump to the slow branch, or stop
AT_FOLD = ("jump", "stop")


def check_at_fold(at_fold: str) -> str:
    """*at_fold* if it is one of :data:`AT_FOLD`, else ParameterError."""
    if at_fold not in AT_FOLD:
        raise ParameterError(f"at_fold must be one of {', '.join(AT_FOLD)} (what to do at a fold "
                             f"of the steady law); got {at_fold!r}")
    return at_fold


class RelaxationEnded(SolverError):
    """The quasi-steady relaxation ends before the times asked: ``event`` is
    "runaway" (V̂0 on a velocity-weakening branch) or, with at_fold="stop",
    "impasse" (a fold), from :data:`EVENTS`."""

    def __init__(self, event: str, t_hat: float, V0_hat: float):
        self.event = event
        self.t_hat = t_hat
        super().__init__(f"quasi-steady relaxation from V0_hat = {V0_hat:.6g} ends in {event} "
                         f"at t_hat = {t_hat:.6g}")


@dataclass(frozen=True)
class FoldJump:
    """One jump of the creep velocity at a fold of the steady law.

    At a local minimum V̂_b of F = σ̂0 reached on the way down, the stress
    goes on falling and V̂ jumps at constant stress to the lower rising
    branch, to V̂_c < V̂_b with F(V̂_c) = F(V̂_b) (docs/model.md §6 "Quasi-steady
    relaxation").

    Attributes
    ----------
    t_hat : float
        Time of the jump, t/t*, dimensionless.
    sigma_hat : float
        Stress at the jump, F(V̂_b) = F(V̂_c), dimensionless.
    V_before : float
        Creep velocity V̂_b just before it (the local minimum of F), dimensionless.
    V_after : float
        Creep velocity V̂_c just after it, dimensionless.
    """

    t_hat: float
    sigma_hat: float
    V_before: float
    V_after: float

    def to_dict(self) -> dict[str, float]:
        return {"t_hat": self.t_hat, "sigma_hat": self.sigma_hat,
                "V_before": self.V_before, "V_after": self.V_after}
