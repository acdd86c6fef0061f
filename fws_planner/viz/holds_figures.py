"""A climb over its holds (Figure 15 style): the holds drawn by friction coefficient.

:func:`save_holds_figure` draws, in ``world``, the walls and every hold of the climb
coloured by its coefficient (:data:`fws_planner.viz.palette.HOLD_FRICTION`, slippery red
to grippy green; the holds stood on are larger, edged in black and named by the limb
placed there), the feasible body region of each stance, the transfer regions, the body
path, the transfer points, the robot at the start and the end, and the world: solid walls
hatched (or the paper's walls as lines) and the obstacles at their heights. A climb that does not
reach its height is drawn the same way, with the reason in the title.
:func:`holds_demo` plans the climb of ``config/holds_example.yaml`` and writes the figure
and the JSON (for the package demo).

Example (not run: it builds FWs)::

    from fws_planner.planning.gait import climb_through_holds
    from fws_planner.planning.holds import load_holds
    gait = climb_through_holds(params, 3.0, load_holds("config/holds_example.yaml"))
    save_holds_figure(params, gait, "out/fig16_holds.png")
"""

from __future__ import annotations

import json
import textwrap
import time
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from fws_planner.planning.stance_raster import feasible_at
from fws_planner.viz import palette
from fws_planner.viz.captions import world_caption
from fws_planner.viz.figure_file import save_figure
from fws_planner.viz.maps import draw_obstacles, draw_robot, draw_walls, world_handles

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fws_planner.core.params import ClimberParams
    from fws_planner.planning.cache import FwCache
    from fws_planner.planning.gait import GaitPlan

#: The example hold file of the demo and its climb (m).
EXAMPLE_HOLDS = "holds_example.yaml"
EXAMPLE_CLIMB = 3.0


def friction_colours() -> tuple[LinearSegmentedColormap, Normalize]:
    """The colour map and normalisation of hold coefficients (from the palette)."""
    cmap = LinearSegmentedColormap.from_list("hold_friction", palette.HOLD_FRICTION)
    return cmap, Normalize(*palette.HOLD_FRICTION_RANGE)


def _regions(ax: Axes, gait: GaitPlan, X: np.ndarray, Y: np.ndarray) -> None:
    """Each stance's feasible body region (outlined), and the transfer regions: one dark
    square per raster point of the transfer raster."""
    pts = np.stack([X.ravel(), Y.ravel()], axis=-1)
    cmap = plt.get_cmap("tab10")
    for k, (stance, fw) in enumerate(zip(gait.stances, gait.fws)):
        mask = feasible_at(fw, stance.y_left, pts).reshape(X.shape).astype(float)
        ax.contourf(X, Y, mask, levels=[0.5, 1.5], colors=[cmap(k % 10)], alpha=0.10)
        ax.contour(X, Y, mask, levels=[0.5], colors=[cmap(k % 10)], linewidths=0.7)
    side = float(gait.stats.get("resolution", 0.02))
    squares = [Rectangle((x - side / 2, y - side / 2), side, side)
               for region in gait.regions for x, y in region]
    if squares:
        ax.add_collection(PatchCollection(squares, facecolor="#404040", edgecolor="none",
                                          alpha=0.45, zorder=2))


def _holds(ax: Axes, params: ClimberParams, gait: GaitPlan, cmap, norm) -> None:
    """Every hold by coefficient; the ones stood on larger, named by their limb."""
    used: dict[tuple[str, int], str] = {}
    for s in gait.stances:
        for wall, hold, limb in (("left", s.hold_left, s.left), ("right", s.hold_right,
                                                                  s.right)):
            if hold is not None:
                used.setdefault((wall, hold), limb)
    if gait.holds is None:
        return
    for i, h in enumerate(gait.holds):
        x = 0.0 if h.wall == "left" else params.L
        mine = (h.wall, i) in used
        ax.plot(x, h.y, "o", color=cmap(norm(h.mu)), mec="k" if mine else "#777777",
                mew=1.4 if mine else 0.6, ms=10 if mine else 6, zorder=6 if mine else 5)
        if mine:
            ax.annotate(used[(h.wall, i)].replace("limb", "L"), (x, h.y),
                        xytext=(-20 if x == 0 else 8, -3), textcoords="offset points",
                        fontsize=7)


