"""Heat map of a 2-D slice of a parameter sweep."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._common import figure_axes


def _edges(values: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around coordinate *values* (midpoints, in log space if *log*)."""
    v = np.log(values) if log else np.asarray(values, dtype=float)
    if v.size == 1:
        e = np.array([v[0] - 0.5, v[0] + 0.5])
    else:
        mid = 0.5 * (v[1:] + v[:-1])
        e = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
    return np.exp(e) if log else e


def _is_log(coord) -> bool:
    if coord.attrs.get("spacing") == "log":
        return True
    v = np.asarray(coord.values, dtype=float)
    if v.size < 3 or np.any(v <= 0):
        return False
    r = v[1:] / v[:-1]
    return bool(np.allclose(r, r[0], rtol=1e-9) and not np.isclose(r[0], 1.0))


def plot_sweep_map(ds, variable: str, x: str, y: str, *,
                   select: Mapping[str, float] | None = None, log_color: bool | None = None,
                   title: str | None = None, ax=None):
    """Heat map of ``ds[variable]`` over dimensions *x* and *y*.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep result (:func:`softbond.sweep.run_sweep`).
    variable : str
        Output variable to draw (``decay_constant``, ``sigma_c``, ...).
    x, y : str
        Its dimensions for the horizontal and vertical axes.
    select : mapping, optional
        Values of its other dimensions (nearest coordinate); unnamed ones
        are taken at their first coordinate.
    log_color : bool, optional
        Logarithmic colour scale; default when the values are positive and
        span more than two decades.
    title : str, optional
        Figure title (default: the variable and the fixed coordinates).
    ax : matplotlib.axes.Axes or sequence of them, optional
        Where to draw (one Axes); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        Masked cells (no value: runaway, impasse, solver error) are grey;
        for a flag variable (``event``, ``reslide_event``, ``interior_peak``)
        the cells are coloured by its flag meanings.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm, Normalize

    da = ds[variable]
    sel = dict(select or {})
    fixed = {}
    for d in da.dims:
        if d in (x, y):
            continue
        if d in sel:
            da = da.sel({d: sel[d]}, method="nearest")
        else:
            da = da.isel({d: 0})
        fixed[d] = float(da[d].values)
    da = da.transpose(y, x)
    xs, ys = np.asarray(ds[x].values, float), np.asarray(ds[y].values, float)
    xlog, ylog = _is_log(ds[x]), _is_log(ds[y])
    vals = np.asarray(da.values)
    fig, axes = figure_axes(ax, 1, what="plot_sweep_map", width=6.4, height=4.8)
    ax = axes[0][0]
    xe, ye = _edges(xs, xlog), _edges(ys, ylog)
    if "flag_meanings" in ds[variable].attrs:  # event, reslide_event, interior_peak
        names = str(ds[variable].attrs.get("flag_meanings", "")).split()
        codes = list(np.asarray(ds[variable].attrs.get("flag_values", range(len(names)))))
        palette = {"completed": "#4c9be8", "runaway": "#e8744c", "impasse": "#9b4ce8",
                   "solver_error": "#555555", "not_computed": "#555555",
                   "rising_at_end": "#e8c84c", "interior_peak": "#4c9be8"}
        cmap = ListedColormap([palette.get(n, f"C{i}") for i, n in enumerate(names)])
        norm = BoundaryNorm(np.arange(len(codes) + 1) - 0.5, cmap.N)
        # colour by position in flag_values (codes need not be 0, 1, 2, ...)
        index = np.searchsorted(np.asarray(codes), vals)
        mesh = ax.pcolormesh(xe, ye, index, cmap=cmap, norm=norm)
        cb = fig.colorbar(mesh, ax=ax, ticks=range(len(codes)))
        cb.ax.set_yticklabels(names)
    else:
        finite = vals[np.isfinite(vals)]
        if log_color is None:
            log_color = bool(finite.size and finite.min() > 0
                             and finite.max() / finite.min() > 100)
        if finite.size == 0:
            norm = Normalize(0, 1)
        elif log_color:
            norm = LogNorm(finite.min(), finite.max())
        else:
            norm = Normalize(finite.min(), finite.max())
        from matplotlib import colormaps

        cmap = colormaps["viridis"].with_extremes(bad="0.75")
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(vals), cmap=cmap, norm=norm)
        cb = fig.colorbar(mesh, ax=ax)
        label = ds[variable].attrs.get("long_name", variable)
        cb.set_label(variable if len(label) > 60 else label)
        if np.any(~np.isfinite(vals)):
            ax.text(0.01, 0.01, "grey: no value (see event)", transform=ax.transAxes,
                    fontsize=8, va="bottom")
    if xlog:
        ax.set_xscale("log")
    if ylog:
        ax.set_yscale("log")
    ax.set_xlabel(f"{x} ({ds[x].attrs.get('long_name', '')})" if len(
        ds[x].attrs.get("long_name", "")) < 45 else x)
    ax.set_ylabel(f"{y} ({ds[y].attrs.get('long_name', '')})" if len(
        ds[y].attrs.get("long_name", "")) < 45 else y)
    if title is None:
        title = variable
        if fixed:
            title += " at " + ", ".join(f"{k} = {v:g}" for k, v in fixed.items())
    ax.set_title(title, fontsize=10)
    return fig
