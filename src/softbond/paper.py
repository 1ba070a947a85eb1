"""The paper's parametric study (its Figs 1-6), computed and judged.

Each figure relaxes the base set (docs/model.md §9: V̂0 = 5, u_w = 1,
u_ws = 1.5, t_wsw = 2, τ_ws = 0.5, λ_ws = 3) with one parameter varied, and
the paper's text states a trend for it. :func:`paper_figures` computes the
curves (continued through every fold by the jump to the slow branch) and
judges each stated trend by an explicit rule on the numbers;
:func:`report_markdown` writes the claims, the numbers and the verdicts.

γ̂ is not printed for Figs 1-6; the paper's only value, 0.1895 (Fig 7), is
used. With γ̂ = 0 the base set is velocity weakening above V̂ ≈ 4.5, so every
V̂0 = 5 curve starts on the weakening branch and runs away
(:attr:`PaperFigure.runaways`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._results import ResultRepr
from .inputs.params import PAPER_GAMMA_HAT, StrongBondParams
from .relaxation import RelaxationResult, relax
from .steady import stress_maximum

__all__ = ["LATE_TIME", "OBSERVATION_TIMES", "T_END", "GelatinFigure", "PaperFigure",
           "gelatin_figure", "gelatin_report_markdown", "paper_figures", "report_markdown"]

#: Times (t̂) at which the report quotes σ̂c.
OBSERVATION_TIMES = (1.0, 5.0, 20.0)
#: The "late" observation time of the residual-stress verdicts (t̂).
LATE_TIME = 20.0
#: End of the output grid of every curve (t̂); also the log-time panels' end.
T_END = 100.0

HOLDS, PARTLY, FAILS, NOT_SHOWN = "holds", "holds in part", "does not hold", "not shown"
#: Fig 7's verdict: the paper's measured curve is not tabulated, so its fit cannot
#: be redone; the report checks the molecular estimates of its text instead
NOT_CHECKABLE = "fit not checkable (data not tabulated)"
#: Fig 1: the late tails "coincide" when their amplitudes C are within this
#: fraction of one another (and c is one number)
FIG1_C_TOLERANCE = 0.1


@dataclass(frozen=True)
class PaperFigure(ResultRepr):
    """One of the paper's Figs 1-6: its curves, the claim and the verdict.

    Attributes
    ----------
    number : int
        Figure number in the paper.
    title : str
        What is varied, in plain text.
    claim : str
        The paper's stated observation (its text, paraphrased closely).
    labels : tuple of str
        Curve labels, plain text (``u_s=0.3``), as in the CSV files.
    tex_labels : tuple of str
        The same in mathtext (``$u_s = 0.3$``), for legends.
    results : tuple of RelaxationResult
        The relaxations, dimensionless.
    rule : str
        How the trend is judged from the numbers.
    verdict : str
        ``"holds"``, ``"holds in part"``, ``"does not hold"``, or ``"not
        shown"`` when curves run away (no quasi-steady relaxation exists).
    headline : str
        The verdict's numbers in one clause (the console line).
    finding : str
        The headline and what explains it, including where the model
        contradicts the paper's wording.
    tex_title : str
        What is varied, in mathtext (figure titles).
    """

    number: int
    title: str
    claim: str
    labels: tuple[str, ...]
    tex_labels: tuple[str, ...]
    results: tuple[RelaxationResult, ...]
    rule: str
    verdict: str
    headline: str
    finding: str
    tex_title: str = ""

    @property
    def holds(self) -> bool:
        """True when the paper's trend holds in full by :attr:`rule`."""
        return self.verdict == HOLDS

    @property
    def runaways(self) -> tuple[str, ...]:
        """Labels of the curves whose V̂0 is on a velocity-weakening branch."""
        return tuple(lab for lab, r in zip(self.labels, self.results, strict=True)
                     if r.event == "runaway")

    @property
    def relaxed(self) -> tuple[tuple[str, RelaxationResult], ...]:
        """(mathtext label, result) of the curves that relax (not runaways)."""
        return tuple((lab, r) for lab, r in zip(self.tex_labels, self.results, strict=True)
                     if r.event != "runaway")

    def long_table(self) -> dict[str, list]:
        """Long-format columns ``curve,t_hat,sigma_hat,V_hat,branch`` of every
        curve that relaxes (branch 0 before the first jump, 1 after it, ...)."""
        cols: dict[str, list] = {"curve": [], "t_hat": [], "sigma_hat": [], "V_hat": [],
                                 "branch": []}
        for lab, r in zip(self.labels, self.results, strict=True):
            if r.event == "runaway":
                continue
            cols["curve"] += [lab] * len(r.t_hat)
            cols["t_hat"] += r.t_hat.tolist()
            cols["sigma_hat"] += r.sigma_hat.tolist()
            cols["V_hat"] += r.V_hat.tolist()
            cols["branch"] += np.asarray(r.branch).tolist()
        return cols


