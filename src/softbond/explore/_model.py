"""What the explorer shows, computed without any dashboard library.

:func:`compute_views` turns one set of inputs (the six bond parameters,
V̂0, the velocity of the bond view, the quoted times and fractions) into
every curve and number the page shows: σ̂0(V̂) with its extrema and folds,
the quasi-steady relaxation after a stop (with the jump through a fold
where the library makes it), the bond fractions and the age distribution
at one velocity, and the numbers a paper quotes. The page only draws what
this returns, so the browser test can compare the drawn data with these
library calls, and :func:`views_csv` / :func:`inputs_toml` write exactly
what is shown. All quantities are dimensionless (docs/model.md's scales) unless
a name ends in an SI unit.
"""

from __future__ import annotations

import functools
import inspect
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, SoftbondError
from ..inputs.catalog import quantities
from ..inputs.config import dumps_config
from ..inputs.experiments import Experiment
from ..inputs.params import StrongBondParams
from ..inputs.physical import PhysicalSystem
from ..relaxation import RelaxationResult, relax
from ..steady import StressExtremum, steady_extrema, steady_state, steady_stress, survival_log

__all__ = [  # FIELDS too, made from the catalog when read
    "Field",
    "Fold",
    "Inputs",
    "Views",
    "compute_views",
    "fields",
    "inputs_toml",
    "relaxation_with_folds",
    "views_csv",
]


@dataclass(frozen=True)
class Field:
    """One input of the page: its range on the slider and its scale.

    ``low``/``high`` bound the slider only (the tested parameter box);
    a value typed into the box beside it may lie outside and is checked by
    the library, whose message the page shows.
    """

    name: str
    label: str
    low: float
    high: float
    log: bool
    default: float
    step: float = 0.01


#: The one input of the page that is no model quantity: the bond view's velocity.
V_BONDS = Field("V_bonds", "V̂ of the bond view", 1e-3, 1e3, True, 5.0)


def _field(q) -> Field:
    """The slider of a catalog row: its box (``soft``, the tested range), scale and start."""
    low, high = q.soft
    return Field(q.name, f"{q.symbol} ({q.description})", low, high, q.log,
                 q.default if q.default is not None else q.example, q.step)


def fields() -> tuple[Field, ...]:
    """The page's inputs, in the order shown: the catalog's rows with a slider
    box (the bond parameters, V̂0, κ; their boxes are docs/tour.md's tested
    ranges) and the bond view's velocity after V̂0."""
    rows = [q for q in quantities() if q.soft is not None and q.kind == "real"]
    bonds = [_field(q) for q in rows if q.group == "bonds"]
    rest = [_field(q) for q in rows if q.group != "bonds"]
    return (*bonds, *rest[:1], V_BONDS, *rest[1:])


def bond_fields() -> tuple[str, ...]:
    """The bond parameters among the page's inputs."""
    return tuple(q.name for q in quantities("bonds") if q.soft is not None)


def __getattr__(name: str):  # made from the catalog when read
    if name == "FIELDS":
        return fields()
    if name == "FIELD_BY_NAME":
        return {f.name: f for f in fields()}
    if name == "BOND_FIELDS":
        return bond_fields()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Velocities of the steady view (dimensionless): 1e-3 to 100, or to 3 V̂0 beyond.
V_MIN, V_MAX, V_POINTS = 1e-3, 100.0, 301


def velocity_grid(V0_hat: float) -> NDArray[np.float64]:
    """The steady view's velocities for pulling velocity *V0_hat*."""
    return np.geomspace(V_MIN, max(V_MAX, 3.0 * V0_hat), V_POINTS)


