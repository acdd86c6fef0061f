"""``~/markers``: visualization_msgs/MarkerArray <-> MarkerScene (all in ``world``).

Namespaces: ``cells`` (one CUBE_LIST per body-space category, id = category, colours of
:data:`fws_planner.viz.palette.CATEGORY_COLOURS`), ``path`` (LINE_STRIP of the body path;
with the sheet of each point, its vertices coloured by sheet, :data:`SHEET_COLOURS`),
``transfers`` (SPHERE_LIST of the transfer points), ``robot`` (LINE_STRIP C_L, J1, X2,
J3, C_R), ``holds`` (SPHERE_LIST of the holds, each coloured by its friction coefficient,
:func:`hold_colour`) and ``holds_used`` (larger, translucent spheres around the holds a
plan stands on), ``walls`` (LINE_LIST of the solid walls x = 0 and x = L over the heights
drawn) and ``obstacles`` (one closed LINE_STRIP per obstacle polygon, id its index, ``text``
its name), both in :data:`fws_planner.viz.palette.SOLID`. A new FW's scene starts with a
DELETEALL, so it replaces the old one.

Frames (design note, section 7): a :class:`MarkerScene` is planar, (x, y) as the library
speaks it; the markers put each point at world (x, 0, z = y), in the x-z plane where the
climber lives (REP-103, z up). Cells are flat tiles in that plane.

Example
-------
>>> import numpy as np
>>> s = MarkerScene(cells={2: np.array([[0.1, 0.0]])}, cell_size=0.01,
...                 path=np.array([[0.1, 0.0], [0.12, 0.01]]),
...                 path_sheets=("elbow_down", "elbow_up"))
>>> msg = markers_to_msg(s)
>>> p = msg.markers[-1].points[1]
>>> (p.x, p.y, p.z)
(0.12, 0.0, 0.01)
>>> b = markers_from_msg(msg)
>>> sorted(b.cells), b.path.tolist(), b.path_sheets, b.transfers.shape
([2], [[0.1, 0.0], [0.12, 0.01]], ('elbow_down', 'elbow_up'), (0, 2))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from fws_planner.planning.holds import HoldSet
from fws_planner.planning.stance import WORLD
from fws_planner.viz import palette
from msg_adapters.grid import SHEETS

EMPTY = np.zeros((0, 2))
#: Colour of a path's stretches on each sheet of the left limb (elbow down: the body
#: path's blue; elbow up: orange).
SHEET_COLOURS = {SHEETS[0]: palette.BODY_PATH, SHEETS[1]: palette.REFERENCE}
#: Sphere diameters (m) of the holds and of the rings around the holds a plan uses.
HOLD_SIZE, HOLD_USED_SIZE = 0.02, 0.04
#: Thickness (m) of the cell tiles across the plane, as a fraction of the cell size.
TILE = 0.1
#: Line widths (m) of the solid walls and of the obstacles' outlines.
WALL_WIDTH, OBSTACLE_WIDTH = 0.008, 0.004


@dataclass(frozen=True)
class MarkerScene:
    """What RViz shows, planar (x, y) = world (x, z), m.

    Attributes
    ----------
    cells : dict of int to ndarray
        Raster cell centres (N, 2) per body-space category.
    cell_size : float
        Raster cell size (m).
    path : ndarray
        The body path (N, 2).
    path_sheets : tuple of str
        The sheet (:data:`msg_adapters.grid.SHEETS`) of each path point, or () if not known.
    transfers : ndarray
        Transfer points (N, 2).
    robot : ndarray
        The robot's polyline C_L, J1, X2, J3, C_R (5, 2).
    holds : ndarray
        Hold positions (N, 2): (0 or L, height); :func:`hold_positions`.
    hold_mu : ndarray
        Friction coefficient of each hold (N,) (-); NaN when read back from markers.
    holds_used : ndarray
        Positions (M, 2) of the holds a plan stands on.
    walls : ndarray
        The solid walls as segments: pairs of end points (2K, 2) (m); empty when the walls
        are not solid.
    obstacles : tuple of (str, ndarray)
        Each obstacle's name and its polygon's vertices (N, 2) (m), in order.
    """

    cells: dict[int, np.ndarray] = field(default_factory=dict)
    cell_size: float = 0.005
    path: np.ndarray = field(default_factory=lambda: EMPTY)
    transfers: np.ndarray = field(default_factory=lambda: EMPTY)
    robot: np.ndarray = field(default_factory=lambda: EMPTY)
    path_sheets: tuple[str, ...] = ()
    holds: np.ndarray = field(default_factory=lambda: EMPTY)
    hold_mu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    holds_used: np.ndarray = field(default_factory=lambda: EMPTY)
    walls: np.ndarray = field(default_factory=lambda: EMPTY)
    obstacles: tuple[tuple[str, np.ndarray], ...] = ()

    def with_path_sheets(self, sheets: Sequence[str]) -> MarkerScene:
        """This scene with the sheet of each path point (one per point of ``path``)."""
        sheets = tuple(str(s) for s in sheets)
        if len(sheets) != len(self.path):
            raise ValueError(f"{len(sheets)} sheets for a path of {len(self.path)} points")
        unknown = sorted(set(sheets) - set(SHEETS))
        if unknown:
            raise ValueError(f"unknown sheet {unknown[0]!r}; sheets are {list(SHEETS)}")
        return replace(self, path_sheets=sheets)


def hold_positions(holds: HoldSet, wall_gap: float) -> np.ndarray:
    """Planar positions (N, 2) (m) of ``holds``: x = 0 on the left wall, ``wall_gap`` (L) on
    the right one, y the hold's height.

    >>> from fws_planner.planning.holds import Hold
    >>> hold_positions(HoldSet([Hold("left", 0.1, 0.8), Hold("right", 0.3, 0.5)]), 0.304).tolist()
    [[0.0, 0.1], [0.304, 0.3]]
    """
    xy = np.array([[0.0 if h.wall == "left" else float(wall_gap), h.y] for h in holds],
                  dtype=float)
    return xy.reshape(-1, 2)


def wall_segments(wall_gap: float, low: float, high: float) -> np.ndarray:
    """The solid walls x = 0 and x = ``wall_gap`` (L) from height ``low`` to ``high`` (m),
    as the pairs of end points (4, 2) of :attr:`MarkerScene.walls`.

    >>> wall_segments(0.304, -0.1, 0.5).tolist()
    [[0.0, -0.1], [0.0, 0.5], [0.304, -0.1], [0.304, 0.5]]
    """
    L = float(wall_gap)
    return np.array([[0.0, low], [0.0, high], [L, low], [L, high]], dtype=float)


def hold_colour(mu: float) -> tuple[float, float, float, float]:
    """(r, g, b, a) of a hold of coefficient ``mu``: :data:`palette.HOLD_FRICTION`
    interpolated over :data:`palette.HOLD_FRICTION_RANGE` (clipped at its ends).

    >>> hold_colour(0.0) == palette.rgba(palette.HOLD_FRICTION[0])
    True
    >>> hold_colour(5.0) == palette.rgba(palette.HOLD_FRICTION[-1])
    True
    """
    stops = np.array([palette.rgba(c)[:3] for c in palette.HOLD_FRICTION])
    at = np.linspace(*palette.HOLD_FRICTION_RANGE, len(stops))
    r, g, b = (float(np.interp(float(mu), at, stops[:, k])) for k in range(3))
    return (r, g, b, 1.0)


def _colour(hex_colour: str, alpha: float = 1.0) -> ColorRGBA:
    r, g, b, a = palette.rgba(hex_colour, alpha)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(xy: np.ndarray) -> list[Point]:
    """Planar (x, y) as world points (x, 0, y)."""
    return [Point(x=float(x), y=0.0, z=float(y)) for x, y in np.asarray(xy).reshape(-1, 2)]


def _marker(header: Header, ns: str, mid: int, kind: int, scale: float, colour: ColorRGBA,
            xy: np.ndarray, across: float | None = None) -> Marker:
    m = Marker()
    m.header = header
    m.ns, m.id, m.type, m.action = ns, int(mid), kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale = Vector3(x=float(scale), y=float(scale if across is None else across),
                      z=float(scale))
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
                                   _colour(palette.CATEGORY_COLOURS[cat], 0.6), xy,
                                   across=TILE * scene.cell_size))
    if len(scene.path):
        m = _marker(header, "path", 0, Marker.LINE_STRIP, 0.004, _colour(palette.BODY_PATH),
                    scene.path)
        if scene.path_sheets:
            m.colors = [_colour(SHEET_COLOURS[s]) for s in scene.path_sheets]
        out.markers.append(m)
    if len(scene.transfers):
        out.markers.append(_marker(header, "transfers", 0, Marker.SPHERE_LIST, 0.015,
                                   _colour(palette.TRANSFER), scene.transfers))
    if len(scene.robot):
        out.markers.append(_marker(header, "robot", 0, Marker.LINE_STRIP, 0.006,
                                   _colour(palette.ROBOT), scene.robot))
    if len(scene.holds):
        m = _marker(header, "holds", 0, Marker.SPHERE_LIST, HOLD_SIZE,
                    _colour(palette.FOOTHOLD), scene.holds)
        m.colors = [ColorRGBA(r=r, g=g, b=b, a=a)
                    for r, g, b, a in (hold_colour(mu) for mu in scene.hold_mu)]
        out.markers.append(m)
    if len(scene.holds_used):
        out.markers.append(_marker(header, "holds_used", 0, Marker.SPHERE_LIST, HOLD_USED_SIZE,
                                   _colour(palette.TRANSFER_STAR, 0.5), scene.holds_used))
    if len(scene.walls):
        out.markers.append(_marker(header, "walls", 0, Marker.LINE_LIST, WALL_WIDTH,
                                   _colour(palette.SOLID), scene.walls))
    for k, (name, xy) in enumerate(scene.obstacles):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        m = _marker(header, "obstacles", k, Marker.LINE_STRIP, OBSTACLE_WIDTH,
                    _colour(palette.SOLID), np.vstack([xy, xy[:1]]))  # the ring closed
        m.text = str(name)
        out.markers.append(m)
    return out


def _sheet_of_colour(c: ColorRGBA) -> str | None:
    rgb = (c.r, c.g, c.b)
    for sheet, hex_colour in SHEET_COLOURS.items():
        if np.allclose(rgb, palette.rgba(hex_colour)[:3], atol=1e-6):
            return sheet
    return None


def markers_from_msg(msg: MarkerArray) -> MarkerScene:
    """The scene of markers written by :func:`markers_to_msg` (planar (x, y) = world's
    (x, z); the holds' coefficients are colours only and come back NaN; the obstacles in
    the order of their ids)."""
    cells: dict[int, np.ndarray] = {}
    parts = {"path": EMPTY, "transfers": EMPTY, "robot": EMPTY, "holds": EMPTY,
             "holds_used": EMPTY, "walls": EMPTY}
    size = 0.005
    sheets: tuple[str, ...] = ()
    obstacles: dict[int, tuple[str, np.ndarray]] = {}
    for m in msg.markers:
        if m.action != Marker.ADD:
            continue
        xy = np.array([[p.x, p.z] for p in m.points], dtype=float).reshape(-1, 2)
        if m.ns == "obstacles":
            ring = xy[:-1] if len(xy) > 1 and np.array_equal(xy[0], xy[-1]) else xy
            obstacles[int(m.id)] = (str(m.text), ring)
        elif m.ns == "walls":
            parts["walls"] = xy
        elif m.ns == "cells":
            cells[int(m.id)] = xy
            size = float(m.scale.x)
        elif m.ns in parts:
            parts[m.ns] = xy
        if m.ns == "path" and len(m.colors) == len(m.points):
            found = tuple(_sheet_of_colour(c) for c in m.colors)
            sheets = tuple(s for s in found if s is not None) if None not in found else ()
    return MarkerScene(cells, size, parts["path"], parts["transfers"], parts["robot"],
                       path_sheets=sheets, holds=parts["holds"],
                       hold_mu=np.full(len(parts["holds"]), np.nan),
                       holds_used=parts["holds_used"], walls=parts["walls"],
                       obstacles=tuple(obstacles[k] for k in sorted(obstacles)))