def _g(x: float) -> str:
    return f"{x:.4g}"


def _gl(xs) -> str:
    return ", ".join(_g(x) for x in xs)


def _increasing(xs) -> bool:
    return all(a < b for a, b in itertools.pairwise(xs))


def _decreasing(xs) -> bool:
    return all(a > b for a, b in itertools.pairwise(xs))


def _late(rs) -> list[float]:
    return [float(r.sigma_at(LATE_TIME)) for r in rs]


def _c(rs) -> list[float]:
    return [r.decay_constant for r in rs]


def _t10(rs) -> list[float]:
    return [r.time_to_fraction(0.1) for r in rs]


def _judge_fig1(rs):
    s0, amp, c, late = [r.sigma0_hat for r in rs], [r.tail_amplitude for r in rs], _c(rs), \
        _late(rs)
    spread = max(amp) / min(amp) - 1.0
    same = spread <= FIG1_C_TOLERANCE and max(c) <= min(c) * (1 + 1e-12)
    verdict = PARTLY if same and _increasing(s0) else FAILS
    within = "within" if spread <= FIG1_C_TOLERANCE else "more than"
    head = (f"the same late level (one c = {_g(c[0])}; the amplitudes C differ by {spread:.1%}, "
            f"{within} the rule's {FIG1_C_TOLERANCE:.0%}), but it is not non-zero: "
            f"σ̂(t̂ = {LATE_TIME:g}) = {_gl(late)}, falling on to 0")
    return verdict, head, (
        f"The initial stress σ̂0 = {_gl(s0)} rises with V̂0, as the paper says; late on the "
        f"curves share one tail C e^(-t̂/c), since c is set by the bonds at rest, not by V̂0 "
        f"(C = {_gl(amp)}). The paper's 'same non-zero residual level' is this common "
        "tail, which decays to zero")


def _judge_fig2(rs):
    late, c = _late(rs), _c(rs)
    verdict = HOLDS if _increasing(late) and _increasing(c) else FAILS
    return verdict, (
        f"as u_s falls, σ̂(t̂ = {LATE_TIME:g}) = {_gl(late)} and the tail's time constant "
        f"c = {_gl(c)} both grow"), (
        "Stronger strong bonds give a higher and much slower tail (what the paper calls "
        "the residual stress)")


def _judge_fig3(rs):
    late, c = _late(rs), _c(rs)
    verdict = HOLDS if _decreasing(late) and _decreasing(c) else FAILS
    return verdict, (
        f"as t_wsw rises, σ̂(t̂ = {LATE_TIME:g}) = {_gl(late)} and c = {_gl(c)} both fall"), (
        "A later weak-to-strong transition leaves fewer strong bonds at rest (a fraction "
        "e^(-u_w t_wsw) of bonds lives to turn strong), so the tail is lower and faster")


def _judge_fig4(rs):
    c, t10 = _c(rs), _t10(rs)
    if _increasing(c) and _increasing(t10):
        return HOLDS, (f"as τ_ws rises, c = {_gl(c)} and the time to fall to 10% of σ̂0, "
                       f"{_gl(t10)}, both grow"), ""
    verdict = FAILS
    head = (f"the opposite: as τ_ws rises from 0.1 to 0.5, c = {_gl(c)} and the time to fall "
            f"to 10% of σ̂0, t̂ = {_gl(t10)}, fall, so the stress settles sooner, not later")
    text = ""
    if _decreasing(c) and _decreasing(t10):
        text = ("The paper's own explanation (a smaller τ_ws gives stronger bonds, so "
                "relaxation is harder) predicts what the model shows; the stated "
                "direction of the trend contradicts it")
    return verdict, head, text


