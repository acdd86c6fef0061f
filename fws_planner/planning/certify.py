"""Certified segments: a straight joint-space segment inside the union of feasible leaves.

A leaf labelled feasible is proven feasible on its closed box (the cell tests bound the
closed box), so a segment every point of which lies in some closed feasible box is
feasible along its whole length, not only at samples. :func:`certify` decides that
exactly against the boxes of the finest grid of the FW (every leaf is a union of finest
cells): the segment is cut at every grid line it crosses into pieces, each piece lies in
one finest cell (or, along a grid line, in the closure of the two cells on either side),
and the segment is certified iff every piece lies in the closure of a cell of a feasible
leaf. Crossing points lie in the closures of the pieces on both sides.

Coordinates are the ideal dyadic grid lower + k (upper - lower) / 2^depth of the FW's box,
with the float values of the segment's end points read exactly; angles on periodic axes
need not be wrapped (a segment may cross the +-pi seam).

* :func:`certify` - vectorised in floats, all segments at once; a segment whose pieces
  come within 1e-9 of a cell boundary in grid units (a piece along a grid line, a pass
  through a corner, a tiny piece) is *doubtful*. A doubtful segment is certified at once
  when every cell that the bounding box of each of its pieces, grown by that margin,
  touches is feasible (the box holds every point the exact piece can reach, so this is
  sound and only conservative; it settles the common case of a path through the corner
  of four feasible cells, vectorised); otherwise it is re-checked exactly;
* :func:`certify_by_boxes` - a segment that leaves the feasible leaves (a start or goal in
  a mixed leaf), proven by boxes of its own that the cell tests label feasible;
* :func:`certify_reference` - exact rational arithmetic (``fractions.Fraction``), one
  segment and one piece at a time, each piece tested at its rational midpoint. The tests
  hold the two to the same answer.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=5)
>>> feas = fw.centres[fw.label == 1]
>>> bool(certify(fw, feas[:1], feas[:1])[0])         # a point of a feasible leaf
True
>>> bool(certify(fw, feas[:1], feas[:1] + [[2 * np.pi, 0.0]])[0])  # once round q1
False
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core.angles import wrap_into
from fws_planner.planning.cells import PlannerCells, planner_cells

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel
    from fws_planner.core.tree import ForceWorkspace

#: Pieces closer than this (grid units) to a cell boundary are re-checked exactly.
EXACT_MARGIN = 1e-9


def certify(fw: ForceWorkspace, a: np.ndarray, b: np.ndarray, exact: bool = True) -> np.ndarray:
    """Whether each segment a[i] -> b[i] lies in the union of the closed feasible leaves.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW.
    a, b : numpy.ndarray
        (m, n) end points (rad), unwrapped (a periodic axis may leave the box).
    exact : bool
        Re-check a segment that passes within :data:`EXACT_MARGIN` of a cell boundary in
        exact arithmetic; False answers False for it (conservative, fast: for candidates
        that may be refused, like a shortcut).

    Returns
    -------
    numpy.ndarray
        (m,) bool: True where the whole segment is proven feasible.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    if a.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    cells = planner_cells(fw)
    ua, ub = (a - cells.lower) / cells.finest, (b - cells.lower) / cells.finest
    ok, doubtful = certify_units(cells, ua, ub)
    if doubtful.any():
        settled = np.zeros_like(doubtful)
        settled[doubtful] = neighbourhood_ok(cells, ua[doubtful], ub[doubtful])
        ok[settled] = True
        for i in np.nonzero(doubtful & ~settled)[0]:
            ok[i] = _certify_one(fw, a[i], b[i]) if exact else False
    return ok


