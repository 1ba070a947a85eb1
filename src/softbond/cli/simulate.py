"""``softbond simulate``: the time-dependent model through a protocol file."""

from __future__ import annotations

import argparse
import math
import sys

from .._budget import check_budget, format_seconds, limit_callback, protocol_seconds, series_seconds
from ..dynamics import DEFAULT_DT, simulate, slide_hold_slide
from ..dynamics.holdslide import default_reslide_duration
from ..errors import ParameterError
from ..inputs.protocol import load_protocol
from . import _common

HELP = ("time-dependent bond population (no quasi-steady approximation) through a "
        "protocol of slides and holds")
DESCRIPTION = """\
Integrate the strong bond model's population balance (Eq 3) coupled to the block through
the legs of PROTOCOL.toml (format: docs/tour.md, section 'Protocol files'). Writes a CSV with
columns
t_hat,t_relax,sigma_hat,V_hat,puller_V_hat,x_hat,bonds,weak_bonds,strong_bonds,births,ruptures,segment
(t_hat in tau_w, t_relax = kappa t_hat), and with the default hybrid solver
error_sigma_hat,quasi_steady; for a [slide_hold_slide] file one row per hold:
hold_t_hat,hold_t_relax,peak_sigma_hat,peak_minus_steady,... All values dimensionless.
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("protocol", metavar="PROTOCOL.toml", help="the protocol file")
    p.add_argument("--dt", type=_common.real, default=None, metavar="DT",
                   help="resolution (overrides [solver] dt; error ~ dt^2)")
    p.add_argument("--method", choices=("auto", "direct", "hybrid"), default=None,
                   help="solver: the cohort population throughout ('direct') or only where it "
                        "is out of quasi-steady state ('hybrid'; cost independent of kappa); "
                        "default 'auto' (hybrid unless snapshots are asked for)")
    p.add_argument("--validity", action="store_true",
                   help="add the column eq5_ratio, the quasi-steady validity measure (Eq 5)")
    p.add_argument("--time", choices=("t_hat", "t_relax"), default="t_hat",
                   help="time axis of the plot: t/tau_w (default) or kappa t_hat = t/t*")
    p.add_argument("--snapshot-times", type=_common.real, nargs="+", default=None,
                   metavar="T", help="times (tau_w, from the start) at which to record the bond "
                   "age distribution")
    p.add_argument("--snapshots", default=None, metavar="FILE.csv",
                   help="write the age distributions, a row per cohort: t_hat,a_hat,stretch,"
                        "bonds,width,density,strong,strong_share (needs --snapshot-times)")
    p.add_argument("--snapshot-plot", default=None, metavar="FILE.png",
                   help="plot the age distributions (needs --snapshot-times)")
    p.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true",
                   help="no progress bar on stderr")
    p.add_argument("--max-hours", type=_common.positive_real, default=1.0, metavar="H",
                   help="refuse a protocol whose estimated run time is longer (default 1; "
                        "'inf' allows any)")
    _common.add_param_flags(
        p, kappa=True, title="model parameters from a parameter file, preset or flags",
        description="With --params or --preset the experiment (bonds, scales, kappa) comes "
        "from there instead of the protocol's 'preset' key (a protocol that also names a "
        "preset is an error); the protocol's [bonds] keys override single values, and the "
        "flags below override both. kappa = K_b/(M N0) = tau_w/t*: --kappa, else the "
        "protocol's 'kappa', else the experiment's physical system's tau_w/t* (gelatin-5pct "
        "has one); a protocol kappa and a --params/--preset kappa must agree (to 1e-9 "
        "relative), otherwise this is an error naming both values.",
        params_help="parameter file (TOML with units, as for relax and steady)",
        default="the protocol's preset key, else base")
    _common.add_output_flags(p)


def _estimate(spec, dt: float) -> float:
    """Estimated wall time (s) of the protocol file's run (softbond._budget)."""
    from ..steady import steady_state

    dt = _common.as_option(dt, "dt (resolution, tau_w)", positive=True, finite=True)
    s = spec.slide_hold_slide
    if s is None:
        return protocol_seconds([(g.duration, g.V_hat) for g in spec.segments], spec.params, dt)
    re = s.reslide_duration
    if re is None:  # slide_hold_slide's default
        sigma0 = float(steady_state(s.V_hat, spec.params).sigma_hat)
        re = default_reslide_duration(sigma0, s.V_hat, spec.kappa)
    return series_seconds(s.V_hat, s.hold_times, re, spec.params, dt)


