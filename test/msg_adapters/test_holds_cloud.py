"""``~/holds`` as sensor_msgs/PointCloud2 (issue 13, the adapter; no DDS: messages only).

Fields x, y, z, mu as FLOAT32 in ``world`` (REP-103: the walls x = 0 and x = L, heights in
z, y = 0 on the climber's plane); every way a cloud can be wrong is refused with one line.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.holds import MAX_HOLDS, Hold, HoldSet, load_holds
from msg_adapters.holds import holds_from_cloud, holds_to_cloud

L, WALL_TOL, PLANE_TOL = 0.304, 0.005, 0.005
EXAMPLE = Path(__file__).resolve().parents[2] / "config" / "holds_example.yaml"


def cloud(rows: list[tuple[float, float, float, float]], fields=("x", "y", "z", "mu"),
          datatype: int = PointField.FLOAT32, big_endian: bool = False, pad: int = 0,
          frame: str = "world") -> PointCloud2:
    """A cloud of ``rows`` (one value per field), written by hand: ``pad`` unused bytes
    after each point, any byte order."""
    size = {PointField.FLOAT32: 4, PointField.FLOAT64: 8, PointField.INT32: 4}[datatype]
    np_type = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8", PointField.INT32: "i4"}
    msg = PointCloud2()
    msg.header.frame_id = frame
    msg.fields = [PointField(name=n, offset=size * k, datatype=datatype, count=1)
                  for k, n in enumerate(fields)]
    step = size * len(fields) + pad
    dtype = np.dtype({"names": list(fields), "formats": [(">" if big_endian else "<")
                                                       + np_type[datatype]] * len(fields),
                      "offsets": [size * k for k in range(len(fields))], "itemsize": step})
    data = np.zeros(len(rows), dtype=dtype)
    for k, n in enumerate(fields):
        data[n] = [r[k] for r in rows]
    msg.height, msg.width = 1, len(rows)
    msg.point_step, msg.row_step = step, step * len(rows)
    msg.is_bigendian = big_endian
    msg.data = data.tobytes()
    return msg


def read(msg: PointCloud2) -> HoldSet:
    return holds_from_cloud(msg, L, WALL_TOL, PLANE_TOL)


def test_the_example_holds_round_trip():
    hs = load_holds(EXAMPLE)
    msg = holds_to_cloud(hs, Header(), L)
    assert msg.header.frame_id == "world" and msg.width == len(hs) and msg.height == 1
    assert [(f.name, f.datatype, f.count) for f in msg.fields] == [
        (n, PointField.FLOAT32, 1) for n in ("x", "y", "z", "mu")]
    pts = np.frombuffer(bytes(msg.data), dtype="<f4").reshape(-1, 4)
    assert set(pts[:, 0].tolist()) == {0.0, np.float32(L)} and not pts[:, 1].any()
    assert pts[:, 2] == pytest.approx([h.y for h in hs])  # heights along world z
    back = read(msg)
    assert [(h.wall, h.y, h.mu) for h in back] == [(h.wall, h.y, h.mu) for h in hs]


def test_any_layout_is_read():
    rows = [(0.001, -0.002, 0.35, 0.7), (L - 0.003, 0.004, 0.9, 0.45)]
    for big, pad in ((False, 0), (True, 0), (False, 12), (True, 4)):
        hs = read(cloud(rows, big_endian=big, pad=pad))
        assert [(h.wall, h.y, h.mu) for h in hs] == [("left", 0.35, 0.7), ("right", 0.9, 0.45)]
    # fields in another order, with an extra one, and two rows
    msg = cloud([(0.7, 1.0, 0.35, 0.0, 0.0), (0.45, 2.0, 0.9, 0.0, L)],
                fields=("mu", "intensity", "z", "y", "x"))
    msg.height, msg.width, msg.row_step = 2, 1, msg.point_step
    assert [(h.wall, h.y) for h in read(msg)] == [("left", 0.35), ("right", 0.9)]
    assert len(read(cloud([]))) == 0


def test_the_tolerances_are_the_arguments():
    msg = cloud([(0.008, 0.0, 0.3, 0.5), (L, 0.009, 0.6, 0.5)])
    with pytest.raises(InputError, match=r"hold 1 at y=0\.009 m .*plane_tolerance 0\.005 m"):
        read(msg)
    with pytest.raises(InputError, match=r"hold 0 at x = 0\.008 m is off both walls"):
        holds_from_cloud(msg, L, WALL_TOL, 0.01)
    assert len(holds_from_cloud(msg, L, 0.01, 0.01)) == 2


def many(n: int) -> list[tuple[float, float, float, float]]:
    return [(0.0, 0.0, 0.01 * k, 0.5) for k in range(n)]


@pytest.mark.parametrize("msg, match", [
    (cloud([(0.0, 0.0, 0.3, 0.5)], frame="map"),
     r"^holds cloud in frame 'map'; hold points must be in 'world'$"),
    (cloud([(0.0, 0.0, 0.3)], fields=("x", "y", "z")),
     r"^holds cloud has no field 'mu' \(fields: \['x', 'y', 'z'\]\); it needs x, y, z, mu"),
    (cloud([(0.0, 0.0, 0.3, 0.5)], datatype=PointField.FLOAT64),
     r"^holds cloud field 'x' is 1 x FLOAT64; it must be one FLOAT32$"),
    (cloud([(0, 0, 1, 1)], datatype=PointField.INT32), r"field 'x' is 1 x INT32"),
    (cloud(many(MAX_HOLDS + 1)),
     rf"^holds cloud has {MAX_HOLDS + 1} points \({MAX_HOLDS + 1} x 1\), more than the limit"),
    (cloud([(0.0, 0.0, math.nan, 0.5)]), r"^hold 0 has a non-finite value: \(x, y, z, mu\)"),
    (cloud([(0.0, 0.0, 0.3, 0.5), (L, 0.0, 0.3, math.inf)]), r"^hold 1 has a non-finite"),
    (cloud([(0.0, 0.0, 0.3, 0.5), (L, 0.2, 0.3, 0.5)]),
     r"^hold 1 at y=0\.2 m is off the climbing plane, world's x-z plane \(plane_tolerance"),
    (cloud([(0.15, 0.0, 0.3, 0.5)]), r"^hold 0 at x = 0\.15 m is off both walls \(x = 0 or"),
    (cloud([(0.0, 0.0, 0.3, -0.1)]), r"^hold 0: hold friction coefficient mu = -0\.1 is neg"),
    (cloud([(0.0, 0.0, 0.3, 0.5), (0.001, 0.0, 0.3, 0.8)]), r"holds 0 and 1 are both at"),
])
def test_bad_clouds_are_refused_with_one_line(msg, match):
    with pytest.raises(InputError, match=match) as exc:
        read(msg)
    assert "\n" not in str(exc.value)


def test_clouds_whose_data_do_not_hold_their_points_are_refused():
    msg = cloud([(0.0, 0.0, 0.3, 0.5), (L, 0.0, 0.4, 0.5)])
    msg.data = bytes(msg.data)[:-1]
    with pytest.raises(InputError, match=r"2 x 1 points of 16 bytes .* carries 31 bytes"):
        read(msg)
    msg = cloud([(0.0, 0.0, 0.3, 0.5)])
    msg.point_step = 12  # mu at offset 12 no longer fits
    with pytest.raises(InputError, match="field 'mu' at offset 12 does not fit"):
        read(msg)
    msg = cloud([(0.0, 0.0, 0.3, 0.5)])
    msg.fields[3].count = 2
    with pytest.raises(InputError, match="'mu' is 2 x FLOAT32"):
        read(msg)


def test_float32_values_come_back_as_the_decimals_sent():
    hs = HoldSet([Hold("left", 0.1, 0.8), Hold("right", 1.23, 0.35)])
    back = read(holds_to_cloud(hs, None, L))
    assert [(h.y, h.mu) for h in back] == [(0.1, 0.8), (1.23, 0.35)]
