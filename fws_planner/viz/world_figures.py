"""The robot in its world: the paper's maps beside the same maps with solid walls, and a
plan around obstacles (the demo's figures for issue 18).

* :func:`table1_maps` - the Table 1 FW (Figures 7 and 8 of the source paper) in the
  paper's world (walls not solid: ``fw_table1_joint.png``, ``fw_table1_body.png``) and with
  solid walls (``fw_table1_joint_solid.png``, ``fw_table1_body_solid.png``);
* :func:`save_no_path_figure` - the paper's Table 2 start A and goal B on the solid-wall
  FWs of both poses of limb 2, each with the robot where it cannot stand and the planner's
  refusal (``fw_table2_solid_ab.png``): with limb 2 elbow-down B puts the right knee in the
  right wall, elbow-up A does;
* Figure 9's designs with solid walls (``fig9_i_nd_solid.png``, beside the paper's
  ``fig9_i_nd.png``);
* :func:`obstacles_demo` - Table 2 with the obstacles of ``config/obstacles_example.yaml``
  (a ledge and a pipe): the body-space map (``fw_table2_obstacles_body.png``) and the
  margin-weighted plan from A to C around the pipe (``plan_obstacles.png``), with the
  clearance of the limbs from every obstacle along it measured independently (shapely).

Example (not run: it builds FWs)::

    from fws_planner.viz.world_figures import demo
    print("\\n".join(demo("out")))
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.obstacles import load_obstacles
from fws_planner.core.params import ClimberParams, config_dir
from fws_planner.core.robot import BIND_NONE
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import FwsError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.planner import plan, resolve_body
from fws_planner.viz.captions import world_caption
from fws_planner.viz.design_figures import figure9
from fws_planner.viz.figure_file import save_figure
from fws_planner.viz.maps import legend_handles, plot_body_space, save_map_figure
from fws_planner.viz.plan_figures import DEMO_A, DEMO_B, plan_json, save_path_figure

if TYPE_CHECKING:
    from fws_planner.core.obstacles import Obstacle
    from fws_planner.core.tree import ForceWorkspace
    from fws_planner.planning.planner import PlannedPath

#: The example obstacles file (in ``config/``) and the goal C of the plan around them (m).
EXAMPLE_OBSTACLES = "obstacles_example.yaml"
DEMO_C = (0.88, 0.32)


def table1_maps(out_dir: str | Path, depth: int = 8) -> list[str]:
    """The Table 1 FW (P = 1) in joint and body space, in the paper's world and with solid
    walls, and its JSON (``fw_table1.json``, ``fw_table1_solid.json``, with ``world``).

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder.
    depth : int
        Tree depth.

    Returns
    -------
    list of str
        What was done, for the demo's report.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table1 = ClimberParams.from_name("table1")
    lines = []
    for params, suffix in ((table1.paper_world(), ""), (replace(table1, solid_walls=True),
                                                      "_solid")):
        fw = build_force_workspace(PlanarClimber(params, pose=1), depth=depth, progress=True)
        joint = save_map_figure(fw, out / f"fw_table1_joint{suffix}.png", space="joint",
                                title="Table 1, the robot of the paper's Figure 7")
        body = save_map_figure(fw, out / f"fw_table1_body{suffix}.png", space="body",
                               title="Table 1, the robot of the paper's Figure 8")
        doc = out / f"fw_table1{suffix}.json"
        doc.write_text(json.dumps({**fw.to_dict(space="joint"), "world": params.world_dict()}))
        c = fw.stats.count
        lines += [f"Table 1 FW (P = 1, depth {depth}, {world_caption(params)}): "
                  f"{c['feasible']} feasible, {c['infeasible']} infeasible, {c['mixed']} mixed "
                  f"cells, {fw.stats.seconds * 1e3:.0f} ms",
                  f"  wrote {joint}, {body}, {doc}"]
    return lines


def _refusal(fw: ForceWorkspace, a: tuple[float, float], b: tuple[float, float]
             ) -> tuple[str, np.ndarray | None]:
    """The planner's answer for a -> b (body, m) on ``fw``, and the configuration (rad) of
    the endpoint where the robot cannot stand for a geometric reason (None if both can)."""
    qs = [resolve_body(fw, a), resolve_body(fw, b)]
    stuck = next((q for q in qs if int(fw.model.geometry_binding(q)) != BIND_NONE), None)
    try:
        path = plan(fw, qs[0], qs[1])
    except FwsError as exc:
        return str(exc), stuck
    return f"a path of {path.length_body:.2f} m", stuck


