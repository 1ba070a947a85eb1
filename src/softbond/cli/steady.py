"""``softbond steady``: the steady friction law σ̂0(V̂) and bond fractions."""

from __future__ import annotations

import argparse

import numpy as np

from ..errors import ParameterError
from ..steady import steady_state
from . import _common

#: most velocities of --v-range (one row each)
MAX_VELOCITIES = 10_000_000


def register(sub) -> None:
    p = sub.add_parser(
        "steady",
        help="steady sliding: friction stress and bond fractions against velocity",
        description="Steady sliding state of the strong bond model: CSV with columns "
                    "V_hat,sigma_hat,bonds,weak_bonds,strong_bonds (all dimensionless), "
                    "and V_m_per_s,sigma_Pa when physical scales are known (a physical "
                    "preset such as gelatin-5pct, a --params file, or --sigma-star and "
                    "--v-star).",
    )
    vg = p.add_mutually_exclusive_group(required=True)
    vg.add_argument("--v", nargs="+", type=_common.real, metavar="V",
                    help="dimensionless velocities V_hat (>= 0)")
    vg.add_argument("--v-range", nargs=3, metavar=("MIN", "MAX", "N"),
                    help="N log-spaced velocities from MIN to MAX (0 < MIN < MAX)")
    p.add_argument("--method", choices=("closed", "quadrature"), default="closed",
                   help="closed form (default) or direct quadrature of the survival function")
    _common.add_param_flags(p)
    _common.add_output_flags(p)
    p.set_defaults(func=run)


def velocities(args: argparse.Namespace) -> np.ndarray:
    if args.v is not None:
        return np.asarray(args.v, dtype=float)
    lo, hi, n = args.v_range
    try:
        lo, hi = float(lo), float(hi)
    except ValueError:
        raise ParameterError(f"--v-range needs MIN MAX N as numbers; got {args.v_range}") from None
    try:
        n = int(n)
    except ValueError:
        raise ParameterError(f"--v-range: N must be an integer; got {n!r}") from None
    if not (0 < lo < hi < np.inf) or not 2 <= n <= MAX_VELOCITIES:
        shown = n if len(str(n)) <= 20 else f"an integer of {len(str(n))} digits"
        raise ParameterError(f"--v-range needs 0 < MIN < MAX and N >= 2 (at most "
                             f"{MAX_VELOCITIES}); got {lo} {hi} {shown}")
    return np.logspace(np.log10(lo), np.log10(hi), n)


def run(args: argparse.Namespace) -> int:
    _common.check_files([("--out", args.out), ("--plot", args.plot)], _common.param_inputs(args))
    exp = _common.experiment_from_args(args)
    params, system = exp.params, exp.system
    _common.check_output_path(args.out)
    _common.check_plot_path(args.plot)
    result = steady_state(velocities(args), params, method=args.method)
    if args.plot:
        from ..plotting import plot_steady

        _common.save_figure(plot_steady(result, system=system), args.plot)
    if system is None:
        _common.emit_csv(result, args.out)
    else:
        from .._results import format_csv

        _common.emit_csv(format_csv(system.with_si_columns(result.columns())), args.out)
    return 0