def _judge_fig5(rs):
    c, t10, amp = _c(rs), _t10(rs), [r.tail_amplitude for r in rs]
    verdict = HOLDS if _increasing(t10) else FAILS
    head = (f"the time to fall to 10% of σ̂0, t̂ = {_gl(t10)}, "
            f"{'grows' if verdict == HOLDS else 'does not grow'} with λ_ws")
    if max(c) <= min(c) * (1 + 1e-12):
        text = (f"The tail's rate is the same for all (c = {_g(c[0])}: λ_ws scales the "
                "force at rupture, and bonds at rest carry none), so any slower settling "
                f"comes from the tail amplitude C = {_gl(amp)}, not from a slower rate")
    else:
        text = f"The tails' time constants: c = {_gl(c)}"
    return verdict, head, text


def _judge_fig6(rs):
    r = rs[0]
    late = float(r.sigma_at(LATE_TIME))
    ratio = late / r.sigma0_hat
    verdict = HOLDS if ratio < 1e-3 else FAILS
    return verdict, (
        f"σ̂(t̂ = {LATE_TIME:g}) = {late:.3g} ({ratio:.2g} σ̂0), c = {_g(r.decay_constant)}"), (
        "The weak-bond value of c is 1/(u_w (1 + u_w)) = 1/2 at u_w = 1. The strong-bond "
        "curves of Figs 1-5 end the same way, only with a larger c")


def _curve(plain: str, tex: str, v0: float, p: StrongBondParams) -> tuple:
    return plain, tex, v0, p


def _vary(name: str, tex: str, values: tuple[float, ...], base: StrongBondParams) -> list:
    """The curves at V̂0 = 5 of a figure that varies one bond parameter (*tex*: its
    LaTeX symbol) over *values*, the others as in *base*."""
    return [_curve(f"{name}={x:g}", rf"${tex} = {x:g}$", 5.0, base.replace(**{name: x}))
            for x in values]


def _specs(gamma_hat: float) -> list[dict[str, Any]]:
    base = StrongBondParams(gamma_hat=gamma_hat)
    return [
        dict(number=1, title="pulling velocity V̂0 = 5, 9, 14",
             tex_title=r"pulling velocity $\hat V_0$",
             claim="although the initial stress increases with V̂0, the stress relaxes to the "
                   "same non-zero residual level irrespective of V̂0",
             curves=[_curve(f"V0_hat={v:g}", rf"$\hat V_0 = {v:g}$", v, base)
                     for v in (5.0, 9.0, 14.0)],
             rule="σ̂0 increases with V̂0 and the late tails C e^(-t̂/c) coincide (one c, and "
                  f"amplitudes C within {FIG1_C_TOLERANCE:.0%} of one another); 'non-zero' would "
                  "need σ̂ to stay away from 0 as t̂ grows",
             judge=_judge_fig1),
        dict(number=2, title="strong rupture factor u_s = 0.66, 0.3, 0.1",
             tex_title=r"strong-bond rupture factor $u_s$",
             claim="the residual stress σ̂c increases as u_s decreases from 0.66 to 0.1, "
                   "because stronger bonds form",
             curves=_vary("u_s", "u_s", (0.66, 0.3, 0.1), base),
             rule=f"σ̂(t̂ = {LATE_TIME:g}) and c increase as u_s decreases",
             judge=_judge_fig2),
        dict(number=3, title="transition age t_wsw = 1, 1.5, 2",
             tex_title=r"weak-to-strong transition age $t_{wsw}$",
             claim="σ̂c stabilises to a lower residual stress as t_wsw increases from 1 to 2",
             curves=_vary("t_wsw", "t_{wsw}", (1.0, 1.5, 2.0), base),
             rule=f"σ̂(t̂ = {LATE_TIME:g}) and c decrease as t_wsw increases",
             judge=_judge_fig3),
        dict(number=4, title="formation-time ratio τ_ws = 0.1, 0.3, 0.5",
             tex_title=r"formation-time ratio $\tau_{ws}$",
             claim="stabilisation of σ̂c takes longer as τ_ws increases (0.1, 0.3, 0.5), "
                   "owing to the smaller τ_ws giving stronger bonds",
             curves=_vary("tau_ws", r"\tau_{ws}", (0.1, 0.3, 0.5), base),
             rule="c and the time to fall to 10% of σ̂0 increase with τ_ws",
             judge=_judge_fig4),
        dict(number=5, title="activation-length ratio λ_ws = 1, 2, 4",
             tex_title=r"activation-length ratio $\lambda_{ws}$",
             claim="a larger λ_ws (smaller λ_s, stronger bonds) takes longer to stabilise to "
                   "the residual stress",
             curves=_vary("lambda_ws", r"\lambda_{ws}", (1.0, 2.0, 4.0), base),
             rule="the time to fall to 10% of σ̂0 increases with λ_ws",
             judge=_judge_fig5),
        dict(number=6, title="weak-bond limit (u_ws = τ_ws = λ_ws = 1, t_wsw = 0), V̂0 = 5",
             tex_title=r"weak-bond limit ($u_{ws} = \tau_{ws} = \lambda_{ws} = 1$, "
                       r"$t_{wsw} = 0$)",
             claim="the stress relaxes to zero, as the weak bond model predicts",
             curves=[_curve("weak-bond limit", r"weak-bond limit, $\hat V_0 = 5$", 5.0,
                            StrongBondParams.weak_bond(gamma_hat=gamma_hat))],
             rule=f"σ̂(t̂ = {LATE_TIME:g}) below 1e-3 of σ̂0",
             judge=_judge_fig6),
    ]


