"""Protocol files for the time-dependent model (``softbond simulate``).

A protocol file is TOML; every value is dimensionless, times are in τ_w
(t̂) unless the key ends in ``_relax`` (relaxation time κ t̂ = t/t*)::

    kappa = 1e-3                 # K_b/(M N0) = tau_w/t*, required
    preset = "base"              # optional base parameter set (default: base)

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

import difflib
import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from . import _toml
from .dynamics import Segment
from .errors import ConfigError, ParameterError
from .params import StrongBondParams, preset

__all__ = ["HoldSlideSpec", "ProtocolSpec", "load_protocol", "loads_protocol"]

_TOP = ("kappa", "preset", "bonds", "initial", "solver", "segment", "slide_hold_slide")
_INITIAL = ("state", "V_hat")
_SOLVER = ("dt", "max_step", "min_step", "prune_tol", "max_stretch_step", "max_steps",
           "max_cohorts")
_SEGMENT = ("kind", "V_hat", "duration", "duration_relax")
_SHS = ("V_hat", "hold_times", "hold_times_relax", "reslide_duration",
        "reslide_duration_relax")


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
    """

    source: str
    kappa: float
    params: StrongBondParams
    initial: str = "rest"
    initial_V_hat: float | None = None
    segments: tuple[Segment, ...] = ()
    slide_hold_slide: HoldSlideSpec | None = None
    solver: dict[str, Any] = field(default_factory=dict)

    @property
    def total_time(self) -> float:
        """Simulated time the protocol covers, τ_w (for progress bars)."""
        if self.slide_hold_slide is not None:
            s = self.slide_hold_slide
            re = s.reslide_duration if s.reslide_duration is not None else 0.0
            return float(sum(s.hold_times) + len(s.hold_times) * re)
        return float(sum(seg.duration for seg in self.segments))


def _fail(source: str, where: str, reason: str) -> ConfigError:
    return ConfigError(f"{source}: {where}: {reason}" if where else f"{source}: {reason}")


def _check_keys(source: str, where: str, table: Mapping[str, Any], allowed) -> None:
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise _fail(source, f"{where}{key}" if where else key,
                        f"unknown key{hint}; allowed: {', '.join(allowed)}")


