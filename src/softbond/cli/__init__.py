"""The ``softbond`` command line.

Each subcommand lives in its own module of this package, named as the
subcommand, which declares it the one way :func:`build_parser` reads: the
constants ``HELP`` (the line ``softbond --help`` shows) and ``DESCRIPTION``
(optionally ``EPILOG`` and ``FORMATTER``, an argparse formatter class),
``configure(parser)`` adding its arguments and ``run(args)`` returning the exit
status. :func:`main` parses, runs, and turns the package's errors, an
unwritable or closed output stream and a want of memory into one line
``softbond: error: ...`` on stderr and exit status 2, never a traceback.
Interrupts (Ctrl-C, SIGTERM, SIGHUP) and the display of warnings belong to
the program's one front end, the console script's module ``_softbond_cli``,
which installs them before this package is imported; called from Python,
:func:`main` lets a KeyboardInterrupt through. Only this package prints or
exits.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import sys
import warnings
from collections.abc import Sequence

from .. import __version__
from ..errors import SoftbondError, SoftbondWarning

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = ("steady", "relax", "fit", "design", "simulate", "stability", "rate_state",
               "figures", "presets", "examples", "sweep", "explore")


def _say(text: str) -> None:
    """One line on stderr; a closed or broken stderr swallows it."""
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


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


class _Diagnostics:
    """stderr for a command's messages, warnings and progress bars: once writing to it
    fails (a closed or broken stream), they are dropped and the command goes on; its
    result (stdout, files) and exit status do not depend on them."""

    def __init__(self, stream) -> None:
        self._stream = stream
        self._broken = False

    def write(self, text: str) -> int:
        if not self._broken:
            try:
                return self._stream.write(text)
            except (OSError, ValueError):
                self._broken = True
        return len(text)

    def flush(self) -> None:
        if not self._broken:
            try:
                self._stream.flush()
            except (OSError, ValueError):
                self._broken = True

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0, 2 on an error, 3 for a
    relaxation that ended early)."""
    with warnings.catch_warnings(), contextlib.redirect_stderr(_Diagnostics(sys.stderr)):
        warnings.simplefilter("always", SoftbondWarning)  # each time, not once a place
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            parser.print_help(sys.stderr)
            _say(f"softbond: error: a COMMAND is required ({', '.join(SUBCOMMANDS)})")
            return 2
        return int(args.func(args) or 0)
    except SoftbondError as exc:
        _say(f"softbond: error: {exc}")
        return 2
    except BrokenPipeError:  # the reader of stdout (or of an output pipe) has gone
        _say("softbond: error: broken pipe: the reader of the output has gone")
        return 2
    except OSError as exc:  # unwritable output path, missing input file, closed stdout
        what = exc.strerror or str(exc)
        if exc.errno == errno.EBADF and exc.filename is None and "closed" not in what:
            what = f"a closed file descriptor ({what})"
        _say(f"softbond: error: {exc.filename}: {what}" if exc.filename else
             f"softbond: error: {what}")
        return 2
    except MemoryError as exc:  # e.g. a resolution or number of points far too large
        _say(f"softbond: error: not enough memory ({exc or 'MemoryError'}); ask for fewer "
             "points or a coarser resolution")
        return 2
