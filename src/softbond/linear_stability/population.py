"""The steady age distribution on a panel grid: the seam between a force law and
the linear stability of steady sliding.

:class:`AgePopulation` is all that :func:`~softbond.linear_stability.stress_response`
needs to know about the bonds at steady sliding speed V̂: on a grid of bond
ages â (in τ_w; Chebyshev-Lobatto panels), for each bond kind (weak, strong)

* its density n̂_j(â) (per τ_w, in N0; ∫ n̂_w + n̂_s dâ = N/N0),
* its rupture rate k_j(â) (per τ_w) and the rate's derivatives with respect
  to the bond's stretch x̂ (at fixed base velocity) and to the base velocity
  V̂_b (at fixed stretch: the γ̂V̂ term of the force),
* its elastic force f̂_j(â) (in k_BT/λ_w; the stress is ∫ Σ n̂_j f̂_j dâ) and
  df̂_j/dx̂,

and how weak bonds turn strong: at one age (the paper's sharp transition,
Eq 6) or with a given flux density (a gradual transition such as Erlang(m)).
Every force law and transition the model has fits this form;
:func:`hookean_sharp_population` builds it for the paper's Hookean chain and
sharp transition (:class:`~softbond.inputs.params.StrongBondParams`).

All quantities are dimensionless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numpy.polynomial import chebyshev as _cheb

from .._results import FloatArray
from ..errors import ParameterError
from ..inputs.params import StrongBondParams
from ..steady import log_expm1, survival_log

#: Chebyshev-Lobatto nodes per panel.
PANEL_NODES = 16
#: The age grid ends where the cumulative rupture hazard reaches this (survival e^-50).
HAZARD_END = 50.0
#: Largest growth of the cumulative hazard across one panel.
PANEL_HAZARD = 2.0
#: Largest exponent of the rupture rate's growth (V̂ Δâ/λ), and of |s| Δâ, across a panel.
PANEL_EXPONENT = 6.0
#: Most panels of one grid (a parameter set beyond it is refused, not truncated).
MAX_PANELS = 20_000


@lru_cache(maxsize=8)
def panel_rule(n: int = PANEL_NODES) -> tuple[FloatArray, FloatArray]:
    """Chebyshev-Lobatto nodes x on [-1, 1] (increasing) and the cumulative
    integration matrix S with ∫_{-1}^{x_i} u dx ≈ Σ_j S_ij u(x_j) (spectral;
    its last row is the Clenshaw-Curtis rule)."""
    x = -np.cos(np.pi * np.arange(n) / (n - 1))
    vander = _cheb.chebvander(x, n - 1)
    integ = np.empty((n, n))
    for k in range(n):
        c = np.zeros(n)
        c[k] = 1.0
        integ[:, k] = _cheb.chebval(x, _cheb.chebint(c, lbnd=-1))
    S = np.linalg.solve(vander.T, integ.T).T
    x.setflags(write=False)
    S.setflags(write=False)
    return x, S


@dataclass(frozen=True)
class AgePopulation:
    """Steady bond population over age at sliding speed V̂, on a panel grid.

    Arrays have shape ``(panels, nodes)``: node i of panel p sits at age
    ``ages[p, i]`` (Chebyshev-Lobatto points of [edges[p], edges[p+1]]).
    Index 0 is the weak kind, 1 the strong kind.

    Attributes
    ----------
    V_hat : float
        Steady sliding velocity, dimensionless.
    edges : ndarray, shape (panels + 1,)
        Panel edges in â (τ_w), increasing from 0. The grid must reach ages
        where the survival is negligible (the integrals are cut there).
    births : float
        Birth rate (1 - N/N0) per τ_w, in N0 (Eq 8), dimensionless.
    density : ndarray, shape (2, panels, nodes)
        n̂_w, n̂_s per τ_w in N0 (Eqs 22-23).
    hazard : ndarray, shape (2, panels, nodes)
        Rupture rates k_w, k_s per τ_w (Eqs 6-7, 9), each of its own kind at
        that age (defined at every age, also where the kind has no bonds).
    dhazard_dstretch : ndarray, shape (2, panels, nodes)
        ∂k_j/∂x̂ at fixed base velocity (x̂ in k_BT/(λ_w M)).
    dhazard_dV : ndarray, shape (2, panels, nodes)
        ∂k_j/∂V̂_b at fixed stretch (through the force's −γ̂V̂_b part).
    force : ndarray, shape (2, panels, nodes)
        Elastic chain force f̂_e(x̂) at the steady stretch, in k_BT/λ_w.
    dforce_dstretch : ndarray, shape (2, panels, nodes)
        df̂_e/dx̂ there.
    sharp_transition : float or None
        The age t_wsw at which every weak bond turns strong (an edge of the
        grid; ``inf`` for never), or None for a gradual transition.
    transition_flux : ndarray or None, shape (panels, nodes)
        Gradual transition only: bonds turning strong per τ_w per unit age,
        in N0 (births × transition-age density × weak survival), so that
        dn̂_w/dâ = −k_w n̂_w − flux and dn̂_s/dâ = flux − k_s n̂_s.
    """

    V_hat: float
    edges: FloatArray
    births: float
    density: FloatArray
    hazard: FloatArray
    dhazard_dstretch: FloatArray
    dhazard_dV: FloatArray
    force: FloatArray
    dforce_dstretch: FloatArray
    sharp_transition: float | None = None
    transition_flux: FloatArray | None = None

    def __post_init__(self) -> None:
        if (self.sharp_transition is None) == (self.transition_flux is None):
            raise ParameterError("an AgePopulation needs exactly one of sharp_transition "
                                 "(an age) and transition_flux (an array)")
        shape = (2, len(self.edges) - 1, panel_rule()[0].size)
        for name in ("density", "hazard", "dhazard_dstretch", "dhazard_dV", "force",
                     "dforce_dstretch"):
            arr = getattr(self, name)
            if np.shape(arr) != shape or not np.all(np.isfinite(arr)):
                raise ParameterError(f"AgePopulation.{name} must be a finite array of shape "
                                     f"{shape} (kinds, panels, nodes); got shape "
                                     f"{np.shape(arr)}")
        if self.transition_flux is not None and np.shape(self.transition_flux) != shape[1:]:
            raise ParameterError(f"AgePopulation.transition_flux must have shape {shape[1:]}")

    @cached_property
    def half_widths(self) -> FloatArray:
        """Half the width of each panel, τ_w."""
        return 0.5 * np.diff(self.edges)

    @cached_property
    def ages(self) -> FloatArray:
        """Node ages â, shape (panels, nodes), τ_w."""
        return age_nodes(self.edges)

    @cached_property
    def weights(self) -> FloatArray:
        """Quadrature weights of the nodes (Clenshaw-Curtis per panel), τ_w."""
        return self.half_widths[:, None] * panel_rule()[1][-1][None, :]

    @property
    def bonds(self) -> float:
        """N/N0 = ∫ (n̂_w + n̂_s) dâ, dimensionless."""
        return float(np.sum(self.density.sum(axis=0) * self.weights))

    @property
    def stress(self) -> float:
        """σ̂0 = ∫ Σ n̂_j f̂_j dâ, dimensionless (Eq 24 with the γ̂ terms cancelled)."""
        return float(np.sum((self.density * self.force).sum(axis=0) * self.weights))

def too_many_panels(V: float, p) -> ParameterError:
    """The error of an age grid that would need more than MAX_PANELS panels."""
    return ParameterError(
        f"the steady age distribution at V_hat = {V:.6g} needs more than {MAX_PANELS} "
        f"quadrature panels (rupture rates u_w = {p.u_w:.3g}, u_s tau_ws = "
        f"{p.strong_rest_rate:.3g} per tau_w): bonds live too long against the "
        "frequencies asked for")



def age_nodes(edges: FloatArray) -> FloatArray:
    """Chebyshev-Lobatto node ages of the panels between *edges*, shape (panels, nodes)."""
    x = panel_rule()[0]
    lo = edges[:-1, None]
    return lo + 0.5 * np.diff(edges)[:, None] * (x[None, :] + 1.0)


def _lambert_w_exp(ln_r: float) -> float:
    """y >= 0 with y e^y = e^{ln_r} (the principal Lambert W of e^{ln_r}), by Newton."""
    if ln_r > 700.0:
        return 700.0
    r = math.exp(ln_r)
    y = math.log1p(r) if ln_r < 1.0 else ln_r - math.log(ln_r)
    for _ in range(60):
        ey = math.exp(y)
        step = (y * ey - r) / (ey * (1.0 + y))
        y -= step
        if abs(step) <= 1e-12 * max(y, 1e-300):
            break
    return y


def _hazard_integral(V: float, a: float, p: StrongBondParams) -> float:
    """−ln g(â) of the Hookean sharp model (the grid's stopping rule; the
    survival itself comes from :func:`softbond.steady.survival_log`)."""
    t = p.t_wsw
    aw = min(a, t)
    if V == 0.0:
        return p.u_w * aw + p.strong_rest_rate * max(a - t, 0.0)
    ln_w = math.log(p.u_w) - math.log(V) - p.gamma_hat * V
    total = 0.0
    if aw > 0:
        total = math.exp(min(ln_w + log_expm1(V * aw), 700.0))
    if a > t:
        lam = p.lambda_ws
        ln_s = (p.log_strong_rest_rate + math.log(lam) - math.log(V)
                + V * (t - p.gamma_hat) / lam)
        total += math.exp(min(ln_s + log_expm1(V * (a - t) / lam), 700.0))
    return total


def _hazard_edges(V: float, p: StrongBondParams, omega_max: float | None) -> FloatArray:
    """Panel edges for the Hookean sharp model: split at t_wsw, each panel
    narrow enough that the hazard's growth (V̂ Δâ/λ), its integral over the
    panel and ω_max Δâ stay within the panel resolution; up to the age where
    the cumulative hazard reaches HAZARD_END."""
    t = p.t_wsw
    edges = [0.0]
    a = 0.0
    h_omega = math.inf if omega_max is None else PANEL_EXPONENT / omega_max
    while True:
        if _hazard_integral(V, a, p) >= HAZARD_END:
            break
        weak = a < t
        lam = 1.0 if weak else p.lambda_ws
        c = p.u_w if weak else p.strong_rest_rate
        rate_exp = V * (a - p.gamma_hat) / lam
        h = h_omega
        if V > 0:
            h = min(h, PANEL_EXPONENT * lam / V)
        # the rate at the panel's right end stays below PANEL_HAZARD / h:
        # c e^{V(a+h-γ)/λ} h <= PANEL_HAZARD
        ln_k = math.log(c) + min(rate_exp, 700.0)
        if ln_k > -700.0:
            if V > 0:  # y e^y <= r with y = V h/λ
                ln_r = math.log(PANEL_HAZARD * V / lam) - ln_k
                h = min(h, _lambert_w_exp(ln_r) * lam / V)
            else:
                h = min(h, PANEL_HAZARD * math.exp(-ln_k))
        if weak and a + h >= t:
            h = t - a
        a = a + h
        edges.append(a)
        if len(edges) > MAX_PANELS:
            raise too_many_panels(V, p)
    if len(edges) < 2:  # (the hazard starts above HAZARD_END: cannot happen for finite rates)
        edges.append(min(h_omega, 1.0))
    return np.asarray(edges)


def hookean_sharp_population(V_hat: float, params: StrongBondParams, *,
                             omega_max: float | None = None) -> AgePopulation:
    """The paper's model at steady sliding speed V̂ as an :class:`AgePopulation`.

    Hookean chain, f̂_e = x̂ = V̂â and f̂ = f̂_e − γ̂V̂_b (before Eq 27); rupture
    rates k = c e^{f̂/λ} with c = u_w, λ = 1 for weak bonds and
    c = u_s τ_ws, λ = λ_ws for strong ones (Eqs 6-7); sharp transition at
    t_wsw (Eq 6); births 1 − N/N0 (Eq 8).

    Parameters
    ----------
    V_hat : float
        Steady sliding velocity, dimensionless, >= 0.
    params : StrongBondParams
        Model parameters.
    omega_max : float, optional
        Largest |s| (per τ_w) the grid must resolve, > 0; default: only the
        rates' own scales (enough for |s| up to about the rupture rates).
    """
    p = params
    V = float(V_hat)
    edges = _hazard_edges(V, p, None if omega_max is None else float(omega_max))
    a = age_nodes(edges)
    t = p.t_wsw
    weak_panel = (edges[:-1] < t)[:, None] & np.ones(a.shape, dtype=bool)
    g = np.exp(survival_log(V, a, p))
    # the last weak panel's right node sits at t_wsw: it is weak there (left limit)
    weights = np.diff(edges)[:, None] * 0.5 * panel_rule()[1][-1][None, :]
    ln_c = np.array([math.log(p.u_w), p.log_strong_rest_rate])[:, None, None]
    lam = np.array([1.0, p.lambda_ws])[:, None, None]
    with np.errstate(over="ignore"):  # capped: the survival is 0 long before
        k = np.exp(np.minimum(ln_c + V * (a[None] - p.gamma_hat) / lam, 700.0))
    I_hat = float(np.sum(g * weights))
    births = 1.0 / (1.0 + I_hat)
    density = births * np.stack([np.where(weak_panel, g, 0.0), np.where(weak_panel, 0.0, g)])
    x = np.broadcast_to(V * a, (2, *a.shape))
    return AgePopulation(
        V_hat=V, edges=edges, births=births, density=density, hazard=k,
        dhazard_dstretch=k / lam, dhazard_dV=-p.gamma_hat * k / lam,
        force=np.array(x), dforce_dstretch=np.ones((2, *a.shape)),
        sharp_transition=t)