def _runaway_finding(labels, results) -> str:
    """Which curves run away, grouped by the maximum they lie past (the
    reason is said once, in the report's shared section)."""
    groups: dict[str, list[str]] = {}
    for lab, r in zip(labels, results, strict=True):
        if r.event != "runaway":
            continue
        peak = _peak_below(r)
        where = (f"past the maximum of σ̂0(V̂) at V̂ = {peak:.4g}" if peak is not None
                 else "on a branch where σ̂0 falls with V̂")
        groups.setdefault(where, []).append(lab)
    n = sum(len(v) for v in groups.values())
    who = "all curves" if n == len(labels) else f"{n} of {len(labels)} curves"
    return f"{who} run away: " + "; ".join(
        f"{', '.join(labs)} (V̂0 lies {where})" for where, labs in groups.items())


RUNAWAY_NOTE = (
    "**Runaways.** A curve whose V̂0 lies on a velocity-weakening branch of the steady "
    "law (past a maximum of σ̂0(V̂)) runs away: steady sliding before the stop is "
    "itself unstable for a soft block, so the quasi-steady model has no relaxation to "
    "show and the curve is left out of its figure (a figure with no curve left is not "
    "drawn); the time-dependent model (`softbond simulate`) "
    "shows the stick-slip instead.")


def _peak_below(r: RelaxationResult) -> float | None:
    from .steady import steady_extrema

    p = r.params
    if p is None:
        return None
    peaks = [e.V_hat for e in steady_extrema(p) if e.kind == "maximum" and e.V_hat < r.V0_hat]
    if peaks:
        return max(peaks)
    return float(stress_maximum(p).V_hat)


def paper_figures(gamma_hat: float = PAPER_GAMMA_HAT, *, n: int = 400,
                  progress: Callable[[int, int], None] | None = None) -> list[PaperFigure]:
    """Compute the paper's Figs 1-6 and judge each stated trend.

    Every curve is relaxed to t̂ = :data:`T_END`, through any fold (the
    jump to the slow branch, docs/model.md §6).

    Parameters
    ----------
    gamma_hat : float
        Chain friction γ̂ for every curve (dimensionless; default 0.1895).
    n : int
        Output times per curve, geometric up to t̂ = T_END (plus t̂ = 0).
    progress : callable, optional
        Called as ``progress(done, total)`` after each figure.
    """
    specs = _specs(gamma_hat)
    out = []
    for i, spec in enumerate(specs, 1):
        results = tuple(relax(v0, p, t_end=T_END, n=n, at_fold="jump")
                        for _, _, v0, p in spec["curves"])
        labels = tuple(c[0] for c in spec["curves"])
        if any(r.event == "runaway" for r in results):
            verdict, head, detail = NOT_SHOWN, _runaway_finding(labels, results), ""
        else:
            verdict, head, detail = spec["judge"](results)
        out.append(PaperFigure(
            number=spec["number"], title=spec["title"], claim=spec["claim"],
            labels=labels, tex_labels=tuple(c[1] for c in spec["curves"]), results=results,
            rule=spec["rule"], verdict=verdict, headline=head,
            finding=f"{head}. {detail}" if detail else head,
            tex_title=spec["tex_title"],
        ))
        if progress:
            progress(i, len(specs))
    return out


