"""``fws gait``: plan a climb of the three-limb climber across stances (JSON, figure).

Without ``--holds`` the climb stands on evenly spaced footholds (``--foothold-spacing``)
with the robot's coefficients; with ``--holds FILE.yaml`` on the holds of the file, each
with its own coefficient. Exit status 0: the climb; 3: no climb through these holds (one
line on stderr saying how high the body can get and what stops it, the ``--out`` JSON
with ``"reached": false``, ``"reason"`` and the best partial climb); 2: bad input. The
JSON says which world the climb was planned in (``"world"``); ``--obstacles`` are in the
walls' frame (the heights of the holds), and none may cover a hold or a start contact.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fws_planner.cli.output import check_output, emit
from fws_planner.cli.plan import allow_negative_pairs
from fws_planner.core.files import json_safe, write_json
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.gait import DEFAULT_FOOTHOLD_SPACING
from fws_planner.planning.planner import DEFAULT_SPACING, WEIGHTS
from fws_planner.viz.captions import world_caption

#: Exit status when no climb exists through the holds.
NO_CLIMB = 3


def add_parser(sub: argparse._SubParsersAction) -> None:
    from fws_planner.cli.parser import add_robot_args

    p = sub.add_parser("gait", help="plan a climb across stances (JSON, figure)")
    add_robot_args(p, depth=7)
    p.set_defaults(params="table3")
    p.add_argument("--climb", metavar="METRES", help="height the body must rise (m, required)")
    p.add_argument("--holds", type=Path, metavar="FILE.yaml",
                   help="climb through these holds (YAML 'holds:', a list of {wall: "
                        "left|right, y: METRES, mu: COEFFICIENT}); default: footholds every "
                        "--foothold-spacing m with the robot's coefficients")
    p.add_argument("--start-holds", metavar="YL,YR",
                   help="heights (m) of the start holds on the left and right walls (with "
                        "--holds; default: the lowest hold of each wall)")
    p.add_argument("--foothold-spacing", default=str(DEFAULT_FOOTHOLD_SPACING),
                   help=f"distance between candidate foothold heights without --holds, m "
                        f"(default {DEFAULT_FOOTHOLD_SPACING})")
    p.add_argument("--spacing", default=str(DEFAULT_SPACING),
                   help=f"largest joint-space step between waypoints, rad "
                        f"(default {DEFAULT_SPACING})")
    p.add_argument("--start-body", metavar="X,Y",
                   help="start body position in world (m); default: the largest-margin cell")
    p.add_argument("--weight", default="distance",
                   help=f"edge weight inside a stance: {' or '.join(WEIGHTS)} "
                        "(default distance)")
    p.add_argument("--cache-dir", type=Path, help="keep the stance FWs on disk here")
    p.add_argument("--out", type=Path, help="write the gait as JSON to this file (required)")
    p.add_argument("--png", type=Path, help="write a figure (Figure 15 style) to this file")
    allow_negative_pairs(p)
    p.set_defaults(run=run)


def _holds_and_start(args: argparse.Namespace, pose: int):
    """The hold set and start stance of --holds / --start-holds (None, None without)."""
    from fws_planner.cli.plan import parse_pair
    from fws_planner.planning.holds import load_holds, start_holds
    from fws_planner.planning.stance import LIMBS, Stance

    if args.holds is None:
        if args.start_holds is not None:
            raise InputError("--start-holds YL,YR needs --holds FILE.yaml")
        return None, None
    holds = load_holds(args.holds)
    named = parse_pair(args.start_holds, "--start-holds", "m") if args.start_holds else None
    il, ir = start_holds(holds, named)
    start = Stance(LIMBS[0], LIMBS[1], float(holds.y[il]), float(holds.y[ir]), pose,
                   float(holds.mu[il]), float(holds.mu[ir]), il, ir)
    return holds, start


def run(args: argparse.Namespace) -> int:
    from fws_planner.cli.parser import params_from_args
    from fws_planner.cli.plan import number, parse_pair
    from fws_planner.cli.world import hold_contacts
    from fws_planner.planning.cache import FwCache
    from fws_planner.planning.gait import Footholds, climb_through_holds

    if args.out is None:
        raise InputError("--out FILE.json is required")
    check_output(args.out)
    check_output(args.png, "--png")
    if args.climb is None:
        raise InputError("--climb METRES is required")
    if args.weight not in WEIGHTS:
        raise ParameterError("weight", args.weight, f"choose one of {', '.join(WEIGHTS)}")
    climb = number(args.climb, "climb", positive=True)
    foothold = number(args.foothold_spacing, "foothold-spacing", positive=True)
    spacing = number(args.spacing, "spacing", positive=True)
    start_body = parse_pair(args.start_body, "--start-body", "m") if args.start_body else None
    holds, start = _holds_and_start(args, args.pose)
    # no obstacle may cover a hold of --holds (without: the start stance's contacts)
    params = (params_from_args(args) if holds is None else
              params_from_args(args, lambda p: hold_contacts(p, holds)))
    cache = FwCache(capacity=128, directory=args.cache_dir)
    gait = climb_through_holds(params, climb, holds if holds is not None else Footholds(foothold),
                               start, depth=args.depth, spacing=spacing, cache=cache,
                               start_body=start_body, weight=args.weight, pose=args.pose,
                               progress=sys.stderr.isatty())
    doc = {**gait.to_dict(), "params": params.to_dict(), "world": params.world_dict(),
           "depth": args.depth, "stats": json_safe(gait.stats)}

    def draw(png: Path) -> None:
        if holds is None:
            from fws_planner.viz.plan_figures import save_gait_figure

            save_gait_figure(params, gait, png)
        else:
            from fws_planner.viz.holds_figures import save_holds_figure

            save_holds_figure(params, gait, png)

    if not gait.reached:  # one line: how high, what stops it, where the partial climb is
        write_json(args.out, doc)
        if args.png is not None:
            draw(args.png)
        wrote = ", ".join(str(f) for f in (args.out, args.png) if f is not None)
        print(f"fws gait: no climb: {gait.reason}; wrote {wrote}", file=sys.stderr)
        return NO_CLIMB
    where = f"{len(holds)} holds" if holds is not None else f"footholds every {foothold:g} m"
    emit(doc, args.out, f"gait {args.params} ({world_caption(params)}): climbed "
         f"{gait.climbed:.3f} m in "
         f"{len(gait.transfers)} transfers through {where} ({len(gait.stances)} stances, "
         f"{gait.stats['distinct_fws']} distinct FWs) in {gait.stats['seconds']:.2f} s",
         args.png, draw)
    return 0
