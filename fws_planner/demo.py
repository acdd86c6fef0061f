"""``make demo``: the source paper's figures in the paper's world (walls not solid), the same
maps with solid walls beside them, a plan around obstacles, then the design and ROS demos;
print what was done.

Run as ``python -m fws_planner.demo --out out``. Each demo is a module with
``demo(out_dir) -> list[str]`` (the lines to print); ``--skip MODULE`` leaves one out.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

#: The demos in order: (title, module).
DEMOS = (
    ("force workspaces (paper Figures 7, 8) in the paper's world and with solid walls; the "
     "paper's Table 2 example and Figure 9's designs with solid walls; a plan around "
     "obstacles",
     "fws_planner.viz.world_figures"),
    ("planning (paper Figures 10-13, 15 in the paper's world; Figure 15's climb with solid "
     "walls; a climb through holds)", "fws_planner.viz.plan_figures"),
    ("design sweep (paper Figure 9)",
     "fws_planner.viz.design_figures"),
    ("ROS 2 node + mock climber, one plan over DDS on loopback", "fws_planner.ros.node_demo"),
)


def main(argv: list[str] | None = None) -> int:
    """Run the demos into ``--out`` (default ``out``); exit status 0."""
    ap = argparse.ArgumentParser(prog="fws-demo", description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--skip", action="append", default=[],
                    help="skip a demo module (e.g. fws_planner.ros.node_demo)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for title, module in DEMOS:
        if module in args.skip:
            continue
        print(f"{title}:", flush=True)
        t = time.perf_counter()
        for line in importlib.import_module(module).demo(args.out):
            print(f"  {line}", flush=True)
        print(f"  ({time.perf_counter() - t:.1f} s)", flush=True)
    print(f"demo done in {time.perf_counter() - t0:.1f} s; figures and JSON in {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
