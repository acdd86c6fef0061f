"""Obstacles in the gap: named simple polygons, checked on entry and cut into triangles.

Obstacles live in the walls' frame (x across the gap from the left wall, y up, metres; the
heights of holds). A single-stance computation uses them in the stance's frame, shifted so
that the left contact is the origin (:func:`shifted`), and keeps only those its limbs can
reach (:func:`relevant`), so that stances far from every obstacle still share one FW.

Each polygon is checked with shapely (a simple ring, non-zero area, finite coordinates of
sensible size) and triangulated once (shapely's constrained Delaunay triangulation): the
cell test works with convex triangles, and every triangle edge is a chord that lies inside
the polygon (a link that must cross one collides).

Example
-------
>>> ob = Obstacle("ledge", ((0.3, 0.1), (0.5, 0.1), (0.5, 0.15), (0.3, 0.15)))
>>> ob.name, len(ob.triangles), round(ob.area, 6)
('ledge', 2, 0.01)
>>> shifted((ob,), 0.1)[0].points[0]
(0.3, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fws_planner.exceptions import ParameterError

#: Largest obstacles file read (bytes).
MAX_OBSTACLE_FILE_BYTES = 1 << 20
#: Most vertices accepted over all obstacles of one world.
MAX_VERTICES = 1000
#: Largest coordinate magnitude accepted (m): far beyond any climbing gap.
MAX_COORDINATE = 1e4
#: Smallest polygon area accepted (m^2): below it a polygon is degenerate.
MIN_AREA = 1e-10


def _triangulate(points: tuple[tuple[float, float], ...]) -> np.ndarray:
    """Triangles (T, 3, 2) (m) covering the simple polygon exactly (constrained Delaunay)."""
    import shapely

    poly = shapely.Polygon(points)
    tris = shapely.constrained_delaunay_triangles(poly)
    out = [np.asarray(t.exterior.coords, dtype=float)[:3] for t in tris.geoms]
    return np.array(out, dtype=float).reshape(-1, 3, 2)


def chords_of(tris: np.ndarray) -> np.ndarray:
    """Every edge of every triangle (C, 2, 2), each once: the polygon's edges and the
    diagonals of its triangulation, all inside the (closed) polygon."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]], axis=0)
    a, b = e[:, 0], e[:, 1]
    swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
    canon = np.where(swap[:, None, None], e[:, ::-1], e)
    _, first = np.unique(canon.reshape(-1, 4), axis=0, return_index=True)
    return canon[np.sort(first)]


