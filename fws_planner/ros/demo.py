"""``make demo``: build the Table 1 force workspace, write its figures, then run the
planning, design and ROS demos; print what was done.

Run as ``python -m fws_planner.demo --out out``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from pathlib import Path

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.tree import build_force_workspace
from fws_planner.viz.maps import save_map_figure

#: Further demos, each a module with ``demo(out_dir) -> list[str]``.
DEMOS = (
    ("planning (paper Figures 10-13, 15; a climb through holds)", "fws_planner.viz.plan_figures"),
    ("design sweep (paper Figure 9)", "fws_planner.viz.design_figures"),
    ("ROS 2 node + mock climber, one plan over DDS on loopback", "fws_planner.ros.node_demo"),
)


def table1_demo(out: Path, depth: int = 8) -> list[str]:
    model = PlanarClimber(ClimberParams.from_name("table1"), pose=1)
    fw = build_force_workspace(model, depth=depth, progress=True)
    joint = save_map_figure(fw, out / "fw_table1_joint.png", space="joint")
    body = save_map_figure(fw, out / "fw_table1_body.png", space="body")
    doc = out / "fw_table1.json"
    doc.write_text(json.dumps(fw.to_dict(space="joint")))
    c = fw.stats.count
    return [
        f"Table 1 FW (P = 1, depth {depth}): {c['feasible']} feasible, {c['infeasible']} "
        f"infeasible, {c['mixed']} mixed cells, {fw.stats.seconds * 1e3:.0f} ms",
        f"  wrote {joint}, {body}, {doc}",
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="fws-demo", description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--skip", action="append", default=[],
                    help="skip a demo module (e.g. fws_planner.ros.node_demo)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for line in table1_demo(args.out):
        print(line, flush=True)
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
