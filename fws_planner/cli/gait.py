"""``fws gait``: plan a climb of the three-limb climber across stances (JSON, figure)."""

from __future__ import annotations

import argparse
from pathlib import Path

from fws_planner.cli.output import check_output, emit
from fws_planner.cli.plan import allow_negative_pairs
from fws_planner.core.files import json_safe
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.gait import DEFAULT_FOOTHOLD_SPACING
from fws_planner.planning.planner import DEFAULT_SPACING, WEIGHTS


def add_parser(sub: argparse._SubParsersAction) -> None:
    from fws_planner.cli.parser import add_robot_args

    p = sub.add_parser("gait", help="plan a climb across stances (JSON, figure)")
    add_robot_args(p, depth=7)
    p.set_defaults(params="table3")
    p.add_argument("--climb", metavar="METRES", help="height the body must rise (m, required)")
    p.add_argument("--foothold-spacing", default=str(DEFAULT_FOOTHOLD_SPACING),
                   help=f"distance between candidate foothold heights, m "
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


def run(args: argparse.Namespace) -> int:
    from fws_planner.cli.parser import params_from_args
    from fws_planner.cli.plan import number, parse_pair
    from fws_planner.planning.cache import FwCache
    from fws_planner.planning.gait import plan_climb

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
    start = parse_pair(args.start_body, "--start-body", "m") if args.start_body else None
    params = params_from_args(args)
    cache = FwCache(capacity=32, directory=args.cache_dir)
    gait = plan_climb(params, climb, depth=args.depth, spacing=spacing,
                      foothold_spacing=foothold, cache=cache, start_body=start,
                      weight=args.weight, pose=args.pose, progress=True)
    doc = {**gait.to_dict(), "params": params.to_dict(), "depth": args.depth,
           "stats": json_safe(gait.stats)}

    def draw(png: Path) -> None:
        from fws_planner.viz.plan_figures import save_gait_figure

        save_gait_figure(params, gait, png)

    emit(doc, args.out, f"gait {args.params}: climbed {gait.climbed:.3f} m in "
         f"{len(gait.transfers)} transfers ({len(gait.stances)} stances, "
         f"{gait.stats['distinct_fws']} distinct FWs) in {gait.stats['seconds']:.2f} s",
         args.png, draw)
    return 0
