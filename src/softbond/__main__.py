"""``python -m softbond`` runs the command line through the console script's
entry point :func:`_softbond_cli.run` (Ctrl-C, SIGTERM and SIGHUP handled as
for ``softbond``). The dependency goes one way: ``_softbond_cli`` imports
:mod:`softbond.cli` inside its ``run``, and nothing in :mod:`softbond.cli`
imports ``_softbond_cli``.
"""

from _softbond_cli import run

run()
