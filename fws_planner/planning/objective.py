"""What a path costs under each weight, measured along the path itself (not at cell centres).

The cell graph and the fine grid weigh edges by d* at their end points; the refinement and
the benchmarks measure a polyline by sampling each straight joint-space segment and taking
d* afresh (the vectorised closed form) at the samples:

* ``distance``: body travel (m), the sum of ||x_{i+1} - x_i|| over the samples;
* ``margin``: the integral of (W/d*)^alpha along the body path (m), by the trapezoid rule
  ||x_{i+1} - x_i|| ((W/d_i + W/d_{i+1}) / 2)^alpha (infinite where d* <= 0);
* ``bottleneck``: body travel, with the smallest d* (N) along the segment beside it.

Example
-------
>>> from fws_planner.core.analytic import BallModel
>>> m = BallModel(dim=2)
>>> c = path_cost(m, np.array([[-1.0, 0.0], [-1.0, 0.5]]), "distance", step=0.01)
>>> round(c, 6)
0.5
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core import margin

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel


@dataclass(frozen=True)
class Objective:
    """A weight and its parameters.

    Attributes
    ----------
    weight : str
        ``distance``, ``margin`` or ``bottleneck``.
    alpha : float
        Exponent of the margin weight (-).
    floor : float
        Bottleneck only: the smallest d* (N) a segment may reach (``-inf``: any).
    step : float
        Largest joint-space distance between the samples of a segment (rad).
    """

    weight: str
    alpha: float = 5.0
    floor: float = -np.inf
    step: float = 0.01


def sample(a: np.ndarray, b: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along segments a[i] -> b[i] (rad) at most ``step`` apart, ends included;
    returns (points, owning segment of each point)."""
    length = np.linalg.norm(b - a, axis=-1)
    counts = np.maximum(1, np.ceil(length / step).astype(np.int64)) + 1
    owner = np.repeat(np.arange(a.shape[0]), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    t = (np.arange(owner.size) - start[owner]) / (counts[owner] - 1)
    return a[owner] + t[:, None] * (b - a)[owner], owner


def segment_costs(model: RobotModel, a: np.ndarray, b: np.ndarray,
                  obj: Objective) -> tuple[np.ndarray, np.ndarray]:
    """Cost (m) and smallest d* (N) of each segment a[i] -> b[i] (rad), from samples.

    Returns
    -------
    tuple
        (cost (m,), min_d (m,)); a sample out of reach or outside a joint range has
        d* = -inf (infinite margin cost). Under ``distance`` d* is not evaluated and
        min_d is NaN.
    """
    m = a.shape[0]
    if m == 0:
        return np.zeros(0), np.zeros(0)
    pts, owner = sample(a, b, obj.step)
    body = np.asarray(model.body_position(pts), dtype=float)
    same = owner[1:] == owner[:-1]
    step = np.linalg.norm(body[1:] - body[:-1], axis=-1)
    low = np.full(m, np.nan)
    if obj.weight in ("margin", "bottleneck"):
        d = margin.evaluate(model, pts).d_star  # NaN out of reach
        with np.errstate(invalid="ignore"):
            d = np.where(np.isfinite(d) & margin.admissible(model, pts), d, -np.inf)
        low = np.full(m, np.inf)
        np.minimum.at(low, owner, d)
        if obj.weight == "margin":
            scale = float(getattr(model, "force_scale", 1.0))
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                inv = np.where(d > 0, scale / d, np.inf)
                step = step * (0.5 * (inv[1:] + inv[:-1])) ** obj.alpha
                step = np.where(np.isnan(step), np.inf, step)
    cost = np.zeros(m)
    np.add.at(cost, owner[1:][same], step[same])
    return cost, low


def path_cost(model: RobotModel, qs: np.ndarray, weight: str, alpha: float = 5.0,
              step: float = 0.01) -> float:
    """The cost (m) of the polyline ``qs`` (k, n) (rad) under ``weight`` (see the module
    docstring), from samples at most ``step`` rad apart on every segment."""
    qs = np.asarray(qs, dtype=float)
    if qs.shape[0] < 2:
        return 0.0
    cost, _ = segment_costs(model, qs[:-1], qs[1:], Objective(weight, alpha, step=step))
    return float(cost.sum())
