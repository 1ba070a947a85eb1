"""Physical units: from measured or molecular parameters to seconds and pascals.

The model is dimensionless (docs/model.md §2, "Scales", Eqs 35 and 41). A
:class:`PhysicalSystem` holds the three scales that connect it to an
experiment,

* the stress scale :math:`σ^* = k_BT N_0/λ_w` [Pa],
* the velocity scale :math:`V^* = V^*_w = k_BT/(τ_w λ_w M)` [m/s],
* the block stiffness per area :math:`K_b = G/h` [Pa/m],

and from them the relaxation time :math:`t^* = σ^*/(K_b V^*)` [s] and the
creep length :math:`ℓ^* = σ^*/K_b = V^* t^*` [m]. It is built either from
fitted scales (:meth:`PhysicalSystem.from_scales`, as the paper's Fig 7) or
from molecular parameters (:meth:`PhysicalSystem.from_molecular`), and
converts velocities, stresses, times, lengths and bond ages both ways.

Every physical input may be a string with a unit (``"0.37 mm/s"``), a
:class:`pint.Quantity` (scalar or array) or a plain number/array taken to be
in SI. Outputs are floats or numpy arrays in SI (or pint Quantities with
``as_quantity=True``).

When molecular estimates and fitted scales are both known,
:meth:`PhysicalSystem.consistency` compares them and warns
(:class:`~softbond.errors.SoftbondWarning`) about each mismatch.

This module imports only :mod:`softbond.params`, :mod:`softbond._pint` and
:mod:`softbond.errors`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ._checks import as_real, as_real_array
from ._pint import DIMENSIONS, registry, to_si
from ._results import ResultRepr
from .errors import ParameterError
from .errors import warn as warn_at_caller
from .params import StrongBondParams, preset

__all__ = [
    "BOLTZMANN",
    "EXPERIMENTS",
    "ROOM_TEMPERATURE",
    "SI_COLUMNS",
    "ConsistencyCheck",
    "ConsistencyReport",
    "Experiment",
    "MolecularParameters",
    "PhysicalSystem",
    "experiment",
    "experiment_names",
    "physical_preset_names",
]

#: Boltzmann constant k_B [J/K] (exact in the 2019 SI; equals scipy.constants.k).
BOLTZMANN = 1.380649e-23

#: "Room temperature" used for the paper's molecular estimates [K] (25 °C;
#: the paper does not state its temperature).
ROOM_TEMPERATURE = 298.15


# -- quantity parsing -------------------------------------------------------

def _si_unit(dimension: str) -> str:
    return DIMENSIONS[dimension][1]


def _to_si_array(value: Any, dimension: str, name: str) -> float | np.ndarray:
    """*value* in the SI unit of *dimension*: a float for a scalar input, an
    array for an array input. Strings and pint Quantities carry their unit;
    plain numbers and arrays are taken to be in SI. NaN is refused."""
    if isinstance(value, (str, numbers.Real)):
        return to_si(value, dimension, name)
    if hasattr(value, "magnitude") and hasattr(value, "units"):  # a pint Quantity
        mag = value.magnitude
        if np.ndim(mag) == 0:
            return to_si(value, dimension, name)
        # check the unit's dimension with the strict scalar parser, then convert
        factor = to_si(registry().Quantity(1.0, str(value.units)), dimension, name)
        arr = as_real_array(mag, name) * factor
    else:
        arr = as_real_array(value, name)
        if arr.ndim == 0:
            return to_si(float(arr), dimension, name)
    if np.isnan(arr).any():
        bad = int(np.flatnonzero(np.isnan(arr.ravel()))[0])
        raise ParameterError(f"{name} must not contain NaN (first at flat index {bad})")
    return arr


def _positive(value: Any, dimension: str, name: str) -> float:
    v = to_si(value, dimension, name)
    if not v > 0:
        raise ParameterError(f"{name} must be > 0 (a {dimension} in {_si_unit(dimension)}); "
                             f"got {value!r}")
    return v


def _scale(x: float | np.ndarray, factor: float, name: str) -> float | np.ndarray:
    """x·factor, or ParameterError naming *name* where that leaves the doubles."""
    with np.errstate(over="ignore", under="ignore"):
        y = np.multiply(x, factor)
    if not np.all(np.isfinite(y)):
        bad = float(np.asarray(x)[~np.isfinite(y)].flat[0])
        raise ParameterError(f"{name} = {bad:g} converted with the scale {factor:g} exceeds "
                             "the largest double (1.8e308)")
    return float(y) if np.ndim(y) == 0 else y


def _derived_scale(num: float, den: float, name: str) -> float:
    """num/den for a derived scale, or ParameterError if it is not a positive double."""
    q = num / den if den > 0 and math.isfinite(den) else math.nan
    if not (math.isfinite(q) and q > 0):
        raise ParameterError(f"{name} = {num:g}/{den:g} is not a positive finite double: "
                             "the scales are too far apart (check their units)")
    return q


def _out(x: float | np.ndarray, dimension: str, as_quantity: bool):
    if isinstance(x, np.ndarray) and x.ndim == 0:
        x = float(x)
    if as_quantity:
        return registry().Quantity(x, _si_unit(dimension))
    return x


def _dimensionless(value: Any, name: str) -> float | np.ndarray:
    return _to_si_array(value, "dimensionless", name)


#: dimensionless column -> (SI column, PhysicalSystem method), used by
#: :meth:`PhysicalSystem.with_si_columns`; the names say the unit.
SI_COLUMNS = {
    "t_hat": ("t_s", "time_from_hat"),
    "sigma_hat": ("sigma_Pa", "stress_from_hat"),
    "V_hat": ("V_m_per_s", "velocity_from_hat"),
    "x_hat": ("x_m", "length_from_hat"),
    "a_hat": ("a_s", "age_from_hat"),
}


# -- molecular parameters ---------------------------------------------------

_MOLECULAR_FIELDS = {
    # name: (dimension, description)
    "tau_w": ("time", "weak-bond formation time tau_w"),
    "lambda_w": ("length", "weak-bond activation length lambda_w"),
    "M": ("force per length", "chain stiffness M"),
    "N0": ("areal density", "chains per area N0"),
    "kT": ("energy", "thermal energy k_B T"),
    "temperature": ("temperature", "temperature T"),
    "gamma": ("friction coefficient", "chain friction coefficient gamma"),
    "tau_s": ("time", "strong-bond formation time tau_s"),
    "lambda_s": ("length", "strong-bond activation length lambda_s"),
    "t_ws": ("time", "weak-to-strong transition age t_ws"),
}


@dataclass(frozen=True, slots=True)
class MolecularParameters:
    """Molecular (dimensional) parameters of the interface, all optional.

    Every field is in SI and may be ``None`` (unknown). Build it with
    :meth:`create`, which accepts strings with units and pint Quantities.

    Parameters
    ----------
    tau_w : float or None
        Weak-bond formation time τ_w [s].
    lambda_w : float or None
        Weak-bond activation length λ_w [m].
    M : float or None
        Chain stiffness M [N/m] (chain force f = M ΔL − γV).
    N0 : float or None
        Number of chains per area N0 [1/m²].
    kT : float or None
        Thermal energy k_B T [J] (from ``temperature`` if that is given).
    temperature : float or None
        Temperature T [K], if the thermal energy was given that way.
    gamma : float or None
        Chain friction coefficient γ [N s/m] (γ̂ = γ/(τ_w M), Eq 41).
    tau_s, lambda_s, t_ws : float or None
        Strong-bond formation time τ_s [s], activation length λ_s [m] and
        transition age t_ws [s], compared with the ratios τ_ws = τ_w/τ_s,
        λ_ws = λ_w/λ_s and t_wsw = t_ws/τ_w of a parameter set.
    """

    tau_w: float | None = None
    lambda_w: float | None = None
    M: float | None = None
    N0: float | None = None
    kT: float | None = None
    temperature: float | None = None
    gamma: float | None = None
    tau_s: float | None = None
    lambda_s: float | None = None
    t_ws: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            dim, desc = _MOLECULAR_FIELDS[f.name]
            x = to_si(v, dim, f"{f.name} ({desc})")
            ok = x >= 0 if f.name in ("gamma", "t_ws") else x > 0
            if not ok:
                rel = ">= 0" if f.name in ("gamma", "t_ws") else "> 0"
                raise ParameterError(f"{f.name} ({desc}) must be {rel}; got {v!r}")
            object.__setattr__(self, f.name, x)
        if self.temperature is not None:
            kT = BOLTZMANN * self.temperature
            if self.kT is not None and not math.isclose(self.kT, kT, rel_tol=1e-12):
                raise ParameterError(
                    f"give temperature or kT, not both (temperature {self.temperature} K "
                    f"means kT = {kT:.6g} J, but kT = {self.kT:.6g} J)"
                )
            object.__setattr__(self, "kT", kT)

    @classmethod
    def create(cls, **values: Any) -> MolecularParameters:
        """Build from keyword values with units (strings, Quantities or SI numbers).

        Unknown names raise :class:`~softbond.errors.ParameterError` listing
        the allowed ones; ``None`` values are skipped.
        """
        unknown = sorted(set(values) - set(_MOLECULAR_FIELDS))
        if unknown:
            raise ParameterError(f"unknown molecular parameter(s) {', '.join(unknown)}; "
                                 f"allowed: {', '.join(_MOLECULAR_FIELDS)}")
        if values.get("temperature") is not None and values.get("kT") is not None:
            raise ParameterError("give temperature or kT, not both")
        return cls(**{k: v for k, v in values.items() if v is not None})

    @staticmethod
    def field_names() -> tuple[str, ...]:
        """Names of the fields, in order."""
        return tuple(_MOLECULAR_FIELDS)

    @staticmethod
    def describe(name: str) -> tuple[str, str]:
        """(dimension, description) of a field."""
        return _MOLECULAR_FIELDS[name]

    def to_dict(self) -> dict[str, float]:
        """The known fields (SI floats); unknown ones left out."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}

    # scales these values imply (None where something is missing)
    @property
    def sigma_star(self) -> float | None:
        """σ* = k_BT N0/λ_w [Pa] (Eq 35), or None if a value is missing."""
        if None in (self.kT, self.N0, self.lambda_w):
            return None
        return self.kT * self.N0 / self.lambda_w

    @property
    def V_star(self) -> float | None:
        """V* = k_BT/(τ_w λ_w M) [m/s] (Eq 35), or None if a value is missing."""
        if None in (self.kT, self.tau_w, self.lambda_w, self.M):
            return None
        return self.kT / (self.tau_w * self.lambda_w * self.M)

    @property
    def gamma_hat(self) -> float | None:
        """γ̂ = γ/(τ_w M), dimensionless (Eq 41), or None."""
        if None in (self.gamma, self.tau_w, self.M):
            return None
        return self.gamma / (self.tau_w * self.M)


