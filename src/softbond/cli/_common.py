"""Argument groups and output helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..errors import ParameterError
from ..params import StrongBondParams, preset, preset_names

#: flag name -> StrongBondParams field
PARAM_FLAGS = {
    "u_w": "--u-w",
    "u_ws": "--u-ws",
    "t_wsw": "--t-wsw",
    "tau_ws": "--tau-ws",
    "lambda_ws": "--lambda-ws",
    "gamma_hat": "--gamma-hat",
}


def real(text: str) -> float:
    """argparse type: a finite or infinite real number (not NaN)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if math.isnan(v):
        raise argparse.ArgumentTypeError("NaN is not allowed")
    return v


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1; got {v}")
    return v


def add_param_flags(parser: argparse.ArgumentParser) -> None:
    """--preset NAME and one flag per dimensionless parameter."""
    g = parser.add_argument_group("model parameters (dimensionless)")
    g.add_argument("--preset", metavar="NAME", default=None,
                   help=f"start from a named parameter set ({', '.join(preset_names())}); "
                        "default: base")
    for field, flag in PARAM_FLAGS.items():
        g.add_argument(flag, dest=field, type=real, default=None, metavar="X",
                       help=StrongBondParams.describe(field))


def params_from_args(args: argparse.Namespace) -> StrongBondParams:
    """The parameter set the flags describe: preset, then individual flags."""
    name = getattr(args, "preset", None)
    base = preset(name) if name else StrongBondParams()
    changes = {f: getattr(args, f) for f in PARAM_FLAGS if getattr(args, f, None) is not None}
    return base.replace(_source="parameter", **changes) if changes else base


def add_output_flags(parser: argparse.ArgumentParser, *, plot: bool = True) -> None:
    parser.add_argument("--out", metavar="FILE", default=None,
                        help="write the CSV here (default: standard output)")
    if plot:
        parser.add_argument("--plot", metavar="FILE.png", default=None,
                            help="also draw a plot to this file (png, pdf or svg)")


def check_output_path(path: str | None, what: str = "--out") -> None:
    """Refuse an output path whose directory does not exist, before any work."""
    if path is None:
        return
    parent = Path(path).parent
    if not parent.exists() if str(parent) else False:
        raise ParameterError(f"{what}: directory {str(parent)!r} does not exist")
    if Path(path).is_dir():
        raise ParameterError(f"{what}: {path!r} is a directory, not a file")


def check_plot_path(path: str | None) -> None:
    if path is None:
        return
    check_output_path(path, "--plot")
    if Path(path).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ParameterError(f"--plot: {path!r} must end in .png, .pdf or .svg")


def emit_csv(result_or_text, out: str | None) -> None:
    """Write CSV text (or a result's CSV) to *out* atomically, or to stdout."""
    text = result_or_text if isinstance(result_or_text, str) else result_or_text.to_csv()
    if out is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        from .._io import atomic_write

        with atomic_write(out) as fh:
            fh.write(text)


def save_figure(fig, path: str) -> None:
    """Save a matplotlib Figure atomically."""
    from .._io import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, bbox_inches="tight", format=Path(path).suffix[1:].lower())
