"""Make the synthetic data files shipped in examples/ (run from anywhere).

    python examples/make_synthetic.py

They are *synthetic*: the strong bond model itself (the paper's Fig 7 set
for gelatin 5% on glass, solved with the exact solver ``softbond.relax``)
plus 1% Gaussian noise with a fixed seed, so a fit should give back the
parameters written in each file's header.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import softbond as sb
from softbond.fitting import model_stress

HERE = Path(__file__).parent
#: the package's copy (softbond.example_path), kept identical (tests/test_examples.py)
PACKAGE_COPY = HERE.parent / "src" / "softbond" / "example_data"
SEED = 2026
PARAMS = sb.preset("gelatin-5pct")
SCALES = {"sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}  # Pa, m/s, Pa/m
V0 = 0.37e-3  # m/s
NOISE = 0.01  # relative standard deviation


def _header(kind: str, extra: str) -> str:
    p = PARAMS
    return (
        f"# SYNTHETIC {kind} data made by examples/make_synthetic.py (softbond {sb.__version__})\n"
        "# NOT a measurement: the strong bond model (quasi-steady, softbond.relax) plus\n"
        f"# {NOISE:.0%} Gaussian noise (seed {SEED}); sigma_err is the noise's standard "
        "deviation.\n"
        f"# generating parameters: u_w = {p.u_w:g}, u_ws = {p.u_ws:g}, t_wsw = {p.t_wsw:g}, "
        f"tau_ws = {p.tau_ws:g}, lambda_ws = {p.lambda_ws:g}, gamma_hat = {p.gamma_hat:g}\n"
        f"# sigma_star = {SCALES['sigma_star']:g} Pa, V_star = {SCALES['V_star']:g} m/s, "
        f"K_b = {SCALES['K_b']:g} Pa/m\n"
        f"{extra}"
    )


def main() -> None:
    rng = np.random.default_rng(SEED)
    values = {**PARAMS.to_dict(), **SCALES}

    t = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])  # s
    s0 = model_stress("relaxation", t, values, V0, engine="exact")
    s = s0 * (1 + NOISE * rng.standard_normal(t.size))
    lines = [_header("relaxation", f"# V0 = {V0 * 1e3:g} mm/s\n") + "t [s], sigma [kPa], "
             "sigma_err [kPa]"]
    lines += [f"{ti:.6g}, {si / 1e3:.6g}, {ei / 1e3:.4g}" for ti, si, ei in
              zip(t, s, NOISE * s0, strict=True)]
    for folder in (HERE, PACKAGE_COPY):
        (folder / "relaxation_synthetic.csv").write_text("\n".join(lines) + "\n")

    v = np.geomspace(1e-6, 3e-3, 40)  # m/s
    f0 = model_stress("steady", v, values)
    f = f0 * (1 + NOISE * rng.standard_normal(v.size))
    lines = [_header("steady friction", "") + "V [mm/s]  sigma [kPa]  sigma_err [kPa]"]
    lines += [f"{vi * 1e3:.6g}  {fi / 1e3:.6g}  {ei / 1e3:.4g}" for vi, fi, ei in
              zip(v, f, NOISE * f0, strict=True)]
    for folder in (HERE, PACKAGE_COPY):
        (folder / "steady_synthetic.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
