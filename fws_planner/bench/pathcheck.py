"""Re-checking a returned path (FW planner or OMPL) by dense sampling.

The minimum d* comes from the planner's own verifier,
:func:`fws_planner.planning.verify.verify_path`, and the count of infeasible samples from
its per-point rule :func:`~fws_planner.planning.verify.pointwise_margin`, both at the same
points: the waypoints joined the short way round on periodic axes, every segment cut into
the same number of pieces so that no piece is longer than ``step`` (rad) on any axis.

Examples
--------
>>> from fws_planner.bench.config import model_of
>>> model = model_of("table1")
>>> pts = check_points(model, np.array([[3.0, 0.0], [-3.0, 0.0]]), 0.05)
>>> pts.shape, bool(np.all(np.abs(pts[:, 0]) >= 3.0 - 1e-12))  # across the seam
((7, 2), True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core.angles import nearest_image, wrap_into

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber


@dataclass(frozen=True)
class PathMeasures:
    """A path measured at its check points (:func:`check_points`).

    Attributes
    ----------
    length_body : float
        Body travel summed over the check points (m).
    min_d_star : float
        Smallest d* at the check points (N); out of reach or outside a joint range
        counts as -inf.
    infeasible_samples : int
        Check points with d* <= 0, out of reach or outside a joint range.
    """

    length_body: float
    min_d_star: float
    infeasible_samples: int


def check_points(model: PlanarClimber, waypoints: np.ndarray, step: float) -> np.ndarray:
    """The points at which a path is checked.

    Parameters
    ----------
    model : PlanarClimber
        The model (its box and periodic axes).
    waypoints : numpy.ndarray
        (k, n) configurations (rad), wrapped or not.
    step : float
        Largest distance (rad) between consecutive check points on every axis.

    Returns
    -------
    numpy.ndarray
        (m, n) configurations (rad) wrapped into the model's box: the waypoints joined by
        straight segments (the short way round on periodic axes), each segment cut into
        the same number ``s`` of equal pieces, ``s`` set by the longest segment; every
        waypoint is among them.
    """
    qs = np.asarray(waypoints, dtype=float).reshape(-1, model.dim)
    delta = nearest_image(model, qs[1:], qs[:-1]) - qs[:-1]
    path = np.vstack([qs[:1], qs[:1] + np.cumsum(delta, axis=0)])
    if path.shape[0] > 1:
        pieces = max(1, math.ceil(float(np.max(np.abs(delta))) / step))
        inner = np.linspace(path[:-1], path[1:], pieces, endpoint=False, axis=1)
        path = np.vstack([inner.reshape(-1, model.dim), path[-1:]])
    return wrap_into(model, path)


def measure_path(model: PlanarClimber, waypoints: np.ndarray, step: float) -> PathMeasures:
    """Body travel, minimum d* and infeasible samples of a path at its check points.

    Parameters
    ----------
    model : PlanarClimber
        The model.
    waypoints : numpy.ndarray
        (k, n) configurations (rad).
    step : float
        Check spacing (rad), see :func:`check_points`.

    Returns
    -------
    PathMeasures
        The path is feasible where it was checked iff ``min_d_star > 0``, iff
        ``infeasible_samples == 0``.
    """
    from fws_planner.planning.verify import pointwise_margin, verify_path

    pts = check_points(model, waypoints, step)
    body = np.asarray(model.body_position(pts), dtype=float)
    length = float(np.linalg.norm(np.diff(body, axis=0), axis=-1).sum())
    # the check points are already the dense path: verify_path must not subdivide them
    min_d = verify_path(model, pts, samples_per_segment=1)
    bad = int(np.count_nonzero(~(pointwise_margin(model, pts) > 0)))
    return PathMeasures(length, min_d, bad)
