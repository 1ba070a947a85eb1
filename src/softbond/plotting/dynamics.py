"""Plots of time-dependent simulations and slide-hold-slide series."""

from __future__ import annotations

import numpy as np

from ._common import figure_axes


def plot_simulation(sim, *, time: str = "t_hat", quasi_steady=None, title: str | None = None,
                    ax=None, system=None):
    """Stress, base velocity and bond fractions against time.

    Parameters
    ----------
    sim : softbond.Simulation
        From :func:`softbond.simulate`.
    time : {"t_hat", "t_relax"}
        Time axis: t/τ_w (kinetics) or κ t̂ = t/t* (relaxation).
    quasi_steady : softbond.RelaxationResult, optional
        A quasi-steady relaxation (:func:`softbond.relax`) to overlay; it is
        drawn from the start of the last hold, on the relaxation time.
    title : str, optional
        Figure title.
    ax : sequence of matplotlib Axes, optional
        Where to draw (three Axes: stress, velocities, bond fractions); default a new figure.
    system : softbond.PhysicalSystem, optional
        Physical scales (with K_b): time in s (t = κ t̂ t*, whichever *time*),
        stress in Pa (σ̂ σ*) and velocities in m/s (V̂ V*).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if time not in ("t_hat", "t_relax"):
        raise ValueError(f"time must be 't_hat' or 't_relax'; got {time!r}")
    si = system is not None and system.K_b is not None
    t = sim.t_hat if time == "t_hat" else sim.t_relax
    xlabel = r"time $\hat t = t/\tau_w$" if time == "t_hat" else r"time $\kappa\hat t = t/t^*$"
    s_scale = v_scale = 1.0
    if si:
        t = np.asarray(sim.t_relax) * system.t_star
        s_scale, v_scale = system.sigma_star, system.V_star
        xlabel = "time $t$ (s)"
    fig, axes = figure_axes(ax, 1, 3, what="plot_simulation", width=7.0, height=2.4,
                            sharex=True)
    ax0, ax1, ax2 = axes[:, 0]
    ax0.plot(t, np.asarray(sim.sigma_hat) * s_scale, "k-", lw=1.4, label="time-dependent")
    if quasi_steady is not None:
        holds = [i for i, s in enumerate(sim.protocol) if s.kind == "hold"]
        if holds:
            t0 = sim.t_hat[sim.segment_slice(holds[-1])][0]
            tq = np.asarray(quasi_steady.t_hat)
            if si:
                tq_axis = (tq + sim.kappa * t0) * system.t_star
            else:
                tq_axis = tq / sim.kappa + t0 if time == "t_hat" else tq + sim.kappa * t0
            ax0.plot(tq_axis, np.asarray(quasi_steady.sigma_hat) * s_scale, "C3--", lw=1.2,
                     label="quasi-steady")
            ax0.legend(frameon=False)
    ax0.set_ylabel("stress $\\sigma$ (Pa)" if si else r"stress $\hat\sigma$")
    v = np.asarray(sim.V_hat) * v_scale
    base, puller = (r"base $V_c$", r"puller $V_p$") if si else (r"base $\hat V_c$",
                                                                r"puller $\hat V_p$")
    pos = v > 0
    if np.any(pos) and v[pos].max() / max(v[pos].min(), 1e-300) > 100:
        ax1.semilogy(t[pos], v[pos], "k-", lw=1.2, label=base)
    else:
        ax1.plot(t, v, "k-", lw=1.2, label=base)
    ax1.plot(t, np.asarray(sim.puller_V_hat) * v_scale, "C0:", lw=1.2, label=puller)
    ax1.set_ylabel("velocity (m/s)" if si else r"velocity $\hat V = V/V^*$")
    ax1.legend(frameon=False, fontsize="small")
    ax2.plot(t, sim.bonds, "k-", lw=1.4, label=r"all, $N/N_0$")
    ax2.plot(t, sim.weak_bonds, "C0--", lw=1.2, label=r"weak, $N_w/N_0$")
    ax2.plot(t, sim.strong_bonds, "C3-.", lw=1.2, label=r"strong, $N_s/N_0$")
    ax2.set_ylabel("bond fraction")
    ax2.set_ylim(bottom=0)
    ax2.legend(frameon=False, fontsize="small")
    ax2.set_xlabel(xlabel)
    for ax in axes[:, 0]:
        ax.grid(True, alpha=0.25)
    fig.suptitle(title or rf"$\kappa$ = {sim.kappa:g}")
    return fig


def plot_snapshots(sim, *, title: str | None = None, ax=None):
    """Bond age distributions of a simulation's snapshots.

    Top: the age density n̂(â) ≈ bonds/width of each snapshot (log scale),
    with t_wsw, where weak bonds turn strong, marked. Bottom: each cohort's
    stretch ΔL̂ against its age.

    Parameters
    ----------
    sim : softbond.Simulation
        From :func:`softbond.simulate` with ``snapshot_times``.
    title : str, optional
        Figure title.
    ax : sequence of matplotlib Axes, optional
        Where to draw (two Axes: age density and stretch); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not sim.snapshots:
        raise ValueError("the simulation has no snapshots (give snapshot_times)")
    fig, axes = figure_axes(ax, 1, 2, what="plot_snapshots", width=6.0, height=2.6,
                            sharex=True)
    ax0, ax1 = axes[:, 0]
    for i, sn in enumerate(sim.snapshots):
        keep = sn.bonds > 0
        label = rf"$\hat t$ = {sn.t_hat:g}"
        ax0.semilogy(sn.a_hat[keep], sn.density[keep], "-", color=f"C{i % 10}", lw=1.2,
                     label=label)
        ax1.plot(sn.a_hat, sn.stretch, "-", color=f"C{i % 10}", lw=1.2)
    t_wsw = sim.params.t_wsw
    if np.isfinite(t_wsw):
        for ax in (ax0, ax1):
            ax.axvline(t_wsw, color="0.5", ls=":", lw=1.0)
    ax0.set_ylabel(r"age density $\hat n(\hat a)$")
    ax0.legend(frameon=False, fontsize="small")
    ax1.set_ylabel(r"stretch $\Delta\hat L$")
    ax1.set_xlabel(r"bond age $\hat a = a/\tau_w$")
    for ax in (ax0, ax1):
        ax.grid(True, alpha=0.25)
    fig.suptitle(title or r"bond age distributions (t$_{wsw}$ dotted)")
    return fig


