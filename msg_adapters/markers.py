"""``~/markers``: visualization_msgs/MarkerArray <-> MarkerScene (all in ``world``).

Namespaces: ``cells`` (one CUBE_LIST per body-space category, id = category, colours of
:data:`fws_planner.viz.palette.CATEGORY_COLOURS`), ``path`` (LINE_STRIP of the body path),
``transfers`` (SPHERE_LIST of the transfer points), ``robot`` (LINE_STRIP C_L, J1, X2,
J3, C_R). A new FW's scene starts with a DELETEALL, so it replaces the old one.

Example
-------
>>> import numpy as np
>>> s = MarkerScene(cells={2: np.array([[0.1, 0.0]])}, cell_size=0.01,
...                 path=np.array([[0.1, 0.0], [0.12, 0.01]]))
>>> b = markers_from_msg(markers_to_msg(s))
>>> sorted(b.cells), b.path.tolist(), b.transfers.shape
([2], [[0.1, 0.0], [0.12, 0.01]], (0, 2))
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from fws_planner.planning.stance import WORLD
from fws_planner.viz import palette

EMPTY = np.zeros((0, 2))


@dataclass(frozen=True)
class MarkerScene:
    """What RViz shows: raster cells per category (centres, m), the body path, transfer
    points and the robot's polyline, all in ``world``."""

    cells: dict[int, np.ndarray] = field(default_factory=dict)
    cell_size: float = 0.005
    path: np.ndarray = field(default_factory=lambda: EMPTY)
    transfers: np.ndarray = field(default_factory=lambda: EMPTY)
    robot: np.ndarray = field(default_factory=lambda: EMPTY)


def _colour(hex_colour: str, alpha: float = 1.0) -> ColorRGBA:
    r, g, b, a = palette.rgba(hex_colour, alpha)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(xy: np.ndarray) -> list[Point]:
    return [Point(x=float(x), y=float(y), z=0.0) for x, y in np.asarray(xy).reshape(-1, 2)]


def _marker(header: Header, ns: str, mid: int, kind: int, scale: float, colour: ColorRGBA,
            xy: np.ndarray) -> Marker:
    m = Marker()
    m.header = header
    m.ns, m.id, m.type, m.action = ns, int(mid), kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale = Vector3(x=float(scale), y=float(scale), z=float(scale))
    m.color = colour
    m.points = _points(xy)
    return m


def markers_to_msg(scene: MarkerScene, header: Header | None = None,
                   clear: bool = True) -> MarkerArray:
    """The scene as markers; ``clear`` puts a DELETEALL first (a new FW), else the markers
    only replace those of the same namespace and id (a new plan over the same cells)."""
    header = header if header is not None else Header()
    header.frame_id = WORLD
    out = MarkerArray()
    if clear:
        wipe = Marker()
        wipe.header = header
        wipe.action = Marker.DELETEALL
        out.markers.append(wipe)
    for cat, xy in sorted(scene.cells.items()):
        out.markers.append(_marker(header, "cells", cat, Marker.CUBE_LIST, scene.cell_size,
                                   _colour(palette.CATEGORY_COLOURS[cat], 0.6), xy))
    if len(scene.path):
        out.markers.append(_marker(header, "path", 0, Marker.LINE_STRIP, 0.004,
                                   _colour(palette.BODY_PATH), scene.path))
    if len(scene.transfers):
        out.markers.append(_marker(header, "transfers", 0, Marker.SPHERE_LIST, 0.015,
                                   _colour(palette.TRANSFER), scene.transfers))
    if len(scene.robot):
        out.markers.append(_marker(header, "robot", 0, Marker.LINE_STRIP, 0.006,
                                   _colour(palette.ROBOT), scene.robot))
    return out


def markers_from_msg(msg: MarkerArray) -> MarkerScene:
    cells: dict[int, np.ndarray] = {}
    parts = {"path": EMPTY, "transfers": EMPTY, "robot": EMPTY}
    size = 0.005
    for m in msg.markers:
        if m.action != Marker.ADD:
            continue
        xy = np.array([[p.x, p.y] for p in m.points], dtype=float).reshape(-1, 2)
        if m.ns == "cells":
            cells[int(m.id)] = xy
            size = float(m.scale.x)
        elif m.ns in parts:
            parts[m.ns] = xy
    return MarkerScene(cells, size, parts["path"], parts["transfers"], parts["robot"])
