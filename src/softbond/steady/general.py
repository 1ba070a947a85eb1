"""The general steady route: FENE and worm-like chains, Erlang transition (issue 25).

:func:`softbond.steady_stress`, :func:`softbond.steady_state` and
:func:`softbond.zero_velocity_slope` come here for every parameter set that
the closed form does not cover (a force law other than Hookean with finite
x̂_max, or ``transition="erlang"``), or when asked with ``method="general"``.
The compiled panels are in :mod:`._general`; the model is in its docstring
and in docs/model.md ("The general model").
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, SolverError
from ..inputs.params import StrongBondParams
from . import _general as _g
from ._common import _Integrals, check_rest_integrals

_LAW_CODES = {"hookean": _g.HOOKEAN, "fene": _g.FENE, "wlc": _g.WLC}
_NO_TABLE = np.zeros((5, 2))


def needs_general(p: StrongBondParams) -> bool:
    """True where the closed form does not apply (finite x̂_max with FENE or WLC,
    an Erlang transition, or a tabulated force law)."""
    return not getattr(p, "is_hookean_sharp", True) or getattr(p, "_table", None) is not None


def general_args(p: StrongBondParams, table: NDArray[np.float64] | None = None) -> tuple:
    """The parameters as the kernels of :mod:`._general` take them (after v, out, ...)."""
    law = getattr(p, "force_law", "hookean")
    xm = float(getattr(p, "x_max", math.inf))
    if table is not None:
        code = _g.TABLE
    else:
        code = _LAW_CODES[law] if math.isfinite(xm) else _g.HOOKEAN
        table = _NO_TABLE
    erl = getattr(p, "transition", "sharp") == "erlang"
    m = int(getattr(p, "shape", 1)) if erl else 1
    ln_k2 = p.log_strong_rest_rate
    return (code, xm, table, math.log(p.u_w), ln_k2, p.lambda_ws, p.gamma_hat, p.t_wsw,
            erl, m, math.lgamma(m))


def _raise_status(code: int, v: float, p: StrongBondParams) -> None:
    why = {1: f"more than {_g.MAX_PANELS} panels along the age axis",
           2: "a panel of zero width (the hazard is not resolvable in doubles)"}
    raise SolverError(
        f"the general steady route failed at V_hat = {v:.6g} ({why.get(code, code)}) with "
        f"force_law = {getattr(p, 'force_law', 'hookean')}, x_max = "
        f"{getattr(p, 'x_max', math.inf):g}, transition = {getattr(p, 'transition', 'sharp')}"
        f"; check that the rupture rates are representable (u_w, gamma_hat, V_hat)")


def general_integrals(v: NDArray[np.float64], p: StrongBondParams, args: tuple | None = None
                      ) -> _Integrals:
    """Î_w, Î_s and Ŝ = ∫P f̂_e (in the ``VJ`` fields: σ̂0 = (Ŝ_w + Ŝ_s)/(1 + Î)) at
    each v > 0 (1-D), dimensionless."""
    v = np.ascontiguousarray(v, dtype=np.float64)
    out = np.empty((4, v.shape[0]))
    code, i = _g.general_kernel(v, out, True, *(args or general_args(p)))
    if code:
        _raise_status(code, float(v[i]), p)
    return _Integrals(*out)


def general_stress(params: StrongBondParams, table: NDArray[np.float64] | None = None):
    """A fast σ̂0(V̂) for trusted input (1-D float arrays of V̂ > 0, no checks): the
    general route's counterpart of :func:`~softbond.steady.closed_form_stress`."""
    args = general_args(params, table)

    def stress(v: NDArray[np.float64]) -> NDArray[np.float64]:
        v = np.ascontiguousarray(v, dtype=np.float64)
        out = np.empty((1, v.shape[0]))
        code, i = _g.general_kernel(v, out, False, *args)
        if code:
            _raise_status(code, float(v[i]), params)
        return out[0]

    return stress


