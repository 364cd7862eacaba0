"""``python -m hcde`` runs the command line."""

from hcde.cli import run

run()
