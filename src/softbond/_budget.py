"""What a time-dependent run will cost, and what its solver settings cost in accuracy.

Two guards used before long work (by :func:`softbond.simulate` and the
``softbond simulate`` command):

* :func:`check_solver_accuracy`: solver settings far from the defaults
  that cannot give the documented accuracy (the cohort solver's error is
  O(dt²), about 2e-5 relative at the default ``dt = 0.01``; MODEL.md and
  :mod:`softbond.dynamics`) warn with the estimated error, or are refused
  where the estimate no longer holds.
* :func:`protocol_seconds` / :func:`series_seconds`: an estimate of the
  wall time of a protocol or a slide-hold-slide series, from the number of
  age cells the solver creates (one per sub-cell of width
  δ = 0.6 dt / max(1, u_w, u_s τ_ws, |V̂|), so their number is the simulated
  time over δ) at about a microsecond each (0.3-10 µs measured on a shared
  2-core machine, ``examples/`` protocols and long holds). It is an order
  of magnitude, meant to stop 1e12 τ_w holds and κ = 1e-12 protocols
  before they start, not to schedule work. :func:`limit_callback` then
  holds the run itself to the limit: a run the estimate misjudged stops
  there with a message.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence

from .errors import ParameterError, SoftbondWarning

__all__ = [
    "SECONDS_PER_CELL",
    "check_budget",
    "check_solver_accuracy",
    "format_seconds",
    "limit_callback",
    "protocol_seconds",
    "series_seconds",
]

#: wall time per age cell created, seconds (typical; see the module notes)
SECONDS_PER_CELL = 1e-6
#: the birth-cell width constant of the cohort solver (dynamics._AGE_CELL)
_AGE_CELL = 0.6
#: relative error at the default resolution, and that resolution
_ERR_AT_DEFAULT, _DEFAULT_DT = 2e-5, 0.01
#: dt above which the error (> 1 %) is warned about, and above which it is refused
DT_WARN, DT_MAX = 0.25, 1.0


def _rate(params, V_hat: float) -> float:
    return max(1.0, params.u_w, params.u_s * params.tau_ws, abs(V_hat))


def protocol_seconds(durations_and_velocities: Sequence[tuple[float, float]], params,
                     dt: float) -> float:
    """Estimated wall time (s) of legs given as (duration τ_w, puller V̂)."""
    cells = sum(d * _rate(params, v) for d, v in durations_and_velocities) / (_AGE_CELL * dt)
    return cells * SECONDS_PER_CELL


def series_seconds(V_hat: float, hold_times: Sequence[float], reslide_duration: float,
                   params, dt: float) -> float:
    """Estimated wall time (s) of a slide-hold-slide series (one run per hold)."""
    legs = [(h, 0.0) for h in hold_times] + [(reslide_duration, V_hat)] * len(hold_times)
    return protocol_seconds(legs, params, dt)


def format_seconds(s: float) -> str:
    """'40 s', '12 min', '3.1 h', '2.4e+05 years'."""
    if not math.isfinite(s):
        return "forever (the estimate overflows)"
    if s < 90:
        return f"{s:.2g} s"
    if s < 5400:
        return f"{s / 60:.2g} min"
    if s < 86400 * 3:
        return f"{s / 3600:.2g} h"
    if s < 86400 * 365 * 3:
        return f"{s / 86400:.2g} days"
    return f"{s / (86400 * 365.25):.2g} years"


def check_budget(seconds: float, limit: float, what: str, option: str) -> None:
    """ParameterError if the estimate *seconds* exceeds *limit* seconds."""
    if not seconds <= limit:
        raise ParameterError(
            f"{what} would take about {format_seconds(seconds)} (estimated from the number of "
            f"age cells the solver creates), more than the limit of {format_seconds(limit)}; "
            f"shorten it, or allow it with {option}")


def limit_callback(limit: float, estimate: float, what: str, option: str,
                   chain: Callable[[float, float], None] | None = None):
    """A solver callback that stops a run whose wall time passes *limit* seconds.

    The estimate above is an order of magnitude; this enforces the limit on
    the run itself (a ParameterError naming the time taken, the estimate and
    the option that allows more), so that no run goes on for long past it.
    *chain* (a progress bar) is called first.
    """
    t0 = time.monotonic()

    def callback(t_hat: float, t_end: float) -> None:
        if chain is not None:
            chain(t_hat, t_end)
        elapsed = time.monotonic() - t0
        if elapsed > limit:
            raise ParameterError(
                f"{what} has run for {format_seconds(elapsed)} (to t_hat = {t_hat:.6g} of "
                f"{t_end:.6g}), past the limit of {format_seconds(limit)} (its estimate was "
                f"{format_seconds(estimate)}); nothing was written; allow it with {option}")

    return callback


def check_solver_accuracy(dt: float, min_step: float, prune_tol: float) -> None:
    """Warn about (or refuse) solver settings that cannot give the documented accuracy.

    Measured on a slide at V̂ = 1 then a hold (base set, κ = 0.1; against
    dt = 0.0025): the error is about 2e-5·(dt/0.01)² relative (2.3e-3 at
    dt = 0.1, 1.2e-2 at 0.25, 3e-2 at 1, 31 % at 1e6). ``min_step`` up to
    dt changes nothing; above it the step control cannot shorten the steps
    where it must (3.5 % at 100 dt, 87 % at 1e4 dt). ``prune_tol`` drops
    cohorts below it (0.55 % at 1e-6, 96 % at 1e-3). Warned: dt > 0.25,
    min_step > dt, prune_tol > 1e-9; refused: dt > 1, min_step > 100 dt,
    prune_tol > 1e-4.
    """
    if dt > DT_MAX:
        raise ParameterError(
            f"dt = {dt:g} is beyond the solver's range: the error grows as dt² (2e-5 relative "
            f"at dt = 0.01, 3e-2 at dt = 1, 31% measured at dt = 1e6); use dt <= {DT_MAX:g} "
            f"(default {_DEFAULT_DT:g})")
    if dt > DT_WARN:
        err = _ERR_AT_DEFAULT * (dt / _DEFAULT_DT) ** 2  # (dt <= DT_MAX: no overflow)
        warnings.warn(f"dt = {dt:g} is coarse: the solver's error grows as dt², about "
                      f"{min(err, 0.03):.1%} relative here (2e-5 at the default dt = 0.01)",
                      SoftbondWarning, stacklevel=3)
    if min_step > 100 * dt:
        raise ParameterError(
            f"min_step = {min_step:g} is more than 100 dt (dt = {dt:g}): the step control "
            "cannot shorten the steps where it must (errors of 3.5% at min_step = 100 dt and "
            "87% at 1e4 dt measured); use min_step <= dt (default 1e-13)")
    if min_step > dt:
        warnings.warn(f"min_step = {min_step:g} is above dt = {dt:g}: the step control cannot "
                      "shorten the steps where it must, so the O(dt²) accuracy is lost (3.5% "
                      "error measured at min_step = 100 dt; default 1e-13)",
                      SoftbondWarning, stacklevel=3)
    if prune_tol > 1e-4:
        raise ParameterError(f"prune_tol = {prune_tol:g} drops cohorts that hold a visible "
                             "share of the bonds (96% error in the stress measured at 1e-3); "
                             "use prune_tol <= 1e-9 (default 1e-17)")
    if prune_tol > 1e-9:
        warnings.warn(f"prune_tol = {prune_tol:g} drops cohorts that still hold up to that "
                      "fraction of N0 each (counted as ruptured): 0.55% error in the stress "
                      "measured at 1e-6 (default 1e-17)", SoftbondWarning, stacklevel=3)
