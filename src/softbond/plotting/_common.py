"""Figure creation shared by the plot functions."""

from __future__ import annotations


def new_figure(ncols: int = 1, nrows: int = 1, *, width: float = 5.2, height: float = 3.9,
               **kwargs):
    """A Figure with a grid of axes, sized for a slide; returns (fig, axes)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    return fig, axes
