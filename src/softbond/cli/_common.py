"""Argument groups and output helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from pathlib import Path

from ..errors import ParameterError
from ..inputs.catalog import quantities
from ..inputs.experiments import Experiment, experiment_names


def real(text: str) -> float:
    """argparse type: a finite or infinite real number (not NaN)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if math.isnan(v):
        raise argparse.ArgumentTypeError("NaN is not allowed")
    return v


#: largest integer an option takes (counts, seeds): far beyond any sensible run, and
#: a float still represents it exactly
MAX_INT = 10**15


def _int_at_least(text: str, lowest: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < lowest:
        raise argparse.ArgumentTypeError(f"must be >= {lowest}; got {v}")
    if v > MAX_INT:
        shown = str(v) if len(str(v)) <= 20 else f"an integer of {len(str(v))} digits"
        raise argparse.ArgumentTypeError(f"must be <= {MAX_INT:.0e}; got {shown}")
    return v


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _int_at_least(text, 0)


def positive_finite(text: str) -> float:
    """argparse type: a finite real number > 0."""
    v = real(text)
    if not 0 < v < math.inf:
        raise argparse.ArgumentTypeError(f"must be finite and > 0; got {text!r}")
    return v


def positive_real(text: str) -> float:
    """argparse type: a real number > 0 (inf allowed)."""
    v = real(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0; got {text!r}")
    return v


def as_option(value, option: str, **ranges) -> float:
    """A number from a file or a flag checked by the one argument checker,
    the message naming the option (see softbond._checks.as_real)."""
    from .._checks import as_real

    return as_real(value, option, **ranges)


def _flag_type(q):
    """argparse type of a catalog row's flag: the syntax only (a number, an
    integer, a value with a unit); the range is checked once, by the row,
    where the experiment is built."""
    if q.group == "system":
        def physical(text: str) -> float:
            from ..inputs._pint import to_si

            text = text.strip()
            try:
                v = float(text)  # a bare number is taken to be SI
            except ValueError:
                v = text
            try:
                return to_si(v, q.dimension, q.flag)
            except ParameterError as exc:
                raise argparse.ArgumentTypeError(exc.reason) from None
        return physical

    def parse(text: str):
        try:
            return q.parse(text)
        except ValueError:
            what = {"integer": "an integer", "real": "a number"}.get(q.kind, "a value")
            raise argparse.ArgumentTypeError(f"not {what}: {text!r}") from None
    parse.__name__ = q.kind  # argparse's "invalid <type> value" message
    return parse


def _add_catalog_flags(group, rows) -> None:
    for q in rows:
        group.add_argument(q.flag, dest=q.name, type=_flag_type(q), default=None,
                           metavar="Q" if q.group == "system" else (
                               "{" + ",".join(q.choices) + "}" if q.choices else "X"),
                           help=q.help)


def add_param_flags(parser: argparse.ArgumentParser, *, kappa: bool = False,
                    title: str = "model parameters (dimensionless)",
                    description: str | None = None,
                    params_help: str = "read parameters from a TOML file with units (see "
                                       "docs/tour.md); the flags below override it",
                    default: str = "the file's preset, else base") -> None:
    """--params FILE, --preset NAME and a flag per catalog quantity: the bond
    parameters, the physical scales (--sigma-star, --v-star, --k-b) and, with
    *kappa* (commands that run the time-dependent model), the run's
    quantities but V̂0 (--kappa; V0 has its own flags, which take a unit)."""
    g = parser.add_argument_group(title, description)
    add_experiment_flags(g, params_help=params_help, default=default)
    _add_catalog_flags(g, quantities("bonds"))
    if kappa:
        _add_catalog_flags(g, [q for q in quantities("experiment") if q.name != "V0_hat"])
    ph = parser.add_argument_group("physical scales (a value with a unit; SI if none)")
    _add_catalog_flags(ph, quantities("system"))


def add_experiment_flags(group, *, params_help: str,
                         default: str = "the file's preset, else base") -> None:
    """--params FILE and --preset NAME (the one preset registry's names)."""
    group.add_argument("--params", metavar="FILE", default=None, help=params_help)
    group.add_argument("--preset", metavar="NAME", default=None,
                       help=f"start from a named parameter set "
                            f"({', '.join(experiment_names())}; gelatin-5pct also sets "
                            f"physical scales); default: {default}")


def catalog_flags(args: argparse.Namespace) -> dict[str, tuple[object, str]]:
    """The catalog quantities given on the command line: name -> (value, flag)."""
    return {q.name: (getattr(args, q.name), q.flag) for q in quantities()
            if getattr(args, q.name, None) is not None}


def base_experiment(args: argparse.Namespace) -> tuple[Experiment | None, str]:
    """(the --params/--preset experiment without the flags, and how messages
    name it), or (None, "") when neither is given: what a protocol file is
    read over (:func:`softbond.inputs.protocol.parse_protocol`)."""
    if args.params is None and args.preset is None:
        return None, ""
    origin = f"--params {args.params}" if args.params else f"--preset {args.preset}"
    return experiment_from_args(args, flags=False), origin


def experiment_from_args(args: argparse.Namespace, *, flags: bool = True) -> Experiment:
    """The experiment the flags describe: --params file, then --preset (which
    replaces the file's preset), then the individual flags, parsed once
    (:meth:`softbond.inputs.config.ParameterSpec.build`; the experiment's
    ``provenance(name)`` says where each value came from).

    When the file gives molecular values beside the scales, their
    consistency is checked and each mismatch warned about (a
    :class:`~softbond.errors.SoftbondWarning`, shown by the CLI on stderr).
    ``flags=False``: the file and preset only (a protocol file comes between
    them and the flags).
    """
    from ..inputs.config import ParameterSpec, read_spec

    path = getattr(args, "params", None)
    name = getattr(args, "preset", None)
    if path is not None and not path.strip():
        raise ParameterError("--params: empty file name")
    spec = read_spec(path) if path else ParameterSpec(source="command line",
                                                      preset=None if name else "base")
    exp = spec.with_preset(name).build(catalog_flags(args) if flags else None)
    if path and spec.get("molecular") and exp.system is not None \
            and exp.system.origin == "scales":
        exp.consistency(warn=True)
    return exp


def add_velocity_flags(parser: argparse.ArgumentParser, v_help: str) -> None:
    """The velocities of a table command: ``--v V [V ...]`` (*v_help*) or
    ``--v-range MIN MAX N``, one of them required."""
    vg = parser.add_mutually_exclusive_group(required=True)
    vg.add_argument("--v", nargs="+", type=real, metavar="V", help=v_help)
    vg.add_argument("--v-range", nargs=3, metavar=("MIN", "MAX", "N"),
                    help="N log-spaced velocities from MIN to MAX (0 < MIN < MAX)")


def add_output_flags(parser: argparse.ArgumentParser, *, plot: bool = True) -> None:
    parser.add_argument("--out", metavar="FILE", default=None,
                        help="write the CSV here (default: standard output)")
    if plot:
        parser.add_argument("--plot", metavar="FILE.png", default=None,
                            help="also draw a plot to this file (png, pdf or svg)")


def check_files(outputs, inputs=()) -> None:
    """Refuse an output that would replace an input or another output of the
    command (softbond._io.check_outputs_distinct), before any work."""
    from .._io import check_outputs_distinct

    check_outputs_distinct(outputs, inputs)


def param_inputs(args: argparse.Namespace) -> list[tuple[str, str | None]]:
    """The --params file as an input of the command, if given."""
    return [("--params", getattr(args, "params", None))]


def check_output_path(path: str | None, what: str = "--out") -> None:
    """Refuse an output path whose directory does not exist, before any work."""
    if path is None:
        return
    parent = Path(path).parent
    if not parent.exists() if str(parent) else False:
        raise ParameterError(f"{what}: directory {str(parent)!r} does not exist")
    if Path(path).is_dir():
        raise ParameterError(f"{what}: {path!r} is a directory, not a file")


def check_plot_path(path: str | None, what: str = "--plot") -> None:
    if path is None:
        return
    check_output_path(path, what)
    if Path(path).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ParameterError(f"{what}: {path!r} must end in .png, .pdf or .svg")


def check_table_outputs(args: argparse.Namespace) -> None:
    """Refuse the ``--out`` and ``--plot`` of a table command (``steady``,
    ``relax``) before any work: one that would replace an input or the other,
    a missing directory, a plot that is not png, pdf or svg."""
    check_files([("--out", args.out), ("--plot", args.plot)], param_inputs(args))
    check_output_path(args.out)
    check_plot_path(args.plot)


def emit_table(result, args: argparse.Namespace, system, *, si: bool) -> None:
    """A table command's ``--plot`` (the result's own plot) and its CSV to
    ``--out`` or stdout, with the SI twins of the columns when *si*."""
    figs = [(result.plot(system=system), args.plot)] if args.plot else []
    if si:
        from .._results import format_csv

        text = format_csv(system.with_si_columns(result.columns()))
    else:
        text = result.to_csv()
    save_figures_then(figs, lambda: emit_csv(text, args.out))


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
    save_figures_then([(fig, path)], lambda: None)


def save_figures_then(figs, write) -> None:
    """Save each (Figure, path) of *figs* to a temporary file, call *write()* (the
    command's tables: stdout or ``--out``), and only then put the figures in
    place: a run whose table cannot be written (a reader of stdout gone, a full
    disk) leaves no plot behind."""
    from .._io import atomic_path

    with contextlib.ExitStack() as stack:
        for fig, path in figs:
            tmp = stack.enter_context(atomic_path(path))
            fig.savefig(tmp, dpi=150, bbox_inches="tight",
                        format=Path(path).suffix[1:].lower())
        write()
