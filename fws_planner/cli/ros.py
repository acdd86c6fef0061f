"""``fws ros``: a small task executive for a running planner node, without the ros2 CLI.

What a ROS user does with ``ros2 service call`` and ``ros2 topic echo``, through rclpy
(:mod:`fws_planner.ros.executive`), for machines that have only the pip wheels:

* ``fws ros plan --goal X Z [--start X Z] [--tolerance M] [--out FILE.json]``: ``~/plan``;
* ``fws ros climb --goal X Z [...]``: ``~/plan_climb``;
* ``fws ros map --png FILE.png [--sheet elbow_down|elbow_up]``: ``~/get_force_workspace``;
* ``fws ros status [--count N | --seconds S]``: ``~/status`` lines as they come.

Body positions are (x, z) in ROS ``world`` (m, z up). Every sub-command takes
``--planner NAME`` (the node's name with its namespace, default ``fws_planner``, e.g.
``/robot1/fws_planner``) and ``--timeout S``; ``ROS_DOMAIN_ID`` and
``FASTRTPS_DEFAULT_PROFILES_FILE`` come from the environment. Exit status: 0 done; 2 bad
input (one line, before any ROS traffic); 3 the planner answered an empty plan or map
(one line: the reason it gave on ``~/status``); 4 no planner answered within the timeout.

This module imports no rclpy: the executive is imported when a sub-command runs (the one
edge from the command line into the ROS layer, allowed in pyproject.toml's contracts).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

from fws_planner.cli.output import check_output, emit
from fws_planner.exceptions import InputError

#: The planner node's name unless --planner says otherwise.
DEFAULT_PLANNER = "fws_planner"
#: Default --timeout (s): discovery, a build the node waits for (its build_timeout, 10 s)
#: and the plan.
DEFAULT_TIMEOUT = 30.0
#: A fully qualified ROS name: tokens of letters, digits and _, not starting with a digit.
_NAME = re.compile(r"^(/[A-Za-z_][A-Za-z0-9_]*)+$")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ros", help="ask a running planner node for a plan, a climb, its map "
                                   "or its status (rclpy; no ros2 CLI needed)",
                       description="A small task executive for a running fws_planner node. "
                                   "Body positions are (x, z) in ROS world (m, z up). Exit "
                                   "status: 0 done, 2 bad input, 3 the planner answered an "
                                   "empty plan or map (its reason is printed), 4 no planner "
                                   "answered within --timeout.")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    for name, help_ in (("plan", "a plan inside the current stance to a body goal (~/plan)"),
                        ("climb", "a climb across stances to a body goal above the body "
                                  "(~/plan_climb)")):
        a = actions.add_parser(name, help=help_)
        a.add_argument("--goal", nargs=2, metavar=("X", "Z"), required=True,
                       help="body goal in world (m)")
        a.add_argument("--start", nargs=2, metavar=("X", "Z"),
                       help="body start in world (m); default: the robot's joint state")
        a.add_argument("--tolerance", default="0", metavar="M",
                       help="if > 0: the nearest feasible goal within this distance (m)")
        a.add_argument("--out", type=Path, metavar="FILE.json",
                       help="write the answer as JSON here (default: to stdout)")
        _common(a)
    m = actions.add_parser("map", help="the force workspace in body space as a PNG "
                                       "(~/get_force_workspace)")
    m.add_argument("--png", type=Path, required=True, metavar="FILE.png",
                   help="write the map here")
    m.add_argument("--sheet", choices=("elbow_down", "elbow_up"),
                   help="the left limb's elbow the map is for, from the latched "
                        "~/force_workspace/<sheet> (default: ~/get_force_workspace, the sheet "
                        "the robot's configuration is on)")
    _common(m)
    s = actions.add_parser("status", help="print the planner's ~/status lines as they come")
    stop = s.add_mutually_exclusive_group()
    stop.add_argument("--count", metavar="N", help="stop after N lines")
    stop.add_argument("--seconds", metavar="S", help="stop after S seconds")
    _common(s)
    p.set_defaults(run=run)


def _common(a: argparse.ArgumentParser) -> None:
    a.add_argument("--planner", default=DEFAULT_PLANNER, metavar="NAME",
                   help=f"the planner node's name and namespace (default {DEFAULT_PLANNER}, "
                        "e.g. /robot1/fws_planner)")
    a.add_argument("--timeout", default=str(DEFAULT_TIMEOUT), metavar="S",
                   help="longest wait for the planner to appear and answer, s (default "
                        f"{DEFAULT_TIMEOUT:g})")


def planner_name(text: str) -> str:
    """The fully qualified node name of ``--planner`` (a leading / added).

    >>> planner_name("fws_planner"), planner_name("/robot1/fws_planner")
    ('/fws_planner', '/robot1/fws_planner')
    """
    name = text if text.startswith("/") else f"/{text}"
    if not _NAME.match(name):
        raise InputError(f"--planner {text!r} is not a ROS node name (letters, digits and _ "
                         "in tokens split by /, e.g. /robot1/fws_planner)")
    return name


def finite(text: str, flag: str, positive: bool = False, minimum: float | None = None,
           ) -> float:
    """The finite number of ``flag`` (> 0 if ``positive``, at least ``minimum`` if given).

    >>> finite("2.5", "--timeout", positive=True)
    2.5
    """
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{flag} {text!r} is not a number") from None
    if not math.isfinite(v) or (positive and v <= 0) or (minimum is not None and v < minimum):
        want = " > 0" if positive else f" >= {minimum:g}" if minimum is not None else ""
        raise InputError(f"{flag} {text!r} must be a finite number{want}")
    return v


def point(values: list[str] | None, flag: str) -> tuple[float, float] | None:
    """(x, z) of ``--goal X Z`` or ``--start X Z`` (m), finite; None if not given.

    >>> point(["0.15", "-0.2"], "--goal")
    (0.15, -0.2)
    """
    if values is None:
        return None
    try:
        x, z = (float(v) for v in values)
    except ValueError:
        raise InputError(f"{flag} {' '.join(values)}: expected two numbers X Z "
                         "(m, in world)") from None
    if not (math.isfinite(x) and math.isfinite(z)):
        raise InputError(f"{flag} {' '.join(values)}: expected two finite numbers X Z "
                         "(m, in world)")
    return x, z


def run(args: argparse.Namespace) -> int:
    """Check the arguments, then do the action; the exit status."""
    planner = planner_name(args.planner)
    timeout = finite(args.timeout, "--timeout", positive=True)
    if args.action in ("plan", "climb"):
        goal, start = point(args.goal, "--goal"), point(args.start, "--start")
        tolerance = finite(args.tolerance, "--tolerance", minimum=0.0)
        check_output(args.out)
        return _act(args, planner, timeout, lambda ex: _plan(ex, args, goal, start, tolerance))
    if args.action == "map":
        check_output(args.png, "--png")
        return _act(args, planner, timeout, lambda ex: _map(ex, args))
    count = None if args.count is None else finite(args.count, "--count", positive=True)
    if count is not None and count != int(count):
        raise InputError(f"--count {args.count!r} must be a whole number > 0")
    seconds = None if args.seconds is None else finite(args.seconds, "--seconds",
                                                       positive=True)
    return _act(args, planner, timeout,
                lambda ex: _status(ex, None if count is None else int(count), seconds))


def _act(args: argparse.Namespace, planner: str, timeout: float, action: Any) -> int:
    """Run ``action(executive)``; an unserved request is one line and its exit status."""
    try:
        from fws_planner.ros import executive  # rclpy: only when a ROS action runs
    except ImportError as exc:
        raise InputError(f"rclpy or the ROS messages cannot be imported ({exc}): pip install "
                         "'ros-jazzy-rclpy[fastrtps]' ros-jazzy-common-interfaces, or source "
                         "a ROS 2 Jazzy install") from None
    try:
        with executive.Executive(planner, timeout) as ex:
            return int(action(ex) or 0)
    except executive.ExecutiveError as exc:
        print(f"fws ros {args.action}: {exc}", file=sys.stderr)
        return exc.status


def _plan(ex: Any, args: argparse.Namespace, goal: tuple[float, float],
          start: tuple[float, float] | None, tolerance: float) -> int:
    doc = ex.plan(goal, start, tolerance, climb=args.action == "climb")
    summary = (f"{doc['service']}: {len(doc['waypoints'])} waypoints in "
               f"{' -> '.join(doc['charts'])}, {len(doc['transfers'])} transfers, "
               f"{doc['duration']:.2f} s of motion, answered in {doc['seconds']:.3f} s")
    if args.out is not None:
        emit(doc, args.out, summary)
    else:
        print(summary, file=sys.stderr)
        print(json.dumps(doc))
    return 0


def _map(ex: Any, args: argparse.Namespace) -> int:
    from fws_planner.ros.executive import save_map_png

    answer = ex.fetch_map(args.sheet)
    grid, where = answer.grid, answer.source
    ny, nx = grid.data.shape
    sheet_text = ("the sheet of the robot's configuration" if answer.sheet == "current"
                  else f"left {answer.sheet.replace('_', ' ')}")
    info = {"planner": ex.planner, "source": where, "frame": "world", "axes": "x, z",
            "width": nx, "height": ny, "resolution": grid.resolution,
            "origin": list(grid.origin), "sheet": answer.sheet}
    save_map_png(grid, args.png, f"{where} ({sheet_text}), {nx} x {ny} cells of "
                                 f"{grid.resolution:g} m",
                 {"Software": "fws ros map", "fws_map": json.dumps(info)})
    feasible = int((grid.data == 0).sum())
    print(f"{where}: {nx} x {ny} cells of {grid.resolution:g} m from (x, z) = "
          f"({grid.origin[0]:.4f}, {grid.origin[1]:.4f}) m in world, {feasible} feasible, "
          f"{sheet_text}; wrote {args.png}", file=sys.stderr)
    return 0


def _status(ex: Any, count: int | None, seconds: float | None) -> int:
    from fws_planner.ros.executive import domain_text

    def write(line: str) -> None:
        print(line, flush=True)

    def heard() -> None:
        until = (f"{count} lines" if count is not None else f"{seconds:g} s"
                 if seconds is not None else "Ctrl-C")
        print(f"fws ros status: listening to {ex.planner}/status ({domain_text()}) until "
              f"{until}", file=sys.stderr, flush=True)

    try:
        ex.stream_status(write, count, seconds, heard=heard)
    except KeyboardInterrupt:  # the usual end of a stream with neither --count nor --seconds
        pass
    return 0
