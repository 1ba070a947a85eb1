"""Sweep specs: the TOML format parsed into a :class:`SweepSpec`, and plot-slice options.

See :func:`parse_spec` for the format. Every error is a ConfigError naming
the file and the key.
"""

from __future__ import annotations

import itertools
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..dynamics import DEFAULT_DT
from ..dynamics.holdslide import default_reslide_duration
from ..errors import ParameterError, SoftbondError
from ..inputs import _toml
from ..inputs._tables import (
    Key,
    check_keys,
    deprecated,
    fail,
    number,
    numbers_list,
    read_bonds,
    read_table,
    table,
    time_key,
)
from ..inputs.catalog import KAPPA_MAX, sweep_axes
from ..inputs.experiments import experiment
from ..inputs.params import StrongBondParams, preset, preset_names
from ..steady import steady_state
from .types import (
    _CHUNK_SECONDS,
    _COST_CHEAP,
    _COST_HOLD,
    _COST_HOLD_PER_T,
    _COST_RELAX,
    _COST_RESLIDE_LIFETIME,
    _COST_STEADY_PER_V,
    _MIN_CHUNK_SECONDS,
    _MIN_CHUNKS,
    _NEEDS_PATH,
    _RELAX_OUTPUTS,
    _RESLIDE_DEFAULT,
    _RESLIDE_OUTPUTS,
    _STEADY_OUTPUTS,
    MAX_AXIS_POINTS,
    Axis,
    RelaxationQuery,
    ReslideQuery,
    SteadyQuery,
    SweepSpec,
    axis_names,
    param_axes,
)

_POSITIVE = {"positive": True}
_TOP = ("preset", "sweep", "bonds", "fixed", "grid", "quantities", "plot")
SWEEP = (Key("title", "string", default=""), Key("chunk_size", "integer", ranges={"lo": 1}))
def fixed_keys() -> tuple[Key, ...]:
    """The ``[fixed]`` keys that are not bond parameters: V0 = V0/V* and kappa
    (and any other sweepable catalog quantity), with the catalog's ranges."""
    return tuple(_range_key(a, q) for a, q in sweep_axes().items() if q.group != "bonds")


def _range_key(axis: str, q) -> Key:
    ranges = {"lo": q.lo, "hi": q.hi, "lo_open": q.lo_open, "hi_open": q.hi_open,
              "finite": q.finite}
    return Key(axis, what=f"{q.description}, dimensionless", ranges=ranges)
STEADY = (Key("V_hat", "numbers", required=True,
              what="the sliding velocities V/V* to evaluate at", ranges=_POSITIVE),
          Key("outputs", "any"))
RELAXATION = (Key("outputs", "any"), Key("times", "numbers", default=(),
                                         ranges={"allow_empty": True, "distinct": True}),
              Key("fractions", "numbers", default=(),
                  ranges={"allow_empty": True, "distinct": True}),
              Key("t_end", ranges=_POSITIVE))
RESLIDE = (Key("V_hat", required=True, ranges=_POSITIVE,
               what="the sliding velocity V/V* before and after each hold"),
           *(Key(k, "any") for k in ("hold_times", "hold_times_relax", "reslide_duration",
                                     "reslide_duration_relax")),
           Key("dt", default=DEFAULT_DT, ranges=_POSITIVE), Key("outputs", "any"))
PLOT = (*(Key(k, "string", what="a name") for k in ("variable", "x", "y")),
        Key("select", "table", what="{ dim = value }"))


