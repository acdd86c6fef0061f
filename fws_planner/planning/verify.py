"""Checking a path afresh: d* along the waypoints and the segments between them.

The planner's own checks use the tree's labels; :func:`verify_path` does not trust them:
it evaluates d* with :func:`fws_planner.core.margin.evaluate` at the waypoints and at
points sampled on every straight segment, and counts a sample out of reach, outside a
joint range or against a wall, an obstacle or the other limb as -inf.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from fws_planner.core import margin
from fws_planner.exceptions import InputError

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel


def verify_path(model: RobotModel, qs: npt.ArrayLike, samples_per_segment: int = 16) -> float:
    """The smallest d* along a path, computed afresh (a path is feasible when it is > 0).

    d* is evaluated with :func:`fws_planner.core.margin.evaluate` at the waypoints and at
    ``samples_per_segment`` points on each straight segment between consecutive ones; a
    sample out of reach or outside a joint range counts as -inf.

    Parameters
    ----------
    model : RobotModel
        The stance's model (``fw.model``).
    qs : array_like
        Waypoint configurations, shape (k, n) (rad).
    samples_per_segment : int
        Points checked on each segment (>= 1).

    Returns
    -------
    float
        The smallest d* (N), -inf if some sample is out of reach or range.

    Raises
    ------
    InputError
        If ``qs`` is not a (k, n) array with k >= 1.

    Examples
    --------
    >>> from fws_planner.core.analytic import BallModel
    >>> round(verify_path(BallModel(dim=2), [[-1.0, 0.0], [-1.0, 0.5]]), 6)
    1.68
    """
    qs = np.asarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[0] == 0:
        raise InputError("verify_path needs a (k, n) array of at least one configuration")
    s = max(1, int(samples_per_segment))
    if qs.shape[0] > 1:
        t = np.arange(s) / s
        a, b = qs[:-1], qs[1:]
        pts = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, qs.shape[1])
        pts = np.vstack([pts, qs[-1:]])
    else:
        pts = qs
    return float(np.min(pointwise_margin(model, pts)))


def pointwise_margin(model: RobotModel, pts: np.ndarray) -> np.ndarray:
    """d* (N) at each configuration of ``pts`` (m, n) (rad); -inf out of reach, outside a joint
    range or against a geometric limit (a wall, an obstacle, the other limb)."""
    d = margin.evaluate(model, pts).d_star
    ok = margin.admissible(model, pts) & np.isfinite(d)
    return np.where(ok, d, -np.inf)
