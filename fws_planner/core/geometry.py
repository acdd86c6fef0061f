"""Planar collision primitives for links (segments, capsules) against polygons and each other.

Two families, vectorised over many configurations or boxes at once:

* Pointwise (a configuration's joints are points): :func:`segment_distance` (0 where they
  meet), :func:`segments_meet`, :func:`point_in_triangle`.
* Over boxes (a joint ranges over an axis-aligned box, given by its four corners, a fixed
  point by four equal corners): every segment with one end in box A and the other in box B
  lies in the convex hull of A and B.
  - :func:`hulls_clear_of_pieces` proves a hull farther than ``r`` from every convex piece
    of an obstacle (a triangle, or a convex obstacle whole): some axis separates them with
    a gap > r. The axes tried are the hull's and the piece's edge normals and (r > 0) the
    directions between their vertices: for two convex polygons the best separating axis is
    one of these, so the test is exact up to the hull, and any axis is a valid (sound) lower
    bound on the distance.
  - :func:`hulls_clear` does the same for two hulls (two links of different limbs).
  - :func:`always_crosses_chords` proves that every such segment crosses a chord of the
    obstacle (a triangle edge, inside the polygon): the boxes lie strictly on opposite sides
    of the chord's line and the chord's ends on opposite sides of every segment's line. The
    orientation (Q - P) x (S - P) is multilinear in the coordinates of P, Q and S, so its
    extremes over boxes are at their corners: the test is exact for the given boxes.
  - :func:`always_cross` does the same for two segments whose four ends range over boxes.

Lengths in metres. :data:`EPS` is the absolute slack every box decision leaves against
rounding (the arithmetic is not directed).

Example
-------
>>> import numpy as np
>>> float(segment_distance(np.array([0.0, 0.0]), np.array([1.0, 0.0]),
...                        np.array([0.5, 1.0]), np.array([0.5, 0.2])))
0.2
"""

from __future__ import annotations

import numpy as np

#: Absolute slack (m, and m^2 for orientations) of every box decision.
EPS = 1e-9
#: Pairs (box, triangle) handled per chunk of the separating-axis test (bounds memory).
CHUNK = 4096


# --------------------------------------------------------------------------- pointwise
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) from points ``p`` to segments [a, b]; arrays (..., 2) broadcast."""
    ab = b - a
    L2 = np.sum(ab * ab, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(L2 > 0, np.sum((p - a) * ab, axis=-1) / np.where(L2 > 0, L2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    d = p - (a + t[..., None] * ab)
    return np.sqrt(np.sum(d * d, axis=-1))


def segments_meet(p: np.ndarray, q: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Whether closed segments [p, q] and [s, t] (..., 2) share a point (touching counts).

    Each segment's ends lie on opposite sides of (or on) the other's line, and their
    bounding boxes overlap (which decides the collinear case)."""
    r, u = q - p, t - s
    d1 = _cross(r[..., 0], r[..., 1], s[..., 0] - p[..., 0], s[..., 1] - p[..., 1])
    d2 = _cross(r[..., 0], r[..., 1], t[..., 0] - p[..., 0], t[..., 1] - p[..., 1])
    d3 = _cross(u[..., 0], u[..., 1], p[..., 0] - s[..., 0], p[..., 1] - s[..., 1])
    d4 = _cross(u[..., 0], u[..., 1], q[..., 0] - s[..., 0], q[..., 1] - s[..., 1])
    overlap = ((np.minimum(p, q) <= np.maximum(s, t)) & (np.minimum(s, t) <= np.maximum(p, q)))
    return (d1 * d2 <= 0) & (d3 * d4 <= 0) & overlap.all(axis=-1)


