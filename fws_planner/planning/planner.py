"""Paths inside one force workspace (design note, section 5).

:func:`plan` joins a start and a goal configuration through the search graph of
:mod:`fws_planner.planning.graph` (feasible leaves, face neighbours, the +-pi seam included) with
Dijkstra, under one of two edge weights:

* ``distance``: body travel ||x1 - x2|| between the cell centres (m);
* ``margin``: ||x1 - x2|| * ((1/d1 + 1/d2) / 2) ** alpha, d = d*/W at the centres.

The chain of cell centres is then refined: greedy shortcuts (a straight joint-space
segment replaces a run of vertices when every point sampled along it, at a quarter of the
finest cell side, lies in a feasible leaf and the segment does not cost more under the
chosen weight than the run it replaces, so the margin path keeps away from obstacles),
then two passes of corner cutting (Chaikin) under the same two checks, then each segment
is subdivided so that consecutive waypoints are at most ``spacing`` apart in joint space
(rad). Subdividing keeps the polyline itself, so every waypoint and every straight
segment between waypoints lies in feasible cells. Finally the whole path is re-checked
afresh with :func:`verify_path` (d* of the margin route at the waypoints and at points
sampled on every segment).

Waypoints carry the body position in ``world`` (stance frame + (0, y_offset)), the three
joint torques (N m) and the tangential/normal ratio at each contact at the squeeze that
maximises the margin, and d* (N). Angles are unwrapped along the path: a path across the
+-pi seam comes out continuous (it may leave [-pi, pi); wrap it if a consumer needs to).

A start or goal lying in an unresolved (mixed) leaf but feasible itself is joined to a
nearby feasible leaf by a straight segment checked pointwise (d* > 0, reach, joint
ranges) at dense samples. Failures raise :class:`~fws_planner.exceptions.PlanningError`
with ``reason`` ``start_infeasible``, ``goal_infeasible`` or ``no_connection`` and a
message naming the constraints that bind at the refused configuration.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
>>> a = resolve_body(fw, (0.8, 0.55)); b = resolve_body(fw, (0.85, 0.0))
>>> path = plan(fw, a, b, weight="distance")
>>> path.min_d_star > 0, sorted(path.waypoints[0].to_dict())
(True, ['body', 'd_star', 'friction_ratio', 'q', 'torques'])
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np
import numpy.typing as npt

from fws_planner.core import margin
from fws_planner.core.angles import nearest_image, wrap_into
from fws_planner.core.files import json_safe
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning import graph as fwgraph
from fws_planner.planning.cells import PlannerCells, planner_cells
from fws_planner.planning.refine import (
    resample,
    sample_segments,
    shortcut,
    smooth,
    unwrap,
)
from fws_planner.planning.verify import pointwise_margin, verify_path
from fws_planner.planning.waypoint import Waypoint

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel
    from fws_planner.core.tree import ForceWorkspace

#: Default joint-space distance between consecutive waypoints (rad).
DEFAULT_SPACING = 0.05
#: Weights accepted by :func:`plan`.
WEIGHTS = ("distance", "margin")


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class PlannedPath:
    """A path in one FW.

    Attributes
    ----------
    waypoints: the waypoints, start first.
    length_body: body travel along the waypoints (m).
    min_d_star: smallest d* (N) at the waypoints and on the sampled segments between them.
    weight: ``distance`` or ``margin``.
    goal_q: the configuration reached (rad, unwrapped like the waypoints).
    goal_adjusted: True when the requested goal was replaced by the nearest feasible one.
    stats: counts and timing (graph size, cells on the path, vertices, seconds, ...).

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
    >>> p = plan(fw, resolve_body(fw, (0.8, 0.55)), resolve_body(fw, (0.85, 0.0)))
    >>> p.qs.shape[1], p.bodies.shape[1], sorted(p.to_dict())[:3]
    (2, 2, ['goal_adjusted', 'goal_q', 'length_body'])
    """

    waypoints: tuple[Waypoint, ...]
    length_body: float
    min_d_star: float
    weight: str
    goal_q: tuple[float, ...]
    goal_adjusted: bool
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def qs(self) -> np.ndarray:
        """Waypoint configurations as an (k, n) array (rad)."""
        return np.array([w.q for w in self.waypoints], dtype=float)

    @property
    def bodies(self) -> np.ndarray:
        """Waypoint body positions in ``world`` as a (k, 2) array (m)."""
        return np.array([w.body for w in self.waypoints], dtype=float)

    def __repr__(self) -> str:
        adjusted = ", goal_adjusted=True" if self.goal_adjusted else ""
        return (f"PlannedPath(weight={self.weight!r}, waypoints={len(self.waypoints)}, "
                f"length_body={self.length_body:.4g} m, min_d_star={self.min_d_star:.4g} N"
                f"{adjusted})")

    def to_dict(self) -> dict[str, Any]:
        return {
            "waypoints": [w.to_dict() for w in self.waypoints],
            "length_body": float(self.length_body),
            "min_d_star": json_safe(float(self.min_d_star)),
            "weight": self.weight,
            "goal_q": [float(v) for v in self.goal_q],
            "goal_adjusted": bool(self.goal_adjusted),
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
    """Which constraints bind at q (rad): ``kinematic``, ``joint_limit`` or ``row / row``."""
    q = np.asarray(q, dtype=float)
    if float(model.reach(q)) <= 0.0:
        return "kinematic"
    if not bool(model.joint_ok(q)):
        return "joint_limit"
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
           allowed: int | None = None) -> tuple[int, np.ndarray] | None:
    """A feasible leaf that q connects to, and the polyline from q into it.

    Returns (leaf, points) where points (rad) run from q to a point inside the leaf (just [q] if
    q lies in a feasible leaf), or None. ``allowed`` restricts to one graph component.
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
    for k in order:
        tgt = nearest_image(fw.model, target[k], q)
        pts, _, _ = sample_segments(q[None], tgt[None], cells.step / 2)
        outside = ~cells.feasible[cells.leaf(fw, pts)]
        if not outside.any() or np.all(pointwise_margin(fw.model, pts[outside]) > 0):
            return int(feas[k]), np.vstack([q[None], tgt[None]])
    return None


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


