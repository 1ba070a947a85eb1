"""``softbond relax``: quasi-steady stress relaxation after the puller stops."""

from __future__ import annotations

import argparse
import sys

from ..relaxation import relax
from . import _common

#: exit status when the relaxation ends early (runaway; impasse with --at-fold stop)
EXIT_EARLY_END = 3


HELP = "stress relaxation after the puller stops (quasi-steady, Eqs 43-45)"
DESCRIPTION = """\
Quasi-steady relaxation: CSV with columns
t_hat,sigma_hat,V_hat,bonds,strong_bonds,branch (dimensionless; branch counts the jumps
of the creep velocity at folds of the steady law before each row). A curve that passes a
fold jumps to the slow branch and goes on (exit 0, one line on stderr says where). A
relaxation that ends early (runaway; impasse with --at-fold stop) writes what it has,
says why on stderr and exits 3.
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--v0", default=None, metavar="V0",
                   help="pulling velocity before the stop: V0/V* (dimensionless, > 0), or a "
                        "velocity with a unit ('0.37 mm/s') when physical scales are known; "
                        "default: the preset's or parameter file's V0")
    p.add_argument("--t-end", default=None, metavar="T",
                   help="last output time: t/t* (dimensionless), or a time with a unit "
                        "('60 s') when physical scales are known; default max(50, 10c)")
    p.add_argument("--n", type=_common.positive_int, default=1000, metavar="N",
                   help="number of output times (default 1000; each jump adds a row on "
                        "either side of it)")
    p.add_argument("--at-fold", choices=("jump", "stop"), default="jump",
                   help="at a fold of the steady law (a local minimum of sigma0 reached on "
                        "the way down): jump at constant stress to the slow branch and go on "
                        "(default), or stop there (an impasse, exit 3)")
    _common.add_param_flags(p)
    _common.add_output_flags(p)


def _v0_hat(text: str | None, system, default: float | None) -> float:
    from ..errors import ParameterError
    from ..inputs._pint import to_si

    if text is None:
        if default is None:
            raise ParameterError("--v0 (pulling velocity V0/V*) is required: no preset or "
                                 "parameter file gives V0")
        return default
    try:
        return float(text)
    except ValueError:
        pass
    if system is None:
        raise ParameterError(f"--v0 {text!r}: a velocity with a unit needs physical scales "
                             "(--params FILE, --preset gelatin-5pct, or --sigma-star/--v-star)")
    return float(system.velocity_to_hat(to_si(text, "velocity", "--v0")))


def _t_end_hat(text: str | None, system) -> float | None:
    from ..errors import ParameterError
    from ..inputs._pint import to_si

    if text is None:
        return None
    try:
        return _common.real(text)
    except argparse.ArgumentTypeError as exc:
        if "NaN" in str(exc):
            raise ParameterError(f"--t-end: {exc}") from None
    if system is None or system.K_b is None:
        raise ParameterError(f"--t-end {text!r}: a time with a unit needs physical scales "
                             "with K_b (--params FILE, --preset gelatin-5pct, or --sigma-star, "
                             "--v-star and --k-b)")
    return float(system.time_to_hat(to_si(text, "time", "--t-end")))


def run(args: argparse.Namespace) -> int:
    _common.check_table_outputs(args)
    exp = _common.experiment_from_args(args)
    system = exp.system
    result = relax(_v0_hat(args.v0, system, exp.V0_hat), exp.params,
                   t_end=_t_end_hat(args.t_end, system), n=max(args.n, 2), at_fold=args.at_fold)
    _common.emit_table(result, args, system, si=system is not None and system.K_b is not None)
    if result.ended_early:
        print(f"softbond: {result.message}", file=sys.stderr)
        return EXIT_EARLY_END
    if result.jumps:
        parts = "; ".join(f"V_hat {j.V_before:.6g} -> {j.V_after:.6g} at t_hat = {j.t_hat:.6g}"
                          for j in result.jumps)
        n = len(result.jumps)
        print(f"softbond: note: the relaxation passes {n} fold{'s' if n > 1 else ''} of the "
              f"steady law; the creep velocity jumps at constant stress ({parts}); CSV column "
              "'branch' says which side each row is on", file=sys.stderr)
    return 0
