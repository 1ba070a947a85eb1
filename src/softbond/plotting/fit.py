"""Plots of a fit: data, fitted curve and residuals; corner plot of a posterior."""

from __future__ import annotations

import numpy as np

from ._common import figure_axes, new_figure


def _title(result) -> str:
    """Reduced χ² when the residuals are weighted, else the RMS residual in Pa."""
    if any(d["sigma_err"] is not None for d in result.datasets):
        return (f"fit of {', '.join(result.free)}: reduced "
                rf"$\chi^2$ = {result.redchi:.4g}")
    rms = float(np.sqrt(result.chisqr / result.ndata))
    return (f"fit of {', '.join(result.free)}: RMS residual {rms:.4g} Pa "
            "(no data uncertainties)")


def plot_fit(result, *, log_time: bool = False, title: str | None = None,
             band: float | None = 2.0, ax=None):
    """Data, fitted model and residuals of every dataset of a fit.

    Parameters
    ----------
    result : softbond.fitting.FitResult
        From :func:`softbond.fit`.
    log_time : bool
        Logarithmic time axis for relaxation data (steady friction curves are
        always drawn against log velocity).
    title : str, optional
        Figure title (default: the free parameters and the reduced χ², or
        the RMS residual in Pa when the data carry no uncertainties).
    band : float or None
        Draw the fitted curve's confidence band of ± *band* standard errors
        (:meth:`FitResult.band`, Jacobian propagation; default 2); None: no band.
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
        if band:
            _, blo, bhi = result.band(i, xs, band)
            if np.all(np.isfinite(blo)):
                ax.fill_between(xs, blo / 1e3, bhi / 1e3, color="C3", alpha=0.25, lw=0,
                                label=f"±{band:g}σ band", zorder=1.5)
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
    fig.suptitle(title or _title(result))
    return fig


def plot_profiles(result, *, ax=None):
    """Profile likelihood Δχ² of every free parameter, with its intervals.

    Parameters
    ----------
    result : softbond.fitting.FitResult
        A fit with profiles (``fit(..., profile=True)``, the default).
    ax : sequence of matplotlib Axes, optional
        One axes per free parameter (default: a new figure, one column each).

    Returns
    -------
    matplotlib.figure.Figure
        Per parameter: the profile Δχ² (dots and line), the Jacobian's
        parabola ((p - p̂)/σ_p)² (dashed), the levels 1 and 4 (1σ, 2σ) and the
        profile intervals (shaded).
    """
    prof = result.profiles
    if not prof:
        from ..errors import ParameterError

        raise ParameterError("this fit has no profiles; fit with profile=True")
    if ax is None:
        fig, axes = new_figure(len(prof), 1, width=3.6, height=3.0)
        axes = list(axes[0])
    else:
        axes = list(np.atleast_1d(ax))
        if len(axes) != len(prof):
            from ..errors import ParameterError

            raise ParameterError(f"ax: give {len(prof)} axes (one per free parameter); "
                                 f"got {len(axes)}")
        fig = axes[0].figure
    for a, p in zip(axes, prof, strict=True):
        v, se = result.values[p.name], result.stderr.get(p.name, np.nan)
        x = np.asarray(p.values)
        a.plot(x, p.delta_chisqr, "o-", ms=3, color="C0", label="profile")
        if np.isfinite(se) and se > 0:
            xx = np.linspace(x.min(), x.max(), 200)
            a.plot(xx, ((xx - v) / se) ** 2, "--", color="0.5", label="Jacobian")
        for k, alpha in ((2, 0.12), (1, 0.25)):
            lo, hi = p.intervals[k]
            a.axvspan(max(lo, x.min()), min(hi, x.max()), color="C0", alpha=alpha, lw=0)
            a.axhline(k * k, color="k", lw=0.6, ls=":")
        a.set_ylim(0, max(6.0, 1.1 * min(float(np.max(p.delta_chisqr)), 10.0)))
        a.set_xlabel(p.name + (f" ({_unit(p.name)})" if _unit(p.name) else ""))
        a.set_ylabel(r"$\Delta\chi^2$")
        a.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3), useMathText=True)
        a.set_title(p.name + (" (flat)" if p.flat else ""), fontsize=10)
        a.legend(frameon=False, fontsize=8)
    return fig


def _unit(name: str) -> str:
    return {"sigma_star": "Pa", "V_star": "m/s", "t_star": "s", "K_b": "Pa/m"}.get(name, "")


def plot_corner(result, *, fig=None):
    """Corner plot of the posterior sample of a fit made with ``sample=True``.

    Needs the ``corner`` package (``pip install 'softbond[mcmc]'``).

    Parameters
    ----------
    result : FitResult
        A fit with a posterior sample.
    fig : matplotlib.figure.Figure or SubFigure, optional
        Where to draw (a grid of k × k axes for k sampled parameters, which it
        must hold already or be empty for); default a new Figure. A corner
        plot is a grid, so it takes a figure where the other plot functions
        take ``ax=``.

    Returns
    -------
    matplotlib.figure.Figure
        *fig* (its parent Figure for a SubFigure), or the new Figure.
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
    samples = np.asarray(post.samples)
    # each column in a power of ten that makes its numbers readable (e.g. V* in
    # 1e-4 m/s), named in the axis label
    exps = [_exponent(np.median(np.abs(samples[:, i]))) for i in range(k)]
    scale = np.array([10.0 ** -e for e in exps])
    labels = [_scaled_label(n, e) for n, e in zip(post.names, exps, strict=True)]
    if fig is None:
        fig = Figure(figsize=(2.3 * k + 1, 2.3 * k + 1))
    if not fig.axes:
        fig.subplots(k, k)
    elif len(fig.axes) != k * k:
        from ..errors import ParameterError

        raise ParameterError(f"fig must be empty or hold {k} x {k} axes (one per pair of the "
                             f"{k} sampled parameters); it holds {len(fig.axes)}")
    corner.corner(samples * scale, labels=labels, fig=fig,
                  quantiles=[0.16, 0.5, 0.84], show_titles=True, title_fmt=".3g",
                  truths=[result.values[n] * s for n, s in zip(post.names, scale, strict=True)],
                  truth_color="C3", max_n_ticks=4, label_kwargs={"fontsize": 10})
    for a in fig.axes:
        a.tick_params(labelsize=8)
    return fig.figure  # the Figure itself, or a SubFigure's


def _exponent(v: float) -> int:
    """A multiple of 3 (engineering) power of ten for numbers of size *v*; 0 near 1."""
    if not np.isfinite(v) or v == 0 or 1e-2 <= v < 1e3:
        return 0
    return int(3 * np.floor(np.log10(v) / 3))


def _scaled_label(name: str, e: int) -> str:
    unit = _unit(name)
    factor = rf"$10^{{{e}}}$ " if e else ""
    return f"{name} ({factor}{unit})" if (unit or factor) else name
