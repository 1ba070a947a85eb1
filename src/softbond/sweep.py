"""Parameter sweeps: the model mapped over a grid of parameters, on dask.

A sweep is described by a TOML *spec* (:func:`load_spec`): the grid axes
(lists, linear or log ranges over ``u_w``, ``u_ws`` or ``u_s``, ``t_wsw``,
``tau_ws``, ``lambda_ws``, ``gamma_hat``, ``V0`` and ``kappa``), the fixed
values, and the quantities to compute at every grid point:

- ``[quantities.steady]``: steady stress σ̂0 and the bond fractions N/N0,
  N_w/N0, N_s/N0 at given sliding velocities V̂ (Eq 42;
  :func:`softbond.steady_state`);
- ``[quantities.relaxation]``: summaries of the quasi-steady relaxation
  from V̂0 (Eqs 43-45; :func:`softbond.relax`): the decay constant c,
  σ̂0(V̂0), σ̂c at given times, the times to fall to given fractions of
  σ̂0, the tail amplitude and how it ended (the *event*);
- ``[quantities.reslide]``: slide-hold-slide in the time-dependent model
  (:func:`softbond.slide_hold_slide`, which needs κ = ``kappa``): per hold
  time the peak stress on re-sliding, the peak minus σ̂0(V̂), whether the
  peak lies inside the re-slide, and how the simulation ended
  (``reslide_event``).

The grid is flattened in C order and cut into contiguous *chunks* of
``chunk_size`` points; one chunk is one task (:func:`compute_chunk`), so a
task is many model evaluations. :class:`SweepRun` runs the chunks on a
dask.distributed client (or in-process), keeps each finished chunk as a
file in ``OUT.parts/`` (written atomically) with a manifest keyed by the
hash of the spec and an append-only log, and on the next run with the same
spec computes only the chunks that are missing. :meth:`SweepRun.assemble`
builds an :class:`xarray.Dataset` (one dimension per axis, units and
long names in the attributes, the spec in the global attributes) and
writes it to netCDF (h5netcdf engine) atomically.

Points where the relaxation runs away or the solver fails are data, not
errors (a relaxation through a fold of the steady law jumps to the slow
branch and completes; ``n_jumps`` and ``first_jump_t_hat`` say so): the
``event`` variable (int8 with CF ``flag_values``/``flag_meanings``) says
what happened and the quantities that do not exist there are masked (NaN
in memory, ``_FillValue`` in the file; the file holds no NaN). Every
masked value has a non-zero event (``reslide_event`` for the re-slide
outputs).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import itertools
import json
import math
import os
import shutil
import tomllib
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _toml
from ._io import atomic_path, atomic_write
from ._results import ResultRepr
from .dynamics import DEFAULT_DT, slide_hold_slide
from .errors import ConfigError, ParameterError, SoftbondError, SolverError
from .params import StrongBondParams, preset, preset_names
from .relaxation import relax
from .steady import steady_state, steady_stress, zero_velocity_slope

__all__ = [
    "EVENT_CODES",
    "FILL_VALUE",
    "INTERIOR_PEAK_CODES",
    "RESLIDE_EVENT_CODES",
    "Axis",
    "ChunkDone",
    "PlotOptions",
    "SweepRun",
    "SweepSpec",
    "compute_chunk",
    "evaluate_point",
    "load_spec",
    "open_client",
    "open_result",
    "parse_spec",
    "plot_options",
    "run_sweep",
]

#: Format of the parts directory and of the spec hash; bump on any change
#: that makes old chunk files unusable.
FORMAT_VERSION = 1

#: Fill value written for masked values (netCDF's default for doubles).
FILL_VALUE = 9.969209968386869e36

#: Event codes of the ``event`` variable.
EVENT_CODES = {"completed": 0, "runaway": 1, "impasse": 2, "solver_error": 3}

#: Event codes of the ``reslide_event`` variable (same numbers as EVENT_CODES).
RESLIDE_EVENT_CODES = {"completed": 0, "solver_error": 3}

#: Codes of the ``interior_peak`` variable (-1 where the simulation failed).
INTERIOR_PEAK_CODES = {"not_computed": -1, "rising_at_end": 0, "interior_peak": 1}

_PARAM_AXES = ("u_w", "u_ws", "u_s", "t_wsw", "tau_ws", "lambda_ws", "gamma_hat")
_OTHER_AXES = ("V0", "kappa")
AXIS_NAMES = _PARAM_AXES + _OTHER_AXES

_AXIS_LONG_NAMES = {
    **{name: StrongBondParams.describe(name) for name in _PARAM_AXES},
    "V0": "pulling velocity before the stop V0/V*",
    "kappa": "kinetics-to-relaxation ratio tau_w/t* = K_b/(M N0)",
}

_STEADY_OUTPUTS = {
    # spec name: (variable, long name)
    "sigma_hat": ("steady_sigma_hat", "steady friction stress sigma0/sigma* (Eq 42)"),
    "bonds": ("bonds", "steady total bond fraction N/N0 (Eq 21)"),
    "weak_bonds": ("weak_bonds", "steady weak bond fraction N_w/N0 (Eq 17)"),
    "strong_bonds": ("strong_bonds", "steady strong bond fraction N_s/N0 (Eq 18)"),
}
_RELAX_OUTPUTS = {
    "decay_constant": "late-time decay constant c = lim sigma0/V (sigma_c ~ C exp(-t/c))",
    "sigma0_hat": "steady stress before the stop sigma0(V0)/sigma*",
    "tail_amplitude": "amplitude C of the late-time tail sigma_c ~ C exp(-t/c)",
    "sigma_c": "quasi-steady relaxing stress sigma_c/sigma* at time t_hat (Eqs 43-45)",
    "time_to_fraction": "time t/t* at which sigma_c falls to fraction * sigma0",
    "event": "how the quasi-steady relaxation ended",
    "event_t_hat": "time t/t* of the event (t_end when completed)",
    "n_jumps": "number of jumps of the creep velocity at folds of the steady law up to t_end",
    "first_jump_t_hat": "time t/t* of the first jump at a fold of the steady law "
                        "(-1 where there is none)",
}
#: relaxation outputs that need a full relax() call (the others are closed forms)
_NEEDS_PATH = ("tail_amplitude", "sigma_c", "time_to_fraction", "event", "event_t_hat",
               "n_jumps", "first_jump_t_hat")
#: first_jump_t_hat where the relaxation passes no fold (a number, so the file holds no NaN
#: or inf; masked, as every output, only where the solver failed)
NO_JUMP_T_HAT = -1.0
#: extra attributes of some variables
_VARIABLE_ATTRS = {"first_jump_t_hat": {"no_jump_value": NO_JUMP_T_HAT,
                                        "comment": "-1 where the relaxation passes no fold "
                                                   "(no jump); a sentinel, not a time"}}

_RESLIDE_OUTPUTS = {
    # spec name = variable name: long name (all but reslide_event have a hold_time dimension)
    "peak_sigma_hat": "peak stress sigma/sigma* on re-sliding after the hold (static friction)",
    "peak_minus_steady": "re-slide peak minus the steady stress sigma0(V_hat)/sigma* "
                         "(the overshoot)",
    "peak_delay_t_hat": "time t/tau_w from the start of the re-slide to its peak",
    "hold_end_sigma_hat": "stress sigma/sigma* at the end of the hold",
    "hold_end_strong_bonds": "strong bond fraction N_s/N0 at the end of the hold",
    "interior_peak": "whether the re-slide peak lies inside the re-slide (an overshoot) "
                     "or the stress was still rising at its end",
    "reslide_event": "how the slide-hold-slide simulation ended",
}
_RESLIDE_DEFAULT = ("peak_sigma_hat", "peak_minus_steady", "interior_peak", "reslide_event")
#: integer-valued variables and their codes
_FLAG_VARIABLES = {"event": EVENT_CODES, "reslide_event": RESLIDE_EVENT_CODES,
                   "interior_peak": INTERIOR_PEAK_CODES}

#: rough cost per grid point, in seconds, for the default chunk size
_COST_RELAX, _COST_STEADY_PER_V, _COST_CHEAP = 0.025, 3e-4, 2e-5
#: slide_hold_slide, seconds per hold at dt = 0.01 (see _reslide_cost): a constant, a
#: term in the re-slide duration times the strong-bond lifetime 1/(u_s tau_ws) (cohorts
#: live that long), and one in the hold time; fitted to 0.02-2.5 s a hold measured over
#: u_s = 0.1...1, kappa = 1e-3...0.1, holds of 1-1e4 tau_w (within about 2x)
_COST_HOLD, _COST_RESLIDE_LIFETIME, _COST_HOLD_PER_T = 0.05, 2e-4, 1.5e-4
_CHUNK_SECONDS, _MIN_CHUNKS = 2.0, 16

#: Most values a ``{ linear = [...] }`` or ``{ log = [...] }`` axis may have.
MAX_AXIS_POINTS = 100_000


# --------------------------------------------------------------------------- spec
@dataclass(frozen=True)
class Axis:
    """One grid dimension.

    Attributes
    ----------
    name : str
        Parameter name (``u_w``, ``u_ws``, ``u_s``, ``t_wsw``, ``tau_ws``,
        ``lambda_ws``, ``gamma_hat``, ``V0`` or ``kappa``), all dimensionless.
    values : tuple of float
        Coordinate values, in order.
    spacing : str
        ``"list"``, ``"linear"`` or ``"log"`` (how the spec gave them; the
        plot uses a log axis for ``"log"``).
    """

    name: str
    values: tuple[float, ...]
    spacing: str = "list"

    def __len__(self) -> int:
        return len(self.values)


@dataclass(frozen=True)
class SteadyQuery:
    """Steady quantities at the sliding velocities ``V_hat`` (dimensionless)."""

    V_hat: tuple[float, ...]
    outputs: tuple[str, ...]


@dataclass(frozen=True)
class RelaxationQuery:
    """Relaxation summaries from V̂0.

    ``times`` (t/t*) are where σ̂c is reported, ``fractions`` (of σ̂0) where
    the time to fall is reported, ``t_end`` (t/t*) the end of the solved
    path (None: :func:`softbond.relax`'s default ``max(50, 10c)``).
    """

    outputs: tuple[str, ...]
    times: tuple[float, ...] = ()
    fractions: tuple[float, ...] = ()
    t_end: float | None = None

    @property
    def needs_path(self) -> bool:
        """True when a full :func:`softbond.relax` call is needed per point."""
        return any(o in _NEEDS_PATH for o in self.outputs)


@dataclass(frozen=True)
class ReslideQuery:
    """Slide-hold-slide at every grid point (:func:`softbond.slide_hold_slide`).

    ``V_hat`` is the sliding velocity before and after each hold. The hold
    times and the re-slide duration are in τ_w, or in the relaxation scale
    κ t̂ = t/t* when ``relax_units`` (then divided by each point's κ);
    ``reslide_duration`` None is slide_hold_slide's default. ``dt`` is the
    resolution of :func:`softbond.simulate`.
    """

    V_hat: float
    hold_times: tuple[float, ...]
    outputs: tuple[str, ...]
    relax_units: bool = False
    reslide_duration: float | None = None
    reslide_relax_units: bool = False
    dt: float = DEFAULT_DT

    def inputs(self, kappa: float) -> tuple[NDArray[np.float64], float | None]:
        """Hold times and re-slide duration in τ_w at stiffness ratio *kappa*."""
        holds = np.asarray(self.hold_times, dtype=np.float64)
        if self.relax_units:
            holds = holds / kappa
        re = self.reslide_duration
        if re is not None and self.reslide_relax_units:
            re = re / kappa
        return holds, re


@dataclass(frozen=True)
class SweepSpec(ResultRepr):
    """A parsed sweep specification (see :func:`parse_spec` for the format).

    Attributes
    ----------
    axes : tuple of Axis
        Grid dimensions, in the order of the spec (C order: the last varies
        fastest).
    base : StrongBondParams
        The fixed model parameters (preset and ``[fixed]`` values).
    fixed : dict
        The ``[fixed]`` table as given (``preset``, parameters, ``V0``,
        ``kappa``).
    steady, relaxation, reslide : query or None
        What to compute.
    chunk_size : int
        Grid points per task.
    title : str
        Free text.
    source : str
        Where the spec came from (file name), for messages.
    text : str
        The TOML text, stored in the output's attributes.
    """

    axes: tuple[Axis, ...]
    base: StrongBondParams
    fixed: Mapping[str, Any]
    steady: SteadyQuery | None
    relaxation: RelaxationQuery | None
    chunk_size: int
    title: str = ""
    reslide: ReslideQuery | None = None
    source: str = "<spec>"
    text: str = field(default="", compare=False)

    def _repr_title(self) -> str:
        return f"{self.n_points} points in {self.n_chunks} chunk(s), from {self.source}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        axes = [(f"grid {a.name}", np.asarray(a.values)) for a in self.axes]
        asked = [k for k in ("steady", "relaxation", "reslide") if getattr(self, k) is not None]
        return [*axes, ("quantities", ", ".join(asked)), ("base", self.base),
                ("title", self.title)]

    # -- grid -------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape, one entry per axis."""
        return tuple(len(a) for a in self.axes)

    @property
    def dims(self) -> tuple[str, ...]:
        """Axis names, in order."""
        return tuple(a.name for a in self.axes)

    @property
    def n_points(self) -> int:
        """Number of grid points."""
        return math.prod(self.shape)

    @property
    def n_chunks(self) -> int:
        """Number of chunks (tasks)."""
        return -(-self.n_points // self.chunk_size)

    def chunk_bounds(self, chunk: int) -> tuple[int, int]:
        """Flat index range ``[start, stop)`` of chunk number *chunk*."""
        if not 0 <= chunk < self.n_chunks:
            raise ParameterError(f"chunk must be in [0, {self.n_chunks}); got {chunk!r}")
        start = chunk * self.chunk_size
        return start, min(start + self.chunk_size, self.n_points)

    def point(self, index: int) -> tuple[StrongBondParams, float | None, float | None]:
        """Model inputs at flat grid index *index*: (params, V0, kappa).

        The parameters are ``base.replace(**axis values)``, so ``u_s`` (on
        an axis or fixed) sets ``u_ws = u_w/u_s`` at that point's ``u_w``;
        a fixed ``u_ws`` keeps the ratio as ``u_w`` varies.
        """
        idx = np.unravel_index(index, self.shape)
        values = {a.name: a.values[int(i)] for a, i in zip(self.axes, idx, strict=True)}
        v0 = values.pop("V0", self.fixed.get("V0"))
        kappa = values.pop("kappa", self.fixed.get("kappa"))
        if "u_w" in values and "u_s" in self.fixed:
            values["u_s"] = self.fixed["u_s"]  # a fixed u_s stays fixed as u_w varies
        params = self.base.replace(**values) if values else self.base
        return params, (None if v0 is None else float(v0)), \
            (None if kappa is None else float(kappa))

    # -- outputs ----------------------------------------------------------
    def variables(self) -> dict[str, tuple[str, ...]]:
        """Output variable name -> its extra dimensions (beyond the grid)."""
        out: dict[str, tuple[str, ...]] = {}
        if self.steady is not None:
            for o in self.steady.outputs:
                out[_STEADY_OUTPUTS[o][0]] = ("V_hat",)
        if self.relaxation is not None:
            for o in self.relaxation.outputs:
                extra = {"sigma_c": ("t_hat",), "time_to_fraction": ("fraction",)}.get(o, ())
                out[o] = extra
        if self.reslide is not None:
            for o in self.reslide.outputs:
                out[o] = () if o == "reslide_event" else ("hold_time",)
        return out

    def extra_coords(self) -> dict[str, tuple[float, ...]]:
        """Coordinates of the non-grid dimensions (V_hat, t_hat, fraction, hold_time)."""
        out: dict[str, tuple[float, ...]] = {}
        if self.steady is not None:
            out["V_hat"] = self.steady.V_hat
        if self.relaxation is not None:
            if "sigma_c" in self.relaxation.outputs:
                out["t_hat"] = self.relaxation.times
            if "time_to_fraction" in self.relaxation.outputs:
                out["fraction"] = self.relaxation.fractions
        if self.reslide is not None:
            out["hold_time"] = self.reslide.hold_times
        return out

    # -- identity ---------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The normalised spec as plain data (what the hash is taken of)."""
        out = {
            "format": FORMAT_VERSION,
            "title": self.title,
            "axes": [{"name": a.name, "spacing": a.spacing, "values": [repr(v) for v in a.values]}
                     for a in self.axes],
            "base": {k: repr(v) for k, v in self.base.to_dict().items()},
            "fixed": {k: (repr(v) if isinstance(v, float) else v)
                      for k, v in sorted(self.fixed.items())},
            "steady": None if self.steady is None else {
                "V_hat": [repr(v) for v in self.steady.V_hat],
                "outputs": list(self.steady.outputs)},
            "relaxation": None if self.relaxation is None else {
                "outputs": list(self.relaxation.outputs),
                "times": [repr(v) for v in self.relaxation.times],
                "fractions": [repr(v) for v in self.relaxation.fractions],
                "t_end": repr(self.relaxation.t_end)},
            "chunk_size": self.chunk_size,
        }
        if self.reslide is not None:  # absent otherwise: older specs keep their hash
            r = self.reslide
            out["reslide"] = {
                "V_hat": repr(r.V_hat), "hold_times": [repr(v) for v in r.hold_times],
                "outputs": list(r.outputs), "relax_units": r.relax_units,
                "reslide_duration": repr(r.reslide_duration),
                "reslide_relax_units": r.reslide_relax_units, "dt": repr(r.dt)}
        return out

    @property
    def hash(self) -> str:
        """SHA-256 of the normalised spec and the softbond version (hex).

        Two specs with the same hash compute the same numbers, so finished
        chunks of one can be reused by the other.
        """
        from . import __version__

        blob = json.dumps({"spec": self.to_dict(), "softbond": __version__}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()


def _cfg(source: str, key: str, message: str) -> ConfigError:
    return ConfigError(f"{source}: {key}: {message}")


def _number(source: str, key: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _cfg(source, key, f"must be a number; got {value!r}")
    try:
        v = float(value)
    except OverflowError:
        raise _cfg(source, key, "must be finite; got an integer too large for a float") \
            from None
    if not math.isfinite(v) and not (key.endswith("t_wsw") and v == math.inf):
        raise _cfg(source, key, f"must be finite; got {value!r}")
    if positive and not v > 0:
        raise _cfg(source, key, f"must be > 0; got {value!r}")
    return v


def _number_list(source: str, key: str, value: Any, *, positive: bool = False,
                 allow_empty: bool = False) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise _cfg(source, key, f"must be a list of numbers; got {value!r}")
    if not value and not allow_empty:
        raise _cfg(source, key, "must not be empty")
    return tuple(_number(source, f"{key}[{i}]", v, positive=positive)
                 for i, v in enumerate(value))


def _check_keys(source: str, section: str, table: Mapping[str, Any],
                allowed: Sequence[str]) -> None:
    unknown = [k for k in table if k not in allowed]
    if unknown:
        raise _cfg(source, f"{section}.{unknown[0]}" if section else unknown[0],
                   f"unknown key; allowed: {', '.join(allowed)}")


def _table(source: str, key: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _cfg(source, key, f"must be a table; got {value!r}")
    return value


def _parse_axis(source: str, name: str, value: Any) -> Axis:
    key = f"grid.{name}"
    if isinstance(value, list):
        values, spacing = _number_list(source, key, value), "list"
    elif isinstance(value, dict):
        if len(value) != 1 or next(iter(value)) not in ("linear", "log"):
            raise _cfg(source, key, "a range is { linear = [start, stop, num] } or "
                                    "{ log = [start, stop, num] }")
        spacing, rng = next(iter(value.items()))
        key = f"{key}.{spacing}"
        if not (isinstance(rng, list) and len(rng) == 3):
            raise _cfg(source, key, f"must be [start, stop, num]; got {rng!r}")
        start = _number(source, f"{key}[0]", rng[0], positive=spacing == "log")
        stop = _number(source, f"{key}[1]", rng[1], positive=spacing == "log")
        num = rng[2]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_AXIS_POINTS:
            raise _cfg(source, f"{key}[2]", f"num must be an integer from 1 to "
                                            f"{MAX_AXIS_POINTS}; got {num!r}")
        with np.errstate(over="ignore", invalid="ignore"):
            arr = np.linspace(start, stop, num) if spacing == "linear" \
                else np.geomspace(start, stop, num)
        if not np.all(np.isfinite(arr)):  # stop - start beyond the float range
            raise _cfg(source, key, f"the range from {start!r} to {stop!r} overflows the "
                                    "floating-point range")
        values = tuple(float(v) for v in arr)
    else:
        raise _cfg(source, key, "must be a list of values or a range table "
                                "({ linear = [start, stop, num] } or { log = [...] }); "
                                "single values belong in [fixed]")
    if len(set(values)) != len(values):
        raise _cfg(source, key, "values must be distinct")
    return Axis(name, values, spacing)


def parse_spec(text: str, source: str = "<spec>") -> SweepSpec:
    """Parse a sweep spec from TOML text.

    The format::

        [sweep]                      # optional
        title = "c over u_s and t_wsw"
        chunk_size = 200             # grid points per task (default: automatic)

        [fixed]                      # values shared by every point
        preset = "base"              # optional starting parameter set
        gamma_hat = 0.1895           # any of u_w u_ws u_s t_wsw tau_ws lambda_ws gamma_hat
        V0 = 5.0                     # pulling velocity V0/V* (relaxation)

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

    All values are dimensionless. A parameter is either fixed or a grid
    axis, not both; ``u_ws`` and ``u_s`` are alternatives. Relaxation
    outputs default to ``decay_constant``, ``sigma0_hat`` and ``event``,
    plus ``sigma_c`` if ``times`` is given and ``time_to_fraction`` if
    ``fractions`` is; ``event`` is always included when an output needs the
    relaxation path. Re-slide outputs have a ``hold_time`` dimension (its
    coordinates as given, in τ_w or, for ``hold_times_relax``, in κ t̂ =
    t/t*, divided by each point's κ for the simulation); ``reslide_event``
    is always included. An optional ``[plot]`` table (``variable``, ``x``,
    ``y``, ``select = { dim = value }``) names the slice ``--plot`` draws.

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
    _check_keys(source, "", doc, ("sweep", "fixed", "grid", "quantities", "plot"))
    sweep = _table(source, "sweep", doc.get("sweep", {}))
    _check_keys(source, "sweep", sweep, ("title", "chunk_size"))
    title = sweep.get("title", "")
    if not isinstance(title, str):
        raise _cfg(source, "sweep.title", f"must be a string; got {title!r}")

    fixed_in = _table(source, "fixed", doc.get("fixed", {}))
    _check_keys(source, "fixed", fixed_in, ("preset", *AXIS_NAMES))
    grid_in = _table(source, "grid", doc.get("grid", {}))
    _check_keys(source, "grid", grid_in, AXIS_NAMES)
    if not grid_in:
        raise _cfg(source, "grid", f"give at least one axis ({', '.join(AXIS_NAMES)})")

    for name in grid_in:
        if name in fixed_in:
            raise _cfg(source, f"grid.{name}", "is also in [fixed]; give it in one place")
    given = set(grid_in) | set(fixed_in)
    if {"u_ws", "u_s"} <= given:
        key = "grid.u_s" if "u_s" in grid_in else "fixed.u_s"
        raise _cfg(source, key, "give u_ws or u_s, not both")

    # fixed parameters
    fixed: dict[str, Any] = {}
    name = fixed_in.get("preset")
    if name is not None:
        if not isinstance(name, str) or name not in preset_names():
            raise _cfg(source, "fixed.preset",
                       f"unknown preset {name!r}; available: {', '.join(preset_names())}")
        fixed["preset"] = name
    base = preset(name) if name else StrongBondParams()
    changes = {}
    for key, value in fixed_in.items():
        if key == "preset":
            continue
        v = _number(source, f"fixed.{key}", value, positive=key in ("V0", "kappa"))
        fixed[key] = v
        if key in _PARAM_AXES:
            changes[key] = v
    try:
        # u_w first so that u_s = u_w/u_ws uses the fixed u_w
        if "u_w" in changes:
            base = base.replace(u_w=changes.pop("u_w"))
        base = base.replace(**changes)
    except ParameterError as exc:
        raise ConfigError(f"{source}: fixed: {exc}") from None

    axes = tuple(_parse_axis(source, n, v) for n, v in grid_in.items())
    for axis in axes:  # each value must be valid on its own (the ranges are independent)
        for v in axis.values:
            if axis.name in ("V0", "kappa"):
                if not v > 0:
                    raise _cfg(source, f"grid.{axis.name}", f"values must be > 0; got {v!r}")
                continue
            try:
                if axis.name == "u_s" and "u_w" in grid_in:
                    base.replace(u_s=v)
                else:
                    base.replace(**{axis.name: v})
            except ParameterError as exc:
                raise ConfigError(f"{source}: grid.{axis.name}: {exc}") from None

    quantities = _table(source, "quantities", doc.get("quantities", {}))
    _check_keys(source, "quantities", quantities, ("steady", "relaxation", "reslide"))
    if not quantities:
        raise _cfg(source, "quantities", "name at least one of [quantities.steady], "
                                          "[quantities.relaxation], [quantities.reslide]")
    steady = None
    if "steady" in quantities:
        q = _table(source, "quantities.steady", quantities["steady"])
        _check_keys(source, "quantities.steady", q, ("V_hat", "outputs"))
        if "V_hat" not in q:
            raise _cfg(source, "quantities.steady.V_hat",
                       "missing: the sliding velocities V/V* to evaluate at")
        vs = _number_list(source, "quantities.steady.V_hat", q["V_hat"], positive=True)
        outs = _outputs(source, "quantities.steady.outputs", q.get("outputs"),
                        tuple(_STEADY_OUTPUTS), tuple(_STEADY_OUTPUTS))
        steady = SteadyQuery(vs, outs)
    relaxation = None
    if "relaxation" in quantities:
        relaxation = _parse_relaxation(source, _table(source, "quantities.relaxation",
                                                      quantities["relaxation"]))
        if "V0" not in given:
            raise _cfg(source, "fixed.V0", "missing: the relaxation needs the pulling "
                                            "velocity V0/V* (in [fixed] or [grid])")
    reslide = None
    if "reslide" in quantities:
        reslide = _parse_reslide(source, _table(source, "quantities.reslide",
                                                quantities["reslide"]))
        if "kappa" not in given:
            raise _cfg(source, "fixed.kappa", "missing: the re-slide needs the stiffness "
                                               "ratio kappa = K_b/(M N0) (in [fixed] or "
                                               "[grid])")
    elif "kappa" in given:
        key = "grid.kappa" if "kappa" in grid_in else "fixed.kappa"
        raise _cfg(source, key, "no requested quantity depends on kappa (only "
                                "[quantities.reslide] does)")
    if "V0" in grid_in and relaxation is None:
        raise _cfg(source, "grid.V0", "no requested quantity depends on V0 "
                                      "(only [quantities.relaxation] does)")

    n_points = math.prod(len(a) for a in axes)
    chunk = sweep.get("chunk_size")
    if chunk is None:
        chunk = _default_chunk_size(n_points, steady, relaxation,
                                    _reslide_cost(reslide, axes, base, fixed))
    elif isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise _cfg(source, "sweep.chunk_size", f"must be an integer >= 1; got {chunk!r}")
    spec = SweepSpec(axes=axes, base=base, fixed=fixed, steady=steady, relaxation=relaxation,
                     chunk_size=int(chunk), title=title, source=source, text=text,
                     reslide=reslide)
    if "plot" in doc:
        plot_options(spec, doc["plot"])  # validate now, not after the computation
    return spec


def _outputs(source, key, value, allowed, default) -> tuple[str, ...]:
    if value is None:
        return default
    if not isinstance(value, list) or not value:
        raise _cfg(source, key, f"must be a non-empty list of names ({', '.join(allowed)})")
    for v in value:
        if v not in allowed:
            raise _cfg(source, key, f"unknown output {v!r}; allowed: {', '.join(allowed)}")
    if len(set(value)) != len(value):
        raise _cfg(source, key, "names must be distinct")
    return tuple(value)


def _parse_relaxation(source: str, q: dict[str, Any]) -> RelaxationQuery:
    sec = "quantities.relaxation"
    _check_keys(source, sec, q, ("outputs", "times", "fractions", "t_end"))
    times = _number_list(source, f"{sec}.times", q.get("times", []), allow_empty=True)
    if any(t < 0 for t in times):
        raise _cfg(source, f"{sec}.times", "times t/t* must be >= 0")
    fractions = _number_list(source, f"{sec}.fractions", q.get("fractions", []),
                             allow_empty=True)
    if any(not 0 < f < 1 for f in fractions):
        raise _cfg(source, f"{sec}.fractions", "fractions of sigma0 must be in (0, 1)")
    for key, vals in (("times", times), ("fractions", fractions)):
        if len(set(vals)) != len(vals):
            raise _cfg(source, f"{sec}.{key}", "values must be distinct")
    t_end = q.get("t_end")
    if t_end is not None:
        t_end = _number(source, f"{sec}.t_end", t_end, positive=True)
    default = ["decay_constant", "sigma0_hat", "event"]
    if times:
        default.append("sigma_c")
    if fractions:
        default.append("time_to_fraction")
    outs = list(_outputs(source, f"{sec}.outputs", q.get("outputs"), tuple(_RELAX_OUTPUTS),
                         tuple(default)))
    if "sigma_c" in outs and not times:
        raise _cfg(source, f"{sec}.times", "missing: output sigma_c needs times t/t*")
    if "time_to_fraction" in outs and not fractions:
        raise _cfg(source, f"{sec}.fractions",
                   "missing: output time_to_fraction needs fractions of sigma0")
    if any(o in _NEEDS_PATH for o in outs) and "event" not in outs:
        outs.append("event")  # masked values need their explanation
    return RelaxationQuery(tuple(outs), times, fractions, t_end)


_RESLIDE_KEYS = ("V_hat", "hold_times", "hold_times_relax", "reslide_duration",
                 "reslide_duration_relax", "dt", "outputs")


def _parse_reslide(source: str, q: dict[str, Any]) -> ReslideQuery:
    sec = "quantities.reslide"
    _check_keys(source, sec, q, _RESLIDE_KEYS)
    if "V_hat" not in q:
        raise _cfg(source, f"{sec}.V_hat", "missing: the sliding velocity V/V* before and "
                                            "after each hold")
    v = _number(source, f"{sec}.V_hat", q["V_hat"], positive=True)
    hk = [k for k in ("hold_times", "hold_times_relax") if k in q]
    if len(hk) != 1:
        raise _cfg(source, f"{sec}.hold_times", "give hold_times (tau_w) or hold_times_relax "
                                                 "(kappa t_hat = t/t*), one of them")
    holds = _number_list(source, f"{sec}.{hk[0]}", q[hk[0]], positive=True)
    if len(set(holds)) != len(holds):
        raise _cfg(source, f"{sec}.{hk[0]}", "values must be distinct")
    rk = [k for k in ("reslide_duration", "reslide_duration_relax") if k in q]
    if len(rk) > 1:
        raise _cfg(source, f"{sec}.reslide_duration", "give reslide_duration (tau_w) or "
                                                       "reslide_duration_relax (t/t*), not both")
    re = _number(source, f"{sec}.{rk[0]}", q[rk[0]], positive=True) if rk else None
    dt = _number(source, f"{sec}.dt", q["dt"], positive=True) if "dt" in q else DEFAULT_DT
    outs = list(_outputs(source, f"{sec}.outputs", q.get("outputs"), tuple(_RESLIDE_OUTPUTS),
                         _RESLIDE_DEFAULT))
    if "reslide_event" not in outs:
        outs.append("reslide_event")  # masked values need their explanation
    return ReslideQuery(v, holds, tuple(outs), relax_units=hk[0].endswith("_relax"),
                        reslide_duration=re,
                        reslide_relax_units=bool(rk) and rk[0].endswith("_relax"), dt=dt)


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
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                p = base.replace(**values) if values else base
                sigma0 = float(steady_state(q.V_hat, p).sigma_hat)
            except (SoftbondError, ArithmeticError):
                continue
            holds, re = q.inputs(kappa)
            if re is None:
                rate = kappa * q.V_hat
                re = max(20.0, 3.0 * sigma0 / rate) if rate > 0 else math.inf
            rate = p.strong_rest_rate
            lifetime = (1.0 / rate if rate > 0 else math.inf) if math.isfinite(p.t_wsw) \
                else 1.0
            cost = holds.size * (_COST_HOLD * r
                                 + _COST_RESLIDE_LIFETIME * r * r * re * lifetime) \
                + _COST_HOLD_PER_T * r * float(np.sum(holds))
        if not math.isnan(cost):
            worst = max(worst, cost)
    return worst if worst > 0 else len(q.hold_times) * _COST_HOLD * r


def _default_chunk_size(n_points: int, steady: SteadyQuery | None,
                        relaxation: RelaxationQuery | None, reslide_cost: float = 0.0) -> int:
    cost = _COST_CHEAP + reslide_cost
    if steady is not None:
        cost += _COST_STEADY_PER_V * len(steady.V_hat)
    if relaxation is not None and relaxation.needs_path:
        cost += _COST_RELAX
    by_time = max(1, int(_CHUNK_SECONDS / cost))
    by_count = max(1, -(-n_points // _MIN_CHUNKS))
    return min(by_time, by_count)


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
    if table is not None and not isinstance(table, Mapping):
        raise _cfg(src, "plot", f"must be a table; got {table!r}")
    table = dict(table or {})
    _check_keys(src, "plot", table, ("variable", "x", "y", "select"))
    for key in ("variable", "x", "y"):
        if key in table and not isinstance(table[key], str):
            raise _cfg(src, f"plot.{key}", f"must be a name (a string); got {table[key]!r}")
    if not isinstance(table.get("select", {}), Mapping):
        raise _cfg(src, "plot.select", f"must be a table {{ dim = value }}; got "
                                       f"{table['select']!r}")
    variables = spec.variables()
    var = variable or table.get("variable") or next(iter(variables))
    if var not in variables:
        raise _cfg(src, "plot.variable",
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
            raise _cfg(src, f"plot.{key}", f"{var} has fewer than two dimensions with more "
                                           "than one value; nothing to map")
        if d not in dims:
            raise _cfg(src, f"plot.{key}", f"{d!r} is not a dimension of {var} "
                                           f"({', '.join(dims)})")
    if xx == yy:
        raise _cfg(src, "plot.y", "x and y must be different dimensions")
    sel_in = dict(table.get("select", {}))
    sel_in.update(select or {})
    sel: dict[str, float] = {}
    for d, v in sel_in.items():
        if d not in dims or d in (xx, yy):
            others = ", ".join(x for x in dims if x not in (xx, yy))
            raise _cfg(src, f"plot.select.{d}", f"not a fixed dimension of this slice ({others})")
        sel[d] = _number(src, f"plot.select.{d}", v)
    return PlotOptions(var, xx, yy, sel)


def plot_table(spec: SweepSpec) -> dict[str, Any]:
    """The spec's ``[plot]`` table (empty if none)."""
    try:
        doc = tomllib.loads(spec.text) if spec.text else {}
    except tomllib.TOMLDecodeError:  # pragma: no cover - parsed before
        return {}
    return dict(doc.get("plot", {}))


# --------------------------------------------------------------------- evaluation
def evaluate_point(spec: SweepSpec, index: int) -> dict[str, Any]:
    """Every requested quantity at flat grid index *index*.

    This is the definition of a sweep's numbers: plain calls of
    :func:`softbond.steady_state`, :func:`softbond.zero_velocity_slope`,
    :func:`softbond.steady_stress` and :func:`softbond.relax` (with
    ``RelaxationResult.sigma_at`` and ``time_to_fraction`` at each time and
    fraction), and one :func:`softbond.slide_hold_slide` call for all the
    hold times. A value that does not exist (past a runaway, or the solver
    failed) is NaN and the ``event`` (``reslide_event``) entry says why; a
    relaxation through a fold jumps and completes (``n_jumps``,
    ``first_jump_t_hat``, :data:`NO_JUMP_T_HAT` where there is no jump).

    Returns
    -------
    dict
        Variable name -> float, 1-D array (for the V_hat, t_hat, fraction
        and hold_time dimensions) or int (``event``, ``reslide_event``;
        ``interior_peak`` is an int array); ``"message"`` holds the
        solvers' messages on a solver error, else "".
    """
    params, v0, kappa = spec.point(index)
    out: dict[str, Any] = {"message": ""}
    if spec.steady is not None:
        vs = np.asarray(spec.steady.V_hat, dtype=np.float64)
        try:
            s = steady_state(vs, params)
            vals = {"sigma_hat": s.sigma_hat, "bonds": s.bonds,
                    "weak_bonds": s.weak_bonds, "strong_bonds": s.strong_bonds}
        except SolverError as exc:
            vals = dict.fromkeys(_STEADY_OUTPUTS, np.full(vs.shape, np.nan))
            out["message"] = f"steady: {exc}"
        for o in spec.steady.outputs:
            out[_STEADY_OUTPUTS[o][0]] = np.asarray(vals[o], dtype=np.float64)
    q = spec.relaxation
    if q is not None:
        nt, nf = len(q.times), len(q.fractions)
        res: dict[str, Any] = {
            "decay_constant": np.nan, "sigma0_hat": np.nan, "tail_amplitude": np.nan,
            "event_t_hat": np.nan, "event": EVENT_CODES["completed"],
            "n_jumps": np.nan, "first_jump_t_hat": np.nan,
            "sigma_c": np.full(nt, np.nan), "time_to_fraction": np.full(nf, np.nan)}
        if not q.needs_path:
            if "decay_constant" in q.outputs:
                res["decay_constant"] = zero_velocity_slope(params)
            if "sigma0_hat" in q.outputs:
                res["sigma0_hat"] = float(steady_stress(np.array([v0]), params)[0])
        else:
            try:
                r = relax(v0, params, t_end=q.t_end, n=2)
            except SolverError as exc:
                res["event"] = EVENT_CODES["solver_error"]
                out["message"] = f"relaxation: {exc}"
                r = None
            if r is not None:
                res.update(decay_constant=r.decay_constant, sigma0_hat=r.sigma0_hat,
                           tail_amplitude=r.tail_amplitude, event_t_hat=r.event_t_hat,
                           event=EVENT_CODES[r.event], n_jumps=float(len(r.jumps)),
                           first_jump_t_hat=r.jumps[0].t_hat if r.jumps else NO_JUMP_T_HAT)
                for i, t in enumerate(q.times):
                    with contextlib.suppress(ParameterError):
                        res["sigma_c"][i] = float(r.sigma_at(t))
                for i, f in enumerate(q.fractions):
                    with contextlib.suppress(ParameterError):
                        res["time_to_fraction"][i] = r.time_to_fraction(f)
                finite = all(np.all(np.isfinite(res[k])) for k in q.outputs if k != "event")
                if r.event == "completed" and not finite:
                    res["event"] = EVENT_CODES["solver_error"]
                    out["message"] = "relaxation: a summary came out non-finite"
        for o in q.outputs:
            out[o] = res[o]
    if spec.reslide is not None:
        out.update(_evaluate_reslide(spec.reslide, params, kappa, out))
    return out


def _evaluate_reslide(q: ReslideQuery, params: StrongBondParams, kappa: float | None,
                      out: dict[str, Any]) -> dict[str, Any]:
    assert kappa is not None  # parse_spec requires it
    holds, re = q.inputs(kappa)
    n = holds.size
    res: dict[str, Any] = {name: np.full(n, np.nan) for name in _RESLIDE_OUTPUTS}
    res["interior_peak"] = np.full(n, INTERIOR_PEAK_CODES["not_computed"], dtype=np.int8)
    res["reslide_event"] = RESLIDE_EVENT_CODES["completed"]
    message = ""
    try:
        r = slide_hold_slide(q.V_hat, holds, params, kappa=kappa, reslide_duration=re, dt=q.dt)
    except SolverError as exc:
        r = None
        message = f"reslide: {exc}"
    if r is not None:
        res.update(peak_sigma_hat=r.peak_sigma_hat, peak_minus_steady=r.peak_minus_steady,
                   peak_delay_t_hat=r.peak_delay_t_hat,
                   hold_end_sigma_hat=r.hold_end_sigma_hat,
                   hold_end_strong_bonds=r.hold_end_strong_bonds,
                   interior_peak=r.interior_peak.astype(np.int8))
        if not all(np.all(np.isfinite(res[o])) for o in q.outputs
                   if o not in ("interior_peak", "reslide_event")):
            message = "reslide: a result came out non-finite"
    if message:
        res = {name: np.full(n, np.nan) for name in _RESLIDE_OUTPUTS}
        res["interior_peak"] = np.full(n, INTERIOR_PEAK_CODES["not_computed"], dtype=np.int8)
        res["reslide_event"] = RESLIDE_EVENT_CODES["solver_error"]
        out["message"] = "; ".join(m for m in (out["message"], message) if m)
    return {o: res[o] for o in q.outputs}


def compute_chunk(spec: SweepSpec, chunk: int) -> dict[str, Any]:
    """Evaluate every grid point of chunk number *chunk* (one dask task).

    Returns
    -------
    dict
        ``"chunk"``, ``"start"``, ``"stop"``, ``"spec_hash"``, one array per
        output variable of shape ``(stop - start, *extra dims)`` (NaN where
        masked; ``event`` int8), ``"messages"``: up to five
        ``(flat index, message)`` pairs of solver errors, and
        ``"seconds"``: the wall time taken.
    """
    import time

    t0 = time.perf_counter()
    start, stop = spec.chunk_bounds(chunk)
    n = stop - start
    extra = spec.extra_coords()
    arrays: dict[str, NDArray] = {}
    for name, edims in spec.variables().items():
        shape = (n, *(len(extra[d]) for d in edims))
        arrays[name] = np.zeros(shape, dtype=np.int8) if name in _FLAG_VARIABLES \
            else np.empty(shape)
    messages: list[tuple[int, str]] = []
    for j in range(n):
        vals = evaluate_point(spec, start + j)
        for name in arrays:
            arrays[name][j] = vals[name]
        if vals["message"] and len(messages) < 5:
            messages.append((start + j, vals["message"]))
    return {"chunk": chunk, "start": start, "stop": stop, "spec_hash": spec.hash,
            **arrays, "messages": messages, "seconds": time.perf_counter() - t0}


# ---------------------------------------------------------------------- execution
@dataclass(frozen=True)
class ChunkDone:
    """Progress report of :meth:`SweepRun.iter_run`: one chunk finished and saved.

    Attributes
    ----------
    chunk : int
        Chunk number.
    n_points : int
        Grid points in it.
    done_chunks, total_chunks : int
        Chunks finished so far (including those reused from disk) and in all.
    """

    chunk: int
    n_points: int
    done_chunks: int
    total_chunks: int


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


def _scheduler_name(client) -> str:
    if client is None:
        return "in-process"
    try:
        return str(client.scheduler.address)
    except Exception:  # pragma: no cover - informational only
        return "dask"


class SweepRun:
    """A sweep bound to its output file, resumable through ``OUT.parts/``.

    Parameters
    ----------
    spec : SweepSpec
        What to compute.
    out : path
        The netCDF file to assemble; finished chunks live in
        ``<out>.parts/`` (``chunk-NNNNNN.npz``, ``manifest.json`` with the
        spec hash, ``log.jsonl`` with one line per computed chunk) until
        :meth:`assemble` succeeds.
    fresh : bool
        Discard a parts directory left by an earlier run (of any spec).

    Raises
    ------
    ConfigError
        If ``<out>.parts/`` belongs to a different spec (and not *fresh*),
        or another process is running a sweep into it.
    """

    def __init__(self, spec: SweepSpec, out: str | os.PathLike[str], *,
                 fresh: bool = False) -> None:
        self.spec = spec
        self.out = Path(out)
        self.parts = self.out.with_name(self.out.name + ".parts")
        self.fresh = fresh
        self._lock_fh = None
        self.computed: list[int] = []  # chunks computed by this run
        self.reused = 0  # chunks found on disk
        self.run_id = ""
        self.messages: list[tuple[int, str]] = []

    # -- parts directory --------------------------------------------------------
    def _part(self, chunk: int) -> Path:
        return self.parts / f"chunk-{chunk:06d}.npz"

    def manifest(self) -> dict[str, Any] | None:
        """The parts directory's manifest (None if there is none)."""
        try:
            return json.loads((self.parts / "manifest.json").read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{self.parts}/manifest.json is unreadable ({exc}); "
                              "rerun with --fresh to start over") from None

    def log(self) -> list[dict[str, Any]]:
        """Entries of ``log.jsonl`` (a torn last line is skipped)."""
        out = []
        try:
            text = (self.parts / "log.jsonl").read_text(encoding="utf-8")
        except FileNotFoundError:
            return out
        for line in text.splitlines():
            with contextlib.suppress(ValueError):
                out.append(json.loads(line))
        return out

    def done_chunks(self) -> set[int]:
        """Chunk numbers with a finished file on disk."""
        if not self.parts.is_dir():
            return set()
        done = set()
        for p in self.parts.glob("chunk-*.npz"):
            with contextlib.suppress(ValueError):
                k = int(p.stem.removeprefix("chunk-"))
                if 0 <= k < self.spec.n_chunks:
                    done.add(k)
        return done

    def is_up_to_date(self) -> bool:
        """True if *out* already holds this spec's complete result."""
        if not self.out.is_file() or self.parts.exists():
            return False
        try:
            import h5netcdf

            with h5netcdf.File(self.out, "r") as f:
                h = f.attrs.get("spec_hash")
        except Exception:
            return False
        if isinstance(h, bytes):
            h = h.decode()
        return h == self.spec.hash

    def _open_parts(self) -> None:
        if self.fresh and self.parts.exists():
            shutil.rmtree(self.parts)
        self.parts.mkdir(exist_ok=True)
        import fcntl

        self._lock_fh = open(self.parts / "lock", "w")  # held while running
        try:
            fcntl.flock(self._lock_fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_fh.close()
            self._lock_fh = None
            raise ConfigError(f"another sweep is running into {self.parts}") from None
        for stale in self.parts.glob(".chunk-*"):  # temporaries of a killed run
            with contextlib.suppress(OSError):
                stale.unlink()
        man = self.manifest()
        if man is not None and man.get("spec_hash") != self.spec.hash:
            self._release()
            raise ConfigError(
                f"{self.parts} holds chunks of a different spec (hash "
                f"{str(man.get('spec_hash'))[:12]}, this spec {self.spec.hash[:12]}); "
                "rerun with --fresh to discard them, or choose another --out")
        if man is None:
            man = {"format": FORMAT_VERSION, "spec_hash": self.spec.hash,
                   "spec": self.spec.to_dict(), "spec_toml": self.spec.text,
                   "n_points": self.spec.n_points, "chunk_size": self.spec.chunk_size,
                   "n_chunks": self.spec.n_chunks, "runs": []}
            self._write_manifest(man)

    def _release(self) -> None:
        if self._lock_fh is not None:
            self._lock_fh.close()
            self._lock_fh = None

    def _write_manifest(self, man: dict[str, Any]) -> None:
        with atomic_write(self.parts / "manifest.json") as fh:
            json.dump(man, fh, indent=1)

    def _record_run(self, **entry: Any) -> None:
        man = self.manifest() or {}
        runs = man.setdefault("runs", [])
        for r in runs:
            if r.get("run") == self.run_id:
                r.update(entry)
                break
        else:
            runs.append({"run": self.run_id, **entry})
        self._write_manifest(man)

    def _save(self, result: dict[str, Any]) -> None:
        k = int(result["chunk"])
        if result["spec_hash"] != self.spec.hash:  # pragma: no cover - defensive
            raise SolverError(f"chunk {k} came back for a different spec")
        arrays = {n: result[n] for n in self.spec.variables()}
        with atomic_path(self._part(k)) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, start=result["start"], stop=result["stop"],
                     spec_hash=np.array(self.spec.hash), **arrays)
        line = json.dumps({"run": self.run_id, "chunk": k, "start": int(result["start"]),
                           "stop": int(result["stop"]), "seconds": result["seconds"],
                           "messages": result["messages"], "t": _now()})
        with open(self.parts / "log.jsonl", "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
        self.computed.append(k)
        self.messages.extend(result["messages"])

    # -- running ----------------------------------------------------------------
    def iter_run(self, client=None) -> Iterator[ChunkDone]:
        """Compute the missing chunks, yielding after each one is saved.

        Parameters
        ----------
        client : distributed.Client, optional
            Where to run the chunks; None computes them in this process,
            one after another.

        Yields
        ------
        ChunkDone
            After each chunk's file is on disk.

        Notes
        -----
        On an exception or interruption (KeyboardInterrupt) the chunks
        that have already finished are saved first, the chunks still
        running are recorded in the manifest as ``in_flight`` and
        cancelled, and the exception propagates. Running again with the
        same spec and *out* computes only the chunks not on disk.
        """
        self._open_parts()
        try:
            done = self.done_chunks()
            self.reused = len(done)
            self.run_id = _now()
            todo = [k for k in range(self.spec.n_chunks) if k not in done]
            self._record_run(started=self.run_id, status="running",
                             scheduler=_scheduler_name(client), reused=len(done),
                             to_compute=len(todo))
            n_done = len(done)
            total = self.spec.n_chunks
            if client is None:
                for k in todo:
                    self._save(compute_chunk(self.spec, k))
                    n_done += 1
                    yield ChunkDone(k, self._size(k), n_done, total)
            else:
                for k in self._run_dask(client, todo):
                    n_done += 1
                    yield ChunkDone(k, self._size(k), n_done, total)
            self._record_run(status="complete", finished=_now(), computed=len(self.computed))
        except BaseException as exc:
            with contextlib.suppress(Exception):
                self._record_run(status="interrupted"
                                 if isinstance(exc, (KeyboardInterrupt, GeneratorExit))
                                 else "failed", finished=_now(), computed=len(self.computed),
                                 in_flight=sorted(getattr(self, "_in_flight", [])),
                                 error=f"{type(exc).__name__}: {exc}")
            raise
        finally:
            self._release()

    def _size(self, k: int) -> int:
        a, b = self.spec.chunk_bounds(k)
        return b - a

    def _key(self, k: int) -> str:
        # unique per run, so that a resumed run never meets keys of an earlier one
        return f"softbond-sweep-{self.spec.hash[:12]}-{self._token}-{k:06d}"

    def _run_dask(self, client, todo: list[int]) -> Iterator[int]:
        import uuid

        from distributed import as_completed

        self._token = uuid.uuid4().hex[:8]
        self._in_flight: list[int] = []
        futures = {client.submit(compute_chunk, self.spec, k, key=self._key(k), pure=False): k
                   for k in todo}
        saved: set[int] = set()
        try:
            for fut in as_completed(list(futures)):
                k = futures[fut]
                self._save(self._result(fut, k))
                saved.add(k)
                fut.release()
                yield k
        except BaseException:
            # keep what has finished; note what was still running
            for fut, k in futures.items():
                if k not in saved and fut.status == "finished":
                    with contextlib.suppress(Exception):
                        self._save(fut.result(timeout=5))
                        saved.add(k)
            with contextlib.suppress(Exception):
                self._in_flight = self._running(client, futures.values(), saved)
            with contextlib.suppress(Exception):
                client.cancel([f for f, k in futures.items() if k not in saved])
            raise

    def _running(self, client, chunks, saved: set[int]) -> list[int]:
        """Chunks of this run that workers are executing now (not yet saved)."""
        keys = {self._key(k): k for k in chunks if k not in saved}
        try:
            per_worker = client.run(_executing_keys)
            running = {key for ks in per_worker.values() for key in ks}
        except Exception:  # fall back to what the scheduler has assigned
            running = {str(key) for ks in client.processing().values() for key in ks}
        return sorted(keys[r] for r in running if r in keys)

    def _result(self, fut, k: int) -> dict[str, Any]:
        try:
            return fut.result()
        except SoftbondError:
            raise
        except Exception as exc:
            name = type(exc).__name__
            if name == "KilledWorker":
                raise SolverError(
                    f"chunk {k}: the workers running it died repeatedly ({exc}); finished "
                    "chunks are kept: run the same command again to resume") from None
            raise SolverError(f"chunk {k} failed on a worker: {name}: {exc}") from None

    def run(self, client=None, progress: Callable[[ChunkDone], None] | None = None):
        """Compute the missing chunks and assemble the result.

        Returns
        -------
        xarray.Dataset
            See :meth:`assemble`.
        """
        if not self.fresh and self.is_up_to_date():
            return open_result(self.out)
        for ev in self.iter_run(client):
            if progress is not None:
                progress(ev)
        return self.assemble()

    # -- assembly ---------------------------------------------------------------
    def dataset(self):
        """The result as an :class:`xarray.Dataset` from the chunk files (all present).

        Dimensions: the grid axes in spec order, then ``V_hat`` (steady
        velocities), ``t_hat`` (observation times), ``fraction`` or
        ``hold_time`` (re-slide hold durations) as the variable needs.
        Float variables are NaN where the quantity does not exist;
        ``event`` (``reslide_event`` for the re-slide outputs) says why.
        Attributes: ``units = "1"`` (dimensionless) and ``long_name`` on
        every variable and coordinate (``flag_values``/``flag_meanings`` on
        the int8 ``event``, ``reslide_event`` and ``interior_peak``), the
        spec (TOML and normalised JSON) and its hash, and counts of each
        event (``n_completed``, ..., ``n_reslide_completed``, ...).

        Raises
        ------
        SolverError
            If a chunk file is missing or does not belong to this spec.
        """
        import xarray as xr

        spec = self.spec
        missing = sorted(set(range(spec.n_chunks)) - self.done_chunks())
        if missing:
            raise SolverError(f"{len(missing)} chunk(s) not computed yet (first: {missing[0]})")
        extra = spec.extra_coords()
        variables = spec.variables()
        flat = {}
        for name, edims in variables.items():
            shape = (spec.n_points, *(len(extra[d]) for d in edims))
            flat[name] = np.zeros(shape, np.int8) if name in _FLAG_VARIABLES \
                else np.empty(shape)
        covered = np.zeros(spec.n_points, dtype=np.int64)
        for k in range(spec.n_chunks):
            path = self._part(k)
            try:
                with np.load(path) as z:
                    if str(z["spec_hash"]) != spec.hash:
                        raise SolverError(f"{path} belongs to another spec; delete it and "
                                          "run again")
                    a, b = int(z["start"]), int(z["stop"])
                    if (a, b) != spec.chunk_bounds(k):
                        raise SolverError(f"{path} covers [{a}, {b}), expected "
                                          f"{spec.chunk_bounds(k)}")
                    for name in variables:
                        flat[name][a:b] = z[name]
                    covered[a:b] += 1
            except (OSError, ValueError, KeyError) as exc:
                raise SolverError(f"{path} is unreadable ({exc}); delete it and run "
                                  "again") from None
        if not np.all(covered == 1):  # pragma: no cover - guaranteed by chunk_bounds
            raise SolverError("chunks do not cover the grid exactly once")
        coords = {}
        for a in spec.axes:
            coords[a.name] = xr.Variable(a.name, np.asarray(a.values),
                                         {"long_name": _AXIS_LONG_NAMES[a.name], "units": "1",
                                          "spacing": a.spacing})
        long_extra = {"V_hat": "steady sliding velocity V/V*",
                      "t_hat": "time since the stop t/t*",
                      "fraction": "fraction of sigma0(V0)"}
        if spec.reslide is not None:
            long_extra["hold_time"] = ("hold duration kappa t_h = t_h/t* (relaxation time)"
                                       if spec.reslide.relax_units
                                       else "hold duration t_h/tau_w")
        for d, vals in extra.items():
            coords[d] = xr.Variable(d, np.asarray(vals), {"long_name": long_extra[d],
                                                          "units": "1"})
        data_vars = {}
        for name, edims in variables.items():
            arr = flat[name].reshape((*spec.shape, *flat[name].shape[1:]))
            long = _RELAX_OUTPUTS.get(name) or _RESLIDE_OUTPUTS.get(name) or next(
                ln for (v, ln) in _STEADY_OUTPUTS.values() if v == name)
            attrs = {"long_name": long, "units": "1", **_VARIABLE_ATTRS.get(name, {})}
            if name in _FLAG_VARIABLES:
                codes = _FLAG_VARIABLES[name]
                attrs = {"long_name": long,
                         "flag_values": np.array(list(codes.values()), np.int8),
                         "flag_meanings": " ".join(codes)}
            data_vars[name] = xr.Variable((*spec.dims, *edims), arr, attrs)
        attrs = {
            "title": spec.title or "softbond parameter sweep",
            "Conventions": "CF-1.8",
            "source": "softbond sweep (strong bond model of Singh & Juvekar)",
            "softbond_version": _version(),
            "spec_hash": spec.hash,
            "spec_toml": spec.text,
            "spec_json": json.dumps(spec.to_dict(), sort_keys=True),
            "spec_file": spec.source,
            "base_params": json.dumps(spec.base.to_dict()),
            "created": _now(),
            "n_points": spec.n_points,
            "n_chunks": spec.n_chunks,
            "chunk_size": spec.chunk_size,
        }
        if "event" in variables:
            ev = flat["event"]
            for name, code in EVENT_CODES.items():
                attrs[f"n_{name}"] = int(np.count_nonzero(ev == code))
        if "reslide_event" in variables:
            ev = flat["reslide_event"]
            for name, code in RESLIDE_EVENT_CODES.items():
                attrs[f"n_reslide_{name}"] = int(np.count_nonzero(ev == code))
        errs = [f"{i}: {m}" for i, m in self._all_messages()[:5]]
        if errs:
            attrs["solver_errors"] = "\n".join(errs)
        return xr.Dataset(data_vars, coords, attrs)

    def _all_messages(self) -> list[tuple[int, str]]:
        out = []
        for e in self.log():
            out.extend(tuple(m) for m in e.get("messages", []))
        return sorted(set(out))

    def assemble(self, *, keep_parts: bool = False):
        """Write the netCDF file atomically from the chunk files; return the Dataset.

        Masked values are written as ``_FillValue`` (``FILL_VALUE``), so the
        file holds no NaN; :func:`open_result` (or ``xarray.open_dataset``)
        reads them back as NaN. The parts directory is removed afterwards
        unless *keep_parts*.
        """
        ds = self.dataset()
        encoding = {}
        for name, var in {**ds.coords, **ds.data_vars}.items():
            if var.dtype.kind == "f":
                encoding[name] = {"_FillValue": FILL_VALUE if name in ds.data_vars else None}
        with atomic_path(self.out) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
        if not keep_parts:
            shutil.rmtree(self.parts, ignore_errors=True)
        return ds


def _executing_keys(dask_worker) -> list[str]:
    """On a worker: keys of the tasks it is executing (for the interruption record)."""
    return [str(ts.key) for ts in dask_worker.state.executing]


def _version() -> str:
    from . import __version__

    return __version__


def open_result(path: str | os.PathLike[str]):
    """Open a sweep's netCDF file as an :class:`xarray.Dataset` (loaded into memory).

    Fill values come back as NaN, exactly as :meth:`SweepRun.dataset` had them.
    """
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT while child processes are started (main thread only).

    A terminal's Ctrl-C goes to the whole process group; worker processes
    that inherit the ignored signal leave it to the client, which saves the
    finished chunks and shuts the cluster down in order.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@contextlib.contextmanager
def open_client(scheduler: str | None = None, n_workers: int | None = None,
                *, timeout: float = 20.0):
    """A dask.distributed client: an existing cluster or a new LocalCluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, ``tcp://HOST:PORT``. None starts a
        :class:`distributed.LocalCluster` on 127.0.0.1 with *n_workers*
        worker processes of one thread each (no dashboard), closed on exit.
    n_workers : int, optional
        Workers of the LocalCluster; default one per available core.
    timeout : float
        Seconds to wait when connecting, s.

    Raises
    ------
    ConfigError
        If the address is malformed or nothing answers there.
    """
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        if "://" not in scheduler:
            scheduler = f"tcp://{scheduler}"
        proto, _, rest = scheduler.partition("://")
        host, _, port = rest.rpartition(":")
        if proto not in ("tcp", "tls") or not host or not port.isdigit():
            raise ConfigError(f"--scheduler: {scheduler!r} is not an address like "
                              "tcp://HOST:PORT")
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"--scheduler: cannot connect to {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else (os.cpu_count() or 1)
    if n_workers is None:
        n_workers = cores
    if not 1 <= n_workers <= 4 * cores:
        # each worker is a process of ~200 MB; beyond a few per core they only compete
        raise ParameterError(f"n_workers must be between 1 and {4 * cores} (4 per core on this "
                             f"machine) for a local cluster; got {n_workers!r} (use "
                             "--scheduler for a larger cluster)")
    with _sigint_ignored():  # the worker processes inherit it: Ctrl-C is for the client
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.CRITICAL,
                               # its HTTP server (metrics) on a free port: the default
                               # 8787 warns whenever another cluster runs
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def run_sweep(spec: SweepSpec | str | os.PathLike[str], out: str | os.PathLike[str], *,
              client=None, fresh: bool = False, keep_parts: bool = False,
              progress: Callable[[ChunkDone], None] | None = None):
    """Run a sweep (resuming from ``<out>.parts/``) and write *out*.

    Parameters
    ----------
    spec : SweepSpec or path
        The spec, or a TOML file to load it from.
    out : path
        netCDF file to write.
    client : distributed.Client, optional
        None computes in this process (see :func:`open_client` for a cluster).
    fresh, keep_parts : bool
        See :class:`SweepRun` and :meth:`SweepRun.assemble`.
    progress : callable, optional
        Called with each :class:`ChunkDone`.

    Returns
    -------
    xarray.Dataset
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    run = SweepRun(spec, out, fresh=fresh)
    if run.is_up_to_date() and not fresh:
        return open_result(out)
    for ev in run.iter_run(client):
        if progress is not None:
            progress(ev)
    return run.assemble(keep_parts=keep_parts)

