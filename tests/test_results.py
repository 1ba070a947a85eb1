"""Results in a notebook: short repr, _repr_html_, .plot(ax=...), tables in SI
units, pandas optional, progress bars, unit strings, warnings at the
caller's line (softbond._results, softbond._progress, softbond.plotting)."""

from __future__ import annotations

import html
import re
import sys
import warnings

import numpy as np
import pytest

import softbond as sb
from softbond._results import MAX_REPR_LINES, format_value
from softbond.errors import OptionalDependencyError

P = sb.StrongBondParams()
# gelatin-5pct scales by hand: t* = sigma*/(K_b V*) in s
SIGMA_STAR, V_STAR, K_B = 1770.0, 2.43e-4, 230e3
T_STAR = SIGMA_STAR / (K_B * V_STAR)


@pytest.fixture(scope="module")
def results():
    """One object of every result type, keyed by name."""
    from softbond.fitting import fit
    from softbond.paper import gelatin_figure

    sim = sb.simulate([sb.slide(5.0, 30.0), sb.hold(30.0)], P, kappa=0.1,
                      snapshot_times=[10.0], dt=0.02)
    t = np.linspace(0.0, 100.0, 60)
    from softbond.fitting import model_stress

    truth = {**sb.preset("gelatin-5pct").to_dict(), "sigma_star": SIGMA_STAR,
             "V_star": V_STAR, "K_b": K_B}
    s = model_stress("relaxation", t, truth, 0.37e-3)
    data = sb.RelaxationData(t, s * (1 + 0.01 * np.cos(7 * t)), V0="0.37 mm/s")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = sb.experiment("gelatin-5pct").consistency()
    out = {
        "SteadyState": sb.steady_state(np.logspace(-3, 2, 500), P),
        "StressExtremum": sb.stress_maximum(sb.StrongBondParams(gamma_hat=0)),
        "RelaxationResult": sb.relax(5.0, P),
        "Simulation": sim,
        "AgeSnapshot": sim.snapshots[0],
        "HoldSlideSeries": sb.slide_hold_slide(1.0, [1.0, 10.0], P, kappa=0.1, dt=0.02),
        "FitResult": fit(data, ["sigma_star", "V_star"], params=sb.preset("gelatin-5pct"),
                         values={"K_b": K_B, "sigma_star": 1500.0, "V_star": 3e-4},
                         n_starts=1),
        "RelaxationData": data,
        "SteadyData": sb.SteadyData(np.geomspace(1e-6, 1e-2, 300), np.linspace(1, 2, 300)),
        "ConsistencyReport": report,
        "ConsistencyCheck": report.checks[0],
        "GelatinFigure": gelatin_figure(t_end_s=30.0, n=50),
    }
    from softbond.fitting import Posterior
    from softbond.paper import PaperFigure

    rng = np.random.default_rng(1)
    out["Posterior"] = Posterior(
        names=("a", "b"), samples=rng.normal(size=(4000, 2)), median={"a": 0.0, "b": 1.0},
        lower={"a": -1.0, "b": 0.0}, upper={"a": 1.0, "b": 2.0},
        autocorr_time={"a": 30.0, "b": 31.0}, n_walkers=16, n_steps=2000, burn=500, thin=1,
        converged=True, message="chain 65 autocorrelation times long", acceptance=0.4)
    out["PaperFigure"] = PaperFigure(
        number=2, title="u_s", claim="c", labels=("a", "b"), tex_labels=("a", "b"),
        results=(out["RelaxationResult"], out["RelaxationResult"]), rule="r",
        verdict="holds", headline="h", finding="f")
    from softbond.sweep import load_spec

    out["SweepSpec"] = load_spec("examples/sweep_relaxation.toml")
    return out


NAMES = ["SteadyState", "StressExtremum", "RelaxationResult", "Simulation", "AgeSnapshot",
         "HoldSlideSeries", "FitResult", "RelaxationData", "SteadyData", "ConsistencyReport",
         "ConsistencyCheck", "GelatinFigure", "Posterior", "PaperFigure", "SweepSpec"]


