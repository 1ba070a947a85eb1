"""``softbond presets``: the built-in parameter sets, dimensionless and physical."""

from __future__ import annotations

import argparse
import json

from .._results import jsonable
from ..errors import ParameterError
from ..inputs.experiments import EXPERIMENTS, Experiment, experiment
from . import _common

HELP = "list the built-in parameter sets (dimensionless and physical)"
DESCRIPTION = """\
List the built-in parameter sets: the dimensionless bond parameters with their pulling
velocity V0_hat, and for physical presets the scales sigma*, V*, K_b, t*, the pulling
velocity V0 in m/s, the molecular estimates and their consistency with the scales.
--format toml prints a parameter file for one preset, to edit and read back with
--params.
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", default=None, metavar="NAME",
                   help="show only this preset")
    p.add_argument("--format", choices=("text", "json", "toml"), default="text",
                   help="text (default), json, or toml (a parameter file; needs NAME)")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="write here (default: standard output)")


def _text(exp: Experiment) -> list[str]:
    p = exp.params
    vals = ", ".join(f"{k} = {v:g}" for k, v in p.to_dict().items())
    lines = [f"{exp.name}: {exp.note}", f"  bonds: {vals}"]
    if exp.V0_hat is not None:
        lines.append(f"  V0_hat = {exp.V0_hat:.6g}")
    s = exp.system
    if s is not None:
        how = "fitted" if s.origin == "scales" else "from molecular values"
        sc = f"  scales ({how}): sigma_star = {s.sigma_star:.6g} Pa, " \
             f"V_star = {s.V_star:.6g} m/s"
        if s.K_b is not None:
            sc += f", K_b = {s.K_b:.6g} Pa/m"
        lines.append(sc)
        derived = []
        if s.K_b is not None:
            derived.append(f"t_star = {s.t_star:.6g} s")
            derived.append(f"length_star = {s.length_star:.6g} m")
        if s.has_kappa:
            derived.append(f"kappa = {s.kappa:.6g}")
        if exp.V0 is not None:
            derived.append(f"V0 = {exp.V0:.6g} m/s")
        if derived:
            lines.append("  derived: " + ", ".join(derived))
        if s.molecular is not None:
            mol = ", ".join(f"{k} = {v:.6g}" for k, v in s.molecular.to_dict().items())
            lines.append(f"  molecular (SI): {mol}")
            report = exp.consistency(warn=False)
            if report.checks:
                lines.append("  consistency:")
                lines += [f"    {c.message}" for c in report.checks]
    return lines


def run(args: argparse.Namespace) -> int:
    _common.check_output_path(args.out)
    if args.name is not None:
        exps = {args.name: experiment(args.name)}
    else:
        exps = dict(EXPERIMENTS)
    if args.format == "toml":
        if args.name is None:
            raise ParameterError("--format toml needs a preset NAME "
                                 f"({', '.join(EXPERIMENTS)})")
        from ..inputs.config import dumps_config

        text = dumps_config(exps[args.name])
    elif args.format == "json":
        data = {}
        for name, exp in exps.items():
            d = exp.to_dict()
            if exp.system is not None:
                d["consistency"] = exp.consistency(warn=False).to_dict()
            data[name] = d
        text = json.dumps(jsonable(data), indent=1) + "\n"
    else:
        dimless = [e for e in exps.values() if e.system is None]
        physical = [e for e in exps.values() if e.system is not None]
        lines: list[str] = []
        if dimless:
            lines.append("Dimensionless presets (--preset NAME):")
            for e in dimless:
                lines += _text(e)
        if physical:
            if lines:
                lines.append("")
            lines.append("Physical presets (--preset NAME; also give the scales, "
                         "adding columns in SI units):")
            for e in physical:
                lines += _text(e)
        text = "\n".join(lines) + "\n"
    _common.emit_csv(text, args.out)
    return 0
