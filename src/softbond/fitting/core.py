"""The fit: prepare → search → errors → result.

:func:`fit` adjusts any subset of the dimensionless parameters
(``u_w, u_ws, t_wsw, tau_ws, lambda_ws, gamma_hat``) and of the scales
(``sigma_star``, ``V_star`` or ``t_star``, ``K_b``) by weighted least squares,
from several starting points, in log coordinates for positive parameters.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._checks import as_int, as_real
from .._progress import progress_bar
from ..errors import DataFileError, ParameterError, SoftbondError
from ..inputs._pint import to_si
from ..inputs.data import RelaxationData, SteadyData
from .mcmc import sample_posterior
from .model import PARAMETER_NAMES, SCALES, _scales, check_engine
from .objective import _Objective, as_datasets, fill_V0
from .parameters import Parameters, build_parameters, check_initial, free_names
from .profile import profiles
from .result import FitResult
from .search import _search
from .uncertainty import JacobianErrors, jacobian_errors

#: most local fits a call may ask for (each up to 100 model runs per free parameter)
MAX_STARTS = 10_000
#: largest screening size, evaluation budget or sampler count a call may ask for
MAX_COUNT = 10**9

#: accepted range of max |σ| (Pa) or max |σ/σ_err| of a dataset
_MIN_WEIGHTED, _MAX_WEIGHTED = 1e-100, 1e100


def _check_data(datasets, n_free: int) -> bool:
    """Enough points, one error model for all; returns whether they carry uncertainties."""
    ndata = sum(d.n for d in datasets)
    if len(datasets) == 1:
        datasets[0].check_enough(n_free)
    elif ndata <= n_free:
        raise DataFileError(f"{', '.join(d.source for d in datasets)}: {ndata} data points in "
                            f"all but {n_free} free parameters")
    with_err = [d.has_uncertainty for d in datasets]
    if any(with_err) and not all(with_err):
        raise DataFileError("either every dataset has a stress-uncertainty column or none: "
                            + ", ".join(f"{d.source} ({'with' if e else 'without'})"
                                        for d, e in zip(datasets, with_err, strict=True)))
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
    return all(with_err)


def _check_options(values, bounds, spread, seed, **counts) -> None:
    """fit's mappings, spread, seed and counts of the right kinds (ParameterError naming them)."""
    for name, m in (("values", values), ("bounds", bounds)):
        if m is not None and not isinstance(m, Mapping):
            raise ParameterError(f"{name} must be a mapping of parameter names (a dict); got "
                                 f"{type(m).__name__} {m!r}"[:160])
    as_real(spread, "spread", "factor of the start points' spread", lo=1.0, lo_open=True,
            finite=True)
    as_int(seed, "seed", "random seed", lo=0, hi=2**32 - 2)  # (seed + 1 seeds numpy's RandomState)
    lowest = {"n_screen": 1, "max_nfev": 1, "n_walkers": 2, "n_steps": 10, "max_steps": 10,
              "burn": 0, "thin": 1}
    for name, v in counts.items():
        if v is not None:
            as_int(v, name, lo=lowest[name], hi=MAX_COUNT)


def _from_experiment(params: Any, values: Mapping[str, Any] | None, free):
    """(params, values, V0) with an Experiment's scales as defaults of *values*."""
    from ..inputs.experiments import Experiment

    if not isinstance(params, Experiment):
        return params, values, None
    exp, values = params, dict(values or {})
    names = set(values) | ({f.strip() for f in free.split(",")} if isinstance(free, str)
                           else set(free))
    if exp.system is not None:
        defaults = {"sigma_star": exp.system.sigma_star, "V_star": exp.system.V_star}
        if exp.system.K_b is not None:
            defaults["K_b"] = exp.system.K_b
        if "t_star" in names:  # t* = sigma*/(K_b V*): derive whichever is not given
            defaults.pop("V_star" if "V_star" not in names else "K_b", None)
        values = {**defaults, **values}
    return exp.params, values, exp.V0


def _provenance(params: Any, values: Mapping[str, Any] | None,
                sources: Mapping[str, str]) -> dict[str, str]:
    """Where each parameter's value came from, by name: *sources* first, then
    the values argument, the experiment (its own record, :meth:`Experiment.provenance`),
    the params argument, or the paper's base set."""
    from ..inputs.experiments import Experiment

    out: dict[str, str] = {}
    for n in PARAMETER_NAMES:
        if n in sources:
            out[n] = str(sources[n])
        elif values is not None and n in values:
            out[n] = "the values argument"
        elif isinstance(params, Experiment):
            label = f"experiment {params.name!r}" if params.name else "the experiment"
            if n in SCALES:
                out[n] = f"{label} (its physical scales)"
            else:
                src = params.provenance(n)
                out[n] = label if src == "default" else f"{label}: {src}"
        elif params is not None:
            out[n] = "the params argument"
        elif n not in SCALES:
            out[n] = "default: the paper's base set (StrongBondParams())"
    return out


