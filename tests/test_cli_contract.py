"""Issue 13's contract from the command line to the last computation: each
input runs or is refused (exit 2, ``softbond: error: ...``), outputs never
replace inputs, long work and inaccurate solver settings are refused before
they start. One regression test per example class of the issue (each failed
on main 9a714d9 unless its comment says otherwise)."""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

import softbond as sb
from softbond._io import check_outputs_distinct
from softbond.cli import main
from softbond.errors import DataFileError, ParameterError
from softbond.inputs.data import read_relaxation

from clitools import run_cli

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(capsys, *argv):
    try:
        status = main(list(map(str, argv)))
    except SystemExit as exc:  # the argument parser's refusal
        status = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return status, out, err


def _refused(capsys, *argv) -> str:
    status, _out, err = _run(capsys, *argv)
    assert status == 2, err
    line = next(s for s in err.splitlines() if s.startswith("softbond")
                and ": error: " in s)
    return line


def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


# -- tracebacks from input that passed the readers -------------------------------------
def test_relax_with_an_underflowing_grid_runs(capsys):
    # was: ValueError from np.geomspace (1e-5 t_end = 0)
    status, out, _ = _run(capsys, "relax", "--v0", "5", "--t-end", "1e-320", "--n", "50")
    assert status == 0
    rows = np.array([[float(x) for x in line.split(",")] for line in out.splitlines()[1:]])
    assert rows.shape[0] == 50
    t, sigma = rows[:, 0], rows[:, 1]
    assert t[0] == 0 and np.all(np.diff(t) >= 0) and t[-1] == pytest.approx(1e-320, rel=1e-3)
    # no time to relax: the stress is still the steady stress at V0 (closed form)
    assert np.allclose(sigma, sb.steady_stress(5.0), rtol=1e-12, atol=0)


@pytest.mark.parametrize("argv, needle", [
    (["relax", "--v0", "5", "--n", "9" * 400], "--n: must be <= 1e+15"),
    (["steady", "--v-range", "0.1", "1", "9" * 400], "an integer of 400 digits"),
    (["relax", "--v0", "5", "--n", "100000000"], "n (number of output points)"),
    (["relax", "--v0", "5", "--n", "9" * 5000], "--n: not an integer"),
])
def test_huge_counts_are_refused(capsys, argv, needle):
    # was: OverflowError (float of a 400-digit int), ValueError from np.logspace
    assert needle in _refused(capsys, *argv)


