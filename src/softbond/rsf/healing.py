"""Healing: slide-hold-slide peaks against log t_hold across κ, and the
stiffness below which the full model shows no peak at all."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real, as_real_array
from .._results import BoolArray, FloatArray, TableResult
from ..dynamics import DEFAULT_DT, HoldSlideSeries, slide_hold_slide
from ..dynamics._args import KAPPA_MAX, _check_params, check_kappa
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from .result import check_system

#: Default holds, τ_w (10 to 1000, as the independent check).
DEFAULT_HOLDS = (10.0, 30.0, 100.0, 300.0, 1000.0)


@dataclass(frozen=True)
class HealingResult(TableResult):
    """Static-friction peaks after holds, across block stiffnesses (frozen).

    Attributes
    ----------
    V_hat : float
        Sliding velocity before and after each hold, dimensionless.
    kappas : ndarray
        Stiffnesses κ = K_b/(M N0) run, dimensionless (increasing).
    hold_t_hat : ndarray
        Hold durations, τ_w (increasing).
    peak_minus_steady : ndarray, shape (kappas, holds)
        Δσ̂_peak = peak stress of the re-slide - σ̂0(V̂), dimensionless.
    interior_peak : ndarray of bool, shape (kappas, holds)
        True where the re-slide has a peak (a maximum before its end).
    healing_rate : ndarray
        dΔσ̂_peak/dlog10 t_hold per κ, the least-squares slope over the holds
        with a peak, dimensionless per decade; NaN where fewer than two
        holds give a peak (no healing to measure).
    threshold_kappa : float or None
        The κ below which no hold gives a peak (bisection, to *threshold_rtol*);
        None if not searched.
    threshold_bracket : tuple of float or None
        (largest κ found without a peak, smallest κ with one).
    series : tuple of HoldSlideSeries
        The runs, one per κ.
    params : StrongBondParams
    system : PhysicalSystem or None
        For SI columns (Pa, s).
    """

    V_hat: float
    kappas: FloatArray
    hold_t_hat: FloatArray
    peak_minus_steady: FloatArray
    interior_peak: BoolArray
    healing_rate: FloatArray
    threshold_kappa: float | None
    threshold_bracket: tuple[float, float] | None
    series: tuple[HoldSlideSeries, ...]
    params: StrongBondParams
    system: Any = None

    _plot_function = "plot_healing"

    def _repr_title(self) -> str:
        th = ("not searched" if self.threshold_kappa is None
              else f"no peak below kappa = {self.threshold_kappa:.4g}")
        return f"healing at V_hat = {self.V_hat:.6g}, {self.kappas.size} kappa(s); {th}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        items: list[tuple[str, Any]] = [("hold_t_hat", self.hold_t_hat)]
        for k, rate, pk in zip(self.kappas, self.healing_rate, self.interior_peak,
                               strict=True):
            items.append((f"kappa {k:.4g}", f"rate {rate:.4g} per decade, peaks at "
                                            f"{int(pk.sum())}/{pk.size} holds"))
        return items

    @property
    def local_healing_rate(self) -> NDArray[np.float64]:
        """dΔσ̂_peak/dlog10 t_hold from each hold to the next, shape (kappas,
        holds - 1), dimensionless per decade: the bond model's healing is not
        log-linear, it saturates once the population has reached its rest
        state (some 10-100 τ_w for the base set). Holds without a peak count
        with their Δσ̂ (≤ 0) as measured."""
        lt = np.log10(self.hold_t_hat)
        return np.diff(self.peak_minus_steady, axis=1) / np.diff(lt)

    def columns(self) -> dict[str, NDArray[Any]]:
        nk, nh = self.peak_minus_steady.shape
        local = np.full((nk, nh), np.nan)  # from this hold to the next; NaN at the last
        if nh > 1:
            local[:, :-1] = self.local_healing_rate
        cols = {"kappa": np.repeat(self.kappas, nh), "hold_t_hat": np.tile(self.hold_t_hat, nk),
                "peak_minus_steady": self.peak_minus_steady.ravel(),
                "interior_peak": self.interior_peak.ravel().astype(np.int64),
                "healing_rate": np.repeat(self.healing_rate, nh),
                "local_healing_rate": local.ravel()}
        if self.system is not None:
            s = self.system
            # tau_w from the molecular values, else tau_w = kappa t* at each run's kappa
            tau_w = s.tau_w if s.tau_w is not None else cols["kappa"] * s.t_star
            cols["hold_s"] = cols["hold_t_hat"] * tau_w
            cols["peak_minus_steady_Pa"] = cols["peak_minus_steady"] * s.sigma_star
            cols["healing_rate_Pa_per_decade"] = cols["healing_rate"] * s.sigma_star
        return cols

    def metadata(self) -> dict[str, Any]:
        d = {"V_hat": self.V_hat, "params": self.params.to_dict(),
             "threshold_kappa": self.threshold_kappa,
             "threshold_bracket": self.threshold_bracket,
             "note": "healing_rate is NaN where fewer than two holds give a peak; "
                     "local_healing_rate (to the next hold) is NaN at the last hold"}
        if self.system is not None:
            d["system"] = self.system.to_dict()
        return d


def healing_rate(hold_t_hat: ArrayLike, peak_minus_steady: ArrayLike,
                 interior_peak: ArrayLike) -> float:
    """Least-squares slope dΔσ̂_peak/dlog10 t_hold over the holds with a peak,
    dimensionless per decade; NaN with fewer than two such holds."""
    t = np.asarray(hold_t_hat, float)
    y = np.asarray(peak_minus_steady, float)
    m = np.asarray(interior_peak, bool)
    if m.sum() < 2 or np.unique(t[m]).size < 2:
        return math.nan
    return float(np.polyfit(np.log10(t[m]), y[m], 1)[0])


def _has_peak(p, V, holds, kappa, dt, opts) -> tuple[bool, HoldSlideSeries]:
    s = slide_hold_slide(V, holds, p, kappa=kappa, dt=dt, **opts)
    return bool(np.any(s.interior_peak)), s


def peak_threshold(params: StrongBondParams | None, V_hat: float, hold_times: ArrayLike, *,
                   bracket: tuple[float, float] | None = None, rtol: float = 0.02,
                   dt: float = DEFAULT_DT, check_bracket: bool = True,
                   **solver_options: Any) -> tuple[float, float]:
    """The bracket (κ_no_peak, κ_peak) of the stiffness below which no hold of
    *hold_times* gives a re-slide peak, to hi/lo ≤ 1 + *rtol*.

    Parameters
    ----------
    params : StrongBondParams or None
    V_hat : float
        Sliding velocity, dimensionless.
    hold_times : array_like
        Holds, τ_w.
    bracket : (float, float), optional
        Starting (κ without a peak, κ with one); default found by factors of
        10 from κ = 1e-2.
    rtol : float
        Relative width at which the bisection (in ln κ) stops.
    check_bracket : bool
        Run both ends of a given *bracket* to confirm it (False: trusted).

    Raises
    ------
    ParameterError
        If no bracket exists within 1e-8 ≤ κ ≤ KAPPA_MAX, or the given one
        does not bracket.
    """
    p = _check_params(params)
    rtol = as_real(rtol, "rtol", "relative width of the threshold bracket", positive=True)
    if bracket is None:
        lo = hi = 1e-2
        while _has_peak(p, V_hat, hold_times, lo, dt, solver_options)[0]:
            hi, lo = lo, lo / 10.0
            if lo < 1e-8:
                raise ParameterError(f"peaks at every kappa down to 1e-8 (V_hat = {V_hat:g})")
        while not _has_peak(p, V_hat, hold_times, hi, dt, solver_options)[0]:
            lo, hi = hi, hi * 10.0
            if hi > KAPPA_MAX:
                raise ParameterError(f"no re-slide peak at any kappa up to {KAPPA_MAX:g} "
                                     f"(V_hat = {V_hat:g})")
    else:
        lo, hi = (check_kappa(k) for k in bracket)
        if not lo < hi or (check_bracket and (
                _has_peak(p, V_hat, hold_times, lo, dt, solver_options)[0] or
                not _has_peak(p, V_hat, hold_times, hi, dt, solver_options)[0])):
            raise ParameterError(f"bracket {bracket!r}: needs kappa_lo < kappa_hi with no peak "
                                 "at kappa_lo and a peak at kappa_hi")
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        if _has_peak(p, V_hat, hold_times, mid, dt, solver_options)[0]:
            hi = mid
        else:
            lo = mid
    return lo, hi


def healing(params: StrongBondParams | None, V_hat: float, kappas: Sequence[float], *,
            hold_times: ArrayLike = DEFAULT_HOLDS, threshold: bool = True,
            threshold_rtol: float = 0.02, dt: float = DEFAULT_DT, system: Any = None,
            callback: Callable[[int, int], None] | None = None,
            **solver_options: Any) -> HealingResult:
    """Slide-hold-slide healing of the full model across block stiffnesses.

    For each κ, :func:`softbond.slide_hold_slide` at V̂ with the holds; the
    peak overshoot Δσ̂_peak = σ̂_peak - σ̂0(V̂) against log10 t_hold gives the
    healing rate (the RSF community's β). With *threshold*, the κ below which
    the re-slide shows no peak at any hold is bracketed by bisection.

    Parameters
    ----------
    params : StrongBondParams or None
    V_hat : float
        Sliding velocity, dimensionless, > 0.
    kappas : sequence of float
        Stiffnesses κ = K_b/(M N0), dimensionless, > 0.
    hold_times : array_like
        Hold durations, τ_w, > 0.
    threshold : bool
        Search the no-peak threshold κ (a few more runs per halving).
    threshold_rtol : float
        Its relative precision.
    dt : float
        Resolution of the cohort solver.
    system : PhysicalSystem, optional
        For SI columns (hold in s with τ_w from the system or κ t*, stresses in Pa).
    callback : callable, optional
        ``callback(done, total)`` after each κ.
    **solver_options
        Passed to :func:`softbond.slide_hold_slide`.

    Returns
    -------
    HealingResult
    """
    p = _check_params(params)
    V = as_real(V_hat, "V_hat", "sliding velocity", positive=True, finite=True)
    system = check_system(system)
    ks = np.atleast_1d(as_real_array(kappas, "kappas", "block stiffnesses K_b/(M N0)",
                                     positive=True, finite=True))
    if ks.ndim != 1 or ks.size == 0:
        raise ParameterError("kappas must be a non-empty list of stiffnesses > 0")
    for k in ks:
        check_kappa(k)
    ks = np.unique(ks)
    holds = np.unique(np.atleast_1d(as_real_array(hold_times, "hold_times",
                                                  "durations in tau_w", positive=True,
                                                  finite=True)))
    series = []
    for i, k in enumerate(ks):
        series.append(slide_hold_slide(V, holds, p, kappa=float(k), dt=dt, **solver_options))
        if callback is not None:
            callback(i + 1, ks.size)
    peaks = np.array([s.peak_minus_steady for s in series])
    inside = np.array([s.interior_peak for s in series])
    rates = np.array([healing_rate(holds, pk, m) for pk, m in zip(peaks, inside, strict=True)])
    bracket = None
    if threshold:
        with_peak = ks[inside.any(axis=1)]
        without = ks[~inside.any(axis=1)]
        start = None
        if with_peak.size and without.size and without.max() < with_peak.min():
            start = (float(without.max()), float(with_peak.min()))
        bracket = peak_threshold(p, V, holds, bracket=start, rtol=threshold_rtol, dt=dt,
                                 check_bracket=False, **solver_options)
    for a in (ks, holds, peaks, inside, rates):
        a.setflags(write=False)
    return HealingResult(
        V_hat=V, kappas=ks, hold_t_hat=holds, peak_minus_steady=peaks, interior_peak=inside,
        healing_rate=rates,
        threshold_kappa=None if bracket is None else math.sqrt(bracket[0] * bracket[1]),
        threshold_bracket=bracket, series=tuple(series), params=p, system=system)