# --------------------------------------------------------------------------- search
def _cell_path(fw, g: nx.Graph, s: int, t: int, weight: str, alpha: float) -> list[int]:
    """Leaves from s to t minimising the weight: Dijkstra on a cached sparse matrix."""
    if s == t:
        return [s]
    from scipy.sparse.csgraph import dijkstra

    cells = planner_cells(fw)
    M = cells.matrix(g, weight, alpha)
    si, ti = np.searchsorted(cells.nodes, [s, t])
    _, pred = dijkstra(M, directed=False, indices=int(si), return_predecessors=True)
    if pred[ti] < 0:
        raise PlanningError(f"no feasible connection at this resolution (depth {fw.depth}) "
                            "between start and goal", "no_connection")
    out = [int(ti)]
    while out[-1] != si:
        out.append(int(pred[out[-1]]))
    return [int(cells.nodes[i]) for i in reversed(out)]


def cell_path_reference(fw: ForceWorkspace, s: int, t: int, weight: str = "distance",
                        alpha: float = 5.0) -> list[int]:
    """Reference route for :func:`_cell_path`: networkx's Dijkstra on the search graph with
    the weight computed edge by edge from the node margins."""
    g = fwgraph.search_graph(fw)
    scale = float(getattr(fw.model, "force_scale", 1.0))
    dn = fw.d_star / scale

    def w(u: int, v: int, e: dict[str, Any]) -> float:
        if weight == "distance":
            return e["distance"]
        return e["distance"] * (0.5 * (1.0 / dn[u] + 1.0 / dn[v])) ** alpha

    return [int(c) for c in nx.dijkstra_path(g, s, t, weight=w)]