@pytest.mark.parametrize("name", NAMES)
def test_repr_is_short_and_names_the_type(results, name):
    obj = results[name]
    assert type(obj).__name__ == name
    text = repr(obj)
    lines = text.splitlines()
    assert 1 <= len(lines) <= MAX_REPR_LINES
    assert lines[0].startswith(f"<{name}")
    assert len(text) < 2000  # was 53,000 characters for a relaxation, 25,000 for a fit
    assert "..." not in text and "array([" not in text  # no numpy array printout


@pytest.mark.parametrize("name", NAMES)
def test_repr_html_is_an_escaped_table_of_the_same_lines(results, name):
    obj = results[name]
    page = obj._repr_html_()
    assert page.startswith("<div") and "<table>" in page and name in page
    # every value line of the text repr is in the table, escaped
    for line in repr(obj).splitlines()[1:]:
        key, _, value = line[2:].partition(" : ")
        assert f"<th style='text-align:left'>{html.escape(key.strip())}</th>" in page
        assert html.escape(value) in page


def test_repr_shows_key_numbers(results):
    r = results["RelaxationResult"]
    text = repr(r)
    # c = lim sigma0/V as V -> 0, from the closed form at a tiny velocity
    c = float(sb.steady_stress(1e-12, P)) / 1e-12
    assert f"decay_constant : {c:.6g}" in text
    assert "completed" in text and "1000 values, 0 … 50" in text
    assert re.search(r"results +: 2 × RelaxationResult", repr(results["PaperFigure"]))
    assert re.search(r"result +: <RelaxationResult: quasi-steady", repr(results["GelatinFigure"]))
    fitted = repr(results["FitResult"])
    assert "sigma_star" in fitted and "Pa" in fitted and "±" in fitted


def test_format_value_cuts_and_summarises():
    assert format_value(np.arange(10.0)) == "10 values, 0 … 9"
    assert format_value(np.array([1.0, 2.5])) == "[1, 2.5]"
    assert format_value("x" * 200).endswith("…") and len(format_value("x" * 200)) == 96
    assert format_value(np.full(8, np.nan)) == "8 values, no finite values"
    assert format_value(np.float64(0.1) + np.float64(0.2)) == "0.3"


def test_plot_draws_into_the_callers_axes_in_physical_units(results):
    from matplotlib.figure import Figure

    r = results["RelaxationResult"]
    fig = Figure()
    axes = fig.subplots(1, 2)
    system = sb.experiment("gelatin-5pct").system
    assert r.plot(ax=axes, system=system) is fig
    line = axes[0].get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), r.t_hat * T_STAR, rtol=1e-12)
    np.testing.assert_allclose(line.get_ydata(), r.sigma_hat * SIGMA_STAR, rtol=1e-12)
    assert "(s)" in axes[0].get_xlabel() and "Pa" in axes[0].get_ylabel()
    with pytest.raises(sb.ParameterError, match="2 panel"):
        r.plot(ax=axes[0])


@pytest.mark.parametrize("name", ["SteadyState", "RelaxationResult", "Simulation",
                                  "HoldSlideSeries", "FitResult"])
def test_every_plottable_result_returns_a_figure(results, name):
    from matplotlib.figure import Figure

    fig = results[name].plot()
    assert isinstance(fig, Figure) and fig.axes


def test_plot_functions_take_ax():
    import inspect

    import softbond.plotting as plotting

    for name in plotting.__all__:
        if name.startswith("plot_"):
            # a corner plot is a grid of axes: it takes the figure to draw into
            where = "fig" if name == "plot_corner" else "ax"
            assert where in inspect.signature(getattr(plotting, name)).parameters, name


