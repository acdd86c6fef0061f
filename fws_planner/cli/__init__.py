"""The ``fws`` command line (a leaf: nothing imports it)."""

from fws_planner.cli.parser import main

__all__ = ["main"]
