"""``softbond sweep``: the model over a grid of parameters, on dask.distributed."""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys

from ..errors import ParameterError
from . import _common

#: the largest sweep run without --allow-long: points, and estimated CPU hours
MAX_POINTS, MAX_HOURS = 10**7, 1.0


def _assignment(text: str) -> tuple[str, float]:
    name, eq, value = text.partition("=")
    if not eq or not name.strip():
        raise argparse.ArgumentTypeError(f"expected DIM=VALUE; got {text!r}")
    return name.strip(), _common.real(value)


HELP = "parameter sweep from a TOML spec to netCDF, on dask (local or a cluster)"
DESCRIPTION = """\
Evaluate the quantities a TOML spec names (steady stress and bond fractions, relaxation
summaries, slide-hold-slide re-slide peaks) over its grid and write an xarray Dataset to
netCDF. By default a LocalCluster with one worker process per core runs the chunks;
--scheduler uses a running cluster. Finished chunks are kept in OUT.parts/ so that an
interrupted sweep, run again with the same command, continues where it stopped. Runaway
points are data (the 'event' variable), not errors.
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC.toml", help="sweep specification (TOML)")
    p.add_argument("--out", metavar="FILE.nc", required=True,
                   help="netCDF file to write (atomically, when every chunk is done)")
    g = p.add_argument_group("execution")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="address of a running dask scheduler (default: start a LocalCluster)")
    g.add_argument("--timeout", type=_common.positive_finite, default=20.0, metavar="S",
                   help="seconds to wait when connecting to --scheduler (default 20, at "
                        "most 3600)")
    g.add_argument("--worker-wait", type=_common.positive_finite, default=60.0, metavar="S",
                   help="seconds to wait while the cluster has no worker before stopping, "
                        "keeping the finished chunks (default 60)")
    g.add_argument("--allow-long", action="store_true",
                   help=f"run a sweep estimated at more than {MAX_POINTS:.0e} points or "
                        f"{MAX_HOURS:g} hour of CPU time (refused otherwise)")
    g.add_argument("--workers", type=_common.nonnegative_int, default=None, metavar="N",
                   help="worker processes of the LocalCluster (default: one per core); 0: "
                        "no cluster, the chunks computed one after another in this process")
    g.add_argument("--fresh", action="store_true",
                   help="discard chunks left in OUT.parts/ by an earlier run and start over")
    g.add_argument("--keep-parts", action="store_true",
                   help="keep OUT.parts/ after the netCDF file is written")
    g.add_argument("--quiet", "--no-progress", dest="no_progress", action="store_true",
                   help="no progress bar on stderr")
    g = p.add_argument_group("heat map")
    g.add_argument("--plot", metavar="FILE.png", default=None,
                   help="draw a heat map of a 2-D slice to this file (png, pdf or svg)")
    g.add_argument("--plot-var", metavar="NAME", default=None,
                   help="variable to draw (default: the spec's [plot] table, else the first)")
    g.add_argument("--plot-x", metavar="DIM", default=None, help="horizontal dimension")
    g.add_argument("--plot-y", metavar="DIM", default=None, help="vertical dimension")
    g.add_argument("--plot-at", metavar="DIM=VALUE", type=_assignment, action="append",
                   default=[], help="value of another dimension (nearest; repeatable)")


def run(args: argparse.Namespace) -> int:
    from .. import sweep as sw

    _common.check_output_path(args.out)
    _common.check_plot_path(args.plot)
    # the parts directory is the sweep's: an input or a plot in it would go with it
    sw.check_outside_parts(args.out, {"SPEC.toml": args.spec, "--plot": args.plot})
    spec = sw.load_spec(args.spec)
    # TODO(coordinator): the one output-vs-input checker of the cliguard branch
    sw.check_distinct_files({"SPEC.toml": args.spec}, {"--out": args.out, "--plot": args.plot})
    if args.scheduler is not None and args.workers is not None:
        raise ParameterError("--workers sets the size of the LocalCluster; it cannot be "
                             "used with --scheduler")
    if args.scheduler is not None:
        sw.scheduler_address(args.scheduler)  # refused before any work
    if args.timeout > sw.MAX_CONNECT_TIMEOUT:
        raise ParameterError(f"--timeout must be at most {sw.MAX_CONNECT_TIMEOUT:g} s; got "
                             f"{args.timeout:g}")
    if args.worker_wait > 1e5:
        raise ParameterError(f"--worker-wait must be at most 1e5 s; got {args.worker_wait:g}")
    _check_cost(spec, args)
    plot = None
    if args.plot:
        plot = sw.plot_options(spec, sw.plot_table(spec), variable=args.plot_var,
                               x=args.plot_x, y=args.plot_y, select=dict(args.plot_at))
    job = sw.SweepRun(spec, args.out, fresh=args.fresh, worker_wait=args.worker_wait)
    if not args.fresh and job.is_up_to_date():
        print(f"softbond: {args.out} is up to date (spec hash {spec.hash[:12]})",
              file=sys.stderr)
        job.tidy(keep_parts=args.keep_parts)
        ds = sw.open_result(args.out)
    else:
        ds = _compute(job, args)
    if plot is not None:
        from ..plotting import plot_sweep_map

        fig = plot_sweep_map(ds, plot.variable, plot.x, plot.y, select=plot.select)
        _common.save_figure(fig, args.plot)
    line = f"softbond: {spec.n_points} points in {spec.n_chunks} chunks -> {args.out}"
    if "n_completed" in ds.attrs:
        counts = ", ".join(f"{n} {ds.attrs[f'n_{n}']}" for n in sw.EVENT_CODES
                           if f"n_{n}" in ds.attrs)
        line += f"; events: {counts}"
    if "n_reslide_completed" in ds.attrs:
        counts = ", ".join(f"{n} {ds.attrs[f'n_reslide_{n}']}" for n in sw.RESLIDE_EVENT_CODES
                           if f"n_reslide_{n}" in ds.attrs)
        line += f"; re-slide: {counts}"
    print(line, file=sys.stderr)
    if ds.attrs.get("solver_errors"):
        print(f"softbond: solver errors (first few, by flat index):\n"
              f"{ds.attrs['solver_errors']}", file=sys.stderr)
    return 0


def _cost_text(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.2g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


def _check_cost(spec, args: argparse.Namespace) -> None:
    """Refuse, before any work, a sweep beyond MAX_POINTS or MAX_HOURS (unless allowed)."""
    from .. import sweep as sw

    seconds = sw.estimate_seconds(spec)
    args.estimate = seconds
    if args.allow_long:
        return
    if spec.n_points > MAX_POINTS or seconds > MAX_HOURS * 3600:
        raise ParameterError(
            f"this sweep has {spec.n_points:.3g} points, estimated at {_cost_text(seconds)} "
            f"of CPU time on one core (limit: {MAX_POINTS:.0e} points, {MAX_HOURS:g} h); "
            "pass --allow-long to run it anyway, or make the grid coarser")


def _compute(job, args: argparse.Namespace):
    from tqdm import tqdm

    from .. import sweep as sw

    # Ctrl-C tears the cluster down mid-flight; distributed and tornado log the
    # aborted callbacks with tracebacks, which are noise to the user
    for name in ("distributed", "distributed.client", "distributed.worker",
                 "distributed.scheduler", "distributed.nanny", "distributed.core",
                 "tornado", "tornado.application", "tornado.general", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    spec = job.spec
    done = set() if args.fresh else job.done_chunks()
    initial = sum(b - a for a, b in map(spec.chunk_bounds, done))
    estimate = getattr(args, "estimate", None)
    bar = tqdm(total=spec.n_points, initial=initial, unit="pt", file=sys.stderr,
               disable=args.no_progress, dynamic_ncols=True, desc="sweep",
               postfix=None if estimate is None else f"estimated {_cost_text(estimate)} CPU")
    try:
        with (contextlib.nullcontext() if args.workers == 0 else
              sw.open_client(args.scheduler, args.workers, timeout=args.timeout)) as client:
            for ev in job.iter_run(client):
                bar.update(ev.n_points)
    except KeyboardInterrupt:
        bar.close()
        print(f"softbond: {len(job.done_chunks())} of {spec.n_chunks} chunks are kept in "
              f"{job.parts}; run the same command again to continue", file=sys.stderr)
        raise
    finally:
        bar.close()
    return job.assemble(keep_parts=args.keep_parts)
