"""Shared fixtures: high-precision references that do not use softbond."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import softbond as sb


def mp_g1(x, dps: int = 30):
    """G1(x) = d/ds Γ(s, x) at s = 0 (docs/model.md's reference)."""
    with mp.workdps(dps):
        X = mp.mpf(x)
        return mp.diff(lambda s: mp.gammainc(s, X), 0)


def mp_steady_integrals(V: float, p: sb.StrongBondParams, dps: int = 25):
    """Î and Ĵ by mpmath quadrature of the survival function in the variable
    w = ln(cumulative hazard); independent of E1/G1 and of softbond."""
    with mp.workdps(dps):
        Vm = mp.mpf(V)
        g = mp.mpf(p.gamma_hat)
        lam = mp.mpf(p.lambda_ws)
        t = mp.mpf(p.t_wsw)
        u_s = mp.mpf(p.u_w) / mp.mpf(p.u_ws)
        k2 = u_s * mp.mpf(p.tau_ws)
        lz = mp.log(p.u_w) - mp.log(Vm) - g * Vm

        # weak segment: H = z expm1(V â) -> â = log1p(H/z)/V; dâ = dH/(V (z + H))
        def seg(lnz, rate, a_end, shift):
            # ∫_0^{a_end} g dâ and ∫ (shift + â) g dâ with H = e^{lnz} expm1(rate â)
            z = mp.exp(lnz)
            h_end = z * mp.expm1(rate * a_end) if a_end != mp.inf else mp.inf
            lh_end = mp.log(h_end) if h_end != mp.inf else mp.mpf(10)
            lh_end = min(lh_end, mp.mpf(5))  # g = e^{-H} < e^{-148} beyond
            pts = sorted({lnz - 80, lnz, lh_end, mp.mpf(-5), mp.mpf(0)})
            pts = [w for w in pts if w <= lh_end]
            if len(pts) < 2:
                pts = [lh_end - 80, lh_end]

            def dens(w):  # H = e^w
                H = mp.exp(w)
                return mp.exp(-H) * H / (rate * (z + H))

            def age(w):
                return mp.log1p(mp.exp(w - lnz)) / rate

            i = mp.quad(dens, [pts[0] - 200, *pts])
            j = mp.quad(lambda w: (shift + age(w)) * dens(w), [pts[0] - 200, *pts])
            return i, j

        if p.t_wsw == np.inf:
            i_w, j_w = seg(lz, Vm, mp.inf, 0)
            return i_w, mp.mpf(0), j_w, mp.mpf(0)
        i_w, j_w = seg(lz, Vm, t, 0)
        h_t = mp.exp(lz) * mp.expm1(Vm * t)
        gw = mp.exp(-h_t)
        if gw < mp.mpf(10) ** -300:
            return i_w, mp.mpf(0), j_w, mp.mpf(0)
        lY = mp.log(k2 * lam) - mp.log(Vm) - g * Vm / lam + Vm * t / lam
        i_s, j_s = seg(lY, Vm / lam, mp.inf, t)
        return i_w, gw * i_s, j_w, gw * j_s


def mp_steady_stress(V: float, p: sb.StrongBondParams, dps: int = 25):
    i_w, i_s, j_w, j_s = mp_steady_integrals(V, p, dps)
    return V * (j_w + j_s) / (1 + i_w + i_s)


PARAM_SETS = {
    "base": sb.preset("base"),
    "gelatin": sb.preset("gelatin-5pct"),
    "weak": sb.preset("weak"),
    "base-gamma0": sb.StrongBondParams(gamma_hat=0.0),
    "stiff-strong": sb.StrongBondParams(u_w=3.0, u_ws=10.0, t_wsw=0.3, tau_ws=0.2,
                                        lambda_ws=1.5, gamma_hat=0.05),
    "never-strong": sb.StrongBondParams(t_wsw=np.inf),
}


@pytest.fixture(params=list(PARAM_SETS), ids=list(PARAM_SETS))
def param_set(request):
    return PARAM_SETS[request.param]


def mp_closed_stress(V, p: sb.StrongBondParams, dps: int = 30):
    """σ̂0(V̂) from docs/model.md's closed form in mpmath's E1 and the G1 above
    (each term in full precision, no scaled functions); independent of softbond."""
    with mp.workdps(dps):
        V = mp.mpf(V)
        lam, t, g = mp.mpf(p.lambda_ws), mp.mpf(p.t_wsw), mp.mpf(p.gamma_hat)
        u_s = mp.mpf(p.u_w) / mp.mpf(p.u_ws)
        z = mp.mpf(p.u_w) / V * mp.exp(-g * V)
        Z = z * mp.exp(V * t)
        zs = u_s * lam * mp.mpf(p.tau_ws) / V * mp.exp(-g * V / lam)  # u_s/(β V̂) e^{-γ̂V̂/λ}
        Y = zs * mp.exp(V * t / lam)
        a = V / lam
        gw = mp.exp(-(Z - z))
        e1z, e1Z, e1Y = mp.e1(z), mp.e1(Z), mp.e1(Y)
        g1z, g1Z, g1Y = (mp_g1(x, dps) for x in (z, Z, Y))
        i_w = mp.exp(z) * (e1z - e1Z) / V
        j_w = mp.exp(z) * (g1z - g1Z - mp.log(z) * (e1z - e1Z)) / V**2
        i_s = gw * mp.exp(Y) * e1Y / a
        j_s = gw * mp.exp(Y) * (g1Y - mp.log(zs) * e1Y) / a**2
        return V * (j_w + j_s) / (1 + i_w + i_s)