def save_holds_figure(params: ClimberParams, gait: GaitPlan, png: str | Path,
                      resolution: float = 0.01) -> Path:
    """The climb over its holds (raster ``resolution`` m); returns the file written.

    Parameters
    ----------
    params : ClimberParams
        The climber (walls ``L`` apart).
    gait : GaitPlan
        A climb through holds (``gait.holds`` set), reached or not.
    png : str or pathlib.Path
        The figure file.
    resolution : float
        Raster of the feasible regions drawn (m).

    Returns
    -------
    pathlib.Path
        ``png``.
    """
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    bodies = np.vstack([seg.path.bodies for seg in gait.segments])
    ys = [s.y_left for s in gait.stances] + [s.y_right for s in gait.stances]
    if gait.holds is not None:
        ys += [h.y for h in gait.holds]
    y_lo = min(min(ys), float(bodies[:, 1].min())) - 0.2
    y_hi = max(max(ys), float(bodies[:, 1].max())) + 0.2
    X, Y = np.meshgrid(np.arange(resolution / 2, params.L, resolution),
                       np.arange(y_lo, y_hi, resolution))
    fig, ax = plt.subplots(figsize=(6.0, max(6.0, 2.4 * (y_hi - y_lo))))
    _regions(ax, gait, X, Y)
    draw_walls(ax, params, y_lo, y_hi)
    draw_obstacles(ax, params.obstacles)  # walls' frame: the heights of the holds
    for seg in gait.segments:
        ax.plot(seg.path.bodies[:, 0], seg.path.bodies[:, 1], "-", color="k", lw=1.6)
    for t in gait.transfers:
        ax.plot(*t.body, "*", color=palette.TRANSFER_STAR, mec="k", ms=12, zorder=7)
    cmap, norm = friction_colours()
    _holds(ax, params, gait, cmap, norm)
    first, last = gait.segments[0], gait.segments[-1]
    draw_robot(ax, gait.stances[0].model(params), first.path.qs[0],
               y_offset=gait.stances[0].y_left, color="#333333", label="start")
    draw_robot(ax, gait.stances[-1].model(params), last.path.qs[-1],
               y_offset=gait.stances[-1].y_left, color="#0b3d91", label="end")
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, fraction=0.05, pad=0.08, label="hold friction coefficient μ")
    ax.set_xlim(-0.15 * params.L, 1.15 * params.L)
    ax.set_ylim(y_lo, y_hi)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    n = len(gait.holds) if gait.holds is not None else 0
    if gait.reached:
        title = (f"climb through {n} holds: {len(gait.transfers)} transfers, "
                 f"climbed {gait.climbed:.2f} m")
    else:
        title = "\n".join(textwrap.wrap(f"no climb: {gait.reason}", 60))
    title += f"\n({world_caption(params)})"
    ax.set_title(title, fontsize=9)
    handles = [Patch(facecolor=colour, alpha=alpha, label=label) for colour, alpha, label in
               (("#bbbbbb", 0.5, "feasible, one stance each"),
                ("#404040", 0.6, "transfer region"))]
    marks = (("transfer point", {"marker": "*", "color": palette.TRANSFER_STAR, "mec": "k",
                                 "ls": "", "ms": 11}),
             ("body path", {"color": "k", "lw": 1.6}),
             ("hold stood on", {"marker": "o", "color": "#bbbbbb", "mec": "k", "ls": "",
                                "ms": 9}),
             ("other hold", {"marker": "o", "color": "#bbbbbb", "mec": "#777777", "ls": "",
                             "ms": 6}))
    handles += [Line2D([], [], label=label, **style) for label, style in marks]
    handles += world_handles(params)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2,
              fontsize=8, frameon=False)
    fig.tight_layout()
    save_figure(fig, png, dpi=120)
    return png


def holds_demo(out_dir: str | Path, cache: FwCache | None = None) -> list[str]:
    """Plan the 3 m climb of Table 3 through ``config/holds_example.yaml`` and write
    ``fig16_holds.png`` and ``holds_gait.json`` into ``out_dir``; the demo's lines.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (made if missing).
    cache : FwCache, optional
        FW cache to share with the rest of the demo.

    Returns
    -------
    list of str
        What was done, for the demo's report.
    """
    from fws_planner.core.files import json_safe
    from fws_planner.core.params import ClimberParams, config_dir
    from fws_planner.planning.gait import climb_through_holds
    from fws_planner.planning.holds import load_holds

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    params = ClimberParams.from_name("table3")
    holds = load_holds(config_dir() / EXAMPLE_HOLDS)
    t0 = time.perf_counter()
    gait = climb_through_holds(params, EXAMPLE_CLIMB, holds, depth=7, cache=cache)
    dt = time.perf_counter() - t0
    fig = save_holds_figure(params, gait, out_dir / "fig16_holds.png")
    doc = {**gait.to_dict(), "params": params.to_dict(), "world": params.world_dict(),
           "stats": json_safe(gait.stats)}
    (out_dir / "holds_gait.json").write_text(json.dumps(doc))
    sg = gait.stats["stance_graph"]
    mus = sorted({round(s.mu_left, 3) for s in gait.stances}
                 | {round(s.mu_right, 3) for s in gait.stances})
    return [f"Table 3 through {len(holds)} holds ({EXAMPLE_HOLDS}, {world_caption(params)}): "
            f"{'climbed' if gait.reached else 'no climb, reached'} {gait.climbed:.2f} m in "
            f"{len(gait.transfers)} transfers on holds of mu {mus}, stance graph "
            f"{sg['stances']} stances ({sg['stances_refined']} refined), "
            f"{gait.stats['fw_builds']} FWs built, {dt:.2f} s",
            f"  wrote {fig}, {out_dir / 'holds_gait.json'}"]