def _table(source: str, data: Mapping[str, Any], key: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise _fail(source, key, f"must be a table ([{key}]); got {type(value).__name__}")
    return dict(value)


def _number(source: str, where: str, value: Any, *, positive: bool = False,
            nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _fail(source, where, f"must be a number; got {value!r}")
    try:
        v = float(value)
    except OverflowError:
        raise _fail(source, where, "must be finite; got an integer too large for a "
                                   "float") from None
    if not math.isfinite(v):
        raise _fail(source, where, f"must be finite; got {value!r}")
    if positive and not v > 0:
        raise _fail(source, where, f"must be > 0; got {value!r}")
    if nonneg and not v >= 0:
        raise _fail(source, where, f"must be >= 0; got {value!r}")
    return v


def _relax_to_tau_w(source: str, where: str, value: float, kappa: float) -> float:
    """*value* (kappa t_hat) in tau_w, which must stay a finite number."""
    t = value / kappa
    if not math.isfinite(t):
        raise _fail(source, where, f"{value!r} / kappa = {t!r} tau_w; the time in tau_w must "
                                   "be finite (kappa is too small for it)")
    return t


def _duration(source: str, where: str, table: Mapping[str, Any], key: str, kappa: float,
              *, required: bool) -> float | None:
    has_t, has_r = key in table, f"{key}_relax" in table
    if has_t and has_r:
        raise _fail(source, f"{where}{key}", f"give {key} (tau_w) or {key}_relax "
                                             "(kappa t_hat), not both")
    if has_t:
        return _number(source, f"{where}{key}", table[key], positive=True)
    if has_r:
        return _relax_to_tau_w(source, f"{where}{key}_relax",
                               _number(source, f"{where}{key}_relax", table[f"{key}_relax"],
                                       positive=True), kappa)
    if required:
        raise _fail(source, f"{where}{key}", f"missing ({key} in tau_w or {key}_relax in "
                                             "kappa t_hat)")
    return None


def parse_protocol(data: Mapping[str, Any], source: str = "<protocol>") -> ProtocolSpec:
    """Build a :class:`ProtocolSpec` from a parsed TOML mapping."""
    _check_keys(source, "", data, _TOP)
    if "kappa" not in data:
        raise _fail(source, "kappa", "missing (the stiffness ratio K_b/(M N0), > 0)")
    kappa = _number(source, "kappa", data["kappa"], positive=True)

    name = data.get("preset", "base")
    if not isinstance(name, str):
        raise _fail(source, "preset", f"must be a string; got {name!r}")
    try:
        params = preset(name)
        bonds = _table(source, data, "bonds")
        if bonds:
            _check_keys(source, "bonds.", bonds, (*StrongBondParams.field_names(), "u_s"))
            bad = [k for k, v in bonds.items()
                   if isinstance(v, bool) or not isinstance(v, numbers.Real)]
            if bad:
                raise _fail(source, f"bonds.{bad[0]}", f"must be a number; got {bonds[bad[0]]!r}")
            params = params.replace(_source="bonds", **bonds)
    except ParameterError as exc:
        where = "preset" if "preset" in str(exc) else "bonds"
        raise _fail(source, where, str(exc)) from None

    init = _table(source, data, "initial")
    _check_keys(source, "initial.", init, _INITIAL)
    state = init.get("state", "rest")
    if state not in ("rest", "empty", "steady"):
        raise _fail(source, "initial.state", f"must be 'rest', 'empty' or 'steady'; got "
                                             f"{state!r}")
    init_v = None
    if state == "steady":
        if "V_hat" not in init:
            raise _fail(source, "initial.V_hat", "missing (needed for state = 'steady')")
        init_v = _number(source, "initial.V_hat", init["V_hat"], positive=True)
    elif "V_hat" in init:
        raise _fail(source, "initial.V_hat", f"only for state = 'steady' (state is {state!r})")

    solver = _table(source, data, "solver")
    _check_keys(source, "solver.", solver, _SOLVER)
    opts: dict[str, Any] = {}
    for k, v in solver.items():
        if k in ("max_steps", "max_cohorts"):
            low = 1 if k == "max_steps" else 1000
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise _fail(source, f"solver.{k}", f"must be an integer >= {low}; got {v!r}")
            opts[k] = v
        else:
            opts[k] = _number(source, f"solver.{k}", v, positive=True)

    has_seg, has_shs = "segment" in data, "slide_hold_slide" in data
    if has_seg == has_shs:
        raise _fail(source, "", "give either [[segment]] legs or one [slide_hold_slide] table"
                    + (", not both" if has_seg else ""))
    if has_shs:
        shs = _table(source, data, "slide_hold_slide")
        _check_keys(source, "slide_hold_slide.", shs, _SHS)
        w = "slide_hold_slide."
        if "V_hat" not in shs:
            raise _fail(source, w + "V_hat", "missing (sliding velocity, > 0)")
        V = _number(source, w + "V_hat", shs["V_hat"], positive=True)
        hk = [k for k in ("hold_times", "hold_times_relax") if k in shs]
        if len(hk) != 1:
            raise _fail(source, w + "hold_times", "give hold_times (tau_w) or hold_times_relax"
                                                  " (kappa t_hat), one of them")
        raw = shs[hk[0]]
        if not isinstance(raw, list) or not raw:
            raise _fail(source, w + hk[0], f"must be a non-empty list of numbers; got {raw!r}")
        holds = tuple(_number(source, f"{w}{hk[0]}[{i}]", v, positive=True)
                      for i, v in enumerate(raw))
        if hk[0].endswith("_relax"):
            holds = tuple(_relax_to_tau_w(source, f"{w}{hk[0]}[{i}]", h, kappa)
                          for i, h in enumerate(holds))
        re = _duration(source, w, shs, "reslide_duration", kappa, required=False)
        spec = ProtocolSpec(source, kappa, params, "steady", V, (),
                            HoldSlideSpec(V, holds, re), opts)
        return _finite_total(spec, w + hk[0])

    legs = data["segment"]
    if not isinstance(legs, list) or not legs or not all(isinstance(s, Mapping) for s in legs):
        raise _fail(source, "segment", "must be one or more [[segment]] tables")
    segs = []
    for i, leg in enumerate(legs):
        w = f"segment[{i}]."
        _check_keys(source, w, leg, _SEGMENT)
        kind = leg.get("kind")
        if kind not in ("slide", "hold"):
            raise _fail(source, w + "kind", f"must be 'slide' or 'hold'; got {kind!r}")
        dur = _duration(source, w, leg, "duration", kappa, required=True)
        if kind == "slide":
            if "V_hat" not in leg:
                raise _fail(source, w + "V_hat", "missing (puller velocity of a slide, >= 0)")
            V = _number(source, w + "V_hat", leg["V_hat"], nonneg=True)
        else:
            if "V_hat" in leg:
                raise _fail(source, w + "V_hat", "a hold has no velocity (the puller stops)")
            V = 0.0
        try:
            segs.append(Segment(kind, dur, V))
        except ParameterError as exc:
            raise _fail(source, f"segment[{i}]", str(exc)) from None
    return _finite_total(ProtocolSpec(source, kappa, params, state, init_v, tuple(segs), None,
                                      opts), "segment")


def _finite_total(spec: ProtocolSpec, where: str) -> ProtocolSpec:
    """*spec*, if its total simulated time is a finite number of tau_w."""
    if not math.isfinite(spec.total_time):
        raise _fail(spec.source, where, "the protocol's total time overflows (the durations "
                                        "add up to more than the largest float)")
    return spec


def loads_protocol(text: str, source: str = "<string>") -> ProtocolSpec:
    """Parse protocol TOML text (see the module docstring)."""
    return parse_protocol(_toml.loads(text, source), source)


def load_protocol(path: str | os.PathLike[str]) -> ProtocolSpec:
    """Read and parse a protocol file.

    Raises
    ------
    ConfigError
        Naming the file, the key and the reason.
    """
    return loads_protocol(_toml.read_text(path, "protocol file"), str(path))