def _parse_axis(source: str, name: str, value: Any) -> Axis:
    key = f"grid.{name}"
    if isinstance(value, list):
        values, spacing = numbers_list(source, key, value), "list"
    elif isinstance(value, dict):
        if len(value) != 1 or next(iter(value)) not in ("linear", "log"):
            raise fail(source, key, "a range is { linear = [start, stop, num] } or "
                                    "{ log = [start, stop, num] }")
        spacing, rng = next(iter(value.items()))
        key = f"{key}.{spacing}"
        if not (isinstance(rng, list) and len(rng) == 3):
            raise fail(source, key, f"must be [start, stop, num]; got {rng!r}")
        start = number(source, f"{key}[0]", rng[0], positive=spacing == "log")
        stop = number(source, f"{key}[1]", rng[1], positive=spacing == "log")
        num = rng[2]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_AXIS_POINTS:
            raise fail(source, f"{key}[2]", f"num must be an integer from 1 to "
                                            f"{MAX_AXIS_POINTS}; got {num!r}")
        with np.errstate(over="ignore", invalid="ignore"):
            arr = np.linspace(start, stop, num) if spacing == "linear" \
                else np.geomspace(start, stop, num)
        if not np.all(np.isfinite(arr)):  # stop - start beyond the float range
            raise fail(source, key, f"the range from {start!r} to {stop!r} overflows the "
                                    "floating-point range")
        values = tuple(float(v) for v in arr)
    else:
        raise fail(source, key, "must be a list of values or a range table "
                                "({ linear = [start, stop, num] } or { log = [...] }); "
                                "single values belong in [fixed]")
    if len(set(values)) != len(values):
        raise fail(source, key, "values must be distinct")
    return Axis(name, values, spacing)


def parse_spec(text: str, source: str = "<spec>") -> SweepSpec:
    """Parse a sweep spec from TOML text.

    The format::

        [sweep]                      # optional
        title = "c over u_s and t_wsw"
        chunk_size = 200             # grid points per task (default: automatic)

        preset = "base"              # optional starting parameter set

        [bonds]                      # bond parameters shared by every point, as in
        gamma_hat = 0.1895           # parameter files: u_w u_ws u_s t_wsw tau_ws lambda_ws
                                     # gamma_hat
        [fixed]                      # other values shared by every point
        V0 = 5.0                     # pulling velocity V0/V* (relaxation)
        kappa = 0.1                  # stiffness ratio K_b/(M N0) (re-slide)

        [grid]                       # one dimension per key, in this order
        u_s = { log = [0.1, 1.0, 100] }       # geometric: start, stop, num
        t_wsw = { linear = [1.0, 3.0, 100] }  # linear: start, stop, num
        lambda_ws = [1.0, 2.0, 4.0]           # explicit values

        [quantities.steady]
        V_hat = [0.5, 5.0, 14.0]
        outputs = ["sigma_hat", "bonds", "weak_bonds", "strong_bonds"]  # default: all

        [quantities.relaxation]
        outputs = ["decay_constant", "sigma0_hat", "sigma_c", "time_to_fraction",
                   "event", "event_t_hat", "tail_amplitude"]
        times = [1.0, 5.0, 20.0]     # t/t* for sigma_c
        fractions = [0.5, 0.1]       # of sigma0, for time_to_fraction
        t_end = 50.0                 # optional: end of the solved path

        [quantities.reslide]         # slide-hold-slide; needs kappa (fixed or grid)
        V_hat = 1.0                  # sliding velocity before and after each hold
        hold_times = [1.0, 10.0, 100.0]   # tau_w ... or hold_times_relax (t/t*)
        reslide_duration = 60.0      # optional, tau_w (or reslide_duration_relax)
        dt = 0.02                    # optional resolution of simulate (default 0.01)
        outputs = ["peak_sigma_hat", "peak_minus_steady", "interior_peak",
                   "reslide_event"]  # default; also peak_delay_t_hat,
                                     # hold_end_sigma_hat, hold_end_strong_bonds

    All values are dimensionless. A parameter is either fixed (in ``[bonds]``
    or ``[fixed]``) or a grid axis, not both; the old spelling of bond
    parameters and the preset in ``[fixed]`` (``fixed.u_w``, ``fixed.preset``)
    is still read, with a SoftbondWarning; ``u_ws`` and ``u_s`` are
    alternatives. Relaxation outputs default to ``decay_constant``,
    ``sigma0_hat`` and ``event``, plus ``sigma_c`` if ``times`` is given and
    ``time_to_fraction`` if ``fractions`` is; ``event`` is always included when
    an output needs the relaxation path. Re-slide outputs have a ``hold_time``
    dimension (its coordinates as given, in τ_w or, for ``hold_times_relax``,
    in κ t̂ = t/t*, divided by each point's κ for the simulation);
    ``reslide_event`` is always included. An optional ``[plot]`` table
    (``variable``, ``x``, ``y``, ``select = { dim = value }``) names the slice
    ``--plot`` draws.

    Parameters
    ----------
    text : str
        The TOML text.
    source : str
        Name used in error messages (the file name).

    Returns
    -------
    SweepSpec

    Raises
    ------
    ConfigError
        Naming *source* and the offending key.
    """
    doc = _toml.loads(text, source)
    check_keys(source, "", doc, _TOP)
    sweep = read_table(source, "sweep", doc.get("sweep", {}), SWEEP)
    fixed_in, written = _fixed_values(source, doc)
    grid_in = table(source, "grid", doc.get("grid", {}))
    base, fixed = _parse_fixed(source, fixed_in, grid_in, written)
    axes = _parse_grid(source, grid_in, base)
    steady, relaxation, reslide = _parse_quantities(
        source, table(source, "quantities", doc.get("quantities", {})), fixed_in, grid_in)
    n_points = math.prod(len(a) for a in axes)
    chunk = sweep.get("chunk_size")
    if chunk is None:
        chunk = _default_chunk_size(n_points, steady, relaxation,
                                    _reslide_cost(reslide, axes, base, fixed))
    spec = SweepSpec(axes=axes, base=base, fixed=fixed, steady=steady, relaxation=relaxation,
                     chunk_size=int(chunk), title=sweep["title"], source=source, text=text,
                     reslide=reslide)
    if "plot" in doc:
        plot_options(spec, doc["plot"])  # validate now, not after the computation
    return spec


