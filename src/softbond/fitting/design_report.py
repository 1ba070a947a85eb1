"""The text report of a :class:`~softbond.fitting.design.Design`, and the two
things it shares with the design (the "undetermined" threshold, the units):
the report is a printer below the design, so that the design imports it
and not the other way round."""

from __future__ import annotations

import math

from .model import _UNITS
from .report import _g

#: A free parameter whose predicted relative standard error exceeds this is
#: undetermined (100%: not even its order of magnitude).
UNDETERMINED = 1.0


def unit(name: str) -> str:
    """The SI unit of a parameter, "" for a dimensionless one."""
    return _UNITS.get(name, ("", ""))[1]


def _pct(x: float) -> str:
    return "inf" if not math.isfinite(x) else f"{100 * x:.3g}%"


def design_report(d) -> str:
    """Experiments, predicted errors, combinations, profiles, proposals."""
    width = max(len(n) for n in d.free) + 1
    lines = ["[[Experiments]]", *[f"    {p.label()}, noise {p.noise:g} Pa"
                                  + (f" + {100 * p.rel_noise:g}%" if p.rel_noise else "")
                                  for p in d.plan]]
    lines.append("[[Predicted standard errors]] (Fisher information at the guess; a joint "
                 "fit's Jacobian errors)")
    for n in d.free:
        u = f" {unit(n)}" if unit(n) else ""
        tag = "  UNDETERMINED" if n in d.undetermined else ""
        lines.append(f"    {n + ':':{width}s} {_g(d.guess[n], 6)}{u} +/- "
                     f"{_g(d.stderr[n], 3)}{u} ({_pct(d.relative[n])}){tag}")
    lines.append("[[Combinations]] (eigenvectors of the Fisher information, worst first; "
                 "relative standard error)")
    for se, c in d.combinations:
        lines.append(f"    {_pct(se):>8s}  {c}")
    if d.profiles:
        lines.append("[[Profiles]] (noise-free data at the guess: expected 1-sigma intervals)")
        for p in d.profiles:
            lo, hi = p.intervals[1]
            flat = "  FLAT" if p.flat else ""
            lines.append(f"    {p.name + ':':{width}s} [{_g(lo, 5)}, {_g(hi, 5)}]{flat}")
    if d.proposals:
        lines.append("[[Next experiment]] (shrinks the worst-determined combination most)")
        for q in d.proposals:
            after = ", ".join(f"{n} {_pct(q.stderr_after[n] / abs(d.guess[n]))}"
                              for n in d.free)
            lines.append(f"    {q.experiment.label()}: worst combination "
                         f"{_pct(q.worst_before)} -> {_pct(q.worst_after)} "
                         f"(x{q.gain:.3g} smaller); then {after}")
    if d.undetermined:
        lines += ["[[Warnings]]",
                  f"    undetermined (relative error > {_pct(UNDETERMINED)}): "
                  + ", ".join(d.undetermined)]
    return "\n".join(lines)
