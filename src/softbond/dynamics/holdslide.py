"""Slide-hold-slide: static friction against waiting time."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real_array
from .._results import BoolArray, FloatArray, TableResult
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..steady import steady_state
from ._args import _check_params, _positive, check_kappa
from .integrator import DEFAULT_DT
from .results import Simulation
from .segments import hold, slide
from .solver import simulate


@dataclass(frozen=True)
class HoldSlideSeries(TableResult):
    """Peak friction on re-sliding after holds of different lengths.

    Attributes
    ----------
    hold_t_hat : ndarray
        Hold durations, τ_w.
    peak_sigma_hat : ndarray
        Highest stress while re-sliding (the static friction), dimensionless.
    peak_minus_steady : ndarray
        peak_sigma_hat - σ̂0(V̂), dimensionless (the overshoot).
    peak_delay_t_hat : ndarray
        Time from the start of the re-slide to the peak, τ_w.
    hold_end_sigma_hat : ndarray
        Stress at the end of the hold (relaxed), dimensionless.
    hold_end_strong_bonds : ndarray
        N_s/N0 at the end of the hold.
    interior_peak : ndarray of bool
        True when the peak lies inside the re-slide leg (an overshoot), False
        when the stress was still rising at its end.
    V_hat : float
        Sliding velocity before and after the holds.
    steady_sigma_hat : float
        σ̂0(V̂), closed form (Eq 42).
    kappa : float
    params : StrongBondParams
    runs : tuple of Simulation
        The simulations, when kept.
    """

    hold_t_hat: FloatArray
    peak_sigma_hat: FloatArray
    peak_minus_steady: FloatArray
    peak_delay_t_hat: FloatArray
    hold_end_sigma_hat: FloatArray
    hold_end_strong_bonds: FloatArray
    interior_peak: BoolArray
    V_hat: float
    steady_sigma_hat: float
    kappa: float
    params: StrongBondParams
    runs: tuple[Simulation, ...] = ()

    _plot_function = "plot_hold_slide"

    def _repr_title(self) -> str:
        return (f"slide-hold-slide at V_hat = {self.V_hat:.6g}, {self.hold_t_hat.size} "
                f"hold(s), kappa = {self.kappa:.6g}")

    @property
    def hold_t_relax(self) -> NDArray[np.float64]:
        """Hold durations in the relaxation scale κ t̂."""
        return self.kappa * self.hold_t_hat

    def columns(self) -> dict[str, NDArray[Any]]:
        return {"hold_t_hat": self.hold_t_hat, "hold_t_relax": self.hold_t_relax,
                "peak_sigma_hat": self.peak_sigma_hat,
                "peak_minus_steady": self.peak_minus_steady,
                "peak_delay_t_hat": self.peak_delay_t_hat,
                "hold_end_sigma_hat": self.hold_end_sigma_hat,
                "hold_end_strong_bonds": self.hold_end_strong_bonds,
                "interior_peak": self.interior_peak.astype(np.int64)}

    def metadata(self) -> dict[str, Any]:
        return {"V_hat": self.V_hat, "steady_sigma_hat": self.steady_sigma_hat,
                "kappa": self.kappa, "params": self.params.to_dict()}


def default_reslide_duration(sigma0_hat: float, V_hat: float, kappa: float) -> float:
    """The re-slide's default length, τ_w: ``max(20, 3 σ̂0/(κ V̂))``, long
    enough for the block to load to the steady stress σ̂0 (at the loading
    rate κ V̂) three times over, and at least 20 τ_w (dimensionless; inf when
    κ V̂ rounds to 0). The one home of this default (the protocol reader,
    the CLI's cost estimate and the sweep's use it)."""
    rate = kappa * V_hat
    return max(20.0, 3.0 * sigma0_hat / rate) if rate > 0 else float("inf")


def slide_hold_slide(V_hat: float, hold_times: ArrayLike,
                     params: StrongBondParams | None = None, *, kappa: float,
                     reslide_duration: float | None = None, dt: float = DEFAULT_DT,
                     keep_runs: bool = False,
                     callback: Callable[[float, float], None] | None = None,
                     progress: bool = False, **solver_options: Any) -> HoldSlideSeries:
    """Static friction against waiting time: slide, hold, re-slide.

    For each hold time t_h: steady sliding at V̂ (the initial state), a hold
    of t_h τ_w (the puller stopped, the block relaxing while bonds age and
    turn strong), then re-sliding at V̂; the peak stress of the re-slide is
    the static friction after waiting t_h.

    Parameters
    ----------
    V_hat : float
        Sliding velocity, dimensionless, > 0.
    hold_times : array_like
        Hold durations, τ_w, > 0.
    params : StrongBondParams, optional
    kappa : float
        κ = K_b/(M N0), dimensionless, > 0.
    reslide_duration : float, optional
        Length of the re-slide, τ_w. Default: long enough for the puller to
        travel three times the steady spring stretch σ̂0/κ, and at least
        20 τ_w.
    dt : float
        Resolution (see :func:`simulate`).
    keep_runs : bool
        Keep every :class:`Simulation` in ``runs``.
    callback : callable, optional
        ``callback(done, total)`` with the summed simulated time.
    progress : bool
        Show a progress bar (summed simulated time, τ_w) on stderr.
    **solver_options
        Passed to :func:`simulate`.

    Returns
    -------
    HoldSlideSeries
    """
    if progress:
        from .._progress import progress_callback

        with progress_callback(None, unit="tau_w", desc="slide-hold-slide",
                               chain=callback) as cb:
            return slide_hold_slide(V_hat, hold_times, params, kappa=kappa,
                                    reslide_duration=reslide_duration, dt=dt,
                                    keep_runs=keep_runs, callback=cb, **solver_options)
    p = _check_params(params)
    V = _positive(V_hat, "V_hat (sliding velocity)")
    kappa = check_kappa(kappa)
    holds = np.atleast_1d(as_real_array(hold_times, "hold_times", "durations in tau_w",
                                        positive=True, finite=True))
    if holds.ndim != 1 or holds.size == 0:
        raise ParameterError("hold_times must be a non-empty list of finite durations > 0 "
                             "(tau_w)")
    sigma0 = float(steady_state(V, p).sigma_hat)
    if reslide_duration is None:
        reslide_duration = default_reslide_duration(sigma0, V, kappa)
    reslide_duration = _positive(reslide_duration, "reslide_duration (tau_w)")
    total = float(np.sum(holds) + holds.size * reslide_duration)
    done = 0.0
    out = {k: np.empty(holds.size) for k in ("peak", "delay", "hs", "hn")}
    interior = np.zeros(holds.size, dtype=bool)
    runs = []
    for i, th in enumerate(holds):
        cb = None
        if callback is not None:
            def cb(t, _tot, base=done):
                callback(base + t, total)
        sim = simulate([hold(th), slide(V, reslide_duration)], p, kappa=kappa,
                       initial="steady", initial_V_hat=V, dt=dt, callback=cb,
                       **solver_options)
        done += th + reslide_duration
        s_hold = sim.segment_slice(0)
        s_re = sim.segment_slice(1)
        sig = sim.sigma_hat[s_re]
        j = int(np.argmax(sig))
        out["peak"][i] = sig[j]
        out["delay"][i] = sim.t_hat[s_re][j] - th
        out["hs"][i] = sim.sigma_hat[s_hold][-1]
        out["hn"][i] = sim.strong_bonds[s_hold][-1]
        interior[i] = j < sig.size - 1 and sig[j] > sig[-1] * (1 + 1e-9)
        if keep_runs:
            runs.append(sim)
    return HoldSlideSeries(
        hold_t_hat=holds, peak_sigma_hat=out["peak"], peak_minus_steady=out["peak"] - sigma0,
        peak_delay_t_hat=out["delay"], hold_end_sigma_hat=out["hs"],
        hold_end_strong_bonds=out["hn"], interior_peak=interior, V_hat=V,
        steady_sigma_hat=sigma0, kappa=kappa, params=p, runs=tuple(runs))
