"""Figures of plans and gaits: the paper's Figures 10 to 13 (Table 2) and 15 (Table 3).

* :func:`save_path_figure` - a path on the FW in body space (left elbow-down sheet; the
  parts of the path on the elbow-up sheet dashed) and in joint space (Figures 10, 12);
* :func:`save_profile_figure` - torques, tangential/normal contact force ratios and d*/W
  along the path, against body travel, with the limits drawn (Figures 11, 13);
* :func:`save_plan_figure` - both on one page (``fws plan --png``);
* :func:`save_gait_figure` - a climb: the feasible body regions of the successive stances,
  the transfer regions shaded, transfer points, footholds and the body path (Figure 15).

Every figure draws the world it was planned in: solid walls hatched (the source paper's
walls, which links may pass through, as lines), obstacles at their place, and the world in
the title. :func:`demo` writes all of them with the plan and gait JSON for ``make demo``:
the paper's figures in the paper's world, Figure 15's climb also with solid walls.

Example (not run as a doctest: drawing takes a second or two)::

    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=7)
    path = plan(fw, resolve_body(fw, DEMO_A), resolve_body(fw, DEMO_B), weight="margin")
    save_plan_figure(fw, path, "plan.png")

>>> sorted(PATH_COLOURS)
['bottleneck', 'distance', 'margin']
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from fws_planner.planning.gait import left_elbow_up
from fws_planner.viz import palette
from fws_planner.viz.captions import world_caption
from fws_planner.viz.figure_file import save_figure
from fws_planner.viz.maps import (
    draw_obstacles,
    draw_robot,
    draw_walls,
    legend_handles,
    plot_body_space,
    plot_joint_space,
    world_handles,
)

if TYPE_CHECKING:
    from fws_planner.core.params import ClimberParams
    from fws_planner.core.tree import ForceWorkspace
    from fws_planner.planning.gait import GaitPlan
    from fws_planner.planning.planner import PlannedPath

#: Colours of the three torques / two contacts.
JOINT_COLOURS = palette.JOINT_COLOURS
CONTACT_COLOURS = palette.CONTACT_COLOURS
PATH_COLOURS = palette.PATH_COLOURS

#: The demo's start A and goal B (body, m), either side of the obstacle by the right wall.
DEMO_A = (0.62, 0.60)
DEMO_B = (0.75, -0.10)


def _draw_body_path(ax, fw, path, colour: str, label: str | None,
                    sheet: str = "down", ends: tuple[str, str] = ("A", "B")) -> None:
    """The body path on the ``sheet`` (left elbow ``down`` or ``up``) map: solid where the
    path is on that sheet, dotted where it is on the other one; its start and end named
    ``ends``."""
    body = path.bodies
    on = left_elbow_up(fw.model, path.qs) == (sheet == "up")
    # extend each run by one point so the solid pieces join the dotted ones
    solid = on | np.concatenate([[False], on[:-1]])
    ax.plot(body[:, 0], np.where(solid, body[:, 1], np.nan), "-", color=colour, lw=2.2,
            label=label)
    off = ~on | np.concatenate([[False], ~on[:-1]])
    ax.plot(body[:, 0], np.where(off, body[:, 1], np.nan), ":", color=colour, lw=1.4)
    ax.plot(*body[0], "o", color="w", mec="k", ms=9, zorder=6)
    ax.plot(*body[-1], "s", color="w", mec="k", ms=9, zorder=6)
    ax.annotate(ends[0], body[0], xytext=(7, 6), textcoords="offset points", weight="bold")
    ax.annotate(ends[1], body[-1], xytext=(7, -13), textcoords="offset points", weight="bold")


def save_path_figure(fw: ForceWorkspace, path: PlannedPath, png: str | Path,
                     title: str | None = None,
                     others: dict[str, PlannedPath] | None = None,
                     ends: tuple[str, str] = ("A", "B")) -> Path:
    """Figures 10 / 12: ``path`` on the FW in body space (both sheets of the left limb's
    elbow) and in joint space; ``others`` (name -> path) are drawn thin for comparison;
    the start and end are named ``ends``. The title ends with the FW's world."""
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    W = fw.model.force_scale
    p = fw.model.params
    fig, axes = plt.subplots(1, 3, figsize=(17, 6.2))
    colour = PATH_COLOURS.get(path.weight, "k")
    for ax, sheet in zip(axes[:2], ("down", "up")):
        plot_body_space(fw, ax, elbow=sheet, robot_q=path.qs[0] if sheet == "down" else None,
                        title=f"body space, left elbow {sheet} (solid: path on this sheet)")
        for name, other in (others or {}).items():
            ax.plot(other.bodies[:, 0], other.bodies[:, 1], "-", color=palette.OTHER_PATH, lw=0.9,
                    alpha=0.7, label=f"{name} ({other.length_body:.2f} m)")
        _draw_body_path(ax, fw, path, colour,
                        f"{path.weight} path, {path.length_body:.2f} m, min d*/W "
                        f"{path.min_d_star / W:.3f}", sheet, ends)
        ax.set_ylim(-0.5 * (p.a + p.b), 1.0 * (p.a + p.b))
    axes[0].legend(loc="lower left", fontsize=8)
    ax_j = axes[2]
    plot_joint_space(fw, ax_j, title="joint space")
    for other in (others or {}).values():
        ax_j.plot(other.qs[:, 0], other.qs[:, 1], "-", color=palette.OTHER_PATH, lw=0.9, alpha=0.7)
    ax_j.plot(path.qs[:, 0], path.qs[:, 1], "-", color=colour, lw=2.2)
    ax_j.plot(*path.qs[0], "o", color="w", mec="k", ms=9)
    ax_j.plot(*path.qs[-1], "s", color="w", mec="k", ms=9)
    title = title or f"{path.weight}-weighted path (P = {fw.model.pose}, depth {fw.depth})"
    fig.suptitle(f"{title} ({world_caption(p)})")
    fig.legend(handles=legend_handles([fw]), loc="lower center", ncol=5, frameon=False)
    fig.tight_layout(rect=(0, 0.1, 1, 0.95))
    save_figure(fig, png, dpi=110)
    return png


