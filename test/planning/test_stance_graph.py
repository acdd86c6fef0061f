"""The stance graph and its search against their slow references: edges point by point,
the lazy A* / Dijkstra against brute force over every stance sequence, and the "no climb"
proof against the reachable set of the fully refined graph."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fws_planner import ClimberParams
from fws_planner.planning import stance_search as ss
from fws_planner.planning.cache import FwCache
from fws_planner.planning.gait import _component, _start_configuration, _world_body
from fws_planner.planning.holds import Hold, HoldSet
from fws_planner.planning.stance import Stance
from fws_planner.planning.stance_graph import StanceGraph, transfer_edges_reference

DEPTH = 6
#: Greedy (lift the lower contact, highest hold first) dead-ends on these holds: from
#: (left 0.8, right 0.4) no right hold above 0.4 gives a transfer (1.1 m is too slippery,
#: 1.2 and 1.4 m too), but stepping the left wall again (0.8 -> 1.1 m) leads on.
DEAD_END = HoldSet([
    Hold("left", 0.0, 0.8), Hold("left", 0.8, 0.4), Hold("left", 1.1, 0.8),
    Hold("left", 1.4, 0.8), Hold("right", 0.4, 0.8), Hold("right", 1.1, 0.2),
    Hold("right", 1.2, 0.4), Hold("right", 1.4, 0.4)])
#: No climb: above (0.8, 0.4) the right wall has only an icy hold and the left none in reach.
NO_CLIMB = HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.8), Hold("left", 0.8, 0.8),
                    Hold("right", 0.7, 0.05), Hold("left", 3.0, 0.8)])


@pytest.fixture(scope="module")
def params():
    return ClimberParams.from_name("table3")


@pytest.fixture(scope="module")
def cache():
    return FwCache(capacity=256)


def _start(graph: StanceGraph):
    sid = (int(graph.holds.indices("left")[0]), int(graph.holds.indices("right")[0]), 1)
    fw = graph.refine(sid)
    q = _start_configuration(fw, None, graph.y_left(sid))
    stance = Stance("limb1", "limb2", graph.y_left(sid), float(graph.holds.y[sid[1]]))
    return (sid, _component(fw, q)), _world_body(fw, stance, q)


@pytest.mark.parametrize("world", ["solid", "paper"])
def test_edges_agree_with_the_point_by_point_reference(params, cache, world):
    params = params if world == "solid" else params.paper_world()
    graph = StanceGraph(params, DEAD_END, DEPTH, cache, resolution=0.05)
    start, _xy = _start(graph)
    checked = 0
    for node in (start, ((2, 4, 1), -1)):   # a refined node and a relaxed one
        sid = node[0]
        steps = graph.neighbours(node)
        left = [t for t in steps if t[0] != sid[0]][:1]    # a new left limb: any branch
        right = [t for t in steps if t[1] != sid[1]][:1]   # the left limb stays
        assert left and (right or sid == start[0])
        for t in left + right:
            for refine in (False, True):
                if refine:
                    graph.refine(t)
                fast = {e.target: e.d for e in graph.edges_to(node, t)}
                slow = transfer_edges_reference(graph, node, t)
                assert fast.keys() == slow.keys(), (node, t)
                for k in fast:
                    assert fast[k] == pytest.approx(slow[k], rel=1e-9)
                checked += len(fast)
    assert checked > (5 if world == "paper" else 3)   # not vacuous (solid walls: fewer)
    # a relaxed node over-approximates the refined ones: members, and edges
    fresh = StanceGraph(params, DEAD_END, DEPTH, cache, resolution=0.05)
    node = (fresh.nodes_of(start[0])[0][0], -1)
    before = {e.target[0]: e.d for e in fresh.edges(node)}
    members = fresh.members(node)
    fresh.refine(start[0])
    for n in fresh.nodes_of(start[0]):
        assert not (fresh.members(n) & ~members).any()
        for e in fresh.edges(n):
            assert e.d <= before[e.target[0]] + 1e-9


@pytest.mark.parametrize("heuristic", [True, False])
def test_the_search_equals_brute_force_over_every_stance_sequence(params, cache, heuristic):
    """With travel 0 the costs are the edges' alone: A* and Dijkstra must find the
    cheapest climb, as trying every sequence of distinct nodes does."""
    costs = ss.SearchCosts(travel=0.0)
    lazy = StanceGraph(params, DEAD_END, DEPTH, cache)
    start, xy = _start(lazy)
    target = float(xy[1]) + 1.2
    route = ss.find_route(lazy, start, xy, target, costs, heuristic)
    full = StanceGraph(params, DEAD_END, DEPTH, cache)
    ref = ss.reference_route(full, start, xy, target, costs, max_steps=5)
    assert route is not None and ref is not None
    assert route.cost == pytest.approx(ref.cost, rel=1e-12)
    assert len(route.edges) == len(ref.edges)
    assert all(lazy.refined(n[0]) for n in route.nodes) and all(e.exact for e in route.edges)
    # lazily: far fewer stances refined than the reference's all
    assert lazy.stats()["stances_refined"] < full.stats()["stances_refined"]


def test_with_travel_the_search_is_no_better_than_brute_force_and_agrees_it_exists(params,
                                                                                   cache):
    costs = ss.SearchCosts()
    graph = StanceGraph(params, DEAD_END, DEPTH, cache)
    start, xy = _start(graph)
    target = float(xy[1]) + 1.2
    route = ss.find_route(graph, start, xy, target, costs)
    ref = ss.reference_route(StanceGraph(params, DEAD_END, DEPTH, cache), start, xy, target,
                             costs, max_steps=5)
    assert route is not None and ref is not None
    assert route.cost >= ref.cost - 1e-9 and route.cost <= 1.5 * ref.cost


def test_no_climb_is_proved_and_agrees_with_the_fully_refined_graph(params, cache):
    graph = StanceGraph(params, NO_CLIMB, DEPTH, cache)
    start, xy = _start(graph)
    target = float(xy[1]) + 2.0
    assert ss.find_route(graph, start, xy, target, ss.SearchCosts()) is None
    high = ss.highest_route(graph, start, xy, ss.SearchCosts())
    # the reference: every stance refined, every node reachable from the start
    full = StanceGraph(params, NO_CLIMB, DEPTH, cache)
    for sid in full.all_stances():
        full.refine(sid)
    reach = list(ss.reachable_nodes(full, start))
    assert max(full.top(n) for n in reach) < target                   # really no climb
    assert graph.top(high.nodes[-1]) == max(full.top(n) for n in reach)  # as high as can be
    assert ss.reference_route(full, start, xy, target, ss.SearchCosts()) is None
    why = ss.explain(graph, high.nodes[-1], target)
    assert "on the left wall" in why and "on the right wall" in why


def test_steps_needed_is_a_lower_bound_on_the_route(params, cache):
    graph = StanceGraph(params, DEAD_END, DEPTH, cache)
    start, xy = _start(graph)
    target = float(xy[1]) + 1.2
    route = ss.find_route(graph, start, xy, target, ss.SearchCosts(travel=0.0))
    for k, node in enumerate(route.nodes):
        assert ss.steps_needed(graph, node[0], target) <= len(route.edges) - k
    assert graph.rise <= graph.h_max
    assert math.isinf(ss.steps_needed(_no_rise(params, cache), (0, 1, 1), 5.0))


def _no_rise(params, cache) -> StanceGraph:
    g = StanceGraph(params, HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.0, 0.8)]),
                    DEPTH, cache)
    g.rise = 0.0
    return g


def test_graph_limits_are_checked_before_any_work(params):
    from fws_planner.exceptions import ParameterError

    with pytest.raises(ParameterError, match="raster points per stance"):
        StanceGraph(params, DEAD_END, DEPTH, resolution=1e-4)
    holds = HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.8)])
    import fws_planner.planning.stance_graph as sg

    old = sg.MAX_STANCES
    sg.MAX_STANCES = 1
    try:
        with pytest.raises(ParameterError, match="stances within reach"):
            StanceGraph(params, holds, DEPTH)
    finally:
        sg.MAX_STANCES = old
    assert np.isfinite(StanceGraph(params, holds, DEPTH).h_max)
