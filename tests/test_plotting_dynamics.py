"""plot_simulation in physical units (softbond.plotting.dynamics, issue 28):
with a system, time is t = κ t̂ t* in s, stress σ̂ σ* in Pa and velocities
V̂ V* in m/s; without one, the dimensionless axes."""

from __future__ import annotations

import numpy as np
import pytest

import softbond as sb
from softbond.plotting import plot_simulation

pytest.importorskip("matplotlib")


def _run():
    exp = sb.experiment("gelatin-5pct")
    sim = sb.simulate([sb.slide(5.0, 5.0), sb.hold(5.0)], exp.params, kappa=0.05,
                      method="direct")
    return exp.system, sim


def test_physical_units_with_a_system():
    system, sim = _run()
    fig = plot_simulation(sim, system=system)
    ax0, ax1, _ = fig.axes[:3]
    (line,) = [ln for ln in ax0.get_lines() if ln.get_label() == "time-dependent"]
    t_s = 0.05 * np.asarray(sim.t_hat) * system.sigma_star / (system.K_b * system.V_star)
    np.testing.assert_allclose(line.get_xdata(), t_s, rtol=1e-12)
    np.testing.assert_allclose(line.get_ydata(), np.asarray(sim.sigma_hat) * 1770.0,
                               rtol=1e-12)
    assert "(s)" in fig.axes[2].get_xlabel()
    assert "(Pa)" in ax0.get_ylabel() and "(m/s)" in ax1.get_ylabel()
    puller = next(ln for ln in ax1.get_lines() if "puller" in ln.get_label())
    assert np.nanmax(puller.get_ydata()) == pytest.approx(5.0 * system.V_star, rel=1e-12)
    assert system.sigma_star == pytest.approx(1770.0)


def test_dimensionless_without_a_system():
    _, sim = _run()
    fig = plot_simulation(sim)
    line = fig.axes[0].get_lines()[0]
    np.testing.assert_array_equal(line.get_ydata(), sim.sigma_hat)
    assert "tau_w" in fig.axes[2].get_xlabel()
