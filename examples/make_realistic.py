"""Make the realistic-noise example data files in examples/ (run from anywhere).

    python examples/make_realistic.py

*Synthetic* like make_synthetic.py (the paper's Fig 7 set for gelatin 5% on
glass, softbond preset "gelatin-5pct": σ* = 1.77 kPa, V* = 0.243 mm/s,
K_b = 230 kPa/m; relaxations solved with the exact solver), but with the
noise a force gauge gives: an absolute 3 Pa on every stress (the peak
relaxation stress is 0.1-0.9 kPa), instead of 1% of the stress:

* gelatin_relax_0.08mms.csv, gelatin_relax_0.37mms.csv, gelatin_relax_2.4mms.csv:
  relaxations after stops from V0 = 0.08, 0.37 and 2.4 mm/s, 300 points
  over 0-300 s (log-spaced);
* gelatin_steady.csv: a steady friction curve, 60 velocities 1 µm/s - 3 mm/s;
* gelatin_relax_mixed.csv: the 0.37 mm/s relaxation with a mixed error
  model, σ_err² = (3 Pa)² + (2% σ)² (a gauge's floor plus a calibration
  error proportional to the force).

The README's worked example ("Fitting with realistic noise") fits them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import softbond as sb
from softbond.fitting import model_stress

HERE = Path(__file__).parent
#: the package's copy (softbond.example_path), kept identical (tests/test_examples.py)
PACKAGE_COPY = HERE.parent / "src" / "softbond" / "example_data"
SEED = 2027
PARAMS = sb.preset("gelatin-5pct")
SCALES = {"sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}  # Pa, m/s, Pa/m
NOISE = 3.0  # Pa, absolute
REL = 0.02  # relative part of the mixed error model


def _header(kind: str, noise: str, extra: str = "") -> str:
    p = PARAMS
    return (
        f"# SYNTHETIC {kind} data made by examples/make_realistic.py (softbond {sb.__version__})\n"
        f"# NOT a measurement: the strong bond model plus Gaussian noise, {noise} "
        f"(seed {SEED}); sigma_err is the noise's standard deviation.\n"
        f"# generating parameters: u_w = {p.u_w:g}, u_ws = {p.u_ws:g}, t_wsw = {p.t_wsw:g}, "
        f"tau_ws = {p.tau_ws:g}, lambda_ws = {p.lambda_ws:g}, gamma_hat = {p.gamma_hat:g}\n"
        f"# sigma_star = {SCALES['sigma_star']:g} Pa, V_star = {SCALES['V_star']:g} m/s, "
        f"K_b = {SCALES['K_b']:g} Pa/m\n{extra}"
    )


def _write(name: str, header: str, cols: str, x, s, e) -> None:
    lines = [header + cols]
    lines += [f"{a:.6g}, {b:.6g}, {c:.4g}" for a, b, c in zip(x, s, e, strict=True)]
    for folder in (HERE, PACKAGE_COPY):
        (folder / name).write_text("\n".join(lines) + "\n")


def main() -> None:
    rng = np.random.default_rng(SEED)
    values = {**PARAMS.to_dict(), **SCALES}
    t = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])  # s
    for V0, tag in ((0.08e-3, "0.08"), (0.37e-3, "0.37"), (2.4e-3, "2.4")):
        c = model_stress("relaxation", t, values, V0, engine="exact")
        _write(f"gelatin_relax_{tag}mms.csv",
               _header("relaxation", f"{NOISE:g} Pa absolute", f"# V0 = {tag} mm/s\n"),
               "t [s], sigma [Pa], sigma_err [Pa]", t, c + NOISE * rng.standard_normal(t.size),
               np.full(t.size, NOISE))
    v = np.geomspace(1e-6, 3e-3, 60)  # m/s
    c = model_stress("steady", v, values)
    _write("gelatin_steady.csv", _header("steady friction", f"{NOISE:g} Pa absolute"),
           "V [m/s], sigma [Pa], sigma_err [Pa]", v, c + NOISE * rng.standard_normal(v.size),
           np.full(v.size, NOISE))
    c = model_stress("relaxation", t, values, 0.37e-3, engine="exact")
    e = np.sqrt(NOISE ** 2 + (REL * c) ** 2)
    _write("gelatin_relax_mixed.csv",
           _header("relaxation", f"sigma_err^2 = ({NOISE:g} Pa)^2 + ({REL:.0%} sigma)^2",
                   "# V0 = 0.37 mm/s\n"),
           "t [s], sigma [Pa], sigma_err [Pa]", t, c + e * rng.standard_normal(t.size), e)


if __name__ == "__main__":
    main()
