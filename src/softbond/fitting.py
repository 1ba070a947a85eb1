"""Fitting the strong bond model to measured relaxation and friction data.

The physical model of a dataset, with the scales of MODEL.md (σ* in Pa,
V* in m/s, K_b in Pa/m, t* = σ*/(K_b V*) in s):

* steady friction: :math:`σ(V) = σ^*\\,\\hat σ_0(V/V^*)` (Eq 42);
* relaxation after a stop from V0:
  :math:`σ(t) = σ^*\\,\\hat σ_c(t/t^*;\\ \\hat V_0 = V_0/V^*)` (Eqs 43-45).

:func:`fit` adjusts any subset of the dimensionless parameters
(``u_w, u_ws, t_wsw, tau_ws, lambda_ws, gamma_hat``) and of the scales
(``sigma_star``, ``V_star`` or ``t_star``, ``K_b``) by weighted least squares
(:func:`scipy.optimize.least_squares`, trust-region reflective), from several
starting points, in log coordinates for positive parameters. Several
datasets (relaxation curves at different V0 and a steady curve) are fitted
jointly with shared parameters. The :class:`FitResult` carries standard
errors, correlations, χ², AIC/BIC and lmfit's report; parameters that the
data do not determine are flagged instead of given an error bar. With
``sample=True`` the posterior is sampled with emcee (optional extra
``softbond[mcmc]``).

All values going in and out are SI floats for the scales and plain numbers
for the dimensionless parameters.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ._fastrelax import (
    RelaxationEnded,
    relaxation_from_grid,
    relaxation_stress,
    velocity_grid,
)
from ._pint import to_si
from ._results import Plottable, ResultRepr, jsonable
from .data import RelaxationData, SteadyData
from .errors import DataFileError, ParameterError, SoftbondError
from .params import StrongBondParams
from .steady import steady_stress

__all__ = [
    "PARAMETER_NAMES",
    "FitResult",
    "Posterior",
    "fit",
    "model_stress",
]

DIMENSIONLESS = StrongBondParams.field_names()
SCALES = ("sigma_star", "V_star", "t_star", "K_b")
#: Every name :func:`fit` accepts as free or fixed.
PARAMETER_NAMES = (*DIMENSIONLESS, *SCALES)

_UNITS = {"sigma_star": ("stress", "Pa"), "V_star": ("velocity", "m/s"),
          "t_star": ("time", "s"), "K_b": ("stiffness", "Pa/m")}
_POSITIVE = {"u_w", "u_ws", "tau_ws", "lambda_ws", *SCALES}
_DESCRIPTIONS = {
    **{n: StrongBondParams.describe(n) for n in DIMENSIONLESS},
    "sigma_star": "stress scale sigma* = k_BT N0/lambda_w, Pa",
    "V_star": "velocity scale V*_w = k_BT/(tau_w lambda_w M), m/s",
    "t_star": "relaxation time scale t* = sigma*/(K_b V*), s",
    "K_b": "block stiffness per area K_b = G/h, Pa/m",
}

Dataset = RelaxationData | SteadyData


#: accepted range of max |σ| (Pa) or max |σ/σ_err| of a dataset
_MIN_WEIGHTED, _MAX_WEIGHTED = 1e-100, 1e100


class _Rejected(Exception):
    """A trial parameter set for which the model has no valid curve."""


# -- the forward model ---------------------------------------------------------

def _scales(v: Mapping[str, float], need_time: bool) -> tuple[float, float, float, float]:
    """(σ*, V*, t*, K_b) from the given ones, using t* = σ*/(K_b V*)."""
    s = v.get("sigma_star")
    V = v.get("V_star")
    t = v.get("t_star")
    K = v.get("K_b")
    if s is None:
        raise ParameterError("sigma_star (stress scale, Pa) needs a value")
    if V is None:
        if t is None or K is None:
            raise ParameterError("V_star (velocity scale, m/s) needs a value, or t_star and K_b "
                                 "to derive it from t* = sigma*/(K_b V*)")
        V = s / (K * t)
    if t is None:
        if K is None:
            if need_time:
                raise ParameterError("relaxation data need t_star or K_b (block stiffness, "
                                     "Pa/m) to set the time scale t* = sigma*/(K_b V*)")
            K = t = math.nan
        else:
            t = s / (K * V)
    elif K is None:
        K = s / (t * V)
    return s, V, t, K


ENGINES = ("fast", "exact")


def _relaxation_stress_hat(V0_hat: float, p: StrongBondParams, t_hat: NDArray[np.float64],
                           engine: str = "fast") -> NDArray[np.float64]:
    """σ̂c at *t_hat*; raises _Rejected if the relaxation ends before the last time."""
    if engine == "fast":
        try:
            return relaxation_stress(V0_hat, p, t_hat)
        except RelaxationEnded as exc:
            raise _Rejected(str(exc)) from None
    from .relaxation import relax

    t_end = float(t_hat[-1])
    r = relax(V0_hat, p, t_end=t_end if t_end > 0 else None)
    if r.event != "completed":
        raise _Rejected(f"relaxation from V0_hat = {V0_hat:.4g} ends in {r.event}")
    return np.asarray(r.sigma_at(t_hat), dtype=np.float64)


def model_stress(kind: str, x: Any, values: Mapping[str, float], V0: float | None = None,
                 *, engine: str = "fast") -> NDArray[np.float64]:
    """The model's stress, Pa, for a dataset of *kind* at abscissae *x*.

    Parameters
    ----------
    kind : {"relaxation", "steady"}
        ``"relaxation"``: *x* is time since the stop, s (increasing, >= 0),
        and *V0* the pull velocity before the stop, m/s.
        ``"steady"``: *x* is the sliding velocity, m/s (> 0).
    x : array_like
        Abscissae in SI units.
    values : mapping
        Parameter values: the six dimensionless ones (missing ones take
        :class:`StrongBondParams`' defaults) and the scales in SI
        (``sigma_star`` Pa; ``V_star`` m/s or ``t_star`` s; ``K_b`` Pa/m).
    V0 : float, optional
        Pull velocity, m/s (relaxation only).
    engine : {"fast", "exact"}
        Relaxation solver: ``"fast"``, the fixed-grid quadrature of
        :mod:`softbond._fastrelax` (about 0.5 ms a curve, within ~1e-7 of the
        exact one), or ``"exact"``, :func:`softbond.relax` (about 3 ms).

    Returns
    -------
    ndarray
        Stress, Pa.
    """
    x = np.asarray(x, dtype=np.float64)
    p = StrongBondParams(**{n: float(values[n]) for n in DIMENSIONLESS if n in values})
    s, V, t, _ = _scales(values, need_time=kind == "relaxation")
    if kind == "steady":
        return s * np.asarray(steady_stress(x / V, p), dtype=np.float64)
    if kind == "relaxation":
        if V0 is None:
            raise ParameterError("relaxation model needs V0 (pull velocity before the stop, m/s)")
        try:
            return s * _relaxation_stress_hat(V0 / V, p, x / t, engine)
        except _Rejected as exc:
            raise SoftbondError(str(exc)) from None
    raise ParameterError(f"kind must be 'relaxation' or 'steady'; got {kind!r}")


# -- parameter bookkeeping -------------------------------------------------------

@dataclass(frozen=True)
class _Space:
    """Map between the optimiser's internal coordinates and parameter values."""

    names: tuple[str, ...]
    log: tuple[bool, ...]
    scale: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def to_internal(self, ext: Sequence[float]) -> NDArray[np.float64]:
        return np.array([math.log(v) if lg else v / s
                         for v, lg, s in zip(ext, self.log, self.scale, strict=True)])

    def to_external(self, th: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([math.exp(min(v, 700.0)) if lg else v * s
                         for v, lg, s in zip(th, self.log, self.scale, strict=True)])

    def jac_diag(self, th: NDArray[np.float64]) -> NDArray[np.float64]:
        """d(external)/d(internal) at *th*."""
        ext = self.to_external(th)
        return np.array([e if lg else s for e, lg, s in zip(ext, self.log, self.scale,
                                                             strict=True)])

    def internal_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lo, hi = [], []
        for a, b, lg, s in zip(self.lower, self.upper, self.log, self.scale, strict=True):
            if lg:
                lo.append(math.log(a) if a > 0 else -np.inf)
                hi.append(math.log(b) if math.isfinite(b) else np.inf)
            else:
                lo.append(a / s)
                hi.append(b / s)
        return np.array(lo), np.array(hi)


def _default_bounds(name: str) -> tuple[float, float]:
    return (0.0, math.inf)


def _value(name: str, v: Any) -> float:
    if name in _UNITS:
        return to_si(v, _UNITS[name][0], name)
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name} ({_DESCRIPTIONS[name]}) must be a number; got {v!r}")
    v = float(v)
    if math.isnan(v):
        raise ParameterError(f"{name} must not be NaN")
    return v


def _check_fixed(fixed: Mapping[str, float], params: StrongBondParams) -> None:
    """Fixed values must lie in their parameter's range (a scale: finite, > 0)."""
    for n, v in fixed.items():
        if n in SCALES and not 0 < v < math.inf:
            raise ParameterError(f"fixed {n} ({_DESCRIPTIONS[n]}) must be finite and > 0; "
                                 f"got {v!r}")
    try:
        params.replace(**{n: v for n, v in fixed.items() if n in DIMENSIONLESS})
    except ParameterError as exc:
        raise ParameterError(f"fixed value: {exc}") from None


def _parse_bounds(name: str, b: Any) -> tuple[float, float]:
    try:
        lo, hi = b
    except (TypeError, ValueError):
        raise ParameterError(f"bounds for {name} must be a pair (lower, upper); got {b!r}") \
            from None
    lo = -math.inf if lo is None else _value(name, lo)
    hi = math.inf if hi is None else _value(name, hi)
    dlo, _ = _default_bounds(name)
    if not lo < hi:
        raise ParameterError(f"bounds for {name}: lower {lo!r} must be < upper {hi!r}")
    if lo < dlo:
        raise ParameterError(f"bounds for {name} ({_DESCRIPTIONS[name]}): lower {lo!r} is below "
                             f"the parameter's range (>= {dlo})")
    return lo, hi


# -- results -----------------------------------------------------------------------

@dataclass(frozen=True)
class Posterior(ResultRepr):
    """Posterior sample of the free parameters (emcee).

    Attributes
    ----------
    names : tuple of str
        Free parameter names (columns of *samples*).
    samples : ndarray, shape (n_samples, n_free)
        Flattened chain after burn-in and thinning, in external units.
    median, lower, upper : dict
        Posterior median and the 16th/84th percentiles (68% interval).
    autocorr_time : dict
        Integrated autocorrelation time of each parameter, in steps.
    n_walkers, n_steps, burn, thin : int
        Sampler settings.
    converged : bool
        False if the chain is shorter than 50 autocorrelation times.
    message : str
        What the autocorrelation check found.
    acceptance : float
        Mean acceptance fraction.
    """

    names: tuple[str, ...]
    samples: NDArray[np.float64]
    median: dict[str, float]
    lower: dict[str, float]
    upper: dict[str, float]
    autocorr_time: dict[str, float]
    n_walkers: int
    n_steps: int
    burn: int
    thin: int
    converged: bool
    message: str
    acceptance: float

    def _repr_title(self) -> str:
        state = "converged" if self.converged else "NOT converged"
        return f"emcee posterior, {self.samples.shape[0]} samples, {state}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        items = [(n, f"{self.median[n]:.6g} (68%: {self.lower[n]:.4g} … {self.upper[n]:.4g})")
                 for n in self.names]
        return [*items, ("acceptance", self.acceptance), ("message", self.message)]

    def to_dict(self, include_samples: bool = False) -> dict[str, Any]:
        d = {"names": list(self.names), "median": self.median, "lower_16": self.lower,
             "upper_84": self.upper, "autocorr_time": self.autocorr_time,
             "n_walkers": self.n_walkers, "n_steps": self.n_steps, "burn": self.burn,
             "thin": self.thin, "converged": self.converged, "message": self.message,
             "acceptance": self.acceptance}
        if include_samples:
            d["samples"] = self.samples
        return jsonable(d)