@dataclass(frozen=True)
class Inputs:
    """Everything the views depend on (dimensionless).

    Attributes
    ----------
    params : StrongBondParams
        The six bond parameters.
    V0_hat : float
        Pulling velocity before the stop, V0/V*.
    V_bonds : float
        Velocity of the bond-fraction and age view, V/V*.
    kappa : float
        κ = K_b/(M N0) = τ_w/t*, for the full model only.
    times : tuple of float
        Times t̂ at which σ̂c is quoted.
    fractions : tuple of float
        Fractions of σ̂0 whose times are quoted.
    system : PhysicalSystem or None
        Physical scales (σ*, V*, K_b) of the chosen preset, if any.
    name : str
        The preset the inputs started from.
    """

    params: StrongBondParams = field(default_factory=StrongBondParams)
    V0_hat: float = 5.0
    V_bonds: float = 5.0
    kappa: float = 1e-2
    times: tuple[float, ...] = (1.0, 5.0, 20.0)
    fractions: tuple[float, ...] = (0.5, 0.1)
    system: PhysicalSystem | None = None
    name: str = ""

    def experiment(self) -> Experiment:
        """The parameter file's content: params, scales and V̂0."""
        return Experiment(params=self.params, system=self.system, V0_hat=self.V0_hat,
                          name=self.name, note=f"written by softbond explore (from "
                          f"{self.name or 'custom'} parameters)")


def build_inputs(values: Mapping[str, float], *, times: Sequence[float] = (1.0, 5.0, 20.0),
                 fractions: Sequence[float] = (0.5, 0.1),
                 system: PhysicalSystem | None = None, name: str = "") -> Inputs:
    """Validated :class:`Inputs` from a mapping of field name to value.

    Raises
    ------
    ParameterError
        Naming the field and its allowed range (the library's own checks for
        the bond parameters and velocities).
    """
    params = StrongBondParams(**{k: values[k] for k in bond_fields()})
    labels = {f.name: f.label for f in fields()}
    out = {}
    for k in ("V0_hat", "V_bonds", "kappa"):
        v = values[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                math.isfinite(v) and v > 0):
            raise ParameterError(f"{k} ({labels[k]}) must be finite and > 0; "
                                 f"got {v!r}")
        out[k] = float(v)
    ts = tuple(float(t) for t in times)
    if not ts or any(not (math.isfinite(t) and t >= 0) for t in ts):
        raise ParameterError(f"times (t_hat at which sigma_c is quoted) must be finite and "
                             f">= 0; got {times!r}")
    fs = tuple(float(f) for f in fractions)
    if not fs or any(not 0 < f < 1 for f in fs):
        raise ParameterError(f"fractions (of sigma0) must lie in (0, 1); got {fractions!r}")
    return Inputs(params=params, times=ts, fractions=fs, system=system, name=name, **out)


def parse_list(text: str, what: str) -> tuple[float, ...]:
    """Numbers separated by commas or spaces, e.g. ``"1, 5, 20"``."""
    parts = [s for s in text.replace(",", " ").split() if s]
    try:
        vals = tuple(float(s) for s in parts)
    except ValueError:
        raise ParameterError(f"{what}: {text!r} is not a list of numbers "
                             "(e.g. '1, 5, 20')") from None
    if not vals:
        raise ParameterError(f"{what}: give at least one number")
    return vals


@dataclass(frozen=True)
class Fold:
    """A fold of σ̂0(V̂): the local minimum V̂_b and the velocity V̂_c < V̂_b on
    the lower rising branch with the same stress (docs/model.md, "Quasi-steady
    relaxation"); dimensionless."""

    V_b: float
    V_c: float
    sigma_hat: float


def folds(params: StrongBondParams, extrema: Sequence[StressExtremum]) -> list[Fold]:
    """Every fold of σ̂0(V̂): each local minimum with its partner V̂_c."""
    from scipy.optimize import brentq

    out = []
    for i, e in enumerate(extrema):
        if e.kind != "minimum" or i == 0 or extrema[i - 1].kind != "maximum":
            continue
        hi = math.log(extrema[i - 1].V_hat)
        lo = math.log(extrema[i - 2].V_hat) if i >= 2 else math.log(1e-12)

        def resid(u, s=e.sigma_hat):
            return float(steady_stress(math.exp(u), params)) - s

        if resid(lo) >= 0:  # no partner on the lower branch within the range searched
            continue
        out.append(Fold(e.V_hat, math.exp(brentq(resid, lo, hi, xtol=1e-12)), e.sigma_hat))
    return out


