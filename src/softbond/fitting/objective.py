"""The datasets of a fit and its objective: weighted residuals of all of them.

:func:`as_datasets` turns what :func:`fit` accepts (RelaxationData,
SteadyData, a list of them, arrays, a pandas DataFrame) into datasets;
:class:`_Objective` maps the optimiser's internal coordinates to the
residuals (model - data)/uncertainty of every point, dimensionless (or Pa
when the data carry no uncertainties).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import DataFileError, ParameterError, SoftbondError, SoftbondWarning
from ..inputs.data import RelaxationData, SteadyData
from ..inputs.params import StrongBondParams
from ..steady import steady_stress
from .model import DIMENSIONLESS, _Rejected, _relaxation_stress_hat, _scales
from .parameters import Parameters, _Space

Dataset = RelaxationData | SteadyData

#: DataFrame column names (as RelaxationData/SteadyData.to_dataframe write them)
_FRAME_X = {"t_s": "relaxation", "t": "relaxation", "V_m_per_s": "steady", "V": "steady"}


def _from_arrays(arrays: tuple, kind: str, V0: float | None) -> Dataset:
    if len(arrays) not in (2, 3):
        raise ParameterError("data as arrays: give (x, sigma) or (x, sigma, sigma_err) in SI "
                             f"(s or m/s, Pa); got a tuple of {len(arrays)}")
    err = arrays[2] if len(arrays) == 3 else None
    if kind == "steady":
        return SteadyData(arrays[0], arrays[1], err)
    return RelaxationData(arrays[0], arrays[1], err, V0=V0)


def _from_frame(df: Any, kind: str | None, V0: float | None) -> Dataset:
    cols = list(df.columns)
    xs = [c for c in cols if c in _FRAME_X]
    if len(xs) != 1 or ("sigma_Pa" not in cols and "sigma" not in cols):
        raise ParameterError("data as a DataFrame needs one abscissa column (t_s or V_m_per_s) "
                             f"and sigma_Pa (optionally sigma_err_Pa); got columns {cols}")
    k = kind or df.attrs.get("kind") or _FRAME_X[xs[0]]
    s = df["sigma_Pa" if "sigma_Pa" in cols else "sigma"].to_numpy(float)
    e = next((df[c].to_numpy(float) for c in ("sigma_err_Pa", "sigma_err") if c in cols), None)
    return _from_arrays((df[xs[0]].to_numpy(float), s, e), k, V0)


def as_datasets(data: Any, kind: str | None = None, V0: float | None = None) -> list[Dataset]:
    """Datasets from RelaxationData/SteadyData (or a list), arrays or a DataFrame.

    Arrays are ``(x, sigma)`` or ``(x, sigma, sigma_err)`` in SI: time s (or
    velocity m/s with ``kind="steady"``), stress Pa. *V0* (m/s) is given to
    relaxation arrays and frames.
    """
    if kind not in (None, "relaxation", "steady"):
        raise ParameterError(f"kind must be 'relaxation' or 'steady'; got {kind!r}")
    if isinstance(data, (RelaxationData, SteadyData)):
        return [data]
    if hasattr(data, "columns") and hasattr(data, "to_numpy"):
        return [_from_frame(data, kind, V0)]
    if isinstance(data, tuple) and data and not isinstance(data[0], (RelaxationData,
                                                                     SteadyData)):
        return [_from_arrays(data, kind or "relaxation", V0)]
    try:
        items = list(data)
    except TypeError:
        raise ParameterError("data must be a RelaxationData/SteadyData, a list of them, arrays "
                             f"(x, sigma[, sigma_err]) or a DataFrame; got "
                             f"{type(data).__name__}") from None
    if not items:
        raise ParameterError("data: no datasets given")
    for d in items:
        if not isinstance(d, (RelaxationData, SteadyData)):
            raise ParameterError("data must be RelaxationData/SteadyData objects "
                                 f"(softbond.inputs.data); got {type(d).__name__}")
    return items


def fill_V0(datasets: list[Dataset], V0: float | None, origin: str) -> list[Dataset]:
    """Give relaxation datasets without V0 the value *V0*, with a warning naming *origin*."""
    import dataclasses

    out = []
    for d in datasets:
        if d.kind == "relaxation" and d.V0 is None and V0 is not None:
            warnings.warn(f"{d.source}: no V0 in the data; using V0 = {V0:.4g} m/s from "
                          f"{origin}", SoftbondWarning, stacklevel=3)
            d = dataclasses.replace(d, V0=V0)
        out.append(d)
    for d in out:
        if d.kind == "relaxation" and d.V0 is None:
            raise DataFileError(f"{d.source}: relaxation data need V0 (pull velocity before the "
                                "stop): a '# V0 = 0.37 mm/s' comment, V0= when reading, or --V0")
    return out


class _Objective:
    """Weighted residuals of all datasets as a function of internal coordinates."""

    def __init__(self, datasets, space: _Space, fixed: dict[str, float]):
        self.datasets = datasets
        self.space = space
        self.fixed = fixed
        self.need_time = any(d.kind == "relaxation" for d in datasets)
        self.y = np.concatenate([d.sigma for d in datasets])
        w = [d.sigma_err if d.sigma_err is not None else np.ones(d.n) for d in datasets]
        self.w = np.concatenate(w)
        self.n = self.y.size
        self.nfev = 0
        #: called (no arguments) at each evaluation: a progress bar's update, or None
        self.on_evaluation = None
        self.rejections = 0
        self.last_rejection = ""
        rms = float(np.sqrt(np.mean((self.y / self.w) ** 2)))
        self.penalty = 1e3 * (rms + 1.0)

    @classmethod
    def from_parameters(cls, datasets, pars: Parameters) -> _Objective:
        """The objective over the free parameters of *pars*, the others fixed."""
        return cls(datasets, pars.space(), pars.fixed)

    def values(self, th: NDArray[np.float64]) -> dict[str, float]:
        v = dict(self.fixed)
        v.update(zip(self.space.names, self.space.to_external(th).tolist(), strict=True))
        return v

    def model(self, v: Mapping[str, float]) -> NDArray[np.float64]:
        p = StrongBondParams(**{n: v[n] for n in DIMENSIONLESS})
        s, V, t, _ = _scales(v, self.need_time)
        # one call of the friction law for all steady data, one relaxation path
        # shared by the stops where it can be
        steady = [d for d in self.datasets if d.kind == "steady"]
        relax = [d for d in self.datasets if d.kind != "steady"]
        if steady:
            F = np.asarray(steady_stress(np.concatenate([d.x / V for d in steady]), p),
                           dtype=np.float64)
        if relax:
            curves = iter(_relaxation_stress_hat([d.V0 / V for d in relax], p,
                                                 [d.x / t for d in relax]))
        out, off = [], 0
        for d in self.datasets:
            if d.kind == "steady":
                out.append(s * F[off:off + d.n])
                off += d.n
            else:
                out.append(s * next(curves))
        return np.concatenate(out)

    def __call__(self, th: NDArray[np.float64]) -> NDArray[np.float64]:
        self.nfev += 1
        if self.on_evaluation is not None:
            self.on_evaluation()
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