@dataclass(frozen=True)
class FitResult(ResultRepr, Plottable):
    """The outcome of :func:`fit` (frozen).

    Attributes
    ----------
    free : tuple of str
        Names of the free parameters, in the order of *correlation*.
    values : dict
        Best values of every parameter (free, fixed and derived; scales in
        SI: sigma_star Pa, V_star m/s, t_star s, K_b Pa/m).
    init : dict
        Initial values of the free parameters.
    stderr : dict
        Standard errors of the free and derived parameters (NaN when not
        identifiable).
    fixed : tuple of str
        Names held fixed. *derived* names are computed from the others
        (t* = σ*/(K_b V*)).
    bounds : dict
        (lower, upper) of each free parameter.
    covariance, correlation : ndarray
        Over the free parameters, in external units.
    chisqr, redchi, aic, bic : float
        χ² (weighted if uncertainties were given, else in Pa²), χ²/(N - n),
        and lmfit's information criteria N ln(χ²/N) + 2n and + n ln N.
    ndata, nvarys, nfree : int
        Points, free parameters, degrees of freedom.
    errors_scaled : bool
        True when the errors are scaled by √(reduced χ²) (no data
        uncertainties given); False when the data uncertainties are taken
        as absolute.
    success : bool
        The best local fit's convergence flag; *message* says why.
    nfev : int
        Model evaluations in total (all starts, Jacobians, error analysis).
    n_starts, n_best : int
        Local fits run, and how many reached the best χ² (within 1e-3 relative: the
        other starts are run to a coarse tolerance, 1e-4).
    flags : dict
        Free parameter -> reason it is not identifiable.
    datasets : tuple of dict
        Per dataset: kind, source, name, V0, and arrays x, sigma, sigma_err,
        model, residual (SI).
    posterior : Posterior or None
        Set when fitted with ``sample=True``.
    elapsed : float
        Wall time, s.
    """

    free: tuple[str, ...]
    values: dict[str, float]
    init: dict[str, float]
    stderr: dict[str, float]
    fixed: tuple[str, ...]
    derived: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    covariance: NDArray[np.float64]
    correlation: NDArray[np.float64]
    chisqr: float
    redchi: float
    aic: float
    bic: float
    ndata: int
    nvarys: int
    nfree: int
    errors_scaled: bool
    success: bool
    message: str
    nfev: int
    n_starts: int
    n_best: int
    flags: dict[str, str]
    datasets: tuple[dict[str, Any], ...]
    posterior: Posterior | None = None
    elapsed: float = 0.0
    notes: tuple[str, ...] = field(default=())

    _plot_function = "plot_fit"

    def _repr_title(self) -> str:
        state = "success" if self.success else "FAILED"
        return f"fit of {len(self.free)} parameter(s) to {self.ndata} points, {state}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        items: list[tuple[str, Any]] = []
        for n in (*self.free, *self.derived):
            v, e = self.values[n], self.stderr.get(n, math.nan)
            unit = _UNITS.get(n, ("", ""))[1]
            text = f"{v:.6g} ± {e:.2g}" if math.isfinite(e) else f"{v:.6g}"
            text = f"{text} {unit}".rstrip()
            if n in self.flags:
                text += " (not identifiable)"
            elif n in self.derived:
                text += " (derived)"
            items.append((n, text))
        items += [("redchi", self.redchi), ("starts", f"{self.n_best} of {self.n_starts} "
                                                      "reached the best chi-square"),
                  ("message", self.message)]
        if self.posterior is not None:
            items.append(("posterior", "emcee sample (.posterior)"))
        return items

    # -- convenience ---------------------------------------------------------
    @property
    def params(self) -> StrongBondParams:
        """The best dimensionless parameters."""
        return StrongBondParams(**{n: self.values[n] for n in DIMENSIONLESS})

    @property
    def identifiable(self) -> dict[str, bool]:
        """Free parameter -> True unless flagged as not identifiable."""
        return {n: n not in self.flags for n in self.free}

    def curve(self, index: int = 0, x: Any = None) -> tuple[NDArray[np.float64],
                                                            NDArray[np.float64]]:
        """The fitted model curve of dataset *index*: (x, stress) in SI.

        *x* defaults to 400 points spanning the data (log-spaced velocities
        for steady data).
        """
        d = self.datasets[index]
        xd = np.asarray(d["x"])
        if x is None:
            if d["kind"] == "steady":
                x = np.logspace(np.log10(xd.min()), np.log10(xd.max()), 400)
            else:
                x = np.linspace(xd.min(), xd.max(), 400)
        x = np.asarray(x, dtype=np.float64)
        return x, model_stress(d["kind"], x, self.values, d.get("V0"))

    def to_dict(self) -> dict[str, Any]:
        """Everything, as a JSON-able dict (enough to redraw the fitted curves)."""
        params = {}
        for n in (*self.free, *self.fixed, *self.derived):
            role = "free" if n in self.free else ("fixed" if n in self.fixed else "derived")
            entry: dict[str, Any] = {"value": self.values[n], "role": role,
                                     "unit": _UNITS.get(n, ("", ""))[1] or "dimensionless"}
            if n in self.stderr:
                entry["stderr"] = self.stderr[n]
            if n in self.free:
                entry["init"] = self.init[n]
                entry["bounds"] = list(self.bounds[n])
                entry["identifiable"] = n not in self.flags
                if n in self.flags:
                    entry["flag"] = self.flags[n]
            params[n] = entry
        out = {
            "model": "softbond strong bond model (quasi-steady relaxation; steady friction)",
            "parameters": params,
            "free": list(self.free),
            "correlation": self.correlation,
            "covariance": self.covariance,
            "statistics": {"chisqr": self.chisqr, "redchi": self.redchi, "aic": self.aic,
                           "bic": self.bic, "ndata": self.ndata, "nvarys": self.nvarys,
                           "nfree": self.nfree, "nfev": self.nfev,
                           "errors_scaled": self.errors_scaled, "n_starts": self.n_starts,
                           "n_best": self.n_best, "elapsed_s": self.elapsed},
            "success": self.success,
            "message": self.message,
            "notes": list(self.notes),
            "datasets": list(self.datasets),
            "posterior": None if self.posterior is None else self.posterior.to_dict(),
        }
        return jsonable(out)

    def to_json(self, path=None) -> str:
        """JSON text of :meth:`to_dict`; written atomically to *path* if given."""
        import json

        text = json.dumps(self.to_dict(), indent=1)
        if path is not None:
            from ._io import atomic_write

            with atomic_write(path) as fh:
                fh.write(text)
        return text

    def to_dataframe(self):
        """Parameter table (one row per parameter) as a :class:`pandas.DataFrame`."""
        from ._results import require_pandas

        pd = require_pandas()

        rows = []
        for n in (*self.free, *self.fixed, *self.derived):
            rows.append({
                "name": n,
                "role": "free" if n in self.free else ("fixed" if n in self.fixed
                                                       else "derived"),
                "value": self.values[n],
                "stderr": self.stderr.get(n, math.nan),
                "init": self.init.get(n, math.nan),
                "lower": self.bounds.get(n, (math.nan, math.nan))[0],
                "upper": self.bounds.get(n, (math.nan, math.nan))[1],
                "unit": _UNITS.get(n, ("", ""))[1],
                "flag": self.flags.get(n, ""),
            })
        df = pd.DataFrame(rows)
        df.attrs.update(jsonable({"chisqr": self.chisqr, "redchi": self.redchi,
                                  "aic": self.aic, "bic": self.bic}))
        return df

    # -- the report ------------------------------------------------------------
    def report(self, min_correl: float = 0.1) -> str:
        """A text report in lmfit's form: statistics, variables, correlations."""
        kinds = [d["kind"] for d in self.datasets]
        lines = ["[[Model]]",
                 f"    softbond strong bond model: {kinds.count('relaxation')} relaxation "
                 f"curve(s), {kinds.count('steady')} steady friction curve(s)"]
        for d in self.datasets:
            v0 = f", V0 = {d['V0']:.4g} m/s" if d.get("V0") else ""
            lines.append(f"    {d['kind']:10s} {d['source']} ({len(d['x'])} points{v0})")
        lines += [
            "[[Fit Statistics]]",
            f"    # fitting method   = least_squares (trf), {self.n_starts} starts "
            f"({self.n_best} reached the best chi-square)",
            f"    # function evals   = {self.nfev}",
            f"    # data points      = {self.ndata}",
            f"    # variables        = {self.nvarys}",
            f"    chi-square         = {_g(self.chisqr)}",
            f"    reduced chi-square = {_g(self.redchi)}",
            f"    Akaike info crit   = {_g(self.aic)}",
            f"    Bayesian info crit = {_g(self.bic)}",
            "    # error bars       = " + (
                "from the Jacobian, scaled by sqrt(reduced chi-square) "
                "(no data uncertainties given)" if self.errors_scaled else
                "from the Jacobian and the data uncertainties (not rescaled)"),
            f"    # success          = {self.success}: {self.message}",
            "[[Variables]]",
        ]
        names = (*self.free, *self.fixed, *self.derived)
        width = max(len(n) for n in names) + 1
        for n in names:
            unit = _UNITS.get(n, ("", ""))[1]
            u = f" {unit}" if unit else ""
            v = self.values[n]
            head = f"    {n + ':':{width}s} "
            if n in self.fixed:
                lines.append(f"{head}{_g(v, 6)}{u} (fixed)")
                continue
            err = self.stderr.get(n, math.nan)
            if n in self.flags:
                body = f"{_g(v, 6)}{u} +/- (not identifiable: {self.flags[n]})"
            elif math.isfinite(err) and err > 0:
                pct = f" ({abs(err / v) * 100:.2g}%)" if v != 0 else ""
                body = f"{_pair(v, err)}{u}{pct}"
            else:
                body = f"{_g(v, 6)}{u} +/- (error not available)"
            if n in self.free:
                body += f" (init = {_g(self.init[n], 6)}{u})"
            else:
                body += " == 'sigma_star/(K_b*V_star)'" if n == "t_star" else (
                    " == 'sigma_star/(K_b*t_star)'" if n == "V_star" else
                    " == 'sigma_star/(t_star*V_star)'")
            lines.append(head + body)
        pairs = []
        k = len(self.free)
        for i in range(k):
            for j in range(i + 1, k):
                c = self.correlation[i, j]
                if math.isfinite(c) and abs(c) > min_correl:
                    pairs.append((abs(c), f"    C({self.free[i]}, {self.free[j]}) = {c:+.4f}"))
        if pairs:
            lines.append(f"[[Correlations]] (unreported correlations are < {min_correl:.3f})")
            lines += [s for _, s in sorted(pairs, reverse=True)]
        if self.posterior is not None:
            po = self.posterior
            lines.append(f"[[Posterior]] (emcee: {po.n_walkers} walkers x {po.n_steps} steps, "
                         f"burn-in {po.burn}, thin {po.thin}, acceptance {po.acceptance:.2f})")
            for n in po.names:
                unit = _UNITS.get(n, ("", ""))[1]
                u = f" {unit}" if unit else ""
                m, lo, hi = po.median[n], po.lower[n], po.upper[n]
                lines.append(f"    {n + ':':{width}s} {_g(m, 6)}{u} (+{_g(hi - m, 2)} / "
                             f"-{_g(m - lo, 2)}) 68% interval [{_g(lo, 6)}, {_g(hi, 6)}], "
                             f"tau = {po.autocorr_time[n]:.1f} steps")
            lines.append(f"    # {po.message}")
        warnings = [*self.notes]
        if self.flags:
            warnings.append("not identifiable: " + "; ".join(f"{n} ({r})" for n, r in
                                                               self.flags.items()))
        if not self.success:
            warnings.append(f"the optimiser did not converge: {self.message}")
        if warnings:
            lines.append("[[Warnings]]")
            lines += [f"    {w}" for w in warnings]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()