def _prepare(data, free, params, values, bounds, kind, V0, engine, sources):
    """Datasets, parameters, objective and provenance, every argument checked."""
    check_engine(engine)
    if sources is not None and not isinstance(sources, Mapping):
        raise ParameterError(f"sources must be a mapping of names to text (a dict); got "
                             f"{type(sources).__name__}")
    sources = dict(sources or {})
    origin = _provenance(params, values, sources)
    exp_label = "the experiment (preset)"
    if getattr(params, "name", ""):
        exp_label = f"experiment {params.name!r}"
    params, values, exp_V0 = _from_experiment(params, values, free)
    V0 = None if V0 is None else to_si(V0, "velocity", "V0")
    datasets = as_datasets(data, kind, V0)
    # arrays and frames take V0 from the argument; data objects carry their own
    frame = hasattr(data, "columns") and hasattr(data, "to_numpy")  # as as_datasets tells
    raw = frame or (isinstance(data, tuple) and bool(data) and not
                    isinstance(data[0], (RelaxationData, SteadyData)))
    v0_from: list[str | None] = []
    for d in datasets:
        if d.kind != "relaxation":
            v0_from.append(None)
        elif d.V0 is not None and not raw:
            v0_from.append(f"the data ({d.source})")
        elif V0 is not None:
            v0_from.append(sources.get("V0", "the V0 argument"))
        else:
            v0_from.append(sources.get("V0", exp_label))
    if V0 is not None:
        datasets = fill_V0(datasets, V0, sources.get("V0", "the V0 argument"))
    datasets = fill_V0(datasets, exp_V0, sources.get("V0", exp_label))
    pars, auto_sigma = build_parameters(free, params, values, bounds)
    need_time = any(d.kind == "relaxation" for d in datasets)
    has_err = _check_data(datasets, len(pars.free))
    _scales({n: v for n, v in pars.valuesdict().items() if n in SCALES}, need_time)
    obj = _Objective.from_parameters(datasets, pars)
    if auto_sigma:
        pars = pars.with_values({"sigma_star": _guess_sigma(obj, pars)})
        obj = _Objective.from_parameters(datasets, pars)
    check_initial(pars)
    return datasets, pars, obj, has_err, (origin, tuple(v0_from))


def _guess_sigma(obj: _Objective, pars: Parameters) -> float:
    """The linear least-squares amplitude σ* for the other initial values, Pa."""
    m = obj.model(pars.valuesdict())
    ww = 1.0 / obj.w**2
    amp = float(np.sum(ww * m * obj.y) / np.sum(ww * m * m))
    if not (math.isfinite(amp) and amp > 0):
        raise ParameterError("cannot guess sigma_star from the data; give an initial value")
    return amp


def _notes(obj: _Objective, costs, n_best: int) -> tuple[str, ...]:
    notes = []
    if obj.rejections:
        notes.append(f"{obj.rejections} trial parameter set(s) gave no valid model curve and "
                     f"were rejected (last: {obj.last_rejection})")
    if n_best < len(costs) and len(costs) > 1:
        others = np.sort(costs)[n_best:]
        notes.append(f"{len(costs) - n_best} of {len(costs)} starts ended at a higher chi-square "
                     f"(lowest other: {others[0]:.6g}); the best is reported")
    return tuple(notes)


def _dataset_records(datasets, obj: _Objective, resid,
                     v0_from: tuple) -> tuple[dict[str, Any], ...]:
    model_all = resid * obj.w + obj.y
    out, off = [], 0
    for d, v0_src in zip(datasets, v0_from, strict=True):
        sl = slice(off, off + d.n)
        off += d.n
        out.append({"kind": d.kind, "source": d.source, "name": d.name,
                    "V0": getattr(d, "V0", None), "V0_source": v0_src,
                    "x": d.x, "sigma": d.sigma,
                    "sigma_err": d.sigma_err, "model": model_all[sl],
                    "residual": d.sigma - model_all[sl]})
    return tuple(out)


