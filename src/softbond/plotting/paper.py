"""Figures of the paper's study fit for print: three panels per figure.

(a) σ̂c against linear t̂ over the span where the stress actually changes;
(b) σ̂c against log t̂ over one range shared by every figure;
(c) log σ̂c against linear t̂, where the late tail C e^{-t̂/c} is a straight
line (drawn as a wide pale band under its curve, so that it cannot be taken
for one of the dashed curves; the slopes -1/c are listed in the panel's
corner, clear of the curves).

Colours are the Okabe-Ito palette (safe for colour-blind readers) and each
curve also has its own line style, so the figures survive greyscale
printing. A jump through a fold (the creep velocity dropping to the slow
branch at constant stress, docs/model.md §6) is marked by an open circle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ._common import figure_axes

__all__ = ["LOG_TIME_RANGE", "OKABE_ITO", "plot_full_model_comparison", "plot_paper_figure"]

#: Okabe & Ito (2008) colours: black, vermillion, blue, bluish green, orange,
#: reddish purple, sky blue. The first three follow the paper's
#: black/red/green order with a colour-blind-safe red and a blue for green.
OKABE_ITO = ("#000000", "#D55E00", "#0072B2", "#009E73", "#E69F00", "#CC79A7", "#56B4E9")
_DASHES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 1)))

#: Lowest stress of the log-stress panel, as a fraction of the largest σ̂0.
_TAIL_FLOOR = 1e-7

#: The log-time window (t̂) shared by every figure.
LOG_TIME_RANGE = (1e-4, 1e2)

#: Panel (a) ends where every curve has fallen to this fraction of its σ̂0.
_LINEAR_END_FRACTION = 0.1
#: Space left of t̂ = 0 in the linear-time panels, as a fraction of their span,
#: so that the initial drop is not drawn on the axis line.
_LEFT_PAD = 0.025
#: One panel's size and the fixed margins (left, right, bottom, top, gap), inches:
#: the figures are laid out once, for their known labels (drawn once when saved)
PANEL_SIZE = (4.1, 3.4)
PANEL_MARGINS = (0.62, 0.12, 0.5, 0.62, 0.8)


def _sparse_minor_ticks(*axes_and_which) -> None:
    """Minor ticks at 2 and 5 of each decade on the given log axes (``(ax,
    "x")``, ``(ax, "y")``): matplotlib's default, 8 a decade, costs an artist
    each, most of a drawing's time on these many-decade panels."""
    from matplotlib.ticker import LogLocator, NullFormatter

    for ax, which in axes_and_which:
        axis = ax.xaxis if which == "x" else ax.yaxis
        axis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))
        axis.set_minor_formatter(NullFormatter())


def _style(i: int) -> dict:
    return {"color": OKABE_ITO[i % len(OKABE_ITO)], "ls": _DASHES[i % len(_DASHES)],
            "lw": 1.7}


def _mark_jumps(ax, r, i, t_scale, s_scale, labelled: list[bool]) -> None:
    for j in r.jumps:
        lab = None
        if not labelled[0]:
            lab = "jump to the slow branch"
            labelled[0] = True
        ax.plot([j.t_hat * t_scale], [j.sigma_hat * s_scale], "o", ms=6, mfc="white",
                mec=OKABE_ITO[i % len(OKABE_ITO)], mew=1.5, zorder=5, label=lab)


