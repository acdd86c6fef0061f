"""The ``fws`` command line (also ``python -m fws_planner``).

Each sub-command lives in :mod:`fws_planner.cli` as a module with
``add_parser(subparsers)`` and ``run(args) -> int``; this module only dispatches and
turns every :class:`~fws_planner.exceptions.FwsError` into one line on stderr and exit
status 2 (no traceback).

Example
-------
>>> main(["map", "--params", "table1", "--set", "W=-1"])
2
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence

from fws_planner.cli.world import (
    Contact,
    add_obstacles_arg,
    check_contacts,
    stance_contacts,
    with_obstacles,
)
from fws_planner.core.params import OVERRIDE_KEYS, ClimberParams, parse_set_args
from fws_planner.exceptions import FwsError

#: Sub-commands, each a module ``fws_planner.cli.<name>``.
COMMANDS = ("map", "sweep", "bench", "plan", "gait", "ros")


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors exit 2 with one line (argparse's own convention)."""


#: The help of ``--set``: every key :meth:`ClimberParams.with_overrides` accepts.
SET_HELP = (
    f"override a parameter: {', '.join(OVERRIDE_KEYS)}. tau_max, tau_min (N m), joint_min, "
    "joint_max (rad) and load (Fx N, Fy N, Mz N m): one number or three comma-separated; "
    "solid_walls, limbs_share_plane: true or false (solid_walls=false is the source "
    "paper's world, links may pass through the walls; default true); link_radius in m")


def add_robot_args(p: argparse.ArgumentParser, depth: int = 6) -> None:
    """The options every robot-level command shares: --params, --set, --obstacles, --pose,
    --depth."""
    p.add_argument("--params", default="table1",
                   help="table1, table2, table3 (config/) or a YAML file (default table1)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", default=[], help=SET_HELP)
    add_obstacles_arg(p)
    p.add_argument("--pose", type=int, choices=(1, 2), default=1,
                   help="limb 2 pose P: 1 elbow-down, 2 elbow-up (default 1)")
    p.add_argument("--depth", type=int, default=depth,
                   help=f"finest level of the 2^n-tree (default {depth})")


def params_from_args(
        args: argparse.Namespace,
        contacts: Callable[[ClimberParams], Sequence[Contact]] = stance_contacts,
) -> ClimberParams:
    """Resolve --params, apply --set overrides and --obstacles (validated), and refuse an
    obstacle covering one of the ``contacts(params)`` (walls' frame, m; default the
    stance's two contacts, (0, 0) and (L, h))."""
    params = ClimberParams.resolve(args.params).with_overrides(parse_set_args(args.set))
    params = with_obstacles(params, getattr(args, "obstacles", None))
    check_contacts(params, contacts(params))
    return params


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fws", description="Force-Workspace maps, plans, gaits, sweeps "
                     "and benchmarks for the planar two-wall climber.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"fws_planner.cli.{name}")
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except FwsError as exc:
        print(f"fws {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"fws {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