def test_to_dataframe_in_si_units(results):
    pytest.importorskip("pandas")
    r = results["RelaxationResult"]
    system = sb.experiment("gelatin-5pct").system
    df = r.to_dataframe(units="SI", system=system)
    np.testing.assert_allclose(df["t_s"], r.t_hat * T_STAR, rtol=1e-12)
    np.testing.assert_allclose(df["sigma_Pa"], r.sigma_hat * SIGMA_STAR, rtol=1e-12)
    np.testing.assert_allclose(df["V_m_per_s"], r.V_hat * V_STAR, rtol=1e-12)
    assert list(r.to_dataframe().columns) == list(r.columns())
    with pytest.raises(sb.ParameterError, match="system="):
        r.to_dataframe(units="SI")
    with pytest.raises(sb.ParameterError, match="units"):
        r.to_dataframe(units="cgs")


def test_simulation_si_columns_use_tau_w(results):
    # a Simulation's t_hat is in tau_w = kappa t*, its x_hat in V* tau_w
    sim = results["Simulation"]
    cols = sim.si_columns(sb.experiment("gelatin-5pct").system)
    np.testing.assert_allclose(cols["t_s"], sim.t_hat * 0.1 * T_STAR, rtol=1e-12)
    np.testing.assert_allclose(cols["x_m"], sim.x_hat * V_STAR * 0.1 * T_STAR, rtol=1e-12)
    np.testing.assert_array_equal(cols["t_hat"], sim.t_hat)


def test_pandas_missing_names_the_extra(results, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    for obj in (results["SteadyState"], results["FitResult"], results["RelaxationData"]):
        with pytest.raises(OptionalDependencyError, match=r"pip install 'softbond\[pandas\]'") \
                as info:
            obj.to_dataframe()
        assert isinstance(info.value, ImportError) and isinstance(info.value, sb.SoftbondError)


def test_relaxation_data_takes_v0_with_a_unit():
    t, s = np.array([0.0, 1.0, 2.0]), np.array([3.0, 2.0, 1.0])
    assert sb.RelaxationData(t, s, V0="0.37 mm/s").V0 == pytest.approx(3.7e-4, rel=1e-15)
    assert sb.RelaxationData(t, s, V0="22.2 mm/min").V0 == pytest.approx(3.7e-4, rel=1e-14)
    with pytest.raises(sb.ParameterError, match="V0"):
        sb.RelaxationData(t, s, V0="3 s")
    with pytest.raises(sb.DataFileError, match="V0"):
        sb.RelaxationData(t, s, V0=-1.0)


def test_simulate_progress_bar_and_callback(capsys):
    calls = []
    protocol = [sb.slide(5.0, 20.0)]
    quiet = sb.simulate(protocol, P, kappa=0.1, dt=0.05)
    shown = sb.simulate(protocol, P, kappa=0.1, dt=0.05, progress=True,
                        callback=lambda t, tot: calls.append((t, tot)))
    np.testing.assert_array_equal(quiet.sigma_hat, shown.sigma_hat)  # the bar changes nothing
    assert calls and calls[-1] == (pytest.approx(20.0), 20.0)  # the caller's callback too


def test_progress_bar_shows_no_eta_before_one_percent(capsys):
    from softbond._progress import progress_callback

    with progress_callback(100.0, unit="tau_w") as update:
        update(1e-6, 100.0)           # the first report starts the clock
        update(0.5, 100.0)            # 0.5 %: no estimate of the remaining time yet
        early = update.bar.bar_format
        update(5.0, 100.0)            # 5 %: the estimate appears
        later = update.bar.bar_format
        assert update.bar.initial == 1e-6  # the rate counts from the first report
    assert "{remaining}" not in early and "{remaining}" in later


def test_warning_points_at_the_callers_line():
    e = sb.experiment("gelatin-5pct")
    with pytest.warns(sb.SoftbondWarning) as rec:
        e.consistency()  # Experiment.consistency -> PhysicalSystem.consistency -> warn
    assert {w.filename for w in rec} == {__file__}


def test_dir_has_no_annotations_name():
    assert "annotations" not in dir(sb)


def test_toml_values_have_no_float_noise():
    text = sb.dumps_config(sb.experiment("gelatin-5pct"))
    assert 'V0 = "0.00037 m/s"' in text
    back = sb.loads_config(text)
    assert back.V0 == pytest.approx(0.37e-3, rel=1e-15)
