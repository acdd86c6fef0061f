"""The climber's links in its world: solid walls, obstacles and the other limb.

The two limbs in contact are the chain C_L -> J1 -> X2 -> J3 -> C_R of straight links
(design note, section 4a), in the stance frame (C_L = (0, 0), C_R = (L, h), m):

* Solid walls (``solid_walls``): the walls are the half-planes x <= 0 and x >= L. Every knee
  and the body lie in the gap at least ``link_radius`` from each wall; since the gap is
  convex and the links straight, the whole chain then lies in it (the feet touch their
  walls only at the contacts).
* Obstacles: no link, grown by ``link_radius`` into a capsule, touches a polygon.
* ``limbs_share_plane``: the links of limb 1 (C_L J1, J1 X2) and of limb 2 (X2 J3, J3 C_R)
  do not touch, except the two that meet at the body X2; capsules keep 2 ``link_radius``
  apart.

:func:`binding` is the pointwise test (exact), :func:`box_label` the cell test over boxes
given by interval enclosures of J1, X2 and J3 (:mod:`fws_planner.core.geometry` for the
hull and crossing proofs): FEASIBLE only when every configuration of the box is clear,
INFEASIBLE only when none is (a joint box wholly in a wall or a triangle of an obstacle, a
link that always crosses a chord of an obstacle, two links that always cross), else MIXED.

Example
-------
>>> import numpy as np
>>> from fws_planner.core.params import ClimberParams
>>> p = ClimberParams.from_name("table2")
>>> pts = [np.array([[0.3, 0.4]]), np.array([[0.5, 0.0]]), np.array([[1.2, 0.1]])]
>>> int(binding(*pts, p)[0]) == BIND_WALL_RIGHT     # the right knee is in the wall
True
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core import geometry as geo
from fws_planner.core.robot import (
    BIND_LIMB_CONTACT,
    BIND_NONE,
    BIND_OBSTACLE,
    BIND_WALL_LEFT,
    BIND_WALL_RIGHT,
    FEASIBLE,
    INFEASIBLE,
    MIXED,
)

if TYPE_CHECKING:
    from fws_planner.core.interval import Interval
    from fws_planner.core.obstacles import Obstacle
    from fws_planner.core.params import ClimberParams

#: Pairs of links (indices into C_L J1, J1 X2, X2 J3, J3 C_R) of different limbs that are
#: not adjacent at the body: those that ``limbs_share_plane`` keeps apart.
LIMB_PAIRS = ((0, 2), (0, 3), (1, 3))


@dataclass(frozen=True)
class Scene:
    """Every obstacle of a world as one set of triangles and boundary edges (m), each row
    tagged with its obstacle's index k, and the pieces the cell test uses: one vectorised
    call covers them all."""

    triangles: np.ndarray    # (T, 3, 2)
    edges: np.ndarray        # (E, 2, 2)
    edge_owner: np.ndarray   # (E,)
    triangle_owner: np.ndarray  # (T,)
    bounds: np.ndarray       # (4,) xmin, ymin, xmax, ymax of all
    edge_boxes: np.ndarray   # (E, 4) bounding box of each edge
    triangle_boxes: np.ndarray  # (T, 4) bounding box of each triangle
    #: the obstacles grown by the link radius (from inside: every point is within the
    #: radius of an obstacle), as triangles and chords, for the collision proofs
    grown_triangles: np.ndarray
    grown_chords: np.ndarray
    hulls: np.ndarray | None  # (K, V, 2) each obstacle's convex hull, padded (None: all convex)
    #: convex pieces for the clearance proofs: a convex obstacle whole, the triangles of
    #: any other, vertices in order and padded by repeating the last one (P, V, 2)
    pieces: np.ndarray
    piece_owner: np.ndarray  # (P,)


def _grown(obstacles: tuple[Obstacle, ...], r: float) -> tuple[np.ndarray, np.ndarray]:
    """Triangles and chords of the obstacles grown by ``r`` (m), approximated from inside.

    shapely's buffer puts its vertices on the true offset curve and joins them by chords
    of the arcs, which lie inside the disk of radius r about the corner: every point of
    the buffer is within r of the obstacle, so a link that must meet the buffer comes within
    r of the obstacle (the radius is shrunk by a millionth against rounding)."""
    if r == 0.0:
        return (np.concatenate([o.triangles for o in obstacles]),
                np.concatenate([o.chords for o in obstacles]))
    import shapely

    from fws_planner.core.obstacles import chords_of

    tris, chords = [], []
    for o in obstacles:
        grown = shapely.Polygon(o.points).buffer(r * (1 - 1e-6), quad_segs=4)
        t = shapely.constrained_delaunay_triangles(grown)
        arr = np.array([np.asarray(g.exterior.coords)[:3] for g in t.geoms]).reshape(-1, 3, 2)
        tris.append(arr)
        chords.append(chords_of(arr))
    return np.concatenate(tris), np.concatenate(chords)


@functools.lru_cache(maxsize=64)
def scene(obstacles: tuple[Obstacle, ...], r: float = 0.0) -> Scene:
    """The :class:`Scene` of ``obstacles`` for links of radius ``r`` (m), built once."""
    tris = np.concatenate([o.triangles for o in obstacles])
    edges = np.concatenate([o.edges for o in obstacles])
    t_own = np.concatenate([np.full(o.triangles.shape[0], k) for k, o in enumerate(obstacles)])
    e_own = np.concatenate([np.full(o.edges.shape[0], k) for k, o in enumerate(obstacles)])
    pts = edges.reshape(-1, 2)
    bounds = np.concatenate([pts.min(axis=0), pts.max(axis=0)])
    grown_tris, grown_chords = _grown(obstacles, float(r))
    hulls, convex = _hulls(obstacles)
    pieces = [hulls[k:k + 1] if convex[k] else o.triangles for k, o in enumerate(obstacles)]
    owner = np.concatenate([np.full(len(pc), k) for k, pc in enumerate(pieces)])
    return Scene(tris, edges, e_own, t_own, bounds, geo.aabb(edges), geo.aabb(tris),
                 grown_tris, grown_chords, None if all(convex) else hulls,
                 _padded(pieces), owner)


def _padded(polys: list[np.ndarray]) -> np.ndarray:
    """Polygons (n_i, V_i, 2) as one array (sum n_i, max V_i, 2), each padded by repeating
    its last vertex (a zero edge, whose normal the separating-axis test skips)."""
    v = max(p.shape[1] for p in polys)
    return np.concatenate([np.concatenate([p, np.repeat(p[:, -1:], v - p.shape[1], axis=1)],
                                          axis=1) for p in polys])


def _hulls(obstacles: tuple[Obstacle, ...]) -> tuple[np.ndarray, list[bool]]:
    """Convex hulls (K, V, 2) of the obstacles (vertices in order, padded), and whether each
    obstacle is convex (its hull's area equals its own)."""
    import shapely

    polys = [shapely.Polygon(o.points) for o in obstacles]
    rings = [np.asarray(p.convex_hull.exterior.coords)[:-1][None] for p in polys]
    convex = [bool(p.convex_hull.area <= p.area * (1 + 1e-12)) for p in polys]
    return _padded(rings), convex


def binding(J1: np.ndarray, X2: np.ndarray, J3: np.ndarray, p: ClimberParams) -> np.ndarray:
    """The geometric limit violated at each configuration (int16, BIND_NONE where clear).

    Parameters
    ----------
    J1, X2, J3 : numpy.ndarray
        Knee 1, body and knee 3 (..., 2) (m, stance frame); NaN (out of reach) counts as
        clear here (the reach test refuses it).
    p : ClimberParams
        The robot and its world.

    Returns
    -------
    numpy.ndarray
        (...) codes, first violated of: left wall, right wall, obstacle k (the first k a
        link touches), limb contact.
    """
    shape = J1.shape[:-1]
    out = np.full(shape, BIND_NONE, dtype=np.int16)
    r = p.link_radius
    joints = np.stack([J1[..., 0], X2[..., 0], J3[..., 0]], axis=-1)
    if p.solid_walls:
        right = (joints > p.L - r).any(axis=-1)
        out = np.where(right, BIND_WALL_RIGHT, out)
        left = (joints < r).any(axis=-1)
        out = np.where(left, BIND_WALL_LEFT, out)
    links = _links(J1, X2, J3, p)
    if p.obstacles:
        flat = out.reshape(-1)
        idx = np.nonzero(flat == BIND_NONE)[0]
        sc = scene(p.obstacles)
        starts = np.concatenate([np.broadcast_to(s, J1.shape).reshape(-1, 2)[idx]
                                 for s, _ in links])
        ends = np.concatenate([np.broadcast_to(e, J1.shape).reshape(-1, 2)[idx]
                               for _, e in links])
        first = _first_touched(starts, ends, sc, r, len(p.obstacles))
        first = first.reshape(4, idx.size).min(axis=0)    # all four links at once
        hit = first < len(p.obstacles)
        flat[idx[hit]] = BIND_OBSTACLE - first[hit]
        out = flat.reshape(shape)
    if p.limbs_share_plane:
        touch = np.zeros(shape, dtype=bool)
        for i, j in LIMB_PAIRS:
            with np.errstate(invalid="ignore"):
                touch |= geo.segment_distance(*links[i], *links[j]) <= 2 * r
        out = np.where((out == BIND_NONE) & touch, BIND_LIMB_CONTACT, out)
    return out.astype(np.int16)


def _first_touched(s: np.ndarray, e: np.ndarray, sc: Scene, r: float,
                   none: int) -> np.ndarray:
    """Index of the first obstacle that segments [s, e] (N, 2) touch (distance <= r), or
    ``none``: (N,) int. A segment touches a polygon when its start lies in one of its
    triangles or it comes within r of one of its edges; only pairs whose bounding boxes
    come within r are measured."""
    out = np.full(s.shape[0], none, dtype=np.int64)
    with np.errstate(invalid="ignore"):
        seg = np.concatenate([np.minimum(s, e), np.maximum(s, e)], axis=-1)
        near = geo.boxes_near(seg, sc.bounds, r)
        n = np.nonzero(near)[0]
        if n.size == 0:
            return out
        i, j = np.nonzero(geo.boxes_near(seg[n][:, None], sc.edge_boxes[None], r))
        a, b, c, d = s[n[i]], e[n[i]], sc.edges[j, 0], sc.edges[j, 1]
        touch = geo.segments_meet(a, b, c, d) if r == 0.0 else geo.segment_distance(
            a, b, c, d) <= r
        np.minimum.at(out, n[i[touch]], sc.edge_owner[j[touch]])
        pt = np.concatenate([s[n], s[n]], axis=-1)
        i, j = np.nonzero(geo.boxes_near(pt[:, None], sc.triangle_boxes[None], 0.0))
        inside = geo.point_in_triangle(s[n[i]], sc.triangles[j])
        np.minimum.at(out, n[i[inside]], sc.triangle_owner[j[inside]])
    return out


def _links(J1, X2, J3, p: ClimberParams) -> list[tuple[np.ndarray, np.ndarray]]:
    CL = np.zeros_like(J1)
    CR = np.broadcast_to(np.array([p.L, p.h]), J1.shape)
    return [(CL, J1), (J1, X2), (X2, J3), (J3, CR)]


def box_label(J1: tuple[Interval, Interval], X2: tuple[Interval, Interval],
              J3: tuple[Interval, Interval], p: ClimberParams) -> np.ndarray:
    """Label of the geometric test over boxes, from enclosures of J1, X2, J3 ((x, y)
    Intervals of shape (M,), m): FEASIBLE, INFEASIBLE or MIXED (int8, (M,))."""
    M = np.broadcast_to(J1[0].lo, np.shape(J1[0].lo)).shape[0]
    label = np.full(M, FEASIBLE, dtype=np.int8)
    bad = np.zeros(M, dtype=bool)
    r = p.link_radius
    undefined = np.zeros(M, dtype=bool)
    for v in (*J1, *X2, *J3):
        undefined |= ~(np.isfinite(v.lo) & np.isfinite(v.hi))
    if p.solid_walls:
        for x in (J1[0], X2[0], J3[0]):
            inside = (x.lo >= r + geo.EPS) & (x.hi <= p.L - r - geo.EPS)
            bad |= (x.hi < r - geo.EPS) | (x.lo > p.L - r + geo.EPS)
            label[~inside] = MIXED
    if p.obstacles or p.limbs_share_plane:
        corners = _corner_sets(J1, X2, J3, p, M)
        links = [(corners[0], corners[1]), (corners[1], corners[2]),
                 (corners[2], corners[3]), (corners[3], corners[4])]
        live = np.nonzero(~bad & ~undefined)[0]
        if p.obstacles and live.size:
            sc = scene(p.obstacles, r)
            # only boxes whose whole chain comes near an obstacle: the others are clear
            chain = np.concatenate([c[live] for c in corners], axis=1)
            close = live[geo.boxes_near(geo.aabb(chain), sc.bounds, r)]
            # the four links of every such box in one call: ends as corner sets of four
            # (a fixed contact's point repeated)
            n = close.size
            a = np.concatenate([np.broadcast_to(A[close], (n, 4, 2)) for A, _ in links])
            b = np.concatenate([np.broadcast_to(B[close], (n, 4, 2)) for _, B in links])
            # clearance is worth proving only where the walls have not left the box mixed
            prove = np.tile(label[close] == FEASIBLE, 4)
            clear = np.zeros(4 * n, dtype=bool)
            clear[prove] = geo.hulls_clear_of_pieces(a[prove], b[prove], sc.pieces, r,
                                                        sc.hulls, sc.piece_owner)
            touch = np.zeros(4 * n, dtype=bool)
            near = np.nonzero(~clear)[0]
            if near.size:
                touch[near] = geo.always_crosses_chords(a[near], b[near], sc.grown_chords)
                knee = near[(near < 3 * n) & ~touch[near]]   # link ends J1, X2, J3
                touch[knee] |= _inside_some_triangle(b[knee], sc.grown_triangles)
            free = clear.reshape(4, n).all(axis=0)
            hit = touch.reshape(4, n).any(axis=0)
            label[close[~free]] = MIXED
            bad[close[hit]] = True
            live = np.setdiff1d(live, close[hit], assume_unique=True)
        if p.limbs_share_plane and live.size:
            free = np.ones(live.size, dtype=bool)
            hit = np.zeros(live.size, dtype=bool)
            for i, j in LIMB_PAIRS:
                (a, b), (c, d) = links[i], links[j]
                free &= geo.hulls_clear(a[live], b[live], c[live], d[live], 2 * r)
                hit |= geo.always_cross(a[live], b[live], c[live], d[live])
                if r > 0.0:  # an end of one link always within 2 r of an end of the other
                    for e in (a, b):
                        for f in (c, d):
                            hit |= geo.farthest_corner_distance(e[live], f[live]) <= 2 * r
            label[live[~free]] = MIXED
            bad[live[hit]] = True
    label[undefined & ~bad] = MIXED
    return np.where(bad, INFEASIBLE, label).astype(np.int8)


def _corner_sets(J1, X2, J3, p: ClimberParams, M: int) -> list[np.ndarray]:
    """Corner sets of C_L (M, 1, 2), J1, X2, J3 (M, 4, 2) and C_R (M, 1, 2) (m)."""
    def corners(v: tuple[Interval, Interval]) -> np.ndarray:
        x, y = v
        return geo.box_corners(np.broadcast_to(x.lo, (M,)), np.broadcast_to(x.hi, (M,)),
                               np.broadcast_to(y.lo, (M,)), np.broadcast_to(y.hi, (M,)))

    CL = np.zeros((M, 1, 2))
    CR = np.broadcast_to(np.array([p.L, p.h]), (M, 1, 2))
    return [CL, corners(J1), corners(X2), corners(J3), CR]


def _inside_some_triangle(corners: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Whether a joint box (corners (M, 4, 2)) lies wholly in one triangle (convex: its
    four corners do): (M,) bool."""
    hit = np.zeros(corners.shape[0], dtype=bool)
    i, j = np.nonzero(geo.boxes_near(geo.aabb(corners)[:, None, :], geo.aabb(tris)[None, :, :],
                                     0.0))
    if i.size:
        inside = geo.point_in_triangle(corners[i], tris[j][:, None])   # (pairs, 4)
        hit[i[inside.all(axis=1)]] = True
    return hit


def binding_reference(J1: np.ndarray, X2: np.ndarray, J3: np.ndarray,
                      p: ClimberParams) -> int:
    """The slow, independent route of :func:`binding` for one configuration (points (2,),
    m): shapely's distances between the links and the polygons, in plain Python. The node
    re-checks every plan it sends with it.

    Examples
    --------
    >>> from fws_planner.core.params import ClimberParams
    >>> p = ClimberParams.from_name("table2")
    >>> binding_reference(np.array([0.3, 0.4]), np.array([0.5, 0.0]), np.array([1.2, 0.1]), p)
    -5
    """
    import shapely

    chain = [(0.0, 0.0), tuple(map(float, J1)), tuple(map(float, X2)), tuple(map(float, J3)),
             (p.L, p.h)]
    r = p.link_radius
    if p.solid_walls:
        xs = [c[0] for c in chain[1:4]]
        if any(x < r for x in xs):
            return BIND_WALL_LEFT
        if any(x > p.L - r for x in xs):
            return BIND_WALL_RIGHT
    links = [shapely.LineString([chain[k], chain[k + 1]]) for k in range(4)]
    for k, ob in enumerate(p.obstacles):
        poly = shapely.Polygon(ob.points)
        if any(poly.distance(link) <= r for link in links):
            return BIND_OBSTACLE - k
    if p.limbs_share_plane and any(links[i].distance(links[j]) <= 2 * r
                                   for i, j in LIMB_PAIRS):
        return BIND_LIMB_CONTACT
    return BIND_NONE