def _jumps_cell(r: RelaxationResult) -> str:
    if not r.jumps:
        return "none"
    return "; ".join(f"t̂ = {j.t_hat:.4g}: V̂ {j.V_before:.4g} → {j.V_after:.4g}"
                     for j in r.jumps)


def _table(f: PaperFigure) -> list[str]:
    lines = ["| curve | σ̂0 | σ̂(t̂=1) | σ̂(t̂=5) | σ̂(t̂=20) | c | C | t̂ to 10% σ̂0 | "
             "jump to the slow branch |", "|---|---|---|---|---|---|---|---|---|"]
    for lab, r in zip(f.labels, f.results, strict=True):
        if r.event == "runaway":
            lines.append(f"| {lab} | {r.sigma0_hat:.4g} | runaway | | | {r.decay_constant:.4g} "
                         "| | | |")
            continue
        s = [float(r.sigma_at(t)) for t in OBSERVATION_TIMES]
        lines.append(
            f"| {lab} | {r.sigma0_hat:.4g} | {s[0]:.4g} | {s[1]:.4g} | {s[2]:.4g} | "
            f"{r.decay_constant:.4g} | {r.tail_amplitude:.4g} | "
            f"{r.time_to_fraction(0.1):.4g} | {_jumps_cell(r)} |")
    return lines


