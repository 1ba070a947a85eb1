"""``softbond relax``: quasi-steady stress relaxation after the puller stops."""

from __future__ import annotations

import argparse
import sys

from ..relaxation import relax
from . import _common

#: exit status when the relaxation ends early (runaway, impasse)
EXIT_EARLY_END = 3


def register(sub) -> None:
    p = sub.add_parser(
        "relax",
        help="stress relaxation after the puller stops (quasi-steady, Eqs 43-45)",
        description="Quasi-steady relaxation: CSV with columns "
                    "t_hat,sigma_hat,V_hat,bonds,strong_bonds (dimensionless). A relaxation "
                    "that ends early (runaway, impasse) writes what it has, says why on "
                    "stderr and exits 3.",
    )
    p.add_argument("--v0", type=_common.real, default=None, metavar="V0",
                   help="pulling velocity before the stop, V0/V* (dimensionless, > 0)")
    p.add_argument("--t-end", type=_common.real, default=None, metavar="T",
                   help="last output time t/t* (default max(50, 10c))")
    p.add_argument("--n", type=_common.positive_int, default=1000, metavar="N",
                   help="number of output times (default 1000)")
    _common.add_param_flags(p)
    _common.add_output_flags(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = _common.params_from_args(args)
    _common.check_output_path(args.out)
    _common.check_plot_path(args.plot)
    if args.v0 is None:
        from ..errors import ParameterError

        raise ParameterError("--v0 (pulling velocity V0/V*) is required")
    result = relax(args.v0, params, t_end=args.t_end, n=max(args.n, 2))
    if args.plot:
        from ..plotting import plot_relaxation

        _common.save_figure(plot_relaxation(result), args.plot)
    _common.emit_csv(result, args.out)
    if result.ended_early:
        print(f"softbond: {result.message}", file=sys.stderr)
        return EXIT_EARLY_END
    return 0
