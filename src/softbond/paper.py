"""The paper's parametric study (its Figs 1-6), computed and checked.

Each figure relaxes the base set (MODEL.md: V̂0 = 5, u_w = 1, u_ws = 1.5,
t_wsw = 2, τ_ws = 0.5, λ_ws = 3) with one parameter varied, and the paper
states a trend for it. :func:`paper_figures` computes the curves;
:func:`report_markdown` states, per figure, the paper's claim and what the
model gives (σ̂c at t̂ = 1, 5, 20, the decay constant c, the time to fall to
10% of σ̂0) and whether the stated trend holds, judged by an explicit rule
printed beside it.

γ̂ is not printed for Figs 1-6; the paper's only value, 0.1895 (Fig 7), is
used. With γ̂ = 0 the base set is velocity weakening above V̂ ≈ 4.5, so
Fig 1's V̂0 = 9 and 14 would run away.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ._results import ResultRepr
from .params import PAPER_GAMMA_HAT, StrongBondParams
from .relaxation import RelaxationResult, relax

__all__ = ["OBSERVATION_TIMES", "GelatinFigure", "PaperFigure", "gelatin_figure",
           "gelatin_report_markdown", "paper_figures", "report_markdown"]

OBSERVATION_TIMES = (1.0, 5.0, 20.0)
T_END = 25.0


@dataclass(frozen=True)
class PaperFigure(ResultRepr):
    """One of the paper's Figs 1-6: its curves, the claim and the verdict.

    Attributes
    ----------
    number : int
        Figure number in the paper.
    title : str
        What is varied.
    claim : str
        The paper's stated observation.
    labels : tuple of str
        Curve labels (the varied value).
    results : tuple of RelaxationResult
        The relaxations, dimensionless.
    rule : str
        How the trend is judged from the numbers.
    holds : bool
        Whether the model shows the paper's trend by that rule.
    finding : str
        One sentence on what the model gives.
    """

    number: int
    title: str
    claim: str
    labels: tuple[str, ...]
    results: tuple[RelaxationResult, ...]
    rule: str
    holds: bool
    finding: str

    def long_table(self) -> dict[str, list]:
        """Long-format columns ``curve,t_hat,sigma_hat`` of every curve."""
        curve, t, s = [], [], []
        for lab, r in zip(self.labels, self.results, strict=True):
            curve += [lab] * len(r.t_hat)
            t += r.t_hat.tolist()
            s += r.sigma_hat.tolist()
        return {"curve": curve, "t_hat": t, "sigma_hat": s}


def _sig(r: RelaxationResult, t: float) -> float | None:
    return r.summary((t,), ())[f"sigma_at_{t:g}"]


def _increasing(xs: list[float | None]) -> bool:
    return all(a is not None and b is not None and a < b for a, b in itertools.pairwise(xs))


def _specs(gamma_hat: float) -> list[dict[str, Any]]:
    base = StrongBondParams(gamma_hat=gamma_hat)
    late = OBSERVATION_TIMES[-1]

    def at_late(results):
        return [_sig(r, late) for r in results]

    def decay(results):
        return [r.decay_constant for r in results]

    def t10(results):
        return [r.summary((), (0.1,))["time_to_0.1"] for r in results]

    return [
        dict(number=1, title="pulling velocity V0_hat = 5, 9, 14",
             claim="although the initial stress increases with V0, the stress relaxes to the "
                   "same non-zero residual level irrespective of V0",
             curves=[(f"V0_hat={v:g}", v, base) for v in (5.0, 9.0, 14.0)],
             rule=f"sigma(t={late:g}) of all curves within 10% of each other",
             judge=lambda rs: (None not in at_late(rs))
             and max(at_late(rs)) <= 1.1 * min(at_late(rs))),
        dict(number=2, title="strong rupture factor u_s = 0.66, 0.3, 0.1",
             claim="the residual stress increases as u_s decreases from 0.66 to 0.1 "
                   "(stronger bonds)",
             curves=[(f"u_s={u:g}", 5.0, base.replace(u_s=u)) for u in (0.66, 0.3, 0.1)],
             rule=f"sigma(t={late:g}) increases as u_s decreases",
             judge=lambda rs: _increasing(at_late(rs))),
        dict(number=3, title="transition age t_wsw = 1, 1.5, 2",
             claim="the stress stabilises to a lower residual stress as t_wsw increases "
                   "from 1 to 2",
             curves=[(f"t_wsw={t:g}", 5.0, base.replace(t_wsw=t)) for t in (1.0, 1.5, 2.0)],
             rule=f"sigma(t={late:g}) decreases as t_wsw increases",
             judge=lambda rs: _increasing(at_late(rs)[::-1])),
        dict(number=4, title="formation-time ratio tau_ws = 0.1, 0.3, 0.5",
             claim="stabilisation of the stress takes longer as tau_ws increases "
                   "(0.1, 0.3, 0.5)",
             curves=[(f"tau_ws={t:g}", 5.0, base.replace(tau_ws=t)) for t in (0.1, 0.3, 0.5)],
             rule="the decay constant c increases with tau_ws",
             judge=lambda rs: _increasing(decay(rs))),
        dict(number=5, title="activation-length ratio lambda_ws = 1, 2, 4",
             claim="a larger lambda_ws (smaller lambda_s, stronger bonds) takes longer to "
                   "stabilise to the residual stress",
             curves=[(f"lambda_ws={x:g}", 5.0, base.replace(lambda_ws=x))
                     for x in (1.0, 2.0, 4.0)],
             rule="the time to fall to 10% of sigma0 increases with lambda_ws",
             judge=lambda rs: _increasing(t10(rs))),
        dict(number=6, title="weak-bond limit (u_ws = tau_ws = lambda_ws = 1, t_wsw = 0), "
                             "V0_hat = 5",
             claim="the stress relaxes to zero, as the weak bond model predicts",
             curves=[("weak-bond limit", 5.0, StrongBondParams.weak_bond(gamma_hat=gamma_hat))],
             rule=f"sigma(t={late:g}) below 1e-3 of sigma0",
             judge=lambda rs: (at_late(rs)[0] is not None)
             and at_late(rs)[0] < 1e-3 * rs[0].sigma0_hat),
    ]


def paper_figures(gamma_hat: float = PAPER_GAMMA_HAT, *, n: int = 400,
                  progress: Callable[[int, int], None] | None = None) -> list[PaperFigure]:
    """Compute the paper's Figs 1-6 and judge each stated trend.

    Parameters
    ----------
    gamma_hat : float
        Chain friction γ̂ for every curve (dimensionless; default 0.1895).
    n : int
        Output times per curve, geometric up to t̂ = 25 (plus t̂ = 0).
    progress : callable, optional
        Called as ``progress(done, total)`` after each figure.
    """
    specs = _specs(gamma_hat)
    out = []
    for i, spec in enumerate(specs, 1):
        results = tuple(relax(v0, p, t_end=T_END, n=n) for _, v0, p in spec["curves"])
        holds = bool(spec["judge"](results))
        out.append(PaperFigure(
            number=spec["number"], title=spec["title"], claim=spec["claim"],
            labels=tuple(lab for lab, _, _ in spec["curves"]), results=results,
            rule=spec["rule"], holds=holds,
            finding=_finding(results, tuple(lab for lab, _, _ in spec["curves"])),
        ))
        if progress:
            progress(i, len(specs))
    return out


def _finding(results: tuple[RelaxationResult, ...], labels: tuple[str, ...]) -> str:
    early = [(lab, r) for lab, r in zip(labels, results, strict=True) if r.ended_early]
    if early:
        parts = []
        for lab, r in early:
            if r.event == "impasse":
                parts.append(f"{lab}: impasse at t_hat = {r.event_t_hat:.4g}, V_hat = "
                             f"{r.event_V_hat:.4g}, a local minimum of sigma0(V) (the steady "
                             "law is N-shaped: strong bonds give a second friction peak at "
                             "low V), where the creep velocity would have to jump to the "
                             "slow branch")
            else:
                parts.append(f"{lab}: runaway at V0 (velocity weakening)")
        return ("; ".join(parts) + "; the quasi-steady model cannot follow these past the "
                "event, so their late stress is not defined by it")
    tails = ", ".join(f"{r.decay_constant:.4g}" for r in results)
    return (f"every curve decays to zero like exp(-t/c) (c = {tails}); what looks like a "
            "residual plateau on a linear plot is this slow tail")


def _fmt(x: float | None) -> str:
    return "ended" if x is None else f"{x:.4g}"


def report_markdown(figures: list[PaperFigure], gamma_hat: float = PAPER_GAMMA_HAT) -> str:
    """A Markdown report: per figure, the claim, the numbers and the verdict."""
    lines = [
        "# The paper's parametric study (Figs 1-6), reproduced by softbond",
        "",
        f"Quasi-steady relaxation (Eqs 43-45) of the base set V0_hat = 5, u_w = 1, u_ws = 1.5, "
        f"t_wsw = 2, tau_ws = 0.5, lambda_ws = 3, with gamma_hat = {gamma_hat:g}.",
        "",
        "gamma_hat is not printed for Figs 1-6; the paper's only value, 0.1895 (its Fig 7), "
        "is used unless `--gamma-hat` says otherwise. With gamma_hat = 0 the base set is "
        "velocity weakening above V_hat of about 4.5, so Fig 1's V0_hat = 9 and 14 would "
        "run away.",
        "",
        "Solved faithfully, the model relaxes to zero for every finite u_s: the late stress "
        "is C exp(-t_hat/c) with c = lim sigma0/V_hat, which grows as strong bonds "
        "strengthen. The 'residual stress' of the paper is that slow tail; the numbers a "
        "paper can quote are the stress at an observation time and the time to fall to a "
        "fraction of sigma0, given below beside c.",
        "",
    ]
    for f in figures:
        verdict = "**holds**" if f.holds else "**does not hold**"
        lines += [
            f"## Fig {f.number}: {f.title}",
            "",
            f"*Paper:* {f.claim}.",
            "",
            "| curve | sigma0 | sigma(t=1) | sigma(t=5) | sigma(t=20) | c | t to 10% | end |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for lab, r in zip(f.labels, f.results, strict=True):
            s = r.summary(OBSERVATION_TIMES, (0.1,))
            lines.append(
                f"| {lab} | {r.sigma0_hat:.4g} | {_fmt(s['sigma_at_1'])} | "
                f"{_fmt(s['sigma_at_5'])} | {_fmt(s['sigma_at_20'])} | "
                f"{r.decay_constant:.4g} | {_fmt(s['time_to_0.1'])} | {r.event} |")
        if any(r.ended_early for r in f.results):
            verdict += " (cannot be judged: some curves end early)"
        lines += ["", f"*Model:* {f.finding}.", "",
                  f"*Trend* ({f.rule}): {verdict}.", ""]
    return "\n".join(lines)


@dataclass(frozen=True)
class GelatinFigure(ResultRepr):
    """The paper's Fig 7: gelatin 5% on glass relaxing after a stop, in SI.

    Attributes
    ----------
    experiment : softbond.Experiment
        The ``gelatin-5pct`` preset: the paper's fitted scales (σ* = 1.77 kPa,
        V* = 2.43e-4 m/s, K_b = 230 kPa/m), V0 = 0.37 mm/s and its
        dimensionless set.
    result : RelaxationResult
        The dimensionless relaxation.
    t_s : ndarray
        Time since the stop [s].
    sigma_Pa : ndarray
        Shear stress [Pa].
    """

    experiment: Any
    result: RelaxationResult
    t_s: Any
    sigma_Pa: Any

    def table(self) -> dict[str, Any]:
        """Columns ``curve,t_s,sigma_Pa,t_hat,sigma_hat``."""
        n = len(self.t_s)
        return {"curve": ["gelatin-5pct"] * n, "t_s": self.t_s, "sigma_Pa": self.sigma_Pa,
                "t_hat": self.result.t_hat, "sigma_hat": self.result.sigma_hat}


def gelatin_figure(t_end_s: float = 60.0, n: int = 400) -> GelatinFigure:
    """Fig 7: the gelatin relaxation in seconds and pascals.

    Parameters
    ----------
    t_end_s : float
        Last time [s].
    n : int
        Output times (t = 0 and n - 1 geometric up to t_end_s).
    """
    from .units import experiment

    e = experiment("gelatin-5pct")
    t_end_hat = float(e.system.time_to_hat(t_end_s))
    r = relax(e.V0_hat, e.params, t_end=t_end_hat, n=n)
    return GelatinFigure(e, r, e.system.time_from_hat(r.t_hat),
                         e.system.stress_from_hat(r.sigma_hat))


def gelatin_report_markdown(fig: GelatinFigure, times_s=(1.0, 10.0, 30.0)) -> str:
    """Markdown section for Fig 7: scales, stresses at observation times, and
    the consistency of the paper's molecular estimates with its scales."""
    e, r, sysm = fig.experiment, fig.result, fig.experiment.system
    rows = ["| t [s] | t_hat | sigma [Pa] |", "|---|---|---|"]
    for t in (0.0, *times_s):
        th = float(sysm.time_to_hat(t))
        if r.ended_early and th > r.event_t_hat:
            rows.append(f"| {t:g} | {th:.5g} | ended ({r.event}) |")
            continue
        rows.append(f"| {t:g} | {th:.5g} | {float(sysm.stress_from_hat(r.sigma_at(th))):.5g} |")
    cons = e.consistency(warn=False)
    return "\n".join([
        "## Fig 7: gelatin 5% on glass (Baumberger et al. 2003), in SI units",
        "",
        f"Scales: sigma* = {sysm.sigma_star:g} Pa, V* = {sysm.V_star:g} m/s, "
        f"K_b = {sysm.K_b:g} Pa/m, so t* = sigma*/(K_b V*) = {sysm.t_star:.4g} s; "
        f"V0 = {e.V0:g} m/s gives V0_hat = {e.V0_hat:.5g}. Parameters: "
        + ", ".join(f"{k} = {v:g}" for k, v in e.params.to_dict().items()) + ".",
        "",
        f"Steady stress before the stop {float(sysm.stress_from_hat(r.sigma0_hat)):.5g} Pa; "
        f"late decay time c t* = {r.decay_constant * sysm.t_star:.4g} s; {r.message}.",
        "",
        *rows,
        "",
        "The paper's molecular estimates against its fitted scales:",
        "",
        "```",
        str(cons),
        "```",
        "",
    ])