def save_no_path_figure(params: ClimberParams, png: str | Path, cache: FwCache | None = None,
                        a: tuple[float, float] = DEMO_A, b: tuple[float, float] = DEMO_B,
                        depth: int = 7) -> tuple[Path, list[str]]:
    """Start ``a`` and goal ``b`` (body, m) on the FWs of both poses of limb 2 (left elbow
    down), each panel titled with the planner's answer and showing the robot at the
    endpoint that puts a link in a wall or an obstacle.

    Parameters
    ----------
    params : ClimberParams
        The robot and its world (for the demo: Table 2 with solid walls).
    png : str or pathlib.Path
        The figure file.
    cache : FwCache, optional
        FW cache.
    a, b : tuple of float
        Start and goal body positions (m).
    depth : int
        Tree depth.

    Returns
    -------
    tuple
        (the figure file, one line per pose with the planner's answer).
    """
    cache = cache or FwCache(capacity=4)
    fig, axes = plt.subplots(1, 2, figsize=(11, 6.4))
    fws, lines = [], []
    for ax, pose in zip(axes, (1, 2)):
        fw, _ = cache.get_or_build(PlanarClimber(params, pose=pose), depth)
        fws.append(fw)
        answer, stuck = _refusal(fw, a, b)
        lines.append(f"P = {pose}: {answer}")
        limb = "elbow-down" if pose == 1 else "elbow-up"
        plot_body_space(fw, ax, elbow="down", robot_q=stuck,
                        title="\n".join(textwrap.wrap(f"limb 2 {limb} (P = {pose}): {answer}",
                                                      52)))
        ax.title.set_fontsize(9)
        if stuck is not None:  # show the whole robot, also the link in the wall
            xs = [float(pt[0]) for pt in fw.model.points(stuck)]
            lo, hi = ax.get_xlim()
            ax.set_xlim(min(lo, min(xs) - 0.05 * params.L), max(hi, max(xs) + 0.05 * params.L))
        for name, (x, y) in (("A", a), ("B", b)):
            ax.plot(x, y, "o" if name == "A" else "s", color="w", mec="k", ms=9, zorder=6)
            ax.annotate(name, (x, y), xytext=(8, 4), textcoords="offset points",
                        weight="bold", color="w", zorder=6)
    fig.suptitle(f"The paper's Table 2 example A {a} -> B {b}, left elbow down "
                 f"({world_caption(params)})", fontsize=10)
    fig.legend(handles=legend_handles(fws), loc="lower center", ncol=4, frameon=False,
               fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 0.96))
    return save_figure(fig, png, dpi=120), lines


def clearance(fw: ForceWorkspace, path: PlannedPath,
              obstacles: tuple[Obstacle, ...] | None = None) -> float:
    """The smallest distance (m) between the limbs (the polyline C_L, J1, X2, J3, C_R) and
    any obstacle over the waypoints of ``path``, computed with shapely from the waypoints'
    configurations (independently of the cell test); inf without obstacles."""
    import shapely

    p = fw.model.params
    polys = [shapely.Polygon(o.points) for o in (p.obstacles if obstacles is None
                                                  else obstacles)]
    if not polys:
        return float("inf")
    J1, X2, J3 = (np.stack(v, axis=-1) for v in fw.model.points(path.qs))
    best = float("inf")
    for j1, x2, j3 in zip(J1, X2, J3):
        chain = shapely.LineString([(0.0, 0.0), tuple(j1), tuple(x2), tuple(j3), (p.L, p.h)])
        best = min(best, min(chain.distance(poly) for poly in polys))
    return best


def obstacles_demo(out_dir: str | Path, cache: FwCache | None = None,
                   depth: int = 7) -> list[str]:
    """Table 2 (solid walls) with the obstacles of ``config/obstacles_example.yaml``: the
    body-space map and the margin-weighted plan from A to C (the distance path drawn thin),
    with the JSON ``plan_obstacles.json``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder.
    cache : FwCache, optional
        FW cache.
    depth : int
        Tree depth.

    Returns
    -------
    list of str
        What was done, for the demo's report.
    """
    out = Path(out_dir)
    cache = cache or FwCache(capacity=4)
    obstacles = load_obstacles(config_dir() / EXAMPLE_OBSTACLES)
    params = replace(ClimberParams.from_name("table2"), obstacles=obstacles)
    fw, _ = cache.get_or_build(PlanarClimber(params, pose=1), depth)
    body = save_map_figure(fw, out / "fw_table2_obstacles_body.png", space="body",
                           title=f"Table 2, P = 1, depth {depth}")
    a, c = resolve_body(fw, DEMO_A), resolve_body(fw, DEMO_C)
    paths = {w: plan(fw, a, c, weight=w) for w in ("distance", "margin")}
    margin = paths["margin"]
    fig = save_path_figure(fw, margin, out / "plan_obstacles.png",
                           title=f"Table 2: margin-weighted path A {DEMO_A} -> C {DEMO_C}",
                           others={"distance path": paths["distance"]}, ends=("A", "C"))
    doc = out / "plan_obstacles.json"
    doc.write_text(json.dumps(plan_json(fw, margin)))
    W = params.W
    lines = [f"Table 2 with {len(obstacles)} obstacles ({EXAMPLE_OBSTACLES}: "
             f"{', '.join(o.name for o in obstacles)}; {world_caption(params)}), "
             f"FW {fw.stats.seconds:.2f} s"]
    for weight, path in paths.items():
        lines.append(f"  A {DEMO_A} -> C {DEMO_C}, {weight} weight: {path.length_body:.2f} m, "
                     f"min d*/W {path.min_d_star / W:.3f}, "
                     f"{'certified' if path.fully_certified else 'not fully certified'}, "
                     f"limbs at least {clearance(fw, path) * 1e3:.0f} mm from every obstacle "
                     f"at the {len(path.waypoints)} waypoints")
    lines.append(f"  wrote {body}, {fig}, {doc}")
    return lines


def demo(out_dir: str | Path) -> list[str]:
    """The demo's world figures: Table 1 in both worlds, the paper's Table 2 example with
    solid walls (no path), Figure 9's designs with solid walls and Table 2 around
    obstacles; the lines to print."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lines = table1_maps(out)
    cache = FwCache(capacity=8)
    table2 = replace(ClimberParams.from_name("table2"), solid_walls=True)
    fig, answers = save_no_path_figure(table2, out / "fw_table2_solid_ab.png", cache)
    lines.append(f"Table 2, the paper's A {DEMO_A} -> B {DEMO_B} with solid walls:")
    lines += [f"  {line}" for line in answers]
    lines.append(f"  wrote {fig}")
    lines += figure9(replace(ClimberParams.from_name("table1"), solid_walls=True), out,
                     suffix="_solid", what="Figure 9's designs")
    return lines + obstacles_demo(out, cache)