def _g(v: float, digits: int = 8) -> str:
    if not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def _pair(v: float, err: float) -> str:
    """value +/- error with the value rounded to the error's 2 significant digits."""
    e_exp = math.floor(math.log10(err))
    if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
        v_exp = math.floor(math.log10(abs(v)))
        sig = max(v_exp - e_exp + 2, 2)
        return f"{v:.{sig - 1}e} +/- {err:.2g}"
    dec = max(0, -e_exp + 1)
    return f"{v:.{dec}f} +/- {err:.{dec}f}" if dec > 0 or err >= 10 else f"{v:.0f} +/- {err:.2g}"


# -- the fit -------------------------------------------------------------------------

def _as_datasets(data: Any) -> list[Dataset]:
    if isinstance(data, (RelaxationData, SteadyData)):
        return [data]
    try:
        items = list(data)
    except TypeError:
        raise ParameterError("data must be a RelaxationData/SteadyData or a list of them; got "
                             f"{type(data).__name__}") from None
    if not items:
        raise ParameterError("data: no datasets given")
    for d in items:
        if not isinstance(d, (RelaxationData, SteadyData)):
            raise ParameterError("data must be RelaxationData/SteadyData objects (softbond.data); "
                                 f"got {type(d).__name__}")
    return items


class _Objective:
    """Weighted residuals of all datasets as a function of internal coordinates."""

    def __init__(self, datasets, space: _Space, fixed: dict[str, float], engine: str = "fast"):
        self.datasets = datasets
        self.engine = engine
        self.space = space
        self.fixed = fixed
        self.need_time = any(d.kind == "relaxation" for d in datasets)
        self.y = np.concatenate([d.sigma for d in datasets])
        w = [d.sigma_err if d.sigma_err is not None else np.ones(d.n) for d in datasets]
        self.w = np.concatenate(w)
        self.n = self.y.size
        self.nfev = 0
        self.rejections = 0
        self.last_rejection = ""
        rms = float(np.sqrt(np.mean((self.y / self.w) ** 2)))
        self.penalty = 1e3 * (rms + 1.0)

    def values(self, th: NDArray[np.float64]) -> dict[str, float]:
        v = dict(self.fixed)
        v.update(zip(self.space.names, self.space.to_external(th).tolist(), strict=True))
        return v

    def model(self, v: Mapping[str, float]) -> NDArray[np.float64]:
        p = StrongBondParams(**{n: v[n] for n in DIMENSIONLESS})
        s, V, t, _ = _scales(v, self.need_time)
        if self.engine == "fast":
            # one call of the friction law for every curve: its fixed cost dominates
            parts = [d.x / V if d.kind == "steady" else velocity_grid(d.V0 / V)
                     for d in self.datasets]
            F = np.asarray(steady_stress(np.concatenate(parts), p), dtype=np.float64)
            out, off = [], 0
            for d, part in zip(self.datasets, parts, strict=True):
                f = F[off:off + part.size]
                off += part.size
                if d.kind == "steady":
                    out.append(s * f)
                else:
                    try:
                        out.append(s * relaxation_from_grid(d.V0 / V, p, d.x / t, f))
                    except RelaxationEnded as exc:
                        raise _Rejected(str(exc)) from None
            return np.concatenate(out)
        out = []
        for d in self.datasets:
            if d.kind == "steady":
                m = s * np.asarray(steady_stress(d.x / V, p), dtype=np.float64)
            else:
                m = s * _relaxation_stress_hat(d.V0 / V, p, d.x / t, self.engine)
            out.append(m)
        return np.concatenate(out)

    def __call__(self, th: NDArray[np.float64]) -> NDArray[np.float64]:
        self.nfev += 1
        try:
            with np.errstate(all="ignore"):
                m = self.model(self.values(th))
        except (_Rejected, SoftbondError, FloatingPointError, ZeroDivisionError,
                OverflowError) as exc:
            self.rejections += 1
            self.last_rejection = str(exc)
            return np.full(self.n, self.penalty)
        r = (m - self.y) / self.w
        if not np.all(np.isfinite(r)):
            self.rejections += 1
            self.last_rejection = "non-finite model stress"
            return np.full(self.n, self.penalty)
        return r

    def cost(self, th) -> float:
        r = self(th)
        return float(r @ r)


