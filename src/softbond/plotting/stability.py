"""The stability map of steady sliding: κ against V̂, stable or stick-slip."""

from __future__ import annotations

import numpy as np

from ._common import check_plottable, figure_axes


def _map_panel(ax, v, kc, extrema, *, vs: float, ks: float, kappa_line, labels) -> None:
    """One map: the critical stiffness κ_c(V̂) (times *ks*) against V̂ (times *vs*),
    stick-slip below it, stable above; extrema of σ̂0 as vertical lines."""
    pos = kc > 0
    drawn = kc[pos] * ks
    if drawn.size:
        top = drawn.max() * 30.0
        bottom = drawn.min() / 30.0
    else:  # stable everywhere: a nominal decade around the asked-for stiffness
        ref = kappa_line if kappa_line is not None else ks
        top, bottom = ref * 10.0, ref / 10.0
    if kappa_line is not None:
        top, bottom = max(top, kappa_line * 3.0), min(bottom, kappa_line / 3.0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.axhspan(bottom, top, color="C2", alpha=0.08, lw=0)
    filled = np.where(pos, kc * ks, bottom)
    ax.fill_between(v * vs, bottom, filled, where=pos, color="C3", alpha=0.25, lw=0,
                    label="stick-slip (unstable)", interpolate=False)
    kc_drawn = np.where(pos, kc * ks, np.nan)
    ax.plot(v * vs, kc_drawn, "k-", lw=2, label=labels["curve"])
    for e in extrema:
        style = "--" if e.kind == "maximum" else ":"
        ax.axvline(e.V_hat * vs, color="0.35", ls=style, lw=1.2,
                   label=f"$\\hat\\sigma_0$ {e.kind}, $\\hat V$ = {e.V_hat:.4g}")
    if kappa_line is not None:
        ax.axhline(kappa_line, color="C0", lw=1.4, label=labels["line"])
    ax.set_ylim(bottom, top)
    lo_v, hi_v = v.min() * vs, v.max() * vs
    if not hi_v > lo_v:  # one velocity: a decade around it (identical limits are singular)
        lo_v, hi_v = lo_v / 3.0, hi_v * 3.0
    ax.set_xlim(lo_v, hi_v)
    ax.text(0.02, 0.97, "stable", transform=ax.transAxes, va="top", color="C2")
    ax.set_xlabel(labels["x"])
    ax.set_ylabel(labels["y"])
    ax.grid(True, which="both", alpha=0.2)
    ax.legend(frameon=False, fontsize="small", loc="lower right")


def plot_stability(result, *, ax=None, system=None, kappa: float | None = None,
                   title: str | None = None):
    """Stability map of steady sliding: κ_c(V̂), stick-slip below, stable above.

    The steady law's extrema (σ̂0 maxima dashed, minima dotted) bound its
    velocity-weakening branches (and the folds between a maximum and the
    next minimum); κ_c vanishes at them. With a physical system that has
    K_b and τ_w (or M and N0), a second panel shows the same map in SI: the
    critical block stiffness K_b,c (Pa/m) against V (m/s), with the
    system's own K_b marked.

    Parameters
    ----------
    result : softbond.StabilityResult
        From :func:`softbond.stability` over an array of velocities.
    ax : matplotlib.axes.Axes or sequence of them, optional
        One Axes (two with a physical system); default a new figure.
    system : softbond.PhysicalSystem, optional
        Physical scales; default the result's own.
    kappa : float, optional
        A stiffness to mark (dimensionless), e.g. the experiment's κ.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    system = system if system is not None else result.system
    si = system is not None and system.has_kappa
    v = np.atleast_1d(np.asarray(result.V_hat, dtype=float)).ravel()
    kc = np.atleast_1d(np.asarray(result.kappa_c, dtype=float)).ravel()
    order = np.argsort(v)
    v, kc = v[order], kc[order]
    check_plottable("plot_stability", V_hat=v, kappa_c=kc)
    own = ax is None
    fig, axes = figure_axes(ax, 2 if si else 1, what="plot_stability")
    extrema = getattr(result, "extrema", ())
    _map_panel(axes[0, 0], v, kc, extrema, vs=1.0, ks=1.0, kappa_line=kappa,
               labels={"curve": r"$\kappa_c(\hat V)$", "line": rf"$\kappa$ = {kappa:.3g}"
                       if kappa is not None else "",
                       "x": r"sliding velocity $\hat V = V/V^*_w$",
                       "y": r"stiffness $\kappa = K_b/(M N_0) = \tau_w/t^*$"})
    if si:
        per_kappa = system.K_b / system.kappa
        check_plottable("plot_stability", V_m_per_s=v * system.V_star,
                        K_b_c=kc * per_kappa)
        _map_panel(axes[0, 1], v, kc, extrema, vs=system.V_star, ks=per_kappa,
                   kappa_line=system.K_b,
                   labels={"curve": r"$K_{b,c}(V)$",
                           "line": f"$K_b$ = {system.K_b:.3g} Pa/m ($\\kappa$ = "
                                   f"{system.kappa:.2g})",
                           "x": "sliding velocity $V$ (m/s)",
                           "y": "block stiffness per area $K_b$ (Pa/m)"})
    if not own and title is None:
        return fig
    p = result.params
    fig.suptitle(title or (rf"stability of steady sliding" "\n" rf"$u_w$={p.u_w:g}, "
                           rf"$u_{{ws}}$={p.u_ws:.4g}, $t_{{wsw}}$={p.t_wsw:g}, "
                           rf"$\tau_{{ws}}$={p.tau_ws:g}, $\lambda_{{ws}}$={p.lambda_ws:g}, "
                           rf"$\hat\gamma$={p.gamma_hat:g}"))
    return fig
