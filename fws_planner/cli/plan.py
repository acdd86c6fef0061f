"""``fws plan``: a path inside one force workspace, as JSON (and a figure).

Start and goal are each a body position in ``world`` (``--start-body X,Y``; the left
limb's elbow from ``--left-elbow``) or a configuration (``--start-q Q1,Q2``, rad). The
JSON says which world the plan was made in (``"world"``); ``--obstacles`` are in the walls'
frame, which for this one stance is the frame of the plan (left contact at the origin).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fws_planner.cli.output import check_output, emit
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.planner import DEFAULT_SPACING, WEIGHTS
from fws_planner.viz.captions import world_caption

if TYPE_CHECKING:
    import numpy as np

    from fws_planner.core.tree import ForceWorkspace
    from fws_planner.planning.planner import PlannedPath


def add_parser(sub: argparse._SubParsersAction) -> None:
    from fws_planner.cli.parser import add_robot_args

    p = sub.add_parser("plan", help="plan a path inside one force workspace (JSON, figure)")
    add_robot_args(p, depth=7)
    p.add_argument("--start-body", metavar="X,Y", help="start body position in world (m)")
    p.add_argument("--start-q", metavar="Q1,Q2", help="start configuration (rad)")
    p.add_argument("--goal-body", metavar="X,Y", help="goal body position in world (m)")
    p.add_argument("--goal-q", metavar="Q1,Q2", help="goal configuration (rad)")
    p.add_argument("--weight", default="distance",
                   help=f"edge weight: {' or '.join(WEIGHTS)} (default distance)")
    p.add_argument("--alpha", default="5", help="exponent of the margin weight (default 5)")
    p.add_argument("--left-elbow", default="down",
                   help="left limb's elbow for body positions: down or up (default down)")
    p.add_argument("--tolerance", default="0",
                   help="if > 0: use the nearest feasible goal within this body distance (m)")
    p.add_argument("--spacing", default=str(DEFAULT_SPACING),
                   help=f"largest joint-space step between waypoints, rad "
                        f"(default {DEFAULT_SPACING})")
    p.add_argument("--out", type=Path, help="write the plan as JSON to this file (required)")
    p.add_argument("--png", type=Path, help="write a figure to this file")
    allow_negative_pairs(p)
    p.set_defaults(run=run)


#: What argparse may take for a value although it starts with "-": a number or a pair.
_NEGATIVE = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.eE+-]*,\s*[-+]?[\d.eE+-]+$")


def allow_negative_pairs(p: argparse.ArgumentParser) -> None:
    """Let ``--goal-q -0.8,0.6`` through: argparse would read "-0.8,0.6" as an option (it
    only knows plain negative numbers). Its matcher is a documented-by-source attribute;
    ``--goal-q=-0.8,0.6`` works either way."""
    p._negative_number_matcher = _NEGATIVE


def parse_pair(text: str, flag: str, unit: str) -> tuple[float, float]:
    """``"A,B"`` -> (A, B), finite; InputError naming the flag otherwise.

    >>> parse_pair("0.5, -0.1", "--goal-body", "m")
    (0.5, -0.1)
    """
    parts = [t.strip() for t in str(text).split(",")]
    try:
        vals = tuple(float(t) for t in parts)
    except ValueError:
        raise InputError(f"{flag} {text!r}: expected two numbers A,B ({unit})") from None
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{flag} {text!r}: expected two finite numbers A,B ({unit})")
    return vals  # type: ignore[return-value]


def number(text: str, key: str, positive: bool = False) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(key, text, "not a number") from None
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise ParameterError(key, text, "must be a finite number " + ("> 0" if positive
                                                                      else ">= 0"))
    return v


def endpoint(fw: ForceWorkspace, args: argparse.Namespace, which: str,
             elbow: str) -> np.ndarray | tuple[float, float]:
    """The configuration (rad) of the start or goal given by --<which>-body (m) or
    --<which>-q (rad)."""
    from fws_planner.planning.planner import resolve_body

    body, q = getattr(args, f"{which}_body"), getattr(args, f"{which}_q")
    if (body is None) == (q is None):
        raise InputError(f"give exactly one of --{which}-body X,Y or --{which}-q Q1,Q2")
    if body is not None:
        return resolve_body(fw, parse_pair(body, f"--{which}-body", "m"), elbow=elbow)
    return parse_pair(q, f"--{which}-q", "rad")


def run(args: argparse.Namespace) -> int:
    from fws_planner.cli.parser import params_from_args
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.tree import build_force_workspace
    from fws_planner.planning.planner import plan

    if args.out is None:
        raise InputError("--out FILE.json is required")
    check_output(args.out)
    check_output(args.png, "--png")
    if args.weight not in WEIGHTS:
        raise ParameterError("weight", args.weight, f"choose one of {', '.join(WEIGHTS)}")
    if args.left_elbow not in ("down", "up"):
        raise ParameterError("left-elbow", args.left_elbow, "choose down or up")
    alpha = number(args.alpha, "alpha")
    tolerance = number(args.tolerance, "tolerance")
    spacing = number(args.spacing, "spacing", positive=True)
    for which in ("start", "goal"):  # cheap checks before the build
        if (getattr(args, f"{which}_body") is None) == (getattr(args, f"{which}_q") is None):
            raise InputError(f"give exactly one of --{which}-body X,Y or --{which}-q Q1,Q2")
        for kind, unit in (("body", "m"), ("q", "rad")):
            text = getattr(args, f"{which}_{kind}")
            if text is not None:
                parse_pair(text, f"--{which}-{kind}", unit)
    params = params_from_args(args)
    model = PlanarClimber(params, pose=args.pose)
    fw = build_force_workspace(model, depth=args.depth, progress=True)
    start = endpoint(fw, args, "start", args.left_elbow)
    goal = endpoint(fw, args, "goal", args.left_elbow)
    path = plan(fw, start, goal, weight=args.weight, alpha=alpha, spacing=spacing,
                tolerance=tolerance)
    W = params.W
    note = " (goal adjusted to the nearest feasible one)" if path.goal_adjusted else ""
    sampled = path.stats.get("sampled_segments", 0)
    cert = ("certified" if path.fully_certified else
            f"certified but {sampled} attach segments sampled" if path.certified else
            "NOT certified")

    def draw(png: Path) -> None:
        from fws_planner.viz.plan_figures import save_plan_figure

        save_plan_figure(fw, path, png)

    emit(plan_document(fw, path), args.out,
         f"plan {args.params} P={args.pose} depth={args.depth} {args.weight} "
         f"({world_caption(params)}): "
         f"{len(path.waypoints)} waypoints, {path.length_body:.3f} m of body travel, "
         f"min d*/W {path.min_d_star / W:.3f}, {cert}{note}", args.png, draw)
    return 0


def plan_document(fw: ForceWorkspace, path: PlannedPath) -> dict[str, Any]:
    """The JSON document of ``fws plan``: the path, ``params``, ``world``, ``pose``,
    ``depth``."""
    doc = path.to_dict()
    doc["stats"] = {**doc["stats"], "fw_seconds": fw.stats.seconds,
                    "fw_feasible_cells": fw.stats.count["feasible"]}
    params = fw.model.params
    return {**doc, "params": params.to_dict(), "world": params.world_dict(),
            "pose": fw.model.pose, "depth": fw.depth}
