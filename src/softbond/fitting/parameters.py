"""The fit's parameters: one :class:`Parameter` per name, gathered in :class:`Parameters`.

A parameter has a value, a flag saying whether the fit adjusts it, and
bounds, as in lmfit's ``Parameter(name, value, vary, min, max)``. The
optimiser works in internal coordinates (:class:`_Space`): ln(value) for
positive parameters, value/|initial value| for the others.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._checks import as_real
from ..errors import ParameterError
from ..inputs._pint import to_si
from ..inputs.params import StrongBondParams
from .model import _DESCRIPTIONS, _POSITIVE, _UNITS, DIMENSIONLESS, PARAMETER_NAMES, SCALES


@dataclass(frozen=True)
class Parameter:
    """One parameter of a fit.

    Attributes
    ----------
    name : str
        One of :data:`PARAMETER_NAMES`.
    value : float
        Value (initial for a free parameter); scales in SI (σ* Pa, V* m/s,
        t* s, K_b Pa/m), the others dimensionless.
    vary : bool
        True if the fit adjusts it.
    min, max : float
        Bounds of a free parameter (default 0 and inf).
    """

    name: str
    value: float
    vary: bool = False
    min: float = 0.0
    max: float = math.inf

    @property
    def log(self) -> bool:
        """True if the optimiser moves ln(value) (positive parameters)."""
        return (self.name in _POSITIVE or self.min > 0) and self.value > 0 and self.min >= 0

    @property
    def unit(self) -> str:
        """SI unit, or "" for a dimensionless parameter."""
        return _UNITS.get(self.name, ("", ""))[1]


class Parameters(Mapping[str, Parameter]):
    """An ordered, immutable set of :class:`Parameter` by name (free ones first)."""

    def __init__(self, items: Sequence[Parameter]) -> None:
        self._items = {p.name: p for p in items}

    def __getitem__(self, name: str) -> Parameter:
        return self._items[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"Parameters({list(self._items.values())!r})"

    @property
    def free(self) -> tuple[str, ...]:
        """Names of the parameters the fit adjusts."""
        return tuple(n for n, p in self._items.items() if p.vary)

    @property
    def fixed(self) -> dict[str, float]:
        """Values of the parameters held fixed."""
        return {n: p.value for n, p in self._items.items() if not p.vary}

    def valuesdict(self) -> dict[str, float]:
        """name -> value of every parameter (as lmfit's ``valuesdict``)."""
        return {n: p.value for n, p in self._items.items()}

    def with_values(self, values: Mapping[str, float]) -> Parameters:
        """A copy with new values for the named parameters."""
        return Parameters([replace(p, value=float(values[n])) if n in values else p
                           for n, p in self._items.items()])

    def space(self) -> _Space:
        """The optimiser's coordinates of the free parameters."""
        ps = [self._items[n] for n in self.free]
        return _Space(tuple(p.name for p in ps), tuple(p.log for p in ps),
                      tuple(1.0 if p.log else (abs(p.value) or 1.0) for p in ps),
                      tuple(p.min for p in ps), tuple(p.max for p in ps))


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


# -- building the set from fit()'s arguments ----------------------------------------

def _value(name: str, v: Any) -> float:
    if name in _UNITS:
        return to_si(v, _UNITS[name][0], name)
    return as_real(v, name, _DESCRIPTIONS[name])


def free_names(free: Any) -> tuple[str, ...]:
    """The free parameters' names from :func:`~softbond.fit`'s *free*: a
    comma-separated str or a list/tuple (or 1-D str array) of str; else
    ParameterError."""
    if isinstance(free, str):
        return tuple(f.strip() for f in free.split(",") if f.strip())
    if isinstance(free, np.ndarray) and free.ndim == 1 and free.dtype.kind == "U":
        free = free.tolist()
    if isinstance(free, (list, tuple)) and all(isinstance(f, str) for f in free):
        return tuple(free)
    got = "None" if free is None else f"{type(free).__name__} {free!r}"[:80]
    raise ParameterError("free (the parameters to fit) must be their names, a comma-separated "
                         f"str or a sequence of str such as ('sigma_star', 'u_ws'); got {got}")


def _check_names(free: Sequence[str] | str, values: Mapping[str, Any],
                 bounds: Mapping[str, Any]) -> tuple[str, ...]:
    free = free_names(free)
    if not free:
        raise ParameterError("free: name at least one parameter to fit")
    unknown = [n for n in free if n not in PARAMETER_NAMES]
    if unknown:
        raise ParameterError(f"free: unknown parameter(s) {', '.join(unknown)}; allowed: "
                             f"{', '.join(PARAMETER_NAMES)}")
    if len(set(free)) != len(free):
        raise ParameterError("free: a parameter is named twice")
    bad = sorted(set(values) - set(PARAMETER_NAMES))
    if bad:
        raise ParameterError(f"values: unknown parameter(s) {', '.join(bad)}; allowed: "
                             f"{', '.join(PARAMETER_NAMES)}")
    bad = sorted(set(bounds) - set(free))
    if bad:
        raise ParameterError(f"bounds given for {', '.join(bad)}, which are not free")
    return free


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
    if not lo < hi:
        raise ParameterError(f"bounds for {name}: lower {lo!r} must be < upper {hi!r}")
    if lo < 0:
        raise ParameterError(f"bounds for {name} ({_DESCRIPTIONS[name]}): lower {lo!r} is below "
                             "the parameter's range (>= 0)")
    return lo, hi


def build_parameters(free: Sequence[str] | str, params: StrongBondParams | None,
                     values: Mapping[str, Any] | None,
                     bounds: Mapping[str, Any] | None) -> tuple[Parameters, bool]:
    """The :class:`Parameters` of a fit from :func:`fit`'s arguments.

    Returns the set and whether σ* is free without an initial value (its
    initial value is then guessed from the data, see :func:`fit`).
    """
    values = dict(values or {})
    bounds = dict(bounds or {})
    free = _check_names(free, values, bounds)
    if params is None:
        params = StrongBondParams()
    if not isinstance(params, StrongBondParams):
        raise ParameterError(f"params must be a StrongBondParams; got {type(params).__name__}")
    vals: dict[str, float] = params.to_dict()
    for n, v in values.items():
        vals[n] = _value(n, v)
    if len([n for n in SCALES if n in vals or n in free]) == 4:
        raise ParameterError("sigma_star, V_star, t_star and K_b are tied by "
                             "t* = sigma*/(K_b V*); give (free or fixed) at most three")
    auto_sigma = "sigma_star" in free and "sigma_star" not in vals
    if auto_sigma:
        vals["sigma_star"] = 1.0
    missing = [n for n in free if n not in vals]
    if missing:
        raise ParameterError(f"free parameter(s) {', '.join(missing)} need an initial value")
    _check_fixed({n: v for n, v in vals.items() if n not in free}, params)
    items = []
    for n in free:
        lo, hi = _parse_bounds(n, bounds[n]) if n in bounds else (0.0, math.inf)
        items.append(Parameter(n, vals[n], True, lo, hi))
    items += [Parameter(n, vals[n]) for n in PARAMETER_NAMES if n in vals and n not in free]
    return Parameters(items), auto_sigma


def check_initial(pars: Parameters) -> None:
    """Initial values inside their bounds (never silently clipped), positive ones > 0."""
    for n in pars.free:
        p = pars[n]
        if not p.min <= p.value <= p.max:
            raise ParameterError(f"initial {n} = {p.value!r} is outside its bounds "
                                 f"[{p.min!r}, {p.max!r}]")
        if n in _POSITIVE and not p.value > 0:
            raise ParameterError(f"initial {n} ({_DESCRIPTIONS[n]}) must be > 0; got {p.value!r}")
        if not math.isfinite(p.value):  # a fit steps from it (t_wsw = inf only fixed)
            raise ParameterError(f"initial {n} ({_DESCRIPTIONS[n]}) must be finite for a free "
                                 f"parameter; got {p.value!r}")
