"""Plots of a fit: data, fitted curve and residuals; corner plot of a posterior."""

from __future__ import annotations

import numpy as np

from ._common import figure_axes


def plot_fit(result, *, log_time: bool = False, title: str | None = None, ax=None):
    """Data, fitted model and residuals of every dataset of a fit.

    Parameters
    ----------
    result : softbond.fitting.FitResult
        From :func:`softbond.fit`.
    log_time : bool
        Logarithmic time axis for relaxation data (steady friction curves are
        always drawn against log velocity).
    title : str, optional
        Figure title (default: the reduced χ² and the free parameters).
    ax : matplotlib.axes.Axes or sequence of them, optional
        Where to draw: 2 n Axes for n datasets: the stress row, then the residual row.
        Default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        One column per dataset: stress (kPa) with the model curve above,
        residuals (in standard uncertainties if the data had them, else kPa)
        below.
    """
    n = len(result.datasets)
    own = ax is None
    fig, axes = figure_axes(ax, n, 2, what="plot_fit", width=5.0, height=2.6, sharex="col",
                            gridspec_kw={"height_ratios": [3, 1.3]})
    for i, d in enumerate(result.datasets):
        ax, axr = axes[0][i], axes[1][i]
        x = np.asarray(d["x"], dtype=float)
        y = np.asarray(d["sigma"], dtype=float)
        err = None if d["sigma_err"] is None else np.asarray(d["sigma_err"], dtype=float)
        steady = d["kind"] == "steady"
        xs, ms = result.curve(i)
        if not steady and log_time:
            pos = x > 0
            lo = x[pos].min() if np.any(pos) else 1e-3
            xs = np.logspace(np.log10(lo), np.log10(x.max()), 400)
            xs, ms = result.curve(i, xs)
        if err is not None:
            ax.errorbar(x, y / 1e3, yerr=err / 1e3, fmt="o", ms=2.5, color="0.45", lw=0.6,
                        label="data", zorder=1)
        else:
            ax.plot(x, y / 1e3, "o", ms=2.5, color="0.45", label="data", zorder=1)
        ax.plot(xs, ms / 1e3, "C3-", lw=1.8, label="fit", zorder=2)
        res = np.asarray(d["residual"], dtype=float)
        if err is not None:
            axr.plot(x, res / err, "o", ms=2, color="C0")
            axr.set_ylabel("residual / uncertainty")
        else:
            axr.plot(x, res / 1e3, "o", ms=2, color="C0")
            axr.set_ylabel("residual (kPa)")
        axr.axhline(0, color="k", lw=0.8)
        if steady:
            ax.set_xscale("log")
            axr.set_xscale("log")
            axr.set_xlabel("sliding velocity V (m/s)")
            ax.set_ylabel("steady friction stress (kPa)")
        else:
            if log_time:
                ax.set_xscale("log")
                axr.set_xscale("log")
            axr.set_xlabel("time since stop t (s)")
            ax.set_ylabel("shear stress (kPa)")
        v0 = d.get("V0")
        ax.set_title(d["name"] + (f", V0 = {v0 * 1e3:.3g} mm/s" if v0 else ""), fontsize=10)
        ax.legend(frameon=False)
        ax.grid(True, which="both", alpha=0.25)
        axr.grid(True, which="both", alpha=0.25)
    if not own and title is None:
        return fig
    fig.suptitle(title or (f"fit of {', '.join(result.free)}: reduced "
                           rf"$\chi^2$ = {result.redchi:.4g}"))
    return fig


def plot_corner(result):
    """Corner plot of the posterior sample of a fit made with ``sample=True``.

    Needs the ``corner`` package (``pip install 'softbond[mcmc]'``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    try:
        import corner
    except ImportError:
        from ..errors import SoftbondError

        raise SoftbondError("the corner plot needs corner: pip install 'softbond[mcmc]'") \
            from None
    post = result.posterior
    if post is None:
        from ..errors import ParameterError

        raise ParameterError("this fit has no posterior sample; fit with sample=True")
    k = len(post.names)
    fig = Figure(figsize=(2.2 * k + 1, 2.2 * k + 1))
    fig.subplots(k, k)
    corner.corner(np.asarray(post.samples), labels=list(post.names), fig=fig,
                  quantiles=[0.16, 0.5, 0.84], show_titles=True, title_fmt=".3g",
                  truths=[result.values[n] for n in post.names], truth_color="C3")
    return fig
