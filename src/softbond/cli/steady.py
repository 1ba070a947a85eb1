"""``softbond steady``: the steady friction law σ̂0(V̂) and bond fractions."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..errors import ParameterError
from ..steady import steady_state
from . import _common

#: most velocities of --v-range (one row each)
MAX_VELOCITIES = 10_000_000


HELP = "steady sliding: friction stress and bond fractions against velocity"
DESCRIPTION = """\
Steady sliding state of the strong bond model: CSV with columns
V_hat,sigma_hat,bonds,weak_bonds,strong_bonds (all dimensionless), and
V_m_per_s,sigma_Pa when physical scales are known (a physical preset such as
gelatin-5pct, a --params file, or --sigma-star and --v-star).
"""


def configure(p: argparse.ArgumentParser) -> None:
    _common.add_velocity_flags(p, "dimensionless velocities V_hat (>= 0)")
    p.add_argument("--method", choices=("closed", "quadrature"), default="closed",
                   help="closed form (default) or direct quadrature of the survival function")
    _common.add_param_flags(p)
    _common.add_output_flags(p)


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
    # (np.logspace overflows for MAX near 1.8e308: exponentials clamped, ends exact)
    with np.errstate(over="ignore"):
        v = np.exp(np.linspace(math.log(lo), math.log(hi), n))
    v = np.clip(v, lo, hi)
    v[0], v[-1] = lo, hi
    return v


def run(args: argparse.Namespace) -> int:
    _common.check_table_outputs(args)
    exp = _common.experiment_from_args(args)
    result = steady_state(velocities(args), exp.params, method=args.method)
    _common.emit_table(result, args, exp.system, si=exp.system is not None)
    return 0
