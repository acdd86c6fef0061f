"""Figures of force workspaces (matplotlib, Agg backend; nothing is shown on screen).

Colours (the same in every figure): dark grey = out of reach (kinematic), red =
constraint obstacle (torque, friction or joint limit violated everywhere in the cell),
green = feasible (every constraint holds with margin d* > 0 in the whole cell), light
orange = mixed (unresolved at the finest depth; never planned through).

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

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from fws_planner.core.bodyspace import CATEGORY_NAMES, FREE, body_map, leaf_categories
from fws_planner.core.robot import FEASIBLE
from fws_planner.viz import palette
from fws_planner.viz.figure_file import save_figure

if TYPE_CHECKING:
    from types import SimpleNamespace

    from matplotlib.axes import Axes

    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.tree import ForceWorkspace

COLOURS = palette.CATEGORY_COLOURS
CMAP = ListedColormap(COLOURS)


def legend_handles() -> list[Patch]:
    return [Patch(facecolor=c, edgecolor="k", lw=0.5, label=n)
            for c, n in zip(COLOURS, CATEGORY_NAMES)]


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


def draw_walls(ax: Axes, model: PlanarClimber | SimpleNamespace, y_lo: float, y_hi: float,
               x_offset: float = 0.0) -> None:
    for x in (0.0, model.params.L):
        ax.plot([x + x_offset] * 2, [y_lo, y_hi], color=palette.FOOTHOLD, lw=3,
                solid_capstyle="butt")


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
    ax.imshow(bm.category, origin="lower", extent=bm.extent, cmap=CMAP, vmin=-0.5, vmax=3.5,
              interpolation="nearest")
    draw_walls(ax, fw.model, bm.extent[2], bm.extent[3])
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


def save_map_figure(fw: ForceWorkspace, path: str | Path, space: str = "joint") -> Path:
    """Write the FW figure in ``space`` ``"joint"`` or ``"body"`` (both elbow branches)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if space == "joint":
        fig, ax = plt.subplots(figsize=(6.4, 6.0))
        plot_joint_space(fw, ax)
    else:
        fig, axes = plt.subplots(1, 2, figsize=(11, 5.6))
        for ax, elbow in zip(axes, ("down", "up")):
            plot_body_space(fw, ax, elbow=elbow)
    fig.legend(handles=legend_handles(), loc="lower center", ncol=4, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    save_figure(fig, path, dpi=130)
    return path
