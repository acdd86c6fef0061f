"""Climbs through holds: a climb where greedy dead-ends, slippery holds used only where
their own coefficient allows (every waypoint and transfer re-checked pointwise), no climb
with its reason, a property test that a plan stands only on holds, the node's composition
with holds, and the size limits checked before the work."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_stance_graph import DEAD_END, NO_CLIMB, _start

from fws_planner import ClimberParams, PlanarClimber
from fws_planner.core import margin
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.gait import Footholds, climb_through_holds
from fws_planner.planning.holds import Hold, HoldSet
from fws_planner.planning.planner import verify_path
from fws_planner.planning.stance_graph import StanceGraph

DEPTH = 6
CACHE = FwCache(capacity=512)


@pytest.fixture(scope="module")
def params():
    return ClimberParams.from_name("table3")


def _hold_model(params, gait, stance) -> PlanarClimber:
    """The stance's model built afresh from its holds (not from the stance's own fields)."""
    hl, hr = gait.holds[stance.hold_left], gait.holds[stance.hold_right]
    assert (hl.wall, hl.y, hr.wall, hr.y) == ("left", stance.y_left, "right", stance.y_right)
    return PlanarClimber(params.with_overrides({"h": round(hr.y - hl.y, 9), "mu_left": hl.mu,
                                                "mu_right": hr.mu}), pose=stance.pose)


def _recheck(params, gait) -> None:
    """Every waypoint (and 16 samples per segment) and both sides of every transfer,
    pointwise with the holds' own coefficients; the transfers join the motions."""
    for seg in gait.segments:
        model = _hold_model(params, gait, gait.stances[seg.stance])
        assert verify_path(model, seg.path.qs) > 0
        off = np.array([0.0, gait.stances[seg.stance].y_left])
        np.testing.assert_allclose(model.body_position(seg.path.qs) + off, seg.path.bodies,
                                   atol=1e-9)
    for t in gait.transfers:
        for k, q in ((t.from_index, t.q_from), (t.to_index, t.q_to)):
            model = _hold_model(params, gait, gait.stances[k])
            assert margin.feasible(model, np.array([q]))[0]
            body = model.body_position(np.array(q)) + np.array([0.0, gait.stances[k].y_left])
            np.testing.assert_allclose(body, t.body, atol=1e-9)
        assert np.allclose(gait.segments[t.from_index].path.qs[-1], t.q_from)


def _greedy(graph: StanceGraph, node, target: float) -> bool:
    """Today's greedy rule on the holds: lift the lower contact, the highest hold first."""
    seen = set()
    while graph.top(node) < target:
        sid = node[0]
        side = 0 if graph.holds.y[sid[0]] <= graph.holds.y[sid[1]] else 1
        best = None
        for t in graph.neighbours(node):
            if t[side] == sid[side] or graph.holds.y[t[side]] <= graph.holds.y[sid[side]]:
                continue
            graph.refine(t)
            for e in graph.edges_to(node, t):
                key = (graph.holds.y[t[side]], e.d)
                if best is None or key > best[0]:
                    best = (key, e)
        if best is None or best[1].target in seen:
            return False
        node = best[1].target
        seen.add(node)
    return True


def test_the_search_finds_the_climb_where_greedy_dead_ends(params):
    graph = StanceGraph(params, DEAD_END, DEPTH, CACHE)
    start, xy = _start(graph)
    assert not _greedy(graph, start, float(xy[1]) + 1.2)
    gait = climb_through_holds(params, 1.2, DEAD_END, depth=DEPTH, cache=CACHE)
    assert gait.reached and gait.climbed >= 1.2
    _recheck(params, gait)
    # it steps the higher contact's wall at least once (greedy never does)
    higher = [t for t in gait.transfers
              if (gait.stances[t.from_index].left == t.lifted)
              == (gait.stances[t.from_index].y_left > gait.stances[t.from_index].y_right)]
    assert higher


