"""The search graph: fast neighbour finding against the pairwise reference, seams, cache."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
from fws_planner.core.analytic import BallModel
from fws_planner.core.robot import FEASIBLE
from fws_planner.planning.graph import (
    build_search_graph,
    components,
    finest_bounds,
    neighbour_pairs,
    neighbour_pairs_reference,
    search_graph,
)


def _climber(name="table2", pose=1, depth=6, merge=False):
    return build_force_workspace(PlanarClimber(ClimberParams.from_name(name), pose=pose),
                                 depth=depth, merge=merge)


def _seam_pairs(fw, pairs, axis):
    lo, hi = finest_bounds(fw)
    size = 1 << fw.depth
    a, b = pairs[:, 0], pairs[:, 1]
    la, ha, lb, hb = lo[a, axis], hi[a, axis], lo[b, axis], hi[b, axis]
    across = ((ha == size) & (lb == 0)) | ((hb == size) & (la == 0))
    direct = (ha == lb) | (hb == la) | ((la < hb) & (lb < ha))
    return across & ~direct


@pytest.mark.parametrize("fw_factory", [
    lambda: _climber("table2", 1, 6),
    lambda: _climber("table2", 2, 5),
    lambda: _climber("table1", 1, 5, merge=True),
    lambda: build_force_workspace(BallModel(dim=3), depth=4),
    lambda: build_force_workspace(BallModel(dim=3, reach_radius=10.0), depth=3),
], ids=["table2-P1", "table2-P2", "table1-merged", "ball3", "ball3-full"])
def test_fast_neighbours_equal_reference(fw_factory):
    fw = fw_factory()
    fast = neighbour_pairs(fw)
    ref = neighbour_pairs_reference(fw)
    assert ref.shape[0] > 0
    np.testing.assert_array_equal(fast, ref)


def test_edges_cross_levels_and_join_only_feasible_leaves():
    fw = _climber("table2", 1, 6)
    g = search_graph(fw)
    assert set(g.nodes) == set(np.nonzero(fw.label == FEASIBLE)[0].tolist())
    u, v = g.graph["edge_u"], g.graph["edge_v"]
    assert np.any(fw.level[u] != fw.level[v]), "no edge between cells of different levels"
    # a coarse cell next to finer ones has several neighbours on one face
    assert max(dict(g.degree).values()) > 2 * fw.model.dim


def test_edge_distance_is_body_travel_between_centres():
    fw = _climber("table2", 1, 6)
    g = search_graph(fw)
    body = fw.model.body_position(fw.centres)
    for a, b, data in list(g.edges(data=True))[:50]:
        assert data["distance"] == pytest.approx(np.linalg.norm(body[a] - body[b]))
        dn = fw.d_star / fw.model.force_scale
        expect = data["distance"] * (0.5 * (1 / dn[a] + 1 / dn[b])) ** 5
        assert data["margin"] == pytest.approx(expect)


def test_seam_edges_on_periodic_axes_and_none_on_a_bounded_axis():
    full = build_force_workspace(BallModel(dim=2, reach_radius=10.0, radius=0.5), depth=4)
    pairs = neighbour_pairs(full)
    assert _seam_pairs(full, pairs, 0).any() and _seam_pairs(full, pairs, 1).any()
    # the same model with axis 1 bounded: seam edges on axis 0 only, still equal to reference
    bounded = BallModel(dim=2, reach_radius=10.0, radius=0.5)
    object.__setattr__(bounded, "periodic", (True, False))
    fw = build_force_workspace(bounded, depth=4)
    pairs = neighbour_pairs(fw)
    np.testing.assert_array_equal(pairs, neighbour_pairs_reference(fw))
    assert _seam_pairs(fw, pairs, 0).any()
    assert not _seam_pairs(fw, pairs, 1).any()


def test_graph_cached_with_the_fw_and_released_with_it():

    fw = _climber("table2", 1, 5)
    g = search_graph(fw)
    assert search_graph(fw) is g
    other = _climber("table2", 1, 5)
    assert search_graph(other) is not g
    assert sorted(search_graph(other).edges) == sorted(g.edges)  # same FW, same graph
    comp = components(fw)
    assert comp.shape == (fw.n_leaves,) and (comp[fw.label != FEASIBLE] == -1).all()
    # released with it: the cache must not keep the FW (nor its graph) alive; counting the
    # cache's entries would also count other tests' FWs that the collector frees here
    import weakref

    fw_ref, g_ref = weakref.ref(fw), weakref.ref(g)
    assert fw.derived("search_graph", None) is g
    del fw, g, comp
    gc.collect()
    assert fw_ref() is None and g_ref() is None
    assert other.derived("search_graph", None) is search_graph(other)


def test_empty_fw_gives_empty_graph():
    p = ClimberParams.from_name("table2").with_overrides({"tau_max": "1", "tau_min": "-1"})
    fw = build_force_workspace(PlanarClimber(p), depth=4)
    g = build_search_graph(fw)
    assert g.number_of_nodes() == (fw.label == FEASIBLE).sum()
    assert g.number_of_edges() == neighbour_pairs_reference(fw).shape[0]


@pytest.mark.parametrize("name,pose,depth", [("table1", 1, 5), ("table2", 2, 6), ("table3", 1, 5)])
def test_components_agree_with_networkx(name, pose, depth):
    """The one component routine (scipy csgraph on the edge arrays) against networkx's
    connected_components on the search graph: the same partition of the feasible leaves."""
    import networkx as nx

    fw = _climber(name, pose, depth)
    comp = components(fw)
    ref = np.full(fw.n_leaves, -1, dtype=np.int64)
    for c, nodes in enumerate(nx.connected_components(search_graph(fw))):
        ref[list(nodes)] = c
    assert ((comp >= 0) == (ref >= 0)).all()
    feas = comp >= 0
    pairs = set(zip(comp[feas].tolist(), ref[feas].tolist()))
    assert len(pairs) == len(set(comp[feas].tolist())) == len(set(ref[feas].tolist()))


def test_grid_components_match_a_flood_fill_reference():
    from fws_planner.planning.graph import grid_components

    rng = np.random.default_rng(3)
    for periodic in ((True, True), (False, True), (False, False)):
        mask = rng.random((9, 7)) < 0.55
        lab = grid_components(mask, periodic)
        ref = _flood_fill(mask, periodic)
        assert ((lab >= 0) == mask).all()
        pairs = set(zip(lab[mask].tolist(), ref[mask].tolist()))
        assert len(pairs) == len(set(lab[mask].tolist())) == len(set(ref[mask].tolist()))


def _flood_fill(mask, periodic):
    """Obviously correct: breadth-first search over face neighbours, wrapping where asked."""
    lab = np.full(mask.shape, -1)
    n = 0
    for start in zip(*np.nonzero(mask)):
        if lab[start] >= 0:
            continue
        lab[start], todo = n, [start]
        while todo:
            cur = todo.pop()
            for ax in range(mask.ndim):
                for step in (-1, 1):
                    nb = list(cur)
                    nb[ax] += step
                    if periodic[ax]:
                        nb[ax] %= mask.shape[ax]
                    elif not 0 <= nb[ax] < mask.shape[ax]:
                        continue
                    nb = tuple(nb)
                    if mask[nb] and lab[nb] < 0:
                        lab[nb] = n
                        todo.append(nb)
        n += 1
    return lab