@dataclass(frozen=True)
class Obstacle:
    """A named simple polygon (walls' or stance frame, m).

    Attributes
    ----------
    name: the obstacle's name, as reports give it.
    points: the polygon's vertices (x, y) (m), in order, not closed (first != last).

    Raises
    ------
    ParameterError
        If the name is empty, a coordinate is not a finite number of at most
        :data:`MAX_COORDINATE` m, the polygon has fewer than three vertices, crosses itself
        or has (almost) no area.

    Examples
    --------
    >>> Obstacle("bow", ((0, 0), (1, 1), (1, 0), (0, 1)))
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.ParameterError: parameter obstacles.bow=... refused: the polygon \
crosses itself (self-intersection near (0.5, 0.5))
    """

    name: str
    points: tuple[tuple[float, float], ...]
    triangles: np.ndarray = field(init=False, repr=False, compare=False)
    edges: np.ndarray = field(init=False, repr=False, compare=False)
    chords: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        key = f"obstacles.{self.name}"
        if not isinstance(self.name, str) or not self.name.strip():
            raise ParameterError("obstacles.name", self.name, "give every obstacle a name")
        pts = _vertices(key, self.points)
        object.__setattr__(self, "points", pts)
        import shapely
        from shapely.validation import explain_validity

        poly = shapely.Polygon(pts)
        centred = np.asarray(pts) - np.mean(pts, axis=0)
        if np.linalg.matrix_rank(centred, tol=1e-12 * max(1.0, float(np.abs(centred).max()))) < 2:
            raise ParameterError(key, pts, "degenerate polygon: its vertices lie on one line")
        if not poly.is_valid:
            raise ParameterError(key, pts, f"the polygon crosses itself "
                                           f"({_validity(explain_validity(poly))})")
        if poly.area < MIN_AREA:
            raise ParameterError(key, pts, f"degenerate polygon: area {poly.area:.3g} m^2")
        tris = _triangulate(pts)
        p = np.asarray(pts, dtype=float)
        object.__setattr__(self, "triangles", tris)
        object.__setattr__(self, "edges", np.stack([p, np.roll(p, -1, axis=0)], axis=1))
        object.__setattr__(self, "chords", chords_of(tris))

    def moved(self, dy: float) -> Obstacle:
        """The same polygon moved up by ``dy`` (m) (heights rounded to 1e-12 m, so that
        equal moves give equal obstacles); a move keeps it valid, so it is not checked
        or triangulated again."""
        new = object.__new__(Obstacle)
        pts = tuple((x, round(y + dy, 12)) for x, y in self.points)
        for name, value in (("name", self.name), ("points", pts)):
            object.__setattr__(new, name, value)
        for name in ("triangles", "edges", "chords"):
            arr = getattr(self, name).copy()
            arr[..., 1] = np.round(arr[..., 1] + dy, 12)
            object.__setattr__(new, name, arr)
        return new

    @property
    def area(self) -> float:
        """Area (m^2)."""
        t = self.triangles
        a = (t[:, 1] - t[:, 0])
        b = (t[:, 2] - t[:, 0])
        return float(np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum() / 2)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) (m)."""
        p = np.asarray(self.points)
        return (float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()),
                float(p[:, 1].max()))

    def to_dict(self) -> dict[str, Any]:
        """``{"name", "points": [[x, y], ...]}`` (m)."""
        return {"name": self.name, "points": [[x, y] for x, y in self.points]}


def _validity(text: str) -> str:
    """shapely's explanation ``Self-intersection[0.5 0.5]`` as ``self-intersection near
    (0.5, 0.5)``."""
    import re

    m = re.match(r"\s*([^\[]+)\[(\S+) (\S+)\]", text)
    if not m:
        return text
    what, x, y = m.group(1).strip(), float(m.group(2)), float(m.group(3))
    return f"{what[0].lower()}{what[1:]} near ({x:.6g}, {y:.6g})"


def _vertices(key: str, points: object) -> tuple[tuple[float, float], ...]:
    if isinstance(points, (str, bytes)) or not isinstance(points, Iterable):
        raise ParameterError(key, points, "points must be a list of [x, y] pairs (m)")
    out = []
    for p in points:
        if isinstance(p, (str, bytes)) or not isinstance(p, Iterable):
            raise ParameterError(key, p, "each point must be a pair [x, y] (m)")
        pair = list(p)
        if len(pair) != 2:
            raise ParameterError(key, p, "each point must be a pair [x, y] (m)")
        xy = []
        for v in pair:
            if isinstance(v, bool):
                raise ParameterError(key, p, "a coordinate is a boolean, not a number")
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ParameterError(key, p, "a coordinate is not a number") from None
            if not math.isfinite(x) or abs(x) > MAX_COORDINATE:
                raise ParameterError(key, p, f"coordinates must be finite and at most "
                                             f"{MAX_COORDINATE:g} m in magnitude")
            xy.append(x)
        out.append((xy[0], xy[1]))
    if len(out) > 1 and out[0] == out[-1]:
        out = out[:-1]  # a closed ring: drop the repeated vertex
    if len(out) < 3:
        raise ParameterError(key, points, "a polygon needs at least three vertices")
    return tuple(out)


def obstacles_from_list(items: object, source: str = "obstacles") -> tuple[Obstacle, ...]:
    """Obstacles from a list of ``{name: STR, points: [[x, y], ...]}`` mappings.

    Raises
    ------
    ParameterError
        If an entry is malformed, a name repeats, or there are more than
        :data:`MAX_VERTICES` vertices in all.

    Examples
    --------
    >>> obs = obstacles_from_list([{"name": "pipe", "points": [[0.4, 0], [0.6, 0], [0.5, 0.1]]}])
    >>> [o.name for o in obs]
    ['pipe']
    """
    if items is None:
        return ()
    if isinstance(items, Mapping) or isinstance(items, (str, bytes)) or not isinstance(
            items, Sequence):
        raise ParameterError("obstacles", _short(items),
                             f"in {source} give a list of {{name, points}} entries")
    out: list[Obstacle] = []
    total = 0
    for i, item in enumerate(items):
        if isinstance(item, Obstacle):
            ob = item
        else:
            if not isinstance(item, Mapping):
                raise ParameterError(f"obstacles[{i}]", _short(item),
                                     "each obstacle is a mapping {name, points}")
            extra = sorted(set(item) - {"name", "points"})
            if extra:
                raise ParameterError(f"obstacles[{i}]", extra,
                                     "unknown keys; an obstacle has name and points")
            if "name" not in item or "points" not in item:
                raise ParameterError(f"obstacles[{i}]", _short(item),
                                     "an obstacle needs a name and points")
            pts = item["points"]
            if isinstance(pts, Sequence) and not isinstance(pts, (str, bytes)):
                if total + len(pts) > MAX_VERTICES:
                    raise ParameterError("obstacles", f"{total + len(pts)}+ vertices",
                                         f"more than {MAX_VERTICES} vertices in all")
            ob = Obstacle(str(item["name"]) if item["name"] is not None else "", pts)
        total += len(ob.points)
        if total > MAX_VERTICES:
            raise ParameterError("obstacles", f"{total} vertices",
                                 f"more than {MAX_VERTICES} vertices in all")
        if any(o.name == ob.name for o in out):
            raise ParameterError(f"obstacles.{ob.name}", ob.name, "name given twice")
        out.append(ob)
    return tuple(out)


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def load_obstacles(path: str | Path) -> tuple[Obstacle, ...]:
    """Obstacles from a YAML (or JSON) file with the key ``obstacles:`` (walls' frame, m).

    Raises
    ------
    ParameterError
        If the file is missing, over :data:`MAX_OBSTACLE_FILE_BYTES`, not YAML, or any
        obstacle is refused (see :class:`Obstacle`).

    Examples
    --------
    >>> import tempfile
    >>> f = Path(tempfile.mkdtemp()) / "o.yaml"
    >>> _ = f.write_text("obstacles:\\n- name: beam\\n  points: [[0.2, 0.3], [0.6, 0.3], "
    ...                  "[0.6, 0.35], [0.2, 0.35]]\\n")
    >>> [o.name for o in load_obstacles(f)]
    ['beam']
    """
    from fws_planner.core.params import load_yaml_file

    data = load_yaml_file(path, "obstacles", max_bytes=MAX_OBSTACLE_FILE_BYTES)
    if not isinstance(data, Mapping) or "obstacles" not in data:
        raise ParameterError("obstacles", str(path),
                             "file must hold a mapping with the key 'obstacles:'")
    extra = sorted(set(data) - {"obstacles"})
    if extra:
        raise ParameterError("obstacles", str(path), f"unknown keys {extra}")
    return obstacles_from_list(data["obstacles"], source=str(path))


def shifted(obstacles: Sequence[Obstacle], dy: float) -> tuple[Obstacle, ...]:
    """The same obstacles moved down by ``dy`` (m): from the walls' frame to a stance frame
    whose left contact is at height ``dy``."""
    if dy == 0.0:
        return tuple(obstacles)
    return tuple(o.moved(-dy) for o in obstacles)


def relevant(obstacles: Sequence[Obstacle], contacts: Sequence[tuple[float, float]],
             reach: float) -> tuple[Obstacle, ...]:
    """The obstacles whose bounding box comes within ``reach`` (m) of some contact: no link of
    a limb of that length (plus its radius) standing there can touch the others."""
    out = []
    for o in obstacles:
        x0, y0, x1, y1 = o.bounds
        for cx, cy in contacts:
            dx = max(x0 - cx, 0.0, cx - x1)
            dy = max(y0 - cy, 0.0, cy - y1)
            if math.hypot(dx, dy) <= reach:
                out.append(o)
                break
    return tuple(out)


def covering(obstacles: Sequence[Obstacle], point: tuple[float, float],
             radius: float = 0.0) -> Obstacle | None:
    """The first obstacle that covers ``point`` (m): it lies inside or within ``radius``
    (m) of the polygon; None if none does."""
    got = covered_place(obstacles, [("point", point)], radius)
    return None if got is None else got[0]


def covered_place(obstacles: Sequence[Obstacle],
                  places: Sequence[tuple[str, tuple[float, float]]],
                  radius: float = 0.0) -> tuple[Obstacle, str, tuple[float, float], float] | None:
    """The first of the named ``places`` (m) an obstacle covers (the place lies inside it or
    within ``radius`` m of it): (obstacle, name, place, distance m), or None.

    Examples
    --------
    >>> ob = Obstacle("knob", ((0.0, 0.5), (0.1, 0.5), (0.0, 0.6)))
    >>> got = covered_place((ob,), [("a hold", (0.0, 0.2)), ("a foot", (0.0, 0.55))])
    >>> got[0].name, got[1], got[3]
    ('knob', 'a foot', 0.0)
    """
    import shapely

    polys = [shapely.Polygon(o.points) for o in obstacles]
    for what, (x, y) in places:
        p = shapely.Point(float(x), float(y))
        for o, poly in zip(obstacles, polys):
            d = float(poly.distance(p))
            if d <= radius:
                return o, what, (float(x), float(y)), d
    return None