def _fixed_values(source: str, doc: Mapping[str, Any]
                  ) -> tuple[dict[str, Any], dict[str, str]]:
    """The preset, ``[bonds]`` and ``[fixed]`` values in one dict (as before
    ``[bonds]``), and key -> the dotted path it was written at; bond
    parameters or the preset in ``[fixed]`` are the old spelling, read with
    a deprecation warning."""
    fixed_in = table(source, "fixed", doc.get("fixed", {}))
    bonds_in = table(source, "bonds", doc.get("bonds", {}))
    check_keys(source, "bonds", bonds_in, param_axes())
    check_keys(source, "fixed", fixed_in, ("preset", *axis_names()))
    out: dict[str, Any] = {}
    if "preset" in doc:
        out["preset"] = doc["preset"]
    for key, value in fixed_in.items():
        new = "preset" if key == "preset" else f"bonds.{key}" if key in param_axes() else None
        if new is None:
            out[key] = value
            continue
        if key in out or key in bonds_in:
            raise fail(source, f"fixed.{key}", f"is also given as {new}; give it in one place")
        deprecated(source, f"fixed.{key}", new)
        out[key] = value
    out.update(bonds_in)
    written = {k: _where(k) for k in out}
    written.update({k: f"fixed.{k}" for k in fixed_in})
    return out, written


def _where(key: str) -> str:
    """The dotted path of a fixed value: preset, bonds.u_w or fixed.V0."""
    return key if key == "preset" else f"bonds.{key}" if key in param_axes() \
        else f"fixed.{key}"


