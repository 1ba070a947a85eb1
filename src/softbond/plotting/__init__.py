"""Plots of softbond results. The only module that imports matplotlib.

Every function takes result objects and returns a
:class:`matplotlib.figure.Figure` (built without pyplot, so no global state
and no window); save it with ``fig.savefig(path)``.
"""

from __future__ import annotations

from ._common import new_figure
from .fit import plot_corner, plot_fit
from .relaxation import plot_relaxation
from .steady import plot_steady

__all__ = ["new_figure", "plot_corner", "plot_fit", "plot_relaxation", "plot_steady"]