# -- the physical system ----------------------------------------------------

@dataclass(frozen=True, slots=True)
class PhysicalSystem:
    """The scales that turn the dimensionless model into seconds and pascals.

    Build with :meth:`from_scales` or :meth:`from_molecular`; direct
    construction takes SI floats.

    Parameters
    ----------
    sigma_star : float
        Stress scale σ* [Pa], > 0.
    V_star : float
        Velocity scale V* = V*_w [m/s], > 0.
    K_b : float or None
        Stiffness per area of the block, K_b = G/h [Pa/m], > 0; needed for
        times and lengths (``None``: steady sliding only).
    molecular : MolecularParameters or None
        The molecular values the scales came from, or estimates to compare
        them with (:meth:`consistency`).
    origin : str
        ``"scales"`` or ``"molecular"``: how the scales were obtained.
    """

    sigma_star: float
    V_star: float
    K_b: float | None = None
    molecular: MolecularParameters | None = None
    origin: str = "scales"

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma_star",
                           _positive(self.sigma_star, "stress", "sigma_star (stress scale)"))
        object.__setattr__(self, "V_star",
                           _positive(self.V_star, "velocity", "V_star (velocity scale)"))
        if self.K_b is not None:
            object.__setattr__(self, "K_b",
                               _positive(self.K_b, "stiffness", "K_b (block stiffness per area)"))
        if self.molecular is not None and not isinstance(self.molecular, MolecularParameters):
            if isinstance(self.molecular, Mapping):
                object.__setattr__(self, "molecular",
                                   MolecularParameters.create(**self.molecular))
            else:
                raise ParameterError("molecular must be a MolecularParameters or a mapping; "
                                     f"got {type(self.molecular).__name__}")
        if self.origin not in ("scales", "molecular"):
            raise ParameterError(f"origin must be 'scales' or 'molecular'; got {self.origin!r}")

    # -- constructors -------------------------------------------------------
    @classmethod
    def from_scales(cls, sigma_star: Any, V_star: Any, K_b: Any = None, *,
                    molecular: MolecularParameters | Mapping[str, Any] | None = None
                    ) -> PhysicalSystem:
        """From fitted scales, as in the paper's Fig 7.

        Parameters
        ----------
        sigma_star : str, Quantity or float
            Stress scale σ* (a stress; SI number in Pa).
        V_star : str, Quantity or float
            Velocity scale V* (a velocity; SI number in m/s).
        K_b : str, Quantity, float or None
            Block stiffness per area (stress per length; SI number in Pa/m).
        molecular : MolecularParameters, mapping or None
            Molecular estimates to keep beside the scales (for
            :meth:`consistency`); a mapping is passed to
            :meth:`MolecularParameters.create`.

        Examples
        --------
        >>> s = PhysicalSystem.from_scales("1.77 kPa", "2.43e-4 m/s", "230 kPa/m")
        >>> round(s.t_star, 2)
        31.67
        """
        return cls(sigma_star=sigma_star, V_star=V_star, K_b=K_b, molecular=molecular,
                   origin="scales")

    @classmethod
    def from_molecular(cls, tau_w: Any, lambda_w: Any, M: Any, N0: Any, K_b: Any = None, *,
                       temperature: Any = None, kT: Any = None, **more: Any) -> PhysicalSystem:
        """From molecular parameters: σ* = k_BT N0/λ_w, V* = k_BT/(τ_w λ_w M).

        Parameters
        ----------
        tau_w : str, Quantity or float
            Weak-bond formation time τ_w (SI: s).
        lambda_w : str, Quantity or float
            Weak-bond activation length λ_w (SI: m).
        M : str, Quantity or float
            Chain stiffness (force per length; SI: N/m).
        N0 : str, Quantity or float
            Chains per area (SI: 1/m²).
        K_b : str, Quantity, float or None
            Block stiffness per area (SI: Pa/m).
        temperature : str, Quantity or float, optional
            Temperature (SI: K); give this or *kT*.
        kT : str, Quantity or float, optional
            Thermal energy k_B T (SI: J).
        **more
            Further :class:`MolecularParameters` fields (``gamma``,
            ``tau_s``, ``lambda_s``, ``t_ws``), kept for the record.
        """
        if (temperature is None) == (kT is None):
            raise ParameterError("from_molecular needs exactly one of temperature (K) "
                                 "or kT (J)")
        mol = MolecularParameters.create(tau_w=tau_w, lambda_w=lambda_w, M=M, N0=N0,
                                         temperature=temperature, kT=kT, **more)
        return cls(sigma_star=mol.sigma_star, V_star=mol.V_star, K_b=K_b, molecular=mol,
                   origin="molecular")

    def replace(self, **changes: Any) -> PhysicalSystem:
        """A copy with ``sigma_star``, ``V_star``, ``K_b`` or ``molecular``
        changed (values with units accepted). Changing a scale of a system
        built from molecular values makes it a ``"scales"`` system whose
        molecular values are kept as estimates."""
        allowed = {"sigma_star", "V_star", "K_b", "molecular"}
        unknown = sorted(set(changes) - allowed)
        if unknown:
            raise ParameterError(f"unknown system field(s) {', '.join(unknown)}; "
                                 f"allowed: {', '.join(sorted(allowed))}")
        values = {"sigma_star": self.sigma_star, "V_star": self.V_star, "K_b": self.K_b,
                  "molecular": self.molecular}
        values.update(changes)
        origin = "scales" if {"sigma_star", "V_star"} & set(changes) else self.origin
        return PhysicalSystem(**values, origin=origin)

    # -- derived scales -----------------------------------------------------
    def _need_K_b(self, what: str) -> float:
        if self.K_b is None:
            raise ParameterError(f"{what} needs the block stiffness K_b (Pa/m), which this "
                                 "physical system does not have")
        return self.K_b

    @property
    def t_star(self) -> float:
        """Relaxation time scale t* = σ*/(K_b V*) [s] (Eq 41)."""
        return _derived_scale(self.sigma_star, self._need_K_b("t_star") * self.V_star, "t_star")

    @property
    def length_star(self) -> float:
        """Creep length scale ℓ* = σ*/K_b = V* t* [m]: base displacement per
        unit σ̂ of relaxed stress (dσ/dt = −K_b V_c, Eq 2)."""
        return _derived_scale(self.sigma_star, self._need_K_b("length_star"), "length_star")

    @property
    def tau_w(self) -> float | None:
        """Bond-kinetics time τ_w [s] if known (scale of bond ages â), else None."""
        return None if self.molecular is None else self.molecular.tau_w

    @property
    def has_kappa(self) -> bool:
        """True when :attr:`kappa` can be computed."""
        if self.K_b is None or self.molecular is None:
            return False
        m = self.molecular
        return m.tau_w is not None or (m.M is not None and m.N0 is not None)

    @property
    def kappa(self) -> float:
        """Kinetics-to-relaxation ratio κ = τ_w/t* = K_b/(M N0), dimensionless.

        Computed as τ_w/t* = τ_w K_b V*/σ* when τ_w is known (this is the κ
        that goes with the scales σ*, V* used for σ̂ and V̂), otherwise as
        K_b/(M N0) (which equals τ_w/t* with τ_w inferred from the scales).
        For scales computed from molecular values the two are the same; when
        fitted scales and molecular estimates disagree, :meth:`consistency`
        reports both.

        Raises
        ------
        ParameterError
            If K_b, or both τ_w and (M, N0), are unknown.
        """
        K_b = self._need_K_b("kappa")
        m = self.molecular
        if m is not None and m.tau_w is not None:
            return m.tau_w * K_b * self.V_star / self.sigma_star
        if m is not None and m.M is not None and m.N0 is not None:
            return K_b / (m.M * m.N0)
        raise ParameterError("kappa = tau_w/t* = K_b/(M N0) needs tau_w, or M and N0, "
                             "among the molecular parameters; this system has neither")

    # -- conversions ---------------------------------------------------------
    def velocity_to_hat(self, V: Any) -> float | np.ndarray:
        """V̂ = V/V*, dimensionless. *V*: velocity (str/Quantity, or SI m/s)."""
        return _out(_scale(_to_si_array(V, "velocity", "V (velocity)"), 1 / self.V_star, "V"),
                    "dimensionless", False)

    def velocity_from_hat(self, V_hat: Any, *, as_quantity: bool = False):
        """V = V̂ V* [m/s] (a pint Quantity in m/s if *as_quantity*)."""
        return _out(_scale(_dimensionless(V_hat, "V_hat"), self.V_star, "V_hat"), "velocity",
                    as_quantity)

    def stress_to_hat(self, sigma: Any) -> float | np.ndarray:
        """σ̂ = σ/σ*, dimensionless. *sigma*: stress (str/Quantity, or SI Pa)."""
        return _out(_scale(_to_si_array(sigma, "stress", "sigma (stress)"), 1 / self.sigma_star,
                           "sigma"),
                    "dimensionless", False)

    def stress_from_hat(self, sigma_hat: Any, *, as_quantity: bool = False):
        """σ = σ̂ σ* [Pa] (a pint Quantity in Pa if *as_quantity*)."""
        return _out(_scale(_dimensionless(sigma_hat, "sigma_hat"), self.sigma_star, "sigma_hat"),
                    "stress",
                    as_quantity)

    def time_to_hat(self, t: Any) -> float | np.ndarray:
        """Relaxation time t̂ = t/t*, dimensionless. *t*: time (or SI s)."""
        return _out(_scale(_to_si_array(t, "time", "t (time)"), 1 / self.t_star, "t"),
                    "dimensionless", False)

    def time_from_hat(self, t_hat: Any, *, as_quantity: bool = False):
        """t = t̂ t* [s] (a pint Quantity in s if *as_quantity*)."""
        return _out(_scale(_dimensionless(t_hat, "t_hat"), self.t_star, "t_hat"), "time",
                    as_quantity)

    def length_to_hat(self, x: Any) -> float | np.ndarray:
        """Creep distance x̂ = x/ℓ* = x K_b/σ*, dimensionless (x̂ = ∫V̂ dt̂).
        *x*: length (or SI m)."""
        return _out(_scale(_to_si_array(x, "length", "x (length)"), 1 / self.length_star, "x"),
                    "dimensionless", False)

    def length_from_hat(self, x_hat: Any, *, as_quantity: bool = False):
        """x = x̂ ℓ* = x̂ σ*/K_b [m] (a pint Quantity in m if *as_quantity*)."""
        return _out(_scale(_dimensionless(x_hat, "x_hat"), self.length_star, "x_hat"), "length",
                    as_quantity)

    def _need_tau_w(self) -> float:
        if self.tau_w is None:
            raise ParameterError("bond ages need tau_w (s) among the molecular parameters; "
                                 "this system does not have it")
        return self.tau_w

    def age_to_hat(self, t_a: Any) -> float | np.ndarray:
        """Bond age (or kinetics time) â = t_a/τ_w, dimensionless. *t_a*: time (or SI s)."""
        return _out(_scale(_to_si_array(t_a, "time", "t_a (bond age)"), 1 / self._need_tau_w(),
                           "t_a"),
                    "dimensionless", False)

    def age_from_hat(self, a_hat: Any, *, as_quantity: bool = False):
        """t_a = â τ_w [s] (a pint Quantity in s if *as_quantity*)."""
        return _out(_scale(_dimensionless(a_hat, "a_hat"), self._need_tau_w(), "a_hat"), "time",
                    as_quantity)

    def with_si_columns(self, columns: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """*columns* followed by their SI versions, for tables and CSV files.

        Each dimensionless column named in :data:`SI_COLUMNS` (``t_hat``,
        ``sigma_hat``, ``V_hat``, ``x_hat``, ``a_hat``) gets an SI twin
        (``t_s``, ``sigma_Pa``, ``V_m_per_s``, ``x_m``, ``a_s``), appended in
        the order the dimensionless columns appear; other columns are kept
        as they are.

        Parameters
        ----------
        columns : mapping of str to array_like
            Table columns, dimensionless where named ``*_hat``.

        Returns
        -------
        dict of str to ndarray
        """
        out = {k: np.asarray(v) for k, v in columns.items()}
        for name in list(out):
            if name in SI_COLUMNS:
                si_name, method = SI_COLUMNS[name]
                out[si_name] = np.asarray(getattr(self, method)(out[name]), dtype=float)
        return out

    # -- records -------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Scales (SI floats; t_star, length_star and kappa where known) and
        the molecular values."""
        d: dict[str, Any] = {"origin": self.origin, "sigma_star": self.sigma_star,
                             "V_star": self.V_star, "K_b": self.K_b}
        if self.K_b is not None:
            d["t_star"] = self.t_star
            d["length_star"] = self.length_star
        if self.has_kappa:
            d["kappa"] = self.kappa
        if self.molecular is not None:
            d["molecular"] = self.molecular.to_dict()
        return d

    def consistency(self, params: StrongBondParams | None = None, *, rtol: float = 0.1,
                    warn: bool = True) -> ConsistencyReport:
        """Compare the scales with what the molecular values imply.

        Checks, where the values are known: σ* against k_BT N0/λ_w; V*
        against k_BT/(τ_w λ_w M); κ = τ_w/t* against K_b/(M N0); and, with
        *params*, γ̂ against γ/(τ_w M), τ_ws against τ_w/τ_s, λ_ws against
        λ_w/λ_s and t_wsw against t_ws/τ_w.

        Parameters
        ----------
        params : StrongBondParams, optional
            Dimensionless parameters to compare with the molecular ratios.
        rtol : float
            A check fails when the ratio implied/given lies outside
            [1/(1+rtol), 1+rtol]; dimensionless, > 0.
        warn : bool
            Emit one :class:`~softbond.errors.SoftbondWarning` per mismatch
            (never an exception).

        Returns
        -------
        ConsistencyReport
            Every check made, with the numbers.
        """
        rtol = as_real(rtol, "rtol", "relative tolerance", positive=True, finite=True)
        m = self.molecular or MolecularParameters()
        checks: list[ConsistencyCheck] = []

        def add(quantity, unit, implied, given, route, hint=""):
            checks.append(ConsistencyCheck(quantity=quantity, unit=unit, implied=implied,
                                           given=given, route=route, rtol=rtol, hint=hint))

        if m.sigma_star is not None:
            n0 = self.sigma_star * m.lambda_w / m.kT
            add("sigma_star", "Pa", m.sigma_star, self.sigma_star, "k_B T N0 / lambda_w",
                f"the given sigma_star and lambda_w, kT imply N0 = {n0:.4g} 1/m^2")
        if m.V_star is not None:
            mm = m.kT / (m.tau_w * m.lambda_w * self.V_star)
            add("V_star", "m/s", m.V_star, self.V_star, "k_B T / (tau_w lambda_w M)",
                f"the given V_star and tau_w, lambda_w, kT imply M = {mm:.4g} N/m")
        if self.K_b is not None and m.tau_w is not None and m.M is not None \
                and m.N0 is not None:
            add("kappa", "", self.K_b / (m.M * m.N0), m.tau_w / self.t_star,
                "K_b / (M N0)", "the given value is tau_w / t* = tau_w K_b V_star / "
                "sigma_star, the kappa that goes with the scales")
        if params is not None:
            if not isinstance(params, StrongBondParams):
                raise ParameterError("params must be a StrongBondParams; "
                                     f"got {type(params).__name__}")
            if m.gamma_hat is not None:
                add("gamma_hat", "", m.gamma_hat, params.gamma_hat, "gamma / (tau_w M)")
            if m.tau_w is not None and m.tau_s is not None:
                add("tau_ws", "", m.tau_w / m.tau_s, params.tau_ws, "tau_w / tau_s")
            if m.lambda_w is not None and m.lambda_s is not None:
                add("lambda_ws", "", m.lambda_w / m.lambda_s, params.lambda_ws,
                    "lambda_w / lambda_s")
            if m.t_ws is not None and m.tau_w is not None:
                add("t_wsw", "", m.t_ws / m.tau_w, params.t_wsw, "t_ws / tau_w")
        report = ConsistencyReport(checks=tuple(checks), rtol=rtol)
        if warn:
            for c in report.mismatches:
                warn_at_caller(c.message)  # a SoftbondWarning at the caller's line
        return report


@dataclass(frozen=True, slots=True)
class ConsistencyCheck(ResultRepr):
    """One comparison of a given value with the value molecular parameters imply.

    Attributes
    ----------
    quantity : str
        Name of the compared quantity (``"V_star"``, ``"sigma_star"``, ...).
    unit : str
        SI unit of *implied* and *given* (``""``: dimensionless).
    implied : float
        Value computed from the molecular parameters (*route*).
    given : float
        Value held by the system or parameter set.
    route : str
        The formula that gives *implied*.
    rtol : float
        Tolerance of the check (see :meth:`PhysicalSystem.consistency`).
    hint : str
        What the given value would imply instead, where useful.
    """

    quantity: str
    unit: str
    implied: float
    given: float
    route: str
    rtol: float = 0.1
    hint: str = ""

    @property
    def ratio(self) -> float:
        """implied / given, dimensionless."""
        return self.implied / self.given if self.given != 0 else math.inf

    @property
    def ok(self) -> bool:
        """True when the ratio is within [1/(1+rtol), 1+rtol]."""
        if self.given == 0 or self.implied == 0:
            return self.given == self.implied
        return 1 / (1 + self.rtol) <= self.ratio <= 1 + self.rtol

    @property
    def message(self) -> str:
        """One line with the numbers."""
        unit = f" {self.unit}" if self.unit else ""
        verdict = "consistent" if self.ok else "MISMATCH"
        text = (f"{self.quantity}: molecular parameters give {self.route} = "
                f"{self.implied:.4g}{unit}, {self.ratio:.4g} times the given "
                f"{self.given:.4g}{unit} ({verdict})")
        return f"{text}; {self.hint}" if self.hint and not self.ok else text

    def to_dict(self) -> dict[str, Any]:
        return {"quantity": self.quantity, "unit": self.unit, "implied": self.implied,
                "given": self.given, "ratio": self.ratio, "ok": self.ok, "route": self.route,
                "message": self.message}


@dataclass(frozen=True, slots=True)
class ConsistencyReport(ResultRepr):
    """All checks made by :meth:`PhysicalSystem.consistency`."""

    checks: tuple[ConsistencyCheck, ...] = ()
    rtol: float = 0.1

    def _repr_title(self) -> str:
        if not self.checks:
            return "nothing to check"
        bad = len(self.mismatches)
        return f"{len(self.checks)} check(s), {bad} mismatch(es), rtol = {self.rtol:g}"

    def _repr_items(self) -> list[tuple[str, Any]]:
        return [(c.quantity, f"implied/given = {c.ratio:.4g} "
                             f"({'consistent' if c.ok else 'MISMATCH'})") for c in self.checks]

    @property
    def mismatches(self) -> tuple[ConsistencyCheck, ...]:
        """The failed checks."""
        return tuple(c for c in self.checks if not c.ok)

    @property
    def ok(self) -> bool:
        """True when no check failed (also when nothing could be checked)."""
        return not self.mismatches

    def __getitem__(self, quantity: str) -> ConsistencyCheck:
        for c in self.checks:
            if c.quantity == quantity:
                return c
        raise KeyError(f"no check of {quantity!r}; checked: "
                       f"{', '.join(c.quantity for c in self.checks) or 'nothing'}")

    def __str__(self) -> str:
        if not self.checks:
            return "consistency: nothing to check (no molecular parameters with the scales)"
        return "\n".join(c.message for c in self.checks)

    def to_dict(self) -> dict[str, Any]:
        return {"rtol": self.rtol, "ok": self.ok, "checks": [c.to_dict() for c in self.checks]}


# -- experiments and physical presets ---------------------------------------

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
    """

    params: StrongBondParams = field(default_factory=StrongBondParams)
    system: PhysicalSystem | None = None
    V0_hat: float | None = None
    name: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.params, StrongBondParams):
            raise ParameterError(f"params must be a StrongBondParams; got "
                                 f"{type(self.params).__name__}")
        if self.system is not None and not isinstance(self.system, PhysicalSystem):
            raise ParameterError(f"system must be a PhysicalSystem or None; got "
                                 f"{type(self.system).__name__}")
        if self.V0_hat is not None:
            v = to_si(self.V0_hat, "dimensionless", "V0_hat (dimensionless pulling velocity)")
            if not v > 0:
                raise ParameterError(f"V0_hat (dimensionless pulling velocity) must be > 0; "
                                     f"got {self.V0_hat!r}")
            object.__setattr__(self, "V0_hat", v)

    @classmethod
    def create(cls, params: StrongBondParams | None = None,
               system: PhysicalSystem | None = None, *, V0: Any = None,
               V0_hat: Any = None, name: str = "", note: str = "") -> Experiment:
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
                   V0_hat=V0_hat, name=name, note=note)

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
        """(params, system or None, V0_hat or None)."""
        return self.params, self.system, self.V0_hat

    def replace(self, **changes: Any) -> Experiment:
        """A copy with some fields changed."""
        values = {"params": self.params, "system": self.system, "V0_hat": self.V0_hat,
                  "name": self.name, "note": self.note}
        unknown = sorted(set(changes) - set(values))
        if unknown:
            raise ParameterError(f"unknown experiment field(s) {', '.join(unknown)}; "
                                 f"allowed: {', '.join(values)}")
        values.update(changes)
        return Experiment(**values)

    def consistency(self, *, rtol: float = 0.1, warn: bool = True) -> ConsistencyReport:
        """:meth:`PhysicalSystem.consistency` with this experiment's params
        (an empty report without a system)."""
        if self.system is None:
            return ConsistencyReport(rtol=rtol)
        return self.system.consistency(self.params, rtol=rtol, warn=warn)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "note": self.note,
                             "params": self.params.to_dict(), "V0_hat": self.V0_hat}
        if self.system is not None:
            d["system"] = self.system.to_dict()
            d["V0"] = self.V0
        return d


