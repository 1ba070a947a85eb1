"""Protocol files for the time-dependent model (``softbond simulate``).

A protocol file is TOML; every value is dimensionless, times are in τ_w
(t̂) unless the key ends in ``_relax`` (relaxation time κ t̂ = t/t*)::

    kappa = 1e-3                 # K_b/(M N0) = tau_w/t* (required unless the preset's
                                 # physical system gives it, as gelatin-5pct's does)
    preset = "base"              # optional base experiment (default: base)

    [bonds]                      # optional overrides of the preset
    gamma_hat = 0.1895

    [initial]                    # optional; default state = "rest"
    state = "steady"             # "rest", "empty" or "steady"
    V_hat = 5.0                  # sliding velocity, for state = "steady"

    [solver]                     # optional
    dt = 0.01                    # resolution (error ~ dt^2)
    max_step = 5.0               # largest step, tau_w

    [[segment]]                  # legs of the puller's motion, in order
    kind = "slide"               # "slide" or "hold"
    V_hat = 5.0                  # puller velocity (slide only)
    duration = 200.0             # tau_w ... or duration_relax = 0.2

    [[segment]]
    kind = "hold"
    duration_relax = 10.0

Instead of ``[[segment]]`` a file may hold one slide-hold-slide series::

    [slide_hold_slide]
    V_hat = 1.0                  # sliding velocity before and after each hold
    hold_times = [1, 10, 100]    # tau_w ... or hold_times_relax = [...]
    reslide_duration = 60.0      # optional, tau_w (or reslide_duration_relax)

Unknown tables or keys, missing or ill-typed values, values out of range
and malformed TOML raise :class:`~softbond.errors.ConfigError` naming the
file, the key and the reason.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..dynamics import Segment
from ..errors import ParameterError
from . import _toml
from ._tables import (
    Key,
    check_keys,
    fail,
    join,
    number,
    numbers_list,
    read_bonds,
    read_table,
    table,
    time_key,
)
from .catalog import CATALOG, KAPPA_MAX
from .config import apply_flags
from .experiments import Experiment
from .experiments import experiment as named_experiment
from .params import StrongBondParams
from .scales import relax_to_tau_w

__all__ = ["KAPPA_RTOL", "HoldSlideSpec", "ProtocolSpec", "load_protocol", "loads_protocol",
           "parse_protocol"]

#: relative difference allowed between a protocol's kappa and the experiment's
KAPPA_RTOL = 1e-9

_TOP = ("kappa", "preset", "bonds", "initial", "solver", "segment", "slide_hold_slide")
_POSITIVE = {"positive": True}
#: the tables of a protocol file, key by key (the _relax twins are read by _duration)
#: kappa: a number here, its range checked once, by the catalog's row, where it is used
KAPPA = Key("kappa", what=f"the stiffness ratio K_b/(M N0), > 0 and <= {KAPPA_MAX:g}",
            ranges={"finite": False})
PRESET = Key("preset", "string", default="base")
INITIAL = (Key("state", "string", default="rest", choices=("rest", "empty", "steady")),
           Key("V_hat", what="needed for state = 'steady'", ranges=_POSITIVE))
SOLVER = (*(Key(k, ranges=_POSITIVE) for k in ("dt", "max_step", "min_step", "prune_tol",
                                               "max_stretch_step")),
          Key("max_steps", "integer", ranges={"lo": 1}),
          Key("max_cohorts", "integer", ranges={"lo": 1000}))
SEGMENT = (Key("kind", "string", required=True, choices=("slide", "hold"),
               what="'slide' or 'hold'"),
           Key("V_hat", what="puller velocity of a slide, >= 0", ranges={"nonneg": True}),
           Key("duration", "any"), Key("duration_relax", "any"))
SLIDE_HOLD_SLIDE = (Key("V_hat", required=True, what="sliding velocity, > 0", ranges=_POSITIVE),
                    *(Key(k, "any") for k in ("hold_times", "hold_times_relax",
                                              "reslide_duration", "reslide_duration_relax")))


@dataclass(frozen=True)
class HoldSlideSpec:
    """A slide-hold-slide series: velocity, hold times and re-slide length (τ_w)."""

    V_hat: float
    hold_times: tuple[float, ...]
    reslide_duration: float | None = None


@dataclass(frozen=True)
class ProtocolSpec:
    """A parsed protocol file.

    Attributes
    ----------
    source : str
        The file name (for messages).
    kappa : float
        κ = K_b/(M N0), dimensionless.
    params : StrongBondParams
    initial : str
        ``"rest"``, ``"empty"`` or ``"steady"``.
    initial_V_hat : float or None
    segments : tuple of Segment
        The legs (empty for a slide-hold-slide file).
    slide_hold_slide : HoldSlideSpec or None
    solver : dict
        Keyword options for :func:`softbond.simulate`.
    experiment : Experiment or None
        What the run uses (bonds, system, κ), with the provenance of each value.
    """

    source: str
    kappa: float
    params: StrongBondParams
    initial: str = "rest"
    initial_V_hat: float | None = None
    segments: tuple[Segment, ...] = ()
    slide_hold_slide: HoldSlideSpec | None = None
    solver: dict[str, Any] = field(default_factory=dict)
    experiment: Experiment | None = None

    @property
    def total_time(self) -> float:
        """Simulated time the protocol covers, τ_w (for progress bars)."""
        if self.slide_hold_slide is not None:
            s = self.slide_hold_slide
            re = s.reslide_duration if s.reslide_duration is not None else 0.0
            return float(sum(s.hold_times) + len(s.hold_times) * re)
        return float(sum(seg.duration for seg in self.segments))


def _relax_to_tau_w(source: str, where: str, value: float, kappa: float) -> float:
    """*value* (kappa t_hat) in tau_w (:func:`softbond.inputs.scales.relax_to_tau_w`)."""
    try:
        return relax_to_tau_w(value, kappa, where)
    except ParameterError as exc:
        raise fail(source, where, exc.reason, value) from None


def _duration(source: str, where: str, data: Mapping[str, Any], key: str, kappa: float,
              *, required: bool) -> float | None:
    """*key* (tau_w) or *key*_relax (kappa t_hat, turned into tau_w) of the table at *where*."""
    given = time_key(source, where, data, key, required=required)
    if given is None:
        return None
    w = join(where, given)
    t = number(source, w, data[given], positive=True)
    return _relax_to_tau_w(source, w, t, kappa) if given != key else t


def _base(source: str, data: Mapping[str, Any], given: Experiment | None, origin: str
          ) -> tuple[Experiment, float | None]:
    """The experiment the protocol starts from and the protocol's own kappa:
    *given* (from ``--params``/``--preset``, named by *origin*) or the
    protocol's ``preset`` key (default ``"base"``), never both."""
    top = read_table(source, "", {k: data[k] for k in ("kappa", "preset") if k in data},
                     (KAPPA, PRESET))
    if given is not None:
        if "preset" in data:
            raise fail(source, "preset", f"preset = {data['preset']!r} and {origin} both give "
                                         "the base parameter set; give one of them",
                       data["preset"])
        return given, top.get("kappa")
    try:
        return named_experiment(top["preset"]), top.get("kappa")
    except ParameterError as exc:
        raise fail(source, "preset", str(exc), top["preset"]) from None


