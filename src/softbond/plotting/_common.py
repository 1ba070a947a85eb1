"""Figure creation shared by the plot functions."""

from __future__ import annotations

import numpy as np


def new_figure(ncols: int = 1, nrows: int = 1, *, width: float = 5.2, height: float = 3.9,
               **kwargs):
    """A Figure with a grid of axes, sized for a slide; returns (fig, axes)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    return fig, axes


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