def general_rest_integrals(p: StrongBondParams) -> tuple[float, float, float, float]:
    """Î_w, Î_s, Ĵ_w, Ĵ_s at V̂ = 0 (Ĵ = ∫ â P dâ) for either transition.

    At rest no chain carries force, so the force law drops out. For Erlang(m)
    with rate r = m/t_wsw, ρ = r/(r + k1) and rest rates k1 = u_w, k2 = u_s τ_ws:
    Î_w = Σ_{j<m} ρ^j/(r + k1), Ĵ_w = Σ_{j<m} (j + 1) ρ^j/(r + k1)², Î_s = ρ^m/k2,
    Ĵ_s = ρ^m [m/(r + k1) + 1/k2]/k2 (positive terms, no cancellation).
    """
    from ._common import rest_integrals

    t = p.t_wsw
    if getattr(p, "transition", "sharp") != "erlang" or t == 0.0 or math.isinf(t):
        return rest_integrals(p)
    k1, k2 = p.weak_rest_rate, p.strong_rest_rate
    m = int(p.shape)
    r = m / t
    rho = r / (r + k1)
    with np.errstate(under="ignore"):
        pw = rho ** np.arange(m, dtype=np.float64)
    i_w = float(np.sum(pw)) / (r + k1)
    j_w = float(np.sum((np.arange(m) + 1.0) * pw)) / (r + k1) ** 2
    rm = rho ** m
    out = (i_w, rm / k2, j_w, rm * (m / (r + k1) + 1.0 / k2) / k2)
    check_rest_integrals(out, k1, k2)
    return out


def general_survivals(V_hat: float, a_hat: ArrayLike, p: StrongBondParams,
                      args: tuple | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Survivals P_w(â), P_s(â) at one V̂ > 0 and ages â >= 0 (any shape), dimensionless."""
    a = np.asarray(a_hat, dtype=np.float64)
    flat = a.ravel()
    order = np.argsort(flat, kind="stable")
    out = np.empty((2, flat.size))
    code = _g.survival_kernel(float(V_hat), np.ascontiguousarray(flat[order]), out,
                              *(args or general_args(p)))
    if code:
        _raise_status(code, float(V_hat), p)
    res = np.empty_like(out)
    res[:, order] = out
    return res[0].reshape(a.shape), res[1].reshape(a.shape)


class TabulatedForce:
    """A chain force law of the user's own, tabulated: f̂_e at stretches x̂ (dimensionless).

    The table is interpolated by a monotone cubic (scipy's PCHIP) and evaluated in
    the compiled route; its last stretch is the chain's end (a bond reaching it
    breaks, as at x̂_max), so tabulate up to where the bonds break. Slower than a
    built-in law (no onset is skipped: the route cannot bound the hazard's growth
    from a table).

    Parameters
    ----------
    x_hat : array_like
        Stretches x̂ in k_BT/(λ_w M), increasing, starting at 0, dimensionless.
    f_hat : array_like
        Elastic forces f̂_e(x̂) in k_BT/λ_w, increasing, f̂_e(0) = 0.

    Examples
    --------
    Use it through :func:`tabulated_stress` (and, for relaxation, a
    :class:`softbond.FrictionLaw` of that stress)::

        force = TabulatedForce(x, f)
        F = tabulated_stress(params, force)   # σ̂0(V̂) on 1-D arrays of V̂ > 0
        sb.relax(5.0, sb.FrictionLaw(F, name="my chains"))
    """

    def __init__(self, x_hat: ArrayLike, f_hat: ArrayLike) -> None:
        from scipy.interpolate import PchipInterpolator

        x = np.asarray(x_hat, dtype=np.float64)
        f = np.asarray(f_hat, dtype=np.float64)
        if x.ndim != 1 or x.shape != f.shape or x.size < 3:
            raise ParameterError("x_hat and f_hat must be 1-D arrays of one length, >= 3 points")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
            raise ParameterError("x_hat and f_hat must be finite")
        if x[0] != 0.0 or f[0] != 0.0 or np.any(np.diff(x) <= 0) or np.any(np.diff(f) <= 0):
            raise ParameterError("a tabulated force law needs x_hat increasing from 0 and "
                                 "f_hat increasing from f_hat(0) = 0")
        pp = PchipInterpolator(x, f)
        c = pp.c  # (4, n): highest power first
        table = np.zeros((5, x.size))
        table[0] = x
        table[1, :-1], table[2, :-1], table[3, :-1], table[4, :-1] = c[3], c[2], c[1], c[0]
        self.table = table
        self.x_hat, self.f_hat = x, f


def tabulated_stress(params: StrongBondParams, force: TabulatedForce):
    """σ̂0(V̂) with a :class:`TabulatedForce` in place of ``params.force_law``: a
    callable on 1-D float arrays of V̂ > 0 (dimensionless), for
    :class:`softbond.FrictionLaw` or direct use."""
    if not isinstance(force, TabulatedForce):
        raise ParameterError(f"force must be a TabulatedForce; got {type(force).__name__}")
    return general_stress(params, force.table)
