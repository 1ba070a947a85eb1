"""The results of a fit: :class:`FitResult`, :class:`Posterior`, :class:`Profile`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._results import FloatArray, ResultRepr, TableResult, jsonable
from ..inputs.params import StrongBondParams
from .model import _UNITS, DIMENSIONLESS, model_stress


@dataclass(frozen=True)
class Profile(ResultRepr):
    """The profile likelihood of one free parameter (as lmfit's ``conf_interval``).

    Attributes
    ----------
    name : str
        The parameter.
    values : ndarray
        Parameter values at which the others were re-fitted (its unit).
    delta_chisqr : ndarray
        χ²(value) - χ²(best), minimised over the other free parameters
        (divided by the reduced χ² when the errors are scaled), dimensionless.
    intervals : dict
        n σ -> (lower, upper): where Δχ² = n² (n = 1, 2: 68.3%, 95.4%);
        ±inf (or the bound) where the profile stays below n², i.e. the
        data do not bound the parameter on that side.
    flat : bool
        True if Δχ² stays below 1 over the whole profile on both sides.
    """

    name: str
    values: FloatArray
    delta_chisqr: FloatArray
    intervals: dict[int, tuple[float, float]]
    flat: bool

    def to_dict(self) -> dict[str, Any]:
        return jsonable({"name": self.name, "values": self.values,
                         "delta_chisqr": self.delta_chisqr, "flat": self.flat,
                         "intervals": {f"{k}sigma": list(v) for k, v in self.intervals.items()}})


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
    samples: FloatArray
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
class FitResult(TableResult):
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
    notes : tuple of str
        Warnings of the fit (rejected trials, starts at a higher χ²).
    provenance : dict
        Where each value the fit did not find came from, by name: every fixed
        value, the initial values, the derived scale's formula (each dataset's
        V0: ``datasets[i]["V0_source"]``).
    profiles : tuple of Profile
        Profile likelihood of each free parameter (``profile=True``, the
        default), with its 1σ and 2σ intervals beside the Jacobian errors.
    """

    free: tuple[str, ...]
    values: dict[str, float]
    init: dict[str, float]
    stderr: dict[str, float]
    fixed: tuple[str, ...]
    derived: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    covariance: FloatArray
    correlation: FloatArray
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
        by_source: dict[str, list[str]] = {}
        for n in self.fixed:
            by_source.setdefault(self.provenance.get(n, "not recorded"), []).append(n)
        for src, names in by_source.items():
            items.append((f"fixed ({src})", ", ".join(
                f"{n}={self.values[n]:.4g}" for n in names)))
        items += [("redchi", self.redchi), ("starts", f"{self.n_best} of {self.n_starts} "
                                                      "reached the best chi-square"),
                  ("message", self.message)]
        if self.posterior is not None:
            items.append(("posterior", "emcee sample (.posterior)"))
        return items
    profiles: tuple[Profile, ...] = field(default=())
    provenance: dict[str, str] = field(default_factory=dict)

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
            if n in self.provenance:
                entry["source"] = self.provenance[n]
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
            "profiles": [p.to_dict() for p in self.profiles],
        }
        return jsonable(out)

    def columns(self) -> dict[str, NDArray[Any]]:
        """The parameter table: one row per parameter (free, fixed, derived).

        Columns: name, role, value, stderr (Jacobian), init, lower/upper
        (bounds), unit, flag, and the profile-likelihood limits
        ``profile_lo_1sigma`` ... ``profile_hi_2sigma`` (NaN if not profiled).
        """
        names = (*self.free, *self.fixed, *self.derived)
        nan2 = (math.nan, math.nan)
        prof = {p.name: p for p in self.profiles}
        cols: dict[str, list[Any]] = {
            "name": list(names),
            "role": ["free" if n in self.free else ("fixed" if n in self.fixed else "derived")
                     for n in names],
            "value": [self.values[n] for n in names],
            "stderr": [self.stderr.get(n, math.nan) for n in names],
            "init": [self.init.get(n, math.nan) for n in names],
            "lower": [self.bounds.get(n, nan2)[0] for n in names],
            "upper": [self.bounds.get(n, nan2)[1] for n in names],
            "unit": [_UNITS.get(n, ("", ""))[1] for n in names],
            "flag": [self.flags.get(n, "") for n in names],
            "source": [self.provenance.get(n, "") for n in names],
        }
        for k in (1, 2):
            for j, side in enumerate(("lo", "hi")):
                cols[f"profile_{side}_{k}sigma"] = [
                    prof[n].intervals[k][j] if n in prof else math.nan for n in names]
        return {k: np.asarray(v) for k, v in cols.items()}

    def metadata(self) -> dict[str, Any]:
        return {"chisqr": self.chisqr, "redchi": self.redchi, "aic": self.aic,
                "bic": self.bic}

    def correlation_table(self):
        """The correlations of the free parameters as a DataFrame labelled by name."""
        from .._results import require_pandas

        pd = require_pandas()

        return pd.DataFrame(np.asarray(self.correlation), index=list(self.free),
                            columns=list(self.free))

    def band(self, index: int = 0, x: Any = None, n_sigma: float = 1.0
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Confidence band of the fitted curve of dataset *index*: (x, lower, upper), SI.

        The model's standard error at each *x* by linear propagation of the
        Jacobian covariance, √(gᵀ C g) with g = ∂σ/∂p (central differences,
        relative step 1e-5), times *n_sigma*. NaN where a parameter has no
        error bar.
        """
        x, m = self.curve(index, x)
        d = self.datasets[index]
        cov = np.asarray(self.covariance)
        grads = []
        for n in self.free:
            h = 1e-5 * (abs(self.values[n]) or 1.0)
            up, dn = dict(self.values), dict(self.values)
            up[n] += h
            dn[n] -= h
            for v in (up, dn):  # keep the derived scale derived
                for k in self.derived:
                    v.pop(k, None)
            grads.append((model_stress(d["kind"], x, up, d.get("V0"))
                          - model_stress(d["kind"], x, dn, d.get("V0"))) / (2 * h))
        G = np.array(grads)
        with np.errstate(invalid="ignore"):
            se = np.sqrt(np.clip(np.einsum("ix,ij,jx->x", G, cov, G), 0, None))
        return x, m - n_sigma * se, m + n_sigma * se

    def report(self, min_correl: float = 0.1) -> str:
        """A text report in lmfit's form: statistics, variables, correlations."""
        from .report import fit_report

        return fit_report(self, min_correl)

    def __str__(self) -> str:
        return self.report()
