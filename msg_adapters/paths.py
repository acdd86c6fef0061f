"""Plans as nav_msgs/Path, and nav_msgs/srv/GetPlan requests.

Joint-space plan (design note, section 7): one pose per point; ``header.frame_id`` is the
chart ``stance/<left>-<right>``, ``position.x``, ``.y`` the joint coordinates q1, q2 (rad),
orientation identity, ``header.stamp`` the absolute time at which the robot is planned to
be there: the plan's start (the node clock's) plus the time from the start. A transfer is
two consecutive poses in different charts.

Body path: the same points as body positions in ``world`` (m), for RViz.

Plan request: ``start`` and ``goal`` are :class:`Endpoint`: a frame (``world`` for a body
position in m, a chart for joint coordinates in rad) and (x, y). An empty start frame
means "from the current joint_states" (:data:`None`).

Frames (design note, section 7): ``world`` is REP-103, z up, and the climber lives in its
x-z plane. A body position, planar (x, y) as the library and :class:`Endpoint` speak it,
is the world point (x, 0, z = y): body paths carry it so, and so must a GetPlan start or
goal in ``world``; one farther than ``plane_tolerance`` (m) from the plane (|y|) is
refused. Chart coordinates are no positions: q1, q2 stay position.x, .y.

Example
-------
>>> from fws_planner.planning.chart_path import ChartPath
>>> from fws_planner.planning.waypoint import Waypoint
>>> p = ChartPath((Waypoint((0.1, 1.2), chart="stance/limb1-limb2", t=0.0),
...                Waypoint((0.2, 1.1), chart="stance/limb1-limb2", t=0.5)))
>>> back = chart_path_from_msg(chart_path_to_msg(p))
>>> [(pt.chart, pt.q, pt.t) for pt in back.points] == [(pt.chart, pt.q, pt.t) for pt in p.points]
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, Quaternion
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.chart_path import ChartPath
from fws_planner.planning.stance import WORLD, parse_chart
from fws_planner.planning.waypoint import Waypoint
from msg_adapters.stamps import seconds_between, time_after


def chart_path_to_msg(path: ChartPath, header: Header | None = None,
                      start: Time | float | None = None) -> Path:
    """The joint-space Path of ``path``; the Path's own frame is its first chart. Each
    pose's stamp is ``start`` (absolute, s; None: the header's stamp, 0 without a header)
    plus its time from the start."""
    msg = Path()
    msg.header = header if header is not None else Header()
    t0 = msg.header.stamp if start is None else start
    msg.header.frame_id = path.points[0].chart if path.points else ""
    for p in path.points:
        ps = PoseStamped()
        ps.header.frame_id = p.chart
        ps.header.stamp = time_after(t0, p.t)
        z = float(p.q[2]) if len(p.q) > 2 else 0.0
        ps.pose.position = Point(x=float(p.q[0]), y=float(p.q[1]), z=z)
        ps.pose.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
        msg.poses.append(ps)
    return msg


def chart_path_from_msg(msg: Path, start: Time | None = None) -> ChartPath:
    """Charts, q and times from the start (s) of a joint-space Path (other fields unknown:
    NaN); the start is ``start`` (absolute), or the first pose's stamp if None."""
    pts = []
    t0 = start if start is not None or not msg.poses else msg.poses[0].header.stamp
    for i, ps in enumerate(msg.poses):
        if parse_chart(ps.header.frame_id) is None:
            raise InputError(f"pose {i} in frame {ps.header.frame_id!r} is not a stance chart")
        pos = ps.pose.position
        pts.append(Waypoint((float(pos.x), float(pos.y)), chart=ps.header.frame_id,
                            t=seconds_between(ps.header.stamp, t0)))
    return ChartPath(tuple(pts))


def body_path_to_msg(path: ChartPath, header: Header | None = None,
                     start: Time | float | None = None) -> Path:
    """Body positions of ``path`` in ``world``, each pose stamped with the absolute time the
    body is planned to be there: ``start`` (s; None: the header's stamp, 0 without a
    header) plus its time from the start."""
    msg = Path()
    msg.header = header if header is not None else Header()
    t0 = msg.header.stamp if start is None else start
    msg.header.frame_id = WORLD
    for p in path.points:
        ps = PoseStamped()
        ps.header.frame_id = WORLD
        ps.header.stamp = time_after(t0, p.t)
        ps.pose.position = Point(x=float(p.body[0]), y=0.0, z=float(p.body[1]))
        msg.poses.append(ps)
    return msg