def test_slippery_holds_are_used_only_where_their_own_coefficient_allows(params):
    def holds(slip: float) -> HoldSet:  # between 0.6 and 1.4 m every hold is slippery
        return HoldSet([Hold(wall, round(y0 + 0.2 * k, 2),
                             slip if 0.6 <= y0 + 0.2 * k <= 1.4 else 0.8)
                        for wall, y0 in (("left", 0.0), ("right", 0.4)) for k in range(12)])

    grippy = climb_through_holds(params, 1.6, holds(0.8), depth=DEPTH, cache=CACHE)
    slippery = climb_through_holds(params, 1.6, holds(0.3), depth=DEPTH, cache=CACHE)
    assert grippy.reached and slippery.reached
    for g in (grippy, slippery):
        _recheck(params, g)
    used = {s.mu_left for s in slippery.stances} | {s.mu_right for s in slippery.stances}
    assert 0.3 in used
    # the coefficient shapes the climb: shorter steps on the slippery holds
    assert len(slippery.transfers) > len(grippy.transfers)
    keys = {s.model(params).key() for s in slippery.stances}
    assert len(keys) == slippery.stats["distinct_fws"]


def test_no_climb_gives_how_high_and_why_and_the_best_partial_climb(params):
    gait = climb_through_holds(params, 2.0, NO_CLIMB, depth=DEPTH, cache=CACHE)
    assert not gait.reached
    assert gait.reason.startswith("highest reachable body height ")
    assert "wall" in gait.reason and "\n" not in gait.reason
    doc = gait.to_dict()
    assert doc["reached"] is False and doc["reason"] == gait.reason
    json.dumps(doc)
    _recheck(params, gait)
    end = gait.segments[-1].path.bodies[-1, 1]
    assert f"{end:.3g}" in gait.reason and gait.climbed < 2.0


LEFT = (0.0, 0.3, 0.6, 0.9, 1.2)
RIGHT = (0.2, 0.5, 0.8, 1.1, 1.4)


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(left=st.sets(st.sampled_from(LEFT), min_size=1),
       right=st.sets(st.sampled_from(RIGHT), min_size=1),
       mus=st.lists(st.sampled_from([0.3, 0.8]), min_size=10, max_size=10))
def test_a_plan_through_holds_never_stands_where_there_is_no_hold(left, right, mus):
    assume(len(left) + len(right) > 2)
    params = ClimberParams.from_name("table3")
    holds = HoldSet([Hold("left", y, mus[LEFT.index(y)]) for y in sorted(left)]
                    + [Hold("right", y, mus[5 + RIGHT.index(y)]) for y in sorted(right)])
    try:
        gait = climb_through_holds(params, 0.8, holds, depth=5, cache=CACHE, resolution=0.05)
    except PlanningError as exc:  # the start stance cannot hold itself: refused, no plan
        assert exc.reason == "start_infeasible"
        return
    for s in gait.stances:
        for wall, y, mu, i in (("left", s.y_left, s.mu_left, s.hold_left),
                               ("right", s.y_right, s.mu_right, s.hold_right)):
            assert (holds[i].wall, holds[i].y, holds[i].mu) == (wall, y, mu)
            assert y in (left if wall == "left" else right)
    _recheck(params, gait)
    assert (gait.climbed >= 0.8 - 1e-9) if gait.reached else bool(gait.reason)


def test_generated_footholds_are_holds_too(params):
    gait = climb_through_holds(params, 0.6, Footholds(0.2), depth=DEPTH, cache=CACHE)
    assert gait.reached and gait.holds is not None
    ys = {h.y for h in gait.holds}
    assert all(s.y_left in ys and s.y_right in ys for s in gait.stances)
    assert {s.mu_left for s in gait.stances} == {params.mu_left}


@pytest.mark.parametrize("kwargs, needle", [
    ({"climb": 1e9}, "limit of 100 m"),
    ({"holds": Footholds(1e-9)}, "more than the limit of 1000"),
    ({"spacing": 1e-9}, "below the limit"),
    ({"resolution": 1e-5}, "raster points per stance"),
    ({"max_steps": 10_000}, "max_steps"),
    ({"max_steps": 1, "climb": 3.0}, "needs at least"),
    ({"weight": "fastest"}, "weight"),
    ({"costs": __import__("fws_planner.planning.stance_search",
                          fromlist=["SearchCosts"]).SearchCosts(step=-1)}, "costs.step"),
])
def test_every_size_the_input_controls_is_limited_before_the_work(params, kwargs, needle):
    cache = FwCache(capacity=4)
    args = {"climb": 1.0, **kwargs}
    with pytest.raises(ParameterError) as exc:
        climb_through_holds(params, args.pop("climb"), depth=DEPTH, cache=cache, **args)
    assert needle in str(exc.value) and "\n" not in str(exc.value)
    assert cache.stats.builds <= 1  # at most the start stance's FW, for the last two


