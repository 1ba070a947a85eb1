"""Physical scales: from measured or molecular parameters to seconds and pascals.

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

The two derived numbers that other layers need live in
:mod:`softbond.inputs.scales` (re-exported here): :func:`relaxation_time`
(t* = σ*/(K_b V*), with its two inversions in :func:`complete_scales`) and
κ = τ_w/t* = K_b/(M N0) (:func:`kappa_from_times`, :func:`kappa_from_stiffness`,
:attr:`PhysicalSystem.kappa`), the kinetics-to-relaxation ratio that
``softbond simulate`` and :func:`softbond.simulate` take.

Every physical input may be a string with a unit (``"0.37 mm/s"``), a
:class:`pint.Quantity` (scalar or array) or a plain number/array taken to be
in SI. Outputs are floats or numpy arrays in SI (or pint Quantities with
``as_quantity=True``).

This module imports only :mod:`softbond.inputs.molecular`, :mod:`softbond.inputs.scales`,
:mod:`softbond.inputs.consistency`, :mod:`softbond.inputs.params` and :mod:`softbond.errors`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from .consistency import ConsistencyReport, check_consistency
from .molecular import (
    BOLTZMANN,
    ROOM_TEMPERATURE,
    MolecularParameters,
    _derived_scale,
    _dimensionless,
    _out,
    _positive,
    _scale,
    _to_si_array,
)
from .params import StrongBondParams
from .scales import complete_scales, kappa_from_stiffness, kappa_from_times, relaxation_time

__all__ = [
    "BOLTZMANN",
    "ROOM_TEMPERATURE",
    "SI_COLUMNS",
    "MolecularParameters",
    "PhysicalSystem",
    "complete_scales",
    "kappa_from_stiffness",
    "kappa_from_times",
    "relaxation_time",
]

#: dimensionless column -> (SI column, PhysicalSystem method), used by
#: :meth:`PhysicalSystem.with_si_columns`; the names say the unit.
SI_COLUMNS = {
    "t_hat": ("t_s", "time_from_hat"),
    "sigma_hat": ("sigma_Pa", "stress_from_hat"),
    "V_hat": ("V_m_per_s", "velocity_from_hat"),
    "x_hat": ("x_m", "length_from_hat"),
    "a_hat": ("a_s", "age_from_hat"),
}


def _to_hat(value: Any, dimension: str, label: str, scale: float, name: str):
    """*value* (a *dimension*: a string or Quantity with its unit, or SI) over
    *scale*, dimensionless; *label* and *name* name it in messages."""
    return _out(_scale(_to_si_array(value, dimension, label), 1 / scale, name), "dimensionless",
                False)


def _from_hat(value_hat: Any, name: str, scale: float, dimension: str, as_quantity: bool):
    """*value_hat* (dimensionless) times *scale*: SI, or a pint Quantity if *as_quantity*."""
    return _out(_scale(_dimensionless(value_hat, name), scale, name), dimension, as_quantity)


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
        return relaxation_time(self.sigma_star, self.V_star, self._need_K_b("t_star"))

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
            return kappa_from_times(m.tau_w, self.t_star)
        if m is not None and m.M is not None and m.N0 is not None:
            return kappa_from_stiffness(K_b, m.M, m.N0)
        raise ParameterError("kappa = tau_w/t* = K_b/(M N0) needs tau_w, or M and N0, "
                             "among the molecular parameters; this system has neither")

    # -- conversions ---------------------------------------------------------
    def velocity_to_hat(self, V: Any) -> float | np.ndarray:
        """V̂ = V/V*, dimensionless. *V*: velocity (str/Quantity, or SI m/s)."""
        return _to_hat(V, "velocity", "V (velocity)", self.V_star, "V")

    def velocity_from_hat(self, V_hat: Any, *, as_quantity: bool = False):
        """V = V̂ V* [m/s] (a pint Quantity in m/s if *as_quantity*)."""
        return _from_hat(V_hat, "V_hat", self.V_star, "velocity", as_quantity)

    def stress_to_hat(self, sigma: Any) -> float | np.ndarray:
        """σ̂ = σ/σ*, dimensionless. *sigma*: stress (str/Quantity, or SI Pa)."""
        return _to_hat(sigma, "stress", "sigma (stress)", self.sigma_star, "sigma")

    def stress_from_hat(self, sigma_hat: Any, *, as_quantity: bool = False):
        """σ = σ̂ σ* [Pa] (a pint Quantity in Pa if *as_quantity*)."""
        return _from_hat(sigma_hat, "sigma_hat", self.sigma_star, "stress", as_quantity)

    def time_to_hat(self, t: Any) -> float | np.ndarray:
        """Relaxation time t̂ = t/t*, dimensionless. *t*: time (or SI s)."""
        return _to_hat(t, "time", "t (time)", self.t_star, "t")

    def time_from_hat(self, t_hat: Any, *, as_quantity: bool = False):
        """t = t̂ t* [s] (a pint Quantity in s if *as_quantity*)."""
        return _from_hat(t_hat, "t_hat", self.t_star, "time", as_quantity)

    def length_to_hat(self, x: Any) -> float | np.ndarray:
        """Creep distance x̂ = x/ℓ* = x K_b/σ*, dimensionless (x̂ = ∫V̂ dt̂).
        *x*: length (or SI m)."""
        return _to_hat(x, "length", "x (length)", self.length_star, "x")

    def length_from_hat(self, x_hat: Any, *, as_quantity: bool = False):
        """x = x̂ ℓ* = x̂ σ*/K_b [m] (a pint Quantity in m if *as_quantity*)."""
        return _from_hat(x_hat, "x_hat", self.length_star, "length", as_quantity)

    def _need_tau_w(self) -> float:
        if self.tau_w is None:
            raise ParameterError("bond ages need tau_w (s) among the molecular parameters; "
                                 "this system does not have it")
        return self.tau_w

    def age_to_hat(self, t_a: Any) -> float | np.ndarray:
        """Bond age (or kinetics time) â = t_a/τ_w, dimensionless. *t_a*: time (or SI s)."""
        return _to_hat(t_a, "time", "t_a (bond age)", self._need_tau_w(), "t_a")

    def age_from_hat(self, a_hat: Any, *, as_quantity: bool = False):
        """t_a = â τ_w [s] (a pint Quantity in s if *as_quantity*)."""
        return _from_hat(a_hat, "a_hat", self._need_tau_w(), "time", as_quantity)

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
        """Compare the scales with what the molecular values imply
        (:func:`softbond.inputs.consistency.check_consistency`).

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
        return check_consistency(self, params, rtol=rtol, warn=warn)
