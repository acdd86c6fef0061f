"""``~/obstacles``: visualization_msgs/MarkerArray <-> obstacles (named simple polygons).

The obstacles of the robot's world as markers in ``world`` (REP-103, z up; the climber
lives in world's x-z plane, y = 0): one marker per obstacle, of type LINE_STRIP, action
ADD, ``ns`` the obstacle's name, ``points`` the polygon's vertices (x, 0, z) in order (m),
the ring closed or not (a last point equal to the first is dropped). The marker's pose
places its points, as RViz does (the identity: they are in ``world``); its id, scale,
colour and lifetime are for the display only. A marker with action DELETEALL drops the
obstacles of the markers before it, so the usual ``[DELETEALL, obstacle, ...]`` is the
whole set; an empty array, or a DELETEALL alone, clears them. The array is always the
whole set of obstacles, never an update of the set held.

In the library (:class:`fws_planner.core.obstacles.Obstacle`) a polygon is planar in the
walls' frame, (x from the left wall, y up) = world's (x, z).

Every refusal is one :class:`~fws_planner.exceptions.InputError` line naming the marker
and why: a frame other than ``world``, a type other than LINE_STRIP, an action other than
ADD or DELETEALL, an empty ``ns`` or one given twice, a non-finite pose or point, a point
off world's x-z plane (|y| beyond ``plane_tolerance``), a polygon that crosses itself or
has no area, a coordinate beyond :data:`~fws_planner.core.obstacles.MAX_COORDINATE`, more
than :data:`~fws_planner.core.obstacles.MAX_VERTICES` vertices in all.

Example
-------
>>> from fws_planner.core.obstacles import Obstacle
>>> ledge = Obstacle("ledge", ((0.1, -0.07), (0.2, -0.07), (0.2, -0.01), (0.1, -0.01)))
>>> msg = obstacles_to_msg((ledge,))
>>> [(m.ns, m.type == Marker.LINE_STRIP, len(m.points)) for m in msg.markers[1:]]
[('ledge', True, 5)]
>>> p = msg.markers[1].points[2]
>>> (p.x, p.y, p.z)
(0.2, 0.0, -0.01)
>>> [(o.name, o.points) == (ledge.name, ledge.points) for o in obstacles_from_msg(msg)]
[True]
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from fws_planner.core.obstacles import MAX_VERTICES, Obstacle
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.stance import WORLD
from fws_planner.viz import palette

#: Line width (m) of the obstacles' outlines in RViz.
LINE_WIDTH = 0.004
#: Largest deviation of a marker orientation's norm from 1 (a quaternion must be a rotation).
QUATERNION_TOLERANCE = 1e-6
#: Names of Marker types and actions, for refusals.
TYPE_NAMES = {Marker.ARROW: "ARROW", Marker.CUBE: "CUBE", Marker.SPHERE: "SPHERE",
              Marker.CYLINDER: "CYLINDER", Marker.LINE_STRIP: "LINE_STRIP",
              Marker.LINE_LIST: "LINE_LIST", Marker.CUBE_LIST: "CUBE_LIST",
              Marker.SPHERE_LIST: "SPHERE_LIST", Marker.POINTS: "POINTS",
              Marker.TEXT_VIEW_FACING: "TEXT_VIEW_FACING",
              Marker.MESH_RESOURCE: "MESH_RESOURCE", Marker.TRIANGLE_LIST: "TRIANGLE_LIST"}
ACTION_NAMES = {Marker.ADD: "ADD", Marker.DELETE: "DELETE", Marker.DELETEALL: "DELETEALL"}


def obstacles_to_msg(obstacles: Sequence[Obstacle], header: Header | None = None
                     ) -> MarkerArray:
    """The obstacles as the markers of ``~/obstacles``: a DELETEALL, then one closed
    LINE_STRIP per obstacle (``ns`` its name, id its index, points (x, 0, z) in ``world``
    (m), drawn in :data:`fws_planner.viz.palette.SOLID`).

    Parameters
    ----------
    obstacles : sequence of Obstacle
        Polygons in the walls' frame, planar (x, y) = world's (x, z) (m).
    header : std_msgs.msg.Header, optional
        Stamp of every marker (its frame is set to ``world``).

    Returns
    -------
    visualization_msgs.msg.MarkerArray
        The whole set (an empty ``obstacles`` gives the DELETEALL alone: no obstacles).
    """
    header = header if header is not None else Header()
    header.frame_id = WORLD
    wipe = Marker()
    wipe.header, wipe.action = header, Marker.DELETEALL
    out = MarkerArray()
    out.markers.append(wipe)
    r, g, b, a = palette.rgba(palette.SOLID)
    for k, ob in enumerate(obstacles):
        m = Marker()
        m.header = header
        m.ns, m.id, m.type, m.action = ob.name, k, Marker.LINE_STRIP, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale = Vector3(x=LINE_WIDTH, y=LINE_WIDTH, z=LINE_WIDTH)
        m.color = ColorRGBA(r=r, g=g, b=b, a=a)
        ring = [*ob.points, ob.points[0]]
        m.points = [Point(x=float(x), y=0.0, z=float(z)) for x, z in ring]
        out.markers.append(m)
    return out


def _pose_matrix(m: Marker, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The rotation (3, 3) and translation (3,) (m) of marker ``k``'s pose; InputError if
    it is not finite or its orientation is not a unit quaternion."""
    p, o = m.pose.position, m.pose.orientation
    t = np.array([p.x, p.y, p.z], dtype=float)
    x, y, z, w = (float(v) for v in (o.x, o.y, o.z, o.w))
    if not (np.isfinite(t).all() and all(math.isfinite(v) for v in (x, y, z, w))):
        raise InputError(f"obstacles marker {k} ({m.ns!r}) has a non-finite pose")
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(n - 1.0) > QUATERNION_TOLERANCE:
        raise InputError(f"obstacles marker {k} ({m.ns!r}) orientation (x, y, z, w) = "
                         f"({x:g}, {y:g}, {z:g}, {w:g}) is not a unit quaternion")
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return R, t


