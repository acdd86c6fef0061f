"""Paths inside one force workspace (design note, section 5).

:func:`plan` joins a start and a goal configuration under one of three weights:

* ``distance``: body travel. Dijkstra on the search graph of
  :mod:`fws_planner.planning.graph` (feasible leaves, face neighbours, the +-pi seam
  included), weight ||x1 - x2|| between cell centres;
* ``margin``: the integral of (W/d*)^alpha along the body path, the paper's criterion.
  Dijkstra on the fine grid of :mod:`fws_planner.planning.finegrid` (grid points in
  feasible leaves, d* at each, certified edges), weight ||x1 - x2|| ((W/d1 + W/d2)/2)^alpha;
* ``bottleneck``: the widest path, the one that keeps the largest smallest d*, and the
  shortest among those within 1 % of it (:mod:`fws_planner.planning.route`).

The route is then refined (:mod:`fws_planner.planning.refine`): straight runs merged,
shortcuts (the cheapest chain through the route's vertices), two passes of corner
cutting, each new segment accepted only if it is *certified* (it lies in
the union of closed feasible leaves, checked exactly against the finest grid by
:func:`~fws_planner.planning.certify.certify`) and costs no more under the weight,
measured along the segment with d* afresh. Each segment is then subdivided so that
consecutive waypoints are at most ``spacing`` apart in joint space (rad); subdividing
keeps the polyline. Every straight segment of the result is certified again and reported
in ``segment_checks`` (``"cells"``), and the whole path is re-checked with d* afresh by
:func:`verify_path` (waypoints and points sampled on every segment).

Waypoints carry the body position in ``world`` (stance frame + (0, y_offset)), the three
joint torques (N m) and the tangential/normal ratio at each contact at the squeeze that
maximises the margin, and d* (N). Angles are unwrapped along the path: a path across the
+-pi seam comes out continuous (it may leave [-pi, pi); wrap it if a consumer needs to).

A start or goal lying in an unresolved (mixed) leaf but feasible itself is joined to a
nearby feasible leaf by a straight segment checked pointwise (d* > 0, reach, joint
ranges, geometry) at dense samples, then certified if it can be by boxes of its own
(``"boxes"``); those it cannot be are reported as ``"sampled"`` (the only segments of a
path that are not certified). Failures raise
:class:`~fws_planner.exceptions.PlanningError` with ``reason`` ``start_infeasible``,
``goal_infeasible`` or ``no_connection`` and a message naming the constraints that bind
at the refused configuration.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
>>> a = resolve_body(fw, (0.8, 0.55)); b = resolve_body(fw, (0.7, 0.25))
>>> path = plan(fw, a, b, weight="distance")
>>> path.min_d_star > 0, path.certified, sorted(path.waypoints[0].to_dict())
(True, True, ['body', 'd_star', 'friction_ratio', 'q', 'torques'])
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from fws_planner.core import margin
from fws_planner.core.angles import nearest_image, wrap_into
from fws_planner.core.files import json_safe
from fws_planner.core.robot import BIND_NONE
from fws_planner.core.tree import binding_name, obstacle_name
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning import graph as fwgraph
from fws_planner.planning.cells import PlannerCells, planner_cells
from fws_planner.planning.certify import certify, certify_by_boxes
from fws_planner.planning.finegrid import GRID_LEVEL
from fws_planner.planning.objective import Objective, path_cost, segment_costs
from fws_planner.planning.refine import (
    MIN_SPACING,
    refine_path,
    resample,
    sample_segments,
    unwrap,
)
from fws_planner.planning.route import (
    cell_path,
    cell_path_reference,
    grid_route,
    no_connection,
)
from fws_planner.planning.verify import pointwise_margin, verify_path
from fws_planner.planning.waypoint import Waypoint

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel
    from fws_planner.core.tree import ForceWorkspace

#: Default joint-space distance between consecutive waypoints (rad).
DEFAULT_SPACING = 0.05
#: Weights accepted by :func:`plan`.
WEIGHTS = ("distance", "margin", "bottleneck")
#: How each segment of a path was checked: exactly against the feasible cells, or (an
#: attach segment of an endpoint in a mixed leaf) pointwise at dense samples.
CHECK_CELLS, CHECK_BOXES, CHECK_SAMPLED = "cells", "boxes", "sampled"

__all__ = ["CHECK_BOXES", "CHECK_CELLS", "CHECK_SAMPLED", "DEFAULT_SPACING", "WEIGHTS",
           "PlannedPath", "attach", "blocking_constraints", "cell_path_reference",
           "make_waypoints", "plan", "resolve_body", "verify_path"]


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class PlannedPath:
    """A path in one FW.

    Attributes
    ----------
    waypoints: the waypoints, start first.
    length_body: body travel along the waypoints (m).
    min_d_star: smallest d* (N) at the waypoints and on the sampled segments between them.
    weight: ``distance``, ``margin`` or ``bottleneck``.
    goal_q: the configuration reached (rad, unwrapped like the waypoints).
    goal_adjusted: True when the requested goal was replaced by the nearest feasible one.
    stats: counts and timing (graph size, cells on the path, vertices, seconds, ...).
    certified: every straight segment between consecutive waypoints lies in the union of
        the closed feasible leaves (checked exactly, :func:`~.certify.certify`), except the
        attach segments of a start or goal in a mixed leaf, checked pointwise at dense
        samples: the continuous polyline is feasible.
    segment_checks: per segment (len(waypoints) - 1 entries), ``"cells"`` (certified by the
        feasible cells), ``"boxes"`` (an attach segment certified by boxes of its own that
        the cell tests prove feasible, :func:`~.certify.certify_by_boxes`) or ``"sampled"``
        (an attach segment only checked pointwise, densely).
    cost: the path's cost under its own weight (m), measured along the path
        (:func:`~fws_planner.planning.objective.path_cost`).

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
    >>> p = plan(fw, resolve_body(fw, (0.8, 0.55)), resolve_body(fw, (0.7, 0.25)))
    >>> p.qs.shape[1], p.bodies.shape[1], p.certified, p.fully_certified
    (2, 2, True, True)
    >>> sorted(p.to_dict())[:4]
    ['certified', 'cost', 'fully_certified', 'goal_adjusted']
    """

    waypoints: tuple[Waypoint, ...]
    length_body: float
    min_d_star: float
    weight: str
    goal_q: tuple[float, ...]
    goal_adjusted: bool
    stats: dict[str, Any] = field(default_factory=dict)
    certified: bool = False
    segment_checks: tuple[str, ...] = ()
    cost: float = math.nan

    @property
    def qs(self) -> np.ndarray:
        """Waypoint configurations as an (k, n) array (rad)."""
        return np.array([w.q for w in self.waypoints], dtype=float)

    @property
    def bodies(self) -> np.ndarray:
        """Waypoint body positions in ``world`` as a (k, 2) array (m)."""
        return np.array([w.body for w in self.waypoints], dtype=float)

    @property
    def fully_certified(self) -> bool:
        """Every segment is certified, by the feasible cells or by boxes of its own (none
        merely sampled)."""
        return self.certified and all(c != CHECK_SAMPLED for c in self.segment_checks)

    def __repr__(self) -> str:
        adjusted = ", goal_adjusted=True" if self.goal_adjusted else ""
        return (f"PlannedPath(weight={self.weight!r}, waypoints={len(self.waypoints)}, "
                f"length_body={self.length_body:.4g} m, min_d_star={self.min_d_star:.4g} N"
                f"{adjusted})")

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``waypoints``, ``length_body`` (m), ``min_d_star`` (N), ``weight``,
        ``goal_q`` (rad), ``goal_adjusted``, ``certified``, ``fully_certified``,
        ``segment_checks``, ``cost`` (m), ``stats``."""
        return {
            "waypoints": [w.to_dict() for w in self.waypoints],
            "length_body": float(self.length_body),
            "min_d_star": json_safe(float(self.min_d_star)),
            "weight": self.weight,
            "goal_q": [float(v) for v in self.goal_q],
            "goal_adjusted": bool(self.goal_adjusted),
            "certified": bool(self.certified),
            "fully_certified": bool(self.fully_certified),
            "segment_checks": list(self.segment_checks),
            "cost": json_safe(float(self.cost)),
            "stats": dict(self.stats),
        }


