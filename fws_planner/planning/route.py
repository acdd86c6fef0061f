"""Routes through one FW before refinement: cell chains and fine-grid paths.

* ``distance``: Dijkstra on the search graph of feasible leaves (:func:`cell_path`), the
  chain of cell centres. Consecutive centres of face-adjacent boxes are joined inside the
  two boxes (the segment crosses their common face within the smaller face), so the chain
  is certified.
* ``margin``: Dijkstra on the fine grid (:mod:`fws_planner.planning.finegrid`) under the
  margin weight, whose edges are certified segments.
* ``bottleneck``: the widest path on a fine grid one level finer
  (:data:`~fws_planner.planning.finegrid.BOTTLENECK_LEVEL`; the largest smallest d*,
  from the maximum spanning tree), then the shortest grid path among the nodes whose d*
  is at least ``1 - BOTTLENECK_SLACK`` of it (start and goal always admitted). Where an
  endpoint's own d* (or that of its attach segment) is below the grid's bottleneck, it is
  the best any path can keep, and the path keeps at least that value throughout.

Each route starts and ends at the given points inside feasible leaves; a grid route joins
them to a grid point near them by a certified segment.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np

from fws_planner.exceptions import PlanningError
from fws_planner.planning import graph as fwgraph
from fws_planner.planning.cells import planner_cells
from fws_planner.planning.certify import certify
from fws_planner.planning.finegrid import (
    BOTTLENECK_LEVEL,
    FineGrid,
    cheapest_route,
    fine_grid,
    predecessor_path,
)
from fws_planner.planning.objective import Objective, segment_costs

if TYPE_CHECKING:
    from fws_planner.core.tree import ForceWorkspace

#: A bottleneck path may keep this fraction less than the widest one, to be shorter.
BOTTLENECK_SLACK = 0.01
#: A margin route may leave its start (reach its goal) through any grid node this many
#: grid steps away on every axis.
JOIN_RADIUS = 3


def no_connection(fw: ForceWorkspace) -> PlanningError:
    """The refusal of a start and goal in different feasible components."""
    return PlanningError(f"no feasible connection at this resolution (depth {fw.depth}) "
                         "between start and goal", "no_connection")


def cell_path(fw: ForceWorkspace, g: nx.Graph, s: int, t: int, weight: str,
              alpha: float) -> list[int]:
    """Leaves from s to t minimising the weight: Dijkstra on a cached sparse matrix."""
    if s == t:
        return [s]
    from scipy.sparse.csgraph import dijkstra

    cells = planner_cells(fw)
    M = cells.matrix(g, weight, alpha)
    si, ti = np.searchsorted(cells.nodes, [s, t])
    _, pred = dijkstra(M, directed=False, indices=int(si), return_predecessors=True)
    if pred[ti] < 0:
        raise no_connection(fw)
    out = [int(ti)]
    while out[-1] != si:
        out.append(int(pred[out[-1]]))
    return [int(cells.nodes[i]) for i in reversed(out)]


def cell_path_reference(fw: ForceWorkspace, s: int, t: int, weight: str = "distance",
                        alpha: float = 5.0) -> list[int]:
    """Reference route for :func:`cell_path`: networkx's Dijkstra on the search graph with
    the weight computed edge by edge from the node margins."""
    g = fwgraph.search_graph(fw)
    scale = float(getattr(fw.model, "force_scale", 1.0))
    dn = fw.d_star / scale

    def w(u: int, v: int, e: dict[str, Any]) -> float:
        if weight == "distance":
            return e["distance"]
        return e["distance"] * (0.5 * (1.0 / dn[u] + 1.0 / dn[v])) ** alpha

    return [int(c) for c in nx.dijkstra_path(g, s, t, weight=w)]


@dataclass(frozen=True)
class GridRoute:
    """A fine-grid route.

    Attributes
    ----------
    points : numpy.ndarray
        (k, n) vertices from the start point to the goal point (rad; the grid points
        wrapped into the box, to be unwrapped along the route).
    floor : float
        Bottleneck: the smallest d* (N) the route's refinement must keep (-inf otherwise).
    widest : float
        Bottleneck: the widest bottleneck between start and goal (N; NaN otherwise).
    nodes : int
        Grid nodes on the route.
    """

    points: np.ndarray
    floor: float
    widest: float
    nodes: int


def _join(fw: ForceWorkspace, grid: FineGrid, q: np.ndarray,
          step: float | None = None) -> tuple[int, np.ndarray]:
    """A grid node next to q joined to it by a certified segment, and its image (rad): the
    nearest, or with ``step`` (rad) the one whose segment keeps the largest smallest d*
    (sampled ``step`` apart; for the bottleneck weight)."""
    nodes, images = grid.near(q)
    if nodes.size:
        ok = certify(fw, np.repeat(q[None], nodes.size, 0), images)
        if ok.any():
            if step is None:
                k = int(np.argmax(ok))
            else:
                qq = np.repeat(q[None], int(ok.sum()), 0)
                low = segment_costs(fw.model, qq, images[ok],
                                    Objective("bottleneck", step=step))[1]
                k = int(np.nonzero(ok)[0][np.argmax(low)])
            return int(nodes[k]), images[k]
    raise PlanningError(f"no grid point of the fine grid next to {np.round(q, 4).tolist()} "
                        "(its leaf has no certified neighbour)", "no_connection")


def grid_route(fw: ForceWorkspace, start: np.ndarray, goal: np.ndarray, weight: str,
               alpha: float, step: float, end_floor: float = np.inf) -> GridRoute:
    """The ``margin`` or ``bottleneck`` route between two points of feasible leaves (rad).

    ``end_floor`` (N) is the smallest d* the path must pass anyway (its ends and their
    attach segments): a bottleneck route then needs no more than that.
    """
    from scipy.sparse.csgraph import dijkstra

    if weight == "margin":
        return _margin_route(fw, start, goal, alpha, step)
    grid = fine_grid(fw, BOTTLENECK_LEVEL)
    s, s_img = _join(fw, grid, start, step)
    t, t_img = _join(fw, grid, goal, step)
    widest = grid.widest(s, t)
    if not np.isfinite(widest):
        raise no_connection(fw)
    links = segment_costs(fw.model, np.stack([start, t_img]), np.stack([s_img, goal]),
                          Objective("bottleneck", step=step))[1]
    # within 1 % of the grid's bottleneck; an endpoint (or its attach segment) narrower than
    # that sets the path's smallest d* anyway, and the path keeps at least its d* in between
    ends = min(end_floor, float(links.min()))
    floor = ends if ends < widest else (1.0 - BOTTLENECK_SLACK) * widest
    allowed = grid.d_star >= floor
    allowed[[s, t]] = True
    _, pred = dijkstra(grid.matrix("distance", allowed=allowed), directed=True, indices=s,
                       return_predecessors=True)
    if s != t and pred[t] < 0:
        raise no_connection(fw)
    nodes = predecessor_path(pred, s, t)
    # grid points are wrapped into the box: the caller unwraps the route
    return GridRoute(np.vstack([start, grid.points[nodes], goal]), floor, widest, len(nodes))


def _links(fw: ForceWorkspace, q: np.ndarray, obj: Objective,
           towards: bool) -> tuple[np.ndarray, np.ndarray]:
    """Grid nodes within :data:`JOIN_RADIUS` grid steps of q joined to it by a certified
    segment, and the cost of each segment (q to the node, or the node to q)."""
    grid = fine_grid(fw)
    nodes, images = grid.near(q, radius=JOIN_RADIUS)
    if nodes.size == 0:
        return nodes, np.zeros(0)
    a, b = (images, np.repeat(q[None], nodes.size, 0))[:: 1 if towards else -1]
    ok = certify(fw, a, b, exact=False)
    cost = np.full(nodes.size, np.inf)
    if ok.any():
        cost[ok] = segment_costs(fw.model, a[ok], b[ok], obj)[0]
    keep = np.isfinite(cost)
    return nodes[keep], cost[keep]


def _margin_route(fw: ForceWorkspace, start: np.ndarray, goal: np.ndarray, alpha: float,
                  step: float) -> GridRoute:
    """The least margin cost route, leaving the start and reaching the goal through any
    grid node within :data:`JOIN_RADIUS` steps (the cost near an endpoint of small d*
    dominates the whole path's)."""
    grid = fine_grid(fw)
    obj = Objective("margin", alpha, step=step)
    s_nodes, s_cost = _links(fw, start, obj, towards=False)
    t_nodes, t_cost = _links(fw, goal, obj, towards=True)
    if s_nodes.size == 0 or t_nodes.size == 0:
        s, _ = _join(fw, grid, start)
        t, _ = _join(fw, grid, goal)
        s_nodes, s_cost, t_nodes, t_cost = np.array([s]), np.ones(1), np.array([t]), np.ones(1)
    found = cheapest_route(grid.matrix("margin", alpha), s_nodes, s_cost, t_nodes, t_cost)
    if found is None:
        raise no_connection(fw)
    nodes = found[0]
    return GridRoute(np.vstack([start, grid.points[nodes], goal]), -np.inf, np.nan,
                     len(nodes))
