"""The explorer's page: Panel widgets and Bokeh figures over :mod:`._model`.

Every input change runs :func:`._model.compute_views` (a few ms) and
replaces the data of the figures' ColumnDataSources in one batch. The
time-dependent model (seconds) runs in a worker thread on request; its
progress is shown, and a generation counter, advanced by every input
change, makes its callback raise so that a moved slider cancels it. Errors
(bad or out-of-range values) become a message in the page.
"""

from __future__ import annotations

import io
import math
import threading
import time
from typing import Any

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, DataRange1d, LogAxis, LogScale, Range1d
from bokeh.plotting import figure

from ..dynamics import hold, simulate, slide_hold_slide
from ..errors import SoftbondError
from ..inputs.experiments import experiment, experiment_names
from . import _model as m

_COLORS = {"sigma": "#1f4e79", "weak": "#d9822b", "strong": "#2b8a3e", "all": "#444444",
           "mark": "#c92a2a", "fold": "#862e9c", "full": "#e8590c"}
_FIG = {"width": 440, "height": 270, "toolbar_location": "above",
        "tools": "pan,wheel_zoom,box_zoom,reset,save"}
#: the longest hold (τ_w) the stop view simulates, so a run stays at seconds
_MAX_HOLD = 2.0e4
_HOLDS = (1.0, 10.0, 100.0, 1000.0)


class _Slider(pn.widgets.FloatSlider):
    """A slider whose moves reach the server at once: Panel holds a browser-side
    change for ``_debounce`` ms (50) to merge bursts; 5 ms still merges the
    events of one drag frame but keeps a move's update within 100 ms."""

    _debounce = 5


class _Box(pn.widgets.TextInput):
    _debounce = 5


class _Cancelled(Exception):
    """Raised inside the full model's callback when an input has moved."""


def _source(name: str, **cols: Any) -> ColumnDataSource:
    return ColumnDataSource(data={k: np.asarray(v, float) for k, v in cols.items()}, name=name)


def _fmt(value: Any, unit: str) -> str:
    if value is None:
        return "—"
    if isinstance(value, str):
        return value
    return f"{value:.5g}{' ' + unit if unit else ''}"