def segment_distance(p: np.ndarray, q: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Distance (m) between segments [p, q] and [s, t]; arrays (..., 2) broadcast; 0 where
    they meet."""
    r, u = q - p, t - s
    d1 = _cross(r[..., 0], r[..., 1], s[..., 0] - p[..., 0], s[..., 1] - p[..., 1])
    d2 = _cross(r[..., 0], r[..., 1], t[..., 0] - p[..., 0], t[..., 1] - p[..., 1])
    d3 = _cross(u[..., 0], u[..., 1], p[..., 0] - s[..., 0], p[..., 1] - s[..., 1])
    d4 = _cross(u[..., 0], u[..., 1], q[..., 0] - s[..., 0], q[..., 1] - s[..., 1])
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    end = np.minimum(
        np.minimum(point_segment_distance(p, s, t), point_segment_distance(q, s, t)),
        np.minimum(point_segment_distance(s, p, q), point_segment_distance(t, p, q)))
    return np.where(proper, 0.0, end)


def point_in_triangle(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Whether points ``p`` (..., 2) lie in (or on) triangles ``tri`` (..., 3, 2), leading
    shapes broadcast."""
    px, py = p[..., 0], p[..., 1]
    pos = neg = None
    for i in range(3):
        a, b = tri[..., i, :], tri[..., (i + 1) % 3, :]
        c = _cross(b[..., 0] - a[..., 0], b[..., 1] - a[..., 1], px - a[..., 0], py - a[..., 1])
        pos = (c >= 0) if pos is None else pos & (c >= 0)
        neg = (c <= 0) if neg is None else neg & (c <= 0)
    return pos | neg


# --------------------------------------------------------------------------- boxes
def box_corners(x_lo: np.ndarray, x_hi: np.ndarray, y_lo: np.ndarray,
                y_hi: np.ndarray) -> np.ndarray:
    """Corners (M, 4, 2) of boxes [x_lo, x_hi] x [y_lo, y_hi] (m); scalars broadcast."""
    x_lo, x_hi, y_lo, y_hi = np.broadcast_arrays(*(np.asarray(v, float)
                                                   for v in (x_lo, x_hi, y_lo, y_hi)))
    return np.stack([np.stack([x_lo, y_lo], -1), np.stack([x_hi, y_lo], -1),
                     np.stack([x_hi, y_hi], -1), np.stack([x_lo, y_hi], -1)], axis=-2)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / np.where(n > 0, n, 1.0), 0.0)


