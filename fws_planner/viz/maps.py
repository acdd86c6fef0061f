"""Figures of force workspaces (matplotlib, Agg backend; nothing is shown on screen).

Colours (the same in every figure, :data:`fws_planner.viz.palette.CATEGORY_COLOURS`): dark
grey = out of reach (kinematic), red = force obstacle (a torque or friction limit violated
everywhere in the cell), green = feasible (every constraint holds with margin d* > 0 in
the whole cell), light orange = mixed (unresolved at the finest depth; never planned
through), orange = joint-range obstacle, purple = geometric obstacle (a knee or the body in
a solid wall, a link on an obstacle, or the limbs touching). Solid walls are drawn as
hatched bands at x <= 0 and x >= L, obstacle polygons filled and named, both in
:data:`fws_planner.viz.palette.SOLID`; in the source paper's world (walls not solid) the
walls are thin lines. Every map's title says which world it shows
(:func:`fws_planner.viz.captions.world_caption`).

Example
-------
>>> import tempfile, pathlib
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=4)
>>> out = pathlib.Path(tempfile.mkdtemp()) / "fw.png"
>>> save_map_figure(fw, out, space="joint").is_file()
True
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle

from fws_planner.core.bodyspace import (
    CATEGORY_NAMES,
    FREE,
    OBSTACLE,
    OUT_OF_REACH,
    UNRESOLVED,
    body_map,
    leaf_categories,
)
from fws_planner.core.robot import FEASIBLE
from fws_planner.viz import palette
from fws_planner.viz.captions import world_caption
from fws_planner.viz.figure_file import save_figure

if TYPE_CHECKING:
    from types import SimpleNamespace

    from matplotlib.axes import Axes

    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.obstacles import Obstacle
    from fws_planner.core.params import ClimberParams
    from fws_planner.core.tree import ForceWorkspace

COLOURS = palette.CATEGORY_COLOURS
CMAP = ListedColormap(COLOURS)
#: The colour range of the category rasters: category k is colour k.
CATEGORY_RANGE = {"vmin": -0.5, "vmax": len(COLOURS) - 0.5}
#: Categories every map's legend lists; the others (joint-range, geometric) only where
#: they occur.
ALWAYS_LISTED = (OUT_OF_REACH, OBSTACLE, FREE, UNRESOLVED)
#: Hatch of solid walls, and of obstacle polygons.
WALL_HATCH, OBSTACLE_HATCH = "////", "xxxx"


def legend_handles(fws: Sequence[ForceWorkspace] = (),
                   params: ClimberParams | None = None,
                   world: bool = True) -> list[Patch | Line2D]:
    """Legend entries: the categories (joint-range and geometric obstacles only if one of
    ``fws`` has them, all six if ``fws`` is empty), then, if ``world``, the walls and
    obstacles of ``params`` (default: those of the first FW)."""
    if fws:
        present = set(np.unique(np.concatenate([leaf_categories(fw) for fw in fws])).tolist())
        shown = sorted(set(ALWAYS_LISTED) | present)
    else:
        shown = list(range(len(COLOURS)))
    handles: list[Patch | Line2D] = [
        Patch(facecolor=COLOURS[c], edgecolor="k", lw=0.5, label=CATEGORY_NAMES[c])
        for c in shown]
    if params is None and fws:
        params = fws[0].model.params
    if params is not None and world:
        handles += world_handles(params)
    return handles


def world_handles(params: ClimberParams) -> list[Patch | Line2D]:
    """Legend entries of the walls (solid or not) and of the obstacle polygons."""
    if params.solid_walls:
        out: list[Patch | Line2D] = [Patch(facecolor="white", edgecolor=palette.SOLID,
                                           hatch=WALL_HATCH, label="solid wall")]
    else:
        out = [Line2D([], [], color=palette.FOOTHOLD, lw=3, label="wall (not solid)")]
    if params.obstacles:
        out.append(Patch(facecolor=palette.SOLID, edgecolor="white", hatch=OBSTACLE_HATCH,
                         label="obstacle (polygon)"))
    return out


def plot_joint_space(fw: ForceWorkspace, ax: Axes | None = None,
                     title: str | None = None) -> Axes:
    """Leaves of ``fw`` as rectangles in (q1, q2) (rad) (Figure 7 style)."""
    ax = ax or plt.gca()
    lo, hi = fw.lo, fw.hi
    cats = leaf_categories(fw)
    verts = np.stack([
        np.stack([lo[:, 0], lo[:, 1]], -1), np.stack([hi[:, 0], lo[:, 1]], -1),
        np.stack([hi[:, 0], hi[:, 1]], -1), np.stack([lo[:, 0], hi[:, 1]], -1),
    ], axis=1)
    coll = PolyCollection(verts, facecolors=[COLOURS[c] for c in cats],
                          edgecolors="#00000022", linewidths=0.2)
    ax.add_collection(coll)
    ax.set_xlim(fw.model.lower[0], fw.model.upper[0])
    ax.set_ylim(fw.model.lower[1], fw.model.upper[1])
    ax.set_aspect("equal")
    ax.set_xlabel("q1 (rad)")
    ax.set_ylabel("q2 (rad)")
    ax.set_title(title or f"FW in joint space, P = {fw.model.pose}, depth {fw.depth}")
    return ax


def draw_robot(ax: Axes, model: PlanarClimber, q: np.ndarray, x_offset: float = 0.0,
               y_offset: float = 0.0, color: str = "k", label: str | None = "robot") -> None:
    """Draw the two limbs of ``model`` at configuration q (rad) in ``world`` (m)."""
    J1, X2, J3 = model.points(np.asarray(q, dtype=float))
    p = model.params
    xs = [0.0, float(J1[0]), float(X2[0]), float(J3[0]), p.L]
    ys = [0.0, float(J1[1]), float(X2[1]), float(J3[1]), p.h]
    ax.plot(np.add(xs, x_offset), np.add(ys, y_offset), "-o", color=color, lw=2.0, ms=4,
            label=label)
    ax.plot(xs[2] + x_offset, ys[2] + y_offset, "s", color=color, ms=8)


def draw_walls(ax: Axes, world: PlanarClimber | ClimberParams | SimpleNamespace, y_lo: float,
               y_hi: float, x_offset: float = 0.0) -> None:
    """The walls x = 0 and x = L from ``y_lo`` to ``y_hi`` (m) of ``world`` (a model, or
    parameters, or anything with ``.params``): solid walls as hatched bands beyond each
    wall's face, the source paper's walls as lines."""
    p = getattr(world, "params", world)
    for x in (0.0, p.L):
        if getattr(p, "solid_walls", False):
            width = 0.5 * p.L  # beyond every figure's x limits
            left = x + x_offset - width if x == 0.0 else x + x_offset
            ax.add_patch(Rectangle((left, y_lo), width, y_hi - y_lo, facecolor="white",
                                   edgecolor=palette.SOLID, hatch=WALL_HATCH, lw=0.0,
                                   alpha=0.9, zorder=1.5))
            ax.plot([x + x_offset] * 2, [y_lo, y_hi], color=palette.SOLID, lw=1.6,
                    solid_capstyle="butt", zorder=1.6)
        else:
            ax.plot([x + x_offset] * 2, [y_lo, y_hi], color=palette.FOOTHOLD, lw=3,
                    solid_capstyle="butt")


def draw_obstacles(ax: Axes, obstacles: Sequence[Obstacle], y_offset: float = 0.0,
                   names: bool = True) -> None:
    """The obstacle polygons (their frame, m, moved up by ``y_offset``), filled and
    hatched, outlined so that they stand out on a geometric obstacle, each named just
    above it."""
    for ob in obstacles:
        pts = np.asarray(ob.points, dtype=float) + [0.0, y_offset]
        ax.add_patch(Polygon(pts, closed=True, facecolor=palette.SOLID, edgecolor="white",
                             hatch=OBSTACLE_HATCH, lw=2.2, zorder=3))
        ax.add_patch(Polygon(pts, closed=True, fill=False, edgecolor="k", lw=0.9, zorder=3.1))
        if names:
            top = float(pts[:, 1].max())
            ax.annotate(ob.name, (float(pts[:, 0].mean()), top), xytext=(0, 3),
                        textcoords="offset points", ha="center", va="bottom", fontsize=7,
                        zorder=3.2, bbox={"boxstyle": "round,pad=0.15", "fc": "white",
                                          "ec": "none", "alpha": 0.85})


def best_configuration(fw: ForceWorkspace) -> np.ndarray | None:
    """Centre (rad) of the feasible leaf with the largest d*, or None if there is none."""
    feas = np.nonzero(fw.label == FEASIBLE)[0]
    if feas.size == 0:
        return None
    return fw.centres[feas[np.nanargmax(fw.d_star[feas])]]


def plot_body_space(fw: ForceWorkspace, ax: Axes | None = None, elbow: str = "down",
                    resolution: float | None = None, robot_q: np.ndarray | None = None,
                    title: str | None = None, y_offset: float = 0.0) -> Axes:
    """The FW over body positions (m; raster ``resolution`` m, ``robot_q`` rad) (Figure 8
    style) with the robot in a feasible pose."""
    ax = ax or plt.gca()
    p = fw.model.params
    res = resolution or (p.a + p.b) / 150
    bm = body_map(fw, resolution=res, elbow=elbow, y_offset=y_offset)
    ax.set_facecolor(COLOURS[0])  # beyond the raster: out of reach as well
    ax.imshow(bm.category, origin="lower", extent=bm.extent, cmap=CMAP, **CATEGORY_RANGE,
              interpolation="nearest")
    draw_walls(ax, fw.model, bm.extent[2], bm.extent[3])
    draw_obstacles(ax, p.obstacles, y_offset=y_offset)
    if robot_q is None:
        ok = bm.category == FREE
        # prefer a pose in the middle third of the gap: the most telling picture
        mid = ok & (np.abs(bm.x[None, :] - p.L / 2) < p.L / 6)
        ok = mid if mid.any() else ok
        if ok.any():
            leaf = bm.leaf[ok]
            best = np.nanargmax(fw.d_star[leaf])
            robot_q = bm.q[ok][best]
    if robot_q is not None:
        draw_robot(ax, fw.model, robot_q, y_offset=y_offset)
    ax.set_xlim(-0.15 * p.L, 1.15 * p.L)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_title(title or f"FW in body space, P = {fw.model.pose}, left elbow {elbow}")
    return ax


def save_map_figure(fw: ForceWorkspace, path: str | Path, space: str = "joint",
                    title: str | None = None) -> Path:
    """Write the FW figure in ``space`` ``"joint"`` or ``"body"`` (both elbow branches),
    titled ``title`` (default: the world it was built in).

    Parameters
    ----------
    fw : ForceWorkspace
        The map.
    path : str or pathlib.Path
        The PNG file.
    space : str
        ``"joint"`` (q1, q2 in rad; Figure 7 style) or ``"body"`` (body positions in m;
        Figure 8 style).
    title : str, optional
        The figure's title; the world's caption is appended to it.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    world = world_caption(fw.model.params)
    if space == "joint":
        fig, ax = plt.subplots(figsize=(6.4, 6.4))
        plot_joint_space(fw, ax)
        ncol = 3
    else:
        fig, axes = plt.subplots(1, 2, figsize=(11, 6.0))
        for ax, elbow in zip(axes, ("down", "up")):
            plot_body_space(fw, ax, elbow=elbow)
        ncol = 4
    fig.suptitle(f"{title} ({world})" if title else world, fontsize=10)
    handles = legend_handles([fw], world=space != "joint")
    fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False, fontsize=9)
    rows = -(-len(handles) // ncol)
    fig.tight_layout(rect=(0, 0.035 * rows + 0.01, 1, 0.97))
    save_figure(fig, path, dpi=130)
    return path