def _parse_fixed(source: str, fixed_in: dict[str, Any], grid_in: dict[str, Any],
                 written: Mapping[str, str]) -> tuple[StrongBondParams, dict[str, Any]]:
    """The base parameters and the fixed values, checked against ``[grid]``."""
    names = axis_names()
    check_keys(source, "grid", grid_in, names)
    if not grid_in:
        raise fail(source, "grid", f"give at least one axis ({', '.join(names)})")
    for name in grid_in:
        if name in fixed_in:
            raise fail(source, f"grid.{name}", f"is also given as {written[name]}; give it "
                                               "in one place")
    given = set(grid_in) | set(fixed_in)
    if {"u_ws", "u_s"} <= given:
        key = "grid.u_s" if "u_s" in grid_in else written["u_s"]
        raise fail(source, key, "give u_ws or u_s, not both")

    name = fixed_in.get("preset")
    if name is not None and (not isinstance(name, str) or name not in preset_names()):
        raise fail(source, written["preset"],
                   f"unknown preset {name!r}; available: {', '.join(preset_names())}")
    bond_axes = param_axes()
    others = read_table(source, "fixed", {k: v for k, v in fixed_in.items()
                                          if k not in bond_axes and k != "preset"},
                        fixed_keys())
    values, base = read_bonds(source, "bonds", {k: v for k, v in fixed_in.items()
                                                if k in bond_axes},
                              preset(name) if name else StrongBondParams())
    fixed = {**({"preset": name} if name else {}), **values, **others}
    return base, {k: fixed[k] for k in fixed_in if k in fixed}


def _parse_grid(source: str, grid_in: dict[str, Any], base: StrongBondParams
                ) -> tuple[Axis, ...]:
    """The grid axes, each value checked on its own against *base*."""
    axes = tuple(_parse_axis(source, n, v) for n, v in grid_in.items())
    bond_axes = param_axes()
    for axis in axes:  # each value must be valid on its own (the ranges are independent)
        for v in axis.values:
            if axis.name not in bond_axes:  # V0, kappa: their catalog rows' ranges
                q = sweep_axes()[axis.name]
                try:
                    q.check(v)
                except ParameterError as exc:
                    extra = " (a stiffer block is rigid)" if q.name == "kappa" \
                        and v > KAPPA_MAX else ""
                    raise fail(source, f"grid.{axis.name}", f"values {exc.reason}{extra}",
                               v) from None
                continue
            try:
                if axis.name == "u_s" and "u_w" in grid_in:
                    base.replace(u_s=v)
                else:
                    base.replace(**{axis.name: v})
            except ParameterError as exc:
                raise fail(source, f"grid.{axis.name}", str(exc)) from None

    return axes


def _require(given, name: str, source: str, fixed_in, need: str) -> None:
    """ParameterError naming [fixed].*name* unless it is among the *given* axes or
    fixed values (*need*: what asks for it)."""
    if name not in given:
        raise fail(source, f"fixed.{name}", f"missing: {need} (in [fixed] or [grid])"
                   + _preset_hint(fixed_in.get("preset"), name))


def _preset_hint(name: Any, key: str) -> str:
    """How the preset *name*'s experiment gives the missing *key* (V0, or kappa from
    its block), as the end of the message; "" if it does not."""
    if not isinstance(name, str) or name not in preset_names():
        return ""
    exp = experiment(name)
    if key == "kappa":
        system = exp.system
        value = system.kappa if system is not None and system.has_kappa else None
        how = "from its block: tau_w/t*"
    else:
        value, how = exp.V0_hat, "its experiment's pulling velocity"
    if value is None:
        return ""
    return f"; preset {name!r} has {key} = {value!r} ({how}): add it to [fixed]"


