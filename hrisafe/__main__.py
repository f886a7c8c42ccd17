"""``python -m hrisafe`` runs the command-line interface."""

from hrisafe.cli import program

program()
