"""Steady stress, slope and state: the public front of the steady law (Eqs 11-26, 42)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_real, as_real_array
from .._results import FloatArray, TableResult
from ..errors import ParameterError
from ..inputs.params import StrongBondParams, as_params
from ._closed import _closed_integrals, _closed_stress, closed_form_stress
from ._common import (
    _METHODS,
    _check_finite,
    _check_velocity,
    _Integrals,
    _ln_us_over_beta,
    first_nonfinite,
    log_expm1_array,
)
from .general import (
    general_integrals,
    general_rest_integrals,
    general_stress,
    general_survivals,
    needs_general,
)
from .quadrature import _NORMAL_MIN, _quadrature_integrals


def _route(p: StrongBondParams, method: str) -> str:
    """The route that computes *method* for *p*: the closed form exists for the
    paper's model only (Hookean chains, sharp transition); other models take the
    general route, and direct quadrature covers the paper's model only."""
    if method not in _METHODS:
        raise ParameterError(f"method must be one of {', '.join(_METHODS)}; got {method!r}")
    if needs_general(p):
        if method == "quadrature":
            raise ParameterError(
                "method='quadrature' covers the paper's model (force_law='hookean', "
                "transition='sharp') only; this model is computed by method='general'")
        return "general"
    return method


def _integrals(v: NDArray[np.float64], p: StrongBondParams, method: str) -> _Integrals:
    method = _route(p, method)
    flat = v.ravel()
    pos = flat > 0
    res = np.empty((4, flat.size))
    if np.any(~pos):  # at rest: Î from the elementary forms, V̂·Ĵ = 0
        i_w, i_s, _, _ = general_rest_integrals(p)
        res[:, ~pos] = np.array([i_w, i_s, 0.0, 0.0])[:, None]
    if np.any(pos):
        fn = {"closed": _closed_integrals, "quadrature": _quadrature_integrals,
              "general": general_integrals}[method]
        r = fn(flat[pos], p)
        res[:, pos] = np.vstack([r.I_w, r.I_s, r.VJ_w, r.VJ_s])
    res = res.reshape((4, *v.shape))
    return _Integrals(*res)


def steady_stress(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
                  method: str = "closed"):
    """Steady friction stress :math:`\\hat σ_0(\\hat V)` (Eq 42; docs/model.md).

    Parameters
    ----------
    V_hat : float or array_like
        Steady sliding velocity :math:`\\hat V = V/V^*_w`, dimensionless,
        >= 0 (0 gives 0).
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    method : {"closed", "general", "quadrature"}
        ``"closed"``: the closed form in E1 and G1 (fast, vectorised) for
        the paper's model; any other model (``force_law``, ``x_max``,
        ``transition`` of *params*) takes the general route.
        ``"general"``: panels along the age axis (compiled, vectorised;
        every force law and transition; docs/model.md, "The general model").
        ``"quadrature"``: adaptive quadrature of the survival function
        (slow; an independent check of the paper's model).

    Returns
    -------
    float or ndarray
        :math:`\\hat σ_0 = σ_0/σ^*`, dimensionless, same shape as *V_hat*.

    Examples
    --------
    >>> import softbond as sb
    >>> sb.steady_stress([0.5, 5.0], sb.StrongBondParams()).round(4)
    array([0.1918, 0.4048])
    """
    p = as_params(params)
    if method == "closed" and not needs_general(p):
        return _closed_stress(V_hat, p)
    v = _check_velocity(V_hat)
    r = _integrals(v, p, method)
    sigma = (r.VJ_w + r.VJ_s) / _denominator(r, v, p)
    _check_finite(sigma, v, p)
    return float(sigma) if np.ndim(sigma) == 0 else sigma


def _denominator(r, v, p: StrongBondParams):
    """1 + Î_w + Î_s, or ParameterError where it overflows: bonds that almost
    never rupture (u_w near the smallest double at a tiny V̂), whose mean age
    (Î, in τ_w) exceeds the largest double, so that no fraction can be formed."""
    denom = 1.0 + r.I_w + r.I_s
    vb = first_nonfinite(denom, v)
    if vb is not None:
        raise ParameterError(
            f"the bond population at V_hat = {vb:.6g} (u_w = {p.u_w:g}) is beyond the "
            "largest double: such bonds almost never rupture (their mean age in tau_w "
            "overflows); raise u_w or V_hat (see the table of tested ranges in docs/tour.md)")
    return denom


