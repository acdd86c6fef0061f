"""Searching the stance graph: the best climb through holds, or a proof that none exists.

Cost of a climb (m of body travel, or its equivalent): for every transfer, ``step`` plus
``margin * W / d`` (d the transfer's min(d*) of the two stances, N) plus ``low_margin``
when d < ``min_margin * W``; and ``travel`` times the body distance from the start to the
first transfer point, between consecutive transfer points and from the last to the goal
point. The search runs over nodes (label setting: the travel of a step is measured from
the point where its node was entered on the node's cheapest route): Dijkstra, or A* with
the heuristic ``travel * (height still to climb) + step * (transfers still needed)``, the
latter a lower bound from the heights: the goal stance has both contacts within reach
a + b below the target, and one transfer raises the higher contact by at most the best
single rise (the largest |h| of a stance with a feasible point). Successors whose stance
record is not made yet are queued lazily, at a lower bound of their cost, and evaluated
only if popped. With ``travel = 0`` the costs are those of the edges alone and the route
is the cheapest of the graph (tested against :func:`reference_route`).

Lazy refinement (:func:`find_route`). The search starts on the relaxed graph (every
stance relaxed but the start's, see :mod:`~fws_planner.planning.stance_graph`): a relaxed
edge uses the pointwise min(d*), at least the refined one, and its region's best point
for travel. While the best route crosses a relaxed stance, those stances are refined
(their FWs built) and the search repeated. The loop ends with a route through refined
nodes only, or with no route at all, which proves that the refined graph (at this depth
and raster) holds no climb: relaxed nodes and edges over-approximate refined ones. FWs
are built only for stances some best route crossed.

:func:`highest_route` answers "how high can the body get" the same way, and
:func:`explain` says what stops it. :func:`reference_route` is the slow reference: every
stance refined, every simple sequence of nodes tried.

Example (not run: it builds FWs)::

    graph = StanceGraph(params, holds, depth=6)
    route = find_route(graph, start_node, start_xy, target=2.0, costs=SearchCosts())
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fws_planner.planning.stance_graph import Edge, Node, StanceGraph, StanceId

#: Goal points are chosen among members at most this far (m) above the target height.
GOAL_BAND = 0.1
_START = "start"


@dataclass(frozen=True)
class SearchCosts:
    """Weights of the climb cost (see the module docstring).

    Attributes
    ----------
    step : float
        Cost of one transfer (m-equivalent), > 0.
    travel : float
        Cost per metre of body travel (-), >= 0.
    margin : float
        Cost of a transfer at min(d*) = W (m-equivalent); it grows as W / min(d*).
    min_margin : float
        min(d*)/W (-) below which a transfer costs ``low_margin`` more.
    low_margin : float
        Cost added to a transfer whose min(d*)/W is below ``min_margin`` (m-equivalent).
    inflation : float
        Weight (>= 1) of A*'s heuristic: 1 gives the cheapest climb; w > 1 one that costs
        at most w times as much, found with far fewer stances looked at.

    Examples
    --------
    >>> c = SearchCosts()
    >>> round(c.transfer(150.0, 300.0), 3), round(c.transfer(30.0, 300.0), 3)
    (0.4, 1.4)
    """

    step: float = 0.3
    travel: float = 1.0
    margin: float = 0.05
    min_margin: float = 0.5
    low_margin: float = 0.6
    inflation: float = 1.0

    def transfer(self, d: float, W: float) -> float:
        """Cost of a transfer whose min(d*) is ``d`` (N) for weight ``W`` (N)."""
        extra = self.low_margin if d < self.min_margin * W else 0.0
        return self.step + self.margin * W / d + extra


@dataclass(frozen=True)
class Route:
    """A path through the stance graph.

    Attributes
    ----------
    nodes : tuple of node
        From the start node to the last one.
    edges : tuple of Edge
        The transfers, one fewer than the nodes.
    goal : (row, col, branch) or None
        The raster point the climb ends at in the last node (None: at the body goal).
    cost : float
        Cost as defined in the module docstring.
    """

    nodes: tuple[Node, ...]
    edges: tuple[Edge, ...]
    goal: tuple[int, int, int] | None
    cost: float


@dataclass(frozen=True)
class BodyGoal:
    """The climb must end with the body at ``xy`` (m, ``world``), left-limb branch
    ``elbow`` (0 down, 1 up), or within ``tolerance`` (m) of it."""

    xy: tuple[float, float]
    elbow: int = 0
    tolerance: float = 0.0


def steps_needed(graph: StanceGraph, sid: StanceId, target: float) -> float:
    """A lower bound on the transfers from stance ``sid`` to one whose body reaches
    ``target`` (m): both contacts must end within reach below it, and a transfer raises
    the higher contact by at most ``graph.rise``."""
    y = (float(graph.holds.y[sid[0]]), float(graph.holds.y[sid[1]]))
    need = target - graph.raster.reach
    if min(y) >= need:
        return 0.0
    if max(y) >= need:
        return 1.0
    if graph.rise <= 0:
        return math.inf
    return 1.0 + math.ceil((need - max(y)) / graph.rise - 1e-9)


def _goal_point(graph: StanceGraph, node: Node, target: float) -> tuple[int, int, int] | None:
    return graph.point(node, target, target + GOAL_BAND) or graph.point(node, target)


def _dist(a: np.ndarray, b: np.ndarray) -> float:
    return math.hypot(float(a[0] - b[0]), float(a[1] - b[1]))


@dataclass
class _Search:
    """One search over the graph as it is: costs so far, parents and the body position
    (m, ``world``) each node was entered at on its cheapest route."""

    graph: StanceGraph
    costs: SearchCosts
    target: float | None
    heuristic: bool
    body_goal: BodyGoal | None = None
    g: dict = field(default_factory=dict)
    parent: dict = field(default_factory=dict)
    entry: dict = field(default_factory=dict)
    closed: set = field(default_factory=set)
    heap: list = field(default_factory=list)
    steps: dict = field(default_factory=dict)
    tick: int = 0
    expanded: int = 0

    def h(self, sid: StanceId, y_in: float) -> float:
        """Travel still needed (at least the height from ``y_in`` up to the target) and
        the transfers still needed from stance ``sid``, each at its least cost."""
        if self.target is None or not self.heuristic:
            return 0.0
        c = self.costs
        steps = self.steps.get(sid)
        if steps is None:
            steps = self.steps[sid] = c.step * steps_needed(self.graph, sid, self.target)
        return c.inflation * (c.travel * max(0.0, self.target - y_in) + steps)

    def push(self, state: Any, g: float, parent: Any, at: tuple[float, float] | None,
             f: float) -> None:
        """Queue ``state`` (a node, a goal or a lazy step) at cost g and priority f."""
        if state in self.closed or g >= self.g.get(state, math.inf):
            return
        self.g[state], self.parent[state], self.entry[state] = g, parent, at
        self.tick += 1
        heapq.heappush(self.heap, (f, self.tick, state))

    def expand(self, node: Node) -> None:
        """The goal from ``node`` if it reaches the target, and a step to every stance one
        step away, evaluated at once if its record is known, else only if popped."""
        graph, here = self.graph, self.entry[node]
        self.expanded += 1
        g = self.g[node]
        if self.target is not None:
            self.finish(node)
        top, reach = graph.top(node), graph.raster.reach
        for t in graph.neighbours(node, feasible=False):
            known = graph.known(t)
            if known:
                self.step(node, t)
            elif known is None:  # its record is still to be made: only if this is popped
                # the transfer point is a member of ``node`` within reach of t's holds
                y = (float(graph.holds.y[t[0]]), float(graph.holds.y[t[1]]))
                lo, hi = max(y) - reach, min(top, min(y) + reach)
                travel = max(0.0, lo - float(here[1]))
                g_lb = g + self.costs.step + self.costs.travel * travel
                self.push(("step", node, t), g_lb, (node, None), None, g_lb + self.h(t, hi))

    def finish(self, node: Node) -> None:
        """Queue the end of the climb in ``node`` if the goal can be reached there."""
        graph, goal = self.graph, self.body_goal
        if goal is None:
            gp = _goal_point(graph, node, self.target) if graph.top(node) >= self.target \
                else None
            if gp is None:
                return
            at = graph.body(gp[0], gp[1])
        elif graph.reaches(node, goal.xy, goal.elbow, goal.tolerance):
            at = np.asarray(goal.xy, float)
        else:
            return
        g = self.g[node] + self.costs.travel * _dist(at, self.entry[node])
        self.push(("goal", node), g, (node, None), None, g)

    def step(self, node: Node, t: StanceId) -> None:
        """Evaluate the transfers from ``node`` to stance ``t`` and push their targets.

        A relaxed edge's point is the best of its relaxed region, an estimate of where the
        refined one will be (its margin cost is a lower bound)."""
        graph, (hx, hy) = self.graph, self.entry[node]
        W, travel_w, g0 = graph.params.W, self.costs.travel, self.g[node]
        xs, res = graph.raster.xs, graph.raster.res
        for e in graph.edges_to(node, t):
            x, y = float(xs[e.col]), (e.row + 0.5) * res
            g = g0 + self.costs.transfer(e.d, W) + travel_w * math.hypot(x - hx, y - hy)
            self.push(e.target, g, (node, e), (x, y), g + self.h(e.target[0], y))

    def run(self, start: Node, start_xy: np.ndarray) -> Any:
        """Pop states until a goal (returned) or none is left (None)."""
        xy = (float(start_xy[0]), float(start_xy[1]))
        self.push(start, 0.0, None, xy, self.h(start[0], xy[1]))
        while self.heap:
            _f, _t, state = heapq.heappop(self.heap)
            if state in self.closed:
                continue
            self.closed.add(state)
            if state[0] == "goal":
                return state
            if state[0] == "step":
                self.step(state[1], state[2])
            else:
                self.expand(state)
        return None

    def unwind(self, state: Any) -> tuple[list[Node], list[Edge]]:
        """The nodes and edges of the cheapest route to ``state``."""
        if state[0] == "goal":
            state = self.parent[state][0]
        nodes, edges = [state], []
        while self.parent[state] is not None:
            state, e = self.parent[state]
            nodes.append(state)
            edges.append(e)
        return nodes[::-1], edges[::-1]


def _search(graph: StanceGraph, start: Node, start_xy: np.ndarray, target: float | None,
            costs: SearchCosts, heuristic: bool, body_goal: BodyGoal | None = None
            ) -> tuple[_Search, Any]:
    search = _Search(graph, costs, target, heuristic, body_goal)
    goal = search.run(start, start_xy)
    graph.counts["states_expanded"] = graph.counts.get("states_expanded", 0) + search.expanded
    graph.counts["searches"] = graph.counts.get("searches", 0) + 1
    return search, goal


def _refine(graph: StanceGraph, nodes: list[Node]) -> int:
    """Refine the relaxed stances among ``nodes``; how many there were."""
    todo = list(dict.fromkeys(n[0] for n in nodes if not graph.refined(n[0])))
    for sid in todo:
        graph.refine(sid)
    return len(todo)


def find_route(graph: StanceGraph, start: Node, start_xy: np.ndarray, target: float,
               costs: SearchCosts, heuristic: bool = True, body_goal: BodyGoal | None = None
               ) -> Route | None:
    """The cheapest climb from ``start`` (a refined node, body at ``start_xy``) to a node
    whose body reaches ``target`` (m), or ``body_goal`` (its height is ``target``), or
    None if the refined graph holds none.

    A* (Dijkstra without ``heuristic``) on the graph with its relaxed stances, refining
    the relaxed stances of the route found and searching again until a route crosses
    refined stances only. The travel of a step is measured from where its node was
    entered on the node's cheapest route.

    Examples
    --------
    See the module docstring; the tests hold it equal to :func:`reference_route`.
    """
    while True:
        search, goal = _search(graph, start, start_xy, float(target), costs, heuristic,
                               body_goal)
        if goal is None:
            return None
        nodes, edges = search.unwind(goal)
        if _refine(graph, nodes) == 0:
            point = _goal_point(graph, nodes[-1], target) if body_goal is None else None
            return Route(tuple(nodes), tuple(edges), point, search.g[goal])


def highest_route(graph: StanceGraph, start: Node, start_xy: np.ndarray,
                  costs: SearchCosts) -> Route:
    """The cheapest route to the refined node whose members reach highest: how high the
    body can get, refining relaxed stances (their tops are upper bounds) until the
    highest one reached is refined and so is its route."""
    while True:
        search, _ = _search(graph, start, start_xy, None, costs, False)
        nodes = [s for s in search.closed if isinstance(s[0], tuple)]  # not goals, steps
        best = max(nodes, key=lambda s: (graph.top(s), -search.g[s]))
        nodes, edges = search.unwind(best)
        if _refine(graph, nodes) == 0:
            return Route(tuple(nodes), tuple(edges), graph.point(best, graph.top(best)),
                         search.g[best])


def explain(graph: StanceGraph, node: Node, target: float) -> str:
    """Why the climb stops at ``node``: one clause (no trailing full stop)."""
    from fws_planner.planning.planner import blocking_constraints

    sid = node[0]
    heights = {"left": float(graph.holds.y[sid[0]]), "right": float(graph.holds.y[sid[1]])}
    stepped = {e.target[0] for e in graph.edges(node)}
    parts = []
    for side, wall in enumerate(("left", "right")):
        # the steps on this wall move hold ``side`` of the stance id, upwards
        cands = [t for t in graph.neighbours(node, feasible=False)
                 if t[side] != sid[side] and graph.holds.y[t[side]] > heights[wall]]
        if not cands:
            parts.append(f"no hold within reach above {heights[wall]:.3g} m on the {wall} wall")
            continue
        if any(t in stepped for t in cands):
            parts.append(f"the steps up on the {wall} wall lead no higher")
            continue
        # no member of this node is feasible in any next stance: what binds there
        best = max(cands, key=lambda s: _closest(graph, node, s)[0])
        _d, q = _closest(graph, node, best)
        why = blocking_constraints(graph.model(best), q) if q is not None else "kinematic"
        parts.append(f"the holds within reach above {heights[wall]:.3g} m on the {wall} wall "
                     f"give no transfer (at {graph.holds.y[best[side]]:.3g} m, mu "
                     f"{graph.holds.mu[best[side]]:g}: {why} binds)")
    return "; ".join(parts)


def _closest(graph: StanceGraph, node: Node, t: StanceId) -> tuple[float, np.ndarray | None]:
    """The member position of ``node`` closest to feasible in stance ``t`` (largest d* there,
    negative ones included) and its q in ``t``'s chart."""
    from fws_planner.core import margin

    K = graph.raster.K
    rows = np.nonzero(graph.members(node).any(axis=(1, 2)))[0]
    rows_t = rows - (graph.record(t)[0] - graph.record(node[0])[0])
    keep = (rows_t >= 0) & (rows_t <= 2 * K)
    mask = graph.members(node).any(axis=-1)[rows[keep]]
    q = graph.record(t)[3].q[rows_t[keep]][mask].reshape(-1, 2)
    q = q[np.all(np.isfinite(q), axis=-1)]
    if q.shape[0] == 0:
        return -math.inf, None
    d = margin.evaluate(graph.model(t), q).d_star
    d = np.where(np.isfinite(d), d, -math.inf)
    k = int(np.argmax(d))
    return float(d[k]), q[k]


