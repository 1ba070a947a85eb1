"""Plots of softbond results. The only module that imports matplotlib.

Every function takes result objects and returns a
:class:`matplotlib.figure.Figure` (built without pyplot, so no global state
and no window); save it with ``fig.savefig(path)``.
"""

from __future__ import annotations

from ._common import new_figure
from .dynamics import plot_hold_slide, plot_simulation, plot_snapshots
from .fit import plot_corner, plot_fit, plot_profiles
from .paper import plot_full_model_comparison, plot_paper_figure
from .rate_state import plot_healing, plot_rate_state
from .relaxation import plot_relaxation
from .stability import plot_stability
from .steady import plot_steady
from .sweep import plot_sweep_map

__all__ = ["new_figure", "plot_corner", "plot_fit", "plot_full_model_comparison",
           "plot_healing", "plot_hold_slide", "plot_paper_figure", "plot_profiles",
           "plot_rate_state", "plot_relaxation", "plot_simulation", "plot_snapshots",
           "plot_stability", "plot_steady", "plot_sweep_map"]