def _kappa(source: str, own: float | None, base: Experiment, given: bool, origin: str
           ) -> float:
    """The run's kappa: a command-line --kappa; else the protocol's, which
    must agree with the one a --params/--preset experiment gives (to
    KAPPA_RTOL: two sources, neither more specific) and overrides its own
    preset's; else the experiment's (its system's τ_w/t*)."""
    if base.provenance("kappa").startswith("flag "):
        return base.kappa
    other = base.kappa
    if own is not None:
        if given and other is not None and not math.isclose(own, other, rel_tol=KAPPA_RTOL):
            raise fail(source, "kappa", f"kappa = {own!r}, but {origin} gives kappa = "
                                        f"{other!r}; remove one, or make them agree", own)
        return own  # the file's own kappa over its own preset's
    if other is not None:
        return other
    if given:
        raise fail(source, "kappa", f"missing, and {origin} has no physical system with K_b "
                                    "and molecular values (tau_w, or M and N0) to give kappa "
                                    "= K_b/(M N0); add kappa to the protocol")
    raise fail(source, "kappa", f"missing ({KAPPA.what})")


def parse_protocol(data: Mapping[str, Any], source: str = "<protocol>",
                   experiment: Experiment | None = None, *, origin: str = "",
                   flags: Mapping[str, tuple[Any, str]] | None = None) -> ProtocolSpec:
    """Build a :class:`ProtocolSpec` from a parsed TOML mapping.

    Parameters
    ----------
    data : mapping
        The protocol file's TOML.
    source : str
        Its name, for messages.
    experiment : Experiment, optional
        The experiment the run starts from (``--params``/``--preset``;
        *origin* names it in messages); the protocol may then not name a
        preset, and its ``kappa``, if any, must agree with the experiment's.
        Without it, the protocol's ``preset`` (default ``"base"``).
    flags : mapping, optional
        Command-line values (catalog name -> (value, flag)): the most
        specific, over the protocol's ``[bonds]`` and ``kappa``.
    """
    check_keys(source, "", data, _TOP)
    flags = dict(flags or {})
    base, own_kappa = _base(source, data, experiment, origin)
    bonds = data.get("bonds", {})
    if isinstance(bonds, Mapping):  # a command-line value is the more specific
        bonds = {k: v for k, v in bonds.items() if k not in flags
                 and not (k in ("u_ws", "u_s") and ({"u_ws", "u_s"} & set(flags)))}
    _, params = read_bonds(source, "bonds", bonds, base.params)
    sources = dict(base.sources)
    sources.update({CATALOG[k].sets or k: f"file {source} [bonds]" for k in bonds
                    if k in CATALOG})
    params = apply_flags(params, {k: v for k, (v, _f) in flags.items()
                                     if CATALOG[k].group == "bonds"}, flags)
    for k, (_v, f) in flags.items():
        sources[CATALOG[k].sets or k] = f"flag {f}"
    if "kappa" in flags:  # checked once, here, by the catalog's row
        value, flag = flags["kappa"]
        try:
            base = base.replace(kappa=value, sources={**base.sources, "kappa": f"flag {flag}"})
        except ParameterError as exc:
            raise ParameterError(f"{flag}: {exc}", key="kappa", value=value,
                                 reason=exc.reason, source="command line") from None
    kappa = _kappa(source, own_kappa, base, experiment is not None, origin)
    if kappa is own_kappa:
        sources["kappa"] = f"file {source}"
    try:
        exp = base.replace(params=params, kappa=kappa, sources=sources)
    except ParameterError as exc:  # the file's kappa out of its range
        raise fail(source, "kappa", exc.reason, kappa) from None

    init = read_table(source, "initial", data.get("initial", {}), INITIAL)
    state = init["state"]
    if state == "steady" and "V_hat" not in init:
        raise fail(source, "initial.V_hat", "missing (needed for state = 'steady')")
    if state != "steady" and "V_hat" in init:
        raise fail(source, "initial.V_hat", f"only for state = 'steady' (state is {state!r})")
    opts = read_table(source, "solver", data.get("solver", {}), SOLVER)

    has_seg, has_shs = "segment" in data, "slide_hold_slide" in data
    if has_seg == has_shs:
        raise fail(source, "", "give either [[segment]] legs or one [slide_hold_slide] table"
                   + (", not both" if has_seg else ""))
    if has_shs:
        return _slide_hold_slide(source, data["slide_hold_slide"], exp, opts)
    legs = data["segment"]
    if not isinstance(legs, list) or not legs or not all(isinstance(s, Mapping) for s in legs):
        raise fail(source, "segment", "must be one or more [[segment]] tables")
    segs = []
    for i, leg in enumerate(legs):
        w = f"segment[{i}]"
        seg = read_table(source, w, leg, SEGMENT)
        dur = _duration(source, w, leg, "duration", kappa, required=True)
        if seg["kind"] == "slide" and "V_hat" not in seg:
            raise fail(source, w + ".V_hat", "missing (puller velocity of a slide, >= 0)")
        if seg["kind"] == "hold" and "V_hat" in seg:
            raise fail(source, w + ".V_hat", "a hold has no velocity (the puller stops)")
        try:
            segs.append(Segment(seg["kind"], dur, seg.get("V_hat", 0.0)))
        except ParameterError as exc:
            raise fail(source, w, str(exc)) from None
    return _finite_total(ProtocolSpec(source, kappa, params, state, init.get("V_hat"),
                                      tuple(segs), None, opts, exp), "segment")


