"""``softbond fit``: fit the model to measured relaxation or friction data."""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from . import _common

HELP = "fit the model to measured relaxation / steady friction data"
DESCRIPTION = """\
Fit the strong bond model to data files (CSV or whitespace text with a header such as 't
[s], sigma [kPa], sigma_err [kPa]'). Several files are fitted jointly with shared
parameters; prefix a file with 'steady:' or 'relaxation:' to override --kind for it. The
report goes to standard output. Scales in SI or with a unit: sigma_star (Pa), V_star
(m/s) or t_star (s), K_b (Pa/m).
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", nargs="+", metavar="DATA", help="data file(s)")
    p.add_argument("--kind", choices=("relaxation", "steady"), default="relaxation",
                   help="what the files hold (default: relaxation)")
    p.add_argument("--free", required=True, metavar="NAMES",
                   help="comma-separated parameters to fit, e.g. u_ws,t_wsw,sigma_star")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="fixed value, e.g. K_b=230e3 or 'K_b=230 kPa/m' (repeatable)")
    p.add_argument("--init", action="append", default=[], metavar="NAME=VALUE",
                   help="initial value of a free parameter (repeatable)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a free parameter, e.g. u_ws=1:10 (empty side: unbounded)")
    p.add_argument("--V0", action="append", default=None, metavar="VALUE",
                   help="pull velocity before the stop, e.g. '0.37 mm/s' (one for all files, or "
                        "one per relaxation file); default: the files' '# V0 = ...' comments")
    p.add_argument("--x-unit", default=None, metavar="UNIT",
                   help="unit of the first column (time or velocity), overriding the header")
    p.add_argument("--stress-unit", default=None, metavar="UNIT",
                   help="unit of the stress columns, overriding the header")
    p.add_argument("--starts", type=_common.positive_int, default=4, metavar="N",
                   help="local fits from different starting points (default 4)")
    p.add_argument("--seed", type=_common.nonnegative_int, default=0,
                   help="seed of the starting points / sampler (an integer >= 0)")
    p.add_argument("--engine", choices=("exact", "fast"), default=None,
                   help="deprecated: softbond has one relaxation engine, 'exact' "
                        "(softbond.relax's); 'fast' is an alias of it. Drop the option")
    p.add_argument("--out", metavar="FILE.json", default=None,
                   help="write the fit (all parameters, errors, statistics, curves) as JSON")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="draw data, fit and residuals (png, pdf or svg)")
    p.add_argument("--log-time", action="store_true", help="logarithmic time axis in the plot")
    p.add_argument("--profiles", metavar="FILE.png", default=None,
                   help="draw the profile likelihood of every free parameter")
    p.add_argument("--no-profile", action="store_true",
                   help="skip the profile-likelihood intervals (faster)")
    m = p.add_argument_group("posterior sampling (needs softbond[mcmc])")
    m.add_argument("--mcmc", action="store_true", help="also sample the posterior with emcee")
    m.add_argument("--steps", type=_common.positive_int, default=None, metavar="N",
                   help="MCMC steps per walker (default: until the chain is 50 "
                        "autocorrelation times long, at most --max-steps)")
    m.add_argument("--max-steps", type=_common.positive_int, default=20000, metavar="N",
                   help="cap of the automatic chain length (default 20000)")
    m.add_argument("--walkers", type=_common.positive_int, default=None, metavar="N",
                   help="MCMC walkers (default max(4 x free, 16))")
    m.add_argument("--corner", metavar="FILE.png", default=None,
                   help="corner plot of the posterior (with --mcmc)")
    m.add_argument("--quiet", "--no-progress", dest="no_progress", action="store_true",
                   help="no progress bars on stderr (reading a long file, the fit's model "
                        "evaluations, the sampler's steps)")
    _common.add_param_flags(p)


def _pairs(items: list[str], flag: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        for part in ([item] if "=" in item and item.count("=") == 1 else item.split(",")):
            name, sep, value = part.partition("=")
            name, value = name.strip(), value.strip()
            if not sep or not name or not value:
                raise ParameterError(f"{flag}: expected NAME=VALUE; got {part!r}")
            if name in out:
                raise ParameterError(f"{flag}: {name} given twice")
            out[name] = value
    return out


def _number_or_text(value: str):
    try:
        return float(value)
    except ValueError:
        return value


def _bounds(items: list[str]) -> dict[str, tuple[float | None, float | None]]:
    out = {}
    for name, text in _pairs(items, "--bounds").items():
        lo, sep, hi = text.partition(":")
        if not sep:
            raise ParameterError(f"--bounds: expected {name}=LO:HI; got {name}={text!r}")
        try:
            out[name] = (float(lo) if lo.strip() else None, float(hi) if hi.strip() else None)
        except ValueError:
            raise ParameterError(f"--bounds: {name}={text!r}: LO and HI must be numbers") \
                from None
    return out


def _read_all(args: argparse.Namespace):
    from ..inputs.data import read_data

    specs = []
    for item in args.data:
        kind = args.kind
        for k in ("steady", "relaxation"):
            if item.startswith(k + ":"):
                kind, item = k, item[len(k) + 1:]
        specs.append((kind, item))
    n_rel = sum(1 for k, _ in specs if k == "relaxation")
    v0s = args.V0
    if v0s is not None and len(v0s) not in (1, n_rel):
        raise ParameterError(f"--V0: give one value for all relaxation files or one per file "
                             f"({n_rel}); got {len(v0s)}")
    out, i = [], 0
    for kind, path in specs:
        v0 = None
        if kind == "relaxation" and v0s is not None:
            v0 = v0s[0] if len(v0s) == 1 else v0s[i]
            i += 1
        out.append(read_data(path, kind, x_unit=args.x_unit, stress_unit=args.stress_unit,
                             V0=v0, progress=not args.no_progress))
    return out


def _origin(args: argparse.Namespace) -> str:
    """Where the experiment's V0 came from, for the warning."""
    if getattr(args, "preset", None):
        return f" (--preset {args.preset})"
    if getattr(args, "params", None):
        return f" (--params {args.params})"
    return ""


