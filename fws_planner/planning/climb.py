"""Climb composition: a timed multi-stance plan from the robot's configuration to a body goal.

:func:`climb_path` is what the node's ``~/plan_climb`` serves. It runs
:func:`~fws_planner.planning.gait.climb_through_holds` from the robot's configuration in
the current stance (heights in ``world``), with a free third limb, through the holds it is
given (or footholds every ``climb.foothold_spacing`` above the contacts), to a stance in
which the body goal is feasible and connected (within the tolerance), and times it with a
:class:`~fws_planner.planning.chart_path.TimeLaw`.

Pure planning: plain values in (a model, a stance, joint coordinates, a body goal, options),
a :class:`~fws_planner.planning.chart_path.ChartPath` out; no ROS types.

Example (not run as a doctest: it builds several FWs)::

    from fws_planner.core.params import ClimberParams
    from fws_planner.planning.stance import Stance
    stance = Stance("limb1", "limb2", 0.0, 0.0)
    model = stance.model(ClimberParams.from_name("table1"))
    q = planner.resolve_body(build_force_workspace(model, depth=6), (0.20, 0.15))
    path, parts = climb_path(model, stance, q, (0.15, 0.30), 0.0, ClimbOptions())
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from fws_planner.core.angles import wrap_angle, wrapped_difference
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.obstacles import Obstacle
from fws_planner.exceptions import InputError, PlanningError
from fws_planner.planning import gait, planner
from fws_planner.planning.cache import FwCache
from fws_planner.planning.chart_path import ChartPath, Segment, TimeLaw, assemble
from fws_planner.planning.holds import Hold, HoldSet
from fws_planner.planning.stance import LIMBS, Stance, joint_angles
from fws_planner.planning.stance_search import SearchCosts
from fws_planner.planning.waypoint import Waypoint

#: Largest joint-space distance (rad) between the robot's configuration and the gait's
#: first waypoint below which no joining plan is needed.
JOIN_TOLERANCE = 1e-6


@dataclass(frozen=True)
class ClimbOptions:
    """How a climb is planned (the node's ``climb.*`` and planning parameters).

    Attributes
    ----------
    limbs : tuple of str
        The robot's limb names; the first one not in the current pair is the free limb.
    depth : int
        Tree depth of every stance's FW.
    spacing : float
        Largest joint-space step between waypoints (rad).
    weight : str
        Edge weight of the search, ``"distance"`` or ``"margin"``.
    alpha : float
        Exponent of the margin weight (-).
    left_elbow : str
        Branch of the left limb for the body goal, ``"down"`` or ``"up"``.
    foothold_spacing : float
        Distance between candidate foothold heights (m), when no holds are given.
    resolution : float
        Body-space raster of the transfer regions (m).
    min_margin : float
        min(d*)/W below which a transfer costs more (-, ``SearchCosts.low_margin``).
    max_rise : float
        Largest body rise of one climb (m); a goal higher above the body is refused.
    law : TimeLaw
        Speeds and transfer duration of the timed plan (m/s, rad/s, s).
    """

    limbs: tuple[str, ...] = LIMBS
    depth: int = 6
    spacing: float = planner.DEFAULT_SPACING
    weight: str = "margin"
    alpha: float = 5.0
    left_elbow: str = "down"
    foothold_spacing: float = 0.05
    resolution: float = 0.01
    min_margin: float = 0.5
    max_rise: float = 5.0
    law: TimeLaw = field(default_factory=TimeLaw)


def segment_of(stance: Stance, model: PlanarClimber, waypoints: Sequence[Waypoint]) -> Segment:
    """A chart segment of planner waypoints: q wrapped into the chart, joint angles added.

    Parameters
    ----------
    stance : Stance
        The stance the waypoints lie in (its chart and joint names label the segment).
    model : PlanarClimber
        The stance's model (joint angles come from it).
    waypoints : sequence of Waypoint
        The planner's waypoints; their q (rad) may lie outside [-π, π).

    Returns
    -------
    Segment
        The waypoints with q wrapped to [-π, π) and the joint angles (rad) of each.
    """
    qs = np.array([w.q for w in waypoints], dtype=float)
    wrapped = wrap_angle(qs)
    th = joint_angles(model, wrapped)
    samples = [replace(w, q=tuple(wrapped[i]), joint_angles=tuple(th[i]))
               for i, w in enumerate(waypoints)]
    return Segment(stance.chart, samples, stance.joint_names)


def _check_goal(stance: Stance, body0: np.ndarray, goal_y: float,
                options: ClimbOptions) -> tuple[float, str]:
    """The rise (m) to the goal and the free limb; InputError if the climb is not one."""
    climb = float(goal_y - body0[1])
    if climb <= 0:
        raise InputError(f"plan_climb goes up: the goal y = {goal_y:g} m is not above the body "
                         f"(y = {body0[1]:.4f} m); use ~/plan")
    if climb > options.max_rise:  # the gait would climb (and grow) for ever
        raise InputError(f"plan_climb goal y = {goal_y:g} m is {climb:.4g} m above the body; one "
                         f"request climbs at most climb.max_rise = {options.max_rise:g} m")
    others = [n for n in options.limbs if n not in (stance.left, stance.right)]
    if not others:
        raise InputError(f"a climb needs a third limb; limbs are {list(options.limbs)}")
    return climb, others[0]


def climb_path(model: PlanarClimber, stance: Stance, start_q: Sequence[float],
               goal: tuple[float, float], tolerance: float, options: ClimbOptions,
               cache: FwCache | None = None, holds: HoldSet | Sequence[Hold] | None = None,
               obstacles: Sequence[Obstacle] | None = None,
               ) -> tuple[ChartPath, list[tuple[Stance, PlanarClimber]]]:
    """The timed plan of a climb from ``start_q`` in ``stance`` to the body ``goal``.

    Parameters
    ----------
    model : PlanarClimber
        The current stance's model, with its load and the right limb's pose.
    stance : Stance
        The current stance (contact heights in ``world``, m).
    start_q : sequence of float
        The robot's joint coordinates (q1, q2) in the stance's chart (rad).
    goal : (float, float)
        The body goal (x, y) in ``world`` (m); it must lie above the body.
    tolerance : float
        Largest distance (m) of the plan's end from the goal (0: exactly there).
    options : ClimbOptions
        Planning and climb options, and the time law.
    cache : FwCache, optional
        Where the stances' FWs come from (a private cache if None).
    holds : HoldSet or sequence of Hold, optional
        The holds in ``world`` (wall, height m, friction coefficient) the climb may stand
        on; the current contacts are holds too (with the model's coefficients when no
        hold is at their place). None: footholds every ``options.foothold_spacing`` m
        above the current contacts, with the model's coefficients.
    obstacles : sequence of Obstacle, optional
        The world's obstacles in the walls' frame (world heights, m). Needed when there
        are any: the current stance's model keeps only those within its limbs' reach, in
        its own frame, and the climb's other stances are built from the world's.

    Returns
    -------
    path : ChartPath
        The timed plan through every stance of the climb.
    parts : list of (Stance, PlanarClimber)
        Each segment's stance (in ``world``, with its holds' coefficients) and model.

    Raises
    ------
    InputError
        The goal is not above the body, higher than ``options.max_rise`` above it, the
        robot has no free limb, or a hold is refused.
    PlanningError
        No climb exists through the holds (``no_connection``: the message says how high the
        body can get and what stops it), or a leg of it could not be planned.
    """
    if obstacles is None and model.params.obstacles:
        raise InputError("climb_path: give the world's obstacles (walls' frame) as "
                         "obstacles=...; the stance's model holds them in its own frame")
    robot = model.params if obstacles is None else replace(model.params,
                                                          obstacles=tuple(obstacles))
    start_q = np.asarray(start_q, dtype=float)
    body0 = stance.to_world(model.body_position(start_q))
    climb, free = _check_goal(stance, body0, goal[1], options)
    if holds is None:
        spec: HoldSet | gait.Footholds = gait.Footholds(options.foothold_spacing)
    else:
        spec = holds if isinstance(holds, HoldSet) else HoldSet(holds)
    g = gait.climb_through_holds(
        robot, climb, spec, replace(stance, pose=model.pose), depth=options.depth,
        spacing=options.spacing, cache=cache, start_q=start_q, weight=options.weight,
        alpha=options.alpha, resolution=options.resolution,
        costs=SearchCosts(min_margin=options.min_margin), limbs=(stance.left, stance.right, free),
        goal_body=goal, goal_elbow=options.left_elbow, goal_tolerance=float(tolerance))
    if not g.reached:
        raise PlanningError(f"no climb to y = {goal[1]:g} m: {g.reason}", "no_connection")
    kw = {"weight": options.weight, "alpha": options.alpha, "spacing": options.spacing}
    segments, parts = [], []
    for k, (seg, here) in enumerate(zip(g.segments, g.stances)):
        fw = g.fws[seg.stance]
        waypoints = list(seg.path.waypoints)
        if k == 0 and _angle_gap(waypoints[0].q, start_q) > JOIN_TOLERANCE:
            # the gait starts elsewhere: join the robot's configuration to it
            head = planner.plan(fw, start_q, waypoints[0].q, y_offset=here.y_left, **kw)
            waypoints = list(head.waypoints[:-1]) + waypoints
        segments.append(segment_of(here, fw.model, waypoints))
        parts.append((here, fw.model))
    return assemble(segments, options.law), parts


def _angle_gap(a: Sequence[float], b: Sequence[float]) -> float:
    """Largest wrapped difference (rad) between two configurations."""
    return float(np.max(np.abs(wrapped_difference(a, b))))
