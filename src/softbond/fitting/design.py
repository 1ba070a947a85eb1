"""Identifiability and experiment design: what a set of experiments determines.

For planned experiments (relaxation curves after stops from several V0,
steady friction curves) or measured ones (their abscissae and
uncertainties), at a guess of the parameters:

* the Fisher information F = Jᵀ W J of the weighted residuals, in the fit's
  coordinates (ln p for positive parameters), predicts the covariance F⁻¹
  of a joint fit (Cramér-Rao; exact for a linear model), hence the standard
  errors and correlations before any measurement;
* its eigen-decomposition names the combinations the data determine: an
  eigenvector v of F with eigenvalue λ is the power-law combination
  ∏ p_i^{v_i}, determined to a relative standard error 1/√λ;
* the profile likelihood of the noise-free data at the guess (the "Asimov"
  data set) shows which parameters have a flat profile;
* candidate next experiments (a relaxation from another V0, a longer record,
  a steady curve) are ranked by how much they shrink the standard error of
  the worst-determined combination.

A parameter is *undetermined* when its predicted relative standard error
exceeds :data:`UNDETERMINED` (100%: not even its order of magnitude).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._results import ResultRepr, jsonable
from ..errors import ParameterError, SoftbondError
from ..inputs.data import RelaxationData, SteadyData
from .core import fit
from .design_report import UNDETERMINED, design_report
from .model import model_stress
from .objective import _Objective
from .parameters import build_parameters
from .result import Profile
from .uncertainty import _jacobian


@dataclass(frozen=True)
class Planned(ResultRepr):
    """One planned experiment.

    Attributes
    ----------
    kind : {"relaxation", "steady"}
    x : ndarray
        Times since the stop, s (relaxation), or sliding velocities, m/s.
    V0 : float or None
        Pull velocity before the stop, m/s (relaxation).
    noise : float
        Absolute standard uncertainty of each stress, Pa.
    rel_noise : float
        Relative part of the uncertainty (dimensionless): σ_i² = noise² +
        (rel_noise σ_model)² (a mixed error model).
    """

    kind: str
    x: NDArray[np.float64]
    V0: float | None = None
    noise: float = 3.0
    rel_noise: float = 0.0

    def label(self) -> str:
        if self.kind == "steady":
            return (f"steady curve, {self.x.size} points, V = {self.x.min():.3g}-"
                    f"{self.x.max():.3g} m/s")
        return (f"relaxation from V0 = {self.V0 * 1e3:.3g} mm/s, {self.x.size} points "
                f"over {self.x.max():.3g} s")


#: the most points of one planned experiment (the design evaluates the model at each
#: point about 20 times a free parameter; 1e6 points took 11 s and 450 MB)
MAX_POINTS = 100_000


def _check_noise(noise: float, rel_noise: float) -> None:
    """Refuse an uncertainty that is not a finite number > 0 (noise, Pa) or >= 0
    (rel_noise), or so large that its square, the weight of a point, overflows."""
    if not (isinstance(noise, (int, float)) and math.isfinite(noise) and 0 < noise <= 1e150):
        raise ParameterError(f"noise: the absolute uncertainty must be > 0 and at most "
                             f"1e150 Pa (its square must be a float); got {noise!r} Pa")
    if not (isinstance(rel_noise, (int, float)) and 0 <= rel_noise <= 1e6):
        raise ParameterError(f"rel_noise: the relative uncertainty must be in [0, 1e6] "
                             f"(dimensionless); got {rel_noise!r}")


def _check_n(n: Any, what: str) -> None:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 2 <= n <= MAX_POINTS:
        raise ParameterError(f"{what}: the number of points must be an integer from 2 to "
                             f"{MAX_POINTS}; got {n!r}")


def relaxation(V0: float, t_end: float = 300.0, n: int = 300, noise: float = 3.0,
               rel_noise: float = 0.0) -> Planned:
    """A planned relaxation: *n* points, t = 0 then log-spaced from t_end/3e4 to *t_end* s."""
    _check_n(n, "relaxation")
    if not (math.isfinite(V0) and math.isfinite(t_end) and V0 > 0 and t_end / 3e4 > 0):
        raise ParameterError(f"relaxation: V0 (m/s) and t_end (s) must be finite and > 0 "
                             f"(t_end at least 3e4 x the smallest float); got {V0!r}, "
                             f"{t_end!r}")
    _check_noise(noise, rel_noise)
    t = np.concatenate([[0.0], np.geomspace(t_end / 3e4, t_end, n - 1)])
    return Planned("relaxation", t, float(V0), noise, rel_noise)


def steady(V_min: float, V_max: float, n: int = 60, noise: float = 3.0,
           rel_noise: float = 0.0) -> Planned:
    """A planned steady friction curve: *n* log-spaced velocities, m/s."""
    _check_n(n, "steady")
    if not (0 < V_min < V_max < math.inf):
        raise ParameterError(f"steady: need 0 < V_min < V_max < inf (m/s); got "
                             f"{V_min!r}, {V_max!r}")
    _check_noise(noise, rel_noise)
    return Planned("steady", np.geomspace(V_min, V_max, n), None, noise, rel_noise)


def from_data(d: RelaxationData | SteadyData) -> Planned:
    """A measured experiment as a design entry: its abscissae, V0 and the RMS of
    its stress uncertainties as the noise (Pa). Needs an uncertainty column."""
    if d.sigma_err is None:
        raise ParameterError(f"{d.source}: a design from measured data needs its stress "
                             "uncertainties (a sigma_err column)")
    if d.n > MAX_POINTS:
        raise ParameterError(f"{d.source}: {d.n} points; a design takes at most "
                             f"{MAX_POINTS} points a dataset (thin the file)")
    return Planned(d.kind, np.asarray(d.x), getattr(d, "V0", None),
                   float(np.sqrt(np.mean(np.asarray(d.sigma_err) ** 2))))


def _datasets(plan: Sequence[Planned], values: Mapping[str, float]):
    """Noise-free synthetic datasets at *values*, with the planned uncertainties."""
    out = []
    for i, p in enumerate(plan):
        m = model_stress(p.kind, p.x, values, p.V0)
        with np.errstate(over="ignore"):
            err = np.hypot(p.noise, p.rel_noise * m)
        if not np.all(np.isfinite(err)):
            raise ParameterError(f"planned {i + 1} ({p.label()}): noise + rel_noise x the "
                                 "model stress is beyond the floating-point range; ask for "
                                 "a smaller relative uncertainty")
        with np.errstate(all="ignore"):
            snr = np.max(np.abs(m / err)) if m.size else 0.0
        if not snr < 1e150:  # its square (the information) must be a float
            raise ParameterError(f"planned {i + 1} ({p.label()}): the model stress reaches "
                                 f"{np.max(np.abs(m)):.3g} Pa, {snr:.3g} x its uncertainty, "
                                 "beyond what the design can weigh: check the guess, or "
                                 "plan velocities and times nearer the model's scales")
        if p.kind == "steady":
            out.append(SteadyData(p.x, m, err, name=f"planned {i + 1}"))
        else:
            out.append(RelaxationData(p.x, m, err, V0=p.V0, name=f"planned {i + 1}"))
    return out


def _fisher(plan, free, values, params) -> tuple[NDArray[np.float64], _Objective, Any]:
    """Fisher information in internal coordinates, the objective and the internal point."""
    pars, _ = build_parameters(free, params, values, None)
    obj = _Objective.from_parameters(_datasets(plan, pars.valuesdict()), pars)
    th = obj.space.to_internal([pars[n].value for n in pars.free])
    lo, hi = obj.space.internal_bounds()
    with np.errstate(all="ignore"):
        J = _jacobian(obj, th, lo, hi)
        F = J.T @ J
    if not np.all(np.isfinite(F)):
        what = "; ".join(p.label() for p in plan)
        raise ParameterError(f"the Fisher information of {what} is beyond the floating-point "
                             "range at this guess (model stresses or their sensitivities "
                             "overflow): plan velocities and times nearer the model's scales")
    return F, obj, th


def _combination(v: NDArray[np.float64], space) -> str:
    """An eigenvector as a named combination of relative changes: ln(p) for the
    log coordinates, p/|p0| for the others (coefficients scaled to a largest 1)."""
    v = v / v[np.argmax(np.abs(v))]
    parts = []
    for c, n, lg, s in zip(v, space.names, space.log, space.scale, strict=True):
        if abs(c) >= 0.05:
            parts.append(f"{c:+.2f} " + (f"ln({n})" if lg else f"{n}/{s:.4g}"))
    return " ".join(parts)


@dataclass(frozen=True)
class Proposal(ResultRepr):
    """A candidate next experiment and what it would give."""

    experiment: Planned
    worst_before: float
    worst_after: float
    stderr_after: dict[str, float]

    @property
    def gain(self) -> float:
        """Factor by which the worst direction's standard error shrinks (dimensionless)."""
        return self.worst_before / self.worst_after


