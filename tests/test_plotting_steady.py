"""plot_steady's stress axis: log (default) or linear (``logy=False``)."""

from __future__ import annotations

import numpy as np

import softbond as sb
from softbond.plotting import plot_steady


def test_linear_stress_axis_shows_the_n_shape():
    # u_s = 0.3: the base set's law is N-shaped (a maximum, then a minimum below V̂ = 5)
    p = sb.StrongBondParams().replace(u_s=0.3)
    v = np.geomspace(1e-2, 30, 200)
    s = sb.steady_state(v, p)
    ax_log = plot_steady(s).axes[0]
    assert ax_log.get_yscale() == "log"
    fig = plot_steady(s, logy=False)
    ax = fig.axes[0]
    assert ax.get_yscale() == "linear" and ax.get_xscale() == "log"
    lo, hi = ax.get_ylim()
    assert lo == 0 and np.max(s.sigma_hat) < hi < 1.2 * np.max(s.sigma_hat)
    # the drawn law has a local maximum and a local minimum inside the window
    y = ax.lines[0].get_ydata()
    turns = np.count_nonzero(np.diff(np.sign(np.diff(y))))
    assert turns == 2