def _parse_quantities(source: str, quantities: dict[str, Any], fixed_in: dict[str, Any],
                      grid_in: dict[str, Any]):
    """The steady, relaxation and re-slide queries (None where not requested)."""
    given = set(grid_in) | set(fixed_in)
    check_keys(source, "quantities", quantities, ("steady", "relaxation", "reslide"))
    if not quantities:
        raise fail(source, "quantities", "name at least one of [quantities.steady], "
                                          "[quantities.relaxation], [quantities.reslide]")
    steady = None
    if "steady" in quantities:
        q = read_table(source, "quantities.steady", quantities["steady"], STEADY)
        outs = _outputs(source, "quantities.steady.outputs", q.get("outputs"),
                        tuple(_STEADY_OUTPUTS), tuple(_STEADY_OUTPUTS))
        steady = SteadyQuery(q["V_hat"], outs)
    relaxation = None
    if "relaxation" in quantities:
        relaxation = _parse_relaxation(source, quantities["relaxation"])
        _require(given, "V0", source, fixed_in,
                 "the relaxation needs the pulling velocity V0/V*")
    reslide = None
    if "reslide" in quantities:
        reslide = _parse_reslide(source, quantities["reslide"])
        _require(given, "kappa", source, fixed_in,
                 "the re-slide needs the stiffness ratio kappa = K_b/(M N0)")
    elif "kappa" in given:
        key = "grid.kappa" if "kappa" in grid_in else "fixed.kappa"
        raise fail(source, key, "no requested quantity depends on kappa (only "
                                "[quantities.reslide] does)")
    if "V0" in grid_in and relaxation is None:
        raise fail(source, "grid.V0", "no requested quantity depends on V0 "
                                      "(only [quantities.relaxation] does)")
    return steady, relaxation, reslide


def _outputs(source, key, value, allowed, default) -> tuple[str, ...]:
    if value is None:
        return default
    if not isinstance(value, list) or not value:
        raise fail(source, key, f"must be a non-empty list of names ({', '.join(allowed)})")
    for v in value:
        if v not in allowed:
            raise fail(source, key, f"unknown output {v!r}; allowed: {', '.join(allowed)}")
    if len(set(value)) != len(value):
        raise fail(source, key, "names must be distinct")
    return tuple(value)


def _parse_relaxation(source: str, value: Any) -> RelaxationQuery:
    sec = "quantities.relaxation"
    q = read_table(source, sec, value, RELAXATION)
    times, fractions, t_end = q["times"], q["fractions"], q.get("t_end")
    if any(t < 0 for t in times):
        raise fail(source, f"{sec}.times", "times t/t* must be >= 0")
    if any(not 0 < f < 1 for f in fractions):
        raise fail(source, f"{sec}.fractions", "fractions of sigma0 must be in (0, 1)")
    default = ["decay_constant", "sigma0_hat", "event"]
    if times:
        default.append("sigma_c")
    if fractions:
        default.append("time_to_fraction")
    outs = list(_outputs(source, f"{sec}.outputs", q.get("outputs"), tuple(_RELAX_OUTPUTS),
                         tuple(default)))
    if "sigma_c" in outs and not times:
        raise fail(source, f"{sec}.times", "missing: output sigma_c needs times t/t*")
    if "time_to_fraction" in outs and not fractions:
        raise fail(source, f"{sec}.fractions",
                   "missing: output time_to_fraction needs fractions of sigma0")
    if any(o in _NEEDS_PATH for o in outs) and "event" not in outs:
        outs.append("event")  # masked values need their explanation
    return RelaxationQuery(tuple(outs), times, fractions, t_end)


def _parse_reslide(source: str, value: Any) -> ReslideQuery:
    sec = "quantities.reslide"
    checked = read_table(source, sec, value, RESLIDE)
    q = dict(value)
    v, dt = checked["V_hat"], checked["dt"]
    hk = time_key(source, sec, q, "hold_times", required=True)
    holds = numbers_list(source, f"{sec}.{hk}", q[hk], positive=True, distinct=True)
    rk = time_key(source, sec, q, "reslide_duration", required=False)
    re = number(source, f"{sec}.{rk}", q[rk], positive=True) if rk else None
    outs = list(_outputs(source, f"{sec}.outputs", q.get("outputs"), tuple(_RESLIDE_OUTPUTS),
                         _RESLIDE_DEFAULT))
    if "reslide_event" not in outs:
        outs.append("reslide_event")  # masked values need their explanation
    return ReslideQuery(v, holds, tuple(outs), relax_units=hk.endswith("_relax"),
                        reslide_duration=re,
                        reslide_relax_units=bool(rk) and rk.endswith("_relax"), dt=dt)