def _profiles(axes, fw, path) -> None:
    p = fw.model.params
    body = path.bodies
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(body, axis=0), axis=1))])
    tau = np.array([w.torques for w in path.waypoints])
    ratio = np.array([w.friction_ratio for w in path.waypoints])
    d = np.array([w.d_star for w in path.waypoints]) / fw.model.force_scale
    ax_t, ax_f, ax_d = axes
    same = len(set(p.tau_max)) == 1 and len(set(p.tau_min)) == 1
    for i in range(tau.shape[1] if tau.ndim == 2 else 0):
        c = JOINT_COLOURS[i]
        ax_t.plot(s, tau[:, i], color=c, lw=1.8, label=f"tau{i + 1}")
        for lim in (p.tau_max[i], p.tau_min[i]):
            ax_t.axhline(lim, color="#555555" if same else c, ls="--", lw=1.0)
    ax_t.set_ylabel("joint torque (N m)")
    ax_t.legend(loc="upper right", fontsize=8, ncol=3)
    ax_t.set_title("torques at the margin-maximising squeeze (dashed: limits)", fontsize=10)
    for i, (name, mu) in enumerate((("left", p.mu_left), ("right", p.mu_right))):
        c = CONTACT_COLOURS[i]
        ax_f.plot(s, ratio[:, i], color=c, lw=1.8, label=f"{name} contact")
        ax_f.axhline(mu, color=c, ls="--", lw=1.0)
    ax_f.set_ylabel("|f_t| / f_n")
    ax_f.set_ylim(0, 1.15 * max(p.mu_left, p.mu_right))
    ax_f.legend(loc="upper right", fontsize=8)
    ax_f.set_title("tangential / normal contact force (dashed: friction coefficient)",
                   fontsize=10)
    ax_d.plot(s, d, color="k", lw=1.8)
    ax_d.axhline(0.0, color=palette.LIMIT, lw=1.0)
    ax_d.set_ylabel("d*/W")
    ax_d.set_xlabel("body travel along the path (m)")
    ax_d.set_ylim(bottom=min(0.0, float(np.min(d))) - 0.02)