def _normals(points: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Unit normals of the lines through each point of ``points`` (..., k, 2) and each of
    ``other`` (..., j, 2): (..., k * j, 2)."""
    d = points[..., :, None, :] - other[..., None, :, :]
    d = d.reshape(d.shape[:-3] + (-1, 2))
    return _unit(np.stack([-d[..., 1], d[..., 0]], axis=-1))


def _extent(S: np.ndarray, axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest projection (P, A) of point sets S (P, k, 2) on axes (P, A, 2).

    A loop over the few points with elementwise minima: numpy reduces a short last axis
    far more slowly."""
    ax, ay = axes[..., 0], axes[..., 1]
    lo = hi = S[:, 0, 0, None] * ax + S[:, 0, 1, None] * ay
    for k in range(1, S.shape[1]):
        v = S[:, k, 0, None] * ax + S[:, k, 1, None] * ay
        lo, hi = np.minimum(lo, v), np.maximum(hi, v)
    return lo, hi


def _separated(S: np.ndarray, V: np.ndarray, axes: np.ndarray, gap: float) -> np.ndarray:
    """Whether some axis (P, A, 2) separates point sets S (P, k, 2) and V (P, j, 2) by more
    than ``gap`` (m): (P,) bool."""
    s_lo, s_hi = _extent(S, axes)
    v_lo, v_hi = _extent(V, axes)
    sep = np.maximum(v_lo - s_hi, s_lo - v_hi)
    zero = (axes[..., 0] == 0.0) & (axes[..., 1] == 0.0)
    return ((sep > gap + EPS) & ~zero).any(axis=-1)


def _sat_axes(S: np.ndarray, V: np.ndarray, half: int, v_half: int | None,
              pairs: bool = True, split: int = 0) -> np.ndarray:
    """Candidate separating axes (P, A, 2) of point sets S (P, k, 2) and V (P, j, 2).

    The coordinate axes (the boxes' own edges), the lines between S's first ``half``
    points and its others (the hull's other edges: between the two boxes), the same for V
    (or all of V's edges when ``v_half`` is None: a triangle), and the directions between
    every point of S and every point of V (the closest pair of two disjoint convex polygons
    is a vertex and an edge, whose normal is listed, or two vertices, whose direction is;
    ``pairs=False`` leaves those out: for a gap of 0 the edge normals suffice, since two
    disjoint convex polygons are always separated along one of them). With ``half = 0``
    and ``split`` > 0, the lines between the points are replaced by one: the normal of the
    line between the centres of S's first ``split`` points and of its others (a cheap
    first try).
    """
    P = S.shape[0]
    fixed = np.broadcast_to(np.array([[1.0, 0.0], [0.0, 1.0]]), (P, 2, 2))
    parts = [fixed]
    if half:
        parts.append(_normals(S[:, :half], S[:, half:]))
    elif split:  # the link's own normal: the line between the centres of its two boxes
        parts.append(_normals(S[:, :split].mean(axis=1, keepdims=True),
                              S[:, split:].mean(axis=1, keepdims=True)))
    if v_half is None:
        e = np.roll(V, -1, axis=1) - V
        parts.append(_unit(np.stack([-e[..., 1], e[..., 0]], -1)))
    else:
        parts.append(_normals(V[:, :v_half], V[:, v_half:]))
    if pairs:
        d = (S[:, :, None, :] - V[:, None, :, :]).reshape(P, -1, 2)
        parts.append(_unit(d))
    return np.concatenate(parts, axis=1)


def _centre(S: np.ndarray) -> np.ndarray:
    """Mean (P, 2) of point sets (P, k, 2), by a loop over the few points."""
    c = S[:, 0]
    for k in range(1, S.shape[1]):
        c = c + S[:, k]
    return c / S.shape[1]


def aabb(S: np.ndarray) -> np.ndarray:
    """(..., 4): xmin, ymin, xmax, ymax of point sets (..., k, 2) (a loop over the few points:
    numpy reduces a short axis slowly)."""
    lo = hi = S[..., 0, :]
    for k in range(1, S.shape[-2]):
        lo, hi = np.minimum(lo, S[..., k, :]), np.maximum(hi, S[..., k, :])
    return np.concatenate([lo, hi], axis=-1)


def boxes_near(a: np.ndarray, b: np.ndarray, gap: float) -> np.ndarray:
    """Whether boxes a (..., 4) and b (..., 4) come within ``gap`` of each other."""
    return ((a[..., 0] <= b[..., 2] + gap + EPS) & (b[..., 0] <= a[..., 2] + gap + EPS)
            & (a[..., 1] <= b[..., 3] + gap + EPS) & (b[..., 1] <= a[..., 3] + gap + EPS))


def hulls_clear_of_pieces(A: np.ndarray, B: np.ndarray, tris: np.ndarray, r: float,
                             hulls: np.ndarray | None = None,
                             owner: np.ndarray | None = None) -> np.ndarray:
    """Whether the hull of corner sets A, B (M, k, 2) stays farther than ``r`` (m) from every
    convex polygon ``tris`` (T, V, 2) (triangles, or any convex polygons with their vertices
    in order, padded by repeating the last one): proven (M,) bool (False: not proven).

    With ``hulls`` (K, V, 2), the convex hulls of the obstacles the triangles make up (their
    vertices in order, the last one repeated to pad), and ``owner`` (T,) the obstacle of
    each triangle, a link hull separated from an obstacle's convex hull along one of its
    edge normals or a coordinate axis is clear of all of that obstacle's triangles at once;
    only the other pairs are tested triangle by triangle.
    """
    S = np.concatenate([A, B], axis=1)
    box = aabb(S)
    near = boxes_near(box[:, None, :], aabb(tris)[None, :, :], r)
    if hulls is not None and owner is not None:
        mi, ki = np.nonzero(boxes_near(box[:, None, :], aabb(hulls)[None, :, :], r))
        apart = np.zeros((S.shape[0], hulls.shape[0]), dtype=bool)
        for s in range(0, mi.size, CHUNK):
            m, k = mi[s:s + CHUNK], ki[s:s + CHUNK]
            Sp, Vp = S[m], hulls[k]
            apart[m, k] = _separated(Sp, Vp, _sat_axes(Sp, Vp, 0, None, False, A.shape[1]), r)
        near &= ~apart[:, owner]
    m_idx, t_idx = np.nonzero(near)
    ok = np.ones(S.shape[0], dtype=bool)
    for s in range(0, m_idx.size, CHUNK):
        mi, ti = m_idx[s:s + CHUNK], t_idx[s:s + CHUNK]
        Sp, Vp = S[mi], tris[ti]
        # the piece's own edge normals and the link's normal first (cheap, and enough for
        # most pairs), then every candidate axis for the rest, unless the segment between
        # the boxes' centres (which the hull holds) meets the piece: along these axes, which
        # decide exactly whether a segment meets a convex polygon, nothing separates it
        axes = _sat_axes(Sp, Vp, 0, None, False, A.shape[1])
        sep = _separated(Sp, Vp, axes, r)
        centres = np.stack([_centre(Sp[:, :A.shape[1]]), _centre(Sp[:, A.shape[1]:])], axis=1)
        rest = np.nonzero(~sep & _separated(centres, Vp, axes, 0.0))[0]
        if rest.size:
            Sr, Vr = Sp[rest], Vp[rest]
            sep[rest] = _separated(Sr, Vr, _sat_axes(Sr, Vr, A.shape[1], None, r > 0), r)
        np.logical_and.at(ok, mi, sep)
    return ok


def hulls_clear(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                gap: float) -> np.ndarray:
    """Whether hull(A, B) and hull(C, D) (corner sets (M, 4, 2)) are proven farther apart
    than ``gap`` (m): (M,) bool."""
    S = np.concatenate([A, B], axis=1)
    V = np.concatenate([C, D], axis=1)
    ok = ~boxes_near(aabb(S), aabb(V), gap)
    idx = np.nonzero(~ok)[0]
    for s in range(0, idx.size, CHUNK):
        i = idx[s:s + CHUNK]
        ok[i] = _separated(S[i], V[i], _sat_axes(S[i], V[i], A.shape[1], C.shape[1], gap > 0),
                           gap)
    return ok


def farthest_corner_distance(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Largest distance (m) between a point of box A and a point of box B (corner sets
    (M, k, 2)): distance is convex, so it is reached at a pair of corners."""
    d = A[:, :, None, :] - B[:, None, :, :]
    return np.sqrt((d * d).sum(axis=-1)).reshape(A.shape[0], -1).max(axis=1)


def _orient_range(P: np.ndarray, Q: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact range of (Q - P) x (S - P) over P, Q, S ranging over the boxes with corner sets
    (M, k, 2) each (multilinear: extremes at corner triples; k = 1 for a fixed point)."""
    lo = hi = None
    for i in range(P.shape[1]):
        px, py = P[:, i, 0], P[:, i, 1]
        for j in range(Q.shape[1]):
            dx, dy = Q[:, j, 0] - px, Q[:, j, 1] - py
            for k in range(S.shape[1]):
                o = dx * (S[:, k, 1] - py) - dy * (S[:, k, 0] - px)
                lo = o if lo is None else np.minimum(lo, o)
                hi = o if hi is None else np.maximum(hi, o)
    return lo, hi


def always_crosses_chords(A: np.ndarray, B: np.ndarray, chords: np.ndarray) -> np.ndarray:
    """Whether every segment from box A to box B (corner sets (M, k, 2)) crosses one of the
    chords (C, 2, 2) (the same chord for the whole box): proven (M,) bool."""
    M = A.shape[0]
    hit = np.zeros(M, dtype=bool)
    if chords.shape[0] == 0 or M == 0:
        return hit
    # only chords within the link's bounding box can be crossed by it
    S = np.concatenate([A, B], axis=1)
    m_idx, c_idx = np.nonzero(boxes_near(aabb(S)[:, None, :], aabb(chords)[None, :, :], 0.0))
    # first the cheap half: the chord's line must separate the two boxes
    s1, e = chords[c_idx, 0], chords[c_idx, 1] - chords[c_idx, 0]

    def side(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Extremes over the corners of X (pairs, k, 2) of the side of the chord's line."""
        lo = hi = None
        for k in range(X.shape[1]):
            v = e[:, 0] * (X[:, k, 1] - s1[:, 1]) - e[:, 1] * (X[:, k, 0] - s1[:, 0])
            lo = v if lo is None else np.minimum(lo, v)
            hi = v if hi is None else np.maximum(hi, v)
        return lo, hi

    a_lo, a_hi = side(A[m_idx])
    b_lo, b_hi = side(B[m_idx])
    apart = ((a_lo > EPS) & (b_hi < -EPS)) | ((a_hi < -EPS) & (b_lo > EPS))
    m_idx, c_idx = m_idx[apart], c_idx[apart]
    # and the segment between the boxes' centres must cross the chord (else some link
    # position does not)
    ca, cb = _centre(A[m_idx]), _centre(B[m_idx])
    keep = segments_meet(ca, cb, chords[c_idx, 0], chords[c_idx, 1])
    m_idx, c_idx = m_idx[keep], c_idx[keep]
    for s in range(0, m_idx.size, CHUNK):
        mi, ci = m_idx[s:s + CHUNK], c_idx[s:s + CHUNK]
        cross = always_cross(A[mi], B[mi], chords[ci, 0][:, None, :], chords[ci, 1][:, None, :])
        np.logical_or.at(hit, mi, cross)
    return hit


def always_cross(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Whether every segment [P, Q] with P in box A, Q in box B meets every segment [S, T]
    with S in box C, T in box D (corner sets (M, k, 2), k = 1 for a fixed point): proven
    (M,) bool.

    [P, Q] and [S, T] meet when P and Q lie strictly on opposite sides of the line S T and
    S and T on opposite (or touching) sides of the line P Q; each orientation's exact range
    over the boxes decides it for the whole box at once.
    """
    lo_p, hi_p = _orient_range(C, D, A)
    lo_q, hi_q = _orient_range(C, D, B)
    apart = ((lo_p > EPS) & (hi_q < -EPS)) | ((hi_p < -EPS) & (lo_q > EPS))
    lo_s, hi_s = _orient_range(A, B, C)
    lo_t, hi_t = _orient_range(A, B, D)
    split = ((lo_s >= EPS) & (hi_t <= -EPS)) | ((hi_s <= -EPS) & (lo_t >= EPS))
    return apart & split
