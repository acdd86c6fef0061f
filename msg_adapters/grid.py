"""``~/force_workspace`` and ``~/get_force_workspace``: nav_msgs/OccupancyGrid <-> OccupancyData.

The FW of the current stance rasterised in body space, in ``world``: 0 feasible, 100
constraint obstacle or out of reach, -1 mixed / unknown. Row-major from the origin cell
(lower-left), x fastest, as OccupancyGrid specifies.

Example
-------
>>> import numpy as np
>>> g = OccupancyData(0.01, (-0.3, 0.2), np.array([[0, 100], [-1, 0]], dtype=np.int8))
>>> b = occupancy_from_msg(occupancy_to_msg(g))
>>> b.origin, b.data.tolist(), round(b.resolution, 6)
((-0.3, 0.2), [[0, 100], [-1, 0]], 0.01)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import Point, Quaternion
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Header

from fws_planner.core.bodyspace import FREE, OBSTACLE, OUT_OF_REACH, UNRESOLVED, BodyMap
from fws_planner.exceptions import InputError
from fws_planner.planning.stance import WORLD

#: Occupancy value of each body-space category.
OCCUPANCY = {FREE: 0, OBSTACLE: 100, OUT_OF_REACH: 100, UNRESOLVED: -1}


@dataclass(frozen=True)
class OccupancyData:
    """A body-space raster: cell size ``resolution`` (m), lower-left corner ``origin`` (m,
    in ``world``), ``data`` (ny, nx) int8 of 0 / 100 / -1."""

    resolution: float
    origin: tuple[float, float]
    data: np.ndarray

    def value_at(self, x: float, y: float) -> int | None:
        """Occupancy of the cell holding body position (x, y), None outside the raster."""
        i = int(np.floor((y - self.origin[1]) / self.resolution))
        j = int(np.floor((x - self.origin[0]) / self.resolution))
        if 0 <= i < self.data.shape[0] and 0 <= j < self.data.shape[1]:
            return int(self.data[i, j])
        return None


def occupancy_from_body_map(bm: BodyMap) -> OccupancyData:
    """The occupancy raster of a body map (its x, y are already in ``world``)."""
    data = np.full(bm.category.shape, -1, dtype=np.int8)
    for cat, value in OCCUPANCY.items():
        data[bm.category == cat] = value
    r = bm.resolution
    return OccupancyData(float(r), (float(bm.x[0] - 0.5 * r), float(bm.y[0] - 0.5 * r)), data)


def occupancy_to_msg(grid: OccupancyData, header: Header | None = None) -> OccupancyGrid:
    """An OccupancyGrid in ``world``."""
    msg = OccupancyGrid()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = float(grid.resolution)
    msg.info.height, msg.info.width = (int(v) for v in grid.data.shape)
    msg.info.origin.position = Point(x=float(grid.origin[0]), y=float(grid.origin[1]), z=0.0)
    msg.info.origin.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
    msg.data = np.ascontiguousarray(grid.data, dtype=np.int8).ravel().tolist()
    return msg


def occupancy_from_msg(msg: OccupancyGrid) -> OccupancyData:
    """The raster of an OccupancyGrid (InputError if its size does not match its data)."""
    w, h = int(msg.info.width), int(msg.info.height)
    data = np.array(msg.data, dtype=np.int8)
    if data.size != w * h:
        raise InputError(f"occupancy grid {w} x {h} carries {data.size} values")
    o = msg.info.origin.position
    return OccupancyData(float(msg.info.resolution), (float(o.x), float(o.y)),
                         data.reshape(h, w))
