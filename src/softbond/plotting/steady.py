"""Plot of the steady friction law and the bond fractions."""

from __future__ import annotations

import numpy as np

from ._common import check_plottable, figure_axes, scaled


def plot_steady(result, *, title: str | None = None, ax=None, system=None,
                logy: bool = True):
    """Steady friction law: σ̂0(V̂) against log V̂, and the bond fractions.

    Parameters
    ----------
    result : softbond.SteadyState
        From :func:`softbond.steady_state` over an array of velocities.
    title : str, optional
        Figure title.
    ax : matplotlib.axes.Axes or sequence of them, optional
        Where to draw (two Axes: stress and bond fractions); default a new figure.
    system : softbond.PhysicalSystem, optional
        Physical scales: velocity in m/s and stress in Pa.
    logy : bool
        Stress on a log axis (default; the decades of σ̂0 and the linear
        law c V̂ at small V̂), or on a linear axis from 0 (``False``), where
        the maximum and minimum of an N-shaped law stand out.

    Returns
    -------
    matplotlib.figure.Figure
    """
    v = np.atleast_1d(result.V_hat)
    vs, ss = (1.0, 1.0) if system is None else (system.V_star, system.sigma_star)
    check_plottable("plot_steady", V_hat=scaled(v, vs),
                    sigma_hat=scaled(np.atleast_1d(result.sigma_hat), ss),
                    c_V_hat=scaled(v, result.zero_velocity_slope * ss))
    own = ax is None
    fig, axes = figure_axes(ax, 2, what="plot_steady")
    ax0, ax1 = axes[0]
    pos = v > 0
    ax0.loglog(v[pos] * vs, np.atleast_1d(result.sigma_hat)[pos] * ss, "k-", lw=2,
               label=r"$\hat\sigma_0$")
    c = result.zero_velocity_slope
    ax0.loglog(v[pos] * vs, v[pos] * (c * ss), "k:", lw=1, label=rf"$c\,\hat V$, $c = {c:.4g}$")
    if not logy:
        ax0.set_yscale("linear")
    if system is None:
        ax0.set_xlabel(r"sliding velocity $\hat V = V/V^*$")
        ax0.set_ylabel(r"friction stress $\hat\sigma_0 = \sigma_0/\sigma^*$")
    else:
        ax0.set_xlabel("sliding velocity $V$ (m/s)")
        ax0.set_ylabel(r"friction stress $\sigma_0$ (Pa)")
    ymax = ss * np.nanmax(np.atleast_1d(result.sigma_hat)[pos]) if np.any(pos) else 1.0
    if logy:
        ax0.set_ylim(top=ymax * 3)
    else:
        ax0.set_ylim(0, ymax * 1.08)
    ax0.legend(frameon=False)
    ax0.grid(True, which="both", alpha=0.25)

    vp = v[pos] * vs
    ax1.semilogx(vp, np.atleast_1d(result.bonds)[pos], "k-", lw=2, label=r"all, $N/N_0$")
    ax1.semilogx(vp, np.atleast_1d(result.weak_bonds)[pos], "C0--", lw=1.6,
                 label=r"weak, $N_w/N_0$")
    ax1.semilogx(vp, np.atleast_1d(result.strong_bonds)[pos], "C3-.", lw=1.6,
                 label=r"strong, $N_s/N_0$")
    ax1.set_xlabel(r"sliding velocity $\hat V$" if system is None else "sliding velocity $V$ (m/s)")
    ax1.set_ylabel("bond fraction")
    ax1.set_ylim(0, 1)
    ax1.legend(frameon=False)
    ax1.grid(True, which="both", alpha=0.25)
    p = result.params
    if not own and title is None:
        return fig
    fig.suptitle(title or (rf"$u_w$={p.u_w:g}, $u_{{ws}}$={p.u_ws:g}, $t_{{wsw}}$={p.t_wsw:g}, "
                           rf"$\tau_{{ws}}$={p.tau_ws:g}, $\lambda_{{ws}}$={p.lambda_ws:g}, "
                           rf"$\hat\gamma$={p.gamma_hat:g}"))
    return fig