def zero_velocity_slope(params: StrongBondParams | None = None) -> float:
    """:math:`c = \\lim_{\\hat V\\to 0} \\hat σ_0/\\hat V` (docs/model.md).

    It is the late-time decay constant of the quasi-steady relaxation
    (σ̂c ≈ C e^{-t̂/c}). Elementary: ``c = Ĵ(0)/(1 + Î(0))`` at rest. Every
    force law is x̂ + O(x̂³/x̂_max²), so c does not depend on x̂_max; an Erlang
    transition changes it (:func:`~softbond.steady.general.general_rest_integrals`).

    Returns
    -------
    float
        c, dimensionless.
    """
    p = as_params(params)
    i_w, i_s, j_w, j_s = general_rest_integrals(p)
    c = (j_w + j_s) / (1.0 + i_w + i_s)
    if c < _NORMAL_MIN:  # (c ≈ 1/u_w² when bonds rupture fast)
        raise ParameterError(
            f"bonds at rest rupture almost at once with these parameters (rest rupture "
            f"rates u_w = {p.weak_rest_rate:.3g} and u_s tau_ws = {p.strong_rest_rate:.3g} "
            "per tau_w): the decay constant c = lim sigma0/V_hat (about 1/u_w^2) falls below "
            "the smallest normal double (2.2e-308); u_w up to about 1e150 keeps it one")
    return c


#: steady_stress_slope's default step in ln V̂ (and closed_form_slope's)
_SLOPE_STEP = 2e-3


def steady_stress_slope(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
                        rel_step: float = _SLOPE_STEP):
    """Slope :math:`d\\hat σ_0/d\\hat V`, dimensionless.

    By a Richardson-extrapolated central difference in ln V̂ (error
    O(h⁴) ≈ 1e-11 relative at the default step), and the exact limit c at
    V̂ = 0. Its sign tells velocity strengthening (> 0) from weakening.

    Parameters
    ----------
    V_hat : float or array_like
        Velocity, dimensionless, >= 0.
    params : StrongBondParams, optional
        Model parameters.
    rel_step : float
        Step h in ln V̂.
    """
    p = as_params(params)
    v = _check_velocity(V_hat)
    vv = np.atleast_1d(v).ravel()
    out = np.empty_like(vv)
    zero = vv == 0
    out[zero] = zero_velocity_slope(p)
    if np.any(~zero):
        h = as_real(rel_step, "rel_step", "step in ln V_hat", positive=True, finite=True)
        out[~zero] = _log_slope(lambda x: steady_stress(x, p), vv[~zero], h)
    out = out.reshape(v.shape)
    return float(out) if out.ndim == 0 else out


def _log_slope(stress, v: NDArray[np.float64], h: float) -> NDArray[np.float64]:
    """dσ̂0/dV̂ at the velocities *v* > 0 (1-D) from σ̂0 = *stress*(V̂): central
    differences in ln V̂ at steps h and h/2, Richardson-extrapolated (O(h⁴))."""
    u = np.log(v)
    f = stress(np.exp(np.concatenate([u + h, u - h, u + h / 2, u - h / 2]))).reshape(4, -1)
    d1 = (f[0] - f[1]) / (2 * h)
    d2 = (f[2] - f[3]) / h
    return (4 * d2 - d1) / 3 / v