def _check_marker(m: Marker, k: int) -> str:
    """The obstacle's name of an ADD marker ``k``; InputError for a foreign frame, a type
    other than LINE_STRIP or an empty ``ns``."""
    frame = m.header.frame_id
    if frame not in ("", WORLD):
        raise InputError(f"obstacles marker {k} ({m.ns!r}) in frame {frame!r}; obstacle "
                         f"markers must be in {WORLD!r}")
    if m.type != Marker.LINE_STRIP:
        kind = TYPE_NAMES.get(m.type, f"type {m.type}")
        raise InputError(f"obstacles marker {k} ({m.ns!r}) is a {kind}; an obstacle is a "
                         "LINE_STRIP of its polygon's vertices")
    name = str(m.ns).strip()
    if not name:
        raise InputError(f"obstacles marker {k} has an empty ns; ns is the obstacle's name")
    return name


def _vertices(m: Marker, k: int, name: str, plane_tolerance: float) -> np.ndarray:
    """Marker ``k``'s points in ``world`` (its pose applied) as planar (x, z) (N, 2) (m);
    InputError for a non-finite point or one off world's x-z plane."""
    raw = np.array([[p.x, p.y, p.z] for p in m.points], dtype=float).reshape(-1, 3)
    bad = np.nonzero(~np.isfinite(raw).all(axis=1))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"obstacle {name!r} point {i} has a non-finite coordinate: "
                         f"{tuple(float(v) for v in raw[i])}")
    R, t = _pose_matrix(m, k)
    pts = raw @ R.T + t
    off = np.nonzero(np.abs(pts[:, 1]) > plane_tolerance)[0]
    if off.size:
        i = int(off[0])
        raise InputError(f"obstacle {name!r} point {i} at y={pts[i, 1]:.4g} m is off the "
                         f"climbing plane, world's x-z plane (plane_tolerance "
                         f"{plane_tolerance:g} m)")
    return pts[:, [0, 2]]


def obstacles_from_msg(msg: MarkerArray, plane_tolerance: float = 0.005
                       ) -> tuple[Obstacle, ...]:
    """The obstacles of a ``~/obstacles`` message (see the module for the encoding).

    Parameters
    ----------
    msg : visualization_msgs.msg.MarkerArray
        DELETEALL markers and one LINE_STRIP (action ADD) per obstacle, in ``world`` (an
        empty frame_id means ``world``).
    plane_tolerance : float
        Largest |y| (m) of a vertex: its distance from world's x-z plane.

    Returns
    -------
    tuple of Obstacle
        The obstacles after the last DELETEALL, in the message's order, planar (x, y) =
        world's (x, z) (m); () for an empty array or a DELETEALL alone.

    Raises
    ------
    InputError
        One line naming the marker (or the obstacle) and why.
    """
    markers = list(msg.markers)
    adds = [m for m in markers if m.action == Marker.ADD]
    total = sum(len(m.points) for m in adds)
    if total > MAX_VERTICES + len(adds):  # each may repeat its first point at its end
        raise InputError(f"obstacles: {total} points in all, more than the limit of "
                         f"{MAX_VERTICES} vertices")
    out: list[Obstacle] = []
    where: dict[str, int] = {}
    vertices = 0
    for k, m in enumerate(markers):
        if m.action == Marker.DELETEALL:
            out, where, vertices = [], {}, 0
            continue
        if m.action != Marker.ADD:
            kind = ACTION_NAMES.get(m.action, f"action {m.action}")
            raise InputError(f"obstacles marker {k} ({m.ns!r}) has action {kind}; "
                             "~/obstacles carries the whole set: ADD markers, after a "
                             "DELETEALL or not")
        name = _check_marker(m, k)
        if name in where:
            raise InputError(f"obstacle name {name!r} given twice (markers {where[name]} and "
                             f"{k}); every obstacle needs a name of its own")
        xy = _vertices(m, k, name, plane_tolerance)
        try:
            ob = Obstacle(name, tuple((float(x), float(y)) for x, y in xy))
        except ParameterError as exc:
            raise InputError(f"obstacle {name!r} (marker {k}): {exc.reason}") from None
        vertices += len(ob.points)
        if vertices > MAX_VERTICES:
            raise InputError(f"obstacles: more than the limit of {MAX_VERTICES} vertices in "
                             f"all (reached at marker {k}, {name!r})")
        where[name] = k
        out.append(ob)
    return tuple(out)
