"""``fws map``: build one force workspace, write its cells as JSON and a figure.

The JSON is :meth:`~fws_planner.core.tree.ForceWorkspace.to_dict` with the world it was
built in (``"world"``: :meth:`~fws_planner.core.params.ClimberParams.world_dict`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fws_planner.cli.output import check_output
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.files import write_json
from fws_planner.core.tree import build_force_workspace
from fws_planner.viz.captions import world_caption


def add_parser(sub: argparse._SubParsersAction) -> None:
    from fws_planner.cli.parser import add_robot_args

    p = sub.add_parser("map", help="build a force workspace (JSON cells, figure)")
    add_robot_args(p)
    p.add_argument("--test", choices=("default", "paper"), default="default",
                   help="force cell test: rigorous interval bounds (default) or the paper's "
                        "centre LP + local optimisation")
    p.add_argument("--merge", action="store_true", help="merge equal-labelled siblings")
    p.add_argument("--out", type=Path, help="write the cells as JSON to this file")
    p.add_argument("--png", type=Path, help="write a figure to this file")
    p.add_argument("--space", choices=("joint", "body"), default="joint",
                   help="space of the figure (the JSON cells are always in joint space)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from fws_planner.cli.parser import params_from_args

    check_output(args.out)
    check_output(args.png, "--png")
    params = params_from_args(args)
    model = PlanarClimber(params, pose=args.pose)
    fw = build_force_workspace(model, depth=args.depth, test=args.test, merge=args.merge,
                               progress=True)
    c = fw.stats.count
    print(f"FW {args.params} P={args.pose} depth={args.depth} test={args.test} "
          f"({world_caption(params)}): "
          f"{c['feasible']} feasible, {c['infeasible']} infeasible, {c['mixed']} mixed cells "
          f"in {fw.stats.seconds:.3f} s", file=sys.stderr)
    if c["feasible"] == 0:
        print("note: no feasible configuration in this stance at this resolution "
              "(an empty FW, not an error)", file=sys.stderr)
    if args.out:
        write_json(args.out, {**fw.to_dict(space=args.space), "world": params.world_dict()})
        print(f"wrote {args.out}", file=sys.stderr)
    if args.png:
        from fws_planner.viz.maps import save_map_figure

        save_map_figure(fw, args.png, space=args.space)
        print(f"wrote {args.png}", file=sys.stderr)
    return 0