def closed_form_slope(params: StrongBondParams):
    """A fast dσ̂0/dV̂ for trusted input: 1-D float arrays of V̂ > 0, no checks.

    :func:`steady_stress_slope`'s difference (default step) on
    :func:`~softbond.steady.closed_form_stress`, for solvers that ask for
    the slope at every step (the hybrid's switch); users call
    :func:`steady_stress_slope`, whose checks cost five times the slope.
    """
    stress = general_stress(params) if needs_general(params) else closed_form_stress(params)

    def slope(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return _log_slope(stress, v, _SLOPE_STEP)

    return slope


@dataclass(frozen=True)
class SteadyState(TableResult):
    """Steady sliding state at one or more velocities (Eqs 11-26, 42).

    Attributes
    ----------
    V_hat : ndarray
        Sliding velocity V/V*_w, dimensionless.
    sigma_hat : ndarray
        Friction stress σ0/σ*, dimensionless (Eq 42).
    bonds : ndarray
        Total bond fraction N/N0, dimensionless (Eq 21).
    weak_bonds : ndarray
        Weak bond fraction N_w/N0 (Eq 17), dimensionless.
    strong_bonds : ndarray
        Strong bond fraction N_s/N0 (Eq 18), dimensionless.
    params : StrongBondParams
        The parameters used.
    method : str
        ``"closed"`` or ``"quadrature"``.
    """

    V_hat: FloatArray
    sigma_hat: FloatArray
    bonds: FloatArray
    weak_bonds: FloatArray
    strong_bonds: FloatArray
    params: StrongBondParams
    method: str = "closed"

    _plot_function = "plot_steady"

    def _repr_title(self) -> str:
        return f"steady sliding at {np.size(self.V_hat)} velocities"

    @property
    def zero_velocity_slope(self) -> float:
        """c = lim σ̂0/V̂ as V̂ → 0, dimensionless."""
        return zero_velocity_slope(self.params)

    @property
    def strong_bond_fraction(self) -> NDArray[np.float64]:
        """N_s/N, the share of bonds that are strong, dimensionless."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.bonds > 0, self.strong_bonds / self.bonds, 0.0)

    def age_density(self, a_hat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Bond age densities n̂_w(â), n̂_s(â) (Eqs 22-23), per τ_w per N0.

        ``n̂(â) = (1 - N/N0) g(â)``, weak below t_wsw and strong above.

        Parameters
        ----------
        a_hat : array_like
            Bond ages â = t_a/τ_w, dimensionless, >= 0.

        Returns
        -------
        (n_w, n_s) : ndarrays of shape ``V_hat.shape + a_hat.shape``
            Densities (dimensionless); ∫ n_w dâ = N_w/N0, ∫ n_s dâ = N_s/N0.
        """
        a = as_real_array(a_hat, "a_hat", "bond age / tau_w", lo=0.0, finite=True)
        p = self.params
        births = np.asarray(1.0 - self.bonds)[(...,) + (None,) * a.ndim]
        if needs_general(p):
            return self._general_density(a, births)
        v = np.asarray(self.V_hat)[(...,) + (None,) * a.ndim]
        ln_g = survival_log(v, a, p)
        n = births * np.exp(ln_g)
        weak = a < p.t_wsw
        return np.where(weak, n, 0.0), np.where(weak, 0.0, n)

    def _general_density(self, a, births):
        """age_density by the general route: n̂ = (1 - N/N0)(P_w, P_s)."""
        v = np.atleast_1d(np.asarray(self.V_hat, dtype=np.float64))
        pw = np.empty(v.shape + a.shape)
        ps = np.empty_like(pw)
        for idx in np.ndindex(v.shape):
            if v[idx] > 0:
                pw[idx], ps[idx] = general_survivals(float(v[idx]), a, self.params)
            else:
                pw[idx], ps[idx] = _rest_survivals(a, self.params)
        shape = np.shape(self.V_hat) + a.shape
        return (births * pw.reshape(shape), births * ps.reshape(shape))

    def columns(self) -> dict[str, NDArray[np.float64]]:
        return {
            "V_hat": np.atleast_1d(self.V_hat),
            "sigma_hat": np.atleast_1d(self.sigma_hat),
            "bonds": np.atleast_1d(self.bonds),
            "weak_bonds": np.atleast_1d(self.weak_bonds),
            "strong_bonds": np.atleast_1d(self.strong_bonds),
        }

    def metadata(self) -> dict[str, Any]:
        return {"params": self.params.to_dict(), "method": self.method,
                "zero_velocity_slope": self.zero_velocity_slope}


def survival_log(V_hat: ArrayLike, a_hat: ArrayLike,
                 params: StrongBondParams) -> NDArray[np.float64]:
    """ln g(â) at steady sliding, the log survival probability (Eqs 12, 14, 36-37).

    Broadcasts *V_hat* against *a_hat*; dimensionless.
    """
    v = np.asarray(V_hat, dtype=np.float64)
    a = np.asarray(a_hat, dtype=np.float64)
    v, a = np.broadcast_arrays(v, a)
    p = params
    t = p.t_wsw
    g = p.gamma_hat
    lam = p.lambda_ws
    k1, k2 = p.weak_rest_rate, p.strong_rest_rate
    aw = np.minimum(a, t)
    out = np.empty(v.shape)
    zero = v == 0
    if math.isfinite(t):
        out[zero] = -k1 * aw[zero] - k2 * np.maximum(a[zero] - t, 0.0)
    else:
        out[zero] = -k1 * a[zero]
    pos = ~zero
    if np.any(pos):
        vp, ap, awp = v[pos], a[pos], aw[pos]
        with np.errstate(divide="ignore", over="ignore"):  # (γ̂V̂ = inf: hazard e^-inf = 0)
            # H_w(â) = z expm1(V â); above t_wsw add H_s = Y expm1(V (â - t)/λ)
            # each hazard capped at e^708 (the survival is 0 long before): no overflow,
            # also in their sum
            hw = np.exp(np.minimum(math.log(k1) - np.log(vp) - g * vp
                                   + log_expm1_array(vp * awp), 708.0))
            if math.isfinite(t):
                s = np.maximum(ap - t, 0.0)
                ln_y = (_ln_us_over_beta(p) - np.log(vp) - g * vp / lam + vp * t / lam)
                hs = np.exp(np.minimum(ln_y + log_expm1_array(vp * s / lam), 708.0))
            else:
                hs = 0.0
        out[pos] = -(hw + hs)
    return out


def _rest_survivals(a: NDArray[np.float64], p: StrongBondParams):
    """P_w, P_s at V̂ = 0 (no force) for either transition, dimensionless."""
    k1, k2, t = p.weak_rest_rate, p.strong_rest_rate, p.t_wsw
    if getattr(p, "transition", "sharp") != "erlang" or t == 0.0 or math.isinf(t):
        g = np.exp(survival_log(0.0, a, p))
        weak = a < t
        return np.where(weak, g, 0.0), np.where(weak, 0.0, g)
    from scipy.special import gammainc, gammaincc

    m = int(p.shape)
    r = m / t
    pw = np.exp(-k1 * a) * gammaincc(m, r * a)
    # P_s = ∫_0^a p_T(s) e^{-k1 s - k2 (a - s)} ds = e^{-k2 a} (r/b)^m P(m, b a), b = r + k1 - k2
    b = r + k1 - k2
    if b > 0:
        ps = np.exp(-k2 * a + m * math.log(r / b)) * gammainc(m, b * a)
    else:  # the strong rest rate exceeds r + k1: by quadrature of the same integrand
        from scipy.integrate import quad

        def one(x: float) -> float:
            return quad(lambda s: math.exp(m * math.log(r) + (m - 1) * math.log(max(s, 1e-300))
                                           - math.lgamma(m) - b * s - k2 * x),
                        0.0, x, epsabs=0.0, epsrel=1e-12, limit=200)[0]
        ps = np.array([one(float(x)) for x in a.ravel()]).reshape(a.shape)
    return pw, ps


def steady_state(V_hat: ArrayLike, params: StrongBondParams | None = None, *,
                 method: str = "closed") -> SteadyState:
    """Steady sliding state: stress, bond fractions and age distribution.

    Parameters
    ----------
    V_hat : float or array_like
        Sliding velocity V/V*_w, dimensionless, >= 0.
    params : StrongBondParams, optional
        Model parameters; default the paper's base set.
    method : {"closed", "general", "quadrature"}
        See :func:`steady_stress`; the result records the route taken.

    Returns
    -------
    SteadyState

    Examples
    --------
    >>> import softbond as sb
    >>> s = sb.steady_state([0.5, 5.0], sb.StrongBondParams())
    >>> s.sigma_hat.round(4)
    array([0.1918, 0.4048])
    >>> s.bonds.round(4), s.strong_bonds.round(4)   # N/N0 and N_s/N0
    (array([0.4555, 0.3076]), array([0.0409, 0.    ]))
    """
    p = as_params(params)
    v = _check_velocity(V_hat)
    r = _integrals(v, p, method)
    method = _route(p, method)
    denom = _denominator(r, v, p)
    return SteadyState(
        V_hat=v,
        sigma_hat=_check_finite((r.VJ_w + r.VJ_s) / denom, v, p),
        bonds=(r.I_w + r.I_s) / denom,
        weak_bonds=r.I_w / denom,
        strong_bonds=r.I_s / denom,
        params=p,
        method=method,
    )
