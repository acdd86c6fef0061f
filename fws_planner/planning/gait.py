"""Gaits of the three-limb climber: climbs through holds, searched on the stance graph.

The robot of the paper has three identical limbs (links a and b, a knee actuator each,
the body at their common joint 2). A :class:`Stance` names the limb on the left wall, the
limb on the right wall, the holds under them (heights in ``world`` and friction
coefficients) and the pose P of the right limb; the third limb is free. The stance's FW is
the two-limb FW with h = y_right - y_left and the holds' mu_left, mu_right, translated by
y_left (design note, section 6): one FW per (h, mu_left, mu_right, P), served by a
:class:`~fws_planner.planning.cache.FwCache`.

A climb (:func:`climb_through_holds`) is a path in the stance graph
(:mod:`~fws_planner.planning.stance_graph`): a step places the free limb on another hold
of either wall, transfers the weight at a body position feasible in both stances and
lifts the limb that was on that wall. The cheapest path (body travel, a cost per transfer
and a penalty on 1 / min(d*) at each transfer, :class:`~.stance_search.SearchCosts`) to a
stance from which the body reaches the requested height is searched with A*
(:func:`~.stance_search.find_route`); when none exists that is a proof (at this depth and
raster), and the plan returned is the best partial climb with ``reached`` False and the
reason. Then the continuous plan is made through the chosen sequence: the motion inside
each stance from where it was entered to its transfer point (:func:`~.planner.plan`), the
transfer points being the raster points of the regions with the largest min(d*) of the
two stances, re-evaluated pointwise.

Without a hold file the holds are the evenly spaced footholds of an ideal wall
(:class:`Footholds`: ``base + m * foothold_spacing`` on each wall from the start contacts,
the robot's coefficients), through the same search (:func:`plan_climb`).

Charts: every stance's waypoints are the angles (q1, q2) of *its* left limb in its own
frame (left contact at the origin). At a transfer the same body position is written in
both charts: if the left limb stays, q is unchanged; if a new limb is placed on the left
wall, its elbow branch is the transfer's (chosen for margin). The right limb's pose P is
kept when it stays; a right limb newly placed may take either pose (both are stances).

Example
-------
>>> from fws_planner import ClimberParams
>>> from fws_planner.planning.stance import Stance
>>> s = Stance("limb3", "limb2", 0.8, 0.4, pose=1)
>>> s.h, s.to_dict()["left"]
(-0.4, {'limb': 'limb3', 'y': 0.8})
>>> s.model(ClimberParams.from_name("table3")).key() == Stance("limb1", "limb3", 1.2, 0.8).model(
...     ClimberParams.from_name("table3")).key()    # translation invariance: one FW
True

(``plan_climb(ClimberParams.from_name("table3"), climb=2.0)`` plans the climb of Figure 15.)
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from fws_planner.core.progress import progress_bar
from fws_planner.core.robot import FEASIBLE
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning import stance_search as ss
from fws_planner.planning.cache import FwCache
from fws_planner.planning.cells import planner_cells
from fws_planner.planning.gait_results import (
    DEFAULT_FOOTHOLD_SPACING,
    Footholds,
    GaitPlan,
    Segment,
    Transfer,
)
from fws_planner.planning.graph import components
from fws_planner.planning.holds import (
    MAX_CLIMB,
    MAX_HOLDS,
    Hold,
    HoldSet,
    generated_count,
    generated_holds,
    start_holds,
)
from fws_planner.planning.planner import DEFAULT_SPACING, WEIGHTS, attach, plan
from fws_planner.planning.refine import MAX_WAYPOINTS, MIN_SPACING
from fws_planner.planning.stance import LIMBS, Stance
from fws_planner.planning.stance_graph import StanceGraph

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.params import ClimberParams

#: Default body-space raster for transfer regions (m).
DEFAULT_RESOLUTION = 0.02
#: Most transfers one climb may take (the smallest waypoint spacing, rad, and the most
#: waypoints of a whole climb are the planner's: MIN_SPACING, MAX_WAYPOINTS).
MAX_STEPS = 500


def left_elbow_up(model: PlanarClimber, q: np.ndarray) -> np.ndarray:
    """True where the left limb's knee is counter-clockwise of C_L -> body (elbow up), at
    configurations q (..., 2) (rad)."""
    q = np.asarray(q, dtype=float)
    J1 = np.stack([np.cos(q[..., 0]), np.sin(q[..., 0])], axis=-1)
    X = model.body_position(q)
    return X[..., 0] * J1[..., 1] - X[..., 1] * J1[..., 0] > 0


# --------------------------------------------------------------------------- climbing
def plan_climb(params: ClimberParams, climb: float, depth: int = 7,
               spacing: float = DEFAULT_SPACING,
               foothold_spacing: float = DEFAULT_FOOTHOLD_SPACING, cache: FwCache | None = None,
               start_body: npt.ArrayLike | None = None, weight: str = "distance",
               alpha: float = 5.0, pose: int = 1,
               resolution: float = DEFAULT_RESOLUTION, min_margin: float = 0.5,
               max_steps: int | None = None, progress: bool = False,
               limbs: tuple[str, str, str] = LIMBS) -> GaitPlan:
    """Plan a climb between two ideal walls (evenly spaced footholds, one coefficient per
    wall): :func:`climb_through_holds` with :class:`Footholds`.

    Parameters
    ----------
    params : ClimberParams
        The climber; its ``h`` is the right contact's height in the start stance (m; the
        left contact is the origin), its ``mu_left``, ``mu_right`` the walls'.
    climb : float
        Requested body rise (m, > 0).
    depth, spacing, cache, start_body, weight, alpha, pose, resolution, max_steps, progress,
    limbs
        As :func:`climb_through_holds`.
    foothold_spacing : float
        Distance between candidate foothold heights on a wall (m).
    min_margin : float
        min(d*)/W (-) below which a transfer costs more (``SearchCosts.low_margin``).

    Returns
    -------
    GaitPlan
        Stances, one path segment per stance, the transfers and the height climbed (m).

    Raises
    ------
    ParameterError
        If a numeric argument is out of range or a size limit would be exceeded.
    PlanningError
        If the start is infeasible (``start_infeasible``) or no climb exists
        (``no_connection``, the message says how high the body can get and why).

    Examples
    --------
    >>> from fws_planner import ClimberParams, plan_climb
    >>> g = plan_climb(ClimberParams.from_name("table3"), climb=0.3, depth=6)
    >>> g
    GaitPlan(stances=..., transfers=..., climbed=... m)
    >>> g.climbed >= 0.3
    True
    """
    g = climb_through_holds(params, climb, Footholds(foothold_spacing), depth=depth,
                            spacing=spacing, cache=cache, start_body=start_body, weight=weight,
                            alpha=alpha, pose=pose, resolution=resolution,
                            costs=ss.SearchCosts(min_margin=min_margin), max_steps=max_steps,
                            progress=progress, limbs=limbs)
    if not g.reached:
        raise PlanningError(f"no climb: {g.reason}", "no_connection")
    return g


def climb_through_holds(params: ClimberParams, climb: float,
                        holds: HoldSet | Footholds | None = None, start: Stance | None = None,
                        *, depth: int = 7, spacing: float = DEFAULT_SPACING,
                        cache: FwCache | None = None, start_body: npt.ArrayLike | None = None,
                        start_q: npt.ArrayLike | None = None, weight: str = "distance",
                        alpha: float = 5.0, pose: int = 1,
                        resolution: float = DEFAULT_RESOLUTION,
                        costs: ss.SearchCosts | None = None, max_steps: int | None = None,
                        progress: bool = False, limbs: tuple[str, ...] = LIMBS,
                        heuristic: bool = True, goal_body: npt.ArrayLike | None = None,
                        goal_elbow: str = "down", goal_tolerance: float = 0.0) -> GaitPlan:
    """The best climb of ``climb`` metres through ``holds``, or the best partial climb.

    Parameters
    ----------
    params : ClimberParams
        The climber (its h and coefficients are the holds' in every stance).
    climb : float
        Requested body rise (m, in (0, :data:`~.holds.MAX_CLIMB`]).
    holds : HoldSet or Footholds, optional
        The holds (``world`` heights, m); default ``Footholds()``.
    start : Stance, optional
        The start stance (``world`` heights; a contact on no hold becomes a hold with the
        stance's or the robot's coefficient). Default: the lowest hold of each wall
        (with Footholds: contacts at 0 and ``params.h``), limbs ``limbs[0]``, ``limbs[1]``,
        pose ``pose``.
    depth : int
        Tree depth of every stance's FW.
    spacing : float
        Waypoint spacing inside a stance (rad, >= :data:`MIN_SPACING`).
    cache : FwCache, optional
        FW cache (a private one if None).
    start_body : sequence of float, optional
        Start body position in ``world`` (m); default: the largest-margin cell.
    start_q : sequence of float, optional
        Start configuration in the start stance's chart (rad), instead of ``start_body``.
    weight, alpha
        Edge weight of the motions inside a stance and its exponent (:func:`~.planner.plan`).
    pose : int
        P of the right limb in the default start stance (1 elbow-down, 2 elbow-up).
    resolution : float
        Body-space raster of the transfer regions (m).
    costs : SearchCosts, optional
        Weights of the search's cost.
    max_steps : int, optional
        Most transfers (default and limit :data:`MAX_STEPS`).
    progress : bool
        Show a progress bar (stderr) over the stances planned.
    limbs : tuple of str
        Limb names: the default start stance's left and right limb, then the free one.
    heuristic : bool
        A* (True) or Dijkstra (False); both give the cheapest climb.
    goal_body : sequence of float, optional
        End with the body exactly here (m, ``world``; its height is the target, ``climb``
        only bounds the work) rather than anywhere at the requested height.
    goal_elbow : str
        Branch of the left limb at ``goal_body``, ``"down"`` or ``"up"``.
    goal_tolerance : float
        Largest distance (m) of the end from ``goal_body`` (0: exactly there).

    Returns
    -------
    GaitPlan
        With ``reached`` True the climb; else the climb to the highest reachable body
        height, and ``reason``.

    Raises
    ------
    ParameterError
        A numeric argument out of range, or a size limit (holds, stances, raster, steps,
        waypoints) that would be exceeded, checked before the work.
    InputError
        A bad start stance or start body position.
    PlanningError
        The start is infeasible, or a motion inside a stance cannot be planned.

    Examples
    --------
    >>> from fws_planner import ClimberParams
    >>> hs = HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.8), Hold("left", 0.8, 0.8),
    ...               Hold("right", 1.2, 0.8)])
    >>> g = climb_through_holds(ClimberParams.from_name("table3"), 0.5, hs, depth=6)
    >>> g.reached, [(s.hold_left, s.hold_right) for s in g.stances][:2]
    (True, [(0, 1), (2, 1)])
    """
    t0 = time.perf_counter()
    costs = costs if costs is not None else ss.SearchCosts()
    holds = holds if holds is not None else Footholds()
    max_steps = _check_arguments(params, climb, holds, spacing, resolution, costs, max_steps,
                                 weight)
    body_goal = _body_goal(goal_body, goal_elbow, goal_tolerance)
    cache = cache if cache is not None else FwCache(capacity=64)
    before = cache.stats
    start = start if start is not None else _default_start(params, holds, pose, limbs)
    free = [n for n in limbs if n not in (start.left, start.right)]
    if not free:
        raise InputError(f"a climb needs a third limb; limbs are {list(limbs)}")
    holds, sid0, q0 = _holds_from_start(params, holds, start, climb, depth, cache, start_q,
                                        start_body)
    graph = StanceGraph(params, holds, depth, cache, resolution)
    fw0 = graph.refine(sid0)
    target = body_goal.xy[1] if body_goal is not None else _body_y(fw0, start, q0) + climb
    if ss.steps_needed(graph, sid0, target) > max_steps:
        raise ParameterError("max_steps", max_steps, f"a climb of {climb:g} m needs at least "
                             f"{ss.steps_needed(graph, sid0, target):g} transfers")
    start_xy = _world_body(fw0, start, q0)
    node0 = (sid0, _component(fw0, q0))
    route = ss.find_route(graph, node0, start_xy, target, costs, heuristic, body_goal)
    reason = ""
    if route is None:  # none: the climb as high as the body can get, and why
        route = ss.highest_route(graph, node0, start_xy, costs)
        reason = _why(graph, route, target, body_goal)
    if len(route.edges) > max_steps:
        raise PlanningError(f"the climb needs {len(route.edges)} transfers, more than "
                            f"max_steps = {max_steps}", "no_connection")
    goal_q = _goal_q(graph, route.nodes[-1][0], body_goal) if route.goal is None else None
    parts = _assemble(graph, route, q0, goal_q, (start.left, start.right, free[0]),
                      {"weight": weight, "alpha": alpha, "spacing": spacing},
                      float(goal_tolerance), progress)
    stances, segments, transfers, fws, regions = parts
    end = segments[-1].path.waypoints[-1].body[1]
    y0 = segments[0].path.waypoints[0].body[1]
    after = cache.stats
    stats = {
        "steps": len(transfers),
        "target_height": target,
        "start_body": list(segments[0].path.waypoints[0].body),
        "length_body": float(sum(s.path.length_body for s in segments)),
        "min_d_star": float(min(s.path.min_d_star for s in segments)),
        "min_transfer_d_star": float(min((min(t.d_star_from, t.d_star_to) for t in transfers),
                                         default=math.nan)),
        "fw_builds": after.builds - before.builds,
        "fw_cache_hits": (after.hits + after.disk_hits) - (before.hits + before.disk_hits),
        "distinct_fws": len({id(f) for f in fws}),
        "depth": depth,
        "resolution": float(resolution),
        "holds": len(holds),
        "cost": route.cost,
        "stance_graph": graph.stats(),
        "seconds": time.perf_counter() - t0,
    }
    return GaitPlan(tuple(stances), tuple(segments), tuple(transfers), float(end - y0),
                    stats, tuple(fws), tuple(regions), not reason, reason, holds)


def _check_arguments(params, climb, holds, spacing, resolution, costs, max_steps,
                     weight) -> int:
    """Refuse, before any work, arguments out of range and sizes past their limits."""
    for key, val in (("climb", climb), ("resolution", resolution), ("spacing", spacing)):
        if isinstance(val, bool) or not isinstance(val, (int, float)) or \
                not math.isfinite(val) or val <= 0:
            raise ParameterError(key, val, "must be a positive number")
    if climb > MAX_CLIMB:
        raise ParameterError("climb", climb, f"is more than the limit of {MAX_CLIMB:g} m")
    if spacing < MIN_SPACING:
        raise ParameterError("spacing", spacing, f"is below the limit of {MIN_SPACING:g} rad "
                             "(too many waypoints)")
    if weight not in WEIGHTS:
        raise ParameterError("weight", weight, f"choose one of {', '.join(WEIGHTS)}")
    for key in ("step", "travel", "margin", "min_margin", "low_margin", "inflation"):
        val = getattr(costs, key)
        least = {"step": 1e-9, "inflation": 1.0}.get(key, 0.0)
        if not isinstance(val, (int, float)) or not math.isfinite(val) or val < least:
            raise ParameterError(f"costs.{key}", val, f"must be a finite number >= {least:g}")
    if max_steps is None:
        max_steps = MAX_STEPS
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or \
            not 1 <= max_steps <= MAX_STEPS:
        raise ParameterError("max_steps", max_steps, f"must be an integer in [1, {MAX_STEPS}]")
    if isinstance(holds, Footholds):
        s_ = holds.spacing
        if isinstance(s_, bool) or not isinstance(s_, (int, float)) or \
                not math.isfinite(s_) or s_ <= 0:
            raise ParameterError("foothold_spacing", s_, "must be a positive number")
        n = generated_count(climb, s_, params.a + params.b)
        if n > MAX_HOLDS:
            raise ParameterError("foothold_spacing", s_, f"a climb of {climb:g} m would "
                                 f"generate {n} holds, more than the limit of {MAX_HOLDS}")
    elif holds is not None and not isinstance(holds, HoldSet):
        raise InputError(f"holds must be a HoldSet or Footholds, got {type(holds).__name__}")
    return max_steps


def _holds_from_start(params, holds, start: Stance, climb: float, depth: int, cache,
                      start_q, start_body) -> tuple[HoldSet, tuple[int, int, int],
                                                    np.ndarray | None]:
    """The hold set with the start contacts in it, the start stance's id, and the start
    configuration (resolved here when the footholds are generated up to the target)."""
    mus = (start.mu_left if start.mu_left is not None else params.mu_left,
           start.mu_right if start.mu_right is not None else params.mu_right)
    if isinstance(holds, Footholds):  # generated from the start, up to the target
        fw0 = cache.get_or_build(start.model(params), depth)[0]
        q0 = _start_q(fw0, start, start_q, start_body)
        top = _body_y(fw0, start, q0) + float(climb) + params.a + params.b
        made = generated_holds(start.y_left, start.y_right, top, holds.spacing, *mus)
        return made, (0, int(made.indices("right")[0]), start.pose), q0
    given, (il, ir) = holds.with_holds([Hold("left", start.y_left, mus[0]),
                                        Hold("right", start.y_right, mus[1])])
    model = Stance(start.left, start.right, float(given.y[il]), float(given.y[ir]),
                   start.pose, float(given.mu[il]), float(given.mu[ir])).model(params)
    fw0 = cache.get_or_build(model, depth)[0]
    return given, (il, ir, start.pose), _start_q(fw0, start, start_q, start_body)


def _why(graph: StanceGraph, route: ss.Route, target: float,
         body_goal: ss.BodyGoal | None) -> str:
    """How high the body can get and what stops it (one line)."""
    top = graph.top(route.nodes[-1])
    if top >= target and body_goal is not None:
        return (f"highest reachable body height {top:.3g} m, but no stance reached holds "
                f"the body at ({body_goal.xy[0]:g}, {body_goal.xy[1]:g}) m with the left "
                f"elbow {('down', 'up')[body_goal.elbow]}")
    return (f"highest reachable body height {top:.3g} m (target {target:.3g} m): "
            f"{ss.explain(graph, route.nodes[-1], target)}")


def _default_start(params, holds, pose: int, limbs) -> Stance:
    if pose not in (1, 2):
        raise ParameterError("pose", pose, "must be 1 (elbow-down) or 2 (elbow-up)")
    if holds is None or isinstance(holds, Footholds):
        return Stance(limbs[0], limbs[1], 0.0, round(params.h, 9), pose)
    il, ir = start_holds(holds)
    return Stance(limbs[0], limbs[1], float(holds.y[il]), float(holds.y[ir]), pose,
                  float(holds.mu[il]), float(holds.mu[ir]), il, ir)


def _start_q(fw, start: Stance, start_q, start_body) -> np.ndarray:
    if start_q is not None:
        q = np.asarray(start_q, dtype=float).reshape(-1)
        if q.shape != (2,) or not np.all(np.isfinite(q)):
            raise InputError(f"start configuration {start_q!r} must be two finite numbers")
        return q
    return _start_configuration(fw, start_body, start.y_left)


def _body_y(fw, start: Stance, q: np.ndarray) -> float:
    return float(fw.model.body_position(q)[1]) + start.y_left


def _world_body(fw, start: Stance, q: np.ndarray) -> np.ndarray:
    return np.asarray(fw.model.body_position(q), dtype=float) + np.array([0.0, start.y_left])


def _component(fw, q: np.ndarray) -> int:
    comp = components(fw)
    if fw.label_at(q[None])[0] == FEASIBLE:
        return int(comp[fw.locate(q[None])[0]])
    got = attach(fw, planner_cells(fw), q, comp)
    if got is None:
        from fws_planner.planning.planner import blocking_constraints

        raise PlanningError(f"start is infeasible: {blocking_constraints(fw.model, q)} binds "
                            "there", "start_infeasible")
    return int(comp[got[0]])


def _body_goal(goal_body, elbow: str, tolerance: float) -> ss.BodyGoal | None:
    if goal_body is None:
        return None
    xy = np.asarray(goal_body, dtype=float).reshape(-1)
    if xy.shape != (2,) or not np.all(np.isfinite(xy)):
        raise InputError(f"goal body position {goal_body!r} must be two finite numbers (m)")
    if elbow not in ("down", "up"):
        raise InputError(f"left elbow {elbow!r} must be 'down' or 'up'")
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise ParameterError("tolerance", tolerance, "must be a finite number >= 0")
    return ss.BodyGoal((float(xy[0]), float(xy[1])), ("down", "up").index(elbow),
                       float(tolerance))


def _goal_q(graph: StanceGraph, sid, goal: ss.BodyGoal) -> np.ndarray:
    model = graph.model(sid)
    local = np.array([goal.xy[0], goal.xy[1] - graph.y_left(sid)])
    return np.asarray(model.ik_body(local, elbow=("down", "up")[goal.elbow]), dtype=float)


def _assemble(graph: StanceGraph, route: ss.Route, q0: np.ndarray, goal_q: np.ndarray | None,
              limbs: tuple[str, ...], kw: dict[str, Any], tolerance: float, progress: bool):
    """Stances with their limbs, one planned motion per stance (the last one to ``goal_q``
    if given, within ``tolerance`` m, else to the route's goal point), the transfers."""
    left, right, free = limbs
    stances, transfers, regions = [], [], []
    ends = []  # (q in, q out) per stance
    q_in = np.asarray(q0, dtype=float)
    for k, node in enumerate(route.nodes):
        il, ir, pose = node[0]
        stances.append(Stance(left, right, float(graph.holds.y[il]), float(graph.holds.y[ir]),
                              pose, float(graph.holds.mu[il]), float(graph.holds.mu[ir]),
                              il, ir))
        if k == len(route.edges):
            end = goal_q if goal_q is not None else graph.q_at(node[0], *route.goal)
            ends.append((q_in, end))
            break
        edge = route.edges[k]
        q_from = graph.q_at(node[0], edge.row, edge.col, edge.e_from)
        left_step = edge.target[0][0] != il
        q_to = graph.q_at(edge.target[0], edge.row, edge.col, edge.e_to) if left_step else q_from
        ends.append((q_in, q_from))
        placed = free
        if left_step:
            free, left = left, placed
        else:
            free, right = right, placed
        body = graph.body(edge.row, edge.col)
        transfers.append([k, k + 1, (float(body[0]), float(body[1])), q_from, q_to, placed,
                          free, graph.d_at(node[0], edge.row, edge.col, edge.e_from),
                          graph.d_at(edge.target[0], edge.row, edge.col, edge.e_to)])
        regions.append(graph.region(node, edge.target))
        q_in = q_to
    segments, fws = [], []
    bar = progress_bar(len(ends), enabled=progress, desc="climb", unit="stance", delay=1.0)
    waypoints = 0
    for k, ((qa, qb), stance, node) in enumerate(zip(ends, stances, route.nodes)):
        fw = graph.fws[node[0]]
        last = k == len(ends) - 1 and goal_q is not None
        path = plan(fw, qa, qb, y_offset=stance.y_left, tolerance=tolerance if last else 0.0,
                    **kw)
        waypoints += len(path.waypoints)
        if waypoints > MAX_WAYPOINTS:
            raise PlanningError(f"the climb's waypoints exceed the limit of {MAX_WAYPOINTS}; "
                                "use a larger spacing", "no_connection")
        segments.append(Segment(k, path))
        fws.append(fw)
        if k < len(transfers):  # the transfer leaves from where the motion ended
            transfers[k][3] = np.asarray(path.waypoints[-1].q, dtype=float)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    out = [Transfer(a, b, body, tuple(float(v) for v in qf), tuple(float(v) for v in qt), p,
                    lf, df, dt) for a, b, body, qf, qt, p, lf, df, dt in transfers]
    return stances, segments, out, fws, regions


def _start_configuration(fw, start_body, y_offset: float = 0.0) -> np.ndarray:
    from fws_planner.planning.planner import resolve_body

    if start_body is None:
        feas = np.nonzero(fw.label == FEASIBLE)[0]
        body = fw.model.body_position(fw.centres[feas])
        between = (body[:, 0] > 0) & (body[:, 0] < fw.model.params.L)
        feas = feas[between] if between.any() else feas
        if feas.size == 0:
            raise PlanningError("the start stance has no feasible configuration at this "
                                "resolution", "start_infeasible")
        return fw.centres[feas[np.nanargmax(fw.d_star[feas])]]
    errors = []
    for elbow in ("down", "up"):
        try:
            q = resolve_body(fw, start_body, elbow=elbow, y_offset=y_offset)
        except InputError as exc:
            errors.append(str(exc))
            continue
        if attach(fw, planner_cells(fw), q, components(fw)) is not None:
            return q
    if errors:
        raise InputError(f"start body position: {errors[0]}")
    from fws_planner.planning.planner import blocking_constraints

    q = resolve_body(fw, start_body, y_offset=y_offset)
    raise PlanningError(f"start is infeasible: {blocking_constraints(fw.model, q)} binds there",
                        "start_infeasible")
