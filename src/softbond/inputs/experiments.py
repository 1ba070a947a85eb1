"""Named experiments: model parameters, physical scales (if known) and V̂0.

An :class:`Experiment` bundles what a run needs: the dimensionless
:class:`~softbond.inputs.params.StrongBondParams`, an optional
:class:`~softbond.inputs.physical.PhysicalSystem` and the pulling velocity V̂0,
with :attr:`Experiment.kappa` (κ = τ_w/t* = K_b/(M N0), from the one home in
:mod:`softbond.inputs.physical`) where the system has the molecular values. The
built-in experiments are the entries of the one preset registry
:data:`softbond.inputs.params.REGISTRY`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ..errors import ParameterError
from ._pint import to_si
from .catalog import CATALOG, quantity
from .consistency import ConsistencyReport
from .molecular import MolecularParameters, _positive
from .params import REGISTRY, NamedSet, StrongBondParams, named_set
from .physical import PhysicalSystem

__all__ = [
    "EXPERIMENTS",
    "Experiment",
    "experiment",
    "experiment_names",
    "physical_preset_names",
]


@dataclass(frozen=True, slots=True)
class Experiment:
    """Model parameters, physical scales (if known) and the pulling velocity.

    Parameters
    ----------
    params : StrongBondParams
        Dimensionless model parameters.
    system : PhysicalSystem or None
        Physical scales; ``None`` for a purely dimensionless set.
    V0_hat : float or None
        Dimensionless pulling velocity before the stop, V̂0 = V0/V*.
    name : str
        Preset or file name ("" if none).
    note : str
        One-line description.
    kappa : float or None
        κ = K_b/(M N0) = τ_w/t*, dimensionless, in (0, KAPPA_MAX]: the
        stiffness ratio of the time-dependent model. None: the system's
        (:attr:`PhysicalSystem.kappa`, when it has K_b and the molecular
        values), else unknown.
    sources : mapping
        Where each value came from, by catalog name (see :meth:`provenance`).
    extra : mapping
        Values of further catalog quantities of the run (group
        ``"experiment"``) that no field above holds, by name, checked by
        their rows: a quantity added to the catalog is read, checked and
        kept before an engine uses it.
    """

    params: StrongBondParams = field(default_factory=StrongBondParams)
    system: PhysicalSystem | None = None
    V0_hat: float | None = None
    name: str = ""
    note: str = ""
    kappa: float | None = None
    sources: Mapping[str, str] = field(default_factory=dict, compare=False)
    extra: Mapping[str, Any] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        self._check(("params", "system", "V0_hat", "kappa", "sources", "extra"))

    def _check(self, names) -> None:
        """Check (and normalise) the fields *names*: each value is checked once,
        where it is set (a :meth:`replace` checks only what it changes)."""
        if "params" in names and not isinstance(self.params, StrongBondParams):
            raise ParameterError(f"params must be a StrongBondParams; got "
                                 f"{type(self.params).__name__}")
        if "system" in names and self.system is not None \
                and not isinstance(self.system, PhysicalSystem):
            raise ParameterError(f"system must be a PhysicalSystem or None; got "
                                 f"{type(self.system).__name__}")
        if "V0_hat" in names and self.V0_hat is not None:
            v = to_si(self.V0_hat, "dimensionless", "V0_hat (dimensionless pulling velocity)")
            if not v > 0:
                raise ParameterError(f"V0_hat (dimensionless pulling velocity) must be > 0; "
                                     f"got {self.V0_hat!r}")
            object.__setattr__(self, "V0_hat", v)
        if "kappa" in names and self.kappa is not None:
            object.__setattr__(self, "kappa", CATALOG["kappa"].check(self.kappa))
        elif ("kappa" in names or "system" in names) and self.kappa is None \
                and self.system is not None and self.system.has_kappa:
            object.__setattr__(self, "kappa", CATALOG["kappa"].check(self.system.kappa))
        # own copies (plain dicts, so an experiment pickles: a sweep's workers get it)
        if "sources" in names:
            object.__setattr__(self, "sources", dict(self.sources))
        if "extra" in names:
            object.__setattr__(self, "extra",
                               {k: quantity(k).check(v) for k, v in dict(self.extra).items()})

    def provenance(self, name: str) -> str:
        """Where the value of the catalog quantity *name* came from: ``"flag
        --u-ws"``, ``"file p.toml [bonds]"``, ``"preset gelatin-5pct"``,
        ``"system (tau_w/t*)"`` or ``"default"``.

        Raises
        ------
        ParameterError
            If *name* is not in the catalog (the message lists the names).
        """
        quantity(name)
        if name in self.sources:
            return self.sources[name]
        if name == "kappa" and self.kappa is not None:
            return "system (tau_w/t* of the physical scales)"
        return "default"

    @classmethod
    def create(cls, params: StrongBondParams | None = None,
               system: PhysicalSystem | None = None, *, V0: Any = None,
               V0_hat: Any = None, name: str = "", note: str = "", kappa: Any = None,
               sources: Mapping[str, str] | None = None,
               extra: Mapping[str, Any] | None = None) -> Experiment:
        """Build with the pulling velocity given as *V0* (a velocity with a
        unit, or SI m/s; needs *system*) or as *V0_hat* (dimensionless)."""
        if V0 is not None and V0_hat is not None:
            raise ParameterError("give V0 (a velocity) or V0_hat (dimensionless), not both")
        if V0 is not None:
            if system is None:
                raise ParameterError("V0 in physical units needs a physical system "
                                     "(sigma_star, V_star); give V0_hat instead")
            V0_hat = system.velocity_to_hat(_positive(V0, "velocity", "V0 (pulling velocity)"))
        return cls(params=StrongBondParams() if params is None else params, system=system,
                   V0_hat=V0_hat, name=name, note=note, kappa=kappa, sources=sources or {},
                   extra=extra or {})

    @property
    def V0(self) -> float | None:
        """Pulling velocity V0 = V̂0 V* [m/s], or None without scales or V̂0."""
        if self.system is None or self.V0_hat is None:
            return None
        return self.system.velocity_from_hat(self.V0_hat)

    @property
    def is_physical(self) -> bool:
        """True when physical scales are known."""
        return self.system is not None

    def as_tuple(self) -> tuple[StrongBondParams, PhysicalSystem | None, float | None]:
        """(params, system or None, V0_hat or None).

        .. deprecated:: 0.2
            Read the attributes; removed in 0.3.
        """
        import warnings

        warnings.warn("Experiment.as_tuple() is deprecated (removed in 0.3): read "
                      ".params, .system and .V0_hat", DeprecationWarning, stacklevel=2)
        return self.params, self.system, self.V0_hat

    def replace(self, **changes: Any) -> Experiment:
        """A copy with some fields changed (those checked; the others were)."""
        values = {"params": self.params, "system": self.system, "V0_hat": self.V0_hat,
                  "name": self.name, "note": self.note, "kappa": self.kappa,
                  "sources": self.sources, "extra": self.extra}
        unknown = sorted(set(changes) - set(values))
        if unknown:
            raise ParameterError(f"unknown experiment field(s) {', '.join(unknown)}; "
                                 f"allowed: {', '.join(values)}")
        new = object.__new__(Experiment)
        for k, v in {**values, **changes}.items():
            object.__setattr__(new, k, v)
        new._check({k for k, v in changes.items() if v is not values[k]})
        return new

    def consistency(self, *, rtol: float = 0.1, warn: bool = True) -> ConsistencyReport:
        """:meth:`PhysicalSystem.consistency` with this experiment's params
        (an empty report without a system)."""
        if self.system is None:
            return ConsistencyReport(rtol=rtol)
        return self.system.consistency(self.params, rtol=rtol, warn=warn)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "note": self.note,
                             "params": self.params.to_dict(), "V0_hat": self.V0_hat,
                             "kappa": self.kappa}
        if self.system is not None:
            d["system"] = self.system.to_dict()
            d["V0"] = self.V0
        return d


def _from_entry(name: str, entry: NamedSet) -> Experiment:
    system = None
    if entry.scales is not None:
        molecular = (None if entry.molecular is None
                     else MolecularParameters(**dict(entry.molecular)))
        system = PhysicalSystem.from_scales(molecular=molecular, **dict(entry.scales))
    given = [*StrongBondParams.field_names(), *entry.params.changed_kinetics(),
             *(["V0_hat"] if entry.V0 is not None or entry.V0_hat is not None else []),
             *(entry.scales or {})]
    return Experiment.create(entry.params, system, V0=entry.V0, V0_hat=entry.V0_hat,
                             name=name, note=entry.note,
                             sources={k: f"preset {name}" for k in given})


#: The named experiments of :data:`softbond.inputs.params.REGISTRY` (read-only):
#: dimensionless sets with the paper's V̂0, and the physical gelatin set of Fig 7.
EXPERIMENTS: Mapping[str, Experiment] = MappingProxyType(
    {name: _from_entry(name, entry) for name, entry in REGISTRY.items()})

#: The paper's molecular estimates for gelatin (from the registry; SI floats).
GELATIN_MOLECULAR = EXPERIMENTS["gelatin-5pct"].system.molecular


def experiment_names() -> tuple[str, ...]:
    """Names of all built-in experiments (dimensionless and physical): the
    registry's names, the same as :func:`softbond.preset_names`."""
    return tuple(REGISTRY)


def physical_preset_names() -> tuple[str, ...]:
    """Names of the registry entries that carry physical scales."""
    return tuple(k for k, e in REGISTRY.items() if e.scales is not None)


def experiment(name: str) -> Experiment:
    """The built-in experiment called *name*: params, system (or None), V̂0.

    Raises
    ------
    ParameterError
        If there is no such preset (the message lists the names).

    Examples
    --------
    >>> import softbond as sb
    >>> e = sb.experiment("gelatin-5pct")
    >>> e.system.sigma_star, e.system.V_star, e.system.K_b   # Pa, m/s, Pa/m
    (1770.0, 0.000243, 230000.0)
    >>> round(e.V0_hat, 3), round(e.system.t_star, 2)         # V0/V*, and t* in s
    (1.523, 31.67)
    """
    named_set(name)  # raises with the list of names
    return EXPERIMENTS[name]