def plot_hold_slide(series, *, title: str | None = None, ax=None):
    """Static friction against hold time: the re-slide peak, and the peak
    minus the steady stress, on a logarithmic time axis.

    Parameters
    ----------
    series : softbond.HoldSlideSeries
        From :func:`softbond.slide_hold_slide`.
    title : str, optional
        Figure title.
    ax : sequence of matplotlib Axes, optional
        Where to draw (two Axes: peak and peak minus steady); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = figure_axes(ax, 2, what="plot_hold_slide")
    ax0, ax1 = axes[0]
    th = np.asarray(series.hold_t_hat)
    ax0.semilogx(th, series.peak_sigma_hat, "ko-", lw=1.4, label="peak on re-sliding")
    ax0.semilogx(th, series.hold_end_sigma_hat, "C0s--", lw=1.0, label="end of hold")
    ax0.axhline(series.steady_sigma_hat, color="C3", ls=":", lw=1.2,
                label=rf"steady $\hat\sigma_0$ = {series.steady_sigma_hat:.4g}")
    ax0.set_xlabel(r"hold time $\hat t_h = t_h/\tau_w$")
    ax0.set_ylabel(r"stress $\hat\sigma$")
    ax0.legend(frameon=False, fontsize="small")
    ax1.semilogx(th, series.peak_minus_steady, "ko-", lw=1.4)
    ax1.set_xlabel(r"hold time $\hat t_h$")
    ax1.set_ylabel(r"peak $-$ steady, $\Delta\hat\sigma$")
    for ax in (ax0, ax1):
        ax.grid(True, which="both", alpha=0.25)
    fig.suptitle(title or rf"slide-hold-slide at $\hat V$ = {series.V_hat:g}, "
                          rf"$\kappa$ = {series.kappa:g}")
    return fig