def _starts(x0, lo, hi, space: _Space, n: int, spread: float, rng) -> list[NDArray]:
    """Latin-hypercube points around x0: ±ln(spread) for log parameters,
    ±(spread - 1) relative for linear ones, cut to the bounds."""
    k = x0.size
    half = np.array([math.log(spread) if lg else (spread - 1.0) for lg in space.log])
    a = np.maximum(x0 - half, lo)
    b = np.minimum(x0 + half, hi)
    from scipy.stats import qmc  # imported here: scipy.stats costs ~0.3 s to import

    sampler = qmc.LatinHypercube(d=k, seed=rng)
    u = sampler.random(n)
    pts = a + u * (b - a)
    return [p for p in pts]


def fit(data: Any, free: Sequence[str] | str, *, params: StrongBondParams | None = None,
        values: Mapping[str, Any] | None = None,
        bounds: Mapping[str, tuple[Any, Any]] | None = None,
        n_starts: int = 4, n_screen: int | None = None, spread: float = 2.0, seed: int = 0,
        scale_covar: bool | None = None, max_nfev: int | None = None,
        sample: bool = False, n_walkers: int | None = None, n_steps: int = 2000,
        burn: int | None = None, thin: int = 1, progress: bool = False,
        engine: str = "fast") -> FitResult:
    """Fit the strong bond model to relaxation and/or steady friction data.

    Parameters
    ----------
    data : RelaxationData, SteadyData or sequence of them
        From :mod:`softbond.data`. Several datasets are fitted jointly with
        shared parameters (relaxation curves at several V0, a steady curve).
        Each relaxation dataset needs its V0 (m/s).
    free : sequence of str or comma-separated str
        Names to adjust, among ``u_w, u_ws, t_wsw, tau_ws, lambda_ws,
        gamma_hat`` (dimensionless) and ``sigma_star`` (Pa), ``V_star``
        (m/s) or ``t_star`` (s), ``K_b`` (Pa/m). The scales are tied by
        t* = σ*/(K_b V*): give values for three of the four, the fourth is
        derived.
    params : StrongBondParams, optional
        Values of the dimensionless parameters (initial for free ones, fixed
        for the others); default the paper's base set.
    values : mapping, optional
        Values (initial or fixed) by name; override *params*. Scales as SI
        floats or strings with a unit (``"1.77 kPa"``). If ``sigma_star`` is
        free and not given, its initial value is the linear least-squares
        amplitude for the other initial values.
    bounds : mapping, optional
        ``name -> (lower, upper)`` for free parameters (None for no bound);
        default (0, inf). An initial value outside its bounds is an error,
        not silently clipped.
    n_starts : int
        Local fits to run: from the initial values and from the best of
        *n_screen* Latin-hypercube points within a factor *spread* of them
        (log parameters; ±(spread-1) relative for the others), cut to the
        bounds. The best χ² wins.
    n_screen : int, optional
        Points screened by a single evaluation (default 8 per free parameter).
    spread : float
        Size of the starting-point box, > 1.
    seed : int
        Seed of the starting points and the sampler.
    scale_covar : bool, optional
        Scale the covariance by the reduced χ². Default: True when the data
        carry no uncertainties, False when they do (absolute errors).
    max_nfev : int, optional
        Model evaluations allowed per local fit (default 100 per free parameter).
    sample : bool
        Also sample the posterior with emcee (``pip install softbond[mcmc]``):
        flat priors in the fit's coordinates (log-uniform for positive
        parameters) within the bounds; Gaussian likelihood with the data
        uncertainties, or, without them, with the noise level fixed at the
        best fit's √(reduced χ²).
    n_walkers, n_steps, burn, thin : int
        Sampler settings (walkers default max(4 n_free, 16); burn-in default
        3 × the longest autocorrelation time).
    progress : bool
        Show progress bars on stderr: the local fits, and emcee's sampling.
    engine : {"fast", "exact"}
        Relaxation solver (see :func:`model_stress`).

    Returns
    -------
    FitResult

    Raises
    ------
    ParameterError
        Unknown names, bad bounds, missing values.
    DataFileError
        Fewer data points than free parameters, or a relaxation dataset
        without V0.
    """
    t_start = time.perf_counter()
    datasets = _as_datasets(data)
    if isinstance(free, str):
        free = [f.strip() for f in free.split(",") if f.strip()]
    free = tuple(free)
    if not free:
        raise ParameterError("free: name at least one parameter to fit")
    unknown = [n for n in free if n not in PARAMETER_NAMES]
    if unknown:
        raise ParameterError(f"free: unknown parameter(s) {', '.join(unknown)}; allowed: "
                             f"{', '.join(PARAMETER_NAMES)}")
    if len(set(free)) != len(free):
        raise ParameterError("free: a parameter is named twice")
    values = dict(values or {})
    bad = sorted(set(values) - set(PARAMETER_NAMES))
    if bad:
        raise ParameterError(f"values: unknown parameter(s) {', '.join(bad)}; allowed: "
                             f"{', '.join(PARAMETER_NAMES)}")
    bounds = dict(bounds or {})
    bad = sorted(set(bounds) - set(free))
    if bad:
        raise ParameterError(f"bounds given for {', '.join(bad)}, which are not free")
    if params is None:
        params = StrongBondParams()
    if not isinstance(params, StrongBondParams):
        raise ParameterError(f"params must be a StrongBondParams; got {type(params).__name__}")
    if n_starts < 1:
        raise ParameterError(f"n_starts must be >= 1; got {n_starts}")
    if not spread > 1:
        raise ParameterError(f"spread must be > 1; got {spread}")
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {', '.join(ENGINES)}; got {engine!r}")

    vals: dict[str, float] = params.to_dict()
    for n, v in values.items():
        vals[n] = _value(n, v)
    given_scales = [n for n in SCALES if n in vals or n in free]
    if len(given_scales) == 4:
        raise ParameterError("sigma_star, V_star, t_star and K_b are tied by "
                             "t* = sigma*/(K_b V*); give (free or fixed) at most three")
    need_time = any(d.kind == "relaxation" for d in datasets)
    for d in datasets:
        if d.kind == "relaxation" and d.V0 is None:
            raise DataFileError(f"{d.source}: relaxation data need V0 (pull velocity before the "
                                "stop): a '# V0 = 0.37 mm/s' comment, V0= when reading, or --V0")
    ndata = sum(d.n for d in datasets)
    if len(datasets) == 1:
        datasets[0].check_enough(len(free))
    elif ndata <= len(free):
        raise DataFileError(f"{', '.join(d.source for d in datasets)}: {ndata} data points in "
                            f"all but {len(free)} free parameters")
    with_err = [d.has_uncertainty for d in datasets]
    if any(with_err) and not all(with_err):
        raise DataFileError("either every dataset has a stress-uncertainty column or none: "
                            + ", ".join(f"{d.source} ({'with' if e else 'without'})"
                                        for d, e in zip(datasets, with_err, strict=True)))
    has_err = all(with_err)
    for d in datasets:
        # weighted stresses (Pa, or Pa per Pa of uncertainty) far from 1 make χ²
        # and the Jacobian's singular values over- or underflow: almost always a
        # unit mistake, and never something least squares can report honestly
        mag = np.abs(d.sigma / d.sigma_err) if d.has_uncertainty else np.abs(d.sigma)
        top = float(np.max(mag))
        if top == 0:
            raise DataFileError(f"{d.source}: every stress is 0: nothing to fit")
        if not (_MIN_WEIGHTED <= top <= _MAX_WEIGHTED):
            what = "stress/uncertainty" if d.has_uncertainty else "stress in Pa"
            raise DataFileError(
                f"{d.source}: the largest {what} is {top:.3g}; a fit needs it between "
                f"{_MIN_WEIGHTED:g} and {_MAX_WEIGHTED:g} (check the stress unit)")
    if scale_covar is None:
        scale_covar = not has_err

    # initial values and bounds of the free parameters
    auto_sigma = "sigma_star" in free and "sigma_star" not in vals
    if auto_sigma:
        vals["sigma_star"] = 1.0
    missing = [n for n in free if n not in vals]
    if missing:
        raise ParameterError(f"free parameter(s) {', '.join(missing)} need an initial value")
    # check the scales suffice before doing any work
    _scales({n: vals[n] for n in SCALES if n in vals}, need_time)
    bnds = {}
    for n in free:
        bnds[n] = _parse_bounds(n, bounds[n]) if n in bounds else _default_bounds(n)
    fixed = {n: v for n, v in vals.items() if n not in free}
    _check_fixed(fixed, params)
    logs, scl = [], []
    for n in free:
        lo, _ = bnds[n]
        v = vals[n]
        lg = (n in _POSITIVE or lo > 0) and v > 0 and lo >= 0
        logs.append(lg)
        scl.append(1.0 if lg else (abs(v) if v != 0 else 1.0))
    space = _Space(free, tuple(logs), tuple(scl), tuple(bnds[n][0] for n in free),
                   tuple(bnds[n][1] for n in free))
    obj = _Objective(datasets, space, fixed, engine)
    if auto_sigma:
        m = obj.model(vals)
        ww = 1.0 / obj.w**2
        amp = float(np.sum(ww * m * obj.y) / np.sum(ww * m * m))
        if not (math.isfinite(amp) and amp > 0):
            raise ParameterError("cannot guess sigma_star from the data; give an initial value")
        vals["sigma_star"] = amp
    for n in free:
        lo, hi = bnds[n]
        if not lo <= vals[n] <= hi:
            raise ParameterError(f"initial {n} = {vals[n]!r} is outside its bounds "
                                 f"[{lo!r}, {hi!r}]")
        if n in _POSITIVE and not vals[n] > 0:
            raise ParameterError(f"initial {n} ({_DESCRIPTIONS[n]}) must be > 0; got {vals[n]!r}")
    init = {n: vals[n] for n in free}
    x0 = space.to_internal([init[n] for n in free])
    lo, hi = space.internal_bounds()
    k = len(free)

    # multi-start: screen, then local fits from the initial point and the best screened
    rng = np.random.default_rng(seed)
    per_fit = max_nfev if max_nfev is not None else 100 * (k + 1)
    best, costs = _search(obj, x0, lo, hi, space, n_starts, n_screen, spread, rng, per_fit,
                          progress)
    th, active = best.x, best.active_mask
    chisqr = float(costs.min())
    n_best = int(np.sum(costs <= chisqr * (1 + 1e-3) + 1e-300))
    resid = obj(th)
    if np.all(resid == obj.penalty):
        raise SoftbondError("the fit found no parameter set for which the model gives a valid "
                            f"curve ({obj.last_rejection}); change the initial values or bounds")
    chisqr = float(resid @ resid)
    nfree = ndata - k
    redchi = chisqr / nfree if nfree > 0 else math.nan
    neg2 = ndata * math.log(chisqr / ndata) if chisqr > 0 else -math.inf
    aic = neg2 + 2 * k
    bic = neg2 + math.log(ndata) * k

    # error analysis: central-difference Jacobian in internal coordinates
    J = _jacobian(obj, th, lo, hi)
    flags: dict[str, str] = {}
    cov_int, singular = _covariance(J)
    for i in singular:
        flags[free[i]] = "singular Jacobian: the data do not determine it"
    at_bound = [i for i in range(k) if (active[i] != 0
                                         or th[i] - lo[i] < 1e-7 * (1 + abs(lo[i]))
                                         or hi[i] - th[i] < 1e-7 * (1 + abs(hi[i])))]
    for i in at_bound:
        side = space.lower[i] if th[i] - lo[i] < hi[i] - th[i] else space.upper[i]
        flags.setdefault(free[i], f"at its bound {side:g}")
    if scale_covar and math.isfinite(redchi):
        cov_int = cov_int * redchi
    D = space.jac_diag(th)
    cov = cov_int * np.outer(D, D)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    for i in range(k):
        corr[i, i] = 1.0 if sd[i] > 0 else math.nan
    for i in range(k):
        for j in range(k):
            if i != j and abs(corr[i, j]) > 0.99 and free[i] not in flags:
                flags[free[i]] = f"|correlation| with {free[j]} = {abs(corr[i, j]):.4f} > 0.99"
    best_vals = obj.values(th)
    stderr = {}
    for i, n in enumerate(free):
        stderr[n] = float(sd[i]) if (n not in flags or flags[n].startswith("|corr")) \
            else math.nan
    # derived scale and its propagated error
    derived = []
    s_, V_, t_, K_ = _scales(best_vals, need_time)
    full = dict(best_vals)
    for n, v in zip(SCALES, (s_, V_, t_, K_), strict=True):
        if n not in best_vals and math.isfinite(v):
            full[n] = v
            derived.append(n)
            idx = SCALES.index(n)

            def fn(x, idx=idx):
                return _scales(obj.values(x), need_time)[idx]

            g = _gradient(fn, th, lo, hi)
            ok = [i for i in range(k) if free[i] not in flags or flags[free[i]].startswith("|c")]
            var = float(g @ cov_int @ g) if ok else math.nan
            stderr[n] = float(math.sqrt(var)) if (var >= 0 and len(ok) == k) else math.nan
    notes = []
    if obj.rejections:
        notes.append(f"{obj.rejections} trial parameter set(s) gave no valid model curve and "
                     f"were rejected (last: {obj.last_rejection})")
    if n_best < len(costs) and len(costs) > 1:
        others = np.sort(costs)[n_best:]
        notes.append(f"{len(costs) - n_best} of {len(costs)} starts ended at a higher chi-square "
                     f"(lowest other: {others[0]:.6g}); the best is reported")
    ds = []
    model_all = resid * obj.w + obj.y
    off = 0
    for d in datasets:
        sl = slice(off, off + d.n)
        off += d.n
        ds.append({"kind": d.kind, "source": d.source, "name": d.name,
                   "V0": getattr(d, "V0", None), "x": d.x, "sigma": d.sigma,
                   "sigma_err": d.sigma_err, "model": model_all[sl],
                   "residual": d.sigma - model_all[sl]})
    result = FitResult(
        free=free, values=full, init=init, stderr=stderr,
        fixed=tuple(n for n in PARAMETER_NAMES if n in fixed), derived=tuple(derived),
        bounds=bnds, covariance=cov, correlation=corr, chisqr=chisqr, redchi=redchi,
        aic=aic, bic=bic, ndata=ndata, nvarys=k, nfree=nfree, errors_scaled=bool(scale_covar),
        success=bool(best.success), message=str(best.message), nfev=obj.nfev,
        n_starts=len(costs), n_best=n_best, flags=flags, datasets=tuple(ds),
        notes=tuple(notes))
    if sample:
        post = _sample(obj, th, lo, hi, cov_int, redchi if not has_err else 1.0,
                       n_walkers, n_steps, burn, thin, progress, seed)
        import dataclasses

        result = dataclasses.replace(result, posterior=post, nfev=obj.nfev)
    import dataclasses

    return dataclasses.replace(result, elapsed=time.perf_counter() - t_start)


