"""The quasi-steady relaxation as the κ → 0 limit of the full model (Fig 8).

The quasi-steady model (Eqs 43-45) assumes the bond population is always in
its steady state at the current creep velocity (Eq 5). The time-dependent
model (Eq 3, :func:`softbond.simulate`) makes no such assumption; its one
extra number is κ = τ_w/t* = K_b/(M N0), the bond kinetics' time against the
relaxation's. :func:`full_model_comparison` stops steady sliding at V̂0 in the
full model for several κ and measures how far its stress is from the
jump-continued quasi-steady curve: max |σ̂_sim − σ̂c|/σ̂0 over t̂ ∈ [0, t_max].
The distance falls as κ → 0, through the fold too (docs/model.md, "the
time-dependent model").
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ._results import ResultRepr
from .dynamics import Simulation, hold, simulate
from .errors import ParameterError
from .inputs.params import StrongBondParams
from .relaxation import RelaxationResult, relax

__all__ = ["FIG8_KAPPAS", "FullModelComparison", "full_model_comparison", "full_model_stop"]

#: κ values of Fig 8.
FIG8_KAPPAS = (1e-2, 1e-3, 1e-4)


@dataclass(frozen=True)
class FullModelComparison(ResultRepr):
    """``simulate`` stops at several κ against the quasi-steady relaxation.

    Attributes
    ----------
    relaxation : RelaxationResult
        The quasi-steady (κ → 0) relaxation, continued through folds.
    simulations : tuple of Simulation
        Full-model stops from steady sliding at the same V̂0, one per κ
        (time in τ_w; t̂ = κ · t/τ_w).
    t_max : float
        End of the comparison window, t̂ (dimensionless).
    """

    relaxation: RelaxationResult
    simulations: tuple[Simulation, ...]
    t_max: float

    @property
    def kappas(self) -> tuple[float, ...]:
        """κ of each simulation, dimensionless."""
        return tuple(s.kappa for s in self.simulations)

    @property
    def max_deviation(self) -> tuple[float, ...]:
        """max |σ̂_sim − σ̂c|/σ̂0 over t̂ ∈ [0, t_max], one per κ (dimensionless)."""
        q = self.relaxation
        out = []
        for s in self.simulations:
            t = s.t_hat * s.kappa
            keep = t <= self.t_max
            d = np.abs(s.sigma_hat[keep] - q.sigma_at(t[keep])) / q.sigma0_hat
            out.append(float(d.max()))
        return tuple(out)

    @property
    def verdict(self) -> str:
        """``"holds"`` when the distance falls at every step down in κ."""
        dev = self.max_deviation
        return "holds" if all(a > b for a, b in itertools.pairwise(dev)) else "does not hold"

    @property
    def headline(self) -> str:
        """The verdict's numbers in one clause."""
        return ("max |σ̂_sim − σ̂c|/σ̂0 over t̂ ∈ [0, " f"{self.t_max:g}] = "
                + ", ".join(f"{d:.3g}" for d in self.max_deviation) + " at κ = "
                + ", ".join(f"{k:g}" for k in self.kappas))

    def verdict_row(self) -> tuple[str, str, str, str]:
        """The row of the report's verdict table."""
        return ("8", "full model (κ = " + ", ".join(f"{k:g}" for k in self.kappas)
                + ") against the quasi-steady curve", self.verdict, self.headline)

    def velocity_after_jump(self) -> tuple[float, tuple[float, ...]]:
        """(t̂, (V̂c quasi-steady, V̂ of each simulation)) at t̂ = twice the
        first jump's time (or t̂ = 0.1 without a jump): the full model's creep
        velocity has dropped to the slow branch too."""
        q = self.relaxation
        t = 2.0 * q.jumps[0].t_hat if q.jumps else 0.1
        sims = tuple(float(np.interp(t, s.t_hat * s.kappa, s.V_hat)) for s in self.simulations)
        return t, (float(q.V_at(t)), *sims)

    def table(self) -> dict[str, list]:
        """Columns ``kappa,max_rel_deviation,steps`` (CSV-ready)."""
        return {"kappa": list(self.kappas), "max_rel_deviation": list(self.max_deviation),
                "steps": [int(s.stats["steps"]) for s in self.simulations]}

    def report_markdown(self) -> str:
        """The Fig 8 section of report.md: the table and its verdict."""
        q, dev = self.relaxation, self.max_deviation
        p = q.params
        rows = ["| κ | max \\|σ̂_sim − σ̂c\\|/σ̂0 over t̂ ∈ [0, "
                f"{self.t_max:g}] | ratio to the previous κ |", "|---|---|---|"]
        for i, (k, d) in enumerate(zip(self.kappas, dev, strict=True)):
            ratio = f"{dev[i - 1] / d:.3g}" if i else ""
            rows.append(f"| {k:g} | {d:.3g} | {ratio} |")
        t_v, v = self.velocity_after_jump()
        jumps = "; ".join(f"t̂ = {j.t_hat:.4g}, V̂ {j.V_before:.4g} → {j.V_after:.4g}"
                          for j in q.jumps) or "none"
        return "\n".join([
            "## Fig 8: the quasi-steady relaxation against the full time-dependent model",
            "",
            f"Steady sliding at V̂0 = {q.V0_hat:g} with u_s = {p.u_s:.3g} (the Fig 2 curve "
            f"that passes a fold), stopped in the full model (Eq 3, `softbond simulate`) at "
            f"each κ, against the jump-continued quasi-steady curve (jump: {jumps}). "
            "Data: fig8.csv (the table), fig8_curves.csv (the curves).",
            "",
            *rows,
            "",
            f"The full model passes the fold smoothly: at t̂ = {t_v:.3g}, after the jump, "
            f"its creep velocity is V̂ = " + ", ".join(f"{x:.3g}" for x in v[1:])
            + f" (κ as above) against the slow branch's {v[0]:.3g} (and {q.jumps[0].V_before:.3g} "
            "at the fold), so the jump is the κ → 0 limit of a fast drop."
            if q.jumps else "The relaxation passes no fold.",
            "",
            f"*Verdict* (the distance falls with κ): **{self.verdict}**"
            f"; at κ = {self.kappas[-1]:g} the full model is within {dev[-1]:.2%} of σ̂0 of "
            "the quasi-steady curve.",
            "",
        ])

    def curves_table(self) -> dict[str, list]:
        """Long columns ``model,kappa,t_hat,sigma_hat,V_hat`` of all curves."""
        q = self.relaxation
        keep = q.t_hat <= self.t_max
        cols: dict[str, list] = {
            "model": ["quasi-steady"] * int(keep.sum()), "kappa": [0.0] * int(keep.sum()),
            "t_hat": q.t_hat[keep].tolist(), "sigma_hat": q.sigma_hat[keep].tolist(),
            "V_hat": q.V_hat[keep].tolist()}
        for s in self.simulations:
            t = s.t_hat * s.kappa
            k = t <= self.t_max
            n = int(k.sum())
            cols["model"] += ["full"] * n
            cols["kappa"] += [s.kappa] * n
            cols["t_hat"] += t[k].tolist()
            cols["sigma_hat"] += s.sigma_hat[k].tolist()
            cols["V_hat"] += s.V_hat[k].tolist()
        return cols