def plan(fw: ForceWorkspace, start_q: npt.ArrayLike, goal_q: npt.ArrayLike,
         weight: str = "distance", alpha: float = 5.0,
         spacing: float = DEFAULT_SPACING, tolerance: float = 0.0,
         y_offset: float = 0.0) -> PlannedPath:
    """Plan a path from ``start_q`` to ``goal_q`` inside one force workspace.

    Dijkstra over the feasible cells, then refinement into a polyline (see the module
    docstring), re-checked afresh with :func:`~fws_planner.planning.verify.verify_path`.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW of the stance.
    start_q, goal_q : sequence of float
        Start and goal configurations (rad).
    weight : str
        ``"distance"`` (shortest body travel) or ``"margin"`` (steers clear of the limits).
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
        Waypoints from start to goal, body travel (m), min d* (N) and statistics.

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
    >>> path = plan(fw, resolve_body(fw, (0.8, 0.55)), resolve_body(fw, (0.85, 0.0)))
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
    alpha = float(alpha)
    model = fw.model
    start = _as_q(model, start_q, "start")
    goal = _as_q(model, goal_q, "goal")
    requested_goal = goal.copy()
    g = fwgraph.search_graph(fw)
    comp = fwgraph.components(fw)
    cells = planner_cells(fw)

    s_att = attach(fw, cells, start, comp)
    if s_att is None:
        raise _refusal(fw, start, "start")
    s_leaf, s_pts = s_att
    component = int(comp[s_leaf])
    g_att = attach(fw, cells, goal, comp, allowed=component)
    adjusted = False
    offset = 0.0
    if g_att is None:
        if attach(fw, cells, goal, comp) is None:
            err = _refusal(fw, goal, "goal")
        else:
            err = PlanningError(f"no feasible connection at this resolution (depth {fw.depth}) "
                                "between start and goal", "no_connection")
        if tolerance > 0:
            near = _nearest_goal(fw, cells, goal, comp, component, tolerance)
            if near is None:
                raise PlanningError(f"{err}; no feasible goal connected to the start within "
                                    f"{tolerance:g} m", err.reason)
            goal, offset = near
            adjusted = True
            g_att = attach(fw, cells, goal, comp, allowed=component)
        if g_att is None:
            raise err
    g_leaf, g_pts = g_att

    cell_path = _cell_path(fw, g, s_leaf, g_leaf, weight, alpha)
    centres = cells.centres[cell_path]
    # start (and its attach segment), cell centres, goal (attach segment reversed)
    raw = np.vstack([s_pts, centres, g_pts[::-1]])
    raw = unwrap(model, raw)
    n_head, n_tail = s_pts.shape[0] - 1, g_pts.shape[0] - 1
    core = raw[n_head:raw.shape[0] - n_tail]
    refined = smooth(fw, cells, shortcut(fw, cells, core, weight, alpha), weight, alpha)
    poly = np.vstack([raw[:n_head], refined, raw[raw.shape[0] - n_tail:]])
    qs = resample(poly, float(spacing))
    min_d = verify_path(model, qs)
    if not min_d > 0:  # a mislabelled cell (paper test): fall back to the cell centres
        qs = resample(raw, float(spacing))
        min_d = verify_path(model, qs)
        if not min_d > 0:
            raise PlanningError(
                f"the path through the feasible cells crosses d* = {min_d:.4g} N <= 0 (the FW "
                f"was built with the {fw.test!r} test, whose labels can be wrong)",
                "no_connection")
    waypoints = make_waypoints(model, qs, y_offset)
    bodies = np.array([w.body for w in waypoints])
    length = float(np.sum(np.linalg.norm(np.diff(bodies, axis=0), axis=-1)))
    stats = {
        "graph_nodes": int(cells.nodes.size),
        "graph_edges": len(g.graph["edge_u"]),
        "cells_on_path": len(cell_path),
        "vertices": int(poly.shape[0]),
        "waypoints": len(waypoints),
        "depth": fw.depth,
        "alpha": alpha,
        "spacing": float(spacing),
        "seconds": time.perf_counter() - t0,
    }
    if adjusted:
        stats["goal_requested"] = [float(v) for v in requested_goal]
        stats["goal_offset_body"] = offset
    return PlannedPath(tuple(waypoints), length, min_d, weight, tuple(float(v) for v in qs[-1]),
                       adjusted, stats)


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
