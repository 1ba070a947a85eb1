"""The steady age distribution of every force law and transition the model has,
as an :class:`~softbond.linear_stability.population.AgePopulation`.

FENE and worm-like chains and the Erlang(m) transition (issue 25; docs/model.md,
"The general model"): a bond of age â has stretch x̂ = V̂â and force f̂_e(x̂);
its rupture rate is k_w = u_w e^{f̂} while weak and k_s = u_s τ_ws e^{f̂/λ_ws}
once strong, with f̂ = f̂_e(x̂) − γ̂V̂. So ∂k_j/∂x̂ = k_j f̂_e′(x̂)/λ_j and
∂k_j/∂V̂_b = −γ̂ k_j/λ_j (λ_w = 1), and a bond's force responds to its extra
stretch through f̂_e′. The survivals P_w, P_s and the force law are the general
steady route's (:mod:`softbond.steady.general`); this module only lays the
panel grid that the stress response needs and samples them on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..steady import _general as _g
from ..steady.general import general_args, general_survivals
from .population import (
    HAZARD_END,
    MAX_PANELS,
    PANEL_EXPONENT,
    PANEL_HAZARD,
    AgePopulation,
    age_nodes,
    panel_rule,
    too_many_panels,
)


def _forces(x: np.ndarray, args: tuple) -> tuple[np.ndarray, np.ndarray]:
    """f̂_e and f̂_e′ at stretches *x* (any shape)."""
    flat = np.ascontiguousarray(x, dtype=np.float64).ravel()
    out = np.empty((2, flat.size))
    _g.force_array(flat, out, args[0], args[1], args[2])
    return out[0].reshape(np.shape(x)), out[1].reshape(np.shape(x))


def _erlang(a: np.ndarray, r: float, m: int) -> tuple[np.ndarray, np.ndarray]:
    """P(T > â) and the density p_T(â) of the Erlang(m, rate r) transition age."""
    flat = np.ascontiguousarray(a, dtype=np.float64).ravel()
    out = np.empty((2, flat.size))
    _g.erlang_array(flat, out, float(r), int(m), math.lgamma(m))
    return out[0].reshape(np.shape(a)), out[1].reshape(np.shape(a))


class _Grid:
    """Lays panels along the age axis for one velocity (see :func:`general_edges`)."""

    def __init__(self, V: float, p: StrongBondParams, args: tuple, omega_max: float | None):
        code, xm, _, ln_uw, ln_k2, lam, g, t, erl, m, _ = args
        self.V, self.p, self.args = V, p, args
        self.a_axis = xm / V if code in (_g.FENE, _g.WLC) else math.inf
        self.ln_c = (ln_uw - g * V, ln_k2 - g * V / lam)
        self.scale = (1.0, 1.0 / lam)
        self.t = t
        self.gradual = bool(erl) and 0.0 < t < math.inf
        self.r = m / t if self.gradual else 0.0
        self.m = m
        self.h_omega = math.inf if omega_max is None else PANEL_EXPONENT / omega_max

    def force(self, x: float) -> tuple[float, float]:
        return _g.force(x, self.args[0], self.args[1], self.args[2])

    def rate(self, f: float, j: int) -> float:
        return math.exp(min(self.ln_c[j] + f * self.scale[j], 700.0))

    def width(self, a: float, kinds: tuple[int, ...]) -> float:
        """The next panel's width from age *a*: the rate growth (the exponent of
        the hazards) and the hazard integral over it within the panel
        resolution, ω_max Δâ too, at most half the way to x̂_max/V̂, and the
        Erlang density resolved."""
        V = self.V
        h = self.h_omega
        if self.a_axis < math.inf:
            h = min(h, 0.5 * (self.a_axis - a))
        f0, fp0 = self.force(V * a)
        for j in kinds:
            slope = V * fp0 * self.scale[j]
            if slope > 0.0:
                h = min(h, PANEL_EXPONENT / slope)
            k0 = self.rate(f0, j)
            if k0 > 0.0:
                h = min(h, PANEL_HAZARD / k0)
        if self.gradual:
            h = min(h, PANEL_EXPONENT / self.r)
            if self.m > 8:  # the power â^{m-1} is no longer a polynomial of the nodes
                h = min(h, math.sqrt(self.m - 1.0) / self.r)
        if not self.gradual and a < self.t:
            h = min(h, self.t - a)
        if not math.isfinite(h):  # no hazard and no transition yet: the velocity's scale
            h = PANEL_EXPONENT / V
        for _ in range(80):  # the whole panel within the rules (curved laws steepen)
            fe = self.force(V * (a + h))[0]
            ok = math.isfinite(fe)
            for j in kinds:
                if not ok:
                    break
                ok = ((fe - f0) * self.scale[j] <= PANEL_EXPONENT
                      and self.rate(fe, j) * h <= PANEL_HAZARD)
            if ok:
                return h
            h *= 0.5
        return h

    def hazard_step(self, a: float, h: float) -> tuple[float, float]:
        """The cumulative hazards' growth over [a, a + h] (Clenshaw-Curtis)."""
        x, S = panel_rule()
        nodes = a + 0.5 * h * (x + 1.0)
        f = _forces(self.V * nodes, self.args)[0]
        w = 0.5 * h * S[-1]
        out = []
        for j in (0, 1):
            with np.errstate(over="ignore"):
                k = np.exp(np.minimum(self.ln_c[j] + f * self.scale[j], 700.0))
            out.append(float(w @ k))
        return out[0], out[1]


