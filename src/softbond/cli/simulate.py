"""``softbond simulate``: the time-dependent model through a protocol file."""

from __future__ import annotations

import argparse

from ..dynamics import simulate, slide_hold_slide
from ..errors import ParameterError
from ..protocol import load_protocol
from . import _common


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="time-dependent bond population (no quasi-steady approximation) through a "
             "protocol of slides and holds",
        description="Integrate the strong bond model's population balance (Eq 3) coupled to "
                    "the block through the legs of PROTOCOL.toml (format: README, section "
                    "'Protocol files'). Writes a CSV with columns t_hat,t_relax,sigma_hat,"
                    "V_hat,puller_V_hat,x_hat,bonds,weak_bonds,strong_bonds,births,ruptures,"
                    "segment (t_hat in tau_w, t_relax = kappa t_hat); for a [slide_hold_slide] "
                    "file one row per hold: hold_t_hat,hold_t_relax,peak_sigma_hat,"
                    "peak_minus_steady,... All values dimensionless.",
    )
    p.add_argument("protocol", metavar="PROTOCOL.toml", help="the protocol file")
    p.add_argument("--dt", type=_common.real, default=None, metavar="DT",
                   help="resolution (overrides [solver] dt; error ~ dt^2)")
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
    _common.add_output_flags(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    _common.check_output_path(args.out)
    _common.check_plot_path(args.plot)
    _common.check_output_path(args.snapshots, "--snapshots")
    _common.check_plot_path(args.snapshot_plot, "--snapshot-plot")
    wants = args.snapshots is not None or args.snapshot_plot is not None
    if wants and not args.snapshot_times:
        raise ParameterError("--snapshots and --snapshot-plot need --snapshot-times T [T ...]")
    spec = load_protocol(args.protocol)
    if args.snapshot_times and spec.slide_hold_slide is not None:
        raise ParameterError("--snapshot-times: a [slide_hold_slide] file runs many "
                             "simulations; snapshots are for a protocol of legs")
    opts = dict(spec.solver)
    if args.snapshot_times:
        opts["snapshot_times"] = args.snapshot_times
    if args.dt is not None:
        opts["dt"] = args.dt
    from .._progress import progress_callback

    with progress_callback(spec.total_time, unit="tau_w", enabled=not args.quiet) as progress:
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
    if args.plot:
        from ..plotting import plot_hold_slide, plot_simulation

        fig = (plot_hold_slide(result) if spec.slide_hold_slide is not None
               else plot_simulation(result, time=args.time))
        _common.save_figure(fig, args.plot)
    if args.snapshot_plot:
        from ..plotting import plot_snapshots

        _common.save_figure(plot_snapshots(result), args.snapshot_plot)
    if args.snapshots:
        from .._results import format_csv

        _common.emit_csv(format_csv(result.snapshot_columns()), args.snapshots)
    _common.emit_csv(text if text is not None else result, args.out)
    return 0