def plot_paper_figure(results, labels: Sequence[str], *, title: str | None = None,
                      linear_t_max: float | None = None,
                      tail_t_max: float | None = None,
                      log_time_range: tuple[float, float] = LOG_TIME_RANGE,
                      time_label: str = r"$\hat t = t/t^*$",
                      stress_label: str = r"$\hat\sigma_c = \sigma_c/\sigma^*$",
                      time_scale: float = 1.0, stress_scale: float = 1.0,
                      time_unit: str | None = None, ax=None):
    """One figure of the study: linear time, log time and log stress panels.

    Parameters
    ----------
    results : sequence of RelaxationResult
        Completed relaxations (runaways are left out by the caller).
    labels : sequence of str
        Legend entries (mathtext), one per result.
    title : str, optional
        Figure title.
    linear_t_max : float, optional
        End of panel (a), t̂; default the time by which every curve has fallen
        to 10% of its σ̂0 (at least one decay constant).
    tail_t_max : float, optional
        End of panel (c), t̂; default six decay constants of the slowest tail.
    log_time_range : (float, float)
        Panel (b)'s t̂ window (the same for every figure).
    time_label, stress_label : str
        Axis quantities; *time_scale* and *stress_scale* multiply t̂ and σ̂c
        (t* in s and σ* in kPa, say, for a figure in physical units).
    time_unit : str, optional
        Unit of the scaled time (``"s"``); the tail slopes are then given
        as -1/(c t*) in that unit.

    Returns
    -------
    matplotlib.figure.Figure
    """
    results = list(results)
    if not results:
        raise ValueError("plot_paper_figure needs at least one relaxation")
    ts, ss = time_scale, stress_scale
    if linear_t_max is None:
        linear_t_max = max(_time_to(r, _LINEAR_END_FRACTION) for r in results)
    if tail_t_max is None:
        tail_t_max = max(6.0 * r.decay_constant for r in results)
    fig, axes = figure_axes(ax, 3, what="plot_paper_figure", width=PANEL_SIZE[0],
                            height=PANEL_SIZE[1], margins=PANEL_MARGINS)
    lin, logt, tail = axes[0]
    done = [False]
    slopes: list[tuple[float, float, str]] = []
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        st = _style(i)
        # panel (a): a dense linear grid, evaluated on the exact solution
        tl = np.linspace(0.0, linear_t_max, 400)
        lin.plot(tl * ts, np.asarray(r.sigma_at(tl)) * ss, label=lab, **st)
        # panel (b): log time
        tg = np.geomspace(*log_time_range, 500)
        logt.semilogx(tg * ts, np.asarray(r.sigma_at(tg)) * ss, **st)
        # panel (c): log stress, over the tail line C e^{-t/c} (a wide pale band)
        tt = np.linspace(0.0, tail_t_max, 400)
        c, amp = r.decay_constant, r.tail_amplitude
        tail.semilogy(tt * ts, amp * np.exp(-tt / c) * ss, color=st["color"], lw=6.0,
                      alpha=0.18, solid_capstyle="butt", zorder=1)
        tail.semilogy(tt * ts, np.asarray(r.sigma_at(tt)) * ss, zorder=2, **st)
        if not any(abs(c / c0 - 1) < 1e-9 for c0, _, _ in slopes):  # one entry per slope
            slopes.append((c, amp, st["color"]))
        for ax in (lin, logt, tail):
            _mark_jumps(ax, r, i, ts, ss, done if ax is lin else [True])
    pad = _LEFT_PAD * linear_t_max * ts
    lin.set_xlim(-pad, linear_t_max * ts)
    logt.set_xlim(log_time_range[0] * ts, log_time_range[1] * ts)
    tail.set_xlim(-_LEFT_PAD * tail_t_max * ts, tail_t_max * ts)
    s_max = max(r.sigma0_hat for r in results) * ss
    s_min = min(float(r.sigma_at(tail_t_max)) for r in results) * ss
    y_lo = max(s_min * 0.3, s_max * _TAIL_FLOOR)
    tail.set_ylim(y_lo, s_max * 1.6)
    _slope_list(tail, slopes, ts, time_unit)
    _sparse_minor_ticks((logt, "x"), (tail, "y"))
    for ax in (lin, logt):
        ax.set_ylim(0, s_max * 1.05)
    return _finish(fig, [(lin, time_label, stress_label, "(a) linear time"),
                         (logt, time_label, stress_label, "(b) log time"),
                         (tail, time_label, stress_label,
                          r"(c) log stress; pale: tail $C\,e^{-\hat t/c}$")], title)


def _slope_list(ax, slopes, ts: float, time_unit: str | None) -> None:
    """The tails' slopes -1/c, one line each in its curve's colour, stacked in
    the upper right corner of the log-stress panel (the curves fall away from
    it: each ends at least e^-6 below its start there)."""
    for k, (c, _amp, color) in enumerate(slopes):
        rate = (rf"$-1/c = -{1 / c:.3g}$" if time_unit is None
                else rf"$-1/(c\,t^*) = -{1 / (c * ts):.3g}$ {time_unit}$^{{-1}}$")
        ax.text(0.97, 0.95 - 0.085 * k, rate, transform=ax.transAxes, ha="right", va="top",
                fontsize=8, color=color,
                bbox={"fc": "white", "ec": "none", "alpha": 0.85, "pad": 0.6})


