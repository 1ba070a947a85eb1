"""The one catalog of model quantities: each quantity declared once.

A :class:`Quantity` row holds what every interface needs to know about one
input of the model: its name, symbol, one-line description, unit (or
"dimensionless"), allowed range with open or closed ends, default, kind
(``"real"``, ``"integer"`` or ``"choice"``) and whether it is naturally
log-scaled. From the rows are made (each reading :data:`CATALOG` when it is
used, so a row added there appears everywhere):

- the validation of :class:`~softbond.inputs.params.StrongBondParams` (group
  ``"bonds"``) and of an :class:`~softbond.inputs.experiments.Experiment`'s
  V̂0 and κ (group ``"experiment"``);
- the command-line flags (``--u-ws``, ``--kappa``, ``--sigma-star``; see
  :func:`softbond.cli._common.add_param_flags`);
- the keys of a parameter file's ``[bonds]``, ``[experiment]`` and
  ``[system]`` tables, with their range checks (:mod:`softbond.inputs.config`),
  and of a protocol file's ``[bonds]``;
- the explorer's controls (:data:`softbond.explore._model.FIELDS`);
- a sweep's axes and their long names (:mod:`softbond.sweep.types`);
- the parameter table of the documentation (:func:`markdown_table`).

Reading a row: ``quantity("kappa").check(1e-3)``, ``quantity("u_ws").flag``,
``quantities("bonds")``. Adding a quantity: one :class:`Quantity` in
:data:`CATALOG` (a bond parameter also needs its field in
:class:`StrongBondParams`, which checks that the two agree).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .._checks import as_int, as_real
from ..errors import ParameterError

__all__ = ["CATALOG", "GROUPS", "KAPPA_MAX", "Quantity", "markdown_table", "quantities",
           "quantity"]

#: κ above this is a rigid block to every digit (the time-dependent model's limit).
KAPPA_MAX = 1e6

#: Where a group's values live and which table of a parameter file holds them.
GROUPS = {
    "bonds": "the dimensionless bond parameters (StrongBondParams; a file's [bonds])",
    "experiment": "the run: pulling velocity and stiffness ratio (a file's [experiment])",
    "system": "the physical scales (PhysicalSystem; a file's [system], values with units)",
}
KINDS = ("real", "integer", "choice")


@dataclass(frozen=True, slots=True)
class Quantity:
    """One model quantity: a row of :data:`CATALOG`.

    Attributes
    ----------
    name : str
        Its name in Python, in files and (with ``-`` for ``_``) as a flag.
    symbol : str
        The paper's symbol, in Unicode (``"τ_ws"``).
    description : str
        One line: what it is, with its defining ratio.
    unit : str
        SI unit (``"Pa"``) or ``"dimensionless"``.
    kind : {"real", "integer", "choice"}
    default : float, int, str or None
        The value when none is given (None: no default; required where used).
    lo, hi : float or None
        Range ends (None: unbounded).
    lo_open, hi_open : bool
        Whether the end itself is excluded.
    finite : bool
        Whether ±inf is refused (``False``: ``inf`` allowed within the range).
    choices : tuple of str
        The allowed strings of a ``"choice"``.
    log : bool
        Naturally log-scaled (log sliders, log sweep ranges).
    group : str
        A key of :data:`GROUPS`: where the value lives.
    dimension : str
        The physical dimension of a ``"system"`` quantity (a name of
        :data:`softbond.inputs._pint.DIMENSIONS`), else ``"dimensionless"``.
    axis : str or None
        Its name as a sweep axis (None: not sweepable).
    soft : (float, float) or None
        The explorer slider's box (the tested range); None: no slider.
    step : float
        The slider's step (of the value, or of its log10).
    example : float or None
        The explorer's starting value when *default* is None.
    flag_name : str or None
        The command-line flag, when not ``"--" + name`` in kebab case.
    sets : str or None
        For an alternative input, the quantity it sets (``u_s`` sets
        ``u_ws = u_w/u_s``); None for a quantity held as it is.
    """

    name: str
    symbol: str
    description: str
    unit: str = "dimensionless"
    kind: str = "real"
    default: Any = None
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    finite: bool = True
    choices: tuple[str, ...] = ()
    log: bool = False
    group: str = "bonds"
    dimension: str = "dimensionless"
    axis: str | None = None
    soft: tuple[float, float] | None = None
    step: float = 0.01
    example: float | None = None
    flag_name: str | None = None
    sets: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError(f"quantity {self.name}: kind must be one of {KINDS}; "
                                 f"got {self.kind!r}")
        if self.group not in GROUPS:
            raise ParameterError(f"quantity {self.name}: group must be one of "
                                 f"{tuple(GROUPS)}; got {self.group!r}")
        if self.kind == "choice" and self.default is not None \
                and self.default not in self.choices:
            raise ParameterError(f"quantity {self.name}: default {self.default!r} is not "
                                 f"one of its choices {self.choices}")

    # -- how interfaces name it ---------------------------------------------
    @property
    def flag(self) -> str:
        """The command-line flag (``--u-ws``)."""
        return self.flag_name or "--" + self.name.replace("_", "-").lower()

    @property
    def label(self) -> str:
        """``name (description)``, how a message names it."""
        return f"{self.name} ({self.description})"

    @property
    def range_text(self) -> str:
        """The allowed values in words (``"finite and > 0"``, ``"one of 'a', 'b'"``)."""
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        text = " and ".join(parts) or "any number"
        if self.kind == "integer":
            return f"an integer {text}" if parts else "an integer"
        if self.finite and not self._bounded:
            return f"finite and {text}" if parts else "finite"
        return text if self.finite else f"{text} (inf allowed)"

    @property
    def _bounded(self) -> bool:
        """Both ends finite numbers: the range itself excludes ±inf."""
        return self.lo is not None and self.hi is not None

    @property
    def help(self) -> str:
        """One line for ``--help`` and the docs: description, unit, range, default."""
        unit = "" if self.unit == "dimensionless" else f" [{self.unit}]"
        default = "" if self.default is None else f"; default {_shown(self.default)}"
        return f"{self.description}{unit}; {self.range_text}{default}"

    # -- the one check ------------------------------------------------------
    def check(self, value: Any, name: str | None = None) -> Any:
        """*value* checked against the row: a float, int or str in range.

        *name* labels the message (default: :attr:`label`). Raises
        :class:`~softbond.errors.ParameterError` with ``key`` = the
        quantity's name, ``value`` = *value* and ``reason`` = what is wrong.
        """
        if self.kind == "real" and type(value) in (float, int) and self._inside(value):
            return float(value)  # the common case, without numpy: every field of every set
        label = self.label if name is None else name
        try:
            if self.kind == "choice":
                if not isinstance(value, str) or value not in self.choices:
                    reason = f"must be {self.range_text}; got {value!r}"
                    raise ParameterError(f"{label} {reason}", reason=reason)
                return value
            if self.kind == "integer":
                return as_int(value, label, lo=None if self.lo is None else
                              math.floor(self.lo) + (1 if self.lo_open else 0),
                              hi=None if self.hi is None else
                              math.ceil(self.hi) - (1 if self.hi_open else 0))
            reason = "" if self.finite else " (inf allowed)"
            return as_real(value, label, lo=self.lo, hi=self.hi, lo_open=self.lo_open,
                           hi_open=self.hi_open, finite=self.finite and not self._bounded,
                           reason=reason if self.hi is None else "")
        except ParameterError as exc:
            exc.key, exc.value = self.name, value
            raise

    def _inside(self, value: float | int) -> bool:
        """Whether the plain number *value* is allowed (False: let the checker
        say why, NaN included)."""
        try:
            v = float(value)
        except OverflowError:
            return False
        if v != v or ((self.finite or self._bounded) and v in (math.inf, -math.inf)):
            return False
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        return self.hi is None or (v < self.hi if self.hi_open else v <= self.hi)

    def parse(self, text: str) -> Any:
        """The value of a command-line word: syntax only (a number, an integer,
        a string); the range is checked once, by :meth:`check`, where the
        value is used."""
        text = text.strip()
        if self.kind == "choice":
            return text
        if self.kind == "integer":
            return int(text)
        v = float(text)
        if math.isnan(v):
            raise ValueError("NaN is not allowed")
        return v


def _shown(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def _bond(name, symbol, description, default, *, lo=0.0, lo_open=True, finite=True,
          log=True, soft=None, step=0.01, axis=True, **more) -> Quantity:
    return Quantity(name, symbol, description, default=default, lo=lo, lo_open=lo_open,
                    finite=finite, log=log, group="bonds", axis=name if axis else None,
                    soft=soft, step=step, **more)


#: The paper's only printed value of γ̂ (Fig 7); used for Figs 1-6 too.
PAPER_GAMMA_HAT = 0.1895

_ROWS = (
    # the bond parameters (StrongBondParams; docs/model.md §2; defaults: Figs 1-6)
    _bond("u_w", "u_w", "weak-bond rupture factor u_w = exp(-W_w/k_BT)", 1.0,
          soft=(0.01, 100.0)),
    _bond("u_ws", "u_ws", "ratio u_w/u_s of weak to strong rupture factors", 1.5,
          soft=(1.0, 1000.0)),
    _bond("u_s", "u_s", "strong-bond rupture factor u_s = u_w/u_ws", None, sets="u_ws"),
    _bond("t_wsw", "t_wsw", "weak-to-strong transition age t_ws/tau_w", 2.0, lo_open=False,
          finite=False, log=False, soft=(0.0, 10.0)),
    _bond("tau_ws", "τ_ws", "ratio tau_w/tau_s of bond formation times", 0.5,
          soft=(0.01, 100.0)),
    _bond("lambda_ws", "λ_ws", "ratio lambda_w/lambda_s of activation lengths", 3.0,
          soft=(0.1, 20.0)),
    _bond("gamma_hat", "γ̂", "chain friction gamma/(tau_w M)", PAPER_GAMMA_HAT,
          lo_open=False, log=False, soft=(0.0, 2.0), step=0.001),
    # the chain force law and the weak-to-strong transition (the defaults: the
    # paper's Hookean chains and sharp transition)
    Quantity("force_law", "f(x)", "chain force law: hookean, fene or wlc", kind="choice",
             default="hookean", choices=("hookean", "fene", "wlc")),
    _bond("x_max", "x_max", "maximal chain stretch lambda_w M L_max/k_BT (inf: Hookean)",
          math.inf, finite=False, axis=True),
    Quantity("transition", "-", "weak-to-strong transition: sharp at t_ws, or erlang "
             "(an Erlang-distributed age of shape m)", kind="choice", default="sharp",
             choices=("sharp", "erlang")),
    Quantity("shape", "m", "Erlang shape m of the weak-to-strong transition age",
             kind="integer", default=1, lo=1, hi=10**6),
    # the run
    Quantity("V0_hat", "V̂0", "pulling velocity before the stop V0/V*", lo=0.0,
             lo_open=True, log=True, group="experiment", axis="V0", soft=(1e-3, 1e3),
             example=5.0, flag_name="--v0-hat"),
    Quantity("kappa", "κ", "kinetics-to-relaxation ratio tau_w/t* = K_b/(M N0)", lo=0.0,
             lo_open=True, hi=KAPPA_MAX, log=True, group="experiment", axis="kappa",
             soft=(1e-4, 1.0), example=1e-2),
    # the physical scales (PhysicalSystem; values with units)
    Quantity("sigma_star", "σ*", "stress scale sigma* = k_BT N0/lambda_w", unit="Pa",
             lo=0.0, lo_open=True, log=True, group="system", dimension="stress"),
    Quantity("V_star", "V*", "velocity scale V* = k_BT/(tau_w lambda_w M)", unit="m/s",
             lo=0.0, lo_open=True, log=True, group="system", dimension="velocity"),
    Quantity("K_b", "K_b", "block stiffness per area K_b = G/h", unit="Pa/m", lo=0.0,
             lo_open=True, log=True, group="system", dimension="stiffness"),
)

#: The catalog: name -> :class:`Quantity`, in the order interfaces show them.
#: Every interface reads it when used, so a row added here (or, in a test,
#: with ``monkeypatch.setitem``) appears in all of them.
CATALOG: dict[str, Quantity] = {q.name: q for q in _ROWS}


def quantity(name: str) -> Quantity:
    """The row called *name*, or ParameterError listing the names."""
    try:
        return CATALOG[name]
    except (KeyError, TypeError):
        raise ParameterError(f"unknown quantity {name!r}; known: {', '.join(CATALOG)}",
                             key=str(name), value=name) from None


def quantities(group: str | None = None, *, kind: str | None = None) -> tuple[Quantity, ...]:
    """The rows of *group* (all when None), of *kind* if given, in catalog order."""
    return tuple(q for q in CATALOG.values()
                 if (group is None or q.group == group) and (kind is None or q.kind == kind))


def sweep_axes() -> Mapping[str, Quantity]:
    """Sweep axis name -> row, for every sweepable quantity."""
    return {q.axis: q for q in CATALOG.values() if q.axis is not None}


def markdown_table() -> str:
    """The documentation's parameter table (Markdown), one line per row."""
    lines = ["| name | symbol | description | unit | allowed | default | log |",
             "|---|---|---|---|---|---|---|"]
    for q in CATALOG.values():
        default = "—" if q.default is None else _shown(q.default)
        lines.append(f"| `{q.name}` | {q.symbol} | {q.description} | {q.unit} | "
                     f"{q.range_text} | {default} | {'yes' if q.log else 'no'} |")
    return "\n".join(lines) + "\n"