def test_the_node_composition_climbs_through_given_holds():
    from fws_planner.planning.climb import ClimbOptions, climb_path
    from fws_planner.planning.planner import resolve_body
    from fws_planner.planning.stance import Stance

    params = ClimberParams.from_name("table1").with_overrides({"h": 0.0})
    stance = Stance("limb1", "limb2", 0.0, 0.0)
    model = stance.model(params)
    fw, _ = CACHE.get_or_build(model, DEPTH)
    q = resolve_body(fw, (0.20, 0.15))
    holds = [Hold("left", 0.08, 0.8), Hold("right", 0.1, 0.5), Hold("left", 0.2, 0.8),
             Hold("right", 0.25, 0.9), Hold("left", 0.35, 0.8)]
    path, parts = climb_path(model, stance, q, (0.15, 0.30), 0.0, ClimbOptions(), CACHE,
                             holds=holds)
    assert len(path.transfers()) >= 1 and len(parts) == len(path.transfers()) + 1
    on = {("left", 0.0), ("right", 0.0)} | {(h.wall, h.y) for h in holds}
    for st_, m in parts:
        assert ("left", st_.y_left) in on and ("right", st_.y_right) in on
        assert m.params.mu_right == (0.5 if st_.y_right == 0.1 else
                                     0.9 if st_.y_right == 0.25 else 0.8)
    for (first, last), (_st, m) in zip(path.segments(), parts):
        qs = np.unwrap(np.array([p.q for p in path.points[first:last + 1]]), axis=0)
        assert verify_path(m, qs) > 0
    end = parts[-1][1].body_position(np.array(path.points[-1].q)) + [0.0, parts[-1][0].y_left]
    np.testing.assert_allclose(end, (0.15, 0.30), atol=1e-9)


def test_climb_path_builds_every_stance_from_the_world_s_obstacles():
    """A stance's model holds the obstacles in its own frame, only those in reach: a climb
    from it must be given the world's (walls' frame), or it refuses."""
    from dataclasses import replace

    from fws_planner.core.obstacles import Obstacle
    from fws_planner.planning.climb import ClimbOptions, climb_path
    from fws_planner.planning.planner import resolve_body
    from fws_planner.planning.stance import Stance

    # a thin shelf by the left wall, beyond the first stance's reach (a + b = 0.304 m)
    shelf = Obstacle("shelf", ((0.0, 0.42), (0.02, 0.42), (0.02, 0.43), (0.0, 0.43)))
    world = replace(ClimberParams.from_name("table1").with_overrides({"h": 0.0}),
                    obstacles=(shelf,))
    stance = Stance("limb1", "limb2", 0.0, 0.0)
    model = stance.model(world)
    assert model.params.obstacles == ()          # out of this stance's reach
    shifted = Stance("limb1", "limb2", 0.3, 0.3).model(world)
    assert shifted.params.obstacles[0].points[0] == (0.0, 0.12)   # in that stance's frame
    fw, _ = CACHE.get_or_build(model, DEPTH)
    q = resolve_body(fw, (0.20, 0.15))
    near = Stance("limb1", "limb2", 0.2, 0.2).model(world)
    with pytest.raises(InputError, match="world's obstacles"):
        climb_path(near, Stance("limb1", "limb2", 0.2, 0.2), q, (0.15, 0.5), 0.0,
                   ClimbOptions(), CACHE)
    path, parts = climb_path(model, stance, q, (0.15, 0.36), 0.0, ClimbOptions(), CACHE,
                             obstacles=world.obstacles)
    for (first, last), (st_, m) in zip(path.segments(), parts):
        assert m.params.obstacles == Stance("l", "r", st_.y_left, st_.y_right).model(
            world).params.obstacles
        qs = np.unwrap(np.array([p.q for p in path.points[first:last + 1]]), axis=0)
        assert verify_path(m, qs) > 0