def _slide_hold_slide(source: str, value: Any, exp: Experiment, opts) -> ProtocolSpec:
    """The ``[slide_hold_slide]`` table of a protocol file."""
    kappa = exp.kappa
    w = "slide_hold_slide"
    shs = table(source, w, value)
    V = read_table(source, w, shs, SLIDE_HOLD_SLIDE)["V_hat"]
    hk = time_key(source, w, shs, "hold_times", required=True)
    where = join(w, hk)
    holds = numbers_list(source, where, shs[hk], positive=True)
    if hk.endswith("_relax"):
        holds = tuple(_relax_to_tau_w(source, join(where, i), h, kappa)
                      for i, h in enumerate(holds))
    re = _duration(source, w, shs, "reslide_duration", kappa, required=False)
    spec = ProtocolSpec(source, kappa, exp.params, "steady", V, (),
                        HoldSlideSpec(V, holds, re), opts, exp)
    return _finite_total(spec, where)


def _finite_total(spec: ProtocolSpec, where: str) -> ProtocolSpec:
    """*spec*, if its total simulated time is a finite number of tau_w."""
    if not math.isfinite(spec.total_time):
        raise fail(spec.source, where, "the protocol's total time overflows (the durations "
                                        "add up to more than the largest float)")
    return spec


def loads_protocol(text: str, source: str = "<string>", experiment: Experiment | None = None,
                   **options: Any) -> ProtocolSpec:
    """Parse protocol TOML text (see the module docstring and :func:`parse_protocol`)."""
    return parse_protocol(_toml.loads(text, source), source, experiment, **options)


def load_protocol(path: str | os.PathLike[str], experiment: Experiment | None = None,
                  **options: Any) -> ProtocolSpec:
    """Read and parse a protocol file (the arguments of :func:`parse_protocol`).

    Raises
    ------
    ConfigError
        Naming the file, the key and the reason.
    """
    source = str(path)
    data = _toml.loads(_toml.read_text(path, "protocol file"), source)
    return parse_protocol(data, source, experiment, **options)