def _search(obj: _Objective, x0, lo, hi, space: _Space, n_starts: int, n_screen: int | None,
            spread: float, rng, per_fit: int, progress: bool = False):
    """Multi-start local least squares; returns (best local fit, χ² of each local fit).

    Screens Latin-hypercube points by one evaluation each, then runs local fits from
    *x0* and from the best ``n_starts - 1`` screened points to a coarse tolerance
    (1e-4), and polishes the best of them to the default one (1e-8). (Stopping early once two
    fits agree was tried and rejected: on a plateau where some parameters have no
    effect, e.g. t_wsw beyond every bond's lifetime, two starts agree on a wrong answer.)
    """
    k = x0.size
    r0 = obj(x0)
    if obj.rejections:
        raise ParameterError("the model has no valid curve at the initial values "
                             f"({obj.last_rejection}); change them")
    worst = float(np.max(np.abs(r0)))
    starts = [x0]
    if n_starts > 1:
        n_scr = n_screen if n_screen is not None else 8 * k
        cand = _starts(x0, lo, hi, space, max(n_scr, n_starts - 1), spread, rng)
        costs = []
        for c in cand:
            before = obj.rejections
            r = obj(c)
            if obj.rejections > before:
                costs.append(math.inf)  # no valid curve here: never a starting point
            else:
                costs.append(float(r @ r))
                worst = max(worst, float(np.max(np.abs(r))))
        order = [i for i in np.argsort(costs) if math.isfinite(costs[i])]
        starts += [cand[i] for i in order[: n_starts - 1]]
    # a rejected trial must cost more than anything seen at a valid one, so the
    # optimiser always steps back from it (the residuals there are constant)
    obj.penalty = max(obj.penalty, 10.0 * worst)
    # every start to a coarse tolerance; then only the best is polished
    coarse = 1e-4 if len(starts) > 1 else 1e-8
    fits = []
    from ._progress import progress_bar

    with progress_bar(len(starts) + (len(starts) > 1), unit="local fit", desc="fit",
                      enabled=progress) as bar:
        for s0 in starts:
            r = least_squares(obj, np.clip(s0, lo, hi), bounds=(lo, hi), method="trf",
                              jac="2-point", x_scale="jac", max_nfev=per_fit, ftol=coarse,
                              xtol=coarse, gtol=coarse)
            fits.append(r)
            bar.update(1)
        chi = np.array([2 * f.cost for f in fits])
        best = fits[int(np.argmin(chi))]
        if len(starts) > 1:
            best = least_squares(obj, best.x, bounds=(lo, hi), method="trf", jac="2-point",
                                 x_scale="jac", max_nfev=per_fit)
            bar.update(1)
    if len(starts) > 1:
        chi = np.append(chi, 2 * best.cost)
        chi[int(np.argmin(chi[:-1]))] = chi[-1]
        chi = chi[:-1]
    return best, chi