def _reslide_cost(q: ReslideQuery | None, axes: Sequence[Axis], base: StrongBondParams,
                  fixed: Mapping[str, Any]) -> float:
    """Rough seconds per grid point of a slide-hold-slide query (0 if none).

    The largest estimate over the corners of the grid (each axis at its
    smallest and largest value), so that the most expensive chunks stay
    near the target length. Per hold, with r = 0.01/dt::

        _COST_HOLD r + _COST_RESLIDE_LIFETIME r² T_re/(u_s tau_ws)
        + _COST_HOLD_PER_T r t_h

    with T_re the re-slide duration (default ``max(20, 3 sigma0/(kappa V))``
    as in slide_hold_slide), all in τ_w.
    """
    if q is None:
        return 0.0
    ranges = [(a.name, sorted({min(a.values), max(a.values)})) for a in axes
              if a.name != "V0"]
    r = 0.01 / q.dt
    worst = 0.0
    for combo in itertools.product(*(vals for _, vals in ranges)):
        values = dict(zip((n for n, _ in ranges), combo, strict=True))
        kappa = float(values.pop("kappa", fixed.get("kappa", 1.0)))
        if "u_w" in values and "u_s" in fixed:
            values["u_s"] = fixed["u_s"]
        # only an estimate: extreme but valid values (kappa * V_hat or u_s * tau_ws
        # rounding to 0, hold times overflowing) give an infinite cost, not an error,
        # and a corner where the steady state cannot be computed (a stress beyond
        # the largest double, bonds that never rupture at rest) is skipped
        try:
            p = base.replace(**values) if values else base
            sigma0 = float(steady_state(q.V_hat, p).sigma_hat)
        except (SoftbondError, ArithmeticError):
            continue
        try:
            holds, re = q.inputs(kappa)
        except SoftbondError:  # a hold time beyond the float range in tau_w
            worst = math.inf
            continue
        # np.errstate (thread-local) around this arithmetic only, which calls no
        # library code: no warnings filters swapped (not thread-safe)
        with np.errstate(all="ignore"):
            if re is None:
                re = default_reslide_duration(sigma0, q.V_hat, kappa)
            rate = p.strong_rest_rate
            lifetime = (1.0 / rate if rate > 0 else math.inf) if math.isfinite(p.t_wsw) \
                else 1.0
            cost = holds.size * (_COST_HOLD * r
                                 + _COST_RESLIDE_LIFETIME * r * r * re * lifetime) \
                + _COST_HOLD_PER_T * r * float(np.sum(holds))
        if not math.isnan(cost):
            worst = max(worst, cost)
    return worst if worst > 0 else len(q.hold_times) * _COST_HOLD * r


def _point_cost(steady: SteadyQuery | None, relaxation: RelaxationQuery | None,
                reslide_cost: float = 0.0) -> float:
    """Rough seconds of one core per grid point."""
    cost = _COST_CHEAP + reslide_cost
    if steady is not None:
        cost += _COST_STEADY_PER_V * len(steady.V_hat)
    if relaxation is not None and relaxation.needs_path:
        cost += _COST_RELAX
    return cost


