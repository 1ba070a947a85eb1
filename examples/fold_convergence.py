"""The full model converges to the jump-continued quasi-steady relaxation.

For the paper's Fig 2 set with u_s = 0.3 (N-shaped steady law, a fold at
V̂_b ≈ 1.03 below V̂0 = 5), the time-dependent model (Eq 3,
:func:`softbond.simulate`) is started in steady sliding at V̂ = 5 and the
puller stopped; in the relaxation scale t̂ = κ t/τ_w its stress is compared
with :func:`softbond.relax`, which jumps at the fold to V̂_c ≈ 0.13 and goes
on. The largest difference over t̂ ∈ [0, 5], relative to σ̂0(5), falls as
κ → 0 (slowest near the fold, about κ^(2/3), faster elsewhere).

Run ``python examples/fold_convergence.py`` for the table;
:func:`kappa_convergence` returns the arrays (for a figure, e.g. fig8).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

import softbond as sb

#: the paper's base set with u_s = u_w/u_ws = 0.3 (Fig 2)
PARAMS = sb.StrongBondParams().replace(u_s=0.3)
V0_HAT = 5.0
T_MAX = 5.0  # t/t*


@dataclass(frozen=True)
class Convergence:
    """Time-dependent stops against the quasi-steady relaxation, one per κ.

    Attributes
    ----------
    kappa : ndarray
        κ = τ_w/t*, dimensionless.
    max_rel_dev : ndarray
        max over t̂ in [0, t_max] of |σ̂_sim - σ̂c|/σ̂0(V̂0), per κ.
    t_at_max : ndarray
        t̂ where that maximum is, per κ.
    seconds : ndarray
        Wall time of each simulation, s.
    curves : tuple of (t_hat, sigma_sim, V_sim) arrays
        The simulated stops in the relaxation scale, per κ (dimensionless).
    relaxation : RelaxationResult
        The quasi-steady relaxation through the fold.
    """

    kappa: np.ndarray
    max_rel_dev: np.ndarray
    t_at_max: np.ndarray
    seconds: np.ndarray
    curves: tuple
    relaxation: sb.RelaxationResult


def kappa_convergence(kappas=(1e-2, 1e-3, 1e-4), params: sb.StrongBondParams = PARAMS,
                      V0_hat: float = V0_HAT, t_max: float = T_MAX,
                      dt: float = sb.dynamics.DEFAULT_DT) -> Convergence:
    """Simulate a stop from steady sliding at *V0_hat* for each κ and compare
    with the quasi-steady relaxation over t̂ in [0, *t_max*] (all dimensionless)."""
    r = sb.relax(V0_hat, params, t_end=t_max)
    devs, where, secs, curves = [], [], [], []
    for kappa in kappas:
        t0 = time.perf_counter()
        sim = sb.simulate([sb.hold(t_max / kappa)], params, kappa=kappa, initial="steady",
                          initial_V_hat=V0_hat, dt=dt)
        secs.append(time.perf_counter() - t0)
        t = np.clip(sim.t_relax, 0.0, t_max)
        d = np.abs(sim.sigma_hat - r.sigma_at(t)) / r.sigma0_hat
        k = int(np.argmax(d))
        devs.append(float(d[k]))
        where.append(float(t[k]))
        curves.append((t, sim.sigma_hat, sim.V_hat))
    return Convergence(np.asarray(kappas, float), np.array(devs), np.array(where),
                       np.array(secs), tuple(curves), r)


def main(argv: list[str]) -> int:
    kappas = tuple(float(a) for a in argv) or (1e-2, 1e-3, 1e-4)
    c = kappa_convergence(kappas)
    (j,) = c.relaxation.jumps
    print(f"u_s = 0.3, V0_hat = 5: fold V_b = {j.V_before:.6f} -> V_c = {j.V_after:.6f} "
          f"at t_hat = {j.t_hat:.6f}")
    print(f"{'kappa':>8}  {'max|dsigma|/sigma0':>18}  {'at t_hat':>9}  {'ratio':>6}  {'s':>6}")
    prev = None
    for k, d, t, s in zip(c.kappa, c.max_rel_dev, c.t_at_max, c.seconds, strict=True):
        ratio = f"{prev / d:6.2f}" if prev else "      "
        print(f"{k:8.0e}  {d:18.4e}  {t:9.4f}  {ratio}  {s:6.1f}")
        prev = d
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
