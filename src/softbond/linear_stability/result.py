"""StabilityResult and :func:`stability`, the front of the linear stability analysis."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import as_real_array
from .._results import BoolArray, FloatArray, IntArray, TableResult
from ..errors import ParameterError
from ..inputs.params import StrongBondParams, as_params
from ..inputs.physical import PhysicalSystem
from ..steady import StressExtremum, steady_extrema, steady_state, steady_stress_slope
from ..steady.general import needs_general
from .critical import PopulationBuilder, critical_stiffness
from .general import general_population
from .population import AgePopulation, hookean_sharp_population
from .response import stress_response


@dataclass(frozen=True)
class StabilityResult(TableResult):
    """Linear stability of steady sliding on a spring (docs/model.md §7.1).

    Steady sliding at V̂ on a block of stiffness κ = K_b/(M N0) = τ_w/t* is
    stable for κ > κ_c(V̂) and oscillates into stick-slip for κ < κ_c, with
    the angular frequency ω_c at onset. κ_c = 0 where steady sliding is
    stable at every stiffness.

    Attributes
    ----------
    V_hat : ndarray
        Steady sliding velocity V/V*_w, dimensionless.
    sigma_hat : ndarray
        Steady stress σ̂0(V̂), dimensionless (Eq 42).
    slope : ndarray
        dσ̂0/dV̂, dimensionless; negative on velocity-weakening branches.
    kappa_c : ndarray
        Critical stiffness κ_c, dimensionless (0: stable at every κ).
    omega_c : ndarray
        Angular frequency of the oscillation at onset, per τ_w; NaN where
        there is no onset (κ_c = 0).
    crossings : ndarray of int
        Number of onsets found (crossings of the negative real axis by
        iωZ(iω)); 0 or 1 for the paper's sets.
    extrema : tuple of StressExtremum
        Local extrema of σ̂0 within the velocities (the folds' ends).
    params : StrongBondParams
        The parameters.
    system : PhysicalSystem or None
        Physical scales (with K_b and κ) for the SI columns and map.
    """

    V_hat: FloatArray
    sigma_hat: FloatArray
    slope: FloatArray
    kappa_c: FloatArray
    omega_c: FloatArray
    crossings: IntArray
    extrema: tuple[StressExtremum, ...]
    params: StrongBondParams
    system: PhysicalSystem | None = None

    _plot_function = "plot_stability"

    def _repr_title(self) -> str:
        n = int(np.size(self.V_hat))
        unstable = int(np.count_nonzero(np.asarray(self.kappa_c) > 0))
        return f"{n} velocit{'y' if n == 1 else 'ies'}, {unstable} with stick-slip below kappa_c"

    def _repr_items(self) -> list[tuple[str, Any]]:
        items = [("V_hat", self.V_hat), ("kappa_c", self.kappa_c), ("omega_c", self.omega_c),
                 ("slope", self.slope), ("extrema", len(self.extrema))]
        if self.system is not None and self.system.has_kappa:
            items.append(("system kappa", self.system.kappa))
        return items

    @property
    def period(self) -> FloatArray:
        """Oscillation period at onset 2π/ω_c, in τ_w (NaN where no onset)."""
        return 2.0 * np.pi / np.asarray(self.omega_c)

    def stable(self, kappa: ArrayLike) -> BoolArray:
        """Whether steady sliding is linearly stable at stiffness *kappa*
        (dimensionless, > 0), at each velocity: κ > κ_c."""
        k = as_real_array(kappa, "kappa", "block stiffness K_b/(M N0)", positive=True,
                          finite=True)
        return np.greater.outer(k, np.asarray(self.kappa_c))

    def _si_factor(self) -> tuple[float, float]:
        s = self.system
        if s is None or not s.has_kappa:
            raise ParameterError("the SI stability map needs a physical system with K_b and "
                                 "tau_w (or M and N0), e.g. sb.experiment('gelatin-5pct')"
                                 ".system")
        return s.K_b / s.kappa, s.kappa * s.t_star  # K_b per unit kappa (Pa/m), tau_w (s)

    @property
    def K_b_c(self) -> FloatArray:
        """Critical block stiffness per area K_b,c = κ_c K_b/κ [Pa/m] (needs ``system``)."""
        return np.asarray(self.kappa_c) * self._si_factor()[0]

    def columns(self) -> dict[str, np.ndarray]:
        cols = {"V_hat": np.atleast_1d(self.V_hat), "sigma_hat": np.atleast_1d(self.sigma_hat),
                "slope": np.atleast_1d(self.slope), "kappa_c": np.atleast_1d(self.kappa_c),
                "omega_c": np.atleast_1d(self.omega_c),
                "period_hat": np.atleast_1d(self.period),
                "crossings": np.atleast_1d(self.crossings)}
        if self.system is not None:
            cols["V_m_per_s"] = np.atleast_1d(self.system.velocity_from_hat(self.V_hat))
            cols["sigma_Pa"] = np.atleast_1d(self.system.stress_from_hat(self.sigma_hat))
        if self.system is not None and self.system.has_kappa:
            per_kappa, tau_w = self._si_factor()
            cols["K_b_c_Pa_per_m"] = cols["kappa_c"] * per_kappa
            cols["f_c_Hz"] = cols["omega_c"] / (2.0 * math.pi * tau_w)
        return cols

    def metadata(self) -> dict[str, Any]:
        d: dict[str, Any] = {"params": self.params.to_dict(),
                             "extrema": [e.to_dict() for e in self.extrema],
                             "time_unit": "tau_w"}
        if self.system is not None:
            d["system"] = self.system.to_dict()
        return d


def _mean_age(pop: AgePopulation) -> float:
    """Mean age of the steady bonds, τ_w (the frequency scan's scale)."""
    return float(np.sum(pop.ages * pop.density.sum(axis=0) * pop.weights)) / pop.bonds


def stability(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
              system: PhysicalSystem | None = None,
              population: PopulationBuilder | None = None) -> StabilityResult:
    """Linear stability of steady sliding at V̂ on a spring: κ_c(V̂) and ω_c.

    The characteristic function χ(s) = Z(s) + κ/s (docs/model.md §7.1) of
    the time-dependent model (Eq 3 with the block σ̂ = κ(X̂_p − x̂_b)),
    with Z(s) the stress response of the steady bond population by
    quadrature over its age distribution.

    Parameters
    ----------
    V_hat : float or array_like
        Steady sliding velocities V/V*_w, dimensionless, > 0.
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    system : PhysicalSystem, optional
        Physical scales; with K_b and τ_w (or M and N0) the result also has
        the critical stiffness in Pa/m and the onset frequency in Hz.
    population : callable, optional
        ``population(V_hat, omega_max) -> AgePopulation``: the steady bond
        population of another force law or transition, on a grid resolving
        frequencies up to *omega_max* (per τ_w; None: the rates' own
        scales). Then σ̂0 and its slope come from the population (its
        stress and Z(0)), and no extrema are listed. Default: the model of
        *params*, any force law and transition (the paper's Hookean chain
        with the sharp transition by its closed form, the others through
        the general steady route), with σ̂0, the slope and the extrema from
        the steady law.

    Returns
    -------
    StabilityResult

    Raises
    ------
    ParameterError
        On bad arguments.
    SolverError
        If an onset cannot be located (the message says where).

    Examples
    --------
    >>> import softbond as sb
    >>> r = sb.stability([1.0, 8.0], sb.StrongBondParams(gamma_hat=0))
    >>> [round(float(k), 5) for k in r.kappa_c]
    [0.0, 0.02419]
    """
    p = as_params(params)
    v = as_real_array(V_hat, "V_hat", "steady sliding velocity", positive=True, finite=True)
    if system is not None and not isinstance(system, PhysicalSystem):
        raise ParameterError(f"system must be a softbond.PhysicalSystem; got "
                             f"{type(system).__name__}")
    flat = np.atleast_1d(v).ravel()
    if population is None:
        state = steady_state(flat, p)
        sigma = np.atleast_1d(state.sigma_hat)
        slope = np.atleast_1d(steady_stress_slope(flat, p))
        if needs_general(p):  # FENE, WLC, Erlang: the general steady route's population

            def population(V: float, omega_max: float | None) -> AgePopulation:
                return general_population(V, p, omega_max=omega_max)

            abar = np.array([_mean_age(population(float(x), None)) for x in flat])
        else:
            abar = sigma / (flat * state.bonds)  # mean bond age J/I, τ_w

            def population(V: float, omega_max: float | None) -> AgePopulation:
                return hookean_sharp_population(V, p, omega_max=omega_max)

        lo, hi = float(flat.min()), float(flat.max())
        extrema = tuple(steady_extrema(p, V_range=(lo * 0.999, hi * 1.001))) if hi > lo else ()
    else:
        if not callable(population):
            raise ParameterError("population must be a callable (V_hat, omega_max) -> "
                                 f"AgePopulation; got {type(population).__name__}")
        pops = [population(float(x), None) for x in flat]
        sigma = np.array([q.stress for q in pops])
        slope = np.array([float(stress_response(0.0, q).real) for q in pops])
        abar = np.array([_mean_age(q) for q in pops])
        extrema = ()
    kappa, omega, count = critical_stiffness(flat, population, abar, slope)
    shape = v.shape
    return StabilityResult(
        V_hat=v, sigma_hat=sigma.reshape(shape), slope=slope.reshape(shape),
        kappa_c=kappa.reshape(shape), omega_c=omega.reshape(shape),
        crossings=count.reshape(shape), extrema=extrema, params=p, system=system)