def _data_path(item: str) -> str:
    for k in ("steady", "relaxation"):
        if item.startswith(k + ":"):
            return item[len(k) + 1:]
    return item


def run(args: argparse.Namespace) -> int:
    _common.check_files([("--out", args.out), ("--plot", args.plot), ("--corner", args.corner)],
                        [("DATA", _data_path(d)) for d in args.data] + _common.param_inputs(args))
    _common.check_output_path(args.out)
    _common.check_plot_path(args.plot)
    _common.check_plot_path(args.corner, "--corner")
    _common.check_plot_path(args.profiles, "--profiles")
    if args.profiles and args.no_profile:
        raise ParameterError("--profiles needs the profiles: drop --no-profile")
    if args.corner and not args.mcmc:
        raise ParameterError("--corner needs --mcmc")
    exp = _common.experiment_from_args(args)
    params = exp.params
    free = [f.strip() for f in args.free.split(",") if f.strip()]
    fixed = {k: _number_or_text(v) for k, v in _pairs(args.fix, "--fix").items()}
    init = {k: _number_or_text(v) for k, v in _pairs(args.init, "--init").items()}
    # scales from --params FILE / --preset / --sigma-star ... as defaults (initial values
    # of free scales, fixed values of the others); --fix and --init override them
    defaults: dict[str, float] = {}
    if exp.system is not None:
        defaults = {"sigma_star": exp.system.sigma_star, "V_star": exp.system.V_star}
        if exp.system.K_b is not None:
            defaults["K_b"] = exp.system.K_b
        given = set(free) | set(fixed) | set(init)
        if "t_star" in given:  # t* = sigma*/(K_b V*): derive whichever is not given
            defaults.pop("V_star" if "V_star" not in given else "K_b", None)
    clash = sorted(set(fixed) & set(free))
    if clash:
        raise ParameterError(f"--fix: {', '.join(clash)} also named in --free")
    not_free = sorted(set(init) - set(free))
    if not_free:
        raise ParameterError(f"--init: {', '.join(not_free)} not named in --free (use --fix)")
    datasets = _read_all(args)
    from ..fitting import fit
    # where each value came from, for the reports: flags, then the experiment's record
    sources = {n: f"the experiment{_origin(args)}" for n in defaults}
    for n in params.to_dict():
        src = exp.provenance(n)
        sources[n] = src if src != "default" else "default: the paper's base set"
    sources.update({n: "flag --fix" for n in fixed})
    sources.update({n: "flag --init" for n in init})
    sources["V0"] = f"the experiment{_origin(args)}"
    result = fit(datasets, free, params=params, values={**defaults, **fixed, **init},
                 V0=exp.V0, sources=sources,
                 bounds=_bounds(args.bounds), n_starts=args.starts, seed=args.seed,
                 sample=args.mcmc, n_steps=args.steps, max_steps=args.max_steps,
                 n_walkers=args.walkers, progress=not args.no_progress,
                 profile=not args.no_profile)
    figs = []
    if args.plot:
        from ..plotting import plot_fit

        figs.append((plot_fit(result, log_time=args.log_time), args.plot))
    if args.profiles:
        from ..plotting import plot_profiles

        figs.append((plot_profiles(result), args.profiles))
    if args.corner:
        from ..plotting import plot_corner

        figs.append((plot_corner(result), args.corner))

    def write() -> None:  # the report first: a stdout gone leaves no JSON file
        sys.stdout.write(result.report() + "\n")
        sys.stdout.flush()
        if args.out:
            result.to_json(args.out)

    _common.save_figures_then(figs, write)
    return 0
