"""Refining a chain of vertices into a short, smooth, certified polyline (pure numpy).

Straight runs merged, shortcuts (a straight joint-space segment replaces a run of
vertices; the cheapest chain by dynamic programming), then corner cutting (Chaikin), then
resampling so that consecutive waypoints are at most ``spacing`` apart (rad)
(:func:`refine_path` does the first three). A new segment is accepted only if

* it is certified: it lies in the union of the closed feasible leaves, checked exactly
  against the finest grid (:func:`~fws_planner.planning.certify.certify`), and
* it does not cost more, under the path's objective measured along the segment with d*
  afresh (:func:`~fws_planner.planning.objective.segment_costs`), than what it replaces;
  under ``bottleneck`` it must also keep d* at or above the objective's floor.

So if the input chain is certified, every output segment is, and resampling (which keeps
the polyline) keeps it so.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core.angles import nearest_image
from fws_planner.exceptions import ParameterError
from fws_planner.planning.certify import certify
from fws_planner.planning.objective import Objective, sample, segment_costs

#: Smallest waypoint spacing (rad) and most waypoints of one path: limits checked before
#: the waypoints are made (a path of ~3 rad at 1e-9 rad would need 10^9 of them).
MIN_SPACING = 1e-3
MAX_WAYPOINTS = 200_000

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel
    from fws_planner.core.tree import ForceWorkspace

#: Relative tolerance of "does not cost more".
COST_TOL = 1e-9


def unwrap(model: RobotModel, pts: np.ndarray) -> np.ndarray:
    """Each point moved to its periodic image nearest the previous one (rad)."""
    out = np.array(pts, dtype=float, copy=True)
    for k in range(1, out.shape[0]):
        out[k] = nearest_image(model, out[k], out[k - 1])
    return out


def sample_segments(a: np.ndarray, b: np.ndarray,
                    step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along segments a[i] -> b[i] at most ``step`` (rad) apart; returns (points,
    owner, counts): the owning segment of each point and the points per segment."""
    pts, owner = sample(a, b, step)
    return pts, owner, np.bincount(owner, minlength=a.shape[0])


def segment_checks(fw: ForceWorkspace, a: np.ndarray, b: np.ndarray,
                   obj: Objective) -> tuple[np.ndarray, np.ndarray]:
    """For segments a[i] -> b[i] (rad): (certified and above the floor, cost (m)); the cost
    is only measured on certified segments (inf elsewhere)."""
    ok = certify(fw, a, b, exact=False)  # a doubtful candidate is refused, never wrong
    cost = np.full(a.shape[0], np.inf)
    if ok.any():
        cost[ok], low = segment_costs(fw.model, a[ok], b[ok], obj)
        if obj.weight == "bottleneck":
            ok[np.nonzero(ok)[0][low < obj.floor]] = False
    return ok, cost


def polyline_cost(fw: ForceWorkspace, pts: np.ndarray, obj: Objective) -> np.ndarray:
    """Cost (m) of each segment of the polyline pts (k, n) (rad): (k - 1,)."""
    return segment_costs(fw.model, pts[:-1], pts[1:], obj)[0]


