"""Certified paths: the exact segment/box certificate (fast route against the rational
reference), plans whose every segment is certified (across the +-pi seam and through a
narrow passage), the fine grid and the widest-path search against brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_planner import A_BODY, B_BODY, TABLE2_PAPER, Shifted

from fws_planner import PlanarClimber, build_force_workspace
from fws_planner.core import margin
from fws_planner.core.interval import Interval
from fws_planner.core.robot import FEASIBLE
from fws_planner.exceptions import PlanningError
from fws_planner.planning.certify import certify, certify_reference
from fws_planner.planning.finegrid import fine_grid
from fws_planner.planning.planner import plan, resolve_body, verify_path


@pytest.fixture(scope="module")
def fw2():
    return build_force_workspace(PlanarClimber(TABLE2_PAPER), depth=6)


def _dense_ok(model, qs, k=64):
    t = np.linspace(0.0, 1.0, k)
    pts = (qs[:-1, None, :] + t[None, :, None] * np.diff(qs, axis=0)[:, None, :])
    return margin.feasible(model, pts.reshape(-1, qs.shape[1])).all()


def test_fast_certificate_agrees_with_the_rational_reference(fw2):
    rng = np.random.default_rng(0)
    feas = fw2.centres[fw2.label == FEASIBLE]
    a = feas[rng.integers(0, len(feas), 400)] + rng.uniform(-0.06, 0.06, (400, 2))
    b = a + rng.uniform(-0.4, 0.4, (400, 2))
    side = 2 * np.pi / 64
    grid = np.round((a + np.pi) / side) * side - np.pi  # cell corners
    cases = [
        (a, b),                                           # generic
        (grid, grid + [3 * side, 0.0]),                   # along grid lines
        (grid, grid + [2 * side, 2 * side]),              # through corners
        (grid + [0.5 * side, 0.0], grid + [0.5 * side, 2 * side]),  # on a line, mid-cell
        (a, a),                                           # points
        (np.full((20, 2), [3.0, 1.0]), np.full((20, 2), [3.0 + 0.6, 1.0])),  # the seam
    ]
    for x, y in cases:
        fast = certify(fw2, x, y)
        assert np.array_equal(fast, certify_reference(fw2, x, y))
    assert 0.2 < certify(fw2, a, b).mean() < 0.95


def test_certificate_is_exact_next_to_a_face_between_feasible_and_other(fw2):
    # a segment a hair (1e-12 rad) inside a feasible leaf along its top face is certified,
    # the same a hair (1e-9 rad) across the face in a leaf that is not feasible is not
    feas = np.nonzero(fw2.label == FEASIBLE)[0]
    found = 0
    for i in feas:
        lo, hi = fw2.lo[i], fw2.hi[i]
        w = hi[0] - lo[0]
        above = fw2.label_at(np.array([[0.5 * (lo[0] + hi[0]), hi[1] + 1e-6]]))[0]
        if above == FEASIBLE:
            continue
        a = np.array([[lo[0] + 0.25 * w, hi[1]]])
        b = np.array([[hi[0] - 0.25 * w, hi[1]]])
        for dy, want in ((-1e-12, True), (1e-9, False)):
            x, y = a + [0.0, dy], b + [0.0, dy]
            assert certify(fw2, x, y)[0] == want == certify_reference(fw2, x, y)[0]
        found += 1
        if found == 5:
            break
    assert found == 5


@pytest.mark.parametrize("weight", ("distance", "margin", "bottleneck"))
def test_every_segment_of_a_plan_is_certified(fw2, weight):
    a, b = resolve_body(fw2, A_BODY), resolve_body(fw2, B_BODY)
    p = plan(fw2, a, b, weight=weight)
    qs = p.qs
    assert p.certified and p.fully_certified
    assert p.segment_checks == ("cells",) * (len(qs) - 1)
    assert certify_reference(fw2, qs[:-1], qs[1:]).all()
    assert _dense_ok(fw2.model, qs)
    doc = p.to_dict()
    assert doc["certified"] is True and len(doc["segment_checks"]) == len(qs) - 1
    assert doc["cost"] > 0


def test_a_start_in_a_mixed_leaf_is_attached_by_a_checked_segment(fw2):
    """The attach segment leaves the feasible leaves: certified by boxes of its own where
    the cell tests prove them feasible ("boxes"), else only sampled densely ("sampled")."""
    model = fw2.model
    rng = np.random.default_rng(4)
    mixed = np.nonzero(fw2.label == 2)[0]
    goal = resolve_body(fw2, A_BODY)
    seen = set()
    for leaf in rng.permutation(mixed):
        q = fw2.lo[leaf] + rng.uniform(0.3, 0.7, 2) * (fw2.hi[leaf] - fw2.lo[leaf])
        if not margin.feasible(model, q[None])[0]:
            continue
        try:
            p = plan(fw2, q, goal, weight="margin")
        except PlanningError:
            continue
        first = p.segment_checks[0]
        assert p.certified and first in ("boxes", "sampled")
        assert p.fully_certified == ("sampled" not in p.segment_checks)
        # only the head attaches (the goal lies in a feasible leaf): the rest is cells
        last = max(i for i, c in enumerate(p.segment_checks) if c != "cells")
        assert 0 < p.stats["sampled_segments"] + p.segment_checks.count("boxes") <= last + 1
        assert set(p.segment_checks[last + 1:]) == {"cells"} and last < len(p.qs) // 2
        assert verify_path(model, p.qs) > 0
        if first == "boxes":  # the boxes hold: dense samples of the segment are feasible
            t = np.linspace(0, 1, 200)[:, None]
            assert margin.feasible(model, p.qs[0] + t * (p.qs[1] - p.qs[0])).all()
        seen.add(first)
        if seen == {"boxes", "sampled"}:
            return
    assert seen, "no attachable start in a mixed leaf"
    assert "boxes" in seen   # most attach segments are proven


def test_certified_path_across_the_seam():
    base = PlanarClimber(TABLE2_PAPER)
    shifted = Shifted(base, (np.pi, 0.0))
    fw = build_force_workspace(shifted, depth=6)
    a, b = resolve_body(fw, A_BODY), resolve_body(fw, B_BODY)
    for weight in ("distance", "bottleneck"):
        p = plan(fw, a, b, weight=weight)
        qs = p.qs
        assert np.any(np.abs(qs[:, 0]) > np.pi), "the path does not leave [-pi, pi)"
        assert p.fully_certified
        assert certify_reference(fw, qs[:-1], qs[1:]).all()
        assert _dense_ok(shifted, qs)


class Slot:
    """A bounded 2-D test model whose feasible set is two blocks joined by a thin slot:
    d* = f / 2 with f = max(q1^2 - 0.36, 0.0036 - q2^2) (feasible where |q1| > 0.6 or
    |q2| < 0.06), on the box [-1, 1]^2 with no periodic axis."""

    dim = 2
    lower = np.array([-1.0, -1.0])
    upper = np.array([1.0, 1.0])
    periodic = (False, False)
    row_names = ("slot", "push")
    force_scale = 1.0

    def key(self):
        return "slot"

    def body_position(self, q):
        return np.asarray(q, dtype=float)[..., :2]

    def reach(self, q):
        return np.ones(np.asarray(q).shape[:-1])

    def reach_box(self, lo, hi):
        one = np.ones(lo.shape[0])
        return Interval(one, one)

    def joint_ok(self, q):
        return np.ones(np.asarray(q).shape[:-1], dtype=bool)

    def joint_box(self, lo, hi):
        return np.full(lo.shape[0], FEASIBLE, dtype=np.int8)

    def rows(self, q):
        q = np.asarray(q, dtype=float)
        f = np.maximum(q[..., 0] ** 2 - 0.36, 0.0036 - q[..., 1] ** 2)
        G = np.broadcast_to(np.array([1.0, -1.0]), q.shape[:-1] + (2,))
        return G, np.stack([f, np.zeros_like(f)], axis=-1)

    def rows_box(self, lo, hi):
        def sq(a, b):  # range of x^2 over [a, b]
            lo2 = np.where((a <= 0) & (b >= 0), 0.0, np.minimum(a * a, b * b))
            return lo2, np.maximum(a * a, b * b)

        x_lo, x_hi = sq(lo[:, 0], hi[:, 0])
        y_lo, y_hi = sq(lo[:, 1], hi[:, 1])
        f_lo = np.maximum(x_lo - 0.36, 0.0036 - y_hi)
        f_hi = np.maximum(x_hi - 0.36, 0.0036 - y_lo)
        n = lo.shape[0]
        G = Interval(np.tile([1.0, -1.0], (n, 1)), np.tile([1.0, -1.0], (n, 1)))
        z = np.zeros(n)
        return G, Interval(np.stack([f_lo, z], -1), np.stack([f_hi, z], -1))

    def lp_rows(self, q):
        G, R = self.rows(np.asarray(q, dtype=float))
        return np.asarray(G)[:, None], np.asarray(R)


@pytest.mark.parametrize("weight", ("distance", "margin", "bottleneck"))
def test_certified_path_through_a_narrow_passage(weight):
    model = Slot()
    fw = build_force_workspace(model, depth=6)
    start, goal = np.array([-0.8, 0.5]), np.array([0.8, 0.5])
    p = plan(fw, start, goal, weight=weight, spacing=0.05)
    qs = p.qs
    assert p.fully_certified
    assert certify_reference(fw, qs[:-1], qs[1:]).all()
    assert _dense_ok(model, qs, k=128)
    mid = qs[np.abs(qs[:, 0]) < 0.5]
    assert mid.size and np.all(np.abs(mid[:, 1]) < 0.06)  # it went through the slot
    # straight across is not certified: the blocks are joined only by the slot
    assert not certify(fw, start[None], goal[None])[0]


def test_widest_path_agrees_with_brute_force(fw2):
    import scipy.sparse
    from scipy.sparse.csgraph import connected_components

    grid = fine_grid(fw2)
    rng = np.random.default_rng(1)
    u, v = grid.edge_u, grid.edge_v
    cap = np.minimum(grid.d_star[u], grid.d_star[v])
    for _ in range(6):
        s, t = (int(x) for x in rng.choice(grid.size, 2, replace=False))
        best = -np.inf
        for level in np.unique(cap)[::-1][:: max(1, cap.size // 400)]:
            keep = cap >= level
            adj = scipy.sparse.coo_matrix((np.ones(int(keep.sum())), (u[keep], v[keep])),
                                          shape=(grid.size, grid.size))
            lab = connected_components(adj, directed=False)[1]
            if lab[s] == lab[t]:
                best = float(level)
                break
        w = grid.widest(s, t)
        if np.isfinite(best):
            assert w >= best - 1e-9  # at least the coarse search's level
            assert w <= min(grid.d_star[s], grid.d_star[t]) + 1e-9
        else:
            assert not np.isfinite(w) or w <= cap.min() + 1e-9


def test_margin_and_bottleneck_paths_near_the_dense_grid_optimum():
    from fws_planner.bench.optimum import DenseGrid

    fw = build_force_workspace(PlanarClimber(TABLE2_PAPER), depth=7)
    a, b = resolve_body(fw, A_BODY), resolve_body(fw, B_BODY)
    ref = DenseGrid(fw.model, level=9)
    opt = ref.margin_optimum(a, b)
    from fws_planner.planning.objective import path_cost

    p = plan(fw, a, b, weight="margin")
    assert path_cost(fw.model, p.qs, "margin", 5.0, 0.003) <= 1.1 * opt.value
    q = plan(fw, a, b, weight="bottleneck")
    assert verify_path(fw.model, q.qs, 64) >= 0.97 * ref.maximin(a, b)


def test_a_bottleneck_path_never_dips_below_an_endpoint_that_sets_its_bottleneck(fw2):
    """Where an endpoint's d* is below the grid's widest bottleneck, that d* is the best any
    path can keep: the 1 % slack does not apply, and the path keeps it throughout (densely
    re-checked), so no other planner's path can keep more."""
    rng = np.random.default_rng(7)
    model = fw2.model
    feas = fw2.centres[fw2.label == FEASIBLE]
    bound = 0
    for _ in range(12):
        a, b = feas[rng.integers(0, len(feas), 2)]
        try:
            p = plan(fw2, a, b, weight="bottleneck")
        except PlanningError:
            continue
        ends = float(margin.evaluate(model, np.stack([a, b])).d_star.min())
        if ends < p.stats["widest_d_star"]:
            bound += 1
            assert p.stats["bottleneck_floor"] == pytest.approx(ends, rel=1e-9)
            assert verify_path(model, p.qs, 64) >= ends * (1 - 1e-6)
    assert bound >= 3, "too few endpoint-limited pairs to test"


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 1e-13, 1e-10, 1e-7]))
def test_the_neighbourhood_shortcut_never_certifies_what_the_exact_route_refuses(fw2, seed,
                                                                                  jitter):
    """Segments between points on a lattice of cell corners, face midpoints and centres
    (where pieces run along grid lines and through corners), jittered by up to ``jitter``
    grid units: wherever the vectorised neighbourhood check says yes, so does the rational
    reference, and certify agrees with the reference everywhere."""
    from fws_planner.planning.cells import planner_cells
    from fws_planner.planning.certify import neighbourhood_ok

    rng = np.random.default_rng(seed)
    cells = planner_cells(fw2)
    feas = fw2.centres[fw2.label == FEASIBLE]
    u0 = (feas[rng.integers(0, len(feas), 60)] - cells.lower) / cells.finest
    ua = np.round(u0 * 2) / 2 + rng.uniform(-jitter, jitter, u0.shape)
    ub = ua + rng.integers(-3, 4, u0.shape) / 2 + rng.uniform(-jitter, jitter, u0.shape)
    a, b = cells.lower + ua * cells.finest, cells.lower + ub * cells.finest
    ref = certify_reference(fw2, a, b)
    quick = neighbourhood_ok(cells, (a - cells.lower) / cells.finest,
                             (b - cells.lower) / cells.finest)
    assert not np.any(quick & ~ref)
    assert np.array_equal(certify(fw2, a, b), ref)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_cheapest_route_agrees_with_networkx(seed):
    """The margin route's search (a virtual source row appended to the CSR arrays, one
    directed Dijkstra, the best end by its total) against networkx on the same graph with
    a virtual source and sink."""
    import networkx as nx
    import scipy.sparse

    from fws_planner.planning.finegrid import cheapest_route

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    u, v = rng.integers(0, n, (2, 3 * n))
    keep = u != v
    u, v = u[keep], v[keep]
    w = rng.uniform(0.1, 5.0, u.size)
    g = nx.Graph()
    g.add_nodes_from(range(n))
    for a, b, c in zip(u, v, w):  # the lighter of parallel edges, as the matrix keeps
        if not g.has_edge(a, b) or g[a][b]["w"] > c:
            g.add_edge(int(a), int(b), w=float(c))
    ea = np.array([e[0] for e in g.edges], dtype=np.int64)
    eb = np.array([e[1] for e in g.edges], dtype=np.int64)
    ew = np.array([g[a][b]["w"] for a, b in g.edges])
    mat = scipy.sparse.csr_matrix((np.concatenate([ew, ew]), (np.concatenate([ea, eb]),
                                   np.concatenate([eb, ea]))), shape=(n, n))
    starts, ends = rng.integers(0, n, 3), rng.integers(0, n, 3)
    ws, we = rng.uniform(0.0, 2.0, 3), rng.uniform(0.0, 2.0, 3)
    h = nx.DiGraph()
    for a, b in g.edges:
        h.add_edge(a, b, w=g[a][b]["w"])
        h.add_edge(b, a, w=g[a][b]["w"])
    for s_, c in zip(starts, ws):
        if not h.has_edge("S", int(s_)) or h["S"][int(s_)]["w"] > c:
            h.add_edge("S", int(s_), w=max(float(c), 1e-15))
    for t_, c in zip(ends, we):
        if not h.has_edge(int(t_), "T") or h[int(t_)]["T"]["w"] > c:
            h.add_edge(int(t_), "T", w=float(c))
    found = cheapest_route(mat, starts, ws, ends, we)
    try:
        want = nx.dijkstra_path_length(h, "S", "T", weight="w")
    except nx.NetworkXNoPath:
        assert found is None
        return
    nodes, total = found
    assert total == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert nodes[0] in set(starts.tolist()) and nodes[-1] in set(ends.tolist())
    walked = sum(g[a][b]["w"] for a, b in itertools.pairwise(nodes))
    entry = min(max(c, 1e-15) for s_, c in zip(starts, ws) if s_ == nodes[0])
    leave = min(c for t_, c in zip(ends, we) if t_ == nodes[-1])
    assert entry + walked + leave == pytest.approx(want, rel=1e-9, abs=1e-12)