def run(args: argparse.Namespace) -> int:
    _common.check_files([("--out", args.out), ("--plot", args.plot),
                         ("--snapshots", args.snapshots),
                         ("--snapshot-plot", args.snapshot_plot)],
                        [("PROTOCOL.toml", args.protocol), *_common.param_inputs(args)])
    _common.check_output_path(args.out)
    _common.check_plot_path(args.plot)
    _common.check_output_path(args.snapshots, "--snapshots")
    _common.check_plot_path(args.snapshot_plot, "--snapshot-plot")
    wants = args.snapshots is not None or args.snapshot_plot is not None
    if wants and not args.snapshot_times:
        raise ParameterError("--snapshots and --snapshot-plot need --snapshot-times T [T ...]")
    exp, origin = _common.base_experiment(args)  # the protocol file, then the flags, over it
    spec = load_protocol(args.protocol, exp, origin=origin, flags=_common.catalog_flags(args))
    if args.snapshot_times and spec.slide_hold_slide is not None:
        raise ParameterError("--snapshot-times: a [slide_hold_slide] file runs many "
                             "simulations; snapshots are for a protocol of legs")
    opts = dict(spec.solver)
    if args.snapshot_times:
        opts["snapshot_times"] = args.snapshot_times
    if args.dt is not None:
        opts["dt"] = args.dt
    estimate = _estimate(spec, opts.get("dt", DEFAULT_DT))
    hours = estimate / 3600.0
    check_budget(estimate, 3600.0 * args.max_hours, f"{args.protocol}: this protocol",
                 f"--max-hours {math.ceil(hours) if hours < 1e6 else f'{hours * 1.01:.2g}'}")
    longer = f"--max-hours {args.max_hours * 10:.2g}"
    if estimate > 60 and not args.quiet:
        print(f"softbond: estimated run time about {format_seconds(estimate)}", file=sys.stderr)
    if args.method is not None:
        opts["method"] = args.method
    from .._progress import progress_callback

    with progress_callback(spec.total_time, unit="tau_w", enabled=not args.quiet) as bar:
        progress = limit_callback(3600.0 * args.max_hours, estimate,
                                  f"{args.protocol}: this protocol", longer, chain=bar)
        if spec.slide_hold_slide is not None:
            s = spec.slide_hold_slide
            result = slide_hold_slide(s.V_hat, s.hold_times, spec.params, kappa=spec.kappa,
                                      reslide_duration=s.reslide_duration, callback=progress,
                                      **opts)
        else:
            result = simulate(spec.segments, spec.params, kappa=spec.kappa,
                              initial=spec.initial, initial_V_hat=spec.initial_V_hat,
                              callback=progress, **opts)
    text = None
    if args.validity and spec.slide_hold_slide is None:
        from .._results import format_csv

        cols = result.columns()
        cols["eq5_ratio"] = result.eq5_ratio()
        text = format_csv(cols)
    figs = []
    if args.plot:
        from ..plotting import plot_hold_slide, plot_simulation

        fig = (plot_hold_slide(result) if spec.slide_hold_slide is not None
               else plot_simulation(result, time=args.time, system=getattr(
                   spec.experiment, "system", None)))
        figs.append((fig, args.plot))
    if args.snapshot_plot:
        from ..plotting import plot_snapshots

        figs.append((plot_snapshots(result), args.snapshot_plot))

    def write() -> None:  # the table first: a stdout gone leaves no snapshot file
        _common.emit_csv(text if text is not None else result, args.out)
        if args.snapshots:
            from .._results import format_csv

            _common.emit_csv(format_csv(result.snapshot_columns()), args.snapshots)

    _common.save_figures_then(figs, write)
    return 0
