"""Time-dependent model: stop-and-relax to κ t̂ = 10, loading, first use.

* The hybrid solver (``simulate(method="auto")``) at κ = 1e-5 against the
  same at κ = 1e-2: its cost must not grow as κ → 0 (ratio >= 0.5), and at
  the gelatin stiffness κ = 3.2e-8 it completes (<= 30 s).
* The hybrid against the direct cohort solver (dt = 0.01) at κ = 1e-3 and
  1e-4: the info column gives max |Δσ̂|/σ̂0 over the whole run and the
  hybrid's own error estimate beside it (it must bound the difference).
* Load from rest, stop, relax (κ = 1e-3) against a plain first-order
  cohort scheme in numpy.
* First use: ``softbond relax`` in a fresh process with an empty numba
  cache (NUMBA_CACHE_DIR) against the second run (CPU time, subprocesses).

Stop-and-relax: steady sliding at V̂0 = 5 (the block loaded to σ̂0), then a
hold of 10/κ τ_w (base set).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

import numpy as np

import softbond as sb

from run import Case

P = sb.preset("base")
V0 = 5.0
S0 = float(sb.steady_stress(V0, P))
_last: dict = {}


def _stop_relax(kappa, method="auto", params=P, V=V0):
    r = sb.simulate([sb.hold(10.0 / kappa)], params, kappa=kappa, initial="steady",
                    initial_V_hat=V, method=method)
    _last[(kappa, method)] = r
    return r


def _chain_stop(params, kappa=1e-3):
    """The same stop-and-relax with the direct cohort solver (issue 25's target:
    a FENE chain at most 1.5x the Hookean one)."""
    return sb.simulate([sb.hold(10.0 / kappa)], params, kappa=kappa, initial="steady",
                       initial_V_hat=V0, method="direct")


def _accuracy(kappa):
    def info():
        h, d = _last[(kappa, "auto")], _last[(kappa, "direct")]
        diff = np.abs(h.sigma_hat - np.interp(h.t_hat, d.t_hat, d.sigma_hat))
        bound = bool(np.all(diff <= h.error_sigma_hat + 1e-8 * S0))
        est = h.error_sigma_hat.max() / S0
        return (f"[max|dsigma|/sigma0 = {diff.max() / S0:.2e}, estimate {est:.2e}"
                f" (bounds it at every row: {bound}); steps {h.stats['steps']} vs "
                f"{d.stats['steps']}]")
    return info


def _steps(kappa):
    return lambda: (f"[{_last[(kappa, 'auto')].stats['steps']} cohort steps, "
                    f"{_last[(kappa, 'auto')].stats['handovers']} hand-overs]")


# -- load from rest, stop, relax: against a first-order numpy scheme -----------------
KAPPA = 1e-3
T_LOAD = 1000.0            # tau_w of sliding at V0 from rest (steady to ~1e-6)
T_RELAX = 10.0 / KAPPA     # tau_w of relaxation: kappa t_hat = 10
PROBE = np.array([0.01, 0.1, 1.0, 3.0])  # relaxation times compared


def _softbond():
    r = sb.simulate([sb.slide(V0, T_LOAD), sb.hold(T_RELAX)], P, kappa=KAPPA, initial="rest")
    _softbond.last = r
    return r


def _probe(t_relax, sigma):
    return np.interp(PROBE + KAPPA * T_LOAD, t_relax, sigma)


def _reference(h: float = 0.05):
    """First-order explicit cohort scheme, fixed step h (numpy)."""
    cw, cs = P.weak_rest_rate, P.strong_rest_rate
    lam, g, tw = P.lambda_ws, P.gamma_hat, P.t_wsw
    n_steps = round((T_LOAD + T_RELAX) / h)
    cap = n_steps + 5000
    tb = np.empty(cap)
    xi = np.empty(cap)
    m = np.empty(cap)
    a = (np.arange(int(150 / h)) + 0.5) * h
    lng = -cw * np.minimum(a, tw) - cs * np.maximum(a - tw, 0.0)
    S = h * np.exp(lng).sum()
    m0 = h * np.exp(lng) / (1 + S)
    k = m0.size
    tb[:k], xi[:k], m[:k] = -a[::-1], 0.0, m0[::-1]
    lo, hi = 0, k
    t = x = Xp = V = 0.0
    out_t, out_s = np.empty(n_steps), np.empty(n_steps)
    for i in range(n_steps):
        Vp = V0 if t < T_LOAD - 1e-9 else 0.0
        sl = slice(lo, hi)
        age = t - tb[sl]
        f = (x - xi[sl]) - g * V
        rate = np.where(age >= tw, cs * np.exp(np.minimum(f / lam, 700)),
                        cw * np.exp(np.minimum(f, 700)))
        m[sl] *= np.exp(-rate * h)
        N = m[sl].sum()
        tb[hi], xi[hi], m[hi] = t + 0.5 * h, x, h * (1.0 - N)
        hi += 1
        Xp += Vp * h
        sl = slice(lo, hi)
        ms = m[sl]
        x_new = (KAPPA * Xp + (ms * xi[sl]).sum()) / (KAPPA + ms.sum())
        V = (x_new - x) / h
        x, t = x_new, t + h
        while m[lo] < 1e-17 and lo < hi - 1:
            lo += 1
        out_t[i], out_s[i] = t, KAPPA * (Xp - x)
    _reference.last = (KAPPA * out_t, out_s)
    return out_s


def _info():
    r = _softbond.last
    s = _probe(r.t_relax, r.sigma_hat)
    tr, sr = _reference.last
    d = np.max(np.abs(_probe(tr, sr) / s - 1))
    return (f"[{r.stats['steps']} steps, <= {r.stats['max_cohorts']} cohorts; "
            f"first-order h = 0.05 differs by {d:.1e} (rel.) at kappa t = "
            f"{', '.join(f'{v:g}' for v in PROBE)}]")


# -- first use: numba compiling into an empty cache ----------------------------------
_cpu: dict = {}


def _relax_cli(env) -> float:
    t0 = os.times()
    subprocess.run([sys.executable, "-m", "softbond", "relax", "--v0", "5", "--out",
                    os.devnull], env=env, check=True)
    t1 = os.times()
    return (t1.children_user - t0.children_user) + (t1.children_system - t0.children_system)


def _first_use():
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        _cpu["cold"] = _relax_cli(env)
        _cpu["warm"] = _relax_cli(env)


CASES = [
    Case("stop-relax hybrid kappa=1e-5 (ref: kappa=1e-2)", lambda: _stop_relax(1e-5),
         reference=lambda: _stop_relax(1e-2), reference_name="the same at kappa = 1e-2",
         repeat=3, note="(target: ratio >= 0.5)", info=_steps(1e-5)),
    Case("stop-relax hybrid kappa=3.2e-8", lambda: _stop_relax(3.2e-8), repeat=3,
         note="(target: <= 30 s)", info=_steps(3.2e-8)),
    Case("stop-relax hybrid kappa=3.2e-8, gelatin-5pct",
         lambda: _stop_relax(3.2e-8, params=sb.preset("gelatin-5pct"), V=1.5226),
         repeat=3, note="(V0 = 0.37 mm/s)"),
    Case("stop-relax hybrid vs direct, kappa=1e-3", lambda: _stop_relax(1e-3),
         reference=lambda: _stop_relax(1e-3, "direct"), reference_name="direct dt = 0.01",
         repeat=1, warmup=False, info=_accuracy(1e-3)),
    Case("stop-relax hybrid vs direct, kappa=1e-4", lambda: _stop_relax(1e-4),
         reference=lambda: _stop_relax(1e-4, "direct"), reference_name="direct dt = 0.01",
         repeat=1, warmup=False, info=_accuracy(1e-4)),
    Case("stop-relax FENE x_max=10 vs Hookean, direct, kappa=1e-3",
         lambda: _chain_stop(P.replace(force_law="fene", x_max=10.0)),
         reference=lambda: _chain_stop(P), reference_name="Hookean, direct dt = 0.01",
         repeat=3, note="(target: ratio >= 0.67, FENE at most 1.5x Hookean)"),
    Case("simulate: load, stop, relax to kappa t = 10", _softbond, reference=_reference,
         reference_name="numpy first-order fixed step h = 0.05", repeat=3, info=_info),
    Case("first 'softbond relax', empty numba cache", _first_use, repeat=1, warmup=False,
         note="(target: cold CPU <= 2x warm)",
         info=lambda: f"[CPU cold {_cpu['cold']:.2f} s, warm {_cpu['warm']:.2f} s: "
                      f"{_cpu['cold'] / _cpu['warm']:.2f}x]"),
]
