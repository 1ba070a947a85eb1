"""The result of a quasi-steady relaxation: :class:`RelaxationResult`."""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real, as_real_array
from .._results import FloatArray, IntArray, TableResult
from ..errors import ParameterError, SoftbondWarning, SolverError
from ..inputs.params import StrongBondParams
from . import _path as _pk
from .events import COMPLETED, RUNAWAY, FoldJump
from .exact import _continue, _invert, _Path, _t_of_x, _tail_amplitude, _time_at_stress
from .laws import FrictionLaw


@dataclass(frozen=True)
class RelaxationResult(TableResult):
    """Quasi-steady relaxation σ̂c(t̂) after the puller stops (Eqs 43-45).

    Attributes
    ----------
    t_hat : ndarray
        Time since the stop, t/t*, dimensionless (t* = σ*/(K_b V*)).
    sigma_hat : ndarray
        Stress σ̂c = σ_c/σ*, dimensionless.
    V_hat : ndarray
        Creep velocity V̂c = V_c/V*, dimensionless.
    bonds : ndarray
        Total bond fraction N/N0 along the relaxation, dimensionless.
    strong_bonds : ndarray
        Strong bond fraction N_s/N0, dimensionless.
    V0_hat : float
        Pulling velocity before the stop, dimensionless.
    sigma0_hat : float
        Steady stress before the stop, σ̂0(V̂0), dimensionless.
    branch : ndarray of int
        Branch of the steady law each row is on: 0 before the first jump, k
        after the k-th. At a jump the default grid has two rows at the jump
        time, the first on the old branch (V̂_b), the second on the new (V̂_c).
    event : str
        How it ended: ``"completed"`` (reached t_end, through any folds),
        ``"runaway"`` (V̂0 on a velocity-weakening branch, F'(V̂0) <= 0:
        the interface slips) or, with ``at_fold="stop"`` only,
        ``"impasse"`` (F' reaches 0 on the way down at ``event_t_hat``,
        ``event_V_hat``).
    jumps : tuple of FoldJump
        The jumps of V̂c at folds of the steady law up to t_end, in time
        order (empty when none).
    event_t_hat, event_V_hat : float
        Time and velocity where it ended (t_end and V̂c(t_end) when
        completed), dimensionless.
    message : str
        A sentence saying how it ended.
    decay_constant : float
        c = lim σ̂0/V̂ (V̂ → 0): the late-time decay σ̂c ≈ C e^{-t̂/c},
        dimensionless.
    tail_amplitude : float
        C of that tail, dimensionless.
    """

    t_hat: FloatArray
    sigma_hat: FloatArray
    V_hat: FloatArray
    branch: IntArray
    V0_hat: float
    sigma0_hat: float
    event: str
    event_t_hat: float
    event_V_hat: float
    message: str
    decay_constant: float
    jumps: tuple[FoldJump, ...]
    law: FrictionLaw = field(repr=False, compare=False)
    _path: _Path = field(repr=False, compare=False)
    at_fold: str = "jump"

    _plot_function = "plot_relaxation"

    def _repr_title(self) -> str:
        return f"quasi-steady relaxation from V0_hat = {self.V0_hat:.6g}, {self.event}"

    @functools.cached_property
    def _state(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.law.state(self.V_hat)

    @property
    def bonds(self) -> NDArray[np.float64]:
        """Total bond fraction N/N0 on the grid (computed on first use)."""
        return self._state[0]

    @property
    def strong_bonds(self) -> NDArray[np.float64]:
        """Strong bond fraction N_s/N0 on the grid (computed on first use)."""
        return self._state[1]

    @functools.cached_property
    def _continuation(self) -> tuple[_Path, float]:
        """(the path continued past t_end down to V̂ = 1e-300, where σ̂0 = cV̂ to
        rounding, through any later folds; the time it is valid to): what
        :meth:`sigma_at`, :meth:`time_to_fraction` and :attr:`tail_amplitude`
        use past the last panel. The valid time is inf, or with at_fold="stop"
        that of a fold met after t_end (an impasse there)."""
        p = self._path
        if self.event != COMPLETED or p.lo[-1] <= _pk.U_FLOOR:
            return p, math.inf
        try:
            q, _, event, x_ev = _continue(p, self.law, math.inf, self.at_fold)
        except SolverError as exc:
            warnings.warn(f"the relaxation's panels could not be continued past t_hat = "
                          f"{float(p.t_lo[-1]):.6g} ({exc}); past there sigma_at, V_at, "
                          "time_to_fraction and tail_amplitude use the exponential tail "
                          "sigma_hat ~ e^(-t_hat/c) from the last panel", SoftbondWarning,
                          stacklevel=3)
            return p, math.inf
        if event is None:
            return q, math.inf
        return q, float(_t_of_x(q, np.array([len(q.hi) - 1]), np.array([x_ev]))[0])

    @functools.cached_property
    def tail_amplitude(self) -> float:
        """C in the late-time tail σ̂c ≈ C e^{-t̂/c}, dimensionless (on the last
        branch, after any folds past t_end)."""
        p, valid = self._continuation
        if valid < math.inf:  # an impasse past t_end: the branch up to t_end
            p = self._path
        last = int(np.flatnonzero(p.branch == p.branch[-1])[0])  # first panel, last branch
        if last == 0:
            w_s, g_s = math.log(self.V0_hat), self.sigma0_hat / self.V0_hat
        else:
            w_s, g_s = float(p.hi[last]), float(np.sum(p.coef[last]))  # g at x = 1
        return _tail_amplitude(self.law, w_s, g_s, self.decay_constant, float(p.t_hi[last]))

    def _path_to(self, t_max: float) -> _Path:
        """The path that covers t̂ up to *t_max* (the continuation past the last panel)."""
        p = self._path
        if t_max < p.t_lo[-1] or self.event != COMPLETED:
            return p
        q, valid = self._continuation
        if t_max > valid:
            raise ParameterError(
                f"t_hat = {t_max:g} is past a fold of the steady law at t_hat = {valid:.10g}, "
                f"after t_end = {self.event_t_hat:g}, where the relaxation stops "
                "(at_fold='stop'; relax with at_fold='jump' to continue on the slow branch)")
        return q

    @property
    def params(self) -> StrongBondParams | None:
        """The bond-model parameters (None for a custom friction law)."""
        return getattr(self.law, "params", None)

    @property
    def ended_early(self) -> bool:
        """True for a runaway or an impasse."""
        return self.event != COMPLETED

    def _eval(self, t_hat: ArrayLike):
        t = as_real_array(t_hat, "t_hat", "time since the stop / t*", lo=0.0, finite=True)
        tt = np.atleast_1d(t).ravel()
        if self.event != COMPLETED and np.any(tt > self.event_t_hat):
            raise ParameterError(
                f"t_hat = {float(tt.max()):g} is past the end of the quasi-steady solution "
                f"({self.event} at t_hat = {self.event_t_hat:.10g})"
            )
        if self.event == RUNAWAY:
            v, s = np.full_like(tt, self.V0_hat), np.full_like(tt, self.sigma0_hat)
        else:
            v, s = _invert(self._path_to(float(tt.max(initial=0.0))), self.decay_constant, tt)
        if t.ndim == 0:
            return float(v[0]), float(s[0])
        return v.reshape(t.shape), s.reshape(t.shape)

    def V_at(self, t_hat: ArrayLike):
        """Creep velocity V̂c at times *t_hat* (dimensionless), to full accuracy."""
        return self._eval(t_hat)[0]

    def sigma_at(self, t_hat: ArrayLike):
        """Stress σ̂c at times *t_hat* (dimensionless), to full accuracy.

        t̂(V̂) is inverted by Newton's method on the spectrally accurate
        panel holding each time (no table interpolation); past t_end the
        panels are continued (through any later folds) down to V̂ = 1e-300,
        below which σ̂c = σ̂_end e^{-(t̂ - t̂_end)/c} to rounding. Times past
        a runaway or impasse raise :class:`~softbond.errors.ParameterError`.
        """
        return self._eval(t_hat)[1]

    def time_to_fraction(self, fraction: float) -> float:
        """Time t̂ at which σ̂c falls to ``fraction · σ̂0(V̂0)`` (0 < fraction < 1).

        Raises ParameterError if the solution ends (runaway, impasse) first.
        """
        fraction = as_real(fraction, "fraction", "of sigma0", lo=0.0, hi=1.0, lo_open=True,
                           hi_open=True)
        target = fraction * self.sigma0_hat
        if self.event == RUNAWAY:
            raise ParameterError("the relaxation ran away at t_hat = 0")
        p = self._path
        end, what = self.event_t_hat, self.event  # where the solution stops (not completed)
        if self.event == COMPLETED:
            end = math.inf
        t = _time_at_stress(p, target)
        if t is None and self.event == COMPLETED:  # past t_end: the continuation
            p, end = self._continuation
            what = "fold (at_fold='stop')"
            t = _time_at_stress(p, target)
        never = ParameterError(f"the stress never falls to {fraction:g} of sigma0 before the "
                               f"{what} at t_hat = {end:.6g}")
        if t is None:
            if end < math.inf:
                raise never
            # below V̂ = 1e-300 (the continuation's end) σ̂0 = cV̂ to rounding:
            # σ = σ_end e^{-(t - t_end)/c}
            sig_end = float(cheb.chebval(-1.0, p.coef[-1]) * math.exp(p.lo[-1]))
            return float(p.t_lo[-1] + self.decay_constant * math.log(sig_end / target))
        if t > end:
            raise never
        return t

    # -- tables -----------------------------------------------------------------
    def columns(self) -> dict[str, NDArray[np.float64]]:
        return {"t_hat": self.t_hat, "sigma_hat": self.sigma_hat, "V_hat": self.V_hat,
                "bonds": self.bonds, "strong_bonds": self.strong_bonds, "branch": self.branch}

    def metadata(self) -> dict[str, Any]:
        return {"V0_hat": self.V0_hat, "sigma0_hat": self.sigma0_hat, "event": self.event,
                "event_t_hat": self.event_t_hat, "event_V_hat": self.event_V_hat,
                "message": self.message, "decay_constant": self.decay_constant,
                "tail_amplitude": self.tail_amplitude, "at_fold": self.at_fold,
                "jumps": [j.to_dict() for j in self.jumps], **self.law.describe()}

    def summary(self, observation_times: tuple[float, ...] = (1.0, 5.0, 20.0),
                fractions: tuple[float, ...] = (0.5, 0.1)) -> dict[str, Any]:
        """The numbers a paper quotes: σ̂c at observation times, the times to
        fall to fractions of σ̂0, c and C; entries past an early end are None."""
        out: dict[str, Any] = {"V0_hat": self.V0_hat, "sigma0_hat": self.sigma0_hat,
                               "event": self.event, "event_t_hat": self.event_t_hat,
                               "decay_constant": self.decay_constant,
                               "tail_amplitude": self.tail_amplitude}
        observation_times = as_real_array(observation_times, "observation_times", lo=0.0,
                                          finite=True).ravel().tolist()
        fractions = as_real_array(fractions, "fractions").ravel().tolist()
        for t in observation_times:
            try:
                out[f"sigma_at_{t:g}"] = float(self.sigma_at(t))
            except ParameterError:
                out[f"sigma_at_{t:g}"] = None
        for f in fractions:
            try:
                out[f"time_to_{f:g}"] = self.time_to_fraction(f)
            except ParameterError:
                out[f"time_to_{f:g}"] = None
        return out


#: most output points of :func:`relax` (eight columns of doubles: 800 MB)
