"""``python -m softbond`` runs the command line."""

from .cli import run

run()
