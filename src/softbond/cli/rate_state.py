"""``softbond rate-state``: the RSF parameters implied by the bond population,
and slide-hold-slide healing."""

from __future__ import annotations

import argparse
import sys

from .._results import format_csv
from ..errors import ParameterError
from . import _common

#: The subcommand's name on the command line (the module is cli/rate_state.py).
NAME = "rate-state"

HELP = "rate-and-state A, B, D_c from full-model velocity steps; healing across kappa"
DESCRIPTION = """\
Run velocity steps (up and down by e and by 10, or --steps) of the full time-dependent
model from steady sliding at --V-hat with the block stiffness --kappa, and fit each with
rate-and-state friction (aging and slip state laws, the same spring). Writes a CSV, a row
per fit (step_ratio empty/nan: all steps together):
law,step_ratio,A,A_lo,A_hi,B,B_lo,B_hi,D_c,D_c_lo,D_c_hi,A_minus_B,steady_secant_slope,
critical_stiffness,rms (A, B dimensionless, D_c in k_BT/(lambda_w M), critical_stiffness
(B - A)/D_c in kappa's unit; _lo/_hi the 1-sigma profile intervals), with A_Pa, B_Pa,
D_c_m, critical_stiffness_Pa_per_m when the experiment has physical scales.
With --healing KAPPA [KAPPA ...]: slide-hold-slide peaks against the hold time for each
kappa, the healing rate per decade and the kappa below which there is no peak; a row per
(kappa, hold): kappa,hold_t_hat,peak_minus_steady,interior_peak,healing_rate,local_healing_rate
(to the next hold; the bond model's healing saturates after some 10-100 tau_w).
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--V-hat", dest="V_hat", type=_common.positive_finite, default=None,
                   metavar="V", help="sliding velocity before the steps (dimensionless); "
                                     "default the experiment's V0, else 1")
    p.add_argument("--kappa", type=_common.positive_finite, default=None, metavar="K",
                   help="block stiffness kappa = K_b/(M N0) of the steps (required unless "
                        "--healing)")
    p.add_argument("--steps", type=_common.positive_finite, nargs="+", default=None,
                   metavar="R", help="step factors V_after/V_before (default e 10 1/e 0.1)")
    p.add_argument("--laws", nargs="+", choices=("aging", "slip"), default=None,
                   help="state laws to fit (default both)")
    p.add_argument("--joint", action="store_true",
                   help="also fit all steps together (one A, B, D_c per law)")
    p.add_argument("--no-profiles", action="store_true",
                   help="skip the profile intervals (faster; the _lo/_hi columns are nan)")
    p.add_argument("--duration", type=_common.positive_finite, default=None, metavar="T",
                   help="run length of each step, tau_w")
    p.add_argument("--max-hours", type=_common.positive_real, default=1.0, metavar="H",
                   help="refuse velocity steps whose estimated run time is longer "
                        "(default 1; 'inf' allows any)")
    p.add_argument("--kappa-c", dest="kappa_c", type=_common.positive_finite, default=None,
                   metavar="K", help="the full model's critical stiffness at V_hat (adds "
                                     "critical_stiffness_over_kappa_c)")
    p.add_argument("--healing", type=_common.positive_finite, nargs="+", default=None,
                   metavar="KAPPA", help="healing mode: slide-hold-slide at these kappas")
    p.add_argument("--holds", type=_common.positive_finite, nargs="+", default=None,
                   metavar="T", help="hold times, tau_w (healing; default 10 30 100 300 1000)")
    p.add_argument("--no-threshold", action="store_true",
                   help="healing: do not search the no-peak threshold kappa")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    _common.add_param_flags(p)
    _common.add_output_flags(p)


def _progress(args):
    if args.quiet:
        return None

    def cb(done, total):
        print(f"\rsoftbond: {done}/{total}", end="" if done < total else "\n",
              file=sys.stderr, flush=True)
    return cb


def run(args: argparse.Namespace) -> int:
    _common.check_table_outputs(args)
    exp = _common.experiment_from_args(args)
    V = args.V_hat if args.V_hat is not None else (exp.V0_hat or 1.0)
    system = exp.system
    if args.healing is not None:
        from ..rsf import DEFAULT_HOLDS, healing

        result = healing(exp.params, V, args.healing,
                         hold_times=args.holds or DEFAULT_HOLDS,
                         threshold=not args.no_threshold, system=system,
                         callback=_progress(args))
        if result.threshold_kappa is not None and not args.quiet:
            lo, hi = result.threshold_bracket
            print(f"softbond: no re-slide peak below kappa = {result.threshold_kappa:.4g} "
                  f"(between {lo:.4g} and {hi:.4g})", file=sys.stderr)
    else:
        if args.kappa is None:
            raise ParameterError("--kappa is required for velocity steps (the block "
                                 "stiffness K_b/(M N0)); or give --healing KAPPA ...")
        from .._budget import check_budget, protocol_seconds
        from ..dynamics import DEFAULT_DT
        from ..rsf import DEFAULT_STEPS, rate_state

        if args.duration is not None:  # (the default durations are the model's own scales)
            estimate = protocol_seconds([(args.duration, V * r) for r in
                                         (args.steps or DEFAULT_STEPS)], exp.params, DEFAULT_DT)
            check_budget(estimate, 3600.0 * args.max_hours, "rate-state: these velocity "
                         "steps", "--max-hours (or a shorter --duration)")
        result = rate_state(exp.params, V, args.kappa, steps=args.steps or DEFAULT_STEPS,
                            laws=args.laws or ("aging", "slip"), joint=args.joint,
                            duration=args.duration, system=system, kappa_c=args.kappa_c,
                            profiles=not args.no_profiles, callback=_progress(args))
        if not args.quiet:
            print(f"softbond: {result.regime} at V_hat = {V:g} (V dsigma0/dV = "
                  f"{result.steady_log_slope:.4g}); better state law: {result.better_law}",
                  file=sys.stderr)
    figs = [(result.plot(), args.plot)] if args.plot else []
    _common.save_figures_then(
        figs, lambda: _common.emit_csv(format_csv(result.columns()), args.out))
    return 0