def save_profile_figure(fw: ForceWorkspace, path: PlannedPath, png: str | Path,
                        title: str | None = None) -> Path:
    """Figures 11 / 13: torques (N m), friction ratios and d*/W along ``path``; the title
    ends with the FW's world."""
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True)
    _profiles(axes, fw, path)
    title = title or f"along the {path.weight} path ({path.length_body:.2f} m)"
    fig.suptitle(f"{title}\n({world_caption(fw.model.params)})", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save_figure(fig, png, dpi=120)
    return png


def save_plan_figure(fw: ForceWorkspace, path: PlannedPath, png: str | Path) -> Path:
    """``fws plan --png``: the path in body and joint space, and its profiles."""
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    W = fw.model.force_scale
    fig = plt.figure(figsize=(13, 9))
    grid = fig.add_gridspec(3, 3)
    ax_b = fig.add_subplot(grid[:2, 0])
    ax_j = fig.add_subplot(grid[:2, 1])
    axes = [fig.add_subplot(grid[0, 2]), fig.add_subplot(grid[1, 2]),
            fig.add_subplot(grid[2, 2])]
    plot_body_space(fw, ax_b, robot_q=path.qs[0], title="body space (left elbow down)")
    _draw_body_path(ax_b, fw, path, PATH_COLOURS.get(path.weight, "k"),
                    f"{path.length_body:.2f} m, min d*/W {path.min_d_star / W:.3f} "
                    "(dotted: left elbow up)")
    ax_b.legend(loc="lower left", fontsize=8)
    plot_joint_space(fw, ax_j, title="joint space")
    ax_j.plot(path.qs[:, 0], path.qs[:, 1], "-", color=PATH_COLOURS.get(path.weight, "k"),
              lw=2.0)
    _profiles(axes, fw, path)
    for ax in axes:
        ax.title.set_fontsize(8)
    fig.suptitle(f"{path.weight}-weighted plan, P = {fw.model.pose}, depth {fw.depth} "
                 f"({world_caption(fw.model.params)})")
    fig.legend(handles=legend_handles([fw]), loc="lower left", ncol=2, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    save_figure(fig, png, dpi=110)
    return png


# --------------------------------------------------------------------------- gait
def _stance_mask(fw, stance, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Body positions (world grid) in a feasible cell of the stance's FW, either elbow."""
    from fws_planner.core.robot import FEASIBLE
    from fws_planner.planning.cells import planner_cells

    local = np.stack([X.ravel(), Y.ravel() - stance.y_left], axis=-1)
    cells = planner_cells(fw)
    mask = np.zeros(local.shape[0], dtype=bool)
    for elbow in ("down", "up"):
        q = fw.model.ik_body(local, elbow=elbow)
        ok = np.all(np.isfinite(q), axis=-1)
        leaf = cells.leaf(fw, q[ok])
        m = np.zeros_like(mask)
        m[np.nonzero(ok)[0]] = fw.label[leaf] == FEASIBLE
        mask |= m
    return mask.reshape(X.shape)


def save_gait_figure(params: ClimberParams, gait: GaitPlan, png: str | Path,
                     resolution: float = 0.01) -> Path:
    """Figure 15: the climb in ``world`` (raster ``resolution`` in m)."""
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    bodies = np.vstack([seg.path.bodies for seg in gait.segments])
    ys = [s.y_left for s in gait.stances] + [s.y_right for s in gait.stances]
    y_lo = min(min(ys), float(bodies[:, 1].min())) - 0.3
    y_hi = max(max(ys), float(bodies[:, 1].max())) + 0.3
    xs = np.arange(resolution / 2, params.L, resolution)
    yy = np.arange(y_lo, y_hi, resolution)
    X, Y = np.meshgrid(xs, yy)
    height = y_hi - y_lo
    fig, ax = plt.subplots(figsize=(5.2 + 0.5, max(6.0, 3.3 * height)))
    cmap = plt.get_cmap("tab10")
    for k, (stance, fw) in enumerate(zip(gait.stances, gait.fws)):
        mask = _stance_mask(fw, stance, X, Y).astype(float)
        colour = cmap(k % 10)
        ax.contourf(X, Y, mask, levels=[0.5, 1.5], colors=[colour], alpha=0.13)
        ax.contour(X, Y, mask, levels=[0.5], colors=[colour], linewidths=0.8)
    for region in gait.regions:
        if len(region) == 0:
            continue
        grid = np.zeros(X.shape, dtype=bool)
        ix = np.clip(np.round((region[:, 0] - xs[0]) / resolution).astype(int), 0, xs.size - 1)
        iy = np.clip(np.round((region[:, 1] - yy[0]) / resolution).astype(int), 0, yy.size - 1)
        grid[iy, ix] = True
        # the region raster is coarser than the figure's: close the gaps
        from scipy.ndimage import binary_closing, binary_dilation

        grid = binary_closing(binary_dilation(grid, iterations=1), iterations=1)
        ax.contourf(X, Y, grid.astype(float), levels=[0.5, 1.5], colors=["#404040"],
                    alpha=0.45)
    draw_walls(ax, params, y_lo, y_hi)
    draw_obstacles(ax, params.obstacles)
    for seg in gait.segments:
        b = seg.path.bodies
        ax.plot(b[:, 0], b[:, 1], "-", color="k", lw=1.8)
    for t in gait.transfers:
        ax.plot(*t.body, "*", color=palette.TRANSFER_STAR, mec="k", ms=14, zorder=5)
        ax.annotate(f"{t.from_index}->{t.to_index}", t.body, xytext=(7, -3),
                    textcoords="offset points", fontsize=8)
    for s in gait.stances:
        for x, y, limb in ((0.0, s.y_left, s.left), (params.L, s.y_right, s.right)):
            ax.plot(x, y, "o", color=palette.FOOTHOLD, mec="k", ms=7, zorder=6)
            ax.annotate(limb.replace("limb_", ""), (x, y),
                        xytext=(-12 if x == 0 else 6, -3), textcoords="offset points",
                        fontsize=8)
    first, last = gait.segments[0], gait.segments[-1]
    draw_robot(ax, gait.stances[0].model(params), first.path.qs[0],
               y_offset=gait.stances[0].y_left, color="#333333", label="start")
    draw_robot(ax, gait.stances[-1].model(params), last.path.qs[-1],
               y_offset=gait.stances[-1].y_left, color="#0b3d91", label="end")
    ax.set_xlim(-0.12 * params.L, 1.12 * params.L)
    ax.set_ylim(y_lo, y_hi)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_title(f"gait: {len(gait.stances)} stances, climbed {gait.climbed:.2f} m\n"
                 f"({world_caption(params)})", fontsize=10)
    handles = [
        Patch(facecolor="#bbbbbb", alpha=0.5, label="feasible, one stance each"),
        Patch(facecolor="#404040", alpha=0.6, label="transfer region"),
        Line2D([], [], marker="*", color=palette.TRANSFER_STAR, mec="k", ls="", ms=12,
               label="transfer point"),
        Line2D([], [], color="k", lw=1.8, label="body path"),
        Line2D([], [], marker="o", color=palette.FOOTHOLD, mec="k", ls="", label="foothold"),
        *world_handles(params),
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2,
              fontsize=8, frameon=False)
    fig.tight_layout()
    save_figure(fig, png, dpi=120)
    return png


# --------------------------------------------------------------------------- demo
def plan_figures(fw: ForceWorkspace, a: np.ndarray, b: np.ndarray,
                 out_dir: Path) -> tuple[list[Path], list[str]]:
    """Figures 10-13 for the pair a -> b (rad): the distance and margin paths (each with
    the other weights' paths drawn thin) and their profiles; ``plan_<weight>.json`` for the
    three weights. Returns (files, lines to print)."""
    from fws_planner.planning.planner import WEIGHTS, plan

    paths = {}
    for weight in WEIGHTS:
        t0 = time.perf_counter()
        paths[weight] = plan(fw, a, b, weight=weight)
        paths[weight].stats["seconds_wall"] = time.perf_counter() - t0
    W = fw.model.force_scale
    files, lines = [], []
    for weight, (fig_path, fig_prof) in (("distance", (10, 11)), ("margin", (12, 13))):
        path = paths[weight]
        files.append(save_path_figure(
            fw, path, out_dir / f"fig{fig_path}_{weight}_path.png",
            title=f"Figure {fig_path}: {weight}-weighted path, Table 2 (A -> B)",
            others={f"{w} path": p for w, p in paths.items() if w != weight}))
        files.append(save_profile_figure(
            fw, path, out_dir / f"fig{fig_prof}_{weight}_profiles.png",
            title=f"Figure {fig_prof}: torques and contact force ratios along the {weight} "
                  "path"))
    for weight, path in paths.items():
        (out_dir / f"plan_{weight}.json").write_text(json.dumps(plan_json(fw, path)))
        lines.append(f"Table 2, A {DEMO_A} -> B {DEMO_B}, {weight} weight: "
                     f"{path.length_body:.2f} m of body travel, min d*/W "
                     f"{path.min_d_star / W:.3f}, cost under its weight {path.cost:.4g} m, "
                     f"{'certified' if path.fully_certified else 'not fully certified'}, "
                     f"{len(path.waypoints)} waypoints, {path.stats['seconds'] * 1e3:.0f} ms")
    lines.append("  (paper: the d*-based path is about 1.9 m against 0.73 m for the shortest)")
    return files, lines


def plan_json(fw: ForceWorkspace, path: PlannedPath) -> dict:
    """A demo plan's JSON: the path, ``params``, ``world`` and ``pose``."""
    params = fw.model.params
    return {**path.to_dict(), "params": params.to_dict(), "world": params.world_dict(),
            "pose": fw.model.pose}


def gait_demo(params: ClimberParams, out_dir: Path, suffix: str, cache) -> tuple[Path, str]:
    """Figure 15: the 2 m climb of ``params`` over generated footholds, written to
    ``fig15_gait<suffix>.png`` and ``gait<suffix>.json``; (figure, line to print)."""
    from fws_planner.planning.gait import plan_climb

    t0 = time.perf_counter()
    gait = plan_climb(params, 2.0, depth=7, cache=cache)
    dt = time.perf_counter() - t0
    fig = save_gait_figure(params, gait, out_dir / f"fig15_gait{suffix}.png")
    (out_dir / f"gait{suffix}.json").write_text(json.dumps({
        **gait.to_dict(), "params": params.to_dict(), "world": params.world_dict(),
        "stats": gait.stats}))
    return fig, (f"Table 3 gait ({world_caption(params)}): climbed {gait.climbed:.2f} m in "
                 f"{len(gait.transfers)} pull-ups ({len(gait.stances)} stances, "
                 f"{gait.stats['distinct_fws']} distinct FWs, {gait.stats['fw_builds']} "
                 f"built), min transfer d*/W {gait.stats['min_transfer_d_star'] / params.W:.2f}"
                 f", {dt:.2f} s")


def demo(out_dir: Path) -> list[str]:
    """Write Figures 10-13 (Table 2) and 15 (Table 3) in the paper's world (walls not
    solid) with the plan / gait JSON, Figure 15's climb with solid walls
    (``fig15_gait_solid.png``), and the climb through holds (solid walls)."""
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.params import ClimberParams
    from fws_planner.planning.cache import FwCache
    from fws_planner.planning.planner import resolve_body

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = []
    cache = FwCache(capacity=32)
    p2 = ClimberParams.from_name("table2").paper_world()  # the paper's A -> B
    fw, _ = cache.get_or_build(PlanarClimber(p2, pose=1), 7)
    a, b = resolve_body(fw, DEMO_A), resolve_body(fw, DEMO_B)
    from fws_planner.planning.graph import components, search_graph

    t0 = time.perf_counter()
    graph = search_graph(fw)
    components(fw)
    lines.append(f"Table 2 FW (depth 7, {world_caption(p2)}) {fw.stats.seconds:.2f} s, "
                 f"search graph {graph.number_of_nodes()} cells / {graph.number_of_edges()} "
                 f"edges {(time.perf_counter() - t0) * 1e3:.0f} ms")
    files, more = plan_figures(fw, a, b, out_dir)
    lines += more
    p3 = ClimberParams.from_name("table3")
    for params, suffix in ((p3.paper_world(), ""), (p3, "_solid")):
        fig, line = gait_demo(params, out_dir, suffix, cache)
        files.append(fig)
        lines.append(line)
    lines.append("  wrote " + ", ".join(str(f) for f in files))
    lines.append(f"  wrote {out_dir / 'plan_distance.json'}, {out_dir / 'plan_margin.json'}, "
                 f"{out_dir / 'gait.json'}, {out_dir / 'gait_solid.json'}")
    from fws_planner.viz.holds_figures import holds_demo

    lines += holds_demo(out_dir, cache)
    return lines