def report_markdown(figures: list[PaperFigure], gamma_hat: float = PAPER_GAMMA_HAT,
                    more_verdicts: tuple[tuple[str, str, str, str], ...] = ()) -> str:
    """The Markdown report on Figs 1-6: verdicts, what every curve shares
    (said once), then per figure the claim, the numbers and the verdict.

    *more_verdicts* adds rows ``(fig, what, verdict, headline)`` to the
    verdict table (Figs 7 and 8, whose sections follow the report)."""
    n_curves = sum(len(f.results) for f in figures)
    n_jumped = sum(1 for f in figures for r in f.results if r.jumps)
    n_runaway = sum(len(f.runaways) for f in figures)
    fig8 = any(row[0] == "8" for row in more_verdicts)
    lines = [
        "# The paper's Figs 1-7, reproduced and judged by softbond",
        "",
        "Singh & Juvekar, \"A Strong Bond Model for Stress Relaxation of Soft Solid "
        "Interfaces\", arXiv:1412.0099. The model as softbond solves it: docs/model.md. "
        "Figs 1-6 are the paper's parametric study, Fig 7 its gelatin fit in SI units"
        + ("; Fig 8 sets the quasi-steady relaxation against the full time-dependent model."
           if fig8 else "."),
        "",
        "## Verdicts",
        "",
        "| Fig | varied | verdict | on the numbers |",
        "|---|---|---|---|",
    ]
    rows = [(str(f.number), f.title, f.verdict, f.headline) for f in figures]
    for num, what, verdict, head in (*rows, *more_verdicts):
        lines.append(f"| {num} | {what} | **{verdict}** | {head.replace('|', chr(92) + '|')} |")
    lines += [
        "",
        "## What every curve shares (said once here)",
        "",
        f"- Quasi-steady relaxation (Eqs 43-45) from steady sliding, of the base set "
        f"V̂0 = 5, u_w = 1, u_ws = 1.5, t_wsw = 2, τ_ws = 0.5, λ_ws = 3 with one parameter "
        f"varied, γ̂ = {gamma_hat:g}, every curve that relaxes solved to t̂ = {T_END:g}. "
        "γ̂ is not printed for Figs 1-6; the paper's only value, 0.1895 (its Fig 7), is "
        "used unless `--gamma-hat` says otherwise. With γ̂ = 0 the base set is velocity "
        "weakening above V̂ ≈ 4.5, and every V̂0 = 5 curve runs away.",
        "- **No non-zero residual stress.** Solved faithfully, every curve that relaxes "
        "goes to zero: "
        "late on σ̂c ≈ C e^(-t̂/c), with c = lim σ̂0/V̂ as V̂ → 0, fixed by the bonds at "
        "rest (it depends on u_w, u_ws, t_wsw, τ_ws but not on V̂0, λ_ws or γ̂). What the "
        "paper reads as a residual stress is this slow tail; with c up to about 13 it looks "
        "flat on a linear plot over the paper's time span. Panel (c) of each figure shows "
        "the tail as a straight line of slope -1/c (the wide pale line under each curve: "
        "C e^(-t̂/c)). The verdicts "
        "therefore read 'residual stress' as the stress at a late time (t̂ = "
        f"{LATE_TIME:g}) and 'stabilisation time' as c and the time to fall to 10% of σ̂0.",
        *([f"- **Folds.** {n_jumped} of the {n_curves} curves pass a fold: the "
           "stronger-bond sets have an N-shaped σ̂0(V̂), and relaxing from V̂0 = 5 the creep "
           "velocity reaches the local minimum V̂_b of σ̂0 at a finite time. The stress "
           "goes on falling, and V̂c jumps at constant stress to the slow rising branch, to "
           "V̂_c with σ̂0(V̂_c) = σ̂0(V̂_b) (docs/model.md §6). The tables give each jump; "
           "the figures mark it with an open circle."
           + (" The full model confirms the jump (Fig 8)." if fig8 else "")]
          if n_jumped else []),
        *([f"- {RUNAWAY_NOTE} Here {n_runaway} of the {n_curves} curves do."]
          if n_runaway else []),
        "- Columns: σ̂c at t̂ = 1, 5, 20; the tail's c and C; the time t̂ at which σ̂c "
        "falls to 10% of σ̂0; the jumps (t̂, V̂_b → V̂_c). All dimensionless.",
        "",
    ]
    for f in figures:
        lines += [f"## Fig {f.number}: {f.title}", "", f"*Paper:* {f.claim}.", "",
                  *_table(f), "", f"*Model:* {f.finding}.", "",
                  f"*Verdict* ({f.rule}): **{f.verdict}**.", ""]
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
        """Columns ``curve,t_s,sigma_Pa,t_hat,sigma_hat,branch``."""
        n = len(self.t_s)
        return {"curve": ["gelatin-5pct"] * n, "t_s": self.t_s, "sigma_Pa": self.sigma_Pa,
                "t_hat": self.result.t_hat, "sigma_hat": self.result.sigma_hat,
                "branch": self.result.branch}

    @property
    def verdict(self) -> str:
        """:data:`NOT_CHECKABLE`: the paper's fit needs its measured curve, which
        it does not tabulate. What can be checked, the molecular estimates of
        its text against its fitted scales, is :attr:`headline`."""
        return NOT_CHECKABLE

    @property
    def scale_mismatches(self) -> tuple[tuple[str, float], ...]:
        """(scale, factor) for each fitted scale (σ*, V*) that the paper's
        molecular estimates miss by more than the check's tolerance; the
        factor is implied/given or given/implied, whichever is > 1."""
        bad = self.experiment.consistency(warn=False).mismatches
        return tuple((c.quantity, max(c.ratio, 1.0 / c.ratio)) for c in bad
                     if c.quantity in _SCALES)

    @property
    def headline(self) -> str:
        """What the molecular estimates of the paper's text give, in one clause."""
        bad = self.scale_mismatches
        if not bad:
            return "the molecular estimates in the text reproduce the fitted scales"
        return ("the molecular estimates in the text are inconsistent ("
                + " and ".join(f"{f:.0f}×" for _, f in bad) + ", for "
                + " and ".join(_SCALES[q] for q, _ in bad) + ")")

    def verdict_row(self) -> tuple[str, str, str, str]:
        """The row of the report's verdict table."""
        return ("7", "gelatin 5% on glass, SI units", self.verdict, self.headline)


