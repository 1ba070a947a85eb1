"""``softbond fit`` through the installed console script."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clitools import run_cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "relaxation_synthetic.csv"
STEADY = Path(__file__).resolve().parents[1] / "examples" / "steady_synthetic.txt"
# the generating values written in the example's header (examples/make_synthetic.py)
TRUTH = {"sigma_star": 1770.0, "V_star": 2.43e-4, "t_wsw": 2.85}


@pytest.mark.slow
def test_fit_example_writes_report_json_and_plot(tmp_path):
    out, png = tmp_path / "fit.json", tmp_path / "fit.png"
    r = run_cli("fit", EXAMPLE, "--preset", "gelatin-5pct", "--free", "sigma_star,V_star,t_wsw",
                "--fix", "K_b=230 kPa/m", "--init", "V_star=3e-4", "--init", "t_wsw=2",
                "--bounds", "t_wsw=0.5:10", "--out", out, "--plot", png, "--log-time",
                "--quiet")  # (a fit past 2 s shows a progress bar otherwise)
    assert r.returncode == 0, r.stderr
    assert "[[Fit Statistics]]" in r.stdout and "[[Variables]]" in r.stdout
    assert r.stderr == ""
    d = json.loads(out.read_text())
    params = d["parameters"]
    assert {"u_w", "u_ws", "t_wsw", "tau_ws", "lambda_ws", "gamma_hat", "sigma_star",
            "V_star", "K_b", "t_star"} <= set(params)
    assert params["K_b"] == {"value": 230e3, "role": "fixed", "unit": "Pa/m",
                              "source": "flag --fix"}
    for n, true in TRUTH.items():
        p = params[n]
        assert p["role"] == "free" and p["identifiable"]
        assert abs(p["value"] - true) < 3 * p["stderr"]
    ds = d["datasets"][0]
    assert len(ds["x"]) == len(ds["model"]) == 300 and ds["V0"] == pytest.approx(3.7e-4)
    assert png.stat().st_size > 10_000


@pytest.mark.slow
def test_joint_fit_with_kind_prefix(tmp_path):
    r = run_cli("fit", EXAMPLE, f"steady:{STEADY}", "--preset", "gelatin-5pct",
                "--free", "sigma_star,V_star,t_wsw", "--fix", "K_b=230e3",
                "--init", "V_star=2.6e-4", "--starts", "2")
    assert r.returncode == 0, r.stderr
    assert "1 relaxation curve(s), 1 steady friction curve(s)" in r.stdout


@pytest.mark.slow
def test_mcmc_with_corner_plot(tmp_path):
    pytest.importorskip("emcee")
    pytest.importorskip("corner")
    corner_png = tmp_path / "corner.png"
    r = run_cli("fit", STEADY, "--kind", "steady", "--preset", "gelatin-5pct",
                "--free", "sigma_star,u_ws", "--fix", "V_star=2.43e-4", "--mcmc",
                "--steps", "60", "--walkers", "16", "--corner", corner_png, "--starts", "1")
    assert r.returncode == 0, r.stderr
    assert "[[Posterior]]" in r.stdout and "chain too short" in r.stdout
    assert "60/60" in r.stderr  # tqdm progress bar, on stderr only
    assert corner_png.stat().st_size > 10_000


HEADER = "# V0 = 0.37 mm/s\nt [s], sigma [kPa]\n"
GOOD = "".join(f"{t:g}, {s:.4g}\n" for t, s in zip(np.linspace(0, 50, 10),
                                                    np.linspace(0.43, 0.01, 10), strict=True))

MALFORMED = {
    "non-numeric": (HEADER + "0, 0.43\n1, x1\n" + "2, 0.4\n", ":4: 'x1' in column 'sigma' is "
                                                              "not a number"),
    "nan": (HEADER + "0, 0.43\n1, NaN\n2, 0.4\n", ":4: 'NaN' in column 'sigma': values must be "
                                                  "finite"),
    "wrong-field-count": (HEADER + "0, 0.43\n1, 0.42, 9\n", ":4: expected 2 values (t, sigma), "
                                                            "found 3"),
    "time-not-increasing": (HEADER + "0, 0.43\n5, 0.42\n3, 0.41\n",
                            ":5: time 3.0 is not greater than 5.0 on line 4"),
    "unknown-unit": ("t [s], sigma [kPaa]\n0, 1\n1, 0.9\n", ":1: unknown unit 'kPaa'"),
    "wrong-dimension": ("t [s], sigma [mm/s]\n0, 1\n1, 0.9\n", "which is not a stress"),
    "too-few-points": (HEADER + "0, 0.43\n1, 0.42\n", "2 data point(s) but 3 free parameter(s)"),
    "no-V0": ("t [s], sigma [kPa]\n" + GOOD, "relaxation data need V0"),
    "empty": ("", "no header and no data"),
}


@pytest.mark.parametrize("case", list(MALFORMED))
@pytest.mark.slow
def test_malformed_data_exit_2_with_message_and_no_output(tmp_path, case):
    text, message = MALFORMED[case]
    data = tmp_path / f"{case}.csv"
    data.write_text(text)
    out, png = tmp_path / "fit.json", tmp_path / "fit.png"
    r = run_cli("fit", data, "--free", "sigma_star,V_star,t_wsw", "--fix", "K_b=230e3",
                "--init", "V_star=2.43e-4", "--out", out, "--plot", png)
    assert r.returncode == 2
    assert f"softbond: error: {data}" in r.stderr
    assert message in r.stderr
    assert "Traceback" not in r.stderr
    assert r.stdout == ""
    assert not out.exists() and not png.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [data.name]


@pytest.mark.parametrize("args, message", [
    (["--free", "u_zz"], "unknown parameter(s) u_zz"),
    (["--free", "u_ws", "--bounds", "u_ws=3"], "expected u_ws=LO:HI"),
    (["--free", "u_ws", "--fix", "u_ws=2"], "u_ws also named in --free"),
    (["--free", "u_ws", "--init", "t_wsw=2"], "not named in --free"),
    (["--free", "u_ws", "--fix", "K_b=230 kPa"], "K_b"),
])
@pytest.mark.slow
def test_bad_arguments_exit_2(tmp_path, args, message):
    r = run_cli("fit", EXAMPLE, "--fix", "V_star=2.43e-4", *args)
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_scales_and_V0_from_a_parameter_file(tmp_path):
    # the file has no '# V0' comment: V0 and the scales come from examples/gelatin.toml
    lines = [ln for ln in EXAMPLE.read_text().splitlines() if not ln.startswith("# V0")]
    data = tmp_path / "no_v0.csv"
    data.write_text("\n".join(lines) + "\n")
    out = tmp_path / "fit.json"
    toml = EXAMPLE.parent / "gelatin.toml"
    r = run_cli("fit", data, "--params", toml, "--free", "sigma_star,V_star,t_wsw",
                "--init", "V_star=3e-4", "--init", "t_wsw=2", "--out", out, "--starts", "2")
    assert r.returncode == 0, r.stderr
    # ... and the fit says so (it used to take V0 silently)
    assert "softbond: warning: " in r.stderr and "no V0 in the data; using V0 = 0.00037 m/s" \
        in r.stderr and "--params" in r.stderr
    d = json.loads(out.read_text())
    assert d["datasets"][0]["V0"] == pytest.approx(3.7e-4, rel=1e-3, abs=0)
    assert d["parameters"]["K_b"]["role"] == "fixed"
    for n, true in TRUTH.items():
        p = d["parameters"][n]
        assert abs(p["value"] - true) < 3 * p["stderr"]


@pytest.mark.slow
def test_profiles_plot_and_intervals_in_json(tmp_path):
    png, out = tmp_path / "profiles.png", tmp_path / "fit.json"
    r = run_cli("fit", EXAMPLE, "--preset", "gelatin-5pct", "--free", "sigma_star,t_wsw",
                "--fix", "K_b=230 kPa/m", "--starts", "1", "--profiles", png, "--out", out)
    assert r.returncode == 0, r.stderr
    assert png.stat().st_size > 0 and "[[Confidence Intervals]]" in r.stdout
    d = json.loads(out.read_text())
    prof = {p["name"]: p for p in d["profiles"]}
    lo, hi = prof["t_wsw"]["intervals"]["1sigma"]
    lo2, hi2 = prof["t_wsw"]["intervals"]["2sigma"]
    assert lo2 < lo < d["parameters"]["t_wsw"]["value"] < hi < hi2
    r = run_cli("fit", EXAMPLE, "--free", "sigma_star", "--fix", "V_star=2.43e-4",
                "--fix", "K_b=230e3", "--profiles", png, "--no-profile")
    assert r.returncode == 2 and "--profiles" in r.stderr
