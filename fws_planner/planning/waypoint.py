"""The one waypoint record of the package: a configuration and what the robot does there.

A :class:`Waypoint` comes out of the planner (``q``, body, torques, friction ratios, d*),
gains the pair's joint angles when it is written in a stance chart, and a chart name and a
time when a plan is timed for a controller (:mod:`fws_planner.planning.chart_path`). Fields
that are not known yet are NaN (or ``""`` for the chart).

Examples
--------
>>> w = Waypoint((0.1, 1.2), body=(0.15, 0.1), d_star=5.25)
>>> w
Waypoint(q=(0.1, 1.2), body=(0.15, 0.1), d_star=5.25 N)
>>> w.to_dict()["d_star"], w.to_dict()["torques"]
(5.25, [None, None, None])
>>> Waypoint((0.1, 1.2), chart="stance/limb1-limb2", t=0.5)
Waypoint(q=(0.1, 1.2), chart='stance/limb1-limb2', t=0.5 s)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from fws_planner.core.files import json_safe

NAN2 = (math.nan, math.nan)
NAN3 = (math.nan, math.nan, math.nan)


@dataclass(frozen=True)
class Waypoint:
    """One point of a path.

    Attributes
    ----------
    q : tuple of float
        Configuration (rad): unwrapped along a planner path, wrapped into the chart once
        the point is written in a stance chart.
    body : tuple of float
        Body position in ``world`` (m); NaN if unknown.
    torques : tuple of float
        Joint torques tau1..3 (N m) at the margin-maximising squeeze; NaN if unknown
        (empty if the model has no contact report).
    friction_ratio : tuple of float
        Tangential / normal force at the (left, right) contact (-); NaN if unknown.
    d_star : float
        The margin d* (N); NaN if unknown.
    joint_angles : tuple of float
        Angles of the pair's joints 1..3 (rad); NaN if unknown.
    chart : str
        ``stance/<left>-<right>`` once the point is in a stance chart, else ``""``.
    t : float
        Time from the plan's start (s) once the plan is timed, else NaN.

    Examples
    --------
    >>> w = Waypoint((0.1, 1.2), body=(0.15, 0.1), d_star=5.25)
    >>> w.to_dict()["body"], math.isnan(w.t)
    ([0.15, 0.1], True)
    """

    q: tuple[float, ...]
    body: tuple[float, float] = NAN2
    torques: tuple[float, ...] = NAN3
    friction_ratio: tuple[float, ...] = NAN2
    d_star: float = math.nan
    joint_angles: tuple[float, float, float] = NAN3
    chart: str = ""
    t: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``q`` (rad), ``body`` (m), ``torques`` (N m), ``friction_ratio``,
        ``d_star`` (N); ``chart`` and ``t`` (s) when set. Unknown numbers are null."""
        out: dict[str, Any] = {
            "q": [float(v) for v in self.q],
            "body": [json_safe(float(v)) for v in self.body],
            "torques": [json_safe(float(v)) for v in self.torques],
            "friction_ratio": [json_safe(float(v)) for v in self.friction_ratio],
            "d_star": json_safe(float(self.d_star)),
        }
        if self.chart:
            out["chart"] = self.chart
        if math.isfinite(self.t):
            out["t"] = float(self.t)
        return out

    def __repr__(self) -> str:
        parts = [f"q=({', '.join(f'{v:.4g}' for v in self.q)})"]
        if all(math.isfinite(v) for v in self.body):
            parts.append(f"body=({self.body[0]:.4g}, {self.body[1]:.4g})")
        if math.isfinite(self.d_star):
            parts.append(f"d_star={self.d_star:.4g} N")
        if self.chart:
            parts.append(f"chart={self.chart!r}")
        if math.isfinite(self.t):
            parts.append(f"t={self.t:.4g} s")
        return f"Waypoint({', '.join(parts)})"