@dataclass(frozen=True)
class Design(ResultRepr):
    """What a set of experiments determines, at a parameter guess (frozen).

    Attributes
    ----------
    plan : tuple of Planned
    free : tuple of str
    guess : dict
        Parameter values (SI scales) at which the analysis is made.
    stderr : dict
        Predicted standard error of each free parameter (its unit) for a
        joint fit; inf when F is singular in its direction.
    relative : dict
        stderr / |value| (dimensionless).
    correlation : ndarray
        Predicted correlations of the free parameters.
    eigenvalues : ndarray
        Eigenvalues of the Fisher information (internal coordinates),
        ascending; 1/√λ is the relative standard error of a combination.
    combinations : tuple of (float, str)
        (standard error, named combination), worst-determined first.
    undetermined : tuple of str
        Free parameters with a predicted relative error > :data:`UNDETERMINED`.
    profiles : tuple of Profile
        Profiles of the noise-free data at the guess (empty if not asked).
    proposals : tuple of Proposal
        Candidate next experiments, best first.
    """

    plan: tuple[Planned, ...]
    free: tuple[str, ...]
    guess: dict[str, float]
    stderr: dict[str, float]
    relative: dict[str, float]
    correlation: NDArray[np.float64]
    eigenvalues: NDArray[np.float64]
    combinations: tuple[tuple[float, str], ...]
    undetermined: tuple[str, ...]
    profiles: tuple[Profile, ...] = ()
    proposals: tuple[Proposal, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return jsonable({
            "plan": [p.label() for p in self.plan], "free": list(self.free),
            "guess": self.guess, "stderr": self.stderr, "relative": self.relative,
            "correlation": self.correlation, "eigenvalues": self.eigenvalues,
            "combinations": [{"stderr": s, "combination": c} for s, c in self.combinations],
            "undetermined": list(self.undetermined),
            "profiles": [p.to_dict() for p in self.profiles],
            "proposals": [{"experiment": q.experiment.label(), "gain": q.gain,
                           "worst_after": q.worst_after, "stderr_after": q.stderr_after}
                          for q in self.proposals]})

    def report(self) -> str:
        return design_report(self)

    def __str__(self) -> str:
        return self.report()


def _predicted(F, obj: _Objective, th) -> tuple[dict, dict, NDArray[np.float64]]:
    """(stderr, relative, correlation) from the Fisher information F.

    A parameter with a part in a numerically null direction of F (eigenvalue
    below 1e-12 of the largest) gets an infinite standard error.
    """
    names = obj.space.names
    w, V = np.linalg.eigh(F)
    good = w > (w.max() * 1e-12 if w.size and w.max() > 0 else math.inf)
    inv = np.where(good, 1.0 / np.where(good, w, 1.0), 0.0)
    cov = (V * inv) @ V.T
    var = np.diag(cov).copy()
    var[np.any(np.abs(V[:, ~good]) > 1e-3, axis=1)] = math.inf
    D = np.abs(obj.space.jac_diag(th))
    ext = obj.space.to_external(th)
    se = np.sqrt(var) * D
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.sqrt(np.diag(cov))
        corr = cov / np.outer(sd, sd)
    stderr = {n: float(x) for n, x in zip(names, se, strict=True)}
    rel = {n: float(x / abs(e)) if e else math.inf
           for n, x, e in zip(names, se, ext, strict=True)}
    return stderr, rel, corr


def _candidates(plan: Sequence[Planned], values: Mapping[str, float]) -> list[Planned]:
    """Relaxations from V0 = V*·(0.03 ... 30) over the plan's record length and 10× it,
    and a steady curve over V*·(1e-3 ... 10), with the plan's points and noise."""
    rel = [p for p in plan if p.kind == "relaxation"]
    ref = rel[0] if rel else plan[0]
    n = ref.x.size if rel else 300
    t_end = float(ref.x.max()) if rel else 300.0
    V = values.get("V_star") or values["sigma_star"] / (values["K_b"] * values["t_star"])
    out = [relaxation(float(V * f), te, n, ref.noise, ref.rel_noise)
           for f in (0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0) for te in (t_end, 10 * t_end)]
    out.append(steady(V * 1e-3, V * 10.0, 60, ref.noise, ref.rel_noise))
    return out


def _propose(plan, free, values, params, F, obj, th, n_best: int = 3) -> tuple[Proposal, ...]:
    w, V = np.linalg.eigh(F)
    v = V[:, 0]  # the worst-determined direction (internal coordinates)
    before = 1 / math.sqrt(w[0]) if w[0] > 0 else math.inf
    props = []
    for cand in _candidates(plan, values):
        try:
            Fc, _, _ = _fisher([cand], free, values, params)
        except (SoftbondError, FloatingPointError):
            continue  # the model has no curve there (e.g. the relaxation ends)
        Fn = F + Fc
        try:
            with np.errstate(all="ignore"):
                var = float(v @ np.linalg.solve(Fn, v))
        except np.linalg.LinAlgError:
            continue
        # a variance <= 0 or not finite is rounding in a (nearly) singular F, and 0 an
        # information beyond the floating-point range: no prediction, not a candidate
        if not 0 < var < math.inf:
            continue
        after = math.sqrt(var)
        se, _, _ = _predicted(Fn, obj, th)
        props.append(Proposal(cand, before, after, se))
    props.sort(key=lambda q: q.worst_after)
    return tuple(props[:n_best])


def design(plan: Sequence[Planned], free: Sequence[str] | str, *, values: Mapping[str, Any],
           params=None, profile: bool = True, propose: bool = True) -> Design:
    """Identifiability of *free* from the experiments *plan* at the guess *values*.

    Parameters
    ----------
    plan : sequence of Planned
        From :func:`relaxation`, :func:`steady` or :func:`from_data`.
    free : sequence of str or comma-separated str
        Parameters a fit would adjust (names as in :func:`fit`).
    values : mapping
        The guess: every scale needed (σ* Pa, V* m/s or t* s, K_b Pa/m) and
        any dimensionless parameter differing from *params*.
    params : StrongBondParams or Experiment, optional
        Dimensionless parameters (default the paper's base set).
    profile : bool
        Also profile the noise-free data at the guess (flat profiles).
    propose : bool
        Rank candidate next experiments.

    Returns
    -------
    Design
    """
    plan = tuple(plan)
    if not plan:
        raise ParameterError("plan: give at least one experiment")
    from .core import _from_experiment

    params, values, _ = _from_experiment(params, values, free)
    F, obj, th = _fisher(plan, free, values, params)
    names = obj.space.names
    stderr, rel, corr = _predicted(F, obj, th)
    w, V = np.linalg.eigh(F)
    combos = tuple((1 / math.sqrt(lam) if lam > 0 else math.inf,
                    _combination(V[:, i], obj.space)) for i, lam in enumerate(w))
    undetermined = tuple(n for n in names if not rel[n] <= UNDETERMINED)
    guess = obj.values(th)
    profs: tuple[Profile, ...] = ()
    if profile:
        data = _datasets(plan, guess)
        r = fit(data, names, params=params, values=guess, n_starts=1)
        profs = r.profiles
    props = _propose(plan, names, guess, params, F, obj, th) if propose else ()
    return Design(plan, names, {n: float(v) for n, v in guess.items()}, stderr, rel, corr, w,
                  combos, undetermined, profs, props)
