"""FW maps: nav_msgs/OccupancyGrid <-> OccupancyData.

``~/force_workspace``, ``~/force_workspace/<sheet>`` and ``~/get_force_workspace``: the FW of
the current stance rasterised in body space, one raster per sheet of the left limb
(:data:`SHEETS`): 0 feasible, 100 obstacle (force, joint range or geometric: a wall, an
obstacle polygon or the other limb in the way) or out of reach, -1 mixed / unknown (the
node's rasters: :func:`fws_planner.ros.worker.sheet_grids`). Row-major from the
origin cell (lower-left), x fastest, as OccupancyGrid specifies.

Frames (design note, section 7). :class:`OccupancyData` is planar: its ``origin`` and
cells are in the library's (x, y), which is world's (x, z) (REP-103, z up; the climber
lives in world's x-z plane). On the wire the grid stands upright in that plane: its
origin is (x, 0, z) and its orientation :data:`UPRIGHT` (+90 degrees about x) turns the
grid's own x, y axes into world's x and z, so RViz draws each cell where the body is.

Example
-------
>>> import numpy as np
>>> g = OccupancyData(0.01, (-0.3, 0.2), np.array([[0, 100], [-1, 0]], dtype=np.int8))
>>> msg = occupancy_to_msg(g)
>>> o = msg.info.origin.position
>>> (o.x, o.y, o.z)
(-0.3, 0.0, 0.2)
>>> b = occupancy_from_msg(msg)
>>> b.origin, b.data.tolist(), round(b.resolution, 6)
((-0.3, 0.2), [[0, 100], [-1, 0]], 0.01)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import Point, Quaternion
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Header

from fws_planner.core.bodyspace import (
    FREE,
    GEOMETRIC,
    JOINT_RANGE,
    OBSTACLE,
    OUT_OF_REACH,
    UNRESOLVED,
    BodyMap,
)
from fws_planner.exceptions import InputError
from fws_planner.planning.stance import WORLD

#: Occupancy value of each body-space category: every obstacle (force, joint range,
#: geometric) and out of reach occupied, feasible free, mixed unknown.
OCCUPANCY = {FREE: 0, OBSTACLE: 100, OUT_OF_REACH: 100, JOINT_RANGE: 100, GEOMETRIC: 100,
             UNRESOLVED: -1}
#: The sheets of the left limb (its knee clockwise of C_L -> body, or counter-clockwise),
#: by the names of their topics ``~/force_workspace/<sheet>``.
SHEETS = ("elbow_down", "elbow_up")
#: The sheet of each ``left_elbow`` value (the node's parameter, the library's ``elbow``).
SHEET_OF_ELBOW = {"down": "elbow_down", "up": "elbow_up"}
#: (x, y, z, w) of the grid's origin orientation: +90 degrees about world's x, so the
#: grid's x is world's x and its y is world's z (upright in the x-z plane).
UPRIGHT = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
#: How far an origin orientation may be from :data:`UPRIGHT` (quaternion components).
ORIENTATION_TOLERANCE = 1e-6


@dataclass(frozen=True)
class OccupancyData:
    """A body-space raster: cell size ``resolution`` (m), lower-left corner ``origin`` (m,
    planar (x, y) = world (x, z)), ``data`` (ny, nx) int8 of 0 / 100 / -1."""

    resolution: float
    origin: tuple[float, float]
    data: np.ndarray

    def value_at(self, x: float, y: float) -> int | None:
        """Occupancy of the cell holding body position (x, y) (m, planar), None outside."""
        i = int(np.floor((y - self.origin[1]) / self.resolution))
        j = int(np.floor((x - self.origin[0]) / self.resolution))
        if 0 <= i < self.data.shape[0] and 0 <= j < self.data.shape[1]:
            return int(self.data[i, j])
        return None


def occupancy_from_body_map(bm: BodyMap) -> OccupancyData:
    """The occupancy raster of a body map (its x, y are already planar world positions)."""
    data = np.full(bm.category.shape, -1, dtype=np.int8)
    for cat, value in OCCUPANCY.items():
        data[bm.category == cat] = value
    r = bm.resolution
    return OccupancyData(float(r), (float(bm.x[0] - 0.5 * r), float(bm.y[0] - 0.5 * r)), data)


def occupancy_to_msg(grid: OccupancyData, header: Header | None = None) -> OccupancyGrid:
    """An OccupancyGrid in ``world``, upright in its x-z plane (origin (x, 0, z),
    orientation :data:`UPRIGHT`)."""
    msg = OccupancyGrid()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = float(grid.resolution)
    msg.info.height, msg.info.width = (int(v) for v in grid.data.shape)
    msg.info.origin.position = Point(x=float(grid.origin[0]), y=0.0, z=float(grid.origin[1]))
    qx, qy, qz, qw = UPRIGHT
    msg.info.origin.orientation = Quaternion(x=qx, y=qy, z=qz, w=qw)
    msg.data = np.ascontiguousarray(grid.data, dtype=np.int8).ravel().tolist()
    return msg


def occupancy_from_msg(msg: OccupancyGrid, plane_tolerance: float = 0.005) -> OccupancyData:
    """The raster of an OccupancyGrid in ``world`` standing upright in its x-z plane.

    InputError if its size does not match its data, its frame is not ``world`` (an empty
    frame_id means ``world``), its origin orientation is not :data:`UPRIGHT` or its origin
    lies farther than ``plane_tolerance`` (m) from the plane (|y|)."""
    frame = msg.header.frame_id
    if frame not in ("", WORLD):
        raise InputError(f"occupancy grid in frame {frame!r}; it must be in {WORLD!r}")
    w, h = int(msg.info.width), int(msg.info.height)
    data = np.array(msg.data, dtype=np.int8)
    if data.size != w * h:
        raise InputError(f"occupancy grid {w} x {h} carries {data.size} values")
    o, r = msg.info.origin.position, msg.info.origin.orientation
    if data.size == 0:
        return OccupancyData(float(msg.info.resolution), (float(o.x), float(o.z)),
                             data.reshape(h, w))
    quat = (float(r.x), float(r.y), float(r.z), float(r.w))
    if max(abs(a - b) for a, b in zip(quat, UPRIGHT)) > ORIENTATION_TOLERANCE:
        raise InputError(f"occupancy grid origin orientation (x, y, z, w) = {quat} does not "
                         f"stand it upright in world's x-z plane (expected {UPRIGHT})")
    if not abs(float(o.y)) <= plane_tolerance:
        raise InputError(f"occupancy grid origin at y={float(o.y):.4g} m is off the climbing "
                         f"plane, world's x-z plane (plane_tolerance {plane_tolerance:g} m)")
    return OccupancyData(float(msg.info.resolution), (float(o.x), float(o.z)),
                         data.reshape(h, w))
