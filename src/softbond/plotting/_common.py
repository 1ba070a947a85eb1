"""Figure creation shared by the plot functions."""

from __future__ import annotations

import numpy as np


def new_figure(ncols: int = 1, nrows: int = 1, *, width: float = 5.2, height: float = 3.9,
               margins: tuple[float, float, float, float, float] | None = None, **kwargs):
    """A Figure with a grid of axes, sized for a slide; returns (fig, axes).

    *width* and *height* are those of one panel's cell, inches. The layout is
    matplotlib's constrained layout, or with *margins* = (left, right,
    bottom, top, gap between panels), inches, a fixed one: a figure whose
    labels are known, drawn once at the size it is made (constrained layout
    lays the figure out at every draw, a cost about that of the draw itself).
    """
    from matplotlib.figure import Figure

    size = (width * ncols, height * nrows)
    if margins is None:
        fig = Figure(figsize=size, layout="constrained")
        return fig, fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    left, right, bottom, top, gap = margins
    fig = Figure(figsize=size)
    panel_w = (size[0] - left - right - gap * (ncols - 1)) / ncols
    panel_h = (size[1] - bottom - top - gap * (nrows - 1)) / nrows
    fig.subplots_adjust(left=left / size[0], right=1 - right / size[0],
                        bottom=bottom / size[1], top=1 - top / size[1],
                        wspace=gap / panel_w, hspace=gap / panel_h)
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kwargs)


#: the magnitudes a plot draws: matplotlib's axis limits, margins and log ticks
#: overflow (and underflow) within a few decades of the doubles' range
PLOT_MAX, PLOT_MIN = 1e300, 1e-300
#: decades a log axis reaches beyond its data on each side, as a fraction of the
#: data's span plus a constant: 5 % margins, and the log locator's ticks one
#: stride (up to a fifth of the span) outside the limits, and a 10x headroom
_LOG_MARGIN, _HEADROOM = 0.25, 1.0


def check_plottable(what: str, **values) -> None:
    """ParameterError if values to be drawn reach beyond what matplotlib's axes hold.

    *values* maps a quantity's name (as the message gives it) to its array,
    in the units it is drawn in. Allowed: finite magnitudes up to
    :data:`PLOT_MAX`, and positive values (drawn on log axes) whose span,
    with the axes' margins, stays within [:data:`PLOT_MIN`, PLOT_MAX].
    """
    import math

    from ..errors import ParameterError

    for name, x in values.items():
        x = np.abs(np.asarray(x, dtype=float))
        if np.any(np.isinf(x)):  # (NaN is a masked value, left out of the drawing)
            raise ParameterError(
                f"{what}: {name} reaches beyond the largest double (1.8e308) in the units it "
                "is drawn in; write the table instead (--out), or plot a smaller range")
        x = x[np.isfinite(x) & (x > 0)]
        if not x.size:
            continue
        top, bottom = math.log10(x.max()), math.log10(x.min())
        pad = _LOG_MARGIN * (top - bottom) + _HEADROOM
        if top + pad > math.log10(PLOT_MAX) or bottom - pad < math.log10(PLOT_MIN):
            raise ParameterError(
                f"{what}: {name} from {x.min():.6g} to {x.max():.6g} cannot be drawn "
                f"(matplotlib's log axes, with their margins, hold {PLOT_MIN:g} to "
                f"{PLOT_MAX:g}); write the table instead (--out), or plot a smaller range")


def scaled(x, scale: float) -> np.ndarray:
    """*x* times *scale* as floats, in the units a plot draws: inf where the product
    leaves the doubles (no overflow warning; :func:`check_plottable` refuses it)."""
    with np.errstate(over="ignore"):
        return np.asarray(x, dtype=float) * scale


def figure_axes(ax, ncols: int = 1, nrows: int = 1, *, what: str = "this plot", **kwargs):
    """(fig, axes) as :func:`new_figure` does, or the caller's axes.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, sequence of Axes or None
        ``None``: a new figure (*kwargs* go to :func:`new_figure`). Otherwise
        exactly ``ncols * nrows`` Axes of one figure, row by row (a single
        Axes when the plot has one panel).
    what : str
        The plot's name, for the error message.

    Returns
    -------
    (Figure, ndarray of Axes with shape (nrows, ncols))
    """
    if ax is None:
        return new_figure(ncols, nrows, **kwargs)
    flat = list(np.ravel(np.asarray(ax, dtype=object)))
    if len(flat) != ncols * nrows or not all(hasattr(a, "plot") for a in flat):
        from ..errors import ParameterError

        raise ParameterError(f"ax: {what} draws {ncols * nrows} panel(s); pass "
                             f"{ncols * nrows} matplotlib Axes (or ax=None for a new figure); "
                             f"got {len(flat)} item(s)")
    axes = np.empty(len(flat), dtype=object)
    axes[:] = flat
    return flat[0].figure, axes.reshape(nrows, ncols)