def _jacobian(obj: _Objective, th, lo, hi, h: float = 1e-5) -> NDArray[np.float64]:
    cols = []
    for i in range(th.size):
        e = np.zeros_like(th)
        e[i] = h
        up, dn = th + e, th - e
        if up[i] > hi[i]:
            cols.append((obj(th) - obj(dn)) / h)
        elif dn[i] < lo[i]:
            cols.append((obj(up) - obj(th)) / h)
        else:
            cols.append((obj(up) - obj(dn)) / (2 * h))
    return np.column_stack(cols)


def _gradient(fn: Callable, th, lo, hi, h: float = 1e-5) -> NDArray[np.float64]:
    g = np.zeros(th.size)
    for i in range(th.size):
        e = np.zeros_like(th)
        e[i] = h
        g[i] = (fn(np.minimum(th + e, hi)) - fn(np.maximum(th - e, lo))) / (
            np.minimum(th + e, hi)[i] - np.maximum(th - e, lo)[i])
    return g


def _covariance(J: NDArray[np.float64]) -> tuple[NDArray[np.float64], list[int]]:
    """(JᵀJ)⁻¹ by SVD; the parameters in numerically null directions."""
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    if S.size == 0 or S[0] == 0:
        return np.full((J.shape[1], J.shape[1]), math.nan), list(range(J.shape[1]))
    keep = S > S[0] * 1e-8
    inv = np.where(keep, 1.0 / np.where(keep, S, 1.0) ** 2, 0.0)
    cov = (Vt.T * inv) @ Vt
    singular = sorted({int(i) for k in np.flatnonzero(~keep)
                       for i in np.flatnonzero(np.abs(Vt[k]) > 0.1)})
    return cov, singular


