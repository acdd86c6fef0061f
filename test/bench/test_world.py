"""The world benchmark (issue 18): its independent truth, coverage, removed shares, cost and
A -> B rows, on small depths."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely

from fws_planner.bench import BenchConfig
from fws_planner.bench.config import example_obstacles, model_of
from fws_planner.bench.world import (
    FORCE,
    OBSTACLE,
    WALL_LEFT,
    WALL_RIGHT,
    WorldTruth,
    world_cost,
    world_coverage,
    world_paths,
)
from fws_planner.core import margin


@pytest.fixture(scope="module")
def obstacle_model():
    return model_of("table2", 1, "solid", example_obstacles())


def test_truth_agrees_with_the_pointwise_test(obstacle_model):
    """The independent route (joints' x, shapely) and the core's pointwise test label random
    configurations alike, walls and obstacles both."""
    rng = np.random.default_rng(18)
    q = rng.uniform(-np.pi, np.pi, (20000, 2))
    for model in (obstacle_model, model_of("table1", 2, "solid")):
        truth = WorldTruth(model)
        codes = truth.codes(q)
        assert np.array_equal(codes == 0, margin.feasible(model, q))
        # statics alone (the paper's world) are the world's statics without its geometry
        assert np.array_equal((codes & FORCE) == 0, truth.statics(q))
        assert np.array_equal(truth.statics(q), margin.feasible(model, q, geometry=False))
    codes = WorldTruth(obstacle_model).codes(q)
    assert (codes & OBSTACLE).any() and (codes & WALL_RIGHT).any() and (codes & WALL_LEFT).any()


def test_truth_sees_an_obstacle_at_the_body(obstacle_model):
    """A body inside the pipe: shapely says so, and the flag is the obstacle's."""
    pipe = next(o for o in obstacle_model.params.obstacles if o.name == "pipe")
    centre = np.array(shapely.Polygon(pipe.points).centroid.coords[0])
    q = obstacle_model.ik_body(centre, "down")
    code = int(WorldTruth(obstacle_model).codes(q[None])[0])
    assert code & OBSTACLE and not code & FORCE


def test_solid_world_coverage_and_removed_share():
    row, gone = world_coverage("table1", 1, "solid", 5)
    assert row.false_feasible_cells == 0 and row.false_infeasible_cells == 0
    assert 0 < row.coverage <= row.coverage_bound <= 1
    assert 0 <= row.decidable_mixed_area <= row.unresolved_area + 1e-9
    # what the labels miss lies in mixed leaves: along a wall or at a force limit
    assert row.missed_obstacle == 0
    assert row.missed_wall + row.missed_force_only >= 1 - row.coverage_bound - 1e-9
    assert 0 < gone.removed_share < 1 and gone.obstacle_share == 0
    assert gone.left_wall_share > 0 and gone.right_wall_share > 0
    assert gone.world_area == pytest.approx(row.true_area)
    assert gone.world_area == pytest.approx(gone.paper_area * (1 - gone.removed_share))


def test_obstacle_world_coverage():
    row, gone = world_coverage("table2", 1, "solid+obstacles", 5)
    assert row.false_feasible_cells == 0 and row.false_infeasible_cells == 0
    assert 0 < row.coverage <= row.coverage_bound <= 1
    assert gone.obstacle_share > 0
    walls, _ = world_coverage("table2", 1, "solid", 5)
    # obstacles only take feasible area away
    assert row.true_area < walls.true_area


def test_world_cost_rows():
    cfg = replace(BenchConfig.tiny(), world_rounds=2)
    rows = world_cost(cfg)
    assert {(r.table, r.pose, r.world) for r in rows} == {
        ("table1", 1, "solid"), ("table2", 1, "solid+obstacles"),
        ("table2", 2, "solid+obstacles")}
    for r in rows:
        assert r.rounds == 2 and r.depth == 3
        assert 0 < r.paper_cpu_min <= r.paper_cpu_median and 0 < r.world_cpu_min
        assert r.ratio_median == pytest.approx(r.world_cpu_median / r.paper_cpu_median)


def test_ab_in_both_worlds():
    """The paper's A -> B: a path in the paper's world (pose 1), refused with solid walls in
    both poses, B's right knee (pose 1) and A's (pose 2) in the right wall."""
    rows = {(r.world, r.pose, r.weight): r for r in world_paths(6)}
    assert len(rows) == 8
    for weight in ("distance", "margin"):
        ok = rows[("paper", 1, weight)]
        assert ok.outcome == "path" and ok.min_d_star_over_w > 0 and ok.length_body > 0.7
        one, two = rows[("solid", 1, weight)], rows[("solid", 2, weight)]
        assert one.outcome == "goal_infeasible" and "wall_right" in one.message
        assert one.a_limit == "clear" and one.b_limit.startswith("wall_right (J3")
        assert two.outcome == "start_infeasible" and two.a_limit.startswith("wall_right (J3")