#: True once relax() can continue through a fold by a jump (branch "fold").
RELAX_JUMPS = "at_fold" in inspect.signature(relax).parameters


def relaxation_with_folds(V0_hat: float, params: StrongBondParams,
                          n: int = 400) -> tuple[RelaxationResult, tuple[Any, ...]]:
    """The quasi-steady relaxation, continued through folds where the library can.

    The one place the explorer depends on how :func:`softbond.relax` treats a
    fold: with ``at_fold="jump"`` available it returns the continued result
    and its jumps (objects with ``t_hat, sigma_hat, V_before, V_after``);
    otherwise the result ends in an ``"impasse"`` at the fold and there are
    no jumps.
    """
    if RELAX_JUMPS:
        r = relax(V0_hat, params, n=n, at_fold="jump")
        return r, tuple(getattr(r, "jumps", ()))
    return relax(V0_hat, params, n=n), ()


def _age_grid(v: float, p: StrongBondParams, n: int = 360) -> NDArray[np.float64]:
    """Ages from 0 to where the survival g(â) falls below e^-16; when t_wsw lies
    inside, a third of the points on the weak ages [0, t_wsw) and the rest on
    the strong ages (both sides of the density's jump at t_wsw)."""
    probe = np.concatenate([[0.0], np.geomspace(1e-4, 1e6, 500)])
    with np.errstate(over="ignore"):  # ln g = -inf far out is the right answer here
        lg = survival_log(v, probe, p)
    beyond = np.nonzero(lg < -16.0)[0]
    a_max = float(probe[beyond[0]]) if beyond.size else 1e6
    t = p.t_wsw
    if not (math.isfinite(t) and 0 < t < a_max):
        return np.linspace(0.0, a_max, n)
    return np.concatenate([np.linspace(0.0, np.nextafter(t, -np.inf), n // 3),
                           np.linspace(t, a_max, n - n // 3)])  # weak below t_wsw


@dataclass(frozen=True)
class Views:
    """Curves (named arrays per view) and the quoted numbers.

    Attributes
    ----------
    curves : dict of str to dict of str to ndarray
        ``curves[view]`` holds equal-length columns; views ``steady``
        (V_hat, sigma_hat, bonds, weak_bonds, strong_bonds), ``relax``
        (t_hat, sigma_hat, V_hat), ``age`` (a_hat, n_weak, n_strong).
    marks : dict of str to dict of str to ndarray
        Points drawn on top: ``extrema``, ``folds``, ``jumps``, ``V0``,
        ``V_bonds``.
    numbers : list of (label, value, unit or "")
        What a paper quotes, in the order shown (value None: does not exist).
    message : str
        How the relaxation ended (the library's sentence).
    inputs : Inputs
    """

    curves: dict[str, dict[str, NDArray[np.float64]]]
    marks: dict[str, dict[str, NDArray[np.float64]]]
    numbers: list[tuple[str, float | str | None, str]]
    message: str
    inputs: Inputs


def _quoted(r: RelaxationResult, inp: Inputs) -> list[tuple[str, Any, str]]:
    rows: list[tuple[str, Any, str]] = []
    for t in inp.times:
        try:
            rows.append((f"σ̂c(t̂ = {t:g})", float(r.sigma_at(t)), ""))
        except SoftbondError:
            rows.append((f"σ̂c(t̂ = {t:g})", None, ""))
    for f in inp.fractions:
        try:
            rows.append((f"t̂ to {f:g} σ̂0", float(r.time_to_fraction(f)), ""))
        except SoftbondError:
            rows.append((f"t̂ to {f:g} σ̂0", None, ""))
    return rows


def _numbers(inp: Inputs, r: RelaxationResult, fl: list[Fold], jumps, st_b) -> list:
    p = inp.params
    rows: list[tuple[str, Any, str]] = [
        ("σ̂0(V̂0)", r.sigma0_hat, ""),
        ("c = lim σ̂0/V̂ (decay time)", r.decay_constant, ""),
        ("C (tail σ̂c ≈ C e^(−t̂/c))", r.tail_amplitude if r.event != "runaway" else None, ""),
        ("u_s = u_w/u_ws", p.u_s, ""),
    ]
    rows += _quoted(r, inp)
    rows.append(("relaxation", r.event, ""))
    for i, j in enumerate(jumps):
        rows += [(f"jump {i + 1}: t̂", float(j.t_hat), ""),
                 (f"jump {i + 1}: V̂_b → V̂_c", f"{j.V_before:.5g} → {j.V_after:.5g}", "")]
    if not jumps and r.event == "impasse":
        rows.append(("fold reached at t̂", r.event_t_hat, ""))
    for i, f in enumerate(fl):
        rows += [(f"fold {i + 1}: V̂_b", f.V_b, ""), (f"fold {i + 1}: V̂_c", f.V_c, ""),
                 (f"fold {i + 1}: σ̂0(V̂_b)", f.sigma_hat, "")]
    rows += [(f"N/N0 at V̂ = {inp.V_bonds:.4g}", float(st_b.bonds[0]), ""),
             (f"N_s/N0 at V̂ = {inp.V_bonds:.4g}", float(st_b.strong_bonds[0]), "")]
    s = inp.system
    if s is not None:
        rows += [("σ*", s.sigma_star, "Pa"), ("V*", s.V_star, "m/s")]
        if s.K_b is not None:
            rows += [("K_b", s.K_b, "Pa/m"), ("t* = σ*/(K_b V*)", s.t_star, "s")]
        rows += [("V0 = V̂0 V*", inp.V0_hat * s.V_star, "m/s"),
                 ("σ0 = σ̂0 σ*", r.sigma0_hat * s.sigma_star, "Pa")]
        if s.K_b is not None:
            rows.append(("c t* (decay time)", r.decay_constant * s.t_star, "s"))
        if s.has_kappa:
            rows.append(("κ of this system", s.kappa, ""))
    return rows


@functools.lru_cache(maxsize=32)
def _steady_part(p: StrongBondParams, v_max: float):
    """Steady curve, extrema and folds (cached: a move of V̂0 within the grid,
    of V̂ of the bond view or of κ does not recompute them)."""
    grid = np.geomspace(V_MIN, v_max, V_POINTS)
    st = steady_state(grid, p)
    ext = steady_extrema(p, V_range=(float(grid[0]), float(grid[-1])))
    fl = folds(p, ext)
    curve = {"V_hat": st.V_hat, "sigma_hat": st.sigma_hat, "bonds": st.bonds,
             "weak_bonds": st.weak_bonds, "strong_bonds": st.strong_bonds}
    extrema = {"V_hat": np.array([e.V_hat for e in ext], float),
               "sigma_hat": np.array([e.sigma_hat for e in ext], float)}
    fold_marks = {"V_b": np.array([f.V_b for f in fl], float),
                  "V_c": np.array([f.V_c for f in fl], float),
                  "sigma_hat": np.array([f.sigma_hat for f in fl], float)}
    return curve, extrema, fold_marks, tuple(fl)


@functools.lru_cache(maxsize=32)
def _relax_part(V0_hat: float, p: StrongBondParams):
    """The relaxation, its curve and its fold marks (cached)."""
    r, jumps = relaxation_with_folds(V0_hat, p)
    if jumps:
        jt = np.array([j.t_hat for j in jumps], float)
        js = np.array([j.sigma_hat for j in jumps], float)
    elif r.event == "impasse":
        jt, js = np.array([r.event_t_hat]), np.array([float(r.sigma_hat[-1])])
    else:
        jt = js = np.empty(0)
    curve = {"t_hat": r.t_hat, "sigma_hat": r.sigma_hat, "V_hat": r.V_hat}
    v0 = {"V_hat": np.array([V0_hat]), "sigma_hat": np.array([r.sigma0_hat])}
    return r, jumps, curve, {"t_hat": jt, "sigma_hat": js}, v0


@functools.lru_cache(maxsize=32)
def _bond_part(V_bonds: float, p: StrongBondParams):
    """Bond fractions and age densities at one velocity (cached)."""
    st_b = steady_state(np.array([V_bonds]), p)
    ages = _age_grid(V_bonds, p)
    n_w, n_s = st_b.age_density(ages)
    mark = {"V_hat": np.array([V_bonds]), "bonds": st_b.bonds,
            "strong_bonds": st_b.strong_bonds}
    return st_b, {"a_hat": ages, "n_weak": n_w[0], "n_strong": n_s[0]}, mark


def compute_views(inp: Inputs) -> Views:
    """All curves and numbers of the page for *inp* (about 5 ms; the parts that
    do not depend on the input that moved come from a cache, and are then
    the same array objects as before)."""
    p = inp.params
    steady, extrema, fold_marks, fl = _steady_part(p, float(velocity_grid(inp.V0_hat)[-1]))
    r, jumps, relax_curve, jump_marks, v0 = _relax_part(inp.V0_hat, p)
    st_b, age, bond_mark = _bond_part(inp.V_bonds, p)
    curves = {"steady": steady, "relax": relax_curve, "age": age}
    marks = {"extrema": extrema, "folds": fold_marks, "jumps": jump_marks, "V0": v0,
             "V_bonds": bond_mark}
    return Views(curves=curves, marks=marks, numbers=_numbers(inp, r, list(fl), jumps, st_b),
                 message=r.message, inputs=inp)


#: Axis names of each view's columns in the CSV.
_CSV_VIEWS = (("steady", "V_hat", ("sigma_hat", "bonds", "weak_bonds", "strong_bonds")),
              ("relax", "t_hat", ("sigma_hat", "V_hat")),
              ("age", "a_hat", ("n_weak", "n_strong")))


def views_csv(views: Views) -> str:
    """What the page shows, as CSV in long format ``view,x_name,x,y_name,y``
    (17 significant digits), after ``#`` lines with the parameters and the
    quoted numbers."""
    inp = views.inputs
    buf = io.StringIO()
    buf.write("# softbond explore: the curves shown (dimensionless; docs/model.md scales)\n")
    vals = ", ".join(f"{k} = {v!r}" for k, v in inp.params.to_dict().items())
    buf.write(f"# {vals}, V0_hat = {inp.V0_hat!r}, V_bonds = {inp.V_bonds!r}\n")
    for label, value, unit in views.numbers:
        buf.write(f"# {label}: {value if value is not None else 'n/a'}"
                  f"{' ' + unit if unit else ''}\n")
    buf.write("view,x_name,x,y_name,y\n")
    for view, xname, ynames in _CSV_VIEWS:
        cols = views.curves[view]
        for yname in ynames:
            for x, y in zip(cols[xname], cols[yname], strict=True):
                buf.write(f"{view},{xname},{float(x)!r},{yname},{float(y)!r}\n")
    return buf.getvalue()


def inputs_toml(inp: Inputs) -> str:
    """The current parameters as a parameter file for the CLI (``--params``);
    :func:`softbond.load_config` reads it back to the same values."""
    text = dumps_config(inp.experiment())
    return (text + f"\n# the explorer's time-dependent-model stiffness (not read by --params; "
            f"use kappa = ... in a protocol file)\n# kappa = {inp.kappa!r}\n")
