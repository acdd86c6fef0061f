"""Figures in the robot's world: every category in its own colour, solid walls hatched in
the palette's colour, obstacle polygons where they are (gaits: at world heights), legends
with the categories and the world present, titles naming the world."""

from __future__ import annotations

from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import Normalize, to_hex
from matplotlib.patches import Polygon, Rectangle

from fws_planner.core.bodyspace import CATEGORY_NAMES, GEOMETRIC, JOINT_RANGE
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.obstacles import Obstacle, load_obstacles
from fws_planner.core.params import ClimberParams, config_dir
from fws_planner.core.tree import build_force_workspace
from fws_planner.viz import maps, palette
from fws_planner.viz.captions import world_caption

PIPE = Obstacle("pipe", ((0.674, 0.431), (0.701, 0.404), (0.739, 0.404), (0.766, 0.431),
                         (0.766, 0.469), (0.739, 0.496), (0.701, 0.496), (0.674, 0.469)))


@pytest.fixture
def captured(monkeypatch):
    """The figures the viz modules would save, kept open for inspection."""
    figs = []

    def keep(fig, path, dpi, metadata=None):
        figs.append(fig)
        return path

    for module in ("maps", "plan_figures", "holds_figures", "world_figures"):
        monkeypatch.setattr(f"fws_planner.viz.{module}.save_figure", keep)
    yield figs
    for fig in figs:
        plt.close(fig)


def _fw(params: ClimberParams, depth: int = 5, pose: int = 1):
    return build_force_workspace(PlanarClimber(params, pose=pose), depth=depth)


def test_each_category_is_drawn_in_its_own_colour():
    norm = Normalize(**maps.CATEGORY_RANGE)
    drawn = [to_hex(maps.CMAP(norm(k))) for k in range(len(CATEGORY_NAMES))]
    assert drawn == [to_hex(c) for c in palette.CATEGORY_COLOURS]
    assert len(set(drawn)) == len(drawn)


def test_legends_list_the_categories_and_the_world_present():
    t1 = ClimberParams.from_name("table1")
    paper = [h.get_label() for h in maps.legend_handles([_fw(t1.paper_world())])]
    assert "geometric obstacle" not in paper and "joint-range obstacle" not in paper
    assert "wall (not solid)" in paper and "solid wall" not in paper
    solid = [h.get_label() for h in maps.legend_handles([_fw(t1)])]
    assert CATEGORY_NAMES[GEOMETRIC] in solid and "solid wall" in solid
    ranged = t1.paper_world().with_overrides({"joint_min": "-2.5", "joint_max": "2.5"})
    assert CATEGORY_NAMES[JOINT_RANGE] in [h.get_label()
                                           for h in maps.legend_handles([_fw(ranged)])]
    t2 = replace(ClimberParams.from_name("table2"), obstacles=(PIPE,))
    labels = [h.get_label() for h in maps.legend_handles([_fw(t2)])]
    assert "obstacle (polygon)" in labels
    assert [h.get_label() for h in maps.legend_handles()][:len(CATEGORY_NAMES)] == list(
        CATEGORY_NAMES)


def test_solid_walls_are_hatched_bands_beyond_each_wall_and_paper_walls_lines():
    p = ClimberParams.from_name("table2")
    fig, ax = plt.subplots()
    maps.draw_walls(ax, p, -1.0, 1.0)
    bands = [r for r in ax.patches if isinstance(r, Rectangle)]
    assert len(bands) == 2 and all(r.get_hatch() for r in bands)
    assert all(to_hex(r.get_edgecolor()) == palette.SOLID for r in bands)
    spans = sorted((r.get_x(), r.get_x() + r.get_width()) for r in bands)
    assert spans[0][1] == 0.0 and spans[1][0] == p.L  # x <= 0 and x >= L
    plt.close(fig)
    fig, ax = plt.subplots()
    maps.draw_walls(ax, p.paper_world(), -1.0, 1.0)
    assert not ax.patches and len(ax.lines) == 2
    plt.close(fig)


def test_obstacles_are_drawn_where_they_are(captured):
    p = replace(ClimberParams.from_name("table2"), obstacles=(PIPE,))
    maps.save_map_figure(_fw(p), "unused.png", space="body", title="Table 2")
    fig = captured[-1]
    assert fig._suptitle.get_text() == "Table 2 (solid walls, obstacle pipe)"
    for ax in fig.axes:
        polys = [q for q in ax.patches if isinstance(q, Polygon)]
        assert polys and any(np.allclose(q.get_xy()[:len(PIPE.points)], PIPE.points)
                             for q in polys)
        assert any(t.get_text() == "pipe" for t in ax.texts)


def test_the_paper_world_is_named_in_the_map_title(captured):
    p = ClimberParams.from_name("table1").paper_world()
    maps.save_map_figure(_fw(p), "unused.png", space="joint")
    assert captured[-1]._suptitle.get_text() == "paper's world: walls not solid"


def test_a_climb_figure_draws_the_obstacle_at_its_world_height(captured):
    from fws_planner.planning.gait import climb_through_holds
    from fws_planner.planning.holds import Hold, HoldSet
    from fws_planner.viz.holds_figures import save_holds_figure

    knob = Obstacle("knob", ((0.0, 0.55), (0.12, 0.58), (0.0, 0.62)))
    params = replace(ClimberParams.from_name("table3"), obstacles=(knob,))
    holds = HoldSet([Hold("left", 0.0, 0.8), Hold("left", 0.8, 0.4), Hold("left", 1.1, 0.8),
                     Hold("right", 0.4, 0.8), Hold("right", 1.1, 0.2),
                     Hold("right", 1.2, 0.4)])
    gait = climb_through_holds(params, 1.2, holds, depth=6)
    assert gait.reached
    save_holds_figure(params, gait, "unused.png")
    ax = captured[-1].axes[0]
    polys = [q.get_xy()[:3] for q in ax.patches if isinstance(q, Polygon)]
    assert any(np.allclose(xy, knob.points) for xy in polys)  # world heights, not a stance's
    assert "(solid walls, obstacle knob)" in ax.get_title()
    assert sum(isinstance(r, Rectangle) and bool(r.get_hatch()) for r in ax.patches) == 2


def test_the_paper_example_has_no_path_with_solid_walls_and_the_figure_says_why(captured):
    from fws_planner.viz.world_figures import save_no_path_figure

    p = ClimberParams.from_name("table2")
    _, lines = save_no_path_figure(p, "unused.png", depth=6)
    assert lines[0].startswith("P = 1: goal is infeasible: wall_right")
    assert lines[1].startswith("P = 2: start is infeasible: wall_right")
    fig = captured[-1]
    assert "(solid walls)" in fig._suptitle.get_text()
    for ax, line in zip(fig.axes, lines):
        assert line.split(": ", 1)[1] in " ".join(ax.get_title().split())


def test_the_demo_plan_keeps_clear_of_the_example_obstacles(captured, tmp_path):
    from fws_planner.viz.world_figures import obstacles_demo

    lines = obstacles_demo(tmp_path, depth=7)
    assert "ledge, pipe" in lines[0]
    for line in lines[1:3]:
        assert "certified" in line and "not fully" not in line
        mm = int(line.split("limbs at least ")[1].split(" mm")[0])
        assert mm > 0
    assert (tmp_path / "plan_obstacles.json").is_file()
    example = replace(ClimberParams.from_name("table2"),
                      obstacles=load_obstacles(config_dir() / "obstacles_example.yaml"))
    assert world_caption(example) in captured[-1]._suptitle.get_text()