def _result(datasets, pars: Parameters, obj: _Objective, best, costs, resid,
            err: JacobianErrors, scale_covar: bool, origin) -> FitResult:
    free, k, ndata = pars.free, len(pars.free), obj.n
    chisqr = float(resid @ resid)
    n_best = int(np.sum(costs <= costs.min() * (1 + 1e-3) + 1e-300))
    nfree = ndata - k
    redchi = chisqr / nfree if nfree > 0 else math.nan
    neg2 = ndata * math.log(chisqr / ndata) if chisqr > 0 else -math.inf
    fixed = pars.fixed
    return FitResult(
        free=free, values=err.values, init={n: pars[n].value for n in free},
        stderr=err.stderr, fixed=tuple(n for n in PARAMETER_NAMES if n in fixed),
        derived=err.derived, bounds={n: (pars[n].min, pars[n].max) for n in free},
        covariance=err.covariance, correlation=err.correlation, chisqr=chisqr,
        redchi=redchi, aic=neg2 + 2 * k, bic=neg2 + math.log(ndata) * k, ndata=ndata,
        nvarys=k, nfree=nfree, errors_scaled=bool(scale_covar), success=bool(best.success),
        message=str(best.message), nfev=obj.nfev, n_starts=len(costs), n_best=n_best,
        flags=err.flags, datasets=_dataset_records(datasets, obj, resid, origin[1]),
        notes=_notes(obj, costs, n_best), provenance=_fixed_sources(pars, err, origin[0]))


def _fixed_sources(pars: Parameters, err: JacobianErrors, origin: dict[str, str]
                   ) -> dict[str, str]:
    """Provenance of every value the result holds: fixed and initial values
    as given, the derived scale's formula."""
    out = {}
    for n in PARAMETER_NAMES:
        if n in err.derived:
            out[n] = "derived: t_star = sigma_star/(K_b V_star)" if n == "t_star" else \
                f"derived from t_star = sigma_star/(K_b V_star) ({n})"
        elif n in origin:
            out[n] = origin[n]
        elif n == "sigma_star" and n in pars.free:
            out[n] = "initial value: the least-squares amplitude for the other values"
    return out


@contextlib.contextmanager
def _evaluation_bar(obj: _Objective, enabled: bool):
    """A bar on stderr counting the model evaluations of a fit (the local fits,
    standard errors and profiles; their number is not known in advance), shown
    once the fit has taken two seconds."""
    with progress_bar(None, unit=" model evaluations", desc="fit", enabled=enabled,
                      delay=2.0, postfix="local fits") as bar:
        obj.on_evaluation = bar.update if enabled else None
        try:
            yield bar
        finally:
            obj.on_evaluation = None


