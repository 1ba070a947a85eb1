"""The ``softbond`` command line.

Each subcommand lives in its own module of this package, named as the
subcommand, which declares it the one way :func:`build_parser` reads: the
constants ``HELP`` (the line ``softbond --help`` shows) and ``DESCRIPTION``
(optionally ``EPILOG`` and ``FORMATTER``, an argparse formatter class),
``configure(parser)`` adding its arguments and ``run(args)`` returning the exit
status. :func:`main` parses, runs, and turns the
package's errors into a message on stderr and exit status 2 (Ctrl-C: 130;
SIGTERM, SIGHUP: 143, 129),
never a traceback. Only this package prints or exits.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import warnings
from collections.abc import Sequence

from .. import __version__
from ..errors import SoftbondError, SoftbondWarning

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = ("steady", "relax", "fit", "design", "simulate", "stability", "rate_state",
               "figures", "presets", "sweep", "explore")


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Show softbond's own warnings as one plain line on stderr."""
    if issubclass(category, SoftbondWarning):
        print(f"softbond: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # exit 2 with the usage line, as argparse does
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="softbond",
        description="Friction and stress relaxation of soft solids on hard surfaces "
                    "(the strong bond model of Singh & Juvekar).",
    )
    parser.add_argument("--version", action="version", version=f"softbond {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in SUBCOMMANDS:
        command = importlib.import_module(f"{__name__}.{name}")
        # a module may name its subcommand (NAME = "rate-state" for rate_state)
        p = sub.add_parser(getattr(command, "NAME", name), help=command.HELP,
                           description=command.DESCRIPTION,
                           epilog=getattr(command, "EPILOG", None),
                           formatter_class=getattr(command, "FORMATTER", argparse.HelpFormatter))
        command.configure(p)
        p.set_defaults(func=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", SoftbondWarning)
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            parser.print_help(sys.stderr)
            print(f"softbond: error: a COMMAND is required ({', '.join(SUBCOMMANDS)})",
                  file=sys.stderr)
            return 2
        return int(args.func(args) or 0)
    except SoftbondError as exc:
        print(f"softbond: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP (see _softbond_cli)
        signum = int(getattr(exc, "signum", signal.SIGINT))
        if signum == signal.SIGINT:
            print("softbond: interrupted", file=sys.stderr)
        else:
            print(f"softbond: terminated by {signal.Signals(signum).name}", file=sys.stderr)
        return 128 + signum
    except BrokenPipeError:
        return 1
    except OSError as exc:  # unwritable output path, missing input file
        what = exc.strerror or str(exc)
        print(f"softbond: error: {exc.filename}: {what}" if exc.filename else
              f"softbond: error: {what}", file=sys.stderr)
        return 2
    except MemoryError as exc:  # e.g. a resolution or number of points far too large
        print(f"softbond: error: not enough memory ({exc or 'MemoryError'}); ask for fewer "
              "points or a coarser resolution", file=sys.stderr)
        return 2

