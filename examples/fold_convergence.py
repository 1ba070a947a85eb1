"""The full model converges to the jump-continued quasi-steady relaxation.

For the paper's Fig 2 set with u_s = 0.3 (N-shaped steady law, a fold at
V̂_b ≈ 1.03 below V̂0 = 5), the time-dependent model (Eq 3,
:func:`softbond.simulate` with ``method="direct"``, the cohort solver
itself) is started in steady sliding at V̂ = 5 and the puller stopped; in the
relaxation scale t̂ = κ t/τ_w its stress is compared with
:func:`softbond.relax`, which jumps at the fold to V̂_c ≈ 0.13 and goes on.
The largest difference over t̂ ∈ [0, 5], relative to σ̂0(5), falls as κ → 0
(slowest near the fold, about κ^(2/3), faster elsewhere).

Run ``python examples/fold_convergence.py [KAPPA ...]`` for the table; the
computation is :func:`softbond.convergence.full_model_comparison` (Fig 8 of
``softbond figures``).
"""

from __future__ import annotations

import sys
import time

from softbond.convergence import full_model_comparison


def main(argv: list[str]) -> int:
    kappas = tuple(float(a) for a in argv) or (1e-2, 1e-3, 1e-4)
    t0 = time.perf_counter()
    c = full_model_comparison(kappas)
    (j,) = c.relaxation.jumps
    print(f"u_s = 0.3, V0_hat = 5: fold V_b = {j.V_before:.6f} -> V_c = {j.V_after:.6f} "
          f"at t_hat = {j.t_hat:.6f}")
    print(f"{'kappa':>8}  {'max|dsigma|/sigma0':>18}  {'ratio':>6}")
    prev = None
    for k, d in zip(c.kappas, c.max_deviation, strict=True):
        ratio = f"{prev / d:6.2f}" if prev else "      "
        print(f"{k:8.0e}  {d:18.4e}  {ratio}")
        prev = d
    print(f"({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
