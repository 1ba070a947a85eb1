"""Dimensionless parameters of the strong bond model.

Names follow docs/model.md §2 ("Scales and dimensionless numbers"): the weak-bond rupture factor
``u_w`` (the paper's :math:`u_w = e^{-W_w/k_BT}`), the ratios
``u_ws = u_w/u_s``, ``tau_ws = τ_w/τ_s``, ``lambda_ws = λ_w/λ_s``, the
weak-to-strong transition age ``t_wsw = t_ws/τ_w`` and the chain friction
``gamma_hat = γ/(τ_w M)`` (Eq 41), and the form of the kinetics: the chain
force law ``force_law`` with its maximal stretch ``x_max``, and the
transition's form ``transition`` with its Erlang ``shape``. All are
dimensionless; each is a row of :data:`softbond.inputs.catalog.CATALOG`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from ..errors import ParameterError
from .catalog import CATALOG, PAPER_GAMMA_HAT

__all__ = [
    "PRESETS",
    "REGISTRY",
    "NamedSet",
    "StrongBondParams",
    "named_set",
    "preset",
    "preset_names",
]

#: the six bond parameters (the paper's; :meth:`StrongBondParams.to_dict`)
_FIELDS = ("u_w", "u_ws", "t_wsw", "tau_ws", "lambda_ws", "gamma_hat")
#: the chain force law and the transition's form (:meth:`StrongBondParams.kinetics`)
_KINETICS = ("force_law", "x_max", "transition", "shape")
#: the allowed force laws and transitions, and the kinetics defaults (the paper's
#: model), as the catalog has them
FORCE_LAWS = CATALOG["force_law"].choices
TRANSITIONS = CATALOG["transition"].choices
_KINETICS_DEFAULTS = {name: CATALOG[name].default for name in _KINETICS}


@dataclass(frozen=True, slots=True)
class StrongBondParams:
    """Dimensionless parameters of the strong bond model (docs/model.md).

    Parameters
    ----------
    u_w : float
        Weak-bond rupture factor :math:`u_w = e^{-W_w/k_BT}` (Eq 6),
        dimensionless, > 0. Rupture rate at zero force is ``u_w/τ_w``.
    u_ws : float
        :math:`u_w/u_s`, dimensionless, > 0 (> 1 means strong bonds are
        harder to break).
    t_wsw : float
        Transition age :math:`t_{ws}/τ_w` at which a weak bond turns strong
        (Eq 6), dimensionless, >= 0; ``inf`` allowed (bonds never turn
        strong, the weak-bond model).
    tau_ws : float
        :math:`τ_w/τ_s`, dimensionless, > 0.
    lambda_ws : float
        :math:`λ_w/λ_s`, dimensionless, > 0.
    gamma_hat : float
        Chain friction :math:`\\hat γ = γ/(τ_w M)` (Eq 41), dimensionless,
        >= 0. A bond's force is :math:`\\hat f = \\hat V(\\hat a - \\hat γ)`.
    force_law : {"hookean", "fene", "wlc"}
        Elastic force of a chain at stretch x̂ (in k_BT/λ_w): ``"hookean"``
        f̂_e = x̂ (the paper); ``"fene"`` x̂/(1 - (x̂/x̂_max)²); ``"wlc"`` the
        Marko-Siggia interpolation with the same small-stretch stiffness.
    x_max : float
        Maximal stretch x̂_max = λ_w M L_max/k_BT, dimensionless, > 0; ``inf``
        (the default) is the Hookean limit of every law.
    transition : {"sharp", "erlang"}
        Weak-to-strong transition: at age t_wsw (the paper), or gradual
        through ``shape`` weak stages of mean total age t_wsw.
    shape : int
        Erlang shape m >= 1 (1: first order; m → ∞: sharp).

    Notes
    -----
    Defaults are the paper's base set for Figs 1-6 with γ̂ = 0.1895, the
    only value the paper prints (for Fig 7), Hookean chains and a sharp
    transition. Every field is validated on construction against its row of
    the catalog :data:`softbond.inputs.catalog.CATALOG` (its range, kind and
    description); the message names the field and the allowed range.
    """

    u_w: float = CATALOG["u_w"].default
    u_ws: float = CATALOG["u_ws"].default
    t_wsw: float = CATALOG["t_wsw"].default
    tau_ws: float = CATALOG["tau_ws"].default
    lambda_ws: float = CATALOG["lambda_ws"].default
    gamma_hat: float = CATALOG["gamma_hat"].default
    force_law: str = CATALOG["force_law"].default
    x_max: float = CATALOG["x_max"].default
    transition: str = CATALOG["transition"].default
    shape: int = CATALOG["shape"].default

    def __post_init__(self) -> None:
        for name in _FIELDS + _KINETICS:
            object.__setattr__(self, name, CATALOG[name].check(getattr(self, name)))

    def __repr__(self) -> str:
        """The six bond parameters, and the kinetics fields that differ from
        their defaults (the paper's model shows none)."""
        return f"StrongBondParams({', '.join(f'{k}={v!r}' for k, v in self.to_dict().items())})"

    @property
    def is_hookean_sharp(self) -> bool:
        """True for the paper's model: Hookean chains (or x_max = inf) and a sharp
        transition, which the closed form computes."""
        return (self.force_law == "hookean" or math.isinf(self.x_max)) and \
            self.transition == "sharp"

    # -- derived quantities -------------------------------------------------
    @property
    def u_s(self) -> float:
        """Strong-bond rupture factor :math:`u_s = u_w/u_{ws}`, dimensionless."""
        return self.u_w / self.u_ws

    @property
    def beta(self) -> float:
        """:math:`β = V^*_w/V^*_s = 1/(λ_{ws} τ_{ws})` (Eq 35), dimensionless."""
        return 1.0 / (self.lambda_ws * self.tau_ws)

    @property
    def weak_rest_rate(self) -> float:
        """Weak-bond rupture rate at zero force, ``u_w`` per τ_w."""
        return self.u_w

    @property
    def strong_rest_rate(self) -> float:
        """Strong-bond rupture rate at zero force, ``u_s τ_ws`` per τ_w."""
        return self.u_s * self.tau_ws

    @property
    def log_strong_rest_rate(self) -> float:
        """ln(u_s τ_ws) = ln u_w - ln u_ws + ln τ_ws, as a sum of logarithms:
        the rate itself underflows for extreme sets (u_ws = 1e200, τ_ws = 1e-200)."""
        return math.log(self.u_w) - math.log(self.u_ws) + math.log(self.tau_ws)

    @property
    def is_weak_limit(self) -> bool:
        """True when the model reduces to the weak-bond model: both bond kinds
        the same (u_ws = τ_ws = λ_ws = 1), or no bond ever turns strong
        (t_wsw = inf)."""
        same = self.u_ws == 1.0 and self.tau_ws == 1.0 and self.lambda_ws == 1.0
        return same or math.isinf(self.t_wsw)

    # -- constructors -------------------------------------------------------
    @classmethod
    def weak_bond(cls, u_w: float = 1.0, gamma_hat: float = PAPER_GAMMA_HAT) -> StrongBondParams:
        """The weak-bond special case: u_ws = τ_ws = λ_ws = 1, t_wsw = 0.

        Parameters
        ----------
        u_w : float
            Rupture factor of the (single) bond kind, dimensionless, > 0.
        gamma_hat : float
            Chain friction γ̂, dimensionless, >= 0.
        """
        return cls(u_w=u_w, u_ws=1.0, t_wsw=0.0, tau_ws=1.0, lambda_ws=1.0, gamma_hat=gamma_hat)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], *, base: StrongBondParams | None = None,
                     source: str = "parameter") -> StrongBondParams:
        """Build from a mapping of field names (``u_s`` accepted for ``u_ws``).

        Unknown names raise :class:`~softbond.errors.ParameterError` naming
        them and the allowed ones.
        """
        base = cls() if base is None else base
        return base.replace(_source=source, **dict(values))

    def replace(self, _source: str = "parameter", **changes: Any) -> StrongBondParams:
        """A copy with some fields changed (validated); ``u_s`` sets ``u_ws = u_w/u_s``."""
        unknown = sorted(set(changes) - set(_FIELDS) - set(_KINETICS) - {"u_s"})
        if unknown:
            raise ParameterError(
                f"unknown {_source} name(s) {', '.join(unknown)}; "
                f"allowed: {', '.join(_FIELDS)}, u_s, {', '.join(_KINETICS)}",
                key=unknown[0], value=changes[unknown[0]])
        u_s = changes.pop("u_s", None)
        if u_s is not None and "u_ws" in changes:
            raise ParameterError("give u_ws or u_s, not both", key="u_s", value=u_s)
        if u_s is not None:
            u_w = CATALOG["u_w"].check(changes["u_w"]) if "u_w" in changes else self.u_w
            changes["u_ws"] = u_w / CATALOG["u_s"].check(u_s)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The six fields as a plain dict, and those of force_law, x_max,
        transition, shape that differ from their defaults (the paper's model)."""
        out: dict[str, Any] = {name: getattr(self, name) for name in _FIELDS}
        for name in _KINETICS:
            if getattr(self, name) != _KINETICS_DEFAULTS[name]:
                out[name] = getattr(self, name)
        return out

    def kinetics(self) -> dict[str, Any]:
        """The chain force law and the transition's form: force_law, x_max,
        transition, shape."""
        return {name: getattr(self, name) for name in _KINETICS}

    def changed_kinetics(self) -> dict[str, Any]:
        """The kinetics fields that differ from their defaults (a file written
        for the paper's model holds none of them)."""
        return {k: v for k, v in self.kinetics().items() if v != CATALOG[k].default}

    @staticmethod
    def field_names() -> tuple[str, ...]:
        """Names of the six bond parameters, in order."""
        return _FIELDS

    @staticmethod
    def kinetics_names() -> tuple[str, ...]:
        """Names of the four kinetics fields (force law, stretch, transition)."""
        return _KINETICS

    @staticmethod
    def describe(name: str) -> str:
        """One-line description of a field (its catalog row's)."""
        return CATALOG[name].description


@dataclass(frozen=True, slots=True)
class NamedSet:
    """One entry of the preset registry :data:`REGISTRY`: a named experiment.

    Parameters
    ----------
    params : StrongBondParams
        Dimensionless model parameters.
    note : str
        One-line description.
    V0_hat : float or None
        Dimensionless pulling velocity V̂0 = V0/V* (give this or *V0*).
    V0 : float or None
        Pulling velocity [m/s] (needs *scales*).
    scales : mapping or None
        Physical scales in SI: ``sigma_star`` [Pa], ``V_star`` [m/s], ``K_b``
        [Pa/m] (``None``: a dimensionless set).
    molecular : mapping or None
        Molecular values in SI (the fields of
        :class:`~softbond.inputs.molecular.MolecularParameters`) kept beside the
        scales; they give κ = K_b/(M N0).

    Notes
    -----
    Plain data, so that this module needs nothing above it;
    :func:`softbond.experiment` turns an entry into an
    :class:`~softbond.inputs.experiments.Experiment` with a
    :class:`~softbond.inputs.physical.PhysicalSystem`.
    """

    params: StrongBondParams
    note: str = ""
    V0_hat: float | None = None
    V0: float | None = None
    scales: Mapping[str, float] | None = None
    molecular: Mapping[str, float] | None = None


#: The one registry of named parameter sets (docs/model.md §9, "The paper's
#: parameter sets"): bond parameters, the paper's V̂0 and, for Fig 7, the
#: fitted scales with the paper's molecular estimates for gelatin (Sec. on
#: Fig 7: τ_w ~ 1 µs, λ_w ~ 1 nm, τ_s = 1 µs, λ_s = 0.4 nm, t_ws = 2.85 µs,
#: N0 ~ 1e16 m⁻², M ~ 0.1 mN/m, at room temperature taken as 298.15 K).
#: :data:`PRESETS`, :func:`preset_names`, :func:`softbond.experiment_names`
#: and :func:`softbond.physical_preset_names` all derive from it.
REGISTRY: Mapping[str, NamedSet] = MappingProxyType({
    "base": NamedSet(
        StrongBondParams(), V0_hat=5.0,
        note="paper's Figs 1-6 base set, dimensionless (V0_hat = 5)"),
    "gelatin-5pct": NamedSet(
        StrongBondParams(u_w=1.0, u_ws=1.5, t_wsw=2.85, tau_ws=1.0, lambda_ws=2.5,
                         gamma_hat=PAPER_GAMMA_HAT),
        V0=0.37e-3,  # m/s
        scales={"sigma_star": 1.77e3, "V_star": 2.43e-4, "K_b": 230e3},  # Pa, m/s, Pa/m
        molecular={"tau_w": 1e-6, "lambda_w": 1e-9, "M": 1e-4, "N0": 1e16,
                   "temperature": 298.15,  # K, softbond.inputs.molecular.ROOM_TEMPERATURE
                   "tau_s": 1e-6, "lambda_s": 0.4e-9, "t_ws": 2.85e-6},
        note="paper's Fig 7: gelatin 5% on glass (Baumberger et al. 2003), fitted scales "
             "with the paper's molecular estimates; kappa = tau_w/t* = 3.16e-8 (tau_w = 1 us "
             "over t* = sigma*/(K_b V*) = 31.7 s), the kappa of the fitted scales: the "
             "order-of-magnitude estimates M, N0 give K_b/(M N0) = 2.3e-7 instead"),
    "weak": NamedSet(
        StrongBondParams.weak_bond(u_w=1.0, gamma_hat=PAPER_GAMMA_HAT), V0_hat=5.0,
        note="weak-bond limit, the paper's Fig 6, dimensionless (V0_hat = 5)"),
})

#: Bond parameters of each named set (a read-only view of :data:`REGISTRY`).
PRESETS: Mapping[str, StrongBondParams] = MappingProxyType(
    {name: entry.params for name, entry in REGISTRY.items()})


def preset_names() -> tuple[str, ...]:
    """Names of the built-in parameter sets (all of :data:`REGISTRY`)."""
    return tuple(REGISTRY)


def preset(name: str) -> StrongBondParams:
    """The built-in parameter set called *name*.

    Raises
    ------
    ParameterError
        If there is no such preset (the message lists the names).
    """
    return named_set(name).params


def named_set(name: str) -> NamedSet:
    """The registry entry called *name*.

    Raises
    ------
    ParameterError
        If there is no such preset (the message lists the names).
    """
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise ParameterError(
            f"unknown preset {name!r}; available: {', '.join(REGISTRY)}"
        ) from None


def as_params(params: Any, name: str = "params") -> StrongBondParams:
    """*params* as a StrongBondParams (None: the defaults), or ParameterError.

    The argument check every model function makes of its parameter set (it
    lives here, not in :mod:`softbond._checks`, because the checker sits
    below the parameters in the layers).
    """
    if params is None:
        return StrongBondParams()
    if not isinstance(params, StrongBondParams):
        raise ParameterError(
            f"{name} must be a softbond.StrongBondParams; got {type(params).__name__}")
    return params
