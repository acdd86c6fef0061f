"""Joint-space plans written in stance charts, timed, and split for a controller (pure).

A plan that leaves the node is a :class:`ChartPath`: a list of points, each in the chart
of its stance (design note, section 7), with its time from the start. A stance transfer
is two consecutive points in different charts: the same physical configuration written
in both, the second one ``transfer_duration`` later (the time to place a limb).

Time law (:class:`TimeLaw`): between two waypoints the body moves at most ``body_speed``
(m/s) and every joint coordinate at most ``joint_speed`` (rad/s); each step lasts at least
``min_step`` (s), so times are strictly increasing, as a trajectory controller demands.

For the controller the plan becomes one :class:`TrajectorySegment` per stance: the three
joints of the pair, their angles (rad) and torques (N m), times from the segment's start.

Example
-------
>>> from fws_planner.planning.waypoint import Waypoint
>>> law = TimeLaw(body_speed=0.1, joint_speed=1.0, transfer_duration=0.5, min_step=0.01)
>>> p = assemble([Segment("stance/limb1-limb2", [
...     Waypoint((0.0, 1.0), (0.1, -0.1)), Waypoint((0.0, 1.2), (0.12, -0.1))])], law)
>>> [round(pt.t, 3) for pt in p.points]
[0.0, 0.2]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from fws_planner.core.angles import wrapped_difference
from fws_planner.planning.waypoint import Waypoint


@dataclass(frozen=True)
class TimeLaw:
    """How fast a plan is executed.

    Attributes
    ----------
    body_speed: largest body speed (m/s).
    joint_speed: largest speed of a joint coordinate (rad/s).
    transfer_duration: time between the two points of a transfer (s).
    min_step: shortest time between two points (s).
    """

    body_speed: float = 0.05
    joint_speed: float = 0.5
    transfer_duration: float = 1.0
    min_step: float = 0.01

    def step(self, q0: Sequence[float], q1: Sequence[float], b0: Sequence[float],
             b1: Sequence[float]) -> float:
        """Duration (s) of the move from (q0, b0) to (q1, b1)."""
        dq = np.abs(wrapped_difference(np.asarray(q1, float), np.asarray(q0, float)))
        db = math.hypot(b1[0] - b0[0], b1[1] - b0[1])
        t = max(float(np.max(dq)) / self.joint_speed, db / self.body_speed)
        return t if math.isfinite(t) and t > self.min_step else self.min_step


@dataclass(frozen=True)
class Segment:
    """Waypoints that all lie in one chart (their own ``chart`` and ``t`` are not set yet)."""

    chart: str
    samples: list[Waypoint]
    joint_names: tuple[str, str, str] = ("", "", "")


@dataclass(frozen=True)
class ChartPath:
    """A timed plan over one or more stances."""

    points: tuple[Waypoint, ...]
    joint_names: dict[str, tuple[str, str, str]] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.points)

    @property
    def charts(self) -> list[str]:
        """Charts in the order the plan visits them."""
        out: list[str] = []
        for p in self.points:
            if not out or out[-1] != p.chart:
                out.append(p.chart)
        return out

    def transfers(self) -> list[int]:
        """Indices i where points i and i + 1 are the two sides of a transfer."""
        return [i for i in range(len(self.points) - 1)
                if self.points[i].chart != self.points[i + 1].chart]

    def segments(self) -> list[tuple[int, int]]:
        """(first, last) point index of each run of one chart."""
        cuts = [-1, *self.transfers(), len(self.points) - 1]
        return [(cuts[k] + 1, cuts[k + 1]) for k in range(len(cuts) - 1)]

    @property
    def duration(self) -> float:
        return self.points[-1].t if self.points else 0.0

    @property
    def length_body(self) -> float:
        """Body travel (m)."""
        b = np.array([p.body for p in self.points], dtype=float).reshape(-1, 2)
        return float(np.sum(np.hypot(*np.diff(b, axis=0).T))) if len(b) > 1 else 0.0

    @property
    def min_d_star(self) -> float:
        d = [p.d_star for p in self.points if math.isfinite(p.d_star)]
        return min(d) if d else math.nan


def assemble(segments: Sequence[Segment], law: TimeLaw) -> ChartPath:
    """Time the samples of consecutive segments into one :class:`ChartPath`.

    The last sample of a segment and the first of the next are the two sides of a
    transfer; the second is ``law.transfer_duration`` later.
    """
    points: list[Waypoint] = []
    names: dict[str, tuple[str, str, str]] = {}
    t = 0.0
    prev: Waypoint | None = None
    for k, seg in enumerate(segments):
        names[seg.chart] = seg.joint_names
        for i, s in enumerate(seg.samples):
            if prev is not None:
                if i == 0 and k > 0:
                    t += law.transfer_duration
                else:
                    t += law.step(prev.q, s.q, prev.body, s.body)
            points.append(replace(s, q=tuple(float(v) for v in s.q),
                                  body=tuple(float(v) for v in s.body), chart=seg.chart, t=t))
            prev = s
    return ChartPath(tuple(points), names)


@dataclass(frozen=True)
class TrajectorySegment:
    """What a joint trajectory controller receives for one stance.

    Attributes
    ----------
    chart: the stance chart.
    joint_names: the pair's joints 1..3.
    start: time (s) of the segment's start from the plan's start.
    times: (N,) time of each point from the segment's start (s), strictly increasing.
    positions: (N, 3) joint angles (rad).
    efforts: (N, 3) joint torques (N m).
    """

    chart: str
    joint_names: tuple[str, ...]
    start: float
    times: np.ndarray
    positions: np.ndarray
    efforts: np.ndarray


def trajectory_segments(path: ChartPath) -> list[TrajectorySegment]:
    """One :class:`TrajectorySegment` per run of one chart in ``path``."""
    out = []
    for first, last in path.segments():
        pts = path.points[first:last + 1]
        t0 = pts[0].t
        chart = pts[0].chart
        out.append(TrajectorySegment(
            chart=chart,
            joint_names=tuple(path.joint_names.get(chart, ("", "", ""))),
            start=t0,
            times=np.array([p.t - t0 for p in pts]),
            positions=np.array([p.joint_angles for p in pts], dtype=float),
            efforts=np.array([p.torques for p in pts], dtype=float),
        ))
    return out


def transfer_gaps(path: ChartPath) -> list[float]:
    """Body distance (m) between the two sides of each transfer (0 when consistent)."""
    return [math.hypot(path.points[i].body[0] - path.points[i + 1].body[0],
                       path.points[i].body[1] - path.points[i + 1].body[1])
            for i in path.transfers()]
