"""Least-squares fit of the RSF spring-slider to velocity steps, with profile
intervals from :mod:`softbond.fitting.profile` (the project's one profiler).

The data carry no uncertainties (they are a model's output), so χ² is the
sum of squared stress residuals and the errors are scaled by the reduced χ²
(lmfit's ``scale_covar``): the intervals then measure how well the RSF form
pins A, B and D_c against its own misfit to the bond population.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .._results import FloatArray, ResultRepr, jsonable
from ..errors import ParameterError, SoftbondError
from ..fitting.parameters import _Space
from ..fitting.profile import profiles
from ..fitting.result import Profile
from ..fitting.uncertainty import _covariance, _jacobian
from .integrator import check_law, rsf_step
from .steps import VelocityStep

#: Fitted parameter names, in order.
NAMES = ("A", "B", "D_c")

#: Search ranges: A and |B| (dimensionless, σ̂0 is O(0.1-1)) and D_c (slip units;
#: a bond stretches O(1) before it breaks). An interval reaching one is open there.
A_RANGE = (1e-5, 10.0)
B_MAX = 10.0
D_C_RANGE = (1e-3, 1e4)

#: Integrator tolerances inside the fit (the data's own error is ~1e-5 of σ̂).
_FIT_RTOL, _FIT_ATOL = 1e-8, 1e-11


@dataclass(frozen=True)
class RSFFit(ResultRepr):
    """Rate-and-state parameters fitted to one or more velocity steps.

    Attributes
    ----------
    law : {"aging", "slip"}
        The state law.
    ratios : tuple of float
        The step factors fitted together (one for a single step).
    A, B : float
        Direct and evolution effects, dimensionless (stress in σ*).
    D_c : float
        Characteristic slip, in k_BT/(λ_w M) (the unit of x̂_b).
    intervals : dict
        name -> {1: (lo, hi), 2: (lo, hi)}: 1σ and 2σ profile-likelihood
        intervals (Δχ²/χ²_red = 1, 4), open to the search bound where the
        profile stays low; NaN when the profiles were not asked for.
    profiles : tuple of Profile
        The profiles of A, B, D_c.
    chisqr : float
        Sum of squared residuals, dimensionless (σ̂²).
    rms : float
        Root-mean-square residual, dimensionless (σ̂).
    n_points : int
    model_sigma_hat : tuple of ndarray
        The fitted RSF Δσ̂(t̂) at each step's sample times.
    success : bool
    message : str
    """

    law: str
    ratios: tuple[float, ...]
    A: float
    B: float
    D_c: float
    intervals: dict[str, dict[int, tuple[float, float]]]
    profiles: tuple[Profile, ...]
    chisqr: float
    rms: float
    n_points: int
    model_sigma_hat: tuple[FloatArray, ...]
    success: bool
    message: str

    @property
    def A_minus_B(self) -> float:
        """A - B = dσ̂_ss/d ln V of the fitted law, dimensionless."""
        return self.A - self.B

    @property
    def critical_stiffness(self) -> float:
        """RSF critical stiffness (B - A)/D_c, in κ's unit M N0 (steady
        sliding of the RSF slider is unstable below it; ≤ 0: stable at any κ)."""
        return (self.B - self.A) / self.D_c

    def _repr_title(self) -> str:
        steps = ", ".join(f"x{r:.3g}" for r in self.ratios)
        return f"{self.law}-law RSF fit of step(s) {steps}, rms {self.rms:.3g}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        out = []
        for n in NAMES:
            lo, hi = self.intervals[n][1]
            out.append((n, f"{getattr(self, n):.6g} (1σ: {lo:.4g} … {hi:.4g})"))
        return [*out, ("A - B", self.A_minus_B), ("(B - A)/D_c", self.critical_stiffness),
                ("message", self.message)]

    def to_dict(self) -> dict[str, Any]:
        return jsonable({"law": self.law, "ratios": list(self.ratios), "A": self.A,
                         "B": self.B, "D_c": self.D_c, "A_minus_B": self.A_minus_B,
                         "critical_stiffness": self.critical_stiffness,
                         "intervals": {n: {f"{k}sigma": list(v) for k, v in iv.items()}
                                       for n, iv in self.intervals.items()},
                         "chisqr": self.chisqr, "rms": self.rms, "n_points": self.n_points,
                         "success": self.success, "message": self.message})


class _StepObjective:
    """Residuals RSF - full model of the steps, as a function of internal
    coordinates (ln A, B/scale, ln D_c); what the profiler walks."""

    def __init__(self, steps: Sequence[VelocityStep], law: str, kappa: float, b_scale: float):
        self.steps, self.law, self.kappa = tuple(steps), law, kappa
        self.space = _Space(NAMES, (True, False, True), (1.0, b_scale, 1.0),
                            (A_RANGE[0], -B_MAX, D_C_RANGE[0]),
                            (A_RANGE[1], B_MAX, D_C_RANGE[1]))
        self.n = sum(s.t_hat.size for s in self.steps)
        scale = max(float(np.max(np.abs(s.delta_sigma_hat))) for s in self.steps)
        self.penalty = 1e3 * (scale + 1.0)
        self.nfev = 0

    def model(self, th: np.ndarray) -> list[np.ndarray]:
        A, B, D = self.space.to_external(th)
        return [rsf_step(s.t_hat, s.V_after, A=A, B=B, D_c=D, kappa=self.kappa,
                         V_ref=s.V_before, law=self.law, rtol=_FIT_RTOL, atol=_FIT_ATOL)[0]
                for s in self.steps]

    def __call__(self, th: np.ndarray) -> np.ndarray:
        self.nfev += 1
        try:
            m = self.model(th)
        except SoftbondError:  # a runaway or failed slider: far from the data
            return np.full(self.n, self.penalty)
        return np.concatenate([mi - s.delta_sigma_hat for mi, s in zip(m, self.steps,
                                                                       strict=True)])


def _starts(steps: Sequence[VelocityStep]) -> list[tuple[float, float, float]]:
    """Candidate (A, B, D_c): A - B from the steady law (the steps' mean secant
    slope), A and D_c on a logarithmic grid around the transient's size and the
    slip of a few bond lifetimes."""
    amb = float(np.mean([s.secant_slope for s in steps]))
    peak = max(float(np.max(np.abs(s.delta_sigma_hat))) for s in steps)
    out = []
    for a in abs(amb) + peak * np.array([0.1, 0.3, 1.0, 3.0]):
        for d in (0.1, 0.3, 1.0, 3.0, 10.0, 30.0):
            out.append((float(a), float(a - amb), d))
    return out


#: least-squares runs from the best grid candidates
_N_STARTS = 3


def fit_steps(steps: Sequence[VelocityStep], law: str, kappa: float, *,
              with_profiles: bool = True) -> RSFFit:
    """Fit A, B, D_c of one state law to the full model's steps.

    Parameters
    ----------
    steps : sequence of VelocityStep
        Steps from one starting velocity or several; fitted together.
    law : {"aging", "slip"}
    kappa : float
        The spring's stiffness (the same κ as the full model's runs).
    with_profiles : bool
        Compute the profile intervals (the costly part).
    """
    law = check_law(law)
    b_scale = max(float(np.max(np.abs(s.delta_sigma_hat))) for s in steps)
    if not b_scale > 0.0:
        longest = max(float(s.t_hat[-1] - s.t_hat[0]) for s in steps)
        raise ParameterError(
            f"the velocity steps' runs ({longest:.3g} tau_w at most) show no change of "
            "stress: too short to fit A, B and D_c; give a longer duration (or the default)")
    obj = _StepObjective(steps, law, kappa, b_scale)
    lo, hi = obj.space.internal_bounds()
    grid = [obj.space.to_internal(x0) for x0 in _starts(steps)]
    costs = [float(np.sum(obj(th0) ** 2)) for th0 in grid]
    best = None
    for j in np.argsort(costs)[:_N_STARTS]:
        f = least_squares(obj, grid[j], method="trf", x_scale="jac", max_nfev=400)
        if best is None or f.cost < best.cost:
            best = f
    th = best.x
    chisqr = float(2 * best.cost)
    dof = max(obj.n - len(NAMES), 1)
    scale = chisqr / dof if chisqr > 0 else 1.0
    if with_profiles:
        cov_int = _covariance(_jacobian(obj, th, lo, hi))[0] * scale
        profs = profiles(obj, th, lo, hi, chisqr, scale, cov_int)
    else:
        profs = ()
    A, B, D = (float(v) for v in obj.space.to_external(th))
    nan = (math.nan, math.nan)
    intervals = {n: ({1: p.intervals[1], 2: p.intervals[2]} if profs else {1: nan, 2: nan})
                 for n, p in zip(NAMES, profs or (None,) * 3, strict=True)}
    message = best.message
    ok = bool(best.success) and chisqr < obj.penalty ** 2
    if not ok:
        message = f"the fit did not converge ({best.message})"
    models = tuple(obj.model(th))
    for m in models:
        m.setflags(write=False)
    return RSFFit(law=law, ratios=tuple(s.ratio for s in steps), A=A, B=B, D_c=D,
                  intervals=intervals, profiles=profs, chisqr=chisqr,
                  rms=math.sqrt(chisqr / obj.n), n_points=obj.n, model_sigma_hat=models,
                  success=ok, message=message)