class Explorer:
    """One page (one browser session or one notebook cell).

    Attributes
    ----------
    layout : panel layout
        The page.
    views : _model.Views or None
        What is shown now (the last valid inputs).
    last_update_s : float
        Wall time of the last input update, compute and data push, in s.
    """

    def __init__(self, preset: str = "base") -> None:
        self.values = {f.name: f.default for f in m.FIELDS}
        self.system = None
        self.name = preset
        self.views: m.Views | None = None
        self.last_update_s = math.nan
        self._sync = False
        self._generation = 0
        self._doc = None
        self._shown: dict[str, dict] = {}  # the model's dict each source shows
        self._build_sources()
        self._build_widgets()
        self._build_figures()
        self.layout = self._build_layout()
        self._apply_preset(preset)

    # -- construction ---------------------------------------------------------
    def _build_sources(self) -> None:
        e = np.empty(0)
        self.src = {
            "steady": _source("steady_curve", V_hat=e, sigma_hat=e, bonds=e, weak_bonds=e,
                              strong_bonds=e),
            "extrema": _source("steady_extrema", V_hat=e, sigma_hat=e),
            "folds": _source("steady_folds", V_b=e, V_c=e, sigma_hat=e),
            "V0": _source("steady_V0", V_hat=e, sigma_hat=e),
            "relax": _source("relax_curve", t_hat=e, sigma_hat=e, V_hat=e),
            "relax_log": _source("relax_log_curve", t_hat=e, sigma_hat=e, V_hat=e),
            "jumps": _source("relax_jumps", t_hat=e, sigma_hat=e),
            "bond_mark": _source("bonds_at_V", V_hat=e, bonds=e, strong_bonds=e),
            "age": _source("age_density", a_hat=e, n_weak=e, n_strong=e, zero=e),
            "full": _source("full_model", t=e, sigma_hat=e),
            "full_ref": _source("full_model_reference", t=e, sigma_hat=e),
        }

    def _build_widgets(self) -> None:
        self.sliders, self.boxes = {}, {}
        for f in m.FIELDS:
            lo, hi = (math.log10(f.low), math.log10(f.high)) if f.log else (f.low, f.high)
            s = _Slider(label=f.label + (" (log)" if f.log else ""), start=lo,
                                       end=hi, step=f.step, value=self._to_slider(f, f.default),
                                       show_value=False, width=200,
                                       css_classes=[f"sb-slider-{f.name}"])
            b = _Box(value=f"{f.default:g}", width=90,
                                     css_classes=[f"sb-value-{f.name}"])
            s.param.watch(lambda ev, f=f: self._on_slider(f, ev.new), "value")
            b.param.watch(lambda ev, f=f: self._on_box(f, ev.new), "value")
            self.sliders[f.name], self.boxes[f.name] = s, b
        self.preset = pn.widgets.Select(label="Preset", options=list(experiment_names()),
                                        value=self.name, width=300, css_classes=["sb-preset"])
        self.preset.param.watch(lambda ev: self._apply_preset(ev.new), "value")
        self.times = pn.widgets.TextInput(label="Quote σ̂c at t̂ =", value="1, 5, 20",
                                          width=145, css_classes=["sb-times"])
        self.fractions = pn.widgets.TextInput(label="Time to fractions of σ̂0", value="0.5, 0.1",
                                              width=145, css_classes=["sb-fractions"])
        for w in (self.times, self.fractions):
            w.param.watch(lambda ev: self.update(), "value")
        self.message = pn.pane.Alert("", alert_type="danger", visible=False, width=880,
                                     css_classes=["sb-message"])
        self.units = pn.pane.Markdown("", width=300, css_classes=["sb-units"])
        self.numbers = pn.pane.HTML("", width=330, height=470, css_classes=["sb-numbers"],
                                    styles={"overflow-y": "auto"})  # fixed: no relayout
        self.toml_button = pn.widgets.FileDownload(
            callback=self._toml_file, filename="softbond-explore.toml", label="Parameters (TOML)",
            color="primary", width=145, css_classes=["sb-toml"])
        self.csv_button = pn.widgets.FileDownload(
            callback=self._csv_file, filename="softbond-explore.csv", label="Curves (CSV)",
            color="default", width=145, css_classes=["sb-csv"])
        self.full_kind = pn.widgets.RadioButtonGroup(options=["stop", "slide-hold-slide"],
                                                     value="stop", width=200)
        self.full_run = pn.widgets.Button(label="Run full model", color="success",
                                          width=120, css_classes=["sb-run-full"])
        self.full_run.on_click(lambda ev: self.run_full_model())
        self.progress = pn.indicators.Progress(value=0, max=1000, width=330, visible=False,
                                               css_classes=["sb-progress"])
        self.full_status = pn.pane.Markdown("Time-dependent model (Eq 3) at κ, on request.",
                                            width=330, css_classes=["sb-full-status"])

    def _build_figures(self) -> None:
        s = self.src
        f1 = figure(title="Steady friction law σ̂0(V̂)", x_axis_type="log",
                    x_axis_label="V̂ = V/V*", y_axis_label="σ̂0 = σ0/σ*", **_FIG)
        f1.line("V_hat", "sigma_hat", source=s["steady"], color=_COLORS["sigma"], line_width=2)
        f1.segment("V_c", "sigma_hat", "V_b", "sigma_hat", source=s["folds"],
                   color=_COLORS["fold"], line_dash="dashed", line_width=2,
                   legend_label="fold: jump V̂_b → V̂_c")
        f1.scatter("V_hat", "sigma_hat", source=s["extrema"], marker="triangle", size=10,
                   color=_COLORS["fold"], legend_label="extrema")
        f1.scatter("V_hat", "sigma_hat", source=s["V0"], size=9, color=_COLORS["mark"],
                   legend_label="V̂0")
        f1.legend.location = "top_left"
        f2 = figure(title="Bond fractions in steady sliding", x_axis_type="log",
                    x_axis_label="V̂", y_axis_label="fraction of N0", **_FIG)
        for col, c, lab in (("bonds", "all", "N/N0"), ("weak_bonds", "weak", "N_w/N0"),
                            ("strong_bonds", "strong", "N_s/N0")):
            f2.line("V_hat", col, source=s["steady"], color=_COLORS[c], line_width=2,
                    legend_label=lab)
        f2.scatter("V_hat", "bonds", source=s["bond_mark"], size=9, color=_COLORS["mark"])
        f2.scatter("V_hat", "strong_bonds", source=s["bond_mark"], size=9, color=_COLORS["mark"])
        f2.legend.location = "top_right"
        self.relax_x = Range1d(0.0, 10.0)
        f3 = figure(title="Relaxation after the stop (linear time)", x_range=self.relax_x,
                    x_axis_label="t̂ = t/t*", y_axis_label="σ̂c", **_FIG)
        f4 = figure(title="Relaxation after the stop (log time)", x_axis_type="log",
                    x_axis_label="t̂ = t/t*", y_axis_label="σ̂c", **_FIG)
        self.v_range = v_range = Range1d(1e-3, 10.0)  # set from the data in _push
        f4.extra_y_ranges = {"v": v_range}
        f4.extra_y_scales = {"v": LogScale()}
        f4.add_layout(LogAxis(y_range_name="v", axis_label="V̂c (dotted)"), "right")
        f4.line("t_hat", "V_hat", source=s["relax_log"], y_range_name="v",
                color=_COLORS["all"], line_dash="dotted", line_width=2,
                legend_label="V̂c (right axis)")
        for f, src in ((f3, s["relax"]), (f4, s["relax_log"])):
            rs = f.line("t_hat", "sigma_hat", source=src, color=_COLORS["sigma"], line_width=2,
                        legend_label="σ̂c")
            rj = f.scatter("t_hat", "sigma_hat", source=s["jumps"], marker="diamond", size=12,
                           color=_COLORS["fold"], legend_label="fold (jump or impasse)")
            f.y_range = DataRange1d(renderers=[rs, rj], start=0.0)
        f3.legend.location = "top_right"
        f4.legend.location = "bottom_left"
        f5 = figure(title="Bond age distribution at V̂", x_axis_label="â = t_a/τ_w",
                    y_axis_label="n̂ (per τ_w per N0)", **_FIG)
        f5.varea("a_hat", "zero", "n_weak", source=s["age"], color=_COLORS["weak"], alpha=0.5,
                 legend_label="weak")
        f5.varea("a_hat", "zero", "n_strong", source=s["age"], color=_COLORS["strong"],
                 alpha=0.5, legend_label="strong")
        f6 = figure(title="Full model at κ (on request)", x_axis_type="log",
                    x_axis_label="t/t* (stop) or hold time t_h/τ_w", y_axis_label="σ̂", **_FIG)
        f6.line("t", "sigma_hat", source=s["full_ref"], color=_COLORS["sigma"], line_width=2,
                line_dash="dashed", legend_label="quasi-steady")
        f6.line("t", "sigma_hat", source=s["full"], color=_COLORS["full"], line_width=2,
                legend_label="full model")
        f6.legend.location = "bottom_left"
        self.figures = {"steady": f1, "bonds": f2, "relax": f3, "relax_log": f4, "age": f5,
                        "full": f6}

    def _build_layout(self):
        rows = [pn.Row(self.sliders[f.name], self.boxes[f.name], margin=(0, 0))
                for f in m.FIELDS]
        side = pn.Column(
            pn.pane.Markdown("## softbond explore\nThe strong bond model (Singh & Juvekar): "
                             "move a parameter, every view follows."),
            self.preset, self.units, *rows, pn.Row(self.times, self.fractions),
            pn.Row(self.toml_button, self.csv_button), width=330)
        plots = pn.GridBox(*[pn.pane.Bokeh(f) for f in self.figures.values()], ncols=2)
        right = pn.Column(pn.pane.Markdown("### The numbers a paper quotes"), self.numbers,
                          pn.pane.Markdown("### Full model"), pn.Row(self.full_kind,
                                                                     self.full_run),
                          self.progress, self.full_status, width=350)
        return pn.Row(side, pn.Column(self.message, plots), right,
                      styles={"font-family": "system-ui, sans-serif"})

    # -- inputs ---------------------------------------------------------------
    @staticmethod
    def _to_slider(f: m.Field, v: float) -> float:
        if f.log:
            v = math.log10(v) if v > 0 and math.isfinite(v) else math.log10(f.low)
        lo, hi = (math.log10(f.low), math.log10(f.high)) if f.log else (f.low, f.high)
        return min(max(v, lo), hi) if math.isfinite(v) else hi

    def _on_slider(self, f: m.Field, x: float) -> None:
        if self._sync:
            return
        v = float(f"{10.0 ** x:.4g}") if f.log else round(x, 6)
        self.values[f.name] = v
        self._set_quietly(self.boxes[f.name], f"{v:g}")
        self.update()

    def _on_box(self, f: m.Field, text: str) -> None:
        if self._sync:
            return
        try:
            v = float(text)
        except ValueError:
            self._show_error(f"{f.name} ({f.label}): {text!r} is not a number")
            return
        self.values[f.name] = v
        self._set_quietly(self.sliders[f.name], self._to_slider(f, v))
        self.update()

    def _set_quietly(self, widget, value) -> None:
        self._sync = True
        try:
            widget.value = value
        finally:
            self._sync = False

    def _apply_preset(self, name: str) -> None:
        try:
            exp = experiment(name)
        except SoftbondError as exc:
            self._show_error(str(exc))
            return
        self.name, self.system = name, exp.system
        new = {**exp.params.to_dict(), "V0_hat": exp.V0_hat or self.values["V0_hat"]}
        new["V_bonds"] = new["V0_hat"]
        for k, v in new.items():
            f = m.FIELD_BY_NAME[k]
            self.values[k] = v
            self._set_quietly(self.sliders[k], self._to_slider(f, v))
            self._set_quietly(self.boxes[k], f"{v:.6g}")
        s = exp.system
        if s is None:
            self.units.object = "Dimensionless preset: no physical scales."
        else:
            kb = f", K_b = {s.K_b / 1e3:.4g} kPa/m" if s.K_b is not None else ""
            self.units.object = (f"Physical scales: σ* = {s.sigma_star / 1e3:.4g} kPa, "
                                 f"V* = {s.V_star * 1e3:.4g} mm/s{kb}")
        self.update()

    def current_inputs(self) -> m.Inputs:
        """The validated inputs (raises the library's ParameterError)."""
        return m.build_inputs(self.values,
                              times=m.parse_list(self.times.value, "quoted times"),
                              fractions=m.parse_list(self.fractions.value, "fractions"),
                              system=self.system, name=self.name)

    # -- updates --------------------------------------------------------------
    def _show_error(self, text: str) -> None:
        self.message.object = f"**Not updated:** {text}"
        self.message.visible = True

    def update(self) -> None:
        """Recompute every quasi-steady view from the inputs and push the data."""
        t0 = time.perf_counter()
        self._generation += 1  # cancels a running full-model computation
        try:
            views = m.compute_views(self.current_inputs())
        except SoftbondError as exc:
            self._show_error(str(exc))
            return
        except Exception as exc:  # never a traceback in the page or the server log
            self._show_error(f"unexpected {type(exc).__name__}: {exc}")
            return
        with pn.io.hold():
            self._push(views)
            self.message.visible = False
        self.views = views
        self.last_update_s = time.perf_counter() - t0

    def _set(self, name: str, part: dict, make=dict) -> bool:
        """Give source *name* the data ``make(part)`` unless *part* (a cached
        dict of the model) is already shown; True if it changed."""
        if self._shown.get(name) is part:
            return False
        self.src[name].data = make(part)
        self._shown[name] = part
        return True

    def _push(self, v: m.Views) -> None:
        c, k = v.curves, v.marks
        self._set("steady", c["steady"])
        self._set("extrema", k["extrema"])
        self._set("folds", k["folds"])
        self._set("V0", k["V0"])
        if self._set("relax", c["relax"]):
            r = c["relax"]
            self._set("relax_log", r, lambda d: {key: col[1:] for key, col in d.items()})
            self._set("jumps", k["jumps"])
            self.relax_x.start, self.relax_x.end = 0.0, self._linear_end(v)
            vel = r["V_hat"][r["V_hat"] > 0]
            if vel.size:
                self.v_range.start, self.v_range.end = float(vel.min()) / 2, float(vel.max()) * 2
        self._set("bond_mark", k["V_bonds"])
        if self._set("age", c["age"], lambda d: {**d, "zero": np.zeros_like(d["a_hat"])}):
            self.figures["age"].title.text = (f"Bond age distribution at "
                                              f"V̂ = {v.inputs.V_bonds:.4g}")
        self.numbers.object = self._numbers_html(v)
        if self.full_status.object.startswith("Running"):
            self.progress.visible = False
            self.full_status.object = "Cancelled: an input moved. Run again for the new values."

    @staticmethod
    def _linear_end(v: m.Views) -> float:
        """Linear time axis: to where σ̂c is 2 % of σ̂0 (or the end of the data)."""
        r = v.curves["relax"]
        t, sig = r["t_hat"], r["sigma_hat"]
        below = np.nonzero(sig <= 0.02 * sig[0])[0]
        end = float(t[below[0]]) if below.size else float(t[-1])
        return end if end > 0 else 1.0

    @staticmethod
    def _numbers_html(v: m.Views) -> str:
        rows = "".join(f"<tr><td>{lab}</td><td style='text-align:right'>{_fmt(val, u)}</td></tr>"
                       for lab, val, u in v.numbers)
        return ("<table style='font-size:13px;border-collapse:collapse;width:100%'>"
                f"{rows}</table><p style='font-size:12px;color:#555'>{v.message}</p>")

    # -- downloads ------------------------------------------------------------
    def _toml_file(self) -> io.StringIO:
        return io.StringIO(m.inputs_toml(self.views.inputs) if self.views else "")

    def _csv_file(self) -> io.StringIO:
        return io.StringIO(m.views_csv(self.views) if self.views else "")

    # -- the time-dependent model, in a thread ----------------------------------
    def run_full_model(self) -> threading.Thread | None:
        """Start the stop (or slide-hold-slide) run at κ in a worker thread."""
        if self.views is None:
            return None
        inp, kind, gen = self.views.inputs, self.full_kind.value, self._generation
        self._doc = pn.state.curdoc
        self.progress.value, self.progress.visible = 0, True
        self.full_status.object = f"Running the full model ({kind}) at κ = {inp.kappa:.3g} …"
        th = threading.Thread(target=self._full_worker, args=(inp, kind, gen), daemon=True)
        th.start()
        return th

    def _on_ui(self, fn) -> None:
        doc = self._doc
        if doc is not None and getattr(doc, "session_context", None) is not None:
            doc.add_next_tick_callback(fn)
        else:
            fn()

    def _full_worker(self, inp: m.Inputs, kind: str, gen: int) -> None:
        last = [0.0]

        def callback(done: float, total: float) -> None:
            if gen != self._generation:
                raise _Cancelled
            now = time.perf_counter()
            if now - last[0] > 0.2:
                last[0] = now
                frac = int(1000 * min(done / total, 1.0)) if total > 0 else 0
                self._on_ui(lambda: setattr(self.progress, "value", frac))

        try:
            result = self._full_compute(inp, kind, callback)
        except _Cancelled:
            return
        except SoftbondError as exc:
            text = f"Full model: {exc}"
            self._on_ui(lambda: self._full_done(gen, None, text))
            return
        except Exception as exc:  # shown in the page, not as a server traceback
            text = f"Full model failed: {type(exc).__name__}: {exc}"
            self._on_ui(lambda: self._full_done(gen, None, text))
            return
        self._on_ui(lambda: self._full_done(gen, result, None))

    def _full_compute(self, inp: m.Inputs, kind: str, callback) -> dict[str, Any]:
        p, k, v0 = inp.params, inp.kappa, inp.V0_hat
        if kind == "stop":
            r = self.views.curves["relax"]
            t_show = min(2.0 * self._linear_end(self.views), _MAX_HOLD * k)
            sim = simulate([hold(t_show / k)], p, kappa=k, initial="steady", initial_V_hat=v0,
                           callback=callback, method="direct")
            t = sim.t_hat * k
            keep = t > 0
            ref = (r["t_hat"] > 0) & (r["t_hat"] <= t_show)
            return {"full": (t[keep], sim.sigma_hat[keep]),
                    "ref": (r["t_hat"][ref], r["sigma_hat"][ref]),
                    "text": f"Stop at κ = {k:.3g}: {sim.t_hat.size} steps to t/t* = "
                            f"{t_show:.3g} (dashed: quasi-steady, κ → 0)."}
        s = slide_hold_slide(v0, list(_HOLDS), p, kappa=k, callback=callback)
        return {"full": (s.hold_t_hat, s.peak_sigma_hat),
                "ref": (s.hold_t_hat, np.full(s.hold_t_hat.size, s.steady_sigma_hat)),
                "text": f"Slide-hold-slide at V̂ = {v0:.3g}, κ = {k:.3g}: re-slide peak "
                        "against hold time t_h/τ_w (dashed: steady σ̂0)."}

    def _full_done(self, gen: int, result: dict[str, Any] | None, error: str | None) -> None:
        if gen != self._generation:
            return
        self.progress.visible = False
        if error is not None:
            self.full_status.object = error
            return
        with pn.io.hold():
            t, sig = result["full"]
            self.src["full"].data = {"t": np.asarray(t, float), "sigma_hat": np.asarray(sig)}
            t, sig = result["ref"]
            self.src["full_ref"].data = {"t": np.asarray(t, float),
                                         "sigma_hat": np.asarray(sig)}
            self.full_status.object = result["text"]


def app(preset: str = "base"):
    """The explorer as a Panel layout (call ``.servable()`` on it, or show it in a
    notebook after ``pn.extension()``)."""
    return Explorer(preset).layout