def fit(data: Any, free: Sequence[str] | str, *, params: Any = None,
        values: Mapping[str, Any] | None = None,
        bounds: Mapping[str, tuple[Any, Any]] | None = None,
        n_starts: int = 4, n_screen: int | None = None, spread: float = 2.0, seed: int = 0,
        scale_covar: bool | None = None, max_nfev: int | None = None,
        sample: bool = False, n_walkers: int | None = None, n_steps: int | None = None,
        max_steps: int = 20000, burn: int | None = None, thin: int = 1,
        progress: bool = False, engine: str | None = None, profile: bool = True,
        kind: str | None = None, V0: Any = None,
        sources: Mapping[str, str] | None = None) -> FitResult:
    """Fit the strong bond model to relaxation and/or steady friction data.

    Parameters
    ----------
    data : RelaxationData, SteadyData, sequence of them, arrays or DataFrame
        From :mod:`softbond.inputs.data`. Several datasets are fitted jointly with
        shared parameters (relaxation curves at several V0, a steady curve).
        Each relaxation dataset needs its V0 (m/s). Also accepted: a tuple
        of arrays ``(x, sigma)`` or ``(x, sigma, sigma_err)`` in SI (s or
        m/s, Pa) and a pandas DataFrame with columns ``t_s`` (or
        ``V_m_per_s``), ``sigma_Pa`` and optionally ``sigma_err_Pa``, as
        ``to_dataframe()`` writes them; see *kind* and *V0*.
    free : sequence of str or comma-separated str
        Names to adjust, among ``u_w, u_ws, t_wsw, tau_ws, lambda_ws,
        gamma_hat`` (dimensionless) and ``sigma_star`` (Pa), ``V_star``
        (m/s) or ``t_star`` (s), ``K_b`` (Pa/m). The scales are tied by
        t* = σ*/(K_b V*): give values for three of the four, the fourth is
        derived.
    params : StrongBondParams or Experiment, optional
        Values of the dimensionless parameters (initial for free ones, fixed
        for the others); default the paper's base set. An
        :class:`~softbond.Experiment` (e.g. ``softbond.experiment("gelatin-5pct")``)
        also gives the scales σ*, V*, K_b as defaults of *values* and its V0
        to relaxation data without one (with a :class:`SoftbondWarning`).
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
        3 × the longest autocorrelation time). *n_steps* None (default):
        run until the chain is 50 autocorrelation times long and τ has
        settled, at most *max_steps*; a number: exactly that many steps.
    max_steps : int
        Cap of the adaptive chain length (default 20000 steps).
    progress : bool
        Show progress bars on stderr: the model evaluations of the fit (its
        local fits, standard errors and profiles), and the sampler's steps.
    profile : bool
        Also compute the profile likelihood of every free parameter and its
        1σ and 2σ intervals (:class:`Profile`, in ``result.profiles``).
    kind : {"relaxation", "steady"}, optional
        What arrays or a DataFrame hold (default relaxation, or the frame's
        ``attrs["kind"]``).
    V0 : float or str, optional
        Pull velocity before the stop, m/s (or with a unit), for relaxation
        data that have none.
    sources : mapping, optional
        Where given values came from, by parameter name (and ``"V0"``), as the
        report should say it (``{"K_b": "flag --fix"}``); by default the
        values argument, the experiment's own record, the params argument or
        the paper's base set. ``result.provenance`` and every report give it
        for each fixed value, and each dataset's ``V0_source``.
    engine : {"exact"}, optional
        The one relaxation engine (see :func:`model_stress`); ``"fast"`` is a
        deprecated alias of it.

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

    Examples
    --------
    σ* and V* from a relaxation curve made by the model itself (no noise):

    >>> import numpy as np
    >>> import softbond as sb
    >>> from softbond.inputs.data import RelaxationData
    >>> from softbond.fitting import model_stress
    >>> p = sb.preset("gelatin-5pct")                     # the paper's Fig 7 bond set
    >>> truth = {**p.to_dict(), "sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
    >>> t = np.geomspace(0.01, 300.0, 60)                 # s
    >>> data = RelaxationData(t, model_stress("relaxation", t, truth, 0.37e-3), V0=0.37e-3)
    >>> r = sb.fit(data, ["sigma_star", "V_star"], params=p, n_starts=1,
    ...            values={"K_b": 230e3, "sigma_star": 1500.0, "V_star": 3e-4})
    >>> round(r.values["sigma_star"]), float(f"{r.values['V_star']:.3g}")   # Pa, m/s
    (1770, 0.000243)
    """
    t_start = time.perf_counter()
    free = free_names(free)
    n_starts = as_int(n_starts, "n_starts", "number of local fits", lo=1, hi=MAX_STARTS)
    _check_options(values, bounds, spread, seed, n_screen=n_screen, max_nfev=max_nfev,
                   n_walkers=n_walkers, n_steps=n_steps, max_steps=max_steps, burn=burn,
                   thin=thin)
    datasets, pars, obj, has_err, origin = _prepare(data, free, params, values, bounds, kind,
                                                    V0, engine, sources)
    if scale_covar is None:
        scale_covar = not has_err
    space = obj.space
    x0 = space.to_internal([pars[n].value for n in pars.free])
    lo, hi = space.internal_bounds()
    k = x0.size
    # search: multi-start local fits
    per_fit = max_nfev if max_nfev is not None else 100 * (k + 1)
    with _evaluation_bar(obj, progress) as bar:
        best, costs = _search(obj, x0, lo, hi, space, n_starts, n_screen, spread,
                              np.random.default_rng(seed), per_fit)
        th = best.x
        resid = obj(th)
        if np.all(resid == obj.penalty):
            raise SoftbondError("the fit found no parameter set for which the model gives a "
                                f"valid curve ({obj.last_rejection}); change the initial "
                                "values or bounds")
        # errors: Jacobian, then profiles
        bar.set_postfix_str("standard errors", refresh=False)
        chisqr = float(resid @ resid)
        nfree = obj.n - k
        redchi = chisqr / nfree if nfree > 0 else math.nan
        scale = redchi if scale_covar and math.isfinite(redchi) else 1.0
        err = jacobian_errors(obj, th, lo, hi, best.active_mask, scale)
        result = _result(datasets, pars, obj, best, costs, resid, err, scale_covar, origin)
        if profile:
            bar.set_postfix_str("profiles", refresh=False)
            prof = profiles(obj, th, lo, hi, chisqr, scale, err.cov_int)
            result = dataclasses.replace(result, profiles=prof, nfev=obj.nfev)
    if sample:
        post = sample_posterior(obj, th, lo, hi, err.cov_int / scale,
                                redchi if not has_err else 1.0, n_walkers, n_steps, burn,
                                thin, progress, seed, max_steps)
        result = dataclasses.replace(result, posterior=post, nfev=obj.nfev)
    return dataclasses.replace(result, elapsed=time.perf_counter() - t_start)
