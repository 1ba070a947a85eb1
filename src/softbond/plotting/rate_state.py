"""Rate-and-state fits of the full model's velocity steps, and healing."""

from __future__ import annotations

import math

import numpy as np

from ._common import figure_axes


def plot_rate_state(result, *, law: str | None = None, title: str | None = None, ax=None):
    """The full model's velocity steps and their RSF fits, one panel per step.

    Parameters
    ----------
    result : softbond.RateStateResult
        From :func:`softbond.rate_state`.
    law : {"aging", "slip"}, optional
        Draw only this law's fits (default: every law fitted).
    title : str, optional
    ax : sequence of matplotlib Axes, optional
        One Axes per step; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    steps = result.steps
    n = len(steps)
    ncols = min(n, 2)
    nrows = math.ceil(n / ncols)
    fig, axes = figure_axes(ax, ncols, nrows, what="plot_rate_state")
    flat = list(np.ravel(axes))
    laws = [law] if law else list(dict.fromkeys(f.law for f in result.fits))
    styles = {"aging": ("C0", "--"), "slip": ("C3", ":")}
    for i, s in enumerate(steps):
        a = flat[i]
        a.plot(s.t_hat, s.delta_sigma_hat, "k-", lw=1.6, label="bond model")
        for name in laws:
            f = result.fit(s.ratio, name)
            color, ls = styles.get(name, ("C2", "-."))
            a.plot(s.t_hat, f.model_sigma_hat[0], color=color, ls=ls, lw=1.3,
                   label=f"{name}: A {f.A:.3g}, B {f.B:.3g}, $D_c$ {f.D_c:.3g}")
        a.axhline(s.steady_change, color="0.6", lw=0.8)
        a.set_xscale("symlog", linthresh=max(float(s.t_hat[1]), 1e-6))
        a.set_xlim(0.0, float(s.t_hat[-1]))
        a.set_title(rf"step $\times${s.ratio:.3g} from $\hat V$ = {s.V_before:g}",
                    fontsize="medium")
        a.set_xlabel(r"time after the step $\hat t$ ($\tau_w$)")
        a.set_ylabel(r"$\Delta\hat\sigma$")
        a.legend(frameon=False, fontsize="x-small")
        a.grid(True, alpha=0.25)
    for a in flat[n:]:
        a.set_visible(False)
    fig.suptitle(title or rf"RSF from the bond model at $\hat V$ = {result.V_hat:g}, "
                          rf"$\kappa$ = {result.kappa:g} ({result.regime})")
    return fig


def plot_healing(result, *, title: str | None = None, ax=None):
    """Re-slide peak Δσ̂_peak against hold time for each κ, with the healing
    rate and the no-peak threshold.

    Parameters
    ----------
    result : softbond.HealingResult
        From :func:`softbond.healing`.
    title : str, optional
    ax : matplotlib Axes or sequence of two, optional
        Where to draw (peaks against hold; rate against κ); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = figure_axes(ax, 2, what="plot_healing")
    a0, a1 = np.ravel(axes)[:2]
    th = np.asarray(result.hold_t_hat)
    for k, pk, inside in zip(result.kappas, result.peak_minus_steady, result.interior_peak,
                             strict=True):
        line, = a0.semilogx(th, pk, "o-", lw=1.2, ms=4, label=rf"$\kappa$ = {k:.3g}")
        a0.semilogx(th[~inside], pk[~inside], "x", color=line.get_color(), ms=7)
    a0.axhline(0.0, color="0.6", lw=0.8)
    a0.set_xlabel(r"hold time $\hat t_h$ ($\tau_w$)")
    a0.set_ylabel(r"peak $-$ steady, $\Delta\hat\sigma_{peak}$ (x: no peak)")
    a0.legend(frameon=False, fontsize="x-small")
    ok = np.isfinite(result.healing_rate)
    a1.semilogx(result.kappas[ok], result.healing_rate[ok], "ko-", lw=1.2)
    if result.threshold_kappa is not None:
        a1.axvline(result.threshold_kappa, color="C3", ls="--",
                   label=rf"no peak below $\kappa$ = {result.threshold_kappa:.3g}")
        a1.legend(frameon=False, fontsize="small")
    a1.set_xlabel(r"$\kappa = K_b/(M N_0)$")
    a1.set_ylabel(r"healing rate $d\Delta\hat\sigma/d\log_{10}\hat t_h$")
    for a in (a0, a1):
        a.grid(True, which="both", alpha=0.25)
    fig.suptitle(title or rf"healing at $\hat V$ = {result.V_hat:g}")
    return fig