def _default_chunk_size(n_points: int, steady: SteadyQuery | None,
                        relaxation: RelaxationQuery | None, reslide_cost: float = 0.0) -> int:
    cost = _point_cost(steady, relaxation, reslide_cost)
    by_time = max(1, int(_CHUNK_SECONDS / cost))
    worth = n_points * cost / _MIN_CHUNK_SECONDS  # chunks of _MIN_CHUNK_SECONDS it holds
    n_chunks = _MIN_CHUNKS if worth >= _MIN_CHUNKS else 2 ** int(math.log2(max(worth, 1.0)))
    by_count = max(1, -(-n_points // n_chunks))
    return min(by_time, by_count)


def estimate_seconds(spec: SweepSpec) -> float:
    """Rough CPU time of the whole sweep on one core, s.

    The number of grid points times a per-point cost: measured constants
    for the steady state (per velocity), a relaxation path, and for
    slide-hold-slide the largest estimate over the grid's corners (see
    ``_reslide_cost``); good to within a factor of about 2-3 on this
    model's usual ranges. Divide by the workers for the wall time.
    """
    per_point = _point_cost(spec.steady, spec.relaxation,
                            _reslide_cost(spec.reslide, spec.axes, spec.base, spec.fixed))
    return spec.n_points * per_point


def load_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read and parse a sweep spec file (TOML); see :func:`parse_spec`.

    Raises
    ------
    ConfigError
        If the file cannot be read or is malformed (names the file and key).
    """
    return parse_spec(_toml.read_text(path, "spec file"), source=str(path))


@dataclass(frozen=True)
class PlotOptions:
    """A 2-D slice to draw: variable, x and y dimensions, other dims fixed."""

    variable: str
    x: str
    y: str
    select: dict[str, float]


def plot_options(spec: SweepSpec, table: Mapping[str, Any] | None = None, *,
                 variable: str | None = None, x: str | None = None, y: str | None = None,
                 select: Mapping[str, float] | None = None) -> PlotOptions:
    """Resolve and check the slice to plot against the spec's outputs.

    Keyword arguments override the spec's ``[plot]`` table (keys
    ``variable``, ``x``, ``y``, ``select``). Defaults: the first output
    variable, the first two grid axes with more than one value, every other
    dimension at its first coordinate.

    Raises
    ------
    ConfigError
        If a name is not an output variable or a dimension of it.
    """
    src = spec.source
    table = read_table(src, "plot", {} if table is None else table, PLOT)
    variables = spec.variables()
    var = variable or table.get("variable") or next(iter(variables))
    if var not in variables:
        raise fail(src, "plot.variable",
                   f"unknown variable {var!r}; outputs: {', '.join(variables)}")
    dims = [*spec.dims, *variables[var]]
    sizes = {**dict(zip(spec.dims, spec.shape, strict=True)),
             **{k: len(v) for k, v in spec.extra_coords().items()}}
    free = [d for d in dims if sizes[d] > 1]
    xx = x or table.get("x")
    yy = y or table.get("y")
    if xx is None:
        xx = next((d for d in free if d != yy), None)
    if yy is None:
        yy = next((d for d in free if d != xx), None)
    for key, d in (("x", xx), ("y", yy)):
        if d is None:
            raise fail(src, f"plot.{key}", f"{var} has fewer than two dimensions with more "
                                           "than one value; nothing to map")
        if d not in dims:
            raise fail(src, f"plot.{key}", f"{d!r} is not a dimension of {var} "
                                           f"({', '.join(dims)})")
    if xx == yy:
        raise fail(src, "plot.y", "x and y must be different dimensions")
    sel_in = dict(table.get("select", {}))
    sel_in.update(select or {})
    sel: dict[str, float] = {}
    for d, v in sel_in.items():
        if d not in dims or d in (xx, yy):
            others = ", ".join(x for x in dims if x not in (xx, yy))
            raise fail(src, f"plot.select.{d}", f"not a fixed dimension of this slice ({others})")
        sel[d] = number(src, f"plot.select.{d}", v)
    return PlotOptions(var, xx, yy, sel)


def plot_table(spec: SweepSpec) -> dict[str, Any]:
    """The spec's ``[plot]`` table (empty if none)."""
    try:
        doc = tomllib.loads(spec.text) if spec.text else {}
    except tomllib.TOMLDecodeError:  # pragma: no cover - parsed before
        return {}
    return dict(doc.get("plot", {}))
