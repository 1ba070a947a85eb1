"""Legs of a loading protocol: the puller slides at V̂ or holds still."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError
from ._args import _real

_SEGMENT_KINDS = ("slide", "hold")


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