def _finish(fig, panels, title: str | None):
    """Label each (ax, x label, y label, panel name), the legend on the first
    panel, the figure's *title*; returns *fig*."""
    for ax, xlabel, ylabel, name in panels:
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(name, fontsize=10, loc="left")
        ax.grid(True, which="major", alpha=0.25)
    _legend(panels[0][0])
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def _legend(ax) -> None:
    """The curves first, the jump marker last."""
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: labels[i].startswith("jump"))
    ax.legend([handles[i] for i in order], [labels[i] for i in order], frameon=False,
              fontsize=8.5)


def _time_to(r, fraction: float) -> float:
    """t̂ at which *r* falls to *fraction* of σ̂0 (at least one decay constant)."""
    return max(r.time_to_fraction(fraction), r.decay_constant)


def plot_full_model_comparison(comparison, *, title: str | None = None, ax=None):
    """Fig 8: ``simulate`` stops at several κ over the jump-continued relaxation.

    Parameters
    ----------
    comparison : softbond.paper.FullModelComparison
        From :func:`softbond.paper.full_model_comparison`.

    Returns
    -------
    matplotlib.figure.Figure
        (a) σ̂ against t̂ (linear), (b) V̂ against t̂ (log-log) with the fold
        and the jump, (c) |σ̂_sim - σ̂c|/σ̂0 against t̂.
    """
    q = comparison.relaxation
    fig, axes = figure_axes(ax, 3, what="plot_full_model_comparison", width=PANEL_SIZE[0],
                            height=PANEL_SIZE[1], margins=PANEL_MARGINS)
    sig, vel, err = axes[0]
    t_max = comparison.t_max
    tq = np.linspace(0.0, t_max, 600)
    sig.plot(tq, q.sigma_at(tq), color="#000000", lw=2.2, label=r"quasi-steady ($\kappa\to 0$)")
    tv = np.geomspace(1e-4, t_max, 600)
    vel.loglog(tv, q.V_at(tv), color="#000000", lw=2.2)
    for k, s in enumerate(comparison.simulations):
        st = _style(k + 1)
        st["lw"] = 1.3
        lab = rf"$\kappa = 10^{{{round(math.log10(s.kappa))}}}$"
        t = s.t_hat * s.kappa
        keep = t <= t_max
        sig.plot(t[keep], s.sigma_hat[keep], label=lab, **st)
        pos = keep & (t > 0) & (s.V_hat > 0)
        vel.loglog(t[pos], s.V_hat[pos], **st)
        e = np.abs(s.sigma_hat[keep] - q.sigma_at(t[keep])) / q.sigma0_hat
        err.semilogy(t[keep][1:], np.maximum(e[1:], 1e-6), **st)
    _mark_jumps(sig, q, 0, 1.0, 1.0, [False])
    for j in q.jumps:
        vel.plot([j.t_hat, j.t_hat], [j.V_after, j.V_before], "o", ms=5, mfc="white",
                 mec="#000000", mew=1.3, zorder=5)
    sig.set_xlim(-_LEFT_PAD * t_max, t_max)
    sig.set_ylim(0, q.sigma0_hat * 1.05)
    vel.set_xlim(1e-4, t_max)
    err.set_xlim(-_LEFT_PAD * t_max, t_max)
    err.set_ylim(bottom=1e-5)
    _sparse_minor_ticks((vel, "x"), (vel, "y"), (err, "y"))
    t_label = r"$\hat t = t/t^*$"
    return _finish(fig, [(sig, t_label, r"$\hat\sigma$", "(a) stress"),
                         (vel, t_label, r"creep velocity $\hat V_c$", "(b) velocity"),
                         (err, t_label, r"$|\hat\sigma_{\rm sim}-\hat\sigma_c|/\hat\sigma_0$",
                          "(c) distance to the quasi-steady curve")], title)