def _protocol(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


def test_a_slide_at_1e300_is_refused_by_its_cost_estimate(capsys, tmp_path):
    # was: ValueError "Maximum allowed dimension exceeded" deep in the integrator
    p = _protocol(tmp_path, 'kappa = 0.01\n[[segment]]\nkind = "slide"\nV_hat = 1e300\n'
                            'duration = 1.0\n')
    line = _refused(capsys, "simulate", p, "--quiet")
    assert "would take about" in line and "--max-hours" in line


def test_a_kappa_1e_12_protocol_is_refused_by_its_cost_estimate(capsys, tmp_path):
    # was: accepted without a word (a relaxation time of 1e12 tau_w)
    p = _protocol(tmp_path, 'kappa = 1e-12\n[[segment]]\nkind = "slide"\nV_hat = 1\n'
                            'duration_relax = 1.0\n')
    line = _refused(capsys, "simulate", p, "--quiet")
    # 1e12 tau_w at 1/(0.6 dt) = 167 cells per tau_w, 1 µs each: ~5 years
    assert "years" in line and "--max-hours 46297" in line


def test_the_cost_limit_is_an_option(capsys, tmp_path):
    p = _protocol(tmp_path, 'kappa = 0.1\n[[segment]]\nkind = "slide"\nV_hat = 1\n'
                            'duration = 10.0\n')
    # 10 tau_w / (0.6 * 0.01) = 1667 cells: ~1.7 ms estimated
    assert "--max-hours 1" in _refused(capsys, "simulate", p, "--quiet", "--max-hours", "1e-9")
    status, out, _ = _run(capsys, "simulate", p, "--quiet", "--max-hours", "1e-2")
    assert status == 0 and out.startswith("t_hat,")


def test_hold_times_from_1e_300_to_1e12(capsys, tmp_path):
    # was: "no protocol leg 0; there are 2" (the 1e-300 hold takes no step), and a
    # 1e12 tau_w hold was accepted without a word about its cost
    p = _protocol(tmp_path, 'kappa = 0.01\n[slide_hold_slide]\nV_hat = 1.0\n'
                            'hold_times = [1e-300, 1e12]\n')
    assert "would take about" in _refused(capsys, "simulate", p, "--quiet")
    s = sb.slide_hold_slide(1.0, [1e-300, 1.0], kappa=0.01, reslide_duration=30.0)
    # a hold of 1e-300 is no hold: it ends at the steady stress (closed form)
    assert s.hold_end_sigma_hat[0] == pytest.approx(sb.steady_stress(1.0), rel=1e-4)
    assert abs(s.peak_minus_steady[0]) < 1e-4 * s.steady_sigma_hat
    with pytest.raises(ParameterError, match=r"no protocol leg 5; there are 2 \(0 to 1\)"):
        s_runs = sb.simulate([sb.hold(1.0), sb.slide(1.0, 1.0)], kappa=0.1)
        s_runs.segment_slice(5)


# -- silent wrong answers ----------------------------------------------------------------
def test_a_file_of_negative_stresses_is_refused(tmp_path):
    # was: fitted "successfully"
    f = tmp_path / "neg.csv"
    f.write_text("# V0 = 0.37 mm/s\nt [s], sigma [kPa]\n0, -1.5\n1, -1.2\n2, -1.0\n")
    with pytest.raises(DataFileError, match="sign convention"):
        read_relaxation(f)


def test_a_few_negative_stresses_near_zero_are_warned_about(tmp_path):
    f = tmp_path / "noisy.csv"
    f.write_text("t [s], sigma [kPa]\n0, 1.5\n1, 0.2\n2, -0.01\n")
    with pytest.warns(sb.SoftbondWarning, match="1 of 3 stresses are negative"):
        d = read_relaxation(f)
    assert d.sigma[2] == -10.0


def test_two_v0_lines_are_ambiguous(tmp_path):
    # was: the last one won silently
    f = tmp_path / "two.csv"
    f.write_text("# V0 = 0.37 mm/s\n# V0 = 1 mm/s\nt [s], sigma [kPa]\n0, 1.5\n1, 1.2\n")
    with pytest.raises(DataFileError, match=r"two.csv:2: a second '# V0' line .* line 1"):
        read_relaxation(f)


def test_uncertainties_of_1e_200_are_refused(capsys, tmp_path):
    # (refused on main 9a714d9 already, by fit's scale check; kept as the class's test)
    f = tmp_path / "err.csv"
    f.write_text("# V0 = 0.37 mm/s\nt [s], sigma [kPa], sigma_err [kPa]\n0, 1.5, 1e-200\n"
                 "1, 1.2, 1e-200\n2, 1.0, 1e-200\n5, 0.8, 1e-200\n")
    line = _refused(capsys, "fit", f, "--free", "u_ws", "--preset", "gelatin-5pct")
    assert "uncertainty" in line


@pytest.mark.parametrize("solver, needle", [
    ("dt = 1e6", "dt = 1e+06 is beyond the solver's range"),
    ("dt = 1.3407807929942597e+152", "beyond the solver's range"),  # (dt/0.01)**2 overflowed
    ("min_step = 100", "min_step = 100 is more than 100 dt"),
    ("prune_tol = 1e-3", "prune_tol = 0.001 drops cohorts"),
])
def test_solver_settings_that_cannot_give_the_accuracy_are_refused(capsys, tmp_path, solver,
                                                                   needle):
    # was: results 1-90 % off without a word
    text = (EXAMPLES / "stop-and-relax.toml").read_text()
    p = _protocol(tmp_path, f"{text}\n[solver]\n{solver}\n")
    assert needle in _refused(capsys, "simulate", p, "--quiet")


def test_coarse_solver_settings_warn_with_their_cost(capsys):
    with pytest.warns(sb.SoftbondWarning, match=r"dt = 0.5 is coarse: .* relative"):
        sb.simulate([sb.slide(1.0, 1.0)], kappa=0.1, dt=0.5)
    with pytest.warns(sb.SoftbondWarning, match=r"min_step = 0.1 is above dt"):
        sb.simulate([sb.slide(1.0, 1.0)], kappa=0.1, min_step=0.1)


def test_the_accuracy_thresholds_match_measured_errors():
    # the coarse-dt warning says ~2e-5 (dt/0.01)^2: check it at dt = 0.1 against a
    # fine run (dt = 0.0025), for a slide then a hold
    p = sb.StrongBondParams()
    legs = [sb.slide(1.0, 30.0), sb.hold(30.0)]
    ref = sb.simulate(legs, p, kappa=0.1, dt=0.0025)
    s = sb.simulate(legs, p, kappa=0.1, dt=0.1)
    err = np.max(np.abs(np.interp(ref.t_hat, s.t_hat, s.sigma_hat) - ref.sigma_hat))
    assert 0.2 < err / np.max(ref.sigma_hat) / 2e-3 < 5


# -- inputs destroyed ------------------------------------------------------------------
@pytest.fixture
def work(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data.csv").write_bytes((EXAMPLES / "relaxation_synthetic.csv").read_bytes())
    (tmp_path / "p.toml").write_bytes((EXAMPLES / "stop-and-relax.toml").read_bytes())
    (tmp_path / "params.toml").write_bytes((EXAMPLES / "gelatin.toml").read_bytes())
    os.symlink("data.csv", tmp_path / "sym.csv")
    os.link(tmp_path / "data.csv", tmp_path / "hard.csv")
    os.symlink("p.toml", tmp_path / "sym.toml")
    return tmp_path


@pytest.mark.parametrize("argv, needle", [
    (["fit", "data.csv", "--free", "u_ws", "--out", "data.csv"], "--out 'data.csv' is the input"),
    (["fit", "data.csv", "--free", "u_ws", "--out", "sym.csv"], "--out 'sym.csv' is the input"),
    (["fit", "data.csv", "--free", "u_ws", "--out", "hard.csv"], "--out 'hard.csv' is the input"),
    (["fit", "relaxation:data.csv", "--free", "u_ws", "--plot", "f.png", "--corner", "./f.png",
      "--mcmc"], "--corner './f.png' is also the output --plot"),
    (["simulate", "p.toml", "--out", "p.toml"], "--out 'p.toml' is the input PROTOCOL.toml"),
    (["simulate", "sym.toml", "--plot", "p.toml"], "the input PROTOCOL.toml"),
    (["simulate", "p.toml", "--snapshot-times", "1", "--snapshots", "s.csv", "--out", "s.csv"],
     "also the output"),
    (["steady", "--v", "1", "--out", "x.png", "--plot", "x.png"], "--plot 'x.png' is also"),
    (["relax", "--v0", "1", "--params", "params.toml", "--out", "params.toml"],
     "is the input --params"),
    (["steady", "--v", "1", "--params", "params.toml", "--plot", "params.toml"],
     "is the input --params"),
])
def test_an_output_never_replaces_an_input_or_another_output(capsys, work, argv, needle):
    before = _files(work)
    assert needle in _refused(capsys, *argv)
    assert _files(work) == before  # refused before any work: nothing written, nothing lost


def test_input_as_output_through_the_console_script(work):
    before = _files(work)
    r = run_cli("simulate", "p.toml", "--out", "sym.toml", cwd=work, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "softbond: error: --out 'sym.toml' is the input PROTOCOL.toml" in r.stderr
    assert _files(work) == before


def test_check_outputs_distinct(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.write_text("x")
    check_outputs_distinct([("--out", b), ("--plot", None)], [("IN", a)])
    check_outputs_distinct([("--out", "/dev/null"), ("--plot", "/dev/null")])
    (tmp_path / "d").mkdir()
    os.symlink(tmp_path / "d", tmp_path / "e")  # a linked directory
    with pytest.raises(ParameterError, match="is also the output --out"):
        check_outputs_distinct([("--out", tmp_path / "d" / "o"), ("--plot", tmp_path / "e/o")])
    with pytest.raises(ParameterError, match="is the input IN"):
        check_outputs_distinct([("--out", str(a))], [("IN", tmp_path / "." / "a")])


def test_library_api_examples_of_the_issue():
    r = sb.relax(5.0, t_end=5.0, n=20)
    for call, name in [(lambda: r.time_to_fraction("abc"), "fraction"),
                       (lambda: r.sigma_at(3 + 0j), "t_hat"),
                       (lambda: sb.steady_state([1.0]).age_density(None), "a_hat")]:
        with pytest.raises(ParameterError, match=name):
            call()
    assert math.isfinite(r.time_to_fraction(np.float32(0.5)))


@pytest.mark.slow
def test_validity_of_a_stick_slip_run_has_no_overflow(capsys, tmp_path):
    # found by fuzz_cli: 'simulate load-from-rest.toml --validity' warned "overflow
    # encountered in exp" (the weak-bond hazard at large V_hat * age)
    from softbond.steady import survival_log

    p = sb.StrongBondParams(gamma_hat=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        ln_s = survival_log(np.array([8.0, 8.0]), np.array([1e3, 1e6]), p)
        status, out, err = _run(capsys, "simulate", EXAMPLES / "load-from-rest.toml", "--quiet",
                                "--validity")
    assert np.all(np.exp(ln_s) == 0.0)  # no bond lives 1e3 tau_w at V_hat = 8
    assert status == 0 and "Warning" not in err
    ratio = np.array([float(r.split(",")[-1]) for r in out.splitlines()[1:]])
    assert np.all(np.isfinite(ratio)) and np.all(ratio >= 0)


def test_a_snapshot_just_after_the_start_is_taken_there():
    # found by fuzz_cli: --snapshot-times 4.3943e-55 made a step of 4e-55 whose velocity
    # estimate D/h was rounding: ValueError "Maximum allowed dimension exceeded"
    p = sb.experiment("gelatin-5pct").params.replace(gamma_hat=0.0)
    legs = [sb.slide(2.0, 10.0), sb.hold(500.0)]
    kw = dict(kappa=0.001, initial="steady", initial_V_hat=5.0, dt=0.5, max_steps=1000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sb.SoftbondWarning)  # dt = 0.5 is coarse
        sim = sb.simulate(legs, p, snapshot_times=[4.3943e-55], **kw)
        start = sb.simulate(legs, p, snapshot_times=[0.0], **kw)
    # taken at the start: the initial steady population, as a snapshot at 0 gives it
    assert len(sim.snapshots) == 1
    assert np.array_equal(sim.snapshots[0].bonds, start.snapshots[0].bonds)
    assert np.array_equal(sim.sigma_hat, start.sigma_hat)


def test_a_fixed_scale_whose_derived_scale_underflows_is_refused(capsys, tmp_path):
    # found by fuzz_cli: --fix K_b=5e-324 gave ZeroDivisionError in t* = sigma*/(K_b V*)
    f = tmp_path / "d.csv"
    f.write_text("# V0 = 0.37 mm/s\nt [ms], sigma [kPa]\n0, 1.5\n250, 1.25\n")
    line = _refused(capsys, "fit", f, "--free", "u_ws", "--fix", "K_b=5e-324", "--starts", "1",
                    "--preset", "gelatin-5pct")
    assert "t_star = sigma*/(K_b V*)" in line and "not a positive finite double" in line


def test_a_subnormal_velocity_with_the_quadrature_method_is_refused(capsys):
    # found by fuzz_cli (seed 14): ZeroDivisionError in the quadrature's breakpoints,
    # V_hat/lambda_ws = 5e-324/3 rounds to 0
    line = _refused(capsys, "steady", "--v", "5e-324", "--method", "quadrature")
    assert "V_hat = 4.94066e-324 is too small for method='quadrature'" in line
    with pytest.raises(ParameterError, match="method='closed' covers it"):
        sb.steady_state(1e-308, method="quadrature")
    # just inside the range the two routes agree (closed form: independent of quad)
    v = 1e-307 * sb.StrongBondParams().lambda_ws
    assert sb.steady_stress(v, method="quadrature") == pytest.approx(sb.steady_stress(v),
                                                                      rel=1e-9)


def test_a_run_its_estimate_misjudges_is_held_to_the_limit(capsys, tmp_path):
    # found by fuzz_cli (seed 13): gamma_hat = 0 from rest, estimated 0.1 s, ran 11 s of
    # CPU past --max-hours 2e-4 (0.72 s); now stopped at the limit, nothing written
    p = _protocol(tmp_path, 'kappa = 0.01\npreset = "base"\nbonds = {gamma_hat = 0.0}\n'
                  'initial = {state = "rest"}\n'
                  'segment = [{kind = "slide", V_hat = 8.0, duration = 40.0}]\n')
    out = tmp_path / "out.csv"
    line = _refused(capsys, "simulate", p, "--quiet", "--max-hours", "5e-5", "--dt", "0.005",
                    "--out", out)
    assert "past the limit of 0.18 s (its estimate was 0.11 s)" in line
    assert "--max-hours 0.0005" in line
    assert not out.exists()


def test_relax_to_the_largest_double_runs_without_overflow(capsys):
    # found by fuzz_cli (seed 14): numpy's overflow warning in np.geomspace(1.8e303, 1.8e308)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status, out, _ = _run(capsys, "relax", "--t-end", "1.7976931348623157e308", "--n", "60")
    assert status == 0
    t = np.array([float(line.split(",")[0]) for line in out.splitlines()[1:]])
    assert t.size == 60 and t[-1] == 1.7976931348623157e308 and np.all(np.diff(t) > 0)
    # the grid starts 5 decades below the initial drop (issue 27 item 9), not below t_end
    assert 0 < t[1] < 1.0


def test_a_relaxation_plot_of_two_points_warns_nothing(capsys, tmp_path):
    # found by fuzz_cli (seed 13): one positive time on the log panel, matplotlib's
    # "identical low and high xlims" UserWarning
    plot = tmp_path / "plot.png"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status, _out, err = _run(capsys, "relax", "--t-end", "0.01", "--n", "2", "--plot", plot)
    assert status == 0, err
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_velocity_range_to_the_largest_double_runs_without_overflow(capsys):
    # found by fuzz_cli (seed 14): numpy's overflow warning in np.logspace
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status, out, _ = _run(capsys, "steady", "--v-range", "1e-320", "1.7976931348623157e308",
                              "80")
    assert status == 0
    v = np.array([float(line.split(",")[0]) for line in out.splitlines()[1:]])
    assert v.size == 80 and v[0] == 1e-320 and v[-1] == 1.7976931348623157e308
    assert np.all(np.diff(v) > 0)
    # evenly spaced in ln V (the interior, away from the subnormal end)
    assert np.allclose(np.diff(np.log(v[5:])), (np.log(v[-1]) - np.log(v[5])) / 74, rtol=1e-9)


@pytest.mark.parametrize("argv", [
    ["relax", "--t-end", "1e308", "--n", "60"],
    ["steady", "--v", "1.7976931348623157e308"],
    ["steady", "--v-range", "1e-250", "1e250", "50"],
    # in physical units the scaling itself overflowed (numpy's overflow warning in
    # plot_steady; found by fuzz_cli seed 21), and so would relax's t·t*
    ["steady", "--v", "1.7976931348623157e308", "162.639", "--preset", "gelatin-5pct"],
    ["relax", "--t-end", "1e308", "--preset", "gelatin-5pct"],
])
def test_values_beyond_what_a_plot_can_hold_are_refused(capsys, tmp_path, argv):
    # found by fuzz_cli (seed 14): matplotlib's overflow warnings, and an OverflowError
    # traceback from its log locator, for axes near the largest double
    out, plot = tmp_path / "out.csv", tmp_path / "plot.pdf"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        line = _refused(capsys, *argv, "--plot", plot, "--out", out)
    assert ("cannot be drawn" in line or "beyond the largest double" in line) and "--out" in line
    assert not out.exists() and not plot.exists()


#: found by fuzz_cli (seed 14): steady friction data the model cannot follow; u_ws's
#: log-coordinate factor D = e^theta made the covariance D D^T overflow (numpy's warning)
_UNFITTABLE_STEADY = """time [nm/s]  time [hPa]
499.268  175119
147.981  1.05
927.762  398577
798.263  203469
0.577216  571687
1.5  1e+06
301.08  38306
805.055  682378
407.418  479513
800  581876
851.677  585210
641.257  409837
2.00001  574989
337.388  785995
896.859  325018
161.599  469176
432.2  0.99999
347.751  315755
436.307  205162
624.194  417790
485.996  10056.4
0.42261  830721
32.463  1e+06
833.564  900713
489.415  505119
"""


def test_an_error_beyond_the_largest_double_is_flagged_not_an_overflow(capsys, tmp_path):
    f = tmp_path / "data.csv"
    f.write_text(_UNFITTABLE_STEADY)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        status, out, err = _run(capsys, "fit", f, "--kind", "steady", "--free", "u_ws",
                                "--starts", "1", "--preset", "gelatin-5pct")
    assert status == 0, err
    assert "not identifiable: u_ws" in out


@pytest.mark.parametrize("where, text", [
    ("protocol", 'kappa = 1e+308\n[[segment]]\nkind = "slide"\nV_hat = 8.0\nduration = 40.0\n'),
    ("protocol", 'kappa = 2e6\nslide_hold_slide = {V_hat = 1.0, hold_times = [1, 10]}\n'),
])
def test_a_kappa_beyond_a_rigid_block_is_refused(capsys, tmp_path, where, text):
    # found by fuzz_cli (seed 14): kappa = 1e308 overflowed kappa * t_hat (numpy's warning)
    line = _refused(capsys, "simulate", _protocol(tmp_path, text), "--quiet")
    assert "kappa: must be > 0 and <= 1e+06" in line
    with pytest.raises(ParameterError, match=r"kappa .* must be finite and <= 1e"):
        sb.simulate([sb.hold(1.0)], kappa=1e308)
    with pytest.raises(ParameterError, match="kappa"):
        sb.slide_hold_slide(1.0, [1.0], kappa=1.5e6)
    # the largest allowed is a rigid block: the stress follows the puller at once
    sim = sb.simulate([sb.slide(1.0, 5.0)], kappa=1e6, initial="steady", initial_V_hat=1.0)
    assert np.allclose(sim.sigma_hat, sb.steady_stress(1.0), rtol=1e-4)


def test_quadrature_that_misses_its_tolerance_says_so_once(recwarn):
    # found by fuzz_cli (seed 13): scipy's IntegrationWarning (a foreign warning) at
    # u_w = 1.8e308; now one SoftbondWarning naming the velocities
    p = sb.StrongBondParams(u_w=1.7976931348623157e308)
    v = np.geomspace(1e-4, 1.0, 5)
    s = sb.steady_stress(v, p, method="quadrature")
    ours = [w for w in recwarn if issubclass(w.category, sb.SoftbondWarning)]
    assert len(recwarn) == len(ours) == 1
    assert "did not reach its tolerance at 5 velocities" in str(ours[0].message)
    assert np.all(np.isfinite(s))


def test_bonds_that_never_rupture_are_refused_without_a_nan(capsys):
    # found by fuzz_cli (seed 15): u_w = V_hat = 5e-324 made 1 + I_w + I_s overflow, and
    # the bond fractions inf/inf (numpy's invalid-value warning)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        line = _refused(capsys, "steady", "--v", "5e-324", "--u-w", "5e-324")
        assert "such bonds almost never rupture" in line
        # just inside: bonds that rupture very rarely are all bound (N -> 1, the limit)
        st = sb.steady_state(1e-300, sb.StrongBondParams(u_w=1e-300))
    assert float(st.bonds) == pytest.approx(1.0, abs=1e-12)


def test_an_infinite_initial_value_of_a_free_parameter_is_refused(capsys, tmp_path,
                                                                   monkeypatch):
    # found by fuzz_cli (seed 19): --init u_ws=inf reached scipy's least_squares, whose
    # SVD of the non-finite Jacobian raised ValueError (a traceback)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.csv").write_text("# V0 = 0.37 mm/s\nt [ms], sigma [kPa], sigma_err [kPa]\n"
                                    "0, 1.5, 0.01\n250, 1.25, 0.02\n")
    line = _refused(capsys, "fit", "d.csv", "--free", "u_ws", "--fix", "t_wsw=inf", "--init",
                    "u_ws=inf", "--starts", "1", "--preset", "gelatin-5pct")
    assert "initial u_ws" in line and "must be finite" in line


@pytest.mark.parametrize("toml, words", [
    # found by fuzz_cli (seed 20): numpy's overflow warning in the survival (γ̂V̂ = inf),
    # now the refusal it leads to
    ('kappa = 0.001\npreset = "gelatin-5pct"\nbonds = {gamma_hat = 1e+308}\n'
     'initial = {state = "steady", V_hat = 5.0}\nsolver = {dt = 0.02, max_steps = 1000}\n'
     'segment = [{kind = "slide", V_hat = 2.0, duration = 10.0}]\n', "never rupture"),
    # found by fuzz_cli (seed 20): 0·inf in the hybrid's lag coefficient (numpy's
    # invalid-value warning) where the cohorts no longer survive; now a run
    ('kappa = 0.01\npreset = "base"\n[bonds]\ngamma_hat = 1226353124\n[initial]\n'
     'state = "rest"\n[[segment]]\nkind = "slide"\nV_hat = 8.0\nduration = 40.0\n'
     '[solver]\ndt = 0.02\n', None),
])
def test_huge_gamma_hat_simulates_or_is_refused_without_numpy_warnings(capsys, tmp_path,
                                                                        monkeypatch, toml,
                                                                        words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.toml").write_text(toml)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if words is None:
            status, out, _ = _run(capsys, "simulate", "p.toml", "--quiet", "--max-hours", "2e-4")
            assert status == 0
            rows = [line.split(",") for line in out.splitlines()[1:]]
            assert len(rows) > 10 and all(math.isfinite(float(r[2])) for r in rows)
        else:
            assert words in _refused(capsys, "simulate", "p.toml", "--quiet", "--max-hours",
                                     "2e-4", "--validity")


# -- issue 27: closed and broken streams, interrupts in third-party code, progress ------
def _closed_stdout(*argv: str, cwd, stderr_too: bool = False):
    """The console script with its standard output (and stderr) closed (``>&-``)."""
    import shlex
    import subprocess

    from clitools import script

    redir = ">&- 2>&-" if stderr_too else ">&-"
    cmd = f"exec {shlex.quote(script())} {' '.join(map(shlex.quote, argv))} {redir}"
    return subprocess.run(["sh", "-c", cmd], cwd=cwd, capture_output=not stderr_too,
                          text=True, timeout=300, env=dict(os.environ, MPLBACKEND="Agg"))


CLOSED_STDOUT = [
    ["steady", "--v", "0.5", "5"],
    ["relax", "--v0", "5", "--n", "20"],
    ["presets"],
    ["simulate", str(EXAMPLES / "slide-hold-slide.toml"), "--quiet", "--max-hours", "0.01"],
    ["fit", str(EXAMPLES / "steady_synthetic.txt"), "--kind", "steady", "--preset",
     "gelatin-5pct", "--free", "sigma_star", "--starts", "1", "--no-profile", "--quiet"],
    ["design", "--preset", "gelatin-5pct", "--free", "sigma_star", "--no-profile",
     "--points", "50"],
]


@pytest.mark.slow
@pytest.mark.parametrize("argv", CLOSED_STDOUT, ids=lambda a: a[0])
def test_a_closed_stdout_is_an_error_not_a_traceback(tmp_path, argv):
    # each of these gave "AttributeError: 'NoneType' object has no attribute 'write'"
    r = _closed_stdout(*argv, cwd=tmp_path)
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 2
    assert r.stderr.splitlines()[-1] == ("softbond: error: standard output is closed: "
                                         "nowhere to write the result")


def test_a_closed_stdout_does_not_matter_when_the_result_goes_to_a_file(tmp_path):
    r = _closed_stdout("steady", "--v", "0.5", "5", "--out", "o.csv", cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == ""
    assert len((tmp_path / "o.csv").read_text().splitlines()) == 3


def test_closed_stdout_and_stderr_exit_2_in_silence(tmp_path):
    r = _closed_stdout("steady", "--v", "0.5", "5", cwd=tmp_path, stderr_too=True)
    assert r.returncode == 2


@pytest.mark.slow
def test_a_broken_pipe_is_one_error_line(tmp_path):
    import subprocess

    from clitools import script

    # the reader goes away at once: the write fails with EPIPE
    cmd = f"{script()} steady --v-range 1e-3 1e3 200000 | true"
    r = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    assert r.returncode == 2
    assert r.stderr == "softbond: error: broken pipe: the reader of the output has gone\n"


def test_an_interrupt_inside_emcee_is_one_line(capsys):
    # emcee's wrapper of the log-probability printed a 25-line report ("emcee: Exception
    # while calling your likelihood function", the parameters, a traceback) of the
    # KeyboardInterrupt to stdout before softbond's "interrupted"
    pytest.importorskip("emcee")
    import signal

    from softbond.fitting import mcmc

    calls = [0]

    class Objective:  # what sample_posterior uses of the fit's objective
        rejections = 0

        def __call__(self, x):
            calls[0] += 1
            if calls[0] == 40:
                raise KeyboardInterrupt  # what the console script's handler raises
            return np.asarray(x, float)

    with pytest.raises(KeyboardInterrupt):
        mcmc.sample_posterior(Objective(), np.zeros(2), np.full(2, -5.0), np.full(2, 5.0),
                              np.eye(2), 1.0, 8, 50, None, 1, False, 0)
    out, err = capsys.readouterr()
    assert out == "" and err == "", (out, err)
    assert calls[0] == 40 and signal.getsignal(signal.SIGINT) is not None


def _long_steady_file(path: Path, n: int) -> Path:
    v = np.geomspace(1e-5, 1e-2, n)
    path.write_text("V [m/s], sigma [Pa]\n" + "".join(f"{x:.9g}, {1000 + x:.9g}\n" for x in v))
    return path


@pytest.mark.slow
def test_reading_a_long_file_shows_progress_unless_quiet(tmp_path, capsys):
    # a 2-million-row file took 11 s to read, with nothing on stderr
    from softbond.inputs.data import read_data

    f = _long_steady_file(tmp_path / "long.csv", 600_000)
    d = read_data(f, "steady", progress=True)
    assert d.n == 600_000
    err = capsys.readouterr().err
    assert "reading long.csv" in err and "line" in err
    read_data(f, "steady")  # the library is quiet unless asked
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_fit_without_mcmc_shows_progress_unless_quiet(tmp_path):
    # an 8-parameter fit ran 74 s with nothing on stderr: a bar only came with --mcmc
    argv = ["fit", EXAMPLES / "relaxation_synthetic.csv", "--preset", "gelatin-5pct",
            "--free", "sigma_star,V_star,t_wsw,u_ws,u_w", "--fix", "K_b=230 kPa/m",
            "--starts", "2"]
    r = run_cli(*argv, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "fit: " in r.stderr and "model evaluations" in r.stderr
    q = run_cli(*argv, "--quiet", cwd=tmp_path)
    assert q.returncode == 0 and q.stderr == "", q.stderr


KILLED_IN_WRITE = """
import os, signal, sys
from softbond._io import atomic_write
with atomic_write(sys.argv[1]) as fh:
    fh.write("half a result")
    fh.flush()
    os.kill(os.getpid(), signal.SIGKILL)  # as a kill -9 in the middle of the write
"""


def test_the_temporary_file_of_a_killed_write_goes_with_the_next_run(tmp_path):
    # issue 27: a kill -9 during a write left .OUT.*.tmp.* for ever (the sweep's
    # final netCDF file among them); the next write of the same file removes it
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    r = subprocess.run([sys.executable, "-c", KILLED_IN_WRITE, str(tmp_path / "o.csv")],
                       env=env, capture_output=True, timeout=120)
    assert r.returncode == -9
    (stale,) = tmp_path.iterdir()
    assert stale.name.startswith(".o.csv.") and stale.name.endswith(".tmp.csv")
    # another live process's temporary is never touched
    host = stale.name.split(".")[3].split("-")[0]
    live = tmp_path / f".o.csv.{host}-{os.getpid()}-00000000.tmp.csv"
    live.write_text("being written")
    assert main(["steady", "--v", "1", "--out", str(tmp_path / "o.csv")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, "o.csv"])


class _BrokenStderr:
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        raise BrokenPipeError(32, "Broken pipe")


def test_a_broken_stderr_does_not_fail_a_command_whose_result_is_written(tmp_path):
    # found by the whole-command fuzzer: a sweep wrote its file, then its summary line
    # to a broken stderr raised BrokenPipeError and the command exited 2
    import contextlib

    pytest.importorskip("xarray")
    spec = tmp_path / "s.toml"
    spec.write_text("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n")
    with contextlib.redirect_stderr(_BrokenStderr()):
        status = main(["sweep", str(spec), "--out", str(tmp_path / "o.nc"), "--workers", "0"])
    assert status == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.nc", "s.toml"]
