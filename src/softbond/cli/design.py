"""``softbond design``: what a set of experiments determines, and which to run next."""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from . import _common

HELP = "identifiability of planned or measured experiments; the next experiment to run"
DESCRIPTION = """\
For planned experiments (relaxations after stops from --relaxation V0, steady curves
over --steady VMIN:VMAX) and/or measured data files (--data, with an uncertainty
column), at the parameter guess of the preset or --params file (override with --set):
the predicted standard errors of a joint fit (Fisher information), the combinations the
data determine, the profiles of the noise-free data, and the candidate next experiment
that shrinks the worst-determined combination most.
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--free", required=True, metavar="NAMES",
                   help="comma-separated parameters a fit would adjust")
    p.add_argument("--relaxation", action="append", default=[], metavar="V0",
                   help="a planned relaxation after a stop from V0, e.g. '0.37 mm/s' "
                        "(repeatable; default: the preset's V0)")
    p.add_argument("--steady", action="append", default=[], metavar="VMIN:VMAX",
                   help="a planned steady friction curve, velocities in m/s (repeatable)")
    p.add_argument("--data", action="append", default=[], metavar="FILE",
                   help="a measured data file (prefix 'steady:' for a friction curve)")
    p.add_argument("--points", type=_common.positive_int, default=300, metavar="N",
                   help="points per planned relaxation (default 300; 60 per steady curve)")
    p.add_argument("--t-end", default="300 s", metavar="TIME",
                   help="length of a planned relaxation record (default '300 s')")
    p.add_argument("--noise", default="3 Pa", metavar="STRESS",
                   help="absolute stress uncertainty of each point (default '3 Pa')")
    p.add_argument("--rel-noise", type=_common.positive_finite, default=None, metavar="FRAC",
                   help="add a relative uncertainty (mixed error model), e.g. 0.01")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="guess of a parameter, e.g. 'sigma_star=1.8 kPa' (repeatable)")
    p.add_argument("--no-profile", action="store_true", help="skip the profiles (faster)")
    p.add_argument("--out", metavar="FILE.json", default=None, help="also write JSON")
    _common.add_param_flags(p)


def _plan(args: argparse.Namespace, V0_default: float | None):
    from ..fitting import design as D
    from ..inputs._pint import to_si
    from ..inputs.data import read_data

    noise = to_si(args.noise, "stress", "--noise")
    t_end = to_si(args.t_end, "time", "--t-end")
    rel = args.rel_noise or 0.0
    if not noise > 0 or not t_end > 0:
        raise ParameterError("--noise and --t-end must be > 0")
    plan = []
    for item in args.data:
        kind = "steady" if item.startswith("steady:") else "relaxation"
        path = item.split(":", 1)[1] if item.startswith(("steady:", "relaxation:")) else item
        plan.append(D.from_data(read_data(path, kind)))
    for v in args.relaxation:
        plan.append(D.relaxation(to_si(v, "velocity", "--relaxation"), t_end, args.points,
                                 noise, rel))
    for item in args.steady:
        lo, sep, hi = item.partition(":")
        try:
            vlo, vhi = float(lo), float(hi)
        except ValueError:
            raise ParameterError(f"--steady: expected VMIN:VMAX in m/s; got {item!r}") from None
        if not sep:
            raise ParameterError(f"--steady: expected VMIN:VMAX in m/s; got {item!r}")
        plan.append(D.steady(vlo, vhi, 60, noise, rel))
    if not plan:
        if V0_default is None:
            raise ParameterError("give --relaxation V0, --steady or --data (the preset has no V0)")
        plan.append(D.relaxation(V0_default, t_end, args.points, noise, rel))
    return plan


def run(args: argparse.Namespace) -> int:
    from .fit import _number_or_text, _pairs

    _common.check_output_path(args.out)
    exp = _common.experiment_from_args(args)
    if exp.system is None:
        raise ParameterError("design needs physical scales: --preset gelatin-5pct, a --params "
                             "file with [system], or --sigma-star/--V-star/--K-b")
    from ..fitting.design import design

    guess = {k: _number_or_text(v) for k, v in _pairs(args.set, "--set").items()}
    result = design(_plan(args, exp.V0), args.free, values=guess, params=exp,
                    profile=not args.no_profile)
    if args.out:
        import json

        from .._io import atomic_write

        with atomic_write(args.out) as fh:
            fh.write(json.dumps(result.to_dict(), indent=1))
    sys.stdout.write(result.report() + "\n")
    sys.stdout.flush()
    return 0
