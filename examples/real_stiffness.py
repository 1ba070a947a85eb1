"""The full time-dependent model at the gelatin's real block stiffness.

Gelatin 5% on glass (the paper's Fig 7 set, ``softbond.preset("gelatin-5pct")``):
κ = τ_w/t* ≈ 1 µs / 31.7 s ≈ 3.2e-8. The direct cohort solver would need
about 1/κ time steps per relaxation time; ``simulate`` (method "auto", the
hybrid) follows the bond population only where it is out of quasi-steady
state and reports the error of everything else (``error_sigma_hat``).

Run: ``python examples/real_stiffness.py`` (about 10-30 s).
"""

from __future__ import annotations

import time

import numpy as np

import softbond as sb

P = sb.preset("gelatin-5pct")
KAPPA = 3.2e-8
V0 = 0.37e-3 / 2.43e-4          # V0 = 0.37 mm/s over V* = 2.43e-4 m/s
S0 = float(sb.steady_stress(V0, P))


def stop_and_relax() -> None:
    t0 = time.perf_counter()
    r = sb.simulate([sb.hold(50.0 / KAPPA)], P, kappa=KAPPA, initial="steady",
                    initial_V_hat=V0)
    wall = time.perf_counter() - t0
    q = sb.relax(V0, P, times=r.t_relax)      # the quasi-steady relaxation (Eqs 43-45)
    print(f"stop-and-relax at kappa = {KAPPA:g}: {wall:.1f} s, {r.stats['steps']} cohort "
          f"steps, method {r.method}")
    print(f"  largest error estimate {r.stats['error_estimate_max'] / S0:.1e} of sigma0; "
          f"largest difference from softbond.relax "
          f"{np.max(np.abs(r.sigma_hat - q.sigma_hat)) / S0:.1e} of sigma0")
    # between the rows (here up to 0.8 t* apart) Simulation.evaluate (sigma_at, V_at)
    # gives the solution itself (np.interp on the rows would be off by ~2e-3 sigma0)
    print("   t/t*   sigma/sigma0    V/V*      N_s/N0   softbond.relax")
    for tr in (0.0, 0.1, 1.0, 5.0, 20.0, 50.0):
        at = r.evaluate(tr / KAPPA)
        print(f"  {tr:6.2f}  {at['sigma_hat'] / S0:12.6g}  {at['V_hat']:10.3e}  "
              f"{at['strong_bonds']:8.5f}  {sb.relax(V0, P, times=[tr]).sigma_hat[0] / S0:12.6g}")


def hold_slide() -> None:
    holds_relax = np.array([0.01, 0.1, 1.0, 10.0, 100.0])   # hold times in t*
    t0 = time.perf_counter()
    s = sb.slide_hold_slide(V0, holds_relax / KAPPA, P, kappa=KAPPA)
    wall = time.perf_counter() - t0
    print(f"\nslide-hold-slide at kappa = {KAPPA:g}, V = {V0:.3f}: {wall:.1f} s")
    print("  hold t/t*   sigma at hold end   peak - sigma0(V)   static peak?")
    for i, th in enumerate(holds_relax):
        print(f"  {th:8.2f}   {s.hold_end_sigma_hat[i] / S0:12.6f}      "
              f"{s.peak_minus_steady[i] / S0:+.2e}         {bool(s.interior_peak[i])}")
    print(f"  (at this stiffness the re-loading takes sigma0/(kappa V) = "
          f"{S0 / (KAPPA * V0):.1e} tau_w, so the\n"
          "   bonds stay in steady state: no static-friction peak above sigma0(V))")


if __name__ == "__main__":
    stop_and_relax()
    hold_slide()