# --------------------------------------------------------------------------- inputs
def _as_q(model, q, what: str) -> np.ndarray:
    try:
        arr = np.asarray(q, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{what} configuration {q!r} is not a list of numbers") from None
    if arr.shape != (model.dim,):
        raise InputError(f"{what} configuration needs {model.dim} angles, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} configuration {arr.tolist()} is not finite")
    per = np.asarray(model.periodic, dtype=bool)
    outside = ~per & ((arr < model.lower) | (arr > model.upper))
    if outside.any():
        raise InputError(f"{what} configuration {arr.tolist()} lies outside the C-space box")
    return wrap_into(model, arr)


def resolve_body(fw: ForceWorkspace, body_xy: npt.ArrayLike, elbow: str = "down",
                 y_offset: float = 0.0) -> np.ndarray:
    """The configuration of the FW's stance that puts the body at ``body_xy``.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW of the stance (its model needs ``ik_body``, as the climber has).
    body_xy : sequence of float
        Body position (x, y) in ``world`` (m).
    elbow : str
        Branch of the left limb, ``"down"`` or ``"up"``; the right limb's pose is the FW's.
    y_offset : float
        Height of the stance's left contact in ``world`` (m).

    Returns
    -------
    numpy.ndarray
        The configuration (q1, q2) (rad).

    Raises
    ------
    InputError
        If the position is not two finite numbers, the elbow is unknown, or either limb
        cannot reach the position.

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=4)
    >>> q = resolve_body(fw, (0.5, 0.2))
    >>> [round(float(v), 6) for v in fw.model.body_position(q)]
    [0.5, 0.2]
    """
    model = fw.model
    try:
        X = np.asarray(body_xy, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"body position {body_xy!r} is not two numbers") from None
    if X.shape != (2,) or not np.all(np.isfinite(X)):
        raise InputError(f"body position {body_xy!r} must be two finite numbers (x, y) in m")
    if elbow not in ("down", "up"):
        raise InputError(f"left elbow {elbow!r} must be 'down' or 'up'")
    if not hasattr(model, "ik_body"):
        raise InputError("this robot model has no body inverse kinematics; give a configuration")
    local = X - np.array([0.0, float(y_offset)])
    q = np.asarray(model.ik_body(local, elbow=elbow), dtype=float)
    x, y = (float(v) for v in X)
    p = getattr(model, "params", None)
    if not np.all(np.isfinite(q)):
        extra = f" (its distance from the left contact must lie in [{abs(p.a - p.b):g}, " \
                f"{p.a + p.b:g}] m)" if p is not None else ""
        raise InputError(f"body position ({x:g}, {y:g}) is out of reach of the left limb{extra}")
    if float(model.reach(q)) <= 0.0:
        raise InputError(f"body position ({x:g}, {y:g}) is out of reach of the right limb")
    return q


# --------------------------------------------------------------------------- explanations
def blocking_constraints(model: RobotModel, q: np.ndarray) -> str:
    """Which constraints bind at q (rad): ``kinematic``, ``joint_limit``, a geometric one
    (``wall_left``, ``wall_right``, ``obstacle 'NAME'``, ``limb_contact``) or ``row / row``."""
    q = np.asarray(q, dtype=float)
    if float(model.reach(q)) <= 0.0:
        return "kinematic"
    if not bool(model.joint_ok(q)):
        return "joint_limit"
    geometry = getattr(model, "geometry_binding", None)
    code = int(geometry(q)) if geometry is not None else BIND_NONE
    if code != BIND_NONE:
        name = obstacle_name(model, code)
        return f"obstacle {name!r}" if name is not None else str(binding_name(model, code))
    res = margin.evaluate(model, q)
    names = []
    for r in (int(res.upper_row), int(res.lower_row)):
        if r >= 0 and model.row_names[r] not in names:
            names.append(model.row_names[r])
    return " / ".join(names) if names else "no force row"


def _refusal(fw, q: np.ndarray, what: str) -> PlanningError:
    model = fw.model
    reason = f"{what}_infeasible"
    pointwise = bool(margin.feasible(model, q[None])[0])
    if pointwise:
        d = float(margin.evaluate(model, q).d_star)
        return PlanningError(
            f"{what} lies in an unresolved cell at depth {fw.depth} (d* = {d:.4g} N there) "
            "with no checked straight move to a feasible cell; try a larger --depth", reason)
    d = float(margin.evaluate(model, q).d_star)
    dtxt = f" (d* = {d:.4g} N)" if math.isfinite(d) else ""
    return PlanningError(f"{what} is infeasible: {blocking_constraints(model, q)} binds "
                         f"there{dtxt}", reason)


# --------------------------------------------------------------------------- attaching
def attach(fw: ForceWorkspace, cells: PlannerCells, q: np.ndarray, comp: np.ndarray,
           allowed: int | None = None,
           obj: Objective | None = None) -> tuple[int, np.ndarray] | None:
    """A feasible leaf that q connects to, and the polyline from q into it.

    Returns (leaf, points) where points (rad) run from q to a point inside the leaf (just [q] if
    q lies in a feasible leaf), or None. ``allowed`` restricts to one graph component. The
    candidates are the 8 nearest feasible leaves (a point of their inner half, and their
    centre); the first whose straight segment is feasible at dense samples is taken, or,
    with a margin objective ``obj``, the cheapest of those (near a start of small d* the
    way out dominates the path's cost).
    """
    leaf = int(cells.leaf(fw, q[None])[0])
    if cells.feasible[leaf] and (allowed is None or comp[leaf] == allowed):
        return leaf, q[None]
    if not bool(margin.feasible(fw.model, q[None])[0]):
        return None
    feas = np.nonzero(cells.feasible & ((comp == allowed) if allowed is not None else True))[0]
    if feas.size == 0:
        return None
    lo, hi = fw.lo[feas], fw.hi[feas]
    centre = 0.5 * (lo + hi)
    img = nearest_image(fw.model, q[None], centre)
    inset = 0.25 * (hi - lo)
    target = np.clip(img, lo + inset, hi - inset)
    gap = np.linalg.norm(target - img, axis=-1)
    order = np.argsort(gap)[:8]
    order = order[gap[order] <= 8 * float(np.max(cells.finest))]
    best: tuple[float, int, np.ndarray] | None = None
    cheapest = obj is not None and obj.weight == "margin"
    for k in order:
        for point in ((target[k], centre[k]) if cheapest else (target[k],)):
            tgt = nearest_image(fw.model, point, q)
            pts, _, _ = sample_segments(q[None], tgt[None], cells.step / 2)
            outside = ~cells.feasible[cells.leaf(fw, pts)]
            if outside.any() and not np.all(pointwise_margin(fw.model, pts[outside]) > 0):
                continue
            if not cheapest:
                return int(feas[k]), np.vstack([q[None], tgt[None]])
            cost = float(segment_costs(fw.model, q[None], tgt[None], obj)[0][0])
            if best is None or cost < best[0]:
                best = (cost, int(feas[k]), tgt)
    if best is None:
        return None
    return best[1], np.vstack([q[None], best[2][None]])


def _nearest_goal(fw, cells: PlannerCells, goal: np.ndarray, comp: np.ndarray, component: int,
                  tolerance: float):
    """Nearest (in body travel) point of a feasible leaf of ``component``, within tolerance."""
    feas = np.nonzero(cells.feasible & (comp == component))[0]
    if feas.size == 0:
        return None
    model = fw.model
    n = model.dim
    lo, hi = fw.lo[feas], fw.hi[feas]
    frac = np.stack(np.meshgrid(*[np.array([0.02, 0.5, 0.98])] * n, indexing="ij"),
                    axis=-1).reshape(-1, n)
    cand = (lo[:, None, :] + frac[None] * (hi - lo)[:, None, :]).reshape(-1, n)
    centre = 0.5 * (lo + hi)
    img = nearest_image(model, goal[None], centre)
    clip = np.clip(img, lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
    cand = np.vstack([cand, clip])
    target = np.asarray(model.body_position(goal), dtype=float)
    dist = np.linalg.norm(np.asarray(model.body_position(cand), dtype=float) - target, axis=-1)
    best = int(np.argmin(dist))
    if dist[best] > tolerance:
        return None
    return wrap_into(model, cand[best]), float(dist[best])


# --------------------------------------------------------------------------- planning
def plan(fw: ForceWorkspace, start_q: npt.ArrayLike, goal_q: npt.ArrayLike,
         weight: str = "distance", alpha: float = 5.0,
         spacing: float = DEFAULT_SPACING, tolerance: float = 0.0,
         y_offset: float = 0.0) -> PlannedPath:
    """Plan a path from ``start_q`` to ``goal_q`` inside one force workspace.

    A route through the feasible cells (cell graph or fine grid, by weight), then
    refinement into a polyline of certified segments (see the module docstring),
    re-checked afresh with :func:`~fws_planner.planning.verify.verify_path`.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW of the stance.
    start_q, goal_q : sequence of float
        Start and goal configurations (rad).
    weight : str
        ``"distance"`` (shortest body travel), ``"margin"`` (steers clear of the limits:
        the least integral of (W/d*)^alpha) or ``"bottleneck"`` (the largest smallest d*,
        then the shortest within 1 % of it).
    alpha : float
        Exponent of the margin weight (-), default 5 as in the paper.
    spacing : float
        Largest joint-space distance between consecutive waypoints (rad).
    tolerance : float
        If > 0, an infeasible or unconnected goal is replaced by the nearest feasible
        configuration connected to the start whose body position lies within
        ``tolerance`` (m) of the requested one (``goal_adjusted`` then says so).
    y_offset : float
        Height of the stance's left contact in ``world`` (m), for the body positions.

    Returns
    -------
    PlannedPath
        Waypoints from start to goal, body travel (m), min d* (N), the certificate of
        every segment (``certified``, ``segment_checks``), the cost under the weight (m)
        and statistics.

    Raises
    ------
    ParameterError
        If ``weight``, ``alpha``, ``spacing`` or ``tolerance`` is out of range.
    InputError
        If a configuration is not n finite numbers inside the C-space box.
    PlanningError
        If the start or goal is infeasible or they are not connected (``reason`` says
        which: ``start_infeasible``, ``goal_infeasible``, ``no_connection``).

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
    >>> path = plan(fw, resolve_body(fw, (0.8, 0.55)), resolve_body(fw, (0.7, 0.25)))
    >>> path
    PlannedPath(weight='distance', waypoints=..., length_body=... m, min_d_star=... N)
    >>> path.min_d_star > 0
    True
    """
    t0 = time.perf_counter()
    if weight not in WEIGHTS:
        raise ParameterError("weight", weight, f"choose one of {WEIGHTS}")
    for key, val, lo_ok in (("alpha", alpha, 0.0), ("tolerance", tolerance, 0.0)):
        if not isinstance(val, (int, float)) or not math.isfinite(val) or val < lo_ok:
            raise ParameterError(key, val, "must be a finite number >= 0")
    if not isinstance(spacing, (int, float)) or not math.isfinite(spacing) or spacing <= 0:
        raise ParameterError("spacing", spacing, "must be a positive number (rad)")
    if spacing < MIN_SPACING:
        raise ParameterError("spacing", spacing, f"is below the limit of {MIN_SPACING:g} rad")
    alpha = float(alpha)
    model = fw.model
    start = _as_q(model, start_q, "start")
    goal = _as_q(model, goal_q, "goal")
    requested_goal = goal.copy()
    g = fwgraph.search_graph(fw)
    comp = fwgraph.components(fw)
    cells = planner_cells(fw)

    link = Objective(weight, alpha, step=cells.step / 2)
    s_att = attach(fw, cells, start, comp, obj=link)
    if s_att is None:
        raise _refusal(fw, start, "start")
    s_leaf, s_pts = s_att
    component = int(comp[s_leaf])
    g_att = attach(fw, cells, goal, comp, allowed=component, obj=link)
    adjusted = False
    offset = 0.0
    if g_att is None:
        if attach(fw, cells, goal, comp) is None:
            err = _refusal(fw, goal, "goal")
        else:
            err = no_connection(fw)
        if tolerance > 0:
            near = _nearest_goal(fw, cells, goal, comp, component, tolerance)
            if near is None:
                raise PlanningError(f"{err}; no feasible goal connected to the start within "
                                    f"{tolerance:g} m", err.reason)
            goal, offset = near
            adjusted = True
            g_att = attach(fw, cells, goal, comp, allowed=component, obj=link)
        if g_att is None:
            raise err
    g_leaf, g_pts = g_att
    core, obj, route_stats = _route(fw, g, s_leaf, g_leaf, s_pts, g_pts, weight, alpha)
    # start (and its attach segment), the route, goal (attach segment reversed)
    raw = unwrap(model, np.vstack([s_pts[:-1], core, g_pts[::-1][1:]]))
    n_head, n_tail = s_pts.shape[0] - 1, g_pts.shape[0] - 1
    head, tail = raw[:n_head + 1], raw[raw.shape[0] - n_tail - 1:]
    route_pts = raw[n_head:raw.shape[0] - n_tail]
    result = _finish(fw, head, refine_path(fw, route_pts, obj), tail, spacing)
    if result is None:  # a mislabelled cell (paper test): fall back to the route itself
        result = _finish(fw, head, route_pts, tail, spacing)
    if result is None:
        raise PlanningError(
            f"the path through the feasible cells is not feasible where checked afresh (the "
            f"FW was built with the {fw.test!r} test, whose labels can be wrong)",
            "no_connection")
    qs, checks, min_d, n_vertices = result
    waypoints = make_waypoints(model, qs, y_offset)
    bodies = np.array([w.body for w in waypoints])
    length = float(np.sum(np.linalg.norm(np.diff(bodies, axis=0), axis=-1)))
    stats = {
        "graph_nodes": int(cells.nodes.size),
        "graph_edges": len(g.graph["edge_u"]),
        **route_stats,
        "vertices": n_vertices,
        "waypoints": len(waypoints),
        "depth": fw.depth,
        "alpha": alpha,
        "spacing": float(spacing),
        "sampled_segments": int(sum(c == CHECK_SAMPLED for c in checks)),
        "seconds": time.perf_counter() - t0,
    }
    if adjusted:
        stats["goal_requested"] = [float(v) for v in requested_goal]
        stats["goal_offset_body"] = offset
    cost = length if weight != "margin" else path_cost(model, qs, weight, alpha, cells.step)
    return PlannedPath(tuple(waypoints), length, min_d, weight, tuple(float(v) for v in qs[-1]),
                       adjusted, stats, True, checks, cost)


def _route(fw: ForceWorkspace, g: Any, s_leaf: int, g_leaf: int, s_pts: np.ndarray,
           g_pts: np.ndarray, weight: str,
           alpha: float) -> tuple[np.ndarray, Objective, dict[str, Any]]:
    """The route between the attach points (cell chain or fine grid), the objective of its
    refinement and what to report of it."""
    cells = planner_cells(fw)
    s_in, g_in = s_pts[-1], g_pts[-1]
    if weight == "distance":
        leaves = cell_path(fw, g, s_leaf, g_leaf, weight, alpha)
        core = np.vstack([s_in[None], cells.centres[leaves], g_in[None]])
        return core, Objective(weight, alpha, step=_step(fw)), {"cells_on_path": len(leaves)}
    ends = np.vstack([_dense(s_pts, cells.step), _dense(g_pts, cells.step)])
    end_floor = float(np.min(pointwise_margin(fw.model, ends)))
    route = grid_route(fw, s_in, g_in, weight, alpha, cells.step, end_floor)
    info: dict[str, Any] = {"grid_nodes_on_path": route.nodes}
    if weight == "bottleneck":
        info.update(widest_d_star=route.widest, bottleneck_floor=route.floor)
    return route.points, Objective(weight, alpha, route.floor, _step(fw)), info


def _step(fw: ForceWorkspace) -> float:
    """Sampling step (rad) of the refinement's costs: the fine grid's spacing, at most a
    finest cell side (a quarter of one by default)."""
    cells = planner_cells(fw)
    return float(min(np.min(cells.finest), np.min(cells.span) / (1 << GRID_LEVEL)))


def _dense(pts: np.ndarray, step: float) -> np.ndarray:
    """Points along the polyline(s) pts (rad) at most ``step`` apart (a single point too)."""
    if pts.shape[0] < 2:
        return pts
    return sample_segments(pts[:-1], pts[1:], step)[0]


def _finish(fw: ForceWorkspace, head: np.ndarray, core: np.ndarray, tail: np.ndarray,
            spacing: float) -> tuple[np.ndarray, tuple[str, ...], float, int] | None:
    """Waypoints of head + core + tail resampled to ``spacing``, with the check of every
    segment; None if a core segment is not certified or d* afresh is not positive.

    Returns (qs, segment checks, min d* (N), vertices before resampling).
    """
    cells = planner_cells(fw)
    parts = [resample(head, spacing), resample(core, spacing), resample(tail, spacing)]
    qs = np.vstack([parts[0], parts[1][1:], parts[2][1:]])
    n_seg = [p.shape[0] - 1 for p in parts]
    attach_seg = np.zeros(qs.shape[0] - 1, dtype=bool)
    attach_seg[:n_seg[0]] = True
    attach_seg[n_seg[0] + n_seg[1]:] = True
    ok = certify(fw, qs[:-1], qs[1:]) if qs.shape[0] > 1 else np.zeros(0, bool)
    checks = [CHECK_CELLS] * ok.size
    for i in np.nonzero(~ok)[0]:
        if not attach_seg[i]:
            return None
        if not np.all(pointwise_margin(fw.model, _dense(qs[i:i + 2], cells.step / 2)) > 0):
            return None
        checks[i] = CHECK_BOXES if certify_by_boxes(fw.model, qs[i], qs[i + 1]) else \
            CHECK_SAMPLED
    min_d = verify_path(fw.model, qs)
    if not min_d > 0:
        return None
    return qs, tuple(checks), min_d, head.shape[0] + core.shape[0] + tail.shape[0] - 2


def make_waypoints(model: RobotModel, qs: np.ndarray, y_offset: float = 0.0) -> list[Waypoint]:
    """Waypoints at configurations qs (k, n) (rad): body in ``world`` (m, left contact at
    height ``y_offset``), torques (N m), ratios, d* (N)."""
    qs = np.asarray(qs, dtype=float)
    res = margin.evaluate(model, qs)
    body = np.asarray(model.body_position(qs), dtype=float) + np.array([0.0, float(y_offset)])
    if hasattr(model, "contact_report"):
        rep = model.contact_report(qs, res.lam)
        tau = np.asarray(rep["torques"], dtype=float)
        ratio = np.asarray(rep["friction_ratio"], dtype=float)
    else:
        tau = np.zeros((qs.shape[0], 0))
        ratio = np.zeros((qs.shape[0], 0))
    return [
        Waypoint(tuple(q), (bx, by), tuple(t), tuple(r), d)
        for q, (bx, by), t, r, d in zip(qs.tolist(), body.tolist(), tau.tolist(),
                                         ratio.tolist(), res.d_star.tolist())
    ]