# --------------------------------------------------------------------------- reference
def reference_route(graph: StanceGraph, start: Node, start_xy: np.ndarray, target: float,
                    costs: SearchCosts, max_steps: int = 8) -> Route | None:
    """The slow, obviously correct search: refine every stance within reach, then try
    every sequence of distinct nodes of at most ``max_steps`` transfers from ``start``
    (depth-first, pruned only by the best cost found, costs being positive) and keep the
    cheapest that reaches ``target``."""
    for sid in graph.all_stances():
        graph.refine(sid)
    W = graph.params.W
    start_xy = np.asarray(start_xy, float)
    best: list[Any] = [math.inf, None]

    def dfs(path: list[Node], edges: list[Edge], here: np.ndarray, cost: float) -> None:
        if cost >= best[0]:
            return
        node = path[-1]
        if graph.top(node) >= target:
            gp = _goal_point(graph, node, target)
            total = cost + costs.travel * float(np.hypot(*(graph.body(gp[0], gp[1]) - here)))
            if total < best[0]:
                best[:] = [total, (list(path), list(edges), gp)]
        if len(edges) >= max_steps:
            return
        for e in graph.edges(node):
            if e.target in path:
                continue
            at = graph.body(e.row, e.col)
            step = costs.transfer(e.d, W) + costs.travel * float(np.hypot(*(at - here)))
            dfs(path + [e.target], edges + [e], at, cost + step)

    dfs([start], [], start_xy, 0.0)
    if best[1] is None:
        return None
    nodes, edges, gp = best[1]
    return Route(tuple(nodes), tuple(edges), gp, float(best[0]))


def reachable_nodes(graph: StanceGraph, start: Node) -> Iterator[Node]:
    """Every node reachable from ``start`` over the graph as it is (breadth first)."""
    seen, todo = {start}, [start]
    while todo:
        node = todo.pop()
        yield node
        for e in graph.edges(node):
            if e.target not in seen:
                seen.add(e.target)
                todo.append(e.target)
