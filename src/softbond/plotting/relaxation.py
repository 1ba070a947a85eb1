"""Plots of quasi-steady relaxations σ̂c(t̂)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._common import check_plottable, figure_axes, scaled

_STYLES = ("k-", "C3-", "C2-", "C0-", "C1-", "C4-")


def plot_relaxation(results, labels: Sequence[str] | None = None, *, title: str | None = None,
                    time_label: str = r"time since stop $\hat t = t/t^*$",
                    stress_label: str = r"stress $\hat\sigma_c = \sigma_c/\sigma^*$",
                    time_scale: float = 1.0, stress_scale: float = 1.0, ax=None,
                    system=None):
    """Relaxation curves on a linear-time and a log-time panel.

    A jump of the creep velocity at a fold of the steady law
    (``RelaxationResult.jumps``) is marked by an open circle on the curve at
    the jump's time and stress (the stress is continuous there) and a thin
    vertical line.

    Parameters
    ----------
    results : RelaxationResult or sequence of them
        From :func:`softbond.relax`.
    labels : sequence of str, optional
        Legend entries, one per result.
    title : str, optional
        Figure title.
    time_label, stress_label : str
        Axis labels (change them with the scales for physical units).
    time_scale, stress_scale : float
        Factors applied to t̂ and σ̂c before plotting (t* in s and σ* in Pa,
        say, or their multiples).
    ax : matplotlib.axes.Axes or sequence of them, optional
        Where to draw (two Axes: linear and log time); default a new figure.
    system : softbond.PhysicalSystem, optional
        Physical scales: time in s and stress in Pa (sets the scales and
        labels unless given).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(results, (list, tuple)):
        results = [results]
    labels = list(labels) if labels is not None else [
        rf"$\hat V_0$ = {r.V0_hat:g}" for r in results]
    if system is not None and system.K_b is not None:
        if time_scale == 1.0 and stress_scale == 1.0:
            time_scale, stress_scale = system.t_star, system.sigma_star
            time_label, stress_label = "time since stop $t$ (s)", r"stress $\sigma_c$ (Pa)"
    # the curves in the units drawn, each checked before any axes are made
    drawn = [(scaled(r.t_hat, time_scale), scaled(r.sigma_hat, stress_scale)) for r in results]
    for t, s in drawn:
        check_plottable("plot_relaxation", t_hat=t, sigma_hat=s)
    fig, axes = figure_axes(ax, 2, what="plot_relaxation")
    lin, log = axes[0]
    _widen_single_times(lin, log, [t for t, _ in drawn])  # (before any data: no autoscale)
    jump_labelled = False
    for i, (r, lab, (t, s)) in enumerate(zip(results, labels, drawn, strict=True)):
        style = _STYLES[i % len(_STYLES)]
        if r.ended_early:
            lab = f"{lab} ({r.event} at $\\hat t$={r.event_t_hat:.3g})"
        lin.plot(t, s, style, lw=1.8, label=lab)
        pos = t > 0
        log.semilogx(t[pos], s[pos], style, lw=1.8, label=lab)
        colour = style[:2] if style[0] == "C" else "k"
        jumps = [j for j in getattr(r, "jumps", ()) if j.t_hat * time_scale <= t[-1]]
        for j in jumps:
            tj, sj = j.t_hat * time_scale, j.sigma_hat * stress_scale
            for ax in (lin, log):
                ax.axvline(tj, color=colour, lw=0.6, ls=":", alpha=0.7)
                first = not jump_labelled and ax is lin
                ax.plot([tj], [sj], "o", mfc="white", mec=colour, ms=7, mew=1.5,
                        label=r"jump at a fold ($\hat V_b \to \hat V_c$)" if first else None)
                jump_labelled = jump_labelled or first
        if r.ended_early:
            for ax in (lin, log):
                ax.plot([r.event_t_hat * time_scale if r.event_t_hat > 0 else t[-1]],
                        [s[-1]], "x", color=colour, ms=9, mew=2)
    for ax in (lin, log):
        ax.set_xlabel(time_label)
        ax.set_ylabel(stress_label)
        ax.set_ylim(bottom=0)
        ax.grid(True, which="both", alpha=0.25)
    lin.set_title("linear time")
    log.set_title("log time")
    lin.legend(frameon=False, fontsize=9)
    if title:
        fig.suptitle(title)
    return fig


def _widen_single_times(lin, log, times) -> None:
    """Give an axis whose curves (their *times*, as drawn) hold one distinct time a
    span around it (a relaxation of two points has one positive time: matplotlib
    would warn of identical limits and pick its own)."""
    t = np.concatenate(times)
    t = t[np.isfinite(t)]
    pos = t[t > 0]
    if pos.size and pos.min() == pos.max():
        log.set_xscale("log")
        log.set_xlim(pos[0] / 10.0, pos[0] * 10.0)
    if t.size and t.min() == t.max():
        lin.set_xlim(t[0] - 1.0, t[0] + 1.0) if t[0] == 0 else lin.set_xlim(0.0, 2.0 * t[0])
