"""Molecular (dimensional) parameters of an interface and the quantity parsing
shared by :mod:`softbond.inputs.physical`.

:class:`MolecularParameters` holds τ_w, λ_w, M, N0, k_BT and the optional
strong-bond values, all in SI; from them follow the scales σ* = k_BT N0/λ_w
and V* = k_BT/(τ_w λ_w M) (Eq 35) and γ̂ = γ/(τ_w M) (Eq 41).

This module imports only :mod:`softbond._checks`, :mod:`softbond.inputs._pint` and
:mod:`softbond.errors`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .._checks import as_real_array
from ..errors import ParameterError
from ._pint import DIMENSIONS, registry, to_si

__all__ = ["BOLTZMANN", "ROOM_TEMPERATURE", "MolecularParameters"]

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
