"""``fws sweep``: a design study: one FW and its body-space measures per design point.

    fws sweep --params NAME|FILE [--set ...] --vary KEY=V1,V2,... [--vary KEY=LO:HI:N ...]
              --pose 1|2 --depth N --out FILE.json [--png FILE.png]
              [--executor local|dask] [--scheduler ADDRESS] [--workers N]
              [--measure feasible_fraction|vertical_reach] [--resume]

Keys: the non-dimensional ones of :mod:`fws_planner.design.measures` (i_nd, i_nd1..3, a_nd, b_nd,
ab_nd, h_nd, mu_left, mu_right) and the dimensional ones of --set (W, a, b, L, h,
mu_left, mu_right, mu, tau_max, tau_min; a torque key sets all three joints).
``--obstacles`` (walls' frame) apply to every design; one covering a contact of any design
point is refused before the work.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fws_planner.cli.output import check_output
from fws_planner.exceptions import InputError
from fws_planner.viz.captions import world_caption

#: Largest number of values drawn as small multiples (more: a line chart).
MAX_MULTIPLES = 12


def add_parser(sub: argparse._SubParsersAction) -> None:
    from fws_planner.cli.parser import add_robot_args
    from fws_planner.design.measures import CHART_MEASURES, DESIGN_KEYS

    p = sub.add_parser("sweep", help="design study: FW measures over a grid of designs",
                       description="Build one FW per design point and measure it in body "
                       "space (feasible area and fraction, obstacles per binding constraint, "
                       "components, vertical reach). Keys: " + ", ".join(DESIGN_KEYS))
    add_robot_args(p, depth=7)
    p.add_argument("--vary", action="append", metavar="KEY=V1,V2,...|KEY=LO:HI:N",
                   default=[], required=True,
                   help="a varied key: a list of values or LO:HI:N (N values, ends "
                        "included); several --vary make a grid (first slowest)")
    p.add_argument("--out", type=Path, required=True,
                   help="JSON file, rewritten atomically as points complete")
    p.add_argument("--png", type=Path,
                   help="figure: one key: body-space FWs side by side (Figure 9); two keys: "
                        "a design chart of --measure")
    p.add_argument("--measure", choices=tuple(CHART_MEASURES), default="feasible_fraction",
                   help="measure of the design chart (default feasible_fraction)")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="run points here one by one (default) or on a dask.distributed "
                        "cluster")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="dask scheduler address (e.g. tcp://127.0.0.1:8786); without it "
                        "--executor dask starts a LocalCluster on 127.0.0.1")
    p.add_argument("--workers", type=int, default=2,
                   help="worker processes of the LocalCluster (default 2)")
    p.add_argument("--resume", action="store_true",
                   help="skip the points already in --out (same sweep settings)")
    p.add_argument("--elbow", choices=("down", "up"), default="down",
                   help="left-limb branch of the body-space measures (default down)")
    p.add_argument("--resolution", type=float,
                   help="body-space raster cell (m); default L/150 of each design")
    p.add_argument("--connectivity", type=int, choices=(1, 2), default=1,
                   help="feasible components: 1 = cells sharing an edge (default), "
                        "2 = also a corner")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def _check(args: argparse.Namespace, n_keys: int) -> None:
    if args.scheduler and args.executor != "dask":
        raise InputError("--scheduler needs --executor dask")
    if args.workers < 1:
        raise InputError(f"--workers {args.workers}: need at least 1")
    if args.png is not None and n_keys > 2:
        raise InputError(f"--png draws one or two varied keys, not {n_keys}")
    check_output(args.out)
    check_output(args.png, "--png")


def _check_designs(spec) -> None:
    """Refuse an obstacle that covers a contact of any design point (each has its own L
    and h), before the work."""
    from fws_planner.cli.world import check_contacts, stance_contacts
    from fws_planner.design.measures import apply_values

    if spec.params.obstacles:
        for values in spec.points():
            p = apply_values(spec.params, values)
            check_contacts(p, stance_contacts(p))


def _summary(doc: dict) -> list[str]:
    keys = doc["varied"]
    head = "  ".join(f"{k:>10}" for k in keys)
    lines = [f"{head}  {'area m^2':>10}  {'fraction':>8}  {'comp':>4}  {'reach m':>8}  "
             f"obstacles m^2"]
    for pt in doc["points"]:
        vals = "  ".join(f"{pt['values'].get(k, float('nan')):>10.4g}" for k in keys)
        obst = ", ".join(f"{k} {v:.4g}" for k, v in pt["obstacles"].items() if v > 0)
        lines.append(f"{vals}  {pt['feasible_area']:>10.5f}  {pt['feasible_fraction']:>8.3f}  "
                     f"{pt['components']:>4d}  {pt['vertical_reach']:>8.3f}  {obst or '-'}")
    return lines


def _figure(args, spec, doc) -> None:
    from fws_planner.viz import design_figures as dfig

    keys = doc["varied"]
    if len(keys) == 2:
        dfig.plot_design_chart(doc, args.png, measure=args.measure)
        return
    key = keys[0]
    values = [pt["values"][key] for pt in doc["points"] if key in pt["values"]]
    if len(values) > MAX_MULTIPLES:
        dfig.plot_measure_line(doc, args.png, measure=args.measure)
        return
    fws = dfig.build_designs(spec.params, key, values, pose=spec.pose, depth=spec.depth)
    titles = [f"{key} = {v:.4g}" for v in values]
    dfig.plot_small_multiples(fws, titles, args.png, elbow=spec.elbow,
                              suptitle=f"{args.params}: FW in body space, P = {spec.pose}, "
                                       f"left elbow {spec.elbow}, depth {spec.depth}")


def run(args: argparse.Namespace) -> int:
    from fws_planner.cli.parser import params_from_args
    from fws_planner.design.sweep import SweepSpec, load_for_resume, parse_vary, run_sweep

    varies = parse_vary(args.vary)
    _check(args, len(varies))
    spec = SweepSpec(params_from_args(args), varies, pose=args.pose, depth=args.depth,
                     elbow=args.elbow, resolution=args.resolution,
                     connectivity=args.connectivity, source=args.params)
    _check_designs(spec)
    n = len(spec.points())
    # every point of the file checked before anything is said or written: a tampered file
    # is one line, exit 2, and left as it is
    previous = load_for_resume(args.out, spec.header()) if args.resume else None

    def log(msg: str) -> None:
        print(msg, file=sys.stderr)

    log(f"sweep {args.params} P={args.pose} depth={args.depth} ({world_caption(spec.params)}): "
        f"{n} points over {', '.join(spec.keys)} ({args.executor})")
    try:
        result = run_sweep(spec, args.out, executor=args.executor, scheduler=args.scheduler,
                           workers=args.workers, resume=args.resume,
                           progress=not args.no_progress, log=log, previous=previous)
    except KeyboardInterrupt:
        log(f"interrupted: the finished points are in {args.out}; rerun with --resume "
            f"to skip them")
        raise
    doc = result.document
    print("\n".join(_summary(doc)))
    per = (sum(p["seconds"] for p in doc["points"]) / len(doc["points"])) if doc["points"] else 0
    log(f"{result.computed} points computed, {result.reused} reused, in {result.seconds:.1f} s "
        f"({per:.2f} s per FW on a worker); wrote {args.out}")
    if args.png is not None:
        _figure(args, spec, doc)
        log(f"wrote {args.png}")
    return 0
