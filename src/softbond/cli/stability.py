"""``softbond stability``: the critical stiffness of stick-slip κ_c(V̂) and the map."""

from __future__ import annotations

import argparse

import numpy as np

from .._results import format_csv
from ..linear_stability import stability
from . import _common
from .steady import velocities

HELP = "linear stability of steady sliding: critical stiffness kappa_c and onset frequency"
DESCRIPTION = """\
Linear stability of steady sliding in the time-dependent model (docs/model.md
section 7.1): steady sliding at V_hat on a block of stiffness
kappa = K_b/(M N0) = tau_w/t* is stable for kappa > kappa_c and starts to
stick-slip below it, oscillating at omega_c (per tau_w) at onset. CSV with
columns V_hat,sigma_hat,slope,kappa_c,omega_c,period_hat,crossings
(dimensionless; kappa_c = 0 and omega_c = nan where steady sliding is stable at
every stiffness), and V_m_per_s,sigma_Pa with physical scales, and
K_b_c_Pa_per_m,f_c_Hz when kappa is known (the gelatin-5pct preset). --plot
draws the stability map (and its SI twin, K_b against V, where kappa is known).
"""


def configure(p: argparse.ArgumentParser) -> None:
    _common.add_velocity_flags(p, "dimensionless steady sliding velocities V_hat (> 0)")
    p.add_argument("--kappa", type=_common.positive_finite, default=None, metavar="K",
                   help="a block stiffness kappa = K_b/(M N0) to judge: adds the column "
                        "stable (1 if kappa > kappa_c) and marks it on the map")
    _common.add_param_flags(p)
    _common.add_output_flags(p)


def run(args: argparse.Namespace) -> int:
    _common.check_table_outputs(args)
    exp = _common.experiment_from_args(args)
    result = stability(velocities(args), exp.params, system=exp.system)
    figs = [(result.plot(kappa=args.kappa), args.plot)] if args.plot else []
    cols = result.columns()
    if args.kappa is not None:
        cols["stable"] = np.atleast_1d(result.stable(args.kappa)).astype(np.int64)
    _common.save_figures_then(figs, lambda: _common.emit_csv(format_csv(cols), args.out))
    return 0
