"""``~/holds``: sensor_msgs/PointCloud2 <-> :class:`~fws_planner.planning.holds.HoldSet`.

The holds of the walls as a point cloud in ``world`` (design note, section 7): fields
``x``, ``y``, ``z``, ``mu``, each one FLOAT32. ``world`` is REP-103, z up, and the
climber lives in its x-z plane, so a hold is the point (0 or L, 0, height) with its
Coulomb friction coefficient mu (-). Any point layout (offsets, point_step, row_step,
byte order, extra fields) is read; :func:`holds_to_cloud` writes x, y, z, mu packed, 16
bytes a point, one row.

Every refusal is one :class:`~fws_planner.exceptions.InputError` line: a foreign frame, a
missing or ill-typed field, data of the wrong size, more than
:data:`~fws_planner.planning.holds.MAX_HOLDS` points, a non-finite value, a point off
world's x-z plane, a point on neither wall, a negative coefficient, two holds at one place.

Example
-------
>>> from fws_planner.planning.holds import Hold
>>> hs = HoldSet([Hold("left", 0.25, 0.8), Hold("right", 0.5, 0.4)])
>>> msg = holds_to_cloud(hs, None, 0.304)
>>> msg.width, msg.point_step, [f.name for f in msg.fields]
(2, 16, ['x', 'y', 'z', 'mu'])
>>> [(h.wall, h.y, h.mu) for h in holds_from_cloud(msg, 0.304, 0.005, 0.005)]
[('left', 0.25, 0.8), ('right', 0.5, 0.4)]
"""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.holds import MAX_HOLDS, HoldSet, holds_from_points
from fws_planner.planning.stance import WORLD

#: The fields of a holds cloud, in the order :func:`holds_to_cloud` writes them.
FIELDS = ("x", "y", "z", "mu")
#: Names of PointField datatypes, for refusals.
DATATYPES = {PointField.INT8: "INT8", PointField.UINT8: "UINT8", PointField.INT16: "INT16",
             PointField.UINT16: "UINT16", PointField.INT32: "INT32",
             PointField.UINT32: "UINT32", PointField.FLOAT32: "FLOAT32",
             PointField.FLOAT64: "FLOAT64"}


def _columns(msg: PointCloud2) -> dict[str, np.ndarray]:
    """The x, y, z, mu columns (float64) of a cloud; InputError if a field is missing or
    not one FLOAT32, or the data does not hold the points."""
    n = int(msg.width) * int(msg.height)
    if n > MAX_HOLDS:
        raise InputError(f"holds cloud has {n} points ({msg.width} x {msg.height}), more than "
                         f"the limit of {MAX_HOLDS}")
    fields = {f.name: f for f in msg.fields}
    step = int(msg.point_step)
    for name in FIELDS:
        f = fields.get(name)
        if f is None:
            raise InputError(f"holds cloud has no field {name!r} (fields: "
                             f"{[g.name for g in msg.fields]}); it needs x, y, z, mu as FLOAT32")
        if f.datatype != PointField.FLOAT32 or f.count != 1:
            kind = DATATYPES.get(f.datatype, f"datatype {f.datatype}")
            raise InputError(f"holds cloud field {name!r} is {f.count} x {kind}; it must be one "
                             "FLOAT32")
        if f.offset + 4 > step:
            raise InputError(f"holds cloud field {name!r} at offset {f.offset} does not fit in a "
                             f"point of {step} bytes")
    rows, cols = int(msg.height), int(msg.width)
    row_step = int(msg.row_step)
    if n and (row_step < step * cols or len(msg.data) < row_step * rows):
        raise InputError(f"holds cloud of {cols} x {rows} points of {step} bytes (row_step "
                         f"{row_step}) carries {len(msg.data)} bytes")
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if n == 0:
        return {name: np.zeros(0) for name in FIELDS}
    points = np.stack([raw[r * row_step: r * row_step + step * cols].reshape(cols, step)
                       for r in range(rows)]).reshape(n, step)
    dtype = np.dtype(">f4" if msg.is_bigendian else "<f4")
    return {name: _decimal(points[:, fields[name].offset: fields[name].offset + 4].copy()
                           .view(dtype).reshape(n)) for name in FIELDS}


def _decimal(values: np.ndarray) -> np.ndarray:
    """FLOAT32 values as the shortest decimals that are the same FLOAT32 (0.8, not
    0.800000011920929): the numbers the sender wrote, as float64."""
    return np.array([float(str(np.float32(v))) if np.isfinite(v) else float(v)
                     for v in values], dtype=float)


def holds_from_cloud(msg: PointCloud2, L: float, wall_tolerance: float,
                     plane_tolerance: float) -> HoldSet:
    """The holds of a holds cloud.

    Parameters
    ----------
    msg : sensor_msgs.msg.PointCloud2
        Points (x, y, z) in ``world`` (m; an empty frame_id means ``world``) and their
        friction coefficients mu (-), all FLOAT32 (read as the shortest decimal of each).
    L : float
        Wall separation (m): the left wall is x = 0, the right one x = L.
    wall_tolerance : float
        Largest distance (m) of a hold from its wall.
    plane_tolerance : float
        Largest |y| (m) of a hold: its distance from world's x-z plane.

    Returns
    -------
    HoldSet
        The holds in the cloud's order, heights from z (m).

    Raises
    ------
    InputError
        One line naming the point, the value and why.
    """
    frame = msg.header.frame_id
    if frame not in ("", WORLD):
        raise InputError(f"holds cloud in frame {frame!r}; hold points must be in {WORLD!r}")
    c = _columns(msg)
    values = np.stack([c[name] for name in FIELDS], axis=-1)
    bad = np.nonzero(~np.isfinite(values).all(axis=1))[0]
    if bad.size:
        k = int(bad[0])
        raise InputError(f"hold {k} has a non-finite value: (x, y, z, mu) = "
                         f"{tuple(float(v) for v in values[k])}")
    off = np.nonzero(np.abs(c["y"]) > plane_tolerance)[0]
    if off.size:
        k = int(off[0])
        raise InputError(f"hold {k} at y={c['y'][k]:.4g} m is off the climbing plane, world's "
                         f"x-z plane (plane_tolerance {plane_tolerance:g} m)")
    return holds_from_points(np.stack([c["x"], c["z"]], axis=-1), c["mu"], float(L),
                             tolerance=float(wall_tolerance))


def holds_to_cloud(holds: HoldSet, header: Header | None, L: float) -> PointCloud2:
    """A holds cloud of ``holds`` in ``world``: one row of packed little-endian FLOAT32
    (x, y, z, mu), x = 0 or ``L`` (m), y = 0, z the hold's height (m)."""
    msg = PointCloud2()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.fields = [PointField(name=name, offset=4 * k, datatype=PointField.FLOAT32, count=1)
                  for k, name in enumerate(FIELDS)]
    pts = np.array([[0.0 if h.wall == "left" else float(L), 0.0, h.y, h.mu] for h in holds],
                   dtype="<f4").reshape(-1, 4)
    msg.height, msg.width = 1, len(pts)
    msg.is_bigendian, msg.is_dense = False, True
    msg.point_step, msg.row_step = 16, 16 * len(pts)
    msg.data = pts.tobytes()
    return msg