def _sample(obj: _Objective, th, lo, hi, cov_int, noise_var, n_walkers, n_steps, burn, thin,
            progress, seed) -> Posterior:
    try:
        import emcee
    except ImportError:
        raise SoftbondError("posterior sampling needs emcee: pip install 'softbond[mcmc]'") \
            from None
    k = th.size
    nw = n_walkers if n_walkers is not None else max(4 * k, 16)
    if nw < 2 * k or nw % 2:
        raise ParameterError(f"n_walkers must be even and >= 2 x free parameters ({2 * k}); "
                             f"got {nw}")
    if n_steps < 10:
        raise ParameterError(f"n_steps must be >= 10; got {n_steps}")

    def log_prob(x):
        if np.any(x < lo) or np.any(x > hi):
            return -np.inf
        before = obj.rejections
        r = obj(x)
        if obj.rejections > before:
            return -np.inf
        return -0.5 * float(r @ r) / noise_var

    rng = np.random.default_rng(seed + 1)
    c = cov_int * noise_var if np.all(np.isfinite(cov_int)) else np.eye(k) * 1e-6
    sd = np.sqrt(np.clip(np.diag(c), 1e-16, None))
    p0 = th + rng.standard_normal((nw, k)) * np.minimum(sd, 0.1) * 0.5
    with np.errstate(invalid="ignore"):
        lo_in = np.where(np.isfinite(lo), lo + 1e-9 * (1 + np.abs(lo)), -np.inf)
        hi_in = np.where(np.isfinite(hi), hi - 1e-9 * (1 + np.abs(hi)), np.inf)
    p0 = np.clip(p0, lo_in, hi_in)
    sampler = emcee.EnsembleSampler(nw, k, log_prob,
                                    moves=None)
    sampler.random_state = np.random.RandomState(seed).get_state()
    sampler.run_mcmc(p0, n_steps, progress=progress)
    tau = sampler.get_autocorr_time(tol=0)
    tmax = float(np.nanmax(tau)) if np.all(np.isfinite(tau)) else math.inf
    converged = math.isfinite(tmax) and n_steps >= 50 * tmax
    b = burn if burn is not None else (int(min(3 * tmax, n_steps // 2)) if math.isfinite(tmax)
                                       else n_steps // 2)
    chain = sampler.get_chain(discard=b, thin=thin, flat=True)
    ext = np.array([obj.space.to_external(x) for x in chain])
    names = obj.space.names
    q = np.percentile(ext, [16, 50, 84], axis=0)
    if converged:
        msg = (f"chain of {n_steps} steps is {n_steps / tmax:.0f} autocorrelation times "
               f"(longest tau = {tmax:.1f}); >= 50 is enough")
    else:
        msg = (f"chain too short: {n_steps} steps is only {n_steps / tmax:.1f} autocorrelation "
               f"times (longest tau = {tmax:.1f}); run >= {int(50 * tmax) + 1} steps for "
               "trustworthy intervals")
    ext.setflags(write=False)
    return Posterior(
        names=names, samples=ext,
        median={n: float(q[1, i]) for i, n in enumerate(names)},
        lower={n: float(q[0, i]) for i, n in enumerate(names)},
        upper={n: float(q[2, i]) for i, n in enumerate(names)},
        autocorr_time={n: float(tau[i]) for i, n in enumerate(names)},
        n_walkers=nw, n_steps=n_steps, burn=b, thin=thin, converged=converged, message=msg,
        acceptance=float(np.mean(sampler.acceptance_fraction)))