#: the fitted scales whose molecular estimates Fig 7's headline checks
_SCALES = {"sigma_star": "σ*", "V_star": "V*"}


def gelatin_figure(t_end_s: float | None = None, n: int = 400) -> GelatinFigure:
    """Fig 7: the gelatin relaxation in seconds and pascals.

    Parameters
    ----------
    t_end_s : float, optional
        Last time [s]; default t̂ = :data:`T_END` in seconds (the window of
        Figs 1-6).
    n : int
        Output times (t = 0 and n - 1 geometric up to t_end_s).
    """
    from .inputs.experiments import experiment

    e = experiment("gelatin-5pct")
    t_end_hat = T_END if t_end_s is None else float(e.system.time_to_hat(t_end_s))
    r = relax(e.V0_hat, e.params, t_end=t_end_hat, n=n, at_fold="jump")
    return GelatinFigure(e, r, e.system.time_from_hat(r.t_hat),
                         e.system.stress_from_hat(r.sigma_hat))


def gelatin_report_markdown(fig: GelatinFigure, times_s=(1.0, 10.0, 30.0, 100.0)) -> str:
    """Markdown section for Fig 7: scales, stresses at observation times, and
    the consistency of the paper's molecular estimates with its scales."""
    e, r, sysm = fig.experiment, fig.result, fig.experiment.system
    rows = ["| t [s] | t̂ | σ [Pa] | σ/σ0 |", "|---|---|---|---|"]
    s0 = float(sysm.stress_from_hat(r.sigma0_hat))
    for t in (0.0, *times_s):
        th = float(sysm.time_to_hat(t))
        s = float(sysm.stress_from_hat(r.sigma_at(th)))
        rows.append(f"| {t:g} | {th:.5g} | {s:.5g} | {s / s0:.4g} |")
    cons = e.consistency(warn=False)
    kappa = sysm.kappa if sysm.has_kappa else None
    jumps = (f"It passes {len(r.jumps)} fold(s): " + _jumps_cell(r) + "."
             if r.jumps else "It passes no fold.")
    return "\n".join([
        "## Fig 7: gelatin 5% on glass (Baumberger et al. 2003), in SI units",
        "",
        "*Paper:* the model fits the measured relaxation with σ* = 1.77 kPa, "
        "V* = 2.43e-4 m/s, u_w = 1, γ̂ = 0.1895, u_ws = 1.5, t_wsw = 2.85, τ_ws = 1, "
        "λ_ws = 2.5, K_b = 230 kPa/m, V0 = 0.37 mm/s, and the molecular estimates it "
        "derives (τ_w ~ 1 µs, λ_w ~ 1 nm, N0 ~ 1e16 m^-2, M ~ 0.1 mN/m) 'are in the "
        "expected range'.",
        "",
        f"Scales: t* = σ*/(K_b V*) = {sysm.t_star:.4g} s; V0 = {e.V0:g} m/s gives "
        f"V̂0 = {e.V0_hat:.5g}. Steady stress before the stop σ0 = {s0:.5g} Pa; late decay "
        f"time c t* = {r.decay_constant * sysm.t_star:.4g} s (c = {r.decay_constant:.4g}). "
        f"{jumps}",
        "",
        *rows,
        "",
        "The measured curve is not tabulated in the paper, so the fit itself cannot be "
        "redone here; what can be checked is the paper's molecular estimates against its "
        "fitted scales:",
        "",
        "```",
        str(cons),
        "```",
        "",
        f"*Verdict*: **{fig.verdict}**. Checked instead, whether the molecular estimates "
        f"reproduce σ* and V* within {cons.rtol:.0%}: {fig.headline}"
        + (". N0 and M are not consistent with σ* and V*; the dimensionless fit does not "
           "depend on them, but the paper's 'expected range' does" if fig.scale_mismatches
           else "") + ".",
        *(["", f"With the paper's τ_w ~ 1 µs, κ = τ_w/t* ≈ {kappa:.2g}: the bond kinetics "
              "are far faster than the relaxation, so the quasi-steady model applies."]
          if kappa else []),
        "",
    ])
