"""Refining a chain of cell centres into a smooth, feasible polyline (pure numpy).

Greedy shortcuts (a straight joint-space segment replaces a run of vertices when every
point sampled along it, at a quarter of the finest cell side, lies in a feasible leaf and
the segment does not cost more under the chosen weight than the run it replaces), then
corner cutting (Chaikin) under the same two checks, then resampling so that consecutive
waypoints are at most ``spacing`` apart (rad). Every step keeps the polyline inside
feasible leaves at its samples.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core.angles import nearest_image
from fws_planner.planning.cells import PlannerCells

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel
    from fws_planner.core.tree import ForceWorkspace


def unwrap(model: RobotModel, pts: np.ndarray) -> np.ndarray:
    out = np.array(pts, dtype=float, copy=True)
    for k in range(1, out.shape[0]):
        out[k] = nearest_image(model, out[k], out[k - 1])
    return out


def sample_segments(a: np.ndarray, b: np.ndarray,
                    step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along segments a[i] -> b[i] at most ``step`` (rad) apart; returns (points,
    owner, counts): the owning segment of each point and the points per segment."""
    length = np.linalg.norm(b - a, axis=-1)
    counts = np.maximum(1, np.ceil(length / step).astype(np.int64)) + 1
    owner = np.repeat(np.arange(a.shape[0]), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    t = (np.arange(owner.size) - start[owner]) / (counts[owner] - 1)
    pts = a[owner] + t[:, None] * (b - a)[owner]
    return pts, owner, counts


def segment_checks(fw: ForceWorkspace, cells: PlannerCells, a: np.ndarray, b: np.ndarray,
                   weight: str, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """For segments a[i] -> b[i]: (all samples in feasible leaves, sampled cost)."""
    pts, owner, _ = sample_segments(a, b, cells.step)
    leaf = cells.leaf(fw, pts)
    ok_pt = (leaf >= 0) & cells.feasible[np.maximum(leaf, 0)]
    ok = np.ones(a.shape[0], dtype=bool)
    np.logical_and.at(ok, owner, ok_pt)
    cost = sampled_cost(fw, cells, pts, owner, leaf, a.shape[0], weight, alpha)
    return ok, cost


def sampled_cost(fw: ForceWorkspace, cells: PlannerCells, pts: np.ndarray, owner: np.ndarray,
                 leaf: np.ndarray, m: int, weight: str, alpha: float) -> np.ndarray:
    body = np.asarray(fw.model.body_position(pts), dtype=float)
    same = owner[1:] == owner[:-1]
    step = np.linalg.norm(body[1:] - body[:-1], axis=-1)
    if weight == "margin":
        inv = cells.inv_d[np.maximum(leaf, 0)]
        inv = np.where(leaf >= 0, inv, np.inf)
        with np.errstate(invalid="ignore", over="ignore"):
            step = step * (0.5 * (inv[1:] + inv[:-1])) ** alpha
            step = np.where(np.isnan(step), np.inf, step)
    cost = np.zeros(m)
    np.add.at(cost, owner[1:][same], step[same])
    return cost


def polyline_cost(fw: ForceWorkspace, cells: PlannerCells, pts: np.ndarray, weight: str,
                  alpha: float) -> np.ndarray:
    """Cost of each segment of the polyline pts (k, n) (rad): (k-1,), body travel (m) times
    the margin factor under ``weight="margin"``."""
    _, cost = segment_checks(fw, cells, pts[:-1], pts[1:], weight, alpha)
    return cost


def shortcut(fw: ForceWorkspace, cells: PlannerCells, pts: np.ndarray, weight: str,
             alpha: float, window: int = 12) -> np.ndarray:
    """Greedy string pulling: from each kept vertex jump to the farthest valid vertex."""
    k = pts.shape[0]
    if k <= 2:
        return pts
    seg_cost = polyline_cost(fw, cells, pts, weight, alpha)
    cum = np.concatenate([[0.0], np.cumsum(seg_cost)])
    keep = [0]
    i = 0
    while i < k - 1:
        best = i + 1
        lo = i + 2
        while lo <= k - 1:
            hi = min(k - 1, lo + window - 1)
            js = np.arange(lo, hi + 1)
            ok, cost = segment_checks(fw, cells, np.repeat(pts[i][None], js.size, 0), pts[js],
                                       weight, alpha)
            good = ok & (cost <= (cum[js] - cum[i]) * (1 + 1e-9) + 1e-12)
            if not good.any():
                break
            best = int(js[np.nonzero(good)[0][-1]])
            if best < hi:
                break
            lo = hi + 1
        keep.append(best)
        i = best
    return pts[keep]


def smooth(fw: ForceWorkspace, cells: PlannerCells, pts: np.ndarray, weight: str,
           alpha: float, passes: int = 2) -> np.ndarray:
    """Chaikin corner cutting, a corner cut only where the cut segment is valid and not
    costlier than the two pieces it replaces."""
    for _ in range(passes):
        k = pts.shape[0]
        if k <= 2:
            return pts
        prev, mid, nxt = pts[:-2], pts[1:-1], pts[2:]
        r = mid + 0.25 * (prev - mid)
        q = mid + 0.25 * (nxt - mid)
        ok, cut_cost = segment_checks(fw, cells, r, q, weight, alpha)
        _, c1 = segment_checks(fw, cells, r, mid, weight, alpha)
        _, c2 = segment_checks(fw, cells, mid, q, weight, alpha)
        cut = ok & (cut_cost <= (c1 + c2) * (1 + 1e-9) + 1e-12)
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
        # drop exact duplicates (0.25 + 0.25 of a segment never overlap, but be safe)
        keep = np.concatenate([[True], np.any(np.abs(np.diff(pts, axis=0)) > 1e-12, axis=1)])
        pts = pts[keep]
    return pts


def resample(pts: np.ndarray, spacing: float) -> np.ndarray:
    """Subdivide every segment so consecutive points are at most ``spacing`` (rad) apart."""
    if pts.shape[0] < 2:
        return pts
    a, b = pts[:-1], pts[1:]
    n = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=-1) / spacing).astype(np.int64))
    owner = np.repeat(np.arange(a.shape[0]), n)
    start = np.concatenate([[0], np.cumsum(n)[:-1]])
    t = (np.arange(owner.size) - start[owner]) / n[owner]
    out = a[owner] + t[:, None] * (b - a)[owner]
    return np.vstack([out, pts[-1:]])
