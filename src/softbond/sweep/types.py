"""The sweep's vocabulary: grid axes, queries, the spec object and the output codes.

Plain frozen data with no parsing (see :mod:`softbond.sweep.spec`) and no
computation (see :mod:`softbond.sweep.evaluate`).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._results import ResultRepr
from ..dynamics import DEFAULT_DT
from ..errors import ParameterError
from ..inputs.catalog import sweep_axes
from ..inputs.params import StrongBondParams
from ..inputs.scales import relax_to_tau_w
from ..relaxation.events import COMPLETED, EVENTS

#: Format of the parts directory and of the spec hash; bump on any change
#: that makes old chunk files unusable.
FORMAT_VERSION = 1

#: Fill value written for masked values (netCDF's default for doubles).
FILL_VALUE = 9.969209968386869e36

#: Event codes of the ``event`` variable: the relaxation's own events
#: (:data:`softbond.relaxation.EVENTS`, numbered in that order: completed 0,
#: runaway 1, impasse 2; these numbers are the netCDF format) and two of the sweep's:
#: ``solver_error`` 3, and ``out_of_range`` 4: the model cannot be evaluated at that
#: grid point (a ParameterError from the model, e.g. a steady stress beyond the
#: largest double): the point's event, not the end of the sweep.
EVENT_CODES = {**{event: code for code, event in enumerate(EVENTS)}, "solver_error": 3,
               "out_of_range": 4}

#: Event codes of the ``reslide_event`` variable (same numbers as EVENT_CODES).
RESLIDE_EVENT_CODES = {COMPLETED: EVENT_CODES[COMPLETED], "solver_error": 3, "out_of_range": 4}

#: Codes of the ``interior_peak`` variable (-1 where the simulation failed).
INTERIOR_PEAK_CODES = {"not_computed": -1, "rising_at_end": 0, "interior_peak": 1}

def param_axes() -> tuple[str, ...]:
    """The sweepable bond parameters (the catalog's ``bonds`` rows with an axis)."""
    return tuple(a for a, q in sweep_axes().items() if q.group == "bonds")


def other_axes() -> tuple[str, ...]:
    """The other sweepable quantities (V0 = V0/V*, kappa, ...)."""
    return tuple(a for a, q in sweep_axes().items() if q.group != "bonds")


def axis_names() -> tuple[str, ...]:
    """Every axis a sweep spec's ``[grid]`` may have, read from the catalog."""
    return tuple(sweep_axes())


def axis_long_name(name: str) -> str:
    """The ``long_name`` attribute of the axis *name* (its catalog description)."""
    return sweep_axes()[name].description


def __getattr__(name: str):  # the tables as the catalog has them now
    if name == "AXIS_NAMES":
        return axis_names()
    if name == "_PARAM_AXES":
        return param_axes()
    if name == "_AXIS_LONG_NAMES":
        return {a: q.description for a, q in sweep_axes().items()}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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

#: rough cost per grid point, in seconds of one core, for the default chunk size and the
#: cost limit: a relaxation path with its summaries, a steady velocity, and the rest of a
#: point; measured 0.5-1.0 ms a relaxation point (base and gelatin sets, folds, 3-4 times
#: and 2-3 fractions), 1.5 us a steady velocity and 0.07 ms a point (with the bond
#: fractions), so the estimate is 1.1-2.2x the cost (it was 25-160x before the relaxation
#: and the steady law were compiled)
_COST_RELAX, _COST_STEADY_PER_V, _COST_CHEAP = 1e-3, 2e-6, 1e-4
#: slide_hold_slide, seconds per hold at dt = 0.01 (see _reslide_cost): a constant, a
#: term in the re-slide duration times the strong-bond lifetime 1/(u_s tau_ws) (cohorts
#: live that long), and one in the hold time; fitted to 0.02-2.5 s a hold measured over
#: u_s = 0.1...1, kappa = 1e-3...0.1, holds of 1-1e4 tau_w (within about 2x)
_COST_HOLD, _COST_RESLIDE_LIFETIME, _COST_HOLD_PER_T = 0.05, 2e-4, 1.5e-4
#: the default chunk (one dask task): at most _CHUNK_SECONDS of estimated work, and at
#: least _MIN_CHUNKS chunks (balance over the workers, little lost to a kill) unless that
#: would make chunks cheaper than _MIN_CHUNK_SECONDS: dask spends 2.5-4 ms of CPU on a
#: task (scheduler, worker, nanny and client, measured on a LocalCluster of 2), a sixth
#: of a 20-ms chunk; such a sweep gets a power of two of chunks of at least that cost
#: (4 for 320 relaxation points), which 2, 4, 8 or 16 workers share evenly
_CHUNK_SECONDS, _MIN_CHUNKS, _MIN_CHUNK_SECONDS = 2.0, 16, 0.08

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
        """Hold times and re-slide duration in τ_w at stiffness ratio *kappa*
        (ParameterError where one is not a finite number of τ_w)."""
        holds = np.asarray(self.hold_times, dtype=np.float64)
        if self.relax_units:
            holds = np.atleast_1d(relax_to_tau_w(holds, kappa, "hold_times_relax"))
        re = self.reslide_duration
        if re is not None and self.reslide_relax_units:
            re = relax_to_tau_w(re, kappa, "reslide_duration_relax")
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

    @cached_property
    def hash(self) -> str:
        """SHA-256 of the normalised spec and the softbond version (hex).

        Two specs with the same hash compute the same numbers, so finished
        chunks of one can be reused by the other. Computed once (a sweep
        asks for it about three times a chunk; the spec is frozen).
        """
        from .. import __version__

        blob = json.dumps({"spec": self.to_dict(), "softbond": __version__}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()
