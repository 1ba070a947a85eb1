"""The population's stress response Z(s) to a base-velocity perturbation, and
the characteristic function of the block on the interface (docs/model.md §7.1).

With the base velocity V̂_b = V̂ + δV e^{st} (t̂ and s in τ_w), a bond of age
â gains the stretch δV e^{st} D(â), D = (1 − e^{−sâ})/s, its rupture rate
changes by δk_j = (∂k_j/∂x̂ D + ∂k_j/∂V̂_b) δV, and the births 1 − N by −δN.
Along the characteristics (∂_t + ∂_a) the linearised population balance
(M18) gives, per unit δV,

    δn̂_w = −n̂_w (q_w + e^{−sâ} δN/b),
    δn̂_s = −n̂_s (Q_s + e^{−sâ} δN/b) − R,

with q_w, Q_s the cumulative kernels ∫_0^â e^{−s(â−a')} δk_j(a') da' and R the
strong bonds' memory of the weak kernel at their transition age (a jump at
t_wsw for the sharp transition, where n̂_s Q_s + R = n̂_s q with q continuing
q_w). The births close the loop, δN = ∫ (δn̂_w + δn̂_s) dâ, and the stress
δσ̂ = ∫ Σ (δn̂_j f̂_j + n̂_j f̂_j' D δV) dâ = Z(s) δV. The block,
dσ̂/dt̂ = κ(V̂_p − V̂_b), adds δσ̂ = −κ δV/s: steady sliding is unstable when

    χ(s) = Z(s) + κ/s = 0

has a root with Re s > 0. Z(0) = dσ̂0/dV̂; s Z(s) → N/N0 · f̂_e' as s → ∞.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from .population import AgePopulation, panel_rule


def _stretch_kernel(s: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """e^{−sâ} and D(â) = (1 − e^{−sâ})/s; *s* (B, m), *a* (B, P, n) -> (B, m, P, n)."""
    em = np.expm1(-s[:, :, None, None] * a[:, None])
    zero = s == 0
    with np.errstate(invalid="ignore", divide="ignore"):
        D = -em / s[:, :, None, None]
    if np.any(zero):  # D = â at s = 0
        D[zero] = np.broadcast_to(a[:, None], D.shape)[zero]
    return em + 1.0, D


def _cumulative(s: np.ndarray, rate: np.ndarray, a: np.ndarray, half: np.ndarray,
                e_sa: np.ndarray, decay: np.ndarray | None = None) -> np.ndarray:
    """y(â) = ∫_0^â exp(−s(â − a') − (K(â) − K(a'))) rate(a') da' at the nodes.

    *s* (B, m); *rate* (B, m, P, n); *a* (B, P, n) node ages; *half* (B, P)
    half panel widths; *e_sa* = e^{−sâ} (B, m, P, n); *decay*, if given, the
    extra rate k(â) (B, P, n) whose integral K enters the propagator. Panel
    by panel, so every exponential spans one panel only; the panels are
    chained by a prefix sum.
    """
    _, S = panel_rule()
    if decay is None and np.all(np.abs(s.real) * a.max() < 300.0):  # from e^{−sâ}
        up = e_sa[..., :1] / e_sa
        expo = s[:, :, None] * (2.0 * half)[:, None]  # s × panel width
        expo = expo[..., None]
    else:  # e^{s(â − a_p) + K(â) − K(a_p)} within each panel
        rel = a - a[:, :, :1]
        expo = s[:, :, None, None] * rel[:, None]
        if decay is not None:
            expo = expo + ((decay @ S.T) * half[:, :, None])[:, None]
        up = np.exp(expo)
    inner = ((up * rate) @ S.T) * half[:, None, :, None]
    down = 1.0 / up
    # carry into panel p: Σ_{j<p} e^{−(E_p − E_j)} y_j(end), E the exponent at the edges
    edge = expo[..., -1]
    E = np.cumsum(edge, axis=2) - edge  # exponent at each panel's left edge
    if np.all(np.abs(E.real) < 600.0):
        u = np.cumsum(inner[..., -1] * np.exp(E), axis=2) - inner[..., -1] * np.exp(E)
        return down * (u * np.exp(-E))[..., None] + down * inner
    out = np.empty_like(inner)
    c = np.zeros(inner.shape[:2], dtype=inner.dtype)
    for p in range(a.shape[1]):
        out[:, :, p, :] = down[:, :, p, :] * (c[..., None] + inner[:, :, p, :])
        c = out[:, :, p, -1]
    return out


def _response(s: np.ndarray, b: dict) -> np.ndarray:
    """Z(s) for a batch: *s* (B, m); *b* the batched population arrays (see _batch)."""
    a, half, w = b["ages"], b["half"], b["weights"]
    e_sa, D = _stretch_kernel(s, a)
    n_w, n_s = b["density"]
    f_w, f_s = b["force"]
    kx, kv = b["dhazard_dstretch"], b["dhazard_dV"]
    if b["flux"] is None:  # sharp transition: one kernel, switching kind at t_wsw
        q = _cumulative(s, kx[:, None] * D + kv[:, None], a, half, e_sa)
        lost = (n_w + n_s)[:, None] * q  # −δn̂ per δV at fixed births
        lost_f = (n_w * f_w + n_s * f_s)[:, None] * q
    else:
        q_w = _cumulative(s, kx[0][:, None] * D + kv[0][:, None], a, half, e_sa)
        Q_s = _cumulative(s, kx[1][:, None] * D + kv[1][:, None], a, half, e_sa)
        R = _cumulative(s, b["flux"][:, None] * (q_w - Q_s), a, half, e_sa,
                        decay=b["hazard_s"])
        lost = n_w[:, None] * q_w + n_s[:, None] * Q_s + R
        lost_f = n_w[:, None] * f_w[:, None] * q_w + (n_s[:, None] * Q_s + R) * f_s[:, None]
    stiff = (n_w * b["dforce_dstretch"][0] + n_s * b["dforce_dstretch"][1])[:, None] * D
    wb = w[:, None]
    births = b["births"][:, None]
    g_hat = np.sum(e_sa * (n_w + n_s)[:, None] * wb, axis=(2, 3)) / births
    g_f = np.sum(e_sa * (n_w * f_w + n_s * f_s)[:, None] * wb, axis=(2, 3)) / births
    dN = -np.sum(lost * wb, axis=(2, 3)) / (1.0 + g_hat)  # δN per δV
    return np.sum((stiff - lost_f) * wb, axis=(2, 3)) - dN * g_f


def _batch(pops: list[AgePopulation]) -> dict:
    """Stack populations into batched arrays, padding with empty zero-width panels."""
    P = max(len(p.edges) - 1 for p in pops)
    n = panel_rule()[0].size

    def pad(x, fill_last=False):
        extra = P - x.shape[-2]
        if extra == 0:
            return x
        widths = [(0, 0)] * (x.ndim - 2) + [(0, extra), (0, 0)]
        return np.pad(x, widths, mode="edge" if fill_last else "constant")

    out: dict = {"births": np.array([p.births for p in pops])}
    out["ages"] = np.stack([pad(p.ages, True) for p in pops])
    out["half"] = np.stack([np.pad(p.half_widths, (0, P - p.half_widths.size)) for p in pops])
    out["weights"] = out["half"][:, :, None] * panel_rule()[1][-1][None, None, :]
    sharp = pops[0].sharp_transition is not None
    if any((p.sharp_transition is not None) != sharp for p in pops):
        raise ParameterError("a batch of populations must share one kind of transition")
    for name in ("density", "force", "dforce_dstretch"):
        out[name] = np.stack([pad(getattr(p, name)) for p in pops], axis=1)
    for name in ("dhazard_dstretch", "dhazard_dV"):
        arr = np.stack([pad(getattr(p, name)) for p in pops], axis=1)
        if sharp:  # the kernel follows the kind the bond has at its age
            weak = np.stack([pad(_weak_nodes(p)) for p in pops])
            arr = np.where(weak, arr[0], arr[1])
        out[name] = arr
    out["flux"] = None if sharp else np.stack([pad(p.transition_flux) for p in pops])
    out["hazard_s"] = None if sharp else np.stack([pad(p.hazard[1]) for p in pops])
    del n
    return out


def _weak_nodes(pop: AgePopulation) -> np.ndarray:
    """Nodes where a bond of the sharp model is weak (a weak panel's last
    node, at t_wsw, included: the left limit)."""
    weak = pop.ages < pop.sharp_transition
    weak[:, -1] = weak[:, 0]
    return weak


def stress_response(s: ArrayLike, pop: AgePopulation) -> np.ndarray:
    """Z(s) = δσ̂/δV̂_b of the bond population at steady sliding (docs/model.md §7.1).

    Parameters
    ----------
    s : complex or array_like of complex
        Laplace variables, per τ_w (e^{st̂}, t̂ in τ_w).
    pop : AgePopulation
        The steady population (from :func:`hookean_sharp_population` or a
        force law of :mod:`softbond.steady`); its grid must resolve |s|.

    Returns
    -------
    ndarray of complex, shape of *s*
        Z(s), dimensionless (σ* per V*_w). Z(0) = dσ̂0/dV̂.
    """
    s_arr = np.asarray(s, dtype=complex)
    return _response(s_arr.reshape(1, -1), _batch([pop]))[0].reshape(s_arr.shape)


def characteristic_function(s: ArrayLike, kappa: float, pop: AgePopulation) -> np.ndarray:
    """χ(s) = Z(s) + κ/s: its roots are the growth rates of perturbations of
    steady sliding on a spring of stiffness κ (dimensionless; s per τ_w)."""
    s_arr = np.asarray(s, dtype=complex)
    return stress_response(s_arr, pop) + kappa / s_arr
