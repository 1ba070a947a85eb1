"""``softbond examples``: the example files shipped with softbond, by name."""

from __future__ import annotations

import argparse
import sys

from ..example_data import copy_example, example_names, example_path

HELP = "list the example data and parameter files, or copy one here"
DESCRIPTION = """\
The example files shipped inside the package: synthetic relaxation and steady
friction data (CSV and text; their headers say how they were made), parameter
files, protocols and sweep specifications. Without NAME, list their names. With
NAME, print the file's path in the installed package; with --copy DIR, copy it to
DIR/NAME (never over an existing file) and print the path of the copy.
"""
EPILOG = """\
example: softbond examples gelatin_relax_0.37mms.csv --copy .
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", default=None, metavar="NAME",
                   help="an example file's name (softbond examples lists them)")
    p.add_argument("--copy", metavar="DIR", default=None,
                   help="copy NAME into the existing directory DIR (refused if DIR/NAME "
                        "exists)")


def run(args: argparse.Namespace) -> int:
    if args.name is None:
        if args.copy is not None:
            from ..errors import ParameterError

            raise ParameterError("--copy needs an example NAME "
                                 f"({', '.join(example_names())})")
        text = "\n".join(example_names()) + "\n"
    elif args.copy is not None:
        text = f"{copy_example(args.name, args.copy)}\n"
    else:
        text = f"{example_path(args.name)}\n"
    sys.stdout.write(text)
    sys.stdout.flush()
    return 0
