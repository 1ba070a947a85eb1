"""Steady friction laws σ̂0 = F(V̂) that a quasi-steady relaxation follows."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real_array
from ..errors import ParameterError, SoftbondError, SolverError
from ..inputs.params import StrongBondParams
from ..steady import closed_form_stress, steady_state, zero_velocity_slope
from ..steady._closed import _kernel_args as closed_form_args
from ..steady.general import general_args, general_stress, needs_general


class FrictionLaw:
    """A steady friction law σ̂0 = F(V̂) that a relaxation can follow.

    Parameters
    ----------
    stress : callable
        F(V̂): vectorised over a 1-D array of V̂ > 0, dimensionless,
        analytic in ln V̂, with F(V̂)/V̂ → c > 0 as V̂ → 0.
    name : str
        Label for reports.
    """

    def __init__(self, stress: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                 name: str = "custom friction law") -> None:
        if not callable(stress):
            raise ParameterError(f"a FrictionLaw needs a callable F(V_hat); got "
                                 f"{type(stress).__name__}")
        self._stress = stress
        self.name = name

    def stress(self, V_hat: ArrayLike) -> NDArray[np.float64]:
        """F(V̂), dimensionless."""
        return self._values(as_real_array(V_hat, "V_hat", "dimensionless sliding velocity"))

    def _values(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """F at velocities the engine made (a float64 array of finite V̂ > 0): the
        output checks of :meth:`stress` without its input check, which costs as
        much as the law on a 16-point panel. A subclass that overrides
        :meth:`stress` is called through it."""
        if type(self).stress is not FrictionLaw.stress:
            return self.stress(v)
        try:
            out = np.asarray(self._stress(v), dtype=np.float64)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, SoftbondError):
                raise
            raise SolverError(f"the friction law {self.name!r} did not return numbers: "
                              f"{exc}") from exc
        if out.shape != v.shape:
            raise SolverError(f"the friction law {self.name!r} returned shape {out.shape} for "
                              f"V_hat of shape {v.shape}; it must be vectorised (one stress "
                              "per velocity)")
        return out

    def _kernel_args(self) -> tuple | None:
        """The law's parameters for the compiled relaxation path, or None: a law
        given as a Python callable runs the same path uncompiled."""
        return None

    def zero_velocity_slope(self) -> float:
        """c = lim F(V̂)/V̂ as V̂ → 0 (here F(1e-12)/1e-12)."""
        v = 1e-12
        return float(self.stress(np.array([v]))[0] / v)

    def state(self, V_hat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(N/N0, N_s/N0) along the path; zeros for a law without bonds."""
        v = as_real_array(V_hat, "V_hat", "dimensionless sliding velocity")
        return np.zeros_like(v), np.zeros_like(v)

    def describe(self) -> dict[str, Any]:
        return {"law": self.name}


class BondFrictionLaw(FrictionLaw):
    """The strong bond model's steady law σ̂0(V̂; params) (Eq 42, and its general
    form for FENE/WLC chains and an Erlang transition: docs/model.md, "The general
    model"): the closed form for the paper's model, the general route otherwise,
    both compiled into the relaxation's path (jumps at folds as for any law)."""

    def __init__(self, params: StrongBondParams) -> None:
        self.params = params
        general = needs_general(params)
        super().__init__(general_stress(params) if general else closed_form_stress(params),
                         name="strong bond model")
        # the law compiled into the path, unless a subclass changed the law
        plain = type(self).stress is FrictionLaw.stress and \
            type(self)._values is FrictionLaw._values
        args = general_args(params) if general else closed_form_args(params)
        self._args = args if plain else None

    def _kernel_args(self) -> tuple | None:
        return self._args

    def __reduce__(self):
        # by its parameters (the closed form it holds is a closure, which pickle
        # cannot take): results pickle, for multiprocessing, dask or joblib
        if type(self) is BondFrictionLaw:
            return BondFrictionLaw, (self.params,)
        return super().__reduce__()

    def zero_velocity_slope(self) -> float:
        c = self.__dict__.get("_c")
        if c is None:  # once per law (relax asks for it each call)
            c = self._c = zero_velocity_slope(self.params)
        return c

    def state(self, V_hat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        s = steady_state(V_hat, self.params)
        return np.asarray(s.bonds), np.asarray(s.strong_bonds)

    def describe(self) -> dict[str, Any]:
        return {"law": self.name, "params": self.params.to_dict()}


#: the laws of the last parameter sets asked for (a law is immutable, and relaxations
#: from many V̂0 with one set are the common case): at most _N_LAWS, oldest out first
_LAWS: dict[StrongBondParams, BondFrictionLaw] = {}
_N_LAWS = 64


def as_law(params: StrongBondParams | FrictionLaw | None) -> FrictionLaw:
    if params is None:
        params = StrongBondParams()
    if type(params) is StrongBondParams:
        law = _LAWS.get(params)
        if law is None:
            if len(_LAWS) >= _N_LAWS:  # (another thread may change it meanwhile)
                with contextlib.suppress(RuntimeError, StopIteration):
                    _LAWS.pop(next(iter(_LAWS)), None)
            law = _LAWS[params] = BondFrictionLaw(params)
        return law
    if isinstance(params, FrictionLaw):
        return params
    if isinstance(params, StrongBondParams):
        return BondFrictionLaw(params)
    raise ParameterError(
        f"params must be a StrongBondParams or a FrictionLaw; got {type(params).__name__}"
    )