def body_path_from_msg(msg: Path, plane_tolerance: float = 0.005, start: Time | None = None,
                       ) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) planar body positions (m; world's x, z) and (N,) times (s) of a body Path in
    ``world``; InputError for a pose in another frame or off world's x-z plane."""
    for i, ps in enumerate(msg.poses):
        if ps.header.frame_id not in ("", WORLD):
            raise InputError(f"body path pose in frame {ps.header.frame_id!r}, not {WORLD!r}")
        y = float(ps.pose.position.y)
        if not abs(y) <= plane_tolerance:
            raise InputError(f"body path pose {i} at y={y:.4g} m is off the climbing plane, "
                             f"world's x-z plane (plane_tolerance {plane_tolerance:g} m)")
    xy = np.array([[ps.pose.position.x, ps.pose.position.z] for ps in msg.poses],
                  dtype=float).reshape(-1, 2)
    t0 = start if start is not None or not msg.poses else msg.poses[0].header.stamp
    t = np.array([seconds_between(ps.header.stamp, t0) for ps in msg.poses], dtype=float)
    return xy, t


# ----------------------------------------------------------------- GetPlan requests
@dataclass(frozen=True)
class Endpoint:
    """A start or goal: ``frame`` ``world`` (x, y = planar body position, m: world's x and
    z) or a chart (x, y = q1, q2, rad)."""

    frame: str
    x: float
    y: float

    @property
    def is_world(self) -> bool:
        return self.frame == WORLD

    @property
    def chart(self) -> tuple[str, str] | None:
        """(left, right) limbs if the frame is a chart, else None."""
        return parse_chart(self.frame)


@dataclass(frozen=True)
class PlanRequest:
    """A plan request: ``start`` None means the current joint state; ``tolerance`` in the
    goal's units (m for a body goal, rad for a joint goal)."""

    start: Endpoint | None
    goal: Endpoint
    tolerance: float = 0.0


def _endpoint(ps: PoseStamped, what: str, allow_empty: bool,
              plane_tolerance: float = 0.005) -> Endpoint | None:
    frame = ps.header.frame_id
    if frame == "" and allow_empty:
        return None
    pos = ps.pose.position
    values = (pos.x, pos.y, pos.z)
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} has a non-finite coordinate: {list(values)}")
    if frame != WORLD and parse_chart(frame) is None:
        raise InputError(f"{what} in unknown frame {frame!r}: use {WORLD!r} (body position) "
                         "or a stance chart 'stance/<left limb>-<right limb>' (joint coordinates)")
    if frame != WORLD:  # joint coordinates q1, q2
        return Endpoint(frame, float(pos.x), float(pos.y))
    if abs(pos.y) > plane_tolerance:
        raise InputError(f"{what} at y={pos.y:.4g} m is off the climbing plane, world's x-z "
                         f"plane (plane_tolerance {plane_tolerance:g} m): a body position in "
                         f"{WORLD!r} is (x, 0, z)")
    return Endpoint(frame, float(pos.x), float(pos.z))


def plan_request_from_msg(req: GetPlan.Request, plane_tolerance: float = 0.005) -> PlanRequest:
    """The plan request of a GetPlan request; InputError on a non-finite number, an
    unknown frame, an empty goal frame, a start or goal in ``world`` farther than
    ``plane_tolerance`` (m) from its x-z plane, or a negative tolerance."""
    goal = _endpoint(req.goal, "goal", allow_empty=False, plane_tolerance=plane_tolerance)
    start = _endpoint(req.start, "start", allow_empty=True, plane_tolerance=plane_tolerance)
    tol = float(req.tolerance)
    if not math.isfinite(tol) or tol < 0:
        raise InputError(f"tolerance {tol!r} must be a finite number >= 0")
    return PlanRequest(start, goal, tol)


def _pose(e: Endpoint | None) -> PoseStamped:
    ps = PoseStamped()
    if e is not None:
        ps.header.frame_id = e.frame
        if e.is_world:  # a body position: world (x, 0, z)
            ps.pose.position = Point(x=float(e.x), y=0.0, z=float(e.y))
        else:
            ps.pose.position = Point(x=float(e.x), y=float(e.y), z=0.0)
    return ps


def plan_request_to_msg(request: PlanRequest) -> GetPlan.Request:
    """A GetPlan request (start None becomes an empty start frame)."""
    req = GetPlan.Request()
    req.start = _pose(request.start)
    req.goal = _pose(request.goal)
    req.tolerance = float(request.tolerance)
    return req
