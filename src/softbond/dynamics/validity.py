"""Eq 5's measure of the quasi-steady approximation: |∂n/∂t| against |∂n/∂t_a|."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_int, as_real_array
from ..inputs.params import StrongBondParams
from ..steady import steady_state, survival_log
from ._args import _check_params, _positive


def _node_derivative(t, y, segment):
    """dy/dt at the rows by centred differences within each leg."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = np.zeros_like(y)
    if t.size < 3:
        return out
    seg = np.asarray(segment)
    for s in np.unique(seg[1:]):
        rows = np.flatnonzero(seg == s)
        lo = max(rows[0] - 1, 0)
        idx = np.arange(lo, rows[-1] + 1)
        if idx.size >= 2:
            out[idx] = np.gradient(y[idx], t[idx])
    return out


def quasi_steady_validity(V_hat: ArrayLike, dV_dt_hat: ArrayLike,
                          params: StrongBondParams | None = None, *,
                          n_age: int = 400) -> NDArray[np.float64]:
    """Eq 5's ratio ``|∂n/∂t| / |∂n/∂t_a|`` for a population at the steady
    distribution of a changing velocity.

    If the bonds follow :math:`\\hat n = \\hat n_{ss}(\\hat a; \\hat V_c(\\hat t))`
    then :math:`∂\\hat n/∂\\hat t = (∂\\hat n_{ss}/∂\\hat V)\\,d\\hat V_c/d\\hat t`,
    while :math:`∂\\hat n/∂\\hat a` has total variation
    :math:`\\hat n(0) = 1 - N/N_0` (the steady density falls monotonically
    from 1 - N to 0). The measure returned is

    .. math::

        ε = |d\\hat V_c/d\\hat t| \\int_0^\\infty |∂\\hat n_{ss}/∂\\hat V|\\,d\\hat a
            \\,\\big/\\, (1 - N/N_0),

    the ratio of the L1 norms of the two sides of Eq 5; the quasi-steady
    approximation holds where ε ≪ 1. With time in τ_w, a quasi-steady
    relaxation has dV̂c/dt̂ = κ dV̂c/dt̂_relax, so ε ∝ κ.

    Parameters
    ----------
    V_hat : array_like
        Velocities V̂c, dimensionless, >= 0.
    dV_dt_hat : array_like
        dV̂c/dt̂ with t̂ in τ_w, same shape.
    params : StrongBondParams, optional
    n_age : int
        Age nodes per bond kind for the quadrature.

    Returns
    -------
    ndarray
        ε, dimensionless, same shape as *V_hat*.
    """
    p = _check_params(params, hybrid=True)
    n_age = as_int(n_age, "n_age", "age nodes per bond kind", lo=10, hi=10**6)
    v = np.atleast_1d(as_real_array(V_hat, "V_hat", "sliding velocity", lo=0.0, finite=True))
    a_dot = np.abs(np.atleast_1d(as_real_array(dV_dt_hat, "dV_dt_hat", finite=True)))
    v, a_dot = np.broadcast_arrays(v, a_dot)
    out = np.empty(v.shape)
    flat_v, flat_a, flat_o = v.ravel(), a_dot.ravel(), out.ravel()
    for i0 in range(0, flat_v.size, 256):
        vv = flat_v[i0:i0 + 256]
        flat_o[i0:i0 + 256] = flat_a[i0:i0 + 256] * _dn_dV_l1(vv, p, n_age)
    return out.reshape(np.shape(V_hat)) if np.ndim(V_hat) else out


def relaxation_validity(relaxation, kappa: float, t_hat: ArrayLike | None = None,
                        params: StrongBondParams | None = None) -> NDArray[np.float64]:
    """Eq 5's ratio along a quasi-steady relaxation (:func:`softbond.relax`)
    for a block with stiffness ratio κ.

    With time in τ_w the creep velocity changes at dV̂c/dt̂ = κ dV̂c/dt̂_relax,
    so the measure of :func:`quasi_steady_validity` is proportional to κ: it
    says for which κ the quasi-steady solution can be trusted.

    Parameters
    ----------
    relaxation : softbond.RelaxationResult
    kappa : float
        κ = K_b/(M N0), dimensionless, > 0.
    t_hat : array_like, optional
        Relaxation times t/t* (default the result's own grid).
    params : StrongBondParams, optional
        Default the relaxation's own parameters.

    Returns
    -------
    ndarray
        ε at each time, dimensionless.
    """
    kappa = _positive(kappa, "kappa (block-to-bond stiffness ratio K_b/(M N0))")
    p = params if params is not None else relaxation.params
    t = as_real_array(relaxation.t_hat if t_hat is None else t_hat, "t_hat", lo=0.0,
                      finite=True)
    h = 1e-6 * np.maximum(t, 1e-3)
    V = np.asarray(relaxation.V_at(t), dtype=float)
    dV = (np.asarray(relaxation.V_at(t + h)) - np.asarray(relaxation.V_at(np.maximum(t - h, 0))))
    dV = dV / (t + h - np.maximum(t - h, 0))
    return quasi_steady_validity(V, kappa * dV, p)


def _dn_dV_l1(v, p, n_age):
    """∫|∂n_ss/∂V| dâ / (1 - N) at each v (central difference in V)."""
    hrel = 1e-4
    dv = np.maximum(hrel * v, 1e-7)
    vp, vm = v + dv, np.maximum(v - dv, 0.0)
    # age grid: up to where the rest survival is < 1e-18, denser for fast velocities
    k_min = min(p.weak_rest_rate, p.strong_rest_rate if math.isfinite(p.t_wsw) else np.inf)
    a_end = 42.0 / k_min
    if math.isfinite(p.t_wsw) and p.t_wsw > 0:
        a = np.concatenate([np.linspace(0, min(p.t_wsw, a_end), n_age),
                            p.t_wsw + np.geomspace(1e-6, max(a_end, p.t_wsw) - p.t_wsw + 1e-6,
                                                   n_age)])
    else:
        a = np.concatenate([np.linspace(0, 2.0, n_age), np.geomspace(2.0, a_end, n_age)[1:]])
    a = np.unique(a)

    def dens(vel):
        s = steady_state(vel, p)
        return (1.0 - s.bonds)[:, None] * np.exp(survival_log(vel[:, None], a[None, :], p))

    n_p, n_m = dens(vp), dens(vm)
    deriv = (n_p - n_m) / (vp - vm)[:, None]
    l1 = np.trapezoid(np.abs(deriv), a, axis=1)
    n0 = 1.0 - steady_state(v, p).bonds
    # a population saturated to the last double (1 - N = 0: no births, bonds that do
    # not rupture, e.g. a huge gamma_hat) has no density left to change with V: the
    # measure is 0 there, not 0/0
    safe = np.where(n0 > 0, n0, 1.0)
    return np.where(n0 > 0, l1 / safe, 0.0)