def neighbourhood_ok(cells: PlannerCells, ua: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """A sufficient condition for the certificate, robust to rounding: each piece's
    bounding box grown by :data:`EXACT_MARGIN` (grid units) touches feasible cells only.

    Every point of the exact segment lies within rounding error of a float piece, and a
    piece lies in one cell up to its ends, so its grown box holds all the cells the exact
    piece can meet (at most three per axis, around the cell of its midpoint).

    Returns
    -------
    numpy.ndarray
        (m,) bool: True where every such cell is feasible (False proves nothing).
    """
    m, n = ua.shape
    t0, t1, own = _pieces(ua, ub)
    d = (ub - ua)[own]
    p0, p1 = ua[own] + t0[:, None] * d, ua[own] + t1[:, None] * d
    lo = np.floor(np.minimum(p0, p1) - EXACT_MARGIN).astype(np.int64)
    hi = np.floor(np.maximum(p0, p1) + EXACT_MARGIN).astype(np.int64)
    base = np.floor(0.5 * (p0 + p1)).astype(np.int64)
    ok = np.ones(m, dtype=bool)
    for off in itertools.product((-1, 0, 1), repeat=n):
        cell = base + np.array(off, dtype=np.int64)
        used = np.all((cell >= lo) & (cell <= hi), axis=1)
        if used.any():
            np.logical_and.at(ok, own[used], cells.feasible_cells(cell[used]))
    return ok


def certify_units(cells: PlannerCells, ua: np.ndarray,
                  ub: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The certificate of segments given in finest-cell units (cell k spans [k, k + 1)),
    in floats: a piece within :data:`EXACT_MARGIN` of a cell boundary makes its segment
    ``doubtful`` (to be re-checked exactly).

    Returns
    -------
    tuple
        (ok (m,) bool, doubtful (m,) bool).
    """
    m = ua.shape[0]
    t0, t1, own = _pieces(ua, ub)
    p = ua[own] + (0.5 * (t0 + t1))[:, None] * (ub - ua)[own]
    near = np.abs(p - np.round(p)) < EXACT_MARGIN
    # an end point within the margin of a grid line may lie on its other side exactly
    ends = np.abs(np.concatenate([ua, ub], axis=1) - np.round(np.concatenate([ua, ub],
                                                                              axis=1)))
    doubtful = np.any(ends < EXACT_MARGIN, axis=1)
    doubtful[own[near.any(axis=1) | (t1 - t0 < EXACT_MARGIN)]] = True
    ok = np.ones(m, dtype=bool)
    np.logical_and.at(ok, own, cells.feasible_cells(np.floor(p).astype(np.int64)))
    return ok, doubtful


def _pieces(ua: np.ndarray, ub: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pieces of segments ua[i] -> ub[i] (finest-cell units) between consecutive grid
    crossings: (t0, t1, owner), the parameters of each piece's ends and its segment."""
    t, owner = _crossings(ua, ub)
    order = np.lexsort((t, owner))
    t, owner = t[order], owner[order]
    same = owner[1:] == owner[:-1]
    return t[:-1][same], t[1:][same], owner[:-1][same]


def _crossings(ua: np.ndarray, ub: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameters t in [0, 1] of the segment ends and of every grid-line crossing, with the
    segment of each (unsorted)."""
    m, n = ua.shape
    ts = [np.zeros(m), np.ones(m)]
    owners = [np.arange(m), np.arange(m)]
    for i in range(n):
        lo = np.minimum(ua[:, i], ub[:, i])
        hi = np.maximum(ua[:, i], ub[:, i])
        first = np.floor(lo).astype(np.int64) + 1          # integers strictly above lo
        count = np.maximum(0, np.ceil(hi).astype(np.int64) - first)  # ... and below hi
        if not count.any():
            continue
        own = np.repeat(np.arange(m), count)
        start = np.concatenate([[0], np.cumsum(count)[:-1]])
        g = first[own] + (np.arange(own.size) - start[own])
        with np.errstate(divide="ignore", invalid="ignore"):
            tt = (g - ua[own, i]) / (ub[own, i] - ua[own, i])
        ts.append(np.clip(tt, 0.0, 1.0))
        owners.append(own)
    return np.concatenate(ts), np.concatenate(owners)


def _exact_units(fw: ForceWorkspace, q: np.ndarray) -> list[Fraction]:
    """Grid coordinates (finest cells) of q, in exact rational arithmetic."""
    model = fw.model
    size = 1 << fw.depth
    return [(Fraction(float(q[j])) - Fraction(float(model.lower[j]))) * size
            / (Fraction(float(model.upper[j])) - Fraction(float(model.lower[j])))
            for j in range(model.dim)]


def _certify_one(fw: ForceWorkspace, a: np.ndarray, b: np.ndarray) -> bool:
    """Exact certificate of one segment (rational arithmetic); see :func:`certify`."""
    cells = planner_cells(fw)
    ua, ub = _exact_units(fw, a), _exact_units(fw, b)
    ts = {Fraction(0), Fraction(1)}
    for x, y in zip(ua, ub):
        if x == y:
            continue
        lo, hi = min(x, y), max(x, y)
        for g in range(math.floor(lo) + 1, math.ceil(hi)):
            ts.add((g - x) / (y - x))
    ts_sorted = sorted(ts)
    for t0, t1 in itertools.pairwise(ts_sorted):
        tm = (t0 + t1) / 2
        choices = []
        for x, y in zip(ua, ub):
            p = x + tm * (y - x)
            k = math.floor(p)
            # on a grid line (a constant coordinate): the closures of both sides contain it
            choices.append((k - 1, k) if x == y and p == k else (k,))
        combos = np.array(np.meshgrid(*choices, indexing="ij"), dtype=np.int64)
        combos = combos.reshape(len(choices), -1).T
        if not cells.feasible_cells(combos).any():
            return False
    return True


def certify_reference(fw: ForceWorkspace, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact reference of :func:`certify`: every segment in rational arithmetic.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW.
    a, b : numpy.ndarray
        (m, n) end points (rad).

    Returns
    -------
    numpy.ndarray
        (m,) bool.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    return np.array([_certify_one(fw, a[i], b[i]) for i in range(a.shape[0])], dtype=bool)


#: Pieces an attach segment is cut into for :func:`certify_by_boxes`.
BOX_PIECES = 16
#: Levels of sub-boxes the cell tests may use on each piece's box.
BOX_REFINE = 3


def certify_by_boxes(model: RobotModel, a: np.ndarray, b: np.ndarray,
                     pieces: int = BOX_PIECES, levels: int = BOX_REFINE) -> bool:
    """Whether the segment a -> b (rad) is proven feasible by boxes of its own.

    For a segment that leaves the feasible leaves (a start or goal in a mixed leaf): it is
    cut into ``pieces`` equal parts, and the bounding box of each part is labelled by the
    cell tests (:func:`~fws_planner.core.celltests.classify`, every limit including the
    geometric ones, then :func:`~fws_planner.core.celltests.refine` ``levels`` deep). Each
    box holds its part of the segment, so the segment is feasible along its whole length
    when every box is proven feasible.

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber
    >>> m = PlanarClimber(ClimberParams.from_name("table2"))
    >>> q = m.ik_body(np.array([0.65, 0.45]))
    >>> certify_by_boxes(m, q, q + 0.01), certify_by_boxes(m, q, q + 3.0)
    (True, False)
    """
    from fws_planner.core import celltests
    from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return False
    # the same segment moved by whole periods so that it starts in the box (the model is
    # periodic there: the same configurations, and bounded arguments for the intervals)
    shift = wrap_into(model, a[None])[0] - a
    a, b = a + shift, b + shift
    t = np.linspace(0.0, 1.0, int(pieces) + 1)
    pts = a[None, :] + t[:, None] * (b - a)[None, :]
    lo, hi = np.minimum(pts[:-1], pts[1:]), np.maximum(pts[:-1], pts[1:])
    lab, _ = celltests.classify(model, lo, hi)
    mixed = np.nonzero(lab == MIXED)[0]
    if mixed.size and levels > 0 and not (lab == INFEASIBLE).any():
        lab[mixed] = celltests.refine(model, lo[mixed], hi[mixed], levels)[0]
    return bool((lab == FEASIBLE).all())