#: The paper's molecular estimates for gelatin (Sec. on Fig 7): τ_w ~ 1 µs,
#: λ_w ~ 1 nm, τ_s = 1 µs, λ_s = 0.4 nm, t_ws = 2.85 µs, N0 ~ 1e16 m⁻²,
#: M ~ 0.1 mN/m, at room temperature (taken as 298.15 K).
GELATIN_MOLECULAR = MolecularParameters(
    tau_w=1e-6, lambda_w=1e-9, M=1e-4, N0=1e16, temperature=ROOM_TEMPERATURE,
    tau_s=1e-6, lambda_s=0.4e-9, t_ws=2.85e-6,
)  # SI floats, so that importing softbond does not load pint

#: Named experiments: dimensionless sets with the paper's V̂0, and the
#: physical gelatin set of Fig 7.
EXPERIMENTS: dict[str, Experiment] = {
    "base": Experiment(params=preset("base"), V0_hat=5.0, name="base",
                       note="paper's Figs 1-6 base set, dimensionless (V0_hat = 5)"),
    "gelatin-5pct": Experiment.create(
        params=preset("gelatin-5pct"),
        system=PhysicalSystem.from_scales(1.77e3, 2.43e-4, 230e3,  # Pa, m/s, Pa/m
                                          molecular=GELATIN_MOLECULAR),
        V0=0.37e-3, name="gelatin-5pct",  # m/s
        note="paper's Fig 7: gelatin 5% on glass (Baumberger et al. 2003), fitted scales "
             "with the paper's molecular estimates"),
    "weak": Experiment(params=preset("weak"), V0_hat=5.0, name="weak",
                       note="weak-bond limit, the paper's Fig 6, dimensionless (V0_hat = 5)"),
}


def experiment_names() -> tuple[str, ...]:
    """Names of all built-in experiments (dimensionless and physical)."""
    return tuple(EXPERIMENTS)


def physical_preset_names() -> tuple[str, ...]:
    """Names of the built-in experiments that carry physical scales."""
    return tuple(k for k, e in EXPERIMENTS.items() if e.system is not None)


def experiment(name: str) -> Experiment:
    """The built-in experiment called *name*: params, system (or None), V̂0.

    Every dimensionless preset name of :func:`softbond.preset` is accepted;
    those without a listed experiment get ``system=None, V0_hat=None``.

    Raises
    ------
    ParameterError
        If there is no such preset (the message lists the names).
    """
    if isinstance(name, str) and name in EXPERIMENTS:
        return EXPERIMENTS[name]
    p = preset(name)  # raises with the list of names
    return Experiment(params=p, name=name)