def _fig8_params(params: StrongBondParams | None) -> StrongBondParams:
    return StrongBondParams().replace(u_s=0.3) if params is None else params


def full_model_stop(kappa: float, *, V0_hat: float = 5.0,
                    params: StrongBondParams | None = None,
                    t_max: float = 5.0) -> Simulation:
    """One stop of :func:`full_model_comparison`: steady sliding at V̂0 in the
    full model (the direct cohort method), then a hold for t_max/κ τ_w.

    Parameters are those of :func:`full_model_comparison` (κ dimensionless,
    > 0; the cost grows like 1/κ). Run separately (in another process, say)
    and passed back as ``simulations=``, it is the same computation.
    """
    # the full model itself (the hybrid would hand over to the quasi-steady law)
    return simulate([hold(t_max / kappa)], _fig8_params(params), kappa=kappa,
                    initial="steady", initial_V_hat=V0_hat, method="direct")


def full_model_comparison(kappas: Sequence[float] = FIG8_KAPPAS, *, V0_hat: float = 5.0,
                          params: StrongBondParams | None = None, t_max: float = 5.0,
                          progress: Callable[[int, int], None] | None = None,
                          simulations: dict[float, Simulation] | None = None
                          ) -> FullModelComparison:
    """Stop steady sliding in the full model at each κ; compare with relax().

    Parameters
    ----------
    kappas : sequence of float
        κ = τ_w/t* values, dimensionless, > 0 (cost grows like 1/κ).
    V0_hat : float
        Sliding velocity before the stop, V0/V*, dimensionless.
    params : StrongBondParams, optional
        Default: the base set with u_s = 0.3 (γ̂ = 0.1895), whose relaxation
        passes a fold.
    t_max : float
        Comparison window [0, t_max] in t̂ (dimensionless).
    progress : callable, optional
        ``progress(done, total)`` after each simulation.
    simulations : dict, optional
        κ -> :func:`full_model_stop` result with the same V̂0, params and
        t_max, computed elsewhere (another process); the other κ are run here.
    """
    p = _fig8_params(params)
    q = relax(V0_hat, p, t_end=t_max, n=600, at_fold="jump")
    given = dict(simulations or {})
    sims = []
    for i, k in enumerate(kappas, 1):
        s = given.get(k)
        if s is None:
            s = full_model_stop(k, V0_hat=V0_hat, params=p, t_max=t_max)
        elif s.kappa != k or s.params != p:
            raise ParameterError(f"simulations: the run given for kappa = {k:g} is of kappa = "
                             f"{s.kappa:g} or of other parameters")
        sims.append(s)
        if progress:
            progress(i, len(kappas))
    return FullModelComparison(q, tuple(sims), float(t_max))