def general_edges(V: float, p: StrongBondParams, omega_max: float | None = None,
                  args: tuple | None = None) -> np.ndarray:
    """Panel edges in â (τ_w) for the steady population at V̂ of any law.

    Each panel keeps the rate growth V̂ f̂_e′ Δâ/λ, its hazard integral and
    ω_max Δâ within the resolution of its 16 nodes, steps at most half the
    way to x̂_max/V̂ (FENE, WLC: the edges stop before it), ends at t_wsw for
    the sharp transition, and resolves the Erlang density. The grid ends once
    the weak survival P_w has fallen below e^{−HAZARD_END} (at â_1) and the
    strong hazard since â_1 has reached HAZARD_END: then
    P_s(â) ≤ e^{−(K_s(â) − K_s(â_1))} + P_w(â_1) is negligible.
    """
    args = args or general_args(p)
    grid = _Grid(float(V), p, args, omega_max)
    t = grid.t
    a, K_w, K_s = 0.0, 0.0, 0.0
    weak_alive = t > 0.0
    ref_s = None if weak_alive else 0.0  # K_s at â_1
    edges = [0.0]
    while True:
        if weak_alive:
            ln_q = 0.0
            if grid.gradual:
                q = _g.erlang_terms(a, grid.r, grid.m, math.lgamma(grid.m))[0]
                ln_q = math.log(q) if q > 0.0 else -math.inf
            elif a >= t:
                ln_q = -math.inf
            if ln_q - K_w <= -HAZARD_END:
                weak_alive = False
                ref_s = K_s
                if not grid.gradual and a < t:  # the weak died out: no strong bonds
                    break
        if not weak_alive and (math.isinf(t) or K_s - ref_s >= HAZARD_END):
            break
        if grid.gradual:
            kinds = (0, 1) if weak_alive else (1,)
        else:
            kinds = (0,) if a < t else (1,)
        h = grid.width(a, kinds)
        if not h > 0.0 or a + h == a:
            raise ParameterError(
                f"the steady age distribution at V_hat = {V:.6g} cannot be resolved in "
                f"doubles near age {a:.6g} (force_law = {p.force_law}, x_max = {p.x_max:g})")
        dw, ds = grid.hazard_step(a, h)
        K_w += dw
        K_s += ds if (grid.gradual or a >= t) else 0.0
        a += h
        edges.append(a)
        if len(edges) > MAX_PANELS:
            raise too_many_panels(V, p)
    if len(edges) < 2:
        edges.append(min(grid.h_omega, 1.0))
    return np.asarray(edges)


def general_population(V_hat: float, params: StrongBondParams, *,
                       omega_max: float | None = None) -> AgePopulation:
    """The steady population at V̂ for any force law and transition (docs/model.md §7.1).

    Hazards k_j = c_j e^{(f̂_e(V̂â) − γ̂V̂)/λ_j} (c_w = u_w, λ_w = 1;
    c_s = u_s τ_ws, λ_s = λ_ws), ∂k_j/∂x̂ = k_j f̂_e′/λ_j, ∂k_j/∂V̂_b =
    −γ̂ k_j/λ_j; densities births × P_j with births = 1/(1 + Î) (Eq 8); for
    the Erlang transition the flux births × p_T(â) e^{−K_w(â)}.

    Parameters
    ----------
    V_hat : float
        Steady sliding velocity, dimensionless, > 0.
    params : StrongBondParams
        Model parameters (any ``force_law`` and ``transition``).
    omega_max : float, optional
        Largest |s| (per τ_w) the grid must resolve, > 0; default the rates'
        own scales.
    """
    p = params
    V = float(V_hat)
    args = general_args(p)
    edges = general_edges(V, p, None if omega_max is None else float(omega_max), args)
    a = age_nodes(edges)
    code, xm, table, ln_uw, ln_k2, lam, g, t, erl, m, _ = args
    f, fp = _forces(V * a, args)
    gradual = bool(erl) and 0.0 < t < math.inf
    P_w, P_s = general_survivals(V, a, p, args)
    weights = 0.5 * np.diff(edges)[:, None] * panel_rule()[1][-1][None, :]
    births = 1.0 / (1.0 + float(np.sum((P_w + P_s) * weights)))
    if gradual:
        density = births * np.stack([P_w, P_s])
        # e^{-K_w} alone: the same route with the transition never reached
        weak_only = (code, xm, table, ln_uw, ln_k2, lam, g, math.inf, False, 1, 0.0)
        e_kw = general_survivals(V, a, p, weak_only)[0]
        flux = births * _erlang(a, m / t, m)[1] * e_kw
    else:
        weak_panel = np.broadcast_to((edges[:-1] < t)[:, None], a.shape)
        total = P_w + P_s  # continuous at t_wsw; the weak panel's last node is weak
        density = births * np.stack([np.where(weak_panel, total, 0.0),
                                     np.where(weak_panel, 0.0, total)])
        flux = None
    ln_c = np.array([ln_uw - g * V, ln_k2 - g * V / lam])[:, None, None]
    inv = np.array([1.0, 1.0 / lam])[:, None, None]
    with np.errstate(over="ignore"):  # capped: the survival is 0 long before
        k = np.exp(np.minimum(ln_c + f[None] * inv, 700.0))
    return AgePopulation(
        V_hat=V, edges=edges, births=births, density=density, hazard=k,
        dhazard_dstretch=k * inv * fp[None], dhazard_dV=-g * k * inv,
        force=np.stack([f, f]), dforce_dstretch=np.stack([fp, fp]),
        sharp_transition=None if gradual else t, transition_flux=flux)