def _no_worse(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    return new <= old * (1 + COST_TOL) + 1e-12


def shortcut(fw: ForceWorkspace, pts: np.ndarray, obj: Objective,
             window: int = 16) -> np.ndarray:
    """Optimal string pulling: the cheapest polyline through a subsequence of ``pts`` whose
    consecutive vertices are at most ``window`` apart in the sequence and whose new
    segments are accepted (see the module docstring).

    All candidate segments are checked and measured in one vectorised call, then a
    dynamic programme over the vertices picks the cheapest chain (fewest segments among
    equal costs). The original segments stay admissible, so the result never costs more.
    """
    k = pts.shape[0]
    if k <= 2:
        return pts
    i_idx, j_idx = [], []
    for gap in range(1, min(window, k - 1) + 1):
        i_idx.append(np.arange(k - gap))
        j_idx.append(np.arange(gap, k))
    ii, jj = np.concatenate(i_idx), np.concatenate(j_idx)
    ok, cost = segment_checks(fw, pts[ii], pts[jj], obj)
    adjacent = jj - ii == 1
    ok[adjacent] = True  # the input's own segments
    if not np.isfinite(cost[adjacent]).all():
        cost[adjacent] = segment_costs(fw.model, pts[ii[adjacent]], pts[jj[adjacent]],
                                       obj)[0]
    cost = np.where(ok, cost, np.inf)
    # fewest segments among equal costs: a relative nudge per segment
    cost = cost * (1.0 + COST_TOL) + 1e-12
    order = np.argsort(jj, kind="stable")
    ii, jj, cost = ii[order], jj[order], cost[order]
    starts = np.searchsorted(jj, np.arange(k))
    best = np.full(k, np.inf)
    best[0] = 0.0
    prev = np.full(k, -1, dtype=np.int64)
    for j in range(1, k):
        lo, hi = starts[j], starts[j + 1] if j + 1 < k else jj.size
        total = best[ii[lo:hi]] + cost[lo:hi]
        m = int(np.argmin(total))
        best[j], prev[j] = total[m], ii[lo + m]
    chain = [k - 1]
    while chain[-1] != 0:
        chain.append(int(prev[chain[-1]]))
    return pts[chain[::-1]]


def merge_collinear(pts: np.ndarray) -> np.ndarray:
    """Drop the vertices where the polyline goes straight on (the same direction on both
    sides, to 1e-9): the polyline, so its certificate and cost, is unchanged."""
    if pts.shape[0] <= 2:
        return pts
    d = np.diff(pts, axis=0)
    n = np.linalg.norm(d, axis=1, keepdims=True)
    u = np.divide(d, n, out=np.zeros_like(d), where=n > 0)
    straight = np.all(np.abs(u[1:] - u[:-1]) < 1e-9, axis=1) & (n[1:, 0] > 0) & (n[:-1, 0] > 0)
    return pts[np.concatenate([[True], ~straight, [True]])]


def smooth(fw: ForceWorkspace, pts: np.ndarray, obj: Objective, passes: int = 2) -> np.ndarray:
    """Chaikin corner cutting, a corner cut only where the cut segment is accepted and not
    costlier than the two pieces it replaces."""
    for _ in range(passes):
        k = pts.shape[0]
        if k <= 2:
            return pts
        prev, mid, nxt = pts[:-2], pts[1:-1], pts[2:]
        r = mid + 0.25 * (prev - mid)
        q = mid + 0.25 * (nxt - mid)
        ok, cut_cost = segment_checks(fw, r, q, obj)
        halves = segment_costs(fw.model, np.vstack([r, mid]), np.vstack([mid, q]), obj)[0]
        c1, c2 = halves[:k - 2], halves[k - 2:]
        # the pieces between two cuts lie on the old segments (certified already), and
        # the pieces a cut replaces do not overlap those of the next corner
        cut = ok & _no_worse(cut_cost, c1 + c2)
        if not cut.any():
            return pts
        out = [pts[0]]
        for c in range(k - 2):
            if cut[c]:
                out.extend([r[c], q[c]])
            else:
                out.append(mid[c])
        out.append(pts[-1])
        pts = np.array(out)
        keep = np.concatenate([[True], np.any(np.abs(np.diff(pts, axis=0)) > 1e-12, axis=1)])
        pts = pts[keep]
    return pts


def refine_path(fw: ForceWorkspace, pts: np.ndarray, obj: Objective) -> np.ndarray:
    """The whole refinement of a certified chain: straight runs merged, optimal shortcuts
    (repeated while they remove vertices; windows of 24 vertices under ``distance``, 8
    under the weights that need d* along every candidate), then corner cutting."""
    window = 24 if obj.weight == "distance" else 8
    pts = merge_collinear(pts)
    for _ in range(3):
        k = pts.shape[0]
        pts = shortcut(fw, pts, obj, window)
        if pts.shape[0] == k:
            break
    return smooth(fw, pts, obj)


def resample(pts: np.ndarray, spacing: float) -> np.ndarray:
    """Subdivide every segment so consecutive points are at most ``spacing`` (rad) apart."""
    if pts.shape[0] < 2:
        return pts
    a, b = pts[:-1], pts[1:]
    steps = np.ceil(np.linalg.norm(b - a, axis=-1) / spacing)
    if float(steps.sum()) > MAX_WAYPOINTS:
        raise ParameterError("spacing", spacing, f"the path would need {steps.sum():.3g} "
                                                 f"waypoints, above the limit of {MAX_WAYPOINTS}")
    n = np.maximum(1, steps.astype(np.int64))
    owner = np.repeat(np.arange(a.shape[0]), n)
    start = np.concatenate([[0], np.cumsum(n)[:-1]])
    t = (np.arange(owner.size) - start[owner]) / n[owner]
    out = a[owner] + t[:, None] * (b - a)[owner]
    return np.vstack([out, pts[-1:]])
